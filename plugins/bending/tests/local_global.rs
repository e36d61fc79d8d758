//! Local vs global for the bending term (MODEL.md §5, §10.2 (v)).
//!
//! For random valid meshes (dipyramids of `nshell` 2–6, relaxed by 0–4
//! sweeps of accepted random moves and flips so that they are irregular),
//! random protein placements and random parameters (κ up to 1000, c0 in
//! [−3, 3]), the delta the engine prices through [`Engine::evaluate_vertex_move`],
//! [`Engine::evaluate_flip`] and [`Engine::evaluate_exchange`] — with the
//! bending term alone — must equal the change of the global total, where the
//! "after" state is produced by actually applying the move to a copy and
//! rebuilding every cache from scratch:
//!
//! * against the per-vertex difference `κ Σ_i (e_i' − e_i)` over **all**
//!   vertices: relative 1e-10, absolute 1e-9 near zero; every vertex outside
//!   the patch the term was handed must be bit-for-bit unchanged (locality);
//! * against `total(after) − total(before)`: the same tolerance plus the
//!   a-priori rounding bound `N ε (W + W')` of the two naive N-term sums
//!   (which, at κ = 1000 and c0 = 3, is of order 1e-9 itself).
//!
//! Case counts: 256 per property. Shrinking reduces `nshell`, the relaxation
//! sweeps, the seed, κ, c0, the protein fraction, the start index and the
//! displacement components, so a failure reads like
//! `nshell = 2, relax = 0, seed = 0, … , start = 3, d = (0.1, 0, 0)`.

use minicell_testkit as common;

use common::*;
use minicell_bending::Bending;
use minicell_core::{vec3, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Outcome, Vec3};
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Scene {
    nshell: usize,
    relax: u64,
    seed: u64,
    kappa: f64,
    c0: f64,
    protein_fraction: f64,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        2usize..=6,
        0u64..=4,
        0u64..1000,
        prop_oneof![Just(20.0), 0.0..1000.0f64, Just(1000.0)],
        prop_oneof![Just(1.0), -3.0..3.0f64, Just(3.0)],
        0.0..=1.0f64,
    )
        .prop_map(|(nshell, relax, seed, kappa, c0, protein_fraction)| Scene {
            nshell,
            relax,
            seed,
            kappa,
            c0,
            protein_fraction,
        })
}

fn build(s: &Scene) -> Engine<Bending> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    let count = (s.protein_fraction * mesh.n_vertices() as f64).round() as usize;
    let mesh = with_proteins(mesh, count, s.c0, s.seed);
    Engine::new(mesh, Bending::new(s.kappa).unwrap(), EngineConfig::default()).unwrap()
}

/// Independent implementation of the MODEL.md §5a vertex energy
/// `e_i = ½ A_i (C_i − c_i)²`, straight from the formulas (cotangents from
/// `u·v / sqrt(|u|²|v|² − (u·v)²)`, triangle normals from the cross products
/// of the ring). It uses only positions and 1-rings, none of the core's
/// cached geometry. Returns `(A_i, C_i, e_i)`.
pub fn reference_vertex(mesh: &Mesh, i: usize) -> (f64, f64, f64) {
    let ring = mesh.neighbours(i);
    let d = ring.len();
    let ri = mesh.position(i);
    let cot = |apex: Vec3, a: Vec3, b: Vec3| {
        let u = a - apex;
        let v = b - apex;
        let uv = u.dot(&v);
        uv / (u.dot(&u) * v.dot(&v) - uv * uv).sqrt()
    };
    let mut h = vec3(0.0, 0.0, 0.0);
    let mut area = 0.0;
    let mut n_out = vec3(0.0, 0.0, 0.0);
    for s in 0..d {
        let j = mesh.position(ring[s] as usize);
        let jm = mesh.position(ring[(s + d - 1) % d] as usize);
        let jp = mesh.position(ring[(s + 1) % d] as usize);
        let w = 0.5 * (cot(jm, ri, j) + cot(jp, ri, j));
        h += (j - ri) * w;
        area += 0.25 * w * (j - ri).dot(&(j - ri));
        // triangle (i, j, j+) is CCW seen from outside
        let nt = (j - ri).cross(&(jp - ri));
        n_out += nt / nt.norm();
    }
    // σ = +1 if h points along the inward normal sum
    let sigma = if h.dot(&(-n_out)) >= 0.0 { 1.0 } else { -1.0 };
    let c = sigma * h.norm() / area;
    let ci = mesh.spontaneous_curvature(i);
    (area, c, 0.5 * area * (c - ci) * (c - ci))
}

