//! The checkerboard schedule (MODEL.md §4.5): a sweep as independent
//! cubes, so that a host can run the cubes of one colour on many threads
//! and still get the trajectory of one thread, bit for bit.
//!
//! A sweep draws a key and a grid offset from the caller's stream, files
//! every vertex under the cube of side `w` that holds it ([`CellPlan`]), and
//! runs the cubes colour by colour ([`Engine::run_cell`]). A cube's trials
//! use only its own vertices as centres: each of its vertices in index
//! order, a trial that would leave the cube refused; then flips and
//! exchanges of bonds proposed by drawing one of the cube's vertices and one
//! of its neighbours. No vertex leaves its cube during the sweep, so the
//! filing stays valid throughout and every move is a reversible Metropolis
//! (for the flips Metropolis–Hastings) step of a kernel fixed at the start
//! of the sweep.
//!
//! **Why cubes of one colour are independent.** Every vertex a move made
//! from cube A touches (the moved vertex; a flip's quadrilateral; an
//! exchange's bond) lies within one bond, `l_max`, of A. What the move reads
//! and writes is the data of those vertices and their 1-rings (positions,
//! rings, cached sums, triangles and bonds among them; the terms promise
//! the same, [`Requirements::global`]). Two cubes of one colour are more
//! than `w` apart, so with `w ≥ 4 l_max` the vertices two moves from
//! different cubes touch are more than `2 l_max` apart — more than two
//! bonds — and their 1-rings are disjoint. Self-avoidance looks no farther
//! than `d_min ≤ l_max`. The moves of two such cubes therefore commute, and
//! their order, or their running at once on copies of the engine
//! ([`ChangeLog`]), cannot change a bit of the result. The energy and
//! counter sums are kept per cube and added in cube order for the same
//! reason.

use alloc::vec::Vec;
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::*;
use crate::cells::floor_i64;
use crate::geometry::TriGeom;

/// One cube of a checkerboard sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanCell {
    /// Grid coordinates of the cube (its lower corner is `origin + w ·
    /// coords`).
    pub coords: [i64; 3],
    /// The colour: bit `a` is the parity of `coords[a]`.
    pub colour: u8,
    start: u32,
    end: u32,
}

/// The filing of a mesh's vertices into the cubes of one checkerboard
/// sweep ([`Engine::plan_cell_sweep`]). Its buffers are reused from sweep
/// to sweep, so planning allocates only while the mesh grows.
#[derive(Clone, Debug, Default)]
pub struct CellPlan {
    key: u64,
    width: f64,
    origin: [f64; 3],
    /// Vertex indices grouped by cube, ascending within a cube.
    members: Vec<u32>,
    cells: Vec<PlanCell>,
    /// The first cube of each colour (cubes are ordered by colour).
    colour_start: [usize; 9],
    /// Per vertex: the index of its cube in `cells`.
    cell_of: Vec<u32>,
    /// Scratch for the counting sort: bucket of each vertex, bucket starts.
    bucket: Vec<u32>,
    start: Vec<u32>,
}

impl CellPlan {
    /// An empty plan (fill it with [`Engine::plan_cell_sweep`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of non-empty cubes.
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// The cubes, ordered by colour.
    pub fn cells(&self) -> &[PlanCell] {
        &self.cells
    }

    /// The indices (into [`Self::cells`]) of the cubes of `colour` (0..8).
    pub fn colour_cells(&self, colour: usize) -> core::ops::Range<usize> {
        self.colour_start[colour]..self.colour_start[colour + 1]
    }

    /// The vertices filed under cube `c`, ascending.
    pub fn cell_vertices(&self, c: usize) -> &[u32] {
        let cell = &self.cells[c];
        &self.members[cell.start as usize..cell.end as usize]
    }

    /// The cube (index into [`Self::cells`]) vertex `v` is filed under.
    pub fn cell_of(&self, v: usize) -> usize {
        self.cell_of[v] as usize
    }

