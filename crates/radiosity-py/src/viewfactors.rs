//! `radiosity.view_factors`: view-factor matrices between the faces of a mesh, the objects of
//! a scene, or polygons given as arrays, through the core's `viewfactor` module (the same
//! stages and defaults as `radiosity viewfactors`).

use crate::arrays::view;
use crate::errors::{self, invalid};
use crate::progress;
use crate::scene::Scene;
use crate::solution::factor_matrix;
use glam::DVec3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use radiosity::io::mesh::MeshData;
use radiosity::scene::{FormFactorMethod, FormFactorSettings, Visibility};
use radiosity::viewfactor::{self, Correction, Facets, Spelling, Summary, ViewFactorOptions};
use std::path::PathBuf;

/// A view-factor matrix between named facets or groups.
#[pyclass(module = "radiosity", frozen)]
pub struct ViewFactors {
    pub vf: viewfactor::ViewFactors,
    pub stats: radiosity::formfactor::FormFactorStats,
    pub warnings: Vec<String>,
    pub change: Option<f64>,
    pub method: FormFactorMethod,
    /// The files the facets were read from (a scene file, its mesh files and the files those
    /// name, or a mesh file and the files it names): `save` may not replace them.
    pub inputs: Vec<PathBuf>,
}

fn summary_dict<'py>(py: Python<'py>, s: &Summary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rows", s.rows)?;
    d.set_item("row_sum_min", s.row_sum_min)?;
    d.set_item("row_sum_max", s.row_sum_max)?;
    d.set_item("row_sum_mean", s.row_sum_mean)?;
    d.set_item("reciprocity_error", s.reciprocity_error)?;
    Ok(d)
}

#[pymethods]
impl ViewFactors {
    /// Row and column names (facets, or groups).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.vf.names.clone()
    }

    /// Area of each row, shape (n,) (a read-only view).
    #[getter]
    fn areas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let v = &slf.get().vf;
        unsafe { view(slf.as_any(), &v.area, [v.len()]) }
    }

    /// The coupling G_ab = A_a F_ab, shape (n, n), float32 (a dense copy of the sparse matrix).
    #[getter]
    fn coupling<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.vf.len();
        crate::arrays::owned(py, self.vf.dense_coupling(), [n, n])
    }

    /// The view factors F_ab, a dense float64 (n, n) array.
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        factor_matrix(py, self.vf.len(), |a, b| self.vf.f(a, b), false, 0.0)
    }

    /// The view factors above `threshold` as a scipy.sparse CSR array (needs scipy).
    #[pyo3(signature = (threshold = 0.0))]
    fn to_sparse<'py>(&self, py: Python<'py>, threshold: f64) -> PyResult<Bound<'py, PyAny>> {
        sparse_factors(py, &self.vf, threshold)
    }

    /// Row sums (min, max, mean) and the largest reciprocity error.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        summary_dict(py, &self.vf.summary())
    }

    /// The largest change of a factor made by `enforce`, or None.
    #[getter]
    fn enforce_change(&self) -> Option<f64> {
        self.change
    }

    /// Notes about faces whose factors are uncertain (non-planar or zero-area faces).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// What the computation cost: element `pairs`, visibility `rays`, `seconds`.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("pairs", self.stats.pairs)?;
        d.set_item("rays", self.stats.rays)?;
        d.set_item("seconds", self.stats.seconds)?;
        Ok(d)
    }

    /// Writes the matrix as .csv (with names), .npy (dense) or .npz (sparse COO, for
    /// scipy.sparse.load_npz; entries above `threshold`); atomically. Refused when `path` is
    /// one of the files the facets were read from.
    #[pyo3(signature = (path, threshold = 0.0))]
    fn save(&self, py: Python<'_>, path: PathBuf, threshold: f64) -> PyResult<()> {
        let inputs: Vec<&std::path::Path> = self.inputs.iter().map(PathBuf::as_path).collect();
        radiosity::io::inputs::check_outputs(&[&path], &inputs).map_err(|e| errors::to_py(py, e))?;
        let vf = &self.vf;
        radiosity::io::matrix::write_matrix(&path, &vf.names, threshold, &|i, buf| vf.sparse_row(i, buf))
            .map_err(|e| errors::to_py(py, e))
    }

    fn __len__(&self) -> usize {
        self.vf.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "ViewFactors({} × {}, {})",
            self.vf.len(),
            self.vf.len(),
            crate::solution::enum_name(&self.method)
        )
    }
}

/// The view-factor keywords `view_factors` and `thermal` share.
pub struct FactorArgs<'a> {
    pub method: Option<&'a str>,
    pub obstruction: bool,
    pub element_size: Option<f64>,
    pub quadrature: Option<f64>,
    pub rays: Option<u32>,
    pub resolution: Option<u32>,
    pub visibility: Option<&'a str>,
}

