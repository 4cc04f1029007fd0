//! `radiosity illuminance`: a scene's calculation grids solved and reported: per grid a CSV of
//! every point and an iso-lux plot (PNG, work planes), all grids in one JSON, and the summary
//! table (printed and written).

use crate::plot::{band_colour, legend_bands, levels};
use crate::report::Bars;
use plotters::prelude::*;
use radiosity::grids::GridValues;
use radiosity::Error;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// `radiosity illuminance SCENE -o DIR`.
#[derive(clap::Args)]
pub(crate) struct IlluminanceArgs {
    /// Scene file (TOML) with `[[grids]]` (docs/scene-format.md).
    pub(crate) scene: PathBuf,
    /// The report's folder (made if missing): <grid>.csv and <grid>.png per grid, grids.json,
    /// summary.txt.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Worker threads, 1 to 1024 (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// No progress bars (the summary table is still printed).
    #[arg(short, long)]
    pub(crate) quiet: bool,
    #[command(flatten)]
    pub(crate) files: crate::formats::FilesArg,
}

pub(crate) fn run(a: &IlluminanceArgs) -> Result<(), Error> {
    // Step: arguments, the scene and its grids checked before any work
    crate::check_threads(a.threads)?;
    if let Some(t) = a.threads {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(t).build_global();
    }
    if a.output.exists() && !a.output.is_dir() {
        return Err(Error::Invalid {
            message: format!("-o {}: is a file, not a folder", a.output.display()),
            hint: "give a folder for the report (it is made if missing)".into(),
        });
    }
    let scene = radiosity::scene::load_with(&a.scene, a.files.files())?;
    if scene.photometric.grids.is_empty() {
        return Err(Error::Invalid {
            message: format!("{}: the scene has no calculation grid", a.scene.display()),
            hint: "add a `[[grids]]` table: a work plane (`height`, `extent`) or a `surface` (docs/scene-format.md)"
                .into(),
        });
    }
    radiosity::pipeline::check_grids(&scene)?;

    // Step: the solve and the grids
    let bars = Arc::new(Bars::new(a.quiet));
    let stop = {
        let b = bars.clone();
        crate::interrupt::stop_with(move || b.cancel())
    };
    let started = std::time::Instant::now();
    let solved = radiosity::pipeline::solve_scene(&scene, bars.as_ref())?;
    if solved.solution.cancelled {
        return Err(Error::Cancelled);
    }
    let grids = radiosity::pipeline::illuminance(&scene, &solved, bars.as_ref())?;
    let stems = radiosity::io::grids::file_stems(&grids);
    let plots = grids
        .iter()
        .map(|g| g.layout.shape.map(|shape| iso_lux(g, shape)).transpose())
        .collect::<Result<Vec<_>, Error>>()?;

    // Step: the files (each written atomically)
    let dir = &a.output;
    let mut outputs: Vec<PathBuf> = vec![dir.join("grids.json"), dir.join("summary.txt")];
    for (s, p) in stems.iter().zip(&plots) {
        outputs.push(dir.join(format!("{s}.csv")));
        if p.is_some() {
            outputs.push(dir.join(format!("{s}.png")));
        }
    }
    let refs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
    crate::formats::check_outputs(&refs, Some(&a.scene), &scene)?;
    drop(stop);
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.clone(),
        message: format!("cannot make the report's folder: {e}"),
        source: Some(e),
    })?;
    let unit = scene.photometric.unit.map(|u| u.as_str());
    radiosity::io::grids::write_json(&dir.join("grids.json"), &grids, unit)?;
    for ((g, s), p) in grids.iter().zip(&stems).zip(&plots) {
        radiosity::io::grids::write_csv(&dir.join(format!("{s}.csv")), g)?;
        if let Some(png) = p {
            radiosity::io::write_atomic(&dir.join(format!("{s}.png")), |w| w.write_all(png))?;
        }
    }
    radiosity::io::grids::write_summary(&dir.join("summary.txt"), &grids)?;
    print!("{}", radiosity::io::grids::summary(&grids));
    if !a.quiet {
        eprintln!(
            "  {} grids in {:.2}s; wrote {} files to {}",
            grids.len(),
            started.elapsed().as_secs_f64(),
            outputs.len(),
            dir.display()
        );
    }
    Ok(())
}

/// Iso-lux plot of a work plane's horizontal illuminance: each cell filled by its band, the
/// iso-lux lines (marching squares between the points), and a legend of the bands in lx.
fn iso_lux(g: &GridValues, [nx, nz]: [usize; 2]) -> Result<Vec<u8>, Error> {
    let fail = |e: String| Error::Invalid {
        message: format!("cannot draw the iso-lux plot of grid `{}`: {e}", g.name),
        hint: "this is a defect: please report it with the scene file".into(),
    };
    crate::plot::register_font().map_err(fail)?;
    let e = g.horizontal.total();
    let lo = e.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lv = levels(lo, hi);
    let bands = lv.len() - 1;
    let band = |v: f64| lv.partition_point(|&l| l <= v).saturating_sub(1).min(bands - 1);
    let [px, pz] = g.layout.spacing;
    let (x0, z0) = (g.layout.uv[0][0] - px / 2.0, g.layout.uv[0][1] - pz / 2.0);
    let (x1, z1) = (x0 + nx as f64 * px, z0 + nz as f64 * pz);
    let (w, h) = (1000u32, 760u32);
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let (plot, legend) = root.split_horizontally(w - 170);
        let mut chart = ChartBuilder::on(&plot)
            .caption(format!("{}: horizontal illuminance (lx)", g.name), ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, z0..z1)
            .map_err(|e| fail(e.to_string()))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x")
            .y_desc("z")
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        let cells = (0..nx * nz).map(|k| {
            let (ix, iz) = (k % nx, k / nx);
            let (cx, cz) = (x0 + ix as f64 * px, z0 + iz as f64 * pz);
            Rectangle::new([(cx, cz), (cx + px, cz + pz)], band_colour(band(e[k]), bands).filled())
        });
        chart.draw_series(cells).map_err(|e| fail(e.to_string()))?;
        // iso-lux lines between the point values
        let at = |ix: usize, iz: usize| e[iz * nx + ix];
        let point = |ix: usize, iz: usize| (g.layout.uv[iz * nx + ix][0], g.layout.uv[iz * nx + ix][1]);
        for &level in &lv[1..lv.len() - 1] {
            let mut segments = Vec::new();
            for iz in 0..nz.saturating_sub(1) {
                for ix in 0..nx.saturating_sub(1) {
                    let corners = [(ix, iz), (ix + 1, iz), (ix + 1, iz + 1), (ix, iz + 1)];
                    let mut cuts = Vec::new();
                    for k in 0..4 {
                        let (a, b) = (corners[k], corners[(k + 1) % 4]);
                        let (va, vb) = (at(a.0, a.1), at(b.0, b.1));
                        if (va < level) != (vb < level) {
                            let t = (level - va) / (vb - va);
                            let (pa, pb) = (point(a.0, a.1), point(b.0, b.1));
                            cuts.push((pa.0 + t * (pb.0 - pa.0), pa.1 + t * (pb.1 - pa.1)));
                        }
                    }
                    for pair in cuts.chunks_exact(2) {
                        segments.push(PathElement::new(vec![pair[0], pair[1]], BLACK.stroke_width(1)));
                    }
                }
            }
            chart.draw_series(segments).map_err(|e| fail(e.to_string()))?;
        }
        legend_bands(&legend, "lx", &lv, false).map_err(fail)?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    crate::plot::png(&buf, w, h).map_err(fail)
}
