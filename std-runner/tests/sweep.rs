//! End-to-end tests of `minicell sweep`, `collect` and the sweep phase
//! diagram: expansion into point scenes, parallel runs, skipping finished
//! runs, resuming interrupted ones bit for bit, `--task-index` reproducing a
//! run alone, the SLURM script run by bash as an array task would, and the
//! grid's bad-input errors.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{bin, files_of, ok, run, s};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// 2 × 2 points × 2 seeds on the 47-vertex mesh, every term, a relative
/// shear direction set in the second stage, a few frames per run.
const GRID: &str = r#"
description = "test grid"
seed = 11
seeds = 2

[base]
seed = 1
[base.mesh]
nshell = 3
[base.proteins]
count = 6
[base.physics]
bending_rigidity = 20.0
binding_energy = 1.0
active_force = 1.0
[base.run]
frame_sweeps = 4
snapshot_every = 2
[[base.stage]]
name = "equilibrate"
sweeps = 10
[[base.stage]]
name = "shear"
sweeps = 10
orient = "polarity"
[base.stage.physics]
shear_direction = "against"

[[axis]]
key = "physics.adhesion_strength"
values = [1.0, 3.0]

[[axis]]
key = "stage[1].physics.shear_rate"
range = { from = 0.0, to = 0.02, count = 2 }
"#;

/// `summary.json` less the fields that measure wall time.
fn summary_without_wall_time(bytes: &[u8]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    let m = v.as_object_mut().unwrap();
    for k in ["wall_time_s", "wall_time_total_s", "sweeps_per_s"] {
        assert!(m.remove(k).is_some(), "summary.json lacks {k}");
    }
    v
}

/// Every file byte for byte, except the wall-time fields of summary.json.
fn assert_same_run(a: &Path, b: &Path) {
    let (fa, fb) = (files_of(a), files_of(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&fa),
        names(&fb),
        "different file sets in {} and {}",
        a.display(),
        b.display()
    );
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        if name == "summary.json" {
            assert_eq!(summary_without_wall_time(x), summary_without_wall_time(y), "{name}");
        } else {
            assert!(x == y, "{name} differs between {} and {}", a.display(), b.display());
        }
    }
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            fs::copy(e.path(), &target).unwrap();
        }
    }
}

fn run_names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn status(run: &Path) -> String {
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    v["status"].as_str().unwrap().to_string()
}

