//! The stability matrix (docs/STABILITY.md), shared by `tests/stability.rs` (short
//! runs, in CI) and `examples/stability_report.rs` (long runs, prints the
//! Markdown table of `docs/STABILITY.md`).
//!
//! A [`Case`] is one scene: a dipyramid (optionally rescaled), proteins,
//! a subset of the five terms, the move and constraint parameters.
//! [`run_case`] runs it for a bounded number of sweeps and, every
//! `check_every` sweeps and at the end, checks
//!
//! * every kernel invariant ([`Engine::check_invariants`]: topology, bond
//!   window, self-avoidance, wall, cell list, cached geometry equal to a
//!   recomputation);
//! * that the surface does not intersect itself (an edge piercing a
//!   triangle it does not touch — the kernel has no such test, MODEL §3.2
//!   argues it is not needed; this checks the argument);
//! * all conservative totals (bending, binding, adhesion) and the
//!   observables (centre of mass, area, volume, total active and shear
//!   force, every cached vertex area / curvature / normal) finite, every
//!   vertex area > 0, the volume > 0, the protein count conserved;
//! * the running sum of accepted conservative deltas equal to
//!   `total(now) − total(start)` recomputed from scratch, within
//!   [`DRIFT_TOL`] relative to the energy scale.
//!
//! It never panics on a failed check: failures are collected in
//! [`Report::problems`] so that the report can still print the row.
#![allow(dead_code)]

use std::collections::HashMap;
use std::time::Instant;

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{builder, vec3, Constraints, EnergyTerm, Engine, EngineConfig, Mesh, MoveParams, Stats, Vec3};

/// The five terms, each optional.
pub type Terms = (
    Option<Bending>,
    Option<Binding>,
    Option<ActiveForce>,
    Option<Adhesion>,
    Option<Shear>,
);

/// Tolerance of the energy bookkeeping: |Σ accepted ΔE − (E(end) − E(start))|
/// must stay below `DRIFT_TOL · max(|E(start)|, |E(end)|, 1)`.
pub const DRIFT_TOL: f64 = 1e-9;

/// Which vertices carry a protein.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Proteins {
    /// No protein.
    None,
    /// This many, placed uniformly at random (MODEL §2.2).
    Count(usize),
    /// Every vertex.
    All,
}

/// One scene of the matrix.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// Short identifier (also the test name's stem).
    pub name: &'static str,
    /// Group of the matrix ("stiff", "geometry", ...).
    pub group: &'static str,
    /// Dipyramid subdivision.
    pub nshell: usize,
    /// Bond length of the initial dipyramid (1.2 = the reference; the mesh
    /// is scaled about the origin).
    pub bond: f64,
    /// Bending rigidity κ (None: no bending term).
    pub kappa: Option<f64>,
    /// Spontaneous curvature of protein vertices.
    pub c0: f64,
    /// Protein placement.
    pub proteins: Proteins,
    /// Binding energy w.
    pub w: Option<f64>,
    /// Active force F.
    pub force: Option<f64>,
    /// Adhesion strength E_ad (cutoff 1, plane at the bottom apex).
    pub adhesion: Option<f64>,
    /// Shear rate a (b = 0, along +x, heights from the bottom apex).
    pub shear: Option<f64>,
    /// Step size s.
    pub step: f64,
    /// Maximal bond length.
    pub max_bond: f64,
    /// Hard wall at the bottom apex (the vesicle starts touching it).
    pub wall: bool,
    /// Flip trials per vertex per sweep (reference: 3; 0 = fixed topology).
    pub flips_per_vertex: f64,
    /// Sweeps of the CI run.
    pub sweeps: u64,
    /// Sweeps of the long run (example / ignored tests).
    pub long_sweeps: u64,
}

/// The reference scene without any term (pure constraints), nshell = 17.
pub const BASE: Case = Case {
    name: "base",
    group: "baseline",
    nshell: 17,
    bond: 1.2,
    kappa: None,
    c0: 1.0,
    proteins: Proteins::None,
    w: None,
    force: None,
    adhesion: None,
    shear: None,
    step: 0.15,
    max_bond: 1.7,
    wall: true,
    flips_per_vertex: 3.0,
    sweeps: 400,
    long_sweeps: 10_000,
};

