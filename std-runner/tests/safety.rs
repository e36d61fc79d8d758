//! A user's data is never harmed by minicell: a foreign checkpoint is
//! refused before any file is touched, `--force` removes only what a run
//! wrote, one process per directory, signals checkpoint, non-finite states
//! stop with an error, `check` refuses what `run` refuses, and runs killed
//! at random points resume to the same bytes as an uninterrupted run.
#![cfg(unix)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

mod common;
use common::{bin, files_of, ok, run, s, stderr_of};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

/// A small scene with every term, two stages and frames every 3 sweeps.
fn scene(seed: u64, sweeps: u64) -> String {
    format!(
        r#"
seed = {seed}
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
frame_sweeps = 3
snapshot_every = 4
[[stage]]
name = "equilibrate"
sweeps = 30
[[stage]]
name = "shear"
sweeps = {sweeps}
orient = "polarity"
[stage.physics]
shear_rate = 0.02
shear_direction = "against"
"#
    )
}

/// Starts `minicell run` in the background and waits until `rows` frames
/// are written.
fn start_running(sc: &Path, out: &Path, rows: usize) -> Child {
    let child = bin().args(["run", s(sc), "-o", s(out), "-q"]).spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while fs::read_to_string(out.join("observables.csv"))
        .unwrap_or_default()
        .lines()
        .count()
        <= rows
    {
        assert!(Instant::now() < deadline, "the run did not get going");
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

fn signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
}

/// Every output but `summary.json` (which holds wall times).
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files_of(dir).into_iter().filter(|f| f.0 != "summary.json").collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_foreign_checkpoint_is_refused_before_any_file_is_touched() {
    let t = tempfile::tempdir().unwrap();
    let (sa, sb) = (
        write(t.path(), "a.toml", &scene(1, 30)),
        write(t.path(), "b.toml", &scene(2, 30)),
    );
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["run", s(&sa), "-o", s(&a), "-q", "--stop-after", "40"]);
    // b at a later and at an earlier sweep than a
    for stop in ["50", "10"] {
        ok(&["run", s(&sb), "-o", s(&b), "-q", "--stop-after", stop, "--force"]);
        let own = fs::read(a.join("checkpoint")).unwrap();
        fs::copy(b.join("checkpoint"), a.join("checkpoint")).unwrap();
        let before = files_of(&a);
        let o = run(&["resume", s(&a), "-q"]);
        let err = stderr_of(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("comes from another run") && err.contains("nothing was changed"),
            "{err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(files_of(&a) == before, "a refused resume changed files");
        fs::write(a.join("checkpoint"), own).unwrap();
    }
    // a's own files edited by hand: refused, nothing changed
    let csv = a.join("observables.csv");
    let text = fs::read_to_string(&csv).unwrap();
    let edited = text.replacen("0.", "9.", 1);
    fs::write(&csv, &edited).unwrap();
    let o = run(&["resume", s(&a), "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr_of(&o).contains("are not the rows"), "{}", stderr_of(&o));
    assert_eq!(fs::read_to_string(&csv).unwrap(), edited);
    fs::write(&csv, &text).unwrap();
    // the untouched run still resumes and ends as an uninterrupted one
    ok(&["resume", s(&a), "-q"]);
    let c = t.path().join("c");
    ok(&["run", s(&sa), "-o", s(&c), "-q"]);
    assert!(outputs(&a) == outputs(&c));
}

#[test]
fn a_trimmed_csv_is_recoverable_until_the_next_frame() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", &scene(3, 30));
    let a = t.path().join("a");
    ok(&["run", s(&sc), "-o", s(&a), "-q", "--stop-after", "12"]);
    let early = fs::read(a.join("checkpoint")).unwrap();
    ok(&["resume", s(&a), "-q", "--stop-after", "24"]);
    let full = fs::read(a.join("observables.csv")).unwrap();
    // the run's own earlier checkpoint: the CSVs are cut back to it, and
    // the untrimmed copy stays until a frame is written
    fs::write(a.join("checkpoint"), &early).unwrap();
    ok(&["resume", s(&a), "-q", "--stop-after", "12"]);
    let backup = a.join(".observables.csv.before-resume");
    assert_eq!(fs::read(&backup).unwrap(), full);
    assert!(fs::read(a.join("observables.csv")).unwrap().len() < full.len());
    ok(&["resume", s(&a), "-q", "--stop-after", "24"]);
    assert!(!backup.exists(), "the untrimmed copy outlived the next frame");
    assert_eq!(fs::read(a.join("observables.csv")).unwrap(), full);
}

#[test]
fn force_removes_only_what_the_run_wrote_and_refuses_other_directories() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", &scene(4, 6));
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    ok(&["plot", s(&out)]);
    write(&out.join("snapshots"), "my_render.png", "mine");
    write(&out.join("plots"), "fig1.pdf", "mine");
    write(&out, "notes.txt", "mine");
    let frames = fs::read_dir(out.join("snapshots")).unwrap().count();
    ok(&["run", s(&sc), "-o", s(&out), "-q", "--force"]);
    for f in ["snapshots/my_render.png", "plots/fig1.pdf", "notes.txt"] {
        assert_eq!(fs::read_to_string(out.join(f)).unwrap(), "mine", "{f}");
    }
    assert_eq!(fs::read_dir(out.join("snapshots")).unwrap().count(), frames);
    // the plots were the run's (recorded by `plot`): only the user's file is left
    assert_eq!(fs::read_dir(out.join("plots")).unwrap().count(), 1);

    // a directory that never was a minicell run
    let theirs = t.path().join("theirs");
    fs::create_dir_all(theirs.join("snapshots")).unwrap();
    fs::create_dir_all(theirs.join("plots")).unwrap();
    write(&theirs.join("snapshots"), "microscopy_001.tif", "data");
    write(&theirs.join("plots"), "fig1.pdf", "data");
    write(&theirs, "summary.json", "{\"mine\": true}");
    let before = files_of(&theirs);
    let o = run(&["run", s(&sc), "-o", s(&theirs), "-q", "--force"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr_of(&o).contains("holds no minicell run"), "{}", stderr_of(&o));
    assert!(files_of(&theirs) == before);
    assert!(
        !theirs.join(".minicell.lock").exists(),
        "a refused run left a lock file"
    );
}

#[test]
fn one_process_per_directory_and_sigterm_sighup_checkpoint() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", &scene(5, 100_000_000));
    for (sig, code) in [("TERM", 143), ("HUP", 129)] {
        let out = t.path().join(sig);
        let mut child = start_running(&sc, &out, 12);
        let pid = child.id().to_string();
        for args in [
            vec!["run", s(&sc), "-o", s(&out), "-q", "--force"],
            vec!["resume", s(&out), "-q"],
        ] {
            let o = run(&args);
            let err = stderr_of(&o);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(err.contains(&format!("(pid {pid})")) && err.contains("in use"), "{err}");
        }
        signal(&child, sig);
        let st = child.wait().unwrap();
        assert_eq!(st.code(), Some(code), "exit code after SIG{sig}");
        let v = summary(&out);
        assert_eq!(v["status"], "interrupted");
        let n = v["sweeps_done"].as_u64().unwrap();
        // the interrupted run equals one stopped at the same sweep
        let b = t.path().join(format!("{sig}-b"));
        ok(&["run", s(&sc), "-o", s(&b), "-q", "--stop-after", &n.to_string()]);
        assert!(outputs(&out) == outputs(&b), "SIG{sig}: interrupted state differs");
        ok(&["resume", s(&out), "-q", "--stop-after", &(n + 5).to_string()]);
    }
}

#[test]
fn collect_refuses_a_stage_the_sweep_does_not_have() {
    let t = tempfile::tempdir().unwrap();
    let grid = write(
        t.path(),
        "g.toml",
        r#"
seed = 3
seeds = 1
[base]
seed = 1
[base.mesh]
nshell = 3
[base.run]
frame_sweeps = 2
[[base.stage]]
name = "a"
sweeps = 4
[[base.stage]]
name = "b"
sweeps = 4
[[axis]]
key = "physics.bending_rigidity"
values = [10.0, 20.0]
"#,
    );
    let dir = t.path().join("sw");
    ok(&["sweep", s(&grid), "-o", s(&dir), "-q", "--jobs", "1"]);
    ok(&["collect", s(&dir), "--stage", "1"]);
    let good = fs::read(dir.join("sweep.csv")).unwrap();
    let o = run(&["collect", s(&dir), "--stage", "5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr_of(&o).contains("--stage = 5 is out of range (allowed: 0 ..= 1"),
        "{}",
        stderr_of(&o)
    );
    assert_eq!(fs::read(dir.join("sweep.csv")).unwrap(), good);
    let o = run(&["sweep", s(&grid), "-o", s(&dir), "-q", "--jobs", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr_of(&o).contains("--jobs = 0 is out of range"),
        "{}",
        stderr_of(&o)
    );
}

/// `check` and `run` give the same one-line error, and `run` leaves no
/// directory behind.
fn refused_alike(t: &Path, name: &str, text: &str, needle: &str) {
    let sc = write(t, &format!("{name}.toml"), text);
    let c = run(&["check", s(&sc)]);
    let out = t.join(format!("{name}-out"));
    let r = run(&["run", s(&sc), "-o", s(&out), "-q"]);
    let (ce, re) = (stderr_of(&c), stderr_of(&r));
    assert!(!c.status.success() && !r.status.success(), "{name}: {ce} / {re}");
    assert!(ce.contains(needle), "{name}: check said {ce}");
    assert_eq!(ce, re, "{name}: check and run disagree");
    assert_eq!(re.trim_end().lines().count(), 1, "{re}");
    assert!(!out.exists(), "{name}: a failed run left {}", out.display());
}

#[test]
fn check_refuses_what_run_refuses_and_non_finite_states_stop() {
    let t = tempfile::tempdir().unwrap();
    let base = "seed = 1\n[mesh]\nnshell = 4\n[run]\nsweeps = 6\nframe_sweeps = 3\n";
    refused_alike(
        t.path(),
        "no-proteins",
        &format!("{base}[physics]\nactive_force = 1.0\nshear_rate = 0.01\nshear_direction = \"along\"\n"),
        "the mesh has no protein vertices",
    );
    refused_alike(
        t.path(),
        "patches",
        &format!("{base}[proteins]\ncount = 3\nplacement = \"patches\"\npatches = 5\n"),
        "proteins.patches = 5 is out of range (allowed: 1 ..= 3",
    );
    for (key, v) in [("bending_rigidity", "1e300"), ("adhesion_strength", "1e308")] {
        refused_alike(
            t.path(),
            key,
            &format!("{base}[proteins]\ncount = 6\nspontaneous_curvature = 1e200\n[physics]\n{key} = {v}\n"),
            "is not finite",
        );
    }
    // an existing empty directory is left (empty) after such a failure
    let sc = write(
        t.path(),
        "inf.toml",
        &format!("{base}[physics]\nbending_rigidity = 1e300\n[proteins]\ncount = 6\nspontaneous_curvature = 1e200\n"),
    );
    let empty = t.path().join("empty");
    fs::create_dir(&empty).unwrap();
    assert!(!run(&["run", s(&sc), "-o", s(&empty), "-q"]).status.success());
    assert_eq!(fs::read_dir(&empty).unwrap().count(), 0);
}

#[test]
fn leftovers_are_removed_and_resume_without_checkpoint_says_what_to_do() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", &scene(6, 30));
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q", "--stop-after", "20"]);
    write(&out, ".checkpoint.tmp", "half");
    write(&out.join("snapshots"), ".frame_000009.vtu.tmp", "half");
    write(&out.join("snapshots"), "keep.tmp", "mine");
    ok(&["resume", s(&out), "-q", "--stop-after", "21"]);
    assert!(!out.join(".checkpoint.tmp").exists());
    assert!(!out.join("snapshots/.frame_000009.vtu.tmp").exists());
    assert!(out.join("snapshots/keep.tmp").exists());
    fs::remove_file(out.join("checkpoint")).unwrap();
    let o = run(&["resume", s(&out), "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr_of(&o).contains("minicell run SCENE -o") && stderr_of(&o).contains("--force"));
}

/// Kills a run at pseudo-random points with `sig`, resumes it each time, and
/// compares every output with an uninterrupted run of the same scene.
fn survives_kills(sig: &str) {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", &scene(7, 900));
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["run", s(&sc), "-o", s(&a), "-q"]);
    // a fixed LCG: the same kill points in every test run
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (x >> 33) % 120
    };
    let mut kills = 0;
    let mut first = true;
    for _ in 0..40 {
        let args: Vec<&str> = if first {
            vec!["run", s(&sc), "-o", s(&b), "-q", "--force"]
        } else {
            vec!["resume", s(&b), "-q"]
        };
        let mut child = bin().args(&args).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(5 + next()));
        if sig == "KILL" {
            let _ = child.kill();
        } else {
            let _ = Command::new("kill")
                .args([&format!("-{sig}"), &child.id().to_string()])
                .status();
        }
        let st = child.wait().unwrap();
        if st.success() && b.join("checkpoint").exists() && summary(&b)["status"] == "finished" {
            break;
        }
        kills += 1;
        // killed before it wrote its first frame: nothing to resume, start again
        first = !b.join("checkpoint").exists();
    }
    ok(&["resume", s(&b), "-q"]);
    assert!(kills >= 3, "only {kills} kills landed");
    let (fa, fb) = (outputs(&a), outputs(&b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb), "SIG{sig}: different files");
    for ((n, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(x == y, "SIG{sig}: {n} differs after {kills} kills");
    }
}

#[test]
fn runs_killed_with_sigkill_at_random_points_resume_to_the_same_bytes() {
    survives_kills("KILL");
}

#[test]
fn runs_stopped_with_sigterm_at_random_points_resume_to_the_same_bytes() {
    survives_kills("TERM");
}

#[test]
fn a_truncated_snapshot_is_called_truncated() {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "s.toml", &scene(8, 6));
    let out = t.path().join("out");
    ok(&["run", s(&sc), "-o", s(&out), "-q"]);
    let snap = out.join("snapshots/frame_000000.vtu");
    let text = fs::read_to_string(&snap).unwrap();
    let cut = write(t.path(), "cut.vtu", &text[..text.len() / 2]);
    let sc2 = write(
        t.path(),
        "from-cut.toml",
        &format!("seed = 1\n[mesh]\ninput = \"{}\"\n[run]\nsweeps = 2\n", s(&cut)),
    );
    let o = run(&["check", s(&sc2)]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr_of(&o);
    assert!(err.contains("cut.vtu") && err.contains("truncated"), "{err}");
}
