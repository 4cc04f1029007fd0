//! Hemicube (Cohen & Greenberg 1985) and hemisphere ray casting (Nusselt analog by Monte Carlo)
//! against exact point-to-polygon factors (Lambert's contour integral, Baum et al. 1989).

use glam::DVec3;
use radiosity::formfactor::analytic::point_to_polygon;
use radiosity::formfactor::hemicube::{side_delta_formula, top_delta_formula, Hemicube, HemicubeScratch};
use radiosity::formfactor::hemisphere::hemisphere_row;
use radiosity::geometry::sampling::Rng;
use radiosity::geometry::Bvh;
use radiosity::testing::shapes::random_scene;
use std::f64::consts::PI;

/// Axis-aligned rectangle [x0, x1] × [y0, y1] at height z, facing down (−z).
fn down_rect(x0: f64, x1: f64, y0: f64, y1: f64, z: f64) -> [DVec3; 4] {
    [
        DVec3::new(x0, y1, z),
        DVec3::new(x1, y1, z),
        DVec3::new(x1, y0, z),
        DVec3::new(x0, y0, z),
    ]
}

fn exact(poly: &[DVec3; 4], eye: DVec3, n: DVec3) -> f64 {
    let pn = (poly[1] - poly[0]).cross(poly[2] - poly[0]).normalize();
    point_to_polygon(eye, n, poly, pn)
}

fn total(out: &[(u32, f64)]) -> f64 {
    out.iter().map(|e| e.1).sum()
}

fn get(out: &[(u32, f64)], id: u32) -> f64 {
    out.iter().find(|e| e.0 == id).map_or(0.0, |e| e.1)
}

fn hemicube_one(hc: &Hemicube, poly: [DVec3; 4], angle: f64) -> f64 {
    let mut s = HemicubeScratch::new();
    let mut out = Vec::new();
    hc.render_rotated(&mut s, DVec3::ZERO, DVec3::Z, DVec3::Y, angle, &[(0, poly)], &mut out);
    get(&out, 0)
}

/// The three reference cases: (name, polygon, exact factor).
fn references() -> Vec<(&'static str, [DVec3; 4], f64)> {
    vec![
        ("1x1 at height 1", down_rect(0.0, 1.0, 0.0, 1.0, 1.0), 0.138531605994893),
        (
            "2x1 at height 1",
            down_rect(0.0, 2.0, 0.0, 1.0, 1.0),
            0.16737500991438375,
        ),
        (
            "1x1 at height 0.5",
            down_rect(0.0, 1.0, 0.0, 1.0, 0.5),
            0.2077571250391844,
        ),
    ]
}

#[test]
fn reference_values_match_the_contour_integral() {
    for (name, poly, f) in references() {
        let a = exact(&poly, DVec3::ZERO, DVec3::Z);
        assert!((a - f).abs() < 1e-12, "{name}: {a} vs {f}");
    }
}

#[test]
fn delta_factors_sum_to_one() {
    for n in [2usize, 8, 64, 256, 1024] {
        let hc = Hemicube::new(n);
        let plain: f64 = hc.top_delta().iter().sum::<f64>() + 4.0 * hc.side_delta().iter().sum::<f64>();
        println!(
            "N={n:5}: raw exact sum − 1 = {:+.3e}, normalised − 1 = {:+.3e} (plain sum {:+.3e}), {} KiB",
            hc.raw_delta_sum() - 1.0,
            hc.delta_sum() - 1.0,
            plain - 1.0,
            hc.memory_bytes() / 1024
        );
        assert!((hc.raw_delta_sum() - 1.0).abs() < 1e-11, "N={n}");
        assert!((hc.delta_sum() - 1.0).abs() < 1e-12, "N={n}");
        assert!((plain - 1.0).abs() < 1e-12, "N={n}");
        assert!(hc.top_delta().iter().chain(hc.side_delta()).all(|&d| d > 0.0));
    }
}

