//! # minicell-testkit
//!
//! Test support shared by the plugin crates' integration tests: random valid
//! meshes, applying a priced move to a copy, the local-vs-global tolerance,
//! the check that a term's tracked total follows an accepted trajectory
//! and the planted fault of a term whose commit is cut off;
//! and the engine set-up the criterion benches of the facade and the scene
//! crate share.
//! It depends on `minicell-core` only and is a dev-dependency, so plugins
//! still never depend on each other.

use minicell_core::rand_core::SeedableRng;
use minicell_core::{
    builder, vec3, BondFlip, Change, Constraints, Delta, EnergyTerm, Engine, EngineConfig, InvariantError, Mesh,
    Outcome, ProteinExchange, Requirements, Vec3, VertexMove,
};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Proptest configuration: `cases` cases, failures persisted next to the
/// test file (`tests/<name>.proptest-regressions`).
pub fn cases(cases: u32) -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        cases,
        failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..proptest::test_runner::Config::default()
    }
}

/// A seeded RNG.
pub fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// The dipyramid of `nshell`, relaxed by `sweeps` sweeps in which every
/// valid move and flip is accepted (no terms): an irregular but valid mesh
/// (bond window, self-avoidance), with many obtuse triangles.
pub fn relaxed_dipyramid(nshell: usize, sweeps: u64, seed: u64) -> Mesh {
    let mesh = builder::dipyramid(nshell).unwrap();
    if sweeps == 0 {
        return mesh;
    }
    let mut e = Engine::new(mesh, (), EngineConfig::default()).unwrap();
    e.run(sweeps, &mut rng(seed));
    e.check_invariants().unwrap();
    e.mesh().clone()
}

/// Puts `count` proteins with curvature `c0` on random vertices.
pub fn with_proteins(mut mesh: Mesh, count: usize, c0: f64, seed: u64) -> Mesh {
    let count = count.min(mesh.n_vertices());
    mesh.place_random_proteins(count, c0, &mut rng(seed ^ 0x9e37_79b9_7f4a_7c15))
        .unwrap();
    mesh
}

/// A copy of `mesh` with vertex `i` displaced by `d`, caches rebuilt from
/// scratch.
pub fn moved(mesh: &Mesh, i: usize, d: Vec3) -> Mesh {
    let mut pos = mesh.positions().to_vec();
    pos[i] += d;
    let mut m = mesh.clone();
    m.set_positions_unchecked(&pos);
    m
}

/// A copy of `mesh` with every cache recomputed from scratch.
pub fn fresh(mesh: &Mesh) -> Mesh {
    let mut m = mesh.clone();
    m.refresh_geometry();
    m
}

/// A copy with the protein of `from` moved to `to`.
pub fn exchanged(mesh: &Mesh, from: usize, to: usize) -> Mesh {
    let mut m = mesh.clone();
    let c = m.spontaneous_curvature(from);
    m.set_protein(to, Some(c));
    m.set_protein(from, None);
    m
}

/// The first vertex `i ≥ start` (cyclically) for which moving by `d` is
/// valid, with the engine's price.
pub fn first_valid_move<T: minicell_core::EnergyTerm>(
    e: &mut Engine<T>,
    start: usize,
    d: Vec3,
) -> Option<(usize, minicell_core::Delta)> {
    let n = e.mesh().n_vertices();
    (0..n).map(|k| (start + k) % n).find_map(|i| {
        let p = e.evaluate_vertex_move(i, d);
        p.valid.then_some((i, p.delta))
    })
}

/// The first bond `b ≥ start` (cyclically) whose flip is valid.
pub fn first_valid_flip<T: minicell_core::EnergyTerm>(
    e: &mut Engine<T>,
    start: usize,
) -> Option<(usize, minicell_core::Delta)> {
    let nb = e.mesh().n_bonds();
    (0..nb).map(|k| (start + k) % nb).find_map(|b| {
        let p = e.evaluate_flip(b);
        p.valid.then_some((b, p.delta))
    })
}

