//! Photometric files and luminaires with known answers: the luminous flux integrated from files
//! written from known distributions (isotropic 4πI₀, Lambertian πI₀, cosⁿ 2πI₀/(n + 1)) in
//! every symmetry of IES LM-63 and EULUMDAT, the flux each file states, the CIE 171:2006 test
//! case 1 (a point source over a plane, E = I cos³θ / h²) through the first shot onto the
//! elements, the flux a closed room receives, and the bad inputs each with its line.
//! docs/validation-photometry.md lists what these verify.

use radiosity::photometry::{ies, ldt, Photometry, System};
use radiosity::pipeline;
use radiosity::progress::Silent;
use radiosity::scene;
use radiosity::testing::photometry::{angles, ies_text, ldt_text, Distribution};
use std::f64::consts::PI;

const DISTRIBUTIONS: [Distribution; 5] = [
    Distribution::Isotropic,
    Distribution::Lambertian,
    Distribution::CosPower(2),
    Distribution::CosPower(5),
    Distribution::CosPower(20),
];

pub(crate) fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

/// The horizontal-angle sets of every IES type C symmetry.
fn ies_symmetries() -> Vec<(&'static str, Vec<f64>)> {
    vec![
        ("rotational (0°)", vec![0.0]),
        ("quadrant (0°–90°)", angles(0.0, 90.0, 22.5)),
        ("bilateral (0°–180°)", angles(0.0, 180.0, 30.0)),
        ("bilateral (90°–270°)", angles(90.0, 270.0, 45.0)),
        ("none (0°–360°)", angles(0.0, 360.0, 15.0)),
    ]
}

#[test]
fn ies_files_of_known_distributions_integrate_to_their_flux_in_every_symmetry() {
    let i0 = 1000.0;
    for header in ["IESNA:LM-63-1995", "IESNA:LM-63-2002", "IES:LM-63-2019", ""] {
        for d in DISTRIBUTIONS {
            for (name, horizontal) in ies_symmetries() {
                let exact = d.flux(i0);
                let text = ies_text(header, 1, exact, 2.0, &angles(0.0, 180.0, 1.0), &horizontal, |_, v| {
                    d.at(v, i0)
                });
                let p = ies::parse(&text).unwrap_or_else(|e| panic!("{header} {d:?} {name}: {e}"));
                assert_eq!(p.system, System::C);
                assert!(
                    close(p.flux(), exact, 1e-3),
                    "{header} {d:?} {name}: {} vs {exact}",
                    p.flux()
                );
                // the stated flux (lamps × lumens) is the integral's, for these bare lamps
                assert!(close(p.flux(), p.stated_flux.unwrap(), 1e-3), "{d:?} {name}");
                // the multiplier was applied: the peak is I0
                assert!(close(p.peak(), i0, 1e-12), "{d:?} {name}: peak {}", p.peak());
            }
        }
    }
}

#[test]
fn a_lower_hemisphere_table_is_zero_above_its_last_angle() {
    let d = Distribution::CosPower(3);
    let text = ies_text(
        "IESNA:LM-63-2002",
        1,
        -1.0,
        1.0,
        &angles(0.0, 90.0, 0.5),
        &[0.0],
        |_, v| d.at(v, 500.0),
    );
    let p = ies::parse(&text).unwrap();
    assert!(close(p.flux(), d.flux(500.0), 1e-3));
    assert_eq!(p.stated_flux, None, "absolute photometry states no flux");
    assert_eq!(p.intensity(0.0, 120.0), 0.0);
}

