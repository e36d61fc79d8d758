//! End-to-end tests of the `minicell` binary: outputs, bit-identical resume,
//! Ctrl-C, analyze/plot/check, and every bad-input case of the runner's error
//! contract (one line naming file, key, value and allowed range).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{bad_scene, bin, ok, run, s, write};

/// A small two-stage scene using every term, a stage-start rotation, a
/// relative shear direction, x–y fixing in stage 0 and frames that do not
/// divide the stage lengths.
const SCENE: &str = r#"
seed = 77
[mesh]
nshell = 4
[proteins]
count = 12
[physics]
bending_rigidity = 20.0
binding_energy = 1.0
active_force = 2.0
adhesion_strength = 1.0
[run]
frame_sweeps = 7
snapshot_every = 2
[[stage]]
name = "equilibrate"
sweeps = 20
fix_com_xy = true
[[stage]]
name = "shear"
sweeps = 15
orient = "polarity"
[stage.physics]
shear_rate = 0.02
shear_direction = "perpendicular"
"#;

fn files_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                // the lock file holds the pid of the last process
                if rel != "summary.json" && rel != ".minicell.lock" {
                    out.push((rel, fs::read(&p).unwrap()));
                }
            }
        }
    }
    out.sort();
    out
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (files_of(a), files_of(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "different file sets");
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{name} differs between the runs");
    }
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn column(rows: &[Vec<String>], name: &str) -> Vec<String> {
    let k = rows[0]
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows[1..].iter().map(|r| r[k].clone()).collect()
}

