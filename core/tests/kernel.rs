//! Integration tests of the kernel: invariants under long random
//! trajectories, flip involution, proposal distributions, determinism and
//! the reference mesh's exact numbers.

use minicell_core::math::{norm, uniform_index};
use minicell_core::{
    builder, vec3, Constraints, Delta, Displacement, Engine, EngineConfig, FnTerm, GeometryLevel, MoveParams, Outcome,
    VertexOrder,
};
use proptest::prelude::*;
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A dummy conservative term: a weak radial spring, so that some moves are
/// rejected by energy and the state stays compact.
fn radial_term() -> impl minicell_core::EnergyTerm {
    FnTerm::new(GeometryLevel::MovedVertex, |_, mv| {
        let e = |p: &minicell_core::Vec3| 0.05 * (norm(p) - 10.0).powi(2);
        // exercise the patch: the moved vertex's trial normal must be a unit vector
        debug_assert!((norm(&mv.patch[0].new.normal) - 1.0).abs() < 1e-9);
        Delta::energy(e(&mv.new_position) - e(&mv.old_position))
    })
}

fn config_with_wall(wall: Option<f64>) -> EngineConfig {
    EngineConfig {
        constraints: Constraints {
            wall,
            ..Constraints::default()
        },
        ..EngineConfig::default()
    }
}

#[test]
fn invariants_hold_after_1e5_accepted_moves_and_flips() {
    let mesh = builder::dipyramid(17).unwrap();
    let wall = builder::dipyramid_bottom(17);
    let mut engine = Engine::new(mesh, radial_term(), config_with_wall(Some(wall))).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let mut sweeps = 0;
    while engine.stats().vertex.accepted + engine.stats().flip.accepted < 100_000 {
        engine.sweep(&mut rng);
        sweeps += 1;
        if sweeps % 20 == 0 {
            engine.check_invariants().unwrap();
        }
    }
    engine.check_invariants().unwrap();
    let m = engine.mesh();
    let (nv, nb, nt) = (m.n_vertices() as i64, m.n_bonds() as i64, m.n_triangles() as i64);
    assert_eq!(nv - nb + nt, 2);
    assert_eq!((nb, nt), (4335, 2890));
    // between two re-sums only round-off; after one, bit-exact
    assert!(m.cache_deviation() < 1e-13, "{}", m.cache_deviation());
    engine.refresh_caches();
    let m = engine.mesh();
    assert_eq!(m.cache_deviation(), 0.0, "caches must be bit-exact after a re-sum");
    let (lo, hi) = m.bond_length_range();
    assert!(lo >= 1.0 && hi <= 1.7, "bond window violated: {lo} {hi}");
    assert!(m.min_z() >= wall);
    let s = engine.stats();
    assert!(s.flip.accepted > 1000, "flips must happen: {:?}", s.flip);
    assert!(s.vertex.acceptance() > 0.2 && s.vertex.acceptance() < 0.95);
    // the total area is the sum of vertex areas (MODEL.md §10.1)
    let sum_a: f64 = (0..m.n_vertices()).map(|v| m.vertex_geometry(v).area).sum();
    assert!((sum_a - m.total_area()).abs() < 1e-8 * m.total_area());
}

