//! STL (stl_io, ASCII or binary): triangles, one part named after the file, no material.

use super::{bad, stem, Faces, FileModel, FilePart};
use crate::error::Result;
use glam::DVec3;
use std::path::Path;

/// Reads an STL file: one part named after the file.
pub(super) fn read(bytes: &[u8], label: &Path) -> Result<FileModel> {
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
    Ok(FileModel {
        parts: vec![FilePart {
            name: stem(label),
            positions,
            faces: Faces::Triangles(triangles),
            material: None,
            colors: None,
        }],
        ..Default::default()
    })
}
