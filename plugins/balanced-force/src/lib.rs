//! # minicell-balanced-force
//!
//! The protrusive active force on protein vertices with its net **upward**
//! component cancelled by a uniform counter-force on every vertex (the
//! reference code's `force_balance_along_z_axis` variant). With
//! `S = Σ_{proteins j} n̂_out,j · ẑ` the z-sum of the protein normals in the
//! current geometry and
//!
//! ```text
//! Φ = −S / N   if S > 0,   else 0,
//! ```
//!
//! the work of a trial move `δr` of vertex `i` is
//!
//! ```text
//! ΔW = −F 1[i protein] n̂_out,i · δr − F Φ δz
//! ```
//!
//! i.e. every vertex feels the extra force `F Φ ẑ`, and their sum `N F Φ ẑ`
//! cancels the total active force's z-component `F S` whenever it points up
//! (a downward net force is left alone, as in the reference).
//!
//! * `n̂_out,i` follows [`NormalTiming`] like the plain active force (post-move
//!   by default).
//! * `S` is global: it changes with every accepted move that changes a
//!   protein's normal (the moved vertex and its 1-ring, the four vertices of
//!   a flip) and with every protein exchange. The term keeps `S` as
//!   incremental state through the commit hook ([`EnergyTerm::commit`]), so
//!   a trial costs O(1) on top of the plain active force.
//! * A work term: no state function ([`EnergyTerm::total`] is `None`).
//!   Flips and exchanges move nothing and cost no work (but change `S`).
//! * Units: `F` in `k_BT / l_min`; work in `k_BT`.
//!
//! ```
//! use minicell_balanced_force::BalancedActiveForce;
//! use minicell_core::{builder, Engine, EngineConfig};
//! let mut mesh = builder::dipyramid(4).unwrap();
//! mesh.set_protein(0, Some(1.0)); // the top apex, normal +z
//! let e = Engine::new(mesh, BalancedActiveForce::new(2.0).unwrap(), EngineConfig::default()).unwrap();
//! let t = e.terms();
//! assert!((t.normal_sum_z() - 1.0).abs() < 1e-12);
//! // the counter-force on all 82 vertices cancels the apex's push
//! assert!((t.counter_force_z(e.mesh()) * 82.0 + 2.0).abs() < 1e-12);
//! ```
#![no_std]
#![deny(missing_docs)]
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

pub use minicell_core::NormalTiming;
use minicell_core::{
    Change, Delta, EnergyTerm, GeometryLevel, Mesh, ParamError, PatchVertex, Requirements, VertexMove,
};

/// `S = Σ_{proteins} n̂_out · ẑ` of the mesh's cached geometry.
pub fn protein_normal_sum_z(mesh: &Mesh) -> f64 {
    (0..mesh.n_vertices())
        .filter(|&j| mesh.is_protein(j))
        .map(|j| mesh.vertex_geometry(j).normal.z)
        .sum()
}

/// The change of `S` over a patch (vertices whose normals change).
#[inline]
fn patch_change(mesh: &Mesh, patch: &[PatchVertex]) -> f64 {
    patch
        .iter()
        .filter(|pv| mesh.is_protein(pv.index as usize))
        .map(|pv| pv.new.normal.z - pv.old.normal.z)
        .sum()
}

/// The z-balanced active force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalancedActiveForce {
    force: f64,
    timing: NormalTiming,
    /// `S` of the mesh last synced, plus the committed changes since.
    sum_z: f64,
}

impl BalancedActiveForce {
    /// An active force `force` (`k_BT / l_min`, finite, ≥ 0) per protein,
    /// post-move normal. The state is filled when the engine is built.
    pub fn new(force: f64) -> Result<BalancedActiveForce, ParamError> {
        if !(force >= 0.0 && force.is_finite()) {
            return Err(ParamError {
                name: "active_force",
                value: force,
                allowed: "a finite number >= 0",
            });
        }
        Ok(BalancedActiveForce {
            force,
            timing: NormalTiming::PostMove,
            sum_z: f64::NAN,
        })
    }