#[test]
fn flip_applied_twice_restores_the_mesh_exactly() {
    let mesh = builder::dipyramid(6).unwrap();
    let mut engine = Engine::new(mesh, (), EngineConfig::default()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    engine.run(30, &mut rng); // an irregular triangulation
    let mut flipped = 0;
    for _ in 0..3000 {
        let b = uniform_index(&mut rng, engine.mesh().n_bonds());
        // A flip updates its four vertices' sums incrementally (round-off
        // ~1e-16); compare against exact caches, re-summed after the pair.
        engine.refresh_caches();
        let before = engine.mesh().clone();
        let old = before.bond(b);
        if !engine.apply_flip(b) {
            continue;
        }
        let new = engine.mesh().bond(b);
        assert_ne!(old, new);
        assert!(!engine.mesh().are_bonded(old[0] as usize, old[1] as usize));
        assert!(engine.apply_flip(b), "the reverse flip is always valid");
        let dev = engine.mesh().cache_deviation();
        assert!(dev <= 1e-12, "caches off by {dev:e} after a double flip");
        engine.refresh_caches();
        assert!(
            engine.mesh().same_state(&before),
            "double flip of bond {b} changed the state"
        );
        assert_eq!(engine.mesh().bond(b), old);
        flipped += 1;
    }
    assert!(flipped > 50);
    engine.check_invariants().unwrap();
}

#[test]
fn degree_cap_and_minimum_degree_are_respected() {
    let mesh = builder::dipyramid(4).unwrap();
    // no bond window or energy: flips limited only by topology and the cap
    let config = EngineConfig {
        constraints: Constraints {
            max_bond: 1.73,
            ..Constraints::default()
        },
        // below the no-tunnelling bound 2·sqrt(1 − 1.73²/3) = 0.097
        moves: MoveParams {
            step_size: 0.09,
            ..MoveParams::default()
        },
        ..EngineConfig::default()
    };
    let mut engine = Engine::new(mesh, (), config).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    engine.run(200, &mut rng);
    for v in 0..engine.mesh().n_vertices() {
        let d = engine.mesh().degree(v);
        assert!((minicell_core::MIN_DEGREE..=minicell_core::MAX_DEGREE).contains(&d));
    }
    engine.check_invariants().unwrap();
}

/// A closed "pancake" whose two apexes have degree exactly
/// [`minicell_core::MAX_DEGREE`] and sit in a wavy (saddle) 1-ring: a
/// vertex whose 16 neighbours keep the bond window [1, 1.7] and the minimal
/// distance 1 needs a total angle of more than 16 · 33.6° at it, so it
/// cannot be flat or convex. Each sheet is an 18-vertex zigzag ring about
/// its apex (radius 1.65, latitudes ±19°), a flat ring of 18 and a shared
/// rim of 18; in each sheet two apex bonds are flipped away beforehand, so
/// the apex has 16 neighbours while the two vertices it lost still lie at
/// 1.65 from it, across a ring bond. Flipping that ring bond back would
/// give the apex a 17th neighbour, and nothing but the cap forbids it.
/// Returns the mesh, the apexes and, per apex, the two ring bonds (as
/// vertex pairs) whose flip the cap must refuse.
fn degree_cap_pancake() -> (minicell_core::Mesh, [usize; 2], Vec<[u32; 2]>) {
    let n = 18;
    let (r1, lat, h, r2, r3) = (1.65_f64, 19f64.to_radians(), 1.1_f64, 3.03_f64, 3.2_f64);
    let step = std::f64::consts::TAU / n as f64;
    let ring = |r: f64, shift: f64, z: &dyn Fn(usize) -> f64| -> Vec<minicell_core::Vec3> {
        (0..n)
            .map(|j| {
                let phi = (j as f64 + shift) * step;
                vec3(r * phi.cos(), r * phi.sin(), z(j))
            })
            .collect()
    };
    let wave = |j: usize| if j % 2 == 0 { 1.0 } else { -1.0 } * r1 * lat.sin();
    let top1 = ring(r1 * lat.cos(), 0.0, &|j| h + wave(j));
    let top2 = ring(r2, 0.5, &|_| h);
    let rim = ring(r3, 0.0, &|_| 0.0);
    let mirror = |v: &[minicell_core::Vec3]| v.iter().map(|p| vec3(p.x, p.y, -p.z)).collect::<Vec<_>>();
    let mut pos = vec![vec3(0.0, 0.0, h)];
    for part in [top1.clone(), top2.clone(), rim, mirror(&top2), mirror(&top1)] {
        pos.extend(part);
    }
    pos.push(vec3(0.0, 0.0, -h));
    let (top_apex, bottom_apex) = (0u32, (pos.len() - 1) as u32);
    let idx = |block: usize, j: usize| (1 + block * n + j % n) as u32;
    let mut tris = Vec::new();
    let mut capped = Vec::new();
    for (apex, b1, b2) in [(top_apex, 0, 1), (bottom_apex, 4, 3)] {
        let mut sheet = Vec::new();
        for j in 0..n {
            sheet.push([apex, idx(b1, j), idx(b1, j + 1)]);
            sheet.push([idx(b1, j), idx(b2, j), idx(b1, j + 1)]);
            sheet.push([idx(b1, j + 1), idx(b2, j), idx(b2, j + 1)]);
            sheet.push([idx(b2, j), idx(2, j + 1), idx(b2, j + 1)]);
            sheet.push([idx(b2, j), idx(2, j), idx(2, j + 1)]);
        }
        for j in [1, 10] {
            let (p, q, s) = (idx(b1, j - 1), idx(b1, j), idx(b1, j + 1));
            sheet.retain(|t| *t != [apex, p, q] && *t != [apex, q, s]);
            sheet.push([apex, p, s]);
            sheet.push([p, q, s]);
            capped.push([p, s]);
        }
        tris.extend(sheet);
    }
    // One orientation for all: counter-clockwise seen from outside, which
    // for every triangle here means from above on the top sheet and from
    // below on the bottom one.
    for t in &mut tris {
        let [a, b, c] = t.map(|v| pos[v as usize]);
        let up = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x) > 0.0;
        let top = a.z + b.z + c.z > 0.0;
        if up != top {
            t.swap(1, 2);
        }
    }
    let mesh = minicell_core::Mesh::from_triangles(&pos, &tris).unwrap();
    (mesh, [top_apex as usize, bottom_apex as usize], capped)
}

