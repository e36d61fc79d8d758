//! Local vs global for the area terms.
//!
//! Random valid meshes (dipyramids of `nshell` 2–6 relaxed by 0–4 sweeps of
//! accepted random moves and flips), random stiffnesses and targets: the
//! price of a vertex move or a flip equals `total(after) − total(before)`
//! (relative 1e-10, absolute 1e-9), "after" being the move applied to a
//! copy. For the global constraint the price comes from the term's
//! incremental area, so the same property also checks that the state is
//! right. Case counts: 128 per property.

use minicell_testkit as common;

use common::*;
use minicell_area::{vertex_area_sum, AreaConstraint, Stretching};
use minicell_core::{vec3, Delta, EnergyTerm, Engine, EngineConfig, Mesh};
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Scene {
    nshell: usize,
    relax: u64,
    seed: u64,
    k: f64,
    /// Target area relative to the mesh's area.
    target: f64,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        2usize..=6,
        0u64..=4,
        0u64..1000,
        prop_oneof![Just(1.0), 0.0..100.0f64],
        prop_oneof![Just(1.0), 0.8..1.2f64],
    )
        .prop_map(|(nshell, relax, seed, k, target)| Scene {
            nshell,
            relax,
            seed,
            k,
            target,
        })
}

fn constraint(s: &Scene) -> Engine<AreaConstraint> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    let a0 = s.target * mesh.total_area();
    Engine::new(mesh, AreaConstraint::new(s.k, a0).unwrap(), EngineConfig::default()).unwrap()
}

fn stretching(s: &Scene) -> Engine<Stretching> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    let a0 = s.target * vertex_area_sum(&mesh) / mesh.n_vertices() as f64;
    Engine::new(mesh, Stretching::new(s.k, a0).unwrap(), EngineConfig::default()).unwrap()
}

fn check<T: EnergyTerm>(term: &T, before: &Mesh, after: &Mesh, delta: Delta, what: &str) -> Result<(), TestCaseError> {
    prop_assert_eq!(delta.work, 0.0, "{}: area terms are conservative", what);
    let (b, a) = (term.total(before).unwrap(), term.total(after).unwrap());
    let global = a - b;
    prop_assert!(
        (delta.energy - global).abs() <= tol(global.abs().max(b.abs())),
        "{what}: local {} vs total(after) − total(before) = {a} − {b} = {global}",
        delta.energy
    );
    Ok(())
}

proptest! {
    #![proptest_config(cases(128))]

    #[test]
    fn constraint_vertex_move_delta_equals_global_difference(
        s in scene(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let mut e = constraint(&s);
        let d = vec3(dx, dy, dz);
        let Some((i, delta)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        check(e.terms(), e.mesh(), &moved(e.mesh(), i, d), delta, &format!("move of {i}"))?;
    }

    #[test]
    fn constraint_flip_delta_equals_global_difference(s in scene(), start in 0usize..100_000) {
        let mut e = constraint(&s);
        let Some((b, delta)) = first_valid_flip(&mut e, start) else {
            return Ok(());
        };
        check(e.terms(), e.mesh(), &flipped(e.mesh(), b), delta, &format!("flip of {b}"))?;
    }

    #[test]
    fn stretching_vertex_move_delta_equals_global_difference(
        s in scene(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let mut e = stretching(&s);
        let d = vec3(dx, dy, dz);
        let Some((i, delta)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        check(e.terms(), e.mesh(), &moved(e.mesh(), i, d), delta, &format!("move of {i}"))?;
    }

    #[test]
    fn stretching_flip_delta_equals_global_difference(s in scene(), start in 0usize..100_000) {
        let mut e = stretching(&s);
        let Some((b, delta)) = first_valid_flip(&mut e, start) else {
            return Ok(());
        };
        check(e.terms(), e.mesh(), &flipped(e.mesh(), b), delta, &format!("flip of {b}"))?;
    }
}

/// The tracked area follows every accepted move of a trajectory without
/// re-syncs (`tracked_trajectory`, from the test kit).
#[test]
fn tracked_area_follows_an_accepted_trajectory() {
    let mesh = relaxed_dipyramid(5, 2, 7);
    let a = mesh.total_area();
    // a target 5 % below the start: the constraint does work
    let (e, accepted) = tracked_trajectory(AreaConstraint::new(2.0, 0.95 * a).unwrap(), 20_000, 7);
    assert!(accepted > 5_000);
    let tracked = e.terms().area();
    let scratch = vertex_area_sum(e.mesh());
    assert!((tracked - scratch).abs() <= 1e-10 * scratch, "{tracked} vs {scratch}");
    // and the area did move towards the target
    assert!(scratch < a, "area {scratch} did not shrink from {a}");
    let (_, accepted) = tracked_trajectory(Stretching::new(5.0, 1.2).unwrap(), 20_000, 8);
    assert!(accepted > 5_000);
}

/// Negative control: with the commit cut off, `check_invariants` reports the
/// stale area after the first accepted move, and the end-of-sweep re-sync
/// repairs it.
#[test]
fn a_missing_commit_is_caught_by_check_invariants() {
    assert_missing_commit_is_caught(|m: &Mesh| AreaConstraint::new(1.0, m.total_area()).unwrap(), "area");
}
