//! Analysis helpers shared by the `validation_*` tests and by
//! `examples/validation_report.rs` (which includes this file through
//! `#[path]`): the blocking analysis (re-exported from `minicell::stats`), χ² tests, real spherical harmonics,
//! solid-angle quadrature, the Milner–Safran fit, the acceptance-identity
//! sampler and a state hash.
//!
//! Everything here is written from the formulas (no external numerics
//! crate), so each piece has its own test in the `validation_*` files.
#![allow(dead_code)]

pub mod flips;
pub mod identity_system;

use minicell::rand_core::Rng;
use minicell::{EnergyTerm, Engine, Mesh, Vec3};

// ----------------------------------------------------------------------
// basic statistics
// ----------------------------------------------------------------------

/// Arithmetic mean (0 for an empty slice).
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Unbiased sample variance.
pub fn variance(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 2 {
        return 0.0;
    }
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1) as f64
}

/// Standard error of the mean of *independent* values.
pub fn std_err(x: &[f64]) -> f64 {
    (variance(x) / x.len() as f64).sqrt()
}

/// Blocking analysis of a correlated series (the facade's, so that the
/// tests judge errors exactly as the runner's verdicts do).
pub use minicell::stats::{blocking, Blocking};

/// Integrated autocorrelation time `τ_int = 1/2 + Σ_t ρ(t)` with Sokal's
/// automatic window (`t ≤ c τ_int`, c = 6).
pub fn tau_int(x: &[f64]) -> f64 {
    let n = x.len();
    let m = mean(x);
    let var: f64 = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n as f64;
    if var == 0.0 {
        return 0.5;
    }
    let mut tau = 0.5;
    for t in 1..n / 2 {
        let c: f64 = (0..n - t).map(|i| (x[i] - m) * (x[i + t] - m)).sum::<f64>() / ((n - t) as f64 * var);
        tau += c;
        if t as f64 >= 6.0 * tau {
            break;
        }
    }
    tau
}

// ----------------------------------------------------------------------
// χ² test
// ----------------------------------------------------------------------

/// ln Γ(x) (Lanczos, g = 7, 9 terms; |error| < 1e-13 for x > 0).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised upper incomplete gamma function `Q(a, x)`.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        // series for P
        let mut sum = 1.0 / a;
        let mut del = sum;
        let mut ap = a;
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - gln).exp()
    } else {
        // Lentz continued fraction for Q
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (-x + a * x.ln() - gln).exp() * h
    }
}

/// Upper tail probability of a χ² variable with `dof` degrees of freedom.
pub fn chi2_pvalue(chi2: f64, dof: usize) -> f64 {
    gamma_q(0.5 * dof as f64, 0.5 * chi2)
}

/// Pearson χ² of observed counts against expected probabilities (which are
/// normalised here); bins with expected count < `min_expected` are merged
/// into their neighbour. Returns `(χ², degrees of freedom)`.
pub fn chi2_counts(observed: &[f64], probs: &[f64], min_expected: f64) -> (f64, usize) {
    let n: f64 = observed.iter().sum();
    let ps: f64 = probs.iter().sum();
    let mut obs = Vec::new();
    let mut exp = Vec::new();
    let (mut o_acc, mut e_acc) = (0.0, 0.0);
    for (o, p) in observed.iter().zip(probs) {
        o_acc += o;
        e_acc += n * p / ps;
        if e_acc >= min_expected {
            obs.push(o_acc);
            exp.push(e_acc);
            o_acc = 0.0;
            e_acc = 0.0;
        }
    }
    if e_acc > 0.0 || o_acc > 0.0 {
        if let (Some(o), Some(e)) = (obs.last_mut(), exp.last_mut()) {
            *o += o_acc;
            *e += e_acc;
        } else {
            obs.push(o_acc);
            exp.push(e_acc);
        }
    }
    let chi2 = obs.iter().zip(&exp).map(|(o, e)| (o - e) * (o - e) / e).sum();
    (chi2, obs.len().saturating_sub(1))
}

