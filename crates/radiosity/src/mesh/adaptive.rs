//! Adaptive subdivision for the dense solvers (Cohen, Greenberg, Immel & Brock 1986's
//! "substructuring" in its simplest form): after a solve, elements across which the radiosity
//! changes fast — shadow edges, the corners of a room — are cut in four and the scene is solved
//! again. The cut leaves T-junctions where a cut element meets an uncut one; [`super::from_cells`]
//! lists their vertices as hanging and [`super::vertex_values`] gives them the value the larger
//! element interpolates there, so the display has no cracks.

use super::{vertex_values, Cell, Elements};

/// The elements as cells (for [`super::from_cells`]), in element order.
pub fn cells(el: &Elements) -> Vec<Cell> {
    (0..el.len())
        .map(|i| Cell {
            surface: el.surface[i],
            quad: el.quad(i),
            triangle: el.is_triangle(i),
        })
        .collect()
}

/// A cell cut in four: a quad at its bilinear midpoints, a triangle at its edge midpoints. The
/// children keep the parent's orientation.
pub fn split(c: &Cell) -> [Cell; 4] {
    let q = c.quad;
    let child = |quad: [glam::DVec3; 4], triangle: bool| Cell {
        surface: c.surface,
        quad,
        triangle,
    };
    if c.triangle {
        let (a, b, t) = (q[0], q[1], q[2]);
        let (ab, bc, ca) = ((a + b) * 0.5, (b + t) * 0.5, (t + a) * 0.5);
        [
            child([a, ab, ca, ca], true),
            child([ab, b, bc, bc], true),
            child([ca, bc, t, t], true),
            child([ab, bc, ca, ca], true),
        ]
    } else {
        let m01 = (q[0] + q[1]) * 0.5;
        let m12 = (q[1] + q[2]) * 0.5;
        let m23 = (q[2] + q[3]) * 0.5;
        let m30 = (q[3] + q[0]) * 0.5;
        let centre = (q[0] + q[1] + q[2] + q[3]) * 0.25;
        [
            child([q[0], m01, centre, m30], false),
            child([m01, q[1], m12, centre], false),
            child([centre, m12, q[2], m23], false),
            child([m30, centre, m23, q[3]], false),
        ]
    }
}

/// Which elements to cut: those with a corner whose reflected radiosity (B − E, the mean over
/// the bands) differs from the element's own by more than `threshold` times the larger of the
/// element's value and the mean over the scene (area-weighted). Elements with no exposed area
/// are never cut.
pub fn mark(el: &Elements, exposed: &[f64], display: &[f64], threshold: f64) -> Vec<bool> {
    let bands = el.bands;
    let n = el.len();
    // reflected radiosity per element and band, then its mean over the bands (interpolation to
    // the vertices is linear, so the vertex means follow from the per-band vertex values)
    let per_band: Vec<f64> = display
        .iter()
        .zip(&el.emission)
        .map(|(b, e)| (b - e).max(0.0))
        .collect();
    let band_mean = |v: &[f64], i: usize| v[i * bands..(i + 1) * bands].iter().sum::<f64>() / bands as f64;
    let reflected: Vec<f64> = (0..n).map(|i| band_mean(&per_band, i)).collect();
    let (mut sum, mut area) = (0.0, 0.0);
    for i in 0..n {
        let a = el.area[i] * exposed[i];
        sum += a * reflected[i];
        area += a;
    }
    let mean = if area > 0.0 { sum / area } else { 0.0 };
    let at_vertices = vertex_values(el, &per_band, exposed);
    let vertex: Vec<f64> = (0..el.vertices.len()).map(|v| band_mean(&at_vertices, v)).collect();
    (0..n)
        .map(|i| {
            if exposed[i] <= 0.0 {
                return false;
            }
            let corners = if el.is_triangle(i) { 3 } else { 4 };
            let scale = reflected[i].max(mean);
            scale > 0.0
                && el.corners[i][..corners]
                    .iter()
                    .any(|&v| (vertex[v as usize] - reflected[i]).abs() > threshold * scale)
        })
        .collect()
}

/// The cells after cutting the marked elements, and for each new cell the element it came
/// from (to start the next solve from the parent's radiosity).
pub fn refine(el: &Elements, marked: &[bool]) -> (Vec<Cell>, Vec<usize>) {
    let mut out = Vec::with_capacity(el.len() + 3 * marked.iter().filter(|m| **m).count());
    let mut parent = Vec::with_capacity(out.capacity());
    for (i, c) in cells(el).into_iter().enumerate() {
        if marked[i] {
            out.extend(split(&c));
            parent.extend([i; 4]);
        } else {
            out.push(c);
            parent.push(i);
        }
    }
    (out, parent)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::polygon::polygon_area;
    use glam::DVec3;

    fn area(c: &Cell) -> f64 {
        let n = if c.triangle { 3 } else { 4 };
        polygon_area(&c.quad[..n])
    }

    #[test]
    fn a_split_keeps_the_area_and_the_orientation() {
        let quad = Cell {
            surface: 0,
            quad: [
                DVec3::ZERO,
                DVec3::new(2.0, 0.0, 0.0),
                DVec3::new(2.5, 1.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
            ],
            triangle: false,
        };
        let tri = Cell {
            surface: 0,
            quad: [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Y],
            triangle: true,
        };
        for c in [quad, tri] {
            let kids = split(&c);
            let total: f64 = kids.iter().map(area).sum();
            assert!((total - area(&c)).abs() < 1e-12, "{total} vs {}", area(&c));
            let normal = |c: &Cell| crate::geometry::polygon::newell_normal(&c.quad[..if c.triangle { 3 } else { 4 }]);
            for k in &kids {
                assert!(normal(k).dot(normal(&c)) > 0.0, "a child flipped");
            }
        }
    }
}
