//! The run loop: stages, frames, outputs, checkpoints, interruption and resume.
//!
//! Order of events (all deterministic functions of the checkpointed state):
//!
//! 1. at the start of a stage: optional rigid rotation (`orient`), shear
//!    direction resolved against the polarity, terms rebuilt, drift
//!    baselines recorded, x–y re-centring if the stage fixes the CoM;
//!    frame 0 is written before the first sweep of the run;
//! 2. sweeps; after every sweep whose global count is a multiple of
//!    `frame_sweeps`, and at the end of every stage, a frame: re-centre (if
//!    on), measure, snapshot, append to the CSVs, rewrite `series.pvd`,
//!    write the checkpoint;
//! 3. before every sweep: SIGINT (Ctrl-C), SIGTERM, SIGHUP or
//!    `--stop-after` → checkpoint and return.
//!
//! The directory's guarantees (manifest, lock, what `--force` removes, how
//! `resume` proves that checkpoint and files belong together) are in
//! [`crate::rundir`]. A non-finite energy or position stops the run with an
//! error before the frame is written, so the last checkpoint stays the last
//! good state.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, IsTerminal as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, LazyLock};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use minicell::{builder, Constraints, EnergyTerm, Engine, EngineConfig, EngineError, Isa, Mesh, Vec3};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

use crate::acceptance::{AcceptanceWarning, Monitor};
use crate::analyze::read_observables;
use crate::checkpoint::{self, FrameRecord, RunState};
use crate::error::{Error, Result};
use crate::observables::{self, FrameContext, Observables};
use crate::placement::{self, Placement};
use crate::rundir::{self, DirLock, Manifest};
use crate::scene::{self, MeshSource, Orient, ProteinSource, Scene};
use crate::terms::{self, Terms};
use crate::vtu;

/// Set by the signal handlers (and by a campaign's wall-clock budget); the
/// run loop checks it before every sweep.
pub static INTERRUPTED: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));

/// The number of the signal that set [`INTERRUPTED`] (0: none, or the budget).
pub static SIGNAL: LazyLock<Arc<AtomicUsize>> = LazyLock::new(|| Arc::new(AtomicUsize::new(0)));

/// The signals that stop a run with a checkpoint: SIGINT (Ctrl-C), SIGTERM
/// (what SLURM sends at its time limit and on `scancel`) and SIGHUP (a
/// closed terminal).
pub const STOP_SIGNALS: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];

/// Installs the handlers of [`STOP_SIGNALS`] (once per process). The first
/// signal asks the runs to checkpoint and stop before their next sweep; a
/// second one ends the process at once with exit code 128 + its number.
pub fn install_signal_handlers() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for sig in STOP_SIGNALS {
            let _ = signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&INTERRUPTED));
            let _ = signal_hook::flag::register_usize(sig, Arc::clone(&SIGNAL), sig as usize);
            let _ = signal_hook::flag::register(sig, Arc::clone(&INTERRUPTED));
        }
    });
}

/// The name of a stop signal, for messages.
pub fn signal_name(sig: usize) -> &'static str {
    match sig as i32 {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        signal_hook::consts::SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

/// The files every run writes (snapshots and plots come on top, each
/// recorded in the manifest when written).
pub const OUTPUTS: &[&str] = &[
    "series.pvd",
    "observables.csv",
    "clusters.csv",
    "checkpoint",
    "scene.toml",
    "summary.json",
];

/// Options of `run` and `resume`.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Replace the minicell outputs of an existing directory.
    pub force: bool,
    /// Check every invariant at every frame and after every accepted move.
    pub check_invariants: bool,
    /// Stop (with a checkpoint) once the global sweep count reaches this.
    pub stop_after: Option<u64>,
    /// No progress bar.
    pub quiet: bool,
    /// Draw progress on this bar instead of a new one (`minicell sweep`
    /// passes one bar of its `MultiProgress` per running point). The run
    /// sets its length, position and message, not its prefix or style.
    pub progress: Option<ProgressBar>,
    /// Names the run in warnings (`minicell sweep`: the point's name).
    pub label: Option<String>,
    /// Threads for the checkerboard schedule instead of the scene's
    /// `run.threads` (`--threads`; 0: one per core).
    pub threads: Option<usize>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    /// Every stage ran.
    Finished,
    /// `--stop-after` reached; resume to continue.
    Stopped(u64),
    /// A stop signal (Ctrl-C, SIGTERM, SIGHUP) or a campaign's budget;
    /// resume to continue.
    Interrupted(u64),
}

