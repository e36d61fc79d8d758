//! The `extern "C"` entry points (`minicell_*`).
//!
//! Conventions, shared by every function:
//!
//! * Fallible functions return a [`Status`]; `MINICELL_STATUS_OK` (0) is
//!   success. On failure the message is available on the same thread from
//!   `minicell_last_error()` / `minicell_last_error_message()` until the next
//!   status-returning `minicell_*` call (each of them clears it first; the
//!   error queries themselves do not).
//! * No Rust panic crosses the boundary: each entry point catches it and
//!   returns `MINICELL_STATUS_INTERNAL`; the handle is then *poisoned* and
//!   every later call on it except `minicell_free` returns
//!   `MINICELL_STATUS_POISONED`.
//! * Every pointer argument is checked for NULL.
//! * Output buffers: the caller passes `buf` and its `capacity` in elements;
//!   the function writes the number of elements needed to `*required` (if
//!   `required` is not NULL), then fills `buf` if it is large enough or
//!   returns `MINICELL_STATUS_BUFFER_TOO_SMALL` (writing nothing) if not.
//!   `buf = NULL` with `capacity = 0` is a pure size query and succeeds.
//! * A handle is not thread-safe: use one handle from one thread at a time
//!   (distinct handles on distinct threads are independent).

use core::cell::Cell;
use core::ffi::{c_char, c_void, CStr};
use core::panic::AssertUnwindSafe;
use std::panic::catch_unwind;

use minicell::{vec3, Delta, EnergyTerm, Mesh, Requirements, Vec3, VertexMove};

use crate::error::{clear_last_error, last_error_status, last_message_ptr, set_last_error, with_last_message};
use crate::error::{Error, Status};
use crate::params::{ExternalTerm, ExternalTotalFn, Observables, Params, MINICELL_ABI_VERSION};
use crate::sim::Simulation;

/// An opaque simulation handle (`MinicellSim` in C), created by
/// `minicell_create*` and released by `minicell_free`.
pub struct Sim {
    sim: Simulation,
    poisoned: Cell<bool>,
}

// `Vec3` (nalgebra's `Matrix<f64, U3, U1, ArrayStorage<f64, 3, 1>>`) is
// `#[repr(C)]` around a `#[repr(transparent)]` `[[f64; 3]; 1]`: three
// contiguous doubles. The casts below rely on it; check what we can.
const _: () = assert!(core::mem::size_of::<Vec3>() == 3 * core::mem::size_of::<f64>());
const _: () = assert!(core::mem::align_of::<Vec3>() == core::mem::align_of::<f64>());

/// The positions as `3N` contiguous doubles (no copy).
pub(crate) fn positions_as_f64(p: &[Vec3]) -> &[f64] {
    // SAFETY: `Vec3` has the layout of `[f64; 3]` (see the assertions above),
    // so `p` is `3 · p.len()` initialised, aligned, contiguous doubles that
    // live as long as `p`.
    unsafe { core::slice::from_raw_parts(p.as_ptr().cast::<f64>(), 3 * p.len()) }
}

// ---------------------------------------------------------------------------
// the boundary: panics, NULLs, buffers
// ---------------------------------------------------------------------------

fn panic_message(payload: &(dyn core::any::Any + Send)) -> &str {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s
    } else {
        "unknown panic payload"
    }
}

/// Turns the outcome of an entry point into its status, recording the error.
fn finish(func: &str, r: std::thread::Result<Result<(), Error>>) -> Status {
    match r {
        Ok(Ok(())) => Status::Ok,
        Ok(Err(e)) => {
            set_last_error(&Error::new(e.status, format!("{func}: {}", e.message)));
            e.status
        }
        Err(payload) => {
            let msg = format!(
                "{func}: internal error (a Rust panic was caught at the C boundary): {}",
                panic_message(&*payload)
            );
            set_last_error(&Error::new(Status::Internal, msg));
            Status::Internal
        }
    }
}

/// Runs a handle-free entry point.
fn guard(func: &str, f: impl FnOnce() -> Result<(), Error>) -> Status {
    clear_last_error();
    finish(func, catch_unwind(AssertUnwindSafe(f)))
}

