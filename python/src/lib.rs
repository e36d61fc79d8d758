//! The `minicell._minicell` extension module: the Rust half of the
//! `minicell` Python package.
//!
//! A [`Simulation`] is a run directory of the `minicell` runner. Every
//! scene is parsed and validated by the runner's own `scene::parse`, every
//! sweep is made by the runner's own run loop (`run::run_text` starts a run,
//! `run::resume` continues it), and every output is the runner's. So a run
//! driven from Python writes the same files, bit for bit, as
//! `minicell run` with the same scene, and `minicell resume DIR` can carry
//! on a run that Python started (and the other way round).
//!
//! Between calls to `run` the state is the run's checkpoint, loaded into a
//! frozen [`State`]; NumPy arrays of positions, triangles and protein flags
//! are read-only views into that state's memory, which they keep alive.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use indicatif::ProgressBar;
use minicell::{EnergyTerm, Engine, Vec3};
use minicell_runner::checkpoint::{self, RunState};
use minicell_runner::error::{Error, ErrorKind};
use minicell_runner::observables::{self, FrameContext};
use minicell_runner::run::{self, RunEnd, RunOptions, INTERRUPTED};
use minicell_runner::terms::{self, Terms};
use minicell_runner::{analyze, vtu};
use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::{PyArray1, PyArray2, ToPyArray};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

pyo3::create_exception!(
    _minicell,
    SceneError,
    PyValueError,
    "Invalid input (scene, VTU file, checkpoint): the runner's one-line message naming the file, the key, the value and the allowed range."
);
pyo3::create_exception!(
    _minicell,
    RunError,
    PyRuntimeError,
    "The simulation itself failed (for example a stage whose polarity is undefined at its start)."
);

/// A runner error as the matching Python exception, with the runner's
/// message unchanged (the text `minicell` prints after `minicell: error: `).
fn py_err(e: Error) -> PyErr {
    match e.kind {
        ErrorKind::Input => SceneError::new_err(e.message),
        ErrorKind::Io => PyOSError::new_err(e.message),
        ErrorKind::Runtime => RunError::new_err(e.message),
    }
}

/// The runner's run loop may run once per process at a time: its Ctrl-C
/// flag (`run::INTERRUPTED`) is process-wide, so two concurrent runs could
/// not be interrupted one at a time.
static RUNNING: AtomicBool = AtomicBool::new(false);

/// Holds [`RUNNING`] for one run.
struct RunSlot;

impl RunSlot {
    fn take() -> PyResult<RunSlot> {
        RUNNING
            .compare_exchange(false, true, Ordering::SeqCst, Ordering::SeqCst)
            .map(|_| RunSlot)
            .map_err(|_| {
                RunError::new_err(
                    "another Simulation is running in this process (one run at a time: use separate processes to run several)",
                )
            })
    }
}

impl Drop for RunSlot {
    fn drop(&mut self) {
        RUNNING.store(false, Ordering::SeqCst);
    }
}

// nalgebra's `Vector3<f64>` is three contiguous `f64`s; the views below
// depend on it.
const _: () = assert!(std::mem::size_of::<Vec3>() == 24 && std::mem::align_of::<Vec3>() == 8);

/// The loaded state of a run: its checkpoint and the engine rebuilt from it.
struct Loaded {
    st: RunState,
    engine: Engine<Terms>,
}

/// The terms of the stage a state is in: the running stage, or the last
/// one once the run has finished. The arguments are those the run loop
/// builds a started stage's terms with (its `stage_terms` is private).
fn current_terms(st: &RunState) -> Result<Terms, Error> {
    let k = st.stage.min(st.scene.stages.len() - 1);
    terms::build(&st.scene, k, st.flow)
}

fn load(path: &Path) -> Result<Loaded, Error> {
    let st = checkpoint::read(path)?;
    let terms = current_terms(&st)?;
    let engine =
        Engine::from_state(st.engine.clone(), terms).map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
    Ok(Loaded { st, engine })
}

impl Loaded {
    /// Index of the stage the state is in (the last one once finished).
    fn stage(&self) -> usize {
        self.st.stage.min(self.st.scene.stages.len() - 1)
    }
}

