//! The closed triangulated surface: positions, CCW 1-rings, triangles, bonds,
//! protein labels and cached geometry.
//!
//! Storage is struct-of-arrays with `u32` indices. Every vertex's 1-ring is a
//! fixed-capacity [`heapless::Vec`] of at most [`MAX_DEGREE`] neighbours, in
//! counter-clockwise order seen from outside; slot `s` of vertex `v` also
//! stores the id of the triangle `(v, ring[s], ring[s+1])`. Triangles keep
//! their corners counter-clockwise from outside and rotated so that the
//! smallest index comes first; bonds store `[min, max]`. These canonical
//! forms make every cached quantity a pure function of the cyclic topology
//! and the positions, so that a flip applied twice, a checkpoint round trip or
//! a from-scratch recomputation reproduce the caches bit for bit.

use alloc::vec::Vec;

use crate::error::MeshError;
use crate::geometry::{TriGeom, VertexAccumulator, VertexGeom};
use crate::math::{dist2, norm2, prefetch, Vec3};

/// Maximal vertex degree. A bond flip that would give a vertex more
/// neighbours is rejected (and counted, see
/// [`crate::engine::Stats::flip_degree_cap`]); a mesh with a larger degree
/// cannot be built. At κ = 20 degrees above 12 are very rare.
pub const MAX_DEGREE: usize = 16;

/// Minimal vertex degree. Flips never take a vertex below it (a flip at a
/// degree-3 endpoint would need its two opposite vertices to be unbonded,
/// which they never are).
pub const MIN_DEGREE: usize = 3;

/// A neighbour list of fixed capacity.
pub type RingVec = heapless::Vec<u32, MAX_DEGREE>;

/// The 1-ring of one vertex: neighbours in CCW order seen from outside and,
/// in the same slots, the ids of the triangles `(v, nb[s], nb[s+1])`.
///
/// Rings are kept rotated so that the smallest neighbour comes first: every
/// sum over a ring then runs in one canonical order.
#[derive(Clone, Debug, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ring {
    /// Neighbour vertex indices, CCW.
    pub nb: RingVec,
    /// `tri[s]` is the triangle `(v, nb[s], nb[(s+1) % len])`.
    pub tri: RingVec,
    /// Derived: the position of the ring's own vertex among the corners of
    /// `tri[s]` (rebuilt on load, so not stored).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub(crate) corner: heapless::Vec<u8, MAX_DEGREE>,
}

/// Equality of the stored data (`nb`, `tri`); the derived corner cache is
/// ignored, so a ring read back from a checkpoint equals the original.
impl PartialEq for Ring {
    fn eq(&self, other: &Ring) -> bool {
        self.nb == other.nb && self.tri == other.tri
    }
}

impl Eq for Ring {}

impl Ring {
    /// Number of neighbours.
    #[inline]
    pub fn len(&self) -> usize {
        self.nb.len()
    }

    /// True if the ring has no neighbours (never the case in a valid mesh).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.nb.is_empty()
    }

    /// Slot of neighbour `j`, if present.
    #[inline]
    pub fn position(&self, j: u32) -> Option<usize> {
        self.nb.iter().position(|&x| x == j)
    }

    /// The slot of the smallest neighbour (where a canonical ring starts).
    #[inline]
    fn smallest_slot(&self) -> usize {
        let mut best = 0;
        for s in 1..self.nb.len() {
            if self.nb[s] < self.nb[best] {
                best = s;
            }
        }
        best
    }

    /// Rotates the ring (neighbours, triangles and corner indices together,
    /// which must all be valid) so that the smallest neighbour comes first.
    #[inline]
    pub(crate) fn rotate_canonical(&mut self) {
        let best = self.smallest_slot();
        if best != 0 {
            self.rotate_slots(best);
        }
    }

    /// A flip's edit of a ring that loses a neighbour: removes slot `s`
    /// (neighbour, triangle, corner) and gives the slot before it, whose
    /// triangle the flip rewrote, the corner `q`. A ring starts at its
    /// smallest neighbour, so only removing slot 0 moves the start.
    #[inline]
    pub(crate) fn remove_for_flip(&mut self, s: usize, q: u8) {
        let d = self.len();
        let prev = if s == 0 { d - 1 } else { s - 1 };
        self.nb.remove(s);
        self.tri.remove(s);
        self.corner.remove(s);
        self.corner[if prev < s { prev } else { prev - 1 }] = q;
        if s == 0 {
            self.rotate_canonical();
        }
    }

    /// A flip's edit of a ring that gains a neighbour: slot `s`'s triangle
    /// becomes `rewritten = (triangle, corner)` and `(neighbour, triangle,
    /// corner)` is inserted after it; the start moves only if the new
    /// neighbour is the smallest. False (with the ring partly edited) if
    /// the ring is full, which the caller rules out first.
    #[inline]
    pub(crate) fn insert_for_flip(&mut self, s: usize, rewritten: (u32, u8), (j, t, q): (u32, u32, u8)) -> bool {
        (self.tri[s], self.corner[s]) = rewritten;
        let inserted =
            self.nb.insert(s + 1, j).is_ok() & self.tri.insert(s + 1, t).is_ok() & self.corner.insert(s + 1, q).is_ok();
        if inserted && j < self.nb[0] {
            self.rotate_slots(s + 1);
        }
        inserted
    }

    /// Rotates neighbours, triangles and corner indices together so that
    /// slot `k` comes first. An element-wise copy: `slice::rotate_left`'s
    /// general algorithm took ~400 instructions per ring of six.
    #[inline]
    pub(crate) fn rotate_slots(&mut self, k: usize) {
        let d = self.nb.len();
        debug_assert!(k < d && self.tri.len() == d && self.corner.len() == d);
        let (nb, tri, corner) = (self.nb.clone(), self.tri.clone(), self.corner.clone());
        let from = (k..d).chain(0..k);
        for (s, f) in from.enumerate() {
            self.nb[s] = nb[f];
            self.tri[s] = tri[f];
            self.corner[s] = corner[f];
        }
    }

    /// Rotates the ring (keeping its cyclic order) so that the smallest
    /// neighbour comes first, then rebuilds the corner indices of vertex `v`
    /// from `corners` (the corner list of a triangle id).
    #[inline]
    pub(crate) fn normalize<C: Fn(u32) -> [u32; 3]>(&mut self, v: u32, corners: C) {
        let best = self.smallest_slot();
        if best != 0 {
            self.nb.rotate_left(best);
            self.tri.rotate_left(best);
        }
        self.corner.clear();
        for &t in self.tri.iter() {
            let _ = self.corner.push(corner_of(&corners(t), v) as u8);
        }
    }
}

