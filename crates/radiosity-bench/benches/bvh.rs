//! BVH benchmarks: build time and incoherent any-hit / closest-hit throughput on an icosphere of
//! 1,310,720 triangles and on a 38-triangle box scene: one query per call on one thread
//! (`single_1thread`), and the interleaved batch query on a 1-thread and a 2-thread rayon pool
//! (`batch_1thread`, `batch_rayon2`). Throughput is in rays (elements) per second for the whole
//! call, so the per-thread figure of a `rayon2` line is half of it.
//!
//! Before the criterion groups it prints a `summary` of each query's rays per second of wall
//! time and per CPU-second: on a shared machine the latter is the per-thread rate.
//!
//! Run with `cargo bench -p radiosity --bench bvh` (about a minute).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::DVec3;
use radiosity::geometry::bvh::{Bvh, Ray};

/// Rays per measured iteration.
const RAYS: usize = 100_000;

/// splitmix64, fixed seed.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn f(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn in_cube(&mut self) -> DVec3 {
        DVec3::new(self.f(), self.f(), self.f()) * 2.0 - DVec3::ONE
    }

    fn in_ball(&mut self, r: f64) -> DVec3 {
        loop {
            let v = self.in_cube();
            if v.length_squared() <= 1.0 {
                return v * r;
            }
        }
    }

    fn unit(&mut self) -> DVec3 {
        loop {
            let v = self.in_cube();
            let l = v.length_squared();
            if l > 1e-6 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

/// Icosahedron subdivided `levels` times onto the unit sphere: 20·4^levels triangles.
fn icosphere(levels: u32) -> Vec<[DVec3; 3]> {
    let (v, t) = radiosity::modeling::primitives::icosphere(levels);
    t.iter()
        .map(|t| [v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]])
        .collect()
}

/// Two triangles per face of the box `lo..hi`.
fn cuboid(lo: DVec3, hi: DVec3, out: &mut Vec<[DVec3; 3]>) {
    let c = |i: usize| DVec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2]);
    for q in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        out.push([c(q[0]), c(q[1]), c(q[2])]);
        out.push([c(q[0]), c(q[2]), c(q[3])]);
    }
}

/// A Cornell-like room: walls, two blocks and a light, 38 triangles.
fn box_scene() -> Vec<[DVec3; 3]> {
    let mut t = Vec::new();
    cuboid(DVec3::ZERO, DVec3::ONE, &mut t);
    cuboid(DVec3::new(0.15, 0.0, 0.2), DVec3::new(0.45, 0.6, 0.5), &mut t);
    cuboid(DVec3::new(0.55, 0.0, 0.5), DVec3::new(0.85, 0.3, 0.8), &mut t);
    let y = 0.999;
    let (a, b, c, d) = (
        DVec3::new(0.4, y, 0.4),
        DVec3::new(0.6, y, 0.4),
        DVec3::new(0.6, y, 0.6),
        DVec3::new(0.4, y, 0.6),
    );
    t.push([a, b, c]);
    t.push([a, c, d]);
    t
}

/// Segments between random point pairs in a ball of radius `r` (each endpoint's own surface
/// is not involved, so nothing is ignored).
fn pair_rays(rng: &mut Rng, r: f64) -> Vec<Ray> {
    (0..RAYS)
        .map(|_| Ray::segment(rng.in_ball(r), rng.in_ball(r), u32::MAX, u32::MAX))
        .collect()
}

/// Rays from random points inside the unit sphere in random directions, t ≤ 3 (all hit).
fn inside_out_rays(rng: &mut Rng) -> Vec<Ray> {
    (0..RAYS)
        .map(|_| Ray::new(rng.in_ball(0.95), rng.unit(), 0.0, 3.0))
        .collect()
}

fn occluded_seq(bvh: &Bvh, rays: &[Ray]) -> usize {
    rays.iter()
        .filter(|r| bvh.occluded(r.origin, r.dir, r.t_min, r.t_max, r.ignored()))
        .count()
}

fn closest_seq(bvh: &Bvh, rays: &[Ray]) -> f64 {
    rays.iter()
        .filter_map(|r| bvh.closest_hit(r.origin, r.dir, r.t_min, r.t_max, r.ignored()))
        .map(|h| h.t)
        .sum()
}

