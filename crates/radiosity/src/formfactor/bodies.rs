//! Convex occluders: the scene's triangles grouped into bodies whose shadow from a point is one
//! convex polygon, so that exact visibility ([`super::clipped`]) cuts one shadow per body out of
//! the source instead of one per triangle.
//!
//! A body is a connected set of triangles (connected through vertices at bit-equal positions)
//! that is either
//! - a closed convex shell: every edge is used by exactly two of its triangles and every
//!   triangle's plane leaves all the body's vertices on one side (a box cut into cells, however
//!   fine), or
//! - a flat convex polygon: all its vertices in one plane and the triangles' areas summing to
//!   that of their convex hull (an obstruction quad of a .vs3 file, or a single rectangle).
//!
//! Its facets are the convex polygons of its coplanar triangles (a box has six, whatever its
//! cells). From a point x outside the body, a segment from x to a point of the source is blocked
//! exactly when it meets the convex solid the shell bounds, so the shadow is the convex hull of
//! the projected vertices of the facets clipped to the slab between x and the source (every
//! vertex of the clipped solid lies on a facet). Any subset of the body's triangles that holds
//! every triangle a segment of the pair can meet (the pair's occluder list) casts the same
//! shadow, which is why a body found through one of its triangles stands for all of them.
//!
//! Invariants: a body is found the same way whatever the thread count (one pass in triangle
//! order); the convexity test allows 1e-9 of the body's diagonal; a point x within that distance
//! of the body (on its surface, inside a closed shell, in a flat body's plane) is not outside
//! ([`Body::outside`]), and then the caller uses the body's triangles one by one (the room's own
//! shell, which passes as a convex body, is seen from inside: its triangles are always used so).
//!
//! A connected set that is neither (an L-shaped partition, a building whose walls and roof meet
//! the street's panels at shared vertices) is cut into flat convex pieces: its coplanar
//! triangles that share edges, merged while the union stays convex ([`flat_pieces`]); each
//! piece of two or more triangles is a flat body. A facade cut into panels is then one occluder,
//! not hundreds, so a city's pairs stay under the clip's occluder limit.
//!
//! Departures: vertices are joined only at bit-equal positions (a mesh whose neighbours differ
//! in the last bit is not one body: its triangles are then used one by one, exact but slower);
//! the flat pieces are greedy (not the fewest), and triangles that meet at a T-junction or only
//! at a vertex stay in separate pieces.

use super::visible::{signed_area, ConvexShape};
use glam::DVec3;
use std::collections::HashMap;

/// No body: the triangle is used on its own.
pub(super) const NO_BODY: u32 = u32::MAX;

/// One convex occluder.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    /// Its facets: convex polygons in space (the boundary of a closed shell, or the one polygon
    /// of a flat body).
    pub facets: Vec<Vec<DVec3>>,
    /// The facets' distinct vertices (the body's corners).
    pub corners: Vec<DVec3>,
    /// Outward facet planes (unit normal, offset) of a closed shell; of a flat body, its plane
    /// (either orientation).
    planes: Vec<(DVec3, f64)>,
    closed: bool,
    /// The distance below which a point counts as on the body.
    tol: f64,
    /// Bounding box.
    pub lo: DVec3,
    pub hi: DVec3,
    /// Its triangles (indices into the scene's triangles).
    pub tris: Vec<u32>,
}

impl Body {
    /// The body as [`ConvexShape`] for the clip.
    pub fn shape(&self) -> ConvexShape<'_> {
        ConvexShape {
            facets: &self.facets,
            corners: &self.corners,
        }
    }

    /// Whether x is farther than the tolerance outside the body (then its shadow is the hull).
    #[inline]
    pub fn outside(&self, x: DVec3) -> bool {
        if self.closed {
            self.planes.iter().any(|&(n, d)| n.dot(x) - d > self.tol)
        } else {
            let (n, d) = self.planes[0];
            (n.dot(x) - d).abs() > self.tol
        }
    }
}

/// The scene's convex bodies, and each triangle's body ([`NO_BODY`] where it has none).
#[derive(Debug, Clone, Default)]
pub(crate) struct Bodies {
    pub bodies: Vec<Body>,
    pub of_triangle: Vec<u32>,
}

