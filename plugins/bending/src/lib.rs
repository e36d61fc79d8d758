//! # minicell-bending
//!
//! Discrete Helfrich bending energy with spontaneous curvature on protein
//! vertices (MODEL.md §5a):
//!
//! ```text
//! W_b = κ Σ_i e_i,    e_i = ½ A_i (C_i − c_i)²
//! ```
//!
//! * `C_i = C_1 + C_2` is the discrete total curvature of the cotangent
//!   formula (`2/R` on a sphere, positive on convex regions), `A_i` the mixed
//!   vertex area without obtuse correction — both computed by the core
//!   ([`minicell_core::geometry`]).
//! * `c_i` is the vertex's spontaneous curvature: `c0` on protein vertices
//!   (paper: `c0 = 1`), 0 elsewhere. The preferred **mean** curvature is
//!   therefore `c0/2` (MODEL.md §11 #1): `c0 = 1` favours spheres of radius 2.
//! * Units: `κ` in `k_BT` (paper: 20); energies in `k_BT`.
//!
//! Locality: a vertex move of `i` changes `e_i` and `e_j` for `j` in the
//! 1-ring; a flip changes the four quadrilateral vertices; an exchange
//! changes `c` of its two vertices. The core hands over exactly these.
//!
//! Robustness: a trial state whose curvature cannot be evaluated (vertex
//! area ≤ 0 or a non-finite curvature) is **forbidden**, never priced as 0.
//! With the bond window `[1, 1.7]` this does not occur in practice.
//!
//! ```
//! use minicell_bending::Bending;
//! use minicell_core::{builder, EnergyTerm};
//! let mesh = builder::dipyramid(17).unwrap();
//! let wb = Bending::new(20.0).unwrap().total(&mesh).unwrap();
//! assert!((wb - 3576.999).abs() < 1e-3); // MODEL.md §10.2
//! ```
#![no_std]
#![deny(missing_docs)]

use minicell_core::{
    BondFlip, Delta, EnergyTerm, GeometryLevel, Mesh, ParamError, PatchVertex, ProteinExchange, Requirements,
    VertexGeom, VertexMove,
};

/// The Helfrich bending term with rigidity `κ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bending {
    kappa: f64,
}

impl Bending {
    /// A bending term with rigidity `kappa` (`k_BT`, finite, ≥ 0).
    pub fn new(kappa: f64) -> Result<Bending, ParamError> {
        if !(kappa >= 0.0 && kappa.is_finite()) {
            return Err(ParamError {
                name: "bending_rigidity",
                value: kappa,
                allowed: "a finite number >= 0",
            });
        }
        Ok(Bending { kappa })
    }

    /// The bending rigidity `κ`.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// `e = ½ A (C − c)²` of one vertex (without the factor `κ`).
    #[inline]
    pub fn vertex_energy(geom: &VertexGeom, c: f64) -> f64 {
        let d = geom.curvature - c;
        0.5 * geom.area * d * d
    }

    /// `κ e_i` of vertex `i` in the current state.
    pub fn energy_of(&self, mesh: &Mesh, i: usize) -> f64 {
        self.kappa * Self::vertex_energy(mesh.vertex_geometry(i), mesh.spontaneous_curvature(i))
    }

    #[inline]
    fn patch_delta(&self, mesh: &Mesh, patch: &[PatchVertex]) -> Delta {
        let mut d = 0.0;
        for pv in patch {
            if !(pv.new.area > 0.0 && pv.new.curvature.is_finite()) {
                return Delta::FORBIDDEN;
            }
            let c = mesh.spontaneous_curvature(pv.index as usize);
            d += Self::vertex_energy(&pv.new, c) - Self::vertex_energy(&pv.old, c);
        }
        Delta::energy(self.kappa * d)
    }
}

impl EnergyTerm for Bending {
    fn name(&self) -> &'static str {
        "bending"
    }

    fn requirements(&self) -> Requirements {
        Requirements {
            vertex_move: GeometryLevel::Patch,
            flip: GeometryLevel::Patch,
        }
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.patch_delta(mesh, mv.patch)
    }

    #[inline]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.patch_delta(mesh, flip.patch)
    }

    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        let gf = mesh.vertex_geometry(ex.from);
        let gt = mesh.vertex_geometry(ex.to);
        let before = Self::vertex_energy(gf, mesh.spontaneous_curvature(ex.from))
            + Self::vertex_energy(gt, mesh.spontaneous_curvature(ex.to));
        let after = Self::vertex_energy(gf, 0.0) + Self::vertex_energy(gt, ex.c);
        Delta::energy(self.kappa * (after - before))
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        let mut s = 0.0;
        for i in 0..mesh.n_vertices() {
            s += Self::vertex_energy(mesh.vertex_geometry(i), mesh.spontaneous_curvature(i));
        }
        Some(self.kappa * s)
    }
}
