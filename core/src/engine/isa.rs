//! The instruction set the trials run with, chosen at run time.
//!
//! The code of a trial (the serial sweep's loop, a vertex-move trial and
//! its patch geometry, a flip trial past its length test, a checkerboard
//! cube's flip trial) exists twice in
//! an x86-64 build: once for the target's baseline (SSE2, which every
//! x86-64 CPU has), once for the x86-64-v3 level (AVX2, FMA, BMI1/2, LZCNT,
//! MOVBE, F16C and the v2 extensions), which CPUs since 2013 – 2015 have.
//! An engine picks the wider copy when the CPU has it ([`Isa::best`],
//! detected once per process by the `cpufeatures` crate); a host can pin
//! either ([`Engine::set_isa`]).
//!
//! **Why:** the same source compiled for v3 needs 13 – 14 % fewer
//! instructions per sweep at N = 1447 (three-operand AVX encodings instead of
//! SSE2's copy-then-modify pairs, wider loads), docs/PERFORMANCE.md §1.18.
//! A build for `-C target-cpu=x86-64-v3` would give that too, but would not
//! start on an older CPU; this way one binary runs everywhere.
//!
//! **Why the bits are the same:** Rust never contracts `a * b + c` into a
//! fused multiply-add and never reorders floating-point operations, with
//! or without the `fma` feature, so both copies perform the same IEEE
//! operations in the same order and differ only in their encoding. Tests
//! (`core/tests/isa.rs`) run both copies side by side and compare every
//! bit of the state; the trajectory does not depend on the CPU.
//!
//! **Why `unsafe`, and only here:** calling a function compiled for
//! features the CPU lacks is undefined behaviour, so Rust makes every call
//! into a `#[target_feature]` function from baseline code `unsafe`. The
//! whole of the workspace's `unsafe` is the five such calls below.
//! Each is reached only when the engine's `isa` is [`Isa::X86_64V3`], and
//! that value is only ever stored after the detection said yes
//! ([`Isa::best`], [`Engine::set_isa`]).
#![allow(unsafe_code)]

use super::*;

/// An instruction set the trial code can run with ([`Engine::set_isa`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Isa {
    /// The baseline of the target the crate was compiled for.
    Portable,
    /// x86-64-v3: AVX, AVX2, BMI1, BMI2, F16C, FMA, LZCNT, MOVBE, and the
    /// POPCNT and SSE3 – SSE4.2 of v2. Only on x86-64 CPUs that have them.
    X86_64V3,
}

impl Isa {
    /// Every variant, narrowest first.
    pub const ALL: [Isa; 2] = [Isa::Portable, Isa::X86_64V3];

    /// The widest instruction set this CPU supports.
    pub fn best() -> Isa {
        if Isa::X86_64V3.supported() {
            Isa::X86_64V3
        } else {
            Isa::Portable
        }
    }

    /// Whether this CPU (and this build's target) can run the set.
    pub fn supported(self) -> bool {
        match self {
            Isa::Portable => true,
            Isa::X86_64V3 => v3_detected(),
        }
    }

    /// The set of that [`Isa::name`], if any.
    pub fn from_name(name: &str) -> Option<Isa> {
        Isa::ALL.into_iter().find(|i| i.name() == name)
    }

    /// Its name, as written in run manifests: `portable` or `x86-64-v3`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            Isa::X86_64V3 => "x86-64-v3",
        }
    }
}

impl core::fmt::Display for Isa {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// [`Engine::set_isa`] asked for an instruction set this CPU lacks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IsaUnsupported(pub Isa);

impl core::fmt::Display for IsaUnsupported {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "this CPU (or this build's target) lacks the {} instruction set",
            self.0
        )
    }
}

impl core::error::Error for IsaUnsupported {}

#[cfg(target_arch = "x86_64")]
cpufeatures::new!(
    cpu_v3, "avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "lzcnt", "movbe", "popcnt", "sse3", "ssse3", "sse4.1",
    "sse4.2"
);

