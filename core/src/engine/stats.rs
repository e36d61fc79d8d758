//! Move counters and the outcome of a trial or a pricing.

use crate::term::Delta;

/// Counters of one move type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MoveStats {
    /// Trials attempted.
    pub attempted: u64,
    /// Trials accepted.
    pub accepted: u64,
    /// Trials rejected by a hard constraint. Most are never priced; the
    /// self-avoidance test of a vertex move runs after the Metropolis test,
    /// so a move that overlaps is counted here only if the Metropolis test
    /// accepted it, and as rejected otherwise (module docs).
    pub invalid: u64,
    /// Trials a term forbade or priced as non-finite.
    pub forbidden: u64,
}

impl MoveStats {
    /// Counts one trial with outcome `o`.
    #[inline]
    pub fn record(&mut self, o: Outcome) {
        self.attempted += 1;
        match o {
            Outcome::Invalid => self.invalid += 1,
            Outcome::Forbidden => self.forbidden += 1,
            Outcome::Accepted => self.accepted += 1,
            Outcome::Rejected => {}
        }
    }

    /// Accepted / attempted (0 when nothing was attempted).
    pub fn acceptance(&self) -> f64 {
        if self.attempted == 0 {
            0.0
        } else {
            self.accepted as f64 / self.attempted as f64
        }
    }
}

/// Counters of all move types.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Stats {
    /// Vertex moves.
    pub vertex: MoveStats,
    /// Bond flips.
    pub flip: MoveStats,
    /// Flips rejected only because an endpoint would exceed [`MAX_DEGREE`](crate::MAX_DEGREE)
    /// (included in `flip.invalid`).
    pub flip_degree_cap: u64,
    /// Protein exchanges (a draw of a bond that is not protein–bare counts
    /// as invalid).
    pub exchange: MoveStats,
    /// Trials of the checkerboard schedule refused at their cube: a vertex
    /// trial whose new position lies outside the vertex's cube, or a flip
    /// whose new bond has no endpoint in the cube (its reverse could not be
    /// proposed there). Included in `vertex.invalid` and `flip.invalid`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub cell_exits: u64,
}

impl Stats {
    /// Adds the counters of `o` to these.
    pub fn add(&mut self, o: &Stats) {
        for (a, b) in [
            (&mut self.vertex, &o.vertex),
            (&mut self.flip, &o.flip),
            (&mut self.exchange, &o.exchange),
        ] {
            a.attempted += b.attempted;
            a.accepted += b.accepted;
            a.invalid += b.invalid;
            a.forbidden += b.forbidden;
        }
        self.flip_degree_cap += o.flip_degree_cap;
        self.cell_exits += o.cell_exits;
    }
}

/// What happened to one trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Rejected by a hard constraint (or, for flips, an impossible topology);
    /// see [`MoveStats::invalid`] for the self-avoidance test.
    Invalid,
    /// Rejected because a term returned a non-finite price.
    Forbidden,
    /// Rejected by the Metropolis test.
    Rejected,
    /// Accepted and applied.
    Accepted,
}

/// The result of pricing a proposal without applying it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proposal {
    /// Whether the proposal satisfies every hard constraint.
    pub valid: bool,
    /// The summed price of all terms (zero when invalid).
    pub delta: Delta,
}
