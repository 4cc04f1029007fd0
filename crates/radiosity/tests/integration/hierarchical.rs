//! Hierarchical radiosity against the dense solution, closed forms and itself.

use glam::DVec3;
use radiosity::mesh::{self, Cell};
use radiosity::pipeline::{self, Solved};
use radiosity::progress::Silent;
use radiosity::scene::{self, Scene, SolverMethod};

/// Exposed-area-weighted mean radiosity per surface and band.
fn surface_means(s: &Solved) -> Vec<Vec<f64>> {
    let bands = s.elements.bands;
    let ns = s.surfaces.surfaces.len();
    let mut sum = vec![vec![0.0; bands]; ns];
    let mut w = vec![0.0; ns];
    for i in 0..s.elements.len() {
        let k = s.elements.surface[i] as usize;
        let a = s.form_factors.area[i];
        w[k] += a;
        for b in 0..bands {
            sum[k][b] += a * s.solution.radiosity[i * bands + b];
        }
    }
    sum.into_iter()
        .zip(w)
        .map(|(v, w)| v.into_iter().map(|x| x / w.max(1e-300)).collect())
        .collect()
}

fn solve(mut scene: Scene, method: SolverMethod) -> Solved {
    scene.solver.method = method;
    pipeline::solve_scene(&scene, &Silent).unwrap()
}

use radiosity::testing::furnace;

/// The tolerance the oracle works to is relative to each receiver's radiosity, floored at a
/// tenth of the scene's mean; per-surface means are held to 1% where a surface is at least that
/// bright, and to 1% of a tenth of the mean (the oracle's floor) where it is darker.
#[test]
fn cornell_box_agrees_with_the_dense_solution_per_surface() {
    let mut scene = scene::cornell_box();
    scene.hierarchical.tolerance = 0.015;
    let dense = solve(scene.clone(), SolverMethod::GaussSeidel);
    let hier = solve(scene, SolverMethod::Hierarchical);
    let h = hier.hierarchy.expect("a hierarchical solve reports its hierarchy");
    assert!(h.links > 0 && h.leaves as usize == hier.elements.len());
    let (d, hm) = (surface_means(&dense), surface_means(&hier));
    let area: f64 = dense.form_factors.area.iter().sum();
    let mean: f64 = (0..dense.elements.len())
        .map(|i| dense.form_factors.area[i] * dense.solution.radiosity[i * 3 + 1])
        .sum::<f64>()
        / area;
    let mut worst: f64 = 0.0;
    for (k, (dv, hv)) in d.iter().zip(&hm).enumerate() {
        for b in 0..dv.len() {
            let scale = dv[b].max(0.1 * mean);
            let rel = (hv[b] - dv[b]).abs() / scale;
            eprintln!(
                "surface {k} band {b}: dense {:.5} hierarchical {:.5} ({:.3}%)",
                dv[b],
                hv[b],
                100.0 * rel
            );
            worst = worst.max(rel);
        }
    }
    assert!(worst < 0.01, "worst per-surface difference {:.3}%", 100.0 * worst);
}

#[test]
fn furnace_gives_e_over_one_minus_rho() {
    // closed room, every wall emits E and reflects ρ: B = E / (1 − ρ) everywhere
    let mut scene = furnace(0.5, 1.0, 0.1);
    scene.hierarchical.tolerance = 0.05;
    let s = solve(scene, SolverMethod::Hierarchical);
    let b = &s.solution.radiosity;
    let a = &s.form_factors.area;
    let mean = b.iter().zip(a).map(|(b, a)| b * a).sum::<f64>() / a.iter().sum::<f64>();
    assert!((mean - 2.0).abs() < 2.0 * 0.002, "mean {mean}");
    let worst = b.iter().map(|&v| (v - 2.0).abs() / 2.0).fold(0.0, f64::max);
    // the aggregate oracle keeps every element within a few tolerances
    assert!(worst < 0.1, "worst element off by {:.2}%", 100.0 * worst);
    assert!(s.solution.converged);
}