#[test]
fn run_writes_every_output() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    for f in [
        "series.pvd",
        "observables.csv",
        "clusters.csv",
        "checkpoint",
        "scene.toml",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    assert_eq!(fs::read_to_string(out.join("scene.toml")).unwrap(), SCENE);
    // frames: 0, 7, 14, 20 (stage end), 21, 28, 35 (end)
    let rows = csv_rows(&out.join("observables.csv"));
    assert_eq!(column(&rows, "sweep"), ["0", "7", "14", "20", "21", "28", "35"]);
    assert_eq!(column(&rows, "stage"), ["0", "0", "0", "0", "1", "1", "1"]);
    // x–y fixed in stage 0: re-centred every frame
    for v in &column(&rows, "com_x")[..4] {
        assert!(v.parse::<f64>().unwrap().abs() < 1e-12, "com_x {v}");
    }
    // shear perpendicular to the polarity, which was rotated to +x: flow = +y
    let fy = column(&rows, "flow_y");
    assert_eq!(fy[4].parse::<f64>().unwrap(), 1.0);
    let fsh: Vec<f64> = column(&rows, "fsh_y").iter().map(|v| v.parse().unwrap()).collect();
    assert!(fsh[..4].iter().all(|&x| x == 0.0) && fsh[4] > 0.0);
    // angles in degrees
    let phi: f64 = column(&rows, "phi")[4].parse().unwrap();
    assert!((phi - 90.0).abs() < 35.0, "phi {phi}");
    let th: f64 = column(&rows, "theta_ax")[4].parse().unwrap();
    assert!((0.0..=90.0).contains(&th), "theta_ax {th}");
    // delta sums agree with recomputed totals
    for v in column(&rows, "energy_drift") {
        assert!(v.parse::<f64>().unwrap().abs() < 1e-8, "drift {v}");
    }
    // snapshots every 2nd frame plus the last one, all listed in the PVD
    let pvd = fs::read_to_string(out.join("series.pvd")).unwrap();
    let snaps: Vec<_> = fs::read_dir(out.join("snapshots")).unwrap().collect();
    assert_eq!(snaps.len(), 4, "frames 0, 2, 4 and 6 (also the last): {snaps:?}");
    assert_eq!(pvd.matches("<DataSet").count(), snaps.len());
    let vtu = fs::read_to_string(out.join("snapshots/frame_000002.vtu")).unwrap();
    for name in [
        "protein",
        "spontaneous_curvature",
        "curvature_C",
        "mean_curvature_H",
        "normal",
        "adhered",
        "cluster_id",
    ] {
        assert!(vtu.contains(&format!("Name=\"{name}\"")), "snapshot lacks {name}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["seed"], 77);
    assert_eq!(summary["status"], "finished");
    assert_eq!(summary["sweeps_done"], 35);
    assert!(summary["final_observables"]["w_b"].as_f64().unwrap() > 0.0);
    assert_eq!(summary["terms_per_stage"][1][4], "shear");
}

#[test]
fn resume_is_bit_identical_to_an_uninterrupted_run() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["run", s(&sc), "-o", s(&a), "-q"]);
    // N = 10 (mid-frame, stage 0), then 20, 21, 27 (mid-frame, stage 1), then to the end
    let o = ok(&["run", s(&sc), "-o", s(&b), "-q", "--stop-after", "10"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("stopped after 10 sweeps"));
    // 20: a stage end and a frame; 21: a frame right after the stage-start rotation
    for stop in ["20", "21", "27"] {
        ok(&["resume", s(&b), "-q", "--stop-after", stop]);
    }
    let summary = fs::read_to_string(b.join("summary.json")).unwrap();
    assert!(summary.contains("\"stopped\""));
    ok(&["resume", s(&b), "-q"]);
    assert_same_outputs(&a, &b);
    // resuming a finished run is a no-op
    ok(&["resume", s(&b), "-q"]);
    assert_same_outputs(&a, &b);
}

/// The checkerboard schedule on two threads, stopped and resumed mid-run,
/// writes the frames and snapshots of one uninterrupted thread.
#[test]
fn checkerboard_threads_do_not_change_the_outputs() {
    let t = tempfile::tempdir().unwrap();
    let cb = SCENE.replace("[run]\n", "[moves]\nschedule = \"checkerboard\"\n[run]\n");
    let one = write(t.path(), "one.toml", &cb);
    let two = write(t.path(), "two.toml", &cb.replace("[run]\n", "[run]\nthreads = 2\n"));
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["run", s(&one), "-o", s(&a), "-q"]);
    ok(&["run", s(&two), "-o", s(&b), "-q", "--stop-after", "27"]);
    ok(&["resume", s(&b), "-q"]);
    let outputs = |d: &Path| {
        files_of(d)
            .into_iter()
            .filter(|(name, _)| name.ends_with(".csv") || name.ends_with(".vtu"))
            .collect::<Vec<_>>()
    };
    let (fa, fb) = (outputs(&a), outputs(&b));
    assert!(fa.len() >= 4, "{:?}", fa.iter().map(|f| &f.0).collect::<Vec<_>>());
    assert_eq!(fa.len(), fb.len());
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "{name} differs between one and two threads");
    }
    // --threads overrides run.threads without changing a byte
    let d = t.path().join("d");
    ok(&["run", s(&one), "-o", s(&d), "-q", "--threads", "2"]);
    assert!(outputs(&d) == fa);
    // and the schedule did run: it differs from the serial one
    let c = t.path().join("c");
    let serial = write(t.path(), "serial.toml", SCENE);
    ok(&["run", s(&serial), "-o", s(&c), "-q"]);
    assert!(fs::read(c.join("observables.csv")).unwrap() != fs::read(a.join("observables.csv")).unwrap());
    // threads for the serial schedule are refused in one line
    let e = run(&["run", s(&serial), "-o", s(&t.path().join("e")), "-q", "--threads", "2"]);
    let err = String::from_utf8_lossy(&e.stderr);
    assert!(
        !e.status.success() && err.contains("--threads 2") && err.contains("checkerboard"),
        "{err}"
    );
    assert!(!t.path().join("e").exists());
    // a term that depends on the whole vesicle is refused by its name, and
    // the refused run writes nothing
    let global = write(
        t.path(),
        "global.toml",
        &cb.replace("[physics]\n", "[physics]\nvolume_stiffness = 1.0\n"),
    );
    let f = t.path().join("f");
    for args in [vec!["check", s(&global)], vec!["run", s(&global), "-o", s(&f), "-q"]] {
        let e = run(&args);
        let err = String::from_utf8_lossy(&e.stderr);
        assert!(
            !e.status.success() && err.contains("volume_constraint") && err.trim().lines().count() == 1,
            "{args:?}: {err}"
        );
    }
    assert!(!f.exists());
}

