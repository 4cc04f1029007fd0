//! Obstructed form factors with exact answers, for every method.
//!
//! The scene: a unit cube room (inward faces; floor y = 0, ceiling y = 1) split into two halves
//! by a two-sided opaque partition at x = 0.5 spanning the full height and depth. A point of the
//! floor's left half sees only the left half of the room, whose faces are: the left half of the
//! ceiling, the wall x = 0, the left halves of the front and back walls and the left side of the
//! partition. By symmetry and form-factor algebra (A_floor F = Σ over the two halves A_half F):
//!
//! * F(floor → ceiling)           = F_C11(0.5 × 1, opposed at 1)              = 0.116654
//! * F(floor → left ceiling half) = ½ F_C11(0.5 × 1, opposed at 1)            = 0.058327
//! * F(floor left → ceiling right) = 0
//! * F(floor → wall x = 0)        = ½ F_C14(edge 1, width 0.5, height 1)      = 0.146187
//! * F(floor → partition, both sides) = F_C14(edge 1, width 0.5, height 1)    = 0.292373
//! * F(floor → front wall z = 0)  = F_C14(edge 0.5, width 1, height 1)        = 0.149300
//!
//! and the half room closes: F_C11 + 2 F_C14(1, 0.5, 1) + 2 F_C14(0.5, 1, 1) = 1. Without the
//! partition F(floor → ceiling) would be 0.199825 and F(floor → wall x = 0) 0.200044, so a
//! partition that leaks is caught by a wide margin.
//!
//! The element sizes divide 0.5, so the partition falls on element edges and every element pair
//! is either fully visible or fully hidden: these tests check that the blocking is right, not
//! the statistics of rays across a shadow boundary (for that, see the `visibility` study of
//! examples/formfactor_convergence.rs and docs/validation-formfactors.md).
//!
//! The room, its checks and each method's tolerances are in `radiosity::testing::room`;
//! `cargo run --release -p radiosity --example obstructed_tolerances` prints the measured range
//! of every check over seeds 0–7, which the tolerances are set from.

use radiosity::formfactor::closed_form::parallel_rectangles as howell_c11;
use radiosity::formfactor::closed_form::perpendicular_rectangles as howell_c14;
use radiosity::scene::*;
use radiosity::testing::room::{checks, method_cases, Group};