/// At high albedo a receiver's light is (1 − ρ)⁻¹ times what its factors' errors make of it,
/// so a closed furnace holds only if every leaf's factors sum to one: they are scaled to, where
/// a leaf's closure rays all meet a surface (solve/hierarchical/closure.rs). The solve's own
/// tolerance (1e-6 of the change per sweep) leaves about 1e-6 / (1 − ρ) of the answer.
#[test]
fn furnace_holds_at_albedo_0_9_and_0_99() {
    for rho in [0.9, 0.99] {
        let s = solve(furnace(rho, 1.0, 0.1), SolverMethod::Hierarchical);
        let expected = 1.0 / (1.0 - rho);
        let b = &s.solution.radiosity;
        let a = &s.form_factors.area;
        // the energy balance: the light leaving is what is emitted, times 1 / (1 − ρ)
        let power = b.iter().zip(a).map(|(b, a)| b * a).sum::<f64>();
        let emitted = a.iter().sum::<f64>();
        assert!(
            (power / emitted / expected - 1.0).abs() < 1e-3,
            "ρ = {rho}: power {power}, emitted {emitted} × {expected}"
        );
        let worst = b.iter().map(|&v| (v - expected).abs() / expected).fold(0.0, f64::max);
        assert!(worst < 1e-3, "ρ = {rho}: worst element off by {:.3}%", 100.0 * worst);
        assert!(s.solution.converged);
    }
}

/// A closed room at ρ = 0.9 with a lamp, a sphere and a table: the light leaving all surfaces is
/// the lamp's, times 1 / (1 − ρ), and each object's mean radiosity is the dense solution's.
#[test]
fn closed_room_at_high_albedo_keeps_its_light_and_agrees_with_the_dense_solution() {
    let text = r#"
[camera]
eye = [2, 1.5, 4.6]
look_at = [2, 1.2, 0]
fov = 60
resolution = [32, 24]
[materials]
wall = { reflectance = 0.9 }
light = { reflectance = 0.9, emission = 10 }
[meshing]
element_size = 0.25
[[objects]]
name = "room"
type = "box"
material = "wall"
min = [0, 0, 0]
max = [4, 3, 5]
inward = true
[[objects]]
name = "lamp"
type = "polygon"
material = "light"
vertices = [[1.5, 2.99, 2], [2.5, 2.99, 2], [2.5, 2.99, 3], [1.5, 2.99, 3]]
[[objects]]
name = "ball"
type = "sphere"
material = "wall"
radius = 0.5
transform = { translate = [1.2, 0.5, 2.5] }
[[objects]]
name = "table"
type = "box"
material = "wall"
min = [2.5, 0, 1.5]
max = [3.5, 0.8, 2.5]
"#;
    let scene = scene::parse_str(text, "room.toml", None).unwrap();
    let dense = solve(scene.clone(), SolverMethod::GaussSeidel);
    let hier = solve(scene, SolverMethod::Hierarchical);
    // the closure rays of the closed room meet a surface (but for the gap over the lamp), and
    // the links' factors (before closure scales them to one) cover the leaves' views to within
    // the oracle's errors
    let stats = hier.hierarchy.unwrap();
    eprintln!(
        "factor sums {:.4}, closure rays {:.4}",
        stats.mean_factor_sum, stats.mean_closure_hits
    );
    assert!(stats.mean_closure_hits > 0.99, "{}", stats.mean_closure_hits);
    assert!(
        (stats.mean_factor_sum - stats.mean_closure_hits).abs() < 0.02,
        "{}",
        stats.mean_factor_sum
    );
    let per_object = |s: &Solved| {
        let mut sum = vec![(0.0, 0.0); s.surfaces.objects.len()];
        for i in 0..s.elements.len() {
            let o = s.surfaces.surfaces[s.elements.surface[i] as usize].object;
            let a = s.form_factors.area[i];
            sum[o].0 += a * s.solution.radiosity[i];
            sum[o].1 += a;
        }
        sum
    };
    let (d, h) = (per_object(&dense), per_object(&hier));
    let emitted = 10.0 * h[1].1;
    for (name, s) in [("dense", &d), ("hierarchical", &h)] {
        let power: f64 = s.iter().map(|x| x.0).sum();
        let ratio = power / (emitted / (1.0 - 0.9));
        eprintln!("{name}: power {power:.4}, {ratio:.5} of the emitted light times 1 / (1 − ρ)");
        assert!((ratio - 1.0).abs() < 0.01, "{name}: {ratio}");
    }
    for (o, name) in ["room", "lamp", "ball", "table"].iter().enumerate() {
        let (bd, bh) = (d[o].0 / d[o].1, h[o].0 / h[o].1);
        eprintln!("{name}: dense {bd:.5}, hierarchical {bh:.5}");
        assert!((bh / bd - 1.0).abs() < 0.015, "{name}: dense {bd}, hierarchical {bh}");
    }
}

