//! Spatially coherent numbering of a mesh (Hilbert order).
//!
//! A sweep visits vertices in index order and a vertex trial reads its
//! neighbours' positions, sums and triangles. When neighbouring vertices
//! have nearby indices those reads hit the same cache lines; when the
//! numbering is scattered (a mesh that outgrew the caches, or one whose
//! vertices diffused over the surface for millions of sweeps) almost every
//! read is a cache miss. [`hilbert_order`] gives the permutation that sorts
//! vertices along a 3-D Hilbert curve through their bounding box, and
//! [`crate::Mesh::renumbered`] applies a permutation (vertices, triangles and
//! bonds together) while keeping each vertex's original id
//! ([`crate::Mesh::vertex_ids`]) so that outputs can name vertices stably.
//!
//! The Hilbert curve (not the simpler Z order) because consecutive cells of
//! it are always face neighbours: no long jumps between octants, so runs of
//! consecutive indices stay compact in space at every scale. The key is
//! computed with Skilling's transpose formulation (J. Skilling, "Programming
//! the Hilbert curve", AIP Conf. Proc. 707 (2004) 381), 21 bits per axis.

use alloc::vec::Vec;

use crate::math::Vec3;

/// Bits per axis of the Hilbert key (3 × 21 = 63 bits).
const BITS: u32 = 21;

/// The Hilbert index of the integer point `x` (each coordinate below
/// `2^BITS`).
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    // Inverse undo of the excess work (Skilling's AxesToTranspose).
    let m = 1u32 << (BITS - 1);
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in x.iter_mut() {
        *v ^= t;
    }
    // Interleave the transposed bits, most significant first.
    let mut key = 0u64;
    for b in (0..BITS).rev() {
        for v in x {
            key = (key << 1) | ((v >> b) & 1) as u64;
        }
    }
    key
}

/// The new index of every vertex when `positions` are numbered along a
/// Hilbert curve through their bounding box (`new_of_old[old] = new`). Ties
/// (points in the same of the 2^63 cells) keep their old order, so the
/// result is a pure function of the positions.
pub fn hilbert_order(positions: &[Vec3]) -> Vec<u32> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions {
        for (a, x) in [p.x, p.y, p.z].into_iter().enumerate() {
            lo[a] = lo[a].min(x);
            hi[a] = hi[a].max(x);
        }
    }
    // One scale for all axes keeps the cells cubic.
    let span = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f64, f64::max);
    let cells = ((1u64 << BITS) - 1) as f64;
    let scale = if span > 0.0 { cells / span } else { 0.0 };
    let cell = |x: f64, a: usize| -> u32 {
        let c = (x - lo[a]) * scale;
        // NaN and out-of-range values clamp (`as` saturates); positions are
        // finite in a valid mesh.
        (c as u32).min((1u32 << BITS) - 1)
    };
    let mut keyed: Vec<(u64, u32)> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| (hilbert_key([cell(p.x, 0), cell(p.y, 1), cell(p.z, 2)]), i as u32))
        .collect();
    keyed.sort_unstable();
    let mut new_of_old = alloc::vec![0u32; positions.len()];
    for (new, &(_, old)) in keyed.iter().enumerate() {
        new_of_old[old as usize] = new as u32;
    }
    new_of_old
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a key back to its point by brute force over a small grid.
    fn points_by_key(bits: u32) -> Vec<[u32; 3]> {
        let n = 1u32 << bits;
        let shift = BITS - bits;
        let mut pts: Vec<([u32; 3], u64)> = Vec::new();
        for x in 0..n {
            for y in 0..n {
                for z in 0..n {
                    let p = [x << shift, y << shift, z << shift];
                    pts.push(([x, y, z], hilbert_key(p)));
                }
            }
        }
        pts.sort_by_key(|&(_, k)| k);
        pts.into_iter().map(|(p, _)| p).collect()
    }

    #[test]
    fn consecutive_cells_of_the_curve_are_face_neighbours() {
        // On an 8×8×8 grid of cell corners, sorting by key must walk the
        // whole grid in unit steps: the defining property of a Hilbert curve.
        let pts = points_by_key(3);
        assert_eq!(pts.len(), 512);
        for w in pts.windows(2) {
            let d: u32 = (0..3).map(|a| w[0][a].abs_diff(w[1][a])).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0], w[1]);
        }
    }

    #[test]
    fn keys_are_distinct_on_a_grid() {
        let pts = points_by_key(2);
        let mut keys: Vec<u64> = pts
            .iter()
            .map(|p| hilbert_key([p[0] << (BITS - 2), p[1] << (BITS - 2), p[2] << (BITS - 2)]))
            .collect();
        keys.dedup();
        assert_eq!(keys.len(), 64);
    }

    #[test]
    fn the_order_is_a_permutation() {
        let pts: Vec<Vec3> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.37;
                Vec3::new(libm::cos(t) * 5.0, libm::sin(t) * 5.0, (i % 7) as f64)
            })
            .collect();
        let mut seen = alloc::vec![false; pts.len()];
        for &n in &hilbert_order(&pts) {
            assert!(!seen[n as usize]);
            seen[n as usize] = true;
        }
    }
}