/// One function of the x86-64-v3 copy: `#[target_feature]` with the
/// features that `cpu_v3` detects, on x86-64 only. One list for all five
/// (an attribute takes no constant, so the list lives here).
macro_rules! v3_copy {
    ($(#[$m:meta])* unsafe fn $($rest:tt)*) => {
        $(#[$m])*
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx,avx2,bmi1,bmi2,f16c,fma,lzcnt,movbe,popcnt,sse3,ssse3,sse4.1,sse4.2")]
        unsafe fn $($rest)*
    };
}

fn v3_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        cpu_v3::init().get()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl<T: EnergyTerm> Engine<T> {
    /// The instruction set the trials run with: [`Isa::best`] unless
    /// [`Engine::set_isa`] chose another. Results do not depend on it.
    #[inline]
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Runs the trials with `isa` from here on (for tests and for hosts
    /// that time the copies); refused if this CPU lacks it. Bit for bit
    /// the same results either way.
    pub fn set_isa(&mut self, isa: Isa) -> Result<(), IsaUnsupported> {
        if !isa.supported() {
            return Err(IsaUnsupported(isa));
        }
        self.isa = isa;
        Ok(())
    }

    /// One sweep of the serial schedule on the engine's instruction set.
    #[inline(always)]
    pub(super) fn sweep_serial_on_isa<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        #[cfg(target_arch = "x86_64")]
        if self.isa == Isa::X86_64V3 {
            // SAFETY: `isa` holds X86_64V3 only where the CPU has every
            // feature of `sweep_serial_v3` (set by `Isa::best` or
            // `set_isa`, both after the detection).
            unsafe { self.sweep_serial_v3(rng) };
            return;
        }
        self.sweep_serial::<R, false>(rng);
    }

    /// One vertex-move trial: the portable copy, or with `V3` the wider
    /// one. A `V3` instance is reached only from code that has already
    /// checked `isa` ([`Engine::try_vertex_move`], `sweep_serial_v3`).
    #[inline(always)]
    pub(super) fn vertex_trial<R: Rng + ?Sized, const V3: bool>(&mut self, i: usize, d: Vec3, rng: &mut R) -> Outcome {
        #[cfg(target_arch = "x86_64")]
        if V3 {
            debug_assert_eq!(self.isa, Isa::X86_64V3);
            // SAFETY: see the doc comment; `isa` is X86_64V3 only after
            // the detection said yes.
            return unsafe { self.try_vertex_move_v3(i, d, rng) };
        }
        self.try_vertex_move_portable(i, d, rng)
    }

    /// [`Self::vertex_move_patch`] in the copy of the trial that calls it.
    #[inline(always)]
    pub(super) fn move_patch<const V3: bool>(mesh: &Mesh, i: usize, sc: &mut Scratch, upto_ring: bool) {
        #[cfg(target_arch = "x86_64")]
        if V3 {
            // SAFETY: a `V3` instance runs only inside
            // `try_vertex_move_v3`, entered after the detection.
            unsafe { Self::vertex_move_patch_v3(mesh, i, sc, upto_ring) };
            return;
        }
        Self::vertex_move_patch(mesh, i, sc, upto_ring);
    }

    /// A flip trial past its length test, in the copy `V3` selects.
    #[inline(always)]
    pub(super) fn flip_in_window<R: Rng + ?Sized, const V3: bool>(&mut self, b: usize, rng: &mut R) -> Outcome {
        #[cfg(target_arch = "x86_64")]
        if V3 {
            debug_assert_eq!(self.isa, Isa::X86_64V3);
            // SAFETY: a `V3` instance is reached only from
            // `Engine::try_flip` or `sweep_serial_v3` with `isa` checked.
            return unsafe { self.try_flip_in_window_v3(b, rng) };
        }
        self.try_flip_in_window(b, rng)
    }

    /// A checkerboard cube's flip trial on the engine's instruction set.
    #[inline(always)]
    pub(super) fn flip_in_cell_on_isa(
        &mut self,
        b: usize,
        plan: &CellPlan,
        c: usize,
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
    ) -> Outcome {
        #[cfg(target_arch = "x86_64")]
        if self.isa == Isa::X86_64V3 {
            // SAFETY: `isa` is X86_64V3 only after the detection said yes.
            return unsafe { self.try_flip_in_cell_v3(b, plan, c, rng) };
        }
        self.try_flip_in_cell(b, plan, c, rng)
    }

    v3_copy! {
        /// # Safety
        /// The CPU must have the x86-64-v3 features ([`Isa::supported`]).
        unsafe fn sweep_serial_v3<R: Rng + ?Sized>(&mut self, rng: &mut R) {
            self.sweep_serial::<R, true>(rng);
        }
    }

    v3_copy! {
        /// # Safety
        /// As [`Self::sweep_serial_v3`].
        unsafe fn try_vertex_move_v3<R: Rng + ?Sized>(&mut self, i: usize, d: Vec3, rng: &mut R) -> Outcome {
            self.try_vertex_move_body::<R, true>(i, d, rng)
        }
    }

    v3_copy! {
        /// # Safety
        /// As [`Self::sweep_serial_v3`].
        unsafe fn vertex_move_patch_v3(mesh: &Mesh, i: usize, sc: &mut Scratch, upto_ring: bool) {
            Self::vertex_move_patch_body(mesh, i, sc, upto_ring);
        }
    }

    v3_copy! {
        /// # Safety
        /// As [`Self::sweep_serial_v3`].
        unsafe fn try_flip_in_window_v3<R: Rng + ?Sized>(&mut self, b: usize, rng: &mut R) -> Outcome {
            self.try_flip_in_window_body(b, rng)
        }
    }

    v3_copy! {
        /// # Safety
        /// As [`Self::sweep_serial_v3`].
        unsafe fn try_flip_in_cell_v3(
            &mut self,
            b: usize,
            plan: &CellPlan,
            c: usize,
            rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
        ) -> Outcome {
            self.try_flip_in_cell(b, plan, c, rng)
        }
    }
}
