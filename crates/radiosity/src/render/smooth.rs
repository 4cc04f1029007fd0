//! Smooth shading of curved objects: the element vertices at one position on one object whose
//! surfaces meet at less than the crease angle share one shading normal and one value, so a
//! tessellated sphere shows neither facets nor seams.
//!
//! The mesher shares vertices within a planar surface only, and a generated or imported curved
//! object is many planar surfaces (its triangles): without this pass each facet is interpolated
//! on its own, with its own normal. Here, for every element vertex v of surface normal n_v, the
//! *neighbours* of v are the vertices at the same position (to within 1e-9 of the scene's
//! diagonal: a lattice point on a shared edge is computed by each facet from its own corners)
//! of the same object whose surface
//! normal is within the crease angle of n_v, v included. v's shading normal is the mean of their
//! surface normals weighted by the area of the elements at each, and a value at v (radiosity,
//! indirect irradiance) the mean of theirs with the same weights. The relation is symmetric, so
//! two sides of a crease never mix (each side keeps its own normal and value), and a fan of
//! gently turning facets does not chain across a sharp edge, as union-find grouping would.
//!
//! Departures and limits: a vertex inside a facet's edge (a lattice point of a subdivided
//! triangle, a T-junction of hierarchical leaves) has a partner only where the other facet has
//! a vertex at the same point; otherwise it keeps its facet's own values, which interpolation
//! makes continuous along the edge up to the lattice's resolution. The normals are the facets'
//! geometric ones, not a model file's stored normals.

use crate::geometry::polygon::polygon_area;
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use glam::DVec3;
use std::collections::HashMap;

/// The neighbours of every element vertex and the smooth shading normals.
#[derive(Debug, Clone, Default)]
pub struct Smoothing {
    /// `start[v]..start[v + 1]` index `members`: the vertices whose values v takes (v itself
    /// first); vertices with no partner have just themselves.
    start: Vec<u32>,
    members: Vec<u32>,
    /// Weight of each vertex: the area of its elements at it.
    weight: Vec<f64>,
    /// Whether any vertex has a partner (if not, every value stays as it is).
    any: bool,
    /// The shading normal at every corner of every surface polygon: `corner_start[s]..` for
    /// surface s, in the polygon's order.
    corner_start: Vec<u32>,
    corner_normal: Vec<DVec3>,
}

impl Smoothing {
    /// The neighbours of the vertices of `el` (on `surfaces`) for facets meeting at less than
    /// `crease_degrees`; 0 gives flat facets (no vertex has a partner).
    pub fn new(el: &Elements, surfaces: &Surfaces, crease_degrees: f64) -> Smoothing {
        let nv = el.vertices.len();
        let mut weight = vec![0.0; nv];
        let mut vnormal = vec![DVec3::ZERO; nv];
        let mut object = vec![u32::MAX; nv];
        for i in 0..el.len() {
            let n = if el.is_triangle(i) { 3 } else { 4 };
            let obj = surfaces.surfaces[el.surface[i] as usize].object as u32;
            for &v in &el.corners[i][..n] {
                let v = v as usize;
                weight[v] += el.area[i];
                vnormal[v] = el.normal[i];
                object[v] = obj;
            }
        }
        let cos_crease = crease_degrees.clamp(0.0, 180.0).to_radians().cos();
        let on = crease_degrees > 0.0;
        // positions equal to within a billionth of the scene: a lattice point on an edge that
        // two facets share is computed from each facet's own corners, in its own order
        let cell = 1e-9 * surfaces.diagonal.max(f64::MIN_POSITIVE);
        let key = |obj: u32, p: DVec3| {
            let p = p / cell;
            (obj, [p.x.round() as i64, p.y.round() as i64, p.z.round() as i64])
        };
        // Step: element vertices by (object, position), in index order within each key
        let mut at: HashMap<(u32, [i64; 3]), Vec<u32>> = HashMap::new();
        if on {
            for v in 0..nv {
                if object[v] != u32::MAX {
                    at.entry(key(object[v], el.vertices[v])).or_default().push(v as u32);
                }
            }
        }
        // Step: each vertex's neighbours (itself, then the partners within the crease angle)
        let mut start = Vec::with_capacity(nv + 1);
        let mut members = Vec::with_capacity(nv);
        let mut any = false;
        start.push(0u32);
        for v in 0..nv {
            members.push(v as u32);
            if on && object[v] != u32::MAX {
                for &u in &at[&key(object[v], el.vertices[v])] {
                    if u as usize != v && vnormal[u as usize].dot(vnormal[v]) >= cos_crease {
                        members.push(u);
                        any = true;
                    }
                }
            }
            start.push(members.len() as u32);
        }
        // Step: the shading normal at each polygon corner, from the polygons of the same object
        // that have a corner there and face within the crease angle (weighted by their area)
        let mut corners: HashMap<(u32, [i64; 3]), Vec<u32>> = HashMap::new();
        let area: Vec<f64> = surfaces.surfaces.iter().map(|s| polygon_area(&s.polygon)).collect();
        if on {
            for (si, s) in surfaces.surfaces.iter().enumerate() {
                for &p in &s.polygon {
                    corners.entry(key(s.object as u32, p)).or_default().push(si as u32);
                }
            }
        }
        let mut corner_start = Vec::with_capacity(surfaces.surfaces.len() + 1);
        let mut corner_normal = Vec::new();
        corner_start.push(0u32);
        for s in &surfaces.surfaces {
            for &p in &s.polygon {
                let mut sum = DVec3::ZERO;
                let mut found = false;
                if on {
                    let mut seen = Vec::new();
                    for &o in &corners[&key(s.object as u32, p)] {
                        let other = &surfaces.surfaces[o as usize];
                        if other.normal.dot(s.normal) >= cos_crease && !seen.contains(&o) {
                            seen.push(o);
                            sum += other.normal * area[o as usize];
                            found = true;
                        }
                    }
                }
                let n = sum.normalize_or_zero();
                corner_normal.push(if found && n != DVec3::ZERO { n } else { s.normal });
            }
            corner_start.push(corner_normal.len() as u32);
        }
        Smoothing {
            start,
            members,
            weight,
            any,
            corner_start,
            corner_normal,
        }
    }

