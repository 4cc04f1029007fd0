//! Prints per-surface statistics of a solved scene: exposed fraction, mean row sum, mean radiosity.
//! Usage: cargo run --release -p radiosity --example surface_stats [SCENE]
fn main() {
    let scene = match std::env::args().nth(1) {
        Some(p) => radiosity::scene::load(std::path::Path::new(&p)).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        }),
        None => radiosity::scene::cornell_box(),
    };
    let solved = radiosity::pipeline::solve_scene(&scene, &radiosity::progress::Silent).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let el = &solved.elements;
    let ff = &solved.form_factors;
    let b = &solved.solution.radiosity;
    let bands = el.bands;
    println!(
        "{:<22} {:>6} {:>8} {:>8} mean B per band",
        "surface", "elems", "exposed", "rowsum"
    );
    for (si, s) in solved.surfaces.surfaces.iter().enumerate() {
        let r = el.surface_start[si] as usize..el.surface_start[si + 1] as usize;
        let area: f64 = r.clone().map(|i| el.area[i]).sum();
        let exposed: f64 = r.clone().map(|i| el.area[i] * ff.exposed[i]).sum::<f64>() / area;
        let rows: f64 = r.clone().map(|i| ff.area[i] * ff.row_sum(i)).sum::<f64>() / (area * exposed).max(1e-300);
        let mean: Vec<String> = (0..bands)
            .map(|k| {
                format!(
                    "{:.3}",
                    r.clone().map(|i| ff.area[i] * b[i * bands + k]).sum::<f64>() / (area * exposed).max(1e-300)
                )
            })
            .collect();
        println!(
            "{:<22} {:>6} {:>8.4} {:>8.4} {}",
            scene.objects[s.object].name,
            r.len(),
            exposed,
            rows,
            mean.join(" ")
        );
    }
    // energy balance per band: emitted = absorbed + escaped through openings
    for k in 0..bands {
        let (mut emitted, mut absorbed, mut escaped) = (0.0, 0.0, 0.0);
        for i in 0..el.len() {
            let a = ff.area[i];
            let h: f64 = (0..el.len()).map(|j| ff.f(i, j) * b[j * bands + k]).sum();
            emitted += a * el.emission[i * bands + k];
            absorbed += a * (1.0 - el.reflectance[i * bands + k]) * h;
            escaped += a * b[i * bands + k] * (1.0 - ff.row_sum(i));
        }
        println!(
            "band {k}: emitted {emitted:.4e}, absorbed {:.1}%, escaped {:.1}%, balance error {:.1e}",
            100.0 * absorbed / emitted,
            100.0 * escaped / emitted,
            (emitted - absorbed - escaped).abs() / emitted
        );
    }
}