/// Runs an entry point on a live handle; poisons it on an internal error.
///
/// # Safety
/// `sim` is NULL or a handle from `minicell_create*` not yet freed and not
/// in use by another thread.
unsafe fn with_sim(func: &str, sim: *mut Sim, f: impl FnOnce(&mut Simulation) -> Result<(), Error>) -> Status {
    clear_last_error();
    if sim.is_null() {
        return finish(func, Ok(Err(Error::null("sim"))));
    }
    // SAFETY: non-NULL, and by the caller's contract a live, exclusively
    // used handle created by `Box::into_raw` in `minicell_create*`.
    let handle = unsafe { &mut *sim };
    if handle.poisoned.get() {
        return finish(
            func,
            Ok(Err(Error::new(
                Status::Poisoned,
                "the handle is poisoned by an earlier internal error; free it",
            ))),
        );
    }
    let r = catch_unwind(AssertUnwindSafe(|| f(&mut handle.sim)));
    if matches!(
        r,
        Err(_)
            | Ok(Err(Error {
                status: Status::Internal,
                ..
            }))
    ) {
        handle.poisoned.set(true);
    }
    finish(func, r)
}

/// Read-only variant of [`with_sim`] (a `const MinicellSim *` in C).
///
/// # Safety
/// As for [`with_sim`]; the handle may be shared with other read-only calls
/// on the same thread.
unsafe fn with_sim_ref(func: &str, sim: *const Sim, f: impl FnOnce(&Simulation) -> Result<(), Error>) -> Status {
    clear_last_error();
    if sim.is_null() {
        return finish(func, Ok(Err(Error::null("sim"))));
    }
    // SAFETY: non-NULL, and by the caller's contract a live handle; only
    // shared access happens here (`poisoned` is a `Cell`).
    let handle = unsafe { &*sim };
    if handle.poisoned.get() {
        return finish(
            func,
            Ok(Err(Error::new(
                Status::Poisoned,
                "the handle is poisoned by an earlier internal error; free it",
            ))),
        );
    }
    let r = catch_unwind(AssertUnwindSafe(|| f(&handle.sim)));
    if matches!(
        r,
        Err(_)
            | Ok(Err(Error {
                status: Status::Internal,
                ..
            }))
    ) {
        handle.poisoned.set(true);
    }
    finish(func, r)
}

/// Element types whose all-zero bit pattern is a valid value.
trait Zeroable: Copy {}
impl Zeroable for f64 {}
impl Zeroable for u32 {}
impl Zeroable for u8 {}
impl Zeroable for c_char {}

/// The output-buffer protocol (see the module docs): reports `len` through
/// `required`, then lets `fill` write exactly `len` elements into `buf`.
///
/// # Safety
/// `buf` is NULL or valid for writes of `capacity` elements of `T`;
/// `required` is NULL or valid for one write.
unsafe fn out_buffer<T: Zeroable>(
    what: &str,
    len: usize,
    buf: *mut T,
    capacity: usize,
    required: *mut usize,
    fill: impl FnOnce(&mut [T]) -> Result<(), Error>,
) -> Result<(), Error> {
    if !required.is_null() {
        // SAFETY: non-NULL and, by the contract, valid for one write.
        unsafe { required.write(len) };
    }
    if buf.is_null() {
        return if capacity == 0 { Ok(()) } else { Err(Error::null("buf")) };
    }
    if capacity < len {
        return Err(Error::new(
            Status::BufferTooSmall,
            format!("the buffer holds {capacity} {what}, {len} are needed"),
        ));
    }
    // SAFETY: `buf` is valid for `capacity >= len` writes of `T` (contract);
    // zeroing first makes the elements initialised (zero is a valid `T`),
    // so a `&mut [T]` over them is sound for the duration of `fill`.
    let out = unsafe {
        core::ptr::write_bytes(buf, 0, len);
        core::slice::from_raw_parts_mut(buf, len)
    };
    fill(out)
}

/// An input array of `len` elements (NULL is allowed only for `len == 0`).
///
/// # Safety
/// `ptr` is NULL or valid for reads of `len` elements of `T`, unchanged
/// during the call.
unsafe fn in_slice<'a, T>(what: &str, ptr: *const T, len: usize) -> Result<&'a [T], Error> {
    if ptr.is_null() {
        return if len == 0 { Ok(&[]) } else { Err(Error::null(what)) };
    }
    // SAFETY: non-NULL and valid for `len` reads by the contract.
    Ok(unsafe { core::slice::from_raw_parts(ptr, len) })
}

/// A NUL-terminated UTF-8 input string.
///
/// # Safety
/// `ptr` is NULL or a NUL-terminated string, unchanged during the call.
unsafe fn in_str<'a>(what: &str, ptr: *const c_char) -> Result<&'a str, Error> {
    if ptr.is_null() {
        return Err(Error::null(what));
    }
    // SAFETY: non-NULL and NUL-terminated by the contract.
    let s = unsafe { CStr::from_ptr(ptr) };
    s.to_str()
        .map_err(|e| Error::invalid(format!("`{what}` is not valid UTF-8: {e}")))
}

