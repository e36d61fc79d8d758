//! `minicell campaign GROUP`: the shear runs of a group at full length,
//! run in stretches of a few hours on whatever machine is at hand.
//!
//! A campaign has two directories:
//!
//! - the **work** directory (default `out/campaign/GROUP`), an ordinary
//!   `minicell reproduce` directory whose shear runs are run in turns of
//!   one chunk, on `--jobs` threads that each take the least advanced run
//!   no other thread holds (no thread waits for another between turns),
//!   until every run reaches its cap or the
//!   wall-clock `--budget` ends or a stop signal arrives (each run then
//!   checkpoints where it is);
//! - the **state** directory (default `data/campaign/GROUP`, meant to be
//!   committed), written at the end of every stretch: per run its
//!   checkpoint (gzip), its rows of `observables.csv` as one gzip segment
//!   per stretch (thinned: [`state`]), the rows of `clusters.csv` the same
//!   way where the group's analysis reads them, a reduced snapshot every
//!   [`state_snapshot_frames`] frames, and `run.json` (sweeps done, the cap,
//!   which build ran which sweep range, the state's layout).
//!
//! A fresh clone continues from the state alone: a run without a local
//! checkpoint is restored from `checkpoint.gz` (its CSV history stays in
//! the state's segments) and continues bit for bit. `--stage analyze`
//! rebuilds the runs' time series from the segments and writes the
//! verdicts, plots and report without running anything; `--stage compact`
//! rewrites the segments of older builds as this one writes them.

use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::groups::Group;
use super::phenotype::PhenotypeRecord;
use super::state::{self, Series};
use super::{analysis, shear, Options, Plan, Summary};
use crate::checkpoint::{self, RunState};
use crate::error::{Error, Result};
use crate::run::{RunOptions, INTERRUPTED};
use crate::sweep::{self, RunEntry};

/// Frames between two snapshots the state keeps (250 τ), for every group
/// but Fig. S1 ([`state_snapshot_frames`]).
pub const STATE_SNAPSHOT_FRAMES: u64 = 250;

/// Frames between two snapshots the state keeps for `group`'s runs. Fig.
/// S1's 48 runs keep one every 500 τ: its criteria read no shapes, and
/// every 250 τ they would add ~1.4 MB to the committed state
/// (docs/REPRODUCTION.md, "The state's size"). The snapshots are outputs
/// only, so the interval changes no trajectory.
pub fn state_snapshot_frames(group: Group) -> u64 {
    match group {
        Group::FigS1 => 2 * STATE_SNAPSHOT_FRAMES,
        _ => STATE_SNAPSHOT_FRAMES,
    }
}
/// Default sweeps a run advances per turn (one chunk per run and round).
pub const DEFAULT_CHUNK: u64 = 100_000;

/// The cap of a group's runs: the length a run goes to unless its
/// criterion is met and held before (see docs/REPRODUCTION.md).
pub fn default_cap(g: Group) -> u64 {
    match g {
        // the U-turn at the measured early rate: ~2 500 τ; twice that
        Group::Polar => 10_000_000,
        Group::TwoArc => 5_000_000,
        Group::WeaklySpread | Group::Pancake | Group::FigS1 => 2_000_000,
    }
}

/// The order in which a group's conditions get their turns (the headline
/// conditions first).
fn priority(g: Group, cond: &str) -> usize {
    let order: &[&str] = match g {
        Group::Polar => &["along", "perpendicular", "none", "against"],
        Group::TwoArc => &["along", "none", "perpendicular"],
        _ => &[],
    };
    order.iter().position(|c| *c == cond).unwrap_or(order.len())
}

/// Options of one `minicell campaign` call.
#[derive(Clone, Debug)]
pub struct CampaignOptions {
    /// The group.
    pub group: String,
    /// `run` (default), `analyze` or `status`.
    pub stage: String,
    /// The work directory (default `out/campaign/GROUP`).
    pub work: Option<PathBuf>,
    /// The state directory (default `data/campaign/GROUP`).
    pub state: Option<PathBuf>,
    /// Where the phenotypes come from (default `data/phenotypes/GROUP`).
    pub phenotypes: Option<PathBuf>,
    /// Seeds.
    pub seeds: usize,
    /// Sweeps per run (default [`default_cap`]).
    pub cap: Option<u64>,
    /// Sweeps per turn.
    pub chunk: u64,
    /// Wall-clock budget of this call.
    pub budget: Option<Duration>,
    /// Runs at a time (0: every CPU).
    pub jobs: usize,
    /// Sweeps per frame.
    pub frame_sweeps: u64,
    /// Dipyramid subdivision of Fig. S1 (tests use small meshes).
    pub nshell: usize,
    /// Stop once every run has had this many turns (one chunk each) in
    /// this call, as if the budget had ended.
    pub rounds: Option<u64>,
    /// No per-chunk lines.
    pub quiet: bool,
    /// Advance only the runs of these conditions (`None`: every run);
    /// status and analysis still cover the whole group.
    pub conditions: Option<Vec<String>>,
}

