//! `radiosity.Scene`: a scene file's document, built or changed in Python with the keys of the
//! scene format (docs/scene-format.md) and validated by the core parser after every change, so
//! a mistake is reported where it is made, with the messages the CLI gives for a file.

#![allow(clippy::result_large_err)] // SceneError carries the source text and span by design

use crate::errors::{self, kwargs_pairs};
use crate::progress;
use crate::solution::{self, Solution};
use crate::value::{table_to_py, to_toml};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use radiosity::io::model::ReferencedFiles;
use radiosity::scene::Scene as CoreScene;
use radiosity::SceneError;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The label of generated scene text in error messages; `Scene.to_toml()` shows that text.
const BUILT: &str = "<scene>";

/// The longest side of the image `_repr_png_` renders.
const PREVIEW_SIZE: u32 = 256;

/// A scene: camera, materials, objects and settings, with the keys of the scene format.
///
/// Build one with `Scene()` and the `set_*`/`add_*` methods, read one with `radiosity.load`
/// or `Scene.from_toml`, then `solve()` it.
#[pyclass(module = "radiosity")]
#[derive(Clone)]
pub struct Scene {
    doc: Table,
    /// The text that was validated last (the file's own text until the scene is changed).
    text: String,
    label: String,
    base_dir: Option<PathBuf>,
    /// The scene file it was read from (`radiosity.load`): an input that no output of its
    /// solutions may replace.
    source: Option<PathBuf>,
    /// Where the files that its mesh files name may be (`allow_outside_files`).
    files: ReferencedFiles,
    /// The validated scene; `None` while there is no camera yet.
    core: Option<CoreScene>,
}

fn doc_of(text: &str, label: &str) -> Result<Table, SceneError> {
    // the core parser accepted this text, so it is a TOML table
    toml::from_str::<Table>(text).map_err(|e| SceneError::file_level(label, e.to_string(), None))
}

fn generated(doc: &Table) -> String {
    toml::to_string(doc).unwrap_or_default()
}

/// The placeholder camera that lets a scene without one be checked as it is built.
fn placeholder_camera() -> Value {
    let mut c = Table::new();
    c.insert("eye".into(), Value::Array(vec![0.into(), 0.into(), 1.into()]));
    c.insert("look_at".into(), Value::Array(vec![0.into(), 0.into(), 0.into()]));
    c.insert("fov".into(), Value::Float(45.0));
    c.insert("resolution".into(), Value::Array(vec![1.into(), 1.into()]));
    Value::Table(c)
}

impl Scene {
    fn from_text(
        text: String,
        label: &str,
        base_dir: Option<PathBuf>,
        files: ReferencedFiles,
        core: CoreScene,
    ) -> Result<Scene, SceneError> {
        Ok(Scene {
            doc: doc_of(&text, label)?,
            text,
            label: label.to_string(),
            base_dir,
            source: None,
            files,
            core: Some(core),
        })
    }

    /// `radiosity.load(path)`.
    pub fn load_path(py: Python<'_>, path: &Path, files: ReferencedFiles) -> PyResult<Scene> {
        let core = radiosity::scene::load_with(path, files).map_err(|e| errors::scene_error(py, &e))?;
        // load() read the file already; a second read can only fail if it changed meanwhile
        let text = std::fs::read_to_string(path).map_err(|e| {
            errors::scene_error(
                py,
                &SceneError::file_level(path.display().to_string(), e.to_string(), None),
            )
        })?;
        let base = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut scene = Scene::from_text(text, &path.display().to_string(), Some(base), files, core)
            .map_err(|e| errors::scene_error(py, &e))?;
        scene.source = Some(path.to_path_buf());
        Ok(scene)
    }

