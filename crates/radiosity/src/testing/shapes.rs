//! Polygon builders of the form-factor tests and their timing examples.

use crate::geometry::sampling::Rng;
use glam::{DQuat, DVec3};

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// The perpendicular pair of Howell C-14: first in z = 0 (x ∈ [0, l], y ∈ [0, w], facing +z),
/// second in y = 0 (x ∈ [0, l], z ∈ [0, h], facing +y), common edge along x.
pub fn c14_pair(l: f64, w: f64, h: f64) -> (Vec<DVec3>, Vec<DVec3>) {
    (
        vec![v(0.0, 0.0, 0.0), v(l, 0.0, 0.0), v(l, w, 0.0), v(0.0, w, 0.0)],
        vec![v(0.0, 0.0, 0.0), v(0.0, 0.0, h), v(l, 0.0, h), v(l, 0.0, 0.0)],
    )
}

/// The rectangle [x0, x1] × [y0, y1] at height z, facing +z if `up`, −z otherwise.
pub fn rect_z(x0: f64, x1: f64, y0: f64, y1: f64, z: f64, up: bool) -> Vec<DVec3> {
    let p = vec![v(x0, y0, z), v(x1, y0, z), v(x1, y1, z), v(x0, y1, z)];
    if up {
        p
    } else {
        p.into_iter().rev().collect()
    }
}

/// `p` scaled, then rotated, then shifted.
pub fn transform(p: &[DVec3], scale: f64, rot: DQuat, shift: DVec3) -> Vec<DVec3> {
    p.iter().map(|x| rot * (*x * scale) + shift).collect()
}

/// A rotation that leaves no axis aligned.
pub fn generic_rotation() -> DQuat {
    DQuat::from_axis_angle(v(0.3, -0.5, 0.81).normalize(), 0.737)
}

/// A face of a convex polyhedron centred on the origin, counter-clockwise about its inward
/// normal.
pub fn orient_inward(face: Vec<DVec3>) -> Vec<DVec3> {
    let c = face.iter().copied().sum::<DVec3>() / face.len() as f64;
    let n = (face[1] - face[0]).cross(face[2] - face[0]);
    if n.dot(c) > 0.0 {
        face.into_iter().rev().collect()
    } else {
        face
    }
}

/// The triangular faces of a convex polyhedron: the vertex triples whose sides all have the edge
/// length, each counter-clockwise about its inward normal.
pub fn triangle_faces(vertices: &[DVec3], edge: f64) -> Vec<Vec<DVec3>> {
    let mut faces = Vec::new();
    let close = |a: DVec3, b: DVec3| ((a - b).length() - edge).abs() < 1e-9;
    for i in 0..vertices.len() {
        for j in i + 1..vertices.len() {
            for k in j + 1..vertices.len() {
                let (a, b, c) = (vertices[i], vertices[j], vertices[k]);
                if close(a, b) && close(b, c) && close(a, c) {
                    faces.push(orient_inward(vec![a, b, c]));
                }
            }
        }
    }
    faces
}

/// The faces of the regular tetrahedron with vertices (±1, ±1, ±1) of even sign parity (edge √8),
/// each counter-clockwise about its inward normal.
pub fn regular_tetrahedron() -> Vec<Vec<DVec3>> {
    triangle_faces(
        &[
            v(1.0, 1.0, 1.0),
            v(1.0, -1.0, -1.0),
            v(-1.0, 1.0, -1.0),
            v(-1.0, -1.0, 1.0),
        ],
        8f64.sqrt(),
    )
}

/// The parallelogram with corner o and sides u, w.
pub fn parallelogram([o, u, w]: [DVec3; 3]) -> Vec<DVec3> {
    vec![o, o + u, o + u + w, o + w]
}

/// Quads with ids, their triangles and the triangles' tags.
pub type RandomScene = (Vec<(u32, [DVec3; 4])>, Vec<[DVec3; 3]>, Vec<u32>);

/// Random quads (ids = index) in [-1.5, 1.5]³ and their triangles (tags = id), all facing the
/// origin side.
pub fn random_scene(count: usize, seed: u64) -> RandomScene {
    let mut rng = Rng::keyed(&[seed]);
    let mut polys = Vec::new();
    let mut tris = Vec::new();
    let mut tags = Vec::new();
    let mut r = || rng.next_f64();
    for id in 0..count as u32 {
        let c = DVec3::new(r() * 3.0 - 1.5, r() * 3.0 - 1.5, r() * 3.0 - 1.5);
        let n = DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize();
        let (u, v) = crate::geometry::polygon::plane_basis(n);
        let (a, b) = (0.05 + 0.2 * r(), 0.05 + 0.2 * r());
        let mut q = [
            c - u * a - v * b,
            c + u * a - v * b,
            c + u * a + v * b,
            c - u * a + v * b,
        ];
        if (-c).dot(n) < 0.0 {
            q.reverse();
        }
        tris.push([q[0], q[1], q[2]]);
        tris.push([q[0], q[2], q[3]]);
        tags.extend([id, id]);
        polys.push((id, q));
    }
    (polys, tris, tags)
}