/// One state of a simulation, frozen: what `Simulation.state` returns and
/// what its arrays point into.
#[pyclass(frozen, module = "minicell._minicell")]
struct State {
    inner: Loaded,
}

fn readonly<'py, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: Bound<'py, numpy::PyArray<T, D>>,
) -> PyResult<Bound<'py, numpy::PyArray<T, D>>> {
    let kw = PyDict::new(a.py());
    kw.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kw))?;
    Ok(a)
}

impl State {
    fn positions<'py>(this: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = this.get().inner.engine.mesh().positions();
        let flat: &[f64] = bytemuck_vec3(p);
        let view = ArrayView2::from_shape((p.len(), 3), flat).expect("3 coordinates per vertex");
        // SAFETY: the view points into the mesh of this frozen `State`; the
        // state is never mutated, and the array holds a reference to it.
        #[allow(unsafe_code)]
        let a = unsafe { PyArray2::borrow_from_array(&view, this.clone().into_any()) };
        readonly(a)
    }

    fn triangles<'py>(this: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        let t = this.get().inner.engine.mesh().triangles();
        let flat: &[u32] = t.as_flattened();
        let view = ArrayView2::from_shape((t.len(), 3), flat).expect("3 corners per triangle");
        // SAFETY: as for `positions`.
        #[allow(unsafe_code)]
        let a = unsafe { PyArray2::borrow_from_array(&view, this.clone().into_any()) };
        readonly(a)
    }

    fn protein<'py>(this: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let f = this.get().inner.engine.mesh().protein_flags();
        let view = ArrayView1::from(f);
        // SAFETY: as for `positions`.
        #[allow(unsafe_code)]
        let a = unsafe { PyArray1::borrow_from_array(&view, this.clone().into_any()) };
        readonly(a)
    }

    fn vertex_ids<'py>(this: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let ids = this.get().inner.engine.mesh().vertex_ids();
        let view = ArrayView1::from(ids);
        // SAFETY: as for `positions`.
        #[allow(unsafe_code)]
        let a = unsafe { PyArray1::borrow_from_array(&view, this.clone().into_any()) };
        readonly(a)
    }
}

/// `&[Vec3]` as the `3 N` coordinates it is made of.
fn bytemuck_vec3(p: &[Vec3]) -> &[f64] {
    // SAFETY: `Vec3` is nalgebra's `Matrix<f64, U3, U1, ArrayStorage>`, a
    // `repr(C)` wrapper of `[[f64; 3]; 1]` (size and alignment asserted
    // above), so a slice of them is `3 len` contiguous `f64`s.
    #[allow(unsafe_code)]
    unsafe {
        std::slice::from_raw_parts(p.as_ptr().cast::<f64>(), 3 * p.len())
    }
}

/// A simulation: a run of the `minicell` runner, in its output directory.
#[pyclass(module = "minicell._minicell")]
struct Simulation {
    dir: PathBuf,
    /// Owns the directory when none was given (removed with the object).
    _tmp: Option<tempfile::TempDir>,
    state: Py<State>,
}

/// The output directory: `out`, or a new temporary one.
fn output_dir(out: Option<PathBuf>) -> PyResult<(PathBuf, Option<tempfile::TempDir>)> {
    match out {
        Some(p) => Ok((p, None)),
        None => {
            let t = tempfile::Builder::new()
                .prefix("minicell-")
                .tempdir()
                .map_err(|e| PyOSError::new_err(format!("cannot create a temporary run directory: {e}")))?;
            Ok((t.path().to_path_buf(), Some(t)))
        }
    }
}

/// Scene argument: a path (a `PathLike`, or a one-line `str` ending in
/// `.toml` or naming an existing file) or TOML text.
enum SceneArg {
    Path(PathBuf),
    Text(String),
}

fn scene_arg(obj: &Bound<'_, PyAny>) -> PyResult<SceneArg> {
    if let Ok(s) = obj.cast::<PyString>() {
        let s: String = s.extract()?;
        let one_line = !s.contains('\n');
        if one_line && (s.trim_end().ends_with(".toml") || Path::new(&s).is_file()) {
            return Ok(SceneArg::Path(PathBuf::from(s)));
        }
        return Ok(SceneArg::Text(s));
    }
    let p: PathBuf = obj.extract()?;
    Ok(SceneArg::Path(p))
}

