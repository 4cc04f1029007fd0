//! The files a model names are confined to its folder unless allowed elsewhere (glTF buffers and
//! images, OBJ material libraries, through the scene loader and the view-factor meshes too);
//! only regular files within the size cap are read; a GLB's header and chunk lengths are
//! checked; a deep node hierarchy is told from a cycle.

use radiosity::io::export::glb_container;
use radiosity::io::mesh::read_mesh_with;
use radiosity::io::model::{read_model, read_model_with, ReferencedFiles, MAX_FILE_BYTES};
use radiosity::scene::{parse_str, parse_str_with};
use serde_json::json;
use std::path::{Path, PathBuf};

const ANYWHERE: ReferencedFiles = ReferencedFiles::Anywhere;

/// A triangle's three positions (36 bytes).
fn triangle_bin() -> Vec<u8> {
    [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        .iter()
        .flatten()
        .flat_map(|c| c.to_le_bytes())
        .collect()
}

/// A glTF of one triangle whose positions are in the buffer at `uri`, with an optional image.
fn gltf_with(uri: &str, image: Option<&str>) -> String {
    let mut root = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "tri", "mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": 36, "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}]
    });
    if let Some(img) = image {
        root["meshes"][0]["primitives"][0]["material"] = json!(0);
        root["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
        root["textures"] = json!([{"source": 0}]);
        root["images"] = json!([{"uri": img}]);
    }
    root.to_string()
}

/// `dir/outside.bin` (a triangle) and `dir/model/`, the model's folder.
fn layout() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let outside = d.path().join("outside.bin");
    std::fs::write(&outside, triangle_bin()).unwrap();
    let model = d.path().join("model");
    std::fs::create_dir(&model).unwrap();
    (d, outside, model)
}

fn write_gltf(folder: &Path, uri: &str) -> PathBuf {
    let p = folder.join("m.gltf");
    std::fs::write(&p, gltf_with(uri, None)).unwrap();
    p
}

fn refused(path: &Path, says: &str) {
    let e = read_model(path).unwrap_err().to_string();
    assert!(e.contains("m.gltf") && e.contains(says), "{e}");
    assert!(
        e.contains("--allow-outside-files") && e.contains("allow_outside_files=True"),
        "{e}"
    );
}

#[test]
fn gltf_buffers_outside_the_model_folder_are_refused_unless_allowed() {
    let (_d, outside, model) = layout();
    let abs = outside.display().to_string();
    let cases = [
        ("../outside.bin", "buffer 0 climbs out of the model's folder with `..`"),
        ("%2e%2e%2foutside.bin", "buffer 0 climbs out of the model's folder"),
        ("..%2Foutside.bin", "buffer 0 climbs out of the model's folder"),
        (abs.as_str(), "buffer 0 is an absolute path"),
        (&format!("file://{abs}"), "buffer 0 is a `file:` URI"),
    ];
    for (uri, says) in cases {
        let p = write_gltf(&model, uri);
        refused(&p, says);
        // the opt-in reads the file: the triangle's positions
        let m = read_model_with(&p, ANYWHERE).unwrap();
        assert_eq!(m.parts[0].mesh.positions[1].x, 1.0, "{uri}");
    }
    // a symbolic link out of the folder
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&outside, model.join("link.bin")).unwrap();
        let p = write_gltf(&model, "link.bin");
        refused(&p, "resolves, through a symbolic link, to");
        assert!(read_model_with(&p, ANYWHERE).is_ok());
    }
    // a file in the folder, or below it, reads by default
    std::fs::create_dir(model.join("sub")).unwrap();
    std::fs::write(model.join("sub/in.bin"), triangle_bin()).unwrap();
    let p = write_gltf(&model, "sub/../sub/in.bin");
    assert_eq!(read_model(&p).unwrap().parts.len(), 1);
    let p = write_gltf(&model, "sub%2Fin.bin");
    assert_eq!(read_model(&p).unwrap().parts.len(), 1);
}

