//! Importing models: Wavefront OBJ with its MTL (tobj), glTF 2.0 and GLB (gltf), PLY
//! (ply-rs-bw) and STL (stl_io), as named triangle meshes with diffuse materials.
//!
//! What is read, per format (each parser's file says more):
//! - **OBJ + MTL** (`obj.rs`): a part per `o`/`g` and material change; `Kd`, `Ke` and vertex
//!   colours.
//! - **glTF / GLB** (`gltf.rs`): a part per primitive of each node's mesh, in world space;
//!   base colour and emission (with their textures' means), `doubleSided`, `COLOR_0`, the first
//!   perspective camera.
//! - **PLY** (`ply.rs`): `x y z`, faces (polygons are ear-clipped), `red green blue`; one part
//!   named after the file, no material.
//! - **STL** (`stl.rs`): triangles, one part named after the file, no material.
//!
//! Reflectance is capped at [`MAX_REFLECTANCE`] (the engine needs ρ < 1; exporters often write
//! 1), which is noted in [`Model::notes`]. Every error names the file and the place in it (line,
//! face, accessor, node).
//!
//! The files a model names (an OBJ's MTL, a glTF's buffers and images) must lie in the model's
//! folder or below unless [`ReferencedFiles::Anywhere`] is given, and every file read is a
//! regular file of at most [`MAX_FILE_BYTES`] (`files.rs`).
//!
//! Each format has one parser, which gives the faces as the file has them (`FileModel`, checked
//! here: finite vertices, indices in range); models triangulate them here (OBJ polygons as the
//! fans tobj makes, PLY polygons by ear clipping), and the view-factor meshes of
//! [`super::mesh`] keep them whole.

mod files;
mod gltf;
mod obj;
mod ply;
mod stl;

use crate::error::{Error, Result};
use crate::geometry::polygon::triangulate;
use crate::modeling::trimesh::TriMesh;
use glam::DVec3;
use std::path::{Path, PathBuf};

pub(crate) use files::read_regular;
pub use files::{ReferencedFiles, MAX_FILE_BYTES};

/// Largest reflectance an imported material gets: radiosity needs ρ < 1 for the solution to
/// exist, and files often hold 1 (pure white).
pub const MAX_REFLECTANCE: f64 = 0.99;

/// Most corners one face of a model may have: a face becomes at least corners − 2 triangles,
/// each at least one element, and form factors take time as the square of the elements.
pub const MAX_FACE_CORNERS: usize = 4096;

/// A diffuse material read from a model file.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelMaterial {
    pub name: String,
    /// Linear RGB reflectance, each in [0, [`MAX_REFLECTANCE`]].
    pub reflectance: [f64; 3],
    /// Emitted radiance L (linear RGB); the exitance is π·L.
    pub radiance: [f64; 3],
    pub two_sided: bool,
}

/// One named part of a model: a triangle mesh with one material.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The group, object or node name.
    pub name: String,
    /// Triangles counter-clockwise seen from the front, in the model's (world) space.
    pub mesh: TriMesh,
    /// Index into [`Model::materials`]; `None`: the file gives no material.
    pub material: Option<usize>,
    /// Linear RGB colour per vertex, when the file has vertex colours.
    pub colors: Option<Vec<[f32; 3]>>,
}

/// A camera found in the file (glTF perspective cameras).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCamera {
    pub eye: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    pub fov_y_deg: f64,
    /// Width over height, when the file gives it.
    pub aspect: Option<f64>,
}

/// An imported model.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Model {
    pub parts: Vec<Part>,
    pub materials: Vec<ModelMaterial>,
    pub camera: Option<ModelCamera>,
    /// Things the reader changed or left out (a missing MTL, capped reflectances), to tell the
    /// user.
    pub notes: Vec<String>,
    /// The files the reader opened besides the model file itself (an OBJ's MTL, a glTF's
    /// buffers and images), once each: inputs that an output must not replace
    /// ([`crate::io::inputs`]).
    pub files: Vec<PathBuf>,
}

/// Model formats, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelFormat {
    Obj,
    Gltf,
    Glb,
    Ply,
    Stl,
}

impl ModelFormat {
    /// The format of a path's extension, if it is a model format.
    pub fn from_path(path: &Path) -> Option<ModelFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "obj" => ModelFormat::Obj,
            "gltf" => ModelFormat::Gltf,
            "glb" => ModelFormat::Glb,
            "ply" => ModelFormat::Ply,
            "stl" => ModelFormat::Stl,
            _ => return None,
        })
    }
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        message: message.into(),
        source: None,
    }
}

