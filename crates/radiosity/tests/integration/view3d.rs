//! View3D's formats: `.vs3` read with located errors and written back unchanged in its numbers,
//! View3D's own test cases against their known answers, and the outputs (View3D's text file,
//! EnergyPlus' objects). The inputs in tests/data/view3d/ carry View3D's example geometry
//! (README.md there says where from).

use radiosity::io::view3d::output::View3dFormat;
use radiosity::io::view3d::{parse_vs3, read_vs3, vs3_text, SurfaceKind, Vs3};
use radiosity::progress::Silent;
use radiosity::viewfactor::{finish, Facets, ViewFactorOptions, ViewFactors};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/view3d")
        .join(name)
}

/// The file's matrix as `radiosity viewfactors` makes it: its corrections, its combinations.
fn factors(vs3: &Vs3) -> ViewFactors {
    let facets = Facets::from_vs3(vs3);
    let options = ViewFactorOptions {
        corrections: radiosity::viewfactor::Correction::of_vs3(vs3),
        ..Default::default()
    };
    let (vf, _) = options.compute(&facets, Default::default(), &Silent).unwrap();
    let grouping = vs3.combines().then_some((&facets.group[..], &facets.groups[..]));
    finish(vf, grouping, &options.corrections, false).vf
}

/// Opposite faces of the unit cube (Howell C-11): F = 0.199824896; adjacent (1 − F)/4.
const CUBE_OPPOSITE: f64 = 0.199_824_896;

#[test]
fn the_unit_cube_has_views_known_answers() {
    let vs3 = read_vs3(&data("cube.vs3")).unwrap();
    assert_eq!((vs3.vertices.len(), vs3.surfaces.len()), (8, 6));
    assert!(vs3.control.enclosure() && !vs3.control.script_f());
    let vf = factors(&vs3);
    assert_eq!(vf.names, ["zeq0", "xeq0", "yeq0", "zeq1", "xeq1", "yeq1"]);
    let adjacent = (1.0 - CUBE_OPPOSITE) / 4.0;
    for i in 0..6 {
        for j in 0..6 {
            let want = if i == j {
                0.0
            } else if (i + 3) % 6 == j {
                CUBE_OPPOSITE
            } else {
                adjacent
            };
            assert!(
                (vf.f(i, j) - want).abs() < 1e-5,
                "F{i}{j} = {} (want {want})",
                vf.f(i, j)
            );
        }
    }
}

/// Two unit squares a unit apart with a half square at mid-height over one corner: every ray
/// between them crosses the mid-plane at its midpoint, and by symmetry a quarter of the
/// exchange passes through each quarter of it, so the obstruction takes exactly a quarter:
/// F = 3/4 · 0.199824896. View3D 4.0 (built from source) gives 0.149870.
#[test]
fn an_obstruction_only_surface_blocks_a_quarter_and_has_no_row() {
    let vs3 = read_vs3(&data("square-obstruction.vs3")).unwrap();
    assert_eq!(vs3.surfaces[2].kind, SurfaceKind::Obstruction);
    let facets = Facets::from_vs3(&vs3);
    assert_eq!((facets.len(), facets.rows(), facets.obstructions), (3, 2, 1));
    let vf = factors(&vs3);
    assert_eq!(vf.names, ["zeq0.0", "zeq1.0"]);
    let want = 0.75 * CUBE_OPPOSITE;
    assert!((vf.f(0, 1) - want).abs() < 1e-5, "F12 = {} (want {want})", vf.f(0, 1));
    assert!((vf.f(1, 0) - want).abs() < 1e-5);
    // without the obstruction: the open plates
    let open = ViewFactorOptions {
        obstruction: false,
        ..Default::default()
    };
    let (vf, _) = open.compute(&facets, Default::default(), &Silent).unwrap();
    assert!((vf.f(0, 1) - CUBE_OPPOSITE).abs() < 1e-5);
}

/// Pinney & Bean's L-shaped room (View3D's example with `emit = 1`): 12 surfaces combined into
/// 8, script-F rows summing to ε = 0.9 in the closed room, and View3D 4.0's own output (built
/// from source, eps = 1e-4) within 1e-4.
#[test]
fn the_l_shaped_room_combines_and_writes_script_f_as_view3d_does() {
    let vs3 = read_vs3(&data("pinney-bean-4.vs3")).unwrap();
    let vf = factors(&vs3);
    assert_eq!(vf.len(), 8);
    assert_eq!(vf.names[6], "srf-7");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pb.txt");
    radiosity::pipeline::write_view3d_output(&out, View3dFormat::View3d, &vf, Some(&vs3), "room").unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "View3D 4.0.0 0 1 1 8          ");
    assert_eq!(lines[1], "9 3 6 6 3 9 5 5");
    assert_eq!(lines[10], "0.900 0.900 0.900 0.900 0.900 0.900 0.900 0.900");
    let view3d_rows = [
        [
            0.030132, 0.099218, 0.314268, 0.032561, 0.030812, 0.159022, 0.116993, 0.116993,
        ],
        [
            0.210588, 0.064792, 0.124846, 0.124846, 0.064792, 0.210588, 0.010932, 0.088616,
        ],
    ];
    for (line, want) in [(lines[2], view3d_rows[0]), (lines[8], view3d_rows[1])] {
        let row: Vec<f64> = line.split(' ').map(|v| v.parse().unwrap()).collect();
        let sum: f64 = row.iter().sum();
        assert!((sum - 0.9).abs() < 1e-5, "a script-F row sums to ε: {sum}");
        for (a, b) in row.iter().zip(want) {
            assert!((a - b).abs() < 1e-4, "{line}");
        }
    }
}