/// Writes `v` to an out-parameter.
///
/// # Safety
/// `ptr` is NULL or valid for one write of `T`.
unsafe fn out_value<T>(what: &str, ptr: *mut T, v: T) -> Result<(), Error> {
    if ptr.is_null() {
        return Err(Error::null(what));
    }
    // SAFETY: non-NULL and valid for one write by the contract.
    unsafe { ptr.write(v) };
    Ok(())
}

/// Shared tail of the constructors: NULL-checks and clears `out`, builds,
/// and hands the new handle over.
///
/// # Safety
/// `out` is NULL or valid for one write of a pointer.
unsafe fn create(func: &str, out: *mut *mut Sim, build: impl FnOnce() -> Result<Simulation, Error>) -> Status {
    guard(func, || {
        if out.is_null() {
            return Err(Error::null("out"));
        }
        // SAFETY: non-NULL and valid for one write by the contract.
        unsafe { out.write(core::ptr::null_mut()) };
        let sim = build()?;
        let handle = Box::into_raw(Box::new(Sim {
            sim,
            poisoned: Cell::new(false),
        }));
        // SAFETY: as above.
        unsafe { out.write(handle) };
        Ok(())
    })
}

// ---------------------------------------------------------------------------
// the host's external term
// ---------------------------------------------------------------------------

/// A host term made of C callbacks ([`ExternalTerm`]).
struct CallbackTerm {
    delta: unsafe extern "C" fn(*mut c_void, u32, *const f64, *const f64, u32) -> f64,
    total: ExternalTotalFn,
    user_data: *mut c_void,
    is_work: bool,
}

impl EnergyTerm for CallbackTerm {
    fn name(&self) -> &'static str {
        "external"
    }

    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }

    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        let old = [mv.old_position.x, mv.old_position.y, mv.old_position.z];
        let new = [mv.new_position.x, mv.new_position.y, mv.new_position.z];
        // SAFETY: the host registered `delta` and `user_data` through
        // `minicell_set_external_term`, whose contract makes them valid for
        // these arguments while the term is installed; `old` and `new` are
        // 3 doubles alive for the call.
        let d = unsafe {
            (self.delta)(
                self.user_data,
                mv.vertex as u32,
                old.as_ptr(),
                new.as_ptr(),
                u32::from(mesh.is_protein(mv.vertex)),
            )
        };
        if self.is_work {
            Delta::work(d)
        } else {
            Delta::energy(d)
        }
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        let total = self.total?;
        let p = positions_as_f64(mesh.positions());
        // SAFETY: as in `vertex_move`; `p` is `3 · N` doubles alive for the call.
        Some(unsafe { total(self.user_data, p.as_ptr(), mesh.n_vertices()) })
    }
}

// ---------------------------------------------------------------------------
// library information and errors
// ---------------------------------------------------------------------------

/// The ABI version of the library (compare with `MINICELL_ABI_VERSION` of
/// the header you compiled against).
#[no_mangle]
pub extern "C" fn minicell_abi_version() -> u32 {
    MINICELL_ABI_VERSION
}

/// The library version, a static NUL-terminated string such as `"0.1.0"`.
#[no_mangle]
pub extern "C" fn minicell_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The name of a status code (`"MINICELL_STATUS_SCENE"`, …) as a static
/// string; `"MINICELL_STATUS_UNKNOWN"` for a value that is not a status.
#[no_mangle]
pub extern "C" fn minicell_status_name(status: i32) -> *const c_char {
    let s = match status {
        0 => Status::Ok,
        1 => Status::NullPointer,
        2 => Status::InvalidArgument,
        3 => Status::Scene,
        4 => Status::BufferTooSmall,
        5 => Status::Constraint,
        6 => Status::Checkpoint,
        7 => Status::Poisoned,
        8 => Status::Internal,
        _ => return c"MINICELL_STATUS_UNKNOWN".as_ptr(),
    };
    s.name().as_ptr()
}

/// The status of the last `minicell_*` call on this thread that reported
/// an error, or `MINICELL_STATUS_OK` if the last call succeeded.
#[no_mangle]
pub extern "C" fn minicell_last_error_code() -> Status {
    catch_unwind(last_error_status).unwrap_or(Status::Internal)
}

/// The message of the last error on this thread ("" after a success), as a
/// NUL-terminated UTF-8 string owned by the library. It stays valid until
/// the next `minicell_*` call on this thread; copy it if you need it longer.
#[no_mangle]
pub extern "C" fn minicell_last_error() -> *const c_char {
    catch_unwind(last_message_ptr).unwrap_or(c"internal error while reading the last error".as_ptr())
}

