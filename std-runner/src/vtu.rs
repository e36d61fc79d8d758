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
    /// Signed x–y angle to the polarity, θ_i, in radians (written in degrees; 0 without active force).
    pub theta: &'a [f64],
    /// Flow direction of the stage if shear is on (written as (0, 0, 0) when off).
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
    // Written in every snapshot, (0, 0, 0) in stages without shear, so that a
    // series loaded in ParaView has the same field arrays in every frame.
    let f = d.flow.unwrap_or([0.0; 3]);
    let _ = writeln!(
        s,
        "      <DataArray type=\"Float64\" Name=\"flow_direction\" NumberOfComponents=\"3\" NumberOfTuples=\"1\" format=\"ascii\">{} {} {}</DataArray>",
        f[0], f[1], f[2]
    );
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
    // degrees, like every angle minicell writes
    scalars(
        &mut s,
        "Float64",
        "theta_polarity",
        d.theta.iter().map(|t| t.to_degrees()),
    );
    vectors(&mut s, "active_force", d.active_force.iter().copied());
    vectors(&mut s, "shear_force", d.shear_force.iter().copied());
    // the vertex's original id, stable through spatial renumbering
    scalars(&mut s, "Int64", "vertex_index", mesh.vertex_ids().iter());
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
/// fields (adhered flags, active and shear forces, bending energy, polarity
/// angle) beside the cluster labels `cluster_id` (from
/// [`crate::observables::clusters`]). The run loop writes its frames with
/// it, so a snapshot written on request equals the run's own.
pub fn snapshot_of(mesh: &Mesh, terms: &crate::terms::Terms, cx: &SnapshotContext, cluster_id: &[i32]) -> String {
    let n = mesh.n_vertices();
    let adhered: Vec<bool> = terms
        .adhered(mesh, cx.z_ad, cx.adhesion_cutoff)
        .unwrap_or_else(|| vec![false; n]);
    let active = terms.protein_force();
    let fa: Vec<Vec3> = (0..n)
        .map(|i| active.as_ref().map_or(Vec3::zeros(), |a| a.force_on(mesh, i)))
        .collect();
    let fs: Vec<Vec3> = (0..n)
        .map(|i| terms.shear.as_ref().map_or(Vec3::zeros(), |s| s.force_on(mesh, i)))
        .collect();
    let eb: Vec<f64> = (0..n)
        .map(|i| terms.bending.as_ref().map_or(0.0, |b| b.energy_of(mesh, i)))
        .collect();
    let fact = active.as_ref().map_or(Vec3::zeros(), |a| a.total_force(mesh));
    let th = crate::observables::polarity_angles(mesh, &fact);
    snapshot_xml(
        mesh,
        &SnapshotData {
            sweep: cx.sweep,
            stage: cx.stage,
            frame: cx.frame,
            cluster_id,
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
    /// Field data `flow_direction`, if present and not (0, 0, 0) (no shear).
    pub flow: Option<[f64; 3]>,
}

#[derive(Default)]
struct ArrayAttrs {
    name: String,
    comps: usize,
    format: String,
    ty: String,
    offset: Option<usize>,
}

/// A data array as found in the XML, decoded only once the whole file
/// (and its appended block) has been read.
struct RawArray {
    attrs: ArrayAttrs,
    parent: String,
    text: String,
}

/// The file-level attributes that binary arrays need.
struct Encoding {
    little_endian: bool,
    header_u64: bool,
    zlib: bool,
}

/// The `<AppendedData>` block: its encoding and the bytes after the `_` mark.
struct Appended<'a> {
    base64: bool,
    data: &'a [u8],
}

/// Reads a VTU file: ASCII data arrays (minicell's snapshots, the trisurf
/// dumps) and the binary forms VTK and ParaView write (inline base64,
/// appended raw or base64, uncompressed or zlib-compressed).
pub fn read(path: &Path) -> Result<VtuData> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "read the VTU file", &e))?;
    parse_bytes(path, &bytes)
}