/// The paper's polar scene (κ = 20, c0 = 1, 50 proteins, w = 1, F = 2,
/// E_ad = 3): the reference point of every stiff case.
pub const PAPER: Case = Case {
    name: "paper_polar",
    group: "baseline",
    kappa: Some(20.0),
    proteins: Proteins::Count(50),
    w: Some(1.0),
    force: Some(2.0),
    adhesion: Some(3.0),
    ..BASE
};

/// The whole matrix.
pub fn matrix() -> Vec<Case> {
    let stiff = |name, c: Case| Case {
        name,
        group: "stiff",
        ..c
    };
    let geo = |name, c: Case| Case {
        name,
        group: "geometry",
        ..c
    };
    vec![
        PAPER,
        Case {
            name: "pure_constraints",
            group: "baseline",
            ..BASE
        },
        Case {
            name: "kappa_0_with_proteins",
            group: "baseline",
            kappa: Some(0.0),
            proteins: Proteins::Count(50),
            ..BASE
        },
        Case {
            name: "kappa_5",
            group: "baseline",
            kappa: Some(5.0),
            ..PAPER
        },
        // --- stiff -------------------------------------------------------
        stiff(
            "kappa_100",
            Case {
                kappa: Some(100.0),
                ..PAPER
            },
        ),
        stiff(
            "kappa_500",
            Case {
                kappa: Some(500.0),
                ..PAPER
            },
        ),
        stiff(
            "kappa_1000",
            Case {
                kappa: Some(1000.0),
                ..PAPER
            },
        ),
        stiff("c0_2", Case { c0: 2.0, ..PAPER }),
        stiff("c0_3", Case { c0: 3.0, ..PAPER }),
        stiff("w_5", Case { w: Some(5.0), ..PAPER }),
        stiff("w_10", Case { w: Some(10.0), ..PAPER }),
        stiff(
            "e_ad_10",
            Case {
                adhesion: Some(10.0),
                ..PAPER
            },
        ),
        stiff(
            "e_ad_20",
            Case {
                adhesion: Some(20.0),
                ..PAPER
            },
        ),
        stiff(
            "f_10",
            Case {
                force: Some(10.0),
                ..PAPER
            },
        ),
        stiff(
            "f_20",
            Case {
                force: Some(20.0),
                ..PAPER
            },
        ),
        stiff(
            "shear_0_05",
            Case {
                shear: Some(0.05),
                ..PAPER
            },
        ),
        stiff(
            "shear_0_2",
            Case {
                shear: Some(0.2),
                ..PAPER
            },
        ),
        stiff(
            "strongest_all",
            Case {
                kappa: Some(1000.0),
                c0: 3.0,
                w: Some(10.0),
                adhesion: Some(20.0),
                force: Some(20.0),
                shear: Some(0.2),
                ..PAPER
            },
        ),
        stiff(
            "strongest_soft_driven",
            Case {
                kappa: Some(20.0),
                c0: 3.0,
                w: Some(10.0),
                adhesion: Some(20.0),
                force: Some(20.0),
                shear: Some(0.2),
                ..PAPER
            },
        ),
        stiff(
            "c0_3_kappa_1000_all_proteins",
            Case {
                kappa: Some(1000.0),
                c0: 3.0,
                proteins: Proteins::All,
                ..PAPER
            },
        ),
        stiff(
            "f_20_all_proteins",
            Case {
                force: Some(20.0),
                proteins: Proteins::All,
                ..PAPER
            },
        ),
        // --- extreme geometry --------------------------------------------
        geo("step_1e_6", Case { step: 1e-6, ..PAPER }),
        geo("step_0_38", Case { step: 0.38, ..PAPER }),
        geo("step_0_38_pure_constraints", Case { step: 0.38, ..BASE }),
        geo(
            "bond_window_1_01_to_1_05",
            Case {
                bond: 1.01,
                max_bond: 1.05,
                ..PAPER
            },
        ),
        geo(
            "bond_window_1_0001_to_1_001",
            Case {
                bond: 1.0001,
                max_bond: 1.001,
                ..PAPER
            },
        ),
        geo(
            "max_bond_1_73",
            Case {
                max_bond: 1.73,
                // the tunnelling bound 2·sqrt(1 − 1.73²/3) = 0.097 caps the step
                step: 0.09,
                ..PAPER
            },
        ),
        geo(
            "step_0_38_pure_constraints_no_flips",
            Case {
                step: 0.38,
                flips_per_vertex: 0.0,
                ..BASE
            },
        ),
        geo(
            "pure_constraints_no_flips",
            Case {
                flips_per_vertex: 0.0,
                ..BASE
            },
        ),
        geo(
            "all_proteins",
            Case {
                proteins: Proteins::All,
                ..PAPER
            },
        ),
        geo(
            "one_protein",
            Case {
                proteins: Proteins::Count(1),
                ..PAPER
            },
        ),
        geo(
            "nshell_1",
            Case {
                nshell: 1,
                proteins: Proteins::Count(1),
                sweeps: 4000,
                long_sweeps: 200_000,
                ..PAPER
            },
        ),
        geo(
            "nshell_2",
            Case {
                nshell: 2,
                proteins: Proteins::Count(2),
                sweeps: 4000,
                long_sweeps: 200_000,
                ..PAPER
            },
        ),
        geo(
            "nshell_3",
            Case {
                nshell: 3,
                proteins: Proteins::Count(3),
                sweeps: 4000,
                long_sweeps: 100_000,
                ..PAPER
            },
        ),
        geo(
            "nshell_140",
            Case {
                nshell: 140,
                proteins: Proteins::Count(3400),
                sweeps: 2,
                long_sweeps: 20,
                ..PAPER
            },
        ),
        geo("no_wall", Case { wall: false, ..PAPER }),
        geo(
            "flattened_by_adhesion",
            Case {
                kappa: Some(1.0),
                adhesion: Some(20.0),
                proteins: Proteins::None,
                force: None,
                w: None,
                ..PAPER
            },
        ),
    ]
}

