//! The measured criteria (docs/REPRODUCTION.md) per group, computed from the
//! `observables.csv` (and, for the two-arc arcs, `clusters.csv`) of every
//! shear run, with per-seed outcomes and the seed statistics.
//!
//! Windows (in frames of a run with `n` frames, frame 0 = the start):
//! *start* = the first [`START_FRAMES`]; *early* = frames 1 ..= max(3,
//! ⌈[`EARLY_FRACTION`]·(n − 1)⌉); *late* = the last ⌈f·n⌉ with f =
//! [`Group::late_fraction`] (0.25; Fig. S1: 0.5). Rates are per τ = 2000
//! sweeps. A run with fewer than [`MIN_FRAMES`] frames gives no values.

use std::collections::HashMap;
use std::path::Path;

use serde::Serialize;

use super::groups::{Condition, Group, FIG_S1_RATES};
use super::phenotype::PhenotypeRecord;
use super::shear;
use super::stats::{decide, Stat, Verdict};
use super::Plan;
use crate::analyze::read_observables;
use crate::error::{Error, Result};
use crate::observables::{ClusterRow, Observables};

/// Frames of the start window.
pub const START_FRAMES: usize = 3;
/// The early window's share of the run.
pub const EARLY_FRACTION: f64 = 0.1;
/// Fewest frames a run needs to be analysed.
pub const MIN_FRAMES: usize = 3;
/// φ above which the polar vesicle faces the flow (U-turn done), degrees.
pub const PHI_FACING: f64 = 120.0;
/// φ the polar vesicle must keep against the flow, degrees.
pub const PHI_UPSTREAM: f64 = 150.0;
/// Largest φ at the start of the along-polarity run, degrees.
pub const PHI_ALONG_START_MAX: f64 = 45.0;
/// Range of φ at the start of the perpendicular run, degrees.
pub const PHI_PERP_START: (f64, f64) = (45.0, 135.0);
/// Frames φ must stay above [`PHI_FACING`] to count as having turned.
pub const SUSTAIN_FRAMES: usize = 3;
/// Fraction of frames with φ > [`PHI_UPSTREAM`] for "stays upstream".
pub const UPSTREAM_MIN_FRACTION: f64 = 0.9;
/// Lag (frames) of the polarity autocorrelation in the migration test.
pub const AUTOCORR_LAG_FRAMES: usize = 50;
/// Least polarity autocorrelation at that lag for persistent migration.
pub const AUTOCORR_MIN: f64 = 0.5;
/// Least net CoM displacement (l_min) for migration.
pub const MIN_NET_DISPLACEMENT: f64 = 2.0;
/// Largest lag searched for the polarity persistence time (frames).
pub const MAX_LAG_FRAMES: usize = 2000;
/// θ_ax (degrees) above which the long axis is "perpendicular to the flow".
pub const THETA_AX_PERP: f64 = 60.0;
/// Two-arc arcs: least size of each of the two largest clusters / N_c for a
/// frame to enter the arc averages.
pub const ARC_MIN_FRACTION: f64 = 0.15;
/// Two-arc arcs: largest size ratio of the two ("about the same size").
pub const ARC_MAX_SIZE_RATIO: f64 = 1.5;
/// Weakly spread / pancake: largest |Δr| without shear relative to the mean
/// drift along the flow with shear, for "no net drift".
pub const NO_DRIFT_RATIO: f64 = 0.5;
/// Pancake: largest late |F_act,xy| / (N_c F) under shear for "no polarization".
pub const PANCAKE_MAX_POLARIZATION: f64 = 0.25;
/// Has a late-window quantity settled? The run is cut into this many blocks
/// of equal length (the last ending at the last frame) for [`settling`].
pub const SETTLE_BLOCKS: usize = 40;
/// Fewest blocks in the late window for a settling trend.
pub const SETTLE_MIN_LATE_BLOCKS: usize = 4;
/// A late trend is significant beyond this many standard errors, and a
/// block lies at the late level within this many residual deviations.
pub const SETTLE_Z: f64 = 2.0;

/// Every analysis threshold by name.
pub fn thresholds() -> serde_json::Value {
    serde_json::json!({
        "START_FRAMES": START_FRAMES,
        "EARLY_FRACTION": EARLY_FRACTION,
        "MIN_FRAMES": MIN_FRAMES,
        "PHI_FACING": PHI_FACING,
        "PHI_UPSTREAM": PHI_UPSTREAM,
        "PHI_ALONG_START_MAX": PHI_ALONG_START_MAX,
        "PHI_PERP_START": [PHI_PERP_START.0, PHI_PERP_START.1],
        "SUSTAIN_FRAMES": SUSTAIN_FRAMES,
        "UPSTREAM_MIN_FRACTION": UPSTREAM_MIN_FRACTION,
        "AUTOCORR_LAG_FRAMES": AUTOCORR_LAG_FRAMES,
        "AUTOCORR_MIN": AUTOCORR_MIN,
        "MIN_NET_DISPLACEMENT": MIN_NET_DISPLACEMENT,
        "THETA_AX_PERP": THETA_AX_PERP,
        "ARC_MIN_FRACTION": ARC_MIN_FRACTION,
        "ARC_MAX_SIZE_RATIO": ARC_MAX_SIZE_RATIO,
        "NO_DRIFT_RATIO": NO_DRIFT_RATIO,
        "PANCAKE_MAX_POLARIZATION": PANCAKE_MAX_POLARIZATION,
        "SETTLE_BLOCKS": SETTLE_BLOCKS,
        "SETTLE_MIN_LATE_BLOCKS": SETTLE_MIN_LATE_BLOCKS,
        "SETTLE_Z": SETTLE_Z,
        "SEED_MAJORITY": super::stats::SEED_MAJORITY,
    })
}

/// One measured quantity of a criterion.
#[derive(Clone, Debug, Serialize)]
pub struct Measured {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Over seeds.
    pub stat: Stat,
}

/// One criterion of `verdict.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Criterion {
    /// Stable key, e.g. `polar.along.u_turn`.
    pub id: String,
    /// The conditions it compares.
    pub conditions: Vec<String>,
    /// What the paper states.
    pub paper: String,
    /// The test applied to each seed (and to the seed means).
    pub rule: String,
    /// The measured numbers.
    pub measured: Vec<Measured>,
    /// The rule per seed (`null`: no data).
    pub per_seed: Vec<Option<bool>>,
    /// The rule applied to the seed means.
    pub on_means: Option<bool>,
    /// [`decide`] on the above.
    pub rule_holds: Verdict,
    /// The verdict: `rule_holds`, unless a precondition failed
    /// (`inconclusive`) or the criterion is informational (`null`).
    pub reproduced: Verdict,
    /// Reported for completeness only.
    pub informational: bool,
    /// Why the verdict is what it is, where that is not the rule alone.
    pub note: Option<String>,
}

/// A shear run's series.
#[derive(Clone, Debug, Default)]
pub struct RunSeries {
    /// Its frames.
    pub obs: Vec<Observables>,
    /// Its cluster rows (two-arc only).
    pub clusters: Vec<ClusterRow>,
    /// `summary.json` status.
    pub status: Option<String>,
}

/// Everything the analysis reads.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The group.
    pub group: Group,
    /// Its conditions.
    pub conditions: Vec<Condition>,
    /// Seed indices analysed.
    pub seeds: Vec<usize>,
    /// Phenotype record per analysed seed (`None` for Fig. S1).
    pub phenotypes: Vec<Option<PhenotypeRecord>>,
    /// Runs by (condition, seed index).
    pub runs: HashMap<(String, usize), RunSeries>,
    /// Sweeps per frame.
    pub frame_sweeps: u64,
    /// Set when the shear runs are shorter than the full protocol.
    pub budget_note: Option<String>,
}

impl Loaded {
    /// The series of a condition and seed (empty if it is missing).
    pub fn rows(&self, cond: &str, k: usize) -> &[Observables] {
        self.runs.get(&(cond.to_string(), k)).map_or(&[], |r| &r.obs[..])
    }

    fn n_proteins(&self, i: usize) -> Option<usize> {
        self.phenotypes.get(i).and_then(|p| p.as_ref()).map(|p| p.n_proteins)
    }
}

fn status(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("status")?.as_str().map(str::to_string)
}

/// Whether the analysis reads a condition's `clusters.csv` (the arcs of the
/// two-arc runs along the body axis); the campaign keeps those rows too.
pub fn reads_clusters(group: Group, condition: &str) -> bool {
    group == Group::TwoArc && condition == "along"
}

/// Reads the runs of `seeds` (with their phenotype records).
pub fn load(plan: &Plan, seeds: &[usize], phenotypes: Vec<Option<PhenotypeRecord>>) -> Result<Loaded> {
    let conditions = plan.group.conditions();
    let mut runs = HashMap::new();
    for &k in seeds {
        for c in &conditions {
            let d = shear::run_path(plan, &c.name, k);
            let p = d.join("observables.csv");
            if !p.exists() {
                continue;
            }
            let obs = read_observables(&p)?;
            let clusters = if reads_clusters(plan.group, &c.name) {
                let cp = d.join("clusters.csv");
                let mut r =
                    csv::Reader::from_path(&cp).map_err(|e| Error::runtime(format!("{}: {e}", cp.display())))?;
                r.deserialize()
                    .collect::<std::result::Result<Vec<ClusterRow>, _>>()
                    .map_err(|e| Error::input(format!("{}: {e}", cp.display())))?
            } else {
                Vec::new()
            };
            runs.insert(
                (c.name.clone(), k),
                RunSeries {
                    obs,
                    clusters,
                    status: status(&d),
                },
            );
        }
    }
    Ok(Loaded {
        group: plan.group,
        conditions,
        seeds: seeds.to_vec(),
        phenotypes,
        runs,
        frame_sweeps: plan.frame_sweeps,
        budget_note: (plan.sweeps < plan.group.default_sweeps()).then(|| {
            format!(
                "shear runs of {} sweeps, shorter than the full protocol's {}",
                plan.sweeps,
                plan.group.default_sweeps()
            )
        }),
    })
}

