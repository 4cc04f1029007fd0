//! The view-factor shards for `radiosity.distributed`: facets that pickle (to scatter them to
//! Dask workers once), one shard of rows computed from them (a pure function: equal arguments,
//! equal bytes), and the merge into a `ViewFactors`, all through the core's `viewfactor`.

use crate::errors::{self, invalid};
use crate::viewfactors::{parse_corrections, parse_options, source_facets, ViewFactors};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use radiosity::scene::{FormFactorMethod, FormFactorSettings};
use radiosity::viewfactor::{self, Shard};

/// The facets of a mesh, a scene or polygons, with the scene's form-factor settings: what a
/// view-factor computation reads, read once. Pickles (as its bytes, bit for bit), so it can be
/// scattered to the workers of a cluster.
#[pyclass(module = "radiosity", frozen)]
pub struct Facets {
    pub facets: viewfactor::Facets,
    pub settings: FormFactorSettings,
}

#[pymethods]
impl Facets {
    /// Facets of `source` (a mesh file, a scene or a .toml path, polygons as (k, 3) arrays), as
    /// `view_factors` reads it; `names` rename the faces.
    #[new]
    #[pyo3(signature = (source, *, names = None, allow_outside_files = false))]
    fn new(
        py: Python<'_>,
        source: &Bound<'_, PyAny>,
        names: Option<Vec<String>>,
        allow_outside_files: bool,
    ) -> PyResult<Facets> {
        let files = radiosity::io::model::ReferencedFiles::allowing_outside(allow_outside_files);
        let (facets, settings, _) = source_facets(py, source, names, files)?;
        Ok(Facets { facets, settings })
    }

    /// Facet names.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.facets.names.clone()
    }

    /// A stable hash of the facet geometry (the shards' `mesh_hash`).
    #[getter]
    fn mesh_hash(&self) -> String {
        viewfactor::mesh_hash(&self.facets)
    }

    /// Notes about faces whose factors are uncertain (non-planar or zero-area faces).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.facets.warnings.clone()
    }

    /// The facets and settings as bytes (what pickling sends).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &viewfactor::wire::encode(&self.facets, &self.settings))
    }

    /// Facets from [`Facets::to_bytes`].
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Facets> {
        let (facets, settings) = viewfactor::wire::decode(data).map_err(|e| errors::to_py(py, e))?;
        Ok(Facets { facets, settings })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let from_bytes = py.get_type::<Facets>().getattr("from_bytes")?;
        let args = PyTuple::new(py, [slf.get().to_bytes(py)])?;
        PyTuple::new(py, [from_bytes.into_any(), args.into_any()])
    }

    fn __len__(&self) -> usize {
        self.facets.len()
    }

    fn __repr__(&self) -> String {
        format!("Facets({} facets, {})", self.facets.len(), self.mesh_hash())
    }
}

/// Row ranges (start, end) covering every facet, about `rows_per_task` rows each on average and
/// of about equal work for `method` (the pair methods' first rows cost more).
#[pyfunction]
#[pyo3(signature = (n, rows_per_task, method = None))]
pub fn shard_rows(
    py: Python<'_>,
    n: usize,
    rows_per_task: usize,
    method: Option<&str>,
) -> PyResult<Vec<(usize, usize)>> {
    if rows_per_task == 0 {
        return Err(invalid(
            py,
            "rows_per_task = 0".into(),
            "give a positive number of rows per task",
        ));
    }
    let method = match method {
        Some(m) => crate::solution::parse_enum::<FormFactorMethod>(py, "method", m)?,
        None => viewfactor::ViewFactorOptions::DEFAULT.method,
    };
    Ok(viewfactor::balanced_rows(n, rows_per_task, method)
        .into_iter()
        .map(|r| (r.start, r.end))
        .collect())
}

/// Rows `start:end` of the view-factor matrix of `facets` as a shard's bytes (NPZ: a
/// scipy.sparse CSR block and its metadata). Pure: the same arguments give the same bytes, so
/// a task computing it may be run again anywhere.
#[pyfunction]
#[pyo3(signature = (facets, start, end, *, method = None, obstruction = true, element_size = None,
    quadrature = None, rays = None, resolution = None))]
#[allow(clippy::too_many_arguments)]
pub fn view_factor_shard<'py>(
    py: Python<'py>,
    facets: &Facets,
    start: usize,
    end: usize,
    method: Option<&str>,
    obstruction: bool,
    element_size: Option<f64>,
    quadrature: Option<f64>,
    rays: Option<u32>,
    resolution: Option<u32>,
) -> PyResult<Bound<'py, PyBytes>> {
    let options = parse_options(py, method, obstruction, element_size, quadrature, rays, resolution, &[])?;
    let settings = facets.settings.clone();
    let bytes = py
        .detach(|| {
            options
                .compute_shard(&facets.facets, settings, start..end, &radiosity::progress::Silent)
                .and_then(|s| s.to_bytes())
        })
        .map_err(|e| errors::to_py(py, e))?;
    Ok(PyBytes::new(py, &bytes))
}

/// The whole matrix from shards' bytes (any order), checked as `radiosity viewfactors-merge`
/// checks them (one mesh, one set of options, every row once); then `groups` and `enforce`.
#[pyfunction]
#[pyo3(signature = (shards, *, groups = false, enforce = Vec::new()))]
pub fn merge_view_factor_shards(
    py: Python<'_>,
    shards: Vec<Vec<u8>>,
    groups: bool,
    enforce: Vec<String>,
) -> PyResult<ViewFactors> {
    let corrections = parse_corrections(py, &enforce)?;
    let parts = shards
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let label = format!("shard {k}");
            Shard::from_bytes(b, &label).map(|s| (label, s))
        })
        .collect::<radiosity::Result<Vec<_>>>()
        .map_err(|e| errors::to_py(py, e))?;
    let method = parts
        .first()
        .and_then(|(_, s)| radiosity::names::Named::from_name(&s.meta.method))
        .unwrap_or(FormFactorMethod::Analytic);
    let merged = py
        .detach(|| viewfactor::merge(parts))
        .map_err(|e| errors::to_py(py, e))?;
    let grouping = groups.then_some((&merged.group[..], &merged.groups[..]));
    let done = viewfactor::finish(merged.vf, grouping, &corrections, false);
    Ok(ViewFactors {
        vf: done.vf,
        stats: merged.stats,
        warnings: Vec::new(),
        change: done.change,
        method,
        inputs: Vec::new(),
    })
}
