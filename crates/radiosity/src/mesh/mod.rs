//! Meshing: cuts every surface into elements no larger than its target size.
//!
//! Convex quadrilaterals become a bilinear grid of convex quads; every other polygon is
//! triangulated (ear clipping) and each triangle is cut into a regular lattice of k² triangles,
//! with one k for the whole polygon so that neighbouring triangles share their edge vertices.
//! Elements of one surface share vertices, so the display has no cracks. Each element is stored
//! as four corners (a triangle repeats its last corner), which gives every element the same
//! bilinear parameterisation P(s, t) over the unit square (for a triangle: Duffy's collapsed
//! square).

pub mod adaptive;

use crate::budget::{show_count, Budget};
use crate::error::{Error, Result};
use crate::geometry::polygon::{bilinear, is_convex, polygon_area, triangulate};
use crate::modeling::Surfaces;
use crate::scene::Material;
use glam::DVec3;
use std::collections::HashMap;

/// Elements in structure-of-arrays form.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Elements {
    /// Number of colour bands.
    pub bands: usize,
    /// Shared vertex positions (shared within a surface only).
    pub vertices: Vec<DVec3>,
    /// Four corner indices per element, counter-clockwise seen from the front; a triangle
    /// repeats its third corner.
    pub corners: Vec<[u32; 4]>,
    /// Area of each element.
    pub area: Vec<f64>,
    /// Unit normal of each element (the normal of its surface).
    pub normal: Vec<DVec3>,
    /// Area centroid of each element.
    pub centroid: Vec<DVec3>,
    /// Surface (index into [`Surfaces::surfaces`]) of each element.
    pub surface: Vec<u32>,
    /// Geometric polygon id of each element (for visibility self-hit exclusion).
    pub geometry: Vec<u32>,
    /// ρ per element and band, element-major (`i * bands + b`).
    pub reflectance: Vec<f64>,
    /// E per element and band, element-major: the light the element emits by itself.
    pub emission: Vec<f64>,
    /// The irradiance from the scene's photometric luminaires per element and band
    /// ([`crate::photometry::luminaire::first_shot`]); empty when there are none. The solvers
    /// take E + ρ × it as the element's own light ([`Elements::source`]).
    pub first_shot: Vec<f64>,
    /// First element of each surface, and one past the last (length surfaces + 1).
    pub surface_start: Vec<u32>,
    /// Hanging vertices of adaptive or hierarchical meshes: `[v, a, b]` says that vertex v lies
    /// at the midpoint of the edge from a to b of a larger element (a T-junction). Listed from
    /// the coarsest edge down, so that the display sets each one from values already final.
    pub hanging: Vec<[u32; 3]>,
}

