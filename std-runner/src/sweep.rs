//! `minicell sweep`: parameter grids and replicas, run in parallel (rayon)
//! or as a SLURM job array. See `docs/SWEEPS.md` for the grid format with a
//! worked example.
//!
//! A **grid** file names a base scene (a path, or an inline `[base]` table)
//! and a list of `[[axis]]` tables; every axis sets one scene key (or, zipped,
//! several keys at once) to each of its values. The grid expands to the
//! cartesian product of the axes times `seeds` replicas: one **run** per
//! point and replica, numbered by a stable **index**
//!
//! ```text
//! index = ((i_0 · n_1 + i_1) · n_2 + i_2 …) · seeds + replica
//! ```
//!
//! (the first axis varies slowest, the replica fastest). Each run gets a
//! readable name, `0007_adhesion_strength=1_shear_rate=0.01_seed=2` (index,
//! `axis=value` for every axis, replica number), a scene file
//! `DIR/points/NAME.toml` and an output directory `DIR/runs/NAME/` holding
//! the usual outputs of `minicell run`. A `mesh.input` file is copied into
//! `DIR/inputs/` ([`InputFile`]) and the point scenes name the copy relative
//! to themselves, so the directory can move to another machine.
//!
//! **Seeds.** The seed of run `index` is
//! `SplitMix64(sweep_seed ^ index · 0x9E3779B97F4A7C15)`, kept to 63 bits
//! (a TOML integer is signed). It depends on nothing else, so a run can be
//! repeated alone (`--task-index`, or `minicell run DIR/points/NAME.toml`)
//! and reproduces bit for bit. With `shared_seeds = true` the replica number
//! takes the place of the index: every point of replica `r` shares one seed
//! (common random numbers, e.g. the §2.4 protocol of MODEL.md, where the
//! conditions of one phenotype start from the same state).
//!
//! **Resuming.** A sweep started again with the same command skips the runs
//! whose `summary.json` says `finished`, *resumes* a run that has a
//! checkpoint (the result is byte-identical to an uninterrupted run, the
//! guarantee of `minicell resume`), and starts the others afresh (also those
//! killed before their first frame, which have no checkpoint). The sweep
//! directory records the expanded grid (`sweep.json`); a grid that expands
//! differently (other axes, values, seeds or base scene) is refused there.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::run::{self, RunEnd, RunOptions, INTERRUPTED};
use crate::scene;

/// The golden-ratio increment of SplitMix64, also used to spread indices.
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The largest number of runs a grid may expand to.
pub const MAX_RUNS: usize = 100_000;

/// SplitMix64's output function applied to `z` (one step from state `z`).
pub fn splitmix64(z: u64) -> u64 {
    let mut z = z.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of a run: `SplitMix64(sweep_seed ^ k · GOLDEN)` with its top
/// bit cleared, `k` = the run index (or the replica with `shared_seeds`).
pub fn derive_seed(sweep_seed: u64, k: u64) -> u64 {
    splitmix64(sweep_seed ^ k.wrapping_mul(GOLDEN)) & (i64::MAX as u64)
}

// ---------------------------------------------------------------------------
// grid file
// ---------------------------------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GridFile {
    description: Option<String>,
    seed: Option<u64>,
    seeds: Option<u64>,
    shared_seeds: Option<bool>,
    base: Option<toml::Value>,
    set: Option<toml::Table>,
    #[serde(default, rename = "axis")]
    axes: Vec<AxisSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    key: Option<String>,
    name: Option<String>,
    values: Option<Vec<toml::Value>>,
    range: Option<RangeSpec>,
    labels: Option<Vec<String>>,
    set: Option<toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeSpec {
    from: toml::Value,
    to: toml::Value,
    step: Option<toml::Value>,
    count: Option<u64>,
}

/// One value of an axis: its label and the keys it sets.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisEntry {
    /// Shown in names, `sweep.csv` and plots.
    pub label: String,
    /// `(key path, value)` pairs.
    pub set: Vec<(String, toml::Value)>,
}

/// One axis of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Name (column of `sweep.csv`, part of the run names).
    pub name: String,
    /// The scene keys it sets.
    pub keys: Vec<String>,
    /// Its values, in grid order.
    pub entries: Vec<AxisEntry>,
}

/// A parsed grid.
#[derive(Clone, Debug)]
pub struct Grid {
    /// The grid file.
    pub source: PathBuf,
    /// Free text.
    pub description: String,
    /// The sweep seed.
    pub sweep_seed: u64,
    /// Replicas per point.
    pub seeds: usize,
    /// One seed per replica instead of per run.
    pub shared_seeds: bool,
    /// The base scene as a TOML table (a relative `mesh.input` made absolute).
    pub base: toml::Table,
    /// The axes.
    pub axes: Vec<Axis>,
    /// Every `mesh.input` file a run of the grid reads, with the name of its
    /// copy in the sweep directory.
    pub inputs: Vec<InputFile>,
}

/// `inputs`: the sweep directory's copies of the `mesh.input` files, which
/// the point scenes name relative to themselves (`../inputs/NAME`), so that
/// the directory can be moved to another machine.
pub const INPUTS_DIR: &str = "inputs";

/// A `mesh.input` file of a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct InputFile {
    /// The file as the grid names it, made absolute.
    pub source: PathBuf,
    /// The copy's file name in `DIR/inputs/`: the file's stem, `-`, the CRC-32
    /// of its contents (8 hex digits) and its extension, so that files of the
    /// same name (`polar/seed-0.vtu`, `two-arc/seed-0.vtu`) stay apart and a
    /// changed file is a changed grid. A file whose stem already ends in its
    /// own CRC keeps its name: a grid that names the copies (the SLURM copy of
    /// the grid) expands to the same scenes.
    pub name: String,
}

impl InputFile {
    /// Reads `source` to name its copy; `grid` names the grid in the error.
    pub fn new(source: PathBuf, grid: &Path) -> Result<InputFile> {
        let bytes = std::fs::read(&source).map_err(|e| {
            Error::io(
                &source,
                &format!("read the mesh.input file named by {}", grid.display()),
                &e,
            )
        })?;
        let tag = format!("-{:08x}", crc32fast::hash(&bytes));
        let stem = source
            .file_stem()
            .map(|x| x.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = source
            .extension()
            .map(|x| format!(".{}", x.to_string_lossy()))
            .unwrap_or_default();
        let name = if stem.ends_with(&tag) {
            format!("{stem}{ext}")
        } else {
            format!("{stem}{tag}{ext}")
        };
        Ok(InputFile { source, name })
    }

    /// The path a point scene (`DIR/points/NAME.toml`) gives for the copy.
    pub fn scene_path(&self) -> String {
        format!("../{INPUTS_DIR}/{}", self.name)
    }
}

/// One run of the sweep (a point of the grid and a replica).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    /// Stable index (see the module docs).
    pub index: usize,
    /// Readable name: `DIR/points/NAME.toml`, `DIR/runs/NAME/`.
    pub name: String,
    /// Index of the point (the axes' combination), `index / seeds`.
    pub point: usize,
    /// Replica number, `index % seeds`.
    pub replica: usize,
    /// The run's seed.
    pub seed: u64,
    /// `[axis name, label]` for every axis.
    pub labels: Vec<[String; 2]>,
    /// `[key, value]` for every key the axes set (value as TOML text).
    pub values: Vec<[String; 2]>,
    /// CRC-32 of the scene text.
    pub scene_crc32: u32,
    /// The scene text (not in `sweep.json`).
    #[serde(skip)]
    pub scene_text: String,
}

/// An axis as recorded in `sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisRecord {
    /// Name.
    pub name: String,
    /// The keys it sets.
    pub keys: Vec<String>,
    /// Labels of its values, in grid order.
    pub labels: Vec<String>,
}