/// Runs the checks of `groups` for `methods` and panics listing every failure.
fn assert_checks(methods: &[FormFactorMethod], groups: &[Group]) {
    let mut failures = Vec::new();
    for case in method_cases().iter().filter(|c| methods.contains(&c.method)) {
        let mut line = format!("{:?}:", case.method);
        for (group, name, got, want) in checks(case, 0) {
            if !groups.contains(&group) {
                continue;
            }
            let tol = if group == Group::Ceiling {
                case.ceiling
            } else {
                case.walls
            };
            // a hidden pair gets nothing; 1e-5 allows the hemicube's pixel snapping at the seam
            // where the partition meets the ceiling (measured 1.7e-6)
            let (err, ok) = if want == 0.0 {
                (got, got.abs() < 1e-5)
            } else {
                ((got - want) / want, ((got - want) / want).abs() < tol)
            };
            line += &format!(" {name} {err:+.2e};");
            if !ok {
                failures.push(format!("{:?}: {name}: {got} vs {want} ({err:+.3e})", case.method));
            }
        }
        println!("{line}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

const ALL: [FormFactorMethod; 6] = [
    FormFactorMethod::Analytic,
    FormFactorMethod::Exact,
    FormFactorMethod::Hemicube,
    FormFactorMethod::Hemisphere,
    FormFactorMethod::MonteCarlo,
    FormFactorMethod::Differential,
];

#[test]
fn the_closed_forms_close_the_half_room() {
    let sum = howell_c11(0.5, 1.0, 1.0) + 2.0 * howell_c14(1.0, 0.5, 1.0) + 2.0 * howell_c14(0.5, 1.0, 1.0);
    assert!((sum - 1.0).abs() < 1e-12, "{sum}");
    assert!((howell_c11(1.0, 1.0, 1.0) - 0.199_824_895_698_387_38).abs() < 1e-14);
    assert!((howell_c14(1.0, 1.0, 1.0) - 0.200_043_776_075_403_16).abs() < 1e-14);
}

#[test]
fn the_partition_splits_the_floor_to_ceiling_factor_for_every_method() {
    assert_checks(&ALL, &[Group::Ceiling]);
}

#[test]
fn the_partition_halves_the_floor_to_wall_factors_for_every_method() {
    assert_checks(&ALL, &[Group::Walls]);
}

#[test]
fn the_floor_sees_both_sides_of_the_partition_and_closes() {
    assert_checks(
        &[
            FormFactorMethod::Analytic,
            FormFactorMethod::Exact,
            FormFactorMethod::MonteCarlo,
            FormFactorMethod::Differential,
        ],
        &[Group::Partition],
    );
}

/// Regression: the front and back surfaces of a two-sided polygon are coplanar twins, and the
/// first one met (a z-buffer tie in the hemicube, the closest hit in the hemisphere's BVH) could
/// be the twin facing away, which counted for nothing. Measured at seed 0 before the fix:
/// hemicube −87% (left half) and −17% (right half), hemisphere −52% and −48%, and the floor's
/// row summed to 0.85. Now the hemicube keeps only the side facing the eye and the hemisphere
/// resolves a back hit to the twin's element.
#[test]
fn receiver_row_methods_see_both_sides_of_the_partition() {
    assert_checks(
        &[FormFactorMethod::Hemicube, FormFactorMethod::Hemisphere],
        &[Group::Partition],
    );
}

/// Exact visibility (`visibility = "clip"`) where elements straddle the partition's shadow: one
/// element per face (the floor is cut by the partition's foot, the ceiling by its top) and
/// elements of 1/3 (the middle column straddles). Rays are off by up to ±28% (one element) and
/// 0.37% (1/3, 256 rays) there; clipping reaches the unobstructed tables' 1e-4.
#[test]
fn clipped_visibility_is_exact_where_elements_straddle_the_partition() {
    use radiosity::testing::room::{Part, Room, CEILING, FLOOR};
    let c11 = howell_c11(0.5, 1.0, 1.0);
    let side = howell_c14(1.0, 0.5, 1.0);
    let front = howell_c14(0.5, 1.0, 1.0);
    let wall = |n: glam::DVec3| Part::Room(n, None);
    let mut failures = Vec::new();
    for h in [1.0, 1.0 / 3.0] {
        for method in [FormFactorMethod::Analytic, FormFactorMethod::Exact] {
            let t = std::time::Instant::now();
            let room = Room::new(
                h,
                FormFactorSettings {
                    method,
                    visibility: Visibility::Clip,
                    quadrature: 3.0,
                    ..Default::default()
                },
            );
            let cases = [
                ("floor->ceiling", room.factor(FLOOR, CEILING), c11),
                ("floor->wall x=0", room.factor(FLOOR, wall(glam::DVec3::X)), 0.5 * side),
                (
                    "floor->wall x=1",
                    room.factor(FLOOR, wall(glam::DVec3::NEG_X)),
                    0.5 * side,
                ),
                ("floor->front", room.factor(FLOOR, wall(glam::DVec3::Z)), front),
                ("floor->partition", room.factor(FLOOR, Part::Partition), side),
            ];
            let mut line = format!("h={h:.3} {method:?} ({:.2} s):", t.elapsed().as_secs_f64());
            for (name, got, want) in cases {
                let err = (got - want) / want;
                line += &format!(" {name} {err:+.2e};");
                if err.abs() > 1e-4 {
                    failures.push(format!("h={h} {method:?} {name}: {got} vs {want} ({err:+.3e})"));
                }
            }
            println!("{line}");
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The view factors of `facets` with the tables' default options, facets cut into elements of
/// `element_size` if given.
fn default_factors(
    facets: &radiosity::viewfactor::Facets,
    element_size: Option<f64>,
) -> radiosity::viewfactor::ViewFactors {
    use radiosity::viewfactor::ViewFactorOptions;
    let options = ViewFactorOptions {
        element_size,
        ..ViewFactorOptions::DEFAULT
    };
    let (vf, _) = options
        .compute(facets, FormFactorSettings::default(), &radiosity::progress::Silent)
        .unwrap();
    vf
}

/// An open one-sided surface shadows; it does not bury. Two unit plates one apart face each
/// other, and a one-sided screen at mid-height, facing up, covers the half x < ½. A line from
/// (x₁, 0) to (x₂, 1) crosses the screen where (x₁ + x₂)/2 < ½, and x ↦ 1 − x swaps the hidden
/// lines with the seen ones, so the screen hides exactly half: F = ½ F_C11(1, 1, 1) both ways.
/// Counting the lower plate's part under the screen as buried (inside a closed object) shrank its
/// exposed area and gave 0.110 up against 0.092 down.
#[test]
fn an_open_one_sided_screen_shadows_without_burying() {
    use glam::DVec3;
    use radiosity::viewfactor::Facets;
    let quad = |z: f64, x1: f64, up: bool| {
        let mut q = vec![
            DVec3::new(0.0, 0.0, z),
            DVec3::new(x1, 0.0, z),
            DVec3::new(x1, 1.0, z),
            DVec3::new(0.0, 1.0, z),
        ];
        if !up {
            q.reverse();
        }
        vec![q]
    };
    let facets = Facets {
        pieces: vec![quad(0.0, 1.0, true), quad(1.0, 1.0, false), quad(0.5, 0.5, true)],
        names: vec!["lower".into(), "upper".into(), "screen".into()],
        group: vec![0, 1, 2],
        groups: vec!["lower".into(), "upper".into(), "screen".into()],
        ..Default::default()
    };
    let want = 0.5 * howell_c11(1.0, 1.0, 1.0);
    for element_size in [None, Some(0.25)] {
        let vf = default_factors(&facets, element_size);
        for (a, b) in [(0, 1), (1, 0)] {
            let got = vf.f(a, b);
            assert!(
                ((got - want) / want).abs() < 1e-4,
                "element size {element_size:?}: F({a}→{b}) = {got}, want {want}"
            );
        }
    }
}

/// The two sides of a two-sided polygon are two rows and columns but one obstacle. A box's top
/// (0.6 m square) faces a two-sided panel of the same size 0.2 m above it: the top sees the
/// panel's lower side by the closed form F_C11(0.6, 0.6, 0.2) = 0.547382 and its upper side not
/// at all, both ways (equal areas). When the sides were two coincident one-sided polygons, each
/// blocked the other: 0.543 up against 0.498 down, and with 0.1 m elements factors above one.
#[test]
fn the_sides_of_a_two_sided_panel_do_not_block_each_other() {
    use radiosity::viewfactor::Facets;
    let text = r#"
[camera]
eye = [0, 1, 4]
look_at = [0, 0, 0]
fov = 40
resolution = [8, 8]
[materials]
grey = { reflectance = 0.5 }
panel = { reflectance = 0.5, two_sided = true }
[[objects]]
name = "box"
type = "box"
material = "grey"
min = [-0.3, 0, -0.3]
max = [0.3, 0.6, 0.3]
[[objects]]
name = "panel"
type = "polygon"
material = "panel"
vertices = [[-0.3, 0.8, -0.3], [0.3, 0.8, -0.3], [0.3, 0.8, 0.3], [-0.3, 0.8, 0.3]]
"#;
    let scene = radiosity::scene::parse_str(text, "panel.toml", None).unwrap();
    let facets = Facets::from_surfaces(&radiosity::pipeline::surfaces(&scene).unwrap());
    let index = |name: &str| facets.names.iter().position(|n| n == name).unwrap();
    let (top, lower, upper) = (index("box/3"), index("panel/0"), index("panel/1-back"));
    assert!(facets.is_back(upper) && !facets.is_back(lower));
    let want = howell_c11(0.6, 0.6, 0.2);
    for element_size in [None, Some(0.1)] {
        let vf = default_factors(&facets, element_size);
        for (a, b) in [(top, lower), (lower, top)] {
            let got = vf.f(a, b);
            assert!(
                ((got - want) / want).abs() < 1e-4,
                "element size {element_size:?}: F({}→{}) = {got}, want {want}",
                facets.names[a],
                facets.names[b]
            );
        }
        assert_eq!(vf.f(top, upper), 0.0);
        assert_eq!(vf.f(upper, top), 0.0);
        for a in 0..facets.len() {
            let sum: f64 = (0..facets.len()).map(|b| vf.f(a, b)).sum();
            assert!(
                sum <= 1.0 + 1e-4,
                "element size {element_size:?}: row {} sums to {sum}",
                facets.names[a]
            );
        }
    }
}

/// A floor inside four walls that face outwards (the backs of a building's walls, the top
/// open), under a sky panel over the middle, sees the sky whole: no segment from it to the
/// panel crosses a wall. Along the floor's normal a point sees the sky (or out of the top), so
/// it is not inside a closed shell, though its rays at 60° and 80° meet the walls' backs; when
/// two of three such votes buried a point, the whole floor was buried and got no light.
#[test]
fn a_floor_inside_walls_that_face_outwards_is_not_buried() {
    use radiosity::viewfactor::{Facets, ViewFactorOptions};
    let text = r#"
[camera]
eye = [1, 1.6, 1]
look_at = [6, 2.5, 6]
fov = 70
resolution = [8, 8]
[materials]
stone = { reflectance = 0.65 }
sky = { reflectance = 0, emission = 10 }
[[objects]]
name = "floor"
type = "polygon"
material = "stone"
vertices = [[0, 0, 10], [10, 0, 10], [10, 0, 0], [0, 0, 0]]
[[objects]]
name = "wall-x0"
type = "polygon"
material = "stone"
vertices = [[0, 0, 0], [0, 0, 10], [0, 6, 10], [0, 6, 0]]
[[objects]]
name = "wall-x1"
type = "polygon"
material = "stone"
vertices = [[10, 0, 10], [10, 0, 0], [10, 6, 0], [10, 6, 10]]
[[objects]]
name = "wall-z0"
type = "polygon"
material = "stone"
vertices = [[10, 0, 0], [0, 0, 0], [0, 6, 0], [10, 6, 0]]
[[objects]]
name = "wall-z1"
type = "polygon"
material = "stone"
vertices = [[0, 0, 10], [10, 0, 10], [10, 6, 10], [0, 6, 10]]
[[objects]]
name = "sky"
type = "polygon"
material = "sky"
vertices = [[3, 6.5, 3], [7, 6.5, 3], [7, 6.5, 7], [3, 6.5, 7]]
"#;
    let scene = radiosity::scene::parse_str(text, "courtyard.toml", None).unwrap();
    let facets = Facets::from_surfaces(&radiosity::pipeline::surfaces(&scene).unwrap());
    let index = |name: &str| facets.names.iter().position(|n| n == name).unwrap();
    let (floor, sky) = (index("floor"), index("sky"));
    let open = ViewFactorOptions {
        obstruction: false,
        ..ViewFactorOptions::DEFAULT
    };
    let (whole, _) = open
        .compute(&facets, FormFactorSettings::default(), &radiosity::progress::Silent)
        .unwrap();
    let want = whole.f(floor, sky);
    assert!(want > 0.06, "the unobstructed factor {want}");
    for element_size in [None, Some(2.5)] {
        let got = default_factors(&facets, element_size).f(floor, sky);
        assert!(
            ((got - want) / want).abs() < 1e-4,
            "element size {element_size:?}: F(floor → sky) = {got}, unobstructed {want}"
        );
    }
}
