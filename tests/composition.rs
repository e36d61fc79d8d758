//! All five terms together on the paper's polar scene (MODEL.md §9):
//! nshell = 17 (N = 1447), κ = 20, c0 = 1, N_c = 50, w = 1, F = 2,
//! E_ad = 3, δz = 1, z_ad = the bottom apex, hard wall at z_ad; without
//! shear and with shear a = 0.01 along +x.
//!
//! Every `CHECK_EVERY` sweeps: the full invariant check (topology, bond
//! window, self-avoidance, wall, cell list, caches), finite totals and
//! counters, `N_c` conserved, and the running sum of conservative deltas
//! equal to the change of bending + binding + adhesion recomputed from
//! scratch (relative 1e-9 of the energy scale).
//!
//! A third scene adds the optional protein-exchange move.
//!
//! `cargo test` runs 10³ sweeps per scene (500 with exchanges). The
//! 10⁴-sweep versions need 25–40 s of CPU per scene in the optimised test
//! profile (with the debug-build local invariant checks after every accepted
//! move) and took 82 s of wall time each on the shared 2-core development
//! machine, so they are `#[ignore]`d: run them with
//! `cargo test -p minicell --test composition -- --ignored`.

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{builder, vec3, Constraints, EnergyTerm, Engine, EngineConfig, MoveParams};

const CHECK_EVERY: u64 = 500;

type Terms = (Bending, Binding, ActiveForce, Adhesion, Option<Shear>);

fn polar_scene(shear: bool, exchanges_per_vertex: f64, seed: u64) -> (Engine<Terms>, Xoshiro256PlusPlus) {
    let n = 17;
    let z_ad = builder::dipyramid_bottom(n);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut mesh = builder::dipyramid(n).unwrap();
    mesh.place_random_proteins(50, 1.0, &mut rng).unwrap();
    let terms: Terms = (
        Bending::new(20.0).unwrap(),
        Binding::new(1.0).unwrap(),
        ActiveForce::new(2.0).unwrap(),
        Adhesion::new(3.0, z_ad, 1.0).unwrap(),
        shear.then(|| Shear::new(0.01, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap()),
    );
    let config = EngineConfig {
        moves: MoveParams {
            exchanges_per_vertex,
            ..MoveParams::default()
        },
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    (Engine::new(mesh, terms, config).unwrap(), rng)
}

/// Sum of the conservative totals, recomputed from scratch.
fn conservative_total(e: &Engine<Terms>) -> f64 {
    let mut m = e.mesh().clone();
    m.refresh_geometry();
    let t = e.terms().total(&m).unwrap();
    let mut parts = 0.0;
    e.terms().for_each_total(&m, &mut |_, x| parts += x);
    assert_eq!(t, parts);
    t
}

fn run(shear: bool, sweeps: u64, seed: u64) {
    run_with(shear, 0.0, sweeps, seed);
}

fn run_with(shear: bool, exchanges_per_vertex: f64, sweeps: u64, seed: u64) {
    let (mut e, mut rng) = polar_scene(shear, exchanges_per_vertex, seed);
    let w0 = conservative_total(&e);
    let start = std::time::Instant::now();
    let mut done = 0;
    while done < sweeps {
        let k = CHECK_EVERY.min(sweeps - done);
        e.run(k, &mut rng);
        done += k;
        e.check_invariants()
            .unwrap_or_else(|err| panic!("after {done} sweeps: {err}"));
        assert_eq!(e.mesh().n_proteins(), 50);
        let w = conservative_total(&e);
        let mut named = Vec::new();
        e.terms().for_each_total(e.mesh(), &mut |name, x| named.push((name, x)));
        for (name, x) in &named {
            assert!(x.is_finite(), "{name} = {x} after {done} sweeps");
        }
        assert!(e.energy_sum().is_finite() && e.work_sum().is_finite());
        let diff = e.energy_sum() - (w - w0);
        assert!(
            diff.abs() <= 1e-9 * w0.abs().max(w.abs()),
            "after {done} sweeps: running sum {} vs {w} − {w0} (diff {diff:e})",
            e.energy_sum()
        );
        for i in 0..e.mesh().n_vertices() {
            let g = e.mesh().vertex_geometry(i);
            assert!(g.area > 0.0 && g.curvature.is_finite() && g.normal.iter().all(|c| c.is_finite()));
        }
    }
    let st = e.stats();
    let mut named = Vec::new();
    e.terms()
        .for_each_total(e.mesh(), &mut |name, x| named.push(format!("{name} {x:.3}")));
    let af = e.terms().2.total_force(e.mesh());
    println!(
        "shear {shear}: {sweeps} sweeps in {:.1} s; vertex acceptance {:.3}, flip acceptance {:.3}; {}; \
         work sum {:.3}; |F_act| {:.3}; N_ad {}; exchanges accepted {}",
        start.elapsed().as_secs_f64(),
        st.vertex.acceptance(),
        st.flip.acceptance(),
        named.join(", "),
        e.work_sum(),
        af.norm(),
        e.terms().3.adhered_count(e.mesh()),
        st.exchange.accepted
    );
    assert!(st.vertex.acceptance() > 0.05 && st.flip.acceptance() > 0.001);
    assert_eq!(st.exchange.accepted > 0, exchanges_per_vertex > 0.0);
    assert!(
        e.work_sum() < 0.0,
        "the active force must on balance do work on the vesicle"
    );
}

#[test]
fn polar_scene_without_shear_1e3_sweeps() {
    run(false, 1_000, 1);
}

#[test]
fn polar_scene_with_shear_1e3_sweeps() {
    run(true, 1_000, 2);
}

/// The optional protein-exchange move on top (0.5 trials per vertex per
/// sweep): `N_c` conserved, the running sum of bending + binding +
/// adhesion deltas (exchanges included) still follows the totals.
#[test]
fn polar_scene_with_shear_and_protein_exchange_500_sweeps() {
    run_with(true, 0.5, 500, 5);
}

#[test]
#[ignore = "10⁴ sweeps at N = 1447: 25–40 s CPU; run with --ignored"]
fn polar_scene_without_shear_1e4_sweeps() {
    run(false, 10_000, 3);
}

#[test]
#[ignore = "10⁴ sweeps at N = 1447: 25–40 s CPU; run with --ignored"]
fn polar_scene_with_shear_1e4_sweeps() {
    run(true, 10_000, 4);
}
