//! Area luminaires (a rectangular or round luminous opening) with known answers: far from the
//! opening the point luminaire's light, within 0.1%; a Lambertian distribution on a rectangle
//! against the closed form of a uniform Lambertian rectangle (E = π L F, F the core's
//! point-to-polygon factor) through the luminaire, the image's direct light and the first shot;
//! a closed room receiving the whole flux whatever the opening's shape; the same first shot on
//! any number of threads; and the bad openings, each at its key.

use crate::photometry::{rotational_ies, write};
use glam::DVec3;
use radiosity::formfactor::analytic::point_to_polygon;
use radiosity::photometry::luminaire::{first_shot, Patch};
use radiosity::photometry::opening::Opening;
use radiosity::pipeline;
use radiosity::scene;
use radiosity::testing::photometry::Distribution;
use std::f64::consts::PI;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

/// A floor 10 m × 10 m, a luminaire `h` above its centre aimed down with `opening` (a TOML
/// inline table, or empty for the file's).
fn floor_scene(dir: &std::path::Path, file: &str, h: f64, opening: &str) -> scene::Scene {
    let opening = if opening.is_empty() {
        String::new()
    } else {
        format!("opening = {opening}\n")
    };
    let text = format!(
        "unit = \"m\"\n[camera]\neye = [0, 8, 8]\nlook_at = [0, 0, 0]\nfov = 50\nresolution = [8, 8]\n\
         [materials]\nfloor = {{ reflectance = 0.5 }}\n[meshing]\nelement_size = 0.5\n[solver]\nmethod = \"gauss-seidel\"\n\
         [[objects]]\nname = \"floor\"\ntype = \"polygon\"\nmaterial = \"floor\"\n\
         vertices = [[-5, 0, 5], [5, 0, 5], [5, 0, -5], [-5, 0, -5]]\n\
         [[luminaires]]\nname = \"down\"\nfile = \"{file}\"\nposition = [0, {h}, 0]\naim = [0, -1, 0]\nrotation = 30\n{opening}"
    );
    scene::parse_str(&text, "floor.toml", Some(dir)).unwrap_or_else(|e| panic!("{e}"))
}

/// Far from the opening (30 to 100 times its size) an area luminaire lights as its point does,
/// within 0.1%; near it (the distance its size) it does not, by more than 1%.
#[test]
fn an_area_luminaire_far_away_lights_as_its_point() {
    let dir = tempfile::tempdir().unwrap();
    let d = Distribution::CosPower(5);
    write(dir.path(), "c5.ies", &rotational_ies(0.5, |g| d.at(g, 2000.0)));
    for opening in [
        "{ shape = \"rectangle\", length = 0.3, width = 0.1 }",
        "{ shape = \"disk\", diameter = 0.25 }",
    ] {
        let area = floor_scene(dir.path(), "c5.ies", 10.0, opening).photometric.luminaires[0].clone();
        let point = area.clone().with_opening(Opening::Point);
        for (x, z) in [(0.0, 0.0), (2.0, 1.0), (5.0, -4.0)] {
            let p = DVec3::new(x, 0.0, z);
            let (a, b) = (
                area.irradiance(p, DVec3::Y, u32::MAX, None),
                point.irradiance(p, DVec3::Y, u32::MAX, None),
            );
            assert!(close(a, b, 1e-3), "{opening} at {p}: {a} vs {b}");
        }
        let near = DVec3::new(0.2, 9.7, 0.1);
        let (a, b) = (
            area.irradiance(near, DVec3::Y, u32::MAX, None),
            point.irradiance(near, DVec3::Y, u32::MAX, None),
        );
        assert!((a - b).abs() > 0.01 * b, "{opening} near: {a} vs {b}");
    }
}