/// `DIR/sweep.json`: the expanded grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// File name of the grid.
    pub grid: String,
    /// Description.
    pub description: String,
    /// Sweep seed.
    pub sweep_seed: u64,
    /// Replicas per point.
    pub seeds: usize,
    /// One seed per replica.
    pub shared_seeds: bool,
    /// The axes.
    pub axes: Vec<AxisRecord>,
    /// Every run, by index.
    pub runs: Vec<RunEntry>,
}

impl Manifest {
    /// Reads `DIR/sweep.json`.
    pub fn read(dir: &Path) -> Result<Manifest> {
        let p = dir.join("sweep.json");
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, "read the sweep manifest", &e))?;
        serde_json::from_str(&text)
            .map_err(|e| Error::input(format!("{}: not a minicell sweep manifest: {e}", p.display())))
    }
}

/// A key path: `physics.adhesion_strength`, `stage.1.physics.shear_rate`
/// or `stage[1].physics.shear_rate`.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn parse_key(key: &str) -> Option<Vec<Seg>> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() && rest.is_empty() {
            return None;
        }
        if !name.is_empty() {
            if name.bytes().all(|b| b.is_ascii_digit()) {
                out.push(Seg::Index(name.parse().ok()?));
            } else if name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
            {
                out.push(Seg::Key(name.to_string()));
            } else {
                return None;
            }
        }
        let mut r = rest;
        while !r.is_empty() {
            let close = r.find(']')?;
            if !r.starts_with('[') {
                return None;
            }
            out.push(Seg::Index(r[1..close].trim().parse().ok()?));
            r = &r[close + 1..];
        }
    }
    matches!(out.first(), Some(Seg::Key(_))).then_some(out)
}

fn set_path(root: &mut toml::Table, path: &[Seg], value: toml::Value) -> std::result::Result<(), String> {
    let Some(Seg::Key(first)) = path.first() else {
        return Err("must start with a key".into());
    };
    if path.len() == 1 {
        root.insert(first.clone(), value);
        return Ok(());
    }
    let next_is_index = matches!(path.get(1), Some(Seg::Index(_)));
    if !root.contains_key(first) {
        if next_is_index {
            return Err(format!("`{first}` does not exist in the base scene"));
        }
        root.insert(first.clone(), toml::Value::Table(toml::Table::new()));
    }
    let mut cur = root.get_mut(first).expect("inserted");
    for (k, seg) in path.iter().enumerate().skip(1) {
        let last = k + 1 == path.len();
        match seg {
            Seg::Key(name) => {
                let toml::Value::Table(t) = cur else {
                    return Err(format!("the value before `{name}` is not a table"));
                };
                if last {
                    t.insert(name.clone(), value);
                    return Ok(());
                }
                if !t.contains_key(name) {
                    if matches!(path.get(k + 1), Some(Seg::Index(_))) {
                        return Err(format!("`{name}` does not exist in the base scene"));
                    }
                    t.insert(name.clone(), toml::Value::Table(toml::Table::new()));
                }
                cur = t.get_mut(name).expect("inserted");
            }
            Seg::Index(i) => {
                let toml::Value::Array(a) = cur else {
                    return Err(format!("[{i}] indexes something that is not an array"));
                };
                let n = a.len();
                let Some(slot) = a.get_mut(*i) else {
                    return Err(format!("index {i} is out of range (the base scene has {n})"));
                };
                if last {
                    *slot = value;
                    return Ok(());
                }
                cur = slot;
            }
        }
    }
    unreachable!("the loop returns at the last segment")
}

/// [`set_path`], where `proteins.count` and `proteins.density`, being
/// alternatives, each remove the other.
fn set_key(root: &mut toml::Table, path: &[Seg], value: toml::Value) -> std::result::Result<(), String> {
    if let [Seg::Key(t), Seg::Key(k)] = path {
        if t == "proteins" && (k == "count" || k == "density") {
            let other = if k == "count" { "density" } else { "count" };
            if let Some(toml::Value::Table(p)) = root.get_mut("proteins") {
                p.remove(other);
            }
        }
    }
    set_path(root, path, value)
}

/// A value as shown in names and tables: `1`, `0.01`, `along`, `[1,0]`.
pub fn value_label(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::Array(a) => format!("[{}]", a.iter().map(value_label).collect::<Vec<_>>().join(",")),
        other => other.to_string(),
    }
}

/// Makes `s` safe inside a file name.
fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-=,[]".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// Rounds to 12 significant digits, so that `0.1`-steps print as `0.1`.
fn tidy(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{x:.11e}").parse().unwrap_or(x)
}

fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn expand_range(r: &RangeSpec) -> std::result::Result<Vec<toml::Value>, String> {
    let (Some(a), Some(b)) = (num(&r.from), num(&r.to)) else {
        return Err("range.from and range.to must be numbers".into());
    };
    let ints = matches!((&r.from, &r.to), (toml::Value::Integer(_), toml::Value::Integer(_)));
    let out = match (&r.step, r.count) {
        (Some(_), Some(_)) | (None, None) => return Err("give range.step or range.count (not both)".into()),
        (Some(step), None) => {
            let Some(h) = num(step).filter(|h| h.is_finite() && *h != 0.0) else {
                return Err("range.step must be a non-zero number".into());
            };
            if (b - a) / h < 0.0 {
                return Err(format!("range.step = {h} does not lead from {a} to {b}"));
            }
            let n = ((b - a) / h + 1e-9).floor() as usize + 1;
            if n > MAX_RUNS {
                return Err(format!("{n} values (allowed: ≤ {MAX_RUNS})"));
            }
            if ints && matches!(step, toml::Value::Integer(_)) {
                let (a, h) = (a as i64, h as i64);
                (0..n).map(|k| toml::Value::Integer(a + k as i64 * h)).collect()
            } else {
                (0..n).map(|k| toml::Value::Float(tidy(a + k as f64 * h))).collect()
            }
        }
        (None, Some(n)) => {
            let n = n as usize;
            if !(1..=MAX_RUNS).contains(&n) {
                return Err(format!("range.count = {n} (allowed: 1 ..= {MAX_RUNS})"));
            }
            if n == 1 {
                vec![r.from.clone()]
            } else {
                let xs: Vec<f64> = (0..n)
                    .map(|k| tidy((a * (n - 1 - k) as f64 + b * k as f64) / (n - 1) as f64))
                    .collect();
                if ints && xs.iter().all(|x| x.fract() == 0.0) {
                    xs.iter().map(|&x| toml::Value::Integer(x as i64)).collect()
                } else {
                    xs.into_iter().map(toml::Value::Float).collect()
                }
            }
        }
    };
    Ok(out)
}

fn last_key_name(key: &str) -> String {
    parse_key(key)
        .and_then(|p| {
            p.iter().rev().find_map(|s| match s {
                Seg::Key(k) => Some(k.clone()),
                Seg::Index(_) => None,
            })
        })
        .unwrap_or_else(|| key.to_string())
}

