//! The settings of each stage, with defaults filled in: what the scene file's sections become
//! once validated, and what each stage of the pipeline takes (never the whole scene).

use super::format::{FormFactorMethod, RenderMode, SolverMethod, ToneMapping, Visibility};
use super::Camera;

/// Form-factor settings with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct FormFactorSettings {
    pub method: FormFactorMethod,
    /// Rays per element pair for the pair methods (rounded up to a square).
    pub visibility_rays: u32,
    /// How the pair methods account for occluders: sampled rays or exact clipping.
    pub visibility: Visibility,
    /// Whether surfaces block each other.
    pub obstruction: bool,
    pub hemicube_resolution: u32,
    pub hemicube_rotate: bool,
    pub hemisphere_rays: u32,
    pub monte_carlo_samples: u32,
    /// Accuracy of the analytic method's receiver quadrature. 1 (the default, for images): points
    /// in proportion to size over gap, about 1e-3 per factor. Above 1 (for view-factor tables):
    /// the fewest Gauss–Legendre points for a tolerance of 1e-3 / q³ (3: within 1e-4 of the exact
    /// factor on icosphere interiors). Not in the scene format.
    pub quadrature: f64,
    pub seed: u64,
}

impl Default for FormFactorSettings {
    fn default() -> Self {
        Self {
            method: FormFactorMethod::Analytic,
            visibility_rays: 16,
            visibility: Visibility::Rays,
            obstruction: true,
            hemicube_resolution: 128,
            hemicube_rotate: true,
            hemisphere_rays: 1024,
            monte_carlo_samples: 64,
            quadrature: 1.0,
            seed: 0,
        }
    }
}

impl FormFactorSettings {
    /// Most visibility rays per element pair (and Monte Carlo point pairs): 256 × 256.
    pub const MAX_VISIBILITY_RAYS: u32 = 65_536;
    /// Most hemisphere rays per element.
    pub const MAX_HEMISPHERE_RAYS: u32 = 1 << 24;
    /// Largest hemicube resolution: each worker's z-buffer of 2 × resolution² pixels stays near
    /// 64 MiB and the delta factors take about a second to compute.
    pub const MAX_HEMICUBE_RESOLUTION: u32 = 2048;

    /// Whether `r` is a hemicube resolution the hemicube takes: an even number from 2 to
    /// [`Self::MAX_HEMICUBE_RESOLUTION`].
    pub fn valid_hemicube_resolution(r: u32) -> bool {
        (2..=Self::MAX_HEMICUBE_RESOLUTION).contains(&r) && r.is_multiple_of(2)
    }

    /// The counts of these settings, each with its scene-file name and bound.
    pub fn counts(&self) -> [(&'static str, u32, u32); 3] {
        [
            ("visibility_rays", self.visibility_rays, Self::MAX_VISIBILITY_RAYS),
            ("hemisphere_rays", self.hemisphere_rays, Self::MAX_HEMISPHERE_RAYS),
            (
                "monte_carlo_samples",
                self.monte_carlo_samples,
                Self::MAX_VISIBILITY_RAYS,
            ),
        ]
    }
}

/// The most worker threads a front end starts (`--threads`).
pub const MAX_THREADS: usize = 1024;

/// Why `value` of the count `name` is not from 1 to `max`; `None` when it is.
pub fn count_problem(name: &str, value: u64, max: u64) -> Option<String> {
    if value == 0 {
        Some(format!("{name} must be at least 1"))
    } else if value > max {
        Some(format!("{name} = {value} is more than {max}, the most it takes"))
    } else {
        None
    }
}

/// Solver settings with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    pub method: SolverMethod,
    pub tolerance: f64,
    /// `None`: the method's own default cap.
    pub max_iterations: Option<u64>,
    pub memory_budget_mib: u64,
    /// Over-relaxation factor ω in (0, 2) of Gauss–Seidel and shooting; 1 is the plain method
    /// (Jacobi ignores it).
    pub relaxation: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            method: SolverMethod::Auto,
            tolerance: 1e-6,
            max_iterations: None,
            memory_budget_mib: 8192,
            relaxation: 1.0,
        }
    }
}

impl Camera {
    /// The most pixels along either side of an image.
    pub const MAX_SIDE: u32 = 16_384;

    /// Why a `width` × `height` image is refused (a side of 0 or over [`Self::MAX_SIDE`]);
    /// `None` when it is taken.
    pub fn size_problem(width: u64, height: u64) -> Option<String> {
        let max = Self::MAX_SIDE as u64;
        (!(1..=max).contains(&width) || !(1..=max).contains(&height))
            .then(|| format!("image size {width} × {height} is outside 1 to {max} pixels a side"))
    }
}