/// Parses a duration such as `2h30m`, `90m`, `45s` or `1h`.
pub fn parse_budget(s: &str) -> Result<Duration> {
    let bad = || {
        Error::input(format!(
            "--budget {s}: not a duration (allowed: e.g. 2h30m, 90m, 45s; at least 1 s)"
        ))
    };
    let mut total = 0u64;
    let mut num = String::new();
    for c in s.trim().chars() {
        if c.is_ascii_digit() {
            num.push(c);
            continue;
        }
        let n: u64 = num.parse().map_err(|_| bad())?;
        num.clear();
        total += n * match c {
            'h' => 3600,
            'm' => 60,
            's' => 1,
            _ => return Err(bad()),
        };
    }
    if !num.is_empty() || total == 0 {
        return Err(bad());
    }
    Ok(Duration::from_secs(total))
}

/// `run.json` of a run in the state directory.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The run's name.
    pub name: String,
    /// Sweeps done at the last save.
    pub sweeps_done: u64,
    /// The run's cap.
    pub cap: u64,
    /// `finished` once the cap is reached.
    pub status: String,
    /// The last sweep whose `observables.csv` row is in a segment.
    pub saved_sweep: Option<u64>,
    /// Segments written (`observables/NNNN.csv.gz`).
    pub segments: u32,
    /// Which build ran which sweep range, in order.
    pub stretches: Vec<Stretch>,
    /// The state layout of its files ([`state::STATE_FORMAT`]; absent in
    /// the files of builds before it existed, which wrote layout 1).
    #[serde(default = "format_1")]
    pub format: u32,
}

fn format_1() -> u32 {
    1
}

/// One stretch of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stretch {
    /// `git describe` of the build.
    pub git: String,
    /// First sweep of the stretch.
    pub from_sweep: u64,
    /// Sweep at its end.
    pub to_sweep: u64,
    /// UTC date of the save (seconds since the epoch).
    pub saved_at: u64,
    /// Wall-clock seconds the stretch's turns took, each on its own
    /// worker thread (≈ core-seconds while there are no more workers than
    /// free cores); absent in the stretches of builds before it was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run_seconds: Option<f64>,
}

impl Stretch {
    /// Sweeps per second over the stretch, where its time was kept.
    pub fn rate(&self) -> Option<f64> {
        self.run_seconds
            .filter(|&t| t > 0.0)
            .map(|t| (self.to_sweep - self.from_sweep) as f64 / t)
    }
}

impl RunRecord {
    /// Reads a `run.json` (`None` if there is none); refuses one this build
    /// cannot read or whose layout is newer than [`state::STATE_FORMAT`].
    pub(super) fn read(path: &Path) -> Result<Option<RunRecord>> {
        match std::fs::read_to_string(path) {
            Ok(t) => {
                let rec: RunRecord =
                    serde_json::from_str(&t).map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
                if rec.format > state::STATE_FORMAT {
                    return Err(Error::input(format!(
                        "{}: format = {}, a state layout of a newer minicell (allowed: 1 to {}); use that build",
                        path.display(),
                        rec.format,
                        state::STATE_FORMAT
                    )));
                }
                Ok(Some(rec))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(Error::io(path, "read", &e)),
        }
    }
}

pub(super) fn gzip(bytes: &[u8]) -> Result<Vec<u8>> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(bytes)
        .and_then(|_| e.finish())
        .map_err(|e| Error::runtime(format!("gzip: {e}")))
}

pub(super) fn gunzip(path: &Path) -> Result<Vec<u8>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, "open", &e))?;
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(f)
        .read_to_end(&mut out)
        .map_err(|e| Error::input(format!("{}: not a gzip file as minicell wrote it: {e}", path.display())))?;
    Ok(out)
}

