//! Observables of MODEL.md §8, shared by the run loop and `minicell analyze`.
//!
//! * protein clusters: connected components of protein vertices over mesh
//!   bonds (union–find), ids ordered by size (0 = largest);
//! * body axis: leading eigenvector of the 2×2 xy gyration tensor;
//! * circle fit of a point set: algebraic (Kåsa) start, then Gauss–Newton
//!   on the geometric residuals;
//! * cross-sections: triangle–plane slicing at `x = const` or `y = const`;
//! * [`Observables`]: one row of `observables.csv`.

use minicell::{EnergyTerm, Mesh, Stats, Vec3};
use serde::{Deserialize, Serialize};

use crate::scene::SWEEPS_PER_TAU;
use crate::terms::Terms;

// ---------------------------------------------------------------------------
// clusters
// ---------------------------------------------------------------------------

/// Disjoint-set forest with path halving and union by size.
#[derive(Clone, Debug)]
pub struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> UnionFind {
        UnionFind {
            parent: (0..n).collect(),
            size: vec![1; n],
        }
    }

    /// Representative of `x`'s set.
    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    /// Merges the sets of `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a;
        self.size[a] += self.size[b];
    }
}

/// Protein clusters of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Clusters {
    /// Cluster id per vertex (`-1` for bare membrane); id 0 is the largest
    /// cluster, ties broken by the smallest vertex index.
    pub id: Vec<i32>,
    /// Vertices of each cluster, by id.
    pub members: Vec<Vec<usize>>,
}

impl Clusters {
    /// Number of clusters.
    pub fn count(&self) -> usize {
        self.members.len()
    }

    /// Size of cluster `k` (0 if it does not exist).
    pub fn size(&self, k: usize) -> usize {
        self.members.get(k).map_or(0, Vec::len)
    }
}

/// Connected components of the protein vertices over mesh bonds (MODEL.md §8 item 12).
pub fn clusters(mesh: &Mesh) -> Clusters {
    let n = mesh.n_vertices();
    let mut uf = UnionFind::new(n);
    for b in mesh.bonds() {
        let (i, j) = (b[0] as usize, b[1] as usize);
        if mesh.is_protein(i) && mesh.is_protein(j) {
            uf.union(i, j);
        }
    }
    let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in (0..n).filter(|&i| mesh.is_protein(i)) {
        by_root.entry(uf.find(i)).or_default().push(i);
    }
    let mut members: Vec<Vec<usize>> = by_root.into_values().collect();
    members.sort_by(|a, b| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
    let mut id = vec![-1; n];
    for (k, m) in members.iter().enumerate() {
        for &i in m {
            id[i] = k as i32;
        }
    }
    Clusters { id, members }
}

/// Number of mesh bonds joining two protein vertices.
pub fn protein_bonds(mesh: &Mesh) -> usize {
    mesh.bonds()
        .iter()
        .filter(|b| mesh.is_protein(b[0] as usize) && mesh.is_protein(b[1] as usize))
        .count()
}

// ---------------------------------------------------------------------------
// body axis
// ---------------------------------------------------------------------------

/// The body axis from the xy gyration tensor (MODEL.md §8 item 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyAxis {
    /// Unit eigenvector of the largest eigenvalue, sign fixed so that `x ≥ 0`
    /// (and `y > 0` when `x = 0`): the axis is a line.
    pub axis: [f64; 2],
    /// Largest eigenvalue of `G` (unnormalised sums).
    pub lambda_max: f64,
    /// Smallest eigenvalue.
    pub lambda_min: f64,
}

