//! Wiring a stage's [`Physics`](crate::scene::Physics) into the engine's static term set.
//!
//! The runner always uses one concrete type, [`Terms`]: one `Option` per
//! term the scene format knows. A term that the scene leaves out or gives
//! zero strength is `None`: it is never constructed, asks for no patch
//! geometry ([`minicell::Requirements::NONE`]) and prices every move with one
//! branch. [`build`] is the only place that turns a scene into terms.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::area::{AreaConstraint, Stretching};
use minicell::balanced_force::BalancedActiveForce;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::confinement::{Plates, Shape, Substrate};
use minicell::shear::Shear;
use minicell::volume::{Pressure, VolumeConstraint};
use minicell::{
    BondFlip, Change, Delta, EnergyTerm, Mesh, NormalTiming, ParamError, ProteinExchange, Requirements, Vec3,
    VertexMove,
};

use crate::error::{Error, Result};
use crate::scene::{NormalChoice, Scene, SubstrateShape, VolumeTarget};

/// The runner's terms: every term a scene can switch on, each `None` unless
/// the scene sets it.
///
/// The paper's five are summed first, in the order of the paper's model
/// (bending, binding, active force, adhesion, shear). The others sit behind
/// one more `Option` ([`Terms::extra`]), `None` unless a scene builds one of
/// them, so a scene of the paper's model pays one branch per move for them
/// and prices every move with exactly the floating-point operations of a
/// runner that knows only the five.
#[derive(Clone, Debug, Default)]
pub struct Terms {
    /// `W_b`, `physics.bending_rigidity`.
    pub bending: Option<Bending>,
    /// `W_d`, `physics.binding_energy`.
    pub binding: Option<Binding>,
    /// `W_F`, `physics.active_force` (without `force_balance_z`).
    pub active_force: Option<ActiveForce>,
    /// `W_ad` on the plane, `physics.adhesion_strength` (`substrate.shape = "plane"`).
    pub adhesion: Option<Adhesion>,
    /// `W_s`, `physics.shear_rate` / `shear_offset`.
    pub shear: Option<Shear>,
    /// The terms beyond the paper's model; `None` when none is built.
    pub extra: Option<ExtraTerms>,
}

/// The terms beyond the paper's model (MODEL.md §5g).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExtraTerms {
    /// The active force with its net upward part cancelled
    /// (`physics.force_balance_z = true`).
    pub balanced_force: Option<BalancedActiveForce>,
    /// A sphere, cylinder or striped substrate (`substrate.shape`), with
    /// `physics.adhesion_strength` per adhered vertex.
    pub substrate: Option<Substrate>,
    /// `½ K_A (A − A₀)²`, `physics.area_stiffness`.
    pub area: Option<AreaConstraint>,
    /// `½ K_s Σ_i (A_i − a₀)² / a₀`, `physics.stretching_modulus`.
    pub stretching: Option<Stretching>,
    /// `−Δp V`, `physics.pressure_difference`.
    pub pressure: Option<Pressure>,
    /// `½ K_V (V − V₀)²`, `physics.volume_stiffness`.
    pub volume: Option<VolumeConstraint>,
    /// Two hard plates, `physics.plate_bottom` / `plate_top`.
    pub plates: Option<Plates>,
}

const NO_EXTRA: ExtraTerms = ExtraTerms {
    balanced_force: None,
    substrate: None,
    area: None,
    stretching: None,
    pressure: None,
    volume: None,
    plates: None,
};

/// The paper's five terms, in their summation order.
type PaperTerms<'a> = (
    &'a Option<Bending>,
    &'a Option<Binding>,
    &'a Option<ActiveForce>,
    &'a Option<Adhesion>,
    &'a Option<Shear>,
);

/// The terms beyond the paper's.
type ExtraParts<'a> = (
    &'a Option<BalancedActiveForce>,
    &'a Option<Substrate>,
    &'a Option<AreaConstraint>,
    &'a Option<Stretching>,
    &'a Option<Pressure>,
    &'a Option<VolumeConstraint>,
    &'a Option<Plates>,
);

// The composition rules (sum of deltas and totals, largest state
// deviation) are core's tuple implementations; these views hand the fields
// to them, so the structs add names, not arithmetic.
impl ExtraTerms {
    /// True if no term is built.
    pub fn is_empty(&self) -> bool {
        *self == NO_EXTRA
    }

