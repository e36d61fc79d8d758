//! The term-free triangulation ensemble shared by `validation_flips.rs`,
//! `checkerboard.rs` and `examples/explore_flips.rs`: the "rich get
//! richer" term that scrambles a start, the two starts, and the per-degree
//! fractions of a run.

use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, BondFlip, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Requirements, VertexMove};

use super::{degree_histogram, mean, std_err};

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

/// χ² over degrees between two sets of independent per-run fractions
/// (error of each mean from the run-to-run scatter); degrees with a mean
/// fraction below `min` in both are skipped. Returns (χ², dof).
pub fn compare(a: &[Vec<f64>], b: &[Vec<f64>], min: f64) -> (f64, usize) {
    let mut chi2 = 0.0;
    let mut dof = 0;
    for d in 0..a[0].len() {
        let xa: Vec<f64> = a.iter().map(|h| h[d]).collect();
        let xb: Vec<f64> = b.iter().map(|h| h[d]).collect();
        if mean(&xa) < min && mean(&xb) < min {
            continue;
        }
        let var = std_err(&xa).powi(2) + std_err(&xb).powi(2);
        chi2 += (mean(&xa) - mean(&xb)).powi(2) / var.max(1e-12);
        dof += 1;
    }
    (chi2, dof)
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
