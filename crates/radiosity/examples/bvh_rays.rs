//! Any-hit throughput of the BVH on fixed, exported rays, for a side-by-side comparison with
//! Embree (scripts/bench/bvh_vs_embree.py loads the same files).
//!
//! Usage:
//! `cargo run --release -p radiosity --example bvh_rays -- OUT_DIR [--level 8] [--rays 1000000]
//! [--reps 5] [--scene all|cornell|icosphere]`
//!
//! Scenes and ray sets (every ray set has `--rays` rays, drawn deterministically):
//! * `cornell`: the built-in Cornell box (`Surfaces::triangles` of the built surfaces); segments
//!   between point pairs drawn uniformly in the bounding box of its triangles.
//! * `icosphere`: an icosahedron subdivided `--level` times onto the unit sphere (level 8:
//!   1,310,720 triangles), with two ray sets: `icosphere_pairs`, segments between point pairs
//!   drawn uniformly in the ball of radius 1.5 (some cross the sphere, some do not), and
//!   `icosphere_inside_out`, rays from points in the ball of radius 0.95 in uniform random
//!   directions with t ≤ 3 (all of them hit).
//!
//! Both engines see exactly the same numbers: the vertices and rays are rounded to f32 (what
//! the files hold and what Embree takes), and our BVH is built from and queried with those f32
//! values widened back to f64. Written to OUT_DIR, as .npy:
//! `{scene}_vertices` (f32, V×3), `{scene}_faces` (i32, F×3), `{set}_origins` and `{set}_dirs`
//! (f32, N×3), `{set}_tmax` (f32, N; a ray is origin + t·dir for t in (0, tmax)) and
//! `{set}_ours` (u8, N: 1 where our BVH reports the ray occluded).
//!
//! Timed, best of `--reps` repetitions over the whole ray set: `occluded` one ray per call on
//! the main thread (`single_1t`), `occluded_batch` inside a 1-thread rayon pool (`batch_1t`) and
//! inside a 2-thread pool (`batch_2t`); the BVH build on a 1- and a 2-thread pool (best of 3).
//! Each repetition also records the CPU time of the whole process (all threads, from
//! /proc/self/task/*/schedstat), so that `rays_per_cpu_s` gives the per-thread rate even when
//! other processes share the cores. Prints a table and writes OUT_DIR/ours.json.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;
use npyz::WriterBuilder;
use radiosity::geometry::bvh::{Bvh, Ray};
use radiosity::geometry::sampling::Rng;
use serde_json::{json, Value};

/// An indexed mesh with f32 vertices.
struct Mesh {
    vertices: Vec<[f32; 3]>,
    faces: Vec<[i32; 3]>,
}

impl Mesh {
    /// The triangles as f64 (exactly the f32 values), for `Bvh::build`.
    fn triangles(&self) -> Vec<[DVec3; 3]> {
        self.faces
            .iter()
            .map(|f| f.map(|i| widen(self.vertices[i as usize])))
            .collect()
    }
}

/// A scene: its name, mesh and named ray sets.
type Scene = (String, Mesh, Vec<(String, Rays)>);

/// Rays as the files hold them: f32 origin, direction and t_max.
struct Rays {
    origins: Vec<[f32; 3]>,
    dirs: Vec<[f32; 3]>,
    tmax: Vec<f32>,
}

impl Rays {
    /// The same rays for our BVH (t in the open interval (0, tmax), nothing ignored).
    fn to_bvh(&self) -> Vec<Ray> {
        (0..self.tmax.len())
            .map(|i| Ray::new(widen(self.origins[i]), widen(self.dirs[i]), 0.0, self.tmax[i] as f64))
            .collect()
    }
}

