//! Analytic checks of the bending term (MODEL.md §10.2).

use minicell_testkit as common;

use common::*;
use core::f64::consts::PI;
use minicell_bending::Bending;
use minicell_core::{builder, vec3, Delta, EnergyTerm, Mesh, PatchVertex, VertexGeom, VertexMove};

fn kappa20() -> Bending {
    Bending::new(20.0).unwrap()
}

fn all_proteins(mut m: Mesh, c: f64) -> Mesh {
    for i in 0..m.n_vertices() {
        m.set_protein(i, Some(c));
    }
    m
}

#[test]
fn dipyramid_17_reference_energies() {
    let m = builder::dipyramid(17).unwrap();
    let w0 = kappa20().total(&m).unwrap();
    assert!((w0 - 3576.999).abs() < 1e-3, "c ≡ 0: {w0}");
    let w1 = kappa20().total(&all_proteins(m, 1.0)).unwrap();
    assert!((w1 - 15533.23).abs() < 1e-2, "c ≡ 1: {w1}");
}

#[test]
fn icosphere_12_energy() {
    let m = builder::icosphere(12, 10.0).unwrap();
    assert_eq!(m.n_vertices(), 1442);
    let w = kappa20().total(&m).unwrap();
    assert!((w - 501.58).abs() < 1e-2, "{w}");
    assert!((w / (8.0 * PI * 20.0) - 0.9979).abs() < 1e-4);
}

#[test]
fn projected_dipyramid_energy_is_independent_of_radius() {
    let d = builder::dipyramid(17).unwrap();
    let w12 = kappa20().total(&builder::project_to_sphere(&d, 12.0)).unwrap();
    assert!((w12 - 501.33).abs() < 1e-2, "{w12}");
    for r in [0.5, 3.0, 12.0, 100.0, 1e4] {
        let w = kappa20().total(&builder::project_to_sphere(&d, r)).unwrap();
        assert!((w - w12).abs() <= 1e-10 * w12, "R = {r}: {w} vs {w12}");
    }
}

#[test]
fn projected_dipyramid_with_unit_spontaneous_curvature() {
    let r = 12.0;
    let m = all_proteins(builder::project_to_sphere(&builder::dipyramid(17).unwrap(), r), 1.0);
    let w = kappa20().total(&m).unwrap();
    assert!((w - 12533.0).abs() < 0.1, "{w}");
    let continuum = 20.0 / 2.0 * (2.0 / r - 1.0f64).powi(2) * 4.0 * PI * r * r;
    assert!((continuum - 12566.4).abs() < 0.05);
    assert!(
        ((w - continuum) / continuum).abs() < 3e-3,
        "{w} vs continuum {continuum}"
    );
}

/// `|W_b − 8πκ|` shrinks monotonically as the icosphere is refined; the
/// table is printed (and recorded in the crate docs).
#[test]
fn icosphere_energy_converges_to_8_pi_kappa() {
    let exact = 8.0 * PI * 20.0;
    let mut last = f64::INFINITY;
    println!("{:>4} {:>6} {:>12} {:>12}", "f", "N", "W_b", "rel. error");
    for f in [1usize, 2, 3, 4, 6, 8, 12, 16, 24, 32] {
        let m = builder::icosphere(f, 10.0).unwrap();
        let w = kappa20().total(&m).unwrap();
        let err = (w - exact).abs();
        println!("{f:>4} {:>6} {w:>12.4} {:>12.3e}", m.n_vertices(), (w - exact) / exact);
        assert!(err < last, "f = {f}: error {err} did not shrink (previous {last})");
        last = err;
    }
    assert!(last / exact < 1e-3);
}

/// The discretisation error decays like `1/N` (second order in the edge
/// length): `N · |W_b − 8πκ| / 8πκ` stays near 3.1 from f = 4 to f = 32.
#[test]
fn icosphere_error_is_first_order_in_one_over_n() {
    let exact = 8.0 * PI * 20.0;
    for f in [4usize, 8, 16, 32] {
        let m = builder::icosphere(f, 1.0).unwrap();
        let rel = (exact - kappa20().total(&m).unwrap()) / exact;
        let scaled = rel * m.n_vertices() as f64;
        assert!((2.8..3.3).contains(&scaled), "f = {f}: N · rel. error = {scaled}");
    }
}

/// On a sphere of radius R every vertex has `C_i ≈ 2/R > 0` (the sign
/// convention: positive on convex regions), and `A_i` sums to the area.
#[test]
fn sphere_curvature_is_two_over_r_and_positive() {
    for (f, r) in [(6usize, 3.0), (12, 10.0), (24, 50.0)] {
        let m = builder::icosphere(f, r).unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..m.n_vertices() {
            let g = m.vertex_geometry(i);
            assert!(g.curvature > 0.0, "f {f}: C_{i} = {} not positive", g.curvature);
            worst = worst.max((g.curvature * r / 2.0 - 1.0).abs());
            // outward normal
            assert!(g.normal.dot(&m.position(i)) > 0.99 * r);
        }
        assert!(worst < 0.02, "f {f}: worst |C R/2 − 1| = {worst}");
        let s: f64 = (0..m.n_vertices()).map(|i| m.vertex_geometry(i).area).sum();
        assert!((s - m.total_area()).abs() < 1e-9 * s);
    }
}