/// A leaf buried but for a sliver gathers light only from that sliver (visibility.rs): a strap
/// through a closed slab, all but its end inside, faces a wall that passes through the slab's
/// bottom. Rays between their points inside the slab meet nothing, and counted as seen, the
/// light the two exchange inside the slab was divided by the strap's exposed area: a leaf's
/// factors summed to 1.55 (the FlightHelmet's layered parts to 30 and more, and that solve ran
/// to infinity before the sums were capped).
#[test]
fn a_partly_buried_leaf_gathers_no_more_than_its_exposed_part_sees() {
    let text = r#"
[camera]
eye = [0, 1.5, -3.5]
look_at = [0, 0.6, 0]
fov = 50
resolution = [16, 16]
[solver]
method = "hierarchical"
[meshing]
element_size = 2.0
[materials]
wall = { reflectance = 0.5 }
light = { reflectance = 0, emission = 10 }
[[objects]]
name = "room"
type = "box"
min = [-2, 0, -2]
max = [2, 3, 2]
inward = true
material = "wall"
[[objects]]
name = "light"
type = "polygon"
material = "light"
vertices = [[-0.5, 2.99, -0.5], [0.5, 2.99, -0.5], [0.5, 2.99, 0.5], [-0.5, 2.99, 0.5]]
[[objects]]
name = "slab"
type = "box"
min = [-0.5, 0.5, -0.5]
max = [0.5, 0.7, 0.5]
material = "wall"
[[objects]]
name = "strap"
type = "polygon"
material = "wall"
vertices = [[-0.3, 0.6, 0.4], [0.6, 0.6, 0.4], [0.6, 0.6, -0.4], [-0.3, 0.6, -0.4]]
[[objects]]
name = "wall"
type = "polygon"
material = "wall"
vertices = [[-0.32, 0.4, -0.4], [-0.32, 0.69, -0.4], [-0.32, 0.69, 0.4], [-0.32, 0.4, 0.4]]
"#;
    let scene = scene::parse_str(text, "strap.toml", None).unwrap();
    let s = solve(scene, SolverMethod::Hierarchical);
    let h = s.hierarchy.expect("a hierarchical solve");
    // 1.17 here: the exposed fraction the solve divides by comes from the 6 × 6 burial points
    // of the strap, its rays from burial tests at their own points
    assert!(
        h.largest_factor_sum < 1.25,
        "a leaf's factors summed to {} ({} leaves above 1.1)",
        h.largest_factor_sum,
        h.overfull_leaves
    );
    assert!(s.solution.radiosity.iter().all(|b| b.is_finite() && *b >= 0.0));
}

#[test]
fn same_result_whatever_the_thread_count() {
    let mut scene = furnace(0.6, 1.0, 0.125);
    scene.hierarchical.tolerance = 0.1;
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| solve(scene.clone(), SolverMethod::Hierarchical))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.solution.radiosity, b.solution.radiosity);
    assert_eq!(a.hierarchy.unwrap().links, b.hierarchy.unwrap().links);
    assert_eq!(a.elements.vertices, b.elements.vertices);
}

#[test]
fn auto_picks_dense_for_small_scenes_and_hierarchical_for_large_ones() {
    let mut small = scene::cornell_box();
    small.solver.method = SolverMethod::Auto;
    let surfaces = radiosity::pipeline::surfaces(&small).unwrap();
    let c = pipeline::choose(&small, &surfaces);
    assert_eq!(c.method, SolverMethod::GaussSeidel, "{}", c.reason);
    let mut large = small.clone();
    large.element_size = Some(3.0);
    for o in &mut large.objects {
        o.element_size = None;
    }
    let surfaces = radiosity::pipeline::surfaces(&large).unwrap();
    let c = pipeline::choose(&large, &surfaces);
    assert_eq!(c.method, SolverMethod::Hierarchical, "{}", c.reason);
    assert!(
        c.reason.contains("elements"),
        "the reason names the element count: {}",
        c.reason
    );
}