    #[inline]
    fn parts(&self) -> ExtraParts<'_> {
        (
            &self.balanced_force,
            &self.substrate,
            &self.area,
            &self.stretching,
            &self.pressure,
            &self.volume,
            &self.plates,
        )
    }

    #[inline]
    #[allow(clippy::type_complexity)]
    fn parts_mut(
        &mut self,
    ) -> (
        &mut Option<BalancedActiveForce>,
        &mut Option<Substrate>,
        &mut Option<AreaConstraint>,
        &mut Option<Stretching>,
        &mut Option<Pressure>,
        &mut Option<VolumeConstraint>,
        &mut Option<Plates>,
    ) {
        (
            &mut self.balanced_force,
            &mut self.substrate,
            &mut self.area,
            &mut self.stretching,
            &mut self.pressure,
            &mut self.volume,
            &mut self.plates,
        )
    }
}

impl EnergyTerm for ExtraTerms {
    fn name(&self) -> &'static str {
        "terms beyond the paper's"
    }
    fn requirements(&self) -> Requirements {
        self.parts().requirements()
    }
    // Out of line: the engine's loop for the paper's terms stays as it was,
    // and a scene with extra terms pays one call per trial.
    #[inline(never)]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.parts().vertex_move(mesh, mv)
    }
    #[inline(never)]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.parts().bond_flip(mesh, flip)
    }
    #[inline]
    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        self.parts().protein_exchange(mesh, ex)
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        self.parts().total(mesh)
    }
    fn for_each_total(&self, mesh: &Mesh, f: &mut dyn FnMut(&'static str, f64)) {
        self.parts().for_each_total(mesh, f)
    }
    #[inline(never)]
    fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
        self.parts_mut().commit(mesh, change)
    }
    #[inline]
    fn sync(&mut self, mesh: &Mesh) {
        self.parts_mut().sync(mesh)
    }
    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        self.parts().state_deviation(mesh)
    }
}

impl Terms {
    #[inline]
    fn paper(&self) -> PaperTerms<'_> {
        (
            &self.bending,
            &self.binding,
            &self.active_force,
            &self.adhesion,
            &self.shear,
        )
    }

    #[inline]
    #[allow(clippy::type_complexity)]
    fn parts_mut(
        &mut self,
    ) -> (
        (
            &mut Option<Bending>,
            &mut Option<Binding>,
            &mut Option<ActiveForce>,
            &mut Option<Adhesion>,
            &mut Option<Shear>,
        ),
        &mut Option<ExtraTerms>,
    ) {
        (
            (
                &mut self.bending,
                &mut self.binding,
                &mut self.active_force,
                &mut self.adhesion,
                &mut self.shear,
            ),
            &mut self.extra,
        )
    }

    /// The terms beyond the paper's (all `None` when [`Terms::extra`] is).
    pub fn extras(&self) -> &ExtraTerms {
        self.extra.as_ref().unwrap_or(&NO_EXTRA)
    }

    /// The active force on the protein vertices, for measurements: the
    /// plain term, or for a balanced one the same force without its
    /// uniform counter-force (`Σ_proteins F n̂`).
    pub fn protein_force(&self) -> Option<ActiveForce> {
        match (&self.active_force, &self.extras().balanced_force) {
            (Some(a), _) => Some(*a),
            (None, Some(b)) => ActiveForce::new(b.force())
                .ok()
                .map(|a| a.with_normal(b.normal_timing())),
            (None, None) => None,
        }
    }

    /// The adhesion energy `W_ad`: of the plane or of the shaped substrate.
    pub fn adhesion_energy(&self, mesh: &Mesh) -> Option<f64> {
        match &self.extras().substrate {
            Some(s) => s.total(mesh),
            None => self.adhesion.total(mesh),
        }
    }

    /// The summed energy of the conservative terms beyond the paper's
    /// (area, stretching, pressure, volume, plates), `None` if none is built.
    pub fn extra_energy(&self, mesh: &Mesh) -> Option<f64> {
        let (_, _, area, stretching, pressure, volume, plates) = self.extras().parts();
        (area, stretching, pressure, volume, plates).total(mesh)
    }

    /// Which vertices are adhered: those within the shaped substrate's
    /// cut-off if there is one, else those with `0 ≤ z − z_ad < cutoff`
    /// when the scene has a substrate plane (`z_ad`), else `None`.
    pub fn adhered(&self, mesh: &Mesh, z_ad: Option<f64>, cutoff: f64) -> Option<Vec<bool>> {
        if let Some(s) = &self.extras().substrate {
            return Some(mesh.positions().iter().map(|p| s.is_adhered(p)).collect());
        }
        z_ad.map(|z| {
            mesh.positions()
                .iter()
                .map(|p| (0.0..cutoff).contains(&(p.z - z)))
                .collect()
        })
    }
}