    /// The scene file it was read from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// Validates `doc`: the scene when it has a camera, `None` when it is valid but for the
    /// missing camera.
    fn check(&self, doc: &Table) -> Result<(String, Option<CoreScene>), SceneError> {
        let text = generated(doc);
        let base = self.base_dir.as_deref();
        if doc.contains_key("camera") {
            let core = radiosity::scene::parse_str_with(&text, BUILT, base, self.files)?;
            Ok((text, Some(core)))
        } else {
            let mut with = doc.clone();
            with.insert("camera".into(), placeholder_camera());
            radiosity::scene::parse_str_with(&generated(&with), BUILT, base, self.files)?;
            Ok((text, None))
        }
    }

    /// Applies `change` to a copy of the document and keeps it only if it validates.
    fn mutate(&mut self, py: Python<'_>, change: impl FnOnce(&mut Table) -> PyResult<()>) -> PyResult<()> {
        let mut doc = self.doc.clone();
        change(&mut doc)?;
        let (text, core) = self.check(&doc).map_err(|e| errors::scene_error(py, &e))?;
        self.doc = doc;
        self.text = text;
        self.label = BUILT.to_string();
        self.core = core;
        Ok(())
    }

    /// The validated scene with `overrides` (section, key, value) applied; a camera is needed.
    pub fn resolved(&self, py: Python<'_>, overrides: &[(&str, &str, Option<Value>)]) -> PyResult<CoreScene> {
        let given: Vec<_> = overrides.iter().filter(|o| o.2.is_some()).collect();
        if let (true, Some(core)) = (given.is_empty(), &self.core) {
            return Ok(core.clone());
        }
        let mut doc = self.doc.clone();
        for (section, key, value) in given {
            set_key(&mut doc, section, key, value.clone().unwrap());
        }
        let text = generated(&doc);
        radiosity::scene::parse_str_with(&text, BUILT, self.base_dir.as_deref(), self.files)
            .map_err(|e| errors::scene_error(py, &e))
    }

    fn section_update(&mut self, py: Python<'_>, section: &str, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let pairs = kwargs_pairs(kw)?;
        let mut values = Vec::new();
        for (k, v) in pairs {
            let val = if v.is_none() {
                None
            } else {
                Some(to_toml(&format!("{section}.{k}"), &v)?)
            };
            values.push((k, val));
        }
        self.mutate(py, |doc| {
            let t = section_table(doc, section);
            for (k, v) in values {
                match v {
                    Some(v) => {
                        t.insert(k, v);
                    }
                    None => {
                        t.remove(&k);
                    }
                }
            }
            if t.is_empty() {
                doc.remove(section);
            }
            Ok(())
        })
    }
}

fn section_table<'a>(doc: &'a mut Table, section: &str) -> &'a mut Table {
    let entry = doc
        .entry(section.to_string())
        .or_insert_with(|| Value::Table(Table::new()));
    if !entry.is_table() {
        // the core parser rejected anything else already; start the section afresh
        *entry = Value::Table(Table::new());
    }
    entry.as_table_mut().unwrap()
}

fn set_key(doc: &mut Table, section: &str, key: &str, value: Value) {
    section_table(doc, section).insert(key.to_string(), value);
}

