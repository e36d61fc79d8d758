//! The PNG figures of a reproduction, in `DIR/plots/`:
//!
//! * `phenotype.png` — the phenotype criterion's quantities (largest and
//!   second cluster / N_c, |F_act,xy| / (N_c F), whether the per-frame test
//!   passed) vs time, one panel per seed, with the group's thresholds dashed;
//! * `phi.png` — φ(t), one panel per condition, one line per seed;
//! * `trajectories.png` — CoM x–y displacement from the start, one panel per
//!   condition, one line per seed;
//! * `adhesion.png` — adhered area A_ad(t), per condition and seed;
//! * `c_avg_pro.png` (polar) — c_avg^pro(t); `theta_ax.png` (two-arc) — θ_ax(t);
//! * `adhered_area_vs_a.png` (Fig. S1) — late A_ad vs a per row: the seed
//!   mean with ±2 standard errors (blocking within runs, spread between
//!   seeds) and the weighted least-squares trend dashed; `adhered_area_time.png` — A_ad(t) per row and a
//!   (first seed).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::analysis::{fig_s1_name, fig_s1_trend, late_mean_err, mean_in, Loaded, Window};
use super::criteria;
use super::groups::{Group, FIG_S1_RATES};
use super::phenotype::PhenotypeSeries;
use super::stats::Stat;
use crate::error::{Error, Result};
use crate::observables::Observables;
use crate::plot::{
    broken_line, canvas, cartesian, dashed, draw_legend, draw_mesh, perr, range, register_fonts, Frame, PALETTE,
};

/// One labelled line (non-finite points break it).
pub struct Line {
    /// Legend text ("" for none).
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// One chart of a figure.
pub struct Panel {
    /// Title.
    pub title: String,
    /// x axis label.
    pub xlabel: String,
    /// y axis label.
    pub ylabel: String,
    /// Lines.
    pub lines: Vec<Line>,
    /// Dashed horizontal reference lines (the criteria's thresholds), labelled with their values.
    pub hlines: Vec<f64>,
    /// Same scale on both axes (trajectories).
    pub equal: bool,
    /// Fixed y range.
    pub y_range: Option<(f64, f64)>,
}

/// Draws `panels` in a grid of `cols` columns into `path`.
pub fn draw(path: &Path, panels: &[Panel], cols: usize) -> Result<()> {
    register_fonts();
    let cols = cols.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let root = canvas(path, (560 * cols as u32, 420 * rows as u32))?;
    let areas = root.split_evenly((rows, cols));
    for (p, area) in panels.iter().zip(areas.iter()) {
        let xs = p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0));
        let ys = p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.1));
        let (mut x0, mut x1) = range(xs);
        let (mut y0, mut y1) = match p.y_range {
            Some(r) => r,
            None => range(ys.chain(p.hlines.iter().copied())),
        };
        if p.equal {
            let half = ((x1 - x0).max(y1 - y0) / 2.0).max(0.5);
            let (mx, my) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            (x0, x1, y0, y1) = (mx - half, mx + half, my - half, my + half);
        }
        let mut chart = cartesian(area, path, &p.title, Frame::new(17, 8, 36, 60), x0..x1, y0..y1)?;
        draw_mesh(&mut chart, path, &p.xlabel, &p.ylabel, 13)?;
        for &h in &p.hlines {
            dashed(&mut chart, path, (x0, h), (x1, h), 0.5)?;
            // the criterion's threshold, named by its value
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("threshold {}", short(h)),
                    (x0, h),
                    ("sans-serif", 12).into_font().color(&BLACK.mix(0.7)),
                )))
                .map_err(perr(path))?;
        }
        let mut legend = false;
        for (k, l) in p.lines.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            legend |= broken_line(&mut chart, path, &l.label, &l.points, c, 18, |seg| seg.len() < 30)?;
        }
        if legend {
            draw_legend(&mut chart, path, 12)?;
        }
    }
    root.present().map_err(perr(path))?;
    Ok(())
}

