//! Validation of the objects: the keys of each `type`, the material, polygons, boxes, transforms
//! and mesh files; a mesh file of several parts becomes one object per part, with the file's
//! materials where `materials = "file"`.

use super::messages::{closest, example, sig};
use super::{join, place, Cx, Seg, DOCS};
use crate::error::SceneError;
use crate::geometry::polygon::{bounding_diagonal, planarity_deviation, unit_normal, vertex_mean, PLANARITY_TOLERANCE};
use crate::geometry::{largest_coordinate, MAX_COORDINATE};
use crate::io::model::{self, Model, ModelFormat};
use crate::scene::format::{MeshMaterials, MeshingFile, ObjectFile, ObjectType, Scale, SceneFile, TransformFile};
use crate::scene::{Material, Object, Shape};
use glam::{DAffine3, DQuat, DVec3};
use std::path::Path;

impl Cx<'_> {
    pub(super) fn object(
        &self,
        index: usize,
        o: &ObjectFile,
        materials: &[&str],
        meshing: &MeshingFile,
    ) -> Result<Object, SceneError> {
        let base = path!["objects", index];
        let name = o.name.clone().unwrap_or_else(|| format!("{}{index}", o.kind.as_str()));
        self.object_at(&base, name, o, materials, None, Some(index), meshing)
    }

    /// Every object's name is its own (outputs and view-factor groups are named by them): a name
    /// used twice is an error at the second, naming the line of the first.
    pub(super) fn unique_names(&self, objects: &[Object]) -> Result<(), SceneError> {
        let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
        let place = |i: usize| {
            let named = path!["objects", i, "name"].to_vec();
            if self.exists(&named) {
                named
            } else {
                path!["objects", i].to_vec()
            }
        };
        for (i, o) in objects.iter().enumerate() {
            if let Some(&first) = seen.get(o.name.as_str()) {
                let (line, _) = crate::error::line_column(self.text, self.locate(&place(first)).span.start);
                let given = |k: usize| {
                    if self.exists(&path!["objects", k, "name"]) {
                        ""
                    } else {
                        " (its default name)"
                    }
                };
                return Err(self.at(
                    &place(i),
                    format!(
                        "objects[{i}] is named `{}`{}, like objects[{first}] on line {line}{}",
                        o.name,
                        given(i),
                        given(first)
                    ),
                    "give every object a name of its own (outputs and view-factor groups are named after objects)",
                ));
            }
            seen.insert(&o.name, i);
        }
        Ok(())
    }

    /// An object at `base`: a top-level one (`parent` None) or an operand of the csg object
    /// `parent` = (name, material).
    pub(super) fn object_at(
        &self,
        base: &[Seg],
        name: String,
        o: &ObjectFile,
        materials: &[&str],
        parent: Option<(&str, usize)>,
        index: Option<usize>,
        meshing: &MeshingFile,
    ) -> Result<Object, SceneError> {
        let base = base.to_vec();

        let material = match (&o.material, parent) {
            (Some(_), Some((csg, _))) => {
                return Err(self.at_key(
                    &join(&base, path!["material"]),
                    format!("operand `{name}` of csg `{csg}` names a material"),
                    "the operands of a csg take the material of the csg object: remove `material` \
                     here and set it on the csg",
                ))
            }
            (None, Some((_, m))) => m,
            (None, None) => {
                return Err(self.at(
                    &base,
                    format!("missing required key `material` in {}", place(&base)),
                    format!(
                        "add `material = {}` to {}; see {DOCS}",
                        example("material").unwrap_or("…"),
                        place(&base)
                    ),
                ))
            }
            (Some(wanted), None) => self.material_index(&base, &name, wanted, materials)?,
        };
        if let (Some(_), Some((csg, _))) = (o.element_size, parent) {
            return Err(self.at_key(
                &join(&base, path!["element_size"]),
                format!("operand `{name}` of csg `{csg}` sets `element_size`"),
                "the result of a csg is meshed as one object: set `element_size` on the csg",
            ));
        }

        self.check_shape_keys(&base, &name, o)?;

        let shape = match o.kind {
            ObjectType::Polygon => self.polygon(&base, &name, o.vertices.as_deref().unwrap_or_default())?,
            ObjectType::Box => self.box_shape(&base, &name, o)?,
            ObjectType::Mesh => self.mesh(index, &base, &name, o.file.as_deref().unwrap_or_default())?,
            ObjectType::Implicit => self.implicit(&base, &name, o)?,
            ObjectType::Csg => self.csg(&base, &name, o, materials, material, meshing)?,
            _ => self.generator(&base, &name, o, meshing)?,
        };

        let transform = self.transform(&base, &name, o.transform.as_ref())?;
        let element_size = match o.element_size {
            Some(s) => Some(self.element_size(&join(&base, path!["element_size"]), s)?),
            None => None,
        };
        Ok(Object {
            name,
            material,
            shape,
            transform,
            element_size,
        })
    }

    /// The shape keys of `o` that belong to another type (an error at the first), then the
    /// required keys of its type.
    fn check_shape_keys(&self, base: &[Seg], name: &str, o: &ObjectFile) -> Result<(), SceneError> {
        let kind = o.kind.as_str();
        let present = o.present_shape_keys();
        for &key in &present {
            if !o.kind.shape_keys().contains(&key) {
                let owners: Vec<&str> = ObjectType::ALL
                    .iter()
                    .filter(|t| t.shape_keys().contains(&key))
                    .map(|t| t.as_str())
                    .collect();
                return Err(self.at_key(
                    &join(base, path![key]),
                    format!("`{key}` is not a key of a {kind} object (object `{name}`)"),
                    format!(
                        "a {kind} takes {}, besides `name`, `material`, `transform` and \
                         `element_size`; `{key}` belongs to type = \"{}\"",
                        o.kind
                            .shape_keys()
                            .iter()
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(", "),
                        owners.join("\" or \"")
                    ),
                ));
            }
        }
        for &key in o.kind.required_keys() {
            if !present.contains(&key) {
                return Err(self.at(
                    base,
                    format!("object `{name}` (type = \"{kind}\") has no `{key}`"),
                    format!(
                        "a {kind} needs `{key}`, e.g. `{key} = {}`; see {DOCS}",
                        example(key).unwrap_or("…")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A `box` object's shape: `min` below `max` on every axis.
    fn box_shape(&self, base: &[Seg], name: &str, o: &ObjectFile) -> Result<Shape, SceneError> {
        let min = DVec3::from_array(o.min.unwrap_or_default());
        let max = DVec3::from_array(o.max.unwrap_or_default());
        for (axis, label) in ["x", "y", "z"].iter().enumerate() {
            if min[axis] >= max[axis] || min[axis].is_nan() || max[axis].is_nan() {
                return Err(self.at(
                    &join(base, path!["max", axis]),
                    format!(
                        "box `{name}`: min.{label} = {} is not less than max.{label} = {}",
                        min[axis], max[axis]
                    ),
                    "`min` is the lowest corner and `max` the highest, and the box \
                     must have a positive size on every axis; swap the values on that \
                     axis",
                ));
            }
        }
        Ok(Shape::Box {
            min,
            max,
            inward: o.inward.unwrap_or(false),
        })
    }

    fn material_index(&self, base: &[Seg], name: &str, wanted: &str, materials: &[&str]) -> Result<usize, SceneError> {
        match materials.iter().position(|m| *m == wanted) {
            Some(k) => Ok(k),
            None => {
                let list = materials
                    .iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let hint = match closest(wanted, materials.iter().copied()) {
                    Some(c) => format!("did you mean `{c}`? The materials defined are {list}"),
                    None if materials.is_empty() => "no materials are defined: add a \
                        `[materials]` table, e.g. `white = { reflectance = 0.7 }`"
                        .to_string(),
                    None => format!("the materials defined are {list}"),
                };
                Err(self.at(
                    &join(base, path!["material"]),
                    format!("object `{name}` uses the unknown material `{wanted}`"),
                    hint,
                ))
            }
        }
    }

    fn polygon(&self, base: &[Seg], name: &str, vertices: &[[f64; 3]]) -> Result<Shape, SceneError> {
        let vp = join(base, path!["vertices"]);
        let verts: Vec<DVec3> = vertices.iter().map(|v| DVec3::from_array(*v)).collect();
        if verts.len() < 3 {
            return Err(self.at(
                &vp,
                format!(
                    "polygon `{name}` has {} vertices; a polygon needs at least 3",
                    verts.len()
                ),
                "list the corners in order, counter-clockwise seen from the front, e.g. \
                 vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]",
            ));
        }
        if let Some(i) = verts.iter().position(|v| largest_coordinate(&[*v]) > MAX_COORDINATE) {
            return Err(self.at(
                &join(&vp, path![i]),
                format!(
                    "polygon `{name}`: vertex {i} has a coordinate beyond {:e}",
                    MAX_COORDINATE
                ),
                "areas and form factors overflow beyond it; rescale the scene's units if it is really this large",
            ));
        }
        let Some(normal) = unit_normal(&verts) else {
            return Err(self.at(
                &vp,
                format!("polygon `{name}` has zero area: its vertices coincide or lie on one line"),
                "check for repeated or collinear corners; a polygon needs three corners that \
                 are not on one line",
            ));
        };
        // Slightly bent polygons (as measured data often is; the Cornell box's left wall is
        // 0.8 mm off) are kept as given and meshed as bilinear patches; more: an error.
        let deviation = planarity_deviation(&verts);
        let diagonal = bounding_diagonal(&verts);
        let limit = PLANARITY_TOLERANCE * diagonal + 1e-12;
        let mean = vertex_mean(&verts);
        if deviation > limit {
            let worst = verts
                .iter()
                .map(|v| (*v - mean).dot(normal).abs())
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |best, (i, d)| {
                        if d > best.1 {
                            (i, d)
                        } else {
                            best
                        }
                    },
                )
                .0;
            return Err(self.at(
                &join(&vp, path![worst]),
                format!(
                    "polygon `{name}` is not planar: vertex {worst} lies {} from the mean plane \
                     of its vertices (tolerance {}, 0.25% of the polygon's size)",
                    sig(deviation),
                    sig(limit)
                ),
                "move the vertices into one plane, or split the polygon into triangles or \
                 other planar polygons",
            ));
        }
        Ok(Shape::Polygon { vertices: verts })
    }

    fn transform(&self, base: &[Seg], name: &str, t: Option<&TransformFile>) -> Result<DAffine3, SceneError> {
        let Some(t) = t else {
            return Ok(DAffine3::IDENTITY);
        };
        let tp = join(base, path!["transform"]);
        let zero_scale = |p: Vec<Seg>| {
            self.at(
                &p,
                format!("object `{name}` has a zero scale factor"),
                "a scale of 0 flattens the object to nothing; use a non-zero factor (1 for no \
                 scaling)",
            )
        };
        let huge = |p: Vec<Seg>, what: &str, v: f64| {
            self.at(
                &p,
                format!(
                    "object `{name}` has a {what} of {v:e}, beyond the {:e} coordinates may reach",
                    MAX_COORDINATE
                ),
                "areas and form factors overflow beyond it; rescale the scene's units if it is really this large",
            )
        };
        let scales: Vec<(Vec<Seg>, f64)> = match &t.scale {
            None => vec![],
            Some(Scale::Uniform(s)) => vec![(join(&tp, path!["scale"]), *s)],
            Some(Scale::PerAxis(a)) => (0..3).map(|i| (join(&tp, path!["scale", i]), a[i])).collect(),
        };
        if let Some((p, s)) = scales.into_iter().find(|(_, s)| s.is_nan() || s.abs() > MAX_COORDINATE) {
            return Err(huge(p, "scale factor", s));
        }
        if let Some((i, v)) = t.translate.and_then(|a| {
            a.iter()
                .copied()
                .enumerate()
                .find(|(_, v)| v.is_nan() || v.abs() > MAX_COORDINATE)
        }) {
            return Err(huge(join(&tp, path!["translate", i]), "translation", v));
        }
        let scale = match &t.scale {
            None => DVec3::ONE,
            Some(Scale::Uniform(s)) => {
                if *s == 0.0 {
                    return Err(zero_scale(join(&tp, path!["scale"])));
                }
                DVec3::splat(*s)
            }
            Some(Scale::PerAxis(a)) => {
                if let Some(i) = a.iter().position(|s| *s == 0.0) {
                    return Err(zero_scale(join(&tp, path!["scale", i])));
                }
                DVec3::from_array(*a)
            }
        };
        let rotation = match &t.rotate {
            None => DQuat::IDENTITY,
            Some(r) => {
                let axis = DVec3::from_array(r.axis);
                let len = axis.length();
                if !(len > 0.0 && len.is_finite()) {
                    return Err(self.at(
                        &join(&tp, path!["rotate", "axis"]),
                        format!("object `{name}` has a zero rotation axis"),
                        "`axis` is the direction of the rotation axis (any length but 0), e.g. \
                         [0, 1, 0] to turn about the vertical",
                    ));
                }
                DQuat::from_axis_angle(axis / len, r.degrees.to_radians())
            }
        };
        let translation = t.translate.map_or(DVec3::ZERO, DVec3::from_array);
        Ok(DAffine3::from_scale_rotation_translation(scale, rotation, translation))
    }

    /// A mesh object's shape; `index` is the top-level object's (None for a csg operand, which is
    /// never split into parts).
    fn mesh(&self, index: Option<usize>, base: &[Seg], name: &str, file: &str) -> Result<Shape, SceneError> {
        let fp = join(base, path!["file"]);
        let resolved = self.resolve(file);
        let shown = resolved.display().to_string();
        let Some(format) = ModelFormat::from_path(&resolved) else {
            return Err(self.at(
                &fp,
                format!("mesh file `{shown}` of object `{name}` is not a model format this reads"),
                "give a .obj, .gltf, .glb, .ply or .stl file",
            ));
        };
        if resolved.is_dir() {
            return Err(self.at(
                &fp,
                format!("mesh file `{shown}` of object `{name}` is a directory"),
                "give the path of a .obj, .gltf, .glb, .ply or .stl file",
            ));
        }
        let bytes = self.read_named(&fp, &resolved, &format!("mesh file `{shown}` of object `{name}`"))?;
        let folder = resolved.parent().unwrap_or(Path::new("."));
        let model = model::read_model_bytes(&bytes, format, &resolved, folder, self.files).map_err(|e| {
            let detail = match e {
                crate::Error::Io { message, .. } => message,
                other => other.to_string(),
            };
            let hint = match format {
                ModelFormat::Obj => {
                    "the file must be a Wavefront OBJ: `v x y z` vertex lines and `f i j k …` face lines \
                     with 1-based vertex indices (negative: counted back from the last vertex)"
                }
                ModelFormat::Gltf | ModelFormat::Glb => {
                    "the file must be glTF 2.0 with triangle meshes; check it with the Khronos glTF validator"
                }
                ModelFormat::Ply => {
                    "the file must be a PLY with `vertex` (x, y, z) and `face` (vertex_indices) elements"
                }
                ModelFormat::Stl => "the file must be an ASCII or binary STL",
            };
            self.at(&fp, format!("mesh file `{shown}` (object `{name}`): {detail}"), hint)
        })?;
        // all parts in one mesh; `split_meshes` splits them into objects when there are several
        let mut positions: Vec<DVec3> = Vec::new();
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        for part in &model.parts {
            let Ok(offset) = u32::try_from(positions.len()) else {
                return Err(self.at(
                    &fp,
                    format!("mesh file `{shown}` (object `{name}`) has more than 2³² − 1 vertices"),
                    "split the model into several files",
                ));
            };
            positions.extend_from_slice(&part.mesh.positions);
            triangles.extend(part.mesh.triangles.iter().map(|t| t.map(|k| k + offset)));
        }
        let named_files = model.files.clone();
        if let Some(index) = index {
            self.models.borrow_mut().push((index, model));
        }
        Ok(Shape::Mesh {
            source: resolved,
            named_files,
            positions,
            triangles,
        })
    }

    /// Splits each mesh object whose file has several parts into one object per part
    /// (`<name>/<part>`), and gives parts the file's materials where `materials = "file"`.
    pub(super) fn split_meshes(
        &self,
        f: &SceneFile,
        objects: &mut Vec<Object>,
        materials: &mut Vec<Material>,
        bands: &mut usize,
    ) -> Result<(), SceneError> {
        let models = self.models.take();
        if models.is_empty() {
            return Ok(());
        }
        let mut by_index: Vec<Option<Model>> = vec![None; objects.len()];
        for (i, m) in models {
            by_index[i] = Some(m);
        }
        let mut out = Vec::with_capacity(objects.len());
        for (i, obj) in std::mem::take(objects).into_iter().enumerate() {
            let (
                Some(model),
                Shape::Mesh {
                    source, named_files, ..
                },
            ) = (by_index[i].take(), &obj.shape)
            else {
                out.push(obj);
                continue;
            };
            let from_file = f.objects[i].materials == Some(MeshMaterials::File);
            if model.parts.len() < 2 && !from_file {
                out.push(obj);
                continue;
            }
            // Step: the file's materials, appended to the scene's as `<object>/<material>`
            let mut material_of = vec![None; model.materials.len()];
            if from_file {
                if *bands == 1 {
                    // one value per band means the same in every band: widen to RGB exactly
                    for m in materials.iter_mut() {
                        m.reflectance = vec![m.reflectance[0]; 3];
                        m.emission = vec![m.emission[0]; 3];
                    }
                    *bands = 3;
                }
                if *bands != 3 {
                    return Err(self.at(
                        &path!["objects", i, "materials"],
                        format!(
                            "object `{}` takes RGB materials from its file, but the scene's materials have {} bands",
                            obj.name, bands
                        ),
                        "file materials are RGB: give the scene's materials one value or three",
                    ));
                }
                for (k, m) in model.materials.iter().enumerate() {
                    let used = model.parts.iter().any(|p| p.material == Some(k));
                    if !used {
                        continue;
                    }
                    material_of[k] = Some(materials.len());
                    let spread = |v: [f64; 3]| v.to_vec();
                    materials.push(Material {
                        name: format!("{}/{}", obj.name, m.name),
                        reflectance: spread(m.reflectance),
                        emission: spread(m.radiance.map(|l| l * std::f64::consts::PI)),
                        two_sided: m.two_sided,
                    });
                }
            }
            // Step: one object per part
            let several = model.parts.len() > 1;
            for part in &model.parts {
                out.push(Object {
                    name: if several {
                        format!("{}/{}", obj.name, part.name)
                    } else {
                        obj.name.clone()
                    },
                    material: part.material.and_then(|k| material_of[k]).unwrap_or(obj.material),
                    shape: Shape::Mesh {
                        source: source.clone(),
                        named_files: named_files.clone(),
                        positions: part.mesh.positions.clone(),
                        triangles: part.mesh.triangles.clone(),
                    },
                    transform: obj.transform,
                    element_size: obj.element_size,
                });
            }
        }
        *objects = out;
        Ok(())
    }
}
