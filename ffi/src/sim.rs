//! [`Simulation`]: a parameter-driven vesicle simulation with a fixed term
//! set, the safe Rust type behind every C entry point.

use minicell::active_force::{ActiveForce, NormalTiming};
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::{
    builder, vec3, Constraints, Displacement, EnergyTerm, Engine, EngineConfig, EngineState, Mesh, MoveParams, Vec3,
    VertexOrder,
};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Status};
use crate::params::*;

/// The term set of a [`Simulation`]: bending, binding, active force,
/// adhesion, shear and one slot for a host-defined term. An absent (`None`)
/// term costs one branch per trial.
pub type Terms = (
    Option<Bending>,
    Option<Binding>,
    Option<ActiveForce>,
    Option<Adhesion>,
    Option<Shear>,
    Option<Box<dyn EnergyTerm>>,
);

/// A vesicle simulation built from [`Params`]: mesh, the five terms (those
/// with non-zero strength), the engine and its random stream.
///
/// This is what the C ABI drives; from Rust you can use it directly when a
/// parameter set is all you need, or build an [`Engine`] yourself for full
/// control (see `docs/EMBEDDING.md`).
///
/// ```
/// use minicell_ffi::{Params, Simulation};
///
/// let params = Params { nshell: 5, n_proteins: 5, ..Params::default() };
/// let mut sim = Simulation::new(&params).unwrap();
/// sim.step(20);
/// sim.set_shear(0.01, 0.0, [0.0, 1.0]).unwrap(); // the host turns on a flow
/// sim.step(20);
/// let obs = sim.observables();
/// assert_eq!(obs.sweeps, 40);
/// assert!(obs.bending_energy.is_finite() && obs.bending_energy > 0.0);
/// ```
pub struct Simulation {
    engine: Engine<Terms>,
    rng: Xoshiro256PlusPlus,
    /// Current parameters; `substrate_height` is always resolved (finite).
    params: Params,
}

/// What a checkpoint stores (JSON).
#[derive(Serialize, Deserialize)]
struct Checkpoint {
    format: String,
    abi_version: u32,
    params: Params,
    engine: EngineState,
    rng: Xoshiro256PlusPlus,
}

const CHECKPOINT_FORMAT: &str = "minicell-ffi checkpoint";

fn timing(p: &Params) -> NormalTiming {
    if p.work_normal == MINICELL_NORMAL_PRE_MOVE {
        NormalTiming::PreMove
    } else {
        NormalTiming::PostMove
    }
}

/// Builds the terms for `p` with the substrate at `z_ad`; validates every
/// physical parameter, also those of terms that stay off.
fn build_terms(p: &Params, z_ad: f64) -> Result<Terms, Error> {
    let t = timing(p);
    let bending = Bending::new(p.bending_rigidity)?;
    let binding = Binding::new(p.binding_energy)?;
    let active = ActiveForce::new(p.active_force)?.with_normal(t);
    let adhesion = Adhesion::new(p.adhesion_strength, z_ad, p.adhesion_cutoff)?;
    let shear = Shear::new(
        p.shear_rate,
        p.shear_offset,
        vec3(p.shear_direction_x, p.shear_direction_y, 0.0),
        z_ad,
    )?
    .with_normal(t);
    Ok((
        (p.bending_rigidity != 0.0).then_some(bending),
        (p.binding_energy != 0.0).then_some(binding),
        (p.active_force != 0.0).then_some(active),
        (p.adhesion_strength != 0.0).then_some(adhesion),
        (p.shear_rate != 0.0 || p.shear_offset != 0.0).then_some(shear),
        None,
    ))
}

fn config(p: &Params, z_ad: f64) -> EngineConfig {
    EngineConfig {
        moves: MoveParams {
            step_size: p.step_size,
            displacement: if p.displacement == MINICELL_DISPLACEMENT_UNIFORM_BALL {
                Displacement::UniformBall
            } else {
                Displacement::Reference
            },
            vertex_order: if p.vertex_order == MINICELL_VERTEX_ORDER_RANDOM {
                VertexOrder::Random
            } else {
                VertexOrder::Sequential
            },
            flips_per_vertex: p.flips_per_vertex,
            exchanges_per_vertex: p.protein_exchanges_per_vertex,
            ..MoveParams::default()
        },
        constraints: Constraints {
            max_bond: p.max_bond_length,
            wall: (p.wall != 0).then_some(z_ad),
            ..Constraints::default()
        },
        recenter_xy_every: p.recenter_xy_every,
        renumber_every: 0,
        check_invariants: false,
    }
}

