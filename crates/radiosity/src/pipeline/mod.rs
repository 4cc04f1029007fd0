//! The whole pipeline in one call, for front ends: scene → surfaces → elements → form factors →
//! solution → image, with the time of each stage.
//!
//! [`run`] owns the decisions every front end shares: the solver ([`choose`]: dense or
//! hierarchical) and, after a dense solve, the levels of adaptive subdivision ([`refine`]).
//! Front ends watch it through [`Hooks`] (the choice, the prepared scene, intermediate
//! solutions). One that runs the dense solve in its own steps (the viewer, warm-starting as
//! materials change) takes the stages apart: [`stage`], its own solve, then [`refine`].

use crate::budget::{show_bytes, show_count, Budget};
use crate::error::Result;
use crate::finite;
use crate::formfactor::{self, FormFactors};
use crate::grids;
use crate::mesh::{self, Elements};
use crate::modeling::{self, Surfaces};
use crate::photometry::luminaire::{first_shot, Patch};
use crate::progress::Progress;
use crate::render::{self, Image, RenderInput};
use crate::scene::{RenderMode, Scene, SolverMethod};
use crate::solve::hierarchical::{self, HierarchicalInput, HierarchyStats};
use crate::solve::{self, Observer, Solution};
use std::time::Instant;

mod thermal;
pub use thermal::{thermal_problem, thermal_problem_vs3, write_view3d_output};

/// Seconds spent in each stage.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    pub modeling: f64,
    pub meshing: f64,
    pub form_factors: f64,
    pub solve: f64,
    pub render: f64,
}

/// Everything a solved scene has.
#[derive(Debug, Clone)]
pub struct Solved {
    pub surfaces: Surfaces,
    pub elements: Elements,
    /// The dense form factors; for a hierarchical solve, only the exposed areas and the cost
    /// (`coupling` is empty: light moved along links).
    pub form_factors: FormFactors,
    pub solution: Solution,
    pub timings: Timings,
    /// Nodes, links and memory of a hierarchical solve.
    pub hierarchy: Option<HierarchyStats>,
}

/// The solver a scene gets and why (for `auto`, the reason names the element count).
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub method: SolverMethod,
    pub reason: String,
}

/// Largest element count (at the element size) that `auto` solves over a dense matrix.
pub const AUTO_DENSE_LIMIT: u64 = 10_000;

/// Chooses the solver: the scene's own, or for `auto` Gauss–Seidel over a dense matrix when the
/// uniform mesh has at most [`AUTO_DENSE_LIMIT`] elements and its matrix fits the memory budget,
/// hierarchical radiosity otherwise.
pub fn choose(scene: &Scene, surfaces: &Surfaces) -> Choice {
    let n = mesh::estimate_count(surfaces);
    let bytes = n * n * 4.0;
    let fits = Budget::new(scene.solver.memory_budget_mib).bytes() >= bytes;
    let (count, matrix) = (show_count(n), show_bytes(bytes));
    match scene.solver.method {
        SolverMethod::Auto if n > AUTO_DENSE_LIMIT as f64 || !fits => Choice {
            method: SolverMethod::Hierarchical,
            reason: format!(
                "{count} elements at the element size would need a {matrix} form-factor matrix; \
                 hierarchical radiosity links only the pairs that matter"
            ),
        },
        SolverMethod::Auto => Choice {
            method: SolverMethod::GaussSeidel,
            reason: format!("{count} elements: the dense form-factor matrix ({matrix}) is small"),
        },
        m => Choice {
            method: m,
            reason: "chosen in the scene or on the command line".into(),
        },
    }
}

/// The scene's objects evaluated into surfaces ([`modeling::build`] with the scene's materials
/// and element size).
pub fn surfaces(scene: &Scene) -> Result<Surfaces> {
    modeling::build(&scene.objects, &scene.materials, scene.element_size)
}

