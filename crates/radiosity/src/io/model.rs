//! Importing models: Wavefront OBJ with its MTL (tobj), glTF 2.0 and GLB (gltf), PLY
//! (ply-rs-bw) and STL (stl_io), as named triangle meshes with diffuse materials.
//!
//! What is read, per format:
//! - **OBJ + MTL**: every `o`/`g` (and every material change inside one, as tobj splits them) is
//!   a part named after it; `Kd` is the reflectance, `Ke` the emitted radiance; `v x y z r g b`
//!   vertex colours (sRGB, as MeshLab and Blender write them) are read as well.
//! - **glTF / GLB**: the default scene's nodes with their transforms (matrix or TRS, composed
//!   down the hierarchy); each primitive of a node's mesh is a part named after the node (or
//!   the mesh). Reflectance is `baseColorFactor` times the mean of `baseColorTexture` (decoded
//!   from sRGB and averaged in linear light); emitted radiance is `emissiveFactor` times
//!   `KHR_materials_emissive_strength` (times the mean of `emissiveTexture`); `doubleSided` makes
//!   the material two-sided. `COLOR_0` is read (linear, as the format defines it), and the first
//!   perspective camera, if any, is kept.
//! - **PLY**: `x y z`, faces (polygons are ear-clipped), `red green blue` (uchar sRGB or float);
//!   one part named after the file, no material.
//! - **STL**: triangles, one part named after the file, no material.
//!
//! Reflectance is capped at [`MAX_REFLECTANCE`] (the engine needs ρ < 1; exporters often write
//! 1), which is noted in [`Model::notes`]. Every error names the file and the place in it (line,
//! face, accessor, node).

use crate::error::{Error, Result};
use crate::geometry::polygon::triangulate;
use crate::modeling::trimesh::TriMesh;
use glam::{DMat4, DVec3};
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

/// Largest reflectance an imported material gets: radiosity needs ρ < 1 for the solution to
/// exist, and files often hold 1 (pure white).
pub const MAX_REFLECTANCE: f64 = 0.99;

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

fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    if path.is_dir() {
        return Err(bad(path, "is a directory, not a model file"));
    }
    std::fs::read(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
        source: Some(e),
    })
}

/// Reads a model by its extension (.obj, .gltf, .glb, .ply, .stl).
pub fn read_model(path: &Path) -> Result<Model> {
    let Some(format) = ModelFormat::from_path(path) else {
        return Err(Error::Invalid {
            message: format!("cannot tell the model format of '{}'", path.display()),
            hint: "give a .obj, .gltf, .glb, .ply or .stl file".into(),
        });
    };
    let bytes = read_bytes(path)?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    read_model_bytes(&bytes, format, path, &base)
}

/// Reads a model from bytes; `label` names it in errors and `base` is the folder that files it
/// refers to (MTL, glTF buffers and images) are taken from.
pub fn read_model_bytes(bytes: &[u8], format: ModelFormat, label: &Path, base: &Path) -> Result<Model> {
    let mut model = match format {
        ModelFormat::Obj => read_obj(bytes, label, base)?,
        ModelFormat::Gltf | ModelFormat::Glb => read_gltf(bytes, label, base)?,
        ModelFormat::Ply => read_ply(bytes, label)?,
        ModelFormat::Stl => read_stl(bytes, label)?,
    };
    check(&mut model, label)?;
    Ok(model)
}

/// Common checks: finite vertices, indices in range, at least one triangle; empty parts dropped.
fn check(model: &mut Model, label: &Path) -> Result<()> {
    for part in &model.parts {
        if let Some(k) = part.mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(bad(
                label,
                format!("part `{}`: vertex {} is not a finite point", part.name, k + 1),
            ));
        }
        let n = part.mesh.positions.len() as u32;
        if let Some(t) = part.mesh.triangles.iter().position(|t| t.iter().any(|&k| k >= n)) {
            return Err(bad(
                label,
                format!(
                    "part `{}`: triangle {} refers to a vertex past the {n} it has",
                    part.name,
                    t + 1
                ),
            ));
        }
        if let Some(c) = &part.colors {
            if c.len() != part.mesh.positions.len() {
                return Err(bad(
                    label,
                    format!(
                        "part `{}`: {} vertex colours for {} vertices",
                        part.name,
                        c.len(),
                        part.mesh.positions.len()
                    ),
                ));
            }
        }
    }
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

