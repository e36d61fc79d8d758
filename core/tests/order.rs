//! Spatial renumbering and the sequential flip order: a renumbered mesh is
//! the same surface, original ids survive renumbering and checkpoints, the
//! incremental vertex sums are exact again at every sweep boundary, runs
//! that renumber or flip sequentially resume bit for bit, and the cache
//! hints of sequential sweeps change no bit.

use minicell_core::math::norm;
use minicell_core::order::hilbert_order;
use minicell_core::{
    builder, Delta, Engine, EngineConfig, FlipOrder, FnTerm, GeometryLevel, Mesh, MoveParams, Schedule, VertexOrder,
    PREFETCH_MIN_VERTICES,
};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A weak radial spring on the moved vertex, plus a curvature-squared
/// term on the patch, so that both the move's geometry and its neighbours'
/// trial sums enter the price.
fn term() -> impl minicell_core::EnergyTerm {
    FnTerm::new(GeometryLevel::Patch, |_, mv| {
        let e = |p: &minicell_core::Vec3| 0.05 * (norm(p) - 8.0).powi(2);
        let bend: f64 = mv
            .patch
            .iter()
            .map(|pv| {
                let (o, n) = (&pv.old, &pv.new);
                n.area * n.curvature * n.curvature - o.area * o.curvature * o.curvature
            })
            .sum();
        Delta::energy(e(&mv.new_position) - e(&mv.old_position) + 2.0 * bend)
    })
}

/// Σ_v A_v C_v² (a bending-energy-like sum over the caches).
fn curvature_sum(m: &Mesh) -> f64 {
    (0..m.n_vertices())
        .map(|v| {
            let g = m.vertex_geometry(v);
            g.area * g.curvature * g.curvature
        })
        .sum()
}

fn relaxed_mesh(sweeps: u64) -> Mesh {
    let mut e = Engine::new(builder::dipyramid(9).unwrap(), term(), EngineConfig::default()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    e.run(sweeps, &mut rng);
    e.mesh().clone()
}

#[test]
fn a_renumbered_mesh_is_the_same_surface_with_its_ids_kept() {
    let m = relaxed_mesh(40);
    let order = hilbert_order(m.positions());
    let r = m.renumbered(&order);
    r.check_topology().unwrap();
    assert_eq!(r.n_vertices(), m.n_vertices());
    assert_eq!(r.n_bonds(), m.n_bonds());
    assert_eq!(r.n_triangles(), m.n_triangles());
    for old in 0..m.n_vertices() {
        let new = order[old] as usize;
        assert_eq!(r.position(new), m.position(old));
        assert_eq!(r.vertex_ids()[new], old as u32);
        assert_eq!(r.is_protein(new), m.is_protein(old));
        // the same neighbours, renamed
        let mut a: Vec<u32> = m.neighbours(old).iter().map(|&j| order[j as usize]).collect();
        let mut b: Vec<u32> = r.neighbours(new).to_vec();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b);
    }
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    assert!(rel(r.total_area(), m.total_area()) < 1e-13);
    assert!(rel(r.volume(), m.volume()) < 1e-13);
    assert!(rel(curvature_sum(&r), curvature_sum(&m)) < 1e-12);
    assert_eq!(r.cache_deviation(), 0.0);
    // bonds are sorted, so storage order follows the new numbering
    assert!(r.bonds().windows(2).all(|w| w[0] < w[1]));
    // ids survive the plain data (what checkpoints store)
    let back = Mesh::from_data(r.to_data()).unwrap();
    assert_eq!(back.vertex_ids(), r.vertex_ids());
    assert!(back.same_state(&r));
    // a second renumbering composes: ids still name the original vertices
    let rev: Vec<u32> = (0..r.n_vertices() as u32).rev().collect();
    let rr = r.renumbered(&rev);
    for v in 0..rr.n_vertices() {
        let id = rr.vertex_ids()[v] as usize;
        assert_eq!(rr.position(v), m.position(id));
    }
}

#[test]
fn hilbert_order_makes_neighbours_close_in_memory() {
    // Scatter the numbering first, then renumber: the typical index distance
    // between bonded vertices must drop far below that of the scattered one.
    let m = relaxed_mesh(5);
    let n = m.n_vertices() as u64;
    // a fixed pseudo-random permutation
    let mut perm: Vec<u32> = (0..n as u32).collect();
    let mut x = 12345u64;
    for i in (1..perm.len()).rev() {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        perm.swap(i, (x >> 33) as usize % (i + 1));
    }
    let scattered = m.renumbered(&perm);
    // the median index distance across a bond (a few long jumps where the
    // curve leaves and re-enters the surface dominate a mean)
    let spread = |m: &Mesh| {
        let mut d: Vec<u32> = m.bonds().iter().map(|b| b[1] - b[0]).collect();
        d.sort_unstable();
        d[d.len() / 2] as f64
    };
    let sorted = scattered.renumbered(&hilbert_order(scattered.positions()));
    let (a, b) = (spread(&scattered), spread(&sorted));
    assert!(a > n as f64 / 4.0, "scattered spread {a}");
    assert!(b < a / 8.0, "sorted spread {b} vs scattered {a}");
}

