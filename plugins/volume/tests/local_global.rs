//! Local vs global for the volume terms.
//!
//! Random valid meshes (dipyramids of `nshell` 2–6 relaxed by 0–4 sweeps of
//! accepted random moves and flips), random pressures, stiffnesses and
//! targets: the price of a vertex move or a flip equals
//! `total(after) − total(before)` (relative 1e-10, absolute 1e-9), "after"
//! being the move applied to a copy. For the constraint the price comes
//! from the term's incremental volume, so the property also checks that the
//! state is right. Case counts: 128 per property.

use minicell_testkit as common;

use common::*;
use minicell_core::{vec3, Delta, EnergyTerm, Engine, EngineConfig, Mesh};
use minicell_volume::{Pressure, VolumeConstraint};
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Scene {
    nshell: usize,
    relax: u64,
    seed: u64,
    /// Δp, or K_V for the constraint.
    strength: f64,
    /// Target volume relative to the mesh's volume.
    target: f64,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        2usize..=6,
        0u64..=4,
        0u64..1000,
        prop_oneof![Just(1.0), -10.0..10.0f64],
        prop_oneof![Just(1.0), 0.8..1.2f64],
    )
        .prop_map(|(nshell, relax, seed, strength, target)| Scene {
            nshell,
            relax,
            seed,
            strength,
            target,
        })
}

fn pressure(s: &Scene) -> Engine<Pressure> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    Engine::new(mesh, Pressure::new(s.strength).unwrap(), EngineConfig::default()).unwrap()
}

fn constraint(s: &Scene) -> Engine<VolumeConstraint> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    let v0 = s.target * mesh.volume();
    let k = s.strength.abs();
    Engine::new(mesh, VolumeConstraint::new(k, v0).unwrap(), EngineConfig::default()).unwrap()
}

fn check<T: EnergyTerm>(term: &T, before: &Mesh, after: &Mesh, delta: Delta, what: &str) -> Result<(), TestCaseError> {
    prop_assert_eq!(delta.work, 0.0, "{}: volume terms are conservative", what);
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
    fn pressure_vertex_move_delta_equals_global_difference(
        s in scene(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let mut e = pressure(&s);
        let d = vec3(dx, dy, dz);
        let Some((i, delta)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        check(e.terms(), e.mesh(), &moved(e.mesh(), i, d), delta, &format!("move of {i}"))?;
    }

    #[test]
    fn pressure_flip_delta_equals_global_difference(s in scene(), start in 0usize..100_000) {
        let mut e = pressure(&s);
        let Some((b, delta)) = first_valid_flip(&mut e, start) else {
            return Ok(());
        };
        check(e.terms(), e.mesh(), &flipped(e.mesh(), b), delta, &format!("flip of {b}"))?;
    }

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
}

/// The tracked volume follows every accepted move of a trajectory without
/// re-syncs (`tracked_trajectory`, from the test kit).
#[test]
fn tracked_volume_follows_an_accepted_trajectory() {
    let mesh = relaxed_dipyramid(5, 2, 7);
    let v = mesh.volume();
    // a target 10 % above the start: the constraint inflates the vesicle
    let (e, accepted) = tracked_trajectory(VolumeConstraint::new(0.5, 1.1 * v).unwrap(), 20_000, 7);
    assert!(accepted > 5_000);
    let (tracked, scratch) = (e.terms().volume(), e.mesh().volume());
    assert!((tracked - scratch).abs() <= 1e-10 * scratch, "{tracked} vs {scratch}");
    assert!(scratch > v, "volume {scratch} did not grow from {v}");
    // the pressure's sign decides: without bending the surface crumples,
    // so compare an inflating with a deflating pressure from the same start
    let (up, accepted) = tracked_trajectory(Pressure::new(1.0).unwrap(), 20_000, 8);
    assert!(accepted > 5_000);
    let (down, _) = tracked_trajectory(Pressure::new(-1.0).unwrap(), 20_000, 8);
    let (vu, vd) = (up.mesh().volume(), down.mesh().volume());
    assert!(vu > vd, "volume {vu} at dp = +1 is not above {vd} at dp = -1");
}

/// Negative control: with the commit cut off, `check_invariants` reports the
/// stale volume after the first accepted move, and the end-of-sweep re-sync
/// repairs it.
#[test]
fn a_missing_commit_is_caught_by_check_invariants() {
    assert_missing_commit_is_caught(|m: &Mesh| VolumeConstraint::new(1.0, m.volume()).unwrap(), "volume");
}
