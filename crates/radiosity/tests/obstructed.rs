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

use glam::DVec3;
use radiosity::formfactor::closed_form::parallel_rectangles as howell_c11;
use radiosity::formfactor::closed_form::perpendicular_rectangles as howell_c14;
use radiosity::formfactor::{self, FormFactors};
use radiosity::mesh::Elements;
use radiosity::modeling::Surfaces;
use radiosity::progress::Silent;
use radiosity::scene::*;

mod common;
use common::partitioned_room;

/// The room's form factors, with the elements classified.
struct Room {
    el: Elements,
    surfaces: Surfaces,
    ff: FormFactors,
}

/// Which elements a factor is taken from or to.
#[derive(Clone, Copy)]
enum Part {
    /// A face of the room by its inward normal, optionally only where x < 0.5 (`Some(true)`) or
    /// x > 0.5 (`Some(false)`).
    Room(DVec3, Option<bool>),
    /// Both sides of the partition.
    Partition,
}

impl Room {
    fn new(element_size: f64, settings: FormFactorSettings) -> Room {
        let scene = partitioned_room(element_size, settings);
        let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
        let el = radiosity::pipeline::elements(&scene, &surfaces).unwrap();
        let ff = formfactor::compute(&el, &surfaces, &scene.form_factors, 4096, &Silent).unwrap();
        Room { el, surfaces, ff }
    }

    fn is(&self, i: usize, part: Part) -> bool {
        let s = &self.surfaces.surfaces[self.el.surface[i] as usize];
        match part {
            Part::Partition => s.object == 1,
            Part::Room(n, left) => {
                s.object == 0 && s.normal.dot(n) > 0.99 && left.is_none_or(|left| (self.el.centroid[i].x < 0.5) == left)
            }
        }
    }

    /// Area-weighted F from the elements of `from` to those of `to`.
    fn factor(&self, from: Part, to: Part) -> f64 {
        let n = self.el.len();
        let (mut coupled, mut area) = (0.0, 0.0);
        for i in (0..n).filter(|&i| self.is(i, from)) {
            area += self.el.area[i];
            for j in (0..n).filter(|&j| self.is(j, to)) {
                coupled += self.ff.coupling[i * n + j] as f64;
            }
        }
        assert!(area > 0.0, "no elements in the source part");
        coupled / area
    }
}

const FLOOR: Part = Part::Room(DVec3::Y, None);
const CEILING: Part = Part::Room(DVec3::NEG_Y, None);
const FLOOR_LEFT: Part = Part::Room(DVec3::Y, Some(true));
const FLOOR_RIGHT: Part = Part::Room(DVec3::Y, Some(false));

/// Every method with the element size it runs at and the relative tolerances it is held to, set
/// from the measured range of the signed errors over seeds 0–7 (`cargo test --release -p
/// radiosity --test obstructed -- --ignored --nocapture tolerance_report`), ceiling | walls:
/// - analytic (1/4): quadrature of the exact point-to-polygon factor; every element pair is
///   fully visible or fully hidden, so no ray statistics: −4e-5 | −9e-5, held to 1%;
/// - exact (1/4): the double contour integral: 2e-8 | 2e-8 (f32 storage), held to 1% like
///   analytic (its visibility is sampled by the same rays where an element is partly hidden);
/// - hemicube (128, rotated, 1/8): one receiver point per element (its centre), so the error
///   is the midpoint rule of the receiver (+0.31% on the ceiling) plus aliasing:
///   +0.25…+0.34% | −0.15…+0.02%, held to 3%;
/// - hemisphere (1024 rays, 1/8): the same midpoint rule plus ray noise (64 receivers × 1024
///   rays): −0.3…+1.6% | −0.4…+0.3%, held to 3%;
/// - monte-carlo (64 point pairs, 1/4): fine at a distance (±0.09%), but the 1/r² kernel is
///   unbounded where the floor touches the walls: the estimate of a touching pair has a
///   heavy tail (capped at F = 1), −10…+28% | held to 3% and 40%;
/// - differential (1/8): the centre-to-centre kernel overestimates close pairs: +0.6% | +11%
///   (the row sums to 1.10), held to 2% and 15%.
struct MethodCase {
    method: FormFactorMethod,
    element_size: f64,
    /// Tolerance on the ceiling factors (parallel, distance 1).
    ceiling: f64,
    /// Tolerance on the wall and partition factors (perpendicular, touching the floor) and on
    /// the closure of the floor's row.
    walls: f64,
}

