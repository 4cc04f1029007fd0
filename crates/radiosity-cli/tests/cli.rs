//! End-to-end tests of the `radiosity` binary: the main job, and every bad input of the scene
//! format giving its own message, a non-zero exit, no panic and no output file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_radiosity"))
}

fn tmpdir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

const GOOD: &str = r#"
[camera]
eye = [0.5, 0.5, 0.02]
look_at = [0.5, 0.5, 0.5]
up = [0, 1, 0]
fov = 40
resolution = [24, 16]

[materials]
wall = { reflectance = [0.7, 0.6, 0.5] }
lamp = { reflectance = 0.5, emission = 10 }

[meshing]
element_size = 0.5

[[objects]]
name = "room"
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
inward = true
material = "wall"

[[objects]]
name = "lamp"
type = "polygon"
material = "lamp"
vertices = [[0.4, 0.99, 0.4], [0.6, 0.99, 0.4], [0.6, 0.99, 0.6], [0.4, 0.99, 0.6]]
"#;

fn run_scene(dir: &Path, text: &str, out: &str) -> (Output, PathBuf) {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join(out);
    let o = bin()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    (o, out)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Runs a bad scene: non-zero exit, no panic, message contains every `needles`, no output.
fn bad(text: &str, needles: &[&str]) {
    let d = tmpdir();
    let (o, out) = run_scene(d.path(), text, "out.png");
    let err = stderr(&o);
    assert!(!o.status.success(), "should fail: {err}");
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "missing '{n}' in:\n{err}");
    }
    assert!(!out.exists(), "an output file was written");
    // and no temporary file was left behind
    let left: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
}

#[test]
fn renders_a_scene_to_png_pfm_and_exr() {
    let d = tmpdir();
    let (o, out) = run_scene(d.path(), GOOD, "room.png");
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let scene = d.path().join("scene.toml");
    let pfm = d.path().join("room.pfm");
    let exr = d.path().join("room.exr");
    let o = bin()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(&pfm)
        .arg("--linear")
        .arg(&exr)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let img = radiosity::io::read_pfm(&pfm).unwrap();
    assert_eq!((img.width, img.height), (24, 16));
    // the camera sees the inside of a lit room: every pixel is positive and finite
    assert!(img.rgb.iter().all(|v| v.is_finite() && *v > 0.0));
    assert_eq!(&std::fs::read(&exr).unwrap()[..4], &[0x76, 0x2f, 0x31, 0x01]);
}

#[test]
fn the_built_in_cornell_box_renders_with_a_summary() {
    let d = tmpdir();
    let out = d.path().join("cornell.png");
    let o = bin()
        .args(["render", "-o"])
        .arg(&out)
        .args(["--resolution", "48x48", "--element-size", "120", "--spp", "1"])
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    for k in ["elements", "form factors", "solve", "render", "total"] {
        assert!(err.contains(k), "summary lacks '{k}': {err}");
    }
    assert!(out.exists());
}

#[test]
fn every_solver_and_mode_runs_from_the_command_line() {
    let d = tmpdir();
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    for solver in ["direct", "jacobi", "gauss-seidel", "shooting"] {
        for mode in ["interpolate", "gather"] {
            let out = d.path().join(format!("{solver}-{mode}.png"));
            let o = bin()
                .arg("render")
                .arg(&scene)
                .arg("-o")
                .arg(&out)
                .args(["-q", "--solver", solver, "--mode", mode, "--spp", "1"])
                .output()
                .unwrap();
            assert!(o.status.success(), "{solver} {mode}: {}", stderr(&o));
        }
    }
}

#[test]
fn a_failed_run_keeps_the_previous_output() {
    let d = tmpdir();
    let out = d.path().join("keep.png");
    std::fs::write(&out, b"previous").unwrap();
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, GOOD.replace("0.7, 0.6, 0.5", "1.7, 0.6, 0.5")).unwrap();
    let o = bin().arg("render").arg(&scene).arg("-o").arg(&out).output().unwrap();
    assert!(!o.status.success());
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
}

