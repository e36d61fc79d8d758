//! # embed-driver: a host simulator that owns its time loop
//!
//! The pattern of embedding minicell in another simulator, through the
//! plain Rust API (the C ABI in `ffi/` does the same for C and C++ hosts):
//!
//! * the **host** owns time: it advances its own state by `dt` per step;
//! * between its steps it **advances minicell** by a few Monte Carlo sweeps
//!   ([`Engine::run`]);
//! * between steps it **moves the substrate** (a plate that oscillates,
//!   never cutting the vesicle: [`Engine::set_wall`] plus new adhesion and
//!   shear terms at the new height) and **changes the shear** (a flow that
//!   ramps up and turns, through [`Engine::with_terms_mut`]);
//! * it adds **its own external field** as a term defined in this crate
//!   ([`Gravity`], an [`EnergyTerm`]) composed with the five model terms.
//!
//! ```text
//! cargo run --release -p minicell-embed-driver -- [host_steps] [sweeps_per_step] [nshell]
//! ```
//!
//! `docs/EMBEDDING.md` walks through this file.

use core::error::Error;
use core::f64::consts::PI;

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{builder, vec3, Constraints, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Requirements, VertexMove};

// ANCHOR: gravity
/// The host's external field: uniform gravity `U = g Σ_i z_i` (`g` in
/// `k_BT/l_min` per vertex; positive pulls down). A term defined outside
/// minicell, priced from the moved vertex's heights only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gravity {
    /// Weight per vertex.
    pub g: f64,
}

impl EnergyTerm for Gravity {
    fn name(&self) -> &'static str {
        "gravity"
    }
    fn requirements(&self) -> Requirements {
        Requirements::NONE // positions only: no patch geometry, flips unaffected
    }
    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        Delta::energy(self.g * (mv.new_position.z - mv.old_position.z))
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(self.g * mesh.positions().iter().map(|p| p.z).sum::<f64>())
    }
}
// ANCHOR_END: gravity

/// The terms: the five model terms (shear optional: off until the flow
/// starts) plus the host's field.
pub type Terms = (Bending, Binding, ActiveForce, Adhesion, Option<Shear>, Gravity);

/// The host's settings.
#[derive(Clone, Copy, Debug)]
pub struct HostConfig {
    /// Host time steps.
    pub steps: usize,
    /// Monte Carlo sweeps per host step.
    pub sweeps_per_step: u64,
    /// Vesicle size (`N = 5 nshell² + 2`).
    pub nshell: usize,
    /// Host time step.
    pub dt: f64,
    /// Final shear gradient `a`, reached after `ramp_time`.
    pub shear_max: f64,
    /// Time over which the shear ramps up linearly.
    pub ramp_time: f64,
    /// Angular velocity of the flow direction (radians per unit time).
    pub flow_turn_rate: f64,
    /// Amplitude of the substrate's downward excursion.
    pub plate_amplitude: f64,
    /// Period of the substrate's oscillation.
    pub plate_period: f64,
    /// Weight per vertex of the host's gravity.
    pub gravity: f64,
    /// RNG seed.
    pub seed: u64,
}

impl Default for HostConfig {
    fn default() -> Self {
        HostConfig {
            steps: 20,
            sweeps_per_step: 50,
            nshell: 8,
            dt: 1.0,
            shear_max: 0.01,
            ramp_time: 10.0,
            flow_turn_rate: PI / 40.0,
            plate_amplitude: 0.6,
            plate_period: 8.0,
            gravity: 0.02,
            seed: 2024,
        }
    }
}

/// What the host records after each of its steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Host time after the step.
    pub time: f64,
    /// Substrate height used during the next sweeps.
    pub substrate: f64,
    /// Shear gradient in use.
    pub shear_rate: f64,
    /// Flow direction angle (radians from +x).
    pub flow_angle: f64,
    /// Centre of mass.
    pub com: [f64; 3],
    /// Bending energy `W_b`.
    pub bending: f64,
    /// Adhered vertices.
    pub adhered: usize,
    /// The host field's energy `g Σ z`.
    pub gravity: f64,
    /// Vertex-move acceptance during this host step.
    pub acceptance: f64,
}

/// The host: its own clock and state, and the minicell engine it drives.
pub struct Host {
    cfg: HostConfig,
    engine: Engine<Terms>,
    rng: Xoshiro256PlusPlus,
    time: f64,
    /// The substrate's rest height (the dipyramid's bottom apex).
    rest: f64,
    substrate: f64,
    shear_rate: f64,
    flow_angle: f64,
}

