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

use rand_core::Rng;

use crate::cells::CellList;
use crate::error::{InvariantError, ParamError};
use crate::geometry::{TriGeom, VertexAccumulator, VertexGeom};
use crate::math::{dist2, uniform, uniform_index, vec3, Vec3};
use crate::mesh::{canonical_triangle, corner_of, vertex_sum_with, Mesh, MeshData, Ring, MAX_DEGREE, MIN_DEGREE};
use crate::term::{
    BondFlip, Change, Delta, EnergyTerm, GeometryLevel, PatchVertex, ProteinExchange, Requirements, VertexMove,
};

/// How a vertex displacement is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Displacement {
    /// The reference rule: radius `s·U` (uniform in `[0, s)`, so *not*
    /// uniform in the ball) in an isotropic direction. Reproduces the paper's
    /// kinetics. Symmetric, hence a valid Metropolis proposal.
    #[default]
    Reference,
    /// Uniform in the ball of radius `s` (radius `s·U^{1/3}`).
    UniformBall,
}

/// Order of the `N` vertex trials of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum VertexOrder {
    /// Vertices `0, 1, …, N−1` in index order (the reference).
    #[default]
    Sequential,
    /// `N` vertices drawn uniformly with replacement (each single trial then
    /// satisfies detailed balance on its own).
    Random,
}

/// Which bonds the `flips_per_vertex · N` flip trials of a sweep pick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum FlipOrder {
    /// Each trial draws a bond uniformly (the reference).
    #[default]
    Random,
    /// Bonds in storage order, `0, 1, …` (wrapping around), continuing
    /// where the previous sweep stopped: a fixed sequence of flip trials,
    /// each of which satisfies detailed balance, as the sequential vertex
    /// order is for vertex moves. With a spatially ordered mesh
    /// ([`EngineConfig::renumber_every`]) consecutive trials touch
    /// neighbouring memory, which keeps large meshes in cache.
    Sequential,
}

/// Move-set parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MoveParams {
    /// Maximal displacement `s` of a vertex trial (paper: 0.15).
    pub step_size: f64,
    /// Displacement distribution.
    pub displacement: Displacement,
    /// Vertex order within a sweep.
    pub vertex_order: VertexOrder,
    /// Flip trials per vertex per sweep (reference: 3, i.e. `3N` flips).
    pub flips_per_vertex: f64,
    /// Protein-exchange trials per vertex per sweep (default 0: off). The
    /// exchange move is not in the paper's code: it speeds up the kinetics of
    /// protein rearrangement but leaves the equilibrium of the conservative
    /// terms unchanged (it is a symmetric proposal priced by every term).
    /// Each trial draws a bond uniformly; only a protein–bare bond yields a
    /// proposal, the other draws count as invalid trials — so at low protein
    /// density most trials are empty (cheap) draws.
    pub exchanges_per_vertex: f64,
    /// Which bonds the flip trials pick.
    #[cfg_attr(feature = "serde", serde(default))]
    pub flip_order: FlipOrder,
}

impl Default for MoveParams {
    fn default() -> Self {
        MoveParams {
            step_size: 0.15,
            displacement: Displacement::Reference,
            vertex_order: VertexOrder::Sequential,
            flips_per_vertex: 3.0,
            exchanges_per_vertex: 0.0,
            flip_order: FlipOrder::Random,
        }
    }
}

/// Hard constraints (MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Constraints {
    /// Minimal bond length (1 = `l_min`).
    pub min_bond: f64,
    /// Maximal bond length `l_max` (paper: 1.7; must stay below
    /// `√3 · min_distance` so that the surface cannot pass through itself).
    pub max_bond: f64,
    /// Minimal distance between any two vertices (1 = `l_min`).
    pub min_distance: f64,
    /// Height of the hard substrate wall: every vertex keeps `z ≥ wall`.
    pub wall: Option<f64>,
}

impl Default for Constraints {
    fn default() -> Self {
        Constraints {
            min_bond: 1.0,
            max_bond: 1.7,
            min_distance: 1.0,
            wall: None,
        }
    }
}

/// Everything that configures an [`Engine`] besides the mesh and the terms.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EngineConfig {
    /// The move set.
    pub moves: MoveParams,
    /// The hard constraints.
    pub constraints: Constraints,
    /// If non-zero, translate the vesicle so that its centre of mass is at
    /// `x = y = 0` after every this many sweeps (MODEL.md §7: the reference
    /// re-centres once per frame; z is never shifted).
    pub recenter_xy_every: u64,
    /// If non-zero, renumber the mesh along a Hilbert curve
    /// ([`Engine::renumber_spatially`]) after every this many sweeps, so that
    /// vertices, triangles and bonds that are close in space stay close in
    /// memory while the surface flows. It changes indices, not the state:
    /// [`crate::Mesh::vertex_ids`] keep every vertex's original id.
    #[cfg_attr(feature = "serde", serde(default))]
    pub renumber_every: u64,
    /// Check local invariants after every accepted move (always on in debug
    /// builds). A violation panics: it is a kernel bug.
    pub check_invariants: bool,
}