/// The case with this name.
pub fn case(name: &str) -> Case {
    matrix()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no case {name}"))
}

/// Outcome of one run.
#[derive(Clone, Debug)]
pub struct Report {
    /// The case.
    pub case: Case,
    /// Sweeps run.
    pub sweeps: u64,
    /// Vertex count.
    pub n_vertices: usize,
    /// Move counters.
    pub stats: Stats,
    /// Wall-clock seconds per sweep (checks excluded).
    pub secs_per_sweep: f64,
    /// Conservative total at the start and at the end (from scratch).
    pub e0: f64,
    /// See `e0`.
    pub e1: f64,
    /// The engine's running sum of accepted conservative deltas.
    pub energy_sum: f64,
    /// Largest |running sum − (E(now) − E(start))| seen at a checkpoint.
    pub drift: f64,
    /// `drift / max(|E0|, |E1|, 1)` at that checkpoint.
    pub rel_drift: f64,
    /// Work sum of the non-conservative terms.
    pub work_sum: f64,
    /// Geometry at the end.
    pub shape: Shape,
    /// Geometry at the start.
    pub shape0: Shape,
    /// Failed checks (empty: the case is stable).
    pub problems: Vec<String>,
    /// First checkpoint (sweeps) at which the surface intersected itself.
    pub first_intersection: Option<u64>,
    /// Largest number of piercings seen at a checkpoint.
    pub max_intersections: usize,
}

