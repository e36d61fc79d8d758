//! Helpers shared by the runner's integration tests: spawning the built
//! `minicell` binary and asserting success.
#![allow(dead_code)] // each test crate uses its own subset

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A command for the built `minicell` binary.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_minicell"))
}

/// Runs `minicell ARGS` and returns its output.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("spawn minicell")
}

/// Runs `minicell ARGS` and asserts it succeeded.
pub fn ok(args: &[&str]) -> Output {
    let o = run(args);
    assert!(
        o.status.success(),
        "minicell {args:?} failed: {}\n{}",
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
    o
}

/// A path as `&str` (test paths are UTF-8).
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every file under `dir` (relative path, bytes), sorted; the lock file is
/// left out (it holds the pid of the last process).
pub fn files_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                if !rel.ends_with(".minicell.lock") {
                    out.push((rel, std::fs::read(&p).unwrap()));
                }
            }
        }
    }
    out.sort();
    out
}

/// The stderr of a finished command as text.
pub fn stderr_of(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

/// Runs `minicell run` on `scene_text` into an existing directory holding a
/// sentinel file (with --force, so only the input error can stop it) and
/// checks the error line and that the directory is untouched.
pub fn bad_scene(scene_text: &str, must_contain: &[&str]) {
    let t = tempfile::tempdir().unwrap();
    let sc = write(t.path(), "bad.toml", scene_text);
    let out = t.path().join("out");
    fs::create_dir(&out).unwrap();
    write(&out, "keep.txt", "precious");
    let o = run(&["run", s(&sc), "-o", s(&out), "-q", "--force"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains("bad.toml"), "no file name: {err}");
    for m in must_contain {
        assert!(err.contains(m), "missing `{m}` in: {err}");
    }
    let left: Vec<_> = fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["keep.txt"], "the output directory was touched");
    assert_eq!(fs::read_to_string(out.join("keep.txt")).unwrap(), "precious");
    // check reports the same error
    let c = run(&["check", s(&sc)]);
    assert_eq!(c.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&c.stderr), err);
}
