//! Long statistical-physics validation runs (results in
//! `docs/VALIDATION.md`).
//!
//! ```text
//! cargo run --release --example validation_report -- spectrum \
//!     --nshell 17 --kappa 20 --runs 4 --equil 10000 --sweeps 40000 --every 50 --seed 1
//! cargo run --release --example validation_report -- relax --nshell 17 --kappa 20 --sweeps 20000
//! ```
//!
//! `spectrum`: protein-free quasi-spherical vesicle (bending only, no
//! substrate, no wall, no recentering), radial modes `u_lm` about the vertex
//! centroid with solid-angle quadrature, `⟨|u_l|²⟩_m` averaged over
//! snapshots, Milner–Safran fit per run and over independent runs
//! (MODEL.md §10.6). Each run prints one `run` line; the last lines are the
//! `summary` table (mean ± standard error over runs).
//!
//! `relax`: time series of the reduced volume and of `⟨|u_2|²⟩` from the
//! start mesh, to choose the equilibration length.
#[path = "../tests/common/mod.rs"]
mod common;

use common::{fit_kappa, mean, mode_power, radial_modes, std_err, tau_int, Quadrature};
use minicell::bending::Bending;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, Constraints, Engine, EngineConfig, Mesh};

const LMAX: usize = 12;
const RANGES: [(usize, usize); 5] = [(2, 9), (3, 9), (3, 6), (6, 9), (4, 12)];

struct Args {
    cmd: String,
    nshell: usize,
    kappa: f64,
    runs: usize,
    equil: u64,
    sweeps: u64,
    every: u64,
    seed: u64,
    start: String,
}

fn parse() -> Args {
    let mut v: Vec<String> = std::env::args().collect();
    if v.get(1).map(String::as_str) == Some("refit") {
        v.truncate(2);
    }
    let mut a = Args {
        cmd: v.get(1).cloned().unwrap_or_else(|| "spectrum".into()),
        nshell: 17,
        kappa: 20.0,
        runs: 4,
        equil: 10_000,
        sweeps: 40_000,
        every: 50,
        seed: 1,
        start: "dipyramid".into(),
    };
    let mut i = 2;
    while i + 1 < v.len() {
        let val = &v[i + 1];
        match v[i].as_str() {
            "--nshell" => a.nshell = val.parse().unwrap(),
            "--kappa" => a.kappa = val.parse().unwrap(),
            "--runs" => a.runs = val.parse().unwrap(),
            "--equil" => a.equil = val.parse().unwrap(),
            "--sweeps" => a.sweeps = val.parse().unwrap(),
            "--every" => a.every = val.parse().unwrap(),
            "--seed" => a.seed = val.parse().unwrap(),
            "--start" => a.start = val.clone(),
            o => panic!("unknown option {o}"),
        }
        i += 2;
    }
    a
}

fn start_mesh(a: &Args) -> Mesh {
    match a.start.as_str() {
        "dipyramid" => builder::dipyramid(a.nshell).unwrap(),
        // geodesic icosphere of frequency `nshell` (10 f² + 2 vertices),
        // scaled so that its shortest bond is 1.05
        "icosphere" => icosphere_start(a.nshell),
        s => panic!("unknown start mesh {s} (dipyramid | icosphere)"),
    }
}

/// A geodesic icosphere of frequency `f` scaled so that its shortest bond is
/// 1.05 (a valid start: every bond in [1, 1.7], every pair farther than 1).
fn icosphere_start(f: usize) -> Mesh {
    let unit = builder::icosphere(f, 1.0).unwrap();
    let (lo, hi) = unit.bond_length_range();
    let r = 1.05 / lo;
    assert!(hi * r < 1.7, "icosphere bond ratio too large");
    builder::icosphere(f, r).unwrap()
}

fn vertex_count(a: &Args) -> usize {
    match a.start.as_str() {
        "icosphere" => 10 * a.nshell * a.nshell + 2,
        _ => builder::dipyramid_vertex_count(a.nshell),
    }
}

fn engine(a: &Args) -> Engine<Bending> {
    let config = EngineConfig {
        constraints: Constraints::default(),
        ..EngineConfig::default()
    };
    Engine::new(start_mesh(a), Bending::new(a.kappa).unwrap(), config).unwrap()
}

fn reduced_volume(m: &Mesh) -> f64 {
    let a = m.total_area();
    let r = (a / (4.0 * std::f64::consts::PI)).sqrt();
    m.volume() / (4.0 / 3.0 * std::f64::consts::PI * r * r * r)
}

fn relax(a: &Args) {
    let mut e = engine(a);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(a.seed);
    println!("# sweep reduced_volume area u2 u3 u6");
    let t = std::time::Instant::now();
    for s in 0..=a.sweeps {
        if s % a.every == 0 {
            let m = e.mesh();
            let p = mode_power(
                &radial_modes(m.positions(), m.triangles(), 6, Quadrature::SolidAngle),
                6,
            );
            println!(
                "{s} {:.5} {:.2} {:.4e} {:.4e} {:.4e}",
                reduced_volume(m),
                m.total_area(),
                p[2],
                p[3],
                p[6]
            );
        }
        e.sweep(&mut rng);
    }
    eprintln!("{:.3} ms/sweep", 1e3 * t.elapsed().as_secs_f64() / a.sweeps as f64);
}

