//! The [`EnergyTerm`] protocol: how a term prices a proposed move from the
//! affected neighbourhood only.
//!
//! For every trial the engine checks the hard constraints first, then
//! computes the geometry of the affected patch **once** — at the level the
//! configured terms ask for through [`EnergyTerm::requirements`] — and hands
//! the same [`VertexMove`], [`BondFlip`] or [`ProteinExchange`] to every
//! term. Each term returns a [`Delta`]: a conservative energy change
//! (`energy`) and/or non-conservative work (`work`), both in `k_BT`. The
//! engine accepts with probability `min(1, exp(−(energy + work)))`.
//!
//! A term reports an impossible configuration (say, a curvature that cannot
//! be evaluated) with [`Delta::FORBIDDEN`]; any non-finite total is rejected,
//! never priced.
//!
//! Terms compose: `Option<T>` (an absent term, costs one branch), tuples of
//! up to eight terms (static dispatch), `&T`, `&mut T`, `Box<dyn EnergyTerm>`
//! and `Vec<T>` (dynamic lists) all implement the trait.
//!
//! # Global quantities: the commit hook
//!
//! A term whose price needs a global quantity (the enclosed volume, the
//! total area) keeps it as incremental state instead of recomputing it per
//! trial: it prices from the stored value plus the change in the patch, and
//! the engine calls [`EnergyTerm::commit`] once per accepted move with the
//! same change the term priced (the mesh still in the old state), where the
//! term adds the change to its state. [`EnergyTerm::sync`] recomputes the
//! state from scratch; the engine calls it when it is built, at the end of
//! every sweep (so round-off cannot accumulate, and a run resumed from a
//! checkpoint continues from the same bits as the uninterrupted run) and
//! after any change that is not an MC move (new positions from a host, a
//! rigid motion, replaced terms). [`Engine::check_invariants`] compares the
//! state with a from-scratch value through [`EnergyTerm::state_deviation`].
//! Stateless terms implement none of the three.
//!
//! [`Engine::check_invariants`]: crate::Engine::check_invariants
//!
//! # Writing a term
//!
//! ```
//! use minicell_core::{Delta, EnergyTerm, Mesh, Requirements, VertexMove};
//!
//! /// Gravity-like potential U = g Σ_i z_i.
//! struct Gravity { g: f64 }
//!
//! impl EnergyTerm for Gravity {
//!     fn requirements(&self) -> Requirements {
//!         // positions only: no patch geometry needed for vertex moves, flips unaffected
//!         Requirements::NONE
//!     }
//!     fn vertex_move(&self, _mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
//!         Delta::energy(self.g * (mv.new_position.z - mv.old_position.z))
//!     }
//!     fn total(&self, mesh: &Mesh) -> Option<f64> {
//!         Some(self.g * mesh.positions().iter().map(|p| p.z).sum::<f64>())
//!     }
//! }
//!
//! let mesh = minicell_core::builder::dipyramid(3).unwrap();
//! assert!(Gravity { g: 1.0 }.total(&mesh).unwrap().abs() < 1e-9);
//! ```

use core::ops::{Add, AddAssign};

use crate::geometry::VertexGeom;
use crate::math::Vec3;
use crate::mesh::Mesh;

/// How much patch geometry a term needs to price a move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum GeometryLevel {
    /// Positions and topology only ([`VertexMove::patch`] and
    /// [`BondFlip::patch`] are empty).
    #[default]
    None,
    /// The trial geometry of the moved vertex itself ([`VertexMove::patch`]
    /// holds exactly one entry: the moved vertex). For flips this is the same
    /// as [`GeometryLevel::Patch`].
    MovedVertex,
    /// The trial geometry of every vertex whose geometry changes: the moved
    /// vertex and its 1-ring, or the four vertices of a flipped quadrilateral.
    Patch,
}