impl Elements {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.area.len()
    }

    /// Whether there are no elements.
    pub fn is_empty(&self) -> bool {
        self.area.is_empty()
    }

    /// E + ρ × the luminaires' irradiance per element and band: the light an element sends
    /// out before any interreflection, which every dense solver starts from (just E when the
    /// scene has no photometric luminaire).
    pub fn source(&self) -> std::borrow::Cow<'_, [f64]> {
        if self.first_shot.len() != self.emission.len() {
            return std::borrow::Cow::Borrowed(&self.emission);
        }
        let s = self
            .emission
            .iter()
            .zip(&self.reflectance)
            .zip(&self.first_shot)
            .map(|((e, r), h)| e + r * h)
            .collect();
        std::borrow::Cow::Owned(s)
    }

    /// Whether element `i` is a triangle (its last two corners coincide).
    pub fn is_triangle(&self, i: usize) -> bool {
        self.corners[i][2] == self.corners[i][3]
    }

    /// Corner positions of element `i` (a triangle repeats its third corner).
    pub fn quad(&self, i: usize) -> [DVec3; 4] {
        let c = self.corners[i];
        [
            self.vertices[c[0] as usize],
            self.vertices[c[1] as usize],
            self.vertices[c[2] as usize],
            self.vertices[c[3] as usize],
        ]
    }

    /// The element's polygon (3 or 4 distinct corners).
    pub fn polygon(&self, i: usize) -> Vec<DVec3> {
        let q = self.quad(i);
        if self.is_triangle(i) {
            q[..3].to_vec()
        } else {
            q.to_vec()
        }
    }

    /// Triangles of the elements `keep` accepts (a quad gives two), each tagged by `tag`, and
    /// the element of each triangle: the soup a BVH over elements is built from.
    pub fn triangles(
        &self,
        keep: impl Fn(usize) -> bool,
        tag: impl Fn(usize) -> u32,
    ) -> (Vec<[DVec3; 3]>, Vec<u32>, Vec<u32>) {
        let mut tris = Vec::with_capacity(2 * self.len());
        let mut tags = Vec::with_capacity(2 * self.len());
        let mut element = Vec::with_capacity(2 * self.len());
        for i in (0..self.len()).filter(|&i| keep(i)) {
            let q = self.quad(i);
            let halves: &[[DVec3; 3]] = if self.is_triangle(i) {
                &[[q[0], q[1], q[2]]]
            } else {
                &[[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
            };
            for t in halves {
                tris.push(*t);
                tags.push(tag(i));
                element.push(i as u32);
            }
        }
        (tris, tags, element)
    }

    /// Largest edge length of element `i`.
    pub fn size(&self, i: usize) -> f64 {
        let p = self.polygon(i);
        (0..p.len())
            .map(|k| (p[(k + 1) % p.len()] - p[k]).length())
            .fold(0.0, f64::max)
    }
}

/// Cuts every surface into elements no larger than its element size, each with its material's
/// reflectance and emission (`bands` values each).
pub fn discretize(surfaces: &Surfaces, materials: &[Material], bands: usize) -> Result<Elements> {
    check_count(surfaces, bands, &Budget::machine())?;
    let mut el = Elements {
        bands,
        ..Default::default()
    };
    el.surface_start.push(0);
    for (si, surf) in surfaces.surfaces.iter().enumerate() {
        // Step: choose the pattern and lay vertices and cells on the surface
        let size = surf.element_size;
        if !(size > 0.0 && size.is_finite()) {
            return Err(Error::Object {
                object: surfaces.objects[surf.object].clone(),
                message: format!("element size {size} is not a positive number"),
                hint: "set meshing.element_size or the object's element_size to a positive length".into(),
            });
        }
        let base = el.vertices.len() as u32;
        let (verts, cells) = if surf.polygon.len() == 4 && is_convex(&surf.polygon) {
            grid_quad(&surf.polygon, size)
        } else {
            let Some(tris) = triangulate(&surf.polygon) else {
                return Err(Error::Object {
                    object: surfaces.objects[surf.object].clone(),
                    message: "a polygon could not be triangulated (it may intersect itself)".into(),
                    hint: "make sure the polygon's edges do not cross".into(),
                });
            };
            lattice_triangles(&surf.polygon, &tris, size)
        };
        el.vertices.extend(verts);
        // Step: per-element attributes
        let mat = &materials[surf.material];
        for c in cells {
            let c = [c[0] + base, c[1] + base, c[2] + base, c[3] + base];
            el.corners.push(c);
            let i = el.corners.len() - 1;
            let poly = el.polygon(i);
            let area = polygon_area(&poly);
            el.area.push(area);
            el.normal
                .push(crate::geometry::polygon::unit_normal(&poly).unwrap_or(surf.normal));
            el.centroid.push(crate::geometry::polygon::area_centroid(&poly));
            el.surface.push(si as u32);
            el.geometry.push(surf.geometry);
            el.reflectance.extend_from_slice(&mat.reflectance);
            el.emission.extend_from_slice(&mat.emission);
        }
        el.surface_start.push(el.corners.len() as u32);
    }
    Ok(el)
}

/// Bytes an element holds once meshed, with `bands` colour bands: its corners, area, normal,
/// centroid, surface and polygon ids, reflectance and emission, and about one shared vertex.
pub fn element_bytes(bands: usize) -> f64 {
    (16 + 8 + 24 + 24 + 4 + 4 + 16 * bands + 24) as f64
}

/// The number of elements [`discretize`] would make, without making them (in f64: an
/// estimate that cannot overflow, at most a few times too high for a polygon whose
/// triangulation has shorter edges than its longest diagonal).
pub fn estimate_count(surfaces: &Surfaces) -> f64 {
    surfaces
        .surfaces
        .iter()
        .map(|s| surface_estimate(&s.polygon, s.element_size))
        .sum()
}

/// The elements [`discretize`] makes of polygon `q` at element size `size`: a convex quad's
/// grid, or k² per triangle for k the longest edge a triangle of it may have over the size.
fn surface_estimate(q: &[DVec3], size: f64) -> f64 {
    if !(size > 0.0 && size.is_finite()) {
        return 0.0;
    }
    let steps = |len: f64| (len / size).ceil().max(1.0);
    if q.len() == 4 && is_convex(q) {
        let nu = steps((q[1] - q[0]).length().max((q[2] - q[3]).length()));
        let nv = steps((q[3] - q[0]).length().max((q[2] - q[1]).length()));
        nu * nv
    } else {
        let k = steps(longest_chord(q));
        q.len().saturating_sub(2) as f64 * k * k
    }
}

/// The longest segment between two vertices of `q` (every edge of a triangulation is one), or
/// for many vertices the diagonal of their bounding box (at least as long).
fn longest_chord(q: &[DVec3]) -> f64 {
    if q.len() <= 256 {
        let mut best = 0.0f64;
        for (i, a) in q.iter().enumerate() {
            for b in &q[i + 1..] {
                best = best.max((*b - *a).length());
            }
        }
        best
    } else {
        let lo = q.iter().fold(DVec3::INFINITY, |m, p| m.min(*p));
        let hi = q.iter().fold(DVec3::NEG_INFINITY, |m, p| m.max(*p));
        (hi - lo).length()
    }
}

/// Refuses, before anything is allocated, a mesh over `u32::MAX` elements (its indices) or
/// over `budget`: names the object whose surfaces make the most elements, and the count.
pub fn check_count(surfaces: &Surfaces, bands: usize, budget: &Budget) -> Result<()> {
    let counts: Vec<f64> = surfaces
        .surfaces
        .iter()
        .map(|s| surface_estimate(&s.polygon, s.element_size))
        .collect();
    let total: f64 = counts.iter().sum();
    let bytes = total * element_bytes(bands);
    if total <= u32::MAX as f64 && bytes <= budget.bytes() {
        return Ok(());
    }
    // the object with the most elements is the one to change
    let mut per_object = vec![0.0f64; surfaces.objects.len()];
    for (s, c) in surfaces.surfaces.iter().zip(&counts) {
        per_object[s.object] += c;
    }
    let (worst, most) = per_object
        .iter()
        .enumerate()
        .fold((0, -1.0), |b, (i, &c)| if c > b.1 { (i, c) } else { b });
    let object = surfaces.objects.get(worst).map(String::as_str);
    let what = || {
        format!(
            "meshing into about {} elements ({} of them this object's)",
            show_count(total),
            show_count(most)
        )
    };
    let hint = "use a larger element_size (elements fall as its square), for this object or in meshing.element_size";
    if total > u32::MAX as f64 {
        return Err(Error::Object {
            object: object.unwrap_or("?").to_string(),
            message: format!("{}: more than the {} elements a mesh can hold", what(), u32::MAX),
            hint: hint.into(),
        });
    }
    budget.check(bytes, object, what, hint)
}

/// One element to be: a convex quad, or a triangle (its last corner repeats the third).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Index into [`Surfaces::surfaces`].
    pub surface: u32,
    pub quad: [DVec3; 4],
    pub triangle: bool,
}