fn bond_index(mesh: &minicell_core::Mesh, [a, b]: [u32; 2]) -> usize {
    mesh.bonds()
        .iter()
        .position(|&[x, y]| (x, y) == (a, b) || (x, y) == (b, a))
        .unwrap_or_else(|| panic!("{a}–{b} is not a bond"))
}

/// Whether the engine must count a flip of bond `b` as refused by the
/// degree cap alone: it passes every earlier test of the flip (new bond
/// inside the window, not already a bond, both old ends above the minimal
/// degree) and one of the two vertices that would gain a neighbour already
/// has [`minicell_core::MAX_DEGREE`].
fn flip_hits_degree_cap(mesh: &minicell_core::Mesh, c: &Constraints, b: usize) -> bool {
    let [i, k] = mesh.bond(b).map(|v| v as usize);
    let ring = mesh.neighbours(i);
    let a = ring.iter().position(|&v| v as usize == k).unwrap();
    let (m, p) = (
        ring[(a + 1) % ring.len()] as usize,
        ring[(a + ring.len() - 1) % ring.len()] as usize,
    );
    let d = mesh.position(m) - mesh.position(p);
    let d2 = d.dot(&d);
    let in_window = d2 <= c.max_bond * c.max_bond && d2 >= c.min_bond * c.min_bond;
    let min = minicell_core::MIN_DEGREE;
    in_window
        && m != p
        && !mesh.are_bonded(m, p)
        && mesh.degree(i) > min
        && mesh.degree(k) > min
        && mesh.degree(m).max(mesh.degree(p)) >= minicell_core::MAX_DEGREE
}

/// A flip energy of −`pull` per neighbour gained by one of `hubs`: it keeps
/// the hubs' degrees pressed against the cap while the surface moves
/// (without it, flips away from a hub outnumber the others and the degree
/// drifts down within a few hundred trials).
struct HubPull {
    hubs: [u32; 2],
    pull: f64,
}

impl minicell_core::EnergyTerm for HubPull {
    fn requirements(&self) -> minicell_core::Requirements {
        minicell_core::Requirements::NONE
    }

    fn vertex_move(&self, _: &minicell_core::Mesh, _: &minicell_core::VertexMove<'_>) -> Delta {
        Delta::ZERO
    }

    fn bond_flip(&self, _: &minicell_core::Mesh, flip: &minicell_core::BondFlip<'_>) -> Delta {
        let count = |ends: [u32; 2]| ends.iter().filter(|v| self.hubs.contains(v)).count() as f64;
        Delta::energy(self.pull * (count(flip.old) - count(flip.new)))
    }
}

