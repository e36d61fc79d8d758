//! Relaxation of the term-free (κ = 0) triangulation, the exploration
//! behind `tests/validation_flips.rs` (docs/VALIDATION.md §4): from each of
//! the test's two starts — A, the dipyramid, and B, the dipyramid scrambled
//! by a flip-only "rich get richer" term — it runs 20 000 sweeps with no
//! terms (every valid move accepted, seed 5) and prints one line per start:
//! the time per sweep, then every 500 sweeps `SWEEPS:D3/D9+/V`, the number
//! of degree-3 vertices, the number of degree 9–12 vertices and the reduced
//! volume V/A^{3/2}. It checks nothing; it is how the test's vesicle size
//! and equilibration length were chosen.
//!
//! ```text
//! cargo run --release --example explore_flips          # nshell 3 (N = 47), as the test
//! cargo run --release --example explore_flips -- 6     # nshell 6 (N = 182)
//! ```
//!
//! The optional argument is the dipyramid's `nshell` (N = 5 nshell² + 2).
#[path = "../tests/common/mod.rs"]
mod common;

use common::degree_histogram;
use common::flips::{start_a, start_b};
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, Engine, EngineConfig};

fn main() {
    let nshell: usize = match std::env::args().nth(1) {
        None => 3,
        Some(a) => a.parse().unwrap_or_else(|_| {
            eprintln!("explore_flips: nshell must be a whole number >= 1, got {a:?}");
            std::process::exit(2)
        }),
    };
    if let Err(e) = builder::dipyramid(nshell) {
        eprintln!("explore_flips: nshell = {nshell}: {e}");
        std::process::exit(2)
    }
    // the test's starts, for this nshell
    let (start_a, start_b) = (start_a(nshell), start_b(nshell));
    for (name, m) in [("A", start_a), ("B", start_b)] {
        let mut e = Engine::new(m, (), EngineConfig::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let t = std::time::Instant::now();
        let mut line = String::new();
        for s in 0..40 {
            e.run(500, &mut rng);
            let h = degree_histogram(e.mesh());
            line += &format!(
                " {}:{:.0}/{:.0}/{:.2}",
                (s + 1) * 500,
                h[3],
                h[9] + h[10] + h[11] + h[12],
                e.mesh().volume() / e.mesh().total_area().powf(1.5)
            );
        }
        println!("{name}: {:.3} ms/sweep {line}", t.elapsed().as_secs_f64() / 20.0);
    }
}
