//! Numerical stability on stiff and extreme cases (report in
//! `docs/STABILITY.md`).
//!
//! Every case of the matrix in `common_stability` (stiff κ, c0, w, E_ad,
//! F, shear and their combination; extreme step sizes, bond windows,
//! protein coverage, mesh sizes from N = 7 to N = 98 002, no wall, a
//! flattened vesicle; κ = 0 and no terms at all) runs for a bounded number
//! of sweeps. Every 50 sweeps and at the end it checks all kernel
//! invariants (`Engine::check_invariants`), finite energies and
//! observables, positive vertex areas and volume, the protein count, and
//! the running sum of accepted conservative deltas against the recomputed
//! totals (relative tolerance `DRIFT_TOL` = 1e-9 of the energy scale).
//! Cases that are expected to stay embedded also must not self-intersect.
//!
//! Besides the matrix: invalid parameters (negative, NaN, infinite, the
//! `√3` bound) give an error naming the parameter; a start with a pair at
//! exactly the minimal distance is rejected (self-avoidance is exclusive,
//! MODEL §3.2); triangles at the corners of the bond window have finite,
//! positive geometry; Metropolis survives huge and non-finite prices.
//!
//! `cargo test -p minicell --test stability` takes about 1.5 minutes on two
//! cores. The long matrix (each case for `long_sweeps`, printing the table)
//! is `cargo test -p minicell --release --test stability -- --ignored
//! --nocapture matrix_long`, or the example
//! `cargo run --release --example stability_report`.
//!
//! Tests marked `#[ignore = "known model limitation: …"]` document what the
//! model allows at κ ≈ 0 (the surface can fold through itself, MODEL §3.2 has
//! no fold test); they fail by design — see docs/STABILITY.md.

mod common_stability;

use common_stability::*;
use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::geometry::TriGeom;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{
    builder, vec3, Constraints, Delta, EnergyTerm, Engine, EngineConfig, EngineError, FnTerm, GeometryLevel,
    InvariantError, MoveParams,
};

const CHECK_EVERY: u64 = 50;
const SEED: u64 = 7;

/// Cases in which the surface is known to fold through itself (no bending
/// or a very soft one): their kernel invariants are checked here, their
/// embedding by the `#[ignore]`d bug tests below.
const FOLDING: &[&str] = &[
    "pure_constraints",
    "kappa_0_with_proteins",
    "step_0_38_pure_constraints",
    "step_0_38_pure_constraints_no_flips",
    "pure_constraints_no_flips",
    "flattened_by_adhesion",
    "c0_3_kappa_1000_all_proteins",
];

fn ci(name: &str) -> Report {
    let c = case(name);
    let r = run_case(&c, c.sweeps, CHECK_EVERY.min(c.sweeps), SEED);
    r.assert_stable();
    if !FOLDING.contains(&name) {
        r.assert_embedded();
    }
    r
}

macro_rules! matrix_tests {
    ($($name:ident),* $(,)?) => {
        /// Every case with a CI test.
        const TESTED: &[&str] = &[$(stringify!($name)),*];
        $(
            #[test]
            fn $name() {
                ci(stringify!($name));
            }
        )*
    };
}

matrix_tests!(
    paper_polar,
    pure_constraints,
    kappa_0_with_proteins,
    kappa_5,
    kappa_100,
    kappa_500,
    kappa_1000,
    c0_2,
    c0_3,
    w_5,
    w_10,
    e_ad_10,
    e_ad_20,
    f_10,
    f_20,
    shear_0_05,
    shear_0_2,
    strongest_all,
    strongest_soft_driven,
    c0_3_kappa_1000_all_proteins,
    f_20_all_proteins,
    step_1e_6,
    step_0_38,
    step_0_38_pure_constraints,
    step_0_38_pure_constraints_no_flips,
    pure_constraints_no_flips,
    bond_window_1_01_to_1_05,
    bond_window_1_0001_to_1_001,
    max_bond_1_73,
    all_proteins,
    one_protein,
    nshell_1,
    nshell_2,
    nshell_3,
    nshell_140,
    no_wall,
    flattened_by_adhesion,
);

