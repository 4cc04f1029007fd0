//! The file format of the scene-wide settings: the `meshing`, `form_factors`, `solver`,
//! `hierarchical`, `render` and `thermal` tables and their method names.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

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

named!(FormFactorMethod {
    Analytic => "analytic",
    Differential => "differential",
    Hemicube => "hemicube",
    Hemisphere => "hemisphere",
    MonteCarlo => "monte-carlo",
    Exact => "exact",
});

/// How the pair methods (analytic, exact) find how much of one element another sees where
/// something may block them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Visibility {
    /// The unoccluded factor times the kernel-weighted visible fraction of `visibility_rays`
    /// stratified rays between the two elements: fast, with a sampling error where an element
    /// straddles a shadow boundary.
    #[default]
    Rays,
    /// Exact: at each receiver point the source clipped by its occluders projected from the point
    /// (Nishita & Nakamae 1985), integrated adaptively over the receiver after splitting it where
    /// occluders touch it. No rays, no sampling error.
    Clip,
}

named!(Visibility {
    Rays => "rays",
    Clip => "clip",
});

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
    #[schemars(with = "u32", extend("default" = 16, "minimum" = 1, "maximum" = 65536))]
    pub visibility_rays: Option<u32>,
    /// How the analytic and exact methods account for what blocks a pair: `rays` (sampled,
    /// `visibility_rays` per pair) or `clip` (exact); `rays` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Visibility", extend("default" = "rays"))]
    pub visibility: Option<Visibility>,
    /// Whether surfaces block each other; `true` if omitted. Off: every pair sees each other
    /// whole (the unobstructed view factor of thermal engineering).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool", extend("default" = true))]
    pub obstruction: Option<bool>,
    /// Hemicube resolution: pixels along the edge of the top face; 128 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 128, "minimum" = 2, "maximum" = 2048))]
    pub hemicube_resolution: Option<u32>,
    /// Rotate each receiver's hemicube by a random angle about its normal (against aliasing);
    /// `true` if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool", extend("default" = true))]
    pub hemicube_rotate: Option<bool>,
    /// Hemisphere method: rays per element; 1024 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 1024, "minimum" = 1, "maximum" = 16777216))]
    pub hemisphere_rays: Option<u32>,
    /// Monte-Carlo method: point pairs per element pair, rounded up to a square; 64 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 64, "minimum" = 1, "maximum" = 65536))]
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

named!(SolverMethod {
    Auto => "auto",
    Direct => "direct",
    Jacobi => "jacobi",
    GaussSeidel => "gauss-seidel",
    Shooting => "shooting",
    Hierarchical => "hierarchical",
});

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
    #[schemars(with = "u32", extend("default" = 9, "minimum" = 1, "maximum" = 4096))]
    pub visibility_rays: Option<u32>,
    /// Refinement passes, each followed by a solve (the first refines by an estimate of the
    /// radiosity, the later ones by the solved radiosity); 2 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 2, "minimum" = 1, "maximum" = 64))]
    pub refinements: Option<u32>,
    /// Whether refinement starts from volume clusters above the surfaces (the whole scene linked
    /// with itself, split where the error needs it), so that time grows about linearly with the
    /// number of input polygons. False starts from every pair of root patches that may see each
    /// other (quadratic in the roots of an open space). If omitted: clusters when there are more
    /// than 20,000 root patches, where they are faster.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "bool")]
    pub clusters: Option<bool>,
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
    /// Largest memory a solve may use for its form factors (the dense matrix, or hierarchical
    /// radiosity's nodes and links), in MiB, and never more than nine tenths of the machine's
    /// memory; 8192 if omitted (a fixed figure, not the whole machine: the estimates leave out
    /// the rest of the run and other programs, and a scene is refused or run alike on every
    /// machine of 9 GiB or more). A solve that would need more is refused before it allocates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u64", extend("default" = 8192, "minimum" = 1))]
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
    /// Direct light per pixel in closed form with exact shadows (the part of each emitter the
    /// point sees), indirect light interpolated from the solution's elements: noise-free,
    /// shadows independent of the mesh.
    #[default]
    Direct,
    /// Radiosity interpolated from element vertex values: fast, noise-free, view-independent.
    Interpolate,
    /// Final gather per pixel: direct light with exact shadows plus one gathered bounce of the
    /// solved radiosity.
    Gather,
}

named!(RenderMode {
    Direct => "direct",
    Interpolate => "interpolate",
    Gather => "gather",
});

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

named!(ToneMapping {
    Clamp => "clamp",
    Reinhard => "reinhard",
    Aces => "aces",
});

/// How the image is made.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RenderFile {
    /// `direct` (default), `interpolate` or `gather`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "RenderMode", extend("default" = "direct"))]
    pub mode: Option<RenderMode>,
    /// Camera rays per pixel (stratified); 4 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 4, "minimum" = 1, "maximum" = 65536))]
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
    #[schemars(with = "u32", extend("default" = 16, "minimum" = 1, "maximum" = 65536))]
    pub gather_rays: Option<u32>,
    /// Extra camera rays (stratified) for a pixel whose first samples' luminance spreads by more
    /// than a tenth of the largest: an edge, a silhouette or a shadow boundary crosses it; 0
    /// turns it off; 16 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "u32", extend("default" = 16, "minimum" = 0, "maximum" = 65536))]
    pub edge_samples: Option<u32>,
    /// Facets of one object that meet at less than this angle, in degrees, are shaded as one
    /// smooth surface (interpolated normals, values shared across the vertices they have in
    /// common); sharper edges stay creases; 0 shades every facet flat; 60 if omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("default" = 60.0, "minimum" = 0.0, "maximum" = 180.0))]
    pub crease_angle: Option<f64>,
}

/// The thermal model's scene-wide settings (`radiosity thermal`). Without an ambient the
/// objects must form a closed enclosure.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ThermalFile {
    /// Temperature of the black ambient (sky, surroundings) that an open enclosure sees through
    /// the part of each surface's view its objects leave, 1 − ΣF, in kelvin. Give at most one
    /// of `ambient_temperature` and `ambient_temperature_c`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("minimum" = 0))]
    pub ambient_temperature: Option<f64>,
    /// The ambient temperature in degrees Celsius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64", extend("minimum" = -273.15))]
    pub ambient_temperature_c: Option<f64>,
    /// Edges of spectral bands, in µm, increasing (at most 32): a material's `emissivity` may
    /// then give one value per band, the first band from 0 to the first edge and the last from
    /// the last edge on (`[4.0]`: solar and long-wave). Without, every surface is grey.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>", extend("maxItems" = 32))]
    pub bands: Option<Vec<f64>>,
}