/// `MINICELL_ISA` changes the instruction set of the trial code and not a
/// byte of the outputs (resumed on the other set, too); `summary.json` says
/// which ran; a bad value is refused in one line before anything is written.
#[test]
fn the_instruction_set_changes_no_output() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let with = |isa: &str, args: &[&str]| {
        let o = bin().env("MINICELL_ISA", isa).args(args).output().unwrap();
        assert!(
            o.status.success(),
            "{isa} {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    with("portable", &["run", s(&sc), "-o", s(&a), "-q"]);
    with("auto", &["run", s(&sc), "-o", s(&b), "-q", "--stop-after", "21"]);
    let summary = fs::read_to_string(b.join("summary.json")).unwrap();
    let best = minicell::Isa::best().name();
    assert!(summary.contains(&format!("\"isa\": \"{best}\"")), "{summary}");
    with("portable", &["resume", s(&b), "-q"]);
    assert!(fs::read_to_string(a.join("summary.json"))
        .unwrap()
        .contains("\"isa\": \"portable\""));
    assert_same_outputs(&a, &b);
    if minicell::Isa::X86_64V3.supported() {
        let c = t.path().join("c");
        with("x86-64-v3", &["run", s(&sc), "-o", s(&c), "-q"]);
        assert_same_outputs(&a, &c);
    }
    // `check` says which copy a run would use
    let o = bin()
        .env("MINICELL_ISA", "portable")
        .args(["check", s(&sc)])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("trial code: portable (MINICELL_ISA = portable"), "{out}");
    let d = t.path().join("d");
    for bad in ["avx9", "X86-64-V3", ""] {
        let o = bin()
            .env("MINICELL_ISA", bad)
            .args(["run", s(&sc), "-o", s(&d), "-q"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {err}");
        assert!(
            err.contains("MINICELL_ISA") && err.contains(&format!("{bad:?}")) && err.contains("portable"),
            "{err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!d.exists());
    }
}

#[cfg(unix)]
#[test]
fn ctrl_c_writes_a_checkpoint_and_exits_cleanly() {
    let t = tempfile::tempdir().unwrap();
    let long = SCENE.replace("sweeps = 15", "sweeps = 100000000");
    let sc = write(t.path(), "s.toml", &long);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let child = bin().args(["run", s(&sc), "-o", s(&a), "-q"]).spawn().unwrap();
    // wait until the second stage is running
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    loop {
        let rows = fs::read_to_string(a.join("observables.csv")).unwrap_or_default();
        if rows.lines().count() > 6 {
            break;
        }
        assert!(std::time::Instant::now() < deadline, "the run did not get going");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let st = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "exit code after Ctrl-C");
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    let n = summary["sweeps_done"].as_u64().unwrap();
    assert!(n > 21);
    // the interrupted state equals a run stopped at the same sweep, and both continue identically
    ok(&["run", s(&sc), "-o", s(&b), "-q", "--stop-after", &n.to_string()]);
    assert_same_outputs(&a, &b);
    let m = (n + 9).to_string();
    ok(&["resume", s(&a), "-q", "--stop-after", &m]);
    ok(&["resume", s(&b), "-q", "--stop-after", &m]);
    assert_same_outputs(&a, &b);
}

#[test]
fn analyze_recomputes_the_observables_from_snapshots() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    let o = ok(&["analyze", s(&out)]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("analysed 4 snapshots"), "{text}");
    assert!(text.contains("4 frames matched"), "{text}");
    let diff: f64 = text.rsplit(' ').next().unwrap().trim().parse().unwrap();
    assert!(diff < 1e-9, "analysis differs from the run by {diff}");
    let a = csv_rows(&out.join("analysis.csv"));
    let r = csv_rows(&out.join("observables.csv"));
    assert_eq!(column(&a, "w_b")[0], column(&r, "w_b")[0]);
    assert_eq!(
        column(&a, "acc_vertex")[1],
        "",
        "acceptance cannot be recomputed from a snapshot"
    );
}

fn is_png(p: &Path) -> bool {
    fs::read(p)
        .map(|b| b.len() > 2000 && b.starts_with(b"\x89PNG"))
        .unwrap_or(false)
}

#[test]
fn plot_renders_every_figure() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    let o = ok(&["plot", s(&out), "--frames", "0,6"]);
    let listed = String::from_utf8_lossy(&o.stdout).into_owned();
    for f in [
        "energies",
        "trajectory",
        "adhesion",
        "phi",
        "cross_sections",
        "clusters",
    ] {
        let p = out.join("plots").join(format!("{f}.png"));
        assert!(is_png(&p), "{} missing or empty", p.display());
        assert!(listed.contains(&format!("{f}.png")));
    }
    let e = run(&["plot", s(&out), "--frames", "3"]);
    assert_eq!(e.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&e.stderr).contains("frame 3 has no snapshot (allowed: 0, 2, 4, 6)"));
}

