//! # minicell-volume
//!
//! Volume terms for the closed vesicle:
//!
//! * [`Pressure`] — an osmotic pressure difference, `W_p = −Δp · V`
//!   (`Δp` inside minus outside; positive inflates). Local: the price of a
//!   move is `−Δp δV`.
//! * [`VolumeConstraint`] — a harmonic constraint on the enclosed volume,
//!   `W_V = ½ K_V (V − V₀)²`. Its price needs the global volume `V`, which
//!   the term keeps as incremental state through the commit hook
//!   ([`EnergyTerm::commit`]), so a trial costs O(degree).
//!
//! `V = ⅙ Σ_t r_a · (r_b × r_c)` over the outward-oriented triangles
//! ([`Mesh::volume`]). `V` is linear in each vertex position, so the change
//! of a vertex move comes exactly from the triangles around the moved
//! vertex ([`volume_change_of_move`]) and that of a flip from the
//! tetrahedron of its quadrilateral ([`volume_change_of_flip`]); neither
//! needs patch geometry ([`minicell_core::GeometryLevel::None`]). Protein exchanges move
//! nothing and cost nothing.
//!
//! Units: lengths in `l_min`, `Δp` in `k_BT / l_min³`, `K_V` in
//! `k_BT / l_min⁶`, energies in `k_BT`.
//!
//! ```
//! use minicell_core::{builder, EnergyTerm};
//! use minicell_volume::{Pressure, VolumeConstraint};
//! let mesh = builder::dipyramid(4).unwrap();
//! let v = mesh.volume();
//! assert!((Pressure::new(0.5).unwrap().total(&mesh).unwrap() + 0.5 * v).abs() < 1e-9);
//! let c = VolumeConstraint::new(4.0, v + 0.5).unwrap();
//! assert!((c.total(&mesh).unwrap() - 0.5).abs() < 1e-9); // ½ · 4 · 0.5²
//! ```
#![no_std]
#![deny(missing_docs)]
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

use minicell_core::{BondFlip, Change, Delta, EnergyTerm, Mesh, ParamError, Requirements, Vec3, VertexMove};

/// The volume change when vertex `i` moves to `new`.
///
/// Only the triangles around `i` change; with the origin at the old `r_i`
/// their old tetrahedra vanish and the new ones sum to
/// `⅙ δ · Σ_j (r_j − r_i) × (r_{j+1} − r_i)` over the 1-ring (free of the
/// cancellation of large coordinates).
pub fn volume_change_of_move(mesh: &Mesh, i: usize, new: &Vec3) -> f64 {
    let ri = mesh.position(i);
    let ring = mesh.neighbours(i);
    let d = ring.len();
    let mut s = Vec3::zeros();
    for k in 0..d {
        let a = mesh.position(ring[k] as usize) - ri;
        let b = mesh.position(ring[if k + 1 == d { 0 } else { k + 1 }] as usize) - ri;
        s += a.cross(&b);
    }
    (new - ri).dot(&s) / 6.0
}

/// The volume change of flipping `(i, k) → (m, p)`: the old triangles
/// `(i, p, k)`, `(i, k, m)` become `(p, k, m)`, `(m, i, p)`; with the
/// origin at `r_i` what remains is the signed tetrahedron
/// `⅙ (p − i) · ((k − i) × (m − i))`.
pub fn volume_change_of_flip(mesh: &Mesh, flip: &BondFlip<'_>) -> f64 {
    let [i, k] = flip.old.map(|v| mesh.position(v as usize));
    let [m, p] = flip.new.map(|v| mesh.position(v as usize));
    (p - i).dot(&(k - i).cross(&(m - i))) / 6.0
}

/// The volume change of an accepted change (0 for a protein exchange).
fn volume_change(mesh: &Mesh, change: &Change<'_>) -> f64 {
    match change {
        Change::VertexMove(mv) => volume_change_of_move(mesh, mv.vertex, &mv.new_position),
        Change::BondFlip(f) => volume_change_of_flip(mesh, f),
        _ => 0.0,
    }
}

fn check(name: &'static str, value: f64, ok: bool, allowed: &'static str) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError { name, value, allowed })
    }
}

/// Pressure–volume work of a pressure difference, `W_p = −Δp · V`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pressure {
    dp: f64,
}

impl Pressure {
    /// A pressure difference `dp` (inside minus outside, `k_BT / l_min³`,
    /// finite).
    pub fn new(dp: f64) -> Result<Pressure, ParamError> {
        check("pressure_difference", dp, dp.is_finite(), "a finite number")?;
        Ok(Pressure { dp })
    }

    /// The pressure difference `Δp`.
    pub fn pressure_difference(&self) -> f64 {
        self.dp
    }
}