/// Rotates a triangle's corners so that the smallest index comes first,
/// keeping the cyclic order.
#[inline]
pub fn canonical_triangle(t: [u32; 3]) -> [u32; 3] {
    if t[0] <= t[1] && t[0] <= t[2] {
        t
    } else if t[1] <= t[0] && t[1] <= t[2] {
        [t[1], t[2], t[0]]
    } else {
        [t[2], t[0], t[1]]
    }
}

/// Position of vertex `v` among the corners of `t`.
#[inline]
pub(crate) fn corner_of(t: &[u32; 3], v: u32) -> usize {
    if t[0] == v {
        0
    } else if t[1] == v {
        1
    } else {
        2
    }
}

/// A closed, oriented, triangulated surface of sphere topology with protein
/// labels and cached geometry.
///
/// Build one with [`crate::builder`] or [`Mesh::from_triangles`].
#[derive(Clone, Debug)]
pub struct Mesh {
    pub(crate) pos: Vec<Vec3>,
    pub(crate) rings: Vec<Ring>,
    pub(crate) tris: Vec<[u32; 3]>,
    pub(crate) bonds: Vec<[u32; 2]>,
    pub(crate) protein: Vec<bool>,
    pub(crate) c: Vec<f64>,
    pub(crate) tri_geom: Vec<TriGeom>,
    pub(crate) vgeom: Vec<VertexGeom>,
    /// Derived: the raw sums behind `vgeom` (its `h`, area and normal sum),
    /// which vertex moves update by the changed triangles only. Between two
    /// re-sums they may differ from a fresh sum by round-off
    /// ([`Mesh::refresh_vertex_sums`]).
    pub(crate) vsum: Vec<VertexAccumulator>,
    /// Derived: `tri_bonds[t][e]` is the bond of edge `(t[e], t[e+1])`.
    pub(crate) tri_bonds: Vec<[u32; 3]>,
    /// Derived: for bond `[u, v]`, the two vertices opposite it, `[m, p]`:
    /// `m` follows and `p` precedes `v` in the 1-ring of `u` (the new bond
    /// of a flip). A flip trial reads them with the bond itself, so the
    /// trials that fail on the new bond's length (most of them) never load
    /// a 1-ring.
    pub(crate) opp: Vec<[u32; 2]>,
    /// The id each vertex had before any renumbering ([`Mesh::renumbered`]).
    pub(crate) ids: Vec<u32>,
}

/// The plain data of a mesh (what a snapshot or checkpoint stores); caches
/// are rebuilt from it.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// 1-rings (order matters for bit-exact continuation).
    pub rings: Vec<Ring>,
    /// Triangles, CCW from outside, canonical rotation.
    pub triangles: Vec<[u32; 3]>,
    /// Bonds `[min, max]`; their order fixes which bond a random draw picks.
    pub bonds: Vec<[u32; 2]>,
    /// Protein flag per vertex.
    pub protein: Vec<bool>,
    /// Spontaneous curvature `c_i` per vertex (`c0` on proteins, else 0).
    pub spontaneous_curvature: Vec<f64>,
    /// The original id of each vertex once the mesh has been renumbered
    /// ([`Mesh::renumbered`]); empty means "its index" (never renumbered).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Vec::is_empty"))]
    pub vertex_ids: Vec<u32>,
}