/// Shape descriptors.
#[derive(Clone, Copy, Debug, Default)]
pub struct Shape {
    /// Total area.
    pub area: f64,
    /// Enclosed volume.
    pub volume: f64,
    /// Centre of mass.
    pub com: Vec3,
    /// Smallest triangle area.
    pub min_tri_area: f64,
    /// Largest interior angle of any triangle, degrees.
    pub max_angle_deg: f64,
    /// Smallest vertex (mixed Voronoi) area.
    pub min_vertex_area: f64,
    /// Largest |C_i|.
    pub max_abs_curvature: f64,
    /// Bond length range.
    pub bond_range: (f64, f64),
    /// Largest vertex degree.
    pub max_degree: usize,
    /// Height of the lowest vertex above the bottom apex's start height.
    pub min_z_gap: f64,
    /// Adhered vertices (if adhesion is on).
    pub n_ad: usize,
    /// |total active force| (with F of the case, or 1 if off).
    pub active_force: f64,
    /// |total shear force| (if shear is on).
    pub shear_force: f64,
    /// Edges piercing a triangle they do not touch.
    pub intersections: usize,
}

/// Builds the engine of a case (the error is the engine's, for cases that
/// must be rejected).
pub fn build(case: &Case, seed: u64) -> Result<(Engine<Terms>, Xoshiro256PlusPlus), String> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut mesh = builder::dipyramid(case.nshell).map_err(|e| e.to_string())?;
    let scale = case.bond / builder::DIPYRAMID_BOND;
    if scale != 1.0 {
        let pos: Vec<Vec3> = mesh.positions().iter().map(|p| p * scale).collect();
        mesh.set_positions_unchecked(&pos);
    }
    let z_ad = mesh.min_z();
    match case.proteins {
        Proteins::None => {}
        Proteins::Count(k) => mesh
            .place_random_proteins(k, case.c0, &mut rng)
            .map_err(|e| e.to_string())?,
        Proteins::All => {
            for i in 0..mesh.n_vertices() {
                mesh.set_protein(i, Some(case.c0));
            }
        }
    }
    let err = |e: minicell::ParamError| e.to_string();
    let terms: Terms = (
        case.kappa.map(Bending::new).transpose().map_err(err)?,
        case.w.map(Binding::new).transpose().map_err(err)?,
        case.force.map(ActiveForce::new).transpose().map_err(err)?,
        case.adhesion
            .map(|e| Adhesion::new(e, z_ad, 1.0))
            .transpose()
            .map_err(err)?,
        case.shear
            .map(|a| Shear::new(a, 0.0, vec3(1.0, 0.0, 0.0), z_ad))
            .transpose()
            .map_err(err)?,
    );
    let config = EngineConfig {
        moves: MoveParams {
            step_size: case.step,
            flips_per_vertex: case.flips_per_vertex,
            ..MoveParams::default()
        },
        constraints: Constraints {
            max_bond: case.max_bond,
            wall: case.wall.then_some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    let e = Engine::new(mesh, terms, config).map_err(|e| e.to_string())?;
    Ok((e, rng))
}

/// Conservative total recomputed from scratch (0 without conservative terms).
pub fn conservative_total(e: &Engine<Terms>) -> f64 {
    let mut m = e.mesh().clone();
    m.refresh_geometry();
    e.terms().total(&m).unwrap_or(0.0)
}

fn angle_deg(cot: f64) -> f64 {
    // interior angle θ ∈ (0, π) with cot θ = cot
    (std::f64::consts::FRAC_PI_2 - cot.atan()).to_degrees()
}

/// Shape descriptors of the engine's current state.
pub fn shape(e: &Engine<Terms>, z_start: f64) -> Shape {
    let m = e.mesh();
    let t = e.terms();
    let mut s = Shape {
        area: m.total_area(),
        volume: m.volume(),
        com: m.center_of_mass(),
        min_tri_area: f64::INFINITY,
        min_vertex_area: f64::INFINITY,
        bond_range: m.bond_length_range(),
        min_z_gap: m.min_z() - z_start,
        ..Shape::default()
    };
    for k in 0..m.n_triangles() {
        let g = m.triangle_geometry(k);
        s.min_tri_area = s.min_tri_area.min(g.area);
        for c in m.triangle_cotangents(k) {
            s.max_angle_deg = s.max_angle_deg.max(angle_deg(c));
        }
    }
    for i in 0..m.n_vertices() {
        let g = m.vertex_geometry(i);
        s.min_vertex_area = s.min_vertex_area.min(g.area);
        s.max_abs_curvature = s.max_abs_curvature.max(g.curvature.abs());
        s.max_degree = s.max_degree.max(m.degree(i));
    }
    if let Some(a) = &t.3 {
        s.n_ad = a.adhered_count(m);
    }
    let af = t.2.unwrap_or_else(|| ActiveForce::new(1.0).unwrap());
    s.active_force = af.total_force(m).norm();
    if let Some(sh) = &t.4 {
        s.shear_force = sh.total_force(m).norm();
    }
    s.intersections = self_intersections(m);
    s
}

/// Signed volume of the tetrahedron (a, b, c, d), times 6.
fn orient(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> f64 {
    (b - a).cross(&(c - a)).dot(&(d - a))
}

/// Below this |6 × signed volume| (lengths are O(1)) an orientation counts
/// as zero: coplanar neighbours on a flat face are not intersections.
const ORIENT_EPS: f64 = 1e-9;

/// True if the segment pq properly pierces the triangle abc: p and q strictly
/// on opposite sides of its plane and the crossing point strictly inside.
/// Coplanar and touching configurations count as no intersection.
pub fn segment_hits_triangle(p: &Vec3, q: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
    let dp = orient(a, b, c, p);
    let dq = orient(a, b, c, q);
    if !((dp > ORIENT_EPS && dq < -ORIENT_EPS) || (dp < -ORIENT_EPS && dq > ORIENT_EPS)) {
        return false;
    }
    let s = [orient(p, q, a, b), orient(p, q, b, c), orient(p, q, c, a)];
    s.iter().all(|&x| x > ORIENT_EPS) || s.iter().all(|&x| x < -ORIENT_EPS)
}

/// Number of (bond, triangle) pairs where the bond pierces a triangle that
/// contains neither of its endpoints: 0 for an embedded surface. Triangle
/// centroids are hashed in cubes of side `max(2, 1.08 L)` (L: the longest
/// bond): a piercing bond has its midpoint within `L/2 + L/√3 < 1.08 L` of
/// the centroid, so the 27 cubes around the midpoint hold every candidate.
pub fn self_intersections(m: &Mesh) -> usize {
    let pos = m.positions();
    let tris = m.triangles();
    let side = (1.08 * m.bond_length_range().1).max(2.0);
    let key = |p: &Vec3| {
        [
            (p.x / side).floor() as i64,
            (p.y / side).floor() as i64,
            (p.z / side).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (t, c) in tris.iter().enumerate() {
        let g = (pos[c[0] as usize] + pos[c[1] as usize] + pos[c[2] as usize]) / 3.0;
        grid.entry(key(&g)).or_default().push(t as u32);
    }
    let mut hits = 0;
    for b in m.bonds() {
        let (u, v) = (b[0], b[1]);
        let (p, q) = (&pos[u as usize], &pos[v as usize]);
        let k = key(&((p + q) * 0.5));
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                        continue;
                    };
                    for &t in list {
                        let c = tris[t as usize];
                        if c.contains(&u) || c.contains(&v) {
                            continue;
                        }
                        let (a, bb, cc) = (&pos[c[0] as usize], &pos[c[1] as usize], &pos[c[2] as usize]);
                        if segment_hits_triangle(p, q, a, bb, cc) {
                            hits += 1;
                        }
                    }
                }
            }
        }
    }
    hits
}

