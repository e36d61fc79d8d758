//! Discrete differential geometry of the triangulated surface.
//!
//! Everything the energy terms need about the shape is computed here, once per
//! trial move, and handed to every term (see [`crate::term`]):
//!
//! * per triangle ([`TriGeom`]): the outward unit normal, the three corner
//!   cotangents and the area;
//! * per vertex ([`VertexGeom`]): the mixed ("Voronoi", no obtuse correction)
//!   area `A_i`, the signed discrete total curvature `C_i = C_1 + C_2` and the
//!   outward vertex normal (the normalised, *unweighted* sum of the unit normals
//!   of the incident triangles, MODEL.md §5.0).
//!
//! Cotangent formula (MODEL.md §5a), for vertex `i` with 1-ring `j`:
//!
//! ```text
//! w_ij = (cot α_ij + cot β_ij) / 2
//! h_i  = Σ_j w_ij (r_j − r_i)
//! A_i  = ¼ Σ_j w_ij |r_j − r_i|²
//! C_i  = σ_i |h_i| / A_i,   σ_i = +1 if h_i points into the vesicle, else −1
//! ```
//!
//! so `C_i = 2/R > 0` on a sphere of radius `R`.
//!
//! Numerical form: a cotangent is `u·v / |u × v|` with the cross-product norm
//! (no `sqrt(|u|²|v|² − (u·v)²)`, which cancels catastrophically for small
//! angles), and all three cotangents of a triangle share one `1/|u × v|`.
//! A triangle whose doubled area is not a positive finite number is reported
//! as degenerate ([`TriGeom::is_degenerate`]); the engine rejects any move
//! that would create one instead of pricing it.

use wide::f64x2;

use crate::math::Vec3;

/// Geometry of one triangle, corners in the mesh's stored (canonical) order.
///
/// Besides the normal and area it holds each corner's share of the vertex
/// sums (`h_i` and `A_i` of the cotangent formula), so that re-summing a
/// vertex after a move only adds cached numbers. A corner's four shares are
/// stored side by side (`[h_x, h_y, h_z, A]`) because the vertex sums add
/// them as one 4-vector: this is the innermost operation of every vertex
/// move, and the layout lets the compiler use packed adds.
///
/// The cotangents themselves are not kept (no term reads them; they live on
/// in the corner shares): without them a record is 128 bytes, two cache
/// lines, aligned to them ([`TriGeom::cotangents`] computes them).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct TriGeom {
    /// Per corner `v` (followed by `x, y`): its share of `h`,
    /// `½ (cot_y (r_x − r_v) + cot_x (r_y − r_v))`, as the first three
    /// entries, and its share of the mixed area,
    /// `⅛ (cot_y |r_x − r_v|² + cot_x |r_y − r_v|²)`, as the fourth.
    pub corner: [[f64; 4]; 3],
    /// Outward unit normal.
    pub normal: Vec3,
    /// Triangle area.
    pub area: f64,
}

impl Default for TriGeom {
    fn default() -> Self {
        TriGeom::ZERO
    }
}

/// Below this doubled area (in `l_min²`) a triangle counts as degenerate.
///
/// With the bond window `[1, 1.7]` the smallest possible triangle area is
/// 0.433 (the unit equilateral triangle), so this bound only ever bites on inputs that violate the
/// window (hand-built or imported meshes) — where it turns a NaN into a
/// clean rejection.
pub const DEGENERATE_DOUBLE_AREA: f64 = 1e-12;

/// A vector of two lanes per component: lane 0 one triangle's, lane 1
/// another's.
type V2 = [f64x2; 3];

/// What the geometry of a triangle is built from, for two triangles at
/// once: the edges, the doubled area vector, its length and inverse, the
/// three corner cotangents.
struct PairEdges {
    ab: V2,
    ac: V2,
    bc: V2,
    cross: V2,
    len: f64x2,
    inv: f64x2,
    cot: [f64x2; 3],
}

#[inline(always)]
fn sub2(u: &V2, w: &V2) -> V2 {
    [u[0] - w[0], u[1] - w[1], u[2] - w[2]]
}

#[inline(always)]
fn add2(u: &V2, w: &V2) -> V2 {
    [u[0] + w[0], u[1] + w[1], u[2] + w[2]]
}

