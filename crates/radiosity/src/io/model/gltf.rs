//! glTF 2.0 and GLB (gltf): the default scene's nodes with their transforms (matrix or TRS,
//! composed down the hierarchy); each primitive of a node's mesh is a part named after the node
//! (or the mesh). Reflectance is `baseColorFactor` times the mean of `baseColorTexture` (decoded
//! from sRGB and averaged in linear light); emitted radiance is `emissiveFactor` times
//! `KHR_materials_emissive_strength` (times the mean of `emissiveTexture`); `doubleSided` makes
//! the material two-sided. `COLOR_0` is read (linear, as the format defines it), and the first
//! perspective camera, if any, is kept. What the gltf crate indexes unchecked is checked first,
//! so that a broken file is an error, never a panic: a GLB's header and chunk lengths, the
//! accessors and buffer views; the node hierarchy is walked without recursion, to a depth of
//! [`MAX_NODE_DEPTH`]. The files that buffers and images name are read here (the gltf crate is
//! given no folder to read from), where [`files`](super::files) allows.

use super::files::{self, ReferencedFiles};
use super::{bad, srgb_decode, Faces, FileModel, FilePart, ModelCamera, ModelMaterial};
use crate::error::Result;
use crate::modeling::trimesh::TriMesh;
use glam::{DMat4, DVec3};
use std::path::{Path, PathBuf};

/// Deepest node hierarchy read (the root's children are at depth 1).
pub const MAX_NODE_DEPTH: usize = 256;

/// Reads a glTF 2.0 or GLB file: a part per primitive of each node's mesh, in world space.
pub(super) fn read(bytes: &[u8], label: &Path, base: &Path, files: ReferencedFiles) -> Result<FileModel> {
    let err = |m: String| bad(label, m);
    check_glb(bytes).map_err(|m| err(format!("not a valid GLB (binary glTF) file: {m}")))?;
    // parse, check what the gltf crate's own validation indexes unchecked, then validate
    let unchecked =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| err(format!("not a valid glTF 2.0 file: {e}")))?;
    precheck(unchecked.document.as_json()).map_err(|m| err(format!("not a valid glTF 2.0 file: {m}")))?;
    let blob = unchecked.blob;
    let document = gltf::Document::from_json(unchecked.document.into_json())
        .map_err(|e| err(format!("not a valid glTF 2.0 file: {e}")))?;
    let mut model = FileModel::default();
    let buffers = read_buffers(&document, base, files, blob, &mut model.files).map_err(err)?;
    check_views(&document, &buffers).map_err(err)?;
    (model.materials, model.notes) = read_materials(&document, base, files, &buffers, &mut model.files).map_err(err)?;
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
    // (node, parent's world transform, depth, parent)
    let mut stack: Vec<(gltf::Node, DMat4, usize, Option<usize>)> =
        roots.into_iter().rev().map(|n| (n, DMat4::IDENTITY, 0, None)).collect();
    let mut visited = vec![false; document.nodes().len()];
    // the parent each node was first reached from, to tell a cycle from a node with two parents
    let mut parent_of: Vec<Option<usize>> = vec![None; document.nodes().len()];
    while let Some((node, parent, depth, from)) = stack.pop() {
        if std::mem::replace(&mut visited[node.index()], true) {
            return Err(err(reached_twice(node.index(), from, &parent_of)));
        }
        parent_of[node.index()] = from;
        if depth >= MAX_NODE_DEPTH {
            return Err(err(format!(
                "node {} is nested {} levels deep, deeper than the {MAX_NODE_DEPTH} levels read",
                node.index(),
                depth + 1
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
                model.parts.push(FilePart {
                    name: name.clone(),
                    positions: mesh.positions,
                    faces: Faces::Triangles(mesh.triangles),
                    material: Some(material),
                    colors,
                });
            }
        }
        let children: Vec<gltf::Node> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world, depth + 1, Some(node.index())));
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

/// A result whose error is a message (the caller names the file).
type Maybe<T> = std::result::Result<T, String>;

/// The materials (texture means decoded once per image), and notes on images that do not
/// decode; the image files read are added to `opened`.
fn read_materials(
    document: &gltf::Document,
    base: &Path,
    files: ReferencedFiles,
    buffers: &[gltf::buffer::Data],
    opened: &mut Vec<PathBuf>,
) -> Maybe<(Vec<ModelMaterial>, Vec<String>)> {
    let mut image_means: Vec<Option<Option<[f64; 3]>>> = vec![None; document.images().len()];
    let mut texture_mean = |tex: gltf::texture::Texture, model_notes: &mut Vec<String>| -> Maybe<Option<[f64; 3]>> {
        let img = tex.source();
        let k = img.index();
        if let Some(m) = image_means[k] {
            return Ok(m);
        }
        let mean = match read_image(&img, base, files, buffers, opened)? {
            Ok(data) => image_mean(&data),
            Err(e) => {
                model_notes.push(format!("image {k} cannot be decoded ({e}); its factor alone is used"));
                None
            }
        };
        image_means[k] = Some(mean);
        Ok(mean)
    };
    let mut materials = Vec::new();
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
        materials.push(ModelMaterial {
            name: m.name().map_or(format!("material{k}"), str::to_string),
            reflectance: rho,
            radiance,
            two_sided: m.double_sided(),
        });
    }
    Ok((materials, notes))
}

