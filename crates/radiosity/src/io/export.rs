//! Writing triangle meshes with optional vertex colours and named groups — Wavefront OBJ, PLY,
//! STL and GLB — and per-element tables (CSV, NPY). Every file is written atomically.
//!
//! Colours are given as linear RGB and each format gets them in its own convention, so that
//! every viewer shows what the renderer shows:
//! - **GLB**: `COLOR_0` as linear floats (the glTF definition) on a `KHR_materials_unlit`
//!   material with a white base colour, so viewers display the colours as they are, unshaded;
//! - **PLY**: `red green blue` as 8-bit sRGB (what MeshLab and Blender read);
//! - **OBJ**: `v x y z r g b` with sRGB values in [0, 1] (the MeshLab / Blender extension);
//! - **STL** has no colours and no names: the geometry alone.
//!
//! Groups become glTF nodes (one mesh each, with its own vertices), OBJ `o` objects, and are
//! merged in PLY and STL.

use crate::error::{Error, Result};
use crate::modeling::trimesh::TriMesh;
use glam::DVec3;
use serde_json::json;
use std::io::Write;
use std::ops::Range;
use std::path::Path;

/// A triangle mesh to write.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportMesh {
    pub mesh: TriMesh,
    /// Linear RGB per vertex (display values, 0–1), if any.
    pub colors: Option<Vec<[f32; 3]>>,
    /// Named groups as ranges of consecutive triangles, covering every triangle.
    pub groups: Vec<(String, Range<usize>)>,
}

impl ExportMesh {
    /// An imported model as it is: one group per part, and its vertex colours when every part
    /// has them.
    pub fn of_model(model: &super::model::Model) -> ExportMesh {
        let mut out = ExportMesh::default();
        let all_colored = model.parts.iter().all(|p| p.colors.is_some());
        let mut colors = Vec::new();
        for part in &model.parts {
            let start = out.mesh.triangles.len();
            out.mesh.append(&part.mesh);
            if let (true, Some(c)) = (all_colored, &part.colors) {
                colors.extend_from_slice(c);
            }
            out.groups.push((part.name.clone(), start..out.mesh.triangles.len()));
        }
        out.colors = all_colored.then_some(colors);
        out
    }
}

/// Mesh output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    Obj,
    Ply,
    Stl,
    Glb,
}

impl MeshFormat {
    /// The format named by a path's extension.
    pub fn from_path(path: &Path) -> Result<MeshFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("obj") => Ok(MeshFormat::Obj),
            Some("ply") => Ok(MeshFormat::Ply),
            Some("stl") => Ok(MeshFormat::Stl),
            Some("glb") => Ok(MeshFormat::Glb),
            other => Err(Error::Invalid {
                message: format!(
                    "cannot tell the mesh format of '{}' (extension {})",
                    path.display(),
                    other.map_or("missing".to_string(), |e| format!("'.{e}'"))
                ),
                hint: "name the file .glb, .ply, .obj or .stl".into(),
            }),
        }
    }
}

/// The sRGB encoding of a linear value, clamped to [0, 1].
fn srgb(x: f32) -> f32 {
    crate::render::srgb_encode(x.clamp(0.0, 1.0))
}

/// Writes a mesh in the format of the path's extension.
pub fn write_mesh(path: &Path, m: &ExportMesh) -> Result<()> {
    let format = MeshFormat::from_path(path)?;
    if let Some(c) = &m.colors {
        if c.len() != m.mesh.positions.len() {
            return Err(Error::Invalid {
                message: format!("{} colours for {} vertices", c.len(), m.mesh.positions.len()),
                hint: "give one colour per vertex".into(),
            });
        }
    }
    let n = m.mesh.positions.len() as u32;
    if m.mesh.triangles.iter().flatten().any(|&k| k >= n) {
        return Err(Error::Invalid {
            message: "a triangle refers to a vertex that does not exist".into(),
            hint: "check the mesh's indices".into(),
        });
    }
    match format {
        MeshFormat::Obj => super::write_atomic(path, |w| write_obj(w, m)),
        MeshFormat::Ply => super::write_atomic(path, |w| write_ply(w, m)),
        MeshFormat::Stl => super::write_atomic(path, |w| write_stl(w, m)),
        MeshFormat::Glb => {
            let bytes = glb_bytes(m);
            super::write_atomic(path, |w| w.write_all(&bytes))
        }
    }
}

fn groups(m: &ExportMesh) -> Vec<(String, Range<usize>)> {
    if m.groups.is_empty() {
        vec![("mesh".to_string(), 0..m.mesh.triangles.len())]
    } else {
        m.groups.clone()
    }
}

