//! Times checkerboard sweeps on 1 and on `T` threads, alternately, and
//! checks that both give the same state:
//!
//! ```text
//! cargo run --release -p minicell-scene --example parallel_sweeps -- T SWEEPS NSHELL [ROUNDS] [coherent] [nohints]
//! ```
//!
//! The scene is the polar one of `examples/profile_sweeps.rs` (bending,
//! binding, active force, adhesion; 50 proteins) on the dipyramid of
//! `NSHELL` (N = 5 NSHELL² + 2: 17 → 1 447, 50 → 12 502, 140 → 98 002),
//! relaxed for 20 sweeps first. With `coherent` the mesh is renumbered along
//! a Hilbert curve first and every 100 sweeps. Each round runs `SWEEPS`
//! sweeps from the same state and seed: under the serial schedule, then
//! under the checkerboard schedule on 1 thread and on `T`; the line per
//! round gives the three times in ms per sweep and the speed-ups. With
//! `nohints` the checkerboard runs without cache hints (the serial schedule
//! keeps its default), for measuring what the hints give a cube's trials.
use std::time::Instant;

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, Constraints, EnergyTerm, Engine, EngineConfig, Schedule};
use minicell_scene::parallel::Threads;

fn arg<T: std::str::FromStr>(k: usize, default: T) -> T {
    match std::env::args().nth(k) {
        None => default,
        Some(a) => a.parse().unwrap_or_else(|_| {
            eprintln!("parallel_sweeps: argument {k} = {a:?} is not a number (usage in the file's docs)");
            std::process::exit(2)
        }),
    }
}

fn timed<T: EnergyTerm + Clone + Send + Sync>(
    pool: &mut Threads<T>,
    start: &Engine<T>,
    sweeps: u64,
) -> (f64, Engine<T>) {
    let mut e = start.clone();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let t = Instant::now();
    pool.run(&mut e, sweeps, &mut rng);
    (1e3 * t.elapsed().as_secs_f64() / sweeps as f64, e)
}

fn main() {
    let threads: usize = arg(1, 2);
    let sweeps: u64 = arg(2, 200);
    let nshell: usize = arg(3, 17);
    let rounds: usize = arg(4, 3);
    let coherent = std::env::args().any(|a| a == "coherent");
    let nohints = std::env::args().any(|a| a == "nohints");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut mesh = builder::dipyramid(nshell).unwrap();
    let z_ad = builder::dipyramid_bottom(nshell);
    mesh.place_random_proteins(50, 1.0, &mut rng).unwrap();
    let terms = (
        Bending::new(20.0).unwrap(),
        Binding::new(1.0).unwrap(),
        ActiveForce::new(2.0).unwrap(),
        Adhesion::new(3.0, z_ad, 1.0).unwrap(),
    );
    let mut config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        renumber_every: if coherent { 100 } else { 0 },
        ..EngineConfig::default()
    };
    config.moves.schedule = Schedule::Checkerboard;
    let mut start = Engine::new(mesh, terms, config).unwrap();
    if coherent {
        start.renumber_spatially();
    }
    start.run(20, &mut rng);
    let mut serial = start.clone();
    if nohints {
        start.set_cache_hints(false);
    }
    let mut plan = minicell::CellPlan::new();
    start.plan_cell_sweep(&mut plan, &mut rng);
    println!(
        "N = {}, {} cubes of side {:.2}, {threads} threads{}, cache hints {} in the cubes",
        start.mesh().n_vertices(),
        plan.n_cells(),
        plan.width(),
        if coherent { ", Hilbert order" } else { "" },
        if start.cache_hints() { "on" } else { "off" }
    );
    let (mut one, mut many) = (Threads::new(1), Threads::new(threads));
    let mut m = serial.config().moves;
    m.schedule = Schedule::Serial;
    serial.set_moves(m).unwrap();
    for r in 0..rounds {
        let (ts, _) = timed(&mut one, &serial, sweeps);
        let (t1, a) = timed(&mut one, &start, sweeps);
        let (tn, b) = timed(&mut many, &start, sweeps);
        assert!(
            a.state() == b.state() && a.energy_sum().to_bits() == b.energy_sum().to_bits(),
            "{threads} threads gave another state than one"
        );
        println!(
            "round {r}: serial schedule {ts:.4} ms/sweep; checkerboard on 1 thread {t1:.4}, on {threads} {tn:.4}; \
             speed-up {:.3} over 1 thread, {:.3} over the serial schedule",
            t1 / tn,
            ts / tn
        );
    }
}