// ---------------------------------------------------------------------------
// series helpers
// ---------------------------------------------------------------------------

/// Which frames a mean uses.
#[derive(Clone, Copy, Debug)]
pub enum Window {
    /// The first [`START_FRAMES`].
    Start,
    /// Frames 1 ..= max(3, ⌈EARLY_FRACTION·(n − 1)⌉).
    Early,
    /// The last ⌈f·n⌉ frames.
    Late(f64),
    /// The first ⌈f·n⌉ frames.
    First(f64),
}

/// The frame range of a window in a run of `n` frames.
pub fn window(n: usize, w: Window) -> std::ops::Range<usize> {
    match w {
        Window::Start => 0..n.min(START_FRAMES),
        Window::Early => {
            if n < 2 {
                return 0..0;
            }
            let e = ((EARLY_FRACTION * (n - 1) as f64).ceil() as usize).max(3).min(n - 1);
            1..e + 1
        }
        Window::Late(f) => {
            let m = ((f * n as f64).ceil() as usize).clamp(1, n.max(1));
            n.saturating_sub(m)..n
        }
        Window::First(f) => 0..((f * n as f64).ceil() as usize).clamp(1, n.max(1)).min(n),
    }
}

/// The finite values of `f` over a window, in frame order (`None` for a run
/// of fewer than [`MIN_FRAMES`] frames).
fn values_in(rows: &[Observables], w: Window, f: impl Fn(&Observables) -> Option<f64>) -> Option<Vec<f64>> {
    (rows.len() >= MIN_FRAMES).then(|| {
        rows[window(rows.len(), w)]
            .iter()
            .filter_map(f)
            .filter(|x| x.is_finite())
            .collect()
    })
}

/// The mean of `f` over a window (`None` without values or frames).
pub fn mean_in(rows: &[Observables], w: Window, f: impl Fn(&Observables) -> Option<f64>) -> Option<f64> {
    let v = values_in(rows, w, f)?;
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Fewest blocks of frames the error of a late mean is read from
/// ([`late_mean_err`]): the late half of a 1 000-frame run gives levels of
/// 500, 250, 125, 62, 31 and 15 blocks, so blocks of up to 16 frames
/// (32 τ) count; fewer than 16 blocks would leave the estimate itself
/// uncertain by more than ±18 %.
pub const LATE_ERR_MIN_BLOCKS: usize = 16;

/// The late mean of `f` (the value [`mean_in`] gives) and its statistical
/// error, from a blocking analysis of the late window's frames
/// ([`minicell::stats::blocking`], at least [`LATE_ERR_MIN_BLOCKS`] blocks):
/// frames are correlated, so their naive `s/√n` would understate it.
/// `None` for a run too short for that many blocks.
pub fn late_mean_err(rows: &[Observables], late: f64, f: impl Fn(&Observables) -> Option<f64>) -> Option<(f64, f64)> {
    let v = values_in(rows, Window::Late(late), f)?;
    let b = minicell::stats::blocking(&v, LATE_ERR_MIN_BLOCKS);
    b.err.is_finite().then_some((b.mean, b.err))
}

/// The points for [`weighted_slope`] with every error of exactly 0 raised to
/// the smallest positive error among them. A late window whose value never
/// changes (Fig. S1's vesicle once it has detached: A_ad = 0 in every late
/// frame) has a blocking error of 0, which is exact for that sample but would
/// give the point an infinite weight; the floor keeps it in the fit at the
/// precision of the best-measured point instead of dropping it or letting it
/// pin the line. Points are returned as they are when none has a positive
/// error (the fit then refuses them).
fn floor_zero_errors(pts: &[(f64, f64, f64)]) -> Vec<(f64, f64, f64)> {
    let floor = pts
        .iter()
        .map(|p| p.2)
        .filter(|&e| e > 0.0)
        .fold(f64::INFINITY, f64::min);
    pts.iter()
        .map(|&(x, y, e)| (x, y, if e == 0.0 && floor.is_finite() { floor } else { e }))
        .collect()
}

/// Fig. S1's trend of the late A_ad against the shear rate: the criterion and
/// the plot both draw it from here, so that they fit the same points.
pub fn fig_s1_trend(pts: &[(f64, f64, f64)]) -> Option<(f64, f64, (f64, f64))> {
    weighted_slope(&floor_zero_errors(pts))
}

/// The weighted least-squares line `y = c + s x` through points `(x, y, σ)`
/// (weights `1/σ²`): its slope, the slope's standard error, and the
/// intercept at `x̄_w` as `(x̄_w, ȳ_w)`. The error is `√(1/S_xx)` scaled up
/// by `√(χ²/(n − 2))` when the points scatter more than their errors allow
/// (a curve that is not a line, or errors that are too small), never down.
/// `None` for fewer than three points or a non-positive σ.
pub fn weighted_slope(pts: &[(f64, f64, f64)]) -> Option<(f64, f64, (f64, f64))> {
    if pts.len() < 3 || pts.iter().any(|p| !(p.2 > 0.0) || !p.0.is_finite() || !p.1.is_finite()) {
        return None;
    }
    let w: Vec<f64> = pts.iter().map(|p| 1.0 / (p.2 * p.2)).collect();
    let sw: f64 = w.iter().sum();
    let xm = pts.iter().zip(&w).map(|(p, w)| w * p.0).sum::<f64>() / sw;
    let ym = pts.iter().zip(&w).map(|(p, w)| w * p.1).sum::<f64>() / sw;
    let sxx: f64 = pts.iter().zip(&w).map(|(p, w)| w * (p.0 - xm).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let slope = pts
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.0 - xm) * (p.1 - ym))
        .sum::<f64>()
        / sxx;
    let chi2: f64 = pts
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.1 - ym - slope * (p.0 - xm)).powi(2))
        .sum();
    let scale = (chi2 / (pts.len() as f64 - 2.0)).max(1.0);
    Some((slope, (scale / sxx).sqrt(), (xm, ym)))
}

fn duration(rows: &[Observables]) -> Option<f64> {
    if rows.len() < MIN_FRAMES {
        return None;
    }
    let t = rows[rows.len() - 1].time_tau - rows[0].time_tau;
    (t > 0.0).then_some(t)
}

/// Net x–y CoM displacement between two frames.
fn displacement_between(rows: &[Observables], a: usize, b: usize) -> [f64; 2] {
    [rows[b].com_x - rows[a].com_x, rows[b].com_y - rows[a].com_y]
}

/// Net x–y CoM displacement over the run.
pub fn displacement(rows: &[Observables]) -> Option<[f64; 2]> {
    duration(rows).map(|_| displacement_between(rows, 0, rows.len() - 1))
}

/// |Δr_xy| per τ over the run.
pub fn net_rate(rows: &[Observables]) -> Option<f64> {
    Some(norm(displacement(rows)?) / duration(rows)?)
}

/// Δr_xy · v per τ over the run.
pub fn rate_along(rows: &[Observables], v: [f64; 2]) -> Option<f64> {
    let d = displacement(rows)?;
    Some((d[0] * v[0] + d[1] * v[1]) / duration(rows)?)
}

/// Δr_xy · v per τ over the first ⌈f·n⌉ frames.
fn early_rate_along(rows: &[Observables], v: [f64; 2], f: f64) -> Option<f64> {
    if rows.len() < MIN_FRAMES {
        return None;
    }
    let r = window(rows.len(), Window::First(f));
    let (a, b) = (r.start, r.end.max(2) - 1);
    let t = rows[b].time_tau - rows[a].time_tau;
    let d = displacement_between(rows, a, b);
    (t > 0.0).then(|| (d[0] * v[0] + d[1] * v[1]) / t)
}