impl Bodies {
    /// Groups `tris` into connected sets and keeps those that are convex bodies.
    pub fn find(tris: &[[DVec3; 3]]) -> Bodies {
        // Step: vertices by bit-equal position, triangles joined through them
        let key = |p: DVec3| p.to_array().map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
        let mut ids: HashMap<[u64; 3], u32> = HashMap::new();
        let mut points: Vec<DVec3> = Vec::new();
        let corners: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| {
                t.map(|p| {
                    *ids.entry(key(p)).or_insert_with(|| {
                        points.push(p);
                        points.len() as u32 - 1
                    })
                })
            })
            .collect();
        let mut parent: Vec<u32> = (0..points.len() as u32).collect();
        fn root(parent: &mut [u32], mut a: u32) -> u32 {
            while parent[a as usize] != a {
                let up = parent[parent[a as usize] as usize];
                parent[a as usize] = up;
                a = up;
            }
            a
        }
        for c in &corners {
            for k in 1..3 {
                let (a, b) = (root(&mut parent, c[0]), root(&mut parent, c[k]));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
        // Step: the sets in the order of their first triangle
        let mut set_of_root: HashMap<u32, usize> = HashMap::new();
        let mut sets: Vec<Vec<u32>> = Vec::new();
        for (t, c) in corners.iter().enumerate() {
            let r = root(&mut parent, c[0]);
            let s = *set_of_root.entry(r).or_insert_with(|| {
                sets.push(Vec::new());
                sets.len() - 1
            });
            sets[s].push(t as u32);
        }
        // Step: the convex ones
        let mut out = Bodies {
            bodies: Vec::new(),
            of_triangle: vec![NO_BODY; tris.len()],
        };
        let mut keep = |body: Body| {
            for &t in &body.tris {
                out.of_triangle[t as usize] = out.bodies.len() as u32;
            }
            out.bodies.push(body);
        };
        for set in sets {
            if let Some(body) = convex_body(tris, &corners, &points, &set) {
                keep(body);
                continue;
            }
            // Step: a set that is no convex body: its flat convex pieces
            for piece in flat_pieces(tris, &corners, &points, &set) {
                if let Some(body) = convex_body(tris, &corners, &points, &piece) {
                    keep(body);
                }
            }
        }
        out
    }
}

/// The most passes of [`flat_pieces`] over a plane's shared edges.
const MERGE_PASSES: usize = 16;

/// The triangles of `set` in flat convex pieces of two or more triangles: the coplanar triangles
/// (their planes equal within 1e-9 of the set's diagonal) that share edges are merged two pieces
/// at a time wherever the two together are convex (the convex hull of their hulls has the area
/// of the two), in passes over the edges in triangle order until a pass merges nothing (a
/// facade cut into panels becomes one rectangle, a street grid a few). Greedy: not the fewest
/// pieces, and pieces that only touch at a vertex or meet at a T-junction stay apart.
fn flat_pieces(tris: &[[DVec3; 3]], corners: &[[u32; 3]], points: &[DVec3], set: &[u32]) -> Vec<Vec<u32>> {
    let (lo, hi) = set
        .iter()
        .flat_map(|&t| tris[t as usize])
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), p| (l.min(p), h.max(p)));
    let tol = 1e-9 * (hi - lo).length();
    if tol <= 0.0 || !tol.is_finite() {
        return Vec::new();
    }
    // Step: planes (normal with its first non-zero component positive, and offset), each
    // triangle to the first plane it lies in
    let mut planes: Vec<(DVec3, f64)> = Vec::new();
    let mut by_plane: Vec<Vec<u32>> = Vec::new();
    // planes by their rounded normal and offset (a plane split by the rounding only merges less)
    let mut index: HashMap<[i64; 4], usize> = HashMap::new();
    for &t in set {
        let tri = &tris[t as usize];
        let mut n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize_or_zero();
        if n == DVec3::ZERO {
            continue;
        }
        let first = if n.x != 0.0 {
            n.x
        } else if n.y != 0.0 {
            n.y
        } else {
            n.z
        };
        if first < 0.0 {
            n = -n;
        }
        let d = n.dot(tri[0]);
        let key = [
            (n.x * 1e9).round() as i64,
            (n.y * 1e9).round() as i64,
            (n.z * 1e9).round() as i64,
            (d / (1e3 * tol)).round() as i64,
        ];
        let k = match index.get(&key) {
            Some(&k) if planes[k].0.dot(n) > 1.0 - 1e-12 && (planes[k].1 - d).abs() <= tol => k,
            _ => {
                planes.push((n, d));
                by_plane.push(Vec::new());
                index.insert(key, planes.len() - 1);
                planes.len() - 1
            }
        };
        by_plane[k].push(t);
    }
    let mut out = Vec::new();
    for (group, &(n, _)) in by_plane.iter().zip(&planes) {
        if group.len() < 2 {
            continue;
        }
        // Step: each triangle a piece: its 2D hull and area; the edges shared in the plane
        let (u, v) = crate::geometry::polygon::plane_basis(n);
        let flat = |p: u32| [points[p as usize].dot(u), points[p as usize].dot(v)];
        let mut hull: Vec<Vec<[f64; 2]>> = group.iter().map(|&t| corners[t as usize].map(flat).to_vec()).collect();
        let mut area: Vec<f64> = hull.iter().map(|h| signed_area(h).abs()).collect();
        let mut parent: Vec<usize> = (0..group.len()).collect();
        let mut edges: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (k, &t) in group.iter().enumerate() {
            let c = corners[t as usize];
            for e in 0..3 {
                let (a, b) = (c[e], c[(e + 1) % 3]);
                edges.entry((a.min(b), a.max(b))).or_default().push(k);
            }
        }
        let mut shared: Vec<(usize, usize)> = edges
            .into_values()
            .filter(|ks| ks.len() == 2)
            .map(|ks| (ks[0], ks[1]))
            .collect();
        shared.sort_unstable();
        fn root(parent: &mut [usize], mut a: usize) -> usize {
            while parent[a] != a {
                parent[a] = parent[parent[a]];
                a = parent[a];
            }
            a
        }
        // Step: merge across shared edges where the union stays convex
        let mut order = Vec::new();
        for _ in 0..MERGE_PASSES {
            let mut merged = false;
            for &(a, b) in &shared {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                if ra == rb {
                    continue;
                }
                let pts: Vec<[f64; 2]> = hull[ra].iter().chain(&hull[rb]).copied().collect();
                convex_hull_2d(&pts, &mut order);
                let joined: Vec<[f64; 2]> = order.iter().map(|&k| pts[k]).collect();
                let sum = area[ra] + area[rb];
                if (signed_area(&joined).abs() - sum).abs() <= 1e-9 * sum {
                    let (keep, gone) = (ra.min(rb), ra.max(rb));
                    parent[gone] = keep;
                    hull[keep] = joined;
                    area[keep] = sum;
                    hull[gone] = Vec::new();
                    merged = true;
                }
            }
            if !merged {
                break;
            }
        }
        // Step: the pieces of two or more triangles, in the order of their first triangle
        let mut piece_of: HashMap<usize, usize> = HashMap::new();
        let mut pieces: Vec<Vec<u32>> = Vec::new();
        for (k, &t) in group.iter().enumerate() {
            let r = root(&mut parent, k);
            let p = *piece_of.entry(r).or_insert_with(|| {
                pieces.push(Vec::new());
                pieces.len() - 1
            });
            pieces[p].push(t);
        }
        out.extend(pieces.into_iter().filter(|p| p.len() >= 2));
    }
    out
}

