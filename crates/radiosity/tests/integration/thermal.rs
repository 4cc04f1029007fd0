//! Radiative exchange between grey surfaces (`radiosity::thermal`) against closed forms:
//! concentric spheres and long concentric cylinders (the two-surface enclosure), parallel
//! plates open to an ambient, a cube with a hot face and re-radiating sides (Incropera's
//! three-surface network); the energy balance, script-F, adiabatic and black-body limits, and
//! the errors of bad input. docs/validation-thermal.md lists the cases and their sources.

use glam::DVec3;
use radiosity::formfactor::closed_form::{parallel_rectangles, perpendicular_rectangles};
use radiosity::io::mesh::MeshData;
use radiosity::modeling::curves::Curve;
use radiosity::modeling::tessellate::Resolved;
use radiosity::modeling::trimesh::TriMesh;
use radiosity::modeling::{primitives, sweep};
use radiosity::progress::Silent;
use radiosity::thermal::{script_f, Boundary, ThermalProblem, STEFAN_BOLTZMANN as SIGMA};
use radiosity::viewfactor::{Facets, ViewFactorOptions, ViewFactors};

const CAMERA: &str = "[camera]\neye = [0, 0, 9]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n[materials]\ngrey = { reflectance = 0.5 }\n";

/// The facets of a scene's geometry (objects of material `grey`) and their view factors with
/// `rays` visibility rays per pair (the default options otherwise).
fn view_factors(objects: &str, rays: Option<u32>) -> (Facets, ViewFactors) {
    let text = format!("{CAMERA}{objects}");
    let scene = radiosity::scene::parse_str(&text, "thermal.toml", None).unwrap();
    let facets = Facets::from_surfaces(&radiosity::pipeline::surfaces(&scene).unwrap());
    let options = ViewFactorOptions {
        rays,
        ..Default::default()
    };
    let (vf, _) = options.compute(&facets, scene.form_factors.clone(), &Silent).unwrap();
    (facets, vf)
}

/// Each facet's emissivity and boundary from its group's by `bc`.
fn properties(facets: &Facets, bc: &dyn Fn(&str) -> (f64, Boundary)) -> (Vec<f64>, Vec<Boundary>) {
    facets.group.iter().map(|&g| bc(&facets.groups[g as usize])).unzip()
}

/// A problem over a scene's geometry with each object's emissivity and boundary from `bc`.
pub fn problem(
    objects: &str,
    rays: Option<u32>,
    bc: &dyn Fn(&str) -> (f64, Boundary),
    ambient: Option<f64>,
) -> ThermalProblem {
    let (facets, vf) = view_factors(objects, rays);
    let (eps, boundary) = properties(&facets, bc);
    ThermalProblem::from_view_factors(&vf, &eps, &boundary, ambient)
        .unwrap()
        .grouped(&facets.group, &facets.groups)
        .unwrap()
}

/// The net flux of the two-surface enclosure (Incropera eq. 13.23), W/m² of the inner surface.
fn two_surface(t1: f64, t2: f64, e1: f64, e2: f64, area_ratio: f64) -> f64 {
    SIGMA * (t1.powi(4) - t2.powi(4)) / (1.0 / e1 + area_ratio * (1.0 / e2 - 1.0))
}

/// Two directly opposed unit squares one apart, `lower` facing up, `upper` facing down.
pub const PLATES: &str = r#"
[[objects]]
name = "lower"
type = "polygon"
material = "grey"
vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
[[objects]]
name = "upper"
type = "polygon"
material = "grey"
vertices = [[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1]]
"#;

/// A unit cube's six inner faces as polygons named bottom, top, x0, x1, y0, y1 (z up).
pub const CUBE: &str = r#"
[[objects]]
name = "bottom"
type = "polygon"
material = "grey"
vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
[[objects]]
name = "top"
type = "polygon"
material = "grey"
vertices = [[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1]]
[[objects]]
name = "x0"
type = "polygon"
material = "grey"
vertices = [[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1]]
[[objects]]
name = "x1"
type = "polygon"
material = "grey"
vertices = [[1, 0, 0], [1, 0, 1], [1, 1, 1], [1, 1, 0]]
[[objects]]
name = "y0"
type = "polygon"
material = "grey"
vertices = [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]]
[[objects]]
name = "y1"
type = "polygon"
material = "grey"
vertices = [[0, 1, 0], [1, 1, 0], [1, 1, 1], [0, 1, 1]]
"#;

