//! `minicell plot DIR`: PNG figures of a run, written to `DIR/plots/`.
//!
//! Rendering uses `plotters` with only its bitmap backend, line/point series
//! and the pure-Rust `ab_glyph` text renderer; the DejaVu Sans font is
//! embedded from the `dejavu` crate and registered as "sans-serif". No
//! system font, fontconfig or FreeType is needed, so labels render the same
//! on a bare CI machine.
//!
//! Figures:
//! * `energies.png` — W_b, W_d, W_ad vs time (τ);
//! * `trajectory.png` — CoM x–y path coloured by speed, with arrows of the
//!   x–y total active force;
//! * `adhesion.png` — adhered area A_ad and N_ad vs time;
//! * `phi.png` — φ and signed φ vs time;
//! * `cross_sections.png` — slices through the CoM (y = y_cm and x = x_cm)
//!   of chosen snapshots;
//! * `curvature_profile.png` — C_i vs θ_i of the largest cluster's
//!   proteins at the same snapshots (MODEL.md §8 item 11, Fig. 2d);
//! * `clusters.png` — cluster count and largest cluster vs time, and the
//!   cluster-size histogram of the last frame.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, FontTransform};

use crate::analyze::read_observables;
use crate::checkpoint;
use crate::error::{Error, Result};
use crate::observables::{self, ClusterRow, Observables, Plane};
use crate::vtu;

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as "sans-serif" (once per process).
pub fn register_fonts() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A drawing area of a PNG figure.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A chart with f64 axes on an [`Area`].
pub(crate) type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Maps a drawing error to an [`Error`] naming the figure.
pub(crate) fn perr<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> Error + '_ {
    move |e| Error::runtime(format!("{}: cannot draw: {e}", path.display()))
}

/// A padded range covering the finite values.
pub(crate) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

/// Line colours; the figures of one run cycle through the first
/// [`RUN_COLOURS`], those of a reproduction through all.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
];

/// How many colours of [`PALETTE`] the figures of one run use.
const RUN_COLOURS: usize = 6;

/// The `k`-th line colour of a run's figure.
fn run_colour(k: usize) -> RGBColor {
    PALETTE[k % RUN_COLOURS]
}

/// A white canvas of `size` pixels drawing into `path`.
pub(crate) fn canvas(path: &Path, size: (u32, u32)) -> Result<Area<'_>> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(perr(path))?;
    Ok(root)
}

/// Sizes of a chart's frame, in pixels.
#[derive(Clone, Copy)]
pub(crate) struct Frame {
    caption: u32,
    margin: u32,
    x_area: u32,
    y_area: u32,
}

impl Frame {
    /// The caption's font size, the margin, and the x and y label areas.
    pub(crate) const fn new(caption: u32, margin: u32, x_area: u32, y_area: u32) -> Self {
        Frame {
            caption,
            margin,
            x_area,
            y_area,
        }
    }
}

/// A captioned chart with f64 axes spanning `x` and `y`.
pub(crate) fn cartesian<'a, 'b>(
    area: &'a Area<'b>,
    path: &Path,
    title: &str,
    frame: Frame,
    x: Range<f64>,
    y: Range<f64>,
) -> Result<Chart<'a, 'b>> {
    ChartBuilder::on(area)
        .caption(title, ("sans-serif", frame.caption))
        .margin(frame.margin)
        .x_label_area_size(frame.x_area)
        .y_label_area_size(frame.y_area)
        .build_cartesian_2d(x, y)
        .map_err(perr(path))
}

/// The chart's mesh with axis descriptions and labels of `label_size`.
pub(crate) fn draw_mesh(
    chart: &mut Chart<'_, '_>,
    path: &Path,
    x_desc: &str,
    y_desc: &str,
    label_size: u32,
) -> Result<()> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", label_size))
        .draw()
        .map_err(perr(path))
}

/// The legend of the labelled series, in a font of `size`.
pub(crate) fn draw_legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, path: &Path, size: u32) -> Result<()> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", size))
        .draw()
        .map_err(perr(path))
}

/// A thin dashed black line from `a` to `b` of opacity `alpha`.
pub(crate) fn dashed(chart: &mut Chart<'_, '_>, path: &Path, a: (f64, f64), b: (f64, f64), alpha: f64) -> Result<()> {
    chart
        .draw_series(DashedLineSeries::new(
            vec![a, b],
            6,
            4,
            BLACK.mix(alpha).stroke_width(1),
        ))
        .map_err(perr(path))?;
    Ok(())
}

/// Draws `pts` as a line of colour `c` that a non-finite point breaks, with
/// dots of radius 3 on the pieces `dots` accepts; the first piece carries
/// `label` (none if empty) with a legend line `legend_len` pixels long.
/// Returns whether a label was added.
pub(crate) fn broken_line(
    chart: &mut Chart<'_, '_>,
    path: &Path,
    label: &str,
    pts: &[(f64, f64)],
    c: RGBColor,
    legend_len: i32,
    dots: impl Fn(&[(f64, f64)]) -> bool,
) -> Result<bool> {
    let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for &p in pts {
        if p.0.is_finite() && p.1.is_finite() {
            segments.last_mut().expect("non-empty").push(p);
        } else if !segments.last().expect("non-empty").is_empty() {
            segments.push(Vec::new());
        }
    }
    let mut labelled = false;
    for (j, seg) in segments.iter().enumerate() {
        let s = chart
            .draw_series(LineSeries::new(seg.clone(), c.stroke_width(2)))
            .map_err(perr(path))?;
        if j == 0 && !label.is_empty() {
            labelled = true;
            s.label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + legend_len, y)], c.stroke_width(2)));
        }
        if dots(seg) {
            chart
                .draw_series(seg.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(perr(path))?;
        }
    }
    Ok(labelled)
}

/// The largest 1, 2 or 5 × 10^k not above `x > 0` (a round reference value).
fn nice_below(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&v| v <= x)
        .unwrap_or(p)
}

/// A viridis-like colour ramp, `t` in [0, 1].
fn ramp(t: f64) -> RGBColor {
    const STOPS: [(f64, (f64, f64, f64)); 5] = [
        (0.0, (68.0, 1.0, 84.0)),
        (0.25, (59.0, 82.0, 139.0)),
        (0.5, (33.0, 145.0, 140.0)),
        (0.75, (94.0, 201.0, 98.0)),
        (1.0, (253.0, 231.0, 37.0)),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    for w in STOPS.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
            return RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2));
        }
    }
    RGBColor(253, 231, 37)
}

/// A stage boundary of a run: the time its stage starts and its label.
#[derive(Clone, Debug, PartialEq)]
struct StageStart {
    time: f64,
    label: String,
}

