//! `radiosity thermal`: the radiative exchange of a scene's thermal model.

use crate::report::Bars;
use crate::ThermalArgs;
use radiosity::io::matrix::{write_matrix, MatrixFormat};
use radiosity::scene::Boundary;
use radiosity::thermal::script_f;
use radiosity::Error;
use std::sync::Arc;

pub fn run(a: &ThermalArgs) -> Result<(), Error> {
    // Step: check arguments and outputs before any work
    radiosity::io::thermal::check_results_path(&a.output)?;
    if let Some(p) = &a.script_f {
        MatrixFormat::from_path(p)?;
    }
    let options = a.factors.options(Vec::new())?;
    crate::check_threads(a.threads)?;
    if let Some(t) = a.threads {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(t).build_global();
    }
    check_image_args(a)?;
    let outputs: Vec<&std::path::Path> = std::iter::once(a.output.as_path())
        .chain(a.script_f.as_deref())
        .chain(a.image.as_deref())
        .collect();
    radiosity::io::inputs::check_outputs(&outputs, &[a.scene.as_path()])?;
    let is_vs3 = has_extension(&a.scene, "vs3");
    let boundaries = boundaries(a, is_vs3)?;
    let (vs3, scene) = if is_vs3 {
        let v = radiosity::io::view3d::read_vs3(&a.scene)?;
        for w in v.warnings() {
            eprintln!("warning: {w}");
        }
        (Some(v), None)
    } else {
        let scene = radiosity::scene::load_with(&a.scene, a.files.files())?;
        radiosity::io::inputs::check_scene_outputs(&outputs, None, &scene)?;
        (None, Some(scene))
    };

    // Step: the facets' view factors, the problem, the solve
    let bars = Arc::new(Bars::new(a.quiet));
    let stop = {
        let b = bars.clone();
        crate::interrupt::stop_with(move || b.cancel())
    };
    let started = std::time::Instant::now();
    let (problem, stats) = match (&vs3, &scene) {
        (Some(v), _) => radiosity::pipeline::thermal_problem_vs3(v, &boundaries, a.ambient, &options, bars.as_ref())?,
        (_, Some(s)) => radiosity::pipeline::thermal_problem(s, &options, bars.as_ref())?,
        _ => unreachable!("a scene or a View3D file"),
    };
    let factors_seconds = started.elapsed().as_secs_f64();
    let solution = problem.solve()?;
    let exchange = match &a.script_f {
        Some(_) => {
            let f = script_f(&problem)?;
            Some(if a.facets { f } else { f.grouped(&problem) })
        }
        None => None,
    };
    let rows = if a.facets {
        solution.surfaces(&problem)
    } else {
        solution.groups(&problem)
    };

    // the image's pixels before any output is written, so a failure leaves none
    let image = match (&a.image, &scene) {
        (Some(_), Some(scene)) => Some(image_pixels(
            scene,
            &solution.surfaces(&problem),
            a.quantity.unwrap_or_default(),
        )?),
        _ => None,
    };

    // Step: the outputs (each written atomically; a signal now removes an unfinished file)
    drop(stop);
    if let (Some(path), Some(f)) = (&a.script_f, &exchange) {
        write_matrix(path, &f.names, 0.0, &|i, buf| {
            buf.clear();
            buf.extend((0..f.len()).map(|j| (j, f.get(i, j))).filter(|e| e.1 != 0.0));
        })?;
    }
    radiosity::io::thermal::write_results(&a.output, &rows)?;
    if let (Some(path), Some((pixels, unit)), Some(scene)) = (&a.image, &image, &scene) {
        let (w, h) = (scene.camera.width, scene.camera.height);
        crate::false_colour::write_values(path, w, h, pixels, unit, None)?;
    }
    if !a.quiet {
        let c = &problem.conditioning;
        eprintln!(
            "  {} objects, {} facets: view factors in {factors_seconds:.3}s ({} facet pairs, {} rays)",
            problem.groups().0.len(),
            problem.len(),
            stats.pairs,
            stats.rays
        );
        eprintln!(
            "  view factors as computed: row sums {:.6}..{:.6}; {} (largest change of a factor {:.2e})",
            c.row_sum_min,
            c.row_sum_max,
            if c.closed {
                "closed and made reciprocal"
            } else {
                "made reciprocal, the rest seen as the ambient"
            },
            c.largest_change
        );
        if let Some(t) = problem.ambient {
            eprintln!("  the ambient at {t} K gains {:.6e} W", solution.ambient_heat);
        }
        eprintln!("  energy balance: {:.1e} of the heat exchanged", solution.balance);
        for w in [&a.script_f, &Some(a.output.clone()), &a.image].into_iter().flatten() {
            eprintln!("  wrote {}", w.display());
        }
    }
    Ok(())
}