fn new_state(py: Python<'_>, dir: &Path) -> PyResult<Py<State>> {
    let inner = py.detach(|| load(&dir.join("checkpoint"))).map_err(py_err)?;
    Py::new(py, State { inner })
}

/// Runs `f` (the runner's loop) on a worker thread with the GIL released,
/// polling for Ctrl-C and updating `bar` every 0.1 s. On Ctrl-C the loop is
/// asked to stop (it checkpoints before its next sweep) and
/// `KeyboardInterrupt` is raised once it has.
fn drive_loop(
    py: Python<'_>,
    pb: &ProgressBar,
    bar: Option<&Bound<'_, PyAny>>,
    start: u64,
    f: impl FnOnce() -> Result<RunEnd, Error> + Send + 'static,
) -> PyResult<RunEnd> {
    let guard = RunSlot::take()?;
    INTERRUPTED.store(false, Ordering::SeqCst);
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    let mut rx = Some(rx);
    let mut wait = |py: Python<'_>, timeout: Option<Duration>| {
        // The receiver is not `Sync`: move it into the detached closure and back.
        let r = rx.take().expect("receiver present");
        let (got, r) = py.detach(move || {
            let got = match timeout {
                Some(t) => r.recv_timeout(t),
                None => r.recv().map_err(|_| mpsc::RecvTimeoutError::Disconnected),
            };
            (got, r)
        });
        rx = Some(r);
        got
    };
    let outcome = loop {
        match wait(py, Some(Duration::from_millis(100))) {
            Ok(r) => break Ok(r),
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                break Err(PyRuntimeError::new_err("the run loop panicked (see stderr)"));
            }
        }
        // Ctrl-C, or any exception from the progress display (a
        // KeyboardInterrupt can also surface inside its Python code): stop
        // the loop and wait for its checkpoint, so that no run goes on
        // behind the caller's back.
        let raised = py
            .check_signals()
            .err()
            .or_else(|| bar.and_then(|b| b.call_method1("update", (pb.position().saturating_sub(start),)).err()));
        if let Some(e) = raised {
            INTERRUPTED.store(true, Ordering::SeqCst);
            let _ = wait(py, None);
            INTERRUPTED.store(false, Ordering::SeqCst);
            let _ = worker.join();
            drop(guard);
            return Err(e);
        }
    };
    let _ = py.detach(|| worker.join());
    drop(guard);
    if let Some(b) = bar {
        b.call_method1("update", (pb.position().saturating_sub(start),))?;
    }
    outcome?.map_err(py_err)
}

fn quiet_opts(pb: &ProgressBar, stop_after: Option<u64>, force: bool) -> RunOptions {
    RunOptions {
        force,
        stop_after,
        quiet: true,
        progress: Some(pb.clone()),
        ..Default::default()
    }
}

fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

#[pymethods]
impl Simulation {
    /// Builds a simulation from a scene of the runner.
    ///
    /// `scene` is a path (a `PathLike`, or a one-line `str` ending in
    /// `.toml` or naming an existing file) or the TOML text itself. It is
    /// validated by the runner; an invalid scene raises `SceneError` with
    /// the message `minicell run` prints. `source` names TOML text in
    /// messages (default `<scene>`) and anchors a relative `mesh.input`.
    /// `out` is the run directory (default: a new temporary one, removed
    /// with the object); a non-empty one is refused unless `force`, which
    /// removes only minicell's own outputs. Frame 0 and the checkpoint are
    /// written before this returns.
    #[staticmethod]
    #[pyo3(signature = (scene, out=None, *, force=false, source=None))]
    fn from_scene(
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        out: Option<PathBuf>,
        force: bool,
        source: Option<PathBuf>,
    ) -> PyResult<Simulation> {
        let (path, text) = match scene_arg(scene)? {
            SceneArg::Path(p) => {
                let text = std::fs::read_to_string(&p).map_err(|e| py_err(Error::io(&p, "read the scene file", &e)))?;
                (source.unwrap_or(p), text)
            }
            SceneArg::Text(t) => (source.unwrap_or_else(|| PathBuf::from("<scene>")), t),
        };
        let (dir, tmp) = output_dir(out)?;
        let pb = ProgressBar::hidden();
        let opts = quiet_opts(&pb, Some(0), force);
        let d = dir.clone();
        // Validates the scene, builds the initial mesh and writes frame 0
        // and the checkpoint: the runner's start of a run, stopped before
        // its first sweep.
        drive_loop(py, &pb, None, 0, move || run::run_text(&path, &text, &d, &opts))?;
        let state = new_state(py, &dir)?;
        Ok(Simulation { dir, _tmp: tmp, state })
    }