#[test]
fn sweep_end_to_end_collect_plot_resume_task_index_and_slurm() {
    let t = tempfile::tempdir().unwrap();
    let grid = t.path().join("grid.toml");
    fs::write(&grid, GRID).unwrap();
    let a = t.path().join("a");

    // --- the sweep: 8 runs on 2 threads
    let o = ok(&["sweep", s(&grid), "-o", s(&a), "--jobs", "2"]);
    let err = stderr(&o);
    assert!(err.contains("sweep of 8 runs"), "{err}");
    assert!(err.contains("8 finished now"), "{err}");
    let names = run_names(&a);
    assert_eq!(names.len(), 8);
    assert_eq!(names[0], "0000_adhesion_strength=1_shear_rate=0_seed=0");
    assert_eq!(names[7], "0007_adhesion_strength=3_shear_rate=0.02_seed=1");
    for n in &names {
        let r = a.join("runs").join(n);
        assert_eq!(status(&r), "finished", "{n}");
        assert!(a.join("points").join(format!("{n}.toml")).is_file());
        assert_eq!(
            fs::read_to_string(r.join("scene.toml")).unwrap(),
            fs::read_to_string(a.join("points").join(format!("{n}.toml"))).unwrap()
        );
    }
    // the point scene carries the axis values and the derived seed
    let p5 = fs::read_to_string(a.join("points").join(format!("{}.toml", names[5]))).unwrap();
    let manifest: serde_json::Value = serde_json::from_str(&fs::read_to_string(a.join("sweep.json")).unwrap()).unwrap();
    let seed5 = manifest["runs"][5]["seed"].as_u64().unwrap();
    assert!(p5.contains(&format!("seed = {seed5}")), "{p5}");
    assert!(
        p5.contains("adhesion_strength = 3.0") && p5.contains("shear_rate = 0.0"),
        "{p5}"
    );
    assert_ne!(manifest["runs"][4]["seed"], manifest["runs"][5]["seed"]);

    // --- the same command again skips everything and changes nothing
    let before = files_of(&a);
    let o = ok(&["sweep", s(&grid), "-o", s(&a), "-q"]);
    assert!(stderr(&o).contains("8 already finished"), "{}", stderr(&o));
    assert!(
        files_of(&a) == before,
        "a finished sweep was modified by running it again"
    );

    // --- collect: one row per run, axis columns, late-time means
    let o = ok(&["collect", s(&a), "--fraction", "0.5"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("collected 8 runs (8 finished, 8 with frames)"));
    let text = fs::read_to_string(a.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 9);
    let col = |name: &str| {
        rows[0]
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    for c in [
        "index",
        "adhesion_strength",
        "shear_rate",
        "seed",
        "status",
        "frames_used",
        "w_b_mean",
        "w_b_se",
        "w_d_mean",
        "w_ad_mean",
        "adhered_area_mean",
        "n_adhered_mean",
        "vcm_mean",
        "fact_mean",
        "largest_cluster_mean",
    ] {
        col(c);
    }
    assert_eq!(rows[6][col("adhesion_strength")], "3");
    assert_eq!(
        rows[6][col("shear_rate")],
        "0",
        "run 5 = point 2 (E_ad 3, a 0), replica 1"
    );
    assert_eq!(rows[6][col("replica")], "1");
    assert_eq!(rows[6][col("seed")], manifest["runs"][5]["seed"].to_string());
    // frames 0, 4, 8, 10 | 12, 16, 20: the last half is 4 frames, from 10 to 20 sweeps
    assert_eq!(rows[1][col("frames_used")], "4");
    assert_eq!(rows[1][col("t_from_tau")], "0.005");
    let w_ad: f64 = rows[1][col("w_ad_mean")].parse().unwrap();
    assert!(w_ad < 0.0, "adhesion energy {w_ad}");
    let o = ok(&["collect", s(&a), "--stage", "0", "--fraction", "1"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("8 with frames"));
    let text = fs::read_to_string(a.join("sweep.csv")).unwrap();
    assert_eq!(
        text.lines().nth(1).unwrap().split(',').nth(col("frames_used")),
        Some("4")
    );

    // --- the phase diagram
    let o = ok(&[
        "plot",
        s(&a),
        "--x",
        "adhesion_strength",
        "--y",
        "shear_rate",
        "--value",
        "w_ad",
    ]);
    let png = PathBuf::from(String::from_utf8_lossy(&o.stdout).trim());
    assert!(
        png.ends_with("plots/phase_w_ad_mean_adhesion_strength_shear_rate.png"),
        "{}",
        png.display()
    );
    let bytes = fs::read(&png).unwrap();
    assert!(bytes.len() > 5000 && bytes.starts_with(b"\x89PNG"));
    let e = run(&["plot", s(&a), "--x", "kappa"]);
    assert_eq!(e.status.code(), Some(2));
    assert!(stderr(&e)
        .contains("--x = kappa is not an axis of the sweep (allowed: adhesion_strength | shear_rate | replica)"));
    let e = run(&["plot", s(&a), "--value", "nonsense"]);
    assert_eq!(e.status.code(), Some(2));
    // every cell: the mean of its 2 seeds with the error between them
    let tab = minicell_runner::plot::phase_table(
        &a,
        &minicell_runner::plot::PhaseOptions {
            value: Some("w_ad".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        tab.cells
            .iter()
            .flatten()
            .all(|c| c.n == 2 && c.mean.is_some() && c.se.is_some()),
        "{tab:?}"
    );
    // a fixed colour scale changes the colours, not the file name
    let o = ok(&["plot", s(&a), "--value", "w_ad", "--range=-100,100"]);
    assert_eq!(PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()), png);
    assert_ne!(fs::read(&png).unwrap(), bytes, "--range drew the same picture");
    for bad in ["3,1", "1", "a,b"] {
        let e = run(&["plot", s(&a), "--range", bad]);
        assert_eq!(e.status.code(), Some(2));
        assert!(stderr(&e).contains("expected LO,HI"), "{}", stderr(&e));
    }
    ok(&[
        "plot",
        s(&a),
        "--x",
        "shear_rate",
        "--y",
        "replica",
        "--at",
        "adhesion_strength=3",
    ]);

    // --- one run alone, into another directory, reproduces bit for bit
    let b = t.path().join("b");
    ok(&["sweep", s(&grid), "-o", s(&b), "--task-index", "5", "-q"]);
    assert_eq!(run_names(&b), [names[5].clone()]);
    assert_same_run(&a.join("runs").join(&names[5]), &b.join("runs").join(&names[5]));
    assert_eq!(
        fs::read(a.join("sweep.json")).unwrap(),
        fs::read(b.join("sweep.json")).unwrap()
    );
    let e = run(&["sweep", s(&grid), "-o", s(&b), "--task-index", "8"]);
    assert_eq!(e.status.code(), Some(2));
    assert!(
        stderr(&e).contains("task index 8 is out of range (allowed: 0 ..= 7)"),
        "{}",
        stderr(&e)
    );

    // --- an interrupted sweep resumes from the checkpoints, bit for bit
    let c = t.path().join("c");
    let o = ok(&["sweep", s(&grid), "-o", s(&c), "--jobs", "2", "-q", "--stop-after", "6"]);
    assert!(stderr(&o).contains("8 unfinished"), "{}", stderr(&o));
    assert_eq!(status(&c.join("runs").join(&names[3])), "stopped");
    // run 2 as if killed before its first checkpoint: it restarts cleanly
    fs::remove_file(c.join("runs").join(&names[2]).join("checkpoint")).unwrap();
    fs::remove_file(c.join("runs").join(&names[2]).join("summary.json")).unwrap();
    let o = ok(&["sweep", s(&grid), "-o", s(&c), "--jobs", "2", "-q"]);
    assert!(
        stderr(&o).contains("8 finished now (7 resumed from a checkpoint)"),
        "{}",
        stderr(&o)
    );
    for n in &names {
        assert_same_run(&a.join("runs").join(n), &c.join("runs").join(n));
    }

    // --- SLURM: the script, and array task 3 run by bash as sbatch would
    let d = t.path().join("d");
    let o = ok(&[
        "sweep",
        s(&grid),
        "-o",
        s(&d),
        "--slurm",
        "--partition",
        "short",
        "--time",
        "00:10:00",
        "--mem",
        "500M",
    ]);
    let script_path = d.join("sweep.sbatch");
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        s(&fs::canonicalize(&script_path).unwrap())
    );
    let script = fs::read_to_string(&script_path).unwrap();
    for line in [
        "#SBATCH --array=0-7",
        "#SBATCH --partition=short",
        "#SBATCH --time=00:10:00",
        "#SBATCH --mem=500M",
        "#SBATCH --cpus-per-task=1",
        "--task-index \"${SLURM_ARRAY_TASK_ID}\"",
    ] {
        assert!(script.contains(line), "missing {line} in\n{script}");
    }
    assert!(d.join("logs").is_dir() && d.join("points").join(format!("{}.toml", names[7])).is_file());
    assert!(run_names(&d).is_empty(), "--slurm ran something");
    let st = Command::new("bash")
        .arg(&script_path)
        .env("SLURM_ARRAY_TASK_ID", "3")
        .output()
        .expect("bash");
    assert!(st.status.success(), "{}", stderr(&st));
    assert_eq!(run_names(&d), [names[3].clone()]);
    assert_same_run(&a.join("runs").join(&names[3]), &d.join("runs").join(&names[3]));
    assert!(script.contains("#SBATCH --open-mode=append\n") && script.contains("#SBATCH --signal=B:TERM@"));
    assert!(script.ends_with('\n'));
    // the directory copied elsewhere and the original grid gone: the copy runs task 5 by itself
    let moved = t.path().join("moved");
    copy_dir(&d, &moved);
    let hidden = t.path().join("grid.hidden");
    fs::rename(&grid, &hidden).unwrap();
    let st = Command::new("bash")
        .arg(moved.join("sweep.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", "5")
        .env_remove("SLURM_SUBMIT_DIR")
        .current_dir(t.path())
        .output()
        .expect("bash");
    assert!(st.status.success(), "{}", stderr(&st));
    assert_eq!(run_names(&moved), [names[3].clone(), names[5].clone()]);
    assert_same_run(&a.join("runs").join(&names[5]), &moved.join("runs").join(&names[5]));
    fs::rename(&hidden, &grid).unwrap();
    // submitted from another directory than the sweep's, it refuses to run
    let st = Command::new("bash")
        .arg(moved.join("sweep.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", "6")
        .env("SLURM_SUBMIT_DIR", t.path())
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(stderr(&st).contains("is not the sweep directory"), "{}", stderr(&st));
    // without the variable the script refuses (set -u) instead of running something
    let st = Command::new("bash")
        .arg(&script_path)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!st.status.success());
    // --binary names the binary the tasks run
    let o = ok(&["sweep", s(&grid), "-o", s(&d), "--slurm", "--binary", "/opt/x/minicell"]);
    assert!(o.status.success());
    let script = fs::read_to_string(&script_path).unwrap();
    assert!(script.contains("BINARY='/opt/x/minicell'\n"), "{script}");

    // --- array tasks started at once into a directory nobody prepared
    let e = t.path().join("e");
    let children: Vec<_> = (0..4)
        .map(|i| {
            bin()
                .args(["sweep", s(&grid), "-o", s(&e), "--task-index", &i.to_string(), "-q"])
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(run_names(&e), names[..4]);
    for n in &names[..4] {
        assert_same_run(&a.join("runs").join(n), &e.join("runs").join(n));
    }
    assert_eq!(
        fs::read(a.join("sweep.json")).unwrap(),
        fs::read(e.join("sweep.json")).unwrap()
    );

    // --- a changed grid is refused in an existing sweep directory
    fs::write(&grid, GRID.replace("values = [1.0, 3.0]", "values = [1.0, 2.0]")).unwrap();
    let e = run(&["sweep", s(&grid), "-o", s(&a), "-q"]);
    assert_eq!(e.status.code(), Some(2));
    assert!(stderr(&e).contains("holds a sweep of another grid"), "{}", stderr(&e));
}

#[test]
fn grid_errors_are_one_line_and_check_validates_every_point() {
    let t = tempfile::tempdir().unwrap();
    let grid = t.path().join("g.toml");
    fs::write(&grid, GRID).unwrap();
    let o = ok(&["check", s(&grid)]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("is valid: 8 runs = 4 points x 2 seeds"), "{text}");
    assert!(
        text.contains("axis shear_rate (stage[1].physics.shear_rate): 0 | 0.02"),
        "{text}"
    );
    for (patch, want) in [
        ("[[axis]]\nkey = \"physics.bogus\"\nvalues = [1]\n", "unknown field"),
        (
            "[[axis]]\nkey = \"moves.step_size\"\nvalues = [0.1, 2.0]\n",
            "moves.step_size = 2 is out of range",
        ),
        (
            "[[axis]]\nkey = \"seed\"\nvalues = [1]\n",
            "the seed is set by the sweep",
        ),
        (
            "[[axis]]\nkey = \"stage[4].sweeps\"\nvalues = [1]\n",
            "index 4 is out of range",
        ),
        (
            "[[axis]]\nkey = \"physics.kappa\"\nrange = { from = 1, to = 2 }\n",
            "give range.step or range.count",
        ),
        ("bogus = 1\n", "unknown field"),
    ] {
        fs::write(&grid, format!("{GRID}\n{patch}")).unwrap();
        for args in [
            vec!["check", s(&grid)],
            vec!["sweep", s(&grid), "-o", s(&t.path().join("x"))],
        ] {
            let e = run(&args);
            let err = stderr(&e);
            assert_eq!(e.status.code(), Some(2), "{patch}: {err}");
            assert!(err.contains(want), "{patch}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{err}");
        }
        assert!(!t.path().join("x").exists(), "a bad grid wrote outputs");
    }
    // an existing directory that is not a sweep is refused
    let other = t.path().join("other");
    fs::create_dir(&other).unwrap();
    fs::write(other.join("notes.txt"), "mine").unwrap();
    fs::write(&grid, GRID).unwrap();
    let e = run(&["sweep", s(&grid), "-o", s(&other)]);
    assert_eq!(e.status.code(), Some(2));
    assert!(stderr(&e).contains("not a sweep directory"), "{}", stderr(&e));
}

/// The worked example of docs/SWEEPS.md (the Fig. S1 grid) and the demo
/// grid are valid and expand as documented.
#[test]
fn documented_grids_are_valid() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let doc = fs::read_to_string(root.join("docs/SWEEPS.md")).unwrap();
    let start = doc
        .find("```toml\n# scenes/fig-s1-grid.toml")
        .expect("the Fig. S1 grid in docs/SWEEPS.md")
        + 8;
    let end = start + doc[start..].find("```").unwrap();
    let t = tempfile::tempdir().unwrap();
    let base = root.join("scenes/fig-s1-a-a0.toml");
    let text = doc[start..end].replace("\"fig-s1-a-a0.toml\"", &format!("{:?}", s(&base)));
    let grid = t.path().join("fig-s1-grid.toml");
    fs::write(&grid, text).unwrap();
    let o = ok(&["check", s(&grid)]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("is valid: 16 runs = 16 points x 1 seeds (shared seeds)"),
        "{out}"
    );
    let o = ok(&["sweep", s(&grid), "-o", s(&t.path().join("s1")), "--list"]);
    let list = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(list.contains("0006_row=b_shear_rate=0.01_seed=0"), "{list}");
    // the point scene of row c at a = 0.01 builds what scenes/fig-s1-c-a0.01.toml builds
    let point = t.path().join("s1/points/0010_row=c_shear_rate=0.01_seed=0.toml");
    let mine = String::from_utf8_lossy(&ok(&["check", s(&point)]).stdout).into_owned();
    let paper =
        String::from_utf8_lossy(&ok(&["check", s(&root.join("scenes/fig-s1-c-a0.01.toml"))]).stdout).into_owned();
    let body = |r: &str| {
        r.lines()
            .skip_while(|l| !l.starts_with("mesh:"))
            .filter(|l| !l.starts_with("proteins:"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(body(&mine), body(&paper));
    let o = ok(&["check", s(&root.join("scenes/sweep-demo.toml"))]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("is valid"));
}

/// A sweep of scenes that start from `mesh.input` files is self-contained:
/// the files are copied into `DIR/inputs/` (two different files of the same
/// name stay apart), the point scenes and the SLURM copy of the grid name
/// the copies relative to themselves, and the directory, moved elsewhere
/// with the original files gone, runs its tasks with the same bytes as
/// before. The original files are only read.
#[test]
fn a_sweep_with_input_meshes_is_self_contained_and_can_move() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let t = tempfile::tempdir().unwrap();
    let data = t.path().join("data");
    for (dir, phenotype) in [("a", "polar"), ("b", "two-arc")] {
        fs::create_dir_all(data.join(dir)).unwrap();
        fs::copy(
            root.join("data/phenotypes").join(phenotype).join("seed-0.vtu"),
            data.join(dir).join("seed-0.vtu"),
        )
        .unwrap();
    }
    let scenes = t.path().join("scenes");
    fs::create_dir_all(&scenes).unwrap();
    fs::write(
        scenes.join("base.toml"),
        r#"seed = 1
[mesh]
input = "../data/a/seed-0.vtu"
[substrate]
height = -10.724914687230324
[physics]
bending_rigidity = 20.0
binding_energy = 1.0
active_force = 2.0
adhesion_strength = 3.0
[run]
frame_sweeps = 4
[[stage]]
sweeps = 8
"#,
    )
    .unwrap();
    let grid = t.path().join("g.toml");
    fs::write(
        &grid,
        "seed = 3\nbase = \"scenes/base.toml\"\n[[axis]]\nname = \"phenotype\"\nkey = \"mesh.input\"\nvalues = [\"data/a/seed-0.vtu\", \"data/b/seed-0.vtu\"]\nlabels = [\"polar\", \"two-arc\"]\n",
    )
    .unwrap();
    let outside = files_of(t.path());

    let d = t.path().join("sw");
    ok(&["sweep", s(&grid), "-o", s(&d), "--slurm", "-q"]);
    let mut copies: Vec<(String, Vec<u8>)> = files_of(&d.join("inputs"));
    copies.sort();
    assert_eq!(copies.len(), 2, "one copy per distinct file");
    let originals: Vec<Vec<u8>> = ["a", "b"]
        .iter()
        .map(|x| fs::read(data.join(x).join("seed-0.vtu")).unwrap())
        .collect();
    for (name, bytes) in &copies {
        assert!(name.starts_with("seed-0-") && name.ends_with(".vtu"), "{name}");
        assert!(originals.contains(bytes), "{name} is not a copy of an input");
    }
    assert_ne!(copies[0].1, copies[1].1);
    let names = run_names_of_points(&d);
    assert_eq!(names.len(), 2);
    for n in &names {
        let scene = fs::read_to_string(d.join("points").join(format!("{n}.toml"))).unwrap();
        assert!(scene.contains("input = \"../inputs/seed-0-"), "{scene}");
        assert!(
            !scene.contains(s(t.path())),
            "a point scene names a path outside: {scene}"
        );
    }
    let copy = fs::read_to_string(d.join("grid/g.toml")).unwrap();
    assert!(
        copy.contains("\"../inputs/seed-0-") && !copy.contains("data/a/") && !copy.contains("data/b/"),
        "{copy}"
    );
    // run 0 in place, as its array task would
    ok(&[
        "sweep",
        s(&d.join("grid/g.toml")),
        "-o",
        s(&d),
        "--task-index",
        "0",
        "-q",
    ]);
    assert_eq!(status(&d.join("runs").join(&names[0])), "finished");
    // minicell wrote nothing outside the sweep directory and changed no input
    let mut after = files_of(t.path());
    after.retain(|(p, _)| !p.starts_with("sw/"));
    assert_eq!(after, outside);

    // the directory moved away, the grid, scenes and inputs gone
    let moved = t.path().join("elsewhere").join("moved");
    fs::create_dir_all(moved.parent().unwrap()).unwrap();
    fs::rename(&d, &moved).unwrap();
    let gone = t.path().join("gone");
    fs::create_dir(&gone).unwrap();
    for x in ["data", "scenes", "g.toml"] {
        fs::rename(t.path().join(x), gone.join(x)).unwrap();
    }
    let st = Command::new("bash")
        .arg("sweep.sbatch")
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env_remove("SLURM_SUBMIT_DIR")
        .current_dir(&moved)
        .output()
        .expect("bash");
    assert!(st.status.success(), "{}", stderr(&st));
    assert_eq!(status(&moved.join("runs").join(&names[1])), "finished");
    // run 0 again in a copy of the moved directory, from another working
    // directory: the same bytes as the run made before the move
    let again = t.path().join("again");
    copy_dir(&moved, &again);
    fs::remove_dir_all(again.join("runs").join(&names[0])).unwrap();
    ok(&[
        "sweep",
        s(&again.join("grid/g.toml")),
        "-o",
        s(&again),
        "--task-index",
        "0",
        "-q",
    ]);
    assert_same_run(&moved.join("runs").join(&names[0]), &again.join("runs").join(&names[0]));
    // a point scene runs by itself too
    let out = t.path().join("alone");
    let point = moved.join("points").join(format!("{}.toml", names[1]));
    ok(&["run", s(&point), "-o", s(&out), "-q"]);
    assert_eq!(status(&out), "finished");
}

fn run_names_of_points(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir.join("points"))
        .unwrap()
        .map(|e| e.unwrap().path().file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
