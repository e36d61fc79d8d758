//! Helpers shared by the runner's integration tests: spawning the built
//! `minicell` binary and asserting success.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::Path;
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
