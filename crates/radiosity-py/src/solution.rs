//! `radiosity.Solution`: a solved scene. Element and vertex buffers are numpy views of the
//! core's arrays (read-only, no copy); renders come back as float32 H×W×3 arrays of linear
//! radiance, or as PNG.

use crate::arrays::{owned, owned1, view, view_points, view_rows};
use crate::errors::{self, invalid};
use crate::progress;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use radiosity::names::Named;
use radiosity::pipeline::{Solved, Timings};
use radiosity::render::Image;
use radiosity::scene::{Camera, RenderMode, RenderSettings, Scene as CoreScene, ToneMapping};
use std::path::PathBuf;

/// The longest side of the image `_repr_png_` renders.
const REPR_SIZE: u32 = 512;

/// A solved scene: radiosity per element and band, the elements' geometry, the form factors,
/// and the convergence history.
#[pyclass(module = "radiosity", frozen)]
pub struct Solution {
    scene: CoreScene,
    /// The scene file the scene was read from: no output may replace it or its mesh files.
    source: Option<PathBuf>,
    solved: Solved,
    /// B (+ ρ·ambient for shooting) per element and band: what is displayed.
    display: Vec<f64>,
    /// Display values per vertex and band (area-weighted over the elements around a vertex).
    vertex_values: Vec<f64>,
    triangles: Vec<[u32; 3]>,
    triangle_element: Vec<u32>,
    element_object: Vec<u32>,
}

impl Solution {
    pub fn new(scene: CoreScene, solved: Solved, source: Option<PathBuf>) -> Solution {
        let el = &solved.elements;
        let display = solved.solution.display_radiosity(el);
        let vertex_values = radiosity::mesh::vertex_values(el, &display, &solved.form_factors.exposed);
        let mut triangles = Vec::with_capacity(2 * el.len());
        let mut triangle_element = Vec::with_capacity(2 * el.len());
        for (i, c) in el.corners.iter().enumerate() {
            triangles.push([c[0], c[1], c[2]]);
            triangle_element.push(i as u32);
            if !el.is_triangle(i) {
                triangles.push([c[0], c[2], c[3]]);
                triangle_element.push(i as u32);
            }
        }
        let element_object = el
            .surface
            .iter()
            .map(|&s| solved.surfaces.surfaces[s as usize].object as u32)
            .collect();
        Solution {
            scene,
            source,
            solved,
            display,
            vertex_values,
            triangles,
            triangle_element,
            element_object,
        }
    }

    fn render_image(
        &self,
        py: Python<'_>,
        width: Option<u32>,
        height: Option<u32>,
        samples_per_pixel: Option<u32>,
        mode: Option<&str>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Image> {
        let mut scene = self.scene.clone();
        let (w0, h0) = (scene.camera.width, scene.camera.height);
        let (w, h) = match (width, height) {
            (Some(w), Some(h)) => (w, h),
            // one side given: keep the camera's aspect ratio
            (Some(w), None) => (w, ((w as f64 * h0 as f64 / w0 as f64).round() as u32).max(1)),
            (None, Some(h)) => (((h as f64 * w0 as f64 / h0 as f64).round() as u32).max(1), h),
            (None, None) => (w0, h0),
        };
        if let Some(problem) = Camera::size_problem(w as u64, h as u64) {
            return Err(invalid(
                py,
                problem,
                &format!("give width and height from 1 to {}", Camera::MAX_SIDE),
            ));
        }
        scene.camera.width = w;
        scene.camera.height = h;
        if let Some(s) = samples_per_pixel {
            if s == 0 {
                return Err(invalid(
                    py,
                    "samples_per_pixel = 0: an image needs at least one sample per pixel".into(),
                    "use 1 or more",
                ));
            }
            if s > RenderSettings::MAX_SAMPLES {
                return Err(invalid(
                    py,
                    format!(
                        "samples_per_pixel = {s} is more than {}, the most it takes",
                        RenderSettings::MAX_SAMPLES
                    ),
                    "the render's work grows with it; a few to a few hundred samples are usual",
                ));
            }
            scene.render.samples_per_pixel = s;
        }
        if let Some(m) = mode {
            scene.render.mode = parse_enum::<RenderMode>(py, "mode", m)?;
            scene.render.direct_any_objects = scene.render.mode == RenderMode::Direct;
        }
        let s = &self.solved;
        let indirect = (scene.render.mode == RenderMode::Direct)
            .then(|| s.solution.indirect_irradiance(&s.elements, &s.form_factors))
            .flatten();
        progress::run(py, progress, |p| {
            radiosity::pipeline::render_values(
                &scene,
                &s.surfaces,
                &s.elements,
                &s.form_factors.exposed,
                &self.display,
                indirect.as_deref(),
                p,
            )
        })
    }

    fn tone(&self, py: Python<'_>, exposure: Option<f64>, tone_mapping: Option<&str>) -> PyResult<(f64, ToneMapping)> {
        let e = exposure.unwrap_or(self.scene.render.exposure);
        if !e.is_finite() {
            return Err(invalid(
                py,
                "exposure is not a finite number".into(),
                "give stops, e.g. exposure=1",
            ));
        }
        let t = match tone_mapping {
            Some(t) => parse_enum::<ToneMapping>(py, "tone_mapping", t)?,
            None => self.scene.render.tone_mapping,
        };
        Ok((e, t))
    }

    /// The PNG bytes of a render.
    pub fn png<'py>(
        &self,
        py: Python<'py>,
        width: Option<u32>,
        height: Option<u32>,
        exposure: Option<f64>,
        tone_mapping: Option<&str>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let (e, t) = self.tone(py, exposure, tone_mapping)?;
        let image = self.render_image(py, width, height, None, None, None)?;
        let mut bytes = Vec::new();
        radiosity::io::write_png(&mut bytes, &image, e, t)
            .map_err(|err| pyo3::exceptions::PyOSError::new_err(err.to_string()))?;
        Ok(PyBytes::new(py, &bytes))
    }
}