/// The finiteness / sign checks of one state; appends failures to `out`.
fn check_state(e: &Engine<Terms>, s: &Shape, n_c: usize, at: u64, out: &mut Vec<String>) {
    let mut fail = |msg: String| out.push(format!("after {at} sweeps: {msg}"));
    if let Err(err) = e.check_invariants() {
        fail(format!("invariant: {err}"));
    }
    let m = e.mesh();
    e.terms().for_each_total(m, &mut |name, x| {
        if !x.is_finite() {
            fail(format!("{name} total = {x}"));
        }
    });
    let obs = [
        ("area", s.area),
        ("volume", s.volume),
        ("com.x", s.com.x),
        ("com.y", s.com.y),
        ("com.z", s.com.z),
        ("|F_act|", s.active_force),
        ("|F_shear|", s.shear_force),
        ("work_sum", e.work_sum()),
        ("energy_sum", e.energy_sum()),
    ];
    for (name, x) in obs {
        if !x.is_finite() {
            fail(format!("observable {name} = {x}"));
        }
    }
    for i in 0..m.n_vertices() {
        let g = m.vertex_geometry(i);
        if !(g.area > 0.0 && g.curvature.is_finite() && g.normal.iter().all(|c| c.is_finite())) {
            fail(format!(
                "vertex {i}: area {}, curvature {}, normal {:?}",
                g.area, g.curvature, g.normal
            ));
            break;
        }
    }
    if !(s.volume > 0.0) {
        fail(format!("volume {} is not positive", s.volume));
    }
    if m.n_proteins() != n_c {
        fail(format!("protein count {} != {n_c}", m.n_proteins()));
    }
}

