//! The modeling kit's object types in scene files: they load, build into surfaces, and bad
//! keys, values and expressions give errors at their line and column (inside the expression's
//! string, for a bad expression) with a hint.

#![allow(clippy::result_large_err)]

use radiosity::modeling::generator::Generator;
use radiosity::scene::{parse_str, Scene, Shape};
use radiosity::SceneError;
use std::path::Path;

/// Lines 1–7: a camera and a material. Anything appended starts on line 8.
const HEAD: &str = r#"[camera]
eye = [0, 1, 5]
look_at = [0, 1, 0]
fov = 45
resolution = [64, 48]
[materials]
white = { reflectance = 0.5 }
"#;

fn examples() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples"))
}

fn parse(body: &str) -> Result<Scene, SceneError> {
    parse_str(&format!("{HEAD}{body}"), "test.toml", Some(examples()))
}

/// The error for `body`, checked to be at the first occurrence of `needle` (line and column)
/// and to mention `message`.
#[track_caller]
fn fails_at(body: &str, needle: &str, message: &str) -> SceneError {
    let text = format!("{HEAD}{body}");
    let e = match parse_str(&text, "test.toml", Some(examples())) {
        Ok(_) => panic!("expected an error for:\n{body}"),
        Err(e) => e,
    };
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"));
    let line = text[..at].matches('\n').count() + 1;
    let column = text[..at].rsplit('\n').next().unwrap().chars().count() + 1;
    assert_eq!((e.line, e.column), (line, column), "wrong place: {e}");
    assert!(
        e.message.contains(message),
        "`{}` should mention `{message}`",
        e.message
    );
    assert!(e.hint.as_deref().is_some_and(|h| !h.is_empty()), "no hint: {e}");
    e
}

#[test]
fn every_generated_type_loads_and_builds() {
    let body = r#"
[meshing]
angle_tolerance = 30
[[objects]]
type = "sphere"
material = "white"
radius = 0.5
[[objects]]
type = "sphere"
material = "white"
radius = 0.5
icosphere = true
[[objects]]
type = "torus"
material = "white"
major_radius = 1
minor_radius = 0.2
[[objects]]
type = "cylinder"
material = "white"
radius = 0.3
height = 1
[[objects]]
type = "cone"
material = "white"
radius = 0.3
top_radius = 0.1
height = 1
[[objects]]
type = "disk"
material = "white"
radius = 0.3
[[objects]]
type = "parametric"
material = "white"
x = "(1 + 0.3*cos(t)) * cos(s)"
y = "(1 + 0.3*cos(t)) * sin(s)"
z = "0.3*sin(t)"
s_range = [0, 6.283185307179586]
t_range = [0, 6.283185307179586]
[[objects]]
type = "heightfield"
material = "white"
z = "0.1*sin(3*x)*cos(3*y)"
x_range = [-1, 1]
y_range = [-1, 1]
[[objects]]
type = "heightfield"
material = "white"
file = "data/terrain.csv"
x_range = [0, 2]
y_range = [0, 1.5]
height = 2
[[objects]]
type = "extrude"
material = "white"
profile = { type = "polyline", points = [[0, 0], [1, 0], [0.5, 0.8]], closed = true }
height = 1
twist = 60
end_scale = 0.5
[[objects]]
type = "revolve"
material = "white"
profile = { type = "fit", file = "data/vase-scan.csv", control_points = 10 }
[[objects]]
type = "sweep"
material = "white"
profile = { type = "circle", radius = 0.1 }
path = { type = "helix", radius = 1, pitch = 0.5, turns = 2 }
[[objects]]
type = "generalized-cone"
material = "white"
profile = { type = "implicit", f = "x^4 + y^4 - 0.1", bounds = [[-1, -1], [1, 1]] }
apex = [0, 0, 1]
[[objects]]
type = "extrude"
material = "white"
profile = { type = "catmull-rom", points = [[0, 0], [1, 0.2], [0.8, 1], [0.1, 0.7]], closed = true }
height = 0.5
[[objects]]
type = "sweep"
material = "white"
profile = { type = "bspline", points = [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]], closed = true, degree = 2 }
path = { type = "parametric", x = "t", y = "t^2", z = "t^3", range = [0, 1] }
[[objects]]
type = "revolve"
material = "white"
degrees = 270
profile = { type = "bezier", points = [[0, 0], [1, 0.2], [0.2, 0.8], [0, 1]] }
[[objects]]
type = "sweep"
material = "white"
profile = { type = "arc", radius = 0.1, start = 0, end = 360 }
path = { type = "explicit", f = "0.2*sin(3*x)", range = [0, 2] }
[[objects]]
type = "extrude"
material = "white"
profile = { type = "segment", from = [0, 0], to = [1, 0] }
height = 0.3
[[objects]]
type = "sweep"
material = "white"
profile = { type = "circle", radius = 0.05 }
path = { type = "twisted-cubic" }
"#;
    let s = parse(body).unwrap();
    assert_eq!(s.objects.len(), 19);
    assert!(matches!(
        &s.objects[0].shape,
        Shape::Generated { generator, .. } if matches!(**generator, Generator::Sphere { .. })
    ));
    let surfaces = radiosity::pipeline::surfaces(&s).unwrap();
    for (k, obj) in s.objects.iter().enumerate() {
        let n = surfaces.surfaces.iter().filter(|f| f.object == k).count();
        assert!(n >= 2, "object {k} ({}) gave {n} surfaces", obj.name);
    }
    // the angle tolerance of [meshing] reaches the objects
    let Shape::Generated { tolerance, .. } = &s.objects[0].shape else {
        unreachable!()
    };
    assert!((tolerance.angle - 30f64.to_radians()).abs() < 1e-12);
}