/// Elements from cells grouped by surface (in increasing surface order), as left by adaptive or
/// hierarchical subdivision: vertices at the same place on one surface are shared, and the
/// vertices that lie at the midpoint of a larger cell's edge are listed as hanging.
pub fn from_cells(surfaces: &Surfaces, materials: &[Material], bands: usize, cells: &[Cell]) -> Result<Elements> {
    let mut el = Elements {
        bands,
        ..Default::default()
    };
    el.surface_start.push(0);
    let quantum = 1e-9 * surfaces.diagonal.max(1e-300);
    let key = |p: DVec3| -> [i64; 3] {
        [
            (p.x / quantum).round() as i64,
            (p.y / quantum).round() as i64,
            (p.z / quantum).round() as i64,
        ]
    };
    let mut start = 0;
    for si in 0..surfaces.surfaces.len() as u32 {
        let end = start + cells[start..].iter().take_while(|c| c.surface == si).count();
        let group = &cells[start..end];
        start = end;
        let surf = &surfaces.surfaces[si as usize];
        let mat = &materials[surf.material];
        // Step: shared vertices of this surface
        let mut ids: HashMap<[i64; 3], u32> = HashMap::with_capacity(group.len() * 2);
        let mut vid = |p: DVec3, verts: &mut Vec<DVec3>| -> u32 {
            *ids.entry(key(p)).or_insert_with(|| {
                verts.push(p);
                verts.len() as u32 - 1
            })
        };
        let first = el.corners.len();
        for c in group {
            let n = if c.triangle { 3 } else { 4 };
            let mut corner = [0u32; 4];
            for k in 0..n {
                corner[k] = vid(c.quad[k], &mut el.vertices);
            }
            if c.triangle {
                corner[3] = corner[2];
            }
            el.corners.push(corner);
            let i = el.corners.len() - 1;
            let poly = el.polygon(i);
            el.area.push(polygon_area(&poly));
            el.normal
                .push(crate::geometry::polygon::unit_normal(&poly).unwrap_or(surf.normal));
            el.centroid.push(crate::geometry::polygon::area_centroid(&poly));
            el.surface.push(si);
            el.geometry.push(surf.geometry);
            el.reflectance.extend_from_slice(&mat.reflectance);
            el.emission.extend_from_slice(&mat.emission);
        }
        // Step: hanging vertices, from the largest cells' edges down
        let mut order: Vec<usize> = (first..el.corners.len()).collect();
        order.sort_by(|&a, &b| el.area[b].total_cmp(&el.area[a]).then(a.cmp(&b)));
        let mut seen = std::collections::HashSet::new();
        for i in order {
            let n = if el.is_triangle(i) { 3 } else { 4 };
            let c = el.corners[i];
            for k in 0..n {
                let (a, b) = (c[k], c[(k + 1) % n]);
                hanging_on_edge(&el.vertices, &ids, &key, a, b, 0, &mut seen, &mut el.hanging);
            }
        }
        el.surface_start.push(el.corners.len() as u32);
    }
    if start != cells.len() {
        return Err(Error::Invalid {
            message: "cells are not grouped by surface in increasing order".into(),
            hint: "this is a bug in the caller of mesh::from_cells".into(),
        });
    }
    Ok(el)
}