#[test]
fn every_matrix_case_has_a_test() {
    for c in matrix() {
        assert!(TESTED.contains(&c.name), "case {} has no CI test", c.name);
    }
    assert_eq!(TESTED.len(), matrix().len());
}

#[test]
#[ignore = "long matrix: every case for long_sweeps (several minutes in release); run with --release --ignored --nocapture"]
fn matrix_long() {
    let mut reports = Vec::new();
    for c in matrix() {
        let r = run_case(&c, c.long_sweeps, (c.long_sweeps / 50).max(1), SEED);
        println!("{}", r.summary());
        reports.push(r);
    }
    println!("{}", markdown_table(&reports));
    for r in &reports {
        r.assert_stable();
    }
}

// ---------------------------------------------------------------------------
// specific expectations of some cases
// ---------------------------------------------------------------------------

#[test]
fn tiny_step_accepts_almost_everything_and_changes_almost_nothing() {
    let r = ci("step_1e_6");
    assert!(r.stats.vertex.acceptance() > 0.99, "{}", r.summary());
    assert!((r.shape.area - r.shape0.area).abs() < 1e-2);
}

#[test]
fn narrow_bond_window_freezes_topology_but_stays_valid() {
    let r = ci("bond_window_1_0001_to_1_001");
    // In a flat rhombus of side ≈ 1 the new diagonal is ≈ √3: no flip is possible.
    assert_eq!(r.stats.flip.accepted, 0);
    let (lo, hi) = r.shape.bond_range;
    assert!(lo >= 1.0 && hi <= 1.001, "bonds [{lo}, {hi}]");
}

#[test]
fn vesicle_starts_touching_the_wall_and_never_goes_below() {
    let c = case("paper_polar");
    let (e, _) = build(&c, SEED).unwrap();
    let wall = e.config().constraints.wall.unwrap();
    assert_eq!(e.mesh().min_z(), wall, "the bottom apex sits exactly on the wall");
    let r = ci("paper_polar");
    assert!(r.shape.min_z_gap >= 0.0, "{}", r.summary());
}