/// A keyword value as TOML, `None` for a Python `None`.
pub fn opt(key: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Value>> {
    match v {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => Ok(Some(to_toml(key, v)?)),
    }
}

#[pymethods]
impl Scene {
    /// An empty scene: add a camera, materials and objects.
    #[new]
    fn new() -> Scene {
        Scene {
            doc: Table::new(),
            text: String::new(),
            label: BUILT.into(),
            base_dir: None,
            source: None,
            files: ReferencedFiles::default(),
            core: None,
        }
    }

    /// Parses scene text (TOML). `name` labels it in error messages; relative mesh paths are
    /// taken from `base_dir` (the current directory if not given). `allow_outside_files=True`
    /// lets the mesh files name files outside their own folders (trusted models only).
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>", base_dir = None, *, allow_outside_files = false))]
    fn from_toml(
        py: Python<'_>,
        text: String,
        name: &str,
        base_dir: Option<PathBuf>,
        allow_outside_files: bool,
    ) -> PyResult<Scene> {
        let files = ReferencedFiles::allowing_outside(allow_outside_files);
        let core = radiosity::scene::parse_str_with(&text, name, base_dir.as_deref(), files)
            .map_err(|e| errors::scene_error(py, &e))?;
        Scene::from_text(text, name, base_dir, files, core).map_err(|e| errors::scene_error(py, &e))
    }

    /// Pickles as its scene text, label, folder and `allow_outside_files` (a complete scene: one
    /// with a camera), so a scene can be sent to the workers of a cluster.
    fn __reduce__<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let s = slf.borrow();
        let from_toml = py.get_type::<Scene>().getattr("_from_state")?;
        let anywhere = s.files == ReferencedFiles::Anywhere;
        let args = (s.to_toml(), s.label.clone(), s.base_dir.clone(), anywhere).into_pyobject(py)?;
        PyTuple::new(py, [from_toml.into_any(), args.into_any()])
    }

    /// The scene `__reduce__` describes.
    #[staticmethod]
    fn _from_state(
        py: Python<'_>,
        text: String,
        name: &str,
        base_dir: Option<PathBuf>,
        allow_outside_files: bool,
    ) -> PyResult<Scene> {
        Scene::from_toml(py, text, name, base_dir, allow_outside_files)
    }

    /// The measured Cornell box (examples/cornell-box.toml), built into the library.
    #[staticmethod]
    fn cornell_box(py: Python<'_>) -> PyResult<Scene> {
        Scene::from_toml(
            py,
            radiosity::scene::CORNELL_BOX_TOML.to_string(),
            "cornell-box.toml",
            None,
            false,
        )
    }

    /// The scene as TOML text (the scene file format).
    fn to_toml(&self) -> String {
        if self.text.is_empty() {
            generated(&self.doc)
        } else {
            self.text.clone()
        }
    }

    /// Writes the scene as a TOML file (atomically: a temporary file, then renamed). The file
    /// it was read from may be written back; a mesh file of its objects, or a file one names,
    /// may not.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        if let Some(core) = &self.core {
            radiosity::io::inputs::check_scene_outputs(&[&path], None, core).map_err(|e| errors::to_py(py, e))?;
        }
        let text = self.to_toml();
        radiosity::io::write_atomic(&path, |w| w.write_all(text.as_bytes())).map_err(|e| errors::to_py(py, e))
    }

    /// The document as nested dicts, with the keys of the scene format.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        table_to_py(py, &self.doc)
    }

    /// The camera: `eye`, `look_at`, `fov` (vertical, degrees), `resolution` [width, height],
    /// and `up` (+y if not given).
    #[pyo3(signature = (eye, look_at, fov, resolution, up = None))]
    fn set_camera(
        &mut self,
        py: Python<'_>,
        eye: &Bound<'_, PyAny>,
        look_at: &Bound<'_, PyAny>,
        fov: &Bound<'_, PyAny>,
        resolution: &Bound<'_, PyAny>,
        up: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut t = Table::new();
        t.insert("eye".into(), to_toml("camera.eye", eye)?);
        t.insert("look_at".into(), to_toml("camera.look_at", look_at)?);
        if let Some(up) = opt("camera.up", up)? {
            t.insert("up".into(), up);
        }
        t.insert("fov".into(), to_toml("camera.fov", fov)?);
        t.insert("resolution".into(), to_toml("camera.resolution", resolution)?);
        self.mutate(py, |doc| {
            doc.insert("camera".into(), Value::Table(t));
            Ok(())
        })
    }

    /// A Lambertian material: `reflectance` ρ per band (a number or one per band), and at most
    /// one of `emission` (exitance E) and `radiance` (E = π L); `emissivity` ε in (0, 1] for
    /// `thermal` (a number, or one per band of `set_thermal(bands=...)`). Replaces a material of
    /// that name.
    #[pyo3(signature = (name, reflectance, emission = None, radiance = None, two_sided = None, emissivity = None))]
    fn add_material(
        &mut self,
        py: Python<'_>,
        name: String,
        reflectance: &Bound<'_, PyAny>,
        emission: Option<&Bound<'_, PyAny>>,
        radiance: Option<&Bound<'_, PyAny>>,
        two_sided: Option<&Bound<'_, PyAny>>,
        emissivity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let key = |k: &str| format!("materials.{name}.{k}");
        let mut t = Table::new();
        t.insert("reflectance".into(), to_toml(&key("reflectance"), reflectance)?);
        let optional = [
            ("emission", emission),
            ("radiance", radiance),
            ("two_sided", two_sided),
            ("emissivity", emissivity),
        ];
        for (k, v) in optional {
            if let Some(v) = opt(&key(k), v)? {
                t.insert(k.into(), v);
            }
        }
        self.mutate(py, |doc| {
            section_table(doc, "materials").insert(name, Value::Table(t));
            Ok(())
        })
    }

    /// An object of any type of the scene format: `type` ("polygon", "box", "mesh", ...), its
    /// `material`, and the keys of that type as keywords (`vertices=`, `min=`/`max=`/`inward=`,
    /// `file=`), with the common `name`, `transform` (dict of `scale`, `rotate` {`axis`,
    /// `degrees`}, `translate`) and `element_size`.
    #[pyo3(signature = (r#type, material, *, name = None, transform = None, element_size = None, **shape))]
    fn add_object(
        &mut self,
        py: Python<'_>,
        r#type: &str,
        material: &str,
        name: Option<&Bound<'_, PyAny>>,
        transform: Option<&Bound<'_, PyAny>>,
        element_size: Option<&Bound<'_, PyAny>>,
        shape: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let index = self
            .doc
            .get("objects")
            .and_then(|o| o.as_array())
            .map_or(0, |a| a.len());
        let key = |k: &str| format!("objects[{index}].{k}");
        let mut t = Table::new();
        if let Some(v) = opt(&key("name"), name)? {
            t.insert("name".into(), v);
        }
        t.insert("type".into(), Value::String(r#type.to_string()));
        t.insert("material".into(), Value::String(material.to_string()));
        for (k, v) in [("transform", transform), ("element_size", element_size)] {
            if let Some(v) = opt(&key(k), v)? {
                t.insert(k.into(), v);
            }
        }
        for (k, v) in kwargs_pairs(shape)? {
            if let Some(v) = opt(&key(&k), Some(&v))? {
                t.insert(k, v);
            }
        }
        self.mutate(py, |doc| {
            let objects = doc.entry("objects").or_insert_with(|| Value::Array(Vec::new()));
            if let Some(a) = objects.as_array_mut() {
                a.push(Value::Table(t));
            }
            Ok(())
        })
    }

    /// A planar polygon (`type = "polygon"`): vertices counter-clockwise seen from the front.
    #[pyo3(signature = (vertices, material, **kw))]
    fn add_polygon(
        &mut self,
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        material: &str,
        kw: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let kw = with_item(py, kw, &[("vertices", vertices)])?;
        self.add_object_kw(py, "polygon", material, &kw)
    }

    /// An axis-aligned box (`type = "box"`) from `min` to `max`; `inward` faces point in (a room).
    #[pyo3(signature = (min, max, material, **kw))]
    fn add_box(
        &mut self,
        py: Python<'_>,
        min: &Bound<'_, PyAny>,
        max: &Bound<'_, PyAny>,
        material: &str,
        kw: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let kw = with_item(py, kw, &[("min", min), ("max", max)])?;
        self.add_object_kw(py, "box", material, &kw)
    }

    /// A triangle mesh read from an OBJ `file` (`type = "mesh"`).
    #[pyo3(signature = (file, material, **kw))]
    fn add_mesh(
        &mut self,
        py: Python<'_>,
        file: &Bound<'_, PyAny>,
        material: &str,
        kw: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let kw = with_item(py, kw, &[("file", file)])?;
        self.add_object_kw(py, "mesh", material, &kw)
    }

    /// A luminaire from a photometric file (`[[luminaires]]`): `file` (.ies or .ldt; a relative
    /// path from the scene's folder), `position`, and as keywords `aim`, `rotation` (degrees),
    /// `flux_scale`, `name` and `opening`, the luminous opening in scene units (the file's if
    /// omitted): a dict `{"shape": "point"}`, `{"shape": "rectangle", "length": L, "width": W}`
    /// or `{"shape": "disk", "diameter": D}`, checked as the scene file's.
    #[pyo3(signature = (file, position, **kw))]
    fn add_luminaire(
        &mut self,
        py: Python<'_>,
        file: &Bound<'_, PyAny>,
        position: &Bound<'_, PyAny>,
        kw: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let kw = with_item(py, kw, &[("file", file), ("position", position)])?;
        self.push_table(py, "luminaires", Some(&kw))
    }

    /// A calculation grid (`[[grids]]`), by keywords: a work plane (`height`, `extent`) or a
    /// `surface` (an object's name), with `spacing`, `facing` and `name`.
    #[pyo3(signature = (**kw))]
    fn add_grid(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        self.push_table(py, "grids", kw)
    }

    /// The unit of every length: "mm", "cm", "m", "in" or "ft"; `None` removes it.
    #[pyo3(signature = (unit))]
    fn set_unit(&mut self, py: Python<'_>, unit: Option<&str>) -> PyResult<()> {
        let unit = unit.map(|u| Value::String(u.to_string()));
        self.mutate(py, |doc| {
            match unit {
                Some(u) => doc.insert("unit".into(), u),
                None => doc.remove("unit"),
            };
            Ok(())
        })
    }

    /// Keys of `[meshing]` (`element_size`, `tolerance`, `adaptive_levels`, `adaptive_threshold`, ...);
    /// `None` removes a key (its default applies).
    #[pyo3(signature = (**kw))]
    fn set_meshing(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        self.section_update(py, "meshing", kw)
    }

    /// Keys of `[form_factors]` (`method`, `visibility_rays`, `obstruction`, `seed`, ...).
    #[pyo3(signature = (**kw))]
    fn set_form_factors(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        self.section_update(py, "form_factors", kw)
    }

    /// Keys of `[solver]` (`method`, `tolerance`, `max_iterations`, `relaxation`, ...).
    #[pyo3(signature = (**kw))]
    fn set_solver(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        self.section_update(py, "solver", kw)
    }

    /// Keys of `[render]` (`mode`, `samples_per_pixel`, `exposure`, `tone_mapping`, ...).
    #[pyo3(signature = (**kw))]
    fn set_render(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        self.section_update(py, "render", kw)
    }

    /// Keys of `[thermal]` (`ambient_temperature`, `ambient_temperature_c`, `bands`).
    #[pyo3(signature = (**kw))]
    fn set_thermal(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        self.section_update(py, "thermal", kw)
    }

    /// The materials, by name, as dicts of their keys.
    #[getter]
    fn materials<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match self.doc.get("materials").and_then(|m| m.as_table()) {
            Some(t) => table_to_py(py, t),
            None => Ok(PyDict::new(py)),
        }
    }

    /// The names of the objects, in order (defaults such as `box3` filled in); empty until the
    /// scene has a camera.
    #[getter]
    fn object_names(&self) -> Vec<String> {
        self.core
            .as_ref()
            .map(|c| c.objects.iter().map(|o| o.name.clone()).collect())
            .unwrap_or_default()
    }

    /// Number of colour bands (every material has this many values); 0 until there is a camera.
    #[getter]
    fn bands(&self) -> usize {
        self.core.as_ref().map_or(0, |c| c.bands)
    }

    /// Whether the scene is complete (has a camera) and valid.
    #[getter]
    fn is_complete(&self) -> bool {
        self.core.is_some()
    }

    /// Builds, meshes, computes form factors and solves; the keywords override the scene's
    /// settings for this call (`method`: form factors, `solver`: solver method). `progress` is
    /// called as progress(stage, done, total). Ctrl-C raises KeyboardInterrupt. The scene is
    /// copied when the call starts: changing it meanwhile (from another thread or the progress
    /// callback) is allowed and changes the next solve, not this one.
    #[pyo3(signature = (method = None, solver = None, *, element_size = None, tolerance = None,
        max_iterations = None, relaxation = None, seed = None, progress = None))]
    fn solve(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        method: Option<&Bound<'_, PyAny>>,
        solver: Option<&Bound<'_, PyAny>>,
        element_size: Option<&Bound<'_, PyAny>>,
        tolerance: Option<&Bound<'_, PyAny>>,
        max_iterations: Option<&Bound<'_, PyAny>>,
        relaxation: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Solution> {
        // the borrow of the Scene ends here, before the long part
        let scene = slf.borrow().resolved(
            py,
            &[
                ("form_factors", "method", opt("method", method)?),
                ("solver", "method", opt("solver", solver)?),
                ("meshing", "element_size", opt("element_size", element_size)?),
                ("solver", "tolerance", opt("tolerance", tolerance)?),
                ("solver", "max_iterations", opt("max_iterations", max_iterations)?),
                ("solver", "relaxation", opt("relaxation", relaxation)?),
                ("form_factors", "seed", opt("seed", seed)?),
            ],
        )?;
        let source = slf.borrow().source.clone();
        let solved = progress::run(py, progress, |p| radiosity::pipeline::solve_scene(&scene, p))?;
        Ok(Solution::new(scene, solved, source))
    }

    /// Builds, meshes and computes form factors once, to solve with several solvers. The scene
    /// is copied when the call starts, as for `solve`.
    #[pyo3(signature = (method = None, *, element_size = None, seed = None, progress = None))]
    fn prepare(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        method: Option<&Bound<'_, PyAny>>,
        element_size: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Prepared> {
        let overrides = [
            ("form_factors", "method", opt("method", method)?),
            ("meshing", "element_size", opt("element_size", element_size)?),
            ("form_factors", "seed", opt("seed", seed)?),
        ];
        // copies of the Scene: the borrow ends before the long part
        let (scene, mut source) = {
            let this = slf.borrow();
            (this.resolved(py, &overrides)?, this.clone())
        };
        let prepared = progress::run(py, progress, |p| radiosity::pipeline::prepare(&scene, p))?;
        for (section, key, value) in overrides {
            if let Some(v) = value {
                set_key(&mut source.doc, section, key, v);
            }
        }
        source.core = Some(scene);
        Ok(Prepared { source, prepared })
    }

    /// A quick render for Jupyter: the whole pipeline at most 256 pixels wide or high, one
    /// sample per pixel. `None` while the scene has no camera.
    fn _repr_png_<'py>(slf: &Bound<'py, Self>, py: Python<'py>) -> PyResult<Option<Bound<'py, PyBytes>>> {
        let Some(mut scene) = slf.borrow().core.clone() else {
            return Ok(None);
        };
        let (w, h) = (scene.camera.width, scene.camera.height);
        let k = (PREVIEW_SIZE as f64 / w.max(h) as f64).min(1.0);
        let size = |x: u32| ((x as f64 * k).round() as u32).max(1);
        scene.camera.width = size(w);
        scene.camera.height = size(h);
        scene.render.samples_per_pixel = 1;
        let solved = progress::run(py, None, |p| radiosity::pipeline::solve_scene(&scene, p))?;
        let sol = Solution::new(scene, solved, None);
        sol.png(py, None, None, None, None).map(Some)
    }

    fn __repr__(&self) -> String {
        let count = |k: &str| {
            self.doc.get(k).map_or(0, |v| match v {
                Value::Array(a) => a.len(),
                Value::Table(t) => t.len(),
                _ => 0,
            })
        };
        format!(
            "Scene({}: {} objects, {} materials{})",
            self.label,
            count("objects"),
            count("materials"),
            if self.core.is_some() { "" } else { ", no camera yet" }
        )
    }
}

impl Scene {
    fn add_object_kw(&mut self, py: Python<'_>, kind: &str, material: &str, kw: &Bound<'_, PyDict>) -> PyResult<()> {
        let take = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
            let v = kw.get_item(k)?;
            if v.is_some() {
                kw.del_item(k)?;
            }
            Ok(v)
        };
        let name = take("name")?;
        let transform = take("transform")?;
        let element_size = take("element_size")?;
        self.add_object(
            py,
            kind,
            material,
            name.as_ref(),
            transform.as_ref(),
            element_size.as_ref(),
            Some(kw),
        )
    }

    /// Appends a table of the keywords `kw` to the list `section` (`[[luminaires]]`, `[[grids]]`).
    fn push_table(&mut self, py: Python<'_>, section: &str, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let index = self.doc.get(section).and_then(|o| o.as_array()).map_or(0, |a| a.len());
        let mut t = Table::new();
        for (k, v) in kwargs_pairs(kw)? {
            if let Some(v) = opt(&format!("{section}[{index}].{k}"), Some(&v))? {
                t.insert(k, v);
            }
        }
        self.mutate(py, |doc| {
            let list = doc.entry(section).or_insert_with(|| Value::Array(Vec::new()));
            if let Some(a) = list.as_array_mut() {
                a.push(Value::Table(t));
            }
            Ok(())
        })
    }

    /// The validated scene, or the core's error for a scene without camera.
    pub fn core(&self, py: Python<'_>) -> PyResult<CoreScene> {
        self.resolved(py, &[])
    }
}