    /// Continues the run in an existing run directory (one that
    /// `minicell run` or a `Simulation` wrote), in place.
    #[staticmethod]
    fn open(py: Python<'_>, dir: PathBuf) -> PyResult<Simulation> {
        let state = new_state(py, &dir)?;
        Ok(Simulation { dir, _tmp: None, state })
    }

    /// Starts a new run directory `out` (default: temporary) from a
    /// checkpoint file, or from a run directory's checkpoint. The new
    /// directory's tables start at the checkpoint; the trajectory continues
    /// exactly as the original run's.
    #[staticmethod]
    #[pyo3(signature = (path, out=None, *, force=false))]
    fn load_checkpoint(py: Python<'_>, path: PathBuf, out: Option<PathBuf>, force: bool) -> PyResult<Simulation> {
        let ck = if path.is_dir() { path.join("checkpoint") } else { path };
        let st = py.detach(|| checkpoint::read(&ck)).map_err(py_err)?;
        let (dir, tmp) = output_dir(out)?;
        // The new directory starts with empty tables; the frame records are
        // kept (frame numbering and the CoM velocity continue), without the
        // snapshots that stayed in the old directory.
        py.detach(|| run::continue_in(&dir, st, force, false, None))
            .map_err(py_err)?;
        let state = new_state(py, &dir)?;
        Ok(Simulation { dir, _tmp: tmp, state })
    }

    /// Runs `sweeps` more sweeps (all remaining ones when `None`, never
    /// past the scene's last stage); returns the number of sweeps made.
    ///
    /// The GIL is released while the runner works. `progress` draws a bar
    /// (tqdm's when installed, else a text line on stderr). Ctrl-C stops the
    /// run before its next sweep, after the runner has written its
    /// checkpoint, and raises `KeyboardInterrupt`; the simulation then holds
    /// that state and `run` continues it exactly. One Simulation runs at a
    /// time per process (`RunError` otherwise).
    #[pyo3(signature = (sweeps=None, progress=true))]
    fn run(&mut self, py: Python<'_>, sweeps: Option<u64>, progress: bool) -> PyResult<u64> {
        let (start, total, finished) = {
            let s = &self.state.get().inner;
            (s.engine.sweeps(), s.st.scene.total_sweeps(), s.st.finished)
        };
        if finished || start >= total {
            return Ok(0);
        }
        let target = sweeps.map_or(total, |n| start.saturating_add(n).min(total));
        if target == start {
            return Ok(0);
        }
        let stop_after = (target < total).then_some(target);
        let pb = ProgressBar::hidden();
        let bar = if progress {
            Some(
                py.import("minicell._progress")?
                    .getattr("Bar")?
                    .call1((target - start,))?,
            )
        } else {
            None
        };
        let opts = quiet_opts(&pb, stop_after, false);
        let dir = self.dir.clone();
        let r = drive_loop(py, &pb, bar.as_ref(), start, move || run::resume(&dir, &opts));
        if let Some(b) = &bar {
            b.call_method0("close")?;
        }
        // Whatever happened, the checkpoint is the state.
        let reloaded = new_state(py, &self.dir);
        match (r, reloaded) {
            (Ok(_), Ok(s)) => {
                self.state = s;
                Ok(self.state.get().inner.engine.sweeps() - start)
            }
            (Err(e), Ok(s)) => {
                self.state = s;
                Err(e)
            }
            (Err(e), Err(_)) | (Ok(_), Err(e)) => Err(e),
        }
    }