#[test]
fn vertex_just_below_the_wall_is_rejected_with_a_clear_error() {
    let n = 3;
    let mesh = builder::dipyramid(n).unwrap();
    let z = mesh.min_z();
    let config = EngineConfig {
        constraints: Constraints {
            wall: Some(z + 1e-12),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    let err = Engine::new(mesh, (), config).err().expect("must be rejected");
    assert!(
        matches!(err, EngineError::Invariant(InvariantError::BelowWall { .. })),
        "{err}"
    );
    assert!(err.to_string().contains("below the wall"), "{err}");
}

#[test]
fn all_proteins_via_random_placement_terminates() {
    // The redraw-until-free placement of MODEL §2.2 must also fill the mesh.
    for n in [1usize, 17, 60] {
        let mut mesh = builder::dipyramid(n).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let nv = mesh.n_vertices();
        mesh.place_random_proteins(nv, 1.0, &mut rng).unwrap();
        assert_eq!(mesh.n_proteins(), nv);
        let err = mesh.place_random_proteins(1, 1.0, &mut rng).unwrap_err();
        assert!(err.to_string().contains("proteins requested"), "{err}");
    }
}

// ---------------------------------------------------------------------------
// self-avoidance at exactly the minimal distance (MODEL §3.2: d ≤ 1 rejected)
// ---------------------------------------------------------------------------

#[test]
fn bonded_pair_at_exactly_the_minimal_distance_is_rejected() {
    // Equator bonds of length exactly 1: inside the bond window [1, 1.7]
    // (inclusive) but excluded by self-avoidance (d ≤ 1 is an overlap).
    let mesh = octahedron(0.5, 1.0);
    let (lo, _) = mesh.bond_length_range();
    assert_eq!(lo, 1.0);
    let err = Engine::new(mesh, (), EngineConfig::default())
        .err()
        .expect("must be rejected");
    assert!(
        matches!(err, EngineError::Invariant(InvariantError::Overlap { .. })),
        "{err}"
    );
    assert!(err.to_string().contains("minimal distance"), "{err}");
}

#[test]
fn unbonded_pair_at_exactly_the_minimal_distance_is_rejected() {
    // apexes at ±0.5: unbonded, exactly 1 apart
    let mesh = octahedron(0.75, 0.5);
    let err = Engine::new(mesh, (), EngineConfig::default())
        .err()
        .expect("must be rejected");
    match err {
        EngineError::Invariant(InvariantError::Overlap { a, b, distance }) => {
            assert_eq!((a.min(b), a.max(b)), (0, 1));
            assert_eq!(distance, 1.0);
        }
        other => panic!("expected an overlap, got {other}"),
    }
}

#[test]
fn pair_just_above_the_minimal_distance_is_accepted_and_runs() {
    // equator bonds 1 + 2^-19: valid; the 6-vertex mesh runs with bending.
    let mesh = octahedron(0.5 + 2f64.powi(-20), 1.0);
    let terms = (Some(Bending::new(20.0).unwrap()), None::<Binding>);
    let mut e = Engine::new(mesh, terms, EngineConfig::default()).expect("valid start");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let w0 = e.terms().0.unwrap().total(e.mesh()).unwrap();
    e.run(5_000, &mut rng);
    e.check_invariants().unwrap();
    let mut m = e.mesh().clone();
    m.refresh_geometry();
    let w1 = e.terms().0.unwrap().total(&m).unwrap();
    assert!(w1.is_finite());
    assert!((e.energy_sum() - (w1 - w0)).abs() <= DRIFT_TOL * w0.abs().max(w1.abs()));
    assert!(e.stats().vertex.accepted > 0);
    assert_eq!(self_intersections(e.mesh()), 0);
}

#[test]
fn set_positions_with_a_pair_at_the_minimal_distance_fails_and_changes_nothing() {
    let mut e = Engine::new(octahedron(0.5 + 2f64.powi(-20), 1.0), (), EngineConfig::default()).unwrap();
    let before = e.mesh().positions().to_vec();
    let touching = octahedron(0.5, 1.0).positions().to_vec();
    let err = e.set_positions(&touching).unwrap_err();
    assert!(
        matches!(err, InvariantError::Overlap { distance, .. } if distance == 1.0),
        "{err}"
    );
    assert_eq!(e.mesh().positions(), &before[..]);
    e.check_invariants().unwrap();
}

// ---------------------------------------------------------------------------
// geometry at the corners of the bond window
// ---------------------------------------------------------------------------

/// The triangle with side lengths `(a, b, c)` opposite corners (0, 1, 2),
/// with its cotangents.
fn triangle(a: f64, b: f64, c: f64) -> (TriGeom, [f64; 3]) {
    // corner 0 at the origin, corner 1 on x, corner 2 in the xy plane
    let x = (b * b + c * c - a * a) / (2.0 * c);
    let y = (b * b - x * x).max(0.0).sqrt();
    let p = [vec3(0.0, 0.0, 0.0), vec3(c, 0.0, 0.0), vec3(x, y, 0.0)];
    (
        TriGeom::new(&p[0], &p[1], &p[2]),
        TriGeom::cotangents(&p[0], &p[1], &p[2]),
    )
}

#[test]
fn triangles_allowed_by_the_window_have_finite_positive_geometry() {
    // Every side in [1, l_max] (pairs must be > 1 apart, bonds ≤ l_max):
    // the most obtuse triangle is (1, 1, l_max), angle 2 asin(l_max/2)
    // (116.4° for 1.7).
    // No such triangle is degenerate, and every corner's share of the mixed
    // vertex area is positive, so A_i > 0 and C_i = |h|/A_i stays finite.
    for lmax in [1.7, 1.73, 3f64.sqrt() - 1e-9] {
        let k = 40;
        let side = |i: usize| 1.0 + (lmax - 1.0) * i as f64 / k as f64;
        let (mut min_area, mut min_corner, mut max_cot) = (f64::INFINITY, f64::INFINITY, 0.0f64);
        for i in 0..=k {
            for j in 0..=k {
                for l in 0..=k {
                    let (g, cot) = triangle(side(i), side(j), side(l));
                    assert!(!g.is_degenerate());
                    assert!(g.normal.iter().all(|x| x.is_finite()));
                    min_area = min_area.min(g.area);
                    for (q, c) in cot.into_iter().enumerate() {
                        assert!(c.is_finite() && g.corner_area(q).is_finite());
                        assert!(g.corner_h(q).iter().all(|x| x.is_finite()));
                        min_corner = min_corner.min(g.corner_area(q));
                        max_cot = max_cot.max(c.abs());
                    }
                }
            }
        }
        println!(
            "l_max {lmax}: min triangle area {min_area:.4}, min corner area {min_corner:.4}, max |cot| {max_cot:.3}"
        );
        // the smallest is the equilateral unit triangle (√3/4 = 0.433) or,
        // for l_max → √3, the obtuse (1, 1, l_max) one
        let obtuse = 0.5 * lmax * (1.0 - lmax * lmax / 4.0).sqrt();
        let expected = obtuse.min(3f64.sqrt() / 4.0);
        assert!((min_area - expected).abs() < 1e-9, "{min_area} vs {expected}");
        assert!(min_corner > 0.0, "a corner area is {min_corner}");
        assert!(max_cot < 2.0);
    }
}

#[test]
fn degenerate_triangles_are_flagged_and_such_meshes_rejected() {
    let (g, _) = triangle(2.0, 1.0, 1.0);
    assert!(g.is_degenerate());
    // a mesh with a collapsed vertex pair cannot start
    let mut mesh = builder::dipyramid(3).unwrap();
    let mut pos = mesh.positions().to_vec();
    pos[0] = pos[1];
    mesh.set_positions_unchecked(&pos);
    let err = Engine::new(mesh, (), EngineConfig::default())
        .err()
        .expect("must be rejected");
    assert!(matches!(err, EngineError::Invariant(_)), "{err}");
}

#[test]
fn self_intersection_detector_sees_a_vertex_pushed_through_the_mesh() {
    let mut mesh = builder::dipyramid(3).unwrap();
    assert_eq!(self_intersections(&mesh), 0);
    let mut pos = mesh.positions().to_vec();
    // the top apex below the bottom apex, off the symmetry planes (so that
    // its bonds cross faces, not edges)
    pos[0] = vec3(0.13, 0.07, -pos[0].z - 0.3);
    mesh.set_positions_unchecked(&pos);
    assert!(self_intersections(&mesh) > 0);
}

// ---------------------------------------------------------------------------
// Metropolis with huge and non-finite prices
// ---------------------------------------------------------------------------

#[test]
fn metropolis_survives_huge_and_non_finite_prices() {
    for (price, expect_all, expect_none) in [
        (1e6, false, true),
        (1e300, false, true),
        (f64::MAX, false, true),
        (-1e6, true, false),
        (-1e300, true, false),
        (f64::INFINITY, false, true),
        (f64::NEG_INFINITY, false, true),
        (f64::NAN, false, true),
    ] {
        let mesh = builder::dipyramid(3).unwrap();
        let term = FnTerm::new(GeometryLevel::None, move |_, _| Delta::work(price));
        let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        e.run(1, &mut rng);
        let v = e.stats().vertex;
        let valid = v.attempted - v.invalid;
        if expect_all {
            assert_eq!(v.accepted, valid, "price {price}");
        }
        if expect_none {
            assert_eq!(v.accepted, 0, "price {price}");
        }
        if !price.is_finite() {
            assert_eq!(v.forbidden, valid, "price {price} must be forbidden");
        }
        e.check_invariants().unwrap();
        assert!(e.energy_sum().is_finite());
        assert!(e.work_sum().is_finite() || price.is_finite(), "price {price}");
        assert!(!e.work_sum().is_nan(), "price {price}");
    }
}

// ---------------------------------------------------------------------------
// invalid parameters: an error naming the parameter, never a panic
// ---------------------------------------------------------------------------

fn expect_param_error<T: std::fmt::Debug, E: std::fmt::Display>(what: &str, r: Result<T, E>, name: &str) {
    match r {
        Ok(v) => panic!("{what}: accepted ({v:?}), expected an error naming {name}"),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains(name), "{what}: message {msg:?} does not name {name}");
        }
    }
}

