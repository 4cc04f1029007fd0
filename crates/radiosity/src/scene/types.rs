//! The scene file format, version 1, as Rust types. These types are the single source of the
//! JSON Schema (docs/scene.schema.json) and of the TOML parser; `scene::load` validates them into
//! a [`super::Scene`].

use schemars::JsonSchema;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

/// A radiosity scene file (TOML), format version 1. See docs/scene-format.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(title = "Radiosity scene, format version 1")]
pub struct SceneFile {
    /// Format version; 1 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("const" = 1, "default" = 1))]
    pub version: Option<u32>,
    /// Where the image is taken from.
    pub camera: CameraFile,
    /// Materials by name.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialFile>,
    /// The objects of the scene.
    #[serde(default)]
    pub objects: Vec<ObjectFile>,
    /// How surfaces are cut into elements.
    #[serde(default)]
    pub meshing: MeshingFile,
    /// How form factors are computed.
    #[serde(default)]
    pub form_factors: FormFactorsFile,
    /// How the radiosity equation is solved.
    #[serde(default)]
    pub solver: SolverFile,
    /// Hierarchical radiosity (solver method `hierarchical`, or `auto` on large scenes).
    #[serde(default)]
    pub hierarchical: HierarchicalFile,
    /// How the image is made.
    #[serde(default)]
    pub render: RenderFile,
}

/// A pinhole camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Eye position.
    pub eye: [f64; 3],
    /// A point the camera looks at.
    pub look_at: [f64; 3],
    /// Up direction (need not be perpendicular to the view direction); +y if omitted.
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees, in (0, 180).
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 180))]
    pub fov: f64,
    /// Image size in pixels, [width, height].
    pub resolution: [u32; 2],
}

fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// A value per colour band: one number (the same in every band) or a list, one per band.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum Bands {
    /// The same value in every band.
    Uniform(f64),
    /// One value per band (RGB: three).
    PerBand(Vec<f64>),
}

// Hand-written so that errors keep the span of the offending value (serde's untagged enums
// buffer the input and lose it) and say what is expected.
impl<'de> Deserialize<'de> for Bands {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct BandsVisitor;
        impl<'de> Visitor<'de> for BandsVisitor {
            type Value = Bands;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a list of numbers (one per band)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Bands, E> {
                Ok(Bands::Uniform(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Bands, E> {
                Ok(Bands::Uniform(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Bands, E> {
                Ok(Bands::Uniform(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Bands, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    values.push(v);
                }
                Ok(Bands::PerBand(values))
            }
        }
        deserializer.deserialize_any(BandsVisitor)
    }
}

/// A Lambertian material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    /// Diffuse reflectance ρ per band, each in [0, 1).
    pub reflectance: Bands,
    /// Radiant exitance E (W/m², or any consistent unit) per band: the E of B = E + ρFB.
    /// Give at most one of `emission` and `radiance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Bands")]
    pub emission: Option<Bands>,
    /// Emitted radiance L per band; the exitance is E = π·L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Bands")]
    pub radiance: Option<Bands>,
    /// Whether both sides of a surface reflect (and emit). Default: only the front, the side
    /// from which the vertices run counter-clockwise.
    #[serde(default)]
    pub two_sided: bool,
}

/// Scale, then rotate, then translate.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TransformFile {
    /// Uniform scale factor or per-axis factors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Scale")]
    pub scale: Option<Scale>,
    /// Rotation about an axis through the origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "RotateFile")]
    pub rotate: Option<RotateFile>,
    /// Translation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub translate: Option<[f64; 3]>,
}

/// A scale factor.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum Scale {
    /// The same factor on every axis.
    Uniform(f64),
    /// One factor per axis.
    PerAxis([f64; 3]),
}

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ScaleVisitor;
        impl<'de> Visitor<'de> for ScaleVisitor {
            type Value = Scale;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a list of three numbers [x, y, z]")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Scale, A::Error> {
                let mut v = [0.0; 3];
                for (i, slot) in v.iter_mut().enumerate() {
                    *slot = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &"three factors [x, y, z]"))?;
                }
                let mut extra = 0;
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(de::Error::invalid_length(3 + extra, &"three factors [x, y, z]"));
                }
                Ok(Scale::PerAxis(v))
            }
        }
        deserializer.deserialize_any(ScaleVisitor)
    }
}

/// A rotation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RotateFile {
    /// Rotation axis (any non-zero length).
    pub axis: [f64; 3],
    /// Angle in degrees, by the right-hand rule: counter-clockwise when the axis points at the
    /// viewer (90 about +z turns +x into +y).
    pub degrees: f64,
}

