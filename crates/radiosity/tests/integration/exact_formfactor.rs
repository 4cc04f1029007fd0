//! Exact polygon-to-polygon form factors (double contour integral) against closed forms, form-factor
//! algebra, closure of polyhedra and brute-force area quadrature.

use glam::{DQuat, DVec3};
use radiosity::formfactor::closed_form::parallel_rectangles as howell_c11;
use radiosity::formfactor::closed_form::perpendicular_rectangles as howell_c14;
use radiosity::formfactor::exact::{coupling, polygon_to_polygon};
use radiosity::testing::shapes::{
    c14_pair, generic_rotation, orient_inward, parallelogram, rect_z, regular_tetrahedron, transform, triangle_faces,
};
use std::f64::consts::PI;

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

fn rel(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

fn parse_polygon(value: &serde_json::Value) -> Vec<DVec3> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let c: Vec<f64> = p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            v(c[0], c[1], c[2])
        })
        .collect()
}

fn cases() -> Vec<serde_json::Value> {
    let data: serde_json::Value = serde_json::from_str(include_str!("../data/view-factors.json")).unwrap();
    data["cases"].as_array().unwrap().clone()
}

fn row_sums(faces: &[Vec<DVec3>]) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..faces.len() {
        let sum: f64 = (0..faces.len())
            .filter(|&j| j != i)
            .map(|j| polygon_to_polygon(&faces[i], &faces[j]))
            .sum();
        worst = worst.max((sum - 1.0).abs());
    }
    worst
}

/// Gauss–Legendre nodes and weights on [0, 1] (Newton on P_n).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            (0.5 * (1.0 + x), 1.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// Brute-force F from parallelogram (o1, u1, v1) to parallelogram (o2, u2, v2): tensor Gauss–
/// Legendre over both, each cut into `panels` × `panels`.
fn brute_force(a: [DVec3; 3], b: [DVec3; 3], nodes: usize, panels: usize) -> f64 {
    let gl = gauss_legendre(nodes);
    let points = |[o, u, w]: [DVec3; 3]| -> (Vec<(DVec3, f64)>, DVec3) {
        let n = u.cross(w);
        let jac = n.length();
        let mut pts = Vec::new();
        for pi in 0..panels {
            for pj in 0..panels {
                for &(s, ws) in &gl {
                    for &(t, wt) in &gl {
                        let (s, t) = ((pi as f64 + s) / panels as f64, (pj as f64 + t) / panels as f64);
                        pts.push((o + u * s + w * t, ws * wt * jac / (panels * panels) as f64));
                    }
                }
            }
        }
        (pts, n / jac)
    };
    let (pa, na) = points(a);
    let (pb, nb) = points(b);
    let area_a = a[1].cross(a[2]).length();
    let mut sum = 0.0;
    for &(x, wx) in &pa {
        for &(y, wy) in &pb {
            let d = y - x;
            let r2 = d.length_squared();
            sum += wx * wy * (na.dot(d)).max(0.0) * (-nb.dot(d)).max(0.0) / (PI * r2 * r2);
        }
    }
    sum / area_a
}

#[test]
fn reference_cases_with_two_polygons() {
    let mut checked = 0;
    for case in cases() {
        let (Some(a), Some(b)) = (case["first"].get("polygon"), case["second"].get("polygon")) else {
            continue;
        };
        let (a, b) = (parse_polygon(a), parse_polygon(b));
        let want = case["F"].as_f64().unwrap();
        let got = polygon_to_polygon(&a, &b);
        // the same pair in general position: rotated, shifted, not axis-aligned
        let (ra, rb) = (
            transform(&a, 1.0, generic_rotation(), v(3.1, -2.7, 0.4)),
            transform(&b, 1.0, generic_rotation(), v(3.1, -2.7, 0.4)),
        );
        let got_rotated = polygon_to_polygon(&ra, &rb);
        let (g_ab, g_ba) = (coupling(&a, &b), coupling(&b, &a));
        println!(
            "{:28} F = {got:.15} want {want:.15} rel err {:.2e}, rotated {:.2e}, reciprocity {:.2e}",
            case["id"].as_str().unwrap(),
            rel(got, want),
            rel(got_rotated, want),
            rel(g_ab, g_ba)
        );
        assert!(rel(got, want) < 1e-6, "{}: {got} vs {want}", case["id"]);
        assert!(
            rel(got_rotated, want) < 1e-6,
            "{} rotated: {got_rotated} vs {want}",
            case["id"]
        );
        assert!(rel(g_ab, g_ba) < 1e-9, "{}: reciprocity {g_ab} vs {g_ba}", case["id"]);
        checked += 1;
    }
    assert!(checked >= 11);
}