fn norm(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// The run's flow direction (+x for an unsheared run).
pub fn flow(rows: &[Observables]) -> [f64; 2] {
    rows.first().map_or([1.0, 0.0], |r| [r.flow_x, r.flow_y])
}

/// φ in degrees per frame.
pub fn phi_deg(rows: &[Observables]) -> Vec<Option<f64>> {
    rows.iter().map(|r| r.phi).collect()
}

/// The time (τ from the run start) from which φ stays above `limit` for
/// [`SUSTAIN_FRAMES`] frames; `None` if it never does.
pub fn time_above(rows: &[Observables], limit: f64) -> Option<f64> {
    if rows.len() < MIN_FRAMES {
        return None;
    }
    let phi = phi_deg(rows);
    let n = rows.len();
    let need = SUSTAIN_FRAMES.min(n);
    (0..=n - need)
        .find(|&i| phi[i..i + need].iter().all(|p| p.is_some_and(|x| x > limit)))
        .map(|i| rows[i].time_tau - rows[0].time_tau)
}

/// Mean of cos(θ(t + lag) − θ(t)) of the polarity angle (degrees in the CSV).
pub fn autocorrelation(rows: &[Observables], lag: usize) -> Option<f64> {
    let a: Vec<Option<f64>> = rows.iter().map(|r| r.polarity_angle).collect();
    let mut s = 0.0;
    let mut n = 0usize;
    for t in 0..a.len().saturating_sub(lag) {
        if let (Some(x), Some(y)) = (a[t], a[t + lag]) {
            s += (y - x).to_radians().cos();
            n += 1;
        }
    }
    (n > 0).then(|| s / n as f64)
}

/// The lag (τ) at which the polarity autocorrelation first falls below 1/e.
fn persistence_time(rows: &[Observables]) -> Option<f64> {
    let max = ((rows.len().saturating_sub(1)) / 2).min(MAX_LAG_FRAMES);
    let dt = rows.get(1).map(|r| r.time_tau - rows[0].time_tau)?;
    (1..=max)
        .find(|&l| autocorrelation(rows, l).is_some_and(|c| c < (-1.0f64).exp()))
        .map(|l| l as f64 * dt)
}

/// How a quantity settles over a run (its late mean is only a steady-state
/// value once it has).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settling {
    /// Slope of the block means over the late window, per 1000 τ (a least
    /// squares line through the blocks' mean times and means).
    pub trend: f64,
    /// Its standard error, from the blocks' scatter about the line (blocks
    /// of a fortieth of the run are long against the correlation times of
    /// the adhesion observables, so they count as independent).
    pub trend_se: f64,
    /// τ from the run's start to the first block whose mean lies within
    /// [`SETTLE_Z`] residual deviations of the late blocks' mean.
    pub time_tau: f64,
}

/// [`Settling`] of `f` with the late window the last `late` of the frames;
/// `None` for a run too short for [`SETTLE_MIN_LATE_BLOCKS`] late blocks of
/// at least one frame each.
pub fn settling(rows: &[Observables], late: f64, f: impl Fn(&Observables) -> Option<f64>) -> Option<Settling> {
    let n = rows.len();
    let len = n / SETTLE_BLOCKS;
    if len == 0 {
        return None;
    }
    let first = n - (n / len) * len;
    let t0 = rows[0].time_tau;
    let late_start = window(n, Window::Late(late)).start;
    // (start time, mean time, mean, in the late window)
    let blocks: Vec<(f64, f64, f64, bool)> = (first..n)
        .step_by(len)
        .filter_map(|a| {
            let r = &rows[a..a + len];
            let v: Vec<(f64, f64)> = r
                .iter()
                .filter_map(|o| f(o).filter(|x| x.is_finite()).map(|x| (o.time_tau - t0, x)))
                .collect();
            let k = v.len() as f64;
            (!v.is_empty()).then(|| {
                (
                    r[0].time_tau - t0,
                    v.iter().map(|p| p.0).sum::<f64>() / k,
                    v.iter().map(|p| p.1).sum::<f64>() / k,
                    a >= late_start,
                )
            })
        })
        .collect();
    let late: Vec<(f64, f64)> = blocks.iter().filter(|b| b.3).map(|b| (b.1, b.2)).collect();
    if late.len() < SETTLE_MIN_LATE_BLOCKS {
        return None;
    }
    let k = late.len() as f64;
    let (tm, mm) = (
        late.iter().map(|p| p.0).sum::<f64>() / k,
        late.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let sxx: f64 = late.iter().map(|p| (p.0 - tm).powi(2)).sum();
    let sxy: f64 = late.iter().map(|p| (p.0 - tm) * (p.1 - mm)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let rss: f64 = late.iter().map(|p| (p.1 - mm - slope * (p.0 - tm)).powi(2)).sum();
    let s2 = rss / (k - 2.0);
    let sd = s2.sqrt();
    let time_tau = blocks
        .iter()
        .find(|b| (b.2 - mm).abs() <= SETTLE_Z * sd)
        .map_or(blocks[blocks.len() - 1].0, |b| b.0);
    Some(Settling {
        trend: 1000.0 * slope,
        trend_se: 1000.0 * (s2 / sxx).sqrt(),
        time_tau,
    })
}

/// An informational criterion: has `f` settled in the late window of every
/// condition of `conds` (no late trend beyond [`SETTLE_Z`] standard
/// errors)? Reports per condition the trend, its error and the settling time.
fn settled(
    c: &Ctx<'_>,
    id: &str,
    conds: &[&str],
    what: &str,
    unit: &str,
    f: fn(&Observables) -> Option<f64>,
) -> Criterion {
    let s: Vec<Vec<Option<Settling>>> = conds
        .iter()
        .map(|&cond| {
            c.l.seeds
                .iter()
                .map(|&k| settling(c.l.rows(cond, k), c.late, f))
                .collect()
        })
        .collect();
    let col = |i: usize, g: fn(&Settling) -> f64| s[i].iter().map(|x| x.as_ref().map(g)).collect::<Vec<_>>();
    let mut measured = Vec::new();
    let mut cols = Vec::new();
    for (i, cond) in conds.iter().enumerate() {
        let (t, e) = (col(i, |x| x.trend), col(i, |x| x.trend_se));
        measured.push(m(
            &format!("late trend of {what}, {cond}"),
            &format!("{unit} per 1000 τ"),
            &t,
        ));
        measured.push(m(
            &format!("its standard error, {cond}"),
            &format!("{unit} per 1000 τ"),
            &e,
        ));
        measured.push(m(
            &format!("{what} settling time, {cond}"),
            "τ",
            &col(i, |x| x.time_tau),
        ));
        cols.push(t);
        cols.push(e);
    }
    let refs: Vec<&[Option<f64>]> = cols.iter().map(|v| &v[..]).collect();
    criterion(
        id,
        conds,
        "Not a claim of the paper: whether the late means compared above are steady-state values.",
        &format!(
            "|late trend of {what}| ≤ {SETTLE_Z} standard errors in every condition (block means, {SETTLE_BLOCKS} blocks per run, a line through the late window's); the settling time is when a block mean first comes within {SETTLE_Z} residual deviations of the late level"
        ),
        measured,
        judge(&refs, |v| v.chunks(2).all(|p| p[0].abs() <= SETTLE_Z * p[1])),
        true,
    )
}

fn lag_for(rows: &[Observables]) -> usize {
    AUTOCORR_LAG_FRAMES.min((rows.len().saturating_sub(1)) / 2).max(1)
}

// ---------------------------------------------------------------------------
// criteria
// ---------------------------------------------------------------------------

struct Ctx<'a> {
    l: &'a Loaded,
    late: f64,
}

impl Ctx<'_> {
    /// Per seed, in seed order.
    fn per_seed(&self, f: impl Fn(usize, usize) -> Option<f64>) -> Vec<Option<f64>> {
        self.per_seed_with(f)
    }

    /// [`Self::per_seed`] for values of any type.
    fn per_seed_with<T>(&self, f: impl Fn(usize, usize) -> Option<T>) -> Vec<Option<T>> {
        self.l.seeds.iter().enumerate().map(|(i, &k)| f(i, k)).collect()
    }

    fn late_mean(&self, cond: &str, k: usize, f: impl Fn(&Observables) -> Option<f64>) -> Option<f64> {
        mean_in(self.l.rows(cond, k), Window::Late(self.late), f)
    }
}

fn m(name: &str, unit: &str, v: &[Option<f64>]) -> Measured {
    Measured {
        name: name.into(),
        unit: unit.into(),
        stat: Stat::of(v),
    }
}

fn mean_of(v: &[Option<f64>]) -> Option<f64> {
    Stat::of(v).mean
}

/// Applies `rule` to each seed's values (`None` if one is missing) and to
/// the seed means.
fn judge(columns: &[&[Option<f64>]], rule: impl Fn(&[f64]) -> bool) -> (Vec<Option<bool>>, Option<bool>) {
    let n = columns.first().map_or(0, |c| c.len());
    let per_seed = (0..n)
        .map(|i| {
            let vals: Option<Vec<f64>> = columns.iter().map(|c| c[i]).collect();
            vals.map(|v| rule(&v))
        })
        .collect();
    let means: Option<Vec<f64>> = columns.iter().map(|c| mean_of(c)).collect();
    (per_seed, means.map(|v| rule(&v)))
}

#[allow(clippy::too_many_arguments)]
fn criterion(
    id: &str,
    conditions: &[&str],
    paper: &str,
    rule: &str,
    measured: Vec<Measured>,
    judged: (Vec<Option<bool>>, Option<bool>),
    informational: bool,
) -> Criterion {
    let (per_seed, on_means) = judged;
    let holds = decide(&per_seed, on_means);
    Criterion {
        id: id.into(),
        conditions: conditions.iter().map(|s| s.to_string()).collect(),
        paper: paper.into(),
        rule: rule.into(),
        measured,
        per_seed,
        on_means,
        rule_holds: holds,
        reproduced: if informational { Verdict::NotApplicable } else { holds },
        informational,
        note: None,
    }
}