/// Copies the last error message of this thread into `buf` (at most
/// `capacity` bytes including the terminating NUL, truncated if needed;
/// `buf` may be NULL when `capacity` is 0) and returns the message length
/// in bytes without the NUL, like `snprintf`.
///
/// # Safety
/// `buf` is NULL or valid for writes of `capacity` bytes.
#[no_mangle]
pub unsafe extern "C" fn minicell_last_error_message(buf: *mut c_char, capacity: usize) -> usize {
    let r = catch_unwind(AssertUnwindSafe(|| {
        with_last_message(|m| {
            let bytes = m.to_bytes();
            if !buf.is_null() && capacity > 0 {
                let n = bytes.len().min(capacity - 1);
                // SAFETY: `buf` is valid for `capacity > n` byte writes (contract);
                // source and destination cannot overlap (the source is ours).
                unsafe {
                    core::ptr::copy_nonoverlapping(bytes.as_ptr().cast::<c_char>(), buf, n);
                    buf.add(n).write(0);
                }
            }
            bytes.len()
        })
    }));
    r.unwrap_or(0)
}

// ---------------------------------------------------------------------------
// parameters and construction
// ---------------------------------------------------------------------------

/// Fills `*out` with the defaults (the paper's polar scene without shear,
/// `nshell = 17`; see `MinicellParams`).
///
/// # Safety
/// `out` is NULL or valid for one write of `MinicellParams`.
#[no_mangle]
pub unsafe extern "C" fn minicell_params_default(out: *mut Params) -> Status {
    guard("minicell_params_default", || {
        // SAFETY: `out` is NULL or valid for one write (contract).
        unsafe { out_value("out", out, Params::default()) }
    })
}

/// Lays the keys of a TOML `scene` (the `minicell` runner's format) over
/// `*params` (initialise it with `minicell_params_default` first): the
/// scene's keys replace the fields they name, the others stay. On error
/// (`MINICELL_STATUS_SCENE`, the runner's message naming the line or key)
/// `*params` is unchanged.
///
/// # Safety
/// `params` is NULL or a valid, initialised `MinicellParams`; `scene` is
/// NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn minicell_params_apply_scene(params: *mut Params, scene: *const c_char) -> Status {
    guard("minicell_params_apply_scene", || {
        if params.is_null() {
            return Err(Error::null("params"));
        }
        // SAFETY: the string argument is NULL or NUL-terminated (contract).
        let text = unsafe { in_str("scene", scene) }?;
        // SAFETY: non-NULL, valid and initialised by the contract.
        let base = unsafe { params.read() };
        let p = crate::scene::parse_onto(text, base)?;
        // SAFETY: as above.
        unsafe { params.write(p) };
        Ok(())
    })
}