/// Asymmetric in C, each symmetric as its file says: the mirrored planes carry the values.
#[test]
fn symmetric_files_expand_to_the_planes_they_imply() {
    let gammas = angles(0.0, 180.0, 5.0);
    type Shape = fn(f64) -> f64;
    let lambert = |c: f64, g: f64, shape: Shape| 100.0 * shape(c) * g.to_radians().cos().max(0.0);
    let cases: [(u32, Shape); 3] = [
        (2, |c| 1.0 + 0.5 * c.to_radians().cos()),         // about C0–C180
        (3, |c| 1.0 + 0.5 * c.to_radians().sin()),         // about C90–C270
        (4, |c| 1.0 + 0.5 * (2.0 * c.to_radians()).cos()), // both
    ];
    for (isym, shape) in cases {
        let text = ldt_text(isym, 72, &gammas, 1000.0, 100.0, |c, g| lambert(c, g, shape));
        let p = ldt::parse(&text).unwrap_or_else(|e| panic!("Isym {isym}: {e}"));
        assert_eq!(p.planes.len(), 72, "Isym {isym}");
        for c in [0.0, 35.0, 95.0, 200.0, 275.0, 340.0] {
            let want = lambert(c, 30.0, shape);
            // 5° planes: linear interpolation of the shape's cosine within 0.2%
            assert!(
                close(p.intensity(c, 30.0), want, 2e-3),
                "Isym {isym} C {c}: {} vs {want}",
                p.intensity(c, 30.0)
            );
        }
        // the C-dependent part integrates to zero over the circle: Φ = π I0 (cd/klm × 1000 lm / 1000)
        assert!(close(p.flux(), PI * 100.0, 1e-3), "Isym {isym}: {}", p.flux());
    }
    // the same file with IES bilateral symmetry (0°–180°) and its mirror
    let shape = cases[0].1;
    let text = ies_text(
        "IESNA:LM-63-2002",
        1,
        -1.0,
        1.0,
        &gammas,
        &angles(0.0, 180.0, 5.0),
        |h, v| lambert(h, v, shape),
    );
    let p = ies::parse(&text).unwrap();
    assert!(close(p.intensity(290.0, 30.0), lambert(70.0, 30.0, shape), 1e-9));
}

#[test]
fn eulumdat_files_of_known_distributions_integrate_to_their_stated_flux() {
    let (lamp, lorl) = (2000.0, 80.0);
    let stated = lamp * lorl / 100.0;
    for d in DISTRIBUTIONS {
        // cd/klm such that the luminaire gives LORL × the lamp flux
        let i0 = 1000.0 * stated / d.flux(lamp);
        for isym in 0..=4 {
            let text = ldt_text(isym, 24, &angles(0.0, 180.0, 1.0), lamp, lorl, |_, g| d.at(g, i0));
            let p = ldt::parse(&text).unwrap_or_else(|e| panic!("{d:?} Isym {isym}: {e}"));
            assert!(close(p.stated_flux.unwrap(), stated, 1e-12));
            assert!(
                close(p.flux(), stated, 1e-3),
                "{d:?} Isym {isym}: {} vs {stated}",
                p.flux()
            );
        }
    }
}

/// Type B (floodlights): I = I0 cos(angle from the aim) over the front half is Lambertian about
/// the aim, Φ = π I0; horizontal angles 0°–90° are mirrored.
#[test]
fn type_b_files_integrate_and_face_their_aim() {
    let i0 = 300.0;
    let f = |h: f64, v: f64| i0 * (h.to_radians().cos() * v.to_radians().cos()).max(0.0);
    for horizontal in [angles(-90.0, 90.0, 1.0), angles(0.0, 90.0, 1.0)] {
        let text = ies_text(
            "IESNA:LM-63-2002",
            2,
            -1.0,
            1.0,
            &angles(-90.0, 90.0, 1.0),
            &horizontal,
            f,
        );
        let p = ies::parse(&text).unwrap();
        assert_eq!(p.system, System::B);
        assert!(close(p.flux(), PI * i0, 1e-3), "{}", p.flux());
        assert!(close(p.intensity_towards(glam::DVec3::new(0.0, 0.0, -1.0)), i0, 1e-12));
        let d = glam::DVec3::new(0.3, -0.4, -0.8).normalize();
        assert!(close(
            p.intensity_towards(d),
            i0 * 0.8 / 0.3f64.hypot(0.4).hypot(0.8),
            1e-3
        ));
    }
}

/// A floor 10 m × 10 m, a luminaire `h` above its centre aimed down, and an optional block.
pub(crate) fn plane_scene(dir: &std::path::Path, file: &str, h: f64, extra: &str) -> scene::Scene {
    let text = format!(
        r#"
unit = "m"
[camera]
eye = [0, 8, 8]
look_at = [0, 0, 0]
fov = 50
resolution = [16, 16]
[materials]
floor = {{ reflectance = 0.5 }}
[meshing]
element_size = 0.5
[solver]
method = "gauss-seidel"
[[objects]]
name = "floor"
type = "polygon"
material = "floor"
vertices = [[-5, 0, 5], [5, 0, 5], [5, 0, -5], [-5, 0, -5]]
{extra}
[[luminaires]]
name = "down"
file = "{file}"
position = [0, {h}, 0]
aim = [0, -1, 0]
"#
    );
    scene::parse_str(&text, "plane.toml", Some(dir)).unwrap_or_else(|e| panic!("{e}"))
}

