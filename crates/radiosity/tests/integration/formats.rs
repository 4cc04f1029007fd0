//! Standard formats in and out: every importer on small real files written here, round trips
//! (export then import gives the same geometry and values), baked light against the closed form
//! of a closed box, the Mitsuba export, image metrics, and malformed files giving located errors.

use glam::DVec3;
use radiosity::io::export::{glb_container, write_elements, write_mesh, ExportMesh};
use radiosity::io::model::{read_model, srgb_decode, Model};
use radiosity::modeling::trimesh::TriMesh;
use radiosity::scene::scene_from_model;
use radiosity::scene::{parse_str, Shape};
use serde_json::json;
use std::path::{Path, PathBuf};

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// A unit cube, outward, as 12 triangles with 8 shared vertices.
fn cube() -> TriMesh {
    let p: Vec<DVec3> = (0..8)
        .map(|k| v((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64))
        .collect();
    let quads = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let mut t = Vec::new();
    for q in quads {
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    TriMesh::new(p, t)
}

fn colored_cube() -> ExportMesh {
    let mesh = cube();
    let colors = (0..8).map(|k| [k as f32 / 8.0, 0.25, 1.0 - k as f32 / 10.0]).collect();
    ExportMesh {
        mesh,
        colors: Some(colors),
        groups: vec![("left half".into(), 0..6), ("right".into(), 6..12)],
    }
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// Triangles of a part as corner positions, for comparisons that ignore vertex numbering.
fn corner_set(m: &TriMesh) -> Vec<[[i64; 3]; 3]> {
    let q = |p: DVec3| {
        [
            (p.x * 1e6).round() as i64,
            (p.y * 1e6).round() as i64,
            (p.z * 1e6).round() as i64,
        ]
    };
    let mut out: Vec<[[i64; 3]; 3]> = (0..m.triangles.len())
        .map(|t| {
            let c = m.corners(t).map(q);
            // rotate so the smallest corner is first, keeping the winding
            let k = (0..3).min_by_key(|&k| c[k]).unwrap();
            [c[k], c[(k + 1) % 3], c[(k + 2) % 3]]
        })
        .collect();
    out.sort();
    out
}

fn color_at(model: &Model, p: DVec3) -> [f32; 3] {
    for part in &model.parts {
        if let Some(k) = part.mesh.positions.iter().position(|q| (*q - p).length() < 1e-6) {
            return part.colors.as_ref().expect("colours")[k];
        }
    }
    panic!("no vertex at {p}")
}

// ------------------------------------------------------------------------------------------------
// Round trips

#[test]
fn glb_round_trip_keeps_geometry_groups_and_linear_colours() {
    let d = tmp();
    let path = d.path().join("cube.glb");
    let m = colored_cube();
    write_mesh(&path, &m).unwrap();
    let back = read_model(&path).unwrap();
    let names: Vec<&str> = back.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["left half", "right"]);
    // the unlit material is white: the colours alone carry the light
    let mat = &back.materials[back.parts[0].material.unwrap()];
    assert_eq!(mat.reflectance, [0.99; 3]);
    let mut all = TriMesh::default();
    for p in &back.parts {
        all.append(&p.mesh);
    }
    assert_eq!(corner_set(&all), corner_set(&m.mesh));
    for (k, p) in m.mesh.positions.iter().enumerate() {
        let c = color_at(&back, *p);
        let want = m.colors.as_ref().unwrap()[k];
        for i in 0..3 {
            assert!((c[i] - want[i]).abs() < 1e-7, "{c:?} vs {want:?}");
        }
    }
    // the container is valid for the gltf crate, with the unlit extension declared
    let g = gltf::Gltf::open(&path).unwrap();
    assert!(g.extensions_used().any(|e| e == "KHR_materials_unlit"));
    assert!(g.materials().next().unwrap().unlit());
}

#[test]
fn ply_round_trip_keeps_geometry_and_srgb_colours() {
    let d = tmp();
    let path = d.path().join("cube.ply");
    let m = colored_cube();
    write_mesh(&path, &m).unwrap();
    let back = read_model(&path).unwrap();
    assert_eq!(back.parts.len(), 1);
    assert_eq!(back.parts[0].name, "cube");
    assert_eq!(corner_set(&back.parts[0].mesh), corner_set(&m.mesh));
    for (k, p) in m.mesh.positions.iter().enumerate() {
        let c = color_at(&back, *p);
        let want = m.colors.as_ref().unwrap()[k];
        for i in 0..3 {
            // 8-bit sRGB: half a step of 1/255 in sRGB, at most ~0.2% of full scale in linear
            let enc = |x: f32| radiosity::render::srgb_encode(x);
            assert!(
                (enc(c[i]) - enc(want[i])).abs() <= 0.5 / 255.0 + 1e-6,
                "{c:?} vs {want:?}"
            );
        }
    }
}

#[test]
fn obj_round_trip_keeps_objects_and_colours() {
    let d = tmp();
    let path = d.path().join("cube.obj");
    let m = colored_cube();
    write_mesh(&path, &m).unwrap();
    let back = read_model(&path).unwrap();
    let names: Vec<&str> = back.parts.iter().map(|p| p.name.as_str()).collect();
    // OBJ names end at whitespace: the writer joins words with `_`
    assert_eq!(names, ["left_half", "right"]);
    let mut all = TriMesh::default();
    for p in &back.parts {
        all.append(&p.mesh);
    }
    assert_eq!(corner_set(&all), corner_set(&m.mesh));
    for (k, p) in m.mesh.positions.iter().enumerate() {
        let c = color_at(&back, *p);
        let want = m.colors.as_ref().unwrap()[k];
        for i in 0..3 {
            assert!((c[i] - want[i]).abs() < 1e-5, "{c:?} vs {want:?}");
        }
    }
}

#[test]
fn stl_round_trip_keeps_geometry() {
    let d = tmp();
    let path = d.path().join("cube.stl");
    let m = colored_cube();
    write_mesh(&path, &m).unwrap();
    let back = read_model(&path).unwrap();
    assert_eq!(corner_set(&back.parts[0].mesh), corner_set(&m.mesh));
    assert!((back.parts[0].mesh.volume() - 1.0).abs() < 1e-6);
}

// ------------------------------------------------------------------------------------------------
// Importers on hand-written files

/// A GLB with: a parent node (translation 10 along x, scale 2) whose child (rotation 90° about
/// +z) holds a one-triangle mesh; a material with baseColorFactor × a 2×2 texture and an emissive
/// factor with KHR_materials_emissive_strength; a perspective camera.
fn handmade_glb() -> Vec<u8> {
    // texture: two sRGB-255 texels and two sRGB-0 texels: linear mean 0.5 in every channel
    let mut png = Vec::new();
    {
        use image::ImageEncoder;
        let px = [255u8, 255, 255, 0, 0, 0, 0, 0, 0, 255, 255, 255];
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&px, 2, 2, image::ExtendedColorType::Rgb8)
            .unwrap();
    }
    let mut bin: Vec<u8> = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0] {
        bin.extend_from_slice(&i.to_le_bytes()); // 3 indices + padding
    }
    let png_offset = bin.len();
    bin.extend_from_slice(&png);
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let root = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}],
        "nodes": [
            {"name": "parent", "translation": [10.0, 0.0, 0.0], "scale": [2.0, 2.0, 2.0], "children": [1]},
            {"name": "tri", "rotation": [0.0, 0.0, s, s], "mesh": 0},
            {"name": "cam", "camera": 0, "translation": [0.0, 0.0, 5.0]}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1, "aspectRatio": 2.0}}],
        "meshes": [{"name": "triangle", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "materials": [{
            "name": "glow",
            "doubleSided": true,
            "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.4, 1.0], "baseColorTexture": {"index": 0}},
            "emissiveFactor": [1.0, 0.5, 0.25],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}
        }],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 2, "mimeType": "image/png"}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6},
            {"buffer": 0, "byteOffset": png_offset, "byteLength": png.len()}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    });
    glb_container(&serde_json::to_vec(&root).unwrap(), &bin)
}

