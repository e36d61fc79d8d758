//! # minicell-bending
//!
//! Discrete Helfrich bending energy with spontaneous curvature on protein
//! vertices (MODEL.md §5a):
//!
//! ```text
//! W_b = κ Σ_i e_i,    e_i = ½ A_i (C_i − c_i)²
//! ```
//!
//! the discretisation of `W_b = (κ/2) ∫ (C₁ + C₂ − C₀)² dA`.
//!
//! * `C_i = σ_i |h_i| / A_i` is the discrete total curvature `C₁ + C₂` of
//!   the cotangent formula, `h_i = Σ_j w_ij (r_j − r_i)`,
//!   `w_ij = ½ (cot α_ij + cot β_ij)`; `σ_i = +1` when `h_i` points into the
//!   vesicle, so `C_i > 0` on convex regions and `C_i = 2/R` on a sphere of
//!   radius `R`. `A_i = ¼ Σ_j w_ij |r_j − r_i|²` is the mixed ("Voronoi")
//!   vertex area without obtuse correction; `Σ_i A_i` is the total area. Both
//!   are computed by the core ([`minicell_core::geometry`]) once per trial.
//! * `c_i` is the vertex's spontaneous curvature: `c0` on protein vertices
//!   (paper: `c0 = 1`), 0 elsewhere. The term compares it with `C₁ + C₂`, so
//!   the preferred **mean** curvature is `c0/2` (MODEL.md §11 #1): `c0 = 1`
//!   favours spheres of radius 2, and `c0 > 0` favours outward bulges.
//! * Units: lengths in `l_min`, `κ` in `k_BT` (paper: 20), `c` in
//!   `1/l_min`; energies in `k_BT`.
//!
//! ## Locality
//!
//! `e_i` depends on `r_i`, the positions of the 1-ring and (through `σ_i`)
//! the normals of the triangles around `i`. A vertex move of `i` changes
//! exactly `e_i` and `e_j` for `j` in the 1-ring ([`GeometryLevel::Patch`]);
//! a flip `(i, k) → (m, p)` changes exactly `e_i, e_k, e_m, e_p`; a protein
//! exchange changes `c` (not the geometry) of its two vertices. The core
//! hands over exactly these.
//!
//! ## Robustness
//!
//! A trial state whose curvature cannot be evaluated (`A_i ≤ 0`, or a
//! non-finite `A_i` or `C_i`) is **forbidden** ([`Delta::FORBIDDEN`]), never
//! priced as 0. Inside a valid engine configuration it cannot occur: every
//! distance lies in `[l_min, l_max]` with `l_max < √3 l_min`, so every
//! triangle angle difference stays below 90° and each triangle adds
//! `R_c² sin θ_i cos(θ_x − θ_y) / 2 > 0` to `A_i` (`R_c` its circumradius).
//! Very obtuse 1-rings (relaxed, rough meshes) are priced normally.
//!
//! ## Protein exchange
//!
//! The optional protein-exchange move (`MoveParams::exchanges_per_vertex`,
//! off by default) moves a protein's label and `c` to a bonded bare vertex;
//! this term prices it as `κ [e_from(c = 0) + e_to(c) − e_from(c) − e_to(0)]`
//! from the unchanged geometry. The proposal is symmetric (a uniformly drawn
//! bond; the reverse exchange draws the same bond) and is accepted with the
//! Metropolis rule on the full conservative change (bending + binding), so
//! it obeys detailed balance with respect to `exp(−W_b − W_d − W_ad)`: it
//! changes the **kinetics** — how fast proteins rearrange per MC sweep, so
//! MC times are no longer comparable with the reference code's — but **not
//! the equilibrium** of the conservative terms. (With the active force or
//! shear on there is no equilibrium to preserve; the exchange then only
//! speeds up the rearrangement.)
//!
//! ## Validation (tests in `tests/`)
//!
//! MODEL.md §10.2, `κ = 20`:
//!
//! | configuration | `W_b` |
//! |---|---|
//! | dipyramid `nshell = 17`, `c ≡ 0` | 3576.999 |
//! | dipyramid `nshell = 17`, `c ≡ 1` | 15533.23 |
//! | icosphere `f = 12` (`N = 1442`), `c ≡ 0` | 501.58 (`W_b / 8πκ = 0.9979`) |
//! | dipyramid projected on a sphere, `c ≡ 0`, any radius | 501.33 |
//! | same, `R = 12`, `c ≡ 1` | 12533.0 (continuum 12566.4) |
//!
//! Convergence on icospheres of frequency `f` (`N = 10 f² + 2`) towards the
//! continuum value `8πκ = 502.6548` (radius-independent):
//!
//! | `f` | `N` | `W_b` | `(W_b − 8πκ) / 8πκ` |
//! |---:|---:|---:|---:|
//! | 1 | 12 | 382.9817 | −2.381e−1 |
//! | 2 | 42 | 466.6373 | −7.165e−2 |
//! | 3 | 92 | 486.1254 | −3.288e−2 |
//! | 4 | 162 | 493.2280 | −1.875e−2 |
//! | 6 | 362 | 498.4123 | −8.440e−3 |
//! | 8 | 642 | 500.2555 | −4.773e−3 |
//! | 12 | 1442 | 501.5838 | −2.131e−3 |
//! | 16 | 2562 | 502.0514 | −1.201e−3 |
//! | 24 | 5762 | 502.3863 | −5.343e−4 |
//! | 32 | 10242 | 502.5037 | −3.007e−4 |
//!
//! The error shrinks monotonically and like `1/N`: `N · |error| ≈ 3.1`
//! from `f = 4` on. Also tested: scale invariance for `c ≡ 0`, invariance
//! under rotations and translations, `C_i ≈ 2/R > 0` on spheres (within 2 %),
//! agreement of `A_i`, `C_i` and the total with an independent
//! implementation of the formulas, and local-vs-global (proptest, 256 cases
//! each) for vertex moves, flips and protein exchanges on irregular meshes
//! with `κ` up to 1000 and `|c0|` up to 3, plus the running sum of a
//! 10⁴-move accepted trajectory.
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
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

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
            noise: false,
            global: false,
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

#[cfg(test)]
mod tests {
    use super::*;
    use minicell_core::{builder, vec3};

    #[test]
    fn parameters_are_validated() {
        assert!(Bending::new(-1.0).is_err());
        assert!(Bending::new(f64::NAN).is_err());
        assert!(Bending::new(f64::INFINITY).is_err());
        assert_eq!(Bending::new(0.0).unwrap().kappa(), 0.0);
        assert_eq!(Bending::new(20.0).unwrap().kappa(), 20.0);
    }

    #[test]
    fn vertex_energy_is_half_area_times_squared_mismatch() {
        let g = VertexGeom {
            area: 1.5,
            curvature: 0.4,
            normal: vec3(0.0, 0.0, 1.0),
        };
        assert!((Bending::vertex_energy(&g, 1.0) - 0.5 * 1.5 * 0.36).abs() < 1e-15);
        assert_eq!(Bending::vertex_energy(&g, 0.4), 0.0);
    }

    #[test]
    fn needs_the_whole_patch_and_sums_vertex_energies() {
        let t = Bending::new(20.0).unwrap();
        assert_eq!(t.requirements().vertex_move, GeometryLevel::Patch);
        assert_eq!(t.requirements().flip, GeometryLevel::Patch);
        let m = builder::dipyramid(3).unwrap();
        let s: f64 = (0..m.n_vertices()).map(|i| t.energy_of(&m, i)).sum();
        assert!((s - t.total(&m).unwrap()).abs() < 1e-12 * s);
    }
}