    /// The run directory.
    #[getter]
    fn directory(&self) -> PathBuf {
        self.dir.clone()
    }

    /// The current state (frozen; `run` replaces it with a new one).
    #[getter]
    fn state(&self, py: Python<'_>) -> Py<State> {
        self.state.clone_ref(py)
    }

    /// Sweeps done so far.
    #[getter]
    fn sweep(&self) -> u64 {
        self.state.get().inner.engine.sweeps()
    }

    /// Sweeps of all stages of the scene.
    #[getter]
    fn total_sweeps(&self) -> u64 {
        self.state.get().inner.st.scene.total_sweeps()
    }

    /// True once every stage has run.
    #[getter]
    fn finished(&self) -> bool {
        self.state.get().inner.st.finished
    }

    /// Index of the current stage (the last one once finished).
    #[getter]
    fn stage(&self) -> usize {
        self.state.get().inner.stage()
    }

    /// Name of the current stage.
    #[getter]
    fn stage_name(&self) -> String {
        let s = &self.state.get().inner;
        s.st.scene.stages[s.stage()].name.clone()
    }

    /// The scene's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.state.get().inner.st.scene.seed
    }

    /// The generator state: the four 64-bit words of xoshiro256++.
    #[getter]
    fn rng_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let v = serde_json::to_value(&self.state.get().inner.st.rng)
            .map_err(|e| PyRuntimeError::new_err(format!("generator state: {e}")))?;
        let words: Vec<u64> = v
            .get("s")
            .and_then(|s| s.as_array())
            .map(|a| a.iter().filter_map(|x| x.as_u64()).collect())
            .unwrap_or_default();
        PyTuple::new(py, words)
    }

    /// The resolved scene (every default filled in), as a dict.
    #[getter]
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = serde_json::to_string(&self.state.get().inner.st.scene)
            .map_err(|e| PyRuntimeError::new_err(format!("scene: {e}")))?;
        json_loads(py, &t)
    }

    /// Vertex positions, `(N, 3)` float64, a read-only view (no copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        State::positions(self.state.bind(py))
    }

    /// Triangles, `(T, 3)` uint32 vertex indices, outward-oriented; a read-only view.
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        State::triangles(self.state.bind(py))
    }

    /// Protein flags, `(N,)` bool; a read-only view.
    #[getter]
    fn protein<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        State::protein(self.state.bind(py))
    }

    /// The original id of every vertex, `(N,)` uint32; a read-only view.
    /// Row `k` of every per-vertex array belongs to vertex `vertex_ids[k]`
    /// of the mesh as built or loaded: the identity unless the scene
    /// renumbers vertices in space (`moves.renumber_every`), in which case
    /// rows move between renumberings and these ids (also the snapshots'
    /// `vertex_index`) are what names a vertex for a whole run.
    #[getter]
    fn vertex_ids<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u32>>> {
        State::vertex_ids(self.state.bind(py))
    }

    /// Spontaneous curvature `c_i` per vertex, `(N,)` float64 (a copy).
    #[getter]
    fn spontaneous_curvature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let m = self.state.get().inner.engine.mesh();
        let c: Vec<f64> = (0..m.n_vertices()).map(|i| m.spontaneous_curvature(i)).collect();
        c.to_pyarray(py)
    }

    /// Discrete total curvature `C_i = C_1 + C_2` per vertex, `(N,)` float64 (a copy).
    #[getter]
    fn curvature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let m = self.state.get().inner.engine.mesh();
        let c: Vec<f64> = (0..m.n_vertices()).map(|i| m.vertex_geometry(i).curvature).collect();
        c.to_pyarray(py)
    }

    /// Mixed (Voronoi) vertex area `A_i`, `(N,)` float64 (a copy).
    #[getter]
    fn vertex_area<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let m = self.state.get().inner.engine.mesh();
        let c: Vec<f64> = (0..m.n_vertices()).map(|i| m.vertex_geometry(i).area).collect();
        c.to_pyarray(py)
    }

    /// Outward unit vertex normals, `(N, 3)` float64 (a copy).
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = self.state.get().inner.engine.mesh();
        let n = m.n_vertices();
        let mut a = numpy::ndarray::Array2::<f64>::zeros((n, 3));
        for i in 0..n {
            let v = m.vertex_geometry(i).normal;
            a[[i, 0]] = v.x;
            a[[i, 1]] = v.y;
            a[[i, 2]] = v.z;
        }
        a.to_pyarray(py)
    }

    /// Energy of every conservative term of the current stage, in `k_BT`
    /// (`{"bending": ..., "binding": ..., "adhesion": ...}`, and
    /// `area_constraint`, `stretching`, `pressure`, `volume_constraint`,
    /// `plates` or `substrate` where the scene builds them; the active force
    /// and the shear do work instead and have no energy).
    fn energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.state.get().inner;
        let d = PyDict::new(py);
        let mut err = None;
        s.engine.terms().for_each_total(s.engine.mesh(), &mut |name, e| {
            if let Err(x) = d.set_item(name, e) {
                err = Some(x);
            }
        });
        match err {
            Some(e) => Err(e),
            None => Ok(d),
        }
    }

    /// The observables of the current state (the columns of
    /// `observables.csv`), as a dict: at a frame, the frame's row; between
    /// frames, measured now, with the CoM velocity and the acceptance
    /// rates taken since the last frame.
    fn observables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = &self.state.get().inner;
        let st = &s.st;
        if st.frames.last().is_some_and(|f| f.sweep == s.engine.sweeps()) && st.observables_len > 0 {
            // At a frame: the run's own row (with the CoM velocity and the
            // acceptance rates since the frame before).
            let p = self.dir.join("observables.csv");
            let rows = py.detach(|| analyze::read_observables(&p)).map_err(py_err)?;
            if let Some(last) = rows.last().filter(|r| r.sweep == s.engine.sweeps()) {
                let t =
                    serde_json::to_string(last).map_err(|e| PyRuntimeError::new_err(format!("observables: {e}")))?;
                return json_loads(py, &t);
            }
        }
        let k = s.stage();
        let cx = FrameContext {
            frame: st.frames.len() as u64,
            stage: k,
            sweep: s.engine.sweeps(),
            z_ad: st.scene.adhesion_plane(),
            adhesion_cutoff: st.scene.stages[k].physics.adhesion_cutoff,
            flow: st.flow,
            previous: st.last_com.zip(st.frames.last().map(|f| f.sweep)),
            com_before_recentre: None,
            stats: Some(observables::stats_since(s.engine.stats(), &st.last_stats)),
            energy_drift: None,
            work_sum: Some(s.engine.work_sum()),
        };
        let (obs, _, _) = observables::measure(s.engine.mesh(), s.engine.terms(), &cx);
        let t = serde_json::to_string(&obs).map_err(|e| PyRuntimeError::new_err(format!("observables: {e}")))?;
        json_loads(py, &t)
    }

    /// Acceptance counters since the start of the run, per move type:
    /// `{"vertex": {"attempted", "accepted", "invalid", "forbidden"}, "flip":
    /// {..., "degree_cap"}, "exchange": {...}}`.
    fn acceptance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.state.get().inner.engine.stats();
        let d = PyDict::new(py);
        for (name, m) in [("vertex", &st.vertex), ("flip", &st.flip), ("exchange", &st.exchange)] {
            let e = PyDict::new(py);
            e.set_item("attempted", m.attempted)?;
            e.set_item("accepted", m.accepted)?;
            e.set_item("invalid", m.invalid)?;
            e.set_item("forbidden", m.forbidden)?;
            if name == "flip" {
                e.set_item("degree_cap", st.flip_degree_cap)?;
            }
            d.set_item(name, e)?;
        }
        Ok(d)
    }

    /// Writes the run's checkpoint to `path` (the runner's format).
    fn save_checkpoint(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let src = self.dir.join("checkpoint");
        py.detach(|| {
            let bytes = std::fs::read(&src).map_err(|e| Error::io(&src, "read", &e))?;
            checkpoint::write_atomic(&path, &bytes)
        })
        .map_err(py_err)
    }

    /// Writes the current state as a VTU snapshot (the runner's format and
    /// fields).
    fn write_vtu(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let s = &self.state.get().inner;
        let st = &s.st;
        let k = s.stage();
        let cx = vtu::SnapshotContext {
            sweep: s.engine.sweeps(),
            stage: k,
            frame: st.frames.len().saturating_sub(1) as u64,
            z_ad: st.scene.adhesion_plane(),
            adhesion_cutoff: st.scene.stages[k].physics.adhesion_cutoff,
            flow: st.flow,
            seed: st.scene.seed,
        };
        let clusters = observables::clusters(s.engine.mesh());
        let xml = vtu::snapshot_of(s.engine.mesh(), s.engine.terms(), &cx, &clusters.id);
        py.detach(|| checkpoint::write_atomic(&path, xml.as_bytes()))
            .map_err(py_err)
    }

    fn __repr__(&self) -> String {
        let s = &self.state.get().inner;
        format!(
            "Simulation(N={}, sweep={}/{}, stage={} {:?}, dir={:?})",
            s.engine.mesh().n_vertices(),
            s.engine.sweeps(),
            s.st.scene.total_sweeps(),
            s.stage(),
            s.st.scene.stages[s.stage()].name,
            self.dir
        )
    }
}