    /// `values` (per vertex and band, `bands` per vertex) with each vertex given the weighted
    /// mean over its neighbours; then every hanging vertex of `el` takes the mean of its edge's
    /// ends again, so T-junctions stay closed.
    pub fn values(&self, el: &Elements, values: &[f64]) -> Vec<f64> {
        if !self.any {
            return values.to_vec();
        }
        let bands = el.bands;
        let mut out = vec![0.0; values.len()];
        for v in 0..self.start.len() - 1 {
            let m = &self.members[self.start[v] as usize..self.start[v + 1] as usize];
            let wsum: f64 = m.iter().map(|&u| self.weight[u as usize]).sum();
            for b in 0..bands {
                out[v * bands + b] = if m.len() == 1 || wsum <= 0.0 {
                    values[v * bands + b]
                } else {
                    m.iter()
                        .map(|&u| self.weight[u as usize] * values[u as usize * bands + b])
                        .sum::<f64>()
                        / wsum
                };
            }
        }
        for &[h, a, b] in &el.hanging {
            for k in 0..bands {
                out[h as usize * bands + k] = 0.5 * (out[a as usize * bands + k] + out[b as usize * bands + k]);
            }
        }
        out
    }

    /// The shading normal at point `p` of element `e`: the corner normals of its surface
    /// polygon interpolated by mean value coordinates (Floater 2003; barycentric on a
    /// triangle); the element's own normal where they cancel.
    pub fn shading_normal(&self, el: &Elements, surfaces: &Surfaces, e: usize, p: DVec3) -> DVec3 {
        let si = el.surface[e] as usize;
        let poly = &surfaces.surfaces[si].polygon;
        let normals = &self.corner_normal[self.corner_start[si] as usize..self.corner_start[si + 1] as usize];
        if !self.any || normals.iter().all(|&n| n == el.normal[e]) {
            return el.normal[e];
        }
        let n = mean_value_interpolate(poly, el.normal[e], normals, p).normalize_or_zero();
        if n == DVec3::ZERO {
            el.normal[e]
        } else {
            n
        }
    }
}

/// The values `at` the corners of the planar polygon `poly` (unit normal `normal`) interpolated
/// at `p` on it by mean value coordinates: w_i = (tan(α_{i−1}/2) + tan(α_i/2)) / |v_i − p|, α_i
/// the angle at p between v_i and v_{i+1}; exact at the corners and linear along the edges.
fn mean_value_interpolate(poly: &[DVec3], normal: DVec3, at: &[DVec3], p: DVec3) -> DVec3 {
    let m = poly.len();
    // the buffers live on the stack for the facets of tessellated surfaces (triangles, quads;
    // this runs at every camera sample on a curved facet), on the heap for larger polygons
    const STACK: usize = 8;
    let (mut d_stack, mut r_stack, mut t_stack) = ([DVec3::ZERO; STACK], [0.0f64; STACK], [0.0f64; STACK]);
    let (mut d_heap, mut r_heap, mut t_heap) = (Vec::new(), Vec::new(), Vec::new());
    let (d, r, tan_half): (&mut [DVec3], &mut [f64], &mut [f64]) = if m <= STACK {
        (&mut d_stack[..m], &mut r_stack[..m], &mut t_stack[..m])
    } else {
        d_heap.resize(m, DVec3::ZERO);
        r_heap.resize(m, 0.0);
        t_heap.resize(m, 0.0);
        (&mut d_heap[..], &mut r_heap[..], &mut t_heap[..])
    };
    for i in 0..m {
        d[i] = poly[i] - p;
        r[i] = d[i].length();
    }
    let scale = r.iter().fold(0.0f64, |a, &b| a.max(b));
    // tan(α_i / 2) = |d_i × d_{i+1}| / (r_i r_{i+1} + d_i · d_{i+1}), signed by the normal
    for i in 0..m {
        let j = (i + 1) % m;
        if r[i] <= 1e-12 * scale {
            return at[i];
        }
        let den = r[i] * r[j] + d[i].dot(d[j]);
        let cross = d[i].cross(d[j]).dot(normal);
        if den <= 1e-12 * r[i] * r[j] {
            // p on the edge from v_i to v_{i+1}
            let t = r[i] / (r[i] + r[j]);
            return at[i] * (1.0 - t) + at[j] * t;
        }
        tan_half[i] = cross / den;
    }
    let mut sum = DVec3::ZERO;
    let mut wsum = 0.0;
    for i in 0..m {
        let w = (tan_half[(i + m - 1) % m] + tan_half[i]) / r[i];
        sum += at[i] * w;
        wsum += w;
    }
    if wsum.abs() > 0.0 {
        sum / wsum
    } else {
        at.iter().copied().sum::<DVec3>() / m as f64
    }
}
