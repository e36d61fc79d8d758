//! Unbounded hashed cell list for the self-avoidance test.
//!
//! Space is cut into cubes of side `2 r` (`r` the search radius, `l_min` for
//! self-avoidance); cube coordinates are hashed into a fixed table of
//! buckets, each an intrusive doubly linked list of vertices. Every point
//! within `r` of `p` lies in the 2×2×2 block of cubes picked per axis by
//! which half of its cube `p` falls in, so 8 buckets (not 27) hold every
//! candidate — fewer random memory accesses per query. The grid has no edges: a
//! vesicle can migrate any distance (the reference code's finite grid aborts
//! at ≈ 55 `l_min`). Hash collisions only add candidates, which the distance
//! test discards. Queries and updates are O(1) and never allocate.
//!
//! Each vertex's list node carries a copy of its position beside the link
//! to the next node (32 bytes, two nodes per cache line), so a query reads
//! one record per candidate instead of a link from one array and a
//! position from another: fewer loads and bounds checks per candidate, and
//! half the cache lines once the mesh outgrows the caches. The copy is
//! refreshed by [`CellList::relocate`] on every accepted move, and
//! [`CellList::is_filed_at`] checks it bit for bit.

use alloc::vec::Vec;

use crate::math::{dist2, Vec3};

const NONE: u32 = u32::MAX;

