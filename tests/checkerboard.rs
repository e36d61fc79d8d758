//! The checkerboard schedule (MODEL.md §4.5, docs/PERFORMANCE.md §3):
//!
//! * running a colour's cubes on several copies of the engine, in any
//!   order, and merging the copies' change logs gives the one-thread
//!   trajectory bit for bit — and running two colours at once does not (the
//!   negative control: adjacent cubes share data);
//! * the books are kept: invariants hold and the energy sum equals the
//!   change of the conservative total;
//! * the proposal of flips from a cube's vertices samples the same
//!   triangulations as the paper's uniform bond draw (the term-free degree
//!   distribution of `validation_flips.rs`), and does not without its
//!   Hastings factor (the second negative control).
mod common;

use common::flips::{compare, degree_fractions, format_fractions, start_a, start_b};
use common::{fingerprint, global_energy, state_hash};
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{
    BondFlip, CellPlan, CellTally, ChangeLog, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Requirements, Schedule,
    VertexMove, VertexOrder,
};

fn checkerboard<T: EnergyTerm>(mut e: Engine<T>) -> Engine<T> {
    let mut m = e.config().moves;
    m.schedule = Schedule::Checkerboard;
    e.set_moves(m).unwrap();
    e
}

/// Sweeps the way a pool of `1 + copies.len()` threads does, on one
/// thread: each colour's cubes, in reverse order, dealt round-robin to the
/// engine and its copies, then every copy takes over the others' logs.
/// With `fused`, colours 0 and 1 run as one phase (a planted fault).
fn emulate<T: EnergyTerm + Clone>(
    e: &mut Engine<T>,
    extra: usize,
    sweeps: u64,
    rng: &mut Xoshiro256PlusPlus,
    fused: bool,
) -> Vec<Engine<T>> {
    let mut copies: Vec<Engine<T>> = (0..extra).map(|_| e.clone()).collect();
    let mut logs: Vec<ChangeLog> = (0..=extra).map(|_| ChangeLog::new()).collect();
    let mut plan = CellPlan::new();
    for _ in 0..sweeps {
        e.plan_cell_sweep(&mut plan, rng);
        let mut tallies = vec![CellTally::default(); plan.n_cells()];
        let phases: Vec<std::ops::Range<usize>> = if fused {
            let both = plan.colour_cells(0).start..plan.colour_cells(1).end;
            std::iter::once(both)
                .chain((2..8).map(|c| plan.colour_cells(c)))
                .collect()
        } else {
            (0..8).map(|c| plan.colour_cells(c)).collect()
        };
        for cells in phases {
            for log in &mut logs {
                log.clear();
            }
            for (k, c) in cells.rev().enumerate() {
                let w = k % (extra + 1);
                let engine = if w == 0 { &mut *e } else { &mut copies[w - 1] };
                engine.run_cell(&plan, c, Some(&mut logs[w]));
            }
            for (w, log) in logs.iter().enumerate() {
                for &(c, t) in log.tallies() {
                    tallies[c] = t;
                }
                for (j, copy) in copies.iter_mut().enumerate() {
                    if j + 1 != w {
                        copy.apply_change_log(log);
                    }
                }
                if w != 0 {
                    e.apply_change_log(log);
                }
            }
        }
        e.finish_cell_sweep(&tallies);
        for copy in &mut copies {
            copy.finish_cell_sweep(&tallies);
        }
    }
    copies
}

/// Every term and every move type (exchanges, the wall, re-centring) on a
/// mesh of 502 vertices: a few dozen cubes per sweep.
fn engine(seed: u64) -> (Engine<impl EnergyTerm + Clone>, Xoshiro256PlusPlus) {
    let (e, rng) = common::all_terms_engine(10, 40, 1.0, VertexOrder::Sequential, seed);
    (checkerboard(e), rng)
}

#[test]
fn copies_and_cube_order_do_not_change_a_bit() {
    let sweeps = 30;
    let (mut serial, mut rng) = engine(7);
    serial.run(sweeps, &mut rng);
    let want = fingerprint(&serial);
    let mut plan = CellPlan::new();
    serial.plan_cell_sweep(&mut plan, &mut Xoshiro256PlusPlus::seed_from_u64(1));
    assert!(plan.n_cells() >= 16, "only {} cubes", plan.n_cells());
    for extra in [1, 3] {
        let (mut e, mut rng) = engine(7);
        let copies = emulate(&mut e, extra, sweeps, &mut rng, false);
        assert_eq!(fingerprint(&e), want, "{} copies", extra + 1);
        for c in &copies {
            assert_eq!(state_hash(c.mesh()), state_hash(e.mesh()));
        }
        e.check_invariants().unwrap();
    }
    // the schedule moves the vesicle at all, and differs from the serial one
    let (mut other, mut rng) = common::all_terms_engine(10, 40, 1.0, VertexOrder::Sequential, 7);
    other.run(sweeps, &mut rng);
    assert_ne!(fingerprint(&other), want);
}

