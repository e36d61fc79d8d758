//! When has a phenotype formed? Criteria on the frame observables
//! (`observables.csv` and `clusters.csv` of the phenotype run).
//!
//! Every frame gets a yes/no from a **per-frame test** of its phenotype;
//! the phenotype has **formed** at a frame when
//!
//! 1. the run has done at least the minimum number of sweeps,
//! 2. the per-frame test held for the last [`STREAK_FRAMES`] frames in a row,
//! 3. the **window tests** over those frames hold: the adhesion energy is
//!    stationary ([`STATIONARY_MAX_REL_CHANGE`]) and, for the polar
//!    crescent, the direction of the active force is persistent
//!    ([`POLAR_MIN_PERSISTENCE`]), for the weakly spread vesicle its mean is
//!    small ([`WEAK_MAX_MEAN_FORCE_FRACTION`]).
//!
//! Force fractions are relative to `N_c·F` (every protein pushing along one
//! direction); cluster fractions to `N_c`. Per-frame tests:
//!
//! | phenotype | per-frame test |
//! |---|---|
//! | polar crescent | largest cluster ≥ [`DOMINANT_FRACTION`]·N_c and \|F_act,xy\| ≥ [`POLAR_MIN_FORCE_FRACTION`]·N_c F |
//! | two-arc | two largest clusters each ≥ [`TWO_ARC_MIN_ARC_FRACTION`]·N_c, together ≥ [`TWO_ARC_MIN_PAIR_FRACTION`]·N_c, on opposite ends of the body axis, each pulling outward along it with \|F_k·ê\| ≥ [`TWO_ARC_MIN_AXIAL_FORCE`]·N_k F; net \|F_act,xy\| ≤ [`MAX_NET_FORCE_FRACTION`]·N_c F; elongation √(λ_max/λ_min) ≥ [`TWO_ARC_MIN_ELONGATION`] |
//! | pancake | a flat vesicle (height ≤ [`PANCAKE_MAX_ASPECT`] × its diameter) whose rim the proteins line: ≥ [`RIM_MIN_FRACTION`] of them on the rim, no gap of more than [`RIM_MAX_GAP_DEG`]° in azimuth between the rim's proteins (see [`RimData`]); net \|F_act,xy\| ≤ [`MAX_NET_FORCE_FRACTION`]·N_c F |
//! | weakly spread | largest cluster < [`WEAK_MAX_LARGEST_FRACTION`]·N_c (scattered proteins: no large cluster, hence neither a crescent, nor two arcs, nor a ring) |
//!
//! **Why the pancake's ring is measured on the mesh, not as one cluster.**
//! The paper's pancake is a closed protein ring along the rim of a flat
//! vesicle. Around the rim of a pancake of the 1447-vertex vesicle there is
//! room for the 100 proteins in about one file, and at a binding energy of
//! 1 k_BT such a file breaks and rejoins all the time: in the runs that
//! formed the shipped pancakes (docs/REPRODUCTION.md) the rim stayed lined
//! with proteins while the largest cluster went from 81 to 33 proteins
//! within 8 000 sweeps. A one-cluster test would therefore count the same
//! state as formed in one frame and not in the next. The rim measures
//! ([`RimData`]) need the positions of every protein, which the frame files
//! do not hold; the phenotype stage takes them from the run's checkpoint at
//! the end of every block and passes them with the block's frames.

use serde::{Deserialize, Serialize};

use crate::observables::{ClusterRow, Observables};

