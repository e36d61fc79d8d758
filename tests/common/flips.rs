//! The term-free triangulation ensemble shared by `validation_flips.rs`,
//! `checkerboard.rs` and `examples/explore_flips.rs`: the "rich get
//! richer" term that scrambles a start, the two starts, and the per-degree
//! fractions of a run.

use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, BondFlip, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Requirements, VertexMove};

use super::{degree_histogram, gamma_q, mean, std_err, variance};

/// `E = −λ Σ_i d_i²` (flips only): favours high-degree vertices.
pub struct DegreeBias(pub f64);

impl EnergyTerm for DegreeBias {
    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }
    fn vertex_move(&self, _mesh: &Mesh, _mv: &VertexMove<'_>) -> Delta {
        Delta::ZERO
    }
    fn bond_flip(&self, mesh: &Mesh, f: &BondFlip<'_>) -> Delta {
        let d = |v: u32| mesh.degree(v as usize) as f64;
        let change = 2.0 * (d(f.new[0]) + d(f.new[1]) - d(f.old[0]) - d(f.old[1])) + 4.0;
        Delta::energy(-self.0 * change)
    }
    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(
            -self.0
                * (0..mesh.n_vertices())
                    .map(|v| (mesh.degree(v) * mesh.degree(v)) as f64)
                    .sum::<f64>(),
        )
    }
}

/// Start A: the dipyramid of `nshell` (degrees {4: 5, 5: 2, 6: N − 7}).
pub fn start_a(nshell: usize) -> Mesh {
    builder::dipyramid(nshell).unwrap()
}

/// Start B: the dipyramid after 300 sweeps under `DegreeBias(0.4)` (seed
/// 99), a broad degree distribution.
pub fn start_b(nshell: usize) -> Mesh {
    let mut e = Engine::new(start_a(nshell), DegreeBias(0.4), EngineConfig::default()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    e.run(300, &mut rng);
    e.mesh().clone()
}

/// Per-degree fractions of one run with `terms` under `config`, sampled
/// every `every` sweeps after `equil`: (whole production, first half,
/// second half).
pub fn degree_fractions<T: EnergyTerm>(
    start: &Mesh,
    terms: T,
    config: EngineConfig,
    seed: u64,
    equil: u64,
    prod: u64,
    every: u64,
) -> [Vec<f64>; 3] {
    let mut e = Engine::new(start.clone(), terms, config).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    e.run(equil, &mut rng);
    let n = e.mesh().n_vertices() as f64;
    let mut halves = [vec![0.0; minicell::MAX_DEGREE + 1], vec![0.0; minicell::MAX_DEGREE + 1]];
    let samples = prod / every;
    for s in 0..samples {
        e.run(every, &mut rng);
        let h = degree_histogram(e.mesh());
        let half = &mut halves[(2 * s / samples) as usize];
        for (a, b) in half.iter_mut().zip(&h) {
            *a += b / n / (samples / 2) as f64;
        }
    }
    e.check_invariants().unwrap();
    let whole = halves[0].iter().zip(&halves[1]).map(|(a, b)| 0.5 * (a + b)).collect();
    let [a, b] = halves;
    [whole, a, b]
}

/// Two sets of independent per-run degree fractions compared degree by
/// degree; degrees with a mean fraction below `min` in both are skipped.
///
/// Each degree contributes `t² = (mean_a − mean_b)² / se²`, with `se²` from
/// the run-to-run scatter pooled over both sets (`ν = n_a + n_b − 2`
/// degrees of freedom). With a handful of runs per set these terms are
/// squared Student-t variables, not squared normals: `t²(ν)` has mean
/// `ν/(ν−2)` and variance `2ν²(ν−1)/((ν−2)²(ν−4))`, both well above the χ²
/// values 1 and 2 for ν = 8, so reading their sum as a χ² made honest
/// samples fail now and then (p ≈ 2·10⁻⁵ for one seed set of identical
/// ensembles; the same comparison with 24 runs per set gave p = 0.33). The
/// p-value matches the sum's mean and variance with a scaled χ²
/// (Satterthwaite's approximation). Returns `(Σ t², p)`.
pub fn compare(a: &[Vec<f64>], b: &[Vec<f64>], min: f64) -> (f64, f64) {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let nu = na + nb - 2.0;
    assert!(nu > 4.0, "need more than six runs in all for the variance of t²");
    let mut sum = 0.0;
    let mut terms = 0.0;
    for d in 0..a[0].len() {
        let xa: Vec<f64> = a.iter().map(|h| h[d]).collect();
        let xb: Vec<f64> = b.iter().map(|h| h[d]).collect();
        if mean(&xa) < min && mean(&xb) < min {
            continue;
        }
        let pooled = ((na - 1.0) * variance(&xa) + (nb - 1.0) * variance(&xb)) / nu;
        let se2 = pooled * (1.0 / na + 1.0 / nb);
        sum += (mean(&xa) - mean(&xb)).powi(2) / se2.max(1e-24);
        terms += 1.0;
    }
    let m = terms * nu / (nu - 2.0);
    let v = terms * 2.0 * nu * nu * (nu - 1.0) / ((nu - 2.0).powi(2) * (nu - 4.0));
    let (scale, dof) = (v / (2.0 * m), 2.0 * m * m / v);
    (sum, gamma_q(0.5 * dof, 0.5 * sum / scale))
}

/// `d: mean ± s.e.` of the fractions of degrees 3 … 11 over runs.
pub fn format_fractions(w: &[Vec<f64>]) -> String {
    (3..12)
        .map(|d| {
            let x: Vec<f64> = w.iter().map(|h| h[d]).collect();
            format!("{d}:{:.4}±{:.4}", mean(&x), std_err(&x))
        })
        .collect::<Vec<_>>()
        .join(" ")
}