#[inline(always)]
fn dot2(u: &V2, w: &V2) -> f64x2 {
    u[0] * w[0] + u[1] * w[1] + u[2] * w[2]
}

#[inline(always)]
fn scale2(u: &V2, s: f64x2) -> V2 {
    [u[0] * s, u[1] * s, u[2] * s]
}

/// The square roots of both lanes, each correctly rounded: one packed
/// square root where the target has one (SSE2, WebAssembly SIMD, aarch64
/// NEON; IEEE 754 rounds it exactly as the scalar one), libm's lane by
/// lane elsewhere — not `wide`'s no_std fallback, whose software square
/// root need not give the same bits. The packed one takes the
/// square-root unit about as long as one scalar root.
#[inline(always)]
fn sqrt2(x: f64x2) -> f64x2 {
    if cfg!(any(
        target_feature = "sse2",
        target_feature = "simd128",
        all(target_feature = "neon", target_arch = "aarch64")
    )) {
        x.sqrt()
    } else {
        let [a, b] = x.to_array();
        f64x2::from_array([libm::sqrt(a), libm::sqrt(b)])
    }
}

impl PairEdges {
    /// The cotangent of a corner is `u·v / |u × v|`, the three sharing one
    /// `1/|u × v|` (no `sqrt(|u|²|v|² − (u·v)²)`, which cancels for small
    /// angles).
    #[inline(always)]
    fn new(p: [&Vec3; 3], q: [&Vec3; 3]) -> PairEdges {
        let load = |k: usize| -> V2 {
            [
                f64x2::from_array([p[k].x, q[k].x]),
                f64x2::from_array([p[k].y, q[k].y]),
                f64x2::from_array([p[k].z, q[k].z]),
            ]
        };
        let (a, b, c) = (load(0), load(1), load(2));
        let ab = sub2(&b, &a);
        let ac = sub2(&c, &a);
        let bc = sub2(&c, &b);
        let cross: V2 = [
            ab[1] * ac[2] - ab[2] * ac[1],
            ab[2] * ac[0] - ab[0] * ac[2],
            ab[0] * ac[1] - ab[1] * ac[0],
        ];
        let len = sqrt2(dot2(&cross, &cross));
        let inv = f64x2::ONE / len;
        // (−1)·x is an exact negation, signed zeros included
        let cot = [
            dot2(&ab, &ac) * inv,
            f64x2::splat(-1.0) * dot2(&ab, &bc) * inv,
            dot2(&ac, &bc) * inv,
        ];
        PairEdges {
            ab,
            ac,
            bc,
            cross,
            len,
            inv,
            cot,
        }
    }
}

/// Two triangles' geometry at once, lane 0 from the corners `p`, lane 1
/// from `q`: the one definition of a triangle's geometry ([`TriGeom::new`]
/// is lane 0 of a pair of equal triangles).
///
/// Each quantity is computed for both triangles in the two halves of one
/// [`wide::f64x2`] (SSE2 on x86-64, NEON on aarch64, plain arrays
/// elsewhere). Packed additions, subtractions, multiplications and
/// divisions round exactly as scalar ones and the square roots are libm's,
/// lane by lane, so a lane's bits do not depend on its partner (tested).
/// The vertex trials evaluate their ring's triangles two at a time through
/// this (docs/PERFORMANCE.md §1.9).
#[inline(always)]
pub(crate) fn tri_geom_pair(p: [&Vec3; 3], q: [&Vec3; 3]) -> [TriGeom; 2] {
    let PairEdges {
        ab,
        ac,
        bc,
        cross,
        len,
        inv,
        cot: [cot_a, cot_b, cot_c],
    } = PairEdges::new(p, q);
    let (lab, lac, lbc) = (dot2(&ab, &ab), dot2(&ac, &ac), dot2(&bc, &bc));
    let (half, eighth) = (f64x2::splat(0.5), f64x2::splat(0.125));
    let h0 = scale2(&add2(&scale2(&ab, cot_c), &scale2(&ac, cot_b)), half);
    let h1 = scale2(&sub2(&scale2(&bc, cot_a), &scale2(&ab, cot_c)), half);
    let h2 = scale2(&add2(&scale2(&ac, cot_b), &scale2(&bc, cot_a)), f64x2::splat(-0.5));
    let area0 = eighth * (cot_c * lab + cot_b * lac);
    let area1 = eighth * (cot_a * lbc + cot_c * lab);
    let area2 = eighth * (cot_b * lac + cot_a * lbc);
    let normal = scale2(&cross, inv);
    let area = half * len;
    let lanes = |v: &V2| v.map(|x| x.to_array());
    let (h0, h1, h2, normal) = (lanes(&h0), lanes(&h1), lanes(&h2), lanes(&normal));
    let (area0, area1, area2, area) = (area0.to_array(), area1.to_array(), area2.to_array(), area.to_array());
    let one = |k: usize| TriGeom {
        corner: [
            [h0[0][k], h0[1][k], h0[2][k], area0[k]],
            [h1[0][k], h1[1][k], h1[2][k], area1[k]],
            [h2[0][k], h2[1][k], h2[2][k], area2[k]],
        ],
        normal: Vec3::new(normal[0][k], normal[1][k], normal[2][k]),
        area: area[k],
    };
    [one(0), one(1)]
}

