//! Invariant checks: the full check and the per-move local assertions.

use super::*;

impl<T: EnergyTerm> Engine<T> {
    /// Checks every invariant: topology, bond window, minimal distance,
    /// wall, cell-list filing, cached geometry (which must equal a
    /// from-scratch recomputation within 1e-12; the engine keeps it exact)
    /// and the terms' incremental state ([`EnergyTerm::state_deviation`]
    /// within 1e-9). O(N).
    pub fn check_invariants(&self) -> Result<(), InvariantError> {
        self.mesh.check_topology()?;
        let c = &self.config.constraints;
        let pos = self.mesh.positions();
        for b in self.mesh.bonds() {
            let d = libm::sqrt(dist2(&pos[b[0] as usize], &pos[b[1] as usize]));
            if !(d >= c.min_bond && d <= c.max_bond) {
                return Err(InvariantError::BondLength { bond: *b, length: d });
            }
        }
        for (i, p) in pos.iter().enumerate() {
            if !self.cells.is_filed_at(i, p) {
                return Err(InvariantError::CellList(i));
            }
            if let Some(w) = c.wall {
                if !(p.z >= w) {
                    return Err(InvariantError::BelowWall { vertex: i, z: p.z });
                }
            }
            let mut bad = None;
            self.cells
                .for_each_within(p, c.min_distance * c.min_distance, i as u32, |j| bad = Some(j));
            if let Some(j) = bad {
                return Err(InvariantError::Overlap {
                    a: i,
                    b: j,
                    distance: libm::sqrt(dist2(p, &pos[j])),
                });
            }
        }
        let dev = self.mesh.cache_deviation();
        if !(dev <= 1e-12) {
            return Err(InvariantError::StaleCache { deviation: dev });
        }
        let dev = self.terms.state_deviation(&self.mesh);
        if !(dev <= 1e-9) {
            return Err(InvariantError::StaleTermState { deviation: dev });
        }
        Ok(())
    }

    pub(super) fn assert_local_vertex(&self, i: usize) {
        let m = &self.mesh;
        for &t in m.rings[i].tri.iter() {
            let c = m.tris[t as usize];
            let g = TriGeom::new(&m.pos[c[0] as usize], &m.pos[c[1] as usize], &m.pos[c[2] as usize]);
            assert!(
                g == m.tri_geom[t as usize],
                "stale triangle cache at {t} after moving {i}"
            );
        }
        assert!(
            m.vertex_geometry_from_scratch(i) == m.vgeom[i],
            "stale vertex cache at {i} after moving it"
        );
        // The neighbours were updated incrementally: exact up to round-off.
        for &j in m.rings[i].nb.iter() {
            let dev = m.vertex_deviation(j as usize);
            assert!(
                dev <= 1e-12,
                "stale vertex cache at {j} after moving {i} (deviation {dev:e})"
            );
        }
        let c = &self.config.constraints;
        for &j in m.rings[i].nb.iter() {
            let d2 = dist2(&m.pos[i], &m.pos[j as usize]);
            assert!(d2 >= c.min_bond * c.min_bond && d2 <= c.max_bond * c.max_bond);
        }
    }

    pub(super) fn assert_local_flip(&self, quad: [u32; 4]) {
        let m = &self.mesh;
        for &v in &quad {
            let v = v as usize;
            let ring = &m.rings[v];
            let d = ring.len();
            assert!((MIN_DEGREE..=MAX_DEGREE).contains(&d));
            for s in 0..d {
                let (x, y) = (ring.nb[s], ring.nb[(s + 1) % d]);
                assert_eq!(
                    m.tris[ring.tri[s] as usize],
                    canonical_triangle([v as u32, x, y]),
                    "ring/triangle mismatch at {v} after a flip"
                );
                let rx = &m.rings[x as usize];
                let k = rx.position(y).expect("orientation broken after a flip");
                assert_eq!(rx.nb[(k + 1) % rx.len()], v as u32, "orientation broken after a flip");
                let t = ring.tri[s] as usize;
                for e in 0..3 {
                    let (c, id) = (m.tris[t], m.tri_bonds[t][e] as usize);
                    let (u, w) = (c[e], c[(e + 1) % 3]);
                    assert_eq!(m.bonds[id], [u.min(w), u.max(w)], "stale edge id after a flip");
                    assert_eq!(
                        m.opp[id],
                        m.opposite_from_rings(id),
                        "stale opposite vertices after a flip"
                    );
                }
            }
            // Updated incrementally (flip_patch): exact up to round-off.
            let dev = m.vertex_deviation(v);
            assert!(
                dev <= 1e-12,
                "stale vertex cache at {v} after a flip (deviation {dev:e})"
            );
        }
    }
}
