//! Scene text for the C ABI (`minicell_create_from_scene`,
//! `minicell_params_apply_scene`): the TOML scenes of the `minicell`
//! runner, read by the runner's own parser (the `minicell-scene` crate), so
//! a scene means the same here and there and a bad one gets the same
//! one-line error, naming `scene`, the line or key, the value and the
//! allowed range. The format is documented in `std-runner/README.md`.
//!
//! ```
//! let p = minicell_ffi::scene::parse(
//!     "seed = 7\n[mesh]\nnshell = 6\n[physics]\nbending_rigidity = 10.0\n",
//! )
//! .unwrap();
//! assert_eq!((p.nshell, p.bending_rigidity, p.active_force), (6, 10.0, 0.0));
//!
//! let e = minicell_ffi::scene::parse("seed = 7\n[mesh]\nnshell = 6\nkapa = 10\n").unwrap_err();
//! assert!(e.message.starts_with("scene:4:1: key `mesh.kapa` = 10: unknown field `kapa`"));
//! ```
//!
//! A host steps the simulation itself, so `run.sweeps` may be left out.
//! What [`Params`] cannot express is refused with [`Status::Scene`] and a
//! message naming the key: more than one stage or a stage-start rotation,
//! a flow direction relative to the polarity, `mesh.input` (use
//! `minicell_create_with_mesh`), seeded protein placements, shaped
//! substrates and the terms beyond the paper's model. `run.fix_com_xy`
//! becomes `recenter_xy_every = run.frame_sweeps`; the other `[run]` keys
//! and `description` have no effect here.

use std::path::Path;

use minicell_scene::placement::Placement;
use minicell_scene::scene::{self, MeshSource, NormalChoice, Orient, ProteinSource, Scene, ShearDirection};
use toml::{Table, Value};

use crate::error::{Error, Status};
use crate::params::*;

/// The name scene text goes by in messages.
pub const SOURCE: &str = "scene";

fn scene_error(e: minicell_scene::Error) -> Error {
    Error::new(Status::Scene, e.message)
}

fn refused(key: &str, why: &str) -> Error {
    Error::new(
        Status::Scene,
        format!("{SOURCE}: {key}: {why} (the C ABI runs the paper's five terms on the dipyramid, with one set of parameters that the host changes between steps)"),
    )
}

/// Parses a complete scene into parameters: every key the scene leaves out
/// takes the runner's default (an absent strength: the term is not built).
///
/// Errors have [`Status::Scene`] and the runner's message.
pub fn parse(text: &str) -> Result<Params, Error> {
    let s = scene::parse_for_host(Path::new(SOURCE), text, &Table::new()).map_err(scene_error)?;
    params_of(&s)
}

/// Parses a scene laid over `base`: the scene's keys replace those of
/// `base` (given as [`scene_table`]), the others keep `base`'s values.
pub fn parse_onto(text: &str, base: Params) -> Result<Params, Error> {
    let s = scene::parse_for_host(Path::new(SOURCE), text, &scene_table(&base)).map_err(scene_error)?;
    let mut p = params_of(&s)?;
    // a scene's integers are i64: a larger host seed survives when the text
    // does not set its own
    let own: Table = toml::from_str(text).unwrap_or_default();
    if !own.contains_key("seed") {
        p.seed = base.seed;
    }
    Ok(p)
}

