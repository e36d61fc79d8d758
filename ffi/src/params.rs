//! The C-visible plain-data types: [`Params`] (`MinicellParams`),
//! [`Observables`] (`MinicellObservables`), [`ExternalTerm`]
//! (`MinicellExternalTerm`) and the integer constants of their fields.

use core::ffi::c_void;

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// The ABI version of this library; bumped whenever a struct layout or a
/// function signature changes. The header defines the same number as
/// `MINICELL_ABI_VERSION`; compare it with `minicell_abi_version()`.
pub const MINICELL_ABI_VERSION: u32 = 1;

/// `MinicellParams::vertex_order`: vertices `0 … N−1` in index order (the reference).
pub const MINICELL_VERTEX_ORDER_SEQUENTIAL: u32 = 0;
/// `MinicellParams::vertex_order`: `N` vertices drawn uniformly with replacement.
pub const MINICELL_VERTEX_ORDER_RANDOM: u32 = 1;

/// `MinicellParams::displacement`: radius `s·U` in a random direction (the reference).
pub const MINICELL_DISPLACEMENT_REFERENCE: u32 = 0;
/// `MinicellParams::displacement`: uniform in the ball of radius `s`.
pub const MINICELL_DISPLACEMENT_UNIFORM_BALL: u32 = 1;

/// `MinicellParams::work_normal`: the normal of the trial geometry (the reference).
pub const MINICELL_NORMAL_POST_MOVE: u32 = 0;
/// `MinicellParams::work_normal`: the cached normal before the move.
pub const MINICELL_NORMAL_PRE_MOVE: u32 = 1;

/// `minicell_get_vertex_field`: outward unit normals, 3 doubles per vertex.
pub const MINICELL_FIELD_NORMAL: u32 = 0;
/// `minicell_get_vertex_field`: vertex (mixed) areas `A_i`, 1 double per vertex.
pub const MINICELL_FIELD_AREA: u32 = 1;
/// `minicell_get_vertex_field`: total curvature `C_i = C1 + C2`, 1 double per vertex.
pub const MINICELL_FIELD_CURVATURE: u32 = 2;
/// `minicell_get_vertex_field`: spontaneous curvature `c_i`, 1 double per vertex.
pub const MINICELL_FIELD_SPONTANEOUS_CURVATURE: u32 = 3;
/// `minicell_get_vertex_field`: active force `F n̂` on protein vertices, 3 doubles per vertex.
pub const MINICELL_FIELD_ACTIVE_FORCE: u32 = 4;
/// `minicell_get_vertex_field`: shear force `[a(z − z_ad) + b] t̂`, 3 doubles per vertex.
pub const MINICELL_FIELD_SHEAR_FORCE: u32 = 5;

/// Every model and move parameter of a simulation (MODEL.md §1), as a
/// plain C struct.
///
/// Always start from `minicell_params_default()` (in Rust:
/// `Params::default()`) and change what you need: later ABI versions only
/// append fields. A strength of zero means the term is not built at all
/// (it costs nothing); the setters `minicell_set_*` switch terms on and off
/// between steps. Flags are `0` (off) or non-zero (on).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Subdivision of the initial pentagonal dipyramid, `N = 5 nshell² + 2`
    /// vertices (paper: 17, i.e. 1447 vertices). Ignored by
    /// `minicell_create_with_mesh`.
    pub nshell: u32,
    /// Number of protein vertices `N_c`, placed uniformly at random from
    /// the seeded stream (paper: 50 or 100).
    pub n_proteins: u32,
    /// `c0`, the spontaneous curvature `C1 + C2` of protein vertices (paper: 1).
    pub spontaneous_curvature: f64,
    /// `κ`, bending rigidity in `k_BT` (paper: 20).
    pub bending_rigidity: f64,
    /// `w`, binding energy per bonded protein pair in `k_BT` (paper: 1).
    pub binding_energy: f64,
    /// `F`, active force per protein vertex in `k_BT/l_min` (paper: 0 – 3).
    pub active_force: f64,
    /// `E_ad`, adhesion energy per adhered vertex in `k_BT` (paper: 0.5 – 3).
    pub adhesion_strength: f64,
    /// `δz`, range of the step adhesion potential in `l_min` (paper: 1).
    pub adhesion_cutoff: f64,
    /// `z_ad`, height of the substrate plane. NaN (the default) means the
    /// lowest vertex of the initial mesh (the dipyramid's bottom apex).
    pub substrate_height: f64,
    /// Non-zero: hard wall `z ≥ z_ad` (default on). The adhesion term
    /// forbids `z < z_ad` by itself whenever `E_ad > 0`.
    pub wall: u32,
    /// `a`, shear-force gradient in `k_BT/l_min²` (paper: 0 – 0.012).
    pub shear_rate: f64,
    /// `b`, constant shear-force offset in `k_BT/l_min` (paper: 0).
    pub shear_offset: f64,
    /// x component of the horizontal flow direction (normalised internally).
    pub shear_direction_x: f64,
    /// y component of the horizontal flow direction.
    pub shear_direction_y: f64,
    /// `MINICELL_NORMAL_POST_MOVE` (default) or `MINICELL_NORMAL_PRE_MOVE`:
    /// the normal the active-force and shear work use.
    pub work_normal: u32,
    /// `s`, maximal trial displacement (paper: 0.15).
    pub step_size: f64,
    /// `l_max` (`dmax`), maximal bond length (paper: 1.7; must be `< √3`).
    pub max_bond_length: f64,
    /// Bond-flip trials per vertex per sweep (reference: 3).
    pub flips_per_vertex: f64,
    /// Protein-exchange trials per vertex per sweep (default 0: off, as in the paper).
    pub protein_exchanges_per_vertex: f64,
    /// `MINICELL_VERTEX_ORDER_SEQUENTIAL` (default) or `MINICELL_VERTEX_ORDER_RANDOM`.
    pub vertex_order: u32,
    /// `MINICELL_DISPLACEMENT_REFERENCE` (default) or `MINICELL_DISPLACEMENT_UNIFORM_BALL`.
    pub displacement: u32,
    /// Seed of the single Xoshiro256++ stream (protein placement and moves).
    pub seed: u64,
    /// If non-zero, re-centre the centre of mass at `x = y = 0` after every
    /// this many sweeps (MODEL.md §7; `z` is never shifted). Default 0: free migration.
    pub recenter_xy_every: u64,
}

