//! `minicell collect DIR`: one table of a whole sweep, `DIR/sweep.csv`.
//!
//! One row per run (point × seed), in index order, with the axis labels (and,
//! for a zipped axis, the value of each of its keys), the run's seed and status from its
//! `summary.json`, and the **late-time mean and standard error** of the main
//! observables over the last `fraction` of the run's frames (default: the
//! last half; `--stage K` first restricts the frames to stage `K`). A frame
//! whose value is undefined (e.g. the CoM speed of frame 0, φ without shear)
//! is left out of that observable's mean.
//!
//! The standard error is the naive `s / √n` of the frame values. Successive
//! frames are correlated, so it is a lower bound on the true error; the
//! spread between seeds (several rows of one point) is the honest one, and
//! `minicell plot DIR` averages over seeds.

use std::path::{Path, PathBuf};

use crate::analyze::read_observables;
use crate::error::{Error, Result};
use crate::observables::Observables;
use crate::sweep::{run_dir, Manifest};

/// Options of `collect`.
#[derive(Clone, Copy, Debug)]
pub struct CollectOptions {
    /// Fraction of the frames, counted from the end, that the means use (0 < f ≤ 1).
    pub fraction: f64,
    /// Use only the frames of this stage.
    pub stage: Option<usize>,
}

impl Default for CollectOptions {
    fn default() -> Self {
        CollectOptions {
            fraction: 0.5,
            stage: None,
        }
    }
}

/// What `collect` did.
#[derive(Clone, Debug)]
pub struct CollectReport {
    /// Rows written (runs of the sweep).
    pub rows: usize,
    /// Runs with `status = finished`.
    pub finished: usize,
    /// Runs with frames whose means were taken.
    pub with_data: usize,
    /// The written file.
    pub output: PathBuf,
}

type Extract = fn(&Observables) -> Option<f64>;

/// The observables averaged into `sweep.csv` (`NAME_mean`, `NAME_se`).
pub const OBSERVABLES: &[(&str, Extract)] = &[
    ("w_b", |o| Some(o.w_b)),
    ("w_d", |o| Some(o.w_d)),
    ("w_ad", |o| Some(o.w_ad)),
    ("w_conservative", |o| Some(o.w_conservative)),
    ("n_adhered", |o| o.n_adhered.map(|n| n as f64)),
    ("adhered_area", |o| o.adhered_area),
    ("vcm", |o| o.vcm),
    ("fact", |o| {
        Some((o.fact_x * o.fact_x + o.fact_y * o.fact_y + o.fact_z * o.fact_z).sqrt())
    }),
    ("fact_xy", |o| Some(o.fact_xy)),
    ("phi", |o| o.phi),
    ("theta_ax", |o| Some(o.theta_ax)),
    ("largest_cluster", |o| Some(o.largest_cluster as f64)),
    ("second_cluster", |o| Some(o.second_cluster as f64)),
    ("n_clusters", |o| Some(o.n_clusters as f64)),
    ("protein_bonds", |o| Some(o.protein_bonds as f64)),
    ("c_avg_pro", |o| o.c_avg_pro),
    ("elongation", |o| Some(o.elongation).filter(|e| e.is_finite())),
    ("area", |o| Some(o.area)),
    ("volume", |o| Some(o.volume)),
    ("reduced_volume", |o| Some(o.reduced_volume)),
    ("height", |o| Some(o.height)),
    ("com_z", |o| Some(o.com_z)),
    ("acc_vertex", |o| o.acc_vertex),
    ("acc_flip", |o| o.acc_flip),
];

/// Mean and naive standard error `s/√n` of the finite values (`None` without
/// values; no error with one value).
pub fn mean_se(xs: &[f64]) -> (Option<f64>, Option<f64>) {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (None, None);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (Some(m), None);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (Some(m), Some((var / n).sqrt()))
}

/// The frames a late-time mean uses: the last `ceil(fraction · n)` of the
/// rows (of `stage`, if given).
pub fn late_window(rows: &[Observables], opts: &CollectOptions) -> Vec<Observables> {
    let rows: Vec<Observables> = rows
        .iter()
        .filter(|r| opts.stage.is_none_or(|s| r.stage == s))
        .cloned()
        .collect();
    let n = rows.len();
    let keep = ((opts.fraction * n as f64).ceil() as usize).min(n);
    rows[n - keep..].to_vec()
}

fn fmt(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_default()
}

/// The header of `sweep.csv` for a manifest.
pub fn header(m: &Manifest) -> Vec<String> {
    let mut h: Vec<String> = ["index", "name", "point", "replica"].map(String::from).to_vec();
    h.extend(m.axes.iter().map(|a| a.name.clone()));
    for a in &m.axes {
        if a.keys.len() > 1 {
            h.extend(a.keys.iter().cloned());
        }
    }
    h.extend(
        [
            "seed",
            "status",
            "sweeps_done",
            "sweeps_total",
            "frames",
            "frames_used",
            "t_from_tau",
            "t_to_tau",
            "wall_time_s",
            "sweeps_per_s",
            "warnings",
        ]
        .map(String::from),
    );
    for (name, _) in OBSERVABLES {
        h.push(format!("{name}_mean"));
        h.push(format!("{name}_se"));
    }
    h
}

