//! Wavefront OBJ with its MTL (tobj): every `o`/`g` (and every material change inside one, as
//! tobj splits them) is a part named after it; `Kd` is the reflectance, `Ke` the emitted
//! radiance; `v x y z r g b` vertex colours (sRGB, as MeshLab and Blender write them) are read as
//! well. Errors name the line of the OBJ or MTL file. An `mtllib` must name a file in the OBJ's
//! folder or below (unless [`ReferencedFiles::Anywhere`]); one that is refused, missing or
//! unreadable is an error (its materials, emitters included, would be lost).

use super::files::{self, ReferencedFiles};
use super::{bad, srgb_decode, stem, Faces, FileModel, FilePart, ModelMaterial};
use crate::error::Result;
use glam::DVec3;
use std::io::{BufRead, Read};
use std::path::Path;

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

/// Reads an OBJ file and its MTL: a part per object, group and material change, the faces as
/// polygons.
pub(super) fn read(bytes: &[u8], label: &Path, base: &Path, files: ReferencedFiles) -> Result<FileModel> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        bad(
            label,
            format!("not UTF-8 text (invalid byte at offset {})", e.valid_up_to()),
        )
    })?;
    // indices checked before tobj sees them: an index 0 or past the vertices overflowed its
    // arithmetic (tobj 4.0.5, `add_vertex_multi_index`; found by the fuzz target `obj`)
    if let Some(line) = out_of_bounds_line(text) {
        return Err(bad(
            label,
            format!("line {line}: a face refers to a vertex, texture coordinate or normal that does not exist (indices count from 1, or back from -1)"),
        ));
    }
    let options = tobj::LoadOptions {
        // polygons whole (models cut them as the fans tobj would)
        triangulate: false,
        // indices into the positions alone, so that faces sharing a `v` share the vertex
        // whatever their normals and texture coordinates
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // the first material library that fails (tobj keeps a later library's materials and drops
    // the error of an earlier one)
    let mtl_error: std::cell::RefCell<Option<String>> = std::cell::RefCell::new(None);
    let fail = |m: String| {
        mtl_error.borrow_mut().get_or_insert(m);
    };
    // the material libraries opened (inputs that an output must not replace)
    let opened: std::cell::RefCell<Vec<std::path::PathBuf>> = std::cell::RefCell::new(Vec::new());
    let mut reader = LineCounter::new(text.as_bytes());
    let result = tobj::load_obj_buf(&mut reader, &options, |mtl: &Path| {
        let what = format!("material library `{}`", mtl.display());
        let data = files::confine(base, mtl, files, &what)
            .and_then(|p| files::read_named(&p, &what).inspect(|_| files::note_opened(&mut opened.borrow_mut(), p)))
            .map_err(|m| {
                fail(format!(
                    "{m}; put the MTL in the OBJ's folder, or remove the `mtllib` line to give every face the \
                     default material"
                ));
                tobj::LoadError::OpenFileFailed
            })?;
        let p = base.join(mtl);
        let data = fill_colours(&data).map_err(|m| {
            fail(format!("material library {}, {m}", p.display()));
            tobj::LoadError::MaterialParseError
        })?;
        let mut r = LineCounter::new(&data);
        tobj::load_mtl_buf(&mut r).inspect_err(|e| {
            fail(format!("material library {}, line {}: {e}", p.display(), r.line()));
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
    // a material library that is refused, missing or broken is an error: its materials (emitters
    // too) would be lost
    if let Some(m) = mtl_error.take() {
        return Err(bad(label, m));
    }
    let mut model = FileModel {
        files: opened.take(),
        ..FileModel::default()
    };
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
        Err(e) => return Err(bad(label, format!("its material library cannot be read ({e})"))),
    }
    for m in models {
        let mesh = &m.mesh;
        let count = mesh.positions.len() / 3;
        let positions: Vec<DVec3> = mesh
            .positions
            .chunks_exact(3)
            .map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
            .collect();
        let idx = &mesh.indices;
        let mut faces: Vec<Vec<u32>> = Vec::with_capacity(mesh.face_arities.len().max(idx.len() / 3));
        if mesh.face_arities.is_empty() {
            // tobj leaves the arities out when every face is a triangle
            faces.extend(idx.chunks_exact(3).map(<[u32]>::to_vec));
        } else {
            let mut at = 0usize;
            for &a in &mesh.face_arities {
                let Some(face) = idx.get(at..at + a as usize) else {
                    return Err(bad(
                        label,
                        format!("object `{}`: a face runs past the end of the index list", m.name),
                    ));
                };
                faces.push(face.to_vec());
                at += a as usize;
            }
        }
        if faces.iter().flatten().any(|&i| i as usize >= count) {
            return Err(bad(
                label,
                format!("object `{}`: a face refers to a missing vertex", m.name),
            ));
        }
        let colors = (mesh.vertex_color.len() == mesh.positions.len() && !mesh.vertex_color.is_empty()).then(|| {
            mesh.vertex_color
                .chunks_exact(3)
                .map(|c| [0, 1, 2].map(|k| srgb_decode(f64::from(c[k])) as f32))
                .collect()
        });
        model.parts.push(FilePart {
            name: if m.name.is_empty() { stem(label) } else { m.name.clone() },
            positions,
            faces: Faces::Fans(faces),
            material: m.mesh.material_id.filter(|&k| k < model.materials.len()),
            colors,
        });
    }
    Ok(model)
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

    /// A texture coordinate index 0 overflowed tobj's index arithmetic (fuzz target `obj`).
    #[test]
    fn an_index_zero_is_refused_before_tobj_reads_it() {
        let text = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1/0/1 2/1/1 3/1/1\n";
        let Err(e) = read(
            text,
            Path::new("zero.obj"),
            Path::new("."),
            ReferencedFiles::InModelFolder,
        ) else {
            panic!("index 0 accepted");
        };
        let e = e.to_string();
        assert!(
            e.contains("zero.obj") && e.contains("line 5") && e.contains("does not exist"),
            "{e}"
        );
    }
}