    /// The side of the cubes.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// The grid coordinates of the cube that holds point `p`: the one
    /// definition that both files vertices and tests trial positions, so the
    /// two can never disagree by round-off.
    #[inline]
    pub fn coords_of(&self, p: &Vec3) -> [i64; 3] {
        let inv = 1.0 / self.width;
        [
            floor_i64((p.x - self.origin[0]) * inv),
            floor_i64((p.y - self.origin[1]) * inv),
            floor_i64((p.z - self.origin[2]) * inv),
        ]
    }

    /// The random stream of cube `c`: keyed by the sweep's key, the cube's
    /// colour and its grid coordinates, so it is the same whichever thread
    /// runs the cube, and distinct for every cube of every sweep.
    fn stream(&self, c: usize) -> Xoshiro256PlusPlus {
        let cell = &self.cells[c];
        let mut h = splitmix(self.key ^ u64::from(cell.colour));
        for &x in &cell.coords {
            h = splitmix(h ^ x as u64);
        }
        Xoshiro256PlusPlus::seed_from_u64(h)
    }
}

/// SplitMix64's output function (a bijective 64-bit mixer).
#[inline]
fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What one cube's trials added to the counters and energy sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellTally {
    /// Move counters of the cube's trials.
    pub stats: Stats,
    /// Sum of the accepted moves' energy changes, in trial order.
    pub energy: f64,
    /// Sum of the accepted moves' work, in trial order.
    pub work: f64,
    /// Accepted vertex moves.
    pub moved: u64,
}

/// What changed of a vertex (bits of [`ChangeLog`]'s marks).
const POSITION: u8 = 1;
/// Its cached geometry and sums.
const GEOMETRY: u8 = 2;
/// Its 1-ring.
const RING: u8 = 4;
/// Its protein label and spontaneous curvature.
const LABEL: u8 = 8;
/// What changed of a triangle: its geometry only, or (a flip) also its
/// corners and bonds.
const TRI_GEOMETRY: u8 = 1;
const TRI_TOPOLOGY: u8 = 2;

/// What the cubes run on one copy of an engine changed, so that the other
/// copies can take it over ([`Engine::apply_change_log`]).
///
/// A host that runs the cubes of a colour on several threads gives each
/// thread its own copy of the engine and its own log; after the colour,
/// every copy applies the logs of all the others and the copies are equal
/// again. Only the final state of what each cube changed is kept, and only
/// the kinds of data that changed (a vertex move changes positions and
/// cached geometry, not rings), so a log grows with the size of the cubes,
/// not with the number of trials.
#[derive(Clone, Debug, Default)]
pub struct ChangeLog {
    vmark: Vec<u8>,
    tmark: Vec<u8>,
    bmark: Vec<bool>,
    vdirty: Vec<u32>,
    tdirty: Vec<u32>,
    bdirty: Vec<u32>,
    positions: Vec<(u32, Vec3)>,
    geometry: Vec<(u32, VertexGeom, VertexAccumulator)>,
    rings: Vec<(u32, Ring)>,
    labels: Vec<(u32, bool, f64)>,
    tri_geometry: Vec<(u32, TriGeom)>,
    tri_topology: Vec<(u32, [u32; 3], [u32; 3])>,
    bonds: Vec<(u32, [u32; 2], [u32; 2])>,
    tallies: Vec<(usize, CellTally)>,
}

impl ChangeLog {
    /// An empty log.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the records (keeps the buffers).
    pub fn clear(&mut self) {
        self.positions.clear();
        self.geometry.clear();
        self.rings.clear();
        self.labels.clear();
        self.tri_geometry.clear();
        self.tri_topology.clear();
        self.bonds.clear();
        self.tallies.clear();
    }

    /// The tallies of the cubes this log recorded, as `(cube, tally)` in the
    /// order they ran.
    pub fn tallies(&self) -> &[(usize, CellTally)] {
        &self.tallies
    }

