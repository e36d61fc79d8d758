//! `minicell reproduce NAME`: the paper's scenes (MODEL.md §9), from one
//! command, with statistics over seeds, plots, a `verdict.json` and a
//! `report.md` fragment for `docs/REPRODUCTION.md`.
//!
//! Stages (`--stage`, default `all`):
//!
//! 1. **phenotype** (not for `fig-s1`): per seed, the dipyramid with random
//!    proteins at the group's (E_ad, F, ρ), no shear, run until the
//!    phenotype criterion of [`criteria`] holds (or the sweep budget ends),
//!    oriented (polar: polarity along +x; two-arc: body axis along x) and
//!    saved as `DIR/phenotypes/seed-K.vtu` + `seed-K.json`
//!    ([`phenotype`]). The protein-exchange move may speed this up
//!    (`--exchange`, recorded in the JSON).
//! 2. **shear**: per seed and condition, a run from the saved phenotype
//!    (Fig. S1: from the dipyramid) with the paper's move set
//!    ([`shear`]); the runs are a `minicell sweep` directory `DIR/shear/`.
//! 3. **analyze** (after `shear`, or alone): the measured criteria
//!    ([`analysis`]) → `DIR/verdict.json`, `DIR/plots/*.png` ([`plots`]),
//!    `DIR/report.md` ([`report`]).
//!
//! Every stage can be interrupted (Ctrl-C) and continues when the same
//! command is run again: finished phenotypes and runs are kept, interrupted
//! ones resume from their checkpoints. A call with other options refuses a
//! directory that holds results of different options (unless `--force`).

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

pub mod analysis;
pub mod campaign;
pub mod criteria;
mod csvtail;
pub mod groups;
pub mod phenotype;
pub mod plots;
pub mod report;
pub mod shear;
pub mod state;
pub mod stats;

pub use groups::Group;
use phenotype::PhenotypeRecord;

use crate::checkpoint;
use crate::error::{Error, Result};
use crate::run::INTERRUPTED;
use crate::sweep::derive_seed;

/// Seeds per group unless `--seeds`.
pub const DEFAULT_SEEDS: usize = 3;
/// Default `--phenotype-min-sweeps`: 200 τ.
pub const DEFAULT_PHENOTYPE_MIN_SWEEPS: u64 = 400_000;
/// Default `--phenotype-max-sweeps`: 5000 τ (the issue expects 10⁶–10⁷ sweeps).
pub const DEFAULT_PHENOTYPE_MAX_SWEEPS: u64 = 10_000_000;
/// Default `--exchange`: protein-exchange trials per vertex per sweep in
/// the phenotype stage. Off: at the scenes' parameters only 10⁻⁵ – 10⁻⁴ of
/// the trials are accepted (a protein carries its curvature bump, and moving
/// it off the bump costs ~25 k_BT), so the move costs time and buys nothing;
/// the seeded placement (`--placement seeded`) is what shortens formation.
pub const DEFAULT_EXCHANGE: f64 = 0.0;
/// Mixed into the group seed for the shear runs' seeds.
pub const SHEAR_SEED_SALT: u64 = 0x5348_4541_5253_5445;
/// Files and folders `reproduce` writes in DIR.
pub const OUTPUTS: &[&str] = &[
    "reproduce.json",
    "phenotypes",
    "shear",
    "plots",
    "verdict.json",
    "report.md",
];

/// Which stages one call runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stage {
    /// Form and save the phenotypes only.
    Phenotype,
    /// The shear runs (from saved phenotypes), then the analysis.
    Shear,
    /// Only the analysis of existing runs.
    Analyze,
    /// Phenotype, shear, analysis.
    All,
}

impl Stage {
    /// Parses `phenotype | shear | analyze | all`.
    pub fn from_name(s: &str) -> Result<Stage> {
        match s {
            "phenotype" => Ok(Stage::Phenotype),
            "shear" => Ok(Stage::Shear),
            "analyze" => Ok(Stage::Analyze),
            "all" => Ok(Stage::All),
            _ => Err(Error::input(format!(
                "reproduce: --stage {s} is not a stage (allowed: phenotype, shear, analyze, all)"
            ))),
        }
    }