#[test]
fn perpendicular_shared_edge_cases() {
    let mut n = 0;
    for case in cases()
        .iter()
        .filter(|c| c["id"].as_str().unwrap().starts_with("perpendicular-"))
    {
        let (a, b) = (
            parse_polygon(&case["first"]["polygon"]),
            parse_polygon(&case["second"]["polygon"]),
        );
        let want = case["F"].as_f64().unwrap();
        assert!(rel(polygon_to_polygon(&a, &b), want) < 1e-9, "{}", case["id"]);
        // reciprocal factor
        let back = polygon_to_polygon(&b, &a);
        let area = |p: &[DVec3]| (p[1] - p[0]).cross(p[3] - p[0]).length();
        assert!(
            rel(back * area(&b), want * area(&a)) < 1e-9,
            "{} reciprocal",
            case["id"]
        );
        n += 1;
    }
    assert_eq!(n, 5);
    // and against the formula itself, for a few aspect ratios
    for (l, w, h) in [(1.0, 1.0, 1.0), (3.0, 0.2, 5.0), (0.1, 2.0, 0.7), (1.0, 1e-2, 1e-2)] {
        let (a, b) = c14_pair(l, w, h);
        let (got, want) = (polygon_to_polygon(&a, &b), howell_c14(l, w, h));
        println!(
            "C-14 l={l} w={w} h={h}: {got:.15} vs {want:.15}, rel err {:.2e}",
            rel(got, want)
        );
        assert!(rel(got, want) < 1e-9, "C-14 {l} {w} {h}: {got} vs {want}");
    }
}

