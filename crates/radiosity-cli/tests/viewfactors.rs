//! `radiosity viewfactors`: formats read back, groups, enforcement, robustness, bad input.

use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_radiosity"))
}

/// A unit cube seen from inside: six quads facing in, the floor in its own group.
const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
g floor\nf 5 6 2 1\ng walls\nf 3 7 8 4\nf 4 8 5 1\nf 6 7 3 2\nf 2 3 4 1\nf 8 7 6 5\n";

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names = lines.next().unwrap().split(',').skip(1).map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').skip(1).map(|v| v.parse().unwrap()).collect())
        .collect();
    (names, rows)
}

fn read_npy(bytes: &[u8]) -> (Vec<u64>, Vec<f64>) {
    let npy = npyz::NpyFile::new(bytes).unwrap();
    let shape = npy.shape().to_vec();
    (shape, npy.into_vec::<f64>().unwrap())
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn cube_csv_npy_npz_agree_and_match_the_closed_form() {
    let d = tempfile::tempdir().unwrap();
    let obj = write(d.path(), "cube.obj", CUBE_OBJ);
    let csv = d.path().join("f.csv");
    let npy = d.path().join("f.npy");
    let npz = d.path().join("f.npz");
    for out in [&csv, &npy, &npz] {
        let o = run(&[
            "viewfactors",
            &obj,
            "-o",
            out.to_str().unwrap(),
            "--method",
            "exact",
            "-q",
        ]);
        assert!(o.status.success(), "{}", err(&o));
    }
    let (names, rows) = read_csv(&csv);
    assert_eq!(names.len(), 6);
    assert_eq!(names[0], "floor/0");
    for r in &rows {
        assert!((r.iter().sum::<f64>() - 1.0).abs() < 1e-6);
    }
    // floor (y = 0) to ceiling (y = 1): Howell C-11 for a unit square at distance 1
    assert!((rows[0][1] - 0.19982489569838738).abs() < 1e-6, "{}", rows[0][1]);
    let (shape, dense) = read_npy(&std::fs::read(&npy).unwrap());
    assert_eq!(shape, vec![6, 6]);
    for i in 0..6 {
        for j in 0..6 {
            assert_eq!(dense[i * 6 + j], rows[i][j]);
        }
    }
    // NPZ: sparse COO as scipy.sparse.save_npz writes it
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&npz).unwrap()).unwrap();
    let mut member = |name: &str| {
        let mut f = zip.by_name(name).unwrap();
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut b).unwrap();
        b
    };
    let row: Vec<i32> = npyz::NpyFile::new(&member("row.npy")[..]).unwrap().into_vec().unwrap();
    let col: Vec<i32> = npyz::NpyFile::new(&member("col.npy")[..]).unwrap().into_vec().unwrap();
    let data: Vec<f64> = npyz::NpyFile::new(&member("data.npy")[..]).unwrap().into_vec().unwrap();
    let shape: Vec<i64> = npyz::NpyFile::new(&member("shape.npy")[..])
        .unwrap()
        .into_vec()
        .unwrap();
    assert_eq!(shape, vec![6, 6]);
    assert_eq!(data.len(), 30, "every face sees the five others");
    for k in 0..data.len() {
        assert_eq!(data[k], rows[row[k] as usize][col[k] as usize]);
    }
    assert!(member("format.npy").ends_with(b"coo"));
}