/// `⌊u⌋` as an integer without a call into libm (this runs for every
/// self-avoidance query): the same value as `libm::floor(u) as i64`
/// (saturating, NaN → 0) for every input.
#[inline(always)]
pub(crate) fn floor_i64(u: f64) -> i64 {
    let t = u as i64;
    if (t as f64) > u {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// One vertex's entry: its position as filed and the next vertex of its
/// bucket (`NONE` at the end).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Node {
    pos: Vec3,
    next: u32,
    bucket: u32,
}

/// The cell list. Built once per mesh; updated when a vertex move is accepted.
#[derive(Clone, Debug)]
pub struct CellList {
    radius: f64,
    inv_side: f64,
    mask: usize,
    head: Vec<u32>,
    nodes: Vec<Node>,
    prev: Vec<u32>,
}

/// Per axis of a query: the two hashed super-cube parts of the block's two
/// cubes along that axis, their sub-cube bits, and which of the two holds
/// the query point.
#[derive(Clone, Copy)]
struct AxisPair {
    part: [u64; 2],
    bit: [usize; 2],
    own: usize,
}

/// Where a point is filed (its bucket), as a self-avoidance query finds it
/// on the way ([`CellList::clear_filing`]): an accepted move then files its
/// vertex without hashing the new position a second time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Filing(u32);

impl CellList {
    /// Builds the list for `positions`, for queries of radius up to `radius`.
    pub fn new(positions: &[Vec3], radius: f64) -> CellList {
        let n = positions.len();
        // Vertex ids are u32 and `NONE` must never be one.
        assert!(n < NONE as usize, "more vertices than u32 ids");
        let size = (4 * n).next_power_of_two().max(64);
        let mut cl = CellList {
            radius,
            inv_side: 0.5 / radius,
            mask: size - 1,
            head: alloc::vec![NONE; size],
            nodes: positions
                .iter()
                .map(|&pos| Node {
                    pos,
                    next: NONE,
                    bucket: 0,
                })
                .collect(),
            prev: alloc::vec![NONE; n],
        };
        for (i, p) in positions.iter().enumerate() {
            let b = cl.bucket_of_point(p);
            cl.link(i as u32, b);
        }
        cl
    }

    #[inline]
    fn cell_coords(&self, p: &Vec3) -> [i64; 3] {
        [
            floor_i64(p.x * self.inv_side),
            floor_i64(p.y * self.inv_side),
            floor_i64(p.z * self.inv_side),
        ]
    }

    const MUL: [u64; 3] = [0x9E37_79B9_7F4A_7C15, 0xC2B2_AE3D_27D4_EB4F, 0x1656_67B1_9E37_79F9];

    /// Bucket of the cube whose "super-cube" (2×2×2 cubes) hashes to `h`
    /// and whose position within it is `sub` (0..8): the eight cubes of a
    /// super-cube share one run of eight buckets (32 bytes of `head`), so a
    /// query's 2×2×2 block touches ~3.4 cache lines on average instead of 8
    /// scattered ones — what matters once the table outgrows the caches.
    #[inline(always)]
    fn mix(&self, h: u64, sub: usize) -> usize {
        ((((h ^ (h >> 29)) as usize) << 3) | sub) & self.mask
    }

    #[inline(always)]
    fn hash(&self, c: [i64; 3]) -> usize {
        let sub = (c[0] & 1) as usize | ((c[1] & 1) as usize) << 1 | ((c[2] & 1) as usize) << 2;
        let h = ((c[0] >> 1) as u64).wrapping_mul(Self::MUL[0])
            ^ ((c[1] >> 1) as u64).wrapping_mul(Self::MUL[1])
            ^ ((c[2] >> 1) as u64).wrapping_mul(Self::MUL[2]);
        self.mix(h, sub)
    }

    /// The block's two cubes along one axis: the cube of coordinate `x`
    /// and its lower neighbour if `x` is in the lower half of its cube,
    /// else its upper one.
    #[inline(always)]
    fn axis_pair(&self, x: f64, axis: usize) -> AxisPair {
        let u = x * self.inv_side;
        let c = floor_i64(u);
        let lower = u - (c as f64) < 0.5;
        let lo = if lower { c - 1 } else { c };
        let hi = lo + 1;
        AxisPair {
            part: [
                ((lo >> 1) as u64).wrapping_mul(Self::MUL[axis]),
                ((hi >> 1) as u64).wrapping_mul(Self::MUL[axis]),
            ],
            bit: [((lo & 1) as usize) << axis, ((hi & 1) as usize) << axis],
            own: lower as usize,
        }
    }

    /// The 8 buckets that hold every point within `radius` of `p`, and
    /// which of them `p` itself is filed under.
    #[inline(always)]
    fn block(&self, p: &Vec3) -> ([usize; 8], usize) {
        let (x, y, z) = (self.axis_pair(p.x, 0), self.axis_pair(p.y, 1), self.axis_pair(p.z, 2));
        // x and y combined once (4 values), then each with z's two.
        let xy = [
            (x.part[0] ^ y.part[0], x.bit[0] | y.bit[0]),
            (x.part[1] ^ y.part[0], x.bit[1] | y.bit[0]),
            (x.part[0] ^ y.part[1], x.bit[0] | y.bit[1]),
            (x.part[1] ^ y.part[1], x.bit[1] | y.bit[1]),
        ];
        let mut out = [0usize; 8];
        for (k, o) in out.iter_mut().enumerate() {
            let (h, b) = xy[k & 3];
            let zk = k >> 2;
            *o = self.mix(h ^ z.part[zk], b | z.bit[zk]);
        }
        (out, x.own | y.own << 1 | z.own << 2)
    }

    #[inline]
    fn bucket_of_point(&self, p: &Vec3) -> u32 {
        self.hash(self.cell_coords(p)) as u32
    }

    #[inline]
    fn link(&mut self, i: u32, b: u32) {
        let h = self.head[b as usize];
        let node = &mut self.nodes[i as usize];
        node.next = h;
        node.bucket = b;
        self.prev[i as usize] = NONE;
        if h != NONE {
            self.prev[h as usize] = i;
        }
        self.head[b as usize] = i;
    }

    #[inline]
    fn unlink(&mut self, i: u32) {
        let (p, n) = (self.prev[i as usize], self.nodes[i as usize].next);
        if p != NONE {
            self.nodes[p as usize].next = n;
        } else {
            self.head[self.nodes[i as usize].bucket as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
    }

    /// True if some vertex other than `exclude` lies within distance²
    /// `r2` (inclusive, `r2 ≤ radius²`) of `p`, at the positions filed.
    #[inline]
    pub fn any_within(&self, p: &Vec3, r2: f64, exclude: u32) -> bool {
        self.clear_filing(p, r2, exclude).is_none()
    }

    /// [`CellList::any_within`] negated, with where `p` is filed on a clear
    /// answer: `None` if some vertex other than `exclude` lies within
    /// distance² `r2` of `p`.
    #[inline(always)]
    pub fn clear_filing(&self, p: &Vec3, r2: f64, exclude: u32) -> Option<Filing> {
        debug_assert!(r2 <= self.radius * self.radius * (1.0 + 1e-12));
        let (block, own) = self.block(p);
        for &b in &block {
            let mut j = self.head[b];
            // `NONE` is past the end of `nodes`: one test both ends the
            // bucket and checks the index.
            while let Some(node) = self.nodes.get(j as usize) {
                // the distance first: it fails for almost every candidate
                if dist2(p, &node.pos) <= r2 && j != exclude {
                    return None;
                }
                j = node.next;
            }
        }
        Some(Filing(block[own] as u32))
    }

    /// One record per vertex (its filed position and link), which a
    /// self-avoidance query near the vertex reads: for cache hints.
    #[inline(always)]
    pub(crate) fn records(&self) -> &[impl Sized] {
        &self.nodes
    }

    /// Where `p` is filed.
    #[inline]
    pub fn filing(&self, p: &Vec3) -> Filing {
        Filing(self.bucket_of_point(p))
    }

    /// Calls `f(j)` for every vertex `j != exclude` within distance² `r2`
    /// (`r2 ≤ radius²`) of `p`, at the positions filed.
    pub fn for_each_within<F: FnMut(usize)>(&self, p: &Vec3, r2: f64, exclude: u32, mut f: F) {
        debug_assert!(r2 <= self.radius * self.radius * (1.0 + 1e-12));
        let (block, _) = self.block(p);
        // Two cubes of the block can share a bucket; visit each bucket once.
        for (k, &b) in block.iter().enumerate() {
            if block[..k].contains(&b) {
                continue;
            }
            let mut j = self.head[b];
            while j != NONE {
                let node = &self.nodes[j as usize];
                if j != exclude && dist2(p, &node.pos) <= r2 {
                    f(j as usize);
                }
                j = node.next;
            }
        }
    }

    /// Files vertex `i` under its new position `p`.
    #[inline(always)]
    pub fn relocate(&mut self, i: usize, p: &Vec3) {
        self.relocate_to(i, p, self.filing(p));
    }

    /// [`CellList::relocate`] with the filing of `p` already known (from
    /// [`CellList::clear_filing`] or [`CellList::filing`] of the same `p`).
    #[inline(always)]
    pub fn relocate_to(&mut self, i: usize, p: &Vec3, f: Filing) {
        debug_assert_eq!(f, self.filing(p));
        let b = f.0;
        if b != self.nodes[i].bucket {
            self.unlink(i as u32);
            self.link(i as u32, b);
        }
        self.nodes[i].pos = *p;
    }

    /// True if vertex `i` is filed under the bucket of `p`, with `p`
    /// (bit for bit) as its position.
    pub fn is_filed_at(&self, i: usize, p: &Vec3) -> bool {
        let node = &self.nodes[i];
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        node.bucket == self.bucket_of_point(p)
            && same(node.pos.x, p.x)
            && same(node.pos.y, p.y)
            && same(node.pos.z, p.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_i64_matches_libm_floor() {
        let xs = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            -1.5,
            2.999_999,
            -2.000_001,
            1e15 + 0.5,
            -1e15 - 0.5,
            9.3e18,
            -9.3e18,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for x in xs {
            assert_eq!(floor_i64(x), libm::floor(x) as i64, "x = {x}");
        }
    }
    use crate::math::{uniform, vec3};
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn finds_exactly_the_pairs_a_brute_force_finds() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut pts: Vec<Vec3> = (0..400)
            .map(|_| {
                vec3(
                    uniform(&mut rng) * 8.0 - 4.0,
                    uniform(&mut rng) * 8.0 + 1e3,
                    uniform(&mut rng) * 8.0 - 4.0,
                )
            })
            .collect();
        let mut cl = CellList::new(&pts, 1.0);
        for step in 0..2000 {
            let i = step % pts.len();
            let q = vec3(
                uniform(&mut rng) * 8.0 - 4.0,
                uniform(&mut rng) * 8.0 + 1e3,
                uniform(&mut rng) * 8.0 - 4.0,
            );
            let brute = pts.iter().enumerate().any(|(j, p)| j != i && dist2(&q, p) <= 1.0);
            assert_eq!(cl.any_within(&q, 1.0, i as u32), brute);
            // A clear answer names the bucket a fresh hash of q gives.
            let clear = cl.clear_filing(&q, 1.0, i as u32);
            assert_eq!(clear.is_none(), brute);
            if let Some(f) = clear {
                assert_eq!(f, cl.filing(&q));
            }
            let mut found = Vec::new();
            cl.for_each_within(&q, 1.0, i as u32, |j| found.push(j));
            let mut expect: Vec<usize> = (0..pts.len())
                .filter(|&j| j != i && dist2(&q, &pts[j]) <= 1.0)
                .collect();
            found.sort_unstable();
            expect.sort_unstable();
            assert_eq!(found, expect);
            pts[i] = q;
            match clear {
                Some(f) => cl.relocate_to(i, &q, f),
                None => cl.relocate(i, &q),
            }
        }
        for (i, p) in pts.iter().enumerate() {
            assert!(cl.is_filed_at(i, p));
        }
    }
}
