//! The direct light of emitters made of many polygons (render::direct's emitter tree), against
//! known answers: a tessellated square against the one square, a tessellated sphere lamp
//! against a point source far away and against the exhaustive sum of its polygons' closed forms
//! near it, a hidden point, and images of scenes with many emitting polygons (made in the direct
//! mode, the same on any number of threads).

use glam::DVec3;
use radiosity::formfactor::analytic::point_to_polygon;
use radiosity::geometry::Bvh;
use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::render::direct::{DirectLight, Luminaire, Scratch};
use radiosity::scene::{self, RenderMode};
use std::f64::consts::PI;

/// The square [−s, s]² at height c facing down, as one polygon or as `2 k²` triangles
/// (counter-clockwise about −y), geometry ids from 1, all of luminaire 0, emission 1.
fn square(s: f64, c: f64, k: usize) -> Vec<Luminaire> {
    let at = |i: usize, j: usize| {
        DVec3::new(
            -s + 2.0 * s * i as f64 / k as f64,
            c,
            -s + 2.0 * s * j as f64 / k as f64,
        )
    };
    let mut out = Vec::new();
    for i in 0..k {
        for j in 0..k {
            // counter-clockwise seen from below (−y): (i, j) → (i+1, j) → (i+1, j+1)
            let (a, b, cc, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            for t in [[a, b, cc], [a, cc, d]] {
                let g = out.len() as u32 + 1;
                out.push(
                    Luminaire::new(t.to_vec(), DVec3::NEG_Y, g, g, [1.0; 3])
                        .unwrap()
                        .in_group(0),
                );
            }
        }
    }
    out
}

/// A BVH of the luminaires' own polygons (each tagged by its geometry id) and `extra` triangles
/// tagged 0.
fn shadows(lums: &[Luminaire], extra: &[[DVec3; 3]]) -> Bvh {
    let mut tris = Vec::new();
    let mut tags = Vec::new();
    for l in lums {
        let p = &l.source.polygon;
        for k in 1..p.len() - 1 {
            tris.push([p[0], p[k], p[k + 1]]);
            tags.push(l.geometry);
        }
    }
    for t in extra {
        tris.push(*t);
        tags.push(0);
    }
    Bvh::build(&tris, &tags)
}

/// An icosphere of radius `r` about `c`: the icosahedron subdivided `levels` times (20 · 4^levels
/// faces), faces facing out, each its own geometry id from 1, luminaire 0, emission `e`.
fn icosphere(c: DVec3, r: f64, levels: u32, e: f64) -> Vec<Luminaire> {
    let (v, f) = radiosity::modeling::primitives::icosphere(levels);
    f.iter()
        .enumerate()
        .map(|(i, t)| {
            let p: Vec<DVec3> = t.iter().map(|&k| c + v[k as usize] * r).collect();
            let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
            Luminaire::new(p, n, i as u32 + 1, i as u32 + 1, [e; 3])
                .unwrap()
                .in_group(0)
        })
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// 200 coplanar triangles of one square emit what the square does, near it and far from it
/// (to rounding: the contour integral is additive, and the pieces are joined into the square).
#[test]
fn a_square_of_200_triangles_gives_the_one_squares_irradiance() {
    let pieces = square(0.5, 1.0, 10);
    assert_eq!(pieces.len(), 200);
    let one = vec![Luminaire::new(
        vec![
            DVec3::new(-0.5, 1.0, -0.5),
            DVec3::new(0.5, 1.0, -0.5),
            DVec3::new(0.5, 1.0, 0.5),
            DVec3::new(-0.5, 1.0, 0.5),
        ],
        DVec3::NEG_Y,
        1,
        1,
        [1.0; 3],
    )
    .unwrap()];
    let whole = DirectLight::from_parts(one.clone(), shadows(&one, &[]));
    let split = DirectLight::from_parts(pieces.clone(), shadows(&pieces, &[]));
    let mut s = Scratch::default();
    let points = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(0.3, 0.9, -0.2),
        DVec3::new(0.7, 0.5, 0.1),
        DVec3::new(4.0, -20.0, 3.0),
        DVec3::new(0.0, -200.0, 0.0),
    ];
    for x in points {
        let n = (DVec3::new(0.1, 1.0, 0.05) - x * 0.01).normalize();
        let exact = point_to_polygon(x, n, &one[0].source.polygon, DVec3::NEG_Y);
        assert!(exact > 0.0);
        let a = whole.irradiance(x, n, 0, 0, &mut s)[0];
        let b = split.irradiance(x, n, 0, 0, &mut s)[0];
        // and the exhaustive sum over the pieces, each its own polygon
        let c = split.irradiance_exhaustive(x, n, 0, 0, &mut s)[0];
        assert!(rel(a, exact) < 1e-12, "{x}: {a} against {exact}");
        assert!(rel(b, exact) < 1e-6, "{x}: the pieces give {b} against {exact}");
        assert!(rel(c, exact) < 1e-6, "{x}: the pieces' sum gives {c} against {exact}");
    }
}

/// Pieces that cannot all be joined (two emissions in a checker: each cell's two triangles are
/// joined, the cells are not) are walked as a tree: near the square every piece is its own closed
/// form; far away the far field is within 1e-3 of the sum.
#[test]
fn a_checker_of_two_emissions_matches_the_sum_of_its_pieces() {
    let pieces: Vec<Luminaire> = square(0.5, 1.0, 10)
        .into_iter()
        .enumerate()
        .map(|(i, l)| {
            let e = if (i / 2 + i / 20) % 2 == 0 { 1.0 } else { 2.0 };
            Luminaire::new(l.source.polygon.clone(), l.source.normal, l.geometry, l.surface, [e; 3])
                .unwrap()
                .in_group(0)
        })
        .collect();
    let light = DirectLight::from_parts(pieces.clone(), shadows(&pieces, &[]));
    assert_eq!(light.len(), 100, "the cells, each one square");
    let mut s = Scratch::default();
    for (x, bound) in [
        (DVec3::new(0.1, 0.8, 0.0), 1e-9),
        (DVec3::new(0.3, -1.0, 0.2), 1e-3),
        (DVec3::new(2.0, -10.0, 1.0), 1e-3),
        (DVec3::new(0.0, -100.0, 0.0), 1e-3),
    ] {
        let n = DVec3::Y;
        let h = light.irradiance(x, n, 0, 0, &mut s)[0];
        let e = light.irradiance_exhaustive(x, n, 0, 0, &mut s)[0];
        assert!(e > 0.0 && rel(h, e) < bound, "{x}: {h} against the sum {e}");
    }
}

/// An icosphere lamp of 1,280 triangles: far away it lights like a point of its power, Φ / (4π d²)
/// facing it (within 1%: the polyhedron's intensity is not quite the same in every direction,
/// and (r/d)² = 1e-4); at every distance the walk is within 1e-3 of the exhaustive sum of the
/// closed forms, and near it (where no part is far) within 1e-9.
#[test]
fn a_sphere_lamp_lights_like_a_point_far_away_and_like_its_polygons_near() {
    let (c, r, e) = (DVec3::ZERO, 1.0, 2.0);
    let lamp = icosphere(c, r, 3, e);
    assert_eq!(lamp.len(), 1280);
    let area: f64 = lamp
        .iter()
        .map(|l| {
            let p = &l.source.polygon;
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
        })
        .sum();
    let power = e * area;
    let light = DirectLight::from_parts(lamp.clone(), shadows(&lamp, &[]));
    let mut s = Scratch::default();
    // far: facing the lamp along a few directions
    for dir in [
        DVec3::X,
        DVec3::new(0.3, 1.0, -0.4).normalize(),
        DVec3::new(-1.0, -1.0, 1.0).normalize(),
    ] {
        let d = 100.0;
        let x = c + dir * d;
        let h = light.irradiance(x, -dir, 0, 0, &mut s)[0];
        let point = power / (4.0 * PI * d * d);
        assert!(rel(h, point) < 0.01, "{dir}: {h} against a point's {point}");
        let sum = light.irradiance_exhaustive(x, -dir, 0, 0, &mut s)[0];
        assert!(rel(h, sum) < 1e-3, "{dir}: {h} against the sum {sum}");
    }
    // every distance, some tilted receivers
    for (k, d) in [1.2, 1.5, 2.0, 3.0, 5.0, 8.0, 15.0, 40.0].into_iter().enumerate() {
        let dir = DVec3::new(1.0, 0.2 * k as f64, -0.1).normalize();
        let x = c + dir * d;
        let n = (-dir + DVec3::new(0.0, 0.3, 0.2)).normalize();
        let h = light.irradiance(x, n, 0, 0, &mut s)[0];
        let sum = light.irradiance_exhaustive(x, n, 0, 0, &mut s)[0];
        let bound = if d <= 1.5 { 1e-9 } else { 1e-3 };
        assert!(sum > 0.0 && rel(h, sum) < bound, "d = {d}: {h} against the sum {sum}");
    }
}

/// A point wholly hidden from the lamp gets nothing (to 1e-6), near it and far from it; half
/// hidden, it gets about half.
#[test]
fn a_hidden_point_gets_no_light_from_a_sphere_lamp() {
    let lamp = icosphere(DVec3::new(0.0, 5.0, 0.0), 0.5, 3, 1.0);
    let wall = |x0: f64| {
        let (a, b, cc, d) = (
            DVec3::new(x0, 2.0, -50.0),
            DVec3::new(50.0, 2.0, -50.0),
            DVec3::new(50.0, 2.0, 50.0),
            DVec3::new(x0, 2.0, 50.0),
        );
        [[a, b, cc], [a, cc, d]]
    };
    let hidden = DirectLight::from_parts(lamp.clone(), shadows(&lamp, &wall(-50.0)));
    let half = DirectLight::from_parts(lamp.clone(), shadows(&lamp, &wall(0.0)));
    let open = DirectLight::from_parts(lamp.clone(), shadows(&lamp, &[]));
    let mut s = Scratch::default();
    // the point lies on no geometry and no surface (the wall is tagged 0)
    let on = 9999;
    for x in [DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.0, -40.0, 0.0)] {
        let full = open.irradiance(x, DVec3::Y, on, on, &mut s)[0];
        // none, to the 2D boolean's snapping along the wall's diagonal seam (about 1e-7 of the
        // light where the lamp is opened down to its polygons)
        let dark = hidden.irradiance(x, DVec3::Y, on, on, &mut s)[0];
        assert!(dark <= 1e-6 * full, "{x}: {dark} of {full}");
        let part = half.irradiance(x, DVec3::Y, on, on, &mut s)[0];
        assert!(
            full > 0.0 && (part / full - 0.5).abs() < 0.1,
            "{x}: {} of the light",
            part / full
        );
    }
}