#[test]
fn check_lists_built_and_absent_terms_and_writes_nothing() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let o = ok(&["check", s(&sc)]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let stage0 = &text[text.find("stage 0").unwrap()..text.find("stage 1").unwrap()];
    let stage1 = &text[text.find("stage 1").unwrap()..];
    assert!(stage0.contains("built      bending               kappa = 20"), "{text}");
    assert!(stage0.contains("not built  shear"), "{text}");
    assert!(stage1.contains("built      shear                 a = 0.02"), "{text}");
    assert!(stage1.contains("perpendicular to the polarity"), "{text}");
    assert!(text.contains("82 vertices"), "{text}");
    // an empty scene builds none of the ten terms and asks the engine for no geometry
    let bare = write(t.path(), "b.toml", "seed = 1\n[mesh]\nnshell = 3\n[run]\nsweeps = 1\n");
    let text = String::from_utf8_lossy(&ok(&["check", s(&bare)]).stdout).into_owned();
    assert_eq!(text.matches("not built").count(), 10, "{text}");
    assert!(
        text.contains(
            "recomputed per trial: vertex moves: nothing (positions and topology suffice); bond flips: nothing"
        ),
        "{text}"
    );
    assert!(!text.contains("None") && !text.contains("Requirements"), "{text}");
    assert_eq!(fs::read_dir(t.path()).unwrap().count(), 2, "check wrote files");
}

#[test]
fn trisurf_vtu_input_runs() {
    // tests/data/README.md says what wrote this file; a missing copy is a failure
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/trisurf-polar-sample.vtu");
    assert!(data.is_file(), "fixture {} is missing", data.display());
    let t = tempfile::tempdir().unwrap();
    let sc = write(
        t.path(),
        "s.toml",
        &format!(
            "seed = 5\n[mesh]\ninput = \"{}\"\n[substrate]\nheight = -10.724914687230324\n[physics]\nbending_rigidity = 20.0\nbinding_energy = 1.0\nactive_force = 2.0\nadhesion_strength = 3.0\n[run]\nsweeps = 2\nframe_sweeps = 1\n",
            data.display()
        ),
    );
    let text = String::from_utf8_lossy(&ok(&["check", s(&sc)]).stdout).into_owned();
    assert!(text.contains("1447 vertices, 4335 bonds, 2890 triangles"), "{text}");
    assert!(text.contains("proteins: 50 from the input file"), "{text}");
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    let rows = csv_rows(&out.join("observables.csv"));
    assert_eq!(rows.len(), 4);
    // the minicell snapshot of that state is itself a valid input
    let again = write(
        t.path(),
        "again.toml",
        &format!(
            "seed = 5\n[mesh]\ninput = \"{}\"\n[run]\nsweeps = 1\n",
            out.join("snapshots/frame_000002.vtu").display()
        ),
    );
    ok(&["check", s(&again)]);
}

