//! Acceptance identity of Metropolis sampling (MODEL.md §10.5; docs/VALIDATION.md).
//!
//! In equilibrium, with a symmetric proposal and symmetric validity, pooled
//! over states `x ~ π` and proposals `y ~ q(x, ·)`:
//!
//! ```text
//! ⟨e^{−ΔE} 1_valid⟩ = ⟨1_valid⟩      (mean of e^{−ΔE} over valid proposals = 1)
//! ⟨e^{−ΔE} 1[ΔE>0]⟩ = P(ΔE<0)        (bounded form, same derivation with f = 1[ΔE<0])
//! ⟨min(1, e^{−ΔE})⟩_valid = 2 P(ΔE<0) + P(ΔE=0)
//! ```
//!
//! ΔE is taken from the **global totals** (clone the engine, force the move,
//! recompute every term's `total()` on a from-scratch copy), never from the
//! local delta the engine accepted on. Error bars: blocking analysis of the
//! per-snapshot series. Each move type is tested on its own, and the
//! negative controls show the test detects (a) a wrong local delta for each
//! move type (bending ×1.25 for vertex moves and exchanges, the binding change
//! with the wrong sign for flips), (b) the shear work (a > 0), which drives
//! the chain out of equilibrium on purpose. Every control must clear
//! [`DETECTED`] standard errors, far past the 4 σ that a passing case may
//! reach, so that a different draw order (a changed seed, a new move in the
//! sweep) cannot turn a detection into a miss. A drift in the displacement
//! proposal is *not* visible here (measured with the `explore_identity`
//! example, `IDV=drift`); the exact single-vertex test in
//! `validation_exact.rs` catches it. Nor is the active force: its
//! violation is second order in the non-conservative part of its work,
//! which is small on this vesicle (with the wide probe of the shear control,
//! max |z| = 1.8, 2.9 and 1.4 at F = 6, 15 and 30), so the active force is checked against an independent
//! evaluation of its formula instead (`plugins/active-force/tests/work.rs`).
mod common;

use common::identity_system::{build, exact, report, symmetric, Scaled, Setup, Terms};
use common::{identity_result, identity_sums, IdentityResult, IdentitySums, MoveKind};
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::{Rng, SeedableRng};
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{Engine, Vec3};

const DEFAULT: Setup = Setup {
    nshell: 4,
    kappa: 20.0,
    proteins: 24,
    step: 0.15,
    active_force: 0.0,
    shear: 0.0,
    c0: 0.3,
};

/// A wider symmetric probe (twice the engine's displacement): the identity
/// holds for any symmetric proposal, and a wider one has larger |ΔE|, hence
/// more power against a wrong ensemble.
fn wide(e: &Engine<Terms>, _i: usize, rng: &mut Xoshiro256PlusPlus) -> Vec3 {
    e.propose_displacement(rng) * 2.0
}

