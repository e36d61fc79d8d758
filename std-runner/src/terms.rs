//! Wiring a stage's [`Physics`] into the engine's static term tuple.
//!
//! The runner always uses one concrete type, [`Terms`]: a tuple of five
//! `Option`s. A term that the scene leaves out or gives zero strength is
//! `None`: it is never constructed, asks for no patch geometry
//! ([`minicell::Requirements::NONE`]) and prices every move with one branch.

use std::fmt::Write as _;
use std::path::Path;

use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::shear::Shear;
use minicell::{NormalTiming, ParamError, Vec3};

use crate::error::{Error, Result};
use crate::scene::{NormalChoice, Physics};

/// The runner's term tuple: bending, binding, active force, adhesion, shear.
pub type Terms = (
    Option<Bending>,
    Option<Binding>,
    Option<ActiveForce>,
    Option<Adhesion>,
    Option<Shear>,
);

fn param(file: &Path, prefix: &str, e: ParamError) -> Error {
    Error::range(file, &format!("{prefix}.{}", e.name), e.value, e.allowed)
}

/// Builds the terms of one stage. `z_ad` is the substrate height and
/// `shear_direction` the resolved absolute flow direction (needed only when
/// shear is on). Errors name `file` and `prefix.KEY`.
pub fn build(file: &Path, prefix: &str, p: &Physics, z_ad: f64, shear_direction: Option<[f64; 3]>) -> Result<Terms> {
    let timing = match p.active_force_normal {
        NormalChoice::PostMove => NormalTiming::PostMove,
        NormalChoice::PreMove => NormalTiming::PreMove,
    };
    let bending = if p.bending_rigidity != 0.0 {
        Some(Bending::new(p.bending_rigidity).map_err(|e| param(file, prefix, e))?)
    } else {
        None
    };
    let binding = if p.binding_energy != 0.0 {
        Some(Binding::new(p.binding_energy).map_err(|e| param(file, prefix, e))?)
    } else {
        None
    };
    let active = if p.active_force != 0.0 {
        Some(
            ActiveForce::new(p.active_force)
                .map_err(|e| param(file, prefix, e))?
                .with_normal(timing),
        )
    } else {
        None
    };
    let adhesion = if p.adhesion_strength != 0.0 {
        Some(Adhesion::new(p.adhesion_strength, z_ad, p.adhesion_cutoff).map_err(|e| param(file, prefix, e))?)
    } else {
        None
    };
    let shear = if p.shear_on() {
        let d = shear_direction
            .ok_or_else(|| Error::runtime("internal: shear is on but its direction was not resolved"))?;
        Some(
            Shear::new(p.shear_rate, p.shear_offset, Vec3::new(d[0], d[1], d[2]), z_ad)
                .map_err(|e| param(file, prefix, e))?
                .with_normal(timing),
        )
    } else {
        None
    };
    Ok((bending, binding, active, adhesion, shear))
}

/// A human-readable list of what was built and what was not, one term per
/// line. `shear_note`, if given, replaces the printed flow direction (for a
/// direction that is resolved only when the stage starts).
pub fn describe(t: &Terms, shear_note: Option<&str>) -> String {
    let mut s = String::new();
    let mut line = |built: Option<String>, name: &str, why: &str| {
        let _ = match built {
            Some(d) => writeln!(s, "  built      {name:<13} {d}"),
            None => writeln!(s, "  not built  {name:<13} ({why})"),
        };
    };
    line(
        t.0.as_ref().map(|b| format!("kappa = {}", b.kappa())),
        "bending",
        "bending_rigidity absent or 0",
    );
    line(
        t.1.as_ref().map(|b| format!("w = {}", b.w())),
        "binding",
        "binding_energy absent or 0",
    );
    line(
        t.2.as_ref().map(|a| {
            let normal = match a.normal_timing() {
                minicell::NormalTiming::PostMove => "post-move (the trial normal)",
                minicell::NormalTiming::PreMove => "pre-move (the normal before the move)",
            };
            format!("F = {}, normal = {normal}", a.force())
        }),
        "active_force",
        "active_force absent or 0",
    );
    line(
        t.3.as_ref().map(|a| {
            format!(
                "E_ad = {} per vertex, cutoff = {}, z_ad = {}",
                a.strength(),
                a.cutoff(),
                a.z_ad()
            )
        }),
        "adhesion",
        "adhesion_strength absent or 0",
    );
    line(
        t.4.as_ref().map(|sh| {
            let d = sh.direction();
            let dir = match shear_note {
                Some(n) => n.to_string(),
                None => format!("({:.6}, {:.6}, 0)", d.x, d.y),
            };
            format!(
                "a = {}, b = {}, direction = {dir}, z_ad = {}",
                sh.rate(),
                sh.offset(),
                sh.z_ad()
            )
        }),
        "shear",
        "shear_rate and shear_offset absent or 0",
    );
    s
}