/// Creates a simulation from parameters: the dipyramid of `nshell` shells
/// with `n_proteins` random proteins and the terms of non-zero strength.
/// On failure `*out` is set to NULL.
///
/// # Safety
/// `params` is NULL or a valid `MinicellParams`; `out` is NULL or valid for
/// one pointer write.
#[no_mangle]
pub unsafe extern "C" fn minicell_create(params: *const Params, out: *mut *mut Sim) -> Status {
    let f = || {
        if params.is_null() {
            return Err(Error::null("params"));
        }
        // SAFETY: non-NULL and valid by the contract.
        let p = unsafe { params.read() };
        Simulation::new(&p)
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { create("minicell_create", out, f) }
}

/// Creates a simulation from a TOML scene string in the `minicell` runner's
/// format, read by the runner's parser: a key it leaves out has the runner's
/// default (an absent strength: the term is not built). `seed` and
/// `mesh.nshell` are required, `run.sweeps` is not (the host steps).
///
/// # Safety
/// `scene` is NULL or a NUL-terminated string; `out` is NULL or valid for
/// one pointer write.
#[no_mangle]
pub unsafe extern "C" fn minicell_create_from_scene(scene: *const c_char, out: *mut *mut Sim) -> Status {
    let f = || {
        // SAFETY: the string argument is NULL or NUL-terminated (contract).
        let text = unsafe { in_str("scene", scene) }?;
        Simulation::from_scene(text)
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { create("minicell_create_from_scene", out, f) }
}

/// Creates a simulation on the host's own closed mesh: `n_vertices`
/// positions (`3 · n_vertices` doubles) and `n_triangles` triangles
/// (`3 · n_triangles` vertex indices, counter-clockwise seen from outside).
/// `params->nshell` is ignored; a NaN `substrate_height` means the lowest
/// vertex. The mesh must satisfy the constraints (bonds in `[1, l_max]`,
/// vertices at least 1 apart).
///
/// # Safety
/// `params` is NULL or valid; `positions` and `triangles` are NULL or valid
/// for the given lengths; `out` is NULL or valid for one pointer write.
#[no_mangle]
pub unsafe extern "C" fn minicell_create_with_mesh(
    params: *const Params,
    positions: *const f64,
    n_vertices: usize,
    triangles: *const u32,
    n_triangles: usize,
    out: *mut *mut Sim,
) -> Status {
    let f = || {
        if params.is_null() {
            return Err(Error::null("params"));
        }
        let len = |n: usize, what: &str| {
            n.checked_mul(3)
                .ok_or_else(|| Error::invalid(format!("{what} = {n} is too large")))
        };
        // SAFETY: the array argument is NULL or valid for the given length (contract).
        let pos = unsafe { in_slice("positions", positions, len(n_vertices, "n_vertices")?) }?;
        // SAFETY: the array argument is NULL or valid for the given length (contract).
        let tri = unsafe { in_slice("triangles", triangles, len(n_triangles, "n_triangles")?) }?;
        let pos: Vec<Vec3> = pos.chunks_exact(3).map(|c| vec3(c[0], c[1], c[2])).collect();
        let tri: Vec<[u32; 3]> = tri.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let mesh = Mesh::from_triangles(&pos, &tri)?;
        // SAFETY: non-NULL and valid by the contract.
        let p = unsafe { params.read() };
        Simulation::with_mesh(&p, mesh)
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { create("minicell_create_with_mesh", out, f) }
}

/// Restores a simulation from a checkpoint written by
/// `minicell_save_checkpoint` (NUL-terminated JSON). The continued run is
/// bit-identical to an uninterrupted one; an external term must be
/// registered again.
///
/// # Safety
/// `checkpoint` is NULL or a NUL-terminated string; `out` is NULL or valid
/// for one pointer write.
#[no_mangle]
pub unsafe extern "C" fn minicell_create_from_checkpoint(checkpoint: *const c_char, out: *mut *mut Sim) -> Status {
    let f = || {
        // SAFETY: the string argument is NULL or NUL-terminated (contract).
        let text = unsafe { in_str("checkpoint", checkpoint) }?;
        Simulation::from_checkpoint(text)
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { create("minicell_create_from_checkpoint", out, f) }
}

/// Releases a simulation (NULL is a no-op). The handle must not be used
/// afterwards.
///
/// # Safety
/// `sim` is NULL or a handle from `minicell_create*` not yet freed.
#[no_mangle]
pub unsafe extern "C" fn minicell_free(sim: *mut Sim) {
    if sim.is_null() {
        return;
    }
    // SAFETY: by the contract `sim` came from `Box::into_raw` and is freed once.
    let b = unsafe { Box::from_raw(sim) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
}

// ---------------------------------------------------------------------------
// stepping and reading
// ---------------------------------------------------------------------------

/// Runs `sweeps` Monte Carlo sweeps (one sweep: `N` vertex moves, `3N` bond
/// flips, optional protein exchanges; MODEL.md §4.4).
///
/// # Safety
/// `sim` is NULL or a live handle used by no other thread.
#[no_mangle]
pub unsafe extern "C" fn minicell_step(sim: *mut Sim, sweeps: u64) -> Status {
    let f = |s: &mut Simulation| {
        s.step(sweeps);
        Ok(())
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim("minicell_step", sim, f) }
}

/// Copies the current parameters into `*out`: setters applied, the
/// substrate height resolved, `n_proteins` the actual protein count.
///
/// # Safety
/// `sim` is NULL or a live handle; `out` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_params(sim: *const Sim, out: *mut Params) -> Status {
    let f = |s: &Simulation| {
        // SAFETY: `out` is NULL or valid for one write (contract).
        unsafe { out_value("out", out, *s.params()) }
    };
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim_ref("minicell_get_params", sim, f) }
}

/// Writes the numbers of vertices, triangles and bonds (each pointer may
/// be NULL). Triangles and bonds are `2N − 4` and `3N − 6` on a closed
/// surface; flips change which vertices they join, never how many.
///
/// # Safety
/// `sim` is NULL or a live handle; each out-pointer is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_sizes(
    sim: *const Sim,
    n_vertices: *mut usize,
    n_triangles: *mut usize,
    n_bonds: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let m = s.mesh();
        for (p, v) in [
            (n_vertices, m.n_vertices()),
            (n_triangles, m.n_triangles()),
            (n_bonds, m.n_bonds()),
        ] {
            if !p.is_null() {
                // SAFETY: non-NULL and valid for one write by the contract.
                unsafe { p.write(v) };
            }
        }
        Ok(())
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_get_sizes", sim, f) }
}

/// Copies the positions, `x0 y0 z0 x1 …` (`3N` doubles), into `buf`.
///
/// # Safety
/// `sim` is NULL or a live handle; `buf` is NULL or valid for `capacity`
/// doubles; `required` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_positions(
    sim: *const Sim,
    buf: *mut f64,
    capacity: usize,
    required: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let p = positions_as_f64(s.mesh().positions());
        // SAFETY: `buf` is NULL or valid for `capacity` elements, `required` NULL or valid (contract).
        unsafe {
            out_buffer("doubles", p.len(), buf, capacity, required, |o| {
                o.copy_from_slice(p);
                Ok(())
            })
        }
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_get_positions", sim, f) }
}

/// Zero-copy view of the positions: `*data` receives a pointer to `3N`
/// doubles owned by the library and `*n_vertices` the count `N`. The view
/// is read-only and valid until the next call that changes the state
/// (`minicell_step`, any `minicell_set_*`, `minicell_recenter_xy`,
/// `minicell_free`).
///
/// # Safety
/// `sim` is NULL or a live handle; `data` and `n_vertices` are NULL or valid
/// for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_positions_view(
    sim: *const Sim,
    data: *mut *const f64,
    n_vertices: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let p = s.mesh().positions();
        // SAFETY: the out-pointers are NULL or valid for one write (contract).
        unsafe {
            out_value("data", data, positions_as_f64(p).as_ptr())?;
            out_value("n_vertices", n_vertices, p.len())
        }
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_positions_view", sim, f) }
}

