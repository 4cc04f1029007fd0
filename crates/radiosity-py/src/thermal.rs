//! `radiosity.thermal`: the radiative exchange of a scene's thermal model through the core's
//! `pipeline::thermal_problem` and `thermal` (the same stages and defaults as
//! `radiosity thermal`), as numpy arrays.

use crate::errors::invalid;
use crate::progress;
use crate::viewfactors::{scene_of, FactorArgs};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radiosity::thermal::{script_f as total_exchange, GroupResult};

/// The radiative exchange between the grey surfaces of a scene (a `Scene` or a .toml path) with
/// its thermal model (each material's `emissivity`, each object's boundary condition, the
/// `[thermal]` ambient). Returns a dict: `names` (objects, or facets with `facets=True`) and
/// float64 arrays `area`, `emissivity`, `temperature` (K), `heat_flux` (net, leaving, W/m²),
/// `heat` (W), `radiosity` and `irradiation` (W/m²); `ambient_heat` (W the ambient gains),
/// `balance` (the energy balance, relative); with `script_f=True` also `script_f`, Hottel's
/// total exchange factors (n, n). The view-factor keywords are those of `view_factors`.
#[pyfunction]
#[pyo3(signature = (source, *, facets = false, script_f = false, method = None, obstruction = true,
    element_size = None, quadrature = None, rays = None, resolution = None, visibility = None,
    progress = None, allow_outside_files = false))]
pub fn thermal<'py>(
    py: Python<'py>,
    source: &Bound<'py, PyAny>,
    facets: bool,
    script_f: bool,
    method: Option<&str>,
    obstruction: bool,
    element_size: Option<f64>,
    quadrature: Option<f64>,
    rays: Option<u32>,
    resolution: Option<u32>,
    visibility: Option<&str>,
    progress: Option<&Bound<'py, PyAny>>,
    allow_outside_files: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let files = radiosity::io::model::ReferencedFiles::allowing_outside(allow_outside_files);
    let args = FactorArgs {
        method,
        obstruction,
        element_size,
        quadrature,
        rays,
        resolution,
        visibility,
    };
    let options = args.options(py, &[])?;
    let Some(scene) = scene_of(py, source, files)? else {
        return Err(invalid(
            py,
            "thermal takes a Scene or the path of a .toml scene file".into(),
            "the thermal model (emissivities, boundary conditions) lives in the scene",
        ));
    };
    // Step: the problem, the solve, script-F (the core's, off the GIL)
    let (problem, solution, exchange) = progress::run(py, progress, |p| {
        let (problem, _) = radiosity::pipeline::thermal_problem(&scene, &options, p)?;
        let solution = problem.solve()?;
        let exchange = match script_f {
            true => Some(total_exchange(&problem)?),
            false => None,
        };
        Ok((problem, solution, exchange))
    })?;
    let rows = if facets {
        solution.surfaces(&problem)
    } else {
        solution.groups(&problem)
    };
    // Step: the dict
    let d = PyDict::new(py);
    let column = |f: fn(&GroupResult) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    d.set_item("names", rows.iter().map(|r| r.name.clone()).collect::<Vec<_>>())?;
    d.set_item("area", column(|r| r.area))?;
    d.set_item("emissivity", column(|r| r.emissivity))?;
    d.set_item("temperature", column(|r| r.temperature))?;
    d.set_item("heat_flux", column(|r| r.flux))?;
    d.set_item("heat", column(|r| r.heat))?;
    d.set_item("radiosity", column(|r| r.radiosity))?;
    d.set_item("irradiation", column(|r| r.irradiation))?;
    d.set_item("ambient_heat", solution.ambient_heat)?;
    d.set_item("balance", solution.balance)?;
    if let Some(f) = exchange {
        let f = if facets { f } else { f.grouped(&problem) };
        let n = f.len();
        let array = PyArray1::from_vec(py, f.factors).reshape([n, n])?;
        let array: Bound<'py, PyArray2<f64>> = array;
        d.set_item("script_f", array)?;
    }
    Ok(d)
}