/// A quad split into four next to an unsplit neighbour: the shared edge's midpoint is a hanging
/// vertex, and the display interpolates the same value there from both sides.
#[test]
fn t_junctions_are_continuous_in_the_display() {
    let scene = scene::parse_str(
        r#"
[camera]
eye = [1, 0.5, 3]
look_at = [1, 0.5, 0]
resolution = [8, 8]
fov = 40
[materials.m]
reflectance = 0.5
[[objects]]
type = "polygon"
vertices = [[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]]
material = "m"
"#,
        "t.toml",
        None,
    )
    .unwrap();
    let surfaces = radiosity::pipeline::surfaces(&scene).unwrap();
    let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
    let quad = |x0: f64, y0: f64, s: f64| Cell {
        surface: 0,
        quad: [p(x0, y0), p(x0 + s, y0), p(x0 + s, y0 + s), p(x0, y0 + s)],
        triangle: false,
    };
    // left: one unit quad; right: four half quads
    let cells = vec![
        quad(0.0, 0.0, 1.0),
        quad(1.0, 0.0, 0.5),
        quad(1.5, 0.0, 0.5),
        quad(1.0, 0.5, 0.5),
        quad(1.5, 0.5, 0.5),
    ];
    let el = mesh::from_cells(&surfaces, &scene.materials, scene.bands, &cells).unwrap();
    assert_eq!(el.len(), 5);
    assert_eq!(
        el.vertices.len(),
        4 + 9 - 2,
        "corners shared, one hanging vertex at (1, 0.5)"
    );
    assert_eq!(el.hanging.len(), 1);
    let [h, a, b] = el.hanging[0];
    assert!((el.vertices[h as usize] - p(1.0, 0.5)).length() < 1e-12);
    assert!((el.vertices[a as usize] + el.vertices[b as usize] - 2.0 * p(1.0, 0.5)).length() < 1e-12);
    // values: the big quad dark, the small ones bright
    let values = vec![0.0, 1.0, 1.0, 1.0, 1.0];
    let v = mesh::vertex_values(&el, &values, &[1.0; 5]);
    let interpolated_on_big_edge = 0.5 * (v[a as usize] + v[b as usize]);
    assert!((v[h as usize] - interpolated_on_big_edge).abs() < 1e-12);
}

/// The links grow more slowly than n·log n across three sizes of the generated office (2, 4 and
/// 8 rooms at 1 m elements): once every room sees its neighbours through the doors, a room more
/// adds links in proportion. (Measured at 0.8 m: 221.6, 217.4 and 229.9 links per leaf for
/// 2,331, 4,662 and 9,821 leaves; at 0.25 m, 560 and 575 for 22,868 and 109,098 leaves.)
#[test]
fn links_grow_more_slowly_than_n_log_n() {
    let mut sizes = Vec::new();
    for rooms in [2, 4, 8] {
        let text = radiosity::generate::office(rooms, 1.0, 0).unwrap();
        let mut s = scene::parse_str(&text, "office.toml", None).unwrap();
        s.solver.method = SolverMethod::Hierarchical;
        let solved = pipeline::solve_scene(&s, &Silent).unwrap();
        let h = solved.hierarchy.unwrap();
        eprintln!(
            "{rooms} rooms: {} leaves, {} links, {:.1} per leaf",
            h.leaves,
            h.links,
            h.links as f64 / h.leaves as f64
        );
        sizes.push((h.leaves as f64, h.links as f64));
    }
    let nlogn = |n: f64| n * n.ln();
    for w in sizes.windows(2) {
        let ((n0, l0), (n1, l1)) = (w[0], w[1]);
        assert!(n1 > 1.5 * n0, "the office did not grow: {n0} → {n1} leaves");
        assert!(
            l1 / l0 < nlogn(n1) / nlogn(n0),
            "links grew {:.3}× for {:.3}× the n·log n",
            l1 / l0,
            nlogn(n1) / nlogn(n0)
        );
    }
}

/// A room with a lamp and, on the floor, a `k` × `k` field of small cubes and a ball of
/// `segments` facets: small surfaces that see each other, as the parts of a model do.
fn field_scene(k: usize, segments: (u32, u32), clusters: bool) -> Scene {
    let mut text = format!(
        r#"
[camera]
eye = [2, 1.5, 4.6]
look_at = [2, 1.2, 0]
fov = 60
resolution = [32, 24]
[materials]
wall = {{ reflectance = 0.8 }}
light = {{ reflectance = 0.8, emission = 10 }}
[meshing]
element_size = 1.0
[solver]
method = "hierarchical"
[hierarchical]
clusters = {clusters}
[[objects]]
name = "room"
type = "box"
material = "wall"
min = [0, 0, 0]
max = [4, 3, 5]
inward = true
[[objects]]
name = "lamp"
type = "polygon"
material = "light"
vertices = [[1.5, 2.99, 2], [2.5, 2.99, 2], [2.5, 2.99, 3], [1.5, 2.99, 3]]
[[objects]]
name = "ball"
type = "sphere"
material = "wall"
radius = 0.4
segments = [{}, {}]
transform = {{ translate = [3.4, 0.4, 4.2] }}
"#,
        segments.0, segments.1
    );
    let s = 2.0 / k as f64;
    for i in 0..k {
        for j in 0..k {
            let (x, z) = (0.4 + i as f64 * s, 1.0 + j as f64 * s);
            text += &format!(
                "[[objects]]\nname = \"cube{}\"\ntype = \"box\"\nmaterial = \"wall\"\nmin = [{x}, 0, {z}]\nmax = [{}, {}, {}]\n",
                i * k + j,
                x + 0.6 * s,
                0.6 * s,
                z + 0.6 * s
            );
        }
    }
    scene::parse_str(&text, "field.toml", None).unwrap()
}

