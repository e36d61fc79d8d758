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
//! for a trial move of **every** vertex, with `n̂` the outward vertex normal
//! of the post-move geometry (default, [`NormalTiming::PostMove`]) and `z'`
//! the trial height (MODEL.md §11 #8, #9). `v̂` is the horizontal far-field
//! flow direction, normalised here for any angle (§11 #10); reverse the flow
//! through `v̂`, not through the sign of `a`. Units: `a` in `k_BT/l_min²`
//! (paper: 0.005 – 0.012), `b` in `k_BT/l_min` (paper: 0). A **work** term:
//! no global total.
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
        }
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let n = self.timing.normal(mesh, mv);
        let f = self.force_at(mv.new_position.z, &n);
        Delta::work(-f.dot(&mv.displacement()))
    }
}
