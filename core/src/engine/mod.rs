//! The Metropolis engine: trial moves, constraints, acceptance, sweeps.
//!
//! The path of one vertex-move trial:
//!
//! 1. **propose** a displacement (MODEL.md §4.1) and, only if a term asks
//!    for one ([`Requirements::noise`]), draw the trial's noise uniform;
//! 2. **constraints**: bond window of the moved vertex's bonds, the
//!    substrate wall, self-avoidance through the [`CellList`] — an invalid
//!    trial is rejected before any energy is touched;
//! 3. **patch geometry**: the trial triangles around the vertex and, as far
//!    as the terms require ([`Requirements`]), the trial geometry of the
//!    vertex and its 1-ring, computed once;
//! 4. **term deltas**: every term prices the same [`VertexMove`];
//! 5. **accept/reject**: Metropolis on `energy + work`;
//! 6. **commit**: every term sees the accepted change
//!    ([`EnergyTerm::commit`]), then the cache of only the affected
//!    triangles and vertices is updated.
//!
//! One exception to the order of 2.: the self-avoidance search, the dearest
//! constraint, runs only for a move the Metropolis test accepts (it almost
//! never fails). A move that overlaps *and* fails the Metropolis test is
//! therefore counted as rejected, not invalid ([`MoveStats`]); which moves
//! are made is the same as with a check-first order, but the random stream
//! is not (a check-first order would not draw the Metropolis uniform for an
//! overlapping move).
//!
//! Bond flips and protein exchanges follow the same pattern. No step of a
//! trial allocates. One sweep (MODEL.md §4.4) is `N` vertex trials in index
//! order (or at random vertices, [`VertexOrder::Random`]), then `3N` flip
//! trials on uniformly drawn bonds, then the optional protein exchanges.

mod checkerboard;
mod config;
mod exchange;
mod flip;
mod invariants;
mod isa;
mod stats;
mod vertex;

use rand_core::Rng;
use wide::f64x2;

use crate::cells::{CellList, Filing};
use crate::error::{InvariantError, ParamError};
use crate::geometry::{tri_geom_pair, TriGeom, VertexAccumulator, VertexGeom};
use crate::math::{dist2, uniform, uniform_index, vec3, Vec3};
use crate::mesh::{canonical_triangle, corner_of, Mesh, MeshData, Ring, MAX_DEGREE, MIN_DEGREE};
use crate::term::{
    BondFlip, Change, Delta, EnergyTerm, GeometryLevel, PatchVertex, ProteinExchange, Requirements, VertexMove,
};

pub use checkerboard::{CellPlan, CellTally, ChangeLog, PlanCell};
pub use config::{Constraints, Displacement, EngineConfig, FlipOrder, MoveParams, Schedule, VertexOrder};
use flip::FlipTrial;
pub use isa::{Isa, IsaUnsupported};
pub use stats::{MoveStats, Outcome, Proposal, Stats};

/// Serialisable state of an engine (everything except the terms and the RNG).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EngineState {
    /// The mesh.
    pub mesh: MeshData,
    /// The configuration.
    pub config: EngineConfig,
    /// Move counters.
    pub stats: Stats,
    /// Completed sweeps.
    pub sweeps: u64,
    /// Sum of the conservative `energy` deltas of all accepted moves.
    pub energy_sum: f64,
    /// Sum of the `work` of all accepted moves.
    pub work_sum: f64,
    /// The per-vertex sums behind the vertex geometry (`[h_x, h_y, h_z, A,
    /// n_x, n_y, n_z]`), stored only when they may differ from a re-sum by
    /// round-off (a state saved between two re-sums,
    /// [`REFRESH_SWEEPS`]): restoring them makes the continuation exact.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub vertex_sums: Option<alloc::vec::Vec<[f64; 7]>>,
    /// Accepted vertex moves and flips since the last re-sum (what
    /// schedules the next one for a host that drives single trials).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_zero"))]
    pub unrefreshed_moves: u64,
}

#[cfg(feature = "serde")]
fn is_zero(x: &u64) -> bool {
    *x == 0
}

/// Sweeps between two exact re-sums of every vertex's cached geometry
/// ([`Engine::refresh_caches`]). In between, vertex moves update their
/// neighbours' sums, and flips their quadrilateral's, by the changed triangles only, which collects round-off
/// of order 10⁻¹⁵ per hundred sweeps; a re-sum costs about a sweep's worth of
/// vertex sums, so doing it every sweep would cost ~4 % at N = 1447 and
/// ~15 % at N = 10⁵ (cache misses). A divisor of the 2000-sweep frame, so a
/// runner's frame checkpoints need no stored sums.
pub const REFRESH_SWEEPS: u64 = 100;