#[test]
fn gltf_importer_applies_node_transforms_texture_means_and_emission_strength() {
    let d = tmp();
    let path = d.path().join("hand.glb");
    std::fs::write(&path, handmade_glb()).unwrap();
    let m = read_model(&path).unwrap();
    assert_eq!(m.parts.len(), 1);
    let part = &m.parts[0];
    assert_eq!(part.name, "tri");
    // child: rotate 90° about z ((1,0,0) → (0,1,0)); parent: scale 2 then translate (10,0,0)
    let got = part.mesh.positions.clone();
    let want = [v(10.0, 0.0, 0.0), v(10.0, 2.0, 0.0), v(8.0, 0.0, 0.0)];
    for (g, w) in got.iter().zip(want) {
        assert!((*g - w).length() < 1e-6, "{g} vs {w}");
    }
    let mat = &m.materials[part.material.unwrap()];
    assert_eq!(mat.name, "glow");
    // baseColorFactor × mean of the texture in linear light (0.5)
    for (r, w) in mat.reflectance.iter().zip([0.4, 0.3, 0.2]) {
        assert!((r - w).abs() < 1e-6, "{:?}", mat.reflectance);
    }
    for (l, w) in mat.radiance.iter().zip([4.0, 2.0, 1.0]) {
        assert!((l - w).abs() < 1e-6, "{:?}", mat.radiance);
    }
    assert!(mat.two_sided);
    let cam = m.camera.as_ref().unwrap();
    assert!((cam.eye - v(0.0, 0.0, 5.0)).length() < 1e-9);
    assert!((cam.look_at - v(0.0, 0.0, 4.0)).length() < 1e-9);
    assert!((cam.fov_y_deg - 0.5f64.to_degrees()).abs() < 1e-4);
    assert_eq!(cam.aspect, Some(2.0));
    // as a scene: the file's camera, its emitter, no head light
    let (scene, notes) = scene_from_model(&m, &path).unwrap();
    assert_eq!(scene.objects.len(), 1);
    assert_eq!((scene.camera.width, scene.camera.height), (640, 320));
    assert!(notes.iter().any(|n| n.contains("the file's")), "{notes:?}");
    let e = &scene.materials[scene.objects[0].material].emission;
    assert!((e[0] - 4.0 * std::f64::consts::PI).abs() < 1e-9);
}