fn write_obj(w: &mut dyn Write, m: &ExportMesh) -> std::io::Result<()> {
    writeln!(
        w,
        "# radiosity: {} vertices, {} triangles",
        m.mesh.positions.len(),
        m.mesh.triangles.len()
    )?;
    if m.colors.is_some() {
        writeln!(w, "# vertex colours after x y z: sRGB in [0, 1]")?;
    }
    for (k, p) in m.mesh.positions.iter().enumerate() {
        match &m.colors {
            Some(c) => {
                let [r, g, b] = c[k].map(srgb);
                writeln!(w, "v {:?} {:?} {:?} {r:.6} {g:.6} {b:.6}", p.x, p.y, p.z)?
            }
            None => writeln!(w, "v {:?} {:?} {:?}", p.x, p.y, p.z)?,
        }
    }
    for (name, range) in groups(m) {
        // OBJ names end at whitespace
        let name: String = name.chars().map(|c| if c.is_whitespace() { '_' } else { c }).collect();
        writeln!(w, "o {name}")?;
        for t in &m.mesh.triangles[range] {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
    }
    Ok(())
}

fn write_ply(w: &mut dyn Write, m: &ExportMesh) -> std::io::Result<()> {
    writeln!(w, "ply\nformat binary_little_endian 1.0\ncomment radiosity")?;
    writeln!(w, "element vertex {}", m.mesh.positions.len())?;
    writeln!(w, "property float x\nproperty float y\nproperty float z")?;
    if m.colors.is_some() {
        writeln!(w, "property uchar red\nproperty uchar green\nproperty uchar blue")?;
    }
    writeln!(w, "element face {}", m.mesh.triangles.len())?;
    writeln!(w, "property list uchar int vertex_indices\nend_header")?;
    for (k, p) in m.mesh.positions.iter().enumerate() {
        for v in [p.x, p.y, p.z] {
            w.write_all(&(v as f32).to_le_bytes())?;
        }
        if let Some(c) = &m.colors {
            let rgb = c[k].map(|x| (srgb(x) * 255.0 + 0.5).floor() as u8);
            w.write_all(&rgb)?;
        }
    }
    for t in &m.mesh.triangles {
        w.write_all(&[3])?;
        for &k in t {
            w.write_all(&(k as i32).to_le_bytes())?;
        }
    }
    Ok(())
}

fn write_stl(w: &mut dyn Write, m: &ExportMesh) -> std::io::Result<()> {
    let tris: Vec<stl_io::Triangle> = (0..m.mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = m.mesh.corners(t);
            let n = (b - a).cross(c - a).normalize_or_zero();
            let v = |p: DVec3| stl_io::Vertex::new([p.x as f32, p.y as f32, p.z as f32]);
            stl_io::Triangle {
                normal: stl_io::Normal::new([n.x as f32, n.y as f32, n.z as f32]),
                vertices: [v(a), v(b), v(c)],
            }
        })
        .collect();
    let mut w = w;
    stl_io::write_stl(&mut w, tris.iter())
}

/// The GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded).
pub fn glb_container(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.len() + pad(bin.len());
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.extend(std::iter::repeat_n(b' ', pad(json.len())));
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.extend(std::iter::repeat_n(0u8, pad(bin.len())));
    }
    out
}