/// The initial mesh of a scene (with proteins placed from `rng`) and the
/// resolved substrate height; fills `scene.substrate_height` (and
/// `scene.initial_geometry` where a term takes a default from it). A
/// relative `mesh.input` path (the scene parser has already put the scene's
/// own directory in front of it) is read from under `root`.
pub fn initial_mesh(root: &Path, scene: &mut Scene, rng: &mut Xoshiro256PlusPlus) -> Result<Mesh> {
    let file = PathBuf::from(&scene.source);
    let (mut mesh, default_z) = match &scene.mesh {
        MeshSource::Dipyramid { nshell } => {
            let m = builder::dipyramid(*nshell)
                .map_err(|e| Error::input(format!("{}: mesh.nshell = {nshell}: {e}", file.display())))?;
            (m, builder::dipyramid_bottom(*nshell))
        }
        MeshSource::Vtu { path } => {
            let p = root.join(path);
            let d = vtu::read(&p)?;
            let m = vtu::to_mesh(&p, &d)?;
            let z = m.min_z();
            (m, z)
        }
    };
    if let ProteinSource::Random { count, c0 } = scene.proteins {
        if let Placement::Patches { patches, .. } = scene.placement {
            if patches > count {
                return Err(Error::range(
                    &file,
                    "proteins.patches",
                    patches,
                    &format!("1 ..= {count}, the protein count (a patch needs at least one protein)"),
                ));
            }
        }
        if let Some(seeded) = placement::seeded_vertices(&mesh, count, &scene.placement) {
            for v in seeded {
                mesh.set_protein(v, Some(c0));
            }
        } else {
            mesh.place_random_proteins(count, c0, rng).map_err(|e| {
                Error::range(
                    &file,
                    "proteins.count",
                    count,
                    &format!("0 ..= {} ({e})", mesh.n_vertices()),
                )
            })?;
        }
    }
    let z = scene.substrate_height.unwrap_or(default_z);
    let min_z = mesh.min_z();
    if scene.wall && z > min_z {
        return Err(Error::range(
            &file,
            "substrate.height",
            z,
            &format!("≤ {min_z}, the lowest vertex of the initial mesh (the wall must not cut the vesicle)"),
        ));
    }
    scene.substrate_height = Some(z);
    if scene.needs_initial_geometry() {
        scene.initial_geometry = Some(scene::InitialGeometry {
            area: minicell::area::vertex_area_sum(&mesh),
            volume: mesh.volume(),
            vertices: mesh.n_vertices(),
        });
    }
    Ok(mesh)
}

/// The engine configuration of a scene.
pub fn engine_config(scene: &Scene, check_invariants: bool) -> EngineConfig {
    EngineConfig {
        moves: scene.moves.engine_moves(),
        constraints: Constraints {
            min_bond: 1.0,
            max_bond: scene.moves.max_bond_length,
            min_distance: 1.0,
            wall: if scene.wall { scene.substrate_height } else { None },
        },
        recenter_xy_every: 0,
        renumber_every: scene.moves.renumber_every,
        check_invariants: check_invariants || scene.check_invariants,
    }
}

/// Builds every stage's terms once with a placeholder flow direction, so
/// that parameter errors surface before anything is written.
pub fn validate_stages(scene: &Scene) -> Result<Vec<Terms>> {
    scene
        .stages
        .iter()
        .enumerate()
        .map(|(k, s)| terms::build(scene, k, Some(s.physics.shear_direction.resolve([1.0, 0.0]))))
        .collect()
}

/// Σ n̂_out over protein vertices: the direction of the total active force.
fn polarity(mesh: &Mesh) -> Vec3 {
    let mut s = Vec3::zeros();
    for i in 0..mesh.n_vertices() {
        if mesh.is_protein(i) {
            s += mesh.vertex_geometry(i).normal;
        }
    }
    s
}

/// Where a run's outputs go.
struct Outputs {
    dir: PathBuf,
}

impl Outputs {
    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}

/// Whether stage `s` needs the polarity at its start (orientation along it,
/// or a shear direction relative to it).
fn needs_polarity(s: &scene::Stage) -> bool {
    s.orient == Orient::Polarity || (s.physics.shear_on() && s.physics.shear_direction.is_relative())
}

fn undefined_polarity(scene: &Scene, k: usize, why: &str) -> Error {
    Error::input(format!(
        "{}: stage[{k}] ({}): the polarity is undefined at its start ({why}; allowed: an absolute shear_direction [x, y], or proteins whose total active force has an x–y component)",
        scene.source, scene.stages[k].name
    ))
}

/// The environment variable that pins the instruction set of the trial
/// code ([`Isa`]); unset or `auto`, the widest this CPU has.
pub const ISA_VAR: &str = "MINICELL_ISA";

