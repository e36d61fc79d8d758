//! Scene files: the TOML format, its validation and the resolved scene.
//!
//! A scene is parsed into [`SceneFile`] (serde, `deny_unknown_fields`),
//! checked key by key, and resolved into a [`Scene`]: every default filled
//! in, every stage's physics complete. The resolved scene is what the run
//! loop, the checkpoint and `summary.json` carry. `std-runner/README.md`
//! documents the format with an example. [`parse_for_host`] reads the same
//! format for a host that steps the simulation itself (the C ABI).

use std::path::{Path, PathBuf};

use minicell::{Displacement, FlipOrder, MoveParams, Schedule, VertexOrder};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::placement::Placement;

/// The paper's time unit: τ = 2000 MC sweeps.
pub const SWEEPS_PER_TAU: u64 = 2000;

/// The largest allowed `max_bond_length` (dmax): √3 · l_min, beyond which a
/// vertex could pass through a triangle (MODEL.md §3.2).
pub const MAX_BOND_LIMIT: f64 = 1.732_050_807_568_877_2;

// ---------------------------------------------------------------------------
// file format (what serde reads)
// ---------------------------------------------------------------------------

/// A scene file as written by the user.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Free text for the reader.
    pub description: Option<String>,
    /// Seed of the single Xoshiro256++ stream (protein placement, moves);
    /// required (optional here so that a partial scene, laid over a host's
    /// parameters, still deserialises).
    pub seed: Option<u64>,
    /// The initial mesh (required, see `seed`).
    #[serde(default)]
    pub mesh: MeshSpec,
    /// Protein placement.
    #[serde(default)]
    pub proteins: ProteinSpec,
    /// Substrate plane and hard wall.
    #[serde(default)]
    pub substrate: SubstrateSpec,
    /// Energy and work terms (defaults for every stage).
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// Move set.
    #[serde(default)]
    pub moves: MovesSpec,
    /// Run length and output cadence.
    #[serde(default)]
    pub run: RunSpec,
    /// Optional stages (each: sweeps plus overrides of `[physics]`).
    #[serde(default, rename = "stage")]
    pub stages: Vec<StageSpec>,
}

/// `[mesh]`: exactly one of `nshell` and `input`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Subdivision of the pentagonal dipyramid (`N = 5 nshell² + 2`).
    pub nshell: Option<u64>,
    /// A VTU file (minicell snapshot or trisurf dump), relative to the scene file.
    pub input: Option<PathBuf>,
}

/// `[proteins]`: `count` or `density` (not both) and `spontaneous_curvature`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProteinSpec {
    /// Number of protein vertices `N_c`.
    pub count: Option<u64>,
    /// Fraction of protein vertices `ρ/100` (`N_c = round(density · N)`).
    pub density: Option<f64>,
    /// `c0`, the spontaneous curvature `C1 + C2` on protein vertices (default 1).
    #[serde(alias = "c0")]
    pub spontaneous_curvature: Option<f64>,
    /// `random` (default, MODEL.md §2.2), `patches` or `ring`: see
    /// [`crate::placement`].
    pub placement: Option<String>,
    /// `placement = "patches"`: the number of patches (default 1).
    pub patches: Option<u64>,
    /// `placement = "patches" | "ring"`: height above the lowest vertex of
    /// the patch centres / the ring (default: a quarter of the mesh height).
    pub height: Option<f64>,
}

/// `[substrate]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubstrateSpec {
    /// Height `z_ad` of the plane, or of the top of a sphere or cylinder
    /// (default: the lowest vertex of the initial mesh).
    #[serde(alias = "z_adhesion")]
    pub height: Option<f64>,
    /// Hard wall `z ≥ z_ad` (default: on iff some stage has adhesion or
    /// shear; only for `shape = "plane"`).
    pub wall: Option<bool>,
    /// "plane" (default), "sphere", "cylinder-x", "cylinder-y" or "stripes".
    pub shape: Option<String>,
    /// Radius of a sphere or cylinder (l_min).
    pub radius: Option<f64>,
    /// Horizontal position `[x, y]` of a sphere's centre or a cylinder's
    /// axis (default `[0, 0]`; a cylinder along x uses y, one along y uses x).
    pub center: Option<Vec<f64>>,
    /// Stripes: period along x (l_min).
    pub stripe_period: Option<f64>,
    /// Stripes: adhesive width of each stripe (l_min).
    pub stripe_width: Option<f64>,
}

/// `[physics]` (and `[stage.physics]`): every key optional; an absent or
/// zero strength means the term is not built.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    /// κ, bending rigidity (k_BT).
    #[serde(alias = "kappa")]
    pub bending_rigidity: Option<f64>,
    /// w, binding energy per protein–protein bond (k_BT).
    pub binding_energy: Option<f64>,
    /// F, active force per protein vertex (k_BT / l_min).
    pub active_force: Option<f64>,
    /// Normal used for the active work: "post-move" (reference) or "pre-move".
    pub active_force_normal: Option<String>,
    /// σ_F, standard deviation of the Gaussian noise on F per protein
    /// trial, truncated so that F + X ≥ 0 (k_BT / l_min, default 0: none).
    pub force_noise_sd: Option<f64>,
    /// E_ad, adhesion energy per adhered vertex (k_BT).
    pub adhesion_strength: Option<f64>,
    /// δz, range of the step adhesion potential (l_min, default 1).
    pub adhesion_cutoff: Option<f64>,
    /// a, shear-force gradient (k_BT / l_min²).
    pub shear_rate: Option<f64>,
    /// b, constant shear-force offset (k_BT / l_min, default 0).
    pub shear_offset: Option<f64>,
    /// Flow direction: `[x, y]`/`[x, y, 0]`, or "along" | "against" |
    /// "perpendicular" (relative to the polarity at the start of the stage).
    pub shear_direction: Option<toml::Value>,
    /// Cancel the net upward active force by a uniform counter-force on
    /// every vertex (default false).
    pub force_balance_z: Option<bool>,
    /// K_A, stiffness of the total-area constraint (k_BT / l_min⁴).
    pub area_stiffness: Option<f64>,
    /// A₀, target of the area constraint (l_min², default: the initial area).
    pub target_area: Option<f64>,
    /// K_s, local area-stretching modulus (k_BT / l_min²).
    pub stretching_modulus: Option<f64>,
    /// a₀, preferred vertex area of the stretching energy (l_min², default:
    /// the initial mean vertex area).
    pub stretching_vertex_area: Option<f64>,
    /// Δp, pressure difference inside minus outside (k_BT / l_min³).
    pub pressure_difference: Option<f64>,
    /// K_V, stiffness of the volume constraint (k_BT / l_min⁶).
    pub volume_stiffness: Option<f64>,
    /// V₀, target of the volume constraint (l_min³, default: the initial volume).
    pub target_volume: Option<f64>,
    /// V₀ as a reduced volume `V₀ / (4π R_A³ / 3)` with `R_A` from the
    /// initial area (instead of `target_volume`).
    pub reduced_volume: Option<f64>,
    /// Height of the lower hard plate (l_min).
    pub plate_bottom: Option<f64>,
    /// Height of the upper hard plate (l_min).
    pub plate_top: Option<f64>,
}

/// `[moves]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovesSpec {
    /// s, maximal trial displacement (default 0.15).
    #[serde(alias = "stepsize")]
    pub step_size: Option<f64>,
    /// l_max = dmax, maximal bond length (default 1.7).
    #[serde(alias = "dmax")]
    pub max_bond_length: Option<f64>,
    /// Flip trials per vertex per sweep (default 3).
    pub flips_per_vertex: Option<f64>,
    /// Protein-exchange trials per vertex per sweep (default 0: off, as in the paper).
    pub protein_exchanges_per_vertex: Option<f64>,
    /// "sequential" (default, reference) or "random".
    pub vertex_order: Option<String>,
    /// "reference" (default: radius s·U) or "uniform-ball".
    pub displacement: Option<String>,
    /// "random" (default, reference: each flip trial draws a bond),
    /// "sequential" (bonds in storage order) or "interleaved" (the same,
    /// between the vertex trials).
    pub flip_order: Option<String>,
    /// Renumber the mesh along a Hilbert curve every this many sweeps
    /// (default 0: never).
    pub renumber_every: Option<u64>,
    /// "serial" (default, the paper's sweep) or "checkerboard" (cubes that
    /// can run on several threads, `run.threads`; MODEL.md §4.5).
    pub schedule: Option<String>,
    /// Side of the checkerboard's cubes in l_min (default: 4 · max_bond_length).
    pub cell_width: Option<f64>,
}

/// `[run]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Total sweeps (only without `[[stage]]`).
    pub sweeps: Option<u64>,
    /// Sweeps per output frame (default 2000 = τ).
    pub frame_sweeps: Option<u64>,
    /// Write a VTU snapshot every this many frames (default 1).
    pub snapshot_every: Option<u64>,
    /// Re-centre the centre of mass at x = y = 0 at the start and after every
    /// frame (MODEL.md §7; default false).
    pub fix_com_xy: Option<bool>,
    /// Check every invariant at every frame (also `--check-invariants`).
    pub check_invariants: Option<bool>,
    /// Threads for the checkerboard schedule (default 1; 0: one per core).
    /// The trajectory does not depend on it.
    pub threads: Option<usize>,
}

