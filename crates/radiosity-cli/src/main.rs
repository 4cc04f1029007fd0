//! `radiosity`: the command-line face of the radiosity engine.

mod converge;
mod factor_args;
mod false_colour;
mod formats;
mod illuminance;
mod interrupt;
mod plot;
mod report;
mod thermal;
mod viewfactors;

use clap::{Parser, Subcommand};
use factor_args::{MergeArgs, ThermalArgs, ViewFactorArgs};
use radiosity::scene::{FormFactorMethod, RenderMode, RenderSettings, Scene, SolverMethod, ToneMapping, MAX_THREADS};
use radiosity::Error;
use report::{print_error, Bars};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "radiosity",
    version,
    about = "A validated radiosity engine: scene in, light out."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a scene (or a model: .obj, .gltf, .glb, .ply, .stl) by radiosity and render it to
    /// an image (PNG, EXR or PFM); --export also writes the baked light (GLB, PLY, OBJ, CSV, NPY).
    Render(RenderArgs),
    /// Solve a scene and write its baked light only: `-o baked.glb` (unlit vertex colours), .ply
    /// or .obj (vertex colours), .csv or .npy (per element: area, normal, B per band).
    Bake(RenderArgs),
    /// Write the modeled geometry of a scene (triangles grouped per object, no colours) as
    /// .glb, .ply, .obj or .stl.
    Mesh(formats::MeshArgs),
    /// Write a scene as a Mitsuba 3 scene (scene.xml + PLY meshes) for a path-traced reference.
    ExportMitsuba(formats::MitsubaArgs),
    /// Image error metrics of an image against a reference (RMSE, mean relative error, per
    /// channel, optional mask).
    Compare(formats::CompareArgs),
    /// View factors between the faces of a mesh (OBJ, STL, PLY, glTF) or the polygons of a scene
    /// (--rows START:END: one shard of rows, for `viewfactors-merge`).
    Viewfactors(ViewFactorArgs),
    /// Merge view-factor shards (written by `viewfactors --rows`) into the whole matrix; refuses
    /// shards of another mesh or other options, overlaps and gaps. Groups and corrections run here.
    ViewfactorsMerge(MergeArgs),
    /// Radiative heat exchange between the grey surfaces of a scene: each object's temperature,
    /// net heat flux and heat, radiosity and irradiation (CSV); optionally Hottel's total
    /// exchange factors (script-F).
    Thermal(ThermalArgs),
    /// Illuminance at a scene's calculation grids (`[[grids]]`): horizontal and vertical, direct
    /// and indirect, per point (CSV, JSON), EN 12464-1's statistics (summary table) and an iso-lux
    /// plot (PNG) per grid (a surface grid: one panel per flat face), into a folder:
    /// `radiosity illuminance office.toml -o report/`.
    Illuminance(illuminance::IlluminanceArgs),
    /// Run every solver on a scene and plot residual against time and iterations (PNG + CSV).
    Converge(ConvergeArgs),
    /// Write a generated scene file (for benchmarks and demos).
    Generate {
        #[command(subcommand)]
        kind: GenerateKind,
    },
    /// Fit a least-squares B-spline to measured points (a CSV of x, y or x, y, z per line) and
    /// report how well it fits (RMS and largest distance); optionally write the curve.
    Fit {
        /// The points, one per line.
        points: PathBuf,
        /// Number of control points (else the fewest that meet --smoothing).
        #[arg(long)]
        control_points: Option<usize>,
        /// Largest sum of squared distances, when --control-points is not given (a finite
        /// number, 0 or more).
        #[arg(long, allow_negative_numbers = true)]
        smoothing: Option<f64>,
        /// Degree of the spline.
        #[arg(long, default_value_t = 3)]
        degree: usize,
        /// Fit a closed curve (the points go once around).
        #[arg(long)]
        closed: bool,
        /// Write the control points and 200 points of the fitted curve here (CSV).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Serve a live viewer of a scene in the browser: the solution converging, materials to
    /// edit, a profile surface to fit, the scene file watched (docs/viewer.md).
    Serve(ServeArgs),
    /// Print the JSON Schema of the scene format (or write it to a file).
    Schema {
        /// Write here instead of standard output.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

#[derive(clap::Args)]
struct ServeArgs {
    /// The scene file (.toml) or a model (.obj, .gltf, .glb, .ply, .stl).
    scene: PathBuf,
    /// Address to listen on (loopback unless --open-to-network).
    #[arg(long, default_value = "127.0.0.1")]
    host: std::net::IpAddr,
    /// Port (0: any free port; the URL printed names it).
    #[arg(long, default_value_t = 8080)]
    port: u16,
    /// Shooting stops when the unshot power is this fraction of the emitted power.
    #[arg(long, default_value_t = 1e-5)]
    tolerance: f64,
    /// Do not reload the scene when its file changes.
    #[arg(long)]
    no_watch: bool,
    /// Allow a non-loopback --host (the viewer has no authentication).
    #[arg(long)]
    open_to_network: bool,
    #[command(flatten)]
    files: formats::FilesArg,
}

#[derive(Subcommand)]
enum GenerateKind {
    /// An office floor: rooms of 4 × 5 m on a grid, each with desks, a shelf and two ceiling
    /// lights, doors between neighbours (about 11,000 elements per room at 0.1 m).
    Office {
        /// Number of rooms.
        #[arg(long, default_value_t = 4)]
        rooms: u32,
        /// Element size in metres.
        #[arg(long, default_value_t = 0.1)]
        element_size: f64,
        /// Seed of the desk placement.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Scene file to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// A city for view-factor benchmarks: a grid of blocks (four wings of 3 to 10 storeys
    /// around a courtyard) between 20 m streets, faces cut into panels, as an OBJ mesh.
    City {
        /// About this many facets (panels), from 100 to 2000000 (10000 to 1000000 for scale runs).
        #[arg(long, default_value_t = 20_000)]
        facets: u64,
        /// Seed of the wing heights.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Mesh file to write (.obj).
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(clap::Args)]
struct ConvergeArgs {
    /// Scene file (TOML). Without one, the built-in Cornell box.
    scene: Option<PathBuf>,
    /// The chart (.png).
    #[arg(short, long)]
    output: PathBuf,
    /// The history as CSV (default: the chart's path with .csv).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Stop each solver at this residual.
    #[arg(long, default_value_t = 1e-8)]
    tolerance: f64,
    /// Also run Gauss–Seidel and shooting over-relaxed by these factors, e.g. `--relaxation 1.1,1.2,1.3`.
    #[arg(long, value_delimiter = ',')]
    relaxation: Vec<f64>,
    /// Largest element edge (overrides the scene's meshing).
    #[arg(long)]
    element_size: Option<f64>,
    /// No progress bars and no summary.
    #[arg(short, long)]
    quiet: bool,
    #[command(flatten)]
    files: formats::FilesArg,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file (TOML) or model file (.obj, .gltf, .glb, .ply, .stl: framed with a default
    /// camera and a head light if it has none). Without one, the built-in Cornell box.
    scene: Option<PathBuf>,
    /// Output image: .png (tone-mapped sRGB), .exr or .pfm (linear radiance). With `bake`: the
    /// baked file (as for --export).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the baked light (repeatable): .glb (linear COLOR_0, KHR_materials_unlit),
    /// .ply or .obj (sRGB vertex colours), .stl (geometry), .csv or .npy (per element: object,
    /// area, normal, centroid, B per band). Colours get the image's exposure and tone mapping.
    #[arg(long)]
    export: Vec<PathBuf>,
    /// Also write the linear radiance image here (.exr or .pfm; cd/m² per band when the scene
    /// states its `unit` and its light in lighting units).
    #[arg(long)]
    linear: Option<PathBuf>,
    /// Write the -o image (.png) as false colour of the luminance (cd/m²) or the illuminance
    /// (lx) of what each pixel sees, with a legend.
    #[arg(long, value_enum, value_name = "QUANTITY")]
    false_colour: Option<false_colour::FalseColour>,
    /// Solver (overrides the scene's solver.method). Every solver is held to the memory budget,
    /// the scene's solver.memory_budget_mib: 8192 MiB by default and never more than nine
    /// tenths of this machine's memory (a fixed default, not the whole machine: the estimate
    /// leaves out the rest of the run and other programs, and a scene is refused or run alike
    /// on every machine of 9 GiB or more); a solve that would need more is refused before it
    /// allocates, with the figure it needs.
    #[arg(long, value_enum)]
    solver: Option<SolverMethod>,
    /// Form-factor method (overrides form_factors.method).
    #[arg(long, value_enum)]
    form_factors: Option<FormFactorMethod>,
    /// Largest element edge (overrides meshing.element_size for every object).
    #[arg(long)]
    element_size: Option<f64>,
    /// Rounds of adaptive subdivision at shadow edges for the dense solvers (overrides
    /// meshing.adaptive_levels; 0 turns it off).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=6))]
    adaptive: Option<u32>,
    /// Image mode (overrides render.mode).
    #[arg(long, value_enum)]
    mode: Option<RenderMode>,
    /// Camera samples per pixel, 1 to 65536 (overrides render.samples_per_pixel).
    #[arg(long)]
    spp: Option<u32>,
    /// Extra samples for pixels an edge crosses, 0 for none (overrides render.edge_samples).
    #[arg(long)]
    edge_samples: Option<u32>,
    /// Facets meeting at less than DEGREES are shaded smooth, 0 for flat (overrides render.crease_angle).
    #[arg(long, value_name = "DEGREES", value_parser = parse_crease_angle)]
    crease_angle: Option<f64>,
    /// Image size WIDTHxHEIGHT, each 1 to 16384 (overrides camera.resolution).
    #[arg(long, value_parser = parse_resolution)]
    resolution: Option<(u32, u32)>,
    /// Exposure in stops (overrides render.exposure).
    #[arg(long, allow_negative_numbers = true)]
    exposure: Option<f64>,
    /// Tone mapping (overrides render.tone_mapping).
    #[arg(long, value_enum)]
    tone_mapping: Option<ToneMapping>,
    /// Worker threads, 1 to 1024 (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Write intermediate images into this folder while solving (progressive display).
    #[arg(long)]
    snapshots: Option<PathBuf>,
    /// With --snapshots: every N iterations (`--every 5`) or seconds (`--every 0.5s`).
    #[arg(long, default_value = "1", value_parser = parse_every)]
    every: Every,
    /// No progress bars and no summary.
    #[arg(short, long)]
    quiet: bool,
    #[command(flatten)]
    files: formats::FilesArg,
}

/// How often snapshots are written.
#[derive(Clone, Copy, Debug)]
pub enum Every {
    Iterations(u64),
    Seconds(f64),
}

fn parse_every(s: &str) -> Result<Every, String> {
    let t = s.trim();
    if let Some(sec) = t.strip_suffix('s') {
        let v: f64 = sec
            .trim()
            .parse()
            .map_err(|_| "expected a number of seconds, e.g. 0.5s")?;
        if v > 0.0 && v.is_finite() {
            return Ok(Every::Seconds(v));
        }
        return Err("seconds must be positive".into());
    }
    match t.parse::<u64>() {
        Ok(n) if n > 0 => Ok(Every::Iterations(n)),
        _ => Err("expected a positive whole number of iterations (e.g. 5) or seconds (e.g. 0.5s)".into()),
    }
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or("expected WIDTHxHEIGHT, e.g. 512x512")?;
    let w: u64 = w.trim().parse().map_err(|_| "width is not a whole number")?;
    let h: u64 = h.trim().parse().map_err(|_| "height is not a whole number")?;
    if let Some(problem) = radiosity::scene::Camera::size_problem(w, h) {
        return Err(problem);
    }
    Ok((w as u32, h as u32))
}

fn parse_crease_angle(s: &str) -> Result<f64, String> {
    let a: f64 = s.trim().parse().map_err(|_| "expected an angle in degrees, e.g. 60")?;
    match radiosity::scene::RenderSettings::crease_angle_error(a) {
        Some(e) => Err(e),
        None => Ok(a),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install();
    match cli.command {
        Command::Render(args) => render(args),
        Command::Bake(mut args) => {
            if let Some(o) = args.output.take() {
                args.export.insert(0, o);
            }
            if args.export.is_empty() {
                print_error(&Error::Invalid {
                    message: "bake needs an output: -o baked.glb".into(),
                    hint: "name a .glb, .ply, .obj, .stl, .csv or .npy file".into(),
                });
                return ExitCode::FAILURE;
            }
            render(args)
        }
        Command::Mesh(args) => simple(formats::run_mesh(&args)),
        Command::ExportMitsuba(args) => simple(formats::run_mitsuba(&args)),
        Command::Compare(args) => simple(formats::run_compare(&args)),
        Command::Converge(args) => match converge::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(Error::Cancelled) => ExitCode::from(130),
            Err(e) => {
                print_error(&e);
                ExitCode::FAILURE
            }
        },
        Command::Thermal(args) => cancellable(thermal::run(&args)),
        Command::Illuminance(args) => cancellable(illuminance::run(&args)),
        Command::Viewfactors(args) => cancellable(viewfactors::run(&args)),
        Command::ViewfactorsMerge(args) => cancellable(viewfactors::merge(&args)),
        Command::Generate {
            kind:
                GenerateKind::Office {
                    rooms,
                    element_size,
                    seed,
                    output,
                },
        } => {
            let written = radiosity::generate::office(rooms, element_size, seed)
                .and_then(|text| radiosity::io::write_atomic(&output, |w| w.write_all(text.as_bytes())));
            match written {
                Ok(()) => {
                    eprintln!("wrote an office of {rooms} rooms to {}", output.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    print_error(&e);
                    ExitCode::FAILURE
                }
            }
        }
        Command::Generate {
            kind: GenerateKind::City { facets, seed, output },
        } => {
            let written = radiosity::generate::city(facets, seed).and_then(|(text, count)| {
                radiosity::io::write_atomic(&output, |w| w.write_all(text.as_bytes())).map(|()| count)
            });
            match written {
                Ok(count) => {
                    eprintln!("wrote a city of {count} facets to {}", output.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    print_error(&e);
                    ExitCode::FAILURE
                }
            }
        }
        Command::Fit {
            points,
            control_points,
            smoothing,
            degree,
            closed,
            output,
        } => match run_fit(&points, control_points, smoothing, degree, closed, output.as_deref()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                print_error(&e);
                ExitCode::FAILURE
            }
        },
        Command::Serve(args) => match serve(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                print_error(&e);
                ExitCode::FAILURE
            }
        },
        Command::Schema { output } => {
            let schema = radiosity::scene::json_schema();
            match output {
                None => {
                    println!("{schema}");
                    ExitCode::SUCCESS
                }
                Some(p) => match radiosity::io::write_atomic(&p, |w| writeln!(w, "{schema}")) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => {
                        print_error(&e);
                        ExitCode::FAILURE
                    }
                },
            }
        }
    }
}

/// Exit 130 with a note when cancelled, else as [`simple`].
fn cancellable(r: Result<(), Error>) -> ExitCode {
    match r {
        Err(Error::Cancelled) => {
            eprintln!("radiosity: cancelled; nothing was written");
            ExitCode::from(130)
        }
        r => simple(r),
    }
}

fn simple(r: Result<(), Error>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            print_error(&e);
            ExitCode::FAILURE
        }
    }
}

fn apply_overrides(scene: &mut Scene, a: &RenderArgs) {
    if let Some(s) = a.solver {
        scene.solver.method = s;
    }
    if let Some(f) = a.form_factors {
        scene.form_factors.method = f;
    }
    if let Some(s) = a.element_size {
        scene.element_size = Some(s);
        for o in &mut scene.objects {
            o.element_size = None;
        }
    }
    if let Some(l) = a.adaptive {
        scene.adaptive.levels = l;
    }
    if let Some(m) = a.mode {
        scene.render.mode = m;
        scene.render.direct_any_objects = m == radiosity::scene::RenderMode::Direct;
    }
    if let Some(s) = a.spp {
        scene.render.samples_per_pixel = s;
    }
    if let Some(s) = a.edge_samples {
        scene.render.edge_samples = s;
    }
    if let Some(c) = a.crease_angle {
        scene.render.crease_angle = c;
    }
    if let Some((w, h)) = a.resolution {
        scene.camera.width = w;
        scene.camera.height = h;
    }
    if let Some(e) = a.exposure {
        scene.render.exposure = e;
    }
    if let Some(t) = a.tone_mapping {
        scene.render.tone_mapping = t;
    }
}

fn check_args(a: &RenderArgs) -> Result<(), Error> {
    let bad = |message: String, hint: &str| {
        Err(Error::Invalid {
            message,
            hint: hint.into(),
        })
    };
    if let Some(s) = a.element_size {
        if !(s > 0.0 && s.is_finite()) {
            return bad(
                format!("--element-size {s} is not a positive length"),
                "give a length in scene units, e.g. --element-size 30",
            );
        }
    }
    if a.spp == Some(0) {
        return bad(
            "--spp 0: an image needs at least one sample per pixel".into(),
            "use --spp 1 or more",
        );
    }
    let max = RenderSettings::MAX_SAMPLES;
    for (flag, v) in [("--spp", a.spp), ("--edge-samples", a.edge_samples)] {
        if let Some(v) = v.filter(|&v| v > max) {
            return bad(
                format!("{flag} {v} is more than {max}, the most it takes"),
                "the render's work grows with it; a few to a few hundred samples are usual",
            );
        }
    }
    if a.false_colour.is_some() {
        let png = a
            .output
            .as_ref()
            .and_then(|o| o.extension())
            .is_some_and(|e| e.eq_ignore_ascii_case("png"));
        if !png {
            return bad(
                "--false-colour needs a PNG output: -o map.png".into(),
                "the false-colour image is a PNG with a legend; --linear writes the values (.exr)",
            );
        }
    }
    check_threads(a.threads)?;
    if let Some(e) = a.exposure {
        if !e.is_finite() {
            return bad(
                "--exposure is not a finite number".into(),
                "give stops, e.g. --exposure 1",
            );
        }
    }
    match &a.output {
        Some(o) => {
            radiosity::io::ImageFormat::from_path(o)?;
        }
        None if a.export.is_empty() => {
            return bad(
                "no output: give -o IMAGE or --export FILE".into(),
                "e.g. -o out.png, or --export baked.glb",
            )
        }
        None => {}
    }
    for e in &a.export {
        formats::check_export(e)?;
    }
    if let Some(l) = &a.linear {
        if radiosity::io::ImageFormat::from_path(l)? == radiosity::io::ImageFormat::Png {
            return bad(
                "--linear must name a .exr or .pfm file".into(),
                "PNG is tone-mapped; use --linear out.exr",
            );
        }
    }
    Ok(())
}

/// `--threads`: from 1 to [`MAX_THREADS`].
pub(crate) fn check_threads(threads: Option<usize>) -> Result<(), Error> {
    match threads {
        Some(t) if t == 0 || t > MAX_THREADS => Err(Error::Invalid {
            message: format!("--threads {t} is outside 1 to {MAX_THREADS}"),
            hint: "use --threads 1 or more (about the machine's cores), or leave it out to use every core".into(),
        }),
        _ => Ok(()),
    }
}

fn render(args: RenderArgs) -> ExitCode {
    match run_render(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Error::Cancelled) => ExitCode::from(130),
        Err(e) => {
            print_error(&e);
            ExitCode::FAILURE
        }
    }
}

fn run_render(args: &RenderArgs) -> Result<(), Error> {
    check_args(args)?;
    if let Some(t) = args.threads {
        // a second initialisation cannot happen here: this is the only place that sets it
        let _ = rayon::ThreadPoolBuilder::new().num_threads(t).build_global();
    }
    let started = std::time::Instant::now();
    let mut scene = formats::load_input(args.scene.as_deref(), args.quiet, args.files)?;
    let outputs: Vec<&std::path::Path> = args
        .output
        .iter()
        .chain(&args.linear)
        .chain(&args.export)
        .map(PathBuf::as_path)
        .collect();
    radiosity::io::inputs::check_scene_outputs(&outputs, args.scene.as_deref(), &scene)?;
    apply_overrides(&mut scene, args);
    let bars = Arc::new(Bars::new(args.quiet));
    let mut stop = Some({
        let b = bars.clone();
        interrupt::stop_with(move || b.cancel())
    });
    if let Ok(v) = std::env::var("RADIOSITY_STOP_AFTER_ITERATIONS") {
        // for tests of an interrupted solve: behave as if Ctrl-C came after this many iterations
        bars.stop_after(v.parse().unwrap_or(0));
    }
    let mut hooks = report::RenderHooks::new(args, &scene);
    let mut solved = radiosity::pipeline::run(&scene, bars.as_ref(), &mut hooks)?;
    let mut snapshots = hooks.snapshots;
    if let Some(obs) = snapshots.as_ref() {
        obs.error()?;
    }
    // a stopped solve still gives an image: render it without letting the stop cancel that too
    let stopped = solved.solution.cancelled;
    if stopped {
        // the stop is spent: another signal ends the program (removing any unfinished file)
        stop = None;
    }
    let quiet_bars = Bars::new(true);
    let render_progress: &dyn radiosity::progress::Progress = if stopped { &quiet_bars } else { bars.as_ref() };
    let wants_image = args.output.is_some() || args.linear.is_some() || snapshots.is_some();
    if wants_image {
        let image = radiosity::pipeline::render_solved(&scene, &mut solved, render_progress)?;
        // the files: a signal while they are written removes the unfinished one and ends the run
        stop = None;
        match (&args.output, args.false_colour) {
            (Some(o), Some(q)) => false_colour::write(o, &scene, &solved, q, render_progress)?,
            (Some(o), None) => radiosity::io::write_image(o, &image, scene.render.exposure, scene.render.tone_mapping)?,
            _ => {}
        }
        if let Some(l) = &args.linear {
            radiosity::io::write_image(l, &image, 0.0, ToneMapping::Clamp)?;
        }
        if let Some(obs) = snapshots.as_mut() {
            obs.write_final(&image)?;
        }
    }
    drop(stop);
    formats::write_exports(&args.export, &scene, &solved, args.quiet)?;
    if stopped {
        report::summary(&scene, &solved, args, started.elapsed().as_secs_f64());
        eprintln!(
            "radiosity: stopped after {} iterations; wrote the solution so far to {}",
            solved.solution.iterations,
            args.output
                .as_ref()
                .or(args.export.first())
                .map_or(String::new(), |p| p.display().to_string())
        );
        return Err(Error::Cancelled);
    }
    if !args.quiet {
        report::summary(&scene, &solved, args, started.elapsed().as_secs_f64());
    }
    Ok(())
}

fn run_fit(
    path: &std::path::Path,
    control_points: Option<usize>,
    smoothing: Option<f64>,
    degree: usize,
    closed: bool,
    output: Option<&std::path::Path>,
) -> Result<(), Error> {
    use radiosity::modeling::fit::{check_smoothing, fit_bspline, read_points_csv, FitOptions};
    if let Some(out) = output {
        radiosity::io::inputs::check_outputs(&[out], &[path])?;
    }
    if let Some(s) = smoothing {
        check_smoothing(s).map_err(|m| Error::Invalid {
            message: format!("--smoothing: {m}"),
            hint: "give the largest sum of squared distances from the points to the curve, e.g. --smoothing 0.01"
                .into(),
        })?;
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: format!("cannot read the points: {e}"),
        source: Some(e),
    })?;
    let points = read_points_csv(&text).map_err(|e| Error::Invalid {
        message: e.located(&path.display().to_string()),
        hint: "one point per line: x, y or x, y, z".into(),
    })?;
    let options = FitOptions {
        degree,
        control_points,
        smoothing,
        closed,
    };
    let fit = fit_bspline(&points, &options).map_err(|message| Error::Invalid {
        message: format!("{}: {message}", path.display()),
        hint: "use fewer control points or a lower degree, or give more points".into(),
    })?;
    eprintln!(
        "fitted a degree-{degree} B-spline with {} control points to {} points: RMS distance {:.6e}, largest {:.6e}",
        fit.control_points,
        points.len(),
        fit.rms,
        fit.max
    );
    if let Some(out) = output {
        radiosity::io::write_atomic(out, |w| {
            writeln!(w, "# control points")?;
            for p in &fit.curve.points {
                writeln!(w, "{},{},{}", p.x, p.y, p.z)?;
            }
            writeln!(w, "# curve")?;
            let (a, b) = fit.curve.domain();
            for k in 0..200 {
                let p = fit.curve.point(a + (b - a) * k as f64 / 199.0);
                writeln!(w, "{},{},{}", p.x, p.y, p.z)?;
            }
            Ok(())
        })?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

/// `radiosity serve`: prints the URL, then serves until Ctrl-C.
fn serve(args: &ServeArgs) -> Result<(), Error> {
    let mut server = radiosity_web::start(radiosity_web::Options {
        scene: args.scene.clone(),
        host: args.host,
        port: args.port,
        tolerance: args.tolerance,
        watch: !args.no_watch,
        open_to_network: args.open_to_network,
        files: args.files.files(),
    })?;
    for n in &server.notes {
        eprintln!("radiosity: {n}");
    }
    let stopper = server.stopper();
    let _stop = interrupt::stop_with(move || stopper.stop());
    println!("radiosity: serving {} at {}", args.scene.display(), server.url());
    println!("radiosity: press Ctrl-C to stop");
    use std::io::Write as _;
    let _ = std::io::stdout().flush();
    server.wait()
}