impl Mesh {
    /// Builds a mesh from positions and triangles.
    ///
    /// The triangles must form a closed orientable 2-manifold of sphere
    /// topology (every edge shared by exactly two triangles with opposite
    /// directions, every vertex link a single cycle, `V − E + F = 2`) with
    /// vertex degrees in `[3, MAX_DEGREE]`. Their common orientation may be
    /// either way: if the enclosed volume comes out negative, all triangles
    /// are reversed so that normals point outward. All vertices start without
    /// protein.
    pub fn from_triangles(positions: &[Vec3], triangles: &[[u32; 3]]) -> Result<Mesh, MeshError> {
        let n = positions.len();
        if n < 4 {
            return Err(MeshError::TooFewVertices(n));
        }
        for (i, p) in positions.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                return Err(MeshError::NonFinitePosition(i));
            }
        }
        let mut tris: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            if tri.iter().any(|&v| v as usize >= n) {
                return Err(MeshError::IndexOutOfRange { triangle: t });
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(MeshError::RepeatedCorner { triangle: t });
            }
            tris.push(*tri);
        }
        // Orientation from the signed volume.
        let mut vol6 = 0.0;
        for t in &tris {
            let (a, b, c) = (
                &positions[t[0] as usize],
                &positions[t[1] as usize],
                &positions[t[2] as usize],
            );
            vol6 += a.dot(&b.cross(c));
        }
        if vol6 < 0.0 {
            for t in tris.iter_mut() {
                t.swap(1, 2);
            }
        }
        for t in tris.iter_mut() {
            *t = canonical_triangle(*t);
        }
        // Directed edge -> triangle, via sorting (construction only).
        let mut directed: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * tris.len());
        for (ti, t) in tris.iter().enumerate() {
            for k in 0..3 {
                directed.push((t[k], t[(k + 1) % 3], ti as u32));
            }
        }
        directed.sort_unstable();
        for w in directed.windows(2) {
            if w[0].0 == w[1].0 && w[0].1 == w[1].1 {
                return Err(MeshError::NonManifoldEdge(w[0].0, w[0].1));
            }
        }
        let find = |a: u32, b: u32| -> Option<u32> {
            directed
                .binary_search_by(|e| (e.0, e.1).cmp(&(a, b)))
                .ok()
                .map(|k| directed[k].2)
        };
        for &(a, b, _) in &directed {
            if find(b, a).is_none() {
                return Err(MeshError::OpenEdge(a, b));
            }
        }
        // Rings: for vertex v, the triangle (v, x, y) links x -> y.
        let mut start = alloc::vec![usize::MAX; n];
        for (k, e) in directed.iter().enumerate() {
            if start[e.0 as usize] == usize::MAX {
                start[e.0 as usize] = k;
            }
        }
        let mut rings: Vec<Ring> = Vec::with_capacity(n);
        for v in 0..n as u32 {
            let s0 = start[v as usize];
            if s0 == usize::MAX {
                return Err(MeshError::IsolatedVertex(v as usize));
            }
            let mut count = 0;
            while s0 + count < directed.len() && directed[s0 + count].0 == v {
                count += 1;
            }
            if count > MAX_DEGREE {
                return Err(MeshError::DegreeTooHigh {
                    vertex: v as usize,
                    degree: count,
                });
            }
            if count < MIN_DEGREE {
                return Err(MeshError::DegreeTooLow {
                    vertex: v as usize,
                    degree: count,
                });
            }
            let mut ring = Ring::default();
            let first = directed[s0].1;
            let mut x = first;
            loop {
                let t = find(v, x).ok_or(MeshError::OpenEdge(v, x))?;
                let tri = tris[t as usize];
                let q = corner_of(&tri, v);
                let y = tri[(q + 2) % 3];
                if ring.nb.push(x).is_err() || ring.tri.push(t).is_err() {
                    return Err(MeshError::NonManifoldVertex(v as usize));
                }
                x = y;
                if x == first {
                    break;
                }
            }
            if ring.len() != count {
                return Err(MeshError::NonManifoldVertex(v as usize));
            }
            ring.normalize(v, |t| tris[t as usize]);
            rings.push(ring);
        }
        let mut bonds: Vec<[u32; 2]> = directed.iter().filter(|e| e.0 < e.1).map(|e| [e.0, e.1]).collect();
        bonds.sort_unstable();
        let (v, e, f) = (n as i64, bonds.len() as i64, tris.len() as i64);
        if v - e + f != 2 {
            return Err(MeshError::NotSphere { euler: v - e + f });
        }
        let mut mesh = Mesh {
            pos: positions.to_vec(),
            rings,
            tris,
            bonds,
            protein: alloc::vec![false; n],
            c: alloc::vec![0.0; n],
            tri_geom: Vec::new(),
            vgeom: Vec::new(),
            vsum: Vec::new(),
            tri_bonds: Vec::new(),
            opp: Vec::new(),
            ids: (0..n as u32).collect(),
        };
        mesh.rebuild_bond_tables();
        mesh.refresh_geometry();
        Ok(mesh)
    }

    /// Rebuilds a mesh from its plain data, checking its topology.
    pub fn from_data(data: MeshData) -> Result<Mesh, MeshError> {
        let n = data.positions.len();
        if data.rings.len() != n || data.protein.len() != n || data.spontaneous_curvature.len() != n {
            return Err(MeshError::LengthMismatch);
        }
        let mut mesh = Mesh {
            pos: data.positions.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect(),
            rings: data.rings,
            tris: data.triangles,
            bonds: data.bonds,
            protein: data.protein,
            c: data.spontaneous_curvature,
            tri_geom: Vec::new(),
            vgeom: Vec::new(),
            vsum: Vec::new(),
            tri_bonds: Vec::new(),
            opp: Vec::new(),
            ids: if data.vertex_ids.is_empty() {
                (0..n as u32).collect()
            } else {
                data.vertex_ids
            },
        };
        if mesh.ids.len() != n {
            return Err(MeshError::LengthMismatch);
        }
        for (i, p) in mesh.pos.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                return Err(MeshError::NonFinitePosition(i));
            }
        }
        for (i, &c) in mesh.c.iter().enumerate() {
            if !c.is_finite() {
                return Err(MeshError::NonFiniteCurvature(i));
            }
        }
        let nt = mesh.tris.len();
        for (v, ring) in mesh.rings.iter_mut().enumerate() {
            if ring.tri.len() != ring.nb.len() || ring.tri.iter().any(|&t| t as usize >= nt) {
                return Err(MeshError::RingCorrupt(v));
            }
            let tris = &mesh.tris;
            ring.normalize(v as u32, |t| tris[t as usize]);
        }
        mesh.rebuild_bond_tables();
        mesh.check_topology()?;
        mesh.refresh_geometry();
        Ok(mesh)
    }

    /// The ring of the bond's first vertex and the slot of its second
    /// there; `None` for a bond the rings do not hold (bad input, which
    /// [`Mesh::check_topology`] reports).
    #[inline]
    fn bond_slot(&self, b: usize) -> Option<(&Ring, usize)> {
        let [u, v] = self.bonds[b];
        let r = self.rings.get(u as usize)?;
        Some((r, r.position(v)?))
    }

    /// The two vertices opposite bond `b` (see [`Mesh::opp`]), from the
    /// 1-rings (`u32::MAX` for a bond the rings do not hold).
    #[inline]
    pub(crate) fn opposite_from_rings(&self, b: usize) -> [u32; 2] {
        let Some((r, a)) = self.bond_slot(b) else {
            return [u32::MAX; 2];
        };
        let d = r.len();
        [
            r.nb[if a + 1 == d { 0 } else { a + 1 }],
            r.nb[if a == 0 { d - 1 } else { a - 1 }],
        ]
    }

    /// Rebuilds the derived bond tables ([`Mesh::tri_bonds`],
    /// [`Mesh::opp`]) from the rings, triangles and bonds. Entries of
    /// inconsistent input are left at `u32::MAX`, which
    /// [`Mesh::check_topology`] reports.
    fn rebuild_bond_tables(&mut self) {
        self.tri_bonds = alloc::vec![[u32::MAX; 3]; self.tris.len()];
        self.opp = (0..self.bonds.len()).map(|b| self.opposite_from_rings(b)).collect();
        for (b, &[u, v]) in self.bonds.iter().enumerate() {
            let Some((r, a)) = self.bond_slot(b) else { continue };
            let d = r.len();
            // triangle (u, v, m) holds the directed edge u -> v, triangle
            // (u, p, v) the directed edge v -> u
            for (t, from) in [(r.tri[a], u), (r.tri[if a == 0 { d - 1 } else { a - 1 }], v)] {
                if let Some(c) = self.tris.get(t as usize) {
                    let e = corner_of(c, from);
                    self.tri_bonds[t as usize][e] = b as u32;
                }
            }
        }
    }

    /// The plain data of this mesh (for snapshots and checkpoints).
    pub fn to_data(&self) -> MeshData {
        MeshData {
            positions: self.pos.iter().map(|p| [p.x, p.y, p.z]).collect(),
            rings: self.rings.clone(),
            triangles: self.tris.clone(),
            bonds: self.bonds.clone(),
            protein: self.protein.clone(),
            spontaneous_curvature: self.c.clone(),
            vertex_ids: if self.is_renumbered() {
                self.ids.clone()
            } else {
                Vec::new()
            },
        }
    }

    /// Every vertex's raw sums `[h_x, h_y, h_z, A, n_x, n_y, n_z]` (see
    /// [`crate::EngineState::vertex_sums`]).
    pub fn vertex_sums(&self) -> Vec<[f64; 7]> {
        self.vsum.iter().map(|s| s.to_array()).collect()
    }

    /// Installs saved raw sums (one per vertex, finite) and the vertex
    /// geometry they give.
    pub(crate) fn set_vertex_sums(&mut self, sums: &[[f64; 7]]) -> Result<(), MeshError> {
        if sums.len() != self.n_vertices() {
            return Err(MeshError::LengthMismatch);
        }
        if let Some(v) = sums.iter().position(|s| s.iter().any(|x| !x.is_finite())) {
            return Err(MeshError::NonFiniteVertexSums(v));
        }
        for ((sum, g), a) in self.vsum.iter_mut().zip(self.vgeom.iter_mut()).zip(sums) {
            *sum = VertexAccumulator::from_array(a);
            *g = sum.finish();
        }
        Ok(())
    }

    /// True if some vertex's index differs from its original id
    /// ([`Mesh::vertex_ids`]).
    pub fn is_renumbered(&self) -> bool {
        self.ids.iter().enumerate().any(|(i, &id)| id as usize != i)
    }

    /// The original id of every vertex: its index in the mesh as built or
    /// loaded, kept through [`Mesh::renumbered`] (and through checkpoints),
    /// so that outputs can name a vertex the same way for a whole run.
    pub fn vertex_ids(&self) -> &[u32] {
        &self.ids
    }

    /// The same surface with vertex `v` renamed `new_of_old[v]` (a
    /// permutation), its triangles numbered in the order of their new
    /// corners and its bonds sorted: every array is then laid out in the
    /// order of the new numbering. Caches are rebuilt from scratch;
    /// [`Mesh::vertex_ids`] follow the vertices. With
    /// [`crate::order::hilbert_order`] this is the spatially coherent
    /// layout that keeps a sweep's memory accesses local on large meshes.
    ///
    /// Panics if `new_of_old` is not a permutation of `0..N`.
    pub fn renumbered(&self, new_of_old: &[u32]) -> Mesh {
        let n = self.n_vertices();
        assert_eq!(new_of_old.len(), n, "renumbered: one new index per vertex");
        let mut old_of_new = alloc::vec![u32::MAX; n];
        for (old, &new) in new_of_old.iter().enumerate() {
            assert!(
                (new as usize) < n && old_of_new[new as usize] == u32::MAX,
                "renumbered: not a permutation"
            );
            old_of_new[new as usize] = old as u32;
        }
        let map = |v: u32| new_of_old[v as usize];
        // Triangles in the order of their (new, canonical) corners.
        let mut tris: Vec<([u32; 3], u32)> = self
            .tris
            .iter()
            .enumerate()
            .map(|(t, c)| (canonical_triangle([map(c[0]), map(c[1]), map(c[2])]), t as u32))
            .collect();
        tris.sort_unstable();
        let mut tri_new_of_old = alloc::vec![0u32; tris.len()];
        for (new, &(_, old)) in tris.iter().enumerate() {
            tri_new_of_old[old as usize] = new as u32;
        }
        let mut bonds: Vec<[u32; 2]> = self
            .bonds
            .iter()
            .map(|b| {
                let (u, v) = (map(b[0]), map(b[1]));
                [u.min(v), u.max(v)]
            })
            .collect();
        bonds.sort_unstable();
        let rings = old_of_new
            .iter()
            .map(|&old| {
                let r = &self.rings[old as usize];
                let mut ring = Ring::default();
                for (&j, &t) in r.nb.iter().zip(r.tri.iter()) {
                    let _ = ring.nb.push(map(j));
                    let _ = ring.tri.push(tri_new_of_old[t as usize]);
                }
                ring
            })
            .collect();
        let data = MeshData {
            positions: old_of_new
                .iter()
                .map(|&o| {
                    let p = self.pos[o as usize];
                    [p.x, p.y, p.z]
                })
                .collect(),
            rings,
            triangles: tris.into_iter().map(|(c, _)| c).collect(),
            bonds,
            protein: old_of_new.iter().map(|&o| self.protein[o as usize]).collect(),
            spontaneous_curvature: old_of_new.iter().map(|&o| self.c[o as usize]).collect(),
            vertex_ids: old_of_new.iter().map(|&o| self.ids[o as usize]).collect(),
        };
        // A permutation of a valid mesh is valid: rings are re-rotated and
        // every table rebuilt by the loader.
        Mesh::from_data(data).expect("a renumbered valid mesh is valid")
    }

    /// Cache hint: start loading vertex `i`'s 1-ring (its neighbour,
    /// triangle and corner lists), so that a later
    /// [`Mesh::prefetch_patch`] of `i` finds them in the cache. Loads no
    /// ring; out-of-range `i` is ignored.
    #[inline]
    pub(crate) fn prefetch_ring(&self, i: usize) {
        if let Some(r) = self.rings.get(i) {
            prefetch(&r.nb);
            prefetch(&r.tri);
            prefetch(&r.corner);
        }
    }

    /// Cache hint: start loading what a vertex trial of `i` reads beyond
    /// its ring: its neighbours' positions, sums and geometry, their
    /// records in `per_vertex` (the cell list's, for the self-avoidance
    /// query), and its triangles' geometry (two lines each). Reads `i`'s
    /// ring, so it pays off when [`Mesh::prefetch_ring`] ran a trial
    /// earlier.
    #[inline]
    pub(crate) fn prefetch_patch<R>(&self, i: usize, per_vertex: &[R]) {
        let Some(r) = self.rings.get(i) else {
            return;
        };
        // Cut to one length, so that one comparison checks an index for
        // all four arrays.
        let n = self.pos.len();
        let (Some(vsum), Some(vgeom), Some(other)) = (self.vsum.get(..n), self.vgeom.get(..n), per_vertex.get(..n))
        else {
            return;
        };
        let pos = &self.pos[..];
        let tri_geom = &self.tri_geom[..];
        for (&j, &t) in r.nb.iter().zip(r.tri.iter()) {
            let (j, t) = (j as usize, t as usize);
            if j < n && t < tri_geom.len() {
                prefetch(&pos[j]);
                prefetch(&vsum[j]);
                prefetch(&vgeom[j]);
                prefetch(&other[j]);
                // Two aligned lines: the corner shares begin the second.
                let g = &tri_geom[t];
                prefetch(g);
                prefetch(&g.corner[2]);
            }
        }
    }

    /// Number of vertices `N`.
    #[inline]
    pub fn n_vertices(&self) -> usize {
        self.pos.len()
    }

    /// Number of bonds `N_b = 3(N − 2)`.
    #[inline]
    pub fn n_bonds(&self) -> usize {
        self.bonds.len()
    }

    /// Number of triangles `N_t = 2(N − 2)`.
    #[inline]
    pub fn n_triangles(&self) -> usize {
        self.tris.len()
    }

    /// Position of vertex `i`.
    #[inline]
    pub fn position(&self, i: usize) -> Vec3 {
        self.pos[i]
    }

    /// All positions, indexed by vertex (borrowed, no copy).
    #[inline]
    pub fn positions(&self) -> &[Vec3] {
        &self.pos
    }

    /// The 1-ring of vertex `i` (CCW neighbours and triangle ids).
    #[inline]
    pub fn ring(&self, i: usize) -> &Ring {
        &self.rings[i]
    }

    /// Neighbours of vertex `i` in CCW order seen from outside.
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.rings[i].nb
    }

    /// Degree (number of neighbours) of vertex `i`.
    #[inline]
    pub fn degree(&self, i: usize) -> usize {
        self.rings[i].len()
    }

    /// Corners of triangle `t`, CCW seen from outside, smallest index first.
    #[inline]
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        self.tris[t]
    }

    /// All triangles.
    #[inline]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.tris
    }

    /// Bond `b` as `[min, max]`.
    #[inline]
    pub fn bond(&self, b: usize) -> [u32; 2] {
        self.bonds[b]
    }

    /// All bonds.
    #[inline]
    pub fn bonds(&self) -> &[[u32; 2]] {
        &self.bonds
    }

    /// True if vertex `i` carries a protein.
    #[inline]
    pub fn is_protein(&self, i: usize) -> bool {
        self.protein[i]
    }

    /// Protein flags, indexed by vertex.
    #[inline]
    pub fn protein_flags(&self) -> &[bool] {
        &self.protein
    }

    /// Spontaneous curvature `c_i` of vertex `i` (`c0` on proteins, else 0).
    #[inline]
    pub fn spontaneous_curvature(&self, i: usize) -> f64 {
        self.c[i]
    }

    /// Number of protein vertices `N_c`.
    pub fn n_proteins(&self) -> usize {
        self.protein.iter().filter(|&&p| p).count()
    }

    /// Cached geometry of vertex `i` (always equal to a from-scratch
    /// recomputation from the current positions and topology).
    #[inline]
    pub fn vertex_geometry(&self, i: usize) -> &VertexGeom {
        &self.vgeom[i]
    }

    /// Cached geometry of triangle `t`.
    #[inline]
    pub fn triangle_geometry(&self, t: usize) -> &TriGeom {
        &self.tri_geom[t]
    }

    /// Cotangents of the interior angles of triangle `t`, at its corners in
    /// stored order (computed from the positions: the cache keeps only
    /// what the sums need, [`TriGeom`]).
    pub fn triangle_cotangents(&self, t: usize) -> [f64; 3] {
        let [a, b, c] = self.tris[t].map(|v| self.pos[v as usize]);
        TriGeom::cotangents(&a, &b, &c)
    }

    /// True if `i` and `j` are bonded.
    #[inline]
    pub fn are_bonded(&self, i: usize, j: usize) -> bool {
        self.rings[i].position(j as u32).is_some()
    }

    /// Marks vertex `i` as a protein vertex with spontaneous curvature `c`,
    /// or (with `None`) as bare membrane with `c = 0`.
    pub fn set_protein(&mut self, i: usize, c: Option<f64>) {
        match c {
            Some(c) => {
                self.protein[i] = true;
                self.c[i] = c;
            }
            None => {
                self.protein[i] = false;
                self.c[i] = 0.0;
            }
        }
    }

    /// Removes every protein.
    pub fn clear_proteins(&mut self) {
        for i in 0..self.n_vertices() {
            self.set_protein(i, None);
        }
    }

    /// Places `count` proteins with spontaneous curvature `c0` on distinct
    /// vertices chosen uniformly at random among the bare ones (draw an index
    /// uniformly in `[0, N)`, redraw if it already carries a protein —
    /// MODEL.md §2.2).
    pub fn place_random_proteins<R: rand_core::Rng + ?Sized>(
        &mut self,
        count: usize,
        c0: f64,
        rng: &mut R,
    ) -> Result<(), MeshError> {
        if !c0.is_finite() {
            return Err(MeshError::NonFiniteC0);
        }
        let free = self.n_vertices() - self.n_proteins();
        if count > free {
            return Err(MeshError::TooManyProteins { requested: count, free });
        }
        let mut placed = 0;
        while placed < count {
            let i = crate::math::uniform_index(rng, self.n_vertices());
            if !self.protein[i] {
                self.set_protein(i, Some(c0));
                placed += 1;
            }
        }
        Ok(())
    }

    /// Replaces every position (e.g. from a host simulator) and refreshes all
    /// caches. The caller is responsible for the positions satisfying the
    /// engine's constraints; [`crate::Engine::set_positions`] checks them.
    pub fn set_positions_unchecked(&mut self, positions: &[Vec3]) {
        assert_eq!(positions.len(), self.pos.len(), "position count mismatch");
        self.pos.copy_from_slice(positions);
        self.refresh_geometry();
    }

    /// Translates every vertex by `d` and refreshes all caches (recomputed,
    /// because translation changes the rounding of edge vectors).
    pub fn translate(&mut self, d: &Vec3) {
        for p in self.pos.iter_mut() {
            *p += d;
        }
        self.refresh_geometry();
    }

    /// Rotates every vertex by `angle` (radians, counter-clockwise seen from
    /// +z) about the vertical axis through `(cx, cy)`, and refreshes caches.
    pub fn rotate_about_z(&mut self, angle: f64, cx: f64, cy: f64) {
        let (s, c) = libm::sincos(angle);
        for p in self.pos.iter_mut() {
            let x = p.x - cx;
            let y = p.y - cy;
            p.x = cx + c * x - s * y;
            p.y = cy + s * x + c * y;
        }
        self.refresh_geometry();
    }

    /// Recomputes every cached triangle and vertex quantity from scratch.
    pub fn refresh_geometry(&mut self) {
        self.tri_geom = self
            .tris
            .iter()
            .map(|t| {
                TriGeom::new(
                    &self.pos[t[0] as usize],
                    &self.pos[t[1] as usize],
                    &self.pos[t[2] as usize],
                )
            })
            .collect();
        self.vsum = alloc::vec![VertexAccumulator::new(); self.n_vertices()];
        self.vgeom = alloc::vec![VertexGeom::ZERO; self.n_vertices()];
        self.refresh_vertex_sums();
    }

    /// Re-sums every vertex over its ring from the cached triangle geometry,
    /// in ring order: afterwards the vertex caches are bit for bit what a
    /// from-scratch recomputation gives. The engine calls this through
    /// [`crate::Engine::refresh_caches`] every [`crate::REFRESH_SWEEPS`]
    /// sweeps (vertex moves update neighbours incrementally in between). No
    /// allocation.
    pub fn refresh_vertex_sums(&mut self) {
        for ((ring, sum), g) in self.rings.iter().zip(self.vsum.iter_mut()).zip(self.vgeom.iter_mut()) {
            let acc = vertex_sum_with(ring, |_, t| &self.tri_geom[t as usize]);
            *sum = acc;
            *g = acc.finish();
        }
    }

    /// Geometry of vertex `v` recomputed from positions only (no cache), for
    /// consistency checks.
    pub fn vertex_geometry_from_scratch(&self, v: usize) -> VertexGeom {
        let ring = &self.rings[v];
        let mut fresh: heapless::Vec<TriGeom, MAX_DEGREE> = heapless::Vec::new();
        for &t in ring.tri.iter() {
            let c = self.tris[t as usize];
            let _ = fresh.push(TriGeom::new(
                &self.pos[c[0] as usize],
                &self.pos[c[1] as usize],
                &self.pos[c[2] as usize],
            ));
        }
        vertex_geometry_with(ring, |s, _| &fresh[s])
    }

    /// Total surface area `Σ_t A_t`.
    pub fn total_area(&self) -> f64 {
        self.tri_geom.iter().map(|g| g.area).sum()
    }

    /// Enclosed volume `⅙ Σ_t r_a · (r_b × r_c)` (positive for outward
    /// orientation).
    pub fn volume(&self) -> f64 {
        let mut v6 = 0.0;
        for t in &self.tris {
            let (a, b, c) = (
                &self.pos[t[0] as usize],
                &self.pos[t[1] as usize],
                &self.pos[t[2] as usize],
            );
            v6 += a.dot(&b.cross(c));
        }
        v6 / 6.0
    }

    /// Unweighted centre of mass `(1/N) Σ_i r_i`.
    pub fn center_of_mass(&self) -> Vec3 {
        let mut s = Vec3::zeros();
        for p in &self.pos {
            s += p;
        }
        s / self.n_vertices() as f64
    }

    /// Lowest vertex height `min_i z_i`.
    pub fn min_z(&self) -> f64 {
        self.pos.iter().map(|p| p.z).fold(f64::INFINITY, f64::min)
    }

    /// Checks the combinatorial invariants: ring/triangle/bond consistency,
    /// orientation, degrees, canonical forms and `V − E + F = 2`.
    pub fn check_topology(&self) -> Result<(), MeshError> {
        let n = self.n_vertices();
        let nt = self.tris.len();
        if self.rings.len() != n {
            return Err(MeshError::LengthMismatch);
        }
        let mut tri_seen = alloc::vec![0u8; nt];
        let mut directed = 0usize;
        for v in 0..n {
            let ring = &self.rings[v];
            let d = ring.len();
            if ring.tri.len() != d || ring.corner.len() != d {
                return Err(MeshError::RingCorrupt(v));
            }
            if ring.nb.iter().any(|&x| x < ring.nb[0]) {
                return Err(MeshError::RingCorrupt(v));
            }
            if d < MIN_DEGREE {
                return Err(MeshError::DegreeTooLow { vertex: v, degree: d });
            }
            for s in 0..d {
                let x = ring.nb[s];
                let y = ring.nb[(s + 1) % d];
                if x as usize >= n || x as usize == v {
                    return Err(MeshError::RingCorrupt(v));
                }
                // no repeated neighbours
                if ring.nb[..s].contains(&x) {
                    return Err(MeshError::RingCorrupt(v));
                }
                let t = ring.tri[s] as usize;
                if t >= nt || self.tris[t] != canonical_triangle([v as u32, x, y]) {
                    return Err(MeshError::TriangleMismatch { vertex: v, slot: s });
                }
                if self.tris[t][ring.corner[s] as usize] != v as u32 {
                    return Err(MeshError::TriangleMismatch { vertex: v, slot: s });
                }
                tri_seen[t] += 1;
                // orientation: in ring(x), y is followed by v  (triangle (x, y, v))
                let rx = &self.rings[x as usize];
                match rx.position(y) {
                    Some(k) if rx.nb[(k + 1) % rx.len()] == v as u32 => {}
                    _ => return Err(MeshError::OrientationMismatch { vertex: v, slot: s }),
                }
                directed += 1;
            }
        }
        if tri_seen.iter().any(|&c| c != 3) {
            return Err(MeshError::TriangleCount);
        }
        if directed != 2 * self.bonds.len() {
            return Err(MeshError::BondListMismatch);
        }
        let mut sorted = self.bonds.clone();
        sorted.sort_unstable();
        for w in sorted.windows(2) {
            if w[0] == w[1] {
                return Err(MeshError::BondListMismatch);
            }
        }
        for b in &self.bonds {
            if b[0] >= b[1] || b[1] as usize >= n || !self.are_bonded(b[0] as usize, b[1] as usize) {
                return Err(MeshError::BondListMismatch);
            }
        }
        if self.tri_bonds.len() != nt || self.opp.len() != self.bonds.len() {
            return Err(MeshError::BondListMismatch);
        }
        for (t, c) in self.tris.iter().enumerate() {
            for e in 0..3 {
                let id = self.tri_bonds[t][e] as usize;
                let (x, y) = (c[e], c[(e + 1) % 3]);
                if id >= self.bonds.len() || self.bonds[id] != [x.min(y), x.max(y)] {
                    return Err(MeshError::BondListMismatch);
                }
            }
        }
        for b in 0..self.bonds.len() {
            if self.opp[b] != self.opposite_from_rings(b) {
                return Err(MeshError::BondListMismatch);
            }
        }
        let euler = n as i64 - self.bonds.len() as i64 + nt as i64;
        if euler != 2 {
            return Err(MeshError::NotSphere { euler });
        }
        Ok(())
    }

    /// Largest deviation between the cached geometry and a from-scratch
    /// recomputation, over all triangles and vertices (0 when caches are
    /// exact, which the engine maintains bit for bit).
    pub fn cache_deviation(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for (t, c) in self.tris.iter().enumerate() {
            let g = TriGeom::new(
                &self.pos[c[0] as usize],
                &self.pos[c[1] as usize],
                &self.pos[c[2] as usize],
            );
            let h = &self.tri_geom[t];
            worst = worst.max(norm2(&(g.normal - h.normal)));
            worst = worst.max((g.area - h.area).abs());
            for (x, y) in g.corner.iter().flatten().zip(h.corner.iter().flatten()) {
                worst = worst.max((x - y).abs());
            }
        }
        for v in 0..self.n_vertices() {
            worst = worst.max(self.vertex_deviation(v));
        }
        worst
    }

    /// Largest deviation of vertex `v`'s cached geometry and raw sums from a
    /// from-scratch recomputation (0 at a sweep boundary; round-off in
    /// between, see [`Mesh::refresh_vertex_sums`]).
    pub fn vertex_deviation(&self, v: usize) -> f64 {
        let g = self.vertex_geometry_from_scratch(v);
        let h = &self.vgeom[v];
        let fresh = vertex_sum_with(&self.rings[v], |_, t| &self.tri_geom[t as usize]);
        let sum = &self.vsum[v];
        let mut worst = (g.area - h.area).abs();
        worst = worst.max((g.curvature - h.curvature).abs());
        worst = worst.max(norm2(&(g.normal - h.normal)));
        worst = worst.max(fresh.max_abs_difference(sum));
        worst
    }

    /// True if both meshes describe the same state: equal positions, labels
    /// and cyclic rings, the same sets of triangles and bonds, and bitwise
    /// equal vertex geometry. Ring rotation and triangle/bond ids may differ.
    pub fn same_state(&self, other: &Mesh) -> bool {
        if self.n_vertices() != other.n_vertices()
            || self.pos != other.pos
            || self.protein != other.protein
            || self.ids != other.ids
            || self.c.iter().zip(&other.c).any(|(a, b)| a.to_bits() != b.to_bits())
        {
            return false;
        }
        for v in 0..self.n_vertices() {
            let (a, b) = (&self.rings[v].nb, &other.rings[v].nb);
            if a.len() != b.len() {
                return false;
            }
            let d = a.len();
            let Some(off) = b.iter().position(|&x| x == a[0]) else {
                return false;
            };
            if (0..d).any(|s| a[s] != b[(s + off) % d]) {
                return false;
            }
            let (g, h) = (&self.vgeom[v], &other.vgeom[v]);
            if g.area.to_bits() != h.area.to_bits()
                || g.curvature.to_bits() != h.curvature.to_bits()
                || g.normal != h.normal
            {
                return false;
            }
        }
        let mut t1 = self.tris.clone();
        let mut t2 = other.tris.clone();
        t1.sort_unstable();
        t2.sort_unstable();
        let mut b1 = self.bonds.clone();
        let mut b2 = other.bonds.clone();
        b1.sort_unstable();
        b2.sort_unstable();
        t1 == t2 && b1 == b2
    }

    /// Minimal distance between bonded vertices and maximal bond length.
    pub fn bond_length_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi: f64 = 0.0;
        for b in &self.bonds {
            let d = libm::sqrt(dist2(&self.pos[b[0] as usize], &self.pos[b[1] as usize]));
            lo = lo.min(d);
            hi = hi.max(d);
        }
        (lo, hi)
    }
}