/// One `[[stage]]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageSpec {
    /// Label for reports.
    pub name: Option<String>,
    /// Sweeps of this stage (> 0).
    pub sweeps: Option<u64>,
    /// Overrides of the top-level `[physics]` (not cumulative across stages).
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// Override of `run.fix_com_xy`.
    pub fix_com_xy: Option<bool>,
    /// Rigid rotation about z at the start of the stage: "polarity" (total
    /// active force along +x) or "body-axis" (long axis along x).
    pub orient: Option<String>,
}

// ---------------------------------------------------------------------------
// resolved scene
// ---------------------------------------------------------------------------

/// Where the initial mesh comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum MeshSource {
    /// `builder::dipyramid(nshell)`.
    Dipyramid {
        /// Subdivision.
        nshell: usize,
    },
    /// A VTU file (absolute or relative to the working directory).
    Vtu {
        /// The file.
        path: String,
    },
}

/// How proteins are placed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ProteinSource {
    /// `count` random vertices get `c0` (MODEL.md §2.2), from the scene's RNG stream.
    Random {
        /// `N_c`.
        count: usize,
        /// `c0`.
        c0: f64,
    },
    /// Taken from the input VTU's `spontaneous_curvature` (protein ⇔ c ≠ 0).
    FromInput,
}

/// The flow direction of a stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ShearDirection {
    /// A fixed horizontal unit vector.
    Absolute([f64; 3]),
    /// Along the polarity (the xy total active force) at the stage start.
    Along,
    /// Against the polarity.
    Against,
    /// The polarity turned by +90° about +z.
    Perpendicular,
}

impl ShearDirection {
    /// True if it needs the polarity to be resolved.
    pub fn is_relative(&self) -> bool {
        !matches!(self, ShearDirection::Absolute(_))
    }

    /// The absolute direction given the polarity `p` (xy unit vector).
    pub fn resolve(&self, p: [f64; 2]) -> [f64; 3] {
        match *self {
            ShearDirection::Absolute(v) => v,
            ShearDirection::Along => [p[0], p[1], 0.0],
            ShearDirection::Against => [-p[0], -p[1], 0.0],
            ShearDirection::Perpendicular => [-p[1], p[0], 0.0],
        }
    }
}

impl std::fmt::Display for ShearDirection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShearDirection::Absolute(v) => write!(f, "({}, {}, {})", v[0], v[1], v[2]),
            ShearDirection::Along => f.write_str("along the polarity"),
            ShearDirection::Against => f.write_str("against the polarity"),
            ShearDirection::Perpendicular => f.write_str("perpendicular to the polarity (+90° about z)"),
        }
    }
}

/// Which normal the active work uses (MODEL.md §5c).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum NormalChoice {
    /// The normal of the trial geometry (reference).
    PostMove,
    /// The normal before the move.
    PreMove,
}

/// The substrate's shape (`substrate.shape`); its top (or plane) is at the
/// substrate height.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum SubstrateShape {
    /// The plane `z = z_ad` (the paper's substrate: [`minicell::adhesion`]
    /// and the hard wall).
    #[default]
    Plane,
    /// A sphere touching `z = z_ad` from below.
    Sphere {
        /// Radius.
        radius: f64,
        /// Horizontal position of the centre.
        center: [f64; 2],
    },
    /// A cylinder along x whose top line is at `z = z_ad`.
    CylinderX {
        /// Radius.
        radius: f64,
        /// The axis' y.
        y: f64,
    },
    /// A cylinder along y whose top line is at `z = z_ad`.
    CylinderY {
        /// Radius.
        radius: f64,
        /// The axis' x.
        x: f64,
    },
    /// The plane `z = z_ad`, adhesive only on stripes along y.
    Stripes {
        /// Period along x.
        period: f64,
        /// Adhesive width of each stripe.
        width: f64,
    },
}

impl SubstrateShape {
    /// True for the paper's plane.
    pub fn is_plane(&self) -> bool {
        *self == SubstrateShape::Plane
    }
}

/// The total-area constraint of a stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AreaPhysics {
    /// K_A (> 0).
    pub stiffness: f64,
    /// A₀; `None`: the area of the initial mesh.
    pub target: Option<f64>,
}

/// The local stretching energy of a stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StretchingPhysics {
    /// K_s (> 0).
    pub modulus: f64,
    /// a₀; `None`: the mean vertex area of the initial mesh.
    pub vertex_area: Option<f64>,
}

/// What the volume constraint holds the volume at.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum VolumeTarget {
    /// The volume of the initial mesh.
    Initial,
    /// A volume.
    Volume(f64),
    /// A reduced volume, with `R_A` from the area of the initial mesh.
    Reduced(f64),
}

/// The volume constraint of a stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VolumePhysics {
    /// K_V (> 0).
    pub stiffness: f64,
    /// V₀.
    pub target: VolumeTarget,
}

/// What the initial mesh is, for the defaults of the area, stretching and
/// volume terms (resolved once the mesh is built).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitialGeometry {
    /// `Σ_i A_i`.
    pub area: f64,
    /// The enclosed volume.
    pub volume: f64,
    /// The number of vertices.
    pub vertices: usize,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// The complete physics of one stage. A zero strength means "not built".
///
/// The terms beyond the paper's model are `None` (and left out of the
/// serialised form) unless the scene sets them, so scenes without them
/// serialise as before.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Physics {
    /// κ.
    pub bending_rigidity: f64,
    /// w.
    pub binding_energy: f64,
    /// F.
    pub active_force: f64,
    /// Normal timing of the active work.
    pub active_force_normal: NormalChoice,
    /// σ_F (0: no force noise).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub force_noise_sd: f64,
    /// E_ad.
    pub adhesion_strength: f64,
    /// δz.
    pub adhesion_cutoff: f64,
    /// a.
    pub shear_rate: f64,
    /// b.
    pub shear_offset: f64,
    /// Flow direction.
    pub shear_direction: ShearDirection,
    /// The active force is z-balanced.
    #[serde(default, skip_serializing_if = "is_false")]
    pub force_balance_z: bool,
    /// Total-area constraint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area: Option<AreaPhysics>,
    /// Local area stretching.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stretching: Option<StretchingPhysics>,
    /// Δp (never `Some(0)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_difference: Option<f64>,
    /// Volume constraint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume: Option<VolumePhysics>,
    /// Hard plates `[bottom, top]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plates: Option<[f64; 2]>,
}

impl Physics {
    /// True if the shear term is built (a > 0 or b > 0).
    pub fn shear_on(&self) -> bool {
        self.shear_rate > 0.0 || self.shear_offset > 0.0
    }

    /// True if a term of the stage takes a default from the initial mesh.
    pub fn needs_initial_geometry(&self) -> bool {
        self.area.is_some_and(|a| a.target.is_none())
            || self.stretching.is_some_and(|s| s.vertex_area.is_none())
            || self
                .volume
                .is_some_and(|v| !matches!(v.target, VolumeTarget::Volume(_)))
    }
}

/// How a stage orients the vesicle at its start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Orient {
    /// No rotation.
    None,
    /// Rotate about z (through the CoM) so that the xy total active force points along +x.
    Polarity,
    /// Rotate so that the body axis (gyration tensor) lies along x.
    BodyAxis,
}

/// One resolved stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stage {
    /// Label.
    pub name: String,
    /// Sweeps.
    pub sweeps: u64,
    /// Physics.
    pub physics: Physics,
    /// Re-centre x–y at the start and after every frame.
    pub fix_com_xy: bool,
    /// Rotation at the start.
    pub orient: Orient,
}

/// A fully resolved scene: what the run loop, the checkpoint and
/// `summary.json` carry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The scene file it was read from.
    pub source: String,
    /// Description.
    pub description: String,
    /// RNG seed.
    pub seed: u64,
    /// Initial mesh.
    pub mesh: MeshSource,
    /// Proteins.
    pub proteins: ProteinSource,
    /// Where random-source proteins go (seeded placements, see
    /// [`crate::placement`]).
    #[serde(default)]
    pub placement: Placement,
    /// Substrate height `z_ad` (resolved once the mesh is built; `None` before).
    pub substrate_height: Option<f64>,
    /// The substrate's shape.
    #[serde(default, skip_serializing_if = "SubstrateShape::is_plane")]
    pub substrate_shape: SubstrateShape,
    /// The initial mesh's area, volume and size, resolved with the mesh
    /// when a stage's term takes a default from them (`None` otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_geometry: Option<InitialGeometry>,
    /// Hard wall at the substrate.
    pub wall: bool,
    /// Move set.
    pub moves: MovesResolved,
    /// Sweeps per frame.
    pub frame_sweeps: u64,
    /// Snapshot every this many frames.
    pub snapshot_every: u64,
    /// Full invariant check at every frame.
    pub check_invariants: bool,
    /// Threads for the checkerboard schedule (`None`: 1; `Some(0)`: one per
    /// core). Not part of the physics: any value gives the same trajectory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    /// The stages (at least one).
    pub stages: Vec<Stage>,
}