/// Body axis of a point set (sums over all points about their centroid).
pub fn body_axis(points: &[Vec3]) -> BodyAxis {
    let n = points.len().max(1) as f64;
    let (mut cx, mut cy) = (0.0, 0.0);
    for p in points {
        cx += p.x;
        cy += p.y;
    }
    cx /= n;
    cy /= n;
    let (mut gxx, mut gxy, mut gyy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p.x - cx, p.y - cy);
        gxx += dx * dx;
        gxy += dx * dy;
        gyy += dy * dy;
    }
    let tr = gxx + gyy;
    let disc = ((gxx - gyy) * (gxx - gyy) / 4.0 + gxy * gxy).sqrt();
    let l1 = tr / 2.0 + disc;
    let l2 = tr / 2.0 - disc;
    // Eigenvector of l1: angle θ with tan 2θ = 2 gxy / (gxx − gyy).
    let theta = 0.5 * (2.0 * gxy).atan2(gxx - gyy);
    let mut axis = [theta.cos(), theta.sin()];
    if axis[0] < 0.0 || (axis[0] == 0.0 && axis[1] < 0.0) {
        axis = [-axis[0], -axis[1]];
    }
    BodyAxis {
        axis,
        lambda_max: l1,
        lambda_min: l2,
    }
}

// ---------------------------------------------------------------------------
// circle fit
// ---------------------------------------------------------------------------

/// A fitted circle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre x.
    pub cx: f64,
    /// Centre y.
    pub cy: f64,
    /// Radius.
    pub r: f64,
    /// Root-mean-square geometric residual `|p − c| − r`.
    pub rms: f64,
}

// Index loops mirror the textbook elimination; iterators would obscure it.
#[allow(clippy::needless_range_loop)]
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let piv = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            for k in col..3 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let mut s = b[row];
        for k in row + 1..3 {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

fn circle_cost(points: &[[f64; 2]], cx: f64, cy: f64, r: f64) -> f64 {
    points
        .iter()
        .map(|p| {
            let d = ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt() - r;
            d * d
        })
        .sum()
}

/// Least-squares circle through `points` (MODEL.md §11 item 21): the Kåsa
/// algebraic fit, refined by damped Gauss–Newton on the geometric
/// residuals. `None` for fewer than three points or (nearly) collinear ones.
pub fn circle_fit(points: &[[f64; 2]]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    // Kåsa: x² + y² + D x + E y + F = 0 in the least-squares sense; centred
    // coordinates for conditioning.
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for p in points {
        let (x, y) = (p[0] - mx, p[1] - my);
        let row = [x, y, 1.0];
        let rhs = -(x * x + y * y);
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * rhs;
        }
    }
    let [d, e, f] = solve3(ata, atb)?;
    let (mut cx, mut cy) = (-d / 2.0, -e / 2.0);
    let r2 = cx * cx + cy * cy - f;
    if !(r2 > 0.0) {
        return None;
    }
    let mut r = r2.sqrt();
    cx += mx;
    cy += my;
    // Gauss–Newton on r_i = |p_i − c| − R, with step halving.
    let mut cost = circle_cost(points, cx, cy, r);
    for _ in 0..100 {
        let mut jtj = [[0.0; 3]; 3];
        let mut jtr = [0.0; 3];
        for p in points {
            let (dx, dy) = (p[0] - cx, p[1] - cy);
            let dist = (dx * dx + dy * dy).sqrt();
            if dist < 1e-300 {
                continue;
            }
            let res = dist - r;
            let jac = [-dx / dist, -dy / dist, -1.0];
            for i in 0..3 {
                for j in 0..3 {
                    jtj[i][j] += jac[i] * jac[j];
                }
                jtr[i] -= jac[i] * res;
            }
        }
        let Some(step) = solve3(jtj, jtr) else { break };
        let mut lambda = 1.0;
        let mut improved = false;
        for _ in 0..30 {
            let (nx, ny, nr) = (cx + lambda * step[0], cy + lambda * step[1], r + lambda * step[2]);
            let c = circle_cost(points, nx, ny, nr);
            if c <= cost {
                let done = (cost - c) <= 1e-15 * cost.max(1e-300);
                cx = nx;
                cy = ny;
                r = nr;
                cost = c;
                improved = !done;
                break;
            }
            lambda *= 0.5;
        }
        if !improved {
            break;
        }
    }
    let r = r.abs();
    (r.is_finite() && r < 1e12).then(|| Circle {
        cx,
        cy,
        r,
        rms: (cost / n).sqrt(),
    })
}

// ---------------------------------------------------------------------------
// cross-sections
// ---------------------------------------------------------------------------

