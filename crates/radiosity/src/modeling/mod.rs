//! Modeling: evaluates every object of a [`Scene`] into planar, oriented [`Surface`]s in world
//! space. The modeling kit (docs/modeling.md) lives in the submodules: curves, expressions,
//! fitting, parametric surfaces and height fields, surfaces from curves, built-in meshes and the
//! tessellation that turns them into a [`trimesh::TriMesh`]; each generated triangle becomes one
//! surface here.

pub mod curves;
pub mod expr;
pub mod fit;
pub mod generator;
pub mod primitives;
pub mod surfaces;
pub mod sweep;
pub mod tessellate;
pub mod trimesh;

use crate::error::{Error, Result};
use crate::geometry::polygon::{bounding_diagonal, is_planar, planarity_deviation, polygon_area, unit_normal};
use crate::scene::{Scene, Shape};
use glam::{DAffine3, DVec3};

/// A planar polygon with one material, seen from its front (vertices counter-clockwise about
/// `normal`). A two-sided input polygon gives two surfaces that share one `geometry` id.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Index of the object in [`Scene::objects`].
    pub object: usize,
    /// World-space vertices, counter-clockwise seen from the front.
    pub polygon: Vec<DVec3>,
    /// Unit normal of the front.
    pub normal: DVec3,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Largest element edge for this surface.
    pub element_size: f64,
    /// Id of the geometric polygon (shared by the front and back surfaces of a two-sided one).
    pub geometry: u32,
    /// Whether this surface is the back side of a two-sided polygon.
    pub back: bool,
}

/// All surfaces of a scene.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Surfaces {
    pub surfaces: Vec<Surface>,
    /// Number of geometric polygons (ids run 0..geometry_count).
    pub geometry_count: u32,
    /// Diagonal of the bounding box of all surfaces.
    pub diagonal: f64,
    /// Whether each geometric polygon is two-sided (indexed by geometry id).
    pub two_sided: Vec<bool>,
}

/// Evaluates every object into surfaces in world space.
pub fn build(scene: &Scene) -> Result<Surfaces> {
    // Step: evaluate shapes into world-space polygons per object
    let mut polys: Vec<(usize, Vec<DVec3>)> = Vec::new();
    for (oi, obj) in scene.objects.iter().enumerate() {
        let flip = obj.transform.matrix3.determinant() < 0.0;
        let place = |p: &[DVec3]| -> Vec<DVec3> {
            let mut v: Vec<DVec3> = p.iter().map(|x| obj.transform.transform_point3(*x)).collect();
            if flip {
                v.reverse();
            }
            v
        };
        match &obj.shape {
            Shape::Polygon { vertices } => polys.push((oi, place(vertices))),
            Shape::Box { min, max, inward } => {
                for face in box_faces(*min, *max, *inward) {
                    polys.push((oi, place(&face)));
                }
            }
            Shape::Mesh {
                positions, triangles, ..
            } => {
                for t in triangles {
                    let tri: Option<Vec<DVec3>> = t.iter().map(|&k| positions.get(k as usize).copied()).collect();
                    let Some(tri) = tri else {
                        return Err(Error::Object {
                            object: obj.name.clone(),
                            message: format!("triangle {t:?} refers to a vertex that does not exist"),
                            hint: "check the mesh file's face indices".into(),
                        });
                    };
                    polys.push((oi, place(&tri)));
                }
            }
            Shape::Generated { generator, tolerance } => {
                let m = &obj.transform.matrix3;
                let world_scale = m.x_axis.length().max(m.y_axis.length()).max(m.z_axis.length());
                let mesh = generator.mesh(tolerance, world_scale).map_err(|e| Error::Object {
                    object: obj.name.clone(),
                    message: e.message,
                    hint: e.hint,
                })?;
                for t in 0..mesh.triangles.len() {
                    polys.push((oi, place(&mesh.corners(t))));
                }
            }
        }
    }

    // Step: bounds and default element size
    let all: Vec<DVec3> = polys.iter().flat_map(|(_, p)| p.iter().copied()).collect();
    let diagonal = if all.is_empty() { 0.0 } else { bounding_diagonal(&all) };
    let default_size = scene.element_size.unwrap_or(diagonal / 20.0);

    // Step: orient, check, and split two-sided polygons into two surfaces
    let mut out = Surfaces {
        diagonal,
        ..Default::default()
    };
    for (oi, poly) in polys {
        let obj = &scene.objects[oi];
        let Some(normal) = unit_normal(&poly) else {
            // zero-area faces of meshes carry no light; polygons were checked by the loader
            if matches!(obj.shape, Shape::Mesh { .. } | Shape::Generated { .. }) {
                continue;
            }
            return Err(Error::Object {
                object: obj.name.clone(),
                message: "a face has zero area after the transform".into(),
                hint: "check the transform's scale".into(),
            });
        };
        if !is_planar(&poly) {
            let dev = planarity_deviation(&poly);
            return Err(Error::Object {
                object: obj.name.clone(),
                message: format!("a face is not planar (a vertex is {dev:.3e} off its plane)"),
                hint: "split it into triangles".into(),
            });
        }
        if polygon_area(&poly) <= 0.0 {
            continue;
        }
        let material = obj.material;
        let element_size = obj.element_size.unwrap_or(default_size);
        let geometry = out.geometry_count;
        out.geometry_count += 1;
        let two_sided = scene.materials[material].two_sided;
        out.two_sided.push(two_sided);
        let back = two_sided.then(|| poly.iter().rev().copied().collect::<Vec<_>>());
        let front = Surface {
            object: oi,
            polygon: poly,
            normal,
            material,
            element_size,
            geometry,
            back: false,
        };
        out.surfaces.push(front);
        if let Some(rev) = back {
            out.surfaces.push(Surface {
                object: oi,
                polygon: rev,
                normal: -normal,
                material,
                element_size,
                geometry,
                back: true,
            });
        }
    }
    Ok(out)
}

