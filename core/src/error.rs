//! Error types of the kernel. All implement [`core::error::Error`] and
//! [`core::fmt::Display`] with a message that names the offending item.

use core::fmt;

/// A mesh that is not a valid closed, oriented surface of sphere topology,
/// or a request the mesh cannot carry out.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshError {
    /// Fewer than four vertices.
    TooFewVertices(usize),
    /// A position is NaN or infinite.
    NonFinitePosition(usize),
    /// Saved vertex sums of this vertex are NaN or infinite.
    NonFiniteVertexSums(usize),
    /// The spontaneous curvature of this vertex is (or would become) NaN or
    /// infinite.
    NonFiniteCurvature(usize),
    /// A requested protein curvature `c0` is NaN or infinite.
    NonFiniteC0,
    /// A vertex index beyond the mesh.
    NoSuchVertex {
        /// The index given.
        vertex: usize,
        /// The number of vertices.
        count: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Triangle index.
        triangle: usize,
    },
    /// A triangle uses the same vertex twice.
    RepeatedCorner {
        /// Triangle index.
        triangle: usize,
    },
    /// A directed edge occurs in two triangles (non-manifold or inconsistently oriented).
    NonManifoldEdge(u32, u32),
    /// An edge belongs to only one triangle: the surface is not closed.
    OpenEdge(u32, u32),
    /// A vertex belongs to no triangle.
    IsolatedVertex(usize),
    /// A vertex's link is not a single cycle.
    NonManifoldVertex(usize),
    /// A vertex has more neighbours than [`crate::MAX_DEGREE`].
    DegreeTooHigh {
        /// Vertex index.
        vertex: usize,
        /// Its degree.
        degree: usize,
    },
    /// A vertex has fewer than [`crate::MIN_DEGREE`] neighbours.
    DegreeTooLow {
        /// Vertex index.
        vertex: usize,
        /// Its degree.
        degree: usize,
    },
    /// `V − E + F ≠ 2`.
    NotSphere {
        /// The Euler characteristic found.
        euler: i64,
    },
    /// Per-vertex arrays of different lengths.
    LengthMismatch,
    /// A ring is malformed (bad index, self-loop, repeated neighbour).
    RingCorrupt(usize),
    /// A ring slot's triangle id does not match its neighbours.
    TriangleMismatch {
        /// Vertex index.
        vertex: usize,
        /// Ring slot.
        slot: usize,
    },
    /// Neighbouring rings disagree on orientation.
    OrientationMismatch {
        /// Vertex index.
        vertex: usize,
        /// Ring slot.
        slot: usize,
    },
    /// Some triangle is not referenced by exactly its three corners.
    TriangleCount,
    /// The bond list does not match the rings.
    BondListMismatch,
    /// More proteins requested than there are bare vertices.
    TooManyProteins {
        /// Number requested.
        requested: usize,
        /// Bare vertices available.
        free: usize,
    },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use MeshError::*;
        match self {
            TooFewVertices(n) => write!(f, "a closed surface needs at least 4 vertices, got {n}"),
            NonFinitePosition(i) => write!(f, "vertex {i} has a non-finite position"),
            NonFiniteVertexSums(i) => write!(f, "the saved geometry sums of vertex {i} are not finite"),
            NonFiniteCurvature(i) => write!(f, "vertex {i} has a non-finite spontaneous curvature"),
            NonFiniteC0 => write!(f, "the spontaneous curvature c0 is not a finite number"),
            NoSuchVertex { vertex, count } => {
                write!(f, "vertex {vertex} does not exist (the mesh has {count} vertices)")
            }
            IndexOutOfRange { triangle } => write!(f, "triangle {triangle} refers to a vertex that does not exist"),
            RepeatedCorner { triangle } => write!(f, "triangle {triangle} uses the same vertex twice"),
            NonManifoldEdge(a, b) => write!(
                f,
                "edge {a}->{b} occurs in two triangles: the surface is non-manifold or inconsistently oriented"
            ),
            OpenEdge(a, b) => write!(
                f,
                "edge {a}-{b} belongs to only one triangle: the surface is not closed"
            ),
            IsolatedVertex(i) => write!(f, "vertex {i} belongs to no triangle"),
            NonManifoldVertex(i) => write!(f, "the triangles around vertex {i} do not form a single fan"),
            DegreeTooHigh { vertex, degree } => write!(
                f,
                "vertex {vertex} has {degree} neighbours, more than the supported maximum {}",
                crate::MAX_DEGREE
            ),
            DegreeTooLow { vertex, degree } => write!(
                f,
                "vertex {vertex} has {degree} neighbours, fewer than the minimum {}",
                crate::MIN_DEGREE
            ),
            NotSphere { euler } => write!(f, "V - E + F = {euler}, expected 2 (sphere topology)"),
            LengthMismatch => write!(f, "per-vertex arrays have different lengths"),
            RingCorrupt(v) => write!(f, "the 1-ring of vertex {v} is malformed"),
            TriangleMismatch { vertex, slot } => {
                write!(f, "ring slot {slot} of vertex {vertex} names the wrong triangle")
            }
            OrientationMismatch { vertex, slot } => {
                write!(
                    f,
                    "ring slot {slot} of vertex {vertex} disagrees with its neighbour's orientation"
                )
            }
            TriangleCount => write!(f, "a triangle is not referenced by exactly its three corners"),
            BondListMismatch => write!(f, "the bond list does not match the 1-rings"),
            TooManyProteins { requested, free } => {
                write!(
                    f,
                    "{requested} proteins requested but only {free} bare vertices are available"
                )
            }
        }
    }
}