/// Makes `dir` ready for a new run: refuses a non-empty one unless `force`,
/// then removes only the runner's own outputs (as `minicell run --force`).
/// Reads a run's `observables.csv` with the runner's reader; returns the
/// rows as JSON text (fields in column order).
#[pyfunction]
fn _read_observables_json(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    py.detach(|| {
        let rows = analyze::read_observables(&path)?;
        serde_json::to_string(&rows).map_err(|e| Error::runtime(format!("{}: {e}", path.display())))
    })
    .map_err(py_err)
}

/// Reads a `.pvd` series index: a list of `(time, file)` pairs.
#[pyfunction]
fn _read_pvd(py: Python<'_>, path: PathBuf) -> PyResult<Vec<(f64, String)>> {
    let e = py.detach(|| vtu::read_pvd(&path)).map_err(py_err)?;
    Ok(e.into_iter().map(|x| (x.time, x.file)).collect())
}

/// Reads a VTU snapshot with the runner's reader.
#[pyfunction]
fn read_vtu<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let d = py.detach(|| vtu::read(&path)).map_err(py_err)?;
    let out = PyDict::new(py);
    let n = d.points.len();
    let pts = ArrayView2::from_shape((n, 3), bytemuck_vec3(&d.points)).expect("3 coordinates per point");
    out.set_item("positions", pts.to_pyarray(py))?;
    let tri = ArrayView2::from_shape((d.triangles.len(), 3), d.triangles.as_flattened()).expect("3 corners");
    out.set_item("triangles", tri.to_pyarray(py))?;
    match &d.spontaneous_curvature {
        Some(c) => {
            out.set_item("spontaneous_curvature", c.to_pyarray(py))?;
            let p: Vec<bool> = c.iter().map(|&x| x != 0.0).collect();
            out.set_item("protein", p.to_pyarray(py))?;
        }
        None => {
            out.set_item("spontaneous_curvature", py.None())?;
            out.set_item("protein", py.None())?;
        }
    }
    out.set_item("sweep", d.sweep)?;
    out.set_item("stage", d.stage)?;
    out.set_item("frame", d.frame)?;
    out.set_item("flow", d.flow.map(|f| (f[0], f[1], f[2])))?;
    Ok(out)
}

/// The `minicell._minicell` module.
#[pymodule]
fn _minicell(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Simulation>()?;
    m.add_class::<State>()?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add_function(wrap_pyfunction!(read_vtu, m)?)?;
    m.add_function(wrap_pyfunction!(_read_observables_json, m)?)?;
    m.add_function(wrap_pyfunction!(_read_pvd, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("GIT_HASH", minicell_runner::GIT_HASH)?;
    Ok(())
}
