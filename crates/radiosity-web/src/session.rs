//! The solving side of the viewer: one worker thread owns the scene, its geometry and the
//! current solution, takes edits from a channel and publishes JSON for the HTTP side (the scene,
//! the mesh, the latest frame) and messages for the WebSocket clients.
//!
//! Edits that arrive while the worker is busy interrupt the solve (or the form factors) and are
//! taken together: a burst of slider moves costs one re-solve, not one per move.

use crate::profile::{self, ProfileSpec};
use radiosity::bake::{self, ElementMesh};
use radiosity::formfactor::FormFactors;
use radiosity::mesh::Elements;
use radiosity::modeling::Surfaces;
use radiosity::pipeline::{self, Choice, Staged};
use radiosity::progress::Progress;
use radiosity::scene::{Scene, SolverMethod};
use radiosity::solve::{self, Observer, Solution};
use radiosity::Error;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};
use tokio::sync::broadcast;

/// Seconds between frames sent while a solve runs.
const FRAME_INTERVAL: f64 = 0.1;

/// An edit for the worker.
#[derive(Debug, Clone)]
pub enum Command {
    /// New reflectance and/or emission of a material, per band (already checked).
    Material {
        name: String,
        reflectance: Option<Vec<f64>>,
        emission: Option<Vec<f64>>,
    },
    /// Put (or with `None` take away) the profile surface; shown from `generation` on.
    Profile {
        generation: u64,
        spec: Option<ProfileSpec>,
    },
    /// Read the scene file again (it changed on disk).
    Reload {
        generation: u64,
    },
    Shutdown,
}

/// What the HTTP handlers check edits against.
#[derive(Debug, Clone, Default)]
pub struct Meta {
    pub materials: Vec<String>,
    pub bands: usize,
}

/// The state shared by the worker and the HTTP side.
pub struct Shared {
    /// `SceneInfo` JSON (docs/viewer.md).
    pub info: RwLock<Arc<str>>,
    /// `MeshInfo` JSON of the current generation.
    pub mesh: RwLock<Arc<str>>,
    /// The latest `frame` message.
    pub frame: RwLock<Arc<str>>,
    pub meta: RwLock<Meta>,
    /// What the GLB download bakes.
    pub snapshot: Mutex<Option<Arc<Snapshot>>>,
    /// Messages for every WebSocket client.
    pub live: broadcast::Sender<Arc<str>>,
    commands: Mutex<mpsc::Sender<Command>>,
    interrupt: AtomicBool,
    next_generation: AtomicU64,
}

impl Shared {
    /// Queues an edit and interrupts the work in progress.
    pub fn send(&self, c: Command) {
        self.interrupt.store(true, Ordering::SeqCst);
        // the worker only goes away at shutdown
        let _ = self.commands.lock().expect("command lock").send(c);
    }

    /// A generation number for an edit that changes the geometry.
    pub fn reserve_generation(&self) -> u64 {
        self.next_generation.fetch_add(1, Ordering::SeqCst)
    }

    fn publish(&self, message: String) {
        // no receivers is fine: nobody has the page open
        let _ = self.live.send(Arc::from(message));
    }
}

/// The light of the current solution, for baking.
pub struct Snapshot {
    pub scene: Arc<Scene>,
    pub surfaces: Arc<Surfaces>,
    pub elements: Arc<Elements>,
    pub exposed: Arc<Vec<f64>>,
    pub display: Vec<f64>,
}

/// Geometry of one generation.
struct Geometry {
    scene: Arc<Scene>,
    surfaces: Arc<Surfaces>,
    elements: Arc<Elements>,
    /// Dense form factors; `None` when the scene is solved hierarchically.
    form_factors: Option<Arc<FormFactors>>,
    exposed: Arc<Vec<f64>>,
    layout: ElementMesh,
    /// Levels of adaptive subdivision done on these elements (dense only).
    level: u32,
}

/// Settings of the session.
#[derive(Debug, Clone)]
pub struct SessionOptions {
    pub path: PathBuf,
    /// Convergence tolerance of the shooting (unshot over emitted power).
    pub tolerance: f64,
    /// Where the files that models name may be.
    pub files: radiosity::io::model::ReferencedFiles,
}