/// The kind of shape an object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectType {
    /// A planar polygon, convex or concave, with 3 or more `vertices`; its front is the side from
    /// which the vertices run counter-clockwise.
    Polygon,
    /// An axis-aligned box from `min` to `max` (before the transform) with six faces.
    Box,
    /// A triangle mesh read from `file`: Wavefront OBJ (with its MTL), glTF 2.0 (.gltf, .glb),
    /// PLY or STL, by extension.
    Mesh,
    // --- modeling kit, part A (docs/modeling.md): generated triangle meshes -----------------
    /// A sphere of `radius` about the origin (UV sphere, poles on z; `icosphere = true` for an
    /// icosphere).
    Sphere,
    /// A torus about the z axis: `major_radius` to the tube's centre, `minor_radius` of the tube.
    Torus,
    /// A cylinder of `radius` from z = 0 to z = `height`, closed by `caps` (default true).
    Cylinder,
    /// A cone of base `radius` at z = 0 and tip at z = `height` (a frustum with `top_radius`).
    Cone,
    /// A disk of `radius` in the xy plane, facing +z.
    Disk,
    /// A parametric surface: expressions `x`, `y`, `z` in s and t over `s_range` × `t_range`.
    Parametric,
    /// A height field z = f(x, y) over `x_range` × `y_range`: the expression `z`, or samples
    /// from `file` (a CSV grid or a greyscale PNG) scaled by `height`.
    Heightfield,
    /// A planar `profile` extruded along +z by `height`, with optional `twist` and `end_scale`.
    Extrude,
    /// A planar `profile` (x: distance from the axis, y: height) revolved about the z axis by
    /// `degrees`.
    Revolve,
    /// A planar `profile` swept along a `path` with rotation-minimizing frames.
    Sweep,
    /// The cone over a planar `profile` with its tip at `apex`.
    GeneralizedCone,
    /// An implicit surface f(x, y, z) = 0 of a built-in `shape`, meshed by marching cubes over
    /// `bounds` at a `resolution` or to a `tolerance`.
    Implicit,
    /// Constructive solid geometry: the `operation` applied to the closed solids `objects`.
    Csg,
}

impl ObjectType {
    /// Every object type, in the order of the documentation.
    pub const ALL: [ObjectType; 16] = [
        ObjectType::Polygon,
        ObjectType::Box,
        ObjectType::Mesh,
        ObjectType::Sphere,
        ObjectType::Torus,
        ObjectType::Cylinder,
        ObjectType::Cone,
        ObjectType::Disk,
        ObjectType::Parametric,
        ObjectType::Heightfield,
        ObjectType::Extrude,
        ObjectType::Revolve,
        ObjectType::Sweep,
        ObjectType::GeneralizedCone,
        ObjectType::Implicit,
        ObjectType::Csg,
    ];

    /// The name used for `type` in scene files.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectType::Polygon => "polygon",
            ObjectType::Box => "box",
            ObjectType::Mesh => "mesh",
            ObjectType::Sphere => "sphere",
            ObjectType::Torus => "torus",
            ObjectType::Cylinder => "cylinder",
            ObjectType::Cone => "cone",
            ObjectType::Disk => "disk",
            ObjectType::Parametric => "parametric",
            ObjectType::Heightfield => "heightfield",
            ObjectType::Extrude => "extrude",
            ObjectType::Revolve => "revolve",
            ObjectType::Sweep => "sweep",
            ObjectType::GeneralizedCone => "generalized-cone",
            ObjectType::Implicit => "implicit",
            ObjectType::Csg => "csg",
        }
    }

    /// Whether the shape is generated by the modeling kit (and takes the tessellation keys).
    pub fn is_generated(self) -> bool {
        !matches!(self, ObjectType::Polygon | ObjectType::Box | ObjectType::Mesh)
    }

    /// The shape keys this type requires. (`heightfield` needs one of `z` and `file`, checked
    /// by the loader.)
    pub fn required_keys(self) -> &'static [&'static str] {
        match self {
            ObjectType::Polygon => &["vertices"],
            ObjectType::Box => &["min", "max"],
            ObjectType::Mesh => &["file"],
            ObjectType::Sphere | ObjectType::Disk => &["radius"],
            ObjectType::Torus => &["major_radius", "minor_radius"],
            ObjectType::Cylinder | ObjectType::Cone => &["radius", "height"],
            ObjectType::Parametric => &["x", "y", "z", "s_range", "t_range"],
            ObjectType::Heightfield => &["x_range", "y_range"],
            ObjectType::Extrude => &["profile", "height"],
            ObjectType::Revolve => &["profile"],
            ObjectType::Sweep => &["profile", "path"],
            ObjectType::GeneralizedCone => &["profile", "apex"],
            ObjectType::Implicit => &["shape"],
            ObjectType::Csg => &["operation", "objects"],
        }
    }

    /// The shape keys this type accepts (required or optional).
    pub fn shape_keys(self) -> &'static [&'static str] {
        match self {
            ObjectType::Polygon => &["vertices"],
            ObjectType::Box => &["min", "max", "inward"],
            ObjectType::Mesh => &["file", "materials"],
            ObjectType::Sphere => &["radius", "icosphere", "tolerance", "angle_tolerance", "segments"],
            ObjectType::Torus => &[
                "major_radius",
                "minor_radius",
                "tolerance",
                "angle_tolerance",
                "segments",
            ],
            ObjectType::Cylinder => &["radius", "height", "caps", "tolerance", "angle_tolerance", "segments"],
            ObjectType::Cone => &[
                "radius",
                "height",
                "top_radius",
                "caps",
                "tolerance",
                "angle_tolerance",
                "segments",
            ],
            ObjectType::Disk => &["radius", "tolerance", "angle_tolerance", "segments"],
            ObjectType::Parametric => &[
                "x",
                "y",
                "z",
                "s_range",
                "t_range",
                "tolerance",
                "angle_tolerance",
                "segments",
            ],
            ObjectType::Heightfield => &[
                "z",
                "file",
                "height",
                "x_range",
                "y_range",
                "tolerance",
                "angle_tolerance",
                "segments",
            ],
            ObjectType::Extrude => &[
                "profile",
                "height",
                "twist",
                "end_scale",
                "caps",
                "tolerance",
                "angle_tolerance",
                "segments",
            ],
            ObjectType::Revolve => &["profile", "degrees", "caps", "tolerance", "angle_tolerance", "segments"],
            ObjectType::Sweep => &[
                "profile",
                "path",
                "twist",
                "end_scale",
                "caps",
                "tolerance",
                "angle_tolerance",
                "segments",
            ],
            ObjectType::GeneralizedCone => &["profile", "apex", "caps", "tolerance", "angle_tolerance", "segments"],
            ObjectType::Implicit => &[
                "shape",
                "center",
                "radius",
                "minor_radius",
                "axis",
                "parts",
                "blend_radius",
                "bounds",
                "resolution",
                "tolerance",
                "f",
            ],
            ObjectType::Csg => &["operation", "objects"],
        }
    }
}

