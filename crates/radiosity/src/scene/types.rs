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
    /// A triangle mesh read from the Wavefront OBJ `file`.
    Mesh,
    /// An implicit surface f(x, y, z) = 0 of a built-in `shape`, meshed by marching cubes over
    /// `bounds` at a `resolution` or to a `tolerance`.
    Implicit,
    /// Constructive solid geometry: the `operation` applied to the closed solids `objects`.
    Csg,
}

impl ObjectType {
    /// Every object type, in the order of the documentation.
    pub const ALL: [ObjectType; 5] = [
        ObjectType::Polygon,
        ObjectType::Box,
        ObjectType::Mesh,
        ObjectType::Implicit,
        ObjectType::Csg,
    ];

    /// The name used for `type` in scene files.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectType::Polygon => "polygon",
            ObjectType::Box => "box",
            ObjectType::Mesh => "mesh",
            ObjectType::Implicit => "implicit",
            ObjectType::Csg => "csg",
        }
    }

    /// The shape keys this type requires.
    pub fn required_keys(self) -> &'static [&'static str] {
        match self {
            ObjectType::Polygon => &["vertices"],
            ObjectType::Box => &["min", "max"],
            ObjectType::Mesh => &["file"],
            ObjectType::Implicit => &["shape"],
            ObjectType::Csg => &["operation", "objects"],
        }
    }

    /// The shape keys this type accepts (required or optional).
    pub fn shape_keys(self) -> &'static [&'static str] {
        match self {
            ObjectType::Polygon => &["vertices"],
            ObjectType::Box => &["min", "max", "inward"],
            ObjectType::Mesh => &["file"],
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
            ],
            ObjectType::Csg => &["operation", "objects"],
        }
    }
}

/// Keys every object accepts, whatever its `type`.
pub const OBJECT_COMMON_KEYS: [&str; 5] = ["name", "type", "material", "transform", "element_size"];

/// Keys that belong to one object type only.
pub const OBJECT_SHAPE_KEYS: [&str; 17] = [
    "vertices",
    "min",
    "max",
    "inward",
    "file",
    // implicit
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
    // csg
    "operation",
    "objects",
];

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
/// `file`; `implicit` takes `shape` and its parameters; `csg` takes `operation` and `objects`.
/// The other shape keys must be absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(extend("allOf" = [
    {
        "if": { "properties": { "type": { "const": "polygon" } } },
        "then": {
            "required": ["vertices"],
            "properties": {
                "min": false, "max": false, "inward": false, "file": false,
                "shape": false, "center": false, "radius": false, "minor_radius": false, "axis": false,
                "parts": false, "blend_radius": false, "bounds": false, "resolution": false,
                "tolerance": false, "operation": false, "objects": false
            }
        }
    },
    {
        "if": { "properties": { "type": { "const": "box" } } },
        "then": {
            "required": ["min", "max"],
            "properties": {
                "vertices": false, "file": false,
                "shape": false, "center": false, "radius": false, "minor_radius": false, "axis": false,
                "parts": false, "blend_radius": false, "bounds": false, "resolution": false,
                "tolerance": false, "operation": false, "objects": false
            }
        }
    },
    {
        "if": { "properties": { "type": { "const": "mesh" } } },
        "then": {
            "required": ["file"],
            "properties": {
                "vertices": false, "min": false, "max": false, "inward": false,
                "shape": false, "center": false, "radius": false, "minor_radius": false, "axis": false,
                "parts": false, "blend_radius": false, "bounds": false, "resolution": false,
                "tolerance": false, "operation": false, "objects": false
            }
        }
    },
    {
        "if": { "properties": { "type": { "const": "implicit" } } },
        "then": {
            "required": ["shape"],
            "properties": {
                "vertices": false, "min": false, "max": false, "inward": false, "file": false,
                "operation": false, "objects": false
            }
        }
    },
    {
        "if": { "properties": { "type": { "const": "csg" } } },
        "then": {
            "required": ["operation", "objects"],
            "properties": {
                "vertices": false, "min": false, "max": false, "inward": false, "file": false,
                "shape": false, "center": false, "radius": false, "minor_radius": false, "axis": false,
                "parts": false, "blend_radius": false, "bounds": false, "resolution": false,
                "tolerance": false
            }
        }
    }
]))]
pub struct ObjectFile {
    /// Name used in messages and exports; `<type><index>` if omitted (`polygon3` for the
    /// fourth object, counting from 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub name: Option<String>,
    /// The kind of shape: `polygon`, `box`, `mesh`, `implicit` or `csg`.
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
    /// `mesh` only (required): path of the Wavefront OBJ file, relative to the scene file's
    /// folder. Its triangles face the side from which they run counter-clockwise; its
    /// materials are ignored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "String")]
    pub file: Option<String>,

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
    /// ring (from the axis to the middle of the tube).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub radius: Option<f64>,
    /// `implicit` torus (required): radius of the tube, less than `radius`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub minor_radius: Option<f64>,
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
    /// is refined until it holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub tolerance: Option<f64>,

    // --- csg (issue 5, part B) ---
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
    /// Dense LU factorisation of (I − ρF), once per band.
    Direct,
    /// Jacobi gathering iteration.
    Jacobi,
    /// Gauss–Seidel gathering iteration.
    #[default]
    GaussSeidel,
    /// Progressive refinement: shoot from the element with the most unshot power first.
    Shooting,
}

/// How the radiosity equation is solved.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverFile {
    /// Method; `gauss-seidel` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "SolverMethod", extend("default" = "gauss-seidel"))]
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
