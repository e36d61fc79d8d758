//! The minicell kernel used from a `#![no_std]` crate: a fixed-size static
//! arena as the global allocator (the mesh is sized once, the MC loop never
//! allocates), a caller-supplied RNG (a seeded xoshiro256++, or the C
//! caller's own generator through a callback), all five terms, and two C
//! entry points.
#![no_std]

use core::alloc::{GlobalAlloc, Layout};
use core::cell::UnsafeCell;
use core::convert::Infallible;
use core::ffi::c_void;
use core::sync::atomic::{AtomicUsize, Ordering};

use minicell_active_force::ActiveForce;
use minicell_adhesion::Adhesion;
use minicell_bending::Bending;
use minicell_binding::Binding;
use minicell_core::rand_core::{Rng, SeedableRng, TryRng};
use minicell_core::{builder, vec3, Constraints, EnergyTerm, Engine, EngineConfig};
use minicell_shear::Shear;

const ARENA_BYTES: usize = 16 << 20;

/// A bump allocator over a static arena: memory is never reused, which is
/// fine because the kernel allocates only while building the mesh.
struct Arena {
    memory: UnsafeCell<[u8; ARENA_BYTES]>,
    used: AtomicUsize,
}

// SAFETY: allocation hands out disjoint ranges, claimed atomically.
unsafe impl Sync for Arena {}

// SAFETY: every returned block is inside the arena, aligned as requested and
// disjoint from all others (the bump offset only grows, claimed by CAS).
unsafe impl GlobalAlloc for Arena {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let base = self.memory.get() as usize;
        let mut used = self.used.load(Ordering::Relaxed);
        loop {
            let start = (base + used + layout.align() - 1) & !(layout.align() - 1);
            let end = start + layout.size();
            if end > base + ARENA_BYTES {
                return core::ptr::null_mut();
            }
            match self
                .used
                .compare_exchange_weak(used, end - base, Ordering::Relaxed, Ordering::Relaxed)
            {
                Ok(_) => return start as *mut u8,
                Err(u) => used = u,
            }
        }
    }
    unsafe fn dealloc(&self, _ptr: *mut u8, _layout: Layout) {}
}

#[global_allocator]
static ALLOCATOR: Arena = Arena {
    memory: UnsafeCell::new([0; ARENA_BYTES]),
    used: AtomicUsize::new(0),
};

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}

/// Runs `sweeps` sweeps of the polar scene on a mesh of `nshell` shells and
/// returns the final bending energy (or a negative code on error).
#[no_mangle]
pub extern "C" fn minicell_no_std_demo(nshell: u32, sweeps: u32, seed: u64) -> f64 {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    polar_scene(nshell, sweeps, &mut rng)
}

/// A random stream supplied by the C caller: `next_u64(state)` returns 64
/// uniformly random bits (the kernel only ever asks through `rand_core`).
struct HostRng {
    next_u64: extern "C" fn(*mut c_void) -> u64,
    state: *mut c_void,
}

impl TryRng for HostRng {
    type Error = Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(((self.next_u64)(self.state) >> 32) as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok((self.next_u64)(self.state))
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let bits = (self.next_u64)(self.state).to_le_bytes();
            chunk.copy_from_slice(&bits[..chunk.len()]);
        }
        Ok(())
    }
}

/// Like [`minicell_no_std_demo`], with the random numbers drawn from the
/// caller's generator `next_u64(state)`.
#[no_mangle]
pub extern "C" fn minicell_no_std_demo_with_rng(
    nshell: u32,
    sweeps: u32,
    next_u64: extern "C" fn(*mut c_void) -> u64,
    state: *mut c_void,
) -> f64 {
    polar_scene(nshell, sweeps, &mut HostRng { next_u64, state })
}

/// The polar scene with all five terms, on any random stream.
fn polar_scene<R: Rng + ?Sized>(nshell: u32, sweeps: u32, rng: &mut R) -> f64 {
    // ANCHOR: kernel
    let Ok(mut mesh) = builder::dipyramid(nshell as usize) else {
        return -1.0;
    };
    let n_proteins = mesh.n_vertices() / 29;
    if mesh.place_random_proteins(n_proteins, 1.0, rng).is_err() {
        return -2.0;
    }
    let z_ad = builder::dipyramid_bottom(nshell as usize);
    let terms = (
        Bending::new(20.0).ok(),
        Binding::new(1.0).ok(),
        ActiveForce::new(2.0).ok(),
        Adhesion::new(3.0, z_ad, 1.0).ok(),
        Shear::new(0.01, 0.0, vec3(1.0, 0.0, 0.0), z_ad).ok(),
    );
    let config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    let Ok(mut engine) = Engine::new(mesh, terms, config) else {
        return -3.0;
    };
    engine.run(sweeps as u64, rng);
    if engine.check_invariants().is_err() {
        return -4.0;
    }
    engine.terms().0.total(engine.mesh()).unwrap_or(-5.0)
    // ANCHOR_END: kernel
}

/// The precompiled `alloc` references the unwinding personality routine even
/// under `panic = "abort"`; with abort it is never called, so a stub that
/// satisfies the linker is enough (a no_std binary on stable has no other way).
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
