//! Deterministic protein placements that seed a phenotype's aggregate.
//!
//! MODEL.md §2.2 places the `N_c` proteins on random vertices, and §2.4
//! forms the paper's phenotypes by equilibrating from there. From random
//! proteins the aggregates form very slowly (the paper's code had not
//! aggregated after 2 × 10⁵ sweeps; minicell, even with the exchange move,
//! shows no cluster larger than 4 after 6 × 10⁴ sweeps at the polar
//! parameters, because a protein carries its curvature bump and an exchange
//! that moves it off the bump costs ~25 k_BT). A *seeded* start puts the
//! proteins where the phenotype has them — one compact patch (polar
//! crescent), two opposite patches (two-arc), a ring (pancake) — and lets
//! the no-shear dynamics relax it; whether the phenotype then persists is
//! tested, not assumed (`minicell reproduce` checks its criterion at the end
//! of the phenotype stage). The energy and the move set are untouched.
//!
//! No random numbers are drawn, so a seeded placement does not shift the
//! scene's RNG stream.

use minicell::math::Vec3;
use minicell::Mesh;
use serde::{Deserialize, Serialize};

/// How the scene's proteins are placed on the initial dipyramid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Placement {
    /// Uniformly random vertices (MODEL.md §2.2, the default).
    #[default]
    Random,
    /// `patches` compact patches of (nearly) equal size, centred at height
    /// `height` above the lowest vertex and spaced evenly in azimuth, the
    /// first at azimuth 0 (+x).
    Patches {
        /// Number of patches (≥ 1).
        patches: usize,
        /// Height of the patch centres above the lowest vertex.
        height: f64,
    },
    /// A band around the vesicle: the `count` vertices closest to the
    /// horizontal plane at `height` above the lowest vertex.
    Ring {
        /// Height of the ring above the lowest vertex.
        height: f64,
    },
}

impl Placement {
    /// Short name as written in scenes (`random`, `patches`, `ring`).
    pub fn name(&self) -> &'static str {
        match self {
            Placement::Random => "random",
            Placement::Patches { .. } => "patches",
            Placement::Ring { .. } => "ring",
        }
    }
}

/// The vertices a seeded placement of `count` proteins picks (sorted, no
/// repeats); `None` for [`Placement::Random`]. Vertices are ranked by exact
/// distances, ties broken by index, so the choice is reproducible.
pub fn seeded_vertices(mesh: &Mesh, count: usize, placement: &Placement) -> Option<Vec<usize>> {
    let pos = mesh.positions();
    let n = pos.len();
    let count = count.min(n);
    let z0 = mesh.min_z();
    let com = mesh.center_of_mass();
    let mut chosen = vec![false; n];
    match *placement {
        Placement::Random => return None,
        Placement::Ring { height } => {
            let zt = z0 + height;
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| (pos[a].z - zt).abs().total_cmp(&(pos[b].z - zt).abs()).then(a.cmp(&b)));
            for &v in order.iter().take(count) {
                chosen[v] = true;
            }
        }
        Placement::Patches { patches, height } => {
            let k = patches.max(1);
            let zt = z0 + height;
            for m in 0..k {
                // this patch's share: the first `count % k` patches get one more
                let size = count / k + usize::from(m < count % k);
                let phi = 2.0 * std::f64::consts::PI * m as f64 / k as f64;
                let centre = patch_centre(pos, &com, zt, phi);
                let mut order: Vec<usize> = (0..n).filter(|&v| !chosen[v]).collect();
                let d2 = |v: usize| (pos[v] - pos[centre]).norm_squared();
                order.sort_by(|&a, &b| d2(a).total_cmp(&d2(b)).then(a.cmp(&b)));
                for &v in order.iter().take(size) {
                    chosen[v] = true;
                }
            }
        }
    }
    Some((0..n).filter(|&v| chosen[v]).collect())
}

/// The vertex nearest to the point of the surface at height `zt` in
/// azimuth `phi` (about the centre of mass): among the vertices within one
/// unit of that height the one whose azimuth is closest to `phi` and, of
/// those, the farthest out.
fn patch_centre(pos: &[Vec3], com: &Vec3, zt: f64, phi: f64) -> usize {
    let mut best = (f64::INFINITY, 0usize);
    for (v, p) in pos.iter().enumerate() {
        let (dx, dy) = (p.x - com.x, p.y - com.y);
        let r = dx.hypot(dy);
        if r == 0.0 {
            continue;
        }
        // angular distance to phi, plus a height penalty that keeps the
        // centre on the requested level
        let mut da = (dy.atan2(dx) - phi).abs() % (2.0 * std::f64::consts::PI);
        if da > std::f64::consts::PI {
            da = 2.0 * std::f64::consts::PI - da;
        }
        let cost = da * r + (p.z - zt).abs();
        if cost < best.0 {
            best = (cost, v);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;
    use minicell::builder;

    #[test]
    fn one_patch_is_compact_and_faces_plus_x() {
        let mesh = builder::dipyramid(17).unwrap();
        let h = mesh.positions().iter().map(|p| p.z).fold(f64::MIN, f64::max) - mesh.min_z();
        let v = seeded_vertices(
            &mesh,
            50,
            &Placement::Patches {
                patches: 1,
                height: 0.3 * h,
            },
        )
        .unwrap();
        assert_eq!(v.len(), 50);
        let pos = mesh.positions();
        let c: Vec3 = v.iter().map(|&i| pos[i]).sum::<Vec3>() / 50.0;
        let com = mesh.center_of_mass();
        assert!(c.x - com.x > 5.0, "patch centre {c:?} is not on the +x side");
        assert!(c.y.abs() < 2.0);
        // compact: every protein within a radius ~ sqrt(50 · 1.25 / π) · 1.5 of the centre
        for &i in &v {
            assert!((pos[i] - c).norm() < 7.0, "vertex {i} far from its patch");
        }
    }

    #[test]
    fn two_patches_are_opposite_and_split_the_count() {
        let mesh = builder::dipyramid(17).unwrap();
        let v = seeded_vertices(
            &mesh,
            51,
            &Placement::Patches {
                patches: 2,
                height: 6.0,
            },
        )
        .unwrap();
        assert_eq!(v.len(), 51);
        let pos = mesh.positions();
        let plus = v.iter().filter(|&&i| pos[i].x > 0.0).count();
        assert!(plus == 26 || plus == 25, "{plus} of 51 on the +x side");
    }

    #[test]
    fn ring_is_a_horizontal_band() {
        let mesh = builder::dipyramid(17).unwrap();
        let v = seeded_vertices(&mesh, 100, &Placement::Ring { height: 4.0 }).unwrap();
        assert_eq!(v.len(), 100);
        let pos = mesh.positions();
        let zt = mesh.min_z() + 4.0;
        let spread = v.iter().map(|&i| (pos[i].z - zt).abs()).fold(0.0, f64::max);
        assert!(spread < 1.5, "band half-width {spread}");
        // all azimuths covered: every 60° sector holds some protein
        for s in 0..6 {
            let lo = -std::f64::consts::PI + s as f64 * std::f64::consts::PI / 3.0;
            assert!(v.iter().any(|&i| {
                let a = pos[i].y.atan2(pos[i].x);
                a >= lo && a < lo + std::f64::consts::PI / 3.0
            }));
        }
    }

    #[test]
    fn random_is_not_seeded() {
        let mesh = builder::dipyramid(4).unwrap();
        assert!(seeded_vertices(&mesh, 5, &Placement::Random).is_none());
    }
}