/// Keys every object accepts, whatever its `type`.
pub const OBJECT_COMMON_KEYS: [&str; 5] = ["name", "type", "material", "transform", "element_size"];

/// Keys that belong to some object types only.
pub const OBJECT_SHAPE_KEYS: [&str; 39] = [
    "vertices",
    "min",
    "max",
    "inward",
    "file",
    // formats (issue 6)
    "materials",
    // modeling kit, part A
    "radius",
    "major_radius",
    "minor_radius",
    "top_radius",
    "height",
    "icosphere",
    "caps",
    "x",
    "y",
    "z",
    "s_range",
    "t_range",
    "x_range",
    "y_range",
    "profile",
    "path",
    "twist",
    "end_scale",
    "degrees",
    "apex",
    "tolerance",
    "angle_tolerance",
    "segments",
    // implicit and csg (modeling kit, part B); `radius`, `minor_radius` and `tolerance` are shared
    "shape",
    "center",
    "axis",
    "parts",
    "blend_radius",
    "bounds",
    "resolution",
    "operation",
    "objects",
    "f",
];

/// The object schema's per-type rules, generated from [`ObjectType::shape_keys`] and
/// [`ObjectType::required_keys`]: each type requires its keys and forbids the other types'.
fn object_type_rules(schema: &mut schemars::Schema) {
    let rules: Vec<serde_json::Value> = ObjectType::ALL
        .iter()
        .map(|t| {
            let forbidden: serde_json::Map<String, serde_json::Value> = OBJECT_SHAPE_KEYS
                .iter()
                .filter(|k| !t.shape_keys().contains(k))
                .map(|k| (k.to_string(), serde_json::Value::Bool(false)))
                .collect();
            let mut then = serde_json::json!({ "required": t.required_keys(), "properties": forbidden });
            if *t == ObjectType::Heightfield {
                then["oneOf"] = serde_json::json!([{ "required": ["z"] }, { "required": ["file"] }]);
            }
            serde_json::json!({ "if": { "properties": { "type": { "const": t.as_str() } } }, "then": then })
        })
        .collect();
    schema.insert("allOf".into(), serde_json::Value::Array(rules));
}

/// Where a mesh object's materials come from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum MeshMaterials {
    /// Every face gets the object's `material`.
    #[default]
    Scene,
    /// Faces get the file's own materials (OBJ/MTL `Kd` and `Ke`; glTF base colour, emission
    /// and `doubleSided`); faces without one, and PLY and STL files, get `material`.
    File,
}