#[allow(clippy::too_many_arguments)]
fn hanging_on_edge(
    verts: &[DVec3],
    ids: &HashMap<[i64; 3], u32>,
    key: &impl Fn(DVec3) -> [i64; 3],
    a: u32,
    b: u32,
    depth: u32,
    seen: &mut std::collections::HashSet<u32>,
    out: &mut Vec<[u32; 3]>,
) {
    if depth > 30 {
        return;
    }
    let m = (verts[a as usize] + verts[b as usize]) * 0.5;
    if let Some(&h) = ids.get(&key(m)) {
        if h != a && h != b && seen.insert(h) {
            out.push([h, a, b]);
            hanging_on_edge(verts, ids, key, a, h, depth + 1, seen, out);
            hanging_on_edge(verts, ids, key, h, b, depth + 1, seen, out);
        }
    }
}

/// Bilinear grid over a convex quad: cells no longer than `size` along either direction.
fn grid_quad(q: &[DVec3], size: f64) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let nu = (((q[1] - q[0]).length().max((q[2] - q[3]).length())) / size)
        .ceil()
        .max(1.0) as usize;
    let nv = (((q[3] - q[0]).length().max((q[2] - q[1]).length())) / size)
        .ceil()
        .max(1.0) as usize;
    let quad = [q[0], q[1], q[2], q[3]];
    let mut verts = Vec::with_capacity((nu + 1) * (nv + 1));
    for j in 0..=nv {
        for i in 0..=nu {
            verts.push(bilinear(&quad, i as f64 / nu as f64, j as f64 / nv as f64).0);
        }
    }
    let id = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
    let mut cells = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            cells.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (verts, cells)
}

