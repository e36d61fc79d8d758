//! Acceptance warnings: the run loop watches the per-frame acceptance of
//! every move type and warns (stderr and `summary.json`) when it stays out
//! of a useful band, with a concrete suggestion.
//!
//! Rules (docs/STABILITY.md; the numbers are the constants below):
//!
//! * **vertex moves**: a warning when the acceptance is below 5 % or above
//!   95 % in [`SUSTAINED_FRAMES`] = 3 consecutive frames of one stage. The
//!   suggested step size is `s · max(0.1, √(acc / 0.3))` for a low
//!   acceptance and `s · min(10, √(0.7 / (1 − acc)))` for a high one
//!   (aiming at ≈ 30 %), the latter kept below the no-tunnelling bound
//!   `2 √(1 − l_max²/3)` (0.383 for l_max = 1.7; the scene parser and the
//!   kernel refuse steps from there on) and at most 1.
//! * **bond flips**: only a *low* acceptance is reported, and only below
//!   0.5 %. At the paper's parameters flips are accepted 3–8 % of the time
//!   (most trials make a bond longer than l_max or cost bending energy), so
//!   the 5 % band would warn on every healthy run; below 0.5 % the
//!   triangulation is practically frozen (too tight a bond window, a mesh
//!   stretched to l_max by a large active force, or a tiny step size). Flips
//!   have no step size; the advice names those causes.
//! * **protein exchanges** (off in the paper): below 0.5 % they only cost
//!   time; the advice is to lower their rate. A high exchange acceptance is
//!   normal (w = 0 makes most swaps nearly free) and is not reported.
//!
//! A frame without trials of a move type (e.g. frame 0, or exchanges off)
//! neither counts nor breaks a streak; a frame inside the band, or on the
//! other side of it, ends the streak; a new stage starts afresh. Each move
//! type warns at most once per stage: a warning names the first three
//! frames of the episode and their mean acceptance.
//!
//! The monitor is a pure function of the rows of `observables.csv`, so
//! `resume` rebuilds it by replaying the rows already written and a resumed
//! run reports the same warnings as an uninterrupted one.

use serde::{Deserialize, Serialize};

use crate::observables::Observables;
use crate::scene::Scene;

/// Lower edge of the band for vertex moves.
pub const VERTEX_LOW: f64 = 0.05;
/// Upper edge of the band for vertex moves.
pub const VERTEX_HIGH: f64 = 0.95;
/// Lower edge for flips and exchanges (no upper edge).
pub const FLIP_LOW: f64 = 0.005;
/// Consecutive out-of-band frames that make a warning.
pub const SUSTAINED_FRAMES: usize = 3;
/// The vertex acceptance a suggested step size aims at.
pub const TARGET_ACCEPTANCE: f64 = 0.3;

/// A move type of the engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MoveType {
    /// Vertex displacements.
    Vertex,
    /// Bond flips.
    Flip,
    /// Protein exchanges.
    Exchange,
}

impl MoveType {
    const ALL: [MoveType; 3] = [MoveType::Vertex, MoveType::Flip, MoveType::Exchange];

    fn name(self) -> &'static str {
        match self {
            MoveType::Vertex => "vertex",
            MoveType::Flip => "flip",
            MoveType::Exchange => "exchange",
        }
    }

    fn acceptance(self, o: &Observables) -> Option<f64> {
        match self {
            MoveType::Vertex => o.acc_vertex,
            MoveType::Flip => o.acc_flip,
            MoveType::Exchange => o.acc_exchange,
        }
    }

    /// `Some(true)` below the band, `Some(false)` above, `None` inside.
    fn side(self, acc: f64) -> Option<bool> {
        match self {
            MoveType::Vertex if acc < VERTEX_LOW => Some(true),
            MoveType::Vertex if acc > VERTEX_HIGH => Some(false),
            MoveType::Flip | MoveType::Exchange if acc < FLIP_LOW => Some(true),
            _ => None,
        }
    }
}

