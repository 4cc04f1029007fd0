//! Reading scene files: TOML text → [`SceneFile`] → validated [`Scene`], every error located.
//!
//! The text is read in three passes:
//!
//! 1. `toml::de::DeTable::parse` builds a document in which every key and value carries its byte
//!    span. TOML syntax errors come out of this pass with the span the parser gives.
//! 2. serde deserializes [`SceneFile`] (see `scene::format`) from the same text. Wrong types,
//!    missing keys and unknown keys come out with the span that `toml` attaches; the key path of
//!    that span is found by searching the spanned document, and serde's list of expected keys gives
//!    the "did you mean" hint.
//! 3. The values are validated. When a value is wrong, its span is looked up in the spanned
//!    document by its key path (`objects[3].vertices[2]`); for a value that was left out (a
//!    default), the span of the nearest enclosing table is used.
//!
//! This file holds the entry points, key paths, the context `Cx` with its span lookups, passes
//! 1½ (version, non-finite numbers) and the top of pass 3. The sections are validated in
//! `settings.rs` (meshing, form factors, solver, hierarchical, adaptive, render), `camera.rs`,
//! `materials.rs` (with `emitters.rs`: luminance and luminous flux), `luminaires.rs` (the unit
//! and the photometric luminaires), `grids.rs` (the calculation grids) and `objects.rs`
//! (objects, polygons, transforms, mesh files and their parts), the modeling kit's generated shapes in `generators.rs` with their curves in `curves.rs`, the
//! implicit and csg objects in `solids.rs`; `messages.rs` turns TOML and serde errors into
//! located messages with hints.

#![allow(clippy::result_large_err)] // SceneError carries the source text and span by design

use super::format::SceneFile;
use super::Scene;
use crate::error::SceneError;
use crate::io::model::{Model, ReferencedFiles};
use messages::syntax_error;
use std::cell::RefCell;
use std::ops::Range;
use std::path::Path;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// Where users are sent for the meaning of every key.
const DOCS: &str = "docs/scene-format.md";

/// Reads and validates the scene file at `path`. Relative mesh paths are resolved against the
/// file's folder; the files that mesh files name must be in the mesh file's folder or below.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_with(path, ReferencedFiles::default())
}

/// [`load`], with the files that mesh files name taken as `files` says.
pub fn load_with(path: &Path, files: ReferencedFiles) -> Result<Scene, SceneError> {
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
    parse_str_with(&text, &label, Some(base_dir), files)
}

/// Parses and validates scene text. `file_label` names the text in errors; `base_dir` is the
/// folder that relative mesh paths are resolved against (the current directory if `None`).
pub fn parse_str(text: &str, file_label: &str, base_dir: Option<&Path>) -> Result<Scene, SceneError> {
    parse_str_with(text, file_label, base_dir, ReferencedFiles::default())
}

/// [`parse_str`], with the files that mesh files name taken as `files` says.
pub fn parse_str_with(
    text: &str,
    file_label: &str,
    base_dir: Option<&Path>,
    files: ReferencedFiles,
) -> Result<Scene, SceneError> {
    // Nested objects (csg operands) deserialize recursively through a large object type: parse on
    // a thread with a stack of its own so that deep nesting works from any caller's thread
    // (test and worker threads get 2 MiB).
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("scene-parser".into())
            .stack_size(PARSER_STACK)
            .spawn_scoped(s, || parse_on_this_thread(text, file_label, base_dir, files))
            .map(|h| h.join())
    })
    .unwrap_or_else(|_| Ok(parse_on_this_thread(text, file_label, base_dir, files)))
    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
}

/// Stack of the parser's thread.
const PARSER_STACK: usize = 64 << 20;

fn parse_on_this_thread(
    text: &str,
    file_label: &str,
    base_dir: Option<&Path>,
    files: ReferencedFiles,
) -> Result<Scene, SceneError> {
    let doc = DeTable::parse(text).map_err(|e| syntax_error(text, file_label, &e))?;
    let cx = Cx {
        text,
        file: file_label,
        doc: &doc,
        base_dir,
        files,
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

// The sections, after `path!` so that they can use it.
mod camera;
mod curves;
mod emitters;
mod generators;
mod grids;
mod luminaires;
mod materials;
mod messages;
mod objects;
mod settings;
mod solids;
mod thermal;

pub use materials::{check_material, MaterialError, MaterialProperty};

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
    /// Where the files that mesh files name may be.
    files: ReferencedFiles,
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

    /// The path a scene's `file` key names: a relative one from the scene file's folder (from
    /// the current directory for text without a folder). The scene's own paths are its
    /// author's and taken as written.
    fn resolve(&self, file: &str) -> std::path::PathBuf {
        let rel = Path::new(file);
        match self.base_dir {
            Some(dir) if rel.is_relative() => dir.join(rel),
            _ => rel.to_path_buf(),
        }
    }

    /// The bytes of the regular file at `resolved` that the key at `path` names (`what`: "mesh
    /// file `a.obj` of object `b`"), through [`crate::io::model::read_regular`].
    fn read_named(&self, path: &[Seg], resolved: &Path, what: &str) -> Result<Vec<u8>, SceneError> {
        crate::io::model::read_regular(resolved).map_err(|e| {
            let message = format!("cannot read {what}: {e}");
            let hint = match (e.into_os().map(|e| e.kind()), self.base_dir) {
                (Some(std::io::ErrorKind::NotFound), Some(dir)) => format!(
                    "a relative path is taken from the scene file's folder ({})",
                    dir.display()
                ),
                (Some(std::io::ErrorKind::NotFound), None) => {
                    "a relative path is taken from the current directory".to_string()
                }
                _ => "give a regular file that exists and can be read".to_string(),
            };
            self.at(path, message, hint)
        })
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
        self.unique_names(&objects)?;
        self.split_meshes(f, &mut objects, &mut materials, &mut bands)?;
        self.spread_luminous_flux(f, &mut materials, &objects)?;
        let element_size = match f.meshing.element_size {
            Some(s) => Some(self.element_size(&path!["meshing", "element_size"], s)?),
            None => None,
        };
        let form_factors = self.form_factors(&f.form_factors)?;
        let solver = self.solver(&f.solver)?;
        let hierarchical = self.hierarchical(&f.hierarchical)?;
        let adaptive = self.adaptive(&f.meshing)?;
        let render = self.render(&f.render)?;
        let thermal = self.thermal(f, &objects)?;
        let mut photometric = self.photometric(f)?;
        photometric.grids = self.grids(f, &objects)?;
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
            thermal,
            photometric,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_key_lists_match_the_schema() {
        let schema: serde_json::Value = serde_json::from_str(&json_schema()).unwrap();
        let props = schema["$defs"]["ObjectFile"]["properties"].as_object().unwrap();
        let mut from_schema: Vec<&str> = props.keys().map(String::as_str).collect();
        let mut ours: Vec<&str> = crate::scene::format::OBJECT_COMMON_KEYS
            .iter()
            .chain(crate::scene::format::OBJECT_SHAPE_KEYS.iter())
            .copied()
            .collect();
        from_schema.sort_unstable();
        ours.sort_unstable();
        assert_eq!(from_schema, ours);
    }
}