fn polar(c: &Ctx<'_>) -> Vec<Criterion> {
    let l = c.l;
    let mut out = Vec::new();
    // --- no shear: persistent migration
    let net = c.per_seed(|_, k| displacement(l.rows("none", k)).map(norm));
    let rate = c.per_seed(|_, k| net_rate(l.rows("none", k)));
    let along_x = c.per_seed(|_, k| rate_along(l.rows("none", k), [1.0, 0.0]));
    let ac = c.per_seed(|_, k| {
        let r = l.rows("none", k);
        (r.len() >= MIN_FRAMES)
            .then(|| autocorrelation(r, lag_for(r)))
            .flatten()
    });
    let lag_tau = c.per_seed(|_, k| {
        let r = l.rows("none", k);
        (r.len() >= MIN_FRAMES).then(|| lag_for(r) as f64 * l.frame_sweeps as f64 / 2000.0)
    });
    let pers = c.per_seed(|_, k| persistence_time(l.rows("none", k)));
    out.push(criterion(
        "polar.none.persistent_migration",
        &["none"],
        "Without shear the polar vesicle migrates persistently along its polarity (+x), slowly meandering (P Fig. 2, Movie 1).",
        &format!(
            "net CoM displacement ≥ {MIN_NET_DISPLACEMENT} l_min and polarity autocorrelation ⟨cos(θ(t+L) − θ(t))⟩ ≥ {AUTOCORR_MIN} at L = min({AUTOCORR_LAG_FRAMES} frames, half the run)"
        ),
        vec![
            m("net CoM displacement per τ", "l_min/τ", &rate),
            m("displacement along the initial polarity (+x) per τ", "l_min/τ", &along_x),
            m("net CoM displacement", "l_min", &net),
            m("polarity autocorrelation at lag L", "1", &ac),
            m("lag L", "τ", &lag_tau),
            m("polarity persistence time (autocorrelation < 1/e)", "τ", &pers),
        ],
        judge(&[&net, &ac], |v| v[0] >= MIN_NET_DISPLACEMENT && v[1] >= AUTOCORR_MIN),
        false,
    ));
    // --- U-turn and turning to face the flow
    let phi_start = |cond: &'static str| c.per_seed(move |_, k| mean_in(l.rows(cond, k), Window::Start, |r| r.phi));
    let phi_end = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| r.phi));
    let t_face = |cond: &'static str| c.per_seed(move |_, k| time_above(l.rows(cond, k), PHI_FACING));
    let t_held = |cond: &'static str| c.per_seed(move |_, k| time_above(l.rows(cond, k), PHI_UPSTREAM));
    let late_held = |cond: &'static str| {
        c.per_seed(move |_, k| c.late_mean(cond, k, |r| r.phi.map(|p| f64::from(u8::from(p > PHI_UPSTREAM)))))
    };
    let never = |cond: &'static str| {
        c.per_seed(move |_, k| {
            let r = l.rows(cond, k);
            (r.len() >= MIN_FRAMES).then(|| f64::from(u8::from(time_above(r, PHI_FACING).is_none())))
        })
    };
    let (s, e, t) = (phi_start("along"), phi_end("along"), t_face("along"));
    out.push(criterion(
        "polar.along.u_turn",
        &["along"],
        "Shear along the polarity: the aggregate rotates and the trajectory makes a U-turn; φ goes from ≈ 0° to facing the flow (φ → 180°).",
        &format!("φ(start) < {PHI_ALONG_START_MAX}° and late mean φ > {PHI_FACING}°"),
        vec![
            m("φ at the start", "deg", &s),
            m("φ late mean", "deg", &e),
            m(&format!("time to exceed {PHI_FACING}° (seeds that turned)"), "τ", &t),
            m("seeds that never exceeded it (1 = never)", "1", &never("along")),
            m(&format!("time to exceed {PHI_UPSTREAM}° (seeds that got there)"), "τ", &t_held("along")),
            m(&format!("fraction of the late window with φ > {PHI_UPSTREAM}°"), "1", &late_held("along")),
        ],
        judge(&[&s, &e], |v| v[0] < PHI_ALONG_START_MAX && v[1] > PHI_FACING),
        false,
    ));
    let (s, e, t) = (
        phi_start("perpendicular"),
        phi_end("perpendicular"),
        t_face("perpendicular"),
    );
    out.push(criterion(
        "polar.perpendicular.turns_to_face_flow",
        &["perpendicular"],
        "Shear perpendicular to the polarity: the aggregate rotates to face the flow (φ: 90° → 180°).",
        &format!(
            "{}° ≤ φ(start) ≤ {}° and late mean φ > {PHI_FACING}°",
            PHI_PERP_START.0, PHI_PERP_START.1
        ),
        vec![
            m("φ at the start", "deg", &s),
            m("φ late mean", "deg", &e),
            m(&format!("time to exceed {PHI_FACING}° (seeds that turned)"), "τ", &t),
            m("seeds that never exceeded it (1 = never)", "1", &never("perpendicular")),
            m(
                &format!("time to exceed {PHI_UPSTREAM}° (seeds that got there)"),
                "τ",
                &t_held("perpendicular"),
            ),
            m(
                &format!("fraction of the late window with φ > {PHI_UPSTREAM}°"),
                "1",
                &late_held("perpendicular"),
            ),
        ],
        judge(&[&s, &e], |v| {
            (PHI_PERP_START.0..=PHI_PERP_START.1).contains(&v[0]) && v[1] > PHI_FACING
        }),
        false,
    ));
    // --- against: stays upstream, slower
    let frac = c.per_seed(|_, k| {
        let p = phi_deg(l.rows("against", k));
        (p.len() >= MIN_FRAMES)
            .then(|| p.iter().filter(|x| x.is_some_and(|v| v > PHI_UPSTREAM)).count() as f64 / p.len() as f64)
    });
    let min_phi = c.per_seed(|_, k| {
        let r = l.rows("against", k);
        (r.len() >= MIN_FRAMES)
            .then(|| phi_deg(r).into_iter().flatten().reduce(f64::min))
            .flatten()
    });
    out.push(criterion(
        "polar.against.stays_upstream",
        &["against"],
        "Shear against the polarity: the direction stays stable upstream, φ ≈ 180° throughout.",
        &format!("φ > {PHI_UPSTREAM}° in at least {UPSTREAM_MIN_FRACTION} of the frames"),
        vec![
            m(&format!("fraction of frames with φ > {PHI_UPSTREAM}°"), "1", &frac),
            m("smallest φ", "deg", &min_phi),
            m("φ late mean", "deg", &phi_end("against")),
        ],
        judge(&[&frac], |v| v[0] >= UPSTREAM_MIN_FRACTION),
        false,
    ));
    let v_against = c.per_seed(|_, k| net_rate(l.rows("against", k)));
    let speed = |cond: &'static str| c.per_seed(move |_, k| mean_in(l.rows(cond, k), Window::Late(1.0), |r| r.vcm));
    out.push(criterion(
        "polar.against.slower",
        &["against", "none"],
        "Shear against the polarity: the speed is greatly reduced compared with no shear.",
        "net CoM displacement per τ with shear against < without shear (paired by seed)",
        vec![
            m("net displacement per τ, against", "l_min/τ", &v_against),
            m("net displacement per τ, none", "l_min/τ", &rate),
            m("mean frame-to-frame CoM speed, against", "l_min/τ", &speed("against")),
            m("mean frame-to-frame CoM speed, none", "l_min/τ", &speed("none")),
        ],
        judge(&[&v_against, &rate], |v| v[0] < v[1]),
        false,
    ));
    // --- adhesion with vs without shear
    let w = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| Some(r.w_ad)));
    let a = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| r.adhered_area));
    let (w0, a0, wp, ap) = (w("none"), a("none"), w("perpendicular"), a("perpendicular"));
    out.push(criterion(
        "polar.perpendicular.adhesion",
        &["perpendicular", "none"],
        "Long times, shear perpendicular to the polarity: W_ad more negative and adhered area larger with shear than without (P Fig. 2 inset, frame 8000).",
        "late W_ad(perpendicular) < W_ad(none) and late A_ad(perpendicular) > A_ad(none) (paired by seed)",
        vec![
            m("late W_ad, none", "k_BT", &w0),
            m("late W_ad, perpendicular", "k_BT", &wp),
            m("late W_ad, along", "k_BT", &w("along")),
            m("late W_ad, against", "k_BT", &w("against")),
            m("late A_ad, none", "l_min²", &a0),
            m("late A_ad, perpendicular", "l_min²", &ap),
            m("late A_ad, along", "l_min²", &a("along")),
            m("late A_ad, against", "l_min²", &a("against")),
        ],
        judge(&[&wp, &w0, &ap, &a0], |v| v[0] < v[1] && v[2] > v[3]),
        false,
    ));
    out.push(settled(
        c,
        "polar.adhesion_settled",
        &["none", "perpendicular"],
        "A_ad",
        "l_min²",
        |r| r.adhered_area,
    ));
    // --- the membrane energies in the same late window
    let wb = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| Some(r.w_b)));
    let wd = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| Some(r.w_d)));
    let (b0, bp) = (wb("none"), wb("perpendicular"));
    out.push(criterion(
        "polar.perpendicular.bending",
        &["perpendicular", "none"],
        "Long times, shear perpendicular to the polarity: the bending energy higher with shear, the direct interaction energy W_d about unchanged (P Fig. 2 inset, frame 8000).",
        "late W_b(perpendicular) > W_b(none) (paired by seed); W_d of both and W_b of along and against reported",
        vec![
            m("late W_b, none", "k_BT", &b0),
            m("late W_b, perpendicular", "k_BT", &bp),
            m("late W_b, along", "k_BT", &wb("along")),
            m("late W_b, against", "k_BT", &wb("against")),
            m("late W_d, none", "k_BT", &wd("none")),
            m("late W_d, perpendicular", "k_BT", &wd("perpendicular")),
        ],
        judge(&[&bp, &b0], |v| v[0] > v[1]),
        false,
    ));
    // --- c_avg^pro after switching on a parallel shear
    let c0 = |cond: &'static str| c.per_seed(move |_, k| l.rows(cond, k).first().and_then(|r| r.c_avg_pro));
    let early = |cond: &'static str| c.per_seed(move |_, k| mean_in(l.rows(cond, k), Window::Early, |r| r.c_avg_pro));
    let late = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| r.c_avg_pro));
    let diff = |a: &[Option<f64>], b: &[Option<f64>]| -> Vec<Option<f64>> {
        a.iter().zip(b).map(|(x, y)| Some((*x)? - (*y)?)).collect()
    };
    let drop_along = diff(&early("along"), &c0("along"));
    let drop_none = diff(&early("none"), &c0("none"));
    out.push(criterion(
        "polar.along.c_avg_drop",
        &["along", "none"],
        "Shear along the polarity: an early drop of c_avg^pro (the front is flattened).",
        "early mean c_avg^pro − its start value is lower with shear along than without (paired by seed)",
        vec![
            m("c_avg^pro at the start", "1/l_min", &c0("along")),
            m("early change of c_avg^pro, along", "1/l_min", &drop_along),
            m("early change of c_avg^pro, none", "1/l_min", &drop_none),
        ],
        judge(&[&drop_along, &drop_none], |v| v[0] < v[1]),
        false,
    ));
    let rec = diff(&late("along"), &early("along"));
    let vs_none = diff(&late("along"), &late("none"));
    out.push(criterion(
        "polar.along.c_avg_recovery",
        &["along", "none"],
        "… then c_avg^pro recovers; at long times it is slightly higher than without shear.",
        "late mean c_avg^pro > early mean c_avg^pro with shear along (the late difference to no shear is reported)",
        vec![
            m("late − early c_avg^pro, along", "1/l_min", &rec),
            m("late c_avg^pro, along − none", "1/l_min", &vs_none),
        ],
        judge(&[&rec], |v| v[0] > 0.0),
        false,
    ));
    out
}

