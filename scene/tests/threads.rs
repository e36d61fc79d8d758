//! Checkerboard sweeps on 1, 2, 4 and 16 threads give the same trajectory,
//! bit for bit, as one thread without a pool ([`Threads`], MODEL.md §4.5).
use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{builder, vec3, Constraints, EnergyTerm, Engine, EngineConfig, Schedule};
use minicell_scene::parallel::Threads;

/// The paper's five terms on a 722-vertex dipyramid with 60 proteins,
/// exchanges on, re-centred every 7 sweeps: a few dozen cubes per sweep.
fn engine(seed: u64) -> (Engine<impl EnergyTerm + Clone + Send + Sync>, Xoshiro256PlusPlus) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut mesh = builder::dipyramid(12).unwrap();
    mesh.place_random_proteins(60, 1.0, &mut rng).unwrap();
    let z_ad = builder::dipyramid_bottom(12);
    let terms = (
        Bending::new(20.0).unwrap(),
        Binding::new(1.0).unwrap(),
        ActiveForce::new(2.0).unwrap(),
        Adhesion::new(1.0, z_ad, 1.0).unwrap(),
        Shear::new(0.01, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap(),
    );
    let mut config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        recenter_xy_every: 7,
        ..EngineConfig::default()
    };
    config.moves.schedule = Schedule::Checkerboard;
    config.moves.exchanges_per_vertex = 0.5;
    (Engine::new(mesh, terms, config).unwrap(), rng)
}

/// Everything a run leaves, printed exactly (`{:?}` of an `f64` is its
/// shortest round-trip form), and the main stream's next draw.
fn fingerprint<T: EnergyTerm>(e: &Engine<T>, rng: &mut Xoshiro256PlusPlus) -> String {
    use minicell::rand_core::Rng;
    format!(
        "{:?} {:?} {:?} {}",
        e.state(),
        e.energy_sum(),
        e.work_sum(),
        rng.next_u64()
    )
}

#[test]
fn any_thread_count_gives_the_one_thread_trajectory() {
    let (mut alone, mut rng) = engine(3);
    alone.run(25, &mut rng);
    let want = fingerprint(&alone, &mut rng);
    for threads in [1, 2, 4, 16] {
        let (mut e, mut rng) = engine(3);
        let mut pool = Threads::new(threads);
        assert_eq!(pool.threads(), threads);
        // two calls: the copies are taken afresh at each
        pool.run(&mut e, 10, &mut rng);
        pool.run(&mut e, 15, &mut rng);
        e.check_invariants().unwrap();
        assert!(fingerprint(&e, &mut rng) == want, "{threads} threads differ from one");
    }
}

#[test]
fn the_serial_schedule_ignores_the_pool() {
    let (mut a, mut rng_a) = engine(4);
    let mut m = a.config().moves;
    m.schedule = Schedule::Serial;
    a.set_moves(m).unwrap();
    let (mut b, mut rng_b) = (a.clone(), rng_a.clone());
    a.run(5, &mut rng_a);
    Threads::new(2).run(&mut b, 5, &mut rng_b);
    assert!(fingerprint(&a, &mut rng_a) == fingerprint(&b, &mut rng_b));
}

/// `run_while` asks after every sweep, stops when told, and leaves the
/// engine where one thread stopping at the same sweep leaves it.
#[test]
fn run_while_asks_after_every_sweep_and_stops_when_told() {
    for threads in [1, 2] {
        let (mut e, mut rng) = engine(5);
        let mut asked = Vec::new();
        let done = Threads::new(threads).run_while(&mut e, 10, &mut rng, |e| {
            asked.push(e.sweeps());
            e.sweeps() < 4
        });
        assert_eq!(done, 4, "{threads} threads");
        assert_eq!(asked, [1, 2, 3, 4], "{threads} threads");
        let (mut alone, mut rng_alone) = engine(5);
        alone.run(4, &mut rng_alone);
        assert!(fingerprint(&e, &mut rng) == fingerprint(&alone, &mut rng_alone));
        let mut asked = 0;
        let done = Threads::new(threads).run_while(&mut e, 3, &mut rng, |_| {
            asked += 1;
            true
        });
        assert_eq!((done, asked), (3, 3), "{threads} threads");
    }
}
