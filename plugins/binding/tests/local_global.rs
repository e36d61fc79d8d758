//! Local vs global for the binding term (MODEL.md §5, §5b).
//!
//! Random valid meshes (dipyramids of `nshell` 2–6 relaxed by 0–4 sweeps of
//! accepted random moves and flips), random protein placements (fraction
//! 0–1) and random `w ∈ [−10, 10]`: the price of a vertex move is exactly
//! zero, and the price of a flip or a protein exchange equals
//! `total(after) − total(before)` (relative 1e-10, absolute 1e-9), "after"
//! being the move applied to a copy. Case counts: 256 per property.

use minicell_testkit as common;

use common::*;
use minicell_binding::{protein_bond_count, Binding};
use minicell_core::{vec3, Delta, EnergyTerm, Engine, EngineConfig, Outcome};
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Scene {
    nshell: usize,
    relax: u64,
    seed: u64,
    w: f64,
    protein_fraction: f64,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        2usize..=6,
        0u64..=4,
        0u64..1000,
        prop_oneof![Just(1.0), -10.0..10.0f64, Just(10.0)],
        0.0..=1.0f64,
    )
        .prop_map(|(nshell, relax, seed, w, protein_fraction)| Scene {
            nshell,
            relax,
            seed,
            w,
            protein_fraction,
        })
}

fn build(s: &Scene) -> Engine<Binding> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    let count = (s.protein_fraction * mesh.n_vertices() as f64).round() as usize;
    let mesh = with_proteins(mesh, count, 1.0, s.seed);
    Engine::new(mesh, Binding::new(s.w).unwrap(), EngineConfig::default()).unwrap()
}

fn check(term: &Binding, before: f64, after: f64, delta: Delta, what: &str) -> Result<(), TestCaseError> {
    prop_assert_eq!(delta.work, 0.0, "{}: binding is conservative", what);
    let global = after - before;
    prop_assert!(
        (delta.energy - global).abs() <= tol(global),
        "{what}: local {} vs total(after) − total(before) = {after} − {before} = {global} (w = {})",
        delta.energy,
        term.w()
    );
    Ok(())
}

proptest! {
    #![proptest_config(cases(256))]

    /// Vertex moves never change the bond set, hence never `W_d`.
    #[test]
    fn vertex_move_is_free(
        s in scene(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let mut e = build(&s);
        let d = vec3(dx, dy, dz);
        let Some((i, delta)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        prop_assert_eq!(delta, Delta::ZERO);
        let after = moved(e.mesh(), i, d);
        prop_assert_eq!(e.terms().total(&after), e.terms().total(e.mesh()));
    }

    #[test]
    fn flip_delta_equals_global_difference(s in scene(), start in 0usize..100_000) {
        let mut e = build(&s);
        let Some((b, delta)) = first_valid_flip(&mut e, start) else {
            return Ok(());
        };
        let after = flipped(e.mesh(), b);
        let t = e.terms();
        check(t, t.total(e.mesh()).unwrap(), t.total(&after).unwrap(), delta, &format!("flip of {:?}", e.mesh().bond(b)))?;
        // and flipping back is priced at exactly minus that
        let back = Engine::new(after, *t, EngineConfig::default()).unwrap();
        prop_assert_eq!(back.evaluate_flip(b).delta.energy, -delta.energy);
    }

    #[test]
    fn exchange_delta_equals_global_difference(s in scene(), start in 0usize..100_000) {
        let mut e = build(&s);
        let Some((b, delta)) = first_valid_exchange(&mut e, start) else {
            return Ok(());
        };
        let m = e.mesh();
        let [u, v] = m.bond(b).map(|x| x as usize);
        let (from, to) = if m.is_protein(u) { (u, v) } else { (v, u) };
        let after = exchanged(m, from, to);
        prop_assert_eq!(after.n_proteins(), m.n_proteins());
        let t = e.terms();
        check(t, t.total(m).unwrap(), t.total(&after).unwrap(), delta, &format!("exchange {from} -> {to}"))?;
    }

    /// Only bonds between two proteins count: the total equals `−w` times
    /// a count made independently from the 1-rings.
    #[test]
    fn total_counts_protein_pairs(s in scene()) {
        let e = build(&s);
        let m = e.mesh();
        let mut pairs = 0usize;
        for i in 0..m.n_vertices() {
            for &j in m.neighbours(i) {
                if (j as usize) > i && m.is_protein(i) && m.is_protein(j as usize) {
                    pairs += 1;
                }
            }
        }
        prop_assert_eq!(protein_bond_count(m), pairs);
        prop_assert_eq!(e.terms().total(m), Some(-s.w * pairs as f64));
    }
}

/// Over an accepted trajectory of ≥ 10⁴ moves (vertex moves, flips and
/// exchanges; binding alone, so vertex moves are always free), the running
/// sum of deltas equals `W_d(final) − W_d(initial)`: exactly for `w = 1`
/// (all partial sums are small integers), within `1e-12 · n_accepted · |w|`
/// otherwise. `N_c` is conserved.
#[test]
fn running_sum_over_accepted_trajectory_equals_total_change() {
    for (nshell, w, nc, seed) in [(5usize, 1.0, 30usize, 1u64), (4, 3.7, 25, 2), (6, -0.6, 60, 3)] {
        let mesh = with_proteins(minicell_core::builder::dipyramid(nshell).unwrap(), nc, 1.0, seed);
        let term = Binding::new(w).unwrap();
        let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
        let w0 = term.total(e.mesh()).unwrap();
        let mut r = rng(seed);
        let nb = e.mesh().n_bonds();
        let (mut accepted, mut changed) = (0u64, 0u64);
        while accepted < 10_000 || changed < 100 {
            let b = minicell_core::math::uniform_index(&mut r, nb);
            let before = e.energy_sum();
            let o = if accepted % 2 == 0 {
                e.try_flip(b, &mut r)
            } else {
                e.try_exchange(b, &mut r)
            };
            accepted += (o == Outcome::Accepted) as u64;
            changed += (e.energy_sum() != before) as u64;
            let i = minicell_core::math::uniform_index(&mut r, e.mesh().n_vertices());
            let d = e.propose_displacement(&mut r);
            accepted += (e.try_vertex_move(i, d, &mut r) == Outcome::Accepted) as u64;
        }
        e.check_invariants().unwrap();
        assert_eq!(e.mesh().n_proteins(), nc);
        let wf = term.total(e.mesh()).unwrap();
        let diff = e.energy_sum() - (wf - w0);
        println!(
            "nshell {nshell} w {w}: {accepted} accepted, {changed} changed W_d: W0 {w0}, Wf {wf}, deviation {diff:e}"
        );
        if w == 1.0 {
            assert_eq!(e.energy_sum(), wf - w0);
        } else {
            assert!(diff.abs() <= 1e-12 * accepted as f64 * w.abs());
        }
    }
}