/// Copies the protein flags (`N` bytes, 1 = protein vertex, 0 = bare).
///
/// # Safety
/// `sim` is NULL or a live handle; `buf` is NULL or valid for `capacity`
/// bytes; `required` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_protein_flags(
    sim: *const Sim,
    buf: *mut u8,
    capacity: usize,
    required: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let f = s.mesh().protein_flags();
        // SAFETY: `buf` is NULL or valid for `capacity` elements, `required` NULL or valid (contract).
        unsafe {
            out_buffer("bytes", f.len(), buf, capacity, required, |o| {
                for (d, &p) in o.iter_mut().zip(f) {
                    *d = u8::from(p);
                }
                Ok(())
            })
        }
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_get_protein_flags", sim, f) }
}

/// Copies the triangles (`3 · n_triangles` vertex indices, each triangle
/// counter-clockwise seen from outside). Bond flips change them: read them
/// again after every `minicell_step`.
///
/// # Safety
/// `sim` is NULL or a live handle; `buf` is NULL or valid for `capacity`
/// indices; `required` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_triangles(
    sim: *const Sim,
    buf: *mut u32,
    capacity: usize,
    required: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let t = s.mesh().triangles();
        // SAFETY: `buf` is NULL or valid for `capacity` elements, `required` NULL or valid (contract).
        unsafe {
            out_buffer("indices", 3 * t.len(), buf, capacity, required, |o| {
                for (d, c) in o.chunks_exact_mut(3).zip(t) {
                    d.copy_from_slice(c);
                }
                Ok(())
            })
        }
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_get_triangles", sim, f) }
}

/// Copies the bonds (`2 · n_bonds` vertex indices, smaller index first).
///
/// # Safety
/// `sim` is NULL or a live handle; `buf` is NULL or valid for `capacity`
/// indices; `required` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_bonds(
    sim: *const Sim,
    buf: *mut u32,
    capacity: usize,
    required: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let b = s.mesh().bonds();
        // SAFETY: `buf` is NULL or valid for `capacity` elements, `required` NULL or valid (contract).
        unsafe {
            out_buffer("indices", 2 * b.len(), buf, capacity, required, |o| {
                for (d, c) in o.chunks_exact_mut(2).zip(b) {
                    d.copy_from_slice(c);
                }
                Ok(())
            })
        }
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_get_bonds", sim, f) }
}

/// Copies a per-vertex field `MINICELL_FIELD_*` (normals, areas,
/// curvatures, spontaneous curvatures, active or shear forces): 1 or 3
/// doubles per vertex.
///
/// # Safety
/// `sim` is NULL or a live handle; `buf` is NULL or valid for `capacity`
/// doubles; `required` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_vertex_field(
    sim: *const Sim,
    field: u32,
    buf: *mut f64,
    capacity: usize,
    required: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let len = Simulation::field_width(field)? * s.mesh().n_vertices();
        // SAFETY: `buf` is NULL or valid for `capacity` elements, `required` NULL or valid (contract).
        unsafe {
            out_buffer("doubles", len, buf, capacity, required, |o| {
                s.write_vertex_field(field, o)
            })
        }
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_get_vertex_field", sim, f) }
}