/// Regular k-lattice in every triangle of a triangulation, vertices shared along shared edges.
fn lattice_triangles(poly: &[DVec3], tris: &[[usize; 3]], size: f64) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let longest = tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| (poly[t[(k + 1) % 3]] - poly[t[k]]).length()))
        .fold(0.0, f64::max);
    let k = (longest / size).ceil().max(1.0) as u32;
    let mut verts = Vec::new();
    let mut ids: HashMap<Vec<(u32, u32)>, u32> = HashMap::new();
    let mut cells = Vec::new();
    for t in tris {
        // Step: one id per lattice point, keyed by its integer barycentric weights on polygon vertices
        let mut point = |i: u32, j: u32| -> u32 {
            let w = [(t[0] as u32, k - i - j), (t[1] as u32, i), (t[2] as u32, j)];
            let mut key: Vec<(u32, u32)> = w.iter().copied().filter(|x| x.1 > 0).collect();
            key.sort_unstable();
            *ids.entry(key).or_insert_with(|| {
                let p = poly[t[0]] * ((k - i - j) as f64 / k as f64)
                    + poly[t[1]] * (i as f64 / k as f64)
                    + poly[t[2]] * (j as f64 / k as f64);
                verts.push(p);
                verts.len() as u32 - 1
            })
        };
        for j in 0..k {
            for i in 0..k - j {
                let a = point(i, j);
                let b = point(i + 1, j);
                let c = point(i, j + 1);
                cells.push([a, b, c, c]);
                if i + j + 1 < k {
                    let d = point(i + 1, j + 1);
                    cells.push([b, d, c, c]);
                }
            }
        }
    }
    (verts, cells)
}

/// Area-weighted average of element values at each vertex, per band: the display values.
/// `weight` gives each element's weight factor (its exposed fraction); elements of weight 0
/// count only where no other element touches the vertex.
pub fn vertex_values(el: &Elements, values: &[f64], weight: &[f64]) -> Vec<f64> {
    let mut v = vertex_means(el, values, weight);
    // T-junctions: a hanging vertex takes the value the larger element interpolates there, so
    // that the display is continuous across the junction (no cracks)
    let bands = el.bands;
    for &[h, a, b] in &el.hanging {
        for k in 0..bands {
            v[h as usize * bands + k] = 0.5 * (v[a as usize * bands + k] + v[b as usize * bands + k]);
        }
    }
    v
}

fn vertex_means(el: &Elements, values: &[f64], weight: &[f64]) -> Vec<f64> {
    let bands = el.bands;
    let nv = el.vertices.len();
    let mut sum = vec![0.0; nv * bands];
    let mut wsum = vec![0.0; nv];
    let mut fallback = vec![0.0; nv * bands];
    let mut fcount = vec![0.0; nv];
    for i in 0..el.len() {
        let c = el.corners[i];
        let n = if el.is_triangle(i) { 3 } else { 4 };
        let w = el.area[i] * weight[i];
        for &v in &c[..n] {
            let v = v as usize;
            wsum[v] += w;
            fcount[v] += 1.0;
            for b in 0..bands {
                sum[v * bands + b] += w * values[i * bands + b];
                fallback[v * bands + b] += values[i * bands + b];
            }
        }
    }
    for v in 0..nv {
        for b in 0..bands {
            sum[v * bands + b] = if wsum[v] > 0.0 {
                sum[v * bands + b] / wsum[v]
            } else if fcount[v] > 0.0 {
                fallback[v * bands + b] / fcount[v]
            } else {
                0.0
            };
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_sizes_and_sharing() {
        let q = [
            DVec3::ZERO,
            DVec3::new(10.0, 0.0, 0.0),
            DVec3::new(10.0, 5.0, 0.0),
            DVec3::new(0.0, 5.0, 0.0),
        ];
        let (v, c) = grid_quad(&q, 2.0);
        assert_eq!(c.len(), 5 * 3);
        assert_eq!(v.len(), 6 * 4);
    }

    #[test]
    fn lattice_shares_edges() {
        let poly = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
        ];
        let tris = triangulate(&poly).unwrap();
        let (v, c) = lattice_triangles(&poly, &tris, 0.5);
        let total: f64 = c
            .iter()
            .map(|c| polygon_area(&[v[c[0] as usize], v[c[1] as usize], v[c[2] as usize]]))
            .sum();
        assert!((total - 3.0).abs() < 1e-9);
        // every interior edge is used by exactly two cells: count edge uses
        let mut uses: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &c {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(uses.values().all(|&u| u == 1 || u == 2));
        // no duplicate positions
        for i in 0..v.len() {
            for j in i + 1..v.len() {
                assert!((v[i] - v[j]).length() > 1e-9);
            }
        }
    }
}
