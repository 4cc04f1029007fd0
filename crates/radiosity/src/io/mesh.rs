//! Reading polygon meshes: Wavefront OBJ (tobj, groups and objects as named surfaces), STL
//! (stl_io, ASCII or binary), PLY (ply-rs-bw, ASCII or binary) and glTF/GLB (through
//! [`super::model`], nodes as named surfaces). Every face keeps its polygon
//! (no triangulation here) and the index of its named group.

use crate::error::{Error, Result};
use glam::DVec3;
use std::path::Path;

/// A polygon mesh with named face groups.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<DVec3>,
    /// Vertex indices of each face, counter-clockwise seen from its front.
    pub faces: Vec<Vec<u32>>,
    /// Group of each face (index into `groups`).
    pub face_group: Vec<u32>,
    /// Group names: OBJ objects or groups; one group named after the file for STL and PLY.
    pub groups: Vec<String>,
}

impl MeshData {
    /// The polygon of face `f`.
    pub fn polygon(&self, f: usize) -> Vec<DVec3> {
        self.faces[f].iter().map(|&k| self.positions[k as usize]).collect()
    }
}

fn bad(path: &Path, message: String) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        message,
        source: None,
    }
}

/// Reads a mesh by its extension (.obj, .stl, .ply).
pub fn read_mesh(path: &Path) -> Result<MeshData> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let mesh = match ext.as_deref() {
        Some("obj") => read_obj(path)?,
        Some("stl") => read_stl(path)?,
        Some("ply") => read_ply(path)?,
        Some("gltf" | "glb") => {
            // glTF through the model reader: its parts (nodes) are the groups, in world space
            let model = super::model::read_model(path)?;
            let mut out = MeshData::default();
            for part in &model.parts {
                let base = out.positions.len() as u32;
                let g = out.groups.len() as u32;
                out.groups.push(part.name.clone());
                out.positions.extend_from_slice(&part.mesh.positions);
                for t in &part.mesh.triangles {
                    out.faces.push(t.iter().map(|&k| k + base).collect());
                    out.face_group.push(g);
                }
            }
            out
        }
        _ => {
            return Err(Error::Invalid {
                message: format!("cannot tell the mesh format of '{}'", path.display()),
                hint: "give a .obj, .stl, .ply, .gltf or .glb file, or a .toml scene".into(),
            })
        }
    };
    // Step: every index in range, every face at least a triangle
    for (f, face) in mesh.faces.iter().enumerate() {
        if face.len() < 3 {
            return Err(bad(
                path,
                format!("face {} has {} vertices; a face needs at least 3", f + 1, face.len()),
            ));
        }
        if let Some(&k) = face.iter().find(|&&k| k as usize >= mesh.positions.len()) {
            return Err(bad(
                path,
                format!(
                    "face {} refers to vertex {} but the file has {} vertices",
                    f + 1,
                    k + 1,
                    mesh.positions.len()
                ),
            ));
        }
    }
    if let Some(p) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(bad(path, format!("vertex {} is not finite", p + 1)));
    }
    if mesh.faces.is_empty() {
        return Err(bad(path, "the file has no faces".into()));
    }
    Ok(mesh)
}

fn read_obj(path: &Path) -> Result<MeshData> {
    let opts = tobj::LoadOptions {
        triangulate: false,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj(path, &opts).map_err(|e| bad(path, format!("cannot read OBJ: {e}")))?;
    let mut out = MeshData::default();
    for m in models {
        let base = out.positions.len() as u32;
        let g = out.groups.len() as u32;
        out.groups.push(if m.name.is_empty() {
            format!("group{g}")
        } else {
            m.name.clone()
        });
        let p = &m.mesh.positions;
        out.positions.extend(
            p.chunks_exact(3)
                .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64)),
        );
        let idx = &m.mesh.indices;
        if m.mesh.face_arities.is_empty() {
            for t in idx.chunks_exact(3) {
                out.faces.push(t.iter().map(|&k| k + base).collect());
                out.face_group.push(g);
            }
        } else {
            let mut at = 0usize;
            for &a in &m.mesh.face_arities {
                let a = a as usize;
                let Some(face) = idx.get(at..at + a) else {
                    return Err(bad(path, "a face runs past the end of the index list".into()));
                };
                out.faces.push(face.iter().map(|&k| k + base).collect());
                out.face_group.push(g);
                at += a;
            }
        }
    }
    Ok(out)
}

