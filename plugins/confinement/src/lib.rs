//! # minicell-confinement
//!
//! Geometric confinement of the vesicle, vertex by vertex:
//!
//! * [`Plates`] — two parallel plates `z = bottom` and `z = top` that no
//!   vertex may cross: a move that takes a vertex out of
//!   `bottom ≤ z ≤ top` is forbidden ([`Delta::FORBIDDEN`]).
//! * [`Substrate`] — an adhesive substrate of curved or patterned shape
//!   ([`Shape`]: a sphere, a cylinder along x or y, or a plane with
//!   adhesive stripes), with a hard wall at its surface. A vertex whose
//!   distance `d` from the surface lies in `0 ≤ d < cutoff` (and, for
//!   stripes, above a stripe) gains `−E_ad`; a vertex may not enter the
//!   substrate (`d < 0` is forbidden).
//!
//! Both depend on the moved vertex's position only ([`GeometryLevel::None`]);
//! flips and protein exchanges move nothing and cost nothing. Both are
//! conservative: `total` is the energy of the state (`+∞` if a vertex is
//! where it may not be, which a valid start avoids — see `fits`).
//!
//! Units: lengths in `l_min`, `E_ad` in `k_BT` per adhered vertex.
//!
//! ```
//! use minicell_confinement::{Plates, Shape, Substrate};
//! use minicell_core::{builder, EnergyTerm};
//! let mesh = builder::dipyramid(3).unwrap();
//! let (lo, hi) = (builder::dipyramid_bottom(3), -builder::dipyramid_bottom(3));
//! let plates = Plates::new(lo - 0.1, hi + 0.1).unwrap();
//! assert!(plates.fits(&mesh) && plates.total(&mesh) == Some(0.0));
//! // a sphere of radius 5 touching the bottom apex from below
//! let s = Substrate::new(Shape::Sphere { center: [0.0, 0.0, lo - 5.0], radius: 5.0 }, 1.0, 1.0).unwrap();
//! assert!(s.fits(&mesh) && s.total(&mesh).unwrap() <= -1.0);
//! ```
#![no_std]
#![deny(missing_docs)]
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

use minicell_core::{Delta, EnergyTerm, GeometryLevel, Mesh, ParamError, Requirements, Vec3, VertexMove};

fn check(name: &'static str, value: f64, ok: bool, allowed: &'static str) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError { name, value, allowed })
    }
}

/// Two hard plates `z = bottom` and `z = top`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plates {
    bottom: f64,
    top: f64,
}

impl Plates {
    /// Plates at the heights `bottom < top` (finite, `l_min`).
    pub fn new(bottom: f64, top: f64) -> Result<Plates, ParamError> {
        check("plate_bottom", bottom, bottom.is_finite(), "a finite height")?;
        check(
            "plate_top",
            top,
            top.is_finite() && top > bottom,
            "a finite height above plate_bottom",
        )?;
        Ok(Plates { bottom, top })
    }

    /// The lower plate's height.
    pub fn bottom(&self) -> f64 {
        self.bottom
    }

    /// The upper plate's height.
    pub fn top(&self) -> f64 {
        self.top
    }

    /// Whether height `z` lies between the plates (inclusive).
    #[inline]
    pub fn contains(&self, z: f64) -> bool {
        z >= self.bottom && z <= self.top
    }

    /// Whether every vertex of `mesh` lies between the plates.
    pub fn fits(&self, mesh: &Mesh) -> bool {
        mesh.positions().iter().all(|p| self.contains(p.z))
    }
}

impl EnergyTerm for Plates {
    fn name(&self) -> &'static str {
        "plates"
    }

    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }

    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        if self.contains(mv.new_position.z) {
            Delta::ZERO
        } else {
            Delta::FORBIDDEN
        }
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(if self.fits(mesh) { 0.0 } else { f64::INFINITY })
    }
}