#[test]
fn obj_importer_reads_mtl_groups_and_emission() {
    let d = tmp();
    std::fs::write(
        d.path().join("room.mtl"),
        "newmtl red\nKd 0.6 0.1 0.1\nnewmtl lamp\nKd 0.5 0.5 0.5\nKe 10 8 6\nnewmtl white\nKd 1 1 1\n",
    )
    .unwrap();
    std::fs::write(
        d.path().join("room.obj"),
        "mtllib room.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n\
         o wall\nusemtl red\nf 1 2 3 4\no light\nusemtl lamp\nf 1 2 5\no rest\nusemtl white\nf 2 3 5\n",
    )
    .unwrap();
    let m = read_model(&d.path().join("room.obj")).unwrap();
    let names: Vec<&str> = m.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["wall", "light", "rest"]);
    assert_eq!(m.parts[0].mesh.triangles.len(), 2, "the quad is triangulated");
    let mat = |k: usize| &m.materials[m.parts[k].material.unwrap()];
    assert_eq!(mat(0).name, "red");
    assert!((mat(0).reflectance[0] - 0.6).abs() < 1e-6);
    assert!((mat(1).radiance[1] - 8.0).abs() < 1e-6);
    assert_eq!(mat(2).reflectance, [0.99; 3], "Kd 1 is capped");
    assert!(m.notes.iter().any(|n| n.contains("capped")), "{:?}", m.notes);

    // without its MTL: an error naming it (its materials, the emitter too, would be lost)
    std::fs::remove_file(d.path().join("room.mtl")).unwrap();
    let e = read_model(&d.path().join("room.obj")).unwrap_err().to_string();
    assert!(
        e.contains("room.obj: material library `room.mtl` cannot be read") && e.contains("remove the `mtllib` line"),
        "{e}"
    );
}

#[test]
fn ply_importer_triangulates_polygons_and_reads_ascii() {
    let d = tmp();
    let path = d.path().join("l.ply");
    // a concave L-shaped hexagon of area 3 and a triangle
    std::fs::write(
        &path,
        "ply\nformat ascii 1.0\nelement vertex 7\nproperty float x\nproperty float y\nproperty float z\n\
         element face 2\nproperty list uchar int vertex_indices\nend_header\n\
         0 0 0\n2 0 0\n2 1 0\n1 1 0\n1 2 0\n0 2 0\n0 0 1\n6 0 1 2 3 4 5\n3 0 6 1\n",
    )
    .unwrap();
    let m = read_model(&path).unwrap();
    let mesh = &m.parts[0].mesh;
    assert_eq!(mesh.triangles.len(), 4 + 1);
    assert!((mesh.area() - (3.0 + 1.0)).abs() < 1e-9);
    assert!(m.parts[0].material.is_none());
}