/// Sums the geometry of a vertex over the triangles of its (normalised)
/// `ring`, with a caller-supplied lookup of triangle geometry by slot and id
/// (so trial states can override a few entries without copying). Rings are
/// rotated canonically, so the sum always runs in the same order.
#[inline(always)]
pub(crate) fn vertex_geometry_with<'a, G>(ring: &Ring, geom: G) -> VertexGeom
where
    G: Fn(usize, u32) -> &'a TriGeom,
{
    vertex_sum_with(ring, geom).finish()
}

/// The raw sums of [`vertex_geometry_with`], before they are turned into a
/// [`VertexGeom`].
#[inline(always)]
pub(crate) fn vertex_sum_with<'a, G>(ring: &Ring, geom: G) -> VertexAccumulator
where
    G: Fn(usize, u32) -> &'a TriGeom,
{
    let mut acc = VertexAccumulator::new();
    for (s, (&t, &q)) in ring.tri.iter().zip(ring.corner.iter()).enumerate() {
        acc.add(geom(s, t), q as usize);
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{builder, Engine, EngineConfig};
    use rand_core::SeedableRng;

    #[test]
    fn bond_tables_follow_accepted_flips() {
        // No terms: every valid flip is accepted, so the tables see
        // thousands of updates.
        let mut e = Engine::new(builder::dipyramid(8).unwrap(), (), EngineConfig::default()).unwrap();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        e.run(60, &mut rng);
        assert!(e.stats().flip.accepted > 1000, "{:?}", e.stats().flip);
        let m = e.mesh();
        m.check_topology().unwrap();
        let fresh = Mesh::from_data(m.to_data()).unwrap();
        assert_eq!(fresh.opp, m.opp);
        assert_eq!(fresh.tri_bonds, m.tri_bonds);
    }

    #[test]
    fn bad_bond_lists_are_refused_on_load() {
        let m = builder::dipyramid(4).unwrap();
        let n = m.n_vertices() as u32;
        // a vertex out of range, a repeated vertex, a pair the rings do not hold
        let far = (1..n).find(|&v| !m.are_bonded(0, v as usize)).unwrap();
        for bad in [[0, n + 5], [n + 5, n + 6], [3, 3], [0, far]] {
            let mut d = m.to_data();
            d.bonds[0] = bad;
            assert_eq!(Mesh::from_data(d).err(), Some(MeshError::BondListMismatch), "{bad:?}");
        }
    }

    #[test]
    fn stale_bond_tables_are_reported() {
        let m0 = builder::dipyramid(4).unwrap();
        m0.check_topology().unwrap();
        let mut m = m0.clone();
        m.opp[3].swap(0, 1);
        assert_eq!(m.check_topology(), Err(MeshError::BondListMismatch));
        let mut m = m0.clone();
        m.tri_bonds[0][1] = m.tri_bonds[0][2];
        assert_eq!(m.check_topology(), Err(MeshError::BondListMismatch));
    }
}
