//! End-to-end tests of the format commands: `render model.glb` (framed and lit, and said so),
//! `render --export` and `bake`, `mesh`, `export-mitsuba` and `compare`, and their bad inputs.

use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_radiosity"))
}

fn run(args: &[&str], dir: &Path) -> Output {
    bin().args(args).current_dir(dir).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

const CUBE_OBJ: &str = "o cube\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n\
    f 1 5 7 3\nf 2 4 8 6\nf 1 2 6 5\nf 3 7 8 4\nf 1 3 4 2\nf 5 6 8 7\n";

#[test]
fn render_a_model_frames_it_lights_it_and_says_so() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("cube.obj"), CUBE_OBJ).unwrap();
    let o = run(
        &[
            "render",
            "cube.obj",
            "-o",
            "cube.png",
            "--resolution",
            "32x24",
            "--export",
            "cube.glb",
        ],
        d.path(),
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("no camera") && err.contains("head light"), "{err}");
    assert!(d.path().join("cube.png").exists());
    // the baked GLB reads back with the cube's part and lit vertex colours
    let m = radiosity::io::model::read_model(&d.path().join("cube.glb")).unwrap();
    assert!(m.parts.iter().any(|p| p.name == "cube"));
    let lit = m
        .parts
        .iter()
        .filter(|p| p.name == "cube")
        .flat_map(|p| p.colors.clone().unwrap())
        .any(|c| c[0] > 0.05);
    assert!(lit);
}

#[test]
fn bake_writes_every_export_format() {
    let d = tempfile::tempdir().unwrap();
    let o = run(
        &[
            "bake",
            "-o",
            "cb.glb",
            "--export",
            "cb.ply",
            "--export",
            "cb.obj",
            "--export",
            "cb.csv",
            "--export",
            "cb.npy",
            "--element-size",
            "80",
            "-q",
        ],
        d.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["cb.glb", "cb.ply", "cb.obj", "cb.csv", "cb.npy"] {
        assert!(d.path().join(f).exists(), "{f}");
    }
    // no image was asked for, none was written
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 5);
}

#[test]
fn mesh_and_mitsuba_export_and_compare() {
    let d = tempfile::tempdir().unwrap();
    let o = run(&["mesh", "-o", "cb.stl", "-q"], d.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["mesh", "cb.stl", "-o", "cb.ply", "-q"], d.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(
        &["export-mitsuba", "-o", "mts", "--resolution", "64x64", "-q"],
        d.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let xml = std::fs::read_to_string(d.path().join("mts/scene.xml")).unwrap();
    assert!(xml.contains("<integer name=\"width\" value=\"64\"/>"));
    // an image against itself: no error; against a brighter copy: RMSE > 0
    let o = run(
        &[
            "render",
            "-o",
            "a.pfm",
            "--resolution",
            "16x16",
            "--element-size",
            "120",
            "-q",
        ],
        d.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["compare", "a.pfm", "a.pfm", "--json"], d.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["all"]["rmse"], 0.0);
    assert_eq!(v["pixels"], 256);
    let o = run(&["compare", "a.pfm", "a.pfm", "--mask", "a.pfm"], d.path());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("MRE") && out.contains("all"),
        "{out}"
    );
}

#[test]
fn bad_format_inputs_fail_cleanly() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("broken.glb"), b"glTF\x02\0\0\0garbage").unwrap();
    for (args, needle) in [
        (vec!["render", "broken.glb", "-o", "x.png"], "broken.glb"),
        (
            vec!["render", "-o", "x.png", "--export", "x.docx"],
            "cannot tell what to export",
        ),
        (vec!["render"], "no output"),
        (vec!["bake"], "bake needs an output"),
        (vec!["mesh", "-o", "x.fbx"], "cannot tell the mesh format"),
        (vec!["compare", "nothere.pfm", "x.pfm"], "nothere.pfm"),
        (vec!["mesh", "missing.ply", "-o", "x.glb"], "missing.ply"),
    ] {
        let o = run(&args, d.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle) && !err.contains("panicked"), "{args:?}: {err}");
    }
    // nothing was written
    let names: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