/// `κ Σ_i e_i` from [`reference_vertex`].
pub fn reference_bending(mesh: &Mesh, kappa: f64) -> f64 {
    kappa * (0..mesh.n_vertices()).map(|i| reference_vertex(mesh, i).2).sum::<f64>()
}

/// `κ Σ_i (e_i(after) − e_i(before))` over all vertices, from fresh caches,
/// and the vertices whose energy changed at all.
fn per_vertex_difference(kappa: f64, before: &Mesh, after: &Mesh) -> (f64, Vec<usize>) {
    let (b, a) = (fresh(before), fresh(after));
    let mut sum = 0.0;
    let mut changed = Vec::new();
    for i in 0..b.n_vertices() {
        let eb = Bending::vertex_energy(b.vertex_geometry(i), b.spontaneous_curvature(i));
        let ea = Bending::vertex_energy(a.vertex_geometry(i), a.spontaneous_curvature(i));
        if eb.to_bits() != ea.to_bits() {
            changed.push(i);
            sum += kappa * (ea - eb);
        }
    }
    (sum, changed)
}

/// Checks a priced delta against both global differences.
fn check(
    term: &Bending,
    before: &Mesh,
    after: &Mesh,
    delta: Delta,
    patch: &[usize],
    what: &str,
) -> Result<(), TestCaseError> {
    prop_assert!(!delta.energy.is_nan(), "{what}: NaN price");
    prop_assert_eq!(delta.work, 0.0, "{}: bending is conservative", what);
    prop_assert!(
        delta.energy.is_finite(),
        "{what}: a valid mesh state was forbidden (A_i > 0 always holds inside the bond window)"
    );
    let (global, changed) = per_vertex_difference(term.kappa(), before, after);
    for v in &changed {
        prop_assert!(
            patch.contains(v),
            "{what}: vertex {v} outside the patch {patch:?} changed its energy"
        );
    }
    prop_assert!(
        (delta.energy - global).abs() <= tol(global),
        "{what}: local {} vs per-vertex global {} (diff {:e})",
        delta.energy,
        global,
        delta.energy - global
    );
    let (w0, w1) = (term.total(&fresh(before)).unwrap(), term.total(&fresh(after)).unwrap());
    let rounding = before.n_vertices() as f64 * f64::EPSILON * (w0.abs() + w1.abs());
    prop_assert!(
        (delta.energy - (w1 - w0)).abs() <= tol(w1 - w0) + rounding,
        "{what}: local {} vs total(after) − total(before) = {} − {} = {} (diff {:e}, rounding bound {:e})",
        delta.energy,
        w1,
        w0,
        w1 - w0,
        delta.energy - (w1 - w0),
        rounding
    );
    Ok(())
}

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn vertex_move_delta_equals_global_difference(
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
        let before = e.mesh().clone();
        let after = moved(&before, i, d);
        let mut patch = vec![i];
        patch.extend(before.neighbours(i).iter().map(|&j| j as usize));
        check(e.terms(), &before, &after, delta, &patch, &format!("move of {i} by {d:?}"))?;
    }

    #[test]
    fn flip_delta_equals_global_difference(s in scene(), start in 0usize..100_000) {
        let mut e = build(&s);
        let Some((b, delta)) = first_valid_flip(&mut e, start) else {
            return Ok(());
        };
        let before = e.mesh().clone();
        let after = flipped(&before, b);
        let [i, k] = before.bond(b);
        let m_p: Vec<usize> = before
            .neighbours(i as usize)
            .iter()
            .filter(|&&x| before.are_bonded(x as usize, k as usize))
            .map(|&x| x as usize)
            .collect();
        let mut patch = vec![i as usize, k as usize];
        patch.extend(m_p);
        check(e.terms(), &before, &after, delta, &patch, &format!("flip of bond {b} = {:?}", before.bond(b)))?;
    }

    #[test]
    fn exchange_delta_equals_global_difference(s in scene(), start in 0usize..100_000) {
        let mut e = build(&s);
        let Some((b, delta)) = first_valid_exchange(&mut e, start) else {
            return Ok(());
        };
        let before = e.mesh().clone();
        let [u, v] = before.bond(b).map(|x| x as usize);
        let (from, to) = if before.is_protein(u) { (u, v) } else { (v, u) };
        let after = exchanged(&before, from, to);
        check(e.terms(), &before, &after, delta, &[from, to], &format!("exchange {from} -> {to}"))?;
    }

    /// A flip is an involution and has no work: flipping the new bond back
    /// is priced at minus the forward price, to round-off (MODEL.md §10.1).
    #[test]
    fn flip_back_is_priced_at_minus_forward(s in scene(), start in 0usize..100_000) {
        let mut e = build(&s);
        let Some((b, fwd)) = first_valid_flip(&mut e, start) else {
            return Ok(());
        };
        let after = flipped(e.mesh(), b);
        let back = Engine::new(after, *e.terms(), EngineConfig::default()).unwrap();
        let p = back.evaluate_flip(b);
        prop_assert!(p.valid, "the reverse flip must be valid");
        let scale = e.terms().total(e.mesh()).unwrap().abs().max(1.0);
        prop_assert!(
            (fwd.energy + p.delta.energy).abs() <= 1e-13 * scale,
            "forward {} back {}", fwd.energy, p.delta.energy
        );
    }

    /// The core's cached curvature and area, hence `total`, agree with an
    /// independent implementation of the §5a formulas.
    #[test]
    fn total_matches_independent_formula(s in scene()) {
        let e = build(&s);
        let m = e.mesh();
        for i in 0..m.n_vertices() {
            let (a, c, _) = reference_vertex(m, i);
            let g = m.vertex_geometry(i);
            prop_assert!((g.area - a).abs() <= 1e-12 * a.abs().max(1.0), "A_{i}: {} vs {a}", g.area);
            prop_assert!((g.curvature - c).abs() <= 1e-9 * c.abs().max(1.0), "C_{i}: {} vs {c}", g.curvature);
        }
        let w = e.terms().total(m).unwrap();
        let r = reference_bending(m, s.kappa);
        prop_assert!((w - r).abs() <= 1e-9 * r.abs().max(1.0), "W_b {w} vs reference {r}");
    }
}