    fn phenotype(self) -> bool {
        matches!(self, Stage::Phenotype | Stage::All)
    }

    fn shear(self) -> bool {
        matches!(self, Stage::Shear | Stage::All)
    }
}

/// The command-line options (unresolved; see [`plan`]).
#[derive(Clone, Debug)]
pub struct Options {
    /// The group name.
    pub group: String,
    /// Output directory (default `out/reproduce/NAME`).
    pub dir: Option<PathBuf>,
    /// Seeds.
    pub seeds: usize,
    /// Stage name.
    pub stage: String,
    /// Parallel runs (0 = the available parallelism).
    pub jobs: usize,
    /// Base seed (default: the group's, as in `scenes/`).
    pub seed: Option<u64>,
    /// Least sweeps before the phenotype criterion may hold.
    pub phenotype_min_sweeps: Option<u64>,
    /// Most sweeps of a phenotype run.
    pub phenotype_max_sweeps: Option<u64>,
    /// Seeded pancake: sweeps of the protein-free spreading run before the
    /// phenotype run (default [`phenotype::PRESPREAD_SWEEPS`]).
    pub prespread_sweeps: Option<u64>,
    /// Sweeps of each shear run.
    pub sweeps: Option<u64>,
    /// Sweeps per frame.
    pub frame_sweeps: u64,
    /// Protein-exchange rate of the phenotype stage.
    pub exchange: f64,
    /// `seeded` (default: the group's aggregate is placed, see
    /// [`crate::placement`]) or `random` (MODEL.md §2.2) proteins for the
    /// phenotype stage.
    pub placement: String,
    /// Start the shear stage from the phenotypes in this directory.
    pub from_phenotypes: Option<PathBuf>,
    /// Leave out the seeds whose phenotype did not form.
    pub skip_unformed: bool,
    /// Dipyramid subdivision (17 = the paper's mesh; smaller for tests).
    pub nshell: usize,
    /// Replace the results of the stages this call runs.
    pub force: bool,
    /// No progress bars.
    pub quiet: bool,
    /// Shear runs: a snapshot every this many frames (default: 50 snapshots per run).
    pub snapshot_frames: Option<u64>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            group: String::new(),
            dir: None,
            seeds: DEFAULT_SEEDS,
            stage: "all".into(),
            jobs: 0,
            seed: None,
            phenotype_min_sweeps: None,
            phenotype_max_sweeps: None,
            prespread_sweeps: None,
            sweeps: None,
            frame_sweeps: crate::scene::SWEEPS_PER_TAU,
            exchange: DEFAULT_EXCHANGE,
            placement: "seeded".into(),
            from_phenotypes: None,
            skip_unformed: false,
            nshell: groups::PAPER_NSHELL,
            force: false,
            quiet: false,
            snapshot_frames: None,
        }
    }
}

/// The resolved options of one call (written to `DIR/reproduce.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Plan {
    /// The group.
    pub group: Group,
    /// The stages of this call.
    pub stage: Stage,
    /// The output directory.
    pub dir: PathBuf,
    /// Seeds (indices 0 .. seeds).
    pub seeds: usize,
    /// The base seed.
    pub base_seed: u64,
    /// Dipyramid subdivision.
    pub nshell: usize,
    /// Its vertex count.
    pub n_vertices: usize,
    /// Sweeps per frame.
    pub frame_sweeps: u64,
    /// Least phenotype sweeps.
    pub phenotype_min_sweeps: u64,
    /// Most phenotype sweeps.
    pub phenotype_max_sweeps: u64,
    /// Seeded pancake: sweeps of the spreading run before the phenotype run.
    pub prespread_sweeps: u64,
    /// Sweeps per shear run.
    pub sweeps: u64,
    /// Exchange rate of the phenotype stage.
    pub exchange: f64,
    /// Seeded (true) or random protein placement in the phenotype stage.
    pub seeded: bool,
    /// Parallel runs.
    pub jobs: usize,
    /// Phenotype source directory.
    pub from_phenotypes: Option<PathBuf>,
    /// Leave out unformed phenotypes.
    pub skip_unformed: bool,
    /// Replace results.
    pub force: bool,
    /// No progress bars.
    pub quiet: bool,
    /// Shear runs: a snapshot every this many frames (`None`: 50 per run).
    pub snapshot_frames: Option<u64>,
}