/// A material's new reflectance and emission, each if given.
type Edit = (Option<Vec<f64>>, Option<Vec<f64>>);

struct Worker {
    shared: Arc<Shared>,
    options: SessionOptions,
    base: Scene,
    /// Per material: new reflectance and emission.
    edits: BTreeMap<String, Edit>,
    profile: Option<ProfileSpec>,
    generation: u64,
    target_generation: u64,
    geometry: Option<Geometry>,
    /// The solution to warm-start from (same elements as `geometry`).
    radiosity: Option<Vec<f64>>,
    error: Option<(String, String)>,
    rebuild: bool,
    resolve: bool,
    rematerial: bool,
    /// A reload asked for, with its generation.
    reload: Option<u64>,
    /// Where the profile surface stands in `base`, once asked for.
    placement: Option<profile::Placement>,
}

/// Starts the worker on a scene that has already been loaded and checked.
pub fn start(scene: Scene, options: SessionOptions) -> (Arc<Shared>, std::thread::JoinHandle<()>) {
    let (tx, rx) = mpsc::channel();
    let (live, _) = broadcast::channel(64);
    let shared = Arc::new(Shared {
        info: RwLock::new(Arc::from("{}")),
        mesh: RwLock::new(Arc::from("{}")),
        frame: RwLock::new(Arc::from("{}")),
        meta: RwLock::new(Meta::default()),
        snapshot: Mutex::new(None),
        live,
        commands: Mutex::new(tx),
        interrupt: AtomicBool::new(false),
        next_generation: AtomicU64::new(2),
    });
    let worker = Worker {
        shared: shared.clone(),
        options,
        base: scene,
        edits: BTreeMap::new(),
        profile: None,
        generation: 0,
        target_generation: 1,
        geometry: None,
        radiosity: None,
        error: None,
        rebuild: true,
        resolve: true,
        rematerial: false,
        reload: None,
        placement: None,
    };
    worker.publish_info();
    let handle = std::thread::Builder::new()
        .name("radiosity-solver".into())
        .spawn(move || worker.run(rx))
        .expect("a thread can be started");
    (shared, handle)
}

/// Hands progress to the page as `status` messages and stops when an edit arrives.
struct Status<'a> {
    shared: &'a Shared,
    stage: Mutex<(String, u64, u64, Instant)>,
}

impl<'a> Status<'a> {
    fn new(shared: &'a Shared) -> Self {
        Status {
            shared,
            stage: Mutex::new((String::new(), 0, 0, Instant::now())),
        }
    }
    fn say(&self, text: &str) {
        self.shared
            .publish(serde_json::json!({"type": "status", "text": text}).to_string());
    }
}

impl Progress for Status<'_> {
    fn start(&self, stage: &str, total: u64) {
        *self.stage.lock().expect("status lock") = (stage.to_string(), total, 0, Instant::now());
        // solves report through frames
        if !stage.starts_with("solve") {
            self.say(&format!("{stage}…"));
        }
    }
    fn advance(&self, n: u64) {
        let mut s = self.stage.lock().expect("status lock");
        s.2 += n;
        if s.3.elapsed().as_secs_f64() > 0.25 && s.1 > 0 && !s.0.starts_with("solve") {
            s.3 = Instant::now();
            let text = format!("{} {:.0}%", s.0, 100.0 * s.2 as f64 / s.1 as f64);
            drop(s);
            self.say(&text);
        }
    }
    fn finish(&self) {
        let s = self.stage.lock().expect("status lock");
        if !s.0.is_empty() && !s.0.starts_with("solve") {
            let text = format!("{} done", s.0);
            drop(s);
            self.say(&text);
        }
    }
    fn message(&self, text: &str) {
        self.say(text);
    }
    fn cancelled(&self) -> bool {
        self.shared.interrupt.load(Ordering::SeqCst)
    }
}

/// Says the solver the core chose, when it is hierarchical radiosity.
struct SayChoice<'s, 'a>(&'s Status<'a>);

impl pipeline::Hooks for SayChoice<'_, '_> {
    fn chosen(
        &mut self,
        _scene: &Scene,
        choice: &Choice,
        _surfaces: &Surfaces,
        _progress: &dyn Progress,
    ) -> Result<(), Error> {
        if choice.method == SolverMethod::Hierarchical {
            self.0.say(&format!("hierarchical radiosity: {}", choice.reason));
        }
        Ok(())
    }
}