impl EnergyTerm for Pressure {
    fn name(&self) -> &'static str {
        "pressure"
    }

    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        Delta::energy(-self.dp * volume_change_of_move(mesh, mv.vertex, &mv.new_position))
    }

    #[inline]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        Delta::energy(-self.dp * volume_change_of_flip(mesh, flip))
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(-self.dp * mesh.volume())
    }
}

/// Harmonic constraint on the enclosed volume, `W_V = ½ K_V (V − V₀)²`.
///
/// Holds the current volume `V` as incremental state: a price is
/// `½ K_V δ (2 (V − V₀) + δ)` with `δ` the move's volume change, and
/// [`EnergyTerm::commit`] adds `δ` to `V`. The engine re-syncs `V` from
/// the mesh at the end of every sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeConstraint {
    k: f64,
    v0: f64,
    volume: f64,
}

impl VolumeConstraint {
    /// A constraint of stiffness `k` (`k_BT / l_min⁶`, finite, ≥ 0)
    /// towards the volume `v0` (`l_min³`, finite, > 0). The state is filled
    /// when the engine is built ([`EnergyTerm::sync`]).
    pub fn new(k: f64, v0: f64) -> Result<VolumeConstraint, ParamError> {
        check("volume_stiffness", k, k >= 0.0 && k.is_finite(), "a finite number >= 0")?;
        check("target_volume", v0, v0 > 0.0 && v0.is_finite(), "a finite number > 0")?;
        Ok(VolumeConstraint {
            k,
            v0,
            volume: f64::NAN,
        })
    }

    /// A constraint towards the reduced volume `v = V₀ / (4π R_A³ / 3)`
    /// (finite, in `(0, 1]`) at the area `area` of the vesicle
    /// (`R_A = sqrt(area / 4π)`). The target is fixed: with a free area the
    /// reduced volume itself is not held.
    pub fn with_reduced_volume(k: f64, v: f64, area: f64) -> Result<VolumeConstraint, ParamError> {
        check("reduced_volume", v, v > 0.0 && v <= 1.0, "a number in (0, 1]")?;
        check("area", area, area > 0.0 && area.is_finite(), "a finite number > 0")?;
        let pi = core::f64::consts::PI;
        let r2 = area / (4.0 * pi);
        VolumeConstraint::new(k, v * 4.0 / 3.0 * pi * r2 * libm::sqrt(r2))
    }

    /// The stiffness `K_V`.
    pub fn stiffness(&self) -> f64 {
        self.k
    }

    /// The target volume `V₀`.
    pub fn target_volume(&self) -> f64 {
        self.v0
    }

    /// The tracked volume (NaN before the first sync).
    pub fn volume(&self) -> f64 {
        self.volume
    }

    #[inline]
    fn price(&self, dv: f64) -> Delta {
        Delta::energy(0.5 * self.k * dv * (2.0 * (self.volume - self.v0) + dv))
    }
}

impl EnergyTerm for VolumeConstraint {
    fn name(&self) -> &'static str {
        "volume_constraint"
    }

    fn requirements(&self) -> Requirements {
        // the price depends on the enclosed volume
        Requirements {
            global: true,
            ..Requirements::NONE
        }
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.price(volume_change_of_move(mesh, mv.vertex, &mv.new_position))
    }

    #[inline]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.price(volume_change_of_flip(mesh, flip))
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        let d = mesh.volume() - self.v0;
        Some(0.5 * self.k * d * d)
    }

    #[inline]
    fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
        self.volume += volume_change(mesh, change);
    }

    fn sync(&mut self, mesh: &Mesh) {
        self.volume = mesh.volume();
    }

    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        let v = mesh.volume();
        let d = self.volume - v;
        // NaN (a never-synced state) stays NaN
        (if d < 0.0 { -d } else { d }) / v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_validated() {
        assert!(Pressure::new(f64::NAN).is_err());
        assert_eq!(Pressure::new(-2.0).unwrap().pressure_difference(), -2.0);
        assert!(VolumeConstraint::new(-1.0, 10.0).is_err());
        assert!(VolumeConstraint::new(1.0, 0.0).is_err());
        assert!(VolumeConstraint::with_reduced_volume(1.0, 1.5, 10.0).is_err());
        assert!(VolumeConstraint::with_reduced_volume(1.0, 0.7, -1.0).is_err());
    }

    #[test]
    fn a_reduced_volume_of_one_is_the_sphere_of_that_area() {
        let (r, pi) = (3.0f64, core::f64::consts::PI);
        let c = VolumeConstraint::with_reduced_volume(1.0, 1.0, 4.0 * pi * r * r).unwrap();
        assert!((c.target_volume() - 4.0 / 3.0 * pi * r * r * r).abs() < 1e-9);
    }
}