/// Meshes of at least this many vertices get cache hints ahead of each
/// vertex trial of a sequential sweep by default
/// ([`Engine::set_cache_hints`]; a hint changes no result).
pub const PREFETCH_MIN_VERTICES: usize = 6000;

/// An error building an engine.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum EngineError {
    /// A parameter out of range.
    Param(ParamError),
    /// The mesh violates a constraint or its topology is broken.
    Invariant(InvariantError),
}

impl core::fmt::Display for EngineError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EngineError::Param(e) => write!(f, "{e}"),
            EngineError::Invariant(e) => write!(f, "initial state: {e}"),
        }
    }
}

impl core::error::Error for EngineError {}

impl From<ParamError> for EngineError {
    fn from(e: ParamError) -> Self {
        EngineError::Param(e)
    }
}

impl From<InvariantError> for EngineError {
    fn from(e: InvariantError) -> Self {
        EngineError::Invariant(e)
    }
}

/// Fixed-capacity scratch space for one trial, reused by every trial.
///
/// Plain arrays written in place (not pushed into growable buffers): a
/// trial then never copies a triangle or a patch entry through `memcpy`.
#[derive(Clone)]
struct Scratch {
    nbpos: [Vec3; MAX_DEGREE],
    new_tri: [TriGeom; MAX_DEGREE],
    patch: [PatchVertex; MAX_DEGREE + 1],
    /// The raw sums behind `patch[k].new` (what an accepted move stores in
    /// the mesh's per-vertex sums).
    sums: [VertexAccumulator; MAX_DEGREE + 1],
    patch_len: usize,
}

/// The [`VertexMove::noise`] of a trial that drew none (no term asked, or
/// no stream): the median of the uniform draw.
const NO_NOISE: f64 = 0.5;

const EMPTY_PATCH_VERTEX: PatchVertex = PatchVertex {
    index: 0,
    old: VertexGeom::ZERO,
    new: VertexGeom::ZERO,
};

impl Scratch {
    #[inline]
    fn new() -> Self {
        Scratch {
            nbpos: [Vec3::new(0.0, 0.0, 0.0); MAX_DEGREE],
            new_tri: [TriGeom::ZERO; MAX_DEGREE],
            patch: [EMPTY_PATCH_VERTEX; MAX_DEGREE + 1],
            sums: [VertexAccumulator::new(); MAX_DEGREE + 1],
            patch_len: 0,
        }
    }

    #[inline]
    fn patch(&self) -> &[PatchVertex] {
        &self.patch[..self.patch_len]
    }

    /// Appends vertex `index` with its old geometry and its trial sums.
    #[inline]
    fn push(&mut self, index: u32, old: VertexGeom, acc: VertexAccumulator) {
        self.patch[self.patch_len] = PatchVertex {
            index,
            old,
            new: acc.finish(),
        };
        self.sums[self.patch_len] = acc;
        self.patch_len += 1;
    }
}

/// The Monte Carlo engine: a mesh, its cell list, a set of terms and the
/// move configuration.
///
/// ```
/// use minicell_core::{builder, Engine, EngineConfig};
/// use rand_core::SeedableRng;
///
/// let mesh = builder::dipyramid(4).unwrap();
/// let mut engine = Engine::new(mesh, (), EngineConfig::default()).unwrap();
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// engine.run(10, &mut rng);
/// assert_eq!(engine.sweeps(), 10);
/// assert!(engine.check_invariants().is_ok());
/// ```
#[derive(Clone)]
pub struct Engine<T> {
    mesh: Mesh,
    cells: CellList,
    terms: T,
    config: EngineConfig,
    req: Requirements,
    stats: Stats,
    sweeps: u64,
    energy_sum: f64,
    work_sum: f64,
    /// Reused trial buffers (kept here so no trial initialises them).
    scratch: Scratch,
    /// The current flip trial (filled in place by `flip_build`).
    flip: FlipTrial,
    /// Accepted vertex moves since the vertex sums were last re-summed
    /// ([`Engine::refresh_caches`]): they bound the round-off the
    /// incremental neighbour updates can collect.
    unrefreshed_moves: u64,
    /// The checkerboard schedule's filing, reused from sweep to sweep.
    plan: CellPlan,
    /// Whether a sequential sweep sends cache hints ahead of its vertex
    /// trials ([`Engine::set_cache_hints`]); never part of the state.
    cache_hints: bool,
    /// The instruction set the trials run with ([`Engine::set_isa`]):
    /// [`Isa::X86_64V3`] only where this CPU has it, which is what makes
    /// calling that copy sound. Never part of the state (both copies give
    /// the same bits).
    isa: Isa,
}

