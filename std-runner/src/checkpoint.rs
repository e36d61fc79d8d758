//! The checkpoint: everything needed to continue a run bit for bit.
//!
//! File layout (little-endian):
//!
//! ```text
//! magic   8 bytes  b"MCELLCKP"
//! version u32      CHECKPOINT_VERSION
//! length  u64      payload length in bytes
//! crc32   u32      CRC-32 (IEEE) of the payload
//! payload          postcard encoding of `RunState`
//! ```
//!
//! The payload is encoded with **postcard**: a serde format with a stable,
//! documented wire specification (1.0), compact varint integers and `f64`
//! stored as their exact IEEE bits (the bit-identical restart needs this),
//! and small and well maintained (bincode's 2.x/3.x line was the other
//! candidate; its maintenance status made postcard the safer pick). JSON was
//! ruled out for size and because it is not the format users should edit.
//! The header makes a truncated, corrupted or foreign file fail with a clear
//! message instead of a decoding panic. Writes are atomic: a temporary file
//! in the same directory is written, synced and renamed over the old one.

use std::io::Write as _;
use std::path::Path;

use minicell::{EngineState, Stats};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::scene::Scene;

/// Magic bytes at the start of a checkpoint.
pub const MAGIC: &[u8; 8] = b"MCELLCKP";
/// Version of the checkpoint layout this build reads and writes.
pub const CHECKPOINT_VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 8 + 4;

/// A written frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Frame index.
    pub frame: u64,
    /// Global sweep.
    pub sweep: u64,
    /// Stage.
    pub stage: usize,
    /// Snapshot file relative to the output directory, if one was written.
    pub snapshot: Option<String>,
}

/// The complete state of a run between two sweeps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// Version of the crate that wrote it.
    pub crate_version: String,
    /// The resolved scene.
    pub scene: Scene,
    /// Engine state (mesh, configuration, counters, sweep count, delta sums).
    pub engine: EngineState,
    /// The single RNG stream.
    pub rng: Xoshiro256PlusPlus,
    /// Current stage index (`== stages.len()` when finished).
    pub stage: usize,
    /// Whether the current stage's start actions (orientation, shear
    /// direction) have been applied.
    pub stage_started: bool,
    /// The current stage's resolved flow direction.
    pub flow: Option<[f64; 3]>,
    /// Conservative total at the stage start (for the drift diagnostic).
    pub energy_baseline: f64,
    /// `energy_sum` at the stage start.
    pub energy_sum_baseline: f64,
    /// Frames written so far.
    pub frames: Vec<FrameRecord>,
    /// CoM at the last frame (after re-centring, if on).
    pub last_com: Option<[f64; 3]>,
    /// Engine counters at the last frame.
    pub last_stats: Stats,
    /// Byte length of `observables.csv` at this checkpoint.
    pub observables_len: u64,
    /// Byte length of `clusters.csv` at this checkpoint.
    pub clusters_len: u64,
    /// True once every stage has run.
    pub finished: bool,
}

/// Encodes a state into the checkpoint byte layout.
pub fn encode(state: &RunState) -> Result<Vec<u8>> {
    let payload =
        postcard::to_stdvec(state).map_err(|e| Error::runtime(format!("cannot encode the checkpoint: {e}")))?;
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Decodes checkpoint bytes; `path` names the file in messages.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<RunState> {
    let p = path.display();
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(Error::input(format!(
            "{p}: not a minicell checkpoint (wrong magic bytes; expected a file written by `minicell run`)"
        )));
    }
    if bytes.len() < HEADER {
        return Err(Error::input(format!(
            "{p}: truncated checkpoint: {} bytes, shorter than the {HEADER}-byte header",
            bytes.len()
        )));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != CHECKPOINT_VERSION {
        return Err(Error::input(format!(
            "{p}: checkpoint format version = {version} is not supported (allowed: {CHECKPOINT_VERSION})"
        )));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let crc = u32::from_le_bytes(bytes[20..24].try_into().expect("4 bytes"));
    let payload = &bytes[HEADER..];
    if (payload.len() as u64) < len {
        return Err(Error::input(format!(
            "{p}: truncated checkpoint: payload has {} of {len} bytes",
            payload.len()
        )));
    }
    if (payload.len() as u64) > len {
        return Err(Error::input(format!(
            "{p}: corrupted checkpoint: {} bytes of trailing garbage",
            payload.len() as u64 - len
        )));
    }
    if crc32fast::hash(payload) != crc {
        return Err(Error::input(format!("{p}: corrupted checkpoint: CRC-32 mismatch")));
    }
    let state: RunState = postcard::from_bytes(payload)
        .map_err(|e| Error::input(format!("{p}: checkpoint payload cannot be decoded: {e}")))?;
    if state.crate_version != env!("CARGO_PKG_VERSION") {
        return Err(Error::input(format!(
            "{p}: checkpoint written by minicell {} (allowed: {}, this build)",
            state.crate_version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(state)
}

/// Reads a checkpoint file.
pub fn read(path: &Path) -> Result<RunState> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "read the checkpoint", &e))?;
    decode(path, &bytes)
}

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, "create", &e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, "write", &e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, "sync", &e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "replace", &e))
}

