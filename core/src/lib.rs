//! # minicell-core
//!
//! The `#![no_std]` Monte Carlo kernel of **minicell**: a closed, dynamically
//! triangulated, self-avoiding vesicle (the "minimal-cell" model).
//!
//! * [`Mesh`] — positions, CCW 1-rings of fixed capacity ([`MAX_DEGREE`]),
//!   triangles, bonds, protein labels and cached geometry;
//!   [`builder`] makes the reference's initial dipyramid.
//! * [`geometry`] — cotangent-formula curvature, vertex areas and normals.
//! * [`EnergyTerm`] — the plugin protocol: terms price a proposed vertex
//!   move, bond flip or protein exchange from its neighbourhood only, from a
//!   patch geometry that the core computes once per trial.
//! * [`Engine`] — constraints (bond window, self-avoidance through an
//!   unbounded [`cells::CellList`], substrate wall), the move set, Metropolis
//!   acceptance and the MC sweep. Its trial code runs on the widest
//!   instruction set the CPU has ([`Isa`]: x86-64-v3 where available,
//!   detected at run time), with the same bits on every one.
//!
//! The kernel needs `alloc` (the mesh is sized at run time) but never
//! allocates inside a trial move. Maths goes through `libm`, randomness
//! through [`rand_core::Rng`] supplied by the caller, so the same state and
//! seed give bit-identical trajectories on every platform.
//!
//! Features: `std` (default; only forwards to dependencies), `serde`
//! (serialisable [`MeshData`] and [`EngineState`] for checkpoints).
//!
//! ```
//! use minicell_core::{builder, Engine, EngineConfig};
//! use rand_core::SeedableRng;
//!
//! let mesh = builder::dipyramid(5).unwrap(); // 127 vertices
//! let mut engine = Engine::new(mesh, (), EngineConfig::default()).unwrap();
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(42);
//! engine.run(5, &mut rng);
//! assert!(engine.stats().vertex.acceptance() > 0.1);
//! ```
#![no_std]
#![deny(missing_docs)]
// Catch accidental `std::` paths in the kernel (the std-using tests and
// runner are not subject to these).
#![warn(
    clippy::std_instead_of_core,
    clippy::std_instead_of_alloc,
    clippy::alloc_instead_of_core
)]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![doc(test(attr(deny(warnings))))]

extern crate alloc;
#[cfg(any(test, feature = "std"))]
extern crate std;

pub mod builder;
pub mod cells;
pub mod engine;
pub mod error;
pub mod geometry;
pub mod math;
pub mod mesh;
pub mod order;
pub mod term;

pub use engine::{
    CellPlan, CellTally, ChangeLog, Constraints, Displacement, Engine, EngineConfig, EngineError, EngineState,
    FlipOrder, Isa, IsaUnsupported, MoveParams, MoveStats, Outcome, PlanCell, Proposal, Schedule, Stats, VertexOrder,
    PREFETCH_MIN_VERTICES, REFRESH_SWEEPS,
};
pub use error::{InvariantError, MeshError, ParamError};
pub use geometry::{TriGeom, VertexGeom};
pub use math::{vec3, Vec3};
pub use mesh::{Mesh, MeshData, Ring, MAX_DEGREE, MIN_DEGREE};
pub use nalgebra;
pub use rand_core;
pub use term::{
    BondFlip, Change, Delta, EnergyTerm, FnTerm, GeometryLevel, NormalTiming, PatchVertex, ProteinExchange,
    Requirements, VertexMove,
};