/// Render settings with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    pub mode: RenderMode,
    pub samples_per_pixel: u32,
    pub exposure: f64,
    pub tone_mapping: ToneMapping,
    pub gather_rays: u32,
    /// Extra camera rays for a pixel whose first samples disagree (an edge crosses it); 0: none.
    pub edge_samples: u32,
    /// Facets of one object meeting at less than this angle (degrees) are shaded as one smooth
    /// surface (direct and interpolate modes); 0: every facet flat.
    pub crease_angle: f64,
    /// Keep the direct mode whatever the number of emitting objects (not a scene key: the
    /// illuminance image needs the per-point direct light; [`crate::render::mode_used`]).
    pub direct_any_objects: bool,
}

impl RenderSettings {
    /// Why `degrees` cannot be a crease angle (it lies outside [0, 180] or is not a number).
    pub fn crease_angle_error(degrees: f64) -> Option<String> {
        (!(0.0..=180.0).contains(&degrees)).then(|| format!("crease angle {degrees} is outside [0, 180] degrees"))
    }
}

impl RenderSettings {
    /// Most camera rays per pixel, edge samples per pixel and gather rays per camera sample.
    pub const MAX_SAMPLES: u32 = 65_536;

    /// The counts of these settings, each with its scene-file name and bound (0 edge samples is
    /// allowed: none).
    pub fn counts(&self) -> [(&'static str, u32, u32); 3] {
        [
            ("samples_per_pixel", self.samples_per_pixel, Self::MAX_SAMPLES),
            ("gather_rays", self.gather_rays, Self::MAX_SAMPLES),
            ("edge_samples", self.edge_samples.max(1), Self::MAX_SAMPLES),
        ]
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            mode: RenderMode::Direct,
            samples_per_pixel: 4,
            exposure: 0.0,
            tone_mapping: ToneMapping::Clamp,
            gather_rays: 16,
            edge_samples: 16,
            // generated shapes turn by at most their `angle_tolerance` between facets (15° by
            // default; the gallery's coarse 45° stays under it); a box's or a cylinder's rims,
            // 90°, stay sharp
            crease_angle: 60.0,
            direct_any_objects: false,
        }
    }
}

/// Hierarchical radiosity settings with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct HierarchicalSettings {
    /// Largest contribution ρ·B·F a single link may carry, relative to the scene's mean
    /// radiosity (estimated as mean emission / (1 − mean reflectance)).
    pub tolerance: f64,
    /// Largest root patch edge; `None`: 8 × the element size.
    pub root_size: Option<f64>,
    /// Rays per link for visibility (rounded up to a square) where a shadow could make the oracle
    /// refine the link (root pairs too); other links get half as many per side of the square
    /// (rounded up: 4 of 9 or of 16), pairs the oracle splits anyway a probe of 4; a pair that
    /// looks wholly hidden is looked at again (with at least 64 rays where it matters) before it
    /// is dropped. 9 by default: as accurate as 16 for the links they make (docs/validation.md).
    pub visibility_rays: u32,
    /// Refinement passes (each followed by a solve); the first uses an estimate: emission plus
    /// reflectance × the scene's mean radiosity.
    pub refinements: u32,
    /// Whether refinement starts from volume clusters above the surfaces (one pair: the scene
    /// with itself) rather than from every pair of root patches that may see each other;
    /// `None`: when there are more than [`CLUSTER_ROOTS`] roots.
    pub clusters: Option<bool>,
}

/// Roots above which hierarchical radiosity clusters when `clusters` is not given. Below it,
/// pairing the roots directly is faster: the pairs of roots are few enough to test each, and
/// the clusters' own pairs (about two for each link below them) cost more than they save
/// (docs/performance.md, "Clusters").
pub const CLUSTER_ROOTS: usize = 20_000;

impl HierarchicalSettings {
    /// Most visibility rays per link.
    pub const MAX_VISIBILITY_RAYS: u32 = 4096;
    /// Most refinement passes.
    pub const MAX_REFINEMENTS: u32 = 64;

    /// Whether a scene of `roots` root patches is solved with clusters.
    pub fn clusters_for(&self, roots: usize) -> bool {
        self.clusters.unwrap_or(roots > CLUSTER_ROOTS)
    }
}

impl Default for HierarchicalSettings {
    fn default() -> Self {
        Self {
            tolerance: 0.05,
            root_size: None,
            visibility_rays: 9,
            refinements: 2,
            clusters: None,
        }
    }
}

