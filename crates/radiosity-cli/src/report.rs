//! Terminal output: progress bars, the end-of-run summary, and errors with their source snippet.

use indicatif::{ProgressBar, ProgressStyle};
use radiosity::pipeline::Solved;
use radiosity::progress::Progress;
use radiosity::scene::{Scene, SolverMethod};
use radiosity::{Error, SceneError};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

/// One progress bar per stage, drawn on standard error (hidden when it is not a terminal).
pub struct Bars {
    quiet: bool,
    bar: Mutex<Option<ProgressBar>>,
    cancelled: AtomicBool,
    /// Units the solve stage may advance before it is told to stop (tests); u64::MAX: never.
    stop_after: AtomicU64,
    solving: AtomicBool,
    done: AtomicU64,
}

impl Bars {
    pub fn new(quiet: bool) -> Bars {
        Bars {
            quiet,
            bar: Mutex::new(None),
            cancelled: AtomicBool::new(false),
            stop_after: AtomicU64::new(u64::MAX),
            solving: AtomicBool::new(false),
            done: AtomicU64::new(0),
        }
    }

    /// Behave as if Ctrl-C came after the solver reported `n` iterations.
    pub fn stop_after(&self, n: u64) {
        self.stop_after.store(n, Ordering::Relaxed);
    }

    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    fn current(&self) -> Option<ProgressBar> {
        self.bar.lock().ok().and_then(|b| b.clone())
    }
}

impl Progress for Bars {
    fn start(&self, stage: &str, total: u64) {
        self.solving.store(stage.starts_with("solve"), Ordering::Relaxed);
        self.done.store(0, Ordering::Relaxed);
        if self.quiet {
            return;
        }
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template("{prefix:>22} [{bar:32}] {percent:>3}% {elapsed_precise} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(stage.to_string());
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(bar);
        }
    }
    fn advance(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        if self.solving.load(Ordering::Relaxed) && done >= self.stop_after.load(Ordering::Relaxed) {
            self.cancel();
        }
        if let Some(b) = self.current() {
            b.inc(n);
        }
    }
    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock() {
            if let Some(bar) = b.take() {
                bar.finish_and_clear();
            }
        }
    }
    fn message(&self, text: &str) {
        if !self.quiet {
            eprintln!("{text}");
        }
    }
    fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

/// The end-of-run summary on standard error.
pub fn summary(scene: &Scene, s: &Solved, args: &super::RenderArgs, total: f64) {
    let ff = &s.form_factors.stats;
    let t = &s.timings;
    let sol = &s.solution;
    let name = |m: radiosity::scene::SolverMethod| m.as_str();
    eprintln!(
        "  elements       {:>10}   ({} surfaces)",
        s.elements.len(),
        s.surfaces.surfaces.len()
    );
    match &s.hierarchy {
        Some(h) => eprintln!(
            "  links          {:>9.3}s   {} links, {} nodes ({} roots), {} rays, {} shafts, {:.0} MiB",
            t.form_factors,
            h.links,
            h.nodes,
            h.roots,
            h.rays,
            h.shafts,
            h.bytes as f64 / 1048576.0
        ),
        None => eprintln!(
            "  form factors   {:>9.3}s   {:?}, {} pairs, {} rays ({:.1} M rays/s)",
            t.form_factors,
            scene.form_factors.method,
            ff.pairs,
            ff.rays,
            ff.rays as f64 / ff.seconds.max(1e-9) / 1e6
        ),
    }
    eprintln!(
        "  solve          {:>9.3}s   {}, {} iterations, residual {:.2e}{}",
        t.solve,
        name(sol.method),
        sol.iterations,
        sol.history.last().map_or(0.0, |h| h.residual),
        if sol.converged {
            ""
        } else if sol.cancelled {
            " (interrupted before it converged)"
        } else {
            " (NOT converged: raise solver.max_iterations)"
        }
    );
    eprintln!(
        "  render         {:>9.3}s   {}x{}, {} spp, {:?}",
        t.render,
        scene.camera.width,
        scene.camera.height,
        scene.render.samples_per_pixel,
        radiosity::pipeline::render_mode(scene, &s.surfaces)
    );
    let wrote: Vec<String> = args
        .output
        .iter()
        .chain(&args.export)
        .map(|p| p.display().to_string())
        .collect();
    eprintln!("  total          {:>9.3}s   wrote {}", total, wrote.join(", "));
}

/// Prints an error: scene errors with their snippet (miette), others as text with the hint.
pub fn print_error(e: &Error) {
    match e {
        Error::Scene(se) => print_scene_error(se),
        other => eprintln!("error: {other}"),
    }
}

fn print_scene_error(se: &SceneError) {
    use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteDiagnostic, NamedSource};
    let location = if se.line > 0 {
        format!("{}:{}:{}", se.file, se.line, se.column)
    } else {
        se.file.clone()
    };
    eprintln!("error: {location}: {}", se.message);
    if let (Some(text), Some(span)) = (&se.source_text, &se.span) {
        let mut diag = MietteDiagnostic::new(se.message.clone());
        if let Some(h) = &se.hint {
            diag = diag.with_help(h.clone());
        }
        let len = span.end.saturating_sub(span.start).max(1);
        diag = diag.with_label(LabeledSpan::at(
            span.start..span.start + len.min(text.len().saturating_sub(span.start)),
            "here",
        ));
        let report = miette::Report::new(diag).with_source_code(NamedSource::new(se.file.clone(), text.clone()));
        let mut out = String::new();
        let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor());
        if handler.render_report(&mut out, report.as_ref()).is_ok() {
            eprint!("{out}");
            return;
        }
    }
    if let Some(h) = &se.hint {
        eprintln!("  hint: {h}");
    }
}