/// Consecutive frames the per-frame test must hold (40 000 sweeps at the
/// default frame of 2000 sweeps).
pub const STREAK_FRAMES: usize = 20;
/// A cluster is dominant from this fraction of all proteins on.
pub const DOMINANT_FRACTION: f64 = 0.6;
/// Polar crescent: least |F_act,xy| / (N_c F). Random, unclustered proteins
/// give ≈ √(2 N_c / 3) / N_c ≈ 0.12 at N_c = 50.
pub const POLAR_MIN_FORCE_FRACTION: f64 = 0.3;
/// Polar crescent: least mean resultant length of the unit polarity vectors
/// over the streak (1 = constant direction; 0.8 ≈ an angular spread of 37°).
pub const POLAR_MIN_PERSISTENCE: f64 = 0.8;
/// Two-arc: least size of each of the two arcs, / N_c.
pub const TWO_ARC_MIN_ARC_FRACTION: f64 = 0.25;
/// Two-arc: least size of the two arcs together, / N_c.
pub const TWO_ARC_MIN_PAIR_FRACTION: f64 = 0.6;
/// Two-arc: least outward axial force of each arc, |F_k·ê| / (N_k F).
pub const TWO_ARC_MIN_AXIAL_FORCE: f64 = 0.2;
/// Two-arc: least elongation √(λ_max/λ_min) of the x–y gyration tensor.
pub const TWO_ARC_MIN_ELONGATION: f64 = 1.3;
/// Two-arc and pancake: largest net |F_act,xy| / (N_c F).
pub const MAX_NET_FORCE_FRACTION: f64 = 0.25;
/// Pancake: the azimuth sectors about the CoM (x–y) of the rim measures.
pub const RIM_SECTORS: usize = 36;
/// Pancake: a vertex is on the rim if its distance from the CoM axis is at
/// least this fraction of the largest one in its sector.
pub const RIM_RADIUS_FRACTION: f64 = 0.85;
/// Pancake: least fraction of the proteins on the rim.
pub const RIM_MIN_FRACTION: f64 = 0.8;
/// Pancake: largest gap in azimuth (about the CoM axis) between two
/// neighbouring proteins on the rim, in degrees (30° of a rim of radius 17
/// is ~9 l_min: seven or eight empty vertices in a row).
pub const RIM_MAX_GAP_DEG: f64 = 30.0;
/// Pancake: largest height / diameter (a hemisphere has 0.5).
pub const PANCAKE_MAX_ASPECT: f64 = 0.35;
/// Weakly spread: largest cluster / N_c (below the two-arc's
/// [`TWO_ARC_MIN_ARC_FRACTION`], so the two phenotypes exclude each other).
pub const WEAK_MAX_LARGEST_FRACTION: f64 = 0.25;
/// Weakly spread: largest |mean F_act,xy over the streak| / (N_c F).
pub const WEAK_MAX_MEAN_FORCE_FRACTION: f64 = 0.15;
/// Every phenotype: largest |mean W_ad (second half of the streak) − mean
/// W_ad (first half)| / |mean W_ad (streak)|.
pub const STATIONARY_MAX_REL_CHANGE: f64 = 0.1;
/// The phenotype run checks the criterion after every this many frames
/// (the run stops at the end of such a block).
pub const CHECK_EVERY_FRAMES: u64 = 5;

/// The phenotype a group forms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phenotype {
    /// One crescent-shaped leading-edge cluster, large persistent active force.
    PolarCrescent,
    /// Two opposing arcs at the ends of an elongated body.
    TwoArc,
    /// Scattered proteins, no persistent force.
    WeaklySpread,
    /// One closed rim (ring) cluster, no net force.
    Pancake,
}

impl Phenotype {
    /// The criterion in words (written into the JSON and the report).
    pub fn describe(self) -> String {
        let common = format!(
            "for {STREAK_FRAMES} consecutive frames after the minimum sweeps, with |ΔW_ad| between the halves of those frames ≤ {STATIONARY_MAX_REL_CHANGE}·|W_ad|"
        );
        match self {
            Phenotype::PolarCrescent => format!(
                "largest cluster ≥ {DOMINANT_FRACTION}·N_c and |F_act,xy| ≥ {POLAR_MIN_FORCE_FRACTION}·N_c·F {common}, and the polarity's mean resultant length over them ≥ {POLAR_MIN_PERSISTENCE}"
            ),
            Phenotype::TwoArc => format!(
                "two largest clusters each ≥ {TWO_ARC_MIN_ARC_FRACTION}·N_c (together ≥ {TWO_ARC_MIN_PAIR_FRACTION}·N_c) at opposite ends of the body axis, each pulling outward with |F_k·e| ≥ {TWO_ARC_MIN_AXIAL_FORCE}·N_k·F, net |F_act,xy| ≤ {MAX_NET_FORCE_FRACTION}·N_c·F, elongation ≥ {TWO_ARC_MIN_ELONGATION}, {common}"
            ),
            Phenotype::WeaklySpread => format!(
                "largest cluster < {WEAK_MAX_LARGEST_FRACTION}·N_c {common}, and |mean F_act,xy| over them ≤ {WEAK_MAX_MEAN_FORCE_FRACTION}·N_c·F"
            ),
            Phenotype::Pancake => format!(
                "height ≤ {PANCAKE_MAX_ASPECT}·diameter, ≥ {RIM_MIN_FRACTION} of the proteins on the rim (≥ {RIM_RADIUS_FRACTION} of the largest distance from the CoM axis in their {}° sector), no gap in azimuth of more than {RIM_MAX_GAP_DEG}° between the rim's proteins, net |F_act,xy| ≤ {MAX_NET_FORCE_FRACTION}·N_c·F, {common}",
                360 / RIM_SECTORS
            ),
        }
    }
}