/// What a term needs from the engine for each move type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Requirements {
    /// Geometry level for vertex moves.
    pub vertex_move: GeometryLevel,
    /// Geometry level for bond flips.
    pub flip: GeometryLevel,
    /// Whether the term's price of a vertex move depends on a random
    /// variate ([`VertexMove::noise`]). When any term asks, the engine draws
    /// one uniform per vertex trial from its stream (so runs stay
    /// deterministic by seed); otherwise it draws none and the stream is
    /// that of a scene without such a term.
    pub noise: bool,
    /// Whether the term's price depends on a quantity of the whole mesh
    /// (the enclosed volume, the total area), kept up to date through
    /// [`EnergyTerm::commit`]. Such a term couples every move to every
    /// other, so the checkerboard schedule refuses it
    /// ([`Schedule::Checkerboard`](crate::Schedule::Checkerboard)). A term
    /// that leaves this false promises that it prices a move from the
    /// move's patch and the data of the moved, flipped or exchanged
    /// vertices and their 1-rings alone.
    pub global: bool,
}

impl Requirements {
    /// Needs nothing beyond positions and topology.
    pub const NONE: Requirements = Requirements {
        vertex_move: GeometryLevel::None,
        flip: GeometryLevel::None,
        noise: false,
        global: false,
    };

    /// The larger requirement of both, per move type.
    #[inline]
    pub fn max(self, other: Requirements) -> Requirements {
        Requirements {
            vertex_move: self.vertex_move.max(other.vertex_move),
            flip: self.flip.max(other.flip),
            noise: self.noise || other.noise,
            global: self.global || other.global,
        }
    }
}

/// The price of a trial move, in `k_BT`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Delta {
    /// Change of the conservative energy (a state function: bending, binding,
    /// adhesion, …).
    pub energy: f64,
    /// Non-conservative work of the move (active force, shear), which enters
    /// the acceptance exactly like an energy change (MODEL.md §4.3).
    pub work: f64,
}

impl Delta {
    /// No change.
    pub const ZERO: Delta = Delta { energy: 0.0, work: 0.0 };
    /// A configuration the term cannot accept (always rejected).
    pub const FORBIDDEN: Delta = Delta {
        energy: f64::INFINITY,
        work: 0.0,
    };

    /// A conservative energy change.
    #[inline]
    pub const fn energy(e: f64) -> Delta {
        Delta { energy: e, work: 0.0 }
    }

    /// A non-conservative work contribution.
    #[inline]
    pub const fn work(w: f64) -> Delta {
        Delta { energy: 0.0, work: w }
    }

    /// `energy + work`: the quantity the Metropolis test uses.
    #[inline]
    pub fn total(&self) -> f64 {
        self.energy + self.work
    }
}

impl Add for Delta {
    type Output = Delta;
    #[inline]
    fn add(self, o: Delta) -> Delta {
        Delta {
            energy: self.energy + o.energy,
            work: self.work + o.work,
        }
    }
}

impl AddAssign for Delta {
    #[inline]
    fn add_assign(&mut self, o: Delta) {
        self.energy += o.energy;
        self.work += o.work;
    }
}

/// Old and trial geometry of one vertex of a patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchVertex {
    /// Vertex index.
    pub index: u32,
    /// Geometry before the move (the cached value).
    pub old: VertexGeom,
    /// Geometry in the trial state.
    pub new: VertexGeom,
}

/// A proposed displacement of one vertex, as handed to the terms.
///
/// The mesh passed alongside is still in the *old* state.
#[derive(Clone, Copy, Debug)]
pub struct VertexMove<'a> {
    /// The moved vertex.
    pub vertex: usize,
    /// Its position before the move.
    pub old_position: Vec3,
    /// Its trial position.
    pub new_position: Vec3,
    /// Old and trial geometry of the affected vertices: empty at
    /// [`GeometryLevel::None`], the moved vertex only at
    /// [`GeometryLevel::MovedVertex`], and the moved vertex followed by its
    /// 1-ring (in ring order) at [`GeometryLevel::Patch`].
    pub patch: &'a [PatchVertex],
    /// A uniform variate in `[0, 1)` for terms whose price is random (an
    /// active force with noise). The engine draws it from its stream for
    /// every vertex trial when a term sets [`Requirements::noise`], and
    /// passes the same value to [`EnergyTerm::commit`] if the move is
    /// accepted. Without a stream (`Engine::apply_vertex_move`,
    /// `Engine::evaluate_vertex_move`) and when no term asks, it is `0.5`,
    /// the median draw.
    pub noise: f64,
}