#[derive(Serialize)]
struct Frame<'a> {
    #[serde(rename = "type")]
    kind: &'static str,
    generation: u64,
    iteration: u64,
    elapsed: f64,
    unshot: f64,
    converged: bool,
    max_radiosity: f32,
    radiance: &'a [f32],
}

/// Radiance per layout vertex, three per vertex, and the largest luminance B.
fn vertex_colours(g: &Geometry, display: &[f64]) -> (Vec<f32>, f32) {
    let el = &g.elements;
    let bands = el.bands;
    let radiance = bake::vertex_radiance(el, &g.exposed, display);
    let mut out = Vec::with_capacity(g.layout.source.len() * 3);
    let mut max_b: f32 = 0.0;
    for &v in &g.layout.source {
        let at = |b: usize| radiance[v as usize * bands + b.min(bands - 1)] as f32;
        let (r, gr, b) = (at(0), at(1), at(2));
        out.extend_from_slice(&[r, gr, b]);
        let y = std::f32::consts::PI * (0.2126 * r + 0.7152 * gr + 0.0722 * b);
        max_b = max_b.max(y);
    }
    (out, max_b)
}

struct FrameSender<'a> {
    worker: &'a Worker,
    last: Option<Instant>,
    measure: f64,
}

impl Observer for FrameSender<'_> {
    fn measure(&mut self, _iteration: u64, value: f64) {
        self.measure = value;
    }
    fn wants(&mut self, _iteration: u64, _elapsed: f64) -> bool {
        self.last.is_none_or(|t| t.elapsed().as_secs_f64() >= FRAME_INTERVAL)
    }
    fn observe(&mut self, iteration: u64, elapsed: f64, display: &[f64]) {
        self.last = Some(Instant::now());
        self.worker.send_frame(iteration, elapsed, self.measure, false, display);
    }
}

impl Worker {
    fn run(mut self, rx: mpsc::Receiver<Command>) {
        loop {
            if !(self.rebuild || self.resolve || self.rematerial) {
                match rx.recv() {
                    Ok(c) => {
                        if !self.take(c) {
                            return;
                        }
                    }
                    Err(_) => return,
                }
            }
            // take every edit that is already queued (after a file change, a moment for the
            // editor to finish writing)
            let mut reload = self.reload.is_some();
            loop {
                match rx.try_recv() {
                    Ok(c) => {
                        reload |= matches!(c, Command::Reload { .. });
                        if !self.take(c) {
                            return;
                        }
                    }
                    Err(mpsc::TryRecvError::Empty) => break,
                    Err(mpsc::TryRecvError::Disconnected) => return,
                }
            }
            if reload {
                // an editor's save is several events (truncate, write, rename): wait until the
                // file has been quiet for 150 ms
                loop {
                    std::thread::sleep(Duration::from_millis(150));
                    let mut more = false;
                    while let Ok(c) = rx.try_recv() {
                        more = true;
                        if !self.take(c) {
                            return;
                        }
                    }
                    if !more {
                        break;
                    }
                }
            }
            if let Some(generation) = self.reload.take() {
                self.read_scene(generation);
            }
            self.shared.interrupt.store(false, Ordering::SeqCst);
            self.work();
        }
    }

    /// Applies one edit to the worker's state; false at shutdown.
    fn take(&mut self, c: Command) -> bool {
        match c {
            Command::Shutdown => return false,
            Command::Material {
                name,
                reflectance,
                emission,
            } => {
                let e = self.edits.entry(name).or_default();
                if reflectance.is_some() {
                    e.0 = reflectance;
                }
                if emission.is_some() {
                    e.1 = emission;
                }
                self.rematerial = true;
                self.resolve = true;
            }
            Command::Profile { generation, spec } => {
                self.profile = spec;
                self.target_generation = self.target_generation.max(generation);
                self.rebuild = true;
            }
            // read once the editor is done writing (see `run`)
            Command::Reload { generation } => self.reload = Some(self.reload.unwrap_or(0).max(generation)),
        }
        true
    }

