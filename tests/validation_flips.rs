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

use common::flips::{compare, degree_fractions, format_fractions, start_a, start_b};
use common::{degree_histogram, std_err};
use minicell::EngineConfig;

const NSHELL: usize = 3; // N = 47

fn run(start: &minicell::Mesh, seed: u64, equil: u64, prod: u64, every: u64) -> [Vec<f64>; 3] {
    degree_fractions(start, (), EngineConfig::default(), seed, equil, prod, every)
}

#[test]
fn degree_distribution_is_stationary_and_independent_of_the_start() {
    let (a0, b0) = (start_a(NSHELL), start_b(NSHELL));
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
    println!("stationary from A: {}", format_fractions(&wa));
    println!("stationary from B: {}", format_fractions(&wb));
    let (t2, p) = compare(&wa, &wb, 1e-3);
    println!("A vs B: Σt² = {t2:.2}, p = {p:.3}");
    assert!(p > 1e-3, "stationary degree distribution depends on the start: p = {p}");
    let (t2, p) = compare(&first, &second, 1e-3);
    println!("first vs second half: Σt² = {t2:.2}, p = {p:.3}");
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