/// Writes `DIR/sweep.csv`.
pub fn collect(dir: &Path, opts: &CollectOptions) -> Result<CollectReport> {
    if !(opts.fraction > 0.0 && opts.fraction <= 1.0) {
        return Err(Error::input(format!(
            "--fraction = {} is out of range (allowed: 0 < fraction ≤ 1)",
            opts.fraction
        )));
    }
    let m = Manifest::read(dir)?;
    if let Some(k) = opts.stage {
        let stages = m
            .runs
            .iter()
            .filter_map(|r| {
                let p = crate::sweep::point_scene_path(&r.name);
                let text = std::fs::read_to_string(dir.join(&p)).ok()?;
                crate::scene::parse(&p, &text).ok()
            })
            .map(|s| s.stages.len())
            .max()
            .unwrap_or(0);
        if k >= stages {
            return Err(Error::input(format!(
                "{}: --stage = {k} is out of range (allowed: 0 ..= {}, the stages of this sweep's scenes)",
                dir.display(),
                stages.saturating_sub(1)
            )));
        }
    }
    let _lock = crate::rundir::DirLock::acquire(dir)?;
    let out = dir.join("sweep.csv");
    // Written in memory and renamed into place: a failed collect leaves the
    // previous sweep.csv as it was.
    let mut w = csv::Writer::from_writer(Vec::new());
    let werr = |e: csv::Error| Error::runtime(format!("{}: cannot write: {e}", out.display()));
    w.write_record(header(&m)).map_err(werr)?;
    let (mut finished, mut with_data) = (0, 0);
    for r in &m.runs {
        let rd = dir.join(run_dir(&r.name));
        let mut row: Vec<String> = vec![
            r.index.to_string(),
            r.name.clone(),
            r.point.to_string(),
            r.replica.to_string(),
        ];
        row.extend(r.labels.iter().map(|l| l[1].clone()));
        for a in &m.axes {
            if a.keys.len() > 1 {
                for k in &a.keys {
                    row.push(
                        r.values
                            .iter()
                            .find(|v| &v[0] == k)
                            .map(|v| v[1].clone())
                            .unwrap_or_default(),
                    );
                }
            }
        }
        let summary: Option<serde_json::Value> = std::fs::read_to_string(rd.join("summary.json"))
            .ok()
            .and_then(|s| serde_json::from_str(&s).ok());
        let get = |k: &str| summary.as_ref().and_then(|s| s.get(k).cloned());
        let status = match get("status").and_then(|s| s.as_str().map(str::to_string)) {
            Some(s) => s,
            None if rd.join("error.txt").exists() => "failed".into(),
            None if rd.join("checkpoint").exists() => "running".into(),
            None => "not run".into(),
        };
        if status == "finished" {
            finished += 1;
        }
        let num = |k: &str| get(k).map(|v| v.to_string()).unwrap_or_default();
        let rows = if rd.join("observables.csv").exists() {
            read_observables(&rd.join("observables.csv"))?
        } else {
            Vec::new()
        };
        let late = late_window(&rows, opts);
        if !late.is_empty() {
            with_data += 1;
        }
        row.push(r.seed.to_string());
        row.push(status);
        row.push(num("sweeps_done"));
        row.push(num("sweeps_total"));
        row.push(rows.len().to_string());
        row.push(late.len().to_string());
        row.push(fmt(late.first().map(|o| o.time_tau)));
        row.push(fmt(late.last().map(|o| o.time_tau)));
        row.push(num("wall_time_total_s"));
        row.push(num("sweeps_per_s"));
        row.push(
            get("warnings")
                .and_then(|w| w.as_array().map(|a| a.len().to_string()))
                .unwrap_or_default(),
        );
        for (_, f) in OBSERVABLES {
            let xs: Vec<f64> = late.iter().filter_map(f).collect();
            let (mean, se) = mean_se(&xs);
            row.push(fmt(mean));
            row.push(fmt(se));
        }
        w.write_record(&row).map_err(werr)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::runtime(format!("{}: cannot write: {e}", out.display())))?;
    crate::checkpoint::write_atomic(&out, &bytes)?;
    Ok(CollectReport {
        rows: m.runs.len(),
        finished,
        with_data,
        output: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_standard_error() {
        assert_eq!(mean_se(&[]), (None, None));
        assert_eq!(mean_se(&[2.0]), (Some(2.0), None));
        let (m, se) = mean_se(&[1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!(m, Some(2.0));
        assert!((se.unwrap() - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