/// The first bond `b ≥ start` (cyclically) joining a protein and a bare
/// vertex, with the exchange's price.
pub fn first_valid_exchange<T: minicell_core::EnergyTerm>(
    e: &mut Engine<T>,
    start: usize,
) -> Option<(usize, minicell_core::Delta)> {
    let nb = e.mesh().n_bonds();
    (0..nb).map(|k| (start + k) % nb).find_map(|b| {
        let p = e.evaluate_exchange(b);
        p.valid.then_some((b, p.delta))
    })
}

/// The mesh after flipping bond `b` (through a scratch engine's `apply_flip`).
pub fn flipped(mesh: &Mesh, b: usize) -> Mesh {
    let mut e = Engine::new(mesh.clone(), (), EngineConfig::default()).unwrap();
    assert!(e.apply_flip(b), "flip of bond {b} was valid when priced");
    e.mesh().clone()
}

/// Tolerance of the local-vs-global comparison: relative 1e-10, absolute
/// 1e-9 near zero.
pub fn tol(global: f64) -> f64 {
    (1e-10 * global.abs()).max(1e-9)
}

/// A proper rotation from three angles (z–y–z Euler).
pub fn rotation(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
    let rz = |t: f64| [[t.cos(), -t.sin(), 0.0], [t.sin(), t.cos(), 0.0], [0.0, 0.0, 1.0]];
    let ry = |t: f64| [[t.cos(), 0.0, t.sin()], [0.0, 1.0, 0.0], [-t.sin(), 0.0, t.cos()]];
    let mul = |x: [[f64; 3]; 3], y: [[f64; 3]; 3]| {
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = (0..3).map(|k| x[i][k] * y[k][j]).sum();
            }
        }
        r
    };
    mul(rz(a), mul(ry(b), rz(c)))
}

/// Applies `x ↦ R x + t` to every vertex.
pub fn rigid_motion(mesh: &Mesh, r: [[f64; 3]; 3], t: Vec3) -> Mesh {
    let pos: Vec<Vec3> = mesh
        .positions()
        .iter()
        .map(|p| {
            vec3(
                r[0][0] * p.x + r[0][1] * p.y + r[0][2] * p.z,
                r[1][0] * p.x + r[1][1] * p.y + r[1][2] * p.z,
                r[2][0] * p.x + r[2][1] * p.y + r[2][2] * p.z,
            ) + t
        })
        .collect();
    let mut m = mesh.clone();
    m.set_positions_unchecked(&pos);
    m
}

/// Outward unit vertex normal from positions and the CCW 1-ring only
/// (written independently of the core's cached geometry).
pub fn normal_from_scratch(mesh: &Mesh, i: usize) -> Vec3 {
    let ring = mesh.neighbours(i);
    let d = ring.len();
    let ri = mesh.position(i);
    let mut s = Vec3::zeros();
    for k in 0..d {
        let a = mesh.position(ring[k] as usize) - ri;
        let b = mesh.position(ring[(k + 1) % d] as usize) - ri;
        let n = a.cross(&b);
        s += n / n.norm();
    }
    s / s.norm()
}

