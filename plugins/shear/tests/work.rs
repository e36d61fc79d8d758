//! The shear work against independent evaluations (MODEL.md §5e, §10.3,
//! §10.4).
//!
//! Reference values are built here from scratch: the vertex normal from the
//! positions and the CCW 1-ring of the moved (or unmoved) mesh, the force
//! from the formula `[a (z' − z_ad) + b] (v̂ − (v̂·n̂) n̂)` with the trial
//! height. Case counts: 256 per property.

use minicell_testkit as common;

use common::*;
use core::f64::consts::PI;
use minicell_core::{builder, vec3, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Vec3};
use minicell_shear::{NormalTiming, Shear};
use proptest::prelude::*;

/// `[a (z − z_ad) + b] (v̂ − (v̂·n̂) n̂)`, written out independently.
fn shear_force(a: f64, b: f64, v: Vec3, z_ad: f64, z: f64, n: Vec3) -> Vec3 {
    let t = v - n * v.dot(&n);
    t * (a * (z - z_ad) + b)
}

#[derive(Clone, Debug)]
struct Scene {
    nshell: usize,
    relax: u64,
    seed: u64,
    a: f64,
    b: f64,
    angle: f64,
    gap: f64,
    pre_move: bool,
}

fn scene() -> impl Strategy<Value = Scene> {
    (
        2usize..=6,
        0u64..=4,
        0u64..1000,
        prop_oneof![Just(0.01), 0.0..0.1f64],
        prop_oneof![Just(0.0), 0.0..1.0f64],
        prop_oneof![Just(0.0), Just(PI), 0.0..2.0 * PI],
        prop_oneof![Just(0.0), 0.0..2.0f64],
        any::<bool>(),
    )
        .prop_map(|(nshell, relax, seed, a, b, angle, gap, pre_move)| Scene {
            nshell,
            relax,
            seed,
            a,
            b,
            angle,
            gap,
            pre_move,
        })
}

impl Scene {
    fn dir(&self) -> Vec3 {
        vec3(self.angle.cos(), self.angle.sin(), 0.0)
    }
    fn term(&self, z_ad: f64) -> Shear {
        let timing = if self.pre_move {
            NormalTiming::PreMove
        } else {
            NormalTiming::PostMove
        };
        Shear::new(self.a, self.b, self.dir(), z_ad)
            .unwrap()
            .with_normal(timing)
    }
}

fn build(s: &Scene) -> Engine<Shear> {
    let mesh = with_proteins(relaxed_dipyramid(s.nshell, s.relax, s.seed), 10, 1.0, s.seed);
    let z_ad = mesh.min_z() - s.gap;
    Engine::new(mesh, s.term(z_ad), EngineConfig::default()).unwrap()
}