/// An IES file (LM-63-2002, absolute photometry) of a rotationally symmetric distribution
/// `f(γ)`, γ every `step` degrees.
pub(crate) fn rotational_ies(step: f64, f: impl Fn(f64) -> f64) -> String {
    ies_text(
        "IESNA:LM-63-2002",
        1,
        -1.0,
        1.0,
        &angles(0.0, 180.0, step),
        &[0.0],
        |_, v| f(v),
    )
}

pub(crate) fn write(dir: &std::path::Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// CIE 171:2006, test case 1 (a point source over a plane): E = I(θ) cos³θ / h² at ten points
/// A–J on the floor (our own layout along a diagonal and an axis, not the standard's
/// coordinates), within 0.1%; and each element's first-shot irradiance against its analytic
/// mean over the element (a 40 × 40 midpoint rule of the same formula), within 0.1%.
#[test]
fn cie_171_test_case_1_point_source_over_a_plane() {
    let dir = tempfile::tempdir().unwrap();
    let h = 3.0;
    for (d, i0) in [(Distribution::Isotropic, 1000.0), (Distribution::CosPower(2), 2500.0)] {
        let text = rotational_ies(0.5, |v| d.at(v, i0));
        write(dir.path(), "source.ies", &text);
        let s = plane_scene(dir.path(), "source.ies", h, "");
        let lum = &s.photometric.luminaires[0];
        let exact = |x: f64, z: f64| {
            let cos = h / (x * x + h * h + z * z).sqrt();
            d.at(cos.acos().to_degrees(), i0) * cos.powi(3) / (h * h)
        };
        let points = [
            (0.0, 0.0),
            (0.5, 0.0),
            (1.0, 0.0),
            (2.0, 0.0),
            (4.0, 0.0),
            (1.0, 1.0),
            (2.0, 2.0),
            (3.0, 3.0),
            (4.5, 4.5),
            (0.0, -3.0),
        ];
        for (k, (x, z)) in points.iter().enumerate() {
            let e = lum.irradiance(glam::DVec3::new(*x, 0.0, *z), glam::DVec3::Y, u32::MAX, None);
            let name = (b'A' + k as u8) as char;
            assert!(
                close(e, exact(*x, *z), 1e-3),
                "{d:?} point {name}: {e} vs {}",
                exact(*x, *z)
            );
        }
        let surfaces = pipeline::surfaces(&s).unwrap();
        let el = pipeline::elements(&s, &surfaces).unwrap();
        assert_eq!(el.first_shot.len(), el.len());
        for i in 0..el.len() {
            let (_, _, mean) = crate::photometry::mean_over_floor_element(&el, i, &exact);
            assert!(
                close(el.first_shot[i], mean, 1e-3),
                "{d:?} element {i}: {} vs {mean}",
                el.first_shot[i]
            );
        }
        // the lone floor sees nothing: its solved radiosity is ρE exactly
        let solved = pipeline::solve_scene(&s, &Silent).unwrap();
        for i in 0..solved.elements.len() {
            let want = 0.5 * solved.elements.first_shot[i];
            assert!(close(solved.solution.radiosity[i], want, 1e-9), "element {i}");
        }
    }
}

#[test]
fn a_block_between_the_luminaire_and_the_floor_casts_a_shadow() {
    let dir = tempfile::tempdir().unwrap();
    let text = rotational_ies(5.0, |_| 100.0);
    write(dir.path(), "iso.ies", &text);
    let block = r#"
[[objects]]
name = "shade"
type = "box"
material = "floor"
min = [-1, 1.5, -1]
max = [1, 1.6, 1]
"#;
    let s = plane_scene(dir.path(), "iso.ies", 3.0, block);
    let surfaces = pipeline::surfaces(&s).unwrap();
    let el = pipeline::elements(&s, &surfaces).unwrap();
    let at = |x: f64, z: f64| {
        (0..el.len())
            .find(|&i| {
                el.normal[i].y > 0.9
                    && el.centroid[i].y.abs() < 1e-9
                    && (el.centroid[i].x - x).abs() < 0.26
                    && (el.centroid[i].z - z).abs() < 0.26
            })
            .map(|i| el.first_shot[i])
            .unwrap()
    };
    assert_eq!(at(0.25, 0.25), 0.0, "under the block");
    assert!(at(4.25, 4.25) > 0.0, "beyond its shadow");
}

/// Every lumen of a luminaire inside a closed room lands on the room: Σ E A = Φ (areas in m²,
/// so the unit counts), within 0.1%.
#[test]
fn a_closed_room_receives_the_luminaires_whole_flux_in_any_unit() {
    let dir = tempfile::tempdir().unwrap();
    let d = Distribution::CosPower(1);
    let i0 = 800.0;
    // cd per 1000 lm of a 4000 lm lamp: I = 4 × the value
    let text = crate::photometry::cosine_lamp_ldt(i0);
    write(dir.path(), "lamp.ldt", &text);
    for (unit, k) in [("m", 1.0), ("mm", 1000.0), ("ft", 1.0 / 0.3048)] {
        // the emitter scene's 6 m room, its panel dark, with the luminaire below the panel
        let scene_text = emitter_scene(unit, k, "emission = 0", false)
            + &format!(
                "[[luminaires]]\nfile = \"lamp.ldt\"\nposition = [0.3, {y}, -0.2]\naim = [0.2, -1, 0.1]\n\
                 rotation = 30\nflux_scale = 0.8\n",
                y = 2.0 * k
            );
        let s = scene::parse_str(&scene_text, "room.toml", Some(dir.path())).unwrap_or_else(|e| panic!("{e}"));
        let surfaces = pipeline::surfaces(&s).unwrap();
        let el = pipeline::elements(&s, &surfaces).unwrap();
        let m2 = (1.0 / k) * (1.0 / k);
        let received: f64 = (0..el.len()).map(|i| el.first_shot[i] * el.area[i] * m2).sum();
        let flux = 0.8 * d.flux(i0);
        assert!(close(s.photometric.luminaires[0].flux(), flux, 1e-3));
        assert!(close(received, flux, 1e-3), "unit {unit}: {received} lm of {flux}");
    }
}

fn ies_error(text: &str) -> String {
    ies::parse(text).unwrap_err().to_string()
}

#[test]
fn bad_ies_files_are_refused_with_their_line() {
    let good = ies_text(
        "IESNA:LM-63-2002",
        1,
        1000.0,
        1.0,
        &[0.0, 45.0, 90.0],
        &[0.0],
        |_, _| 10.0,
    );
    assert!(ies::parse(&good).is_ok());
    let lines: Vec<&str> = good.lines().collect();
    // truncated: the last line cut off
    let truncated = lines[..lines.len() - 1].join("\n");
    let e = ies_error(&truncated);
    assert!(e.contains("counts disagree") && e.contains("line "), "{e}");
    // missing TILT
    let e = ies_error(&good.replace("TILT=NONE\n", ""));
    assert!(e.contains("TILT") && e.starts_with("line "), "{e}");
    // TILT=INCLUDE
    let e = ies_error(&good.replace("TILT=NONE", "TILT=INCLUDE"));
    assert!(e.contains("line 4:") && e.contains("not supported"), "{e}");
    // negative candela on the last line
    let neg = good.replace("10 10 10\n", "10 -10 10\n");
    let e = ies_error(&neg);
    assert!(
        e.contains(&format!("line {}:", lines.len())) && e.contains("negative candela"),
        "{e}"
    );
    // unknown units (the line after TILT: `1 1000 1 3 1 1 2 0 0 0`)
    let e = ies_error(&good.replace(" 1 2 0 0 0", " 1 7 0 0 0"));
    assert!(e.contains("line 5:") && e.contains("unknown units"), "{e}");
    // type A
    let e = ies_error(&good.replace(" 1 2 0 0 0", " 3 2 0 0 0"));
    assert!(e.contains("type A"), "{e}");
    // a count that disagrees (4 vertical angles declared, 3 given)
    let e = ies_error(&good.replace("1 1000 1 3 1", "1 1000 1 4 1"));
    assert!(e.contains("counts disagree"), "{e}");
    // a word among the numbers
    let e = ies_error(&good.replace("0 45 90", "0 4x5 90"));
    assert!(e.contains("`4x5` is not a number"), "{e}");
}

#[test]
fn bad_eulumdat_files_are_refused_with_their_line() {
    let good = ldt_text(1, 1, &[0.0, 45.0, 90.0], 1000.0, 80.0, |_, _| 100.0);
    assert!(ldt::parse(&good).is_ok());
    let lines: Vec<&str> = good.lines().collect();
    let e = ldt::parse(&lines[..20].join("\n")).unwrap_err().to_string();
    assert!(e.contains("truncated") && e.contains("line 20"), "{e}");
    let e = ldt::parse(&lines[..lines.len() - 1].join("\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("counts disagree"), "{e}");
    let mut neg = lines.clone();
    let last = neg.len() - 1;
    neg[last] = "-5";
    let e = ldt::parse(&neg.join("\n")).unwrap_err().to_string();
    assert!(
        e.contains(&format!("line {}:", lines.len())) && e.contains("negative intensity"),
        "{e}"
    );
    let mut sym = lines.clone();
    sym[2] = "7";
    let e = ldt::parse(&sym.join("\n")).unwrap_err().to_string();
    assert!(e.starts_with("line 3:") && e.contains("Isym"), "{e}");
}

#[test]
fn scene_luminaire_errors_name_the_scene_line_and_the_files_line() {
    let dir = tempfile::tempdir().unwrap();
    let base = |file: &str, aim: &str| {
        format!(
            "[camera]\neye = [0, 1, 5]\nlook_at = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n\
             [[luminaires]]\nfile = \"{file}\"\nposition = [0, 2, 0]\naim = {aim}\n"
        )
    };
    let parse = |t: &str| scene::parse_str(t, "s.toml", Some(dir.path())).unwrap_err();
    let e = parse(&base("ok.ies", "[0, 0, 0]"));
    // the file is read before the aim is checked: give it a file
    assert!(e.message.contains("cannot read photometric file"), "{}", e.message);
    write(
        dir.path(),
        "ok.ies",
        &ies_text("", 1, -1.0, 1.0, &[0.0, 90.0], &[0.0], |_, _| 1.0),
    );
    let e = parse(&base("ok.ies", "[0, 0, 0]"));
    assert!(
        e.message.contains("aimed at a zero vector") && e.line == 9,
        "{}:{}",
        e.line,
        e.message
    );
    write(
        dir.path(),
        "bad.ies",
        "IESNA:LM-63-2002\n[TEST] x\nTILT=NONE\n1 -1 1 2 1 1 9 0 0 0\n1 1 1\n0 90\n0\n1 1\n",
    );
    let e = parse(&base("bad.ies", "[0, -1, 0]"));
    assert!(
        e.line == 7 && e.message.contains("bad.ies") && e.message.contains("line 4: unknown units"),
        "{}:{}",
        e.line,
        e.message
    );
    assert!(e.hint.unwrap().contains("feet"));
    let e = parse(&base("lamp.txt", "[0, -1, 0]"));
    assert!(e.message.contains("neither .ies nor .ldt"), "{}", e.message);
}

/// The table model itself: bilinear between angles, periodic in C.
#[test]
fn intensity_is_bilinear_and_periodic_in_c() {
    let p = Photometry::new(
        System::C,
        vec![0.0, 90.0, 180.0, 270.0],
        vec![0.0, 90.0],
        vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0],
        None,
        radiosity::photometry::opening::Opening::Point,
    )
    .unwrap();
    assert_eq!(p.intensity(45.0, 45.0), 0.5 * (5.0 + 25.0));
    // between 270° and 360° = 0°
    assert_eq!(p.intensity(315.0, 0.0), 0.5 * (60.0 + 0.0));
    assert_eq!(p.intensity(-45.0, 0.0), 30.0);
}

/// The head of a scene in `unit` with a 6 × 6 inward room (scaled by `k` units per metre) and
/// the materials `lamp` (the given keys) and `wall`; objects follow.
pub(crate) fn emitter_scene(unit: &str, k: f64, lamp: &str, two_sided: bool) -> String {
    format!(
        r#"
unit = "{unit}"
[camera]
eye = [0, {e}, 0]
look_at = [1, {e}, 0]
fov = 50
resolution = [8, 8]
[materials]
wall = {{ reflectance = 0.5 }}
lamp = {{ reflectance = 0.5, two_sided = {two_sided}, {lamp} }}
[meshing]
element_size = {size}
[[objects]]
name = "room"
type = "box"
material = "wall"
min = [{lo}, 0, {lo}]
max = [{hi}, {hi}, {hi}]
inward = true
[[objects]]
name = "panel"
type = "polygon"
material = "lamp"
vertices = [[{a}, {y}, {a}], [{b}, {y}, {a}], [{b}, {y}, {b}], [{a}, {y}, {b}]]
transform = {{ scale = [2, 1, 1] }}
"#,
        e = 1.0 * k,
        size = 0.5 * k,
        lo = -3.0 * k,
        hi = 3.0 * k,
        a = -0.25 * k,
        b = 0.25 * k,
        y = 2.5 * k,
    )
}

/// Σ over the elements of Y(E) · A in lm (areas in m²).
fn emitted_lumens(s: &scene::Scene, metres: f64) -> f64 {
    let surfaces = pipeline::surfaces(s).unwrap();
    let el = pipeline::elements(s, &surfaces).unwrap();
    (0..el.len())
        .map(|i| {
            radiosity::photometry::luminance_y(&el.emission[i * el.bands..(i + 1) * el.bands])
                * el.area[i]
                * metres
                * metres
        })
        .sum()
}

/// A white emitter of 1,000 lm puts 1,000 lm into the scene, in any unit, one- or two-sided,
/// white or coloured (its Y is the flux); a luminance L gives the exitance πL.
#[test]
fn an_emitter_of_1000_lm_puts_1000_lm_into_the_scene() {
    for (unit, k) in [("m", 1.0), ("mm", 1000.0), ("in", 1.0 / 0.0254)] {
        for two_sided in [false, true] {
            for lamp in ["luminous_flux = 1000", "luminous_flux = 1000, color = [1, 0.8, 0.5]"] {
                let text = emitter_scene(unit, k, lamp, two_sided);
                let s = scene::parse_str(&text, "lamp.toml", None).unwrap_or_else(|e| panic!("{e}"));
                let lm = emitted_lumens(&s, 1.0 / k);
                assert!(close(lm, 1000.0, 1e-9), "{unit} {two_sided} {lamp}: {lm} lm");
            }
        }
    }
    let s = scene::parse_str(&emitter_scene("m", 1.0, "luminance = 1000", false), "l.toml", None).unwrap();
    let lamp = s.materials.iter().find(|m| m.name == "lamp").unwrap();
    assert!(
        lamp.emission.iter().all(|e| close(*e, PI * 1000.0, 1e-12)),
        "{:?}",
        lamp.emission
    );
    let s = scene::parse_str(
        &emitter_scene("m", 1.0, "luminance = 1000, color = [1, 0.5, 0.25]", false),
        "l.toml",
        None,
    )
    .unwrap();
    let lamp = s.materials.iter().find(|m| m.name == "lamp").unwrap();
    assert!(close(
        radiosity::photometry::luminance_y(&lamp.emission),
        PI * 1000.0,
        1e-12
    ));
    // the panel is 1 m × 0.5 m (scaled by 2 in x): 1000 lm over 0.5 m² is 2000 lm/m²
    let s = scene::parse_str(&emitter_scene("m", 1.0, "luminous_flux = 1000", false), "l.toml", None).unwrap();
    let lamp = s.materials.iter().find(|m| m.name == "lamp").unwrap();
    assert!(close(lamp.emission[0], 2000.0, 1e-12), "{:?}", lamp.emission);
}

#[test]
fn photometric_emitter_errors_are_located() {
    let err = |lamp: &str| scene::parse_str(&emitter_scene("m", 1.0, lamp, false), "l.toml", None).unwrap_err();
    let e = err("luminance = 10, emission = 3");
    assert!(
        e.message.contains("gives both `emission` and `luminance`"),
        "{}",
        e.message
    );
    let e = err("color = [1, 1, 1]");
    assert!(
        e.message.contains("neither `luminance` nor `luminous_flux`") && e.line == 10,
        "{}:{}",
        e.line,
        e.message
    );
    let e = err("luminous_flux = 100, color = [0, 0, 0]");
    assert!(e.message.contains("Y = 0"), "{}", e.message);
    let e = err("luminance = -4");
    assert!(
        e.message.contains("`luminance` of material `lamp` is -4"),
        "{}",
        e.message
    );
    let unused = emitter_scene("m", 1.0, "reflectance = 0.1", false).replace(
        "[meshing]",
        "spare = { reflectance = 0.5, luminous_flux = 10 }\n[meshing]",
    );
    let unused = unused.replacen(
        "lamp = { reflectance = 0.5, two_sided = false, reflectance = 0.1 }",
        "lamp = { reflectance = 0.1 }",
        1,
    );
    let e = scene::parse_str(&unused, "l.toml", None).unwrap_err();
    assert!(e.message.contains("no object uses material `spare`"), "{}", e.message);
    let sphere = emitter_scene("m", 1.0, "luminous_flux = 10", false)
        + "[[objects]]\nname = \"bulb\"\ntype = \"sphere\"\nmaterial = \"lamp\"\nradius = 0.1\n";
    let e = scene::parse_str(&sphere, "l.toml", None).unwrap_err();
    assert!(
        e.message.contains("object `bulb` is a generated shape"),
        "{}",
        e.message
    );
}

/// CIE 171:2006's interreflection case in its exact form: in a closed room of one reflectance
/// ρ, the light reflected again and again sums to ρΦ/(1 − ρ), so the area-weighted mean of the
/// indirect illuminance F B is ρΦ / (A (1 − ρ)) whatever the room's shape (for the integrating
/// sphere it is the same at every point). Within 1%, by Gauss–Seidel over the dense matrix and
/// by hierarchical radiosity (its leaves' first shot and radiosity).
#[test]
fn interreflections_in_a_closed_room_of_one_reflectance() {
    let dir = tempfile::tempdir().unwrap();
    let d = Distribution::Isotropic;
    let text = rotational_ies(5.0, |v| d.at(v, 100.0));
    write(dir.path(), "iso.ies", &text);
    // the 6 m room and its panel, two-sided: every surface reflects 0.5 on every side
    let scene_text = emitter_scene("m", 1.0, "emission = 0", true)
        + "[[luminaires]]\nfile = \"iso.ies\"\nposition = [0.3, 1.5, -0.2]\n";
    let mut s = scene::parse_str(&scene_text, "room.toml", Some(dir.path())).unwrap();
    s.solver.tolerance = 1e-10;
    for method in [scene::SolverMethod::GaussSeidel, scene::SolverMethod::Hierarchical] {
        s.solver.method = method;
        let solved = pipeline::solve_scene(&s, &Silent).unwrap();
        let (el, b) = (&solved.elements, &solved.solution.radiosity);
        assert_eq!(el.first_shot.len(), el.len(), "{method:?}");
        let rho = 0.5;
        // F B = B / ρ − E_direct for every element (nothing emits by itself)
        let area: f64 = el.area.iter().sum();
        let indirect: f64 = (0..el.len())
            .map(|i| el.area[i] * (b[i] / rho - el.first_shot[i]))
            .sum::<f64>()
            / area;
        let direct: f64 = (0..el.len()).map(|i| el.area[i] * el.first_shot[i]).sum();
        let phi = d.flux(100.0);
        assert!(close(direct, phi, 1e-3), "{method:?}: {direct} lm of {phi}");
        let want = rho * phi / (area * (1.0 - rho));
        assert!(close(indirect, want, 1e-2), "{method:?}: {indirect} lx vs {want}");
    }
}

/// The image's direct light takes the luminaire's distribution: rendered `direct` or `gather`
/// (per pixel) the lone floor's mean pixel is ρE/π averaged over the view (within 0.2%);
/// `interpolate` (from the elements' radiosity) within 5%.
#[test]
fn the_direct_mode_lights_pixels_by_the_luminaires_distribution() {
    let dir = tempfile::tempdir().unwrap();
    let d = Distribution::CosPower(2);
    let text = rotational_ies(1.0, |v| d.at(v, 900.0));
    write(dir.path(), "spot.ies", &text);
    let mut s = plane_scene(dir.path(), "spot.ies", 3.0, "");
    s.camera = scene::Camera {
        eye: glam::DVec3::new(0.0, 6.0, 0.0),
        look_at: glam::DVec3::ZERO,
        up: glam::DVec3::new(0.0, 0.0, -1.0),
        fov_y_deg: 30.0,
        width: 24,
        height: 24,
    };
    let mut means = Vec::new();
    for mode in [
        scene::RenderMode::Direct,
        scene::RenderMode::Interpolate,
        scene::RenderMode::Gather,
    ] {
        s.render.mode = mode;
        let mut solved = pipeline::solve_scene(&s, &Silent).unwrap();
        let image = pipeline::render_solved(&s, &mut solved, &Silent).unwrap();
        means.push(image.rgb.iter().map(|v| *v as f64).sum::<f64>() / image.rgb.len() as f64);
    }
    // the analytic mean: ρ E / π over the floor the 30° square view sees from 6 m (the spot and
    // the view are symmetric, so the image's orientation does not matter), 8 × 8 rays a pixel
    let (n, tan) = (24 * 8, (15.0f64).to_radians().tan());
    let mut want = 0.0;
    for a in 0..n {
        for b in 0..n {
            let u = (2.0 * (a as f64 + 0.5) / n as f64 - 1.0) * tan;
            let v = (2.0 * (b as f64 + 0.5) / n as f64 - 1.0) * tan;
            let (x, z) = (6.0 * u, 6.0 * v);
            let cos = 3.0 / (x * x + z * z + 9.0).sqrt();
            want += 0.5 * d.at(cos.acos().to_degrees(), 900.0) * cos.powi(3) / 9.0 / PI / (n * n) as f64;
        }
    }
    assert!(close(means[0], want, 2e-3), "direct {} vs {want}", means[0]);
    // the final gather takes the same direct light (a lone floor gathers nothing else)
    assert!(close(means[2], want, 2e-3), "gather {} vs {want}", means[2]);
    // the interpolated element values (0.5 m elements under a narrow spot) are coarser
    assert!(close(means[1], want, 0.05), "interpolate {} vs {want}", means[1]);
}

/// The differential-to-rectangle factors of the closed forms (Howell's catalogue, B-3 and
/// B-4): a point under a corner of a parallel a × b rectangle at distance c, and a point whose
/// plane is perpendicular to an a × b rectangle (a along the planes' common direction, b
/// away from the point's plane) at distance c, in line with a corner.
fn parallel_corner(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

fn perpendicular_corner(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (b / a, c / a);
    let r = (x * x + y * y).sqrt();
    ((1.0 / y).atan() - y / r * (1.0 / r).atan()) / (2.0 * PI)
}

/// CIE 171:2006's area-source cases: a Lambertian rectangle of luminance L (cd/m²) lights a
/// point at E = π L F, F the closed-form factor, on a parallel and on a perpendicular plane;
/// the direct light of the image (`render::direct`) within 0.1%.
#[test]
fn cie_171_lambertian_rectangle_to_parallel_and_perpendicular_planes() {
    use radiosity::render::direct::{DirectLight, Scratch};
    let l = 1000.0;
    for (a, b, c) in [(2.0, 1.5, 0.8), (1.0, 1.0, 2.0), (4.0, 0.5, 1.0)] {
        // parallel: the rectangle at y = c facing down, its corner above the origin;
        // perpendicular: the rectangle in the plane x = c facing −x, over the origin's plane
        let cases = [
            (
                format!("[[0, {c}, 0], [{a}, {c}, 0], [{a}, {c}, {b}], [0, {c}, {b}]]"),
                glam::DVec3::Y,
                parallel_corner(a, b, c),
            ),
            (
                format!("[[{c}, 0, 0], [{c}, 0, {b}], [{c}, {a}, {b}], [{c}, {a}, 0]]"),
                glam::DVec3::Z,
                perpendicular_corner(a, b, c),
            ),
        ];
        for (vertices, normal, f) in cases {
            let text = format!(
                "unit = \"m\"\n[camera]\neye = [0, -5, 0]\nlook_at = [0, 0, 0]\nup = [0, 0, 1]\nfov = 40\nresolution = [8, 8]\n\
                 [materials]\nsource = {{ reflectance = 0, luminance = {l} }}\n\
                 [[objects]]\nname = \"source\"\ntype = \"polygon\"\nmaterial = \"source\"\nvertices = {vertices}\n"
            );
            let s = scene::parse_str(&text, "area.toml", None).unwrap_or_else(|e| panic!("{e}"));
            let surfaces = pipeline::surfaces(&s).unwrap();
            let emission: Vec<Vec<f64>> = surfaces
                .surfaces
                .iter()
                .map(|x| s.materials[x.material].emission.clone())
                .collect();
            let light = DirectLight::new(&surfaces, &emission);
            let e = light.irradiance(glam::DVec3::ZERO, normal, u32::MAX, u32::MAX, &mut Scratch::default())[0];
            let want = PI * l * f;
            assert!(
                close(e, want, 1e-3),
                "{a} × {b} at {c}, normal {normal}: {e} vs {want} lx"
            );
        }
    }
}

/// The mean of `exact(x, z)` over element `i` of a horizontal floor (its x–z bounding box, 40 × 40
/// midpoints), with that box.
pub(crate) fn mean_over_floor_element(
    el: &radiosity::mesh::Elements,
    i: usize,
    exact: &dyn Fn(f64, f64) -> f64,
) -> (glam::DVec3, glam::DVec3, f64) {
    let q = el.corners[i].map(|c| el.vertices[c as usize]);
    let (lo, hi) = (
        q.iter().fold(glam::DVec3::INFINITY, |a, b| a.min(*b)),
        q.iter().fold(glam::DVec3::NEG_INFINITY, |a, b| a.max(*b)),
    );
    let m = 40;
    let mut mean = 0.0;
    for a in 0..m {
        for b in 0..m {
            let x = lo.x + (hi.x - lo.x) * (a as f64 + 0.5) / m as f64;
            let z = lo.z + (hi.z - lo.z) * (b as f64 + 0.5) / m as f64;
            mean += exact(x, z) / (m * m) as f64;
        }
    }
    (lo, hi, mean)
}

/// A EULUMDAT file of a cos γ distribution of peak `i0` cd (its one lamp of 4,000 lm, the table
/// per 1,000 lm: I₀/4), rotationally symmetric, every degree.
pub(crate) fn cosine_lamp_ldt(i0: f64) -> String {
    let d = Distribution::CosPower(1);
    ldt_text(
        1,
        1,
        &angles(0.0, 180.0, 1.0),
        4000.0,
        100.0 * d.flux(i0) / 4000.0,
        |_, g| d.at(g, i0 / 4.0),
    )
}