/// `x` with at most three decimals, trailing zeros dropped (0.6, 0.083, 120).
fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

fn time_lines(l: &Loaded, cond: &str, f: &dyn Fn(&Observables) -> Option<f64>) -> Vec<Line> {
    l.seeds
        .iter()
        .map(|&k| Line {
            label: format!("seed {k}"),
            points: l
                .rows(cond, k)
                .iter()
                .map(|r| (r.time_tau, f(r).unwrap_or(f64::NAN)))
                .collect(),
        })
        .collect()
}

fn per_condition(
    l: &Loaded,
    what: &str,
    ylabel: &str,
    hlines: &[f64],
    y_range: Option<(f64, f64)>,
    f: &dyn Fn(&Observables) -> Option<f64>,
) -> Vec<Panel> {
    l.conditions
        .iter()
        .map(|c| Panel {
            title: format!("{what}: {}", c.label),
            xlabel: "time (τ = 2000 sweeps)".into(),
            ylabel: ylabel.into(),
            lines: time_lines(l, &c.name, f),
            hlines: hlines.to_vec(),
            equal: false,
            y_range,
        })
        .collect()
}

/// Writes the group's figures; returns the files.
pub fn group_plots(dir: &Path, l: &Loaded, phenos: &[(usize, PhenotypeSeries)]) -> Result<Vec<PathBuf>> {
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, "create", &e))?;
    let mut files = Vec::new();
    let mut save = |name: &str, panels: Vec<Panel>, cols: usize| -> Result<()> {
        if panels.is_empty() || panels.iter().all(|p| p.lines.iter().all(|l| l.points.is_empty())) {
            return Ok(());
        }
        let p = out.join(name);
        draw(&p, &panels, cols)?;
        files.push(p);
        Ok(())
    };
    if !phenos.is_empty() {
        let mut panels = Vec::new();
        for (k, s) in phenos {
            let pts = |f: &dyn Fn(&criteria::FrameMetrics) -> f64| {
                s.time_tau
                    .iter()
                    .zip(&s.metrics)
                    .map(|(&t, m)| (t, f(m)))
                    .collect::<Vec<_>>()
            };
            let mut lines = vec![Line {
                label: "largest cluster / N_c".into(),
                points: pts(&|m| m.largest_fraction),
            }];
            if l.group == Group::Pancake {
                // its criterion is on the rim measures, not on the clusters
                lines.extend([
                    Line {
                        label: "height / diameter".into(),
                        points: pts(&|m| m.aspect.unwrap_or(f64::NAN)),
                    },
                    Line {
                        label: "proteins on the rim / N_c".into(),
                        points: pts(&|m| m.rim_fraction.unwrap_or(f64::NAN)),
                    },
                    Line {
                        label: "largest gap on the rim / 360°".into(),
                        points: pts(&|m| m.rim_max_gap_deg.map_or(f64::NAN, |g| g / 360.0)),
                    },
                ]);
            } else {
                lines.extend([
                    Line {
                        label: "second cluster / N_c".into(),
                        points: pts(&|m| m.second_fraction),
                    },
                    Line {
                        label: "|F_act,xy| / (N_c F)".into(),
                        points: pts(&|m| m.force_fraction),
                    },
                ]);
            }
            lines.push(Line {
                label: "per-frame test passed".into(),
                points: s
                    .time_tau
                    .iter()
                    .zip(&s.passed)
                    .map(|(&t, &p)| (t, if p { 1.05 } else { f64::NAN }))
                    .collect(),
            });
            panels.push(Panel {
                title: format!("phenotype run, seed {k}"),
                xlabel: "time (τ)".into(),
                ylabel: "fraction".into(),
                lines,
                hlines: match l.group {
                    Group::Polar => vec![criteria::DOMINANT_FRACTION, criteria::POLAR_MIN_FORCE_FRACTION],
                    Group::TwoArc => vec![criteria::TWO_ARC_MIN_ARC_FRACTION, criteria::MAX_NET_FORCE_FRACTION],
                    Group::Pancake => vec![
                        criteria::PANCAKE_MAX_ASPECT,
                        criteria::RIM_MIN_FRACTION,
                        criteria::RIM_MAX_GAP_DEG / 360.0,
                    ],
                    _ => vec![criteria::WEAK_MAX_LARGEST_FRACTION],
                },
                equal: false,
                y_range: Some((0.0, 1.1)),
            });
        }
        save("phenotype.png", panels, 3)?;
    }
    if l.group == Group::FigS1 {
        return fig_s1_plots(&out, l).map(|mut v| {
            files.append(&mut v);
            files
        });
    }
    let cols = l.conditions.len().min(4);
    save(
        "phi.png",
        per_condition(l, "φ", "φ (degrees)", &[120.0, 150.0], Some((0.0, 180.0)), &|r| r.phi),
        cols,
    )?;
    let traj: Vec<Panel> = l
        .conditions
        .iter()
        .map(|c| Panel {
            title: format!("CoM from the start: {}", c.label),
            xlabel: "Δx (l_min)".into(),
            ylabel: "Δy (l_min)".into(),
            lines: l
                .seeds
                .iter()
                .map(|&k| {
                    let r = l.rows(&c.name, k);
                    let (x0, y0) = r.first().map_or((0.0, 0.0), |o| (o.com_x, o.com_y));
                    Line {
                        label: format!("seed {k}"),
                        points: r.iter().map(|o| (o.com_x - x0, o.com_y - y0)).collect(),
                    }
                })
                .collect(),
            hlines: Vec::new(),
            equal: true,
            y_range: None,
        })
        .collect();
    save("trajectories.png", traj, cols)?;
    save(
        "adhesion.png",
        per_condition(l, "A_ad", "adhered area (l_min²)", &[], None, &|r| r.adhered_area),
        cols,
    )?;
    match l.group {
        Group::Polar => save(
            "c_avg_pro.png",
            per_condition(l, "c_avg^pro", "C = C1 + C2 over proteins", &[], None, &|r| r.c_avg_pro),
            cols,
        )?,
        Group::TwoArc => save(
            "theta_ax.png",
            per_condition(l, "θ_ax", "θ_ax (degrees)", &[60.0], Some((0.0, 90.0)), &|r| {
                Some(r.theta_ax)
            }),
            cols,
        )?,
        _ => {}
    }
    Ok(files)
}

