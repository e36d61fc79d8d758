//! # minicell-shear
//!
//! Tangential shear-flow force growing linearly with height (MODEL.md §5e):
//!
//! ```text
//! t_i    = n̂ × (v̂ × n̂) = v̂ − (v̂·n̂) n̂          (not normalised: |t| = sin∠(v̂, n̂))
//! F_sh_i = [a (z_i' − z_ad) + b] t_i
//! ΔW_s   = −F_sh_i · δr
//! ```
//!
//! for a trial move of **every** vertex (protein or not).
//!
//! * `n̂` is the outward vertex normal of MODEL.md §5.0 (unweighted sum of
//!   unit face normals) of the **post-move** geometry by default
//!   ([`NormalTiming::PostMove`], MODEL.md §11 #7), or the cached pre-move
//!   one ([`NormalTiming::PreMove`]). `t_i` does not depend on the sign of
//!   `n̂`; it is tangential (`t · n̂ = 0`) and vanishes where the normal is
//!   parallel to the flow.
//! * The magnitude uses the **trial** height `z'` (§11 #9): the force is
//!   zero on the substrate (`z' = z_ad`, with `b = 0`) and grows linearly
//!   with height (a linear far-field profile), always pointing downstream
//!   along `+t` because `z ≥ z_ad` and `a, b ≥ 0`.
//! * `v̂` is the horizontal far-field flow direction, normalised here for any
//!   angle (§11 #10; the reference mis-normalises oblique flows). Reverse
//!   the flow through `v̂`, not through the sign of `a`: `a < 0` and `b < 0`
//!   are rejected.
//! * A **work** term ([`Delta::work`] only, no global total): the force is
//!   not a gradient. A move `δ` followed by `−δ` leaves the O(s²) remainder
//!   `−(F_sh(z', n̂_fwd) − F_sh(z, n̂_back)) · δ`. Flips and exchanges are
//!   free.
//! * Units: `a` in `k_BT / l_min²` (paper: 0.005 – 0.012), `b` in
//!   `k_BT / l_min` (paper: 0), heights in `l_min` from `z_ad`; work in `k_BT`.
//!
//! ## Validation (tests in `tests/`)
//!
//! Against an independent evaluation with the normal recomputed from the
//! moved mesh (proptest, 256 cases, both timings, any flow angle, `a` up to
//! 0.1, `b` up to 1, to 1e-14); exactly zero work for moves ending at
//! `z' = z_ad`; the forward-then-back remainder against its formula and its
//! O(s²) scaling; `t · n̂ = 0`, `|t| = sin∠(v̂, n̂)`; invariance under a joint
//! rotation of configuration and flow about z; zero work for moves along
//! the normal of a flat patch; a hand-computed tangential move on a
//! dipyramid face (`−a h cos 36° δ`); a rigid translation of a regular
//! octahedron (`−4 a R δ` along the flow, 0 across it); zero price of
//! flips and exchanges.
//!
//! ```
//! use minicell_core::{builder, vec3, EnergyTerm};
//! use minicell_shear::Shear;
//! let mesh = builder::dipyramid(6).unwrap();
//! let z_ad = builder::dipyramid_bottom(6);
//! let s = Shear::new(0.01, 0.0, vec3(2.0, 0.0, 0.0), z_ad).unwrap();
//! assert_eq!(s.direction(), vec3(1.0, 0.0, 0.0));
//! assert!(s.total_force(&mesh).x > 0.0); // pushes downstream
//! assert!(s.total(&mesh).is_none());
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

/// The shear-flow term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shear {
    a: f64,
    b: f64,
    dir: Vec3,
    z_ad: f64,
    timing: NormalTiming,
}

fn horizontal_unit(d: Vec3) -> Result<Vec3, ParamError> {
    let h = Vec3::new(d.x, d.y, 0.0);
    let n = libm::sqrt(h.dot(&h));
    if !(n > 0.0 && n.is_finite()) {
        return Err(ParamError {
            name: "shear_direction",
            value: n,
            allowed: "a finite horizontal vector of non-zero length",
        });
    }
    Ok(h / n)
}

