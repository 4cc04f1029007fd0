//! Implicit surfaces by marching cubes: closed, outward, measured against closed forms.

#![allow(clippy::result_large_err)] // SceneError carries the source text by design

use glam::DVec3;
use radiosity::modeling::implicit::{mesh_function, mesh_samples, Field, Grid, Primitive};
use std::f64::consts::PI;

fn sphere(r: f64) -> Field {
    Field::Primitive(Primitive::Sphere {
        center: DVec3::new(0.013, -0.021, 0.007),
        radius: r,
    })
}

/// A tiny deterministic generator (SplitMix64), so the random fields need no dependency.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn random_fields_give_closed_meshes() {
    // every case and every pair of neighbouring cases occurs: the table is crack-free
    for seed in 0..20u64 {
        let mut s = seed;
        let grid = Grid {
            origin: DVec3::ZERO,
            spacing: DVec3::ONE,
            cells: [9, 8, 37],
        };
        let [nx, ny, nz] = grid.cells;
        let mut values = Vec::new();
        for k in 0..=nz {
            for j in 0..=ny {
                for i in 0..=nx {
                    let face = i == 0 || j == 0 || k == 0 || i == nx || j == ny || k == nz;
                    let v = splitmix(&mut s) - 0.5;
                    values.push(if face { v.abs() + 0.01 } else { v });
                }
            }
        }
        let m = mesh_samples(&grid, &values);
        assert!(!m.triangles.is_empty());
        assert_eq!(m.check_closed(), Ok(()), "seed {seed}");
        assert!(m.volume() > 0.0, "seed {seed}");
        assert_eq!(m.degenerate_count(1e-12), 0, "seed {seed}");
    }
}

#[test]
fn sphere_area_and_volume_converge() {
    let r = 1.0;
    let f = sphere(r);
    let (lo, hi) = (DVec3::splat(-1.25), DVec3::splat(1.25));
    let mut last = (f64::INFINITY, f64::INFINITY);
    for n in [16, 32, 64, 128] {
        let m = mesh_function(&|p| f.value(p), lo, hi, n);
        let ea = (m.area() / (4.0 * PI * r * r) - 1.0).abs();
        let ev = (m.volume() / (4.0 / 3.0 * PI * r.powi(3)) - 1.0).abs();
        eprintln!(
            "n {n}: {} triangles, area error {ea:.2e}, volume error {ev:.2e}",
            m.triangles.len()
        );
        assert_eq!(m.check_closed(), Ok(()));
        assert_eq!(m.euler_characteristic(), 2);
        let h = 2.5 / n as f64;
        // the end gap keeps every triangle above about 0.87e-6 h² (corner slivers)
        assert_eq!(m.degenerate_count(1e-7 * h * h), 0);
        assert!(ea < last.0 && ev < last.1, "errors shrink with the cell size");
        last = (ea, ev);
    }
    assert!(last.0 < 2e-3 && last.1 < 1e-3, "{last:?}");
}

fn torus(major: f64, minor: f64, axis: DVec3) -> Field {
    Field::Primitive(Primitive::Torus {
        center: DVec3::new(0.01, 0.02, -0.015),
        axis: axis.normalize(),
        major,
        minor,
    })
}

fn mesh_field(f: &Field, n: u32) -> radiosity::modeling::trimesh::TriMesh {
    let (lo, hi) = f.bounds();
    let margin = (hi - lo) * 0.05;
    mesh_function(&|p| f.value(p), lo - margin, hi + margin, n)
}

#[test]
fn torus_area_and_volume_converge() {
    let (big, small) = (1.0, 0.3);
    let f = torus(big, small, DVec3::new(0.3, 1.0, 0.2));
    let area = 4.0 * PI * PI * big * small;
    let volume = 2.0 * PI * PI * big * small * small;
    let mut last = (f64::INFINITY, f64::INFINITY);
    for n in [32, 64, 128] {
        let m = mesh_field(&f, n);
        let ea = (m.area() / area - 1.0).abs();
        let ev = (m.volume() / volume - 1.0).abs();
        eprintln!(
            "torus n {n}: {} triangles, area error {ea:.2e}, volume error {ev:.2e}",
            m.triangles.len()
        );
        assert_eq!(m.check_closed(), Ok(()));
        assert_eq!(m.euler_characteristic(), 0);
        assert!(ea < last.0 && ev < last.1, "errors shrink with the cell size");
        last = (ea, ev);
    }
    assert!(last.0 < 5e-3 && last.1 < 5e-3, "{last:?}");
}