#[test]
fn degree_cap_refuses_a_seventeenth_neighbour_and_counts_it() {
    use minicell_core::MAX_DEGREE;
    let (mesh, apexes, capped) = degree_cap_pancake();
    for &a in &apexes {
        assert_eq!(mesh.degree(a), MAX_DEGREE);
    }
    let hubs = HubPull {
        hubs: apexes.map(|a| a as u32),
        pull: 3.0,
    };
    let mut engine = Engine::new(mesh, hubs, EngineConfig::default()).unwrap();
    let c = engine.config().constraints;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(16);
    let capped: Vec<usize> = capped.iter().map(|&p| bond_index(engine.mesh(), p)).collect();

    // each flip that would make a degree of 17 is refused, changes nothing
    // and adds exactly one to the cap counter
    for (n, &b) in capped.iter().enumerate() {
        assert!(flip_hits_degree_cap(engine.mesh(), &c, b));
        let before = engine.mesh().clone();
        assert_eq!(engine.try_flip(b, &mut rng), Outcome::Invalid);
        assert!(!engine.apply_flip(b));
        assert!(engine.mesh().same_state(&before));
        assert_eq!(engine.stats().flip_degree_cap, n as u64 + 1);
    }
    assert_eq!(engine.stats().flip.invalid, capped.len() as u64);
    // a flip refused for another reason does not touch the cap counter:
    // vertices 19 and 20 are neighbours on the flat ring of the top sheet,
    // and their flip would join ring 1 to the rim over more than 1.7
    let far = bond_index(engine.mesh(), [19, 20]);
    assert!(!flip_hits_degree_cap(engine.mesh(), &c, far));
    assert_eq!(engine.try_flip(far, &mut rng), Outcome::Invalid);
    assert_eq!(engine.stats().flip_degree_cap, capped.len() as u64);

    // once the top apex has given one bond away (16 → 15, to ring vertex
    // 4), the first refused flip is allowed and brings it back to exactly
    // 16: a cap that refused at 15 would fail here
    let apex = apexes[0];
    let away = bond_index(engine.mesh(), [apex as u32, 4]);
    assert!(engine.apply_flip(away));
    assert_eq!(engine.mesh().degree(apex), MAX_DEGREE - 1);
    assert!(!flip_hits_degree_cap(engine.mesh(), &c, capped[0]));
    assert_eq!(engine.try_flip(capped[0], &mut rng), Outcome::Accepted);
    assert_eq!(engine.mesh().degree(apex), MAX_DEGREE);
    // ... and now its other refused flip is still refused
    let cap_before = engine.stats().flip_degree_cap;
    assert_eq!(engine.try_flip(capped[1], &mut rng), Outcome::Invalid);
    assert_eq!(engine.stats().flip_degree_cap, cap_before + 1);
    engine.check_invariants().unwrap();

    // a run of random vertex moves and flips: no vertex ever exceeds the
    // cap, and the counter grows by exactly the number of trials that only
    // the cap stopped
    engine.reset_stats();
    let (mut expected, mut accepted) = (0u64, 0u64);
    for n in 0..20_000 {
        let i = uniform_index(&mut rng, engine.mesh().n_vertices());
        let d = engine.propose_displacement(&mut rng);
        engine.try_vertex_move(i, d, &mut rng);
        // every other trial is a bond of an apex's neighbour, so that the
        // apexes' degrees are pushed against the cap
        let m = engine.mesh();
        let b = if n % 2 == 0 {
            uniform_index(&mut rng, m.n_bonds())
        } else {
            let ring = m.neighbours(apexes[n % 4 / 2]);
            let v = ring[uniform_index(&mut rng, ring.len())];
            let vring = m.neighbours(v as usize);
            bond_index(m, [v, vring[uniform_index(&mut rng, vring.len())]])
        };
        expected += flip_hits_degree_cap(m, &c, b) as u64;
        accepted += (engine.try_flip(b, &mut rng) == Outcome::Accepted) as u64;
        let m = engine.mesh();
        let top = (0..m.n_vertices()).map(|v| m.degree(v)).max().unwrap();
        assert!(top <= MAX_DEGREE, "degree {top} above the cap");
    }
    let s = engine.stats();
    assert_eq!(s.flip_degree_cap, expected);
    assert!(expected > 20, "the cap must act often in this run: {expected}");
    assert!(accepted > 100, "flips must happen: {accepted}");
    assert!(s.flip_degree_cap <= s.flip.invalid);
    engine.check_invariants().unwrap();
}

fn chi2_uniform(counts: &[u64]) -> f64 {
    let n: u64 = counts.iter().sum();
    let e = n as f64 / counts.len() as f64;
    counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum()
}

/// Upper 0.1 % point of χ² with `k` degrees of freedom (Wilson–Hilferty).
fn chi2_crit(k: usize) -> f64 {
    let k = k as f64;
    let z = 3.09;
    k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
}

