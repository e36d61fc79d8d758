//! # minicell-custom-term
//!
//! Two energy terms written by a *user* of minicell, against the public
//! [`EnergyTerm`] API of `minicell-core` only (see `README.md` for the
//! step-by-step tutorial):
//!
//! * [`PressureVolume`] — `W_pV = −ΔP · V`, an osmotic pressure difference
//!   `ΔP` (in `k_BT / l_min³`, positive inflates) times the enclosed volume.
//!   Positions only ([`GeometryLevel::None`]): the volume change of a vertex
//!   move comes from the tetrahedra of the triangles around the moved
//!   vertex, that of a flip from the tetrahedron of the flipped
//!   quadrilateral.
//! * [`SurfaceTension`] — `W_σ = σ · A`, a surface tension `σ` (in
//!   `k_BT / l_min²`) times the total area. It reads the trial vertex areas
//!   the engine computes for the patch ([`GeometryLevel::Patch`]), using
//!   `Σ_i A_i = A`.
//!
//! Both are conservative (they have a global total), so both are tested
//! local-vs-global in `tests/local_global.rs`.

use minicell_core::{BondFlip, Delta, EnergyTerm, GeometryLevel, Mesh, ParamError, Requirements, Vec3, VertexMove};

/// Six times the volume change when vertex `i` moves to `new`, from the
/// tetrahedra `(r_i, r_j, r_{j+1})` of the triangles around it.
///
/// The volume is `V = ⅙ Σ_t r_a · (r_b × r_c)` over the triangles (CCW seen
/// from outside). It does not depend on the origin, and only the triangles
/// around `i` change, so put the origin at the old `r_i`: their old terms
/// vanish and the new ones are `δ · ((r_j − r_i) × (r_{j+1} − r_i))`.
/// Exact (V is linear in each vertex position), and free of the
/// cancellation of large coordinates.
pub fn six_volume_change_of_move(mesh: &Mesh, i: usize, new: &Vec3) -> f64 {
    let ri = mesh.position(i);
    let ring = mesh.neighbours(i);
    let d = ring.len();
    let mut s = Vec3::zeros();
    for k in 0..d {
        let a = mesh.position(ring[k] as usize) - ri;
        let b = mesh.position(ring[(k + 1) % d] as usize) - ri;
        s += a.cross(&b);
    }
    (new - ri).dot(&s)
}

/// Six times the volume change of flipping `(i, k) → (m, p)`: the old
/// triangles `(i, p, k)`, `(i, k, m)` are replaced by `(p, k, m)`,
/// `(m, i, p)`; with the origin at `r_i` three of the four triple products
/// vanish, leaving the signed tetrahedron `(p − i) · ((k − i) × (m − i))`.
pub fn six_volume_change_of_flip(mesh: &Mesh, flip: &BondFlip<'_>) -> f64 {
    let [i, k] = flip.old.map(|v| mesh.position(v as usize));
    let [m, p] = flip.new.map(|v| mesh.position(v as usize));
    (p - i).dot(&(k - i).cross(&(m - i)))
}

/// Pressure–volume work `W_pV = −ΔP V`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureVolume {
    dp: f64,
}

impl PressureVolume {
    /// A pressure difference `ΔP` (inside minus outside, `k_BT / l_min³`,
    /// finite; positive inflates the vesicle).
    pub fn new(dp: f64) -> Result<Self, ParamError> {
        if !dp.is_finite() {
            return Err(ParamError {
                name: "pressure_difference",
                value: dp,
                allowed: "a finite number",
            });
        }
        Ok(PressureVolume { dp })
    }
}

impl EnergyTerm for PressureVolume {
    fn name(&self) -> &'static str {
        "pressure_volume"
    }

    fn requirements(&self) -> Requirements {
        // positions and topology are all we read
        Requirements::NONE
    }

    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let dv = six_volume_change_of_move(mesh, mv.vertex, &mv.new_position) / 6.0;
        Delta::energy(-self.dp * dv)
    }

    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        Delta::energy(-self.dp * six_volume_change_of_flip(mesh, flip) / 6.0)
    }

    // protein exchanges move nothing: the default (zero) is right

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(-self.dp * mesh.volume())
    }
}

/// Surface-tension energy `W_σ = σ A`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceTension {
    sigma: f64,
}

impl SurfaceTension {
    /// A tension `σ` (`k_BT / l_min²`, finite).
    pub fn new(sigma: f64) -> Result<Self, ParamError> {
        if !sigma.is_finite() {
            return Err(ParamError {
                name: "surface_tension",
                value: sigma,
                allowed: "a finite number",
            });
        }
        Ok(SurfaceTension { sigma })
    }

    /// `σ Σ (A_i' − A_i)` over a patch: every vertex whose area changes is in
    /// it, and `Σ_i A_i` is the total area.
    fn patch_delta(&self, patch: &[minicell_core::PatchVertex]) -> Delta {
        let da: f64 = patch.iter().map(|pv| pv.new.area - pv.old.area).sum();
        Delta::energy(self.sigma * da)
    }
}

impl EnergyTerm for SurfaceTension {
    fn name(&self) -> &'static str {
        "surface_tension"
    }

    fn requirements(&self) -> Requirements {
        // the trial areas of the moved vertex and its 1-ring (of the four
        // quadrilateral vertices for flips)
        Requirements {
            vertex_move: GeometryLevel::Patch,
            flip: GeometryLevel::Patch,
            noise: false,
            global: false,
        }
    }

    fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.patch_delta(mv.patch)
    }

    fn bond_flip(&self, _mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.patch_delta(flip.patch)
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(self.sigma * mesh.total_area())
    }
}