/// The surfaces cut into elements with the scene's materials ([`mesh::discretize`]), lit by
/// the scene's luminaires ([`light_elements`]).
pub fn elements(scene: &Scene, surfaces: &Surfaces) -> Result<Elements> {
    mesh::check_count(surfaces, scene.bands, &Budget::new(scene.solver.memory_budget_mib))?;
    let mut el = mesh::discretize(surfaces, &scene.materials, scene.bands)?;
    light_elements(scene, surfaces, &mut el);
    Ok(el)
}

/// The first shot of the scene's photometric luminaires onto `el` (their irradiance per
/// element, [`first_shot`], shadowed by the surfaces), which the
/// solvers add, times ρ, to the emission; nothing when the scene has no luminaire.
pub fn light_elements(scene: &Scene, surfaces: &Surfaces, el: &mut Elements) {
    let luminaires = &scene.photometric.luminaires;
    if luminaires.is_empty() {
        el.first_shot.clear();
        return;
    }
    let (tris, tags) = surfaces.triangles();
    let bvh = crate::geometry::Bvh::build(&tris, &tags);
    let patches: Vec<Patch> = (0..el.len())
        .map(|i| Patch {
            corners: el.corners[i].map(|k| el.vertices[k as usize]),
            normal: el.normal[i],
            centroid: el.centroid[i],
            geometry: el.geometry[i],
        })
        .collect();
    let e = first_shot(luminaires, &patches, &bvh);
    el.first_shot = e.iter().flat_map(|&v| std::iter::repeat_n(v, el.bands)).collect();
}

/// What hierarchical radiosity reads of a scene and its surfaces.
pub fn hierarchical_input<'a>(scene: &'a Scene, surfaces: &'a Surfaces) -> HierarchicalInput<'a> {
    HierarchicalInput {
        surfaces,
        materials: &scene.materials,
        bands: scene.bands,
        settings: &scene.hierarchical,
        solver: &scene.solver,
        seed: scene.form_factors.seed,
        luminaires: &scene.photometric.luminaires,
    }
}

/// A scene up to its form factors: everything the solver needs.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub surfaces: Surfaces,
    pub elements: Elements,
    pub form_factors: FormFactors,
    pub timings: Timings,
}

/// Builds, meshes and computes form factors.
pub fn prepare(scene: &Scene, progress: &dyn Progress) -> Result<Prepared> {
    let t = Instant::now();
    let surfaces = surfaces(scene)?;
    note_warnings(&surfaces, progress);
    let modeling = t.elapsed().as_secs_f64();
    prepare_surfaces(scene, surfaces, modeling, progress)
}

/// Meshes built surfaces and computes their form factors (`modeling`: seconds already spent).
pub fn prepare_surfaces(scene: &Scene, surfaces: Surfaces, modeling: f64, progress: &dyn Progress) -> Result<Prepared> {
    let mut timings = Timings {
        modeling,
        ..Default::default()
    };
    let t = Instant::now();
    let elements = elements(scene, &surfaces)?;
    timings.meshing = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let form_factors = formfactor::compute(
        &elements,
        &surfaces,
        &scene.form_factors,
        scene.solver.memory_budget_mib,
        progress,
    )
    .map_err(|e| finite::name_element(e, &elements, &surfaces))?;
    timings.form_factors = t.elapsed().as_secs_f64();
    Ok(Prepared {
        surfaces,
        elements,
        form_factors,
        timings,
    })
}