/// The bytes of a model file: a regular file of at most [`MAX_FILE_BYTES`].
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    files::read_regular(path).map_err(|e| {
        let message = format!("cannot read: {e}");
        Error::Io {
            path: path.to_path_buf(),
            message,
            source: e.into_os(),
        }
    })
}

/// Reads a model by its extension (.obj, .gltf, .glb, .ply, .stl); the files it names must be
/// in its folder or below.
pub fn read_model(path: &Path) -> Result<Model> {
    read_model_with(path, ReferencedFiles::default())
}

/// [`read_model`], with the files the model names taken as `files` says.
pub fn read_model_with(path: &Path, files: ReferencedFiles) -> Result<Model> {
    let Some(format) = ModelFormat::from_path(path) else {
        return Err(Error::Invalid {
            message: format!("cannot tell the model format of '{}'", path.display()),
            hint: "give a .obj, .gltf, .glb, .ply or .stl file".into(),
        });
    };
    let bytes = read_bytes(path)?;
    read_model_bytes(&bytes, format, path, &folder(path), files)
}

/// The folder of a model file, which the files it refers to are taken from.
pub(crate) fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The faces of a part as its file gives them.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Faces {
    /// Triangles (STL, glTF).
    Triangles(Vec<[u32; 3]>),
    /// Polygons, triangulated as fans from their first corner (OBJ: the triangles tobj makes).
    Fans(Vec<Vec<u32>>),
    /// Polygons, ear-clipped when they have more than three corners (PLY).
    Polygons(Vec<Vec<u32>>),
}

impl Faces {
    /// Every face's vertex indices.
    pub(crate) fn each(&self) -> Box<dyn Iterator<Item = &[u32]> + '_> {
        match self {
            Faces::Triangles(t) => Box::new(t.iter().map(|t| &t[..])),
            Faces::Fans(f) | Faces::Polygons(f) => Box::new(f.iter().map(|f| &f[..])),
        }
    }

    /// Whether there is no face.
    pub(crate) fn is_empty(&self) -> bool {
        match self {
            Faces::Triangles(t) => t.is_empty(),
            Faces::Fans(f) | Faces::Polygons(f) => f.is_empty(),
        }
    }

    /// The triangles of the faces.
    fn triangles(self, positions: &[DVec3]) -> Vec<[u32; 3]> {
        match self {
            Faces::Triangles(t) => t,
            Faces::Fans(faces) => faces
                .iter()
                .flat_map(|f| (2..f.len()).map(move |k| [f[0], f[k - 1], f[k]]))
                .collect(),
            Faces::Polygons(faces) => triangles_of_faces(positions, &faces),
        }
    }
}

/// One part as its file gives it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FilePart {
    pub name: String,
    pub positions: Vec<DVec3>,
    pub faces: Faces,
    pub material: Option<usize>,
    pub colors: Option<Vec<[f32; 3]>>,
}

/// A model as its file gives it: [`Model`] before its faces are triangulated and its materials
/// capped.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct FileModel {
    pub parts: Vec<FilePart>,
    pub materials: Vec<ModelMaterial>,
    pub camera: Option<ModelCamera>,
    pub notes: Vec<String>,
    /// The files the reader opened (as [`Model::files`]).
    pub files: Vec<PathBuf>,
}