#[test]
fn displacement_proposals_have_the_specified_distributions() {
    for rule in [Displacement::Reference, Displacement::UniformBall] {
        let config = EngineConfig {
            moves: MoveParams {
                step_size: 0.15,
                displacement: rule,
                ..MoveParams::default()
            },
            ..EngineConfig::default()
        };
        let engine = Engine::new(builder::dipyramid(2).unwrap(), (), config).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(77);
        let bins = 20;
        let (mut r_h, mut cos_h, mut phi_h) = (vec![0u64; bins], vec![0u64; bins], vec![0u64; bins]);
        let mut mean = vec3(0.0, 0.0, 0.0);
        let n = 200_000;
        for _ in 0..n {
            let d = engine.propose_displacement(&mut rng);
            let r = norm(&d);
            assert!(r < 0.15);
            mean += d;
            // the radius maps to a uniform variable under the rule's CDF
            let u = match rule {
                Displacement::Reference => r / 0.15,
                Displacement::UniformBall => (r / 0.15).powi(3),
            };
            r_h[((u * bins as f64) as usize).min(bins - 1)] += 1;
            let c = d.z / r;
            cos_h[(((c + 1.0) / 2.0 * bins as f64) as usize).min(bins - 1)] += 1;
            let phi = d.y.atan2(d.x) + std::f64::consts::PI;
            phi_h[((phi / (2.0 * std::f64::consts::PI) * bins as f64) as usize).min(bins - 1)] += 1;
        }
        for (name, h) in [("radius", &r_h), ("cos theta", &cos_h), ("phi", &phi_h)] {
            let x = chi2_uniform(h);
            assert!(x < chi2_crit(bins - 1), "{rule:?} {name}: chi2 = {x}");
        }
        // symmetry q(δ) = q(−δ): the mean displacement vanishes
        let m = mean / n as f64;
        assert!(norm(&m) < 5.0 * 0.15 / (n as f64).sqrt(), "{rule:?} mean {m:?}");
    }
}

/// Counts how often each vertex is handed to the terms (a test probe).
struct VisitCounter(std::cell::RefCell<Vec<u64>>);

impl minicell_core::EnergyTerm for VisitCounter {
    fn requirements(&self) -> minicell_core::Requirements {
        minicell_core::Requirements::NONE
    }
    fn vertex_move(&self, _mesh: &minicell_core::Mesh, mv: &minicell_core::VertexMove<'_>) -> Delta {
        self.0.borrow_mut()[mv.vertex] += 1;
        Delta::ZERO
    }
}

/// Vertex visits per sweep under `order`, with a step so small that every
/// trial reaches the terms (no bond leaves the window).
fn visit_counts(order: VertexOrder, sweeps: u64) -> Vec<u64> {
    let config = EngineConfig {
        moves: MoveParams {
            step_size: 1e-4,
            vertex_order: order,
            flips_per_vertex: 0.0,
            ..MoveParams::default()
        },
        ..EngineConfig::default()
    };
    let mesh = builder::dipyramid(5).unwrap();
    let n = mesh.n_vertices();
    let counter = VisitCounter(std::cell::RefCell::new(vec![0; n]));
    let mut engine = Engine::new(mesh, counter, config).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    engine.run(sweeps, &mut rng);
    assert_eq!(engine.stats().vertex.attempted, sweeps * n as u64);
    assert_eq!(engine.stats().vertex.invalid, 0, "some trial did not reach the terms");
    engine.check_invariants().unwrap();
    let counts = engine.terms().0.borrow().clone();
    counts
}

#[test]
fn random_vertex_order_visits_vertices_uniformly() {
    // 400 sweeps × 127 vertices: 400 visits expected per vertex; a vertex
    // that is never drawn (a draw in [0, N−1)) adds ≈ 400 to χ² (expected
    // 126 for a uniform draw), far above the 0.1 % critical value 181.
    let counts = visit_counts(VertexOrder::Random, 400);
    let x = chi2_uniform(&counts);
    let crit = chi2_crit(counts.len() - 1);
    println!(
        "random order: chi2 = {x:.1} on {} dof (0.1 % point {crit:.1})",
        counts.len() - 1
    );
    assert!(x < crit, "vertex visits are not uniform: chi2 = {x} > {crit}");
    // and the sequential order visits each vertex exactly once per sweep
    assert!(visit_counts(VertexOrder::Sequential, 3).iter().all(|&c| c == 3));
}

