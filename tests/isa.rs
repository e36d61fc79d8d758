//! The two copies of the trial code (`Isa::Portable` and, on CPUs that
//! have it, `Isa::X86_64V3`; core/src/engine/isa.rs) make the same moves
//! bit for bit: every schedule, flip order and vertex order, single trials
//! driven by a host, and a saved state resumed on the other copy. The
//! negative control shows that the comparison sees a one-ulp change.

mod common;

use common::fingerprint;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{vec3, EnergyTerm, Engine, FlipOrder, Isa, Schedule, VertexOrder};

/// Both copies, or `None` (with a note) where this CPU has only one.
fn wide() -> Option<Isa> {
    if Isa::X86_64V3.supported() {
        Some(Isa::X86_64V3)
    } else {
        eprintln!("this CPU lacks x86-64-v3: only the portable copy exists here, nothing to compare");
        None
    }
}

fn polar(order: VertexOrder, seed: u64) -> (Engine<impl EnergyTerm + Clone>, Xoshiro256PlusPlus) {
    common::all_terms_engine(6, 12, 3.0, order, seed)
}

/// Runs `sweeps` on a copy of `e` pinned to `isa`; the fingerprint, the
/// state and the stream's next draw.
fn run_on<T: EnergyTerm + Clone>(
    e: &Engine<T>,
    rng: &Xoshiro256PlusPlus,
    isa: Isa,
    sweeps: u64,
) -> (String, minicell::EngineState, u64) {
    let (mut e, mut rng) = (e.clone(), rng.clone());
    e.set_isa(isa).unwrap();
    assert_eq!(e.isa(), isa);
    e.run(sweeps, &mut rng);
    e.check_invariants().unwrap();
    (fingerprint(&e), e.state(), minicell::rand_core::Rng::next_u64(&mut rng))
}

#[test]
fn an_engine_starts_on_the_widest_set_this_cpu_has() {
    let (e, _) = polar(VertexOrder::Sequential, 1);
    assert_eq!(e.isa(), Isa::best());
    assert!(Isa::Portable.supported());
    assert_eq!(Isa::best() == Isa::X86_64V3, Isa::X86_64V3.supported());
}

#[test]
fn both_copies_make_the_same_moves_on_every_schedule() {
    let Some(wide) = wide() else { return };
    let cases = [
        (
            "random bonds",
            FlipOrder::Random,
            VertexOrder::Sequential,
            Schedule::Serial,
        ),
        (
            "bonds in storage order",
            FlipOrder::Sequential,
            VertexOrder::Sequential,
            Schedule::Serial,
        ),
        (
            "interleaved flips",
            FlipOrder::Interleaved,
            VertexOrder::Sequential,
            Schedule::Serial,
        ),
        (
            "random vertices",
            FlipOrder::Random,
            VertexOrder::Random,
            Schedule::Serial,
        ),
        (
            "checkerboard",
            FlipOrder::Random,
            VertexOrder::Sequential,
            Schedule::Checkerboard,
        ),
    ];
    for (what, flips, order, schedule) in cases {
        let (mut e, rng) = polar(order, 7);
        let mut m = e.config().moves;
        m.flip_order = flips;
        m.schedule = schedule;
        e.set_moves(m).unwrap();
        let a = run_on(&e, &rng, Isa::Portable, 120);
        let b = run_on(&e, &rng, wide, 120);
        assert_eq!(a.0, b.0, "{what}: fingerprints");
        assert_eq!(a.1, b.1, "{what}: states");
        assert_eq!(a.2, b.2, "{what}: next draw of the stream");
        assert_eq!(a.1.sweeps, 120, "{what}: the run ran");
    }
}

#[test]
fn single_trials_and_a_resumed_state_agree_across_copies() {
    let Some(wide) = wide() else { return };
    let (e, rng) = polar(VertexOrder::Sequential, 3);
    // Host-driven trials: the public entry points dispatch on the set too.
    let drive = |isa: Isa| {
        let (mut e, mut rng) = (e.clone(), rng.clone());
        e.set_isa(isa).unwrap();
        let n = e.mesh().n_vertices();
        for k in 0..4000 {
            let d = e.propose_displacement(&mut rng);
            e.try_vertex_move(k % n, d, &mut rng);
            e.try_flip(k * 7 % e.mesh().n_bonds(), &mut rng);
        }
        fingerprint(&e)
    };
    assert_eq!(drive(Isa::Portable), drive(wide));
    // 60 sweeps on one copy, saved mid-way between re-sums, 60 more on the
    // other: the uninterrupted run on either.
    let whole = run_on(&e, &rng, Isa::Portable, 120);
    let (mut half, mut r) = (e.clone(), rng.clone());
    half.set_isa(wide).unwrap();
    half.run(60, &mut r);
    let mut resumed = Engine::from_state(half.state(), half.terms().clone()).unwrap();
    resumed.set_isa(Isa::Portable).unwrap();
    resumed.run(60, &mut r);
    assert_eq!(whole.0, fingerprint(&resumed));
    assert_eq!(whole.1, resumed.state());
}

/// Negative control: a state one ulp away in one coordinate is told apart
/// by the same comparison, at the start and after the sweeps.
#[test]
fn the_comparison_sees_a_one_ulp_change() {
    let (e, rng) = polar(VertexOrder::Sequential, 7);
    let mut nudged = e.clone();
    let x = nudged.mesh().positions()[5].x;
    assert!(nudged.apply_vertex_move(5, vec3(next_up(x) - x, 0.0, 0.0)));
    assert_ne!(nudged.mesh().positions()[5].x.to_bits(), x.to_bits());
    assert_ne!(fingerprint(&e), fingerprint(&nudged));
    let isa = Isa::best();
    let a = run_on(&e, &rng, isa, 120);
    let b = run_on(&nudged, &rng, isa, 120);
    assert_ne!(a.0, b.0);
    assert_ne!(a.1, b.1);
}

/// The next float above `x` (`f64::next_up` needs Rust 1.86; the
/// workspace's floor is 1.85).
fn next_up(x: f64) -> f64 {
    if x >= 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}