/// Every threshold by name (for `verdict.json` and the phenotype JSON).
pub fn thresholds() -> serde_json::Value {
    serde_json::json!({
        "STREAK_FRAMES": STREAK_FRAMES,
        "DOMINANT_FRACTION": DOMINANT_FRACTION,
        "POLAR_MIN_FORCE_FRACTION": POLAR_MIN_FORCE_FRACTION,
        "POLAR_MIN_PERSISTENCE": POLAR_MIN_PERSISTENCE,
        "TWO_ARC_MIN_ARC_FRACTION": TWO_ARC_MIN_ARC_FRACTION,
        "TWO_ARC_MIN_PAIR_FRACTION": TWO_ARC_MIN_PAIR_FRACTION,
        "TWO_ARC_MIN_AXIAL_FORCE": TWO_ARC_MIN_AXIAL_FORCE,
        "TWO_ARC_MIN_ELONGATION": TWO_ARC_MIN_ELONGATION,
        "MAX_NET_FORCE_FRACTION": MAX_NET_FORCE_FRACTION,
        "RIM_SECTORS": RIM_SECTORS,
        "RIM_RADIUS_FRACTION": RIM_RADIUS_FRACTION,
        "RIM_MIN_FRACTION": RIM_MIN_FRACTION,
        "RIM_MAX_GAP_DEG": RIM_MAX_GAP_DEG,
        "PANCAKE_MAX_ASPECT": PANCAKE_MAX_ASPECT,
        "WEAK_MAX_LARGEST_FRACTION": WEAK_MAX_LARGEST_FRACTION,
        "WEAK_MAX_MEAN_FORCE_FRACTION": WEAK_MAX_MEAN_FORCE_FRACTION,
        "STATIONARY_MAX_REL_CHANGE": STATIONARY_MAX_REL_CHANGE,
        "CHECK_EVERY_FRAMES": CHECK_EVERY_FRAMES,
    })
}

/// One protein cluster of a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ClusterData {
    /// Size N_k.
    pub size: usize,
    /// Active force F_k (x, y).
    pub force: [f64; 2],
    /// Centroid (x, y).
    pub centroid: [f64; 2],
    /// Radius of the circle fitted to its x–y positions.
    pub radius: Option<f64>,
    /// RMS residual of that fit.
    pub rms: Option<f64>,
}

/// The rim of a vesicle and the proteins on it, from the positions of all
/// vertices (the pancake's per-frame test).
///
/// About the vertical axis through the CoM, the x–y plane is cut into
/// [`RIM_SECTORS`] sectors; a sector's rim radius is the largest distance
/// of a vertex in it from that axis, and a vertex is on the rim if it lies
/// at least [`RIM_RADIUS_FRACTION`] of that radius out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RimData {
    /// The sweep of the state measured.
    pub sweep: u64,
    /// Fraction of the proteins on the rim.
    pub rim_fraction: f64,
    /// The largest gap in azimuth between neighbouring proteins on the rim,
    /// in degrees (360 with fewer than two of them).
    pub max_gap_deg: f64,
    /// Mean rim radius over the sectors (sectors without a vertex count 0).
    pub radius: f64,
    /// Height (highest minus lowest z).
    pub height: f64,
}

