//! Convergence of every form-factor method against closed forms, as its accuracy parameter grows.
//! Writes one CSV row per evaluation (docs/validation-formfactors.md explains the columns).
//! Usage:
//!   cargo run --release -p radiosity --example formfactor_convergence -- OUT.csv [SEEDS]
//!
//! Cases:
//! - `parallel`: directly opposed 1×1 plates at distance 1 (Howell C-11);
//! - `perpendicular`: 1×1 plates at right angles sharing an edge (Howell C-14);
//! - `partitioned-room`: floor to ceiling of a unit cube room (inward faces) split at x = 0.5 by
//!   a two-sided opaque partition of full height and depth; each half of the floor sees only
//!   its half of the ceiling, so F = F_C11(0.5 × 1 opposed at 1), with obstruction.
//!
//! The stochastic evaluations (hemisphere, monte-carlo, the rotated hemicube, and the pair
//! methods' visibility rays in the room) are repeated over SEEDS seeds (default 4).
use glam::{DAffine3, DVec3};
use radiosity::formfactor::{self, between_polygons};
use radiosity::progress::Silent;
use radiosity::scene::*;
use std::f64::consts::PI;
use std::io::Write;
use std::time::Instant;

/// Howell C-11: directly opposed parallel rectangles a × b at distance c.
fn howell_c11(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    2.0 / (PI * x * y)
        * (0.5 * ((1.0 + x * x) * (1.0 + y * y) / (1.0 + x * x + y * y)).ln()
            + x * sy * (x / sy).atan()
            + y * sx * (y / sx).atan()
            - x * x.atan()
            - y * y.atan())
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

#[derive(Clone, Copy, PartialEq)]
enum Case {
    Parallel,
    Perpendicular,
    PartitionedRoom,
}

impl Case {
    fn name(self) -> &'static str {
        match self {
            Case::Parallel => "parallel",
            Case::Perpendicular => "perpendicular",
            Case::PartitionedRoom => "partitioned-room",
        }
    }

    fn exact(self) -> f64 {
        match self {
            Case::Parallel => 0.199_824_895_698_387_38,
            Case::Perpendicular => 0.200_043_776_075_403_16,
            Case::PartitionedRoom => howell_c11(0.5, 1.0, 1.0),
        }
    }
}

/// The unit cube room split by a two-sided partition at x = 0.5 (floor y = 0, ceiling y = 1).
fn partitioned_room(element_size: f64, settings: &FormFactorSettings) -> Scene {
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
        form_factors: settings.clone(),
        solver: Default::default(),
        render: Default::default(),
    }
}

/// F(floor → ceiling) of the partitioned room through the whole pipeline.
fn room_floor_to_ceiling(element_size: f64, settings: &FormFactorSettings) -> f64 {
    let scene = partitioned_room(element_size, settings);
    let surfaces = radiosity::modeling::build(&scene).unwrap();
    let el = radiosity::mesh::discretize(&scene, &surfaces).unwrap();
    let ff = formfactor::compute(&el, &surfaces, settings, 4096, &Silent).unwrap();
    let is = |i: usize, normal: DVec3| {
        let s = &surfaces.surfaces[el.surface[i] as usize];
        s.object == 0 && s.normal.dot(normal) > 0.99
    };
    let (mut coupled, mut area) = (0.0, 0.0);
    for i in (0..el.len()).filter(|&i| is(i, DVec3::Y)) {
        area += el.area[i];
        for j in (0..el.len()).filter(|&j| is(j, -DVec3::Y)) {
            coupled += ff.coupling[i * ff.n + j] as f64;
        }
    }
    coupled / area
}

fn evaluate(case: Case, element_size: f64, settings: &FormFactorSettings) -> f64 {
    let plate = vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(0.0, 1.0, 0.0)];
    match case {
        Case::Parallel => {
            let top = vec![v(0.0, 1.0, 1.0), v(1.0, 1.0, 1.0), v(1.0, 0.0, 1.0), v(0.0, 0.0, 1.0)];
            between_polygons(&plate, &top, Some(element_size), settings).unwrap()
        }
        Case::Perpendicular => {
            let wall = vec![v(0.0, 0.0, 0.0), v(0.0, 0.0, 1.0), v(1.0, 0.0, 1.0), v(1.0, 0.0, 0.0)];
            between_polygons(&plate, &wall, Some(element_size), settings).unwrap()
        }
        Case::PartitionedRoom => room_floor_to_ceiling(element_size, settings),
    }
}

/// One sweep: a method (and variant) with its parameter values.
struct Sweep {
    method: &'static str,
    variant: &'static str,
    parameter: &'static str,
    values: Vec<f64>,
    stochastic: bool,
    /// Element size and settings for one parameter value.
    setup: fn(f64) -> (f64, FormFactorSettings),
}

