//! Reading scene files: TOML text → [`SceneFile`] → validated [`Scene`], every error located.
//!
//! The text is read in three passes:
//!
//! 1. `toml::de::DeTable::parse` builds a document in which every key and value carries its byte
//!    span. TOML syntax errors come out of this pass with the span the parser gives.
//! 2. serde deserializes [`SceneFile`] (see `types.rs`) from the same text. Wrong types, missing
//!    keys and unknown keys come out with the span that `toml` attaches; the key path of that span
//!    is found by searching the spanned document, and serde's list of expected keys gives the
//!    "did you mean" hint.
//! 3. The values are validated. When a value is wrong, its span is looked up in the spanned
//!    document by its key path (`objects[3].vertices[2]`); for a value that was left out (a
//!    default), the span of the nearest enclosing table is used.

#![allow(clippy::result_large_err)] // SceneError carries the source text and span by design

use super::types::{
    Bands, CameraFile, MaterialFile, MeshMaterials, MeshingFile, ObjectFile, ObjectType, Scale, SceneFile,
    TransformFile,
};
use super::HierarchicalSettings;
use super::{
    AdaptiveSettings, Camera, FormFactorSettings, Material, Object, RenderSettings, Scene, Shape, SolverSettings,
};
use crate::error::SceneError;
use crate::geometry::polygon::{bounding_diagonal, planarity_deviation, unit_normal, vertex_mean, PLANARITY_TOLERANCE};
use crate::io::model::{self, Model, ModelFormat};
use glam::{DAffine3, DQuat, DVec3};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

mod solids;

/// Where users are sent for the meaning of every key.
const DOCS: &str = "docs/scene-format.md";

/// Reads and validates the scene file at `path`. Relative mesh paths are resolved against the
/// file's folder.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let label = path.display().to_string();
    if path.is_dir() {
        return Err(SceneError::file_level(
            label,
            "is a directory, not a scene file",
            Some("give the path of a .toml scene file".to_string()),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| {
        let hint = match e.kind() {
            std::io::ErrorKind::NotFound => {
                let cwd = std::env::current_dir()
                    .map(|d| format!(" (the current directory is {})", d.display()))
                    .unwrap_or_default();
                format!("check the path; a relative path is taken from the current directory{cwd}")
            }
            std::io::ErrorKind::PermissionDenied => "check the file's permissions: it must be readable".to_string(),
            _ => "check that the file exists and can be read".to_string(),
        };
        SceneError::file_level(label.clone(), format!("cannot read scene file: {e}"), Some(hint))
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        SceneError::file_level(
            label.clone(),
            format!(
                "scene file is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
            Some("scene files are TOML, which must be saved as UTF-8".to_string()),
        )
    })?;
    let base_dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    parse_str(&text, &label, Some(base_dir))
}

/// Parses and validates scene text. `file_label` names the text in errors; `base_dir` is the
/// folder that relative mesh paths are resolved against (the current directory if `None`).
pub fn parse_str(text: &str, file_label: &str, base_dir: Option<&Path>) -> Result<Scene, SceneError> {
    // Nested objects (csg operands) deserialize recursively through a large object type: parse on
    // a thread with a stack of its own so that deep nesting works from any caller's thread
    // (test and worker threads get 2 MiB).
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("scene-parser".into())
            .stack_size(PARSER_STACK)
            .spawn_scoped(s, || parse_on_this_thread(text, file_label, base_dir))
            .map(|h| h.join())
    })
    .unwrap_or_else(|_| Ok(parse_on_this_thread(text, file_label, base_dir)))
    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
}

/// Stack of the parser's thread.
const PARSER_STACK: usize = 64 << 20;

fn parse_on_this_thread(text: &str, file_label: &str, base_dir: Option<&Path>) -> Result<Scene, SceneError> {
    let doc = DeTable::parse(text).map_err(|e| syntax_error(text, file_label, &e))?;
    let cx = Cx {
        text,
        file: file_label,
        doc: &doc,
        base_dir,
        models: RefCell::new(Vec::new()),
    };
    cx.check_version()?;
    let file: SceneFile = toml::from_str(text).map_err(|e| cx.serde_error(&e))?;
    cx.check_finite()?;
    cx.validate(&file)
}

/// The JSON Schema of the scene format (version 1), pretty-printed; docs/scene.schema.json holds
/// exactly this text plus a newline.
pub fn json_schema() -> String {
    let schema = schemars::schema_for!(SceneFile);
    serde_json::to_string_pretty(&schema).expect("a JSON Schema always serializes")
}

// ---------------------------------------------------------------------------------------------
// Key paths

/// One step of a key path: a table key or an array index.
#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

impl From<&str> for Seg {
    fn from(k: &str) -> Self {
        Seg::Key(k.to_string())
    }
}

impl From<&String> for Seg {
    fn from(k: &String) -> Self {
        Seg::Key(k.clone())
    }
}

impl From<usize> for Seg {
    fn from(i: usize) -> Self {
        Seg::Index(i)
    }
}

macro_rules! path {
    ($($seg:expr),* $(,)?) => { [$(Seg::from($seg)),*] };
}

// The modeling kit's object types and curves (part A).
#[path = "load_generators.rs"]
mod generators;

/// `base` followed by `more`.
fn join(base: &[Seg], more: impl IntoIterator<Item = Seg>) -> Vec<Seg> {
    let mut p = base.to_vec();
    p.extend(more);
    p
}

/// `camera.fov`, `objects[3].vertices[0]`, `materials."my paint".reflectance`.
fn show_path(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                let bare = !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if bare {
                    s.push_str(k);
                } else {
                    s.push_str(&format!("{k:?}"));
                }
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// "`camera`", or "the top level of the file" for the empty path.
fn place(path: &[Seg]) -> String {
    if path.is_empty() {
        "the top level of the file".to_string()
    } else {
        format!("`{}`", show_path(path))
    }
}

// ---------------------------------------------------------------------------------------------
// The context: text, spanned document, and error construction

struct Cx<'a> {
    text: &'a str,
    file: &'a str,
    doc: &'a Spanned<DeTable<'a>>,
    base_dir: Option<&'a Path>,
    /// Models read for mesh objects, by object index: split into parts after validation.
    models: RefCell<Vec<(usize, Model)>>,
}

/// Where a key path leads in the spanned document.
struct Loc {
    /// Span of the value at the path, or of the deepest existing ancestor.
    span: Range<usize>,
    /// Span of the key of the value at the path (none for array elements).
    key: Option<Range<usize>>,
    /// Whether the whole path exists.
    found: bool,
}

fn table_get<'d, 'a>(t: &'d DeTable<'a>, key: &str) -> Option<(Range<usize>, &'d Spanned<DeValue<'a>>)> {
    t.iter()
        .find(|(k, _)| k.get_ref().as_ref() == key)
        .map(|(k, v)| (k.span(), v))
}

impl<'a> Cx<'a> {
    fn root_span(&self) -> Range<usize> {
        let s = self.doc.span();
        s.start..s.start
    }