impl RimData {
    /// The rim measures of the vertices at `pos`; `protein(i)` says whether
    /// vertex i carries a protein.
    pub fn measure(sweep: u64, pos: &[minicell::Vec3], protein: impl Fn(usize) -> bool) -> RimData {
        let n = pos.len();
        if n == 0 {
            return RimData {
                sweep,
                ..RimData::default()
            };
        }
        let (cx, cy) = (
            pos.iter().map(|p| p.x).sum::<f64>() / n as f64,
            pos.iter().map(|p| p.y).sum::<f64>() / n as f64,
        );
        // azimuth in turns, [0, 1), and its sector
        let turn = |p: &minicell::Vec3| (p.y - cy).atan2(p.x - cx) / std::f64::consts::TAU + 0.5;
        let sector = |t: f64| ((t * RIM_SECTORS as f64) as usize).min(RIM_SECTORS - 1);
        let mut rmax = [0.0f64; RIM_SECTORS];
        for p in pos {
            let k = sector(turn(p));
            rmax[k] = rmax[k].max((p.x - cx).hypot(p.y - cy));
        }
        let mut proteins = 0usize;
        let mut rim = Vec::new();
        for (_, p) in pos.iter().enumerate().filter(|&(i, _)| protein(i)) {
            proteins += 1;
            let t = turn(p);
            if (p.x - cx).hypot(p.y - cy) >= RIM_RADIUS_FRACTION * rmax[sector(t)] {
                rim.push(t);
            }
        }
        rim.sort_by(f64::total_cmp);
        let max_gap = match (rim.first(), rim.last()) {
            (Some(&a), Some(&b)) if rim.len() >= 2 => rim.windows(2).map(|w| w[1] - w[0]).fold(a + 1.0 - b, f64::max),
            _ => 1.0,
        };
        let (lo, hi) = pos.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.z), hi.max(p.z))
        });
        RimData {
            sweep,
            rim_fraction: ratio(rim.len() as f64, proteins as f64),
            max_gap_deg: 360.0 * max_gap,
            radius: rmax.iter().sum::<f64>() / RIM_SECTORS as f64,
            height: hi - lo,
        }
    }

    /// Height / diameter.
    pub fn aspect(&self) -> f64 {
        ratio(self.height, 2.0 * self.radius)
    }
}

/// What the criteria need of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameData {
    /// Global sweep.
    pub sweep: u64,
    /// Active force per protein, F.
    pub force_per_protein: f64,
    /// Total active force (x, y).
    pub fact: [f64; 2],
    /// CoM (x, y).
    pub com: [f64; 2],
    /// Body axis (unit, sign arbitrary).
    pub axis: [f64; 2],
    /// √(λ_max/λ_min) of the x–y gyration tensor.
    pub elongation: f64,
    /// Adhesion energy W_ad.
    pub w_ad: f64,
    /// Clusters, largest first.
    pub clusters: Vec<ClusterData>,
    /// Pancake: the rim measures of the state at the end of the frame's
    /// block (`None` elsewhere, and where they are not known).
    pub rim: Option<RimData>,
}

impl FrameData {
    /// Builds a frame from its `observables.csv` row and its `clusters.csv`
    /// rows; `force` is the scene's F.
    pub fn from_rows(obs: &Observables, clusters: &[ClusterRow], force: f64) -> FrameData {
        let mut cl: Vec<ClusterData> = clusters
            .iter()
            .map(|c| ClusterData {
                size: c.size,
                force: [c.fx, c.fy],
                centroid: [c.cx, c.cy],
                radius: c.arc_radius,
                rms: c.arc_rms,
            })
            .collect();
        cl.sort_by_key(|c| std::cmp::Reverse(c.size));
        FrameData {
            sweep: obs.sweep,
            force_per_protein: force,
            fact: [obs.fact_x, obs.fact_y],
            com: [obs.com_x, obs.com_y],
            axis: [obs.axis_x, obs.axis_y],
            elongation: obs.elongation,
            w_ad: obs.w_ad,
            clusters: cl,
            rim: None,
        }
    }

    /// N_c: the proteins of all clusters.
    pub fn n_proteins(&self) -> usize {
        self.clusters.iter().map(|c| c.size).sum()
    }

    fn full_force(&self) -> f64 {
        self.n_proteins() as f64 * self.force_per_protein
    }
}

fn norm(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// A ratio that is 0 (not NaN) for a zero denominator.
fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        0.0
    }
}