/// The lowest vertex, as `(index, z)`.
fn lowest(mesh: &Mesh) -> (usize, f64) {
    mesh.positions().iter().enumerate().fold(
        (0, f64::INFINITY),
        |(bi, bz), (i, p)| if p.z < bz { (i, p.z) } else { (bi, bz) },
    )
}

impl Simulation {
    /// Builds the dipyramid of `params.nshell` shells, places
    /// `params.n_proteins` proteins from the seeded stream and wires the
    /// terms with non-zero strength.
    pub fn new(params: &Params) -> Result<Simulation, Error> {
        params.validate()?;
        let mesh = builder::dipyramid(params.nshell as usize)?;
        Simulation::with_mesh(params, mesh)
    }

    /// Parses a TOML scene (the `minicell` runner's format, see
    /// [`crate::scene`]) and builds it.
    pub fn from_scene(scene: &str) -> Result<Simulation, Error> {
        Simulation::new(&crate::scene::parse(scene)?)
    }

    /// Like [`Simulation::new`] on a mesh of the host's (`params.nshell` is
    /// ignored; a NaN `substrate_height` means the mesh's lowest vertex).
    /// `params.n_proteins` proteins are placed at random on bare vertices;
    /// proteins already marked on `mesh` are kept.
    pub fn with_mesh(params: &Params, mut mesh: Mesh) -> Result<Simulation, Error> {
        params.validate()?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        mesh.place_random_proteins(params.n_proteins as usize, params.spontaneous_curvature, &mut rng)?;
        let mut p = *params;
        if p.substrate_height.is_nan() {
            p.substrate_height = mesh.min_z();
        }
        let z_ad = p.substrate_height;
        let terms = build_terms(&p, z_ad)?;
        if p.wall != 0 || terms.3.is_some() {
            let (v, z) = lowest(&mesh);
            if z < z_ad {
                return Err(Error::constraint(format!(
                    "substrate_height = {z_ad} is above vertex {v} (z = {z}): the substrate may not cut the vesicle"
                )));
            }
        }
        p.n_proteins = mesh.n_proteins() as u32;
        let engine = Engine::new(mesh, terms, config(&p, z_ad))?;
        Ok(Simulation { engine, rng, params: p })
    }

    /// Restores a simulation saved by [`Simulation::save_state`]: mesh,
    /// parameters, counters and the random stream, so that the continued
    /// run is bit-identical to an uninterrupted one. A host term
    /// ([`Simulation::set_external_term`]) is not saved; register it again.
    pub fn from_checkpoint(json: &str) -> Result<Simulation, Error> {
        let cp: Checkpoint = serde_json::from_str(json)
            .map_err(|e| Error::new(Status::Checkpoint, format!("checkpoint is not valid: {e}")))?;
        if cp.format != CHECKPOINT_FORMAT {
            return Err(Error::new(
                Status::Checkpoint,
                format!("checkpoint format is {:?}, expected {CHECKPOINT_FORMAT:?}", cp.format),
            ));
        }
        if cp.abi_version != MINICELL_ABI_VERSION {
            return Err(Error::new(
                Status::Checkpoint,
                format!(
                    "checkpoint was written by ABI version {}, this library is version {MINICELL_ABI_VERSION}",
                    cp.abi_version
                ),
            ));
        }
        cp.params.validate()?;
        let terms = build_terms(&cp.params, cp.params.substrate_height)?;
        let engine = Engine::from_state(cp.engine, terms)
            .map_err(|e| Error::new(Status::Checkpoint, format!("checkpoint state is not valid: {e}")))?;
        Ok(Simulation {
            engine,
            rng: cp.rng,
            params: cp.params,
        })
    }

    /// Serialises the whole state (JSON): see [`Simulation::from_checkpoint`].
    pub fn save_state(&self) -> Result<String, Error> {
        let cp = Checkpoint {
            format: CHECKPOINT_FORMAT.to_string(),
            abi_version: MINICELL_ABI_VERSION,
            params: self.params,
            engine: self.engine.state(),
            rng: self.rng.clone(),
        };
        serde_json::to_string(&cp).map_err(|e| Error::new(Status::Checkpoint, format!("cannot serialise: {e}")))
    }

