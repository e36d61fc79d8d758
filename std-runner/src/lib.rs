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
pub mod error;
pub mod observables;
pub mod placement;
pub mod plot;
pub mod reproduce;
pub mod run;
pub mod rundir;
pub mod scene;
pub mod sweep;
pub mod terms;
pub mod vtu;

pub use error::{Error, ErrorKind, Result};

/// The git commit this binary was built from (`unknown` outside a checkout).
pub const GIT_HASH: &str = env!("MINICELL_GIT_HASH");