#[test]
fn mesh_objects_take_file_materials_and_split_into_parts() {
    let d = tmp();
    std::fs::write(d.path().join("hand.glb"), handmade_glb()).unwrap();
    write_mesh(&d.path().join("cube.glb"), &colored_cube()).unwrap();
    let text = r#"
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
resolution = [8, 8]
[materials]
grey = { reflectance = 0.5 }
[[objects]]
name = "m"
type = "mesh"
file = "hand.glb"
material = "grey"
materials = "file"
[[objects]]
name = "c"
type = "mesh"
file = "cube.glb"
material = "grey"
"#;
    let s = parse_str(text, "t.toml", Some(d.path())).unwrap();
    let names: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["m", "c/left half", "c/right"]);
    assert_eq!(s.bands, 3, "uniform materials widen to RGB");
    let glow = &s.materials[s.objects[0].material];
    assert_eq!(glow.name, "m/glow");
    assert!((glow.emission[0] - 4.0 * std::f64::consts::PI).abs() < 1e-9);
    assert!(glow.two_sided);
    assert_eq!(s.materials[s.objects[1].material].name, "grey");
    // `materials` belongs to mesh objects only
    let bad = text.replace(
        "file = \"cube.glb\"",
        "min = [0, 0, 0]\nmax = [1, 1, 1]\nmaterials = \"file\"",
    );
    let bad = bad.replace("type = \"mesh\"\nmin", "type = \"box\"\nmin");
    let e = parse_str(&bad, "t.toml", Some(d.path())).unwrap_err();
    assert!(e.message.contains("`materials` is not a key of a box"), "{e}");
}

// ------------------------------------------------------------------------------------------------
// Baked light against a closed form

/// A closed room (inward box) of uniform ρ and E: B = E / (1 − ρ) everywhere.
const ROOM: &str = r#"
[camera]
eye = [0.5, 0.5, 0.5]
look_at = [0.5, 0.5, 0]
fov = 60
resolution = [8, 8]
[materials]
wall = { reflectance = [0.5, 0.25, 0.0], emission = [0.5, 0.75, 1.0] }
[[objects]]
name = "room"
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
inward = true
material = "wall"
[meshing]
element_size = 0.5
"#;

#[test]
fn baked_exports_give_the_closed_box_radiosity() {
    let scene = parse_str(ROOM, "room.toml", None).unwrap();
    let solved = radiosity::pipeline::solve_scene(&scene, &radiosity::progress::Silent).unwrap();
    let want_b = [0.5 / 0.5, 0.75 / 0.75, 1.0];
    let d = tmp();

    // per-element table: B per band, areas summing to the box's
    let table = radiosity::bake::element_table(&solved);
    let total: f64 = table.area.iter().sum();
    assert!((total - 6.0).abs() < 1e-9);
    for i in 0..table.area.len() {
        for b in 0..3 {
            let got = table.values[i * 3 + b];
            assert!(
                (got - want_b[b]).abs() < 5e-3 * want_b[b],
                "element {i} band {b}: {got}"
            );
        }
    }
    let npy = d.path().join("el.npy");
    write_elements(&npy, &table).unwrap();
    let bytes = std::fs::read(&npy).unwrap();
    let arr = npyz::NpyFile::new(bytes.as_slice()).unwrap();
    assert_eq!(arr.shape(), &[table.area.len() as u64, 11]);
    let data: Vec<f64> = arr.into_vec().unwrap();
    assert_eq!(data[1], table.area[0]);
    assert_eq!(data[8], table.values[0]);
    let csv = d.path().join("el.csv");
    write_elements(&csv, &table).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("object,object_name,area,nx,ny,nz,cx,cy,cz,B_r,B_g,B_b\n"));
    assert_eq!(text.lines().count(), table.area.len() + 1);

    // the baked GLB: vertex colours are the radiance B/π (below 1, so tone mapping leaves it)
    let baked = radiosity::bake::baked(&solved, 0.0, radiosity::scene::ToneMapping::Clamp);
    let glb = d.path().join("room.glb");
    write_mesh(&glb, &baked).unwrap();
    let back = read_model(&glb).unwrap();
    assert_eq!(back.parts.len(), 1);
    assert_eq!(back.parts[0].name, "room");
    assert!((back.parts[0].mesh.area() - 6.0).abs() < 1e-5);
    for c in back.parts[0].colors.as_ref().unwrap() {
        for b in 0..3 {
            let want = (want_b[b] / std::f64::consts::PI) as f32;
            assert!((c[b] - want).abs() < 5e-3 * want, "{c:?}");
        }
    }
    // the inward room's triangles face inward: negative volume
    assert!(back.parts[0].mesh.volume() < 0.0);
}