/// Two-sample χ² for histograms `a` and `b` (possibly of different totals);
/// bins empty in both are skipped, sparse bins merged until the pooled
/// count reaches `min_count`. Returns `(χ², dof)`.
pub fn chi2_two_sample(a: &[f64], b: &[f64], min_count: f64) -> (f64, usize) {
    let (na, nb): (f64, f64) = (a.iter().sum(), b.iter().sum());
    let (ka, kb) = ((nb / na).sqrt(), (na / nb).sqrt());
    let mut merged = Vec::new();
    let (mut sa, mut sb) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sa += x;
        sb += y;
        if sa + sb >= min_count {
            merged.push((sa, sb));
            sa = 0.0;
            sb = 0.0;
        }
    }
    if sa + sb > 0.0 {
        if let Some(last) = merged.last_mut() {
            last.0 += sa;
            last.1 += sb;
        } else {
            merged.push((sa, sb));
        }
    }
    let chi2 = merged.iter().map(|&(x, y)| (ka * x - kb * y).powi(2) / (x + y)).sum();
    (chi2, merged.len().saturating_sub(1))
}

// ----------------------------------------------------------------------
// real spherical harmonics
// ----------------------------------------------------------------------

/// Fully normalised associated Legendre functions without the
/// Condon–Shortley phase, `p[l][m] = N_lm P_l^m(cos θ)` for `0 ≤ m ≤ l ≤ lmax`
/// with `N_lm = √((2l+1)/(4π) · (l−m)!/(l+m)!)`, by the standard stable
/// recurrences in `l` at fixed `m`.
#[allow(clippy::needless_range_loop)]
pub fn legendre_normalised(lmax: usize, cos_t: f64, sin_t: f64) -> Vec<Vec<f64>> {
    let mut p = vec![vec![0.0; lmax + 1]; lmax + 1];
    p[0][0] = (1.0 / (4.0 * std::f64::consts::PI)).sqrt();
    for m in 1..=lmax {
        p[m][m] = ((2 * m + 1) as f64 / (2 * m) as f64).sqrt() * sin_t * p[m - 1][m - 1];
    }
    for m in 0..lmax {
        p[m + 1][m] = ((2 * m + 3) as f64).sqrt() * cos_t * p[m][m];
    }
    for m in 0..=lmax {
        for l in (m + 2)..=lmax {
            let (lf, mf) = (l as f64, m as f64);
            let a = ((4.0 * lf * lf - 1.0) / (lf * lf - mf * mf)).sqrt();
            let b = (((lf - 1.0) * (lf - 1.0) - mf * mf) / (4.0 * (lf - 1.0) * (lf - 1.0) - 1.0)).sqrt();
            p[l][m] = a * (cos_t * p[l - 1][m] - b * p[l - 2][m]);
        }
    }
    p
}

/// Index of `(l, m)` in the flat layout `l² + l + m` (`−l ≤ m ≤ l`).
#[inline]
pub fn lm_index(l: usize, m: i64) -> usize {
    ((l * l + l) as i64 + m) as usize
}

/// Real orthonormal spherical harmonics `Y_lm(n̂)` for all `l ≤ lmax` at the
/// unit vector `n`, in the layout of [`lm_index`]: `Y_l0 = N P_l`,
/// `Y_lm = √2 N P_l^m cos mφ` (m > 0), `Y_l,−m = √2 N P_l^m sin mφ`.
pub fn real_ylm(lmax: usize, n: &Vec3) -> Vec<f64> {
    let mut out = vec![0.0; (lmax + 1) * (lmax + 1)];
    real_ylm_into(lmax, n, &mut out);
    out
}

