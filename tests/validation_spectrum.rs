//! Helfrich fluctuation spectrum (MODEL.md §10.6, docs/VALIDATION.md): the
//! estimator is tested here on synthetic surfaces with imposed modes of
//! known amplitude (fast), and κ_fit on one short run against a measured
//! window; the long runs that measure κ_fit are the ignored test at the end
//! and `examples/validation_report.rs` (numbers in docs/VALIDATION.md).
mod common;

use common::{fit_kappa, gauss_legendre, lm_index, milner_safran, mode_power, radial_modes, real_ylm, Quadrature};
use minicell::bending::Bending;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, math::uniform, vec3, Engine, EngineConfig, Mesh, Vec3};
use std::f64::consts::PI;

const LMAX: usize = 12;

#[test]
fn real_spherical_harmonics_are_orthonormal_and_match_closed_forms() {
    // Gauss–Legendre in cos θ × uniform φ integrates Y_lm Y_l'm' (degree ≤ 24) exactly
    let (x, w) = gauss_legendre(20);
    let nphi = 32;
    let n = (LMAX + 1) * (LMAX + 1);
    let mut gram = vec![0.0; n * n];
    for (ct, wt) in x.iter().zip(&w) {
        let st = (1.0 - ct * ct).sqrt();
        for k in 0..nphi {
            let phi = 2.0 * PI * k as f64 / nphi as f64;
            let y = real_ylm(LMAX, &vec3(st * phi.cos(), st * phi.sin(), *ct));
            let wq = wt * 2.0 * PI / nphi as f64;
            for a in 0..n {
                for b in 0..n {
                    gram[a * n + b] += wq * y[a] * y[b];
                }
            }
        }
    }
    for a in 0..n {
        for b in 0..n {
            let want = if a == b { 1.0 } else { 0.0 };
            assert!(
                (gram[a * n + b] - want).abs() < 1e-12,
                "<Y_{a}, Y_{b}> = {}",
                gram[a * n + b]
            );
        }
    }
    // closed forms (no Condon–Shortley phase)
    let p = vec3(0.3, -0.5, 0.7).normalize();
    let y = real_ylm(3, &p);
    let c = |v: f64| (v / (4.0 * PI)).sqrt();
    assert!((y[lm_index(0, 0)] - c(1.0)).abs() < 1e-14);
    assert!((y[lm_index(1, 0)] - c(3.0) * p.z).abs() < 1e-14);
    assert!((y[lm_index(1, 1)] - c(3.0) * p.x).abs() < 1e-14);
    assert!((y[lm_index(1, -1)] - c(3.0) * p.y).abs() < 1e-14);
    assert!((y[lm_index(2, 0)] - c(5.0) * 0.5 * (3.0 * p.z * p.z - 1.0)).abs() < 1e-14);
    assert!((y[lm_index(2, 2)] - c(15.0) * 0.5 * (p.x * p.x - p.y * p.y)).abs() < 1e-14);
    assert!((y[lm_index(2, -1)] - c(15.0) * p.y * p.z).abs() < 1e-14);
    assert!((y[lm_index(3, -3)] - c(35.0 / 8.0) * (3.0 * p.x * p.x * p.y - p.y.powi(3))).abs() < 1e-14);
}

/// A valid icosphere start (shortest bond 1.05), as in the report example.
fn icosphere_start(f: usize) -> Mesh {
    let unit = builder::icosphere(f, 1.0).unwrap();
    let (lo, _) = unit.bond_length_range();
    builder::icosphere(f, 1.05 / lo).unwrap()
}

/// A thermalised, irregular triangulation (κ = 20, 1000 sweeps from the icosphere).
fn thermalised() -> Mesh {
    let mut e = Engine::new(
        icosphere_start(12),
        Bending::new(20.0).unwrap(),
        EngineConfig::default(),
    )
    .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    e.run(1000, &mut rng);
    e.mesh().clone()
}

/// Puts every vertex at `R (1 + Σ a_lm Y_lm(n̂_i))` along its own direction
/// from the centroid (keeping the mesh's irregular angular sampling and its
/// triangulation) and returns the new positions.
fn impose(mesh: &Mesh, a: &[f64], r: f64) -> Vec<Vec3> {
    let c = mesh.center_of_mass();
    mesh.positions()
        .iter()
        .map(|p| {
            let n = (p - c).normalize();
            let y = real_ylm(LMAX, &n);
            let s: f64 = a.iter().zip(&y).map(|(x, y)| x * y).sum();
            n * (r * (1.0 + s))
        })
        .collect()
}