impl Plan {
    /// The seed of seed index K's phenotype run.
    pub fn phenotype_seed(&self, k: usize) -> u64 {
        derive_seed(self.base_seed, k as u64)
    }

    /// The seed of seed index K's shear runs (shared by its conditions:
    /// common random numbers).
    pub fn shear_seed(&self, k: usize) -> u64 {
        derive_seed(self.base_seed ^ SHEAR_SEED_SALT, k as u64)
    }

    /// The substrate height: the dipyramid's bottom apex.
    pub fn substrate_height(&self) -> f64 {
        phenotype::substrate_height(self.nshell)
    }

    /// The command line that reproduces this plan's runs.
    pub fn command(&self) -> String {
        let mut s = format!(
            "minicell reproduce {} -o {} --seeds {} --frame-sweeps {} --sweeps {}",
            self.group.name(),
            self.dir.display(),
            self.seeds,
            self.frame_sweeps,
            self.sweeps
        );
        if self.group.has_phenotype() {
            match &self.from_phenotypes {
                Some(p) => s += &format!(" --from-phenotypes {}", p.display()),
                None => {
                    s += &format!(
                        " --phenotype-min-sweeps {} --phenotype-max-sweeps {} --exchange {} --placement {}",
                        self.phenotype_min_sweeps,
                        self.phenotype_max_sweeps,
                        self.exchange,
                        if self.seeded { "seeded" } else { "random" }
                    );
                    if self.seeded && self.group == Group::Pancake {
                        s += &format!(" --prespread-sweeps {}", self.prespread_sweeps);
                    }
                }
            }
        }
        if self.base_seed != self.group.base_seed() {
            s += &format!(" --seed {}", self.base_seed);
        }
        if self.nshell != groups::PAPER_NSHELL {
            s += &format!(" --nshell {}", self.nshell);
        }
        if self.skip_unformed {
            s += " --skip-unformed";
        }
        s
    }
}

/// Resolves and checks the options; errors name the option and the
/// allowed values.
pub fn plan(o: &Options) -> Result<Plan> {
    let group = Group::from_name(&o.group)?;
    let stage = Stage::from_name(&o.stage)?;
    let bad = |key: &str, v: String, allowed: &str| {
        Error::input(format!("reproduce: {key} = {v} is out of range (allowed: {allowed})"))
    };
    if o.seeds == 0 {
        return Err(bad("--seeds", "0".into(), "≥ 1"));
    }
    if o.seeds > 1000 {
        return Err(bad("--seeds", o.seeds.to_string(), "1 ..= 1000"));
    }
    if o.frame_sweeps == 0 {
        return Err(bad("--frame-sweeps", "0".into(), "≥ 1"));
    }
    if !(2..=300).contains(&o.nshell) {
        return Err(bad("--nshell", o.nshell.to_string(), "2 ..= 300"));
    }
    if !(o.exchange.is_finite() && (0.0..=1000.0).contains(&o.exchange)) {
        return Err(bad(
            "--exchange",
            o.exchange.to_string(),
            "0 ..= 1000 trials per vertex per sweep",
        ));
    }
    let sweeps = o.sweeps.unwrap_or(group.default_sweeps());
    if sweeps == 0 {
        return Err(bad("--sweeps", "0".into(), "≥ 1"));
    }
    let min = o.phenotype_min_sweeps.unwrap_or(DEFAULT_PHENOTYPE_MIN_SWEEPS);
    let max = o.phenotype_max_sweeps.unwrap_or(DEFAULT_PHENOTYPE_MAX_SWEEPS.max(min));
    if max == 0 {
        return Err(bad("--phenotype-max-sweeps", "0".into(), "≥ 1"));
    }
    if min > max {
        return Err(Error::input(format!(
            "reproduce: --phenotype-min-sweeps = {min} exceeds --phenotype-max-sweeps = {max} (allowed: min ≤ max)"
        )));
    }
    let prespread_sweeps = o.prespread_sweeps.unwrap_or(phenotype::PRESPREAD_SWEEPS);
    if prespread_sweeps == 0 {
        return Err(bad("--prespread-sweeps", "0".into(), "≥ 1"));
    }
    if !group.has_phenotype() {
        if stage == Stage::Phenotype {
            return Err(Error::input(
                "reproduce fig-s1: --stage phenotype: Fig. S1 has no phenotype stage (MODEL.md §9: it starts from the dipyramid; allowed: --stage shear, analyze or all)",
            ));
        }
        if o.from_phenotypes.is_some() {
            return Err(Error::input(
                "reproduce fig-s1: --from-phenotypes: Fig. S1 starts from the dipyramid and uses no phenotypes",
            ));
        }
    }
    let dir = o
        .dir
        .clone()
        .unwrap_or_else(|| Path::new("out").join("reproduce").join(group.name()));
    let jobs = if o.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        o.jobs
    };
    Ok(Plan {
        group,
        stage,
        dir,
        seeds: o.seeds,
        base_seed: o.seed.unwrap_or(group.base_seed()),
        nshell: o.nshell,
        n_vertices: minicell::builder::dipyramid_vertex_count(o.nshell),
        frame_sweeps: o.frame_sweeps,
        phenotype_min_sweeps: min,
        phenotype_max_sweeps: max,
        prespread_sweeps,
        sweeps,
        exchange: o.exchange,
        seeded: match o.placement.as_str() {
            "seeded" => true,
            "random" => false,
            other => {
                return Err(Error::input(format!(
                    "--placement {other}: not allowed (allowed: seeded | random)"
                )))
            }
        },
        jobs,
        from_phenotypes: o.from_phenotypes.clone(),
        skip_unformed: o.skip_unformed,
        force: o.force,
        quiet: o.quiet,
        snapshot_frames: o.snapshot_frames.filter(|&n| n > 0),
    })
}