/// One time-series panel with any number of labelled lines and dashed
/// vertical markers, labelled, at the stage starts.
fn time_panel(
    area: &Area<'_>,
    path: &Path,
    title: &str,
    ylabel: &str,
    lines: &[(&str, Vec<(f64, f64)>)],
    stage_starts: &[StageStart],
) -> Result<()> {
    let (x0, x1) = range(lines.iter().flat_map(|(_, v)| v.iter().map(|p| p.0)));
    let (y0, y1) = range(lines.iter().flat_map(|(_, v)| v.iter().map(|p| p.1)));
    let mut chart = cartesian(area, path, title, Frame::new(20, 10, 40, 70), x0..x1, y0..y1)?;
    draw_mesh(&mut chart, path, "time (τ = 2000 sweeps)", ylabel, 14)?;
    for s in stage_starts {
        dashed(&mut chart, path, (s.time, y0), (s.time, y1), 0.4)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!(" {}", s.label),
                (s.time, y1),
                ("sans-serif", 13).into_font().color(&BLACK.mix(0.7)),
            )))
            .map_err(perr(path))?;
    }
    for (k, (label, pts)) in lines.iter().enumerate() {
        // a non-finite value breaks the line (used for angle wrap-arounds)
        let n = pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).count();
        broken_line(&mut chart, path, label, pts, run_colour(k), 20, |seg| {
            n < 40 || seg.len() == 1
        })?;
    }
    if lines.iter().any(|(l, _)| !l.is_empty()) {
        draw_legend(&mut chart, path, 14)?;
    }
    Ok(())
}

fn series(rows: &[Observables], f: impl Fn(&Observables) -> Option<f64>) -> Vec<(f64, f64)> {
    rows.iter().filter_map(|r| f(r).map(|y| (r.time_tau, y))).collect()
}

/// Inserts a break (NaN) wherever consecutive values jump by more than
/// `half_period` (an angle wrapping around ±180°), so no vertical line is drawn.
fn unwrap_breaks(pts: Vec<(f64, f64)>, half_period: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(pts.len());
    for (k, &p) in pts.iter().enumerate() {
        if k > 0 && (p.1 - pts[k - 1].1).abs() > half_period {
            out.push((f64::NAN, f64::NAN));
        }
        out.push(p);
    }
    out
}

/// The stage boundaries of frames `(stage, time)`, labelled `stage K: NAME`
/// from `names` (the scene's stage names, where known).
fn stage_starts(frames: &[(usize, f64)], names: &[String]) -> Vec<StageStart> {
    frames
        .windows(2)
        .filter(|w| w[1].0 != w[0].0)
        .map(|w| {
            let k = w[1].0;
            StageStart {
                time: w[0].1,
                label: match names.get(k).filter(|n| !n.is_empty()) {
                    Some(n) => format!("stage {k}: {n}"),
                    None => format!("stage {k}"),
                },
            }
        })
        .collect()
}

/// Renders every figure; returns the written files.
pub fn plot(dir: &Path, frames: Option<&[u64]>) -> Result<Vec<PathBuf>> {
    register_fonts();
    let rows = read_observables(&dir.join("observables.csv"))?;
    if rows.is_empty() {
        return Err(Error::input(format!(
            "{}: no frames to plot",
            dir.join("observables.csv").display()
        )));
    }
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, "create", &e))?;
    let scene = checkpoint::read(&dir.join("checkpoint")).ok().map(|s| s.scene);
    let names: Vec<String> = scene
        .as_ref()
        .map(|sc| sc.stages.iter().map(|st| st.name.clone()).collect())
        .unwrap_or_default();
    let stage_of_frame: Vec<(usize, f64)> = rows.iter().map(|r| (r.stage, r.time_tau)).collect();
    let starts = stage_starts(&stage_of_frame, &names);
    // a run has a flow if a stage shears, or (without the scene) if shear forces were measured
    let sheared = match &scene {
        Some(sc) => sc.stages.iter().any(|st| st.physics.shear_on()),
        None => rows.iter().any(|r| r.fsh_node_max > 0.0),
    };
    let mut files = Vec::new();

    // energies
    let p = out.join("energies.png");
    {
        let root = canvas(&p, (1000, 1000))?;
        let a = root.split_evenly((3, 1));
        time_panel(
            &a[0],
            &p,
            "bending energy W_b",
            "W_b (k_BT)",
            &[("", series(&rows, |r| Some(r.w_b)))],
            &starts,
        )?;
        time_panel(
            &a[1],
            &p,
            "binding energy W_d",
            "W_d (k_BT)",
            &[("", series(&rows, |r| Some(r.w_d)))],
            &starts,
        )?;
        time_panel(
            &a[2],
            &p,
            "adhesion energy W_ad",
            "W_ad (k_BT)",
            &[("", series(&rows, |r| Some(r.w_ad)))],
            &starts,
        )?;
        root.present().map_err(perr(&p))?;
    }
    files.push(p);

    // trajectory
    let p = out.join("trajectory.png");
    trajectory(&p, &rows)?;
    files.push(p);

    // adhesion
    let p = out.join("adhesion.png");
    {
        let root = canvas(&p, (1000, 700))?;
        let a = root.split_evenly((2, 1));
        time_panel(
            &a[0],
            &p,
            "adhered area A_ad = Σ A_i (adhered vertices)",
            "A_ad (l_min²)",
            &[("", series(&rows, |r| r.adhered_area))],
            &starts,
        )?;
        time_panel(
            &a[1],
            &p,
            "adhered vertices N_ad",
            "N_ad",
            &[("", series(&rows, |r| r.n_adhered.map(|n| n as f64)))],
            &starts,
        )?;
        root.present().map_err(perr(&p))?;
    }
    files.push(p);

    // phi
    let p = out.join("phi.png");
    {
        let root = canvas(&p, (1000, 600))?;
        let title = if sheared {
            "angles to the flow (+x in stages without shear): φ of the x–y total active force, θ_ax of the body axis"
        } else {
            "angles to +x (this run has no flow): φ of the x–y total active force, θ_ax of the body axis"
        };
        time_panel(
            &root,
            &p,
            title,
            "angle (degrees)",
            &[
                ("φ ∈ [0°, 180°]", series(&rows, |r| r.phi)),
                ("signed φ", unwrap_breaks(series(&rows, |r| r.phi_signed), 180.0)),
                ("θ_ax ∈ [0°, 90°] (body axis)", series(&rows, |r| Some(r.theta_ax))),
            ],
            &starts,
        )?;
        root.present().map_err(perr(&p))?;
    }
    files.push(p);

    // cross-sections
    let p = out.join("cross_sections.png");
    if cross_sections(dir, &p, frames)? {
        files.push(p);
        files.push(out.join("curvature_profile.png"));
    }

    // clusters
    let p = out.join("clusters.png");
    clusters_plot(dir, &p, &rows, &starts)?;
    files.push(p);
    Ok(files)
}