    fn fit(&mut self, mesh: &Mesh) {
        self.vmark.resize(mesh.n_vertices(), 0);
        self.tmark.resize(mesh.tris.len(), 0);
        self.bmark.resize(mesh.bonds.len(), false);
    }

    #[inline]
    fn vertex(&mut self, v: u32, what: u8) {
        let m = &mut self.vmark[v as usize];
        if *m == 0 {
            self.vdirty.push(v);
        }
        *m |= what;
    }

    #[inline]
    fn tri(&mut self, t: u32, what: u8) {
        let m = &mut self.tmark[t as usize];
        if *m == 0 {
            self.tdirty.push(t);
        }
        *m |= what;
    }

    #[inline]
    fn bond(&mut self, b: u32) {
        if !core::mem::replace(&mut self.bmark[b as usize], true) {
            self.bdirty.push(b);
        }
    }

    /// Copies the final state of everything marked since the last flush
    /// from `mesh` into the records and clears the marks.
    fn flush(&mut self, mesh: &Mesh) {
        for v in self.vdirty.drain(..) {
            let i = v as usize;
            let what = core::mem::replace(&mut self.vmark[i], 0);
            if what & POSITION != 0 {
                self.positions.push((v, mesh.pos[i]));
            }
            if what & GEOMETRY != 0 {
                self.geometry.push((v, mesh.vgeom[i], mesh.vsum[i]));
            }
            if what & RING != 0 {
                self.rings.push((v, mesh.rings[i].clone()));
            }
            if what & LABEL != 0 {
                self.labels.push((v, mesh.protein[i], mesh.c[i]));
            }
        }
        for t in self.tdirty.drain(..) {
            let k = t as usize;
            let what = core::mem::replace(&mut self.tmark[k], 0);
            self.tri_geometry.push((t, mesh.tri_geom[k]));
            if what & TRI_TOPOLOGY != 0 {
                self.tri_topology.push((t, mesh.tris[k], mesh.tri_bonds[k]));
            }
        }
        for b in self.bdirty.drain(..) {
            let k = b as usize;
            self.bmark[k] = false;
            self.bonds.push((b, mesh.bonds[k], mesh.opp[k]));
        }
    }
}