/// A Lambertian distribution I = I₀ cos γ spread over an a × b rectangle is a uniform
/// Lambertian rectangle of luminance L = I₀ / (a b): E = π L F(point → rectangle) on the plane
/// below, through the luminaire itself, the image's direct light and each element's first shot,
/// within 0.1%.
#[test]
fn a_lambertian_rectangle_luminaire_is_the_closed_form_rectangle() {
    use radiosity::render::direct::{DirectLight, Scratch};
    let dir = tempfile::tempdir().unwrap();
    let i0 = 1500.0;
    write(
        dir.path(),
        "lambert.ies",
        &rotational_ies(0.5, |g| Distribution::Lambertian.at(g, i0)),
    );
    for (a, b, c) in [(2.0, 1.5, 0.8), (1.0, 1.0, 2.0), (4.0, 0.5, 1.0)] {
        let opening = format!("{{ shape = \"rectangle\", length = {a}, width = {b} }}");
        let s = floor_scene(dir.path(), "lambert.ies", c, &opening);
        let lum = &s.photometric.luminaires[0];
        // the rectangle in the luminaire's frame (C0 = x turned 30° about the aim), facing down
        let [x, y, _] = lum.frame;
        let (hx, hy) = (x * (a / 2.0), y * (b / 2.0));
        let q = lum.position;
        let rect = [q - hx - hy, q - hx + hy, q + hx + hy, q + hx - hy];
        let (normal, l) = (DVec3::NEG_Y, i0 / (a * b));
        let (e1, e2) = (rect[1] - rect[0], rect[3] - rect[0]);
        let rect = if e1.cross(e2).dot(normal) > 0.0 {
            rect
        } else {
            [rect[0], rect[3], rect[2], rect[1]]
        };
        let exact = |p: DVec3| PI * l * point_to_polygon(p, DVec3::Y, &rect, normal);
        let surfaces = pipeline::surfaces(&s).unwrap();
        let emission: Vec<Vec<f64>> = surfaces
            .surfaces
            .iter()
            .map(|x| s.materials[x.material].emission.clone())
            .collect();
        let light = DirectLight::new(&surfaces, &emission).with_photometric(&s.photometric.luminaires);
        for (px, pz) in [(0.0, 0.0), (0.4, 0.3), (1.5, -0.5), (3.0, 2.0)] {
            let p = DVec3::new(px, 0.0, pz);
            let want = exact(p);
            let e = lum.irradiance(p, DVec3::Y, u32::MAX, None);
            assert!(close(e, want, 1e-3), "{a} × {b} at {c}, {p}: {e} vs {want} lx");
            let e = light.irradiance(p, DVec3::Y, u32::MAX, u32::MAX, &mut Scratch::default())[0];
            assert!(
                close(e, want, 1e-3),
                "direct light {a} × {b} at {c}, {p}: {e} vs {want} lx"
            );
        }
        let el = pipeline::elements(&s, &surfaces).unwrap();
        let rule = radiosity::geometry::sampling::gauss_legendre_unit(8);
        for i in (0..el.len()).step_by(7) {
            let k = el.corners[i].map(|c| el.vertices[c as usize]);
            let mut mean = 0.0;
            for &(u, wu) in rule {
                for &(v, wv) in rule {
                    let p = k[0] + (k[1] - k[0]) * u + (k[3] - k[0]) * v;
                    mean += wu * wv * exact(p);
                }
            }
            assert!(
                close(el.first_shot[i], mean, 1e-3),
                "element {i}: {} vs {mean}",
                el.first_shot[i]
            );
        }
    }
}

/// Every lumen of an area luminaire inside a closed room lands on the room, Σ E A = Φ within
/// 0.1%, for the file's opening (80 mm square), a rectangle, a disk and a point.
#[test]
fn a_closed_room_receives_an_area_luminaires_whole_flux_in_any_shape() {
    let dir = tempfile::tempdir().unwrap();
    let d = Distribution::CosPower(1);
    let i0 = 800.0;
    let text = crate::photometry::cosine_lamp_ldt(i0);
    write(dir.path(), "lamp.ldt", &text);
    for opening in [
        "",
        "opening = { shape = \"rectangle\", length = 1.2, width = 0.3 }",
        "opening = { shape = \"disk\", diameter = 0.6 }",
        "opening = { shape = \"point\" }",
    ] {
        let scene_text = format!(
            "unit = \"m\"\n[camera]\neye = [0, 1, 1]\nlook_at = [0, 1, 0]\nfov = 50\nresolution = [8, 8]\n\
             [materials]\nwall = {{ reflectance = 0.5 }}\n[meshing]\nelement_size = 0.5\n\
             [[objects]]\nname = \"room\"\ntype = \"box\"\nmaterial = \"wall\"\nmin = [-2, 0, -2]\nmax = [2, 3, 2]\ninward = true\n\
             [[luminaires]]\nfile = \"lamp.ldt\"\nposition = [0.3, 2.0, -0.2]\naim = [0.2, -1, 0.1]\nrotation = 30\n{opening}\n"
        );
        let s = scene::parse_str(&scene_text, "room.toml", Some(dir.path())).unwrap_or_else(|e| panic!("{e}"));
        let lum = &s.photometric.luminaires[0];
        if opening.is_empty() {
            assert_eq!(
                lum.opening,
                Opening::Rectangle {
                    length: 0.08,
                    width: 0.08
                }
            );
        }
        let surfaces = pipeline::surfaces(&s).unwrap();
        let el = pipeline::elements(&s, &surfaces).unwrap();
        let received: f64 = (0..el.len()).map(|i| el.first_shot[i] * el.area[i]).sum();
        let flux = d.flux(i0);
        assert!(close(received, flux, 1e-3), "{opening}: {received} lm of {flux}");
    }
}