fn engine_with(moves: MoveParams, constraints: Constraints) -> Result<(), EngineError> {
    let mesh = builder::dipyramid(3).unwrap();
    let config = EngineConfig {
        moves,
        constraints,
        ..EngineConfig::default()
    };
    Engine::new(mesh, (), config).map(|_| ())
}

#[test]
fn invalid_term_parameters_name_the_parameter() {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    for k in [-1.0, -1e-300, nan, inf, -inf] {
        expect_param_error("kappa", Bending::new(k), "bending_rigidity");
    }
    for w in [nan, inf, -inf] {
        expect_param_error("w", Binding::new(w), "binding_energy");
    }
    for f in [-1.0, nan, inf] {
        expect_param_error("F", ActiveForce::new(f), "active_force");
    }
    for e in [-1.0, nan, inf] {
        expect_param_error("E_ad", Adhesion::new(e, 0.0, 1.0), "adhesion_strength");
    }
    expect_param_error("z_ad", Adhesion::new(1.0, nan, 1.0), "z_ad");
    for c in [0.0, -1.0, nan, inf] {
        expect_param_error("cutoff", Adhesion::new(1.0, 0.0, c), "adhesion_cutoff");
    }
    let x = vec3(1.0, 0.0, 0.0);
    for a in [-0.01, nan, inf] {
        expect_param_error("a", Shear::new(a, 0.0, x, 0.0), "shear_rate");
    }
    for b in [-0.01, nan, inf] {
        expect_param_error("b", Shear::new(0.01, b, x, 0.0), "shear_offset");
    }
    expect_param_error("z_ad", Shear::new(0.01, 0.0, x, nan), "z_ad");
    for d in [
        vec3(0.0, 0.0, 1.0),
        vec3(nan, 0.0, 0.0),
        vec3(inf, 1.0, 0.0),
        vec3(0.0, 0.0, 0.0),
    ] {
        expect_param_error("direction", Shear::new(0.01, 0.0, d, 0.0), "shear_direction");
    }
    // the edge values that are allowed
    assert!(Bending::new(0.0).is_ok() && ActiveForce::new(0.0).is_ok() && Binding::new(-5.0).is_ok());
}

