//! `radiosity converge`: every solver on one scene, residual against time and iterations.

use crate::report::Bars;
use crate::ConvergeArgs;
use plotters::prelude::*;
use radiosity::scene::SolverMethod;
use radiosity::solve::{residual, Observer};
use radiosity::Error;

/// Records the true residual |E + ρFB − B|∞ / |B|∞ of the displayed solution after every
/// iteration (every `stride` shots for shooting).
struct Recorder<'a> {
    elements: &'a radiosity::mesh::Elements,
    form_factors: &'a radiosity::formfactor::FormFactors,
    stride: u64,
    /// (iteration, seconds, residual)
    points: Vec<(f64, f64, f64)>,
    /// Seconds spent measuring, subtracted from the solver's clock.
    spent: f64,
}

impl Observer for Recorder<'_> {
    fn wants(&mut self, iteration: u64, _elapsed: f64) -> bool {
        iteration.is_multiple_of(self.stride)
    }
    fn observe(&mut self, iteration: u64, elapsed: f64, display: &[f64]) {
        let t = std::time::Instant::now();
        let r = residual(self.elements, self.form_factors, display);
        self.points
            .push((iteration as f64 / self.stride as f64, elapsed - self.spent, r));
        self.spent += t.elapsed().as_secs_f64();
    }
}

pub fn run(a: &ConvergeArgs) -> Result<(), Error> {
    let invalid = |message: String, hint: &str| Error::Invalid {
        message,
        hint: hint.into(),
    };
    if a.output
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
        != Some("png")
    {
        return Err(invalid(
            format!("'{}' is not a .png file", a.output.display()),
            "name the chart out.png",
        ));
    }
    if !(a.tolerance > 0.0 && a.tolerance < 1.0) {
        return Err(invalid(
            format!("--tolerance {} is not in (0, 1)", a.tolerance),
            "e.g. --tolerance 1e-8",
        ));
    }
    let mut scene = match &a.scene {
        Some(p) => radiosity::scene::load_with(p, a.files.files())?,
        None => radiosity::scene::cornell_box(),
    };
    let csv = a.csv.clone().unwrap_or_else(|| a.output.with_extension("csv"));
    radiosity::io::inputs::check_scene_outputs(&[&a.output, &csv], a.scene.as_deref(), &scene)?;
    if let Some(s) = a.element_size {
        if !(s > 0.0 && s.is_finite()) {
            return Err(invalid(
                format!("--element-size {s} is not a positive length"),
                "e.g. --element-size 40",
            ));
        }
        scene.element_size = Some(s);
        scene.objects.iter_mut().for_each(|o| o.element_size = None);
    }
    let bars = Bars::new(a.quiet);
    let prepared = radiosity::pipeline::prepare(&scene, &bars)?;
    let n = prepared.elements.len() as u64;

    // Step: every solver from the same form factors
    if a.relaxation.iter().any(|w| !(*w > 0.0 && *w < 2.0)) {
        return Err(invalid(
            "--relaxation factors must lie in (0, 2)".into(),
            "e.g. --relaxation 1.1,1.2",
        ));
    }
    let mut runs: Vec<(SolverMethod, f64)> = vec![
        (SolverMethod::Jacobi, 1.0),
        (SolverMethod::GaussSeidel, 1.0),
        (SolverMethod::Shooting, 1.0),
        (SolverMethod::Direct, 1.0),
    ];
    runs.extend(a.relaxation.iter().map(|&w| (SolverMethod::GaussSeidel, w)));
    runs.extend(a.relaxation.iter().map(|&w| (SolverMethod::Shooting, w)));
    let mut series = Vec::new();
    for (method, omega) in runs {
        let mut settings = scene.solver.clone();
        settings.method = method;
        settings.relaxation = omega;
        settings.tolerance = a.tolerance;
        let stride = if method == SolverMethod::Shooting {
            (n / 8).max(1)
        } else {
            1
        };
        let mut rec = Recorder {
            elements: &prepared.elements,
            form_factors: &prepared.form_factors,
            stride,
            points: vec![(
                0.0,
                0.0,
                residual(&prepared.elements, &prepared.form_factors, &prepared.elements.emission),
            )],
            spent: 0.0,
        };
        let sol =
            radiosity::solve::solve_observed(&prepared.elements, &prepared.form_factors, &settings, &bars, &mut rec)?;
        if method == SolverMethod::Direct {
            // one step: the residual stays where it was until the factorisation ends
            let r0 = rec.points[0].2;
            let r = sol.history.last().map_or(0.0, |h| h.residual);
            rec.points.push((1.0, sol.seconds, r0));
            rec.points.push((1.0, sol.seconds, r.max(1e-300)));
        }
        let name = match (omega == 1.0, method) {
            (true, _) => format!("{method:?}").to_lowercase(),
            (false, SolverMethod::Shooting) => format!("shooting-{omega}"),
            (false, _) => format!("sor-{omega}"),
        };
        if !a.quiet {
            eprintln!(
                "  {:<13} {:>8} iterations {:>8.3}s  final residual {:.2e}",
                name,
                sol.iterations,
                sol.seconds,
                rec.points.last().map_or(0.0, |p| p.2)
            );
        }
        series.push((name, rec.points));
    }

    // Step: the CSV, then the chart
    let csv = a.csv.clone().unwrap_or_else(|| a.output.with_extension("csv"));
    radiosity::io::write_atomic(&csv, |w| {
        writeln!(w, "solver,iteration,seconds,residual")?;
        for (m, pts) in &series {
            for (it, t, r) in pts {
                writeln!(w, "{m},{it},{t},{r:e}")?;
            }
        }
        Ok(())
    })?;
    let png = draw(&series, n)?;
    radiosity::io::write_atomic(&a.output, |w| w.write_all(&png))?;
    if !a.quiet {
        eprintln!("  wrote {} and {}", a.output.display(), csv.display());
    }
    Ok(())
}