/// The six faces of an axis-aligned box, counter-clockwise seen from outside (or inside).
pub fn box_faces(lo: DVec3, hi: DVec3, inward: bool) -> Vec<Vec<DVec3>> {
    // corner k has x from bit 0, y from bit 1, z from bit 2
    let c = |k: usize| {
        DVec3::new(
            if k & 1 != 0 { hi.x } else { lo.x },
            if k & 2 != 0 { hi.y } else { lo.y },
            if k & 4 != 0 { hi.z } else { lo.z },
        )
    };
    // −x, +x, −y, +y, −z, +z, counter-clockwise seen from outside
    const FACES: [[usize; 4]; 6] = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let mut faces: Vec<Vec<DVec3>> = FACES.iter().map(|f| f.iter().map(|&k| c(k)).collect()).collect();
    if inward {
        for f in &mut faces {
            f.reverse();
        }
    }
    faces
}

/// Object-to-world transform helper: scale, then rotate about `axis` by `degrees`, then translate.
pub fn transform(scale: DVec3, axis: DVec3, degrees: f64, translate: DVec3) -> DAffine3 {
    let rot = if axis.length_squared() > 0.0 {
        glam::DQuat::from_axis_angle(axis.normalize(), degrees.to_radians())
    } else {
        glam::DQuat::IDENTITY
    };
    DAffine3::from_scale_rotation_translation(scale, rot, translate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::polygon::newell_normal;
    #[test]
    fn box_faces_point_out() {
        let lo = DVec3::ZERO;
        let hi = DVec3::new(1.0, 2.0, 3.0);
        let centre = (lo + hi) / 2.0;
        for f in box_faces(lo, hi, false) {
            let n = newell_normal(&f);
            let m = f.iter().copied().sum::<DVec3>() / 4.0;
            assert!(n.dot(m - centre) > 0.0);
        }
        for f in box_faces(lo, hi, true) {
            let n = newell_normal(&f);
            let m = f.iter().copied().sum::<DVec3>() / 4.0;
            assert!(n.dot(m - centre) < 0.0);
        }
    }
}