fn trajectory(p: &Path, rows: &[Observables]) -> Result<()> {
    let root = canvas(p, (1000, 900))?;
    let (main, bar) = root.split_horizontally(860);
    let (mut x0, mut x1) = range(rows.iter().map(|r| r.com_x));
    let (mut y0, mut y1) = range(rows.iter().map(|r| r.com_y));
    // equal aspect, at least a few l_min wide, room for the arrows
    let half = ((x1 - x0).max(y1 - y0) / 2.0).max(0.25) * 1.3;
    let (mx, my) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    (x0, x1, y0, y1) = (mx - half, mx + half, my - half, my + half);
    let speeds: Vec<f64> = rows.iter().filter_map(|r| r.vcm).collect();
    let (vmin, vmax) = speeds
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let (vmin, vmax) = if vmin.is_finite() {
        (vmin, vmax.max(vmin + 1e-12))
    } else {
        (0.0, 1.0)
    };
    let mut chart = cartesian(
        &main,
        p,
        "centre-of-mass trajectory (colour: CoM speed), arrows: x–y total active force",
        Frame::new(18, 10, 40, 60),
        x0..x1,
        y0..y1,
    )?;
    draw_mesh(&mut chart, p, "x (l_min)", "y (l_min)", 14)?;
    let fmax = rows.iter().map(|r| r.fact_xy).fold(0.0, f64::max);
    let arrow_colour = RGBColor(214, 39, 40).mix(0.6);
    let arrow = |chart: &mut Chart<'_, '_>, (ax, ay): (f64, f64), (dx, dy): (f64, f64)| -> Result<()> {
        let (bx, by) = (ax + dx, ay + dy);
        let len = (dx * dx + dy * dy).sqrt();
        if len <= 0.0 {
            return Ok(());
        }
        let (ux, uy) = (dx / len, dy / len);
        let h = 0.25 * len.min(half * 0.1);
        let left = (bx - h * (ux - 0.5 * uy), by - h * (uy + 0.5 * ux));
        let right = (bx - h * (ux + 0.5 * uy), by - h * (uy - 0.5 * ux));
        chart
            .draw_series([
                PathElement::new(vec![(ax, ay), (bx, by)], arrow_colour.stroke_width(2)),
                PathElement::new(vec![left, (bx, by), right], arrow_colour.stroke_width(2)),
            ])
            .map_err(perr(p))?;
        Ok(())
    };
    if fmax > 0.0 {
        let scale = 0.4 * half / fmax;
        let every = (rows.len() / 15).max(1);
        for r in rows.iter().step_by(every) {
            arrow(&mut chart, (r.com_x, r.com_y), (r.fact_x * scale, r.fact_y * scale))?;
        }
        // the arrows' scale: a reference arrow of a round force near the largest
        let reference = nice_below(fmax);
        let (rx, ry) = (x0 + 0.04 * (x1 - x0), y1 - 0.05 * (y1 - y0));
        arrow(&mut chart, (rx, ry), (reference * scale, 0.0))?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("arrow scale: |F_act,xy| = {reference} k_BT/l_min (one arrow every {every} frames)"),
                (rx, ry - 0.025 * (y1 - y0)),
                ("sans-serif", 14).into_font().color(&BLACK),
            )))
            .map_err(perr(p))?;
    }
    for w in rows.windows(2) {
        let v = w[1].vcm.unwrap_or(0.0);
        let c = ramp((v - vmin) / (vmax - vmin));
        chart
            .draw_series(LineSeries::new(
                vec![(w[0].com_x, w[0].com_y), (w[1].com_x, w[1].com_y)],
                c.stroke_width(3),
            ))
            .map_err(perr(p))?;
    }
    if let (Some(f), Some(l)) = (rows.first(), rows.last()) {
        let end = RGBColor(214, 39, 40);
        chart
            .draw_series(std::iter::once(Circle::new((f.com_x, f.com_y), 6, BLACK.filled())))
            .map_err(perr(p))?
            .label(format!("start (t = {} τ)", short(f.time_tau)))
            .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.filled()));
        chart
            .draw_series(std::iter::once(Circle::new((l.com_x, l.com_y), 6, end.filled())))
            .map_err(perr(p))?
            .label(format!("end (t = {} τ)", short(l.time_tau)))
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, end.filled()));
        if fmax > 0.0 {
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(perr(p))?
                .label("x–y total active force at the CoM")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], arrow_colour.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(perr(p))?;
    }
    // colour bar
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(50)
        .margin_right(5)
        .y_label_area_size(0)
        .right_y_label_area_size(70)
        .caption("CoM speed (l_min/τ)", ("sans-serif", 13))
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(perr(p))?;
    cb.configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(perr(p))?;
    let steps = 64;
    cb.draw_series((0..steps).map(|k| {
        let a = vmin + (vmax - vmin) * k as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], ramp(k as f64 / (steps - 1) as f64).filled())
    }))
    .map_err(perr(p))?;
    root.present().map_err(perr(p))?;
    Ok(())
}

fn cross_sections(dir: &Path, p: &Path, frames: Option<&[u64]>) -> Result<bool> {
    let Ok(entries) = vtu::read_pvd(&dir.join("series.pvd")) else {
        return Ok(false);
    };
    if entries.is_empty() {
        return Ok(false);
    }
    let mut snaps = Vec::new();
    for e in &entries {
        let path = dir.join(&e.file);
        let d = vtu::read(&path)?;
        snaps.push((d.frame.unwrap_or(snaps.len() as u64), e.time, path));
    }
    let chosen: Vec<usize> = match frames {
        Some(fs) => {
            let mut v = Vec::new();
            for f in fs {
                let k = snaps.iter().position(|s| s.0 == *f).ok_or_else(|| {
                    let have: Vec<String> = snaps.iter().map(|s| s.0.to_string()).collect();
                    Error::input(format!(
                        "--frames: frame {f} has no snapshot (allowed: {})",
                        have.join(", ")
                    ))
                })?;
                v.push(k);
            }
            v
        }
        None => {
            let mut v = vec![0, snaps.len() / 2, snaps.len() - 1];
            v.dedup();
            v
        }
    };
    let z_ad = checkpoint::read(&dir.join("checkpoint")).ok().and_then(|s| {
        if s.scene.wall {
            s.scene.substrate_height
        } else {
            None
        }
    });
    let mut curves = Vec::new();
    let mut profiles: Vec<(u64, Vec<(f64, f64)>)> = Vec::new();
    for &k in &chosen {
        let d = vtu::read(&snaps[k].2)?;
        let mesh = vtu::to_mesh(&snaps[k].2, &d)?;
        let c = mesh.center_of_mass();
        let shift = |segs: Vec<[[f64; 2]; 2]>, h: f64| -> Vec<[[f64; 2]; 2]> {
            segs.into_iter().map(|s| s.map(|q| [q[0] - h, q[1]])).collect()
        };
        let xz = shift(observables::cross_section(&mesh, Plane::Y(c.y)), c.x);
        let yz = shift(observables::cross_section(&mesh, Plane::X(c.x)), c.y);
        curves.push((snaps[k].0, snaps[k].1, xz, yz));
        // C_i vs θ_i over the largest (leading-edge) cluster, MODEL.md §8 item 11
        let mut pol = minicell::Vec3::zeros();
        for i in (0..mesh.n_vertices()).filter(|&i| mesh.is_protein(i)) {
            pol += mesh.vertex_geometry(i).normal;
        }
        let th = observables::polarity_angles(&mesh, &pol);
        let cl = observables::clusters(&mesh);
        let pts = cl
            .members
            .first()
            .map(|m| {
                m.iter()
                    .map(|&i| (th[i].to_degrees(), mesh.vertex_geometry(i).curvature))
                    .collect()
            })
            .unwrap_or_default();
        profiles.push((snaps[k].0, pts));
    }
    let root = canvas(p, (1200, 600))?;
    let halves = root.split_evenly((1, 2));
    for (panel, title, xlabel) in [
        (0, "x–z section at y = y_cm", "x − x_cm (l_min)"),
        (1, "y–z section at x = x_cm", "y − y_cm (l_min)"),
    ] {
        let all = curves
            .iter()
            .flat_map(|c| if panel == 0 { &c.2 } else { &c.3 })
            .flatten();
        let (h0, h1) = range(all.clone().map(|q| q[0]));
        let (v0, v1) = range(all.map(|q| q[1]).chain(z_ad));
        let half = ((h1 - h0).max(v1 - v0)) / 2.0;
        let (hm, vm) = ((h0 + h1) / 2.0, (v0 + v1) / 2.0);
        let mut chart = cartesian(
            &halves[panel],
            p,
            title,
            Frame::new(18, 10, 40, 50),
            hm - half..hm + half,
            vm - half..vm + half,
        )?;
        draw_mesh(&mut chart, p, xlabel, "z (l_min)", 14)?;
        if let Some(z) = z_ad {
            chart
                .draw_series(LineSeries::new(
                    vec![(hm - half, z), (hm + half, z)],
                    BLACK.stroke_width(2),
                ))
                .map_err(perr(p))?
                .label("substrate")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        }
        for (k, c) in curves.iter().enumerate() {
            let col = run_colour(k);
            let segs = if panel == 0 { &c.2 } else { &c.3 };
            chart
                .draw_series(
                    segs.iter()
                        .map(|s| PathElement::new(vec![(s[0][0], s[0][1]), (s[1][0], s[1][1])], col.stroke_width(2))),
                )
                .map_err(perr(p))?
                .label(format!("frame {} (t = {} τ)", c.0, c.1))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        }
        draw_legend(&mut chart, p, 13)?;
    }
    root.present().map_err(perr(p))?;
    curvature_profile(&p.with_file_name("curvature_profile.png"), &profiles)?;
    Ok(true)
}

