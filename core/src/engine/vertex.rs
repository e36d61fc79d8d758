//! Vertex moves: constraints, trial triangles and patch, pricing,
//! the decision and the update of mesh, caches and cell list.

use super::*;

impl<T: EnergyTerm> Engine<T> {
    /// The local hard constraints for moving vertex `i` to `new`: bond
    /// window and wall (MODEL.md §3.1, §3.3). The neighbour positions it
    /// loads are kept in `nbpos` (ring order) for the trial triangles.
    #[inline(always)]
    fn vertex_move_local_valid(
        mesh: &Mesh,
        c: &Constraints,
        i: usize,
        new: &Vec3,
        nbpos: &mut [Vec3; MAX_DEGREE],
    ) -> bool {
        if let Some(w) = c.wall {
            if !(new.z >= w) {
                return false;
            }
        }
        let (lo2, hi2) = (c.min_bond * c.min_bond, c.max_bond * c.max_bond);
        // Two neighbours per SSE2 register (one per lane), the last one of
        // an odd ring alone. Each lane's d² is the scalar `dist2`'s
        // arithmetic in the same order, so the verdict is the same bits
        // (−0.5 % instructions per sweep).
        let nb = &mesh.rings[i].nb[..];
        let (nx, ny, nz) = (f64x2::splat(new.x), f64x2::splat(new.y), f64x2::splat(new.z));
        let (lo, hi) = (f64x2::splat(lo2), f64x2::splat(hi2));
        let mut pairs = nb.chunks_exact(2);
        let mut slots = nbpos.chunks_exact_mut(2);
        for (js, out) in (&mut pairs).zip(&mut slots) {
            let (p, q) = (mesh.pos[js[0] as usize], mesh.pos[js[1] as usize]);
            let dx = nx - f64x2::from_array([p.x, q.x]);
            let dy = ny - f64x2::from_array([p.y, q.y]);
            let dz = nz - f64x2::from_array([p.z, q.z]);
            let d2 = dx * dx + dy * dy + dz * dz;
            // Both comparisons false for NaN, as in the scalar test.
            if (d2.simd_ge(lo) & d2.simd_le(hi)).to_bitmask() != 0b11 {
                return false;
            }
            out[0] = p;
            out[1] = q;
        }
        if let [j] = pairs.remainder() {
            let p = mesh.pos[*j as usize];
            let d2 = dist2(new, &p);
            if !(d2 >= lo2 && d2 <= hi2) {
                return false;
            }
            nbpos[nb.len() - 1] = p;
        }
        true
    }

    /// Self-avoidance (MODEL.md §3.2) of vertex `i` at `new`: where `new`
    /// is filed if it avoids every other vertex.
    #[inline(always)]
    fn vertex_move_avoids(cells: &CellList, c: &Constraints, i: usize, new: &Vec3) -> Option<Filing> {
        let r = c.min_distance;
        cells.clear_filing(new, r * r, i as u32)
    }

    /// Trial triangles around `i` (into `sc.new_tri`); false if one is
    /// degenerate.
    ///
    /// Triangle `s` of the ring is `(i, nb[s], nb[s+1])`; its stored
    /// (canonical) corner order is that cycle rotated so that `i` sits at
    /// corner `q = corner[s]`. Building it from the gathered neighbour
    /// positions in that rotation passes [`TriGeom::new`] exactly the
    /// arguments a from-scratch evaluation passes, without reloading the
    /// triangle's corner list.
    #[inline(always)]
    fn vertex_move_triangles(mesh: &Mesh, i: usize, new: &Vec3, sc: &mut Scratch) -> bool {
        let ring = &mesh.rings[i];
        let d = ring.len();
        let nbpos = &sc.nbpos[..d];
        let corner = &ring.corner[..d];
        // The cycle (i, a, b) = (i, nb[s], nb[s+1]) rotated so that i sits
        // at corner q. A match, not a table of permutations: the table cost
        // a load per corner and an array on the stack (−0.6 % instructions
        // per sweep without it).
        let corners = |s: usize| {
            let (a, b) = (&nbpos[s], &nbpos[if s + 1 == d { 0 } else { s + 1 }]);
            match corner[s] {
                0 => [new, a, b],
                1 => [b, new, a],
                _ => [a, b, new],
            }
        };
        // Two triangles per evaluation (one per SSE2 lane), the last one of
        // an odd ring alone.
        let mut s = 0;
        while s + 1 < d {
            let (p, q) = (corners(s), corners(s + 1));
            let [g, h] = tri_geom_pair(p, q);
            if g.is_degenerate() || h.is_degenerate() {
                return false;
            }
            sc.new_tri[s].copy_from(&g);
            sc.new_tri[s + 1].copy_from(&h);
            s += 2;
        }
        if s < d {
            let p = corners(s);
            let g = TriGeom::new(p[0], p[1], p[2]);
            if g.is_degenerate() {
                return false;
            }
            sc.new_tri[s].copy_from(&g);
        }
        true
    }

