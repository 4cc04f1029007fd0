//! Calculation grids (`[[grids]]`) with known answers: CIE 171:2006 test case 1 (a point
//! source over a plane, E = I cos³θ / h²) through a work-plane grid, direct and vertical; the
//! indirect light zero at ρ = 0 and, in a closed cube lit from its centre, the integrating
//! sphere's ρΦ / (A (1 − ρ)); a floor grid against the solved elements under it; EN 12464-1's
//! default spacing; the bad grids, each at its key.

use super::photometry::{rotational_ies, write};
use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::scene;
use radiosity::testing::photometry::Distribution;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

const CAMERA: &str = "[camera]\neye = [0, 8, 8]\nlook_at = [0, 0, 0]\nfov = 50\nresolution = [8, 8]\n";

/// A 10 m floor of reflectance `rho` at y = 0, the luminaire `source.ies` 3.8 m above its
/// centre aimed down, and `grids`.
fn floor_scene(dir: &std::path::Path, rho: f64, grids: &str) -> scene::Scene {
    let text = format!(
        "unit = \"m\"\n{CAMERA}[materials]\nfloor = {{ reflectance = {rho} }}\n[meshing]\nelement_size = 1\n\
         [solver]\nmethod = \"gauss-seidel\"\n\
         [[objects]]\nname = \"floor\"\ntype = \"polygon\"\nmaterial = \"floor\"\n\
         vertices = [[-5, 0, 5], [5, 0, 5], [5, 0, -5], [-5, 0, -5]]\n\
         [[luminaires]]\nfile = \"source.ies\"\nposition = [0, 3.8, 0]\n{grids}"
    );
    scene::parse_str(&text, "floor.toml", Some(dir)).unwrap_or_else(|e| panic!("{e}"))
}

const WORK_PLANE: &str = "[[grids]]\nname = \"desk\"\nheight = 0.8\nextent = [[-4, -4], [4, 4]]\nspacing = 0.5\n";

#[test]
fn cie_171_test_case_1_through_a_work_plane_grid() {
    let dir = tempfile::tempdir().unwrap();
    let (h, i0) = (3.0, 2500.0);
    let d = Distribution::CosPower(2);
    write(dir.path(), "source.ies", &rotational_ies(0.5, |v| d.at(v, i0)));
    let s = floor_scene(dir.path(), 0.0, WORK_PLANE);
    let solved = pipeline::solve_scene(&s, &Silent).unwrap();
    let grids = pipeline::illuminance(&s, &solved, &Silent).unwrap();
    let g = &grids[0];
    assert_eq!((g.name.as_str(), g.kind), ("desk", "work plane"));
    assert_eq!(g.layout.shape, Some([16, 16]));
    let mut exact = Vec::new();
    for (k, p) in g.layout.points.iter().enumerate() {
        let (x, z) = (p.x, p.z);
        assert!(close(p.y, 0.8, 1e-12));
        let dist = (x * x + h * h + z * z).sqrt();
        let cos = h / dist;
        let i = d.at(cos.acos().to_degrees(), i0);
        let eh = i * cos.powi(3) / (h * h);
        // the vertical plane faces +z: cos = (−z) / d towards the luminaire
        let ev = i * (-z / dist).max(0.0) / (dist * dist);
        assert!(
            close(g.horizontal.direct[k], eh, 1e-3),
            "({x}, {z}): {} vs {eh}",
            g.horizontal.direct[k]
        );
        assert!(
            (g.vertical.direct[k] - ev).abs() <= 1e-3 * ev.max(1e-9),
            "({x}, {z}): {} vs {ev}",
            g.vertical.direct[k]
        );
        // nothing reflects at ρ = 0
        assert_eq!((g.horizontal.indirect[k], g.vertical.indirect[k]), (0.0, 0.0));
        exact.push(eh);
    }
    let (stats, _) = g.statistics();
    let want = radiosity::grids::Statistics::of(&exact);
    assert!(close(stats.mean, want.mean, 1e-3) && close(stats.min, want.min, 1e-3));
    assert!(close(stats.max, want.max, 1e-3) && close(stats.u0, want.u0, 2e-3));
}