impl TriGeom {
    /// All zeros (a placeholder; [`TriGeom::is_degenerate`] is true for it).
    pub const ZERO: TriGeom = TriGeom {
        corner: [[0.0; 4]; 3],
        normal: Vec3::new(0.0, 0.0, 0.0),
        area: 0.0,
    };

    /// Computes the geometry of the triangle `(a, b, c)` (counter-clockwise
    /// seen from outside): lane 0 of the engine's two-triangle evaluation with the triangle in
    /// both lanes, which costs about what a scalar evaluation costs and
    /// keeps one definition of the formulas.
    #[inline]
    pub fn new(a: &Vec3, b: &Vec3, c: &Vec3) -> TriGeom {
        let [g, _] = tri_geom_pair([a, b, c], [a, b, c]);
        g
    }

    /// The cotangents of the interior angles at `a`, `b` and `c`, as
    /// [`TriGeom::new`] computes them: `u·v / |u × v|`, with the
    /// cross-product norm shared by the three.
    #[inline]
    pub fn cotangents(a: &Vec3, b: &Vec3, c: &Vec3) -> [f64; 3] {
        PairEdges::new([a, b, c], [a, b, c]).cot.map(|x| x.to_array()[0])
    }

    /// `*self = *other`, field by field: a whole-struct assignment of these
    /// 128 bytes can compile to a `memcpy` call, and the engine does six of
    /// them per accepted vertex move.
    #[inline(always)]
    pub fn copy_from(&mut self, other: &TriGeom) {
        self.corner = other.corner;
        self.normal = other.normal;
        self.area = other.area;
    }

    /// Corner `q`'s share of the vertex vector `h` (see [`TriGeom::corner`]).
    #[inline]
    pub fn corner_h(&self, q: usize) -> Vec3 {
        let c = &self.corner[q];
        Vec3::new(c[0], c[1], c[2])
    }

    /// Corner `q`'s share of the mixed vertex area (see [`TriGeom::corner`]).
    #[inline]
    pub fn corner_area(&self, q: usize) -> f64 {
        self.corner[q][3]
    }

    /// True when the triangle has (numerically) no area, so that its normal
    /// and cotangents are undefined.
    #[inline]
    pub fn is_degenerate(&self) -> bool {
        // one comparison chain: NaN fails the first, +inf the second
        !(2.0 * self.area > DEGENERATE_DOUBLE_AREA && self.area < f64::INFINITY)
    }
}

/// Geometry of one vertex, derived from its incident triangles.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VertexGeom {
    /// Mixed (Voronoi) area `A_i` without obtuse correction; it sums to the
    /// total area over all vertices and may be small or negative for very
    /// obtuse 1-rings (MODEL.md §5a).
    pub area: f64,
    /// Signed discrete total curvature `C_i = C_1 + C_2` (`2/R` on a sphere).
    /// The mean curvature is `C_i / 2`.
    pub curvature: f64,
    /// Outward unit vertex normal: the normalised unweighted sum of the unit
    /// normals of the incident triangles.
    pub normal: Vec3,
}

impl VertexGeom {
    /// All zeros (a placeholder).
    pub const ZERO: VertexGeom = VertexGeom {
        area: 0.0,
        curvature: 0.0,
        normal: Vec3::new(0.0, 0.0, 0.0),
    };
}