/// Parses VTU text; `path` names it in messages.
pub fn parse(path: &Path, text: &str) -> Result<VtuData> {
    parse_bytes(path, text.as_bytes())
}

/// Splits off a raw or base64 `<AppendedData>` block: raw bytes are not
/// text, so the XML parser only sees what precedes the block.
fn split_appended<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<Appended<'a>>)> {
    let bad = |msg: &str| Error::input(format!("{}: {msg}", path.display()));
    let Some(start) = find(bytes, b"<AppendedData") else {
        return Ok((bytes, None));
    };
    let tag_end = find(&bytes[start..], b">")
        .map(|k| start + k)
        .ok_or_else(|| bad("unterminated <AppendedData> tag"))?;
    let tag = String::from_utf8_lossy(&bytes[start..tag_end]);
    let base64 = if tag.contains("encoding=\"raw\"") {
        false
    } else if tag.contains("encoding=\"base64\"") {
        true
    } else {
        return Err(bad(&format!(
            "<AppendedData> has an unknown encoding in `{tag}>` (allowed: encoding=\"raw\" or \"base64\")"
        )));
    };
    let mark = bytes[tag_end..]
        .iter()
        .position(|&c| c == b'_')
        .map(|k| tag_end + k)
        .ok_or_else(|| bad("<AppendedData> lacks the `_` that starts its data"))?;
    let mut data = &bytes[mark + 1..];
    if base64 {
        if let Some(end) = find(data, b"</AppendedData>") {
            data = &data[..end];
        }
    }
    Ok((&bytes[..start], Some(Appended { base64, data })))
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// Decodes base64 text that may be several padded pieces in a row (VTK
/// encodes the header of a compressed array apart from its data).
fn base64_pieces(what: &str, text: &[u8]) -> std::result::Result<Vec<u8>, String> {
    use base64::Engine as _;
    let clean: Vec<u8> = text.iter().copied().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(clean.len() / 4 * 3);
    let mut rest = &clean[..];
    while !rest.is_empty() {
        // a piece ends after its padding, or at the end of the text
        let end = match rest.iter().position(|&c| c == b'=') {
            Some(k) => k + rest[k..].iter().take_while(|&&c| c == b'=').count(),
            None => rest.len(),
        };
        base64::engine::general_purpose::STANDARD
            .decode_vec(&rest[..end], &mut out)
            .map_err(|e| format!("array `{what}`: bad base64 data: {e}"))?;
        rest = &rest[end..];
    }
    Ok(out)
}

/// Bytes per element of a VTK data type, or `None` if unknown.
fn type_size(ty: &str) -> Option<usize> {
    Some(match ty {
        "Int8" | "UInt8" => 1,
        "Int16" | "UInt16" => 2,
        "Int32" | "UInt32" | "Float32" => 4,
        "Int64" | "UInt64" | "Float64" => 8,
        _ => return None,
    })
}

/// Reads one header integer (UInt32 or UInt64 per `header_type`) at `*at`.
fn header_int(b: &[u8], at: &mut usize, enc: &Encoding) -> Option<usize> {
    let n = if enc.header_u64 { 8 } else { 4 };
    let s = b.get(*at..*at + n)?;
    *at += n;
    let mut v = [0u8; 8];
    if enc.little_endian {
        v[..n].copy_from_slice(s);
        usize::try_from(u64::from_le_bytes(v)).ok()
    } else {
        v[8 - n..].copy_from_slice(s);
        usize::try_from(u64::from_be_bytes(v)).ok()
    }
}