#[test]
fn perpendicular_squares_sharing_one_corner_and_with_a_gap() {
    // Shared corner. A1 = [0,1]x[0,1] in z = 0 (up), A2 = [0,1]x[1,2] in z = 0, B1 = y in [0,1],
    // B2 = y in [1,2], both in the plane x = 1 (facing −x), z in [0,1]. A1 and B2 meet only at the
    // corner (1,1,0). G(A1+A2, B1+B2) = G11 + G22 + G12 + G21 with G11 = G22 and, by symmetry,
    // G12 = G21, and A1+A2, B1+B2 share an edge of length 2; so
    // F(A1 → B2) = G12 = [2 C14(2,1,1) − 2 C14(1,1,1)] / 2 = C14(2,1,1) − C14(1,1,1).
    let a1 = rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true);
    let b2 = vec![v(1.0, 1.0, 0.0), v(1.0, 1.0, 1.0), v(1.0, 2.0, 1.0), v(1.0, 2.0, 0.0)];
    let want = howell_c14(2.0, 1.0, 1.0) - howell_c14(1.0, 1.0, 1.0);
    let got = polygon_to_polygon(&a1, &b2);
    println!("shared corner: {got:.15} vs {want:.15}, rel err {:.2e}", rel(got, want));
    assert!(rel(got, want) < 1e-9);
    assert!(rel(coupling(&a1, &b2), coupling(&b2, &a1)) < 1e-12);
    let r = generic_rotation();
    let got_r = polygon_to_polygon(
        &transform(&a1, 1.0, r, DVec3::ZERO),
        &transform(&b2, 1.0, r, DVec3::ZERO),
    );
    assert!(rel(got_r, want) < 1e-9, "rotated shared corner {got_r}");

    // Gap across the common edge: A = y in [1,2] (z = 0, up), B = y = 0 plane, z in [0,1]
    // (facing +y), x in [0,1] for both. With A0 = y in [0,1]:
    // 2 C14(1,2,1) = G(A0 + A, B) = C14(1,1,1) + G(A, B), so F(A → B) = 2 C14(1,2,1) − C14(1,1,1).
    let a = rect_z(0.0, 1.0, 1.0, 2.0, 0.0, true);
    let b = c14_pair(1.0, 1.0, 1.0).1;
    let want = 2.0 * howell_c14(1.0, 2.0, 1.0) - howell_c14(1.0, 1.0, 1.0);
    let got = polygon_to_polygon(&a, &b);
    println!("gap: {got:.15} vs {want:.15}, rel err {:.2e}", rel(got, want));
    assert!(rel(got, want) < 1e-9);

    // Offset along the edge, sharing part of the edge line only (collinear, not overlapping
    // edges): A = x in [0,1], B = x in [1,2]. With the strip algebra along x:
    // G([0,2],[0,2]) = 2 G([0,1],[0,1]) + 2 G([0,1],[1,2]), so F = C14(2,1,1) − C14(1,1,1) as well.
    let a = rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true);
    let b = vec![v(1.0, 0.0, 0.0), v(1.0, 0.0, 1.0), v(2.0, 0.0, 1.0), v(2.0, 0.0, 0.0)];
    let got = polygon_to_polygon(&a, &b);
    let want = howell_c14(2.0, 1.0, 1.0) - howell_c14(1.0, 1.0, 1.0);
    println!(
        "collinear offset: {got:.15} vs {want:.15}, rel err {:.2e}",
        rel(got, want)
    );
    assert!(rel(got, want) < 1e-9);

    // Partly overlapping collinear edges: A = x in [0,2], B = x in [1,3]. Strips of width 1:
    // G(A, B) = G([0,1],[1,2]) + G([0,1],[2,3]) + G([1,2],[1,2]) + G([1,2],[2,3])
    //         = 2 G1 + G2 + C14(1,1,1), with G1 (adjacent strips) = C14(2,1,1) − C14(1,1,1) and
    // G2 (one strip apart) from G([0,3],[0,3]) = 3 C14(1,1,1) + 4 G1 + 2 G2.
    let a = rect_z(0.0, 2.0, 0.0, 1.0, 0.0, true);
    let b = vec![v(1.0, 0.0, 0.0), v(1.0, 0.0, 1.0), v(3.0, 0.0, 1.0), v(3.0, 0.0, 0.0)];
    let c1 = howell_c14(1.0, 1.0, 1.0);
    let g1 = howell_c14(2.0, 1.0, 1.0) - c1;
    let g2 = (3.0 * howell_c14(3.0, 1.0, 1.0) - 3.0 * c1 - 4.0 * g1) / 2.0;
    let want = (2.0 * g1 + g2 + c1) / 2.0;
    let got = polygon_to_polygon(&a, &b);
    println!(
        "overlapping collinear: {got:.15} vs {want:.15}, rel err {:.2e}",
        rel(got, want)
    );
    assert!(rel(got, want) < 1e-9);
}

#[test]
fn polygons_crossing_each_others_planes_are_clipped() {
    // T-junction: B stands on the middle of A (plane x = 1, facing −x): only A's half x < 1 sees B.
    let a = rect_z(0.0, 2.0, 0.0, 1.0, 0.0, true);
    let b = vec![v(1.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(1.0, 1.0, 1.0), v(1.0, 0.0, 1.0)];
    let c = howell_c14(1.0, 1.0, 1.0);
    assert!(rel(polygon_to_polygon(&a, &b), c / 2.0) < 1e-9);
    // B also reaches below A's plane (z in [−1, 1]): only its upper half is seen.
    let b = vec![v(1.0, 0.0, -1.0), v(1.0, 1.0, -1.0), v(1.0, 1.0, 1.0), v(1.0, 0.0, 1.0)];
    let got = polygon_to_polygon(&a, &b);
    println!("crossing: {got:.15} vs {:.15}", c / 2.0);
    assert!(rel(got, c / 2.0) < 1e-9);
    assert!(rel(polygon_to_polygon(&b, &a), c / 2.0) < 1e-9);
    // a tilted cut (the clip line is not along an edge): a triangle crossing a square's plane
    let sq = rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true);
    let tri = orient_inward(vec![v(0.2, 0.3, -0.5), v(0.9, 0.4, 0.7), v(0.3, 0.8, 0.6)]);
    let g1 = coupling(&sq, &tri);
    assert!(g1.is_finite() && g1 >= 0.0 && rel(g1, coupling(&tri, &sq)) < 1e-9);
}