fn two_arc(c: &Ctx<'_>) -> Vec<Criterion> {
    let l = c.l;
    let mut out = Vec::new();
    let x = [1.0, 0.0];
    let y = [0.0, 1.0];
    let d_along = c.per_seed(|_, k| rate_along(l.rows("along", k), flow(l.rows("along", k))));
    let d_perp = c.per_seed(|_, k| rate_along(l.rows("perpendicular", k), flow(l.rows("perpendicular", k))));
    let n_x = c.per_seed(|_, k| rate_along(l.rows("none", k), x));
    let n_y = c.per_seed(|_, k| rate_along(l.rows("none", k), y));
    out.push(criterion(
        "two-arc.drift_with_flow",
        &["along", "perpendicular", "none"],
        "With shear (along or perpendicular to the body axis) the CoM moves with the flow.",
        "displacement along the flow per τ > 0 and > the unsheared run's displacement along the same direction, for both sheared conditions (paired by seed)",
        vec![
            m("along the flow per τ, shear along the body axis (+x)", "l_min/τ", &d_along),
            m("along the flow per τ, shear perpendicular (+y)", "l_min/τ", &d_perp),
            m("along +x per τ, none", "l_min/τ", &n_x),
            m("along +y per τ, none", "l_min/τ", &n_y),
        ],
        judge(&[&d_along, &n_x, &d_perp, &n_y], |v| {
            v[0] > 0.0 && v[0] > v[1] && v[2] > 0.0 && v[2] > v[3]
        }),
        false,
    ));
    let net0 = c.per_seed(|_, k| net_rate(l.rows("none", k)));
    out.push(criterion(
        "two-arc.none.non_motile",
        &["none", "along"],
        "Without shear the two-arc vesicle is essentially non-motile.",
        "|Δr| per τ without shear < the drift along the flow per τ with shear along the body axis (paired by seed)",
        vec![
            m("net displacement per τ, none", "l_min/τ", &net0),
            m("along the flow per τ, shear along", "l_min/τ", &d_along),
        ],
        judge(&[&net0, &d_along], |v| v[0] < v[1]),
        false,
    ));
    let th_start =
        |cond: &'static str| c.per_seed(move |_, k| mean_in(l.rows(cond, k), Window::Start, |r| Some(r.theta_ax)));
    let th_late = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| Some(r.theta_ax)));
    let (s, e) = (th_start("along"), th_late("along"));
    out.push(criterion(
        "two-arc.along.theta_ax_to_90",
        &["along"],
        "Shear along the body axis: the long axis rotates to perpendicular to the flow (θ_ax → 90°), the stable state.",
        &format!("late mean θ_ax > {THETA_AX_PERP}°"),
        vec![m("θ_ax at the start", "deg", &s), m("θ_ax late mean", "deg", &e)],
        judge(&[&e], |v| v[0] > THETA_AX_PERP),
        false,
    ));
    let (s, e) = (th_start("perpendicular"), th_late("perpendicular"));
    out.push(criterion(
        "two-arc.perpendicular.theta_ax_stays_90",
        &["perpendicular"],
        "Shear perpendicular to the body axis: θ_ax stays ≈ 90°.",
        &format!("late mean θ_ax > {THETA_AX_PERP}°"),
        vec![m("θ_ax at the start", "deg", &s), m("θ_ax late mean", "deg", &e)],
        judge(&[&e], |v| v[0] > THETA_AX_PERP),
        false,
    ));
    let ea = c.per_seed(|_, k| early_rate_along(l.rows("along", k), x, 0.25));
    let ep = c.per_seed(|_, k| early_rate_along(l.rows("perpendicular", k), y, 0.25));
    out.push(criterion(
        "two-arc.along.faster_initially",
        &["along", "perpendicular"],
        "Shear along the body axis moves the vesicle initially faster than perpendicular shear.",
        "displacement along the flow per τ over the first quarter of the run: along > perpendicular (paired by seed)",
        vec![
            m("first-quarter drift along the flow, along", "l_min/τ", &ea),
            m("first-quarter drift along the flow, perpendicular", "l_min/τ", &ep),
        ],
        judge(&[&ea, &ep], |v| v[0] > v[1]),
        false,
    ));
    // arcs
    let arcs: Vec<Option<ArcStats>> = l
        .seeds
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let run = l.runs.get(&("along".to_string(), k))?;
            arc_stats(run, l.n_proteins(i)?, flow(&run.obs))
        })
        .collect();
    let pick = |f: fn(&ArcStats) -> f64| arcs.iter().map(|a| a.as_ref().map(f)).collect::<Vec<_>>();
    let (r1, r2, e1, e2, nf) = (
        pick(|a| a.r_down),
        pick(|a| a.r_up),
        pick(|a| a.eff_down),
        pick(|a| a.eff_up),
        pick(|a| a.frames as f64),
    );
    out.push(criterion(
        "two-arc.along.arc_radii",
        &["along"],
        "Circle fits of the two arcs: the downstream arc (arc-1) is flatter, e.g. R1 = 10.2 vs R2 = 7.4.",
        &format!(
            "mean R of the downstream arc > upstream arc, over frames where both of the two largest clusters hold ≥ {ARC_MIN_FRACTION}·N_c and differ in size by ≤ {ARC_MAX_SIZE_RATIO}×; downstream = the larger F_k·v"
        ),
        vec![
            m("R downstream (arc-1)", "l_min", &r1),
            m("R upstream (arc-2)", "l_min", &r2),
            m("frames used", "frames", &nf),
        ],
        judge(&[&r1, &r2], |v| v[0] > v[1]),
        false,
    ));
    out.push(criterion(
        "two-arc.along.arc_efficiency",
        &["along"],
        "Shear-induced polarization: arc-1 (downstream) is more efficient, |F_k,x|/N_k larger.",
        "mean |F_k·v|/N_k of the downstream arc > upstream arc (same frames as the radii)",
        vec![
            m("|F_k·v|/N_k downstream", "k_BT/l_min", &e1),
            m("|F_k·v|/N_k upstream", "k_BT/l_min", &e2),
        ],
        judge(&[&e1, &e2], |v| v[0] > v[1]),
        false,
    ));
    let pol = c.per_seed(|i, k| {
        let nc = l.n_proteins(i)? as f64 * l.group.active_force();
        let r = l.rows("along", k);
        let v = flow(r);
        mean_in(r, Window::Early, |o| Some((o.fact_x * v[0] + o.fact_y * v[1]) / nc))
    });
    out.push(criterion(
        "two-arc.along.shear_polarization",
        &["along"],
        "Shear along the body axis: net F_act,x > 0 early (shear-induced polarization).",
        "early mean F_act·v / (N_c F) > 0",
        vec![m("early F_act·v / (N_c F)", "1", &pol)],
        judge(&[&pol], |v| v[0] > 0.0),
        false,
    ));
    out
}

/// Time-averaged arc quantities of a two-arc run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArcStats {
    /// Mean circle-fit radius of the downstream arc.
    pub r_down: f64,
    /// … of the upstream arc.
    pub r_up: f64,
    /// Mean |F_k·v|/N_k downstream.
    pub eff_down: f64,
    /// … upstream.
    pub eff_up: f64,
    /// Frames used.
    pub frames: usize,
}

