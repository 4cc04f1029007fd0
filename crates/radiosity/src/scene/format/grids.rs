//! Calculation grids as written: `[[grids]]`, a work plane or a named surface.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A calculation grid: points where the illuminance is reported (`radiosity illuminance`).
/// Either a horizontal work plane (`height` and `extent`) or the surfaces of a named object
/// (`surface`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GridFile {
    /// Name used in messages and reports; `grid<index>` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A work plane's height: its y coordinate, in scene units (with `extent`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// A work plane's rectangle: two opposite corners `[[x0, z0], [x1, z1]]`, in scene units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extent: Option<[[f64; 2]; 2]>,
    /// The name of an object whose front surfaces carry the grid (instead of a work plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<String>,
    /// Distance between points, in scene units, above 0; if omitted, EN 12464-1's
    /// p = 0.2 · 5^log10(d) (d the longer side in metres, p in metres).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("exclusiveMinimum" = 0))]
    pub spacing: Option<f64>,
    /// The horizontal direction the vertical illuminance faces (its y part is dropped);
    /// `[0, 0, 1]` if omitted.
    #[serde(default = "default_facing")]
    pub facing: [f64; 3],
}

pub(crate) fn default_facing() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