impl FactorArgs<'_> {
    /// The core's options with the corrections named in `enforce`, checked (defaults and
    /// checks: the core's, named as keywords).
    pub fn options(&self, py: Python<'_>, enforce: &[String]) -> PyResult<ViewFactorOptions> {
        let defaults = ViewFactorOptions::DEFAULT;
        let method = match self.method {
            Some(m) => crate::solution::parse_enum::<FormFactorMethod>(py, "method", m)?,
            None => defaults.method,
        };
        let corrections = parse_corrections(py, enforce)?;
        let options = ViewFactorOptions {
            method,
            obstruction: self.obstruction,
            element_size: self.element_size,
            quadrature: self.quadrature.unwrap_or(defaults.quadrature),
            rays: self.rays,
            resolution: self.resolution,
            visibility: match self.visibility {
                Some(v) => Some(crate::solution::parse_enum::<Visibility>(py, "visibility", v)?),
                None => None,
            },
            corrections,
        };
        options.check(Spelling::Keywords).map_err(|e| errors::to_py(py, e))?;
        Ok(options)
    }
}

/// The core scene of `source` if it is a `Scene` or the path of a .toml file; `None` for other
/// sources.
pub fn scene_of(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    files: radiosity::io::model::ReferencedFiles,
) -> PyResult<Option<radiosity::scene::Scene>> {
    Ok(scene_and_file(py, source, files)?.map(|(scene, _)| scene))
}

/// [`scene_of`] with the scene file it was read from, if any.
fn scene_and_file(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    files: radiosity::io::model::ReferencedFiles,
) -> PyResult<Option<(radiosity::scene::Scene, Option<PathBuf>)>> {
    if let Ok(scene) = source.cast::<Scene>() {
        let scene = scene.borrow();
        return Ok(Some((scene.core(py)?, scene.source().map(PathBuf::from))));
    }
    if !(source.is_instance_of::<PyString>() || source.hasattr("__fspath__")?) {
        return Ok(None);
    }
    let path: PathBuf = source.extract()?;
    let is_scene = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if !is_scene {
        return Ok(None);
    }
    radiosity::scene::load_with(&path, files)
        .map(|scene| Some((scene, Some(path))))
        .map_err(|e| errors::scene_error(py, &e))
}

/// F as a scipy.sparse CSR array of the entries above `threshold`, straight from the sparse
/// coupling (never dense).
pub fn sparse_factors<'py>(
    py: Python<'py>,
    vf: &viewfactor::ViewFactors,
    threshold: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let scipy = py.import("scipy.sparse").map_err(|e| {
        pyo3::exceptions::PyImportError::new_err(format!(
            "sparse matrices need scipy ({e}); install it with `pip install scipy`"
        ))
    })?;
    let n = vf.len();
    let (mut indptr, mut indices, mut data) = (vec![0i64], Vec::new(), Vec::new());
    let mut row = Vec::new();
    for a in 0..n {
        vf.sparse_row(a, &mut row);
        for &(b, v) in row.iter().filter(|e| e.1.abs() > threshold) {
            indices.push(b as i64);
            data.push(v);
        }
        indptr.push(indices.len() as i64);
    }
    let parts = (
        crate::arrays::owned1(py, data),
        crate::arrays::owned1(py, indices),
        crate::arrays::owned1(py, indptr),
    );
    let kw = PyDict::new(py);
    kw.set_item("shape", (n, n))?;
    scipy.getattr("csr_array")?.call((parts,), Some(&kw))
}

/// The options of a view-factor computation from keywords (defaults and checks: the core's).
#[allow(clippy::too_many_arguments)]
pub fn parse_options(
    py: Python<'_>,
    method: Option<&str>,
    obstruction: bool,
    element_size: Option<f64>,
    quadrature: Option<f64>,
    rays: Option<u32>,
    resolution: Option<u32>,
    enforce: &[String],
) -> PyResult<ViewFactorOptions> {
    let args = FactorArgs {
        method,
        obstruction,
        element_size,
        quadrature,
        rays,
        resolution,
        visibility: None,
    };
    args.options(py, enforce)
}

/// `enforce`'s names as corrections.
pub fn parse_corrections(py: Python<'_>, enforce: &[String]) -> PyResult<Vec<Correction>> {
    enforce
        .iter()
        .map(|e| crate::solution::parse_enum::<Correction>(py, "enforce", e))
        .collect()
}