impl core::error::Error for MeshError {}

/// A parameter outside its allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Name of the parameter.
    pub name: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {} is out of range (allowed: {})",
            self.name, self.value, self.allowed
        )
    }
}

impl core::error::Error for ParamError {}

/// A violated invariant of the mesh or the constraints.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum InvariantError {
    /// Topology broken.
    Topology(MeshError),
    /// A bond outside the window.
    BondLength {
        /// Endpoints.
        bond: [u32; 2],
        /// Its length.
        length: f64,
    },
    /// Two vertices closer than the minimal distance.
    Overlap {
        /// First vertex.
        a: usize,
        /// Second vertex.
        b: usize,
        /// Their distance.
        distance: f64,
    },
    /// A vertex below the substrate wall.
    BelowWall {
        /// Vertex index.
        vertex: usize,
        /// Its height.
        z: f64,
    },
    /// Cached geometry differs from a recomputation.
    StaleCache {
        /// Largest deviation found.
        deviation: f64,
    },
    /// The cell list disagrees with the positions.
    CellList(usize),
    /// A term's incremental state differs from its from-scratch value
    /// ([`crate::EnergyTerm::state_deviation`]).
    StaleTermState {
        /// Largest relative deviation found.
        deviation: f64,
    },
}

impl fmt::Display for InvariantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InvariantError::Topology(e) => write!(f, "topology: {e}"),
            InvariantError::BondLength { bond, length } => {
                write!(
                    f,
                    "bond {}-{} has length {length}, outside the bond window",
                    bond[0], bond[1]
                )
            }
            InvariantError::Overlap { a, b, distance } => {
                write!(
                    f,
                    "vertices {a} and {b} are {distance} apart, closer than the minimal distance"
                )
            }
            InvariantError::BelowWall { vertex, z } => write!(f, "vertex {vertex} at z = {z} is below the wall"),
            InvariantError::StaleCache { deviation } => {
                write!(f, "cached geometry deviates from recomputation by {deviation}")
            }
            InvariantError::CellList(v) => write!(f, "vertex {v} is filed in the wrong cell or at a stale position"),
            InvariantError::StaleTermState { deviation } => {
                write!(
                    f,
                    "a term's incremental state deviates from recomputation by {deviation} (relative)"
                )
            }
        }
    }
}

impl core::error::Error for InvariantError {}

impl From<MeshError> for InvariantError {
    fn from(e: MeshError) -> Self {
        InvariantError::Topology(e)
    }
}