// ---------------------------------------------------------------------------------------------
// OBJ + MTL

/// A `BufRead` over bytes that counts the lines consumed, so the line of a tobj error is known
/// (tobj reads line by line and stops at the first bad one).
pub(crate) struct LineCounter<'b> {
    data: &'b [u8],
    pos: usize,
    newlines: usize,
}

impl<'b> LineCounter<'b> {
    pub(crate) fn new(data: &'b [u8]) -> Self {
        Self {
            data,
            pos: 0,
            newlines: 0,
        }
    }

    /// 1-based number of the line read last.
    pub(crate) fn line(&self) -> usize {
        if self.pos > 0 && self.data[self.pos - 1] == b'\n' {
            self.newlines
        } else {
            self.newlines + 1
        }
    }
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.data.len() - self.pos);
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }

    fn consume(&mut self, amt: usize) {
        let end = (self.pos + amt).min(self.data.len());
        self.newlines += self.data[self.pos..end].iter().filter(|&&b| b == b'\n').count();
        self.pos = end;
    }
}

/// The 1-based line of the first face with an index past the vertices it can refer to.
pub(crate) fn out_of_bounds_line(text: &str) -> Option<usize> {
    let total = |prefix: &str| {
        text.lines()
            .filter(|l| l.split_whitespace().next() == Some(prefix))
            .count()
    };
    let totals = [total("v"), total("vt"), total("vn")];
    let mut seen = [0usize; 3];
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => seen[0] += 1,
            Some("vt") => seen[1] += 1,
            Some("vn") => seen[2] += 1,
            Some("f") => {
                for corner in words {
                    for (k, part) in corner.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let Ok(i) = part.parse::<i64>() else {
                            continue;
                        };
                        let bad = if i > 0 {
                            i as u64 > totals[k] as u64
                        } else {
                            i == 0 || i.unsigned_abs() > seen[k] as u64
                        };
                        if bad {
                            return Some(n + 1);
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// MTL colour lines (`Ka`, `Kd`, `Ks`, `Ke`) may give one value for all three channels (the MTL
/// specification); tobj needs three (and panics on fewer), so one or two values are widened
/// here, and a colour key with no value is an error naming its line.
fn fill_colours(data: &[u8]) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(data.len() + 16);
    for (n, line) in data.split_inclusive(|&b| b == b'\n').enumerate() {
        let text = String::from_utf8_lossy(line);
        let mut words = text.split_whitespace();
        let key = words.next();
        if let Some(k @ ("Ka" | "Kd" | "Ks" | "Ke")) = key {
            let vals: Vec<&str> = words.collect();
            let numeric = vals.iter().all(|w| w.parse::<f32>().is_ok());
            if vals.is_empty() {
                return Err(format!("line {}: `{k}` has no value", n + 1));
            }
            if numeric && vals.len() < 3 {
                let first = vals[0];
                let filled: Vec<&str> = (0..3).map(|i| vals.get(i).copied().unwrap_or(first)).collect();
                out.extend_from_slice(format!("{k} {}\n", filled.join(" ")).as_bytes());
                continue;
            }
        }
        out.extend_from_slice(line);
    }
    Ok(out)
}

fn read_obj(bytes: &[u8], label: &Path, base: &Path) -> Result<Model> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        bad(
            label,
            format!("not UTF-8 text (invalid byte at offset {})", e.valid_up_to()),
        )
    })?;
    let options = tobj::LoadOptions {
        triangulate: true,
        // indices into the positions alone, so that faces sharing a `v` share the vertex
        // whatever their normals and texture coordinates
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mtl_error: std::cell::RefCell<Option<String>> = std::cell::RefCell::new(None);
    let mut reader = LineCounter::new(text.as_bytes());
    let result = tobj::load_obj_buf(&mut reader, &options, |mtl: &Path| {
        let p = base.join(mtl);
        let data = std::fs::read(&p).map_err(|e| {
            *mtl_error.borrow_mut() = Some(format!("material library {} cannot be read ({e})", p.display()));
            tobj::LoadError::OpenFileFailed
        })?;
        let data = fill_colours(&data).map_err(|m| {
            *mtl_error.borrow_mut() = Some(format!("material library {}, {m}", p.display()));
            tobj::LoadError::MaterialParseError
        })?;
        let mut r = LineCounter::new(&data);
        tobj::load_mtl_buf(&mut r).inspect_err(|e| {
            *mtl_error.borrow_mut() = Some(format!("material library {}, line {}: {e}", p.display(), r.line()));
        })
    });
    let (models, materials) = match result {
        Ok(x) => x,
        Err(e) => {
            let line = match e {
                tobj::LoadError::FaceVertexOutOfBounds
                | tobj::LoadError::FaceTexCoordOutOfBounds
                | tobj::LoadError::FaceNormalOutOfBounds
                | tobj::LoadError::FaceColorOutOfBounds => out_of_bounds_line(text),
                _ => Some(reader.line()),
            };
            let at = line.map(|l| format!("line {l}: ")).unwrap_or_default();
            return Err(bad(label, format!("{at}{e}")));
        }
    };
    let mut model = Model::default();
    match materials {
        Ok(mats) => {
            for m in mats {
                let kd = m.diffuse.unwrap_or([0.8, 0.8, 0.8]);
                let ke = m.emissive.unwrap_or([0.0; 3]);
                model.materials.push(ModelMaterial {
                    name: m.name.clone(),
                    reflectance: kd.map(f64::from),
                    radiance: ke.map(f64::from),
                    two_sided: false,
                });
            }
        }
        Err(e) => {
            if let Some(m) = mtl_error.take() {
                // a broken MTL is an error; a missing one only a note (OBJ files travel alone)
                if !matches!(e, tobj::LoadError::OpenFileFailed) {
                    return Err(bad(label, m));
                }
                model.notes.push(format!("{m}; its faces get the default material"));
            }
        }
    }
    for m in models {
        let mesh = &m.mesh;
        let count = mesh.positions.len() / 3;
        let positions: Vec<DVec3> = mesh
            .positions
            .chunks_exact(3)
            .map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
            .collect();
        let mut triangles = Vec::with_capacity(mesh.indices.len() / 3);
        for t in mesh.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize >= count) {
                return Err(bad(
                    label,
                    format!("object `{}`: a face refers to a missing vertex", m.name),
                ));
            }
            triangles.push([t[0], t[1], t[2]]);
        }
        let colors = (mesh.vertex_color.len() == mesh.positions.len() && !mesh.vertex_color.is_empty()).then(|| {
            mesh.vertex_color
                .chunks_exact(3)
                .map(|c| [0, 1, 2].map(|k| srgb_decode(f64::from(c[k])) as f32))
                .collect()
        });
        model.parts.push(Part {
            name: if m.name.is_empty() { stem(label) } else { m.name.clone() },
            mesh: TriMesh::new(positions, triangles),
            material: m.mesh.material_id.filter(|&k| k < model.materials.len()),
            colors,
        });
    }
    Ok(model)
}