/// Names of the built terms, in tuple order.
pub fn built_names(t: &Terms) -> Vec<&'static str> {
    let mut v = Vec::new();
    if t.0.is_some() {
        v.push("bending");
    }
    if t.1.is_some() {
        v.push("binding");
    }
    if t.2.is_some() {
        v.push("active_force");
    }
    if t.3.is_some() {
        v.push("adhesion");
    }
    if t.4.is_some() {
        v.push("shear");
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ShearDirection;
    use minicell::{EnergyTerm, Requirements};

    fn physics() -> Physics {
        Physics {
            bending_rigidity: 0.0,
            binding_energy: 0.0,
            active_force: 0.0,
            active_force_normal: NormalChoice::PostMove,
            adhesion_strength: 0.0,
            adhesion_cutoff: 1.0,
            shear_rate: 0.0,
            shear_offset: 0.0,
            shear_direction: ShearDirection::Absolute([1.0, 0.0, 0.0]),
        }
    }

    #[test]
    fn absent_or_zero_terms_are_not_built_and_cost_nothing() {
        let t = build(Path::new("s.toml"), "physics", &physics(), -1.0, None).unwrap();
        assert!(t.0.is_none() && t.1.is_none() && t.2.is_none() && t.3.is_none() && t.4.is_none());
        assert_eq!(t.requirements(), Requirements::NONE);
        assert!(built_names(&t).is_empty());
        let d = describe(&t, None);
        assert_eq!(d.matches("not built").count(), 5, "{d}");
    }

    #[test]
    fn only_requested_terms_are_built() {
        let mut p = physics();
        p.bending_rigidity = 20.0;
        p.adhesion_strength = 3.0;
        let t = build(Path::new("s.toml"), "physics", &p, -1.0, None).unwrap();
        assert_eq!(built_names(&t), ["bending", "adhesion"]);
        // bending needs the patch geometry, so the tuple asks for more than nothing
        assert_ne!(t.requirements(), Requirements::NONE);
        let only_adhesion = (
            None::<Bending>,
            None::<Binding>,
            None::<ActiveForce>,
            t.3,
            None::<Shear>,
        );
        assert_eq!(only_adhesion.requirements(), t.3.requirements());
    }

    #[test]
    fn shear_needs_a_direction_and_reports_plugin_ranges() {
        let mut p = physics();
        p.shear_rate = 0.01;
        assert!(build(Path::new("s.toml"), "physics", &p, 0.0, None).is_err());
        let e = build(Path::new("s.toml"), "stage[1].physics", &p, 0.0, Some([0.0, 0.0, 0.0])).unwrap_err();
        assert!(e.message.contains("stage[1].physics.shear_direction"), "{}", e.message);
        let t = build(Path::new("s.toml"), "physics", &p, 0.0, Some([0.0, 3.0, 0.0])).unwrap();
        let d = t.4.unwrap().direction();
        assert!((d.y - 1.0).abs() < 1e-15 && d.x == 0.0);
    }
}