#[test]
fn blends_and_metaballs_are_closed() {
    let ball = |x: f64, r: f64| Primitive::Sphere {
        center: DVec3::new(x, 0.0, 0.0),
        radius: r,
    };
    let ring = Primitive::Torus {
        center: DVec3::new(1.1, 0.0, 0.0),
        axis: DVec3::Y,
        major: 0.6,
        minor: 0.15,
    };
    // two spheres 0.1 apart merge through the blend into one body
    let blend = Field::Blend {
        parts: vec![ball(-0.55, 0.5), ball(0.55, 0.5)],
        radius: 0.3,
    };
    let m = mesh_field(&blend, 96);
    assert_eq!(m.check_closed(), Ok(()));
    assert_eq!(m.euler_characteristic(), 2, "one body: the blend bridges the gap");
    let parts = 2.0 * 4.0 / 3.0 * PI * 0.125;
    assert!(m.volume() > parts, "the blend adds a neck: {} vs {parts}", m.volume());

    // a sphere that overlaps a torus's ring, blended: one body with the torus's hole, genus 1
    let blend = Field::Blend {
        parts: vec![ball(0.0, 0.5), ring.clone()],
        radius: 0.25,
    };
    let m = mesh_field(&blend, 96);
    assert_eq!(m.check_closed(), Ok(()));
    assert_eq!(m.euler_characteristic(), 0);

    // metaballs: far apart they are the spheres they stand for; close, they merge
    let far = Field::Metaballs {
        parts: vec![ball(-2.0, 0.5), ball(2.0, 0.5)],
    };
    let m = mesh_field(&far, 160);
    assert_eq!(m.check_closed(), Ok(()));
    assert_eq!(m.euler_characteristic(), 4, "two separate spheres");
    let v = 2.0 * 4.0 / 3.0 * PI * 0.125;
    assert!((m.volume() / v - 1.0).abs() < 5e-3, "{} vs {v}", m.volume());
    let near = Field::Metaballs {
        parts: vec![ball(-0.45, 0.5), ball(0.45, 0.5), ring],
    };
    let m = mesh_field(&near, 96);
    assert_eq!(m.check_closed(), Ok(()));
    assert!(m.volume() > 0.0);
    assert_eq!(m.degenerate_count(1e-7 * (3.0f64 / 96.0).powi(2)), 0);
}

#[test]
fn a_surface_cut_by_its_box_is_capped() {
    let f = sphere(1.0);
    // the box cuts the sphere at x = 0.5: a capped cap of a sphere remains
    let m = mesh_function(
        &|p| f.value(p),
        DVec3::new(-1.2, -1.2, -1.2),
        DVec3::new(0.5, 1.2, 1.2),
        80,
    );
    assert_eq!(m.check_closed(), Ok(()));
    assert_eq!(m.euler_characteristic(), 2);
    let (_, hi) = m.bounds().unwrap();
    assert!(
        hi.x < 0.5 && hi.x > 0.45,
        "the cap lies within a cell of the box: {}",
        hi.x
    );
}

