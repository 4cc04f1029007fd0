//! CSG (union, difference, intersection through manifold-rust): volumes against closed forms,
//! closed results, clear errors for open operands, and determinism.

use glam::{DAffine3, DVec3};
use radiosity::modeling::csg::{boolean, Operation};
use radiosity::modeling::primitives::icosphere;
use radiosity::modeling::trimesh::TriMesh;
use radiosity::modeling::{box_faces, object_trimesh};
use radiosity::scene::parse_str;
use radiosity::Error;
use std::f64::consts::PI;

fn ball(center: DVec3, r: f64, levels: u32) -> TriMesh {
    let (v, t) = icosphere(levels);
    TriMesh::new(v.into_iter().map(|p| center + p * r).collect(), t)
}

fn cube(lo: DVec3, a: f64) -> TriMesh {
    let mut m = TriMesh::default();
    for f in box_faces(lo, lo + DVec3::splat(a), false) {
        let base = m.positions.len() as u32;
        m.positions.extend(f);
        m.triangles
            .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    }
    m.weld(1e-12);
    m
}

/// Volume of the lens where two balls of radius r, d apart, overlap.
fn lens(r: f64, d: f64) -> f64 {
    PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0
}

#[track_caller]
fn assert_solid(m: &TriMesh, euler: i64) {
    assert_eq!(m.check_closed(), Ok(()));
    assert_eq!(m.euler_characteristic(), euler);
    assert!(m.volume() > 0.0);
}

#[test]
fn cube_minus_an_inner_sphere() {
    let (a, r) = (2.0, 0.7);
    let c = cube(DVec3::ZERO, a);
    let s = ball(DVec3::splat(1.0), r, 5);
    let sphere_error = (s.volume() / (4.0 / 3.0 * PI * r.powi(3)) - 1.0).abs();
    assert!(sphere_error < 2e-3, "{sphere_error}");
    let d = boolean(Operation::Difference, &[("cube", c.clone()), ("sphere", s.clone())]).unwrap();
    // a cube with a hollow: two shells, Euler characteristic 2 + 2
    assert_eq!(d.check_closed(), Ok(()));
    assert_eq!(d.euler_characteristic(), 4);
    // exactly the cube less the sphere mesh, and the closed form to the sphere mesh's accuracy
    assert!((d.volume() - (a.powi(3) - s.volume())).abs() < 1e-9, "{}", d.volume());
    let exact = a.powi(3) - 4.0 / 3.0 * PI * r.powi(3);
    assert!(
        (d.volume() / exact - 1.0).abs() < 2.0 * sphere_error * 1.44 / exact,
        "{} vs {exact}",
        d.volume()
    );
    assert!((d.area() - (c.area() + s.area())).abs() < 1e-9);
}

#[test]
fn a_sphere_cut_out_of_a_cube_corner() {
    // a sphere centred on a cube corner: an eighth of it is inside the cube
    let (a, r) = (1.0, 0.5);
    let c = cube(DVec3::ZERO, a);
    let s = ball(DVec3::ZERO, r, 5);
    let d = boolean(Operation::Difference, &[("cube", c), ("sphere", s.clone())]).unwrap();
    assert_solid(&d, 2);
    let exact = a.powi(3) - 4.0 / 3.0 * PI * r.powi(3) / 8.0;
    assert!((d.volume() / exact - 1.0).abs() < 1e-3, "{} vs {exact}", d.volume());
}

