//! VTK XML UnstructuredGrid (`.vtu`) snapshots and the `.pvd` series index.
//!
//! **Writing** is done by hand with `std::fmt`: the format is a few nested
//! XML elements around whitespace-separated ASCII numbers, and writing it
//! directly keeps full control over precision (every `f64` is printed in
//! Rust's shortest round-trip form, so a snapshot read back gives the
//! positions bit for bit) and avoids a dependency for ~100 lines.
//!
//! **Reading** uses `quick-xml`, a streaming pull parser: files written by
//! the paper's C code (trisurf) carry free-text `<tape>` and restart
//! elements before the grid, and a real XML tokenizer handles those (and
//! comments, CDATA, attribute quoting, entity escapes) where a hand-rolled
//! scanner would be fragile. Only ASCII data arrays are supported (both
//! minicell and trisurf write ASCII); binary/appended arrays are refused with
//! a clear message.

use std::fmt::Write as _;
use std::path::Path;

use minicell::{Mesh, Vec3};
use quick_xml::events::Event;
use quick_xml::Reader;

use crate::error::{Error, Result};

/// Point data written with every snapshot, besides positions and triangles.
pub struct SnapshotData<'a> {
    /// Global sweep count.
    pub sweep: u64,
    /// Stage index.
    pub stage: usize,
    /// Frame index.
    pub frame: u64,
    /// Cluster id per vertex (−1 bare).
    pub cluster_id: &'a [i32],
    /// Adhered flag per vertex (all false without substrate).
    pub adhered: &'a [bool],
    /// Active force per vertex.
    pub active_force: &'a [Vec3],
    /// Shear force per vertex.
    pub shear_force: &'a [Vec3],
    /// Bending energy κ e_i per vertex.
    pub bending_energy: &'a [f64],
    /// Signed x–y angle to the polarity, θ_i (0 without active force).
    pub theta: &'a [f64],
    /// Flow direction of the stage (if shear is on).
    pub flow: Option<[f64; 3]>,
    /// The run's seed (written into the file's header comment).
    pub seed: u64,
}

fn array_header(s: &mut String, ty: &str, name: &str, comps: usize) {
    let _ = if comps > 1 {
        write!(
            s,
            "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">\n          "
        )
    } else {
        write!(
            s,
            "        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">\n          "
        )
    };
}

fn array_footer(s: &mut String) {
    s.push_str("\n        </DataArray>\n");
}

fn scalars<T: std::fmt::Display>(s: &mut String, ty: &str, name: &str, v: impl Iterator<Item = T>) {
    array_header(s, ty, name, 1);
    for (k, x) in v.enumerate() {
        if k > 0 {
            s.push(if k % 12 == 0 { '\n' } else { ' ' });
        }
        let _ = write!(s, "{x}");
    }
    array_footer(s);
}

fn vectors(s: &mut String, name: &str, v: impl Iterator<Item = Vec3>) {
    array_header(s, "Float64", name, 3);
    for (k, p) in v.enumerate() {
        if k > 0 {
            s.push(if k % 4 == 0 { '\n' } else { ' ' });
        }
        let _ = write!(s, "{} {} {}", p.x, p.y, p.z);
    }
    array_footer(s);
}

