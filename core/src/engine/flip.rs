//! Bond flips: the trial quadrilateral, pricing and the update of
//! topology and caches.

use super::*;

/// The trial state of a flip, computed before the decision: the
/// quadrilateral, its two new triangles and where the four rings change.
/// The rings themselves are rewritten only when a flip is accepted
/// ([`Engine::commit_flip`]); pricing needs none of them.
#[derive(Clone)]
pub(super) struct FlipTrial {
    pub(super) i: u32,
    pub(super) k: u32,
    pub(super) m: u32,
    pub(super) p: u32,
    pub(super) t1: u32,
    pub(super) t2: u32,
    tri_a: [u32; 3],
    tri_b: [u32; 3],
    geom_a: TriGeom,
    geom_b: TriGeom,
    /// The ring slots that change: `k` in the ring of `i`, `i` in that of
    /// `k`, `i` in that of `m`, `k` in that of `p`.
    slots: [u8; 4],
    /// The corner of `i` in the old triangles `t1 = (i, k, m)` and
    /// `t2 = (i, p, k)` (cyclic order).
    q1: u8,
    q2: u8,
}

impl FlipTrial {
    pub(super) fn new() -> Self {
        FlipTrial {
            i: 0,
            k: 0,
            m: 0,
            p: 0,
            t1: 0,
            t2: 0,
            tri_a: [0; 3],
            tri_b: [0; 3],
            geom_a: TriGeom::ZERO,
            geom_b: TriGeom::ZERO,
            slots: [0; 4],
            q1: 0,
            q2: 0,
        }
    }
}

/// The slot before `s` in a ring of `d` slots.
#[inline(always)]
fn before(s: usize, d: usize) -> usize {
    if s == 0 {
        d - 1
    } else {
        s - 1
    }
}

/// Corner `q + k` (mod 3) of a triangle.
#[inline(always)]
fn corner_after(q: u8, k: u8) -> usize {
    ((q + k) % 3) as usize
}

impl<T: EnergyTerm> Engine<T> {
    /// Whether the bond that flipping `b` would create has a length inside
    /// the bond window. Read from the opposite-vertex table alone: neither
    /// the bond's ends nor a 1-ring is loaded for it.
    #[inline(always)]
    fn flip_bond_in_window(mesh: &Mesh, c: &Constraints, b: usize) -> bool {
        let [m, p] = mesh.opp[b];
        let d2 = dist2(&mesh.pos[m as usize], &mesh.pos[p as usize]);
        d2 <= c.max_bond * c.max_bond && d2 >= c.min_bond * c.min_bond
    }

    /// Topological validity and trial state of flipping bond `b` (into
    /// `ft`): `Err(true)` when the flip fails only on the degree cap,
    /// `Err(false)` for any other reason.
    ///
    /// Always inlined, like [`Self::commit_flip`]: with the checkerboard's
    /// flip trial as a second caller, the compiler stopped inlining them
    /// into the serial sweep's flip trial (+2.2 % instructions per sweep of
    /// the runner's demo scene; +0.5 % left with both forced inline).
    #[inline(always)]
    fn flip_build(mesh: &Mesh, c: &Constraints, b: usize, ft: &mut FlipTrial) -> Result<(), bool> {
        // Most flips fail on the new bond's length: test it first.
        if !Self::flip_bond_in_window(mesh, c, b) {
            return Err(false);
        }
        let [m, p] = mesh.opp[b];
        let [i, k] = mesh.bonds[b];
        let ri = &mesh.rings[i as usize];
        let di = ri.len();
        let a = ri.position(k).ok_or(false)?;
        let ap = before(a, di);
        debug_assert!(ri.nb[if a + 1 == di { 0 } else { a + 1 }] == m && ri.nb[ap] == p);
        let (t1, t2) = (ri.tri[a], ri.tri[ap]);
        let (rk, rm, rp) = (
            &mesh.rings[k as usize],
            &mesh.rings[m as usize],
            &mesh.rings[p as usize],
        );
        if m == p || rm.position(p).is_some() {
            return Err(false);
        }
        if di <= MIN_DEGREE || rk.len() <= MIN_DEGREE {
            return Err(false);
        }
        if rm.len() >= MAX_DEGREE || rp.len() >= MAX_DEGREE {
            return Err(true);
        }
        let tri_a = canonical_triangle([p, k, m]);
        let tri_b = canonical_triangle([m, i, p]);
        let corners = |t: [u32; 3]| t.map(|v| &mesh.pos[v as usize]);
        let [ga, gb] = tri_geom_pair(corners(tri_a), corners(tri_b));
        if ga.is_degenerate() || gb.is_degenerate() {
            return Err(false);
        }
        let bk = rk.position(i).ok_or(false)?;
        let cm = rm.position(i).ok_or(false)?;
        let ep = rp.position(k).ok_or(false)?;
        ft.geom_a = ga;
        ft.geom_b = gb;
        ft.slots = [a as u8, bk as u8, cm as u8, ep as u8];
        (ft.q1, ft.q2) = (ri.corner[a], ri.corner[ap]);
        (ft.i, ft.k, ft.m, ft.p) = (i, k, m, p);
        (ft.t1, ft.t2) = (t1, t2);
        (ft.tri_a, ft.tri_b) = (tri_a, tri_b);
        Ok(())
    }

