//! # minicell-active-force
//!
//! Protrusive active force on protein vertices (MODEL.md §5c): each protein
//! vertex is pushed along its outward normal with force `F`. For a trial
//! move `δr` of a protein vertex the work entering the Metropolis test is
//!
//! ```text
//! ΔW_F = −F n̂_out(trial) · δr          (protein vertices; 0 elsewhere)
//! ```
//!
//! * `n̂_out` is the outward vertex normal of MODEL.md §5.0: the normalised,
//!   **unweighted** sum of the unit normals of the incident triangles (not
//!   area- or angle-weighted), evaluated on the **post-move** geometry by
//!   default ([`NormalTiming::PostMove`], the reference's choice, which is
//!   why the term asks for [`GeometryLevel::MovedVertex`]);
//!   [`NormalTiming::PreMove`] uses the cached pre-move normal (and needs no
//!   geometry).
//! * Sign: moving a protein outward along its normal lowers `ΔW`: the force
//!   `F n̂_out` pushes the membrane outward. (The reference computes the
//!   inward normal and returns `+F n̂_in · δr` — identical.)
//! * The field `F n̂(shape)` is not a gradient, so this is a **work** term:
//!   [`Delta::work`] only, no global total ([`EnergyTerm::total`] is
//!   `None`). In particular a move `δ` followed by `−δ` does not cost zero:
//!   with the post-move normal the two works sum to
//!   `−F (n̂(r′) − n̂(r)) · δ` (MODEL.md §10.4), which is O(s²); with the
//!   pre-move normal to `+F (n̂(r′) − n̂(r)) · δ`.
//! * Flips and protein exchanges move nothing and cost no work. The label
//!   decides: after an exchange the force acts on the new protein vertex.
//! * Units: `F` in `k_BT / l_min` (paper: 0.5 – 3); work in `k_BT`.
//!
//! ## Force noise (optional, off by default; the paper uses none)
//!
//! [`ActiveForce::with_noise`] gives each trial move of a protein vertex the
//! force `F + X` instead of `F`, with `X` Gaussian of standard deviation `σ`
//! conditioned on `X ≥ −F`, so that the force never points inward (the
//! paper's code offers this as an option). The draw is made from the
//! engine's random stream: the term asks for it through
//! [`Requirements::noise`] and turns the trial's uniform `u`
//! ([`VertexMove::noise`]) into `X` by inverting the conditional
//! distribution function,
//!
//! ```text
//! Φ(X/σ) = Φ(a) + u (1 − Φ(a)),   a = −F/σ,
//! ```
//!
//! so one uniform gives one exact draw and a run stays deterministic by
//! seed. The inversion works on whichever tail is the smaller, so it keeps
//! full relative precision down to the truncation point (see
//! [`truncated_normal`]). The observables ([`ActiveForce::force_on`],
//! [`ActiveForce::total_force`]) report the force without noise, `F n̂`.
//!
//! ## Validation (tests in `tests/`)
//!
//! Against an independent evaluation of `−F n̂ · δr` with the normal
//! recomputed from the positions of the moved mesh (proptest, 256 cases,
//! both timings, `F` up to 10, to 1e-13); the forward-then-back remainder
//! against its formula (256 cases) and its O(s²) scaling; zero work for
//! tangential moves on a flat patch (dipyramid faces) and `∓F δ` for moves
//! along its normal; the apexes moved along the axis (`ΔW_F = −F δ`
//! outward, `+F δ` inward); outward orientation of the normals; zero price
//! of flips and exchanges; the total-force bookkeeping.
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
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

pub use minicell_core::NormalTiming;
use minicell_core::{Delta, EnergyTerm, GeometryLevel, Mesh, ParamError, Requirements, Vec3, VertexMove};