fn relative(ours: f64, expected: f64) -> f64 {
    (ours - expected).abs() / expected.abs()
}

/// Facets of triangle meshes from the modeling kit's generators (one group each, reversed to
/// face inward where asked), and a problem over them with `rays` visibility rays per pair.
fn mesh_problem(
    parts: &[(&str, TriMesh, bool)],
    rays: Option<u32>,
    bc: &dyn Fn(&str) -> (f64, Boundary),
    ambient: Option<f64>,
) -> (ThermalProblem, Vec<DVec3>) {
    let mut mesh = MeshData::default();
    for (g, (name, m, inward)) in parts.iter().enumerate() {
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(&m.positions);
        for &[a, b, c] in &m.triangles {
            let t = if *inward { [a, c, b] } else { [a, b, c] };
            mesh.faces.push(t.iter().map(|v| v + base).collect());
            mesh.face_group.push(g as u32);
        }
        mesh.groups.push(name.to_string());
    }
    let facets = Facets::from_mesh(&mesh);
    let options = ViewFactorOptions {
        rays,
        ..Default::default()
    };
    let (vf, _) = options.compute(&facets, Default::default(), &Silent).unwrap();
    let (eps, boundary) = properties(&facets, bc);
    let p = ThermalProblem::from_view_factors(&vf, &eps, &boundary, ambient)
        .unwrap()
        .grouped(&facets.group, &facets.groups)
        .unwrap();
    let centroids = (0..mesh.faces.len())
        .map(|f| mesh.polygon(f).iter().sum::<DVec3>() / mesh.faces[f].len() as f64)
        .collect();
    (p, centroids)
}

fn segments(around: u32, along: u32) -> Resolved {
    Resolved {
        chordal: 1.0,
        angle: std::f64::consts::PI,
        segments: Some([along, around]),
    }
}

#[test]
fn concentric_spheres_match_the_two_surface_enclosure() {
    // icospheres of radius 0.5 (facing out) and 1 (facing in), 80 facets each
    let sphere = |r: f64| primitives::icosphere_mesh(r, &segments(1, 1), Some(1));
    for (e1, e2) in [(0.8, 0.3), (0.2, 0.9), (1.0, 1.0)] {
        let bc = |name: &str| match name {
            "inner" => (e1, Boundary::Temperature(800.0)),
            _ => (e2, Boundary::Temperature(300.0)),
        };
        let parts = [("inner", sphere(0.5), false), ("outer", sphere(1.0), true)];
        let (p, _) = mesh_problem(&parts, Some(16), &bc, None);
        let s = p.solve().unwrap();
        let g = s.groups(&p);
        let ratio = g[0].area / g[1].area;
        let expected = two_surface(800.0, 300.0, e1, e2, ratio);
        let err = relative(g[0].flux, expected);
        println!(
            "spheres ε = {e1}, {e2}: q1 {:.3} expected {expected:.3} ({err:.2e}), balance {:.1e}",
            g[0].flux, s.balance
        );
        assert!(err < 5e-3, "ε = {e1}, {e2}: {} vs {expected}", g[0].flux);
        assert!(s.balance < 1e-9, "{}", s.balance);
        assert!(relative(g[1].heat, -g[0].heat) < 1e-9);
    }
}

