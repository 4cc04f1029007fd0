//! The scene file format, version 1, as Rust types. These types are the single source of the
//! JSON Schema (docs/scene.schema.json) and of the TOML parser; `scene::load` validates them into
//! a [`super::Scene`].
//!
//! This file holds the top level ([`SceneFile`]), the camera, materials and transforms; the
//! objects are in `objects.rs`, the curves of the modeling kit in `curves.rs`, and the meshing,
//! form-factor, solver, hierarchical and render tables in `settings.rs`.

mod curves;
mod objects;
mod settings;

pub use curves::{CurveFile, CurveType, Segments};
pub use objects::{
    CsgOperation, ImplicitPartFile, ImplicitShape, MeshMaterials, ObjectFile, ObjectType, PartShape, BOUNDARY_KEYS,
    OBJECT_COMMON_KEYS, OBJECT_SHAPE_KEYS,
};
pub use settings::{
    FormFactorMethod, FormFactorsFile, HierarchicalFile, MeshingFile, RenderFile, RenderMode, SolverFile, SolverMethod,
    ThermalFile, ToneMapping,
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
    /// Whether both sides of a surface reflect (and emit). Default: only the front, the side
    /// from which the vertices run counter-clockwise.
    #[serde(default)]
    pub two_sided: bool,
    /// Hemispherical total emissivity ε in (0, 1] of a grey, opaque surface, for
    /// `radiosity thermal` (its thermal reflectance is 1 − ε; `reflectance` stays the light's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0, "maximum" = 1))]
    pub emissivity: Option<f64>,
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