/// The quantities of the per-frame tests (all ratios as in the module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameMetrics {
    /// Largest cluster / N_c.
    pub largest_fraction: f64,
    /// Second cluster / N_c.
    pub second_fraction: f64,
    /// |F_act,xy| / (N_c F).
    pub force_fraction: f64,
    /// Elongation √(λ_max/λ_min).
    pub elongation: f64,
    /// Two-arc: min over the two arcs of the outward axial force |F_k·ê|/(N_k F)
    /// (negative if an arc pulls inward or both sit at one end).
    pub arc_axial_force: Option<f64>,
    /// Pancake: fraction of the proteins on the rim ([`RimData`]).
    pub rim_fraction: Option<f64>,
    /// Pancake: the largest gap between the rim's proteins, degrees.
    pub rim_max_gap_deg: Option<f64>,
    /// Pancake: height / diameter.
    pub aspect: Option<f64>,
}

/// The per-frame test of `kind` on `f`, with its quantities.
pub fn frame_test(kind: Phenotype, f: &FrameData) -> (bool, FrameMetrics) {
    let nc = f.n_proteins() as f64;
    let size = |k: usize| f.clusters.get(k).map_or(0, |c| c.size) as f64;
    let mut m = FrameMetrics {
        largest_fraction: ratio(size(0), nc),
        second_fraction: ratio(size(1), nc),
        force_fraction: ratio(norm(f.fact), f.full_force()),
        elongation: f.elongation,
        ..Default::default()
    };
    if nc == 0.0 {
        return (false, m);
    }
    let ok = match kind {
        Phenotype::PolarCrescent => {
            m.largest_fraction >= DOMINANT_FRACTION && m.force_fraction >= POLAR_MIN_FORCE_FRACTION
        }
        Phenotype::WeaklySpread => m.largest_fraction < WEAK_MAX_LARGEST_FRACTION,
        Phenotype::TwoArc => {
            let axial = if f.clusters.len() >= 2 {
                let e = f.axis;
                let arm = |c: &ClusterData| {
                    let side = dot([c.centroid[0] - f.com[0], c.centroid[1] - f.com[1]], e);
                    let pull = dot(c.force, e);
                    // outward: the pull has the sign of the side it sits on
                    (side, ratio(pull * side.signum(), c.size as f64 * f.force_per_protein))
                };
                let (s1, p1) = arm(&f.clusters[0]);
                let (s2, p2) = arm(&f.clusters[1]);
                if s1 * s2 < 0.0 {
                    p1.min(p2)
                } else {
                    -p1.abs().max(p2.abs())
                }
            } else {
                -1.0
            };
            m.arc_axial_force = Some(axial);
            m.largest_fraction >= TWO_ARC_MIN_ARC_FRACTION
                && m.second_fraction >= TWO_ARC_MIN_ARC_FRACTION
                && m.largest_fraction + m.second_fraction >= TWO_ARC_MIN_PAIR_FRACTION
                && axial >= TWO_ARC_MIN_AXIAL_FORCE
                && m.force_fraction <= MAX_NET_FORCE_FRACTION
                && f.elongation >= TWO_ARC_MIN_ELONGATION
        }
        Phenotype::Pancake => match &f.rim {
            Some(r) => {
                m.rim_fraction = Some(r.rim_fraction);
                m.rim_max_gap_deg = Some(r.max_gap_deg);
                m.aspect = Some(r.aspect());
                r.radius > 0.0
                    && r.aspect() <= PANCAKE_MAX_ASPECT
                    && r.rim_fraction >= RIM_MIN_FRACTION
                    && r.max_gap_deg <= RIM_MAX_GAP_DEG
                    && m.force_fraction <= MAX_NET_FORCE_FRACTION
            }
            None => false,
        },
    };
    (ok, m)
}

/// The quantities of the window tests over the last frames.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowMetrics {
    /// Frames in the window.
    pub frames: usize,
    /// Mean resultant length of the unit polarity vectors.
    pub persistence: Option<f64>,
    /// |mean F_act,xy| / (N_c F).
    pub mean_force_fraction: f64,
    /// |mean W_ad(second half) − mean W_ad(first half)| / |mean W_ad|.
    pub w_ad_rel_change: Option<f64>,
}