fn axis_from(file: &Path, k: usize, a: AxisSpec) -> Result<Axis> {
    let ctx = |msg: String| Error::input(format!("{}: axis[{k}]: {msg}", file.display()));
    let check_key = |key: &str| -> Result<()> {
        if parse_key(key).is_none() {
            return Err(ctx(format!(
                "key = \"{key}\" is not a key path (allowed: dotted keys like physics.adhesion_strength or stage[1].physics.shear_rate)"
            )));
        }
        if key == "seed" {
            return Err(ctx(
                "the seed is set by the sweep (use `seed` and `seeds` of the grid)".into()
            ));
        }
        Ok(())
    };
    let (name, keys, columns): (String, Vec<String>, Vec<Vec<toml::Value>>) = match (&a.key, &a.set) {
        (Some(_), Some(_)) | (None, None) => {
            return Err(ctx(
                "give `key` with `values` or `range`, or `set` (a table of keys, each with a list of values)".into(),
            ))
        }
        (Some(key), None) => {
            check_key(key)?;
            let vals = match (&a.values, &a.range) {
                (Some(v), None) => v.clone(),
                (None, Some(r)) => expand_range(r).map_err(&ctx)?,
                _ => return Err(ctx("give either `values` or `range`".into())),
            };
            let name = a.name.clone().unwrap_or_else(|| last_key_name(key));
            (name, vec![key.clone()], vec![vals])
        }
        (None, Some(set)) => {
            if a.values.is_some() || a.range.is_some() {
                return Err(ctx("`set` gives the values itself: remove `values`/`range`".into()));
            }
            let Some(name) = a.name.clone() else {
                return Err(ctx("an axis with `set` needs a `name`".into()));
            };
            let mut keys = Vec::new();
            let mut cols = Vec::new();
            for (key, v) in set {
                check_key(key)?;
                let toml::Value::Array(vals) = v else {
                    return Err(ctx(format!("set.\"{key}\" must be a list of values")));
                };
                keys.push(key.clone());
                cols.push(vals.clone());
            }
            (name, keys, cols)
        }
    };
    let n = columns.first().map_or(0, Vec::len);
    if n == 0 {
        return Err(ctx("no values".into()));
    }
    if let Some((key, c)) = keys.iter().zip(&columns).find(|(_, c)| c.len() != n) {
        return Err(ctx(format!(
            "set.\"{key}\" has {} values, the other keys {n} (allowed: the same number for every key)",
            c.len()
        )));
    }
    if let Some(l) = &a.labels {
        if l.len() != n {
            return Err(ctx(format!("{} labels for {n} values", l.len())));
        }
    }
    if name.is_empty() || name.contains(['=', '/', '\\', ',']) {
        return Err(ctx(format!(
            "name = \"{name}\" (allowed: a non-empty name without = / \\ ,)"
        )));
    }
    let entries = (0..n)
        .map(|j| {
            let set: Vec<(String, toml::Value)> =
                keys.iter().cloned().zip(columns.iter().map(|c| c[j].clone())).collect();
            let label = match &a.labels {
                Some(l) => l[j].clone(),
                None => set.iter().map(|(_, v)| value_label(v)).collect::<Vec<_>>().join(","),
            };
            AxisEntry { label, set }
        })
        .collect::<Vec<_>>();
    let mut seen = std::collections::HashSet::new();
    for e in &entries {
        if !seen.insert(e.label.clone()) {
            return Err(ctx(format!("the value `{}` appears twice", e.label)));
        }
    }
    Ok(Axis { name, keys, entries })
}

/// `p` made absolute (relative to `anchor`) and canonical where it exists.
fn absolute_input(p: &str, anchor: &Path) -> String {
    let path = Path::new(p);
    if path.is_relative() {
        let full = anchor.join(path);
        let full = std::fs::canonicalize(&full).unwrap_or(full);
        full.to_string_lossy().into_owned()
    } else {
        p.to_string()
    }
}

fn absolutize_mesh_input(table: &mut toml::Table, anchor: &Path) {
    if let Some(p) = mesh_input_mut(table) {
        *p = absolute_input(p, anchor);
    }
}

fn mesh_input_mut(table: &mut toml::Table) -> Option<&mut String> {
    match table.get_mut("mesh") {
        Some(toml::Value::Table(mesh)) => match mesh.get_mut("input") {
            Some(toml::Value::String(p)) => Some(p),
            _ => None,
        },
        _ => None,
    }
}

/// The directory a grid's relative paths are relative to.
fn grid_dir(source: &Path) -> PathBuf {
    match source.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Every `mesh.input` file that a run of the grid reads: those the axes set
/// (relative to the grid file), or the base scene's when no axis sets one.
fn grid_inputs(path: &Path, base: &toml::Table, axes: &[Axis]) -> Result<Vec<InputFile>> {
    let dir = grid_dir(path);
    let mut files: Vec<String> = Vec::new();
    let mut set_by_axis = false;
    for a in axes {
        for e in &a.entries {
            for (key, v) in &e.set {
                if key == "mesh.input" {
                    set_by_axis = true;
                    if let toml::Value::String(p) = v {
                        files.push(absolute_input(p, &dir));
                    }
                }
            }
        }
    }
    if !set_by_axis {
        let mut b = base.clone();
        files.extend(mesh_input_mut(&mut b).map(|p| p.clone()));
    }
    files.sort();
    files.dedup();
    files
        .into_iter()
        .map(|f| InputFile::new(PathBuf::from(f), path))
        .collect()
}

/// Reads and validates a grid file.
pub fn load_grid(path: &Path) -> Result<Grid> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read the grid file", &e))?;
    parse_grid(path, &text)
}

/// Parses grid text; `path` names it in messages and anchors a relative base.
pub fn parse_grid(path: &Path, text: &str) -> Result<Grid> {
    let f: GridFile = toml::from_str(text).map_err(|e| scene::toml_error(path, text, &e))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let dir = if dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        dir
    };
    let (mut base, anchor) = match f.base {
        Some(toml::Value::String(p)) => {
            let bp = dir.join(&p);
            let btext = std::fs::read_to_string(&bp)
                .map_err(|e| Error::io(&bp, "read the base scene (grid key `base`)", &e))?;
            scene::parse(&bp, &btext)?;
            let table: toml::Table = toml::from_str(&btext).map_err(|e| scene::toml_error(&bp, &btext, &e))?;
            (table, bp.parent().map(Path::to_path_buf).unwrap_or_default())
        }
        Some(toml::Value::Table(t)) => (t, dir.clone()),
        Some(other) => {
            return Err(Error::range(
                path,
                "base",
                other,
                "the path of a scene file, or a [base] table holding the scene",
            ))
        }
        None => {
            return Err(Error::input(format!(
                "{}: base is missing (a scene file path, or a [base] table)",
                path.display()
            )))
        }
    };
    let anchor = if anchor.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        anchor
    };
    absolutize_mesh_input(&mut base, &anchor);
    if let Some(set) = &f.set {
        for (key, v) in set {
            let p = parse_key(key).filter(|_| key != "seed").ok_or_else(|| {
                Error::input(format!(
                    "{}: set.\"{key}\" is not a key path of the scene (allowed: dotted keys like mesh.nshell or stage[1].sweeps; not seed)",
                    path.display()
                ))
            })?;
            set_key(&mut base, &p, v.clone())
                .map_err(|m| Error::input(format!("{}: set.\"{key}\": {m}", path.display())))?;
        }
    }
    // a mesh.input given in the grid is relative to the grid file
    absolutize_mesh_input(&mut base, &dir);
    let base_seed = base.get("seed").and_then(|v| v.as_integer()).map(|s| s as u64);
    let sweep_seed = f.seed.or(base_seed).ok_or_else(|| {
        Error::input(format!(
            "{}: seed is missing (the sweep seed; or give the base scene a seed)",
            path.display()
        ))
    })?;
    let seeds = f.seeds.unwrap_or(1);
    if !(1..=MAX_RUNS as u64).contains(&seeds) {
        return Err(Error::range(
            path,
            "seeds",
            seeds,
            &format!("1 ..= {MAX_RUNS} (replicas per point)"),
        ));
    }
    let axes = f
        .axes
        .into_iter()
        .enumerate()
        .map(|(k, a)| axis_from(path, k, a))
        .collect::<Result<Vec<_>>>()?;
    for (i, a) in axes.iter().enumerate() {
        if a.name == "seed" || a.name == "replica" || axes[..i].iter().any(|b| b.name == a.name) {
            return Err(Error::input(format!(
                "{}: axis[{i}]: name `{}` is taken (allowed: a name not used by another axis, nor seed or replica); give the axis a `name`",
                path.display(),
                a.name
            )));
        }
        for key in &a.keys {
            if let Some(b) = axes[..i].iter().find(|b| b.keys.contains(key)) {
                return Err(Error::input(format!(
                    "{}: axis[{i}]: key {key} is already set by axis `{}`",
                    path.display(),
                    b.name
                )));
            }
        }
    }
    let total = axes
        .iter()
        .try_fold(seeds as usize, |acc, a| acc.checked_mul(a.entries.len()))
        .filter(|&t| t <= MAX_RUNS);
    if total.is_none() {
        return Err(Error::input(format!(
            "{}: the grid has more than {MAX_RUNS} runs (points × seeds)",
            path.display()
        )));
    }
    let inputs = grid_inputs(path, &base, &axes)?;
    Ok(Grid {
        source: path.to_path_buf(),
        description: f.description.unwrap_or_default(),
        sweep_seed,
        seeds: seeds as usize,
        shared_seeds: f.shared_seeds.unwrap_or(false),
        base,
        axes,
        inputs,
    })
}

