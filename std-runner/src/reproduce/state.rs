//! What a campaign's committed state keeps of a run's time series, and how
//! it is read back.
//!
//! The state is committed to git once per stretch, and every stretch of a
//! long run adds a segment: at full precision and with every column, the
//! polar group alone would outgrow the ~30 MB the state may take. So a
//! segment keeps
//!
//! - every column but the ones in [`DROPPED_COLUMNS`] (diagnostics no
//!   criterion, plot or stability check of the campaign reads, or values that
//!   follow from the ones kept), and
//! - every non-integer number as the shortest text that reads back as the
//!   same single-precision value (as the state's snapshots keep positions):
//!   7 significant digits, far below the seed scatter of every criterion.
//!
//! Integer columns stay as they are, and so does a number single precision
//! cannot hold (out of its range), so nothing turns into a different value
//! silently. Segments written by older builds (every column, full
//! precision) are thinned the same way when read ([`join_segments`]), so an
//! analysis never depends on which build wrote which stretch, and
//! `minicell campaign GROUP --stage compact` rewrites them thinned in place
//! ([`compact`]).
//!
//! The checkpoints are untouched by all this: a run continues bit for bit.

use std::path::{Path, PathBuf};

use crate::checkpoint;
use crate::error::{Error, Result};

/// Columns of `observables.csv` a segment leaves out: the total active
/// force's z part, the shear force diagnostics, signed φ (φ and the polarity
/// angle are kept), H = C/2, the conservative total, the adhered triangles'
/// area, the exchange acceptance (the campaign's runs have no exchange
/// move), the reduced volume (area and volume are kept), the lowest vertex
/// and the accumulated work. All are non-integer, so a rebuilt file can
/// mark them as not recorded (NaN) and still parse.
pub const DROPPED_COLUMNS: &[&str] = &[
    "fact_z",
    "fsh_x",
    "fsh_y",
    "fsh_z",
    "fsh_node_max",
    "phi_signed",
    "h_avg_pro",
    "w_conservative",
    "adhered_triangle_area",
    "acc_exchange",
    "reduced_volume",
    "min_z",
    "work_sum",
];

/// The two time series a state keeps per run, as segments
/// (`SERIES/NNNN.csv.gz`) of the run's `SERIES.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Series {
    /// `observables.csv`: every run.
    Observables,
    /// `clusters.csv`: the runs whose analysis reads their clusters.
    Clusters,
}

impl Series {
    /// Both.
    pub const ALL: [Series; 2] = [Series::Observables, Series::Clusters];

    /// The series' folder in a run's state, and its file's stem in a run
    /// directory.
    pub fn name(self) -> &'static str {
        match self {
            Series::Observables => "observables",
            Series::Clusters => "clusters",
        }
    }

    /// The columns its segments leave out.
    pub fn dropped(self) -> &'static [&'static str] {
        match self {
            Series::Observables => DROPPED_COLUMNS,
            Series::Clusters => &[],
        }
    }
}

/// The version of the state's layout this build writes; it reads every
/// version up to it. 1: every column at full precision; 2: thinned
/// segments ([`thin_csv`]) and, where the analysis reads them, cluster
/// segments.
pub const STATE_FORMAT: u32 = 2;

/// The CSV header this build writes for rows of `T` (`observables.csv`,
/// `clusters.csv`): the names of its fields, in order.
pub fn columns_of<T: serde::Serialize + Default>() -> Result<Vec<String>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(T::default())
        .map_err(|e| Error::runtime(format!("CSV header: {e}")))?;
    let bytes = w.into_inner().map_err(|e| Error::runtime(format!("CSV header: {e}")))?;
    let text = String::from_utf8_lossy(&bytes);
    Ok(text
        .lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_string)
        .collect())
}

/// One CSV cell as the state keeps it: an integer (or an empty cell)
/// unchanged; another number as the shortest text that reads back as the
/// same `f32`, unless single precision cannot hold it.
fn thin_cell(cell: &str) -> std::borrow::Cow<'_, str> {
    use std::borrow::Cow;
    if cell.is_empty() || cell.bytes().all(|b| b.is_ascii_digit() || b == b'-') {
        return Cow::Borrowed(cell);
    }
    let Ok(x) = cell.parse::<f64>() else {
        return Cow::Borrowed(cell);
    };
    let y = x as f32;
    let representable = y.is_finite() && (x == 0.0 || y.abs() >= f32::MIN_POSITIVE) || x.is_nan();
    if !representable {
        return Cow::Borrowed(cell);
    }
    // `{}` and `{:e}` both print the shortest digits that read back as `y`
    let (plain, exp) = (format!("{y}"), format!("{y:e}"));
    let short = if exp.len() < plain.len() { exp } else { plain };
    if short.len() >= cell.len() {
        Cow::Borrowed(cell)
    } else {
        Cow::Owned(short)
    }
}

