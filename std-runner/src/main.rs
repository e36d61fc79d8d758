//! The `minicell` command line: `run`, `resume`, `analyze`, `plot`, `check`.
//! See the crate README (`std-runner/README.md`) for the scene format and
//! the outputs.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use minicell_runner::run::{self, RunEnd, RunOptions};
use minicell_runner::{analyze, check, plot, Error};

/// Monte Carlo runner for the minimal-cell vesicle model.
#[derive(Parser)]
#[command(name = "minicell", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
        /// Check every invariant at every frame and after every accepted move (slow).
        #[arg(long)]
        check_invariants: bool,
        /// Stop with a checkpoint once this many sweeps are done (continue with `resume`).
        #[arg(long, value_name = "SWEEPS")]
        stop_after: Option<u64>,
        /// No progress bar.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Continue an interrupted or stopped run from DIR/checkpoint.
    Resume {
        /// The run's output directory.
        dir: PathBuf,
        /// Stop again (with a checkpoint) once this many sweeps are done in all.
        #[arg(long, value_name = "SWEEPS")]
        stop_after: Option<u64>,
        /// Check every invariant at every frame and after every accepted move (slow).
        #[arg(long)]
        check_invariants: bool,
        /// No progress bar.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Recompute the observables from DIR's snapshots into DIR/analysis.csv.
    Analyze {
        /// The run's output directory.
        dir: PathBuf,
    },
    /// Render PNG plots of DIR's outputs into DIR/plots/.
    Plot {
        /// The run's output directory.
        dir: PathBuf,
        /// Frames whose cross-sections to draw (default: first, middle, last snapshot).
        #[arg(long, value_delimiter = ',', value_name = "FRAMES")]
        frames: Option<Vec<u64>>,
    },
    /// Validate a scene and print what a run would build, without running.
    Check {
        /// The scene (TOML).
        scene: PathBuf,
    },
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
            eprintln!(
                "minicell: interrupted after {s} sweeps; checkpoint written; continue with `minicell resume {}`",
                dir.display()
            );
            ExitCode::from(130)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<ExitCode, Error> = match cli.command {
        Command::Run {
            scene,
            output,
            force,
            check_invariants,
            stop_after,
            quiet,
        } => {
            let dir = output.unwrap_or_else(|| {
                PathBuf::from("out").join(scene.file_stem().map(PathBuf::from).unwrap_or_else(|| "run".into()))
            });
            run::install_ctrlc_handler();
            let opts = RunOptions {
                force,
                check_invariants,
                stop_after,
                quiet,
            };
            run::run(&scene, &dir, &opts).map(|e| report_end(e, &dir))
        }
        Command::Resume {
            dir,
            stop_after,
            check_invariants,
            quiet,
        } => {
            run::install_ctrlc_handler();
            let opts = RunOptions {
                force: false,
                check_invariants,
                stop_after,
                quiet,
            };
            run::resume(&dir, &opts).map(|e| report_end(e, &dir))
        }
        Command::Analyze { dir } => analyze::analyze(&dir).map(|r| {
            println!(
                "analysed {} snapshots into {}; {} frames matched observables.csv, largest relative difference {:.3e}",
                r.snapshots,
                r.output.display(),
                r.matched,
                r.max_rel_difference
            );
            ExitCode::SUCCESS
        }),
        Command::Plot { dir, frames } => plot::plot(&dir, frames.as_deref()).map(|files| {
            for f in files {
                println!("{}", f.display());
            }
            ExitCode::SUCCESS
        }),
        Command::Check { scene } => check::check(&scene).map(|report| {
            print!("{report}");
            ExitCode::SUCCESS
        }),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("minicell: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