impl Shear {
    /// Shear of gradient `a ≥ 0` and offset `b ≥ 0` along the horizontal
    /// direction `direction` (its z component is ignored; must be non-zero),
    /// with heights measured from the substrate `z_ad`.
    pub fn new(a: f64, b: f64, direction: Vec3, z_ad: f64) -> Result<Shear, ParamError> {
        if !(a >= 0.0 && a.is_finite()) {
            return Err(ParamError {
                name: "shear_rate",
                value: a,
                allowed: "a finite number >= 0 (reverse the flow through the direction)",
            });
        }
        if !(b >= 0.0 && b.is_finite()) {
            return Err(ParamError {
                name: "shear_offset",
                value: b,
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
        Ok(Shear {
            a,
            b,
            dir: horizontal_unit(direction)?,
            z_ad,
            timing: NormalTiming::PostMove,
        })
    }

    /// Chooses which normal prices a move.
    pub fn with_normal(mut self, timing: NormalTiming) -> Self {
        self.timing = timing;
        self
    }

    /// Changes the flow direction (normalised; must be horizontal non-zero).
    pub fn set_direction(&mut self, direction: Vec3) -> Result<(), ParamError> {
        self.dir = horizontal_unit(direction)?;
        Ok(())
    }

    /// Changes the gradient `a`, offset `b` and reference height `z_ad`
    /// (validated as in [`Shear::new`]), keeping the direction.
    pub fn set_profile(&mut self, a: f64, b: f64, z_ad: f64) -> Result<(), ParamError> {
        *self = Shear::new(a, b, self.dir, z_ad)?.with_normal(self.timing);
        Ok(())
    }

    /// The unit flow direction `v̂`.
    pub fn direction(&self) -> Vec3 {
        self.dir
    }

    /// The gradient `a`.
    pub fn rate(&self) -> f64 {
        self.a
    }

    /// The offset `b`.
    pub fn offset(&self) -> f64 {
        self.b
    }

    /// The substrate height heights are measured from.
    pub fn z_ad(&self) -> f64 {
        self.z_ad
    }

    /// `[a (z − z_ad) + b] (v̂ − (v̂·n̂) n̂)` for a vertex at height `z` with
    /// normal `n`.
    #[inline]
    pub fn force_at(&self, z: f64, n: &Vec3) -> Vec3 {
        let t = self.dir - n * self.dir.dot(n);
        t * (self.a * (z - self.z_ad) + self.b)
    }

    /// Shear force on vertex `i` in the current geometry.
    pub fn force_on(&self, mesh: &Mesh, i: usize) -> Vec3 {
        self.force_at(mesh.position(i).z, &mesh.vertex_geometry(i).normal)
    }

    /// Total shear force `Σ_i F_sh_i` (MODEL.md §8 item 4).
    pub fn total_force(&self, mesh: &Mesh) -> Vec3 {
        let mut s = Vec3::zeros();
        for i in 0..mesh.n_vertices() {
            s += self.force_on(mesh, i);
        }
        s
    }

    /// Largest per-vertex shear force magnitude.
    pub fn max_force(&self, mesh: &Mesh) -> f64 {
        (0..mesh.n_vertices())
            .map(|i| {
                let f = self.force_on(mesh, i);
                libm::sqrt(f.dot(&f))
            })
            .fold(0.0, f64::max)
    }
}

impl EnergyTerm for Shear {
    fn name(&self) -> &'static str {
        "shear"
    }

    fn requirements(&self) -> Requirements {
        Requirements {
            vertex_move: self.timing.level(),
            flip: GeometryLevel::None,
            noise: false,
            global: false,
        }
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let n = self.timing.normal(mesh, mv);
        let f = self.force_at(mv.new_position.z, &n);
        Delta::work(-f.dot(&mv.displacement()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_timing_sets_the_geometry_level() {
        let s = Shear::new(0.01, 0.0, Vec3::new(1.0, 0.0, 0.0), -1.0).unwrap();
        assert_eq!(s.requirements().vertex_move, GeometryLevel::MovedVertex);
        assert_eq!(s.requirements().flip, GeometryLevel::None);
        let p = s.with_normal(NormalTiming::PreMove);
        assert_eq!(p.requirements().vertex_move, GeometryLevel::None);
        assert_eq!((p.rate(), p.offset(), p.z_ad()), (0.01, 0.0, -1.0));
    }

    #[test]
    fn force_is_tangential_and_scales_with_height() {
        let s = Shear::new(0.5, 0.25, Vec3::new(0.0, 3.0, 0.0), 1.0).unwrap();
        let n = Vec3::new(0.6, 0.0, 0.8);
        let f = s.force_at(3.0, &n);
        assert!(f.dot(&n).abs() < 1e-15);
        // t = ŷ (ŷ ⟂ n), magnitude a (3 − 1) + b = 1.25
        assert!((f - Vec3::new(0.0, 1.25, 0.0)).norm() < 1e-15);
    }
}