/// The arc averages of a run (`None` if no frame qualifies).
pub fn arc_stats(run: &RunSeries, n_proteins: usize, v: [f64; 2]) -> Option<ArcStats> {
    let mut by_frame: HashMap<u64, Vec<&ClusterRow>> = HashMap::new();
    for r in &run.clusters {
        by_frame.entry(r.frame).or_default().push(r);
    }
    let (mut s, mut n) = ([0.0; 4], 0usize);
    for o in &run.obs {
        let Some(rows) = by_frame.get(&o.frame) else { continue };
        let mut rows = rows.clone();
        rows.sort_by_key(|r| std::cmp::Reverse(r.size));
        if rows.len() < 2 {
            continue;
        }
        let (a, b) = (rows[0], rows[1]);
        let min = ARC_MIN_FRACTION * n_proteins as f64;
        if (b.size as f64) < min || a.size as f64 > ARC_MAX_SIZE_RATIO * b.size as f64 {
            continue;
        }
        let (Some(ra), Some(rb)) = (a.arc_radius, b.arc_radius) else {
            continue;
        };
        let pa = a.fx * v[0] + a.fy * v[1];
        let pb = b.fx * v[0] + b.fy * v[1];
        let ((rd, pd, nd), (ru, pu, nu)) = if pa >= pb {
            ((ra, pa, a.size), (rb, pb, b.size))
        } else {
            ((rb, pb, b.size), (ra, pa, a.size))
        };
        s[0] += rd;
        s[1] += ru;
        s[2] += pd.abs() / nd as f64;
        s[3] += pu.abs() / nu as f64;
        n += 1;
    }
    (n > 0).then(|| {
        let k = n as f64;
        ArcStats {
            r_down: s[0] / k,
            r_up: s[1] / k,
            eff_down: s[2] / k,
            eff_up: s[3] / k,
            frames: n,
        }
    })
}

fn spread(c: &Ctx<'_>) -> Vec<Criterion> {
    let l = c.l;
    let g = l.group.name();
    let mut out = Vec::new();
    let dx = c.per_seed(|_, k| rate_along(l.rows("x", k), [1.0, 0.0]));
    let dy = c.per_seed(|_, k| rate_along(l.rows("y", k), [0.0, 1.0]));
    let nx = c.per_seed(|_, k| rate_along(l.rows("none", k), [1.0, 0.0]));
    let ny = c.per_seed(|_, k| rate_along(l.rows("none", k), [0.0, 1.0]));
    let net0 = c.per_seed(|_, k| net_rate(l.rows("none", k)));
    let paper_drift = if l.group == Group::Pancake {
        "With shear the pancake slides with the flow."
    } else {
        "With shear the weakly spread vesicle moves with the flow (mixed rolling and sliding)."
    };
    out.push(criterion(
        &format!("{g}.none.no_drift"),
        &["none", "x", "y"],
        "Without shear: no net drift (stays in place / non-motile).",
        &format!(
            "|Δr| per τ without shear ≤ {NO_DRIFT_RATIO} × the mean drift along the flow per τ of the +x and +y runs (paired by seed)"
        ),
        vec![
            m("net displacement per τ, none", "l_min/τ", &net0),
            m("along the flow per τ, +x", "l_min/τ", &dx),
            m("along the flow per τ, +y", "l_min/τ", &dy),
        ],
        judge(&[&net0, &dx, &dy], |v| v[0] <= NO_DRIFT_RATIO * 0.5 * (v[1] + v[2])),
        false,
    ));
    out.push(criterion(
        &format!("{g}.drift_with_flow"),
        &["x", "y", "none"],
        paper_drift,
        "displacement along the flow per τ > 0 and > the unsheared run's displacement along the same direction, for +x and +y (paired by seed)",
        vec![
            m("along +x per τ, shear +x", "l_min/τ", &dx),
            m("along +y per τ, shear +y", "l_min/τ", &dy),
            m("along +x per τ, none", "l_min/τ", &nx),
            m("along +y per τ, none", "l_min/τ", &ny),
        ],
        judge(&[&dx, &nx, &dy, &ny], |v| {
            v[0] > 0.0 && v[0] > v[1] && v[2] > 0.0 && v[2] > v[3]
        }),
        false,
    ));
    let w = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| Some(r.w_ad)));
    let a = |cond: &'static str| c.per_seed(move |_, k| c.late_mean(cond, k, |r| r.adhered_area));
    let (w0, wx, wy) = (w("none"), w("x"), w("y"));
    let weakly = l.group == Group::WeaklySpread;
    out.push(criterion(
        &format!("{g}.adhesion_with_shear"),
        &["x", "y", "none"],
        if weakly {
            "With shear the adhesion is weaker (W_ad less negative)."
        } else {
            "Not stated in the paper for the pancake (reported for completeness)."
        },
        "late W_ad with shear (+x and +y) > without shear, i.e. less negative (paired by seed)",
        vec![
            m("late W_ad, none", "k_BT", &w0),
            m("late W_ad, +x", "k_BT", &wx),
            m("late W_ad, +y", "k_BT", &wy),
            m("late A_ad, none", "l_min²", &a("none")),
            m("late A_ad, +x", "l_min²", &a("x")),
            m("late A_ad, +y", "l_min²", &a("y")),
        ],
        judge(&[&wx, &wy, &w0], |v| v[0] > v[2] && v[1] > v[2]),
        !weakly,
    ));
    out.push(settled(
        c,
        &format!("{g}.adhesion_settled"),
        &["none", "x", "y"],
        "A_ad",
        "l_min²",
        |r| r.adhered_area,
    ));
    if !weakly {
        let pol = |cond: &'static str| {
            c.per_seed(move |i, k| {
                let full = l.n_proteins(i)? as f64 * l.group.active_force();
                c.late_mean(cond, k, |r| Some(r.fact_xy / full))
            })
        };
        let (p0, px, py) = (pol("none"), pol("x"), pol("y"));
        out.push(criterion(
            "pancake.no_polarization",
            &["x", "y", "none"],
            "With shear the pancake shows no significant polarization (the active force does not contribute).",
            &format!("late mean |F_act,xy| / (N_c F) ≤ {PANCAKE_MAX_POLARIZATION} with shear +x and +y"),
            vec![
                m("late |F_act,xy| / (N_c F), none", "1", &p0),
                m("late |F_act,xy| / (N_c F), +x", "1", &px),
                m("late |F_act,xy| / (N_c F), +y", "1", &py),
            ],
            judge(&[&px, &py], |v| {
                v[0] <= PANCAKE_MAX_POLARIZATION && v[1] <= PANCAKE_MAX_POLARIZATION
            }),
            false,
        ));
    }
    out
}

/// Fig. S1's condition name for row `row` and shear rate `a`.
pub fn fig_s1_name(row: char, a: f64) -> String {
    format!("row-{row}_a{a}")
}