/// `kw` (copied) with `items` added.
fn with_item<'py>(
    py: Python<'py>,
    kw: Option<&Bound<'py, PyDict>>,
    items: &[(&str, &Bound<'py, PyAny>)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = match kw {
        Some(k) => k.copy()?,
        None => PyDict::new(py),
    };
    for (k, v) in items {
        d.set_item(*k, *v)?;
    }
    Ok(d)
}

/// A scene up to its form factors (`Scene.prepare`): solve it with any solver, as often as
/// needed, without computing the form factors again.
#[pyclass(module = "radiosity", frozen)]
pub struct Prepared {
    source: Scene,
    prepared: radiosity::pipeline::Prepared,
}

#[pymethods]
impl Prepared {
    /// Solves with the scene's solver settings, or those given.
    #[pyo3(signature = (solver = None, *, tolerance = None, max_iterations = None, relaxation = None, progress = None))]
    fn solve(
        &self,
        py: Python<'_>,
        solver: Option<&Bound<'_, PyAny>>,
        tolerance: Option<&Bound<'_, PyAny>>,
        max_iterations: Option<&Bound<'_, PyAny>>,
        relaxation: Option<&Bound<'_, PyAny>>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Solution> {
        let scene = self.source.resolved(
            py,
            &[
                ("solver", "method", opt("solver", solver)?),
                ("solver", "tolerance", opt("tolerance", tolerance)?),
                ("solver", "max_iterations", opt("max_iterations", max_iterations)?),
                ("solver", "relaxation", opt("relaxation", relaxation)?),
            ],
        )?;
        let prepared = self.prepared.clone();
        let solved = progress::run(py, progress, |p| {
            radiosity::pipeline::solve_prepared(&scene, prepared, p, &mut radiosity::solve::NoObserver)
        })?;
        Ok(Solution::new(scene, solved, self.source.source.clone()))
    }

    /// Number of elements.
    #[getter]
    fn n_elements(&self) -> usize {
        self.prepared.elements.len()
    }

    /// Seconds spent building, meshing and computing form factors.
    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        solution::timings_dict(py, &self.prepared.timings)
    }

    fn __repr__(&self) -> String {
        format!(
            "Prepared({} elements, form factors in {:.3} s)",
            self.prepared.elements.len(),
            self.prepared.timings.form_factors
        )
    }
}
