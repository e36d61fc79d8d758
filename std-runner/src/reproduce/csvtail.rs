//! Incremental reading of a CSV file that a run keeps appending to.

use std::io::{Read as _, Seek as _, SeekFrom};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

/// Reads the complete lines appended to a CSV file since the last call.
#[derive(Debug)]
pub struct CsvTail {
    path: PathBuf,
    offset: u64,
    headers: Option<csv::StringRecord>,
}

impl CsvTail {
    /// A reader of `path` from its start (the first line is the header).
    pub fn new(path: &Path) -> CsvTail {
        CsvTail {
            path: path.to_path_buf(),
            offset: 0,
            headers: None,
        }
    }

    /// The records appended since the last call (a missing file has none).
    pub fn read_new<T: DeserializeOwned>(&mut self) -> Result<Vec<T>> {
        let Ok(mut f) = std::fs::File::open(&self.path) else {
            return Ok(Vec::new());
        };
        f.seek(SeekFrom::Start(self.offset))
            .map_err(|e| Error::io(&self.path, "seek", &e))?;
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes)
            .map_err(|e| Error::io(&self.path, "read", &e))?;
        let Some(end) = bytes.iter().rposition(|&b| b == b'\n').map(|p| p + 1) else {
            return Ok(Vec::new());
        };
        let mut rdr = csv::ReaderBuilder::new().has_headers(false).from_reader(&bytes[..end]);
        let mut out = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| Error::input(format!("{}: {e}", self.path.display())))?;
            match &self.headers {
                None => self.headers = Some(rec),
                Some(h) => out.push(
                    rec.deserialize(Some(h))
                        .map_err(|e| Error::input(format!("{}: {e}", self.path.display())))?,
                ),
            }
        }
        self.offset += end as u64;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write as _;

    #[derive(serde::Deserialize, Debug, PartialEq)]
    struct Row {
        a: u32,
        b: Option<f64>,
    }

    #[test]
    fn reads_only_complete_new_lines() {
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("x.csv");
        let mut tail = CsvTail::new(&p);
        assert!(tail.read_new::<Row>().unwrap().is_empty());
        let mut f = std::fs::File::create(&p).unwrap();
        write!(f, "a,b\n1,2.5\n2,").unwrap();
        f.flush().unwrap();
        assert_eq!(tail.read_new::<Row>().unwrap(), [Row { a: 1, b: Some(2.5) }]);
        writeln!(f, "\n3,4").unwrap();
        f.flush().unwrap();
        assert_eq!(
            tail.read_new::<Row>().unwrap(),
            [Row { a: 2, b: None }, Row { a: 3, b: Some(4.0) }]
        );
        assert!(tail.read_new::<Row>().unwrap().is_empty());
    }
}