impl EnergyTerm for Terms {
    fn name(&self) -> &'static str {
        "runner terms"
    }
    fn requirements(&self) -> Requirements {
        (self.paper(), &self.extra).requirements()
    }
    // The three prices add the extra terms only when there are any: an
    // absent term costs a branch, not an addition of zero (which the
    // compiler may not drop: x + 0 is not x for x = −0).
    #[inline(always)]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let d = self.paper().vertex_move(mesh, mv);
        match &self.extra {
            Some(e) => d + e.vertex_move(mesh, mv),
            None => d,
        }
    }
    #[inline(always)]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        let d = self.paper().bond_flip(mesh, flip);
        match &self.extra {
            Some(e) => d + e.bond_flip(mesh, flip),
            None => d,
        }
    }
    #[inline]
    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        let d = self.paper().protein_exchange(mesh, ex);
        match &self.extra {
            Some(e) => d + e.protein_exchange(mesh, ex),
            None => d,
        }
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        (self.paper(), &self.extra).total(mesh)
    }
    fn for_each_total(&self, mesh: &Mesh, f: &mut dyn FnMut(&'static str, f64)) {
        (self.paper(), &self.extra).for_each_total(mesh, f)
    }
    #[inline(always)]
    fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
        self.parts_mut().commit(mesh, change)
    }
    #[inline]
    fn sync(&mut self, mesh: &Mesh) {
        self.parts_mut().sync(mesh)
    }
    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        (self.paper(), &self.extra).state_deviation(mesh)
    }
}

/// The key prefix of stage `k`'s physics in messages: `physics` for a
/// scene without `[[stage]]` tables, else `stage[k].physics`.
pub fn physics_prefix(scene: &Scene, k: usize) -> String {
    if scene.stages.len() == 1 {
        "physics".to_string()
    } else {
        format!("stage[{k}].physics")
    }
}

fn param(file: &Path, prefix: &str, e: ParamError) -> Error {
    Error::range(file, &format!("{prefix}.{}", e.name), e.value, e.allowed)
}

/// The height of the centre (or axis) of a sphere or cylinder of `radius`
/// whose top is at `top`: `top − radius`, lowered by the round-off of that
/// difference, so that a vertex at `top` right above it lies on the surface
/// and not inside (the substrate forbids any vertex inside).
fn centre_below(top: f64, radius: f64) -> f64 {
    let mut c = top - radius;
    while top - c < radius {
        c -= c.abs().max(radius) * f64::EPSILON;
    }
    c
}

/// The confinement plugin's shape of a scene substrate with its top (or
/// plane) at `z_ad`.
pub fn substrate_shape(shape: &SubstrateShape, z_ad: f64) -> Option<Shape> {
    match *shape {
        SubstrateShape::Plane => None,
        SubstrateShape::Sphere { radius, center } => Some(Shape::Sphere {
            center: [center[0], center[1], centre_below(z_ad, radius)],
            radius,
        }),
        SubstrateShape::CylinderX { radius, y } => Some(Shape::CylinderX {
            y,
            z: centre_below(z_ad, radius),
            radius,
        }),
        SubstrateShape::CylinderY { radius, x } => Some(Shape::CylinderY {
            x,
            z: centre_below(z_ad, radius),
            radius,
        }),
        SubstrateShape::Stripes { period, width } => Some(Shape::Stripes {
            height: z_ad,
            period,
            width,
        }),
    }
}

