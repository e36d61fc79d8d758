//! # minicell-active-force
//!
//! Protrusive active force on protein vertices (MODEL.md §5c): each protein
//! vertex is pushed along its outward normal with force `F`. For a trial
//! move `δr` of a protein vertex the work entering the Metropolis test is
//!
//! ```text
//! ΔW_F = −F n̂_out(trial) · δr          (protein vertices; 0 elsewhere)
//! ```
//!
//! * `n̂_out` is the outward vertex normal of MODEL.md §5.0: the normalised,
//!   **unweighted** sum of the unit normals of the incident triangles (not
//!   area- or angle-weighted), evaluated on the **post-move** geometry by
//!   default ([`NormalTiming::PostMove`], the reference's choice, which is
//!   why the term asks for [`GeometryLevel::MovedVertex`]);
//!   [`NormalTiming::PreMove`] uses the cached pre-move normal (and needs no
//!   geometry).
//! * Sign: moving a protein outward along its normal lowers `ΔW`: the force
//!   `F n̂_out` pushes the membrane outward. (The reference computes the
//!   inward normal and returns `+F n̂_in · δr` — identical.)
//! * The field `F n̂(shape)` is not a gradient, so this is a **work** term:
//!   [`Delta::work`] only, no global total ([`EnergyTerm::total`] is
//!   `None`). In particular a move `δ` followed by `−δ` does not cost zero:
//!   with the post-move normal the two works sum to
//!   `−F (n̂(r′) − n̂(r)) · δ` (MODEL.md §10.4), which is O(s²); with the
//!   pre-move normal to `+F (n̂(r′) − n̂(r)) · δ`.
//! * Flips and protein exchanges move nothing and cost no work. The label
//!   decides: after an exchange the force acts on the new protein vertex.
//! * Units: `F` in `k_BT / l_min` (paper: 0.5 – 3); work in `k_BT`.
//!
//! ## Validation (tests in `tests/`)
//!
//! Against an independent evaluation of `−F n̂ · δr` with the normal
//! recomputed from the positions of the moved mesh (proptest, 256 cases,
//! both timings, `F` up to 10, to 1e-13); the forward-then-back remainder
//! against its formula (256 cases) and its O(s²) scaling; zero work for
//! tangential moves on a flat patch (dipyramid faces) and `∓F δ` for moves
//! along its normal; the apexes moved along the axis (`ΔW_F = −F δ`
//! outward, `+F δ` inward); outward orientation of the normals; zero price
//! of flips and exchanges; the total-force bookkeeping.
//!
//! ```
//! use minicell_active_force::ActiveForce;
//! use minicell_core::{builder, EnergyTerm};
//! let mut mesh = builder::dipyramid(4).unwrap();
//! mesh.set_protein(0, Some(1.0)); // the top apex
//! let f = ActiveForce::new(2.0).unwrap();
//! let total = f.total_force(&mesh);
//! assert!((total.z - 2.0).abs() < 1e-12); // apex normal points up
//! assert!(f.total(&mesh).is_none()); // work term
//! ```
#![no_std]
#![deny(missing_docs)]
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

pub use minicell_core::NormalTiming;
use minicell_core::{Delta, EnergyTerm, GeometryLevel, Mesh, ParamError, Requirements, Vec3, VertexMove};

/// The active-force term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveForce {
    force: f64,
    timing: NormalTiming,
}

impl ActiveForce {
    /// An active force of magnitude `force` (`k_BT/l_min`, finite, ≥ 0)
    /// per protein vertex, post-move normal.
    pub fn new(force: f64) -> Result<ActiveForce, ParamError> {
        if !(force >= 0.0 && force.is_finite()) {
            return Err(ParamError {
                name: "active_force",
                value: force,
                allowed: "a finite number >= 0",
            });
        }
        Ok(ActiveForce {
            force,
            timing: NormalTiming::PostMove,
        })
    }

    /// Chooses which normal prices a move.
    pub fn with_normal(mut self, timing: NormalTiming) -> Self {
        self.timing = timing;
        self
    }

    /// Changes the force magnitude (validated as in [`ActiveForce::new`]).
    pub fn set_force(&mut self, force: f64) -> Result<(), ParamError> {
        *self = ActiveForce::new(force)?.with_normal(self.timing);
        Ok(())
    }

    /// The force magnitude `F`.
    pub fn force(&self) -> f64 {
        self.force
    }

    /// The normal timing in use.
    pub fn normal_timing(&self) -> NormalTiming {
        self.timing
    }

    /// Force on vertex `i` in the current geometry: `F n̂_out` on proteins,
    /// zero elsewhere.
    pub fn force_on(&self, mesh: &Mesh, i: usize) -> Vec3 {
        if mesh.is_protein(i) {
            mesh.vertex_geometry(i).normal * self.force
        } else {
            Vec3::zeros()
        }
    }

    /// Total active force `Σ_{proteins} F n̂_out` (MODEL.md §8 item 3).
    pub fn total_force(&self, mesh: &Mesh) -> Vec3 {
        let mut s = Vec3::zeros();
        for i in 0..mesh.n_vertices() {
            if mesh.is_protein(i) {
                s += mesh.vertex_geometry(i).normal;
            }
        }
        s * self.force
    }
}

impl EnergyTerm for ActiveForce {
    fn name(&self) -> &'static str {
        "active_force"
    }

    fn requirements(&self) -> Requirements {
        Requirements {
            vertex_move: self.timing.level(),
            flip: GeometryLevel::None,
        }
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        if !mesh.is_protein(mv.vertex) {
            return Delta::ZERO;
        }
        let n = self.timing.normal(mesh, mv);
        Delta::work(-self.force * n.dot(&mv.displacement()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_validated() {
        assert!(ActiveForce::new(-1.0).is_err());
        assert!(ActiveForce::new(f64::NAN).is_err());
        assert!(ActiveForce::new(f64::INFINITY).is_err());
        assert_eq!(ActiveForce::new(2.0).unwrap().force(), 2.0);
    }

    #[test]
    fn normal_timing_sets_the_geometry_level() {
        let f = ActiveForce::new(2.0).unwrap();
        assert_eq!(f.normal_timing(), NormalTiming::PostMove);
        assert_eq!(f.requirements().vertex_move, GeometryLevel::MovedVertex);
        let g = f.with_normal(NormalTiming::PreMove);
        assert_eq!(g.normal_timing(), NormalTiming::PreMove);
        assert_eq!(g.requirements().vertex_move, GeometryLevel::None);
        assert_eq!(g.requirements().flip, GeometryLevel::None);
    }
}
