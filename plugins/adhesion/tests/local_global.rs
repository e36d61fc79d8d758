//! Local vs global for the adhesion term (MODEL.md §5, §5d, §3.3).
//!
//! Random valid meshes (dipyramids of `nshell` 2–6 relaxed by 0–4 sweeps of
//! accepted random moves and flips), random `E_ad ∈ [0, 20]`, `δz ∈ [0.2,
//! 4]`, a plane `z_ad` at or below the lowest vertex, with or without the
//! engine's hard wall. The moved vertex is picked among those closest to an
//! edge of the adhesion band, and half of the moves aim at that edge, so
//! that about 10 % of the cases cross the upper edge and many more try to
//! cross the plane (forbidden by the term, or invalid with the wall). Case
//! counts: 1024 for vertex moves, 128 for flips/exchanges.

use minicell_testkit as common;

use common::*;
use minicell_adhesion::Adhesion;
use minicell_core::{vec3, Constraints, Delta, EnergyTerm, Engine, EngineConfig, Outcome};
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Scene {
    nshell: usize,
    relax: u64,
    seed: u64,
    strength: f64,
    cutoff: f64,
    gap: f64,
    wall: bool,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        2usize..=6,
        0u64..=4,
        0u64..1000,
        prop_oneof![Just(3.0), 0.0..20.0f64, Just(20.0)],
        prop_oneof![Just(1.0), 0.2..4.0f64],
        prop_oneof![Just(0.0), 0.0..1.0f64],
        any::<bool>(),
    )
        .prop_map(|(nshell, relax, seed, strength, cutoff, gap, wall)| Scene {
            nshell,
            relax,
            seed,
            strength,
            cutoff,
            gap,
            wall,
        })
}

