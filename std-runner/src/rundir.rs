//! The run directory's guarantees: a manifest of what minicell wrote, an
//! exclusive lock per directory, and removal of exactly minicell's files.
//!
//! - **Manifest** (`minicell-run.json`): written before any other output,
//!   it names the run (`run_id`, the hash of the scene text, see
//!   [`checkpoint::run_id`]) and lists every file minicell wrote in the
//!   directory. `--force` removes exactly those files (and the emptied
//!   `snapshots/` and `plots/` folders), nothing else; a directory without a
//!   manifest is not a minicell run and `--force` refuses it. `resume`
//!   refuses a checkpoint whose run id is not the manifest's.
//! - **Lock** (`.minicell.lock`): an OS advisory lock (`flock`) held for the
//!   life of the process that writes the directory (`run`, `resume`, a sweep
//!   run, `collect`). The OS releases it when the process dies, however it
//!   dies, so there are no stale locks; the file keeps the holder's pid for
//!   the error message of a second process.
//! - **Temporaries** (`.NAME.tmp` of an atomic write, `.NAME.before-resume`
//!   of a trimmed CSV) left by a killed process are removed at the next
//!   start.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::{Read as _, Seek as _, SeekFrom, Write as _};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::checkpoint;
use crate::error::{Error, Result};

/// The manifest's file name.
pub const MANIFEST: &str = "minicell-run.json";
/// The lock file's name.
pub const LOCK: &str = ".minicell.lock";
/// The `format` field of every manifest.
const FORMAT: &str = "minicell-run";
/// Suffix of a CSV's untrimmed copy while a resume trims it.
pub const BEFORE_RESUME: &str = ".before-resume";

/// What a run directory's manifest records.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always `minicell-run`.
    pub format: String,
    /// The run's identity (the checkpoint carries the same).
    pub run_id: String,
    /// The scene's seed.
    pub seed: u64,
    /// Every file minicell wrote, relative to the directory.
    pub files: BTreeSet<String>,
}

impl Manifest {
    /// A manifest of a run that has written nothing yet.
    pub fn new(run_id: &str, seed: u64) -> Manifest {
        Manifest {
            format: FORMAT.into(),
            run_id: run_id.into(),
            seed,
            files: BTreeSet::new(),
        }
    }

    /// Reads `DIR/minicell-run.json`; `Ok(None)` if there is none.
    pub fn read(dir: &Path) -> Result<Option<Manifest>> {
        let p = dir.join(MANIFEST);
        let text = match std::fs::read_to_string(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::io(&p, "read", &e)),
        };
        let m: Manifest = serde_json::from_str(&text).map_err(|e| {
            Error::input(format!(
                "{}: not a minicell run manifest ({e}; allowed: the file as minicell wrote it)",
                p.display()
            ))
        })?;
        if m.format != FORMAT {
            return Err(Error::input(format!(
                "{}: format = {} (allowed: {FORMAT})",
                p.display(),
                m.format
            )));
        }
        Ok(Some(m))
    }

    /// Writes it atomically into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let json = serde_json::to_string_pretty(self).map_err(|e| Error::runtime(format!("{MANIFEST}: {e}")))?;
        checkpoint::write_atomic(&dir.join(MANIFEST), json.as_bytes())
    }

    /// Records `names` and rewrites the manifest if any was new. What
    /// another command recorded meanwhile (`plot` and `analyze` write into a
    /// running run's directory) is merged in, not overwritten.
    pub fn record<'a>(&mut self, dir: &Path, names: impl IntoIterator<Item = &'a str>) -> Result<()> {
        let mut changed = false;
        for n in names {
            changed |= self.files.insert(n.to_string());
        }
        if changed {
            if let Ok(Some(disk)) = Manifest::read(dir) {
                if disk.run_id == self.run_id {
                    self.files.extend(disk.files);
                }
            }
            self.write(dir)?;
        }
        Ok(())
    }
}

/// Adds `names` to the manifest of the run in `dir` (for commands that
/// write into a finished run: `analyze`, `plot`). A directory without a
/// manifest is left as it is.
pub fn record_in(dir: &Path, names: &[&str]) -> Result<()> {
    match Manifest::read(dir)? {
        Some(mut m) => m.record(dir, names.iter().copied()),
        None => Ok(()),
    }
}

