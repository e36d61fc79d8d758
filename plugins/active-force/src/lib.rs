//! # minicell-active-force
//!
//! Protrusive active force on protein vertices (MODEL.md §5c): each protein
//! vertex is pushed along its outward normal with force `F`. For a trial
//! move `δr` of a protein vertex the work entering the Metropolis test is
//!
//! ```text
//! ΔW_F = −F n̂_out(trial) · δr
//! ```
//!
//! with the unweighted unit-face-normal vertex normal of the **post-move**
//! geometry by default ([`NormalTiming::PostMove`], the reference's choice;
//! [`NormalTiming::PreMove`] as an option). Moving a protein outward lowers
//! `ΔW`. Non-protein vertices: 0. The field `F n̂(shape)` is not a
//! gradient, so this is a **work** term: it has a delta but no global total.
//! Units: `F` in `k_BT / l_min` (paper: 0.5 – 3).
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