/// Why node `k` is reached a second time, now from `from`: it is an ancestor of `from` (a
/// cycle), or it has two parents (glTF allows one). `parent_of` holds the parent each node was
/// first reached from (a tree, so the walk up ends).
fn reached_twice(k: usize, from: Option<usize>, parent_of: &[Option<usize>]) -> String {
    let mut at = from;
    while let Some(p) = at {
        if p == k {
            return format!("node {k} is its own ancestor: the node hierarchy has a cycle");
        }
        at = parent_of[p];
    }
    format!("node {k} is reached twice (it has two parents, or is listed twice): each node may have one parent")
}

/// A GLB's header and chunks (glTF 2.0, section 4.4): the header's `length` is the file's
/// length, and the chunks' lengths add up to it. The gltf crate trusts the header's `length`.
fn check_glb(bytes: &[u8]) -> Maybe<()> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(format!(
            "its 12-byte header is cut short: the file has {} bytes",
            bytes.len()
        ));
    };
    if version != 2 {
        return Err(format!(
            "the header's `version` field is {version}; this reads GLB version 2 (glTF 2.0)"
        ));
    }
    if length as usize != bytes.len() {
        return Err(format!(
            "the header's `length` field (bytes 8–11) is {length}, but the file has {} bytes",
            bytes.len()
        ));
    }
    let mut at = 12usize;
    let mut chunk = 0;
    while at < bytes.len() {
        let kind = if chunk == 0 { "JSON" } else { "BIN" };
        let Some(len) = word(at).filter(|_| bytes.len() - at >= 8) else {
            return Err(format!(
                "chunk {chunk} starts at byte {at} but its 8-byte header does not fit in the {} bytes of the file",
                bytes.len()
            ));
        };
        let left = bytes.len() - at - 8;
        if len as usize > left {
            return Err(format!(
                "the `chunkLength` field of chunk {chunk} ({kind}, at byte {at}) is {len}, but {left} bytes follow its header"
            ));
        }
        at += 8 + len as usize;
        chunk += 1;
    }
    if chunk == 0 {
        return Err("it has no JSON chunk after its header".into());
    }
    Ok(())
}