#[test]
fn running_two_colours_at_once_is_detected() {
    let sweeps = 30;
    let (mut serial, mut rng) = engine(8);
    serial.run(sweeps, &mut rng);
    // Inconsistent copies may also trip a debug invariant check: that is
    // detection too.
    let detected = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let (mut e, mut rng) = engine(8);
        let copies = emulate(&mut e, 1, sweeps, &mut rng, true);
        copies.iter().any(|c| state_hash(c.mesh()) != state_hash(e.mesh())) || fingerprint(&e) != fingerprint(&serial)
    }))
    .unwrap_or(true);
    assert!(detected, "adjacent cubes ran at once and nothing changed");
}

#[test]
fn checkerboard_keeps_the_books() {
    let (mut e, mut rng) = engine(9);
    let before = global_energy(e.terms(), e.mesh());
    e.run(200, &mut rng);
    e.check_invariants().unwrap();
    let after = global_energy(e.terms(), e.mesh());
    let d = (after - before) - e.energy_sum();
    assert!(d.abs() < 1e-8 * after.abs().max(1.0), "energy books off by {d}");
    let s = e.stats();
    assert_eq!(s.vertex.attempted, 200 * e.mesh().n_vertices() as u64);
    assert!(s.vertex.acceptance() > 0.2 && s.flip.acceptance() > 0.01, "{s:?}");
    // the cube faces refuse a few per cent of the trials, no more
    let exits = s.cell_exits as f64 / s.vertex.attempted as f64;
    // vertex trials that leave their cube (about 3 · s/(4w) = 0.017 of them)
    // and flips whose new bond has no endpoint in the cube
    println!("cube refusals per vertex trial: {exits:.4}");
    assert!(exits > 0.0 && exits < 0.1, "{exits}");
}

/// Cancels the Hastings factor of a flip proposed from a single cube
/// holding every vertex: the planted fault of the degree test.
struct NoHastings;

impl EnergyTerm for NoHastings {
    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }
    fn vertex_move(&self, _mesh: &Mesh, _mv: &VertexMove<'_>) -> Delta {
        Delta::ZERO
    }
    fn bond_flip(&self, mesh: &Mesh, f: &BondFlip<'_>) -> Delta {
        let d = |v: u32| mesh.degree(v as usize) as f64;
        let forward = 1.0 / d(f.old[0]) + 1.0 / d(f.old[1]);
        let reverse = 1.0 / (d(f.new[0]) + 1.0) + 1.0 / (d(f.new[1]) + 1.0);
        Delta::work((reverse / forward).ln())
    }
}

fn cube_config(width: f64) -> EngineConfig {
    let mut c = EngineConfig::default();
    c.moves.schedule = Schedule::Checkerboard;
    c.moves.cell_width = width;
    c
}

#[test]
fn flips_from_cubes_sample_the_paper_triangulations() {
    const NSHELL: usize = 3; // N = 47, two to eight cubes per sweep
    let (a0, b0) = (start_a(NSHELL), start_b(NSHELL));
    let runs = 5;
    let (equil, prod, every) = (6000, 8000, 10);
    let serial: Vec<Vec<f64>> = (0..runs)
        .map(|r| degree_fractions(&a0, (), EngineConfig::default(), 100 + r, equil, prod, every)[0].clone())
        .collect();
    let cubes_a: Vec<Vec<f64>> = (0..runs)
        .map(|r| degree_fractions(&a0, (), cube_config(0.0), 200 + r, equil, prod, every)[0].clone())
        .collect();
    let cubes_b: Vec<Vec<f64>> = (0..runs)
        .map(|r| degree_fractions(&b0, (), cube_config(0.0), 300 + r, equil, prod, every)[0].clone())
        .collect();
    let one_cube: Vec<Vec<f64>> = (0..runs)
        .map(|r| degree_fractions(&a0, (), cube_config(1e3), 400 + r, equil, prod, every)[0].clone())
        .collect();
    let faulty: Vec<Vec<f64>> = (0..runs)
        .map(|r| degree_fractions(&a0, NoHastings, cube_config(1e3), 500 + r, equil, prod, every)[0].clone())
        .collect();
    println!("serial        {}", format_fractions(&serial));
    println!("cubes from A  {}", format_fractions(&cubes_a));
    println!("cubes from B  {}", format_fractions(&cubes_b));
    println!("one cube      {}", format_fractions(&one_cube));
    println!("no Hastings   {}", format_fractions(&faulty));
    for (name, w) in [
        ("cubes from A", &cubes_a),
        ("cubes from B", &cubes_b),
        ("one cube", &one_cube),
    ] {
        let (t2, p) = compare(&serial, w, 1e-3);
        println!("serial vs {name}: Σt² = {t2:.2}, p = {p:.3}");
        assert!(
            p > 1e-3,
            "{name}: degree distribution differs from the serial schedule's, p = {p}"
        );
    }
    let (t2, p) = compare(&serial, &faulty, 1e-3);
    println!("serial vs no Hastings: Σt² = {t2:.2}, p = {p:.2e}");
    assert!(p < 1e-6, "the missing Hastings factor went unnoticed: p = {p}");
}