// ---------------------------------------------------------------------------------------------
// glTF 2.0 / GLB

fn read_gltf(bytes: &[u8], label: &Path, base: &Path) -> Result<Model> {
    let err = |m: String| bad(label, m);
    // parse, check what the gltf crate's own validation indexes unchecked, then validate
    let unchecked =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| err(format!("not a valid glTF 2.0 file: {e}")))?;
    precheck(unchecked.document.as_json()).map_err(|m| err(format!("not a valid glTF 2.0 file: {m}")))?;
    let blob = unchecked.blob;
    let document = gltf::Document::from_json(unchecked.document.into_json())
        .map_err(|e| err(format!("not a valid glTF 2.0 file: {e}")))?;
    let buffers =
        gltf::import_buffers(&document, Some(base), blob).map_err(|e| err(format!("cannot load its buffers: {e}")))?;
    check_views(&document, &buffers).map_err(err)?;

    // Step: materials (texture means decoded once per image)
    let mut image_means: Vec<Option<Option<[f64; 3]>>> = vec![None; document.images().len()];
    let mut texture_mean = |tex: gltf::texture::Texture, model_notes: &mut Vec<String>| -> Result<Option<[f64; 3]>> {
        let img = tex.source();
        let k = img.index();
        if let Some(m) = image_means[k] {
            return Ok(m);
        }
        let mean = match gltf::image::Data::from_source(img.source(), Some(base), &buffers) {
            Ok(data) => image_mean(&data),
            Err(e) => {
                model_notes.push(format!("image {k} cannot be decoded ({e}); its factor alone is used"));
                None
            }
        };
        image_means[k] = Some(mean);
        Ok(mean)
    };
    let mut model = Model::default();
    let mut notes = Vec::new();
    for (k, m) in document.materials().enumerate() {
        let pbr = m.pbr_metallic_roughness();
        let f = pbr.base_color_factor();
        let mut rho = [f[0] as f64, f[1] as f64, f[2] as f64];
        if let Some(info) = pbr.base_color_texture() {
            if let Some(mean) = texture_mean(info.texture(), &mut notes)? {
                for c in 0..3 {
                    rho[c] *= mean[c];
                }
            }
        }
        let strength = m.emissive_strength().unwrap_or(1.0) as f64;
        let e = m.emissive_factor();
        let mut radiance = [e[0] as f64 * strength, e[1] as f64 * strength, e[2] as f64 * strength];
        if let Some(info) = m.emissive_texture() {
            if let Some(mean) = texture_mean(info.texture(), &mut notes)? {
                for c in 0..3 {
                    radiance[c] *= mean[c];
                }
            }
        }
        model.materials.push(ModelMaterial {
            name: m.name().map_or(format!("material{k}"), str::to_string),
            reflectance: rho,
            radiance,
            two_sided: m.double_sided(),
        });
    }
    model.notes = notes;
    // glTF's default material (for primitives without one): white, one-sided
    let default_material = model.materials.len();
    let mut uses_default = false;

    // Step: walk the scene's nodes with their world transforms
    let scene = document.default_scene().or_else(|| document.scenes().next());
    let roots: Vec<gltf::Node> = match &scene {
        Some(s) => s.nodes().collect(),
        None => document.nodes().collect(),
    };
    // depth first, in document order (pushed in reverse)
    let mut stack: Vec<(gltf::Node, DMat4, usize)> = roots.into_iter().rev().map(|n| (n, DMat4::IDENTITY, 0)).collect();
    let mut visited = vec![false; document.nodes().len()];
    while let Some((node, parent, depth)) = stack.pop() {
        if std::mem::replace(&mut visited[node.index()], true) || depth > 256 {
            return Err(err(format!(
                "node {} is reached twice: the node hierarchy has a cycle",
                node.index()
            )));
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if !world.is_finite() {
            return Err(err(format!("node {}: its transform is not finite", node.index())));
        }
        if let (Some(cam), None) = (node.camera(), &model.camera) {
            if let gltf::camera::Projection::Perspective(p) = cam.projection() {
                let eye = world.transform_point3(DVec3::ZERO);
                let dir = world.transform_vector3(-DVec3::Z);
                let up = world.transform_vector3(DVec3::Y);
                let fov = (p.yfov() as f64).to_degrees();
                if dir.length() > 0.0 && up.length() > 0.0 && fov > 0.0 && fov < 180.0 {
                    model.camera = Some(ModelCamera {
                        eye,
                        look_at: eye + dir.normalize(),
                        up: up.normalize(),
                        fov_y_deg: fov,
                        aspect: p.aspect_ratio().map(f64::from).filter(|a| *a > 0.0 && a.is_finite()),
                    });
                }
            }
        }
        if let Some(mesh) = node.mesh() {
            let name = node
                .name()
                .or(mesh.name())
                .map_or(format!("node{}", node.index()), str::to_string);
            let flip = world.determinant() < 0.0;
            for (pi, prim) in mesh.primitives().enumerate() {
                let place = format!(
                    "node {} (`{name}`), mesh {}, primitive {pi}",
                    node.index(),
                    mesh.index()
                );
                let part = read_primitive(&prim, &buffers, &world, flip).map_err(|m| err(format!("{place}: {m}")))?;
                let Some((mesh, colors)) = part else { continue };
                let material = match prim.material().index() {
                    Some(k) => k,
                    None => {
                        uses_default = true;
                        default_material
                    }
                };
                model.parts.push(Part {
                    name: name.clone(),
                    mesh,
                    material: Some(material),
                    colors,
                });
            }
        }
        let children: Vec<gltf::Node> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    if uses_default {
        model.materials.push(ModelMaterial {
            name: "default".into(),
            reflectance: [1.0; 3],
            radiance: [0.0; 3],
            two_sided: false,
        });
    }
    Ok(model)
}

type PrimitiveData = Option<(TriMesh, Option<Vec<[f32; 3]>>)>;

fn read_primitive(
    prim: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
    world: &DMat4,
    flip: bool,
) -> std::result::Result<PrimitiveData, String> {
    use gltf::mesh::Mode;
    for (sem, acc) in prim.attributes() {
        if acc.sparse().is_some() {
            return Err(format!(
                "attribute {sem:?} uses a sparse accessor, which is not supported"
            ));
        }
    }
    use gltf::accessor::{DataType, Dimensions};
    let kind = |a: &gltf::Accessor| (a.data_type(), a.dimensions());
    match prim.get(&gltf::Semantic::Positions) {
        Some(a) if kind(&a) == (DataType::F32, Dimensions::Vec3) => check_accessor(&a)?,
        Some(a) => return Err(format!("POSITION (accessor {}) is not float VEC3", a.index())),
        None => return Err("no POSITION attribute".into()),
    }
    if let Some(a) = prim.indices() {
        if !matches!(
            kind(&a),
            (DataType::U8 | DataType::U16 | DataType::U32, Dimensions::Scalar)
        ) {
            return Err(format!(
                "indices (accessor {}) are not unsigned integer scalars",
                a.index()
            ));
        }
        check_accessor(&a)?;
    }
    let colors_ok = match prim.get(&gltf::Semantic::Colors(0)) {
        Some(a) => {
            let ok = matches!(
                kind(&a),
                (
                    DataType::U8 | DataType::U16 | DataType::F32,
                    Dimensions::Vec3 | Dimensions::Vec4
                )
            );
            if !ok {
                return Err(format!(
                    "COLOR_0 (accessor {}) is not VEC3 or VEC4 of float, u8 or u16",
                    a.index()
                ));
            }
            check_accessor(&a)?;
            true
        }
        None => false,
    };
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let Some(pos) = reader.read_positions() else {
        return Err("no POSITION attribute, or its accessor runs past its buffer".into());
    };
    let positions: Vec<DVec3> = pos
        .map(|p| world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)))
        .collect();
    let n = positions.len() as u32;
    let indices: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
        None if prim.indices().is_some() => return Err("its index accessor runs past its buffer".into()),
        None => (0..n).collect(),
    };
    if let Some(k) = indices.iter().position(|&i| i >= n) {
        return Err(format!("index {k} is {} but there are {n} vertices", indices[k]));
    }
    let mut triangles: Vec<[u32; 3]> = match prim.mode() {
        Mode::Triangles => indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        Mode::TriangleStrip => (2..indices.len())
            .map(|k| {
                if k % 2 == 0 {
                    [indices[k - 2], indices[k - 1], indices[k]]
                } else {
                    [indices[k - 1], indices[k - 2], indices[k]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .map(|k| [indices[0], indices[k - 1], indices[k]])
            .collect(),
        // points and lines carry no area
        _ => return Ok(None),
    };
    if flip {
        for t in &mut triangles {
            t.swap(1, 2);
        }
    }
    let colors = match reader.read_colors(0).filter(|_| colors_ok) {
        Some(c) => {
            let c: Vec<[f32; 3]> = c.into_rgb_f32().collect();
            if c.len() != positions.len() {
                return Err(format!(
                    "COLOR_0 has {} values for {} vertices",
                    c.len(),
                    positions.len()
                ));
            }
            Some(c)
        }
        None => None,
    };
    Ok(Some((TriMesh::new(positions, triangles), colors)))
}

/// What the gltf crate's validation indexes without checking: the accessors named by mesh
/// primitives.
fn precheck(root: &gltf::json::Root) -> std::result::Result<(), String> {
    let n = root.accessors.len();
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let mut indices = prim
                .attributes
                .values()
                .map(|i| i.value())
                .chain(prim.indices.map(|i| i.value()));
            if let Some(k) = indices.find(|&k| k >= n) {
                return Err(format!(
                    "mesh {mi}, primitive {pi} names accessor {k}, but there are {n} accessors"
                ));
            }
        }
    }
    // gltf unwraps the MIME type of an image stored in a buffer view
    for (ii, img) in root.images.iter().enumerate() {
        if img.buffer_view.is_some() && img.mime_type.is_none() {
            return Err(format!("image {ii} is stored in a buffer view but has no mimeType"));
        }
        if let Some(v) = img.buffer_view {
            if v.value() >= root.buffer_views.len() {
                return Err(format!(
                    "image {ii} names buffer view {}, but there are {}",
                    v.value(),
                    root.buffer_views.len()
                ));
            }
        }
        if img.buffer_view.is_none() && img.uri.is_none() {
            return Err(format!("image {ii} has neither a uri nor a bufferView"));
        }
    }
    Ok(())
}

/// Every buffer view lies inside its buffer (the gltf crate slices image views unchecked).
fn check_views(document: &gltf::Document, buffers: &[gltf::buffer::Data]) -> std::result::Result<(), String> {
    for v in document.views() {
        let len = buffers.get(v.buffer().index()).map_or(0, |b| b.0.len());
        let end = v.offset().checked_add(v.length());
        if end.is_none_or(|e| e > len) {
            return Err(format!(
                "buffer view {} ({} bytes from byte {}) runs past the end of buffer {} ({len} bytes)",
                v.index(),
                v.length(),
                v.offset(),
                v.buffer().index()
            ));
        }
    }
    Ok(())
}

/// An accessor's elements lie inside its buffer view.
fn check_accessor(a: &gltf::Accessor) -> std::result::Result<(), String> {
    if a.sparse().is_some() {
        return Err(format!("accessor {} is sparse, which is not supported", a.index()));
    }
    let Some(view) = a.view() else {
        return Ok(());
    };
    let elem = a.size();
    if let Some(s) = view.stride() {
        // gltf reads each element from `stride` bytes and asserts they hold one element
        if s < elem {
            return Err(format!(
                "accessor {} has elements of {elem} bytes but its buffer view {} has a byteStride of {s}",
                a.index(),
                view.index()
            ));
        }
    }
    let stride = view.stride().unwrap_or(elem).max(elem);
    let need = match a.count() {
        0 => Some(0),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(elem))
            .and_then(|x| x.checked_add(a.offset())),
    };
    if need.is_none_or(|n| n > view.length()) {
        return Err(format!(
            "accessor {} ({} elements of {elem} bytes from byte {}) runs past its buffer view {} ({} bytes)",
            a.index(),
            a.count(),
            a.offset(),
            view.index(),
            view.length()
        ));
    }
    Ok(())
}