impl VertexMove<'_> {
    /// The displacement `δr = r' − r`.
    #[inline]
    pub fn displacement(&self) -> Vec3 {
        self.new_position - self.old_position
    }
}

/// Which normal a work term uses for the moved vertex (MODEL.md §11 #7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NormalTiming {
    /// The normal of the trial geometry, after the displacement (the
    /// reference's choice and the default).
    #[default]
    PostMove,
    /// The cached normal of the current geometry, before the displacement.
    PreMove,
}

impl NormalTiming {
    /// The geometry level a work term needs for this choice.
    #[inline]
    pub fn level(self) -> GeometryLevel {
        match self {
            NormalTiming::PostMove => GeometryLevel::MovedVertex,
            NormalTiming::PreMove => GeometryLevel::None,
        }
    }

    /// The outward normal of the moved vertex under this choice.
    ///
    /// With [`NormalTiming::PostMove`] the move must carry at least
    /// [`GeometryLevel::MovedVertex`] geometry (which [`Self::level`] asks for).
    #[inline]
    pub fn normal(self, mesh: &Mesh, mv: &VertexMove<'_>) -> Vec3 {
        match self {
            NormalTiming::PostMove => mv.patch[0].new.normal,
            NormalTiming::PreMove => mesh.vertex_geometry(mv.vertex).normal,
        }
    }
}

/// A proposed bond flip `(i, k) → (m, p)`, as handed to the terms.
///
/// The quadrilateral is `i → p → k → m` (CCW from outside); the old
/// triangles are `(i, p, k)` and `(i, k, m)`, the new ones `(p, k, m)` and
/// `(m, i, p)`. The mesh passed alongside is still in the old state.
#[derive(Clone, Copy, Debug)]
pub struct BondFlip<'a> {
    /// Index of the bond in [`Mesh::bonds`] (it keeps its slot).
    pub bond: usize,
    /// Endpoints of the removed bond `[i, k]`.
    pub old: [u32; 2],
    /// Endpoints of the new bond `[m, p]`.
    pub new: [u32; 2],
    /// Old and trial geometry of `i, k, m, p` (in that order) at
    /// [`GeometryLevel::MovedVertex`] or above; empty otherwise.
    pub patch: &'a [PatchVertex],
}

/// A proposed exchange of the protein label and spontaneous curvature
/// between two bonded vertices, one protein and one bare. Nothing moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProteinExchange {
    /// The protein vertex that becomes bare.
    pub from: usize,
    /// The bare vertex that receives the protein.
    pub to: usize,
    /// The spontaneous curvature that moves with the protein.
    pub c: f64,
}