#[test]
fn geometry_export_matches_the_modeled_surfaces() {
    let scene = radiosity::scene::cornell_box();
    let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
    let m = radiosity::bake::geometry(&surfaces);
    assert_eq!(m.groups.len(), scene.objects.len());
    assert!(m.colors.is_none());
    let area: f64 = surfaces
        .surfaces
        .iter()
        .filter(|s| !s.back)
        .map(|s| radiosity::geometry::polygon::polygon_area(&s.polygon))
        .sum();
    // measured walls are slightly bent: triangles and the projected polygon area differ a little
    assert!((m.mesh.area() - area).abs() < 1e-3 * area);
    let d = tmp();
    for ext in ["glb", "obj", "ply", "stl"] {
        let p = d.path().join(format!("cb.{ext}"));
        write_mesh(&p, &m).unwrap();
        let back = read_model(&p).unwrap();
        let a: f64 = back.parts.iter().map(|p| p.mesh.area()).sum();
        assert!((a - m.mesh.area()).abs() < 1e-5 * area, "{ext}: {a} vs {area}");
        if ext == "glb" || ext == "obj" {
            let names: Vec<&str> = back.parts.iter().map(|p| p.name.as_str()).collect();
            let want: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
            assert_eq!(names, want, "{ext}");
        }
    }
}

// ------------------------------------------------------------------------------------------------
// A model alone as a scene

#[test]
fn a_model_without_camera_or_light_is_framed_and_lit() {
    let d = tmp();
    let path = d.path().join("cube.stl");
    write_mesh(
        &path,
        &ExportMesh {
            mesh: cube(),
            ..Default::default()
        },
    )
    .unwrap();
    let m = read_model(&path).unwrap();
    let (mut scene, notes) = scene_from_model(&m, &path).unwrap();
    assert!(notes.iter().any(|n| n.contains("no camera")), "{notes:?}");
    assert!(notes.iter().any(|n| n.contains("head light")), "{notes:?}");
    assert!((scene.camera.look_at - v(0.5, 0.5, 0.5)).length() < 1e-12);
    // the bounding sphere fits the vertical field of view
    let r = 3f64.sqrt() / 2.0;
    let dist = (scene.camera.eye - scene.camera.look_at).length();
    assert!(r / dist < (scene.camera.fov_y_deg.to_radians() / 2.0).sin());
    // lit: the cube's faces toward the camera get light, the head light sits behind the eye
    scene.camera.width = 16;
    scene.camera.height = 12;
    let solved = radiosity::pipeline::solve_scene(&scene, &radiosity::progress::Silent).unwrap();
    let table = radiosity::bake::element_table(&solved);
    let toward = (scene.camera.eye - scene.camera.look_at).normalize();
    let lit = (0..table.area.len())
        .filter(|&i| table.object[i] == 0 && table.normal[i].dot(toward) > 0.3)
        .all(|i| table.values[i * 3] > 0.0);
    assert!(lit);
    // irradiance π at the model's centre: the faces turned to the light (nearer than the centre,
    // so somewhat more) show radiance of the order of their reflectance (0.8)
    let best = (0..table.area.len())
        .filter(|&i| table.object[i] == 0)
        .map(|i| table.values[i * 3] / std::f64::consts::PI)
        .fold(0.0, f64::max);
    assert!(best > 0.4 && best < 2.0, "{best}");
}

// ------------------------------------------------------------------------------------------------
// Mitsuba export and image metrics