    /// Trial geometry of the four quadrilateral vertices: each one's cached
    /// sums with the shares of the two old triangles swapped for those of
    /// the new ones it belongs to (the same incremental update as a vertex
    /// move's neighbours, exact again at the next [`Engine::refresh_caches`]).
    #[inline(always)]
    fn flip_patch(mesh: &Mesh, ft: &FlipTrial, sc: &mut Scratch) {
        sc.patch_len = 0;
        let (g1, g2) = (&mesh.tri_geom[ft.t1 as usize], &mesh.tri_geom[ft.t2 as usize]);
        let (ga, gb) = (&ft.geom_a, &ft.geom_b);
        let (q1, q2) = (ft.q1, ft.q2);
        let (qa, qb) = (|v| corner_of(&ft.tri_a, v), |v| corner_of(&ft.tri_b, v));
        // t1 = (i, k, m) with i at corner q1; t2 = (i, p, k) with i at q2.
        let (i, k, m, p) = (ft.i, ft.k, ft.m, ft.p);
        let mut acc = mesh.vsum[i as usize];
        acc.swap(g1, q1 as usize, gb, qb(i));
        acc.remove(g2, q2 as usize);
        sc.push(i, mesh.vgeom[i as usize], acc);
        let mut acc = mesh.vsum[k as usize];
        acc.swap(g1, corner_after(q1, 1), ga, qa(k));
        acc.remove(g2, corner_after(q2, 2));
        sc.push(k, mesh.vgeom[k as usize], acc);
        let mut acc = mesh.vsum[m as usize];
        acc.swap(g1, corner_after(q1, 2), ga, qa(m));
        acc.add(gb, qb(m));
        sc.push(m, mesh.vgeom[m as usize], acc);
        let mut acc = mesh.vsum[p as usize];
        acc.swap(g2, corner_after(q2, 1), ga, qa(p));
        acc.add(gb, qb(p));
        sc.push(p, mesh.vgeom[p as usize], acc);
    }