/// A vertical cutting plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plane {
    /// `x = value`: segments in (y, z).
    X(f64),
    /// `y = value`: segments in (x, z).
    Y(f64),
}

/// Slices every triangle with a vertical plane (MODEL.md §8 item 14 / §11
/// item 20). Returns the intersection segments in the plane's coordinates
/// ((y, z) for `x = const`, (x, z) for `y = const`). A vertex exactly on the
/// plane counts as lying on its positive side, so every crossing edge is
/// cut exactly once and the segments join into closed curves.
pub fn cross_section(mesh: &Mesh, plane: Plane) -> Vec<[[f64; 2]; 2]> {
    let (axis, value) = match plane {
        Plane::X(v) => (0, v),
        Plane::Y(v) => (1, v),
    };
    let coord = |p: &Vec3| -> [f64; 2] {
        if axis == 0 {
            [p.y, p.z]
        } else {
            [p.x, p.z]
        }
    };
    let pos = mesh.positions();
    let mut out = Vec::new();
    for t in mesh.triangles() {
        let p = [pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]];
        let d = p.map(|q| q[axis] - value);
        let side = d.map(|x| x >= 0.0);
        if side[0] == side[1] && side[1] == side[2] {
            continue;
        }
        let mut pts = Vec::with_capacity(2);
        for k in 0..3 {
            let (a, b) = (k, (k + 1) % 3);
            if side[a] != side[b] {
                let s = d[a] / (d[a] - d[b]);
                let q = p[a] + (p[b] - p[a]) * s;
                pts.push(coord(&q));
            }
        }
        if pts.len() == 2 {
            out.push([pts[0], pts[1]]);
        }
    }
    out
}

// ---------------------------------------------------------------------------
// one frame's observables
// ---------------------------------------------------------------------------

/// What a measurement needs besides the mesh and the terms.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameContext {
    /// Frame index (0 = initial state).
    pub frame: u64,
    /// Stage index.
    pub stage: usize,
    /// Global sweep count.
    pub sweep: u64,
    /// Substrate height `z_ad`, if the scene has a substrate.
    pub z_ad: Option<f64>,
    /// Adhesion cutoff δz of the stage.
    pub adhesion_cutoff: f64,
    /// Flow direction of the stage (if shear is on).
    pub flow: Option<[f64; 3]>,
    /// CoM at the previous frame and its sweep (for the velocity).
    pub previous: Option<([f64; 3], u64)>,
    /// CoM *before* this frame's x–y re-centring (when on); the velocity is
    /// measured from it, the rest from the re-centred mesh.
    pub com_before_recentre: Option<[f64; 3]>,
    /// Move counters accumulated since the previous frame.
    pub stats: Option<Stats>,
    /// `(recomputed conservative change) − (sum of accepted deltas)` since the stage started.
    pub energy_drift: Option<f64>,
    /// Sum of the work of all accepted moves so far.
    pub work_sum: Option<f64>,
}