#[test]
fn union_and_intersection_of_overlapping_spheres() {
    let (r, dist) = (1.0, 1.2);
    let a = ball(DVec3::ZERO, r, 5);
    let b = ball(DVec3::new(dist, 0.0, 0.0), r, 5);
    let u = boolean(Operation::Union, &[("a", a.clone()), ("b", b.clone())]).unwrap();
    let i = boolean(Operation::Intersection, &[("a", a.clone()), ("b", b.clone())]).unwrap();
    assert_solid(&u, 2);
    assert_solid(&i, 2);
    // inclusion–exclusion holds exactly on the meshes
    assert!((u.volume() + i.volume() - a.volume() - b.volume()).abs() < 1e-9);
    // and the closed forms hold to the icosphere's accuracy
    let ball_v = 4.0 / 3.0 * PI;
    let tol = 2.0 * (1.0 - a.volume() / ball_v);
    let (lens_v, union_v) = (lens(r, dist), 2.0 * ball_v - lens(r, dist));
    assert!(
        (i.volume() / lens_v - 1.0).abs() < tol,
        "lens {} vs {lens_v}",
        i.volume()
    );
    assert!(
        (u.volume() / union_v - 1.0).abs() < tol,
        "union {} vs {union_v}",
        u.volume()
    );
    // a − b and b − a are the union less the other
    let ab = boolean(Operation::Difference, &[("a", a.clone()), ("b", b.clone())]).unwrap();
    assert!((ab.volume() - (u.volume() - b.volume())).abs() < 1e-9);
}

#[test]
fn n_ary_operations_follow_openscad() {
    let c = cube(DVec3::splat(-1.0), 2.0);
    let holes: Vec<TriMesh> = [DVec3::X, DVec3::NEG_X, DVec3::Y]
        .iter()
        .map(|&d| ball(d * 1.0, 0.4, 4))
        .collect();
    let mut ops = vec![("cube", c.clone())];
    ops.extend(holes.iter().map(|h| ("hole", h.clone())));
    let d = boolean(Operation::Difference, &ops).unwrap();
    assert_solid(&d, 2);
    // each ball is centred on a face: half of it is cut away
    let cut: f64 = holes.iter().map(|h| h.volume() / 2.0).sum();
    assert!((d.volume() - (8.0 - cut)).abs() < 2e-3, "{}", d.volume());
    // disjoint solids: an empty intersection, a union of two shells
    let far = ball(DVec3::splat(5.0), 0.5, 3);
    let e = boolean(Operation::Intersection, &[("cube", c.clone()), ("far", far.clone())]).unwrap();
    assert!(e.triangles.is_empty());
    let u = boolean(Operation::Union, &[("cube", c.clone()), ("far", far.clone())]).unwrap();
    assert_eq!(u.euler_characteristic(), 4);
    assert!((u.volume() - (8.0 + far.volume())).abs() < 1e-9);
}