/// Runs `equil` sweeps, then `snapshots` snapshots `gap` sweeps apart, and
/// prices `k` proposals of each kind per snapshot, displaced by
/// `measure_with` (the chain itself uses `Engine::sweep`, the production
/// path).
fn measure<Q>(
    e: &mut Engine<Terms>,
    rng: &mut Xoshiro256PlusPlus,
    equil: u64,
    snapshots: usize,
    gap: u64,
    k: [usize; 3],
    mut measure_with: Q,
) -> [IdentityResult; 3]
where
    Q: FnMut(&Engine<Terms>, usize, &mut Xoshiro256PlusPlus) -> Vec3,
{
    let step = |e: &mut Engine<Terms>, rng: &mut Xoshiro256PlusPlus, n: u64| {
        for _ in 0..n {
            e.sweep(rng);
        }
    };
    step(e, rng, equil);
    // proposals use their own stream so the chain is the same with or without measuring
    let mut prng = Xoshiro256PlusPlus::seed_from_u64(rng.next_u64());
    let mut series: [Vec<IdentitySums>; 3] = Default::default();
    for _ in 0..snapshots {
        step(e, rng, gap);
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

/// The identity holds (|z| < 4 for both forms) and the Crooks acceptance
/// relation holds to 4 σ of a binomial estimate.
fn assert_holds(tag: &str, r: &IdentityResult) {
    report(tag, r);
    assert!(r.n_valid > 1000.0, "{tag}: too few valid proposals");
    assert!(r.z().abs() < 4.0, "{tag}: identity violated, z = {}", r.z());
    assert!(
        r.z_bounded().abs() < 4.0,
        "{tag}: bounded identity violated, z = {}",
        r.z_bounded()
    );
    assert!(
        r.z_symmetric().abs() < 4.0,
        "{tag}: symmetric identity violated, z = {}",
        r.z_symmetric()
    );
    let sigma = (r.acceptance * (1.0 - r.acceptance) / r.n_valid).sqrt() * 3.0; // generous: correlated
    assert!(
        (r.acceptance - r.crooks_acceptance).abs() < 4.0 * sigma + 1e-3,
        "{tag}: acceptance {} vs 2P(<0)+P(0) {}",
        r.acceptance,
        r.crooks_acceptance
    );
}

/// The |z| a negative control must reach in at least one of the three
/// forms: 2.5 times the 4 σ a passing case may show. The planted faults are
/// sized so that the observed |z| is well above this (printed as `margin`).
const DETECTED: f64 = 10.0;

/// The largest |z| of the three forms of the identity.
fn max_z(r: &IdentityResult) -> f64 {
    r.z().abs().max(r.z_bounded().abs()).max(r.z_symmetric().abs())
}

/// The identity is violated by more than [`DETECTED`] error bars in at least
/// one form.
fn assert_violated(tag: &str, r: &IdentityResult) {
    report(tag, r);
    let z = max_z(r);
    println!(
        "{tag}: max |z| = {z:.2}, margin {:.2} x the detection threshold {DETECTED}",
        z / DETECTED
    );
    assert!(r.n_valid > 1000.0, "{tag}: too few valid proposals");
    assert!(
        z > DETECTED,
        "{tag}: broken sampler not detected with margin, z = {}, z_bounded = {}, z_h = {} (need |z| > {DETECTED})",
        r.z(),
        r.z_bounded(),
        r.z_symmetric()
    );
}

fn bending() -> Scaled<Bending> {
    exact(Bending::new(DEFAULT.kappa).unwrap())
}

fn binding() -> Scaled<Binding> {
    exact(Binding::new(1.0).unwrap())
}

const ALL_BONDS: usize = 240; // dipyramid(4): 3·82 − 6

#[test]
fn identity_holds_for_vertex_moves() {
    let (mut e, mut rng) = build(&DEFAULT, bending(), binding(), 11);
    let [v, _, _] = measure(&mut e, &mut rng, 5000, 2048, 2, [64, 0, 0], symmetric);
    assert_holds("vertex", &v);
    let [v, _, _] = measure(&mut e, &mut rng, 0, 2048, 2, [64, 0, 0], wide);
    assert_holds("vertex, wide probe", &v);
}

#[test]
fn identity_holds_for_bond_flips() {
    let (mut e, mut rng) = build(&DEFAULT, bending(), binding(), 12);
    assert_eq!(e.mesh().n_bonds(), ALL_BONDS);
    let [_, f, _] = measure(&mut e, &mut rng, 5000, 16384, 1, [0, ALL_BONDS, 0], symmetric);
    assert_holds("flip", &f);
}

/// The cache-friendly schedule samples the same ensemble: on a chain that
/// flips bonds in storage order and is renumbered along a Hilbert curve
/// every 10 sweeps, the identity holds for vertex moves and for flips.
#[test]
fn identity_holds_under_the_coherent_schedule() {
    let (e, mut rng) = build(&DEFAULT, bending(), binding(), 14);
    let mut config = *e.config();
    config.moves.flip_order = minicell::FlipOrder::Sequential;
    config.renumber_every = 10;
    let mut e = Engine::new(e.mesh().clone(), e.terms().clone(), config).unwrap();
    e.renumber_spatially();
    let [v, f, _] = measure(&mut e, &mut rng, 5000, 8192, 1, [32, ALL_BONDS, 0], symmetric);
    assert_holds("vertex, coherent schedule", &v);
    assert_holds("flip, coherent schedule", &f);
    assert!(e.mesh().is_renumbered());
}

/// The same with the flips interleaved with the vertex trials
/// (`FlipOrder::Interleaved`).
#[test]
fn identity_holds_under_the_interleaved_schedule() {
    let (e, mut rng) = build(&DEFAULT, bending(), binding(), 15);
    let mut config = *e.config();
    config.moves.flip_order = minicell::FlipOrder::Interleaved;
    config.renumber_every = 10;
    let mut e = Engine::new(e.mesh().clone(), e.terms().clone(), config).unwrap();
    e.renumber_spatially();
    let [v, f, _] = measure(&mut e, &mut rng, 5000, 8192, 1, [32, ALL_BONDS, 0], symmetric);
    assert_holds("vertex, interleaved schedule", &v);
    assert_holds("flip, interleaved schedule", &f);
}

/// The checkerboard schedule (MODEL.md §4.5) samples the same ensemble:
/// on a chain swept cube by cube (here with cubes of the smallest side, so
/// that this 82-vertex vesicle is cut into several), the identity of the
/// uniform symmetric probes holds for vertex moves, flips and exchanges.
#[test]
fn identity_holds_under_the_checkerboard_schedule() {
    let (e, mut rng) = build(&DEFAULT, bending(), binding(), 16);
    let mut config = *e.config();
    config.moves.schedule = minicell::Schedule::Checkerboard;
    let mut e = Engine::new(e.mesh().clone(), e.terms().clone(), config).unwrap();
    let [v, f, x] = measure(
        &mut e,
        &mut rng,
        5000,
        8192,
        1,
        [32, ALL_BONDS, ALL_BONDS / 4],
        symmetric,
    );
    assert_holds("vertex, checkerboard schedule", &v);
    assert_holds("flip, checkerboard schedule", &f);
    assert_holds("exchange, checkerboard schedule", &x);
    let mut plan = minicell::CellPlan::new();
    e.plan_cell_sweep(&mut plan, &mut rng);
    assert!(plan.n_cells() > 1, "one cube only");
    assert!(e.stats().cell_exits > 0);
}

#[test]
fn identity_holds_for_protein_exchanges() {
    let (mut e, mut rng) = build(&DEFAULT, bending(), binding(), 13);
    let [_, _, x] = measure(&mut e, &mut rng, 5000, 2048, 2, [0, 0, ALL_BONDS], symmetric);
    assert_holds("exchange", &x);
}

/// Negative control: the bending price of vertex moves is 50 % too large
/// (its `total()` is right), so the chain samples the wrong ensemble. (A 10 %
/// error shows at |z| ≈ 6 and 25 % at ≈ 12: detectable, but too close to the
/// threshold.)
#[test]
fn identity_detects_a_local_vertex_delta_off_by_half() {
    let b = Scaled {
        vertex: 1.5,
        ..bending()
    };
    let (mut e, mut rng) = build(&DEFAULT, b, binding(), 11);
    let [v, _, _] = measure(&mut e, &mut rng, 5000, 2048, 2, [64, 0, 0], wide);
    assert_violated("vertex, bending x1.5", &v);
}

/// Negative control: the binding change enters the flip price with the
/// wrong sign (a realistic bug). Valid flips have small bending changes
/// (acceptance ≈ 0.94 at κ = 20), so a 10 % error on the flip's *bending*
/// price is below this test's resolution (see docs/VALIDATION.md); a wrong
/// ±w is not.
#[test]
fn identity_detects_a_flip_delta_with_the_binding_sign_flipped() {
    let w = Scaled {
        flip: -1.0,
        ..binding()
    };
    let (mut e, mut rng) = build(&DEFAULT, bending(), w, 12);
    // twice the snapshots of the passing flip test: |z| ≈ 11.5 with 32 768
    let [_, f, _] = measure(&mut e, &mut rng, 5000, 65536, 1, [0, ALL_BONDS, 0], symmetric);
    assert_violated("flip, binding sign flipped", &f);
}

/// Negative control: the bending price of protein exchanges is 25 % too
/// large (vertex moves and flips are priced right).
#[test]
fn identity_detects_an_exchange_delta_off_by_a_quarter() {
    let b = Scaled {
        exchange: 1.25,
        ..bending()
    };
    let (mut e, mut rng) = build(&DEFAULT, b, binding(), 13);
    let [_, _, x] = measure(&mut e, &mut rng, 5000, 2048, 2, [0, 0, ALL_BONDS], symmetric);
    assert_violated("exchange, bending x1.25", &x);
}

/// MODEL.md §10.5: with work terms the chain is driven out of equilibrium
/// and the identities fail. The violation is second order in the
/// non-conservative part of ΔW, so it needs strong drives to show in a
/// short run.
fn work_term_run(s: &Setup, seed: u64) -> IdentityResult {
    let (mut e, mut rng) = build(s, bending(), binding(), seed);
    let [v, _, _] = measure(&mut e, &mut rng, 5000, 2048, 2, [64, 0, 0], wide);
    v
}

#[test]
fn identity_fails_with_shear() {
    let a = env("IDA", 3.0);
    let v = work_term_run(&Setup { shear: a, ..DEFAULT }, 16);
    assert_violated(&format!("vertex, a = {a}"), &v);
}

fn env(name: &str, default: f64) -> f64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}
