//! What the local pass gathers once, before the shading points: the far radiance of each vertex
//! from every element it sees (visibility by rays), and the cells of the near elements that a
//! shadow's edge crosses (their reflected direct light). The formulas are in the parent
//! module's doc.

use super::{corners_of, LocalPass, LocalScratch, VertexPass, CELLS, MIN_OPEN, VARIES};
use crate::formfactor::analytic::point_to_polygon;
use crate::geometry::polygon::bilinear;
use crate::geometry::Bvh;
use crate::mesh::Elements;
use crate::render::corner_weights;
use crate::render::direct::{DirectLight, Scratch};
use glam::DVec3;
use rayon::prelude::*;

/// Where the far light's gather aims its visibility rays on an element (bilinear parameters: the
/// centres of its four quarters).
const VISIBILITY: [(f64, f64); 4] = [(0.25, 0.25), (0.75, 0.25), (0.75, 0.75), (0.25, 0.75)];

/// The share of the rays from x (normal n, on surface `own`) to the centres of element j's
/// quarters ([`VISIBILITY`]) in front of x's tangent plane that reach them (the closed form
/// already leaves out the part of j behind that plane); 1 where no centre is in front.
pub(super) fn visible_share(bvh: &Bvh, (x, n): (DVec3, DVec3), el: &Elements, j: usize, own: u32, eps: f64) -> f64 {
    let qj = el.quad(j);
    let ignore = [own, el.surface[j]];
    let (mut aimed, mut seen) = (0, 0);
    for &(s, t) in &VISIBILITY {
        let to = bilinear(&qj, s, t).0 + el.normal[j] * eps - x;
        if to.dot(n) <= 0.0 {
            continue;
        }
        aimed += 1;
        let d = to.length();
        if !bvh.occluded(x, to / d, 0.0, d * (1.0 - 1e-9), &ignore) {
            seen += 1;
        }
    }
    if aimed == 0 {
        1.0
    } else {
        seen as f64 / aimed as f64
    }
}

/// The factor below which the far light's gather takes an element as seen or hidden by one ray
/// to its centre (a thousandth of the view: its error is a part of that), above it by four.
const ONE_RAY_BELOW: f64 = 1e-3;

/// The most vertex–element pairs the far light is gathered over ([`gather_far`]); above it, the
/// vertices with near elements only, and above it again, none (the estimate of the module doc).
pub const GATHER_PAIRS: u64 = 8_000_000;

/// The far radiance of each vertex by gathering (the module doc's L_far): Σ R_j F(v → j) V(v, j)
/// over the elements j that are neither near v nor on v's own surface, F in closed form from a
/// point a ten-thousandth of the way from v into its elements, V the share of four rays to the
/// centres of j's quarters that reach them (one ray to its centre where F is below
/// [`ONE_RAY_BELOW`]), divided by the share of the view that v's near elements leave open.
/// This replaces the estimate's even far light, and the element means at a free edge, which
/// miss the falloff towards it. Vertices inside closed objects and hanging vertices keep
/// theirs. Done for every vertex when vertices × elements is at most [`GATHER_PAIRS`], else for
/// the vertices with near elements when that fits, else for none.
pub(super) fn gather_far(el: &Elements, reflected: &[f64], per_vertex: &mut [VertexPass], bvh: &Bvh, eps: f64) {
    let bands = el.bands;
    let m = el.len() as u64;
    let all = per_vertex.len() as u64 * m <= GATHER_PAIRS;
    let with_near = per_vertex.iter().filter(|p| !p.near.is_empty()).count() as u64 * m <= GATHER_PAIRS;
    if !all && !with_near {
        return;
    }
    let reflects: Vec<bool> = (0..el.len())
        .map(|j| reflected[j * bands..(j + 1) * bands].iter().any(|&r| r > 0.0))
        .collect();
    per_vertex.par_iter_mut().for_each(|p| {
        let Some((x, e0)) = p.probe else {
            return;
        };
        if p.buried || (!all && p.near.is_empty()) {
            return;
        }
        let (n, surface) = (el.normal[e0], el.surface[e0]);
        let (mut far, mut share) = ([0.0; 8], 0.0);
        for j in 0..el.len() {
            if el.surface[j] == surface {
                continue;
            }
            let near = p
                .near
                .binary_search_by_key(&(j as u32), |&(i, _)| i)
                .ok()
                .map(|i| p.near[i].1);
            if near.is_none() && !reflects[j] {
                continue;
            }
            let qj = el.quad(j);
            let f = point_to_polygon(x, n, &qj[..corners_of(el, j)], el.normal[j]);
            if f <= 0.0 {
                continue;
            }
            if let Some(seen) = near {
                share += f * seen;
                continue;
            }
            // a small factor's share of the light takes one ray to the centre, a larger one four
            let seen = if f < ONE_RAY_BELOW {
                let to = el.centroid[j] + el.normal[j] * eps - x;
                let d = to.length();
                f64::from(u8::from(
                    d > 0.0 && !bvh.occluded(x, to / d, 0.0, d * (1.0 - 1e-9), &[surface, el.surface[j]]),
                ))
            } else {
                visible_share(bvh, (x, n), el, j, surface, eps)
            };
            if seen == 0.0 {
                continue;
            }
            let f = f * seen;
            for b in 0..bands.min(8) {
                far[b] += reflected[j * bands + b] * f;
            }
        }
        let open = (1.0 - share).max(MIN_OPEN);
        for b in 0..bands.min(8) {
            p.far[b] = far[b] / open;
        }
    });
}