#[test]
fn exact_delta_factors_approach_the_centre_formulas() {
    // The exact pixel integral differs from the centre formula by O(ΔA²) relative to it.
    for n in [16usize, 64, 256] {
        let hc = Hemicube::new(n);
        let ds = 2.0 / n as f64;
        let da = ds * ds;
        let mut worst: f64 = 0.0;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = ((i as f64 + 0.5) * ds - 1.0, (j as f64 + 0.5) * ds - 1.0);
                let f = top_delta_formula(x, y) * da;
                worst = worst.max((hc.top_delta()[j * n + i] / f - 1.0).abs());
            }
        }
        for j in 0..n / 2 {
            for i in 0..n {
                let (y, z) = ((i as f64 + 0.5) * ds - 1.0, (j as f64 + 0.5) * ds);
                let f = side_delta_formula(y, z) * da;
                // the side formula's relative error grows near z = 0 (z is the centre's height)
                let tol = 1.0 / ((j as f64 + 0.5) * (j as f64 + 0.5));
                let rel = (hc.side_delta()[j * n + i] / f - 1.0).abs();
                assert!(rel < tol, "N={n} side ({i},{j}): {rel}");
            }
        }
        println!("N={n:4}: top delta factors vs centre formula, worst relative difference {worst:.2e}");
        assert!(worst < 2.0 * da, "N={n}: {worst}");
        // the centre formulas sum to 1 only approximately
        let approx: f64 = (0..n * n)
            .map(|k| top_delta_formula(((k % n) as f64 + 0.5) * ds - 1.0, ((k / n) as f64 + 0.5) * ds - 1.0) * da)
            .sum::<f64>()
            + 4.0
                * (0..n * n / 2)
                    .map(|k| side_delta_formula(((k % n) as f64 + 0.5) * ds - 1.0, ((k / n) as f64 + 0.5) * ds) * da)
                    .sum::<f64>();
        println!("         centre formulas sum − 1 = {:+.3e}", approx - 1.0);
    }
}

#[test]
fn a_huge_polygon_above_covers_everything() {
    let s = 1e6;
    for n in [8usize, 64, 256] {
        let hc = Hemicube::new(n);
        for angle in [0.0, 0.3, 1.0] {
            let f = hemicube_one(&hc, down_rect(-s, s, -s, s, 1.0), angle);
            assert!((f - 1.0).abs() < 1e-12, "N={n} angle={angle}: {f}");
        }
    }
    // an up hint along the normal (or zero) falls back to some tangent
    let mut sc = HemicubeScratch::new();
    let mut out = Vec::new();
    for up in [DVec3::Z, DVec3::ZERO, -DVec3::Z * 3.0] {
        Hemicube::new(32).render(
            &mut sc,
            DVec3::ZERO,
            DVec3::Z,
            up,
            &[(1, down_rect(-s, s, -s, s, 1.0))],
            &mut out,
        );
        assert!((total(&out) - 1.0).abs() < 1e-12);
    }
    // tilted receiver normal: it sees the plane z = 1 over the part of its hemisphere above
    // z = 0, i.e. the huge square (exact value from the contour integral)
    let hc = Hemicube::new(256);
    let normal = DVec3::new(0.6, 0.0, 0.8);
    let poly = down_rect(-s, s, -s, s, 1.0);
    let mut sc = HemicubeScratch::new();
    let mut out = Vec::new();
    hc.render(&mut sc, DVec3::ZERO, normal, DVec3::Y, &[(7, poly)], &mut out);
    let e = exact(&poly, DVec3::ZERO, normal);
    println!("tilted normal under a huge square: hemicube {} exact {e}", get(&out, 7));
    assert!((get(&out, 7) - e).abs() < 2e-3);
}

#[test]
fn reference_cases_converge_with_resolution() {
    let mut errs = vec![];
    for (name, poly, f) in references() {
        for n in [64usize, 256, 1024] {
            let hc = Hemicube::new(n);
            let aligned = hemicube_one(&hc, poly, 0.0) - f;
            let turned = hemicube_one(&hc, poly, 0.37) - f;
            // mean over 16 rotations
            let mean = (0..16)
                .map(|k| hemicube_one(&hc, poly, 0.1 + k as f64 * PI / 8.0))
                .sum::<f64>()
                / 16.0
                - f;
            println!(
                "{name:18} N={n:5}: error aligned {aligned:+.2e}, rotated 0.37 rad {turned:+.2e}, mean of 16 rotations {mean:+.2e}"
            );
            errs.push((n, aligned.abs().max(turned.abs()), mean.abs()));
        }
    }
    for (n, e, m) in errs {
        let tol = match n {
            64 => 1.5e-3,
            256 => 3e-4,
            _ => 8e-5,
        };
        assert!(e < tol && m < tol, "N={n}: {e} {m}");
    }
}

