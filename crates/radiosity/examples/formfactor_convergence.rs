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
//! Studies (the `study` column):
//! - `convergence`: every method over its accuracy parameter on the three cases;
//! - `aliasing`: the hemicube at every resolution from 16 to 256 in steps of 8, fixed and rotated;
//! - `visibility`: the analytic method's visibility rays in the room when elements straddle the
//!   partition (element size 1 and 1/3).
//!
//! The stochastic evaluations (hemisphere, monte-carlo, the rotated hemicube, and the pair
//! methods' visibility rays in the room) are repeated over SEEDS seeds (default 4; twice that
//! for the visibility study). The `centre_limit` column is, for the receiver-point methods
//! (hemicube, hemisphere), the value they tend to as their resolution grows: the exact
//! point-to-polygon factor at each receiver element's centre, averaged over the receiver.
use glam::DVec3;
use radiosity::formfactor::closed_form::parallel_rectangles as howell_c11;
use radiosity::formfactor::{self, analytic::point_to_polygon, between_polygons};
use radiosity::progress::Silent;
use radiosity::scene::*;
use std::io::Write;
use std::time::Instant;

use radiosity::testing::room::partitioned_room;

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

/// F(floor → ceiling) of the partitioned room through the whole pipeline.
fn room_floor_to_ceiling(element_size: f64, settings: &FormFactorSettings) -> f64 {
    let scene = partitioned_room(element_size, settings.clone());
    let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
    let el = radiosity::pipeline::elements(&scene, &surfaces).unwrap();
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

/// The limit of the receiver-point methods (hemicube, hemisphere) as their resolution grows: the
/// exact point-to-polygon factor at each receiver element's centre, averaged over the receiver
/// (elements of `element_size`, which must divide 0.5 for the room).
fn centre_point_limit(case: Case, element_size: f64) -> f64 {
    let k = (1.0 / element_size).round() as usize;
    let top = [v(0.0, 1.0, 1.0), v(1.0, 1.0, 1.0), v(1.0, 0.0, 1.0), v(0.0, 0.0, 1.0)];
    let wall = [v(0.0, 0.0, 0.0), v(0.0, 0.0, 1.0), v(1.0, 0.0, 1.0), v(1.0, 0.0, 0.0)];
    let ceiling = |x0: f64, x1: f64| [v(x0, 1.0, 0.0), v(x1, 1.0, 0.0), v(x1, 1.0, 1.0), v(x0, 1.0, 1.0)];
    let mut sum = 0.0;
    for a in 0..k {
        for b in 0..k {
            let (s, t) = ((a as f64 + 0.5) / k as f64, (b as f64 + 0.5) / k as f64);
            sum += match case {
                Case::Parallel => point_to_polygon(v(s, t, 0.0), DVec3::Z, &top, -DVec3::Z),
                Case::Perpendicular => point_to_polygon(v(s, t, 0.0), DVec3::Z, &wall, DVec3::Y),
                Case::PartitionedRoom => {
                    let half = if s < 0.5 { ceiling(0.0, 0.5) } else { ceiling(0.5, 1.0) };
                    point_to_polygon(v(s, 0.0, t), DVec3::Y, &half, -DVec3::Y)
                }
            };
        }
    }
    sum / (k * k) as f64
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

/// One sweep: a method (and variant) with its parameter values, on some cases.
struct Sweep {
    /// `convergence` (the main figure), `aliasing` (dense hemicube resolutions) or
    /// `visibility` (the pair methods' visibility rays).
    study: &'static str,
    method: &'static str,
    variant: &'static str,
    parameter: &'static str,
    values: Vec<f64>,
    cases: Vec<Case>,
    /// Seeds to run (1 for deterministic sweeps; the pair methods' visibility rays make the
    /// room stochastic for them, see `main`).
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

fn hemicube(resolution: f64, rotate: bool) -> (f64, FormFactorSettings) {
    let mut s = with(FormFactorMethod::Hemicube);
    s.hemicube_resolution = resolution as u32;
    s.hemicube_rotate = rotate;
    (0.125, s)
}

fn visibility(rays: f64) -> FormFactorSettings {
    let mut s = with(FormFactorMethod::Analytic);
    s.visibility_rays = rays as u32;
    s
}

fn sweeps() -> Vec<Sweep> {
    let all = vec![Case::Parallel, Case::Perpendicular, Case::PartitionedRoom];
    let resolutions = vec![16.0, 32.0, 64.0, 128.0, 256.0, 512.0];
    let dense: Vec<f64> = (2..=32).map(|k| 8.0 * k as f64).collect();
    let rays = vec![4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0];
    let sweep = |study, method, variant, parameter, values: &Vec<f64>, cases: &Vec<Case>, stochastic, setup| Sweep {
        study,
        method,
        variant,
        parameter,
        values: values.clone(),
        cases: cases.clone(),
        stochastic,
        setup,
    };
    vec![
        sweep(
            "convergence",
            "analytic",
            "",
            "element_size",
            &vec![1.0, 0.5, 0.25, 0.125],
            &all,
            false,
            |h| (h, with(FormFactorMethod::Analytic)),
        ),
        sweep(
            "convergence",
            "differential",
            "",
            "element_size",
            &vec![0.5, 0.25, 0.125, 0.0625],
            &all,
            false,
            |h| (h, with(FormFactorMethod::Differential)),
        ),
        sweep(
            "convergence",
            "hemicube",
            "rotated",
            "hemicube_resolution",
            &resolutions,
            &all,
            true,
            |r| hemicube(r, true),
        ),
        sweep(
            "convergence",
            "hemicube",
            "fixed",
            "hemicube_resolution",
            &resolutions,
            &all,
            false,
            |r| hemicube(r, false),
        ),
        sweep(
            "convergence",
            "hemisphere",
            "",
            "hemisphere_rays",
            &vec![64.0, 256.0, 1024.0, 4096.0, 16384.0],
            &all,
            true,
            |n| {
                let mut s = with(FormFactorMethod::Hemisphere);
                s.hemisphere_rays = n as u32;
                (0.125, s)
            },
        ),
        sweep(
            "convergence",
            "monte-carlo",
            "",
            "monte_carlo_samples",
            &vec![4.0, 16.0, 64.0, 256.0, 1024.0],
            &all,
            true,
            |n| {
                let mut s = with(FormFactorMethod::MonteCarlo);
                s.monte_carlo_samples = n as u32;
                (0.25, s)
            },
        ),
        sweep(
            "convergence",
            "exact",
            "",
            "element_size",
            &vec![1.0, 0.5, 0.25],
            &all,
            false,
            |h| (h, with(FormFactorMethod::Exact)),
        ),
        // every resolution from 16 to 256 in steps of 8: aliasing against the pixel grid
        sweep(
            "aliasing",
            "hemicube",
            "fixed",
            "hemicube_resolution",
            &dense,
            &vec![Case::Parallel, Case::Perpendicular],
            false,
            |r| hemicube(r, false),
        ),
        sweep(
            "aliasing",
            "hemicube",
            "rotated",
            "hemicube_resolution",
            &dense,
            &vec![Case::Parallel, Case::Perpendicular],
            true,
            |r| hemicube(r, true),
        ),
        // elements straddling the partition: one element per face, and thirds
        sweep(
            "visibility",
            "analytic",
            "h=1",
            "visibility_rays",
            &rays,
            &vec![Case::PartitionedRoom],
            true,
            |n| (1.0, visibility(n)),
        ),
        sweep(
            "visibility",
            "analytic",
            "h=1/3",
            "visibility_rays",
            &rays,
            &vec![Case::PartitionedRoom],
            true,
            |n| (1.0 / 3.0 + 1e-9, visibility(n)),
        ),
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
        "study,method,variant,case,parameter,value,element_size,seed,F,exact,rel_error,seconds,centre_limit"
    )
    .unwrap();
    let started = Instant::now();
    for sweep in sweeps() {
        for &case in &sweep.cases {
            // the pair methods sample visibility only where something can block
            let stochastic =
                sweep.stochastic || (case == Case::PartitionedRoom && matches!(sweep.method, "analytic" | "exact"));
            let exact = case.exact();
            for &value in &sweep.values {
                let (size, base) = (sweep.setup)(value);
                // twice the seeds for the visibility study: its spread is the point
                let count = match (stochastic, sweep.study) {
                    (false, _) => 1,
                    (true, "visibility") => 2 * seeds,
                    (true, _) => seeds,
                };
                for seed in 0..count {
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
                    let limit = if matches!(sweep.method, "hemicube" | "hemisphere") {
                        format!("{:.12}", centre_point_limit(case, size))
                    } else {
                        String::new()
                    };
                    writeln!(
                        out,
                        "{},{},{},{},{},{},{},{},{:.12},{:.12},{:.6e},{:.6e},{}",
                        sweep.study,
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
                        seconds,
                        limit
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