/// Solves a prepared scene, handing intermediate solutions to `observer`; with
/// `scene.adaptive.levels` above 0, then refines the mesh where the radiosity changes fast and
/// solves again from the previous solution, level by level (the observer sees the first solve
/// only: its elements are the prepared ones).
pub fn solve_prepared(
    scene: &Scene,
    p: Prepared,
    progress: &dyn Progress,
    observer: &mut dyn Observer,
) -> Result<Solved> {
    let mut timings = p.timings;
    let t = Instant::now();
    let mut solution = solve::solve_observed(&p.elements, &p.form_factors, &scene.solver, progress, observer)
        .map_err(|e| finite::name_element(e, &p.elements, &p.surfaces))?;
    timings.solve = t.elapsed().as_secs_f64();
    let (mut elements, mut form_factors) = (p.elements, p.form_factors);
    for level in 1..=scene.adaptive.levels {
        if solution.cancelled {
            break;
        }
        let refined = refine(
            scene,
            &p.surfaces,
            &elements,
            &form_factors.exposed,
            &solution,
            level,
            progress,
            &mut timings,
        )?;
        let Some(r) = refined else { break };
        let t = Instant::now();
        solution = solve::solve_from(
            &r.elements,
            &r.form_factors,
            &scene.solver,
            Some(&r.start),
            progress,
            &mut solve::NoObserver,
        )
        .map_err(|e| finite::name_element(e, &r.elements, &p.surfaces))?;
        timings.solve += t.elapsed().as_secs_f64();
        progress.message(&format!(
            "adaptive level {level}: cut {} of {} elements, now {}",
            r.cut,
            elements.len(),
            r.elements.len()
        ));
        elements = r.elements;
        form_factors = r.form_factors;
    }
    Ok(Solved {
        surfaces: p.surfaces,
        elements,
        form_factors,
        solution,
        timings,
        hierarchy: None,
    })
}

/// One level of adaptive subdivision: the elements cut in four, meshed, with their form factors,
/// and the radiosity to start their solve from.
#[derive(Debug, Clone)]
pub struct Refined {
    pub elements: Elements,
    pub form_factors: FormFactors,
    /// Each new element's parent's radiosity, per element and band.
    pub start: Vec<f64>,
    /// How many elements were cut.
    pub cut: usize,
}

/// Level `level` of adaptive subdivision after a dense `solution` over `elements`: marks where
/// the solved radiosity changes fast (`scene.adaptive.threshold`), cuts those elements in four
/// and computes the new form factors (their seconds added to `timings`). `None` when nothing is
/// marked, or when the new matrix would pass the memory budget (said through `progress`).
pub fn refine(
    scene: &Scene,
    surfaces: &Surfaces,
    elements: &Elements,
    exposed: &[f64],
    solution: &Solution,
    level: u32,
    progress: &dyn Progress,
    timings: &mut Timings,
) -> Result<Option<Refined>> {
    // Step: mark where the solved radiosity changes fast
    let display = solution.display_radiosity(elements);
    let marked = mesh::adaptive::mark(elements, exposed, &display, scene.adaptive.threshold);
    let cut = marked.iter().filter(|m| **m).count();
    if cut == 0 {
        return Ok(None);
    }
    let n = elements.len() + 3 * cut;
    let mib = (n as f64).powi(2) * 4.0 / 1048576.0;
    if mib > scene.solver.memory_budget_mib as f64 {
        progress.message(&format!(
            "adaptive subdivision stops before level {level}: {n} elements would need a {mib:.0} MiB \
             form-factor matrix (solver.memory_budget_mib = {})",
            scene.solver.memory_budget_mib
        ));
        return Ok(None);
    }
    // Step: cut them in four, mesh, form factors, and the parents' radiosity to start from
    let t = Instant::now();
    let (cells, parent) = mesh::adaptive::refine(elements, &marked);
    let mut refined = mesh::from_cells(surfaces, &scene.materials, scene.bands, &cells)?;
    light_elements(scene, surfaces, &mut refined);
    timings.meshing += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let form_factors = formfactor::compute(
        &refined,
        surfaces,
        &scene.form_factors,
        scene.solver.memory_budget_mib,
        progress,
    )
    .map_err(|e| finite::name_element(e, &refined, surfaces))?;
    timings.form_factors += t.elapsed().as_secs_f64();
    let bands = refined.bands;
    let start: Vec<f64> = parent
        .iter()
        .flat_map(|&i| solution.radiosity[i * bands..(i + 1) * bands].iter().copied())
        .collect();
    Ok(Some(Refined {
        elements: refined,
        form_factors,
        start,
        cut,
    }))
}

/// Solves built surfaces by hierarchical radiosity.
pub fn solve_hierarchical(scene: &Scene, surfaces: Surfaces, modeling: f64, progress: &dyn Progress) -> Result<Solved> {
    solve_hierarchical_observed(scene, surfaces, modeling, progress, &mut crate::solve::NoObserver)
}