/// What `thermal --image` shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ThermalQuantity {
    /// Each facet's temperature, K.
    #[default]
    Temperature,
    /// Each facet's net radiative heat flux (leaving: positive where it gives off heat), W/m².
    HeatFlux,
}

/// `--image` and `--quantity`, checked before any work.
fn check_image_args(a: &ThermalArgs) -> Result<(), Error> {
    let Some(path) = &a.image else {
        if a.quantity.is_some() {
            return Err(Error::Invalid {
                message: "--quantity says what --image shows, and no --image is given".into(),
                hint: "add --image out.png, or leave --quantity out".into(),
            });
        }
        return Ok(());
    };
    if has_extension(&a.scene, "vs3") {
        return Err(Error::Invalid {
            message: format!(
                "--image needs a scene's camera, and `{}` is a View3D file",
                a.scene.display()
            ),
            hint: "give a scene (.toml) with a [camera], or leave --image out".into(),
        });
    }
    if !has_extension(path, "png") {
        return Err(Error::Invalid {
            message: format!("--image `{}` is not a .png file", path.display()),
            hint: "name the image .png (a false-colour map with a legend)".into(),
        });
    }
    Ok(())
}

/// Whether `path` ends in `.ext` (any case).
fn has_extension(path: &std::path::Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// The pixels of the false-colour image of each facet's `quantity` (`facets`: one row per
/// facet, in the order of the scene's surfaces) from the scene's camera, and the legend's unit.
fn image_pixels(
    scene: &radiosity::scene::Scene,
    facets: &[radiosity::thermal::GroupResult],
    quantity: ThermalQuantity,
) -> Result<(Vec<f64>, &'static str), Error> {
    let surfaces = radiosity::pipeline::surfaces(scene)?;
    let (values, unit): (Vec<f64>, _) = match quantity {
        ThermalQuantity::Temperature => (facets.iter().map(|r| r.temperature).collect(), "T [K]"),
        ThermalQuantity::HeatFlux => (facets.iter().map(|r| r.flux).collect(), "q [W/m²]"),
    };
    let pixels = radiosity::render::seen::surface_pixels(&scene.camera, &surfaces, &values)?;
    Ok((pixels, unit))
}

/// The boundary conditions given by flags (a .vs3 file's), by surface name.
fn boundaries(a: &ThermalArgs, is_vs3: bool) -> Result<Vec<(String, Boundary)>, Error> {
    let given = !a.temperature.is_empty() || !a.heat_flux.is_empty() || !a.adiabatic.is_empty() || a.ambient.is_some();
    if !is_vs3 {
        if given {
            return Err(Error::Invalid {
                message: "--temperature, --heat-flux, --adiabatic and --ambient apply to a View3D file (.vs3) only".into(),
                hint: "a scene gives its boundary conditions per object and its ambient in [thermal] (docs/scene-format.md)".into(),
            });
        }
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for (flag, values, make) in [
        (
            "--temperature",
            &a.temperature,
            Boundary::Temperature as fn(f64) -> Boundary,
        ),
        ("--heat-flux", &a.heat_flux, Boundary::HeatFlux as fn(f64) -> Boundary),
    ] {
        for v in values {
            let parsed = v
                .rsplit_once('=')
                .and_then(|(name, x)| Some((name.trim(), x.trim().parse::<f64>().ok()?)))
                .filter(|(name, _)| !name.is_empty());
            let Some((name, x)) = parsed else {
                return Err(Error::Invalid {
                    message: format!("{flag} {v} is not NAME=NUMBER"),
                    hint: format!("e.g. {flag} floor=300 (the surface's name in the .vs3 file)"),
                });
            };
            out.push((name.to_string(), make(x)));
        }
    }
    out.extend(a.adiabatic.iter().map(|n| (n.clone(), Boundary::Adiabatic)));
    Ok(out)
}