/// The instruction set `MINICELL_ISA` asks for (`auto` or unset: the
/// widest this CPU has). Results are the same bits with any of them.
pub fn selected_isa() -> Result<Isa> {
    let Ok(v) = std::env::var(ISA_VAR) else {
        return Ok(Isa::best());
    };
    if v == "auto" {
        return Ok(Isa::best());
    }
    let names = || Isa::ALL.map(Isa::name).join(", ");
    let isa = Isa::from_name(&v).ok_or_else(|| {
        Error::input(format!(
            "environment variable {ISA_VAR} = {v:?}: allowed: auto, {}",
            names()
        ))
    })?;
    if !isa.supported() {
        return Err(Error::input(format!(
            "environment variable {ISA_VAR} = {v:?}: this CPU lacks it (allowed here: auto, {})",
            Isa::ALL
                .into_iter()
                .filter(|i| i.supported())
                .map(Isa::name)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(isa)
}

fn set_isa<T: EnergyTerm>(engine: &mut Engine<T>) -> Result<()> {
    let isa = selected_isa()?;
    engine
        .set_isa(isa)
        .map_err(|e| Error::input(format!("environment variable {ISA_VAR}: {e}")))
}

/// What is not finite in the engine's state, or `None` if all is. A
/// parameter near the limit of double precision (κ, c0, E_ad, F ≈ 1e300)
/// overflows an energy to ±inf and then a difference to NaN.
fn non_finite(engine: &Engine<Terms>) -> Option<String> {
    let mut bad = Vec::new();
    let total = engine.terms().total(engine.mesh()).unwrap_or(0.0);
    for (name, v) in [
        ("the conservative energy", total),
        ("the sum of accepted energy changes", engine.energy_sum()),
        ("the sum of work terms", engine.work_sum()),
    ] {
        if !v.is_finite() {
            bad.push(format!("{name} = {v}"));
        }
    }
    if let Some(i) = engine
        .mesh()
        .positions()
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
    {
        bad.push(format!("the position of vertex {i}"));
    }
    (!bad.is_empty()).then(|| bad.join(", "))
}

fn non_finite_error(scene: &Scene, sweep: u64, what: &str, last_good: Option<u64>) -> Error {
    let tail = match last_good {
        Some(s) => format!("; the checkpoint holds the last good state, sweep {s}"),
        None => String::new(),
    };
    Error::runtime(format!(
        "{}: at sweep {sweep} {what} is not finite: a parameter is too large for double precision (allowed: parameters whose energies stay finite; see docs/STABILITY.md){tail}",
        scene.source
    ))
}

/// What a run builds before it writes anything.
pub struct Start {
    /// The parsed scene (substrate height resolved).
    pub scene: Scene,
    /// The engine on the initial mesh (no terms yet: each stage builds its own).
    pub engine: Engine<Terms>,
    /// The stream after the protein placement.
    pub rng: Xoshiro256PlusPlus,
    /// Every stage's terms, built with a placeholder flow direction.
    pub stage_terms: Vec<Terms>,
}

/// Parses `text`, builds the initial mesh (proteins placed from the seed's
/// stream), every stage's terms and the engine, and tries the first stage's
/// start (orientation, flow direction, a finite energy) on a copy. `run` and
/// `check` both call it, so whatever a run refuses before its first sweep,
/// `check` refuses with the same message.
pub fn start(source: &Path, text: &str, check_invariants: bool) -> Result<Start> {
    start_in(Path::new(""), source, text, check_invariants)
}

/// [`start`] for a `source` that is relative to `root` rather than to the
/// working directory (a sweep's point scene): a relative `mesh.input` is
/// read from under `root`, while `source` is recorded as it is.
pub fn start_in(root: &Path, source: &Path, text: &str, check_invariants: bool) -> Result<Start> {
    let mut scene = scene::parse(source, text)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(scene.seed);
    let mesh = initial_mesh(root, &mut scene, &mut rng)?;
    let stage_terms = validate_stages(&scene)?;
    if mesh.n_proteins() == 0 {
        if let Some(k) = scene.stages.iter().position(needs_polarity) {
            return Err(undefined_polarity(&scene, k, "the mesh has no protein vertices"));
        }
    }
    let config = engine_config(&scene, check_invariants);
    let mut engine = Engine::new(mesh, Terms::default(), config).map_err(|e| match e {
        EngineError::Invariant(_) => {
            let origin = match &scene.mesh {
                MeshSource::Vtu { path } => format!("{path} (mesh.input of {})", scene.source),
                MeshSource::Dipyramid { .. } => scene.source.clone(),
            };
            Error::input(format!(
                "{origin}: {e} (allowed: bonds in [1, max_bond_length = {}], all vertex pairs farther apart than 1, every vertex at or above the substrate wall)",
                scene.moves.max_bond_length
            ))
        }
        // parameters are checked by the scene parser; this is a safety net
        _ => Error::input(format!("{}: {e}", scene.source)),
    })?;
    set_isa(&mut engine)?;
    let mut trial = engine.clone();
    enter_stage(&scene, 0, &mut trial)?;
    if let Some(what) = non_finite(&trial) {
        return Err(non_finite_error(&scene, 0, &what, None));
    }
    Ok(Start {
        scene,
        engine,
        rng,
        stage_terms,
    })
}

/// Prepares the output directory and takes its lock: a new or empty
/// directory, or with `force` one whose minicell run is removed (exactly
/// the files its manifest lists). Returns the lock and whether the
/// directory was created here.
fn prepare_dir(dir: &Path, force: bool) -> Result<(DirLock, bool)> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::input(format!(
            "{}: output path exists and is not a directory",
            dir.display()
        )));
    }
    // Refuse a directory that cannot be used before creating anything in it
    // (not even the lock file), then check again under the lock: another
    // process may have started in between.
    let usable = |dir: &Path| -> Result<bool> {
        if !dir.exists() || rundir::is_empty(dir)? {
            return Ok(true);
        }
        if !force {
            return Err(Error::input(format!(
                "{}: output directory already exists and is not empty (allowed: a new or empty directory; pass --force to replace the minicell run in it)",
                dir.display()
            )));
        }
        if Manifest::read(dir)?.is_none() {
            // the same refusal as `remove_run`'s, before the lock file is made
            rundir::remove_run(dir)?;
        }
        Ok(false)
    };
    usable(dir)?;
    let created = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create the output directory", &e))?;
    let lock = DirLock::acquire(dir)?;
    if !usable(dir)? {
        rundir::remove_run(dir)?;
    }
    Ok((lock, created))
}

/// Undoes a run that failed before its first frame: removes what it wrote
/// (and the directory, if the run created it).
fn discard(dir: &Path, created: bool, lock: DirLock) {
    let _ = rundir::remove_run(dir);
    let _ = std::fs::remove_dir(dir.join("snapshots"));
    let lock_file = lock.path().to_path_buf();
    drop(lock);
    if created {
        let _ = std::fs::remove_file(lock_file);
        let _ = std::fs::remove_dir(dir);
    } else if rundir::is_empty(dir).unwrap_or(false) {
        let _ = std::fs::remove_file(lock_file);
    }
}

/// Runs a scene file into `out`.
pub fn run(scene_path: &Path, out: &Path, opts: &RunOptions) -> Result<RunEnd> {
    let text = std::fs::read_to_string(scene_path).map_err(|e| Error::io(scene_path, "read the scene file", &e))?;
    run_text(scene_path, &text, out, opts)
}

/// Runs scene text into `out`; `source` names the scene in messages, in the
/// checkpoint and in `summary.json`, and anchors a relative `mesh.input`.
pub fn run_text(source: &Path, text: &str, out: &Path, opts: &RunOptions) -> Result<RunEnd> {
    run_text_in(Path::new(""), source, text, out, opts)
}

/// [`run_text`] for a `source` relative to `root` (see [`start_in`]).
/// `minicell sweep` passes the sweep directory and a source relative to it,
/// so that a point run in another (or a moved) sweep directory writes the
/// same bytes.
pub fn run_text_in(root: &Path, source: &Path, text: &str, out: &Path, opts: &RunOptions) -> Result<RunEnd> {
    let Start { scene, engine, rng, .. } = start_in(root, source, text, opts.check_invariants)?;
    let (lock, created) = prepare_dir(out, opts.force)?;
    let o = Outputs { dir: out.to_path_buf() };
    let run_id = checkpoint::run_id(text);
    let mut manifest = Manifest::new(&run_id, scene.seed);
    let begin = (|| {
        manifest.record(out, OUTPUTS.iter().copied())?;
        std::fs::create_dir_all(out.join("snapshots")).map_err(|e| Error::io(out, "create snapshots/", &e))?;
        checkpoint::write_atomic(&o.path("scene.toml"), text.as_bytes())
    })();
    if let Err(e) = begin {
        discard(out, created, lock);
        return Err(e);
    }
    let st = RunState {
        crate_version: env!("CARGO_PKG_VERSION").into(),
        run_id,
        scene_text: text.to_string(),
        scene,
        engine: engine.state(),
        rng,
        stage: 0,
        stage_started: false,
        flow: None,
        energy_baseline: 0.0,
        energy_sum_baseline: 0.0,
        frames: Vec::new(),
        last_com: None,
        last_stats: Default::default(),
        observables_len: 0,
        clusters_len: 0,
        observables_crc: 0,
        clusters_crc: 0,
        finished: false,
    };
    let mut fresh = Some((created, lock));
    let r = drive(st, engine, &o, opts, Monitor::new(), manifest, &mut fresh);
    if r.is_err() {
        // `drive` hands the lock back only while no frame has been written
        if let Some((created, lock)) = fresh.take() {
            discard(out, created, lock);
        }
    }
    r
}

/// Makes `dir` a run directory that continues `st` (a checkpoint of another
/// directory): a new or empty directory, or with `force` one whose minicell
/// run is replaced, as for `run`. Its tables start empty at the checkpoint;
/// the trajectory continues exactly as the original run's would. With
/// `keep_snapshot_records = false` the frame list forgets the snapshots that
/// stayed in the old directory (so `series.pvd` names only files that
/// exist). `scene_text` replaces the stored scene text (and with it the
/// run id), for a scene whose machine-specific paths differ.
pub fn continue_in(
    dir: &Path,
    mut st: RunState,
    force: bool,
    keep_snapshot_records: bool,
    scene_text: Option<&str>,
) -> Result<()> {
    let (lock, created) = prepare_dir(dir, force)?;
    if let Some(t) = scene_text {
        st.scene_text = t.to_string();
    }
    st.run_id = checkpoint::run_id(&st.scene_text);
    st.observables_len = 0;
    st.clusters_len = 0;
    st.observables_crc = 0;
    st.clusters_crc = 0;
    if !keep_snapshot_records {
        for f in &mut st.frames {
            f.snapshot = None;
        }
    }
    let r = (|| {
        let mut m = Manifest::new(&st.run_id, st.scene.seed);
        m.record(dir, OUTPUTS.iter().copied())?;
        std::fs::create_dir_all(dir.join("snapshots")).map_err(|e| Error::io(dir, "create snapshots/", &e))?;
        checkpoint::write_atomic(&dir.join("scene.toml"), st.scene_text.as_bytes())?;
        for f in ["observables.csv", "clusters.csv"] {
            checkpoint::write_atomic(&dir.join(f), b"")?;
        }
        checkpoint::write(&dir.join("checkpoint"), &st)
    })();
    if r.is_err() {
        discard(dir, created, lock);
    }
    r
}

/// Proves that the checkpoint, the scene copy and the output files of `dir`
/// belong to one run before anything is touched; the error says what does
/// not match.
fn verify(dir: &Path, ck_path: &Path, st: &RunState) -> Result<Manifest> {
    let ck = ck_path.display();
    let manifest = Manifest::read(dir)?.ok_or_else(|| {
        Error::input(format!(
            "{}: no {} (the run directory's manifest): not a directory written by this version of `minicell run` (allowed: a run directory as minicell left it)",
            dir.display(),
            rundir::MANIFEST
        ))
    })?;
    if manifest.run_id != st.run_id {
        return Err(Error::input(format!(
            "{ck}: belongs to run {} (seed {}), but {} is run {} (seed {}): the checkpoint comes from another run; nothing was changed (allowed: the checkpoint this run wrote)",
            st.run_id,
            st.scene.seed,
            dir.join(rundir::MANIFEST).display(),
            manifest.run_id,
            manifest.seed
        )));
    }
    let sp = dir.join("scene.toml");
    let copy = std::fs::read_to_string(&sp).map_err(|e| Error::io(&sp, "read the run's scene copy", &e))?;
    if copy != st.scene_text {
        return Err(Error::input(format!(
            "{}: differs from the scene the checkpoint was written with; nothing was changed (allowed: the scene copy as the run wrote it)",
            sp.display()
        )));
    }
    for (name, len, crc) in [
        ("observables.csv", st.observables_len, st.observables_crc),
        ("clusters.csv", st.clusters_len, st.clusters_crc),
    ] {
        let p = dir.join(name);
        let have = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
        if have < len {
            return Err(Error::input(format!(
                "{}: {have} bytes, shorter than the {len} bytes recorded in {ck}: the file was modified or the checkpoint is not this file's; nothing was changed (allowed: the files as the run left them)",
                p.display()
            )));
        }
        if checkpoint::extend_crc(&p, 0, 0, len) != Some(crc) {
            return Err(Error::input(format!(
                "{}: its first {len} bytes are not the rows {ck} recorded: the file was modified or the checkpoint is not this file's; nothing was changed (allowed: the files as the run left them)",
                p.display()
            )));
        }
    }
    Ok(manifest)
}

/// Cuts `p` back to `len` bytes, recoverably: the untrimmed file stays as
/// `.NAME.before-resume` (a hard link, or a copy) until the resumed run has
/// written its next frame.
fn trim(p: &Path, len: u64) -> Result<()> {
    let have = std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    if have == len {
        return Ok(());
    }
    let name = p
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let backup = p.with_file_name(format!(".{name}{}", rundir::BEFORE_RESUME));
    let _ = std::fs::remove_file(&backup);
    if std::fs::hard_link(p, &backup).is_err() {
        std::fs::copy(p, &backup).map_err(|e| Error::io(&backup, "keep the untrimmed copy", &e))?;
    }
    let bytes = std::fs::read(p).map_err(|e| Error::io(p, "read", &e))?;
    checkpoint::write_atomic(p, &bytes[..len as usize])
}

/// Continues the run in `dir` from its checkpoint.
pub fn resume(dir: &Path, opts: &RunOptions) -> Result<RunEnd> {
    if !dir.is_dir() {
        return Err(Error::input(format!(
            "{}: no such run directory (allowed: the output directory of a `minicell run`)",
            dir.display()
        )));
    }
    let ck_path = dir.join("checkpoint");
    if !ck_path.exists() {
        return Err(Error::input(format!(
            "{}: missing: this run has no checkpoint to continue from (allowed: a run directory with its checkpoint; start again with `minicell run SCENE -o {} --force`)",
            ck_path.display(),
            dir.display()
        )));
    }
    let lock = DirLock::acquire(dir)?;
    let st = checkpoint::read(&ck_path)?;
    let manifest = verify(dir, &ck_path, &st)?;
    rundir::remove_leftovers(dir)?;
    let o = Outputs { dir: dir.to_path_buf() };
    if st.finished {
        // A run killed between its last checkpoint and its summary: finish the summary.
        let status = std::fs::read_to_string(o.path("summary.json"))
            .ok()
            .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
            .and_then(|v| v.get("status").and_then(|x| x.as_str()).map(str::to_string));
        if status.as_deref() != Some("finished") {
            let rows = read_observables(&o.path("observables.csv")).unwrap_or_default();
            let monitor = Monitor::replay(&rows, &st.scene);
            write_summary(&st, &o, "finished", 0.0, 0, rows.last(), monitor.warnings())?;
        }
        return Ok(RunEnd::Finished);
    }
    let mut opts = opts.clone();
    opts.check_invariants |= st.engine.config.check_invariants;
    let terms = if st.stage_started && st.stage < st.scene.stages.len() {
        stage_terms(&st.scene, st.stage, st.flow)?
    } else {
        Terms::default()
    };
    let mut engine = Engine::from_state(st.engine.clone(), terms)
        .map_err(|e| Error::input(format!("{}: {e}", ck_path.display())))?;
    set_isa(&mut engine)?;
    std::fs::create_dir_all(o.path("snapshots")).map_err(|e| Error::io(dir, "create snapshots/", &e))?;
    trim(&o.path("observables.csv"), st.observables_len)?;
    trim(&o.path("clusters.csv"), st.clusters_len)?;
    // The acceptance monitor is a function of the rows written so far.
    let rows = read_observables(&o.path("observables.csv"))?;
    let monitor = Monitor::replay(&rows, &st.scene);
    let r = drive(st, engine, &o, &opts, monitor, manifest, &mut None);
    drop(lock);
    r
}

fn stage_terms(scene: &Scene, k: usize, flow: Option<[f64; 3]>) -> Result<Terms> {
    terms::build(scene, k, flow)
}

/// Applies stage `k`'s start actions to `engine` (orientation, CoM
/// re-centring, the flow direction resolved against the polarity, the
/// stage's terms) and returns the resolved flow direction.
fn enter_stage(scene: &Scene, k: usize, engine: &mut Engine<Terms>) -> Result<Option<[f64; 3]>> {
    let stage = &scene.stages[k];
    let pol = polarity(engine.mesh());
    let pol_xy = (pol.x * pol.x + pol.y * pol.y).sqrt();
    if needs_polarity(stage) && !(pol_xy > 1e-9) {
        return Err(undefined_polarity(
            scene,
            k,
            "the total active force has no x–y component",
        ));
    }
    match stage.orient {
        Orient::None => {}
        Orient::Polarity => engine.rotate_about_z(-pol.y.atan2(pol.x)),
        Orient::BodyAxis => {
            let ax = observables::body_axis(engine.mesh().positions());
            engine.rotate_about_z(-ax.axis[1].atan2(ax.axis[0]));
        }
    }
    if stage.fix_com_xy {
        engine.recenter_xy();
    }
    let pol = polarity(engine.mesh());
    let pol_xy = (pol.x * pol.x + pol.y * pol.y).sqrt();
    let unit = if pol_xy > 0.0 {
        [pol.x / pol_xy, pol.y / pol_xy]
    } else {
        [1.0, 0.0]
    };
    let flow = stage
        .physics
        .shear_on()
        .then(|| stage.physics.shear_direction.resolve(unit));
    let t = stage_terms(scene, k, flow)?;
    terms::check_start(scene, k, &t, engine.mesh())?;
    engine.with_terms_mut(|x| *x = t);
    Ok(flow)
}

/// Applies the start-of-stage actions and records the drift baselines.
fn start_stage(st: &mut RunState, engine: &mut Engine<Terms>) -> Result<()> {
    st.flow = enter_stage(&st.scene, st.stage, engine)?;
    st.energy_baseline = engine.terms().total(engine.mesh()).unwrap_or(0.0);
    st.energy_sum_baseline = engine.energy_sum();
    st.stage_started = true;
    Ok(())
}

fn has_substrate(scene: &Scene) -> bool {
    scene.wall || scene.uses_substrate()
}

struct Csv {
    obs: csv::Writer<BufWriter<File>>,
    clusters: csv::Writer<BufWriter<File>>,
}

fn open_csv(path: &Path) -> Result<csv::Writer<BufWriter<File>>> {
    let f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| Error::io(path, "open", &e))?;
    let fresh = f.metadata().map(|m| m.len() == 0).unwrap_or(true);
    Ok(csv::WriterBuilder::new()
        .has_headers(fresh)
        .from_writer(BufWriter::new(f)))
}