fn fig_s1(c: &Ctx<'_>) -> Vec<Criterion> {
    let mut out = Vec::new();
    let area = |row: char, a: f64| {
        let name = fig_s1_name(row, a);
        c.per_seed(move |_, k| c.late_mean(&name, k, |r| r.adhered_area))
    };
    let what = |row: char| match row {
        'a' => "protein-free",
        'b' => "passive 3.45 %",
        'c' => "active F = 0.5, 3.45 %",
        _ => "passive 6.91 %",
    };
    for row in ['a', 'b', 'c', 'd'] {
        let cols: Vec<Vec<Option<f64>>> = FIG_S1_RATES.iter().map(|&a| area(row, a)).collect();
        let refs: Vec<&[Option<f64>]> = cols.iter().map(|v| &v[..]).collect();
        out.push(criterion(
            &format!("fig-s1.row_{row}.area_falls_with_a"),
            &FIG_S1_RATES.map(|a| fig_s1_name(row, a)).iter().map(String::as_str).collect::<Vec<_>>(),
            "The adhered area decreases monotonically with the shear rate a, in every row.",
            "late A_ad strictly decreasing over a = 0, 0.005, 0.01, 0.012 (per seed: the seed's four runs share the protein placement)",
            FIG_S1_RATES
                .iter()
                .zip(&cols)
                .map(|(a, v)| m(&format!("late A_ad, row {row} ({}), a = {a}", what(row)), "l_min²", v))
                .collect(),
            judge(&refs, |v| v.windows(2).all(|w| w[1] < w[0])),
            false,
        ));
    }
    // the trend with a, from each run's late mean and its statistical error
    let point =
        |row: char, a: f64, k: usize| late_mean_err(c.l.rows(&fig_s1_name(row, a), k), c.late, |r| r.adhered_area);
    let mut measured = Vec::new();
    let mut cols = Vec::new();
    for row in ['a', 'b', 'c', 'd'] {
        let fit = |k: usize| {
            let pts: Option<Vec<(f64, f64, f64)>> = FIG_S1_RATES
                .iter()
                .map(|&a| point(row, a, k).map(|(y, e)| (a, y, e)))
                .collect();
            fig_s1_trend(&pts?)
        };
        // once per seed; per 0.01 of a: the step between the paper's middle rates
        let fits: Vec<Option<(f64, f64)>> = c.per_seed_with(|_, k| fit(k).map(|f| (0.01 * f.0, 0.01 * f.1)));
        let slope: Vec<Option<f64>> = fits.iter().map(|f| f.map(|f| f.0)).collect();
        let err: Vec<Option<f64>> = fits.iter().map(|f| f.map(|f| f.1)).collect();
        measured.push(m(
            &format!("trend of late A_ad with a, row {row} ({})", what(row)),
            "l_min² per 0.01 of a",
            &slope,
        ));
        measured.push(m(
            &format!("its standard error, row {row}"),
            "l_min² per 0.01 of a",
            &err,
        ));
        cols.push(slope);
        cols.push(err);
    }
    for row in ['a', 'b', 'c', 'd'] {
        for &a in &FIG_S1_RATES {
            measured.push(m(
                &format!("statistical error of late A_ad, row {row}, a = {a}"),
                "l_min²",
                &c.per_seed(|_, k| point(row, a, k).map(|p| p.1)),
            ));
        }
    }
    let refs: Vec<&[Option<f64>]> = cols.iter().map(|v| &v[..]).collect();
    out.push(criterion(
        "fig-s1.area_trend",
        &c.l.conditions.iter().map(|k| k.name.as_str()).collect::<Vec<_>>(),
        "Not a claim of the paper as such: the trend behind its monotonic decrease, and the statistical errors behind the plot's error bars.",
        &format!(
            "weighted least-squares slope of late A_ad over a = 0, 0.005, 0.01, 0.012 (weights 1/σ², σ of each late mean from a blocking analysis of its frames, ≥ {LATE_ERR_MIN_BLOCKS} blocks; the slope's error scaled up by √(χ²/2) where the points scatter beyond their errors): below −{SETTLE_Z} standard errors in every row"
        ),
        measured,
        judge(&refs, |v| v.chunks(2).all(|p| p[0] < -SETTLE_Z * p[1])),
        true,
    ));
    out.push(settled(
        c,
        "fig-s1.area_settled",
        &c.l.conditions.iter().map(|k| k.name.as_str()).collect::<Vec<_>>(),
        "A_ad",
        "l_min²",
        |r| r.adhered_area,
    ));
    let pair = |id: &str, hi: char, lo: char, paper: &str, rates: &[f64]| {
        let his: Vec<Vec<Option<f64>>> = rates.iter().map(|&a| area(hi, a)).collect();
        let los: Vec<Vec<Option<f64>>> = rates.iter().map(|&a| area(lo, a)).collect();
        let mut cols: Vec<&[Option<f64>]> = Vec::new();
        let mut measured = Vec::new();
        for (k, &a) in rates.iter().enumerate() {
            cols.push(&his[k]);
            cols.push(&los[k]);
            let d: Vec<Option<f64>> = his[k].iter().zip(&los[k]).map(|(x, y)| Some((*x)? - (*y)?)).collect();
            measured.push(m(&format!("A_ad(row {hi}) − A_ad(row {lo}), a = {a}"), "l_min²", &d));
        }
        let names: Vec<String> = rates
            .iter()
            .flat_map(|&a| [fig_s1_name(hi, a), fig_s1_name(lo, a)])
            .collect();
        criterion(
            id,
            &names.iter().map(String::as_str).collect::<Vec<_>>(),
            paper,
            &format!(
                "late A_ad(row {hi}) > A_ad(row {lo}) at every a in {{{}}}",
                rates.iter().map(|a| a.to_string()).collect::<Vec<_>>().join(", ")
            ),
            measured,
            judge(&cols, |v| v.chunks(2).all(|p| p[0] > p[1])),
            false,
        )
    };
    out.push(pair(
        "fig-s1.density_spreads_more",
        'd',
        'b',
        "At fixed a, a higher protein density spreads more (d > b).",
        &FIG_S1_RATES,
    ));
    out.push(pair(
        "fig-s1.active_spreads_more",
        'c',
        'b',
        "At fixed a, active proteins spread more than passive ones at the same density (c > b).",
        &FIG_S1_RATES,
    ));
    let top = FIG_S1_RATES[FIG_S1_RATES.len() - 1];
    out.push(pair(
        "fig-s1.passive_mitigate_lifting",
        'b',
        'a',
        "Passive proteins mitigate the lifting (b vs a).",
        &[top],
    ));
    let zc = |a: f64| {
        let name = fig_s1_name('a', a);
        c.per_seed(move |_, k| c.late_mean(&name, k, |r| Some(r.com_z)))
    };
    let nad = |a: f64| {
        let name = fig_s1_name('a', a);
        c.per_seed(move |_, k| c.late_mean(&name, k, |r| r.n_adhered.map(|n| n as f64)))
    };
    let (z0, z1, n0, n1) = (zc(0.0), zc(top), nad(0.0), nad(top));
    out.push(criterion(
        "fig-s1.row_a.lifts",
        &[&fig_s1_name('a', 0.0), &fig_s1_name('a', top)],
        "The protein-free vesicle lifts and tends to detach at the largest a.",
        &format!("late CoM height higher and N_ad lower at a = {top} than at a = 0 (row a)"),
        vec![
            m("late com_z, row a, a = 0", "l_min", &z0),
            m(&format!("late com_z, row a, a = {top}"), "l_min", &z1),
            m("late N_ad, row a, a = 0", "vertices", &n0),
            m(&format!("late N_ad, row a, a = {top}"), "vertices", &n1),
        ],
        judge(&[&z1, &z0, &n1, &n0], |v| v[0] > v[1] && v[2] < v[3]),
        false,
    ));
    out
}