/// The scene text less its `mesh.input` line: the phenotype's absolute path
/// depends on where the work directory is, the rest of the scene must match.
fn portable(text: &str) -> String {
    text.lines()
        .filter(|l| !l.trim_start().starts_with("input = "))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The state directory: `--state`, or `data/campaign/GROUP`.
fn state_dir(o: &CampaignOptions, group: Group) -> PathBuf {
    o.state
        .clone()
        .unwrap_or_else(|| Path::new("data").join("campaign").join(group.name()))
}

struct Campaign {
    plan: Plan,
    state: PathBuf,
    runs: Vec<RunEntry>,
    seeds: Vec<(usize, Option<PhenotypeRecord>)>,
}

fn setup(o: &CampaignOptions) -> Result<Campaign> {
    let group = Group::from_name(&o.group)?;
    let work = o
        .work
        .clone()
        .unwrap_or_else(|| Path::new("out").join("campaign").join(group.name()));
    let state = state_dir(o, group);
    let from = group.has_phenotype().then(|| {
        o.phenotypes
            .clone()
            .unwrap_or_else(|| Path::new("data").join("phenotypes").join(group.name()))
    });
    let ro = Options {
        group: o.group.clone(),
        dir: Some(work),
        seeds: o.seeds,
        stage: "shear".into(),
        jobs: o.jobs,
        sweeps: Some(o.cap.unwrap_or(default_cap(group))),
        frame_sweeps: o.frame_sweeps,
        from_phenotypes: from,
        nshell: o.nshell,
        quiet: true,
        snapshot_frames: Some(
            state_snapshot_frames(group)
                .min(o.cap.unwrap_or(default_cap(group)) / o.frame_sweeps)
                .max(1),
        ),
        ..Options::default()
    };
    let plan = super::plan(&ro)?;
    super::prepare(&plan)?;
    let mut seeds: Vec<(usize, Option<PhenotypeRecord>)> = (0..plan.seeds).map(|k| (k, None)).collect();
    if let Some(src) = &plan.from_phenotypes {
        super::import_phenotypes(&plan, src)?;
        seeds = super::read_phenotypes(&plan)?
            .into_iter()
            .enumerate()
            .map(|(k, p)| (k, Some(p)))
            .collect();
    }
    let mut runs = shear::entries(&plan, &seeds)?;
    runs.sort_by_key(|r| (priority(group, condition_of(r)), r.replica));
    shear::write_points(&plan, &runs)?;
    Ok(Campaign {
        plan,
        state,
        runs,
        seeds,
    })
}

/// A run's condition, as its entry labels it.
fn condition_of(r: &RunEntry) -> &str {
    r.labels
        .iter()
        .find(|[axis, _]| axis == "condition")
        .map_or("", |[_, c]| c.as_str())
}

/// Checks `--conditions` against the group's conditions, before anything
/// is written.
fn check_conditions(group: Group, want: Option<&[String]>) -> Result<()> {
    let Some(want) = want else { return Ok(()) };
    let known: Vec<String> = group.conditions().into_iter().map(|c| c.name).collect();
    if want.is_empty() {
        return Err(Error::input(format!(
            "--conditions: an empty list (allowed: one or more of {}, comma-separated)",
            known.join(", ")
        )));
    }
    for w in want {
        if !known.contains(w) {
            return Err(Error::input(format!(
                "--conditions {w}: not a condition of the {} group (allowed: {})",
                group.name(),
                known.join(", ")
            )));
        }
    }
    Ok(())
}

fn run_dir(c: &Campaign, r: &RunEntry) -> PathBuf {
    shear::shear_dir(&c.plan).join(sweep::run_dir(&r.name))
}

/// Restores a run from the state's `checkpoint.gz` when it has no local
/// checkpoint, or an older one (the state came from another machine). Its
/// rows so far stay in the state's segments; the local CSVs start empty and
/// collect the rows of this stretch.
fn restore(c: &Campaign, r: &RunEntry) -> Result<bool> {
    let dir = run_dir(c, r);
    let ck = c.state.join(&r.name).join("checkpoint.gz");
    if !ck.exists() {
        return Ok(false);
    }
    let bytes = gunzip(&ck)?;
    let st: RunState = checkpoint::decode(&ck, &bytes)?;
    if let Some((local, _)) = sweeps_of(&dir) {
        if local >= st.engine.sweeps {
            return Ok(false);
        }
        crate::rundir::remove_run(&dir)?;
    }
    if portable(&st.scene_text) != portable(&r.scene_text) {
        return Err(Error::input(format!(
            "{}: a run of another scene than this campaign's {} (cap, frame length, seeds or phenotype differ; allowed: the same options as the campaign that wrote it)",
            ck.display(),
            r.name
        )));
    }
    crate::run::continue_in(&dir, st, false, true, Some(&r.scene_text))?;
    Ok(true)
}

fn sweeps_of(dir: &Path) -> Option<(u64, bool)> {
    let st = checkpoint::read(&dir.join("checkpoint")).ok()?;
    Some((st.engine.sweeps, st.finished))
}

/// A run's record as it was when this call started: the rows of this call
/// go into one segment after the ones already there.
#[derive(Clone, Debug)]
struct Base {
    name: String,
    saved_sweep: Option<u64>,
    segments: u32,
}

fn bases(c: &Campaign) -> Result<Vec<Base>> {
    c.runs
        .iter()
        .map(|r| {
            let rec = RunRecord::read(&c.state.join(&r.name).join("run.json"))?.unwrap_or_default();
            Ok(Base {
                name: r.name.clone(),
                saved_sweep: rec.saved_sweep,
                segments: rec.segments,
            })
        })
        .collect()
}

/// Writes what the state directory keeps of run `r`, and returns the run's
/// `(sweeps done, finished)` as its checkpoint says (None: not started), so
/// the caller need not read it again ([`sweeps_of`]). It reads only that
/// run's work directory and writes only its state directory, so it may run
/// while other runs are advancing.
/// `seconds` is the wall time of the turn being saved, added to the
/// stretch of this build.
fn save_run(c: &Campaign, base: &[Base], r: &RunEntry, seconds: f64) -> Result<Option<(u64, bool)>> {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let dir = run_dir(c, r);
    let Ok(ck) = std::fs::read(dir.join("checkpoint")) else {
        return Ok(None);
    };
    let st = checkpoint::decode(&dir.join("checkpoint"), &ck)?;
    let sd = c.state.join(&r.name);
    std::fs::create_dir_all(sd.join("observables")).map_err(|e| Error::io(&sd, "create", &e))?;
    let rp = sd.join("run.json");
    let mut rec = RunRecord::read(&rp)?.unwrap_or_else(|| RunRecord {
        name: r.name.clone(),
        cap: c.plan.sweeps,
        ..RunRecord::default()
    });
    // A run that has not advanced since its last save keeps its saved
    // files byte for byte: its local checkpoint differs from the saved
    // one only in what ties it to this machine's work directory, and
    // rewriting it would grow the committed history for nothing.
    let progress = Some((st.engine.sweeps, st.finished));
    if rec.sweeps_done == st.engine.sweeps && sd.join("checkpoint.gz").exists() {
        return Ok(progress);
    }
    let b = base.iter().find(|b| b.name == r.name).cloned().unwrap_or(Base {
        name: r.name.clone(),
        saved_sweep: None,
        segments: 0,
    });
    // the rows of this call, rewritten as one segment at every save
    let series_csv =
        |series: Series| std::fs::read_to_string(dir.join(format!("{}.csv", series.name()))).unwrap_or_default();
    let write_segment = |series: Series, seg: &str, k: u32| -> Result<()> {
        let d = sd.join(series.name());
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, "create", &e))?;
        let name = d.join(format!("{k:04}.csv.gz"));
        checkpoint::write_atomic(&name, &gzip(state::thin_csv(seg, series.dropped()).as_bytes())?)
    };
    let (seg, last) = rows_after(&series_csv(Series::Observables), b.saved_sweep);
    if let Some(seg) = seg {
        rec.segments = b.segments + 1;
        write_segment(Series::Observables, &seg, rec.segments)?;
        rec.saved_sweep = last;
        if analysis::reads_clusters(c.plan.group, condition_of(r)) {
            let csv = series_csv(Series::Clusters);
            let seg = rows_after(&csv, b.saved_sweep)
                .0
                .unwrap_or_else(|| csv.lines().next().unwrap_or("").into());
            write_segment(Series::Clusters, &seg, rec.segments)?;
        }
    }
    rec.format = state::STATE_FORMAT;
    for f in &st.frames {
        let Some(snap) = &f.snapshot else { continue };
        if f.frame % state_snapshot_frames(c.plan.group) != 0 {
            continue;
        }
        let out = sd.join("snapshots").join(format!("frame_{:06}.vtu.gz", f.frame));
        if out.exists() {
            continue;
        }
        let Ok(d) = crate::vtu::read(&dir.join(snap)) else {
            continue;
        };
        std::fs::create_dir_all(sd.join("snapshots")).map_err(|e| Error::io(&sd, "create", &e))?;
        checkpoint::write_atomic(&out, &gzip(reduced_vtu(&d, f.sweep).as_bytes())?)?;
    }
    checkpoint::write_atomic(&sd.join("checkpoint.gz"), &gzip(&ck)?)?;
    let from = rec.stretches.last().map_or(0, |s| s.to_sweep);
    if st.engine.sweeps > from {
        match rec.stretches.last_mut() {
            // A stretch of this build that kept no time is one of a build
            // with the same hash and older code (a rebuilt work tree): its
            // time stays unknown rather than partly counted.
            Some(s) if s.git == crate::GIT_HASH => {
                s.to_sweep = st.engine.sweeps;
                s.saved_at = now;
                s.run_seconds = s.run_seconds.map(|t| t + seconds);
            }
            _ => rec.stretches.push(Stretch {
                git: crate::GIT_HASH.into(),
                from_sweep: from,
                to_sweep: st.engine.sweeps,
                saved_at: now,
                run_seconds: Some(seconds),
            }),
        }
    }
    rec.sweeps_done = st.engine.sweeps;
    rec.status = if st.finished { "finished" } else { "running" }.into();
    let json = serde_json::to_string_pretty(&rec).map_err(|e| Error::runtime(format!("run.json: {e}")))?;
    checkpoint::write_atomic(&rp, json.as_bytes())?;
    Ok(progress)
}