/// A closed 4 m cube of reflectance 0.5, lit by an isotropic source at its centre: a grid over
/// its six faces has the mean indirect illuminance of the integrating sphere, ρΦ / (A (1 − ρ)),
/// within 1%; the work plane through the source gets no direct horizontal light (every ray
/// grazes it) and indirect light near that mean (within 6%: from the centre, the faces' bright
/// middles weigh more); the split sums to the total; the floor's points match the solved floor
/// elements' irradiance B / ρ (within 2%).
#[test]
fn indirect_light_in_a_closed_cube_and_the_split() {
    let dir = tempfile::tempdir().unwrap();
    let i0 = 100.0;
    write(dir.path(), "iso.ies", &rotational_ies(5.0, |_| i0));
    let text = format!(
        "unit = \"m\"\n{CAMERA}[materials]\nwall = {{ reflectance = 0.5 }}\n[meshing]\nelement_size = 0.5\n\
         [solver]\nmethod = \"gauss-seidel\"\ntolerance = 1e-9\n\
         [[objects]]\nname = \"room\"\ntype = \"box\"\nmaterial = \"wall\"\nmin = [-2, 0, -2]\nmax = [2, 4, 2]\ninward = true\n\
         [[luminaires]]\nfile = \"iso.ies\"\nposition = [0, 2, 0]\n\
         [[grids]]\nname = \"middle\"\nheight = 2\nextent = [[-2, -2], [2, 2]]\nspacing = 1\n\
         [[grids]]\nname = \"floor\"\nsurface = \"room\"\nspacing = 0.5\n"
    );
    let s = scene::parse_str(&text, "cube.toml", Some(dir.path())).unwrap_or_else(|e| panic!("{e}"));
    let solved = pipeline::solve_scene(&s, &Silent).unwrap();
    let grids = pipeline::illuminance(&s, &solved, &Silent).unwrap();
    let (middle, room) = (&grids[0], &grids[1]);
    assert!(middle.horizontal.direct.iter().all(|&e| e.abs() < 1e-9));
    let (rho, area, phi) = (0.5, 96.0, 4.0 * std::f64::consts::PI * i0);
    let want = rho * phi / (area * (1.0 - rho));
    let (h, v) = middle.statistics();
    assert!(close(h.mean, want, 0.06), "{} vs {want}", h.mean);
    let faces = room.horizontal.indirect.iter().sum::<f64>() / room.layout.points.len() as f64;
    assert!(close(faces, want, 0.01), "{faces} vs {want}");
    assert!(v.mean > h.mean, "the vertical plane also sees the source");
    for g in [middle, room] {
        for split in [&g.horizontal, &g.vertical] {
            let total = split.total();
            for k in 0..total.len() {
                assert_eq!(total[k], split.direct[k] + split.indirect[k]);
                assert!(split.indirect[k] > 0.0);
            }
        }
    }
    // the room's six faces at 0.5 m: 16 points each; the floor's against its elements
    assert_eq!(room.layout.points.len(), 6 * 64);
    let el = &solved.elements;
    let floor_el: Vec<usize> = (0..el.len()).filter(|&i| el.normal[i].y > 0.9).collect();
    let from_elements = floor_el
        .iter()
        .map(|&i| solved.solution.radiosity[i] / rho)
        .sum::<f64>()
        / floor_el.len() as f64;
    let on_floor: Vec<f64> = (0..room.layout.points.len())
        .filter(|&k| room.layout.normals[k].y > 0.9)
        .map(|k| room.horizontal.direct[k] + room.horizontal.indirect[k])
        .collect();
    let mean = on_floor.iter().sum::<f64>() / on_floor.len() as f64;
    assert!(close(mean, from_elements, 0.02), "{mean} vs {from_elements}");
}

#[test]
fn the_default_spacing_follows_en_12464_1() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "source.ies", &rotational_ies(5.0, |_| 100.0));
    // 8 m: p = 0.2 · 5^log10(8) = 0.857 m, so 10 points of 0.8 m
    let s = floor_scene(
        dir.path(),
        0.0,
        "[[grids]]\nheight = 0.8\nextent = [[-4, -4], [4, 4]]\n",
    );
    let solved = pipeline::solve_scene(&s, &Silent).unwrap();
    let g = &pipeline::illuminance(&s, &solved, &Silent).unwrap()[0];
    assert_eq!(g.name, "grid0");
    assert_eq!(g.layout.shape, Some([10, 10]));
    assert!(close(g.layout.spacing[0], 0.8, 1e-12));
}