/// Stage times as a dict of seconds.
pub fn timings_dict<'py>(py: Python<'py>, t: &Timings) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("modeling", t.modeling)?;
    d.set_item("meshing", t.meshing)?;
    d.set_item("form_factors", t.form_factors)?;
    d.set_item("solve", t.solve)?;
    d.set_item("render", t.render)?;
    Ok(d)
}

/// F_ij of an n × n coupling G_ij = A_i F_ij, dense (float64) or as a scipy.sparse CSR array
/// of the entries with |F_ij| > threshold.
pub fn factor_matrix<'py>(
    py: Python<'py>,
    n: usize,
    f: impl Fn(usize, usize) -> f64,
    sparse: bool,
    threshold: f64,
) -> PyResult<Bound<'py, PyAny>> {
    if !sparse {
        let mut dense = Vec::with_capacity(n * n);
        for i in 0..n {
            dense.extend((0..n).map(|j| f(i, j)));
        }
        return Ok(owned(py, dense, [n, n])?.into_any());
    }
    let scipy = py.import("scipy.sparse").map_err(|e| {
        pyo3::exceptions::PyImportError::new_err(format!(
            "sparse=True needs scipy ({e}); install it with `pip install scipy`"
        ))
    })?;
    let (mut indptr, mut indices, mut data) = (vec![0i64], Vec::new(), Vec::new());
    for i in 0..n {
        for j in 0..n {
            let v = f(i, j);
            if v.abs() > threshold {
                indices.push(j as i64);
                data.push(v);
            }
        }
        indptr.push(indices.len() as i64);
    }
    let parts = (owned1(py, data), owned1(py, indices), owned1(py, indptr));
    let kw = PyDict::new(py);
    kw.set_item("shape", (n, n))?;
    scipy.getattr("csr_array")?.call((parts,), Some(&kw))
}

#[pymethods]
impl Solution {
    /// Number of elements.
    #[getter]
    fn n_elements(&self) -> usize {
        self.solved.elements.len()
    }

    /// Number of colour bands.
    #[getter]
    fn bands(&self) -> usize {
        self.solved.solution.bands
    }

