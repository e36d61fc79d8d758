//! Tests of `minicell reproduce`: every group end to end on the 82-vertex
//! dipyramid (`--nshell 4`) with tiny budgets (verdict.json keys, report,
//! plots, honesty when the phenotype did not form), the shear stage starting
//! bit for bit from the saved phenotype, shipped phenotypes
//! (`--from-phenotypes`), re-running, bad input, and the phenotype
//! criteria on synthetic cluster data and on hand-built configurations
//! measured by the real run loop.

use std::fs;
use std::path::{Path, PathBuf};

use minicell::{builder, Mesh, Vec3};
use minicell_runner::observables::{self, ClusterRow};
use minicell_runner::reproduce::criteria::{
    frame_test, ClusterData, FrameData, Phenotype, RimData, Tracker, PANCAKE_MAX_ASPECT, POLAR_MIN_PERSISTENCE,
    RIM_MAX_GAP_DEG, RIM_MIN_FRACTION, STATIONARY_MAX_REL_CHANGE,
};
use minicell_runner::reproduce::phenotype;
use minicell_runner::{analyze, vtu};
use serde_json::Value;

mod common;
use common::{bin, ok, run, s};

/// Tiny budgets: phenotype 40..=200 sweeps (2 blocks of 5 frames), shear
/// runs of 120 sweeps (7 frames), two seeds.
const TINY: &[&str] = &[
    "--nshell",
    "4",
    "--seeds",
    "2",
    "--jobs",
    "2",
    "--frame-sweeps",
    "20",
    "--phenotype-min-sweeps",
    "40",
    "--phenotype-max-sweeps",
    "200",
    "--sweeps",
    "120",
    "-q",
];

fn reproduce(group: &str, dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["reproduce", group, "-o", s(dir)];
    args.extend_from_slice(TINY);
    args.extend_from_slice(extra);
    ok(&args)
}

/// `reproduce polar --stage phenotype` into `dir`: one seed, frames of 20
/// sweeps, a phenotype budget of 100..=12000 sweeps, then `extra` and `-q`.
fn polar_phenotype_stage<'a>(dir: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    phenotype_stage("polar", dir, extra)
}

/// [`polar_phenotype_stage`] of any group.
fn phenotype_stage<'a>(group: &'a str, dir: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "reproduce",
        group,
        "-o",
        s(dir),
        "--stage",
        "phenotype",
        "--nshell",
        "4",
        "--seeds",
        "1",
        "--frame-sweeps",
        "20",
        "--phenotype-min-sweeps",
        "100",
        "--phenotype-max-sweeps",
        "12000",
    ];
    args.extend_from_slice(extra);
    args.push("-q");
    args
}

fn json(p: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

fn positions(p: &Path) -> Vec<[u64; 3]> {
    vtu::read(p)
        .unwrap()
        .points
        .iter()
        .map(|q| [q.x.to_bits(), q.y.to_bits(), q.z.to_bits()])
        .collect()
}

/// Checks verdict.json, report.md and the plots of a finished reproduction.
fn check_outputs(dir: &Path, group: &str, ids: &[&str], conditions: usize, plots: &[&str]) -> Value {
    let v = json(&dir.join("verdict.json"));
    for key in [
        "group",
        "title",
        "minicell_version",
        "git_hash",
        "command",
        "plan",
        "conditions",
        "seeds_analysed",
        "thresholds",
        "phenotypes",
        "runs",
        "criteria",
        "summary",
        "timing",
    ] {
        assert!(v.get(key).is_some(), "verdict.json lacks {key}");
    }
    assert_eq!(v["group"], group);
    assert!(v["thresholds"]["phenotype"]["STREAK_FRAMES"].is_u64());
    assert!(v["thresholds"]["analysis"]["PHI_FACING"].is_f64());
    assert_eq!(v["conditions"].as_array().unwrap().len(), conditions);
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2 * conditions);
    for r in runs {
        assert_eq!(r["status"], "finished", "{r}");
        assert_eq!(r["frames"], 7, "{r}");
    }
    let crit = v["criteria"].as_array().unwrap();
    let got: Vec<&str> = crit.iter().map(|c| c["id"].as_str().unwrap()).collect();
    assert_eq!(got, ids);
    for c in crit {
        for key in ["paper", "rule"] {
            assert!(!c[key].as_str().unwrap().is_empty(), "{c}");
        }
        let measured = c["measured"].as_array().unwrap();
        assert!(!measured.is_empty());
        for m in measured {
            for key in ["n", "mean", "std", "min", "max", "values"] {
                assert!(m["stat"].get(key).is_some(), "{m}");
            }
            assert_eq!(m["stat"]["values"].as_array().unwrap().len(), 2);
        }
        assert_eq!(c["per_seed"].as_array().unwrap().len(), 2);
        let r = &c["reproduced"];
        assert!(r.is_boolean() || r == "inconclusive" || r.is_null(), "{c}");
        assert_eq!(r.is_null(), c["informational"] == true);
    }
    let sum = &v["summary"];
    let total: u64 = ["reproduced", "not_reproduced", "inconclusive", "informational"]
        .iter()
        .map(|k| sum[k].as_u64().unwrap())
        .sum();
    assert_eq!(total as usize, crit.len());
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.starts_with(&format!("<!-- BEGIN minicell reproduce {group}")));
    assert!(report
        .trim_end()
        .ends_with(&format!("<!-- END minicell reproduce {group} -->")));
    for id in ids {
        assert!(report.contains(&format!("`{id}`")), "report lacks {id}");
    }
    assert!(
        report.contains(&format!("minicell reproduce {group} -o")),
        "no command in the report"
    );
    for p in plots {
        let bytes = fs::read(dir.join("plots").join(p)).unwrap_or_else(|e| panic!("{p}: {e}"));
        assert_eq!(&bytes[..4], b"\x89PNG", "{p}");
        assert!(
            report.contains(&format!("reproduction/{group}/{p}")),
            "report lacks {p}"
        );
    }
    v
}