/// Builds the terms of stage `k` of `scene` (substrate height and, where a
/// stage needs it, the initial geometry resolved). `shear_direction` is the
/// resolved absolute flow direction (needed only when shear is on). Errors
/// name the scene file and the key.
pub fn build(scene: &Scene, k: usize, shear_direction: Option<[f64; 3]>) -> Result<Terms> {
    let file = PathBuf::from(&scene.source);
    let file = file.as_path();
    let prefix = physics_prefix(scene, k);
    let prefix = prefix.as_str();
    let p = &scene.stages[k].physics;
    let z_ad = scene.substrate_height.unwrap_or(0.0);
    let err = |e: ParamError| param(file, prefix, e);
    let timing = match p.active_force_normal {
        NormalChoice::PostMove => NormalTiming::PostMove,
        NormalChoice::PreMove => NormalTiming::PreMove,
    };
    let mut t = Terms::default();
    let mut x = ExtraTerms::default();
    if p.bending_rigidity != 0.0 {
        t.bending = Some(Bending::new(p.bending_rigidity).map_err(err)?);
    }
    if p.binding_energy != 0.0 {
        t.binding = Some(Binding::new(p.binding_energy).map_err(err)?);
    }
    if p.active_force != 0.0 {
        if p.force_balance_z {
            x.balanced_force = Some(
                BalancedActiveForce::new(p.active_force)
                    .map_err(err)?
                    .with_normal(timing),
            );
        } else {
            t.active_force = Some(
                ActiveForce::new(p.active_force)
                    .and_then(|f| f.with_normal(timing).with_noise(p.force_noise_sd))
                    .map_err(err)?,
            );
        }
    }
    match substrate_shape(&scene.substrate_shape, z_ad) {
        None => {
            if p.adhesion_strength != 0.0 {
                t.adhesion = Some(Adhesion::new(p.adhesion_strength, z_ad, p.adhesion_cutoff).map_err(err)?);
            }
        }
        // A shaped substrate is an obstacle in every stage, adhesive or not.
        Some(shape) => {
            x.substrate = Some(Substrate::new(shape, p.adhesion_strength, p.adhesion_cutoff).map_err(err)?);
        }
    }
    if p.shear_on() {
        let d = shear_direction
            .ok_or_else(|| Error::runtime("internal: shear is on but its direction was not resolved"))?;
        t.shear = Some(
            Shear::new(p.shear_rate, p.shear_offset, Vec3::new(d[0], d[1], d[2]), z_ad)
                .map_err(err)?
                .with_normal(timing),
        );
    }
    let initial = || {
        scene
            .initial_geometry
            .ok_or_else(|| Error::runtime("internal: the initial geometry was not resolved"))
    };
    if let Some(a) = p.area {
        let target = match a.target {
            Some(x) => x,
            None => initial()?.area,
        };
        x.area = Some(AreaConstraint::new(a.stiffness, target).map_err(err)?);
    }
    if let Some(s) = p.stretching {
        let a0 = match s.vertex_area {
            Some(x) => x,
            None => {
                let g = initial()?;
                g.area / g.vertices as f64
            }
        };
        x.stretching = Some(Stretching::new(s.modulus, a0).map_err(err)?);
    }
    if let Some(dp) = p.pressure_difference {
        x.pressure = Some(Pressure::new(dp).map_err(err)?);
    }
    if let Some(v) = p.volume {
        x.volume = Some(
            match v.target {
                VolumeTarget::Initial => VolumeConstraint::new(v.stiffness, initial()?.volume),
                VolumeTarget::Volume(v0) => VolumeConstraint::new(v.stiffness, v0),
                VolumeTarget::Reduced(r) => VolumeConstraint::with_reduced_volume(v.stiffness, r, initial()?.area),
            }
            .map_err(err)?,
        );
    }
    if let Some([bottom, top]) = p.plates {
        x.plates = Some(Plates::new(bottom, top).map_err(err)?);
    }
    t.extra = (!x.is_empty()).then_some(x);
    check_schedule(scene, prefix, &t)?;
    Ok(t)
}