#[test]
fn long_concentric_cylinders_match_the_two_surface_enclosure_at_mid_length() {
    // r = 0.5 inside r = 1 (octagonal prisms, the closed form taken with their areas), 12 long,
    // revolved from profiles cut every 1; the open ends see a black ambient at
    // the outer temperature; the inner tube's middle sixth is compared with the infinite case
    let z: Vec<f64> = (0..=12).map(f64::from).collect();
    let tube = |r: f64| {
        let profile = Curve::Polyline {
            points: z.iter().map(|&h| DVec3::new(r, h, 0.0)).collect(),
            closed: false,
        };
        sweep::revolve(&profile, 360.0, None, &segments(8, 1)).unwrap()
    };
    let (e1, e2) = (0.6, 0.5);
    let bc = |name: &str| match name {
        "inner" => (e1, Boundary::Temperature(700.0)),
        _ => (e2, Boundary::Temperature(300.0)),
    };
    let parts = [("inner", tube(0.5), false), ("outer", tube(1.0), true)];
    let (p, centroids) = mesh_problem(&parts, Some(64), &bc, Some(300.0));
    let s = p.solve().unwrap();
    let g = s.groups(&p);
    let expected = two_surface(700.0, 300.0, e1, e2, g[0].area / g[1].area);
    let (mut heat, mut area) = (0.0, 0.0);
    for i in 0..p.len() {
        if p.groups().1[i] == 0 && (centroids[i].z - 6.0).abs() < 1.0 {
            heat += s.heat[i];
            area += p.surfaces[i].area;
        }
    }
    let err = relative(heat / area, expected);
    println!(
        "cylinders: mid q1 {:.3}, whole {:.3}, expected {expected:.3} ({err:.2e}), {} facets",
        heat / area,
        g[0].flux,
        p.len()
    );
    assert!(err < 5e-3, "{} vs {expected}", heat / area);
    assert!(s.balance < 1e-9, "{}", s.balance);
}

#[test]
fn parallel_plates_open_to_an_ambient_match_the_three_node_network() {
    let (e1, e2, t1, t2, ta) = (0.8, 0.6, 600.0, 400.0, 300.0);
    let bc = |name: &str| match name {
        "lower" => (e1, Boundary::Temperature(t1)),
        _ => (e2, Boundary::Temperature(t2)),
    };
    let p = problem(PLATES, None, &bc, Some(ta));
    let s = p.solve().unwrap();
    // J1 = ε1 Eb1 + ρ1 (F12 J2 + F1a Ea), J2 likewise: two equations by hand
    let f = parallel_rectangles(1.0, 1.0, 1.0);
    let (eb1, eb2, ea) = (SIGMA * t1.powi(4), SIGMA * t2.powi(4), SIGMA * ta.powi(4));
    let (r1, r2) = (1.0 - e1, 1.0 - e2);
    let a1 = e1 * eb1 + r1 * (1.0 - f) * ea;
    let a2 = e2 * eb2 + r2 * (1.0 - f) * ea;
    let j1 = (a1 + r1 * f * a2) / (1.0 - r1 * r2 * f * f);
    let j2 = a2 + r2 * f * j1;
    let q1 = j1 - (f * j2 + (1.0 - f) * ea);
    let q2 = j2 - (f * j1 + (1.0 - f) * ea);
    println!("plates: q1 {} ({q1}), q2 {} ({q2})", s.flux[0], s.flux[1]);
    assert!(relative(s.flux[0], q1) < 1e-3, "{} vs {q1}", s.flux[0]);
    assert!(relative(s.flux[1], q2) < 1e-3, "{} vs {q2}", s.flux[1]);
    assert!(relative(s.radiosity[0], j1) < 1e-4);
    // the ambient takes what the plates lose
    assert!(s.balance < 1e-9, "{}", s.balance);
    assert!(relative(s.ambient_heat, s.heat[0] + s.heat[1]) < 1e-9);
}

