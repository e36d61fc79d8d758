//! What the terms beyond the paper's model cost a scene that leaves them
//! out. The runner prices moves with the scene crate's [`Terms`]: the
//! paper's five terms plus `extra: Option<ExtraTerms>` (the seven newer
//! ones). This bench times sweeps of the polar scene (N = 1447, 50
//! proteins, κ = 20, w = 1, F = 2, E_ad = 3) priced by that struct with
//! every newer term absent, against the bare tuple of the five terms that
//! the kernel's own benches use. Both engines start from the same mesh and
//! seed and are checked to run the same trajectory bit for bit before
//! anything is timed, so the two timings differ only by the cost of the
//! absent terms.
//!
//! Run: `cargo bench -p minicell-scene --bench absent_terms` on an idle
//! machine; compare the two `sweep_n1447_polar` lines.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{builder, EnergyTerm, Engine, Mesh};
use minicell_scene::scene;
use minicell_scene::terms::{self, Terms};

type PaperTuple = (
    Option<Bending>,
    Option<Binding>,
    Option<ActiveForce>,
    Option<Adhesion>,
    Option<Shear>,
);

const NSHELL: usize = 17;
const RELAX: u64 = 300;

fn polar_terms() -> Terms {
    let text = "seed = 1\n[mesh]\nnshell = 17\n[run]\nsweeps = 1\n[physics]\nbending_rigidity = 20.0\n\
                binding_energy = 1.0\nactive_force = 2.0\nadhesion_strength = 3.0\nadhesion_cutoff = 1.0\n";
    let mut sc = scene::parse(Path::new("polar.toml"), text).unwrap();
    sc.substrate_height = Some(builder::dipyramid_bottom(NSHELL));
    let t = terms::build(&sc, 0, None).unwrap();
    assert!(t.extra.is_none(), "the polar scene builds none of the newer terms");
    t
}

fn engine<T: EnergyTerm>(mesh: &Mesh, t: T) -> (Engine<T>, Xoshiro256PlusPlus) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    let e = minicell_testkit::warmed_engine(mesh.clone(), t, NSHELL, RELAX, &mut rng);
    (e, rng)
}

fn absent(c: &mut Criterion) {
    let mut mesh = builder::dipyramid(NSHELL).unwrap();
    mesh.place_random_proteins(50, 1.0, &mut Xoshiro256PlusPlus::seed_from_u64(5))
        .unwrap();
    let full = polar_terms();
    let tuple: PaperTuple = (full.bending, full.binding, full.active_force, full.adhesion, full.shear);
    let (mut a, mut ra) = engine(&mesh, tuple);
    let (mut b, mut rb) = engine(&mesh, full);
    assert_eq!(
        a.mesh().positions(),
        b.mesh().positions(),
        "the two term sets must run the same trajectory"
    );
    assert_eq!(a.energy_sum().to_bits(), b.energy_sum().to_bits());
    let mut g = c.benchmark_group("sweep_n1447_polar");
    g.sample_size(30);
    g.bench_function("five_term_tuple", |x| x.iter(|| a.sweep(&mut ra)));
    g.bench_function("scene_terms_newer_absent", |x| x.iter(|| b.sweep(&mut rb)));
    g.finish();
}

// criterion_group! generates an undocumented public function.
#[allow(missing_docs)]
mod group {
    use super::*;
    criterion_group!(benches, absent);
}
criterion_main!(group::benches);
