//! The z-balanced active force against an independent evaluation, and its
//! incremental state along accepted trajectories.
//!
//! * Price of a vertex move (proptest, 256 cases; random relaxed meshes,
//!   protein fractions, `F` up to 10, both normal timings) against
//!   `−F 1[prot] n̂ · δr − F Φ δz` with `n̂` recomputed from the positions of
//!   the moved (or unmoved) mesh and `Φ` from a from-scratch sum over the
//!   proteins (1e-12).
//! * An accepted trajectory of vertex moves, flips and exchanges without the
//!   end-of-sweep re-sync: the tracked sum follows the mesh
//!   (`check_invariants` after every accepted move).
//! * Negative control: the same trajectory with the commit hook cut off is
//!   caught.

use minicell_testkit as common;

use common::*;
use minicell_balanced_force::{protein_normal_sum_z, BalancedActiveForce, NormalTiming};
use minicell_core::{vec3, EnergyTerm, Engine, EngineConfig, InvariantError, Outcome};
use proptest::prelude::*;

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn vertex_move_work_matches_the_formula(
        nshell in 2usize..=5,
        relax in 0u64..=3,
        seed in 0u64..1000,
        fraction in 0.0..=1.0f64,
        f in prop_oneof![Just(1.0), 0.0..10.0f64],
        pre in any::<bool>(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let mesh = relaxed_dipyramid(nshell, relax, seed);
        let count = (fraction * mesh.n_vertices() as f64).round() as usize;
        let mesh = with_proteins(mesh, count, 1.0, seed);
        let timing = if pre { NormalTiming::PreMove } else { NormalTiming::PostMove };
        let term = BalancedActiveForce::new(f).unwrap().with_normal(timing);
        let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
        let d = vec3(dx, dy, dz);
        let Some((i, delta)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        let m = e.mesh();
        let s = protein_normal_sum_z(&fresh(m));
        let phi = if s > 0.0 { -s / m.n_vertices() as f64 } else { 0.0 };
        let mut want = -f * phi * d.z;
        if m.is_protein(i) {
            let n = match timing {
                NormalTiming::PostMove => normal_from_scratch(&moved(m, i, d), i),
                NormalTiming::PreMove => normal_from_scratch(m, i),
            };
            want -= f * n.dot(&d);
        }
        prop_assert_eq!(delta.energy, 0.0);
        prop_assert!((delta.work - want).abs() <= 1e-12 * (1.0 + f), "work {} vs formula {want}", delta.work);
    }
}

/// Vertex moves, flips and exchanges with `try_*` (no re-sync); returns
/// the first invariant violation, if any.
fn trajectory<T: EnergyTerm>(term: T, moves: u64, seed: u64) -> Result<u64, (u64, InvariantError)> {
    let mesh = with_proteins(relaxed_dipyramid(5, 2, seed), 40, 1.0, seed);
    let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
    let mut r = rng(seed);
    let (n, nb) = (e.mesh().n_vertices(), e.mesh().n_bonds());
    let mut accepted = 0;
    for t in 0..moves {
        let o = match t % 6 {
            4 => e.try_flip(minicell_core::math::uniform_index(&mut r, nb), &mut r),
            5 => e.try_exchange(minicell_core::math::uniform_index(&mut r, nb), &mut r),
            _ => {
                let d = e.propose_displacement(&mut r);
                e.try_vertex_move((t as usize) % n, d, &mut r)
            }
        };
        if o == Outcome::Accepted {
            accepted += 1;
            e.check_invariants().map_err(|err| (accepted, err))?;
        }
    }
    assert!(e.stats().exchange.accepted > 100 && e.stats().flip.accepted > 100);
    Ok(accepted)
}

#[test]
fn tracked_normal_sum_follows_an_accepted_trajectory() {
    let accepted = trajectory(BalancedActiveForce::new(3.0).unwrap(), 20_000, 5).unwrap();
    assert!(accepted > 5_000);
}

/// With its commit cut off (the planted fault of the test kit), the term
/// keeps a stale normal sum, which `check_invariants` catches.
#[test]
fn a_missing_commit_is_caught_by_check_invariants() {
    match trajectory(WithoutCommit(BalancedActiveForce::new(3.0).unwrap()), 20_000, 5) {
        Err((accepted, InvariantError::StaleTermState { deviation })) => {
            println!("stale normal sum caught after {accepted} accepted moves, deviation {deviation:e}");
        }
        other => panic!("a stale normal sum was not caught: {other:?}"),
    }
}