#[test]
fn invalid_engine_parameters_name_the_parameter() {
    let nan = f64::NAN;
    let m = MoveParams::default();
    let c = Constraints::default();
    for s in [0.0, -0.1, -0.0, nan, f64::INFINITY] {
        expect_param_error("step", engine_with(MoveParams { step_size: s, ..m }, c), "step_size");
    }
    for f in [-1.0, nan, 1e4] {
        expect_param_error(
            "flips",
            engine_with(
                MoveParams {
                    flips_per_vertex: f,
                    ..m
                },
                c,
            ),
            "flips_per_vertex",
        );
        expect_param_error(
            "exchanges",
            engine_with(
                MoveParams {
                    exchanges_per_vertex: f,
                    ..m
                },
                c,
            ),
            "exchanges_per_vertex",
        );
    }
    for dmax in [3f64.sqrt(), 1.8, 2.0, nan, f64::INFINITY, 0.9] {
        expect_param_error(
            "max_bond",
            engine_with(m, Constraints { max_bond: dmax, ..c }),
            "max_bond",
        );
    }
    for lmin in [0.0, -1.0, nan] {
        expect_param_error(
            "min_bond",
            engine_with(m, Constraints { min_bond: lmin, ..c }),
            "min_bond",
        );
    }
    for d in [0.0, nan, f64::INFINITY] {
        expect_param_error(
            "min_distance",
            engine_with(m, Constraints { min_distance: d, ..c }),
            "min_distance",
        );
    }
    for w in [nan, f64::INFINITY] {
        expect_param_error("wall", engine_with(m, Constraints { wall: Some(w), ..c }), "wall");
    }
    // the largest window below √3 is fine with a step below its tunnelling
    // bound 2·sqrt(1 − 1.732²/3) = 0.015 …
    let small = MoveParams { step_size: 0.01, ..m };
    assert!(engine_with(small, Constraints { max_bond: 1.732, ..c }).is_ok());
    // … and refused, naming the step, with the paper's step
    expect_param_error(
        "step vs window",
        engine_with(m, Constraints { max_bond: 1.732, ..c }),
        "step_size",
    );
    // set_moves validates too and leaves the engine untouched
    let mut e = Engine::new(builder::dipyramid(3).unwrap(), (), EngineConfig::default()).unwrap();
    expect_param_error(
        "set_moves",
        e.set_moves(MoveParams { step_size: nan, ..m }),
        "step_size",
    );
    assert_eq!(e.config().moves.step_size, 0.15);
    expect_param_error("set_wall", e.set_wall(Some(nan)), "wall");
}

