//! The active-force work against independent evaluations (MODEL.md §5c,
//! §10.4).
//!
//! The reference value of every test is built here from scratch: the vertex
//! normal is the normalised sum of the unit normals of the triangles
//! `(i, j_s, j_{s+1})` of the 1-ring, computed from the positions of the
//! moved (or unmoved) mesh, never from the core's caches or patch.
//! Case counts: 256 per property.

use minicell_testkit as common;

use common::*;
use minicell_active_force::{ActiveForce, NormalTiming};
use minicell_core::{builder, vec3, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Vec3};
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Scene {
    nshell: usize,
    relax: u64,
    seed: u64,
    force: f64,
    protein_fraction: f64,
    pre_move: bool,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        2usize..=6,
        0u64..=4,
        0u64..1000,
        prop_oneof![Just(2.0), 0.0..10.0f64],
        prop_oneof![Just(1.0), 0.0..=1.0f64],
        any::<bool>(),
    )
        .prop_map(|(nshell, relax, seed, force, protein_fraction, pre_move)| Scene {
            nshell,
            relax,
            seed,
            force,
            protein_fraction,
            pre_move,
        })
}

fn term(s: &Scene) -> ActiveForce {
    let timing = if s.pre_move {
        NormalTiming::PreMove
    } else {
        NormalTiming::PostMove
    };
    ActiveForce::new(s.force).unwrap().with_normal(timing)
}

fn build(s: &Scene) -> Engine<ActiveForce> {
    let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
    let count = (s.protein_fraction * mesh.n_vertices() as f64).round() as usize;
    let mesh = with_proteins(mesh, count, 1.0, s.seed);
    Engine::new(mesh, term(s), EngineConfig::default()).unwrap()
}