impl<T: EnergyTerm> Engine<T> {
    /// Builds an engine; fails if a parameter is out of range or the mesh
    /// violates a constraint (bond window, minimal distance, wall).
    pub fn new(mesh: Mesh, terms: T, config: EngineConfig) -> Result<Self, EngineError> {
        config.validate()?;
        if let Some(i) = (0..mesh.n_vertices()).find(|&i| !mesh.spontaneous_curvature(i).is_finite()) {
            return Err(InvariantError::Topology(crate::MeshError::NonFiniteCurvature(i)).into());
        }
        let cells = CellList::new(mesh.positions(), config.constraints.min_distance);
        let req = terms.requirements();
        let mut terms = terms;
        terms.sync(&mesh);
        let n = mesh.n_vertices();
        let e = Engine {
            mesh,
            cells,
            terms,
            config,
            req,
            stats: Stats::default(),
            sweeps: 0,
            energy_sum: 0.0,
            work_sum: 0.0,
            scratch: Scratch::new(),
            flip: FlipTrial::new(),
            unrefreshed_moves: 0,
            plan: CellPlan::new(),
            cache_hints: n >= PREFETCH_MIN_VERTICES,
            isa: Isa::best(),
        };
        e.check_schedule()?;
        e.check_invariants()?;
        Ok(e)
    }

    /// Restores an engine from a saved state (the terms are supplied anew).
    pub fn from_state(state: EngineState, terms: T) -> Result<Self, EngineError> {
        let mut mesh = crate::mesh::Mesh::from_data(state.mesh).map_err(InvariantError::Topology)?;
        if let Some(sums) = &state.vertex_sums {
            mesh.set_vertex_sums(sums).map_err(InvariantError::Topology)?;
        }
        let mut e = Engine::new(mesh, terms, state.config)?;
        e.stats = state.stats;
        e.sweeps = state.sweeps;
        e.energy_sum = state.energy_sum;
        e.work_sum = state.work_sum;
        e.unrefreshed_moves = state.unrefreshed_moves;
        Ok(e)
    }

    /// The serialisable state (mesh, configuration, counters).
    pub fn state(&self) -> EngineState {
        EngineState {
            mesh: self.mesh.to_data(),
            config: self.config,
            stats: self.stats,
            sweeps: self.sweeps,
            energy_sum: self.energy_sum,
            work_sum: self.work_sum,
            vertex_sums: (self.unrefreshed_moves > 0).then(|| self.mesh.vertex_sums()),
            unrefreshed_moves: self.unrefreshed_moves,
        }
    }

    /// The mesh (read-only; no copy).
    #[inline]
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The terms.
    #[inline]
    pub fn terms(&self) -> &T {
        &self.terms
    }

    /// Mutable access to the terms (e.g. to switch shear on between stages).
    /// The geometry requirements are re-read afterwards.
    ///
    /// # Panics
    /// Under the checkerboard schedule, if the terms come to depend on the
    /// whole mesh ([`Requirements::global`]).
    pub fn with_terms_mut<F: FnOnce(&mut T)>(&mut self, f: F) {
        f(&mut self.terms);
        self.req = self.terms.requirements();
        self.terms.sync(&self.mesh);
        if let Err(e) = self.check_schedule() {
            panic!("{e}");
        }
    }

    /// Replaces the terms, keeping the mesh, counters and sweep count.
    ///
    /// # Panics
    /// Under the checkerboard schedule, if the new terms depend on the whole
    /// mesh ([`Requirements::global`]).
    pub fn replace_terms<U: EnergyTerm>(self, terms: U) -> Engine<U> {
        let req = terms.requirements();
        let mut terms = terms;
        terms.sync(&self.mesh);
        Engine {
            mesh: self.mesh,
            cells: self.cells,
            terms,
            config: self.config,
            req,
            stats: self.stats,
            sweeps: self.sweeps,
            energy_sum: self.energy_sum,
            work_sum: self.work_sum,
            scratch: self.scratch,
            flip: self.flip,
            unrefreshed_moves: self.unrefreshed_moves,
            plan: self.plan,
            cache_hints: self.cache_hints,
            isa: self.isa,
        }
        .schedule_checked()
    }