// ---------------------------------------------------------------------------
// bad input: one line naming file, key, value and range; exit code 2; nothing harmed
// ---------------------------------------------------------------------------

const BASE: &str = "seed = 1\n[mesh]\nnshell = 4\n[run]\nsweeps = 5\n";

#[test]
fn bad_unknown_key() {
    bad_scene(
        &format!("{BASE}[physics]\nbending_rigidty = 20.0\n"),
        &["bad.toml:7:", "physics.bending_rigidty", "unknown field"],
    );
}

#[test]
fn bad_wrong_type() {
    bad_scene(
        &format!("{BASE}[physics]\nbending_rigidity = \"twenty\"\n"),
        &["physics.bending_rigidity", "\"twenty\"", "expected"],
    );
}

#[test]
fn bad_negative_kappa() {
    bad_scene(
        &format!("{BASE}[physics]\nbending_rigidity = -20.0\n"),
        &["physics.bending_rigidity = -20", "allowed: a finite number ≥ 0"],
    );
}

#[test]
fn bad_dmax_not_above_one() {
    bad_scene(
        &format!("{BASE}[moves]\nmax_bond_length = 1.0\n"),
        &["moves.max_bond_length = 1 ", "allowed: 1 < max_bond_length (dmax) < √3"],
    );
    bad_scene(
        &format!("{BASE}[moves]\ndmax = 0.5\n"),
        &["moves.max_bond_length = 0.5", "allowed"],
    );
}

#[test]
fn bad_step_size() {
    bad_scene(
        &format!("{BASE}[moves]\nstep_size = 0.0\n"),
        &["moves.step_size = 0 ", "allowed: 0 < step_size ≤ 1"],
    );
    bad_scene(
        &format!("{BASE}[moves]\nstep_size = -0.1\n"),
        &["moves.step_size = -0.1", "allowed"],
    );
    // a step that could carry a vertex through a face (the kernel refuses it too)
    bad_scene(
        &format!("{BASE}[moves]\nstep_size = 0.5\n"),
        &[
            "moves.step_size = 0.5 is out of range (allowed: 0 < step_size < 0.3830 = 2·√(1 − max_bond_length²/3) for max_bond_length = 1.7",
        ],
    );
}

#[test]
fn bad_too_many_proteins() {
    bad_scene(
        &format!("{BASE}[proteins]\ncount = 83\n"),
        &["proteins.count = 83", "allowed: 0 ..= 82"],
    );
}

#[test]
fn bad_zero_shear_direction() {
    bad_scene(
        &format!("{BASE}[physics]\nshear_rate = 0.01\nshear_direction = [0.0, 0.0, 0.0]\n"),
        &[
            "physics.shear_direction = [0.0, 0.0, 0.0]",
            "allowed: a horizontal vector",
        ],
    );
    bad_scene(
        &format!("{BASE}[physics]\nshear_rate = 0.01\nshear_direction = \"sideways\"\n"),
        &["\"sideways\"", "\"along\""],
    );
}

#[test]
fn bad_stage_values_name_the_stage() {
    bad_scene(
        "seed = 1\n[mesh]\nnshell = 4\n[[stage]]\nsweeps = 5\n[[stage]]\nsweeps = 5\n[stage.physics]\nactive_force = -1.0\n",
        &["stage[1].physics.active_force = -1", "allowed"],
    );
}