#[cfg(unix)]
#[test]
fn devices_fifos_and_huge_files_are_never_read() {
    let (_d, _outside, model) = layout();
    // /dev/zero: refused as a path outside; allowed outside, still not a regular file
    let p = write_gltf(&model, "/dev/zero");
    refused(&p, "is an absolute path");
    let e = read_model_with(&p, ANYWHERE).unwrap_err().to_string();
    assert!(
        e.contains("buffer 0 cannot be read") && e.contains("not a regular file"),
        "{e}"
    );
    // a FIFO in the folder is not opened (opening it would wait for a writer)
    let fifo = model.join("fifo.bin");
    if std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        let e = read_model(&write_gltf(&model, "fifo.bin")).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
    // a model file over the cap (sparse: no disk used) is refused before it is read
    let big = model.join("big.stl");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(MAX_FILE_BYTES + 1)
        .unwrap();
    let e = read_model(&big).unwrap_err().to_string();
    assert!(
        e.contains("big.stl") && e.contains("more than the 2147483648 bytes (2 GiB)"),
        "{e}"
    );
    // a symbolic link named like a model, to a device
    let zero = model.join("zero.obj");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let e = read_model(&zero).unwrap_err().to_string();
    assert!(e.contains("zero.obj: cannot read: it is not a regular file"), "{e}");
}

#[test]
fn gltf_images_outside_the_model_folder_are_an_error_not_a_note() {
    let (d, _outside, model) = layout();
    std::fs::write(model.join("in.bin"), triangle_bin()).unwrap();
    let mut png = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&[0, 0, 0], 1, 1, image::ExtendedColorType::Rgb8)
            .unwrap();
    }
    std::fs::write(d.path().join("tex.png"), &png).unwrap();
    let p = model.join("m.gltf");
    std::fs::write(&p, gltf_with("in.bin", Some("../tex.png"))).unwrap();
    refused(&p, "image 0 climbs out of the model's folder");
    let m = read_model_with(&p, ANYWHERE).unwrap();
    assert!(m.notes.iter().all(|n| !n.contains("image")), "{:?}", m.notes);
    // a black texel: the texture was read (without it, the white factor alone)
    assert_eq!(m.materials[0].reflectance, [0.0; 3]);
    // in the folder: read by default
    std::fs::write(model.join("tex.png"), &png).unwrap();
    std::fs::write(&p, gltf_with("in.bin", Some("tex.png"))).unwrap();
    assert_eq!(read_model(&p).unwrap().materials[0].reflectance, [0.0; 3]);
}

#[test]
fn obj_material_libraries_are_confined_and_an_unreadable_one_is_an_error() {
    let (d, _outside, model) = layout();
    std::fs::write(d.path().join("x.mtl"), "newmtl lamp\nKd 0.5 0.5 0.5\nKe 4 4 4\n").unwrap();
    let obj = model.join("m.obj");
    let text = |mtl: &str| format!("mtllib {mtl}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl lamp\nf 1 2 3\n");
    std::fs::write(&obj, text("../x.mtl")).unwrap();
    let e = read_model(&obj).unwrap_err().to_string();
    assert!(
        e.contains("m.obj: material library `../x.mtl` climbs out of the model's folder")
            && e.contains("--allow-outside-files"),
        "{e}"
    );
    let m = read_model_with(&obj, ANYWHERE).unwrap();
    assert_eq!(m.materials[0].radiance, [4.0; 3]);
    // a folder named as the library: an error, never skipped
    std::fs::create_dir(model.join("dir.mtl")).unwrap();
    std::fs::write(&obj, text("dir.mtl")).unwrap();
    let e = read_model(&obj).unwrap_err().to_string();
    assert!(
        e.contains("material library `dir.mtl` cannot be read") && e.contains("directory"),
        "{e}"
    );
    // the first library that fails is the error, even when a later one reads
    std::fs::write(model.join("ok.mtl"), "newmtl lamp\nKd 0.5 0.5 0.5\n").unwrap();
    std::fs::write(&obj, format!("mtllib missing.mtl\n{}", text("ok.mtl"))).unwrap();
    let e = read_model(&obj).unwrap_err().to_string();
    assert!(e.contains("material library `missing.mtl` cannot be read"), "{e}");
}