/// `W_b(λ r) = W_b(r)` for `c ≡ 0` (exactly, up to round-off) on irregular
/// meshes; with proteins (`c0 ≠ 0`) the energy is not scale invariant.
#[test]
fn scale_invariance_without_spontaneous_curvature() {
    for (nshell, relax, seed) in [(3usize, 0u64, 0u64), (4, 3, 1), (6, 4, 2), (17, 1, 3)] {
        let m = relaxed_dipyramid(nshell, relax, seed);
        let w = kappa20().total(&m).unwrap();
        for lambda in [0.1, 0.5, 2.0, 7.3, 100.0] {
            let mut s = m.clone();
            let pos: Vec<_> = m.positions().iter().map(|p| p * lambda).collect();
            s.set_positions_unchecked(&pos);
            let ws = kappa20().total(&s).unwrap();
            assert!((ws - w).abs() <= 1e-11 * w, "nshell {nshell} λ {lambda}: {ws} vs {w}");
        }
        let p = with_proteins(m, 10, 1.0, seed);
        let mut s = p.clone();
        let pos: Vec<_> = p.positions().iter().map(|q| q * 2.0).collect();
        s.set_positions_unchecked(&pos);
        let (a, b) = (kappa20().total(&p).unwrap(), kappa20().total(&s).unwrap());
        assert!((a - b).abs() > 1e-3, "with c0 = 1 the energy must depend on scale");
    }
}

/// `W_b` is invariant under rotations and translations (with proteins).
#[test]
fn rigid_motion_invariance() {
    for (nshell, relax, seed) in [(3usize, 2u64, 5u64), (5, 4, 6), (17, 1, 7)] {
        let m = with_proteins(relaxed_dipyramid(nshell, relax, seed), 30, 1.5, seed);
        let w = kappa20().total(&m).unwrap();
        for (k, t) in [vec3(0.0, 0.0, 0.0), vec3(3.0, -2.0, 1.0), vec3(1e3, 1e3, -1e3)]
            .iter()
            .enumerate()
        {
            let r = rotation(0.3 + k as f64, 1.1 * k as f64, -0.7);
            let w2 = kappa20().total(&rigid_motion(&m, r, *t)).unwrap();
            assert!((w2 - w).abs() <= 1e-9 * w, "nshell {nshell}, motion {k}: {w2} vs {w}");
        }
    }
}

/// Only the vertex energies change, linearly in κ: `W_b(κ) = κ W_b(1)`.
#[test]
fn energy_is_linear_in_kappa() {
    let m = with_proteins(relaxed_dipyramid(5, 2, 9), 40, 1.0, 9);
    let w1 = Bending::new(1.0).unwrap().total(&m).unwrap();
    for k in [0.0, 0.5, 20.0, 1000.0] {
        let w = Bending::new(k).unwrap().total(&m).unwrap();
        assert!((w - k * w1).abs() <= 1e-12 * (k * w1).abs().max(1.0));
    }
}

/// A trial state whose curvature cannot be evaluated (`A_i ≤ 0`, or a
/// non-finite `C_i`) is forbidden, never priced as 0.
///
/// Inside the engine this cannot happen: with every distance in
/// `[l_min, l_max]`, `l_max < √3 l_min`, each triangle adds
/// `R² sin θ_i cos(θ_x − θ_y) / 2 > 0` to `A_i`. So the safety net is
/// exercised by handing the term a patch directly.
#[test]
fn unevaluable_curvature_is_forbidden() {
    let mesh = builder::dipyramid(3).unwrap();
    let good = *mesh.vertex_geometry(0);
    for bad in [
        VertexGeom { area: 0.0, ..good },
        VertexGeom { area: -0.3, ..good },
        VertexGeom {
            curvature: f64::NAN,
            ..good
        },
        VertexGeom {
            curvature: f64::INFINITY,
            ..good
        },
        VertexGeom { area: f64::NAN, ..good },
    ] {
        let patch = [
            PatchVertex {
                index: 0,
                old: good,
                new: good,
            },
            PatchVertex {
                index: 1,
                old: *mesh.vertex_geometry(1),
                new: bad,
            },
        ];
        let mv = VertexMove {
            vertex: 0,
            old_position: mesh.position(0),
            new_position: mesh.position(0),
            patch: &patch,
            noise: 0.5,
        };
        let d = kappa20().vertex_move(&mesh, &mv);
        assert_eq!(d, Delta::FORBIDDEN, "{bad:?}");
        // also when κ = 0: forbidden is a statement about the geometry
        assert_eq!(Bending::new(0.0).unwrap().vertex_move(&mesh, &mv), Delta::FORBIDDEN);
    }
}

/// Relaxed meshes full of obtuse triangles: every vertex area is positive
/// and every energy finite (no NaN/Inf anywhere).
#[test]
fn rough_meshes_have_positive_areas_and_finite_energies() {
    for seed in 0..8u64 {
        let m = with_proteins(relaxed_dipyramid(6, 20, seed), 60, 3.0, seed);
        let mut min_area = f64::INFINITY;
        for i in 0..m.n_vertices() {
            let g = m.vertex_geometry(i);
            min_area = min_area.min(g.area);
            assert!(g.area > 0.0 && g.curvature.is_finite());
        }
        assert!(Bending::new(1000.0).unwrap().total(&m).unwrap().is_finite());
        assert!(min_area > 0.0);
    }
}