#[test]
fn vertex_caches_are_exact_after_every_re_sum_and_states_carry_the_sums_in_between() {
    use minicell_core::REFRESH_SWEEPS;
    let mut e = Engine::new(builder::dipyramid(9).unwrap(), term(), EngineConfig::default()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut worst: f64 = 0.0;
    for _ in 0..2 * REFRESH_SWEEPS {
        e.sweep(&mut rng);
        let dev = e.mesh().cache_deviation();
        worst = worst.max(dev);
        if e.sweeps() % REFRESH_SWEEPS == 0 {
            assert_eq!(dev, 0.0);
            assert!(e.state().vertex_sums.is_none());
        }
    }
    assert!(worst > 0.0 && worst < 1e-13, "{worst:e}");
    // a state between two re-sums carries the sums and continues exactly
    e.run(REFRESH_SWEEPS / 2, &mut rng);
    let saved = e.state();
    assert!(saved.vertex_sums.is_some() && saved.unrefreshed_moves > 0);
    let mut b = Engine::from_state(saved, term()).unwrap();
    let mut rng_b = rng.clone();
    e.run(REFRESH_SWEEPS, &mut rng);
    b.run(REFRESH_SWEEPS, &mut rng_b);
    assert!(e.mesh().same_state(b.mesh()));
    assert_eq!(e.energy_sum().to_bits(), b.energy_sum().to_bits());
    // single trials leave only round-off; an explicit re-sum removes it
    for t in 0..e.mesh().n_vertices() / 2 {
        let d = e.propose_displacement(&mut rng);
        e.try_vertex_move(t, d, &mut rng);
    }
    e.refresh_caches();
    assert_eq!(e.mesh().cache_deviation(), 0.0);
}

#[test]
fn flips_alone_leave_a_state_that_carries_the_sums_and_continues_exactly() {
    use minicell_core::REFRESH_SWEEPS;
    let mut e = Engine::new(builder::dipyramid(9).unwrap(), term(), EngineConfig::default()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    e.run(REFRESH_SWEEPS, &mut rng);
    assert!(e.state().vertex_sums.is_none(), "exact right after a re-sum");
    // flips only: each updates its quadrilateral's sums incrementally
    let mut flipped = 0;
    for _ in 0..4 * e.mesh().n_bonds() {
        let b = minicell_core::math::uniform_index(&mut rng, e.mesh().n_bonds());
        flipped += e.apply_flip(b) as usize;
    }
    assert!(flipped > 20, "{flipped}");
    let dev = e.mesh().cache_deviation();
    assert!(dev > 0.0 && dev < 1e-13, "{dev:e}");
    let saved = e.state();
    assert_eq!(saved.unrefreshed_moves, flipped as u64);
    assert!(
        saved.vertex_sums.is_some(),
        "a state after flips must carry the raw sums"
    );
    let mut b = Engine::from_state(saved, term()).unwrap();
    let mut rng_b = rng.clone();
    e.run(REFRESH_SWEEPS / 2, &mut rng);
    b.run(REFRESH_SWEEPS / 2, &mut rng_b);
    assert!(e.mesh().same_state(b.mesh()));
    assert_eq!(e.energy_sum().to_bits(), b.energy_sum().to_bits());
}

fn config(renumber_every: u64, flip_order: FlipOrder) -> EngineConfig {
    EngineConfig {
        moves: MoveParams {
            flip_order,
            ..MoveParams::default()
        },
        renumber_every,
        ..EngineConfig::default()
    }
}

#[test]
fn renumbering_and_sequential_flip_runs_resume_bit_for_bit() {
    for (every, order) in [
        (7, FlipOrder::Random),
        (0, FlipOrder::Sequential),
        (5, FlipOrder::Sequential),
        (5, FlipOrder::Interleaved),
    ] {
        let mesh = builder::dipyramid(9).unwrap();
        let mut a = Engine::new(mesh, term(), config(every, order)).unwrap();
        let mut rng_a = Xoshiro256PlusPlus::seed_from_u64(77);
        a.run(23, &mut rng_a);
        let saved = a.state();
        let mut rng_b = rng_a.clone();
        a.run(31, &mut rng_a);
        let mut b = Engine::from_state(saved, term()).unwrap();
        b.run(31, &mut rng_b);
        assert!(a.mesh().same_state(b.mesh()), "every {every}, {order:?}");
        assert_eq!(a.stats(), b.stats());
        assert_eq!(a.energy_sum().to_bits(), b.energy_sum().to_bits());
        a.check_invariants().unwrap();
        if every > 0 {
            // renumbered during the run (at sweeps 5, 10, … or 7, 14, …)
            assert!(a.mesh().is_renumbered());
        }
    }
}

#[test]
fn sequential_flips_visit_every_bond() {
    // With 3N trials per sweep and 3N − 6 bonds, two sweeps try each bond at
    // least once: on a fresh dipyramid some flips are accepted everywhere.
    for order in [FlipOrder::Sequential, FlipOrder::Interleaved] {
        let mut e = Engine::new(builder::dipyramid(9).unwrap(), term(), config(0, order)).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        e.run(2, &mut rng);
        let f = e.stats().flip;
        assert_eq!(f.attempted, 2 * e.flips_per_sweep() as u64, "{order:?}");
        assert_eq!(e.stats().vertex.attempted, 2 * e.mesh().n_vertices() as u64);
        assert!(f.accepted > 0);
        e.check_invariants().unwrap();
    }
}

/// The interleaved schedule is a different sequence of trials from the
/// sequential one (flips between the vertex trials), not a relabelling.
#[test]
fn interleaved_flips_run_another_trajectory() {
    let run = |order| {
        let mut e = Engine::new(builder::dipyramid(9).unwrap(), term(), config(0, order)).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        e.run(3, &mut rng);
        e.mesh().positions().to_vec()
    };
    assert_ne!(run(FlipOrder::Sequential), run(FlipOrder::Interleaved));
}

/// Runs `sweeps` sweeps of a dipyramid of `nshell` with cache hints on and
/// off, the same seed for both, and checks that the two end in the same
/// state, counters and sums, bit for bit; returns the run with hints.
fn same_bits_with_and_without_hints(
    nshell: usize,
    cfg: EngineConfig,
    seed: u64,
    sweeps: u64,
    what: &str,
) -> Engine<impl minicell_core::EnergyTerm> {
    let run = |on: bool| {
        let mut e = Engine::new(builder::dipyramid(nshell).unwrap(), term(), cfg).unwrap();
        e.set_cache_hints(on);
        assert_eq!(e.cache_hints(), on);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        e.run(sweeps, &mut rng);
        e
    };
    let (a, b) = (run(true), run(false));
    assert!(a.mesh().same_state(b.mesh()), "{what}");
    assert_eq!(a.stats(), b.stats(), "{what}");
    assert_eq!(a.energy_sum().to_bits(), b.energy_sum().to_bits(), "{what}");
    assert_eq!(a.mesh().vertex_sums(), b.mesh().vertex_sums(), "{what}");
    a.check_invariants().unwrap();
    a
}

/// A cache hint reads nothing and writes nothing: the same run with the
/// hints on and off is the same state, bit for bit, on every flip order and
/// with renumbering (the hints follow the renumbered rings), and the last
/// trials of a sweep, whose look-ahead runs past the last vertex, are safe.
#[test]
fn cache_hints_change_no_bit() {
    for (every, order) in [
        (0, FlipOrder::Random),
        (4, FlipOrder::Sequential),
        (4, FlipOrder::Interleaved),
    ] {
        same_bits_with_and_without_hints(9, config(every, order), 21, 13, &format!("every {every}, {order:?}"));
    }
}

/// The checkerboard's cubes send the same hints along their vertex lists
/// (the last trials of a cube look past its end): still no bit changes.
#[test]
fn cache_hints_change_no_bit_in_checkerboard_cubes() {
    let cfg = EngineConfig {
        moves: MoveParams {
            schedule: Schedule::Checkerboard,
            ..MoveParams::default()
        },
        ..EngineConfig::default()
    };
    let a = same_bits_with_and_without_hints(12, cfg, 5, 9, "checkerboard");
    assert!(a.stats().vertex.accepted > 0);
}

/// The hints are on by default only where they paid in the measurements
/// (docs/PERFORMANCE.md §1.13): meshes of at least `PREFETCH_MIN_VERTICES`
/// vertices; a saved and restored engine decides again from its mesh.
#[test]
fn cache_hints_default_by_mesh_size() {
    let small = Engine::new(builder::dipyramid(17).unwrap(), (), EngineConfig::default()).unwrap();
    assert_eq!(small.mesh().n_vertices(), 1447);
    assert!(!small.cache_hints());
    let big = Engine::new(builder::dipyramid(35).unwrap(), (), EngineConfig::default()).unwrap();
    assert!(big.mesh().n_vertices() >= PREFETCH_MIN_VERTICES);
    assert!(big.cache_hints());
    let mut off = big;
    off.set_cache_hints(false);
    let restored = Engine::from_state(off.state(), ()).unwrap();
    assert!(restored.cache_hints());
    // A random vertex order gives nothing to look ahead to: the switch
    // stays, the sweep simply sends no hints (and changes no bit).
    let cfg = EngineConfig {
        moves: MoveParams {
            vertex_order: VertexOrder::Random,
            ..MoveParams::default()
        },
        ..EngineConfig::default()
    };
    same_bits_with_and_without_hints(9, cfg, 8, 5, "random vertex order");
}