proptest! {
    #![proptest_config(cases(256))]

    /// `ΔW_s = −F_sh · δr` on every vertex (protein or not), with the
    /// trial height and the post-move (or pre-move) normal; never an energy.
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
        let m = e.mesh();
        let n = if s.pre_move { normal_from_scratch(m, i) } else { normal_from_scratch(&moved(m, i, d), i) };
        let z_new = m.position(i).z + d.z;
        let f = shear_force(s.a, s.b, s.dir(), e.terms().z_ad(), z_new, n);
        let expected = -f.dot(&d);
        prop_assert!(
            (delta.work - expected).abs() <= 1e-14 * (1.0 + f.norm()),
            "move of {i} by {d:?}: work {} vs −F_sh·δr = {expected}",
            delta.work
        );
    }

    /// With `b = 0` the force vanishes at the substrate height: a move that
    /// ends exactly at `z' = z_ad` does no work, whatever its direction.
    #[test]
    fn no_work_at_the_substrate_height(
        s in scene(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let mesh = relaxed_dipyramid(s.nshell, s.relax, s.seed);
        let n = mesh.n_vertices();
        let i = start % n;
        let d = vec3(dx, dy, dz);
        let z_ad = (mesh.position(i) + d).z; // exactly the trial height
        let term = Shear::new(s.a.max(0.001), 0.0, s.dir(), z_ad).unwrap();
        let e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
        let p = e.evaluate_vertex_move(i, d);
        if p.valid {
            prop_assert_eq!(p.delta, Delta::ZERO, "move of {} by {:?} to z' = z_ad", i, d);
        }
        prop_assert_eq!(term.force_at(z_ad, &vec3(0.0, 0.0, 1.0)), Vec3::zeros());
    }

    /// Forward `δ` then back `−δ`: the works sum to
    /// `−(F_sh(z', n̂_fwd) − F_sh(z, n̂_back)) · δ`, with `n̂_fwd = n̂(r′)`,
    /// `n̂_back = n̂(r)` for the post-move normal and the other way round for
    /// the pre-move one — not to 0 (no potential).
    #[test]
    fn forward_then_back_leaves_the_predicted_remainder(
        s in scene(),
        start in 0usize..1000,
        dx in -0.2..0.2f64,
        dy in -0.2..0.2f64,
        dz in -0.2..0.2f64,
    ) {
        let mut e = build(&s);
        let d = vec3(dx, dy, dz);
        let Some((i, fwd)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        let after = moved(e.mesh(), i, d);
        let (n0, n1) = (normal_from_scratch(e.mesh(), i), normal_from_scratch(&after, i));
        let (z0, z1) = (e.mesh().position(i).z, after.position(i).z);
        let back_engine = Engine::new(after, *e.terms(), EngineConfig::default()).unwrap();
        let back = back_engine.evaluate_vertex_move(i, -d);
        prop_assert!(back.valid);
        let (n_fwd, n_back) = if s.pre_move { (n0, n1) } else { (n1, n0) };
        let z_ad = e.terms().z_ad();
        let f_fwd = shear_force(s.a, s.b, s.dir(), z_ad, z1, n_fwd);
        let f_back = shear_force(s.a, s.b, s.dir(), z_ad, z0, n_back);
        let expected = -(f_fwd - f_back).dot(&d);
        prop_assert!(
            (fwd.work + back.delta.work - expected).abs() <= 1e-14 * (1.0 + f_fwd.norm()),
            "move of {i} by {d:?}: forward {} + back {} vs {expected}",
            fwd.work,
            back.delta.work
        );
    }

    /// `t · n̂ = 0`, `|t| = sin∠(v̂, n̂) ≤ 1`, `t = 0` for `n̂ ∥ v̂`.
    #[test]
    fn tangent_is_tangential_and_bounded(
        angle in 0.0..2.0 * PI,
        theta in 0.0..PI,
        phi in 0.0..2.0 * PI,
    ) {
        let s = Shear::new(1.0, 0.0, vec3(angle.cos(), angle.sin(), 0.0), 0.0).unwrap();
        let n = vec3(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
        let t = s.force_at(1.0, &n);
        prop_assert!(t.dot(&n).abs() < 1e-15);
        let cos = s.direction().dot(&n);
        prop_assert!((t.norm() - (1.0 - cos * cos).max(0.0).sqrt()).abs() < 1e-12);
        prop_assert!(t.norm() <= 1.0 + 1e-15);
        prop_assert!(s.force_at(1.0, &s.direction()).norm() < 1e-15);
        prop_assert!(s.force_at(1.0, &-s.direction()).norm() < 1e-15);
    }

    /// Rotating the configuration and the flow together about z leaves the
    /// work of the rotated move unchanged (MODEL.md §10.3).
    #[test]
    fn joint_rotation_about_z_is_a_symmetry(
        s in scene(),
        start in 0usize..1000,
        rot in 0.0..2.0 * PI,
        dx in -0.15..0.15f64,
        dy in -0.15..0.15f64,
        dz in -0.15..0.15f64,
    ) {
        let mut e = build(&s);
        let d = vec3(dx, dy, dz);
        let Some((i, w)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        let mut m = e.mesh().clone();
        m.rotate_about_z(rot, 0.0, 0.0);
        let rs = Scene { angle: s.angle + rot, ..s.clone() };
        let er = Engine::new(m, rs.term(e.terms().z_ad()), EngineConfig::default()).unwrap();
        let rd = vec3(rot.cos() * d.x - rot.sin() * d.y, rot.sin() * d.x + rot.cos() * d.y, d.z);
        let p = er.evaluate_vertex_move(i, rd);
        prop_assert!(p.valid);
        prop_assert!((p.delta.work - w.work).abs() <= 1e-12 * (1.0 + w.work.abs()), "{} vs {}", p.delta.work, w.work);
    }

    /// Flips and protein exchanges move nothing: no work.
    #[test]
    fn flips_and_exchanges_do_no_work(s in scene(), start in 0usize..100_000) {
        let mut e = build(&s);
        if let Some((_, d)) = first_valid_flip(&mut e, start) {
            prop_assert_eq!(d, Delta::ZERO);
        }
        if let Some((_, d)) = first_valid_exchange(&mut e, start) {
            prop_assert_eq!(d, Delta::ZERO);
        }
    }
}

/// The forward-then-back remainder is O(s²) (s = 0.04 … 0.005, successive
/// ratios within 4 ± 0.4, the last within 4 ± 0.15), on the vertices of an
/// irregular mesh where it is not accidentally tiny.
#[test]
fn forward_then_back_remainder_is_second_order() {
    let mesh = relaxed_dipyramid(5, 3, 11);
    let z_ad = mesh.min_z();
    let term = Shear::new(0.2, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap();
    let e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
    let u = vec3(0.48, -0.6, 0.64);
    let mut checked = 0;
    for i in 0..e.mesh().n_vertices() {
        let mut rem = Vec::new();
        for s in [0.04, 0.02, 0.01, 0.005] {
            let d = u * s;
            let p = e.evaluate_vertex_move(i, d);
            if !p.valid {
                break;
            }
            let back = Engine::new(moved(e.mesh(), i, d), term, EngineConfig::default()).unwrap();
            rem.push(p.delta.work + back.evaluate_vertex_move(i, -d).delta.work);
        }
        if rem.len() < 4 || rem[0].abs() < 1e-4 {
            continue;
        }
        for k in 0..3 {
            let ratio = rem[k] / rem[k + 1];
            assert!(
                (3.6..4.4).contains(&ratio),
                "vertex {i}: remainders {rem:?}, ratio {ratio}"
            );
        }
        let last = rem[2] / rem[3];
        assert!((3.85..4.15).contains(&last), "vertex {i}: remainders {rem:?}");
        checked += 1;
    }
    println!("{checked} vertices checked");
    assert!(checked >= 40, "only {checked} vertices checked");
}

/// Face-interior vertices of the dipyramid with their (flat, regular
/// hexagon) normal.
fn flat_vertices(mesh: &Mesh) -> Vec<(usize, Vec3)> {
    (0..mesh.n_vertices())
        .filter_map(|i| {
            let n = normal_from_scratch(mesh, i);
            let flat = mesh.degree(i) == 6
                && mesh
                    .neighbours(i)
                    .iter()
                    .all(|&j| (mesh.position(j as usize) - mesh.position(i)).dot(&n).abs() < 1e-12);
            flat.then_some((i, n))
        })
        .collect()
}

/// On a flat patch a move along the normal keeps the normal (hexagon
/// symmetry), and the shear force is tangential: no work, both timings.
#[test]
fn flat_patch_normal_move_is_free() {
    let mesh = builder::dipyramid(6).unwrap();
    let z_ad = builder::dipyramid_bottom(6);
    let flat = flat_vertices(&mesh);
    assert!(flat.len() >= 50);
    for timing in [NormalTiming::PostMove, NormalTiming::PreMove] {
        for dir in [vec3(1.0, 0.0, 0.0), vec3(-0.6, 0.8, 0.0)] {
            let term = Shear::new(0.05, 0.3, dir, z_ad).unwrap().with_normal(timing);
            let e = Engine::new(mesh.clone(), term, EngineConfig::default()).unwrap();
            for &(i, n) in &flat {
                for delta in [0.1, -0.1, 0.02] {
                    let p = e.evaluate_vertex_move(i, n * delta);
                    assert!(p.valid);
                    assert!((normal_from_scratch(&moved(e.mesh(), i, n * delta), i) - n).norm() < 1e-13);
                    assert!(
                        p.delta.work.abs() < 1e-15,
                        "vertex {i}: normal move {delta}: work {}",
                        p.delta.work
                    );
                }
            }
        }
    }
}

/// Hand-computed: on the upper face spanned by the apex and the corners at
/// 0° and 72° (outward normal horizontal part along 36°), a face vertex
/// moved by δ along the horizontal edge direction `e = (cos 36°, −sin 36°,
/// 0)` stays in the face (normal unchanged) and at its height, so
/// `ΔW_s = −a (z − z_ad) (v̂·e) δ`: `−a h cos 36° δ` for flow +x,
/// `+a h sin 36° δ` for flow +y.
#[test]
fn hand_computed_tangential_move_on_a_face() {
    let mesh = builder::dipyramid(6).unwrap();
    let z_ad = builder::dipyramid_bottom(6);
    let (s36, c36) = (36f64.to_radians().sin(), 36f64.to_radians().cos());
    let face: Vec<(usize, Vec3)> = flat_vertices(&mesh)
        .into_iter()
        .filter(|(_, n)| n.z > 0.0 && (vec3(n.x, n.y, 0.0).normalize() - vec3(s36, c36, 0.0)).norm() < 1e-9)
        .collect();
    assert!(face.len() >= 3, "{} vertices on the face", face.len());
    let edge = vec3(c36, -s36, 0.0);
    let (a, delta) = (0.01, 0.1);
    for (v, expected_factor) in [(vec3(1.0, 0.0, 0.0), -c36), (vec3(0.0, 1.0, 0.0), s36)] {
        let e = Engine::new(
            mesh.clone(),
            Shear::new(a, 0.0, v, z_ad).unwrap(),
            EngineConfig::default(),
        )
        .unwrap();
        for &(i, n) in &face {
            assert!(n.dot(&edge).abs() < 1e-12, "the edge direction lies in the face");
            let h = mesh.position(i).z - z_ad;
            let p = e.evaluate_vertex_move(i, edge * delta);
            assert!(p.valid);
            let expected = a * h * expected_factor * delta;
            assert!(
                (p.delta.work - expected).abs() < 1e-15,
                "vertex {i}: {} vs {expected}",
                p.delta.work
            );
        }
    }
}

/// A regular octahedron of edge 1.2 standing on its bottom vertex
/// (`z_ad = −R`, `R = 1.2/√2`): the vertex normals are radial, so for flow
/// `+x` the tangent is `x̂` on the four vertices off the x axis and 0 on
/// the two on it. Hand-computed: total force `a (R + R + 2R + 0) x̂ =
/// 4 a R x̂`, largest node force `2 a R` (top).
fn octahedron() -> (Mesh, f64) {
    let r = 1.2 / 2f64.sqrt();
    let pos = [
        vec3(r, 0.0, 0.0),
        vec3(-r, 0.0, 0.0),
        vec3(0.0, r, 0.0),
        vec3(0.0, -r, 0.0),
        vec3(0.0, 0.0, r),
        vec3(0.0, 0.0, -r),
    ];
    let tris = [
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (Mesh::from_triangles(&pos, &tris).unwrap(), r)
}

#[test]
fn octahedron_forces_by_hand() {
    let (m, r) = octahedron();
    let a = 0.01;
    let s = Shear::new(a, 0.0, vec3(1.0, 0.0, 0.0), -r).unwrap();
    assert!((s.total_force(&m) - vec3(4.0 * a * r, 0.0, 0.0)).norm() < 1e-15);
    assert!((s.max_force(&m) - 2.0 * a * r).abs() < 1e-15);
    let mut sum = Vec3::zeros();
    for i in 0..6 {
        sum += s.force_on(&m, i);
    }
    assert!((sum - s.total_force(&m)).norm() < 1e-15);
}

/// Shear work of a rigid translation of the octahedron by `δ`: pricing each
/// vertex's move into the rigidly translated state (every other vertex
/// already translated, so the post-move geometry is the translated
/// octahedron) gives exactly `−F_total · δ`: `−4 a R δ` along the flow, 0
/// across it and vertically. Translating vertex by vertex through the
/// engine, in index order, gives the same up to O(δ²).
#[test]
fn rigid_translation_of_the_octahedron() {
    let (m, r) = octahedron();
    let a = 0.01;
    let term = Shear::new(a, 0.0, vec3(1.0, 0.0, 0.0), -r).unwrap();
    for (delta, expected) in [
        (vec3(0.05, 0.0, 0.0), -4.0 * a * r * 0.05),
        (vec3(-0.05, 0.0, 0.0), 4.0 * a * r * 0.05),
        (vec3(0.0, 0.05, 0.0), 0.0),
        (vec3(0.0, 0.0, 0.05), 0.0),
    ] {
        let mut translated = m.clone();
        translated.translate(&delta);
        let mut w = 0.0;
        for i in 0..6 {
            let mut pos = translated.positions().to_vec();
            pos[i] -= delta;
            let mut before = translated.clone();
            before.set_positions_unchecked(&pos);
            let e = Engine::new(before, term, EngineConfig::default()).unwrap();
            let p = e.evaluate_vertex_move(i, delta);
            assert!(p.valid);
            w += p.delta.work;
        }
        assert!((w - expected).abs() < 1e-15, "δ = {delta:?}: {w} vs {expected}");
        // vertex by vertex from the untranslated state, each move priced
        // then applied
        let mut e = Engine::new(m.clone(), term, EngineConfig::default()).unwrap();
        let mut w_seq = 0.0;
        for i in 0..6 {
            let p = e.evaluate_vertex_move(i, delta);
            assert!(p.valid);
            w_seq += p.delta.work;
            let mut pos = e.mesh().positions().to_vec();
            pos[i] += delta;
            e.set_positions(&pos).unwrap();
        }
        assert!(
            (w_seq - expected).abs() <= 0.1 * 4.0 * a * r * 0.05,
            "sequential {w_seq} vs {expected}"
        );
    }
}

#[test]
fn parameters_are_validated() {
    let x = vec3(1.0, 0.0, 0.0);
    assert!(Shear::new(-0.01, 0.0, x, 0.0).is_err());
    assert!(Shear::new(0.01, -1.0, x, 0.0).is_err());
    assert!(Shear::new(f64::NAN, 0.0, x, 0.0).is_err());
    assert!(Shear::new(0.01, 0.0, x, f64::INFINITY).is_err());
    assert!(Shear::new(0.01, 0.0, vec3(0.0, 0.0, 1.0), 0.0).is_err());
    assert!(Shear::new(0.01, 0.0, vec3(0.0, 0.0, 0.0), 0.0).is_err());
    let mut s = Shear::new(0.01, 0.0, vec3(3.0, 4.0, 7.0), 0.0).unwrap();
    assert!((s.direction() - vec3(0.6, 0.8, 0.0)).norm() < 1e-15);
    s.set_direction(vec3(0.0, -2.0, 0.0)).unwrap();
    assert_eq!(s.direction(), vec3(0.0, -1.0, 0.0));
    assert!(s.set_direction(vec3(0.0, 0.0, 1.0)).is_err());
    assert!(s.total(&builder::dipyramid(2).unwrap()).is_none());
}
