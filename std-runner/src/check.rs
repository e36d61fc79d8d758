//! `minicell check SCENE`: validate a scene and describe what a run would
//! build, without writing anything.

use std::fmt::Write as _;
use std::path::Path;

use minicell::{EnergyTerm, GeometryLevel, Requirements};

use crate::error::{Error, Result};
use crate::run;
use crate::scene::{self, MeshSource, Orient, ProteinSource, SubstrateShape};

/// Validates `path` completely (scene, mesh, proteins, substrate, every
/// stage's terms, the engine's constraints on the initial state) and returns
/// the report.
pub fn check(path: &Path) -> Result<String> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read the scene file", &e))?;
    if is_grid(&text) {
        return crate::sweep::check_grid(path);
    }
    check_text(path, &text)
}

/// True if `text` is a sweep grid (it has a `base` or `[[axis]]`), not a scene.
pub fn is_grid(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("base") || t.contains_key("axis"))
}

/// [`check`] of scene text; `path` names it and anchors a relative `mesh.input`.
pub fn check_text(path: &Path, text: &str) -> Result<String> {
    let run::Start {
        scene: sc,
        mut engine,
        stage_terms,
        ..
    } = run::start(path, text, false)?;
    let mesh = engine.mesh();
    let n = mesh.n_vertices();
    let (bmin, bmax) = mesh.bond_length_range();
    let mut out = String::new();
    let w = &mut out;
    let _ = writeln!(w, "scene {} is valid", path.display());
    if !sc.description.is_empty() {
        let _ = writeln!(w, "  {}", sc.description);
    }
    let _ = writeln!(w, "seed: {}", sc.seed);
    let _ = match &sc.mesh {
        MeshSource::Dipyramid { nshell } => writeln!(w, "mesh: dipyramid nshell = {nshell}"),
        MeshSource::Vtu { path } => writeln!(w, "mesh: {path}"),
    };
    let _ = writeln!(
        w,
        "  {n} vertices, {} bonds, {} triangles; bond lengths {bmin:.4} .. {bmax:.4}; area {:.3}, volume {:.3}",
        mesh.n_bonds(),
        mesh.n_triangles(),
        mesh.total_area(),
        mesh.volume()
    );
    let _ = match sc.proteins {
        ProteinSource::Random { count, c0 } => writeln!(
            w,
            "proteins: {count} random vertices ({:.3} %), c0 = {c0}",
            100.0 * count as f64 / n as f64
        ),
        ProteinSource::FromInput => writeln!(w, "proteins: {} from the input file", mesh.n_proteins()),
    };
    let z = sc.substrate_height.unwrap_or(0.0);
    let _ = match sc.substrate_shape {
        SubstrateShape::Plane => writeln!(
            w,
            "substrate: z_ad = {z}{}; wall {}",
            if sc.wall { "" } else { " (unused)" },
            if sc.wall { "on (z >= z_ad)" } else { "off" }
        ),
        shape => {
            let what = match shape {
                SubstrateShape::Sphere { radius, center } => {
                    format!("a sphere of radius {radius} below ({}, {})", center[0], center[1])
                }
                SubstrateShape::CylinderX { radius, y } => format!("a cylinder of radius {radius} along x at y = {y}"),
                SubstrateShape::CylinderY { radius, x } => format!("a cylinder of radius {radius} along y at x = {x}"),
                _ => "the plane, adhesive on stripes".to_string(),
            };
            writeln!(
                w,
                "substrate: {what}, its top at z_ad = {z}; a hard surface in every stage"
            )
        }
    };
    let m = &sc.moves;
    let _ = writeln!(
        w,
        "moves: step_size = {}, max_bond_length = {}, flips/vertex = {}, protein exchanges/vertex = {}, order = {}, displacement = {}",
        m.step_size,
        m.max_bond_length,
        m.flips_per_vertex,
        m.protein_exchanges_per_vertex,
        if m.random_order { "random" } else { "sequential" },
        if m.uniform_ball { "uniform-ball" } else { "reference" }
    );
    if m.checkerboard {
        let em = m.engine_moves();
        let c = minicell::Constraints {
            max_bond: m.max_bond_length,
            ..minicell::Constraints::default()
        };
        let _ = writeln!(
            w,
            "schedule: checkerboard, cubes of side {} on {} (the trajectory is the same for any thread count)",
            em.effective_cell_width(&c),
            match sc.threads.unwrap_or(1) {
                0 => "one thread per core".to_string(),
                1 => "1 thread".to_string(),
                t => format!("{t} threads"),
            }
        );
    }
    let isa = crate::run::selected_isa().unwrap_or_else(|_| minicell::Isa::best());
    let _ = writeln!(
        w,
        "trial code: {isa} ({}; the results are the same bits on any)",
        match std::env::var(crate::run::ISA_VAR) {
            Ok(v) if v != "auto" => format!("{} = {v}", crate::run::ISA_VAR),
            _ => format!("the widest this CPU has; {} pins one", crate::run::ISA_VAR),
        }
    );
    let _ = writeln!(
        w,
        "output: a frame every {} sweeps ({} τ), a snapshot every {} frame(s); {} sweeps in all ({} τ)",
        sc.frame_sweeps,
        sc.frame_sweeps as f64 / scene::SWEEPS_PER_TAU as f64,
        sc.snapshot_every,
        sc.total_sweeps(),
        sc.total_sweeps() as f64 / scene::SWEEPS_PER_TAU as f64
    );
    for (k, (s, t)) in sc.stages.iter().zip(stage_terms).enumerate() {
        let _ = writeln!(
            w,
            "stage {k} \"{}\": {} sweeps, CoM x-y {}{}",
            s.name,
            s.sweeps,
            if s.fix_com_xy {
                "fixed (re-centred every frame)"
            } else {
                "free"
            },
            match s.orient {
                Orient::None => "",
                Orient::Polarity => ", rotate polarity to +x at start",
                Orient::BodyAxis => ", rotate body axis to x at start",
            }
        );
        let note = (s.physics.shear_on() && s.physics.shear_direction.is_relative())
            .then(|| format!("{} (resolved when the stage starts)", s.physics.shear_direction));
        w.push_str(&crate::terms::describe(&t, note.as_deref()));
        let req = t.requirements();
        engine.with_terms_mut(|x| *x = t);
        let _ = writeln!(w, "  {}", describe_requirements(&req));
        let engine_req = engine.requirements();
        if engine_req != req {
            let _ = writeln!(w, "  the engine computes more: {}", describe_requirements(&engine_req));
        }
    }
    Ok(out)
}