/// Mean linear RGB of an image (8- and 16-bit channels are sRGB-decoded; float ones are linear).
fn image_mean(data: &gltf::image::Data) -> Option<[f64; 3]> {
    use gltf::image::Format;
    let (channels, bytes_per) = match data.format {
        Format::R8 => (1, 1),
        Format::R8G8 => (2, 1),
        Format::R8G8B8 => (3, 1),
        Format::R8G8B8A8 => (4, 1),
        Format::R16 => (1, 2),
        Format::R16G16 => (2, 2),
        Format::R16G16B16 => (3, 2),
        Format::R16G16B16A16 => (4, 2),
        Format::R32G32B32FLOAT => (3, 4),
        Format::R32G32B32A32FLOAT => (4, 4),
    };
    let texel = channels * bytes_per;
    let n = data.pixels.len() / texel;
    if n == 0 {
        return None;
    }
    // a lookup table for 8-bit values keeps large textures cheap
    let lut: Vec<f64> = (0..256).map(|v| srgb_decode(v as f64 / 255.0)).collect();
    let value = |px: &[u8], c: usize| -> f64 {
        let c = if channels < 3 { 0 } else { c };
        let o = c * bytes_per;
        match bytes_per {
            1 => lut[px[o] as usize],
            2 => srgb_decode(u16::from_le_bytes([px[o], px[o + 1]]) as f64 / 65535.0),
            _ => f32::from_le_bytes([px[o], px[o + 1], px[o + 2], px[o + 3]]) as f64,
        }
    };
    let mut sum = [0.0; 3];
    for px in data.pixels.chunks_exact(texel) {
        for (c, s) in sum.iter_mut().enumerate() {
            *s += value(px, c);
        }
    }
    Some(sum.map(|s| s / n as f64))
}

