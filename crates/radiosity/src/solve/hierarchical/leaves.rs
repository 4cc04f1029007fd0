//! The leaves of the hierarchy as elements (with the luminaires' first shot of each, as the dense
//! path's `Elements::first_shot`), with their exposed fractions and radiosity.

use super::tree::{collect_leaves, Tree};
use crate::error::Result;
use crate::mesh::{self, Cell, Elements};
use crate::modeling::Surfaces;
use crate::scene::Material;

/// The leaves as elements (their first shot included), their exposed fractions and their radiosity (element × band).
pub(super) fn leaf_solution(
    tree: &Tree,
    roots_el: &Elements,
    surfaces: &Surfaces,
    materials: &[Material],
    b: &[f64],
) -> Result<(Elements, Vec<f64>, Vec<f64>)> {
    let bands = tree.bands;
    let mut leaves: Vec<u32> = Vec::new();
    for r in 0..tree.roots.len() as u32 {
        collect_leaves(tree, r, &mut leaves);
    }
    let cells: Vec<Cell> = leaves
        .iter()
        .map(|&l| {
            let n = &tree.nodes[l as usize];
            Cell {
                surface: roots_el.surface[n.root as usize],
                quad: n.quad,
                triangle: n.triangle,
            }
        })
        .collect();
    let mut elements = mesh::from_cells(surfaces, materials, bands, &cells)?;
    if tree.lit.is_lit() {
        elements.first_shot = leaves
            .iter()
            .flat_map(|&l| std::iter::repeat_n(tree.lit.at(l as usize), bands))
            .collect();
    }
    let exposed: Vec<f64> = leaves.iter().map(|&l| tree.exposed[l as usize]).collect();
    let mut radiosity = Vec::with_capacity(leaves.len() * bands);
    for &l in &leaves {
        radiosity.extend_from_slice(&b[l as usize * bands..(l as usize + 1) * bands]);
    }
    Ok((elements, exposed, radiosity))
}

/// The values `v` (per node and band) of the leaves, in the order of [`leaf_solution`]'s
/// elements (none when `v` is empty).
pub(super) fn leaf_values(tree: &Tree, v: &[f64]) -> Vec<f64> {
    if v.is_empty() {
        return Vec::new();
    }
    let bands = tree.bands;
    let mut leaves: Vec<u32> = Vec::new();
    for r in 0..tree.roots.len() as u32 {
        collect_leaves(tree, r, &mut leaves);
    }
    let mut out = Vec::with_capacity(leaves.len() * bands);
    for &l in &leaves {
        out.extend_from_slice(&v[l as usize * bands..(l as usize + 1) * bands]);
    }
    out
}
