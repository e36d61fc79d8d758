//! The phenotype stage (MODEL.md §2.4 steps 1–4): from the dipyramid with
//! the group's proteins (seeded as its aggregate, see [`crate::placement`],
//! or random) at the group's (E_ad, F, ρ), without shear, run block by
//! block (a block is [`CHECK_EVERY_FRAMES`] frames) until the phenotype
//! criterion of [`criteria`] holds or the maximum number of
//! sweeps is reached; orient the final state and save it as
//! `phenotypes/seed-K.vtu` with `phenotypes/seed-K.json`.
//!
//! Each seed is an ordinary `minicell run` in `phenotypes/seed-K/`
//! (scene `phenotypes/seed-K.toml`), driven with `--stop-after` block by
//! block and continued with `resume`, so an interrupted phenotype stage
//! continues where it stopped, bit for bit.
//!
//! **The seeded pancake starts from a spread vesicle** (a stated deviation
//! from the paper's protocol, docs/REPRODUCTION.md). A ring of proteins on
//! the dipyramid broke up within ~30 τ, and from random proteins the
//! vesicle was still a dome with ~45 small clusters after 8.5 × 10⁵
//! sweeps. So the seeded pancake is made in two runs: a protein-free
//! vesicle spreads for [`PRESPREAD_SWEEPS`] sweeps at E_ad =
//! [`PRESPREAD_ADHESION`] (`phenotypes/seed-K-prespread/`), the N_c
//! vertices nearest to the plane [`RIM_RING_HEIGHT`] above its lowest
//! vertex — its contact line — get the proteins (`seed-K-start.vtu`), and
//! the phenotype run continues from there at the group's own E_ad and F.
//! Its criterion needs every protein's position ([`criteria::RimData`]),
//! which the frame files do not hold: at the end of every block it is
//! measured on the checkpoint and appended to `seed-K-rim.csv`, and a
//! block's frames are judged only once its measure is there, so that an
//! interrupted stage decides as the uninterrupted one does.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use minicell::{builder, Mesh, Vec3};
use serde::{Deserialize, Serialize};

use super::criteria::{self, Evaluation, FrameData, FrameMetrics, Phenotype, RimData, Tracker, CHECK_EVERY_FRAMES};
use super::csvtail::CsvTail;
use super::groups::{self, Group};
use super::Plan;
use crate::checkpoint;
use crate::error::{Error, Result};
use crate::observables::{self, ClusterRow, Observables};
use crate::run::{self, RunEnd, RunOptions};
use crate::sweep::derive_seed;
use minicell_scene::placement::{self, Placement};

/// Snapshot cadence of the phenotype run, in frames.
pub const PHENOTYPE_SNAPSHOT_EVERY: u64 = 100;

/// Seeded pancake: the default sweeps (`--prespread-sweeps`) of the
/// protein-free spreading run before the proteins are placed (75 τ; the adhered area had reached ~570 l_min² of
/// the vesicle's ~2190 and was still growing slowly).
pub const PRESPREAD_SWEEPS: u64 = 150_000;

/// Seeded pancake: the adhesion strength of that run (the polar group's
/// E_ad, under which a vesicle spreads within 10⁵ sweeps; at the pancake's
/// own 0.5 it hardly spreads).
pub const PRESPREAD_ADHESION: f64 = 3.0;

/// Seeded pancake: the proteins go to the vertices nearest the plane this
/// high above the lowest vertex of the spread vesicle (the adhered layer
/// lies within the adhesion cutoff of 1; this is the row just above it).
pub const RIM_RING_HEIGHT: f64 = 1.5;

/// How a phenotype is oriented before it is saved (MODEL.md §2.4 step 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Orientation {
    /// No rotation.
    None,
    /// The x–y total active force along +x.
    Polarity,
    /// The body axis (gyration tensor) along x.
    BodyAxis,
}

/// The phenotype of a group (`None` for Fig. S1).
pub fn phenotype_of(group: Group) -> Option<Phenotype> {
    match group {
        Group::Polar => Some(Phenotype::PolarCrescent),
        Group::TwoArc => Some(Phenotype::TwoArc),
        Group::WeaklySpread => Some(Phenotype::WeaklySpread),
        Group::Pancake => Some(Phenotype::Pancake),
        Group::FigS1 => None,
    }
}

