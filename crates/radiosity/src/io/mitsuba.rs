//! Exporting a scene to Mitsuba 3 (XML scene version 3.0.0 with binary PLY meshes), so that a
//! path tracer renders the same thing: the same geometry (the modeled surfaces, one mesh per
//! object and material), diffuse BSDFs with the same RGB reflectance (`twosided` where the
//! material is), area emitters with radiance E/π (Mitsuba's area emitter takes radiance and
//! emits from the front only, as a one-sided emitter of ours; a two-sided one is written as two
//! meshes back to back), and the same pinhole camera (`fov_axis = "y"`,
//! `look_at`) and image size, with a box pixel filter like ours. The sample count, the path depth
//! and Russian roulette are `$spp`, `$max_depth` and `$rr_depth` parameters
//! (`mitsuba -D spp=1024 scene.xml`).
//!
//! Orientation: Mitsuba's `look_at` gives camera +x = up × dir and its perspective camera maps +x
//! to the image's left, so screen-right is forward × up, as in our renderer (checked in
//! docs/validation-mitsuba.md: the unmirrored image agrees, the mirrored one does not).

use crate::error::{Error, Result};
use crate::geometry::polygon::triangulate;
use crate::modeling::Surfaces;
use crate::scene::{Camera, Material};
use glam::DVec3;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// What was written, for the user.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MitsubaExport {
    /// Meshes written (files under `meshes/`).
    pub meshes: usize,
    pub emitters: usize,
    /// Things Mitsuba cannot reproduce exactly.
    pub notes: Vec<String>,
}

/// A character XML 1.0 allows in a document (its `Char` production); others, such as the
/// control characters a scene's names may hold, become U+FFFD.
fn xml_char(c: char) -> char {
    let allowed = matches!(c, '\t' | '\n' | '\r' | '\u{20}'..='\u{D7FF}' | '\u{E000}'..='\u{FFFD}' | '\u{10000}'..);
    if allowed {
        c
    } else {
        '\u{FFFD}'
    }
}

/// `s` as an attribute value in double quotes.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars().map(xml_char) {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// `s` as the text of an XML comment, which may not hold `--` nor end with `-`.
fn xml_comment(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars().map(xml_char) {
        if c == '-' && out.ends_with('-') {
            out.push(' ');
        }
        out.push(c);
    }
    if out.ends_with('-') {
        out.push(' ');
    }
    out
}

fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn rgb(v: &[f64]) -> String {
    let at = |b: usize| v[b.min(v.len() - 1)];
    format!("{:?}, {:?}, {:?}", at(0), at(1), at(2))
}