/// The active-force term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveForce {
    force: f64,
    timing: NormalTiming,
    /// Standard deviation of the force noise; 0 = none.
    noise_sd: f64,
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
            noise_sd: 0.0,
        })
    }

    /// Adds Gaussian noise of standard deviation `sd` (`k_BT/l_min`, finite,
    /// ≥ 0; 0 = none) to the force of every protein-vertex trial, truncated
    /// so that the force stays ≥ 0 (module docs).
    pub fn with_noise(mut self, sd: f64) -> Result<Self, ParamError> {
        if !(sd >= 0.0 && sd.is_finite()) {
            return Err(ParamError {
                name: "force_noise_sd",
                value: sd,
                allowed: "a finite number >= 0",
            });
        }
        self.noise_sd = sd;
        Ok(self)
    }

    /// The standard deviation of the force noise (0 when there is none).
    pub fn noise_sd(&self) -> f64 {
        self.noise_sd
    }

    /// The force of a protein-vertex trial whose uniform draw is `u`:
    /// `F` without noise, `F + X` with it (module docs).
    #[inline]
    pub fn force_for_draw(&self, u: f64) -> f64 {
        if self.noise_sd > 0.0 {
            self.force + self.noise_sd * truncated_normal(-self.force / self.noise_sd, u)
        } else {
            self.force
        }
    }

    /// Chooses which normal prices a move.
    pub fn with_normal(mut self, timing: NormalTiming) -> Self {
        self.timing = timing;
        self
    }

    /// Changes the force magnitude (validated as in [`ActiveForce::new`]).
    pub fn set_force(&mut self, force: f64) -> Result<(), ParamError> {
        *self = ActiveForce::new(force)?
            .with_normal(self.timing)
            .with_noise(self.noise_sd)?;
        Ok(())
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
            noise: self.noise_sd > 0.0,
            global: false,
        }
    }

    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        if !mesh.is_protein(mv.vertex) {
            return Delta::ZERO;
        }
        let n = self.timing.normal(mesh, mv);
        Delta::work(-self.force_for_draw(mv.noise) * n.dot(&mv.displacement()))
    }
}

/// `1/√2`.
const FRAC_1_SQRT_2: f64 = core::f64::consts::FRAC_1_SQRT_2;

/// The standard normal distribution function `Φ(z)`, from `erfc` so that
/// the lower tail keeps its relative precision.
#[inline]
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z * FRAC_1_SQRT_2)
}

/// The `z ≥ 0` with upper tail `Q(z) = 1 − Φ(z) = t`, for `0 ≤ t ≤ 1/2`
/// (`+∞` for `t = 0`).
///
/// A rational start (Abramowitz & Stegun 26.2.23, absolute error
/// < 4.5 · 10⁻⁴) refined by Newton steps on `ln Q(z) − ln t`, whose
/// convergence is quadratic from there: three steps reach the round-off of
/// `erfc`. Below `t = 10⁻³⁰⁰` `Q` itself is denormal and the start is
/// returned as it is (such a `t` needs `u` within 10⁻³⁰⁰ of a bound).
pub fn upper_tail_quantile(t: f64) -> f64 {
    if t <= 0.0 {
        return f64::INFINITY;
    }
    let s = libm::sqrt(-2.0 * libm::log(t));
    let mut z = s - (2.515517 + s * (0.802853 + s * 0.010328)) / (1.0 + s * (1.432788 + s * (0.189269 + s * 0.001308)));
    if t < 1e-300 {
        return z;
    }
    let ln_t = libm::log(t);
    for _ in 0..3 {
        let q = 0.5 * libm::erfc(z * FRAC_1_SQRT_2);
        let density = 0.398_942_280_401_432_7 * libm::exp(-0.5 * z * z);
        z += (libm::log(q) - ln_t) * q / density;
    }
    z
}

/// A standard normal variate conditioned on `Z ≥ a`, from one uniform
/// `u ∈ [0, 1)` by inversion: the `z` with
/// `Φ(z) = Φ(a) + u (1 − Φ(a))`, computed from the smaller of its two tails
/// (`Φ(z)` below the median, `1 − Φ(z) = (1 − u)(1 − Φ(a))` above it) so
/// that neither loses precision to cancellation. Increasing in `u`; never
/// below `a`.
pub fn truncated_normal(a: f64, u: f64) -> f64 {
    let lower_a = normal_cdf(a);
    let lower = u + (1.0 - u) * lower_a;
    let z = if lower < 0.5 {
        -upper_tail_quantile(lower)
    } else {
        upper_tail_quantile((1.0 - u) * (1.0 - lower_a))
    };
    z.max(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_are_validated() {
        assert!(ActiveForce::new(1.0).unwrap().with_noise(-0.1).is_err());
        assert!(ActiveForce::new(1.0).unwrap().with_noise(f64::NAN).is_err());
        assert!(ActiveForce::new(-1.0).is_err());
        assert!(ActiveForce::new(f64::NAN).is_err());
        assert!(ActiveForce::new(f64::INFINITY).is_err());
        assert_eq!(ActiveForce::new(2.0).unwrap().force(), 2.0);
    }

    #[test]
    fn normal_timing_sets_the_geometry_level() {
        let f = ActiveForce::new(2.0).unwrap();
        assert_eq!(f.normal_timing(), NormalTiming::PostMove);
        assert_eq!(f.requirements().vertex_move, GeometryLevel::MovedVertex);
        let g = f.with_normal(NormalTiming::PreMove);
        assert_eq!(g.normal_timing(), NormalTiming::PreMove);
        assert_eq!(g.requirements().vertex_move, GeometryLevel::None);
        assert_eq!(g.requirements().flip, GeometryLevel::None);
    }
}