/// Fills `*out` with the observables of the current state (energies,
/// centre of mass, total forces, adhesion, acceptance rates; O(N)).
///
/// # Safety
/// `sim` is NULL or a live handle; `out` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_get_observables(sim: *const Sim, out: *mut Observables) -> Status {
    let f = |s: &Simulation| {
        // SAFETY: `out` is NULL or valid for one write (contract).
        unsafe { out_value("out", out, s.observables()) }
    };
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim_ref("minicell_get_observables", sim, f) }
}

/// Writes a checkpoint (JSON, NUL-terminated) into `buf`; `*required` is
/// its size in bytes including the NUL. Query the size with `buf = NULL,
/// capacity = 0` first.
///
/// # Safety
/// `sim` is NULL or a live handle; `buf` is NULL or valid for `capacity`
/// bytes; `required` is NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn minicell_save_checkpoint(
    sim: *const Sim,
    buf: *mut c_char,
    capacity: usize,
    required: *mut usize,
) -> Status {
    let f = |s: &Simulation| {
        let json = s.save_state()?;
        let bytes = json.as_bytes();
        // SAFETY: `buf` is NULL or valid for `capacity` elements, `required` NULL or valid (contract).
        unsafe {
            out_buffer("bytes", bytes.len() + 1, buf, capacity, required, |o| {
                for (d, &b) in o.iter_mut().zip(bytes) {
                    *d = b as c_char;
                }
                Ok(())
            })
        }
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim_ref("minicell_save_checkpoint", sim, f) }
}

/// Checks every invariant (topology, bond window, minimal distance, wall,
/// caches); a failure is a kernel bug and returns `MINICELL_STATUS_INTERNAL`.
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_check_invariants(sim: *const Sim) -> Status {
    let f = |s: &Simulation| s.check_invariants();
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim_ref("minicell_check_invariants", sim, f) }
}

// ---------------------------------------------------------------------------
// changing the state between steps
// ---------------------------------------------------------------------------

/// Replaces every position (`len` must be `3N`) after checking the bond
/// window, the minimal distance and the wall; on failure
/// (`MINICELL_STATUS_CONSTRAINT`, naming the offending vertices) nothing
/// changes. The topology is kept.
///
/// # Safety
/// `sim` is NULL or a live handle; `xyz` is NULL or valid for `len` doubles.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_positions(sim: *mut Sim, xyz: *const f64, len: usize) -> Status {
    let f = |s: &mut Simulation| {
        // SAFETY: the array argument is NULL or valid for the given length (contract).
        let d = unsafe { in_slice("xyz", xyz, len) }?;
        let n = s.mesh().n_vertices();
        if len != 3 * n {
            return Err(Error::invalid(format!(
                "len = {len} doubles, expected 3 x {n} vertices = {}",
                3 * n
            )));
        }
        let p: Vec<Vec3> = d.chunks_exact(3).map(|c| vec3(c[0], c[1], c[2])).collect();
        s.set_positions(&p)
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim("minicell_set_positions", sim, f) }
}

/// Sets the protein flags (`len` must be `N`; non-zero = protein with the
/// spontaneous curvature `c0` of the parameters).
///
/// # Safety
/// `sim` is NULL or a live handle; `flags` is NULL or valid for `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_protein_flags(sim: *mut Sim, flags: *const u8, len: usize) -> Status {
    let f = |s: &mut Simulation| {
        // SAFETY: the array argument is NULL or valid for the given length (contract).
        let f = unsafe { in_slice("flags", flags, len) }?;
        let f: Vec<bool> = f.iter().map(|&b| b != 0).collect();
        s.set_protein_flags(&f)
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim("minicell_set_protein_flags", sim, f) }
}

/// Moves the substrate plane to height `z`: the hard wall, the adhesion
/// plane and the reference height of the shear profile move together. Fails
/// with `MINICELL_STATUS_CONSTRAINT`, changing nothing, if a vertex would be
/// below the plane (lower the substrate freely; raise it only up to the
/// lowest vertex).
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_substrate(sim: *mut Sim, z: f64) -> Status {
    let f = |s: &mut Simulation| s.set_substrate(z);
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim("minicell_set_substrate", sim, f) }
}