/// The body of the connected triangles `set`, if it is a closed convex shell or a flat convex
/// polygon.
fn convex_body(tris: &[[DVec3; 3]], corners: &[[u32; 3]], points: &[DVec3], set: &[u32]) -> Option<Body> {
    let mut verts: Vec<u32> = set.iter().flat_map(|&t| corners[t as usize]).collect();
    verts.sort_unstable();
    verts.dedup();
    let (lo, hi) = verts.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), &v| {
        (l.min(points[v as usize]), h.max(points[v as usize]))
    });
    let tol = 1e-9 * (hi - lo).length();
    if tol <= 0.0 || !tol.is_finite() {
        return None;
    }
    // Step: a flat set (every vertex within tol of its first triangle's plane, every triangle
    // along it): one facet, the hull, if the triangles' areas sum to the hull's
    let first = &tris[set[0] as usize];
    let n0 = (first[1] - first[0]).cross(first[2] - first[0]).normalize_or_zero();
    if n0 == DVec3::ZERO {
        return None;
    }
    let d0 = n0.dot(first[0]);
    let area = |t: u32| {
        let tri = &tris[t as usize];
        0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).length()
    };
    if verts.iter().all(|&v| (n0.dot(points[v as usize]) - d0).abs() <= tol) {
        for &t in set {
            let tri = &tris[t as usize];
            let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize_or_zero();
            if n.dot(n0).abs() <= 1.0 - 1e-12 {
                return None;
            }
        }
        let total: f64 = set.iter().map(|&t| area(t)).sum();
        let hull = planar_hull(set.iter().flat_map(|&t| tris[t as usize]), n0);
        if hull.len() < 3 || (polygon_area(&hull, n0) - total).abs() > 1e-9 * total {
            return None;
        }
        return Some(Body {
            corners: distinct(hull.clone()),
            facets: vec![hull],
            planes: vec![(n0, d0)],
            closed: false,
            tol,
            lo,
            hi,
            tris: set.to_vec(),
        });
    }
    // Step: else closed (every edge used by exactly two of its triangles), checked before the
    // scan below, which costs triangles × vertices (a city's whole connected mesh is refused here)
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for &t in set {
        let c = corners[t as usize];
        for k in 0..3 {
            let (a, b) = (c[k], c[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    if edges.values().any(|&m| m != 2) {
        return None;
    }
    // Step: each triangle's plane, oriented with every vertex behind it (else not convex)
    let mut planes: Vec<(DVec3, f64)> = Vec::new();
    let mut facet_of: Vec<usize> = Vec::with_capacity(set.len());
    for &t in set {
        let tri = &tris[t as usize];
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize_or_zero();
        if n == DVec3::ZERO {
            return None;
        }
        let d = n.dot(tri[0]);
        let (mut below, mut above) = (0.0f64, 0.0f64);
        for &v in &verts {
            let h = n.dot(points[v as usize]) - d;
            below = below.min(h);
            above = above.max(h);
        }
        let (n, d) = match (below >= -tol, above <= tol) {
            (true, true) if planes.first().is_some_and(|p| p.0.dot(n) < 0.0) => (-n, -d),
            (true, true) => (n, d),
            (false, true) => (n, d),
            (true, false) => (-n, -d),
            (false, false) => return None,
        };
        let k = planes
            .iter()
            .position(|&(m, e)| m.dot(n) > 1.0 - 1e-12 && (e - d).abs() <= tol)
            .unwrap_or_else(|| {
                planes.push((n, d));
                planes.len() - 1
            });
        facet_of.push(k);
    }
    // Step: the facets tile the surface: their areas sum to the triangles'
    let total: f64 = set.iter().map(|&t| area(t)).sum();
    let facets: Vec<Vec<DVec3>> = (0..planes.len())
        .map(|k| {
            let pts = set
                .iter()
                .zip(&facet_of)
                .filter(|(_, &f)| f == k)
                .flat_map(|(&t, _)| tris[t as usize]);
            planar_hull(pts, planes[k].0)
        })
        .collect();
    let facet_area: f64 = facets.iter().zip(&planes).map(|(f, p)| polygon_area(f, p.0)).sum();
    if (facet_area - total).abs() > 1e-9 * total {
        return None;
    }
    if facets.iter().any(|f| f.len() < 3) {
        return None;
    }
    Some(Body {
        corners: distinct(facets.iter().flatten().copied().collect()),
        facets,
        planes,
        closed: true,
        tol,
        lo,
        hi,
        tris: set.to_vec(),
    })
}

/// The points sorted (by x, y, z) without repeats: a body's corners.
fn distinct(mut points: Vec<DVec3>) -> Vec<DVec3> {
    points.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)).then(a.z.total_cmp(&b.z)));
    points.dedup();
    points
}

