//! The optional force noise: the truncated-Gaussian draw against its exact
//! moments and tails, and the engine's handling of the draw (one uniform
//! per vertex trial from the run's stream, the same value priced and
//! committed, no draw and an unchanged stream without noise).

use std::cell::Cell;

use minicell_active_force::{normal_cdf, truncated_normal, upper_tail_quantile, ActiveForce};
use minicell_core::{builder, vec3, Change, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Requirements, VertexMove};
use minicell_testkit::{relaxed_dipyramid, with_proteins};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

fn density(z: f64) -> f64 {
    INV_SQRT_2PI * (-0.5 * z * z).exp()
}

/// `Q(z) = t` to a relative 1e-15 (1 + |ln t|), from t = 1e-300 to the median.
#[test]
fn upper_tail_quantile_inverts_the_tail() {
    let mut worst: f64 = 0.0;
    for k in 0..=3000 {
        let t = 0.5 * 10f64.powf(-0.1 * k as f64);
        if t < 1e-300 {
            break;
        }
        let z = upper_tail_quantile(t);
        assert!(z >= 0.0 || t == 0.5, "t = {t}: z = {z}");
        // Q(z) = Φ(−z), without the cancellation of 1 − Φ(z)
        let q = normal_cdf(-z);
        // ln t carries a relative round-off of ~1e-16, i.e. an absolute one
        // of ~1e-16 |ln t| on which the Newton steps converge
        worst = worst.max((q / t - 1.0).abs() / (1.0 - t.ln()));
    }
    assert!(worst < 1e-15, "worst relative error per unit of 1 + |ln t|: {worst:e}");
    assert_eq!(upper_tail_quantile(0.0), f64::INFINITY);
    assert!(upper_tail_quantile(0.5).abs() < 1e-15);
}

/// Mean and variance of `Z | Z ≥ a` by the midpoint rule over `u` (10⁶
/// points) against `E = φ(a)/Q(a)`, `Var = 1 + aE − E²`; the draw never
/// falls below `a` and grows with `u`.
#[test]
fn truncated_normal_has_the_exact_moments() {
    for a in [-8.0, -3.0, -1.0, -0.25, 0.0, 0.5, 2.0] {
        let m = 1_000_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        let mut last = f64::NEG_INFINITY;
        for k in 0..m {
            let u = (k as f64 + 0.5) / m as f64;
            let z = truncated_normal(a, u);
            assert!(z >= a, "a = {a}, u = {u}: z = {z}");
            assert!(z >= last, "a = {a}: not increasing at u = {u}");
            last = z;
            s1 += z;
            s2 += z * z;
        }
        let mean = s1 / m as f64;
        let var = s2 / m as f64 - mean * mean;
        let q = normal_cdf(-a);
        let e = density(a) / q;
        let v = 1.0 + a * e - e * e;
        assert!((mean - e).abs() < 2e-4, "a = {a}: mean {mean} against {e}");
        assert!(
            (var - v).abs() < 2e-3 * v.max(0.1),
            "a = {a}: variance {var} against {v}"
        );
    }
}

/// The draw's distribution function: `P(Z ≤ z | Z ≥ a)` at the draw for `u`
/// is `u` itself, in both tails (to 1e-12), including `u` near 0, where
/// the draw sits just above the truncation point.
#[test]
fn truncated_normal_is_the_inverse_distribution_function() {
    for a in [-6.0, -2.0, 0.0, 1.0] {
        let qa = normal_cdf(-a);
        for u in [0.0, 1e-12, 1e-6, 0.01, 0.3, 0.5, 0.7, 0.99, 1.0 - 1e-9] {
            let z = truncated_normal(a, u);
            // the conditional CDF from whichever tail is the smaller
            let back = if z < 0.0 {
                (normal_cdf(z) - normal_cdf(a)) / qa
            } else {
                1.0 - normal_cdf(-z) / qa
            };
            assert!(
                (back - u).abs() < 1e-12 * (1.0 + u / (1.0 - u)).min(1e3),
                "a = {a}, u = {u}: {back}"
            );
        }
        assert!((truncated_normal(a, 0.0) - a).abs() < 1e-9);
    }
}