/// The data bytes of a binary array, `b` starting at its header: either
/// `[n_bytes] data`, or with zlib `[n_blocks, block, last_block, c_1 … c_n]`
/// followed by the compressed blocks. Returns the bytes and how many of `b`
/// were used.
fn unpack(what: &str, b: &[u8], enc: &Encoding) -> std::result::Result<(Vec<u8>, usize), String> {
    let short = || format!("array `{what}`: the binary data ends early");
    let mut at = 0;
    if !enc.zlib {
        let n = header_int(b, &mut at, enc).ok_or_else(short)?;
        let data = b.get(at..at + n).ok_or_else(short)?;
        return Ok((data.to_vec(), at + n));
    }
    let blocks = header_int(b, &mut at, enc).ok_or_else(short)?;
    let block = header_int(b, &mut at, enc).ok_or_else(short)?;
    let last = header_int(b, &mut at, enc).ok_or_else(short)?;
    let sizes = (0..blocks)
        .map(|_| header_int(b, &mut at, enc).ok_or_else(short))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let mut out = Vec::new();
    for (k, &c) in sizes.iter().enumerate() {
        let piece = b.get(at..at + c).ok_or_else(short)?;
        at += c;
        let want = if k + 1 == blocks && last > 0 { last } else { block };
        let before = out.len();
        std::io::Read::read_to_end(&mut flate2::read::ZlibDecoder::new(piece), &mut out)
            .map_err(|e| format!("array `{what}`: block {k} is not valid zlib data: {e}"))?;
        if out.len() - before != want {
            return Err(format!(
                "array `{what}`: block {k} inflates to {} bytes, the header says {want}",
                out.len() - before
            ));
        }
    }
    Ok((out, at))
}

/// Numbers of a binary array: floats as `f64` (exact for both widths),
/// integers as `i64` (a UInt64 above `i64::MAX` is refused).
enum Numbers {
    F(Vec<f64>),
    I(Vec<i64>),
}

fn convert(what: &str, ty: &str, b: &[u8], little: bool) -> std::result::Result<Numbers, String> {
    let size = type_size(ty).ok_or_else(|| {
        format!("array `{what}` has type=\"{ty}\" (allowed: Int8 … Int64, UInt8 … UInt64, Float32, Float64)")
    })?;
    if b.len() % size != 0 {
        return Err(format!(
            "array `{what}`: {} bytes is not a whole number of {ty} values",
            b.len()
        ));
    }
    macro_rules! each {
        ($t:ty, $f:expr) => {
            b.chunks_exact(size)
                .map(|c| {
                    let a: [u8; std::mem::size_of::<$t>()] = c.try_into().expect("chunk size");
                    $f(if little {
                        <$t>::from_le_bytes(a)
                    } else {
                        <$t>::from_be_bytes(a)
                    })
                })
                .collect()
        };
    }
    Ok(match ty {
        "Float32" => Numbers::F(each!(f32, f64::from)),
        "Float64" => Numbers::F(each!(f64, |x| x)),
        "Int8" => Numbers::I(each!(i8, i64::from)),
        "UInt8" => Numbers::I(each!(u8, i64::from)),
        "Int16" => Numbers::I(each!(i16, i64::from)),
        "UInt16" => Numbers::I(each!(u16, i64::from)),
        "Int32" => Numbers::I(each!(i32, i64::from)),
        "UInt32" => Numbers::I(each!(u32, i64::from)),
        "Int64" => Numbers::I(each!(i64, |x| x)),
        _ => {
            let v: Vec<u64> = each!(u64, |x| x);
            Numbers::I(
                v.into_iter()
                    .map(|x| i64::try_from(x).map_err(|_| format!("array `{what}`: value {x} is too large")))
                    .collect::<std::result::Result<_, _>>()?,
            )
        }
    })
}

