//! Move-set parameters, hard constraints and the engine configuration.

use crate::error::ParamError;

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
    /// Bonds in storage order from bond 0 in every sweep, interleaved with
    /// the vertex trials: after vertex trial `t` of `N`, the flip trials up
    /// to the `⌊(t + 1) F / N⌋`-th of the sweep's `F` are made. Still a
    /// fixed sequence of trials that each satisfy detailed balance. With
    /// sequential vertices on a spatially ordered mesh, the vertex trials
    /// and the flips work on the same region of memory at the same time, so
    /// a mesh larger than the caches is loaded once per sweep rather than
    /// once for the vertex moves and again for the flips.
    Interleaved,
}

/// How the trials of a sweep are arranged in space and time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Schedule {
    /// One sequence of trials over the whole mesh: the vertex trials in
    /// [`MoveParams::vertex_order`], then the flips in
    /// [`MoveParams::flip_order`] (the paper's sweep).
    #[default]
    Serial,
    /// The checkerboard schedule ([`Engine::sweep`](super::Engine::sweep),
    /// MODEL.md §4.5): space is cut into cubes of side
    /// [`MoveParams::cell_width`] under a grid offset drawn every sweep,
    /// the cubes are coloured by the parity of their three grid
    /// coordinates, and the eight colours take turns. Within a cube the
    /// vertices are tried in index order (a trial that would leave the cube
    /// is refused), then `flips_per_vertex · n` flips and
    /// `exchanges_per_vertex · n` exchanges of bonds proposed from the
    /// cube's `n` vertices. Cubes of one colour are too far apart for their
    /// moves to read what another writes, so they can run in any order or
    /// at once: the trajectory is the same for any number of threads, and
    /// each cube draws from its own random stream.
    Checkerboard,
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
    /// How a sweep's trials are arranged. The checkerboard schedule replaces
    /// `vertex_order` and `flip_order`, which must keep their defaults.
    #[cfg_attr(feature = "serde", serde(default))]
    pub schedule: Schedule,
    /// Side of the checkerboard's cubes, in `l_min`; 0 (the default) takes
    /// the smallest side that keeps cubes of one colour independent,
    /// `4 · max_bond` ([`MoveParams::min_cell_width`]). Larger cubes refuse
    /// fewer vertex trials at their faces and leave fewer cubes to share
    /// among threads.
    #[cfg_attr(feature = "serde", serde(default))]
    pub cell_width: f64,
}

impl MoveParams {
    /// The smallest side of a checkerboard cube for hard constraints `c`:
    /// `4 · max_bond`. A move made from a cube touches vertices at most one
    /// bond away from it (a flip's quadrilateral) and reads or writes data
    /// of their 1-rings; two such moves from cubes more than `4 · max_bond`
    /// apart therefore share nothing (MODEL.md §4.5).
    pub fn min_cell_width(c: &Constraints) -> f64 {
        4.0 * c.max_bond
    }

    /// The side of the checkerboard's cubes in use (`cell_width`, or the
    /// smallest allowed side when it is 0).
    pub fn effective_cell_width(&self, c: &Constraints) -> f64 {
        if self.cell_width == 0.0 {
            Self::min_cell_width(c)
        } else {
            self.cell_width
        }
    }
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
            schedule: Schedule::Serial,
            cell_width: 0.0,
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

/// Everything that configures an [`Engine`](super::Engine) besides the mesh and the terms.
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
    /// ([`Engine::renumber_spatially`](super::Engine::renumber_spatially)) after every this many sweeps, so that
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
        if m.schedule == Schedule::Checkerboard {
            let lo = MoveParams::min_cell_width(c);
            if !(m.cell_width == 0.0 || (m.cell_width >= lo && m.cell_width.is_finite())) {
                return err(
                    "cell_width",
                    m.cell_width,
                    "0 (automatic) or a finite side >= 4 * max_bond",
                );
            }
            if m.vertex_order != VertexOrder::Sequential {
                return err(
                    "vertex_order",
                    1.0,
                    "sequential with the checkerboard schedule (it orders the trials itself)",
                );
            }
            if m.flip_order != FlipOrder::Random {
                return err(
                    "flip_order",
                    1.0,
                    "random with the checkerboard schedule (it proposes the flips itself)",
                );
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