#[test]
fn bad_vtu_not_a_closed_surface() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(
        t.path(),
        "s.toml",
        "seed = 1\n[mesh]\nnshell = 3\n[run]\nsweeps = 1\nframe_sweeps = 1\n",
    );
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    let good = fs::read_to_string(out.join("snapshots/frame_000000.vtu")).unwrap();
    // remove the first triangle: rewrite connectivity/offsets/types consistently
    let open = {
        let start = good.find("Name=\"connectivity\"").unwrap();
        let body = good[start..].find('\n').unwrap() + start + 1;
        let (first, rest) = good[body..].split_once('\n').unwrap();
        let first: Vec<&str> = first.split_whitespace().collect();
        let kept = format!("          {}\n", first[3..].join(" "));
        let mut v = format!("{}{}{}", &good[..body], kept, rest);
        let offs_at = v.find("Name=\"offsets\"").unwrap();
        let ob = v[offs_at..].find('\n').unwrap() + offs_at + 1;
        let oe = v[ob..].find("</DataArray>").unwrap() + ob;
        let n: usize = v[ob..oe].split_whitespace().count() - 1;
        let offs: Vec<String> = (1..=n).map(|k| (3 * k).to_string()).collect();
        v.replace_range(ob..oe, &format!("          {}\n        ", offs.join(" ")));
        let ty_at = v.find("Name=\"types\"").unwrap();
        let tb = v[ty_at..].find('\n').unwrap() + ty_at + 1;
        let te = v[tb..].find("</DataArray>").unwrap() + tb;
        v.replace_range(tb..te, &format!("          {}\n        ", vec!["5"; n].join(" ")));
        v
    };
    let vtu = write(t.path(), "open.vtu", &open);
    let sc2 = write(
        t.path(),
        "bad.toml",
        &format!("seed = 1\n[mesh]\ninput = \"{}\"\n[run]\nsweeps = 1\n", vtu.display()),
    );
    for args in [
        vec!["check", s(&sc2)],
        vec!["run", s(&sc2), "-o", s(&t.path().join("new")), "-q"],
    ] {
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("open.vtu: not a closed triangulated surface"), "{err}");
        assert!(err.contains("belongs to only one triangle"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1);
    }
    assert!(
        !t.path().join("new").exists(),
        "a failed run created its output directory"
    );
    // not XML at all
    let junk = write(t.path(), "junk.vtu", "this is not xml");
    let sc3 = write(
        t.path(),
        "bad3.toml",
        &format!("seed = 1\n[mesh]\ninput = \"{}\"\n[run]\nsweeps = 1\n", junk.display()),
    );
    let o = run(&["check", s(&sc3)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("junk.vtu: not a VTK UnstructuredGrid"));
}

fn finished_run(t: &Path) -> PathBuf {
    let sc = write(
        t,
        "s.toml",
        "seed = 1\n[mesh]\nnshell = 3\n[run]\nsweeps = 4\nframe_sweeps = 2\n",
    );
    let out = t.join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q", "--stop-after", "2"]);
    out
}

#[test]
fn bad_truncated_checkpoint() {
    let t = tempfile::tempdir().unwrap();
    let out = finished_run(t.path());
    let ck = out.join("checkpoint");
    let bytes = fs::read(&ck).unwrap();
    for cut in [5, 30, bytes.len() / 2, bytes.len() - 1] {
        fs::write(&ck, &bytes[..cut]).unwrap();
        let before = files_of(&out);
        let o = run(&["resume", s(&out), "-q"]);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("checkpoint"), "{err}");
        assert!(
            err.contains("truncated") || err.contains("not a minicell checkpoint"),
            "{err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1);
        assert_same_files(&before, &files_of(&out));
    }
    // restoring the file makes the directory resumable again
    fs::write(&ck, &bytes).unwrap();
    ok(&["resume", s(&out), "-q"]);
}

fn assert_same_files(a: &[(String, Vec<u8>)], b: &[(String, Vec<u8>)]) {
    assert!(a == b, "files changed after a refused resume");
}

