//! The scene groups of MODEL.md §9: their physics, their shear conditions
//! and the default budgets of the full protocol.

use serde::Serialize;

use crate::error::{Error, Result};

/// The paper's vertex count (`nshell = 17`), against which protein counts
/// are scaled on other meshes.
pub const PAPER_VERTICES: usize = 1447;
/// The paper's subdivision of the dipyramid.
pub const PAPER_NSHELL: usize = 17;
/// Bending rigidity κ of every scene (k_BT).
pub const KAPPA: f64 = 20.0;
/// Binding energy w per protein–protein bond.
pub const BINDING: f64 = 1.0;
/// Spontaneous curvature c0 of a protein vertex.
pub const C0: f64 = 1.0;
/// Adhesion cutoff δz.
pub const ADHESION_CUTOFF: f64 = 1.0;
/// Trial step size s.
pub const STEP_SIZE: f64 = 0.15;
/// Maximal bond length l_max.
pub const MAX_BOND: f64 = 1.7;
/// The shear rate a of every sheared scene except Fig. S1 (k_BT/l_min²).
pub const SHEAR_RATE: f64 = 0.01;
/// The shear rates of Fig. S1.
pub const FIG_S1_RATES: [f64; 4] = [0.0, 0.005, 0.01, 0.012];

/// A scene group of `minicell reproduce`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Group {
    /// The polarised motile crescent (Fig. 2): no shear, along, against, perpendicular.
    Polar,
    /// The two-arc vesicle (Fig. 3): no shear, along and perpendicular to the body axis.
    TwoArc,
    /// The weakly spread vesicle (Fig. S2): no shear, +x, +y.
    WeaklySpread,
    /// The pancake (Fig. S3): no shear, +x, +y.
    Pancake,
    /// The shear-model test of Fig. S1: four protein rows × four shear rates, CoM x–y fixed.
    FigS1,
}

/// Every group, in the order of the docs.
pub const GROUPS: [Group; 5] = [
    Group::Polar,
    Group::TwoArc,
    Group::WeaklySpread,
    Group::Pancake,
    Group::FigS1,
];

/// How a condition's flow direction is given.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Flow {
    /// No shear (a = 0).
    None,
    /// Along the polarity at the stage start (scene value `"along"`).
    Along,
    /// Against the polarity.
    Against,
    /// The polarity turned by +90° about z.
    Perpendicular,
    /// A fixed x–y direction.
    Fixed([f64; 2]),
}

/// One shear condition of a group (one run per seed).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Condition {
    /// Short name (part of the run names, the keys of `verdict.json`).
    pub name: String,
    /// Human-readable description.
    pub label: String,
    /// Shear rate a.
    pub shear_rate: f64,
    /// Flow direction.
    pub flow: Flow,
    /// Protein count on the paper's mesh (Fig. S1 rows differ; else the group's).
    pub proteins: usize,
    /// Active force F.
    pub active_force: f64,
    /// Fig. S1 row letter (`None` for the other groups).
    pub row: Option<char>,
}