/// The built-in shapes of an `implicit` object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ImplicitShape {
    /// The sphere of `radius` about `center`.
    Sphere,
    /// The torus about `axis` through `center`: ring radius `radius`, tube radius `minor_radius`.
    Torus,
    /// The smooth union of the `parts` (signed distances joined by a polynomial smooth minimum
    /// of `blend_radius`).
    Blend,
    /// Metaballs: the `parts` as soft objects (Wyvill); an isolated part keeps its own size,
    /// parts closer than about twice their size flow together.
    Metaballs,
    /// The zero set of the expression `f` in x, y, z (inside where it is negative), meshed over
    /// `bounds` (required).
    Expression,
}

/// The shape of one part of a `blend` or `metaballs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum PartShape {
    /// A sphere: `center`, `radius`.
    Sphere,
    /// A torus: `center`, `radius` (of the ring), `minor_radius` (of the tube), `axis`.
    Torus,
}

/// One part of a `blend` or `metaballs` implicit object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImplicitPartFile {
    /// `sphere` or `torus`.
    pub shape: PartShape,
    /// Centre; the origin if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub center: Option<[f64; 3]>,
    /// Sphere radius, or the radius of a torus's ring (> 0).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub radius: f64,
    /// Torus only (required): radius of the tube, > 0 and less than `radius`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub minor_radius: Option<f64>,
    /// Torus only: direction of its axis; +y if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub axis: Option<[f64; 3]>,
}

/// A CSG operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum CsgOperation {
    /// Everything inside any operand.
    Union,
    /// Inside the first operand and outside all the others.
    Difference,
    /// Inside every operand.
    Intersection,
}

/// One object of the scene. `type` chooses the shape and which of the shape keys apply:
/// `polygon` takes `vertices`; `box` takes `min`, `max` and optionally `inward`; `mesh` takes
/// `file`; the generated shapes take the keys listed in docs/modeling.md. The other shape keys
/// must be absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(transform = object_type_rules)]
pub struct ObjectFile {
    /// Name used in messages and exports; `<type><index>` if omitted (`polygon3` for the
    /// fourth object, counting from 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub name: Option<String>,
    /// The kind of shape: `polygon`, `box`, `mesh`, a generated shape (`sphere`, `torus`,
    /// `cylinder`, `cone`, `disk`, `parametric`, `heightfield`, `extrude`, `revolve`, `sweep`,
    /// `generalized-cone`), `implicit` or `csg`.
    #[serde(rename = "type")]
    pub kind: ObjectType,
    /// Name of a material in `[materials]`. Required, except for the operands of a `csg`, which
    /// take the material of the `csg` object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub material: Option<String>,
    /// Optional placement: scale, then rotate, then translate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "TransformFile")]
    pub transform: Option<TransformFile>,
    /// Largest element edge for this object, overriding `meshing.element_size`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub element_size: Option<f64>,
    /// `polygon` only (required): the vertices in order, at least 3, all in one plane,
    /// counter-clockwise seen from the front.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<[f64; 3]>", extend("minItems" = 3))]
    pub vertices: Option<Vec<[f64; 3]>>,
    /// `box` only (required): the lowest corner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub min: Option<[f64; 3]>,
    /// `box` only (required): the highest corner; larger than `min` on every axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub max: Option<[f64; 3]>,
    /// `box` only: faces point into the box (a room) rather than out of it (a block);
    /// false if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool", extend("default" = false))]
    pub inward: Option<bool>,
    /// `mesh` only (required): path of the model file (.obj, .gltf, .glb, .ply, .stl), relative
    /// to the scene file's folder. Its triangles face the side from which they run
    /// counter-clockwise. A file with several parts (OBJ objects and groups, glTF nodes) gives
    /// one object per part, named `<name>/<part>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub file: Option<String>,
    /// `mesh` only: `scene` (every face gets `material`; the default) or `file` (faces take the
    /// file's materials, `material` is the fallback).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "MeshMaterials", extend("default" = "scene"))]
    pub materials: Option<MeshMaterials>,