#[test]
fn hemisphere_rays_converge_like_one_over_root_n() {
    for (name, poly, f) in references() {
        let tris = [[poly[0], poly[1], poly[2]], [poly[0], poly[2], poly[3]]];
        let bvh = Bvh::build(&tris, &[5, 5]);
        let to_id = |p: u32| Some(bvh.tag(p));
        let mut out = Vec::new();
        for rays in [10_000usize, 100_000, 1_000_000] {
            // several seeds: the rms error over seeds, against the binomial bound
            let mut se = 0.0;
            let seeds = 8;
            for seed in 0..seeds {
                let mut rng = Rng::keyed(&[seed, rays as u64]);
                hemisphere_row(&bvh, &to_id, DVec3::ZERO, DVec3::Z, rays, &mut rng, &[], 0.0, &mut out);
                se += (get(&out, 5) - f).powi(2);
            }
            let rms = (se / seeds as f64).sqrt();
            let sigma = (f * (1.0 - f) / rays as f64).sqrt();
            println!("{name:18} {rays:8} rays: rms error {rms:.2e} (unstratified σ {sigma:.2e})");
            assert!(rms < 2.0 * sigma, "{name} {rays}: {rms} vs {sigma}");
        }
    }
    // a non-square ray count works and is unbiased
    let poly = down_rect(0.0, 1.0, 0.0, 1.0, 1.0);
    let bvh = Bvh::build(&[[poly[0], poly[1], poly[2]], [poly[0], poly[2], poly[3]]], &[0, 0]);
    let mut out = Vec::new();
    let mut rng = Rng::keyed(&[99]);
    hemisphere_row(
        &bvh,
        &|_| Some(0),
        DVec3::ZERO,
        DVec3::Z,
        123_457,
        &mut rng,
        &[],
        0.0,
        &mut out,
    );
    assert!((get(&out, 0) - 0.138531605994893).abs() < 5e-3);
}

#[test]
fn hemisphere_results_are_deterministic_and_one_sided() {
    let poly = down_rect(-1.0, 1.0, -1.0, 1.0, 1.0);
    let flipped = [poly[3], poly[2], poly[1], poly[0]];
    let far = down_rect(-3.0, 3.0, -3.0, 3.0, 2.0);
    let tris = [
        [poly[0], poly[1], poly[2]],
        [poly[0], poly[2], poly[3]],
        [far[0], far[1], far[2]],
        [far[0], far[2], far[3]],
        [flipped[0], flipped[1], flipped[2]],
        [flipped[0], flipped[2], flipped[3]],
    ];
    let bvh = Bvh::build(&tris[..4], &[1, 1, 2, 2]);
    let run = |bvh: &Bvh, ignore: &[u32]| {
        let mut out = Vec::new();
        let mut rng = Rng::keyed(&[42]);
        hemisphere_row(
            bvh,
            &|p| Some(bvh.tag(p)),
            DVec3::ZERO,
            DVec3::Z,
            4096,
            &mut rng,
            ignore,
            0.0,
            &mut out,
        );
        out
    };
    let a = run(&bvh, &[]);
    assert_eq!(a, run(&bvh, &[]));
    assert_eq!(a.iter().map(|e| e.0).collect::<Vec<_>>(), vec![1, 2]);
    // ignoring the near square shows the far one instead
    let b = run(&bvh, &[1]);
    assert_eq!(b.len(), 1);
    assert!((total(&a) - total(&b)).abs() < 1e-12);
    // seen from behind, the near square hides the far one and counts for nothing
    let back = Bvh::build(&tris[2..], &[2, 2, 1, 1]);
    let c = run(&back, &[]);
    let e_far_outside =
        exact(&far, DVec3::ZERO, DVec3::Z) - exact(&down_rect(-2.0, 2.0, -2.0, 2.0, 2.0), DVec3::ZERO, DVec3::Z);
    assert_eq!(c.iter().map(|e| e.0).collect::<Vec<_>>(), vec![2]);
    assert!(
        (get(&c, 2) - e_far_outside).abs() < 0.02,
        "{} vs {e_far_outside}",
        get(&c, 2)
    );
}