/// Checks that `mesh`, the state at the start of stage `k`, is allowed by
/// the stage's hard terms (plates, a shaped substrate): a state outside
/// them would have an infinite energy.
pub fn check_start(scene: &Scene, k: usize, t: &Terms, mesh: &Mesh) -> Result<()> {
    let file = Path::new(&scene.source);
    let prefix = physics_prefix(scene, k);
    let when = if k == 0 {
        "the initial mesh".to_string()
    } else {
        format!("the mesh at the start of stage {k}")
    };
    if let Some(pl) = &t.extras().plates {
        let lo = mesh.min_z();
        let hi = mesh.positions().iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
        if lo < pl.bottom() {
            return Err(Error::range(
                file,
                &format!("{prefix}.plate_bottom"),
                pl.bottom(),
                &format!("≤ {lo}, the lowest vertex of {when}"),
            ));
        }
        if hi > pl.top() {
            return Err(Error::range(
                file,
                &format!("{prefix}.plate_top"),
                pl.top(),
                &format!("≥ {hi}, the highest vertex of {when}"),
            ));
        }
    }
    if let Some(s) = &t.extras().substrate {
        if let Some(i) = mesh.positions().iter().position(|p| !(s.shape().distance(p) >= 0.0)) {
            return Err(Error::range(
                file,
                "substrate.height",
                scene.substrate_height.unwrap_or(0.0),
                &format!(
                    "a substrate that no vertex of {when} is inside; vertex {i} is {} inside it: lower substrate.height or move substrate.center",
                    -s.shape().distance(&mesh.position(i))
                ),
            ));
        }
    }
    Ok(())
}

fn timing_words(t: NormalTiming) -> &'static str {
    match t {
        NormalTiming::PostMove => "post-move (the trial normal)",
        NormalTiming::PreMove => "pre-move (the normal before the move)",
    }
}

/// A human-readable list of what was built and what was not, one term per
/// line. `shear_note`, if given, replaces the printed flow direction (for a
/// direction that is resolved only when the stage starts).
pub fn describe(t: &Terms, shear_note: Option<&str>) -> String {
    let mut s = String::new();
    let mut line = |built: Option<(&str, String)>, name: &str, why: &str| {
        let _ = match built {
            Some((n, d)) => writeln!(s, "  built      {n:<21} {d}"),
            None => writeln!(s, "  not built  {name:<21} ({why})"),
        };
    };
    line(
        t.bending
            .as_ref()
            .map(|b| ("bending", format!("kappa = {}", b.kappa()))),
        "bending",
        "bending_rigidity absent or 0",
    );
    line(
        t.binding.as_ref().map(|b| ("binding", format!("w = {}", b.w()))),
        "binding",
        "binding_energy absent or 0",
    );
    let x = t.extras();
    let active = match (&t.active_force, &x.balanced_force) {
        (Some(a), _) => Some((
            "active_force",
            if a.noise_sd() > 0.0 {
                format!(
                    "F = {}, normal = {}, Gaussian noise on F per protein trial, s.d. {} truncated at F + X = 0 (force_noise_sd)",
                    a.force(),
                    timing_words(a.normal_timing()),
                    a.noise_sd()
                )
            } else {
                format!("F = {}, normal = {}", a.force(), timing_words(a.normal_timing()))
            },
        )),
        (None, Some(b)) => Some((
            "balanced_active_force",
            format!(
                "F = {}, normal = {}, net upward force cancelled by a uniform counter-force (force_balance_z)",
                b.force(),
                timing_words(b.normal_timing())
            ),
        )),
        (None, None) => None,
    };
    line(active, "active_force", "active_force absent or 0");
    let adhesion = match (&t.adhesion, &x.substrate) {
        (Some(a), _) => Some((
            "adhesion",
            format!(
                "E_ad = {} per vertex, cutoff = {}, z_ad = {}",
                a.strength(),
                a.cutoff(),
                a.z_ad()
            ),
        )),
        (None, Some(sub)) => {
            let shape = match *sub.shape() {
                Shape::Sphere { center, radius } => format!(
                    "sphere of radius {radius} centred at ({}, {}, {})",
                    center[0], center[1], center[2]
                ),
                Shape::CylinderX { y, z, radius } => {
                    format!("cylinder of radius {radius} along x through y = {y}, z = {z}")
                }
                Shape::CylinderY { x, z, radius } => {
                    format!("cylinder of radius {radius} along y through x = {x}, z = {z}")
                }
                Shape::Stripes { height, period, width } => {
                    format!("plane z = {height}, adhesive on stripes of width {width} every {period} along x")
                }
            };
            Some((
                "substrate",
                format!(
                    "{shape}, hard surface; E_ad = {} per vertex within {}",
                    sub.strength(),
                    sub.cutoff()
                ),
            ))
        }
        (None, None) => None,
    };
    line(adhesion, "adhesion", "adhesion_strength absent or 0");
    line(
        t.shear.as_ref().map(|sh| {
            let d = sh.direction();
            let dir = match shear_note {
                Some(n) => n.to_string(),
                None => format!("({:.6}, {:.6}, 0)", d.x, d.y),
            };
            (
                "shear",
                format!(
                    "a = {}, b = {}, direction = {dir}, z_ad = {}",
                    sh.rate(),
                    sh.offset(),
                    sh.z_ad()
                ),
            )
        }),
        "shear",
        "shear_rate and shear_offset absent or 0",
    );
    line(
        x.area.as_ref().map(|a| {
            (
                "area_constraint",
                format!("K_A = {}, A0 = {}", a.stiffness(), a.target_area()),
            )
        }),
        "area_constraint",
        "area_stiffness absent or 0",
    );
    line(
        x.stretching.as_ref().map(|a| {
            (
                "stretching",
                format!("K_s = {}, a0 = {} per vertex", a.modulus(), a.vertex_area()),
            )
        }),
        "stretching",
        "stretching_modulus absent or 0",
    );
    line(
        x.pressure
            .as_ref()
            .map(|p| ("pressure", format!("dp = {}", p.pressure_difference()))),
        "pressure",
        "pressure_difference absent or 0",
    );
    line(
        x.volume.as_ref().map(|v| {
            (
                "volume_constraint",
                format!("K_V = {}, V0 = {}", v.stiffness(), v.target_volume()),
            )
        }),
        "volume_constraint",
        "volume_stiffness absent or 0",
    );
    line(
        x.plates.as_ref().map(|p| {
            (
                "plates",
                format!("hard plates at z = {} and z = {}", p.bottom(), p.top()),
            )
        }),
        "plates",
        "plate_bottom and plate_top absent",
    );
    s
}