#[test]
fn missing_scene_file() {
    let d = tmpdir();
    let out = d.path().join("x.png");
    let o = bin()
        .arg("render")
        .arg(d.path().join("nope.toml"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("nope.toml"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn unknown_output_extension() {
    let d = tmpdir();
    let o = bin()
        .arg("render")
        .arg("-o")
        .arg(d.path().join("x.bmp"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains(".bmp"), "{}", stderr(&o));
}

#[test]
fn toml_syntax_error() {
    bad(&GOOD.replace("fov = 40", "fov = = 40"), &["scene.toml:6:"]);
}

#[test]
fn unknown_key_suggests_the_right_one() {
    bad(&GOOD.replace("fov = 40", "fvo = 40"), &["scene.toml:6:", "fvo", "fov"]);
}

#[test]
fn wrong_type() {
    bad(&GOOD.replace("fov = 40", "fov = \"wide\""), &["scene.toml:6:"]);
}

#[test]
fn reflectance_out_of_range() {
    bad(
        &GOOD.replace("0.7, 0.6, 0.5", "0.7, 1.0, 0.5"),
        &["scene.toml:10:", "reflectance"],
    );
}

#[test]
fn reflectance_not_finite() {
    bad(
        &GOOD.replace("0.7, 0.6, 0.5", "0.7, nan, 0.5"),
        &["scene.toml:10:", "reflectance"],
    );
}

#[test]
fn negative_emission() {
    bad(
        &GOOD.replace("emission = 10", "emission = -10"),
        &["scene.toml:11:", "emission"],
    );
}

#[test]
fn emission_too_large_to_compute_with() {
    // 1e308 W/m² overflows the emitted power to infinity; the loader refuses it with the bound.
    bad(
        &GOOD.replace("emission = 10", "emission = 1e308"),
        &["scene.toml:11:", "emission", "too large", "1e30"],
    );
    bad(
        &GOOD.replace("emission = 10", "emission = nan"),
        &["scene.toml:11:", "emission", "not a finite number"],
    );
}

#[test]
fn polygon_with_two_vertices() {
    bad(
        &GOOD.replace(
            "[[0.4, 0.99, 0.4], [0.6, 0.99, 0.4], [0.6, 0.99, 0.6], [0.4, 0.99, 0.6]]",
            "[[0.4, 0.99, 0.4], [0.6, 0.99, 0.4]]",
        ),
        &["scene.toml:", "3"],
    );
}

#[test]
fn polygon_with_zero_area() {
    bad(
        &GOOD.replace(
            "[[0.4, 0.99, 0.4], [0.6, 0.99, 0.4], [0.6, 0.99, 0.6], [0.4, 0.99, 0.6]]",
            "[[0.4, 0.99, 0.4], [0.5, 0.99, 0.4], [0.6, 0.99, 0.4]]",
        ),
        &["scene.toml:", "area"],
    );
}

#[test]
fn non_planar_polygon() {
    bad(
        &GOOD.replace(
            "[0.6, 0.99, 0.6], [0.4, 0.99, 0.6]]",
            "[0.6, 0.5, 0.6], [0.4, 0.99, 0.6]]",
        ),
        &["scene.toml:", "planar"],
    );
}

#[test]
fn material_that_does_not_exist() {
    bad(
        &GOOD.replace("material = \"wall\"", "material = \"wal\""),
        &["scene.toml:", "wal", "wall"],
    );
}

#[test]
fn camera_looking_along_up() {
    bad(
        &GOOD.replace("up = [0, 1, 0]", "up = [0, 0, 1]"),
        &["scene.toml:", "up"],
    );
}

#[test]
fn zero_resolution() {
    bad(
        &GOOD.replace("resolution = [24, 16]", "resolution = [0, 16]"),
        &["scene.toml:", "resolution"],
    );
}

#[test]
fn image_sizes_and_counts_past_their_bounds() {
    for size in ["[4294967295, 4294967295]", "[65536, 65536]", "[100000, 100000]"] {
        bad(
            &GOOD.replace("resolution = [24, 16]", &format!("resolution = {size}")),
            &["scene.toml:", "resolution", "16384"],
        );
    }
    bad(
        &format!("{GOOD}\n[form_factors]\nvisibility_rays = 4294967295\n"),
        &["scene.toml:", "visibility_rays", "65536"],
    );
    bad(
        &format!("{GOOD}\n[render]\nsamples_per_pixel = 4294967295\n"),
        &["scene.toml:", "samples_per_pixel", "65536"],
    );
    let d = tmpdir();
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let out = d.path().join("out.png");
    for (flag, value, needle) in [
        ("--resolution", "65536x65536", "16384"),
        ("--spp", "4294967295", "--spp 4294967295 is more than 65536"),
        ("--threads", "100000", "--threads 100000 is outside 1 to 1024"),
    ] {
        let o = bin()
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .args([flag, value])
            .output()
            .unwrap();
        let err = stderr(&o);
        assert!(!o.status.success() && !err.contains("panicked"), "{flag}: {err}");
        assert!(err.contains(needle), "{flag}: {err}");
        assert!(!out.exists());
    }
}

#[test]
fn missing_obj_file() {
    let text = format!("{GOOD}\n[[objects]]\ntype = \"mesh\"\nfile = \"missing.obj\"\nmaterial = \"wall\"\n");
    bad(&text, &["scene.toml:", "missing.obj"]);
}

/// A luminaire renders; a damaged photometric file and a zero aim exit 1 naming the file's line
/// (or the scene's), with no output.
#[test]
fn luminaires_render_and_bad_photometric_files_are_refused() {
    let d = tmpdir();
    let ies = "IESNA:LM-63-2002\n[TEST] t\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 1\n0 45 90\n0\n5 4 0\n";
    std::fs::write(d.path().join("down.ies"), ies).unwrap();
    std::fs::write(d.path().join("broken.ies"), ies.replace("5 4 0", "5 -4 0")).unwrap();
    let lum = |file: &str, aim: &str| {
        format!("unit = \"m\"\n{GOOD}\n[[luminaires]]\nfile = \"{file}\"\nposition = [0.5, 0.9, 0.5]\naim = {aim}\n")
    };
    let (o, out) = run_scene(d.path(), &lum("down.ies", "[0, -1, 0]"), "lit.png");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.exists());
    for (text, needles) in [
        (
            lum("broken.ies", "[0, -1, 0]"),
            ["broken.ies", "line 8: negative candela"],
        ),
        (lum("down.ies", "[0, 0, 0]"), ["scene.toml:", "aimed at a zero vector"]),
    ] {
        let (o, out) = run_scene(d.path(), &text, "bad.png");
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            needles.iter().all(|n| err.contains(n)) && !err.contains("panicked"),
            "{err}"
        );
        assert!(!out.exists());
    }
}

#[test]
fn malformed_obj_file() {
    let d = tmpdir();
    std::fs::write(d.path().join("broken.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 zebra\n").unwrap();
    let text = format!("{GOOD}\n[[objects]]\ntype = \"mesh\"\nfile = \"broken.obj\"\nmaterial = \"wall\"\n");
    let (o, out) = run_scene(d.path(), &text, "out.png");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("broken.obj") && !err.contains("panicked"), "{err}");
    assert!(!out.exists());
}

#[test]
fn schema_command_prints_the_checked_in_schema() {
    let o = bin().arg("schema").output().unwrap();
    assert!(o.status.success());
    let printed = String::from_utf8(o.stdout).unwrap();
    let checked_in =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scene.schema.json")).unwrap();
    assert_eq!(
        printed.trim(),
        checked_in.trim(),
        "docs/scene.schema.json is stale: run `radiosity schema -o docs/scene.schema.json`"
    );
}

#[test]
fn snapshots_are_written_and_the_last_is_the_final_image() {
    let d = tmpdir();
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let out = d.path().join("final.png");
    let snaps = d.path().join("snaps");
    for solver in ["jacobi", "shooting", "hierarchical"] {
        let o = bin()
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .arg("--snapshots")
            .arg(&snaps)
            .args(["--every", "1", "--solver", solver, "-q"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let mut names: Vec<_> = std::fs::read_dir(&snaps).unwrap().map(|e| e.unwrap().path()).collect();
        names.sort();
        assert!(names.len() >= 3, "{solver}: {names:?}");
        assert_eq!(
            std::fs::read(names.last().unwrap()).unwrap(),
            std::fs::read(&out).unwrap()
        );
        std::fs::remove_dir_all(&snaps).unwrap();
    }
}

#[test]
fn an_interrupted_solve_writes_the_solution_so_far_and_no_partial_file() {
    for solver in ["jacobi", "hierarchical"] {
        let d = tmpdir();
        let scene = d.path().join("scene.toml");
        std::fs::write(&scene, GOOD).unwrap();
        let out = d.path().join("stopped.png");
        let o = bin()
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .args(["--solver", solver])
            .env("RADIOSITY_STOP_AFTER_ITERATIONS", "2")
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(130), "{solver}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("stopped after 2 iterations"),
            "{solver}: {}",
            stderr(&o)
        );
        assert!(
            stderr(&o).contains("interrupted before it converged") && !stderr(&o).contains("NOT converged"),
            "{solver}: {}",
            stderr(&o)
        );
        let bytes = std::fs::read(&out).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let left: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 2, "{solver}: only the scene and the image: {left:?}");
    }
}

#[test]
fn converge_writes_a_chart_and_a_csv_for_every_solver() {
    let d = tmpdir();
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let png = d.path().join("conv.png");
    let o = bin()
        .arg("converge")
        .arg(&scene)
        .arg("-o")
        .arg(&png)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let csv = std::fs::read_to_string(d.path().join("conv.csv")).unwrap();
    for solver in ["jacobi", "gaussseidel", "shooting", "direct"] {
        let last: f64 = csv
            .lines()
            .rfind(|l| l.starts_with(&format!("{solver},")))
            .unwrap()
            .rsplit(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(last < 1e-7, "{solver} ends at residual {last}");
    }
    let o = bin()
        .arg("converge")
        .arg(&scene)
        .arg("-o")
        .arg(d.path().join("conv.svg"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

/// The names in a folder, sorted.
fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_signal_during_a_write_removes_the_unfinished_file() {
    for signal in ["INT", "TERM", "HUP"] {
        let d = tmpdir();
        let scene = d.path().join("scene.toml");
        std::fs::write(&scene, GOOD).unwrap();
        let child = bin()
            .arg("mesh")
            .arg(&scene)
            .arg("-o")
            .arg(d.path().join("out.ply"))
            .arg("--quiet")
            // every write waits a minute with its temporary file made: the signal comes then
            .env("RADIOSITY_TEST_PAUSE_WRITES_MS", "60000")
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let tmp = format!(".radiosity-{}-", child.id());
        let t = std::time::Instant::now();
        while !names_in(d.path()).iter().any(|n| n.starts_with(&tmp)) {
            assert!(
                t.elapsed().as_secs() < 60,
                "{signal}: no temporary file: {:?}",
                names_in(d.path())
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let killed = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "{signal}: {}", stderr(&o));
        assert!(stderr(&o).contains("interrupted"), "{signal}: {}", stderr(&o));
        assert_eq!(names_in(d.path()), ["scene.toml"], "{signal}");
    }
}

#[test]
fn a_write_removes_the_stale_temporary_files_of_dead_processes() {
    let d = tmpdir();
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let an_hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    // a process id above Linux's largest (2^22) was never alive; this test's own process is
    let dead = ".radiosity-4194999999-aB3dEf.tmp";
    let live = format!(".radiosity-{}-aB3dEf.tmp", std::process::id());
    let young = ".radiosity-4194999998-aB3dEf.tmp";
    // the names of earlier versions (no process id): removed once old too
    let old_style = ".radiosity-aB3dEf.tmp";
    let young_old_style = ".radiosity-Zz9yX8.tmp";
    let other = ".radiosity-notes.tmp";
    for (name, old) in [
        (dead, true),
        (live.as_str(), true),
        (young, false),
        (old_style, true),
        (young_old_style, false),
        (other, true),
    ] {
        let f = std::fs::File::create(d.path().join(name)).unwrap();
        if old {
            f.set_modified(an_hour_ago).unwrap();
        }
    }
    let o = bin()
        .arg("mesh")
        .arg(&scene)
        .arg("-o")
        .arg(d.path().join("out.ply"))
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mut expected = vec![
        other.to_string(),
        young_old_style.to_string(),
        young.to_string(),
        live,
        "out.ply".into(),
        "scene.toml".into(),
    ];
    expected.sort();
    assert_eq!(names_in(d.path()), expected);
}

/// A heater (a small box) at 500 °C (ε 0.9) in a box room at 300 K (ε 0.6), with an adiabatic
/// block (ε 0.3).
const THERMAL: &str = r#"
[camera]
eye = [0.5, 0.5, 0.02]
look_at = [0.5, 0.5, 0.5]
fov = 40
resolution = [8, 8]

[materials]
wall = { reflectance = 0.5, emissivity = 0.6 }
hot = { reflectance = 0.2, emissivity = 0.9 }
block = { reflectance = 0.5, emissivity = 0.3 }

[[objects]]
name = "room"
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
inward = true
material = "wall"
temperature = 300

[[objects]]
name = "heater"
type = "box"
material = "hot"
min = [0.4, 0.1, 0.4]
max = [0.6, 0.3, 0.6]
temperature_c = 500

[[objects]]
name = "block"
type = "box"
material = "block"
min = [0.1, 0.6, 0.1]
max = [0.3, 0.8, 0.3]
adiabatic = true
"#;

fn run_thermal(dir: &Path, text: &str, extra: &[&str]) -> (Output, PathBuf) {
    let scene = dir.join("thermal.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("results.csv");
    let o = bin()
        .arg("thermal")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    (o, out)
}

#[test]
fn thermal_writes_each_objects_exchange_and_script_f() {
    let d = tmpdir();
    let f = d.path().join("F.csv");
    let (o, out) = run_thermal(d.path(), THERMAL, &["--script-f", f.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("energy balance") && err.contains("wrote"), "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "name,area,emissivity,temperature_K,heat_flux_W_m2,heat_W,radiosity_W_m2,irradiation_W_m2"
    );
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    let num = |r: usize, c: usize| rows[r][c].parse::<f64>().unwrap();
    assert_eq!(
        rows.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(),
        ["room", "heater", "block"]
    );
    assert_eq!(num(1, 3), 773.15);
    assert!((num(1, 1) - 0.24).abs() < 1e-12 && num(1, 2) == 0.9);
    // the heater heats the room; the block passes on all it gets; the heat balances
    assert!(num(1, 5) > 0.0 && num(0, 5) < 0.0);
    assert!(num(2, 5).abs() < 1e-9 * num(1, 5), "{}", num(2, 5));
    assert!(num(2, 3) > 300.0 && num(2, 3) < 773.15);
    let total: f64 = (0..3).map(|r| num(r, 5)).sum();
    assert!(total.abs() < 1e-9 * num(1, 5), "{total}");
    // script-F: a 3 × 3 table with names, reciprocal
    let table = std::fs::read_to_string(&f).unwrap();
    let t: Vec<Vec<&str>> = table.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(t[0], ["from\\to", "room", "heater", "block"]);
    let sf = |i: usize, j: usize| t[i + 1][j + 1].parse::<f64>().unwrap();
    let area = [num(0, 1), num(1, 1), num(2, 1)];
    for i in 0..3 {
        for j in 0..3 {
            assert!((area[i] * sf(i, j) - area[j] * sf(j, i)).abs() < 1e-9 * area[i] * sf(i, j).max(1e-12));
        }
    }
    // per facet: the room's six faces are rows of their own
    let (o, out) = run_thermal(d.path(), THERMAL, &["--facets", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&out).unwrap().lines().count() > 7);
}

#[test]
fn thermal_draws_a_false_colour_image_of_temperature_or_heat_flux() {
    let d = tmpdir();
    let png_size = |p: &Path| {
        let b = std::fs::read(p).unwrap();
        assert_eq!(&b[1..4], b"PNG", "{} is not a PNG", p.display());
        let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        (be(16), be(20))
    };
    for (quantity, name) in [
        (None, "t.png"),
        (Some("temperature"), "t2.png"),
        (Some("heat-flux"), "q.png"),
    ] {
        let image = d.path().join(name);
        let mut extra = vec!["--image", image.to_str().unwrap()];
        extra.extend(quantity.iter().flat_map(|q| ["--quantity", q]));
        let (o, out) = run_thermal(d.path(), THERMAL, &extra);
        let err = stderr(&o);
        assert!(o.status.success(), "{quantity:?}: {err}");
        assert!(
            out.exists() && err.contains(&format!("wrote {}", image.display())),
            "{err}"
        );
        // the camera's 8 × 8 pixels beside the legend
        let (w, h) = png_size(&image);
        assert!(w == 8 + 200 && h >= 90, "{w} × {h}");
    }
    assert_eq!(
        std::fs::read(d.path().join("t.png")).unwrap(),
        std::fs::read(d.path().join("t2.png")).unwrap(),
        "temperature is the default"
    );
    assert_ne!(
        std::fs::read(d.path().join("t.png")).unwrap(),
        std::fs::read(d.path().join("q.png")).unwrap()
    );
}

/// A bad thermal scene: exit 1, every needle in the message, no results file.
fn bad_thermal(text: &str, extra: &[&str], needles: &[&str]) {
    let d = tmpdir();
    let (o, out) = run_thermal(d.path(), text, extra);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "missing '{n}' in:\n{err}");
    }
    assert!(!out.exists(), "an output file was written");
}

#[test]
fn thermal_refuses_bad_models_with_the_place_and_a_hint() {
    bad_thermal(
        &THERMAL.replacen("emissivity = 0.9", "emissivity = 1.3", 1),
        &[],
        &[
            "thermal.toml:10:",
            "emissivity 1.3 of material `hot` is outside (0, 1]",
            "help: a grey surface has 0 < ε ≤ 1",
        ],
    );
    bad_thermal(
        &THERMAL.replacen("temperature = 300", "temperature = -20", 1),
        &[],
        &["thermal.toml:20:", "below absolute zero", "temperature_c"],
    );
    bad_thermal(
        &THERMAL.replacen("adiabatic = true", "adiabatic = true\nheat_flux = 50", 1),
        &[],
        &[
            "gives two boundary conditions, `heat_flux` and `adiabatic`",
            "help: an object has one",
        ],
    );
    bad_thermal(
        &THERMAL.replacen("temperature = 300", "adiabatic = true", 1).replacen(
            "temperature_c = 500",
            "heat_flux = 1000",
            1,
        ),
        &[],
        &["no object has a fixed temperature", "hint: fix the temperature"],
    );
    bad_thermal(
        &THERMAL.replacen("adiabatic = true\n", "", 1),
        &[],
        &["`block` (objects[2]) has no thermal boundary condition"],
    );
    bad_thermal(THERMAL, &["--script-f", "F.txt"], &["cannot tell the matrix format"]);
    bad_thermal(
        THERMAL,
        &["--quantity", "heat-flux"],
        &["--quantity says what --image shows", "add --image out.png"],
    );
    bad_thermal(THERMAL, &["--image", "t.jpg"], &["--image `t.jpg` is not a .png file"]);
    // spectral bands: the exchange runs, but script-F is for grey surfaces and writes nothing
    let banded = THERMAL
        .replacen("[materials]", "[thermal]\nbands = [4.0]\n\n[materials]", 1)
        .replacen("emissivity = 0.6", "emissivity = [0.2, 0.9]", 1);
    bad_thermal(&banded, &["--script-f", "F.csv"], &["script-F", "2 spectral bands"]);
    let d = tmpdir();
    let (o, out) = run_thermal(d.path(), &banded, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&out).unwrap().contains("room"));
    let d = tmpdir();
    let (o, out) = run_thermal(d.path(), THERMAL, &["--image", "t.png", "--quantity", "flux"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("possible values: temperature, heat-flux"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    let o = bin()
        .args(["thermal", "room.vs3", "-o", "r.csv", "--image", "t.png"])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--image needs a scene's camera"), "{}", stderr(&o));
    let d = tmpdir();
    let scene = d.path().join("thermal.toml");
    std::fs::write(&scene, THERMAL).unwrap();
    let o = bin()
        .arg("thermal")
        .arg(&scene)
        .arg("-o")
        .arg(d.path().join("r.json"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is not a .csv file"), "{}", stderr(&o));
}

#[test]
fn the_help_states_the_memory_budgets_default_and_why() {
    let o = bin().args(["render", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    assert!(
        help.contains("solver.memory_budget_mib: 8192 MiB by default and never more than nine tenths"),
        "{help}"
    );
    assert!(help.contains("not the whole machine"), "{help}");
}

#[test]
fn illuminance_writes_a_report_and_refuses_bad_grids() {
    let d = tmpdir();
    let scene = d.path().join("scene.toml");
    let report = d.path().join("report");
    let run = |grid: &str| {
        std::fs::write(&scene, format!("unit = \"m\"\n{GOOD}\n[[grids]]\n{grid}")).unwrap();
        bin()
            .arg("illuminance")
            .arg(&scene)
            .arg("-o")
            .arg(&report)
            .arg("--quiet")
            .output()
            .unwrap()
    };
    // the grid's first key is on line 32
    let o = run("name = \"desk top\"\nheight = 0.5\nextent = [[0, 0], [1, 1]]\nspacing = 0.25\n");
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        table.contains("Em [lx]") && table.contains("desk top  work plane") && table.contains("U0"),
        "{table}"
    );
    let csv = std::fs::read_to_string(report.join("desk_top.csv")).unwrap();
    assert_eq!(csv.lines().count(), 17);
    assert!(csv.starts_with("x,y,z,u,v,eh,eh_direct,eh_indirect,ev,"));
    assert_eq!(std::fs::read_to_string(report.join("summary.txt")).unwrap(), table);
    assert!(std::fs::read(report.join("desk_top.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let json = std::fs::read_to_string(report.join("grids.json")).unwrap();
    assert!(json.contains("\"eh_indirect\"") && json.contains("\"u0\""));
    let png = |name: &str| image::open(report.join(name)).unwrap().to_rgb8();
    assert_eq!(png("desk_top.png").dimensions(), (1000, 760));
    std::fs::remove_dir_all(&report).unwrap();
    // surface grids are plotted too: the box room's six faces as 3 × 2 panels, a lone polygon
    // as one, each with its legend (a swatch of the ramp beside the first band's label)
    for (grid, file, size) in [
        (
            "name = \"room walls\"\nsurface = \"room\"\nspacing = 0.25\n",
            "room_walls.png",
            (170 + 3 * 600, 40 + 2 * 460),
        ),
        (
            "name = \"lamp\"\nsurface = \"lamp\"\nspacing = 0.05\n",
            "lamp.png",
            (1000, 760),
        ),
    ] {
        let o = run(grid);
        assert!(o.status.success(), "{}", stderr(&o));
        let img = png(file);
        assert_eq!(img.dimensions(), size, "{file}");
        let swatch = img.get_pixel(size.0 - 170 + 32, 70 + 11).0;
        assert!(swatch != [255, 255, 255], "{file}: no legend swatch");
        let coloured = img
            .pixels()
            .filter(|p| p.0 != [255, 255, 255] && p.0[0] != p.0[1])
            .count();
        assert!(coloured > 10_000, "{file}: {coloured} coloured pixels");
        std::fs::remove_dir_all(&report).unwrap();
    }
    for (grid, needles) in [
        (
            "height = 5\nextent = [[0, 0], [1, 1]]\n",
            &["scene.toml:32:1", "outside the scene", "help:"][..],
        ),
        (
            "height = 0.5\nextent = [[0, 0], [2, 1]]\n",
            &["scene.toml:33:1", "reaches outside the scene"][..],
        ),
        (
            "height = 0.5\nextent = [[0, 0], [1, 1]]\nspacing = 0\n",
            &["scene.toml:34:1", "spacing of 0", "EN 12464-1"][..],
        ),
        (
            "surface = \"rom\"\n",
            &["scene.toml:32:1", "no object has that name", "did you mean `room`"][..],
        ),
    ] {
        let o = run(grid);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            needles.iter().all(|n| err.contains(n)) && !err.contains("panicked"),
            "{err}"
        );
        assert!(!report.exists(), "a report was written");
    }
}

/// `radiosity illuminance` of a scene with a luminaire solved by hierarchical radiosity: the
/// report is written, its direct light is the dense solve's (the same luminaire at the same
/// points), and its Em within 3% of the dense solve's (measured 2.1%; the dense faces are 2 × 2
/// elements here: the same room without the luminaire differs by 1.7%).
#[test]
fn illuminance_of_luminaires_by_hierarchical_radiosity() {
    let d = tmpdir();
    let ies = "IESNA:LM-63-2002\n[TEST] t\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 1\n0 45 90\n0\n50 40 0\n";
    std::fs::write(d.path().join("down.ies"), ies).unwrap();
    let report = |method: &str| {
        let scene = d.path().join(format!("{method}.toml"));
        let out = d.path().join(format!("report-{method}"));
        std::fs::write(
            &scene,
            format!(
                "unit = \"m\"\n{GOOD}\n[solver]\nmethod = \"{method}\"\n[[luminaires]]\nfile = \"down.ies\"\n\
                 position = [0.5, 0.9, 0.5]\naim = [0, -1, 0]\n[[grids]]\nname = \"floor\"\nheight = 0.1\n\
                 extent = [[0.1, 0.1], [0.9, 0.9]]\nspacing = 0.2\n"
            ),
        )
        .unwrap();
        let o = bin()
            .arg("illuminance")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .arg("--quiet")
            .output()
            .unwrap();
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("grids.json")).unwrap()).unwrap();
        let g = &json["grids"][0];
        let direct: Vec<f64> = g["points"]["eh_direct"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        (g["statistics"]["horizontal"]["mean"].as_f64().unwrap(), direct)
    };
    let (em_dense, direct_dense) = report("gauss-seidel");
    let (em, direct) = report("hierarchical");
    assert_eq!(direct, direct_dense);
    assert!(direct.iter().all(|&e| e > 0.0), "{direct:?}");
    assert!(
        (em - em_dense).abs() <= 0.03 * em_dense,
        "Em {em} lx vs {em_dense} lx dense"
    );
}

#[test]
fn false_colour_images_in_lux_and_candela_with_a_legend() {
    let d = tmpdir();
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, format!("unit = \"m\"\n{GOOD}")).unwrap();
    for q in ["illuminance", "luminance"] {
        let out = d.path().join(format!("{q}.png"));
        let o = bin()
            .args(["render", "--quiet", "--false-colour", q, "-o"])
            .arg(&out)
            .arg(&scene)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let png = std::fs::read(&out).unwrap();
        assert!(png.starts_with(b"\x89PNG"));
        // the image's 24 pixels and the legend's 200
        assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 224);
    }
    let o = bin()
        .args(["render", "--quiet", "--false-colour", "luminance", "-o"])
        .arg(d.path().join("map.exr"))
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("needs a PNG output"), "{}", stderr(&o));
    assert!(!d.path().join("map.exr").exists());
}

/// 33 small emitting polygons, each its own object (more than the 16 luminaires the direct mode
/// takes by default): the default image interpolates and says why, `--mode direct` keeps the
/// direct mode, and the summary names the mode each image was made in.
#[test]
fn the_summary_names_the_render_mode_used() {
    let d = tmpdir();
    let mut text = GOOD.replace("emission = 10", "emission = 1");
    for k in 0..33 {
        let x = 0.05 + 0.025 * k as f64;
        text += &format!(
            "\n[[objects]]\nname = \"spot{k}\"\ntype = \"polygon\"\nmaterial = \"lamp\"\nvertices = [[{x}, 0.98, 0.3], [{}, 0.98, 0.3], [{}, 0.98, 0.32], [{x}, 0.98, 0.32]]\n",
            x + 0.01,
            x + 0.01
        );
    }
    let scene = d.path().join("scene.toml");
    std::fs::write(&scene, &text).unwrap();
    for (args, mode) in [(&[][..], "Interpolate"), (&["--mode", "direct"][..], "Direct")] {
        let o = bin()
            .arg("render")
            .arg(&scene)
            .args(args)
            .arg("-o")
            .arg(d.path().join("out.png"))
            .output()
            .unwrap();
        let err = stderr(&o);
        assert!(o.status.success(), "{err}");
        let fallback = "34 emitting objects are more than the direct mode takes by default (16); interpolating the solution instead";
        assert_eq!(err.contains(fallback), mode == "Interpolate", "{err}");
        let line = err
            .lines()
            .find(|l| l.trim_start().starts_with("render "))
            .unwrap_or_default();
        assert!(line.ends_with(mode), "{line}");
    }
}
