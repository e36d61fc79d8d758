//! # minicell
//!
//! Facade over [`minicell_core`] (re-exported at the root) and, behind one
//! cargo feature each (all on by default), the nine energy-term plugins;
//! [`stats`] holds the error of a mean over correlated frames (blocking)
//! that the runner's verdicts and the validation tests share.
#![deny(missing_docs)]

pub use minicell_core::*;
pub use rand_xoshiro;

pub mod stats;

/// Active protrusive force (feature `active-force`).
#[cfg(feature = "active-force")]
pub use minicell_active_force as active_force;
/// Adhesion to the substrate (feature `adhesion`).
#[cfg(feature = "adhesion")]
pub use minicell_adhesion as adhesion;
/// Global area constraint and local area stretching (feature `area`).
#[cfg(feature = "area")]
pub use minicell_area as area;
/// Active force with its net upward part cancelled (feature `balanced-force`).
#[cfg(feature = "balanced-force")]
pub use minicell_balanced_force as balanced_force;
/// Discrete Helfrich bending (feature `bending`).
#[cfg(feature = "bending")]
pub use minicell_bending as bending;
/// Protein–protein binding (feature `binding`).
#[cfg(feature = "binding")]
pub use minicell_binding as binding;
/// Two plates and curved or striped substrates (feature `confinement`).
#[cfg(feature = "confinement")]
pub use minicell_confinement as confinement;
/// Shear-flow force (feature `shear`).
#[cfg(feature = "shear")]
pub use minicell_shear as shear;
/// Pressure and volume constraint (feature `volume`).
#[cfg(feature = "volume")]
pub use minicell_volume as volume;