/// How a group's phenotype is oriented.
pub fn orientation_of(group: Group) -> Orientation {
    match group {
        Group::Polar => Orientation::Polarity,
        Group::TwoArc => Orientation::BodyAxis,
        _ => Orientation::None,
    }
}

/// `phenotypes/seed-K.json`: what made a phenotype snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhenotypeRecord {
    /// The group.
    pub group: String,
    /// Seed index K.
    pub seed_index: usize,
    /// The phenotype run's seed.
    pub seed: u64,
    /// The snapshot file (next to this JSON).
    pub vtu: String,
    /// Dipyramid subdivision of the initial mesh.
    pub nshell: usize,
    /// Vertices.
    pub n_vertices: usize,
    /// Proteins N_c.
    pub n_proteins: usize,
    /// Substrate height z_ad (the shear runs must use the same).
    pub substrate_height: f64,
    /// E_ad.
    pub adhesion_strength: f64,
    /// F.
    pub active_force: f64,
    /// Sweeps per frame.
    pub frame_sweeps: u64,
    /// The criterion could not hold before this many sweeps.
    pub min_sweeps: u64,
    /// The run stopped at this many sweeps at the latest.
    pub max_sweeps: u64,
    /// Sweeps done (the snapshot's age).
    pub sweeps: u64,
    /// The phenotype criterion held at the end.
    pub formed: bool,
    /// Protein-exchange trials per vertex per sweep during the phenotype run.
    pub exchange_rate: f64,
    /// Whether the exchange move was used (rate > 0).
    pub exchange_used: bool,
    /// The phenotype.
    pub phenotype: Phenotype,
    /// The criterion in words.
    pub criterion: String,
    /// The criterion's state at the end (quantities, streak, window tests).
    pub evaluation: Evaluation,
    /// The thresholds in force.
    pub thresholds: serde_json::Value,
    /// The rotation applied before saving.
    pub orientation: Orientation,
    /// Its angle (radians, about z through the CoM).
    pub rotation_rad: f64,
    /// The phenotype run's scene (TOML).
    pub scene: String,
    /// Wall time of the phenotype run, all calls together (s).
    pub wall_time_s: f64,
    /// Crate version that wrote it.
    pub minicell_version: String,
    /// Git commit of that build.
    pub git_hash: String,
    /// The protein-free spreading run before the phenotype run, if the
    /// phenotype started from one (the seeded pancake).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prespread: Option<Prespread>,
}

/// The spreading run a seeded pancake starts from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prespread {
    /// Its sweeps.
    pub sweeps: u64,
    /// Its E_ad (no proteins, no active force).
    pub adhesion_strength: f64,
    /// The proteins' plane above the lowest vertex of its final state.
    pub ring_height: f64,
    /// Its scene (TOML).
    pub scene: String,
}

impl PhenotypeRecord {
    /// Reads `path`, naming it in errors.
    pub fn read(path: &Path) -> Result<PhenotypeRecord> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", &e))?;
        serde_json::from_str(&text).map_err(|e| {
            Error::input(format!(
                "{}: not a phenotype record written by `minicell reproduce --stage phenotype`: {e}",
                path.display()
            ))
        })
    }
}

/// Whether seed K's phenotype run starts from a spread vesicle (the seeded
/// pancake, module docs).
fn prespread(plan: &Plan) -> bool {
    plan.seeded && plan.group == Group::Pancake
}

/// `phenotypes/seed-K-prespread.toml`, its run directory, the start mesh
/// `seed-K-start.vtu` and the rim measures `seed-K-rim.csv`.
fn prespread_paths(dir: &Path, k: usize) -> (PathBuf, PathBuf, PathBuf, PathBuf) {
    let p = dir.join("phenotypes");
    (
        p.join(format!("seed-{k}-prespread.toml")),
        p.join(format!("seed-{k}-prespread")),
        p.join(format!("seed-{k}-start.vtu")),
        p.join(format!("seed-{k}-rim.csv")),
    )
}

