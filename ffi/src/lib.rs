//! # minicell-ffi
//!
//! The C ABI of **minicell** (a `cdylib` and a `staticlib`, header
//! `ffi/include/minicell.h`), and the parameter-driven [`Simulation`] type
//! behind it, which Rust hosts may use too.
//!
//! * [`Params`] (`MinicellParams`): every model and move parameter as a
//!   plain struct; or a TOML scene string in the `minicell` runner's format,
//!   read by the runner's own parser ([`scene`]).
//! * [`Simulation`]: build, step, read positions / protein flags /
//!   triangles / per-vertex fields / [`Observables`], set positions and
//!   protein flags, move the substrate, change the shear, active force,
//!   adhesion or step size between steps, add a host term, checkpoint.
//! * [`capi`]: the `extern "C"` functions, with the error protocol
//!   ([`Status`] codes plus a thread-local message, panics caught at the
//!   boundary, NULL checks) and the caller-buffer protocol.
//!
//! The walk-through is `docs/EMBEDDING.md`; the C test program
//! `ffi/tests/c/test.c` exercises every function.
//!
//! ```
//! use minicell_ffi::{Params, Simulation};
//!
//! let scene = "seed = 1\n[mesh]\nnshell = 4\n[proteins]\ncount = 4\n[physics]\nshear_rate = 0.01\n";
//! let mut sim = Simulation::from_scene(scene).unwrap();
//! sim.step(10);
//! sim.set_substrate(sim.params().substrate_height - 0.5).unwrap(); // lower the substrate
//! sim.step(10);
//! assert!(sim.observables().total_energy.is_finite());
//! assert_eq!(sim.params().n_proteins, 4);
//! # let _ = Params::default();
//! ```
#![deny(missing_docs)]

pub mod capi;
pub mod error;
pub mod params;
pub mod scene;
pub mod sim;

pub use error::{last_error_message, last_error_status, Error, Status};
pub use params::{ExternalTerm, Observables, Params};
pub use sim::{Simulation, Terms};

/// The walk-through `docs/EMBEDDING.md`; its Rust code blocks run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../docs/EMBEDDING.md")]
pub struct EmbeddingGuide;
