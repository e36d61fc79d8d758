//! `minicell analyze DIR`: recompute the observables from the saved
//! snapshots (the same code as the run loop, [`crate::observables`]) and
//! compare them with `observables.csv`.
//!
//! The physics of each snapshot's stage comes from the run's checkpoint
//! (which carries the resolved scene); the stage index and the flow
//! direction are read from the snapshot's field data. Move acceptance and
//! the energy drift are properties of the dynamics, not of a state, and are
//! left empty in `analysis.csv`. Velocities are between consecutive
//! *snapshots*.

use std::path::{Path, PathBuf};

use crate::checkpoint;
use crate::error::{Error, Result};
use crate::observables::{self, FrameContext, Observables};
use crate::terms;
use crate::vtu;

/// What `analyze` found.
#[derive(Clone, Debug)]
pub struct AnalysisReport {
    /// Snapshots analysed.
    pub snapshots: usize,
    /// Largest relative difference of the state functions (energies, area,
    /// volume, CoM, adhered count, clusters) against `observables.csv` for
    /// the same frames.
    pub max_rel_difference: f64,
    /// Frames matched against `observables.csv`.
    pub matched: usize,
    /// The written file.
    pub output: PathBuf,
}

/// Recomputes the observables of every snapshot in `dir/series.pvd`.
pub fn analyze(dir: &Path) -> Result<AnalysisReport> {
    let st = checkpoint::read(&dir.join("checkpoint"))?;
    let scene = &st.scene;
    let entries = vtu::read_pvd(&dir.join("series.pvd"))?;
    if entries.is_empty() {
        return Err(Error::input(format!(
            "{}: no snapshots listed",
            dir.join("series.pvd").display()
        )));
    }
    let out_path = dir.join("analysis.csv");
    let mut w =
        csv::Writer::from_path(&out_path).map_err(|e| Error::runtime(format!("{}: {e}", out_path.display())))?;
    let cl_path = dir.join("analysis_clusters.csv");
    let mut wc = csv::Writer::from_path(&cl_path).map_err(|e| Error::runtime(format!("{}: {e}", cl_path.display())))?;
    let z_ad = if scene.wall || scene.uses_substrate() {
        scene.substrate_height
    } else {
        None
    };
    let mut prev: Option<([f64; 3], u64)> = None;
    let mut rows = Vec::new();
    for (k, e) in entries.iter().enumerate() {
        let p = dir.join(&e.file);
        let d = vtu::read(&p)?;
        let mesh = vtu::to_mesh(&p, &d)?;
        let stage = d.stage.unwrap_or(0).min(scene.stages.len() - 1);
        let physics = &scene.stages[stage].physics;
        let flow = if physics.shear_on() {
            d.flow.or(Some([1.0, 0.0, 0.0]))
        } else {
            None
        };
        let t = terms::build(scene, stage, flow)?;
        let sweep = d
            .sweep
            .unwrap_or((e.time * crate::scene::SWEEPS_PER_TAU as f64).round() as u64);
        let cx = FrameContext {
            frame: d.frame.unwrap_or(k as u64),
            stage,
            sweep,
            z_ad,
            adhesion_cutoff: physics.adhesion_cutoff,
            flow,
            previous: prev,
            com_before_recentre: None,
            stats: None,
            energy_drift: None,
            work_sum: None,
        };
        let (obs, _, cl_rows) = observables::measure(&mesh, &t, &cx);
        let c = mesh.center_of_mass();
        prev = Some(([c.x, c.y, c.z], sweep));
        w.serialize(&obs)
            .map_err(|e| Error::runtime(format!("{}: {e}", out_path.display())))?;
        for r in &cl_rows {
            wc.serialize(r)
                .map_err(|e| Error::runtime(format!("{}: {e}", cl_path.display())))?;
        }
        rows.push(obs);
    }
    w.flush().map_err(|e| Error::io(&out_path, "write", &e))?;
    wc.flush().map_err(|e| Error::io(&cl_path, "write", &e))?;
    let (max_rel, matched) = compare(&dir.join("observables.csv"), &rows)?;
    Ok(AnalysisReport {
        snapshots: rows.len(),
        max_rel_difference: max_rel,
        matched,
        output: out_path,
    })
}

/// Reads `observables.csv`.
pub fn read_observables(path: &Path) -> Result<Vec<Observables>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| Error::runtime(format!("{}: {e}", path.display())))?;
    r.deserialize()
        .map(|x| x.map_err(|e| Error::input(format!("{}: {e}", path.display()))))
        .collect()
}

fn compare(path: &Path, rows: &[Observables]) -> Result<(f64, usize)> {
    if !path.exists() {
        return Ok((0.0, 0));
    }
    let run = read_observables(path)?;
    let mut worst: f64 = 0.0;
    let mut matched = 0;
    let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs()).max(1.0);
    for a in rows {
        let Some(b) = run.iter().find(|b| b.frame == a.frame) else {
            continue;
        };
        matched += 1;
        for (x, y) in [
            (a.w_b, b.w_b),
            (a.w_d, b.w_d),
            (a.w_ad, b.w_ad),
            (a.area, b.area),
            (a.volume, b.volume),
            (a.com_x, b.com_x),
            (a.com_y, b.com_y),
            (a.com_z, b.com_z),
            (a.fact_x, b.fact_x),
            (a.fact_y, b.fact_y),
            (a.n_adhered.unwrap_or(0) as f64, b.n_adhered.unwrap_or(0) as f64),
            (a.n_clusters as f64, b.n_clusters as f64),
            (a.largest_cluster as f64, b.largest_cluster as f64),
        ] {
            worst = worst.max(rel(x, y));
        }
    }
    Ok((worst, matched))
}