/// A mesh as a binary glTF (GLB) file in memory: what [`write_mesh`] writes for `.glb`.
pub fn glb_bytes(m: &ExportMesh) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    let mut view = |bin: &mut Vec<u8>, data: &[u8], target: u32| -> usize {
        let offset = bin.len();
        bin.extend_from_slice(data);
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len(), "target": target}));
        views.len() - 1
    };
    for (name, range) in groups(m) {
        // Step: the group's own vertices, in order of first use
        let mut remap = vec![u32::MAX; m.mesh.positions.len()];
        let mut used: Vec<u32> = Vec::new();
        let mut indices: Vec<u32> = Vec::with_capacity(range.len() * 3);
        for t in &m.mesh.triangles[range] {
            for &k in t {
                if remap[k as usize] == u32::MAX {
                    remap[k as usize] = used.len() as u32;
                    used.push(k);
                }
                indices.push(remap[k as usize]);
            }
        }
        if indices.is_empty() {
            continue;
        }
        // Step: positions with their bounds (required by glTF), colours, indices
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        let mut pos = Vec::with_capacity(used.len() * 12);
        for &k in &used {
            let p = m.mesh.positions[k as usize];
            for (a, v) in [p.x, p.y, p.z].into_iter().enumerate() {
                let v = v as f32;
                lo[a] = lo[a].min(v);
                hi[a] = hi[a].max(v);
                pos.extend_from_slice(&v.to_le_bytes());
            }
        }
        let pv = view(&mut bin, &pos, 34962);
        accessors.push(
            json!({"bufferView": pv, "componentType": 5126, "count": used.len(), "type": "VEC3",
            "min": lo, "max": hi}),
        );
        let mut attributes = json!({"POSITION": accessors.len() - 1});
        if let Some(c) = &m.colors {
            let mut col = Vec::with_capacity(used.len() * 12);
            for &k in &used {
                for v in c[k as usize] {
                    col.extend_from_slice(&v.clamp(0.0, 1.0).to_le_bytes());
                }
            }
            let cv = view(&mut bin, &col, 34962);
            accessors.push(json!({"bufferView": cv, "componentType": 5126, "count": used.len(), "type": "VEC3"}));
            attributes["COLOR_0"] = json!(accessors.len() - 1);
        }
        let ix: Vec<u8> = indices.iter().flat_map(|k| k.to_le_bytes()).collect();
        let iv = view(&mut bin, &ix, 34963);
        accessors.push(json!({"bufferView": iv, "componentType": 5125, "count": indices.len(), "type": "SCALAR"}));
        meshes.push(
            json!({"name": name, "primitives": [{"attributes": attributes, "indices": accessors.len() - 1,
            "material": 0, "mode": 4}]}),
        );
        nodes.push(json!({"name": name, "mesh": meshes.len() - 1}));
    }
    let material = if m.colors.is_some() {
        json!({"name": "baked light (unlit vertex colours)",
            "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "extensions": {"KHR_materials_unlit": {}}})
    } else {
        json!({"name": "default", "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 1.0}})
    };
    let mut root = json!({
        "asset": {"version": "2.0", "generator": "radiosity"},
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [material],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors,
    });
    if m.colors.is_some() {
        root["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    }
    let text = serde_json::to_vec(&root).expect("a JSON value always serializes");
    glb_container(&text, &bin)
}

/// Per-element data: what CSV and NPY exports hold.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ElementTable {
    /// Object names, indexed by `object`.
    pub objects: Vec<String>,
    /// Object of each element.
    pub object: Vec<u32>,
    pub area: Vec<f64>,
    pub normal: Vec<DVec3>,
    pub centroid: Vec<DVec3>,
    /// Values per element and band, element-major.
    pub values: Vec<f64>,
    pub bands: usize,
}

impl ElementTable {
    /// Column names, in the order of the NPY columns (CSV adds `object_name` after `object`).
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["object", "area", "nx", "ny", "nz", "cx", "cy", "cz"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let names = ["r", "g", "b"];
        for b in 0..self.bands {
            c.push(if self.bands == 3 {
                format!("B_{}", names[b])
            } else {
                format!("B_{b}")
            });
        }
        c
    }

    fn row(&self, i: usize) -> Vec<f64> {
        let (n, c) = (self.normal[i], self.centroid[i]);
        let mut r = vec![self.object[i] as f64, self.area[i], n.x, n.y, n.z, c.x, c.y, c.z];
        r.extend_from_slice(&self.values[i * self.bands..(i + 1) * self.bands]);
        r
    }
}

/// Element table formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    Csv,
    Npy,
}

impl TableFormat {
    pub fn from_path(path: &Path) -> Option<TableFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "csv" => Some(TableFormat::Csv),
            "npy" => Some(TableFormat::Npy),
            _ => None,
        }
    }
}

/// Writes an element table: CSV with a header row (and object names), or NPY float64 of shape
/// (elements, 8 + bands) with the columns of [`ElementTable::columns`].
pub fn write_elements(path: &Path, t: &ElementTable) -> Result<()> {
    let Some(format) = TableFormat::from_path(path) else {
        return Err(Error::Invalid {
            message: format!("cannot tell the table format of '{}'", path.display()),
            hint: "name the file .csv or .npy".into(),
        });
    };
    let cols = t.columns();
    let n = t.area.len();
    super::write_atomic(path, |w| match format {
        TableFormat::Csv => {
            let mut header = cols.clone();
            header.insert(1, "object_name".into());
            writeln!(w, "{}", header.join(","))?;
            for i in 0..n {
                let r = t.row(i);
                let name = &t.objects[t.object[i] as usize];
                let name = if name.contains([',', '"', '\n']) {
                    format!("\"{}\"", name.replace('"', "\"\""))
                } else {
                    name.clone()
                };
                write!(w, "{},{name}", t.object[i])?;
                for v in &r[1..] {
                    write!(w, ",{v:?}")?;
                }
                writeln!(w)?;
            }
            Ok(())
        }
        TableFormat::Npy => {
            use npyz::WriterBuilder;
            let mut out = npyz::WriteOptions::<f64>::new()
                .default_dtype()
                .shape(&[n as u64, cols.len() as u64])
                .writer(w)
                .begin_nd()?;
            for i in 0..n {
                out.extend(t.row(i))?;
            }
            out.finish()
        }
    })
}