/// Exposed-area-weighted mean radiosity of each named object (band 0) and the total Σ A·B.
fn object_means(s: &Solved) -> (std::collections::BTreeMap<String, f64>, f64) {
    let mut sum: std::collections::BTreeMap<String, (f64, f64)> = Default::default();
    let mut power = 0.0;
    for i in 0..s.elements.len() {
        let o = s.surfaces.surfaces[s.elements.surface[i] as usize].object;
        let name = s.surfaces.objects[o].trim_end_matches(char::is_numeric).to_string();
        let (a, b) = (s.form_factors.area[i], s.solution.radiosity[i * s.elements.bands]);
        let e = sum.entry(name).or_default();
        e.0 += a * b;
        e.1 += a;
        power += a * b;
    }
    (sum.into_iter().map(|(k, (ab, a))| (k, ab / a)).collect(), power)
}

/// Clusters change which pairs are examined, not the answer: the clustered solution of a field
/// of cubes and a ball agrees with the one from every pair of roots, per object within the
/// tolerance (0.05) and in total power within 1%. (Before closure was bounded, the clustered
/// one grew to 1e13 here: a leaf whose cluster links summed far from one was scaled by the
/// inverse of its sum.)
#[test]
fn clustered_and_unclustered_solutions_agree_within_the_tolerance() {
    let solve = |clusters| pipeline::solve_scene(&field_scene(10, (8, 16), clusters), &Silent).unwrap();
    let (with, without) = (solve(true), solve(false));
    let ((mw, pw), (mo, po)) = (object_means(&with), object_means(&without));
    for (name, b) in &mo {
        let r = mw[name] / b;
        eprintln!("{name}: clustered {:.5}, root pairs {b:.5} ({r:.4})", mw[name]);
        assert!((r - 1.0).abs() < 0.05, "{name}: {r}");
    }
    eprintln!("power: clustered {pw:.4}, root pairs {po:.4}");
    assert!((pw / po - 1.0).abs() < 0.01, "{pw} {po}");
}

/// The faces in the folds of a layered part (a stack of six thin slabs 4 mm apart, each face
/// cut into many roots, so the stack is linked as clusters) see mostly their neighbours. A
/// cluster link's light is shared among its roots by their openness (cluster_openness.rs), so
/// those faces gather about what the root pairs give them: per surface within 20%. (Shared by
/// projected area alone, the gap faces came out 43% and 32% too bright here.)
#[test]
fn the_folds_of_a_clustered_part_gather_what_the_root_pairs_give_them() {
    let mut text = String::from(
        r#"
[camera]
eye = [0.5, 1.2, 2.8]
look_at = [0.5, 0.5, 0.5]
fov = 50
resolution = [8, 8]
[meshing]
element_size = 0.1
[materials]
wall = { reflectance = 0.8 }
light = { reflectance = 0, emission = 10 }
part = { reflectance = 0.7 }
[hierarchical]
root_size = 0.05
[[objects]]
name = "room"
type = "box"
material = "wall"
min = [0, 0, 0]
max = [1, 1, 1]
inward = true
[[objects]]
name = "light"
type = "polygon"
material = "light"
vertices = [[0.4, 0.99, 0.4], [0.6, 0.99, 0.4], [0.6, 0.99, 0.6], [0.4, 0.99, 0.6]]
"#,
    );
    for i in 0..6 {
        let y = 0.3 + 0.012 * i as f64;
        text += &format!(
            "[[objects]]\nname = \"slab{i}\"\ntype = \"box\"\nmaterial = \"part\"\nmin = [0.3, {y:.3}, 0.3]\nmax = [0.7, {:.3}, 0.7]\n",
            y + 0.008
        );
    }
    let solve = |clusters: bool| {
        let mut scene = scene::parse_str(&text, "stack.toml", None).unwrap();
        scene.hierarchical.clusters = Some(clusters);
        solve(scene, SolverMethod::Hierarchical)
    };
    let (with, without) = (solve(true), solve(false));
    let pairs = |s: &Solved| s.hierarchy.as_ref().unwrap().pairs;
    assert_ne!(pairs(&with), pairs(&without), "the stack was not clustered");
    let (mw, mo) = (surface_means(&with), surface_means(&without));
    let mut worst: f64 = 0.0;
    for (k, (w, o)) in mw.iter().zip(&mo).enumerate() {
        let r = w[0] / o[0];
        eprintln!("surface {k}: clustered {:.5}, root pairs {:.5} ({r:.3})", w[0], o[0]);
        worst = worst.max((r - 1.0).abs());
    }
    assert!(worst < 0.2, "a surface differs by {worst}");
}