/// Renders a snapshot as VTU text.
pub fn snapshot_xml(mesh: &Mesh, d: &SnapshotData<'_>) -> String {
    let n = mesh.n_vertices();
    let nt = mesh.n_triangles();
    let mut s = String::with_capacity(400 * n);
    s.push_str("<?xml version=\"1.0\"?>\n");
    let _ = writeln!(
        s,
        "<!-- written by minicell {} (git {}), seed {} -->",
        env!("CARGO_PKG_VERSION"),
        crate::GIT_HASH,
        d.seed
    );
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n    <FieldData>\n");
    let _ = writeln!(
        s,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        d.sweep as f64 / crate::scene::SWEEPS_PER_TAU as f64
    );
    let _ = writeln!(
        s,
        "      <DataArray type=\"UInt64\" Name=\"sweep\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        d.sweep
    );
    let _ = writeln!(
        s,
        "      <DataArray type=\"Int64\" Name=\"stage\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        d.stage
    );
    let _ = writeln!(
        s,
        "      <DataArray type=\"Int64\" Name=\"frame\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        d.frame
    );
    if let Some(f) = d.flow {
        let _ = writeln!(
            s,
            "      <DataArray type=\"Float64\" Name=\"flow_direction\" NumberOfComponents=\"3\" NumberOfTuples=\"1\" format=\"ascii\">{} {} {}</DataArray>",
            f[0], f[1], f[2]
        );
    }
    s.push_str("    </FieldData>\n");
    let _ = writeln!(s, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{nt}\">");
    s.push_str("      <PointData Scalars=\"spontaneous_curvature\" Normals=\"normal\">\n");
    scalars(&mut s, "UInt8", "protein", (0..n).map(|i| mesh.is_protein(i) as u8));
    scalars(
        &mut s,
        "Float64",
        "spontaneous_curvature",
        (0..n).map(|i| mesh.spontaneous_curvature(i)),
    );
    scalars(
        &mut s,
        "Float64",
        "curvature_C",
        (0..n).map(|i| mesh.vertex_geometry(i).curvature),
    );
    scalars(
        &mut s,
        "Float64",
        "mean_curvature_H",
        (0..n).map(|i| mesh.vertex_geometry(i).curvature / 2.0),
    );
    scalars(
        &mut s,
        "Float64",
        "vertex_area",
        (0..n).map(|i| mesh.vertex_geometry(i).area),
    );
    vectors(&mut s, "normal", (0..n).map(|i| mesh.vertex_geometry(i).normal));
    scalars(&mut s, "UInt8", "adhered", d.adhered.iter().map(|&a| a as u8));
    scalars(&mut s, "Int32", "cluster_id", d.cluster_id.iter());
    scalars(&mut s, "Float64", "bending_energy", d.bending_energy.iter());
    scalars(&mut s, "Float64", "theta_polarity", d.theta.iter());
    vectors(&mut s, "active_force", d.active_force.iter().copied());
    vectors(&mut s, "shear_force", d.shear_force.iter().copied());
    scalars(&mut s, "Int64", "vertex_index", 0..n);
    scalars(&mut s, "Int32", "degree", (0..n).map(|i| mesh.degree(i)));
    s.push_str("      </PointData>\n      <Points>\n");
    vectors(&mut s, "Points", mesh.positions().iter().copied());
    s.push_str("      </Points>\n      <Cells>\n");
    array_header(&mut s, "Int64", "connectivity", 1);
    for (k, t) in mesh.triangles().iter().enumerate() {
        if k > 0 {
            s.push(if k % 8 == 0 { '\n' } else { ' ' });
        }
        let _ = write!(s, "{} {} {}", t[0], t[1], t[2]);
    }
    array_footer(&mut s);
    scalars(&mut s, "Int64", "offsets", (1..=nt).map(|k| 3 * k));
    scalars(&mut s, "UInt8", "types", (0..nt).map(|_| 5));
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// Where and when a snapshot is taken, for [`snapshot_of`].
#[derive(Clone, Copy, Debug)]
pub struct SnapshotContext {
    /// Global sweep count.
    pub sweep: u64,
    /// Stage index.
    pub stage: usize,
    /// Frame index.
    pub frame: u64,
    /// Substrate height for the `adhered` flags (`None`: no substrate, none adhered).
    pub z_ad: Option<f64>,
    /// The stage's adhesion cut-off `δz`.
    pub adhesion_cutoff: f64,
    /// Absolute flow direction of the stage, if shear is on.
    pub flow: Option<[f64; 3]>,
    /// The run's seed.
    pub seed: u64,
}

/// Renders the snapshot of `mesh` under the stage's `terms`: the per-vertex
/// fields (clusters, adhered flags, active and shear forces, bending
/// energy, polarity angle) computed as the run loop computes them for its
/// frames, so that a snapshot written on request equals the run's own.
pub fn snapshot_of(mesh: &Mesh, terms: &crate::terms::Terms, cx: &SnapshotContext) -> String {
    let n = mesh.n_vertices();
    let cl = crate::observables::clusters(mesh);
    let adhered: Vec<bool> = match cx.z_ad {
        Some(z) => mesh
            .positions()
            .iter()
            .map(|p| (0.0..cx.adhesion_cutoff).contains(&(p.z - z)))
            .collect(),
        None => vec![false; n],
    };
    let fa: Vec<Vec3> = (0..n)
        .map(|i| terms.2.as_ref().map_or(Vec3::zeros(), |a| a.force_on(mesh, i)))
        .collect();
    let fs: Vec<Vec3> = (0..n)
        .map(|i| terms.4.as_ref().map_or(Vec3::zeros(), |s| s.force_on(mesh, i)))
        .collect();
    let eb: Vec<f64> = (0..n)
        .map(|i| terms.0.as_ref().map_or(0.0, |b| b.energy_of(mesh, i)))
        .collect();
    let fact = terms.2.as_ref().map_or(Vec3::zeros(), |a| a.total_force(mesh));
    let th = crate::observables::polarity_angles(mesh, &fact);
    snapshot_xml(
        mesh,
        &SnapshotData {
            sweep: cx.sweep,
            stage: cx.stage,
            frame: cx.frame,
            cluster_id: &cl.id,
            adhered: &adhered,
            active_force: &fa,
            shear_force: &fs,
            bending_energy: &eb,
            theta: &th,
            flow: cx.flow,
            seed: cx.seed,
        },
    )
}

/// One `.pvd` entry.
#[derive(Clone, Debug)]
pub struct PvdEntry {
    /// Time value (τ).
    pub time: f64,
    /// File name relative to the `.pvd`.
    pub file: String,
}

/// Renders a ParaView collection file.
pub fn pvd_xml(entries: &[PvdEntry]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            e.time, e.file
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// Parses the `file` attributes of a `.pvd` collection, in order.
pub fn read_pvd(path: &Path) -> Result<Vec<PvdEntry>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", &e))?;
    let mut reader = Reader::from_str(&text);
    let mut out = Vec::new();
    loop {
        match reader.read_event() {
            Ok(Event::Empty(e)) | Ok(Event::Start(e)) if e.name().as_ref() == b"DataSet" => {
                let mut file = None;
                let mut time = 0.0;
                for a in e.attributes().flatten() {
                    let v = a.unescape_value().map(|v| v.into_owned()).unwrap_or_default();
                    match a.key.as_ref() {
                        b"file" => file = Some(v),
                        b"timestep" => time = v.parse().unwrap_or(0.0),
                        _ => {}
                    }
                }
                if let Some(file) = file {
                    out.push(PvdEntry { time, file });
                }
            }
            Ok(Event::Eof) => break,
            Err(e) => return Err(Error::input(format!("{}: malformed PVD: {e}", path.display()))),
            _ => {}
        }
    }
    Ok(out)
}

/// What a VTU file holds, as far as minicell needs it.
#[derive(Clone, Debug, Default)]
pub struct VtuData {
    /// Positions.
    pub points: Vec<Vec3>,
    /// Triangles (VTK cell type 5); lines (type 3) are skipped.
    pub triangles: Vec<[u32; 3]>,
    /// `spontaneous_curvature` per point, if present.
    pub spontaneous_curvature: Option<Vec<f64>>,
    /// Field data `sweep`, if present (minicell snapshots).
    pub sweep: Option<u64>,
    /// Field data `stage`, if present.
    pub stage: Option<usize>,
    /// Field data `frame`, if present.
    pub frame: Option<u64>,
    /// Field data `flow_direction`, if present.
    pub flow: Option<[f64; 3]>,
}

#[derive(Default)]
struct ArrayAttrs {
    name: String,
    comps: usize,
    format: String,
}

/// Reads a VTU file (ASCII data arrays; minicell's own snapshots and the
/// trisurf dumps).
pub fn read(path: &Path) -> Result<VtuData> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "read the VTU file", &e))?;
    let text = String::from_utf8_lossy(&bytes);
    parse(path, &text)
}