impl EngineConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let m = &self.moves;
        let c = &self.constraints;
        let err = |name, value, allowed| Err(ParamError { name, value, allowed });
        if !(m.step_size > 0.0 && m.step_size.is_finite()) {
            return err("step_size", m.step_size, "a finite number > 0");
        }
        if !(m.flips_per_vertex >= 0.0 && m.flips_per_vertex <= 1e3) {
            return err("flips_per_vertex", m.flips_per_vertex, "0 ..= 1000");
        }
        if !(m.exchanges_per_vertex >= 0.0 && m.exchanges_per_vertex <= 1e3) {
            return err("exchanges_per_vertex", m.exchanges_per_vertex, "0 ..= 1000");
        }
        if !(c.min_distance > 0.0 && c.min_distance.is_finite()) {
            return err("min_distance", c.min_distance, "a finite number > 0");
        }
        if !(c.min_bond > 0.0 && c.min_bond.is_finite()) {
            return err("min_bond", c.min_bond, "a finite number > 0");
        }
        if !(c.max_bond > c.min_bond) {
            return err("max_bond", c.max_bond, "greater than min_bond");
        }
        if !(c.max_bond < libm::sqrt(3.0) * c.min_distance) {
            return err(
                "max_bond",
                c.max_bond,
                "below sqrt(3) * min_distance (otherwise vertices can pass through triangles)",
            );
        }
        if let Some(w) = c.wall {
            if !w.is_finite() {
                return err("wall", w, "a finite height");
            }
        }
        // A jump longer than 2·sqrt(d_min² − l_max²/3) can carry a vertex
        // through the circumcentre of a face while both end points keep
        // every distance rule (0.383 for the paper's window; the paper uses
        // 0.15), so such steps are refused.
        let tunnel = 2.0 * libm::sqrt(c.min_distance * c.min_distance - c.max_bond * c.max_bond / 3.0);
        if !(m.step_size < tunnel) {
            return err(
                "step_size",
                m.step_size,
                "below 2*sqrt(min_distance^2 - max_bond^2/3) (0.383 for the paper's window), \
                 otherwise a vertex can jump through a face",
            );
        }
        Ok(())
    }
}

/// Counters of one move type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MoveStats {
    /// Trials attempted.
    pub attempted: u64,
    /// Trials accepted.
    pub accepted: u64,
    /// Trials rejected by a hard constraint. Most are never priced; the
    /// self-avoidance test of a vertex move runs after the Metropolis test,
    /// so a move that overlaps is counted here only if the Metropolis test
    /// accepted it, and as rejected otherwise (module docs).
    pub invalid: u64,
    /// Trials a term forbade or priced as non-finite.
    pub forbidden: u64,
}

impl MoveStats {
    /// Counts one trial with outcome `o`.
    #[inline]
    pub fn record(&mut self, o: Outcome) {
        self.attempted += 1;
        match o {
            Outcome::Invalid => self.invalid += 1,
            Outcome::Forbidden => self.forbidden += 1,
            Outcome::Accepted => self.accepted += 1,
            Outcome::Rejected => {}
        }
    }

    /// Accepted / attempted (0 when nothing was attempted).
    pub fn acceptance(&self) -> f64 {
        if self.attempted == 0 {
            0.0
        } else {
            self.accepted as f64 / self.attempted as f64
        }
    }
}

/// Counters of all move types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Stats {
    /// Vertex moves.
    pub vertex: MoveStats,
    /// Bond flips.
    pub flip: MoveStats,
    /// Flips rejected only because an endpoint would exceed [`MAX_DEGREE`]
    /// (included in `flip.invalid`).
    pub flip_degree_cap: u64,
    /// Protein exchanges (a draw of a bond that is not protein–bare counts
    /// as invalid).
    pub exchange: MoveStats,
}

/// What happened to one trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Rejected by a hard constraint (or, for flips, an impossible topology);
    /// see [`MoveStats::invalid`] for the self-avoidance test.
    Invalid,
    /// Rejected because a term returned a non-finite price.
    Forbidden,
    /// Rejected by the Metropolis test.
    Rejected,
    /// Accepted and applied.
    Accepted,
}

/// The result of pricing a proposal without applying it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proposal {
    /// Whether the proposal satisfies every hard constraint.
    pub valid: bool,
    /// The summed price of all terms (zero when invalid).
    pub delta: Delta,
}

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
    /// Accepted vertex moves since the last re-sum (what schedules the next
    /// one for a host that drives single trials).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_zero"))]
    pub unrefreshed_moves: u64,
}

#[cfg(feature = "serde")]
fn is_zero(x: &u64) -> bool {
    *x == 0
}

/// Sweeps between two exact re-sums of every vertex's cached geometry
/// ([`Engine::refresh_caches`]). In between, vertex moves update their
/// neighbours' sums by the changed triangles only, which collects round-off
/// of order 10⁻¹⁵ per hundred sweeps; a re-sum costs about a sweep's worth of
/// vertex sums, so doing it every sweep would cost ~4 % at N = 1447 and
/// ~15 % at N = 10⁵ (cache misses). A divisor of the 2000-sweep frame, so a
/// runner's frame checkpoints need no stored sums.
pub const REFRESH_SWEEPS: u64 = 100;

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

/// The trial state of a flip, computed before the decision. It lives in
/// the engine and is filled in place: it holds four rings (~700 bytes),
/// which a by-value return would copy twice per trial.
#[derive(Clone)]
struct FlipTrial {
    i: u32,
    k: u32,
    m: u32,
    p: u32,
    t1: u32,
    t2: u32,
    tri_a: [u32; 3],
    tri_b: [u32; 3],
    geom_a: TriGeom,
    geom_b: TriGeom,
    rings: [Ring; 4],
}