    /// Refuses terms whose price depends on the whole mesh under the
    /// checkerboard schedule ([`Requirements::global`]).
    fn check_schedule(&self) -> Result<(), ParamError> {
        if self.config.moves.schedule == Schedule::Checkerboard && self.req.global {
            return Err(ParamError {
                name: "schedule",
                value: 1.0,
                allowed: "serial with a term that depends on the whole mesh (a volume or total-area \
                          constraint, balanced forces): the checkerboard schedule needs local terms",
            });
        }
        Ok(())
    }

    /// `self`, after [`Self::check_schedule`] (for the methods that swap
    /// terms and cannot return an error).
    fn schedule_checked(self) -> Self {
        if let Err(e) = self.check_schedule() {
            panic!("{e}");
        }
        self
    }

    /// The configuration.
    #[inline]
    pub fn config(&self) -> &EngineConfig {
        &self.config
    }

    /// Changes the move parameters (validated).
    pub fn set_moves(&mut self, moves: MoveParams) -> Result<(), ParamError> {
        let mut c = self.config;
        c.moves = moves;
        c.validate()?;
        let old = core::mem::replace(&mut self.config, c);
        if let Err(e) = self.check_schedule() {
            self.config = old;
            return Err(e);
        }
        Ok(())
    }

    /// Moves the substrate wall (or removes it); fails if a vertex would be
    /// below it.
    pub fn set_wall(&mut self, wall: Option<f64>) -> Result<(), EngineError> {
        let mut c = self.config;
        c.constraints.wall = wall;
        c.validate()?;
        if let Some(w) = wall {
            if let Some((v, p)) = self.mesh.positions().iter().enumerate().find(|(_, p)| p.z < w) {
                return Err(InvariantError::BelowWall { vertex: v, z: p.z }.into());
            }
        }
        self.config = c;
        Ok(())
    }

    /// Replaces all positions (e.g. from a host simulator), after checking
    /// the constraints; on failure nothing changes.
    pub fn set_positions(&mut self, positions: &[Vec3]) -> Result<(), InvariantError> {
        if positions.len() != self.mesh.n_vertices() {
            return Err(InvariantError::Topology(crate::MeshError::LengthMismatch));
        }
        let old = self.mesh.positions().to_vec();
        self.mesh.set_positions_unchecked(positions);
        self.cells = CellList::new(self.mesh.positions(), self.config.constraints.min_distance);
        self.terms.sync(&self.mesh);
        if let Err(e) = self.check_invariants() {
            self.mesh.set_positions_unchecked(&old);
            self.cells = CellList::new(self.mesh.positions(), self.config.constraints.min_distance);
            self.terms.sync(&self.mesh);
            return Err(e);
        }
        Ok(())
    }

    /// Marks vertex `i` as a protein with spontaneous curvature `c` (or bare
    /// with `None`) between moves, e.g. from a host simulator. Energies
    /// change accordingly; [`Self::energy_sum`] counts MC moves only. Fails,
    /// changing nothing, for a vertex that does not exist or a non-finite `c`.
    pub fn set_protein(&mut self, i: usize, c: Option<f64>) -> Result<(), crate::MeshError> {
        let count = self.mesh.n_vertices();
        if i >= count {
            return Err(crate::MeshError::NoSuchVertex { vertex: i, count });
        }
        if c.is_some_and(|c| !c.is_finite()) {
            return Err(crate::MeshError::NonFiniteCurvature(i));
        }
        self.mesh.set_protein(i, c);
        self.terms.sync(&self.mesh);
        Ok(())
    }

    /// Translates the whole vesicle rigidly by `d` (every energy term but
    /// adhesion and shear is invariant); fails, changing nothing, if a vertex
    /// would end up below the wall.
    pub fn translate(&mut self, d: Vec3) -> Result<(), InvariantError> {
        if let Some(w) = self.config.constraints.wall {
            if let Some((v, p)) = self
                .mesh
                .positions()
                .iter()
                .enumerate()
                .find(|(_, p)| !(p.z + d.z >= w))
            {
                return Err(InvariantError::BelowWall {
                    vertex: v,
                    z: p.z + d.z,
                });
            }
        }
        self.mesh.translate(&d);
        self.cells = CellList::new(self.mesh.positions(), self.config.constraints.min_distance);
        self.terms.sync(&self.mesh);
        Ok(())
    }