#[test]
fn cube_with_a_hot_floor_and_re_radiating_walls_matches_the_three_surface_network() {
    let (e1, e2, t1, t2) = (0.7, 0.4, 1000.0, 400.0);
    let bc = |name: &str| match name {
        "bottom" => (e1, Boundary::Temperature(t1)),
        "top" => (e2, Boundary::Temperature(t2)),
        _ => (0.5, Boundary::Adiabatic),
    };
    let p = problem(CUBE, None, &bc, None);
    let s = p.solve().unwrap();
    // Incropera eq. 13.30: Q1 = (Eb1 − Eb2) / (R1 + 1 / (A1 F12 + 1 / (1/(A1 F1R) + 1/(A2 F2R))) + R2)
    let f12 = parallel_rectangles(1.0, 1.0, 1.0);
    let f1r = 1.0 - f12;
    let (eb1, eb2) = (SIGMA * t1.powi(4), SIGMA * t2.powi(4));
    let (r1, r2) = ((1.0 - e1) / e1, (1.0 - e2) / e2);
    let q1 = (eb1 - eb2) / (r1 + 1.0 / (f12 + 1.0 / (2.0 / f1r)) + r2);
    let j1 = eb1 - q1 * r1;
    let j2 = eb2 + q1 * r2;
    let tr = ((j1 + j2) / 2.0 / SIGMA).powf(0.25); // J_R = Eb_R, halfway by symmetry
    let g = s.groups(&p);
    println!("cube: Q1 {} ({q1}), T_R {} ({tr})", g[0].heat, g[2].temperature);
    assert!(relative(g[0].heat, q1) < 1e-3, "{} vs {q1}", g[0].heat);
    assert!(relative(g[1].heat, -q1) < 1e-3);
    for wall in &g[2..] {
        assert!(
            wall.heat.abs() < 1e-9 * q1,
            "adiabatic {} gives off {}",
            wall.name,
            wall.heat
        );
        assert!(
            relative(wall.temperature, tr) < 1e-4,
            "{}: {} vs {tr}",
            wall.name,
            wall.temperature
        );
    }
    assert!(s.balance < 1e-9, "{}", s.balance);
}

#[test]
fn black_cube_with_one_hot_face_exchanges_through_the_view_factors() {
    // ε = 1: q_i = Σ_j F_ij σ(T_i⁴ − T_j⁴); the opposite face gets F = 0.199825 of the hot
    // face's exchange, each side 0.200044 (Howell C-11, C-14)
    let bc = |name: &str| match name {
        "bottom" => (1.0, Boundary::Temperature(900.0)),
        _ => (1.0, Boundary::Temperature(300.0)),
    };
    let p = problem(CUBE, None, &bc, None);
    let s = p.solve().unwrap();
    let d = SIGMA * (900f64.powi(4) - 300f64.powi(4));
    let opposite = parallel_rectangles(1.0, 1.0, 1.0) * d;
    println!(
        "black cube: q hot {} ({d}), q opposite {} ({opposite})",
        s.flux[0], -s.flux[1]
    );
    assert!(relative(s.flux[0], d) < 1e-9, "{} vs {d}", s.flux[0]);
    assert!(relative(-s.flux[1], parallel_rectangles(1.0, 1.0, 1.0) * d) < 1e-3);
    for k in 2..6 {
        assert!(relative(-s.flux[k], perpendicular_rectangles(1.0, 1.0, 1.0) * d) < 1e-3);
    }
    for i in 0..6 {
        assert_eq!(s.radiosity[i], s.emissive_power[i]);
        let through_f: f64 = (0..6)
            .map(|j| p.factor(i, j) * (s.emissive_power[i] - s.emissive_power[j]))
            .sum();
        assert!((s.flux[i] - through_f).abs() < 1e-9 * d);
    }
}

#[test]
fn energy_balances_with_every_kind_of_boundary() {
    let bc = |name: &str| match name {
        "bottom" => (0.9, Boundary::Temperature(500.0)),
        "top" => (0.3, Boundary::HeatFlux(-500.0)),
        "x0" => (0.6, Boundary::HeatFlux(800.0)),
        "x1" => (0.45, Boundary::Temperature(350.0)),
        _ => (0.2, Boundary::Adiabatic),
    };
    let p = problem(CUBE, None, &bc, None);
    let s = p.solve().unwrap();
    assert!(s.balance < 1e-9, "{}", s.balance);
    let total: f64 = s.heat.iter().sum();
    let scale: f64 = s.heat.iter().map(|q| q.abs()).sum();
    assert!(total.abs() < 1e-9 * scale);
    // fixed fluxes come back as given, and each solved temperature gives them: q = ε(σT⁴ − G)
    assert!(relative(s.flux[1], -500.0) < 1e-9 && relative(s.flux[2], 800.0) < 1e-9);
    for k in [1, 2, 4, 5] {
        let e = p.surfaces[k].emissivity;
        let q = e * (SIGMA * s.temperature[k].powi(4) - s.irradiation[k]);
        assert!((q - s.flux[k]).abs() < 1e-9 * 1500.0, "{k}: {q} vs {}", s.flux[k]);
    }
    assert!(s.flux[4].abs() < 1e-9 && s.flux[5].abs() < 1e-9);
}