/// One row of `observables.csv` (MODEL.md §8). `None` is written as an
/// empty field (undefined: e.g. the velocity of the first frame).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Observables {
    /// Frame index.
    pub frame: u64,
    /// Stage index.
    pub stage: usize,
    /// Time in MC sweeps.
    pub sweep: u64,
    /// Time in τ = 2000 sweeps.
    pub time_tau: f64,
    /// Centre of mass x (unweighted vertex mean).
    pub com_x: f64,
    /// Centre of mass y.
    pub com_y: f64,
    /// Centre of mass z.
    pub com_z: f64,
    /// CoM velocity x (l_min/τ) since the previous frame.
    pub vcm_x: Option<f64>,
    /// CoM velocity y (l_min/τ).
    pub vcm_y: Option<f64>,
    /// |xy CoM velocity| (l_min/τ).
    pub vcm: Option<f64>,
    /// Total active force x, Σ_proteins F n̂_out.
    pub fact_x: f64,
    /// Total active force y.
    pub fact_y: f64,
    /// Total active force z.
    pub fact_z: f64,
    /// |xy projection of the total active force|.
    pub fact_xy: f64,
    /// Polarity angle atan2(F_y, F_x) in degrees, (−180°, 180°]; undefined without active force.
    pub polarity_angle: Option<f64>,
    /// Total shear force x, Σ_i [a(z_i − z_ad) + b] t_i.
    pub fsh_x: f64,
    /// Total shear force y.
    pub fsh_y: f64,
    /// Total shear force z.
    pub fsh_z: f64,
    /// Largest shear force on a node.
    pub fsh_node_max: f64,
    /// Reference direction x for φ and θ_ax: the flow if shear is on, else +x.
    pub flow_x: f64,
    /// Reference direction y.
    pub flow_y: f64,
    /// φ ∈ [0°, 180°]: angle between the xy active force and the reference direction (degrees).
    pub phi: Option<f64>,
    /// Signed φ ∈ (−180°, 180°]: from the reference direction to the active force, counter-clockwise positive (degrees).
    pub phi_signed: Option<f64>,
    /// θ_ax ∈ [0°, 90°]: angle between the body axis and the reference direction (degrees).
    pub theta_ax: f64,
    /// Mean C_i = C1 + C2 over protein vertices (the quantity compared with c0).
    pub c_avg_pro: Option<f64>,
    /// Mean H_i = C_i / 2 over protein vertices.
    pub h_avg_pro: Option<f64>,
    /// Bending energy W_b (0 when the term is not built).
    pub w_b: f64,
    /// Binding energy W_d.
    pub w_d: f64,
    /// Adhesion energy W_ad (to the plane, or to a shaped substrate).
    pub w_ad: f64,
    /// Sum of the conservative terms (with the area, stretching, pressure,
    /// volume and plate terms where a scene builds them).
    pub w_conservative: f64,
    /// Number of adhered vertices N_ad (0 ≤ z − z_ad < δz, or within δz of
    /// a shaped substrate's surface).
    pub n_adhered: Option<usize>,
    /// Adhered area A_ad = Σ_adhered A_i.
    pub adhered_area: Option<f64>,
    /// Area of triangles with three adhered corners.
    pub adhered_triangle_area: Option<f64>,
    /// Body axis x (sign fixed: x ≥ 0).
    pub axis_x: f64,
    /// Body axis y.
    pub axis_y: f64,
    /// Elongation √(λ_max / λ_min) of the xy gyration tensor.
    pub elongation: f64,
    /// Number of protein clusters.
    pub n_clusters: usize,
    /// Size of the largest cluster.
    pub largest_cluster: usize,
    /// Size of the second largest cluster.
    pub second_cluster: usize,
    /// Protein–protein bonds.
    pub protein_bonds: usize,
    /// Vertex-move acceptance since the previous frame.
    pub acc_vertex: Option<f64>,
    /// Flip acceptance since the previous frame.
    pub acc_flip: Option<f64>,
    /// Protein-exchange acceptance since the previous frame (if exchanges are on).
    pub acc_exchange: Option<f64>,
    /// Flips rejected by the degree cap since the previous frame.
    pub flip_degree_cap: Option<u64>,
    /// Total area.
    pub area: f64,
    /// Enclosed volume.
    pub volume: f64,
    /// Reduced volume V / (4π/3 R_A³), R_A = √(A/4π).
    pub reduced_volume: f64,
    /// Lowest vertex height.
    pub min_z: f64,
    /// Height of the highest vertex above the substrate (or max z − min z).
    pub height: f64,
    /// Recomputed minus accumulated conservative energy change (round-off drift).
    pub energy_drift: Option<f64>,
    /// Accumulated work of the non-conservative terms.
    pub work_sum: Option<f64>,
}

/// Per-cluster data (rows of `clusters.csv`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClusterRow {
    /// Frame index.
    pub frame: u64,
    /// Time in sweeps.
    pub sweep: u64,
    /// Cluster id (0 = largest).
    pub cluster: usize,
    /// Number of protein vertices.
    pub size: usize,
    /// Active force of the cluster, x.
    pub fx: f64,
    /// Active force y.
    pub fy: f64,
    /// Active force z.
    pub fz: f64,
    /// Centroid x.
    pub cx: f64,
    /// Centroid y.
    pub cy: f64,
    /// Centroid z.
    pub cz: f64,
    /// Radius of the circle fitted to the xy positions (arcs; ≥ 3 vertices).
    pub arc_radius: Option<f64>,
    /// RMS residual of that fit.
    pub arc_rms: Option<f64>,
}