    /// Applies a rigid rotation about the vertical axis through the centre
    /// of mass (leaves every energy term invariant; used to orient a
    /// phenotype).
    pub fn rotate_about_z(&mut self, angle: f64) {
        let c = self.mesh.center_of_mass();
        self.mesh.rotate_about_z(angle, c.x, c.y);
        self.cells = CellList::new(self.mesh.positions(), self.config.constraints.min_distance);
        self.terms.sync(&self.mesh);
    }

    /// Move counters.
    #[inline]
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Resets the move counters (e.g. per output frame).
    pub fn reset_stats(&mut self) {
        self.stats = Stats::default();
    }

    /// Completed sweeps.
    #[inline]
    pub fn sweeps(&self) -> u64 {
        self.sweeps
    }

    /// Sum of the conservative energy deltas of all accepted moves. Equals
    /// `total(now) − total(start)` of the conservative terms up to round-off.
    #[inline]
    pub fn energy_sum(&self) -> f64 {
        self.energy_sum
    }

    /// Sum of the work of all accepted moves (a diagnostic, not a state
    /// function).
    #[inline]
    pub fn work_sum(&self) -> f64 {
        self.work_sum
    }

    /// The combined geometry requirements of the terms.
    #[inline]
    pub fn requirements(&self) -> Requirements {
        self.req
    }

    /// Runs `n` sweeps.
    pub fn run<R: Rng + ?Sized>(&mut self, n: u64, rng: &mut R) {
        for _ in 0..n {
            self.sweep(rng);
        }
    }

    /// Whether sequential sweeps and checkerboard cubes send cache hints
    /// ahead of their vertex trials (see [`Engine::set_cache_hints`]).
    #[inline]
    pub fn cache_hints(&self) -> bool {
        self.cache_hints
    }

    /// Switches the cache hints of sequential sweeps (and of the
    /// checkerboard's cubes, which visit their vertices in a list) on or
    /// off. Under the sequential vertex order a sweep can ask the caches
    /// for the next trials' data (the next vertex's ring, neighbours and
    /// triangles) while it works on the current one, which pays on meshes
    /// that outgrow the L2 cache (8 – 18 % faster from 8 000 vertices) and
    /// costs ~6 % more instructions on those that fit (docs/PERFORMANCE.md
    /// §1.13). A hint reads and changes nothing, so the trajectory is the
    /// same bits either way. On by default from [`PREFETCH_MIN_VERTICES`]
    /// vertices; the switch is for measurements and for hosts that know
    /// their caches.
    pub fn set_cache_hints(&mut self, on: bool) {
        self.cache_hints = on;
    }

    /// Number of flip trials per sweep.
    #[inline]
    pub fn flips_per_sweep(&self) -> usize {
        libm::round(self.config.moves.flips_per_vertex * self.mesh.n_vertices() as f64) as usize
    }

    /// Number of protein-exchange trials per sweep.
    #[inline]
    pub fn exchanges_per_sweep(&self) -> usize {
        libm::round(self.config.moves.exchanges_per_vertex * self.mesh.n_vertices() as f64) as usize
    }