    fn locate(&self, path: &[Seg]) -> Loc {
        let mut loc = Loc {
            span: self.root_span(),
            key: None,
            found: path.is_empty(),
        };
        let mut cur: Option<&Spanned<DeValue<'a>>> = None;
        for (i, seg) in path.iter().enumerate() {
            let next = match (cur, seg) {
                (None, Seg::Key(k)) => table_get(self.doc.get_ref(), k).map(|(ks, v)| (Some(ks), v)),
                (Some(v), Seg::Key(k)) => v
                    .get_ref()
                    .as_table()
                    .and_then(|t| table_get(t, k))
                    .map(|(ks, v)| (Some(ks), v)),
                (Some(v), Seg::Index(n)) => v.get_ref().as_array().and_then(|a| a.get(*n)).map(|v| (None, v)),
                (None, Seg::Index(_)) => None,
            };
            match next {
                Some((key, v)) => {
                    loc.span = v.span();
                    loc.key = key;
                    cur = Some(v);
                    loc.found = i + 1 == path.len();
                }
                None => return loc,
            }
        }
        loc
    }

    fn exists(&self, path: &[Seg]) -> bool {
        self.locate(path).found
    }

    fn error(&self, span: Range<usize>, message: impl Into<String>, hint: impl Into<String>) -> SceneError {
        SceneError::at_span(self.file, self.text, span, message, Some(hint.into()))
    }

    /// An error at the value at `path` (or its nearest existing ancestor).
    fn at(&self, path: &[Seg], message: impl Into<String>, hint: impl Into<String>) -> SceneError {
        self.error(self.locate(path).span, message, hint)
    }

    /// An error at the key of `path` (or the value, for array elements).
    fn at_key(&self, path: &[Seg], message: impl Into<String>, hint: impl Into<String>) -> SceneError {
        let loc = self.locate(path);
        let span = match (loc.found, loc.key) {
            (true, Some(k)) => k,
            _ => loc.span,
        };
        self.error(span, message, hint)
    }

    // -----------------------------------------------------------------------------------------
    // Pass 1½: version, before the keys are checked (another version may have other keys)

    fn check_version(&self) -> Result<(), SceneError> {
        let Some((_, v)) = table_get(self.doc.get_ref(), "version") else {
            return Ok(());
        };
        if let DeValue::Integer(i) = v.get_ref() {
            let value = i64::from_str_radix(i.as_str(), i.radix()).ok();
            if value != Some(1) {
                let shown = self.text.get(v.span()).unwrap_or("?");
                return Err(self.error(
                    v.span(),
                    format!("unsupported scene format version {shown}"),
                    "this program reads version 1 of the scene format: set `version = 1` or \
                     leave `version` out",
                ));
            }
        }
        Ok(())
    }

    // -----------------------------------------------------------------------------------------
    // Pass 2: serde errors

    /// The key path of the key or value whose span is exactly `target`, deepest first, and
    /// whether it is the key.
    fn find_span(&self, target: &Range<usize>) -> Option<(Vec<Seg>, bool)> {
        fn in_table(t: &DeTable<'_>, target: &Range<usize>, path: &mut Vec<Seg>) -> Option<(Vec<Seg>, bool)> {
            for (k, v) in t.iter() {
                path.push(Seg::Key(k.get_ref().to_string()));
                if k.span() == *target {
                    return Some((path.clone(), true));
                }
                if let Some(found) = in_value(v, target, path) {
                    return Some(found);
                }
                path.pop();
            }
            None
        }
        fn in_value(v: &Spanned<DeValue<'_>>, target: &Range<usize>, path: &mut Vec<Seg>) -> Option<(Vec<Seg>, bool)> {
            match v.get_ref() {
                DeValue::Table(t) => {
                    if let Some(found) = in_table(t, target, path) {
                        return Some(found);
                    }
                }
                DeValue::Array(a) => {
                    for (i, item) in a.iter().enumerate() {
                        path.push(Seg::Index(i));
                        if let Some(found) = in_value(item, target, path) {
                            return Some(found);
                        }
                        path.pop();
                    }
                }
                _ => {}
            }
            if v.span() == *target {
                Some((path.clone(), false))
            } else {
                None
            }
        }
        in_table(self.doc.get_ref(), target, &mut Vec::new())
    }

    fn serde_error(&self, e: &toml::de::Error) -> SceneError {
        let msg = e.message();
        let (path, _is_key) = e.span().and_then(|s| self.find_span(&s)).unwrap_or_default();
        let span = e.span().unwrap_or_else(|| self.root_span());
        let names = backticked(msg);
        let last_key = path.iter().rev().find_map(|s| match s {
            Seg::Key(k) => Some(k.as_str()),
            Seg::Index(_) => None,
        });
        let example_hint = |key: Option<&str>| match key.and_then(example) {
            Some(ex) => format!("for example `{} = {ex}`; see {DOCS}", key.unwrap_or_default()),
            None => format!("see {DOCS} for the type of every key"),
        };
        let table_hint = || {
            if path.first() == Some(&Seg::from("materials")) && path.len() == 2 {
                "each entry of `[materials]` is a material, e.g. `white = { reflectance = 0.7 }`; \
                 keys written after a `[table]` header belong to that table"
                    .to_string()
            } else {
                format!(
                    "this must be a table; keys written after a `[table]` header belong to that \
                     table, so put top-level keys before the first header; see {DOCS}"
                )
            }
        };

        if msg.starts_with("unknown field `") && !names.is_empty() {
            let unknown = names[0];
            let table = if path.is_empty() {
                &path[..]
            } else {
                &path[..path.len() - 1]
            };
            let allowed = &names[1..];
            let list = allowed.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
            let what = if table.is_empty() { "top-level key" } else { "key" };
            const TOP_LEVEL: [&str; 9] = [
                "version",
                "camera",
                "materials",
                "objects",
                "meshing",
                "form_factors",
                "solver",
                "hierarchical",
                "render",
            ];
            let hint = match closest(unknown, allowed.iter().copied()) {
                None if !table.is_empty() && TOP_LEVEL.contains(&unknown) => format!(
                    "`{unknown}` is a top-level key, but keys written after a `[table]` header \
                     belong to that table: move it before the first header (or write \
                     `[{unknown}]` / `[[{unknown}]]` as a header of its own)"
                ),
                Some(c) => format!("did you mean `{c}`? The keys allowed in {} are {list}", place(table)),
                None if allowed.is_empty() => format!("{} takes no keys", place(table)),
                None => format!("the keys allowed in {} are {list}", place(table)),
            };
            return self.error(span, format!("unknown {what} `{unknown}` in {}", place(table)), hint);
        }
        if msg.starts_with("unknown variant `") && !names.is_empty() {
            let unknown = names[0];
            let allowed = &names[1..];
            let list = allowed.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
            let hint = match closest(unknown, allowed.iter().copied()) {
                Some(c) => format!("did you mean `{c}`? The possible values are {list}"),
                None => format!("the possible values are {list}"),
            };
            return self.error(span, format!("unknown value \"{unknown}\" for {}", place(&path)), hint);
        }
        if msg.starts_with("missing field `") && !names.is_empty() {
            let key = names[0];
            let hint = if path.is_empty() && key == "camera" {
                "add a `[camera]` table with `eye`, `look_at`, `fov` and `resolution`".to_string()
            } else {
                match example(key) {
                    Some(ex) => format!("add `{key} = {ex}` to {}; see {DOCS}", place(&path)),
                    None => format!("add `{key}` to {}; see {DOCS}", place(&path)),
                }
            };
            let message = if path.is_empty() && key == "camera" {
                "missing required table `[camera]`".to_string()
            } else {
                format!("missing required key `{key}` in {}", place(&path))
            };
            return self.error(span, message, hint);
        }
        if let Some(rest) = msg.strip_prefix("invalid type: ") {
            let (found, expected) = split_expected(rest);
            let expected = friendly_expected(expected);
            let hint = if expected == "a table" {
                table_hint()
            } else if path == [Seg::from("objects")] {
                "write each object under its own `[[objects]]` header (double brackets), or as \
                 `objects = [{ type = \"polygon\", … }, …]`"
                    .to_string()
            } else {
                example_hint(last_key)
            };
            return self.error(
                span,
                format!(
                    "wrong type for {}: found {}, expected {expected}",
                    place(&path),
                    friendly_found(found),
                ),
                hint,
            );
        }
        if msg == "wanted string or table" {
            // toml's message for an enum given something other than a name
            return self.error(
                span,
                format!("wrong type for {}: expected a name in quotes", place(&path)),
                example_hint(last_key),
            );
        }
        if let Some(rest) = msg.strip_prefix("invalid value: ") {
            let (found, expected) = split_expected(rest);
            return self.error(
                span,
                format!(
                    "invalid value for {}: found {}, expected {}",
                    place(&path),
                    friendly_found(found),
                    friendly_expected(expected)
                ),
                example_hint(last_key),
            );
        }
        if let Some(rest) = msg.strip_prefix("invalid length ") {
            let (found, expected) = split_expected(rest);
            return self.error(
                span,
                format!(
                    "wrong number of values in {}: found {found}, expected {}",
                    place(&path),
                    friendly_expected(expected)
                ),
                example_hint(last_key),
            );
        }
        let message = if path.is_empty() {
            msg.to_string()
        } else {
            format!("{}: {msg}", place(&path))
        };
        self.error(span, message, example_hint(last_key))
    }