fn curvature_profile(p: &Path, profiles: &[(u64, Vec<(f64, f64)>)]) -> Result<()> {
    let root = canvas(p, (1000, 600))?;
    let (c0, c1) = range(profiles.iter().flat_map(|x| x.1.iter().map(|q| q.1)).chain([0.0, 1.0]));
    let mut chart = cartesian(
        &root,
        p,
        "curvature profile of the largest protein cluster: C_i = C1 + C2 vs θ_i (0 = front)",
        Frame::new(18, 10, 40, 60),
        -180.0..180.0,
        c0..c1,
    )?;
    draw_mesh(
        &mut chart,
        p,
        "θ_i (degrees) between r_i − r_cm and the total active force, x–y",
        "C_i (1/l_min)",
        14,
    )?;
    for (k, (frame, pts)) in profiles.iter().enumerate() {
        let col = run_colour(k);
        chart
            .draw_series(pts.iter().map(|&q| Circle::new(q, 4, col.filled())))
            .map_err(perr(p))?
            .label(format!("frame {frame} ({} proteins)", pts.len()))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, col.filled()));
    }
    draw_legend(&mut chart, p, 13)?;
    root.present().map_err(perr(p))?;
    Ok(())
}

fn clusters_plot(dir: &Path, p: &Path, rows: &[Observables], starts: &[StageStart]) -> Result<()> {
    let root = canvas(p, (1000, 800))?;
    let a = root.split_evenly((2, 1));
    time_panel(
        &a[0],
        p,
        "protein clusters",
        "count / size",
        &[
            ("number of clusters", series(rows, |r| Some(r.n_clusters as f64))),
            ("largest cluster", series(rows, |r| Some(r.largest_cluster as f64))),
            ("second largest", series(rows, |r| Some(r.second_cluster as f64))),
        ],
        starts,
    )?;
    let path = dir.join("clusters.csv");
    let mut sizes: Vec<usize> = Vec::new();
    let mut last_frame = None;
    if let Ok(mut r) = csv::Reader::from_path(&path) {
        let all: Vec<ClusterRow> = r.deserialize().filter_map(|x| x.ok()).collect();
        last_frame = all.iter().map(|c| c.frame).max();
        sizes = all
            .iter()
            .filter(|c| Some(c.frame) == last_frame)
            .map(|c| c.size)
            .collect();
    }
    let maxs = sizes.iter().copied().max().unwrap_or(1);
    let mut hist = vec![0u32; maxs + 1];
    for s in &sizes {
        hist[*s] += 1;
    }
    let hmax = hist.iter().copied().max().unwrap_or(1).max(1);
    let title = match last_frame {
        Some(f) => format!("cluster-size histogram at frame {f} ({} clusters)", sizes.len()),
        None => "cluster-size histogram (no protein clusters)".into(),
    };
    let mut chart = cartesian(
        &a[1],
        p,
        &title,
        Frame::new(20, 10, 40, 70),
        0.5..maxs as f64 + 0.5,
        0.0..hmax as f64 * 1.1,
    )?;
    chart
        .configure_mesh()
        .x_desc("cluster size (protein vertices)")
        .y_desc("number of clusters")
        .x_labels((maxs + 2).min(25))
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                format!("{}", v.round())
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                format!("{}", v.round())
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(perr(p))?;
    chart
        .draw_series(hist.iter().enumerate().skip(1).filter(|(_, &c)| c > 0).map(|(s, &c)| {
            Rectangle::new(
                [(s as f64 - 0.4, 0.0), (s as f64 + 0.4, c as f64)],
                run_colour(0).filled(),
            )
        }))
        .map_err(perr(p))?;
    root.present().map_err(perr(p))?;
    Ok(())
}

// ---------------------------------------------------------------------------
// phase diagram of a sweep
// ---------------------------------------------------------------------------

/// What to draw in a sweep's phase diagram.
#[derive(Clone, Debug, Default)]
pub struct PhaseOptions {
    /// Axis along x (default: the first axis).
    pub x: Option<String>,
    /// Axis along y (default: the second axis, or `replica` with one axis).
    pub y: Option<String>,
    /// Column of `sweep.csv` (a bare observable name means its `_mean`;
    /// default `vcm_mean`, the CoM speed).
    pub value: Option<String>,
    /// Keep only rows with these axis labels (`AXIS=LABEL`).
    pub at: Vec<(String, String)>,
    /// A fixed colour scale `(lo, hi)` (default: lowest to highest mean).
    pub range: Option<(f64, f64)>,
}

/// One cell of a phase diagram.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseCell {
    /// Mean over the matching runs (`None`: no run has a value).
    pub mean: Option<f64>,
    /// Its standard error: between runs with two or more, else the one
    /// run's own (frame) standard error from `sweep.csv`.
    pub se: Option<f64>,
    /// Runs averaged.
    pub n: usize,
}