/// [`solve_hierarchical`], handing intermediate solutions (over the leaves of the moment) to
/// `observer` ([`crate::solve::Observer::observe_mesh`]).
pub fn solve_hierarchical_observed(
    scene: &Scene,
    surfaces: Surfaces,
    modeling: f64,
    progress: &dyn Progress,
    observer: &mut dyn crate::solve::Observer,
) -> Result<Solved> {
    let h = hierarchical::solve_observed(&hierarchical_input(scene, &surfaces), progress, observer)?;
    finite::check_solution("solve (hierarchical)", &h.solution.radiosity, &h.elements, &surfaces)?;
    let area: Vec<f64> = h.elements.area.iter().zip(&h.exposed).map(|(a, x)| a * x).collect();
    let stats = h.stats;
    Ok(Solved {
        surfaces,
        form_factors: FormFactors {
            n: h.elements.len(),
            coupling: Vec::new(),
            symmetric: true,
            area,
            exposed: h.exposed,
            stats: formfactor::FormFactorStats {
                pairs: stats.pairs,
                rays: stats.rays,
                seconds: stats.refine_seconds,
            },
        },
        elements: h.elements,
        timings: Timings {
            modeling,
            meshing: 0.0,
            form_factors: stats.refine_seconds,
            solve: stats.solve_seconds,
            render: 0.0,
        },
        solution: h.solution,
        hierarchy: Some(stats),
    })
}

/// What a front end hears of [`run`] besides its progress; every method has a default.
pub trait Hooks {
    /// The solver [`choose`] picked, once the surfaces are built and before any meshing. The
    /// default is [`note_choice`].
    fn chosen(&mut self, scene: &Scene, choice: &Choice, _surfaces: &Surfaces, progress: &dyn Progress) -> Result<()> {
        note_choice(scene, choice, progress);
        Ok(())
    }
    /// The elements and form factors of a dense solve, before it starts.
    fn prepared(&mut self, _prepared: &Prepared) -> Result<()> {
        Ok(())
    }
    /// Where intermediate solutions go: those of a dense solve's first pass (over the prepared
    /// elements), or of every hierarchical pass with its leaves
    /// ([`crate::solve::Observer::observe_mesh`]).
    fn observer(&mut self) -> Option<&mut dyn Observer> {
        None
    }
}

/// The default hooks: the choice noted through the progress ([`note_choice`]), nothing else.
pub struct NoHooks;

impl Hooks for NoHooks {}

/// A note through `progress` when `auto` leaves the dense default (a front end that prints the
/// choice itself overrides [`Hooks::chosen`]).
pub fn note_choice(scene: &Scene, choice: &Choice, progress: &dyn Progress) {
    if scene.solver.method == SolverMethod::Auto && choice.method == SolverMethod::Hierarchical {
        progress.message(&format!("solver: {} ({})", choice.method.as_str(), choice.reason));
    }
}

/// A scene made ready to solve ([`stage`]).
#[derive(Debug, Clone)]
pub enum Staged {
    /// Hierarchical radiosity solves as it refines its links: the scene comes solved.
    Solved(Box<Solved>),
    /// A dense solve comes with its elements and form factors.
    Prepared(Box<Prepared>),
}

/// Builds the surfaces, chooses the solver ([`choose`], told to [`Hooks::chosen`]), then either
/// solves hierarchically (intermediate solutions to [`Hooks::observer`]) or meshes and computes
/// the dense form factors ([`Hooks::prepared`]). For a front end that runs the dense solve in its
/// own steps (the viewer, warm-starting as materials change), followed by [`refine`]; the others
/// call [`run`].
pub fn stage(scene: &Scene, progress: &dyn Progress, hooks: &mut dyn Hooks) -> Result<Staged> {
    let t = Instant::now();
    let surfaces = surfaces(scene)?;
    note_warnings(&surfaces, progress);
    let modeling = t.elapsed().as_secs_f64();
    // more elements at the element size than any mesh can index: refused whichever the solver
    mesh::check_count(&surfaces, scene.bands, &Budget::unlimited())?;
    let choice = choose(scene, &surfaces);
    hooks.chosen(scene, &choice, &surfaces, progress)?;
    if choice.method == SolverMethod::Hierarchical {
        warn_long_hierarchical(&surfaces, scene.hierarchical.tolerance, progress);
        let mut none = solve::NoObserver;
        let observer = hooks.observer().unwrap_or(&mut none);
        return solve_hierarchical_observed(scene, surfaces, modeling, progress, observer)
            .map(|s| Staged::Solved(Box::new(s)));
    }
    let p = prepare_surfaces(scene, surfaces, modeling, progress)?;
    hooks.prepared(&p)?;
    Ok(Staged::Prepared(Box::new(p)))
}

