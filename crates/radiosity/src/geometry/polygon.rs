//! Planar polygon utilities: Newell normals, areas, planarity, triangulation.
//!
//! Newell's method (Sutherland, Sproull & Schumacker 1974) gives a robust normal for any simple
//! polygon, convex or concave, even when some vertices are collinear; its length is twice the area.

use glam::{DVec2, DVec3};

/// Newell normal of a polygon: direction of the counter-clockwise normal, length twice the area.
pub fn newell_normal(vertices: &[DVec3]) -> DVec3 {
    let n = vertices.len();
    let mut sum = DVec3::ZERO;
    for i in 0..n {
        let a = vertices[i];
        let b = vertices[(i + 1) % n];
        sum += a.cross(b);
    }
    sum
}

/// Area of a planar polygon (vertices in order, convex or concave).
pub fn polygon_area(vertices: &[DVec3]) -> f64 {
    0.5 * newell_normal(vertices).length()
}

/// Unit normal, or `None` for a degenerate polygon (zero area relative to its size).
pub fn unit_normal(vertices: &[DVec3]) -> Option<DVec3> {
    let n = newell_normal(vertices);
    let len = n.length();
    let scale = bounding_diagonal(vertices);
    if !len.is_finite() || scale <= 0.0 || len <= 1e-12 * scale * scale {
        None
    } else {
        Some(n / len)
    }
}

/// Vertex average (not the area centroid; used as a reference point).
pub fn vertex_mean(vertices: &[DVec3]) -> DVec3 {
    vertices.iter().copied().sum::<DVec3>() / vertices.len().max(1) as f64
}

/// Area-weighted centroid of a planar polygon.
pub fn area_centroid(vertices: &[DVec3]) -> DVec3 {
    let origin = vertices[0];
    let mut weighted = DVec3::ZERO;
    let mut total = 0.0;
    for i in 1..vertices.len().saturating_sub(1) {
        let a = vertices[i] - origin;
        let b = vertices[i + 1] - origin;
        let n = a.cross(b);
        // signed by the overall orientation so concave fans add up correctly
        let w = n.length() * n.dot(newell_normal(vertices)).signum();
        weighted += w * (origin + vertices[i] + vertices[i + 1]) / 3.0;
        total += w;
    }
    if total.abs() > 0.0 {
        weighted / total
    } else {
        vertex_mean(vertices)
    }
}

/// Length of the diagonal of the axis-aligned bounding box.
pub fn bounding_diagonal(vertices: &[DVec3]) -> f64 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for v in vertices {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    (hi - lo).length()
}

/// Largest accepted distance of a polygon's vertex from its mean plane, relative to the
/// polygon's bounding diagonal. Measured models are rarely exactly planar (the Cornell box's red
/// wall is 0.8 mm out of plane over 786 mm, 1.0e-3); such polygons are meshed as bilinear
/// patches, whose elements are planar to within (deviation / cells²).
pub const PLANARITY_TOLERANCE: f64 = 2.5e-3;

/// Whether a polygon is planar within [`PLANARITY_TOLERANCE`].
pub fn is_planar(vertices: &[DVec3]) -> bool {
    planarity_deviation(vertices) <= PLANARITY_TOLERANCE * bounding_diagonal(vertices) + 1e-12
}

/// Largest distance of a vertex from the polygon's mean plane (Newell normal through the mean).
pub fn planarity_deviation(vertices: &[DVec3]) -> f64 {
    let Some(n) = unit_normal(vertices) else {
        return 0.0;
    };
    let c = vertex_mean(vertices);
    vertices.iter().map(|v| (*v - c).dot(n).abs()).fold(0.0, f64::max)
}

/// An orthonormal basis `(u, v)` of the plane with normal `n`, so that `u × v = n`.
pub fn plane_basis(n: DVec3) -> (DVec3, DVec3) {
    let helper = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let u = helper.cross(n).normalize();
    let v = n.cross(u);
    (u, v)
}

/// Projects polygon vertices to 2D coordinates in its own plane (counter-clockwise stays so).
pub fn project_to_plane(vertices: &[DVec3], n: DVec3) -> Vec<DVec2> {
    let (u, v) = plane_basis(n);
    let o = vertices[0];
    vertices
        .iter()
        .map(|p| DVec2::new((*p - o).dot(u), (*p - o).dot(v)))
        .collect()
}