#[test]
fn non_finite_positions_are_rejected() {
    let mut e = Engine::new(builder::dipyramid(3).unwrap(), (), EngineConfig::default()).unwrap();
    let mut pos = e.mesh().positions().to_vec();
    pos[5].x = f64::NAN;
    let err = e.set_positions(&pos).unwrap_err();
    assert!(err.to_string().contains("NaN"), "{err}");
    e.check_invariants().unwrap();
}

#[test]
fn non_finite_spontaneous_curvature_is_rejected() {
    for c0 in [f64::NAN, f64::INFINITY] {
        let mut mesh = builder::dipyramid(3).unwrap();
        mesh.set_protein(4, Some(c0));
        let r = Engine::new(mesh, Bending::new(20.0).unwrap(), EngineConfig::default());
        expect_param_error("c0 via set_protein", r.map(|_| ()), "curvature");
        let mut mesh = builder::dipyramid(3).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let r = mesh.place_random_proteins(3, c0, &mut rng);
        expect_param_error("c0 via place_random_proteins", r, "curvature");
    }
}

// ---------------------------------------------------------------------------
// defects found by the matrix
// ---------------------------------------------------------------------------

#[test]
#[ignore = "known model limitation: without bending the surface folds through itself (local folds over long bonds, \
            by vertex moves and by flips); the kernel has no fold test, MODEL §3.2 covers only a \
            vertex passing through a face"]
fn surface_stays_embedded_without_bending() {
    for name in ["pure_constraints", "pure_constraints_no_flips", "kappa_0_with_proteins"] {
        let c = case(name);
        run_case(&c, 1_000, CHECK_EVERY, SEED).assert_embedded();
    }
}

#[test]
#[ignore = "known model limitation: with very soft bending or a huge c0 the surface can fold through itself (see \
            surface_stays_embedded_without_bending)"]
fn surface_stays_embedded_in_soft_and_extreme_curvature_cases() {
    for name in ["flattened_by_adhesion", "c0_3_kappa_1000_all_proteins"] {
        let c = case(name);
        run_case(&c, c.sweeps, CHECK_EVERY, SEED).assert_embedded();
    }
}

#[test]
fn step_size_that_allows_tunnelling_is_rejected() {
    let lmax: f64 = 1.7;
    let bound = 2.0 * (1.0 - lmax * lmax / 3.0).sqrt();
    // the geometry: a face of side l_max, a vertex h above its circumcentre
    let r = lmax / 3f64.sqrt();
    let h = 0.5 * bound + 1e-3;
    assert!((r * r + h * h).sqrt() > 1.0, "both end points are valid");
    // so the engine should refuse s = 2h (> bound)
    expect_param_error(
        "step 0.5",
        engine_with(
            MoveParams {
                step_size: 0.5,
                ..MoveParams::default()
            },
            Constraints::default(),
        ),
        "step_size",
    );
}