/// The longest step size that cannot carry a vertex through a face of the
/// bond window `[1, l_max]`: `2 √(1 − l_max²/3)` (0.383 for l_max = 1.7).
/// The kernel refuses step sizes from this bound on.
pub fn no_tunnelling_step(max_bond_length: f64) -> f64 {
    2.0 * (1.0 - max_bond_length * max_bond_length / 3.0).max(0.0).sqrt()
}

/// Resolved move parameters (serialisable mirror of the engine's).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MovesResolved {
    /// s.
    pub step_size: f64,
    /// l_max.
    pub max_bond_length: f64,
    /// Flips per vertex per sweep.
    pub flips_per_vertex: f64,
    /// Protein exchanges per vertex per sweep.
    pub protein_exchanges_per_vertex: f64,
    /// Random vertex order instead of sequential.
    pub random_order: bool,
    /// Uniform-in-ball displacement instead of the reference rule.
    pub uniform_ball: bool,
    /// Flip trials visit bonds in storage order instead of drawing them.
    #[serde(default)]
    pub sequential_flips: bool,
    /// Flip trials in storage order, interleaved with the vertex trials
    /// (`moves.flip_order = "interleaved"`; `sequential_flips` is then false).
    #[serde(default, skip_serializing_if = "is_false")]
    pub interleaved_flips: bool,
    /// Sweeps between spatial renumberings (0: never).
    #[serde(default)]
    pub renumber_every: u64,
    /// The checkerboard schedule (`moves.schedule = "checkerboard"`).
    #[serde(default, skip_serializing_if = "is_false")]
    pub checkerboard: bool,
    /// Side of its cubes (0: the smallest allowed, 4 · l_max).
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub cell_width: f64,
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

impl MovesResolved {
    /// The engine's move parameters.
    pub fn engine_moves(&self) -> MoveParams {
        MoveParams {
            step_size: self.step_size,
            displacement: if self.uniform_ball {
                Displacement::UniformBall
            } else {
                Displacement::Reference
            },
            vertex_order: if self.random_order {
                VertexOrder::Random
            } else {
                VertexOrder::Sequential
            },
            flips_per_vertex: self.flips_per_vertex,
            exchanges_per_vertex: self.protein_exchanges_per_vertex,
            flip_order: if self.interleaved_flips {
                FlipOrder::Interleaved
            } else if self.sequential_flips {
                FlipOrder::Sequential
            } else {
                FlipOrder::Random
            },
            schedule: if self.checkerboard {
                Schedule::Checkerboard
            } else {
                Schedule::Serial
            },
            cell_width: self.cell_width,
        }
    }
}

impl Scene {
    /// Total sweeps of all stages.
    pub fn total_sweeps(&self) -> u64 {
        self.stages.iter().map(|s| s.sweeps).sum()
    }

    /// Global sweep at which stage `k` starts.
    pub fn stage_start(&self, k: usize) -> u64 {
        self.stages[..k].iter().map(|s| s.sweeps).sum()
    }

    /// True if some stage has adhesion or shear (the default for the wall),
    /// or the substrate has a shape (it is an obstacle in every stage).
    pub fn uses_substrate(&self) -> bool {
        !self.substrate_shape.is_plane()
            || self
                .stages
                .iter()
                .any(|s| s.physics.adhesion_strength != 0.0 || s.physics.shear_on())
    }

    /// True if some stage's term takes a default from the initial mesh
    /// ([`Scene::initial_geometry`] must then be resolved).
    pub fn needs_initial_geometry(&self) -> bool {
        self.stages.iter().any(|s| s.physics.needs_initial_geometry())
    }

    /// The substrate height that adhesion observables and `adhered` flags
    /// are measured against: set when the scene has a wall or some stage
    /// uses the substrate, `None` otherwise.
    pub fn adhesion_plane(&self) -> Option<f64> {
        if self.wall || self.uses_substrate() {
            self.substrate_height
        } else {
            None
        }
    }
}

// ---------------------------------------------------------------------------
// parsing and validation
// ---------------------------------------------------------------------------

/// Reads and validates a scene file. Paths inside it (`mesh.input`) are
/// resolved relative to the scene file's directory.
pub fn load(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read the scene file", &e))?;
    parse(path, &text)
}

/// Parses and validates scene text; `path` names it in messages and anchors
/// relative paths.
pub fn parse(path: &Path, text: &str) -> Result<Scene> {
    let file: SceneFile = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    resolve(path, file, false)
}

/// Parses and validates scene text for a host that steps the simulation
/// itself: the format, keys, checks and messages of [`parse`], except that
/// the run length may be left out (`run.sweeps`; a stage without it then
/// has `sweeps = 0`). The keys of `text` are laid over `base` (a table of
/// the same format, e.g. the host's current parameters): a key of `text`
/// replaces that of `base`, a table merges key by key. Syntax, unknown keys
/// and wrong types are reported against `text`'s own lines.
pub fn parse_for_host(path: &Path, text: &str, base: &toml::Table) -> Result<Scene> {
    // deserialised alone first, so that a bad key is reported at its line
    let _: SceneFile = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    let own: toml::Table = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    let mut merged = base.clone();
    lay_over(&mut merged, own);
    let file: SceneFile = toml::Value::Table(merged)
        .try_into()
        .map_err(|e: toml::de::Error| Error::input(format!("{}: {}", path.display(), e.message().trim())))?;
    resolve(path, file, true)
}

/// `top`'s keys replace `bottom`'s; tables (not arrays of tables) merge.
fn lay_over(bottom: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (bottom.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => lay_over(b, t),
            (_, v) => {
                bottom.insert(k, v);
            }
        }
    }
}

/// Turns a TOML/serde error into one line: `FILE:LINE:COL: key `K`: MESSAGE`.
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    let msg = e.message().trim().to_string();
    let Some(span) = e.span() else {
        return Error::input(format!("{}: {msg}", path.display()));
    };
    let start = span.start.min(text.len());
    let line_no = text[..start].matches('\n').count() + 1;
    let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let col = text[line_start..start].chars().count() + 1;
    let line = text[line_start..].lines().next().unwrap_or("");
    let key = key_at(text, line_start, line);
    let value = line.split_once('=').map(|(_, v)| v.trim()).filter(|v| !v.is_empty());
    let mut out = format!("{}:{line_no}:{col}:", path.display());
    if let Some(k) = key {
        out.push_str(&format!(" key `{k}`"));
        if let Some(v) = value {
            out.push_str(&format!(" = {v}"));
        }
        out.push(':');
    }
    out.push(' ');
    out.push_str(&msg);
    Error::input(out)
}

/// The dotted key of the line at `line_start` (table header above + key).
fn key_at(text: &str, line_start: usize, line: &str) -> Option<String> {
    let trimmed = line.trim();
    let header_name = |l: &str| -> Option<String> {
        let l = l.trim();
        if l.starts_with('[') {
            Some(l.trim_matches(|c| c == '[' || c == ']').trim().to_string())
        } else {
            None
        }
    };
    if let Some(h) = header_name(trimmed) {
        return Some(h);
    }
    let key = trimmed.split_once('=').map(|(k, _)| k.trim().to_string())?;
    let header = text[..line_start]
        .lines()
        .rev()
        .find_map(|l| header_name(l.split('#').next().unwrap_or("")));
    Some(match header {
        Some(h) if !h.is_empty() => format!("{h}.{key}"),
        _ => key,
    })
}

struct Ctx<'a> {
    file: &'a Path,
}

impl Ctx<'_> {
    fn range(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> Error {
        Error::range(self.file, key, value, allowed)
    }

    fn finite(&self, key: &str, v: f64, ok: bool, allowed: &str) -> Result<f64> {
        if v.is_finite() && ok {
            Ok(v)
        } else {
            Err(self.range(key, v, allowed))
        }
    }

    fn choice<'s>(&self, key: &str, v: &'s str, allowed: &[&str]) -> Result<&'s str> {
        if allowed.contains(&v) {
            Ok(v)
        } else {
            let list = allowed
                .iter()
                .map(|a| format!("\"{a}\""))
                .collect::<Vec<_>>()
                .join(" | ");
            Err(Error::input(format!(
                "{}: {key} = \"{v}\" is not allowed (allowed: {list})",
                self.file.display()
            )))
        }
    }
}