    /// The current parameters (`substrate_height` resolved, setters applied,
    /// `n_proteins` the actual count).
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The engine (read-only: mesh, terms, counters, configuration).
    pub fn engine(&self) -> &Engine<Terms> {
        &self.engine
    }

    /// The mesh (read-only, no copy).
    pub fn mesh(&self) -> &Mesh {
        self.engine.mesh()
    }

    /// Runs `sweeps` Monte Carlo sweeps.
    pub fn step(&mut self, sweeps: u64) {
        self.engine.run(sweeps, &mut self.rng);
    }

    /// Replaces every position after checking all constraints (bond window,
    /// minimal distance, wall); on failure nothing changes.
    pub fn set_positions(&mut self, positions: &[Vec3]) -> Result<(), Error> {
        let n = self.mesh().n_vertices();
        if positions.len() != n {
            return Err(Error::invalid(format!(
                "{} positions given, the mesh has {n} vertices",
                positions.len()
            )));
        }
        if let Some(i) = positions
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
        {
            return Err(Error::invalid(format!("position of vertex {i} is not finite")));
        }
        if self.engine.terms().3.is_some() {
            let z_ad = self.params.substrate_height;
            if let Some((i, p)) = positions.iter().enumerate().find(|(_, p)| p.z < z_ad) {
                return Err(Error::constraint(format!(
                    "vertex {i} at z = {} is below the adhesive substrate at z = {z_ad}",
                    p.z
                )));
            }
        }
        Ok(self.engine.set_positions(positions)?)
    }

    /// Marks exactly the vertices with `flags[i]` as proteins (spontaneous
    /// curvature `c0` of the parameters), all others bare.
    pub fn set_protein_flags(&mut self, flags: &[bool]) -> Result<(), Error> {
        let n = self.mesh().n_vertices();
        if flags.len() != n {
            return Err(Error::invalid(format!(
                "{} protein flags given, the mesh has {n} vertices",
                flags.len()
            )));
        }
        // The engine has no mutable mesh access: rebuild it from its own
        // state with the new labels (O(N); counters and sweeps are kept).
        let c0 = self.params.spontaneous_curvature;
        let mut state = self.engine.state();
        for (i, &f) in flags.iter().enumerate() {
            state.mesh.protein[i] = f;
            state.mesh.spontaneous_curvature[i] = if f { c0 } else { 0.0 };
        }
        let mut terms: Terms = Default::default();
        self.engine.with_terms_mut(|t| core::mem::swap(t, &mut terms));
        match Engine::from_state(state, terms) {
            Ok(e) => {
                self.engine = e;
                self.params.n_proteins = flags.iter().filter(|&&f| f).count() as u32;
                Ok(())
            }
            Err(e) => Err(Error::new(
                Status::Internal,
                format!("rebuilding the engine with new protein labels failed: {e}"),
            )),
        }
    }

    /// Moves the substrate plane (the wall, the adhesion plane and the
    /// reference height of the shear) to `z`. Fails, changing nothing, if
    /// a vertex would end up below it while the wall or adhesion is on.
    pub fn set_substrate(&mut self, z: f64) -> Result<(), Error> {
        if !z.is_finite() {
            return Err(Error::invalid(format!("substrate height {z} is not finite")));
        }
        let p = self.params;
        if p.wall != 0 || self.engine.terms().3.is_some() {
            let (v, vz) = lowest(self.mesh());
            if vz < z {
                return Err(Error::constraint(format!(
                    "cannot move the substrate to z = {z}: vertex {v} is at z = {vz}, below it"
                )));
            }
        }
        let adhesion = Adhesion::new(p.adhesion_strength, z, p.adhesion_cutoff)?;
        let shear = Shear::new(
            p.shear_rate,
            p.shear_offset,
            vec3(p.shear_direction_x, p.shear_direction_y, 0.0),
            z,
        )?
        .with_normal(timing(&p));
        if p.wall != 0 {
            self.engine.set_wall(Some(z))?;
        }
        self.engine.with_terms_mut(|t| {
            if t.3.is_some() {
                t.3 = Some(adhesion);
            }
            if t.4.is_some() {
                t.4 = Some(shear);
            }
        });
        self.params.substrate_height = z;
        Ok(())
    }

