//! A fixed number of MC sweeps with bending plus one area term, for
//! instruction counts under callgrind (no timing):
//!
//! ```sh
//! cargo build --release -p minicell-area --example area_trials
//! for t in none stretching constraint; do
//!   valgrind --tool=callgrind target/release/examples/area_trials $t 17 20
//! done
//! ```
//!
//! `TERM` is `none` (bending only), `stretching` (bending + the local
//! [`Stretching`]), `constraint` (bending + the global [`AreaConstraint`],
//! priced from its tracked area) or `unused` (bending + both area terms as
//! `None`: what a scene pays for terms it does not set); `NSHELL` sizes the dipyramid (17: N =
//! 1 447, 30: N = 4 502), `SWEEPS` the run. The difference between two
//! runs divided by `SWEEPS` is the cost of the term per sweep.

use minicell_area::{AreaConstraint, Stretching};
use minicell_bending::Bending;
use minicell_core::rand_core::SeedableRng;
use minicell_core::{builder, EnergyTerm, Engine, EngineConfig};
use rand_xoshiro::Xoshiro256PlusPlus;

fn run<T: EnergyTerm>(terms: T, mesh: minicell_core::Mesh, sweeps: u64) {
    let mut e = Engine::new(mesh, terms, EngineConfig::default()).expect("valid start");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12345);
    e.run(sweeps, &mut rng);
    e.check_invariants().expect("invariants");
    println!(
        "N = {}, {} sweeps, vertex acceptance {:.3}, area {:.2}",
        e.mesh().n_vertices(),
        sweeps,
        e.stats().vertex.acceptance(),
        e.mesh().total_area()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: area_trials none|stretching|constraint|unused NSHELL SWEEPS";
    let [term, nshell, sweeps] = args.as_slice() else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let nshell: usize = nshell.parse().expect(usage);
    let sweeps: u64 = sweeps.parse().expect(usage);
    let mesh = builder::dipyramid(nshell).expect("dipyramid");
    let bending = Bending::new(20.0).unwrap();
    let a = mesh.total_area();
    match term.as_str() {
        "none" => run(bending, mesh, sweeps),
        "stretching" => {
            let s = Stretching::at_mean_area_of(1.0, &mesh).unwrap();
            run((bending, s), mesh, sweeps)
        }
        "constraint" => run((bending, AreaConstraint::new(1.0, a).unwrap()), mesh, sweeps),
        "unused" => run((bending, None::<AreaConstraint>, None::<Stretching>), mesh, sweeps),
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    }
}