type Series = Vec<(String, Vec<(f64, f64, f64)>)>;

fn draw(series: &Series, elements: u64) -> Result<Vec<u8>, Error> {
    let fail = |e: String| Error::Invalid {
        message: format!("cannot draw the chart: {e}"),
        hint: "write the CSV only".into(),
    };
    crate::plot::register_font().map_err(fail)?;
    let (w, h) = (1200u32, 500u32);
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let panels = root.split_evenly((1, 2));
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(255, 127, 14),
            RGBColor(44, 160, 44),
            RGBColor(214, 39, 40),
        ];
        let lo = series
            .iter()
            .flat_map(|s| s.1.iter().map(|p| p.2))
            .filter(|r| *r > 0.0)
            .fold(1.0f64, f64::min)
            .max(1e-16);
        let hi = series.iter().flat_map(|s| s.1.iter().map(|p| p.2)).fold(lo, f64::max) * 2.0;
        for (k, panel) in panels.iter().enumerate() {
            let by_time = k == 0;
            let xmax = series
                .iter()
                .flat_map(|s| s.1.iter().map(|p| if by_time { p.1 } else { p.0 }))
                .fold(1e-9, f64::max)
                * 1.05;
            let caption = if by_time {
                "residual against time".to_string()
            } else {
                format!("residual against sweeps (shooting: shots / {elements})")
            };
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..xmax, (lo / 2.0..hi).log_scale())
                .map_err(|e| fail(e.to_string()))?;
            chart
                .configure_mesh()
                .x_desc(if by_time { "seconds" } else { "sweeps" })
                .y_desc("max |E + ρFB − B| / max B")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()
                .map_err(|e| fail(e.to_string()))?;
            for (i, (m, pts)) in series.iter().enumerate() {
                let c = colours[i % colours.len()];
                let line: Vec<(f64, f64)> = pts
                    .iter()
                    .map(|p| (if by_time { p.1 } else { p.0 }, p.2.max(lo / 2.0)))
                    .collect();
                chart
                    .draw_series(LineSeries::new(line, c.stroke_width(2)))
                    .map_err(|e| fail(e.to_string()))?
                    .label(m.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| fail(e.to_string()))?;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    crate::plot::png(&buf, w, h).map_err(fail)
}