/// Phenotype groups: the phenotypes did not form in 200 sweeps, so nothing
/// may be claimed reproduced; the JSON records the budget and the exchange
/// move (off by default).
fn check_unformed(dir: &Path, v: &Value) {
    let ph = v["phenotypes"].as_array().unwrap();
    assert_eq!(ph.len(), 2);
    for p in ph {
        assert_eq!(p["formed"], false);
        assert_eq!(p["sweeps"], 200);
        assert_eq!(p["exchange_used"], false);
        assert_eq!(p["exchange_rate"], 0.0);
    }
    for c in v["criteria"].as_array().unwrap() {
        if c["informational"] == false {
            assert_eq!(c["reproduced"], "inconclusive", "{c}");
            assert!(c["note"].as_str().unwrap().contains("did not form"), "{c}");
        }
    }
    for k in 0..2 {
        let rec = json(&dir.join(format!("phenotypes/seed-{k}.json")));
        for key in [
            "scene",
            "seed",
            "sweeps",
            "formed",
            "evaluation",
            "thresholds",
            "criterion",
        ] {
            assert!(rec.get(key).is_some(), "seed-{k}.json lacks {key}");
        }
        assert!(rec["scene"]
            .as_str()
            .unwrap()
            .contains("protein_exchanges_per_vertex = 0.0"));
        // the default start seeds the phenotype's aggregate (random for the weakly spread one)
        let scene = rec["scene"].as_str().unwrap();
        match v["group"].as_str().unwrap() {
            "polar" => assert!(scene.contains("placement = \"patches\"\npatches = 1\n"), "{scene}"),
            "two-arc" => assert!(scene.contains("placement = \"patches\"\npatches = 2\n"), "{scene}"),
            // the seeded pancake starts from a spread vesicle with its proteins on the contact line
            "pancake" => {
                assert!(scene.contains(&format!("input = \"seed-{k}-start.vtu\"")), "{scene}");
                assert!(
                    rec["prespread"]["scene"].as_str().unwrap().contains("count = 0"),
                    "{rec}"
                );
                let start = mesh_of(&dir.join(format!("phenotypes/seed-{k}-start.vtu")));
                assert_eq!(start.n_proteins(), 6, "N_c = 100 scaled to 82 vertices");
                let rim = fs::read_to_string(dir.join(format!("phenotypes/seed-{k}-rim.csv"))).unwrap();
                // a measure at the end of each block of 5 frames of 20 sweeps
                let sweeps: Vec<&str> = rim.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
                assert_eq!(sweeps, ["100", "200"], "{rim}");
            }
            _ => assert!(!scene.contains("placement"), "{scene}"),
        }
    }
    // the shear stage always runs the paper's move set
    for e in fs::read_dir(dir.join("shear/points")).unwrap() {
        let text = fs::read_to_string(e.unwrap().path()).unwrap();
        assert!(text.contains("protein_exchanges_per_vertex = 0.0"), "{text}");
    }
}

/// Every condition's frame 0 has the positions of the saved phenotype, bit for bit.
fn check_bit_identical_start(dir: &Path, conditions: &[&str]) {
    for k in 0..2 {
        let ph = positions(&dir.join(format!("phenotypes/seed-{k}.vtu")));
        for c in conditions {
            let f0 = dir.join(format!("shear/runs/{c}_seed-{k}/snapshots/frame_000000.vtu"));
            assert!(
                positions(&f0) == ph,
                "{} does not start from the phenotype",
                f0.display()
            );
        }
    }
}

fn mesh_of(p: &Path) -> Mesh {
    vtu::to_mesh(p, &vtu::read(p).unwrap()).unwrap()
}

#[test]
fn polar_end_to_end() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("polar");
    let out = reproduce("polar", &dir, &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("verdict.json") && stdout.contains("report.md"),
        "{stdout}"
    );
    let v = check_outputs(
        &dir,
        "polar",
        &[
            "polar.none.persistent_migration",
            "polar.along.u_turn",
            "polar.perpendicular.turns_to_face_flow",
            "polar.against.stays_upstream",
            "polar.against.slower",
            "polar.perpendicular.adhesion",
            "polar.adhesion_settled",
            "polar.perpendicular.bending",
            "polar.along.c_avg_drop",
            "polar.along.c_avg_recovery",
        ],
        4,
        &[
            "phenotype.png",
            "phi.png",
            "trajectories.png",
            "adhesion.png",
            "c_avg_pro.png",
        ],
    );
    check_unformed(&dir, &v);
    check_bit_identical_start(&dir, &["none", "along", "against", "perpendicular"]);
    // oriented: polarity along +x
    for k in 0..2 {
        let p = phenotype::polarity(&mesh_of(&dir.join(format!("phenotypes/seed-{k}.vtu"))));
        assert!(p.x > 0.0 && p.y.abs() < 1e-9 * p.x, "seed {k}: {p:?}");
    }
    // the flows resolved against that polarity: along +x, against −x, perpendicular +y
    for (c, fx, fy) in [("along", 1.0, 0.0), ("against", -1.0, 0.0), ("perpendicular", 0.0, 1.0)] {
        let rows = analyze::read_observables(&dir.join(format!("shear/runs/{c}_seed-0/observables.csv"))).unwrap();
        assert!(
            (rows[0].flow_x - fx).abs() < 1e-9 && (rows[0].flow_y - fy).abs() < 1e-9,
            "{c}"
        );
    }

    // the same command again: everything is kept, the verdict is the same
    let before = v["criteria"].clone();
    reproduce("polar", &dir, &[]);
    assert_eq!(json(&dir.join("verdict.json"))["criteria"], before);
    // other options are refused, naming the run …
    let mut args = vec!["reproduce", "polar", "-o", s(&dir)];
    args.extend_from_slice(TINY);
    let longer: Vec<&str> = args.iter().map(|&a| if a == "120" { "140" } else { a }).collect();
    let o = run(&longer);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("other options") && err.contains("--force"), "{err}");
    // … unless --force, which replaces the shear runs and keeps the phenotypes
    let vtu0 = fs::read(dir.join("phenotypes/seed-0.vtu")).unwrap();
    let mut forced = longer.clone();
    forced.extend(["--stage", "shear", "--force"]);
    ok(&forced);
    assert_eq!(fs::read(dir.join("phenotypes/seed-0.vtu")).unwrap(), vtu0);
    assert_eq!(json(&dir.join("verdict.json"))["runs"][0]["frames"], 8);
}