    // -----------------------------------------------------------------------------------------
    // Non-finite numbers anywhere

    fn check_finite(&self) -> Result<(), SceneError> {
        fn walk(v: &Spanned<DeValue<'_>>, path: &mut Vec<Seg>, bad: &mut Option<(Vec<Seg>, Range<usize>)>) {
            if bad.is_some() {
                return;
            }
            match v.get_ref() {
                DeValue::Float(f) => {
                    let ok = f.as_str().parse::<f64>().map(f64::is_finite).unwrap_or(false);
                    if !ok {
                        *bad = Some((path.clone(), v.span()));
                    }
                }
                DeValue::Array(a) => {
                    for (i, item) in a.iter().enumerate() {
                        path.push(Seg::Index(i));
                        walk(item, path, bad);
                        path.pop();
                    }
                }
                DeValue::Table(t) => walk_table(t, path, bad),
                _ => {}
            }
        }
        fn walk_table(t: &DeTable<'_>, path: &mut Vec<Seg>, bad: &mut Option<(Vec<Seg>, Range<usize>)>) {
            for (k, v) in t.iter() {
                path.push(Seg::Key(k.get_ref().to_string()));
                walk(v, path, bad);
                path.pop();
            }
        }
        let mut bad = None;
        walk_table(self.doc.get_ref(), &mut Vec::new(), &mut bad);
        match bad {
            None => Ok(()),
            Some((path, span)) => {
                let raw = self.text.get(span.clone()).unwrap_or("?").to_string();
                Err(self.error(
                    span,
                    format!("{} is not a finite number: `{raw}`", place(&path)),
                    "numbers in a scene must be finite: `inf` and `nan` are not allowed, nor \
                     values beyond ±1.8e308",
                ))
            }
        }
    }

    // -----------------------------------------------------------------------------------------
    // Pass 3: validation

    fn validate(&self, f: &SceneFile) -> Result<Scene, SceneError> {
        let camera = self.camera(&f.camera)?;
        let (mut bands, mut materials) = self.materials(&f.materials)?;
        let names: Vec<&str> = f.materials.keys().map(String::as_str).collect();
        let mut objects = f
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| self.object(i, o, &names, &f.meshing))
            .collect::<Result<Vec<_>, _>>()?;
        self.split_meshes(f, &mut objects, &mut materials, &mut bands)?;
        let element_size = match f.meshing.element_size {
            Some(s) => Some(self.element_size(&path!["meshing", "element_size"], s)?),
            None => None,
        };

        let defaults = FormFactorSettings::default();
        let ff = &f.form_factors;
        let form_factors = FormFactorSettings {
            method: ff.method.unwrap_or(defaults.method),
            visibility_rays: self
                .at_least_one(
                    &path!["form_factors", "visibility_rays"],
                    ff.visibility_rays.map(u64::from),
                    "the number of shadow rays per element pair; 16 if omitted",
                )?
                .map_or(defaults.visibility_rays, |v| v as u32),
            obstruction: ff.obstruction.unwrap_or(defaults.obstruction),
            hemicube_resolution: match ff.hemicube_resolution {
                Some(r) if !(2..=8192).contains(&r) || !r.is_multiple_of(2) => {
                    return Err(self.at(
                        &path!["form_factors", "hemicube_resolution"],
                        format!("`form_factors.hemicube_resolution` = {r} must be an even number from 2 to 8192"),
                        "pixels along the hemicube's top face (the side faces are half as tall); 128 if omitted",
                    ))
                }
                Some(r) => r,
                None => defaults.hemicube_resolution,
            },
            hemicube_rotate: ff.hemicube_rotate.unwrap_or(defaults.hemicube_rotate),
            hemisphere_rays: self
                .at_least_one(
                    &path!["form_factors", "hemisphere_rays"],
                    ff.hemisphere_rays.map(u64::from),
                    "rays per element for the hemisphere method; 1024 if omitted",
                )?
                .map_or(defaults.hemisphere_rays, |v| v as u32),
            monte_carlo_samples: self
                .at_least_one(
                    &path!["form_factors", "monte_carlo_samples"],
                    ff.monte_carlo_samples.map(u64::from),
                    "point pairs per element pair for the monte-carlo method; 64 if omitted",
                )?
                .map_or(defaults.monte_carlo_samples, |v| v as u32),
            quadrature: defaults.quadrature,
            seed: ff.seed.unwrap_or(defaults.seed),
        };

