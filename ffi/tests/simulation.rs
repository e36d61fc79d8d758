//! The Rust side of the embedding API: `Simulation` against a hand-built
//! engine, checkpoints, the setters' all-or-nothing behaviour, host terms.

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, Constraints, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Requirements, VertexMove};
use minicell_ffi::{Params, Simulation, Status};

fn small() -> Params {
    Params {
        nshell: 5,
        n_proteins: 6,
        seed: 11,
        ..Params::default()
    }
}

#[test]
fn simulation_is_the_engine_a_rust_user_would_build() {
    let p = small();
    let mut sim = Simulation::new(&p).unwrap();
    sim.step(25);

    // The same scene by hand: same stream for placement and moves, same term order.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
    let mut mesh = builder::dipyramid(5).unwrap();
    mesh.place_random_proteins(6, 1.0, &mut rng).unwrap();
    let z = builder::dipyramid_bottom(5);
    let terms = (
        Some(Bending::new(20.0).unwrap()),
        Some(Binding::new(1.0).unwrap()),
        Some(ActiveForce::new(2.0).unwrap()),
        Some(Adhesion::new(3.0, z, 1.0).unwrap()),
    );
    let config = EngineConfig {
        constraints: Constraints {
            wall: Some(z),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    let mut engine = Engine::new(mesh, terms, config).unwrap();
    engine.run(25, &mut rng);
    assert_eq!(sim.mesh().positions(), engine.mesh().positions());
    assert_eq!(sim.params().substrate_height, z);
}

#[test]
fn checkpoint_continues_bit_identically() {
    let mut a = Simulation::new(&small()).unwrap();
    a.step(10);
    a.set_shear(0.01, 0.0, [1.0, 1.0]).unwrap();
    let json = a.save_state().unwrap();
    let mut b = Simulation::from_checkpoint(&json).unwrap();
    assert_eq!(a.params(), b.params());
    a.step(15);
    b.step(15);
    assert!(a.mesh().same_state(b.mesh()));
    assert_eq!(a.observables(), b.observables());

    let broken = json.replace("minicell-ffi checkpoint", "something else");
    let e = Simulation::from_checkpoint(&broken).err().unwrap();
    assert_eq!(e.status, Status::Checkpoint);
    assert!(e.message.contains("format"), "{}", e.message);
}

#[test]
fn substrate_moves_with_wall_adhesion_and_shear() {
    let mut sim = Simulation::new(&small()).unwrap();
    sim.set_shear(0.01, 0.0, [1.0, 0.0]).unwrap();
    let before = sim.observables();
    // raising the plane above the lowest vertex is refused and changes nothing
    let e = sim.set_substrate(before.min_z + 0.1).unwrap_err();
    assert_eq!(e.status, Status::Constraint);
    assert_eq!(sim.observables(), before);
    // lowering it detaches the vesicle and weakens the shear at every height
    sim.set_substrate(before.substrate_height - 2.0).unwrap();
    let after = sim.observables();
    assert_eq!(after.substrate_height, before.substrate_height - 2.0);
    assert_eq!(after.adhered_count, 0);
    assert_eq!(after.adhesion_energy, 0.0);
    assert!(after.shear_force[0] > before.shear_force[0]); // a (z − z_ad) grew by 2a
    assert_eq!(sim.engine().config().constraints.wall, Some(after.substrate_height));
    sim.step(5);
    assert!(sim.check_invariants().is_ok());
}

#[test]
fn setters_switch_terms_on_and_off() {
    let mut sim = Simulation::new(&small()).unwrap();
    assert!(sim.engine().terms().4.is_none()); // no shear by default
    sim.set_shear(0.01, 0.0, [0.0, -1.0]).unwrap();
    assert!(sim.engine().terms().4.is_some());
    sim.set_shear(0.0, 0.0, [0.0, -1.0]).unwrap();
    assert!(sim.engine().terms().4.is_none());
    sim.set_active_force(0.0).unwrap();
    assert!(sim.engine().terms().2.is_none());
    assert_eq!(sim.observables().active_force, [0.0; 3]);
    assert_eq!(sim.set_active_force(-1.0).unwrap_err().status, Status::InvalidArgument);
    sim.set_adhesion(0.0, 1.0).unwrap();
    assert!(sim.engine().terms().3.is_none());
    assert!(sim.observables().adhered_count > 0); // still counted
    assert_eq!(sim.set_step_size(f64::NAN).unwrap_err().status, Status::InvalidArgument);
    sim.set_step_size(0.1).unwrap();
    assert_eq!(sim.engine().config().moves.step_size, 0.1);
}

#[test]
fn protein_flags_round_trip_keeps_the_run() {
    let mut sim = Simulation::new(&small()).unwrap();
    sim.step(5);
    let stats = *sim.engine().stats();
    let mut flags = sim.mesh().protein_flags().to_vec();
    flags.iter_mut().take(10).for_each(|f| *f = true);
    let n = flags.iter().filter(|&&f| f).count();
    sim.set_protein_flags(&flags).unwrap();
    assert_eq!(sim.mesh().n_proteins(), n);
    assert_eq!(sim.params().n_proteins as usize, n);
    assert_eq!(sim.mesh().spontaneous_curvature(0), 1.0);
    assert_eq!(sim.engine().sweeps(), 5);
    assert_eq!(*sim.engine().stats(), stats);
    assert!(sim.engine().terms().0.is_some()); // the terms survived the rebuild
    sim.step(5);
    assert!(sim.check_invariants().is_ok());
}

/// A host-defined term: a harmonic trap pulling every vertex towards x = 0.
struct Trap {
    k: f64,
}

impl EnergyTerm for Trap {
    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let (a, b) = (mv.old_position.x, mv.new_position.x);
        Delta::energy(0.5 * self.k * (b * b - a * a))
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(mesh.positions().iter().map(|p| 0.5 * self.k * p.x * p.x).sum())
    }
}

#[test]
fn a_rust_host_term_takes_part() {
    let mut sim = Simulation::new(&small()).unwrap();
    sim.set_external_term(Some(Box::new(Trap { k: 0.5 })));
    sim.step(10);
    let o = sim.observables();
    let direct: f64 = sim.mesh().positions().iter().map(|p| 0.25 * p.x * p.x).sum();
    assert!((o.external_energy - direct).abs() < 1e-9);
    assert!((o.total_energy - (o.bending_energy + o.binding_energy + o.adhesion_energy + direct)).abs() < 1e-9);
    sim.set_external_term(None);
    assert_eq!(sim.observables().external_energy, 0.0);
}

#[test]
fn vertex_fields_have_the_documented_shapes() {
    use minicell_ffi::params::*;
    let sim = Simulation::new(&small()).unwrap();
    let n = sim.mesh().n_vertices();
    for (field, width) in [
        (MINICELL_FIELD_NORMAL, 3),
        (MINICELL_FIELD_AREA, 1),
        (MINICELL_FIELD_CURVATURE, 1),
        (MINICELL_FIELD_SPONTANEOUS_CURVATURE, 1),
        (MINICELL_FIELD_ACTIVE_FORCE, 3),
        (MINICELL_FIELD_SHEAR_FORCE, 3),
    ] {
        assert_eq!(Simulation::field_width(field).unwrap(), width);
        let mut buf = vec![f64::NAN; width * n];
        sim.write_vertex_field(field, &mut buf).unwrap();
        assert!(buf.iter().all(|x| x.is_finite()));
    }
    let mut c = vec![0.0; n];
    sim.write_vertex_field(MINICELL_FIELD_SPONTANEOUS_CURVATURE, &mut c)
        .unwrap();
    assert_eq!(c.iter().filter(|&&x| x == 1.0).count(), 6);
    let mut f = vec![0.0; 3 * n];
    sim.write_vertex_field(MINICELL_FIELD_ACTIVE_FORCE, &mut f).unwrap();
    let total = sim.observables().active_force;
    for k in 0..3 {
        let s: f64 = (0..n).map(|i| f[3 * i + k]).sum();
        assert!((s - total[k]).abs() < 1e-9);
    }
}

#[test]
fn engines_with_send_terms_can_move_to_other_threads() {
    // docs/EMBEDDING.md promises this for hosts that run one vesicle per thread.
    fn assert_send<T: Send>() {}
    assert_send::<Engine<(Bending, Binding, ActiveForce, Adhesion, Option<minicell::shear::Shear>)>>();
    assert_send::<Xoshiro256PlusPlus>();
}