fn with(method: FormFactorMethod) -> FormFactorSettings {
    FormFactorSettings {
        method,
        ..Default::default()
    }
}

fn sweeps() -> Vec<Sweep> {
    vec![
        Sweep {
            method: "analytic",
            variant: "",
            parameter: "element_size",
            values: vec![1.0, 0.5, 0.25, 0.125],
            stochastic: false,
            setup: |h| (h, with(FormFactorMethod::Analytic)),
        },
        Sweep {
            method: "differential",
            variant: "",
            parameter: "element_size",
            values: vec![0.5, 0.25, 0.125, 0.0625],
            stochastic: false,
            setup: |h| (h, with(FormFactorMethod::Differential)),
        },
        Sweep {
            method: "hemicube",
            variant: "rotated",
            parameter: "hemicube_resolution",
            values: vec![16.0, 32.0, 64.0, 128.0, 256.0, 512.0],
            stochastic: true,
            setup: |r| {
                let mut s = with(FormFactorMethod::Hemicube);
                s.hemicube_resolution = r as u32;
                (0.125, s)
            },
        },
        Sweep {
            method: "hemicube",
            variant: "fixed",
            parameter: "hemicube_resolution",
            values: vec![16.0, 32.0, 64.0, 128.0, 256.0, 512.0],
            stochastic: false,
            setup: |r| {
                let mut s = with(FormFactorMethod::Hemicube);
                s.hemicube_resolution = r as u32;
                s.hemicube_rotate = false;
                (0.125, s)
            },
        },
        Sweep {
            method: "hemisphere",
            variant: "",
            parameter: "hemisphere_rays",
            values: vec![64.0, 256.0, 1024.0, 4096.0, 16384.0],
            stochastic: true,
            setup: |n| {
                let mut s = with(FormFactorMethod::Hemisphere);
                s.hemisphere_rays = n as u32;
                (0.125, s)
            },
        },
        Sweep {
            method: "monte-carlo",
            variant: "",
            parameter: "monte_carlo_samples",
            values: vec![4.0, 16.0, 64.0, 256.0, 1024.0],
            stochastic: true,
            setup: |n| {
                let mut s = with(FormFactorMethod::MonteCarlo);
                s.monte_carlo_samples = n as u32;
                (0.25, s)
            },
        },
        Sweep {
            method: "exact",
            variant: "",
            parameter: "element_size",
            values: vec![1.0, 0.5, 0.25],
            stochastic: false,
            setup: |h| (h, with(FormFactorMethod::Exact)),
        },
    ]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map(String::as_str).unwrap_or("formfactor-convergence.csv");
    let seeds: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap_or_else(|e| {
        eprintln!("{path}: {e}");
        std::process::exit(1)
    }));
    writeln!(
        out,
        "method,variant,case,parameter,value,element_size,seed,F,exact,rel_error,seconds"
    )
    .unwrap();
    let started = Instant::now();
    for sweep in sweeps() {
        for case in [Case::Parallel, Case::Perpendicular, Case::PartitionedRoom] {
            // the pair methods sample visibility only where something can block
            let stochastic =
                sweep.stochastic || (case == Case::PartitionedRoom && matches!(sweep.method, "analytic" | "exact"));
            let exact = case.exact();
            for &value in &sweep.values {
                let (size, base) = (sweep.setup)(value);
                for seed in 0..if stochastic { seeds } else { 1 } {
                    let settings = FormFactorSettings { seed, ..base.clone() };
                    // Step: repeat cheap evaluations so that their time is measurable
                    let t = Instant::now();
                    let mut reps = 0u32;
                    let mut f;
                    loop {
                        f = evaluate(case, size, &settings);
                        reps += 1;
                        if reps >= 5 || t.elapsed().as_secs_f64() > 0.05 {
                            break;
                        }
                    }
                    let seconds = t.elapsed().as_secs_f64() / reps as f64;
                    let err = (f - exact) / exact;
                    writeln!(
                        out,
                        "{},{},{},{},{},{},{},{:.12},{:.12},{:.6e},{:.6e}",
                        sweep.method,
                        sweep.variant,
                        case.name(),
                        sweep.parameter,
                        value,
                        size,
                        seed,
                        f,
                        exact,
                        err,
                        seconds
                    )
                    .unwrap();
                    eprintln!(
                        "{:>12} {:>7} {:>16} {}={:<6} seed {seed}: F {f:.6} err {:+.3e} ({seconds:.4} s)",
                        sweep.method,
                        sweep.variant,
                        case.name(),
                        sweep.parameter,
                        value,
                        err
                    );
                }
            }
        }
    }
    out.flush().unwrap();
    eprintln!("total {:.1} s", started.elapsed().as_secs_f64());
}