fn resolve(path: &Path, f: SceneFile, host: bool) -> Result<Scene> {
    let cx = Ctx { file: path };
    let seed = f.seed.ok_or_else(|| {
        Error::input(format!(
            "{}: seed is missing (a whole number: the seed of the scene's random stream)",
            path.display()
        ))
    })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();

    let mesh = match (f.mesh.nshell, &f.mesh.input) {
        (Some(_), Some(_)) => {
            return Err(Error::input(format!(
                "{}: mesh: give either nshell or input, not both",
                path.display()
            )))
        }
        (None, None) => {
            return Err(Error::input(format!(
                "{}: mesh: missing nshell (dipyramid subdivision) or input (a VTU file)",
                path.display()
            )))
        }
        (Some(n), None) => {
            if !(1..=300).contains(&n) {
                return Err(cx.range("mesh.nshell", n, "1 ..= 300"));
            }
            MeshSource::Dipyramid { nshell: n as usize }
        }
        (None, Some(p)) => {
            let full = if p.is_absolute() { p.clone() } else { base.join(p) };
            MeshSource::Vtu {
                path: full.to_string_lossy().into_owned(),
            }
        }
    };

    let c0 = match f.proteins.spontaneous_curvature {
        Some(c) => cx.finite("proteins.spontaneous_curvature", c, c != 0.0, "a finite number ≠ 0")?,
        None => 1.0,
    };
    let proteins = match (&mesh, f.proteins.count, f.proteins.density) {
        (_, Some(_), Some(_)) => {
            return Err(Error::input(format!(
                "{}: proteins: give either count or density, not both",
                path.display()
            )))
        }
        (MeshSource::Vtu { .. }, Some(_), _) | (MeshSource::Vtu { .. }, _, Some(_)) => {
            return Err(Error::input(format!(
                "{}: proteins: with mesh.input the proteins come from the file's spontaneous_curvature array; remove proteins.count/density",
                path.display()
            )))
        }
        (MeshSource::Vtu { .. }, None, None) => ProteinSource::FromInput,
        (MeshSource::Dipyramid { nshell }, count, density) => {
            let n = minicell::builder::dipyramid_vertex_count(*nshell);
            let count = match (count, density) {
                (Some(c), _) => {
                    if c as usize > n {
                        return Err(cx.range(
                            "proteins.count",
                            c,
                            &format!("0 ..= {n}, the number of vertices of the nshell = {nshell} mesh"),
                        ));
                    }
                    c as usize
                }
                (None, Some(d)) => {
                    cx.finite("proteins.density", d, (0.0..=1.0).contains(&d), "0 ..= 1 (a fraction: 0.0345 for ρ = 3.45 %)")?;
                    (d * n as f64).round() as usize
                }
                (None, None) => 0,
            };
            ProteinSource::Random { count, c0 }
        }
    };
    let placement = resolve_placement(&cx, &f.proteins, &mesh)?;

    let base_physics = physics_from(&cx, "physics", &f.physics, None)?;

    let m = &f.moves;
    let flip_order = match m.flip_order.as_deref() {
        Some(s) => cx.choice("moves.flip_order", s, &["random", "sequential", "interleaved"])?,
        None => "random",
    };
    let moves = MovesResolved {
        step_size: match m.step_size {
            Some(s) => cx.finite("moves.step_size", s, s > 0.0 && s <= 1.0, "0 < step_size ≤ 1")?,
            None => 0.15,
        },
        max_bond_length: match m.max_bond_length {
            Some(d) => cx.finite(
                "moves.max_bond_length",
                d,
                d > 1.0 && d < MAX_BOND_LIMIT,
                "1 < max_bond_length (dmax) < √3 = 1.7320508",
            )?,
            None => 1.7,
        },
        flips_per_vertex: match m.flips_per_vertex {
            Some(x) => cx.finite("moves.flips_per_vertex", x, (0.0..=1000.0).contains(&x), "0 ..= 1000")?,
            None => 3.0,
        },
        protein_exchanges_per_vertex: match m.protein_exchanges_per_vertex {
            Some(x) => cx.finite(
                "moves.protein_exchanges_per_vertex",
                x,
                (0.0..=1000.0).contains(&x),
                "0 ..= 1000",
            )?,
            None => 0.0,
        },
        random_order: match m.vertex_order.as_deref() {
            Some(s) => cx.choice("moves.vertex_order", s, &["sequential", "random"])? == "random",
            None => false,
        },
        uniform_ball: match m.displacement.as_deref() {
            Some(s) => cx.choice("moves.displacement", s, &["reference", "uniform-ball"])? == "uniform-ball",
            None => false,
        },
        sequential_flips: flip_order == "sequential",
        interleaved_flips: flip_order == "interleaved",
        renumber_every: m.renumber_every.unwrap_or(0),
        checkerboard: match m.schedule.as_deref() {
            Some(s) => cx.choice("moves.schedule", s, &["serial", "checkerboard"])? == "checkerboard",
            None => false,
        },
        cell_width: 0.0,
    };
    let mut moves = moves;
    if let Some(w) = m.cell_width {
        let lo = 4.0 * moves.max_bond_length;
        if !moves.checkerboard {
            return Err(cx.range(
                "moves.cell_width",
                w,
                "only with moves.schedule = \"checkerboard\" (the serial schedule has no cubes)",
            ));
        }
        moves.cell_width = cx.finite(
            "moves.cell_width",
            w,
            w >= lo,
            &format!("≥ 4 · max_bond_length = {lo} (cubes of one colour must not share a 2-ring)"),
        )?;
    }
    if moves.checkerboard {
        if moves.random_order {
            return Err(cx.range(
                "moves.vertex_order",
                "\"random\"",
                "\"sequential\" with moves.schedule = \"checkerboard\" (each cube tries its vertices in index order)",
            ));
        }
        if flip_order != "random" {
            return Err(cx.range(
                "moves.flip_order",
                format!("\"{flip_order}\""),
                "\"random\" with moves.schedule = \"checkerboard\" (each cube proposes its own flips)",
            ));
        }
    }

    let bound = no_tunnelling_step(moves.max_bond_length);
    if !(moves.step_size < bound) {
        return Err(cx.range(
            "moves.step_size",
            moves.step_size,
            &format!(
                "0 < step_size < {bound:.4} = 2·√(1 − max_bond_length²/3) for max_bond_length = {}; a longer step can carry a vertex through a face",
                moves.max_bond_length
            ),
        ));
    }

    let r = &f.run;
    let frame_sweeps = r.frame_sweeps.unwrap_or(SWEEPS_PER_TAU);
    if frame_sweeps == 0 {
        return Err(cx.range("run.frame_sweeps", 0, "≥ 1"));
    }
    let snapshot_every = r.snapshot_every.unwrap_or(1);
    if snapshot_every == 0 {
        return Err(cx.range("run.snapshot_every", 0, "≥ 1 (frames)"));
    }
    let fix = r.fix_com_xy.unwrap_or(false);
    if let Some(t) = r.threads {
        if t != 1 && !moves.checkerboard {
            return Err(cx.range(
                "run.threads",
                t,
                "1 unless moves.schedule = \"checkerboard\" (the serial schedule runs on one thread)",
            ));
        }
        if t > 1024 {
            return Err(cx.range("run.threads", t, "0 (one per core) ..= 1024"));
        }
    }

    let mut stages = Vec::new();
    if f.stages.is_empty() {
        let sweeps = match r.sweeps {
            None if host => 0,
            s => s.ok_or_else(|| {
                Error::input(format!(
                    "{}: run.sweeps is missing (or give [[stage]] tables with their own sweeps)",
                    path.display()
                ))
            })?,
        };
        if sweeps == 0 && !host {
            return Err(cx.range("run.sweeps", 0, "≥ 1"));
        }
        stages.push(Stage {
            name: "main".into(),
            sweeps,
            physics: base_physics,
            fix_com_xy: fix,
            orient: Orient::None,
        });
    } else {
        if r.sweeps.is_some() {
            return Err(Error::input(format!(
                "{}: run.sweeps cannot be combined with [[stage]]: give each stage its sweeps",
                path.display()
            )));
        }
        for (k, s) in f.stages.iter().enumerate() {
            let key = |name: &str| format!("stage[{k}].{name}");
            let sweeps = s
                .sweeps
                .ok_or_else(|| Error::input(format!("{}: {} is missing", path.display(), key("sweeps"))))?;
            if sweeps == 0 {
                return Err(cx.range(&key("sweeps"), 0, "≥ 1"));
            }
            let physics = physics_from(&cx, &format!("stage[{k}].physics"), &s.physics, Some(&f.physics))?;
            let orient = match s.orient.as_deref() {
                None | Some("none") => Orient::None,
                Some(o) => match cx.choice(&key("orient"), o, &["none", "polarity", "body-axis"])? {
                    "polarity" => Orient::Polarity,
                    _ => Orient::BodyAxis,
                },
            };
            stages.push(Stage {
                name: s.name.clone().unwrap_or_else(|| format!("stage {k}")),
                sweeps,
                physics,
                fix_com_xy: s.fix_com_xy.unwrap_or(fix),
                orient,
            });
        }
    }
    for (k, s) in stages.iter().enumerate() {
        let where_ = if f.stages.is_empty() {
            "physics".to_string()
        } else {
            format!("stage[{k}]")
        };
        if (s.physics.shear_on() && s.physics.shear_direction.is_relative() || s.orient == Orient::Polarity)
            && s.physics.active_force == 0.0
        {
            return Err(Error::input(format!(
                "{}: {where_}: a shear direction relative to the polarity or orient = \"polarity\" needs active_force > 0 (the polarity is the direction of the total active force)",
                path.display()
            )));
        }
    }

    let mut scene = Scene {
        source: path.to_string_lossy().into_owned(),
        description: f.description.unwrap_or_default(),
        seed,
        mesh,
        proteins,
        placement,
        substrate_height: None,
        substrate_shape: SubstrateShape::Plane,
        initial_geometry: None,
        wall: false,
        moves,
        frame_sweeps,
        snapshot_every,
        check_invariants: r.check_invariants.unwrap_or(false),
        threads: r.threads,
        stages,
    };
    if let Some(h) = f.substrate.height {
        cx.finite("substrate.height", h, true, "a finite number")?;
        scene.substrate_height = Some(h);
    }
    scene.substrate_shape = substrate_shape_from(&cx, &f.substrate)?;
    scene.wall = if scene.substrate_shape.is_plane() {
        f.substrate.wall.unwrap_or_else(|| scene.uses_substrate())
    } else {
        false
    };
    Ok(scene)
}