/// The scene of seed K's spreading run (seeded pancake).
fn prespread_text(plan: &Plan, k: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# minicell reproduce {}: spreading run before the phenotype stage, seed index {k} (no proteins, no shear)",
        plan.group.name()
    );
    let _ = writeln!(
        s,
        "description = \"{}: protein-free spreading at E_ad = {PRESPREAD_ADHESION}, the start of the seeded phenotype\"",
        plan.group.title()
    );
    let _ = writeln!(s, "seed = {}\n", derive_seed(plan.phenotype_seed(k), 1));
    let _ = writeln!(s, "[mesh]\nnshell = {}\n", plan.nshell);
    let _ = writeln!(s, "[proteins]\ncount = 0\n");
    let _ = writeln!(s, "[substrate]\nheight = {:?}\n", plan.substrate_height());
    physics(&mut s, 0.0, PRESPREAD_ADHESION);
    moves(&mut s, 0.0);
    let _ = writeln!(
        s,
        "[run]\nsweeps = {}\nframe_sweeps = {}\nsnapshot_every = {PHENOTYPE_SNAPSHOT_EVERY}",
        plan.prespread_sweeps, plan.frame_sweeps
    );
    s
}

/// Runs (or finishes) seed K's spreading run and writes the start mesh
/// with the proteins on its contact line; `Ok(false)` if interrupted.
fn form_start(plan: &Plan, k: usize, bar: &ProgressBar) -> Result<bool> {
    let (scene_path, run_dir, start, _) = prespread_paths(&plan.dir, k);
    let text = prespread_text(plan, k);
    let ck = run_dir.join("checkpoint");
    if start.exists() || ck.exists() {
        let have = std::fs::read_to_string(run_dir.join("scene.toml")).unwrap_or_default();
        if have != text {
            return Err(Error::input(format!(
                "{}: holds a spreading run of other options (allowed: the same options, a new -o DIR, or --force)",
                run_dir.display()
            )));
        }
    }
    if start.exists() {
        return Ok(true);
    }
    let opts = RunOptions {
        force: true,
        check_invariants: false,
        stop_after: None,
        quiet: true,
        progress: Some(bar.clone()),
        label: Some(format!("{} spreading seed-{k}", plan.group.name())),
        threads: None,
    };
    let end = if ck.exists() {
        run::resume(&run_dir, &opts)?
    } else {
        checkpoint::write_atomic(&scene_path, text.as_bytes())?;
        run::run_text(&scene_path, &text, &run_dir, &opts)?
    };
    match end {
        RunEnd::Finished => {}
        RunEnd::Interrupted(_) => return Ok(false),
        RunEnd::Stopped(s) => {
            return Err(Error::runtime(format!(
                "{}: the spreading run stopped at sweep {s} before its end",
                run_dir.display()
            )))
        }
    }
    let (mut mesh, sweeps) = checkpoint_mesh(&ck)?;
    let nc = groups::scaled_proteins(plan.group.proteins(), plan.n_vertices);
    let ring = Placement::Ring {
        height: RIM_RING_HEIGHT,
    };
    for v in placement::seeded_vertices(&mesh, nc, &ring).unwrap_or_default() {
        mesh.set_protein(v, Some(groups::C0));
    }
    checkpoint::write_atomic(&start, phenotype_vtu(&mesh, sweeps, plan.phenotype_seed(k)).as_bytes())?;
    Ok(true)
}

/// The mesh of the run state in `ck` and its sweep count.
fn checkpoint_mesh(ck: &Path) -> Result<(Mesh, u64)> {
    let st = checkpoint::read(ck)?;
    let mesh = Mesh::from_data(st.engine.mesh)
        .map_err(|e| Error::runtime(format!("{}: cannot rebuild the mesh: {e}", ck.display())))?;
    Ok((mesh, st.engine.sweeps))
}

/// Measures the rim of the state in `ck` and adds it to `rim_csv` (header
/// first) unless its sweep is there already. The file is rewritten whole
/// and atomically: a process killed while writing leaves the old file, not
/// a torn last line.
fn record_rim(ck: &Path, rim_csv: &Path, last: Option<u64>) -> Result<Option<u64>> {
    let (mesh, sweep) = checkpoint_mesh(ck)?;
    if last.is_some_and(|l| l >= sweep) {
        return Ok(last);
    }
    let r = RimData::measure(sweep, mesh.positions(), |i| mesh.is_protein(i));
    let mut text = match std::fs::read_to_string(rim_csv) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => "sweep,rim_fraction,max_gap_deg,radius,height\n".into(),
        Err(e) => return Err(Error::io(rim_csv, "read", &e)),
    };
    // shortest round-trip text: a value read back has the same bits
    let _ = writeln!(
        text,
        "{},{},{},{},{}",
        r.sweep, r.rim_fraction, r.max_gap_deg, r.radius, r.height
    );
    checkpoint::write_atomic(rim_csv, text.as_bytes())?;
    Ok(Some(sweep))
}