impl FlipTrial {
    fn new() -> Self {
        FlipTrial {
            i: 0,
            k: 0,
            m: 0,
            p: 0,
            t1: 0,
            t2: 0,
            tri_a: [0; 3],
            tri_b: [0; 3],
            geom_a: TriGeom::ZERO,
            geom_b: TriGeom::ZERO,
            rings: Default::default(),
        }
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
        };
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
    pub fn with_terms_mut<F: FnOnce(&mut T)>(&mut self, f: F) {
        f(&mut self.terms);
        self.req = self.terms.requirements();
        self.terms.sync(&self.mesh);
    }

    /// Replaces the terms, keeping the mesh, counters and sweep count.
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
        }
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
        self.config = c;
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

    /// One MC sweep (MODEL.md §4.4). Ends by re-syncing the terms'
    /// incremental state ([`EnergyTerm::sync`]).
    pub fn sweep<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let n = self.mesh.n_vertices();
        for t in 0..n {
            let i = match self.config.moves.vertex_order {
                VertexOrder::Sequential => t,
                VertexOrder::Random => uniform_index(rng, n),
            };
            let d = self.propose_displacement(rng);
            self.try_vertex_move(i, d, rng);
        }
        let nb = self.mesh.n_bonds();
        match self.config.moves.flip_order {
            FlipOrder::Random => {
                for _ in 0..self.flips_per_sweep() {
                    let b = uniform_index(rng, nb);
                    self.try_flip(b, rng);
                }
            }
            FlipOrder::Sequential => {
                // Where the previous sweep stopped: a pure function of the
                // sweep count, so a resumed run continues the sequence.
                let per = self.flips_per_sweep() as u64;
                let mut b = (self.sweeps.wrapping_mul(per) % nb as u64) as usize;
                for _ in 0..per {
                    self.try_flip(b, rng);
                    b = if b + 1 == nb { 0 } else { b + 1 };
                }
            }
        }
        for _ in 0..self.exchanges_per_sweep() {
            let b = uniform_index(rng, nb);
            self.try_exchange(b, rng);
        }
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

    /// Accepted vertex moves after which single trials re-sum the caches.
    #[inline]
    fn refresh_after(&self) -> u64 {
        REFRESH_SWEEPS * self.mesh.n_vertices() as u64
    }

    /// Re-sums every vertex's cached geometry over its ring (see
    /// [`Mesh::refresh_vertex_sums`]) and re-syncs the terms. Vertex moves
    /// update their neighbours' sums incrementally, which leaves round-off
    /// of order 10⁻¹⁵; [`Engine::sweep`] calls this after every
    /// [`REFRESH_SWEEPS`]-th sweep, and a host that drives single trials
    /// gets it after every `REFRESH_SWEEPS · N` accepted vertex moves. A
    /// state saved in between carries the sums
    /// ([`EngineState::vertex_sums`]), so a saved run continues bit for bit
    /// wherever it was saved.
    pub fn refresh_caches(&mut self) {
        self.mesh.refresh_vertex_sums();
        self.terms.sync(&self.mesh);
        self.unrefreshed_moves = 0;
    }

    /// Draws a displacement from the configured proposal (3 uniforms).
    #[inline]
    pub fn propose_displacement<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        let s = self.config.moves.step_size;
        let u1 = uniform(rng);
        let u2 = uniform(rng);
        let u3 = uniform(rng);
        let r = match self.config.moves.displacement {
            Displacement::Reference => s * u1,
            Displacement::UniformBall => s * libm::cbrt(u1),
        };
        let phi = 2.0 * core::f64::consts::PI * u2;
        let cos_t = 2.0 * u3 - 1.0;
        let sin_t = libm::sqrt((1.0 - cos_t * cos_t).max(0.0));
        let (sp, cp) = libm::sincos(phi);
        vec3(r * sin_t * cp, r * sin_t * sp, r * cos_t)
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

    // ------------------------------------------------------------------
    // vertex moves
    // ------------------------------------------------------------------

    /// The local hard constraints for moving vertex `i` to `new`: bond
    /// window and wall (MODEL.md §3.1, §3.3). The neighbour positions it
    /// loads are kept in `nbpos` (ring order) for the trial triangles.
    #[inline]
    fn vertex_move_local_valid(
        mesh: &Mesh,
        c: &Constraints,
        i: usize,
        new: &Vec3,
        nbpos: &mut [Vec3; MAX_DEGREE],
    ) -> bool {
        if let Some(w) = c.wall {
            if !(new.z >= w) {
                return false;
            }
        }
        let (lo2, hi2) = (c.min_bond * c.min_bond, c.max_bond * c.max_bond);
        for (slot, &j) in nbpos.iter_mut().zip(mesh.rings[i].nb.iter()) {
            let p = mesh.pos[j as usize];
            let d2 = dist2(new, &p);
            if !(d2 >= lo2 && d2 <= hi2) {
                return false;
            }
            *slot = p;
        }
        true
    }

    /// Self-avoidance (MODEL.md §3.2) of vertex `i` at `new`.
    #[inline]
    fn vertex_move_avoids(mesh: &Mesh, cells: &CellList, c: &Constraints, i: usize, new: &Vec3) -> bool {
        let r = c.min_distance;
        !cells.any_within(new, r * r, i as u32, mesh.positions())
    }

    /// Trial triangles around `i` (into `sc.new_tri`); false if one is
    /// degenerate.
    ///
    /// Triangle `s` of the ring is `(i, nb[s], nb[s+1])`; its stored
    /// (canonical) corner order is that cycle rotated so that `i` sits at
    /// corner `q = corner[s]`. Building it from the gathered neighbour
    /// positions in that rotation passes [`TriGeom::new`] exactly the
    /// arguments a from-scratch evaluation passes, without reloading the
    /// triangle's corner list.
    #[inline]
    fn vertex_move_triangles(mesh: &Mesh, i: usize, new: &Vec3, sc: &mut Scratch) -> bool {
        let ring = &mesh.rings[i];
        let d = ring.len();
        let nbpos = &sc.nbpos[..d];
        for (s, (slot, &q)) in sc.new_tri[..d].iter_mut().zip(ring.corner.iter()).enumerate() {
            let a = &nbpos[s];
            let b = &nbpos[if s + 1 == d { 0 } else { s + 1 }];
            *slot = match q {
                0 => TriGeom::new(new, a, b),
                1 => TriGeom::new(b, new, a),
                _ => TriGeom::new(a, b, new),
            };
            if slot.is_degenerate() {
                return false;
            }
        }
        true
    }

    /// Trial geometry of the moved vertex (`upto_ring == false`) or of the
    /// whole patch, appended to the scratch patch from its current length on.
    ///
    /// The moved vertex is summed over its new triangles in ring order, as
    /// [`Mesh::refresh_vertex_sums`] does. A neighbour `j = nb[s]` shares
    /// only triangles `s` and `s − 1` with the moved vertex, so its trial sums
    /// are its cached sums with those two shares swapped: no load of its own
    /// ring or of the other triangles around it. That differs from a re-sum
    /// by round-off, which [`Engine::refresh_caches`] removes every
    /// [`REFRESH_SWEEPS`] sweeps.
    #[inline]
    fn vertex_move_patch(mesh: &Mesh, i: usize, sc: &mut Scratch, upto_ring: bool) {
        let ring_i = &mesh.rings[i];
        let d = ring_i.len();
        if sc.patch_len == 0 {
            let mut acc = VertexAccumulator::new();
            for (g, &q) in sc.new_tri[..d].iter().zip(ring_i.corner.iter()) {
                acc.add(g, q as usize);
            }
            sc.push(i as u32, mesh.vgeom[i], acc);
        }
        if !upto_ring || sc.patch_len > 1 {
            return;
        }
        let (tri, corner) = (&ring_i.tri[..d], &ring_i.corner[..d]);
        for s in 0..d {
            let j = ring_i.nb[s] as usize;
            let sp = if s == 0 { d - 1 } else { s - 1 };
            // Triangle s is the cycle (i, nb[s], nb[s+1]) with i at corner
            // q: nb[s] sits at corner q + 1 there and at corner q' + 2 of
            // triangle s − 1 = (i, nb[s−1], nb[s]).
            let (q, qp) = (corner[s] as usize, corner[sp] as usize);
            let next = if q == 2 { 0 } else { q + 1 };
            let prev = if qp == 0 { 2 } else { qp - 1 };
            let mut acc = mesh.vsum[j];
            acc.replace(&mesh.tri_geom[tri[s] as usize], &sc.new_tri[s], next);
            acc.replace(&mesh.tri_geom[tri[sp] as usize], &sc.new_tri[sp], prev);
            sc.push(j as u32, mesh.vgeom[j], acc);
        }
    }

    /// Prices moving vertex `i` to `new` into `sc`: `Err` with the outcome
    /// if a hard constraint or a term refuses it. The self-avoidance test
    /// runs here only with `avoid_first` (pricing and forced moves); a
    /// Metropolis trial runs it after an accepting decision (module docs).
    ///
    /// Always inlined: as one shared function its callees (the triangle
    /// constructors) stop being inlined and each trial copies its trial
    /// triangles through `memcpy` (+7 % instructions per vertex trial).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn vertex_price(
        mesh: &Mesh,
        cells: &CellList,
        c: &Constraints,
        terms: &T,
        level: GeometryLevel,
        i: usize,
        new: &Vec3,
        sc: &mut Scratch,
        avoid_first: bool,
        noise: f64,
    ) -> Result<Delta, (Outcome, Delta)> {
        if !Self::vertex_move_local_valid(mesh, c, i, new, &mut sc.nbpos) {
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        if avoid_first && !Self::vertex_move_avoids(mesh, cells, c, i, new) {
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        sc.patch_len = 0;
        if !Self::vertex_move_triangles(mesh, i, new, sc) {
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        if level >= GeometryLevel::MovedVertex {
            Self::vertex_move_patch(mesh, i, sc, level == GeometryLevel::Patch);
        }
        let mv = VertexMove {
            vertex: i,
            old_position: mesh.pos[i],
            new_position: *new,
            patch: sc.patch(),
            noise,
        };
        let delta = terms.vertex_move(mesh, &mv);
        if !delta.total().is_finite() {
            return Err((Outcome::Forbidden, delta));
        }
        Ok(delta)
    }

    /// Applies a priced vertex move (its trial state in `self.scratch`):
    /// completes the patch, lets the terms commit, updates mesh, caches,
    /// cell list and energy sums.
    #[inline]
    fn vertex_apply(&mut self, i: usize, new: Vec3, delta: Delta, noise: f64) {
        let sc = &mut self.scratch;
        Self::vertex_move_patch(&self.mesh, i, sc, true);
        let mv = VertexMove {
            vertex: i,
            old_position: self.mesh.pos[i],
            new_position: new,
            patch: sc.patch(),
            noise,
        };
        self.terms.commit(&self.mesh, &Change::VertexMove(mv));
        let m = &mut self.mesh;
        m.pos[i] = new;
        for (g, &t) in sc.new_tri.iter().zip(m.rings[i].tri.iter()) {
            m.tri_geom[t as usize].copy_from(g);
        }
        for (pv, acc) in sc.patch().iter().zip(&sc.sums) {
            m.vgeom[pv.index as usize] = pv.new;
            m.vsum[pv.index as usize] = *acc;
        }
        self.cells.relocate(i, &new);
        self.unrefreshed_moves += 1;
        self.energy_sum += delta.energy;
        self.work_sum += delta.work;
        if cfg!(debug_assertions) || self.config.check_invariants {
            self.assert_local_vertex(i);
        }
        if self.unrefreshed_moves >= self.refresh_after() {
            self.refresh_caches();
        }
    }

    /// One vertex-move trial of vertex `i` by displacement `d`, with the
    /// Metropolis decision drawn from `rng` (at most one uniform).
    pub fn try_vertex_move<R: Rng + ?Sized>(&mut self, i: usize, d: Vec3, rng: &mut R) -> Outcome {
        let o = self.vertex_decide(i, &d, rng);
        self.stats.vertex.record(o);
        o
    }

    #[inline]
    fn vertex_decide<R: Rng + ?Sized>(&mut self, i: usize, d: &Vec3, rng: &mut R) -> Outcome {
        let new = self.mesh.pos[i] + d;
        // Drawn before any test, so that the stream does not depend on
        // whether the move is valid.
        let noise = if self.req.noise { uniform(rng) } else { NO_NOISE };
        let c = &self.config.constraints;
        let priced = Self::vertex_price(
            &self.mesh,
            &self.cells,
            c,
            &self.terms,
            self.req.vertex_move,
            i,
            &new,
            &mut self.scratch,
            false,
            noise,
        );
        let delta = match priced {
            Ok(delta) => delta,
            Err((o, _)) => return o,
        };
        if !Self::metropolis(delta.total(), rng) {
            return Outcome::Rejected;
        }
        if !Self::vertex_move_avoids(&self.mesh, &self.cells, c, i, &new) {
            return Outcome::Invalid;
        }
        self.vertex_apply(i, new, delta, noise);
        Outcome::Accepted
    }

    /// Applies moving vertex `i` by `d` if the move satisfies every hard
    /// constraint and no term forbids it (non-finite price), whatever the
    /// Metropolis test would say (for tests and hosts); returns whether it
    /// did. Like an accepted trial, the move is priced, committed to the
    /// terms and added to the energy sums; counters are untouched.
    pub fn force_vertex_move(&mut self, i: usize, d: Vec3) -> bool {
        let new = self.mesh.pos[i] + d;
        let priced = Self::vertex_price(
            &self.mesh,
            &self.cells,
            &self.config.constraints,
            &self.terms,
            self.req.vertex_move,
            i,
            &new,
            &mut self.scratch,
            true,
            NO_NOISE,
        );
        match priced {
            Ok(delta) => {
                self.vertex_apply(i, new, delta, NO_NOISE);
                true
            }
            Err(_) => false,
        }
    }

    /// Prices moving vertex `i` by `d` without applying it or touching any
    /// counter (its trial buffers live on the stack, so `&self` suffices).
    /// A term with a random price sees the median draw
    /// ([`VertexMove::noise`] = 0.5).
    pub fn evaluate_vertex_move(&self, i: usize, d: Vec3) -> Proposal {
        self.evaluate_vertex_move_with_noise(i, d, NO_NOISE)
    }

    /// [`Self::evaluate_vertex_move`] with the variate `noise` (in `[0, 1)`)
    /// that a trial would have drawn, for checking terms with a random
    /// price.
    pub fn evaluate_vertex_move_with_noise(&self, i: usize, d: Vec3, noise: f64) -> Proposal {
        let mut sc = Scratch::new();
        let priced = Self::vertex_price(
            &self.mesh,
            &self.cells,
            &self.config.constraints,
            &self.terms,
            self.req.vertex_move,
            i,
            &(self.mesh.pos[i] + d),
            &mut sc,
            true,
            noise,
        );
        Self::proposal(priced)
    }

    // ------------------------------------------------------------------
    // bond flips
    // ------------------------------------------------------------------

    /// Topological validity and trial state of flipping bond `b` (into
    /// `ft`): `Err(true)` when the flip fails only on the degree cap,
    /// `Err(false)` for any other reason.
    fn flip_build(mesh: &Mesh, c: &Constraints, b: usize, ft: &mut FlipTrial) -> Result<(), bool> {
        let [i, k] = mesh.bonds[b];
        // Most flips fail on the new bond's length: test it first, from the
        // opposite-vertex table (no 1-ring is loaded for them).
        let [m, p] = mesh.opp[b];
        let d2 = dist2(&mesh.pos[m as usize], &mesh.pos[p as usize]);
        if !(d2 <= c.max_bond * c.max_bond && d2 >= c.min_bond * c.min_bond) {
            return Err(false);
        }
        let ri = &mesh.rings[i as usize];
        let di = ri.len();
        let a = ri.position(k).ok_or(false)?;
        let ap = if a == 0 { di - 1 } else { a - 1 };
        debug_assert!(ri.nb[if a + 1 == di { 0 } else { a + 1 }] == m && ri.nb[ap] == p);
        let (t1, t2) = (ri.tri[a], ri.tri[ap]);
        if m == p || mesh.rings[m as usize].position(p).is_some() {
            return Err(false);
        }
        if di <= MIN_DEGREE || mesh.rings[k as usize].len() <= MIN_DEGREE {
            return Err(false);
        }
        if mesh.rings[m as usize].len() >= MAX_DEGREE || mesh.rings[p as usize].len() >= MAX_DEGREE {
            return Err(true);
        }
        let tri_a = canonical_triangle([p, k, m]);
        let tri_b = canonical_triangle([m, i, p]);
        let tg = |t: [u32; 3]| {
            TriGeom::new(
                &mesh.pos[t[0] as usize],
                &mesh.pos[t[1] as usize],
                &mesh.pos[t[2] as usize],
            )
        };
        ft.geom_a = tg(tri_a);
        ft.geom_b = tg(tri_b);
        if ft.geom_a.is_degenerate() || ft.geom_b.is_degenerate() {
            return Err(false);
        }
        // New rings (see BondFlip for the labelling). Corner indices move
        // with their slots; only the slots of the two rewritten triangles
        // get new ones (t1 becomes tri_a, t2 becomes tri_b).
        let [r_i, r_k, r_m, r_p] = &mut ft.rings;
        r_i.clone_from(ri);
        r_i.nb.remove(a);
        r_i.tri.remove(a);
        r_i.corner.remove(a);
        r_i.corner[if ap < a { ap } else { ap - 1 }] = corner_of(&tri_b, i) as u8;
        r_k.clone_from(&mesh.rings[k as usize]);
        let dk = r_k.len();
        let bk = r_k.position(i).ok_or(false)?;
        let bkm = if bk == 0 { dk - 1 } else { bk - 1 };
        r_k.nb.remove(bk);
        r_k.tri.remove(bk);
        r_k.corner.remove(bk);
        r_k.corner[if bkm < bk { bkm } else { bkm - 1 }] = corner_of(&tri_a, k) as u8;
        r_m.clone_from(&mesh.rings[m as usize]);
        let cm = r_m.position(i).ok_or(false)?;
        r_m.tri[cm] = t2;
        r_m.corner[cm] = corner_of(&tri_b, m) as u8;
        r_m.nb.insert(cm + 1, p).map_err(|_| false)?;
        r_m.tri.insert(cm + 1, t1).map_err(|_| false)?;
        r_m.corner
            .insert(cm + 1, corner_of(&tri_a, m) as u8)
            .map_err(|_| false)?;
        r_p.clone_from(&mesh.rings[p as usize]);
        let ep = r_p.position(k).ok_or(false)?;
        r_p.tri[ep] = t1;
        r_p.corner[ep] = corner_of(&tri_a, p) as u8;
        r_p.nb.insert(ep + 1, m).map_err(|_| false)?;
        r_p.tri.insert(ep + 1, t2).map_err(|_| false)?;
        r_p.corner
            .insert(ep + 1, corner_of(&tri_b, p) as u8)
            .map_err(|_| false)?;
        r_i.rotate_canonical();
        r_k.rotate_canonical();
        r_m.rotate_canonical();
        r_p.rotate_canonical();
        (ft.i, ft.k, ft.m, ft.p) = (i, k, m, p);
        (ft.t1, ft.t2) = (t1, t2);
        (ft.tri_a, ft.tri_b) = (tri_a, tri_b);
        Ok(())
    }

    /// Trial geometry of the four quadrilateral vertices.
    fn flip_patch(mesh: &Mesh, ft: &FlipTrial, sc: &mut Scratch) {
        sc.patch_len = 0;
        for (n, &v) in [ft.i, ft.k, ft.m, ft.p].iter().enumerate() {
            let acc = vertex_sum_with(&ft.rings[n], |_, t| {
                if t == ft.t1 {
                    &ft.geom_a
                } else if t == ft.t2 {
                    &ft.geom_b
                } else {
                    &mesh.tri_geom[t as usize]
                }
            });
            sc.push(v, mesh.vgeom[v as usize], acc);
        }
    }

    /// Prices flipping bond `b`: the trial state goes into `ft` and `sc`
    /// (the patch only if the terms need it); `Err` with the outcome if the
    /// flip is invalid (`capped`: set when only the degree cap stops it) or
    /// forbidden. Always inlined, like [`Self::vertex_price`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn flip_price(
        mesh: &Mesh,
        c: &Constraints,
        terms: &T,
        level: GeometryLevel,
        b: usize,
        ft: &mut FlipTrial,
        sc: &mut Scratch,
        capped: &mut bool,
    ) -> Result<Delta, (Outcome, Delta)> {
        if let Err(cap) = Self::flip_build(mesh, c, b, ft) {
            *capped = cap;
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        sc.patch_len = 0;
        if level >= GeometryLevel::MovedVertex {
            Self::flip_patch(mesh, ft, sc);
        }
        let flip = BondFlip {
            bond: b,
            old: [ft.i, ft.k],
            new: [ft.m, ft.p],
            patch: sc.patch(),
        };
        let delta = terms.bond_flip(mesh, &flip);
        if !delta.total().is_finite() {
            return Err((Outcome::Forbidden, delta));
        }
        Ok(delta)
    }

    /// Prices flipping bond `b` with the engine's own trial buffers.
    #[inline]
    fn flip_price_here(&mut self, b: usize, capped: &mut bool) -> Result<Delta, (Outcome, Delta)> {
        Self::flip_price(
            &self.mesh,
            &self.config.constraints,
            &self.terms,
            self.req.flip,
            b,
            &mut self.flip,
            &mut self.scratch,
            capped,
        )
    }

    /// One flip trial of bond `b` (index into [`Mesh::bonds`]).
    pub fn try_flip<R: Rng + ?Sized>(&mut self, b: usize, rng: &mut R) -> Outcome {
        let mut capped = false;
        let o = match self.flip_price_here(b, &mut capped) {
            Err((o, _)) => o,
            Ok(delta) if Self::metropolis(delta.total(), rng) => {
                self.commit_flip(b, delta);
                Outcome::Accepted
            }
            Ok(_) => Outcome::Rejected,
        };
        self.stats.flip_degree_cap += capped as u64;
        self.stats.flip.record(o);
        o
    }

    /// Prices flipping bond `b` without applying it or touching a counter
    /// (its trial buffers live on the stack, so `&self` suffices).
    pub fn evaluate_flip(&self, b: usize) -> Proposal {
        let (mut ft, mut sc) = (FlipTrial::new(), Scratch::new());
        let c = &self.config.constraints;
        Self::proposal(Self::flip_price(
            &self.mesh,
            c,
            &self.terms,
            self.req.flip,
            b,
            &mut ft,
            &mut sc,
            &mut false,
        ))
    }

    /// Flips bond `b` if the flip is topologically and geometrically valid
    /// and no term forbids it, whatever the Metropolis test would say (for
    /// tests and hosts); returns whether it did. The same contract as
    /// [`Self::force_vertex_move`]: priced, committed to the terms, added to
    /// the energy sums; counters untouched.
    pub fn force_flip(&mut self, b: usize) -> bool {
        match self.flip_price_here(b, &mut false) {
            Ok(delta) => {
                self.commit_flip(b, delta);
                true
            }
            Err(_) => false,
        }
    }

    /// Applies a priced flip (trial state in `self.flip`): completes the
    /// patch, lets the terms commit, rewrites rings, triangles, bonds and
    /// caches, adds the price to the energy sums.
    fn commit_flip(&mut self, b: usize, delta: Delta) {
        if self.scratch.patch_len == 0 {
            Self::flip_patch(&self.mesh, &self.flip, &mut self.scratch);
        }
        let ft = &self.flip;
        let flip = BondFlip {
            bond: b,
            old: [ft.i, ft.k],
            new: [ft.m, ft.p],
            patch: self.scratch.patch(),
        };
        self.terms.commit(&self.mesh, &Change::BondFlip(flip));
        self.energy_sum += delta.energy;
        self.work_sum += delta.work;
        let m = &mut self.mesh;
        let sc = &self.scratch;
        let ft = &self.flip;
        let quad = [ft.i, ft.k, ft.m, ft.p];
        for (&v, r) in quad.iter().zip(&ft.rings) {
            m.rings[v as usize].clone_from(r);
        }
        // The two old triangles hold all five edges of the quadrilateral
        // but the new one, so their edge ids name every bond the flip
        // touches; their opposite vertices are re-read from the new rings.
        let (t1, t2) = (ft.t1 as usize, ft.t2 as usize);
        let old_edges = [(m.tris[t1], m.tri_bonds[t1]), (m.tris[t2], m.tri_bonds[t2])];
        let bond_of = |x: u32, y: u32| -> u32 {
            for (c, ids) in &old_edges {
                for e in 0..3 {
                    let (u, v) = (c[e], c[(e + 1) % 3]);
                    if (u == x && v == y) || (u == y && v == x) {
                        return ids[e];
                    }
                }
            }
            b as u32 // the new edge m–p
        };
        let ids = |t: [u32; 3]| [bond_of(t[0], t[1]), bond_of(t[1], t[2]), bond_of(t[2], t[0])];
        let (ids_a, ids_b) = (ids(ft.tri_a), ids(ft.tri_b));
        m.tri_bonds[t1] = ids_a;
        m.tri_bonds[t2] = ids_b;
        m.tris[t1] = ft.tri_a;
        m.tris[t2] = ft.tri_b;
        m.tri_geom[ft.t1 as usize] = ft.geom_a;
        m.tri_geom[ft.t2 as usize] = ft.geom_b;
        m.bonds[b] = [ft.m.min(ft.p), ft.m.max(ft.p)];
        for id in ids_a.into_iter().chain(ids_b) {
            m.opp[id as usize] = m.opposite_from_rings(id as usize);
        }
        for (pv, acc) in sc.patch().iter().zip(&sc.sums) {
            m.vgeom[pv.index as usize] = pv.new;
            m.vsum[pv.index as usize] = *acc;
        }
        if cfg!(debug_assertions) || self.config.check_invariants {
            self.assert_local_flip(quad);
        }
    }

    // ------------------------------------------------------------------
    // protein exchange
    // ------------------------------------------------------------------

    /// The exchange across bond `b`, if exactly one endpoint is a protein.
    #[inline]
    fn exchange_of(mesh: &Mesh, b: usize) -> Option<ProteinExchange> {
        let [u, v] = mesh.bonds[b];
        let (u, v) = (u as usize, v as usize);
        if mesh.protein[u] == mesh.protein[v] {
            return None;
        }
        let (from, to) = if mesh.protein[u] { (u, v) } else { (v, u) };
        Some(ProteinExchange {
            from,
            to,
            c: mesh.c[from],
        })
    }

    /// Prices the exchange across bond `b`.
    #[inline]
    fn exchange_price(&self, b: usize) -> Result<(ProteinExchange, Delta), (Outcome, Delta)> {
        let ex = Self::exchange_of(&self.mesh, b).ok_or((Outcome::Invalid, Delta::ZERO))?;
        let delta = self.terms.protein_exchange(&self.mesh, &ex);
        if !delta.total().is_finite() {
            return Err((Outcome::Forbidden, delta));
        }
        Ok((ex, delta))
    }

    /// One protein-exchange trial across bond `b`: if exactly one endpoint
    /// carries a protein, propose moving it (label and `c`) to the other.
    pub fn try_exchange<R: Rng + ?Sized>(&mut self, b: usize, rng: &mut R) -> Outcome {
        let o = match self.exchange_price(b) {
            Err((o, _)) => o,
            Ok((ex, delta)) if Self::metropolis(delta.total(), rng) => {
                self.terms.commit(&self.mesh, &Change::ProteinExchange(ex));
                self.mesh.set_protein(ex.to, Some(ex.c));
                self.mesh.set_protein(ex.from, None);
                self.energy_sum += delta.energy;
                self.work_sum += delta.work;
                Outcome::Accepted
            }
            Ok(_) => Outcome::Rejected,
        };
        self.stats.exchange.record(o);
        o
    }

    /// Prices a protein exchange across bond `b` without applying it.
    pub fn evaluate_exchange(&self, b: usize) -> Proposal {
        Self::proposal(self.exchange_price(b).map(|(_, d)| d))
    }

    // ------------------------------------------------------------------
    // invariants
    // ------------------------------------------------------------------

    /// Checks every invariant: topology, bond window, minimal distance,
    /// wall, cell-list filing, cached geometry (which must equal a
    /// from-scratch recomputation within 1e-12; the engine keeps it exact)
    /// and the terms' incremental state ([`EnergyTerm::state_deviation`]
    /// within 1e-9). O(N).
    pub fn check_invariants(&self) -> Result<(), InvariantError> {
        self.mesh.check_topology()?;
        let c = &self.config.constraints;
        let pos = self.mesh.positions();
        for b in self.mesh.bonds() {
            let d = libm::sqrt(dist2(&pos[b[0] as usize], &pos[b[1] as usize]));
            if !(d >= c.min_bond && d <= c.max_bond) {
                return Err(InvariantError::BondLength { bond: *b, length: d });
            }
        }
        for (i, p) in pos.iter().enumerate() {
            if !self.cells.is_filed_at(i, p) {
                return Err(InvariantError::CellList(i));
            }
            if let Some(w) = c.wall {
                if !(p.z >= w) {
                    return Err(InvariantError::BelowWall { vertex: i, z: p.z });
                }
            }
            let mut bad = None;
            self.cells
                .for_each_within(p, c.min_distance * c.min_distance, i as u32, pos, |j| bad = Some(j));
            if let Some(j) = bad {
                return Err(InvariantError::Overlap {
                    a: i,
                    b: j,
                    distance: libm::sqrt(dist2(p, &pos[j])),
                });
            }
        }
        let dev = self.mesh.cache_deviation();
        if !(dev <= 1e-12) {
            return Err(InvariantError::StaleCache { deviation: dev });
        }
        let dev = self.terms.state_deviation(&self.mesh);
        if !(dev <= 1e-9) {
            return Err(InvariantError::StaleTermState { deviation: dev });
        }
        Ok(())
    }

    fn assert_local_vertex(&self, i: usize) {
        let m = &self.mesh;
        for &t in m.rings[i].tri.iter() {
            let c = m.tris[t as usize];
            let g = TriGeom::new(&m.pos[c[0] as usize], &m.pos[c[1] as usize], &m.pos[c[2] as usize]);
            assert!(
                g == m.tri_geom[t as usize],
                "stale triangle cache at {t} after moving {i}"
            );
        }
        assert!(
            m.vertex_geometry_from_scratch(i) == m.vgeom[i],
            "stale vertex cache at {i} after moving it"
        );
        // The neighbours were updated incrementally: exact up to round-off.
        for &j in m.rings[i].nb.iter() {
            let dev = m.vertex_deviation(j as usize);
            assert!(
                dev <= 1e-12,
                "stale vertex cache at {j} after moving {i} (deviation {dev:e})"
            );
        }
        let c = &self.config.constraints;
        for &j in m.rings[i].nb.iter() {
            let d2 = dist2(&m.pos[i], &m.pos[j as usize]);
            assert!(d2 >= c.min_bond * c.min_bond && d2 <= c.max_bond * c.max_bond);
        }
    }

    fn assert_local_flip(&self, quad: [u32; 4]) {
        let m = &self.mesh;
        for &v in &quad {
            let v = v as usize;
            let ring = &m.rings[v];
            let d = ring.len();
            assert!((MIN_DEGREE..=MAX_DEGREE).contains(&d));
            for s in 0..d {
                let (x, y) = (ring.nb[s], ring.nb[(s + 1) % d]);
                assert_eq!(
                    m.tris[ring.tri[s] as usize],
                    canonical_triangle([v as u32, x, y]),
                    "ring/triangle mismatch at {v} after a flip"
                );
                let rx = &m.rings[x as usize];
                let k = rx.position(y).expect("orientation broken after a flip");
                assert_eq!(rx.nb[(k + 1) % rx.len()], v as u32, "orientation broken after a flip");
                let t = ring.tri[s] as usize;
                for e in 0..3 {
                    let (c, id) = (m.tris[t], m.tri_bonds[t][e] as usize);
                    let (u, w) = (c[e], c[(e + 1) % 3]);
                    assert_eq!(m.bonds[id], [u.min(w), u.max(w)], "stale edge id after a flip");
                    assert_eq!(
                        m.opp[id],
                        m.opposite_from_rings(id),
                        "stale opposite vertices after a flip"
                    );
                }
            }
            assert!(
                m.vertex_geometry_from_scratch(v) == m.vgeom[v],
                "stale vertex cache at {v} after a flip"
            );
        }
    }
}