/// `substrate.shape` and its parameters.
fn substrate_shape_from(cx: &Ctx<'_>, s: &SubstrateSpec) -> Result<SubstrateShape> {
    const SHAPES: [&str; 5] = ["plane", "sphere", "cylinder-x", "cylinder-y", "stripes"];
    let name = cx.choice("substrate.shape", s.shape.as_deref().unwrap_or("plane"), &SHAPES)?;
    let file = cx.file.display();
    let misplaced = |key: &str, for_: &str| {
        Error::input(format!(
            "{file}: substrate.{key} is for substrate.shape = {for_}, not \"{name}\""
        ))
    };
    let round = matches!(name, "sphere" | "cylinder-x" | "cylinder-y");
    if !round {
        if s.radius.is_some() {
            return Err(misplaced("radius", "\"sphere\" | \"cylinder-x\" | \"cylinder-y\""));
        }
        if s.center.is_some() {
            return Err(misplaced("center", "\"sphere\" | \"cylinder-x\" | \"cylinder-y\""));
        }
    }
    if name != "stripes" {
        if s.stripe_period.is_some() {
            return Err(misplaced("stripe_period", "\"stripes\""));
        }
        if s.stripe_width.is_some() {
            return Err(misplaced("stripe_width", "\"stripes\""));
        }
    }
    if name != "plane" && s.wall.is_some() {
        return Err(Error::input(format!(
            "{file}: substrate.wall is for substrate.shape = \"plane\" (a \"{name}\" substrate is a hard surface by itself)"
        )));
    }
    let needed = |key: &str, v: Option<f64>, what: &str| {
        v.ok_or_else(|| {
            Error::input(format!(
                "{file}: substrate.{key} is missing: substrate.shape = \"{name}\" needs {what}"
            ))
        })
    };
    if round {
        let r = needed("radius", s.radius, "a radius > 0 (l_min)")?;
        let radius = cx.finite("substrate.radius", r, r > 0.0, "a finite number > 0 (l_min)")?;
        let center = match &s.center {
            None => [0.0, 0.0],
            Some(c) => match c.as_slice() {
                [x, y] if x.is_finite() && y.is_finite() => [*x, *y],
                _ => {
                    let shown = c.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
                    return Err(cx.range(
                        "substrate.center",
                        format!("[{shown}]"),
                        "[x, y], two finite numbers (the horizontal position of the centre or axis)",
                    ));
                }
            },
        };
        return Ok(match name {
            "sphere" => SubstrateShape::Sphere { radius, center },
            "cylinder-x" => SubstrateShape::CylinderX { radius, y: center[1] },
            _ => SubstrateShape::CylinderY { radius, x: center[0] },
        });
    }
    if name == "stripes" {
        let p = needed("stripe_period", s.stripe_period, "a stripe period > 0 (l_min)")?;
        let period = cx.finite("substrate.stripe_period", p, p > 0.0, "a finite number > 0 (l_min)")?;
        let w = needed("stripe_width", s.stripe_width, "a stripe width (l_min)")?;
        let width = cx.finite(
            "substrate.stripe_width",
            w,
            w > 0.0 && w <= period,
            &format!("0 < stripe_width ≤ stripe_period = {period}"),
        )?;
        return Ok(SubstrateShape::Stripes { period, width });
    }
    Ok(SubstrateShape::Plane)
}

/// `proteins.placement` / `patches` / `height`.
fn resolve_placement(cx: &Ctx<'_>, p: &ProteinSpec, mesh: &MeshSource) -> Result<Placement> {
    let name = p.placement.as_deref().unwrap_or("random");
    let name = cx.choice("proteins.placement", name, &["random", "patches", "ring"])?;
    if name == "random" {
        if p.patches.is_some() || p.height.is_some() {
            return Err(Error::input(format!(
                "{}: proteins.patches / proteins.height need proteins.placement = \"patches\" or \"ring\"",
                cx.file.display()
            )));
        }
        return Ok(Placement::Random);
    }
    let MeshSource::Dipyramid { nshell } = mesh else {
        return Err(Error::input(format!(
            "{}: proteins.placement = \"{name}\" needs a dipyramid mesh (with mesh.input the proteins come from the file)",
            cx.file.display()
        )));
    };
    let full = 2.0 * -minicell::builder::dipyramid_bottom(*nshell);
    let height = match p.height {
        Some(h) => cx.finite(
            "proteins.height",
            h,
            (0.0..=full).contains(&h),
            &format!("0 ..= {full} (the mesh height)"),
        )?,
        None => 0.25 * full,
    };
    Ok(match name {
        "ring" => {
            if p.patches.is_some() {
                return Err(Error::input(format!(
                    "{}: proteins.patches is for placement = \"patches\", not \"ring\"",
                    cx.file.display()
                )));
            }
            Placement::Ring { height }
        }
        _ => {
            let patches = p.patches.unwrap_or(1);
            if !(1..=64).contains(&patches) {
                return Err(cx.range("proteins.patches", patches, "1 ..= 64"));
            }
            Placement::Patches {
                patches: patches as usize,
                height,
            }
        }
    })
}