/// The first shot of an area luminaire is the same, bit for bit, on one thread and on three.
#[test]
fn an_area_luminaires_first_shot_is_the_same_on_any_number_of_threads() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "iso.ies", &rotational_ies(5.0, |_| 100.0));
    let s = floor_scene(dir.path(), "iso.ies", 1.0, "{ shape = \"disk\", diameter = 1.5 }");
    let surfaces = pipeline::surfaces(&s).unwrap();
    let el = pipeline::elements(&s, &surfaces).unwrap();
    let patches: Vec<Patch> = (0..el.len())
        .map(|i| Patch {
            corners: el.corners[i].map(|k| el.vertices[k as usize]),
            normal: el.normal[i],
            centroid: el.centroid[i],
            geometry: el.geometry[i],
        })
        .collect();
    let (tris, tags) = surfaces.triangles();
    let bvh = radiosity::geometry::Bvh::build(&tris, &tags);
    let run = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
        pool.install(|| first_shot(&s.photometric.luminaires, &patches, &bvh))
    };
    let (one, three) = (run(1), run(3));
    assert!(one.iter().zip(&three).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(one.iter().all(|e| *e > 0.0));
}

/// Bad openings are refused at their key (the scene's line), each with a hint.
#[test]
fn bad_openings_are_refused_at_their_key_with_a_hint() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "iso.ies", &rotational_ies(5.0, |_| 100.0));
    let parse = |unit: &str, opening: &str| {
        let text = format!(
            "unit = \"{unit}\"\n[camera]\neye = [0, 1, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n\
             [[luminaires]]\nfile = \"iso.ies\"\nposition = [0, 2, 0]\n\
             [luminaires.opening]\n{opening}\n"
        );
        scene::parse_str(&text, "s.toml", Some(dir.path())).unwrap_err()
    };
    // (the opening's keys, the line of the fault, words of the message, of the hint)
    let cases = [
        (
            "m",
            "shape = \"rectangle\"\nlength = 0\nwidth = 1",
            12,
            "length of 0",
            "above 0",
        ),
        (
            "m",
            "shape = \"rectangle\"\nlength = 1\nwidth = -0.5",
            13,
            "width of -0.5",
            "above 0",
        ),
        (
            "mm",
            "shape = \"disk\"\ndiameter = 200000",
            12,
            "diameter of 200000",
            "at most 100 m",
        ),
        (
            "m",
            "shape = \"disk\"\ndiameter = 0.3\nwidth = 0.2",
            13,
            "disk: it has no `width`",
            "`diameter`",
        ),
        (
            "m",
            "shape = \"rectangle\"\nlength = 1",
            10,
            "without a `width`",
            "`width`",
        ),
        (
            "m",
            "shape = \"point\"\ndiameter = 1",
            12,
            "point: it has no `diameter`",
            "a point neither",
        ),
        ("m", "shape = \"oval\"", 11, "oval", "point"),
    ];
    for (unit, keys, line, message, hint) in cases {
        let e = parse(unit, keys);
        let text = format!("{} / {}", e.message, e.hint.clone().unwrap_or_default());
        assert!(
            e.line == line && e.message.contains(message) && text.contains(hint),
            "{keys}: {}:{} {text}",
            e.line,
            e.message
        );
    }
    // a file stating an opening of 1 km (IES width and length in metres) is refused at `file`
    let huge = rotational_ies(5.0, |_| 100.0).replace(" 2 0 0 0\n", " 2 1000 1000 0\n");
    write(dir.path(), "huge.ies", &huge);
    let text = "[camera]\neye = [0, 1, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n\
                [[luminaires]]\nfile = \"huge.ies\"\nposition = [0, 2, 0]\n";
    let e = scene::parse_str(text, "s.toml", Some(dir.path())).unwrap_err();
    assert!(
        e.line == 7 && e.message.contains("1000 m across") && e.hint.unwrap().contains("opening"),
        "{}:{}",
        e.line,
        e.message
    );
    // and a file's own opening is the luminaire's: IES round (negative) and LDT round (width 0)
    let round = rotational_ies(5.0, |_| 100.0).replace(" 2 0 0 0\n", " 2 -0.2 -0.2 0\n");
    write(dir.path(), "round.ies", &round);
    let s = floor_scene(dir.path(), "round.ies", 2.0, "");
    assert_eq!(s.photometric.luminaires[0].opening, Opening::Disk { diameter: 0.2 });
}