/// Writes a checkpoint atomically.
pub fn write(path: &Path, state: &RunState) -> Result<()> {
    write_atomic(path, &encode(state)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use minicell::{builder, Engine, EngineConfig};
    use rand_core::{Rng, SeedableRng};

    fn state() -> RunState {
        let scene =
            crate::scene::parse(Path::new("s.toml"), "seed = 9\n[mesh]\nnshell = 3\n[run]\nsweeps = 5\n").unwrap();
        let engine = Engine::new(builder::dipyramid(3).unwrap(), (), EngineConfig::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        rng.next_u64();
        RunState {
            crate_version: env!("CARGO_PKG_VERSION").into(),
            scene,
            engine: engine.state(),
            rng,
            stage: 0,
            stage_started: true,
            flow: Some([0.0, 1.0, 0.0]),
            energy_baseline: 1.25,
            energy_sum_baseline: -0.5,
            frames: vec![FrameRecord {
                frame: 0,
                sweep: 0,
                stage: 0,
                snapshot: Some("snapshots/frame_000000.vtu".into()),
            }],
            last_com: Some([0.1, 0.2, 0.3]),
            last_stats: Stats::default(),
            observables_len: 123,
            clusters_len: 45,
            finished: false,
        }
    }

    #[test]
    fn round_trip_is_exact_including_the_rng() {
        let s = state();
        let bytes = encode(&s).unwrap();
        let mut back = decode(Path::new("c"), &bytes).unwrap();
        // Byte-exact re-encoding. (`RunState == RunState` is not used: the
        // core's `Ring` carries a derived, unserialised cache that its
        // `PartialEq` compares.)
        assert_eq!(encode(&back).unwrap(), bytes);
        assert_eq!(back.scene, s.scene);
        assert_eq!(back.frames, s.frames);
        assert_eq!(back.engine.mesh.positions, s.engine.mesh.positions);
        assert_eq!(back.engine.config, s.engine.config);
        let mut rng = s.rng.clone();
        assert_eq!(back.rng, rng);
        assert_eq!(back.rng.next_u64(), rng.next_u64());
        // the decoded engine state rebuilds an engine
        Engine::from_state(back.engine.clone(), ()).unwrap();
    }

    #[test]
    fn truncated_corrupted_and_foreign_files_are_refused() {
        let bytes = encode(&state()).unwrap();
        for cut in [3, 10, HEADER, bytes.len() - 1] {
            let e = decode(Path::new("ck"), &bytes[..cut]).unwrap_err();
            assert!(e.message.starts_with("ck: "), "{}", e.message);
            assert!(
                e.message.contains("truncated") || e.message.contains("not a minicell"),
                "{cut}: {}",
                e.message
            );
        }
        let mut bad = bytes.clone();
        let last = bad.len() - 1;
        bad[last] ^= 0xff;
        assert!(decode(Path::new("ck"), &bad).unwrap_err().message.contains("CRC"));
        let mut v = bytes.clone();
        v[8] = 99;
        assert!(decode(Path::new("ck"), &v)
            .unwrap_err()
            .message
            .contains("version = 99"));
        let e = decode(Path::new("ck"), b"{\"json\": true} and more bytes here").unwrap_err();
        assert!(e.message.contains("not a minicell checkpoint"));
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("checkpoint");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }
}
