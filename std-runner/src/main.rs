//! The `minicell` command line: `run`, `resume`, `analyze`, `plot`, `check`,
//! `sweep`, `collect`, `reproduce`.
//! See the crate README (`std-runner/README.md`) for the scene format and
//! the outputs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use minicell_runner::collect::{self, CollectOptions};
use minicell_runner::plot::PhaseOptions;
use minicell_runner::reproduce::{self, Outcome};
use minicell_runner::run::{self, RunEnd, RunOptions};
use minicell_runner::sweep::{self, SlurmOptions, SweepOptions};
use minicell_runner::{analyze, check, plot, Error};

/// Monte Carlo runner for the minimal-cell vesicle model.
#[derive(Parser)]
#[command(name = "minicell", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The options `run`, `resume` and `sweep` share.
#[derive(Args)]
struct Control {
    /// Stop with a checkpoint once a run has done this many sweeps in all
    /// (continue with `resume`, or the same `sweep` command).
    #[arg(long, value_name = "SWEEPS")]
    stop_after: Option<u64>,
    /// Check every invariant at every frame and after every accepted move (slow).
    #[arg(long)]
    check_invariants: bool,
    /// No progress bars.
    #[arg(short, long)]
    quiet: bool,
    /// Threads for the checkerboard schedule, instead of the scene's
    /// run.threads (0: one per core). The outputs do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene file into an output directory.
    Run {
        /// The scene (TOML).
        scene: PathBuf,
        /// Output directory (default: out/NAME, NAME = the scene file name without .toml).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Replace the minicell outputs of an existing, non-empty directory.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        control: Control,
    },
    /// Continue an interrupted or stopped run from DIR/checkpoint.
    Resume {
        /// The run's output directory.
        dir: PathBuf,
        #[command(flatten)]
        control: Control,
    },
    /// Recompute the observables from DIR's snapshots into DIR/analysis.csv.
    Analyze {
        /// The run's output directory.
        dir: PathBuf,
    },
    /// Render PNG plots of DIR's outputs into DIR/plots/ (a run's figures, or a sweep's phase diagram).
    Plot {
        /// The run's (or the sweep's) output directory.
        dir: PathBuf,
        /// Frames whose cross-sections to draw (default: first, middle, last snapshot).
        #[arg(long, value_delimiter = ',', value_name = "FRAMES")]
        frames: Option<Vec<u64>>,
        /// Sweep: the axis along x (default: the first axis).
        #[arg(long, value_name = "AXIS")]
        x: Option<String>,
        /// Sweep: the axis along y (default: the second axis; `replica` shows the seeds).
        #[arg(long, value_name = "AXIS")]
        y: Option<String>,
        /// Sweep: the column of sweep.csv to map (an observable name means its mean; default vcm).
        #[arg(long, value_name = "COLUMN")]
        value: Option<String>,
        /// Sweep: keep only the runs with this label of another axis (repeatable).
        #[arg(long, value_name = "AXIS=VALUE")]
        at: Vec<String>,
        /// Sweep: a fixed colour scale LO,HI (default: lowest to highest mean).
        #[arg(long, value_name = "LO,HI", allow_hyphen_values = true, value_parser = plot::parse_range)]
        range: Option<(f64, f64)>,
    },
    /// Validate a scene (or every point of a sweep grid) and print what a run would build, without running.
    Check {
        /// The scene or grid (TOML).
        scene: PathBuf,
    },
    /// Run a parameter grid (points x seeds) in parallel, or write a SLURM job array for it.
    Sweep {
        /// The grid (TOML; see docs/SWEEPS.md).
        grid: PathBuf,
        /// Sweep directory (default: out/NAME, NAME = the grid file name without .toml).
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Runs at a time (default: the number of CPUs).
        #[arg(short, long)]
        jobs: Option<usize>,
        /// Run exactly the run with this index (what each array task of --slurm does).
        #[arg(long, value_name = "I", conflicts_with_all = ["slurm", "list"])]
        task_index: Option<usize>,
        /// Write DIR/sweep.sbatch (a SLURM job array, one task per run) instead of running.
        #[arg(long, conflicts_with = "list")]
        slurm: bool,
        /// --slurm: the partition.
        #[arg(long, requires = "slurm")]
        partition: Option<String>,
        /// --slurm: the time limit of one array task (e.g. 24:00:00).
        #[arg(long, requires = "slurm")]
        time: Option<String>,
        /// --slurm: the memory of one array task (e.g. 1G).
        #[arg(long, requires = "slurm")]
        mem: Option<String>,
        /// --slurm: CPUs per array task (default 1: a run is single-threaded).
        #[arg(long, requires = "slurm")]
        cpus: Option<u32>,
        /// --slurm: the minicell binary the array tasks run (default: this one).
        #[arg(long, requires = "slurm", value_name = "PATH")]
        binary: Option<PathBuf>,
        /// Write the point scenes and list the runs, without running.
        #[arg(long)]
        list: bool,
        #[command(flatten)]
        control: Control,
    },
    /// Merge the runs of a sweep into DIR/sweep.csv (late-time means and standard errors).
    Collect {
        /// The sweep directory.
        dir: PathBuf,
        /// Fraction of each run's frames, counted from the end, that the means use.
        #[arg(long, default_value_t = 0.5)]
        fraction: f64,
        /// Use only the frames of this stage (index from 0).
        #[arg(long)]
        stage: Option<usize>,
    },
    /// Reproduce a scene group of the paper (MODEL.md §9): phenotypes, shear runs, analysis,
    /// plots, verdict.json and a report.md fragment (see docs/REPRODUCTION.md).
    Reproduce(ReproduceArgs),
    /// Run a group's shear runs at full length in stretches (a wall-clock budget per call),
    /// keeping a compact, committable state that any machine continues from (see docs/REPRODUCTION.md).
    Campaign(CampaignArgs),
}