/// Runs `case` for `sweeps` sweeps, checking every `check_every` sweeps.
pub fn run_case(case: &Case, sweeps: u64, check_every: u64, seed: u64) -> Report {
    let (mut e, mut rng) = match build(case, seed) {
        Ok(x) => x,
        Err(err) => panic!("case {} could not be built: {err}", case.name),
    };
    let z_start = e.mesh().min_z();
    let n_c = e.mesh().n_proteins();
    let e0 = conservative_total(&e);
    let shape0 = shape(&e, z_start);
    let mut problems = Vec::new();
    check_state(&e, &shape0, n_c, 0, &mut problems);
    let (mut drift, mut rel_drift) = (0.0f64, 0.0f64);
    let mut secs = 0.0;
    let mut done = 0;
    let mut last = shape0;
    let mut e1 = e0;
    let mut first_intersection = (shape0.intersections > 0).then_some(0);
    let mut max_intersections = shape0.intersections;
    while done < sweeps && problems.is_empty() {
        let k = check_every.max(1).min(sweeps - done);
        let t = Instant::now();
        e.run(k, &mut rng);
        secs += t.elapsed().as_secs_f64();
        done += k;
        last = shape(&e, z_start);
        check_state(&e, &last, n_c, done, &mut problems);
        if last.intersections > 0 && first_intersection.is_none() {
            first_intersection = Some(done);
        }
        max_intersections = max_intersections.max(last.intersections);
        e1 = conservative_total(&e);
        let d = (e.energy_sum() - (e1 - e0)).abs();
        let scale = e0.abs().max(e1.abs()).max(1.0);
        if !(d <= DRIFT_TOL * scale) {
            problems.push(format!(
                "after {done} sweeps: running sum {} vs E(now) − E(start) = {} (|diff| {d:e} > {DRIFT_TOL:e} · {scale})",
                e.energy_sum(),
                e1 - e0
            ));
        }
        if d.is_finite() && d >= drift {
            drift = d;
            rel_drift = d / scale;
        }
    }
    Report {
        case: *case,
        sweeps: done,
        n_vertices: e.mesh().n_vertices(),
        stats: *e.stats(),
        secs_per_sweep: secs / done.max(1) as f64,
        e0,
        e1,
        energy_sum: e.energy_sum(),
        drift,
        rel_drift,
        work_sum: e.work_sum(),
        shape: last,
        shape0,
        problems,
        first_intersection,
        max_intersections,
    }
}