fn physics_from(cx: &Ctx<'_>, prefix: &str, p: &PhysicsSpec, base: Option<&PhysicsSpec>) -> Result<Physics> {
    // A stage's value overrides the top-level one; both are validated under their own key.
    fn pick<T: Clone>(own: &Option<T>, base: Option<&Option<T>>) -> (Option<T>, bool) {
        match own {
            Some(v) => (Some(v.clone()), true),
            None => (base.and_then(|b| b.clone()), false),
        }
    }
    let key = |own: bool, name: &str| {
        if own || prefix == "physics" {
            format!("{prefix}.{name}")
        } else {
            format!("physics.{name}")
        }
    };
    let nonneg = |own: &Option<f64>, b: Option<&Option<f64>>, name: &str, unit: &str| -> Result<f64> {
        match pick(own, b) {
            (Some(v), o) => cx.finite(&key(o, name), v, v >= 0.0, &format!("a finite number ≥ 0 ({unit})")),
            (None, _) => Ok(0.0),
        }
    };
    let bending_rigidity = nonneg(
        &p.bending_rigidity,
        base.map(|b| &b.bending_rigidity),
        "bending_rigidity",
        "k_BT",
    )?;
    let binding_energy = match pick(&p.binding_energy, base.map(|b| &b.binding_energy)) {
        (Some(v), o) => cx.finite(&key(o, "binding_energy"), v, true, "a finite number (k_BT)")?,
        (None, _) => 0.0,
    };
    let active_force = nonneg(
        &p.active_force,
        base.map(|b| &b.active_force),
        "active_force",
        "k_BT/l_min",
    )?;
    let active_force_normal = match pick(&p.active_force_normal, base.map(|b| &b.active_force_normal)) {
        (Some(s), o) => {
            if cx.choice(&key(o, "active_force_normal"), &s, &["post-move", "pre-move"])? == "pre-move" {
                NormalChoice::PreMove
            } else {
                NormalChoice::PostMove
            }
        }
        (None, _) => NormalChoice::PostMove,
    };
    let adhesion_strength = nonneg(
        &p.adhesion_strength,
        base.map(|b| &b.adhesion_strength),
        "adhesion_strength",
        "k_BT per vertex",
    )?;
    let adhesion_cutoff = match pick(&p.adhesion_cutoff, base.map(|b| &b.adhesion_cutoff)) {
        (Some(v), o) => cx.finite(&key(o, "adhesion_cutoff"), v, v > 0.0, "a finite number > 0 (l_min)")?,
        (None, _) => 1.0,
    };
    let shear_rate = nonneg(&p.shear_rate, base.map(|b| &b.shear_rate), "shear_rate", "k_BT/l_min²")?;
    let shear_offset = nonneg(
        &p.shear_offset,
        base.map(|b| &b.shear_offset),
        "shear_offset",
        "k_BT/l_min",
    )?;
    let shear_direction = match pick(&p.shear_direction, base.map(|b| &b.shear_direction)) {
        (Some(v), o) => direction_from(cx, &key(o, "shear_direction"), &v)?,
        (None, _) => ShearDirection::Absolute([1.0, 0.0, 0.0]),
    };
    let force_balance_z = pick(&p.force_balance_z, base.map(|b| &b.force_balance_z))
        .0
        .unwrap_or(false);
    let force_noise_sd = nonneg(
        &p.force_noise_sd,
        base.map(|b| &b.force_noise_sd),
        "force_noise_sd",
        "k_BT/l_min",
    )?;
    if force_noise_sd > 0.0 && force_balance_z {
        // The z-balanced variant prices every vertex with the same F; a
        // per-trial F would break its counter-force's balance.
        return Err(cx.range(
            &key(
                pick(&p.force_noise_sd, base.map(|b| &b.force_noise_sd)).1,
                "force_noise_sd",
            ),
            force_noise_sd,
            "0 when physics.force_balance_z = true (the balanced force has no noise)",
        ));
    }
    // An optional positive quantity (a target, an area): validated if given.
    let positive = |own: &Option<f64>, b: Option<&Option<f64>>, name: &str, unit: &str| -> Result<Option<f64>> {
        match pick(own, b) {
            (Some(v), o) => Ok(Some(cx.finite(
                &key(o, name),
                v,
                v > 0.0,
                &format!("a finite number > 0 ({unit})"),
            )?)),
            (None, _) => Ok(None),
        }
    };
    let area_stiffness = nonneg(
        &p.area_stiffness,
        base.map(|b| &b.area_stiffness),
        "area_stiffness",
        "k_BT/l_min⁴",
    )?;
    let target_area = positive(&p.target_area, base.map(|b| &b.target_area), "target_area", "l_min²")?;
    let area = (area_stiffness != 0.0).then_some(AreaPhysics {
        stiffness: area_stiffness,
        target: target_area,
    });
    let stretching_modulus = nonneg(
        &p.stretching_modulus,
        base.map(|b| &b.stretching_modulus),
        "stretching_modulus",
        "k_BT/l_min²",
    )?;
    let stretching_area = positive(
        &p.stretching_vertex_area,
        base.map(|b| &b.stretching_vertex_area),
        "stretching_vertex_area",
        "l_min²",
    )?;
    let stretching = (stretching_modulus != 0.0).then_some(StretchingPhysics {
        modulus: stretching_modulus,
        vertex_area: stretching_area,
    });
    let pressure_difference = match pick(&p.pressure_difference, base.map(|b| &b.pressure_difference)) {
        (Some(v), o) => Some(cx.finite(
            &key(o, "pressure_difference"),
            v,
            true,
            "a finite number (k_BT/l_min³; > 0 inflates)",
        )?),
        (None, _) => None,
    }
    .filter(|&dp| dp != 0.0);
    let volume_stiffness = nonneg(
        &p.volume_stiffness,
        base.map(|b| &b.volume_stiffness),
        "volume_stiffness",
        "k_BT/l_min⁶",
    )?;
    // The two ways to give V₀ are one setting: a stage that gives either
    // replaces the top-level one.
    let (tv, rv, own_target) = match base {
        Some(b) if p.target_volume.is_none() && p.reduced_volume.is_none() => {
            (b.target_volume, b.reduced_volume, false)
        }
        _ => (p.target_volume, p.reduced_volume, true),
    };
    let volume_target = match (tv, rv) {
        (Some(_), Some(_)) => {
            return Err(Error::input(format!(
                "{}: {} and {} exclude each other: give the volume constraint's target once",
                cx.file.display(),
                key(own_target, "target_volume"),
                key(own_target, "reduced_volume")
            )))
        }
        (Some(v), None) => VolumeTarget::Volume(cx.finite(
            &key(own_target, "target_volume"),
            v,
            v > 0.0,
            "a finite number > 0 (l_min³)",
        )?),
        (None, Some(r)) => VolumeTarget::Reduced(cx.finite(
            &key(own_target, "reduced_volume"),
            r,
            r > 0.0 && r <= 1.0,
            "0 < reduced_volume ≤ 1 (1 is the sphere of the initial area)",
        )?),
        (None, None) => VolumeTarget::Initial,
    };
    let volume = (volume_stiffness != 0.0).then_some(VolumePhysics {
        stiffness: volume_stiffness,
        target: volume_target,
    });
    let finite_height = |own: &Option<f64>, b: Option<&Option<f64>>, name: &str| -> Result<Option<(f64, String)>> {
        match pick(own, b) {
            (Some(v), o) => {
                let k = key(o, name);
                Ok(Some((cx.finite(&k, v, true, "a finite height (l_min)")?, k)))
            }
            (None, _) => Ok(None),
        }
    };
    let bottom = finite_height(&p.plate_bottom, base.map(|b| &b.plate_bottom), "plate_bottom")?;
    let top = finite_height(&p.plate_top, base.map(|b| &b.plate_top), "plate_top")?;
    let plates = match (bottom, top) {
        (None, None) => None,
        (Some((b, _)), Some((t, k))) => {
            if !(t > b) {
                return Err(cx.range(&k, t, &format!("a finite height above plate_bottom = {b}")));
            }
            Some([b, t])
        }
        (Some((_, k)), None) | (None, Some((_, k))) => {
            let other = if k.ends_with("plate_bottom") {
                "plate_top"
            } else {
                "plate_bottom"
            };
            return Err(Error::input(format!(
                "{}: {k} is given without {other}: the plates need both heights",
                cx.file.display()
            )));
        }
    };
    Ok(Physics {
        bending_rigidity,
        binding_energy,
        active_force,
        active_force_normal,
        force_noise_sd,
        adhesion_strength,
        adhesion_cutoff,
        shear_rate,
        shear_offset,
        shear_direction,
        force_balance_z,
        area,
        stretching,
        pressure_difference,
        volume,
        plates,
    })
}