    // --- modeling kit, part A (docs/modeling.md) ------------------------------------------
    /// `sphere`, `cylinder`, `cone`, `disk`: the radius (of the base, for a cone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub radius: Option<f64>,
    /// `torus`: distance from the axis to the centre of the tube.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub major_radius: Option<f64>,
    /// `torus`: radius of the tube, less than `major_radius`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub minor_radius: Option<f64>,
    /// `cone`: radius at the top (a frustum); 0 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("minimum" = 0))]
    pub top_radius: Option<f64>,
    /// `cylinder`, `cone`, `extrude`: height along +z. `heightfield` from a file: heights are
    /// multiplied by it (a PNG's grey levels run from 0 to 1); 1 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub height: Option<f64>,
    /// `sphere`: an icosphere instead of a UV sphere; false if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool", extend("default" = false))]
    pub icosphere: Option<bool>,
    /// `cylinder`, `cone`, `extrude`, `revolve`, `sweep`, `generalized-cone`: close the ends
    /// with planar caps. Default: where the result is then closed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool")]
    pub caps: Option<bool>,
    /// `parametric` (required): x(s, t), an expression.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub x: Option<String>,
    /// `parametric` (required): y(s, t), an expression.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub y: Option<String>,
    /// `parametric` (required): z(s, t). `heightfield`: z(x, y) (or give `file`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub z: Option<String>,
    /// `parametric` (required): [first, last] value of s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 2]")]
    pub s_range: Option<[f64; 2]>,
    /// `parametric` (required): [first, last] value of t.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 2]")]
    pub t_range: Option<[f64; 2]>,
    /// `heightfield` (required): [first, last] x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 2]")]
    pub x_range: Option<[f64; 2]>,
    /// `heightfield` (required): [first, last] y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 2]")]
    pub y_range: Option<[f64; 2]>,
    /// `extrude`, `revolve`, `sweep`, `generalized-cone` (required): the planar profile, a
    /// curve in the xy plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "CurveFile")]
    pub profile: Option<CurveFile>,
    /// `sweep` (required): the path the profile follows, a curve.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "CurveFile")]
    pub path: Option<CurveFile>,
    /// `extrude`, `sweep`: turn of the profile from start to end, degrees (counter-clockwise
    /// about the direction of travel); 0 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("default" = 0))]
    pub twist: Option<f64>,
    /// `extrude`, `sweep`: scale of the profile at the end (1 at the start); 1 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("minimum" = 0, "default" = 1))]
    pub end_scale: Option<f64>,
    /// `revolve`: angle of revolution in degrees, in (0, 360]; 360 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("default" = 360))]
    pub degrees: Option<f64>,
    /// `generalized-cone` (required): the tip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub apex: Option<[f64; 3]>,
    /// Generated shapes: largest distance from the true surface, in world units, overriding
    /// `meshing.tolerance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub tolerance: Option<f64>,
    /// Generated shapes: largest turn between neighbouring segments, degrees, overriding
    /// `meshing.angle_tolerance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0, "maximum" = 180))]
    pub angle_tolerance: Option<f64>,
    /// Generated shapes: a fixed number of segments instead of the tolerances, one number or
    /// [along the profile (u, around), along the path (v)].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Segments")]
    pub segments: Option<Segments>,

    // --- implicit (issue 5, part B) ---
    /// `implicit` only (required): `sphere`, `torus`, `blend` or `metaballs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "ImplicitShape")]
    pub shape: Option<ImplicitShape>,
    /// `implicit` sphere or torus: the centre; the origin if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub center: Option<[f64; 3]>,
    /// `implicit` sphere or torus (required): the sphere's radius, or the radius of the torus's
    /// `implicit` torus: direction of its axis; +y if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 3]")]
    pub axis: Option<[f64; 3]>,
    /// `implicit` blend or metaballs (required): the parts, at least one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<ImplicitPartFile>", extend("minItems" = 1))]
    pub parts: Option<Vec<ImplicitPartFile>>,
    /// `implicit` blend (required): how far apart parts start to flow together (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub blend_radius: Option<f64>,
    /// `implicit`: the box meshed, `[[x, y, z], [x, y, z]]` (lowest, highest corner); the shape's
    /// own bounds grown by 5% if omitted. A surface that leaves the box is capped at its faces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[[f64; 3]; 2]")]
    pub bounds: Option<[[f64; 3]; 2]>,
    /// `implicit`: grid cells along the longest side of `bounds`, 2 to 1024; give this or
    /// `tolerance`; 64 if neither.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("minimum" = 2, "maximum" = 1024))]
    pub resolution: Option<u32>,
    /// `implicit`: largest distance of the mesh from the true surface (scene units, > 0); the grid
    /// `csg` only (required): `union`, `difference` (the first operand minus all others) or
    /// `intersection`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "CsgOperation")]
    pub operation: Option<CsgOperation>,
    /// `csg` only (required): the operands, closed solids written as inline object tables
    /// (any type but `polygon`, each with its own `transform`, no `material`); nestable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<ObjectFile>", extend("minItems" = 1))]
    pub objects: Option<Vec<ObjectFile>>,
    /// `implicit` with `shape = "expression"` (required): f(x, y, z), an expression whose zero set
    /// is the surface, negative inside (e.g. `"x^2 + y^2 + z^2 - 1"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub f: Option<String>,
}