    /// Trial geometry of the moved vertex (`upto_ring == false`) or of the
    /// whole patch, appended to the scratch patch from its current length on.
    ///
    /// The moved vertex is summed over its new triangles in ring order, as
    /// [`Mesh::refresh_vertex_sums`] does. A neighbour `j = nb[s]` shares
    /// only triangles `s` and `s − 1` with the moved vertex, so its trial sums
    /// are its cached sums with those two shares swapped: no load of its own
    /// ring or of the other triangles around it. That differs from a re-sum
    /// by round-off, which [`Engine::refresh_caches`] removes every
    /// [`REFRESH_SWEEPS`] sweeps.
    #[inline]
    pub(super) fn vertex_move_patch(mesh: &Mesh, i: usize, sc: &mut Scratch, upto_ring: bool) {
        Self::vertex_move_patch_body(mesh, i, sc, upto_ring);
    }

    /// The body of [`Self::vertex_move_patch`], inlined into it and into
    /// its copy for wider instruction sets ([`Isa`]).
    #[inline(always)]
    pub(super) fn vertex_move_patch_body(mesh: &Mesh, i: usize, sc: &mut Scratch, upto_ring: bool) {
        let ring_i = &mesh.rings[i];
        let d = ring_i.len();
        if sc.patch_len == 0 {
            let mut acc = VertexAccumulator::new();
            for (g, &q) in sc.new_tri[..d].iter().zip(ring_i.corner.iter()) {
                acc.add(g, q as usize);
            }
            sc.push(i as u32, mesh.vgeom[i], acc);
        }
        if !upto_ring || sc.patch_len > 1 {
            return;
        }
        // One pass over the ring's slots, zipped so that only the indices
        // read from the mesh are bounds-checked; the triangle before slot s
        // (s − 1, wrapping) is carried from the previous slot.
        let (nb, tri, corner) = (&ring_i.nb[..], &ring_i.tri[..d], &ring_i.corner[..d]);
        debug_assert_eq!(sc.patch_len, 1);
        let new_tri = &sc.new_tri[..d];
        let (patch, sums) = (&mut sc.patch[1..=d], &mut sc.sums[1..=d]);
        let tri_geom = &mesh.tri_geom;
        let (mut op, mut qp, mut gp) = (&tri_geom[tri[d - 1] as usize], corner[d - 1], &new_tri[d - 1]);
        let slots = nb
            .iter()
            .zip(tri)
            .zip(corner)
            .zip(new_tri)
            .zip(patch.iter_mut().zip(sums.iter_mut()));
        for ((((&j, &t), &q), g), (pv, sum)) in slots {
            let j = j as usize;
            // Triangle s is the cycle (i, nb[s], nb[s+1]) with i at corner
            // q: nb[s] sits at corner q + 1 there and at corner q' + 2 of
            // triangle s − 1 = (i, nb[s−1], nb[s]).
            let next = if q == 2 { 0 } else { q as usize + 1 };
            let prev = if qp == 0 { 2 } else { qp as usize - 1 };
            let o = &tri_geom[t as usize];
            let mut acc = mesh.vsum[j];
            acc.replace(o, g, next);
            acc.replace(op, gp, prev);
            *pv = PatchVertex {
                index: j as u32,
                old: mesh.vgeom[j],
                new: acc.finish(),
            };
            *sum = acc;
            (op, qp, gp) = (o, q, g);
        }
        sc.patch_len = d + 1;
    }