fn table(entries: Vec<(&str, Value)>) -> Value {
    Value::Table(entries.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

/// The scene of `p` as a TOML table (the keys of `std-runner/README.md`).
pub fn scene_table(p: &Params) -> Table {
    let f = Value::Float;
    let mut substrate = vec![("wall", Value::Boolean(p.wall != 0))];
    if !p.substrate_height.is_nan() {
        substrate.push(("height", f(p.substrate_height)));
    }
    let normal = if p.work_normal == MINICELL_NORMAL_PRE_MOVE {
        "pre-move"
    } else {
        "post-move"
    };
    let mut run = vec![("fix_com_xy", Value::Boolean(p.recenter_xy_every > 0))];
    if p.recenter_xy_every > 0 {
        run.push((
            "frame_sweeps",
            Value::Integer(p.recenter_xy_every.min(i64::MAX as u64) as i64),
        ));
    }
    let mut t = Table::new();
    t.insert("seed".into(), Value::Integer((p.seed & i64::MAX as u64) as i64));
    for (k, v) in [
        ("mesh", table(vec![("nshell", Value::Integer(p.nshell.into()))])),
        (
            "proteins",
            table(vec![
                ("count", Value::Integer(p.n_proteins.into())),
                ("spontaneous_curvature", f(p.spontaneous_curvature)),
            ]),
        ),
        ("substrate", table(substrate)),
        (
            "physics",
            table(vec![
                ("bending_rigidity", f(p.bending_rigidity)),
                ("binding_energy", f(p.binding_energy)),
                ("active_force", f(p.active_force)),
                ("active_force_normal", Value::String(normal.into())),
                ("adhesion_strength", f(p.adhesion_strength)),
                ("adhesion_cutoff", f(p.adhesion_cutoff)),
                ("shear_rate", f(p.shear_rate)),
                ("shear_offset", f(p.shear_offset)),
                (
                    "shear_direction",
                    Value::Array(vec![f(p.shear_direction_x), f(p.shear_direction_y)]),
                ),
            ]),
        ),
        (
            "moves",
            table(vec![
                ("step_size", f(p.step_size)),
                ("max_bond_length", f(p.max_bond_length)),
                ("flips_per_vertex", f(p.flips_per_vertex)),
                ("protein_exchanges_per_vertex", f(p.protein_exchanges_per_vertex)),
                (
                    "vertex_order",
                    Value::String(if p.vertex_order == MINICELL_VERTEX_ORDER_RANDOM {
                        "random".into()
                    } else {
                        "sequential".into()
                    }),
                ),
                (
                    "displacement",
                    Value::String(if p.displacement == MINICELL_DISPLACEMENT_UNIFORM_BALL {
                        "uniform-ball".into()
                    } else {
                        "reference".into()
                    }),
                ),
            ]),
        ),
        ("run", table(run)),
    ] {
        t.insert(k.into(), v);
    }
    t
}

/// The parameters of a parsed scene, or the key that [`Params`] cannot hold.
pub fn params_of(s: &Scene) -> Result<Params, Error> {
    let [stage] = s.stages.as_slice() else {
        return Err(refused(
            "[[stage]]",
            &format!("{} stages; the C ABI runs one", s.stages.len()),
        ));
    };
    let key = |k: &str| format!("{}.{k}", minicell_scene::terms::physics_prefix(s, 0));
    if stage.orient != Orient::None {
        return Err(refused(
            "stage[0].orient",
            "a stage-start rotation needs the runner's stages",
        ));
    }
    let nshell = match &s.mesh {
        MeshSource::Dipyramid { nshell } => *nshell as u32,
        MeshSource::Vtu { .. } => {
            return Err(refused(
                "mesh.input",
                "give the host's mesh with minicell_create_with_mesh instead",
            ))
        }
    };
    let (n_proteins, c0) = match s.proteins {
        ProteinSource::Random { count, c0 } => (count as u32, c0),
        ProteinSource::FromInput => return Err(refused("mesh.input", "proteins come from the host's mesh here")),
    };
    if s.placement != Placement::Random {
        return Err(refused("proteins.placement", "proteins are placed at random here"));
    }
    if !s.substrate_shape.is_plane() {
        return Err(refused("substrate.shape", "the substrate is the plane z = z_ad here"));
    }
    let ph = &stage.physics;
    for (set, k) in [
        (ph.force_balance_z, "force_balance_z"),
        (ph.force_noise_sd > 0.0, "force_noise_sd"),
        (ph.area.is_some(), "area_stiffness"),
        (ph.stretching.is_some(), "stretching_modulus"),
        (ph.pressure_difference.is_some(), "pressure_difference"),
        (ph.volume.is_some(), "volume_stiffness"),
        (ph.plates.is_some(), "plate_bottom"),
    ] {
        if set {
            return Err(refused(
                &key(k),
                "a term beyond the paper's model, which MinicellParams has no field for",
            ));
        }
    }
    let [dx, dy] = match ph.shear_direction {
        ShearDirection::Absolute(v) => [v[0], v[1]],
        _ => {
            return Err(refused(
                &key("shear_direction"),
                "a direction relative to the polarity needs the runner's stage start; give [x, y]",
            ))
        }
    };
    let m = &s.moves;
    Ok(Params {
        nshell,
        n_proteins,
        spontaneous_curvature: c0,
        bending_rigidity: ph.bending_rigidity,
        binding_energy: ph.binding_energy,
        active_force: ph.active_force,
        adhesion_strength: ph.adhesion_strength,
        adhesion_cutoff: ph.adhesion_cutoff,
        substrate_height: s.substrate_height.unwrap_or(f64::NAN),
        wall: u32::from(s.wall),
        shear_rate: ph.shear_rate,
        shear_offset: ph.shear_offset,
        shear_direction_x: dx,
        shear_direction_y: dy,
        work_normal: match ph.active_force_normal {
            NormalChoice::PostMove => MINICELL_NORMAL_POST_MOVE,
            NormalChoice::PreMove => MINICELL_NORMAL_PRE_MOVE,
        },
        step_size: m.step_size,
        max_bond_length: m.max_bond_length,
        flips_per_vertex: m.flips_per_vertex,
        protein_exchanges_per_vertex: m.protein_exchanges_per_vertex,
        vertex_order: if m.random_order {
            MINICELL_VERTEX_ORDER_RANDOM
        } else {
            MINICELL_VERTEX_ORDER_SEQUENTIAL
        },
        displacement: if m.uniform_ball {
            MINICELL_DISPLACEMENT_UNIFORM_BALL
        } else {
            MINICELL_DISPLACEMENT_REFERENCE
        },
        seed: s.seed,
        recenter_xy_every: if stage.fix_com_xy { s.frame_sweeps } else { 0 },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = "seed = 3\n[mesh]\nnshell = 5\n";

    #[test]
    fn a_scene_means_what_it_means_to_the_runner() {
        let p = parse(MIN).unwrap();
        // absent strengths are not built, as in the runner
        assert_eq!(
            (p.bending_rigidity, p.active_force, p.adhesion_strength),
            (0.0, 0.0, 0.0)
        );
        assert_eq!((p.nshell, p.seed, p.n_proteins), (5, 3, 0));
        assert_eq!(p.wall, 0, "the runner's default: no substrate term, no wall");
        assert!(p.substrate_height.is_nan());
        let p = parse(&format!(
            "{MIN}[proteins]\ndensity = 0.0345\n[physics]\nkappa = 20.0\nadhesion_strength = 3.0\n\
             shear_rate = 0.01\nshear_direction = [0, -2]\nactive_force_normal = \"pre-move\"\n\
             [moves]\nvertex_order = \"random\"\ndisplacement = \"uniform-ball\"\n[run]\nfix_com_xy = true\nframe_sweeps = 50\n"
        ))
        .unwrap();
        assert_eq!(p.n_proteins, 4); // round(0.0345 · 127)
        assert_eq!(p.bending_rigidity, 20.0);
        assert_eq!(p.wall, 1, "adhesion switches the wall on by default");
        assert_eq!((p.shear_direction_x, p.shear_direction_y), (0.0, -1.0));
        assert_eq!(p.work_normal, MINICELL_NORMAL_PRE_MOVE);
        assert_eq!(p.vertex_order, MINICELL_VERTEX_ORDER_RANDOM);
        assert_eq!(p.displacement, MINICELL_DISPLACEMENT_UNIFORM_BALL);
        assert_eq!(p.recenter_xy_every, 50);
    }

    #[test]
    fn a_scene_laid_over_parameters_changes_only_its_keys() {
        assert!(parse_onto("", Params::default()).unwrap().substrate_height.is_nan());
        let base = Params {
            seed: u64::MAX,
            recenter_xy_every: 7,
            substrate_height: -2.5,
            ..Params::default()
        };
        assert_eq!(parse_onto("", base).unwrap(), base);
        let p = parse_onto("[mesh]\nnshell = 5\n[physics]\nactive_force = 1.5\n", base).unwrap();
        assert_eq!(
            p,
            Params {
                nshell: 5,
                active_force: 1.5,
                ..base
            }
        );
        assert_eq!(parse_onto("seed = 4\n", base).unwrap().seed, 4);
    }

    #[test]
    fn errors_are_the_runners() {
        let msg = |t: &str| parse(t).unwrap_err().message;
        assert_eq!(
            msg(&format!("{MIN}[physics]\nbending_rigidity = -1.0\n")),
            "scene: physics.bending_rigidity = -1 is out of range (allowed: a finite number ≥ 0 (k_BT))"
        );
        assert!(msg("seed = 1\n[mesh]\nnshell = \"four\"\n").starts_with("scene:3:10: key `mesh.nshell` = \"four\":"));
        assert!(msg("[mesh]\nnshell = 4\n").starts_with("scene: seed is missing"));
        assert!(msg("seed = 1\nkappa 3\n").starts_with("scene:2:"));
        let e = parse_onto("[physics]\nactive_force = -2.0\n", Params::default()).unwrap_err();
        assert_eq!(e.status, Status::Scene);
        assert!(
            e.message.contains("physics.active_force = -2 is out of range"),
            "{}",
            e.message
        );
    }

    #[test]
    fn what_params_cannot_hold_is_refused_by_key() {
        for (t, key) in [
            ("[physics]\narea_stiffness = 1.0\n", "physics.area_stiffness"),
            (
                "[physics]\nactive_force = 1.0\nforce_balance_z = true\n",
                "physics.force_balance_z",
            ),
            (
                "[physics]\nactive_force = 1.0\nforce_noise_sd = 0.3\n",
                "physics.force_noise_sd",
            ),
            ("[substrate]\nshape = \"sphere\"\nradius = 3.0\n", "substrate.shape"),
            ("[proteins]\ncount = 5\nplacement = \"patches\"\n", "proteins.placement"),
            (
                "[proteins]\ncount = 5\n[physics]\nactive_force = 1.0\nshear_rate = 0.1\nshear_direction = \"along\"\n",
                "physics.shear_direction",
            ),
            ("[[stage]]\nsweeps = 1\n[[stage]]\nsweeps = 1\n", "[[stage]]"),
        ] {
            let e = parse(&format!("{MIN}{t}")).unwrap_err();
            assert_eq!(e.status, Status::Scene);
            assert!(e.message.starts_with(&format!("scene: {key}: ")), "{t}: {}", e.message);
        }
    }
}