fn file_len(p: &Path) -> Result<u64> {
    std::fs::metadata(p)
        .map(|m| m.len())
        .map_err(|e| Error::io(p, "stat", &e))
}

/// Writes one frame and the checkpoint.
fn frame(
    st: &mut RunState,
    engine: &mut Engine<Terms>,
    rng: &Xoshiro256PlusPlus,
    o: &Outputs,
    csv: &mut Csv,
    manifest: &mut Manifest,
) -> Result<Observables> {
    if let Some(what) = non_finite(engine) {
        let last = st.frames.last().map(|f| f.sweep);
        return Err(non_finite_error(&st.scene, engine.sweeps(), &what, last));
    }
    let k = st.stage;
    let stage = st.scene.stages[k].clone();
    let com_before = if stage.fix_com_xy {
        let c = engine.mesh().center_of_mass();
        engine.recenter_xy();
        Some([c.x, c.y, c.z])
    } else {
        None
    };
    if engine.config().check_invariants {
        engine
            .check_invariants()
            .map_err(|e| Error::runtime(format!("invariant violated at sweep {}: {e}", engine.sweeps())))?;
    }
    let mesh = engine.mesh();
    let t = engine.terms();
    let total = t.total(mesh).unwrap_or(0.0);
    let z_ad = if has_substrate(&st.scene) {
        st.scene.substrate_height
    } else {
        None
    };
    let cx = FrameContext {
        frame: st.frames.len() as u64,
        stage: k,
        sweep: engine.sweeps(),
        z_ad,
        adhesion_cutoff: stage.physics.adhesion_cutoff,
        flow: st.flow,
        previous: st.last_com.zip(st.frames.last().map(|f| f.sweep)),
        com_before_recentre: com_before,
        stats: Some(observables::stats_since(engine.stats(), &st.last_stats)),
        energy_drift: Some((total - st.energy_baseline) - (engine.energy_sum() - st.energy_sum_baseline)),
        work_sum: Some(engine.work_sum()),
    };
    let (obs, cl, rows) = observables::measure(mesh, t, &cx);
    let index = cx.frame;
    let is_last = engine.sweeps() == st.scene.total_sweeps();
    let snapshot = if index % st.scene.snapshot_every == 0 || is_last {
        let name = format!("snapshots/frame_{index:06}.vtu");
        let xml = vtu::snapshot_of(
            mesh,
            t,
            &vtu::SnapshotContext {
                sweep: engine.sweeps(),
                stage: k,
                frame: index,
                z_ad,
                adhesion_cutoff: stage.physics.adhesion_cutoff,
                flow: st.flow,
                seed: st.scene.seed,
            },
            &cl.id,
        );
        manifest.record(&o.dir, [name.as_str()])?;
        let p = o.path(&name);
        checkpoint::write_atomic(&p, xml.as_bytes())?;
        Some(name)
    } else {
        None
    };
    let obs_path = o.path("observables.csv");
    csv.obs
        .serialize(&obs)
        .and_then(|_| csv.obs.flush().map_err(Into::into))
        .map_err(|e| Error::runtime(format!("{}: cannot write: {e}", obs_path.display())))?;
    let cl_path = o.path("clusters.csv");
    for r in &rows {
        csv.clusters
            .serialize(r)
            .map_err(|e| Error::runtime(format!("{}: cannot write: {e}", cl_path.display())))?;
    }
    csv.clusters.flush().map_err(|e| Error::io(&cl_path, "write", &e))?;
    st.frames.push(FrameRecord {
        frame: index,
        sweep: engine.sweeps(),
        stage: k,
        snapshot,
    });
    let entries: Vec<vtu::PvdEntry> = st
        .frames
        .iter()
        .filter_map(|f| {
            f.snapshot.as_ref().map(|s| vtu::PvdEntry {
                time: f.sweep as f64 / scene::SWEEPS_PER_TAU as f64,
                file: s.clone(),
            })
        })
        .collect();
    checkpoint::write_atomic(&o.path("series.pvd"), vtu::pvd_xml(&entries).as_bytes())?;
    let com = mesh.center_of_mass();
    st.last_com = Some([com.x, com.y, com.z]);
    st.last_stats = *engine.stats();
    for (p, len, crc) in [
        (&obs_path, &mut st.observables_len, &mut st.observables_crc),
        (&cl_path, &mut st.clusters_len, &mut st.clusters_crc),
    ] {
        let new = file_len(p)?;
        *crc = checkpoint::extend_crc(p, *crc, *len, new)
            .ok_or_else(|| Error::runtime(format!("{}: cannot read back what was written", p.display())))?;
        *len = new;
    }
    save(st, engine, rng, o)?;
    // A resume's untrimmed copies are no longer needed once a frame is written.
    for name in ["observables.csv", "clusters.csv"] {
        let _ = std::fs::remove_file(o.path(&format!(".{name}{}", rundir::BEFORE_RESUME)));
    }
    Ok(obs)
}