impl Default for VertexGeom {
    fn default() -> Self {
        VertexGeom::ZERO
    }
}

/// Running sums for one vertex; see [`VertexAccumulator::add`].
///
/// Plain arrays rather than vectors so that the four `h`/area lanes are
/// added as one packed operation. The order of the additions is the order of
/// the calls, so a vertex summed over its ring in ring order gives the same
/// bits whichever code path does it.
///
/// The mesh keeps one per vertex (the raw sums behind [`VertexGeom`]) so that
/// a vertex move updates its neighbours by the two triangles that changed
/// ([`VertexAccumulator::replace`]) instead of re-summing their rings. 64-byte
/// aligned: one cache line per vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct VertexAccumulator {
    ha: [f64; 4],
    n: [f64; 3],
}

impl VertexAccumulator {
    #[inline]
    pub(crate) fn new() -> Self {
        VertexAccumulator {
            ha: [0.0; 4],
            n: [0.0; 3],
        }
    }

    /// Adds the contribution of triangle `g` to its corner `q`.
    #[inline(always)]
    pub(crate) fn add(&mut self, g: &TriGeom, q: usize) {
        let c = &g.corner[q];
        for (a, x) in self.ha.iter_mut().zip(c) {
            *a += x;
        }
        self.n[0] += g.normal.x;
        self.n[1] += g.normal.y;
        self.n[2] += g.normal.z;
    }

    /// Swaps the contribution of `old` to its corner `q` for that of `new`
    /// (the same triangle before and after a move of another corner). The
    /// result differs from a re-sum over the ring by round-off only; the
    /// engine re-sums every vertex every [`crate::REFRESH_SWEEPS`] sweeps,
    /// which makes the caches exact again.
    #[inline(always)]
    pub(crate) fn replace(&mut self, old: &TriGeom, new: &TriGeom, q: usize) {
        self.swap(old, q, new, q);
    }

    /// Swaps the contribution of triangle `old` to its corner `q_old` for
    /// that of triangle `new` to its corner `q_new` (a flip replaces one
    /// triangle around a vertex by another); round-off as for
    /// [`VertexAccumulator::replace`].
    #[inline(always)]
    pub(crate) fn swap(&mut self, old: &TriGeom, q_old: usize, new: &TriGeom, q_new: usize) {
        let (o, n) = (&old.corner[q_old], &new.corner[q_new]);
        for ((a, x), y) in self.ha.iter_mut().zip(n).zip(o) {
            *a += x - y;
        }
        self.n[0] += new.normal.x - old.normal.x;
        self.n[1] += new.normal.y - old.normal.y;
        self.n[2] += new.normal.z - old.normal.z;
    }

    /// Takes away the contribution of triangle `g` to its corner `q` (a
    /// triangle a flip removes from around a vertex).
    #[inline(always)]
    pub(crate) fn remove(&mut self, g: &TriGeom, q: usize) {
        let c = &g.corner[q];
        for (a, x) in self.ha.iter_mut().zip(c) {
            *a -= x;
        }
        self.n[0] -= g.normal.x;
        self.n[1] -= g.normal.y;
        self.n[2] -= g.normal.z;
    }

    /// The seven sums `[h_x, h_y, h_z, A, n_x, n_y, n_z]`.
    pub(crate) fn to_array(self) -> [f64; 7] {
        let [a, b, c, d] = self.ha;
        let [e, f, g] = self.n;
        [a, b, c, d, e, f, g]
    }

    /// The inverse of [`VertexAccumulator::to_array`].
    pub(crate) fn from_array(x: &[f64; 7]) -> Self {
        VertexAccumulator {
            ha: [x[0], x[1], x[2], x[3]],
            n: [x[4], x[5], x[6]],
        }
    }

    /// Largest absolute difference between the lanes of two sums.
    pub(crate) fn max_abs_difference(&self, other: &VertexAccumulator) -> f64 {
        let a = self.ha.iter().chain(&self.n);
        let b = other.ha.iter().chain(&other.n);
        a.zip(b).fold(0.0, |w: f64, (x, y)| w.max((x - y).abs()))
    }