/// The shape of an adhesive substrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A sphere (the vesicle adheres to its outside).
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius (> 0).
        radius: f64,
    },
    /// An infinite cylinder along x through `(·, y, z)`.
    CylinderX {
        /// The axis' y.
        y: f64,
        /// The axis' z.
        z: f64,
        /// Radius (> 0).
        radius: f64,
    },
    /// An infinite cylinder along y through `(x, ·, z)`.
    CylinderY {
        /// The axis' x.
        x: f64,
        /// The axis' z.
        z: f64,
        /// Radius (> 0).
        radius: f64,
    },
    /// The plane `z = height`, adhesive only on stripes along y: where
    /// `x − period ⌊x / period⌋ < width`.
    Stripes {
        /// Height of the plane.
        height: f64,
        /// Stripe period along x (> 0).
        period: f64,
        /// Adhesive width of each stripe (`0 < width ≤ period`).
        width: f64,
    },
}

impl Shape {
    /// Signed distance of `p` from the surface (negative inside the
    /// substrate).
    #[inline]
    pub fn distance(&self, p: &Vec3) -> f64 {
        match *self {
            Shape::Sphere { center, radius } => {
                let d = p - Vec3::new(center[0], center[1], center[2]);
                libm::sqrt(d.dot(&d)) - radius
            }
            Shape::CylinderX { y, z, radius } => libm::hypot(p.y - y, p.z - z) - radius,
            Shape::CylinderY { x, z, radius } => libm::hypot(p.x - x, p.z - z) - radius,
            Shape::Stripes { height, .. } => p.z - height,
        }
    }

    /// Whether `p` lies over an adhesive part of the surface (always, but
    /// for stripes).
    #[inline]
    pub fn adhesive_at(&self, p: &Vec3) -> bool {
        match *self {
            Shape::Stripes { period, width, .. } => p.x - period * libm::floor(p.x / period) < width,
            _ => true,
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        // the first non-finite coordinate, if any, is the one reported
        let coords = |name, v: &[f64]| match v.iter().find(|x| !x.is_finite()) {
            Some(&bad) => check(name, bad, false, "finite coordinates"),
            None => Ok(()),
        };
        match *self {
            Shape::Sphere { center, radius } => {
                coords("substrate_center", &center)?;
                check(
                    "substrate_radius",
                    radius,
                    radius > 0.0 && radius.is_finite(),
                    "a finite number > 0",
                )
            }
            Shape::CylinderX { y: a, z: b, radius } | Shape::CylinderY { x: a, z: b, radius } => {
                coords("substrate_axis", &[a, b])?;
                check(
                    "substrate_radius",
                    radius,
                    radius > 0.0 && radius.is_finite(),
                    "a finite number > 0",
                )
            }
            Shape::Stripes { height, period, width } => {
                check("substrate_height", height, height.is_finite(), "a finite height")?;
                check(
                    "stripe_period",
                    period,
                    period > 0.0 && period.is_finite(),
                    "a finite number > 0",
                )?;
                check(
                    "stripe_width",
                    width,
                    width > 0.0 && width <= period,
                    "0 < stripe_width <= stripe_period",
                )
            }
        }
    }
}

/// An adhesive substrate of [`Shape`] with a hard wall at its surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Substrate {
    shape: Shape,
    strength: f64,
    cutoff: f64,
}

impl Substrate {
    /// A substrate of `shape` with adhesion energy `strength` per adhered
    /// vertex (`k_BT`, finite, ≥ 0) within `cutoff` of its surface
    /// (`l_min`, finite, > 0).
    pub fn new(shape: Shape, strength: f64, cutoff: f64) -> Result<Substrate, ParamError> {
        shape.validate()?;
        check(
            "adhesion_strength",
            strength,
            strength >= 0.0 && strength.is_finite(),
            "a finite number >= 0",
        )?;
        check(
            "adhesion_cutoff",
            cutoff,
            cutoff > 0.0 && cutoff.is_finite(),
            "a finite number > 0",
        )?;
        Ok(Substrate {
            shape,
            strength,
            cutoff,
        })
    }