    /// One MC sweep (MODEL.md §4.4, or §4.5 under
    /// [`Schedule::Checkerboard`]). Ends by re-syncing the terms'
    /// incremental state ([`EnergyTerm::sync`]).
    ///
    /// Runs on the engine's instruction set ([`Engine::isa`]).
    pub fn sweep<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        if self.config.moves.schedule == Schedule::Checkerboard {
            self.sweep_cells(rng);
            return;
        }
        self.sweep_serial_on_isa(rng);
    }

    /// The body of every copy of a sweep of the serial schedule.
    #[inline(always)]
    fn sweep_serial<R: Rng + ?Sized, const V3: bool>(&mut self, rng: &mut R) {
        let n = self.mesh.n_vertices();
        let nb = self.mesh.n_bonds();
        let hint = self.cache_hints && self.config.moves.vertex_order == VertexOrder::Sequential;
        if self.config.moves.flip_order == FlipOrder::Interleaved {
            // Bond k of the sweep after vertex trial t, for k up to
            // ⌊(t + 1)·F/N⌋: the flips follow the vertex trials through
            // memory, so a large mesh streams through the caches once per
            // sweep instead of twice.
            let per = self.flips_per_sweep();
            let (mut done, mut b) = (0usize, 0usize);
            for t in 0..n {
                if hint {
                    self.prefetch_ahead(t);
                }
                self.vertex_trial_at::<R, V3>(t, n, rng);
                let upto = (t + 1) * per / n;
                while done < upto {
                    self.try_flip_as::<R, V3>(b, rng);
                    b = if b + 1 == nb { 0 } else { b + 1 };
                    done += 1;
                }
            }
        } else {
            for t in 0..n {
                if hint {
                    self.prefetch_ahead(t);
                }
                self.vertex_trial_at::<R, V3>(t, n, rng);
            }
        }
        match self.config.moves.flip_order {
            FlipOrder::Random => {
                for _ in 0..self.flips_per_sweep() {
                    let b = uniform_index(rng, nb);
                    self.try_flip_as::<R, V3>(b, rng);
                }
            }
            FlipOrder::Sequential => {
                // Where the previous sweep stopped: a pure function of the
                // sweep count, so a resumed run continues the sequence.
                let per = self.flips_per_sweep() as u64;
                let mut b = (self.sweeps.wrapping_mul(per) % nb as u64) as usize;
                for _ in 0..per {
                    self.try_flip_as::<R, V3>(b, rng);
                    b = if b + 1 == nb { 0 } else { b + 1 };
                }
            }
            FlipOrder::Interleaved => {}
        }
        for _ in 0..self.exchanges_per_sweep() {
            let b = uniform_index(rng, nb);
            self.try_exchange(b, rng);
        }
        self.end_of_sweep();
    }

    /// What ends every sweep: the count, the terms' re-sync or the periodic
    /// re-sum, re-centring and renumbering when they are due.
    fn end_of_sweep(&mut self) {
        self.sweeps += 1;
        if self.sweeps % REFRESH_SWEEPS == 0 {
            self.refresh_caches();
        } else {
            self.terms.sync(&self.mesh);
        }
        let every = self.config.recenter_xy_every;
        if every > 0 && self.sweeps % every == 0 {
            self.recenter_xy();
        }
        let every = self.config.renumber_every;
        if every > 0 && self.sweeps % every == 0 {
            self.renumber_spatially();
        }
    }

    /// Cache hints before the `t`-th vertex trial of a sequential sweep
    /// (see [`Engine::prefetch_for`]).
    #[inline(always)]
    fn prefetch_ahead(&self, t: usize) {
        self.prefetch_for(t + 1, t + 2);
    }

    /// Cache hints before a vertex trial whose next two trials move
    /// vertices `next` and `after`: the ring of `after`, the patch of
    /// `next` (whose ring the previous call asked for). One trial (~1 µs)
    /// is longer than a load from memory, so one trial ahead is enough.
    /// Indices past the mesh are ignored.
    #[inline(always)]
    pub(super) fn prefetch_for(&self, next: usize, after: usize) {
        self.mesh.prefetch_ring(after);
        self.mesh.prefetch_patch(next, self.cells.records());
    }

    /// The `t`-th of the sweep's `n` vertex trials.
    #[inline(always)]
    fn vertex_trial_at<R: Rng + ?Sized, const V3: bool>(&mut self, t: usize, n: usize, rng: &mut R) {
        let i = match self.config.moves.vertex_order {
            VertexOrder::Sequential => t,
            VertexOrder::Random => uniform_index(rng, n),
        };
        let d = self.propose_displacement(rng);
        self.vertex_trial::<R, V3>(i, d, rng);
    }

    /// Renumbers vertices along a Hilbert curve through the vesicle's
    /// bounding box, with triangles and bonds in the order of their vertices
    /// ([`crate::order`], [`Mesh::renumbered`]), and rebuilds the cell list.
    /// Positions, topology and energies are unchanged; indices change, so
    /// the random stream picks other vertices and bonds from here on (a
    /// deterministic change: the same run renumbered at the same sweeps is
    /// bit-identical). [`crate::Mesh::vertex_ids`] keep the original ids.
    pub fn renumber_spatially(&mut self) {
        let order = crate::order::hilbert_order(self.mesh.positions());
        self.mesh = self.mesh.renumbered(&order);
        self.cells = CellList::new(self.mesh.positions(), self.config.constraints.min_distance);
        self.terms.sync(&self.mesh);
        self.unrefreshed_moves = 0;
    }

    /// Counts an accepted move that updated cached sums incrementally (a
    /// vertex move or a flip) and re-sums every cache once enough have
    /// collected since the last re-sum. The count is part of the saved
    /// state: a state saved while it is non-zero carries the raw sums, so
    /// it continues bit for bit.
    #[inline]
    pub(super) fn count_incremental_update(&mut self) {
        self.unrefreshed_moves += 1;
        if self.unrefreshed_moves >= self.refresh_after() {
            self.refresh_caches();
        }
    }

    /// Accepted moves (vertex moves and flips) after which single trials
    /// re-sum the caches.
    #[inline]
    fn refresh_after(&self) -> u64 {
        REFRESH_SWEEPS * self.mesh.n_vertices() as u64
    }

    /// Re-sums every vertex's cached geometry over its ring (see
    /// [`Mesh::refresh_vertex_sums`]) and re-syncs the terms. Vertex moves
    /// update their neighbours' sums incrementally, which leaves round-off
    /// of order 10⁻¹⁵; [`Engine::sweep`] calls this after every
    /// [`REFRESH_SWEEPS`]-th sweep, and a host that drives single trials
    /// gets it after every `REFRESH_SWEEPS · N` accepted vertex moves and
    /// flips. A
    /// state saved in between carries the sums
    /// ([`EngineState::vertex_sums`]), so a saved run continues bit for bit
    /// wherever it was saved.
    pub fn refresh_caches(&mut self) {
        self.mesh.refresh_vertex_sums();
        self.terms.sync(&self.mesh);
        self.unrefreshed_moves = 0;
    }

    /// Draws a displacement from the configured proposal: a radius from one
    /// uniform, then an isotropic direction by Marsaglia's method (a point
    /// uniform in the unit disk, `4/π` pairs of uniforms on average, mapped
    /// onto the sphere), which needs one square root and no sine or cosine:
    /// the `sincos` of the angle it replaced cost ~90 instructions per
    /// vertex trial, 2 – 3 % of a sweep (docs/PERFORMANCE.md §1.9).
    #[inline(always)]
    pub fn propose_displacement<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        let s = self.config.moves.step_size;
        let u1 = uniform(rng);
        let r = match self.config.moves.displacement {
            Displacement::Reference => s * u1,
            Displacement::UniformBall => s * libm::cbrt(u1),
        };
        let (x, y, q) = loop {
            let x = 2.0 * uniform(rng) - 1.0;
            let y = 2.0 * uniform(rng) - 1.0;
            let q = x * x + y * y;
            if q < 1.0 {
                break (x, y, q);
            }
        };
        // (2x√(1−q), 2y√(1−q), 1−2q) is a unit vector, uniform on the sphere.
        let w = 2.0 * r * libm::sqrt(1.0 - q);
        vec3(w * x, w * y, r * (1.0 - 2.0 * q))
    }

    /// Translates the vesicle so that its centre of mass has `x = y = 0`
    /// (z untouched), then rebuilds caches and the cell list.
    pub fn recenter_xy(&mut self) {
        let c = self.mesh.center_of_mass();
        self.mesh.translate(&vec3(-c.x, -c.y, 0.0));
        self.cells = CellList::new(self.mesh.positions(), self.config.constraints.min_distance);
        self.terms.sync(&self.mesh);
    }

    /// Metropolis: accept with probability `min(1, e^{−Δ})`; never accepts a
    /// non-finite Δ, never computes NaN (`exp` of a large negative number
    /// underflows to 0).
    #[inline]
    fn metropolis<R: Rng + ?Sized>(dw: f64, rng: &mut R) -> bool {
        if !dw.is_finite() {
            return false;
        }

        if dw <= 0.0 {
            return true;
        }
        uniform(rng) < libm::exp(-dw)
    }

    /// What an `evaluate_*` call reports for a pricing that ended in `r`.
    #[inline]
    fn proposal(r: Result<Delta, (Outcome, Delta)>) -> Proposal {
        match r {
            Ok(delta) => Proposal { valid: true, delta },
            Err((Outcome::Invalid, _)) => Proposal {
                valid: false,
                delta: Delta::ZERO,
            },
            Err((_, delta)) => Proposal { valid: true, delta },
        }
    }
}
