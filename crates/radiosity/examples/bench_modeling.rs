//! The Rust side of scripts/bench/modeling_vs_peers.py (implicit meshing against scikit-image,
//! CSG against manifold3d). Prints one JSON object per command.
//!
//! ```sh
//! cargo run --release -p radiosity --example bench_modeling -- implicit 360 5
//! cargo run --release -p radiosity --example bench_modeling -- export DIR
//! cargo run --release -p radiosity --example bench_modeling -- csg DIR 5
//! ```

use glam::DVec3;
use radiosity::modeling::csg::{boolean, Operation};
use radiosity::modeling::implicit::{mesh_function, mesh_samples, Grid};
use radiosity::modeling::primitives::icosphere;
use radiosity::modeling::trimesh::TriMesh;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::new();
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        out = Some(f());
        times.push(t.elapsed().as_secs_f64());
    }
    (median(times), out.expect("at least one run"))
}

/// The benchmark sphere: |p| − 0.75 on `points`³ samples of [−1, 1]³ (as the Python side).
fn implicit(points: usize, runs: usize) {
    let cells = points - 1;
    let h = 2.0 / cells as f64;
    let grid = Grid {
        origin: DVec3::splat(-1.0),
        spacing: DVec3::splat(h),
        cells: [cells; 3],
    };
    let f = |p: DVec3| p.length() - 0.75;
    let mut values = Vec::with_capacity(points * points * points);
    for k in 0..points {
        for j in 0..points {
            for i in 0..points {
                values.push(f(grid.point(i, j, k)));
            }
        }
    }
    let (mesh_only, m) = time(runs, || mesh_samples(&grid, &values));
    let (with_sampling, m2) = time(runs, || mesh_function(&f, grid.origin, DVec3::ONE, cells as u32));
    println!(
        "{{\"points\": {points}, \"triangles\": {}, \"vertices\": {}, \"mesh_samples_s\": {mesh_only:.4}, \
         \"mesh_function_s\": {with_sampling:.4}, \"mesh_function_triangles\": {}, \"threads\": {}}}",
        m.triangles.len(),
        m.positions.len(),
        m2.triangles.len(),
        rayon::current_num_threads()
    );
}

fn write_npy<T: npyz::Serialize + npyz::AutoSerialize + Copy>(path: &Path, shape: &[u64], data: &[T]) {
    let mut out = Vec::new();
    {
        use npyz::WriterBuilder;
        let mut w = npyz::WriteOptions::<T>::new()
            .default_dtype()
            .shape(shape)
            .writer(&mut out)
            .begin_nd()
            .expect("npy header");
        w.extend(data.iter().copied()).expect("npy data");
        w.finish().expect("npy end");
    }
    std::fs::write(path, out).expect("write npy");
}

fn read_mesh(dir: &Path, name: &str) -> TriMesh {
    let pos: Vec<f64> = npyz::NpyFile::new(&std::fs::read(dir.join(format!("{name}_pos.npy"))).expect("read")[..])
        .expect("npy")
        .into_vec()
        .expect("f64");
    let tri: Vec<u32> = npyz::NpyFile::new(&std::fs::read(dir.join(format!("{name}_tri.npy"))).expect("read")[..])
        .expect("npy")
        .into_vec()
        .expect("u32");
    TriMesh::new(
        pos.chunks_exact(3).map(|p| DVec3::new(p[0], p[1], p[2])).collect(),
        tri.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    )
}

/// Two icospheres of 81,920 triangles, radius 1, the second moved by (0.6, 0.35, 0.2).
fn export(dir: &Path) {
    std::fs::create_dir_all(dir).expect("create dir");
    let (v, t) = icosphere(6);
    for (name, offset) in [("a", DVec3::ZERO), ("b", DVec3::new(0.6, 0.35, 0.2))] {
        let pos: Vec<f64> = v.iter().flat_map(|p| (*p + offset).to_array()).collect();
        let tri: Vec<u32> = t.iter().flatten().copied().collect();
        write_npy(&dir.join(format!("{name}_pos.npy")), &[v.len() as u64, 3], &pos);
        write_npy(&dir.join(format!("{name}_tri.npy")), &[t.len() as u64, 3], &tri);
    }
}

fn csg(dir: &Path, runs: usize) {
    let a = read_mesh(dir, "a");
    let b = read_mesh(dir, "b");
    let mut fields = vec![format!(
        "\"input_triangles\": [{}, {}]",
        a.triangles.len(),
        b.triangles.len()
    )];
    let (check, _) = time(runs, || {
        radiosity::modeling::csg::check_solid("a", &a).expect("closed");
        radiosity::modeling::csg::check_solid("b", &b).expect("closed")
    });
    fields.push(format!("\"input_checks_s\": {check:.4}"));
    for op in [Operation::Union, Operation::Difference, Operation::Intersection] {
        let operands = [("a", a.clone()), ("b", b.clone())];
        let (s, m) = time(runs, || boolean(op, &operands).expect("csg"));
        fields.push(format!(
            "\"{}\": {{\"s\": {s:.4}, \"triangles\": {}, \"volume\": {:.6}}}",
            op.as_str(),
            m.triangles.len(),
            m.volume()
        ));
    }
    fields.push(format!("\"threads\": {}", rayon::current_num_threads()));
    println!("{{{}}}", fields.join(", "));
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.to_string());
    match arg(0, "").as_str() {
        "implicit" => implicit(
            arg(1, "360").parse().expect("points"),
            arg(2, "5").parse().expect("runs"),
        ),
        "export" => export(Path::new(&arg(1, "target/bench-modeling"))),
        "csg" => csg(
            Path::new(&arg(1, "target/bench-modeling")),
            arg(2, "5").parse().expect("runs"),
        ),
        _ => {
            eprintln!("usage: bench_modeling implicit POINTS RUNS | export DIR | csg DIR RUNS");
            std::process::exit(2);
        }
    }
}
