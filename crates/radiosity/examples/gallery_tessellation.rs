//! Times the adaptive tessellation of examples/gallery.toml (scene loading excluded): every
//! generated object meshed within its tolerances and turned into surfaces, as `render` does.
//!
//! cargo run --release -p radiosity --example gallery_tessellation [-- SCENE [RUNS]]

use radiosity::scene::Shape;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "examples/gallery.toml".into());
    let runs: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(11);
    let scene = match radiosity::scene::load(std::path::Path::new(&path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    // Step: per-object triangle counts
    let mut total = 0;
    for obj in &scene.objects {
        if let Shape::Generated { generator, tolerance } = &obj.shape {
            let m = &obj.transform.matrix3;
            let scale = m.x_axis.length().max(m.y_axis.length()).max(m.z_axis.length());
            let t0 = Instant::now();
            let mesh = generator.mesh(tolerance, scale).expect("gallery objects mesh");
            let dt = t0.elapsed().as_secs_f64();
            total += mesh.triangles.len();
            println!(
                "{:>16}  {:>6} triangles  {:>8.2} ms",
                obj.name,
                mesh.triangles.len(),
                dt * 1e3
            );
        }
    }
    // Step: the whole build, median of `runs`
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            let s = radiosity::pipeline::surfaces(&scene).expect("gallery builds");
            std::hint::black_box(s);
            t0.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let surfaces = radiosity::pipeline::surfaces(&scene)
        .expect("gallery builds")
        .surfaces
        .len();
    println!(
        "{path}: {total} generated triangles, {surfaces} surfaces; modeling::build median {:.1} ms over {runs} runs (min {:.1}, max {:.1})",
        times[runs / 2] * 1e3,
        times[0] * 1e3,
        times[runs - 1] * 1e3
    );
}