/// A CSV text (header line first) as the state keeps it: the columns of
/// `drop` left out, integers as they are, every other number as the
/// shortest text of the same single-precision value (see the module
/// overview). Thinning a thinned text changes nothing.
pub fn thin_csv(text: &str, drop: &[&str]) -> String {
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        return String::new();
    };
    let keep: Vec<bool> = header.split(',').map(|h| !drop.contains(&h)).collect();
    let mut out = String::with_capacity(text.len() / 2);
    let mut push_row = |line: &str, thin: bool| {
        let mut first = true;
        for (k, cell) in line.split(',').enumerate() {
            if !keep.get(k).copied().unwrap_or(true) {
                continue;
            }
            if !first {
                out.push(',');
            }
            first = false;
            out.push_str(if thin { thin_cell(cell) } else { cell.into() }.as_ref());
        }
        out.push('\n');
    };
    push_row(header, false);
    for l in lines {
        push_row(l, true);
    }
    out
}

/// Joins segments (each a CSV text with its own header) into one CSV under
/// `columns`, each segment thinned first: a column a segment does not have
/// is written as `NaN` (not recorded), a column not in `columns` is left
/// out.
pub fn join_segments(columns: &[String], segments: &[String], drop: &[&str]) -> String {
    let mut out = columns.join(",");
    out.push('\n');
    for seg in segments {
        let thin = thin_csv(seg, drop);
        let mut lines = thin.lines();
        let Some(header) = lines.next() else { continue };
        let names: Vec<&str> = header.split(',').collect();
        let from: Vec<Option<usize>> = columns.iter().map(|c| names.iter().position(|n| n == c)).collect();
        for l in lines {
            let cells: Vec<&str> = l.split(',').collect();
            for (k, f) in from.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                out.push_str(f.and_then(|i| cells.get(i).copied()).unwrap_or("NaN"));
            }
            out.push('\n');
        }
    }
    out
}

/// What [`compact`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Compacted {
    /// Segments rewritten.
    pub rewritten: usize,
    /// Segments already as the state keeps them (left byte for byte).
    pub unchanged: usize,
    /// Their compressed bytes before.
    pub bytes_before: u64,
    /// And after.
    pub bytes_after: u64,
}