/// One acceptance warning, as listed in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AcceptanceWarning {
    /// The move type.
    pub move_type: MoveType,
    /// Stage index.
    pub stage: usize,
    /// First frame of the out-of-band window.
    pub first_frame: u64,
    /// Last frame of the window.
    pub last_frame: u64,
    /// Mean acceptance over the window's frames.
    pub acceptance: f64,
    /// True if the acceptance was below the band, false if above.
    pub low: bool,
    /// The step size in force (vertex moves).
    pub step_size: Option<f64>,
    /// The suggested step size (vertex moves, when one can be given).
    pub suggested_step_size: Option<f64>,
    /// The one-line message printed to stderr.
    pub message: String,
}

#[derive(Clone, Debug, Default)]
struct Streak {
    low: bool,
    frames: Vec<(u64, f64)>,
}

/// Watches the acceptance frame by frame.
#[derive(Clone, Debug, Default)]
pub struct Monitor {
    stage: Option<usize>,
    streaks: [Streak; 3],
    warned: [bool; 3],
    warnings: Vec<AcceptanceWarning>,
}

/// Rounds to two significant digits.
fn two_digits(x: f64) -> f64 {
    if !(x > 0.0) || !x.is_finite() {
        return x;
    }
    format!("{x:.1e}").parse().unwrap_or(x)
}

fn pct(x: f64) -> String {
    let p = 100.0 * x;
    if p != 0.0 && p.abs() < 1.0 {
        format!("{p:.2} %")
    } else {
        format!("{p:.1} %")
    }
}

/// The no-tunnelling bound of the step size, [`crate::scene::no_tunnelling_step`].
pub fn no_tunnelling_bound(max_bond_length: f64) -> f64 {
    crate::scene::no_tunnelling_step(max_bond_length)
}

/// The suggested vertex step size for acceptance `acc` at step size `s`.
pub fn suggest_step(s: f64, acc: f64, max_bond_length: f64) -> f64 {
    if acc < TARGET_ACCEPTANCE {
        two_digits(s * (acc / TARGET_ACCEPTANCE).sqrt().max(0.1))
    } else {
        let up = ((1.0 - TARGET_ACCEPTANCE) / (1.0 - acc).max(1e-12)).sqrt().min(10.0);
        let bound = no_tunnelling_bound(max_bond_length);
        let t = two_digits((s * up).min(bound).min(1.0));
        if t < bound {
            t
        } else {
            // the kernel refuses steps from the bound on: round down below it
            let x = 0.999 * bound.min(1.0);
            let m = 10f64.powi(x.log10().floor() as i32 - 1);
            format!("{:.1e}", (x / m).floor() * m).parse().unwrap_or(x)
        }
    }
}

impl Monitor {
    /// A fresh monitor.
    pub fn new() -> Monitor {
        Monitor::default()
    }

    /// A monitor that has seen `rows` (the frames already written), without
    /// reporting anything: how `resume` rebuilds it.
    pub fn replay(rows: &[Observables], scene: &Scene) -> Monitor {
        let mut m = Monitor::new();
        for r in rows {
            m.observe(r, scene);
        }
        m
    }

    /// Every warning so far.
    pub fn warnings(&self) -> &[AcceptanceWarning] {
        &self.warnings
    }

    /// Feeds one frame; returns the warnings it triggered.
    pub fn observe(&mut self, obs: &Observables, scene: &Scene) -> Vec<AcceptanceWarning> {
        if self.stage != Some(obs.stage) {
            self.stage = Some(obs.stage);
            self.streaks = Default::default();
            self.warned = [false; 3];
        }
        let mut new = Vec::new();
        for (k, mt) in MoveType::ALL.into_iter().enumerate() {
            let Some(acc) = mt.acceptance(obs).filter(|a| a.is_finite()) else {
                continue;
            };
            let streak = &mut self.streaks[k];
            match mt.side(acc) {
                None => streak.frames.clear(),
                Some(low) => {
                    if streak.low != low {
                        streak.frames.clear();
                        streak.low = low;
                    }
                    streak.frames.push((obs.frame, acc));
                    if streak.frames.len() == SUSTAINED_FRAMES && !self.warned[k] {
                        self.warned[k] = true;
                        let w = make_warning(mt, obs.stage, low, &streak.frames, scene);
                        self.warnings.push(w.clone());
                        new.push(w);
                    }
                }
            }
        }
        new
    }
}

