//! The acceptance-identity test system, shared by
//! `tests/validation_identity.rs` and `examples/explore_identity.rs`: a
//! term wrapper with a deliberately wrong local price, the dipyramid on the
//! substrate with bending, binding and adhesion (and optional work terms),
//! the engine's symmetric proposal and the one-line report.

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{
    builder, vec3, BondFlip, Constraints, Delta, EnergyTerm, Engine, EngineConfig, Mesh, ProteinExchange, Requirements,
    Vec3, VertexMove,
};

use super::IdentityResult;

/// Multiplies the *local* price of `inner` by `vertex` / `flip` / `exchange`
/// while its `total()` stays correct: a deliberately wrong local delta.
#[derive(Clone)]
pub struct Scaled<T> {
    pub inner: T,
    pub vertex: f64,
    pub flip: f64,
    pub exchange: f64,
}

pub fn scale(d: Delta, f: f64) -> Delta {
    Delta {
        energy: d.energy * f,
        work: d.work * f,
    }
}

impl<T: EnergyTerm> EnergyTerm for Scaled<T> {
    fn name(&self) -> &'static str {
        "scaled"
    }
    fn requirements(&self) -> Requirements {
        self.inner.requirements()
    }
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        scale(self.inner.vertex_move(mesh, mv), self.vertex)
    }
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        scale(self.inner.bond_flip(mesh, flip), self.flip)
    }
    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        scale(self.inner.protein_exchange(mesh, ex), self.exchange)
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        self.inner.total(mesh)
    }
}

pub fn exact<T>(t: T) -> Scaled<T> {
    Scaled {
        inner: t,
        vertex: 1.0,
        flip: 1.0,
        exchange: 1.0,
    }
}

/// The test system: dipyramid(`nshell`) on the substrate, a fraction of
/// protein vertices, bending + binding + adhesion (+ optional work terms).
pub struct Setup {
    pub nshell: usize,
    pub kappa: f64,
    pub proteins: usize,
    pub step: f64,
    pub active_force: f64,
    pub shear: f64,
    pub c0: f64,
}

pub type Terms = (
    Scaled<Bending>,
    Scaled<Binding>,
    Adhesion,
    Option<ActiveForce>,
    Option<Shear>,
);

pub fn build(
    s: &Setup,
    bending: Scaled<Bending>,
    binding: Scaled<Binding>,
    seed: u64,
) -> (Engine<Terms>, Xoshiro256PlusPlus) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut mesh = builder::dipyramid(s.nshell).unwrap();
    mesh.place_random_proteins(s.proteins, s.c0, &mut rng).unwrap();
    let z_ad = builder::dipyramid_bottom(s.nshell);
    let terms = (
        bending,
        binding,
        Adhesion::new(1.0, z_ad, 1.0).unwrap(),
        (s.active_force > 0.0).then(|| ActiveForce::new(s.active_force).unwrap()),
        (s.shear > 0.0).then(|| Shear::new(s.shear, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap()),
    );
    let mut config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    config.moves.step_size = s.step;
    config.moves.exchanges_per_vertex = 1.0;
    (Engine::new(mesh, terms, config).unwrap(), rng)
}

/// The engine's own symmetric proposal.
pub fn symmetric(e: &Engine<Terms>, _i: usize, rng: &mut Xoshiro256PlusPlus) -> Vec3 {
    e.propose_displacement(rng)
}

pub fn report(tag: &str, r: &IdentityResult) {
    println!(
        "{tag}: <e^-dE>_valid = {:.4}, excess {:+.5} +- {:.5} (z = {:+.2}, inefficiency {:.2}), bounded {:+.5} +- {:.5} (z = {:+.2}), h {:+.5} +- {:.5} (z = {:+.2}), \
         valid {:.3} of proposals, n_valid {:.0}, acceptance {:.4} vs 2P(<0)+P(0) {:.4}",
        r.ratio,
        r.excess.mean,
        r.excess.err,
        r.z(),
        r.excess.inefficiency(),
        r.bounded.mean,
        r.bounded.err,
        r.z_bounded(),
        r.symmetric.mean,
        r.symmetric.err,
        r.z_symmetric(),
        r.valid_fraction,
        r.n_valid,
        r.acceptance,
        r.crooks_acceptance
    );
}