/// Adaptive subdivision of the mesh where the solved radiosity changes fast (shadow edges), for
/// the dense solvers: after a solve, every element whose corners differ from its own value by
/// more than `threshold` (relative to the larger of its value and the scene's mean, reflected
/// light only) is cut in four, and the scene is solved again from the previous solution, up to
/// `levels` times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Rounds of subdivision; 0 (the default) turns it off.
    pub levels: u32,
    pub threshold: f64,
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        AdaptiveSettings {
            levels: 0,
            threshold: 0.1,
        }
    }
}

/// The offset of the Celsius scale: T [K] = t [°C] + 273.15.
pub const CELSIUS_OFFSET: f64 = 273.15;

/// The thermal boundary condition of one object or surface (`radiosity thermal`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    /// A fixed temperature, K (at least 0).
    Temperature(f64),
    /// A fixed net radiative heat flux q leaving the surface, W/m²: positive when the surface
    /// gives off more than it absorbs (a heater must supply q), negative when it is heated by
    /// the others (a cooler must take −q away).
    HeatFlux(f64),
    /// Re-radiating (insulated): the net radiative flux is 0, the temperature follows.
    Adiabatic,
}

impl Boundary {
    /// The fixed temperature, K, if the boundary gives one.
    pub fn temperature(&self) -> Option<f64> {
        match *self {
            Boundary::Temperature(t) => Some(t),
            _ => None,
        }
    }

    /// The fixed net flux, W/m² (0 for adiabatic), if the boundary gives one.
    pub fn net_flux(&self) -> Option<f64> {
        match *self {
            Boundary::Temperature(_) => None,
            Boundary::HeatFlux(q) => Some(q),
            Boundary::Adiabatic => Some(0.0),
        }
    }

    /// What is wrong with the value, if anything: (message, hint); `what` names its owner
    /// ("`lid`", "object `lid`").
    pub fn problem(&self, what: &str) -> Option<(String, String)> {
        match *self {
            Boundary::Temperature(t) if !(t >= 0.0 && t.is_finite()) => Some((
                format!("temperature {t} K of {what} is below absolute zero or not finite"),
                "temperatures are absolute, in kelvin (20 °C is 293.15 K)".into(),
            )),
            Boundary::HeatFlux(q) if !q.is_finite() => Some((
                format!("heat flux {q} W/m² of {what} is not a finite number"),
                "give the net flux the surface gives off, in W/m²".into(),
            )),
            _ => None,
        }
    }
}

/// What is wrong with an emissivity, if anything: (message, hint); `what` names its owner.
pub fn emissivity_problem(e: f64, what: &str) -> Option<(String, String)> {
    (!(e > 0.0 && e <= 1.0)).then(|| {
        (
            format!("emissivity {e} of {what} is outside (0, 1]"),
            "a grey surface has 0 < ε ≤ 1 (1: a black body); ε = 0 would neither emit nor absorb".into(),
        )
    })
}

/// The most spectral band edges a thermal model may have (`thermal.bands`).
pub const MAX_BAND_EDGES: usize = 32;

/// What is wrong with a list of band edges, if anything: (message, hint).
pub fn band_edges_problem(edges: &[f64]) -> Option<(String, String)> {
    if edges.len() > MAX_BAND_EDGES {
        return Some((
            format!("{} band edges are more than {MAX_BAND_EDGES}", edges.len()),
            "a band model needs a few bands (e.g. solar below 4 µm and long-wave above: `bands = [4.0]`)".into(),
        ));
    }
    if let Some(e) = edges.iter().find(|e| !(e.is_finite() && **e > 0.0)) {
        return Some((
            format!("band edge {e} µm is not a wavelength above 0"),
            "band edges are wavelengths in µm, above 0, e.g. `bands = [4.0]`".into(),
        ));
    }
    if let Some(w) = edges.windows(2).find(|w| w[1] <= w[0]) {
        return Some((
            format!("band edges {} and {} µm are not increasing", w[0], w[1]),
            "list the band edges from the shortest wavelength to the longest, each once".into(),
        ));
    }
    None
}

/// The thermal model of a scene (`radiosity thermal`): what the loader read, each value checked.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ThermalSettings {
    /// Temperature of the black ambient that open enclosures see through 1 − ΣF, K; `None`:
    /// the objects form a closed enclosure.
    pub ambient: Option<f64>,
    /// Emissivity of each material (by index into `Scene::materials`), if it gives one
    /// (materials read from model files do not): one value (grey), or one per band of `bands`.
    pub emissivity: Vec<Option<Vec<f64>>>,
    /// Edges of the spectral bands, µm, increasing; empty: grey surfaces.
    pub bands: Vec<f64>,
    /// Boundary condition of each object (by index into `Scene::objects`), if it gives one.
    pub boundary: Vec<Option<Boundary>>,
}