/// The options of `minicell campaign`.
#[derive(Args)]
struct CampaignArgs {
    /// The scene groups: polar, two-arc, weakly-spread, pancake or fig-s1. Several run one after
    /// the other within one budget, each to its end before the next starts; the options apply to
    /// each, and -o, --state and --from-phenotypes then name parent directories (DIR/NAME).
    #[arg(required = true, num_args = 1.., value_name = "NAME")]
    names: Vec<String>,
    /// run (continue every unfinished run, then save the state), analyze (verdicts, plots and
    /// report from the state alone), status (sweeps done per run) or compact (rewrite the time
    /// series segments of older builds as this build keeps them; nothing is run).
    #[arg(long, default_value = "run", value_name = "STAGE")]
    stage: String,
    /// Stop every run with a checkpoint after this wall-clock time (e.g. 2h30m) and save the state.
    #[arg(long, value_name = "DURATION")]
    budget: Option<String>,
    /// Runs at a time (default: the number of CPUs).
    #[arg(short, long)]
    jobs: Option<usize>,
    /// Work directory (default: out/campaign/NAME).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// State directory, meant to be committed (default: data/campaign/NAME).
    #[arg(long, value_name = "DIR")]
    state: Option<PathBuf>,
    /// The phenotypes the runs start from (default: data/phenotypes/NAME).
    #[arg(long, value_name = "DIR")]
    from_phenotypes: Option<PathBuf>,
    /// Seeds.
    #[arg(long, default_value_t = reproduce::DEFAULT_SEEDS, value_name = "K")]
    seeds: usize,
    /// Sweeps per run (default: the group's cap, docs/REPRODUCTION.md).
    #[arg(long, value_name = "SWEEPS")]
    cap: Option<u64>,
    /// Sweeps a run advances per turn (the turn ends on the next multiple of 100 sweeps).
    #[arg(long, default_value_t = reproduce::campaign::DEFAULT_CHUNK, value_name = "SWEEPS")]
    chunk: u64,
    /// Sweeps per frame.
    #[arg(long, default_value_t = 2000, value_name = "SWEEPS")]
    frame_sweeps: u64,
    /// For tests: the dipyramid subdivision (Fig. S1 only).
    #[arg(long, default_value_t = 17, value_name = "N")]
    nshell: usize,
    /// Stop (as at the end of the budget) once every run has had this many turns of one chunk in this call.
    #[arg(long, value_name = "N")]
    rounds: Option<u64>,
    /// Advance only the runs of these conditions, comma-separated (e.g. along,perpendicular,none);
    /// the others keep their state. Status and analysis still cover every run.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    conditions: Option<Vec<String>>,
    /// No per-chunk progress lines.
    #[arg(short, long)]
    quiet: bool,
}