/// Names of the built terms (their [`EnergyTerm::name`]s), the paper's terms first.
pub fn built_names(t: &Terms) -> Vec<&'static str> {
    built(t).into_iter().map(|(name, _)| name).collect()
}

/// Each built term's name and requirements, the paper's terms first.
fn built(t: &Terms) -> Vec<(&'static str, Requirements)> {
    fn one<E: EnergyTerm>(e: &Option<E>) -> Option<(&'static str, Requirements)> {
        e.as_ref().map(|e| (e.name(), e.requirements()))
    }
    let (b, bi, a, ad, sh) = t.paper();
    let (bal, sub, ar, st, pr, vo, pl) = t.extras().parts();
    [
        one(b),
        one(bi),
        one(a),
        one(ad),
        one(sh),
        one(bal),
        one(sub),
        one(ar),
        one(st),
        one(pr),
        one(vo),
        one(pl),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// Refuses, under the checkerboard schedule, the built terms that say
/// their price depends on the whole vesicle ([`Requirements::global`]):
/// the terms themselves decide, so a new global term needs no entry here.
fn check_schedule(scene: &Scene, prefix: &str, t: &Terms) -> Result<()> {
    if !scene.moves.checkerboard {
        return Ok(());
    }
    let global: Vec<&str> = built(t)
        .into_iter()
        .filter(|(_, r)| r.global)
        .map(|(name, _)| name)
        .collect();
    if global.is_empty() {
        return Ok(());
    }
    Err(Error::input(format!(
        "{}: moves.schedule = \"checkerboard\" cannot be combined with the {} term{} of {prefix}: {} on the whole vesicle, which couples every cube to every other (use the serial schedule)",
        scene.source,
        global.join(", "),
        if global.len() == 1 { "" } else { "s" },
        if global.len() == 1 { "its price depends" } else { "their prices depend" },
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{self, InitialGeometry};
    use minicell::{builder, EnergyTerm, Requirements};

    /// A resolved one-stage scene on the nshell = 4 dipyramid with `physics` added.
    fn scene_with(physics: &str, substrate: &str) -> Scene {
        resolved(&format!(
            "seed = 1\n[mesh]\nnshell = 4\n[run]\nsweeps = 1\n[substrate]\n{substrate}[physics]\n{physics}"
        ))
    }

    /// The scene `text` on the nshell = 4 dipyramid, resolved as a run resolves it.
    fn resolved(text: &str) -> Scene {
        let mut sc = scene::parse(Path::new("s.toml"), text).unwrap();
        let mesh = builder::dipyramid(4).unwrap();
        sc.substrate_height = Some(mesh.min_z());
        sc.initial_geometry = Some(InitialGeometry {
            area: minicell::area::vertex_area_sum(&mesh),
            volume: mesh.volume(),
            vertices: mesh.n_vertices(),
        });
        sc
    }

    #[test]
    fn the_checkerboard_schedule_refuses_the_terms_that_say_they_are_global() {
        let cb = "seed = 1\n[mesh]\nnshell = 4\n[moves]\nschedule = \"checkerboard\"\n";
        let one = |physics: &str| format!("{cb}[run]\nsweeps = 1\n[physics]\n{physics}");
        let refused = [
            (one("volume_stiffness = 1.0\n"), "the volume_constraint term of physics"),
            (one("area_stiffness = 1.0\n"), "the area_constraint term of physics"),
            (
                one("active_force = 2.0\nforce_balance_z = true\n"),
                "the balanced_active_force term of physics",
            ),
            (
                one("area_stiffness = 1.0\nvolume_stiffness = 1.0\n"),
                "the area_constraint, volume_constraint terms of physics",
            ),
        ];
        for (text, want) in refused {
            let e = build(&resolved(&text), 0, None).unwrap_err();
            assert!(e.message.contains(want), "{want}: {}", e.message);
            assert!(e.message.starts_with("s.toml: moves.schedule"), "{}", e.message);
            assert!(!e.message.contains('\n'), "{}", e.message);
        }
        // The stage that asks for one is named; local terms build.
        let staged = format!(
            "{cb}[[stage]]\nsweeps = 1\n[stage.physics]\nbending_rigidity = 20.0\nadhesion_strength = 1.0\n\
             [[stage]]\nsweeps = 1\n[stage.physics]\npressure_difference = 0.1\nstretching_modulus = 1.0\n\
             [[stage]]\nsweeps = 1\n[stage.physics]\nvolume_stiffness = 1.0\n"
        );
        let sc = resolved(&staged);
        assert!(build(&sc, 0, None).is_ok());
        assert!(build(&sc, 1, None).is_ok());
        let e = build(&sc, 2, None).unwrap_err();
        assert!(
            e.message.contains("volume_constraint term of stage[2].physics"),
            "{}",
            e.message
        );
        // The serial schedule builds the same global terms.
        let serial = resolved("seed = 1\n[mesh]\nnshell = 4\n[run]\nsweeps = 1\n[physics]\nvolume_stiffness = 1.0\n");
        assert!(build(&serial, 0, None).unwrap().requirements().global);
    }

    #[test]
    fn absent_or_zero_terms_are_not_built_and_cost_nothing() {
        let sc = scene_with(
            "area_stiffness = 0.0\npressure_difference = 0.0\nforce_balance_z = true\n",
            "",
        );
        let t = build(&sc, 0, None).unwrap();
        assert_eq!(t.requirements(), Requirements::NONE);
        assert!(built_names(&t).is_empty());
        let d = describe(&t, None);
        assert_eq!(d.matches("not built").count(), 10, "{d}");
        let mesh = builder::dipyramid(4).unwrap();
        assert_eq!(t.total(&mesh), None);
        assert_eq!(t.extra_energy(&mesh), None);
        assert!(t.extra.is_none(), "nothing beyond the paper's terms is built");
    }

    #[test]
    fn only_requested_terms_are_built() {
        let sc = scene_with("bending_rigidity = 20.0\nadhesion_strength = 3.0\n", "");
        let t = build(&sc, 0, None).unwrap();
        assert_eq!(built_names(&t), ["bending", "adhesion"]);
        // bending needs the patch geometry, so the set asks for more than nothing
        assert_ne!(t.requirements(), Requirements::NONE);
        let only_adhesion = Terms {
            adhesion: t.adhesion,
            ..Terms::default()
        };
        assert_eq!(only_adhesion.requirements(), t.adhesion.requirements());
    }

    #[test]
    fn force_noise_is_built_into_the_active_force_and_asks_for_a_draw() {
        let sc = scene_with("active_force = 2.0\nforce_noise_sd = 0.4\n", "");
        let t = build(&sc, 0, None).unwrap();
        let a = t.active_force.unwrap();
        assert_eq!((a.force(), a.noise_sd()), (2.0, 0.4));
        assert!(t.requirements().noise);
        assert!(describe(&t, None).contains("s.d. 0.4"));
        let plain = build(&scene_with("active_force = 2.0\n", ""), 0, None).unwrap();
        assert!(!plain.requirements().noise);
        assert_eq!(plain.active_force.unwrap().noise_sd(), 0.0);
    }

    #[test]
    fn every_term_beyond_the_paper_is_built_from_its_keys() {
        let sc = scene_with(
            "active_force = 2.0\nforce_balance_z = true\nadhesion_strength = 1.0\narea_stiffness = 3.0\n\
             stretching_modulus = 2.0\npressure_difference = 0.5\nvolume_stiffness = 1.0\nreduced_volume = 0.9\n\
             plate_bottom = -20.0\nplate_top = 20.0\n",
            "shape = \"sphere\"\nradius = 8.0\n",
        );
        let t = build(&sc, 0, None).unwrap();
        assert_eq!(
            built_names(&t),
            [
                "balanced_active_force",
                "substrate",
                "area_constraint",
                "stretching",
                "pressure",
                "volume_constraint",
                "plates"
            ]
        );
        let g = sc.initial_geometry.unwrap();
        let x = t.extras();
        assert_eq!(x.area.unwrap().target_area(), g.area);
        assert_eq!(x.stretching.unwrap().vertex_area(), g.area / g.vertices as f64);
        let r_a = (g.area / (4.0 * std::f64::consts::PI)).sqrt();
        let v0 = 0.9 * 4.0 / 3.0 * std::f64::consts::PI * r_a.powi(3);
        assert!((x.volume.unwrap().target_volume() - v0).abs() < 1e-9 * v0);
        let d = describe(&t, None);
        assert_eq!(d.matches("not built").count(), 3, "{d}");
        assert!(d.contains("sphere of radius 8"), "{d}");
        // the sphere touches the bottom apex without containing it
        let mesh = builder::dipyramid(4).unwrap();
        check_start(&sc, 0, &t, &mesh).unwrap();
        assert!(x.substrate.unwrap().is_adhered(
            &mesh.position(
                (0..mesh.n_vertices())
                    .min_by(|&a, &b| mesh.position(a).z.total_cmp(&mesh.position(b).z))
                    .unwrap()
            )
        ));
        // the measured active force is the protein part of the balanced one
        assert_eq!(t.protein_force().unwrap().force(), 2.0);
    }

    #[test]
    fn the_top_of_a_round_substrate_is_never_inside_it() {
        for top in [-10.724914687230324, -3.3, 0.1, 7.0] {
            for r in [0.5, 1.0, 3.7, 5.0, 1e3] {
                let c = centre_below(top, r);
                assert!(top - c >= r && top - c - r < 1e-12 * r.max(top.abs()), "{top} {r} {c}");
            }
        }
    }

    #[test]
    fn a_mesh_outside_the_hard_terms_is_refused_by_key() {
        let sc = scene_with("plate_bottom = -1.0\nplate_top = 20.0\n", "");
        let t = build(&sc, 0, None).unwrap();
        let mesh = builder::dipyramid(4).unwrap();
        let e = check_start(&sc, 0, &t, &mesh).unwrap_err();
        assert!(
            e.message.contains("physics.plate_bottom = -1 is out of range"),
            "{}",
            e.message
        );
        let mut sc = scene_with("", "shape = \"cylinder-y\"\nradius = 2.0\n");
        sc.substrate_height = Some(0.0);
        let t = build(&sc, 0, None).unwrap();
        let e = check_start(&sc, 0, &t, &mesh).unwrap_err();
        assert!(e.message.contains("substrate.height = 0"), "{}", e.message);
    }

    #[test]
    fn shear_needs_a_direction_and_reports_plugin_ranges() {
        let sc = scene_with("shear_rate = 0.01\n", "");
        assert!(build(&sc, 0, None).is_err());
        let e = build(&sc, 0, Some([0.0, 0.0, 0.0])).unwrap_err();
        assert!(e.message.contains("physics.shear_direction"), "{}", e.message);
        let t = build(&sc, 0, Some([0.0, 3.0, 0.0])).unwrap();
        let d = t.shear.unwrap().direction();
        assert!((d.y - 1.0).abs() < 1e-15 && d.x == 0.0);
    }
}