/// The convex hull of points of the plane with normal n, counter-clockwise about n.
fn planar_hull(pts: impl Iterator<Item = DVec3>, n: DVec3) -> Vec<DVec3> {
    let (u, v) = crate::geometry::polygon::plane_basis(n);
    let pts: Vec<DVec3> = pts.collect();
    let flat: Vec<[f64; 2]> = pts.iter().map(|p| [p.dot(u), p.dot(v)]).collect();
    let mut order = Vec::new();
    convex_hull_2d(&flat, &mut order);
    order.into_iter().map(|k| pts[k]).collect()
}

/// The area of a planar polygon with normal n.
fn polygon_area(p: &[DVec3], n: DVec3) -> f64 {
    let m = p.len();
    let mut s = DVec3::ZERO;
    for k in 0..m {
        s += p[k].cross(p[(k + 1) % m]);
    }
    0.5 * s.dot(n).abs()
}

/// Andrew's monotone chain: the indices of the convex hull of `pts` into `out` (cleared first),
/// counter-clockwise, without collinear points; fewer than three where the points are collinear.
pub(crate) fn convex_hull_2d(pts: &[[f64; 2]], out: &mut Vec<usize>) {
    out.clear();
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_unstable_by(|&a, &b| {
        pts[a][0]
            .total_cmp(&pts[b][0])
            .then(pts[a][1].total_cmp(&pts[b][1]))
            .then(a.cmp(&b))
    });
    hull_of_sorted(pts, &order, out);
}

