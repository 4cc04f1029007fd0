//! Receivers per second of the hemicube (resolutions 128, 256, 512) and of hemisphere ray casting
//! (1,024 and 4,096 rays) among 2,000 random quads, on one thread, and the time to build the
//! hemicube's tables. Prints one line per setting.
//! Usage: cargo run --release -p radiosity --example hemicube_timing
use glam::DVec3;
use radiosity::formfactor::hemicube::{Hemicube, HemicubeScratch};
use radiosity::formfactor::hemisphere::hemisphere_row;
use radiosity::geometry::sampling::Rng;
use radiosity::geometry::Bvh;
use radiosity::testing::shapes::random_scene;
use std::f64::consts::PI;

fn total(out: &[(u32, f64)]) -> f64 {
    out.iter().map(|e| e.1).sum()
}

/// Seconds this thread has run on a CPU (Linux schedstat), when available: timings on a shared
/// machine are then not inflated by waiting for a core.
fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Times `work` run `count` times: (wall seconds, CPU seconds of this thread if known).
fn timed(count: usize, mut work: impl FnMut()) -> (f64, Option<f64>) {
    let cpu0 = thread_cpu_seconds();
    let started = std::time::Instant::now();
    for _ in 0..count {
        work();
    }
    let wall = started.elapsed().as_secs_f64();
    (wall, cpu0.and_then(|c0| Some(thread_cpu_seconds()? - c0)))
}

fn rate(count: usize, (wall, cpu): (f64, Option<f64>)) -> String {
    match cpu {
        Some(c) if c > 0.0 => format!(
            "{:.0} receivers/s ({:.2} ms each) by CPU time, {:.0}/s by wall time",
            count as f64 / c,
            c * 1e3 / count as f64,
            count as f64 / wall
        ),
        _ => format!(
            "{:.0} receivers/s ({:.2} ms each) by wall time",
            count as f64 / wall,
            wall * 1e3 / count as f64
        ),
    }
}

fn main() {
    // 2,000 random quads in a 3 × 3 × 3 box, receivers at random points of its central unit
    // cube with random normals and hemicube rotations; one thread.
    let (polys, tris, tags) = random_scene(2000, 1);
    let receivers = 300;
    let random_receiver = |rng: &mut Rng| {
        let eye = DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5);
        let normal = DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5).normalize();
        (eye, normal, rng.next_f64() * 2.0 * PI)
    };
    for n in [128usize, 256, 512] {
        let hc = Hemicube::new(n);
        let mut s = HemicubeScratch::new();
        let mut out = Vec::new();
        let mut rng = Rng::keyed(&[2]);
        let mut sum = 0.0;
        let t = timed(receivers, || {
            let (eye, normal, angle) = random_receiver(&mut rng);
            hc.render_rotated(&mut s, eye, normal, DVec3::Y, angle, &polys, &mut out);
            sum += total(&out);
        });
        println!(
            "hemicube N={n}, 2000 quads: {}; mean row sum {:.4}; tables {} KiB, scratch {} KiB",
            rate(receivers, t),
            sum / receivers as f64,
            hc.memory_bytes() / 1024,
            s.memory_bytes() / 1024
        );
    }
    let bvh = Bvh::build(&tris, &tags);
    for rays in [1024usize, 4096] {
        let mut rng = Rng::keyed(&[2]);
        let mut out = Vec::new();
        let t = timed(receivers, || {
            let (eye, normal, _) = random_receiver(&mut rng);
            hemisphere_row(
                &bvh,
                &|p| Some(bvh.tag(p)),
                eye,
                normal,
                rays,
                &mut rng,
                &[],
                0.0,
                &mut out,
            );
        });
        println!("hemisphere {rays} rays, 2000 quads: {}", rate(receivers, t));
    }
    for n in [256usize, 1024] {
        let started = std::time::Instant::now();
        let hc = Hemicube::new(n);
        assert_eq!(hc.resolution(), n);
        println!("Hemicube::new({n}): {:.3} s", started.elapsed().as_secs_f64());
    }
}