#[test]
fn concave_l_shape_is_the_sum_of_its_rectangles() {
    let l = vec![
        v(0.0, 0.0, 0.0),
        v(2.0, 0.0, 0.0),
        v(2.0, 1.0, 0.0),
        v(1.0, 1.0, 0.0),
        v(1.0, 2.0, 0.0),
        v(0.0, 2.0, 0.0),
    ];
    let r1 = rect_z(0.0, 2.0, 0.0, 1.0, 0.0, true);
    let r2 = rect_z(0.0, 1.0, 1.0, 2.0, 0.0, true);
    for (name, target) in [
        ("opposed", rect_z(0.5, 1.7, 0.3, 1.9, 0.8, false)),
        (
            "tilted",
            orient_inward(vec![v(2.5, -0.5, 0.2), v(3.0, 2.5, 1.5), v(0.2, 2.4, 1.8)]),
        ),
        // crossing the L's plane, and the L crossing its plane
        (
            "crossing",
            vec![
                v(1.5, -1.0, -0.5),
                v(1.5, 3.0, -0.5),
                v(0.5, 3.0, 1.5),
                v(0.5, -1.0, 1.5),
            ],
        ),
    ] {
        let whole = coupling(&l, &target);
        let parts = coupling(&r1, &target) + coupling(&r2, &target);
        println!(
            "L-shape {name}: {whole:.15} vs {parts:.15}, rel {:.2e}",
            rel(whole, parts)
        );
        assert!(whole > 0.0 && rel(whole, parts) < 1e-9, "{name}: {whole} vs {parts}");
        assert!(rel(whole, coupling(&target, &l)) < 1e-9);
    }
}

#[test]
fn unit_cube_rows_sum_to_one() {
    let faces = vec![
        rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true),
        rect_z(0.0, 1.0, 0.0, 1.0, 1.0, false),
        orient_inward(vec![
            v(-0.5, -0.5, -0.5),
            v(0.5, -0.5, -0.5),
            v(0.5, -0.5, 0.5),
            v(-0.5, -0.5, 0.5),
        ]),
        orient_inward(vec![
            v(-0.5, 0.5, -0.5),
            v(0.5, 0.5, -0.5),
            v(0.5, 0.5, 0.5),
            v(-0.5, 0.5, 0.5),
        ]),
        orient_inward(vec![
            v(-0.5, -0.5, -0.5),
            v(-0.5, 0.5, -0.5),
            v(-0.5, 0.5, 0.5),
            v(-0.5, -0.5, 0.5),
        ]),
        orient_inward(vec![
            v(0.5, -0.5, -0.5),
            v(0.5, 0.5, -0.5),
            v(0.5, 0.5, 0.5),
            v(0.5, -0.5, 0.5),
        ]),
    ];
    // the first two faces were built at z in [0,1] with x, y in [0,1]: move them to the centred cube
    let faces: Vec<Vec<DVec3>> = faces
        .into_iter()
        .enumerate()
        .map(|(k, f)| {
            if k < 2 {
                transform(&f, 1.0, DQuat::IDENTITY, v(-0.5, -0.5, -0.5))
            } else {
                f
            }
        })
        .collect();
    let worst = row_sums(&faces);
    println!("cube: worst |row sum − 1| = {worst:.2e}");
    assert!(worst < 1e-9);
    let rotated: Vec<Vec<DVec3>> = faces
        .iter()
        .map(|f| transform(f, 7.0, generic_rotation(), v(1.0, 2.0, 3.0)))
        .collect();
    let worst = row_sums(&rotated);
    println!("rotated cube: worst |row sum − 1| = {worst:.2e}");
    assert!(worst < 1e-9);
}