#[test]
fn bad_expressions_point_at_their_character() {
    let e = fails_at(
        "[[objects]]\ntype = \"parametric\"\nmaterial = \"white\"\nx = \"cos(s)\"\ny = \"sin(s)\"\nz = \"t * sinn(s)\"\ns_range = [0, 1]\nt_range = [0, 1]\n",
        "sinn(s)",
        "unknown name `sinn`",
    );
    assert!(e.hint.unwrap().contains("did you mean `sin`"));
    fails_at(
        "[[objects]]\ntype = \"heightfield\"\nmaterial = \"white\"\nz = \"x * (y + 1\"\nx_range = [0, 1]\ny_range = [0, 1]\n",
        "(y + 1",
        "never closed",
    );
    fails_at(
        "[[objects]]\ntype = \"sweep\"\nmaterial = \"white\"\nprofile = { type = \"circle\", radius = 0.1 }\npath = { type = \"parametric\", x = \"t\", y = \"2t\", range = [0, 1] }\n",
        "t\", range",
        "expected an operator",
    );
}

#[test]
fn bad_keys_and_values_are_located() {
    // a key of another type, with the types that take it
    let e = fails_at(
        "[[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\nradius = 1\nheight = 2\n",
        "height = 2",
        "`height` is not a key of a sphere object",
    );
    assert!(e.hint.unwrap().contains("cylinder"));
    // an unknown key, with a did-you-mean
    let e = fails_at(
        "[[objects]]\ntype = \"torus\"\nmaterial = \"white\"\nmajor_radius = 1\nminor_radus = 0.2\n",
        "minor_radus",
        "unknown key `minor_radus`",
    );
    assert!(e.hint.unwrap().contains("minor_radius"));
    // an unknown curve type
    let e = fails_at(
        "[[objects]]\ntype = \"extrude\"\nmaterial = \"white\"\nheight = 1\nprofile = { type = \"circel\", radius = 1 }\n",
        "\"circel\"",
        "unknown value",
    );
    assert!(e.hint.unwrap().contains("circle"));
    // a curve key that belongs to another curve type
    fails_at(
        "[[objects]]\ntype = \"extrude\"\nmaterial = \"white\"\nheight = 1\nprofile = { type = \"circle\", radius = 1, points = [[0, 0]] }\n",
        "points",
        "`points` is not a key of a circle curve",
    );
    // a missing required key
    fails_at(
        "[[objects]]\ntype = \"cylinder\"\nmaterial = \"white\"\nradius = 1\n",
        "[[objects]]",
        "has no `height`",
    );
    // values out of range
    fails_at(
        "[[objects]]\ntype = \"torus\"\nmaterial = \"white\"\nmajor_radius = 1\nminor_radius = 2\n",
        "2\n",
        "not less than major_radius",
    );
    fails_at(
        "[[objects]]\ntype = \"sphere\"\nmaterial = \"white\"\nradius = 1\nangle_tolerance = 0\n",
        "0\n",
        "outside (0, 180]",
    );
    fails_at(
        "[[objects]]\ntype = \"revolve\"\nmaterial = \"white\"\ndegrees = 400\nprofile = { type = \"circle\", radius = 1 }\n",
        "400",
        "outside (0, 360]",
    );
    fails_at(
        "[[objects]]\ntype = \"heightfield\"\nmaterial = \"white\"\nx_range = [0, 1]\ny_range = [1, 1]\n",
        "[1, 1]",
        "is empty",
    );
    fails_at(
        "[[objects]]\ntype = \"revolve\"\nmaterial = \"white\"\nprofile = { type = \"fit\", file = \"data/nothing.csv\", control_points = 5 }\n",
        "\"data/nothing.csv\"",
        "cannot read",
    );
    fails_at(
        "[[objects]]\ntype = \"extrude\"\nmaterial = \"white\"\nheight = 1\nprofile = { type = \"implicit\", f = \"x^2 + y^2 + 1\", bounds = [[-1, -1], [1, 1]] }\n",
        "\"x^2 + y^2 + 1\"",
        "no solution",
    );
}