/// The term: `−(F + σ Z) n̂ · δr` with `Z` the truncated draw for the
/// trial's uniform; the force is never negative; noise is asked of the
/// engine only when `σ > 0`.
#[test]
fn noisy_work_uses_the_draw_of_the_trial() {
    let mut mesh = builder::dipyramid(4).unwrap();
    mesh.set_protein(0, Some(1.0));
    let (f, sd) = (1.5, 0.8);
    let plain = ActiveForce::new(f).unwrap();
    assert!(!plain.requirements().noise);
    assert_eq!(plain.with_noise(0.0).unwrap().requirements(), plain.requirements());
    let noisy = plain.with_noise(sd).unwrap();
    assert!(noisy.requirements().noise);
    let e = Engine::new(mesh, noisy, EngineConfig::default()).unwrap();
    let delta = 0.1;
    for u in [0.0, 0.1, 0.5, 0.9, 0.999] {
        let p = e.evaluate_vertex_move_with_noise(0, vec3(0.0, 0.0, delta), u);
        let force = f + sd * truncated_normal(-f / sd, u);
        assert!(force >= 0.0);
        assert!((p.delta.work + force * delta).abs() < 1e-14, "u = {u}: {p:?}");
        assert_eq!(p.delta.energy, 0.0);
    }
    // the median draw is what a caller without a stream sees
    let median = e.evaluate_vertex_move(0, vec3(0.0, 0.0, delta));
    let at_half = e.evaluate_vertex_move_with_noise(0, vec3(0.0, 0.0, delta), 0.5);
    assert_eq!(median.delta, at_half.delta);
    // a bare vertex does no work whatever the draw
    let bare = e.evaluate_vertex_move_with_noise(1, vec3(0.0, 0.0, 0.05), 0.9);
    assert_eq!(bare.delta, Delta::ZERO);
}

/// A spy with a random price: records the noise each trial was priced with
/// and checks that an accepted move is committed with the same value.
#[derive(Default)]
struct Spy {
    priced: Cell<f64>,
    draws: Cell<u64>,
    commits: u64,
}

impl EnergyTerm for Spy {
    fn requirements(&self) -> Requirements {
        Requirements {
            noise: true,
            ..Requirements::NONE
        }
    }
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        assert!((0.0..1.0).contains(&mv.noise));
        self.priced.set(mv.noise);
        self.draws.set(self.draws.get() + 1);
        // a price that depends on the draw, so that some moves are rejected
        Delta::work(2.0 * mv.noise)
    }
    fn commit(&mut self, _mesh: &Mesh, change: &Change<'_>) {
        if let Change::VertexMove(mv) = change {
            assert_eq!(mv.noise, self.priced.get(), "committed with another draw than priced");
            self.commits += 1;
        }
    }
}

#[test]
fn the_priced_draw_is_the_committed_draw_and_runs_repeat_by_seed() {
    let run = |seed: u64| {
        let mesh = relaxed_dipyramid(4, 0, 3);
        let mut e = Engine::new(mesh, Spy::default(), EngineConfig::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        e.run(20, &mut rng);
        (
            e.mesh().positions().to_vec(),
            e.terms().commits,
            e.stats().vertex.accepted,
        )
    };
    let (a, commits, accepted) = run(1);
    assert!(
        commits > 100 && commits == accepted,
        "{commits} commits, {accepted} accepted"
    );
    assert_eq!(run(1).0, a, "same seed, other trajectory");
    assert_ne!(run(2).0, a);
}

/// Without noise the engine draws nothing extra: a run with `σ = 0` equals
/// a run of the plain term bit for bit, and `σ > 0` changes the trajectory.
#[test]
fn no_noise_leaves_the_stream_alone() {
    let run = |term: ActiveForce| {
        let mesh = with_proteins(relaxed_dipyramid(4, 0, 3), 20, 1.0, 7);
        let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        e.run(30, &mut rng);
        e.mesh().positions().to_vec()
    };
    let plain = ActiveForce::new(2.0).unwrap();
    let reference = run(plain);
    assert_eq!(run(plain.with_noise(0.0).unwrap()), reference);
    assert_ne!(run(plain.with_noise(0.5).unwrap()), reference);
}