/// Reads a file's faces with the format's parser, and checks them: finite vertices, indices in
/// range, a colour per vertex.
pub(crate) fn read_file_model(
    bytes: &[u8],
    format: ModelFormat,
    label: &Path,
    base: &Path,
    files: ReferencedFiles,
) -> Result<FileModel> {
    let model = match format {
        ModelFormat::Obj => obj::read(bytes, label, base, files)?,
        ModelFormat::Gltf | ModelFormat::Glb => gltf::read(bytes, label, base, files)?,
        ModelFormat::Ply => ply::read(bytes, label)?,
        ModelFormat::Stl => stl::read(bytes, label)?,
    };
    for part in &model.parts {
        if let Some(k) = part.positions.iter().position(|p| !p.is_finite()) {
            return Err(bad(
                label,
                format!("part `{}`: vertex {} is not a finite point", part.name, k + 1),
            ));
        }
        let n = part.positions.len() as u32;
        if let Some(t) = part.faces.each().position(|t| t.iter().any(|&k| k >= n)) {
            let kind = if matches!(part.faces, Faces::Triangles(_)) {
                "triangle"
            } else {
                "face"
            };
            return Err(bad(
                label,
                format!(
                    "part `{}`: {kind} {} refers to a vertex past the {n} it has",
                    part.name,
                    t + 1
                ),
            ));
        }
        if let Some((f, corners)) = part
            .faces
            .each()
            .map(<[u32]>::len)
            .enumerate()
            .find(|(_, c)| *c > MAX_FACE_CORNERS)
        {
            return Err(bad(
                label,
                format!(
                    "part `{}`: face {} has {corners} corners, more than the {MAX_FACE_CORNERS} a face may have \
                     (split it into smaller faces: each is cut into corners − 2 triangles or more, and form \
                     factors take time as the square of the triangles)",
                    part.name,
                    f + 1
                ),
            ));
        }
        if let Some(c) = &part.colors {
            if c.len() != part.positions.len() {
                return Err(bad(
                    label,
                    format!(
                        "part `{}`: {} vertex colours for {} vertices",
                        part.name,
                        c.len(),
                        part.positions.len()
                    ),
                ));
            }
        }
    }
    Ok(model)
}

/// Reads a model from bytes; `label` names it in errors and `base` is the folder that files it
/// refers to (MTL, glTF buffers and images) are taken from, where `files` allows.
pub fn read_model_bytes(
    bytes: &[u8],
    format: ModelFormat,
    label: &Path,
    base: &Path,
    files: ReferencedFiles,
) -> Result<Model> {
    let file = read_file_model(bytes, format, label, base, files)?;
    let mut model = Model {
        parts: file
            .parts
            .into_iter()
            .map(|p| {
                let triangles = p.faces.triangles(&p.positions);
                Part {
                    name: p.name,
                    mesh: TriMesh::new(p.positions, triangles),
                    material: p.material,
                    colors: p.colors,
                }
            })
            .collect(),
        materials: file.materials,
        camera: file.camera,
        notes: file.notes,
        files: file.files,
    };
    finish(&mut model, label)?;
    Ok(model)
}

/// Empty parts dropped (at least one triangle must remain), materials capped.
fn finish(model: &mut Model, label: &Path) -> Result<()> {
    model.parts.retain(|p| !p.mesh.triangles.is_empty());
    if model.parts.is_empty() {
        return Err(bad(label, "the file has no triangles"));
    }
    for m in &mut model.materials {
        let finite = m.reflectance.iter().chain(&m.radiance).all(|v| v.is_finite());
        if !finite {
            return Err(bad(
                label,
                format!("material `{}` has a value that is not finite", m.name),
            ));
        }
        if m.reflectance.iter().any(|&r| r > MAX_REFLECTANCE) {
            model.notes.push(format!(
                "material `{}`: reflectance {:?} capped at {MAX_REFLECTANCE} (radiosity needs ρ < 1)",
                m.name, m.reflectance
            ));
        }
        for r in &mut m.reflectance {
            *r = r.clamp(0.0, MAX_REFLECTANCE);
        }
        for l in &mut m.radiance {
            *l = l.max(0.0);
        }
    }
    Ok(())
}

/// The sRGB decoding curve (IEC 61966-2-1).
pub fn srgb_decode(x: f64) -> f64 {
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

fn stem(path: &Path) -> String {
    path.file_stem().and_then(|s| s.to_str()).unwrap_or("mesh").to_string()
}

/// Triangulates polygon faces (ear clipping for concave ones). Faces that cannot be triangulated
/// (zero area) are dropped: they carry no light.
fn triangles_of_faces(positions: &[DVec3], faces: &[Vec<u32>]) -> Vec<[u32; 3]> {
    let mut out = Vec::with_capacity(faces.len());
    for f in faces {
        if f.len() == 3 {
            out.push([f[0], f[1], f[2]]);
            continue;
        }
        let poly: Vec<DVec3> = f.iter().map(|&k| positions[k as usize]).collect();
        if let Some(tris) = triangulate(&poly) {
            out.extend(tris.iter().map(|t| [f[t[0]], f[t[1]], f[t[2]]]));
        }
    }
    out
}