/// The configuration of the benches' scenes on the dipyramid of `nshell`:
/// the default moves and constraints, with the wall at the dipyramid's
/// lowest vertex.
pub fn on_the_substrate(nshell: usize) -> EngineConfig {
    EngineConfig {
        constraints: Constraints {
            wall: Some(builder::dipyramid_bottom(nshell)),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    }
}

/// An engine of `mesh` and `terms` under [`on_the_substrate`], run for
/// `warm` sweeps from `rng` so that what is timed next is a relaxed,
/// irregular mesh (a fresh dipyramid's flip acceptance is ~10× below its
/// relaxed value for the first tens of sweeps).
pub fn warmed_engine<T: EnergyTerm>(
    mesh: Mesh,
    terms: T,
    nshell: usize,
    warm: u64,
    rng: &mut Xoshiro256PlusPlus,
) -> Engine<T> {
    let mut e = Engine::new(mesh, terms, on_the_substrate(nshell)).expect("a valid bench scene");
    e.run(warm, rng);
    e
}

/// `moves` trials on a relaxed dipyramid (`nshell` 5) with `term` alone:
/// three vertex moves (in index order) to one flip of a random bond, and no
/// end-of-sweep re-sync, so a term that tracks a global quantity must follow
/// every accepted move itself — `check_invariants` runs after each one and
/// panics on a stale state. At the end the running sum of prices must equal
/// the change of the term's total (relative 1e-9). Returns the engine and
/// the number of accepted moves.
pub fn tracked_trajectory<T: EnergyTerm>(term: T, moves: u64, seed: u64) -> (Engine<T>, u64) {
    let mesh = relaxed_dipyramid(5, 2, seed);
    let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
    let w0 = e.terms().total(e.mesh()).unwrap();
    let mut r = rng(seed);
    let (n, nb) = (e.mesh().n_vertices(), e.mesh().n_bonds());
    let mut accepted = 0;
    for t in 0..moves {
        let o = if t % 4 == 3 {
            let b = minicell_core::math::uniform_index(&mut r, nb);
            e.try_flip(b, &mut r)
        } else {
            let d = e.propose_displacement(&mut r);
            e.try_vertex_move((t as usize) % n, d, &mut r)
        };
        if o == Outcome::Accepted {
            accepted += 1;
            if let Err(err) = e.check_invariants() {
                panic!("after {accepted} accepted moves: {err}");
            }
        }
    }
    let wf = e.terms().total(e.mesh()).unwrap();
    let diff = e.energy_sum() - (wf - w0);
    println!(
        "{}: {accepted} accepted, W0 {w0}, Wf {wf}, deviation {diff:e}",
        e.terms().name()
    );
    assert!(
        diff.abs() <= 1e-9 * (1.0 + wf.abs().max(w0.abs())),
        "running sum off by {diff}"
    );
    (e, accepted)
}

/// A term with its commit hook cut off (a planted fault): it prices like the
/// wrapped term, but its incremental state never follows an accepted move,
/// so a term that tracks a global quantity prices from a stale value.
/// Everything else, the end-of-sweep re-sync included, is forwarded.
#[derive(Clone)]
pub struct WithoutCommit<T>(pub T);

impl<T: EnergyTerm> EnergyTerm for WithoutCommit<T> {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn requirements(&self) -> Requirements {
        self.0.requirements()
    }
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.0.vertex_move(mesh, mv)
    }
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.0.bond_flip(mesh, flip)
    }
    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        self.0.protein_exchange(mesh, ex)
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        self.0.total(mesh)
    }
    fn commit(&mut self, _mesh: &Mesh, _change: &Change<'_>) {}
    fn sync(&mut self, mesh: &Mesh) {
        self.0.sync(mesh)
    }
    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        self.0.state_deviation(mesh)
    }
}

/// Negative control for a stateful term: `make` builds it for a relaxed
/// dipyramid (`nshell` 4); wrapped in [`WithoutCommit`], the first accepted
/// vertex move must leave a stale state that `check_invariants` reports
/// (relative deviation above 1e-9), and one sweep (whose end re-syncs the
/// terms) must repair it. `what` names the tracked quantity in the failure
/// message.
pub fn assert_missing_commit_is_caught<T: EnergyTerm>(make: impl FnOnce(&Mesh) -> T, what: &str) {
    let mesh = relaxed_dipyramid(4, 1, 3);
    let term = WithoutCommit(make(&mesh));
    let mut e = Engine::new(mesh, term, EngineConfig::default()).unwrap();
    let mut r = rng(3);
    let mut i = 0;
    while e.try_vertex_move(i, e.propose_displacement(&mut r), &mut r) != Outcome::Accepted {
        i += 1;
    }
    match e.check_invariants() {
        Err(InvariantError::StaleTermState { deviation }) => {
            println!("stale {what} caught, relative deviation {deviation:e}");
            assert!(deviation > 1e-9);
        }
        other => panic!("a stale {what} was not caught: {other:?}"),
    }
    e.sweep(&mut r);
    e.check_invariants().unwrap();
}