#[test]
fn scenes_and_view_factor_meshes_confine_their_models_files_too() {
    let (d, _outside, model) = layout();
    let p = write_gltf(&model, "../outside.bin");
    let scene = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n[materials]\n\
                 g = { reflectance = 0.5 }\n[[objects]]\ntype = \"mesh\"\nmaterial = \"g\"\nfile = \"model/m.gltf\"\n";
    let e = parse_str(scene, "s.toml", Some(d.path())).unwrap_err();
    assert_eq!(e.line, 11);
    assert!(e.message.contains("climbs out of the model's folder"), "{e}");
    assert!(parse_str_with(scene, "s.toml", Some(d.path()), ANYWHERE).is_ok());
    let e = radiosity::io::mesh::read_mesh(&p).unwrap_err().to_string();
    assert!(e.contains("climbs out"), "{e}");
    assert_eq!(read_mesh_with(&p, ANYWHERE).unwrap().faces.len(), 1);
}

/// A GLB of the triangle, its BIN chunk holding the positions.
fn triangle_glb() -> Vec<u8> {
    let mut root: serde_json::Value = serde_json::from_str(&gltf_with("", None)).unwrap();
    root["buffers"][0].as_object_mut().unwrap().remove("uri");
    glb_container(root.to_string().as_bytes(), &triangle_bin())
}

#[test]
fn glb_header_and_chunk_lengths_must_agree_with_the_file() {
    let d = tempfile::tempdir().unwrap();
    let glb = triangle_glb();
    let good = d.path().join("good.glb");
    std::fs::write(&good, &glb).unwrap();
    assert_eq!(read_model(&good).unwrap().parts.len(), 1);
    let with = |name: &str, at: usize, value: u32| {
        let mut b = glb.clone();
        b[at..at + 4].copy_from_slice(&value.to_le_bytes());
        let p = d.path().join(name);
        std::fs::write(&p, b).unwrap();
        read_model(&p).unwrap_err().to_string()
    };
    let n = glb.len() as u32;
    let e = with("small.glb", 8, 20);
    assert!(
        e.contains("small.glb")
            && e.contains(&format!(
                "`length` field (bytes 8–11) is 20, but the file has {n} bytes"
            )),
        "{e}"
    );
    let e = with("large.glb", 8, n + 4);
    assert!(e.contains("large.glb") && e.contains(&format!("is {}", n + 4)), "{e}");
    let e = with("version.glb", 4, 1);
    assert!(e.contains("`version` field is 1"), "{e}");
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap());
    let e = with("chunk.glb", 12, json_len + 1000);
    assert!(e.contains("`chunkLength` field of chunk 0 (JSON, at byte 12)"), "{e}");
    let bin_at = 20 + json_len as usize;
    let e = with("bin.glb", bin_at, 1000);
    assert!(
        e.contains(&format!(
            "`chunkLength` field of chunk 1 (BIN, at byte {bin_at}) is 1000"
        )),
        "{e}"
    );
    let p = d.path().join("short.glb");
    std::fs::write(&p, &glb[..10]).unwrap();
    assert!(read_model(&p)
        .unwrap_err()
        .to_string()
        .contains("12-byte header is cut short"));
}

fn gltf_nodes(nodes: serde_json::Value, roots: &[usize]) -> String {
    let mut root: serde_json::Value = serde_json::from_str(&gltf_with("in.bin", None)).unwrap();
    root["nodes"] = nodes;
    root["scenes"] = json!([{"nodes": roots}]);
    root.to_string()
}

