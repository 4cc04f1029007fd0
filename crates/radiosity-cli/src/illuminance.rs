//! `radiosity illuminance`: a scene's calculation grids solved and reported: per grid a CSV of
//! every point and an iso-lux plot (PNG; a surface grid's, one panel per flat face), all grids
//! in one JSON, and the summary table (printed and written).

use crate::plot::{band_colour, legend_bands, levels};
use crate::report::Bars;
use plotters::prelude::*;
use radiosity::grids::{GridValues, Panel};
use radiosity::Error;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// `radiosity illuminance SCENE -o DIR`.
#[derive(clap::Args)]
pub(crate) struct IlluminanceArgs {
    /// Scene file (TOML) with `[[grids]]` (docs/scene-format.md).
    pub(crate) scene: PathBuf,
    /// The report's folder (made if missing): <grid>.csv and <grid>.png (iso-lux plot; one
    /// panel per flat face of a surface grid) per grid, grids.json, summary.txt.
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
        .map(|g| (!g.layout.panels.is_empty()).then(|| iso_lux(g)).transpose())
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
    radiosity::io::inputs::check_scene_outputs(&refs, Some(&a.scene), &scene)?;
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

/// The most faces one surface grid's plot shows (the faces with the most points).
const MAX_PANELS: usize = 12;

/// Iso-lux plot of a grid's illuminance on its plane (horizontal on a work plane, on the
/// surface for a surface grid): one panel per flat face, in that face's own 2-D coordinates,
/// each cell filled by its band, the iso-lux lines (marching squares between the points), and
/// one legend of the bands in lx.
fn iso_lux(g: &GridValues) -> Result<Vec<u8>, Error> {
    let fail = |e: String| Error::Invalid {
        message: format!("cannot draw the iso-lux plot of grid `{}`: {e}", g.name),
        hint: "this is a defect: please report it with the scene file".into(),
    };
    crate::plot::register_font().map_err(fail)?;
    let e = g.horizontal.total();
    let lo = e.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lv = levels(lo, hi);
    let mut panels: Vec<&Panel> = g.layout.panels.iter().collect();
    panels.sort_by_key(|p| std::cmp::Reverse(p.points.iter().flatten().count()));
    panels.truncate(MAX_PANELS);
    let (w, h, cols) = panel_sizes(panels.len());
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let (plots, legend) = root.split_horizontally(w - 170);
        let faces = g.layout.panels.len();
        let shown = if faces > panels.len() {
            format!(" ({} of {faces} faces)", panels.len())
        } else {
            String::new()
        };
        let (plots, single) = if g.layout.shape.is_some() {
            (plots, Some(format!("{}: horizontal illuminance (lx)", g.name)))
        } else if panels.len() == 1 {
            (plots, Some(format!("{}: illuminance on the surface (lx)", g.name)))
        } else {
            let title = format!("{}: illuminance on the surface (lx){shown}", g.name);
            let titled = plots
                .titled(&title, ("sans-serif", 22))
                .map_err(|e| fail(e.to_string()))?;
            (titled, None)
        };
        let rows = panels.len().div_ceil(cols);
        let areas = plots.split_evenly((rows, cols));
        for (panel, area) in panels.iter().zip(&areas) {
            let caption = single.clone().unwrap_or_else(|| {
                let n = panel.normal;
                format!("facing ({:.2}, {:.2}, {:.2})", n.x, n.y, n.z)
            });
            draw_panel(area, g, panel, &e, &lv, &caption).map_err(fail)?;
        }
        legend_bands(&legend, "lx", &lv, false).map_err(fail)?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    crate::plot::png(&buf, w, h).map_err(fail)
}

/// The image's width and height, and the panels per row, for `n` panels: one panel fills
/// 1000 × 760 (its legend 170 wide); more are 600 × 460 each, as close to square as they go.
fn panel_sizes(n: usize) -> (u32, u32, usize) {
    if n <= 1 {
        return (1000, 760, 1);
    }
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    (170 + 600 * cols as u32, 40 + 460 * rows as u32, cols)
}

/// One panel: its cells by band and its iso-lux lines, on axes of its own coordinates.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    g: &GridValues,
    panel: &Panel,
    e: &[f64],
    lv: &[f64],
    caption: &str,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let bands = lv.len() - 1;
    let band = |v: f64| lv.partition_point(|&l| l <= v).saturating_sub(1).min(bands - 1);
    let [nu, nv] = panel.shape;
    let [pu, pv] = panel.cell;
    let [u0, v0] = panel.origin;
    let (u1, v1) = (u0 + nu as f64 * pu, v0 + nv as f64 * pv);
    let (ux, vx) = if g.layout.shape.is_some() {
        ("x", "z")
    } else {
        ("u", "v")
    };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(u0..u1, v0..v1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(ux)
        .y_desc(vx)
        .draw()
        .map_err(err)?;
    let cells = panel.points.iter().enumerate().filter_map(|(k, p)| {
        let p = (*p)?;
        let (cu, cv) = (u0 + (k % nu) as f64 * pu, v0 + (k / nu) as f64 * pv);
        Some(Rectangle::new(
            [(cu, cv), (cu + pu, cv + pv)],
            band_colour(band(e[p]), bands).filled(),
        ))
    });
    chart.draw_series(cells).map_err(err)?;
    // iso-lux lines between the point values, over the squares whose four corners have points
    let at = |iu: usize, iv: usize| panel.points[iv * nu + iu];
    for &level in &lv[1..lv.len() - 1] {
        let mut segments = Vec::new();
        for iv in 0..nv.saturating_sub(1) {
            for iu in 0..nu.saturating_sub(1) {
                let corners = [(iu, iv), (iu + 1, iv), (iu + 1, iv + 1), (iu, iv + 1)].map(|(a, b)| at(a, b));
                let Some(corners) = corners.iter().copied().collect::<Option<Vec<usize>>>() else {
                    continue;
                };
                let mut cuts = Vec::new();
                for k in 0..4 {
                    let (a, b) = (corners[k], corners[(k + 1) % 4]);
                    let (va, vb) = (e[a], e[b]);
                    if (va < level) != (vb < level) {
                        let t = (level - va) / (vb - va);
                        let (pa, pb) = (g.layout.uv[a], g.layout.uv[b]);
                        cuts.push((pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])));
                    }
                }
                for pair in cuts.chunks_exact(2) {
                    segments.push(PathElement::new(vec![pair[0], pair[1]], BLACK.stroke_width(1)));
                }
            }
        }
        chart.draw_series(segments).map_err(err)?;
    }
    Ok(())
}