fn method_cases() -> Vec<MethodCase> {
    let case = |method, element_size, ceiling, walls| MethodCase {
        method,
        element_size,
        ceiling,
        walls,
    };
    vec![
        case(FormFactorMethod::Analytic, 0.25, 0.01, 0.01),
        case(FormFactorMethod::Exact, 0.25, 0.01, 0.01),
        case(FormFactorMethod::Hemicube, 0.125, 0.03, 0.03),
        case(FormFactorMethod::Hemisphere, 0.125, 0.03, 0.03),
        case(FormFactorMethod::MonteCarlo, 0.25, 0.03, 0.4),
        case(FormFactorMethod::Differential, 0.125, 0.02, 0.15),
    ]
}

/// Which group of checks.
#[derive(Clone, Copy, PartialEq)]
enum Group {
    /// Floor to ceiling (parallel, distance 1).
    Ceiling,
    /// Floor to the room's walls (perpendicular, touching).
    Walls,
    /// Floor to the two-sided partition, and the closure of the floor's row.
    Partition,
}

/// (group, name, computed, expected) for every check of the room computed with `case`.
fn checks(case: &MethodCase, seed: u64) -> Vec<(Group, &'static str, f64, f64)> {
    let room = Room::new(
        case.element_size,
        FormFactorSettings {
            method: case.method,
            seed,
            ..Default::default()
        },
    );
    let c11 = howell_c11(0.5, 1.0, 1.0);
    let side = howell_c14(1.0, 0.5, 1.0);
    let front = howell_c14(0.5, 1.0, 1.0);
    let f = |a, b| room.factor(a, b);
    // closure of the floor's row
    let n = room.el.len();
    let (mut sum, mut area) = (0.0, 0.0);
    for i in (0..n).filter(|&i| room.is(i, FLOOR)) {
        area += room.el.area[i];
        sum += room.ff.area[i] * room.ff.row_sum(i);
    }
    vec![
        (Group::Ceiling, "floor→ceiling", f(FLOOR, CEILING), c11),
        (
            Group::Ceiling,
            "floor→left ceiling half",
            f(FLOOR, Part::Room(DVec3::NEG_Y, Some(true))),
            0.5 * c11,
        ),
        (
            Group::Ceiling,
            "left floor→right ceiling",
            f(FLOOR_LEFT, Part::Room(DVec3::NEG_Y, Some(false))),
            0.0,
        ),
        (
            Group::Ceiling,
            "right floor→left ceiling",
            f(FLOOR_RIGHT, Part::Room(DVec3::NEG_Y, Some(true))),
            0.0,
        ),
        (
            Group::Walls,
            "floor→wall x=0",
            f(FLOOR, Part::Room(DVec3::X, None)),
            0.5 * side,
        ),
        (
            Group::Walls,
            "floor→wall x=1",
            f(FLOOR, Part::Room(DVec3::NEG_X, None)),
            0.5 * side,
        ),
        (
            Group::Walls,
            "floor→front z=0",
            f(FLOOR, Part::Room(DVec3::Z, None)),
            front,
        ),
        (
            Group::Walls,
            "floor→back z=1",
            f(FLOOR, Part::Room(DVec3::NEG_Z, None)),
            front,
        ),
        (
            Group::Walls,
            "right floor→wall x=0",
            f(FLOOR_RIGHT, Part::Room(DVec3::X, None)),
            0.0,
        ),
        (
            Group::Partition,
            "left floor→partition",
            f(FLOOR_LEFT, Part::Partition),
            side,
        ),
        (
            Group::Partition,
            "right floor→partition",
            f(FLOOR_RIGHT, Part::Partition),
            side,
        ),
        (Group::Partition, "floor row sum", sum / area, 1.0),
    ]
}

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

/// The worst relative error of every check over seeds 0–7, per method: what the tolerances in
/// `method_cases` are set from.
#[test]
#[ignore = "a report, not a check"]
fn tolerance_report() {
    for case in method_cases() {
        // per check: (name, lowest, highest) signed relative error (absolute for zero answers)
        let mut range: Vec<(&str, f64, f64)> = Vec::new();
        for seed in 0..8 {
            for (k, (_, name, got, want)) in checks(&case, seed).into_iter().enumerate() {
                let err = if want == 0.0 { got } else { got / want - 1.0 };
                if range.len() <= k {
                    range.push((name, err, err));
                }
                range[k].1 = range[k].1.min(err);
                range[k].2 = range[k].2.max(err);
            }
        }
        let line: Vec<String> = range
            .iter()
            .map(|(n, lo, hi)| format!("{n} [{lo:+.2e}, {hi:+.2e}]"))
            .collect();
        println!("{:?}: {}", case.method, line.join("; "));
    }
}
