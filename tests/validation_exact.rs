//! Exact small cases (docs/VALIDATION.md): one vertex moving in a frozen
//! environment samples `∝ e^{−U(r)}` restricted to its accessible set `A`
//! (bond window to its frozen neighbours, distance > 1 to every other
//! vertex, the wall). `A` does not depend on where the vertex is, so the
//! exact target can be sampled *independently* of the Metropolis chain by
//! rejection: uniform points in a box, kept if the engine says the move
//! there is valid, then kept with probability `e^{−(U − U_min)}`. The chain
//! (the engine's own proposal, validity, Metropolis and commit path, via
//! `try_vertex_move`) must reproduce the histogram of those i.i.d. samples.
//!
//! What is exact here: the conditional distribution of one vertex given the
//! others. What is *not* claimed: the many-body height distribution of all
//! vertices (no closed form with the bond constraints); the many-body
//! ensemble is tested through the acceptance identity
//! (`validation_identity.rs`) and the fluctuation spectrum.
mod common;

use common::{blocking, chi2_pvalue, chi2_two_sample, tau_int};
use minicell::adhesion::Adhesion;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{
    builder, math::uniform, vec3, Constraints, Delta, Displacement, EnergyTerm, Engine, EngineConfig, Mesh,
    Requirements, Vec3, VertexMove,
};

/// A one-dimensional external potential on every vertex height,
/// `U = Σ_i ½ k (z_i − z*)²` (a custom test term with a known form).
#[derive(Clone, Copy)]
struct Harmonic {
    k: f64,
    z_star: f64,
    /// Vertex 0 may not go below this height (keeps its accessible set a
    /// single well-connected lobe, so the chain mixes fast).
    floor: f64,
    /// Factor on the *local* price only (1 = right; the negative control
    /// plants 1.5 while `total()` stays right).
    price_scale: f64,
}

impl Harmonic {
    fn u(&self, z: f64) -> f64 {
        0.5 * self.k * (z - self.z_star) * (z - self.z_star)
    }
}

impl EnergyTerm for Harmonic {
    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        if mv.vertex == 0 && mv.new_position.z < self.floor {
            return Delta::FORBIDDEN;
        }
        Delta::energy(self.price_scale * (self.u(mv.new_position.z) - self.u(mv.old_position.z)))
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(mesh.positions().iter().map(|p| self.u(p.z)).sum())
    }
}

const NSHELL: usize = 3;

fn engine<T: EnergyTerm>(terms: T, displacement: Displacement) -> Engine<T> {
    let z_ad = builder::dipyramid_bottom(NSHELL);
    let mut config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    config.moves.displacement = displacement;
    Engine::new(builder::dipyramid(NSHELL).unwrap(), terms, config).unwrap()
}

#[allow(clippy::too_many_arguments)]
/// I.i.d. samples of the exact target for vertex `v`: uniform in the box
/// `anchor + [lo, hi]` (anchor: the vertex's position in the start mesh), valid for the engine and not forbidden by a term,
/// accepted with probability `e^{−(U − u_min)}`.
fn exact_samples<T: EnergyTerm>(
    e: &mut Engine<T>,
    v: usize,
    lo: Vec3,
    hi: Vec3,
    u: impl Fn(&Vec3) -> f64,
    u_min: f64,
    want: usize,
    seed: u64,
) -> Vec<Vec3> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let anchor = builder::dipyramid(NSHELL).unwrap().position(v);
    let now = e.mesh().position(v);
    let mut out = Vec::with_capacity(want);
    let mut tries = 0u64;
    while out.len() < want {
        tries += 1;
        assert!(tries < 2_000_000_000, "rejection sampler starved");
        let d = vec3(
            lo.x + uniform(&mut rng) * (hi.x - lo.x),
            lo.y + uniform(&mut rng) * (hi.y - lo.y),
            lo.z + uniform(&mut rng) * (hi.z - lo.z),
        );
        let p = anchor + d;
        let pr = e.evaluate_vertex_move(v, p - now);
        if !(pr.valid && pr.delta.total().is_finite()) {
            continue;
        }
        // the box must contain the whole accessible set
        let margin = 0.02;
        assert!(
            (0..3).all(|a| d[a] > lo[a] + margin && d[a] < hi[a] - margin),
            "accessible set touches the sampling box at {d:?}"
        );
        if uniform(&mut rng) < (-(u(&p) - u_min)).exp() {
            out.push(p);
        }
    }
    out
}