fn save(st: &mut RunState, engine: &Engine<Terms>, rng: &Xoshiro256PlusPlus, o: &Outputs) -> Result<()> {
    st.engine = engine.state();
    st.rng = rng.clone();
    checkpoint::write(&o.path("checkpoint"), st)
}

#[derive(Serialize)]
struct Summary<'a> {
    minicell_version: &'a str,
    git_hash: &'a str,
    status: &'a str,
    seed: u64,
    scene: &'a Scene,
    terms_per_stage: Vec<Vec<&'static str>>,
    sweeps_done: u64,
    sweeps_total: u64,
    frames: usize,
    wall_time_s: f64,
    wall_time_total_s: f64,
    sweeps_per_s: f64,
    /// The instruction set the trials ran with in this call (same bits
    /// with any, so it is here beside the timings, not in the state).
    isa: &'static str,
    final_observables: Option<&'a Observables>,
    warnings: &'a [AcceptanceWarning],
}

fn write_summary(
    st: &RunState,
    o: &Outputs,
    status: &str,
    wall: f64,
    sweeps_this_call: u64,
    last: Option<&Observables>,
    warnings: &[AcceptanceWarning],
) -> Result<()> {
    let p = o.path("summary.json");
    let prev_total = std::fs::read_to_string(&p)
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|v| v.get("wall_time_total_s").and_then(|x| x.as_f64()))
        .unwrap_or(0.0);
    let terms_per_stage = validate_stages(&st.scene)
        .map(|v| v.iter().map(terms::built_names).collect())
        .unwrap_or_default();
    let s = Summary {
        minicell_version: env!("CARGO_PKG_VERSION"),
        git_hash: crate::GIT_HASH,
        status,
        seed: st.scene.seed,
        scene: &st.scene,
        terms_per_stage,
        sweeps_done: st.engine.sweeps,
        sweeps_total: st.scene.total_sweeps(),
        frames: st.frames.len(),
        wall_time_s: wall,
        wall_time_total_s: prev_total + wall,
        sweeps_per_s: if wall > 0.0 {
            sweeps_this_call as f64 / wall
        } else {
            0.0
        },
        isa: selected_isa().map_or("portable", Isa::name),
        final_observables: last,
        warnings,
    };
    let json = serde_json::to_string_pretty(&s).map_err(|e| Error::runtime(format!("summary.json: {e}")))?;
    checkpoint::write_atomic(&p, json.as_bytes())
}