impl Default for Params {
    /// The paper's polar-motile scene without shear: `nshell = 17`, 50
    /// proteins, `κ = 20`, `c0 = 1`, `w = 1`, `F = 2`, `E_ad = 3`, `δz = 1`,
    /// substrate at the bottom apex with a hard wall, `a = b = 0` (flow
    /// direction `+x`), `s = 0.15`, `l_max = 1.7`, 3 flips per vertex,
    /// seed 1.
    fn default() -> Self {
        Params {
            nshell: 17,
            n_proteins: 50,
            spontaneous_curvature: 1.0,
            bending_rigidity: 20.0,
            binding_energy: 1.0,
            active_force: 2.0,
            adhesion_strength: 3.0,
            adhesion_cutoff: 1.0,
            substrate_height: f64::NAN,
            wall: 1,
            shear_rate: 0.0,
            shear_offset: 0.0,
            shear_direction_x: 1.0,
            shear_direction_y: 0.0,
            work_normal: MINICELL_NORMAL_POST_MOVE,
            step_size: 0.15,
            max_bond_length: 1.7,
            flips_per_vertex: 3.0,
            protein_exchanges_per_vertex: 0.0,
            vertex_order: MINICELL_VERTEX_ORDER_SEQUENTIAL,
            displacement: MINICELL_DISPLACEMENT_REFERENCE,
            seed: 1,
            recenter_xy_every: 0,
        }
    }
}

/// Largest accepted `nshell` (`N = 5·1000² + 2` vertices is already far
/// beyond any practical run); guards against absurd allocations.
pub const MINICELL_MAX_NSHELL: u32 = 1000;

impl Params {
    /// Checks what the kernel's own constructors do not: `nshell`, the
    /// enumerations and flags. Ranges of the physical parameters are checked
    /// by the term constructors when the simulation is built.
    pub fn validate(&self) -> Result<(), Error> {
        if self.nshell == 0 || self.nshell > MINICELL_MAX_NSHELL {
            return Err(Error::invalid(format!(
                "nshell = {} is out of range (allowed: 1 ..= {MINICELL_MAX_NSHELL})",
                self.nshell
            )));
        }
        if self.vertex_order > MINICELL_VERTEX_ORDER_RANDOM {
            return Err(Error::invalid(format!(
                "vertex_order = {} is not a MINICELL_VERTEX_ORDER_* value (0 = sequential, 1 = random)",
                self.vertex_order
            )));
        }
        if self.displacement > MINICELL_DISPLACEMENT_UNIFORM_BALL {
            return Err(Error::invalid(format!(
                "displacement = {} is not a MINICELL_DISPLACEMENT_* value (0 = reference, 1 = uniform ball)",
                self.displacement
            )));
        }
        if self.work_normal > MINICELL_NORMAL_PRE_MOVE {
            return Err(Error::invalid(format!(
                "work_normal = {} is not a MINICELL_NORMAL_* value (0 = post-move, 1 = pre-move)",
                self.work_normal
            )));
        }
        if !(self.spontaneous_curvature.is_finite()) {
            return Err(Error::invalid(format!(
                "spontaneous_curvature = {} is out of range (allowed: a finite number)",
                self.spontaneous_curvature
            )));
        }
        if !(self.substrate_height.is_nan() || self.substrate_height.is_finite()) {
            return Err(Error::invalid(format!(
                "substrate_height = {} is out of range (allowed: a finite height, or NaN for the lowest vertex)",
                self.substrate_height
            )));
        }
        Ok(())
    }
}