    /// Radiosity B per element and band, shape (n, bands), float64 (a read-only view).
    #[getter]
    fn radiosity<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = slf.get();
        unsafe { view(slf.as_any(), &s.solved.solution.radiosity, [s.n_elements(), s.bands()]) }
    }

    /// The values displayed per element and band: B, plus ρ times the ambient term for an
    /// unfinished shooting solve. Shape (n, bands).
    #[getter]
    fn display_radiosity<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = slf.get();
        unsafe { view(slf.as_any(), &s.display, [s.n_elements(), s.bands()]) }
    }

    /// Emission E per element and band, shape (n, bands).
    #[getter]
    fn emission<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = slf.get();
        unsafe { view(slf.as_any(), &s.solved.elements.emission, [s.n_elements(), s.bands()]) }
    }

    /// Reflectance ρ per element and band, shape (n, bands).
    #[getter]
    fn reflectance<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = slf.get();
        unsafe {
            view(
                slf.as_any(),
                &s.solved.elements.reflectance,
                [s.n_elements(), s.bands()],
            )
        }
    }

    /// Area of each element, shape (n,).
    #[getter]
    fn areas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = slf.get();
        unsafe { view(slf.as_any(), &s.solved.elements.area, [s.n_elements()]) }
    }

    /// Exposed fraction of each element (0: buried inside an object), shape (n,).
    #[getter]
    fn exposed<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = slf.get();
        unsafe { view(slf.as_any(), &s.solved.form_factors.exposed, [s.n_elements()]) }
    }

    /// Unit normal of each element, shape (n, 3).
    #[getter]
    fn normals<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        unsafe { view_points(slf.as_any(), &slf.get().solved.elements.normal) }
    }

    /// Area centroid of each element, shape (n, 3).
    #[getter]
    fn centroids<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        unsafe { view_points(slf.as_any(), &slf.get().solved.elements.centroid) }
    }

    /// Vertex positions, shape (m, 3) (vertices are shared within a surface).
    #[getter]
    fn vertices<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        unsafe { view_points(slf.as_any(), &slf.get().solved.elements.vertices) }
    }

    /// Four vertex indices per element, counter-clockwise seen from the front; a triangle
    /// repeats its third corner. Shape (n, 4), uint32.
    #[getter]
    fn corners<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        unsafe { view_rows(slf.as_any(), &slf.get().solved.elements.corners) }
    }

    /// Triangles (a quad element gives two), counter-clockwise seen from the front, shape
    /// (t, 3), uint32: with `vertices` and `vertex_colors`, a mesh for any viewer.
    #[getter]
    fn triangles<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        unsafe { view_rows(slf.as_any(), &slf.get().triangles) }
    }

    /// The element of each triangle, shape (t,).
    #[getter]
    fn triangle_elements<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let s = slf.get();
        unsafe { view(slf.as_any(), &s.triangle_element, [s.triangle_element.len()]) }
    }

    /// Displayed radiosity per vertex and band (area-weighted over the exposed elements
    /// around it), shape (m, bands): smooth colours for the mesh.
    #[getter]
    fn vertex_colors<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = slf.get();
        unsafe {
            view(
                slf.as_any(),
                &s.vertex_values,
                [s.solved.elements.vertices.len(), s.bands()],
            )
        }
    }

    /// The object (index into `object_names`) of each element, shape (n,).
    #[getter]
    fn element_objects<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let s = slf.get();
        unsafe { view(slf.as_any(), &s.element_object, [s.n_elements()]) }
    }

    /// Object names, in scene order.
    #[getter]
    fn object_names(&self) -> Vec<String> {
        self.scene.objects.iter().map(|o| o.name.clone()).collect()
    }

    /// The coupling G_ij = A_i F_ij (exposed areas), shape (n, n), float32: the matrix the
    /// solvers use, as a view.
    #[getter]
    fn coupling<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let s = slf.get();
        let n = s.n_elements();
        unsafe { view(slf.as_any(), &s.solved.form_factors.coupling, [n, n]) }
    }

    /// Whether the form factors are exactly reciprocal (pair methods) or not (hemicube,
    /// hemisphere).
    #[getter]
    fn symmetric(&self) -> bool {
        self.solved.form_factors.symmetric
    }

    /// The form factors F_ij between elements: a dense float64 (n, n) array, or with
    /// `sparse=True` a scipy.sparse CSR array of the entries above `threshold`.
    #[pyo3(signature = (sparse = false, threshold = 0.0))]
    fn form_factors<'py>(&self, py: Python<'py>, sparse: bool, threshold: f64) -> PyResult<Bound<'py, PyAny>> {
        let ff = &self.solved.form_factors;
        factor_matrix(py, ff.n, |i, j| ff.f(i, j), sparse, threshold)
    }

    /// The convergence history: a dict of equal-length arrays `iteration`, `elapsed` (s),
    /// `residual` and `unshot`.
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let h = &self.solved.solution.history;
        let d = PyDict::new(py);
        d.set_item("iteration", owned1(py, h.iter().map(|r| r.iteration).collect()))?;
        d.set_item("elapsed", owned1(py, h.iter().map(|r| r.elapsed).collect()))?;
        d.set_item("residual", owned1(py, h.iter().map(|r| r.residual).collect()))?;
        d.set_item("unshot", owned1(py, h.iter().map(|r| r.unshot).collect()))?;
        Ok(d)
    }

    /// Iterations the solver ran (sweeps, shots, or 1 for the direct solver).
    #[getter]
    fn iterations(&self) -> u64 {
        self.solved.solution.iterations
    }

    /// Whether the solver reached its tolerance.
    #[getter]
    fn converged(&self) -> bool {
        self.solved.solution.converged
    }

    /// The solver method, as named in the scene format.
    #[getter]
    fn solver(&self) -> String {
        enum_name(&self.solved.solution.method)
    }

    /// The form-factor method, as named in the scene format.
    #[getter]
    fn method(&self) -> String {
        enum_name(&self.scene.form_factors.method)
    }

    /// Seconds per stage (modeling, meshing, form_factors, solve, render).
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        timings_dict(py, &self.solved.timings)
    }

    /// What the form factors cost: element `pairs`, visibility `rays`, `seconds`.
    #[getter]
    fn form_factor_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.solved.form_factors.stats;
        let d = PyDict::new(py);
        d.set_item("pairs", s.pairs)?;
        d.set_item("rays", s.rays)?;
        d.set_item("seconds", s.seconds)?;
        Ok(d)
    }

    /// The scene's calculation grids (`[[grids]]`, `Scene.add_grid`), by name: per grid a dict
    /// of `kind` ("work plane" or "surface"), `points` (n, 3), `uv` (n, 2: x and z on a work
    /// plane), `shape` (a work plane's points along x and z, x running fastest; None for a
    /// surface), `spacing`, `facing`, the illuminance in lx as float64 arrays (n,): `eh`,
    /// `eh_direct`, `eh_indirect` (on the grid's plane: horizontal on a work plane), `ev`,
    /// `ev_direct`, `ev_indirect` (vertical, facing `facing`), and `statistics`:
    /// {"horizontal": {...}, "vertical": {...}} of `mean`, `min`, `max`, `u0`, `min_over_max`.
    #[pyo3(signature = (*, progress = None))]
    fn illuminance<'py>(&self, py: Python<'py>, progress: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyDict>> {
        let grids = progress::run(py, progress, |p| {
            radiosity::pipeline::illuminance(&self.scene, &self.solved, p)
        })?;
        let out = PyDict::new(py);
        for g in grids {
            let d = PyDict::new(py);
            let l = &g.layout;
            let n = l.points.len();
            d.set_item("kind", g.kind)?;
            d.set_item(
                "points",
                owned(py, l.points.iter().flat_map(|p| p.to_array()).collect(), [n, 3])?,
            )?;
            d.set_item("uv", owned(py, l.uv.iter().flatten().copied().collect(), [n, 2])?)?;
            d.set_item("shape", l.shape.map(|[a, b]| (a, b)))?;
            d.set_item("spacing", (l.spacing[0], l.spacing[1]))?;
            d.set_item("facing", g.facing.to_array())?;
            let (h, v) = g.statistics();
            d.set_item("eh", owned1(py, g.horizontal.total()))?;
            d.set_item("ev", owned1(py, g.vertical.total()))?;
            d.set_item("eh_direct", owned1(py, g.horizontal.direct))?;
            d.set_item("eh_indirect", owned1(py, g.horizontal.indirect))?;
            d.set_item("ev_direct", owned1(py, g.vertical.direct))?;
            d.set_item("ev_indirect", owned1(py, g.vertical.indirect))?;
            let stats = PyDict::new(py);
            for (key, s) in [("horizontal", h), ("vertical", v)] {
                let t = PyDict::new(py);
                for (k, x) in [
                    ("mean", s.mean),
                    ("min", s.min),
                    ("max", s.max),
                    ("u0", s.u0),
                    ("min_over_max", s.min_over_max),
                ] {
                    t.set_item(k, x)?;
                }
                stats.set_item(key, t)?;
            }
            d.set_item("statistics", stats)?;
            out.set_item(g.name, d)?;
        }
        Ok(out)
    }

    /// Renders with the scene's camera: a float32 array (height, width, 3) of linear radiance.
    /// `width`/`height` (one keeps the aspect ratio), `samples_per_pixel` and `mode`
    /// ("direct", "interpolate" or "gather") override the scene's settings.
    #[pyo3(signature = (width = None, height = None, *, samples_per_pixel = None, mode = None, progress = None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: Option<u32>,
        height: Option<u32>,
        samples_per_pixel: Option<u32>,
        mode: Option<&str>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let image = self.render_image(py, width, height, samples_per_pixel, mode, progress)?;
        let (w, h) = (image.width as usize, image.height as usize);
        owned1(py, image.rgb).reshape([h, w, 3])
    }

    /// Renders and writes the image: .png (sRGB after `exposure` and `tone_mapping`, by default
    /// the scene's), .exr or .pfm (linear radiance). Written atomically; refused (before any
    /// work) when `path` is the scene file or one of its mesh files.
    #[pyo3(signature = (path, width = None, height = None, *, samples_per_pixel = None, mode = None,
        exposure = None, tone_mapping = None, progress = None))]
    fn save_image(
        &self,
        py: Python<'_>,
        path: PathBuf,
        width: Option<u32>,
        height: Option<u32>,
        samples_per_pixel: Option<u32>,
        mode: Option<&str>,
        exposure: Option<f64>,
        tone_mapping: Option<&str>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        radiosity::io::inputs::check_scene_outputs(&[&path], self.source.as_deref(), &self.scene)
            .map_err(|e| errors::to_py(py, e))?;
        radiosity::io::ImageFormat::from_path(&path).map_err(|e| errors::to_py(py, e))?;
        let (e, t) = self.tone(py, exposure, tone_mapping)?;
        let image = self.render_image(py, width, height, samples_per_pixel, mode, progress)?;
        radiosity::io::write_image(&path, &image, e, t).map_err(|err| errors::to_py(py, err))
    }

    /// The PNG bytes of a render (sRGB after exposure and tone mapping).
    #[pyo3(name = "png", signature = (width = None, height = None, *, exposure = None, tone_mapping = None))]
    fn py_png<'py>(
        &self,
        py: Python<'py>,
        width: Option<u32>,
        height: Option<u32>,
        exposure: Option<f64>,
        tone_mapping: Option<&str>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        self.png(py, width, height, exposure, tone_mapping)
    }

    /// The image Jupyter shows: a render at most 512 pixels wide or high.
    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let (w, h) = (self.scene.camera.width, self.scene.camera.height);
        if w.max(h) <= REPR_SIZE {
            return self.png(py, None, None, None, None);
        }
        let k = REPR_SIZE as f64 / w.max(h) as f64;
        let size = |x: u32| ((x as f64 * k).round() as u32).max(1);
        self.png(py, Some(size(w)), Some(size(h)), None, None)
    }

    fn __repr__(&self) -> String {
        let s = &self.solved.solution;
        format!(
            "Solution({} elements, {} bands, {} form factors, {} solver: {} iterations, {})",
            self.n_elements(),
            s.bands,
            self.method(),
            self.solver(),
            s.iterations,
            if s.converged { "converged" } else { "not converged" }
        )
    }
}

