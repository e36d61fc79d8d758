//! Protein exchanges: the optional move that swaps the protein label
//! across a protein–bare bond.

use super::*;

impl<T: EnergyTerm> Engine<T> {
    /// The exchange across bond `b`, if exactly one endpoint is a protein.
    #[inline]
    fn exchange_of(mesh: &Mesh, b: usize) -> Option<ProteinExchange> {
        let [u, v] = mesh.bonds[b];
        let (u, v) = (u as usize, v as usize);
        if mesh.protein[u] == mesh.protein[v] {
            return None;
        }
        let (from, to) = if mesh.protein[u] { (u, v) } else { (v, u) };
        Some(ProteinExchange {
            from,
            to,
            c: mesh.c[from],
        })
    }

    /// Prices the exchange across bond `b`.
    #[inline]
    fn exchange_price(&self, b: usize) -> Result<(ProteinExchange, Delta), (Outcome, Delta)> {
        let ex = Self::exchange_of(&self.mesh, b).ok_or((Outcome::Invalid, Delta::ZERO))?;
        let delta = self.terms.protein_exchange(&self.mesh, &ex);
        if !delta.total().is_finite() {
            return Err((Outcome::Forbidden, delta));
        }
        Ok((ex, delta))
    }

    /// One protein-exchange trial across bond `b`: if exactly one endpoint
    /// carries a protein, propose moving it (label and `c`) to the other.
    pub fn try_exchange<R: Rng + ?Sized>(&mut self, b: usize, rng: &mut R) -> Outcome {
        let o = match self.exchange_price(b) {
            Err((o, _)) => o,
            Ok((ex, delta)) if Self::metropolis(delta.total(), rng) => {
                self.terms.commit(&self.mesh, &Change::ProteinExchange(ex));
                self.mesh.set_protein(ex.to, Some(ex.c));
                self.mesh.set_protein(ex.from, None);
                self.energy_sum += delta.energy;
                self.work_sum += delta.work;
                Outcome::Accepted
            }
            Ok(_) => Outcome::Rejected,
        };
        self.stats.exchange.record(o);
        o
    }

    /// Prices a protein exchange across bond `b` without applying it.
    pub fn evaluate_exchange(&self, b: usize) -> Proposal {
        Self::proposal(self.exchange_price(b).map(|(_, d)| d))
    }
}