/// [`real_ylm`] into a caller buffer of length `(lmax + 1)²`.
pub fn real_ylm_into(lmax: usize, n: &Vec3, out: &mut [f64]) {
    let cos_t = n.z.clamp(-1.0, 1.0);
    let sin_t = (n.x * n.x + n.y * n.y).sqrt();
    let phi = n.y.atan2(n.x);
    let p = legendre_normalised(lmax, cos_t, sin_t);
    let s2 = std::f64::consts::SQRT_2;
    for l in 0..=lmax {
        out[lm_index(l, 0)] = p[l][0];
        for m in 1..=l {
            let (s, c) = (m as f64 * phi).sin_cos();
            out[lm_index(l, m as i64)] = s2 * p[l][m] * c;
            out[lm_index(l, -(m as i64))] = s2 * p[l][m] * s;
        }
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

// ----------------------------------------------------------------------
// radial modes of a closed mesh
// ----------------------------------------------------------------------

/// How the surface integral `∫ f Y_lm dΩ` is discretised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quadrature {
    /// Each vertex gets a third of the solid angle its triangles subtend at
    /// the centre (sums to exactly 4π for a star-shaped surface).
    SolidAngle,
    /// Each vertex gets a third of its triangles' area divided by `R0²`
    /// (the biased alternative, kept for comparison).
    Area,
}

/// Signed solid angle subtended at the origin by the triangle `(a, b, c)`
/// (Van Oosterom–Strackee).
pub fn solid_angle(a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let num = a.dot(&b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

/// Per-vertex quadrature weights about the centre `c` (radius `r0` for the
/// area variant).
pub fn quadrature_weights(pos: &[Vec3], tris: &[[u32; 3]], c: &Vec3, r0: f64, q: Quadrature) -> Vec<f64> {
    let mut w = vec![0.0; pos.len()];
    for t in tris {
        let (a, b, d) = (pos[t[0] as usize] - c, pos[t[1] as usize] - c, pos[t[2] as usize] - c);
        let x = match q {
            Quadrature::SolidAngle => solid_angle(&a, &b, &d),
            Quadrature::Area => 0.5 * (b - a).cross(&(d - a)).norm() / (r0 * r0),
        };
        for &v in t {
            w[v as usize] += x / 3.0;
        }
    }
    w
}

/// Enclosed volume of a closed, outward oriented triangulation.
pub fn enclosed_volume(pos: &[Vec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| pos[t[0] as usize].dot(&pos[t[1] as usize].cross(&pos[t[2] as usize])))
        .sum::<f64>()
        / 6.0
}

/// The coefficients `u_lm` (layout of [`lm_index`], `l ≤ lmax`) of
/// `r(Ω) = R0 [1 + Σ u_lm Y_lm(Ω)]` about the vertex centroid, with
/// `R0 = (3V/4π)^{1/3}` (MODEL.md §10.6).
pub fn radial_modes(pos: &[Vec3], tris: &[[u32; 3]], lmax: usize, q: Quadrature) -> Vec<f64> {
    let n = pos.len() as f64;
    let c: Vec3 = pos.iter().fold(Vec3::zeros(), |s, p| s + p) / n;
    let r0 = (3.0 * enclosed_volume(pos, tris) / (4.0 * std::f64::consts::PI)).cbrt();
    let w = quadrature_weights(pos, tris, &c, r0, q);
    let mut u = vec![0.0; (lmax + 1) * (lmax + 1)];
    let mut y = vec![0.0; u.len()];
    for (p, wi) in pos.iter().zip(&w) {
        let d = p - c;
        let r = d.norm();
        real_ylm_into(lmax, &(d / r), &mut y);
        let f = wi * (r / r0 - 1.0);
        for (uk, yk) in u.iter_mut().zip(&y) {
            *uk += f * yk;
        }
    }
    u
}

/// `⟨|u_l|²⟩_m = (1/(2l+1)) Σ_m u_lm²` for `l = 0..=lmax`.
pub fn mode_power(u: &[f64], lmax: usize) -> Vec<f64> {
    (0..=lmax)
        .map(|l| {
            let s: f64 = (-(l as i64)..=l as i64).map(|m| u[lm_index(l, m)].powi(2)).sum();
            s / (2 * l + 1) as f64
        })
        .collect()
}

/// Milner–Safran fit (MODEL.md §10.6, the reference's `calculateKc`):
/// linear least squares of `1/⟨|u_l|²⟩ = κσ̄ (l−1)(l+2) + κ (l−1)(l+2) l(l+1)`
/// over `l ∈ [lo, hi]` (unweighted). Returns `(κ, σ̄)`.
pub fn fit_kappa(power: &[f64], lo: usize, hi: usize) -> (f64, f64) {
    let (mut s11, mut s12, mut s22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (l, p) in power.iter().enumerate().take(hi + 1).skip(lo) {
        let lf = l as f64;
        let x1 = (lf - 1.0) * (lf + 2.0);
        let x2 = x1 * lf * (lf + 1.0);
        let y = 1.0 / p;
        s11 += x1 * x1;
        s12 += x1 * x2;
        s22 += x2 * x2;
        b1 += x1 * y;
        b2 += x2 * y;
    }
    let det = s11 * s22 - s12 * s12;
    let a1 = (b1 * s22 - b2 * s12) / det; // κ σ̄
    let a2 = (s11 * b2 - s12 * b1) / det; // κ
    (a2, a1 / a2)
}

/// The Milner–Safran spectrum `1/(κ (l−1)(l+2)(l(l+1)+σ̄))`.
pub fn milner_safran(l: usize, kappa: f64, sigma: f64) -> f64 {
    let lf = l as f64;
    1.0 / (kappa * (lf - 1.0) * (lf + 2.0) * (lf * (lf + 1.0) + sigma))
}

// ----------------------------------------------------------------------
// acceptance identity (MODEL.md §10.5)
// ----------------------------------------------------------------------

/// Total of all conservative terms on a from-scratch copy of the mesh
/// (caches recomputed), independent of any local delta.
pub fn global_energy<T: EnergyTerm>(terms: &T, mesh: &Mesh) -> f64 {
    let mut m = mesh.clone();
    m.refresh_geometry();
    terms.total(&m).unwrap_or(0.0)
}

/// Which move a proposal is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveKind {
    /// A vertex displacement.
    Vertex,
    /// A bond flip.
    Flip,
    /// A protein exchange across a bond.
    Exchange,
}

/// Per-snapshot sums for the identity: number of proposals, of valid ones,
/// Σ e^{−ΔW}·1_valid, Σ min(1, e^{−ΔW})·1_valid, #(ΔW < 0), #(ΔW = 0),
/// Σ e^{−ΔW}·1[ΔW > 0].
#[derive(Clone, Copy, Debug, Default)]
pub struct IdentitySums {
    pub proposals: f64,
    pub valid: f64,
    pub boltz: f64,
    pub metro: f64,
    pub neg: f64,
    pub zero: f64,
    pub boltz_pos: f64,
    /// Σ h(ΔW)·1_valid with the bounded odd-part statistic
    /// `h(Δ) = (1 − e^{−Δ}) / (2 cosh Δ)`, whose mean vanishes in equilibrium.
    pub sym: f64,
}

/// Prices `k` proposals of `kind` in the current state of `engine` with ΔE
/// **from the global totals** (clone, force the move, recompute every term's
/// `total()` from scratch on a refreshed copy) plus the proposal's local work
/// (zero for conservative terms). A proposal is valid if it satisfies the hard
/// constraints and no term forbids it (infinite price: a state of zero
/// weight). `propose` draws a vertex displacement for vertex `i`. For flips
/// and exchanges, `k == n_bonds` enumerates every bond once (the exact
/// average over the uniform bond choice) instead of drawing `k` bonds.
pub fn identity_sums<T, R, P>(engine: &Engine<T>, kind: MoveKind, k: usize, rng: &mut R, mut propose: P) -> IdentitySums
where
    T: EnergyTerm + Clone,
    R: Rng,
    P: FnMut(&Engine<T>, usize, &mut R) -> Vec3,
{
    let e0 = global_energy(engine.terms(), engine.mesh());
    let mut s = IdentitySums::default();
    let probe = engine;
    let n = engine.mesh().n_vertices();
    let nb = engine.mesh().n_bonds();
    for trial in 0..k {
        s.proposals += 1.0;
        let (p, e1) = match kind {
            MoveKind::Vertex => {
                let i = minicell::math::uniform_index(rng, n);
                let d = propose(engine, i, rng);
                let p = probe.evaluate_vertex_move(i, d);
                if !(p.valid && p.delta.total().is_finite()) {
                    continue;
                }
                let mut e = engine.clone();
                assert!(e.apply_vertex_move(i, d), "a valid finite vertex move must apply");
                (p, global_energy(e.terms(), e.mesh()))
            }
            MoveKind::Flip => {
                let b = if k == nb {
                    trial
                } else {
                    minicell::math::uniform_index(rng, nb)
                };
                let p = probe.evaluate_flip(b);
                if !(p.valid && p.delta.total().is_finite()) {
                    continue;
                }
                let mut e = engine.clone();
                assert!(e.apply_flip(b), "a valid flip must apply");
                (p, global_energy(e.terms(), e.mesh()))
            }
            MoveKind::Exchange => {
                let b = if k == nb {
                    trial
                } else {
                    minicell::math::uniform_index(rng, nb)
                };
                let p = probe.evaluate_exchange(b);
                if !(p.valid && p.delta.total().is_finite()) {
                    continue;
                }
                let mut m = engine.mesh().clone();
                let [u, v] = m.bond(b);
                let (from, to) = if m.is_protein(u as usize) { (u, v) } else { (v, u) };
                let c = m.spontaneous_curvature(from as usize);
                m.set_protein(to as usize, Some(c));
                m.set_protein(from as usize, None);
                (p, global_energy(engine.terms(), &m))
            }
        };
        let dw = (e1 - e0) + p.delta.work;
        s.valid += 1.0;
        let b = (-dw).exp();
        s.boltz += b;
        s.sym += sym_stat(dw);
        s.metro += b.min(1.0);
        if dw.abs() < 1e-9 {
            s.zero += 1.0;
        } else if dw < 0.0 {
            s.neg += 1.0;
        } else {
            s.boltz_pos += b;
        }
    }
    s
}

/// `h(Δ) = (1 − e^{−Δ}) / (2 cosh Δ)`: bounded in `[−1, 0.15]`, `h(Δ) ≈ Δ/2 − Δ²/4`
/// for small Δ. From the detailed-balance symmetry `E[f(Δ)] = E[f(−Δ) e^{−Δ}]`
/// with `f(Δ) = e^{−Δ/2} sinh(Δ/2) / (2 cosh Δ)`, `E[h(ΔE)] = 0` in equilibrium.
/// Unlike `e^{−Δ}` it has no heavy tail, so a finite sample is not biased by
/// the rare large-`|ΔE|` proposals that carry the mean of `e^{−ΔE}`.
pub fn sym_stat(d: f64) -> f64 {
    if d.abs() > 700.0 {
        return if d > 0.0 { 0.0 } else { -1.0 };
    }
    (1.0 - (-d).exp()) / (2.0 * d.cosh())
}

/// Outcome of the identity over a run: blocking analyses of the per-snapshot
/// series `Σ(e^{−ΔW} − 1)·1_valid / k` (mean 0 in equilibrium) and of the
/// bounded form `Σ(e^{−ΔW}·1[ΔW>0] − 1[ΔW<0]) / k` (also mean 0).
#[derive(Clone, Debug)]
pub struct IdentityResult {
    /// `⟨e^{−ΔW} 1_valid⟩ − ⟨1_valid⟩` per proposal.
    pub excess: Blocking,
    /// Bounded form `⟨e^{−ΔW}; ΔW>0⟩ − P(ΔW<0)` per proposal.
    pub bounded: Blocking,
    /// `⟨h(ΔW) 1_valid⟩` per proposal ([`sym_stat`]; mean 0).
    pub symmetric: Blocking,
    /// Mean of e^{−ΔW} over valid proposals (pooled ratio).
    pub ratio: f64,
    /// Fraction of proposals that were valid.
    pub valid_fraction: f64,
    /// Number of valid proposals.
    pub n_valid: f64,
    /// Acceptance among valid proposals `⟨min(1, e^{−ΔW})⟩`.
    pub acceptance: f64,
    /// `2 P(ΔW<0) + P(ΔW=0)` among valid proposals.
    pub crooks_acceptance: f64,
}

impl IdentityResult {
    /// Deviation of the main identity in units of its error bar.
    pub fn z(&self) -> f64 {
        self.excess.mean / self.excess.err
    }
    /// Deviation of the symmetric bounded identity in units of its error bar.
    pub fn z_symmetric(&self) -> f64 {
        self.symmetric.mean / self.symmetric.err
    }
    /// Deviation of the bounded identity in units of its error bar.
    pub fn z_bounded(&self) -> f64 {
        self.bounded.mean / self.bounded.err
    }
}

/// Combines per-snapshot sums into an [`IdentityResult`].
pub fn identity_result(series: &[IdentitySums]) -> IdentityResult {
    let ex: Vec<f64> = series.iter().map(|s| (s.boltz - s.valid) / s.proposals).collect();
    let bd: Vec<f64> = series.iter().map(|s| (s.boltz_pos - s.neg) / s.proposals).collect();
    let sy: Vec<f64> = series.iter().map(|s| s.sym / s.proposals).collect();
    let tot = series.iter().fold(IdentitySums::default(), |mut a, s| {
        a.proposals += s.proposals;
        a.valid += s.valid;
        a.boltz += s.boltz;
        a.metro += s.metro;
        a.neg += s.neg;
        a.zero += s.zero;
        a.boltz_pos += s.boltz_pos;
        a.sym += s.sym;
        a
    });
    IdentityResult {
        excess: blocking(&ex, 16),
        bounded: blocking(&bd, 16),
        symmetric: blocking(&sy, 16),
        ratio: tot.boltz / tot.valid,
        valid_fraction: tot.valid / tot.proposals,
        n_valid: tot.valid,
        acceptance: tot.metro / tot.valid,
        crooks_acceptance: (2.0 * tot.neg + tot.zero) / tot.valid,
    }
}

// ----------------------------------------------------------------------
// state hash
// ----------------------------------------------------------------------

/// Everything a run leaves, exactly: the state hash of the mesh, the bits of
/// both energy sums and the counters.
pub fn fingerprint<T: EnergyTerm>(e: &Engine<T>) -> String {
    format!(
        "{:016x} {:016x} {:016x} {:?}",
        state_hash(e.mesh()),
        e.energy_sum().to_bits(),
        e.work_sum().to_bits(),
        e.stats()
    )
}

/// FNV-1a over the bit patterns of every position, every ring (in stored
/// order), every bond and every protein label.
pub fn state_hash(mesh: &Mesh) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for p in mesh.positions() {
        eat(p.x.to_bits());
        eat(p.y.to_bits());
        eat(p.z.to_bits());
    }
    for v in 0..mesh.n_vertices() {
        for &j in mesh.neighbours(v) {
            eat(j as u64);
        }
        eat(mesh.is_protein(v) as u64 + 2);
    }
    for b in mesh.bonds() {
        eat(((b[0] as u64) << 32) | b[1] as u64);
    }
    h
}

/// Vertex-degree histogram (index = degree, up to `MAX_DEGREE`).
pub fn degree_histogram(mesh: &Mesh) -> Vec<f64> {
    let mut h = vec![0.0; minicell::MAX_DEGREE + 1];
    for v in 0..mesh.n_vertices() {
        h[mesh.degree(v)] += 1.0;
    }
    h
}

// ----------------------------------------------------------------------
// an engine that exercises every code path
// ----------------------------------------------------------------------

/// A dipyramid of `nshell` with `n_proteins` random proteins (drawn from the
/// returned stream, seeded with `seed`) and all five terms — κ = 20, w = 1,
/// F = 2, adhesion `e_ad` with δz = 1 at the bottom apex, shear a = 0.01
/// along +x — with the wall on, protein exchanges at 0.5 per vertex per
/// sweep, xy re-centring every 7 sweeps and the given vertex order: every
/// move type and every term in one engine, for the determinism and
/// checkpoint tests.
pub fn all_terms_engine(
    nshell: usize,
    n_proteins: usize,
    e_ad: f64,
    order: minicell::VertexOrder,
    seed: u64,
) -> (
    Engine<impl EnergyTerm + Clone>,
    minicell::rand_xoshiro::Xoshiro256PlusPlus,
) {
    use minicell::rand_core::SeedableRng;
    use minicell::{
        active_force::ActiveForce, adhesion::Adhesion, bending::Bending, binding::Binding, builder, shear::Shear, vec3,
        Constraints, EngineConfig,
    };
    let mut rng = minicell::rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut mesh = builder::dipyramid(nshell).unwrap();
    mesh.place_random_proteins(n_proteins, 1.0, &mut rng).unwrap();
    let z_ad = builder::dipyramid_bottom(nshell);
    let terms = (
        Bending::new(20.0).unwrap(),
        Binding::new(1.0).unwrap(),
        ActiveForce::new(2.0).unwrap(),
        Adhesion::new(e_ad, z_ad, 1.0).unwrap(),
        Shear::new(0.01, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap(),
    );
    let mut config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    config.moves.exchanges_per_vertex = 0.5;
    config.moves.vertex_order = order;
    config.recenter_xy_every = 7;
    (Engine::new(mesh, terms, config).unwrap(), rng)
}
