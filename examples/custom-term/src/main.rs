//! A few hundred sweeps of a vesicle with bending (the `minicell-bending`
//! plugin) plus the two user-written terms of this crate, printing the
//! energies as they go.

use minicell_bending::Bending;
use minicell_core::rand_core::SeedableRng;
use minicell_core::{builder, EnergyTerm, Engine, EngineConfig};
use minicell_custom_term::{PressureVolume, SurfaceTension};
use rand_xoshiro::Xoshiro256PlusPlus;

fn main() {
    let mesh = builder::dipyramid(8).expect("mesh"); // 322 vertices
    let terms = (
        Bending::new(20.0).expect("κ"),
        PressureVolume::new(0.2).expect("ΔP"),
        SurfaceTension::new(0.5).expect("σ"),
    );
    let mut engine = Engine::new(mesh, terms, EngineConfig::default()).expect("engine");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);

    let start: f64 = engine.terms().total(engine.mesh()).expect("conservative terms");
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}",
        "sweep", "W_b", "-ΔP·V", "σ·A", "V", "A", "acc"
    );
    for block in 0..=6 {
        if block > 0 {
            engine.run(50, &mut rng);
        }
        let m = engine.mesh();
        let mut e = Vec::new();
        engine.terms().for_each_total(m, &mut |_, x| e.push(x));
        println!(
            "{:>6} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>8.3}",
            engine.sweeps(),
            e[0],
            e[1],
            e[2],
            m.volume(),
            m.total_area(),
            engine.stats().vertex.acceptance()
        );
    }
    let now: f64 = engine.terms().total(engine.mesh()).expect("conservative terms");
    println!(
        "running sum of accepted deltas {:.9} vs total(now) − total(start) {:.9}",
        engine.energy_sum(),
        now - start
    );
    engine.check_invariants().expect("invariants");
}
