//! The arguments of the view-factor commands (`viewfactors`, `viewfactors-merge`) and of
//! `thermal`, which shares their view-factor options.

use crate::formats;
use radiosity::scene::FormFactorMethod;
use radiosity::viewfactor::{Correction, ViewFactorOptions};
use radiosity::Error;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct ViewFactorArgs {
    /// A mesh (.obj, .stl, .ply, .gltf, .glb), a scene (.toml) or a View3D file (.vs3: its
    /// surfaces by name, combined as it says, obstructions blocking only; encl=1 makes the
    /// matrix reciprocal and closed unless --enforce is given).
    pub(crate) input: PathBuf,
    /// Output: .csv (with names), .npy (dense float64), .npz (sparse COO for scipy), .idf
    /// (EnergyPlus), or any name with --format.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Write View3D's text view-factor file (view3d: header, areas, rows, emissivities;
    /// script-F when the .vs3 has emit=1) or EnergyPlus ZoneProperty:UserViewFactors:BySurfaceName
    /// (energyplus; the default for .idf) instead of the format the extension names.
    #[arg(long, value_enum)]
    pub(crate) format: Option<radiosity::io::view3d::output::View3dFormat>,
    /// The EnergyPlus zone the factors belong to (default: the input's file name without its
    /// extension).
    #[arg(long)]
    pub(crate) zone: Option<String>,
    #[command(flatten)]
    pub(crate) factors: FactorArgs,
    #[command(flatten)]
    pub(crate) matrix: MatrixArgs,
    /// Compute only rows START:END (0-based, END excluded; END may be left out) and write them
    /// as a shard (.npz) for `radiosity viewfactors-merge`.
    #[arg(long, value_name = "START:END")]
    pub(crate) rows: Option<String>,
    /// Worker threads, 1 to 1024 (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// No progress bars and no summary.
    #[arg(short, long)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) files: formats::FilesArg,
}

/// How view factors are computed: the options `viewfactors` and `thermal` share.
#[derive(clap::Args)]
pub(crate) struct FactorArgs {
    /// Form-factor method.
    #[arg(long, value_enum, default_value_t = ViewFactorOptions::DEFAULT.method)]
    pub(crate) method: FormFactorMethod,
    /// Ignore obstruction: every pair of facets sees each other whole.
    #[arg(long)]
    pub(crate) no_obstruction: bool,
    /// Cut facets into elements of at most this size first (more accurate for close facets and
    /// facets with obstacles between them; `thermal`: the scene's `meshing.element_size` if it
    /// gives one).
    #[arg(long)]
    pub(crate) element_size: Option<f64>,
    /// Rays per facet pair (analytic, exact, monte-carlo; 256, at most 65536) or per facet
    /// (hemisphere; 4096, at most 16777216).
    #[arg(long)]
    pub(crate) rays: Option<u32>,
    /// Hemicube resolution: an even number from 2 to 2048.
    #[arg(long)]
    pub(crate) resolution: Option<u32>,
    /// How the analytic and exact methods account for what blocks a pair: clip (exact: each
    /// receiver point sees the source clipped by its occluders; the default) or rays (the
    /// visible fraction of --rays rays per pair; the default when --rays is given).
    #[arg(long, value_enum)]
    pub(crate) visibility: Option<radiosity::scene::Visibility>,
    /// Receiver quadrature accuracy of the analytic method (1: about 1e-3 per factor, as for
    /// images; above 1: tolerance 1e-3 / q³; 3, the default here: within 1e-4 of the exact value).
    #[arg(long, default_value_t = ViewFactorOptions::DEFAULT.quadrature)]
    pub(crate) quadrature: f64,
}