#[test]
fn a_tolerance_is_reached_and_measured() {
    use radiosity::modeling::implicit::{mesh_to_detail, Detail};
    let f = sphere(1.0);
    let (lo, hi) = (DVec3::splat(-1.1), DVec3::splat(1.1));
    for tol in [1e-2, 1e-3, 2e-4] {
        let (m, n) = mesh_to_detail(&|p| f.value(p), lo, hi, Detail::Tolerance(tol), 512).unwrap();
        // the true distance of vertices and centroids from the sphere
        let worst = (0..m.triangles.len())
            .map(|t| {
                let c = m.corners(t);
                let centroid = (c[0] + c[1] + c[2]) / 3.0;
                c.iter()
                    .chain([&centroid])
                    .map(|p| f.value(*p).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        eprintln!(
            "tolerance {tol}: resolution {n}, {} triangles, worst distance {worst:.2e}",
            m.triangles.len()
        );
        assert!(worst <= tol, "{worst} > {tol}");
        assert_eq!(m.check_closed(), Ok(()));
    }
    // an impossible tolerance is refused with the distance reached
    let err = mesh_to_detail(&|p| f.value(p), lo, hi, Detail::Tolerance(1e-12), 64).unwrap_err();
    assert!(err.0 > 1e-12 && err.1 == 64, "{err:?}");
}

#[test]
fn meshes_do_not_depend_on_the_thread_count() {
    let f = Field::Blend {
        parts: vec![
            Primitive::Sphere {
                center: DVec3::ZERO,
                radius: 0.7,
            },
            Primitive::Torus {
                center: DVec3::new(0.0, 0.5, 0.0),
                axis: DVec3::new(1.0, 1.0, 0.0).normalize(),
                major: 0.8,
                minor: 0.2,
            },
        ],
        radius: 0.2,
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| mesh_field(&f, 120))
    };
    let one = run(1);
    assert!(one.triangles.len() > 10_000, "several slabs: {}", one.triangles.len());
    assert_eq!(one, run(2));
    assert_eq!(one, run(5));
}

#[test]
fn every_vertex_is_used_and_lies_on_its_edge() {
    let f = torus(1.0, 0.4, DVec3::Z);
    let m = mesh_field(&f, 40);
    let mut used = vec![false; m.positions.len()];
    for t in &m.triangles {
        for &k in t {
            used[k as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u), "no unused vertices");
    // linear interpolation puts vertices within O(h²) of the surface
    let h = 2.8 * 1.1 / 40.0;
    let worst = m.positions.iter().map(|p| f.value(*p).abs()).fold(0.0, f64::max);
    assert!(worst < 0.5 * h * h / 0.4, "{worst}");
}

const HEAD: &str = r#"[camera]
eye = [0, 1, 5]
look_at = [0, 1, 0]
fov = 45
resolution = [64, 48]
[materials]
white = { reflectance = [0.5, 0.5, 0.5] }
"#;

/// 1-based line and column of the first `needle` in `text`.
fn pos(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("needle in text");
    let before = &text[..at];
    (
        before.matches('\n').count() + 1,
        before.rsplit('\n').next().unwrap().chars().count() + 1,
    )
}

fn scene(objects: &str) -> Result<radiosity::scene::Scene, radiosity::SceneError> {
    radiosity::scene::parse_str(&format!("{HEAD}{objects}"), "test.toml", None)
}

#[test]
fn scene_implicit_objects() {
    use radiosity::modeling::object_trimesh;
    let s = scene(
        r#"
[[objects]]
type = "implicit"
material = "white"
shape = "sphere"
radius = 0.5
center = [0, 1, 0]
tolerance = 1e-3
transform = { scale = 2 }

[[objects]]
type = "implicit"
material = "white"
shape = "torus"
radius = 1
minor_radius = 0.25
axis = [0, 0, 1]
resolution = 80

[[objects]]
type = "implicit"
material = "white"
shape = "blend"
blend_radius = 0.3
parts = [
  { shape = "sphere", center = [-0.5, 0, 0], radius = 0.4 },
  { shape = "torus", center = [0.5, 0, 0], radius = 0.4, minor_radius = 0.1 },
]

[[objects]]
type = "implicit"
material = "white"
shape = "metaballs"
parts = [{ shape = "sphere", radius = 0.3 }, { shape = "sphere", center = [0.4, 0, 0], radius = 0.3 }]
bounds = [[-1, -1, -1], [1.5, 1, 1]]
"#,
    )
    .unwrap();
    // the sphere, scaled by 2: radius 1 about (0, 2, 0), within 2·1e-3 of the surface
    let m = object_trimesh(&s.objects, 0).unwrap();
    assert_eq!(m.check_closed(), Ok(()));
    let worst = m
        .positions
        .iter()
        .map(|p| ((*p - DVec3::new(0.0, 2.0, 0.0)).length() - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2e-3, "{worst}");
    let t = object_trimesh(&s.objects, 1).unwrap();
    assert_eq!(t.euler_characteristic(), 0);
    let (lo, hi) = t.bounds().unwrap();
    assert!(
        (hi.z - 0.25).abs() < 0.01 && (lo.z + 0.25).abs() < 0.01,
        "axis z: {lo} {hi}"
    );
    assert!((t.volume() / (2.0 * PI * PI * 0.0625) - 1.0).abs() < 0.01);
    let b = object_trimesh(&s.objects, 2).unwrap();
    assert_eq!(b.check_closed(), Ok(()));
    assert_eq!(b.euler_characteristic(), 0, "a sphere blended into a torus: genus 1");
    let mb = object_trimesh(&s.objects, 3).unwrap();
    assert_eq!((mb.check_closed(), mb.euler_characteristic()), (Ok(()), 2));
    // the whole scene builds into one surface per triangle
    let built = radiosity::pipeline::surfaces(&s).unwrap();
    let total = m.triangles.len() + t.triangles.len() + b.triangles.len() + mb.triangles.len();
    assert!(built.surfaces.len() <= total && built.surfaces.len() * 100 > total * 99);
}

#[test]
fn scene_implicit_errors_point_at_the_value() {
    let cases: [(&str, &str, &str); 6] = [
        (
            "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"sphere\"\n",
            "[[objects]]",
            "has no `radius`",
        ),
        (
            "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"sphere\"\nradius = -1\n",
            "-1",
            "must be positive",
        ),
        (
            "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"torus\"\nradius = 1\nminor_radius = 2\n",
            "2\n",
            "is not less than `radius`",
        ),
        (
            "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"sphere\"\nradius = 1\nresolution = 8\ntolerance = 0.1\n",
            "tolerance",
            "both `resolution` and `tolerance`",
        ),
        (
            "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"sphere\"\nradius = 1\nbounds = [[0, 0, 0], [1, -1, 1]]\n",
            "-1, 1]]",
            "bounds y from 0 to -1 is empty",
        ),
        (
            "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"blend\"\nblend_radius = 0.1\nparts = [{ shape = \"torus\", radius = 1 }]\n",
            "{ shape",
            "has no `minor_radius`",
        ),
    ];
    for (objects, needle, message) in cases {
        let e = scene(objects).unwrap_err();
        let text = format!("{HEAD}{objects}");
        assert_eq!((e.line, e.column), pos(&text, needle), "{e}");
        assert!(e.message.contains(message), "{e}");
        assert!(e.hint.is_some());
    }
    // keys of another shape or type
    let e = scene(
        "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"sphere\"\nradius = 1\naxis = [0, 0, 1]\n",
    )
    .unwrap_err();
    assert!(e.message.contains("`axis` is not used by a sphere"), "{e}");
    let e = scene("[[objects]]\ntype = \"box\"\nmaterial = \"white\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\nradius = 1\n")
        .unwrap_err();
    assert!(e.message.contains("`radius` is not a key of a box object"), "{e}");
    let hint = e.hint.as_deref().unwrap();
    assert!(
        hint.contains("`radius` belongs to type = ") && hint.contains("\"implicit\""),
        "{e}"
    );
    let e =
        scene("[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"sphear\"\nradius = 1\n").unwrap_err();
    assert!(e.hint.as_deref().unwrap().contains("did you mean `sphere`"), "{e}");
}

/// A user expression meshes like the built-in shape it describes, and its errors point into the
/// expression.
#[test]
fn scene_expression_implicit_matches_the_closed_form() {
    use radiosity::modeling::object_trimesh;
    let s = scene(
        r#"
[[objects]]
type = "implicit"
material = "white"
shape = "expression"
f = "x^2 + y^2 + z^2 - 0.81"
bounds = [[-1, -1, -1], [1, 1, 1]]
resolution = 96

[[objects]]
type = "implicit"
material = "white"
shape = "expression"
f = "(sqrt(x^2 + y^2) - 1)^2 + z^2 - 0.0625"
bounds = [[-1.5, -1.5, -0.5], [1.5, 1.5, 0.5]]
resolution = 120
"#,
    )
    .unwrap();
    let ball = object_trimesh(&s.objects, 0).unwrap();
    assert_eq!(ball.check_closed(), Ok(()));
    assert_eq!(ball.euler_characteristic(), 2);
    let r: f64 = 0.9;
    assert!(
        (ball.volume() / (4.0 / 3.0 * PI * r.powi(3)) - 1.0).abs() < 3e-3,
        "{}",
        ball.volume()
    );
    assert!((ball.area() / (4.0 * PI * r * r) - 1.0).abs() < 3e-3, "{}", ball.area());
    let ring = object_trimesh(&s.objects, 1).unwrap();
    assert_eq!(ring.check_closed(), Ok(()));
    assert_eq!(ring.euler_characteristic(), 0);
    let (big, small) = (1.0, 0.25);
    assert!(
        (ring.volume() / (2.0 * PI * PI * big * small * small) - 1.0).abs() < 1e-2,
        "{}",
        ring.volume()
    );

    // a bad expression is reported at its character; a missing `f` or `bounds` by name
    let objects = "[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"expression\"\nf = \"x^2 + q\"\nbounds = [[-1, -1, -1], [1, 1, 1]]\n";
    let e = scene(objects).unwrap_err();
    assert_eq!((e.line, e.column), pos(&format!("{HEAD}{objects}"), "q\""), "{e}");
    let e = scene("[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"expression\"\nbounds = [[-1, -1, -1], [1, 1, 1]]\n").unwrap_err();
    assert!(e.message.contains("has no `f`"), "{e}");
    let e = scene("[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"expression\"\nf = \"x\"\n")
        .unwrap_err();
    assert!(e.message.contains("has no `bounds`"), "{e}");
    let e =
        scene("[[objects]]\ntype = \"implicit\"\nmaterial = \"white\"\nshape = \"sphere\"\nradius = 1\nf = \"x\"\n")
            .unwrap_err();
    assert!(e.message.contains("`f` is not used by a sphere"), "{e}");
}