/// The mean over seeds of late means `(value, σ)` and the σ of that mean:
/// with one seed its own statistical error; with more, the larger of the
/// propagated errors `√(Σσ²)/n` and the spread between seeds `s/√n`.
fn seed_mean_err(per_seed: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = per_seed.len() as f64;
    if per_seed.is_empty() {
        return None;
    }
    let mean = per_seed.iter().map(|p| p.0).sum::<f64>() / n;
    let propagated = per_seed.iter().map(|p| p.1 * p.1).sum::<f64>().sqrt() / n;
    let spread = Stat::of(&per_seed.iter().map(|p| Some(p.0)).collect::<Vec<_>>())
        .std
        .map_or(0.0, |s| s / n.sqrt());
    Some((mean, propagated.max(spread)))
}

fn fig_s1_plots(out: &Path, l: &Loaded) -> Result<Vec<PathBuf>> {
    register_fonts();
    let mut files = Vec::new();
    let late = l.group.late_fraction();
    let p = out.join("adhered_area_vs_a.png");
    // per row: (a, mean over seeds, σ of that mean) for the rates measured
    type Point = (f64, f64, f64);
    let series: Vec<(char, Vec<Point>)> = ['a', 'b', 'c', 'd']
        .iter()
        .map(|&row| {
            let v = FIG_S1_RATES
                .iter()
                .filter_map(|&a| {
                    let name = fig_s1_name(row, a);
                    let per_seed: Vec<(f64, f64)> = l
                        .seeds
                        .iter()
                        .filter_map(|&k| {
                            let rows = l.rows(&name, k);
                            // a run too short for an error still shows its mean, without a bar
                            late_mean_err(rows, late, |r| r.adhered_area)
                                .or_else(|| mean_in(rows, Window::Late(late), |r| r.adhered_area).map(|m| (m, 0.0)))
                        })
                        .collect();
                    seed_mean_err(&per_seed).map(|(m, e)| (a, m, e))
                })
                .collect();
            (row, v)
        })
        .collect();
    let all = series
        .iter()
        .flat_map(|(_, v)| v.iter().flat_map(|&(_, m, e)| [m - 2.0 * e, m + 2.0 * e]));
    let (y0, y1) = range(all);
    {
        let root = canvas(&p, (900, 650))?;
        let mut chart = cartesian(
            &root,
            &p,
            "Fig. S1: late A_ad vs shear rate (mean over seeds, bars ±2 s.e.; dashed: weighted trend)",
            Frame::new(18, 12, 40, 70),
            -0.0008..0.0128,
            y0..y1,
        )?;
        draw_mesh(&mut chart, &p, "shear rate a (k_BT/l_min²)", "A_ad (l_min²)", 13)?;
        let names = [
            ('a', "row a: protein-free"),
            ('b', "row b: passive 3.45 %"),
            ('c', "row c: active F = 0.5, 3.45 %"),
            ('d', "row d: passive 6.91 %"),
        ];
        for (k, (row, v)) in series.iter().enumerate() {
            let c = PALETTE[k];
            let dx = (k as f64 - 1.5) * 0.00012;
            let pts: Vec<(f64, f64)> = v.iter().map(|&(a, m, _)| (a + dx, m)).collect();
            let label = names.iter().find(|n| n.0 == *row).map_or("", |n| n.1);
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(1)))
                .map_err(perr(&p))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            chart
                .draw_series(pts.iter().map(|&q| Circle::new(q, 4, c.filled())))
                .map_err(perr(&p))?;
            for &(a, m, e) in v {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(a + dx, m - 2.0 * e), (a + dx, m + 2.0 * e)],
                        c.stroke_width(2),
                    )))
                    .map_err(perr(&p))?;
            }
            if let Some((slope, _, (xm, ym))) = fig_s1_trend(v) {
                let (x0, x1) = (FIG_S1_RATES[0], FIG_S1_RATES[FIG_S1_RATES.len() - 1]);
                let line = [x0, x1].map(|x| (x + dx, ym + slope * (x - xm)));
                chart
                    .draw_series(DashedLineSeries::new(line, 8, 5, c.stroke_width(2)))
                    .map_err(perr(&p))?;
            }
        }
        draw_legend(&mut chart, &p, 13)?;
        root.present().map_err(perr(&p))?;
    }
    files.push(p);
    if let Some(&k) = l.seeds.first() {
        let panels: Vec<Panel> = ['a', 'b', 'c', 'd']
            .iter()
            .map(|&row| Panel {
                title: format!("row {row}, seed {k}: A_ad(t)"),
                xlabel: "time (τ)".into(),
                ylabel: "A_ad (l_min²)".into(),
                lines: FIG_S1_RATES
                    .iter()
                    .map(|&a| Line {
                        label: format!("a = {a}"),
                        points: l
                            .rows(&fig_s1_name(row, a), k)
                            .iter()
                            .map(|r| (r.time_tau, r.adhered_area.unwrap_or(f64::NAN)))
                            .collect(),
                    })
                    .collect(),
                hlines: Vec::new(),
                equal: false,
                y_range: None,
            })
            .collect();
        let p = out.join("adhered_area_time.png");
        if panels.iter().any(|p| p.lines.iter().any(|l| !l.points.is_empty())) {
            draw(&p, &panels, 2)?;
            files.push(p);
        }
    }
    Ok(files)
}
