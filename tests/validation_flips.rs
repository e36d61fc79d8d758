//! The κ = 0, term-free ensemble (docs/VALIDATION.md): the stationary vertex-degree
//! distribution is independent of the starting triangulation.
//!
//! With positions frozen, flips alone cannot equilibrate the triangulation
//! (a flip needs its new bond ≤ l_max, so the reachable set depends on the
//! positions, and the distribution would remember the start). The test
//! therefore runs the full sweep (vertex moves + flips) with no terms at
//! all — every valid move accepted — from two very different triangulations
//! of the *same* vertex set size:
//!
//! * A: the dipyramid (degrees {4: 5, 5: 2, 6: N − 7});
//! * B: the dipyramid scrambled by a flip-only "rich get richer" term
//!   (`−λ Σ_i d_i²`, a custom test term), which leaves a broad degree
//!   distribution (degrees 3 … ≥ 10).
//!
//! From each start, independent runs (different seeds) give per-degree
//! fractions averaged over the production part; the two starts are compared
//! by a χ² over degrees with run-to-run errors, as are the first and second
//! halves of the production (stationarity).
mod common;

use common::{chi2_pvalue, degree_histogram, mean, std_err};
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::{builder, BondFlip, Delta, EnergyTerm, Engine, EngineConfig, Mesh, Requirements, VertexMove};

/// `E = −λ Σ_i d_i²` (flips only): favours high-degree vertices.
struct DegreeBias(f64);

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

const NSHELL: usize = 3; // N = 47

fn start_a() -> Mesh {
    builder::dipyramid(NSHELL).unwrap()
}

fn start_b() -> Mesh {
    let mut e = Engine::new(start_a(), DegreeBias(0.4), EngineConfig::default()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    e.run(300, &mut rng);
    e.mesh().clone()
}

/// Per-degree fractions of one run: (whole production, first half, second half).
fn run(start: &Mesh, seed: u64, equil: u64, prod: u64, every: u64) -> [Vec<f64>; 3] {
    let mut e = Engine::new(start.clone(), (), EngineConfig::default()).unwrap();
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
fn compare(a: &[Vec<f64>], b: &[Vec<f64>], min: f64) -> (f64, usize) {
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

#[test]
fn degree_distribution_is_stationary_and_independent_of_the_start() {
    let (a0, b0) = (start_a(), start_b());
    assert_eq!(a0.n_vertices(), b0.n_vertices());
    let ha = degree_histogram(&a0);
    let hb = degree_histogram(&b0);
    println!("start A degrees: {:?}", &ha[3..14]);
    println!("start B degrees: {:?}", &hb[3..14]);
    let hi_b: f64 = hb[8..].iter().sum();
    assert!(hi_b > 4.0, "scrambled start not broad enough");

    let runs = 5;
    let (mut wa, mut wb, mut first, mut second) = (vec![], vec![], vec![], vec![]);
    for r in 0..runs {
        let [w, f, s] = run(&a0, 1000 + r, 8000, 8000, 10);
        first.push(f);
        second.push(s);
        wa.push(w);
        let [w, f, s] = run(&b0, 2000 + r, 8000, 8000, 10);
        first.push(f);
        second.push(s);
        wb.push(w);
    }
    let fmt = |w: &[Vec<f64>]| -> String {
        (3..12)
            .map(|d| {
                format!(
                    "{d}:{:.4}±{:.4}",
                    mean(&w.iter().map(|h| h[d]).collect::<Vec<_>>()),
                    std_err(&w.iter().map(|h| h[d]).collect::<Vec<_>>())
                )
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!("stationary from A: {}", fmt(&wa));
    println!("stationary from B: {}", fmt(&wb));
    let (chi2, dof) = compare(&wa, &wb, 1e-3);
    let p = chi2_pvalue(chi2, dof);
    println!("A vs B: chi2 = {chi2:.2} / {dof}, p = {p:.3}");
    assert!(p > 1e-3, "stationary degree distribution depends on the start: p = {p}");
    let (chi2, dof) = compare(&first, &second, 1e-3);
    let p = chi2_pvalue(chi2, dof);
    println!("first vs second half: chi2 = {chi2:.2} / {dof}, p = {p:.3}");
    assert!(p > 1e-3, "degree distribution drifts during production: p = {p}");
    // the comparison has power: the two *starts* are far apart on this scale
    let starts: (Vec<Vec<f64>>, Vec<Vec<f64>>) = (
        (0..runs)
            .map(|_| ha.iter().map(|x| x / a0.n_vertices() as f64).collect())
            .collect(),
        (0..runs)
            .map(|_| hb.iter().map(|x| x / b0.n_vertices() as f64).collect())
            .collect(),
    );
    let sa = &starts.0[0];
    let sb = &starts.1[0];
    let dist: f64 = sa.iter().zip(sb).map(|(x, y)| (x - y).abs()).sum();
    let resolution: f64 = (3..12)
        .map(|d| std_err(&wa.iter().map(|h| h[d]).collect::<Vec<_>>()))
        .sum();
    println!("L1 distance between the starts {dist:.3}, summed error bar of the stationary fractions {resolution:.4}");
    assert!(dist > 50.0 * resolution);
}