#[test]
fn script_f_is_reciprocal_sums_to_the_emissivity_and_gives_the_exchange() {
    let temps = [900.0, 300.0, 500.0, 400.0, 650.0, 350.0];
    let eps = [0.9, 0.3, 0.6, 0.45, 1.0, 0.2];
    let names = ["bottom", "top", "x0", "x1", "y0", "y1"];
    let bc = |name: &str| {
        let k = names.iter().position(|n| *n == name).unwrap();
        (eps[k], Boundary::Temperature(temps[k]))
    };
    let p = problem(CUBE, None, &bc, None);
    let f = script_f(&p).unwrap();
    let s = p.solve().unwrap();
    for i in 0..6 {
        let row: f64 = (0..6).map(|j| f.get(i, j)).sum();
        assert!((row - eps[i]).abs() < 1e-12, "row {i}: {row}");
        for j in 0..6 {
            let (a, b) = (f.area[i] * f.get(i, j), f.area[j] * f.get(j, i));
            assert!((a - b).abs() <= 1e-12 * a.abs().max(b.abs()), "{i} {j}: {a} {b}");
        }
        // Q_i = A_i Σ_j 𝓕_ij σ(T_i⁴ − T_j⁴)
        let q: f64 = (0..6)
            .map(|j| f.get(i, j) * SIGMA * (temps[i].powi(4) - temps[j].powi(4)))
            .sum();
        assert!(
            (q - s.flux[i]).abs() < 1e-9 * s.flux[i].abs().max(1.0),
            "{i}: {q} vs {}",
            s.flux[i]
        );
    }
    // black surfaces: 𝓕 = F
    let black = problem(CUBE, None, &|_| (1.0, Boundary::Temperature(300.0)), None);
    let fb = script_f(&black).unwrap();
    for i in 0..6 {
        for j in 0..6 {
            assert!((fb.get(i, j) - black.factor(i, j)).abs() < 1e-14);
        }
    }
    // grouped by object (one facet each here) it is the same table
    assert_eq!(f.grouped(&p).factors.len(), 36);
}

#[test]
fn script_f_of_an_open_enclosure_counts_the_ambient() {
    let bc = |name: &str| (if name == "lower" { 0.8 } else { 0.5 }, Boundary::Temperature(400.0));
    let p = problem(PLATES, None, &bc, Some(250.0));
    let f = script_f(&p).unwrap();
    let amb = f.ambient.as_ref().unwrap();
    for (i, e) in [0.8, 0.5].into_iter().enumerate() {
        let row = f.get(i, 0) + f.get(i, 1) + amb[i];
        assert!((row - e).abs() < 1e-12, "{row}");
    }
}

#[test]
fn bad_problems_are_refused_with_the_surface_named() {
    let (facets, vf) = view_factors(CUBE, None);
    let solve = |bc: &dyn Fn(&str) -> (f64, Boundary), ambient| {
        let (eps, b) = properties(&facets, bc);
        ThermalProblem::from_view_factors(&vf, &eps, &b, ambient).and_then(|p| p.solve().map(|_| ()))
    };
    let err = |r: radiosity::Result<()>| r.unwrap_err().to_string();
    let e = err(solve(
        &|n| (if n == "top" { 1.2 } else { 0.5 }, Boundary::Temperature(300.0)),
        None,
    ));
    assert!(e.contains("emissivity 1.2 of `top` is outside (0, 1]"), "{e}");
    let e = err(solve(&|_| (0.0, Boundary::Temperature(300.0)), None));
    assert!(e.contains("emissivity 0 of `bottom`"), "{e}");
    let e = err(solve(
        &|n| (0.5, Boundary::Temperature(if n == "x1" { -5.0 } else { 300.0 })),
        None,
    ));
    assert!(e.contains("temperature -5 K of `x1` is below absolute zero"), "{e}");
    let e = err(solve(&|_| (0.5, Boundary::Temperature(300.0)), Some(-1.0)));
    assert!(e.contains("ambient temperature -1 K"), "{e}");
    // only fluxes and adiabatic walls in a closed box: no unique solution
    let e = err(solve(
        &|n| {
            (
                0.5,
                if n == "top" {
                    Boundary::HeatFlux(10.0)
                } else {
                    Boundary::Adiabatic
                },
            )
        },
        None,
    ));
    assert!(e.contains("are not determined") && e.contains("`bottom`"), "{e}");
    // one fixed temperature is enough
    assert!(solve(
        &|n| (
            0.5,
            if n == "top" {
                Boundary::Temperature(400.0)
            } else {
                Boundary::Adiabatic
            }
        ),
        None
    )
    .is_ok());
    // a flux larger than the surface can absorb
    let e = err(solve(
        &|n| {
            (
                0.5,
                if n == "top" {
                    Boundary::HeatFlux(-1e6)
                } else {
                    Boundary::Temperature(300.0)
                },
            )
        },
        None,
    ));
    assert!(e.contains("cannot absorb") && e.contains("`top`"), "{e}");
}

