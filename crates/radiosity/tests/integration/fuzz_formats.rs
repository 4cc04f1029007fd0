//! Property tests (proptest) that run in CI: corrupted copies of small valid files of every
//! importer (OBJ, MTL, glTF, GLB, PLY, STL) and of a scene file must give a model or an error,
//! never a panic. Byte mutations (replace, delete, duplicate, truncate) and, for glTF, structured
//! ones (a number anywhere in the JSON set to an awkward value) reach past the syntax checks into
//! accessors, offsets and indices. Inputs that ever failed are kept in tests/data/fuzz/ and
//! replayed by `regression_files_never_panic`.

use proptest::prelude::*;
use radiosity::io::export::{glb_container, write_mesh, ExportMesh};
use radiosity::io::model::{read_model_bytes, ModelFormat, ReferencedFiles};
use radiosity::modeling::trimesh::TriMesh;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const CASES: u32 = 200;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn tetra() -> ExportMesh {
    let p = vec![glam::DVec3::ZERO, glam::DVec3::X, glam::DVec3::Y, glam::DVec3::Z];
    ExportMesh {
        mesh: TriMesh::new(p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]),
        colors: Some(vec![[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9], [1.0, 0.0, 0.5]]),
        groups: vec![("a".into(), 0..2), ("b".into(), 2..4)],
    }
}

fn exported(ext: &str) -> Vec<u8> {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join(format!("seed.{ext}"));
    write_mesh(&p, &tetra()).unwrap();
    std::fs::read(p).unwrap()
}

/// A glTF document with a strip, a fan, a texture, a camera, nested nodes, u8 indices and a
/// strided view: more of the reader's paths than the exporter uses.
fn rich_gltf() -> (Value, Vec<u8>) {
    let mut png = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&[200u8, 100, 50, 255], 1, 1, image::ExtendedColorType::Rgba8)
            .unwrap();
    }
    let mut bin = Vec::new();
    // 4 positions with a stride of 16 bytes (12 used)
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
        bin.extend_from_slice(&[0; 4]);
    }
    bin.extend_from_slice(&[0u8, 1, 2, 3]); // u8 indices at 64
    let png_at = bin.len();
    bin.extend_from_slice(&png);
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let root = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "root", "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 5,0,0,1], "children": [1, 2]},
            {"mesh": 0, "scale": [1, 2, -1]},
            {"camera": 0, "translation": [0, 0, 3]}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0}, "indices": 1, "mode": 5, "material": 0},
            {"attributes": {"POSITION": 0}, "indices": 1, "mode": 6},
            {"attributes": {"POSITION": 0}, "mode": 4}
        ]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "emissiveFactor": [0.1, 0.2, 0.3]}],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 2, "mimeType": "image/png"}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 64, "byteStride": 16},
            {"buffer": 0, "byteOffset": 64, "byteLength": 4},
            {"buffer": 0, "byteOffset": png_at, "byteLength": png.len()}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5121, "count": 4, "type": "SCALAR"}
        ]
    });
    (root, bin)
}

/// A byte mutation: (where, what, kind).
fn mutations() -> impl Strategy<Value = Vec<(prop::sample::Index, u8, u8)>> {
    prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..5), 1..6)
}

fn mutate(seed: &[u8], ops: &[(prop::sample::Index, u8, u8)]) -> Vec<u8> {
    let mut t = seed.to_vec();
    let alphabet = b"0123456789-+.eE \n/#vfoglmtusKdx[]{}\":,";
    for (at, byte, kind) in ops {
        if t.is_empty() {
            break;
        }
        let i = at.index(t.len());
        match kind {
            0 => t[i] = *byte,
            1 => {
                t.remove(i);
            }
            2 => {
                let end = (i + 1 + *byte as usize % 40).min(t.len());
                let piece = t[i..end].to_vec();
                t.splice(i..i, piece);
            }
            3 => t.truncate(i),
            _ => t[i] = alphabet[*byte as usize % alphabet.len()],
        }
    }
    t
}

/// Reads `bytes` as a model; the property is only that it returns (no panic).
fn read(bytes: &[u8], format: ModelFormat, base: &Path) {
    let _ = read_model_bytes(bytes, format, Path::new("fuzz"), base, ReferencedFiles::default());
}