    /// Sets the shear gradient `a`, offset `b` and horizontal flow
    /// direction; `a = b = 0` removes the term.
    pub fn set_shear(&mut self, rate: f64, offset: f64, direction: [f64; 2]) -> Result<(), Error> {
        let p = &self.params;
        let shear =
            Shear::new(rate, offset, vec3(direction[0], direction[1], 0.0), p.substrate_height)?.with_normal(timing(p));
        let on = rate != 0.0 || offset != 0.0;
        self.engine.with_terms_mut(|t| t.4 = on.then_some(shear));
        let p = &mut self.params;
        p.shear_rate = rate;
        p.shear_offset = offset;
        p.shear_direction_x = direction[0];
        p.shear_direction_y = direction[1];
        Ok(())
    }

    /// Sets the active force `F` per protein vertex; 0 removes the term.
    pub fn set_active_force(&mut self, force: f64) -> Result<(), Error> {
        let f = ActiveForce::new(force)?.with_normal(timing(&self.params));
        self.engine.with_terms_mut(|t| t.2 = (force != 0.0).then_some(f));
        self.params.active_force = force;
        Ok(())
    }

    /// Sets the adhesion strength `E_ad` and range `δz`; `E_ad = 0` removes
    /// the term. Switching adhesion on fails if a vertex is below the plane.
    pub fn set_adhesion(&mut self, strength: f64, cutoff: f64) -> Result<(), Error> {
        let z = self.params.substrate_height;
        let a = Adhesion::new(strength, z, cutoff)?;
        if strength != 0.0 {
            let (v, vz) = lowest(self.mesh());
            if vz < z {
                return Err(Error::constraint(format!(
                    "cannot switch adhesion on: vertex {v} at z = {vz} is below the substrate at z = {z}"
                )));
            }
        }
        self.engine.with_terms_mut(|t| t.3 = (strength != 0.0).then_some(a));
        self.params.adhesion_strength = strength;
        self.params.adhesion_cutoff = cutoff;
        Ok(())
    }

    /// Sets the maximal trial displacement `s`.
    pub fn set_step_size(&mut self, step_size: f64) -> Result<(), Error> {
        let moves = MoveParams {
            step_size,
            ..self.engine.config().moves
        };
        self.engine.set_moves(moves)?;
        self.params.step_size = step_size;
        Ok(())
    }

    /// Installs (or with `None` removes) a host-defined term, priced with
    /// the others on every trial.
    pub fn set_external_term(&mut self, term: Option<Box<dyn EnergyTerm>>) {
        self.engine.with_terms_mut(|t| t.5 = term);
    }

    /// Re-centres the centre of mass at `x = y = 0` now.
    pub fn recenter_xy(&mut self) {
        self.engine.recenter_xy();
    }

    /// Resets the move counters (acceptance rates restart).
    pub fn reset_stats(&mut self) {
        self.engine.reset_stats();
    }

    /// Checks every invariant of the mesh and the constraints (O(N)).
    pub fn check_invariants(&self) -> Result<(), Error> {
        self.engine
            .check_invariants()
            .map_err(|e| Error::new(Status::Internal, format!("invariant violated: {e}")))
    }

    /// The adhesion term in use, or a zero-strength one to count adhered vertices.
    fn adhesion_probe(&self) -> Adhesion {
        match &self.engine.terms().3 {
            Some(a) => *a,
            None => Adhesion::new(0.0, self.params.substrate_height, self.params.adhesion_cutoff)
                .unwrap_or_else(|_| unreachable!("adhesion_cutoff was validated at creation")),
        }
    }