fn spectrum(a: &Args) {
    let n = vertex_count(a);
    println!(
        "# spectrum N={n} kappa={} runs={} equil={} sweeps={} every={} seed={} start={}",
        a.kappa, a.runs, a.equil, a.sweeps, a.every, a.seed, a.start
    );
    let mut fits: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut powers: Vec<Vec<f64>> = Vec::new();
    for r in 0..a.runs {
        let seed = a.seed * 1000 + r as u64;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut e = engine(a);
        let t = std::time::Instant::now();
        e.run(a.equil, &mut rng);
        e.reset_stats();
        let mut acc = vec![0.0; LMAX + 1];
        let mut series3 = Vec::new();
        let mut series6 = Vec::new();
        let mut rv = Vec::new();
        let mut samples = 0usize;
        let mut done = 0;
        while done < a.sweeps {
            e.run(a.every, &mut rng);
            done += a.every;
            let m = e.mesh();
            let p = mode_power(
                &radial_modes(m.positions(), m.triangles(), LMAX, Quadrature::SolidAngle),
                LMAX,
            );
            for (x, y) in acc.iter_mut().zip(&p) {
                *x += y;
            }
            series3.push(p[3]);
            series6.push(p[6]);
            rv.push(reduced_volume(m));
            samples += 1;
        }
        for x in acc.iter_mut() {
            *x /= samples as f64;
        }
        let f: Vec<(f64, f64)> = RANGES.iter().map(|&(lo, hi)| fit_kappa(&acc, lo, hi)).collect();
        let st = e.stats();
        print!(
            "run {r} seed {seed} samples {samples} time_s {:.1} vacc {:.3} facc {:.4} v_red {:.4} tau3 {:.1} tau6 {:.1} |",
            t.elapsed().as_secs_f64(),
            st.vertex.acceptance(),
            st.flip.acceptance(),
            mean(&rv),
            tau_int(&series3),
            tau_int(&series6)
        );
        for (&(lo, hi), (k, s)) in RANGES.iter().zip(&f) {
            print!(" k[{lo},{hi}] {k:.3} s {s:.2}");
        }
        print!(" | P_l");
        for p in acc.iter().skip(2) {
            print!(" {p:.4e}");
        }
        println!();
        fits.push(f);
        powers.push(acc);
    }
    // pooled spectrum (mean over runs) and its fit
    let pooled: Vec<f64> = (0..=LMAX)
        .map(|l| mean(&powers.iter().map(|p| p[l]).collect::<Vec<_>>()))
        .collect();
    println!("summary N={n} kappa={} runs={}", a.kappa, a.runs);
    for (j, &(lo, hi)) in RANGES.iter().enumerate() {
        let ks: Vec<f64> = fits.iter().map(|f| f[j].0).collect();
        let ss: Vec<f64> = fits.iter().map(|f| f[j].1).collect();
        let (kp, sp) = fit_kappa(&pooled, lo, hi);
        println!(
            "summary l=[{lo},{hi}] kappa_fit {:.3} +- {:.3} (runs) sigma {:.2} +- {:.2} | pooled kappa {kp:.3} sigma {sp:.2} | kappa_fit/kappa {:.4} +- {:.4}",
            mean(&ks),
            std_err(&ks),
            mean(&ss),
            std_err(&ss),
            mean(&ks) / a.kappa,
            std_err(&ks) / a.kappa
        );
    }
    print!("summary P_l (l=2..{LMAX}, mean over runs +- se):");
    for l in 2..=LMAX {
        let v: Vec<f64> = powers.iter().map(|p| p[l]).collect();
        print!(" {:.4e}+-{:.1e}", mean(&v), std_err(&v));
    }
    println!();
}

/// `refit FILE LO HI`: re-fits the per-run spectra (`P_l` columns of the
/// `run` lines, l = 2..12) of a `spectrum` output file over another l-range.
fn refit() {
    let v: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&v[2]).unwrap();
    let (lo, hi): (usize, usize) = (v[3].parse().unwrap(), v[4].parse().unwrap());
    let kappa: f64 = text
        .lines()
        .next()
        .and_then(|l| l.split_whitespace().find_map(|w| w.strip_prefix("kappa=")))
        .and_then(|k| k.parse().ok())
        .unwrap();
    let mut ks = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("run ")) {
        let p: Vec<f64> = line
            .split("| P_l")
            .nth(1)
            .unwrap()
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let mut power = vec![1.0, 1.0];
        power.extend(p);
        ks.push(fit_kappa(&power, lo, hi));
    }
    let k: Vec<f64> = ks.iter().map(|x| x.0).collect();
    let s: Vec<f64> = ks.iter().map(|x| x.1).collect();
    println!(
        "refit {} l=[{lo},{hi}] kappa={kappa} runs={}: kappa_fit {:.3} +- {:.3}, sigma {:.2} +- {:.2}, kappa_fit/kappa {:.4} +- {:.4}; per run {:?}",
        v[2],
        k.len(),
        mean(&k),
        std_err(&k),
        mean(&s),
        std_err(&s),
        mean(&k) / kappa,
        std_err(&k) / kappa,
        k.iter().map(|x| (x * 1000.0).round() / 1000.0).collect::<Vec<_>>()
    );
}

fn main() {
    let a = parse();
    match a.cmd.as_str() {
        "spectrum" => spectrum(&a),
        "relax" => relax(&a),
        "refit" => refit(),
        c => panic!("unknown command {c} (spectrum | relax | refit)"),
    }
}
