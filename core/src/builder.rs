//! Builders for initial meshes.
//!
//! * [`dipyramid`] — the reference start (MODEL.md §2.1): a pentagonal
//!   dipyramid whose ten flat faces are tiled by equilateral triangles of side
//!   `l0 = 1.2`, with the reference's vertex numbering (which fixes the order
//!   of the sequential sweep).
//! * [`icosphere`] — a geodesic sphere, for tests and analytic checks only.
//! * [`project_to_sphere`] — any mesh pushed radially onto a sphere (test
//!   meshes; not valid MC starts, the bond lengths spread too far).

use alloc::vec::Vec;

use crate::error::MeshError;
use crate::math::{dist2, norm, vec3, Vec3};
use crate::mesh::Mesh;

/// Bond length of the initial dipyramid (`DEF_A0` of the reference).
pub const DIPYRAMID_BOND: f64 = 1.2;

/// In-plane circumradius step `ξ = l0 / (2 sin(π/5))` of the dipyramid.
pub fn dipyramid_xi() -> f64 {
    DIPYRAMID_BOND / (2.0 * libm::sin(core::f64::consts::PI / 5.0))
}

/// Height step `z0 = sqrt(l0² − ξ²)` between rings of the dipyramid.
pub fn dipyramid_z0() -> f64 {
    let xi = dipyramid_xi();
    libm::sqrt(DIPYRAMID_BOND * DIPYRAMID_BOND - xi * xi)
}

/// Height of the bottom apex, `−nshell · z0`: the reference's substrate
/// height `z_ad` (−10.724914687230324 for `nshell = 17`).
pub fn dipyramid_bottom(nshell: usize) -> f64 {
    -(nshell as f64) * dipyramid_z0()
}

/// Number of vertices of the dipyramid, `5 nshell² + 2`.
pub fn dipyramid_vertex_count(nshell: usize) -> usize {
    5 * nshell * nshell + 2
}

/// Vertex positions of the dipyramid in the reference's index order.
pub fn dipyramid_positions(nshell: usize) -> Vec<Vec3> {
    let n = nshell;
    let xi = dipyramid_xi();
    let z0 = dipyramid_z0();
    let mut upper: Vec<Vec3> = Vec::with_capacity(1 + 5 * n * (n + 1) / 2);
    upper.push(vec3(0.0, 0.0, n as f64 * z0));
    for i in 1..=n {
        let z = z0 * (n - i) as f64;
        let corner = |k: usize| {
            let th = 2.0 * core::f64::consts::PI * (k % 5) as f64 / 5.0;
            let r = i as f64 * xi;
            (r * libm::sin(th), r * libm::cos(th))
        };
        for k in 0..5 {
            let (x0, y0) = corner(k);
            let (x1, y1) = corner(k + 1);
            for j in 0..i {
                let f = j as f64 / i as f64;
                upper.push(vec3(x0 + f * (x1 - x0), y0 + f * (y1 - y0), z));
            }
        }
    }
    let total = dipyramid_vertex_count(n);
    let mut pos = upper.clone();
    // 1-based: vertex m (lower half) mirrors vertex N − m + 1.
    for m in (upper.len() + 1)..=total {
        let src = &upper[total - m];
        pos.push(vec3(src.x, src.y, -src.z));
    }
    pos
}

/// The initial mesh of the reference: a subdivided pentagonal dipyramid
/// with `5 nshell² + 2` vertices, all bonds of length 1.2, no proteins.
///
/// `nshell = 17` gives 1447 vertices, 4335 bonds, 2890 triangles.
pub fn dipyramid(nshell: usize) -> Result<Mesh, MeshError> {
    if nshell == 0 {
        return Err(MeshError::TooFewVertices(2));
    }
    let pos = dipyramid_positions(nshell);
    let l2 = DIPYRAMID_BOND * DIPYRAMID_BOND;
    let nb = neighbour_pairs(&pos, DIPYRAMID_BOND * 1.05, |a, b| (dist2(a, b) - l2).abs() <= 1e-3);
    let tris = triangles_from_neighbours(&pos, &nb);
    Mesh::from_triangles(&pos, &tris)
}

/// For every vertex, the indices of the vertices `j` with `accept(p_i, p_j)`
/// among those closer than `reach` (found through a hashed grid).
fn neighbour_pairs<F: Fn(&Vec3, &Vec3) -> bool>(pos: &[Vec3], reach: f64, accept: F) -> Vec<Vec<u32>> {
    let cells = crate::cells::CellList::new(pos, reach);
    let mut nb: Vec<Vec<u32>> = alloc::vec![Vec::new(); pos.len()];
    for (i, p) in pos.iter().enumerate() {
        cells.for_each_within(p, reach * reach, i as u32, |j| {
            if accept(p, &pos[j]) {
                nb[i].push(j as u32);
            }
        });
        nb[i].sort_unstable();
    }
    nb
}

/// Triangles of a convex, star-shaped (about the origin) polyhedron from its
/// neighbour lists: each vertex's neighbours are sorted by angle about the
/// radial direction, consecutive pairs form triangles.
fn triangles_from_neighbours(pos: &[Vec3], nb: &[Vec<u32>]) -> Vec<[u32; 3]> {
    let mut tris = Vec::new();
    for (v, list) in nb.iter().enumerate() {
        let r = pos[v] / norm(&pos[v]);
        let helper = if r.x.abs() < 0.9 {
            vec3(1.0, 0.0, 0.0)
        } else {
            vec3(0.0, 1.0, 0.0)
        };
        let e1 = {
            let t = helper - r * r.dot(&helper);
            t / norm(&t)
        };
        let e2 = r.cross(&e1);
        let mut sorted: Vec<(f64, u32)> = list
            .iter()
            .map(|&j| {
                let d = pos[j as usize] - pos[v];
                (libm::atan2(d.dot(&e2), d.dot(&e1)), j)
            })
            .collect();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let d = sorted.len();
        for s in 0..d {
            let (x, y) = (sorted[s].1, sorted[(s + 1) % d].1);
            if (v as u32) < x && (v as u32) < y {
                tris.push([v as u32, x, y]);
            }
        }
    }
    tris
}