    /// Prices moving vertex `i` to `new` into `sc`: `Err` with the outcome
    /// if a hard constraint or a term refuses it. The self-avoidance test
    /// runs here only with `avoid_first` (pricing and forced moves); a
    /// Metropolis trial runs it after an accepting decision (module docs).
    ///
    /// Always inlined: as one shared function its callees (the triangle
    /// constructors) stop being inlined and each trial copies its trial
    /// triangles through `memcpy` (+7 % instructions per vertex trial).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn vertex_price<const V3: bool>(
        mesh: &Mesh,
        cells: &CellList,
        c: &Constraints,
        terms: &T,
        level: GeometryLevel,
        i: usize,
        new: &Vec3,
        sc: &mut Scratch,
        avoid_first: bool,
        noise: f64,
    ) -> Result<Delta, (Outcome, Delta)> {
        if !Self::vertex_move_local_valid(mesh, c, i, new, &mut sc.nbpos) {
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        if avoid_first && Self::vertex_move_avoids(cells, c, i, new).is_none() {
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        sc.patch_len = 0;
        if !Self::vertex_move_triangles(mesh, i, new, sc) {
            return Err((Outcome::Invalid, Delta::ZERO));
        }
        if level >= GeometryLevel::MovedVertex {
            Self::move_patch::<V3>(mesh, i, sc, level == GeometryLevel::Patch);
        }
        let mv = VertexMove {
            vertex: i,
            old_position: mesh.pos[i],
            new_position: *new,
            patch: sc.patch(),
            noise,
        };
        let delta = terms.vertex_move(mesh, &mv);
        if !delta.total().is_finite() {
            return Err((Outcome::Forbidden, delta));
        }
        Ok(delta)
    }

    /// Applies a priced vertex move (its trial state in `self.scratch`):
    /// completes the patch, lets the terms commit, updates mesh, caches,
    /// cell list and energy sums.
    #[inline]
    fn vertex_apply<const V3: bool>(&mut self, i: usize, new: Vec3, delta: Delta, noise: f64, filing: Filing) {
        let sc = &mut self.scratch;
        if sc.patch_len <= 1 {
            Self::move_patch::<V3>(&self.mesh, i, sc, true);
        }
        let mv = VertexMove {
            vertex: i,
            old_position: self.mesh.pos[i],
            new_position: new,
            patch: sc.patch(),
            noise,
        };
        self.terms.commit(&self.mesh, &Change::VertexMove(mv));
        let m = &mut self.mesh;
        m.pos[i] = new;
        for (g, &t) in sc.new_tri.iter().zip(m.rings[i].tri.iter()) {
            m.tri_geom[t as usize].copy_from(g);
        }
        for (pv, acc) in sc.patch().iter().zip(&sc.sums) {
            m.vgeom[pv.index as usize] = pv.new;
            m.vsum[pv.index as usize] = *acc;
        }
        self.cells.relocate_to(i, &new, filing);
        self.energy_sum += delta.energy;
        self.work_sum += delta.work;
        if cfg!(debug_assertions) || self.config.check_invariants {
            self.assert_local_vertex(i);
        }
        self.count_incremental_update();
    }

    /// One vertex-move trial of vertex `i` by displacement `d`, with the
    /// Metropolis decision drawn from `rng` (at most one uniform).
    ///
    /// Runs on the engine's instruction set ([`Engine::isa`]).
    pub fn try_vertex_move<R: Rng + ?Sized>(&mut self, i: usize, d: Vec3, rng: &mut R) -> Outcome {
        if self.isa == Isa::Portable {
            self.vertex_trial::<R, false>(i, d, rng)
        } else {
            self.vertex_trial::<R, true>(i, d, rng)
        }
    }

    /// [`Engine::try_vertex_move`] on the portable instruction set: one
    /// function, as before the wider copy existed (inlining it into the
    /// sweep measured +7.9 % instructions per sweep).
    #[inline(never)]
    pub(super) fn try_vertex_move_portable<R: Rng + ?Sized>(&mut self, i: usize, d: Vec3, rng: &mut R) -> Outcome {
        self.try_vertex_move_body::<R, false>(i, d, rng)
    }

    /// The body of every copy of [`Engine::try_vertex_move`].
    #[inline(always)]
    pub(super) fn try_vertex_move_body<R: Rng + ?Sized, const V3: bool>(
        &mut self,
        i: usize,
        d: Vec3,
        rng: &mut R,
    ) -> Outcome {
        let o = self.vertex_decide::<R, V3>(i, &d, rng);
        self.stats.vertex.record(o);
        o
    }

    #[inline(always)]
    fn vertex_decide<R: Rng + ?Sized, const V3: bool>(&mut self, i: usize, d: &Vec3, rng: &mut R) -> Outcome {
        let new = self.mesh.pos[i] + d;
        // Drawn before any test, so that the stream does not depend on
        // whether the move is valid.
        let noise = if self.req.noise { uniform(rng) } else { NO_NOISE };
        let c = &self.config.constraints;
        let priced = Self::vertex_price::<V3>(
            &self.mesh,
            &self.cells,
            c,
            &self.terms,
            self.req.vertex_move,
            i,
            &new,
            &mut self.scratch,
            false,
            noise,
        );
        let delta = match priced {
            Ok(delta) => delta,
            Err((o, _)) => return o,
        };
        if !Self::metropolis(delta.total(), rng) {
            return Outcome::Rejected;
        }
        let Some(filing) = Self::vertex_move_avoids(&self.cells, c, i, &new) else {
            return Outcome::Invalid;
        };
        self.vertex_apply::<V3>(i, new, delta, noise, filing);
        Outcome::Accepted
    }

    /// Applies moving vertex `i` by `d` if the move satisfies every hard
    /// constraint and no term forbids it (non-finite price), whatever the
    /// Metropolis test would say (for tests and hosts); returns whether it
    /// did. Like an accepted trial, the move is priced, committed to the
    /// terms and added to the energy sums; counters are untouched.
    pub fn apply_vertex_move(&mut self, i: usize, d: Vec3) -> bool {
        let new = self.mesh.pos[i] + d;
        let priced = Self::vertex_price::<false>(
            &self.mesh,
            &self.cells,
            &self.config.constraints,
            &self.terms,
            self.req.vertex_move,
            i,
            &new,
            &mut self.scratch,
            true,
            NO_NOISE,
        );
        match priced {
            Ok(delta) => {
                let filing = self.cells.filing(&new);
                self.vertex_apply::<false>(i, new, delta, NO_NOISE, filing);
                true
            }
            Err(_) => false,
        }
    }

    /// Prices moving vertex `i` by `d` without applying it or touching any
    /// counter (its trial buffers live on the stack, so `&self` suffices).
    /// A term with a random price sees the median draw
    /// ([`VertexMove::noise`] = 0.5).
    pub fn evaluate_vertex_move(&self, i: usize, d: Vec3) -> Proposal {
        self.evaluate_vertex_move_with_noise(i, d, NO_NOISE)
    }

    /// [`Self::evaluate_vertex_move`] with the variate `noise` (in `[0, 1)`)
    /// that a trial would have drawn, for checking terms with a random
    /// price.
    pub fn evaluate_vertex_move_with_noise(&self, i: usize, d: Vec3, noise: f64) -> Proposal {
        let mut sc = Scratch::new();
        let priced = Self::vertex_price::<false>(
            &self.mesh,
            &self.cells,
            &self.config.constraints,
            &self.terms,
            self.req.vertex_move,
            i,
            &(self.mesh.pos[i] + d),
            &mut sc,
            true,
            noise,
        );
        Self::proposal(priced)
    }
}