const STRENGTH_AD: f64 = 3.0;
const CUTOFF_AD: f64 = 1.0;

impl Host {
    /// Builds the vesicle (polar-scene parameters, no shear yet) and the host state.
    pub fn new(cfg: HostConfig) -> Result<Host, Box<dyn Error>> {
        // ANCHOR: build
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed);
        let mut mesh = builder::dipyramid(cfg.nshell)?;
        let n_proteins = (0.0345 * mesh.n_vertices() as f64).round() as usize; // ρ = 3.45 %
        mesh.place_random_proteins(n_proteins, 1.0, &mut rng)?;
        let z_ad = builder::dipyramid_bottom(cfg.nshell);
        let terms: Terms = (
            Bending::new(20.0)?,
            Binding::new(1.0)?,
            ActiveForce::new(2.0)?,
            Adhesion::new(STRENGTH_AD, z_ad, CUTOFF_AD)?,
            None, // no shear until the host's flow starts
            Gravity { g: cfg.gravity },
        );
        let config = EngineConfig {
            constraints: Constraints {
                wall: Some(z_ad),
                ..Constraints::default()
            },
            ..EngineConfig::default()
        };
        let engine = Engine::new(mesh, terms, config)?;
        // ANCHOR_END: build
        Ok(Host {
            cfg,
            engine,
            rng,
            time: 0.0,
            rest: z_ad,
            substrate: z_ad,
            shear_rate: 0.0,
            flow_angle: 0.0,
        })
    }

    /// The engine (read-only).
    pub fn engine(&self) -> &Engine<Terms> {
        &self.engine
    }

    /// Where the host wants its plate at time `t`: an oscillation below the rest height.
    fn plate_target(&self, t: f64) -> f64 {
        let phase = 2.0 * PI * t / self.cfg.plate_period;
        self.rest - 0.5 * self.cfg.plate_amplitude * (1.0 - phase.cos())
    }

    // ANCHOR: substrate
    /// Moves the substrate to `z`, but never above the lowest vertex (the
    /// wall would reject it): the wall, the adhesion plane and the shear's
    /// reference height move together.
    fn move_substrate(&mut self, z: f64) -> Result<(), Box<dyn Error>> {
        let z = z.min(self.engine.mesh().min_z());
        self.engine.set_wall(Some(z))?;
        let adhesion = Adhesion::new(STRENGTH_AD, z, CUTOFF_AD)?;
        let shear = self.shear_at(self.shear_rate, self.flow_angle, z)?;
        self.engine.with_terms_mut(|t| {
            t.3 = adhesion;
            t.4 = shear;
        });
        self.substrate = z;
        Ok(())
    }
    // ANCHOR_END: substrate

    /// The shear term for gradient `a`, flow angle `angle` and substrate `z` (`None` for `a = 0`).
    fn shear_at(&self, a: f64, angle: f64, z: f64) -> Result<Option<Shear>, Box<dyn Error>> {
        if a == 0.0 {
            return Ok(None);
        }
        Ok(Some(Shear::new(a, 0.0, vec3(angle.cos(), angle.sin(), 0.0), z)?))
    }

    // ANCHOR: shear
    /// The host's flow: ramps up to `shear_max` and turns steadily.
    fn update_flow(&mut self) -> Result<(), Box<dyn Error>> {
        let a = self.cfg.shear_max * (self.time / self.cfg.ramp_time).min(1.0);
        let angle = self.cfg.flow_turn_rate * self.time;
        let shear = self.shear_at(a, angle, self.substrate)?;
        self.engine.with_terms_mut(|t| t.4 = shear);
        self.shear_rate = a;
        self.flow_angle = angle;
        Ok(())
    }
    // ANCHOR_END: shear

    // ANCHOR: step
    /// One host step: the host's own update, then minicell's sweeps.
    pub fn step(&mut self) -> Result<Row, Box<dyn Error>> {
        // 1. the host advances its own state
        self.time += self.cfg.dt;
        self.update_flow()?;
        self.move_substrate(self.plate_target(self.time))?;
        // 2. minicell advances between the host's steps
        self.engine.reset_stats();
        self.engine.run(self.cfg.sweeps_per_step, &mut self.rng);
        // 3. the host reads what it needs, without copying the mesh
        let mesh = self.engine.mesh();
        let (bending, _, _, adhesion, _, gravity) = self.engine.terms();
        let com = mesh.center_of_mass();
        Ok(Row {
            time: self.time,
            substrate: self.substrate,
            shear_rate: self.shear_rate,
            flow_angle: self.flow_angle,
            com: [com.x, com.y, com.z],
            bending: bending.total(mesh).unwrap_or(0.0),
            adhered: adhesion.adhered_count(mesh),
            gravity: gravity.total(mesh).unwrap_or(0.0),
            acceptance: self.engine.stats().vertex.acceptance(),
        })
    }
    // ANCHOR_END: step
}