#[test]
fn regular_polyhedra_close() {
    // tetrahedron: by symmetry each face sees each other face with F = 1/3 (shared edges at
    // 70.5°, edges neither parallel nor perpendicular: the quadrature path)
    let tet = regular_tetrahedron();
    assert_eq!(tet.len(), 4);
    let mut worst: f64 = 0.0;
    for i in 0..4 {
        for j in (0..4).filter(|&j| j != i) {
            worst = worst.max((polygon_to_polygon(&tet[i], &tet[j]) - 1.0 / 3.0).abs());
        }
    }
    println!("tetrahedron: worst |F − 1/3| = {worst:.2e}");
    assert!(worst < 1e-9);
    // octahedron: faces sharing an edge, only a vertex, or opposite
    let mut oct_v = Vec::new();
    for s in [1.0, -1.0] {
        oct_v.extend([v(s, 0.0, 0.0), v(0.0, s, 0.0), v(0.0, 0.0, s)]);
    }
    let oct = triangle_faces(&oct_v, 2f64.sqrt());
    assert_eq!(oct.len(), 8);
    let worst = row_sums(&oct);
    println!("octahedron: worst |row sum − 1| = {worst:.2e}");
    assert!(worst < 1e-9);
    // icosahedron
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut ico_v = Vec::new();
    for a in [1.0, -1.0] {
        for b in [phi, -phi] {
            ico_v.extend([v(0.0, a, b), v(a, b, 0.0), v(b, 0.0, a)]);
        }
    }
    let ico = triangle_faces(&ico_v, 2.0);
    assert_eq!(ico.len(), 20);
    let worst = row_sums(&ico);
    println!("icosahedron: worst |row sum − 1| = {worst:.2e}");
    assert!(worst < 1e-9);
}

#[test]
fn close_parallel_plates_match_howell_c11() {
    for (size, gap) in [(1.0, 0.01), (10.0, 0.1), (1.0, 0.1), (1.0, 1e-3), (2.0, 0.05)] {
        let a = rect_z(0.0, size, 0.0, size, 0.0, true);
        let b = rect_z(0.0, size, 0.0, size, gap, false);
        let (got, want) = (polygon_to_polygon(&a, &b), howell_c11(size, size, gap));
        println!(
            "parallel {size}x{size} at {gap}: {got:.15} vs {want:.15}, rel err {:.2e}",
            rel(got, want)
        );
        assert!(rel(got, want) < 1e-9, "{size} at {gap}: {got} vs {want}");
    }
    // 10x10 at 0.1 is 1x1 at 0.01
    let f1 = polygon_to_polygon(
        &rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true),
        &rect_z(0.0, 1.0, 0.0, 1.0, 0.01, false),
    );
    let f10 = polygon_to_polygon(
        &rect_z(0.0, 10.0, 0.0, 10.0, 0.0, true),
        &rect_z(0.0, 10.0, 0.0, 10.0, 0.1, false),
    );
    assert!(rel(f1, f10) < 1e-12);
    // rectangles of other proportions
    let (got, want) = (
        polygon_to_polygon(
            &rect_z(0.0, 3.0, 0.0, 0.5, 0.0, true),
            &rect_z(0.0, 3.0, 0.0, 0.5, 0.7, false),
        ),
        howell_c11(3.0, 0.5, 0.7),
    );
    assert!(rel(got, want) < 1e-9, "{got} vs {want}");
}

#[test]
fn tilted_parallelograms_match_brute_force() {
    // separated, nothing parallel or perpendicular: every edge pair takes the quadrature path
    let a = [v(0.0, 0.0, 0.0), v(1.0, 0.2, 0.1), v(0.3, 0.9, -0.1)];
    let b = [v(0.4, 0.1, 1.2), v(0.3, 0.8, 0.4), v(0.9, -0.2, 0.3)];
    let (pa, pb) = (parallelogram(a), parallelogram(b));
    // each wholly in front of the other (the brute force needs a smooth kernel)
    let (na, nb) = (a[1].cross(a[2]), b[1].cross(b[2]));
    assert!(pb.iter().all(|p| (*p - a[0]).dot(na) > 0.1) && pa.iter().all(|p| (*p - b[0]).dot(nb) > 0.1));
    let want = brute_force(a, b, 24, 2);
    let got = polygon_to_polygon(&pa, &pb);
    println!(
        "tilted: {got:.15} vs brute force {want:.15}, rel {:.2e}",
        rel(got, want)
    );
    assert!(want > 0.01 && rel(got, want) < 1e-9, "{got} vs {want}");
    assert!(rel(coupling(&pa, &pb), coupling(&pb, &pa)) < 1e-9);
}