#[test]
fn mitsuba_export_writes_the_scene_with_radiance_e_over_pi() {
    let scene = radiosity::scene::cornell_box();
    let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
    let d = tmp();
    let r = radiosity::io::mitsuba::write_mitsuba(d.path(), &scene.camera, &scene.materials, scene.bands, &surfaces)
        .unwrap();
    assert_eq!(r.meshes, scene.objects.len());
    assert_eq!(r.emitters, 1);
    let xml = std::fs::read_to_string(d.path().join("scene.xml")).unwrap();
    assert!(
        xml.contains(r#"<rgb name="radiance" value="17.0, 12.0, 4.0"/>"#),
        "{xml}"
    );
    assert!(xml.contains(r#"<lookat origin="278.0, 273.0, -800.0" target="278.0, 273.0, 0.0" up="0.0, 1.0, 0.0"/>"#));
    assert_eq!(xml.matches("<shape type=\"ply\"").count(), scene.objects.len());
    // the meshes are the modeled surfaces: same total area
    let mut area = 0.0;
    for e in std::fs::read_dir(d.path().join("meshes")).unwrap() {
        let m = read_model(&e.unwrap().path()).unwrap();
        area += m.parts[0].mesh.area();
    }
    let want: f64 = surfaces
        .surfaces
        .iter()
        .map(|s| radiosity::geometry::polygon::polygon_area(&s.polygon))
        .sum();
    assert!((area - want).abs() < 1e-5 * want);
}

/// Whether `xml` is well-formed as far as this export can go wrong: only characters XML allows,
/// comments without `--`, attribute values without `<` or a bare `&`, and balanced elements.
fn assert_well_formed_xml(xml: &str) {
    let allowed =
        |c: char| matches!(c, '\t' | '\n' | '\r' | '\u{20}'..='\u{D7FF}' | '\u{E000}'..='\u{FFFD}' | '\u{10000}'..);
    assert!(xml.chars().all(allowed), "a character XML does not allow: {xml:?}");
    let mut open: Vec<&str> = Vec::new();
    let mut rest = xml;
    while let Some(at) = rest.find('<') {
        rest = &rest[at..];
        if let Some(after) = rest.strip_prefix("<!--") {
            let end = after.find("-->").expect("an unclosed comment");
            let body = &after[..end];
            assert!(!body.contains("--") && !body.ends_with('-'), "comment {body:?}");
            rest = &after[end + 3..];
            continue;
        }
        let end = rest.find('>').expect("an unclosed tag");
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if tag.starts_with('?') {
            continue;
        }
        for (k, value) in tag.split('"').enumerate().filter(|(k, _)| k % 2 == 1) {
            assert!(!value.contains('<'), "attribute {k} of <{tag}>");
            for amp in value.split('&').skip(1) {
                let entity = amp.split(';').next().unwrap();
                assert!(
                    ["amp", "lt", "gt", "quot", "apos"].contains(&entity),
                    "a bare & in <{tag}>"
                );
            }
        }
        let name = tag.trim_start_matches('/').split([' ', '/']).next().unwrap();
        if let Some(closing) = tag.strip_prefix('/') {
            assert_eq!(open.pop(), Some(closing.trim()), "unbalanced </{closing}>");
        } else if !tag.ends_with('/') {
            open.push(name);
        }
    }
    assert!(open.is_empty(), "unclosed {open:?}");
}

/// A two-sided emitter emits from both sides in the exported scene too: Mitsuba's area emitter
/// emits from the front of a shape only, so it is written twice, back to back; and names with
/// `--`, markup and control characters in them leave the XML well-formed.
#[test]
fn mitsuba_export_writes_a_two_sided_emitter_as_two_emitting_meshes() {
    let text = r#"
[camera]
eye = [0, 0, 3]
look_at = [0, 0, 0]
fov = 40
resolution = [16, 16]
[materials]
"pa<&\"\u0001nel--" = { reflectance = 0.5, emission = 2, two_sided = true }
[[objects]]
name = "a--<!-- x -->panel-\u0002"
type = "polygon"
material = "pa<&\"\u0001nel--"
vertices = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
"#;
    let scene = radiosity::scene::parse_str(text, "panel.toml", None).unwrap();
    let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
    let d = tmp();
    let r = radiosity::io::mitsuba::write_mitsuba(d.path(), &scene.camera, &scene.materials, scene.bands, &surfaces)
        .unwrap();
    assert_eq!((r.meshes, r.emitters), (2, 2));
    let xml = std::fs::read_to_string(d.path().join("scene.xml")).unwrap();
    assert_well_formed_xml(&xml);
    assert!(xml.contains("- -<!- - x - ->panel-\u{FFFD}"), "{xml}");
    // the second mesh faces the other way, just behind the first
    let mut normals = Vec::new();
    let mut depth = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir(d.path().join("meshes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    // the front first: `NNN-name.ply`, then `NNN-name-back.ply`
    files.sort_by_key(|p| p.to_string_lossy().len());
    for f in files {
        let m = read_model(&f).unwrap();
        let mesh = &m.parts[0].mesh;
        let [a, b, c] = mesh.corners(0);
        normals.push((b - a).cross(c - a).normalize().z);
        depth.push(a.z);
    }
    assert_eq!(normals.len(), 2);
    assert!(normals[0] > 0.99 && normals[1] < -0.99, "{normals:?}");
    assert!(depth[1] < depth[0] && depth[0] - depth[1] < 1e-3, "{depth:?}");
}

#[test]
fn compare_gives_known_rmse_and_relative_error() {
    use radiosity::render::Image;
    let r = Image {
        width: 2,
        height: 1,
        rgb: vec![1.0, 0.5, 0.0, 0.25, 0.5, 1.0],
    };
    let a = Image {
        rgb: r.rgb.iter().map(|x| x + 0.1).collect(),
        ..r.clone()
    };
    let m = radiosity::compare::compare(&a, &r, None, 0.01).unwrap();
    assert!((m.all.rmse - 0.1).abs() < 1e-6);
    let mre_b = (0.1 / 0.01 + 0.1 / 1.01) / 2.0;
    assert!((m.channels[2].mre - mre_b).abs() < 1e-5);
    // a mask keeps the second pixel only
    let mask = Image {
        rgb: vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        ..r.clone()
    };
    let m = radiosity::compare::compare(&a, &r, Some(&mask), 0.0).unwrap();
    assert_eq!(m.pixels, 1);
    assert!((m.channels[0].mre - 0.1 / 0.25).abs() < 1e-5);
    // images of other sizes are refused
    let small = Image {
        width: 1,
        height: 1,
        rgb: vec![0.0; 3],
    };
    assert!(radiosity::compare::compare(&small, &r, None, 0.01).is_err());
    // PNG is decoded from sRGB
    let d = tmp();
    let p = d.path().join("x.png");
    radiosity::io::write_image(&p, &r, 0.0, radiosity::scene::ToneMapping::Clamp).unwrap();
    let back = radiosity::compare::read_image(&p).unwrap();
    let step = srgb_decode(188.0 / 255.0) - srgb_decode(187.0 / 255.0);
    assert!((back.rgb[1] as f64 - 0.5).abs() < step, "{:?}", back.rgb);
    // a NaN or infinite pixel is an error naming the image and the pixel, not NaN metrics
    let mut bad = r.clone();
    bad.rgb[4] = f32::NAN;
    let e = radiosity::compare::compare(&a, &bad, None, 0.01)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the reference") && e.contains("pixel (1, 0)") && e.contains("green NaN"),
        "{e}"
    );
    let p = d.path().join("nan.pfm");
    radiosity::io::write_image(&p, &bad, 0.0, radiosity::scene::ToneMapping::Clamp).unwrap();
    let e = radiosity::compare::read_image(&p).unwrap_err().to_string();
    assert!(e.contains("nan.pfm") && e.contains("pixel (1, 0)"), "{e}");
}

// ------------------------------------------------------------------------------------------------
// Malformed files

fn err_of(path: &Path) -> String {
    match read_model(path) {
        Ok(_) => panic!("{} read without error", path.display()),
        Err(e) => e.to_string(),
    }
}

fn write(d: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn malformed_and_truncated_files_name_the_file_and_the_place() {
    let d = tmp();
    let glb = handmade_glb();
    // truncated GLB: names the file
    let p = write(d.path(), "cut.glb", &glb[..glb.len() / 2]);
    let e = err_of(&p);
    assert!(e.contains("cut.glb") && e.contains("glTF"), "{e}");
    // an index past the vertices: names the node and primitive
    let mut root: serde_json::Value =
        serde_json::from_slice(&glb[20..20 + u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize]).unwrap();
    let bin_start = 20 + u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize + 8;
    let mut bin = glb[bin_start..].to_vec();
    bin[36..38].copy_from_slice(&7u16.to_le_bytes());
    let p = write(
        d.path(),
        "index.glb",
        &glb_container(&serde_json::to_vec(&root).unwrap(), &bin),
    );
    let e = err_of(&p);
    assert!(
        e.contains("index.glb") && e.contains("node 1 (`tri`)") && e.contains("index 0 is 7"),
        "{e}"
    );
    // an accessor that runs past its buffer
    root["accessors"][0]["count"] = json!(300);
    let p = write(
        d.path(),
        "long.glb",
        &glb_container(&serde_json::to_vec(&root).unwrap(), &bin),
    );
    let e = err_of(&p);
    assert!(e.contains("long.glb"), "{e}");
    // OBJ: the line
    let p = write(d.path(), "bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 zebra\nf 1 2 3\n");
    let e = err_of(&p);
    assert!(e.contains("bad.obj") && e.contains("line 3"), "{e}");
    let p = write(d.path(), "oob.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 8\n");
    assert!(err_of(&p).contains("line 5"));
    // a broken MTL: the MTL's line
    write(d.path(), "bad.mtl", b"newmtl a\nKd 0.5 x 0.5\n");
    let p = write(
        d.path(),
        "withmtl.obj",
        b"mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
    );
    let e = err_of(&p);
    assert!(e.contains("bad.mtl, line 2"), "{e}");
    // PLY: truncated binary data, and a face past the vertices
    let mut ply = Vec::new();
    write_mesh(&d.path().join("c.ply"), &colored_cube()).unwrap();
    ply.extend(std::fs::read(d.path().join("c.ply")).unwrap());
    let p = write(d.path(), "cut.ply", &ply[..ply.len() - 20]);
    assert!(err_of(&p).contains("cut.ply"));
    let p = write(
        d.path(),
        "face.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
          element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n",
    );
    let e = err_of(&p);
    assert!(e.contains("face 1 refers to vertex 5"), "{e}");
    // STL: truncated binary
    write_mesh(&d.path().join("c.stl"), &colored_cube()).unwrap();
    let stl = std::fs::read(d.path().join("c.stl")).unwrap();
    let p = write(d.path(), "cut.stl", &stl[..stl.len() - 30]);
    assert!(err_of(&p).contains("cut.stl"));
    // nothing to light
    let p = write(d.path(), "empty.obj", b"v 0 0 0\n");
    assert!(err_of(&p).contains("no triangles"));
    // a scene naming a broken model: the scene's line and column, and the model's place
    let text = String::from(
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n[materials]\ng = { reflectance = 0.5 }\n\
         [[objects]]\ntype = \"mesh\"\nmaterial = \"g\"\nfile = \"index.glb\"\n"
    );
    let e = parse_str(&text, "s.toml", Some(d.path())).unwrap_err();
    assert_eq!(e.line, 11);
    assert!(e.message.contains("node 1 (`tri`)"), "{e}");
}

#[test]
fn scene_mesh_shapes_are_whole_files_when_they_have_one_part() {
    let d = tmp();
    write_mesh(
        &d.path().join("one.ply"),
        &ExportMesh {
            mesh: cube(),
            ..Default::default()
        },
    )
    .unwrap();
    let text = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n[materials]\ng = { reflectance = 0.5 }\n\
                [[objects]]\nname = \"c\"\ntype = \"mesh\"\nmaterial = \"g\"\nfile = \"one.ply\"\n";
    let s = parse_str(text, "s.toml", Some(d.path())).unwrap();
    assert_eq!(s.objects.len(), 1);
    assert_eq!(s.objects[0].name, "c");
    let Shape::Mesh { triangles, .. } = &s.objects[0].shape else {
        panic!("not a mesh")
    };
    assert_eq!(triangles.len(), 12);
}

#[test]
fn view_factor_meshes_read_gltf_nodes_as_groups() {
    let d = tmp();
    let p = d.path().join("cube.glb");
    write_mesh(&p, &colored_cube()).unwrap();
    let m = radiosity::io::mesh::read_mesh(&p).unwrap();
    assert_eq!(m.faces.len(), 12);
    assert_eq!(m.groups, ["left half", "right"]);
    assert_eq!(m.face_group.iter().filter(|&&g| g == 1).count(), 6);
}