/// With clusters, the work grows about linearly with the input polygons: as the ball's facets
/// grow 4× twice, the pairs examined and the links grow by at most 1.3 × 4 (without clusters
/// the pairs of roots alone would grow 16×).
#[test]
fn with_clusters_pairs_and_links_grow_about_linearly_in_the_input_polygons() {
    let mut counts = Vec::new();
    for segments in [(8, 16), (16, 32), (32, 64)] {
        let solved = pipeline::solve_scene(&field_scene(2, segments, true), &Silent).unwrap();
        let h = solved.hierarchy.unwrap();
        eprintln!("{segments:?}: {} roots, {} pairs, {} links", h.roots, h.pairs, h.links);
        counts.push((h.roots as f64, h.pairs as f64, h.links as f64));
    }
    for w in counts.windows(2) {
        let ((r0, p0, l0), (r1, p1, l1)) = (w[0], w[1]);
        assert!(r1 > 3.0 * r0, "the ball did not grow: {r0} → {r1} roots");
        let grow = r1 / r0;
        assert!(
            p1 / p0 < 1.3 * grow,
            "pairs grew {:.2}× for {grow:.2}× the roots",
            p1 / p0
        );
        assert!(
            l1 / l0 < 1.3 * grow,
            "links grew {:.2}× for {grow:.2}× the roots",
            l1 / l0
        );
    }
}

#[test]
fn a_long_hierarchical_solve_is_announced_with_its_expected_time() {
    let rate = pipeline::HIERARCHICAL_LEAVES_PER_CPU_SECOND;
    // at the measured rate: 3,000 leaves per CPU-second at tolerance 0.05, shared by the threads
    assert!((pipeline::expected_hierarchical_seconds(6e6, 0.05, 2) - 3e6 / rate).abs() < 1e-6);
    // a larger tolerance is faster
    assert!(
        pipeline::expected_hierarchical_seconds(6e6, 0.2, 2) < pipeline::expected_hierarchical_seconds(6e6, 0.05, 2)
    );
    assert_eq!(pipeline::long_hierarchical_warning(1.9e6, 10, 0.05, 2), None);
    // 24 million elements on 2 threads: 4,000 s, about 67 minutes
    let w = pipeline::long_hierarchical_warning(24e6, 1200, 0.05, 2).unwrap();
    assert!(w.contains("24,000,000 elements") && w.contains("1,200 surfaces"), "{w}");
    assert!(w.contains("expected about 67 minutes on 2 threads (an estimate"), "{w}");
    let w = pipeline::long_hierarchical_warning(3e6, 10, 0.05, 16).unwrap();
    assert!(w.contains("expected about 62 seconds on 16 threads"), "{w}");
    let w = pipeline::long_hierarchical_warning(1e9, 10, 0.05, 1).unwrap();
    assert!(w.contains("expected about 92.6 hours on 1 thread "), "{w}");
}