    /// Reads the scene file again; a file that does not load leaves the last good scene.
    fn read_scene(&mut self, generation: u64) {
        match radiosity::scene::load_scene_or_model_with(&self.options.path, self.options.files) {
            Ok((scene, _notes)) => {
                self.base = scene;
                self.placement = None;
                self.edits.clear();
                self.error = None;
                self.target_generation = self.target_generation.max(generation);
                self.rebuild = true;
                self.shared
                    .publish(serde_json::json!({"type": "status", "text": "scene file reloaded"}).to_string());
            }
            Err(e) => self.fail(&e),
        }
    }

    /// The scene with the material edits and the profile surface.
    fn edited(&mut self) -> Result<Scene, Error> {
        let mut scene = self.base.clone();
        // the profile first: its material can be edited too
        if let Some(spec) = &self.profile {
            // where it stands depends on the file's scene only: found once per load
            let placement = match self.placement {
                Some(p) => p,
                None => *self.placement.insert(profile::place(&self.base)?),
            };
            profile::add_to_scene(&mut scene, spec, &placement)?;
        }
        for (name, (rho, e)) in &self.edits {
            if let Some(m) = scene.materials.iter_mut().find(|m| &m.name == name) {
                if let Some(r) = rho {
                    m.reflectance = r.clone();
                }
                if let Some(e) = e {
                    m.emission = e.clone();
                }
            }
        }
        Ok(scene)
    }

    fn fail(&mut self, e: &Error) {
        let (message, hint) = split_error(e);
        self.shared
            .publish(serde_json::json!({"type": "error", "message": message, "hint": hint}).to_string());
        self.error = Some((message, hint));
        self.publish_info();
    }

    fn work(&mut self) {
        let shared = self.shared.clone();
        let status = Status::new(&shared);
        if self.rebuild || self.geometry.is_none() {
            match self.build(&status) {
                Ok(()) => {
                    self.rebuild = false;
                    self.rematerial = false;
                    self.resolve = true;
                }
                Err(Error::Cancelled) => return,
                Err(e) => {
                    self.rebuild = false;
                    self.resolve = false;
                    self.rematerial = false;
                    self.fail(&e);
                    return;
                }
            }
        } else if self.rematerial {
            if let Err(e) = self.rematerialize() {
                self.rematerial = false;
                self.resolve = false;
                self.fail(&e);
                return;
            }
            self.rematerial = false;
            if self.rebuild && self.geometry.as_ref().is_some_and(|g| g.level > 0) {
                // refined elements are built again with the new materials before a solve
                return;
            }
        }
        if self.resolve {
            match self.solve(&status) {
                Ok((done, solution)) => {
                    self.resolve = !done;
                    let refined = solution.map_or(Ok(()), |s| self.refine(&status, &s));
                    match refined {
                        Ok(()) | Err(Error::Cancelled) => {}
                        Err(e) => self.fail(&e),
                    }
                }
                Err(e) => {
                    self.resolve = false;
                    self.fail(&e);
                }
            }
        }
    }

    /// Models, meshes and computes the form factors of the edited scene (or solves it, for
    /// hierarchical radiosity), with the core's choice of solver: a new generation.
    fn build(&mut self, status: &Status) -> Result<(), Error> {
        let scene = self.edited()?;
        let geometry = match pipeline::stage(&scene, status, &mut SayChoice(status))? {
            Staged::Solved(solved) => {
                let solved = *solved;
                let layout = bake::element_mesh(&solved.surfaces, &solved.elements);
                self.radiosity = Some(solved.solution.display_radiosity(&solved.elements));
                Geometry {
                    scene: Arc::new(scene),
                    surfaces: Arc::new(solved.surfaces),
                    elements: Arc::new(solved.elements),
                    form_factors: None,
                    exposed: Arc::new(solved.form_factors.exposed),
                    layout,
                    level: 0,
                }
            }
            Staged::Prepared(p) => {
                let p = *p;
                let layout = bake::element_mesh(&p.surfaces, &p.elements);
                self.radiosity = None;
                Geometry {
                    scene: Arc::new(scene),
                    surfaces: Arc::new(p.surfaces),
                    elements: Arc::new(p.elements),
                    exposed: Arc::new(p.form_factors.exposed.clone()),
                    form_factors: Some(Arc::new(p.form_factors)),
                    layout,
                    level: 0,
                }
            }
        };
        self.install(geometry);
        Ok(())
    }

