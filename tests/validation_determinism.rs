//! Bit-exact determinism across processes (docs/VALIDATION.md): the same seed gives
//! the same final state — positions to the bit, rings in stored order,
//! bonds, protein labels, counters and energy sums — in two separate
//! processes (this test binary re-invoked as a child), and a different seed
//! gives a different state.
mod common;

use std::process::Command;

use common::state_hash;

use minicell::{builder, VertexOrder};

const CHILD_ENV: &str = "MINICELL_DETERMINISM_CHILD_SEED";

/// Every term, every move type, random vertex order, xy-recentering.
fn fingerprint(seed: u64) -> String {
    let (mut e, mut rng) = common::all_terms_engine(5, 12, 1.0, VertexOrder::Random, seed);
    e.run(300, &mut rng);
    common::fingerprint(&e)
}

/// The child side: does nothing unless the parent set the environment
/// variable, then prints the fingerprint of that seed.
#[test]
fn determinism_child() {
    if let Ok(seed) = std::env::var(CHILD_ENV) {
        println!("FINGERPRINT={}", fingerprint(seed.parse().unwrap()));
    }
}

fn in_child(seed: u64) -> String {
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "determinism_child", "--nocapture", "--test-threads", "1"])
        .env(CHILD_ENV, seed.to_string())
        .output()
        .expect("re-invoking the test binary");
    assert!(
        out.status.success(),
        "child failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    stdout
        .lines()
        .find_map(|l| l.find("FINGERPRINT=").map(|k| l[k + "FINGERPRINT=".len()..].to_owned()))
        .unwrap_or_else(|| panic!("no fingerprint in child output:\n{stdout}"))
}

#[test]
fn same_seed_same_state_across_processes_and_different_seed_differs() {
    let a = in_child(2024);
    let b = in_child(2024);
    let here = fingerprint(2024);
    let c = in_child(2025);
    println!("seed 2024: {a}\nseed 2024: {b}\nin-process: {here}\nseed 2025: {c}");
    assert_eq!(a, b, "two processes with the same seed disagree");
    assert_eq!(a, here, "child and parent process disagree");
    let hash = |s: &str| s.split(' ').next().unwrap().to_owned();
    assert_ne!(hash(&a), hash(&c), "different seeds gave the same state");
    assert_ne!(a, c);
}

/// The state hash sees a one-ulp change of one coordinate and one protein label.
#[test]
fn state_hash_is_sensitive_to_one_ulp() {
    let m = builder::dipyramid(3).unwrap();
    let mut pos: Vec<_> = m.positions().to_vec();
    pos[5].y = f64::from_bits(pos[5].y.to_bits() + 1);
    let mut m2 = m.clone();
    m2.set_positions_unchecked(&pos);
    assert_ne!(state_hash(&m), state_hash(&m2));
    let mut m3 = m.clone();
    m3.set_protein(7, Some(1.0));
    assert_ne!(state_hash(&m), state_hash(&m3));
}