/// An open courtyard lit from above (a Sponza in miniature): a 10 × 10 × 6 m room whose roof
/// has a 4 × 4 m opening with a sky panel over it (10 units, facing down), a gallery ceiling at
/// 3 m around a 6 × 6 m court, eight columns, all ρ = 0.65, element size 0.5 (2,480 elements).
/// The sky panel is 0.5 m above the opening, so light leaves between them: the scene is open
/// and closure scales nothing. Most of what the floor, the galleries and the columns receive
/// comes through the opening past the roof's and the galleries' edges: pairs a probe could drop
/// as hidden when few of their rays pass. The hierarchical solution (with and without clusters)
/// must keep the dense one's light: measured +2.0% in total, each object from +0.7% (the
/// gallery tops) to +4.3% (the galleries' undersides, lit only by bounces), the same with
/// clusters; the light losses reported on real models were 6–23%.
#[test]
fn an_open_courtyard_lit_through_its_roof_keeps_the_dense_solutions_light() {
    let (l, h, g0, g1, a, b) = (10.0, 6.0, 2.0, 8.0, 3.0, 7.0);
    let mut text = String::from(
        "[camera]\neye = [1, 1.6, 1]\nlook_at = [6, 2.5, 6]\nfov = 70\nresolution = [32, 24]\n\
         [materials]\nstone = { reflectance = 0.65 }\nsky = { reflectance = 0, emission = 10 }\n\
         [meshing]\nelement_size = 0.5\n",
    );
    // names end in a serial number (unique, and object_means groups them without it)
    let mut serial = 0;
    let mut poly = |name: &str, material: &str, v: [[f64; 3]; 4]| {
        serial += 1;
        text += &format!(
            "[[objects]]\nname = \"{name}{serial}\"\ntype = \"polygon\"\nmaterial = \"{material}\"\nvertices = {v:?}\n"
        );
    };
    // a horizontal rectangle facing up (counter-clockwise seen from above) or down
    let flat = |x0: f64, x1: f64, z0: f64, z1: f64, y: f64, up: bool| {
        let v = [[x0, y, z1], [x1, y, z1], [x1, y, z0], [x0, y, z0]];
        if up {
            v
        } else {
            [v[3], v[2], v[1], v[0]]
        }
    };
    poly("floor", "stone", flat(0.0, l, 0.0, l, 0.0, true));
    poly(
        "wall-x",
        "stone",
        [[0.0, h, 0.0], [0.0, h, l], [0.0, 0.0, l], [0.0, 0.0, 0.0]],
    );
    poly("wall-x", "stone", [[l, h, l], [l, h, 0.0], [l, 0.0, 0.0], [l, 0.0, l]]);
    poly(
        "wall-z",
        "stone",
        [[l, h, 0.0], [0.0, h, 0.0], [0.0, 0.0, 0.0], [l, 0.0, 0.0]],
    );
    poly("wall-z", "stone", [[0.0, h, l], [l, h, l], [l, 0.0, l], [0.0, 0.0, l]]);
    for (x0, x1, z0, z1) in [(0.0, l, 0.0, a), (0.0, l, b, l), (0.0, a, a, b), (b, l, a, b)] {
        poly("roof", "stone", flat(x0, x1, z0, z1, h, false));
    }
    for (x0, x1, z0, z1) in [(0.0, l, 0.0, g0), (0.0, l, g1, l), (0.0, g0, g0, g1), (g1, l, g0, g1)] {
        poly("gallery-under", "stone", flat(x0, x1, z0, z1, 3.0, false));
        poly("gallery-top", "stone", flat(x0, x1, z0, z1, 3.01, true));
    }
    poly("sky", "sky", flat(a, b, a, b, h + 0.5, false));
    for (k, x) in [2.0, 4.0, 6.0, 8.0].into_iter().enumerate() {
        for (j, z) in [2.0, 8.0].into_iter().enumerate() {
            text += &format!(
                "[[objects]]\nname = \"column{}\"\ntype = \"box\"\nmaterial = \"stone\"\nmin = [{}, 0, {}]\nmax = [{}, 3, {}]\n",
                2 * k + j,
                x - 0.2,
                z - 0.2,
                x + 0.2,
                z + 0.2
            );
        }
    }
    let scene = scene::parse_str(&text, "courtyard.toml", None).unwrap();
    let dense = solve(scene.clone(), SolverMethod::GaussSeidel);
    let (md, pd) = object_means(&dense);
    for clusters in [false, true] {
        let mut s = scene.clone();
        s.hierarchical.clusters = Some(clusters);
        let hier = solve(s, SolverMethod::Hierarchical);
        let (mh, ph) = object_means(&hier);
        // the power the surfaces reflect: the sky's own (B = E = 10 over 16 m²) left out
        let (ph, pd) = (ph - 160.0, pd - 160.0);
        eprintln!(
            "clusters {clusters}: power hierarchical {ph:.4}, dense {pd:.4} ({:.4})",
            ph / pd
        );
        assert!(
            (ph / pd - 1.0).abs() < 0.04,
            "clusters {clusters}: power {ph} against {pd}"
        );
        for (name, b) in md.iter().filter(|(n, _)| !n.starts_with("sky")) {
            let r = mh[name] / b;
            eprintln!("  {name}: hierarchical {:.5}, dense {b:.5} ({r:.4})", mh[name]);
            assert!((r - 1.0).abs() < 0.08, "clusters {clusters}, {name}: {r}");
        }
    }
}