fn widen(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

fn narrow(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Deduplicates the (f32-rounded) corners of `tris` into an indexed mesh.
fn index_triangles(tris: &[[DVec3; 3]]) -> Mesh {
    let mut map: HashMap<[u32; 3], i32> = HashMap::new();
    let mut vertices = Vec::new();
    let faces = tris
        .iter()
        .map(|t| {
            t.map(|p| {
                let v = narrow(p);
                *map.entry(v.map(f32::to_bits)).or_insert_with(|| {
                    vertices.push(v);
                    (vertices.len() - 1) as i32
                })
            })
        })
        .collect();
    Mesh { vertices, faces }
}

/// Icosahedron subdivided `levels` times onto the unit sphere: 20·4^levels triangles, indexed.
fn icosphere(levels: u32) -> Mesh {
    let (v, faces) = radiosity::modeling::primitives::icosphere(levels);
    Mesh {
        vertices: v.into_iter().map(narrow).collect(),
        faces: faces.into_iter().map(|f| f.map(|i| i as i32)).collect(),
    }
}

/// Uniform in the box `lo..hi`.
fn in_box(rng: &mut Rng, lo: DVec3, hi: DVec3) -> DVec3 {
    lo + (hi - lo) * DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64())
}

/// Uniform in the ball of radius `r` about the origin (rejection from the cube).
fn in_ball(rng: &mut Rng, r: f64) -> DVec3 {
    loop {
        let v = in_box(rng, DVec3::NEG_ONE, DVec3::ONE);
        if v.length_squared() <= 1.0 {
            return v * r;
        }
    }
}

/// Uniform unit vector.
fn unit(rng: &mut Rng) -> DVec3 {
    loop {
        let v = in_box(rng, DVec3::NEG_ONE, DVec3::ONE);
        let l = v.length_squared();
        if l > 1e-6 && l <= 1.0 {
            return v / l.sqrt();
        }
    }
}

/// Segments a → b (t in (0, 1)) for `n` point pairs.
fn segments(n: usize, mut pair: impl FnMut() -> (DVec3, DVec3)) -> Rays {
    let mut rays = Rays {
        origins: Vec::with_capacity(n),
        dirs: Vec::with_capacity(n),
        tmax: vec![1.0; n],
    };
    for _ in 0..n {
        let (a, b) = pair();
        rays.origins.push(narrow(a));
        rays.dirs.push(narrow(b - a));
    }
    rays
}

fn write_npy<T: npyz::Serialize + npyz::AutoSerialize + Copy>(path: &Path, shape: &[u64], data: &[T]) {
    let file = File::create(path).unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
    let mut out = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(shape)
        .writer(BufWriter::new(file))
        .begin_nd()
        .expect("npy header");
    out.extend(data.iter().copied()).expect("npy data");
    out.finish().expect("npy finish");
}

fn write_mesh(dir: &Path, name: &str, mesh: &Mesh) {
    let flat_v: Vec<f32> = mesh.vertices.iter().flatten().copied().collect();
    let flat_f: Vec<i32> = mesh.faces.iter().flatten().copied().collect();
    write_npy(
        &dir.join(format!("{name}_vertices.npy")),
        &[mesh.vertices.len() as u64, 3],
        &flat_v,
    );
    write_npy(
        &dir.join(format!("{name}_faces.npy")),
        &[mesh.faces.len() as u64, 3],
        &flat_f,
    );
}

fn write_rays(dir: &Path, name: &str, rays: &Rays) {
    let n = rays.tmax.len() as u64;
    let o: Vec<f32> = rays.origins.iter().flatten().copied().collect();
    let d: Vec<f32> = rays.dirs.iter().flatten().copied().collect();
    write_npy(&dir.join(format!("{name}_origins.npy")), &[n, 3], &o);
    write_npy(&dir.join(format!("{name}_dirs.npy")), &[n, 3], &d);
    write_npy(&dir.join(format!("{name}_tmax.npy")), &[n], &rays.tmax);
}

/// CPU time of the whole process so far (all threads), in seconds, from the nanosecond
/// run-time counters in /proc/self/task/*/schedstat; `None` where those are missing.
fn cpu_seconds() -> Option<f64> {
    let mut ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        ns += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// One timed measurement: best wall time and best rays per CPU-second over `reps` runs.
struct Timing {
    best_wall_s: f64,
    rays_per_s: f64,
    rays_per_cpu_s: Option<f64>,
    walls: Vec<f64>,
}

fn time_reps(reps: usize, n: usize, mut f: impl FnMut()) -> Timing {
    let mut walls = Vec::with_capacity(reps);
    let mut best_cpu: Option<f64> = None;
    for _ in 0..reps {
        let c0 = cpu_seconds();
        let t0 = Instant::now();
        f();
        let wall = t0.elapsed().as_secs_f64();
        if let (Some(c0), Some(c1)) = (c0, cpu_seconds()) {
            let c = c1 - c0;
            best_cpu = Some(best_cpu.map_or(c, |b: f64| b.min(c)));
        }
        walls.push(wall);
    }
    let best_wall_s = walls.iter().copied().fold(f64::INFINITY, f64::min);
    Timing {
        best_wall_s,
        rays_per_s: n as f64 / best_wall_s,
        rays_per_cpu_s: best_cpu.filter(|&c| c > 0.0).map(|c| n as f64 / c),
        walls,
    }
}

fn timing_json(t: &Timing) -> Value {
    json!({
        "best_wall_s": t.best_wall_s,
        "rays_per_s": t.rays_per_s,
        "rays_per_cpu_s": t.rays_per_cpu_s,
        "walls_s": t.walls,
    })
}

struct Args {
    out: PathBuf,
    level: u32,
    rays: usize,
    reps: usize,
    scene: String,
}

fn parse_args() -> Args {
    let mut it = std::env::args().skip(1);
    let mut args = Args {
        out: PathBuf::new(),
        level: 8,
        rays: 1_000_000,
        reps: 5,
        scene: "all".into(),
    };
    let usage = "usage: bvh_rays OUT_DIR [--level 8] [--rays 1000000] [--reps 5] [--scene all|cornell|icosphere]";
    let mut out = None;
    while let Some(a) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{a} needs a value\n{usage}"));
        match a.as_str() {
            "--level" => args.level = value().parse().expect("--level: an integer"),
            "--rays" => args.rays = value().parse().expect("--rays: an integer"),
            "--reps" => args.reps = value().parse().expect("--reps: an integer"),
            "--scene" => args.scene = value(),
            "-h" | "--help" => {
                println!("{usage}");
                std::process::exit(0)
            }
            _ if out.is_none() && !a.starts_with("--") => out = Some(PathBuf::from(a)),
            _ => panic!("unexpected argument {a}\n{usage}"),
        }
    }
    args.out = out.unwrap_or_else(|| panic!("{usage}"));
    assert!(
        ["all", "cornell", "icosphere"].contains(&args.scene.as_str()),
        "--scene: all, cornell or icosphere"
    );
    assert!(args.reps > 0 && args.rays > 0, "--reps and --rays must be positive");
    args
}

fn main() {
    let args = parse_args();
    std::fs::create_dir_all(&args.out).expect("create OUT_DIR");
    let pool1 = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let pool2 = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();

    // Scenes and their ray sets.
    let mut scenes: Vec<Scene> = Vec::new();
    if args.scene != "icosphere" {
        let surfaces = radiosity::pipeline::surfaces(&radiosity::scene::cornell_box()).expect("Cornell box builds");
        let (tris, _tags) = surfaces.triangles();
        let mesh = index_triangles(&tris);
        let tris = mesh.triangles();
        let lo = tris.iter().flatten().fold(DVec3::INFINITY, |a, &b| a.min(b));
        let hi = tris.iter().flatten().fold(DVec3::NEG_INFINITY, |a, &b| a.max(b));
        let mut rng = Rng::keyed(&[0xB7B7, 1]);
        let rays = segments(args.rays, || (in_box(&mut rng, lo, hi), in_box(&mut rng, lo, hi)));
        scenes.push(("cornell".into(), mesh, vec![("cornell_pairs".into(), rays)]));
    }
    if args.scene != "cornell" {
        let mesh = icosphere(args.level);
        let mut rng = Rng::keyed(&[0xB7B7, 2]);
        let pairs = segments(args.rays, || (in_ball(&mut rng, 1.5), in_ball(&mut rng, 1.5)));
        let mut rng = Rng::keyed(&[0xB7B7, 3]);
        let mut inside = segments(args.rays, || {
            let a = in_ball(&mut rng, 0.95);
            (a, a + unit(&mut rng))
        });
        inside.tmax.fill(3.0);
        scenes.push((
            "icosphere".into(),
            mesh,
            vec![
                ("icosphere_pairs".into(), pairs),
                ("icosphere_inside_out".into(), inside),
            ],
        ));
    }

    let mut cases_json = Vec::new();
    let mut table = Vec::new();
    for (scene, mesh, sets) in &scenes {
        write_mesh(&args.out, scene, mesh);
        let tris = mesh.triangles();
        let tags: Vec<u32> = (0..tris.len() as u32).collect();
        let build_reps = 3;
        let build1 = time_reps(build_reps, tris.len(), || {
            std::hint::black_box(pool1.install(|| Bvh::build(&tris, &tags)));
        });
        let build2 = time_reps(build_reps, tris.len(), || {
            std::hint::black_box(pool2.install(|| Bvh::build(&tris, &tags)));
        });
        let bvh = pool2.install(|| Bvh::build(&tris, &tags));
        eprintln!(
            "{scene}: {} triangles, {} vertices, build {:.3} s (1 thread) / {:.3} s (2 threads); {bvh:?}",
            tris.len(),
            mesh.vertices.len(),
            build1.best_wall_s,
            build2.best_wall_s
        );
        for (set, rays) in sets {
            write_rays(&args.out, set, rays);
            let rays = rays.to_bvh();
            let n = rays.len();
            let single = |r: &Ray| bvh.occluded(r.origin, r.dir, r.t_min, r.t_max, &[]);
            let expected: Vec<bool> = rays.iter().map(single).collect();
            let mut out = vec![false; n];
            pool2.install(|| bvh.occluded_batch(&rays, &mut out));
            assert_eq!(out, expected, "{set}: occluded_batch disagrees with occluded");
            let occluded = expected.iter().filter(|&&b| b).count();
            let flags: Vec<u8> = expected.iter().map(|&b| b as u8).collect();
            write_npy(&args.out.join(format!("{set}_ours.npy")), &[n as u64], &flags);

            let single_1t = time_reps(args.reps, n, || {
                std::hint::black_box(rays.iter().filter(|r| single(r)).count());
            });
            let batch_1t = time_reps(args.reps, n, || pool1.install(|| bvh.occluded_batch(&rays, &mut out)));
            let batch_2t = time_reps(args.reps, n, || pool2.install(|| bvh.occluded_batch(&rays, &mut out)));
            assert_eq!(out, expected, "{set}: timed batch gave other answers");
            table.push(format!(
                "| {set} | {} | {:.4} | {:.2} ({:.2}) | {:.2} ({:.2}) | {:.2} ({:.2}) |",
                tris.len(),
                occluded as f64 / n as f64,
                single_1t.rays_per_s / 1e6,
                single_1t.rays_per_cpu_s.unwrap_or(f64::NAN) / 1e6,
                batch_1t.rays_per_s / 1e6,
                batch_1t.rays_per_cpu_s.unwrap_or(f64::NAN) / 1e6,
                batch_2t.rays_per_s / 1e6,
                batch_2t.rays_per_cpu_s.unwrap_or(f64::NAN) / 1e6,
            ));
            cases_json.push(json!({
                "set": set,
                "scene": scene,
                "triangles": tris.len(),
                "vertices": mesh.vertices.len(),
                "rays": n,
                "occluded": occluded,
                "occluded_fraction": occluded as f64 / n as f64,
                "files": {
                    "vertices": format!("{scene}_vertices.npy"),
                    "faces": format!("{scene}_faces.npy"),
                    "origins": format!("{set}_origins.npy"),
                    "dirs": format!("{set}_dirs.npy"),
                    "tmax": format!("{set}_tmax.npy"),
                    "ours": format!("{set}_ours.npy"),
                },
                "build_1t": timing_json(&build1),
                "build_2t": timing_json(&build2),
                "single_1t": timing_json(&single_1t),
                "batch_1t": timing_json(&batch_1t),
                "batch_2t": timing_json(&batch_2t),
            }));
        }
    }

    println!(
        "M rays/s, best of {} (in brackets: M rays per CPU-second of the process)",
        args.reps
    );
    println!("| ray set | triangles | occluded | single 1 thread | batch 1 thread | batch 2 threads |");
    println!("|---|---:|---:|---:|---:|---:|");
    for row in &table {
        println!("{row}");
    }
    let summary = json!({
        "reps": args.reps,
        "level": args.level,
        "threads_available": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0),
        "cases": cases_json,
    });
    let path = args.out.join("ours.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary).unwrap()).expect("write ours.json");
    eprintln!("wrote {}", path.display());
}