fn numeric_paths(v: &Value, path: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    match v {
        Value::Number(_) => out.push(path.clone()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(json!(i));
                numeric_paths(x, path, out);
                path.pop();
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                path.push(json!(k));
                numeric_paths(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn set_at(v: &mut Value, path: &[Value], new: Value) {
    let mut cur = v;
    for seg in path {
        cur = match seg {
            Value::Number(n) => &mut cur[n.as_u64().unwrap() as usize],
            Value::String(k) => &mut cur[k.as_str()],
            _ => unreachable!(),
        };
    }
    *cur = new;
}

const AWKWARD: [i64; 14] = [
    0,
    1,
    -1,
    2,
    3,
    4,
    7,
    255,
    65535,
    5123,
    5126,
    2147483647,
    4294967297,
    -9007199254740991,
];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn obj_never_panics(ops in mutations()) {
        // no `mtllib`: a library that cannot be read is an error, which would stop most
        // mutations before the faces are checked (mtl_never_panics reads one)
        let seed = b"# seed\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 0 0 1\nvt 0 0\nvn 0 0 1\n\
            o first\nusemtl m\nf 1/1/1 2/1/1 3/1/1\ng second\nf -4 -2 -1\nf 1 2 3 4\n";
        read(&mutate(seed, &ops), ModelFormat::Obj, Path::new("/nonexistent"));
    }

    #[test]
    fn mtl_never_panics(ops in mutations()) {
        let d = tempfile::tempdir().unwrap();
        let mtl = b"newmtl m\nKd 0.5 0.6 0.7\nKe 1 2 3\nNs 10\nnewmtl n\nKd 1 1 1\nmap_Kd tex.png\n";
        std::fs::write(d.path().join("f.mtl"), mutate(mtl, &ops)).unwrap();
        let obj = b"mtllib f.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\nusemtl n\nf 1 3 2\n";
        read(obj, ModelFormat::Obj, d.path());
    }

    #[test]
    fn ply_binary_never_panics(ops in mutations()) {
        read(&mutate(&exported("ply"), &ops), ModelFormat::Ply, Path::new("."));
    }

    #[test]
    fn ply_ascii_never_panics(ops in mutations()) {
        let seed = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
            property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 2\n\
            property list uchar int vertex_indices\nend_header\n0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n\
            0 1 0 9 9 9\n4 0 1 2 3\n3 0 2 1\n";
        read(&mutate(seed, &ops), ModelFormat::Ply, Path::new("."));
    }

    #[test]
    fn stl_never_panics(ops in mutations(), ascii in any::<bool>()) {
        let seed: Vec<u8> = if ascii {
            b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n".to_vec()
        } else {
            exported("stl")
        };
        read(&mutate(&seed, &ops), ModelFormat::Stl, Path::new("."));
    }

    #[test]
    fn glb_bytes_never_panic(ops in mutations(), exported_seed in any::<bool>()) {
        let seed = if exported_seed {
            exported("glb")
        } else {
            let (root, bin) = rich_gltf();
            glb_container(&serde_json::to_vec(&root).unwrap(), &bin)
        };
        read(&mutate(&seed, &ops), ModelFormat::Glb, Path::new("/nonexistent"));
    }

    #[test]
    fn gltf_numbers_never_panic(
        picks in prop::collection::vec((any::<prop::sample::Index>(), 0usize..AWKWARD.len()), 1..4),
        exported_seed in any::<bool>(),
    ) {
        let (mut root, bin) = if exported_seed {
            let glb = exported("glb");
            let n = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
            (serde_json::from_slice(&glb[20..20 + n]).unwrap(), glb[28 + n..].to_vec())
        } else {
            rich_gltf()
        };
        let mut paths = Vec::new();
        numeric_paths(&root, &mut Vec::new(), &mut paths);
        for (at, value) in &picks {
            let p = &paths[at.index(paths.len())];
            set_at(&mut root, p, json!(AWKWARD[*value]));
        }
        let glb = glb_container(&serde_json::to_vec(&root).unwrap(), &bin);
        read(&glb, ModelFormat::Glb, Path::new("/nonexistent"));
    }

    #[test]
    fn gltf_json_never_panics(ops in mutations()) {
        let (mut root, bin) = rich_gltf();
        // a .gltf with its buffer in a file beside it
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("buf.bin"), &bin).unwrap();
        root["buffers"][0]["uri"] = json!("buf.bin");
        let text = serde_json::to_vec_pretty(&root).unwrap();
        read(&mutate(&text, &ops), ModelFormat::Gltf, d.path());
    }

    #[test]
    fn scene_parser_never_panics(ops in mutations()) {
        let text = radiosity::scene::CORNELL_BOX_TOML.as_bytes();
        let bytes = mutate(text, &ops);
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = radiosity::scene::parse_str(&text, "fuzz.toml", None) {
            prop_assert!(!e.message.is_empty());
        }
    }
}

#[test]
fn regression_files_never_panic() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) == Some("toml") {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let _ = radiosity::scene::parse_str(&text, "fuzz.toml", None);
            n += 1;
        } else if let Some(format) = ModelFormat::from_path(&path) {
            let bytes = std::fs::read(&path).unwrap();
            read(&bytes, format, &dir);
            n += 1;
        }
    }
    assert!(n > 0, "tests/data/fuzz holds the regression inputs");
}