#[test]
fn the_cube_is_written_as_view3d_writes_it_and_as_energyplus_objects() {
    let vs3 = read_vs3(&data("cube.vs3")).unwrap();
    let vf = factors(&vs3);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cube.txt");
    radiosity::pipeline::write_view3d_output(&out, View3dFormat::View3d, &vf, Some(&vs3), "").unwrap();
    // View3D 4.0's own output file for this input, byte for byte
    let view3d = "View3D 4.0.0 0 1 0 6          \n1 1 1 1 1 1\n\
        0.000000 0.200044 0.200044 0.199825 0.200044 0.200044\n\
        0.200044 0.000000 0.200044 0.200044 0.199825 0.200044\n\
        0.200044 0.200044 0.000000 0.200044 0.200044 0.199825\n\
        0.199825 0.200044 0.200044 0.000000 0.200044 0.200044\n\
        0.200044 0.199825 0.200044 0.200044 0.000000 0.200044\n\
        0.200044 0.200044 0.199825 0.200044 0.200044 0.000000\n\
        0.500 0.500 0.500 0.500 0.500 0.500\n";
    assert_eq!(std::fs::read_to_string(&out).unwrap(), view3d);
    let idf = dir.path().join("cube.idf");
    radiosity::pipeline::write_view3d_output(&idf, View3dFormat::EnergyPlus, &vf, Some(&vs3), "Cube Zone").unwrap();
    let text = std::fs::read_to_string(&idf).unwrap();
    let fields: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split("!-").next().unwrap().trim().trim_end_matches([',', ';']))
        .collect();
    assert!(text.starts_with("ZoneProperty:UserViewFactors:BySurfaceName,\n"));
    assert_eq!(fields.len(), 1 + 3 * 36);
    assert_eq!(fields[0], "Cube Zone");
    assert_eq!(&fields[10..13], ["zeq0", "zeq1", "0.199825"]);
    assert!(text.trim_end().lines().last().unwrap().contains("0.000000;"));
    assert_eq!(text.matches(';').count(), 1);
}

#[test]
fn a_vs3_file_written_back_reads_the_same_numbers() {
    for name in ["cube.vs3", "square-obstruction.vs3", "pinney-bean-4.vs3"] {
        let vs3 = read_vs3(&data(name)).unwrap();
        let text = vs3_text(&vs3);
        let again = parse_vs3(&text, name).unwrap();
        assert_eq!(again, vs3, "{name}");
        assert_eq!(vs3_text(&again), text, "{name}");
    }
    // numbers that need every digit, and an obstruction with View3D's ignored fields
    let text = "T t\nC eps=1.5e-5 encl=1 maxU=9\nF 3\nV 1 0.1 0.2 1e-300\nV 2 0.30000000000000004 -0 1\n\
                V 3 1 1 123456789.123\nS 1 1 2 3 0 0 0 0.123456789012345 a\nO 2 3 2 1 0 0 0 0 obs\nE\n";
    let vs3 = parse_vs3(text, "t.vs3").unwrap();
    let again = parse_vs3(&vs3_text(&vs3), "t.vs3").unwrap();
    assert_eq!(again, vs3);
    assert_eq!(again.vertices[1][0].to_bits(), 0.30000000000000004f64.to_bits());
    assert_eq!(again.control.eps, Some(1.5e-5));
    assert_eq!(again.surfaces[1].name, "obs");
}