impl Group {
    /// How the seeded phenotype start places the proteins, in words.
    pub fn seeded_description(self) -> &'static str {
        match self {
            Group::Polar => "the proteins seeded as one compact patch facing +x (`--placement seeded`)",
            Group::TwoArc => "the proteins seeded as two opposite patches at ±x (`--placement seeded`)",
            Group::Pancake => "a protein-free vesicle spread at E_ad = 3 with the proteins then placed on its contact line (`--placement seeded`)",
            Group::WeaklySpread | Group::FigS1 => "random proteins (MODEL.md §2.2; the seeded start of this group)",
        }
    }

    /// The `[proteins]` lines of the seeded phenotype start (see
    /// [`crate::placement`]): the aggregate where the phenotype has it.
    /// Empty (random proteins) for the weakly-spread vesicle, whose proteins
    /// are scattered, and for Fig. S1, which has no phenotype stage; empty
    /// for the pancake too, whose seeded start is a spread vesicle with the
    /// proteins already on it (`reproduce::phenotype`).
    pub fn seeded_placement(self) -> &'static str {
        match self {
            Group::Polar => "placement = \"patches\"\npatches = 1\n",
            Group::TwoArc => "placement = \"patches\"\npatches = 2\n",
            Group::Pancake | Group::WeaklySpread | Group::FigS1 => "",
        }
    }

    /// Parses a group name; the error lists the allowed names.
    pub fn from_name(name: &str) -> Result<Group> {
        GROUPS.iter().copied().find(|g| g.name() == name).ok_or_else(|| {
            Error::input(format!(
                "reproduce: unknown scene group `{name}` (allowed: {})",
                GROUPS.map(|g| g.name()).join(", ")
            ))
        })
    }

    /// The group's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Group::Polar => "polar",
            Group::TwoArc => "two-arc",
            Group::WeaklySpread => "weakly-spread",
            Group::Pancake => "pancake",
            Group::FigS1 => "fig-s1",
        }
    }

    /// A one-line title (the paper's figure).
    pub fn title(self) -> &'static str {
        match self {
            Group::Polar => "Polar motile crescent (P Fig. 2)",
            Group::TwoArc => "Two-arc vesicle (P Fig. 3)",
            Group::WeaklySpread => "Weakly spread vesicle (P Fig. S2)",
            Group::Pancake => "Pancake (P Fig. S3)",
            Group::FigS1 => "Shear-model test (P Fig. S1)",
        }
    }

    /// True if the group forms a phenotype before the shear stage (all but Fig. S1).
    pub fn has_phenotype(self) -> bool {
        self != Group::FigS1
    }

    /// Adhesion strength E_ad.
    pub fn adhesion(self) -> f64 {
        match self {
            Group::Polar => 3.0,
            Group::TwoArc | Group::WeaklySpread => 1.0,
            Group::Pancake | Group::FigS1 => 0.5,
        }
    }

    /// Active force F of the phenotype (Fig. S1: per row, see [`Group::conditions`]).
    pub fn active_force(self) -> f64 {
        match self {
            Group::Polar | Group::Pancake => 2.0,
            Group::TwoArc => 3.0,
            Group::WeaklySpread => 0.5,
            Group::FigS1 => 0.0,
        }
    }

    /// Protein count on the paper's mesh (Fig. S1: per row).
    pub fn proteins(self) -> usize {
        match self {
            Group::Pancake => 100,
            _ => 50,
        }
    }

    /// The base seed (the seed of the group's shipped scenes in `scenes/`).
    pub fn base_seed(self) -> u64 {
        match self {
            Group::Polar => 11,
            Group::TwoArc => 12,
            Group::WeaklySpread => 13,
            Group::Pancake => 14,
            Group::FigS1 => 20,
        }
    }

    /// Default shear-stage sweeps of the full protocol (MODEL.md §9 durations).
    pub fn default_sweeps(self) -> u64 {
        match self {
            // "~10^4 frames" (P's MC-time labels up to ~11 500, read as frames)
            Group::Polar => 20_000_000,
            // "≥ 100 frames": 200 τ
            Group::TwoArc | Group::WeaklySpread => 400_000,
            // duration not given: 500 τ (as scenes/pancake-*.toml)
            Group::Pancake => 1_000_000,
            // not given: 1000 τ from the dipyramid, the late half averaged
            Group::FigS1 => 2_000_000,
        }
    }

    /// The fraction of a shear run's frames, counted from the end, that
    /// late-time means use.
    pub fn late_fraction(self) -> f64 {
        match self {
            Group::FigS1 => 0.5,
            _ => 0.25,
        }
    }

    /// The conditions of the shear stage, in run order.
    pub fn conditions(self) -> Vec<Condition> {
        let c = |name: &str, label: &str, a: f64, flow: Flow| Condition {
            name: name.into(),
            label: label.into(),
            shear_rate: a,
            flow,
            proteins: self.proteins(),
            active_force: self.active_force(),
            row: None,
        };
        match self {
            Group::Polar => vec![
                c("none", "no shear", 0.0, Flow::None),
                c("along", "shear along the polarity", SHEAR_RATE, Flow::Along),
                c("against", "shear against the polarity", SHEAR_RATE, Flow::Against),
                c(
                    "perpendicular",
                    "shear perpendicular to the polarity (+90° about z)",
                    SHEAR_RATE,
                    Flow::Perpendicular,
                ),
            ],
            Group::TwoArc => vec![
                c("none", "no shear", 0.0, Flow::None),
                c(
                    "along",
                    "shear along the body axis (+x)",
                    SHEAR_RATE,
                    Flow::Fixed([1.0, 0.0]),
                ),
                c(
                    "perpendicular",
                    "shear perpendicular to the body axis (+y)",
                    SHEAR_RATE,
                    Flow::Fixed([0.0, 1.0]),
                ),
            ],
            Group::WeaklySpread | Group::Pancake => vec![
                c("none", "no shear", 0.0, Flow::None),
                c("x", "shear along +x", SHEAR_RATE, Flow::Fixed([1.0, 0.0])),
                c("y", "shear along +y", SHEAR_RATE, Flow::Fixed([0.0, 1.0])),
            ],
            Group::FigS1 => {
                let rows: [(char, usize, f64, &str); 4] = [
                    ('a', 0, 0.0, "protein-free"),
                    ('b', 50, 0.0, "passive, 3.45 %"),
                    ('c', 50, 0.5, "active F = 0.5, 3.45 %"),
                    ('d', 100, 0.0, "passive, 6.91 %"),
                ];
                let mut v = Vec::new();
                for (row, n, f, what) in rows {
                    for a in FIG_S1_RATES {
                        v.push(Condition {
                            name: format!("row-{row}_a{a}"),
                            label: format!("row {row} ({what}), a = {a} along +x"),
                            shear_rate: a,
                            flow: if a > 0.0 { Flow::Fixed([1.0, 0.0]) } else { Flow::None },
                            proteins: n,
                            active_force: f,
                            row: Some(row),
                        });
                    }
                }
                v
            }
        }
    }
}

/// `N_c` on a dipyramid of `n_vertices`: the paper's count scaled by
/// `n_vertices / 1447` (exact on the paper's mesh), at least 1 when the
/// paper's count is not 0.
pub fn scaled_proteins(paper_count: usize, n_vertices: usize) -> usize {
    if paper_count == 0 {
        return 0;
    }
    if n_vertices == PAPER_VERTICES {
        return paper_count;
    }
    ((paper_count as f64 * n_vertices as f64 / PAPER_VERTICES as f64).round() as usize).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_listed() {
        for g in GROUPS {
            assert_eq!(Group::from_name(g.name()).unwrap(), g);
        }
        let e = Group::from_name("polr").unwrap_err();
        assert!(e.message.contains("`polr`") && e.message.contains("two-arc"), "{e}");
    }

    #[test]
    fn fig_s1_has_sixteen_points_and_protein_counts_scale() {
        assert_eq!(Group::FigS1.conditions().len(), 16);
        assert_eq!(scaled_proteins(50, 1447), 50);
        assert_eq!(scaled_proteins(100, 1447), 100);
        assert_eq!(scaled_proteins(50, 82), 3);
        assert_eq!(scaled_proteins(0, 82), 0);
    }
}