/// Facets and the base settings from a scene, a file, polygons or [`crate::shards::Facets`],
/// with the files they were read from; `names` replace the facets' names.
pub fn source_facets(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    names: Option<Vec<String>>,
    files: radiosity::io::model::ReferencedFiles,
) -> PyResult<(Facets, FormFactorSettings, Vec<PathBuf>)> {
    let (mut facets, settings, inputs) = if let Ok(f) = source.cast::<crate::shards::Facets>() {
        let f = f.get();
        (f.facets.clone(), f.settings.clone(), Vec::new())
    } else if let Some((core, file)) = scene_and_file(py, source, files)? {
        let inputs = radiosity::io::inputs::scene_inputs(file.as_deref(), &core)
            .into_iter()
            .map(PathBuf::from)
            .collect();
        (
            Facets::from_surfaces(&radiosity::pipeline::surfaces(&core).map_err(|e| errors::to_py(py, e))?),
            core.form_factors.clone(),
            inputs,
        )
    } else if source.is_instance_of::<PyString>() || source.hasattr("__fspath__")? {
        let path: PathBuf = source.extract()?;
        let mesh = radiosity::io::mesh::read_mesh_with(&path, files).map_err(|e| errors::to_py(py, e))?;
        let inputs = std::iter::once(path).chain(mesh.files.iter().cloned()).collect();
        (Facets::from_mesh(&mesh), FormFactorSettings::default(), inputs)
    } else {
        (
            facets_of_polygons(py, source)?,
            FormFactorSettings::default(),
            Vec::new(),
        )
    };
    if let Some(n) = names {
        if n.len() != facets.len() {
            return Err(invalid(
                py,
                format!("{} names for {} faces", n.len(), facets.len()),
                "give one name per face, or leave `names` out",
            ));
        }
        facets.names = n;
    }
    Ok((facets, settings, inputs))
}

/// Facets from polygons given as (k, 3) arrays, one facet each.
fn facets_of_polygons(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Facets> {
    let mut mesh = MeshData {
        groups: vec!["polygons".into()],
        ..Default::default()
    };
    for (f, poly) in source.try_iter()?.enumerate() {
        let pts: Vec<Vec<f64>> = poly?.extract().map_err(|_| {
            invalid(
                py,
                format!("polygon {f} is not a list of points"),
                "give each polygon as an array of shape (k, 3), k ≥ 3",
            )
        })?;
        if pts.len() < 3 || pts.iter().any(|p| p.len() != 3 || p.iter().any(|x| !x.is_finite())) {
            return Err(invalid(
                py,
                format!("polygon {f} needs at least 3 finite points [x, y, z]"),
                "give each polygon as an array of shape (k, 3), k ≥ 3",
            ));
        }
        let first = mesh.positions.len() as u32;
        mesh.positions.extend(pts.iter().map(|p| DVec3::new(p[0], p[1], p[2])));
        mesh.faces.push((first..first + pts.len() as u32).collect());
        mesh.face_group.push(0);
    }
    Ok(Facets::from_mesh(&mesh))
}

/// View factors between the faces of a mesh file (.obj, .stl, .ply), the objects of a scene
/// (a `Scene` or a .toml path), or polygons (a list of (k, 3) arrays). Defaults (the core's, as
/// for `radiosity viewfactors`): the analytic method with exact visibility (`visibility="clip"`:
/// each receiver point sees the source clipped by its occluders; `"rays"`, or giving `rays`,
/// samples 256 rays per pair instead; hemisphere: 4096 rays), receiver quadrature 3 (within
/// about 1e-4 of the exact factor), one element per face.
/// `groups=True` sums faces into their groups (OBJ groups, scene objects); `enforce` takes
/// "reciprocity" and/or "closure". `allow_outside_files=True` lets a model name files outside
/// its folder (trusted models only).
#[pyfunction]
#[pyo3(signature = (source, *, names = None, method = None, obstruction = true, element_size = None,
    quadrature = None, rays = None, resolution = None, visibility = None, groups = false, enforce = Vec::new(), progress = None,
    allow_outside_files = false))]
pub fn view_factors(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    names: Option<Vec<String>>,
    method: Option<&str>,
    obstruction: bool,
    element_size: Option<f64>,
    quadrature: Option<f64>,
    rays: Option<u32>,
    resolution: Option<u32>,
    visibility: Option<&str>,
    groups: bool,
    enforce: Vec<String>,
    progress: Option<&Bound<'_, PyAny>>,
    allow_outside_files: bool,
) -> PyResult<ViewFactors> {
    let files = radiosity::io::model::ReferencedFiles::allowing_outside(allow_outside_files);
    // Step: arguments (defaults and checks: the core's), then facets
    let args = FactorArgs {
        method,
        obstruction,
        element_size,
        quadrature,
        rays,
        resolution,
        visibility,
    };
    let options = args.options(py, &enforce)?;
    let (facets, settings, inputs) = source_facets(py, source, names, files)?;
    // Step: the matrix, groups and corrections
    let (vf, stats) = progress::run(py, progress, |p| options.compute(&facets, settings, p))?;
    let grouping = groups.then_some((&facets.group[..], &facets.groups[..]));
    let done = viewfactor::finish(vf, grouping, &options.corrections, false);
    Ok(ViewFactors {
        vf: done.vf,
        stats,
        warnings: facets.warnings.clone(),
        change: done.change,
        method: options.method,
        inputs,
    })
}