/// The segment files of every run of a state directory, in order, each
/// with its series; every run's `run.json` is read (and refused if this
/// build cannot read it) once.
fn segment_files(state: &Path) -> Result<Vec<(PathBuf, Series)>> {
    let mut out = Vec::new();
    let rd = |d: &Path| std::fs::read_dir(d).map_err(|e| Error::io(d, "read", &e));
    for run in rd(state)? {
        let run = run.map_err(|e| Error::io(state, "read", &e))?.path();
        if super::campaign::RunRecord::read(&run.join("run.json"))?.is_none() {
            continue;
        }
        for series in Series::ALL {
            let d = run.join(series.name());
            if !d.is_dir() {
                continue;
            }
            for f in rd(&d)? {
                let p = f.map_err(|e| Error::io(&d, "read", &e))?.path();
                let n = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                if n.ends_with(".csv.gz") && !n.starts_with('.') {
                    out.push((p, series));
                }
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Rewrites every segment of a state directory that an older build wrote
/// (every column, full precision) as this build writes it. Every segment
/// is read and checked first (gzip, UTF-8, a header that starts with
/// `frame,`, beside a `run.json` this build reads), and nothing is written
/// unless all are; then one file at a time, atomically, so that even a
/// killed call leaves every segment either the old or the new file, both
/// readable. Checkpoints, `run.json` and snapshots are not touched; a
/// segment already thinned is left byte for byte, so a second call
/// changes nothing.
pub fn compact(state: &Path) -> Result<Compacted> {
    if !state.is_dir() {
        return Err(Error::input(format!(
            "{}: no campaign state here (allowed: a state directory a campaign wrote)",
            state.display()
        )));
    }
    let mut c = Compacted::default();
    let mut writes = Vec::new();
    for (p, series) in segment_files(state)? {
        let size = std::fs::metadata(&p).map_err(|e| Error::io(&p, "read", &e))?.len();
        let text = String::from_utf8(super::campaign::gunzip(&p)?)
            .map_err(|e| Error::input(format!("{}: not UTF-8 text: {e}", p.display())))?;
        if !text.starts_with("frame,") {
            return Err(Error::input(format!(
                "{}: not a time series segment as minicell writes it (its header starts {:?}; allowed: frame,…); nothing was changed",
                p.display(),
                text.lines().next().unwrap_or("").chars().take(20).collect::<String>()
            )));
        }
        let thin = thin_csv(&text, series.dropped());
        c.bytes_before += size;
        if thin == text {
            c.unchanged += 1;
            c.bytes_after += size;
            continue;
        }
        let new = super::campaign::gzip(thin.as_bytes())?;
        c.rewritten += 1;
        c.bytes_after += new.len() as u64;
        writes.push((p, new));
    }
    for (p, new) in writes {
        checkpoint::write_atomic(&p, &new)?;
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_keep_integers_and_shorten_floats_to_single_precision() {
        assert_eq!(thin_cell("2000"), "2000");
        assert_eq!(thin_cell("-56"), "-56");
        assert_eq!(thin_cell(""), "");
        assert_eq!(thin_cell("2.0452179859950146"), "2.045218");
        assert_eq!(thin_cell("-1.2114753644709708e-12"), "-1.2114754e-12");
        assert_eq!(thin_cell("9.851291461399842e-17"), "9.8512916e-17");
        assert_eq!(thin_cell("0.0"), "0");
        assert_eq!(thin_cell("1.0"), "1");
        assert_eq!(thin_cell("NaN"), "NaN");
        // out of single precision's range: kept, never turned into 0 or inf
        assert_eq!(thin_cell("1e-300"), "1e-300");
        assert_eq!(thin_cell("3.4e300"), "3.4e300");
        // every thinned value reads back as the same f32
        for s in [
            "7387.485120307167",
            "-1545.0",
            "0.011372725178530293",
            "1207.4171784353919",
        ] {
            let t = thin_cell(s);
            assert_eq!(
                t.parse::<f64>().unwrap() as f32,
                s.parse::<f64>().unwrap() as f32,
                "{s}"
            );
            assert!(t.len() <= 12, "{t}");
        }
    }

    #[test]
    fn thinning_drops_columns_keeps_the_rest_and_is_idempotent() {
        let text = "frame,sweep,fsh_x,phi,vcm\n0,0,1.25,0.1234567890123,\n1,2000,3.5,179.99999999999997,0.050687268979696797\n";
        let thin = thin_csv(text, &["fsh_x"]);
        assert_eq!(thin, "frame,sweep,phi,vcm\n0,0,0.12345679,\n1,2000,180,0.05068727\n");
        assert_eq!(thin_csv(&thin, &["fsh_x"]), thin);
    }

    #[test]
    fn compaction_refuses_a_state_with_a_file_it_did_not_write_and_changes_nothing() {
        let t = tempfile::tempdir().unwrap();
        let run = t.path().join("none_seed-0");
        std::fs::create_dir_all(run.join("observables")).unwrap();
        std::fs::write(
            run.join("run.json"),
            r#"{"name":"none_seed-0","sweeps_done":4000,"cap":4000,"status":"finished","saved_sweep":4000,"segments":2,"stretches":[]}"#,
        )
        .unwrap();
        let full = "frame,sweep,fsh_x,phi\n0,0,1.25,0.1234567890123\n1,2000,2.5,10.000000000001\n";
        let seg = run.join("observables/0001.csv.gz");
        std::fs::write(&seg, crate::reproduce::campaign::gzip(full.as_bytes()).unwrap()).unwrap();
        let bogus = run.join("observables/0002.csv.gz");
        std::fs::write(&bogus, crate::reproduce::campaign::gzip(b"my notes\n").unwrap()).unwrap();
        let before = std::fs::read(&seg).unwrap();
        let e = compact(t.path()).unwrap_err().to_string();
        assert!(e.contains("0002.csv.gz") && e.contains("nothing was changed"), "{e}");
        assert_eq!(std::fs::read(&seg).unwrap(), before);
        std::fs::remove_file(&bogus).unwrap();
        let c = compact(t.path()).unwrap();
        assert_eq!((c.rewritten, c.unchanged), (1, 0));
        let text = String::from_utf8(crate::reproduce::campaign::gunzip(&seg).unwrap()).unwrap();
        assert_eq!(text, "frame,sweep,phi\n0,0,0.12345679\n1,2000,10\n");
        // a layout newer than this build's: refused, nothing changed
        std::fs::write(&seg, &before).unwrap();
        let json = std::fs::read_to_string(run.join("run.json"))
            .unwrap()
            .replace('}', r#","format":99}"#);
        std::fs::write(run.join("run.json"), json).unwrap();
        let e = compact(t.path()).unwrap_err().to_string();
        assert!(e.contains("format = 99"), "{e}");
        assert_eq!(std::fs::read(&seg).unwrap(), before);
    }

    #[test]
    fn the_columns_are_the_headers_the_runs_write() {
        let c = columns_of::<crate::observables::Observables>().unwrap();
        assert_eq!(c.len(), 51);
        assert_eq!(&c[..4], ["frame", "stage", "sweep", "time_tau"]);
        for d in DROPPED_COLUMNS {
            assert!(c.iter().any(|x| x == d), "{d} is not a column");
        }
        let k = columns_of::<crate::observables::ClusterRow>().unwrap();
        assert_eq!(k.first().map(String::as_str), Some("frame"));
    }

    #[test]
    fn segments_of_different_headers_join_under_one_with_missing_columns_not_recorded() {
        let cols: Vec<String> = ["frame", "phi", "fsh_x"].iter().map(|s| s.to_string()).collect();
        let old = "frame,fsh_x,phi\n0,1.5,10.123456789\n".to_string();
        let new = "frame,phi\n1,20.5\n".to_string();
        let j = join_segments(&cols, &[old, new], &["fsh_x"]);
        assert_eq!(j, "frame,phi,fsh_x\n0,10.123457,NaN\n1,20.5,NaN\n");
    }
}