/// The data of every buffer: the GLB's BIN chunk, a `data:` URI, or a file in the model's
/// folder (as `files` allows), at least the buffer's `byteLength` long; the files read are
/// added to `opened`.
fn read_buffers(
    document: &gltf::Document,
    base: &Path,
    files: ReferencedFiles,
    mut blob: Option<Vec<u8>>,
    opened: &mut Vec<PathBuf>,
) -> Maybe<Vec<gltf::buffer::Data>> {
    let mut out = Vec::with_capacity(document.buffers().len());
    for b in document.buffers() {
        let what = format!("buffer {}", b.index());
        let external = match b.source() {
            gltf::buffer::Source::Uri(uri) => files::uri_path(base, uri, files, &what)?,
            gltf::buffer::Source::Bin => None,
        };
        let data = match external {
            Some(path) => {
                let mut bytes = files::read_named(&path, &what)?;
                files::note_opened(opened, path);
                // as the gltf crate pads the buffers it reads
                bytes.resize(bytes.len().next_multiple_of(4), 0);
                gltf::buffer::Data(bytes)
            }
            // a BIN chunk or a data: URI: no file is read (no folder is given)
            None => gltf::buffer::Data::from_source_and_blob(b.source(), None, &mut blob)
                .map_err(|e| format!("cannot load {what}: {e}"))?,
        };
        if data.len() < b.length() {
            return Err(format!(
                "{what} has {} bytes, fewer than its byteLength of {}",
                data.len(),
                b.length()
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// An image's pixels: from a buffer view, a `data:` URI, or a file in the model's folder (as
/// `files` allows). A file that is refused or cannot be read is an error; bytes that do not
/// decode are the inner error (a note: the factor alone is used). A file read is added to
/// `opened`.
fn read_image(
    img: &gltf::Image,
    base: &Path,
    files: ReferencedFiles,
    buffers: &[gltf::buffer::Data],
    opened: &mut Vec<PathBuf>,
) -> Maybe<Maybe<gltf::image::Data>> {
    let what = format!("image {}", img.index());
    let gltf::image::Source::Uri { uri, mime_type } = img.source() else {
        return Ok(gltf::image::Data::from_source(img.source(), Some(base), buffers).map_err(|e| e.to_string()));
    };
    let Some(path) = files::uri_path(base, uri, files, &what)? else {
        // a data: URI; the folder is given only because gltf asks for one, and is not read
        return Ok(gltf::image::Data::from_source(img.source(), Some(base), buffers).map_err(|e| e.to_string()));
    };
    let bytes = files::read_named(&path, &what)?;
    let format = match mime_type {
        Some("image/png") => Some(image::ImageFormat::Png),
        Some("image/jpeg") => Some(image::ImageFormat::Jpeg),
        _ => image::ImageFormat::from_path(&path).ok(),
    };
    files::note_opened(opened, path);
    let decoded = match format {
        Some(f) => image::load_from_memory_with_format(&bytes, f),
        None => image::load_from_memory(&bytes),
    };
    Ok(decoded.map_err(|e| e.to_string()).and_then(image_data))
}

/// A decoded image as the gltf crate holds one.
fn image_data(image: image::DynamicImage) -> Maybe<gltf::image::Data> {
    use gltf::image::Format;
    use image::DynamicImage as D;
    let format = match image {
        D::ImageLuma8(_) => Format::R8,
        D::ImageLumaA8(_) => Format::R8G8,
        D::ImageRgb8(_) => Format::R8G8B8,
        D::ImageRgba8(_) => Format::R8G8B8A8,
        D::ImageLuma16(_) => Format::R16,
        D::ImageLumaA16(_) => Format::R16G16,
        D::ImageRgb16(_) => Format::R16G16B16,
        D::ImageRgba16(_) => Format::R16G16B16A16,
        D::ImageRgb32F(_) => Format::R32G32B32FLOAT,
        D::ImageRgba32F(_) => Format::R32G32B32A32FLOAT,
        _ => return Err("its pixel format is not one glTF textures have".into()),
    };
    let (width, height) = (image.width(), image.height());
    Ok(gltf::image::Data {
        pixels: image.into_bytes(),
        format,
        width,
        height,
    })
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