fn stem(path: &Path) -> String {
    path.file_stem().and_then(|s| s.to_str()).unwrap_or("mesh").to_string()
}

fn read_stl(path: &Path) -> Result<MeshData> {
    let mut f = std::fs::File::open(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: format!("cannot open: {e}"),
        source: Some(e),
    })?;
    let m = stl_io::read_stl(&mut f).map_err(|e| bad(path, format!("cannot read STL: {e}")))?;
    Ok(MeshData {
        positions: m
            .vertices
            .iter()
            .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
            .collect(),
        faces: m
            .faces
            .iter()
            .map(|t| t.vertices.iter().map(|&k| k as u32).collect())
            .collect(),
        face_group: vec![0; m.faces.len()],
        groups: vec![stem(path)],
    })
}

fn read_ply(path: &Path) -> Result<MeshData> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};
    let f = std::fs::File::open(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: format!("cannot open: {e}"),
        source: Some(e),
    })?;
    let mut r = std::io::BufReader::new(f);
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut r)
        .map_err(|e| bad(path, format!("cannot read PLY: {e}")))?;
    let scalar = |p: Option<&Property>| -> Option<f64> {
        Some(match p? {
            Property::Float(v) => *v as f64,
            Property::Double(v) => *v,
            Property::Int(v) => *v as f64,
            Property::UInt(v) => *v as f64,
            Property::Short(v) => *v as f64,
            Property::UShort(v) => *v as f64,
            Property::Char(v) => *v as f64,
            Property::UChar(v) => *v as f64,
            _ => return None,
        })
    };
    let list = |p: Option<&Property>| -> Option<Vec<u32>> {
        Some(match p? {
            Property::ListInt(v) => v.iter().map(|&k| k.max(0) as u32).collect(),
            Property::ListUInt(v) => v.clone(),
            Property::ListShort(v) => v.iter().map(|&k| k.max(0) as u32).collect(),
            Property::ListUShort(v) => v.iter().map(|&k| k as u32).collect(),
            Property::ListChar(v) => v.iter().map(|&k| k.max(0) as u32).collect(),
            Property::ListUChar(v) => v.iter().map(|&k| k as u32).collect(),
            _ => return None,
        })
    };
    let verts = ply
        .payload
        .get("vertex")
        .ok_or_else(|| bad(path, "no `vertex` element".into()))?;
    let mut positions = Vec::with_capacity(verts.len());
    for (k, v) in verts.iter().enumerate() {
        let (Some(x), Some(y), Some(z)) = (scalar(v.get("x")), scalar(v.get("y")), scalar(v.get("z"))) else {
            return Err(bad(path, format!("vertex {} lacks numeric x, y, z", k + 1)));
        };
        positions.push(DVec3::new(x, y, z));
    }
    let faces_el = ply
        .payload
        .get("face")
        .ok_or_else(|| bad(path, "no `face` element".into()))?;
    let mut faces = Vec::with_capacity(faces_el.len());
    for (k, f) in faces_el.iter().enumerate() {
        let Some(ix) = list(f.get("vertex_indices")).or_else(|| list(f.get("vertex_index"))) else {
            return Err(bad(path, format!("face {} lacks a vertex_indices list", k + 1)));
        };
        faces.push(ix);
    }
    let n = faces.len();
    Ok(MeshData {
        positions,
        faces,
        face_group: vec![0; n],
        groups: vec![stem(path)],
    })
}