#[test]
fn a_deep_node_chain_is_told_from_a_cycle() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("in.bin"), triangle_bin()).unwrap();
    let p = d.path().join("m.gltf");
    let read = |text: String| {
        std::fs::write(&p, text).unwrap();
        read_model(&p).map(|m| m.parts.len()).map_err(|e| e.to_string())
    };
    // 100,000 nodes, each the child of the one before, the last with the mesh
    let n = 100_000;
    let chain: Vec<_> = (0..n)
        .map(|k| {
            if k + 1 < n {
                json!({"children": [k + 1]})
            } else {
                json!({"mesh": 0})
            }
        })
        .collect();
    let e = read(gltf_nodes(json!(chain), &[0])).unwrap_err();
    assert!(
        e.contains("node 256 is nested 257 levels deep, deeper than the 256 levels read"),
        "{e}"
    );
    assert!(!e.contains("cycle"), "{e}");
    // 256 levels read
    let chain: Vec<_> = (0..256)
        .map(|k| {
            if k < 255 {
                json!({"children": [k + 1]})
            } else {
                json!({"mesh": 0})
            }
        })
        .collect();
    assert_eq!(read(gltf_nodes(json!(chain), &[0])), Ok(1));
    // a real cycle below the root, and a node with two parents
    let cycle = json!([{"children": [1]}, {"children": [2]}, {"children": [1], "mesh": 0}]);
    let e = read(gltf_nodes(cycle, &[0])).unwrap_err();
    assert!(
        e.contains("node 1 is its own ancestor: the node hierarchy has a cycle"),
        "{e}"
    );
    let shared = json!([{"children": [2]}, {"children": [2]}, {"mesh": 0}]);
    let e = read(gltf_nodes(shared, &[0, 1])).unwrap_err();
    assert!(e.contains("node 2 is reached twice"), "{e}");
}

#[test]
fn the_files_a_model_names_are_inputs_an_output_must_not_replace() {
    use radiosity::io::inputs::check_outputs;
    let (d, _outside, model) = layout();
    std::fs::write(model.join("in.bin"), triangle_bin()).unwrap();
    std::fs::write(model.join("tex.png"), b"not an image").unwrap();
    let gltf = model.join("m.gltf");
    std::fs::write(&gltf, gltf_with("in.bin", Some("tex.png"))).unwrap();
    let m = read_model(&gltf).unwrap();
    assert_eq!(m.files.len(), 2, "{:?}", m.files);
    assert!(
        m.files[0].ends_with("in.bin") && m.files[1].ends_with("tex.png"),
        "{:?}",
        m.files
    );
    let mtl = model.join("lib.mtl");
    std::fs::write(&mtl, "newmtl lamp\nKd 0.5 0.5 0.5\n").unwrap();
    let obj = model.join("m.obj");
    std::fs::write(
        &obj,
        "mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl lamp\nf 1 2 3\n",
    )
    .unwrap();
    assert!(read_model(&obj).unwrap().files[0].ends_with("lib.mtl"));
    assert!(read_mesh_with(&gltf, ReferencedFiles::default()).unwrap().files.len() == 2);
    // a scene's mesh objects: the files their models name are inputs, by any path
    let scene = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n[materials]\n\
                 g = { reflectance = 0.5 }\n[[objects]]\ntype = \"mesh\"\nmaterial = \"g\"\nfile = \"model/m.gltf\"\n\
                 [[objects]]\ntype = \"mesh\"\nmaterial = \"g\"\nfile = \"model/m.obj\"\n";
    let s = parse_str(scene, "s.toml", Some(d.path())).unwrap();
    let inputs = s.mesh_files();
    assert_eq!(inputs.len(), 5, "{inputs:?}");
    for name in ["in.bin", "tex.png", "lib.mtl"] {
        let by_other_path = d.path().join("model/./").join(name);
        let e = check_outputs(&[&by_other_path], &inputs).unwrap_err().to_string();
        assert!(e.contains("would replace the input"), "{e}");
    }
    assert!(check_outputs(&[&model.join("new.png")], &inputs).is_ok());
}
