//! # minicell-binding
//!
//! Protein–protein binding energy (MODEL.md §5b, the reference's mesh-bond
//! rule, §11 #2):
//!
//! ```text
//! W_d = −w · #{bonds (i, j) : i and j both protein vertices}
//! ```
//!
//! "Neighbouring" means bonded on the mesh. Vertex moves never change `W_d`
//! (bond lengths vary within the window but the bond set does not); bond
//! flips change it through the removed and the created bond only; a protein
//! exchange through the bonds of its two vertices. `w` is in `k_BT` per
//! bonded protein pair (paper: 1).
//!
//! ```
//! use minicell_binding::{protein_bond_count, Binding};
//! use minicell_core::{builder, EnergyTerm};
//! let mut mesh = builder::dipyramid(3).unwrap();
//! mesh.set_protein(0, Some(1.0));
//! let j = mesh.neighbours(0)[0] as usize;
//! mesh.set_protein(j, Some(1.0));
//! assert_eq!(protein_bond_count(&mesh), 1);
//! assert_eq!(Binding::new(1.5).unwrap().total(&mesh), Some(-1.5));
//! ```
#![no_std]
#![deny(missing_docs)]

use minicell_core::{BondFlip, Delta, EnergyTerm, Mesh, ParamError, ProteinExchange, Requirements, VertexMove};

/// The binding term with strength `w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Binding {
    w: f64,
}

/// Number of bonds whose two endpoints both carry a protein.
pub fn protein_bond_count(mesh: &Mesh) -> usize {
    mesh.bonds()
        .iter()
        .filter(|b| mesh.is_protein(b[0] as usize) && mesh.is_protein(b[1] as usize))
        .count()
}

/// Number of protein neighbours of `v`, not counting `skip`.
#[inline]
fn protein_neighbours(mesh: &Mesh, v: usize, skip: usize) -> usize {
    mesh.neighbours(v)
        .iter()
        .filter(|&&j| j as usize != skip && mesh.is_protein(j as usize))
        .count()
}

impl Binding {
    /// A binding term with energy `w` per bonded protein pair (finite; a
    /// negative `w` makes proteins repel).
    pub fn new(w: f64) -> Result<Binding, ParamError> {
        if !w.is_finite() {
            return Err(ParamError {
                name: "binding_energy",
                value: w,
                allowed: "a finite number",
            });
        }
        Ok(Binding { w })
    }

    /// The binding energy `w`.
    pub fn w(&self) -> f64 {
        self.w
    }
}

impl EnergyTerm for Binding {
    fn name(&self) -> &'static str {
        "binding"
    }

    fn requirements(&self) -> Requirements {
        Requirements::NONE
    }

    #[inline]
    fn vertex_move(&self, _mesh: &Mesh, _mv: &VertexMove<'_>) -> Delta {
        Delta::ZERO
    }

    #[inline]
    fn bond_flip(&self, mesh: &Mesh, flip: &BondFlip<'_>) -> Delta {
        let pp = |b: [u32; 2]| (mesh.is_protein(b[0] as usize) && mesh.is_protein(b[1] as usize)) as i32;
        let change = pp(flip.new) - pp(flip.old);
        Delta::energy(-self.w * change as f64)
    }

    fn protein_exchange(&self, mesh: &Mesh, ex: &ProteinExchange) -> Delta {
        // `from` loses its protein bonds (its partner `to` is bare), `to`
        // gains bonds to its protein neighbours other than `from`.
        let lost = protein_neighbours(mesh, ex.from, ex.to);
        let gained = protein_neighbours(mesh, ex.to, ex.from);
        Delta::energy(-self.w * (gained as f64 - lost as f64))
    }

    fn total(&self, mesh: &Mesh) -> Option<f64> {
        Some(-self.w * protein_bond_count(mesh) as f64)
    }
}