/// True when the polygon is convex (all turns the same way, no collinear reflex vertex).
pub fn is_convex(vertices: &[DVec3]) -> bool {
    let Some(n) = unit_normal(vertices) else {
        return false;
    };
    let m = vertices.len();
    for i in 0..m {
        let a = vertices[i];
        let b = vertices[(i + 1) % m];
        let c = vertices[(i + 2) % m];
        if (b - a).cross(c - b).dot(n) < -1e-12 * (b - a).length() * (c - b).length() {
            return false;
        }
    }
    true
}

/// Triangulates a simple planar polygon (convex or concave) by ear clipping (earcutr).
/// Triangles keep the polygon's orientation. Returns `None` when it cannot be triangulated.
pub fn triangulate(vertices: &[DVec3]) -> Option<Vec<[usize; 3]>> {
    if vertices.len() < 3 {
        return None;
    }
    if vertices.len() == 3 {
        return Some(vec![[0, 1, 2]]);
    }
    let n = unit_normal(vertices)?;
    if is_convex(vertices) {
        return Some((1..vertices.len() - 1).map(|i| [0, i, i + 1]).collect());
    }
    let flat: Vec<f64> = project_to_plane(vertices, n).iter().flat_map(|p| [p.x, p.y]).collect();
    let idx = earcutr::earcut(&flat, &[], 2).ok()?;
    let mut tris: Vec<[usize; 3]> = idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    // earcut may return either winding; restore the polygon's own orientation
    for t in &mut tris {
        let a = vertices[t[0]];
        let b = vertices[t[1]];
        let c = vertices[t[2]];
        if (b - a).cross(c - a).dot(n) < 0.0 {
            t.swap(1, 2);
        }
    }
    let covered: f64 = tris
        .iter()
        .map(|t| {
            0.5 * (vertices[t[1]] - vertices[t[0]])
                .cross(vertices[t[2]] - vertices[t[0]])
                .length()
        })
        .sum();
    let area = polygon_area(vertices);
    if tris.is_empty() || (covered - area).abs() > 1e-6 * area.max(1e-300) {
        return None;
    }
    Some(tris)
}

/// Point and Jacobian of the bilinear map of a quad at (s, t) ∈ [0, 1]².
#[inline]
pub fn bilinear(q: &[DVec3; 4], s: f64, t: f64) -> (DVec3, f64) {
    let p = q[0] * ((1.0 - s) * (1.0 - t)) + q[1] * (s * (1.0 - t)) + q[2] * (s * t) + q[3] * ((1.0 - s) * t);
    let ds = (q[1] - q[0]) * (1.0 - t) + (q[2] - q[3]) * t;
    let dt = (q[3] - q[0]) * (1.0 - s) + (q[2] - q[1]) * s;
    (p, ds.cross(dt).length())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_area_and_normal() {
        let sq = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        assert!((polygon_area(&sq) - 1.0).abs() < 1e-12);
        assert!((unit_normal(&sq).unwrap() - DVec3::Z).length() < 1e-12);
        assert!(is_convex(&sq));
        assert!((area_centroid(&sq) - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-12);
    }

    #[test]
    fn concave_l_shape_triangulates_to_its_area() {
        let l = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
        ];
        assert!(!is_convex(&l));
        assert!((polygon_area(&l) - 3.0).abs() < 1e-12);
        let tris = triangulate(&l).unwrap();
        assert_eq!(tris.len(), 4);
        for t in tris {
            let n = (l[t[1]] - l[t[0]]).cross(l[t[2]] - l[t[0]]);
            assert!(n.z > 0.0);
        }
        let c = area_centroid(&l);
        assert!((c - DVec3::new(5.0 / 6.0, 5.0 / 6.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn degenerate_and_nonplanar() {
        let line = [DVec3::ZERO, DVec3::X, DVec3::new(2.0, 0.0, 0.0)];
        assert!(unit_normal(&line).is_none());
        let bent = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.3), DVec3::Y];
        assert!(planarity_deviation(&bent) > 0.05);
    }
}
