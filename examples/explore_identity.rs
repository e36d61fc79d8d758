//! Parameter exploration for the acceptance identity of
//! `tests/validation_identity.rs` (MODEL.md §10.5): builds the test's
//! system, runs it, and prints for each move type with proposals one line
//! with `<e^-dE>_valid`, the excess, bounded and symmetric forms with their
//! error bars and z scores, the valid fraction and the acceptance against
//! `2P(<0)+P(0)`, then the elapsed seconds. It checks nothing; it is how
//! the tests' budgets and the sensitivities in docs/VALIDATION.md §2 were
//! chosen.
//!
//! ```text
//! IDV=f IDFAC=1.1 IDSNAP=16384 IDGAP=1 IDKV=0 IDKF=240 IDKX=0 \
//!     cargo run --release --example explore_identity
//! ```
//!
//! Parameters (environment variables, default in brackets):
//!
//! * system: `IDN` dipyramid shells [4], `IDK` κ [20], `IDP` proteins [24],
//!   `IDC` their spontaneous curvature [0.3], `IDS` step size [0.15],
//!   `IDF` active force F [0 = off], `IDA` shear a [0 = off];
//! * measurement: `IDSNAP` snapshots [256], `IDGAP` sweeps between them [4],
//!   `IDKV` / `IDKF` / `IDKX` proposals per snapshot of vertex moves, flips
//!   and exchanges [64 / 2000 / 64] (0 skips that kind);
//! * planted faults, `IDV`: `v`, `f` or `x` multiply the bending price of
//!   vertex moves, flips or exchanges by `IDFAC` [1.1], `wf` or `wx` the
//!   binding price of flips or exchanges; `drift` runs the chain and
//!   measures with a drifting proposal (`IDB` [0.05] step sizes towards
//!   `IDDRIFT` = `out` (default), `in`, `down` or `swirl`), `drift_sym`
//!   runs with it and measures with the symmetric one.
//!
//! The seed is fixed (11, as in the vertex-move test), so a run repeats.
#[path = "../tests/common/mod.rs"]
mod common;

use common::identity_system::{build, exact, report, symmetric, Setup, Terms};
use common::{identity_result, identity_sums, IdentityResult, IdentitySums, MoveKind};
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::{Rng, SeedableRng};
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{vec3, Engine, Vec3};

/// A biased proposal (`IDV=drift`):
/// the symmetric one plus a drift of `IDB` times the step size, in the
/// direction `IDDRIFT` = `out` | `in` (radial from the centroid), `down`
/// (−z) or `swirl` (azimuthal about z). The identity turned out to be
/// insensitive to such drifts (docs/VALIDATION.md); the drift is detected by
/// the exact single-vertex test in `validation_exact.rs` instead.
fn drifting(e: &Engine<Terms>, i: usize, rng: &mut Xoshiro256PlusPlus) -> Vec3 {
    let bias = env("IDB", 0.05);
    let m = e.mesh();
    let r = m.position(i) - m.center_of_mass();
    let dir = match std::env::var("IDDRIFT").as_deref() {
        Ok("in") => -r.normalize(),
        Ok("down") => vec3(0.0, 0.0, -1.0),
        Ok("swirl") => vec3(-r.y, r.x, 0.0).normalize(),
        _ => r.normalize(),
    };
    e.propose_displacement(rng) + dir * (bias * e.config().moves.step_size)
}

/// One sweep with a caller-supplied displacement proposal (same composition
/// as `Engine::sweep`: N sequential vertex trials, 3N flips, N exchanges).
fn sweep_with<P>(e: &mut Engine<Terms>, rng: &mut Xoshiro256PlusPlus, propose: &mut P)
where
    P: FnMut(&Engine<Terms>, usize, &mut Xoshiro256PlusPlus) -> Vec3,
{
    let n = e.mesh().n_vertices();
    for i in 0..n {
        let d = propose(e, i, rng);
        e.try_vertex_move(i, d, rng);
    }
    let nb = e.mesh().n_bonds();
    for _ in 0..e.flips_per_sweep() {
        let b = minicell::math::uniform_index(rng, nb);
        e.try_flip(b, rng);
    }
    for _ in 0..e.exchanges_per_sweep() {
        let b = minicell::math::uniform_index(rng, nb);
        e.try_exchange(b, rng);
    }
}