#[test]
fn an_open_operand_is_named_in_the_error() {
    let c = cube(DVec3::ZERO, 1.0);
    let mut open = ball(DVec3::splat(0.5), 0.4, 3);
    open.triangles.pop();
    let err = boolean(Operation::Union, &[("cube", c.clone()), ("cup", open)]).unwrap_err();
    match &err {
        Error::Object { object, message, .. } => {
            assert_eq!(object, "cup");
            assert!(message.contains("needs closed meshes"), "{message}");
            assert!(message.contains("hole"), "{message}");
        }
        e => panic!("{e}"),
    }
    let mut inside_out = ball(DVec3::splat(0.5), 0.4, 3);
    inside_out.flip();
    let err = boolean(Operation::Union, &[("cube", c), ("glove", inside_out)]).unwrap_err();
    assert!(
        matches!(&err, Error::Object { object, message, .. } if object == "glove" && message.contains("inside out")),
        "{err}"
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let a = ball(DVec3::ZERO, 1.0, 5);
    let mut b = ball(DVec3::ZERO, 1.0, 5);
    b.transform(&DAffine3::from_translation(DVec3::new(0.5, 0.3, 0.2)));
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| boolean(Operation::Difference, &[("a", a.clone()), ("b", b.clone())]).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// 1-based line and column of the first `needle` in `text`.
fn pos(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("needle in text");
    let before = &text[..at];
    (
        before.matches('\n').count() + 1,
        before.rsplit('\n').next().unwrap().chars().count() + 1,
    )
}

const HEAD: &str = r#"[camera]
eye = [0, 1, 5]
look_at = [0, 1, 0]
fov = 45
resolution = [64, 48]
[materials]
white = { reflectance = [0.5, 0.5, 0.5] }
"#;

#[test]
fn scene_csg_nests_and_renders_as_surfaces() {
    let text = format!(
        r#"{HEAD}
[[objects]]
name = "part"
type = "csg"
material = "white"
operation = "difference"
transform = {{ translate = [0, 1, 0] }}
objects = [
  {{ type = "box", min = [-1, -1, -1], max = [1, 1, 1] }},
  {{ type = "csg", operation = "union", objects = [
      {{ type = "implicit", shape = "sphere", radius = 0.5, resolution = 40, transform = {{ translate = [1, 0, 0] }} }},
      {{ type = "implicit", shape = "sphere", radius = 0.5, resolution = 40, transform = {{ translate = [-1, 0, 0] }} }},
  ] }},
]
"#
    );
    let scene = parse_str(&text, "test.toml", None).unwrap();
    let m = object_trimesh(&scene.objects, 0).unwrap();
    assert_solid(&m, 2);
    let half_balls = 4.0 / 3.0 * PI * 0.125;
    assert!((m.volume() / (8.0 - half_balls) - 1.0).abs() < 2e-3, "{}", m.volume());
    let (lo, hi) = m.bounds().unwrap();
    assert!((lo - DVec3::new(-1.0, 0.0, -1.0)).length() < 1e-12 && (hi - DVec3::new(1.0, 2.0, 1.0)).length() < 1e-12);
    // the pipeline sees one surface per triangle (zero-area ones dropped)
    let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
    assert!(surfaces.surfaces.len() <= m.triangles.len() && surfaces.surfaces.len() > m.triangles.len() * 99 / 100);
    let area: f64 = surfaces
        .surfaces
        .iter()
        .map(|s| radiosity::geometry::polygon::polygon_area(&s.polygon))
        .sum();
    assert!((area - m.area()).abs() < 1e-9 * area);
}

#[test]
fn scene_csg_errors_name_the_operand_and_its_place() {
    // a polygon operand
    let text = format!(
        r#"{HEAD}
[[objects]]
name = "bad"
type = "csg"
material = "white"
operation = "union"
objects = [
  {{ type = "box", min = [0, 0, 0], max = [1, 1, 1] }},
  {{ type = "polygon", vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]] }},
]
"#
    );
    let e = parse_str(&text, "test.toml", None).unwrap_err();
    assert!(
        e.message.contains("operand `bad.polygon1` of csg `bad` is a polygon"),
        "{e}"
    );
    assert_eq!((e.line, e.column), pos(&text, "\"polygon\""), "{e}");

    // an open OBJ mesh operand: the error points at its `file`
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("cup.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\n",
    )
    .unwrap();
    let text = format!(
        r#"{HEAD}
[[objects]]
name = "bad"
type = "csg"
material = "white"
operation = "difference"
objects = [
  {{ type = "box", min = [0, 0, 0], max = [1, 1, 1] }},
  {{ name = "cup", type = "mesh", file = "cup.obj" }},
]
"#
    );
    let e = parse_str(&text, "test.toml", Some(dir.path())).unwrap_err();
    assert!(e.message.contains("operand `cup` of csg `bad`"), "{e}");
    assert!(
        e.message.contains("needs closed meshes") && e.message.contains("hole"),
        "{e}"
    );
    assert_eq!((e.line, e.column), pos(&text, "\"cup.obj\""), "{e}");
    // closed, the same tetrahedron is fine
    std::fs::write(
        dir.path().join("cup.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    )
    .unwrap();
    let scene = parse_str(&text, "test.toml", Some(dir.path())).unwrap();
    let m = object_trimesh(&scene.objects, 0).unwrap();
    assert!((m.volume() - (1.0 - 1.0 / 6.0)).abs() < 1e-12);

    // operands take the csg's material
    let text = format!(
        r#"{HEAD}
[[objects]]
type = "csg"
material = "white"
operation = "union"
objects = [ {{ type = "box", material = "white", min = [0, 0, 0], max = [1, 1, 1] }} ]
"#
    );
    let e = parse_str(&text, "test.toml", None).unwrap_err();
    assert!(e.message.contains("names a material"), "{e}");
    assert_eq!((e.line, e.column), pos(&text, "material = \"white\", min"), "{e}");
}

#[test]
fn the_example_scene_models_closed_solids() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/implicit-csg.toml");
    let scene = radiosity::scene::load(&path).unwrap();
    for (i, obj) in scene.objects.iter().enumerate() {
        if matches!(
            obj.shape,
            radiosity::scene::Shape::Implicit { .. } | radiosity::scene::Shape::Csg { .. }
        ) {
            let m = object_trimesh(&scene.objects, i).unwrap();
            assert_eq!(m.check_closed(), Ok(()), "{}", obj.name);
            assert!(m.volume() > 0.0, "{}", obj.name);
        }
    }
    let drilled = object_trimesh(&scene.objects, 2).unwrap();
    // the block (0.512 m³) less a bite and a tunnel
    assert!(
        drilled.volume() < 0.512 && drilled.volume() > 0.3,
        "{}",
        drilled.volume()
    );
    assert_eq!(
        drilled.euler_characteristic(),
        0,
        "the tunnel makes the block a genus-1 solid"
    );
}

/// The largest implicit resolution in a shape (recursively through csg operands).
fn max_resolution(shape: &radiosity::scene::Shape) -> u32 {
    use radiosity::modeling::implicit::Detail;
    use radiosity::scene::Shape;
    match shape {
        Shape::Implicit { detail, .. } => match detail {
            Detail::Resolution(n) => *n,
            Detail::Tolerance(_) => u32::MAX,
        },
        Shape::Csg { operands, .. } => operands.iter().map(|o| max_resolution(&o.shape)).max().unwrap_or(0),
        _ => 0,
    }
}

#[test]
fn corrupted_modeling_scenes_never_panic() {
    use radiosity::geometry::sampling::Rng;
    use std::panic::{catch_unwind, AssertUnwindSafe};
    let text = include_str!("../../../../examples/implicit-csg.toml");
    let mut rng = Rng::keyed(&[2026, 5]);
    let (mut errors, mut built) = (0, 0);
    for _ in 0..1000 {
        // one to three byte edits: replaced, deleted or duplicated
        let mut t = text.as_bytes().to_vec();
        let alphabet = b"[]{}=,.\"#\n 0123456789-+e_";
        for _ in 0..1 + rng.below(3) {
            let at = rng.below(t.len());
            match rng.below(3) {
                0 => t[at] = alphabet[rng.below(alphabet.len())],
                1 => {
                    t.remove(at);
                }
                _ => {
                    let end = (at + 1 + rng.below(12)).min(t.len());
                    let piece = t[at..end].to_vec();
                    t.splice(at..at, piece);
                }
            }
        }
        let mutated = String::from_utf8_lossy(&t).to_string();
        let r = catch_unwind(AssertUnwindSafe(|| {
            let scene = parse_str(&mutated, "fuzz.toml", None).map_err(Box::new)?;
            // build the cheap ones: meshing and CSG must give a mesh or an error, never a panic
            if scene.objects.iter().all(|o| max_resolution(&o.shape) <= 24) {
                for i in 0..scene.objects.len() {
                    if let Ok(m) = object_trimesh(&scene.objects, i) {
                        if matches!(scene.objects[i].shape, radiosity::scene::Shape::Csg { .. }) {
                            assert_eq!(m.check_closed(), Ok(()), "object {i}");
                        }
                    }
                }
                return Ok(true);
            }
            Ok::<_, Box<radiosity::SceneError>>(false)
        }));
        match r {
            Err(_) => panic!("panicked on:\n{mutated}"),
            Ok(Err(_)) => errors += 1,
            Ok(Ok(b)) => built += usize::from(b),
        }
    }
    assert!(errors > 300 && built > 60, "errors {errors}, built {built}");
}