    /// The shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The adhesion energy `E_ad` per adhered vertex.
    pub fn strength(&self) -> f64 {
        self.strength
    }

    /// The range `cutoff` of the adhesion above the surface.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// Whether a vertex at `p` is adhered.
    #[inline]
    pub fn is_adhered(&self, p: &Vec3) -> bool {
        let d = self.shape.distance(p);
        d >= 0.0 && d < self.cutoff && self.shape.adhesive_at(p)
    }

    /// Whether no vertex of `mesh` is inside the substrate.
    pub fn fits(&self, mesh: &Mesh) -> bool {
        mesh.positions().iter().all(|p| self.shape.distance(p) >= 0.0)
    }

    /// Energy of a vertex at `p`: `−E_ad` if adhered, 0 if free, `+∞`
    /// inside the substrate.
    #[inline]
    fn energy_at(&self, p: &Vec3) -> f64 {
        if !(self.shape.distance(p) >= 0.0) {
            f64::INFINITY
        } else if self.is_adhered(p) {
            -self.strength
        } else {
            0.0
        }
    }
}

impl EnergyTerm for Substrate {
    fn name(&self) -> &'static str {
        "substrate"
    }

    fn requirements(&self) -> Requirements {
        Requirements {
            vertex_move: GeometryLevel::None,
            flip: GeometryLevel::None,
            noise: false,
            global: false,
        }
    }

    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let new = self.energy_at(&mv.new_position);
        if new == f64::INFINITY {
            return Delta::FORBIDDEN;
        }
        Delta::energy(new - self.energy_at(&mv.old_position))
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(mesh.positions().iter().map(|p| self.energy_at(p)).sum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use minicell_core::vec3;

    #[test]
    fn parameters_are_validated() {
        assert!(Plates::new(1.0, 1.0).is_err());
        assert!(Plates::new(f64::NAN, 1.0).is_err());
        let sphere = |r: f64| Shape::Sphere {
            center: [0.0; 3],
            radius: r,
        };
        assert!(Substrate::new(sphere(0.0), 1.0, 1.0).is_err());
        assert!(Substrate::new(sphere(2.0), -1.0, 1.0).is_err());
        assert!(Substrate::new(sphere(2.0), 1.0, 0.0).is_err());
        let bad_centre = Shape::Sphere {
            center: [0.0, f64::NAN, 0.0],
            radius: 1.0,
        };
        assert!(Substrate::new(bad_centre, 1.0, 1.0).is_err());
        let stripes = |w: f64| Shape::Stripes {
            height: 0.0,
            period: 2.0,
            width: w,
        };
        assert!(Substrate::new(stripes(3.0), 1.0, 1.0).is_err());
        let s = Substrate::new(stripes(1.0), 2.5, 0.75).unwrap();
        assert_eq!((s.strength(), s.cutoff()), (2.5, 0.75));
    }

    #[test]
    fn distances_and_stripes() {
        let p = vec3(3.0, 4.0, 0.0);
        let s = Shape::Sphere {
            center: [0.0; 3],
            radius: 2.0,
        };
        assert!((s.distance(&p) - 3.0).abs() < 1e-15);
        let cx = Shape::CylinderX {
            y: 0.0,
            z: 0.0,
            radius: 1.0,
        };
        assert!((cx.distance(&p) - 3.0).abs() < 1e-15);
        let cy = Shape::CylinderY {
            x: 0.0,
            z: 0.0,
            radius: 1.0,
        };
        assert!((cy.distance(&p) - 2.0).abs() < 1e-15);
        let st = Shape::Stripes {
            height: -1.0,
            period: 2.0,
            width: 0.5,
        };
        assert!((st.distance(&p) - 1.0).abs() < 1e-15);
        assert!(st.adhesive_at(&vec3(0.25, 0.0, 0.0)) && st.adhesive_at(&vec3(-1.75, 0.0, 0.0)));
        assert!(!st.adhesive_at(&vec3(0.75, 0.0, 0.0)) && !st.adhesive_at(&vec3(-0.25, 0.0, 0.0)));
    }
}
