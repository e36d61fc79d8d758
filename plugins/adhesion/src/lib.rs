//! # minicell-adhesion
//!
//! Step adhesion potential near a flat substrate plus the hard wall
//! (MODEL.md §5d, §3.3; the reference's per-vertex rule, §11 #3, #4):
//!
//! ```text
//! W_ad = −E_ad · #{i : 0 ≤ z_i − z_ad < δz}
//! ```
//!
//! Every vertex counts (proteins and bare membrane alike), without area
//! weighting, so only the moved vertex of a vertex move changes `W_ad`;
//! flips and exchanges never do. A trial position below the plane
//! (`z' < z_ad`) is forbidden (the hard wall; the engine's
//! [`minicell_core::Constraints::wall`] normally rejects it first).
//! Units: `E_ad` in `k_BT` per adhered vertex (paper: 0.5 – 3), `δz` in
//! `l_min` (paper: 1), `z_ad` the plane's height (paper: the bottom apex
//! of the initial dipyramid, −10.724914687230324 for `nshell = 17`).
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