        let defaults = SolverSettings::default();
        let s = &f.solver;
        if let Some(t) = s.tolerance {
            if t.is_nan() || t <= 0.0 {
                return Err(self.at(
                    &path!["solver", "tolerance"],
                    format!("solver `tolerance` must be positive, not {t}"),
                    "the iteration stops when the residual falls below `tolerance`; e.g. 1e-6 \
                     (the default)",
                ));
            }
        }
        let max_iterations = self.at_least_one(
            &path!["solver", "max_iterations"],
            s.max_iterations,
            "the iteration cap; leave it out for the method's own default",
        )?;
        let memory_budget_mib = self.at_least_one(
            &path!["solver", "memory_budget_mib"],
            s.memory_budget_mib,
            "the memory the direct solver may use, in MiB; 2048 if omitted",
        )?;
        if let Some(w) = s.relaxation {
            if !(w > 0.0 && w < 2.0) {
                return Err(self.at(
                    &path!["solver", "relaxation"],
                    format!("solver `relaxation` = {w} is outside (0, 2)"),
                    "over-relaxation converges only for 0 < ω < 2; 1 is the plain method, 1.1–1.3 is often faster",
                ));
            }
        }
        let solver = SolverSettings {
            relaxation: s.relaxation.unwrap_or(defaults.relaxation),
            method: s.method.unwrap_or(defaults.method),
            tolerance: s.tolerance.unwrap_or(defaults.tolerance),
            max_iterations: max_iterations.or(defaults.max_iterations),
            memory_budget_mib: memory_budget_mib.unwrap_or(defaults.memory_budget_mib),
        };

        let defaults = HierarchicalSettings::default();
        let h = &f.hierarchical;
        for (key, v) in [("tolerance", h.tolerance), ("root_size", h.root_size)] {
            if let Some(v) = v {
                if !(v > 0.0 && v.is_finite()) {
                    return Err(self.at(
                        &path!["hierarchical", key],
                        format!("hierarchical `{key}` must be a positive number, not {v}"),
                        if key == "tolerance" {
                            "the largest error one link may bring to its receiver, relative to its radiosity; e.g. 0.05 (the default)"
                        } else {
                            "the largest edge of a root patch, in scene units; leave it out for 8 × the element size"
                        },
                    ));
                }
            }
        }
        let hierarchical = HierarchicalSettings {
            tolerance: h.tolerance.unwrap_or(defaults.tolerance),
            root_size: h.root_size.or(defaults.root_size),
            visibility_rays: self
                .at_least_one(
                    &path!["hierarchical", "visibility_rays"],
                    h.visibility_rays.map(u64::from),
                    &format!("visibility rays per link; {} if omitted", defaults.visibility_rays),
                )?
                .map_or(defaults.visibility_rays, |v| v as u32),
            refinements: self
                .at_least_one(
                    &path!["hierarchical", "refinements"],
                    h.refinements.map(u64::from),
                    &format!("refinement passes; {} if omitted", defaults.refinements),
                )?
                .map_or(defaults.refinements, |v| v as u32),
        };

        let defaults = AdaptiveSettings::default();
        let adaptive = AdaptiveSettings {
            levels: match f.meshing.adaptive_levels {
                Some(l) if l > 6 => {
                    return Err(self.at(
                        &path!["meshing", "adaptive_levels"],
                        format!("`meshing.adaptive_levels` = {l} is more than 6"),
                        "each level can quadruple the marked elements; 1–3 is usual",
                    ))
                }
                Some(l) => l,
                None => defaults.levels,
            },
            threshold: match f.meshing.adaptive_threshold {
                Some(t) if !(t > 0.0 && t.is_finite()) => {
                    return Err(self.at(
                        &path!["meshing", "adaptive_threshold"],
                        format!("`meshing.adaptive_threshold` must be a positive number, not {t}"),
                        "the relative change across an element that gets it cut, e.g. 0.1 (the default)",
                    ))
                }
                Some(t) => t,
                None => defaults.threshold,
            },
        };

        let defaults = RenderSettings::default();
        let r = &f.render;
        let render = RenderSettings {
            mode: r.mode.unwrap_or(defaults.mode),
            samples_per_pixel: self
                .at_least_one(
                    &path!["render", "samples_per_pixel"],
                    r.samples_per_pixel.map(u64::from),
                    "camera rays per pixel; 4 if omitted",
                )?
                .map_or(defaults.samples_per_pixel, |v| v as u32),
            exposure: r.exposure.unwrap_or(defaults.exposure),
            tone_mapping: r.tone_mapping.unwrap_or(defaults.tone_mapping),
            gather_rays: self
                .at_least_one(
                    &path!["render", "gather_rays"],
                    r.gather_rays.map(u64::from),
                    "hemisphere rays per camera sample in gather mode; 16 if omitted",
                )?
                .map_or(defaults.gather_rays, |v| v as u32),
        };