#[test]
fn an_open_set_of_surfaces_without_an_ambient_is_refused() {
    let (_, vf) = view_factors(PLATES, None);
    let e = ThermalProblem::from_view_factors(&vf, &[0.5, 0.5], &[Boundary::Temperature(300.0); 2], None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("do not form a closed enclosure") && e.contains("ambient"),
        "{e}"
    );
}

/// A scene with a thermal model: a ball at 600 K (ε 0.8) in a box room at 26.85 °C (ε 0.5).
pub(crate) const ROOM: &str = r#"
[camera]
eye = [0, 0, 0.9]
look_at = [0, 0, 0]
fov = 60
resolution = [8, 8]

[materials]
wall = { reflectance = 0.5, emissivity = 0.5 }
hot = { reflectance = 0.2, emissivity = 0.8 }

[[objects]]
name = "room"
type = "box"
material = "wall"
min = [-1, -1, -1]
max = [1, 1, 1]
inward = true
temperature_c = 26.85

[[objects]]
name = "ball"
type = "sphere"
material = "hot"
radius = 0.3
icosphere = true
segments = 1
temperature = 600
"#;

fn scene_problem(text: &str) -> radiosity::Result<ThermalProblem> {
    let scene = radiosity::scene::parse_str(text, "room.toml", None)?;
    // the default 256 rays per pair: 16 miss the ball between opposite walls (rows 1.037)
    let (p, _) = radiosity::pipeline::thermal_problem(&scene, &ViewFactorOptions::default(), &Silent)?;
    Ok(p)
}

#[test]
fn a_scene_gives_each_object_its_material_emissivity_and_boundary() {
    let p = scene_problem(ROOM).unwrap();
    let s = p.solve().unwrap();
    let g = s.groups(&p);
    assert_eq!(g.iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["room", "ball"]);
    assert!((g[0].temperature - 300.0).abs() < 1e-12 && g[1].temperature == 600.0);
    assert!((g[0].emissivity - 0.5).abs() < 1e-15 && (g[1].emissivity - 0.8).abs() < 1e-15);
    // the ball (convex, F = 1 to the room) against the two-surface enclosure
    let expected = two_surface(600.0, 300.0, 0.8, 0.5, g[1].area / g[0].area);
    println!(
        "ball in a room: q {} ({expected}), balance {:.1e}",
        g[1].flux, s.balance
    );
    assert!(relative(g[1].flux, expected) < 5e-3, "{} vs {expected}", g[1].flux);
    assert!(relative(g[0].heat, -g[1].heat) < 1e-9 && s.balance < 1e-9);
}

