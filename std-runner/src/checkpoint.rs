//! The checkpoint: everything needed to continue a run bit for bit.
//!
//! File layout (little-endian):
//!
//! ```text
//! magic   8 bytes  b"MCELLCKP"
//! version u32      CHECKPOINT_VERSION
//! length  u64      payload length in bytes
//! crc32   u32      CRC-32 (IEEE) of the payload
//! payload          JSON encoding of `RunState`
//! ```
//!
//! The payload is **JSON** (serde_json with exact `f64` round trips, so a
//! restart is bit-identical). Format 1 used postcard, which is compact but
//! not self-describing: any field added to the engine state or the scene made
//! every older checkpoint unreadable. A reproduction campaign runs for weeks
//! across builds, so its checkpoints must survive such additions. JSON does
//! (a field added with a serde default reads older files), at ~2.5× the size
//! (≈ 300 kB at N = 1447, written once per frame). The scene is stored as its
//! TOML text and parsed again on reading, so a change of the resolved
//! `Scene` struct never breaks a checkpoint either.
//!
//! The header makes a truncated, corrupted or foreign file fail with a clear
//! message instead of a decoding panic. Writes are atomic: a temporary file
//! in the same directory is written, synced and renamed over the old one.

use std::io::Write as _;
use std::path::Path;

use minicell::{EngineState, Stats};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::scene::{self, Scene};

/// Magic bytes at the start of a checkpoint.
pub const MAGIC: &[u8; 8] = b"MCELLCKP";
/// Version of the checkpoint layout this build reads and writes.
pub const CHECKPOINT_VERSION: u32 = 2;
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
    /// The run's identity (see [`run_id`]); also in the run's manifest, so
    /// that a checkpoint copied from another run is refused before any file
    /// is touched.
    pub run_id: String,
    /// The scene file's text as the run read it (the source of `scene`).
    pub scene_text: String,
    /// The resolved scene. Stored for readers of the JSON, but rebuilt from
    /// `scene_text` (and what was resolved from the initial mesh: the
    /// substrate height, the initial geometry) on reading.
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
    /// CRC-32 of the first `observables_len` bytes of `observables.csv`:
    /// proves, before `resume` touches the file, that it holds this run's
    /// rows.
    pub observables_crc: u32,
    /// The same for `clusters.csv`.
    pub clusters_crc: u32,
    /// True once every stage has run.
    pub finished: bool,
}

/// Encodes a state into the checkpoint byte layout.
pub fn encode(state: &RunState) -> Result<Vec<u8>> {
    let payload =
        serde_json::to_vec(state).map_err(|e| Error::runtime(format!("cannot encode the checkpoint: {e}")))?;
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
    if version == 1 {
        return Err(Error::input(format!(
            "{p}: checkpoint format version = 1 (written by minicell before December 2026) is not supported by this build (allowed: {CHECKPOINT_VERSION}); finish that run with the build that started it, or start it again with `minicell run --force`"
        )));
    }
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
    let bad = |e: &dyn std::fmt::Display| Error::input(format!("{p}: checkpoint payload cannot be decoded: {e}"));
    let mut value: serde_json::Value = serde_json::from_slice(payload).map_err(|e| bad(&e))?;
    // The scene comes from its text, so the checkpoint outlives changes of
    // the resolved `Scene` struct.
    let text = value
        .get("scene_text")
        .and_then(|t| t.as_str())
        .ok_or_else(|| bad(&"no scene_text"))?
        .to_string();
    let source = value
        .pointer("/scene/source")
        .and_then(|t| t.as_str())
        .ok_or_else(|| bad(&"no scene.source"))?
        .to_string();
    let z = value.pointer("/scene/substrate_height").and_then(|t| t.as_f64());
    let initial = match value.pointer("/scene/initial_geometry") {
        Some(g) => Some(serde_json::from_value(g.clone()).map_err(|e| bad(&e))?),
        None => None,
    };
    let mut scene = scene::parse(Path::new(&source), &text)
        .map_err(|e| Error::input(format!("{p}: the scene stored in the checkpoint no longer parses: {e}")))?;
    // what was resolved from the initial mesh, which the checkpoint no longer has
    scene.substrate_height = z;
    scene.initial_geometry = initial;
    value["scene"] = serde_json::to_value(&scene).map_err(|e| bad(&e))?;
    let state: RunState = serde_json::from_value(value).map_err(|e| bad(&e))?;
    if state.crate_version != env!("CARGO_PKG_VERSION") {
        return Err(Error::input(format!(
            "{p}: checkpoint written by minicell {} (allowed: {}, this build)",
            state.crate_version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(state)
}

/// The CRC-32 of bytes `0 .. to` of `path`, given `crc`, the CRC-32 of its
/// bytes `0 .. from` (so that a growing file is hashed once, not at every
/// frame); `None` if the file is shorter than `to` or cannot be read.
pub fn extend_crc(path: &Path, crc: u32, from: u64, to: u64) -> Option<u32> {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let mut f = std::fs::File::open(path).ok()?;
    if f.metadata().ok()?.len() < to || from > to {
        return None;
    }
    f.seek(SeekFrom::Start(from)).ok()?;
    let mut buf = vec![0u8; (to - from) as usize];
    f.read_exact(&mut buf).ok()?;
    let mut h = crc32fast::Hasher::new_with_initial_len(crc, from);
    h.update(&buf);
    Some(h.finalize())
}

/// The identity of a run: a hash of its scene text, written into the
/// checkpoint and the manifest. Two runs with the same scene text (which
/// fixes the seed) are the same trajectory bit for bit, so they may share
/// an identity; any other checkpoint is refused by `resume`.
pub fn run_id(scene_text: &str) -> String {
    // FNV-1a, 64 bit: stable across builds and platforms (unlike std's
    // hasher, whose algorithm is unspecified).
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in scene_text.as_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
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

    #[test]
    fn extended_crc_equals_the_crc_of_the_whole_prefix() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("f");
        let bytes: Vec<u8> = (0..10_000u32).map(|i| (i * 7 % 251) as u8).collect();
        std::fs::write(&p, &bytes).unwrap();
        let a = extend_crc(&p, 0, 0, 3000).unwrap();
        assert_eq!(a, crc32fast::hash(&bytes[..3000]));
        assert_eq!(extend_crc(&p, a, 3000, 9000), Some(crc32fast::hash(&bytes[..9000])));
        assert_eq!(extend_crc(&p, 0, 0, 10_001), None);
    }
    use minicell::{builder, Engine, EngineConfig};
    use rand_core::{Rng, SeedableRng};

    fn state() -> RunState {
        let text = "seed = 9\n[mesh]\nnshell = 3\n[run]\nsweeps = 5\n";
        let scene = crate::scene::parse(Path::new("s.toml"), text).unwrap();
        let engine = Engine::new(builder::dipyramid(3).unwrap(), (), EngineConfig::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        rng.next_u64();
        RunState {
            crate_version: env!("CARGO_PKG_VERSION").into(),
            run_id: run_id(text),
            scene_text: text.into(),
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
            observables_crc: 7,
            clusters_crc: 8,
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