impl FactorArgs {
    /// The options with `corrections`, checked and named as flags.
    pub(crate) fn options(&self, corrections: Vec<Correction>) -> Result<ViewFactorOptions, Error> {
        let options = ViewFactorOptions {
            method: self.method,
            obstruction: !self.no_obstruction,
            element_size: self.element_size,
            quadrature: self.quadrature,
            rays: self.rays,
            resolution: self.resolution,
            visibility: self.visibility,
            corrections,
        };
        options.check(radiosity::viewfactor::Spelling::Flags)?;
        Ok(options)
    }
}

#[derive(clap::Args)]
pub(crate) struct ThermalArgs {
    /// The scene (.toml) with its thermal model: `emissivity` per material, one boundary
    /// condition per object, `[thermal]` ambient (docs/scene-format.md). Or a View3D file
    /// (.vs3) with its emissivities: each surface's boundary condition by --temperature,
    /// --heat-flux or --adiabatic, the ambient by --ambient.
    pub(crate) scene: PathBuf,
    /// .vs3 only: fix a surface's temperature, NAME=KELVIN (repeat for each surface).
    #[arg(long, value_name = "NAME=K")]
    pub(crate) temperature: Vec<String>,
    /// .vs3 only: fix a surface's net radiative heat flux, NAME=W/m² (positive: it gives off heat).
    #[arg(long, value_name = "NAME=W/m²", allow_hyphen_values = true)]
    pub(crate) heat_flux: Vec<String>,
    /// .vs3 only: a re-radiating surface (net flux 0), by name.
    #[arg(long, value_name = "NAME")]
    pub(crate) adiabatic: Vec<String>,
    /// .vs3 only: the temperature of the black ambient an open enclosure sees, K.
    #[arg(long, value_name = "K")]
    pub(crate) ambient: Option<f64>,
    /// Results (.csv): per object name, area, emissivity, T [K], q [W/m²], Q [W], J, G [W/m²].
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Also write Hottel's total exchange factors between the objects (script-F, View3D's
    /// `emit = 1`): .csv, .npy or .npz.
    #[arg(long)]
    pub(crate) script_f: Option<PathBuf>,
    /// One row per facet (`<object>/<k>`) instead of per object, in the results and script-F.
    #[arg(long)]
    pub(crate) facets: bool,
    /// Also write a false-colour image (.png) of each facet's --quantity, seen from the scene's
    /// camera at its resolution, with a legend (scenes only: a .vs3 file has no camera).
    #[arg(long, value_name = "PNG")]
    pub(crate) image: Option<PathBuf>,
    /// What --image shows: `temperature` (K, the default) or `heat-flux` (net, leaving, W/m²).
    #[arg(long, value_enum)]
    pub(crate) quantity: Option<crate::thermal::ThermalQuantity>,
    #[command(flatten)]
    pub(crate) factors: FactorArgs,
    /// Worker threads, 1 to 1024 (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// No progress bars and no summary.
    #[arg(short, long)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) files: formats::FilesArg,
}

/// What is done to the whole facet matrix: groups, corrections, the threshold of NPZ output.
#[derive(clap::Args)]
pub(crate) struct MatrixArgs {
    /// Aggregate facets into named surfaces (OBJ groups and objects, scene objects).
    #[arg(long)]
    pub(crate) groups: bool,
    /// A label per face, one per line, in face order: aggregate into these named surfaces.
    #[arg(long)]
    pub(crate) labels: Option<PathBuf>,
    /// Correct the matrix: `reciprocity`, `closure`, or both (`reciprocity,closure`).
    #[arg(long, value_delimiter = ',')]
    pub(crate) enforce: Vec<Correction>,
    /// NPZ only: drop factors at or below this value.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) threshold: f64,
}

#[derive(clap::Args)]
pub(crate) struct MergeArgs {
    /// The shard files (.npz), in any order.
    #[arg(required = true)]
    pub(crate) shards: Vec<PathBuf>,
    /// Output: .csv (with names), .npy (dense float64) or .npz (sparse COO for scipy).
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    #[command(flatten)]
    pub(crate) matrix: MatrixArgs,
    /// No summary.
    #[arg(short, long)]
    pub(crate) quiet: bool,
}
