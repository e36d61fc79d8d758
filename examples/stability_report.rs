//! Runs the stability matrix (docs/STABILITY.md, `tests/common_stability`) for the
//! long sweep counts and prints the table of `docs/STABILITY.md` as
//! Markdown on stdout (one summary line per case on stderr):
//!
//! ```text
//! cargo run --release --example stability_report              # long runs
//! cargo run --release --example stability_report -- --quick   # CI sweep counts
//! cargo run --release --example stability_report -- 2000 kappa_1000 f_20
//! ```
//!
//! A number sets the sweeps of every case (capped at the case's long count
//! for the 98 002-vertex mesh); further arguments select cases by name.

#[path = "../tests/common_stability/mod.rs"]
mod common_stability;

use common_stability::{markdown_table, matrix, run_case};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let sweeps: Option<u64> = args.iter().find_map(|a| a.parse().ok());
    let names: Vec<&String> = args
        .iter()
        .filter(|a| *a != "--quick" && a.parse::<u64>().is_err())
        .collect();
    let mut reports = Vec::new();
    let mut failed = 0;
    for c in matrix() {
        if !names.is_empty() && !names.iter().any(|n| **n == c.name) {
            continue;
        }
        let n = if quick {
            c.sweeps
        } else {
            match sweeps {
                Some(s) if c.nshell > 50 => s.min(c.long_sweeps),
                Some(s) => s,
                None => c.long_sweeps,
            }
        };
        let r = run_case(&c, n, (n / 50).max(1), 7);
        eprintln!("{}", r.summary());
        for p in &r.problems {
            eprintln!("    PROBLEM {p}");
        }
        failed += usize::from(!r.problems.is_empty());
        reports.push(r);
    }
    print!("{}", markdown_table(&reports));
    if failed > 0 {
        eprintln!("{failed} case(s) failed a check");
        std::process::exit(1);
    }
}