/// The monotone chain over indices sorted by (x, y).
pub(crate) fn hull_of_sorted(pts: &[[f64; 2]], order: &[usize], out: &mut Vec<usize>) {
    out.clear();
    if order.len() < 3 {
        out.extend_from_slice(order);
        return;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let start = out.len();
    for &k in order {
        while out.len() >= start + 2 && cross(pts[out[out.len() - 2]], pts[out[out.len() - 1]], pts[k]) <= 0.0 {
            out.pop();
        }
        out.push(k);
    }
    out.pop();
    let start = out.len();
    for &k in order.iter().rev() {
        while out.len() >= start + 2 && cross(pts[out[out.len() - 2]], pts[out[out.len() - 1]], pts[k]) <= 0.0 {
            out.pop();
        }
        out.push(k);
    }
    out.pop();
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The twelve triangles of the box [lo, hi], or of each face cut into `cells` × `cells`
    /// (shared with the clip's tests).
    pub(crate) fn boxed(lo: DVec3, hi: DVec3, cells: usize) -> Vec<[DVec3; 3]> {
        let mut out = Vec::new();
        for a in 0..3 {
            let (b, c) = ((a + 1) % 3, (a + 2) % 3);
            for side in [0.0, 1.0] {
                let at = |i: usize, j: usize| {
                    let mut p = [0.0; 3];
                    p[a] = lo[a] + side * (hi[a] - lo[a]);
                    p[b] = lo[b] + (hi[b] - lo[b]) * i as f64 / cells as f64;
                    p[c] = lo[c] + (hi[c] - lo[c]) * j as f64 / cells as f64;
                    DVec3::from(p)
                };
                for i in 0..cells {
                    for j in 0..cells {
                        let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                        out.push([q[0], q[1], q[2]]);
                        out.push([q[0], q[2], q[3]]);
                    }
                }
            }
        }
        out
    }

    #[test]
    fn a_box_cut_into_cells_is_one_closed_body_of_six_facets() {
        let tris = boxed(DVec3::ZERO, DVec3::new(2.0, 1.0, 0.5), 3);
        let b = Bodies::find(&tris);
        assert_eq!(b.bodies.len(), 1);
        let body = &b.bodies[0];
        assert!(body.closed);
        assert_eq!(body.facets.len(), 6);
        assert!(body.facets.iter().all(|f| f.len() == 4), "{:?}", body.facets);
        assert_eq!(body.tris.len(), tris.len());
        assert!(b.of_triangle.iter().all(|&k| k == 0));
        assert!(body.outside(DVec3::new(1.0, 0.5, 0.6)));
        assert!(!body.outside(DVec3::new(1.0, 0.5, 0.25)));
        assert!(!body.outside(DVec3::new(1.0, 0.5, 0.5)));
    }

    #[test]
    fn open_or_concave_sets_are_cut_into_flat_convex_pieces() {
        // a box without its top: open
        let mut tris = boxed(DVec3::ZERO, DVec3::ONE, 1);
        tris.retain(|t| t.iter().any(|p| p.z < 1.0));
        // an L of two squares at right angles: open and not flat
        let l = [
            [
                DVec3::new(3.0, 0.0, 0.0),
                DVec3::new(4.0, 0.0, 0.0),
                DVec3::new(4.0, 1.0, 0.0),
            ],
            [
                DVec3::new(3.0, 0.0, 0.0),
                DVec3::new(4.0, 1.0, 0.0),
                DVec3::new(3.0, 1.0, 0.0),
            ],
            [
                DVec3::new(3.0, 0.0, 0.0),
                DVec3::new(3.0, 1.0, 0.0),
                DVec3::new(3.0, 1.0, 1.0),
            ],
        ];
        tris.extend(l);
        // a flat L (three unit squares' worth of triangles whose hull is larger)
        let f = |x: f64, y: f64| DVec3::new(x, y, 5.0);
        tris.extend([
            [f(0.0, 0.0), f(2.0, 0.0), f(2.0, 1.0)],
            [f(0.0, 0.0), f(2.0, 1.0), f(0.0, 1.0)],
            [f(0.0, 1.0), f(1.0, 1.0), f(1.0, 2.0)],
            [f(0.0, 1.0), f(1.0, 2.0), f(0.0, 2.0)],
        ]);
        let b = Bodies::find(&tris);
        // no closed body; the open box's five faces, the L's floor square (its wall is one
        // triangle) and the flat L's two rectangles (2 × 1 and 1 × 1) are flat bodies
        assert!(b.bodies.iter().all(|b| !b.closed && b.facets.len() == 1));
        let mut sizes: Vec<usize> = b.bodies.iter().map(|b| b.tris.len()).collect();
        sizes.sort_unstable();
        assert_eq!(sizes, vec![2; 8], "{sizes:?}");
        let area = |t: &[DVec3; 3]| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
        for body in &b.bodies {
            let n = (body.facets[0][1] - body.facets[0][0])
                .cross(body.facets[0][2] - body.facets[0][0])
                .normalize();
            let tri_area: f64 = body.tris.iter().map(|&t| area(&tris[t as usize])).sum();
            assert!(
                (polygon_area(&body.facets[0], n) - tri_area).abs() < 1e-12,
                "{:?}",
                body.facets[0]
            );
        }
        // the L's wall triangle and nothing else is left on its own
        let alone: Vec<usize> = (0..tris.len()).filter(|&t| b.of_triangle[t] == NO_BODY).collect();
        assert_eq!(alone, vec![12]);
    }

    /// A facade of 6 × 4 panels beside a second facade in its plane of another height (they
    /// share vertices along their common side: together an L) and a street they stand on: the
    /// L in two rectangles (which two depends on the merge order: here the lower rows of the
    /// first facade join the second), the street one.
    #[test]
    fn panels_of_one_plane_merge_into_rectangles() {
        let mut tris = Vec::new();
        let mut grid = |o: DVec3, u: DVec3, v: DVec3, nu: usize, nv: usize| {
            let at = |i: usize, j: usize| o + u * (i as f64 / nu as f64) + v * (j as f64 / nv as f64);
            for i in 0..nu {
                for j in 0..nv {
                    tris.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                    tris.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
        };
        grid(DVec3::ZERO, DVec3::X * 6.0, DVec3::Z * 4.0, 6, 4);
        grid(DVec3::X * 6.0, DVec3::X * 3.0, DVec3::Z * 2.0, 3, 2);
        grid(DVec3::new(0.0, -5.0, 0.0), DVec3::X * 9.0, DVec3::Y * 5.0, 9, 5);
        let b = Bodies::find(&tris);
        let mut sizes: Vec<usize> = b.bodies.iter().map(|b| b.tris.len()).collect();
        sizes.sort_unstable();
        assert_eq!(sizes, vec![24, 36, 90]);
        assert!(
            b.bodies.iter().all(|b| b.facets[0].len() == 4),
            "{:?}",
            b.bodies.iter().map(|b| b.facets[0].len()).collect::<Vec<_>>()
        );
        assert!(b.of_triangle.iter().all(|&k| k != NO_BODY));
    }

    #[test]
    fn a_quad_is_a_flat_body_and_two_boxes_are_two() {
        let q = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let mut tris = vec![[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
        tris.extend(boxed(DVec3::splat(2.0), DVec3::splat(3.0), 1));
        tris.extend(boxed(DVec3::splat(4.0), DVec3::splat(5.0), 2));
        let b = Bodies::find(&tris);
        assert_eq!(b.bodies.len(), 3);
        assert!(!b.bodies[0].closed && b.bodies[0].facets.len() == 1 && b.bodies[0].facets[0].len() == 4);
        assert!(b.bodies[0].outside(DVec3::new(0.5, 0.5, 0.1)));
        assert!(!b.bodies[0].outside(DVec3::new(5.0, 0.5, 0.0)));
        assert!(b.bodies[1].closed && b.bodies[2].closed);
        assert_eq!(b.bodies[2].tris.len(), 48);
    }
}