/// Over an accepted trajectory of ≥ 10⁴ moves (vertex moves, flips and
/// protein exchanges, driven through `try_*` exactly as a sweep does), the
/// engine's running sum of accepted deltas ([`Engine::energy_sum`]) equals
/// the change of the total recomputed from scratch.
///
/// Tolerance: `1e-11 · max(|W_0|, |W_f|, 1)`, i.e. about 10⁵ ε of the energy
/// scale after 10⁴ accumulations (the measured deviation is printed; a wrong
/// delta anywhere would show up at the scale of a single `κ e_i`, 10⁻² – 10²).
#[test]
fn running_sum_over_accepted_trajectory_equals_total_change() {
    for (nshell, kappa, c0, nc, seed) in [
        (5usize, 20.0, 1.0, 20usize, 1u64),
        (4, 300.0, 3.0, 30, 2),
        (3, 50.0, -2.0, 15, 3),
    ] {
        let mesh = with_proteins(minicell_core::builder::dipyramid(nshell).unwrap(), nc, c0, seed);
        let term = Bending::new(kappa).unwrap();
        let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
        let w0 = term.total(&fresh(e.mesh())).unwrap();
        let mut r = rng(seed);
        let n = e.mesh().n_vertices();
        let nb = e.mesh().n_bonds();
        let mut accepted = 0u64;
        let mut exchanges = 0u64;
        while accepted < 10_000 {
            for i in 0..n {
                let d = e.propose_displacement(&mut r);
                accepted += (e.try_vertex_move(i, d, &mut r) == Outcome::Accepted) as u64;
            }
            for _ in 0..3 * n {
                let b = minicell_core::math::uniform_index(&mut r, nb);
                accepted += (e.try_flip(b, &mut r) == Outcome::Accepted) as u64;
            }
            for _ in 0..n {
                let b = minicell_core::math::uniform_index(&mut r, nb);
                let ok = e.try_exchange(b, &mut r) == Outcome::Accepted;
                accepted += ok as u64;
                exchanges += ok as u64;
            }
        }
        e.check_invariants().unwrap();
        assert_eq!(e.mesh().n_proteins(), nc, "the exchange move conserves N_c");
        for i in 0..n {
            let c = e.mesh().spontaneous_curvature(i);
            assert_eq!(c, if e.mesh().is_protein(i) { c0 } else { 0.0 });
        }
        assert!(exchanges > 0, "no exchange was accepted");
        let wf = term.total(&fresh(e.mesh())).unwrap();
        let tol = 1e-11 * w0.abs().max(wf.abs()).max(1.0);
        let diff = e.energy_sum() - (wf - w0);
        println!(
            "nshell {nshell} κ {kappa} c0 {c0}: {accepted} accepted ({exchanges} exchanges), W0 {w0:.6}, Wf {wf:.6}, \
             running sum {:.6}, deviation {diff:e} (tolerance {tol:e})",
            e.energy_sum()
        );
        assert!(
            diff.abs() <= tol,
            "running sum {} vs Wf − W0 = {} (diff {diff:e} > {tol:e})",
            e.energy_sum(),
            wf - w0
        );
    }
}