/// Random amplitudes with `⟨a_lm²⟩ = A_l` for 2 ≤ l ≤ 12 (a Milner–Safran-like
/// spectrum with the κ = 20 thermal amplitudes), none at l < 2.
fn random_modes(seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut a = vec![0.0; (LMAX + 1) * (LMAX + 1)];
    let mut target = vec![0.0; LMAX + 1];
    for l in 2..=LMAX {
        let amp = milner_safran(l, 20.0, 0.0).sqrt();
        for m in -(l as i64)..=l as i64 {
            // Box–Muller
            let (u1, u2) = (uniform(&mut rng).max(1e-300), uniform(&mut rng));
            let g = (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos();
            a[lm_index(l, m)] = amp * g;
        }
        target[l] = mode_power(&a, LMAX)[l];
    }
    (a, target)
}

/// Worst relative error of the recovered per-l power (2 ≤ l ≤ 10) and of
/// the individual coefficients (relative to the rms amplitude of their l).
fn recovery(mesh: &Mesh, q: Quadrature, seed: u64) -> (f64, f64, f64) {
    let (a, target) = random_modes(seed);
    let pos = impose(mesh, &a, 12.0);
    let u = radial_modes(&pos, mesh.triangles(), LMAX, q);
    let p = mode_power(&u, LMAX);
    let mut worst_power: f64 = 0.0;
    let mut worst_coeff: f64 = 0.0;
    let mut mean_ratio = 0.0;
    for l in 2..=10 {
        let rel = p[l] / target[l] - 1.0;
        mean_ratio += rel / 9.0;
        worst_power = worst_power.max(rel.abs());
        for m in -(l as i64)..=l as i64 {
            let k = lm_index(l, m);
            worst_coeff = worst_coeff.max((u[k] - a[k]).abs() / target[l].sqrt());
        }
    }
    (worst_power, worst_coeff, mean_ratio)
}

#[test]
fn solid_angle_weights_sum_to_four_pi() {
    for mesh in [builder::dipyramid(17).unwrap(), icosphere_start(12), thermalised()] {
        let c = mesh.center_of_mass();
        let w = common::quadrature_weights(mesh.positions(), mesh.triangles(), &c, 1.0, Quadrature::SolidAngle);
        let s: f64 = w.iter().sum();
        assert!((s - 4.0 * PI).abs() < 1e-9, "Σ w = {s}");
        assert!(w.iter().all(|&x| x > 0.0));
    }
}

#[test]
fn estimator_recovers_imposed_modes_on_regular_and_thermalised_meshes() {
    // (name, mesh, tolerance on the worst per-l power, on the worst coefficient)
    // The dipyramid's projected directions are very unevenly spaced (flat
    // faces), hence its looser tolerance; it is not a mesh the runs measure.
    let meshes = [
        ("icosphere N=1442", icosphere_start(12), 0.04, 0.15),
        ("thermalised N=1442", thermalised(), 0.04, 0.15),
        (
            "dipyramid N=1447 directions",
            builder::dipyramid(17).unwrap(),
            0.06,
            0.25,
        ),
    ];
    for (name, mesh, tol_p, tol_c) in &meshes {
        for seed in [1, 2, 3] {
            let (wp, wc, mean) = recovery(mesh, Quadrature::SolidAngle, seed);
            let (wpa, _, mean_a) = recovery(mesh, Quadrature::Area, seed);
            println!(
                "{name}, seed {seed}: solid angle: worst |P_l/P_l^imposed - 1| = {wp:.4} (mean {mean:+.4}), worst coeff error {wc:.4} rms; \
                 area weights: worst {wpa:.4} (mean {mean_a:+.4})"
            );
            assert!(wp < *tol_p, "{name}: power of some l off by {wp}");
            assert!(wc < *tol_c, "{name}: a coefficient off by {wc} of its rms");
            assert!(mean.abs() < 0.01, "{name}: mean power bias {mean}");
            // the area-weighted alternative overestimates the power (κ_fit low)
            assert!(
                mean_a > 2.0 * mean.abs() + 0.01,
                "{name}: area weights unexpectedly unbiased"
            );
        }
    }
}

/// The fit itself: an exact Milner–Safran spectrum gives back (κ, σ̄).
#[test]
fn milner_safran_fit_inverts_the_formula() {
    for (kappa, sigma) in [(20.0, 0.0), (10.0, 7.5), (15.3, -2.0)] {
        let p: Vec<f64> = (0..=LMAX)
            .map(|l| if l < 2 { 1.0 } else { milner_safran(l, kappa, sigma) })
            .collect();
        for (lo, hi) in [(2, 9), (3, 9), (6, 9), (3, 6)] {
            let (k, s) = fit_kappa(&p, lo, hi);
            assert!(
                (k - kappa).abs() < 1e-9 * kappa && (s - sigma).abs() < 1e-7,
                "({lo},{hi}): {k} {s}"
            );
        }
    }
}

/// `⟨|u_l|²⟩_m`, l = 0..=LMAX, of a protein-free vesicle with bending
/// rigidity `kappa` started from `start`: `equil` sweeps, then the mean over
/// `samples` snapshots `every` sweeps apart.
fn measured_spectrum(start: Mesh, kappa: f64, seed: u64, equil: u64, samples: u64, every: u64) -> Vec<f64> {
    measured_spectrum_with(start, kappa, EngineConfig::default(), seed, equil, samples, every)
}

/// [`measured_spectrum`] under the move configuration `config`.
fn measured_spectrum_with(
    start: Mesh,
    kappa: f64,
    config: EngineConfig,
    seed: u64,
    equil: u64,
    samples: u64,
    every: u64,
) -> Vec<f64> {
    let mut e = Engine::new(start, Bending::new(kappa).unwrap(), config).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    e.run(equil, &mut rng);
    let mut acc = vec![0.0; LMAX + 1];
    for _ in 0..samples {
        e.run(every, &mut rng);
        let m = e.mesh();
        let p = mode_power(
            &radial_modes(m.positions(), m.triangles(), LMAX, Quadrature::SolidAngle),
            LMAX,
        );
        for (a, b) in acc.iter_mut().zip(&p) {
            *a += b / samples as f64;
        }
    }
    acc
}

/// κ from the spectrum, short enough for every `cargo test` (N = 642,
/// κ = 20, one run of 2000 + 10 000 sweeps, a snapshot every 20; 16 s wall,
/// 15 s CPU in the test profile on the shared 2-core development machine):
/// κ_fit over l ∈ [4, 10] must lie in [0.44, 0.65] κ. These modes relax
/// within the run; ranges that start at l = 2 or 3 scattered by 9–23 %
/// between seeds at this length, [4, 10] by 4 %.
///
/// The window is measured, not assumed: 10 seeds gave κ_fit/κ = 0.545 with
/// a standard deviation of 0.024 between seeds (0.504 … 0.575; seed 1, the
/// one used here, 0.525), and the window is that mean ± 4.4 s.d. It lies
/// below 1 for the same reason as the long runs' (docs/VALIDATION.md §3),
/// more so at this small N. A bending rigidity fed in wrong by a factor 2
/// falls far outside: this test with the run made at 2κ (fitted as if at κ)
/// fails with 1.063, with the run at κ/2 with 0.229 (seed 2: 1.183 and
/// 0.269); so would any fault that scales the bending price or the spectrum
/// by 2.
#[test]
fn kappa_from_a_short_spectrum_run_is_in_the_measured_window() {
    let kappa = 20.0;
    let p = measured_spectrum(icosphere_start(8), kappa, 1, 2000, 500, 20);
    let ratio = fit_kappa(&p, 4, 10).0 / kappa;
    println!("N = 642, kappa = {kappa}: kappa_fit/kappa over l in [4, 10] = {ratio:.3}");
    assert!(
        (0.44..=0.65).contains(&ratio),
        "kappa_fit/kappa = {ratio:.3}, outside the measured window [0.44, 0.65]"
    );
}

/// The same short run under the checkerboard schedule (MODEL.md §4.5,
/// cubes of side 6.8 on a vesicle of radius ≈ 7: a few dozen cubes) lands
/// in the same window.
#[test]
fn kappa_from_a_short_spectrum_run_under_the_checkerboard_schedule() {
    let kappa = 20.0;
    let mut config = EngineConfig::default();
    config.moves.schedule = minicell::Schedule::Checkerboard;
    let p = measured_spectrum_with(icosphere_start(8), kappa, config, 1, 2000, 500, 20);
    let ratio = fit_kappa(&p, 4, 10).0 / kappa;
    println!("N = 642, kappa = {kappa}, checkerboard: kappa_fit/kappa over l in [4, 10] = {ratio:.3}");
    assert!(
        (0.44..=0.65).contains(&ratio),
        "kappa_fit/kappa = {ratio:.3}, outside the measured window [0.44, 0.65]"
    );
}

/// The long measurement (≈ 6 min of CPU in the test profile): N = 1442,
/// κ = 20 and κ = 10, 2 runs each of 10 000 + 30 000 sweeps. Checks that
/// κ_fit (l ∈ [3, 9]) lies between 0.6 κ and 1.05 κ and that κ_fit/κ agrees
/// between the two κ within 3 σ (proportionality). The full table with more
/// runs and sizes comes from `examples/validation_report.rs`.
#[test]
#[ignore = "long measurement: N = 1442, 4 runs of 40 000 sweeps (≈ 6 min CPU); run with --ignored --nocapture"]
fn kappa_fit_is_proportional_to_kappa() {
    let mut ratios = Vec::new();
    for kappa in [20.0, 10.0] {
        let fits: Vec<f64> = (0..2u64)
            .map(|run| {
                fit_kappa(
                    &measured_spectrum(icosphere_start(12), kappa, 77 + run, 10_000, 300, 100),
                    3,
                    9,
                )
                .0
            })
            .collect();
        let r: Vec<f64> = fits.iter().map(|k| k / kappa).collect();
        let (m, se) = (common::mean(&r), common::std_err(&r));
        println!("kappa = {kappa}: kappa_fit/kappa = {m:.3} +- {se:.3} (runs {r:?})");
        assert!(m > 0.6 && m < 1.05, "kappa_fit/kappa = {m}");
        ratios.push((m, se));
    }
    let (a, b) = (ratios[0], ratios[1]);
    let z = (a.0 - b.0) / (a.1 * a.1 + b.1 * b.1).sqrt().max(0.01);
    assert!(z.abs() < 3.0, "kappa_fit not proportional to kappa: {a:?} vs {b:?}");
}