#[test]
fn same_seed_gives_bit_identical_trajectories_and_different_seeds_differ() {
    let run = |seed: u64| {
        let mesh = builder::dipyramid(8).unwrap();
        let mut e = Engine::new(mesh, radial_term(), EngineConfig::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        e.run(40, &mut rng);
        (e.mesh().clone(), *e.stats())
    };
    let (a, sa) = run(3);
    let (b, sb) = run(3);
    let (c, _) = run(4);
    assert_eq!(sa, sb);
    assert!(a.same_state(&b));
    assert_eq!(a.triangles(), b.triangles());
    assert_eq!(a.bonds(), b.bonds());
    assert!(a.positions().iter().zip(b.positions()).all(|(p, q)| p == q));
    assert!(!a.same_state(&c));
}

#[test]
fn reference_mesh_numbers() {
    let m = builder::dipyramid(17).unwrap();
    assert_eq!((m.n_vertices(), m.n_bonds(), m.n_triangles()), (1447, 4335, 2890));
    let z_ad = builder::dipyramid_bottom(17);
    assert!((z_ad + 10.724914687230324).abs() < 1e-12);
    let adhered = m.positions().iter().filter(|p| p.z - z_ad < 1.0).count();
    assert_eq!(adhered, 6);
    let mut hist = std::collections::BTreeMap::new();
    for v in 0..m.n_vertices() {
        *hist.entry(m.degree(v)).or_insert(0) += 1;
    }
    assert_eq!(hist.into_iter().collect::<Vec<_>>(), vec![(4, 5), (5, 2), (6, 1440)]);
    let pos = m.positions();
    let mut min_pair = f64::INFINITY;
    for i in 0..pos.len() {
        for j in (i + 1)..pos.len() {
            min_pair = min_pair.min(norm(&(pos[i] - pos[j])));
        }
    }
    assert!((min_pair - 1.2).abs() < 1e-12);
    // the outward normal of the top apex points up, curvature is positive
    let g = m.vertex_geometry(0);
    assert!(g.normal.z > 0.999 && g.curvature > 0.0);
    for v in 0..m.n_vertices() {
        let p = m.position(v);
        assert!(m.vertex_geometry(v).normal.dot(&p) > 0.0, "normal of {v} not outward");
    }
}

#[test]
fn engine_rejects_bad_parameters_and_bad_start_states() {
    let mesh = builder::dipyramid(3).unwrap();
    let mut c = EngineConfig::default();
    c.moves.step_size = 0.0;
    assert!(Engine::new(mesh.clone(), (), c).is_err());
    let mut c = EngineConfig::default();
    c.constraints.max_bond = 1.0;
    assert!(Engine::new(mesh.clone(), (), c).is_err());
    let mut c = EngineConfig::default();
    c.constraints.max_bond = 1.8; // above sqrt(3): self-crossing possible
    assert!(Engine::new(mesh.clone(), (), c).is_err());
    // wall above the lowest vertex
    let c = config_with_wall(Some(0.0));
    assert!(Engine::new(mesh.clone(), (), c).is_err());
    // bonds of 1.2 are outside a window [1, 1.1]
    let mut c = EngineConfig::default();
    c.constraints.max_bond = 1.1;
    assert!(Engine::new(mesh.clone(), (), c).is_err());
    // a step that could tunnel through a face (bound 0.383 for l_max = 1.7)
    let mut c = EngineConfig::default();
    c.moves.step_size = 0.39;
    let e = Engine::new(mesh.clone(), (), c).err().expect("tunnelling step refused");
    assert!(e.to_string().contains("step_size"), "{e}");
    c.moves.step_size = 0.38;
    assert!(Engine::new(mesh.clone(), (), c).is_ok());
    // a non-finite spontaneous curvature
    let mut m = mesh;
    m.set_protein(3, Some(f64::NAN));
    assert!(Engine::new(m, (), EngineConfig::default()).is_err());
}

#[test]
fn metropolis_handles_huge_and_non_finite_deltas() {
    let mesh = builder::dipyramid(3).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    for (value, expect) in [
        (1e300, Outcome::Rejected),
        (-1e300, Outcome::Accepted),
        (f64::INFINITY, Outcome::Forbidden),
        (f64::NAN, Outcome::Forbidden),
        (f64::NEG_INFINITY, Outcome::Forbidden),
    ] {
        let term = FnTerm::new(GeometryLevel::None, move |_, _| Delta::energy(value));
        let mut e = Engine::new(mesh.clone(), term, EngineConfig::default()).unwrap();
        let o = e.try_vertex_move(10, vec3(0.01, 0.0, 0.0), &mut rng);
        assert_eq!(o, expect, "delta {value}");
    }
}

#[test]
fn recentering_keeps_height_and_moves_com_to_origin() {
    let mesh = builder::dipyramid(5).unwrap();
    let cfg = EngineConfig {
        recenter_xy_every: 5,
        ..EngineConfig::default()
    };
    let mut e = Engine::new(mesh, (), cfg).unwrap();
    e.rotate_about_z(0.3);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    e.run(5, &mut rng);
    let c = e.mesh().center_of_mass();
    assert!(c.x.abs() < 1e-12 && c.y.abs() < 1e-12);
    e.check_invariants().unwrap();
}

#[test]
fn a_migrating_vesicle_never_leaves_the_cell_list() {
    // Translate far away (the reference's fixed grid would abort at ~55 l_min).
    let mut mesh = builder::dipyramid(4).unwrap();
    mesh.translate(&vec3(1.0e4, -3.0e4, 2.5e3));
    let mut e = Engine::new(mesh, (), EngineConfig::default()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    e.run(20, &mut rng);
    e.check_invariants().unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any sequence of trials keeps every invariant, and rejected or
    /// invalid trials leave the mesh bit-for-bit unchanged.
    #[test]
    fn random_trials_keep_invariants(nshell in 2usize..6, seed in 0u64..1000, trials in 1usize..400) {
        let mesh = builder::dipyramid(nshell).unwrap();
        let wall = builder::dipyramid_bottom(nshell);
        let mut e = Engine::new(mesh, radial_term(), config_with_wall(Some(wall))).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for t in 0..trials {
            let before = e.mesh().clone();
            let o = if t % 2 == 0 {
                let i = uniform_index(&mut rng, e.mesh().n_vertices());
                let d = e.propose_displacement(&mut rng) * 3.0;
                e.try_vertex_move(i, d, &mut rng)
            } else {
                let b = uniform_index(&mut rng, e.mesh().n_bonds());
                e.try_flip(b, &mut rng)
            };
            if o != Outcome::Accepted {
                prop_assert!(e.mesh().same_state(&before));
                prop_assert_eq!(e.mesh().bonds(), before.bonds());
            }
        }
        prop_assert!(e.check_invariants().is_ok(), "{:?}", e.check_invariants());
    }
}

#[test]
fn host_edits_are_validated_and_leave_the_state_consistent() {
    let mesh = builder::dipyramid(4).unwrap();
    let wall = builder::dipyramid_bottom(4);
    let mut e = Engine::new(mesh, radial_term(), config_with_wall(Some(wall))).unwrap();
    // a rigid translation below the wall is refused and changes nothing
    let before = e.mesh().clone();
    assert!(e.translate(vec3(0.0, 0.0, -0.5)).is_err());
    assert!(e.mesh().same_state(&before));
    e.translate(vec3(3.0, -2.0, 0.25)).unwrap();
    e.check_invariants().unwrap();
    // wrong length is an error, not a panic
    assert!(e.set_positions(&before.positions()[..10]).is_err());
    // overlapping positions are refused and rolled back
    let mut bad = e.mesh().positions().to_vec();
    bad[1] = bad[0];
    assert!(e.set_positions(&bad).is_err());
    e.check_invariants().unwrap();
    // protein labels
    e.set_protein(5, Some(1.0)).unwrap();
    assert!(e.mesh().is_protein(5) && e.mesh().spontaneous_curvature(5) == 1.0);
    assert!(e.set_protein(5, Some(f64::NAN)).is_err());
    assert_eq!(
        e.set_protein(10_000, None),
        Err(minicell_core::MeshError::NoSuchVertex {
            vertex: 10_000,
            count: e.mesh().n_vertices()
        })
    );
    // a forced vertex move obeys the constraints but not the energy
    let i = 7;
    let p = e.mesh().position(i);
    assert!(!e.apply_vertex_move(i, vec3(0.0, 0.0, -50.0)));
    assert_eq!(e.mesh().position(i), p);
}