/// Tells `progress` what building the surfaces skipped ([`Surfaces::warnings`]), each as a
/// `warning: ` message (the CLI prints it, Python raises a `RadiosityWarning`).
pub fn note_warnings(surfaces: &Surfaces, progress: &dyn Progress) {
    for w in &surfaces.warnings {
        progress.message(&format!("warning: {w}"));
    }
}

/// Leaves at the element size above which a hierarchical solve is said to be long.
pub const LONG_HIERARCHICAL_ELEMENTS: f64 = 2e6;

/// Leaves at the element size that hierarchical radiosity solves per CPU-second at the default
/// tolerance 0.05, as measured by `scripts/bench/hierarchical_rate.sh` on the project's shared
/// 2-core x86-64 machine (one thread, a generated office of 4 rooms: 3,186 at 0.4 m, 21,411
/// leaves; 3,039 at 0.28 m, 39,930 leaves; docs/performance.md). Other machines, scenes and
/// settings differ: the time it gives is an estimate.
pub const HIERARCHICAL_LEAVES_PER_CPU_SECOND: f64 = 3000.0;

/// How the rate grows with `hierarchical.tolerance`: as tolerance^0.75, between the rates
/// measured at 0.05 and 0.2 (6,858 and 10,387 leaves per CPU-second by the same script: fewer
/// links per leaf).
const RATE_TOLERANCE_EXPONENT: f64 = 0.75;

/// The expected seconds of a hierarchical solve down to `leaves` leaves at the element size at
/// `tolerance` on `threads` threads: an estimate from [`HIERARCHICAL_LEAVES_PER_CPU_SECOND`],
/// taking the threads to share the work evenly.
pub fn expected_hierarchical_seconds(leaves: f64, tolerance: f64, threads: usize) -> f64 {
    let rate = HIERARCHICAL_LEAVES_PER_CPU_SECOND * (tolerance / 0.05).powf(RATE_TOLERANCE_EXPONENT);
    leaves / rate / threads.max(1) as f64
}

/// The warning of a hierarchical solve down to more than [`LONG_HIERARCHICAL_ELEMENTS`]
/// leaves at the element size (from `surfaces` surfaces), with its expected time on `threads`
/// threads ([`expected_hierarchical_seconds`]); `None` below it.
pub fn long_hierarchical_warning(leaves: f64, surfaces: usize, tolerance: f64, threads: usize) -> Option<String> {
    if leaves <= LONG_HIERARCHICAL_ELEMENTS {
        return None;
    }
    let seconds = expected_hierarchical_seconds(leaves, tolerance, threads);
    let time = if seconds < 90.0 {
        format!("{seconds:.0} seconds")
    } else if seconds < 90.0 * 60.0 {
        format!("{:.0} minutes", seconds / 60.0)
    } else {
        format!("{:.1} hours", seconds / 3600.0)
    };
    Some(format!(
        "warning: hierarchical radiosity down to about {} elements at the element size ({} surfaces): \
         expected about {time} on {threads} thread{} (an estimate, from about {} elements per CPU-second \
         measured at tolerance 0.05 on a 2-core machine; the machine and the scene change it), and its memory \
         grows with the elements and links; a larger meshing.element_size or hierarchical.tolerance makes it faster",
        show_count(leaves),
        show_count(surfaces as f64),
        if threads == 1 { "" } else { "s" },
        show_count(HIERARCHICAL_LEAVES_PER_CPU_SECOND),
    ))
}