/// A room lit by an icosphere lamp of 320 triangles (more than 32 emitting polygons): the image is made
/// in the direct mode, and is the same bit for bit on one thread and on three.
#[test]
fn a_room_with_a_sphere_lamp_is_rendered_in_the_direct_mode_on_any_thread_count() {
    let text = r#"
[camera]
eye = [0.5, 0.6, 0.02]
look_at = [0.5, 0.4, 1]
fov = 70
resolution = [24, 24]
[materials]
white = { reflectance = 0.7 }
lamp = { reflectance = 0, radiance = 5 }
[[objects]]
type = "box"
min = [0, 0, 0]
max = [1, 1, 1]
material = "white"
inward = true
[[objects]]
type = "box"
min = [0.35, 0, 0.35]
max = [0.6, 0.3, 0.6]
material = "white"
[[objects]]
type = "sphere"
radius = 0.1
icosphere = true
segments = 2
material = "lamp"
transform = { translate = [0.5, 0.75, 0.5] }
[meshing]
element_size = 0.25
[render]
mode = "direct"
samples_per_pixel = 1
edge_samples = 0
"#;
    let s = scene::parse_str(text, "room.toml", None).unwrap();
    let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
    let emitting = solved
        .surfaces
        .surfaces
        .iter()
        .filter(|x| s.materials[x.material].emission.iter().any(|&v| v > 0.0))
        .count();
    assert!(emitting > 32, "{emitting} emitting polygons");
    assert_eq!(pipeline::render_mode(&s, &solved.surfaces), RenderMode::Direct);
    let on = |threads: usize, solved: &mut pipeline::Solved| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| pipeline::render_solved(&s, solved, &Silent).unwrap())
    };
    let one = on(1, &mut solved);
    let three = on(3, &mut solved);
    assert!(one.rgb.iter().any(|&v| v > 0.0), "the room is lit");
    assert!(
        one.rgb.iter().zip(&three.rgb).all(|(a, b)| a.to_bits() == b.to_bits()),
        "1 and 3 threads differ"
    );
}