/// The criteria of the loaded group. A criterion whose seeds include one
/// with an unformed phenotype is `inconclusive` whatever its rule says.
pub fn criteria(l: &Loaded) -> Vec<Criterion> {
    let c = Ctx {
        l,
        late: l.group.late_fraction(),
    };
    let mut out = match l.group {
        Group::Polar => polar(&c),
        Group::TwoArc => two_arc(&c),
        Group::WeaklySpread | Group::Pancake => spread(&c),
        Group::FigS1 => fig_s1(&c),
    };
    let unformed: Vec<usize> = l
        .seeds
        .iter()
        .zip(&l.phenotypes)
        .filter(|(_, p)| p.as_ref().is_some_and(|p| !p.formed))
        .map(|(&k, _)| k)
        .collect();
    // sorted: `runs` is a hash map, and the note must read the same on every call
    let mut unfinished: Vec<String> = l
        .runs
        .iter()
        .filter(|(_, r)| r.status.as_deref() != Some("finished"))
        .map(|((c, k), _)| shear::run_name(c, *k))
        .collect();
    unfinished.sort_unstable();
    let missing: Vec<String> = l
        .seeds
        .iter()
        .flat_map(|&k| l.conditions.iter().map(move |c| (c.name.clone(), k)))
        .filter(|key| !l.runs.contains_key(key))
        .map(|(c, k)| shear::run_name(&c, k))
        .collect();
    for cr in &mut out {
        let mut notes = Vec::new();
        if !unformed.is_empty() && !cr.informational {
            cr.reproduced = Verdict::Inconclusive;
            notes.push(format!(
                "the phenotype did not form (criterion not met within the sweep budget) for seed(s) {unformed:?}"
            ));
        }
        if cr.per_seed.iter().any(Option::is_none) {
            notes.push("some seeds have no value (missing or too short runs)".into());
        }
        if let Some(b) = &l.budget_note {
            notes.push(b.clone());
        }
        if l.seeds.len() < 3 {
            notes.push(format!("only {} seed(s); the issue asks for ≥ 3", l.seeds.len()));
        }
        let mine: Vec<&String> = unfinished
            .iter()
            .chain(&missing)
            .filter(|n| cr.conditions.iter().any(|c| n.starts_with(&format!("{c}_seed-"))))
            .collect();
        if !mine.is_empty() {
            notes.push(format!("unfinished or missing runs: {mine:?}"));
        }
        if !notes.is_empty() {
            cr.note = Some(notes.join("; "));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` frames of 1 τ with A_ad = `f(t)` plus uniform noise of
    /// half-width `noise` (a fixed LCG, so the test is deterministic).
    fn area_series(n: usize, noise: f64, f: impl Fn(f64) -> f64) -> Vec<Observables> {
        let mut x: u64 = 12345;
        (0..n)
            .map(|i| {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                let t = i as f64;
                Observables {
                    frame: i as u64,
                    time_tau: t,
                    adhered_area: Some(f(t) + noise * u),
                    ..Observables::default()
                }
            })
            .collect()
    }

    #[test]
    fn a_quantity_that_has_levelled_off_shows_no_late_trend_and_when_it_settled() {
        // 300 e^(−t/100) falls below the block means' 2σ (~1.3) near t = 540 τ
        let rows = area_series(2000, 8.0, |t| 1000.0 - 300.0 * (-t / 100.0).exp());
        let s = settling(&rows, 0.25, |r| r.adhered_area).unwrap();
        assert!(s.trend.abs() <= SETTLE_Z * s.trend_se, "{s:?}");
        assert!((350.0..=700.0).contains(&s.time_tau), "{s:?}");
    }

    #[test]
    fn a_quantity_still_rising_shows_a_significant_late_trend() {
        // 10 l_min² per 1000 τ under noise of the same size as above
        let rows = area_series(2000, 8.0, |t| 700.0 + 0.01 * t);
        let s = settling(&rows, 0.25, |r| r.adhered_area).unwrap();
        assert!(s.trend > SETTLE_Z * s.trend_se, "{s:?}");
        assert!((s.trend - 10.0).abs() < 3.0 * s.trend_se, "{s:?}");
        assert!(s.time_tau >= 1400.0, "it never settled before the late window: {s:?}");
        // too short for late blocks: no value rather than a guess
        assert_eq!(settling(&rows[..30], 0.25, |r| r.adhered_area), None);
        // a quantity the rows do not hold
        assert_eq!(settling(&rows, 0.25, |r| r.c_avg_pro), None);
    }

    #[test]
    fn a_late_mean_error_counts_the_correlation_of_the_frames() {
        // independent noise: the blocked error is the naive one, ≈ 8/√3/√1000
        let rows = area_series(2000, 8.0, |_| 500.0);
        let (m, e) = late_mean_err(&rows, 0.5, |r| r.adhered_area).unwrap();
        assert_eq!(Some(m), mean_in(&rows, Window::Late(0.5), |r| r.adhered_area));
        let naive = 8.0 / 3f64.sqrt() / 1000f64.sqrt();
        assert!((0.8 * naive..1.4 * naive).contains(&e), "{e} vs {naive}");
        // the same noise held for 8 frames at a time: 8 times fewer
        // independent values, so an error ≈ √8 larger, which blocking sees
        // (the naive error would stay as it was)
        let held: Vec<Observables> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| Observables {
                adhered_area: rows[i - i % 8].adhered_area,
                ..r.clone()
            })
            .collect();
        let (_, eh) = late_mean_err(&held, 0.5, |r| r.adhered_area).unwrap();
        assert!((2.0 * e..4.0 * e).contains(&eh), "{eh} vs {e}");
        // too few frames for 16 blocks of the late window: no error rather than a guess
        assert_eq!(late_mean_err(&rows[..30], 0.5, |r| r.adhered_area), None);
    }

    #[test]
    fn the_weighted_slope_of_a_line_and_of_scattered_points() {
        // on a line: the slope exactly, the error √(1/S_xx) = √(1/2)
        let (s, e, (xm, ym)) = weighted_slope(&[(0.0, 10.0, 1.0), (1.0, 8.0, 1.0), (2.0, 6.0, 1.0)]).unwrap();
        assert!((s + 2.0).abs() < 1e-12 && (e - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((xm - 1.0).abs() < 1e-12 && (ym - 8.0).abs() < 1e-12);
        // a point with a 10× smaller error pulls the line through it
        let (_, _, (xm, _)) = weighted_slope(&[(0.0, 0.0, 0.1), (1.0, 5.0, 1.0), (2.0, 0.0, 1.0)]).unwrap();
        assert!(xm < 0.05, "{xm}");
        // points far off a line: the error grows by √(χ²/(n − 2))
        let scattered = [(0.0, 0.0, 1.0), (1.0, 10.0, 1.0), (2.0, -10.0, 1.0), (3.0, 0.0, 1.0)];
        let (_, e, _) = weighted_slope(&scattered).unwrap();
        assert!(e > 3.0 * (1.0f64 / 5.0).sqrt(), "{e}");
        assert_eq!(weighted_slope(&scattered[..2]), None);
        assert_eq!(
            weighted_slope(&[(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (2.0, 2.0, 1.0)]),
            None
        );
    }

    #[test]
    fn a_constant_point_takes_the_smallest_positive_error_and_stays_in_the_fit() {
        let pts = [
            (0.0, 300.0, 5.0),
            (0.005, 250.0, 3.0),
            (0.01, 20.0, 4.0),
            (0.012, 0.0, 0.0),
        ];
        assert_eq!(weighted_slope(&pts), None);
        let floored = floor_zero_errors(&pts);
        assert_eq!(floored[3], (0.012, 0.0, 3.0));
        assert_eq!(&floored[..3], &pts[..3]);
        let (s, e, _) = weighted_slope(&floored).unwrap();
        assert!(s < 0.0 && e > 0.0 && e.is_finite(), "{s} {e}");
        // the floored point counts: the line differs from the one through the other three
        let (s3, _, _) = weighted_slope(&pts[..3]).unwrap();
        assert!((s - s3).abs() > 1.0, "{s} {s3}");
        // nothing positive to floor to: unchanged, and the fit refuses it
        let none = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0)];
        assert_eq!(floor_zero_errors(&none), none.to_vec());
        assert_eq!(weighted_slope(&none), None);
    }

    fn row(frame: u64, x: f64, y: f64, phi_deg: Option<f64>) -> Observables {
        let names = "frame stage sweep time_tau com_x com_y com_z vcm_x vcm_y vcm fact_x fact_y fact_z fact_xy \
            polarity_angle fsh_x fsh_y fsh_z fsh_node_max flow_x flow_y phi phi_signed theta_ax c_avg_pro h_avg_pro \
            w_b w_d w_ad w_conservative n_adhered adhered_area adhered_triangle_area axis_x axis_y elongation \
            n_clusters largest_cluster second_cluster protein_bonds acc_vertex acc_flip acc_exchange flip_degree_cap \
            area volume reduced_volume min_z height energy_drift work_sum";
        let header: Vec<&str> = names.split_whitespace().collect();
        let values: Vec<String> = header
            .iter()
            .map(|h| match *h {
                "frame" | "stage" | "n_clusters" | "largest_cluster" | "second_cluster" | "protein_bonds" => {
                    if *h == "frame" {
                        frame.to_string()
                    } else {
                        "0".into()
                    }
                }
                "sweep" => (frame * 2000).to_string(),
                "time_tau" => (frame as f64).to_string(),
                "com_x" => x.to_string(),
                "com_y" => y.to_string(),
                "fact_x" | "fact_xy" | "flow_x" | "axis_x" | "elongation" => "1".into(),
                "polarity_angle" | "com_z" | "theta_ax" => "0".into(),
                h if h.starts_with("vcm") || h.starts_with("acc_") || h.starts_with("phi") => String::new(),
                "c_avg_pro"
                | "h_avg_pro"
                | "n_adhered"
                | "adhered_area"
                | "adhered_triangle_area"
                | "flip_degree_cap"
                | "energy_drift"
                | "work_sum" => String::new(),
                _ => "0".into(),
            })
            .collect();
        let text = format!("{}\n{}\n", header.join(","), values.join(","));
        let mut rdr = csv::Reader::from_reader(text.as_bytes());
        let mut r: Observables = rdr.deserialize().next().unwrap().unwrap();
        r.phi = phi_deg;
        r
    }

    #[test]
    fn windows_cover_the_documented_frames() {
        assert_eq!(window(10, Window::Start), 0..3);
        assert_eq!(window(10, Window::Early), 1..4);
        assert_eq!(window(101, Window::Early), 1..11);
        assert_eq!(window(8, Window::Late(0.25)), 6..8);
        assert_eq!(window(8, Window::First(0.25)), 0..2);
        assert_eq!(window(1, Window::Early), 0..0);
    }

    #[test]
    fn u_turn_time_and_rates() {
        // φ rises linearly 0° → 180° over 19 frames, CoM moves 1 l_min/τ along +x
        let rows: Vec<Observables> = (0..20)
            .map(|k| row(k, k as f64, 0.0, Some(180.0 * k as f64 / 19.0)))
            .collect();
        // φ > 120° from frame 13 (123.2°) on
        assert_eq!(time_above(&rows, 120.0), Some(13.0));
        assert_eq!(time_above(&rows, 181.0), None);
        assert!((net_rate(&rows).unwrap() - 1.0).abs() < 1e-12);
        assert!((rate_along(&rows, [0.0, 1.0]).unwrap()).abs() < 1e-12);
        assert!((autocorrelation(&rows, 5).unwrap() - 1.0).abs() < 1e-12);
        let late = mean_in(&rows, Window::Late(0.25), |r| r.phi).unwrap();
        assert!(late > 150.0, "{late}");
    }

    #[test]
    fn arc_stats_name_the_downstream_arc_by_its_pull() {
        let obs = vec![row(0, 0.0, 0.0, None), row(1, 0.0, 0.0, None)];
        let cl = |frame, cluster, size, fx, r| ClusterRow {
            frame,
            sweep: frame * 2000,
            cluster,
            size,
            fx,
            fy: 0.0,
            fz: 0.0,
            cx: 0.0,
            cy: 0.0,
            cz: 0.0,
            arc_radius: Some(r),
            arc_rms: Some(0.1),
        };
        let run = RunSeries {
            obs,
            clusters: vec![
                cl(0, 0, 20, -10.0, 7.0),
                cl(0, 1, 18, 12.0, 10.0),
                cl(1, 0, 21, 11.0, 11.0),
                cl(1, 1, 19, -9.0, 7.5),
                cl(1, 2, 3, 0.0, 1.0),
            ],
            status: None,
        };
        let a = arc_stats(&run, 50, [1.0, 0.0]).unwrap();
        assert_eq!(a.frames, 2);
        assert!(
            (a.r_down - 10.5).abs() < 1e-12 && (a.r_up - 7.25).abs() < 1e-12,
            "{a:?}"
        );
        assert!(a.eff_down > a.eff_up);
        // arcs too unequal: 30 vs 8 proteins
        let lopsided = RunSeries {
            clusters: vec![cl(0, 0, 30, 1.0, 5.0), cl(0, 1, 8, -1.0, 5.0)],
            ..run
        };
        assert!(arc_stats(&lopsided, 50, [1.0, 0.0]).is_none());
    }
}