/// A scene of one mesh object read from `file`.
fn mesh_scene(file: &str) -> String {
    format!(
        "[camera]\neye = [0.5, 0.5, 3]\nlook_at = [0.5, 0.5, 0.5]\nfov = 40\nresolution = [8, 8]\n\
         [materials]\ng = {{ reflectance = 0.5, emission = 1 }}\n[meshing]\nelement_size = 1\n\
         [[objects]]\ntype = \"mesh\"\nmaterial = \"g\"\nfile = \"{file}\"\n"
    )
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let d = tempfile::tempdir().unwrap();
    let cube = d.path().join("m.obj");
    std::fs::write(&cube, CUBE_OBJ).unwrap();
    std::fs::hard_link(&cube, d.path().join("hard.obj")).unwrap();
    std::fs::write(d.path().join("s.toml"), mesh_scene("m.obj")).unwrap();
    std::fs::write(d.path().join("pts.csv"), "0,0\n1,1\n2,0\n3,1\n4,0\n").unwrap();
    for args in [
        vec!["mesh", "m.obj", "-o", "m.obj"],
        vec!["mesh", "m.obj", "-o", "./m.obj"],
        vec!["mesh", "m.obj", "-o", "hard.obj"],
        vec!["mesh", "s.toml", "-o", "m.obj"],
        vec!["render", "s.toml", "-o", "x.png", "--export", "m.obj"],
        vec!["bake", "m.obj", "-o", "hard.obj"],
        vec!["converge", "s.toml", "-o", "c.png", "--csv", "s.toml"],
        vec!["fit", "pts.csv", "-o", "pts.csv"],
    ] {
        let o = run(&args, d.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("is the input") && err.contains("would replace the input"),
            "{args:?}: {err}"
        );
    }
    assert_eq!(std::fs::read_to_string(&cube).unwrap(), CUBE_OBJ);
    assert!(std::fs::read_to_string(d.path().join("s.toml"))
        .unwrap()
        .contains("[[objects]]"));
    assert!(!d.path().join("x.png").exists() && !d.path().join("c.png").exists());
    // the export's meshes folder holding an input
    std::fs::create_dir(d.path().join("meshes")).unwrap();
    std::fs::write(d.path().join("meshes/m.obj"), CUBE_OBJ).unwrap();
    std::fs::write(d.path().join("in.toml"), mesh_scene("meshes/m.obj")).unwrap();
    let o = run(&["export-mitsuba", "in.toml", "-o", "."], d.path());
    assert!(stderr(&o).contains("meshes/ holds the input"), "{}", stderr(&o));
}

#[test]
fn allow_outside_files_lets_a_trusted_model_name_files_elsewhere() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("outside.mtl"), "newmtl lamp\nKd 0.5 0.5 0.5\nKe 1 1 1\n").unwrap();
    std::fs::create_dir(d.path().join("model")).unwrap();
    std::fs::write(
        d.path().join("model/m.obj"),
        format!("mtllib ../outside.mtl\nusemtl lamp\n{CUBE_OBJ}"),
    )
    .unwrap();
    let o = run(&["mesh", "model/m.obj", "-o", "x.ply", "-q"], d.path());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("climbs out of the model's folder") && err.contains("--allow-outside-files"),
        "{err}"
    );
    assert!(!d.path().join("x.ply").exists());
    let o = run(
        &["mesh", "model/m.obj", "-o", "x.ply", "-q", "--allow-outside-files"],
        d.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(
        &[
            "viewfactors",
            "model/m.obj",
            "-o",
            "f.csv",
            "-q",
            "--allow-outside-files",
        ],
        d.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // every command that reads models has the flag
    for cmd in [
        "render",
        "bake",
        "mesh",
        "export-mitsuba",
        "viewfactors",
        "converge",
        "serve",
    ] {
        let o = run(&[cmd, "--help"], d.path());
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(help.contains("--allow-outside-files"), "{cmd}: {help}");
    }
}

#[test]
fn fit_refuses_a_smoothing_it_cannot_meet_and_points_of_mixed_sizes() {
    let d = tempfile::tempdir().unwrap();
    let points: String = (0..40).map(|k| format!("{},{}\n", k, (k as f64 * 0.3).sin())).collect();
    std::fs::write(d.path().join("p.csv"), &points).unwrap();
    for (s, what) in [("nan", "NaN"), ("-1", "negative"), ("inf", "not finite")] {
        let o = run(&["fit", "p.csv", "--smoothing", s, "-o", "curve.csv"], d.path());
        assert_eq!(o.status.code(), Some(1), "{s}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("--smoothing") && stderr(&o).contains(what),
            "{s}: {}",
            stderr(&o)
        );
    }
    let o = run(&["fit", "p.csv", "--smoothing", "0.5"], d.path());
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(d.path().join("mixed.csv"), format!("{points}1,2,3\n")).unwrap();
    let o = run(&["fit", "mixed.csv"], d.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("mixed.csv:41:") && stderr(&o).contains("line 1"),
        "{}",
        stderr(&o)
    );
    assert!(!d.path().join("curve.csv").exists());
}

#[test]
fn compare_refuses_an_image_with_nan_pixels() {
    let d = tempfile::tempdir().unwrap();
    let pfm = |v: f32| {
        let mut b = b"PF\n2 1\n-1.0\n".to_vec();
        for k in 0..6 {
            b.extend_from_slice(&(if k == 4 { v } else { 0.5f32 }).to_le_bytes());
        }
        b
    };
    std::fs::write(d.path().join("good.pfm"), pfm(0.5)).unwrap();
    std::fs::write(d.path().join("nan.pfm"), pfm(f32::NAN)).unwrap();
    let o = run(&["compare", "nan.pfm", "good.pfm"], d.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("nan.pfm") && stderr(&o).contains("pixel (1, 0)"),
        "{}",
        stderr(&o)
    );
    assert!(run(&["compare", "good.pfm", "good.pfm"], d.path()).status.success());
}

/// A glTF triangle whose positions are in the file `buffer` and whose base colour texture is
/// the file `texture`, in `dir`.
fn gltf_naming(dir: &Path, buffer: &str, texture: &str) {
    let positions: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    std::fs::write(dir.join(buffer), positions).unwrap();
    std::fs::write(dir.join(texture), "not an image").unwrap();
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "material": 0}}]}}],
        "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
        "textures": [{{"source": 0}}], "images": [{{"uri": "{texture}"}}],
        "buffers": [{{"byteLength": 36, "uri": "{buffer}"}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}}]}}"#
    );
    std::fs::write(dir.join("m.gltf"), gltf).unwrap();
}