/// The tree's walk against the exhaustive sum over every polygon at the points a camera sees in
/// `examples/sphere-lamps.toml` (three sphere lamps of 360 triangles) at `w × h` rays: the
/// relative errors' mean, 99th percentile and largest, and the microseconds per point of each.
fn walk_against_sum(w: u32, h: u32) -> (f64, f64, f64, f64, f64) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/sphere-lamps.toml");
    let mut s = scene::load(std::path::Path::new(path)).unwrap();
    s.camera.width = w;
    s.camera.height = h;
    let surfaces = pipeline::surfaces(&s).unwrap();
    let emission = pipeline::surface_emission(&s, &surfaces);
    let light = DirectLight::new(&surfaces, &emission);
    let emitting = emission.iter().filter(|e| e.iter().any(|&v| v > 0.0)).count();
    // 360 triangles per lamp; the quads' two triangles are coplanar, and joined
    assert_eq!(emitting, 1080);
    assert_eq!(light.len(), 600);
    let (tris, tags) = surfaces.triangles();
    let bvh = Bvh::build(&tris, &tags);
    let front: std::collections::HashMap<u32, usize> = surfaces
        .surfaces
        .iter()
        .enumerate()
        .filter(|(_, x)| !x.back)
        .map(|(i, x)| (x.geometry, i))
        .collect();
    let cam = radiosity::render::CameraRays::new(&s.camera).unwrap();
    let mut points = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (o, d) = cam.ray(x as f64 + 0.5, y as f64 + 0.5);
            if let Some(hit) = bvh.closest_hit(o, d, 1e-9, f64::INFINITY, &[]) {
                let g = bvh.tag(hit.prim);
                let si = front[&g];
                let n = surfaces.surfaces[si].normal;
                if emission[si].iter().all(|&e| e == 0.0) && n.dot(d) < 0.0 {
                    points.push((o + d * hit.t + n * 1e-7 * surfaces.diagonal, n, g, si as u32));
                }
            }
        }
    }
    let mut scratch = Scratch::default();
    let t = std::time::Instant::now();
    let walk: Vec<f64> = points
        .iter()
        .map(|&(x, n, g, si)| light.irradiance(x, n, g, si, &mut scratch)[1])
        .collect();
    let t_walk = t.elapsed().as_secs_f64() * 1e6 / points.len() as f64;
    let t = std::time::Instant::now();
    let sum: Vec<f64> = points
        .iter()
        .map(|&(x, n, g, si)| light.irradiance_exhaustive(x, n, g, si, &mut scratch)[1])
        .collect();
    let t_sum = t.elapsed().as_secs_f64() * 1e6 / points.len() as f64;
    // errors relative to the largest irradiance in the image where a point gets almost none
    let top = sum.iter().cloned().fold(0.0, f64::max);
    let mut errs: Vec<f64> = walk
        .iter()
        .zip(&sum)
        .map(|(a, b)| (a - b).abs() / b.max(1e-3 * top))
        .collect();
    errs.sort_by(f64::total_cmp);
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    let p99 = errs[errs.len() * 99 / 100];
    (mean, p99, *errs.last().unwrap(), t_walk, t_sum)
}