    /// Makes `geometry` the current generation and tells the page.
    fn install(&mut self, geometry: Geometry) {
        self.generation = self.target_generation.max(self.generation + 1);
        self.target_generation = self.generation;
        self.shared
            .next_generation
            .fetch_max(self.generation + 1, Ordering::SeqCst);
        self.error = None;
        let mesh = mesh_json(self.generation, &geometry.layout);
        *self.shared.mesh.write().expect("mesh lock") = Arc::from(mesh);
        self.geometry = Some(geometry);
        self.publish_info();
        self.shared
            .publish(serde_json::json!({"type": "generation", "generation": self.generation}).to_string());
    }

    /// After a dense solve ran to the end: the scene's next level of adaptive subdivision, if it
    /// asks for one and the core finds elements to cut ([`pipeline::refine`]), as a new
    /// generation solved from the parents' radiosity.
    fn refine(&mut self, status: &Status, solution: &Solution) -> Result<(), Error> {
        let Some(g) = &self.geometry else { return Ok(()) };
        if g.form_factors.is_none() || g.level >= g.scene.adaptive.levels {
            return Ok(());
        }
        let level = g.level + 1;
        let mut timings = pipeline::Timings::default();
        let refined = pipeline::refine(
            &g.scene,
            &g.surfaces,
            &g.elements,
            &g.exposed,
            solution,
            level,
            status,
            &mut timings,
        )?;
        let Some(r) = refined else { return Ok(()) };
        status.say(&format!(
            "adaptive level {level}: cut {} of {} elements, now {}",
            r.cut,
            g.elements.len(),
            r.elements.len()
        ));
        let geometry = Geometry {
            scene: g.scene.clone(),
            surfaces: g.surfaces.clone(),
            layout: bake::element_mesh(&g.surfaces, &r.elements),
            elements: Arc::new(r.elements),
            exposed: Arc::new(r.form_factors.exposed.clone()),
            form_factors: Some(Arc::new(r.form_factors)),
            level,
        };
        self.radiosity = Some(r.start);
        self.install(geometry);
        self.resolve = true;
        Ok(())
    }

    /// New materials on the same geometry: the elements are meshed again (the same cells, so the
    /// form factors still hold) to take the new reflectance and emission.
    fn rematerialize(&mut self) -> Result<(), Error> {
        let scene = self.edited()?;
        let g = self.geometry.as_mut().expect("geometry before materials");
        if g.form_factors.is_none() || g.level > 0 {
            // hierarchical or adaptively refined: elements of its own; build and solve again
            self.rebuild = true;
            return Ok(());
        }
        let elements = pipeline::elements(&scene, &g.surfaces)?;
        if elements.len() != g.elements.len() {
            return Err(Error::Invalid {
                message: "the mesh changed with the materials".into(),
                hint: "save the scene file to reload it".into(),
            });
        }
        g.elements = Arc::new(elements);
        g.scene = Arc::new(scene);
        self.publish_info();
        Ok(())
    }

    /// Shoots (warm-started from the last solution); the solution when it ran to the end (for a
    /// hierarchical one, solved while building: `None`, and done).
    fn solve(&mut self, status: &Status) -> Result<(bool, Option<Solution>), Error> {
        let g = self.geometry.as_ref().expect("geometry before solving");
        let Some(ff) = g.form_factors.clone() else {
            // hierarchical: solved while building
            let display = self.radiosity.clone().unwrap_or_default();
            self.send_frame(1, 0.0, 0.0, true, &display);
            return Ok((true, None));
        };
        let mut settings = g.scene.solver.clone();
        settings.method = SolverMethod::Shooting;
        settings.tolerance = self.options.tolerance;
        settings.max_iterations = None;
        let elements = g.elements.clone();
        let initial = self.radiosity.take();
        let mut frames = FrameSender {
            worker: self,
            last: None,
            measure: 1.0,
        };
        let solution = solve::solve_from(&elements, &ff, &settings, initial.as_deref(), status, &mut frames)?;
        let last = solution.history.last().map_or(0.0, |h| h.unshot);
        let display = solution.display_radiosity(&elements);
        let done = !solution.cancelled;
        self.send_frame(
            solution.iterations,
            solution.seconds,
            last,
            solution.converged && done,
            &display,
        );
        self.radiosity = Some(solution.radiosity.clone());
        Ok((done, done.then_some(solution)))
    }

