//! The whole pipeline in one call, for front ends: scene → surfaces → elements → form factors →
//! solution → image, with the time of each stage.

use crate::error::Result;
use crate::formfactor::{self, FormFactors};
use crate::mesh::{self, Elements};
use crate::modeling::{self, Surfaces};
use crate::progress::Progress;
use crate::render::{self, Image, RenderInput};
use crate::scene::Scene;
use crate::solve::{self, Observer, Solution};
use std::time::Instant;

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
    pub form_factors: FormFactors,
    pub solution: Solution,
    pub timings: Timings,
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
    let mut timings = Timings::default();
    let t = Instant::now();
    let surfaces = modeling::build(scene)?;
    timings.modeling = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let elements = mesh::discretize(scene, &surfaces)?;
    timings.meshing = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let form_factors = formfactor::compute(
        &elements,
        &surfaces,
        &scene.form_factors,
        scene.solver.memory_budget_mib,
        progress,
    )?;
    timings.form_factors = t.elapsed().as_secs_f64();
    Ok(Prepared {
        surfaces,
        elements,
        form_factors,
        timings,
    })
}

/// Solves a prepared scene, handing intermediate solutions to `observer`.
pub fn solve_prepared(
    scene: &Scene,
    p: Prepared,
    progress: &dyn Progress,
    observer: &mut dyn Observer,
) -> Result<Solved> {
    let mut timings = p.timings;
    let t = Instant::now();
    let solution = solve::solve_observed(&p.elements, &p.form_factors, &scene.solver, progress, observer)?;
    timings.solve = t.elapsed().as_secs_f64();
    Ok(Solved {
        surfaces: p.surfaces,
        elements: p.elements,
        form_factors: p.form_factors,
        solution,
        timings,
    })
}

/// Builds, meshes, computes form factors and solves.
pub fn solve_scene(scene: &Scene, progress: &dyn Progress) -> Result<Solved> {
    let p = prepare(scene, progress)?;
    solve_prepared(scene, p, progress, &mut solve::NoObserver)
}

/// Renders `display` values (per element and band) of a scene with its camera and settings.
pub fn render_values(
    scene: &Scene,
    surfaces: &Surfaces,
    elements: &Elements,
    exposed: &[f64],
    display: &[f64],
    progress: &dyn Progress,
) -> Result<Image> {
    let surface_emission = surfaces
        .surfaces
        .iter()
        .map(|s| scene.materials[s.material].emission.clone())
        .collect();
    let input = RenderInput {
        camera: &scene.camera,
        settings: &scene.render,
        elements,
        surfaces,
        radiosity: display,
        exposed,
        surface_emission,
        seed: scene.form_factors.seed,
    };
    render::render(&input, progress)
}

/// Renders a solved scene with the scene's camera and render settings.
pub fn render_solved(scene: &Scene, solved: &mut Solved, progress: &dyn Progress) -> Result<Image> {
    let t = Instant::now();
    let display = solved.solution.display_radiosity(&solved.elements);
    let image = render_values(
        scene,
        &solved.surfaces,
        &solved.elements,
        &solved.form_factors.exposed,
        &display,
        progress,
    )?;
    solved.timings.render = t.elapsed().as_secs_f64();
    Ok(image)
}