/// Parses VTU text; `path` names it in messages.
pub fn parse(path: &Path, text: &str) -> Result<VtuData> {
    let bad = |msg: String| Error::input(format!("{}: {msg}", path.display()));
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<String> = Vec::new();
    let mut cur: Option<ArrayAttrs> = None;
    let mut buf = String::new();
    let mut out = VtuData::default();
    let mut n_points: Option<usize> = None;
    let mut seen_vtk = false;
    let mut seen_grid = false;
    let mut conn: Option<Vec<i64>> = None;
    let mut offs: Option<Vec<i64>> = None;
    let mut types: Option<Vec<i64>> = None;
    let mut points: Option<Vec<f64>> = None;
    let numbers_f = |s: &str, what: &str| -> Result<Vec<f64>> {
        s.split_ascii_whitespace()
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|_| bad(format!("array `{what}`: `{t}` is not a number")))
            })
            .collect()
    };
    let numbers_i = |s: &str, what: &str| -> Result<Vec<i64>> {
        s.split_ascii_whitespace()
            .map(|t| {
                t.parse::<i64>()
                    .map_err(|_| bad(format!("array `{what}`: `{t}` is not an integer")))
            })
            .collect()
    };
    loop {
        let ev = reader
            .read_event()
            .map_err(|e| bad(format!("malformed XML at byte {}: {e}", reader.buffer_position())))?;
        match ev {
            Event::Start(e) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                match name.as_str() {
                    "VTKFile" => {
                        seen_vtk = true;
                        for a in e.attributes().flatten() {
                            if a.key.as_ref() == b"type" {
                                let v = String::from_utf8_lossy(&a.value).into_owned();
                                if v != "UnstructuredGrid" {
                                    return Err(bad(format!(
                                        "VTKFile type \"{v}\" is not supported (allowed: UnstructuredGrid)"
                                    )));
                                }
                            }
                        }
                    }
                    "UnstructuredGrid" => seen_grid = true,
                    "Piece" => {
                        for a in e.attributes().flatten() {
                            if a.key.as_ref() == b"NumberOfPoints" {
                                let v = String::from_utf8_lossy(&a.value).into_owned();
                                n_points = Some(
                                    v.trim()
                                        .parse()
                                        .map_err(|_| bad(format!("NumberOfPoints = \"{v}\" is not a count")))?,
                                );
                            }
                        }
                    }
                    "DataArray" => {
                        let mut at = ArrayAttrs {
                            comps: 1,
                            format: "ascii".into(),
                            ..Default::default()
                        };
                        for a in e.attributes().flatten() {
                            let v = String::from_utf8_lossy(&a.value).into_owned();
                            match a.key.as_ref() {
                                b"Name" => at.name = v,
                                b"NumberOfComponents" => at.comps = v.trim().parse().unwrap_or(1),
                                b"format" => at.format = v,
                                _ => {}
                            }
                        }
                        buf.clear();
                        cur = Some(at);
                    }
                    _ => {}
                }
                stack.push(name);
            }
            Event::Text(t) if cur.is_some() => {
                let s = t.decode().map_err(|e| bad(format!("bad text in a data array: {e}")))?;
                buf.push_str(&s);
            }
            Event::CData(t) if cur.is_some() => {
                buf.push_str(&String::from_utf8_lossy(&t));
            }
            Event::End(_) => {
                let name = stack.pop().unwrap_or_default();
                if name == "DataArray" {
                    if let Some(at) = cur.take() {
                        let parent = stack.last().map(String::as_str).unwrap_or("");
                        let inside_grid = stack.iter().any(|s| s == "UnstructuredGrid");
                        if !inside_grid {
                            continue;
                        }
                        if at.format != "ascii" {
                            return Err(bad(format!(
                                "data array `{}` has format=\"{}\"; only ASCII VTU files are supported (allowed: format=\"ascii\")",
                                at.name, at.format
                            )));
                        }
                        match (parent, at.name.as_str()) {
                            ("Points", _) => {
                                if at.comps != 3 {
                                    return Err(bad(format!("Points has {} components (allowed: 3)", at.comps)));
                                }
                                points = Some(numbers_f(&buf, "Points")?);
                            }
                            ("Cells", "connectivity") => conn = Some(numbers_i(&buf, "connectivity")?),
                            ("Cells", "offsets") => offs = Some(numbers_i(&buf, "offsets")?),
                            ("Cells", "types") => types = Some(numbers_i(&buf, "types")?),
                            ("PointData", "spontaneous_curvature") => {
                                out.spontaneous_curvature = Some(numbers_f(&buf, "spontaneous_curvature")?)
                            }
                            ("FieldData", "sweep") => out.sweep = buf.trim().parse().ok(),
                            ("FieldData", "stage") => out.stage = buf.trim().parse().ok(),
                            ("FieldData", "frame") => out.frame = buf.trim().parse().ok(),
                            ("FieldData", "flow_direction") => {
                                let v = numbers_f(&buf, "flow_direction")?;
                                if v.len() == 3 {
                                    out.flow = Some([v[0], v[1], v[2]]);
                                }
                            }
                            _ => {}
                        }
                    }
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !seen_vtk || !seen_grid {
        return Err(bad(
            "not a VTK UnstructuredGrid file (no <VTKFile type=\"UnstructuredGrid\"> with <UnstructuredGrid>)".into(),
        ));
    }
    let n = n_points.ok_or_else(|| bad("no <Piece NumberOfPoints=...>".into()))?;
    let pts = points.ok_or_else(|| bad("no <Points> data array".into()))?;
    if pts.len() != 3 * n {
        return Err(bad(format!(
            "Points holds {} numbers, expected 3 × NumberOfPoints = {}",
            pts.len(),
            3 * n
        )));
    }
    out.points = pts.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    let (Some(conn), Some(offs), Some(types)) = (conn, offs, types) else {
        return Err(bad(
            "the <Cells> element needs connectivity, offsets and types arrays".into()
        ));
    };
    if offs.len() != types.len() {
        return Err(bad(format!("{} offsets but {} cell types", offs.len(), types.len())));
    }
    let mut start = 0i64;
    for (k, (&end, &ty)) in offs.iter().zip(&types).enumerate() {
        if end < start || end as usize > conn.len() {
            return Err(bad(format!(
                "cell {k}: offset {end} is out of range (allowed: {start} ..= {})",
                conn.len()
            )));
        }
        let cell = &conn[start as usize..end as usize];
        match ty {
            3 => {}
            5 => {
                if cell.len() != 3 {
                    return Err(bad(format!("cell {k}: a triangle with {} corners", cell.len())));
                }
                let mut t = [0u32; 3];
                for (q, &v) in cell.iter().enumerate() {
                    if v < 0 || v as usize >= n {
                        return Err(bad(format!(
                            "cell {k}: point index {v} is out of range (allowed: 0 ..= {})",
                            n.saturating_sub(1)
                        )));
                    }
                    t[q] = v as u32;
                }
                out.triangles.push(t);
            }
            other => {
                return Err(bad(format!(
                "not a triangulated surface: cell {k} has VTK type {other} (allowed: 5 = triangle, 3 = line, ignored)"
            )))
            }
        }
        start = end;
    }
    if let Some(c) = &out.spontaneous_curvature {
        if c.len() != n {
            return Err(bad(format!(
                "spontaneous_curvature has {} values for {n} points",
                c.len()
            )));
        }
    }
    Ok(out)
}

/// Builds a closed mesh from VTU data (protein ⇔ c ≠ 0); the error says why
/// the file is not a closed triangulated surface.
pub fn to_mesh(path: &Path, d: &VtuData) -> Result<Mesh> {
    if d.triangles.is_empty() {
        return Err(Error::input(format!(
            "{}: not a closed triangulated surface: the file has no triangles (VTK cell type 5)",
            path.display()
        )));
    }
    let mut mesh = Mesh::from_triangles(&d.points, &d.triangles)
        .map_err(|e| Error::input(format!("{}: not a closed triangulated surface: {e}", path.display())))?;
    if let Some(c) = &d.spontaneous_curvature {
        for (i, &ci) in c.iter().enumerate() {
            if !ci.is_finite() {
                return Err(Error::input(format!(
                    "{}: spontaneous_curvature of point {i} = {ci} (allowed: a finite number)",
                    path.display()
                )));
            }
            if ci != 0.0 {
                mesh.set_protein(i, Some(ci));
            }
        }
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use minicell::builder;

    fn write_mesh(mesh: &Mesh) -> String {
        let n = mesh.n_vertices();
        let z = vec![Vec3::zeros(); n];
        let d = SnapshotData {
            sweep: 4000,
            stage: 1,
            frame: 2,
            cluster_id: &vec![-1; n],
            adhered: &vec![false; n],
            active_force: &z,
            shear_force: &z,
            bending_energy: &vec![0.0; n],
            theta: &vec![0.0; n],
            flow: Some([0.0, 1.0, 0.0]),
            seed: 7,
        };
        snapshot_xml(mesh, &d)
    }

    #[test]
    fn snapshot_round_trips_positions_bit_for_bit() {
        let mut mesh = builder::dipyramid(5).unwrap();
        mesh.set_protein(3, Some(1.0));
        mesh.set_protein(7, Some(0.5));
        mesh.rotate_about_z(0.3, 0.1, 0.2); // make the coordinates non-trivial
        let xml = write_mesh(&mesh);
        let d = parse(Path::new("x.vtu"), &xml).unwrap();
        assert_eq!(d.sweep, Some(4000));
        assert_eq!(d.stage, Some(1));
        assert_eq!(d.frame, Some(2));
        assert_eq!(d.flow, Some([0.0, 1.0, 0.0]));
        assert_eq!(d.points.len(), mesh.n_vertices());
        for (a, b) in d.points.iter().zip(mesh.positions()) {
            assert_eq!(a.x.to_bits(), b.x.to_bits());
            assert_eq!(a.z.to_bits(), b.z.to_bits());
        }
        let back = to_mesh(Path::new("x.vtu"), &d).unwrap();
        assert_eq!(back.n_proteins(), 2);
        assert_eq!(back.spontaneous_curvature(7), 0.5);
        assert!((back.volume() - mesh.volume()).abs() < 1e-9);
        assert!((back.total_area() - mesh.total_area()).abs() < 1e-9);
    }

    #[test]
    fn reads_the_trisurf_dump() {
        let p = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/data/trisurf-initial-nshell17-50proteins.vtu"
        ));
        if !p.exists() {
            eprintln!("skipping: {} not present", p.display());
            return;
        }
        let d = read(p).unwrap();
        assert_eq!(d.points.len(), 1447);
        assert_eq!(d.triangles.len(), 2890);
        let mesh = to_mesh(p, &d).unwrap();
        assert_eq!(mesh.n_proteins(), 50);
        assert!(mesh.volume() > 0.0, "oriented outward");
        assert!((mesh.volume() - 5_119.315_484_177_766).abs() < 1e-6);
        assert!((mesh.total_area() - 1_802.025_660_194_691_7).abs() < 1e-6);
        assert_eq!(crate::observables::protein_bonds(&mesh), 6);
    }

    #[test]
    fn rejects_open_surfaces_foreign_cells_and_binary_data() {
        let mesh = builder::dipyramid(3).unwrap();
        let xml = write_mesh(&mesh);
        // drop the first triangle: an open surface
        let mut d = parse(Path::new("x.vtu"), &xml).unwrap();
        d.triangles.remove(0);
        let e = to_mesh(Path::new("open.vtu"), &d).unwrap_err();
        assert!(
            e.message.contains("open.vtu: not a closed triangulated surface"),
            "{}",
            e.message
        );
        let quad = xml.replacen(
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n          5",
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n          9",
            1,
        );
        let e = parse(Path::new("q.vtu"), &quad).unwrap_err();
        assert!(e.message.contains("VTK type 9"), "{}", e.message);
        let bin = xml.replacen(
            "Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\"",
            "Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\"",
            1,
        );
        let e = parse(Path::new("b.vtu"), &bin).unwrap_err();
        assert!(e.message.contains("format=\"binary\""), "{}", e.message);
        let e = parse(Path::new("t.vtu"), &xml[..xml.len() / 2]).unwrap_err();
        assert!(e.message.starts_with("t.vtu: "), "{}", e.message);
        let e = parse(Path::new("n.vtu"), "hello").unwrap_err();
        assert!(e.message.contains("not a VTK UnstructuredGrid"), "{}", e.message);
    }

    #[test]
    fn pvd_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.pvd");
        let e = vec![
            PvdEntry {
                time: 0.0,
                file: "snapshots/a.vtu".into(),
            },
            PvdEntry {
                time: 0.5,
                file: "snapshots/b.vtu".into(),
            },
        ];
        std::fs::write(&p, pvd_xml(&e)).unwrap();
        let back = read_pvd(&p).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[1].file, "snapshots/b.vtu");
        assert_eq!(back[1].time, 0.5);
    }
}