        Ok(Scene {
            camera,
            bands,
            materials,
            objects,
            element_size,
            form_factors,
            solver,
            hierarchical,
            adaptive,
            render,
        })
    }

    /// A count that must be at least 1 when given.
    fn at_least_one(&self, path: &[Seg], value: Option<u64>, meaning: &str) -> Result<Option<u64>, SceneError> {
        match value {
            Some(0) => Err(self.at(path, format!("{} must be at least 1", place(path)), meaning.to_string())),
            v => Ok(v),
        }
    }

    fn element_size(&self, path: &[Seg], size: f64) -> Result<f64, SceneError> {
        if size > 0.0 && size.is_finite() {
            Ok(size)
        } else {
            Err(self.at(
                path,
                format!("{} must be a positive length, not {size}", place(path)),
                "`element_size` is the largest element edge in scene units (e.g. 0.1 for a \
                 room measured in metres); leave it out for 1/20 of the scene's size",
            ))
        }
    }

    fn camera(&self, c: &CameraFile) -> Result<Camera, SceneError> {
        let base = path!["camera"];
        if !(c.fov > 0.0 && c.fov < 180.0) {
            return Err(self.at(
                &join(&base, path!["fov"]),
                format!("camera `fov` = {} is outside (0, 180)", c.fov),
                "`fov` is the vertical field of view in degrees, greater than 0 and less than \
                 180; e.g. 45",
            ));
        }
        for (i, (&r, what)) in c.resolution.iter().zip(["width", "height"]).enumerate() {
            if r == 0 {
                return Err(self.at(
                    &join(&base, path!["resolution", i]),
                    format!("camera `resolution` has a zero {what}"),
                    "`resolution` is the image size in pixels, [width, height], each at least \
                     1; e.g. [512, 512]",
                ));
            }
        }
        let eye = DVec3::from_array(c.eye);
        let look_at = DVec3::from_array(c.look_at);
        let up = DVec3::from_array(c.up);
        let dir = look_at - eye;
        if dir.length_squared() == 0.0 {
            return Err(self.at(
                &join(&base, path!["look_at"]),
                format!("camera `look_at` {} is the same point as `eye`", show_vec(look_at)),
                "`look_at` is a point the camera looks at, so it must differ from `eye`",
            ));
        }
        let up_path = join(&base, path!["up"]);
        let given = self.exists(&up_path);
        let parallel = up.length_squared() == 0.0 || dir.normalize().cross(up.normalize()).length() < 1e-9;
        if parallel {
            let message = if up.length_squared() == 0.0 {
                "camera `up` is the zero vector".to_string()
            } else {
                format!(
                    "camera `up` {} is parallel to the view direction (look_at − eye = {})",
                    show_vec(up),
                    show_vec(dir)
                )
            };
            let hint = if given {
                "choose an `up` that is not along the line of sight, e.g. [0, 0, 1] when looking \
                 straight along the y axis"
            } else {
                "`up` defaults to [0, 1, 0], which is along the line of sight here: add an `up` \
                 that is not, e.g. `up = [0, 0, 1]`"
            };
            return Err(self.at(&up_path, message, hint));
        }
        Ok(Camera {
            eye,
            look_at,
            up,
            fov_y_deg: c.fov,
            width: c.resolution[0],
            height: c.resolution[1],
        })
    }

    fn materials(&self, m: &BTreeMap<String, MaterialFile>) -> Result<(usize, Vec<Material>), SceneError> {
        fn lists(mat: &MaterialFile) -> [(&'static str, Option<&Bands>); 3] {
            [
                ("reflectance", Some(&mat.reflectance)),
                ("emission", mat.emission.as_ref()),
                ("radiance", mat.radiance.as_ref()),
            ]
        }
        // The scene's band count: the longest list (a single number broadcasts).
        let mut bands = 1;
        let mut longest: Option<Vec<Seg>> = None;
        for (name, mat) in m {
            for (key, b) in lists(mat) {
                if let Some(Bands::PerBand(v)) = b {
                    let p = path!["materials", name, key];
                    if v.is_empty() {
                        return Err(self.at(
                            &p,
                            format!("`{key}` of material `{name}` is an empty list"),
                            "give one number per colour band, e.g. [0.7, 0.7, 0.7], or a single \
                             number for the same value in every band",
                        ));
                    }
                    if v.len() > bands {
                        bands = v.len();
                        longest = Some(p.to_vec());
                    }
                }
            }
        }
        for (name, mat) in m {
            for (key, b) in lists(mat) {
                if let Some(Bands::PerBand(v)) = b {
                    if v.len() != bands {
                        let other = longest.as_deref().map(show_path).unwrap_or_default();
                        return Err(self.at(
                            &path!["materials", name, key],
                            format!(
                                "`{key}` of material `{name}` has {} value{}, but the scene has \
                                 {bands} bands (`{other}` has {bands})",
                                v.len(),
                                if v.len() == 1 { "" } else { "s" }
                            ),
                            "every per-band list in the scene must have the same length; a \
                             single number stands for the same value in every band",
                        ));
                    }
                }
            }
        }

        let mut out = Vec::with_capacity(m.len());
        for (name, mat) in m {
            let base = path!["materials", name];
            let reflectance = self.bands(&base, "reflectance", &mat.reflectance, bands, |v| {
                (0.0..1.0).contains(&v)
            });
            let reflectance = reflectance.map_err(|(p, v, band)| {
                self.at(
                    &p,
                    format!("reflectance {v} of material `{name}`{band} is outside [0, 1)"),
                    "a reflectance is the fraction of light a surface reflects: use a value from \
                     0 up to but not including 1 (e.g. 0.8); 1 or more would create energy",
                )
            })?;
            if mat.emission.is_some() && mat.radiance.is_some() {
                return Err(self.at_key(
                    &join(&base, path!["radiance"]),
                    format!("material `{name}` gives both `emission` and `radiance`"),
                    "give only one of them: `emission` is the radiant exitance E, `radiance` the \
                     radiance L, and E = π·L",
                ));
            }
            let non_negative = |key: &str, b: &Bands| {
                self.bands(&base, key, b, bands, |v| v >= 0.0).map_err(|(p, v, band)| {
                    self.at(
                        &p,
                        format!("{key} {v} of material `{name}`{band} is negative"),
                        format!(
                            "`{key}` must be 0 or more in every band; leave it out for a \
                             surface that does not emit"
                        ),
                    )
                })
            };
            let emission = match (&mat.emission, &mat.radiance) {
                (Some(e), _) => non_negative("emission", e)?,
                (None, Some(r)) => non_negative("radiance", r)?
                    .into_iter()
                    .map(|l| std::f64::consts::PI * l)
                    .collect(),
                (None, None) => vec![0.0; bands],
            };
            out.push(Material {
                name: name.clone(),
                reflectance,
                emission,
                two_sided: mat.two_sided,
            });
        }
        Ok((bands, out))
    }

    /// Expands `b` to `bands` values, checking each with `ok`; on failure, the path of the bad
    /// value, the value, and " (band i)" for a list.
    #[allow(clippy::type_complexity)]
    fn bands(
        &self,
        base: &[Seg],
        key: &str,
        b: &Bands,
        bands: usize,
        ok: impl Fn(f64) -> bool,
    ) -> Result<Vec<f64>, (Vec<Seg>, f64, String)> {
        let p = join(base, path![key]);
        match b {
            Bands::Uniform(v) => {
                if ok(*v) {
                    Ok(vec![*v; bands])
                } else {
                    Err((p, *v, String::new()))
                }
            }
            Bands::PerBand(vs) => {
                for (i, v) in vs.iter().enumerate() {
                    if !ok(*v) {
                        return Err((join(&p, path![i]), *v, format!(" (band {i})")));
                    }
                }
                Ok(vs.clone())
            }
        }
    }

    fn object(
        &self,
        index: usize,
        o: &ObjectFile,
        materials: &[&str],
        meshing: &MeshingFile,
    ) -> Result<Object, SceneError> {
        let base = path!["objects", index];
        let name = o.name.clone().unwrap_or_else(|| format!("{}{index}", o.kind.as_str()));
        self.object_at(&base, name, o, materials, None, Some(index), meshing)
    }

    /// An object at `base`: a top-level one (`parent` None) or an operand of the csg object
    /// `parent` = (name, material).
    fn object_at(
        &self,
        base: &[Seg],
        name: String,
        o: &ObjectFile,
        materials: &[&str],
        parent: Option<(&str, usize)>,
        index: Option<usize>,
        meshing: &MeshingFile,
    ) -> Result<Object, SceneError> {
        let base = base.to_vec();
        let kind = o.kind.as_str();

        let material = match (&o.material, parent) {
            (Some(_), Some((csg, _))) => {
                return Err(self.at_key(
                    &join(&base, path!["material"]),
                    format!("operand `{name}` of csg `{csg}` names a material"),
                    "the operands of a csg take the material of the csg object: remove `material` \
                     here and set it on the csg",
                ))
            }
            (None, Some((_, m))) => m,
            (None, None) => {
                return Err(self.at(
                    &base,
                    format!("missing required key `material` in {}", place(&base)),
                    format!(
                        "add `material = {}` to {}; see {DOCS}",
                        example("material").unwrap_or("…"),
                        place(&base)
                    ),
                ))
            }
            (Some(wanted), None) => self.material_index(&base, &name, wanted, materials)?,
        };
        if let (Some(_), Some((csg, _))) = (o.element_size, parent) {
            return Err(self.at_key(
                &join(&base, path!["element_size"]),
                format!("operand `{name}` of csg `{csg}` sets `element_size`"),
                "the result of a csg is meshed as one object: set `element_size` on the csg",
            ));
        }

        // Shape keys that belong to another type, then the required ones.
        let present = o.present_shape_keys();
        for &key in &present {
            if !o.kind.shape_keys().contains(&key) {
                let owners: Vec<&str> = ObjectType::ALL
                    .iter()
                    .filter(|t| t.shape_keys().contains(&key))
                    .map(|t| t.as_str())
                    .collect();
                return Err(self.at_key(
                    &join(&base, path![key]),
                    format!("`{key}` is not a key of a {kind} object (object `{name}`)"),
                    format!(
                        "a {kind} takes {}, besides `name`, `material`, `transform` and \
                         `element_size`; `{key}` belongs to type = \"{}\"",
                        o.kind
                            .shape_keys()
                            .iter()
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(", "),
                        owners.join("\" or \"")
                    ),
                ));
            }
        }
        for &key in o.kind.required_keys() {
            if !present.contains(&key) {
                return Err(self.at(
                    &base,
                    format!("object `{name}` (type = \"{kind}\") has no `{key}`"),
                    format!(
                        "a {kind} needs `{key}`, e.g. `{key} = {}`; see {DOCS}",
                        example(key).unwrap_or("…")
                    ),
                ));
            }
        }

        let shape = match o.kind {
            ObjectType::Polygon => self.polygon(&base, &name, o.vertices.as_deref().unwrap_or_default())?,
            ObjectType::Box => {
                let min = DVec3::from_array(o.min.unwrap_or_default());
                let max = DVec3::from_array(o.max.unwrap_or_default());
                for (axis, label) in ["x", "y", "z"].iter().enumerate() {
                    if min[axis] >= max[axis] || min[axis].is_nan() || max[axis].is_nan() {
                        return Err(self.at(
                            &join(&base, path!["max", axis]),
                            format!(
                                "box `{name}`: min.{label} = {} is not less than max.{label} = {}",
                                min[axis], max[axis]
                            ),
                            "`min` is the lowest corner and `max` the highest, and the box \
                             must have a positive size on every axis; swap the values on that \
                             axis",
                        ));
                    }
                }
                Shape::Box {
                    min,
                    max,
                    inward: o.inward.unwrap_or(false),
                }
            }
            ObjectType::Mesh => self.mesh(index, &base, &name, o.file.as_deref().unwrap_or_default())?,
            ObjectType::Implicit => self.implicit(&base, &name, o)?,
            ObjectType::Csg => self.csg(&base, &name, o, materials, material, meshing)?,
            _ => self.generator(&base, &name, o, meshing)?,
        };

        let transform = self.transform(&base, &name, o.transform.as_ref())?;
        let element_size = match o.element_size {
            Some(s) => Some(self.element_size(&join(&base, path!["element_size"]), s)?),
            None => None,
        };
        Ok(Object {
            name,
            material,
            shape,
            transform,
            element_size,
        })
    }

    fn material_index(&self, base: &[Seg], name: &str, wanted: &str, materials: &[&str]) -> Result<usize, SceneError> {
        match materials.iter().position(|m| *m == wanted) {
            Some(k) => Ok(k),
            None => {
                let list = materials
                    .iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let hint = match closest(wanted, materials.iter().copied()) {
                    Some(c) => format!("did you mean `{c}`? The materials defined are {list}"),
                    None if materials.is_empty() => "no materials are defined: add a \
                        `[materials]` table, e.g. `white = { reflectance = 0.7 }`"
                        .to_string(),
                    None => format!("the materials defined are {list}"),
                };
                Err(self.at(
                    &join(base, path!["material"]),
                    format!("object `{name}` uses the unknown material `{wanted}`"),
                    hint,
                ))
            }
        }
    }

    fn polygon(&self, base: &[Seg], name: &str, vertices: &[[f64; 3]]) -> Result<Shape, SceneError> {
        let vp = join(base, path!["vertices"]);
        let verts: Vec<DVec3> = vertices.iter().map(|v| DVec3::from_array(*v)).collect();
        if verts.len() < 3 {
            return Err(self.at(
                &vp,
                format!(
                    "polygon `{name}` has {} vertices; a polygon needs at least 3",
                    verts.len()
                ),
                "list the corners in order, counter-clockwise seen from the front, e.g. \
                 vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]",
            ));
        }
        let Some(normal) = unit_normal(&verts) else {
            return Err(self.at(
                &vp,
                format!("polygon `{name}` has zero area: its vertices coincide or lie on one line"),
                "check for repeated or collinear corners; a polygon needs three corners that \
                 are not on one line",
            ));
        };
        // Slightly bent polygons (as measured data often is; the Cornell box's left wall is
        // 0.8 mm off) are kept as given and meshed as bilinear patches; more: an error.
        let deviation = planarity_deviation(&verts);
        let diagonal = bounding_diagonal(&verts);
        let limit = PLANARITY_TOLERANCE * diagonal + 1e-12;
        let mean = vertex_mean(&verts);
        if deviation > limit {
            let worst = verts
                .iter()
                .map(|v| (*v - mean).dot(normal).abs())
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |best, (i, d)| {
                        if d > best.1 {
                            (i, d)
                        } else {
                            best
                        }
                    },
                )
                .0;
            return Err(self.at(
                &join(&vp, path![worst]),
                format!(
                    "polygon `{name}` is not planar: vertex {worst} lies {} from the mean plane \
                     of its vertices (tolerance {}, 0.25% of the polygon's size)",
                    sig(deviation),
                    sig(limit)
                ),
                "move the vertices into one plane, or split the polygon into triangles or \
                 other planar polygons",
            ));
        }
        Ok(Shape::Polygon { vertices: verts })
    }

    fn transform(&self, base: &[Seg], name: &str, t: Option<&TransformFile>) -> Result<DAffine3, SceneError> {
        let Some(t) = t else {
            return Ok(DAffine3::IDENTITY);
        };
        let tp = join(base, path!["transform"]);
        let zero_scale = |p: Vec<Seg>| {
            self.at(
                &p,
                format!("object `{name}` has a zero scale factor"),
                "a scale of 0 flattens the object to nothing; use a non-zero factor (1 for no \
                 scaling)",
            )
        };
        let scale = match &t.scale {
            None => DVec3::ONE,
            Some(Scale::Uniform(s)) => {
                if *s == 0.0 {
                    return Err(zero_scale(join(&tp, path!["scale"])));
                }
                DVec3::splat(*s)
            }
            Some(Scale::PerAxis(a)) => {
                if let Some(i) = a.iter().position(|s| *s == 0.0) {
                    return Err(zero_scale(join(&tp, path!["scale", i])));
                }
                DVec3::from_array(*a)
            }
        };
        let rotation = match &t.rotate {
            None => DQuat::IDENTITY,
            Some(r) => {
                let axis = DVec3::from_array(r.axis);
                let len = axis.length();
                if !(len > 0.0 && len.is_finite()) {
                    return Err(self.at(
                        &join(&tp, path!["rotate", "axis"]),
                        format!("object `{name}` has a zero rotation axis"),
                        "`axis` is the direction of the rotation axis (any length but 0), e.g. \
                         [0, 1, 0] to turn about the vertical",
                    ));
                }
                DQuat::from_axis_angle(axis / len, r.degrees.to_radians())
            }
        };
        let translation = t.translate.map_or(DVec3::ZERO, DVec3::from_array);
        Ok(DAffine3::from_scale_rotation_translation(scale, rotation, translation))
    }

    /// A mesh object's shape; `index` is the top-level object's (None for a csg operand, which is
    /// never split into parts).
    fn mesh(&self, index: Option<usize>, base: &[Seg], name: &str, file: &str) -> Result<Shape, SceneError> {
        let fp = join(base, path!["file"]);
        let rel = Path::new(file);
        let resolved: PathBuf = match self.base_dir {
            Some(dir) if rel.is_relative() => dir.join(rel),
            _ => rel.to_path_buf(),
        };
        let shown = resolved.display().to_string();
        let relative_hint = || match self.base_dir {
            Some(dir) => format!(
                "a relative mesh path is taken from the scene file's folder ({})",
                dir.display()
            ),
            None => "a relative mesh path is taken from the current directory".to_string(),
        };
        let Some(format) = ModelFormat::from_path(&resolved) else {
            return Err(self.at(
                &fp,
                format!("mesh file `{shown}` of object `{name}` is not a model format this reads"),
                "give a .obj, .gltf, .glb, .ply or .stl file",
            ));
        };
        if resolved.is_dir() {
            return Err(self.at(
                &fp,
                format!("mesh file `{shown}` of object `{name}` is a directory"),
                "give the path of a .obj, .gltf, .glb, .ply or .stl file",
            ));
        }
        let bytes = std::fs::read(&resolved).map_err(|e| {
            let hint = match e.kind() {
                std::io::ErrorKind::NotFound => relative_hint(),
                _ => "check that the file exists and can be read".to_string(),
            };
            self.at(
                &fp,
                format!("cannot read mesh file `{shown}` of object `{name}`: {e}"),
                hint,
            )
        })?;
        let folder = resolved.parent().unwrap_or(Path::new("."));
        let model = model::read_model_bytes(&bytes, format, &resolved, folder).map_err(|e| {
            let detail = match e {
                crate::Error::Io { message, .. } => message,
                other => other.to_string(),
            };
            let hint = match format {
                ModelFormat::Obj => {
                    "the file must be a Wavefront OBJ: `v x y z` vertex lines and `f i j k …` face lines \
                     with 1-based vertex indices (negative: counted back from the last vertex)"
                }
                ModelFormat::Gltf | ModelFormat::Glb => {
                    "the file must be glTF 2.0 with triangle meshes; check it with the Khronos glTF validator"
                }
                ModelFormat::Ply => {
                    "the file must be a PLY with `vertex` (x, y, z) and `face` (vertex_indices) elements"
                }
                ModelFormat::Stl => "the file must be an ASCII or binary STL",
            };
            self.at(&fp, format!("mesh file `{shown}` (object `{name}`): {detail}"), hint)
        })?;
        // all parts in one mesh; `split_meshes` splits them into objects when there are several
        let mut positions: Vec<DVec3> = Vec::new();
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        for part in &model.parts {
            let Ok(offset) = u32::try_from(positions.len()) else {
                return Err(self.at(
                    &fp,
                    format!("mesh file `{shown}` (object `{name}`) has more than 2³² − 1 vertices"),
                    "split the model into several files",
                ));
            };
            positions.extend_from_slice(&part.mesh.positions);
            triangles.extend(part.mesh.triangles.iter().map(|t| t.map(|k| k + offset)));
        }
        if let Some(index) = index {
            self.models.borrow_mut().push((index, model));
        }
        Ok(Shape::Mesh {
            source: resolved,
            positions,
            triangles,
        })
    }

    /// Splits each mesh object whose file has several parts into one object per part
    /// (`<name>/<part>`), and gives parts the file's materials where `materials = "file"`.
    fn split_meshes(
        &self,
        f: &SceneFile,
        objects: &mut Vec<Object>,
        materials: &mut Vec<Material>,
        bands: &mut usize,
    ) -> Result<(), SceneError> {
        let models = self.models.take();
        if models.is_empty() {
            return Ok(());
        }
        let mut by_index: Vec<Option<Model>> = vec![None; objects.len()];
        for (i, m) in models {
            by_index[i] = Some(m);
        }
        let mut out = Vec::with_capacity(objects.len());
        for (i, obj) in std::mem::take(objects).into_iter().enumerate() {
            let (Some(model), Shape::Mesh { source, .. }) = (by_index[i].take(), &obj.shape) else {
                out.push(obj);
                continue;
            };
            let from_file = f.objects[i].materials == Some(MeshMaterials::File);
            if model.parts.len() < 2 && !from_file {
                out.push(obj);
                continue;
            }
            // Step: the file's materials, appended to the scene's as `<object>/<material>`
            let mut material_of = vec![None; model.materials.len()];
            if from_file {
                if *bands == 1 {
                    // one value per band means the same in every band: widen to RGB exactly
                    for m in materials.iter_mut() {
                        m.reflectance = vec![m.reflectance[0]; 3];
                        m.emission = vec![m.emission[0]; 3];
                    }
                    *bands = 3;
                }
                if *bands != 3 {
                    return Err(self.at(
                        &path!["objects", i, "materials"],
                        format!(
                            "object `{}` takes RGB materials from its file, but the scene's materials have {} bands",
                            obj.name, bands
                        ),
                        "file materials are RGB: give the scene's materials one value or three",
                    ));
                }
                for (k, m) in model.materials.iter().enumerate() {
                    let used = model.parts.iter().any(|p| p.material == Some(k));
                    if !used {
                        continue;
                    }
                    material_of[k] = Some(materials.len());
                    let spread = |v: [f64; 3]| v.to_vec();
                    materials.push(Material {
                        name: format!("{}/{}", obj.name, m.name),
                        reflectance: spread(m.reflectance),
                        emission: spread(m.radiance.map(|l| l * std::f64::consts::PI)),
                        two_sided: m.two_sided,
                    });
                }
            }
            // Step: one object per part
            let several = model.parts.len() > 1;
            for part in &model.parts {
                out.push(Object {
                    name: if several {
                        format!("{}/{}", obj.name, part.name)
                    } else {
                        obj.name.clone()
                    },
                    material: part.material.and_then(|k| material_of[k]).unwrap_or(obj.material),
                    shape: Shape::Mesh {
                        source: source.clone(),
                        positions: part.mesh.positions.clone(),
                        triangles: part.mesh.triangles.clone(),
                    },
                    transform: obj.transform,
                    element_size: obj.element_size,
                });
            }
        }
        *objects = out;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Messages

fn syntax_error(text: &str, file: &str, e: &toml::de::Error) -> SceneError {
    let msg = e.message();
    let hint = if msg.contains("duplicate key") {
        "each key may appear only once in a table (and each [table] header only once); remove \
         or rename one of them"
    } else {
        "check the TOML syntax here: strings need quotes, lists need [ ], a key and its value \
         are written `key = value`, and each table starts with a [name] header"
    };
    match e.span() {
        Some(span) => SceneError::at_span(
            file,
            text,
            span,
            format!("TOML syntax error: {msg}"),
            Some(hint.to_string()),
        ),
        None => SceneError {
            source_text: Some(text.to_string()),
            ..SceneError::file_level(file, format!("TOML syntax error: {msg}"), Some(hint.to_string()))
        },
    }
}

/// The words between pairs of backticks.
fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// Splits "X, expected Y" at the last ", expected ".
fn split_expected(rest: &str) -> (&str, &str) {
    match rest.rfind(", expected ") {
        Some(i) => (&rest[..i], &rest[i + ", expected ".len()..]),
        None => (rest, "another type"),
    }
}

fn friendly_found(found: &str) -> String {
    match found {
        "map" => "a table".to_string(),
        "sequence" => "a list".to_string(),
        f => f.to_string(),
    }
}

fn friendly_expected(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".to_string(),
        "u32" => "a whole number from 0 to 4294967295".to_string(),
        "u64" => "a whole number, 0 or more".to_string(),
        "a boolean" => "true or false".to_string(),
        "a sequence" => "a list [ … ]".to_string(),
        "a map" => "a table".to_string(),
        e if e.starts_with("struct ") => "a table".to_string(),
        e if e.starts_with("enum ") => "one of the names listed in the documentation (a string)".to_string(),
        e => match e.strip_prefix("an array of length ") {
            Some(n) => format!("a list of {n} values"),
            None => e.to_string(),
        },
    }
}