/// The rows of a CSV text (header first) whose `sweep` is after `saved`
/// (all of them when `None`), with the header, and the last such sweep
/// (`saved` when there is none); `None` when no row is new.
fn rows_after(csv: &str, saved: Option<u64>) -> (Option<String>, Option<u64>) {
    let mut lines = csv.lines();
    let header = lines.next().unwrap_or("");
    let Some(col) = header.split(',').position(|h| h == "sweep") else {
        return (None, saved);
    };
    let mut seg = format!("{header}\n");
    let mut last = saved;
    for l in lines {
        let Some(sw) = l.split(',').nth(col).and_then(|x| x.parse::<u64>().ok()) else {
            continue;
        };
        if saved.is_none_or(|s| sw > s) {
            seg.push_str(l);
            seg.push('\n');
            last = Some(sw);
        }
    }
    (Some(seg).filter(|_| last != saved), last)
}

/// A snapshot reduced to what shape plots need: positions (single
/// precision), triangles and the protein flag, as ASCII VTU.
fn reduced_vtu(d: &crate::vtu::VtuData, sweep: u64) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let (n, t) = (d.points.len(), d.triangles.len());
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<FieldData><DataArray type=\"UInt64\" Name=\"sweep\" NumberOfTuples=\"1\" format=\"ascii\">{sweep}</DataArray></FieldData>\n<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{t}\">\n<PointData>\n<DataArray type=\"Float64\" Name=\"spontaneous_curvature\" format=\"ascii\">"
    );
    let c0 = d.spontaneous_curvature.clone().unwrap_or_else(|| vec![0.0; n]);
    for c in &c0 {
        let _ = write!(s, "{c} ");
    }
    let _ = writeln!(s, "\n</DataArray>\n</PointData>\n<Points>\n<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">");
    for p in &d.points {
        let _ = writeln!(s, "{} {} {}", p.x as f32, p.y as f32, p.z as f32);
    }
    let _ = writeln!(
        s,
        "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">"
    );
    for tr in &d.triangles {
        let _ = writeln!(s, "{} {} {}", tr[0], tr[1], tr[2]);
    }
    let _ = writeln!(
        s,
        "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">"
    );
    for k in 1..=t {
        let _ = write!(s, "{} ", 3 * k);
    }
    let _ = writeln!(
        s,
        "\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    );
    for _ in 0..t {
        s.push_str("5 ");
    }
    s.push_str("\n</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// How a `run` stage ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CampaignEnd {
    /// Every run reached its cap.
    Finished,
    /// The budget (or `--rounds`) ended.
    Budget,
    /// A stop signal.
    Interrupted,
}

/// Runs (or continues) the campaign until every run is at its cap, the
/// budget ends or a signal arrives; saves a run's state after each of its
/// turns, so that a killed process loses at most the turns in progress.
pub fn run(o: &CampaignOptions) -> Result<(CampaignEnd, Vec<String>)> {
    check_conditions(Group::from_name(&o.group)?, o.conditions.as_deref())?;
    let c = setup(o)?;
    let chosen: Vec<bool> = c
        .runs
        .iter()
        .map(|r| {
            o.conditions
                .as_ref()
                .is_none_or(|w| w.iter().any(|w| w == condition_of(r)))
        })
        .collect();
    let mut lines = Vec::new();
    let mut restored = 0;
    for r in &c.runs {
        if restore(&c, r)? {
            restored += 1;
        }
    }
    if restored > 0 {
        lines.push(format!("restored {restored} runs from {}", c.state.display()));
    }
    let base = bases(&c)?;
    let started = Instant::now();
    let budget_hit = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    // Set once this call's runs are done: a timer that wakes after that
    // stops nothing (a later group of the same command has its own).
    let returned = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    if let Some(b) = o.budget {
        let (hit, returned) = (budget_hit.clone(), returned.clone());
        std::thread::spawn(move || {
            std::thread::sleep(b);
            if !returned.load(Ordering::SeqCst) {
                hit.store(true, Ordering::SeqCst);
                INTERRUPTED.store(true, Ordering::SeqCst);
            }
        });
    }
    let jobs = c.plan.jobs.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("minicell-campaign-{i}"))
        .build()
        .map_err(|e| Error::runtime(format!("cannot start {jobs} worker threads: {e}")))?;
    let cap = c.plan.sweeps;
    // Per run: its progress as `chunk_order` reads it, whether a thread
    // holds it, and its turns in this call. A thread that ends a turn saves
    // that run and takes the least advanced free run at once, so no core
    // idles while another finishes its turn (rounds with a barrier left one
    // of two cores idle for a quarter of the time with three runs).
    let slots: Vec<Slot> = c
        .runs
        .iter()
        .zip(&chosen)
        .map(|(r, &on)| Slot {
            // a run left out by `--conditions` counts as finished for this call
            progress: if on {
                sweeps_of(&run_dir(&c, r))
            } else {
                Some((0, true))
            },
            busy: false,
            turns: 0,
        })
        .collect();
    let sched = std::sync::Mutex::new(slots);
    let failed = std::sync::atomic::AtomicBool::new(false);
    let worker = || -> Result<()> {
        loop {
            if INTERRUPTED.load(Ordering::SeqCst) || failed.load(Ordering::SeqCst) {
                return Ok(());
            }
            let (k, done) = {
                let mut sl = sched.lock().expect("campaign scheduler");
                let Some(k) = next_run(&sl, o.rounds) else {
                    // every unfinished run is held by another thread (or out
                    // of turns): the set only shrinks, so this thread is done
                    return Ok(());
                };
                sl[k].busy = true;
                sl[k].turns += 1;
                (k, sl[k].progress.map_or(0, |x| x.0))
            };
            let r = &c.runs[k];
            let t = Instant::now();
            let opts = RunOptions {
                stop_after: Some(turn_end(done, o.chunk, cap)),
                quiet: true,
                ..RunOptions::default()
            };
            let turn = sweep::run_one(&shear::shear_dir(&c.plan), r, &opts)
                .map_err(|e| Error::runtime(format!("{}: {e}", r.name)))
                .and_then(|_| save_run(&c, &base, r, t.elapsed().as_secs_f64()));
            let now = match turn {
                Ok(now) => now,
                Err(e) => {
                    failed.store(true, Ordering::SeqCst);
                    return Err(e);
                }
            };
            {
                let mut sl = sched.lock().expect("campaign scheduler");
                sl[k].progress = now;
                sl[k].busy = false;
            }
            if !o.quiet {
                let now = now.map_or(0, |x| x.0);
                let secs = t.elapsed().as_secs_f64();
                let rate = if secs > 0.0 { (now - done) as f64 / secs } else { 0.0 };
                eprintln!(
                    "minicell campaign {}: {} at {now} / {cap} sweeps ({rate:.0} sweeps/s, {:.0} s into this call)",
                    c.plan.group.name(),
                    r.name,
                    started.elapsed().as_secs_f64()
                );
            }
        }
    };
    let results: Vec<Result<()>> = pool.install(|| (0..jobs).into_par_iter().map(|_| worker()).collect());
    returned.store(true, Ordering::SeqCst);
    if let Some(e) = results.into_iter().find_map(|r| r.err()) {
        return Err(e);
    }
    let all_done = sched
        .into_inner()
        .expect("campaign scheduler")
        .iter()
        .all(|s| s.progress.is_some_and(|p| p.1));
    let end = if INTERRUPTED.load(Ordering::SeqCst) && !budget_hit.load(Ordering::SeqCst) {
        CampaignEnd::Interrupted
    } else if all_done {
        CampaignEnd::Finished
    } else {
        // the budget ended, or every run used its `--rounds` turns
        CampaignEnd::Budget
    };
    lines.push(status_table(&c)?);
    Ok((end, lines))
}

/// Where a run's turn ends: `chunk` sweeps on, rounded up to a multiple of
/// [`minicell::REFRESH_SWEEPS`] (the engine re-sums its cached vertex
/// geometry there, so the checkpoint needs no copy of the sums: 40 % of a
/// compressed checkpoint of the 1447-vertex mesh), and never past the cap.
/// Where a turn ends changes no bit of the trajectory.
fn turn_end(done: u64, chunk: u64, cap: u64) -> u64 {
    (done + chunk)
        .div_ceil(minicell::REFRESH_SWEEPS)
        .saturating_mul(minicell::REFRESH_SWEEPS)
        .min(cap)
}

/// The unfinished runs in the order threads take them, given each run's
/// `(sweeps done, finished)` (None: not started): least advanced first, ties
/// in list (priority) order.
fn chunk_order(progress: &[Option<(u64, bool)>]) -> Vec<usize> {
    let mut k: Vec<(u64, usize)> = progress
        .iter()
        .enumerate()
        .filter_map(|(k, p)| match p {
            Some((_, true)) => None,
            p => Some((p.map_or(0, |x| x.0), k)),
        })
        .collect();
    k.sort_unstable();
    k.into_iter().map(|(_, k)| k).collect()
}

/// One run as the scheduler of [`run`] sees it.
struct Slot {
    /// `(sweeps done, finished)` in the work directory (None: not started).
    progress: Option<(u64, bool)>,
    /// A thread is running its turn.
    busy: bool,
    /// Turns taken in this call.
    turns: u64,
}

/// The run a free thread takes next: the least advanced one (ties in
/// priority order) that is unfinished, held by no thread and, with
/// `--rounds`, has turns left.
fn next_run(slots: &[Slot], rounds: Option<u64>) -> Option<usize> {
    let p: Vec<Option<(u64, bool)>> = slots
        .iter()
        .map(|s| {
            let out = s.busy || rounds.is_some_and(|n| s.turns >= n);
            if out {
                Some((0, true))
            } else {
                s.progress
            }
        })
        .collect();
    chunk_order(&p).first().copied()
}

/// Sweeps done / cap per run, as a Markdown table (from the state).
fn status_table(c: &Campaign) -> Result<String> {
    use std::fmt::Write as _;
    let mut s = String::from(
        "| run | sweeps done / cap | τ done | status | stretches (build: sweeps) |\n|---|---|---|---|---|\n",
    );
    for r in &c.runs {
        let rec = RunRecord::read(&c.state.join(&r.name).join("run.json"))?.unwrap_or_default();
        let stretches: Vec<String> = rec
            .stretches
            .iter()
            .map(|x| {
                let rate = x.rate().map_or(String::new(), |v| format!(" ({v:.0} sweeps/s)"));
                format!("{}: {}–{}{rate}", x.git, x.from_sweep, x.to_sweep)
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} / {} | {:.0} | {} | {} |",
            r.name,
            rec.sweeps_done,
            c.plan.sweeps,
            rec.sweeps_done as f64 / crate::scene::SWEEPS_PER_TAU as f64,
            if rec.status.is_empty() {
                "not started"
            } else {
                &rec.status
            },
            stretches.join("; ")
        );
    }
    Ok(s)
}

/// Rewrites the state's segments of older builds as this build keeps them
/// ([`state::compact`]); returns the state directory and what was done.
/// Nothing is run and no work directory is made.
pub fn compact(o: &CampaignOptions) -> Result<(PathBuf, state::Compacted)> {
    let dir = state_dir(o, Group::from_name(&o.group)?);
    let c = state::compact(&dir)?;
    Ok((dir, c))
}

/// The state's status table without running anything.
pub fn status(o: &CampaignOptions) -> Result<String> {
    let c = setup(o)?;
    status_table(&c)
}

/// Rebuilds every run's time series from the state's segments in
/// `WORK/from-state/` and runs the group's analysis there: `verdict.json`,
/// `plots/`, `report.md`. Nothing is run.
pub fn analyze(o: &CampaignOptions) -> Result<Summary> {
    let c = setup(o)?;
    let mut plan = c.plan.clone();
    plan.dir = c.plan.dir.join("from-state");
    plan.stage = super::Stage::Analyze;
    super::prepare(&plan)?;
    if let Some(src) = &plan.from_phenotypes {
        super::import_phenotypes(&plan, src)?;
    }
    let obs_columns = state::columns_of::<crate::observables::Observables>()?;
    let cluster_columns = state::columns_of::<crate::observables::ClusterRow>()?;
    for r in &c.runs {
        let sd = c.state.join(&r.name);
        let Some(rec) = RunRecord::read(&sd.join("run.json"))? else {
            continue;
        };
        let out = shear::shear_dir(&plan).join(sweep::run_dir(&r.name));
        std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, "create", &e))?;
        // every observables segment must be there; the cluster segments
        // start with the stretch that first kept them (layout 2)
        let rebuild = |series: Series, columns: &[String]| -> Result<()> {
            let segs = (1..=rec.segments)
                .map(|k| sd.join(series.name()).join(format!("{k:04}.csv.gz")))
                .filter(|p| series == Series::Observables || p.exists())
                .map(|p| String::from_utf8(gunzip(&p)?).map_err(|e| Error::input(format!("{}: {e}", p.display()))))
                .collect::<Result<Vec<_>>>()?;
            let csv = state::join_segments(columns, &segs, series.dropped());
            checkpoint::write_atomic(&out.join(format!("{}.csv", series.name())), csv.as_bytes())
        };
        rebuild(Series::Observables, &obs_columns)?;
        if analysis::reads_clusters(c.plan.group, condition_of(r)) {
            rebuild(Series::Clusters, &cluster_columns)?;
        }
        // the time of the stretches that kept it, and how many sweeps that is
        let timed = rec
            .stretches
            .iter()
            .filter_map(|x| x.run_seconds.map(|t| (t, x.to_sweep - x.from_sweep)));
        let (seconds, timed_sweeps) = timed.fold((0.0, 0), |(t, n), (dt, dn)| (t + dt, n + dn));
        let summary = serde_json::json!({
            "status": if rec.status == "finished" { "finished" } else { "running" },
            "sweeps_done": rec.sweeps_done,
            "sweeps_total": rec.cap,
            "wall_time_total_s": seconds,
            "timed_sweeps": timed_sweeps,
        });
        checkpoint::write_atomic(&out.join("summary.json"), summary.to_string().as_bytes())?;
    }
    let started = Instant::now();
    super::analyze(&plan, c.seeds.clone(), Summary::default(), |plan, loaded| {
        let (shear_core_s, shear_timed) = super::report::shear_core_seconds(plan, loaded);
        super::report::Timing {
            phenotype_wall_s: 0.0,
            shear_core_s,
            shear_timed,
            shear_wall_s: None,
            this_call_s: started.elapsed().as_secs_f64(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_budget("2h30m").unwrap(), Duration::from_secs(9000));
        assert_eq!(parse_budget("90m").unwrap(), Duration::from_secs(5400));
        assert_eq!(parse_budget("45s").unwrap(), Duration::from_secs(45));
        for bad in ["", "2", "h", "2x", "0s", "-1h"] {
            assert!(parse_budget(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn turns_end_where_the_engine_re_sums_and_never_past_the_cap() {
        assert_eq!(minicell::REFRESH_SWEEPS, 100);
        assert_eq!(turn_end(6_958_978, 100_000, 10_000_000), 7_059_000);
        assert_eq!(turn_end(7_059_000, 100_000, 10_000_000), 7_159_000);
        assert_eq!(turn_end(9_958_978, 100_000, 10_000_000), 10_000_000);
        assert_eq!(turn_end(0, 120, 300), 200);
        assert_eq!(turn_end(200, 120, 250), 250);
    }

    #[test]
    fn rounds_take_the_least_advanced_runs_first() {
        let p = [
            Some((500, false)),
            Some((300, false)),
            None,
            Some((900, true)),
            Some((300, false)),
        ];
        assert_eq!(chunk_order(&p), vec![2, 1, 4, 0]);
        assert!(chunk_order(&[Some((1, true))]).is_empty());
    }

    #[test]
    fn a_free_thread_takes_the_least_advanced_run_no_other_thread_holds() {
        let slot = |progress, busy, turns| Slot { progress, busy, turns };
        let mut s = vec![
            slot(Some((500, false)), false, 0),
            slot(Some((300, false)), true, 1),
            slot(None, false, 0),
            slot(Some((900, true)), false, 0),
        ];
        assert_eq!(next_run(&s, None), Some(2));
        s[2].busy = true;
        // the held run at 300 is skipped, the finished one never taken
        assert_eq!(next_run(&s, None), Some(0));
        s[0].busy = true;
        assert_eq!(next_run(&s, None), None);
        // with `--rounds 1` a run that had its turn waits for the next call
        s[1].busy = false;
        assert_eq!(next_run(&s, None), Some(1));
        assert_eq!(next_run(&s, Some(1)), None);
        assert_eq!(next_run(&s, Some(2)), Some(1));
    }

    #[test]
    fn portable_text_ignores_only_the_mesh_input_line() {
        let a = "seed = 1\n[mesh]\ninput = \"/a/seed-0.vtu\"   # x\n[run]\nsweeps = 5";
        let b = "seed = 1\n[mesh]\ninput = \"/b/seed-0.vtu\"   # x\n[run]\nsweeps = 5";
        assert_eq!(portable(a), portable(b));
        assert_ne!(portable(a), portable(&b.replace("sweeps = 5", "sweeps = 6")));
    }
}