impl<T: EnergyTerm> Engine<T> {
    /// Files the vertices into the cubes of a new checkerboard sweep: draws
    /// the sweep's key and the grid offset (uniform in one cube) from `rng`
    /// (four draws) and fills `plan`. Needs no mutable access, so a host can
    /// plan on its main copy and hand the plan to the others.
    pub fn plan_cell_sweep<R: Rng + ?Sized>(&self, plan: &mut CellPlan, rng: &mut R) {
        let w = self.config.moves.effective_cell_width(&self.config.constraints);
        plan.key = rng.next_u64();
        plan.width = w;
        plan.origin = [w * uniform(rng), w * uniform(rng), w * uniform(rng)];
        let pos = self.mesh.positions();
        let n = pos.len();
        // The grid's range from the positions' range: `coords_of` is
        // monotonic along each axis (a shift, a positive scale and a floor,
        // each monotonic in IEEE arithmetic), so the cube of the smallest
        // coordinate is the smallest cube, with one floor per axis instead
        // of one per vertex.
        let (mut pmin, mut pmax) = (pos[0], pos[0]);
        for p in pos {
            pmin = pmin.inf(p);
            pmax = pmax.sup(p);
        }
        let (mut lo, hi) = (plan.coords_of(&pmin), plan.coords_of(&pmax));
        // Buckets ordered by colour, then by the cube's place in the
        // colour's sub-grid (every other cube along each axis): a counting
        // sort then yields the cubes grouped by colour, vertices ascending.
        // `lo` rounded down to even keeps the parity of `c − lo` that of `c`.
        for l in &mut lo {
            *l -= l.rem_euclid(2);
        }
        let half = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / 2 + 1) as usize);
        let sub = half[0] * half[1] * half[2];
        assert!(
            sub.checked_mul(8).is_some_and(|s| s < u32::MAX as usize),
            "checkerboard grid of {half:?} cubes per colour is too large"
        );
        let bucket_of = |c: [i64; 3]| -> u32 {
            let d = [0, 1, 2].map(|a| (c[a] - lo[a]) as usize);
            let colour = (d[0] & 1) | (d[1] & 1) << 1 | (d[2] & 1) << 2;
            (colour * sub + ((d[0] >> 1) * half[1] + (d[1] >> 1)) * half[2] + (d[2] >> 1)) as u32
        };
        let mut bucket = core::mem::take(&mut plan.bucket);
        bucket.clear();
        bucket.extend(pos.iter().map(|p| bucket_of(plan.coords_of(p))));
        plan.bucket = bucket;
        plan.start.clear();
        plan.start.resize(8 * sub + 1, 0);
        for &b in &plan.bucket {
            plan.start[b as usize + 1] += 1;
        }
        for b in 0..8 * sub {
            plan.start[b + 1] += plan.start[b];
        }
        plan.members.clear();
        plan.members.resize(n, 0);
        plan.cell_of.clear();
        plan.cell_of.resize(n, 0);
        plan.cells.clear();
        // Place each vertex at its bucket's cursor (`start[b]` advances), in
        // ascending vertex order; afterwards `start[b]` is the end of `b`.
        for (v, &b) in plan.bucket.iter().enumerate() {
            let slot = &mut plan.start[b as usize];
            plan.members[*slot as usize] = v as u32;
            *slot += 1;
        }
        let mut begin = 0u32;
        for b in 0..8 * sub {
            let end = plan.start[b];
            if end > begin {
                let first = plan.members[begin as usize] as usize;
                let coords = plan.coords_of(&pos[first]);
                let colour =
                    (coords[0].rem_euclid(2) | coords[1].rem_euclid(2) << 1 | coords[2].rem_euclid(2) << 2) as u8;
                let idx = plan.cells.len() as u32;
                for &v in &plan.members[begin as usize..end as usize] {
                    plan.cell_of[v as usize] = idx;
                }
                plan.cells.push(PlanCell {
                    coords,
                    colour,
                    start: begin,
                    end,
                });
            }
            begin = end;
        }
        let mut k = 0;
        for colour in 0..8u8 {
            plan.colour_start[colour as usize] = k;
            while k < plan.cells.len() && plan.cells[k].colour == colour {
                k += 1;
            }
        }
        plan.colour_start[8] = k;
        debug_assert_eq!(k, plan.cells.len());
    }

    /// Runs the trials of cube `c` of `plan` (module docs): its vertices in
    /// index order, then `round(flips_per_vertex · n)` flips and
    /// `round(exchanges_per_vertex · n)` exchanges proposed from its `n`
    /// vertices, all drawn from the cube's own stream. Returns what they
    /// added to the counters and energy sums, which the engine's own totals
    /// receive only through [`Self::finish_cell_sweep`]; with a `log`, the
    /// final state of everything the trials changed is recorded there too.
    pub fn run_cell(&mut self, plan: &CellPlan, c: usize, log: Option<&mut ChangeLog>) -> CellTally {
        let mut rng = plan.stream(c);
        let coords = plan.cells[c].coords;
        let members = plan.cell_vertices(c);
        let n = members.len();
        let saved = (self.stats, self.energy_sum, self.work_sum, self.unrefreshed_moves);
        self.stats = Stats::default();
        self.energy_sum = 0.0;
        self.work_sum = 0.0;
        // Counting from 0 keeps a single cube from ever reaching the
        // mid-sweep re-sum of `vertex_apply`, which would touch the whole
        // mesh.
        self.unrefreshed_moves = 0;
        let mut log = log;
        if let Some(l) = log.as_deref_mut() {
            l.fit(&self.mesh);
        }
        let hint = self.cache_hints;
        for (k, &v) in members.iter().enumerate() {
            let i = v as usize;
            if hint {
                let at = |k: usize| members.get(k).map_or(usize::MAX, |&v| v as usize);
                self.prefetch_for(at(k + 1), at(k + 2));
            }
            let d = self.propose_displacement(&mut rng);
            let o = if plan.coords_of(&(self.mesh.pos[i] + d)) != coords {
                self.stats.cell_exits += 1;
                self.stats.vertex.record(Outcome::Invalid);
                Outcome::Invalid
            } else {
                self.try_vertex_move(i, d, &mut rng)
            };
            if o == Outcome::Accepted {
                if let Some(l) = log.as_deref_mut() {
                    l.vertex(v, POSITION | GEOMETRY);
                    let ring = &self.mesh.rings[i];
                    for (&j, &t) in ring.nb.iter().zip(ring.tri.iter()) {
                        l.vertex(j, GEOMETRY);
                        l.tri(t, TRI_GEOMETRY);
                    }
                }
            }
        }
        let count = |per_vertex: f64| libm::round(per_vertex * n as f64) as usize;
        for _ in 0..count(self.config.moves.flips_per_vertex) {
            let b = self.bond_from_cell(members, &mut rng);
            let o = self.flip_in_cell_on_isa(b, plan, c, &mut rng);
            if o == Outcome::Accepted {
                if let Some(l) = log.as_deref_mut() {
                    let ft = &self.flip;
                    for v in [ft.i, ft.k, ft.m, ft.p] {
                        l.vertex(v, GEOMETRY | RING);
                    }
                    for t in [ft.t1, ft.t2] {
                        l.tri(t, TRI_GEOMETRY | TRI_TOPOLOGY);
                        for e in self.mesh.tri_bonds[t as usize] {
                            l.bond(e);
                        }
                    }
                }
            }
        }
        for _ in 0..count(self.config.moves.exchanges_per_vertex) {
            let b = self.bond_from_cell(members, &mut rng);
            if self.try_exchange(b, &mut rng) == Outcome::Accepted {
                if let Some(l) = log.as_deref_mut() {
                    for v in self.mesh.bonds[b] {
                        l.vertex(v, LABEL);
                    }
                }
            }
        }
        let tally = CellTally {
            stats: self.stats,
            energy: self.energy_sum,
            work: self.work_sum,
            moved: self.unrefreshed_moves,
        };
        (self.stats, self.energy_sum, self.work_sum, self.unrefreshed_moves) = saved;
        if let Some(l) = log {
            l.flush(&self.mesh);
            l.tallies.push((c, tally));
        }
        tally
    }

    /// A bond proposed from a cube: one of its vertices uniformly, then one
    /// of that vertex's bonds uniformly.
    #[inline]
    fn bond_from_cell(&self, members: &[u32], rng: &mut Xoshiro256PlusPlus) -> usize {
        let v = members[uniform_index(rng, members.len())] as usize;
        let ring = &self.mesh.rings[v];
        let s = uniform_index(rng, ring.len());
        // Triangle s is (v, nb[s], nb[s+1]) with v at corner q, so its
        // edge q is the bond v–nb[s].
        self.mesh.tri_bonds[ring.tri[s] as usize][ring.corner[s] as usize] as usize
    }

    /// One flip trial of bond `b` proposed from cube `c`. The proposal
    /// picks a bond with probability `(1/n) Σ 1/deg(u)` over its endpoints
    /// `u` in the cube; the reverse flip's probability uses the new bond's
    /// endpoints and their degrees after the flip, and their ratio enters
    /// the acceptance (Metropolis–Hastings). A flip whose new bond has no
    /// endpoint in the cube could not be undone from it and is refused.
    ///
    /// Inlined into both copies of the cube's trials
    /// ([`Self::flip_in_cell_on_isa`]); it has one call site in each.
    #[inline(always)]
    pub(super) fn try_flip_in_cell(
        &mut self,
        b: usize,
        plan: &CellPlan,
        c: usize,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Outcome {
        let mut capped = false;
        let o = match self.flip_price_here(b, &mut capped) {
            Err((o, _)) => o,
            Ok(delta) => {
                let ft = &self.flip;
                let m = &self.mesh;
                let share = |v: u32, deg: usize| {
                    if plan.cell_of(v as usize) == c {
                        1.0 / deg as f64
                    } else {
                        0.0
                    }
                };
                let forward = share(ft.i, m.rings[ft.i as usize].len()) + share(ft.k, m.rings[ft.k as usize].len());
                let reverse =
                    share(ft.m, m.rings[ft.m as usize].len() + 1) + share(ft.p, m.rings[ft.p as usize].len() + 1);
                if reverse == 0.0 {
                    self.stats.cell_exits += 1;
                    Outcome::Invalid
                } else if Self::metropolis(delta.total() - libm::log(reverse / forward), rng) {
                    self.commit_flip(b, delta);
                    Outcome::Accepted
                } else {
                    Outcome::Rejected
                }
            }
        };
        self.stats.flip_degree_cap += capped as u64;
        self.stats.flip.record(o);
        o
    }

    /// Takes over what another copy of this engine recorded in `log`
    /// ([`Self::run_cell`]): positions (and the self-avoidance list), rings,
    /// protein labels, cached geometry, triangles and bonds.
    pub fn apply_change_log(&mut self, log: &ChangeLog) {
        let m = &mut self.mesh;
        for &(v, p) in &log.positions {
            self.cells.relocate(v as usize, &p);
            m.pos[v as usize] = p;
        }
        for (v, g, sum) in &log.geometry {
            m.vgeom[*v as usize] = *g;
            m.vsum[*v as usize] = *sum;
        }
        for (v, ring) in &log.rings {
            m.rings[*v as usize].clone_from(ring);
        }
        for &(v, protein, c) in &log.labels {
            m.protein[v as usize] = protein;
            m.c[v as usize] = c;
        }
        for (t, g) in &log.tri_geometry {
            m.tri_geom[*t as usize].copy_from(g);
        }
        for &(t, corners, bonds) in &log.tri_topology {
            m.tris[t as usize] = corners;
            m.tri_bonds[t as usize] = bonds;
        }
        for &(b, ends, opp) in &log.bonds {
            m.bonds[b as usize] = ends;
            m.opp[b as usize] = opp;
        }
    }

    /// Ends a checkerboard sweep: adds the cubes' tallies, in cube order, to
    /// the counters and energy sums and does what ends every sweep (the
    /// terms' re-sync or the periodic re-sum, re-centring, renumbering). A
    /// host that ran the cubes on several copies calls it on every copy with
    /// the same tallies.
    pub fn finish_cell_sweep<'a, I: IntoIterator<Item = &'a CellTally>>(&mut self, tallies: I) {
        for t in tallies {
            self.absorb(t);
        }
        self.end_of_sweep();
    }

    #[inline]
    fn absorb(&mut self, t: &CellTally) {
        self.stats.add(&t.stats);
        self.energy_sum += t.energy;
        self.work_sum += t.work;
        self.unrefreshed_moves += t.moved;
    }

    /// One checkerboard sweep on this engine alone: the cubes in plan
    /// order, which gives the same trajectory as any parallel run of the
    /// same plan.
    pub(super) fn sweep_cells<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let mut plan = core::mem::take(&mut self.plan);
        self.plan_cell_sweep(&mut plan, rng);
        for c in 0..plan.n_cells() {
            let t = self.run_cell(&plan, c, None);
            self.absorb(&t);
        }
        self.plan = plan;
        self.end_of_sweep();
    }
}