#[test]
fn coaxial_disks_as_256_gons() {
    let ngon = |r: f64, z: f64, up: bool| -> Vec<DVec3> {
        let p: Vec<DVec3> = (0..256)
            .map(|k| 2.0 * PI * k as f64 / 256.0)
            .map(|t| v(r * t.cos(), r * t.sin(), z))
            .collect();
        if up {
            p
        } else {
            p.into_iter().rev().collect()
        }
    };
    for case in cases().iter().filter(|c| c["first"].get("disk").is_some()) {
        let id = case["id"].as_str().unwrap();
        // ids are disks-r<r1>-r<r2>-a<distance>
        let nums: Vec<f64> = id
            .trim_start_matches("disks-")
            .split('-')
            .map(|s| s[1..].parse().unwrap())
            .collect();
        let (a, b) = (ngon(nums[0], 0.0, true), ngon(nums[1], nums[2], false));
        let (got, want) = (polygon_to_polygon(&a, &b), case["F"].as_f64().unwrap());
        println!(
            "{id}: 256-gons {got:.12} vs disks {want:.12}, rel {:.2e}",
            rel(got, want)
        );
        assert!(rel(got, want) < 1e-3, "{id}");
    }
}

#[test]
fn scale_invariance() {
    let (a, b) = c14_pair(1.0, 0.7, 1.3);
    let tri = orient_inward(vec![v(0.2, 0.3, 0.5), v(0.9, 0.4, 0.7), v(0.3, 0.8, 0.6)]);
    let pairs = [
        (a.clone(), b.clone()),
        (
            rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true),
            rect_z(0.0, 1.0, 0.0, 1.0, 0.01, false),
        ),
        (rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true), tri),
    ];
    for (a, b) in &pairs {
        let f = polygon_to_polygon(a, b);
        for s in [1e-3, 0.37, 1e3] {
            let shift = v(5.0, -3.0, 2.0) * s;
            let fs = polygon_to_polygon(
                &transform(a, s, generic_rotation(), shift),
                &transform(b, s, generic_rotation(), shift),
            );
            assert!(rel(fs, f) < 1e-10, "scale {s}: {fs} vs {f}");
            let gs = coupling(
                &transform(a, s, DQuat::IDENTITY, DVec3::ZERO),
                &transform(b, s, DQuat::IDENTITY, DVec3::ZERO),
            );
            assert!(rel(gs, coupling(a, b) * s * s) < 1e-10, "coupling at scale {s}");
        }
    }
}

