//! # minicell-area
//!
//! Area terms for the vesicle membrane:
//!
//! * [`AreaConstraint`] — a harmonic constraint on the **total** area,
//!   `W_A = ½ K_A (A − A₀)²`. Its price needs the global area `A`, which
//!   the term keeps as incremental state through the commit hook
//!   ([`EnergyTerm::commit`]), so a trial costs O(1) on top of the patch
//!   geometry the engine computes anyway.
//! * [`Stretching`] — a **local** area-stretching energy on every vertex,
//!   `W_s = ½ K_s Σ_i (A_i − a₀)² / a₀`: each vertex's area is held near
//!   `a₀`, so the membrane resists local dilation and compression, not only
//!   a change of its total area.
//!
//! The area is the sum of the vertex areas `A = Σ_i A_i` of the core's
//! geometry (the mixed cotangent areas of [`minicell_core::geometry`], which
//! add up to the sum of the triangle areas). A vertex move changes the areas
//! of the moved vertex and its 1-ring, a flip those of the four vertices of
//! its quadrilateral; both terms read exactly these from the patch
//! ([`GeometryLevel::Patch`]). Protein exchanges move nothing and cost
//! nothing.
//!
//! Units: lengths in `l_min`, `K_A` in `k_BT / l_min⁴`, `K_s` in
//! `k_BT / l_min²`, areas in `l_min²`, energies in `k_BT`.
//!
//! ```
//! use minicell_area::AreaConstraint;
//! use minicell_core::{builder, EnergyTerm};
//! let mesh = builder::dipyramid(4).unwrap();
//! let a = mesh.total_area();
//! let t = AreaConstraint::new(2.0, a - 1.0).unwrap();
//! assert!((t.total(&mesh).unwrap() - 1.0).abs() < 1e-9); // ½ · 2 · 1²
//! ```
#![no_std]
#![deny(missing_docs)]
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

use minicell_core::{
    BondFlip, Change, Delta, EnergyTerm, GeometryLevel, Mesh, ParamError, PatchVertex, Requirements, VertexMove,
};

/// The area change `Σ (A_i' − A_i)` of a patch: every vertex whose area
/// changes is in it.
#[inline]
pub fn patch_area_change(patch: &[PatchVertex]) -> f64 {
    patch.iter().map(|pv| pv.new.area - pv.old.area).sum()
}

/// The total area `Σ_i A_i` from the mesh's cached vertex geometry.
pub fn vertex_area_sum(mesh: &Mesh) -> f64 {
    (0..mesh.n_vertices()).map(|i| mesh.vertex_geometry(i).area).sum()
}

const PATCH: Requirements = Requirements {
    vertex_move: GeometryLevel::Patch,
    flip: GeometryLevel::Patch,
    noise: false,
    global: false,
};

fn check(name: &'static str, value: f64, ok: bool, allowed: &'static str) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError { name, value, allowed })
    }
}

/// Harmonic constraint on the total area, `W_A = ½ K_A (A − A₀)²`.
///
/// Holds the current area `A` as incremental state: a price is
/// `½ K_A δ (2 (A − A₀) + δ)` with `δ` the patch's area change, and
/// [`EnergyTerm::commit`] adds `δ` to `A`. The engine re-syncs `A` from the
/// mesh at the end of every sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaConstraint {
    k: f64,
    a0: f64,
    /// `Σ_i A_i` of the mesh the term was last synced with, plus the
    /// committed changes since.
    area: f64,
}

impl AreaConstraint {
    /// A constraint of stiffness `k` (`k_BT / l_min⁴`, finite, ≥ 0) towards
    /// the area `a0` (`l_min²`, finite, > 0). The state is filled when the
    /// engine is built ([`EnergyTerm::sync`]).
    pub fn new(k: f64, a0: f64) -> Result<AreaConstraint, ParamError> {
        check("area_stiffness", k, k >= 0.0 && k.is_finite(), "a finite number >= 0")?;
        check("target_area", a0, a0 > 0.0 && a0.is_finite(), "a finite number > 0")?;
        Ok(AreaConstraint { k, a0, area: f64::NAN })
    }

    /// The stiffness `K_A`.
    pub fn stiffness(&self) -> f64 {
        self.k
    }

    /// The target area `A₀`.
    pub fn target_area(&self) -> f64 {
        self.a0
    }

    /// The tracked total area (NaN before the first sync).
    pub fn area(&self) -> f64 {
        self.area
    }

    #[inline]
    fn price(&self, da: f64) -> Delta {
        Delta::energy(0.5 * self.k * da * (2.0 * (self.area - self.a0) + da))
    }
}