/// `phenotypes/seed-K.vtu`, `.json`, `.toml` and the run directory `seed-K/`.
pub fn paths(dir: &Path, k: usize) -> (PathBuf, PathBuf, PathBuf, PathBuf) {
    let p = dir.join("phenotypes");
    (
        p.join(format!("seed-{k}.vtu")),
        p.join(format!("seed-{k}.json")),
        p.join(format!("seed-{k}.toml")),
        p.join(format!("seed-{k}")),
    )
}

/// The scene text of seed K's phenotype run.
pub fn scene_text(plan: &Plan, k: usize) -> String {
    let g = plan.group;
    let nc = groups::scaled_proteins(g.proteins(), plan.n_vertices);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# minicell reproduce {}: phenotype stage, seed index {k} (MODEL.md §2.4 step 2: no shear)",
        g.name()
    );
    let _ = writeln!(
        s,
        "description = \"{}: phenotype, E_ad = {}, F = {}, N_c = {nc}, no shear\"",
        g.title(),
        g.adhesion(),
        g.active_force()
    );
    let _ = writeln!(s, "seed = {}\n", plan.phenotype_seed(k));
    if prespread(plan) {
        let _ = writeln!(
            s,
            "[mesh]\n# the spread vesicle of seed-{k}-prespread/ with {nc} proteins on its contact line\ninput = \"seed-{k}-start.vtu\"\n"
        );
    } else {
        let _ = writeln!(s, "[mesh]\nnshell = {}\n", plan.nshell);
        let placement = if plan.seeded { g.seeded_placement() } else { "" };
        let _ = writeln!(
            s,
            "[proteins]\ncount = {nc}\nspontaneous_curvature = {:?}\n{placement}",
            groups::C0
        );
    }
    let _ = writeln!(s, "[substrate]\nheight = {:?}\n", plan.substrate_height());
    physics(&mut s, g.active_force(), g.adhesion());
    moves(&mut s, plan.exchange);
    let _ = writeln!(
        s,
        "[run]\nsweeps = {}\nframe_sweeps = {}\nsnapshot_every = {PHENOTYPE_SNAPSHOT_EVERY}",
        plan.phenotype_max_sweeps, plan.frame_sweeps
    );
    s
}

/// `[physics]` without shear.
pub(super) fn physics(s: &mut String, force: f64, adhesion: f64) {
    let _ = writeln!(
        s,
        "[physics]\nbending_rigidity = {:?}\nbinding_energy = {:?}\nactive_force = {force:?}\nadhesion_strength = {adhesion:?}\nadhesion_cutoff = {:?}",
        groups::KAPPA,
        groups::BINDING,
        groups::ADHESION_CUTOFF
    );
}

/// `[moves]` with the given exchange rate.
pub(super) fn moves(s: &mut String, exchange: f64) {
    let _ = writeln!(
        s,
        "\n[moves]\nstep_size = {:?}\nmax_bond_length = {:?}\nprotein_exchanges_per_vertex = {exchange:?}\n",
        groups::STEP_SIZE,
        groups::MAX_BOND
    );
}

/// Σ n̂_out over the protein vertices (the direction of the total active force).
pub fn polarity(mesh: &Mesh) -> Vec3 {
    let mut s = Vec3::zeros();
    for i in 0..mesh.n_vertices() {
        if mesh.is_protein(i) {
            s += mesh.vertex_geometry(i).normal;
        }
    }
    s
}

