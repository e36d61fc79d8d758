//! Hand-made configurations and the random-placement statistics of the
//! binding term (MODEL.md §10.3).

use minicell_testkit as common;

use common::*;
use minicell_binding::{protein_bond_count, Binding};
use minicell_core::{builder, vec3, EnergyTerm, Mesh};

fn proteins_on(mesh: &Mesh, vertices: &[usize]) -> Mesh {
    let mut m = mesh.clone();
    m.clear_proteins();
    for &v in vertices {
        m.set_protein(v, Some(1.0));
    }
    m
}

/// The top apex (vertex 0, degree 5) and its ring of 5 corners: 5 spokes
/// and 5 rim bonds, `W_d = −10 w`. A degree-6 face vertex with its ring: 12
/// bonds. A triangle: 3. Two far-apart proteins: 0. Everything: `−w N_b`.
#[test]
fn hand_made_patches() {
    let mesh = builder::dipyramid(5).unwrap();
    let w = 2.5;
    let t = Binding::new(w).unwrap();
    // apex flower
    let mut flower: Vec<usize> = vec![0];
    flower.extend(mesh.neighbours(0).iter().map(|&j| j as usize));
    assert_eq!(flower.len(), 6);
    assert_eq!(t.total(&proteins_on(&mesh, &flower)), Some(-10.0 * w));
    // a face-interior vertex: degree 6 with all neighbours of degree 6
    let v = (0..mesh.n_vertices())
        .find(|&v| mesh.degree(v) == 6 && mesh.neighbours(v).iter().all(|&j| mesh.degree(j as usize) == 6))
        .unwrap();
    let mut hex: Vec<usize> = vec![v];
    hex.extend(mesh.neighbours(v).iter().map(|&j| j as usize));
    assert_eq!(t.total(&proteins_on(&mesh, &hex)), Some(-12.0 * w));
    // ring alone (no centre): a 6-cycle
    assert_eq!(t.total(&proteins_on(&mesh, &hex[1..])), Some(-6.0 * w));
    // one triangle
    let tri = mesh.triangle(7).map(|x| x as usize);
    assert_eq!(t.total(&proteins_on(&mesh, &tri)), Some(-3.0 * w));
    // the two apexes are far apart
    assert_eq!(t.total(&proteins_on(&mesh, &[0, mesh.n_vertices() - 1])), Some(0.0));
    // no proteins, all proteins
    assert_eq!(t.total(&proteins_on(&mesh, &[])), Some(0.0));
    let all: Vec<usize> = (0..mesh.n_vertices()).collect();
    assert_eq!(t.total(&proteins_on(&mesh, &all)), Some(-w * mesh.n_bonds() as f64));
    // the spontaneous curvature value is irrelevant, only the label counts
    let mut m = proteins_on(&mesh, &flower);
    m.set_protein(0, Some(-3.0));
    assert_eq!(t.total(&m), Some(-10.0 * w));
}

/// Binding depends on the bond set only: rigid motions and any valid
/// reshaping leave it unchanged.
#[test]
fn invariant_under_motion() {
    let m = with_proteins(relaxed_dipyramid(5, 3, 1), 40, 1.0, 1);
    let t = Binding::new(1.0).unwrap();
    let w = t.total(&m);
    let r = rotation(0.4, 1.2, -2.0);
    assert_eq!(t.total(&rigid_motion(&m, r, vec3(5.0, -3.0, 2.0))), w);
}

/// Random placement of `N_c` proteins: the mean number of protein–protein
/// bonds is `N_b N_c (N_c − 1) / (N (N − 1))` (5.08 for `N_c = 50` and 20.5
/// for `N_c = 100` on the nshell = 17 dipyramid).
///
/// Statistical test: 4000 independent placements each; the sample mean
/// must be within 4 standard errors (from the sample variance) of the exact
/// value — a false alarm rate of about 6·10⁻⁵ for a correct implementation,
/// while a bias of ≥ 0.2 bonds (4 % at N_c = 50) would be detected.
#[test]
fn random_placement_mean_bond_count() {
    let mesh = builder::dipyramid(17).unwrap();
    let (n, nb) = (mesh.n_vertices() as f64, mesh.n_bonds() as f64);
    for (nc, model) in [(50usize, 5.08), (100, 20.5)] {
        let exact = nb * (nc * (nc - 1)) as f64 / (n * (n - 1.0));
        assert!(
            (exact - model).abs() < 0.015 * model,
            "MODEL.md quotes (rounded) {model}, formula gives {exact}"
        );
        let mut r = rng(nc as u64);
        let samples = 4000;
        let (mut s, mut s2) = (0.0, 0.0);
        let mut m = mesh.clone();
        for _ in 0..samples {
            m.clear_proteins();
            m.place_random_proteins(nc, 1.0, &mut r).unwrap();
            assert_eq!(m.n_proteins(), nc);
            let k = protein_bond_count(&m) as f64;
            s += k;
            s2 += k * k;
        }
        let mean = s / samples as f64;
        let var = (s2 / samples as f64 - mean * mean) * samples as f64 / (samples - 1) as f64;
        let se = (var / samples as f64).sqrt();
        println!("N_c {nc}: mean {mean:.4} ± {se:.4} (exact {exact:.4})");
        assert!((mean - exact).abs() < 4.0 * se, "mean {mean} vs {exact} (se {se})");
        let w = Binding::new(1.0).unwrap();
        assert_eq!(w.total(&m), Some(-(protein_bond_count(&m) as f64)));
    }
}
