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

/// The cell list. Built once per mesh; updated when a vertex move is accepted.
#[derive(Clone, Debug)]
pub struct CellList {
    radius: f64,
    inv_side: f64,
    mask: usize,
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    bucket: Vec<u32>,
}

impl CellList {
    /// Builds the list for `positions`, for queries of radius up to `radius`.
    pub fn new(positions: &[Vec3], radius: f64) -> CellList {
        let n = positions.len();
        let size = (4 * n).next_power_of_two().max(64);
        let mut cl = CellList {
            radius,
            inv_side: 0.5 / radius,
            mask: size - 1,
            head: alloc::vec![NONE; size],
            next: alloc::vec![NONE; n],
            prev: alloc::vec![NONE; n],
            bucket: alloc::vec![0; n],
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
    #[inline]
    fn mix(&self, hx: u64, hy: u64, hz: u64, sub: usize) -> usize {
        let h = hx ^ hy ^ hz;
        ((((h ^ (h >> 29)) as usize) << 3) | sub) & self.mask
    }

    #[inline]
    fn hash(&self, c: [i64; 3]) -> usize {
        let sub = (c[0] & 1) as usize | ((c[1] & 1) as usize) << 1 | ((c[2] & 1) as usize) << 2;
        self.mix(
            ((c[0] >> 1) as u64).wrapping_mul(Self::MUL[0]),
            ((c[1] >> 1) as u64).wrapping_mul(Self::MUL[1]),
            ((c[2] >> 1) as u64).wrapping_mul(Self::MUL[2]),
            sub,
        )
    }

    /// The 8 buckets that hold every point within `radius` of `p`.
    #[inline]
    fn block(&self, p: &Vec3) -> [usize; 8] {
        let mut parts = [[0u64; 2]; 3];
        let mut bits = [[0usize; 2]; 3];
        for (axis, x) in [p.x, p.y, p.z].into_iter().enumerate() {
            let u = x * self.inv_side;
            let c = floor_i64(u);
            // lower neighbour if p is in the lower half of its cube
            let lo = if u - (c as f64) < 0.5 { c - 1 } else { c };
            for (j, cj) in [lo, lo + 1].into_iter().enumerate() {
                parts[axis][j] = ((cj >> 1) as u64).wrapping_mul(Self::MUL[axis]);
                bits[axis][j] = ((cj & 1) as usize) << axis;
            }
        }
        let mut out = [0usize; 8];
        for (k, o) in out.iter_mut().enumerate() {
            let (a, b, c) = (k & 1, (k >> 1) & 1, k >> 2);
            *o = self.mix(
                parts[0][a],
                parts[1][b],
                parts[2][c],
                bits[0][a] | bits[1][b] | bits[2][c],
            );
        }
        out
    }

    #[inline]
    fn bucket_of_point(&self, p: &Vec3) -> u32 {
        self.hash(self.cell_coords(p)) as u32
    }

    #[inline]
    fn link(&mut self, i: u32, b: u32) {
        let h = self.head[b as usize];
        self.next[i as usize] = h;
        self.prev[i as usize] = NONE;
        if h != NONE {
            self.prev[h as usize] = i;
        }
        self.head[b as usize] = i;
        self.bucket[i as usize] = b;
    }

    #[inline]
    fn unlink(&mut self, i: u32) {
        let (p, n) = (self.prev[i as usize], self.next[i as usize]);
        if p != NONE {
            self.next[p as usize] = n;
        } else {
            self.head[self.bucket[i as usize] as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
    }

    /// True if some vertex other than `exclude` lies within distance²
    /// `r2` (inclusive, `r2 ≤ radius²`) of `p`.
    #[inline]
    pub fn any_within(&self, p: &Vec3, r2: f64, exclude: u32, positions: &[Vec3]) -> bool {
        debug_assert!(r2 <= self.radius * self.radius * (1.0 + 1e-12));
        for b in self.block(p) {
            let mut j = self.head[b];
            while j != NONE {
                if j != exclude && dist2(p, &positions[j as usize]) <= r2 {
                    return true;
                }
                j = self.next[j as usize];
            }
        }
        false
    }

    /// Calls `f(j)` for every vertex `j != exclude` within distance² `r2`
    /// (`r2 ≤ radius²`) of `p`.
    pub fn for_each_within<F: FnMut(usize)>(&self, p: &Vec3, r2: f64, exclude: u32, positions: &[Vec3], mut f: F) {
        debug_assert!(r2 <= self.radius * self.radius * (1.0 + 1e-12));
        let block = self.block(p);
        // Two cubes of the block can share a bucket; visit each bucket once.
        for (k, &b) in block.iter().enumerate() {
            if block[..k].contains(&b) {
                continue;
            }
            let mut j = self.head[b];
            while j != NONE {
                if j != exclude && dist2(p, &positions[j as usize]) <= r2 {
                    f(j as usize);
                }
                j = self.next[j as usize];
            }
        }
    }

    /// Files vertex `i` under its new position `p`.
    #[inline(always)]
    pub fn relocate(&mut self, i: usize, p: &Vec3) {
        let b = self.bucket_of_point(p);
        if b != self.bucket[i] {
            self.unlink(i as u32);
            self.link(i as u32, b);
        }
    }

    /// True if vertex `i` is filed under the bucket of `p`.
    pub fn is_filed_at(&self, i: usize, p: &Vec3) -> bool {
        self.bucket[i] == self.bucket_of_point(p)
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
            assert_eq!(cl.any_within(&q, 1.0, i as u32, &pts), brute);
            let mut found = Vec::new();
            cl.for_each_within(&q, 1.0, i as u32, &pts, |j| found.push(j));
            let mut expect: Vec<usize> = (0..pts.len())
                .filter(|&j| j != i && dist2(&q, &pts[j]) <= 1.0)
                .collect();
            found.sort_unstable();
            expect.sort_unstable();
            assert_eq!(found, expect);
            pts[i] = q;
            cl.relocate(i, &q);
        }
        for (i, p) in pts.iter().enumerate() {
            assert!(cl.is_filed_at(i, p));
        }
    }
}