/// An exclusive lock on a directory, held until dropped (or the process ends).
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Takes the lock of `dir` (which must exist), or fails at once naming
    /// the process that holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        let path = dir.join(LOCK);
        let mut f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::io(&path, "open the lock file", &e))?;
        // fs4, not std's `File::try_lock`: the same flock, but std's needs
        // Rust 1.89 and the workspace supports 1.85.
        match fs4::FileExt::try_lock(&f) {
            Ok(()) => {}
            Err(fs4::TryLockError::WouldBlock) => {
                let mut pid = String::new();
                let _ = f.read_to_string(&mut pid);
                let pid = pid.trim();
                let who = if pid.is_empty() {
                    "another minicell process".to_string()
                } else {
                    format!("another minicell process (pid {pid})")
                };
                return Err(Error::input(format!(
                    "{}: in use by {who}; wait for it to end or stop it (allowed: one minicell process per directory)",
                    dir.display()
                )));
            }
            Err(fs4::TryLockError::Error(e)) => return Err(Error::io(&path, "lock", &e)),
        }
        f.set_len(0).map_err(|e| Error::io(&path, "write", &e))?;
        f.seek(SeekFrom::Start(0)).map_err(|e| Error::io(&path, "write", &e))?;
        writeln!(f, "{}", std::process::id()).map_err(|e| Error::io(&path, "write", &e))?;
        Ok(DirLock { _file: f, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Whether a file name is a temporary of minicell's atomic writes or a
/// trimmed CSV's backup (`.NAME.tmp`, `.NAME.before-resume`).
fn is_leftover(name: &str) -> bool {
    name.starts_with('.') && (name.ends_with(".tmp") || name.ends_with(BEFORE_RESUME))
}

/// Removes the temporaries a killed minicell process left in `dir` and its
/// `snapshots/` and `plots/` folders. Only names of the form minicell
/// writes (`.NAME.tmp`, `.NAME.before-resume`) are touched.
pub fn remove_leftovers(dir: &Path) -> Result<()> {
    for d in [dir.to_path_buf(), dir.join("snapshots"), dir.join("plots")] {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if is_leftover(&name) && e.file_type().is_ok_and(|t| t.is_file()) {
                std::fs::remove_file(e.path()).map_err(|err| Error::io(&e.path(), "remove", &err))?;
            }
        }
    }
    Ok(())
}

/// Whether `dir` holds nothing but minicell's lock file.
pub fn is_empty(dir: &Path) -> Result<bool> {
    Ok(std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, "list", &e))?
        .flatten()
        .all(|e| e.file_name() == LOCK))
}

/// `--force`: removes exactly the files the manifest of `dir` lists (then
/// the manifest, and `snapshots/` and `plots/` if that left them empty).
/// Refuses a directory without a manifest: it holds no minicell run.
pub fn remove_run(dir: &Path) -> Result<()> {
    let Some(m) = Manifest::read(dir)? else {
        return Err(Error::input(format!(
            "{}: --force: the directory holds no minicell run (no {MANIFEST}), so minicell removes nothing from it (allowed: a new or empty directory, or one written by `minicell run`)",
            dir.display()
        )));
    };
    for name in &m.files {
        // The manifest is minicell's own, but a hand-edited one must not
        // reach outside the directory.
        if name.split('/').any(|c| c == ".." || c.is_empty()) || Path::new(name).is_absolute() {
            return Err(Error::input(format!(
                "{}: lists `{name}` (allowed: paths inside the run directory)",
                dir.join(MANIFEST).display()
            )));
        }
    }
    for name in &m.files {
        let p = dir.join(name);
        match std::fs::symlink_metadata(&p) {
            Ok(md) if md.is_file() => std::fs::remove_file(&p).map_err(|e| Error::io(&p, "remove", &e))?,
            _ => {}
        }
    }
    remove_leftovers(dir)?;
    let mp = dir.join(MANIFEST);
    std::fs::remove_file(&mp).map_err(|e| Error::io(&mp, "remove", &e))?;
    for sub in ["snapshots", "plots"] {
        let p = dir.join(sub);
        if p.is_dir() && std::fs::read_dir(&p).map(|mut r| r.next().is_none()).unwrap_or(false) {
            std::fs::remove_dir(&p).map_err(|e| Error::io(&p, "remove", &e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_removes_only_the_listed_files() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        std::fs::create_dir_all(dir.join("snapshots")).unwrap();
        std::fs::create_dir_all(dir.join("plots")).unwrap();
        for f in ["observables.csv", "snapshots/frame_000000.vtu", "plots/phi.png"] {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        for f in ["notes.txt", "snapshots/my_render.png"] {
            std::fs::write(dir.join(f), "mine").unwrap();
        }
        let mut m = Manifest::new("abc", 1);
        m.record(dir, ["observables.csv", "snapshots/frame_000000.vtu", "plots/phi.png"])
            .unwrap();
        remove_run(dir).unwrap();
        let mut left: Vec<String> = walk(dir);
        left.sort();
        assert_eq!(left, ["notes.txt", "snapshots/my_render.png"]);
    }

    #[test]
    fn force_refuses_a_directory_without_a_manifest() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("summary.json"), "{}").unwrap();
        let e = remove_run(d.path()).unwrap_err();
        assert!(e.message.contains("holds no minicell run"), "{}", e.message);
        assert!(d.path().join("summary.json").exists());
    }

    #[test]
    fn a_manifest_cannot_reach_outside() {
        let d = tempfile::tempdir().unwrap();
        let mut m = Manifest::new("abc", 1);
        m.record(d.path(), ["../victim"]).unwrap();
        assert!(remove_run(d.path())
            .unwrap_err()
            .message
            .contains("inside the run directory"));
    }

    #[test]
    fn a_second_lock_names_the_holder() {
        let d = tempfile::tempdir().unwrap();
        let held = DirLock::acquire(d.path()).unwrap();
        let e = DirLock::acquire(d.path()).unwrap_err();
        assert!(
            e.message.contains(&format!("pid {}", std::process::id())),
            "{}",
            e.message
        );
        drop(held);
        DirLock::acquire(d.path()).unwrap();
    }

    fn walk(dir: &Path) -> Vec<String> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if e.file_type().unwrap().is_dir() {
                out.extend(walk(&e.path()).into_iter().map(|x| format!("{n}/{x}")));
            } else if n != LOCK {
                out.push(n);
            }
        }
        out
    }
}