fn campaign_command(a: CampaignArgs) -> Result<ExitCode, Error> {
    use reproduce::campaign::{self, CampaignEnd, CampaignOptions};
    check_jobs(a.jobs)?;
    if a.chunk == 0 {
        return Err(Error::input("--chunk = 0 is out of range (allowed: ≥ 1 sweep)"));
    }
    if !["run", "analyze", "status", "compact"].contains(&a.stage.as_str()) {
        return Err(Error::input(format!(
            "campaign: --stage {} is not a stage (allowed: run, analyze, status, compact)",
            a.stage
        )));
    }
    let several = a.names.len() > 1;
    if several && a.conditions.is_some() {
        return Err(Error::input(
            "campaign: --conditions names one group's conditions: give one group with it",
        ));
    }
    // every group is checked before the first runs, so that a misspelt
    // second group cannot end a long call after its first stretch
    for n in &a.names {
        reproduce::groups::Group::from_name(n)?;
    }
    let budget = a.budget.as_deref().map(campaign::parse_budget).transpose()?;
    let deadline = budget.map(|b| std::time::Instant::now() + b);
    let under =
        |dir: &Option<PathBuf>, name: &str| dir.as_ref().map(|d| if several { d.join(name) } else { d.clone() });
    if a.stage == "run" {
        run::install_signal_handlers();
    }
    for name in &a.names {
        let o = CampaignOptions {
            group: name.clone(),
            stage: a.stage.clone(),
            work: under(&a.output, name),
            state: under(&a.state, name),
            phenotypes: under(&a.from_phenotypes, name),
            seeds: a.seeds,
            cap: a.cap,
            chunk: a.chunk,
            budget: deadline.map(|d| d.saturating_duration_since(std::time::Instant::now())),
            jobs: a.jobs.unwrap_or(0),
            frame_sweeps: a.frame_sweeps,
            nshell: a.nshell,
            rounds: a.rounds,
            quiet: a.quiet,
            conditions: a.conditions.clone(),
        };
        match a.stage.as_str() {
            "run" => {
                if o.budget.is_some_and(|b| b.is_zero()) {
                    eprintln!("minicell: campaign {name}: not started, the budget is spent");
                    return Ok(ExitCode::SUCCESS);
                }
                let (end, lines) = campaign::run(&o)?;
                for l in lines {
                    println!("{l}");
                }
                match end {
                    CampaignEnd::Finished => {
                        let which = o
                            .conditions
                            .as_ref()
                            .map_or("every run".into(), |c| format!("every run of {}", c.join(", ")));
                        eprintln!("minicell: campaign {name}: {which} is at its cap");
                    }
                    CampaignEnd::Budget => {
                        eprintln!(
                            "minicell: campaign {name}: budget reached; every run checkpointed and the state saved"
                        );
                        return Ok(ExitCode::SUCCESS);
                    }
                    CampaignEnd::Interrupted => {
                        let (sig, code) = interrupt_code();
                        eprintln!(
                            "minicell: campaign {name}: stopped by {sig}; every run checkpointed and the state saved"
                        );
                        return Ok(ExitCode::from(code));
                    }
                }
            }
            "status" => {
                if several {
                    println!("{name}:\n");
                }
                print!("{}", campaign::status(&o)?);
            }
            "analyze" => {
                let s = campaign::analyze(&o)?;
                reproduce_end(&Outcome::Finished(s));
            }
            _ => {
                let (dir, c) = campaign::compact(&o)?;
                println!(
                    "{}: {} segments rewritten as this build keeps them, {} already so; {} → {} bytes",
                    dir.display(),
                    c.rewritten,
                    c.unchanged,
                    c.bytes_before,
                    c.bytes_after
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn report_end(end: RunEnd, dir: &std::path::Path) -> ExitCode {
    match end {
        RunEnd::Finished => {
            eprintln!("minicell: finished; outputs in {}", dir.display());
            ExitCode::SUCCESS
        }
        RunEnd::Stopped(s) => {
            eprintln!(
                "minicell: stopped after {s} sweeps; checkpoint written; continue with `minicell resume {}`",
                dir.display()
            );
            ExitCode::SUCCESS
        }
        RunEnd::Interrupted(s) => {
            let (name, code) = interrupt_code();
            eprintln!(
                "minicell: interrupted by {name} after {s} sweeps; checkpoint written; continue with `minicell resume {}`",
                dir.display()
            );
            ExitCode::from(code)
        }
    }
}

/// The stop signal's name and the exit code of a run it interrupted:
/// 128 + the signal number (130 SIGINT, 143 SIGTERM, 129 SIGHUP), as a shell
/// reports a process killed by it.
fn interrupt_code() -> (&'static str, u8) {
    let sig = run::SIGNAL.load(std::sync::atomic::Ordering::SeqCst);
    if sig == 0 {
        ("a stop request", 130)
    } else {
        (run::signal_name(sig), (128 + sig).min(255) as u8)
    }
}

fn phase(
    dir: &Path,
    x: Option<String>,
    y: Option<String>,
    value: Option<String>,
    at: &[String],
    range: Option<(f64, f64)>,
) -> Result<ExitCode, Error> {
    let at = at
        .iter()
        .map(|a| {
            a.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| Error::input(format!("--at {a} (allowed: AXIS=VALUE)")))
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let p = plot::phase_diagram(dir, &PhaseOptions { x, y, value, at, range })?;
    println!("{}", p.display());
    Ok(ExitCode::SUCCESS)
}

fn sweep_command(
    grid_path: &Path,
    dir: &Path,
    task_index: Option<usize>,
    slurm: Option<SlurmOptions>,
    list: bool,
    opts: &SweepOptions,
) -> Result<ExitCode, Error> {
    let grid = sweep::load_grid(grid_path)?;
    if let Some(i) = task_index {
        // one array task: expand only what is needed to check the directory
        let r = grid.run_entry(i)?;
        let runs = grid.expand()?;
        sweep::prepare(dir, &grid, &runs)?;
        run::install_signal_handlers();
        let out = dir.join(sweep::run_dir(&r.name));
        return match sweep::run_task(dir, &r, opts)? {
            sweep::Outcome::Skipped => {
                eprintln!("minicell: {} already finished; outputs in {}", r.name, out.display());
                Ok(ExitCode::SUCCESS)
            }
            sweep::Outcome::Ran(e) | sweep::Outcome::Resumed(e) => Ok(report_end(e, &out)),
        };
    }
    let runs = grid.expand()?;
    sweep::prepare(dir, &grid, &runs)?;
    if let Some(s) = slurm {
        let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("minicell"));
        let p = sweep::write_slurm(&exe, &grid, dir, &s)?;
        println!("{}", p.display());
        eprintln!(
            "minicell: wrote a job array of {} tasks (one per run); submit with: sbatch {}",
            runs.len(),
            p.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    if list {
        for r in &runs {
            println!("{}	{}	seed {}", r.index, r.name, r.seed);
        }
        return Ok(ExitCode::SUCCESS);
    }
    run::install_signal_handlers();
    let rep = sweep::run_all(dir, &runs, opts)?;
    eprintln!(
        "minicell: sweep of {} runs in {:.1} s: {} finished now ({} resumed from a checkpoint), {} already finished, {} unfinished, {} failed; outputs in {}",
        rep.selected,
        rep.wall_time_s,
        rep.finished,
        rep.resumed,
        rep.skipped,
        rep.unfinished,
        rep.failed.len(),
        dir.display()
    );
    for (name, msg) in &rep.failed {
        eprintln!("minicell: error: {name}: {msg}");
    }
    if rep.interrupted {
        eprintln!(
            "minicell: interrupted; run the same command again to continue (finished runs are skipped, interrupted ones resume)"
        );
        return Ok(ExitCode::from(interrupt_code().1));
    }
    if !rep.failed.is_empty() {
        return Ok(ExitCode::from(1));
    }
    if rep.unfinished == 0 {
        eprintln!(
            "minicell: collect the results with `minicell collect {}`",
            dir.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The options of `minicell reproduce` (see docs/REPRODUCTION.md).
#[derive(Args)]
struct ReproduceArgs {
    /// The scene group: polar, two-arc, weakly-spread, pancake or fig-s1.
    name: String,
    /// Output directory (default: out/reproduce/NAME).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// Independent seeds (phenotypes, and one shear run per condition each).
    #[arg(long, default_value_t = reproduce::DEFAULT_SEEDS, value_name = "K")]
    seeds: usize,
    /// Which stages to run: phenotype, shear (then analyze), analyze, or all.
    #[arg(long, default_value = "all", value_name = "STAGE")]
    stage: String,
    /// Runs at a time (default: the number of CPUs).
    #[arg(short, long)]
    jobs: Option<usize>,
    /// Base seed (default: the group's seed of scenes/; the runs' seeds derive from it).
    #[arg(long)]
    seed: Option<u64>,
    /// Phenotype stage: the criterion may hold from this many sweeps on (default 400000).
    #[arg(long, value_name = "SWEEPS")]
    phenotype_min_sweeps: Option<u64>,
    /// Phenotype stage: give up (phenotype "not formed") after this many sweeps (default 10000000).
    #[arg(long, value_name = "SWEEPS")]
    phenotype_max_sweeps: Option<u64>,
    /// Phenotype stage, seeded pancake: sweeps of the protein-free spreading run (E_ad = 3) whose
    /// contact line gets the proteins (default 150000; docs/REPRODUCTION.md).
    #[arg(long, value_name = "SWEEPS")]
    prespread_sweeps: Option<u64>,
    /// Shear stage: sweeps of every run (default: the group's full duration, see docs/REPRODUCTION.md).
    #[arg(long, value_name = "SWEEPS")]
    sweeps: Option<u64>,
    /// Sweeps per frame (τ = 2000 is the paper's time unit).
    #[arg(long, default_value_t = 2000, value_name = "SWEEPS")]
    frame_sweeps: u64,
    /// Phenotype stage: protein-exchange trials per vertex per sweep (0 = the paper's move set;
    /// the shear stage never uses the move).
    #[arg(long, default_value_t = reproduce::DEFAULT_EXCHANGE, value_name = "RATE")]
    exchange: f64,
    /// Phenotype stage: `seeded` places the proteins as the group's aggregate (polar: one
    /// patch facing +x; two-arc: two opposite patches; pancake: on the contact line of a
    /// vesicle spread without proteins first; weakly-spread: random), `random` as MODEL.md §2.2.
    #[arg(long, default_value = "seeded", value_name = "HOW")]
    placement: String,
    /// Start the shear stage from the phenotypes in DIR (seed-K.vtu + seed-K.json, e.g.
    /// data/phenotypes/NAME) instead of forming them. With --stage phenotype: copy the seeds
    /// DIR has and form only the ones it lacks (more seeds for a shipped set; the shipped
    /// records must come from the same options).
    #[arg(long, value_name = "DIR")]
    from_phenotypes: Option<PathBuf>,
    /// Leave the seeds whose phenotype did not form out of the shear stage and the analysis.
    #[arg(long)]
    skip_unformed: bool,
    /// For tests: the dipyramid subdivision (17 = the paper's 1447-vertex mesh; protein counts scale with N).
    #[arg(long, default_value_t = 17, value_name = "N")]
    nshell: usize,
    /// Replace the results of the stages this call runs.
    #[arg(long)]
    force: bool,
    /// No progress bars.
    #[arg(short, long)]
    quiet: bool,
    /// Threads for the checkerboard schedule, instead of the scene's
    /// run.threads (0: one per core). The outputs do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

impl ReproduceArgs {
    fn into_options(self) -> reproduce::Options {
        reproduce::Options {
            group: self.name,
            dir: self.output,
            seeds: self.seeds,
            stage: self.stage,
            jobs: self.jobs.unwrap_or(0),
            seed: self.seed,
            phenotype_min_sweeps: self.phenotype_min_sweeps,
            phenotype_max_sweeps: self.phenotype_max_sweeps,
            prespread_sweeps: self.prespread_sweeps,
            sweeps: self.sweeps,
            frame_sweeps: self.frame_sweeps,
            exchange: self.exchange,
            placement: self.placement,
            from_phenotypes: self.from_phenotypes,
            skip_unformed: self.skip_unformed,
            nshell: self.nshell,
            force: self.force,
            quiet: self.quiet,
            snapshot_frames: None,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A bad MINICELL_ISA is refused before any command touches the disk.
    if let Err(e) = run::selected_isa() {
        return exit_with(e);
    }
    let result: Result<ExitCode, Error> = match cli.command {
        Command::Run {
            scene,
            output,
            force,
            control:
                Control {
                    stop_after,
                    check_invariants,
                    quiet,
                    threads,
                },
        } => {
            let dir = output.unwrap_or_else(|| {
                PathBuf::from("out").join(scene.file_stem().map(PathBuf::from).unwrap_or_else(|| "run".into()))
            });
            run::install_signal_handlers();
            let opts = RunOptions {
                force,
                check_invariants,
                stop_after,
                quiet,
                threads,
                ..Default::default()
            };
            run::run(&scene, &dir, &opts).map(|e| report_end(e, &dir))
        }
        Command::Resume {
            dir,
            control:
                Control {
                    stop_after,
                    check_invariants,
                    quiet,
                    threads,
                },
        } => {
            run::install_signal_handlers();
            let opts = RunOptions {
                force: false,
                check_invariants,
                stop_after,
                quiet,
                threads,
                ..Default::default()
            };
            run::resume(&dir, &opts).map(|e| report_end(e, &dir))
        }
        Command::Analyze { dir } => {
            minicell_runner::rundir::record_in(&dir, &["analysis.csv", "analysis_clusters.csv"])
                .and_then(|()| analyze::analyze(&dir))
                .map(|r| {
                    println!(
                "analysed {} snapshots into {}; {} frames matched observables.csv, largest relative difference {:.3e}",
                r.snapshots,
                r.output.display(),
                r.matched,
                r.max_rel_difference
            );
                    ExitCode::SUCCESS
                })
        }
        Command::Plot {
            dir,
            frames,
            x,
            y,
            value,
            at,
            range,
        } => {
            if dir.join("sweep.json").exists() {
                if frames.is_some() {
                    return exit_with(Error::input(format!(
                        "{}: --frames picks snapshots of a run; this is a sweep directory (plot one of its runs/NAME, or use --x/--y/--value)",
                        dir.display()
                    )));
                }
                phase(&dir, x, y, value, &at, range)
            } else if x.is_some() || y.is_some() || value.is_some() || !at.is_empty() || range.is_some() {
                Err(Error::input(format!(
                    "{}: --x/--y/--value/--at/--range need a sweep directory (one with sweep.json)",
                    dir.display()
                )))
            } else {
                plot::plot(&dir, frames.as_deref()).and_then(|files| {
                    let names: Vec<String> = files
                        .iter()
                        .filter_map(|f| f.strip_prefix(&dir).ok())
                        .map(|f| f.to_string_lossy().into_owned())
                        .collect();
                    minicell_runner::rundir::record_in(&dir, &names.iter().map(String::as_str).collect::<Vec<_>>())?;
                    for f in files {
                        println!("{}", f.display());
                    }
                    Ok(ExitCode::SUCCESS)
                })
            }
        }
        Command::Sweep {
            grid,
            output,
            jobs,
            task_index,
            slurm,
            partition,
            time,
            mem,
            cpus,
            binary,
            list,
            control:
                Control {
                    stop_after,
                    check_invariants,
                    quiet,
                    threads,
                },
        } => {
            let dir = output.unwrap_or_else(|| {
                PathBuf::from("out").join(grid.file_stem().map(PathBuf::from).unwrap_or_else(|| "sweep".into()))
            });
            if let Err(e) = check_jobs(jobs) {
                return exit_with(e);
            }
            if let Some(t) = threads {
                return exit_with(Error::input(format!(
                    "--threads {t}: minicell sweep runs its points side by side (--jobs); give run.threads in the grid's scene instead"
                )));
            }
            let opts = SweepOptions {
                jobs: jobs.unwrap_or(0),
                stop_after,
                check_invariants,
                quiet,
            };
            let slurm = slurm.then_some(SlurmOptions {
                partition,
                time,
                mem,
                cpus,
                binary,
            });
            sweep_command(&grid, &dir, task_index, slurm, list, &opts)
        }
        Command::Collect { dir, fraction, stage } => {
            collect::collect(&dir, &CollectOptions { fraction, stage }).map(|r| {
                println!(
                    "collected {} runs ({} finished, {} with frames) into {}",
                    r.rows,
                    r.finished,
                    r.with_data,
                    r.output.display()
                );
                ExitCode::SUCCESS
            })
        }
        Command::Campaign(args) => campaign_command(args),
        Command::Reproduce(args) => {
            if let Err(e) = check_jobs(args.jobs) {
                return exit_with(e);
            }
            run::install_signal_handlers();
            reproduce::reproduce(&args.into_options()).map(|o| reproduce_end(&o))
        }
        Command::Check { scene } => check::check(&scene).map(|report| {
            print!("{report}");
            ExitCode::SUCCESS
        }),
    };
    match result {
        Ok(code) => code,
        Err(e) => exit_with(e),
    }
}

fn reproduce_end(o: &Outcome) -> ExitCode {
    let s = match o {
        Outcome::Interrupted => {
            eprintln!("minicell: interrupted; run the same command again to continue (finished phenotypes and runs are kept, interrupted ones resume)");
            return ExitCode::from(interrupt_code().1);
        }
        Outcome::Finished(s) => s,
    };
    if s.phenotypes > 0 {
        eprintln!(
            "minicell: phenotypes: {} of {} formed",
            s.phenotypes_formed, s.phenotypes
        );
    }
    for p in &s.plots {
        println!("{}", p.display());
    }
    if let (Some(v), Some(r)) = (&s.verdict, &s.report) {
        println!("{}", v.display());
        println!("{}", r.display());
        let [yes, no, unsure, info] = s.counts;
        eprintln!(
            "minicell: criteria: {yes} reproduced, {no} not reproduced, {unsure} inconclusive, {info} informational"
        );
    }
    for (name, msg) in &s.failed_runs {
        eprintln!("minicell: error: {name}: {msg}");
    }
    if s.failed_runs.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// `--jobs 0` is refused rather than read as "every CPU" (which leaving the
/// option out means).
fn check_jobs(jobs: Option<usize>) -> Result<(), Error> {
    if jobs == Some(0) {
        return Err(Error::input(
            "--jobs = 0 is out of range (allowed: ≥ 1; leave --jobs out to use every CPU)",
        ));
    }
    Ok(())
}

fn exit_with(e: Error) -> ExitCode {
    eprintln!("minicell: error: {e}");
    ExitCode::from(e.exit_code() as u8)
}