/// What a trial move recomputes for the terms, in words.
pub fn describe_requirements(r: &Requirements) -> String {
    let vertex = match r.vertex_move {
        GeometryLevel::None => "nothing (positions and topology suffice)",
        GeometryLevel::MovedVertex => "the moved vertex's curvature, normal and area",
        GeometryLevel::Patch => "curvature, normal and area of the moved vertex and its neighbours",
    };
    let flip = match r.flip {
        GeometryLevel::None => "nothing (positions and topology suffice)",
        GeometryLevel::MovedVertex | GeometryLevel::Patch => {
            "curvature, normal and area of the four vertices of the flipped pair of triangles"
        }
    };
    let noise = if r.noise {
        "; one extra random draw per vertex trial (force noise)"
    } else {
        ""
    };
    format!("recomputed per trial: vertex moves: {vertex}; bond flips: {flip}{noise}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requirements_are_said_in_words() {
        let s = describe_requirements(&Requirements {
            vertex_move: GeometryLevel::Patch,
            flip: GeometryLevel::None,
            noise: false,
            global: false,
        });
        assert!(!s.contains("Patch") && !s.contains('{'), "{s}");
        assert!(s.contains("moved vertex and its neighbours"), "{s}");
        assert!(s.contains("bond flips: nothing"), "{s}");
        let m = describe_requirements(&Requirements {
            vertex_move: GeometryLevel::MovedVertex,
            flip: GeometryLevel::Patch,
            noise: true,
            global: false,
        });
        assert!(m.contains("one extra random draw"), "{m}");
        assert!(
            m.contains("the moved vertex's curvature") && m.contains("four vertices"),
            "{m}"
        );
    }
}