/// Over the points of a room with three sphere lamps the walk keeps to the exhaustive sum: a
/// node stands for its polygons only where its visibility is proven, so only the far field's
/// error is left (mean relative error under 1e-4, every point under 1e-3; with 16 agreeing
/// shadow rays taking a node as seen the largest was 0.15), at a fraction of its cost.
#[test]
fn the_walk_matches_the_exhaustive_sum_in_a_room_with_three_sphere_lamps() {
    let (mean, p99, max, t_walk, t_sum) = walk_against_sum(32, 24);
    println!("mean {mean:.2e} p99 {p99:.2e} max {max:.2e}; {t_walk:.1} µs against {t_sum:.1} µs per point");
    assert!(
        mean < 1e-4 && max < 1e-3,
        "mean {mean:.2e}, 99th percentile {p99:.2e}, largest {max:.2e}"
    );
    assert!(t_walk < t_sum, "{t_walk} µs against {t_sum} µs per point");
}

/// The figures of docs/performance.md ("Many emitting polygons"), at the example's own size:
/// `cargo test --release --workspace --test integration -- --ignored --nocapture
/// direct_many::figures`.
#[test]
#[ignore = "a measurement: prints the table's figures"]
fn figures() {
    let (mean, p99, max, t_walk, t_sum) = walk_against_sum(256, 192);
    println!(
        "| walk | {t_walk:.1} µs | exhaustive | {t_sum:.1} µs | mean {mean:.2e} | p99 {p99:.2e} | max {max:.2e} |"
    );
    assert!(mean < 1e-4 && max < 1e-3);
}