/// The cells of a phase diagram: `cells[iy][ix]`.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseTable {
    /// x axis name.
    pub x: String,
    /// y axis name.
    pub y: String,
    /// The scene keys the x axis sets (empty for `replica`).
    pub x_keys: Vec<String>,
    /// The scene keys the y axis sets.
    pub y_keys: Vec<String>,
    /// The plotted column.
    pub value: String,
    /// x labels (grid order).
    pub x_labels: Vec<String>,
    /// y labels (grid order).
    pub y_labels: Vec<String>,
    /// The cells, `cells[iy][ix]`.
    pub cells: Vec<Vec<PhaseCell>>,
    /// Axes averaged over besides the seeds.
    pub averaged_axes: Vec<String>,
}

/// Two neighbouring cells, `[iy, ix]` each.
pub type Edge = ([usize; 2], [usize; 2]);

impl PhaseTable {
    /// Neighbouring cells (sharing an edge) whose means differ by less than
    /// two combined standard errors, `|m_a − m_b| < 2 √(se_a² + se_b²)`: no
    /// difference is resolved between them. Pairs lacking a mean or an error
    /// are left out.
    pub fn unresolved_edges(&self) -> Vec<Edge> {
        let mut out = Vec::new();
        let close = |a: &PhaseCell, b: &PhaseCell| match (a.mean, a.se, b.mean, b.se) {
            (Some(ma), Some(sa), Some(mb), Some(sb)) => (ma - mb).abs() < 2.0 * (sa * sa + sb * sb).sqrt(),
            _ => false,
        };
        for (iy, row) in self.cells.iter().enumerate() {
            for (ix, c) in row.iter().enumerate() {
                if ix + 1 < row.len() && close(c, &row[ix + 1]) {
                    out.push(([iy, ix], [iy, ix + 1]));
                }
                if iy + 1 < self.cells.len() && close(c, &self.cells[iy + 1][ix]) {
                    out.push(([iy, ix], [iy + 1, ix]));
                }
            }
        }
        out
    }
}

/// Mean and standard error of one cell from its runs' `(mean, se)` values.
fn cell_of(values: &[(f64, Option<f64>)]) -> PhaseCell {
    let n = values.len();
    match n {
        0 => PhaseCell {
            mean: None,
            se: None,
            n,
        },
        1 => PhaseCell {
            mean: Some(values[0].0),
            se: values[0].1,
            n,
        },
        _ => {
            let m = values.iter().map(|v| v.0).sum::<f64>() / n as f64;
            let var = values.iter().map(|v| (v.0 - m) * (v.0 - m)).sum::<f64>() / (n - 1) as f64;
            PhaseCell {
                mean: Some(m),
                se: Some((var / n as f64).sqrt()),
                n,
            }
        }
    }
}

/// Builds the table from `DIR/sweep.csv` (written by `collect` first if absent).
pub fn phase_table(dir: &Path, opts: &PhaseOptions) -> Result<PhaseTable> {
    let m = crate::sweep::Manifest::read(dir)?;
    let csv_path = dir.join("sweep.csv");
    if !csv_path.exists() {
        crate::collect::collect(dir, &Default::default())?;
    }
    let mut r =
        csv::Reader::from_path(&csv_path).map_err(|e| Error::runtime(format!("{}: {e}", csv_path.display())))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| Error::input(format!("{}: {e}", csv_path.display())))?
        .iter()
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|x| {
            x.map(|rec| rec.iter().map(str::to_string).collect())
                .map_err(|e| Error::input(format!("{}: {e}", csv_path.display())))
        })
        .collect::<Result<_>>()?;
    let names: Vec<String> = m.axes.iter().map(|a| a.name.clone()).collect();
    let labels_of = |name: &str| -> Option<Vec<String>> {
        if name == "replica" {
            return Some((0..m.seeds).map(|k| k.to_string()).collect());
        }
        m.axes.iter().find(|a| a.name == name).map(|a| a.labels.clone())
    };
    let keys_of = |name: &str| -> Vec<String> {
        m.axes
            .iter()
            .find(|a| a.name == name)
            .map(|a| a.keys.clone())
            .unwrap_or_default()
    };
    let allowed = || format!("{} | replica", names.join(" | "));
    let x = opts
        .x
        .clone()
        .or_else(|| names.first().cloned())
        .ok_or_else(|| Error::input(format!("{}: the sweep has no axes: nothing to map", dir.display())))?;
    let y = opts.y.clone().unwrap_or_else(|| {
        names
            .iter()
            .find(|n| **n != x)
            .cloned()
            .unwrap_or_else(|| "replica".into())
    });
    for (flag, a) in [("--x", &x), ("--y", &y)] {
        if labels_of(a).is_none() {
            return Err(Error::input(format!(
                "{flag} = {a} is not an axis of the sweep (allowed: {})",
                allowed()
            )));
        }
    }
    if x == y {
        return Err(Error::input(format!(
            "--x and --y are both {x} (allowed: two different axes)"
        )));
    }
    let value = opts.value.clone().unwrap_or_else(|| "vcm_mean".into());
    let value = if header.contains(&value) {
        value
    } else if header.contains(&format!("{value}_mean")) {
        format!("{value}_mean")
    } else {
        return Err(Error::input(format!(
            "--value = {value} is not a column of {} (allowed: a column such as w_ad_mean, vcm_mean, largest_cluster_mean, or an observable name: {})",
            csv_path.display(),
            crate::collect::OBSERVABLES.iter().map(|o| o.0).collect::<Vec<_>>().join(", ")
        )));
    };
    let col = |name: &str| header.iter().position(|h| h == name);
    let (cx, cy, cv) = (
        col(&x).expect("axis column"),
        col(&y).expect("axis column"),
        col(&value).expect("checked"),
    );
    // the run's own standard error goes with a `_mean` column
    let cse = value.strip_suffix("_mean").and_then(|b| col(&format!("{b}_se")));
    let mut filters = Vec::new();
    for (a, l) in &opts.at {
        let Some(labels) = labels_of(a) else {
            return Err(Error::input(format!(
                "--at {a}={l}: {a} is not an axis (allowed: {})",
                allowed()
            )));
        };
        if !labels.contains(l) {
            return Err(Error::input(format!(
                "--at {a}={l}: no such value (allowed: {})",
                labels.join(" | ")
            )));
        }
        filters.push((col(a).expect("axis column"), l.clone()));
    }
    let (xl, yl) = (labels_of(&x).expect("checked"), labels_of(&y).expect("checked"));
    // per cell, each run's (mean, own s.e.)
    type Runs = Vec<(f64, Option<f64>)>;
    let mut values: Vec<Vec<Runs>> = vec![vec![Vec::new(); xl.len()]; yl.len()];
    for row in &rows {
        if filters.iter().any(|(c, l)| &row[*c] != l) {
            continue;
        }
        let (Some(ix), Some(iy)) = (
            xl.iter().position(|l| *l == row[cx]),
            yl.iter().position(|l| *l == row[cy]),
        ) else {
            continue;
        };
        if let Ok(v) = row[cv].parse::<f64>() {
            if v.is_finite() {
                let se = cse.and_then(|c| row[c].parse::<f64>().ok()).filter(|s| s.is_finite());
                values[iy][ix].push((v, se));
            }
        }
    }
    let cells = values.iter().map(|r| r.iter().map(|v| cell_of(v)).collect()).collect();
    let averaged_axes = names
        .iter()
        .filter(|n| **n != x && **n != y && !opts.at.iter().any(|(a, _)| a == *n))
        .cloned()
        .collect();
    Ok(PhaseTable {
        x_keys: keys_of(&x),
        y_keys: keys_of(&y),
        x,
        y,
        value,
        x_labels: xl,
        y_labels: yl,
        cells,
        averaged_axes,
    })
}