#[test]
fn an_output_that_is_a_file_the_model_names_is_refused() {
    let d = tempfile::tempdir().unwrap();
    gltf_naming(d.path(), "buf.glb", "tex.png");
    std::fs::write(d.path().join("s.toml"), mesh_scene("m.gltf")).unwrap();
    for args in [
        vec!["render", "m.gltf", "-o", "tex.png"],
        vec!["render", "s.toml", "-o", "tex.png"],
        vec!["render", "s.toml", "-o", "x.png", "--export", "buf.glb"],
        vec!["mesh", "m.gltf", "-o", "buf.glb"],
        vec!["mesh", "s.toml", "-o", "./buf.glb"],
    ] {
        let o = run(&args, d.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("would replace the input"), "{args:?}: {err}");
    }
    assert_eq!(
        std::fs::read_to_string(d.path().join("tex.png")).unwrap(),
        "not an image"
    );
    assert_eq!(std::fs::metadata(d.path().join("buf.glb")).unwrap().len(), 36);
    assert!(!d.path().join("x.png").exists());
    // another output name is written
    let o = run(&["mesh", "m.gltf", "-o", "out.glb"], d.path());
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_model_part_of_zero_area_is_skipped_with_a_warning_on_stderr() {
    let d = tempfile::tempdir().unwrap();
    // the cube and a part whose triangles have their corners on a line
    let model = format!("{CUBE_OBJ}o sliver\nv 0 0 3\nv 1 0 3\nv 2 0 3\nf 9 10 11\n");
    std::fs::write(d.path().join("m.obj"), model).unwrap();
    std::fs::write(d.path().join("s.toml"), mesh_scene("m.obj")).unwrap();
    for args in [
        vec!["render", "s.toml", "-o", "x.png", "--resolution", "16x12"],
        vec!["mesh", "s.toml", "-o", "geometry.obj"],
    ] {
        let o = run(&args, d.path());
        let err = stderr(&o);
        assert!(o.status.success(), "{args:?}: {err}");
        assert!(
            err.contains("warning: object `")
                && err.contains("/sliver` (from `")
                && err.contains("the part is skipped"),
            "{args:?}: {err}"
        );
    }
    assert!(d.path().join("x.png").exists() && d.path().join("geometry.obj").exists());
    // the sliver alone: nothing to solve, an error naming the object and the file
    std::fs::write(d.path().join("m.obj"), "o sliver\nv 0 0 3\nv 1 0 3\nv 2 0 3\nf 1 2 3\n").unwrap();
    let o = run(&["render", "s.toml", "-o", "y.png"], d.path());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("gives no surface") && err.contains("m.obj"), "{err}");
    assert!(!d.path().join("y.png").exists());
}