/// Writes `dir/scene.xml` and `dir/meshes/*.ply` for a scene's surfaces, seen by `camera`, with
/// its `materials` (`bands` values each).
pub fn write_mitsuba(
    dir: &Path,
    camera: &Camera,
    materials: &[Material],
    bands: usize,
    surfaces: &Surfaces,
) -> Result<MitsubaExport> {
    let io_err = |e: std::io::Error, p: &Path| Error::Io {
        path: p.to_path_buf(),
        message: format!("cannot create the folder: {e}"),
        source: Some(e),
    };
    let meshes_dir = dir.join("meshes");
    std::fs::create_dir_all(&meshes_dir).map_err(|e| io_err(e, &meshes_dir))?;
    let mut report = MitsubaExport::default();

    // Step: one triangle mesh per (object, material), front surfaces only, with the normal of
    // each vertex's polygon (for the back of a two-sided emitter)
    type Group = (Vec<DVec3>, Vec<[u32; 3]>, Vec<DVec3>);
    let mut groups: BTreeMap<(usize, usize), Group> = BTreeMap::new();
    for s in surfaces.surfaces.iter().filter(|s| !s.back) {
        let Some(tris) = triangulate(&s.polygon) else { continue };
        let (pos, idx, normals) = groups.entry((s.object, s.material)).or_default();
        let base = pos.len() as u32;
        pos.extend_from_slice(&s.polygon);
        normals.extend(std::iter::repeat_n(s.normal, s.polygon.len()));
        idx.extend(
            tris.iter()
                .map(|t| [base + t[0] as u32, base + t[1] as u32, base + t[2] as u32]),
        );
    }

    // Step: the XML
    let c = camera;
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    xml.push_str("<!-- written by `radiosity export-mitsuba`; render with: mitsuba -D spp=1024 scene.xml -->\n");
    xml.push_str("<scene version=\"3.0.0\">\n");
    xml.push_str("    <default name=\"spp\" value=\"256\"/>\n");
    xml.push_str("    <default name=\"max_depth\" value=\"64\"/>\n");
    xml.push_str("    <default name=\"rr_depth\" value=\"5\"/>\n");
    xml.push_str("    <integrator type=\"path\">\n        <integer name=\"max_depth\" value=\"$max_depth\"/>\n        <integer name=\"rr_depth\" value=\"$rr_depth\"/>\n        <boolean name=\"hide_emitters\" value=\"false\"/>\n    </integrator>\n");
    let diag = surfaces.diagonal.max(1e-9);
    xml.push_str(&format!(
        "    <sensor type=\"perspective\">\n        <string name=\"fov_axis\" value=\"y\"/>\n        <float name=\"fov\" value=\"{:?}\"/>\n        <float name=\"near_clip\" value=\"{:?}\"/>\n        <float name=\"far_clip\" value=\"{:?}\"/>\n        <transform name=\"to_world\">\n            <lookat origin=\"{}\" target=\"{}\" up=\"{}\"/>\n        </transform>\n        <sampler type=\"independent\">\n            <integer name=\"sample_count\" value=\"$spp\"/>\n        </sampler>\n        <film type=\"hdrfilm\">\n            <integer name=\"width\" value=\"{}\"/>\n            <integer name=\"height\" value=\"{}\"/>\n            <string name=\"pixel_format\" value=\"rgb\"/>\n            <string name=\"component_format\" value=\"float32\"/>\n            <rfilter type=\"box\"/>\n        </film>\n    </sensor>\n",
        c.fov_y_deg,
        1e-4 * diag,
        1e3 * diag + (c.eye - c.look_at).length() * 10.0,
        rgb(&c.eye.to_array()),
        rgb(&c.look_at.to_array()),
        rgb(&c.up.to_array()),
        c.width,
        c.height
    ));
    for (k, ((object, material), (pos, idx, normals))) in groups.iter().enumerate() {
        let m = &materials[*material];
        let name = format!("{:03}-{}", k, file_safe(&surfaces.objects[*object]));
        let emits = m.emission.iter().any(|&e| e > 0.0);
        // Mitsuba's area emitter emits from the front of a shape only: a two-sided emitter is
        // written as two meshes back to back, the second turned over and set behind the first by
        // 1e-5 of the scene's size (each side is then hit first from its own side)
        let mut sides = vec![(name.clone(), pos.clone(), idx.clone())];
        if emits && m.two_sided {
            let behind = 1e-5 * diag;
            let back_pos = pos.iter().zip(normals).map(|(p, n)| *p - *n * behind).collect();
            let back_idx = idx.iter().map(|t| [t[0], t[2], t[1]]).collect();
            sides.push((format!("{name}-back"), back_pos, back_idx));
        }
        for (side, (name, pos, idx)) in sides.iter().enumerate() {
            let rel = format!("meshes/{name}.ply");
            let path = dir.join(&rel);
            super::write_atomic(&path, |w| write_ply(w, pos, idx))?;
            report.meshes += 1;
            let diffuse = format!(
                "<bsdf type=\"diffuse\">\n            <rgb name=\"reflectance\" value=\"{}\"/>\n        </bsdf>",
                rgb(&m.reflectance)
            );
            let bsdf = if m.two_sided {
                format!("<bsdf type=\"twosided\">\n            {diffuse}\n        </bsdf>")
            } else {
                diffuse
            };
            xml.push_str(&format!(
                "    <!-- object `{}`, material `{}`{} -->\n    <shape type=\"ply\" id=\"{}\">\n        <string name=\"filename\" value=\"{}\"/>\n        <boolean name=\"face_normals\" value=\"true\"/>\n        {}\n",
                xml_comment(&surfaces.objects[*object]),
                xml_comment(&m.name),
                if side == 1 { ", its back" } else { "" },
                xml_escape(name),
                xml_escape(&rel),
                bsdf
            ));
            if emits {
                let radiance: Vec<f64> = m.emission.iter().map(|e| e / std::f64::consts::PI).collect();
                xml.push_str(&format!(
                    "        <emitter type=\"area\">\n            <rgb name=\"radiance\" value=\"{}\"/>\n        </emitter>\n",
                    rgb(&radiance)
                ));
                report.emitters += 1;
            }
            xml.push_str("    </shape>\n");
        }
    }
    xml.push_str("</scene>\n");
    if bands != 3 && bands != 1 {
        report.notes.push(format!(
            "the scene has {bands} bands; the first three are written as RGB"
        ));
    }
    super::write_atomic(&dir.join("scene.xml"), |w| w.write_all(xml.as_bytes()))?;
    Ok(report)
}

fn write_ply(w: &mut dyn Write, pos: &[DVec3], idx: &[[u32; 3]]) -> std::io::Result<()> {
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        pos.len(),
        idx.len()
    )?;
    for p in pos {
        for v in [p.x, p.y, p.z] {
            w.write_all(&(v as f32).to_le_bytes())?;
        }
    }
    for t in idx {
        w.write_all(&[3])?;
        for &k in t {
            w.write_all(&(k as i32).to_le_bytes())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_made_fit_for_comments_and_attributes() {
        assert_eq!(xml_comment("a--b-"), "a- -b- ");
        assert_eq!(xml_comment("---"), "- - - ");
        assert_eq!(xml_comment("x\u{1}y"), "x\u{FFFD}y");
        assert_eq!(xml_escape("<a & \"b\">\u{0}"), "&lt;a &amp; &quot;b&quot;&gt;\u{FFFD}");
    }
}
