//! The scene file format, version 1, as Rust types. These types are the single source of the
//! JSON Schema (docs/scene.schema.json) and of the TOML parser; `scene::load` validates them into
//! a [`super::Scene`].
//!
//! This file holds the top level ([`SceneFile`]), the camera, materials and transforms; the
//! objects are in `objects.rs`, the curves of the modeling kit in `curves.rs`, and the meshing,
//! form-factor, solver, hierarchical and render tables in `settings.rs`.

mod curves;
mod grids;
mod objects;
mod settings;

pub use curves::{CurveFile, CurveType, Segments};
pub use grids::GridFile;
pub use objects::{
    CsgOperation, ImplicitPartFile, ImplicitShape, MeshMaterials, ObjectFile, ObjectType, PartShape, BOUNDARY_KEYS,
    OBJECT_COMMON_KEYS, OBJECT_SHAPE_KEYS,
};
pub use settings::{
    FormFactorMethod, FormFactorsFile, HierarchicalFile, MeshingFile, RenderFile, RenderMode, SolverFile, SolverMethod,
    ThermalFile, ToneMapping, Visibility,
};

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
    /// The thermal model's scene-wide settings (`radiosity thermal`).
    #[serde(default)]
    pub thermal: ThermalFile,
    /// The unit of every length in the scene: `"mm"`, `"cm"`, `"m"`, `"in"` or `"ft"`. With a
    /// unit, photometric quantities are in SI: luminaires give lux, `luminance` is in cd/m².
    /// If omitted, lengths are in scene units, taken as metres where a luminaire's 1/d² needs
    /// metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "LengthUnit")]
    pub unit: Option<LengthUnit>,
    /// Luminaires from photometric files (IES LM-63, EULUMDAT): point sources, or area sources
    /// with a rectangular or round luminous opening.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub luminaires: Vec<LuminaireFile>,
    /// Calculation grids: work planes or named surfaces where `radiosity illuminance` reports
    /// the illuminance.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grids: Vec<GridFile>,
}

/// A unit of length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum LengthUnit {
    /// Millimetres.
    #[serde(rename = "mm")]
    Millimetre,
    /// Centimetres.
    #[serde(rename = "cm")]
    Centimetre,
    /// Metres.
    #[serde(rename = "m")]
    Metre,
    /// Inches (25.4 mm).
    #[serde(rename = "in")]
    Inch,
    /// Feet (0.3048 m).
    #[serde(rename = "ft")]
    Foot,
}

impl LengthUnit {
    /// The name the scene file gives it (`"mm"`).
    pub fn as_str(self) -> &'static str {
        match self {
            LengthUnit::Millimetre => "mm",
            LengthUnit::Centimetre => "cm",
            LengthUnit::Metre => "m",
            LengthUnit::Inch => "in",
            LengthUnit::Foot => "ft",
        }
    }

    /// Metres in one unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Millimetre => 0.001,
            LengthUnit::Centimetre => 0.01,
            LengthUnit::Metre => 1.0,
            LengthUnit::Inch => 0.0254,
            LengthUnit::Foot => 0.3048,
        }
    }
}

/// A luminaire: a photometric file's distribution placed at a point and aimed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LuminaireFile {
    /// Name used in messages; `luminaire<index>` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The photometric file: IES LM-63 (`.ies`) or EULUMDAT (`.ldt`); a relative path is taken
    /// from the scene file's folder.
    pub file: String,
    /// Where the light leaves (the photometric centre), in scene units.
    pub position: [f64; 3],
    /// The direction of the luminaire's nadir (γ = 0); `[0, -1, 0]` (straight down) if omitted.
    #[serde(default = "default_aim")]
    pub aim: [f64; 3],
    /// Degrees about the aim (right-handed), turning the C0 plane away from the scene's +x.
    #[serde(default)]
    pub rotation: f64,
    /// Factor on the file's intensities (a maintenance factor, or a lamp flux over the
    /// file's); 1 if omitted.
    #[serde(default = "default_flux_scale")]
    pub flux_scale: f64,
    /// The luminous opening, in scene units, centred on `position` across the aim; the one
    /// the photometric file states if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening: Option<OpeningFile>,
}

/// A luminaire's luminous opening: the light leaves it with the file's distribution spread
/// uniformly over its area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OpeningFile {
    /// `"point"`, `"rectangle"` (with `length` and `width`) or `"disk"` (with `diameter`).
    pub shape: OpeningShape,
    /// A rectangle's side along the C0–C180 axis, in scene units, above 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// A rectangle's side along the C90–C270 axis, in scene units, above 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// A disk's diameter, in scene units, above 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
}

/// The shape of a luminous opening.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum OpeningShape {
    /// The light leaves the photometric centre.
    Point,
    /// A rectangle, `length` × `width`.
    Rectangle,
    /// A disk of `diameter`.
    Disk,
}

pub(crate) fn default_aim() -> [f64; 3] {
    [0.0, -1.0, 0.0]
}

pub(crate) fn default_flux_scale() -> f64 {
    1.0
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

/// `camera.up` when it is left out.
pub(crate) fn default_up() -> [f64; 3] {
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
    /// Emitted luminance in cd/m² (one number, its colour from `color`); the exitance per band
    /// is π·L·c_b / Y(c).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", range(min = 0))]
    pub luminance: Option<f64>,
    /// Luminous flux in lm that the material's surfaces emit together, spread evenly over their
    /// area (polygons, boxes and meshes; the area in m² through the scene's `unit`); its colour
    /// from `color`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", range(min = 0))]
    pub luminous_flux: Option<f64>,
    /// The colour of `luminance` or `luminous_flux` per band (scaled so that its photometric
    /// value Y = 0.2126 R + 0.7152 G + 0.0722 B is the luminance or flux); white if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Bands")]
    pub color: Option<Bands>,
    /// Whether both sides of a surface reflect (and emit). Default: only the front, the side
    /// from which the vertices run counter-clockwise.
    #[serde(default)]
    pub two_sided: bool,
    /// Hemispherical emissivity ε in (0, 1] of an opaque surface, for `radiosity thermal` (its
    /// thermal reflectance is 1 − ε; `reflectance` stays the light's): one number for a grey
    /// surface, or one per spectral band of `thermal.bands` (one more than its edges).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Bands")]
    pub emissivity: Option<Bands>,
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
