//! Modeling: evaluates every object of a scene into planar, oriented [`Surface`]s in world
//! space. The modeling kit (docs/modeling.md) lives in the submodules: curves, expressions,
//! fitting, parametric surfaces and height fields, surfaces from curves, built-in meshes and the
//! tessellation that turns them into a [`trimesh::TriMesh`]; implicit surfaces ([`implicit`]) and
//! CSG ([`csg`]) become closed triangle meshes too ([`object_trimesh`]); each triangle becomes one
//! surface here.

pub mod csg;
pub mod curves;
pub mod expr;
pub mod fit;
pub mod generator;
pub mod implicit;
mod lstsq;
pub mod primitives;
pub mod surfaces;
pub mod sweep;
pub mod tessellate;
pub mod trimesh;

use crate::error::{Error, Result};
use crate::geometry::polygon::{
    bounding_diagonal, is_planar, planarity_deviation, polygon_area, triangulate, unit_normal,
};
use crate::scene::{Material, Object, Shape};
use glam::{DAffine3, DVec3};
use implicit::Detail;
use trimesh::TriMesh;

/// A planar polygon with one material, seen from its front (vertices counter-clockwise about
/// `normal`). A two-sided input polygon gives two surfaces that share one `geometry` id.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Index of the object (into the scene's objects and [`Surfaces::objects`]).
    pub object: usize,
    /// World-space vertices, counter-clockwise seen from the front.
    pub polygon: Vec<DVec3>,
    /// Unit normal of the front.
    pub normal: DVec3,
    /// Index into the scene's materials.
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
    /// The name of each object (indexed by [`Surface::object`]), for messages and outputs.
    pub objects: Vec<String>,
    /// What was skipped, for the front ends to show (the core never prints): mesh parts whose
    /// every triangle has zero area.
    pub warnings: Vec<String>,
}

impl Surfaces {
    /// Triangles of every geometric polygon (front sides), tagged with the polygon's geometry id.
    pub fn triangles(&self) -> (Vec<[DVec3; 3]>, Vec<u32>) {
        self.front_triangles(|_, s| s.geometry)
    }

    /// The front sides' triangles as [`Surfaces::triangles`], each tagged by `tag(index, surface)`
    /// (the index into `surfaces`).
    pub fn front_triangles(&self, tag: impl Fn(usize, &Surface) -> u32) -> (Vec<[DVec3; 3]>, Vec<u32>) {
        let mut tris = Vec::new();
        let mut tags = Vec::new();
        for (i, s) in self.surfaces.iter().enumerate().filter(|(_, s)| !s.back) {
            if let Some(t) = crate::geometry::polygon::triangulate(&s.polygon) {
                for t in t {
                    tris.push([s.polygon[t[0]], s.polygon[t[1]], s.polygon[t[2]]]);
                    tags.push(tag(i, s));
                }
            }
        }
        (tris, tags)
    }
}

