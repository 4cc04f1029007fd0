//! Built-in meshes: box, UV sphere and icosphere, torus, cylinder, cone (or frustum) and disk,
//! closed ones with caps. The round ones are surfaces of revolution of exact profiles
//! ([`super::sweep::revolve`]), so a pole, an apex or a cap centre is one shared vertex and the
//! seam is not duplicated; their tessellation follows a [`Resolved`] tolerance.

use super::curves::Curve;
use super::sweep::revolve;
use super::tessellate::{Resolved, TessError};
use super::trimesh::TriMesh;
use glam::DVec3;
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;

/// The axis-aligned box from `lo` to `hi`: 8 vertices, 12 triangles facing outward.
pub fn box_mesh(lo: DVec3, hi: DVec3) -> TriMesh {
    let positions = (0..8)
        .map(|k| {
            DVec3::new(
                if k & 1 != 0 { hi.x } else { lo.x },
                if k & 2 != 0 { hi.y } else { lo.y },
                if k & 4 != 0 { hi.z } else { lo.z },
            )
        })
        .collect();
    let quads = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    TriMesh::new(positions, triangles)
}

/// The UV sphere of `radius` about the origin (poles on the z axis).
pub fn uv_sphere(radius: f64, tol: &Resolved) -> Result<TriMesh, TessError> {
    let arc = Curve::Arc {
        center: DVec3::ZERO,
        radius,
        start: -FRAC_PI_2,
        end: FRAC_PI_2,
    };
    revolve(&arc, 360.0, None, tol)
}

/// The icosphere of `radius` about the origin, subdivided until it meets the tolerance (the
/// sagitta of its longest edge within the chordal tolerance, the turn across an edge within the
/// angle tolerance), or `levels` times if given.
pub fn icosphere_mesh(radius: f64, tol: &Resolved, levels: Option<u32>) -> TriMesh {
    let level = levels.unwrap_or_else(|| {
        // level 0 edges subtend 63.4°; each level halves the angle
        let mut l = 0;
        let mut angle = 1.1071487177940904_f64;
        while l < 7 && (radius * (1.0 - (0.5 * angle).cos()) > tol.chordal || angle > tol.angle) {
            angle *= 0.5;
            l += 1;
        }
        l
    });
    let (v, t) = icosphere(level);
    TriMesh::new(v.into_iter().map(|p| p * radius).collect(), t)
}

/// The torus about the z axis: tube of radius `minor` around a circle of radius `major`.
pub fn torus(major: f64, minor: f64, tol: &Resolved) -> Result<TriMesh, TessError> {
    let circle = Curve::Arc {
        center: DVec3::new(major, 0.0, 0.0),
        radius: minor,
        start: 0.0,
        end: std::f64::consts::TAU,
    };
    revolve(&circle, 360.0, None, tol)
}

/// The cone (or frustum, `top_radius > 0`, or cylinder, `top_radius == radius`) from z = 0 to
/// z = `height`, closed by caps unless `caps` is false.
pub fn cone(radius: f64, top_radius: f64, height: f64, caps: bool, tol: &Resolved) -> Result<TriMesh, TessError> {
    let mut pts = Vec::new();
    if caps {
        pts.push(DVec3::ZERO);
    }
    pts.push(DVec3::new(radius, 0.0, 0.0));
    pts.push(DVec3::new(top_radius, height, 0.0));
    if caps && top_radius > 0.0 {
        pts.push(DVec3::new(0.0, height, 0.0));
    }
    revolve(
        &Curve::Polyline {
            points: pts,
            closed: false,
        },
        360.0,
        None,
        tol,
    )
}

/// The cylinder from z = 0 to z = `height`.
pub fn cylinder(radius: f64, height: f64, caps: bool, tol: &Resolved) -> Result<TriMesh, TessError> {
    cone(radius, radius, height, caps, tol)
}

/// The disk of `radius` in the xy plane about the origin, facing +z.
pub fn disk(radius: f64, tol: &Resolved) -> Result<TriMesh, TessError> {
    let seg = Curve::Polyline {
        points: vec![DVec3::new(radius, 0.0, 0.0), DVec3::ZERO],
        closed: false,
    };
    revolve(&seg, 360.0, None, tol)
}

/// An icosahedron subdivided `levels` times onto the unit sphere: 20·4^levels triangles,
/// 10·4^levels + 2 shared vertices, counter-clockwise seen from outside (reverse each triangle
/// for a sphere seen from inside).
///
/// ```
/// let (v, t) = radiosity::modeling::primitives::icosphere(2);
/// assert_eq!((v.len(), t.len()), (162, 320));
/// ```
pub fn icosphere(levels: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let p = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        (-1.0, p, 0.0),
        (1.0, p, 0.0),
        (-1.0, -p, 0.0),
        (1.0, -p, 0.0),
        (0.0, -1.0, p),
        (0.0, 1.0, p),
        (0.0, -1.0, -p),
        (0.0, 1.0, -p),
        (p, 0.0, -1.0),
        (p, 0.0, 1.0),
        (-p, 0.0, -1.0),
        (-p, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut cache: HashMap<(u32, u32), u32> = HashMap::with_capacity(f.len() * 3 / 2);
        let mut mid = |a: u32, b: u32, v: &mut Vec<DVec3>| -> u32 {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                v.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(f.len() * 4);
        for [a, b, c] in f {
            let (ab, bc, ca) = (mid(a, b, &mut v), mid(b, c, &mut v), mid(c, a, &mut v));
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        f = next;
    }
    (v, f)
}

#[cfg(test)]
mod tests {
    #[test]
    fn icosphere_is_closed_and_outward() {
        let (v, t) = super::icosphere(3);
        assert_eq!(t.len(), 1280);
        assert_eq!(v.len(), 642);
        let mut edges = std::collections::HashMap::new();
        for tri in &t {
            let (a, b, c) = (v[tri[0] as usize], v[tri[1] as usize], v[tri[2] as usize]);
            assert!((b - a).cross(c - a).dot(a + b + c) > 0.0, "outward");
            for k in 0..3 {
                *edges.entry((tri[k], tri[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        // every directed edge once, and its reverse once: closed and consistently oriented
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1);
            assert_eq!(edges.get(&(b, a)), Some(&1));
        }
    }
}