/// Metropolis chain of vertex `v` alone (everything else frozen), with the
/// engine's proposal plus an optional drift; records the position every
/// `thin` trials.
fn chain<T: EnergyTerm>(e: &mut Engine<T>, v: usize, n: usize, thin: usize, drift: Vec3, seed: u64) -> Vec<Vec3> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    for _ in 0..20_000 {
        let d = e.propose_displacement(&mut rng) + drift;
        e.try_vertex_move(v, d, &mut rng);
    }
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        for _ in 0..thin {
            let d = e.propose_displacement(&mut rng) + drift;
            e.try_vertex_move(v, d, &mut rng);
        }
        out.push(e.mesh().position(v));
    }
    out
}

fn histogram(z: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<f64> {
    let mut h = vec![0.0; bins];
    for &x in z {
        let b = ((x - lo) / (hi - lo) * bins as f64).floor();
        assert!(b >= 0.0 && (b as usize) < bins, "sample {x} outside [{lo}, {hi})");
        h[b as usize] += 1.0;
    }
    h
}

/// Adhesion only (κ = 0), acting on the top apex with the "substrate" just
/// below it (`z_ad = z_top − 0.4`, band width 0.5; below `z_ad` the term
/// forbids the move, i.e. a floor): the fraction of time the apex spends
/// inside the band equals the exact Boltzmann weight
/// `V_in e^{E} / (V_in e^{E} + V_out)` of its accessible volume — realised by
/// the i.i.d. sampler, whose acceptance encodes exactly that weight.
fn adhesion_band_case(strength: f64, displacement: Displacement, seed: u64) {
    let top = builder::dipyramid(NSHELL).unwrap().position(0).z;
    let ad = Adhesion::new(strength, top - 0.4, 0.5).unwrap();
    let mut e = engine(ad, displacement);
    let v = 0;
    let (lo, hi) = (vec3(-1.6, -1.6, -0.45), vec3(1.6, 1.6, 1.1));
    let u = |p: &Vec3| if ad.is_adhered(p.z) { -strength } else { 0.0 };
    let exact = exact_samples(&mut e, v, lo, hi, u, -strength, 40_000, seed);
    let p_exact = exact.iter().filter(|p| ad.is_adhered(p.z)).count() as f64 / exact.len() as f64;
    let se_exact = (p_exact * (1.0 - p_exact) / exact.len() as f64).sqrt();

    let run = chain(&mut e, v, 100_000, 10, Vec3::zeros(), seed + 1);
    let inside: Vec<f64> = run.iter().map(|p| ad.is_adhered(p.z) as u8 as f64).collect();
    let b = blocking(&inside, 32);
    let z = (b.mean - p_exact) / (b.err * b.err + se_exact * se_exact).sqrt();
    println!(
        "E_ad = {strength}, {displacement:?}: P(in band) chain {:.4} +- {:.4} (inefficiency {:.1}), exact {p_exact:.4} +- {se_exact:.4}, z = {z:+.2}",
        b.mean,
        b.err,
        b.inefficiency()
    );
    assert!(z.abs() < 4.0, "band occupancy off by {z} sigma");
    assert!(b.err < 0.01, "chain too short for a sharp test");
    // and the weight really matters: without it the occupancy would differ
    let free_in = exact_samples(&mut e, v, lo, hi, |_| 0.0, 0.0, 20_000, seed + 2)
        .iter()
        .filter(|p| ad.is_adhered(p.z))
        .count() as f64
        / 20_000.0;
    println!("   (no adhesion: exact P(in band) = {free_in:.4})");
    assert!((free_in - p_exact).abs() > 10.0 * (se_exact + b.err));
}

#[test]
fn adhesion_band_occupancy_matches_the_exact_weight() {
    adhesion_band_case(1.0, Displacement::Reference, 100);
    adhesion_band_case(2.0, Displacement::Reference, 200);
    adhesion_band_case(1.0, Displacement::UniformBall, 300);
}

/// Harmonic potential on the heights (custom term), top apex moving alone:
/// its height histogram matches the exact one by a two-sample χ² test.
/// `price_scale` multiplies the price the chain sees (1 for the real test);
/// the exact samples always use the true `U`.
fn harmonic_case(drift: Vec3, displacement: Displacement, price_scale: f64, seed: u64) -> f64 {
    let top = builder::dipyramid(NSHELL).unwrap().position(0).z;
    let h = Harmonic {
        k: 12.0,
        z_star: top + 0.3,
        floor: top - 0.4,
        price_scale,
    };
    let mut e = engine(h, displacement);
    let v = 0;
    let (lo, hi) = (vec3(-1.6, -1.6, -0.45), vec3(1.6, 1.6, 1.1));
    let exact = exact_samples(&mut e, v, lo, hi, |p| h.u(p.z), 0.0, 40_000, seed);
    // thin by 5 τ_int of the height
    let probe = chain(&mut e.clone(), v, 20_000, 1, drift, seed + 1);
    let tau = tau_int(&probe.iter().map(|p| p.z).collect::<Vec<_>>());
    let thin = (5.0 * tau).ceil() as usize;
    let run = chain(&mut e, v, 40_000, thin, drift, seed + 2);
    let (lo, hi) = (top - 0.45, top + 1.1);
    let ha = histogram(&exact.iter().map(|p| p.z).collect::<Vec<_>>(), lo, hi, 31);
    let hb = histogram(&run.iter().map(|p| p.z).collect::<Vec<_>>(), lo, hi, 31);
    let (chi2, dof) = chi2_two_sample(&ha, &hb, 20.0);
    let p = chi2_pvalue(chi2, dof);
    let mz = |s: &[Vec3]| s.iter().map(|p| p.z).sum::<f64>() / s.len() as f64;
    println!(
        "harmonic k = {}, price x{price_scale}, drift {drift:?}, {displacement:?}: tau_int {tau:.1} trials (thin {thin}), chi2 = {chi2:.1} / {dof} dof, p = {p:.3e}; <z> exact {:.4} chain {:.4}",
        h.k,
        mz(&exact),
        mz(&run)
    );
    p
}

#[test]
fn height_histogram_in_a_harmonic_potential_matches_the_exact_one() {
    let p = harmonic_case(Vec3::zeros(), Displacement::Reference, 1.0, 400);
    assert!(p > 1e-4, "chi2 test failed, p = {p}");
    let p = harmonic_case(Vec3::zeros(), Displacement::UniformBall, 1.0, 500);
    assert!(p > 1e-4, "chi2 test failed, p = {p}");
}

/// Negative control: a proposal with a small drift (2 % of the step size,
/// downwards) breaks the symmetry `q(δ) = q(−δ)`; the same χ² test sees it.
#[test]
fn height_histogram_detects_a_drifting_proposal() {
    let s = EngineConfig::default().moves.step_size;
    let p = harmonic_case(vec3(0.0, 0.0, -0.02 * s), Displacement::Reference, 1.0, 600);
    assert!(p < 1e-8, "biased proposal not detected, p = {p}");
}

/// Negative control: the term's local price is 50 % too large while its
/// `total()` is right (the chain then samples `e^{−1.5 U}`); the same χ² test
/// sees it. The threshold is 1e-8, four orders of magnitude below the 1e-4 a
/// passing case must clear. (The accessible set, not the potential, shapes
/// most of this histogram: a 10 % error moves ⟨z⟩ by only 0.002 and gives
/// p ≈ 0.07, below this test's resolution.)
#[test]
fn height_histogram_detects_a_local_price_off_by_half() {
    let p = harmonic_case(Vec3::zeros(), Displacement::Reference, 1.5, 700);
    assert!(p < 1e-8, "wrong local price not detected, p = {p}");
}

/// The two χ² helpers themselves: a fair histogram passes, a skewed one fails.
#[test]
fn chi2_helpers_are_calibrated() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut a = vec![0.0; 10];
    let mut b = vec![0.0; 10];
    let mut c = vec![0.0; 10];
    for _ in 0..50_000 {
        a[(uniform(&mut rng) * 10.0) as usize] += 1.0;
        b[(uniform(&mut rng) * 10.0) as usize] += 1.0;
        c[(uniform(&mut rng).powf(1.05) * 10.0) as usize] += 1.0;
    }
    let (x, d) = chi2_two_sample(&a, &b, 20.0);
    assert!(chi2_pvalue(x, d) > 1e-3);
    let (x, d) = chi2_two_sample(&a, &c, 20.0);
    assert!(chi2_pvalue(x, d) < 1e-6);
    // Q(a, x) against known values: χ²(10 dof) = 18.307 → p = 0.05; χ²(3) = 11.345 → 0.01
    assert!((chi2_pvalue(18.307, 10) - 0.05).abs() < 1e-4);
    assert!((chi2_pvalue(11.345, 3) - 0.01).abs() < 1e-4);
}