/// An accepted move, as handed to [`EnergyTerm::commit`]: the proposal the
/// terms priced. The patch of a vertex move or flip is always the full patch
/// ([`GeometryLevel::Patch`]), whatever level the terms asked for when
/// pricing.
#[derive(Clone, Copy, Debug)]
pub enum Change<'a> {
    /// A vertex move.
    VertexMove(VertexMove<'a>),
    /// A bond flip.
    BondFlip(BondFlip<'a>),
    /// A protein exchange.
    ProteinExchange(ProteinExchange),
}

/// An energy or work term: prices proposed moves locally.
///
/// Required: [`requirements`](EnergyTerm::requirements) and
/// [`vertex_move`](EnergyTerm::vertex_move). Terms that are affected by bond
/// flips or protein exchanges override [`bond_flip`](EnergyTerm::bond_flip)
/// and [`protein_exchange`](EnergyTerm::protein_exchange). Conservative terms
/// report their global total through [`total`](EnergyTerm::total), which
/// tests compare against the summed local deltas; work terms return `None`.
///
/// A term's price must be a pure function of the mesh, the proposal and the
/// term's state: the engine may evaluate a proposal and discard it. State
/// changes only in [`commit`](EnergyTerm::commit) and
/// [`sync`](EnergyTerm::sync) (see the module docs).
pub trait EnergyTerm {
    /// A short name for reports (defaults to the type name).
    fn name(&self) -> &'static str {
        core::any::type_name::<Self>()
    }

    /// The patch geometry this term needs.
    fn requirements(&self) -> Requirements;

    /// Price of a vertex move.
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta;

    /// Price of a bond flip (default: unaffected).
    fn bond_flip(&self, _mesh: &Mesh, _flip: &BondFlip<'_>) -> Delta {
        Delta::ZERO
    }

    /// Price of a protein exchange (default: unaffected).
    fn protein_exchange(&self, _mesh: &Mesh, _ex: &ProteinExchange) -> Delta {
        Delta::ZERO
    }

    /// Global total of a conservative term, computed from scratch; `None`
    /// for work terms (which have no state function).
    fn total(&self, _mesh: &Mesh) -> Option<f64> {
        None
    }

    /// Calls `f(name, total)` for every conservative term inside this one
    /// (a composite visits its members).
    fn for_each_total(&self, mesh: &Mesh, f: &mut dyn FnMut(&'static str, f64)) {
        if let Some(t) = self.total(mesh) {
            f(self.name(), t);
        }
    }

    /// Called once per accepted move, with the change the term priced and
    /// the mesh still in the old state: update incremental state here
    /// (default: none).
    #[inline]
    fn commit(&mut self, _mesh: &Mesh, _change: &Change<'_>) {}

    /// Recomputes incremental state from the mesh (default: none).
    #[inline]
    fn sync(&mut self, _mesh: &Mesh) {}

    /// How far incremental state is from its from-scratch value, as a
    /// relative deviation (default 0); [`Engine::check_invariants`] fails
    /// above `1e-9`.
    ///
    /// [`Engine::check_invariants`]: crate::Engine::check_invariants
    fn state_deviation(&self, _mesh: &Mesh) -> f64 {
        0.0
    }
}

/// The methods of [`EnergyTerm`] that only read the term, forwarded
/// through a pointer to it: one body for every pointer below, so that a
/// method added to the trait cannot be forwarded by one and forgotten by
/// another.
macro_rules! forward_reading {
    () => {
        fn name(&self) -> &'static str {
            (**self).name()
        }
        fn requirements(&self) -> Requirements {
            (**self).requirements()
        }
        #[inline(always)]
        fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
            (**self).vertex_move(mesh, mv)
        }
        #[inline(always)]
        fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
            (**self).bond_flip(mesh, flip)
        }
        #[inline]
        fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
            (**self).protein_exchange(mesh, ex)
        }
        fn total(&self, mesh: &Mesh) -> Option<f64> {
            (**self).total(mesh)
        }
        fn for_each_total(&self, mesh: &Mesh, f: &mut dyn FnMut(&'static str, f64)) {
            (**self).for_each_total(mesh, f)
        }
        fn state_deviation(&self, mesh: &Mesh) -> f64 {
            (**self).state_deviation(mesh)
        }
    };
}

/// A shared reference prices like the term itself but cannot update its
/// incremental state ([`EnergyTerm::commit`] and [`EnergyTerm::sync`] do
/// nothing, which [`EnergyTerm::state_deviation`] then reports): hold a
/// stateful term by value, boxed or through `&mut T`.
impl<T: EnergyTerm + ?Sized> EnergyTerm for &T {
    forward_reading!();
}

