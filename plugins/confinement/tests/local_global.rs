//! Local vs global for the confinement terms.
//!
//! Random valid meshes (dipyramids of `nshell` 2–5 relaxed by 0–3 sweeps),
//! plates and substrates placed near them (a sphere or cylinder touching the
//! lowest vertex from below, stripes under it), random moves: the price of
//! a vertex move equals `total(after) − total(before)` — both finite, or
//! both `+∞` for a move the term forbids. Flips and exchanges cost nothing.
//! Case counts: 256 per property.

use minicell_testkit as common;

use common::*;
use minicell_confinement::{Plates, Shape, Substrate};
use minicell_core::{vec3, Constraints, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Vec3};
use proptest::prelude::*;

fn mesh(nshell: usize, relax: u64, seed: u64) -> Mesh {
    relaxed_dipyramid(nshell, relax, seed)
}

fn z_range(m: &Mesh) -> (f64, f64) {
    m.positions()
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.z), hi.max(p.z))
        })
}

/// A substrate of kind `k` (0 sphere, 1 cylinder x, 2 cylinder y, 3
/// stripes) touching the lowest vertex of `m` from below, `gap` under it.
fn substrate(m: &Mesh, k: u8, radius: f64, gap: f64, strength: f64) -> Substrate {
    let low = m
        .positions()
        .iter()
        .min_by(|a, b| a.z.total_cmp(&b.z))
        .copied()
        .unwrap();
    let z = low.z - gap;
    let shape = match k {
        0 => Shape::Sphere {
            center: [low.x, low.y, z - radius],
            radius,
        },
        1 => Shape::CylinderX {
            y: low.y,
            z: z - radius,
            radius,
        },
        2 => Shape::CylinderY {
            x: low.x,
            z: z - radius,
            radius,
        },
        _ => Shape::Stripes {
            height: z,
            period: radius,
            width: 0.5 * radius,
        },
    };
    Substrate::new(shape, strength, 1.0).unwrap()
}

fn same(local: Delta, before: f64, after: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(local.work, 0.0);
    if after.is_infinite() {
        prop_assert_eq!(
            local,
            Delta::FORBIDDEN,
            "a move into a forbidden region must be forbidden"
        );
    } else {
        let global = after - before;
        prop_assert!(
            (local.energy - global).abs() <= tol(global),
            "local {} vs global {global}",
            local.energy
        );
    }
    Ok(())
}

fn arb_move() -> impl Strategy<Value = Vec3> {
    (-0.3..0.3f64, -0.3..0.3f64, -0.3..0.3f64).prop_map(|(x, y, z)| vec3(x, y, z))
}

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn plates_price_equals_global_difference(
        nshell in 2usize..=5,
        relax in 0u64..=3,
        seed in 0u64..1000,
        slack in 0.0..0.2f64,
        start in 0usize..1000,
        d in arb_move(),
    ) {
        let m = mesh(nshell, relax, seed);
        let (lo, hi) = z_range(&m);
        let plates = Plates::new(lo - slack, hi + slack).unwrap();
        prop_assert!(plates.fits(&m));
        let mut e = Engine::new(m, plates, EngineConfig::default()).unwrap();
        let Some((i, delta)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        let t = e.terms();
        same(delta, t.total(e.mesh()).unwrap(), t.total(&moved(e.mesh(), i, d)).unwrap())?;
    }

    #[test]
    fn substrate_price_equals_global_difference(
        nshell in 2usize..=5,
        relax in 0u64..=3,
        seed in 0u64..1000,
        kind in 0u8..4,
        radius in 1.0..20.0f64,
        gap in 0.0..0.3f64,
        strength in prop_oneof![Just(1.0), 0.0..20.0f64],
        start in 0usize..1000,
        d in arb_move(),
    ) {
        let m = mesh(nshell, relax, seed);
        let s = substrate(&m, kind, radius, gap, strength);
        prop_assert!(s.fits(&m));
        let mut e = Engine::new(m, s, EngineConfig::default()).unwrap();
        let Some((i, delta)) = first_valid_move(&mut e, start, d) else {
            return Ok(());
        };
        let t = e.terms();
        same(delta, t.total(e.mesh()).unwrap(), t.total(&moved(e.mesh(), i, d)).unwrap())?;
        if let Some((_, f)) = first_valid_flip(&mut e, start) {
            prop_assert_eq!(f, Delta::ZERO);
        }
    }
}

/// Between plates that touch its lowest and highest vertex, a vesicle
/// stays between them over many sweeps, and the plates do act: moves that
/// would cross them are forbidden.
#[test]
fn plates_confine_a_vesicle() {
    let m = mesh(4, 0, 1);
    let (lo, hi) = z_range(&m);
    let mut e = Engine::new(m, Plates::new(lo, hi).unwrap(), EngineConfig::default()).unwrap();
    e.run(300, &mut rng(1));
    e.check_invariants().unwrap();
    let (l, h) = z_range(e.mesh());
    let forbidden = e.stats().vertex.forbidden;
    println!("range after 300 sweeps {l:.3} .. {h:.3} (plates {lo:.3} .. {hi:.3}), {forbidden} moves forbidden");
    assert!(l >= lo && h <= hi, "a vertex left the plates: {l} .. {h}");
    assert!(forbidden > 0, "the plates never acted");
}

/// The engine's own wall and a flat stripe substrate at the same height
/// agree on which moves are allowed; the stripes decide the energy.
#[test]
fn stripe_substrate_adheres_only_on_stripes() {
    let m = mesh(4, 0, 2);
    let (lo, _) = z_range(&m);
    let s = Substrate::new(
        Shape::Stripes {
            height: lo,
            period: 2.0,
            width: 1.0,
        },
        5.0,
        1.0,
    )
    .unwrap();
    let config = EngineConfig {
        constraints: Constraints {
            wall: Some(lo),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    let mut e = Engine::new(m, s, config).unwrap();
    e.run(500, &mut rng(2));
    e.check_invariants().unwrap();
    assert_eq!(
        e.stats().vertex.forbidden,
        0,
        "the wall stops a move before the substrate sees it"
    );
    let m = e.mesh();
    let near: Vec<&Vec3> = m.positions().iter().filter(|p| p.z - lo < 1.0).collect();
    let on = near.iter().filter(|p| s.shape().adhesive_at(p)).count();
    println!(
        "{} vertices within 1 of the substrate, {on} of them on a stripe",
        near.len()
    );
    assert!(
        near.len() >= 4 && 2 * on > near.len(),
        "adhesion does not favour the stripes"
    );
    assert!((s.total(m).unwrap() + 5.0 * on as f64).abs() < 1e-9);
}
