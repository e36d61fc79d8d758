//! # minicell-adhesion
//!
//! Step adhesion potential near a flat substrate plus the hard wall
//! (MODEL.md §5d, §3.3; the reference's per-vertex rule, §11 #3, #4):
//!
//! ```text
//! W_ad  = −E_ad · N_ad,        N_ad = #{i : 0 ≤ z_i − z_ad < δz}
//! ΔW_ad = −E_ad ([0 ≤ z_i' − z_ad < δz] − [0 ≤ z_i − z_ad < δz])
//! ```
//!
//! * **Per vertex, not per area**: every vertex in the band counts once
//!   (proteins and bare membrane alike); vertex areas, flips and neighbour
//!   moves do not affect `W_ad`. (The paper writes an area integral but
//!   defines it node-wise; the reference counts vertices. The mean vertex
//!   area of the initial mesh is `A/N ≈ 1.25`.)
//! * The band is half open: the plane itself (`z = z_ad`) counts, the upper
//!   edge (`z − z_ad = δz`) does not — the reference's strict `<`.
//! * Hard wall: a trial position below the plane (`z' < z_ad`) is
//!   **forbidden** ([`Delta::FORBIDDEN`]). The engine's
//!   [`minicell_core::Constraints::wall`] (set it to `z_ad`) normally
//!   rejects such a move first, as an invalid trial; the term's own check
//!   keeps the rule when the engine has no wall.
//! * Units: `E_ad` in `k_BT` per adhered vertex (paper: 0.5 – 3), `δz` in
//!   `l_min` (paper: 1), `z_ad` the plane's height in `l_min` (paper: the
//!   bottom apex of the initial dipyramid, −10.724914687230324 for
//!   `nshell = 17`; [`minicell_core::builder::dipyramid_bottom`]).
//!
//! Locality: only the moved vertex of a vertex move matters, so the term
//! needs no geometry ([`Requirements::NONE`]); flips and protein exchanges
//! are free.
//!
//! ## Validation (tests in `tests/`)
//!
//! The initial dipyramid of every `nshell` has `N_ad = 6` (the apex and
//! the lowest ring, 0.631 above the plane; the next ring is at 1.262); a
//! mesh pressed flat into the band has `W_ad = −E_ad N` (and a stretched one
//! the same: no area weighting); band edges and signs by hand;
//! invariance under horizontal translations and rotations about z;
//! local-vs-global (proptest, 1024 cases for vertex moves aimed at the band
//! edges, `E_ad` up to 20, `δz ∈ [0.2, 4]`, with and without the engine
//! wall; 128 cases for flips and exchanges); the running sum of a
//! 10⁴-move accepted trajectory.
//!
//! ```
//! use minicell_adhesion::Adhesion;
//! use minicell_core::{builder, EnergyTerm};
//! let mesh = builder::dipyramid(17).unwrap();
//! let ad = Adhesion::new(3.0, builder::dipyramid_bottom(17), 1.0).unwrap();
//! assert_eq!(ad.adhered_count(&mesh), 6); // MODEL.md §10.3
//! assert_eq!(ad.total(&mesh), Some(-18.0));
//! ```
#![no_std]
#![deny(missing_docs)]
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

use minicell_core::{Delta, EnergyTerm, Mesh, ParamError, Requirements, VertexMove};

/// The adhesion term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adhesion {
    strength: f64,
    z_ad: f64,
    cutoff: f64,
}

impl Adhesion {
    /// Adhesion of strength `strength` (`E_ad ≥ 0`) within `cutoff`
    /// (`δz > 0`) above the plane `z = z_ad`.
    pub fn new(strength: f64, z_ad: f64, cutoff: f64) -> Result<Adhesion, ParamError> {
        if !(strength >= 0.0 && strength.is_finite()) {
            return Err(ParamError {
                name: "adhesion_strength",
                value: strength,
                allowed: "a finite number >= 0",
            });
        }
        if !z_ad.is_finite() {
            return Err(ParamError {
                name: "z_ad",
                value: z_ad,
                allowed: "a finite height",
            });
        }
        if !(cutoff > 0.0 && cutoff.is_finite()) {
            return Err(ParamError {
                name: "adhesion_cutoff",
                value: cutoff,
                allowed: "a finite number > 0",
            });
        }
        Ok(Adhesion { strength, z_ad, cutoff })
    }

    /// Changes `E_ad`, `z_ad` and `δz` together (validated as in [`Adhesion::new`]).
    pub fn set(&mut self, strength: f64, z_ad: f64, cutoff: f64) -> Result<(), ParamError> {
        *self = Adhesion::new(strength, z_ad, cutoff)?;
        Ok(())
    }

    /// `E_ad`.
    pub fn strength(&self) -> f64 {
        self.strength
    }

    /// Height of the substrate plane.
    pub fn z_ad(&self) -> f64 {
        self.z_ad
    }

    /// Range `δz` of the potential.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// True if a vertex at height `z` is adhered (`0 ≤ z − z_ad < δz`).
    #[inline]
    pub fn is_adhered(&self, z: f64) -> bool {
        let h = z - self.z_ad;
        (0.0..self.cutoff).contains(&h)
    }

    /// Number of adhered vertices `N_ad`.
    pub fn adhered_count(&self, mesh: &Mesh) -> usize {
        mesh.positions().iter().filter(|p| self.is_adhered(p.z)).count()
    }

    /// Adhered area `A_ad = Σ_{adhered} A_i` (MODEL.md §8 item 7).
    pub fn adhered_area(&self, mesh: &Mesh) -> f64 {
        (0..mesh.n_vertices())
            .filter(|&i| self.is_adhered(mesh.position(i).z))
            .map(|i| mesh.vertex_geometry(i).area)
            .sum()
    }
}

impl EnergyTerm for Adhesion {
    fn name(&self) -> &'static str {
        "adhesion"
    }

    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }

    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let z_new = mv.new_position.z;
        if z_new < self.z_ad {
            return Delta::FORBIDDEN;
        }
        let change = self.is_adhered(z_new) as i32 - self.is_adhered(mv.old_position.z) as i32;
        Delta::energy(-self.strength * change as f64)
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(-self.strength * self.adhered_count(mesh) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_is_half_open() {
        let t = Adhesion::new(1.0, -2.0, 0.5).unwrap();
        assert!(t.is_adhered(-2.0));
        assert!(t.is_adhered(-1.75));
        assert!(!t.is_adhered(-1.5));
        assert!(!t.is_adhered(-2.25));
        assert_eq!((t.strength(), t.z_ad(), t.cutoff()), (1.0, -2.0, 0.5));
    }

    #[test]
    fn needs_no_geometry() {
        assert_eq!(Adhesion::new(1.0, 0.0, 1.0).unwrap().requirements(), Requirements::NONE);
    }
}