/// Observables of the current state (MODEL.md §8), filled by
/// `minicell_get_observables`. Energies in `k_BT`; absent terms report 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observables {
    /// Completed sweeps since creation (kept across checkpoints).
    pub sweeps: u64,
    /// Number of vertices `N`.
    pub n_vertices: u64,
    /// Number of protein vertices `N_c`.
    pub n_proteins: u64,
    /// `W_b = κ Σ ½ A_i (C_i − c_i)²`.
    pub bending_energy: f64,
    /// `W_d = −w · #(protein–protein bonds)`.
    pub binding_energy: f64,
    /// `W_ad = −E_ad · N_ad`.
    pub adhesion_energy: f64,
    /// Total of the host's external term (`MinicellExternalTerm::total`), 0 without one.
    pub external_energy: f64,
    /// Sum of the conservative energies above.
    pub total_energy: f64,
    /// Centre of mass `(1/N) Σ r_i`.
    pub center_of_mass: [f64; 3],
    /// Total active force `Σ_proteins F n̂_i`.
    pub active_force: [f64; 3],
    /// Total shear force `Σ_i [a (z_i − z_ad) + b] t_i`.
    pub shear_force: [f64; 3],
    /// Largest per-vertex shear force magnitude.
    pub max_shear_force: f64,
    /// Number of adhered vertices `N_ad` (`0 ≤ z − z_ad < δz`).
    pub adhered_count: u64,
    /// Adhered area `Σ_adhered A_i`.
    pub adhered_area: f64,
    /// Mean total curvature `C_i` over protein vertices (0 without proteins).
    pub protein_mean_curvature: f64,
    /// Total area `Σ_t A_t`.
    pub area: f64,
    /// Enclosed volume.
    pub volume: f64,
    /// Lowest vertex height.
    pub min_z: f64,
    /// Current substrate height `z_ad`.
    pub substrate_height: f64,
    /// Accepted / attempted vertex moves since creation or `minicell_reset_stats`.
    pub vertex_acceptance: f64,
    /// Accepted / attempted bond flips.
    pub flip_acceptance: f64,
    /// Accepted / attempted protein exchanges (0 when off).
    pub exchange_acceptance: f64,
    /// Vertex-move trials.
    pub vertex_attempted: u64,
    /// Bond-flip trials.
    pub flip_attempted: u64,
    /// Protein-exchange trials.
    pub exchange_attempted: u64,
    /// Sum of the conservative energy changes of all accepted moves.
    pub energy_sum: f64,
    /// Sum of the non-conservative work of all accepted moves.
    pub work_sum: f64,
}

/// The price of a vertex move under the host's external field: the change
/// of its energy (or the work, see [`ExternalTerm::is_work`]) in `k_BT`
/// when vertex `vertex` moves from `old_position` to `new_position`
/// (3 doubles each). Return `INFINITY` or NaN to forbid the move.
pub type ExternalDeltaFn = Option<
    unsafe extern "C" fn(
        user_data: *mut c_void,
        vertex: u32,
        old_position: *const f64,
        new_position: *const f64,
        is_protein: u32,
    ) -> f64,
>;

/// The total energy of the host's external field for `n_vertices`
/// positions (`3 · n_vertices` doubles).
pub type ExternalTotalFn =
    Option<unsafe extern "C" fn(user_data: *mut c_void, positions: *const f64, n_vertices: usize) -> f64>;

/// A host-defined energy or work term on vertex moves (an external field:
/// gravity, an optical trap, a flow the host computes…), registered with
/// `minicell_set_external_term`.
///
/// The callbacks run on the thread that calls `minicell_step`, between
/// trial moves; they must not call back into minicell with the same handle,
/// must not unwind (no C++ exceptions) and must be pure functions of their
/// arguments and the host state (a move may be priced and then rejected).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ExternalTerm {
    /// Prices a vertex move (required).
    pub delta: ExternalDeltaFn,
    /// Total energy for the observables (optional: NULL for a work term or
    /// when not needed).
    pub total: ExternalTotalFn,
    /// Handed to both callbacks unchanged.
    pub user_data: *mut c_void,
    /// Non-zero: `delta` is non-conservative work (it enters the acceptance
    /// the same way but is accounted in `work_sum`, not `energy_sum`).
    pub is_work: u32,
}