fn make_warning(mt: MoveType, stage: usize, low: bool, frames: &[(u64, f64)], scene: &Scene) -> AcceptanceWarning {
    let acc = frames.iter().map(|f| f.1).sum::<f64>() / frames.len() as f64;
    let (first, last) = (frames[0].0, frames[frames.len() - 1].0);
    let m = &scene.moves;
    let s = m.step_size;
    let mut step_size = None;
    let mut suggested = None;
    let advice = match (mt, low) {
        (MoveType::Vertex, true) => {
            let t = suggest_step(s, acc, m.max_bond_length);
            step_size = Some(s);
            suggested = Some(t);
            format!("lower moves.step_size (now {s}) to ~{t}")
        }
        (MoveType::Vertex, false) => {
            step_size = Some(s);
            let t = suggest_step(s, acc, m.max_bond_length);
            if t > s {
                suggested = Some(t);
                format!("the step is too small to change the shape: raise moves.step_size (now {s}) to ~{t}")
            } else {
                format!(
                    "moves.step_size (now {s}) is already at the no-tunnelling bound {:.3} for max_bond_length = {}; the vertex moves are barely constrained (is every term off?)",
                    no_tunnelling_bound(m.max_bond_length),
                    m.max_bond_length
                )
            }
        }
        (MoveType::Flip, _) => format!(
            "the triangulation is practically frozen (the membrane is not fluid): widen the bond window (moves.max_bond_length now {}, the paper's 1.7), avoid forces that stretch the mesh to l_max (active_force · step_size ≲ 1), and do not use a tiny step_size (now {s})",
            m.max_bond_length
        ),
        (MoveType::Exchange, _) => format!(
            "exchanges are nearly all rejected and only cost time: lower moves.protein_exchanges_per_vertex (now {}) or set it to 0",
            m.protein_exchanges_per_vertex
        ),
    };
    let stage_name = scene.stages.get(stage).map(|s| s.name.as_str()).unwrap_or("");
    let message = format!(
        "{} acceptance {} over frames {first}–{last} (stage {stage} \"{stage_name}\"): {advice}",
        mt.name(),
        pct(acc)
    );
    AcceptanceWarning {
        move_type: mt,
        stage,
        first_frame: first,
        last_frame: last,
        acceptance: acc,
        low,
        step_size,
        suggested_step_size: suggested,
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scene(step: f64) -> Scene {
        scene_window(step, 1.7)
    }

    fn scene_window(step: f64, dmax: f64) -> Scene {
        let text = format!(
            "seed = 1\n[mesh]\nnshell = 3\n[moves]\nstep_size = {step}\nmax_bond_length = {dmax}\n[[stage]]\nname = \"a\"\nsweeps = 10\n[[stage]]\nname = \"b\"\nsweeps = 10\n"
        );
        crate::scene::parse(Path::new("t.toml"), &text).unwrap()
    }

    fn row(frame: u64, stage: usize, v: Option<f64>, f: Option<f64>) -> Observables {
        let mesh = minicell::builder::dipyramid(2).unwrap();
        let (mut r, _, _) = crate::observables::measure(&mesh, &Default::default(), &Default::default());
        r.frame = frame;
        r.stage = stage;
        r.acc_vertex = v;
        r.acc_flip = f;
        r
    }

    #[test]
    fn a_sustained_low_vertex_acceptance_warns_once_with_a_smaller_step() {
        // l_max = 1.5 allows steps up to 1
        let sc = scene_window(0.5, 1.5);
        let mut m = Monitor::new();
        let mut got = Vec::new();
        // frame 0 has no statistics; frame 3 is in band and breaks the first streak
        for (f, v) in [(0, None), (1, Some(0.02)), (2, Some(0.03)), (3, Some(0.4))] {
            got.extend(m.observe(&row(f, 0, v, Some(0.05)), &sc));
        }
        assert!(got.is_empty());
        for f in 4..=9 {
            got.extend(m.observe(&row(f, 0, Some(0.021), Some(0.05)), &sc));
        }
        assert_eq!(got.len(), 1, "one warning per episode and stage: {got:?}");
        let w = &got[0];
        assert_eq!((w.first_frame, w.last_frame, w.low), (4, 6, true));
        assert_eq!(w.move_type, MoveType::Vertex);
        assert_eq!(w.step_size, Some(0.5));
        let t = w.suggested_step_size.unwrap();
        assert!(t > 0.1 && t < 0.2, "{t}");
        assert!(
            w.message.starts_with(
                "vertex acceptance 2.1 % over frames 4–6 (stage 0 \"a\"): lower moves.step_size (now 0.5) to ~0.13"
            ),
            "{}",
            w.message
        );
        // a new stage starts afresh
        for f in 10..=12 {
            got.extend(m.observe(&row(f, 1, Some(0.99), Some(0.05)), &sc));
        }
        assert_eq!(got.len(), 2);
        assert!(!got[1].low);
        assert!(
            got[1].message.contains("raise moves.step_size (now 0.5) to ~0.99"),
            "capped below the bound 1: {}",
            got[1].message
        );
        assert_eq!(m.warnings().len(), 2);
        // at the bound (0.383 for l_max = 1.7) no larger step can be suggested
        let sc = scene(0.38);
        let mut m = Monitor::new();
        let w: Vec<_> = (1..=3)
            .flat_map(|f| m.observe(&row(f, 0, Some(0.99), None), &sc))
            .collect();
        assert!(
            w[0].message.contains("already at the no-tunnelling bound 0.383"),
            "{}",
            w[0].message
        );
        assert_eq!(w[0].suggested_step_size, None);
    }

    #[test]
    fn flips_warn_only_when_nearly_frozen() {
        let sc = scene(0.15);
        let mut m = Monitor::new();
        for f in 1..=5 {
            assert!(
                m.observe(&row(f, 0, Some(0.4), Some(0.03)), &sc).is_empty(),
                "3 % flips are healthy"
            );
        }
        let mut got = Vec::new();
        for f in 6..=8 {
            got.extend(m.observe(&row(f, 0, Some(0.4), Some(0.001)), &sc));
        }
        assert_eq!(got.len(), 1);
        assert!(
            got[0].message.starts_with("flip acceptance 0.10 % over frames 6–8"),
            "{}",
            got[0].message
        );
        assert_eq!(got[0].suggested_step_size, None);
        // frames without trials neither count nor break a streak
        let mut m = Monitor::new();
        let mut n = 0;
        for (f, v) in [(1, Some(0.01)), (2, None), (3, Some(0.01)), (4, Some(0.01))] {
            n += m.observe(&row(f, 0, v, None), &sc).len();
        }
        assert_eq!(n, 1);
    }

    #[test]
    fn step_suggestions() {
        assert_eq!(suggest_step(0.5, 0.021, 1.7), 0.13);
        assert_eq!(suggest_step(0.15, 0.0, 1.7), 0.015);
        assert_eq!(suggest_step(1e-6, 1.0, 1.7), 1e-5);
        assert_eq!(suggest_step(0.15, 0.99, 1.7), 0.38);
        assert_eq!(suggest_step(0.01, 0.97, 1.7), 0.048);
        let mut m = Monitor::new();
        let sc = scene(0.01);
        let w: Vec<_> = (1..=3)
            .flat_map(|f| m.observe(&row(f, 0, Some(0.97), None), &sc))
            .collect();
        assert!(
            w[0].message.ends_with("raise moves.step_size (now 0.01) to ~0.048"),
            "{}",
            w[0].message
        );
        assert!((no_tunnelling_bound(1.7) - 0.3830).abs() < 1e-3);
        // replay equals live observation
        let sc = scene(0.3);
        let rows: Vec<_> = (1..=4).map(|f| row(f, 0, Some(0.01), None)).collect();
        let mut live = Monitor::new();
        for r in &rows {
            live.observe(r, &sc);
        }
        assert_eq!(Monitor::replay(&rows, &sc).warnings(), live.warnings());
    }
}