#[test]
fn geometry_errors_name_the_object() {
    // a profile leaving the xy plane is found when the shape is built
    let s = parse(
        "[[objects]]\nname = \"bent\"\ntype = \"extrude\"\nmaterial = \"white\"\nheight = 1\nprofile = { type = \"polyline\", points = [[0, 0, 0], [1, 0, 0.5], [0, 1, 0]], closed = true }\n",
    )
    .unwrap();
    let e = radiosity::pipeline::surfaces(&s).unwrap_err().to_string();
    assert!(e.contains("bent") && e.contains("xy plane"), "{e}");
    let s = parse(
        "[[objects]]\nname = \"crossing\"\ntype = \"revolve\"\nmaterial = \"white\"\nprofile = { type = \"segment\", from = [-1, 0], to = [1, 1] }\n",
    )
    .unwrap();
    let e = radiosity::pipeline::surfaces(&s).unwrap_err().to_string();
    assert!(e.contains("crossing") && e.contains("axis"), "{e}");
}

#[test]
fn deep_nesting_is_a_located_error_not_a_crash() {
    // 100,000 nested parentheses in an expression: an error at the parenthesis past the limit
    let n = 100_000;
    let deep = format!("{}x{}", "(".repeat(n), ")".repeat(n));
    let body = format!("[[objects]]\ntype = \"heightfield\"\nmaterial = \"white\"\nz = \"y + {deep}\"\nx_range = [0, 1]\ny_range = [0, 1]\n");
    let e = parse(&body).unwrap_err();
    assert_eq!(e.line, 11, "{e}");
    let limit = radiosity::modeling::expr::MAX_DEPTH;
    // `z = "` is 5 characters, `y + ` 4 more, then the parentheses
    assert_eq!(e.column, 5 + 4 + limit + 1, "{e}");
    assert!(e.message.contains("levels deep"), "{e}");
    // TOML nested 100,000 deep (arrays, inline tables, dotted keys) and csg operands nested
    // 1,000 deep (the innermost has no operand): located errors, not a crash
    let texts = [
        format!("a = {}1{}\n", "[".repeat(n), "]".repeat(n)),
        format!("a = {}1{}\n", "{ b = ".repeat(n), " }".repeat(n)),
        format!("{} = 1\n", vec!["k"; n].join(".")),
        format!(
            "[[objects]]\ntype = \"csg\"\nmaterial = \"white\"\noperation = \"union\"\nobjects = [{}{}]\n",
            "{ type = \"csg\", operation = \"union\", objects = [".repeat(1000),
            "]}".repeat(1000)
        ),
    ];
    for t in texts {
        let e = parse(&t).unwrap_err();
        assert!(e.line > 0, "{e}");
    }
}