/// Sets the shear profile: gradient `rate` (`a ≥ 0`), offset `offset`
/// (`b ≥ 0`) and horizontal flow direction `(dir_x, dir_y)` (non-zero;
/// normalised). `rate = offset = 0` switches the shear off.
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_shear(sim: *mut Sim, rate: f64, offset: f64, dir_x: f64, dir_y: f64) -> Status {
    let f = |s: &mut Simulation| s.set_shear(rate, offset, [dir_x, dir_y]);
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim("minicell_set_shear", sim, f) }
}

/// Sets the active force `F ≥ 0` per protein vertex (0 switches it off).
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_active_force(sim: *mut Sim, force: f64) -> Status {
    let f = |s: &mut Simulation| s.set_active_force(force);
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim("minicell_set_active_force", sim, f) }
}

/// Sets the adhesion strength `E_ad ≥ 0` (0 switches it off) and range `δz > 0`.
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_adhesion(sim: *mut Sim, strength: f64, cutoff: f64) -> Status {
    let f = |s: &mut Simulation| s.set_adhesion(strength, cutoff);
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim("minicell_set_adhesion", sim, f) }
}

/// Sets the maximal trial displacement `s > 0`.
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_step_size(sim: *mut Sim, step_size: f64) -> Status {
    let f = |s: &mut Simulation| s.set_step_size(step_size);
    // SAFETY: `sim` is NULL or a live handle (contract).
    unsafe { with_sim("minicell_set_step_size", sim, f) }
}

/// Installs the host's external term (copied; `term->delta` must not be
/// NULL), replacing any previous one, or removes it with `term = NULL`.
///
/// # Safety
/// `sim` is NULL or a live handle; `term` is NULL or a valid
/// `MinicellExternalTerm` whose callbacks and `user_data` stay valid while
/// it is installed and behave as documented there.
#[no_mangle]
pub unsafe extern "C" fn minicell_set_external_term(sim: *mut Sim, term: *const ExternalTerm) -> Status {
    let f = |s: &mut Simulation| {
        if term.is_null() {
            s.set_external_term(None);
            return Ok(());
        }
        // SAFETY: non-NULL and valid by the contract.
        let t = unsafe { term.read() };
        let delta = t.delta.ok_or_else(|| Error::null("term->delta"))?;
        s.set_external_term(Some(Box::new(CallbackTerm {
            delta,
            total: t.total,
            user_data: t.user_data,
            is_work: t.is_work != 0,
        })));
        Ok(())
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim("minicell_set_external_term", sim, f) }
}

/// Translates the vesicle so that its centre of mass is at `x = y = 0` (z
/// untouched).
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_recenter_xy(sim: *mut Sim) -> Status {
    let f = |s: &mut Simulation| {
        s.recenter_xy();
        Ok(())
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim("minicell_recenter_xy", sim, f) }
}

/// Resets the move counters behind the acceptance rates.
///
/// # Safety
/// `sim` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn minicell_reset_stats(sim: *mut Sim) -> Status {
    let f = |s: &mut Simulation| {
        s.reset_stats();
        Ok(())
    };
    // SAFETY: the pointer arguments satisfy this function's contract.
    unsafe { with_sim("minicell_reset_stats", sim, f) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_is_caught_reported_and_poisons_the_handle() {
        let p = Params {
            nshell: 3,
            n_proteins: 2,
            ..Params::default()
        };
        let mut sim: *mut Sim = core::ptr::null_mut();
        // SAFETY: valid pointers to locals.
        assert_eq!(unsafe { minicell_create(&p, &mut sim) }, Status::Ok);
        // SAFETY: `sim` is live.
        let st = unsafe { with_sim("test_entry", sim, |_| panic!("boom")) };
        assert_eq!(st, Status::Internal);
        assert_eq!(last_error_status(), Status::Internal);
        let msg = crate::error::last_error_message();
        assert!(
            msg.starts_with("test_entry: internal error") && msg.ends_with("boom"),
            "{msg}"
        );
        // SAFETY: `sim` is live.
        assert_eq!(unsafe { minicell_step(sim, 1) }, Status::Poisoned);
        let mut obs = Observables::default();
        // SAFETY: `sim` is live, `obs` a local.
        assert_eq!(unsafe { minicell_get_observables(sim, &mut obs) }, Status::Poisoned);
        // SAFETY: `sim` is live and freed once.
        unsafe { minicell_free(sim) };
    }

    #[test]
    fn handle_free_panics_are_caught_too() {
        assert_eq!(guard("f", || panic!("{}", String::from("owned"))), Status::Internal);
        assert!(crate::error::last_error_message().ends_with("owned"));
        assert_eq!(guard("f", || Ok(())), Status::Ok);
        assert_eq!(crate::error::last_error_message(), "");
    }
}