/// Each bad file: the error names file:line:column and has a hint.
#[test]
fn bad_vs3_files_are_refused_with_the_place_and_a_hint() {
    let head = "T bad\nF 3\nV 1 0 0 0\nV 2 1 0 0\nV 3 1 1 0\n";
    for (body, place, says) in [
        (
            "S 1 1 2 9 0 0 0 0.5 a\n",
            "6:9",
            "names vertex 9, but the file has 3 vertices",
        ),
        ("S 1 1 2 0 0 0 0 0.5 a\n", "6:9", "vertex 3 is 0"),
        ("S 1 1 2 3 0 0 0 0.5\n", "6:20", "has 8 of its fields"),
        ("S 2 1 2 3 0 0 0 0.5 a\n", "6:3", "surface 2 is out of sequence"),
        (
            "S 1 1 2 3 0 0 0 1.5 a\n",
            "6:17",
            "emissivity 1.5 of surface 1 is outside (0, 1]",
        ),
        ("S 1 1 2 3 0 0 0 0 a\n", "6:17", "outside (0, 1]"),
        ("S 1 1 2 x 0 0 0 0.5 a\n", "6:9", "`x` is not a number"),
        ("S 1 1 2 3 0 0 0 0.5 a b\n", "6:23", "unexpected `b`"),
        ("S 1 1 2 3 0 0 1 0.5 a\n", "6:15", "cannot be combined with surface 1"),
        ("S 1 1 2 3 0 1 0 0.5 a\n", "6:13", "subsurface"),
        (
            "O 1 1 2 3 0\nS 2 1 2 3 0 0 0 0.5 a\n",
            "7:1",
            "comes after an obstruction",
        ),
        ("V 5 0 0 0\n", "6:3", "vertex 5 is out of sequence"),
        ("V 4 0 zero 0\n", "6:7", "`zero` is not a finite number"),
        ("V 4 0 nan 0\n", "6:7", "not a finite number"),
        ("Q 1 2\n", "6:1", "unknown record `Q`"),
        ("M 1 1 2 3 0 0 0 0.5 a\n", "6:1", "masking and null surfaces"),
        (
            "C encl=1 bogus=2\nS 1 1 2 3 0 0 0 0.5 a\n",
            "6:10",
            "unknown control `bogus`",
        ),
        (
            "C eps=small\nS 1 1 2 3 0 0 0 0.5 a\n",
            "6:7",
            "control eps `small` is not a finite number",
        ),
        ("C encl\nS 1 1 2 3 0 0 0 0.5 a\n", "6:3", "control `encl` has no value"),
        (
            "C row=4\nS 1 1 2 3 0 0 0 0.5 a\n",
            "6:7",
            "more than the 1 radiating surfaces",
        ),
        ("C col=1\nS 1 1 2 3 0 0 0 0.5 a\n", "6:7", "col is given without row"),
    ] {
        let text = format!("{head}{body}End\n");
        let e = parse_vs3(&text, "bad.vs3").unwrap_err().to_string();
        assert!(e.starts_with(&format!("bad.vs3:{place}: ")), "{body:?}: {e}");
        assert!(e.contains(says), "{body:?}: {e}");
        assert!(e.contains("hint: "), "{body:?}: {e}");
    }
    let e = parse_vs3("T t\nF 3a\n", "a.vs3").unwrap_err().to_string();
    assert!(e.starts_with("a.vs3:2:3: `F 3a`"), "{e}");
    let e = parse_vs3("T nothing\nV 1 0 0 0\n", "n.vs3").unwrap_err().to_string();
    assert!(e.contains("no radiating surface"), "{e}");
    // after the end marker nothing is read
    assert!(parse_vs3(&format!("{head}S 1 1 2 3 0 0 0 0.5 a\nEnd\ngarbage\n"), "e.vs3").is_ok());
}

#[test]
fn a_vs3_thermal_problem_takes_boundaries_by_name() {
    use radiosity::scene::Boundary;
    let vs3 = read_vs3(&data("cube.vs3")).unwrap();
    let opts = ViewFactorOptions::default();
    let mut b: Vec<(String, Boundary)> = ["xeq0", "yeq0", "xeq1", "yeq1"]
        .iter()
        .map(|n| (n.to_string(), Boundary::Adiabatic))
        .collect();
    b.push(("zeq0".into(), Boundary::Temperature(1000.0)));
    b.push(("zeq1".into(), Boundary::Temperature(300.0)));
    let (problem, _) = radiosity::pipeline::thermal_problem_vs3(&vs3, &b, None, &opts, &Silent).unwrap();
    let s = problem.solve().unwrap();
    let rows = s.groups(&problem);
    assert_eq!(rows.len(), 6);
    let q: f64 = rows.iter().map(|r| r.heat).sum();
    assert!(q.abs() < 1e-6 * rows[0].heat.abs(), "energy balance {q}");
    let bad = |b: &[(String, Boundary)], says: &str| {
        let e = radiosity::pipeline::thermal_problem_vs3(&vs3, b, None, &opts, &Silent)
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{e}");
    };
    bad(&b[..5], "zeq1 have no boundary condition");
    let mut twice = b.clone();
    twice.push(("zeq1".into(), Boundary::Adiabatic));
    bad(&twice, "surface `zeq1` has two boundary conditions");
    let mut unknown = b.clone();
    unknown.push(("roof".into(), Boundary::Adiabatic));
    bad(&unknown, "no surface of the file is named `roof`");
    let mut cold = b.clone();
    cold[5].1 = Boundary::Temperature(-3.0);
    bad(&cold, "below absolute zero");
    let adiabatic: Vec<(String, Boundary)> = b.iter().map(|(n, _)| (n.clone(), Boundary::Adiabatic)).collect();
    bad(&adiabatic, "not determined");
}