fn angle_between(a: [f64; 2], b: [f64; 2]) -> (f64, f64) {
    let dot = a[0] * b[0] + a[1] * b[1];
    let cross = a[0] * b[1] - a[1] * b[0];
    let signed = cross.atan2(dot);
    (signed.abs(), signed)
}

/// Measures every observable of one frame.
pub fn measure(mesh: &Mesh, terms: &Terms, cx: &FrameContext) -> (Observables, Clusters, Vec<ClusterRow>) {
    let n = mesh.n_vertices();
    let com = mesh.center_of_mass();
    let tau = SWEEPS_PER_TAU as f64;
    let (vcm_x, vcm_y, vcm) = match cx.previous {
        Some((prev, prev_sweep)) if cx.sweep > prev_sweep => {
            let now = cx.com_before_recentre.unwrap_or([com.x, com.y, com.z]);
            let dt = (cx.sweep - prev_sweep) as f64 / tau;
            let (vx, vy) = ((now[0] - prev[0]) / dt, (now[1] - prev[1]) / dt);
            (Some(vx), Some(vy), Some((vx * vx + vy * vy).sqrt()))
        }
        _ => (None, None, None),
    };
    let active = terms.protein_force();
    let fact = active.as_ref().map_or(Vec3::zeros(), |a| a.total_force(mesh));
    let fact_xy = (fact.x * fact.x + fact.y * fact.y).sqrt();
    let (fsh, fsh_max) = terms
        .shear
        .as_ref()
        .map_or((Vec3::zeros(), 0.0), |s| (s.total_force(mesh), s.max_force(mesh)));
    let flow = cx.flow.unwrap_or([1.0, 0.0, 0.0]);
    let flow2 = [flow[0], flow[1]];
    let (phi, phi_signed) = if fact_xy > 0.0 {
        let (u, s) = angle_between(flow2, [fact.x, fact.y]);
        (Some(u.to_degrees()), Some(s.to_degrees()))
    } else {
        (None, None)
    };
    let ax = body_axis(mesh.positions());
    let theta_ax = (ax.axis[0] * flow2[0] + ax.axis[1] * flow2[1])
        .abs()
        .min(1.0)
        .acos()
        .to_degrees();
    let prot: Vec<usize> = (0..n).filter(|&i| mesh.is_protein(i)).collect();
    let c_avg = (!prot.is_empty())
        .then(|| prot.iter().map(|&i| mesh.vertex_geometry(i).curvature).sum::<f64>() / prot.len() as f64);
    let total = |t: Option<f64>| t.unwrap_or(0.0);
    let w_b = total(terms.bending.total(mesh));
    let w_d = total(terms.binding.total(mesh)) + 0.0; // + 0.0 turns −0 into 0
    let w_ad = total(terms.adhesion_energy(mesh));
    // the terms beyond the paper's have no column of their own; a scene
    // without them keeps the paper's sum bit for bit
    let w_conservative = match terms.extra_energy(mesh) {
        Some(x) => w_b + w_d + w_ad + x,
        None => w_b + w_d + w_ad,
    };
    let adhered = terms.adhered(mesh, cx.z_ad, cx.adhesion_cutoff);
    let (n_ad, a_ad, a_tri) = match &adhered {
        Some(a) => {
            let count = a.iter().filter(|&&x| x).count();
            let area: f64 = (0..n).filter(|&i| a[i]).map(|i| mesh.vertex_geometry(i).area).sum();
            let tri: f64 = mesh
                .triangles()
                .iter()
                .enumerate()
                .filter(|(_, t)| t.iter().all(|&v| a[v as usize]))
                .map(|(k, _)| mesh.triangle_geometry(k).area)
                .sum();
            (Some(count), Some(area), Some(tri))
        }
        None => (None, None, None),
    };
    let cl = clusters(mesh);
    let area = mesh.total_area();
    let volume = mesh.volume();
    let ra = (area / (4.0 * std::f64::consts::PI)).sqrt();
    let min_z = mesh.min_z();
    let max_z = mesh.positions().iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    let acc = |s: &minicell::MoveStats| (s.attempted > 0).then(|| s.acceptance());
    let obs = Observables {
        frame: cx.frame,
        stage: cx.stage,
        sweep: cx.sweep,
        time_tau: cx.sweep as f64 / tau,
        com_x: com.x,
        com_y: com.y,
        com_z: com.z,
        vcm_x,
        vcm_y,
        vcm,
        fact_x: fact.x,
        fact_y: fact.y,
        fact_z: fact.z,
        fact_xy,
        polarity_angle: (fact_xy > 0.0).then(|| fact.y.atan2(fact.x).to_degrees()),
        fsh_x: fsh.x,
        fsh_y: fsh.y,
        fsh_z: fsh.z,
        fsh_node_max: fsh_max,
        flow_x: flow[0],
        flow_y: flow[1],
        phi,
        phi_signed,
        theta_ax,
        c_avg_pro: c_avg,
        h_avg_pro: c_avg.map(|c| c / 2.0),
        w_b,
        w_d,
        w_ad,
        w_conservative,
        n_adhered: n_ad,
        adhered_area: a_ad,
        adhered_triangle_area: a_tri,
        axis_x: ax.axis[0],
        axis_y: ax.axis[1],
        elongation: if ax.lambda_min > 0.0 {
            (ax.lambda_max / ax.lambda_min).sqrt()
        } else {
            f64::INFINITY
        },
        n_clusters: cl.count(),
        largest_cluster: cl.size(0),
        second_cluster: cl.size(1),
        protein_bonds: protein_bonds(mesh),
        acc_vertex: cx.stats.as_ref().and_then(|s| acc(&s.vertex)),
        acc_flip: cx.stats.as_ref().and_then(|s| acc(&s.flip)),
        acc_exchange: cx.stats.as_ref().and_then(|s| acc(&s.exchange)),
        flip_degree_cap: cx.stats.as_ref().map(|s| s.flip_degree_cap),
        area,
        volume,
        reduced_volume: volume / (4.0 / 3.0 * std::f64::consts::PI * ra * ra * ra),
        min_z,
        height: max_z - cx.z_ad.unwrap_or(min_z),
        energy_drift: cx.energy_drift,
        work_sum: cx.work_sum,
    };
    let rows = cl
        .members
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let mut f = Vec3::zeros();
            let mut c = Vec3::zeros();
            for &i in m {
                if let Some(a) = &active {
                    f += a.force_on(mesh, i);
                }
                c += mesh.position(i);
            }
            c /= m.len() as f64;
            let pts: Vec<[f64; 2]> = m.iter().map(|&i| [mesh.position(i).x, mesh.position(i).y]).collect();
            let fit = circle_fit(&pts);
            ClusterRow {
                frame: cx.frame,
                sweep: cx.sweep,
                cluster: k,
                size: m.len(),
                fx: f.x,
                fy: f.y,
                fz: f.z,
                cx: c.x,
                cy: c.y,
                cz: c.z,
                arc_radius: fit.map(|c| c.r),
                arc_rms: fit.map(|c| c.rms),
            }
        })
        .collect();
    (obs, cl, rows)
}

