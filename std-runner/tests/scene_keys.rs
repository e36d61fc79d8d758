//! The scene keys of the terms beyond the paper's model (area, stretching,
//! pressure, volume, plates, shaped substrates, the z-balanced active
//! force): each key builds its term, bad values are refused by key, short
//! runs keep their energy bookkeeping exact and resume bit for bit, and a
//! scene that switches them off runs exactly as one that never names them.

use std::fs;
use std::path::Path;

use minicell_runner::analyze::read_observables;

mod common;
use common::{bad_scene, files_of, ok, s, write};

/// Bending, binding and proteins on the 82-vertex dipyramid; each case adds
/// its own keys.
const BASE: &str = "seed = 5\n[mesh]\nnshell = 4\n[proteins]\ncount = 10\n[run]\nsweeps = 60\nframe_sweeps = 20\n";
const PAPER: &str = "bending_rigidity = 10.0\nbinding_energy = 1.0\n";

/// One case: its `[substrate]` lines, its `[physics]` lines, the built
/// term's name and a piece of its description in `minicell check`.
struct Case {
    substrate: &'static str,
    physics: &'static str,
    term: &'static str,
    detail: &'static str,
}

const CASES: &[Case] = &[
    Case {
        substrate: "",
        physics: "area_stiffness = 0.5\n",
        term: "area_constraint",
        detail: "K_A = 0.5, A0 = ",
    },
    Case {
        substrate: "",
        physics: "area_stiffness = 0.5\ntarget_area = 150.0\n",
        term: "area_constraint",
        detail: "K_A = 0.5, A0 = 150",
    },
    Case {
        substrate: "",
        physics: "stretching_modulus = 4.0\n",
        term: "stretching",
        detail: "K_s = 4, a0 = ",
    },
    Case {
        substrate: "",
        physics: "pressure_difference = 0.05\n",
        term: "pressure",
        detail: "dp = 0.05",
    },
    Case {
        substrate: "",
        physics: "volume_stiffness = 0.1\n",
        term: "volume_constraint",
        detail: "K_V = 0.1, V0 = ",
    },
    Case {
        substrate: "",
        physics: "volume_stiffness = 0.1\nreduced_volume = 0.95\n",
        term: "volume_constraint",
        detail: "K_V = 0.1, V0 = ",
    },
    Case {
        substrate: "",
        physics: "volume_stiffness = 0.1\ntarget_volume = 120.0\n",
        term: "volume_constraint",
        detail: "V0 = 120",
    },
    Case {
        substrate: "",
        physics: "plate_bottom = -2.6\nplate_top = 2.6\n",
        term: "plates",
        detail: "hard plates at z = -2.6 and z = 2.6",
    },
    Case {
        substrate: "",
        physics: "active_force = 2.0\nforce_balance_z = true\n",
        term: "balanced_active_force",
        detail: "F = 2, normal = post-move",
    },
    Case {
        substrate: "shape = \"sphere\"\nradius = 6.0\n",
        physics: "adhesion_strength = 1.0\n",
        term: "substrate",
        detail: "sphere of radius 6 centred at (0, 0, ",
    },
    Case {
        substrate: "shape = \"cylinder-x\"\nradius = 3.0\ncenter = [0.0, 0.5]\n",
        physics: "adhesion_strength = 1.0\n",
        term: "substrate",
        detail: "cylinder of radius 3 along x through y = 0.5",
    },
    Case {
        substrate: "shape = \"cylinder-y\"\nradius = 3.0\n",
        physics: "adhesion_strength = 1.0\n",
        term: "substrate",
        detail: "cylinder of radius 3 along y through x = 0",
    },
    Case {
        substrate: "shape = \"stripes\"\nstripe_period = 2.0\nstripe_width = 1.0\n",
        physics: "adhesion_strength = 1.0\n",
        term: "substrate",
        detail: "adhesive on stripes of width 1 every 2 along x",
    },
];

fn scene_of(c: &Case) -> String {
    format!("{BASE}[substrate]\n{}[physics]\n{PAPER}{}", c.substrate, c.physics)
}

#[test]
fn each_key_builds_its_term_and_a_short_run_keeps_exact_books() {
    let t = tempfile::tempdir().unwrap();
    for (k, c) in CASES.iter().enumerate() {
        let sc = write(t.path(), &format!("case{k}.toml"), &scene_of(c));
        let text = String::from_utf8_lossy(&ok(&["check", s(&sc)]).stdout).into_owned();
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("  built      {} ", c.term)))
            .unwrap_or_else(|| panic!("{}: no built line in\n{text}", c.physics));
        assert!(line.contains(c.detail), "{line}");
        assert_eq!(text.matches("not built").count(), 7, "{text}");
        if c.term == "substrate" {
            assert!(text.contains("its top at z_ad = "), "{text}");
            assert!(text.contains("a hard surface in every stage"), "{text}");
        }

        // every invariant (the global area, volume and normal sums included)
        // checked after every accepted move
        let out = t.path().join(format!("out{k}"));
        ok(&["run", s(&sc), "-o", s(&out), "-q", "--check-invariants"]);
        let rows = read_observables(&out.join("observables.csv")).unwrap();
        assert_eq!(rows.len(), 4);
        for r in &rows {
            let drift = r.energy_drift.unwrap();
            assert!(
                drift.abs() < 1e-9,
                "{}: energy_drift {drift} at sweep {}",
                c.term,
                r.sweep
            );
        }
        let last = rows.last().unwrap();
        let extra = last.w_conservative - (last.w_b + last.w_d + last.w_ad);
        match c.term {
            // an energy beyond the paper's three enters w_conservative
            "area_constraint" | "stretching" | "pressure" | "volume_constraint" => {
                assert!(extra.abs() > 1e-9, "{}: w_conservative leaves it out", c.term)
            }
            _ => assert_eq!(extra, 0.0, "{}", c.term),
        }
        if c.term == "substrate" {
            assert!(
                rows[0].n_adhered.unwrap() > 0,
                "{}: nothing adhered at the start",
                c.detail
            );
            assert_eq!(last.w_ad, -(last.n_adhered.unwrap() as f64), "{}", c.detail);
        }
        if c.term == "balanced_active_force" {
            assert!(last.fact_xy > 0.0 && last.work_sum.unwrap() != 0.0);
        }
        let summary: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        let names = summary["terms_per_stage"][0].as_array().unwrap();
        assert!(names.iter().any(|n| n == c.term), "{}: {names:?}", c.term);
    }
}

