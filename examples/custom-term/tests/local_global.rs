//! The test every conservative term needs: the local price of a move equals
//! the change of the global total, where "after" is the move actually
//! applied to a copy of the mesh and the total is recomputed from scratch.
//!
//! Random valid meshes (dipyramids relaxed by accepted random moves and
//! flips), 2000 random vertex moves and 3000 random flips per term (of
//! which about 1500 and 250 are valid and checked).

use minicell_core::math::{uniform, uniform_index};
use minicell_core::rand_core::SeedableRng;
use minicell_core::{builder, vec3, EnergyTerm, Engine, EngineConfig, Mesh, Vec3};
use minicell_custom_term::{PressureVolume, SurfaceTension};
use rand_xoshiro::Xoshiro256PlusPlus;

/// An irregular but valid mesh: the dipyramid after `sweeps` sweeps in which
/// every valid move and flip is accepted (an engine without terms).
fn relaxed(nshell: usize, sweeps: u64, seed: u64) -> Mesh {
    let mut e = Engine::new(builder::dipyramid(nshell).unwrap(), (), EngineConfig::default()).unwrap();
    e.run(sweeps, &mut Xoshiro256PlusPlus::seed_from_u64(seed));
    e.mesh().clone()
}

/// `total(after) − total(before)` must equal the local price: relative
/// 1e-10, absolute 1e-9 near zero.
fn assert_close(local: f64, global: f64, what: &str) {
    let tol = (1e-10 * global.abs()).max(1e-9);
    assert!(
        (local - global).abs() <= tol,
        "{what}: local {local} vs global {global}"
    );
}

fn check_term<T: EnergyTerm + Copy>(term: T) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let (mut moves, mut flips) = (0, 0);
    for (nshell, sweeps) in [(3usize, 0u64), (4, 3), (6, 5)] {
        let mesh = relaxed(nshell, sweeps, nshell as u64);
        let e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
        let n = e.mesh().n_vertices();
        let before = term.total(e.mesh()).unwrap();
        // vertex moves: price, then apply to a copy and recompute
        for _ in 0..2000 / 3 {
            let i = uniform_index(&mut rng, n);
            let d = vec3(
                uniform(&mut rng) - 0.5,
                uniform(&mut rng) - 0.5,
                uniform(&mut rng) - 0.5,
            ) * 0.3;
            let p = e.evaluate_vertex_move(i, d);
            if !p.valid {
                continue;
            }
            let mut pos: Vec<Vec3> = e.mesh().positions().to_vec();
            pos[i] += d;
            let mut after = e.mesh().clone();
            after.set_positions_unchecked(&pos);
            assert_close(p.delta.energy, term.total(&after).unwrap() - before, "vertex move");
            assert_eq!(p.delta.work, 0.0);
            moves += 1;
        }
        // flips: price, then flip a copy of the engine
        for _ in 0..1000 {
            let b = uniform_index(&mut rng, e.mesh().n_bonds());
            let p = e.evaluate_flip(b);
            if !p.valid {
                continue;
            }
            let mut copy = e.clone();
            assert!(copy.apply_flip(b));
            assert_close(p.delta.energy, term.total(copy.mesh()).unwrap() - before, "flip");
            flips += 1;
        }
    }
    assert!(moves > 1000 && flips > 200, "{moves} moves, {flips} flips checked");
}

#[test]
fn pressure_volume_local_equals_global() {
    check_term(PressureVolume::new(0.7).unwrap());
    check_term(PressureVolume::new(-3.0).unwrap());
}

#[test]
fn surface_tension_local_equals_global() {
    check_term(SurfaceTension::new(0.5).unwrap());
    check_term(SurfaceTension::new(-2.0).unwrap());
}

/// Along an accepted trajectory the engine's running sum of deltas follows
/// the total.
#[test]
fn running_sum_follows_the_total() {
    let terms = (PressureVolume::new(0.3).unwrap(), SurfaceTension::new(0.4).unwrap());
    let mut e = Engine::new(builder::dipyramid(5).unwrap(), terms, EngineConfig::default()).unwrap();
    let w0 = e.terms().total(e.mesh()).unwrap();
    e.run(100, &mut Xoshiro256PlusPlus::seed_from_u64(3));
    let w1 = e.terms().total(e.mesh()).unwrap();
    assert!(e.stats().vertex.accepted > 5000);
    assert!((e.energy_sum() - (w1 - w0)).abs() <= 1e-9 * w0.abs().max(w1.abs()));
}

/// Hand-checked signs: pushing the top apex of the dipyramid up by δ grows
/// the volume by the pyramid it adds, `ΔV = A_base δ / 3` with the base the
/// apex's 1-ring pentagon; `−ΔP ΔV` is negative for `ΔP > 0`.
#[test]
fn apex_push_volume_by_hand() {
    let mesh = builder::dipyramid(3).unwrap();
    let xi = builder::dipyramid_xi();
    let pentagon = 2.5 * xi * xi * (72f64).to_radians().sin(); // area of the ring of circumradius ξ
    let delta = 0.1;
    let dv =
        minicell_custom_term::six_volume_change_of_move(&mesh, 0, &(mesh.position(0) + vec3(0.0, 0.0, delta))) / 6.0;
    assert!((dv - pentagon * delta / 3.0).abs() < 1e-14, "{dv}");
    let e = Engine::new(mesh, PressureVolume::new(2.0).unwrap(), EngineConfig::default()).unwrap();
    let p = e.evaluate_vertex_move(0, vec3(0.0, 0.0, delta));
    assert!((p.delta.energy + 2.0 * pentagon * delta / 3.0).abs() < 1e-14);
}