// ---------------------------------------------------------------------------------------------
// PLY and STL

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

fn read_ply(bytes: &[u8], label: &Path) -> Result<Model> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};
    let mut r = std::io::Cursor::new(bytes);
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut r)
        .map_err(|e| bad(label, format!("cannot read PLY: {e}")))?;
    let scalar = |p: Option<&Property>| -> Option<(f64, bool)> {
        Some(match p? {
            Property::Float(v) => (*v as f64, true),
            Property::Double(v) => (*v, true),
            Property::Int(v) => (*v as f64, false),
            Property::UInt(v) => (*v as f64, false),
            Property::Short(v) => (*v as f64, false),
            Property::UShort(v) => (*v as f64, false),
            Property::Char(v) => (*v as f64, false),
            Property::UChar(v) => (*v as f64, false),
            _ => return None,
        })
    };
    let list = |p: Option<&Property>| -> Option<Vec<i64>> {
        Some(match p? {
            Property::ListInt(v) => v.iter().map(|&k| k as i64).collect(),
            Property::ListUInt(v) => v.iter().map(|&k| k as i64).collect(),
            Property::ListShort(v) => v.iter().map(|&k| k as i64).collect(),
            Property::ListUShort(v) => v.iter().map(|&k| k as i64).collect(),
            Property::ListChar(v) => v.iter().map(|&k| k as i64).collect(),
            Property::ListUChar(v) => v.iter().map(|&k| k as i64).collect(),
            _ => return None,
        })
    };
    let verts = ply
        .payload
        .get("vertex")
        .ok_or_else(|| bad(label, "no `vertex` element"))?;
    let mut positions = Vec::with_capacity(verts.len());
    let mut colors = Vec::new();
    for (k, v) in verts.iter().enumerate() {
        let (Some((x, _)), Some((y, _)), Some((z, _))) = (scalar(v.get("x")), scalar(v.get("y")), scalar(v.get("z")))
        else {
            return Err(bad(label, format!("vertex {} lacks numeric x, y, z", k + 1)));
        };
        positions.push(DVec3::new(x, y, z));
        if let (Some(r), Some(g), Some(b)) = (scalar(v.get("red")), scalar(v.get("green")), scalar(v.get("blue"))) {
            // uchar 0–255 or float 0–1, sRGB-encoded either way (the PLY convention)
            let c = [r, g, b].map(|(v, float)| srgb_decode(if float { v } else { v / 255.0 }) as f32);
            colors.push(c);
        }
    }
    let faces_el = ply.payload.get("face").ok_or_else(|| bad(label, "no `face` element"))?;
    let mut faces = Vec::with_capacity(faces_el.len());
    for (k, f) in faces_el.iter().enumerate() {
        let Some(ix) = list(f.get("vertex_indices")).or_else(|| list(f.get("vertex_index"))) else {
            return Err(bad(label, format!("face {} lacks a vertex_indices list", k + 1)));
        };
        if let Some(&i) = ix.iter().find(|&&i| i < 0 || i as usize >= positions.len()) {
            return Err(bad(
                label,
                format!(
                    "face {} refers to vertex {i} but the file has {} vertices",
                    k + 1,
                    positions.len()
                ),
            ));
        }
        if ix.len() >= 3 {
            faces.push(ix.iter().map(|&i| i as u32).collect::<Vec<u32>>());
        }
    }
    let triangles = triangles_of_faces(&positions, &faces);
    let colors = (colors.len() == positions.len() && !colors.is_empty()).then_some(colors);
    Ok(Model {
        parts: vec![Part {
            name: stem(label),
            mesh: TriMesh::new(positions, triangles),
            material: None,
            colors,
        }],
        ..Default::default()
    })
}

