//! Analytic checks of the adhesion term (MODEL.md §5d, §10.3).

use minicell_testkit as common;

use common::*;
use minicell_adhesion::Adhesion;
use minicell_core::{builder, vec3, Constraints, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Outcome, Vec3};

fn with_positions(mesh: &Mesh, f: impl Fn(Vec3) -> Vec3) -> Mesh {
    let pos: Vec<Vec3> = mesh.positions().iter().map(|&p| f(p)).collect();
    let mut m = mesh.clone();
    m.set_positions_unchecked(&pos);
    m
}

/// The initial dipyramid touches the plane `z_ad = −n z0` with its bottom
/// apex; the apex and the 5 vertices of the lowest ring (`z0 = 0.631`
/// above) are adhered, the next ring (1.262) is not: `N_ad = 6`,
/// `W_ad = −6 E_ad`, for every nshell.
#[test]
fn initial_dipyramid_has_six_adhered_vertices() {
    for n in [1usize, 2, 3, 5, 10, 17, 20] {
        let m = builder::dipyramid(n).unwrap();
        let t = Adhesion::new(3.0, builder::dipyramid_bottom(n), 1.0).unwrap();
        assert_eq!(t.adhered_count(&m), 6, "nshell {n}");
        assert_eq!(t.total(&m), Some(-18.0));
        assert!(m.min_z() >= t.z_ad());
    }
}

/// A mesh pressed flat into the band (every `z` squeezed into
/// `[z_ad, z_ad + 0.99 δz]`) has every vertex adhered: `W_ad = −E_ad N`,
/// and the adhered area is the whole area. Per vertex, not per area: a
/// stretched mesh has the same energy.
#[test]
fn mesh_pressed_flat_on_the_wall() {
    for (n, strength, cutoff) in [(17usize, 3.0, 1.0), (6, 20.0, 0.25), (3, 0.5, 2.0)] {
        let m = builder::dipyramid(n).unwrap();
        let (z_lo, z_hi) = (m.min_z(), -m.min_z());
        let z_ad = -4.0;
        let flat = with_positions(&m, |p| {
            vec3(p.x, p.y, z_ad + 0.99 * cutoff * (p.z - z_lo) / (z_hi - z_lo))
        });
        let t = Adhesion::new(strength, z_ad, cutoff).unwrap();
        let nv = m.n_vertices();
        assert_eq!(t.adhered_count(&flat), nv);
        assert_eq!(t.total(&flat), Some(-strength * nv as f64));
        assert!((t.adhered_area(&flat) - flat.total_area()).abs() < 1e-9 * flat.total_area());
        let stretched = with_positions(&flat, |p| vec3(3.0 * p.x, 3.0 * p.y, p.z));
        assert_eq!(t.total(&stretched), Some(-strength * nv as f64));
        // lifted by δz: nothing adhered
        let lifted = with_positions(&flat, |p| p + vec3(0.0, 0.0, cutoff));
        assert_eq!(t.total(&lifted), Some(0.0));
    }
}

