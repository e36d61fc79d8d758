#![doc = include_str!("../README.md")]
#![deny(missing_docs)]
// The runner is a std program: the kernel's no_std lints do not apply here.
#![allow(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]

pub mod acceptance;
pub mod analyze;
pub mod check;
pub mod checkpoint;
pub mod collect;
pub mod observables;
pub mod plot;
pub mod reproduce;
pub mod run;
pub mod rundir;
pub mod sweep;
pub mod vtu;

// The scene format, its errors and the terms it builds live in minicell-scene,
// shared with the C ABI; re-exported so that they keep their paths here.
pub use minicell_scene::{error, placement, scene, terms};

pub use error::{Error, ErrorKind, Result};

/// The git commit this binary was built from (`unknown` outside a checkout).
pub const GIT_HASH: &str = env!("MINICELL_GIT_HASH");