/// Signed x–y angle θ_i ∈ (−π, π] between `(r_i − r_cm)_xy` and the x–y
/// polarity `f` (MODEL.md §8 item 11), for every vertex; all zero when `f`
/// has no x–y component. θ = 0 is the front of a polarised vesicle.
pub fn polarity_angles(mesh: &Mesh, f: &Vec3) -> Vec<f64> {
    let c = mesh.center_of_mass();
    let (fx, fy) = (f.x, f.y);
    if fx == 0.0 && fy == 0.0 {
        return vec![0.0; mesh.n_vertices()];
    }
    mesh.positions()
        .iter()
        .map(|p| {
            let (dx, dy) = (p.x - c.x, p.y - c.y);
            (fx * dy - fy * dx).atan2(fx * dx + fy * dy)
        })
        .collect()
}

/// Counter differences `now − before` (for per-frame acceptance rates).
pub fn stats_since(now: &Stats, before: &Stats) -> Stats {
    let d = |a: &minicell::MoveStats, b: &minicell::MoveStats| minicell::MoveStats {
        attempted: a.attempted - b.attempted,
        accepted: a.accepted - b.accepted,
        invalid: a.invalid - b.invalid,
        forbidden: a.forbidden - b.forbidden,
    };
    Stats {
        vertex: d(&now.vertex, &before.vertex),
        flip: d(&now.flip, &before.flip),
        flip_degree_cap: now.flip_degree_cap - before.flip_degree_cap,
        exchange: d(&now.exchange, &before.exchange),
        cell_exits: now.cell_exits - before.cell_exits,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use minicell::builder;

    #[test]
    fn polarity_angles_are_signed_and_zero_at_the_front() {
        let mesh = builder::dipyramid(4).unwrap();
        let th = polarity_angles(&mesh, &Vec3::new(1.0, 0.0, 0.0));
        for (p, t) in mesh.positions().iter().zip(&th) {
            if p.x.abs() + p.y.abs() > 1e-9 {
                assert!((t - p.y.atan2(p.x)).abs() < 1e-9);
            }
        }
        let th = polarity_angles(&mesh, &Vec3::new(0.0, 2.0, 0.0));
        let front = (0..mesh.n_vertices())
            .max_by(|&a, &b| mesh.position(a).y.total_cmp(&mesh.position(b).y))
            .unwrap();
        assert!(th[front].abs() < 1e-9, "the vertex furthest along +y is at θ = 0");
        assert!(polarity_angles(&mesh, &Vec3::zeros()).iter().all(|&t| t == 0.0));
    }

    #[test]
    fn union_find_merges_and_finds() {
        let mut uf = UnionFind::new(6);
        uf.union(0, 1);
        uf.union(2, 3);
        uf.union(1, 3);
        assert_eq!(uf.find(0), uf.find(2));
        assert_ne!(uf.find(0), uf.find(4));
        assert_ne!(uf.find(4), uf.find(5));
    }

    #[test]
    fn clusters_follow_protein_bonds_and_are_sorted_by_size() {
        let mut mesh = builder::dipyramid(4).unwrap();
        // top apex and its whole ring: one cluster of 1 + degree
        let ring: Vec<usize> = mesh.neighbours(0).iter().map(|&j| j as usize).collect();
        mesh.set_protein(0, Some(1.0));
        for &j in &ring {
            mesh.set_protein(j, Some(1.0));
        }
        // an isolated protein at the bottom apex
        let last = mesh.n_vertices() - 1;
        mesh.set_protein(last, Some(1.0));
        let cl = clusters(&mesh);
        assert_eq!(cl.count(), 2);
        assert_eq!(cl.size(0), 1 + ring.len());
        assert_eq!(cl.size(1), 1);
        assert_eq!(cl.id[0], 0);
        assert_eq!(cl.id[last], 1);
        assert_eq!(cl.id[ring.len() + 3], -1, "a bare vertex has no cluster");
        // the ring is a closed cycle plus the spokes to the apex
        assert_eq!(protein_bonds(&mesh), 2 * ring.len());
    }

    #[test]
    fn body_axis_of_an_elongated_cloud() {
        let pts: Vec<Vec3> = (0..50)
            .map(|k| {
                let t = k as f64 * 0.1;
                // long along (1, 1)/√2, short across
                Vec3::new(t + 0.05 * (k % 2) as f64, t - 0.05 * (k % 2) as f64, 0.0)
            })
            .collect();
        let ax = body_axis(&pts);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((ax.axis[0] - s).abs() < 1e-3 && (ax.axis[1] - s).abs() < 1e-3, "{ax:?}");
        assert!(ax.lambda_max > 100.0 * ax.lambda_min);
        // along -x: sign convention gives +x
        let pts: Vec<Vec3> = (0..10).map(|k| Vec3::new(-(k as f64), 0.001 * k as f64, 0.0)).collect();
        let ax = body_axis(&pts);
        assert!(ax.axis[0] > 0.999);
    }

    #[test]
    fn circle_fit_recovers_an_arc_with_noise() {
        let (cx, cy, r) = (3.0, -2.0, 7.5);
        let pts: Vec<[f64; 2]> = (0..40)
            .map(|k| {
                let a = 0.2 + 1.2 * k as f64 / 39.0; // a 70° arc: Kåsa alone is biased here
                let noise = 0.05 * ((k * 7919 % 13) as f64 / 13.0 - 0.5);
                [cx + (r + noise) * a.cos(), cy + (r + noise) * a.sin()]
            })
            .collect();
        let c = circle_fit(&pts).unwrap();
        assert!((c.r - r).abs() < 0.05, "{c:?}");
        assert!((c.cx - cx).abs() < 0.1 && (c.cy - cy).abs() < 0.1, "{c:?}");
        assert!(c.rms < 0.03);
        // exact points: exact circle
        let exact: Vec<[f64; 2]> = (0..8).map(|k| [r * (k as f64).cos(), r * (k as f64).sin()]).collect();
        let c = circle_fit(&exact).unwrap();
        assert!((c.r - r).abs() < 1e-9 && c.cx.abs() < 1e-9 && c.rms < 1e-9);
        assert!(circle_fit(&exact[..2]).is_none());
        assert!(circle_fit(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_none(), "collinear");
    }

    #[test]
    fn cross_section_of_the_dipyramid_is_a_closed_curve_in_the_hull() {
        let mesh = builder::dipyramid(6).unwrap();
        let segs = cross_section(&mesh, Plane::Y(0.1));
        assert!(segs.len() > 10);
        // closed: every endpoint appears an even number of times (up to round-off)
        let key = |p: [f64; 2]| ((p[0] * 1e8).round() as i64, (p[1] * 1e8).round() as i64);
        let mut counts = std::collections::HashMap::new();
        for s in &segs {
            for p in s {
                *counts.entry(key(*p)).or_insert(0) += 1;
            }
        }
        assert!(counts.values().all(|&c| c % 2 == 0));
        let zmax = mesh.positions().iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert!(segs.iter().flatten().all(|p| p[1].abs() <= zmax + 1e-12));
        // a plane outside the mesh cuts nothing
        assert!(cross_section(&mesh, Plane::X(1e3)).is_empty());
    }

    #[test]
    fn measure_on_the_initial_dipyramid() {
        let mut mesh = builder::dipyramid(17).unwrap();
        for i in 0..mesh.n_vertices() {
            mesh.set_protein(i, None);
        }
        let bending = minicell::bending::Bending::new(20.0).unwrap();
        let z = builder::dipyramid_bottom(17);
        let adh = minicell::adhesion::Adhesion::new(3.0, z, 1.0).unwrap();
        let terms = Terms {
            bending: Some(bending),
            adhesion: Some(adh),
            ..Terms::default()
        };
        let cx = FrameContext {
            z_ad: Some(z),
            adhesion_cutoff: 1.0,
            ..Default::default()
        };
        let (o, cl, rows) = measure(&mesh, &terms, &cx);
        assert!((o.w_b - 3576.999).abs() < 1e-3, "{}", o.w_b); // MODEL.md §10.2
        assert_eq!(o.n_adhered, Some(6)); // MODEL.md §10.3
        assert_eq!(o.w_ad, -18.0);
        assert!((o.area - 1802.03).abs() < 0.01 && (o.volume - 5119.3).abs() < 0.1);
        assert!((o.reduced_volume - 0.712).abs() < 1e-3);
        assert_eq!(o.n_clusters, 0);
        assert!(cl.members.is_empty() && rows.is_empty());
        assert!(o.vcm.is_none() && o.phi.is_none() && o.c_avg_pro.is_none());
        assert!(o.com_x.abs() < 1e-9 && o.com_z.abs() < 1e-9);
    }
}