    /// The observables of the current state (O(N)).
    pub fn observables(&self) -> Observables {
        let m = self.engine.mesh();
        let (b, d, f, ad, sh, ext) = self.engine.terms();
        // `+ 0.0` turns the `-0.0` of an empty sum times `-w` into `0.0`.
        let total = |t: Option<f64>| t.unwrap_or(0.0) + 0.0;
        let bending_energy = total(b.as_ref().and_then(|t| t.total(m)));
        let binding_energy = total(d.as_ref().and_then(|t| t.total(m)));
        let adhesion_energy = total(ad.as_ref().and_then(|t| t.total(m)));
        let external_energy = total(ext.as_ref().and_then(|t| t.total(m)));
        let arr = |v: Vec3| [v.x, v.y, v.z];
        let probe = self.adhesion_probe();
        let n_proteins = m.n_proteins();
        let curv: f64 = (0..m.n_vertices())
            .filter(|&i| m.is_protein(i))
            .map(|i| m.vertex_geometry(i).curvature)
            .sum();
        let s = self.engine.stats();
        Observables {
            sweeps: self.engine.sweeps(),
            n_vertices: m.n_vertices() as u64,
            n_proteins: n_proteins as u64,
            bending_energy,
            binding_energy,
            adhesion_energy,
            external_energy,
            total_energy: bending_energy + binding_energy + adhesion_energy + external_energy,
            center_of_mass: arr(m.center_of_mass()),
            active_force: arr(f.as_ref().map_or(Vec3::zeros(), |t| t.total_force(m))),
            shear_force: arr(sh.as_ref().map_or(Vec3::zeros(), |t| t.total_force(m))),
            max_shear_force: sh.as_ref().map_or(0.0, |t| t.max_force(m)),
            adhered_count: probe.adhered_count(m) as u64,
            adhered_area: probe.adhered_area(m),
            protein_mean_curvature: if n_proteins > 0 { curv / n_proteins as f64 } else { 0.0 },
            area: m.total_area(),
            volume: m.volume(),
            min_z: m.min_z(),
            substrate_height: self.params.substrate_height,
            vertex_acceptance: s.vertex.acceptance(),
            flip_acceptance: s.flip.acceptance(),
            exchange_acceptance: s.exchange.acceptance(),
            vertex_attempted: s.vertex.attempted,
            flip_attempted: s.flip.attempted,
            exchange_attempted: s.exchange.attempted,
            energy_sum: self.engine.energy_sum(),
            work_sum: self.engine.work_sum(),
        }
    }

    /// Doubles per vertex of a `MINICELL_FIELD_*` field (1 or 3).
    pub fn field_width(field: u32) -> Result<usize, Error> {
        match field {
            MINICELL_FIELD_NORMAL | MINICELL_FIELD_ACTIVE_FORCE | MINICELL_FIELD_SHEAR_FORCE => Ok(3),
            MINICELL_FIELD_AREA | MINICELL_FIELD_CURVATURE | MINICELL_FIELD_SPONTANEOUS_CURVATURE => Ok(1),
            _ => Err(Error::invalid(format!(
                "field = {field} is not a MINICELL_FIELD_* value (0 ..= {MINICELL_FIELD_SHEAR_FORCE})"
            ))),
        }
    }

    /// Writes a per-vertex field into `out` (`field_width · N` doubles).
    pub fn write_vertex_field(&self, field: u32, out: &mut [f64]) -> Result<(), Error> {
        let w = Simulation::field_width(field)?;
        let m = self.engine.mesh();
        let n = m.n_vertices();
        if out.len() != w * n {
            return Err(Error::invalid(format!(
                "field buffer has {} doubles, expected {}",
                out.len(),
                w * n
            )));
        }
        let (_, _, f, _, sh, _) = self.engine.terms();
        for i in 0..n {
            let g = m.vertex_geometry(i);
            let v3 = match field {
                MINICELL_FIELD_NORMAL => g.normal,
                MINICELL_FIELD_ACTIVE_FORCE => f.as_ref().map_or(Vec3::zeros(), |t| t.force_on(m, i)),
                MINICELL_FIELD_SHEAR_FORCE => sh.as_ref().map_or(Vec3::zeros(), |t| t.force_on(m, i)),
                MINICELL_FIELD_AREA => {
                    out[i] = g.area;
                    continue;
                }
                MINICELL_FIELD_CURVATURE => {
                    out[i] = g.curvature;
                    continue;
                }
                _ => {
                    out[i] = m.spontaneous_curvature(i);
                    continue;
                }
            };
            out[3 * i..3 * i + 3].copy_from_slice(&[v3.x, v3.y, v3.z]);
        }
        Ok(())
    }
}
