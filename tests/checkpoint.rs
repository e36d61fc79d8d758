//! Checkpoint round trip: "run N, save, restore, run M" equals "run N+M"
//! bit for bit, with the RNG state inside the checkpoint.

mod common;

use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, Engine, EngineState, VertexOrder};

fn polar_engine(nshell: usize, seed: u64) -> (Engine<impl minicell::EnergyTerm + Clone>, Xoshiro256PlusPlus) {
    let n = builder::dipyramid_vertex_count(nshell);
    common::all_terms_engine(nshell, n / 29, 3.0, VertexOrder::Sequential, seed)
}

#[test]
fn resumed_run_equals_uninterrupted_run_bit_for_bit() {
    let (mut a, mut rng_a) = polar_engine(8, 99);
    a.run(50, &mut rng_a);

    let (mut b, mut rng_b) = polar_engine(8, 99);
    b.run(20, &mut rng_b);
    let saved = serde_json::to_string(&(b.state(), &rng_b)).unwrap();
    let terms = b.terms().clone();
    drop(b);
    let (state, mut rng_c): (EngineState, Xoshiro256PlusPlus) = serde_json::from_str(&saved).unwrap();
    let mut c = Engine::from_state(state, terms).unwrap();
    c.run(30, &mut rng_c);

    assert_eq!(a.sweeps(), c.sweeps());
    assert_eq!(a.stats(), c.stats());
    assert_eq!(a.energy_sum().to_bits(), c.energy_sum().to_bits());
    assert_eq!(a.work_sum().to_bits(), c.work_sum().to_bits());
    assert_eq!(a.state(), c.state());
    assert!(a.mesh().same_state(c.mesh()));
    assert_eq!(rng_a, rng_c);
}

#[test]
fn a_corrupted_checkpoint_is_refused() {
    let (b, _) = polar_engine(4, 1);
    let mut state = b.state();
    state.mesh.rings[3].nb.swap(0, 1);
    assert!(Engine::from_state(state, b.terms().clone()).is_err());
    let mut state = b.state();
    state.mesh.positions[0] = [0.0, 0.0, 0.0];
    state.mesh.positions[1] = [0.0, 0.0, 0.0];
    assert!(Engine::from_state(state, b.terms().clone()).is_err());
}