/// The direct irradiance (three bands) at the centre of each of element j's CELLS² cells, cell
/// (a, b) at a·CELLS + b: what [`cut_cells`] takes, once for both of its passes.
pub(super) fn cell_direct(
    el: &Elements,
    j: usize,
    light: &DirectLight,
    eps: f64,
    scratch: &mut Scratch,
) -> [[f64; 3]; CELLS * CELLS] {
    let (q, n) = (el.quad(j), el.normal[j]);
    let k = CELLS as f64;
    let mut out = [[0.0; 3]; CELLS * CELLS];
    for a in 0..CELLS {
        for b in 0..CELLS {
            let (x, _) = bilinear(&q, (a as f64 + 0.5) / k, (b as f64 + 0.5) / k);
            out[a * CELLS + b] = light.irradiance(x + n * eps, n, el.geometry[j], el.surface[j], scratch);
        }
    }
    out
}

/// The cells of the near elements `near` (their direct light per cell in `direct`, in the same
/// order) as the pass keeps them: for each element `u32::MAX` or where its values start in the
/// second vector (CELLS² × bands, cell (a, b) at (a·CELLS + b)·bands). A cell's value is the
/// element's reflected light R with the reflected light at the cell's centre in place of the
/// element's mean, the mean kept (area-weighted, every value at least 0): ρ times the direct
/// light there, plus, given `pass`, the indirect light the pass gives there. An element whose
/// cells differ by less than [`VARIES`] of R (or that reflects nothing) is not cut.
pub(super) fn cut_cells(
    el: &Elements,
    near: &[usize],
    direct: &[[[f64; 3]; CELLS * CELLS]],
    reflected: &[f64],
    pass: Option<&LocalPass>,
    eps: f64,
) -> (Vec<u32>, Vec<f64>) {
    let cells: Vec<Option<Vec<f64>>> = near
        .par_iter()
        .zip(direct)
        .map_init(LocalScratch::default, |local, (&j, direct)| {
            one_element_cells(
                el,
                j,
                direct,
                &reflected[j * el.bands..(j + 1) * el.bands],
                pass,
                eps,
                local,
            )
        })
        .collect();
    let mut cell_at = vec![u32::MAX; el.len()];
    let mut values = Vec::new();
    for (&j, c) in near.iter().zip(cells) {
        if let Some(c) = c {
            cell_at[j] = values.len() as u32;
            values.extend(c);
        }
    }
    (cell_at, values)
}

/// The cells of one element for [`cut_cells`]; `r` is its R per band.
fn one_element_cells(
    el: &Elements,
    j: usize,
    direct: &[[f64; 3]; CELLS * CELLS],
    r: &[f64],
    pass: Option<&LocalPass>,
    eps: f64,
    local: &mut LocalScratch,
) -> Option<Vec<f64>> {
    let bands = el.bands;
    let rmax = r.iter().fold(0.0f64, |a, &b| a.max(b));
    if rmax <= 0.0 {
        return None;
    }
    let q = el.quad(j);
    let n = el.normal[j];
    let k = CELLS as f64;
    let mut value = vec![0.0; CELLS * CELLS * bands];
    let mut area = [0.0; CELLS * CELLS];
    for a in 0..CELLS {
        for b in 0..CELLS {
            let (x, jac) = bilinear(&q, (a as f64 + 0.5) / k, (b as f64 + 0.5) / k);
            area[a * CELLS + b] = jac;
            let mut h = direct[a * CELLS + b];
            if let Some(pass) = pass {
                let hi = pass.irradiance(el, &pass.far, (j, x + n * eps, n), &corner_weights(el, j, x), local);
                for c in 0..3 {
                    h[c] += hi[c];
                }
            }
            for c in 0..bands {
                value[(a * CELLS + b) * bands + c] = el.reflectance[j * bands + c] * h[c.min(2)];
            }
        }
    }
    let total: f64 = area.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let mut out = vec![0.0; CELLS * CELLS * bands];
    let mut varies = false;
    for c in 0..bands {
        let mean = (0..CELLS * CELLS).map(|i| area[i] * value[i * bands + c]).sum::<f64>() / total;
        for i in 0..CELLS * CELLS {
            let d = value[i * bands + c] - mean;
            varies |= d.abs() > VARIES * rmax;
            out[i * bands + c] = (r[c] + d).max(0.0);
        }
    }
    varies.then_some(out)
}