#[test]
fn objects_that_give_no_surface_are_named() {
    for (name, body, hint) in [
        (
            "nowhere",
            "type = \"implicit\"\nshape = \"expression\"\nf = \"1 + x*x\"\nbounds = [[-1, -1, -1], [1, 1, 1]]\n",
            "gives no surface",
        ),
        (
            "undefined",
            "type = \"implicit\"\nshape = \"expression\"\nf = \"sqrt(-1 - x*x)\"\nbounds = [[-1, -1, -1], [1, 1, 1]]\n",
            "no zero",
        ),
        (
            "flat",
            "type = \"parametric\"\nx = \"s\"\ny = \"0\"\nz = \"0\"\ns_range = [0, 1]\nt_range = [0, 1]\n",
            "zero area",
        ),
        (
            "nan",
            // found by the tessellation already, at its first point
            "type = \"parametric\"\nx = \"sqrt(-1)\"\ny = \"t\"\nz = \"s\"\ns_range = [0, 1]\nt_range = [0, 1]\n",
            "not finite at s = 0, t = 0",
        ),
    ] {
        let s = parse(&format!("[[objects]]\nname = \"{name}\"\nmaterial = \"white\"\n{body}")).unwrap();
        let e = radiosity::pipeline::surfaces(&s).unwrap_err().to_string();
        assert!(e.contains(&format!("'{name}'")) && e.contains(hint), "{e}");
    }
    let e = radiosity::pipeline::surfaces(&parse("").unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no objects"), "{e}");
}

#[test]
fn a_mesh_part_of_zero_area_triangles_is_skipped_with_a_warning_unless_it_is_all() {
    let d = tempfile::tempdir().unwrap();
    // `lit` is a real triangle; `sliver` has only triangles whose corners are on a line
    let obj = "o lit\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no sliver\nv 0 0 1\nv 1 0 1\nv 2 0 1\nf 4 5 6\nf 6 5 4\n";
    std::fs::write(d.path().join("m.obj"), obj).unwrap();
    let text =
        format!("{HEAD}[[objects]]\nname = \"model\"\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"m.obj\"\n");
    let s = parse_str(&text, "test.toml", Some(d.path())).unwrap();
    let surfaces = radiosity::pipeline::surfaces(&s).unwrap();
    assert_eq!(surfaces.surfaces.len(), 1, "only `lit` gives a surface");
    assert_eq!(surfaces.warnings.len(), 1, "{:?}", surfaces.warnings);
    let w = &surfaces.warnings[0];
    assert!(
        w.contains("`model/sliver`") && w.contains("m.obj") && w.contains("zero area") && w.contains("skipped"),
        "{w}"
    );
    // the facets of view factors carry it too
    let facets = radiosity::viewfactor::Facets::from_surfaces(&surfaces);
    assert!(
        facets.warnings.iter().any(|f| f.contains("`model/sliver`")),
        "{:?}",
        facets.warnings
    );
    // without the sliver part: no warning
    std::fs::write(d.path().join("m.obj"), &obj[..obj.find("o sliver").unwrap()]).unwrap();
    let s = parse_str(&text, "test.toml", Some(d.path())).unwrap();
    assert!(radiosity::pipeline::surfaces(&s).unwrap().warnings.is_empty());
    // only the sliver: nothing to solve, an error naming the object, the file and the fix
    std::fs::write(
        d.path().join("m.obj"),
        obj[obj.find("o sliver").unwrap()..].replace("f 4 5 6\nf 6 5 4", "f 1 2 3\nf 3 2 1"),
    )
    .unwrap();
    let s = parse_str(&text, "test.toml", Some(d.path())).unwrap();
    let e = radiosity::pipeline::surfaces(&s).unwrap_err().to_string();
    assert!(
        e.contains("'model'") && e.contains("gives no surface") && e.contains("zero area"),
        "{e}"
    );
    assert!(e.contains("m.obj") && e.contains("remove the part"), "{e}");
}

#[test]
fn a_name_used_twice_is_an_error_naming_both_lines() {
    let box_at = |name: &str| {
        format!(
            "[[objects]]\nname = \"{name}\"\ntype = \"box\"\nmaterial = \"white\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n"
        )
    };
    let body = format!("{}{}{}", box_at("crate"), box_at("shelf"), box_at("crate"));
    // the first `crate` is on line 9, the second on line 21
    let e = parse(&body).unwrap_err();
    assert_eq!(e.line, 21, "{e}");
    assert!(
        e.message.contains("objects[2]") && e.message.contains("objects[0] on line 9"),
        "{e}"
    );
    // a default name counts too
    let body = format!(
        "{}[[objects]]\ntype = \"box\"\nmaterial = \"white\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n",
        box_at("box1")
    );
    let e = parse(&body).unwrap_err();
    assert!(e.message.contains("default name"), "{e}");
}