/// A geodesic icosphere of frequency `f` (`10 f² + 2` vertices) on a sphere
/// of radius `radius` (for tests: `f = 12` gives 1442 vertices).
pub fn icosphere(f: usize, radius: f64) -> Result<Mesh, MeshError> {
    let f = f.max(1);
    let phi = (1.0 + libm::sqrt(5.0)) / 2.0;
    let base = [
        vec3(-1.0, phi, 0.0),
        vec3(1.0, phi, 0.0),
        vec3(-1.0, -phi, 0.0),
        vec3(1.0, -phi, 0.0),
        vec3(0.0, -1.0, phi),
        vec3(0.0, 1.0, phi),
        vec3(0.0, -1.0, -phi),
        vec3(0.0, 1.0, -phi),
        vec3(phi, 0.0, -1.0),
        vec3(phi, 0.0, 1.0),
        vec3(-phi, 0.0, -1.0),
        vec3(-phi, 0.0, 1.0),
    ];
    let faces: [[usize; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut keys: Vec<([i64; 3], u32)> = Vec::new();
    let mut pos: Vec<Vec3> = Vec::new();
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let index_of = |p: Vec3, keys: &mut Vec<([i64; 3], u32)>, pos: &mut Vec<Vec3>| -> u32 {
        let q = p / norm(&p);
        let key = [
            libm::round(q.x * 1e9) as i64,
            libm::round(q.y * 1e9) as i64,
            libm::round(q.z * 1e9) as i64,
        ];
        match keys.binary_search_by(|e| e.0.cmp(&key)) {
            Ok(k) => keys[k].1,
            Err(k) => {
                let id = pos.len() as u32;
                keys.insert(k, (key, id));
                pos.push(q * radius);
                id
            }
        }
    };
    for face in faces.iter() {
        let (a, mut b, mut c) = (base[face[0]], base[face[1]], base[face[2]]);
        if (b - a).cross(&(c - a)).dot(&(a + b + c)) < 0.0 {
            core::mem::swap(&mut b, &mut c);
        }
        let mut grid = alloc::vec![0u32; (f + 1) * (f + 1)];
        for i in 0..=f {
            for j in 0..=(f - i) {
                let p = a + (b - a) * (i as f64 / f as f64) + (c - a) * (j as f64 / f as f64);
                grid[i * (f + 1) + j] = index_of(p, &mut keys, &mut pos);
            }
        }
        let g = |i: usize, j: usize| grid[i * (f + 1) + j];
        for i in 0..f {
            for j in 0..(f - i) {
                tris.push([g(i, j), g(i + 1, j), g(i, j + 1)]);
                if i + j + 1 < f {
                    tris.push([g(i + 1, j), g(i + 1, j + 1), g(i, j + 1)]);
                }
            }
        }
    }
    Mesh::from_triangles(&pos, &tris)
}

/// The same topology with every vertex pushed radially onto the sphere of
/// radius `radius` about the origin (labels kept).
pub fn project_to_sphere(mesh: &Mesh, radius: f64) -> Mesh {
    let mut m = mesh.clone();
    let pos: Vec<Vec3> = mesh.positions().iter().map(|p| p * (radius / norm(p))).collect();
    m.set_positions_unchecked(&pos);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dipyramid_counts_and_degrees() {
        for n in [1usize, 2, 3, 5, 17] {
            let m = dipyramid(n).unwrap();
            let nv = 5 * n * n + 2;
            assert_eq!(m.n_vertices(), nv);
            assert_eq!(m.n_bonds(), 3 * nv - 6);
            assert_eq!(m.n_triangles(), 2 * nv - 4);
            m.check_topology().unwrap();
        }
        let m = dipyramid(17).unwrap();
        let mut hist = [0usize; 17];
        for v in 0..m.n_vertices() {
            hist[m.degree(v)] += 1;
        }
        assert_eq!(hist[4], 5);
        assert_eq!(hist[5], 2);
        assert_eq!(hist[6], 1440);
        assert_eq!(m.n_vertices(), 1447);
        assert_eq!(m.n_bonds(), 4335);
        assert_eq!(m.n_triangles(), 2890);
    }

    #[test]
    fn dipyramid_geometry_matches_model() {
        let m = dipyramid(17).unwrap();
        let (lo, hi) = m.bond_length_range();
        assert!((lo - 1.2).abs() < 1e-12 && (hi - 1.2).abs() < 1e-12);
        assert!((dipyramid_z0() - 0.6308773345429602).abs() < 1e-15);
        let top = m.position(0).z;
        let bottom = m.position(1446).z;
        assert!((top - 10.724914687230324).abs() < 1e-12);
        assert!((bottom + 10.724914687230324).abs() < 1e-12);
        assert_eq!(dipyramid_bottom(17), bottom);
        assert!((m.total_area() - 1802.0256601946917).abs() < 1e-8);
        assert!((m.volume() - 5_119.315_484_177_766).abs() < 1e-7);
        let s: f64 = (0..m.n_vertices()).map(|v| m.vertex_geometry(v).area).sum();
        assert!((s - m.total_area()).abs() < 1e-9);
    }

    #[test]
    fn icosphere_counts() {
        let m = icosphere(12, 10.0).unwrap();
        assert_eq!(m.n_vertices(), 1442);
        m.check_topology().unwrap();
        assert!(m.volume() > 0.0);
    }
}
