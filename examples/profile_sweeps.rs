//! Runs sweeps of a chosen scene for profiling:
//! `cargo run --release --example profile_sweeps -- polar 200 [NSHELL] [coherent|interleaved]`.
//!
//! With `coherent` the mesh is renumbered along a Hilbert curve first and
//! every 100 sweeps, and flips visit bonds in storage order (the
//! cache-friendly schedule, `moves.flip_order = "sequential"`,
//! `moves.renumber_every = 100`); `interleaved` renumbers the same way and
//! makes the flips between the vertex trials (`moves.flip_order =
//! "interleaved"`).
use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, Constraints, Engine, EngineConfig, FlipOrder, Isa, MoveParams};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = args.get(1).map(String::as_str).unwrap_or("polar");
    let sweeps: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let nshell: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(17);
    let order = args.get(4).map(String::as_str);
    let interleaved = order == Some("interleaved");
    let coherent = interleaved || order == Some("coherent");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut mesh = builder::dipyramid(nshell).unwrap();
    let z_ad = builder::dipyramid_bottom(nshell);
    let polar = scene == "polar";
    if polar {
        mesh.place_random_proteins(50, 1.0, &mut rng).unwrap();
    }
    let terms = (
        (scene != "none").then(|| Bending::new(20.0).unwrap()),
        polar.then(|| Binding::new(1.0).unwrap()),
        polar.then(|| ActiveForce::new(2.0).unwrap()),
        polar.then(|| Adhesion::new(3.0, z_ad, 1.0).unwrap()),
    );
    let config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        moves: MoveParams {
            flip_order: if interleaved {
                FlipOrder::Interleaved
            } else if coherent {
                FlipOrder::Sequential
            } else {
                FlipOrder::Random
            },
            ..MoveParams::default()
        },
        renumber_every: if coherent { 100 } else { 0 },
        ..EngineConfig::default()
    };
    let mut e = Engine::new(mesh, terms, config).unwrap();
    // `ISA=portable` runs the baseline copy of the trial code (the default
    // is the widest this CPU has, `Engine::isa`).
    if let Ok(name) = std::env::var("ISA") {
        let isa = Isa::from_name(&name).expect("ISA: portable or x86-64-v3");
        e.set_isa(isa).unwrap();
    }
    if coherent {
        e.renumber_spatially();
    }
    let t = std::time::Instant::now();
    e.run(sweeps, &mut rng);
    let dt = t.elapsed().as_secs_f64();
    let s = e.stats();
    println!(
        "{scene} ({}): {:.4} ms/sweep, vertex acc {:.3}, flip acc {:.3} (invalid {:.3}), energy sum {:e}",
        e.isa(),
        1e3 * dt / sweeps as f64,
        s.vertex.acceptance(),
        s.flip.acceptance(),
        s.flip.invalid as f64 / s.flip.attempted as f64,
        e.energy_sum()
    );
}