/// The band is `0 ≤ z − z_ad < δz`: the plane itself counts, the upper edge
/// does not; a vertex crossing the upper edge downward gains `−E_ad`, upward
/// `+E_ad`; below the plane is forbidden.
#[test]
fn band_edges_and_signs() {
    let t = Adhesion::new(2.0, 1.0, 1.0).unwrap();
    assert!(t.is_adhered(1.0));
    assert!(t.is_adhered(1.999_999));
    assert!(!t.is_adhered(2.0));
    assert!(!t.is_adhered(0.999_999));
    // the bottom apex of a dipyramid placed exactly on the upper edge
    let m = builder::dipyramid(4).unwrap();
    let bottom = m.n_vertices() - 1;
    let shift = 2.0 - m.position(bottom).z;
    let mut m = with_positions(&m, |p| p + vec3(0.0, 0.0, shift));
    let mut pos = m.positions().to_vec();
    pos[bottom].z = 2.0; // exactly (the shift may round)
    m.set_positions_unchecked(&pos);
    assert_eq!(m.position(bottom).z, 2.0);
    let e = Engine::new(m, t, EngineConfig::default()).unwrap();
    let down = e.evaluate_vertex_move(bottom, vec3(0.0, 0.0, -0.0625));
    assert!(down.valid);
    assert_eq!(down.delta, Delta::energy(-2.0));
    let up = e.evaluate_vertex_move(bottom, vec3(0.0, 0.0, 0.0625));
    assert_eq!(up.delta, Delta::ZERO);
    let sideways = e.evaluate_vertex_move(bottom, vec3(0.05, 0.0, 0.0));
    assert_eq!(sideways.delta, Delta::ZERO);
    // a vertex in the band leaving it upward costs +E_ad
    let m2 = with_positions(e.mesh(), |p| p - vec3(0.0, 0.0, 0.0625));
    let e2 = Engine::new(m2, t, EngineConfig::default()).unwrap();
    assert_eq!(
        e2.evaluate_vertex_move(bottom, vec3(0.0, 0.0, 0.0625)).delta,
        Delta::energy(2.0)
    );
    // below the plane: forbidden by the term when the engine has no wall …
    let m3 = with_positions(e.mesh(), |p| p - vec3(0.0, 0.0, 1.0));
    let mut e3 = Engine::new(m3, t, EngineConfig::default()).unwrap();
    assert_eq!(e3.mesh().position(bottom).z, 1.0);
    assert_eq!(
        e3.evaluate_vertex_move(bottom, vec3(0.0, 0.0, -0.01)).delta,
        Delta::FORBIDDEN
    );
    let mut rng = rng(0);
    assert_eq!(
        e3.try_vertex_move(bottom, vec3(0.0, 0.0, -0.01), &mut rng),
        Outcome::Forbidden
    );
    // … and invalid with the wall; z' = z_ad exactly is allowed
    let e4 = Engine::new(
        e3.mesh().clone(),
        t,
        EngineConfig {
            constraints: Constraints {
                wall: Some(1.0),
                ..Constraints::default()
            },
            ..EngineConfig::default()
        },
    )
    .unwrap();
    assert!(!e4.evaluate_vertex_move(bottom, vec3(0.0, 0.0, -0.01)).valid);
    let on = e4.evaluate_vertex_move(bottom, vec3(0.05, 0.0, 0.0));
    assert!(on.valid);
    assert_eq!(on.delta, Delta::ZERO);
}

/// `W_ad` is invariant under x–y translations and rotations about z, not
/// under vertical translations.
#[test]
fn invariant_under_horizontal_motions() {
    let m = relaxed_dipyramid(6, 3, 4);
    let t = Adhesion::new(3.0, m.min_z(), 1.0).unwrap();
    let w = t.total(&m).unwrap();
    assert!(w < 0.0);
    let r = rotation(0.9, 0.0, 0.0);
    assert_eq!(t.total(&rigid_motion(&m, r, vec3(12.5, -3.0, 0.0))).unwrap(), w);
    assert_ne!(
        t.total(&rigid_motion(&m, rotation(0.0, 0.0, 0.0), vec3(0.0, 0.0, 0.7)))
            .unwrap(),
        w
    );
}

#[test]
fn parameters_are_validated() {
    assert!(Adhesion::new(-1.0, 0.0, 1.0).is_err());
    assert!(Adhesion::new(f64::NAN, 0.0, 1.0).is_err());
    assert!(Adhesion::new(1.0, f64::INFINITY, 1.0).is_err());
    assert!(Adhesion::new(1.0, 0.0, 0.0).is_err());
    assert!(Adhesion::new(1.0, 0.0, -1.0).is_err());
    assert!(Adhesion::new(0.0, 0.0, 1.0).is_ok());
}