/// A closed 7-vertex surface: a flat bottom face (a, b, c) of side 1.69 in
/// z = 0, a triangular antiprism band up to (n1, n2, n3) at z = 0.5, and a
/// dimple vertex v (index 6) hanging 0.23 above the bottom face's
/// circumcentre — 1.0025 from a, b and c, so every constraint holds.
fn dimple_over_face() -> minicell::Mesh {
    let r = 1.69 / 3f64.sqrt();
    let at = |deg: f64, rad: f64, z: f64| {
        let t = deg.to_radians();
        vec3(rad * t.cos(), rad * t.sin(), z)
    };
    let pos = [
        at(90.0, r, 0.0),    // 0 a
        at(210.0, r, 0.0),   // 1 b
        at(330.0, r, 0.0),   // 2 c
        at(30.0, 0.98, 0.5), // 3 n1
        at(150.0, 0.98, 0.5),
        at(270.0, 0.98, 0.5),
        vec3(0.0, 0.0, 0.23), // 6 v
    ];
    let (a, b, c, n1, n2, n3, v) = (0, 1, 2, 3, 4, 5, 6);
    let tris = [
        [a, c, b],
        [v, n1, n2],
        [v, n2, n3],
        [v, n3, n1],
        [n1, a, n2],
        [a, b, n2],
        [n2, b, n3],
        [b, c, n3],
        [n3, c, n1],
        [c, a, n1],
    ];
    minicell::Mesh::from_triangles(&pos, &tris).expect("dimple mesh")
}

/// The validator's step bound keeps every jump the proposal can draw
/// shorter than the shortest jump that crosses the dimple's face
/// (`2·sqrt(d_min² − R²)` = 0.438, `R` the face's circumradius), and a jump
/// that is long enough does pierce it — so both halves of the check can fail.
#[test]
fn no_single_trial_can_move_a_vertex_through_a_face() {
    let config = |s: f64| EngineConfig {
        moves: MoveParams {
            step_size: s,
            ..MoveParams::default()
        },
        ..EngineConfig::default()
    };
    let admits = |s: f64| Engine::new(dimple_over_face(), (), config(s)).is_ok();
    // the largest admitted step, by bisection
    let (mut lo, mut hi) = (0.15, 2.0);
    assert!(admits(lo), "the paper's step is refused");
    assert!(!admits(hi), "a step of {hi} is admitted");
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if admits(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = 1.69 / 3f64.sqrt();
    let crossing = 2.0 * (1.0 - r * r).sqrt();
    println!("largest admitted step {lo:.4}, shortest face-crossing jump {crossing:.4}");
    assert!(
        lo < crossing,
        "the validator admits steps up to {lo}, long enough to cross a face ({crossing})"
    );
    let mut e = Engine::new(dimple_over_face(), (), config(lo)).unwrap();
    // every straight-down jump below the admitted step is refused or leaves the surface whole
    for k in 1..=100 {
        let mut t = e.clone();
        let dz = -lo * (k as f64 / 100.0) * (1.0 - 1e-9);
        if t.apply_vertex_move(6, vec3(0.0, 0.0, dz)) {
            assert_eq!(self_intersections(t.mesh()), 0, "jump of {dz} pierced the face");
        }
    }
    // the detector itself: a jump of 0.46 (> the bound) is valid and pierces
    assert!(e.apply_vertex_move(6, vec3(0.0, 0.0, -0.46)));
    e.check_invariants().unwrap();
    assert!(
        self_intersections(e.mesh()) > 0,
        "the piercing detector misses a crossing"
    );
}

#[test]
fn dimple_mesh_is_a_valid_start_and_the_short_way_down_is_blocked() {
    // Control for the test above: the start satisfies every constraint, and
    // small steps towards the face are invalid (v would come within 1 of
    // a, b, c), so only a jump ≥ 2·sqrt(1 − R²) can cross it.
    let e = Engine::new(dimple_over_face(), (), EngineConfig::default()).expect("valid start");
    for dz in [-0.02, -0.1, -0.2, -0.3, -0.4] {
        assert!(!e.evaluate_vertex_move(6, vec3(0.0, 0.0, dz)).valid, "dz {dz}");
    }
    assert!(e.evaluate_vertex_move(6, vec3(0.0, 0.0, -0.46)).valid);
    assert!(e.evaluate_vertex_move(6, vec3(0.0, 0.0, 0.05)).valid);
}