fn direction_from(cx: &Ctx<'_>, key: &str, v: &toml::Value) -> Result<ShearDirection> {
    const ALLOWED: &str =
        "a horizontal vector [x, y] or [x, y, 0] of non-zero length, or \"along\" | \"against\" | \"perpendicular\"";
    match v {
        toml::Value::String(s) => match s.as_str() {
            "along" => Ok(ShearDirection::Along),
            "against" => Ok(ShearDirection::Against),
            "perpendicular" => Ok(ShearDirection::Perpendicular),
            _ => Err(cx.range(key, format!("\"{s}\""), ALLOWED)),
        },
        toml::Value::Array(a) => {
            let xs: Option<Vec<f64>> = a
                .iter()
                .map(|x| match x {
                    toml::Value::Float(f) => Some(*f),
                    toml::Value::Integer(i) => Some(*i as f64),
                    _ => None,
                })
                .collect();
            let shown = toml::Value::Array(a.clone()).to_string();
            let Some(xs) = xs else {
                return Err(cx.range(key, shown, ALLOWED));
            };
            let (x, y, z) = match xs.as_slice() {
                [x, y] => (*x, *y, 0.0),
                [x, y, z] => (*x, *y, *z),
                _ => return Err(cx.range(key, shown, ALLOWED)),
            };
            let norm = (x * x + y * y).sqrt();
            if !(x.is_finite() && y.is_finite() && z == 0.0 && norm > 1e-12) {
                return Err(cx.range(key, shown, ALLOWED));
            }
            Ok(ShearDirection::Absolute([x / norm, y / norm, 0.0]))
        }
        other => Err(cx.range(key, other.to_string(), ALLOWED)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<Scene> {
        parse(Path::new("test.toml"), text)
    }

    const MIN: &str = "seed = 1\n[mesh]\nnshell = 5\n[run]\nsweeps = 10\n";

    #[test]
    fn the_checkerboard_schedule_is_read_and_checked() {
        let cb = "seed = 1\n[mesh]\nnshell = 5\n[moves]\nschedule = \"checkerboard\"\n";
        let s = p(&format!("{cb}[run]\nsweeps = 10\nthreads = 4\n")).unwrap();
        assert_eq!(s.moves.engine_moves().schedule, Schedule::Checkerboard);
        assert_eq!(s.moves.engine_moves().cell_width, 0.0);
        assert_eq!(s.threads, Some(4));
        assert_eq!(p(MIN).unwrap().moves.engine_moves().schedule, Schedule::Serial);
        let s = p(&format!("{cb}cell_width = 10.0\n[run]\nsweeps = 10\n")).unwrap();
        assert_eq!(s.moves.engine_moves().cell_width, 10.0);
        let refused = [
            (
                format!("{cb}cell_width = 6.0\n[run]\nsweeps = 10\n"),
                "moves.cell_width",
            ),
            (
                "seed = 1\n[mesh]\nnshell = 5\n[moves]\ncell_width = 8.0\n[run]\nsweeps = 10\n".to_string(),
                "moves.cell_width",
            ),
            (
                format!("{cb}vertex_order = \"random\"\n[run]\nsweeps = 10\n"),
                "moves.vertex_order",
            ),
            (
                format!("{cb}flip_order = \"sequential\"\n[run]\nsweeps = 10\n"),
                "moves.flip_order",
            ),
            (format!("{MIN}threads = 2\n"), "run.threads"),
            (
                "seed = 1\n[mesh]\nnshell = 5\n[moves]\nschedule = \"diagonal\"\n[run]\nsweeps = 10\n".to_string(),
                "moves.schedule",
            ),
        ];
        for (text, key) in refused {
            let e = p(&text).unwrap_err();
            assert!(e.message.contains(key), "{key}: {}", e.message);
            assert!(!e.message.contains('\n'), "{}", e.message);
        }
    }

    #[test]
    fn flip_orders_are_read_by_name() {
        for (name, want) in [
            ("random", FlipOrder::Random),
            ("sequential", FlipOrder::Sequential),
            ("interleaved", FlipOrder::Interleaved),
        ] {
            let s = p(&format!("{MIN}[moves]\nflip_order = \"{name}\"\n")).unwrap();
            assert_eq!(s.moves.engine_moves().flip_order, want, "{name}");
        }
        assert_eq!(p(MIN).unwrap().moves.engine_moves().flip_order, FlipOrder::Random);
        let e = p(&format!("{MIN}[moves]\nflip_order = \"sideways\"\n")).unwrap_err();
        assert!(
            e.message.contains("moves.flip_order") && e.message.contains("\"interleaved\""),
            "{}",
            e.message
        );
    }

    #[test]
    fn minimal_scene_resolves_with_defaults() {
        let s = p(MIN).unwrap();
        assert_eq!(s.stages.len(), 1);
        assert_eq!(s.frame_sweeps, 2000);
        assert_eq!(s.moves.step_size, 0.15);
        assert_eq!(s.moves.max_bond_length, 1.7);
        assert_eq!(s.proteins, ProteinSource::Random { count: 0, c0: 1.0 });
        assert!(!s.wall);
        assert_eq!(s.stages[0].physics.bending_rigidity, 0.0);
    }

    #[test]
    fn adhesion_plane_only_with_a_substrate() {
        let h = "[substrate]\nheight = -3.0\n";
        let bare = p(&format!("{MIN}{h}")).unwrap();
        assert_eq!(bare.adhesion_plane(), None);
        let glued = p(&format!("{MIN}{h}[physics]\nadhesion_strength = 1.0\n")).unwrap();
        assert_eq!(glued.adhesion_plane(), Some(-3.0));
        let walled = p(&format!("{MIN}[substrate]\nheight = -3.0\nwall = true\n")).unwrap();
        assert_eq!(walled.adhesion_plane(), Some(-3.0));
    }

    #[test]
    fn unknown_key_names_file_line_and_key() {
        let e = p("seed = 1\n[mesh]\nnshell = 5\nbogus = 3\n[run]\nsweeps = 10\n").unwrap_err();
        assert!(e.message.starts_with("test.toml:4:"), "{}", e.message);
        assert!(e.message.contains("mesh.bogus"), "{}", e.message);
        assert!(e.message.contains("unknown field"), "{}", e.message);
    }

    #[test]
    fn wrong_type_names_key_and_value() {
        let e = p("seed = 1\n[mesh]\nnshell = 5\n[physics]\nbending_rigidity = \"stiff\"\n[run]\nsweeps = 1\n")
            .unwrap_err();
        assert!(e.message.contains("physics.bending_rigidity"), "{}", e.message);
        assert!(e.message.contains("\"stiff\""), "{}", e.message);
    }

    #[test]
    fn out_of_range_values_are_rejected_with_range() {
        for (patch, key) in [
            ("[physics]\nbending_rigidity = -1.0\n", "physics.bending_rigidity = -1"),
            ("[moves]\nmax_bond_length = 1.0\n", "moves.max_bond_length = 1"),
            ("[moves]\ndmax = 0.9\n", "moves.max_bond_length = 0.9"),
            ("[moves]\nstep_size = 0.0\n", "moves.step_size = 0"),
            ("[proteins]\ncount = 200\n", "proteins.count = 200"),
            (
                "[physics]\nshear_rate = 0.01\nshear_direction = [0.0, 0.0]\n",
                "physics.shear_direction = [0.0, 0.0]",
            ),
        ] {
            let text = format!("seed = 1\n[mesh]\nnshell = 5\n[run]\nsweeps = 1\n{patch}");
            let e = p(&text).unwrap_err();
            assert!(e.message.contains(key), "{key}: {}", e.message);
            assert!(e.message.contains("allowed"), "{}", e.message);
            assert!(!e.message.contains('\n'));
        }
    }

    #[test]
    fn stages_override_base_physics_non_cumulatively() {
        let s = p("seed = 3\n[mesh]\nnshell = 5\n[proteins]\ncount = 5\n[physics]\nbending_rigidity = 20.0\nactive_force = 2.0\n\
             [[stage]]\nsweeps = 10\n[stage.physics]\nadhesion_strength = 1.0\n\
             [[stage]]\nsweeps = 20\norient = \"polarity\"\n[stage.physics]\nshear_rate = 0.01\nshear_direction = \"against\"\n")
            .unwrap();
        assert_eq!(s.stages.len(), 2);
        assert_eq!(s.stages[0].physics.adhesion_strength, 1.0);
        assert_eq!(s.stages[1].physics.adhesion_strength, 0.0);
        assert_eq!(s.stages[1].physics.bending_rigidity, 20.0);
        assert_eq!(s.stages[1].physics.shear_direction, ShearDirection::Against);
        assert_eq!(s.stages[1].orient, Orient::Polarity);
        assert_eq!(s.total_sweeps(), 30);
        assert_eq!(s.stage_start(1), 10);
        assert!(s.wall, "wall defaults on when a stage uses the substrate");
    }

    #[test]
    fn relative_direction_needs_active_force() {
        let e = p("seed = 1\n[mesh]\nnshell = 5\n[run]\nsweeps = 1\n[physics]\nshear_rate = 0.01\nshear_direction = \"along\"\n")
            .unwrap_err();
        assert!(e.message.contains("active_force > 0"), "{}", e.message);
    }

    #[test]
    fn seeded_placements_parse_and_bad_ones_name_the_key() {
        let s = p("seed = 1\n[mesh]\nnshell = 17\n[proteins]\ncount = 50\nplacement = \"patches\"\npatches = 2\nheight = 4.0\n[run]\nsweeps = 1\n")
            .unwrap();
        assert_eq!(
            s.placement,
            Placement::Patches {
                patches: 2,
                height: 4.0
            }
        );
        let s = p("seed = 1\n[mesh]\nnshell = 17\n[proteins]\ncount = 50\nplacement = \"ring\"\n[run]\nsweeps = 1\n")
            .unwrap();
        let h = 2.0 * -minicell::builder::dipyramid_bottom(17);
        assert_eq!(s.placement, Placement::Ring { height: 0.25 * h });
        let s = p("seed = 1\n[mesh]\nnshell = 5\n[run]\nsweeps = 1\n").unwrap();
        assert_eq!(s.placement, Placement::Random);
        for (patch, key) in [
            ("placement = \"blob\"\n", "proteins.placement = \"blob\""),
            ("placement = \"patches\"\npatches = 0\n", "proteins.patches = 0"),
            ("placement = \"ring\"\nheight = -1.0\n", "proteins.height = -1"),
            ("patches = 2\n", "proteins.patches"),
            ("placement = \"ring\"\npatches = 2\n", "proteins.patches"),
        ] {
            let text = format!("seed = 1\n[mesh]\nnshell = 5\n[proteins]\ncount = 5\n{patch}[run]\nsweeps = 1\n");
            let e = p(&text).unwrap_err();
            assert!(e.message.contains(key), "{key}: {}", e.message);
        }
    }

    #[test]
    fn density_rounds_to_count() {
        let s = p("seed = 1\n[mesh]\nnshell = 17\n[proteins]\ndensity = 0.0345\n[run]\nsweeps = 1\n").unwrap();
        assert_eq!(s.proteins, ProteinSource::Random { count: 50, c0: 1.0 });
    }

    #[test]
    fn direction_vectors_are_normalised() {
        let s = p(
            "seed = 1\n[mesh]\nnshell = 5\n[run]\nsweeps = 1\n[physics]\nshear_rate = 0.01\nshear_direction = [0, 2]\n",
        )
        .unwrap();
        assert_eq!(
            s.stages[0].physics.shear_direction,
            ShearDirection::Absolute([0.0, 1.0, 0.0])
        );
        assert_eq!(ShearDirection::Perpendicular.resolve([1.0, 0.0]), [0.0, 1.0, 0.0]);
        assert_eq!(ShearDirection::Against.resolve([1.0, 0.0]), [-1.0, 0.0, 0.0]);
    }

    #[test]
    fn terms_beyond_the_paper_resolve_and_stages_override_them() {
        let s = p(&format!(
            "{MIN}[physics]\narea_stiffness = 2.0\ntarget_area = 500.0\nstretching_modulus = 1.0\n\
             pressure_difference = -0.1\nvolume_stiffness = 3.0\nreduced_volume = 0.8\nplate_bottom = -9.0\nplate_top = 9.0\n"
        ))
        .unwrap();
        let ph = s.stages[0].physics;
        assert_eq!(
            ph.area,
            Some(AreaPhysics {
                stiffness: 2.0,
                target: Some(500.0)
            })
        );
        assert_eq!(
            ph.stretching,
            Some(StretchingPhysics {
                modulus: 1.0,
                vertex_area: None
            })
        );
        assert_eq!(ph.pressure_difference, Some(-0.1));
        assert_eq!(ph.volume.unwrap().target, VolumeTarget::Reduced(0.8));
        assert_eq!(ph.plates, Some([-9.0, 9.0]));
        assert!(
            s.needs_initial_geometry(),
            "the stretching area and the reduced volume need it"
        );
        // a stage's target_volume replaces the top-level reduced_volume
        let s = p("seed = 1\n[mesh]\nnshell = 5\n[physics]\nvolume_stiffness = 3.0\nreduced_volume = 0.8\n\
             [[stage]]\nsweeps = 1\n[[stage]]\nsweeps = 1\n[stage.physics]\ntarget_volume = 40.0\narea_stiffness = 0.0\n")
        .unwrap();
        assert_eq!(s.stages[0].physics.volume.unwrap().target, VolumeTarget::Reduced(0.8));
        assert_eq!(s.stages[1].physics.volume.unwrap().target, VolumeTarget::Volume(40.0));
        // zero strengths and an unset scene build nothing new and need nothing
        let s = p(&format!(
            "{MIN}[physics]\narea_stiffness = 0.0\npressure_difference = 0.0\n"
        ))
        .unwrap();
        let ph = s.stages[0].physics;
        assert!(ph.area.is_none() && ph.pressure_difference.is_none() && !s.needs_initial_geometry());
    }

    #[test]
    fn an_unset_scene_serialises_as_before() {
        // the keys of a scene without the newer terms: no new field appears
        let s = p(MIN).unwrap();
        let json = serde_json::to_string(&s).unwrap();
        for k in [
            "force_balance_z",
            "force_noise_sd",
            "area",
            "stretching",
            "pressure",
            "volume\"",
            "plates",
            "substrate_shape",
            "initial_geometry",
        ] {
            assert!(!json.contains(k), "{k} in {json}");
        }
        let back: Scene = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn substrate_shapes_parse_and_bad_ones_name_the_key() {
        let shape = |t: &str| p(&format!("{MIN}[substrate]\n{t}")).map(|s| (s.substrate_shape, s.wall));
        assert_eq!(
            shape("shape = \"sphere\"\nradius = 4.0\ncenter = [1.0, -2.0]\n").unwrap(),
            (
                SubstrateShape::Sphere {
                    radius: 4.0,
                    center: [1.0, -2.0]
                },
                false
            )
        );
        assert_eq!(
            shape("shape = \"cylinder-x\"\nradius = 3\ncenter = [5, 2]\n")
                .unwrap()
                .0,
            SubstrateShape::CylinderX { radius: 3.0, y: 2.0 }
        );
        assert_eq!(
            shape("shape = \"stripes\"\nstripe_period = 4.0\nstripe_width = 1.0\n")
                .unwrap()
                .0,
            SubstrateShape::Stripes {
                period: 4.0,
                width: 1.0
            }
        );
        for (t, want) in [
            ("shape = \"cone\"\n", "substrate.shape = \"cone\" is not allowed"),
            ("shape = \"sphere\"\n", "substrate.radius is missing"),
            (
                "shape = \"sphere\"\nradius = -1.0\n",
                "substrate.radius = -1 is out of range",
            ),
            (
                "shape = \"sphere\"\nradius = 1.0\ncenter = [1.0]\n",
                "substrate.center = [1.0] is out of range",
            ),
            (
                "shape = \"sphere\"\nradius = 1.0\nwall = true\n",
                "substrate.wall is for substrate.shape = \"plane\"",
            ),
            ("radius = 1.0\n", "substrate.radius is for substrate.shape"),
            (
                "shape = \"stripes\"\nstripe_period = 2.0\nstripe_width = 3.0\n",
                "substrate.stripe_width = 3 is out of range (allowed: 0 < stripe_width ≤ stripe_period = 2)",
            ),
            (
                "shape = \"sphere\"\nradius = 1.0\nstripe_width = 3.0\n",
                "substrate.stripe_width is for substrate.shape = \"stripes\"",
            ),
        ] {
            let e = shape(t).unwrap_err();
            assert!(e.message.contains(want), "{t}: {}", e.message);
            assert!(e.message.starts_with("test.toml: "), "{}", e.message);
        }
    }

    #[test]
    fn bad_values_of_the_newer_terms_name_key_value_and_range() {
        for (patch, want) in [
            (
                "area_stiffness = -1.0\n",
                "physics.area_stiffness = -1 is out of range (allowed: a finite number ≥ 0 (k_BT/l_min⁴))",
            ),
            (
                "target_area = 0.0\n",
                "physics.target_area = 0 is out of range (allowed: a finite number > 0 (l_min²))",
            ),
            (
                "stretching_modulus = nan\n",
                "physics.stretching_modulus = NaN is out of range",
            ),
            (
                "stretching_vertex_area = -2.0\n",
                "physics.stretching_vertex_area = -2 is out of range",
            ),
            (
                "pressure_difference = inf\n",
                "physics.pressure_difference = inf is out of range (allowed: a finite number",
            ),
            (
                "volume_stiffness = -3.0\n",
                "physics.volume_stiffness = -3 is out of range",
            ),
            ("target_volume = -3.0\n", "physics.target_volume = -3 is out of range"),
            (
                "reduced_volume = 1.5\n",
                "physics.reduced_volume = 1.5 is out of range (allowed: 0 < reduced_volume ≤ 1",
            ),
            (
                "target_volume = 3.0\nreduced_volume = 0.5\n",
                "physics.target_volume and physics.reduced_volume exclude each other",
            ),
            (
                "plate_bottom = 1.0\nplate_top = 1.0\n",
                "physics.plate_top = 1 is out of range (allowed: a finite height above plate_bottom = 1)",
            ),
            ("plate_top = 1.0\n", "physics.plate_top is given without plate_bottom"),
            ("force_balance_z = 1\n", "physics.force_balance_z"),
            (
                "force_noise_sd = -0.5\n",
                "physics.force_noise_sd = -0.5 is out of range (allowed: a finite number ≥ 0 (k_BT/l_min))",
            ),
            (
                "active_force = 1.0\nforce_balance_z = true\nforce_noise_sd = 0.5\n",
                "physics.force_noise_sd = 0.5 is out of range (allowed: 0 when physics.force_balance_z = true",
            ),
        ] {
            let e = p(&format!("{MIN}[physics]\n{patch}")).unwrap_err();
            assert!(e.message.contains(want), "{patch}: {}", e.message);
            assert!(!e.message.contains('\n'));
        }
        let e = p("seed = 1\n[mesh]\nnshell = 5\n[[stage]]\nsweeps = 1\n[stage.physics]\nvolume_stiffness = -1.0\n")
            .unwrap_err();
        assert!(
            e.message.contains("stage[0].physics.volume_stiffness = -1"),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_host_scene_may_leave_out_the_run_and_lays_over_a_base() {
        assert!(p("seed = 1\n[mesh]\nnshell = 5\n")
            .unwrap_err()
            .message
            .contains("run.sweeps is missing"));
        let none = toml::Table::new();
        let s = parse_for_host(Path::new("h"), "seed = 1\n[mesh]\nnshell = 5\n", &none).unwrap();
        assert_eq!(s.total_sweeps(), 0);
        let base: toml::Table =
            toml::from_str("seed = 4\n[mesh]\nnshell = 6\n[physics]\nactive_force = 2.0\n").unwrap();
        let s = parse_for_host(Path::new("h"), "[physics]\nbending_rigidity = 3.0\n", &base).unwrap();
        assert_eq!((s.seed, s.mesh.clone()), (4, MeshSource::Dipyramid { nshell: 6 }));
        let ph = s.stages[0].physics;
        assert_eq!(
            (ph.active_force, ph.bending_rigidity),
            (2.0, 3.0),
            "tables merge key by key"
        );
        // a bad key is reported at its own line, not in the merged table
        let e = parse_for_host(Path::new("h"), "\n[physics]\nkapa = 3.0\n", &base).unwrap_err();
        assert!(e.message.starts_with("h:3:1: key `physics.kapa`"), "{}", e.message);
        let e = parse_for_host(Path::new("h"), "[mesh]\nnshell = 5\n", &none).unwrap_err();
        assert!(e.message.starts_with("h: seed is missing"), "{}", e.message);
    }
}