    /// Prices flipping bond `b`: the trial state goes into `ft` and `sc`
    /// (the patch only if the terms need it); `Err` with the outcome if the
    /// flip is invalid (`capped`: set when only the degree cap stops it) or
    /// forbidden. Always inlined, like [`Self::vertex_price`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn flip_price(
        mesh: &Mesh,
        c: &Constraints,
        terms: &T,
        level: GeometryLevel,
        b: usize,
        ft: &mut FlipTrial,
        sc: &mut Scratch,
        capped: &mut bool,
    ) -> Result<Delta, (Outcome, Delta)> {
        if let Err(cap) = Self::flip_build(mesh, c, b, ft) {
            *capped = cap;
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        sc.patch_len = 0;
        if level >= GeometryLevel::MovedVertex {
            Self::flip_patch(mesh, ft, sc);
        }
        let flip = BondFlip {
            bond: b,
            old: [ft.i, ft.k],
            new: [ft.m, ft.p],
            patch: sc.patch(),
        };
        let delta = terms.bond_flip(mesh, &flip);
        if !delta.total().is_finite() {
            return Err((Outcome::Forbidden, delta));
        }
        Ok(delta)
    }

    /// Prices flipping bond `b` with the engine's own trial buffers.
    #[inline]
    pub(super) fn flip_price_here(&mut self, b: usize, capped: &mut bool) -> Result<Delta, (Outcome, Delta)> {
        Self::flip_price(
            &self.mesh,
            &self.config.constraints,
            &self.terms,
            self.req.flip,
            b,
            &mut self.flip,
            &mut self.scratch,
            capped,
        )
    }

    /// One flip trial of bond `b` (index into [`Mesh::bonds`]).
    ///
    /// The new bond's length test, which ~95 % of the trials fail, is
    /// inlined into the caller's loop; the rest of the trial is one call.
    /// As one function, every trial paid the prologue and epilogue that the
    /// inlined pricing and commit need (six saved registers, a 470-byte
    /// frame): −1.7 % instructions per sweep (polar, N = 1447).
    ///
    /// Runs on the engine's instruction set ([`Engine::isa`]).
    #[inline(always)]
    pub fn try_flip<R: Rng + ?Sized>(&mut self, b: usize, rng: &mut R) -> Outcome {
        if self.isa == Isa::Portable {
            self.try_flip_as::<R, false>(b, rng)
        } else {
            self.try_flip_as::<R, true>(b, rng)
        }
    }

    /// [`Engine::try_flip`] with the rest of the trial on the portable
    /// (`V3 = false`) or the wider instruction set.
    #[inline(always)]
    pub(super) fn try_flip_as<R: Rng + ?Sized, const V3: bool>(&mut self, b: usize, rng: &mut R) -> Outcome {
        if !Self::flip_bond_in_window(&self.mesh, &self.config.constraints, b) {
            self.stats.flip.record(Outcome::Invalid);
            return Outcome::Invalid;
        }
        self.flip_in_window::<R, V3>(b, rng)
    }

    /// [`Engine::try_flip`] past the length test, portable.
    #[inline(never)]
    pub(super) fn try_flip_in_window<R: Rng + ?Sized>(&mut self, b: usize, rng: &mut R) -> Outcome {
        self.try_flip_in_window_body(b, rng)
    }

    /// The body of every copy of [`Self::try_flip_in_window`].
    #[inline(always)]
    pub(super) fn try_flip_in_window_body<R: Rng + ?Sized>(&mut self, b: usize, rng: &mut R) -> Outcome {
        let mut capped = false;
        let o = match self.flip_price_here(b, &mut capped) {
            Err((o, _)) => o,
            Ok(delta) if Self::metropolis(delta.total(), rng) => {
                self.commit_flip(b, delta);
                Outcome::Accepted
            }
            Ok(_) => Outcome::Rejected,
        };
        self.stats.flip_degree_cap += capped as u64;
        self.stats.flip.record(o);
        o
    }

    /// Prices flipping bond `b` without applying it or touching a counter
    /// (its trial buffers live on the stack, so `&self` suffices).
    pub fn evaluate_flip(&self, b: usize) -> Proposal {
        let (mut ft, mut sc) = (FlipTrial::new(), Scratch::new());
        let c = &self.config.constraints;
        Self::proposal(Self::flip_price(
            &self.mesh,
            c,
            &self.terms,
            self.req.flip,
            b,
            &mut ft,
            &mut sc,
            &mut false,
        ))
    }

    /// Flips bond `b` if the flip is topologically and geometrically valid
    /// and no term forbids it, whatever the Metropolis test would say (for
    /// tests and hosts); returns whether it did. The same contract as
    /// [`Self::apply_vertex_move`]: priced, committed to the terms, added to
    /// the energy sums; counters untouched.
    pub fn apply_flip(&mut self, b: usize) -> bool {
        match self.flip_price_here(b, &mut false) {
            Ok(delta) => {
                self.commit_flip(b, delta);
                true
            }
            Err(_) => false,
        }
    }

    /// Applies a priced flip (trial state in `self.flip`): completes the
    /// patch, lets the terms commit, rewrites rings, triangles, bonds and
    /// caches, adds the price to the energy sums.
    #[inline(always)]
    pub(super) fn commit_flip(&mut self, b: usize, delta: Delta) {
        if self.scratch.patch_len == 0 {
            Self::flip_patch(&self.mesh, &self.flip, &mut self.scratch);
        }
        let ft = &self.flip;
        let flip = BondFlip {
            bond: b,
            old: [ft.i, ft.k],
            new: [ft.m, ft.p],
            patch: self.scratch.patch(),
        };
        self.terms.commit(&self.mesh, &Change::BondFlip(flip));
        self.energy_sum += delta.energy;
        self.work_sum += delta.work;
        let m = &mut self.mesh;
        let sc = &self.scratch;
        let ft = &self.flip;
        let quad = [ft.i, ft.k, ft.m, ft.p];
        let (t1, t2) = (ft.t1, ft.t2);
        let [a, bk, cm, ep] = ft.slots.map(usize::from);
        // The four rings edited in place (see BondFlip for the labelling):
        // corner indices move with their slots; only the slots of the two
        // rewritten triangles get new ones (t1 becomes tri_a, t2 tri_b).
        // flip_build checked every slot and the degree cap, so no edit fails.
        let (ta, tb) = (&ft.tri_a, &ft.tri_b);
        m.rings[ft.i as usize].remove_for_flip(a, corner_of(tb, ft.i) as u8);
        m.rings[ft.k as usize].remove_for_flip(bk, corner_of(ta, ft.k) as u8);
        let inserted = m.rings[ft.m as usize].insert_for_flip(
            cm,
            (t2, corner_of(tb, ft.m) as u8),
            (ft.p, t1, corner_of(ta, ft.m) as u8),
        ) & m.rings[ft.p as usize].insert_for_flip(
            ep,
            (t1, corner_of(ta, ft.p) as u8),
            (ft.m, t2, corner_of(tb, ft.p) as u8),
        );
        debug_assert!(inserted, "flip_build let a ring past MAX_DEGREE through");
        // The two old triangles hold the quadrilateral's four outer edges:
        // t1 = (i, k, m) with i at corner q1 has edge q1 + 1 = k–m and
        // q1 + 2 = m–i; t2 = (i, p, k) with i at q2 has edge q2 = i–p and
        // q2 + 1 = p–k (edge e of a triangle runs from corner e to e + 1).
        // The new triangles' edge ids follow their cycles (p, k, m) and
        // (m, i, p), rotated as canonical_triangle rotated the corners;
        // the bonds' opposite vertices are re-read from the new rings.
        let (t1, t2) = (t1 as usize, t2 as usize);
        let (e1, e2) = (m.tri_bonds[t1], m.tri_bonds[t2]);
        let (q1, q2) = (ft.q1, ft.q2);
        let (km, mi) = (e1[corner_after(q1, 1)], e1[corner_after(q1, 2)]);
        let (ip, pk) = (e2[corner_after(q2, 0)], e2[corner_after(q2, 1)]);
        let b32 = b as u32;
        let rotated = |cycle: [u32; 3], ids: [u32; 3], canonical: [u32; 3]| {
            let r = corner_of(&cycle, canonical[0]);
            [ids[r], ids[(r + 1) % 3], ids[(r + 2) % 3]]
        };
        let ids_a = rotated([ft.p, ft.k, ft.m], [pk, km, b32], ft.tri_a);
        let ids_b = rotated([ft.m, ft.i, ft.p], [mi, ip, b32], ft.tri_b);
        m.tri_bonds[t1] = ids_a;
        m.tri_bonds[t2] = ids_b;
        m.tris[t1] = ft.tri_a;
        m.tris[t2] = ft.tri_b;
        m.tri_geom[ft.t1 as usize] = ft.geom_a;
        m.tri_geom[ft.t2 as usize] = ft.geom_b;
        m.bonds[b] = [ft.m.min(ft.p), ft.m.max(ft.p)];
        for id in [b32, km, mi, ip, pk] {
            m.opp[id as usize] = m.opposite_from_rings(id as usize);
        }
        for (pv, acc) in sc.patch().iter().zip(&sc.sums) {
            m.vgeom[pv.index as usize] = pv.new;
            m.vsum[pv.index as usize] = *acc;
        }
        if cfg!(debug_assertions) || self.config.check_invariants {
            self.assert_local_flip(quad);
        }
        self.count_incremental_update();
    }
}