/// Parses `--range LO,HI` (a fixed colour scale for the phase diagram).
pub fn parse_range(s: &str) -> std::result::Result<(f64, f64), String> {
    let bad = || format!("--range {s}: expected LO,HI with finite numbers LO < HI, e.g. --range 0,0.5");
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    let (lo, hi) = (
        a.trim().parse::<f64>().map_err(|_| bad())?,
        b.trim().parse::<f64>().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// Name and unit of a `sweep.csv` column (`NAME_mean`, `NAME_se` or another).
pub fn column_label(column: &str) -> (String, &'static str) {
    let base = column
        .strip_suffix("_mean")
        .or_else(|| column.strip_suffix("_se"))
        .unwrap_or(column);
    let (name, unit) = match base {
        "w_b" => ("bending energy W_b", "k_BT"),
        "w_d" => ("binding energy W_d", "k_BT"),
        "w_ad" => ("adhesion energy W_ad", "k_BT"),
        "w_conservative" => ("W_b + W_d + W_ad", "k_BT"),
        "n_adhered" => ("adhered vertices N_ad", "vertices"),
        "adhered_area" => ("adhered area A_ad", "l_min²"),
        "vcm" => ("CoM speed v_cm", "l_min/τ"),
        "fact" => ("|total active force|", "k_BT/l_min"),
        "fact_xy" => ("|x–y total active force|", "k_BT/l_min"),
        "phi" => ("φ, active force to flow (+x without shear)", "°"),
        "theta_ax" => ("θ_ax, body axis to flow (+x without shear)", "°"),
        "largest_cluster" => ("largest protein cluster", "proteins"),
        "second_cluster" => ("second protein cluster", "proteins"),
        "n_clusters" => ("protein clusters", "clusters"),
        "protein_bonds" => ("protein–protein bonds", "bonds"),
        "c_avg_pro" => ("mean C_i over proteins", "1/l_min"),
        "elongation" => ("elongation", "ratio"),
        "area" => ("area A", "l_min²"),
        "volume" => ("volume V", "l_min³"),
        "reduced_volume" => ("reduced volume", "ratio"),
        "height" => ("height", "l_min"),
        "com_z" => ("CoM height z_cm", "l_min"),
        "acc_vertex" => ("vertex-move acceptance", "fraction"),
        "acc_flip" => ("flip acceptance", "fraction"),
        "sweeps_per_s" => ("speed", "sweeps/s"),
        "wall_time_s" => ("wall time", "s"),
        _ => return (column.to_string(), ""),
    };
    let what = if column.ends_with("_se") {
        format!("s.e. of {name}")
    } else {
        name.to_string()
    };
    (what, unit)
}

/// The unit of a scene key (its last segment), or "" if it has none.
pub fn key_unit(key: &str) -> &'static str {
    match key.rsplit('.').next().unwrap_or(key) {
        "bending_rigidity" | "binding_energy" | "adhesion_strength" => "k_BT",
        "active_force" | "shear_offset" => "k_BT/l_min",
        "shear_rate" => "k_BT/l_min²",
        "adhesion_cutoff" | "step_size" | "stepsize" | "max_bond_length" | "dmax" | "height" => "l_min",
        "spontaneous_curvature" => "1/l_min",
        "density" => "fraction of vertices",
        "count" => "proteins",
        "sweeps" | "frame_sweeps" => "sweeps",
        _ => "",
    }
}

/// `name (unit) — key` for an axis title.
fn axis_title(name: &str, keys: &[String]) -> String {
    if name == "replica" {
        return "replica (seed number)".into();
    }
    let unit = keys.first().map(|k| key_unit(k)).unwrap_or("");
    let mut s = name.to_string();
    if !unit.is_empty() {
        s.push_str(&format!(" ({unit})"));
    }
    if !(keys.is_empty() || keys.len() == 1 && keys[0] == name) {
        s.push_str(&format!(" — {}", keys.join(", ")));
    }
    s
}

fn short(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.2e}")
    } else {
        let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    }
}

/// `mean` and `± se`, both to the decimal of the error's second significant digit.
pub fn mean_pm(mean: f64, se: Option<f64>) -> (String, Option<String>) {
    match se {
        Some(e) if e > 0.0 && e.is_finite() && mean.abs() < 1e6 && e >= 1e-6 => {
            let digits = (1 - e.log10().floor() as i32).clamp(0, 8) as usize;
            (format!("{mean:.digits$}"), Some(format!("± {e:.digits$}")))
        }
        Some(0.0) => (short(mean), Some("± 0".into())),
        Some(e) => (short(mean), Some(format!("± {}", short(e)))),
        None => (short(mean), None),
    }
}