/// Rotates `mesh` about z through its CoM as `how` says; returns the angle.
/// A polarity (or body axis) with no x–y component leaves it unrotated.
pub fn orient(mesh: &mut Mesh, how: Orientation) -> f64 {
    let angle = match how {
        Orientation::None => return 0.0,
        Orientation::Polarity => {
            let p = polarity(mesh);
            if p.x == 0.0 && p.y == 0.0 {
                return 0.0;
            }
            -p.y.atan2(p.x)
        }
        Orientation::BodyAxis => {
            let a = observables::body_axis(mesh.positions()).axis;
            -a[1].atan2(a[0])
        }
    };
    let c = mesh.center_of_mass();
    mesh.rotate_about_z(angle, c.x, c.y);
    angle
}

/// A small VTU of a phenotype: positions (shortest round-trip text, so
/// they read back bit for bit), triangles, `spontaneous_curvature`,
/// `protein`, `cluster_id`, and the sweep count as field data.
pub fn phenotype_vtu(mesh: &Mesh, sweep: u64, seed: u64) -> String {
    let n = mesh.n_vertices();
    let nt = mesh.n_triangles();
    let cl = observables::clusters(mesh);
    let mut s = String::with_capacity(120 * n);
    s.push_str("<?xml version=\"1.0\"?>\n");
    let _ = writeln!(
        s,
        "<!-- minicell {} (git {}) phenotype snapshot, seed {seed}, sweep {sweep} -->",
        env!("CARGO_PKG_VERSION"),
        crate::GIT_HASH
    );
    s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    <FieldData>\n");
    let _ = writeln!(
        s,
        "      <DataArray type=\"UInt64\" Name=\"sweep\" NumberOfTuples=\"1\" format=\"ascii\">{sweep}</DataArray>"
    );
    s.push_str("    </FieldData>\n");
    let _ = writeln!(s, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{nt}\">");
    s.push_str("      <PointData Scalars=\"spontaneous_curvature\">\n");
    let list = |s: &mut String, ty: &str, name: &str, items: Vec<String>| {
        let _ = writeln!(s, "        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">");
        for chunk in items.chunks(12) {
            let _ = writeln!(s, "          {}", chunk.join(" "));
        }
        s.push_str("        </DataArray>\n");
    };
    list(
        &mut s,
        "Float64",
        "spontaneous_curvature",
        (0..n).map(|i| format!("{}", mesh.spontaneous_curvature(i))).collect(),
    );
    list(
        &mut s,
        "UInt8",
        "protein",
        (0..n).map(|i| (mesh.is_protein(i) as u8).to_string()).collect(),
    );
    list(
        &mut s,
        "Int32",
        "cluster_id",
        cl.id.iter().map(|c| c.to_string()).collect(),
    );
    s.push_str("      </PointData>\n      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in mesh.positions() {
        let _ = writeln!(s, "          {} {} {}", p.x, p.y, p.z);
    }
    s.push_str("        </DataArray>\n      </Points>\n      <Cells>\n");
    list(
        &mut s,
        "Int64",
        "connectivity",
        mesh.triangles()
            .iter()
            .map(|t| format!("{} {} {}", t[0], t[1], t[2]))
            .collect(),
    );
    list(
        &mut s,
        "Int64",
        "offsets",
        (1..=nt).map(|k| (3 * k).to_string()).collect(),
    );
    list(&mut s, "UInt8", "types", (0..nt).map(|_| "5".to_string()).collect());
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// Reads the new frames of a run directory into the tracker.
struct FrameReader {
    obs: CsvTail,
    clusters: CsvTail,
    /// The rim measures, for a phenotype that needs them.
    rim: Option<CsvTail>,
    rims: Vec<RimData>,
    pending: HashMap<u64, Vec<ClusterRow>>,
    pending_obs: std::collections::VecDeque<Observables>,
    force: f64,
}

impl FrameReader {
    /// `rim`: the run's rim measures (pancake), without which its frames
    /// are held back.
    fn new(run_dir: &Path, force: f64, rim: Option<&Path>) -> FrameReader {
        FrameReader {
            obs: CsvTail::new(&run_dir.join("observables.csv")),
            clusters: CsvTail::new(&run_dir.join("clusters.csv")),
            rim: rim.map(CsvTail::new),
            rims: Vec::new(),
            pending: HashMap::new(),
            pending_obs: Default::default(),
            force,
        }
    }

    /// Feeds every frame whose observables and cluster rows are both on
    /// disk (and, where rim measures are needed, that of its block).
    fn feed(&mut self, t: &mut Tracker) -> Result<()> {
        self.pending_obs.extend(self.obs.read_new::<Observables>()?);
        for r in self.clusters.read_new::<ClusterRow>()? {
            self.pending.entry(r.frame).or_default().push(r);
        }
        if let Some(tail) = &mut self.rim {
            self.rims.extend(tail.read_new::<RimData>()?);
        }
        // a frame's rows are written before the next frame's; everything but
        // possibly the very last frame is complete once the next one appears,
        // and a block ends with a checkpoint written after both files.
        while let Some(o) = self.pending_obs.front() {
            // the first measure at or after the frame: its block's end
            let rim = match &self.rim {
                None => None,
                Some(_) => match self.rims.iter().find(|r| r.sweep >= o.sweep) {
                    Some(r) => Some(*r),
                    None => break,
                },
            };
            let o = self.pending_obs.pop_front().expect("a front element");
            let cl = self.pending.remove(&o.frame).unwrap_or_default();
            let mut f = FrameData::from_rows(&o, &cl, self.force);
            f.rim = rim;
            t.push(f);
        }
        Ok(())
    }
}

/// Per-frame series of a phenotype run (for the plots): time (τ), per-frame
/// quantities and whether the per-frame test passed.
#[derive(Clone, Debug, Default)]
pub struct PhenotypeSeries {
    /// Frame times in τ.
    pub time_tau: Vec<f64>,
    /// Per-frame quantities.
    pub metrics: Vec<FrameMetrics>,
    /// Per-frame test results.
    pub passed: Vec<bool>,
}

/// Reads the per-frame series of seed K's phenotype run (empty if absent).
pub fn series(plan: &Plan, k: usize) -> Result<PhenotypeSeries> {
    let Some(kind) = phenotype_of(plan.group) else {
        return Ok(PhenotypeSeries::default());
    };
    let (_, _, _, run_dir) = paths(&plan.dir, k);
    let mut t = Tracker::new(kind, plan.phenotype_min_sweeps, criteria::STREAK_FRAMES);
    let rim = rim_path(plan, k);
    FrameReader::new(&run_dir, plan.group.active_force(), rim.as_deref()).feed(&mut t)?;
    let tau = crate::scene::SWEEPS_PER_TAU as f64;
    Ok(PhenotypeSeries {
        time_tau: t.frames().iter().map(|f| f.sweep as f64 / tau).collect(),
        metrics: t.metrics().to_vec(),
        passed: t.passed().to_vec(),
    })
}

/// Where seed K's rim measures go (`None`: its phenotype needs none).
fn rim_path(plan: &Plan, k: usize) -> Option<PathBuf> {
    (phenotype_of(plan.group) == Some(Phenotype::Pancake)).then(|| prespread_paths(&plan.dir, k).3)
}

fn wall_time(run_dir: &Path) -> f64 {
    std::fs::read_to_string(run_dir.join("summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|v| v.get("wall_time_total_s").and_then(|x| x.as_f64()))
        .unwrap_or(0.0)
}

/// Forms (or finds) seed K's phenotype. `Ok(None)`: interrupted by Ctrl-C.
pub fn form(plan: &Plan, k: usize, bar: &ProgressBar) -> Result<Option<PhenotypeRecord>> {
    let kind = phenotype_of(plan.group).expect("a group with a phenotype");
    let (vtu_path, json_path, scene_path, run_dir) = paths(&plan.dir, k);
    let text = scene_text(plan, k);
    if json_path.exists() {
        let rec = PhenotypeRecord::read(&json_path)?;
        if rec.scene != text {
            return Err(Error::input(format!(
                "{}: made with other options (scene, seed or budget differ from this command's; allowed: the same options, a new -o DIR, or --force to form the phenotypes again)",
                json_path.display()
            )));
        }
        if vtu_path.exists() {
            bar.finish_and_clear();
            return Ok(Some(rec));
        }
    }
    std::fs::create_dir_all(plan.dir.join("phenotypes"))
        .map_err(|e| Error::io(&plan.dir.join("phenotypes"), "create", &e))?;
    if prespread(plan) && !form_start(plan, k, bar)? {
        return Ok(None);
    }
    checkpoint::write_atomic(&scene_path, text.as_bytes())?;
    let force = plan.group.active_force();
    let mut tracker = Tracker::new(kind, plan.phenotype_min_sweeps, criteria::STREAK_FRAMES);
    let rim_csv = rim_path(plan, k);
    let mut reader = FrameReader::new(&run_dir, force, rim_csv.as_deref());
    let ck = run_dir.join("checkpoint");
    let mut fresh = !ck.exists();
    let block = CHECK_EVERY_FRAMES * plan.frame_sweeps;
    // the last sweep measured: rim rows of an earlier attempt without a
    // checkpoint are stale
    let mut rim_last = None;
    if let Some(p) = &rim_csv {
        if fresh {
            if p.exists() {
                std::fs::remove_file(p).map_err(|e| Error::io(p, "remove", &e))?;
            }
        } else {
            rim_last = CsvTail::new(p).read_new::<RimData>()?.last().map(|r| r.sweep);
            // killed between a block's checkpoint and its measure
            let sweeps = checkpoint::read(&ck)?.engine.sweeps;
            if sweeps % block == 0 && rim_last.is_none_or(|l| l < sweeps) {
                rim_last = record_rim(&ck, p, rim_last)?;
            }
        }
    }
    if !fresh {
        let have = std::fs::read_to_string(run_dir.join("scene.toml")).unwrap_or_default();
        if have != text {
            return Err(Error::input(format!(
                "{}: holds a phenotype run of other options (allowed: the same options, a new -o DIR, or --force)",
                run_dir.display()
            )));
        }
        reader.feed(&mut tracker)?;
    }
    let opts = |stop: u64| RunOptions {
        force: true,
        check_invariants: false,
        stop_after: Some(stop),
        quiet: true,
        progress: Some(bar.clone()),
        label: Some(format!("{} phenotype seed-{k}", plan.group.name())),
        threads: None,
    };
    let mut finished = false;
    let formed = loop {
        let done = tracker.frames().last().map_or(0, |f| f.sweep);
        let e = tracker.evaluate();
        if let Some(e) = &e {
            bar.set_prefix(format!(
                "seed-{k} streak {}/{}{}",
                e.streak.min(e.streak_required),
                e.streak_required,
                if e.window_ok { "" } else { " (window)" }
            ));
            // Decide only at block ends: a stage interrupted mid-block must stop
            // where the uninterrupted one does, or the snapshot would differ.
            if e.formed && done % block == 0 {
                break true;
            }
        }
        if finished || done >= plan.phenotype_max_sweeps {
            break false;
        }
        let stop = (done / block + 1) * block;
        bar.reset();
        let end = if fresh {
            fresh = false;
            run::run_text(&scene_path, &text, &run_dir, &opts(stop))?
        } else {
            run::resume(&run_dir, &opts(stop))?
        };
        if let (Some(p), RunEnd::Stopped(_) | RunEnd::Finished) = (&rim_csv, &end) {
            rim_last = record_rim(&ck, p, rim_last)?;
        }
        reader.feed(&mut tracker)?;
        match end {
            RunEnd::Interrupted(_) => return Ok(None),
            RunEnd::Stopped(_) => {}
            RunEnd::Finished => finished = true,
        }
    };
    bar.finish_and_clear();
    let (mut mesh, sweeps) = checkpoint_mesh(&ck)?;
    let how = orientation_of(plan.group);
    let angle = orient(&mut mesh, how);
    let seed = plan.phenotype_seed(k);
    checkpoint::write_atomic(&vtu_path, phenotype_vtu(&mesh, sweeps, seed).as_bytes())?;
    let eval = tracker.evaluate().ok_or_else(|| {
        Error::runtime(format!(
            "{}: the phenotype run wrote no frames",
            run_dir.join("observables.csv").display()
        ))
    })?;
    let rec = PhenotypeRecord {
        group: plan.group.name().into(),
        seed_index: k,
        seed,
        vtu: format!("seed-{k}.vtu"),
        nshell: plan.nshell,
        n_vertices: mesh.n_vertices(),
        n_proteins: mesh.n_proteins(),
        substrate_height: plan.substrate_height(),
        adhesion_strength: plan.group.adhesion(),
        active_force: force,
        frame_sweeps: plan.frame_sweeps,
        min_sweeps: plan.phenotype_min_sweeps,
        max_sweeps: plan.phenotype_max_sweeps,
        sweeps,
        formed,
        exchange_rate: plan.exchange,
        exchange_used: plan.exchange > 0.0,
        phenotype: kind,
        criterion: kind.describe(),
        evaluation: eval,
        thresholds: criteria::thresholds(),
        orientation: how,
        rotation_rad: angle,
        scene: text,
        wall_time_s: wall_time(&run_dir),
        minicell_version: env!("CARGO_PKG_VERSION").into(),
        git_hash: crate::GIT_HASH.into(),
        prespread: prespread(plan).then(|| Prespread {
            sweeps: plan.prespread_sweeps,
            adhesion_strength: PRESPREAD_ADHESION,
            ring_height: RIM_RING_HEIGHT,
            scene: prespread_text(plan, k),
        }),
    };
    let json = serde_json::to_string_pretty(&rec).map_err(|e| Error::runtime(format!("phenotype JSON: {e}")))?;
    checkpoint::write_atomic(&json_path, json.as_bytes())?;
    Ok(Some(rec))
}

/// The dipyramid's bottom apex: the substrate of every scene.
pub fn substrate_height(nshell: usize) -> f64 {
    builder::dipyramid_bottom(nshell)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vtu;

    /// A dipyramid with proteins on the vertices of largest x: a hand-built
    /// polar configuration whose polarity points along +x before rotation.
    fn one_sided(nshell: usize, angle: f64) -> Mesh {
        let mut m = builder::dipyramid(nshell).unwrap();
        let mut idx: Vec<usize> = (0..m.n_vertices()).collect();
        idx.sort_by(|&a, &b| m.position(b).x.total_cmp(&m.position(a).x));
        for &i in &idx[..8] {
            m.set_protein(i, Some(1.0));
        }
        m.rotate_about_z(angle, 0.3, -0.2);
        m
    }

    #[test]
    fn orienting_a_polar_state_points_its_polarity_along_plus_x() {
        for angle in [0.0, 1.0, 2.5, -2.0] {
            let mut m = one_sided(6, angle);
            let before = polarity(&m);
            assert!(before.x.hypot(before.y) > 1.0, "{before:?}");
            let com = m.center_of_mass();
            let a = orient(&mut m, Orientation::Polarity);
            assert!((a + before.y.atan2(before.x)).abs() < 1e-12, "rotated by {a}");
            let p = polarity(&m);
            assert!(p.x > 0.0 && p.y.abs() < 1e-9 * p.x, "{p:?}");
            // about the CoM, z untouched
            let c = m.center_of_mass();
            assert!((c - com).norm() < 1e-9);
        }
    }

    #[test]
    fn orienting_the_body_axis_puts_it_along_x() {
        // stretch a dipyramid along a diagonal: an elongated body
        let mut m = builder::dipyramid(6).unwrap();
        let pos: Vec<Vec3> = m.positions().iter().map(|p| Vec3::new(1.6 * p.x, p.y, p.z)).collect();
        m.set_positions_unchecked(&pos);
        m.rotate_about_z(0.7, 0.0, 0.0);
        orient(&mut m, Orientation::BodyAxis);
        let a = observables::body_axis(m.positions()).axis;
        assert!(a[1].abs() < 1e-9, "{a:?}");
    }

    #[test]
    fn the_phenotype_vtu_reads_back_bit_for_bit() {
        let m = one_sided(5, 0.37);
        let xml = phenotype_vtu(&m, 1234, 9);
        let d = vtu::parse(Path::new("p.vtu"), &xml).unwrap();
        assert_eq!(d.sweep, Some(1234));
        assert_eq!(d.triangles.as_slice(), m.triangles());
        for (a, b) in d.points.iter().zip(m.positions()) {
            assert_eq!(
                [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()],
                [b.x.to_bits(), b.y.to_bits(), b.z.to_bits()]
            );
        }
        let back = vtu::to_mesh(Path::new("p.vtu"), &d).unwrap();
        assert_eq!(back.n_proteins(), 8);
        for i in 0..m.n_vertices() {
            assert_eq!(back.is_protein(i), m.is_protein(i));
        }
    }
}