/// Evaluates every object into surfaces in world space; `materials` give each surface's
/// two-sidedness, `element_size` the scene-wide element size (`None`: 1/20 of the bounding
/// diagonal).
pub fn build(objects: &[Object], materials: &[Material], element_size: Option<f64>) -> Result<Surfaces> {
    if objects.is_empty() {
        return Err(Error::Invalid {
            message: "the scene has no objects: there is nothing to light".into(),
            hint: "add an [[objects]] table (docs/scene-format.md), e.g. a box and a polygon with an emitting material"
                .into(),
        });
    }
    // Step: evaluate shapes into world-space polygons per object
    let mut polys: Vec<(usize, Vec<DVec3>)> = Vec::new();
    for (oi, obj) in objects.iter().enumerate() {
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
            Shape::Generated { .. } | Shape::Implicit { .. } | Shape::Csg { .. } => {
                let mesh = shape_trimesh(obj)?;
                for t in 0..mesh.triangles.len() {
                    polys.push((oi, place(&mesh.corners(t))));
                }
            }
        }
    }

    // Step: coordinates every later stage can compute with
    for (oi, poly) in &polys {
        let c = crate::geometry::largest_coordinate(poly);
        if c > crate::geometry::MAX_COORDINATE {
            return Err(Error::Object {
                object: objects[*oi].name.clone(),
                message: format!(
                    "a face reaches the coordinate {c:e} after the transform, beyond the {:e} areas and \
                     form factors can be computed with",
                    crate::geometry::MAX_COORDINATE
                ),
                hint: "check the object's coordinates and its transform's scale and translate; rescale the \
                       scene's units if it is really this large"
                    .into(),
            });
        }
    }

    // Step: bounds and default element size
    let all: Vec<DVec3> = polys.iter().flat_map(|(_, p)| p.iter().copied()).collect();
    let diagonal = if all.is_empty() { 0.0 } else { bounding_diagonal(&all) };
    let default_size = element_size.unwrap_or(diagonal / 20.0);

    // Step: orient, check, and split two-sided polygons into two surfaces
    let mut out = Surfaces {
        diagonal,
        objects: objects.iter().map(|o| o.name.clone()).collect(),
        ..Default::default()
    };
    let mut produced = vec![false; objects.len()];
    for (oi, poly) in polys {
        let obj = &objects[oi];
        let Some(normal) = unit_normal(&poly) else {
            // zero-area faces of meshes carry no light; polygons were checked by the loader
            if matches!(
                obj.shape,
                Shape::Mesh { .. } | Shape::Generated { .. } | Shape::Implicit { .. } | Shape::Csg { .. }
            ) {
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
        let two_sided = materials[material].two_sided;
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
        produced[oi] = true;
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
    // An object that gave no surface could not be lit or seen. A part of an imported model made
    // only of zero-area triangles (a helper or a degenerate part, common in assets) is skipped
    // with a warning, as long as something else remains; any other such object is an error.
    let nothing = !produced.iter().any(|p| *p);
    for obj in objects.iter().zip(&produced).filter(|(_, p)| !**p).map(|(o, _)| o) {
        match &obj.shape {
            Shape::Mesh { source, .. } if !nothing => out.warnings.push(format!(
                "object `{}` (from `{}`): every triangle of its mesh has zero area; the part is skipped \
                 (nothing of it would be lit or seen)",
                obj.name,
                source.display()
            )),
            _ => return Err(no_surface(obj)),
        }
    }
    Ok(out)
}

/// The error of an object that gave no surface of non-zero area, with what to check.
fn no_surface(obj: &Object) -> Error {
    let hint = match &obj.shape {
        Shape::Implicit { .. } => "its field has no zero inside its bounds (or is NaN there): check the field and `bounds`",
        Shape::Csg { .. } => "the operation's result is empty (an intersection of solids that do not overlap, a difference that removes everything)",
        Shape::Generated { .. } => "its expressions give NaN or infinite points, or a surface of zero area: check the expressions, ranges and sizes",
        Shape::Mesh { .. } => "remove the part from the model file (or give its triangles an area), and check the transform's scale",
        Shape::Polygon { .. } | Shape::Box { .. } => "check the transform's scale",
    };
    let message = match &obj.shape {
        Shape::Mesh { source, .. } => format!(
            "the object gives no surface: every triangle of its mesh (from `{}`) has zero area, and no other \
             object gives one, so nothing would be lit or seen",
            source.display()
        ),
        _ => "the object gives no surface: nothing of it would be lit or seen".into(),
    };
    Error::Object {
        object: obj.name.clone(),
        message,
        hint: hint.into(),
    }
}

/// The closed triangle mesh of object `index` of the scene, in world space (its transform
/// applied): a box as 12 triangles on 8 shared corners, a mesh as read, an implicit surface
/// meshed by marching cubes, a csg evaluated recursively. A polygon gives its triangulation
/// (open). Triangles face outward (the front of every surface).
pub fn object_trimesh(objects: &[Object], index: usize) -> Result<TriMesh> {
    let obj = objects.get(index).ok_or_else(|| Error::Object {
        object: format!("#{index}"),
        message: format!("the scene has {} objects, no object {index}", objects.len()),
        hint: "objects are counted from 0".into(),
    })?;
    let mut mesh = shape_trimesh(obj)?;
    mesh.transform(&obj.transform);
    Ok(mesh)
}

/// The triangle mesh of an object's shape in its own space (before its transform).
fn shape_trimesh(obj: &Object) -> Result<TriMesh> {
    let object_error = |message: String, hint: &str| Error::Object {
        object: obj.name.clone(),
        message,
        hint: hint.to_string(),
    };
    match &obj.shape {
        Shape::Polygon { vertices } => {
            let tris = triangulate(vertices).ok_or_else(|| {
                object_error(
                    "the polygon cannot be triangulated".into(),
                    "check that its edges do not cross",
                )
            })?;
            let triangles = tris.iter().map(|t| t.map(|k| k as u32)).collect();
            Ok(TriMesh::new(vertices.clone(), triangles))
        }
        Shape::Box { min, max, inward } => {
            let mut mesh = TriMesh::default();
            for face in box_faces(*min, *max, *inward) {
                let base = mesh.positions.len() as u32;
                mesh.positions.extend(face);
                mesh.triangles
                    .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
            }
            mesh.weld((*max - *min).min_element() * 1e-9);
            Ok(mesh)
        }
        Shape::Mesh {
            positions, triangles, ..
        } => {
            let n = positions.len() as u32;
            if let Some(t) = triangles.iter().find(|t| t.iter().any(|&k| k >= n)) {
                return Err(object_error(
                    format!("triangle {t:?} refers to a vertex that does not exist"),
                    "check the mesh file's face indices",
                ));
            }
            Ok(TriMesh::new(positions.clone(), triangles.clone()))
        }
        Shape::Generated { generator, tolerance } => {
            let m = &obj.transform.matrix3;
            let world_scale = m.x_axis.length().max(m.y_axis.length()).max(m.z_axis.length());
            generator
                .mesh(tolerance, world_scale)
                .map_err(|e| object_error(e.message, &e.hint))
        }
        Shape::Implicit { field, lo, hi, detail } => {
            let f = |p: DVec3| field.value(p);
            implicit::mesh_to_detail(&f, *lo, *hi, *detail, implicit::MAX_RESOLUTION)
                .map(|(mesh, _)| mesh)
                .map_err(|(reached, n)| {
                    let Detail::Tolerance(t) = detail else {
                        unreachable!("a fixed resolution always meshes")
                    };
                    object_error(
                        format!(
                            "the implicit surface cannot be meshed to the tolerance {t}: at the largest grid ({n} \
                             cells along the longest side) the mesh is still {reached:.3e} from the surface"
                        ),
                        "give a larger `tolerance`, smaller `bounds`, or a `resolution`",
                    )
                })
        }
        Shape::Csg { operation, operands } => {
            let meshes = operands
                .iter()
                .map(|op| {
                    let mut m = shape_trimesh(op)?;
                    m.transform(&op.transform);
                    Ok((op.name.as_str(), m))
                })
                .collect::<Result<Vec<_>>>()?;
            csg::boolean(*operation, &meshes)
        }
    }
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
