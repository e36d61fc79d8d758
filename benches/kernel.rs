//! Criterion benches of the kernel: single trials per move type with each
//! term alone and with all five, and whole sweeps of the paper's scenes.
//!
//! Run: `cargo bench --bench kernel` (add `-- <filter>` to select).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{builder, vec3, EnergyTerm, Engine, Isa};

type Terms = (
    Option<Bending>,
    Option<Binding>,
    Option<ActiveForce>,
    Option<Adhesion>,
    Option<Shear>,
);

/// The paper's parameter set (MODEL.md §9) with each term switched on or off.
fn terms(nshell: usize, on: [bool; 5], shear_rate: f64) -> Terms {
    let z_ad = builder::dipyramid_bottom(nshell);
    (
        on[0].then(|| Bending::new(20.0).unwrap()),
        on[1].then(|| Binding::new(1.0).unwrap()),
        on[2].then(|| ActiveForce::new(2.0).unwrap()),
        on[3].then(|| Adhesion::new(3.0, z_ad, 1.0).unwrap()),
        (on[4] && shear_rate > 0.0).then(|| Shear::new(shear_rate, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap()),
    )
}

/// An engine at the given size with `proteins` random proteins, relaxed for
/// `warm` sweeps so that the mesh is irregular.
fn engine<T: EnergyTerm>(nshell: usize, proteins: usize, t: T, warm: u64) -> (Engine<T>, Xoshiro256PlusPlus) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12345);
    let mut mesh = builder::dipyramid(nshell).unwrap();
    mesh.place_random_proteins(proteins, 1.0, &mut rng).unwrap();
    let e = minicell_testkit::warmed_engine(mesh, t, nshell, warm, &mut rng);
    (e, rng)
}

/// Untimed sweeps before a sweep is timed, as in `error_vs_time speed`: a
/// fresh dipyramid's flip acceptance is ~10× below its relaxed value for the
/// first tens of sweeps (and longer at large N), so fewer would time unlike
/// states at different sizes.
const RELAX: u64 = 300;

const NAMES: [&str; 5] = ["bending", "binding", "active", "adhesion", "shear"];

fn trials(c: &mut Criterion) {
    let mut g = c.benchmark_group("trial_n1447");
    let mut cases: Vec<(String, [bool; 5])> = vec![("none".into(), [false; 5])];
    for k in 0..5 {
        let mut on = [false; 5];
        on[k] = true;
        cases.push((NAMES[k].into(), on));
    }
    cases.push(("all".into(), [true; 5]));
    for (name, on) in cases {
        let (mut e, mut rng) = engine(17, 50, terms(17, on, 0.01), 50);
        let n = e.mesh().n_vertices();
        let nb = e.mesh().n_bonds();
        let mut i = 0usize;
        g.bench_function(BenchmarkId::new("vertex_move", &name), |b| {
            b.iter(|| {
                let d = e.propose_displacement(&mut rng);
                i = if i + 1 == n { 0 } else { i + 1 };
                e.try_vertex_move(i, d, &mut rng)
            })
        });
        g.bench_function(BenchmarkId::new("bond_flip", &name), |b| {
            b.iter(|| {
                let k = minicell::math::uniform_index(&mut rng, nb);
                e.try_flip(k, &mut rng)
            })
        });
    }
    g.finish();
}

fn scenes(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep_n1447");
    g.sample_size(20);
    let scenes: [(&str, usize, [bool; 5], f64); 6] = [
        ("dummy_no_terms", 0, [false; 5], 0.0),
        ("bending_only", 0, [true, false, false, false, false], 0.0),
        ("protein_free_adhered", 0, [true, false, false, true, false], 0.0),
        ("protein_free_adhered_shear", 0, [true, false, false, true, true], 0.01),
        ("polar", 50, [true, true, true, true, false], 0.0),
        ("polar_shear", 50, [true, true, true, true, true], 0.01),
    ];
    for (name, np, on, a) in scenes {
        let (mut e, mut rng) = engine(17, np, terms(17, on, a), RELAX);
        g.throughput(Throughput::Elements(1));
        g.bench_function(name, |b| b.iter(|| e.sweep(&mut rng)));
    }
    g.finish();
}

/// The polar scene's sweep on each copy of the trial code this CPU has
/// (`Engine::set_isa`; the same bits on each, docs/PERFORMANCE.md §1.18).
fn instruction_sets(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep_n1447_isa");
    g.sample_size(20);
    for isa in Isa::ALL.into_iter().filter(|i| i.supported()) {
        let (mut e, mut rng) = engine(17, 50, terms(17, [true, true, true, true, false], 0.0), RELAX);
        e.set_isa(isa).unwrap();
        g.throughput(Throughput::Elements(1));
        g.bench_function(BenchmarkId::new("polar", isa.name()), |b| b.iter(|| e.sweep(&mut rng)));
    }
    g.finish();
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep_scaling_bending");
    g.sample_size(10);
    for nshell in [17usize, 30, 50, 100, 140] {
        let (mut e, mut rng) = engine(nshell, 0, Bending::new(20.0).unwrap(), RELAX);
        let n = e.mesh().n_vertices() as u64;
        g.throughput(Throughput::Elements(n));
        g.bench_function(BenchmarkId::from_parameter(n), |b| b.iter(|| e.sweep(&mut rng)));
    }
    g.finish();
}

// criterion_group! generates an undocumented public function.
#[allow(missing_docs)]
mod groups {
    use super::*;
    criterion_group!(benches, trials, scenes, instruction_sets, scaling);
}
use groups::benches;
criterion_main!(benches);