    /// Chooses which normal prices the protein part of a move.
    pub fn with_normal(mut self, timing: NormalTiming) -> Self {
        self.timing = timing;
        self
    }

    /// The force magnitude `F`.
    pub fn force(&self) -> f64 {
        self.force
    }

    /// Which normal prices the protein part of a move.
    pub fn normal_timing(&self) -> NormalTiming {
        self.timing
    }

    /// The tracked `S` (NaN before the first sync).
    pub fn normal_sum_z(&self) -> f64 {
        self.sum_z
    }

    /// `Φ = −S / N` if `S > 0`, else 0, from the tracked `S`.
    #[inline]
    pub fn phi(&self, n_vertices: usize) -> f64 {
        if self.sum_z > 0.0 {
            -self.sum_z / n_vertices as f64
        } else {
            0.0
        }
    }

    /// The z-component `F Φ` of the counter-force on every vertex.
    pub fn counter_force_z(&self, mesh: &Mesh) -> f64 {
        self.force * self.phi(mesh.n_vertices())
    }
}

impl EnergyTerm for BalancedActiveForce {
    fn name(&self) -> &'static str {
        "balanced_active_force"
    }

    fn requirements(&self) -> Requirements {
        Requirements {
            vertex_move: self.timing.level(),
            flip: GeometryLevel::None,
            noise: false,
            // the compensating force depends on every protein's normal
            global: true,
        }
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let d = mv.displacement();
        let counter = -self.force * self.phi(mesh.n_vertices()) * d.z;
        if !mesh.is_protein(mv.vertex) {
            return Delta::work(counter);
        }
        let n = self.timing.normal(mesh, mv);
        Delta::work(counter - self.force * n.dot(&d))
    }

    #[inline]
    fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
        match change {
            Change::VertexMove(mv) => self.sum_z += patch_change(mesh, mv.patch),
            Change::BondFlip(f) => self.sum_z += patch_change(mesh, f.patch),
            Change::ProteinExchange(ex) => {
                self.sum_z += mesh.vertex_geometry(ex.to).normal.z - mesh.vertex_geometry(ex.from).normal.z
            }
        }
    }

    fn sync(&mut self, mesh: &Mesh) {
        self.sum_z = protein_normal_sum_z(mesh);
    }

    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        // S is a sum of unit-vector components: compare on the scale of the
        // protein count
        let d = self.sum_z - protein_normal_sum_z(mesh);
        let scale = if mesh.n_proteins() > 1 {
            mesh.n_proteins() as f64
        } else {
            1.0
        };
        (if d < 0.0 { -d } else { d }) / scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_validated() {
        assert!(BalancedActiveForce::new(-1.0).is_err());
        assert!(BalancedActiveForce::new(f64::NAN).is_err());
        assert_eq!(BalancedActiveForce::new(3.0).unwrap().force(), 3.0);
        let t = BalancedActiveForce::new(1.0)
            .unwrap()
            .with_normal(NormalTiming::PreMove);
        // the pre-move normal needs no trial geometry; the balance makes the
        // price depend on every protein (`global`)
        assert_eq!(
            t.requirements(),
            Requirements {
                global: true,
                ..Requirements::NONE
            }
        );
        assert_eq!(t.normal_timing(), NormalTiming::PreMove);
    }

    #[test]
    fn a_downward_net_force_is_not_balanced() {
        let mut m = minicell_core::builder::dipyramid(3).unwrap();
        let bottom = (0..m.n_vertices())
            .min_by(|&a, &b| m.position(a).z.total_cmp(&m.position(b).z))
            .unwrap();
        assert!(m.vertex_geometry(bottom).normal.z < -0.99);
        m.set_protein(bottom, Some(1.0));
        let mut t = BalancedActiveForce::new(1.0).unwrap();
        t.sync(&m);
        assert!(t.normal_sum_z() < 0.0);
        assert_eq!(t.phi(m.n_vertices()), 0.0);
    }
}