impl Grid {
    /// Number of points (combinations of the axes).
    pub fn n_points(&self) -> usize {
        self.axes.iter().map(|a| a.entries.len()).product()
    }

    /// Number of runs (points × seeds).
    pub fn n_runs(&self) -> usize {
        self.n_points() * self.seeds
    }

    fn grid_name(&self) -> String {
        self.source
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// The run with this index (scene text included); every scene is
    /// validated with the scene parser. A `mesh.input` names the sweep
    /// directory's copy of the file ([`InputFile::scene_path`]).
    pub fn run_entry(&self, index: usize) -> Result<RunEntry> {
        self.run_entry_reading(index, true)
    }

    /// [`Self::run_entry`], with `mesh.input` naming the copy in the sweep
    /// directory (`portable`) or the original file (for `minicell check`,
    /// which has no sweep directory).
    fn run_entry_reading(&self, index: usize, portable: bool) -> Result<RunEntry> {
        let n = self.n_runs();
        if index >= n {
            return Err(Error::input(format!(
                "{}: task index {index} is out of range (allowed: 0 ..= {})",
                self.source.display(),
                n - 1
            )));
        }
        let replica = index % self.seeds;
        let point = index / self.seeds;
        let mut combo = vec![0; self.axes.len()];
        let mut rest = point;
        for (k, a) in self.axes.iter().enumerate().rev() {
            combo[k] = rest % a.entries.len();
            rest /= a.entries.len();
        }
        let seed = derive_seed(
            self.sweep_seed,
            if self.shared_seeds {
                replica as u64
            } else {
                index as u64
            },
        );
        let width = (n - 1).to_string().len().max(4);
        let mut name = format!("{index:0width$}");
        let mut labels = Vec::new();
        let mut values = Vec::new();
        let mut table = self.base.clone();
        for (a, &j) in self.axes.iter().zip(&combo) {
            let e = &a.entries[j];
            let _ = write!(name, "_{}={}", file_safe(&a.name), file_safe(&e.label));
            labels.push([a.name.clone(), e.label.clone()]);
            for (key, v) in &e.set {
                let path = parse_key(key).expect("validated");
                set_key(&mut table, &path, v.clone()).map_err(|m| {
                    Error::input(format!("{}: axis `{}`: key {key}: {m}", self.source.display(), a.name))
                })?;
                values.push([key.clone(), value_label(v)]);
            }
        }
        absolutize_mesh_input(&mut table, &grid_dir(&self.source));
        if portable {
            if let Some(p) = mesh_input_mut(&mut table) {
                let copy = match self.inputs.iter().find(|f| f.source.as_os_str() == p.as_str()) {
                    Some(f) => f.clone(),
                    None => InputFile::new(PathBuf::from(p.as_str()), &self.source)?,
                };
                *p = copy.scene_path();
                // sweep.json records the path the scene holds
                for v in values.iter_mut().filter(|[k, _]| k == "mesh.input") {
                    v[1] = value_label(&toml::Value::String(p.clone()));
                }
            }
        }
        let _ = write!(name, "_seed={replica}");
        table.insert("seed".into(), toml::Value::Integer(seed as i64));
        let what = labels
            .iter()
            .map(|[a, l]| format!("{a} = {l}"))
            .chain(std::iter::once(format!("replica {replica}")))
            .collect::<Vec<_>>()
            .join(", ");
        let desc = match table.get("description").and_then(|d| d.as_str()) {
            Some(d) if !d.is_empty() => format!("{d} | sweep point: {what}"),
            _ => format!("sweep point: {what}"),
        };
        table.insert("description".into(), toml::Value::String(desc));
        let body = toml::to_string(&table)
            .map_err(|e| Error::runtime(format!("{}: cannot write a point scene: {e}", self.source.display())))?;
        let scene_text = format!(
            "# Written by `minicell sweep` from {} (run {index} of {n}, seed = SplitMix64 of the sweep seed {} and {}).\n# Do not edit: the sweep compares it on every start.\n{body}",
            self.grid_name(),
            self.sweep_seed,
            if self.shared_seeds { "the replica" } else { "the index" },
        );
        let rel = point_scene_path(&name);
        scene::parse(&rel, &scene_text)
            .map_err(|e| Error::input(format!("{}: run {name}: {}", self.source.display(), e.message)))?;
        Ok(RunEntry {
            index,
            name,
            point,
            replica,
            seed,
            labels,
            values,
            scene_crc32: crc32fast::hash(scene_text.as_bytes()),
            scene_text,
        })
    }

    /// Every run, by index.
    pub fn expand(&self) -> Result<Vec<RunEntry>> {
        (0..self.n_runs()).map(|i| self.run_entry(i)).collect()
    }

    /// The manifest of these runs.
    pub fn manifest(&self, runs: &[RunEntry]) -> Manifest {
        Manifest {
            grid: self.grid_name(),
            description: self.description.clone(),
            sweep_seed: self.sweep_seed,
            seeds: self.seeds,
            shared_seeds: self.shared_seeds,
            axes: self
                .axes
                .iter()
                .map(|a| AxisRecord {
                    name: a.name.clone(),
                    keys: a.keys.clone(),
                    labels: a.entries.iter().map(|e| e.label.clone()).collect(),
                })
                .collect(),
            runs: runs
                .iter()
                .map(|r| RunEntry {
                    scene_text: String::new(),
                    ..r.clone()
                })
                .collect(),
        }
    }
}

/// `points/NAME.toml`: the scene of a run, relative to the sweep directory
/// (also the scene's `source` in the run's checkpoint and summary).
pub fn point_scene_path(name: &str) -> PathBuf {
    Path::new("points").join(format!("{name}.toml"))
}

/// `runs/NAME`: the run's output directory, relative to the sweep directory.
pub fn run_dir(name: &str) -> PathBuf {
    Path::new("runs").join(name)
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` unless it already holds them: a uniquely named
/// temporary file renamed over it, so that concurrent array tasks writing
/// the same content never see a partial file.
fn write_same(path: &Path, bytes: &[u8]) -> Result<()> {
    if std::fs::read(path).is_ok_and(|b| b == bytes) {
        return Ok(());
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(
        ".{name}.{}.{}.tmp",
        std::process::id(),
        TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, "create", &e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, "write", &e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, "sync", &e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "replace", &e))
}

/// Creates (or checks) the sweep directory: `sweep.json`, `sweep.toml` (a
/// copy of the grid), `inputs/` (copies of the `mesh.input` files),
/// `points/*.toml`, `runs/`. An existing directory must hold the same
/// expansion.
pub fn prepare(dir: &Path, grid: &Grid, runs: &[RunEntry]) -> Result<Manifest> {
    let manifest = grid.manifest(runs);
    let json = serde_json::to_string_pretty(&manifest).map_err(|e| Error::runtime(format!("sweep.json: {e}")))?;
    let mp = dir.join("sweep.json");
    let same_grid = || -> Result<()> {
        if Manifest::read(dir)? != manifest {
            return Err(Error::input(format!(
                "{}: this directory holds a sweep of another grid (axes, values, seeds or base scene differ from {}; allowed: the same grid, or a new -o DIR)",
                dir.display(),
                grid.source.display()
            )));
        }
        Ok(())
    };
    // Another array task may rename its manifest into place between the
    // two looks below; a listing that shows it is the first case again.
    let listed_manifest = || {
        std::fs::read_dir(dir)
            .map(|r| r.filter_map(|e| e.ok()).any(|e| e.file_name() == "sweep.json"))
            .unwrap_or(false)
    };
    if mp.exists() {
        same_grid()?;
    } else if dir.exists() && !dir.is_dir() {
        return Err(Error::input(format!(
            "{}: output path exists and is not a directory",
            dir.display()
        )));
    } else if dir.is_dir()
        && std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, "list", &e))?
            .filter_map(|e| e.ok())
            // another array task's manifest being written (see below)
            .any(|e| !e.file_name().to_string_lossy().starts_with(".sweep.json."))
    {
        if listed_manifest() {
            same_grid()?;
        } else {
            return Err(Error::input(format!(
            "{}: output directory already exists and is not a sweep directory (allowed: a new or empty directory, or one written by `minicell sweep` from the same grid)",
            dir.display()
        )));
        }
    }
    // The manifest first: a concurrent array task then finds either an empty
    // directory or the manifest, never a half-written sweep without one.
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "create", &e))?;
    write_same(&mp, json.as_bytes())?;
    for d in ["points", "runs"] {
        let p = dir.join(d);
        std::fs::create_dir_all(&p).map_err(|e| Error::io(&p, "create", &e))?;
    }
    if !grid.inputs.is_empty() {
        let p = dir.join(INPUTS_DIR);
        std::fs::create_dir_all(&p).map_err(|e| Error::io(&p, "create", &e))?;
        for f in &grid.inputs {
            let bytes = std::fs::read(&f.source).map_err(|e| Error::io(&f.source, "read the mesh.input file", &e))?;
            write_same(&p.join(&f.name), &bytes)?;
        }
    }
    for r in runs {
        let p = dir.join(point_scene_path(&r.name));
        if let Ok(have) = std::fs::read_to_string(&p) {
            if have != r.scene_text {
                return Err(Error::input(format!(
                    "{}: differs from the scene the grid gives for this run (edited by hand?); restore it or use a new -o DIR",
                    p.display()
                )));
            }
        } else {
            write_same(&p, r.scene_text.as_bytes())?;
        }
    }
    if let Ok(text) = std::fs::read(&grid.source) {
        write_same(&dir.join("sweep.toml"), &text)?;
    }
    Ok(manifest)
}

// ---------------------------------------------------------------------------
// running
// ---------------------------------------------------------------------------

/// Options of a local sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Parallel runs (rayon threads); 0 = the available parallelism.
    pub jobs: usize,
    /// Stop every run (with a checkpoint) once it has done this many sweeps.
    pub stop_after: Option<u64>,
    /// Check every invariant at every frame.
    pub check_invariants: bool,
    /// No progress bars and no per-run lines.
    pub quiet: bool,
}

/// What happened to one run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Already finished; skipped.
    Skipped,
    /// Started afresh and ended so.
    Ran(RunEnd),
    /// Continued from its checkpoint and ended so.
    Resumed(RunEnd),
}

/// The result of a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepReport {
    /// Runs considered.
    pub selected: usize,
    /// Runs already finished before this call.
    pub skipped: usize,
    /// Runs that finished in this call.
    pub finished: usize,
    /// Runs continued from a checkpoint.
    pub resumed: usize,
    /// Runs stopped by `--stop-after` or Ctrl-C (or not started after Ctrl-C).
    pub unfinished: usize,
    /// Failed runs: name and message (also in `runs/NAME/error.txt`).
    pub failed: Vec<(String, String)>,
    /// Ctrl-C was pressed.
    pub interrupted: bool,
    /// Wall time of the call.
    pub wall_time_s: f64,
}

fn summary_status(out: &Path) -> Option<String> {
    let text = std::fs::read_to_string(out.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("status")?.as_str().map(str::to_string)
}

/// Runs (or skips, or resumes) one run of a prepared sweep directory.
pub fn run_one(dir: &Path, r: &RunEntry, opts: &RunOptions) -> Result<Outcome> {
    let out = dir.join(run_dir(&r.name));
    let err_file = out.join("error.txt");
    let result = (|| {
        if summary_status(&out).as_deref() == Some("finished") {
            return Ok(Outcome::Skipped);
        }
        if out.join("checkpoint").exists() {
            let have = std::fs::read_to_string(out.join("scene.toml")).unwrap_or_default();
            if have != r.scene_text {
                return Err(Error::input(format!(
                    "{}: holds a run of another scene than {} (allowed: the run the grid gives)",
                    out.display(),
                    point_scene_path(&r.name).display()
                )));
            }
            return run::resume(&out, opts).map(Outcome::Resumed);
        }
        // The sweep's own record of an earlier failure goes before the run
        // starts again (it is not the run's file, so --force keeps it).
        if err_file.exists() {
            std::fs::remove_file(&err_file).map_err(|e| Error::io(&err_file, "remove", &e))?;
        }
        let mut o = opts.clone();
        o.force = true;
        run::run_text_in(dir, &point_scene_path(&r.name), &r.scene_text, &out, &o).map(Outcome::Ran)
    })();
    match &result {
        Err(e) => {
            if out.is_dir() {
                let _ = std::fs::write(&err_file, format!("{e}\n"));
            }
        }
        Ok(_) => {
            if err_file.exists() {
                let _ = std::fs::remove_file(&err_file);
            }
        }
    }
    result
}

fn run_options(opts: &SweepOptions) -> RunOptions {
    RunOptions {
        force: false,
        check_invariants: opts.check_invariants,
        stop_after: opts.stop_after,
        quiet: true,
        progress: None,
        label: None,
        threads: None,
    }
}

/// Runs one run in the foreground (`--task-index`), with the run's own
/// progress bar unless `quiet`.
pub fn run_task(dir: &Path, r: &RunEntry, opts: &SweepOptions) -> Result<Outcome> {
    let mut o = run_options(opts);
    o.quiet = opts.quiet;
    run_one(dir, r, &o)
}

/// Runs the selected runs in parallel on `opts.jobs` threads, one run per
/// task, with an overall progress bar and one bar per running run.
pub fn run_all(dir: &Path, runs: &[RunEntry], opts: &SweepOptions) -> Result<SweepReport> {
    let started = Instant::now();
    let jobs = if opts.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        opts.jobs
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("minicell-sweep-{i}"))
        .build()
        .map_err(|e| Error::runtime(format!("cannot start {jobs} worker threads: {e}")))?;
    let multi = if opts.quiet {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    } else {
        MultiProgress::with_draw_target(ProgressDrawTarget::stderr_with_hz(4))
    };
    let lines = !opts.quiet && multi.is_hidden();
    let total = multi.add(ProgressBar::new(runs.len() as u64));
    total.set_style(
        ProgressStyle::with_template(
            "{prefix:.bold} [{elapsed_precise}] {wide_bar} {pos}/{len} runs  ETA {eta}  {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    total.set_prefix(format!("sweep ({jobs} jobs)"));
    let bar_style = ProgressStyle::with_template("  {prefix} {bar:30} {pos}/{len} sweeps {per_sec}  {msg}")
        .expect("valid template")
        .progress_chars("=> ");
    let done = AtomicUsize::new(0);
    let results: Vec<(usize, Result<Outcome>, Duration)> = pool.install(|| {
        runs.par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(k, r)| {
                let t0 = Instant::now();
                if INTERRUPTED.load(Ordering::SeqCst) {
                    return (k, Ok(Outcome::Ran(RunEnd::Interrupted(0))), Duration::ZERO);
                }
                let bar = if opts.quiet {
                    ProgressBar::hidden()
                } else {
                    let b = multi.insert_before(&total, ProgressBar::new(0));
                    b.set_style(bar_style.clone());
                    b.set_prefix(r.name.clone());
                    b
                };
                let mut o = run_options(opts);
                o.quiet = opts.quiet;
                o.progress = Some(bar.clone());
                o.label = Some(r.name.clone());
                let res = run_one(dir, r, &o);
                bar.finish_and_clear();
                multi.remove(&bar);
                total.inc(1);
                let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                let dt = t0.elapsed();
                let what = match &res {
                    Ok(Outcome::Skipped) => "already finished".to_string(),
                    Ok(Outcome::Ran(e) | Outcome::Resumed(e)) => match e {
                        RunEnd::Finished => format!("finished in {:.1} s", dt.as_secs_f64()),
                        RunEnd::Stopped(s) => format!("stopped after {s} sweeps"),
                        RunEnd::Interrupted(s) => format!("interrupted after {s} sweeps"),
                    },
                    Err(e) => format!("FAILED: {e}"),
                };
                if lines || (res.is_err() && !opts.quiet) {
                    eprintln!("minicell: [{n}/{}] {}: {what}", runs.len(), r.name);
                } else if res.is_err() {
                    multi.suspend(|| eprintln!("minicell: {}: {what}", r.name));
                }
                (k, res, dt)
            })
            .collect()
    });
    total.finish_and_clear();
    let mut rep = SweepReport {
        selected: runs.len(),
        interrupted: INTERRUPTED.load(Ordering::SeqCst),
        ..Default::default()
    };
    for (k, res, _) in results {
        match res {
            Ok(Outcome::Skipped) => rep.skipped += 1,
            Ok(o @ (Outcome::Ran(_) | Outcome::Resumed(_))) => {
                let (Outcome::Ran(e) | Outcome::Resumed(e)) = o else {
                    unreachable!()
                };
                if matches!(o, Outcome::Resumed(_)) {
                    rep.resumed += 1;
                }
                if e == RunEnd::Finished {
                    rep.finished += 1;
                } else {
                    rep.unfinished += 1;
                }
            }
            Err(e) => rep.failed.push((runs[k].name.clone(), e.message)),
        }
    }
    rep.wall_time_s = started.elapsed().as_secs_f64();
    Ok(rep)
}

// ---------------------------------------------------------------------------
// SLURM
// ---------------------------------------------------------------------------

/// `#SBATCH` settings of `--slurm`.
#[derive(Clone, Debug, Default)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (e.g. `24:00:00`).
    pub time: Option<String>,
    /// `--mem` (e.g. `2G`).
    pub mem: Option<String>,
    /// `--cpus-per-task` (default 1: a run is single-threaded).
    pub cpus: Option<u32>,
    /// The `minicell` binary the array tasks run (default: the running one).
    pub binary: Option<PathBuf>,
}

/// Seconds before the time limit at which SLURM sends SIGTERM to an array
/// task (`#SBATCH --signal=B:TERM@…`), so that the run can stop with a checkpoint.
pub const SLURM_SIGNAL_LEAD_S: u32 = 120;

/// Quotes `s` for a POSIX shell.
pub fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// `grid/NAME.toml` inside the sweep directory: the self-contained copy of
/// the grid that the SLURM array tasks read (NAME = the grid's file name, which
/// the point scenes and `sweep.json` record).
pub fn slurm_grid_path(grid: &Grid) -> PathBuf {
    Path::new("grid").join(grid.grid_name())
}

/// The grid file with its base scene inlined: `base` becomes the resolved
/// `[base]` table (a base scene file read in, the grid's `[set]` applied),
/// and every `mesh.input` of the base or an axis names the sweep directory's
/// copy of the file, so the copy refers to no file outside the sweep
/// directory and expands to exactly the runs of the original.
pub fn self_contained_grid(grid: &Grid) -> Result<String> {
    let text = std::fs::read_to_string(&grid.source).map_err(|e| Error::io(&grid.source, "read the grid file", &e))?;
    let mut t: toml::Table = toml::from_str(&text).map_err(|e| scene::toml_error(&grid.source, &text, &e))?;
    // The copy lives in DIR/grid/, a sibling of DIR/points/: it names the
    // sweep directory's copies of the mesh.input files as the point scenes do.
    let dir = grid_dir(&grid.source);
    let to_copy = |p: &mut String| {
        let abs = absolute_input(p, &dir);
        if let Some(f) = grid.inputs.iter().find(|f| f.source.as_os_str() == abs.as_str()) {
            *p = f.scene_path();
        }
    };
    let mut base = grid.base.clone();
    if let Some(p) = mesh_input_mut(&mut base) {
        to_copy(p);
    }
    if let Some(toml::Value::Array(axes)) = t.get_mut("axis") {
        for (a, parsed) in axes.iter_mut().filter_map(toml::Value::as_table_mut).zip(&grid.axes) {
            let values = if a.get("key").and_then(toml::Value::as_str) == Some("mesh.input") {
                a.get_mut("values")
            } else {
                a.get_mut("set")
                    .and_then(toml::Value::as_table_mut)
                    .and_then(|set| set.get_mut("mesh.input"))
            };
            let Some(values) = values.and_then(toml::Value::as_array_mut) else {
                continue;
            };
            for v in values.iter_mut() {
                if let toml::Value::String(p) = v {
                    to_copy(p);
                }
            }
            // the labels (and so the run names) stay those of the original paths
            let labels = parsed.entries.iter().map(|e| toml::Value::String(e.label.clone()));
            a.insert("labels".into(), toml::Value::Array(labels.collect()));
        }
    }
    t.insert("base".into(), toml::Value::Table(base));
    t.remove("set");
    let body = toml::to_string(&t)
        .map_err(|e| Error::runtime(format!("{}: cannot write the grid's copy: {e}", grid.source.display())))?;
    Ok(format!(
        "# Copy of {} written by `minicell sweep --slurm`, with the base scene inlined:\n# the SLURM array tasks read this file and no other scene file.\n{body}",
        grid.source.display()
    ))
}

/// The `sbatch` job-array script: one array task per run, task `i` running
/// `minicell sweep GRID -o . --task-index i` in the sweep directory, with
/// `grid` (the self-contained copy, relative to the sweep directory) and
/// `exe` (absolute; `exe_from_option`: it was given with `--binary`).
/// `dir` only appears in the comments: every path the script uses is
/// relative to the sweep directory, so the directory can be moved or copied.
pub fn slurm_script(
    exe: &Path,
    exe_from_option: bool,
    grid: &Path,
    dir: &Path,
    n_runs: usize,
    name: &str,
    s: &SlurmOptions,
) -> String {
    let mut out = String::new();
    let w = &mut out;
    let _ = writeln!(w, "#!/bin/bash");
    let _ = writeln!(
        w,
        "# minicell sweep as a SLURM job array: one array task per run (point x seed), {n_runs} in all."
    );
    let _ = writeln!(w, "# Written by `minicell sweep --slurm` in {}.", dir.display());
    let _ = writeln!(
        w,
        "# Submit from the sweep directory (it is self-contained: copy it anywhere first if you like):"
    );
    let _ = writeln!(
        w,
        "#   cd {} && sbatch sweep.sbatch",
        shell_quote(&dir.to_string_lossy())
    );
    let _ = writeln!(
        w,
        "# Every path below is relative to that directory; the grid is its own copy, {}.",
        grid.display()
    );
    let _ = writeln!(
        w,
        "# The binary is {} ({}); to use another one:",
        exe.display(),
        if exe_from_option {
            "given with --binary"
        } else {
            "the minicell that wrote this file; choose another with --binary PATH"
        }
    );
    let _ = writeln!(w, "#   sbatch --export=ALL,MINICELL=/path/to/minicell sweep.sbatch");
    let _ = writeln!(
        w,
        "# Array task i runs exactly run i (runs/i_*); submitting again skips finished runs and"
    );
    let _ = writeln!(
        w,
        "# resumes interrupted ones from their checkpoints. SIGTERM comes {SLURM_SIGNAL_LEAD_S} s before the time"
    );
    let _ = writeln!(
        w,
        "# limit, so a run stops with a checkpoint; logs are appended to, so a requeued task keeps its log."
    );
    let _ = writeln!(w, "# Collect with: minicell collect DIR");
    let _ = writeln!(w, "#SBATCH --job-name={}", file_safe(&format!("minicell-{name}")));
    let _ = writeln!(w, "#SBATCH --array=0-{}", n_runs.saturating_sub(1));
    let _ = writeln!(w, "#SBATCH --output=logs/%A_%a.out");
    let _ = writeln!(w, "#SBATCH --open-mode=append");
    let _ = writeln!(w, "#SBATCH --signal=B:TERM@{SLURM_SIGNAL_LEAD_S}");
    let _ = writeln!(w, "#SBATCH --ntasks=1");
    let _ = writeln!(w, "#SBATCH --cpus-per-task={}", s.cpus.unwrap_or(1));
    if let Some(p) = &s.partition {
        let _ = writeln!(w, "#SBATCH --partition={p}");
    }
    if let Some(t) = &s.time {
        let _ = writeln!(w, "#SBATCH --time={t}");
    }
    if let Some(m) = &s.mem {
        let _ = writeln!(w, "#SBATCH --mem={m}");
    }
    let _ = writeln!(w, "set -euo pipefail");
    // sbatch starts the script in the submission directory; run by hand,
    // the script finds the directory from its own path.
    let _ = writeln!(w, "cd \"${{SLURM_SUBMIT_DIR:-$(dirname \"$0\")}}\"");
    let _ = writeln!(
        w,
        "if [ ! -f sweep.json ] || [ ! -f {g} ]; then\n  echo \"minicell: $(pwd) is not the sweep directory (no sweep.json or {g}); submit from it: cd DIR && sbatch sweep.sbatch\" >&2\n  exit 2\nfi",
        g = shell_quote(&grid.to_string_lossy())
    );
    let _ = writeln!(w, "BINARY={}", shell_quote(&exe.to_string_lossy()));
    let _ = writeln!(w, "MINICELL=\"${{MINICELL:-$BINARY}}\"");
    // `exec`: the batch shell becomes minicell, so `--signal=B:TERM` reaches it.
    let _ = writeln!(
        w,
        "exec \"$MINICELL\" sweep {} -o . --task-index \"${{SLURM_ARRAY_TASK_ID}}\" --quiet",
        shell_quote(&grid.to_string_lossy())
    );
    out
}

/// Writes `DIR/sweep.sbatch`, the grid's self-contained copy
/// ([`slurm_grid_path`]) and creates `DIR/logs/`; returns the script's path.
/// `exe` is the running binary, used unless `s.binary` names another.
pub fn write_slurm(exe: &Path, grid: &Grid, dir: &Path, s: &SlurmOptions) -> Result<PathBuf> {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let ddir = abs(dir);
    let logs = ddir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| Error::io(&logs, "create", &e))?;
    let rel = slurm_grid_path(grid);
    let gp = ddir.join(&rel);
    if let Some(parent) = gp.parent() {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, "create", &e))?;
    }
    let copy = self_contained_grid(grid)?;
    // the copy must expand to the very runs of the directory
    let check = parse_grid(&gp, &copy)?.expand()?;
    let want = grid.expand()?;
    if check
        .iter()
        .map(|r| &r.scene_text)
        .ne(want.iter().map(|r| &r.scene_text))
    {
        return Err(Error::runtime(format!(
            "{}: the self-contained copy of {} expands to other scenes than the grid itself",
            gp.display(),
            grid.source.display()
        )));
    }
    write_same(&gp, copy.as_bytes())?;
    let (exe, given) = match &s.binary {
        Some(b) => (abs(b), true),
        None => (abs(exe), false),
    };
    let name = grid
        .source
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    let text = slurm_script(&exe, given, &rel, &ddir, grid.n_runs(), &name, s);
    let p = ddir.join("sweep.sbatch");
    write_same(&p, text.as_bytes())?;
    Ok(p)
}

/// The report of `minicell check GRID`: every run's scene is validated like
/// `minicell check SCENE` (mesh, proteins, terms); lists the runs.
pub fn check_grid(path: &Path) -> Result<String> {
    let grid = load_grid(path)?;
    let runs = grid.expand()?;
    // the replicas of a point differ only by their seed: check replica 0 of every point
    for r in runs.iter().filter(|r| r.replica == 0) {
        let local = grid.run_entry_reading(r.index, false)?;
        crate::check::check_text(&point_scene_path(&r.name), &local.scene_text).map_err(|e| Error {
            kind: e.kind,
            message: format!("{}: run {}: {}", path.display(), r.name, e.message),
        })?;
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "grid {} is valid: {} runs = {} points x {} seeds{}",
        path.display(),
        runs.len(),
        grid.n_points(),
        grid.seeds,
        if grid.shared_seeds { " (shared seeds)" } else { "" }
    );
    if !grid.description.is_empty() {
        let _ = writeln!(out, "  {}", grid.description);
    }
    for a in &grid.axes {
        let labels: Vec<&str> = a.entries.iter().map(|e| e.label.as_str()).collect();
        let _ = writeln!(out, "axis {} ({}): {}", a.name, a.keys.join(", "), labels.join(" | "));
    }
    for r in &runs {
        let _ = writeln!(out, "  {}  seed {}", r.name, r.seed);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRID: &str = r#"
seed = 9
seeds = 2
[base]
seed = 1
description = "tiny"
[base.mesh]
nshell = 3
[base.proteins]
count = 4
[base.physics]
bending_rigidity = 20.0
[base.run]
frame_sweeps = 5
[[base.stage]]
sweeps = 5
[[base.stage]]
sweeps = 5
[[axis]]
key = "physics.adhesion_strength"
values = [0.5, 1.0]
[[axis]]
key = "stage[1].physics.shear_rate"
range = { from = 0.0, to = 0.3, count = 4 }
[[axis]]
name = "row"
labels = ["a", "b"]
[axis.set]
"proteins.density" = [0.0, 0.1]
"physics.active_force" = [0.0, 0.5]
"#;

    fn grid() -> Grid {
        parse_grid(Path::new("g.toml"), GRID).unwrap()
    }

    #[test]
    fn expansion_order_names_and_seeds() {
        let g = grid();
        assert_eq!((g.n_points(), g.n_runs()), (16, 32));
        assert_eq!(g.axes[1].name, "shear_rate");
        let labels: Vec<_> = g.axes[1].entries.iter().map(|e| e.label.clone()).collect();
        assert_eq!(labels, ["0", "0.1", "0.2", "0.3"], "ranges are tidied to 12 digits");
        let runs = g.expand().unwrap();
        assert_eq!(runs[7].name, "0007_adhesion_strength=0.5_shear_rate=0.1_row=b_seed=1");
        assert_eq!(runs[31].name, "0031_adhesion_strength=1_shear_rate=0.3_row=b_seed=1");
        assert_eq!((runs[7].point, runs[7].replica), (3, 1));
        // seeds: SplitMix64 of sweep seed ^ index·golden, 63 bits, all distinct
        assert_eq!(runs[7].seed, derive_seed(9, 7));
        assert_eq!(
            derive_seed(9, 7),
            splitmix64(9 ^ 7u64.wrapping_mul(GOLDEN)) & (i64::MAX as u64)
        );
        let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), 32);
        // the scene: keys set, density replaces count, nested stage key, seed
        let sc = scene::parse(Path::new("p.toml"), &runs[7].scene_text).unwrap();
        assert_eq!(sc.seed, runs[7].seed);
        assert_eq!(sc.stages[0].physics.adhesion_strength, 0.5);
        assert_eq!(sc.stages[1].physics.shear_rate, 0.1);
        assert_eq!(sc.stages[0].physics.shear_rate, 0.0);
        assert_eq!(sc.stages[1].physics.active_force, 0.5);
        // density 0.1 of N = 47 replaces the base's count = 4
        assert_eq!(sc.proteins, scene::ProteinSource::Random { count: 5, c0: 1.0 });
        assert!(sc
            .description
            .contains("adhesion_strength = 0.5, shear_rate = 0.1, row = b, replica 1"));
        // one run alone equals the same run of the full expansion
        assert_eq!(g.run_entry(7).unwrap(), runs[7]);
        assert!(g.run_entry(32).unwrap_err().message.contains("allowed: 0 ..= 31"));
    }

    #[test]
    fn shared_seeds_follow_the_replica() {
        let g = parse_grid(
            Path::new("g.toml"),
            &GRID.replace("seeds = 2", "seeds = 2\nshared_seeds = true"),
        )
        .unwrap();
        let runs = g.expand().unwrap();
        assert_eq!(runs[0].seed, runs[2].seed);
        assert_ne!(runs[0].seed, runs[1].seed);
        assert_eq!(runs[1].seed, derive_seed(9, 1));
    }

    #[test]
    fn key_paths() {
        assert_eq!(
            parse_key("stage[1].physics.shear_rate").unwrap(),
            parse_key("stage.1.physics.shear_rate").unwrap()
        );
        assert!(parse_key("").is_none() && parse_key("a..b").is_none() && parse_key("1.a").is_none());
        assert!(parse_key("a[x]").is_none() && parse_key("a b").is_none());
        let mut t: toml::Table = toml::from_str("[[stage]]\nsweeps = 1\n").unwrap();
        let e = set_path(&mut t, &parse_key("stage[2].sweeps").unwrap(), 3.into()).unwrap_err();
        assert!(e.contains("out of range"), "{e}");
        set_path(&mut t, &parse_key("stage[0].physics.shear_rate").unwrap(), 0.5.into()).unwrap();
        assert_eq!(t["stage"][0]["physics"]["shear_rate"].as_float(), Some(0.5));
    }

    #[test]
    fn ranges() {
        let r = |s: &str| {
            let v: toml::Table = toml::from_str(&format!("r = {s}")).unwrap();
            let spec: RangeSpec = v["r"].clone().try_into().unwrap();
            expand_range(&spec).map(|v| v.iter().map(value_label).collect::<Vec<_>>())
        };
        assert_eq!(r("{ from = 0, to = 100, step = 50 }").unwrap(), ["0", "50", "100"]);
        assert_eq!(
            r("{ from = 0.0, to = 0.012, count = 4 }").unwrap(),
            ["0", "0.004", "0.008", "0.012"]
        );
        assert_eq!(
            r("{ from = 0.1, to = 0.3, step = 0.1 }").unwrap(),
            ["0.1", "0.2", "0.3"]
        );
        assert_eq!(r("{ from = 0, to = 100, count = 3 }").unwrap(), ["0", "50", "100"]);
        assert!(r("{ from = 0, to = 1 }").is_err());
        assert!(r("{ from = 1, to = 0, step = 1 }").is_err());
    }

    #[test]
    fn bad_grids_name_the_axis() {
        for (patch, want) in [
            (
                "key = \"physics.adhesion_strength\"\nname = \"e\"\nvalues = [1.0]",
                "key physics.adhesion_strength is already set",
            ),
            ("key = \"seed\"\nvalues = [1]", "the seed is set by the sweep"),
            (
                "key = \"physics.adhesion_strength\"\nvalues = [1.0]",
                "name `adhesion_strength` is taken",
            ),
            ("key = \"physics.bogus\"\nvalues = [1]", "unknown field"),
            (
                "key = \"physics.bending_rigidity\"\nvalues = [-1.0]",
                "physics.bending_rigidity = -1 is out of range",
            ),
            ("key = \"stage[5].sweeps\"\nvalues = [1]", "index 5 is out of range"),
            ("key = \"physics.kappa\"\nvalues = []", "no values"),
            (
                "name = \"x\"\nlabels = [\"a\"]\n[axis.set]\n\"physics.kappa\" = [1.0, 2.0]",
                "1 labels for 2 values",
            ),
        ] {
            let text = format!("{GRID}\n[[axis]]\n{patch}\n");
            let e = parse_grid(Path::new("g.toml"), &text)
                .and_then(|g| g.expand())
                .unwrap_err();
            assert!(e.message.contains(want), "{want}: {}", e.message);
            assert!(e.message.starts_with("g.toml"), "{}", e.message);
        }
    }

    #[test]
    fn slurm_script_maps_the_array_to_task_indices() {
        let opts = SlurmOptions {
            partition: Some("short".into()),
            time: Some("02:00:00".into()),
            mem: Some("1G".into()),
            cpus: None,
            binary: None,
        };
        let s = slurm_script(
            Path::new("/opt/bin/mini'cell"),
            false,
            Path::new("grid/grid.toml"),
            Path::new("/scratch/u/out"),
            32,
            "grid",
            &opts,
        );
        assert!(s.starts_with("#!/bin/bash\n"));
        assert!(s.ends_with("--quiet\n"), "no final newline");
        for line in [
            "#SBATCH --array=0-31\n",
            "#SBATCH --partition=short\n",
            "#SBATCH --time=02:00:00\n",
            "#SBATCH --mem=1G\n",
            "#SBATCH --cpus-per-task=1\n",
            "#SBATCH --output=logs/%A_%a.out\n",
            "#SBATCH --open-mode=append\n",
            "#SBATCH --signal=B:TERM@120\n",
            "# The binary is /opt/bin/mini'cell (the minicell that wrote this file; choose another with --binary PATH)",
            "BINARY='/opt/bin/mini'\\''cell'\nMINICELL=\"${MINICELL:-$BINARY}\"\n",
            "exec \"$MINICELL\" sweep 'grid/grid.toml' -o . --task-index \"${SLURM_ARRAY_TASK_ID}\" --quiet\n",
        ] {
            assert!(s.contains(line), "missing {line:?} in\n{s}");
        }
        // no absolute path outside the comments and the default binary
        for l in s.lines().filter(|l| !l.starts_with('#') && !l.starts_with("BINARY=")) {
            assert!(!l.contains("/scratch") && !l.contains("/opt"), "absolute path in {l:?}");
        }
        // every #SBATCH line precedes the first command (sbatch stops reading them there)
        let first_cmd = s.find("set -euo").unwrap();
        assert!(s.rfind("#SBATCH").unwrap() < first_cmd);
        let given = slurm_script(
            Path::new("/x/minicell"),
            true,
            Path::new("grid/g.toml"),
            Path::new("/d"),
            1,
            "g",
            &opts,
        );
        assert!(given.contains("(given with --binary)"), "{given}");
        assert!(given.contains("#SBATCH --array=0-0\n"));
    }

    #[test]
    fn the_grid_copy_is_self_contained_and_expands_to_the_same_runs() {
        let t = tempfile::tempdir().unwrap();
        let scenes = t.path().join("scenes");
        std::fs::create_dir_all(&scenes).unwrap();
        std::fs::write(
            scenes.join("base.toml"),
            "seed = 3\n[mesh]\nnshell = 3\n[proteins]\ncount = 4\n[physics]\nbending_rigidity = 20.0\n[run]\nframe_sweeps = 5\n[[stage]]\nsweeps = 5\n",
        )
        .unwrap();
        let gp = t.path().join("g.toml");
        std::fs::write(
            &gp,
            "seed = 5\nseeds = 2\nbase = \"scenes/base.toml\"\n[set]\n\"physics.binding_energy\" = 0.5\n[[axis]]\nkey = \"physics.adhesion_strength\"\nrange = { from = 0.0, to = 1.0, count = 3 }\n",
        )
        .unwrap();
        let g = load_grid(&gp).unwrap();
        let copy = self_contained_grid(&g).unwrap();
        assert!(
            !copy.contains("scenes/base.toml\"") && !copy.contains("[set]"),
            "{copy}"
        );
        let out = t.path().join("moved").join("grid").join("g.toml");
        std::fs::create_dir_all(out.parent().unwrap()).unwrap();
        std::fs::write(&out, &copy).unwrap();
        // the base scene file gone: the copy still expands to the same runs
        std::fs::remove_dir_all(&scenes).unwrap();
        let back = load_grid(&out).unwrap();
        let (a, b) = (g.expand().unwrap(), back.expand().unwrap());
        assert_eq!(a.len(), 6);
        assert_eq!(a, b);
        assert_eq!(g.manifest(&a), back.manifest(&b), "sweep.json would refuse the copy");
        assert!(a[0].scene_text.contains("binding_energy = 0.5"));
    }
}