impl ObjectFile {
    /// The shape keys given in this object (in the order of [`OBJECT_SHAPE_KEYS`]).
    pub fn present_shape_keys(&self) -> Vec<&'static str> {
        let present = [
            self.vertices.is_some(),
            self.min.is_some(),
            self.max.is_some(),
            self.inward.is_some(),
            self.file.is_some(),
            self.materials.is_some(),
            self.radius.is_some(),
            self.major_radius.is_some(),
            self.minor_radius.is_some(),
            self.top_radius.is_some(),
            self.height.is_some(),
            self.icosphere.is_some(),
            self.caps.is_some(),
            self.x.is_some(),
            self.y.is_some(),
            self.z.is_some(),
            self.s_range.is_some(),
            self.t_range.is_some(),
            self.x_range.is_some(),
            self.y_range.is_some(),
            self.profile.is_some(),
            self.path.is_some(),
            self.twist.is_some(),
            self.end_scale.is_some(),
            self.degrees.is_some(),
            self.apex.is_some(),
            self.tolerance.is_some(),
            self.angle_tolerance.is_some(),
            self.segments.is_some(),
            self.shape.is_some(),
            self.center.is_some(),
            self.axis.is_some(),
            self.parts.is_some(),
            self.blend_radius.is_some(),
            self.bounds.is_some(),
            self.resolution.is_some(),
            self.operation.is_some(),
            self.objects.is_some(),
            self.f.is_some(),
        ];
        OBJECT_SHAPE_KEYS
            .iter()
            .zip(present)
            .filter(|(_, p)| *p)
            .map(|(k, _)| *k)
            .collect()
    }
}

/// A segment count: one number, or two ([along the profile, along the path]).
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum Segments {
    /// The same count in both directions.
    Uniform(u32),
    /// [along the profile (u, around), along the path (v)].
    PerDirection([u32; 2]),
}

impl<'de> Deserialize<'de> for Segments {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Segments;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a whole number or a list of two whole numbers")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Segments, E> {
                u32::try_from(v)
                    .map(Segments::Uniform)
                    .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Segments, E> {
                u32::try_from(v)
                    .map(Segments::Uniform)
                    .map_err(|_| E::invalid_value(de::Unexpected::Unsigned(v), &self))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Segments, A::Error> {
                let a: u32 = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(0, &self))?;
                let b: u32 = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(1, &self))?;
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(3, &self));
                }
                Ok(Segments::PerDirection([a, b]))
            }
        }
        deserializer.deserialize_any(V)
    }
}

/// The kind of curve in a `profile` or `path` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum CurveType {
    /// Straight line from `from` to `to`.
    Segment,
    /// Straight pieces through `points` (closed with `closed = true`).
    Polyline,
    /// Circle of `radius` about `center` ([0, 0] if omitted) in the xy plane.
    Circle,
    /// Arc of `radius` about `center` from `start` to `end` degrees (counter-clockwise from +x).
    Arc,
    /// Bézier curve with control `points`.
    Bezier,
    /// B-spline of `degree` (3 if omitted) with control `points`, clamped uniform knots or
    /// `knots`; periodic with `closed = true`.
    Bspline,
    /// Centripetal Catmull–Rom spline through `points` (closed with `closed = true`).
    CatmullRom,
    /// Helix of `radius` about the z axis, rising `pitch` per turn, `turns` turns.
    Helix,
    /// The twisted cubic (t, t², t³) for t in `range` ([-1, 1] if omitted).
    TwistedCubic,
    /// (x(t), y(t), z(t)) from the expressions `x`, `y`, `z` (0 if omitted) for t in `range`.
    Parametric,
    /// y = f(x) from the expression `f` for x in `range`.
    Explicit,
    /// The longest component of f(x, y) = 0 (expression `f`) within `bounds`, traced by marching
    /// squares on `resolution` cells (64 if omitted).
    Implicit,
    /// Least-squares B-spline fitted to the points of the CSV `file`, with `control_points` or
    /// a `smoothing` factor.
    Fit,
}