#[test]
fn two_arc_end_to_end() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("two-arc");
    reproduce("two-arc", &dir, &[]);
    let v = check_outputs(
        &dir,
        "two-arc",
        &[
            "two-arc.drift_with_flow",
            "two-arc.none.non_motile",
            "two-arc.along.theta_ax_to_90",
            "two-arc.perpendicular.theta_ax_stays_90",
            "two-arc.along.faster_initially",
            "two-arc.along.arc_radii",
            "two-arc.along.arc_efficiency",
            "two-arc.along.shear_polarization",
        ],
        3,
        &[
            "phenotype.png",
            "phi.png",
            "trajectories.png",
            "adhesion.png",
            "theta_ax.png",
        ],
    );
    check_unformed(&dir, &v);
    check_bit_identical_start(&dir, &["none", "along", "perpendicular"]);
    // oriented: body axis along x
    for k in 0..2 {
        let m = mesh_of(&dir.join(format!("phenotypes/seed-{k}.vtu")));
        let a = observables::body_axis(m.positions()).axis;
        assert!(a[1].abs() < 1e-9, "seed {k}: {a:?}");
    }
}

#[test]
fn weakly_spread_and_pancake_end_to_end() {
    let t = tempfile::tempdir().unwrap();
    for (g, ids) in [
        (
            "weakly-spread",
            &[
                "weakly-spread.none.no_drift",
                "weakly-spread.drift_with_flow",
                "weakly-spread.adhesion_with_shear",
                "weakly-spread.adhesion_settled",
            ][..],
        ),
        (
            "pancake",
            &[
                "pancake.none.no_drift",
                "pancake.drift_with_flow",
                "pancake.adhesion_with_shear",
                "pancake.adhesion_settled",
                "pancake.no_polarization",
            ][..],
        ),
    ] {
        let dir = t.path().join(g);
        reproduce(
            g,
            &dir,
            if g == "pancake" {
                &["--prespread-sweeps", "60"]
            } else {
                &[]
            },
        );
        let v = check_outputs(
            &dir,
            g,
            ids,
            3,
            &["phenotype.png", "phi.png", "trajectories.png", "adhesion.png"],
        );
        check_unformed(&dir, &v);
        check_bit_identical_start(&dir, &["none", "x", "y"]);
    }
    // the pancake's W_ad comparison has no paper statement: informational
    let v = json(&t.path().join("pancake/verdict.json"));
    assert_eq!(v["criteria"][2]["informational"], true);
    assert!(v["criteria"][2]["reproduced"].is_null());
}