/// Warns through `progress` that a hierarchical solve will take long
/// ([`long_hierarchical_warning`], on the threads of the current pool).
fn warn_long_hierarchical(surfaces: &Surfaces, tolerance: f64, progress: &dyn Progress) {
    let n = mesh::estimate_count(surfaces);
    let threads = rayon::current_num_threads();
    if let Some(w) = long_hierarchical_warning(n, surfaces.surfaces.len(), tolerance, threads) {
        progress.message(&w);
    }
}

/// The whole solve, for every front end: builds the surfaces, chooses dense or hierarchical
/// radiosity ([`choose`]), and for a dense solve meshes, computes the form factors, solves and
/// runs the levels of adaptive subdivision the scene asks for ([`stage`], then
/// [`solve_prepared`]).
pub fn run(scene: &Scene, progress: &dyn Progress, hooks: &mut dyn Hooks) -> Result<Solved> {
    match stage(scene, progress, hooks)? {
        Staged::Solved(s) => Ok(*s),
        Staged::Prepared(p) => {
            let mut none = solve::NoObserver;
            let observer = hooks.observer().unwrap_or(&mut none);
            solve_prepared(scene, *p, progress, observer)
        }
    }
}

/// [`run`] with the default hooks (the choice noted through `progress`).
pub fn solve_scene(scene: &Scene, progress: &dyn Progress) -> Result<Solved> {
    run(scene, progress, &mut NoHooks)
}

/// The emission per surface and band: what the direct light of the image and the grids takes
/// from the emitting polygons.
pub fn surface_emission(scene: &Scene, surfaces: &Surfaces) -> Vec<Vec<f64>> {
    surfaces
        .surfaces
        .iter()
        .map(|s| scene.materials[s.material].emission.clone())
        .collect()
}

/// The mode the image of `scene` (with these surfaces) is made in ([`render::mode_used`]).
pub fn render_mode(scene: &Scene, surfaces: &Surfaces) -> RenderMode {
    let objects = if scene.render.direct_any_objects {
        0
    } else {
        render::emitting_objects(surfaces, &surface_emission(scene, surfaces))
    };
    render::mode_used(scene.render.mode, emitting_polygons(scene, surfaces), objects)
}

/// How many of the surfaces emit in some band.
fn emitting_polygons(scene: &Scene, surfaces: &Surfaces) -> usize {
    surfaces
        .surfaces
        .iter()
        .filter(|s| scene.materials[s.material].emission.iter().any(|&v| v > 0.0))
        .count()
}

/// Lays out the scene's grids over its surfaces without solving: a grid that does not fit the
/// scene (outside it, too many points) is refused before a front end spends a solve on it.
pub fn check_grids(scene: &Scene) -> Result<()> {
    if scene.photometric.grids.is_empty() {
        return Ok(());
    }
    let surfaces = surfaces(scene)?;
    let lights: Vec<glam::DVec3> = scene.photometric.luminaires.iter().map(|l| l.position).collect();
    for g in &scene.photometric.grids {
        grids::layout(g, &surfaces, &lights, scene.photometric.metres_per_unit())?;
    }
    Ok(())
}

/// The scene's calculation grids (`[[grids]]`) over a solved scene: each point's horizontal and
/// vertical illuminance, direct and indirect ([`grids::evaluate`]); a grid that does not fit the
/// scene is refused at its place in the scene file.
pub fn illuminance(scene: &Scene, solved: &Solved, progress: &dyn Progress) -> Result<Vec<grids::GridValues>> {
    let display = solved.solution.display_radiosity(&solved.elements);
    let emission = surface_emission(scene, &solved.surfaces);
    let input = grids::GridInput {
        surfaces: &solved.surfaces,
        elements: &solved.elements,
        display: &display,
        surface_emission: &emission,
        luminaires: &scene.photometric.luminaires,
        metres_per_unit: scene.photometric.metres_per_unit(),
    };
    grids::evaluate(&input, &scene.photometric.grids, progress)
}