/// The sweep count this call runs to: the scene's end, or `--stop-after`.
fn target_sweeps(st: &RunState, opts: &RunOptions) -> u64 {
    let total = st.scene.total_sweeps();
    opts.stop_after.map_or(total, |s| s.clamp(st.engine.sweeps, total))
}

fn progress(st: &RunState, opts: &RunOptions) -> ProgressBar {
    let pb = if opts.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(target_sweeps(st, opts)), ProgressDrawTarget::stderr_with_hz(4))
    };
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix:.bold}  {msg}\n[{elapsed_precise}] {wide_bar} {pos}/{len} sweeps  {per_sec}  ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb.set_position(st.engine.sweeps);
    pb.reset_eta();
    pb
}

/// The progress lines of a run whose stderr is not a terminal.
struct BatchProgress {
    every: std::time::Duration,
    start: Instant,
    start_sweeps: u64,
    last: Instant,
    target: u64,
}

impl BatchProgress {
    fn new(st: &RunState, target: u64) -> BatchProgress {
        let secs = std::env::var("MINICELL_PROGRESS_SECONDS")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v >= 0.0)
            .unwrap_or(300.0);
        let now = Instant::now();
        BatchProgress {
            every: std::time::Duration::from_secs_f64(secs),
            start: now,
            start_sweeps: st.engine.sweeps,
            last: now,
            target,
        }
    }

    fn maybe_print(&mut self, engine: &Engine<Terms>, st: &RunState) {
        if self.last.elapsed() < self.every {
            return;
        }
        self.last = Instant::now();
        let s = engine.sweeps();
        let rate = (s - self.start_sweeps) as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        let eta = if rate > 0.0 {
            let left = self.target.saturating_sub(s) as f64 / rate;
            format!(
                "{}h{:02}m{:02}s",
                (left / 3600.0) as u64,
                (left / 60.0) as u64 % 60,
                left as u64 % 60
            )
        } else {
            "?".into()
        };
        let d = observables::stats_since(engine.stats(), &st.last_stats);
        eprintln!(
            "minicell: progress: sweep {s} of {} ({:.1} %), {rate:.0} sweeps/s, ETA {eta}, stage {} ({}), acceptance vertex {:.3} flip {:.3}",
            self.target,
            100.0 * s as f64 / self.target.max(1) as f64,
            st.stage,
            st.scene.stages[st.stage].name,
            d.vertex.acceptance(),
            d.flip.acceptance()
        );
    }
}

