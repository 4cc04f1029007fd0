//! Polygon meshes for view factors: the faces of a model file (OBJ, STL, PLY, glTF/GLB), each
//! kept whole (no triangulation here) with the index of its named group. The files are read by
//! the model readers' parsers ([`super::model`]), so a file reads the same, and fails with the
//! same located error, as a model and as a view-factor mesh.

use super::model::{self, ModelFormat, ReferencedFiles};
use crate::error::{Error, Result};
use glam::DVec3;
use std::path::{Path, PathBuf};

/// A polygon mesh with named face groups.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<DVec3>,
    /// Vertex indices of each face, counter-clockwise seen from its front.
    pub faces: Vec<Vec<u32>>,
    /// Group of each face (index into `groups`).
    pub face_group: Vec<u32>,
    /// Group names: OBJ objects or groups, glTF nodes; one group named after the file for STL
    /// and PLY.
    pub groups: Vec<String>,
    /// The files the model file names that its reader opened (an OBJ's MTL, a glTF's buffers
    /// and images): inputs that an output must not replace.
    pub files: Vec<PathBuf>,
}

impl MeshData {
    /// The polygon of face `f`.
    pub fn polygon(&self, f: usize) -> Vec<DVec3> {
        self.faces[f].iter().map(|&k| self.positions[k as usize]).collect()
    }
}

/// Reads a mesh by its extension (.obj, .stl, .ply, .gltf, .glb): a group per part of the model
/// (glTF: in world space). The files it names must be in its folder or below.
pub fn read_mesh(path: &Path) -> Result<MeshData> {
    read_mesh_with(path, ReferencedFiles::default())
}

/// [`read_mesh`], with the files the model names taken as `files` says.
pub fn read_mesh_with(path: &Path, files: ReferencedFiles) -> Result<MeshData> {
    let Some(format) = ModelFormat::from_path(path) else {
        return Err(Error::Invalid {
            message: format!("cannot tell the mesh format of '{}'", path.display()),
            hint: "give a .obj, .stl, .ply, .gltf or .glb file, or a .toml scene".into(),
        });
    };
    let bytes = model::read_bytes(path)?;
    let file = model::read_file_model(&bytes, format, path, &model::folder(path), files)?;
    let mut out = MeshData {
        files: file.files,
        ..MeshData::default()
    };
    for part in file.parts.into_iter().filter(|p| !p.faces.is_empty()) {
        let first = out.positions.len() as u32;
        let g = out.groups.len() as u32;
        out.groups.push(part.name);
        out.positions.extend(part.positions);
        for face in part.faces.each() {
            out.faces.push(face.iter().map(|&k| k + first).collect());
            out.face_group.push(g);
        }
    }
    if out.faces.is_empty() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            message: "the file has no faces".into(),
            source: None,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ply(face: &str) -> String {
        format!(
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
             element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n{face}\n"
        )
    }

    #[test]
    fn a_file_reads_the_same_as_a_mesh_and_as_a_model() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("quad.ply");
        std::fs::write(&p, ply("4 0 1 2 3")).unwrap();
        let mesh = read_mesh(&p).unwrap();
        assert_eq!(mesh.faces, vec![vec![0, 1, 2, 3]]);
        assert_eq!(mesh.groups, ["quad"]);
        assert_eq!(model::read_model(&p).unwrap().parts[0].mesh.triangles.len(), 2);
        // a negative index, and a face of two corners: the same located error from both
        for (face, says) in [
            ("3 0 1 -1", "face 1 refers to vertex -1"),
            ("2 0 1", "face 1 has 2 vertices"),
        ] {
            std::fs::write(&p, ply(face)).unwrap();
            let as_mesh = read_mesh(&p).unwrap_err().to_string();
            let as_model = model::read_model(&p).unwrap_err().to_string();
            assert!(as_mesh.contains(says), "{as_mesh}");
            assert_eq!(as_mesh, as_model);
        }
    }

    #[test]
    fn obj_polygons_stay_whole_and_models_cut_them_as_fans() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("pent.obj");
        std::fs::write(
            &p,
            "o pent\nv 0 0 0\nv 1 0 0\nv 1.5 1 0\nv 0.5 1.5 0\nv -0.5 1 0\nf 1 2 3 4 5\n",
        )
        .unwrap();
        let mesh = read_mesh(&p).unwrap();
        assert_eq!(
            (mesh.faces.clone(), mesh.groups.clone()),
            (vec![vec![0, 1, 2, 3, 4]], vec!["pent".to_string()])
        );
        let model = model::read_model(&p).unwrap();
        assert_eq!(model.parts[0].mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    }
}