impl EnergyTerm for AreaConstraint {
    fn name(&self) -> &'static str {
        "area_constraint"
    }

    fn requirements(&self) -> Requirements {
        // the price depends on the total area
        Requirements { global: true, ..PATCH }
    }

    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.price(patch_area_change(mv.patch))
    }

    #[inline]
    fn bond_flip(&self, _mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.price(patch_area_change(flip.patch))
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        let d = vertex_area_sum(mesh) - self.a0;
        Some(0.5 * self.k * d * d)
    }

    #[inline]
    fn commit(&mut self, _mesh: &Mesh, change: &Change<'_>) {
        match change {
            Change::VertexMove(mv) => self.area += patch_area_change(mv.patch),
            Change::BondFlip(f) => self.area += patch_area_change(f.patch),
            _ => {}
        }
    }

    fn sync(&mut self, mesh: &Mesh) {
        self.area = vertex_area_sum(mesh);
    }

    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        let a = vertex_area_sum(mesh);
        let d = self.area - a;
        // NaN (a never-synced state) stays NaN
        (if d < 0.0 { -d } else { d }) / a
    }
}

/// Local area stretching, `W_s = ½ K_s Σ_i (A_i − a₀)² / a₀`.
///
/// Purely local: a price sums the change of `(A_i − a₀)²` over the patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stretching {
    k: f64,
    a0: f64,
}

impl Stretching {
    /// A stretching modulus `k` (`k_BT / l_min²`, finite, ≥ 0) around the
    /// preferred vertex area `a0` (`l_min²`, finite, > 0).
    pub fn new(k: f64, a0: f64) -> Result<Stretching, ParamError> {
        check(
            "stretching_modulus",
            k,
            k >= 0.0 && k.is_finite(),
            "a finite number >= 0",
        )?;
        check(
            "stretching_vertex_area",
            a0,
            a0 > 0.0 && a0.is_finite(),
            "a finite number > 0",
        )?;
        Ok(Stretching { k, a0 })
    }

    /// A stretching term whose preferred vertex area is the mean vertex
    /// area of `mesh` (`A / N`).
    pub fn at_mean_area_of(k: f64, mesh: &Mesh) -> Result<Stretching, ParamError> {
        Stretching::new(k, vertex_area_sum(mesh) / mesh.n_vertices() as f64)
    }

    /// The modulus `K_s`.
    pub fn modulus(&self) -> f64 {
        self.k
    }

    /// The preferred vertex area `a₀`.
    pub fn vertex_area(&self) -> f64 {
        self.a0
    }

    /// `½ K_s (A − a₀)² / a₀` of one vertex of area `a`.
    #[inline]
    pub fn vertex_energy(&self, a: f64) -> f64 {
        let d = a - self.a0;
        0.5 * self.k * d * d / self.a0
    }

    #[inline]
    fn patch_delta(&self, patch: &[PatchVertex]) -> Delta {
        Delta::energy(
            patch
                .iter()
                .map(|pv| self.vertex_energy(pv.new.area) - self.vertex_energy(pv.old.area))
                .sum(),
        )
    }
}

impl EnergyTerm for Stretching {
    fn name(&self) -> &'static str {
        "stretching"
    }

    fn requirements(&self) -> Requirements {
        PATCH
    }

    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.patch_delta(mv.patch)
    }

    #[inline]
    fn bond_flip(&self, _mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.patch_delta(flip.patch)
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(
            (0..mesh.n_vertices())
                .map(|i| self.vertex_energy(mesh.vertex_geometry(i).area))
                .sum(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_validated() {
        assert!(AreaConstraint::new(-1.0, 10.0).is_err());
        assert!(AreaConstraint::new(f64::NAN, 10.0).is_err());
        assert!(AreaConstraint::new(1.0, 0.0).is_err());
        assert!(AreaConstraint::new(1.0, f64::INFINITY).is_err());
        assert_eq!(AreaConstraint::new(1.0, 10.0).unwrap().target_area(), 10.0);
        assert!(Stretching::new(-1.0, 1.0).is_err());
        assert!(Stretching::new(1.0, -1.0).is_err());
        assert_eq!(Stretching::new(3.0, 1.5).unwrap().modulus(), 3.0);
    }

    #[test]
    fn vertex_areas_add_up_to_the_triangle_areas() {
        let m = minicell_core::builder::dipyramid(5).unwrap();
        let (a, b) = (vertex_area_sum(&m), m.total_area());
        assert!((a - b).abs() < 1e-10 * b, "{a} vs {b}");
    }

    #[test]
    fn an_unsynced_constraint_reports_a_stale_state() {
        let m = minicell_core::builder::dipyramid(3).unwrap();
        let mut t = AreaConstraint::new(1.0, 10.0).unwrap();
        assert!(t.state_deviation(&m).is_nan());
        t.sync(&m);
        assert_eq!(t.state_deviation(&m), 0.0);
    }
}