impl Report {
    /// One line for test output.
    pub fn summary(&self) -> String {
        let s = &self.stats;
        format!(
            "{}: N={} {} sweeps, {:.2} ms/sweep; vertex acc {:.4} (invalid {:.4}, forbidden {}), \
             flip acc {:.4} (invalid {:.4}, cap {}); E {:.4e} -> {:.4e}, drift {:.1e} (rel {:.1e}); \
             area {:.1} -> {:.1}, volume {:.1} -> {:.1}, max angle {:.1}°, min A_i {:.3}, bonds [{:.4}, {:.4}], \
             deg ≤ {}, N_ad {}, self-intersection {}",
            self.case.name,
            self.n_vertices,
            self.sweeps,
            self.secs_per_sweep * 1e3,
            s.vertex.acceptance(),
            frac(s.vertex.invalid, s.vertex.attempted),
            s.vertex.forbidden,
            s.flip.acceptance(),
            frac(s.flip.invalid, s.flip.attempted),
            s.flip_degree_cap,
            self.e0,
            self.e1,
            self.drift,
            self.rel_drift,
            self.shape0.area,
            self.shape.area,
            self.shape0.volume,
            self.shape.volume,
            self.shape.max_angle_deg,
            self.shape.min_vertex_area,
            self.shape.bond_range.0,
            self.shape.bond_range.1,
            self.shape.max_degree,
            self.shape.n_ad,
            match self.first_intersection {
                None => "none".to_string(),
                Some(at) => format!("from sweep {at} (max {} piercings)", self.max_intersections),
            },
        )
    }

    /// Panics if the surface ever intersected itself.
    pub fn assert_embedded(&self) {
        println!("{}", self.summary());
        if let Some(at) = self.first_intersection {
            panic!(
                "case {}: the surface intersects itself after {at} sweeps (up to {} bond/triangle piercings)",
                self.case.name, self.max_intersections
            );
        }
    }

    /// Panics with the problems, if any (self-intersection is reported
    /// separately, see [`Report::assert_embedded`]).
    pub fn assert_stable(&self) {
        println!("{}", self.summary());
        assert!(
            self.problems.is_empty(),
            "case {} is not stable:\n{}",
            self.case.name,
            self.problems.join("\n")
        );
    }
}

/// `a / b` (0 when b = 0).
pub fn frac(a: u64, b: u64) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// Markdown rows of the stability table (header included).
pub fn markdown_table(reports: &[Report]) -> String {
    let mut s = String::from(
        "| case | N | sweeps | vertex acc. (invalid) | flip acc. (invalid, cap) | invariants | self-intersection | \
         energy drift abs (rel) | max angle | min A_i | ms/sweep |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in reports {
        let st = &r.stats;
        s += &format!(
            "| `{}` | {} | {} | {:.3} ({:.3}) | {:.4} ({:.3}, {}) | {} | {} | {:.1e} ({:.0e}) | {:.1}° | {:.3} | {:.2} |\n",
            r.case.name,
            r.n_vertices,
            r.sweeps,
            st.vertex.acceptance(),
            frac(st.vertex.invalid, st.vertex.attempted),
            st.flip.acceptance(),
            frac(st.flip.invalid, st.flip.attempted),
            st.flip_degree_cap,
            if r.problems.is_empty() {
                "ok".to_string()
            } else {
                format!("**FAIL** ({})", r.problems.len())
            },
            match r.first_intersection {
                None => "none".to_string(),
                Some(at) => format!("**from sweep {at}**"),
            },
            r.drift,
            r.rel_drift,
            r.shape.max_angle_deg,
            r.shape.min_vertex_area,
            r.secs_per_sweep * 1e3,
        );
    }
    s
}

/// A 6-vertex octahedron: apexes `(0, 0, ±apex)` and the equator square
/// `(±h, ±h, 0)` (equator bonds of length `2h`, apex–apex distance
/// `2 apex`, not bonded).
pub fn octahedron(h: f64, apex: f64) -> Mesh {
    let pos = [
        vec3(0.0, 0.0, apex),
        vec3(0.0, 0.0, -apex),
        vec3(h, h, 0.0),
        vec3(-h, h, 0.0),
        vec3(-h, -h, 0.0),
        vec3(h, -h, 0.0),
    ];
    let tris = [
        [0, 2, 3],
        [0, 3, 4],
        [0, 4, 5],
        [0, 5, 2],
        [1, 3, 2],
        [1, 4, 3],
        [1, 5, 4],
        [1, 2, 5],
    ];
    Mesh::from_triangles(&pos, &tris).expect("octahedron")
}