fn bench(c: &mut Criterion) {
    let sphere = icosphere(8);
    assert_eq!(sphere.len(), 1_310_720);
    let sphere_tags: Vec<u32> = (0..sphere.len() as u32).collect();
    let room = box_scene();
    let room_tags: Vec<u32> = (0..room.len() as u32).map(|i| i / 2).collect();
    let pool1 = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let pool2 = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();

    // Build (the 1.3M-triangle build takes about a second, so this group dominates the run).
    let mut g = c.benchmark_group("bvh_build");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(5));
    g.bench_function("icosphere_1.3M/rayon2", |b| {
        b.iter(|| pool2.install(|| Bvh::build(black_box(&sphere), &sphere_tags)))
    });
    g.bench_function("box_38", |b| b.iter(|| Bvh::build(black_box(&room), &room_tags)));
    g.finish();

    let sphere_bvh = pool2.install(|| Bvh::build(&sphere, &sphere_tags));
    let room_bvh = Bvh::build(&room, &room_tags);
    let mut rng = Rng(0xB7B7);
    let cases = [
        ("icosphere_1.3M/pairs", &sphere_bvh, pair_rays(&mut rng, 1.5)),
        ("icosphere_1.3M/inside_out", &sphere_bvh, inside_out_rays(&mut rng)),
        (
            "box_38/pairs",
            &room_bvh,
            pair_rays(&mut rng, 0.5).iter().map(|r| shift(r, 0.5)).collect(),
        ),
    ];
    for (name, bvh, rays) in &cases {
        let blocked = occluded_seq(bvh, rays);
        eprintln!("{name}: {} of {} rays occluded; {bvh:?}", blocked, rays.len());
    }

    summary(&cases, &pool1, &pool2);

    // Any-hit: one `occluded` call per ray on this thread; `occluded_batch` (16 rays
    // interleaved per thread) on a 1-thread and on a 2-thread pool.
    let mut g = c.benchmark_group("bvh_occluded");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1500));
    g.throughput(Throughput::Elements(RAYS as u64));
    for (name, bvh, rays) in &cases {
        let mut out = vec![false; rays.len()];
        g.bench_function(format!("{name}/single_1thread"), |b| {
            b.iter(|| occluded_seq(bvh, black_box(rays)))
        });
        g.bench_function(format!("{name}/batch_1thread"), |b| {
            b.iter(|| pool1.install(|| bvh.occluded_batch(black_box(rays), &mut out)))
        });
        g.bench_function(format!("{name}/batch_rayon2"), |b| {
            b.iter(|| pool2.install(|| bvh.occluded_batch(black_box(rays), &mut out)))
        });
    }
    g.finish();

    // Closest hit, one call per ray on this thread.
    let mut g = c.benchmark_group("bvh_closest");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1500));
    g.throughput(Throughput::Elements(RAYS as u64));
    for (name, bvh, rays) in &cases[1..] {
        g.bench_function(format!("{name}/single_1thread"), |b| {
            b.iter(|| closest_seq(bvh, black_box(rays)))
        });
    }
    g.finish();
}

/// Process CPU time (user + system, all threads) in seconds, from `/proc/self/stat` (Linux, in
/// units of 10 ms); `None` where that file is missing.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat[stat.rfind(')')? + 2..].split_whitespace().collect();
    let (user, system): (f64, f64) = (fields.get(11)?.parse().ok()?, fields.get(12)?.parse().ok()?);
    Some((user + system) / 100.0)
}

/// Prints rays per second of wall time and per CPU-second (the per-thread rate, which other
/// processes on the machine do not distort) for each query kind, running each for ~0.5 s.
fn summary(cases: &[(&str, &Bvh, Vec<Ray>)], pool1: &rayon::ThreadPool, pool2: &rayon::ThreadPool) {
    let measure = |name: &str, rays: usize, f: &mut dyn FnMut()| {
        let (wall, cpu) = (std::time::Instant::now(), cpu_seconds());
        let mut calls = 0;
        while calls == 0 || wall.elapsed() < Duration::from_millis(500) {
            f();
            calls += 1;
        }
        let n = (calls * rays) as f64;
        let per_wall = n / wall.elapsed().as_secs_f64() / 1e6;
        match cpu.zip(cpu_seconds()) {
            Some((c0, c1)) => eprintln!(
                "summary {name}: {per_wall:.2} M rays/s wall, {:.2} M rays per CPU-second",
                n / (c1 - c0) / 1e6
            ),
            None => eprintln!("summary {name}: {per_wall:.2} M rays/s wall"),
        }
    };
    for (name, bvh, rays) in cases {
        let mut out = vec![false; rays.len()];
        measure(&format!("occluded {name} single_1thread"), rays.len(), &mut || {
            black_box(occluded_seq(bvh, rays));
        });
        measure(&format!("occluded {name} batch_1thread"), rays.len(), &mut || {
            pool1.install(|| bvh.occluded_batch(rays, &mut out))
        });
        measure(&format!("occluded {name} batch_rayon2"), rays.len(), &mut || {
            pool2.install(|| bvh.occluded_batch(rays, &mut out))
        });
        measure(&format!("closest {name} single_1thread"), rays.len(), &mut || {
            black_box(closest_seq(bvh, rays));
        });
    }
}

/// Moves a ray by `s` along every axis (centres the ball in the unit room).
fn shift(r: &Ray, s: f64) -> Ray {
    Ray {
        origin: r.origin + DVec3::splat(s),
        ..*r
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
