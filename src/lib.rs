//! # minicell
//!
//! Facade over [`minicell_core`] (re-exported at the root) and, behind one
//! cargo feature each (all on by default), the five energy-term plugins.
#![deny(missing_docs)]

pub use minicell_core::*;
pub use rand_xoshiro;

/// Active protrusive force (feature `active-force`).
#[cfg(feature = "active-force")]
pub use minicell_active_force as active_force;
/// Adhesion to the substrate (feature `adhesion`).
#[cfg(feature = "adhesion")]
pub use minicell_adhesion as adhesion;
/// Discrete Helfrich bending (feature `bending`).
#[cfg(feature = "bending")]
pub use minicell_bending as bending;
/// Protein–protein binding (feature `binding`).
#[cfg(feature = "binding")]
pub use minicell_binding as binding;
/// Shear-flow force (feature `shear`).
#[cfg(feature = "shear")]
pub use minicell_shear as shear;