/// `minicell plot DIR` on a sweep directory: a heat map of one column of
/// `sweep.csv` over two axes, averaged over seeds (and over the axes not
/// shown, unless fixed with `--at`), written to
/// `DIR/plots/phase_VALUE_X_Y.png`. Each cell shows mean ± s.e. and the
/// number of runs; `≈` on the edge between two cells marks means that differ
/// by less than two combined standard errors.
pub fn phase_diagram(dir: &Path, opts: &PhaseOptions) -> Result<PathBuf> {
    register_fonts();
    let t = phase_table(dir, opts)?;
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, "create", &e))?;
    let safe = |s: &str| s.replace(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'), "-");
    let p = out.join(format!("phase_{}_{}_{}.png", safe(&t.value), safe(&t.x), safe(&t.y)));
    let (w, h) = (1300u32, 980u32);
    let root = BitMapBackend::new(&p, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(perr(&p))?;
    let (nx, ny) = (t.x_labels.len(), t.y_labels.len());
    let (left, right, top, bottom) = (200i32, 250i32, 130i32, 190i32);
    let gw = (w as i32 - left - right) as f64 / nx as f64;
    let gh = (h as i32 - top - bottom) as f64 / ny as f64;
    let vals: Vec<f64> = t.cells.iter().flatten().filter_map(|c| c.mean).collect();
    let (lo, hi) = match opts.range {
        Some(r) => r,
        None => vals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v))),
    };
    let norm = |v: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    let centre = Pos::new(HPos::Center, VPos::Center);
    let font = |size: f64| ("sans-serif", size).into_font();
    let text = |s: String, at: (i32, i32), size: f64, pos: Pos| -> Result<()> {
        root.draw(&Text::new(s, at, font(size).color(&BLACK).pos(pos)))
            .map_err(perr(&p))
    };
    let (vname, vunit) = column_label(&t.value);
    let vtitle = if vunit.is_empty() {
        vname.clone()
    } else {
        format!("{vname} ({vunit})")
    };
    let mut title = format!(
        "{vtitle}, {}",
        if t.value.ends_with("_mean") {
            "late-time mean"
        } else {
            "per run"
        }
    );
    if !opts.at.is_empty() {
        let at: Vec<String> = opts.at.iter().map(|(a, l)| format!("{a} = {l}")).collect();
        title.push_str(&format!(", {}", at.join(", ")));
    }
    root.draw(&Text::new(
        title,
        (w as i32 / 2, 32),
        font(26.0).style(FontStyle::Bold).color(&BLACK).pos(centre),
    ))
    .map_err(perr(&p))?;
    let mut sub = format!("column {} of sweep.csv, ", t.value);
    sub.push_str(if t.y == "replica" {
        "one cell per seed"
    } else {
        "averaged over seeds"
    });
    if !t.averaged_axes.is_empty() {
        sub.push_str(&format!(" and over {}", t.averaged_axes.join(", ")));
    }
    sub.push_str("; cell: mean ± s.e. (n runs)");
    text(sub, (w as i32 / 2, 68), 17.0, centre)?;
    text(
        "≈ between two cells: their means differ by less than 2 combined s.e. (no difference resolved)".into(),
        (w as i32 / 2, 94),
        17.0,
        centre,
    )?;
    let cell_box = |iy: usize, ix: usize| {
        // the first y label at the bottom
        let y0 = top + ((ny - 1 - iy) as f64 * gh) as i32;
        let y1 = top + ((ny - iy) as f64 * gh) as i32;
        let x0 = left + (ix as f64 * gw) as i32;
        let x1 = left + ((ix + 1) as f64 * gw) as i32;
        (x0, y0, x1, y1)
    };
    for (iy, row) in t.cells.iter().enumerate() {
        for (ix, c) in row.iter().enumerate() {
            let (x0, y0, x1, y1) = cell_box(iy, ix);
            let (fill, ink) = match c.mean {
                Some(v) => {
                    let f = norm(v);
                    (ramp(f), if f.clamp(0.0, 1.0) < 0.6 { WHITE } else { BLACK })
                }
                None => (RGBColor(220, 220, 220), BLACK),
            };
            root.draw(&Rectangle::new([(x0, y0), (x1, y1)], fill.filled()))
                .map_err(perr(&p))?;
            root.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.stroke_width(2)))
                .map_err(perr(&p))?;
            let lines: Vec<(String, f64)> = match c.mean {
                Some(v) => {
                    let (m, e) = mean_pm(v, c.se);
                    let mut l = vec![(m, 26.0)];
                    if let Some(e) = e {
                        l.push((e, 20.0));
                    }
                    if gh > 70.0 {
                        l.push((format!("n = {}", c.n), 15.0));
                    }
                    l
                }
                None => vec![("no data".into(), 18.0)],
            };
            let (cxp, cyp) = ((x0 + x1) / 2, (y0 + y1) / 2);
            for (k, (line, size)) in lines.iter().enumerate() {
                let dy = (k as i32 * 2 - (lines.len() as i32 - 1)) * 13;
                root.draw(&Text::new(
                    line.clone(),
                    (cxp, cyp + dy),
                    font(*size).color(&ink).pos(centre),
                ))
                .map_err(perr(&p))?;
            }
        }
        let (_, y0, _, y1) = cell_box(iy, 0);
        text(
            t.y_labels[iy].clone(),
            (left - 12, (y0 + y1) / 2),
            20.0,
            Pos::new(HPos::Right, VPos::Center),
        )?;
    }
    for (a, b) in t.unresolved_edges() {
        let (ax0, ay0, ax1, ay1) = cell_box(a[0], a[1]);
        let at = if a[0] == b[0] {
            (ax1, (ay0 + ay1) / 2)
        } else {
            // b is the row above a
            ((ax0 + ax1) / 2, ay0)
        };
        root.draw(&Rectangle::new(
            [(at.0 - 14, at.1 - 12), (at.0 + 14, at.1 + 12)],
            WHITE.filled(),
        ))
        .map_err(perr(&p))?;
        root.draw(&Rectangle::new(
            [(at.0 - 14, at.1 - 12), (at.0 + 14, at.1 + 12)],
            BLACK.stroke_width(1),
        ))
        .map_err(perr(&p))?;
        text("≈".into(), at, 24.0, centre)?;
    }
    for (ix, l) in t.x_labels.iter().enumerate() {
        let xc = left + ((ix as f64 + 0.5) * gw) as i32;
        text(l.clone(), (xc, h as i32 - bottom + 22), 20.0, centre)?;
    }
    text(
        axis_title(&t.x, &t.x_keys),
        (left + (w as i32 - left - right) / 2, h as i32 - bottom + 62),
        22.0,
        centre,
    )?;
    root.draw(&Text::new(
        axis_title(&t.y, &t.y_keys),
        (40, top + (h as i32 - top - bottom) / 2),
        font(22.0).transform(FontTransform::Rotate270).color(&BLACK).pos(centre),
    ))
    .map_err(perr(&p))?;
    let se_note = if t.cells.iter().flatten().any(|c| c.n == 1) {
        "s.e.: between the runs of a cell (n ≥ 2); for n = 1 the run's own s.e. over its frames, a lower bound (frames are correlated)"
    } else {
        "s.e.: standard error of the mean between the runs of a cell"
    };
    text(se_note.into(), (w as i32 / 2, h as i32 - bottom + 105), 15.0, centre)?;
    let scale_note = match opts.range {
        Some((a, b)) => format!("colour scale fixed by --range {a},{b}; values outside it take the end colours"),
        None => "colour scale: lowest to highest mean (fix it with --range LO,HI)".into(),
    };
    text(scale_note, (w as i32 / 2, h as i32 - bottom + 130), 15.0, centre)?;
    // colour bar
    let (bx0, bx1) = (w as i32 - right + 40, w as i32 - right + 70);
    let (by0, by1) = (top, h as i32 - bottom);
    let steps = 100;
    for k in 0..steps {
        let ya = by1 - ((k + 1) * (by1 - by0)) / steps;
        let yb = by1 - (k * (by1 - by0)) / steps;
        root.draw(&Rectangle::new(
            [(bx0, ya), (bx1, yb)],
            ramp(k as f64 / (steps - 1) as f64).filled(),
        ))
        .map_err(perr(&p))?;
    }
    root.draw(&Rectangle::new([(bx0, by0), (bx1, by1)], BLACK.stroke_width(1)))
        .map_err(perr(&p))?;
    if lo.is_finite() {
        for f in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let yy = by1 - (f * (by1 - by0) as f64) as i32;
            root.draw(&PathElement::new(vec![(bx1, yy), (bx1 + 6, yy)], BLACK.stroke_width(1)))
                .map_err(perr(&p))?;
            text(
                short(lo + f * (hi - lo)),
                (bx1 + 10, yy),
                17.0,
                Pos::new(HPos::Left, VPos::Center),
            )?;
        }
    }
    root.draw(&Text::new(
        vtitle,
        (bx1 + 110, (by0 + by1) / 2),
        font(20.0).transform(FontTransform::Rotate270).color(&BLACK).pos(centre),
    ))
    .map_err(perr(&p))?;
    root.present().map_err(perr(&p))?;
    drop(root);
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_font_renders_text_without_system_fonts() {
        register_fonts();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.png");
        {
            let root = BitMapBackend::new(&p, (200, 80)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            root.draw(&Text::new(
                "W_b φ τ",
                (10, 20),
                ("sans-serif", 30).into_font().color(&BLACK),
            ))
            .unwrap();
            root.present().unwrap();
        }
        // decode the PNG back and count dark pixels: text was drawn
        let img = image_pixels(&p);
        let dark = img.iter().filter(|&&v| v < 128).count();
        assert!(dark > 100, "only {dark} dark pixels: no text rendered");
    }

    fn image_pixels(p: &Path) -> Vec<u8> {
        // the bitmap backend can also draw into a buffer; render the same text there
        let mut buf = vec![255u8; 200 * 80 * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (200, 80)).into_drawing_area();
            root.draw(&Text::new(
                "W_b φ τ",
                (10, 20),
                ("sans-serif", 30).into_font().color(&BLACK),
            ))
            .unwrap();
            root.present().unwrap();
        }
        assert!(std::fs::metadata(p).unwrap().len() > 100);
        buf.chunks(3).map(|c| c[0]).collect()
    }

    #[test]
    fn wrapped_angles_are_broken_not_joined() {
        let v = unwrap_breaks(vec![(0.0, 170.0), (1.0, -175.0), (2.0, -170.0)], 180.0);
        assert_eq!(v.len(), 4);
        assert!(v[1].1.is_nan());
        assert_eq!(v[3], (2.0, -170.0));
    }

    #[test]
    fn colour_ramp_and_ranges() {
        assert_eq!(ramp(0.0), RGBColor(68, 1, 84));
        assert_eq!(ramp(1.0), RGBColor(253, 231, 37));
        assert_eq!(ramp(f64::NAN), ramp(0.0));
        let (a, b) = range([1.0, 3.0, f64::NAN].into_iter());
        assert!(a < 1.0 && b > 3.0);
        let (a, b) = range([2.0].into_iter());
        assert!(a < 2.0 && b > 2.0);
        assert_eq!(range(std::iter::empty()), (0.0, 1.0));
    }

    fn cell(mean: f64, se: f64) -> PhaseCell {
        PhaseCell {
            mean: Some(mean),
            se: Some(se),
            n: 2,
        }
    }

    #[test]
    fn neighbours_within_two_errors_are_unresolved() {
        // four means equal within their errors, and one step far outside them
        let t = PhaseTable {
            x: "a".into(),
            y: "b".into(),
            x_keys: vec!["physics.a".into()],
            y_keys: vec![],
            value: "vcm_mean".into(),
            x_labels: vec!["0".into(), "1".into(), "2".into()],
            y_labels: vec!["0".into(), "1".into()],
            cells: vec![
                vec![cell(0.231, 0.03), cell(0.267, 0.03), cell(0.9, 0.03)],
                vec![cell(0.24, 0.03), cell(0.25, 0.03), cell(0.95, 0.03)],
            ],
            averaged_axes: vec![],
        };
        let e = t.unresolved_edges();
        // 0.267 − 0.231 = 0.036 < 2·√2·0.03 = 0.085; 0.9 − 0.267 is resolved
        assert!(e.contains(&([0, 0], [0, 1])));
        assert!(e.contains(&([0, 0], [1, 0])));
        assert!(e.contains(&([0, 1], [1, 1])));
        assert!(e.contains(&([0, 2], [1, 2])), "0.95 − 0.9 = 0.05 < 0.085");
        assert!(!e
            .iter()
            .any(|&(a, b)| (a, b) == ([0, 1], [0, 2]) || (a, b) == ([1, 1], [1, 2])));
        assert_eq!(e.len(), 5);
        // a missing error says nothing
        let mut t2 = t.clone();
        t2.cells[0][0].se = None;
        assert!(!t2.unresolved_edges().iter().any(|&(a, _)| a == [0, 0]));
    }

    #[test]
    fn cells_take_the_error_between_runs_or_the_runs_own() {
        let c = cell_of(&[(1.0, Some(0.5)), (3.0, Some(0.5))]);
        assert_eq!(c.mean, Some(2.0));
        // s = √2, s.e. = s/√2 = 1 (the frame errors are not used)
        assert!((c.se.unwrap() - 1.0).abs() < 1e-12);
        let one = cell_of(&[(1.5, Some(0.2))]);
        assert_eq!((one.mean, one.se, one.n), (Some(1.5), Some(0.2), 1));
        assert_eq!(cell_of(&[]).mean, None);
    }

    #[test]
    fn labels_carry_names_units_and_matching_decimals() {
        assert_eq!(column_label("vcm_mean"), ("CoM speed v_cm".to_string(), "l_min/τ"));
        assert_eq!(column_label("phi_mean").1, "°");
        assert_eq!(column_label("w_ad_se").0, "s.e. of adhesion energy W_ad");
        assert_eq!(column_label("frames"), ("frames".to_string(), ""));
        assert_eq!(key_unit("stage[1].physics.shear_rate"), "k_BT/l_min²");
        assert_eq!(
            axis_title("adhesion_strength", &["physics.adhesion_strength".into()]),
            "adhesion_strength (k_BT) — physics.adhesion_strength"
        );
        assert_eq!(mean_pm(0.2314, Some(0.0312)), ("0.231".into(), Some("± 0.031".into())));
        assert_eq!(mean_pm(152.4, Some(3.1)), ("152.4".into(), Some("± 3.1".into())));
        assert_eq!(mean_pm(2.0, None).1, None);
        assert_eq!(parse_range("0,0.5"), Ok((0.0, 0.5)));
        assert_eq!(parse_range("-1, 2"), Ok((-1.0, 2.0)));
        for bad in ["1", "2,1", "a,b", "0,inf"] {
            assert!(parse_range(bad).is_err(), "{bad}");
        }
        assert_eq!(nice_below(0.37), 0.2);
        assert_eq!(nice_below(7.0), 5.0);
        assert_eq!(nice_below(1.0), 1.0);
    }

    #[test]
    fn stage_boundaries_carry_the_stage_names() {
        let names = vec!["equilibrate".to_string(), "shear".to_string()];
        let rows = [(0, 0.0), (0, 1.0), (1, 2.0), (2, 3.0)];
        let st = stage_starts(&rows, &names);
        assert_eq!(
            st,
            vec![
                StageStart {
                    time: 1.0,
                    label: "stage 1: shear".into()
                },
                StageStart {
                    time: 2.0,
                    label: "stage 2".into()
                }
            ]
        );
    }
}