#[test]
fn facing_away_coplanar_and_degenerate_give_zero() {
    let a = rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true);
    // second one facing up, above: sees nothing of a
    assert_eq!(polygon_to_polygon(&a, &rect_z(0.0, 1.0, 0.0, 1.0, 1.0, true)), 0.0);
    // first facing down, second above facing down
    assert_eq!(
        polygon_to_polygon(
            &rect_z(0.0, 1.0, 0.0, 1.0, 0.0, false),
            &rect_z(0.0, 1.0, 0.0, 1.0, 1.0, false)
        ),
        0.0
    );
    // behind
    assert_eq!(polygon_to_polygon(&a, &rect_z(0.0, 1.0, 0.0, 1.0, -1.0, false)), 0.0);
    // perpendicular plates with the second facing away from the first
    let (p, q) = c14_pair(1.0, 1.0, 1.0);
    let q_rev: Vec<DVec3> = q.iter().rev().copied().collect();
    assert_eq!(polygon_to_polygon(&p, &q_rev), 0.0);
    // coplanar: neighbours, overlapping, identical
    assert_eq!(polygon_to_polygon(&a, &rect_z(1.0, 2.0, 0.0, 1.0, 0.0, true)), 0.0);
    assert_eq!(polygon_to_polygon(&a, &rect_z(0.5, 2.0, 0.0, 1.0, 0.0, true)), 0.0);
    assert_eq!(polygon_to_polygon(&a, &a), 0.0);
    assert_eq!(polygon_to_polygon(&a, &rect_z(0.0, 1.0, 0.0, 1.0, 0.0, false)), 0.0);
    // degenerate
    let z = DVec3::ZERO;
    let cases: Vec<Vec<DVec3>> = vec![
        vec![],
        vec![z],
        vec![z, DVec3::X],
        vec![z, z, z],
        vec![z, DVec3::X, DVec3::X * 2.0],
        vec![z, DVec3::X, v(f64::NAN, 0.0, 1.0)],
        vec![z, DVec3::X, v(f64::INFINITY, 0.0, 1.0)],
        vec![v(0.5, 0.5, 1.0); 4],
    ];
    for d in &cases {
        assert_eq!(polygon_to_polygon(&a, d), 0.0, "{d:?}");
        assert_eq!(polygon_to_polygon(d, &a), 0.0, "{d:?}");
        assert_eq!(coupling(d, &a), 0.0, "{d:?}");
    }
    // a polygon with repeated vertices is not degenerate
    let b = rect_z(0.0, 1.0, 0.0, 1.0, 1.0, false);
    let mut b_rep = b.clone();
    b_rep.insert(2, b[2]);
    assert!(rel(polygon_to_polygon(&a, &b_rep), polygon_to_polygon(&a, &b)) < 1e-14);
}

#[test]
fn reciprocity_in_general_position() {
    let shapes: Vec<Vec<DVec3>> = vec![
        rect_z(0.0, 1.0, 0.0, 1.0, 0.0, true),
        orient_inward(vec![v(2.5, -0.5, 0.2), v(3.0, 2.5, 1.5), v(0.2, 2.4, 1.8)]),
        vec![v(0.0, 0.0, 2.0), v(0.0, 1.0, 2.0), v(1.5, 1.2, 1.0), v(1.0, -0.2, 1.2)],
        vec![v(1.0, 0.0, 0.0), v(1.0, 0.0, 1.0), v(1.0, 1.0, 1.0), v(1.0, 1.0, 0.0)],
    ];
    let mut worst: f64 = 0.0;
    for a in &shapes {
        for b in &shapes {
            let (g, h) = (coupling(a, b), coupling(b, a));
            if g > 0.0 || h > 0.0 {
                worst = worst.max(rel(g, h));
            }
        }
    }
    println!("reciprocity: worst relative difference {worst:.2e}");
    assert!(worst < 1e-9);
}

#[test]
fn irregular_tetrahedra_close() {
    // row sums of closed irregular tetrahedra, flat and needle-like ones included: shared edges
    // and shared vertices at arbitrary angles
    let shapes = [
        [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.2, 0.9, 0.0), v(0.3, 0.3, 0.8)],
        [
            v(0.1, -0.3, 0.2),
            v(2.0, 0.4, -0.1),
            v(0.5, 1.7, 0.3),
            v(0.9, 0.6, 0.05),
        ],
        [v(0.0, 0.0, 0.0), v(5.0, 0.0, 0.0), v(2.5, 0.1, 0.0), v(2.5, 0.05, 0.1)],
        [
            v(0.0, 0.0, 0.0),
            v(0.01, 0.0, 0.0),
            v(0.0, 0.01, 0.0),
            v(0.003, 0.004, 3.0),
        ],
    ];
    for (k, t) in shapes.iter().enumerate() {
        let faces: Vec<Vec<DVec3>> = [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]
            .iter()
            .map(|f| {
                let c = (t[0] + t[1] + t[2] + t[3]) / 4.0;
                orient_inward(f.iter().map(|&i| t[i] - c).collect())
            })
            .collect();
        let worst = row_sums(&faces);
        println!("tetrahedron {k}: worst |row sum − 1| = {worst:.2e}");
        assert!(worst < 1e-9, "tetrahedron {k}: {worst}");
    }
}