/// The window quantities over `frames`.
pub fn window_metrics(frames: &[FrameData]) -> WindowMetrics {
    let n = frames.len();
    if n == 0 {
        return WindowMetrics::default();
    }
    let mut u = [0.0, 0.0];
    let mut units = 0usize;
    let mut fsum = [0.0, 0.0];
    let mut full = 0.0;
    for f in frames {
        let l = norm(f.fact);
        if l > 0.0 {
            u[0] += f.fact[0] / l;
            u[1] += f.fact[1] / l;
            units += 1;
        }
        fsum[0] += f.fact[0];
        fsum[1] += f.fact[1];
        full += f.full_force();
    }
    let mean = |s: &[FrameData]| s.iter().map(|f| f.w_ad).sum::<f64>() / s.len() as f64;
    let w_change = if n >= 2 {
        let all = mean(frames);
        let (a, b) = frames.split_at(n / 2);
        (all != 0.0).then(|| ((mean(b) - mean(a)) / all).abs())
    } else {
        None
    };
    WindowMetrics {
        frames: n,
        persistence: (units > 0).then(|| norm(u) / units as f64),
        mean_force_fraction: ratio(norm(fsum), full),
        w_ad_rel_change: w_change,
    }
}

/// The window tests of `kind`.
pub fn window_test(kind: Phenotype, w: &WindowMetrics) -> bool {
    let stationary = w.w_ad_rel_change.is_none_or(|c| c <= STATIONARY_MAX_REL_CHANGE);
    stationary
        && match kind {
            Phenotype::PolarCrescent => w.persistence.is_some_and(|p| p >= POLAR_MIN_PERSISTENCE),
            Phenotype::WeaklySpread => w.mean_force_fraction <= WEAK_MAX_MEAN_FORCE_FRACTION,
            Phenotype::TwoArc | Phenotype::Pancake => true,
        }
}

/// The state of the criterion after the last frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The phenotype has formed (at the last frame).
    pub formed: bool,
    /// Consecutive frames, ending at the last one, that passed the per-frame test.
    pub streak: usize,
    /// Frames the streak needs.
    pub streak_required: usize,
    /// The last frame's sweep.
    pub sweep: u64,
    /// The last frame's quantities.
    pub frame: FrameMetrics,
    /// The window quantities over the last `streak_required` frames.
    pub window: WindowMetrics,
    /// The window tests hold.
    pub window_ok: bool,
}

/// Follows a phenotype run frame by frame.
#[derive(Clone, Debug)]
pub struct Tracker {
    kind: Phenotype,
    min_sweeps: u64,
    streak_required: usize,
    frames: Vec<FrameData>,
    passed: Vec<bool>,
    metrics: Vec<FrameMetrics>,
}

impl Tracker {
    /// A tracker of `kind` that declares formation no earlier than
    /// `min_sweeps`, after `streak_required` passing frames in a row.
    pub fn new(kind: Phenotype, min_sweeps: u64, streak_required: usize) -> Tracker {
        Tracker {
            kind,
            min_sweeps,
            streak_required: streak_required.max(1),
            frames: Vec::new(),
            passed: Vec::new(),
            metrics: Vec::new(),
        }
    }

    /// Adds the next frame.
    pub fn push(&mut self, f: FrameData) {
        let (ok, m) = frame_test(self.kind, &f);
        self.frames.push(f);
        self.passed.push(ok);
        self.metrics.push(m);
    }

    /// The frames so far.
    pub fn frames(&self) -> &[FrameData] {
        &self.frames
    }

    /// The per-frame results so far.
    pub fn passed(&self) -> &[bool] {
        &self.passed
    }

    /// The per-frame quantities so far.
    pub fn metrics(&self) -> &[FrameMetrics] {
        &self.metrics
    }

    /// The criterion at the last frame (`None` before the first frame).
    pub fn evaluate(&self) -> Option<Evaluation> {
        let last = self.frames.last()?;
        let streak = self.passed.iter().rev().take_while(|&&p| p).count();
        let from = self.frames.len().saturating_sub(self.streak_required);
        let window = window_metrics(&self.frames[from..]);
        let window_ok = window_test(self.kind, &window);
        Some(Evaluation {
            formed: last.sweep >= self.min_sweeps && streak >= self.streak_required && window_ok,
            streak,
            streak_required: self.streak_required,
            sweep: last.sweep,
            frame: self.metrics.last().cloned().unwrap_or_default(),
            window,
            window_ok,
        })
    }
}