#[test]
#[allow(clippy::result_large_err)] // SceneError carries the source text and span by design
fn bad_grids_are_refused_at_their_key() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "source.ies", &rotational_ies(5.0, |_| 100.0));
    let parse = |grid: &str| {
        let text = format!(
            "unit = \"m\"\n{CAMERA}[materials]\nfloor = {{ reflectance = 0.5 }}\n\
             [[objects]]\nname = \"floor\"\ntype = \"polygon\"\nmaterial = \"floor\"\n\
             vertices = [[-5, 0, 5], [5, 0, 5], [5, 0, -5], [-5, 0, -5]]\n\
             [[objects]]\nname = \"lamp\"\ntype = \"box\"\nmaterial = \"floor\"\nmin = [-1, 3, -1]\nmax = [1, 3.1, 1]\n\
             [[grids]]\n{grid}"
        );
        scene::parse_str(&text, "bad.toml", Some(dir.path()))
    };
    // line 21 is the grid's first key
    let e = parse("height = 1\nextent = [[0, 0], [1, 1]]\nspacing = 0\n").unwrap_err();
    assert!(
        e.line == 23 && e.column == 1 && e.message.contains("spacing of 0"),
        "{e}"
    );
    let e = parse("height = 1\nextent = [[0, 0], [1, 1]]\nspacing = -0.5\n").unwrap_err();
    assert!(e.line == 23 && e.hint.as_deref().unwrap().contains("EN 12464-1"), "{e}");
    let e = parse("surface = \"flor\"\n").unwrap_err();
    assert!(e.line == 21 && e.message.contains("no object has that name"), "{e}");
    assert!(e.hint.as_deref().unwrap().contains("did you mean `floor`"), "{e}");
    let e = parse("height = 1\n").unwrap_err();
    assert!(e.line == 21 && e.message.contains("no `extent`"), "{e}");
    let e = parse("height = 1\nextent = [[0, 0], [0, 1]]\n").unwrap_err();
    assert!(e.line == 22 && e.message.contains("no area"), "{e}");
    let e = parse("surface = \"floor\"\nheight = 1\n").unwrap_err();
    assert!(e.message.contains("both a surface and a work plane"), "{e}");
    let e = parse("height = 1\nextent = [[0, 0], [1, 1]]\nfacing = [0, 1, 0]\n").unwrap_err();
    assert!(e.line == 23 && e.message.contains("no horizontal part"), "{e}");
    // outside the scene: found once the geometry is built, reported at the key
    let solve = |grid: &str| {
        let s = parse(grid).unwrap();
        let surfaces = pipeline::surfaces(&s).unwrap();
        let layout = radiosity::grids::layout(&s.photometric.grids[0], &surfaces, &[], 1.0);
        match layout.unwrap_err() {
            radiosity::Error::Scene(e) => *e,
            e => panic!("{e}"),
        }
    };
    let e = solve("height = 10\nextent = [[0, 0], [1, 1]]\n");
    assert!(
        e.line == 21 && e.file == "bad.toml" && e.message.contains("outside the scene"),
        "{e}"
    );
    let e = solve("height = 1\nextent = [[0, 0], [6, 1]]\n");
    assert!(e.line == 22 && e.message.contains("reaches outside the scene"), "{e}");
    let e = solve("height = 1\nextent = [[-5, -5], [5, 5]]\nspacing = 0.001\n");
    assert!(e.line == 22 && e.message.contains("points"), "{e}");
}

/// The photometric images: looking straight down at the lit floor of ρ = 0.5, the middle pixel's
/// illuminance is I / h² and its luminance ρ I / (π h²), within 0.5%.
#[test]
fn pixels_in_lux_and_candela_per_square_metre() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "source.ies", &rotational_ies(5.0, |_| 1000.0));
    let mut s = floor_scene(dir.path(), 0.5, "");
    s.camera = scene::Camera {
        eye: glam::DVec3::new(0.0, 6.0, 0.0),
        look_at: glam::DVec3::ZERO,
        up: glam::DVec3::new(0.0, 0.0, -1.0),
        fov_y_deg: 30.0,
        width: 25,
        height: 25,
    };
    let solved = pipeline::solve_scene(&s, &Silent).unwrap();
    let e = 1000.0 / (3.8 * 3.8);
    for (q, want) in [
        (pipeline::PixelQuantity::Illuminance, e),
        (pipeline::PixelQuantity::Luminance, 0.5 * e / std::f64::consts::PI),
    ] {
        let (w, h, v) = pipeline::pixel_values(&s, &solved, q, &Silent).unwrap();
        assert_eq!((w, h, v.len()), (25, 25, 625));
        let middle = v[12 * 25 + 12];
        assert!(close(middle, want, 5e-3), "{q:?}: {middle} vs {want}");
    }
}