#[test]
fn nearly_parallel_and_nearly_collinear_edges() {
    // Parallel plates, one turned about the common axis by θ: F(θ) = F(−θ), so F(θ) − F(0) = O(θ²).
    let a = rect_z(-0.5, 0.5, -0.5, 0.5, 0.0, true);
    let b = rect_z(-0.5, 0.5, -0.5, 0.5, 0.1, false);
    let f0 = polygon_to_polygon(&a, &b);
    for theta in [1e-14, 1e-12, 1e-10, 1e-8, 1e-6] {
        let bt = transform(&b, 1.0, DQuat::from_rotation_z(theta), DVec3::ZERO);
        let f = polygon_to_polygon(&a, &bt);
        println!("turned by {theta:e}: F − F(0) = {:.2e}", f - f0);
        assert!((f - f0).abs() < 1e-10, "θ = {theta}: {f} vs {f0}");
    }
    // Perpendicular plates sharing an edge, the second turned about the vertical through one end
    // of the common edge: the edges at that vertex are nearly collinear. F is continuous in θ
    // (first order), and the pair still separates (no plate behind the other) for θ > 0.
    let (p, q) = c14_pair(1.0, 1.0, 1.0);
    let f0 = polygon_to_polygon(&p, &q);
    for theta in [1e-14, 1e-12, 1e-10, 1e-8] {
        let qt = transform(&q, 1.0, DQuat::from_rotation_z(-theta), DVec3::ZERO);
        let f = polygon_to_polygon(&p, &qt);
        println!("wedge turned by {theta:e}: F − F(0) = {:.2e}", f - f0);
        assert!((f - f0).abs() < 1e-9 + 10.0 * theta, "θ = {theta}: {f} vs {f0}");
        assert!(rel(coupling(&p, &qt), coupling(&qt, &p)) < 1e-9);
    }
}

#[test]
fn far_apart_polygons_match_brute_force() {
    // near the switch-over between the contour sum and the far-field rule, and far beyond it
    let r = generic_rotation();
    let mut worst: f64 = 0.0;
    for c in [3.0, 8.0, 11.0, 12.0, 30.0, 1e3, 1e5] {
        let a = [v(0.0, 0.0, 0.0), v(1.0, 0.2, 0.1), v(0.3, 0.9, -0.1)];
        let b = [
            r * v(0.1, 0.2, 0.0) + v(0.3, 0.2, c),
            r * v(0.3, 0.8, 0.4),
            r * v(0.9, -0.2, 0.3),
        ];
        let b = if b[1].cross(b[2]).z < 0.0 {
            b
        } else {
            [b[0], b[2], b[1]]
        };
        let (got, want) = (
            polygon_to_polygon(&parallelogram(a), &parallelogram(b)),
            brute_force(a, b, 12, 1),
        );
        println!(
            "distance {c:e}: F = {got:.6e}, brute force {want:.6e}, rel {:.1e}",
            rel(got, want)
        );
        worst = worst.max(rel(got, want));
        assert!(
            rel(
                coupling(&parallelogram(a), &parallelogram(b)),
                coupling(&parallelogram(b), &parallelogram(a))
            ) < 1e-9
        );
    }
    assert!(worst < 1e-9, "{worst}");
    // concave polygons far apart: additivity of the L-shape holds on the far-field route too
    let l = vec![
        v(0.0, 0.0, 0.0),
        v(2.0, 0.0, 0.0),
        v(2.0, 1.0, 0.0),
        v(1.0, 1.0, 0.0),
        v(1.0, 2.0, 0.0),
        v(0.0, 2.0, 0.0),
    ];
    let target = rect_z(0.5, 1.7, 0.3, 1.9, 40.0, false);
    let parts = coupling(&rect_z(0.0, 2.0, 0.0, 1.0, 0.0, true), &target)
        + coupling(&rect_z(0.0, 1.0, 1.0, 2.0, 0.0, true), &target);
    assert!(rel(coupling(&l, &target), parts) < 1e-10);
    // and the limit A_b cos cos / (π D²) for tiny polygons
    let tiny = 1e-4;
    let f = polygon_to_polygon(
        &rect_z(0.0, tiny, 0.0, tiny, 0.0, true),
        &rect_z(0.0, tiny, 0.0, tiny, 1.0, false),
    );
    assert!(rel(f, tiny * tiny / PI) < 1e-7, "{f}");
}