/// What `render` and `bake` watch of the pipeline: the solver chosen (printed for `auto`) and,
/// with `--snapshots`, intermediate images.
pub struct RenderHooks<'a> {
    args: &'a super::RenderArgs,
    scene: &'a Scene,
    pub snapshots: Option<Snapshots<'a>>,
}

impl<'a> RenderHooks<'a> {
    pub fn new(args: &'a super::RenderArgs, scene: &'a Scene) -> Self {
        RenderHooks {
            args,
            scene,
            snapshots: None,
        }
    }
}

impl radiosity::pipeline::Hooks for RenderHooks<'_> {
    fn chosen(
        &mut self,
        scene: &Scene,
        choice: &radiosity::pipeline::Choice,
        surfaces: &radiosity::modeling::Surfaces,
        _progress: &dyn Progress,
    ) -> Result<(), Error> {
        if scene.solver.method == SolverMethod::Auto && !self.args.quiet {
            eprintln!("solver: {} ({})", choice.method.as_str(), choice.reason);
        }
        if let (Some(dir), SolverMethod::Hierarchical) = (&self.args.snapshots, choice.method) {
            // a hierarchical solve hands over its own elements with each solution
            self.snapshots = Some(Snapshots::for_surfaces(dir, self.args.every, self.scene, surfaces)?);
        }
        Ok(())
    }

    fn prepared(&mut self, p: &radiosity::pipeline::Prepared) -> Result<(), Error> {
        if let Some(dir) = &self.args.snapshots {
            self.snapshots = Some(Snapshots::new(dir, self.args.every, self.scene, p)?);
        }
        Ok(())
    }

    fn observer(&mut self) -> Option<&mut dyn radiosity::solve::Observer> {
        self.snapshots
            .as_mut()
            .map(|s| s as &mut dyn radiosity::solve::Observer)
    }
}

/// Writes intermediate images while a solve runs.
pub struct Snapshots<'a> {
    dir: std::path::PathBuf,
    every: super::Every,
    scene: &'a Scene,
    surfaces: radiosity::modeling::Surfaces,
    elements: radiosity::mesh::Elements,
    exposed: Vec<f64>,
    last_time: f64,
    count: u32,
    failed: Option<String>,
}

impl<'a> Snapshots<'a> {
    pub fn new(
        dir: &std::path::Path,
        every: super::Every,
        scene: &'a Scene,
        p: &radiosity::pipeline::Prepared,
    ) -> Result<Self, Error> {
        let mut s = Self::for_surfaces(dir, every, scene, &p.surfaces)?;
        s.elements = p.elements.clone();
        s.exposed = p.form_factors.exposed.clone();
        Ok(s)
    }

    /// Snapshots of a solve that hands over its own elements with each solution (hierarchical).
    pub fn for_surfaces(
        dir: &std::path::Path,
        every: super::Every,
        scene: &'a Scene,
        surfaces: &radiosity::modeling::Surfaces,
    ) -> Result<Self, Error> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            message: format!("cannot create the snapshot folder: {e}"),
            source: Some(e),
        })?;
        Ok(Snapshots {
            dir: dir.to_path_buf(),
            every,
            scene,
            surfaces: surfaces.clone(),
            elements: radiosity::mesh::Elements::default(),
            exposed: Vec::new(),
            last_time: 0.0,
            count: 0,
            failed: None,
        })
    }

    fn write(&mut self, elements: &radiosity::mesh::Elements, exposed: &[f64], display: &[f64]) {
        let silent = radiosity::progress::Silent;
        let image =
            radiosity::pipeline::render_values(self.scene, &self.surfaces, elements, exposed, display, None, &silent);
        self.count += 1;
        let s = &self.scene.render;
        let result = image.and_then(|img| radiosity::io::write_image(&self.path(), &img, s.exposure, s.tone_mapping));
        if let Err(e) = result {
            self.failed = Some(e.to_string());
        }
    }

    fn path(&self) -> std::path::PathBuf {
        self.dir.join(format!("snapshot-{:04}.png", self.count))
    }

    /// The first error met while writing, if any.
    pub fn error(&self) -> Result<(), Error> {
        match &self.failed {
            Some(m) => Err(Error::Io {
                path: self.dir.clone(),
                message: m.clone(),
                source: None,
            }),
            None => Ok(()),
        }
    }

    /// The final image, as the last snapshot.
    pub fn write_final(&mut self, image: &radiosity::render::Image) -> Result<(), Error> {
        self.count += 1;
        let s = &self.scene.render;
        radiosity::io::write_image(&self.path(), image, s.exposure, s.tone_mapping)
    }
}

impl radiosity::solve::Observer for Snapshots<'_> {
    fn wants(&mut self, iteration: u64, elapsed: f64) -> bool {
        if self.failed.is_some() {
            return false;
        }
        match self.every {
            super::Every::Iterations(n) => iteration.is_multiple_of(n),
            super::Every::Seconds(s) => {
                if elapsed - self.last_time >= s {
                    self.last_time = elapsed;
                    true
                } else {
                    false
                }
            }
        }
    }

    fn observe(&mut self, _iteration: u64, _elapsed: f64, display: &[f64]) {
        let (elements, exposed) = (std::mem::take(&mut self.elements), std::mem::take(&mut self.exposed));
        self.write(&elements, &exposed, display);
        (self.elements, self.exposed) = (elements, exposed);
    }

    fn observe_mesh(
        &mut self,
        _iteration: u64,
        _elapsed: f64,
        elements: &radiosity::mesh::Elements,
        exposed: &[f64],
        display: &[f64],
    ) {
        self.write(elements, exposed, display);
    }
}