/// An example value for a key, for hints.
fn example(key: &str) -> Option<&'static str> {
    Some(match key {
        "version" => "1",
        "eye" => "[0, 1, 5]",
        "look_at" => "[0, 1, 0]",
        "up" => "[0, 1, 0]",
        "fov" => "45",
        "resolution" => "[512, 512]",
        "reflectance" => "[0.7, 0.7, 0.7]",
        "emission" => "[10, 10, 10]",
        "radiance" => "[3, 3, 3]",
        "two_sided" => "true",
        "name" => "\"floor\"",
        "type" => "\"polygon\"",
        "material" => "\"white\"",
        "vertices" => "[[0, 0, 0], [1, 0, 0], [1, 0, -1], [0, 0, -1]]",
        "min" => "[0, 0, 0]",
        "max" => "[1, 1, 1]",
        "inward" => "true",
        "file" => "\"model.obj\"",
        "element_size" => "0.1",
        "transform" => "{ translate = [0, 1, 0] }",
        "scale" => "2",
        "rotate" => "{ axis = [0, 1, 0], degrees = 90 }",
        "axis" => "[0, 1, 0]",
        "degrees" => "90",
        "translate" => "[0, 1, 0]",
        "visibility_rays" => "16",
        "obstruction" => "false",
        "hemicube_resolution" => "128",
        "hemicube_rotate" => "true",
        "hemisphere_rays" => "1024",
        "monte_carlo_samples" => "64",
        "seed" => "0",
        "tolerance" => "1e-6",
        "max_iterations" => "10000",
        "memory_budget_mib" => "2048",
        "relaxation" => "1.2",
        "mode" => "\"interpolate\"",
        "samples_per_pixel" => "4",
        "exposure" => "0.0",
        "tone_mapping" => "\"clamp\"",
        "gather_rays" => "16",
        "shape" => "\"sphere\"",
        "f" => "\"x^2 + y^2 + z^2 - 1\"",
        "center" => "[0, 0, 0]",
        "parts" => "[{ shape = \"sphere\", radius = 0.5 }, { shape = \"sphere\", center = [0.8, 0, 0], radius = 0.4 }]",
        "blend_radius" => "0.2",
        "bounds" => "[[-1, -1, -1], [1, 1, 1]]",
        "operation" => "\"difference\"",
        "objects" => "[{ type = \"box\", min = [0, 0, 0], max = [1, 1, 1] }, { type = \"implicit\", shape = \"sphere\", center = [1, 1, 1], radius = 0.5 }]",
        _ => return generators::example(key),
    })
}