/// Every output but the summary (wall times), as bytes.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files_of(dir).into_iter().filter(|(n, _)| n != "summary.json").collect()
}

#[test]
fn runs_with_the_stateful_terms_resume_bit_for_bit() {
    // the area, volume and normal-sum states live in the terms: a resumed run
    // must rebuild them (and the initial-mesh targets) exactly
    let t = tempfile::tempdir().unwrap();
    let text = format!(
        "{BASE}[physics]\n{PAPER}active_force = 1.5\nforce_balance_z = true\narea_stiffness = 0.5\n\
         volume_stiffness = 0.1\nreduced_volume = 0.9\nstretching_modulus = 1.0\n"
    );
    let sc = write(t.path(), "s.toml", &text);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["run", s(&sc), "-o", s(&a), "-q"]);
    ok(&["run", s(&sc), "-o", s(&b), "-q", "--stop-after", "30"]);
    ok(&["resume", s(&b), "-q"]);
    let (fa, fb) = (outputs(&a), outputs(&b));
    assert_eq!(fa.len(), fb.len());
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{name} differs after resume");
    }
}

#[test]
fn switched_off_keys_run_exactly_as_absent_ones() {
    let t = tempfile::tempdir().unwrap();
    let plain = format!("{BASE}[physics]\n{PAPER}active_force = 2.0\nadhesion_strength = 1.0\n");
    let off = format!(
        "{BASE}[substrate]\nshape = \"plane\"\n[physics]\n{PAPER}active_force = 2.0\nadhesion_strength = 1.0\n\
         force_balance_z = false\narea_stiffness = 0.0\ntarget_area = 100.0\nstretching_modulus = 0.0\n\
         pressure_difference = 0.0\nvolume_stiffness = 0.0\nreduced_volume = 0.5\n"
    );
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["run", s(&write(t.path(), "a.toml", &plain)), "-o", s(&a), "-q"]);
    ok(&["run", s(&write(t.path(), "b.toml", &off)), "-o", s(&b), "-q"]);
    // the scene text differs (and with it the run id); the trajectory may not
    let same = |dir: &Path| {
        outputs(dir)
            .into_iter()
            .filter(|(n, _)| n.ends_with(".csv") || n.ends_with(".vtu") || n.ends_with(".pvd"))
            .collect::<Vec<_>>()
    };
    let (fa, fb) = (same(&a), same(&b));
    assert!(fa.len() > 3);
    assert_eq!(fa, fb);
}

#[test]
fn bad_values_are_refused_by_key() {
    bad_scene(
        &format!("{BASE}[physics]\narea_stiffness = -1.0\n"),
        &["physics.area_stiffness = -1 is out of range (allowed: a finite number ≥ 0"],
    );
    bad_scene(
        &format!("{BASE}[physics]\nvolume_stiffness = 1.0\nreduced_volume = 2.0\n"),
        &["physics.reduced_volume = 2 is out of range (allowed: 0 < reduced_volume ≤ 1"],
    );
    bad_scene(
        &format!("{BASE}[physics]\npressure_difference = nan\n"),
        &["physics.pressure_difference = NaN is out of range"],
    );
    bad_scene(
        &format!("{BASE}[substrate]\nshape = \"cone\"\n"),
        &["substrate.shape = \"cone\" is not allowed (allowed: \"plane\" | \"sphere\""],
    );
    bad_scene(
        &format!("{BASE}[substrate]\nshape = \"sphere\"\n"),
        &["substrate.radius is missing"],
    );
    bad_scene(
        &format!("{BASE}[[stage]]\nsweeps = 5\n[[stage]]\nsweeps = 5\n[stage.physics]\nplate_bottom = 0.0\nplate_top = -1.0\n")
            .replace("[run]\nsweeps = 60\n", "[run]\n"),
        &["stage[1].physics.plate_top = -1 is out of range (allowed: a finite height above plate_bottom = 0)"],
    );
    // found only against the mesh: plates that cut it, a sphere it is inside
    bad_scene(
        &format!("{BASE}[physics]\nplate_bottom = -1.0\nplate_top = 5.0\n"),
        &[
            "physics.plate_bottom = -1 is out of range (allowed: ≤ -2.",
            "the lowest vertex of the initial mesh",
        ],
    );
    bad_scene(
        &format!("{BASE}[substrate]\nshape = \"sphere\"\nradius = 2.0\nheight = 0.0\n"),
        &["substrate.height = 0 is out of range (allowed: a substrate that no vertex of the initial mesh is inside"],
    );
}