/// Prints a warning on stderr (above the progress bar when it is drawn).
fn warn(pb: &ProgressBar, label: Option<&str>, message: &str) {
    let line = match label {
        Some(l) => format!("minicell: warning: {l}: {message}"),
        None => format!("minicell: warning: {message}"),
    };
    if pb.is_hidden() {
        eprintln!("{line}");
    } else {
        pb.println(line);
    }
}

/// The main loop shared by `run` and `resume`.
fn drive(
    mut st: RunState,
    mut engine: Engine<Terms>,
    o: &Outputs,
    opts: &RunOptions,
    mut monitor: Monitor,
    mut manifest: Manifest,
    fresh: &mut Option<(bool, DirLock)>,
) -> Result<RunEnd> {
    let started = Instant::now();
    let first_sweep = engine.sweeps();
    let threads = opts.threads.or(st.scene.threads).unwrap_or(1);
    if threads != 1 && !st.scene.moves.checkerboard {
        return Err(Error::input(format!(
            "--threads {threads}: allowed only with moves.schedule = \"checkerboard\" (the serial schedule runs on one thread)"
        )));
    }
    let mut pool = minicell_scene::parallel::Threads::new(threads);
    let mut _held: Option<DirLock> = None;
    let mut rng = st.rng.clone();
    let mut csv = Csv {
        obs: open_csv(&o.path("observables.csv"))?,
        clusters: open_csv(&o.path("clusters.csv"))?,
    };
    let external = opts.progress.is_some();
    let pb = match &opts.progress {
        Some(p) => {
            p.set_length(target_sweeps(&st, opts));
            p.set_position(st.engine.sweeps);
            p.reset_eta();
            p.clone()
        }
        None => progress(&st, opts),
    };
    // Without a terminal (a batch job's log) the bar draws nothing: a plain
    // line every `MINICELL_PROGRESS_SECONDS` (default 300) says how far it is.
    let mut log = (!opts.quiet && !external && !std::io::stderr().is_terminal())
        .then(|| BatchProgress::new(&st, target_sweeps(&st, opts)));
    let label = opts.label.as_deref();
    let mut last: Option<Observables> = None;
    let mut watch = |obs: Observables, scene: &Scene, last: &mut Option<Observables>| {
        for w in monitor.observe(&obs, scene) {
            warn(&pb, label, &w.message);
        }
        *last = Some(obs);
    };
    let end = loop {
        if st.stage >= st.scene.stages.len() {
            break RunEnd::Finished;
        }
        if !st.stage_started {
            start_stage(&mut st, &mut engine)?;
            if st.frames.is_empty() {
                let obs = frame(&mut st, &mut engine, &rng, o, &mut csv, &mut manifest)?;
                watch(obs, &st.scene, &mut last);
                // From the first frame on the run is resumable: a later
                // failure keeps what was written.
                if let Some((_, lock)) = fresh.take() {
                    _held = Some(lock);
                }
            }
        }
        let k = st.stage;
        let stage_label = format!("stage {}/{} {}", k + 1, st.scene.stages.len(), st.scene.stages[k].name);
        if !external {
            pb.set_prefix(stage_label.clone());
        }
        let stage_end = st.scene.stage_start(k) + st.scene.stages[k].sweeps;
        let mut stopped = None;
        while engine.sweeps() < stage_end {
            if INTERRUPTED.load(Ordering::SeqCst) {
                stopped = Some(RunEnd::Interrupted(engine.sweeps()));
                break;
            }
            if opts.stop_after.is_some_and(|s| engine.sweeps() >= s) {
                stopped = Some(RunEnd::Stopped(engine.sweeps()));
                break;
            }
            // Up to the next frame, stage end or stop in one call, so that a
            // checkerboard pool takes its copies once per frame; the
            // progress and the interrupt are looked at after every sweep.
            let s0 = engine.sweeps();
            let frame_sweeps = st.scene.frame_sweeps;
            let mut to = ((s0 / frame_sweeps + 1) * frame_sweeps).min(stage_end);
            if let Some(stop) = opts.stop_after {
                to = to.min(stop);
            }
            pool.run_while(&mut engine, to - s0, &mut rng, |engine| {
                pb.inc(1);
                let s = engine.sweeps();
                if s % 20 == 0 {
                    let d = observables::stats_since(engine.stats(), &st.last_stats);
                    let acc = format!(
                        "acc vertex {:.3} flip {:.3}",
                        d.vertex.acceptance(),
                        d.flip.acceptance()
                    );
                    pb.set_message(if external {
                        format!("{stage_label} · {acc}")
                    } else {
                        acc
                    });
                }
                !INTERRUPTED.load(Ordering::SeqCst)
            });
            let s = engine.sweeps();
            if s % st.scene.frame_sweeps == 0 || s == stage_end {
                if let Some(l) = log.as_mut() {
                    l.maybe_print(&engine, &st);
                }
                let obs = frame(&mut st, &mut engine, &rng, o, &mut csv, &mut manifest)?;
                watch(obs, &st.scene, &mut last);
            }
        }
        if let Some(e) = stopped {
            save(&mut st, &engine, &rng, o)?;
            break e;
        }
        st.stage += 1;
        st.stage_started = false;
    };
    pb.finish_and_clear();
    if end == RunEnd::Finished {
        st.finished = true;
        save(&mut st, &engine, &rng, o)?;
    }
    let status = match end {
        RunEnd::Finished => "finished",
        RunEnd::Stopped(_) => "stopped",
        RunEnd::Interrupted(_) => "interrupted",
    };
    write_summary(
        &st,
        o,
        status,
        started.elapsed().as_secs_f64(),
        engine.sweeps() - first_sweep,
        last.as_ref(),
        monitor.warnings(),
    )?;
    Ok(end)
}