/// A curve, given inline: `{ type = "circle", radius = 1 }`. Points have 2 (x, y) or 3
/// coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CurveFile {
    /// The kind of curve.
    #[serde(rename = "type")]
    pub kind: CurveType,
    /// `polyline`, `bezier`, `bspline`, `catmull-rom`: the points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<Vec<f64>>")]
    pub points: Option<Vec<Vec<f64>>>,
    /// `polyline`, `bspline`, `catmull-rom`, `fit`: join the end to the start; false if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool")]
    pub closed: Option<bool>,
    /// `segment`: the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>")]
    pub from: Option<Vec<f64>>,
    /// `segment`: the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>")]
    pub to: Option<Vec<f64>>,
    /// `circle`, `arc`, `helix`: the radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub radius: Option<f64>,
    /// `circle`, `arc`: the centre; the origin if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>")]
    pub center: Option<Vec<f64>>,
    /// `arc`: start angle, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub start: Option<f64>,
    /// `arc`: end angle, degrees (more than `start`: counter-clockwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub end: Option<f64>,
    /// `bspline`, `fit`: the degree, 1 to 5; 3 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32")]
    pub degree: Option<u32>,
    /// `bspline`: the knot vector (points + degree + 1 non-decreasing numbers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>")]
    pub knots: Option<Vec<f64>>,
    /// `helix`: rise per turn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub pitch: Option<f64>,
    /// `helix`: number of turns.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub turns: Option<f64>,
    /// `parametric`: x(t).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub x: Option<String>,
    /// `parametric`: y(t).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub y: Option<String>,
    /// `parametric`: z(t); 0 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub z: Option<String>,
    /// `explicit`: f(x); `implicit`: f(x, y).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub f: Option<String>,
    /// `parametric`, `explicit`, `twisted-cubic`: [first, last] parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[f64; 2]")]
    pub range: Option<[f64; 2]>,
    /// `implicit`: [[x_min, y_min], [x_max, y_max]].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "[[f64; 2]; 2]")]
    pub bounds: Option<[[f64; 2]; 2]>,
    /// `implicit`: grid cells along the longer side of `bounds`; 64 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32")]
    pub resolution: Option<u32>,
    /// `fit`: CSV of points (x, y or x, y, z per line), relative to the scene file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub file: Option<String>,
    /// `fit`: number of control points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32")]
    pub control_points: Option<u32>,
    /// `fit`: largest sum of squared distances; the fewest control points that meet it are used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub smoothing: Option<f64>,
}

/// How surfaces are cut into elements.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MeshingFile {
    /// Largest element edge length, in scene units. If omitted: 1/20 of the scene's bounding
    /// diagonal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub element_size: Option<f64>,
    /// Generated shapes: largest distance between a surface and its triangles, in scene units.
    /// If omitted: 0.5% of each object's size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub tolerance: Option<f64>,
    /// Generated shapes: largest turn between neighbouring segments, degrees; 15 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0, "maximum" = 180, "default" = 15))]
    pub angle_tolerance: Option<f64>,
    /// Dense solvers: rounds of adaptive subdivision where the solved radiosity changes fast
    /// (shadow edges), each cutting the marked elements in four and solving again; 0 (the
    /// default) is off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("minimum" = 0, "maximum" = 6, "default" = 0))]
    pub adaptive_levels: Option<u32>,
    /// Dense solvers: an element is cut when a corner's radiosity differs from its own by more
    /// than this fraction of the larger of its value and the scene's mean; 0.1 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0, "default" = 0.1))]
    pub adaptive_threshold: Option<f64>,
}

/// Form-factor method.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum FormFactorMethod {
    /// Analytic point-to-polygon factor (Baum, Rushmeier & Winget 1989) integrated over the
    /// smaller element, times the visible fraction of rays between stratified points.
    #[default]
    Analytic,
    /// The differential formula cos θi cos θj / (π r²) A_j between element centres, times
    /// visibility of the centre ray: the simplest method, for comparison.
    Differential,
    /// A z-buffered hemicube at each element centre (Cohen & Greenberg 1985).
    Hemicube,
    /// Cosine-weighted rays over the hemisphere of each element centre (the Nusselt analog).
    Hemisphere,
    /// Area-to-area Monte Carlo: stratified point pairs with visibility rays.
    MonteCarlo,
    /// The exact unoccluded polygon-to-polygon factor by the double contour integral (Schröder &
    /// Hanrahan 1993), times the visible fraction of rays as for `analytic`.
    Exact,
}

/// How form factors are computed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FormFactorsFile {
    /// Method; `analytic` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "FormFactorMethod", extend("default" = "analytic"))]
    pub method: Option<FormFactorMethod>,
    /// Visibility rays per element pair (analytic, exact, monte-carlo), rounded up to a square;
    /// 16 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 16, "minimum" = 1))]
    pub visibility_rays: Option<u32>,
    /// Whether surfaces block each other; `true` if omitted. Off: every pair sees each other
    /// whole (the unobstructed view factor of thermal engineering).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool", extend("default" = true))]
    pub obstruction: Option<bool>,
    /// Hemicube resolution: pixels along the edge of the top face; 128 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 128, "minimum" = 2))]
    pub hemicube_resolution: Option<u32>,
    /// Rotate each receiver's hemicube by a random angle about its normal (against aliasing);
    /// `true` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool", extend("default" = true))]
    pub hemicube_rotate: Option<bool>,
    /// Hemisphere method: rays per element; 1024 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 1024, "minimum" = 1))]
    pub hemisphere_rays: Option<u32>,
    /// Monte-Carlo method: point pairs per element pair, rounded up to a square; 64 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 64, "minimum" = 1))]
    pub monte_carlo_samples: Option<u32>,
    /// Seed of the stratified jitter; results are identical for a seed whatever the thread count.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u64", extend("default" = 0))]
    pub seed: Option<u64>,
}