#[test]
fn adjacent_quads_are_neither_double_counted_nor_holed() {
    let hc = Hemicube::new(128);
    let mut s = HemicubeScratch::new();
    let mut out = Vec::new();
    let mut render = |polys: &[(u32, [DVec3; 4])], angle: f64, out: &mut Vec<(u32, f64)>| {
        hc.render_rotated(&mut s, DVec3::ZERO, DVec3::Z, DVec3::Y, angle, polys, out);
    };
    // Step 1: dyadic geometry on the top face (vertices and edges exactly on pixel centres and
    // pixel edges): the two halves equal the union to rounding.
    let (a, b) = (
        down_rect(-0.5, 0.25, -0.5, 0.5, 1.0),
        down_rect(0.25, 0.75, -0.5, 0.5, 1.0),
    );
    let union = down_rect(-0.5, 0.75, -0.5, 0.5, 1.0);
    render(&[(0, union)], 0.0, &mut out);
    let fu = total(&out);
    render(&[(1, a), (2, b)], 0.0, &mut out);
    assert!((total(&out) - fu).abs() < 1e-14, "{} vs {fu}", total(&out));
    // pixel centres exactly on the shared edge: x = 1/128 + 1/256 · … choose 0.25 + half pixel
    let h = 1.0 / 128.0; // half a pixel at N = 128 (pixel size 2/128)
    let (a, b) = (
        down_rect(-0.5, 0.25 + h, -0.5 + h, 0.5, 1.0),
        down_rect(0.25 + h, 0.75, -0.5 + h, 0.5, 1.0),
    );
    render(&[(0, down_rect(-0.5, 0.75, -0.5 + h, 0.5, 1.0))], 0.0, &mut out);
    let fu = total(&out);
    render(&[(1, a), (2, b)], 0.0, &mut out);
    assert!(
        (total(&out) - fu).abs() < 1e-14,
        "edge through centres: {} vs {fu}",
        total(&out)
    );

    // Step 2: generic geometry (tilted, rotated hemicube): together = the two separately, and
    // within a few pixels of the union.
    let tilt = |p: DVec3| DVec3::new(p.x, p.y, p.z + 0.31 * p.x - 0.17 * p.y);
    let q = |x0: f64, x1: f64| down_rect(x0, x1, -0.43, 0.61, 0.8).map(tilt);
    for angle in [0.0, 0.2, 0.9, 2.5] {
        render(&[(1, q(-0.7, 0.123)), (2, q(0.123, 0.9))], angle, &mut out);
        let together = total(&out);
        assert_eq!(out.len(), 2);
        render(&[(1, q(-0.7, 0.123))], angle, &mut out);
        let fa = total(&out);
        render(&[(2, q(0.123, 0.9))], angle, &mut out);
        let fb = total(&out);
        assert!(
            (together - (fa + fb)).abs() < 1e-14,
            "angle {angle}: {together} vs {}",
            fa + fb
        );
        render(&[(0, q(-0.7, 0.9))], angle, &mut out);
        let fu = total(&out);
        let pixel = 1.0 / (PI * 64.0 * 64.0); // largest delta factor at N = 128
        assert!(
            (together - fu).abs() < 4.0 * pixel,
            "angle {angle}: {together} vs union {fu}"
        );
    }

    // Step 3: fans of triangles around a vertex that projects to a pixel centre: together they
    // give what the triangles give separately (no pixel counted twice), and a fan filling the
    // whole hemisphere gives exactly 1 (no pixel left out).
    let c = DVec3::new(h, h, 1.0);
    for (radius, angle) in [(0.4, 0.0), (1e6, 0.0), (1e6, 0.3)] {
        let ring: Vec<DVec3> = (0..7)
            .map(|k| {
                let t = k as f64 * 2.0 * PI / 7.0;
                DVec3::new(radius * t.cos(), radius * t.sin(), 1.0)
            })
            .collect();
        let fan: Vec<(u32, [DVec3; 4])> = (0..7)
            .map(|k| (k as u32, [c, ring[(k + 1) % 7], ring[k], ring[k]]))
            .collect();
        render(&fan, angle, &mut out);
        let together = total(&out);
        assert_eq!(out.len(), 7);
        let separate: f64 = fan
            .iter()
            .map(|p| {
                let mut o = Vec::new();
                hc.render_rotated(
                    &mut HemicubeScratch::new(),
                    DVec3::ZERO,
                    DVec3::Z,
                    DVec3::Y,
                    angle,
                    &[*p],
                    &mut o,
                );
                total(&o)
            })
            .sum();
        assert!((together - separate).abs() < 1e-14, "fan {together} vs {separate}");
        if radius > 1.0 {
            assert!((together - 1.0).abs() < 1e-12, "hemisphere-filling fan: {together}");
        }
    }
}

