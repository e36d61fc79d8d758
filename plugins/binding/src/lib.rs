//! # minicell-binding
//!
//! Protein–protein binding energy (MODEL.md §5b, the reference's mesh-bond
//! rule, §11 #2):
//!
//! ```text
//! W_d = −w · #{bonds (i, j) : i and j both protein vertices}
//! ```
//!
//! * "Neighbouring" means **bonded on the mesh** (not within a distance):
//!   this is the paper's `−Σ w H(r_0 − r_ij)` with "`r_ij < r_0`" replaced
//!   by "`i`, `j` nearest neighbours on the mesh", which is what produced
//!   the paper's results.
//! * A vertex is a protein vertex by its label ([`Mesh::is_protein`]); the
//!   value of its spontaneous curvature plays no role here.
//! * Units: `w` in `k_BT` per bonded protein pair (paper: 1). `w > 0`
//!   attracts; a negative `w` makes proteins repel.
//!
//! ## Locality
//!
//! Vertex moves never change `W_d` (bond lengths vary within the window,
//! the bond set does not): their price is exactly zero, and the term needs
//! no geometry ([`Requirements::NONE`]). A flip `(i, k) → (m, p)` changes
//! it through the removed and the created bond only:
//! `ΔW_d = −w ([m, p both proteins] − [i, k both proteins])`. A protein
//! exchange `from → to` (a bonded protein/bare pair) changes the bonds of
//! its two vertices: `ΔW_d = −w (n_to − n_from)`, with `n_v` the protein
//! neighbours of `v` other than the exchange partner.
//!
//! ## Protein exchange: kinetics, not equilibrium
//!
//! The optional exchange move (`MoveParams::exchanges_per_vertex`, off by
//! default) is a symmetric proposal priced by every term it changes
//! (bending and binding), so it leaves the equilibrium distribution
//! `∝ exp(−W_b − W_d − W_ad)` unchanged; it only makes clusters form and
//! reorganise faster per MC sweep, i.e. it changes the MC-time kinetics.
//! `N_c` is conserved.
//!
//! ## Validation (tests in `tests/`)
//!
//! Hand-made patches (the apex and its 5-ring: `−10 w`; a face vertex and
//! its hexagon: `−12 w`; a triangle: `−3 w`; all vertices: `−w N_b`); the
//! mean over 4000 random placements of `N_c` proteins against the exact
//! `N_b N_c (N_c − 1) / (N (N − 1))` (5.08 for `N_c = 50`, 20.5 for
//! `N_c = 100` on the nshell-17 dipyramid; within 4 standard errors);
//! local-vs-global (proptest, 256 cases each) for vertex moves, flips and
//! exchanges with `w ∈ [−10, 10]`; the running sum of a 10⁴-move accepted
//! trajectory (exact for `w = 1`).
//!
//! ```
//! use minicell_binding::{protein_bond_count, Binding};
//! use minicell_core::{builder, EnergyTerm};
//! let mut mesh = builder::dipyramid(3).unwrap();
//! mesh.set_protein(0, Some(1.0));
//! let j = mesh.neighbours(0)[0] as usize;
//! mesh.set_protein(j, Some(1.0));
//! assert_eq!(protein_bond_count(&mesh), 1);
//! assert_eq!(Binding::new(1.5).unwrap().total(&mesh), Some(-1.5));
//! ```
#![no_std]
#![deny(missing_docs)]
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

use minicell_core::{BondFlip, Delta, EnergyTerm, Mesh, ParamError, ProteinExchange, Requirements, VertexMove};

/// The binding term with strength `w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Binding {
    w: f64,
}

/// Number of bonds whose two endpoints both carry a protein.
pub fn protein_bond_count(mesh: &Mesh) -> usize {
    mesh.bonds()
        .iter()
        .filter(|b| mesh.is_protein(b[0] as usize) && mesh.is_protein(b[1] as usize))
        .count()
}

/// Number of protein neighbours of `v`, not counting `skip`.
#[inline]
fn protein_neighbours(mesh: &Mesh, v: usize, skip: usize) -> usize {
    mesh.neighbours(v)
        .iter()
        .filter(|&&j| j as usize != skip && mesh.is_protein(j as usize))
        .count()
}

impl Binding {
    /// A binding term with energy `w` per bonded protein pair (finite; a
    /// negative `w` makes proteins repel).
    pub fn new(w: f64) -> Result<Binding, ParamError> {
        if !w.is_finite() {
            return Err(ParamError {
                name: "binding_energy",
                value: w,
                allowed: "a finite number",
            });
        }
        Ok(Binding { w })
    }

    /// The binding energy `w`.
    pub fn w(&self) -> f64 {
        self.w
    }
}

impl EnergyTerm for Binding {
    fn name(&self) -> &'static str {
        "binding"
    }

    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }

    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, _mv: &VertexMove<'_>) -> Delta {
        Delta::ZERO
    }

    #[inline]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        let pp = |b: [u32; 2]| (mesh.is_protein(b[0] as usize) && mesh.is_protein(b[1] as usize)) as i32;
        let change = pp(flip.new) - pp(flip.old);
        Delta::energy(-self.w * change as f64)
    }

    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        // `from` loses its protein bonds (its partner `to` is bare), `to`
        // gains bonds to its protein neighbours other than `from`.
        let lost = protein_neighbours(mesh, ex.from, ex.to);
        let gained = protein_neighbours(mesh, ex.to, ex.from);
        Delta::energy(-self.w * (gained as f64 - lost as f64))
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(-self.w * protein_bond_count(mesh) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use minicell_core::builder;

    #[test]
    fn parameters_are_validated() {
        assert!(Binding::new(f64::NAN).is_err());
        assert!(Binding::new(f64::INFINITY).is_err());
        assert_eq!(Binding::new(-2.0).unwrap().w(), -2.0);
    }

    #[test]
    fn needs_no_geometry() {
        assert_eq!(Binding::new(1.0).unwrap().requirements(), Requirements::NONE);
    }

    #[test]
    fn protein_neighbours_skips_the_partner() {
        let mut m = builder::dipyramid(3).unwrap();
        let ring: [usize; 2] = [m.neighbours(0)[0] as usize, m.neighbours(0)[1] as usize];
        m.set_protein(ring[0], Some(1.0));
        m.set_protein(ring[1], Some(1.0));
        assert_eq!(protein_neighbours(&m, 0, usize::MAX), 2);
        assert_eq!(protein_neighbours(&m, 0, ring[0]), 1);
    }
}