/// Renders `display` values (per element and band) of a scene with its camera and settings.
pub fn render_values(
    scene: &Scene,
    surfaces: &Surfaces,
    elements: &Elements,
    exposed: &[f64],
    display: &[f64],
    indirect: Option<&[f64]>,
    progress: &dyn Progress,
) -> Result<Image> {
    let surface_emission = surface_emission(scene, surfaces);
    let input = RenderInput {
        camera: &scene.camera,
        settings: &scene.render,
        elements,
        surfaces,
        radiosity: display,
        exposed,
        surface_emission,
        luminaires: &scene.photometric.luminaires,
        indirect,
        seed: scene.form_factors.seed,
    };
    let image = render::render(&input, progress)?;
    finite::check_image("render", &image)?;
    Ok(image)
}

/// Renders a solved scene with the scene's camera and render settings.
pub fn render_solved(scene: &Scene, solved: &mut Solved, progress: &dyn Progress) -> Result<Image> {
    let t = Instant::now();
    let display = solved.solution.display_radiosity(&solved.elements);
    let indirect = if scene.render.mode == RenderMode::Direct {
        solved
            .solution
            .indirect_irradiance(&solved.elements, &solved.form_factors)
    } else {
        None
    };
    let image = render_values(
        scene,
        &solved.surfaces,
        &solved.elements,
        &solved.form_factors.exposed,
        &display,
        indirect.as_deref(),
        progress,
    )?;
    solved.timings.render = t.elapsed().as_secs_f64();
    Ok(image)
}

/// What a photometric image shows at each pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelQuantity {
    /// The luminance of the surface seen, cd/m² (Y of the image's radiance).
    Luminance,
    /// The illuminance on the surface seen, lx (direct light per pixel plus the solution's
    /// indirect irradiance, as the `direct` image mode computes them before the reflectance).
    Illuminance,
}

/// The photometric value Y of every pixel (row by row from the top), in cd/m² or lx when the
/// scene states its unit and its light in lighting units, with the image's width and height.
/// Illuminance is rendered in the `direct` mode with every reflectance taken as 1 and no
/// emission, over the reflected radiosity, so each pixel is the irradiance there.
pub fn pixel_values(
    scene: &Scene,
    solved: &Solved,
    quantity: PixelQuantity,
    progress: &dyn Progress,
) -> Result<(u32, u32, Vec<f64>)> {
    let display = solved.solution.display_radiosity(&solved.elements);
    let indirect = solved
        .solution
        .indirect_irradiance(&solved.elements, &solved.form_factors);
    let mut s = std::borrow::Cow::Borrowed(scene);
    let (elements, values, scale) = match quantity {
        PixelQuantity::Luminance => (std::borrow::Cow::Borrowed(&solved.elements), display, 1.0),
        PixelQuantity::Illuminance => {
            let max = render::direct::MAX_LUMINAIRES;
            let emitting = emitting_polygons(scene, &solved.surfaces);
            if render::mode_used(RenderMode::Direct, emitting, 0) != RenderMode::Direct {
                return Err(crate::error::Error::Invalid {
                    message: format!(
                        "an illuminance image takes at most {max} emitting polygons (the direct mode's), and this scene has {emitting}"
                    ),
                    hint: "report the illuminance at [[grids]] instead (`radiosity illuminance`), or use fewer emitting polygons".into(),
                });
            }
            let mut el = solved.elements.clone();
            let reflected: Vec<f64> = display.iter().zip(&el.emission).map(|(b, e)| b - e).collect();
            el.reflectance.fill(1.0);
            el.emission.fill(0.0);
            s.to_mut().render.mode = RenderMode::Direct;
            s.to_mut().render.direct_any_objects = true;
            (std::borrow::Cow::Owned(el), reflected, std::f64::consts::PI)
        }
    };
    let direct = s.render.mode == RenderMode::Direct;
    let image = render_values(
        &s,
        &solved.surfaces,
        &elements,
        &solved.form_factors.exposed,
        &values,
        if direct { indirect.as_deref() } else { None },
        progress,
    )?;
    let values = image
        .rgb
        .chunks_exact(3)
        .map(|p| scale * crate::photometry::luminance_y(&[p[0] as f64, p[1] as f64, p[2] as f64]))
        .collect();
    Ok((image.width, image.height, values))
}