/// How a call ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Every selected stage ran.
    Finished(Summary),
    /// Ctrl-C; run the same command again to continue.
    Interrupted,
}

/// What a finished call produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Phenotypes formed / present.
    pub phenotypes_formed: usize,
    /// Phenotypes present.
    pub phenotypes: usize,
    /// `verdict.json`, if written.
    pub verdict: Option<PathBuf>,
    /// `report.md`, if written.
    pub report: Option<PathBuf>,
    /// Plots written.
    pub plots: Vec<PathBuf>,
    /// Criteria reproduced / not / inconclusive / informational.
    pub counts: [usize; 4],
    /// Shear runs that failed: name and message.
    pub failed_runs: Vec<(String, String)>,
}

#[derive(Serialize)]
struct DirRecord<'a> {
    minicell_version: &'a str,
    git_hash: &'a str,
    group: &'a str,
    plan: &'a Plan,
    command: String,
}

fn remove(p: &Path) -> Result<()> {
    if p.is_dir() {
        std::fs::remove_dir_all(p).map_err(|e| Error::io(p, "remove", &e))
    } else if p.exists() {
        std::fs::remove_file(p).map_err(|e| Error::io(p, "remove", &e))
    } else {
        Ok(())
    }
}

/// Checks (or creates) DIR; `--force` removes the results of the stages
/// this call runs (and everything that depends on them).
pub(crate) fn prepare(plan: &Plan) -> Result<()> {
    let dir = &plan.dir;
    let rec = dir.join("reproduce.json");
    if dir.exists() {
        if !dir.is_dir() {
            return Err(Error::input(format!(
                "{}: output path exists and is not a directory",
                dir.display()
            )));
        }
        if rec.exists() {
            let v: serde_json::Value = std::fs::read_to_string(&rec)
                .ok()
                .and_then(|s| serde_json::from_str(&s).ok())
                .unwrap_or_default();
            let g = v.get("group").and_then(|g| g.as_str()).unwrap_or("?");
            if g != plan.group.name() {
                return Err(Error::input(format!(
                    "{}: holds a reproduction of `{g}`, not `{}` (allowed: a new or empty directory, or one of the same group)",
                    dir.display(),
                    plan.group.name()
                )));
            }
        } else {
            let empty = std::fs::read_dir(dir)
                .map_err(|e| Error::io(dir, "list", &e))?
                .next()
                .is_none();
            if !empty {
                return Err(Error::input(format!(
                    "{}: output directory exists, is not empty and was not written by `minicell reproduce` (allowed: a new or empty directory)",
                    dir.display()
                )));
            }
        }
        if plan.force {
            let mut gone: Vec<&str> = vec!["plots", "verdict.json", "report.md"];
            if plan.stage.shear() {
                gone.push("shear");
            }
            if plan.stage.phenotype() || plan.from_phenotypes.is_some() {
                gone.extend(["phenotypes", "shear"]);
            }
            for g in gone {
                remove(&dir.join(g))?;
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create the output directory", &e))?;
    let json = serde_json::to_string_pretty(&DirRecord {
        minicell_version: env!("CARGO_PKG_VERSION"),
        git_hash: crate::GIT_HASH,
        group: plan.group.name(),
        plan,
        command: plan.command(),
    })
    .map_err(|e| Error::runtime(format!("reproduce.json: {e}")))?;
    checkpoint::write_atomic(&rec, json.as_bytes())
}

fn pool(jobs: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .thread_name(|i| format!("minicell-reproduce-{i}"))
        .build()
        .map_err(|e| Error::runtime(format!("cannot start {jobs} worker threads: {e}")))
}

/// Runs the phenotype stage; `None` if interrupted.
fn phenotype_stage(plan: &Plan) -> Result<Option<Vec<PhenotypeRecord>>> {
    let multi = if plan.quiet {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    } else {
        MultiProgress::with_draw_target(ProgressDrawTarget::stderr_with_hz(4))
    };
    let style = ProgressStyle::with_template("  {prefix} {bar:30} {pos}/{len} sweeps {per_sec}  {msg}")
        .expect("valid template")
        .progress_chars("=> ");
    let results: Vec<Result<Option<PhenotypeRecord>>> = pool(plan.jobs.min(plan.seeds))?.install(|| {
        (0..plan.seeds)
            .into_par_iter()
            .with_max_len(1)
            .map(|k| {
                if INTERRUPTED.load(Ordering::SeqCst) {
                    return Ok(None);
                }
                let bar = if plan.quiet {
                    ProgressBar::hidden()
                } else {
                    let b = multi.add(ProgressBar::new(0));
                    b.set_style(style.clone());
                    b.set_prefix(format!("seed-{k}"));
                    b
                };
                let r = phenotype::form(plan, k, &bar);
                bar.finish_and_clear();
                multi.remove(&bar);
                if let Ok(Some(rec)) = &r {
                    let line = format!(
                        "minicell: {} phenotype seed-{k}: {} after {} sweeps",
                        plan.group.name(),
                        if rec.formed { "formed" } else { "NOT formed" },
                        rec.sweeps
                    );
                    match (plan.quiet, multi.is_hidden()) {
                        (true, _) => {}
                        (false, true) => eprintln!("{line}"),
                        (false, false) => {
                            let _ = multi.println(line);
                        }
                    }
                }
                r
            })
            .collect()
    });
    let mut out = Vec::new();
    for r in results {
        match r? {
            Some(rec) => out.push(rec),
            None => return Ok(None),
        }
    }
    Ok(Some(out))
}

/// Copies the phenotypes of `src` (or `src/NAME`) into DIR/phenotypes.
/// With `--stage phenotype` a seed that `src` lacks altogether (neither
/// file) is left for the phenotype stage to form, so that a shipped set
/// can be extended by more seeds without forming the shipped ones again.
pub(crate) fn import_phenotypes(plan: &Plan, src: &Path) -> Result<()> {
    let base = if src.join("seed-0.json").exists() {
        src.to_path_buf()
    } else if src.join(plan.group.name()).join("seed-0.json").exists() {
        src.join(plan.group.name())
    } else {
        return Err(Error::input(format!(
            "{}: --from-phenotypes: no seed-0.json here or in {}/ (allowed: a directory with seed-K.vtu and seed-K.json for K = 0 .. {}, as written by --stage phenotype)",
            src.display(),
            plan.group.name(),
            plan.seeds - 1
        )));
    };
    let dst = plan.dir.join("phenotypes");
    std::fs::create_dir_all(&dst).map_err(|e| Error::io(&dst, "create", &e))?;
    for k in 0..plan.seeds {
        let absent = |ext: &str| !base.join(format!("seed-{k}.{ext}")).exists();
        if plan.stage == Stage::Phenotype && absent("json") && absent("vtu") {
            continue;
        }
        for ext in ["json", "vtu"] {
            let from = base.join(format!("seed-{k}.{ext}"));
            let to = dst.join(format!("seed-{k}.{ext}"));
            let bytes = std::fs::read(&from).map_err(|e| {
                Error::input(format!(
                    "{}: cannot read the phenotype of seed {k} ({e}); --seeds {} needs seed-0 … seed-{} (allowed: --seeds up to the number of shipped phenotypes)",
                    from.display(),
                    plan.seeds,
                    plan.seeds - 1
                ))
            })?;
            if ext == "json" {
                read_phenotype(&from, plan)?;
            }
            if let Ok(have) = std::fs::read(&to) {
                if have != bytes {
                    return Err(Error::input(format!(
                        "{}: differs from {} (allowed: the same phenotypes, a new -o DIR, or --force)",
                        to.display(),
                        from.display()
                    )));
                }
                continue;
            }
            checkpoint::write_atomic(&to, &bytes)?;
        }
    }
    Ok(())
}

/// The phenotype record at `path`, which must be of the plan's group.
fn read_phenotype(path: &Path, plan: &Plan) -> Result<PhenotypeRecord> {
    let rec = PhenotypeRecord::read(path)?;
    if rec.group != plan.group.name() {
        return Err(Error::input(format!(
            "{}: a phenotype of `{}`, not `{}`",
            path.display(),
            rec.group,
            plan.group.name()
        )));
    }
    Ok(rec)
}

/// The phenotype records of seeds 0 .. K (error naming the first missing one).
pub(crate) fn read_phenotypes(plan: &Plan) -> Result<Vec<PhenotypeRecord>> {
    (0..plan.seeds)
        .map(|k| {
            let (vtu, json, _, _) = phenotype::paths(&plan.dir, k);
            if !json.exists() || !vtu.exists() {
                return Err(Error::input(format!(
                    "{}: missing: the shear stage starts from the saved phenotypes (allowed: run `--stage phenotype` first, or pass --from-phenotypes DIR)",
                    if json.exists() { vtu } else { json }.display()
                )));
            }
            read_phenotype(&json, plan)
        })
        .collect()
}

/// Runs the selected stages of `opts`.
pub fn reproduce(opts: &Options) -> Result<Outcome> {
    let plan = plan(opts)?;
    prepare(&plan)?;
    let started = Instant::now();
    let mut summary = Summary::default();
    let mut phenos: Vec<Option<PhenotypeRecord>> = vec![None; plan.seeds];
    if plan.group.has_phenotype() {
        if let Some(src) = &plan.from_phenotypes {
            import_phenotypes(&plan, src)?;
        }
        // With --from-phenotypes only `--stage phenotype` forms (the seeds
        // the shipped set lacks); `all` starts from the shipped set as it is.
        let form = plan.stage == Stage::Phenotype || (plan.stage.phenotype() && plan.from_phenotypes.is_none());
        if form && phenotype_stage(&plan)?.is_none() {
            return Ok(Outcome::Interrupted);
        }
        phenos = if plan.stage == Stage::Analyze {
            // analyze alone: whatever phenotypes exist
            (0..plan.seeds)
                .map(|k| PhenotypeRecord::read(&phenotype::paths(&plan.dir, k).1).ok())
                .collect()
        } else {
            read_phenotypes(&plan)?.into_iter().map(Some).collect()
        };
        summary.phenotypes = phenos.iter().flatten().count();
        summary.phenotypes_formed = phenos.iter().flatten().filter(|p| p.formed).count();
    }
    // the seeds that go on
    let seeds: Vec<(usize, Option<PhenotypeRecord>)> = phenos
        .iter()
        .cloned()
        .enumerate()
        .filter(|(_, p)| !plan.group.has_phenotype() || p.as_ref().is_some_and(|p| p.formed || !plan.skip_unformed))
        .collect();
    let phenotype_wall: f64 = phenos.iter().flatten().map(|p| p.wall_time_s).sum();
    if plan.stage == Stage::Phenotype {
        let series: Vec<(usize, phenotype::PhenotypeSeries)> = (0..plan.seeds)
            .map(|k| phenotype::series(&plan, k).map(|s| (k, s)))
            .collect::<Result<_>>()?;
        let out = plan.dir.join("plots");
        std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, "create", &e))?;
        let l = analysis::load(&plan, &[], Vec::new())?;
        summary.plots = plots::group_plots(&plan.dir, &l, &series)?;
        return Ok(Outcome::Finished(summary));
    }
    let mut shear_wall = None;
    if plan.stage.shear() {
        if seeds.is_empty() {
            return Err(Error::runtime(format!(
                "{}: no phenotype formed and --skip-unformed leaves no seed for the shear stage",
                plan.dir.join("phenotypes").display()
            )));
        }
        let runs = shear::entries(&plan, &seeds)?;
        let t = Instant::now();
        let rep = shear::run(&plan, &runs)?;
        shear_wall = Some(t.elapsed().as_secs_f64());
        if rep.interrupted {
            return Ok(Outcome::Interrupted);
        }
        summary.failed_runs = rep.failed;
    }
    let timing = |plan: &Plan, loaded: &analysis::Loaded| {
        let (shear_core_s, shear_timed) = report::shear_core_seconds(plan, loaded);
        report::Timing {
            phenotype_wall_s: phenotype_wall,
            shear_core_s,
            shear_timed,
            shear_wall_s: shear_wall,
            this_call_s: started.elapsed().as_secs_f64(),
        }
    };
    analyze(&plan, seeds, summary, timing).map(Outcome::Finished)
}

/// The analysis stage: criteria, plots, `verdict.json` and `report.md` of
/// the shear runs under `plan.dir` (also what `minicell campaign --stage
/// analyze` runs on a campaign's committed state).
pub(crate) fn analyze(
    plan: &Plan,
    seeds: Vec<(usize, Option<PhenotypeRecord>)>,
    mut summary: Summary,
    timing: impl Fn(&Plan, &analysis::Loaded) -> report::Timing,
) -> Result<Summary> {
    let plan = plan.clone();
    let idx: Vec<usize> = seeds.iter().map(|(k, _)| *k).collect();
    let recs: Vec<Option<PhenotypeRecord>> = seeds.into_iter().map(|(_, p)| p).collect();
    let loaded = analysis::load(&plan, &idx, recs)?;
    let criteria = analysis::criteria(&loaded);
    let series: Vec<(usize, phenotype::PhenotypeSeries)> = if plan.group.has_phenotype() {
        idx.iter()
            .map(|&k| phenotype::series(&plan, k).map(|s| (k, s)))
            .collect::<Result<_>>()?
    } else {
        Vec::new()
    };
    summary.plots = plots::group_plots(&plan.dir, &loaded, &series)?;
    let timing = timing(&plan, &loaded);
    let v = report::verdict(&plan, &loaded, &criteria, &timing);
    let vp = plan.dir.join("verdict.json");
    let json = serde_json::to_string_pretty(&v).map_err(|e| Error::runtime(format!("verdict.json: {e}")))?;
    checkpoint::write_atomic(&vp, json.as_bytes())?;
    let rp = plan.dir.join("report.md");
    checkpoint::write_atomic(
        &rp,
        report::markdown(&plan, &loaded, &criteria, &timing, &summary.plots).as_bytes(),
    )?;
    for c in &criteria {
        let slot = match c.reproduced {
            stats::Verdict::True => 0,
            stats::Verdict::False => 1,
            stats::Verdict::Inconclusive => 2,
            stats::Verdict::NotApplicable => 3,
        };
        summary.counts[slot] += 1;
    }
    summary.verdict = Some(vp);
    summary.report = Some(rp);
    Ok(summary)
}