/// A floor under a wide sky seen through a slot in a black roof (Sponza's courtyard in one
/// line): a 8 × 8 m floor (ρ = 0.5), a roof at 6 m (ρ = 0, facing down) with a 2 × 8 m slot
/// over the floor's middle, and a 68 × 68 m sky panel (10 units, facing down) 1 m above the
/// roof, that holds every floor point's view through the slot. The floor sees nothing else that
/// shines, so its mean radiosity is ρ E F(floor → slot), the exact polygon-to-polygon factor.
/// Two defects lost its light, and the dense solution's too:
/// - the sky over the roof faces the roof's back along every burial ray, so it was counted
///   buried, and the light it sends down through the slot at a slant was dropped (the dense
///   solution 18.5% dark, the hierarchical 24.6%; a small sky, whose grazing burial rays pass
///   the roof's edges, was right);
/// - most large pieces of sky see the floor only through a sliver of the slot, and a pair the
///   oracle splits that looked hidden to 64 rays was dropped with all its parts: 4.4% dark.
///
/// What is left, 2.3% bright, comes from the links that no shadow would split: they take 2 × 2
/// rays and the ratio of the kernel-weighted rays that pass, which is biased for so few rays,
/// and they look again when all rays miss, which gives only the pairs that look hidden a second
/// chance and so biases their light upwards. With 3 × 3 rays for them (`visibility_rays = 25`)
/// the floor is 0.6% bright. So the defaults are held to 3% and 25 rays to 1%.
#[test]
fn a_floor_lit_through_a_slot_under_a_wide_sky_gets_the_light_the_slot_lets_through() {
    let (rho, e) = (0.5, 10.0);
    let mut text = format!(
        "[camera]\neye = [4, 1.6, -6]\nlook_at = [4, 1, 4]\nfov = 60\nresolution = [16, 12]\n\
         [materials]\nfloor = {{ reflectance = {rho} }}\nblack = {{ reflectance = 0 }}\n\
         sky = {{ reflectance = 0, emission = {e} }}\n[meshing]\nelement_size = 1.0\n"
    );
    let mut poly = |name: &str, material: &str, v: [[f64; 3]; 4]| {
        text += &format!(
            "[[objects]]\nname = \"{name}\"\ntype = \"polygon\"\nmaterial = \"{material}\"\nvertices = {v:?}\n"
        );
    };
    // horizontal rectangles: facing up (counter-clockwise seen from above) or down
    let up = |x0: f64, x1: f64, z0: f64, z1: f64, y: f64| [[x0, y, z1], [x1, y, z1], [x1, y, z0], [x0, y, z0]];
    let down = |x0: f64, x1: f64, z0: f64, z1: f64, y: f64| [[x0, y, z0], [x1, y, z0], [x1, y, z1], [x0, y, z1]];
    poly("floor", "floor", up(0.0, 8.0, 0.0, 8.0, 0.0));
    let (r0, r1) = (-30.0, 38.0);
    for (k, (x0, x1, z0, z1)) in [
        (r0, 3.0, r0, r1),
        (5.0, r1, r0, r1),
        (3.0, 5.0, r0, 0.0),
        (3.0, 5.0, 8.0, r1),
    ]
    .into_iter()
    .enumerate()
    {
        poly(&format!("roof{k}"), "black", down(x0, x1, z0, z1, 6.0));
    }
    poly("sky", "sky", down(r0, r1, r0, r1, 7.0));
    let scene = scene::parse_str(&text, "slot.toml", None).unwrap();
    let floor = [
        DVec3::new(0.0, 0.0, 8.0),
        DVec3::new(8.0, 0.0, 8.0),
        DVec3::new(8.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, 0.0),
    ];
    let slot = [
        DVec3::new(3.0, 6.0, 0.0),
        DVec3::new(5.0, 6.0, 0.0),
        DVec3::new(5.0, 6.0, 8.0),
        DVec3::new(3.0, 6.0, 8.0),
    ];
    let exact = rho * e * radiosity::formfactor::exact::polygon_to_polygon(&floor, &slot);
    let dense = solve(scene.clone(), SolverMethod::GaussSeidel);
    let r = object_means(&dense).0["floor"] / exact;
    eprintln!("dense: {r:.4} of the exact light");
    assert!((r - 1.0).abs() < 0.01, "dense: floor {r} of the exact light");
    for (rays, within) in [(None, 0.03), (Some(25), 0.01)] {
        for clusters in [false, true] {
            let mut s = scene.clone();
            s.hierarchical.clusters = Some(clusters);
            if let Some(rays) = rays {
                s.hierarchical.visibility_rays = rays;
            }
            let hier = solve(s, SolverMethod::Hierarchical);
            let r = object_means(&hier).0["floor"] / exact;
            eprintln!("rays {rays:?}, clusters {clusters}: {r:.4} of the exact light");
            assert!(
                (r - 1.0).abs() < within,
                "rays {rays:?}, clusters {clusters}: floor {r} of the exact light"
            );
        }
    }
}
