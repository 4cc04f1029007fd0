//! Validation of the `implicit` and `csg` object types.

use super::{join, Cx, Seg, DOCS};
use crate::error::SceneError;
use crate::modeling::csg::{self, Operation};
use crate::modeling::implicit::{Detail, Field, Primitive, MAX_RESOLUTION};
use crate::modeling::trimesh::TriMesh;
use crate::scene::format::{
    CsgOperation, ImplicitPartFile, ImplicitShape, MeshingFile, ObjectFile, ObjectType, PartShape,
};
use crate::scene::Shape;
use glam::DVec3;

/// Default grid when neither `resolution` nor `tolerance` is given.
const DEFAULT_RESOLUTION: u32 = 64;

impl Cx<'_> {
    /// A positive, finite length at `path`.
    fn positive_key(&self, path: &[Seg], name: &str, key: &str, v: f64) -> Result<f64, SceneError> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(self.at(
                path,
                format!("`{key}` of `{name}` must be positive, not {v}"),
                format!("`{key}` is a length in scene units, greater than 0"),
            ))
        }
    }

    fn unit_axis(&self, path: &[Seg], name: &str, axis: Option<[f64; 3]>) -> Result<DVec3, SceneError> {
        let a = axis.map_or(DVec3::Y, DVec3::from_array);
        let len = a.length();
        if len > 0.0 && len.is_finite() {
            Ok(a / len)
        } else {
            Err(self.at(
                path,
                format!("torus `{name}` has a zero `axis`"),
                "`axis` is the direction of the torus's axis (any length but 0), e.g. [0, 1, 0]",
            ))
        }
    }

    /// Keys given that the shape does not use: an error at the first.
    fn unused_keys(&self, base: &[Seg], name: &str, what: &str, given: &[(&str, bool)]) -> Result<(), SceneError> {
        if let Some((key, _)) = given.iter().find(|(_, present)| *present) {
            return Err(self.at_key(
                &join(base, [Seg::from(*key)]),
                format!("`{key}` is not used by {what} (object `{name}`)"),
                format!("remove `{key}`; see {DOCS} for the keys of each implicit shape"),
            ));
        }
        Ok(())
    }

    fn torus(
        &self,
        base: &[Seg],
        name: &str,
        center: DVec3,
        radius: f64,
        minor: Option<f64>,
        axis: Option<[f64; 3]>,
    ) -> Result<Primitive, SceneError> {
        let Some(minor) = minor else {
            return Err(self.at(
                base,
                format!("torus `{name}` has no `minor_radius`"),
                "a torus needs `radius` (of its ring) and `minor_radius` (of its tube), e.g. \
                 `radius = 1, minor_radius = 0.25`",
            ));
        };
        let mp = join(base, [Seg::from("minor_radius")]);
        let minor = self.positive_key(&mp, name, "minor_radius", minor)?;
        if minor >= radius {
            return Err(self.at(
                &mp,
                format!("torus `{name}`: `minor_radius` = {minor} is not less than `radius` = {radius}"),
                "the tube's radius must be smaller than the ring's, or the torus has no hole",
            ));
        }
        let axis = self.unit_axis(&join(base, [Seg::from("axis")]), name, axis)?;
        Ok(Primitive::Torus {
            center,
            axis,
            major: radius,
            minor,
        })
    }

    fn part(&self, base: &[Seg], name: &str, p: &ImplicitPartFile) -> Result<Primitive, SceneError> {
        let center = p.center.map_or(DVec3::ZERO, DVec3::from_array);
        let radius = self.positive_key(&join(base, [Seg::from("radius")]), name, "radius", p.radius)?;
        match p.shape {
            PartShape::Sphere => {
                let what = "a sphere part";
                self.unused_keys(
                    base,
                    name,
                    what,
                    &[("minor_radius", p.minor_radius.is_some()), ("axis", p.axis.is_some())],
                )?;
                Ok(Primitive::Sphere { center, radius })
            }
            PartShape::Torus => self.torus(base, name, center, radius, p.minor_radius, p.axis),
        }
    }

    /// An `implicit` object's shape.
    pub(super) fn implicit(&self, base: &[Seg], name: &str, o: &ObjectFile) -> Result<Shape, SceneError> {
        // Step: the field of the shape
        let field = self.implicit_field(base, name, o)?;

        if let (Field::Expression(_), None) = (&field, o.bounds) {
            return Err(self.at(
                base,
                format!("implicit `{name}` (an expression) has no `bounds`"),
                "an expression has no extent of its own: give the box to mesh, e.g. `bounds = [[-1, -1, -1], [1, 1, 1]]`",
            ));
        }
        // Step: the box and the sampling density
        let (lo, hi) = match o.bounds {
            Some([a, b]) => {
                let (lo, hi) = (DVec3::from_array(a), DVec3::from_array(b));
                for (axis, label) in ["x", "y", "z"].iter().enumerate() {
                    if lo[axis] >= hi[axis] {
                        return Err(self.at(
                            &join(base, [Seg::from("bounds"), Seg::Index(1), Seg::Index(axis)]),
                            format!(
                                "implicit `{name}`: bounds {label} from {} to {} is empty",
                                lo[axis], hi[axis]
                            ),
                            "`bounds` is [[lowest x, y, z], [highest x, y, z]], the highest above the \
                             lowest on every axis",
                        ));
                    }
                }
                (lo, hi)
            }
            None => {
                let (lo, hi) = field.bounds();
                let margin = (hi - lo) * 0.05;
                (lo - margin, hi + margin)
            }
        };
        let detail = match (o.resolution, o.tolerance) {
            (Some(_), Some(_)) => {
                return Err(self.at_key(
                    &join(base, [Seg::from("tolerance")]),
                    format!("implicit `{name}` gives both `resolution` and `tolerance`"),
                    "give one: `resolution` fixes the grid, `tolerance` refines it until the mesh is that \
                     close to the surface",
                ))
            }
            (Some(n), None) => {
                if !(2..=MAX_RESOLUTION).contains(&n) {
                    return Err(self.at(
                        &join(base, [Seg::from("resolution")]),
                        format!("implicit `{name}`: `resolution` = {n} is outside 2 to {MAX_RESOLUTION}"),
                        "`resolution` is the number of grid cells along the longest side of `bounds`",
                    ));
                }
                Detail::Resolution(n)
            }
            (None, Some(t)) => {
                Detail::Tolerance(self.positive_key(&join(base, [Seg::from("tolerance")]), name, "tolerance", t)?)
            }
            (None, None) => Detail::Resolution(DEFAULT_RESOLUTION),
        };
        Ok(Shape::Implicit { field, lo, hi, detail })
    }

    /// The field of an `implicit` object: a sphere or torus, an expression, or the parts of a
    /// blend or metaballs.
    fn implicit_field(&self, base: &[Seg], name: &str, o: &ObjectFile) -> Result<Field, SceneError> {
        let shape = o.shape.unwrap_or(ImplicitShape::Sphere);
        let center = o.center.map_or(DVec3::ZERO, DVec3::from_array);
        let need_radius = || match o.radius {
            Some(r) => self.positive_key(&join(base, [Seg::from("radius")]), name, "radius", r),
            None => Err(self.at(
                base,
                format!("implicit `{name}` has no `radius`"),
                "a sphere or torus needs `radius`, e.g. `radius = 1`",
            )),
        };
        Ok(match shape {
            ImplicitShape::Sphere | ImplicitShape::Torus => {
                let what = if shape == ImplicitShape::Sphere {
                    "a sphere"
                } else {
                    "a torus"
                };
                self.unused_keys(
                    base,
                    name,
                    what,
                    &[
                        ("parts", o.parts.is_some()),
                        ("blend_radius", o.blend_radius.is_some()),
                        ("f", o.f.is_some()),
                    ],
                )?;
                let radius = need_radius()?;
                if shape == ImplicitShape::Sphere {
                    self.unused_keys(
                        base,
                        name,
                        what,
                        &[("minor_radius", o.minor_radius.is_some()), ("axis", o.axis.is_some())],
                    )?;
                    Field::Primitive(Primitive::Sphere { center, radius })
                } else {
                    Field::Primitive(self.torus(base, name, center, radius, o.minor_radius, o.axis)?)
                }
            }
            ImplicitShape::Expression => {
                self.unused_keys(
                    base,
                    name,
                    "an expression",
                    &[
                        ("center", o.center.is_some()),
                        ("radius", o.radius.is_some()),
                        ("minor_radius", o.minor_radius.is_some()),
                        ("axis", o.axis.is_some()),
                        ("parts", o.parts.is_some()),
                        ("blend_radius", o.blend_radius.is_some()),
                    ],
                )?;
                let Some(text) = o.f.as_deref() else {
                    return Err(self.at(
                        base,
                        format!("implicit `{name}` (an expression) has no `f`"),
                        "give f(x, y, z), negative inside, e.g. `f = \"x^2 + y^2 + z^2 - 1\"`",
                    ));
                };
                let expr = self.expression(&join(base, [Seg::from("f")]), text, &["x", "y", "z"], name)?;
                Field::Expression(Box::new(expr))
            }
            ImplicitShape::Blend | ImplicitShape::Metaballs => {
                let blend = shape == ImplicitShape::Blend;
                let what = if blend { "a blend" } else { "metaballs" };
                self.unused_keys(
                    base,
                    name,
                    what,
                    &[
                        ("center", o.center.is_some()),
                        ("radius", o.radius.is_some()),
                        ("minor_radius", o.minor_radius.is_some()),
                        ("axis", o.axis.is_some()),
                        ("blend_radius", !blend && o.blend_radius.is_some()),
                        ("f", o.f.is_some()),
                    ],
                )?;
                let pp = join(base, [Seg::from("parts")]);
                let list = o.parts.as_deref().unwrap_or_default();
                if list.is_empty() {
                    return Err(self.at(
                        &pp,
                        format!("implicit `{name}` ({what}) has no `parts`"),
                        "list the parts as inline tables, e.g. `parts = [{ shape = \"sphere\", center = [0, 0, 0], \
                         radius = 1 }, { shape = \"sphere\", center = [1.2, 0, 0], radius = 0.8 }]`",
                    ));
                }
                let parts = list
                    .iter()
                    .enumerate()
                    .map(|(i, p)| self.part(&join(&pp, [Seg::Index(i)]), name, p))
                    .collect::<Result<Vec<_>, _>>()?;
                if blend {
                    let radius = match o.blend_radius {
                        Some(k) => {
                            self.positive_key(&join(base, [Seg::from("blend_radius")]), name, "blend_radius", k)?
                        }
                        None => {
                            return Err(self.at(
                                base,
                                format!("blend `{name}` has no `blend_radius`"),
                                "`blend_radius` is how far apart two parts start to flow together, e.g. \
                                 `blend_radius = 0.3`",
                            ))
                        }
                    };
                    Field::Blend { parts, radius }
                } else {
                    Field::Metaballs { parts }
                }
            }
        })
    }

    /// A `csg` object's shape: its operands, validated recursively.
    pub(super) fn csg(
        &self,
        base: &[Seg],
        name: &str,
        o: &ObjectFile,
        materials: &[&str],
        material: usize,
        meshing: &MeshingFile,
    ) -> Result<Shape, SceneError> {
        let operation = match o.operation.unwrap_or(CsgOperation::Union) {
            CsgOperation::Union => Operation::Union,
            CsgOperation::Difference => Operation::Difference,
            CsgOperation::Intersection => Operation::Intersection,
        };
        let op_path = join(base, [Seg::from("objects")]);
        let list = o.objects.as_deref().unwrap_or_default();
        if list.is_empty() {
            return Err(self.at(
                &op_path,
                format!("csg `{name}` has no operands"),
                "list the solids as inline tables, e.g. `objects = [{ type = \"box\", min = [0, 0, 0], max = [1, 1, 1] \
                 }, { type = \"implicit\", shape = \"sphere\", center = [1, 1, 1], radius = 0.6 }]`",
            ));
        }
        let mut operands = Vec::with_capacity(list.len());
        for (i, op) in list.iter().enumerate() {
            let p = join(&op_path, [Seg::Index(i)]);
            let op_name = op
                .name
                .clone()
                .unwrap_or_else(|| format!("{name}.{}{i}", op.kind.as_str()));
            // Step: only solids: a polygon encloses nothing, an inward box is inside out
            if op.kind == ObjectType::Polygon {
                return Err(self.at(
                    &join(&p, [Seg::from("type")]),
                    format!("operand `{op_name}` of csg `{name}` is a polygon, which is not a closed solid"),
                    "CSG needs closed solids: a box, a closed mesh, an implicit surface or another csg",
                ));
            }
            if op.kind == ObjectType::Box && op.inward == Some(true) {
                return Err(self.at(
                    &join(&p, [Seg::from("inward")]),
                    format!("operand `{op_name}` of csg `{name}` is an inward box, a solid turned inside out"),
                    "remove `inward = true`: a CSG operand's faces must point out of it",
                ));
            }
            let operand = self.object_at(
                &p,
                op_name.clone(),
                op,
                materials,
                Some((name, material)),
                None,
                meshing,
            )?;
            // Step: a mesh file must be closed (checked here to point at its `file`)
            if let Shape::Mesh {
                positions, triangles, ..
            } = &operand.shape
            {
                let mesh = TriMesh::new(positions.clone(), triangles.clone());
                if let Err(crate::error::Error::Object { message, hint, .. }) = csg::check_solid(&op_name, &mesh) {
                    return Err(self.at(
                        &join(&p, [Seg::from("file")]),
                        format!("operand `{op_name}` of csg `{name}`: {message}"),
                        hint,
                    ));
                }
            }
            operands.push(operand);
        }
        Ok(Shape::Csg { operation, operands })
    }
}