    fn send_frame(&self, iteration: u64, elapsed: f64, unshot: f64, converged: bool, display: &[f64]) {
        let Some(g) = &self.geometry else { return };
        let (radiance, max_radiosity) = vertex_colours(g, display);
        let frame = Frame {
            kind: "frame",
            generation: self.generation,
            iteration,
            elapsed,
            unshot: if unshot.is_finite() { unshot } else { 1.0 },
            converged,
            max_radiosity,
            radiance: &radiance,
        };
        let text: Arc<str> = Arc::from(serde_json::to_string(&frame).expect("a frame serializes"));
        *self.shared.frame.write().expect("frame lock") = text.clone();
        *self.shared.snapshot.lock().expect("snapshot lock") = Some(Arc::new(Snapshot {
            scene: g.scene.clone(),
            surfaces: g.surfaces.clone(),
            elements: g.elements.clone(),
            exposed: g.exposed.clone(),
            display: display.to_vec(),
        }));
        let _ = self.shared.live.send(text);
    }

    fn publish_info(&self) {
        let scene = self.geometry.as_ref().map_or(&self.base, |g| &*g.scene);
        let c = &scene.camera;
        let (lo, hi) = self
            .geometry
            .as_ref()
            .map(|g| bounds(&g.surfaces))
            .unwrap_or((glam::DVec3::ZERO, glam::DVec3::ZERO));
        let info = serde_json::json!({
            "name": self.options.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
            "generation": self.generation,
            "bands": scene.bands,
            "camera": {
                "eye": c.eye.to_array(), "look_at": c.look_at.to_array(), "up": c.up.to_array(),
                "fov_y_deg": c.fov_y_deg, "width": c.width, "height": c.height,
            },
            "render": { "exposure": scene.render.exposure, "tone_mapping": scene.render.tone_mapping },
            "materials": scene.materials.iter().map(|m| serde_json::json!({
                "name": m.name, "reflectance": m.reflectance, "emission": m.emission,
            })).collect::<Vec<_>>(),
            "bounds": { "min": lo.to_array(), "max": hi.to_array() },
            "elements": self.geometry.as_ref().map_or(0, |g| g.elements.len()),
            "profile": self.profile.as_ref().map(|p| serde_json::json!({"kind": p.kind.as_str(), "points": p.points})),
            "error": self.error.as_ref().map(|(m, h)| serde_json::json!({"message": m, "hint": h})),
        });
        *self.shared.info.write().expect("info lock") = Arc::from(info.to_string());
        *self.shared.meta.write().expect("meta lock") = Meta {
            materials: scene.materials.iter().map(|m| m.name.clone()).collect(),
            bands: scene.bands,
        };
    }
}

/// The bounding box of the surfaces.
pub fn bounds(s: &Surfaces) -> (glam::DVec3, glam::DVec3) {
    let mut lo = glam::DVec3::splat(f64::INFINITY);
    let mut hi = glam::DVec3::splat(f64::NEG_INFINITY);
    for p in s.surfaces.iter().flat_map(|s| &s.polygon) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    if lo.x > hi.x {
        return (glam::DVec3::ZERO, glam::DVec3::ZERO);
    }
    (lo, hi)
}

fn mesh_json(generation: u64, layout: &ElementMesh) -> String {
    #[derive(Serialize)]
    struct MeshInfo {
        generation: u64,
        positions: Vec<f32>,
        indices: Vec<u32>,
        wire: Vec<u32>,
    }
    serde_json::to_string(&MeshInfo {
        generation,
        positions: layout
            .mesh
            .positions
            .iter()
            .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect(),
        indices: layout.mesh.triangles.iter().flatten().copied().collect(),
        wire: layout.edges.iter().flatten().copied().collect(),
    })
    .expect("a mesh serializes")
}

/// An error's message and hint, apart.
pub fn split_error(e: &Error) -> (String, String) {
    let text = e.to_string();
    match text.split_once("\n  hint: ") {
        Some((m, h)) => (m.to_string(), h.to_string()),
        None => (text, String::new()),
    }
}