fn read_stl(bytes: &[u8], label: &Path) -> Result<Model> {
    let mut r = std::io::Cursor::new(bytes);
    let m = stl_io::read_stl(&mut r).map_err(|e| bad(label, format!("cannot read STL: {e}")))?;
    let positions: Vec<DVec3> = m
        .vertices
        .iter()
        .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let mut triangles = Vec::with_capacity(m.faces.len());
    for (k, t) in m.faces.iter().enumerate() {
        let ix = t.vertices.map(|i| i as u64);
        if ix.iter().any(|&i| i >= positions.len() as u64) {
            return Err(bad(label, format!("facet {} refers to a missing vertex", k + 1)));
        }
        triangles.push(ix.map(|i| i as u32));
    }
    Ok(Model {
        parts: vec![Part {
            name: stem(label),
            mesh: TriMesh::new(positions, triangles),
            material: None,
            colors: None,
        }],
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obj_line_counter() {
        let mut r = LineCounter::new(b"a\nb\nc");
        let mut s = String::new();
        BufRead::read_line(&mut r, &mut s).unwrap();
        assert_eq!(r.line(), 1);
        s.clear();
        BufRead::read_line(&mut r, &mut s).unwrap();
        assert_eq!(r.line(), 2);
        s.clear();
        BufRead::read_line(&mut r, &mut s).unwrap();
        assert_eq!(r.line(), 3);
        assert_eq!(
            out_of_bounds_line("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n"),
            Some(5)
        );
    }
}