fn build(s: &Scene) -> Engine<Adhesion> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    let z_ad = mesh.min_z() - s.gap;
    let config = EngineConfig {
        constraints: Constraints {
            wall: s.wall.then_some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    Engine::new(mesh, Adhesion::new(s.strength, z_ad, s.cutoff).unwrap(), config).unwrap()
}

/// Vertices sorted by their distance to the nearer edge of the band.
fn by_distance_to_band_edge(e: &Engine<Adhesion>) -> Vec<usize> {
    let t = e.terms();
    let m = e.mesh();
    let dist = |i: usize| {
        let h = m.position(i).z - t.z_ad();
        h.abs().min((h - t.cutoff()).abs())
    };
    let mut v: Vec<usize> = (0..m.n_vertices()).collect();
    v.sort_by(|&a, &b| dist(a).total_cmp(&dist(b)));
    v
}

proptest! {
    #![proptest_config(cases(1024))]

    #[test]
    fn vertex_move_delta_equals_global_difference(
        s in scene(),
        rank in 0usize..12,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
        targeted in any::<bool>(),
    ) {
        let e = build(&s);
        let i = by_distance_to_band_edge(&e)[rank];
        // targeted: aim z' at `dz / 4` from the nearer band edge, so that
        // about half of these moves cross it
        let dz = if targeted {
            let t = e.terms();
            let h = e.mesh().position(i).z - t.z_ad();
            let edge = if h.abs() < (h - t.cutoff()).abs() { 0.0 } else { t.cutoff() };
            (edge - h + dz / 4.0).clamp(-0.3, 0.3)
        } else {
            dz
        };
        let d = vec3(dx, dy, dz);
        let p = e.evaluate_vertex_move(i, d);
        let m = e.mesh();
        let new_z = m.position(i).z + d.z;
        let below = new_z < e.terms().z_ad();
        if s.wall && below {
            prop_assert!(!p.valid, "the wall must reject z' = {new_z} < z_ad");
        }
        if !p.valid {
            return Ok(());
        }
        prop_assert_eq!(p.delta.work, 0.0);
        if below {
            // no engine wall: the term itself forbids the move
            prop_assert_eq!(p.delta, Delta::FORBIDDEN);
            return Ok(());
        }
        prop_assert!(p.delta.energy.is_finite(), "a move above the plane was forbidden");
        let t = e.terms();
        let after = moved(m, i, d);
        let (w0, w1) = (t.total(m).unwrap(), t.total(&after).unwrap());
        prop_assert!(
            (p.delta.energy - (w1 - w0)).abs() <= tol(w1 - w0),
            "move of {i} (h = {} → {}) by {d:?}: local {} vs {w1} − {w0} = {}",
            m.position(i).z - t.z_ad(),
            new_z - t.z_ad(),
            p.delta.energy,
            w1 - w0
        );
    }
}

proptest! {
    #![proptest_config(cases(128))]

    /// Flips and exchanges move nothing: adhesion prices them at zero, and
    /// the total indeed does not change.
    #[test]
    fn flips_and_exchanges_are_free(s in scene(), start in 0usize..100_000) {
        let mut e = build(&s);
        if let Some((b, delta)) = first_valid_flip(&mut e, start) {
            prop_assert_eq!(delta, Delta::ZERO);
            prop_assert_eq!(e.terms().total(&flipped(e.mesh(), b)), e.terms().total(e.mesh()));
        }
        let mesh = with_proteins(e.mesh().clone(), 20, 1.0, s.seed);
        let mut e = Engine::new(mesh, *e.terms(), *e.config()).unwrap();
        if let Some((b, delta)) = first_valid_exchange(&mut e, start) {
            prop_assert_eq!(delta, Delta::ZERO);
            let [u, v] = e.mesh().bond(b).map(|x| x as usize);
            let (from, to) = if e.mesh().is_protein(u) { (u, v) } else { (v, u) };
            prop_assert_eq!(e.terms().total(&exchanged(e.mesh(), from, to)), e.terms().total(e.mesh()));
        }
    }
}

/// Over an accepted trajectory of ≥ 10⁴ vertex moves (adhesion alone, hard
/// wall on, so the mesh wanders against the plane), the running sum of
/// deltas equals `W_ad(final) − W_ad(initial)`: exactly for integer `E_ad`
/// (every partial sum is an integer), within `1e-12 · n_accepted · E_ad`
/// otherwise.
#[test]
fn running_sum_over_accepted_trajectory_equals_total_change() {
    for (nshell, strength, cutoff, seed) in [(5usize, 6.0, 1.0, 1u64), (4, 0.37, 1.7, 2), (6, 3.0, 0.5, 3)] {
        let mesh = minicell_core::builder::dipyramid(nshell).unwrap();
        let z_ad = minicell_core::builder::dipyramid_bottom(nshell);
        let term = Adhesion::new(strength, z_ad, cutoff).unwrap();
        let config = EngineConfig {
            constraints: Constraints {
                wall: Some(z_ad),
                ..Constraints::default()
            },
            ..EngineConfig::default()
        };
        let mut e = Engine::new(mesh, term, config).unwrap();
        let w0 = term.total(e.mesh()).unwrap();
        let mut r = rng(seed);
        let n = e.mesh().n_vertices();
        let (mut accepted, mut changed) = (0u64, 0u64);
        while accepted < 10_000 || changed < 20 {
            for i in 0..n {
                let before = e.energy_sum();
                let d = e.propose_displacement(&mut r);
                accepted += (e.try_vertex_move(i, d, &mut r) == Outcome::Accepted) as u64;
                changed += (e.energy_sum() != before) as u64;
            }
        }
        e.check_invariants().unwrap();
        let wf = term.total(e.mesh()).unwrap();
        let diff = e.energy_sum() - (wf - w0);
        println!(
            "nshell {nshell} E_ad {strength}: {accepted} accepted, {changed} changed W_ad: N_ad {} → {}, deviation {diff:e}",
            (w0 / -strength).round(),
            (wf / -strength).round()
        );
        if strength.fract() == 0.0 {
            assert_eq!(e.energy_sum(), wf - w0);
        } else {
            assert!(diff.abs() <= 1e-12 * accepted as f64 * strength);
        }
    }
}