/// The candidate most like `word`, ignoring case, if it is close: at most one edit (insertion,
/// deletion, substitution or swap of neighbours) per three letters, or a Jaro–Winkler similarity
/// of 0.8 or more.
fn closest<'c>(word: &str, candidates: impl IntoIterator<Item = &'c str>) -> Option<&'c str> {
    let w = word.to_lowercase();
    candidates
        .into_iter()
        .filter_map(|c| {
            let lc = c.to_lowercase();
            let edits = strsim::damerau_levenshtein(&w, &lc);
            let similarity = strsim::jaro_winkler(&w, &lc);
            let close = edits <= (lc.chars().count() / 3).max(1) || similarity >= 0.8;
            close.then_some((edits, similarity, c))
        })
        .min_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)))
        .map(|(_, _, c)| c)
}

fn show_vec(v: DVec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// `x` with about 4 significant digits.
fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor();
    if (-3.0..6.0).contains(&mag) {
        let decimals = (3.0 - mag).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn did_you_mean() {
        assert_eq!(closest("eyee", ["eye", "look_at", "fov"]), Some("eye"));
        assert_eq!(closest("Fov", ["eye", "look_at", "fov"]), Some("fov"));
        assert_eq!(closest("fvo", ["eye", "look_at", "fov"]), Some("fov"));
        assert_eq!(closest("zzzz", ["eye", "look_at", "fov"]), None);
        assert_eq!(
            closest("gauss_seidel", ["direct", "jacobi", "gauss-seidel"]),
            Some("gauss-seidel")
        );
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.30000001), "0.3");
        assert_eq!(sig(12.3456), "12.35");
        assert_eq!(sig(1.5e-9), "1.500e-9");
    }

    #[test]
    fn object_key_lists_match_the_schema() {
        let schema: serde_json::Value = serde_json::from_str(&json_schema()).unwrap();
        let props = schema["$defs"]["ObjectFile"]["properties"].as_object().unwrap();
        let mut from_schema: Vec<&str> = props.keys().map(String::as_str).collect();
        let mut ours: Vec<&str> = super::super::types::OBJECT_COMMON_KEYS
            .iter()
            .chain(super::super::types::OBJECT_SHAPE_KEYS.iter())
            .copied()
            .collect();
        from_schema.sort_unstable();
        ours.sort_unstable();
        assert_eq!(from_schema, ours);
    }
}