#[test]
fn groups_labels_and_enforcement() {
    let d = tempfile::tempdir().unwrap();
    let obj = write(d.path(), "cube.obj", CUBE_OBJ);
    let out = d.path().join("g.csv");
    let o = run(&[
        "viewfactors",
        &obj,
        "-o",
        out.to_str().unwrap(),
        "--groups",
        "--method",
        "exact",
        "-q",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let (names, rows) = read_csv(&out);
    assert_eq!(names, vec!["floor", "walls"]);
    assert!(rows[0][0].abs() < 1e-12 && (rows[0][1] - 1.0).abs() < 1e-6);
    // a label file: top and bottom versus the four sides
    let labels = write(d.path(), "labels.txt", "caps\ncaps\nsides\nsides\nsides\nsides\n");
    let o = run(&[
        "viewfactors",
        &obj,
        "-o",
        out.to_str().unwrap(),
        "--labels",
        &labels,
        "--method",
        "exact",
        "-q",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let (names, rows) = read_csv(&out);
    assert_eq!(names, vec!["caps", "sides"]);
    assert!((rows[0][0] - 0.19982489569838738).abs() < 1e-6);
    // a noisy method, then both corrections: rows sum to 1 and the matrix is reciprocal
    let o = run(&[
        "viewfactors",
        &obj,
        "-o",
        out.to_str().unwrap(),
        "--method",
        "hemisphere",
        "--rays",
        "64",
        "--enforce",
        "reciprocity,closure",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(err(&o).contains("after --enforce"), "{}", err(&o));
    let (_, rows) = read_csv(&out);
    for i in 0..6 {
        assert!((rows[i].iter().sum::<f64>() - 1.0).abs() < 1e-5);
        for j in 0..6 {
            assert!((rows[i][j] - rows[j][i]).abs() < 1e-5, "equal areas: F_ij = F_ji");
        }
    }
}

#[test]
fn stl_and_ply_inputs() {
    let d = tempfile::tempdir().unwrap();
    // two facing unit squares at distance 1, as triangles
    let tris = [
        ([0., 0., 0.], [1., 0., 0.], [1., 1., 0.]),
        ([0., 0., 0.], [1., 1., 0.], [0., 1., 0.]),
        ([0., 0., 1.], [1., 1., 1.], [1., 0., 1.]),
        ([0., 0., 1.], [0., 1., 1.], [1., 1., 1.]),
    ];
    let mut stl = String::from("solid plates\n");
    for (a, b, c) in tris {
        stl += "facet normal 0 0 0\nouter loop\n";
        for v in [a, b, c] {
            stl += &format!("vertex {} {} {}\n", v[0], v[1], v[2]);
        }
        stl += "endloop\nendfacet\n";
    }
    stl += "endsolid plates\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n\
element face 2\nproperty list uchar int vertex_indices\nend_header\n\
0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n4 0 1 2 3\n4 4 7 6 5\n";
    for (name, text) in [("plates.stl", stl.as_str()), ("plates.ply", ply)] {
        let input = write(d.path(), name, text);
        let out = d.path().join("p.csv");
        let o = run(&[
            "viewfactors",
            &input,
            "-o",
            out.to_str().unwrap(),
            "--groups",
            "--method",
            "exact",
            "-q",
        ]);
        assert!(o.status.success(), "{name}: {}", err(&o));
        let (_, rows) = read_csv(&out);
        assert_eq!(rows.len(), 1, "one group per STL/PLY file");
        // the group holds both plates: F(group → group) = F(plate → other plate)
        assert!(
            (rows[0][0] - 0.19982489569838738).abs() < 1e-6,
            "{name}: {}",
            rows[0][0]
        );
    }
}

#[test]
fn degenerate_and_non_planar_faces_warn_and_stay_finite() {
    let d = tempfile::tempdir().unwrap();
    let text = format!("{CUBE_OBJ}v 0.5 0.5 0.5\nv 0.6 0.5 0.5\nv 0.7 0.5 0.5\nf 9 10 11\nv 0.2 0.2 0.2\nv 0.8 0.2 0.2\nv 0.8 0.8 0.5\nv 0.2 0.8 0.2\nf 12 13 14 15\n");
    let obj = write(d.path(), "odd.obj", &text);
    let out = d.path().join("o.npy");
    let o = run(&["viewfactors", &obj, "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", err(&o));
    let e = err(&o);
    assert!(e.contains("zero area") && e.contains("non-planar"), "{e}");
    let (shape, f) = read_npy(&std::fs::read(&out).unwrap());
    assert_eq!(shape, vec![8, 8]);
    assert!(f.iter().all(|v| v.is_finite() && *v >= 0.0 && *v <= 1.0));
}

#[test]
fn bad_viewfactor_inputs() {
    let d = tempfile::tempdir().unwrap();
    let obj = write(d.path(), "cube.obj", CUBE_OBJ);
    let out = d.path().join("x.csv");
    let o = out.to_str().unwrap();
    let bad_index = write(d.path(), "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    let labels = write(d.path(), "labels.txt", "a\nb\n");
    let hemicube = |r| {
        vec![
            "viewfactors",
            obj.as_str(),
            "-o",
            o,
            "--method",
            "hemicube",
            "--resolution",
            r,
        ]
    };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["viewfactors", "missing.obj", "-o", o], "missing.obj"),
        (vec!["viewfactors", &obj, "-o", "x.bmp"], ".npy"),
        (vec!["viewfactors", "cube.dae", "-o", o], "mesh format"),
        (vec!["viewfactors", &bad_index, "-o", o], "bad.obj"),
        (
            vec!["viewfactors", &obj, "-o", o, "--labels", &labels],
            "2 labels for 6 faces",
        ),
        (
            vec!["viewfactors", &obj, "-o", o, "--method", "hemicube", "--no-obstruction"],
            "no-obstruction",
        ),
        (hemicube("7"), "even"),
        (vec!["viewfactors", &obj, "-o", o, "--threshold", "-1"], "threshold"),
        // counts that would wrap or run without end are refused, not computed
        (
            vec!["viewfactors", &obj, "-o", o, "--rays", "4294967295"],
            "--rays 4294967295 is more than 65536",
        ),
        (
            vec!["viewfactors", &obj, "-o", o, "--threads", "100000"],
            "--threads 100000 is outside 1 to 1024",
        ),
        (hemicube("8192"), "from 2 to 2048"),
    ];
    for (args, needle) in cases {
        // in the temporary folder: the relative names there would be written nowhere else
        let r = bin().args(&args).current_dir(d.path()).output().unwrap();
        assert_eq!(r.status.code(), Some(1), "{args:?}: {}", err(&r));
        assert!(
            err(&r).contains(needle) && !err(&r).contains("panicked"),
            "{args:?}: {}",
            err(&r)
        );
        assert!(!out.exists());
    }
}

#[test]
fn a_scene_gives_factors_between_its_objects() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("c.csv");
    let cornell = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/cornell-box.toml");
    let o = run(&["viewfactors", cornell, "-o", out.to_str().unwrap(), "--groups", "-q"]);
    assert!(o.status.success(), "{}", err(&o));
    let (names, rows) = read_csv(&out);
    assert_eq!(names.len(), 16);
    assert!(names.contains(&"floor".to_string()));
    // the open box loses light through its front: no row sums above 1 (beyond the visibility
    // sampling noise of 256 rays per pair), most below
    for (n, r) in names.iter().zip(&rows) {
        let sum: f64 = r.iter().sum();
        assert!(sum > 0.0 && sum < 1.0 + 1e-3, "{n}: {sum}");
    }
    assert!(rows.iter().filter(|r| r.iter().sum::<f64>() < 0.99).count() > 8);
}

/// Writes shards `cuts` of `obj` with `extra` flags into `dir`; returns their paths.
fn shards(dir: &Path, obj: &str, cuts: &[&str], extra: &[&str]) -> Vec<String> {
    cuts.iter()
        .map(|rows| {
            let p = dir
                .join(format!("rows-{}.npz", rows.replace(':', "-")))
                .to_str()
                .unwrap()
                .to_string();
            let mut args = vec!["viewfactors", obj, "-o", &p, "--rows", rows, "-q"];
            args.extend(extra);
            let o = run(&args);
            assert!(o.status.success(), "{args:?}: {}", err(&o));
            p
        })
        .collect()
}

#[test]
fn shards_merged_are_bit_for_bit_the_single_run() {
    let d = tempfile::tempdir().unwrap();
    let obj = write(d.path(), "cube.obj", CUBE_OBJ);
    for (flags, out) in [
        (vec!["--rays", "16"], "f.npz"),
        (vec!["--rays", "16", "--element-size", "0.5"], "e.npz"),
        (vec!["--method", "hemisphere", "--rays", "256"], "h.csv"),
    ] {
        let (compute, merge): (Vec<&str>, Vec<&str>) =
            (flags.clone(), vec!["--groups", "--enforce", "reciprocity,closure"]);
        let single = d.path().join(out);
        let mut args = vec!["viewfactors", &obj, "-o", single.to_str().unwrap(), "-q"];
        args.extend(&compute);
        args.extend(&merge);
        assert!(run(&args).status.success());
        let parts = shards(d.path(), &obj, &["4:", "0:1", "1:4"], &compute);
        let merged = d.path().join(format!("merged-{out}"));
        let mut args = vec!["viewfactors-merge", "-o", merged.to_str().unwrap()];
        args.extend(parts.iter().map(String::as_str));
        args.extend(&merge);
        let o = run(&args);
        assert!(o.status.success(), "{}", err(&o));
        assert!(err(&o).contains("merged from 3 shard(s)"), "{}", err(&o));
        assert_eq!(
            std::fs::read(&merged).unwrap(),
            std::fs::read(&single).unwrap(),
            "{flags:?}"
        );
    }
}

#[test]
fn mismatched_overlapping_and_gappy_merges_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let obj = write(d.path(), "cube.obj", CUBE_OBJ);
    let moved = write(d.path(), "moved.obj", &CUBE_OBJ.replacen("v 0 0 0", "v 0 0 -0.5", 1));
    let a = shards(d.path(), &obj, &["0:3", "3:6", "2:5", "0:2"], &["--rays", "16"]);
    let other = shards(&d.path().join(""), &obj, &["3:"], &["--rays", "64"]);
    std::fs::rename(&other[0], d.path().join("other.npz")).unwrap();
    let b = shards(d.path(), &moved, &["3:"], &["--rays", "16"]);
    std::fs::rename(&b[0], d.path().join("moved.npz")).unwrap();
    let p = |name: &str| d.path().join(name).to_str().unwrap().to_string();
    let out = d.path().join("m.npz");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![a[0].clone(), p("other.npz")],
            "other.npz: the shard's settings differ",
        ),
        (
            vec![a[0].clone(), p("moved.npz")],
            "moved.npz: the shard is of another mesh",
        ),
        (
            vec![a[0].clone(), a[1].clone(), a[2].clone()],
            "rows-2-5.npz: rows 2:5 overlap",
        ),
        (vec![a[3].clone(), a[1].clone()], "rows 2:3 are in no shard"),
        (vec![a[0].clone()], "rows 3:6 are in no shard"),
        (vec![p("cube.obj")], "cube.obj: not an NPZ"),
    ];
    for (parts, needle) in cases {
        let mut args = vec![
            "viewfactors-merge".to_string(),
            "-o".into(),
            out.to_str().unwrap().into(),
        ];
        args.extend(parts);
        let r = run(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(r.status.code(), Some(1), "{args:?}: {}", err(&r));
        assert!(
            err(&r).contains(needle) && err(&r).contains("hint:"),
            "{args:?}: {}",
            err(&r)
        );
        assert!(!out.exists());
    }
    // flags that belong to the merge, and outputs that are not shards, are refused with --rows
    for (extra, needle) in [
        (vec!["--groups"], "--groups does not apply to --rows"),
        (vec!["--enforce", "closure"], "--enforce does not apply"),
        (vec!["--rows", "x"], "--rows x is not a row range"),
        (vec!["--rows", "5:2"], "--rows 5:2 is not within the 6 facets"),
    ] {
        let o = out.to_str().unwrap();
        let mut args = vec!["viewfactors", obj.as_str(), "-o", o];
        if !extra.contains(&"--rows") {
            args.extend(["--rows", "0:2"]);
        }
        args.extend(&extra);
        let r = run(&args);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {}", err(&r));
        assert!(err(&r).contains(needle), "{args:?}: {}", err(&r));
        assert!(!out.exists());
    }
    let csv = d.path().join("s.csv");
    let r = run(&["viewfactors", &obj, "-o", csv.to_str().unwrap(), "--rows", "0:2"]);
    assert!(err(&r).contains("--rows writes a shard (.npz)") && !csv.exists());
}

#[test]
fn a_generated_city_has_the_facets_asked_for_and_shards_like_any_mesh() {
    let d = tempfile::tempdir().unwrap();
    let city = d.path().join("city.obj");
    let c = city.to_str().unwrap();
    let o = run(&["generate", "city", "--facets", "400", "--seed", "3", "-o", c]);
    assert!(o.status.success(), "{}", err(&o));
    let text = std::fs::read_to_string(&city).unwrap();
    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
    assert!((200..=400).contains(&faces), "{faces} faces");
    assert!(err(&o).contains(&format!("wrote a city of {faces} facets")));
    // streets, a courtyard and four wings; every facet sees something but not a closed hemisphere
    let single = d.path().join("g.csv");
    let o = run(&[
        "viewfactors",
        c,
        "-o",
        single.to_str().unwrap(),
        "--rays",
        "4",
        "--groups",
        "-q",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let (names, rows) = read_csv(&single);
    assert_eq!(names.len(), 6, "{names:?}");
    for (n, r) in names.iter().zip(&rows) {
        let sum: f64 = r.iter().sum();
        assert!(sum > 0.05 && sum < 0.95, "{n}: {sum}");
    }
    let parts = shards(d.path(), c, &["0:150", "150:"], &["--rays", "4"]);
    let merged = d.path().join("m.csv");
    let mut args = vec!["viewfactors-merge", "-o", merged.to_str().unwrap(), "--groups", "-q"];
    args.extend(parts.iter().map(String::as_str));
    assert!(run(&args).status.success());
    assert_eq!(std::fs::read(&merged).unwrap(), std::fs::read(&single).unwrap());
    let r = run(&["generate", "city", "--facets", "5", "-o", c]);
    assert_eq!(r.status.code(), Some(1));
    assert!(err(&r).contains("--facets from 100"), "{}", err(&r));
}

/// View3D's example cube (crates/radiosity/tests/data/view3d/).
fn view3d_data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../radiosity/tests/data/view3d")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn a_vs3_file_gives_view3ds_output_energyplus_objects_and_a_csv() {
    let d = tempfile::tempdir().unwrap();
    let cube = view3d_data("cube.vs3");
    let txt = d.path().join("cube.out");
    let o = run(&["viewfactors", &cube, "-o", txt.to_str().unwrap(), "--format", "view3d"]);
    assert!(o.status.success(), "{}", err(&o));
    let text = std::fs::read_to_string(&txt).unwrap();
    assert!(
        text.starts_with("View3D 4.0.0 0 1 0 6          \n1 1 1 1 1 1\n"),
        "{text}"
    );
    assert!(
        text.contains("\n0.000000 0.200044 0.200044 0.199825 0.200044 0.200044\n"),
        "{text}"
    );
    assert!(text.ends_with("\n0.500 0.500 0.500 0.500 0.500 0.500\n"));
    // .idf: EnergyPlus objects named by the surfaces, the zone by --zone
    let idf = d.path().join("cube.idf");
    let o = run(&[
        "viewfactors",
        &cube,
        "-o",
        idf.to_str().unwrap(),
        "--zone",
        "ROOM 1",
        "-q",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let text = std::fs::read_to_string(&idf).unwrap();
    assert!(
        text.starts_with("ZoneProperty:UserViewFactors:BySurfaceName,\n  ROOM 1,"),
        "{text}"
    );
    assert_eq!(text.matches("!- View Factor").count(), 36);
    // the obstructed squares as CSV: the obstruction has no row or column
    let csv = d.path().join("sq.csv");
    let o = run(&[
        "viewfactors",
        &view3d_data("square-obstruction.vs3"),
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let (names, rows) = read_csv(&csv);
    assert_eq!(names, ["zeq0.0", "zeq1.0"]);
    assert!((rows[0][1] - 0.75 * 0.199_824_896).abs() < 1e-5, "{rows:?}");
}

#[test]
fn a_bad_vs3_file_exits_1_with_its_place_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let bad = write(
        d.path(),
        "bad.vs3",
        "T bad\nF 3\nV 1 0 0 0\nV 2 1 0 0\nS 1 1 2 7 0 0 0 0.5 a\n",
    );
    let out = d.path().join("out.csv");
    for args in [
        vec!["viewfactors", &bad, "-o", out.to_str().unwrap()],
        vec!["thermal", &bad, "-o", out.to_str().unwrap()],
    ] {
        let o = run(&args);
        let e = err(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.contains("bad.vs3:5:9") && e.contains("names vertex 7, but the file has 2 vertices"),
            "{e}"
        );
        assert!(!e.contains("panicked") && !out.exists(), "{e}");
    }
}

#[test]
fn thermal_on_a_vs3_file_takes_boundaries_by_surface_name() {
    let d = tempfile::tempdir().unwrap();
    let cube = view3d_data("cube.vs3");
    let out = d.path().join("t.csv");
    let f = d.path().join("F.csv");
    let mut args = vec![
        "thermal",
        &cube,
        "-o",
        out.to_str().unwrap(),
        "--script-f",
        f.to_str().unwrap(),
    ];
    args.extend([
        "--temperature",
        "zeq0=1000",
        "--temperature",
        "zeq1=300",
        "--heat-flux",
        "xeq0=0",
    ]);
    args.extend([
        "--adiabatic",
        "yeq0",
        "--adiabatic",
        "xeq1",
        "--adiabatic",
        "yeq1",
        "-q",
    ]);
    let o = run(&args);
    assert!(o.status.success(), "{}", err(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 7, "{text}");
    let hot: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(hot[..4], ["zeq0", "1.0", "0.5", "1000.0"], "{text}");
    // two grey plates (ε = 0.5) facing across the cube, four re-radiating walls between them:
    // q = σ(T₁⁴ − T₂⁴) / (1/ε₁ + 1/ε₂ − 2 + 1/(F₁₂ + F₁R/2)), F₁R = 1 − F₁₂ (Incropera 13.3)
    let f12 = 0.199_824_896;
    let q = 5.670374419e-8 * (1000f64.powi(4) - 300f64.powi(4)) / (2.0 + 1.0 / (f12 + (1.0 - f12) / 2.0));
    let got: f64 = hot[4].parse().unwrap();
    assert!((got - q).abs() < 1e-5 * q, "q = {got}, closed form {q}");
    // a surface left out, and the flags on a scene
    let o = run(&args[..args.len() - 3]);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("yeq1 have no boundary condition"), "{}", err(&o));
    let scene = write(d.path(), "s.toml", "");
    let o = run(&["thermal", &scene, "-o", out.to_str().unwrap(), "--ambient", "300"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("apply to a View3D file (.vs3) only"), "{}", err(&o));
    let o = run(&["thermal", &cube, "-o", out.to_str().unwrap(), "--temperature", "zeq0"]);
    assert!(err(&o).contains("--temperature zeq0 is not NAME=NUMBER"), "{}", err(&o));
}