#[test]
fn concave_quads_are_split_at_the_reflex_corner() {
    // A dart (reflex corner at index 3), clockwise seen from above: facing down at height 1.
    let dart = [
        DVec3::new(-0.6, -0.5, 1.0),
        DVec3::new(0.0, 0.7, 1.0),
        DVec3::new(0.7, -0.5, 1.0),
        DVec3::new(0.05, -0.1, 1.0),
    ];
    let newell = (dart[2] - dart[0]).cross(dart[3] - dart[1]);
    assert!(newell.z < 0.0);
    let hc = Hemicube::new(256);
    let f = hemicube_one(&hc, dart, 0.2);
    let tri = |a: DVec3, b: DVec3, c: DVec3| [a, b, c, c];
    let halves =
        hemicube_one(&hc, tri(dart[3], dart[0], dart[1]), 0.2) + hemicube_one(&hc, tri(dart[3], dart[1], dart[2]), 0.2);
    let e = point_to_polygon(DVec3::ZERO, DVec3::Z, &dart, -DVec3::Z);
    println!("concave quad N=256: exact {e:.6}, hemicube {f:.6}, as two triangles {halves:.6}");
    assert!(e > 0.05);
    assert!((f - e).abs() < 5e-4, "{f} vs {e}");
    assert!((halves - e).abs() < 5e-4);
    // the same pixels, whichever corner the quad starts at
    for k in 1..4 {
        let turned = [dart[k], dart[(k + 1) % 4], dart[(k + 2) % 4], dart[(k + 3) % 4]];
        assert!((hemicube_one(&hc, turned, 0.2) - f).abs() < 1e-15);
    }
}

#[test]
fn a_closed_box_sums_to_one() {
    // The eye inside a closed box meshed into quads (inward fronts): every pixel is covered
    // exactly once, whatever the eye, the normal and the rotation. Walls cross the receiver's
    // tangent plane, so this exercises clipping of shared edges.
    let lo = DVec3::new(-1.3, -0.9, -1.1);
    let hi = DVec3::new(1.7, 1.2, 0.8);
    let m = 5;
    let mut polys: Vec<(u32, [DVec3; 4])> = Vec::new();
    let p = |axis: usize, side: bool, a: usize, b: usize| -> DVec3 {
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut v = [0.0; 3];
        v[axis] = if side { hi[axis] } else { lo[axis] };
        v[i] = lo[i] + (hi[i] - lo[i]) * a as f64 / m as f64;
        v[j] = lo[j] + (hi[j] - lo[j]) * b as f64 / m as f64;
        DVec3::from_array(v)
    };
    for axis in 0..3 {
        for side in [false, true] {
            for a in 0..m {
                for b in 0..m {
                    let q = [
                        p(axis, side, a, b),
                        p(axis, side, a + 1, b),
                        p(axis, side, a + 1, b + 1),
                        p(axis, side, a, b + 1),
                    ];
                    // front towards the inside
                    let inward = if side { -1.0 } else { 1.0 };
                    let nq = (q[1] - q[0]).cross(q[2] - q[0]);
                    let q = if nq[axis] * inward > 0.0 {
                        q
                    } else {
                        [q[3], q[2], q[1], q[0]]
                    };
                    let id = polys.len() as u32;
                    if matches!(id % 3, 0) {
                        // some quads as two triangles
                        polys.push((id, [q[0], q[1], q[2], q[2]]));
                        polys.push((id, [q[0], q[2], q[3], q[0]]));
                    } else {
                        polys.push((id, q));
                    }
                }
            }
        }
    }
    let mut rng = Rng::keyed(&[3]);
    let mut s = HemicubeScratch::new();
    let mut out = Vec::new();
    for n in [16usize, 64, 200] {
        let hc = Hemicube::new(n);
        for _ in 0..20 {
            let eye = lo + (hi - lo) * DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
            let normal = DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5).normalize();
            let angle = rng.next_f64() * 6.0;
            hc.render_rotated(&mut s, eye, normal, DVec3::Y, angle, &polys, &mut out);
            assert!(
                (total(&out) - 1.0).abs() < 1e-12,
                "N={n} eye {eye} normal {normal}: {}",
                total(&out) - 1.0
            );
            assert!(out.windows(2).all(|w| w[0].0 < w[1].0));
        }
    }
    // and the receiver's own wall, edge-on, is harmless: an eye on the floor
    let hc = Hemicube::new(64);
    hc.render(&mut s, DVec3::new(0.1, 0.2, lo.z), DVec3::Z, DVec3::X, &polys, &mut out);
    assert!((total(&out) - 1.0).abs() < 1e-12, "{}", total(&out));
}