/// Runs `equil` sweeps, then `snapshots` snapshots `gap` sweeps apart, and
/// prices `k` proposals of each kind per snapshot. With `engine_sweep`, the
/// chain uses `Engine::sweep` itself (the production path); otherwise
/// `sweep_with(propose)`.
#[allow(clippy::too_many_arguments)]
fn measure<P, Q>(
    e: &mut Engine<Terms>,
    rng: &mut Xoshiro256PlusPlus,
    equil: u64,
    snapshots: usize,
    gap: u64,
    k: [usize; 3],
    engine_sweep: bool,
    mut propose: P,
    mut measure_with: Q,
) -> [IdentityResult; 3]
where
    P: FnMut(&Engine<Terms>, usize, &mut Xoshiro256PlusPlus) -> Vec3,
    Q: FnMut(&Engine<Terms>, usize, &mut Xoshiro256PlusPlus) -> Vec3,
{
    let step = |e: &mut Engine<Terms>, rng: &mut Xoshiro256PlusPlus, n: u64, p: &mut P| {
        for _ in 0..n {
            if engine_sweep {
                e.sweep(rng);
            } else {
                sweep_with(e, rng, p);
            }
        }
    };
    step(e, rng, equil, &mut propose);
    // proposals use their own stream so the chain is the same with or without measuring
    let mut prng = Xoshiro256PlusPlus::seed_from_u64(rng.next_u64());
    let mut series: [Vec<IdentitySums>; 3] = Default::default();
    for _ in 0..snapshots {
        step(e, rng, gap, &mut propose);
        for (j, kind) in [MoveKind::Vertex, MoveKind::Flip, MoveKind::Exchange]
            .into_iter()
            .enumerate()
        {
            if k[j] > 0 {
                series[j].push(identity_sums(e, kind, k[j], &mut prng, &mut measure_with));
            }
        }
    }
    series.map(|s| identity_result(&s))
}

fn env(name: &str, default: f64) -> f64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn main() {
    let s = Setup {
        nshell: env("IDN", 4.0) as usize,
        kappa: env("IDK", 20.0),
        proteins: env("IDP", 24.0) as usize,
        step: env("IDS", 0.15),
        active_force: env("IDF", 0.0),
        shear: env("IDA", 0.0),
        c0: env("IDC", 0.3),
    };
    let snaps = env("IDSNAP", 256.0) as usize;
    let k = [
        env("IDKV", 64.0) as usize,
        env("IDKF", 2000.0) as usize,
        env("IDKX", 64.0) as usize,
    ];
    let variant = std::env::var("IDV").unwrap_or_default();
    let gap = env("IDGAP", 4.0) as u64;
    let mut b = exact(Bending::new(s.kappa).unwrap());
    let mut w = exact(Binding::new(1.0).unwrap());
    let fac = env("IDFAC", 1.1);
    match variant.as_str() {
        "v" => b.vertex = fac,
        "f" => b.flip = fac,
        "x" => b.exchange = fac,
        "wf" => w.flip = fac,
        "wx" => w.exchange = fac,
        _ => {}
    }
    let (mut e, mut rng) = build(&s, b, w, 11);
    let t = std::time::Instant::now();
    let r = match variant.as_str() {
        "drift" => measure(&mut e, &mut rng, 5000, snaps, gap, k, false, drifting, drifting),
        "drift_sym" => measure(&mut e, &mut rng, 5000, snaps, gap, k, false, drifting, symmetric),
        _ => measure(&mut e, &mut rng, 5000, snaps, gap, k, true, symmetric, symmetric),
    };
    for (tag, r) in ["vertex", "flip", "exchange"].iter().zip(&r) {
        if r.n_valid > 0.0 {
            report(tag, r);
        }
    }
    println!("{:.2} s", t.elapsed().as_secs_f64());
}