/// A pointer that owns or uniquely borrows the term (`&mut T`, `Box<T>`)
/// forwards the updates too, so the term keeps its incremental state.
macro_rules! forward_owning_pointer {
    ($($ptr:ty),*) => {$(
        impl<T: EnergyTerm + ?Sized> EnergyTerm for $ptr {
            forward_reading!();
            #[inline]
            fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
                (**self).commit(mesh, change)
            }
            #[inline]
            fn sync(&mut self, mesh: &Mesh) {
                (**self).sync(mesh)
            }
        }
    )*};
}

forward_owning_pointer!(&mut T, alloc::boxed::Box<T>);

/// An absent term (`None`) needs nothing and prices everything at zero.
impl<T: EnergyTerm> EnergyTerm for Option<T> {
    fn name(&self) -> &'static str {
        match self {
            Some(t) => t.name(),
            None => "none",
        }
    }
    fn requirements(&self) -> Requirements {
        match self {
            Some(t) => t.requirements(),
            None => Requirements::NONE,
        }
    }
    #[inline(always)]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        match self {
            Some(t) => t.vertex_move(mesh, mv),
            None => Delta::ZERO,
        }
    }
    #[inline(always)]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        match self {
            Some(t) => t.bond_flip(mesh, flip),
            None => Delta::ZERO,
        }
    }
    #[inline]
    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        match self {
            Some(t) => t.protein_exchange(mesh, ex),
            None => Delta::ZERO,
        }
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        self.as_ref().and_then(|t| t.total(mesh))
    }
    fn for_each_total(&self, mesh: &Mesh, f: &mut dyn FnMut(&'static str, f64)) {
        if let Some(t) = self {
            t.for_each_total(mesh, f)
        }
    }
    #[inline]
    fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
        if let Some(t) = self {
            t.commit(mesh, change)
        }
    }
    #[inline]
    fn sync(&mut self, mesh: &Mesh) {
        if let Some(t) = self {
            t.sync(mesh)
        }
    }
    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        self.as_ref().map_or(0.0, |t| t.state_deviation(mesh))
    }
}

/// A list of terms (e.g. `Vec<Box<dyn EnergyTerm>>`) is their sum.
impl<T: EnergyTerm> EnergyTerm for alloc::vec::Vec<T> {
    fn name(&self) -> &'static str {
        "list"
    }
    fn requirements(&self) -> Requirements {
        self.iter().fold(Requirements::NONE, |r, t| r.max(t.requirements()))
    }
    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        self.iter().fold(Delta::ZERO, |d, t| d + t.vertex_move(mesh, mv))
    }
    #[inline]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        self.iter().fold(Delta::ZERO, |d, t| d + t.bond_flip(mesh, flip))
    }
    #[inline]
    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        self.iter().fold(Delta::ZERO, |d, t| d + t.protein_exchange(mesh, ex))
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        sum_totals(self.iter().map(|t| t.total(mesh)))
    }
    fn for_each_total(&self, mesh: &Mesh, f: &mut dyn FnMut(&'static str, f64)) {
        for t in self {
            t.for_each_total(mesh, f);
        }
    }
    #[inline]
    fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
        for t in self.iter_mut() {
            t.commit(mesh, change);
        }
    }
    fn sync(&mut self, mesh: &Mesh) {
        for t in self.iter_mut() {
            t.sync(mesh);
        }
    }
    fn state_deviation(&self, mesh: &Mesh) -> f64 {
        self.iter().fold(0.0, |d, t| max_deviation(d, t.state_deviation(mesh)))
    }
}

/// The larger of two deviations, NaN winning (a NaN state is stale).
#[inline]
fn max_deviation(a: f64, b: f64) -> f64 {
    if a.is_nan() || b > a || b.is_nan() {
        b
    } else {
        a
    }
}

/// `None` if every item is `None`, otherwise the sum of the `Some`s.
fn sum_totals<I: Iterator<Item = Option<f64>>>(it: I) -> Option<f64> {
    it.fold(None, |acc, t| match (acc, t) {
        (None, t) => t,
        (a, None) => a,
        (Some(a), Some(b)) => Some(a + b),
    })
}