#[test]
fn an_occluder_takes_exactly_its_own_factor() {
    let hc = Hemicube::new(256);
    let mut s = HemicubeScratch::new();
    let mut out = Vec::new();
    let big = down_rect(-2.0, 2.5, -1.5, 2.0, 2.0);
    let small = down_rect(-0.3, 0.4, 0.1, 0.6, 1.0).map(|p| p + DVec3::new(0.0, 0.0, 0.1 * p.x));
    for angle in [0.0, 0.7] {
        hc.render_rotated(&mut s, DVec3::ZERO, DVec3::Z, DVec3::Y, angle, &[(1, big)], &mut out);
        let fb = get(&out, 1);
        hc.render_rotated(&mut s, DVec3::ZERO, DVec3::Z, DVec3::Y, angle, &[(2, small)], &mut out);
        let fs = get(&out, 2);
        // either order of drawing
        for polys in [[(1, big), (2, small)], [(2, small), (1, big)]] {
            hc.render_rotated(&mut s, DVec3::ZERO, DVec3::Z, DVec3::Y, angle, &polys, &mut out);
            assert!((get(&out, 2) - fs).abs() < 1e-15);
            assert!(
                (get(&out, 1) - (fb - fs)).abs() < 1e-14,
                "{} vs {}",
                get(&out, 1),
                fb - fs
            );
            assert!((total(&out) - fb).abs() < 1e-14);
        }
        println!(
            "occlusion (angle {angle}): big alone {fb:.6}, small {fs:.6} (exact {:.6}), big behind small {:.6}",
            exact(&small, DVec3::ZERO, DVec3::Z),
            fb - fs
        );
    }
    // a back face hides but receives nothing
    let flipped = [small[3], small[2], small[1], small[0]];
    hc.render(
        &mut s,
        DVec3::ZERO,
        DVec3::Z,
        DVec3::Y,
        &[(1, big), (2, flipped)],
        &mut out,
    );
    assert_eq!(out.len(), 1);
    hc.render(&mut s, DVec3::ZERO, DVec3::Z, DVec3::Y, &[(1, big)], &mut out);
    let fb = get(&out, 1);
    hc.render(
        &mut s,
        DVec3::ZERO,
        DVec3::Z,
        DVec3::Y,
        &[(1, big), (2, flipped)],
        &mut out,
    );
    let hidden = fb - get(&out, 1);
    let counted = Hemicube::new(256).with_back_faces(true);
    counted.render(
        &mut s,
        DVec3::ZERO,
        DVec3::Z,
        DVec3::Y,
        &[(1, big), (2, flipped)],
        &mut out,
    );
    assert!((get(&out, 2) - hidden).abs() < 1e-14, "{} vs {hidden}", get(&out, 2));
    assert!((hidden - exact(&small, DVec3::ZERO, DVec3::Z)).abs() < 1e-3);
}

#[test]
fn rotation_invariance_on_average() {
    // A generic polygon: single orientations alias, the mean over random rotations is closer.
    let poly = [
        DVec3::new(-0.3, 0.2, 0.7),
        DVec3::new(0.9, -0.1, 1.1),
        DVec3::new(1.2, 1.0, 0.6),
        DVec3::new(0.1, 0.8, 0.5),
    ];
    let e = exact(&[poly[3], poly[2], poly[1], poly[0]], DVec3::ZERO, DVec3::Z);
    let poly = [poly[3], poly[2], poly[1], poly[0]];
    let hc = Hemicube::new(64);
    let mut rng = Rng::keyed(&[11]);
    let k = 256;
    let vals: Vec<f64> = (0..k)
        .map(|_| hemicube_one(&hc, poly, rng.next_f64() * 2.0 * PI))
        .collect();
    let mean = vals.iter().sum::<f64>() / k as f64;
    let spread = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / k as f64).sqrt();
    let worst = vals.iter().map(|v| (v - e).abs()).fold(0.0, f64::max);
    println!("N=64 generic quad, exact {e:.6}: mean of {k} random rotations error {:+.2e}, spread {spread:.2e}, worst single {worst:.2e}", mean - e);
    assert!(spread > 0.0);
    assert!((mean - e).abs() < worst / 4.0);
    assert!((mean - e).abs() < 4.0 * spread / (k as f64).sqrt() + 2e-4);
}