/// Parses VTU bytes; `path` names the file in messages.
pub fn parse_bytes(path: &Path, bytes: &[u8]) -> Result<VtuData> {
    let bad = |msg: String| Error::input(format!("{}: {msg}", path.display()));
    let (xml, appended) = split_appended(path, bytes)?;
    let text = String::from_utf8_lossy(xml);
    let mut reader = Reader::from_str(&text);
    let mut stack: Vec<String> = Vec::new();
    let mut cur: Option<ArrayAttrs> = None;
    let mut buf = String::new();
    let mut out = VtuData::default();
    let mut n_points: Option<usize> = None;
    let mut seen_vtk = false;
    let mut seen_grid = false;
    let mut enc = Encoding {
        little_endian: true,
        header_u64: false,
        zlib: false,
    };
    let mut arrays: Vec<RawArray> = Vec::new();
    let array_attrs = |e: &quick_xml::events::BytesStart<'_>| -> Result<ArrayAttrs> {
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
                b"type" => at.ty = v,
                b"offset" => {
                    at.offset = Some(v.trim().parse().map_err(|_| {
                        bad(format!(
                            "data array `{}`: offset = \"{v}\" is not a byte offset",
                            at.name
                        ))
                    })?)
                }
                _ => {}
            }
        }
        Ok(at)
    };
    loop {
        let ev = match reader.read_event() {
            Ok(ev) => ev,
            // the XML before an appended block ends inside <VTKFile>
            Err(_) if appended.is_some() && reader.buffer_position() as usize >= text.len() => break,
            Err(e) => return Err(bad(format!("malformed XML at byte {}: {e}", reader.buffer_position()))),
        };
        match ev {
            Event::Start(e) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                match name.as_str() {
                    "VTKFile" => {
                        seen_vtk = true;
                        for a in e.attributes().flatten() {
                            let v = String::from_utf8_lossy(&a.value).into_owned();
                            match a.key.as_ref() {
                                b"type" if v != "UnstructuredGrid" => {
                                    return Err(bad(format!(
                                        "VTKFile type \"{v}\" is not supported (allowed: UnstructuredGrid)"
                                    )));
                                }
                                b"byte_order" => match v.as_str() {
                                    "LittleEndian" => enc.little_endian = true,
                                    "BigEndian" => enc.little_endian = false,
                                    _ => {
                                        return Err(bad(format!(
                                            "byte_order = \"{v}\" (allowed: LittleEndian, BigEndian)"
                                        )))
                                    }
                                },
                                b"header_type" => match v.as_str() {
                                    "UInt32" => enc.header_u64 = false,
                                    "UInt64" => enc.header_u64 = true,
                                    _ => return Err(bad(format!("header_type = \"{v}\" (allowed: UInt32, UInt64)"))),
                                },
                                b"compressor" => match v.as_str() {
                                    "vtkZLibDataCompressor" => enc.zlib = true,
                                    "" => enc.zlib = false,
                                    _ => {
                                        return Err(bad(format!(
                                            "compressor = \"{v}\" is not supported (allowed: vtkZLibDataCompressor or none; in ParaView's Save Data choose ZLib or None)"
                                        )))
                                    }
                                },
                                _ => {}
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
                        buf.clear();
                        cur = Some(array_attrs(&e)?);
                    }
                    _ => {}
                }
                stack.push(name);
            }
            // an appended array has no content: <DataArray ... offset="N"/>
            Event::Empty(e) if e.name().as_ref() == b"DataArray" && stack.iter().any(|s| s == "UnstructuredGrid") => {
                arrays.push(RawArray {
                    attrs: array_attrs(&e)?,
                    parent: stack.last().cloned().unwrap_or_default(),
                    text: String::new(),
                });
            }
            // only the array's own text: VTK nests <InformationKey> elements with values of their own
            Event::Text(t) if cur.is_some() && stack.last().is_some_and(|s| s == "DataArray") => {
                let s = t.decode().map_err(|e| bad(format!("bad text in a data array: {e}")))?;
                buf.push_str(&s);
            }
            Event::CData(t) if cur.is_some() && stack.last().is_some_and(|s| s == "DataArray") => {
                buf.push_str(&String::from_utf8_lossy(&t));
            }
            Event::End(_) => {
                let name = stack.pop().unwrap_or_default();
                if name == "DataArray" {
                    if let Some(at) = cur.take() {
                        if stack.iter().any(|s| s == "UnstructuredGrid") {
                            arrays.push(RawArray {
                                attrs: at,
                                parent: stack.last().cloned().unwrap_or_default(),
                                text: std::mem::take(&mut buf),
                            });
                        }
                    }
                }
            }
            Event::Eof => {
                // the XML before an appended block ends inside <VTKFile> by design
                if let Some(open) = stack.last().filter(|_| appended.is_none()) {
                    return Err(bad(format!(
                        "truncated: the file ends inside <{open}> (an interrupted write or copy; allowed: a complete VTU file)"
                    )));
                }
                break;
            }
            _ => {}
        }
    }
    if !seen_vtk || !seen_grid {
        return Err(bad(
            "not a VTK UnstructuredGrid file (no <VTKFile type=\"UnstructuredGrid\"> with <UnstructuredGrid>)".into(),
        ));
    }
    // the base64 text of an appended array runs to the next array's offset
    let mut offsets: Vec<usize> = arrays.iter().filter_map(|a| a.attrs.offset).collect();
    offsets.sort_unstable();
    let mut conn: Option<Vec<i64>> = None;
    let mut offs: Option<Vec<i64>> = None;
    let mut types: Option<Vec<i64>> = None;
    let mut points: Option<Vec<f64>> = None;
    for a in &arrays {
        let at = &a.attrs;
        let what = at.name.as_str();
        let wanted = matches!(
            (a.parent.as_str(), what),
            ("Points", _)
                | ("Cells", "connectivity" | "offsets" | "types")
                | ("PointData", "spontaneous_curvature")
                | ("FieldData", "sweep" | "stage" | "frame" | "flow_direction")
        );
        if !wanted {
            continue;
        }
        let nums = match at.format.as_str() {
            "ascii" => {
                let floats = at.ty.starts_with("Float") || (at.ty.is_empty() && a.parent != "Cells");
                let words = a.text.split_ascii_whitespace();
                if floats {
                    Numbers::F(
                        words
                            .map(|t| {
                                t.parse::<f64>()
                                    .map_err(|_| bad(format!("array `{what}`: `{t}` is not a number")))
                            })
                            .collect::<Result<_>>()?,
                    )
                } else {
                    Numbers::I(
                        words
                            .map(|t| {
                                t.parse::<i64>()
                                    .map_err(|_| bad(format!("array `{what}`: `{t}` is not an integer")))
                            })
                            .collect::<Result<_>>()?,
                    )
                }
            }
            "binary" => {
                let b = base64_pieces(what, a.text.as_bytes()).map_err(&bad)?;
                let (data, _) = unpack(what, &b, &enc).map_err(&bad)?;
                convert(what, &at.ty, &data, enc.little_endian).map_err(&bad)?
            }
            "appended" => {
                let ap = appended
                    .as_ref()
                    .ok_or_else(|| bad(format!("array `{what}` is appended but the file has no <AppendedData>")))?;
                let off = at
                    .offset
                    .ok_or_else(|| bad(format!("appended array `{what}` has no offset")))?;
                if off > ap.data.len() {
                    return Err(bad(format!(
                        "appended array `{what}`: offset {off} is past the end of the appended data ({} bytes)",
                        ap.data.len()
                    )));
                }
                let data = if ap.base64 {
                    let end = offsets.iter().copied().find(|&o| o > off).unwrap_or(ap.data.len());
                    let b = base64_pieces(what, &ap.data[off..end.min(ap.data.len())]).map_err(&bad)?;
                    unpack(what, &b, &enc).map_err(&bad)?.0
                } else {
                    unpack(what, &ap.data[off..], &enc).map_err(&bad)?.0
                };
                convert(what, &at.ty, &data, enc.little_endian).map_err(&bad)?
            }
            other => {
                return Err(bad(format!(
                    "data array `{what}` has format=\"{other}\" (allowed: ascii, binary, appended)"
                )))
            }
        };
        let floats = |n: Numbers| -> Vec<f64> {
            match n {
                Numbers::F(v) => v,
                Numbers::I(v) => v.into_iter().map(|x| x as f64).collect(),
            }
        };
        let ints = |n: Numbers| -> Result<Vec<i64>> {
            match n {
                Numbers::I(v) => Ok(v),
                Numbers::F(_) => Err(bad(format!(
                    "array `{what}` holds {} values (allowed: an integer type)",
                    at.ty
                ))),
            }
        };
        match (a.parent.as_str(), what) {
            ("Points", _) => {
                if at.comps != 3 {
                    return Err(bad(format!("Points has {} components (allowed: 3)", at.comps)));
                }
                points = Some(floats(nums));
            }
            ("Cells", "connectivity") => conn = Some(ints(nums)?),
            ("Cells", "offsets") => offs = Some(ints(nums)?),
            ("Cells", "types") => types = Some(ints(nums)?),
            ("PointData", _) => out.spontaneous_curvature = Some(floats(nums)),
            (_, "flow_direction") => {
                let v = floats(nums);
                // (0, 0, 0) marks a stage without shear
                if v.len() == 3 && v.iter().any(|&x| x != 0.0) {
                    out.flow = Some([v[0], v[1], v[2]]);
                }
            }
            (_, field) => {
                let v = floats(nums);
                let one = (v.len() == 1 && v[0] >= 0.0 && v[0].fract() == 0.0).then(|| v[0] as u64);
                match field {
                    "sweep" => out.sweep = one,
                    "stage" => out.stage = one.map(|x| x as usize),
                    _ => out.frame = one,
                }
            }
        }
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

    /// A snapshot of `mesh` with empty per-vertex fields and the given flow.
    fn write_mesh_with(mesh: &Mesh, flow: Option<[f64; 3]>) -> String {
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
            flow,
            seed: 7,
        };
        snapshot_xml(mesh, &d)
    }

    fn write_mesh(mesh: &Mesh) -> String {
        write_mesh_with(mesh, Some([0.0, 1.0, 0.0]))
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
        // tests/data/README.md says what wrote this file; a missing copy is a failure
        let p = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/data/trisurf-initial-nshell17-50proteins.vtu"
        ));
        assert!(p.is_file(), "fixture {} is missing", p.display());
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
            "Name=\"Points\" NumberOfComponents=\"3\" format=\"packed\"",
            1,
        );
        let e = parse(Path::new("b.vtu"), &bin).unwrap_err();
        assert!(e.message.contains("format=\"packed\""), "{}", e.message);
        // ASCII numbers declared binary are not base64
        let bin = xml.replacen(
            "Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\"",
            "Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\"",
            1,
        );
        let e = parse(Path::new("b.vtu"), &bin).unwrap_err();
        assert!(e.message.contains("bad base64"), "{}", e.message);
        let e = parse(Path::new("t.vtu"), &xml[..xml.len() / 2]).unwrap_err();
        assert!(e.message.starts_with("t.vtu: "), "{}", e.message);
        let e = parse(Path::new("n.vtu"), "hello").unwrap_err();
        assert!(e.message.contains("not a VTK UnstructuredGrid"), "{}", e.message);
    }

    fn repo_file(rel: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
    }

    /// The fixtures of tests/data/PARAVIEW.md: one phenotype snapshot saved by
    /// VTK's XML writer in its binary forms.
    const PARAVIEW: [(&str, &str); 3] = [
        ("paraview-appended-raw-zlib.vtu", "<AppendedData encoding=\"raw\">"),
        (
            "paraview-appended-base64-zlib.vtu",
            "<AppendedData encoding=\"base64\">",
        ),
        ("paraview-binary-inline.vtu", "format=\"binary\""),
    ];

    #[test]
    fn reads_what_paraview_writes_exactly_as_the_ascii_original() {
        let ascii = read(&repo_file("data/phenotypes/polar/seed-0.vtu")).unwrap();
        assert_eq!(ascii.points.len(), 1447);
        for (name, marker) in PARAVIEW {
            let p = repo_file(&format!("tests/data/{name}"));
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            // the fixture really is in the binary form it is named for
            let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4000)]).into_owned();
            assert!(String::from_utf8_lossy(&bytes).contains(marker), "{name}: no {marker}");
            assert!(!head.contains("format=\"ascii\""), "{name} holds ASCII arrays");
            let d = parse_bytes(&p, &bytes).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(d.points.len(), ascii.points.len(), "{name}");
            for (k, (a, b)) in d.points.iter().zip(&ascii.points).enumerate() {
                for c in 0..3 {
                    assert_eq!(a[c].to_bits(), b[c].to_bits(), "{name}: point {k}");
                }
            }
            assert_eq!(d.triangles, ascii.triangles, "{name}");
            let (c, c0) = (
                d.spontaneous_curvature.clone().unwrap(),
                ascii.spontaneous_curvature.clone().unwrap(),
            );
            assert!(c.iter().zip(&c0).all(|(a, b)| a.to_bits() == b.to_bits()), "{name}");
            assert_eq!(d.sweep, Some(190_000), "{name}");
            let (m, m0) = (to_mesh(&p, &d).unwrap(), to_mesh(&p, &ascii).unwrap());
            assert_eq!(m.n_proteins(), m0.n_proteins());
            assert_eq!(m.volume().to_bits(), m0.volume().to_bits());
        }
    }

    #[test]
    fn damaged_binary_files_are_refused_with_the_reason() {
        let p = repo_file("tests/data/paraview-appended-raw-zlib.vtu");
        let bytes = std::fs::read(&p).unwrap();
        let mark = find(&bytes, b"<AppendedData encoding=\"raw\">").unwrap();
        let data = mark + bytes[mark..].iter().position(|&c| c == b'_').unwrap() + 1;
        // flip bytes inside the first compressed block of the Points array (offset 368)
        let mut bad = bytes.clone();
        for b in &mut bad[data + 368 + 40..data + 368 + 60] {
            *b ^= 0x5a;
        }
        let e = parse_bytes(Path::new("bad.vtu"), &bad).unwrap_err();
        assert!(e.message.starts_with("bad.vtu: array `Points`"), "{}", e.message);
        // cut short inside the appended block
        let e = parse_bytes(Path::new("cut.vtu"), &bytes[..data + 1000]).unwrap_err();
        assert!(
            e.message.contains("ends early") || e.message.contains("past the end"),
            "{}",
            e.message
        );
        // another compressor
        let lz4 = String::from_utf8_lossy(&bytes[..mark]).replace("vtkZLibDataCompressor", "vtkLZ4DataCompressor");
        let e = parse(Path::new("lz4.vtu"), &lz4).unwrap_err();
        assert!(
            e.message.contains("vtkLZ4DataCompressor") && e.message.contains("allowed"),
            "{}",
            e.message
        );
    }

    #[test]
    fn base64_pieces_decode_separately_padded_runs() {
        // "AQ==" is [1], "AgM=" is [2, 3]: VTK writes a compressed array's header and data so
        assert_eq!(base64_pieces("x", b"AQ==AgM=").unwrap(), vec![1, 2, 3]);
        assert_eq!(base64_pieces("x", b" AQID\n BA== ").unwrap(), vec![1, 2, 3, 4]);
        assert!(base64_pieces("x", b"A?==").is_err());
    }

    #[test]
    fn every_snapshot_has_a_flow_direction() {
        let mesh = builder::dipyramid(3).unwrap();
        let xml = write_mesh_with(&mesh, None);
        assert!(
            xml.contains(
                "Name=\"flow_direction\" NumberOfComponents=\"3\" NumberOfTuples=\"1\" format=\"ascii\">0 0 0<"
            ),
            "no zero flow_direction in a stage without shear"
        );
        assert_eq!(parse(Path::new("x.vtu"), &xml).unwrap().flow, None);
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