#[test]
fn bad_foreign_checkpoint() {
    let t = tempfile::tempdir().unwrap();
    let out = finished_run(t.path());
    let ck = out.join("checkpoint");
    fs::write(&ck, "{\"not\": \"a minicell checkpoint\"}").unwrap();
    let o = run(&["resume", s(&out), "-q"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not a minicell checkpoint"), "{err}");
    // right magic, wrong version
    let mut bytes = b"MCELLCKP".to_vec();
    bytes.extend_from_slice(&7u32.to_le_bytes());
    bytes.extend_from_slice(&[0u8; 40]);
    fs::write(&ck, &bytes).unwrap();
    let err = String::from_utf8_lossy(&run(&["resume", s(&out), "-q"]).stderr).into_owned();
    assert!(
        err.contains("checkpoint format version = 7") && err.contains("allowed: 2"),
        "{err}"
    );
    // a directory without a checkpoint
    let err = String::from_utf8_lossy(&run(&["resume", s(t.path()), "-q"]).stderr).into_owned();
    assert!(err.contains("has no checkpoint to continue from"), "{err}");
}

#[test]
fn bad_unwritable_output_dir() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", BASE);
    // a path below a regular file cannot be created, even by root
    let file = write(t.path(), "plain-file", "x");
    let o = run(&["run", s(&sc), "-o", s(&file.join("out")), "-q"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_ne!(o.status.code(), Some(0));
    assert!(
        err.contains("plain-file/out") && err.contains("cannot create the output directory"),
        "{err}"
    );
    assert_eq!(fs::read_to_string(&file).unwrap(), "x");
    // an existing regular file as the output "directory"
    let o = run(&["run", s(&sc), "-o", s(&file), "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a directory"));
}

#[test]
fn existing_output_dir_needs_force_and_force_keeps_foreign_files() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", BASE);
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    write(&out, "notes.txt", "mine");
    let before = files_of(&out);
    let o = run(&["run", s(&sc), "-o", s(&out), "-q"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2));
    assert!(err.contains("already exists") && err.contains("--force"), "{err}");
    assert_same_files(&before, &files_of(&out));
    ok(&["run", s(&sc), "-o", s(&out), "-q", "--force"]);
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    assert!(out.join("checkpoint").exists());
}

#[test]
fn every_shipped_scene_is_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut names = Vec::new();
    let mut checked = std::collections::HashMap::new();
    for e in fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let o = ok(&["check", s(&p)]);
            let text = String::from_utf8_lossy(&o.stdout).into_owned();
            assert!(text.contains("is valid"), "{text}");
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            names.push(name.clone());
            checked.insert(name, text);
        }
    }
    names.sort();
    // the paper's scene names start from the shipped phenotypes, their
    // random-start variants from random proteins on the dipyramid
    let paper = [
        (
            "polar",
            &["no-shear", "shear-along", "shear-against", "shear-perpendicular"][..],
            50,
        ),
        ("two-arc", &["no-shear", "shear-along", "shear-perpendicular"][..], 50),
        ("weakly-spread", &["no-shear", "shear-x", "shear-y"][..], 50),
        ("pancake", &["no-shear", "shear-x", "shear-y"][..], 100),
    ];
    assert!(names.iter().any(|n| n == "demo"), "scenes/demo.toml missing");
    for (group, conditions, proteins) in paper {
        for c in conditions {
            let named = dir.join(format!("{group}-{c}.toml"));
            let text = checked
                .get(&format!("{group}-{c}"))
                .unwrap_or_else(|| panic!("{} missing", named.display()));
            assert!(
                text.contains(&format!("proteins: {proteins} from the input file")),
                "{}: {text}",
                named.display()
            );
            let scene = fs::read_to_string(&named).unwrap();
            assert!(
                scene.contains(&format!("input = \"../data/phenotypes/{group}/seed-0.vtu\"")),
                "{} does not start from the shipped phenotype",
                named.display()
            );
            let random = dir.join(format!("{group}-random-start-{c}.toml"));
            let scene = fs::read_to_string(&random).unwrap_or_else(|e| panic!("{}: {e}", random.display()));
            assert!(scene.contains("nshell = 17") && scene.contains(&format!("count = {proteins}")));
        }
    }
    assert_eq!(
        names
            .iter()
            .filter(|n| n.starts_with("fig-s1-") && *n != "fig-s1-grid")
            .count(),
        16,
        "Fig. S1: 4 rows x 4 shear rates"
    );
    // … and the same 16 points as one sweep grid
    assert!(
        names.iter().any(|n| n == "fig-s1-grid"),
        "scenes/fig-s1-grid.toml missing"
    );
    // the S1 grid fixes the CoM; the motility scenes do not
    let s1 = fs::read_to_string(dir.join("fig-s1-c-a0.01.toml")).unwrap();
    assert!(s1.contains("fix_com_xy = true"));
}

