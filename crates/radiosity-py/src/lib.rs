//! Python bindings of the radiosity engine: the native module `radiosity._radiosity`, re-exported
//! by the `radiosity` package (python/radiosity). Everything here converts between Python and
//! the core library; no algorithm lives in this crate.
//!
//! - scenes are TOML documents: a scene built in Python is a `toml::Table` with the keys of the
//!   scene format, validated by the core parser after every change (the same messages as the CLI);
//! - long calls run the core on a worker thread with the GIL released, while the calling thread
//!   forwards progress to a Python callback and watches for Ctrl-C ([`progress`]);
//! - arrays are numpy views of the core's buffers where the layout allows (read-only), or owned
//!   buffers moved into numpy otherwise.

mod arrays;
mod errors;
mod progress;
mod scene;
mod shards;
mod solution;
mod thermal;
mod value;
mod viewfactors;

use pyo3::prelude::*;
use std::path::PathBuf;

/// Reads and validates a scene file (TOML); relative mesh paths are taken from its folder.
/// The files that its mesh files name (an OBJ's MTL, a glTF's buffers and images) must be in
/// the mesh file's folder or below, unless `allow_outside_files=True` (trusted models only).
#[pyfunction]
#[pyo3(signature = (path, *, allow_outside_files = false))]
fn load(py: Python<'_>, path: PathBuf, allow_outside_files: bool) -> PyResult<scene::Scene> {
    let files = radiosity::io::model::ReferencedFiles::allowing_outside(allow_outside_files);
    scene::Scene::load_path(py, &path, files)
}

/// The JSON Schema of the scene format, as text.
#[pyfunction]
fn schema() -> String {
    radiosity::scene::json_schema()
}

/// Howell C-11: the view factor between directly opposed parallel rectangles a × b at distance c.
#[pyfunction]
fn parallel_rectangles(a: f64, b: f64, c: f64) -> f64 {
    radiosity::formfactor::closed_form::parallel_rectangles(a, b, c)
}

/// Howell C-14: the view factor between perpendicular rectangles sharing an edge of length l,
/// from the first (width w across the edge) to the second (height h across the edge).
#[pyfunction]
fn perpendicular_rectangles(l: f64, w: f64, h: f64) -> f64 {
    radiosity::formfactor::closed_form::perpendicular_rectangles(l, w, h)
}

#[pymodule]
fn _radiosity(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<scene::Prepared>()?;
    m.add_class::<solution::Solution>()?;
    m.add_class::<viewfactors::ViewFactors>()?;
    m.add_class::<shards::Facets>()?;
    m.add_function(wrap_pyfunction!(shards::shard_rows, m)?)?;
    m.add_function(wrap_pyfunction!(shards::view_factor_shard, m)?)?;
    m.add_function(wrap_pyfunction!(shards::merge_view_factor_shards, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(schema, m)?)?;
    m.add_function(wrap_pyfunction!(viewfactors::view_factors, m)?)?;
    m.add_function(wrap_pyfunction!(thermal::thermal, m)?)?;
    m.add_function(wrap_pyfunction!(solution::write_image, m)?)?;
    m.add_function(wrap_pyfunction!(parallel_rectangles, m)?)?;
    m.add_function(wrap_pyfunction!(perpendicular_rectangles, m)?)?;
    Ok(())
}