    #[inline]
    pub(crate) fn finish(&self) -> VertexGeom {
        let [hx, hy, hz, area] = self.ha;
        let [nx, ny, nz] = self.n;
        // h points inward on convex regions; inward is −normal_sum.
        let sigma = if hx * nx + hy * ny + hz * nz <= 0.0 { 1.0 } else { -1.0 };
        // Both lengths in one square root and both quotients in one
        // division of a two-lane register: seven vertices are finished per
        // vertex trial, and the square-root and division unit takes about
        // as long for two lanes as for one. Each lane is correctly rounded,
        // so the bits are those of the scalar operations. One division for
        // the normal's three components: a division costs several
        // multiplications.
        let [nlen, hlen] = sqrt2(f64x2::from_array([
            nx * nx + ny * ny + nz * nz,
            hx * hx + hy * hy + hz * hz,
        ]))
        .to_array();
        let [inv, curvature] = (f64x2::from_array([1.0, sigma * hlen]) / f64x2::from_array([nlen, area])).to_array();
        VertexGeom {
            area,
            curvature,
            normal: Vec3::new(nx * inv, ny * inv, nz * inv),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;

    #[test]
    fn corner_contributions_sum_to_the_triangle_area() {
        let g = TriGeom::new(&vec3(0.1, 0.0, 0.3), &vec3(1.3, 0.2, 0.0), &vec3(0.4, 1.1, -0.2));
        let s: f64 = (0..3).map(|q| g.corner_area(q)).sum();
        assert!((s - g.area).abs() < 1e-15);
        // Σ_corners h = 0 for a single triangle (translation invariance)
        let h = g.corner_h(0) + g.corner_h(1) + g.corner_h(2);
        assert!(h.norm() < 1e-15);
    }

    #[test]
    fn equilateral_triangle() {
        let g = TriGeom::new(
            &vec3(0.0, 0.0, 0.0),
            &vec3(1.0, 0.0, 0.0),
            &vec3(0.5, libm::sqrt(3.0) / 2.0, 0.0),
        );
        let c = 1.0 / libm::sqrt(3.0);
        let cot = TriGeom::cotangents(
            &vec3(0.0, 0.0, 0.0),
            &vec3(1.0, 0.0, 0.0),
            &vec3(0.5, libm::sqrt(3.0) / 2.0, 0.0),
        );
        for x in cot {
            assert!((x - c).abs() < 1e-15);
        }
        assert!((g.area - libm::sqrt(3.0) / 4.0).abs() < 1e-15);
        assert!((g.normal - vec3(0.0, 0.0, 1.0)).norm() < 1e-15);
        assert!(!g.is_degenerate());
    }

    #[test]
    fn right_and_obtuse_angles() {
        // right angle at a: cot = 0; obtuse angle at a (120°): cot = -1/sqrt(3)
        let g = TriGeom::cotangents(&vec3(0.0, 0.0, 0.0), &vec3(1.0, 0.0, 0.0), &vec3(0.0, 2.0, 0.0));
        assert!(g[0].abs() < 1e-15);
        assert!((g[1] - 0.5).abs() < 1e-15); // angle at b: adjacent 1, opposite 2
        let h = TriGeom::cotangents(
            &vec3(0.0, 0.0, 0.0),
            &vec3(1.0, 0.0, 0.0),
            &vec3(-0.5, libm::sqrt(3.0) / 2.0, 0.0),
        );
        assert!((h[0] + 1.0 / libm::sqrt(3.0)).abs() < 1e-15);
    }

    #[test]
    fn degenerate_triangle_is_flagged_not_nan_priced() {
        let g = TriGeom::new(&vec3(0.0, 0.0, 0.0), &vec3(1.0, 0.0, 0.0), &vec3(2.0, 0.0, 0.0));
        assert!(g.is_degenerate());
        let g = TriGeom::new(&vec3(0.0, 0.0, 0.0), &vec3(0.0, 0.0, 0.0), &vec3(2.0, 0.0, 0.0));
        assert!(g.is_degenerate());
    }

    /// Every field of `a` and `b` has the same bits.
    fn same_bits(a: &TriGeom, b: &TriGeom) -> bool {
        let f = |g: &TriGeom| {
            let mut v: alloc::vec::Vec<u64> = g.corner.iter().flatten().map(|x| x.to_bits()).collect();
            v.extend(g.normal.iter().map(|x| x.to_bits()));
            v.push(g.area.to_bits());
            v
        };
        f(a) == f(b)
    }

    /// The triangle's geometry from the textbook formulas (angles from
    /// `atan2`, shares summed edge by edge), as a check of the formulas
    /// rather than of their rounding.
    fn reference(a: &Vec3, b: &Vec3, c: &Vec3) -> TriGeom {
        let p = [*a, *b, *c];
        let cot = |k: usize| {
            let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
            let angle = libm::atan2(u.cross(&v).norm(), u.dot(&v));
            libm::cos(angle) / libm::sin(angle)
        };
        let cots = [cot(0), cot(1), cot(2)];
        let mut corner = [[0.0; 4]; 3];
        for (v, share) in corner.iter_mut().enumerate() {
            // the edge to x is weighted by the cotangent at the third corner y
            for (x, y) in [((v + 1) % 3, (v + 2) % 3), ((v + 2) % 3, (v + 1) % 3)] {
                let e = p[x] - p[v];
                for d in 0..3 {
                    share[d] += 0.5 * cots[y] * e[d];
                }
                share[3] += 0.125 * cots[y] * e.norm_squared();
            }
        }
        let n = (b - a).cross(&(c - a));
        TriGeom {
            corner,
            normal: n / n.norm(),
            area: 0.5 * n.norm(),
        }
    }

    #[test]
    fn a_lane_does_not_depend_on_its_partner_and_matches_the_formulas() {
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0;
        let mut cases = alloc::vec::Vec::new();
        for _ in 0..2000 {
            cases.push([0, 1, 2].map(|_| vec3(u(), u(), u())));
        }
        // right angles (zero dot products, signed zeros), a degenerate and a
        // tiny triangle, and huge coordinates
        cases.push([vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0)]);
        cases.push([vec3(0.0, 0.0, 0.0), vec3(-1.0, 0.0, 0.0), vec3(0.0, 0.0, -2.0)]);
        cases.push([vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0), vec3(2.0, 0.0, 0.0)]);
        cases.push([vec3(0.0, 0.0, 0.0), vec3(1e-9, 0.0, 0.0), vec3(0.0, 1e-9, 1e-9)]);
        cases.push([
            vec3(1e8, 1e8, 0.0),
            vec3(1e8 + 1.0, 1e8, 0.0),
            vec3(1e8, 1e8 + 1.0, 0.5),
        ]);
        // Each lane against the triangle alone (both lanes equal): what a
        // trial computes next to one triangle, the re-sum computes next to
        // itself, and the caches must agree to the bit.
        for (k, p) in cases.iter().enumerate() {
            let q = &cases[(k * 7 + 3) % cases.len()];
            let [g, h] = tri_geom_pair([&p[0], &p[1], &p[2]], [&q[0], &q[1], &q[2]]);
            let (g1, h1) = (TriGeom::new(&p[0], &p[1], &p[2]), TriGeom::new(&q[0], &q[1], &q[2]));
            assert!(same_bits(&g, &g1), "lane 0 of case {k}: {g:?} vs {g1:?}");
            assert!(same_bits(&h, &h1), "lane 1 of case {k}: {h:?} vs {h1:?}");
            if !g.is_degenerate() {
                let r = reference(&p[0], &p[1], &p[2]);
                let scale = 1.0 + r.corner.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
                let worst = g.corner.iter().flatten().zip(r.corner.iter().flatten());
                let worst = worst.fold((g.normal - r.normal).norm(), |m, (x, y)| m.max((x - y).abs()));
                assert!(worst <= 1e-9 * scale, "case {k}: {worst:e} from the textbook formulas");
            }
        }
    }

    #[test]
    fn cotangents_stay_accurate_for_needle_triangles() {
        // angle of 1e-7 rad at a: cot ≈ 1e7; the cancellation-prone formula
        // loses about half of the digits here.
        let eps = 1e-7;
        let cot = TriGeom::cotangents(
            &vec3(0.0, 0.0, 0.0),
            &vec3(1.0, 0.0, 0.0),
            &vec3(libm::cos(eps), libm::sin(eps), 0.0),
        );
        let exact = libm::cos(eps) / libm::sin(eps);
        assert!(((cot[0] - exact) / exact).abs() < 1e-9);
    }
}