#[test]
fn resume_refuses_a_directory_whose_csv_was_cut() {
    let t = tempfile::tempdir().unwrap();
    let out = finished_run(t.path());
    let csv = out.join("observables.csv");
    let text = fs::read_to_string(&csv).unwrap();
    fs::write(&csv, &text[..text.len() / 2]).unwrap();
    let o = run(&["resume", s(&out), "-q"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("observables.csv") && err.contains("shorter than"), "{err}");
    assert_eq!(fs::read_to_string(&csv).unwrap(), &text[..text.len() / 2]);
}

#[test]
fn check_invariants_flag_runs_clean_and_outputs_name_their_provenance() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q", "--check-invariants"]);
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["git_hash"].as_str().is_some_and(|h| !h.is_empty()));
    assert_eq!(summary["minicell_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(summary["scene"]["stages"][1]["physics"]["shear_rate"], 0.02);
    let vtu = fs::read_to_string(out.join("snapshots/frame_000000.vtu")).unwrap();
    assert!(vtu.contains("seed 77"), "snapshot header lacks the seed");
}

#[test]
fn sustained_bad_acceptance_warns_on_stderr_and_in_the_summary_also_after_resume() {
    let t = tempfile::tempdir().unwrap();
    let text = "seed = 3\n[mesh]\nnshell = 3\n[physics]\nbending_rigidity = 20.0\n[moves]\nstep_size = 0.000001\n[run]\nsweeps = 10\nframe_sweeps = 2\n";
    let sc = write(t.path(), "s.toml", text);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let o = ok(&["run", s(&sc), "-o", s(&a), "-q"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let want = "minicell: warning: vertex acceptance 100.0 % over frames 1–3 (stage 0 \"main\"): the step is too small to change the shape: raise moves.step_size (now 0.000001) to ~0.00001";
    assert!(err.contains(want), "{err}");
    assert_eq!(
        err.matches("vertex acceptance").count(),
        1,
        "one warning per move type and stage: {err}"
    );
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    let w = summary(&a)["warnings"].clone();
    let list = w.as_array().unwrap();
    let v = list
        .iter()
        .find(|x| x["move_type"] == "vertex")
        .expect("vertex warning");
    assert_eq!(v["first_frame"], 1);
    assert_eq!(v["last_frame"], 3);
    assert_eq!(v["step_size"], 1e-6);
    assert_eq!(v["suggested_step_size"], 1e-5);
    assert!(err.contains(v["message"].as_str().unwrap()));
    // a run stopped inside the window and resumed reports the same warnings
    ok(&["run", s(&sc), "-o", s(&b), "-q", "--stop-after", "5"]);
    let o = ok(&["resume", s(&b), "-q"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("over frames 1–3"));
    assert_eq!(summary(&b)["warnings"], w);
    // the paper's step size on the same mesh: no vertex warning
    let fine = write(t.path(), "f.toml", &text.replace("0.000001", "0.15"));
    let o = ok(&["run", s(&fine), "-o", s(&t.path().join("c")), "-q"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("vertex acceptance"));
}

#[test]
fn batch_jobs_get_progress_lines_towards_the_requested_stop() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", SCENE);
    let out = t.path().join("a");
    // stderr is a pipe here, as in a batch job
    let o = bin()
        .args(["run", s(&sc), "-o", s(&out), "--stop-after", "21"])
        .env("MINICELL_PROGRESS_SECONDS", "0")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("minicell: progress: sweep"))
        .collect();
    assert!(lines.len() >= 2, "{err}");
    assert!(
        lines.iter().all(|l| l.contains(" of 21 ") && l.contains("sweeps/s")),
        "{err}"
    );
    let o = bin()
        .args(["run", s(&sc), "-o", s(&out), "--force", "-q"])
        .env("MINICELL_PROGRESS_SECONDS", "0")
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("progress"));
}