/// Runs the host loop, handing every row to `report`.
pub fn run(cfg: HostConfig, mut report: impl FnMut(&Row)) -> Result<Host, Box<dyn Error>> {
    let mut host = Host::new(cfg)?;
    for _ in 0..cfg.steps {
        let row = host.step()?;
        report(&row);
    }
    Ok(host)
}

fn arg<T: core::str::FromStr>(args: &[String], i: usize, default: T) -> Result<T, Box<dyn Error>> {
    match args.get(i) {
        None => Ok(default),
        Some(s) => s
            .parse()
            .map_err(|_| format!("argument {i} (`{s}`) is not a valid number").into()),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let d = HostConfig::default();
    let cfg = HostConfig {
        steps: arg(&args, 1, d.steps)?,
        sweeps_per_step: arg(&args, 2, d.sweeps_per_step)?,
        nshell: arg(&args, 3, d.nshell)?,
        ..d
    };
    println!(
        "host loop: {} steps x {} sweeps, nshell = {}",
        cfg.steps, cfg.sweeps_per_step, cfg.nshell
    );
    println!(
        "{:>6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>8} {:>9} {:>5} {:>9} {:>5}",
        "t", "z_sub", "a", "flow°", "com_x", "com_y", "com_z", "W_b", "N_ad", "U_grav", "acc"
    );
    let host = run(cfg, |r| {
        println!(
            "{:>6.1} {:>9.4} {:>7.4} {:>7.1} {:>8.3} {:>8.3} {:>8.3} {:>9.2} {:>5} {:>9.3} {:>5.3}",
            r.time,
            r.substrate,
            r.shear_rate,
            r.flow_angle.to_degrees(),
            r.com[0],
            r.com[1],
            r.com[2],
            r.bending,
            r.adhered,
            r.gravity,
            r.acceptance
        )
    })?;
    host.engine().check_invariants()?;
    println!("invariants hold after {} sweeps", host.engine().sweeps());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quick() -> HostConfig {
        HostConfig {
            steps: 12,
            sweeps_per_step: 5,
            nshell: 5,
            ..HostConfig::default()
        }
    }

    #[test]
    fn host_loop_runs_moves_the_substrate_and_turns_the_flow() {
        let mut rows = Vec::new();
        let host = run(quick(), |r| rows.push(*r)).unwrap();
        assert_eq!(rows.len(), 12);
        assert_eq!(host.engine().sweeps(), 60);
        host.engine().check_invariants().unwrap();
        for r in &rows {
            assert!(r.bending.is_finite() && r.gravity.is_finite() && r.com.iter().all(|x| x.is_finite()));
            assert!(r.substrate <= host.rest + 1e-12);
        }
        // the plate went down and came back up, the flow ramped and turned
        let lowest = rows.iter().map(|r| r.substrate).fold(f64::INFINITY, f64::min);
        assert!(lowest < host.rest - 0.3);
        let first_low = rows.iter().position(|r| r.substrate == lowest).unwrap();
        assert!(rows[first_low..].iter().any(|r| r.substrate > lowest + 0.3));
        assert_eq!(rows.last().unwrap().shear_rate, quick().shear_max);
        assert!(rows.last().unwrap().flow_angle > rows[0].flow_angle);
        // the engine holds the host's latest choices
        let (_, _, _, ad, sh, g) = host.engine().terms();
        assert_eq!(ad.z_ad(), host.substrate);
        let sh = sh.as_ref().unwrap();
        assert_eq!(sh.z_ad(), host.substrate);
        let angle = host.flow_angle;
        assert!((sh.direction().x - angle.cos()).abs() < 1e-12);
        assert_eq!(g.g, quick().gravity);
    }

    #[test]
    fn gravity_prices_moves_like_its_total() {
        let host = Host::new(quick()).unwrap();
        let mut engine = host.engine;
        let g = Gravity { g: 0.3 };
        let before = g.total(engine.mesh()).unwrap();
        let moved = engine.apply_vertex_move(0, vec3(0.0, 0.0, 0.1));
        assert!(moved);
        let after = g.total(engine.mesh()).unwrap();
        assert!((after - before - 0.3 * 0.1).abs() < 1e-9);
    }
}
