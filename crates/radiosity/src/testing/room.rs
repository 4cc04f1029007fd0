//! The partitioned room: a unit cube room (inward faces; floor y = 0, ceiling y = 1) split into
//! two halves by a two-sided opaque partition at x = 0.5 spanning the full height and depth. Its
//! floor's factors have exact answers by form-factor algebra (tests/integration/obstructed.rs lists them),
//! which [`checks`] compares with what a method computes.

use crate::formfactor::closed_form::parallel_rectangles as howell_c11;
use crate::formfactor::closed_form::perpendicular_rectangles as howell_c14;
use crate::formfactor::{self, FormFactors};
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use crate::progress::Silent;
use crate::scene::*;
use glam::{DAffine3, DVec3};

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// The partitioned room meshed at `element_size`, with `settings`.
pub fn partitioned_room(element_size: f64, settings: FormFactorSettings) -> Scene {
    let material = |name: &str, two_sided| Material {
        name: name.into(),
        reflectance: vec![0.5],
        emission: vec![0.0],
        two_sided,
    };
    let object = |name: &str, material, shape| Object {
        name: String::from(name),
        material,
        shape,
        transform: DAffine3::IDENTITY,
        element_size: None,
    };
    Scene {
        camera: Camera {
            eye: v(0.5, 0.5, -3.0),
            look_at: v(0.5, 0.5, 0.5),
            up: DVec3::Y,
            fov_y_deg: 40.0,
            width: 1,
            height: 1,
        },
        bands: 1,
        materials: vec![material("wall", false), material("partition", true)],
        objects: vec![
            object(
                "room",
                0,
                Shape::Box {
                    min: DVec3::ZERO,
                    max: DVec3::ONE,
                    inward: true,
                },
            ),
            object(
                "partition",
                1,
                Shape::Polygon {
                    vertices: vec![v(0.5, 0.0, 0.0), v(0.5, 1.0, 0.0), v(0.5, 1.0, 1.0), v(0.5, 0.0, 1.0)],
                },
            ),
        ],
        element_size: Some(element_size),
        form_factors: settings,
        solver: Default::default(),
        hierarchical: Default::default(),
        adaptive: Default::default(),
        render: Default::default(),
        thermal: Default::default(),
        photometric: Default::default(),
    }
}

/// The room's form factors, with the elements classified.
pub struct Room {
    pub el: Elements,
    pub surfaces: Surfaces,
    pub ff: FormFactors,
}

/// Which elements a factor is taken from or to.
#[derive(Clone, Copy)]
pub enum Part {
    /// A face of the room by its inward normal, optionally only where x < 0.5 (`Some(true)`) or
    /// x > 0.5 (`Some(false)`).
    Room(DVec3, Option<bool>),
    /// Both sides of the partition.
    Partition,
}

impl Room {
    /// The room meshed at `element_size`, its form factors computed with `settings`.
    pub fn new(element_size: f64, settings: FormFactorSettings) -> Room {
        let scene = partitioned_room(element_size, settings);
        let surfaces = crate::pipeline::surfaces(&scene).unwrap();
        let el = crate::pipeline::elements(&scene, &surfaces).unwrap();
        let ff = formfactor::compute(&el, &surfaces, &scene.form_factors, 4096, &Silent).unwrap();
        Room { el, surfaces, ff }
    }

    /// Whether element `i` belongs to `part`.
    pub fn is(&self, i: usize, part: Part) -> bool {
        let s = &self.surfaces.surfaces[self.el.surface[i] as usize];
        match part {
            Part::Partition => s.object == 1,
            Part::Room(n, left) => {
                s.object == 0 && s.normal.dot(n) > 0.99 && left.is_none_or(|left| (self.el.centroid[i].x < 0.5) == left)
            }
        }
    }

    /// Area-weighted F from the elements of `from` to those of `to`.
    pub fn factor(&self, from: Part, to: Part) -> f64 {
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

/// The floor, the ceiling, and the floor's halves (x < 0.5, x > 0.5).
pub const FLOOR: Part = Part::Room(DVec3::Y, None);
pub const CEILING: Part = Part::Room(DVec3::NEG_Y, None);
pub const FLOOR_LEFT: Part = Part::Room(DVec3::Y, Some(true));
pub const FLOOR_RIGHT: Part = Part::Room(DVec3::Y, Some(false));

/// Every method with the element size it runs at and the relative tolerances it is held to, set
/// from the measured range of the signed errors over seeds 0–7 (`cargo run --release -p
/// radiosity --example obstructed_tolerances`), ceiling | walls:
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
pub struct MethodCase {
    pub method: FormFactorMethod,
    pub element_size: f64,
    /// Tolerance on the ceiling factors (parallel, distance 1).
    pub ceiling: f64,
    /// Tolerance on the wall and partition factors (perpendicular, touching the floor) and on
    /// the closure of the floor's row.
    pub walls: f64,
}

/// The cases of [`MethodCase`], one per method.
pub fn method_cases() -> Vec<MethodCase> {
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
pub enum Group {
    /// Floor to ceiling (parallel, distance 1).
    Ceiling,
    /// Floor to the room's walls (perpendicular, touching).
    Walls,
    /// Floor to the two-sided partition, and the closure of the floor's row.
    Partition,
}

/// (group, name, computed, expected) for every check of the room computed with `case`.
pub fn checks(case: &MethodCase, seed: u64) -> Vec<(Group, &'static str, f64, f64)> {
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