#[test]
fn thermal_keys_are_checked_where_they_are_written() {
    // the error's line, and the line of the replacement's last line
    let bad = |from: &str, to: &str| {
        let text = ROOM.replacen(from, to, 1);
        let e = radiosity::scene::parse_str(&text, "room.toml", None).unwrap_err();
        let last = to.lines().last().unwrap();
        let at = text.lines().position(|l| l.contains(last)).map_or(0, |k| k + 1);
        (e.line == at, e.to_string())
    };
    let (line, e) = bad("emissivity = 0.8", "emissivity = 1.5");
    assert!(
        e.contains("emissivity 1.5 of material `hot` is outside (0, 1]") && line,
        "{e}"
    );
    let (_, e) = bad("emissivity = 0.5", "emissivity = 0");
    assert!(e.contains("emissivity 0 of material `wall`"), "{e}");
    let (line, e) = bad("temperature = 600", "temperature = -4");
    assert!(
        e.contains("temperature -4 K of object `ball` is below absolute zero") && line,
        "{e}"
    );
    let (_, e) = bad("temperature_c = 26.85", "temperature_c = -300");
    assert!(
        e.contains("temperature -300 °C of object `room` is below absolute zero"),
        "{e}"
    );
    let (line, e) = bad("temperature = 600", "temperature = 600\nheat_flux = 20");
    assert!(
        e.contains("object `ball` gives two boundary conditions, `temperature` and `heat_flux`") && line,
        "{e}"
    );
    assert!(e.contains("hint: an object has one boundary condition"), "{e}");
    let (_, e) = bad("temperature_c = 26.85", "temperature_c = 26.85\nadiabatic = true");
    assert!(e.contains("`temperature_c` and `adiabatic`"), "{e}");
    // `adiabatic = false` is no condition
    assert!(radiosity::scene::parse_str(
        &ROOM.replacen("temperature = 600", "temperature = 600\nadiabatic = false", 1),
        "r",
        None
    )
    .is_ok());
    let (_, e) = bad(
        "[[objects]]\nname = \"room\"",
        "[thermal]\nambient_temperature = 1\nambient_temperature_c = 2\n[[objects]]\nname = \"room\"",
    );
    assert!(
        e.contains("gives both `ambient_temperature` and `ambient_temperature_c`"),
        "{e}"
    );
    let (_, e) = bad(
        "[[objects]]\nname = \"room\"",
        "[thermal]\nambient_temperature = -1\n[[objects]]\nname = \"room\"",
    );
    assert!(
        e.contains("temperature -1 K of the ambient is below absolute zero"),
        "{e}"
    );
    let csg = "[[objects]]\nname = \"part\"\ntype = \"csg\"\nmaterial = \"hot\"\noperation = \"union\"\nobjects = [{ type = \"box\", min = [0, 0, 0], max = [0.1, 0.1, 0.1], heat_flux = 3 }]\n";
    let e = radiosity::scene::parse_str(&format!("{ROOM}{csg}"), "r", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("an operand of csg `part` gives `heat_flux`"), "{e}");
}

#[test]
fn an_incomplete_thermal_model_is_refused_before_any_work() {
    let err = |text: String| scene_problem(&text).unwrap_err().to_string();
    let e = err(ROOM.replacen("temperature = 600\n", "", 1));
    assert!(
        e.contains("`ball` (objects[1]) has no thermal boundary condition")
            && e.contains("hint: give every object one"),
        "{e}"
    );
    let e = err(ROOM.replacen(", emissivity = 0.8", "", 1));
    assert!(e.contains("material `hot` of object `ball` has no emissivity"), "{e}");
    let e = err(ROOM.replacen("temperature = 600", "heat_flux = 100", 1).replacen(
        "temperature_c = 26.85",
        "adiabatic = true",
        1,
    ));
    assert!(
        e.contains("no object has a fixed temperature and the scene has no ambient"),
        "{e}"
    );
    // with an ambient but a closed room, the loose set is found in the factors
    let open = ROOM
        .replacen("temperature = 600", "heat_flux = 100", 1)
        .replacen("temperature_c = 26.85", "adiabatic = true", 1)
        .replacen(
            "[[objects]]\nname = \"room\"",
            "[thermal]\nambient_temperature = 280\n[[objects]]\nname = \"room\"",
            1,
        );
    let e = scene_problem(&open).unwrap().solve().unwrap_err().to_string();
    assert!(
        e.contains("the temperatures of `room`, `ball` are not determined")
            && e.contains("within the view factors' error"),
        "{e}"
    );
}
