//! The file format of the modeling kit's curves (a `profile` or `path` table) and of segment
//! counts.

use schemars::JsonSchema;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;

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
