//! # minicell-scene
//!
//! The one definition of a minicell scene: the TOML format ([`scene`]:
//! parsing, validation, the resolved [`scene::Scene`]), the seeded protein
//! placements it names ([`placement`]), the energy terms a stage of it
//! builds ([`terms`]), and the threads that run the checkerboard schedule
//! of one vesicle ([`parallel`]). The `minicell` runner (`minicell-runner`) and the C
//! ABI (`minicell-ffi`) both read scenes through this crate, so a scene
//! means the same to both and a bad one gets the same one-line error
//! ([`error`]). The format is documented in `std-runner/README.md`.
#![deny(missing_docs)]
// A std library: the kernel's no_std lints do not apply here.
#![allow(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

pub mod error;
pub mod parallel;
pub mod placement;
pub mod scene;
pub mod terms;

pub use error::{Error, ErrorKind, Result};