#[test]
fn a_polygon_straddling_the_eye_plane_is_clipped_not_dropped() {
    // A wall in front of the receiver, from below its tangent plane to above it.
    let wall = [
        DVec3::new(1.0, -0.8, -1.0),
        DVec3::new(1.0, -0.8, 1.0),
        DVec3::new(1.0, 0.9, 1.0),
        DVec3::new(1.0, 0.9, -1.0),
    ];
    let nw = (wall[1] - wall[0]).cross(wall[2] - wall[0]);
    assert!(nw.x < 0.0);
    let e = exact(&wall, DVec3::ZERO, DVec3::Z);
    for n in [64usize, 256] {
        let hc = Hemicube::new(n);
        let f = hemicube_one(&hc, wall, 0.0);
        let g = hemicube_one(&hc, wall, 0.4);
        println!("straddling wall N={n}: exact {e:.6}, hemicube {f:.6} / rotated {g:.6}");
        assert!((f - e).abs() < 4.0 / n as f64 * e && (g - e).abs() < 4.0 / n as f64 * e);
    }
    // a polygon entirely behind the eye plane gives nothing; a tilted one passing just under
    // the eye, crossing its tangent plane, is clipped
    let below = wall.map(|p| DVec3::new(p.x, p.y, p.z.min(0.0) - 0.5));
    assert_eq!(hemicube_one(&Hemicube::new(64), below, 0.0), 0.0);
    let overhead = [
        DVec3::new(-1.0, -1.0, 0.5),
        DVec3::new(1.0, -1.0, 0.5),
        DVec3::new(1.0, 1.0, -0.5),
        DVec3::new(-1.0, 1.0, -0.5),
    ];
    // the eye at y = 0.2 is above the plane z = −y/2: the front must face up
    assert!((overhead[1] - overhead[0]).cross(overhead[2] - overhead[0]).z > 0.0);
    let e = exact(&overhead, DVec3::new(0.0, 0.2, 0.0), DVec3::Z);
    assert!(e > 0.01, "{e}");
    let hc = Hemicube::new(256);
    let mut out = Vec::new();
    hc.render(
        &mut HemicubeScratch::new(),
        DVec3::new(0.0, 0.2, 0.0),
        DVec3::Z,
        DVec3::Y,
        &[(0, overhead)],
        &mut out,
    );
    println!(
        "tilted plane through the hemisphere: exact {e:.6}, hemicube {:.6}",
        get(&out, 0)
    );
    assert!((get(&out, 0) - e).abs() < 2e-3);
}

#[test]
fn hemicube_is_deterministic_and_agrees_with_ray_casting() {
    let (polys, tris, tags) = random_scene(300, 5);
    let bvh = Bvh::build(&tris, &tags);
    let hc = Hemicube::new(256);
    let mut s = HemicubeScratch::new();
    let (mut a, mut b, mut r) = (Vec::new(), Vec::new(), Vec::new());
    let mut rng = Rng::keyed(&[8]);
    let mut worst: f64 = 0.0;
    for _ in 0..4 {
        let eye = DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5);
        let normal = DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5).normalize();
        hc.render(&mut s, eye, normal, DVec3::Y, &polys, &mut a);
        hc.render(&mut HemicubeScratch::new(), eye, normal, DVec3::Y, &polys, &mut b);
        assert_eq!(a, b);
        hemisphere_row(
            &bvh,
            &|p| Some(bvh.tag(p)),
            eye,
            normal,
            250_000,
            &mut rng,
            &[],
            0.0,
            &mut r,
        );
        let (ta, tr) = (total(&a), total(&r));
        for &(id, f) in &a {
            worst = worst.max((f - get(&r, id)).abs());
        }
        assert!((ta - tr).abs() < 0.01, "{ta} vs {tr}");
    }
    println!("random scene: largest per-polygon difference hemicube (256) vs 250k rays: {worst:.2e}");
    assert!(worst < 5e-3);
}
