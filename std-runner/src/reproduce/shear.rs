//! The shear stage: one run per seed and condition, started from the
//! seed's saved phenotype (Fig. S1: from the dipyramid), always with the
//! paper's move set (no protein exchange). The runs are an ordinary
//! `minicell sweep` directory, `shear/points/NAME.toml` and
//! `shear/runs/NAME/`, run in parallel by [`sweep::run_all`]: a stage
//! started again skips finished runs and resumes interrupted ones.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::groups::{self, Condition, Flow, Group};
use super::phenotype::{self, PhenotypeRecord};
use super::Plan;
use crate::checkpoint;
use crate::error::{Error, Result};
use crate::sweep::{self, RunEntry, SweepOptions, SweepReport};

/// Snapshots a shear run writes at most (besides frame 0 and the last).
pub const SHEAR_SNAPSHOTS: u64 = 50;

/// `DIR/shear`.
pub fn shear_dir(plan: &Plan) -> PathBuf {
    plan.dir.join("shear")
}

/// The name of the run of condition `cond` from seed index `k`.
pub fn run_name(cond: &str, k: usize) -> String {
    format!("{cond}_seed-{k}")
}

/// The output directory of that run.
pub fn run_path(plan: &Plan, cond: &str, k: usize) -> PathBuf {
    shear_dir(plan).join(sweep::run_dir(&run_name(cond, k)))
}

fn snapshot_every(plan: &Plan) -> u64 {
    plan.snapshot_frames
        .unwrap_or((plan.sweeps / plan.frame_sweeps / SHEAR_SNAPSHOTS).max(1))
}

fn shear_physics(s: &mut String, c: &Condition) {
    if c.shear_rate > 0.0 {
        let dir = match c.flow {
            Flow::None => "[1.0, 0.0]".to_string(),
            Flow::Along => "\"along\"".into(),
            Flow::Against => "\"against\"".into(),
            Flow::Perpendicular => "\"perpendicular\"".into(),
            Flow::Fixed(v) => format!("[{:?}, {:?}]", v[0], v[1]),
        };
        let _ = writeln!(s, "shear_rate = {:?}\nshear_direction = {dir}", c.shear_rate);
    }
}

/// The scene text of condition `c` for seed index `k`; `vtu` is the
/// phenotype snapshot (absolute path) and `rec` its record, both `None`
/// for Fig. S1 (which starts from the dipyramid).
pub fn scene_text(plan: &Plan, c: &Condition, k: usize, start: Option<(&Path, &PhenotypeRecord)>) -> String {
    let g = plan.group;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# minicell reproduce {}: shear stage, condition `{}` ({}), seed index {k}; the paper's move set (no protein exchange)",
        g.name(),
        c.name,
        c.label
    );
    let _ = writeln!(s, "description = \"{}: {}\"", g.title(), c.label);
    let _ = writeln!(s, "seed = {}\n", plan.shear_seed(k));
    let fix = match start {
        Some((vtu, rec)) => {
            let path = toml::Value::String(vtu.to_string_lossy().into_owned()).to_string();
            let _ = writeln!(
                s,
                "[mesh]\ninput = {path}   # phenotype: {} sweeps, formed = {}\n",
                rec.sweeps, rec.formed
            );
            let _ = writeln!(s, "[substrate]\nheight = {:?}\n", rec.substrate_height);
            false
        }
        None => {
            let nc = groups::scaled_proteins(c.proteins, plan.n_vertices);
            let _ = writeln!(s, "[mesh]\nnshell = {}\n", plan.nshell);
            let _ = writeln!(
                s,
                "[proteins]\ncount = {nc}\nspontaneous_curvature = {:?}\n",
                groups::C0
            );
            let _ = writeln!(s, "[substrate]\nheight = {:?}\n", plan.substrate_height());
            g == Group::FigS1
        }
    };
    phenotype::physics(&mut s, c.active_force, g.adhesion());
    shear_physics(&mut s, c);
    phenotype::moves(&mut s, 0.0);
    let _ = writeln!(
        s,
        "[run]\nsweeps = {}\nframe_sweeps = {}\nsnapshot_every = {}\nfix_com_xy = {fix}",
        plan.sweeps,
        plan.frame_sweeps,
        snapshot_every(plan)
    );
    s
}

/// The runs of the shear stage: every condition for every seed index in
/// `seeds` (with its phenotype, or `None` for Fig. S1), in the order
/// seed-major, condition-minor.
pub fn entries(plan: &Plan, seeds: &[(usize, Option<PhenotypeRecord>)]) -> Result<Vec<RunEntry>> {
    let conds = plan.group.conditions();
    let mut out = Vec::new();
    for (k, rec) in seeds {
        let vtu = match rec {
            Some(r) => {
                let p = plan.dir.join("phenotypes").join(&r.vtu);
                Some(std::fs::canonicalize(&p).map_err(|e| Error::io(&p, "find the phenotype snapshot", &e))?)
            }
            None => None,
        };
        for (ci, c) in conds.iter().enumerate() {
            let start = vtu.as_deref().zip(rec.as_ref());
            let text = scene_text(plan, c, *k, start);
            out.push(RunEntry {
                index: out.len(),
                name: run_name(&c.name, *k),
                point: ci,
                replica: *k,
                seed: plan.shear_seed(*k),
                labels: vec![["condition".into(), c.name.clone()], ["seed".into(), k.to_string()]],
                values: Vec::new(),
                scene_crc32: crc32fast::hash(text.as_bytes()),
                scene_text: text,
            });
        }
    }
    Ok(out)
}

/// Writes the point scenes and runs every run on `plan.jobs` threads.
pub fn run(plan: &Plan, runs: &[RunEntry]) -> Result<SweepReport> {
    write_points(plan, runs)?;
    sweep::run_all(
        &shear_dir(plan),
        runs,
        &SweepOptions {
            jobs: plan.jobs,
            stop_after: None,
            check_invariants: false,
            quiet: plan.quiet,
        },
    )
}

/// Writes `shear/points/NAME.toml` of every run; refuses a run directory
/// that holds a run of other options.
pub fn write_points(plan: &Plan, runs: &[RunEntry]) -> Result<()> {
    let dir = shear_dir(plan);
    for d in ["points", "runs"] {
        let p = dir.join(d);
        std::fs::create_dir_all(&p).map_err(|e| Error::io(&p, "create", &e))?;
    }
    for r in runs {
        let p = dir.join(sweep::point_scene_path(&r.name));
        let out = dir.join(sweep::run_dir(&r.name));
        if out.join("checkpoint").exists() {
            let have = std::fs::read_to_string(out.join("scene.toml")).unwrap_or_default();
            if have != r.scene_text {
                return Err(Error::input(format!(
                    "{}: holds a shear run of other options (sweeps, frame, seed or phenotype differ from this command's; allowed: the same options, a new -o DIR, or --force)",
                    out.display()
                )));
            }
        }
        checkpoint::write_atomic(&p, r.scene_text.as_bytes())?;
    }
    Ok(())
}