/// The scene-format name of an enum value (its serde name).
pub fn enum_name<T: serde::Serialize>(v: &T) -> String {
    toml::Value::try_from(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Writes a float32 (height, width, 3) array of linear radiance as .png (after exposure and
/// tone mapping), .exr or .pfm; atomically.
#[pyfunction]
#[pyo3(signature = (path, rgb, exposure = 0.0, tone_mapping = "clamp"))]
pub fn write_image(
    py: Python<'_>,
    path: PathBuf,
    rgb: PyReadonlyArray3<'_, f32>,
    exposure: f64,
    tone_mapping: &str,
) -> PyResult<()> {
    let shape = rgb.shape();
    if shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(invalid(
            py,
            format!("an image must have shape (height, width, 3), not {shape:?}"),
            "pass the array that Solution.render returns",
        ));
    }
    let tone = parse_enum::<ToneMapping>(py, "tone_mapping", tone_mapping)?;
    let image = Image {
        width: shape[1] as u32,
        height: shape[0] as u32,
        rgb: rgb.as_array().iter().copied().collect(),
    };
    radiosity::io::write_image(&path, &image, exposure, tone).map_err(|e| errors::to_py(py, e))
}

/// A scene-format enum (`RenderMode`, `ToneMapping`, ...) from its name.
pub fn parse_enum<T: Named>(py: Python<'_>, key: &str, name: &str) -> PyResult<T> {
    T::from_name(name).ok_or_else(|| {
        let list: Vec<String> = T::names().iter().map(|a| format!("\"{a}\"")).collect();
        invalid(
            py,
            format!("unknown value \"{name}\" for `{key}`"),
            &format!("the possible values are {}", list.join(", ")),
        )
    })
}