proptest! {
    #![proptest_config(cases(256))]

    /// `ΔW_F = −F n̂ · δr` on protein vertices (n̂ of the post-move or the
    /// pre-move geometry), exactly 0 elsewhere; never an energy.
    #[test]
    fn work_equals_direct_evaluation(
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
        prop_assert_eq!(delta.energy, 0.0);
        if !e.mesh().is_protein(i) {
            prop_assert_eq!(delta, Delta::ZERO);
            return Ok(());
        }
        let n = if s.pre_move { normal_from_scratch(e.mesh(), i) } else { normal_from_scratch(&moved(e.mesh(), i, d), i) };
        let expected = -s.force * n.dot(&d);
        prop_assert!(
            (delta.work - expected).abs() <= 1e-13 * s.force.max(1.0),
            "move of {i} by {d:?}: work {} vs −F n̂·δr = {expected} (n̂ = {n:?})",
            delta.work
        );
    }

    /// Forward `δ` then back `−δ`: the works sum to
    /// `−F (n̂(r′) − n̂(r)) · δ` with the post-move normal (MODEL.md §10.4),
    /// and to `+F (n̂(r′) − n̂(r)) · δ` with the pre-move normal — not to 0.
    #[test]
    fn forward_then_back_leaves_the_predicted_remainder(
        s in scene(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let s = Scene { protein_fraction: 1.0, ..s };
        let mut e = build(&s);
        let d = vec3(dx, dy, dz);
        let Some((i, fwd)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        let after = moved(e.mesh(), i, d);
        let (n0, n1) = (normal_from_scratch(e.mesh(), i), normal_from_scratch(&after, i));
        let back_engine = Engine::new(after, term(&s), EngineConfig::default()).unwrap();
        let back = back_engine.evaluate_vertex_move(i, -d);
        prop_assert!(back.valid, "the reverse of a valid move is valid");
        let sign = if s.pre_move { 1.0 } else { -1.0 };
        let expected = sign * s.force * (n1 - n0).dot(&d);
        prop_assert!(
            (fwd.work + back.delta.work - expected).abs() <= 1e-13 * s.force.max(1.0),
            "move of {i} by {d:?}: forward {} + back {} = {} vs {expected}",
            fwd.work,
            back.delta.work,
            fwd.work + back.delta.work
        );
    }

    /// Flips and protein exchanges move nothing: no work.
    #[test]
    fn flips_and_exchanges_do_no_work(s in scene(), start in 0usize..100_000) {
        let s = Scene { protein_fraction: 0.5, ..s };
        let mut e = build(&s);
        if let Some((_, d)) = first_valid_flip(&mut e, start) {
            prop_assert_eq!(d, Delta::ZERO);
        }
        if let Some((_, d)) = first_valid_exchange(&mut e, start) {
            prop_assert_eq!(d, Delta::ZERO);
        }
    }
}

/// The forward-then-back remainder is O(s²): halving the step quarters it
/// (s = 0.04, 0.02, 0.01, 0.005; successive ratios within 4 ± 0.4, the last
/// within 4 ± 0.15). Checked on an irregular mesh, on every vertex where the
/// move is valid at all step sizes and the remainder at s = 0.04 exceeds
/// 2·10⁻⁴ (58 of 127 vertices; below that the s³ term is comparable).
/// Negative control for `work_equals_direct_evaluation`: a price 1 % too
/// large, and the pre-move normal where the post-move one is expected, both
/// miss the direct evaluation by far more than its tolerance.
#[test]
fn direct_evaluation_detects_a_wrong_price() {
    let s = Scene {
        nshell: 4,
        relax: 2,
        seed: 9,
        force: 2.0,
        protein_fraction: 1.0,
        pre_move: false,
    };
    let mut e = build(&s);
    let d = vec3(0.08, -0.05, 0.06);
    let (i, delta) = first_valid_move(&mut e, 0, d).unwrap();
    let expected = -s.force * normal_from_scratch(&moved(e.mesh(), i, d), i).dot(&d);
    let tolerance = 1e-13 * s.force;
    assert!((delta.work - expected).abs() <= tolerance);
    let off = (1.01 * delta.work - expected).abs();
    let pre = Engine::new(
        e.mesh().clone(),
        term(&Scene { pre_move: true, ..s }),
        EngineConfig::default(),
    )
    .unwrap();
    let timing = (pre.evaluate_vertex_move(i, d).delta.work - expected).abs();
    println!("misses of the direct evaluation: price x1.01 {off:.2e}, pre-move normal {timing:.2e}, tolerance {tolerance:.0e}");
    assert!(off > 1e6 * tolerance && timing > 1e6 * tolerance);
}

#[test]
fn forward_then_back_remainder_is_second_order() {
    let mesh = with_proteins(relaxed_dipyramid(5, 3, 11), 127, 1.0, 0);
    let f = ActiveForce::new(2.0).unwrap();
    let e = Engine::new(mesh, f, EngineConfig::default()).unwrap();
    let u = vec3(0.48, -0.6, 0.64); // unit
    let mut checked = 0;
    for i in 0..e.mesh().n_vertices() {
        let mut rem = Vec::new();
        for s in [0.04, 0.02, 0.01, 0.005] {
            let d = u * s;
            let p = e.evaluate_vertex_move(i, d);
            if !p.valid {
                break;
            }
            let back = Engine::new(moved(e.mesh(), i, d), f, EngineConfig::default()).unwrap();
            rem.push(p.delta.work + back.evaluate_vertex_move(i, -d).delta.work);
        }
        if rem.len() < 4 {
            continue;
        }
        if rem[0].abs() < 2e-4 {
            continue; // tiny s² coefficient: the O(s³) part dominates at s = 0.04
        }
        for k in 0..3 {
            let ratio = rem[k] / rem[k + 1];
            assert!(
                (3.6..4.4).contains(&ratio),
                "vertex {i}: remainders {rem:?}, ratio {ratio}"
            );
        }
        let last = rem[2] / rem[3];
        assert!(
            (3.85..4.15).contains(&last),
            "vertex {i}: remainders {rem:?} do not converge to s²"
        );
        checked += 1;
    }
    println!("{checked} vertices checked");
    assert!(checked >= 40, "only {checked} vertices checked");
}

/// Face-interior vertices of a dipyramid face: their 1-ring is a flat
/// regular hexagon. (Vertex indices with all six triangles coplanar.)
fn flat_vertices(mesh: &Mesh) -> Vec<(usize, Vec3)> {
    (0..mesh.n_vertices())
        .filter_map(|i| {
            let n = normal_from_scratch(mesh, i);
            let ring = mesh.neighbours(i);
            let flat = mesh.degree(i) == 6
                && ring
                    .iter()
                    .all(|&j| (mesh.position(j as usize) - mesh.position(i)).dot(&n).abs() < 1e-12);
            flat.then_some((i, n))
        })
        .collect()
}

fn tangent_basis(n: &Vec3) -> (Vec3, Vec3) {
    let h = if n.x.abs() < 0.9 {
        vec3(1.0, 0.0, 0.0)
    } else {
        vec3(0.0, 1.0, 0.0)
    };
    let t1 = (h - n * n.dot(&h)).normalize();
    (t1, n.cross(&t1))
}

/// On a flat patch a tangential move keeps the post-move normal equal to
/// the pre-move one, so the work is zero; a move along the normal keeps it
/// too (by the hexagon's symmetry) and costs exactly `−F δ` outward,
/// `+F δ` inward.
#[test]
fn flat_patch_tangential_move_is_free_normal_move_is_minus_f_delta() {
    let mut mesh = builder::dipyramid(6).unwrap();
    for i in 0..mesh.n_vertices() {
        mesh.set_protein(i, Some(1.0));
    }
    let flat = flat_vertices(&mesh);
    assert!(flat.len() >= 50, "{} flat vertices", flat.len());
    for timing in [NormalTiming::PostMove, NormalTiming::PreMove] {
        let force = 2.5;
        let e = Engine::new(
            mesh.clone(),
            ActiveForce::new(force).unwrap().with_normal(timing),
            EngineConfig::default(),
        )
        .unwrap();
        for &(i, n) in &flat {
            let (t1, t2) = tangent_basis(&n);
            for k in 0..8 {
                let phi = k as f64 * 0.785;
                let d = (t1 * phi.cos() + t2 * phi.sin()) * 0.12;
                let p = e.evaluate_vertex_move(i, d);
                assert!(p.valid);
                let n_after = normal_from_scratch(&moved(e.mesh(), i, d), i);
                assert!((n_after - n).norm() < 1e-14, "tangential move tilted the normal");
                assert!(
                    p.delta.work.abs() < 1e-14,
                    "vertex {i}, tangential {d:?}: work {}",
                    p.delta.work
                );
            }
            for delta in [0.1, -0.1, 0.03] {
                let p = e.evaluate_vertex_move(i, n * delta);
                assert!(p.valid);
                let n_after = normal_from_scratch(&moved(e.mesh(), i, n * delta), i);
                assert!((n_after - n).norm() < 1e-13);
                assert!(
                    (p.delta.work + force * delta).abs() < 1e-13,
                    "vertex {i}, normal move {delta}: work {}",
                    p.delta.work
                );
            }
        }
    }
}

/// Hand-computed signs: the apexes of the dipyramid (5-fold symmetric, so
/// the normal stays on the axis) moved outward along the axis by δ cost
/// `ΔW_F = −F δ`, inward `+F δ`; a bare apex costs nothing.
#[test]
fn apex_moved_along_the_axis() {
    let mut mesh = builder::dipyramid(4).unwrap();
    let bottom = mesh.n_vertices() - 1;
    mesh.set_protein(0, Some(1.0));
    mesh.set_protein(bottom, Some(1.0));
    let force = 2.0;
    for timing in [NormalTiming::PostMove, NormalTiming::PreMove] {
        let e = Engine::new(
            mesh.clone(),
            ActiveForce::new(force).unwrap().with_normal(timing),
            EngineConfig::default(),
        )
        .unwrap();
        for delta in [0.15, 0.05] {
            let up = e.evaluate_vertex_move(0, vec3(0.0, 0.0, delta));
            assert!((up.delta.work + force * delta).abs() < 1e-14, "{up:?}");
            let down = e.evaluate_vertex_move(0, vec3(0.0, 0.0, -delta));
            assert!((down.delta.work - force * delta).abs() < 1e-14, "{down:?}");
            let out = e.evaluate_vertex_move(bottom, vec3(0.0, 0.0, -delta));
            assert!((out.delta.work + force * delta).abs() < 1e-14, "{out:?}");
        }
        // a bare vertex does no work
        let bare = e.evaluate_vertex_move(1, vec3(0.0, 0.0, 0.1));
        assert!(bare.valid);
        assert_eq!(bare.delta, Delta::ZERO);
    }
}

/// Orientation: on the (convex, star-shaped) dipyramid every vertex normal
/// points away from the centre, and the apex normal is +z exactly.
#[test]
fn normals_point_outward() {
    let mesh = builder::dipyramid(7).unwrap();
    for i in 0..mesh.n_vertices() {
        let n = mesh.vertex_geometry(i).normal;
        assert!(n.dot(&mesh.position(i)) > 0.0, "vertex {i}");
        assert!((n - normal_from_scratch(&mesh, i)).norm() < 1e-14);
    }
    assert!((mesh.vertex_geometry(0).normal - vec3(0.0, 0.0, 1.0)).norm() < 1e-14);
}

/// `total_force = Σ_proteins F n̂_i = Σ_i force_on(i)`; on the symmetric
/// dipyramid covered with proteins it vanishes; on the top apex alone it is
/// `F ẑ`.
#[test]
fn total_force_bookkeeping() {
    let mut mesh = with_proteins(relaxed_dipyramid(5, 2, 3), 40, 1.0, 3);
    let f = ActiveForce::new(1.5).unwrap();
    let mut sum = Vec3::zeros();
    for i in 0..mesh.n_vertices() {
        let fi = f.force_on(&mesh, i);
        if mesh.is_protein(i) {
            assert!((fi - normal_from_scratch(&mesh, i) * 1.5).norm() < 1e-13);
        } else {
            assert_eq!(fi, Vec3::zeros());
        }
        sum += fi;
    }
    assert!((f.total_force(&mesh) - sum).norm() < 1e-12);
    mesh = builder::dipyramid(5).unwrap();
    for i in 0..mesh.n_vertices() {
        mesh.set_protein(i, Some(1.0));
    }
    assert!(f.total_force(&mesh).norm() < 1e-11);
    assert!(f.total(&mesh).is_none());
}