/// No terms at all: every valid move is accepted.
impl EnergyTerm for () {
    fn name(&self) -> &'static str {
        "no terms"
    }
    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }
    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, _mv: &VertexMove<'_>) -> Delta {
        Delta::ZERO
    }
}

macro_rules! tuple_term {
    ($($name:ident . $idx:tt),+) => {
        /// A tuple of terms is their sum (static dispatch).
        impl<$($name: EnergyTerm),+> EnergyTerm for ($($name,)+) {
            fn name(&self) -> &'static str {
                "tuple"
            }
            fn requirements(&self) -> Requirements {
                Requirements::NONE $(.max(self.$idx.requirements()))+
            }
            #[inline(always)]
            fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
                Delta::ZERO $(+ self.$idx.vertex_move(mesh, mv))+
            }
            #[inline(always)]
            fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
                Delta::ZERO $(+ self.$idx.bond_flip(mesh, flip))+
            }
            #[inline]
            fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
                Delta::ZERO $(+ self.$idx.protein_exchange(mesh, ex))+
            }
            fn total(&self, mesh: &Mesh) -> Option<f64> {
                sum_totals([$(self.$idx.total(mesh)),+].into_iter())
            }
            fn for_each_total(&self, mesh: &Mesh, f: &mut dyn FnMut(&'static str, f64)) {
                $(self.$idx.for_each_total(mesh, f);)+
            }
            #[inline]
            fn commit(&mut self, mesh: &Mesh, change: &Change<'_>) {
                $(self.$idx.commit(mesh, change);)+
            }
            #[inline]
            fn sync(&mut self, mesh: &Mesh) {
                $(self.$idx.sync(mesh);)+
            }
            fn state_deviation(&self, mesh: &Mesh) -> f64 {
                let d = 0.0;
                $(let d = max_deviation(d, self.$idx.state_deviation(mesh));)+
                d
            }
        }
    };
}

tuple_term!(A.0);
tuple_term!(A.0, B.1);
tuple_term!(A.0, B.1, C.2);
tuple_term!(A.0, B.1, C.2, D.3);
tuple_term!(A.0, B.1, C.2, D.3, E.4);
tuple_term!(A.0, B.1, C.2, D.3, E.4, F.5);
tuple_term!(A.0, B.1, C.2, D.3, E.4, F.5, G.6);
tuple_term!(A.0, B.1, C.2, D.3, E.4, F.5, G.6, H.7);

/// A vertex-move-only term from a closure `f(mesh, move) -> Delta` — the
/// simplest possible plugin.
///
/// ```
/// use minicell_core::{Delta, EnergyTerm, FnTerm, GeometryLevel};
/// let push_up = FnTerm::new(GeometryLevel::None, |_, mv| Delta::work(-0.1 * mv.displacement().z));
/// assert_eq!(push_up.requirements().vertex_move, GeometryLevel::None);
/// ```
pub struct FnTerm<F> {
    level: GeometryLevel,
    f: F,
}

impl<F> FnTerm<F>
where
    F: Fn(&Mesh, &VertexMove<'_>) -> Delta,
{
    /// Wraps `f`, which needs vertex-move geometry at `level`.
    pub fn new(level: GeometryLevel, f: F) -> Self {
        FnTerm { level, f }
    }
}

impl<F> EnergyTerm for FnTerm<F>
where
    F: Fn(&Mesh, &VertexMove<'_>) -> Delta,
{
    fn name(&self) -> &'static str {
        "closure"
    }
    fn requirements(&self) -> Requirements {
        Requirements {
            vertex_move: self.level,
            ..Requirements::NONE
        }
    }
    #[inline]
    fn vertex_move(&self, mesh: &Mesh, mv: &VertexMove<'_>) -> Delta {
        (self.f)(mesh, mv)
    }
}