/// Solver method.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SolverMethod {
    /// Gauss–Seidel over the dense form-factor matrix for scenes of up to 10,000 elements (at the
    /// element size) whose matrix fits the memory budget; hierarchical radiosity beyond.
    #[default]
    Auto,
    /// Dense LU factorisation of (I − ρF), once per band.
    Direct,
    /// Jacobi gathering iteration.
    Jacobi,
    /// Gauss–Seidel gathering iteration.
    GaussSeidel,
    /// Progressive refinement: shoot from the element with the most unshot power first.
    Shooting,
    /// Hierarchical radiosity (Hanrahan, Salzman & Aupperle 1991): quadtrees over root patches,
    /// links refined by a BF oracle, gathering with push-pull. No dense matrix.
    Hierarchical,
}

impl SolverMethod {
    /// The name used in scene files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverMethod::Auto => "auto",
            SolverMethod::Direct => "direct",
            SolverMethod::Jacobi => "jacobi",
            SolverMethod::GaussSeidel => "gauss-seidel",
            SolverMethod::Shooting => "shooting",
            SolverMethod::Hierarchical => "hierarchical",
        }
    }
}

/// Hierarchical radiosity settings.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HierarchicalFile {
    /// Largest error a link (or all the links of a node together) may bring to the radiosity of
    /// its receiver, relative to that radiosity (but never to less than a tenth of the scene's
    /// mean radiosity); 0.05 if omitted. Smaller: more links, finer shadows, slower.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("default" = 0.05, "exclusiveMinimum" = 0))]
    pub tolerance: Option<f64>,
    /// Largest edge of a root patch (the top of each quadtree); 8 × the element size if omitted.
    /// Elements are never split below the element size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub root_size: Option<f64>,
    /// Visibility rays per link where a shadow could make the oracle refine it, rounded up to a
    /// square; 9 if omitted (other links get half as many per side, rounded up: 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 9, "minimum" = 1))]
    pub visibility_rays: Option<u32>,
    /// Refinement passes, each followed by a solve (the first refines by an estimate of the
    /// radiosity, the later ones by the solved radiosity); 2 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 2, "minimum" = 1))]
    pub refinements: Option<u32>,
}

/// How the radiosity equation is solved.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverFile {
    /// Method; `auto` if omitted (Gauss–Seidel for small scenes, hierarchical for large ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "SolverMethod", extend("default" = "auto"))]
    pub method: Option<SolverMethod>,
    /// Stop when the residual (largest |E + ρFB − B| over the largest B; for shooting the unshot
    /// power over the emitted power) falls below this; 1e-6 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("default" = 1e-6, "exclusiveMinimum" = 0))]
    pub tolerance: Option<f64>,
    /// Iteration cap (sweeps for gathering, shots for shooting); 10000 if omitted
    /// (1000 × elements + 1000 for shooting).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u64", extend("minimum" = 1))]
    pub max_iterations: Option<u64>,
    /// Largest memory the direct solver may use, in MiB; 2048 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u64", extend("default" = 2048, "minimum" = 1))]
    pub memory_budget_mib: Option<u64>,
    /// Over-relaxation factor ω of Gauss–Seidel, in (0, 2): B_i ← B_i + ω (gathered − B_i);
    /// 1 (plain Gauss–Seidel) if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("default" = 1.0, "exclusiveMinimum" = 0, "exclusiveMaximum" = 2))]
    pub relaxation: Option<f64>,
}

/// Image mode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum RenderMode {
    /// Radiosity interpolated from element vertex values: fast, noise-free, view-independent.
    #[default]
    Interpolate,
    /// Final gather per pixel: direct light with exact shadows plus one gathered bounce of the
    /// solved radiosity.
    Gather,
}

/// Tone-mapping curve applied after exposure, before the sRGB encoding.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ToneMapping {
    /// Clamp to [0, 1]: colours stay exact below white.
    #[default]
    Clamp,
    /// Reinhard's x / (1 + x).
    Reinhard,
    /// The ACES filmic fit of Narkowicz (2015).
    Aces,
}

/// How the image is made.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RenderFile {
    /// `interpolate` (default) or `gather`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "RenderMode", extend("default" = "interpolate"))]
    pub mode: Option<RenderMode>,
    /// Camera rays per pixel (stratified); 4 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 4, "minimum" = 1))]
    pub samples_per_pixel: Option<u32>,
    /// Exposure in stops: pixel values are multiplied by 2^exposure; 0 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("default" = 0.0))]
    pub exposure: Option<f64>,
    /// Tone mapping; `clamp` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "ToneMapping", extend("default" = "clamp"))]
    pub tone_mapping: Option<ToneMapping>,
    /// Gather mode: hemisphere rays per camera sample for the indirect bounce; 16 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 16, "minimum" = 1))]
    pub gather_rays: Option<u32>,
}
