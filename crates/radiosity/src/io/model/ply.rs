//! PLY (ply-rs-bw, ASCII or binary): `x y z`, faces of any number of corners, `red green blue`
//! (uchar sRGB or float); one part named after the file, no material.

use super::{bad, srgb_decode, stem, Faces, FileModel, FilePart};
use crate::error::Result;
use glam::DVec3;
use std::path::Path;

/// Reads a PLY file: one part named after the file, its faces as given.
pub(super) fn read(bytes: &[u8], label: &Path) -> Result<FileModel> {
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
        if ix.len() < 3 {
            return Err(bad(
                label,
                format!("face {} has {} vertices; a face needs at least 3", k + 1, ix.len()),
            ));
        }
        faces.push(ix.iter().map(|&i| i as u32).collect::<Vec<u32>>());
    }
    let colors = (colors.len() == positions.len() && !colors.is_empty()).then_some(colors);
    Ok(FileModel {
        parts: vec![FilePart {
            name: stem(label),
            positions,
            faces: Faces::Polygons(faces),
            material: None,
            colors,
        }],
        ..Default::default()
    })
}
