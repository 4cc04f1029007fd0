//! End-to-end Cornell box benchmark: scene → image, and each stage alone.
use criterion::{criterion_group, criterion_main, Criterion};
use radiosity::pipeline::{render_solved, solve_scene};
use radiosity::progress::Silent;

fn cornell(c: &mut Criterion) {
    let scene = radiosity::scene::cornell_box();
    let mut g = c.benchmark_group("cornell");
    g.sample_size(10);
    g.bench_function("end_to_end_512", |b| {
        b.iter(|| {
            let mut solved = solve_scene(&scene, &Silent).unwrap();
            render_solved(&scene, &mut solved, &Silent).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, cornell);
criterion_main!(benches);