#[test]
fn fig_s1_end_to_end() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("fig-s1");
    reproduce("fig-s1", &dir, &[]);
    let v = check_outputs(
        &dir,
        "fig-s1",
        &[
            "fig-s1.row_a.area_falls_with_a",
            "fig-s1.row_b.area_falls_with_a",
            "fig-s1.row_c.area_falls_with_a",
            "fig-s1.row_d.area_falls_with_a",
            "fig-s1.area_trend",
            "fig-s1.area_settled",
            "fig-s1.density_spreads_more",
            "fig-s1.active_spreads_more",
            "fig-s1.passive_mitigate_lifting",
            "fig-s1.row_a.lifts",
        ],
        16,
        &["adhered_area_vs_a.png", "adhered_area_time.png"],
    );
    assert!(v["phenotypes"].as_array().unwrap().is_empty());
    assert!(!dir.join("phenotypes").exists());
    // from the dipyramid, CoM x–y fixed, shear along +x; the rows share a seed per replica
    let scene = fs::read_to_string(dir.join("shear/points/row-c_a0.012_seed-1.toml")).unwrap();
    for want in [
        "nshell = 4",
        "fix_com_xy = true",
        "active_force = 0.5",
        "shear_rate = 0.012",
        "adhesion_strength = 0.5",
    ] {
        assert!(scene.contains(want), "{want}: {scene}");
    }
    let b = fs::read_to_string(dir.join("shear/points/row-b_a0_seed-1.toml")).unwrap();
    let seed = |t: &str| t.lines().find(|l| l.starts_with("seed =")).unwrap().to_string();
    assert_eq!(seed(&scene), seed(&b));
    assert!(!b.contains("shear_rate"));
    // with too short runs the numbers are real but the note says so
    let c = &v["criteria"][0];
    assert!(
        c["note"].as_str().unwrap().contains("shorter than the full protocol"),
        "{c}"
    );
    let rows = analyze::read_observables(&dir.join("shear/runs/row-d_a0.01_seed-0/observables.csv")).unwrap();
    assert!(rows.iter().all(|r| r.com_x.abs() < 1e-9 && r.com_y.abs() < 1e-9));
    // fig-s1 has no phenotype stage
    let o = run(&[
        "reproduce",
        "fig-s1",
        "--stage",
        "phenotype",
        "-o",
        s(&t.path().join("x")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no phenotype stage"));
}

/// Copies seeds 0 .. `n` of the phenotypes in `dir` to `ship`, as a user
/// ships them (seed-K.vtu and seed-K.json).
fn ship_seeds(dir: &Path, ship: &Path, n: usize) {
    fs::create_dir_all(ship).unwrap();
    for k in 0..n {
        for ext in ["vtu", "json"] {
            let f = format!("seed-{k}.{ext}");
            fs::copy(dir.join("phenotypes").join(&f), ship.join(&f)).unwrap();
        }
    }
}

#[test]
fn shipped_phenotypes_start_the_shear_stage() {
    let t = tempfile::tempdir().unwrap();
    let a = t.path().join("a");
    reproduce("weakly-spread", &a, &["--stage", "phenotype"]);
    assert!(a.join("plots/phenotype.png").is_file());
    assert!(!a.join("shear").exists() && !a.join("verdict.json").exists());
    // ship as data/phenotypes/<group>/seed-K.{vtu,json}
    let ship = t.path().join("data/phenotypes/weakly-spread");
    ship_seeds(&a, &ship, 2);
    let b = t.path().join("b");
    let data = t.path().join("data/phenotypes");
    // Without TINY's phenotype budget: this call forms none, and its report
    // must state the budget the shipped records were made with, not the
    // defaults of its own options.
    let mut args = vec!["reproduce", "weakly-spread", "-o", s(&b)];
    let mut tiny = TINY.iter();
    while let Some(&a) = tiny.next() {
        if a.starts_with("--phenotype-") {
            tiny.next();
        } else {
            args.push(a);
        }
    }
    args.extend(["--stage", "shear", "--from-phenotypes", s(&data)]);
    ok(&args);
    let report = fs::read_to_string(b.join("report.md")).unwrap();
    assert!(report.contains("no shear, 40 to 200 sweeps,"), "{report}");
    for k in 0..2 {
        let f = format!("phenotypes/seed-{k}.vtu");
        assert_eq!(fs::read(a.join(&f)).unwrap(), fs::read(b.join(&f)).unwrap());
    }
    check_bit_identical_start(&b, &["none", "x", "y"]);
    assert!(b.join("verdict.json").is_file());
    // more seeds than shipped: the missing file is named
    let c = t.path().join("c");
    let args: Vec<&str> = ["reproduce", "weakly-spread", "-o", s(&c), "--from-phenotypes", s(&ship)]
        .into_iter()
        .chain(TINY.iter().map(|&a| if a == "2" { "3" } else { a }))
        .collect();
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("seed-2.json"), "{err}");
    // a phenotype of another group is refused
    let o = run(&[
        "reproduce",
        "pancake",
        "-o",
        s(&t.path().join("d")),
        "--from-phenotypes",
        s(&ship),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a phenotype of `weakly-spread`, not `pancake`"));
}

#[test]
fn a_shipped_set_is_extended_by_the_seeds_it_lacks() {
    let t = tempfile::tempdir().unwrap();
    let stage = |dir: &Path, seeds: &'static str, extra: &[&str]| {
        let mut args = vec!["reproduce", "weakly-spread", "-o", s(dir)];
        args.extend(TINY.iter().map(|&a| if a == "2" { seeds } else { a }));
        args.extend(["--stage", "phenotype"]);
        args.extend_from_slice(extra);
        run(&args)
    };
    // three seeds formed in one call: the reference
    let all = t.path().join("all");
    assert!(stage(&all, "3", &[]).status.success());
    // two of them shipped, then the set extended to three
    let ship = t.path().join("ship");
    ship_seeds(&all, &ship, 2);
    let more = t.path().join("more");
    let o = stage(&more, "3", &["--from-phenotypes", s(&ship)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 0..3 {
        // the shipped seeds copied, not formed again (no run directory)
        assert_eq!(k < 2, !more.join(format!("phenotypes/seed-{k}")).exists(), "seed {k}");
        let f = format!("phenotypes/seed-{k}.vtu");
        assert_eq!(fs::read(all.join(&f)).unwrap(), fs::read(more.join(&f)).unwrap(), "{f}");
    }
    // a shipped set made with other options is refused, naming the record
    let other = t.path().join("other");
    let mut args = vec!["reproduce", "weakly-spread", "-o", s(&other)];
    args.extend(TINY.iter().map(|&a| if a == "200" { "400" } else { a }));
    args.extend(["--stage", "phenotype", "--from-phenotypes", s(&ship)]);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("seed-0.json: made with other options"), "{err}");
    // only a seed with neither file is formed: a lone record is an error
    fs::remove_file(ship.join("seed-1.vtu")).unwrap();
    let o = stage(&t.path().join("lone"), "3", &["--from-phenotypes", s(&ship)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("seed-1.vtu"));
}

#[cfg(unix)]
/// Interrupts `args` (SIGINT) once its phenotype run has written 40
/// frames, runs it again to the end, and checks that `files` then equal
/// those of an uninterrupted run of the same command.
fn interrupted_phenotype_stage_equals_uninterrupted(args: fn(&Path) -> Vec<&str>, files: &[&str]) {
    let t = tempfile::tempdir().unwrap();
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let child = bin()
        .args(args(&a))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while fs::read_to_string(a.join("phenotypes/seed-0/observables.csv"))
        .unwrap_or_default()
        .lines()
        .count()
        < 40
    {
        assert!(
            std::time::Instant::now() < deadline,
            "the phenotype run did not get going"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let st = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!a.join("phenotypes/seed-0.vtu").exists());
    // the same command continues; the result equals an uninterrupted stage
    ok(&args(&a));
    ok(&args(&b));
    let strip = |p: &Path| {
        let mut v = json(p);
        v.as_object_mut().unwrap().remove("wall_time_s");
        v
    };
    assert_eq!(
        strip(&a.join("phenotypes/seed-0.json")),
        strip(&b.join("phenotypes/seed-0.json"))
    );
    for f in files {
        assert_eq!(fs::read(a.join(f)).unwrap(), fs::read(b.join(f)).unwrap(), "{f}");
    }
}

#[test]
fn an_interrupted_phenotype_stage_continues_bit_for_bit() {
    // random proteins: the seeded patch forms the crescent within a fraction
    // of a second, before the interrupt could land
    interrupted_phenotype_stage_equals_uninterrupted(
        |dir| polar_phenotype_stage(dir, &["--placement", "random"]),
        &["phenotypes/seed-0.vtu", "phenotypes/seed-0/observables.csv"],
    );
}

#[test]
fn an_interrupted_pancake_phenotype_stage_continues_bit_for_bit() {
    // the seeded pancake: a spreading run, the start mesh, then the
    // phenotype run whose frames wait for the rim measure of their block
    interrupted_phenotype_stage_equals_uninterrupted(
        |dir| phenotype_stage("pancake", dir, &["--prespread-sweeps", "100"]),
        &[
            "phenotypes/seed-0.vtu",
            "phenotypes/seed-0-start.vtu",
            "phenotypes/seed-0-rim.csv",
            "phenotypes/seed-0/observables.csv",
        ],
    );
}

#[test]
fn pancake_frames_wait_for_the_rim_measure_of_their_block() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("p");
    // 12000 sweeps: frame 0 and 600 frames of 20 sweeps, in blocks of 5
    ok(&phenotype_stage("pancake", &d, &["--prespread-sweeps", "100"]));
    let plan = minicell_runner::reproduce::plan(&minicell_runner::reproduce::Options {
        group: "pancake".into(),
        dir: Some(d.clone()),
        seeds: 1,
        nshell: 4,
        frame_sweeps: 20,
        phenotype_min_sweeps: Some(100),
        phenotype_max_sweeps: Some(12000),
        prespread_sweeps: Some(100),
        ..Default::default()
    })
    .unwrap();
    let full = phenotype::series(&plan, 0).unwrap();
    assert_eq!(full.time_tau.len(), 601);
    assert!(full.metrics.iter().all(|m| m.rim_fraction.is_some()));
    // with the measures up to sweep 400 only, the frames after it wait
    let rim = d.join("phenotypes/seed-0-rim.csv");
    let text = fs::read_to_string(&rim).unwrap();
    let kept: Vec<&str> = text.lines().take(5).collect();
    assert!(kept[4].starts_with("400,"), "{text}");
    fs::write(&rim, kept.join("\n") + "\n").unwrap();
    let part = phenotype::series(&plan, 0).unwrap();
    assert_eq!(part.time_tau.len(), 21, "frames 0 ..= 20 (sweeps 0 ..= 400)");
    assert_eq!(part.metrics[..], full.metrics[..21]);
}

#[test]
fn bad_input_names_the_problem() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("x");
    let cases: &[(&[&str], &str)] = &[
        (
            &["reproduce", "polr"],
            "unknown scene group `polr` (allowed: polar, two-arc, weakly-spread, pancake, fig-s1)",
        ),
        (
            &["reproduce", "polar", "--seeds", "0"],
            "--seeds = 0 is out of range (allowed: ≥ 1)",
        ),
        (
            &["reproduce", "polar", "--stage", "both"],
            "--stage both is not a stage",
        ),
        (
            &[
                "reproduce",
                "polar",
                "--phenotype-min-sweeps",
                "10",
                "--phenotype-max-sweeps",
                "5",
            ],
            "--phenotype-min-sweeps = 10 exceeds --phenotype-max-sweeps = 5",
        ),
        (&["reproduce", "polar", "--sweeps", "0"], "--sweeps = 0 is out of range"),
        (
            &["reproduce", "polar", "--exchange=-1"],
            "--exchange = -1 is out of range",
        ),
        (
            &["reproduce", "polar", "--exchange", "nan"],
            "--exchange = NaN is out of range",
        ),
        (&["reproduce", "polar", "--nshell", "1"], "--nshell = 1 is out of range"),
    ];
    for (args, want) in cases {
        let mut a = args.to_vec();
        a.extend(["-o", s(&d)]);
        let o = run(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!d.exists(), "{args:?} wrote {}", d.display());
    }
    // the shear stage without phenotypes names the missing file and the way out
    let o = run(&["reproduce", "polar", "--stage", "shear", "-o", s(&d), "--nshell", "4"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("seed-0.json: missing") && err.contains("--from-phenotypes"),
        "{err}"
    );
    // --from-phenotypes without phenotypes
    let o = run(&["reproduce", "polar", "-o", s(&d), "--from-phenotypes", s(t.path())]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no seed-0.json"));
    // a directory of something else is not touched
    let other = t.path().join("other");
    fs::create_dir_all(&other).unwrap();
    fs::write(other.join("notes.txt"), "mine").unwrap();
    let o = run(&["reproduce", "polar", "-o", s(&other), "--nshell", "4"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("was not written by `minicell reproduce`"));
    assert_eq!(fs::read_dir(&other).unwrap().count(), 1);
    // nor one of another group
    let e = t.path().join("e");
    let o = run(&[
        "reproduce",
        "pancake",
        "-o",
        s(&e),
        "--nshell",
        "4",
        "--stage",
        "analyze",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run(&["reproduce", "polar", "-o", s(&e), "--nshell", "4", "--stage", "analyze"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds a reproduction of `pancake`"));
}

// ---------------------------------------------------------------------------
// the phenotype criteria
// ---------------------------------------------------------------------------

/// (size, force, centroid, radius, rms) of a cluster.
type Cl = (usize, [f64; 2], [f64; 2], f64, f64);

/// A frame with F = 2 whose clusters are given as [`Cl`].
fn frame(fact: [f64; 2], clusters: &[Cl]) -> FrameData {
    FrameData {
        sweep: 0,
        force_per_protein: 2.0,
        fact,
        com: [0.0, 0.0],
        axis: [1.0, 0.0],
        elongation: 1.0,
        w_ad: -100.0,
        rim: None,
        clusters: clusters
            .iter()
            .map(|&(size, force, centroid, r, rms)| ClusterData {
                size,
                force,
                centroid,
                radius: Some(r),
                rms: Some(rms),
            })
            .collect(),
    }
}

fn scattered(n: usize) -> Vec<Cl> {
    (0..n).map(|_| (1, [0.0, 0.0], [0.0, 0.0], 0.0, 0.0)).collect()
}

#[test]
fn polar_criterion_needs_a_dominant_cluster_and_a_large_force() {
    // 40 of 50 proteins in one crescent pushing +x with 0.5 N_c F
    let mut c = vec![(40, [40.0, 0.0], [8.0, 0.0], 9.0, 0.5)];
    c.extend(scattered(10));
    let (ok, m) = frame_test(Phenotype::PolarCrescent, &frame([50.0, 0.0], &c));
    assert!(ok, "{m:?}");
    assert!((m.largest_fraction - 0.8).abs() < 1e-12);
    assert!((m.force_fraction - 0.5).abs() < 1e-12);
    // same clusters, force of random orientations (≈ 0.12 N_c F)
    assert!(!frame_test(Phenotype::PolarCrescent, &frame([12.0, 0.0], &c)).0);
    // large force but no dominant cluster
    assert!(!frame_test(Phenotype::PolarCrescent, &frame([50.0, 0.0], &scattered(50))).0);
    // neither pancake (centroid far off the CoM) nor two-arc (one arc)
    assert!(!frame_test(Phenotype::Pancake, &frame([50.0, 0.0], &c)).0);
    assert!(!frame_test(Phenotype::TwoArc, &frame([50.0, 0.0], &c)).0);
}

#[test]
fn two_arc_criterion_needs_opposite_outward_arcs_and_small_net_force() {
    // arcs of 20 at x = ±8, pulling with (f1, f2) along x
    let arcs = |f1: f64, f2: f64, x2: f64, fact: f64, elongation: f64| {
        let mut c = vec![
            (20, [f1, 0.0], [8.0, 0.0], 7.0, 0.5),
            (20, [f2, 0.0], [x2, 0.0], 7.0, 0.5),
        ];
        c.extend(scattered(10));
        let mut f = frame([fact, 0.0], &c);
        f.elongation = elongation;
        f
    };
    let (ok, m) = frame_test(Phenotype::TwoArc, &arcs(20.0, -20.0, -8.0, 2.0, 1.6));
    assert!(ok, "{m:?}");
    assert!((m.arc_axial_force.unwrap() - 0.5).abs() < 1e-12);
    // one arc pulls inward
    assert!(!frame_test(Phenotype::TwoArc, &arcs(20.0, 20.0, -8.0, 2.0, 1.6)).0);
    // both arcs at one end (a split front)
    assert!(!frame_test(Phenotype::TwoArc, &arcs(20.0, 20.0, 6.0, 40.0, 1.6)).0);
    // a round body
    assert!(!frame_test(Phenotype::TwoArc, &arcs(20.0, -20.0, -8.0, 2.0, 1.05)).0);
    // a large net force
    assert!(!frame_test(Phenotype::TwoArc, &arcs(20.0, -20.0, -8.0, 60.0, 1.6)).0);
}

#[test]
fn pancake_criterion_needs_a_flat_vesicle_with_proteins_along_its_rim() {
    let rim = |rim_fraction: f64, max_gap_deg: f64, height: f64| RimData {
        sweep: 0,
        rim_fraction,
        max_gap_deg,
        radius: 17.0,
        height,
    };
    let pancake = |r: Option<RimData>, force: f64| {
        let mut f = frame([force, 0.0], &scattered(100));
        f.rim = r;
        f
    };
    // the rim of a pancake of radius 17 and height 10 lined by the proteins
    let (ok, m) = frame_test(Phenotype::Pancake, &pancake(Some(rim(0.95, 12.0, 10.0)), 1.0));
    assert!(ok, "{m:?}");
    assert_eq!(m.aspect, Some(10.0 / 34.0));
    // each threshold on its own
    let h = 2.0 * 17.0 * PANCAKE_MAX_ASPECT;
    assert!(frame_test(Phenotype::Pancake, &pancake(Some(rim(0.95, 12.0, h)), 1.0)).0);
    assert!(!frame_test(Phenotype::Pancake, &pancake(Some(rim(0.95, 12.0, h * 1.01)), 1.0)).0);
    assert!(
        !frame_test(
            Phenotype::Pancake,
            &pancake(Some(rim(RIM_MIN_FRACTION - 0.01, 12.0, 10.0)), 1.0)
        )
        .0
    );
    assert!(
        !frame_test(
            Phenotype::Pancake,
            &pancake(Some(rim(0.95, RIM_MAX_GAP_DEG + 0.1, 10.0)), 1.0)
        )
        .0
    );
    // a lined rim that pulls one way
    assert!(!frame_test(Phenotype::Pancake, &pancake(Some(rim(0.95, 12.0, 10.0)), 100.0)).0);
    // without the rim measure there is no verdict but "not yet"
    assert!(!frame_test(Phenotype::Pancake, &pancake(None, 1.0)).0);
}

#[test]
fn rim_measures_tell_a_pancake_from_a_ring_on_a_round_vesicle() {
    let base = builder::dipyramid(6).unwrap();
    let equator: Vec<usize> = (0..base.n_vertices())
        .filter(|&i| base.position(i).z.abs() < 1e-9)
        .collect();
    assert_eq!(equator.len(), 30);
    let on = |i: usize| equator.contains(&i);
    // the dipyramid itself: the equator is its rim, but it is as tall as wide
    let round = RimData::measure(7, base.positions(), on);
    // 30 vertices round the equator (a pentagon: 12° apart on average,
    // wider near the corners' bisectors)
    assert_eq!((round.sweep, round.rim_fraction), (7, 1.0));
    assert!((12.0..15.0).contains(&round.max_gap_deg), "{round:?}");
    assert!(round.aspect() > 0.6, "{round:?}");
    // squashed to 0.3 of its height: a pancake
    let flat: Vec<Vec3> = base
        .positions()
        .iter()
        .map(|p| Vec3::new(p.x, p.y, 0.3 * p.z))
        .collect();
    let pancake = RimData::measure(0, &flat, on);
    assert!(pancake.aspect() <= PANCAKE_MAX_ASPECT, "{pancake:?}");
    assert_eq!(pancake.rim_fraction, 1.0);
    assert!(pancake.max_gap_deg <= RIM_MAX_GAP_DEG, "{pancake:?}");
    // proteins on the +x side of the rim leave a gap of about half a turn
    let half = RimData::measure(0, &flat, |i| on(i) && flat[i].x > 1e-9);
    assert!((150.0..=220.0).contains(&half.max_gap_deg), "{half:?}");
    // proteins on the top face are not on the rim
    let top = RimData::measure(0, &flat, |i| flat[i].z > 0.5);
    assert!(top.rim_fraction < RIM_MIN_FRACTION, "{top:?}");
}

#[test]
fn weakly_spread_criterion_rejects_a_dominant_cluster() {
    assert!(frame_test(Phenotype::WeaklySpread, &frame([3.0, 0.0], &scattered(50))).0);
    for big in [35, 15] {
        let mut c = vec![(big, [0.0, 0.0], [0.0, 0.0], 3.0, 1.0)];
        c.extend(scattered(50 - big));
        assert!(!frame_test(Phenotype::WeaklySpread, &frame([3.0, 0.0], &c)).0, "{big}");
    }
    let mut c = vec![(10, [0.0, 0.0], [0.0, 0.0], 3.0, 1.0)];
    c.extend(scattered(40));
    assert!(frame_test(Phenotype::WeaklySpread, &frame([3.0, 0.0], &c)).0);
    // a persistent mean force fails the window test
    let mut t = Tracker::new(Phenotype::WeaklySpread, 0, 5);
    for _ in 0..5 {
        t.push(frame([40.0, 0.0], &scattered(50)));
    }
    let e = t.evaluate().unwrap();
    assert_eq!(e.streak, 5);
    assert!(!e.window_ok && !e.formed, "{e:?}");
}

fn polar_frames(n: usize, turn_per_frame: f64) -> Vec<FrameData> {
    let mut c = vec![(40, [40.0, 0.0], [8.0, 0.0], 9.0, 0.5)];
    c.extend(scattered(10));
    (0..n)
        .map(|k| {
            let a = k as f64 * turn_per_frame;
            let mut f = frame([50.0 * a.cos(), 50.0 * a.sin()], &c);
            f.sweep = 2000 * k as u64;
            f
        })
        .collect()
}

#[test]
fn tracker_needs_the_streak_the_minimum_sweeps_and_a_persistent_direction() {
    let mut t = Tracker::new(Phenotype::PolarCrescent, 10_000, 5);
    for (k, f) in polar_frames(12, 0.01).into_iter().enumerate() {
        t.push(f);
        let e = t.evaluate().unwrap();
        // frames 0..=4 make the first streak of 5; the sweep reaches 10 000 at frame 5
        assert_eq!(e.formed, k >= 5, "frame {k}: {e:?}");
    }
    // a polarity rotating by 0.5 rad per frame passes every frame but is not persistent
    let mut t = Tracker::new(Phenotype::PolarCrescent, 0, 5);
    for f in polar_frames(12, 0.5) {
        t.push(f);
    }
    let e = t.evaluate().unwrap();
    assert_eq!(e.streak, 12);
    assert!(e.window.persistence.unwrap() < POLAR_MIN_PERSISTENCE);
    assert!(!e.formed);
    // a broken streak starts again
    let mut t = Tracker::new(Phenotype::PolarCrescent, 0, 3);
    let good = polar_frames(1, 0.0).remove(0);
    let bad = frame([50.0, 0.0], &scattered(50));
    for f in [good.clone(), good.clone(), bad, good.clone(), good] {
        t.push(f);
    }
    assert_eq!(t.evaluate().unwrap().streak, 2);
    assert!(!t.evaluate().unwrap().formed);
}

#[test]
fn tracker_waits_for_stationary_adhesion() {
    let mut t = Tracker::new(Phenotype::WeaklySpread, 0, 10);
    for k in 0..10 {
        let mut f = frame([0.0, 0.0], &scattered(50));
        f.w_ad = -100.0 - 10.0 * k as f64; // still spreading
        t.push(f);
    }
    let e = t.evaluate().unwrap();
    assert!(e.window.w_ad_rel_change.unwrap() > STATIONARY_MAX_REL_CHANGE);
    assert!(!e.formed);
}

/// The dipyramid with proteins on the given vertices.
fn with_proteins(mut m: Mesh, vertices: impl IntoIterator<Item = usize>) -> Mesh {
    for v in vertices {
        m.set_protein(v, Some(1.0));
    }
    m
}

/// The `count` vertices with the largest `key`.
fn top(m: &Mesh, count: usize, key: impl Fn(Vec3) -> f64) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..m.n_vertices()).collect();
    idx.sort_by(|&a, &b| key(m.position(b)).total_cmp(&key(m.position(a))));
    idx.truncate(count);
    idx
}

/// Measures frame 0 of `mesh` with the real run loop (F = 2) and returns
/// the criterion's input.
fn measured(dir: &Path, name: &str, mesh: &Mesh) -> FrameData {
    let vtu_path = dir.join(format!("{name}.vtu"));
    fs::write(&vtu_path, phenotype::phenotype_vtu(mesh, 0, 0)).unwrap();
    let scene = dir.join(format!("{name}.toml"));
    fs::write(
        &scene,
        format!(
            "seed = 1\n[mesh]\ninput = \"{name}.vtu\"\n[physics]\nbending_rigidity = 20.0\nbinding_energy = 1.0\nactive_force = 2.0\nadhesion_strength = 0.5\n[run]\nsweeps = 1\nframe_sweeps = 1\n"
        ),
    )
    .unwrap();
    let out: PathBuf = dir.join(name);
    ok(&["run", s(&scene), "-o", s(&out), "-q"]);
    let obs = analyze::read_observables(&out.join("observables.csv")).unwrap();
    let mut r = csv::Reader::from_path(out.join("clusters.csv")).unwrap();
    let cl: Vec<ClusterRow> = r
        .deserialize()
        .map(|x| x.unwrap())
        .filter(|c: &ClusterRow| c.frame == 0)
        .collect();
    FrameData::from_rows(&obs[0], &cl, 2.0)
}

#[test]
fn criteria_recognise_hand_built_configurations() {
    let t = tempfile::tempdir().unwrap();
    let n = 6;
    let base = builder::dipyramid(n).unwrap();
    // a ring: the 30 vertices of the equator, with the rim measured on the
    // vesicle squashed to 0.3 of its height (the clusters and forces come
    // from the run loop on the unsquashed mesh, whose bonds are valid)
    let ring: Vec<usize> = (0..base.n_vertices())
        .filter(|&i| base.position(i).z.abs() < 1e-9)
        .collect();
    assert_eq!(ring.len(), 30);
    let flat: Vec<Vec3> = base
        .positions()
        .iter()
        .map(|p| Vec3::new(p.x, p.y, 0.3 * p.z))
        .collect();
    let rim = RimData::measure(0, &flat, |i| ring.contains(&i));
    let mut ring = measured(t.path(), "ring", &with_proteins(base.clone(), ring));
    ring.rim = Some(rim);
    // a compact cap on the +x side
    let cap = top(&base, 14, |p| p.x);
    let cap = measured(t.path(), "cap", &with_proteins(base.clone(), cap));
    // an elongated body with a cap at each end of its long axis
    let mut long = base.clone();
    let stretched: Vec<Vec3> = long
        .positions()
        .iter()
        .map(|p| Vec3::new(1.4 * p.x, p.y, p.z))
        .collect();
    long.set_positions_unchecked(&stretched);
    let mut ends = top(&long, 10, |p| p.x);
    ends.extend(top(&long, 10, |p| -p.x));
    let arcs = measured(t.path(), "arcs", &with_proteins(long, ends));

    let kinds = [
        Phenotype::PolarCrescent,
        Phenotype::TwoArc,
        Phenotype::Pancake,
        Phenotype::WeaklySpread,
    ];
    // each configuration: its cluster count and the one phenotype it passes
    for (name, f, clusters, kind) in [
        ("ring", &ring, 1, Phenotype::Pancake),
        ("cap", &cap, 1, Phenotype::PolarCrescent),
        ("arcs", &arcs, 2, Phenotype::TwoArc),
    ] {
        assert_eq!(f.clusters.len(), clusters, "{name}: {:?}", f.clusters);
        assert_eq!(
            kinds.map(|k| frame_test(k, f).0),
            kinds.map(|k| k == kind),
            "{name}: {:?}",
            frame_test(kind, f).1
        );
    }
}

#[test]
fn a_seeded_polar_crescent_forms_and_stops_at_a_block_end() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("p");
    ok(&polar_phenotype_stage(&d, &[]));
    let rec = json(&d.join("phenotypes/seed-0.json"));
    assert_eq!(rec["formed"], true, "{rec}");
    let sweeps = rec["sweeps"].as_u64().unwrap();
    assert!(sweeps < 12000, "formed only at the budget's end: {sweeps}");
    // the criterion is decided every CHECK_EVERY_FRAMES = 5 frames of 20 sweeps
    assert_eq!(sweeps % 100, 0, "{sweeps}");
}

/// The phenotypes shipped under `data/phenotypes/` are what their records
/// say: the paper's mesh, the group's protein count, the record's sweep
/// count, and — for the oriented ones — the orientation MODEL.md §2.4 step 3
/// asks for; a polar crescent marked formed has its dominant cluster.
#[test]
fn shipped_phenotypes_match_their_records() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/phenotypes");
    let mut seen = 0;
    for (group, n_c) in [("polar", 50), ("two-arc", 50), ("weakly-spread", 50), ("pancake", 100)] {
        let dir = root.join(group);
        let Ok(entries) = fs::read_dir(&dir) else { continue };
        let mut vtus: Vec<_> = entries
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "vtu"))
            .collect();
        vtus.sort();
        for file in vtus {
            let rec = json(&file.with_extension("json"));
            assert_eq!(rec["group"], group, "{}", file.display());
            let d = vtu::read(&file).unwrap();
            let mesh = vtu::to_mesh(&file, &d).unwrap();
            assert_eq!(mesh.n_vertices(), 1447, "{}", file.display());
            assert_eq!(mesh.n_proteins(), n_c, "{}", file.display());
            assert!(mesh.check_topology().is_ok());
            let text = fs::read_to_string(&file).unwrap();
            let sweeps = rec["sweeps"].as_u64().unwrap();
            assert!(
                text.contains(&format!("sweep {sweeps} -->")),
                "{}: sweep count",
                file.display()
            );
            let formed = rec["formed"].as_bool().unwrap();
            match group {
                "polar" => {
                    let f = phenotype::polarity(&mesh);
                    let angle = f.y.atan2(f.x).to_degrees();
                    assert!(angle.abs() < 1e-6, "{}: polarity at {angle}°, not +x", file.display());
                    if formed {
                        let c = observables::clusters(&mesh);
                        assert!(c.members[0].len() as f64 >= 0.6 * n_c as f64, "{}", file.display());
                    }
                }
                "two-arc" => {
                    let axis = observables::body_axis(mesh.positions()).axis;
                    assert!(axis[1].abs() < 1e-6, "{}: body axis {axis:?}, not x", file.display());
                }
                "pancake" if formed => {
                    let r = RimData::measure(0, mesh.positions(), |i| mesh.is_protein(i));
                    assert!(
                        r.aspect() <= PANCAKE_MAX_ASPECT
                            && r.rim_fraction >= RIM_MIN_FRACTION
                            && r.max_gap_deg <= RIM_MAX_GAP_DEG,
                        "{}: {r:?}",
                        file.display()
                    );
                }
                _ => {}
            }
            seen += 1;
        }
    }
    assert!(seen > 0, "no shipped phenotype found under {}", root.display());
}
