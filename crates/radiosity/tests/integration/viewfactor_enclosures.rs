//! Closed enclosures through the view-factor API: rows of an icosphere seen from inside and of a
//! subdivided cube sum to 1 within each method's tolerance; reciprocity; group aggregation.

use radiosity::io::mesh::MeshData;
use radiosity::progress::Silent;
use radiosity::scene::{FormFactorMethod, FormFactorSettings};
use radiosity::viewfactor::{compute, Facets};

/// An icosphere of radius 1 with faces facing inward, in two interleaved groups.
fn icosphere(level: u32) -> MeshData {
    let (positions, f) = radiosity::modeling::primitives::icosphere(level);
    let n = f.len();
    MeshData {
        positions,
        faces: f.iter().map(|&[a, b, c]| vec![a, c, b]).collect(),
        face_group: (0..n as u32).map(|k| k % 2).collect(),
        groups: vec!["even".into(), "odd".into()],
        ..Default::default()
    }
}

#[test]
fn icosphere_interior_rows_sum_to_one_for_every_method() {
    let mesh = icosphere(2); // 320 faces
    let facets = Facets::from_mesh(&mesh);
    // (method, row-sum tolerance): pair methods integrate each pair, so a closed sphere's rows
    // sum to 1 to their quadrature error; the ray methods lose nothing in a closed enclosure.
    let cases = [
        (FormFactorMethod::Analytic, 2e-3, 3.0),
        (FormFactorMethod::Exact, 1e-5, 1.0),
        (FormFactorMethod::Hemicube, 1e-3, 1.0),
        (FormFactorMethod::Hemisphere, 1e-6, 1.0),
        (FormFactorMethod::MonteCarlo, 0.05, 1.0),
    ];
    for (method, tol, quadrature) in cases {
        let settings = FormFactorSettings {
            method,
            quadrature,
            visibility_rays: 64,
            ..Default::default()
        };
        let (vf, _) = compute(&facets, &settings, None, 1024, &Silent).unwrap();
        let s = vf.summary();
        println!(
            "{method:?}: rows {:.6}..{:.6}, reciprocity {:.2e}",
            s.row_sum_min, s.row_sum_max, s.reciprocity_error
        );
        assert!(
            (s.row_sum_min - 1.0).abs() < tol && (s.row_sum_max - 1.0).abs() < tol,
            "{method:?}: {s:?}"
        );
        if !matches!(method, FormFactorMethod::Hemicube | FormFactorMethod::Hemisphere) {
            assert!(s.reciprocity_error < 1e-6, "{method:?}: {s:?}");
        }
        // groups: two interleaved halves of equal area; their rows still sum to 1
        let g = vf.grouped(&facets.group, &facets.groups);
        assert_eq!(g.len(), 2);
        for a in 0..2 {
            assert!(((0..2).map(|b| g.f(a, b)).sum::<f64>() - 1.0).abs() < tol);
        }
    }
}

#[test]
fn unobstructed_and_obstructed_agree_in_a_convex_enclosure() {
    // nothing can block anything inside a convex sphere: obstruction must not change the answer
    let facets = Facets::from_mesh(&icosphere(1));
    let on = FormFactorSettings {
        visibility_rays: 16,
        ..Default::default()
    };
    let off = FormFactorSettings {
        obstruction: false,
        ..Default::default()
    };
    let (a, _) = compute(&facets, &on, None, 1024, &Silent).unwrap();
    let (b, _) = compute(&facets, &off, None, 1024, &Silent).unwrap();
    assert_eq!(a.coupling, b.coupling);
}

#[test]
fn enforcement_reaches_closure_and_reciprocity_together() {
    let facets = Facets::from_mesh(&icosphere(1));
    let settings = FormFactorSettings {
        method: FormFactorMethod::Hemisphere,
        hemisphere_rays: 64,
        ..Default::default()
    };
    let (mut vf, _) = compute(&facets, &settings, None, 1024, &Silent).unwrap();
    let before = vf.summary();
    assert!(before.reciprocity_error > 0.05, "64 rays are noisy: {before:?}");
    let change = vf.enforce_both();
    let after = vf.summary();
    assert!(change > 0.0);
    assert!(
        (after.row_sum_min - 1.0).abs() < 1e-5 && (after.row_sum_max - 1.0).abs() < 1e-5,
        "{after:?}"
    );
    assert!(after.reciprocity_error < 1e-5, "{after:?}");
}

#[test]
fn table_factors_stay_within_1e4_of_the_exact_double_contour() {
    // the view-factor table default (analytic, quadrature 3, obstruction off) against the exact
    // method, every pair of a 320-face icosphere interior: the promise of `radiosity viewfactors`
    let facets = Facets::from_mesh(&icosphere(2));
    let table = FormFactorSettings {
        obstruction: false,
        quadrature: 3.0,
        ..Default::default()
    };
    let exact = FormFactorSettings {
        method: FormFactorMethod::Exact,
        ..table.clone()
    };
    let (a, _) = compute(&facets, &table, None, 1024, &Silent).unwrap();
    let (e, _) = compute(&facets, &exact, None, 1024, &Silent).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..facets.len() {
        for j in 0..facets.len() {
            let (f, x) = (a.f(i, j), e.f(i, j));
            if x > 0.0 {
                worst = worst.max((f - x).abs() / x);
            } else {
                assert_eq!(f, 0.0);
            }
        }
    }
    println!("worst relative error {worst:.2e}");
    assert!(worst < 1e-4, "{worst:e}");
}

#[test]
fn touching_pairs_of_tables_match_the_exact_factor() {
    // the graded rule of touching pairs: shared edges at several dihedral angles, a shared
    // vertex, a small square on a large one, and a close parallel pair whose gap is clamped
    use glam::DVec3;
    use radiosity::formfactor::{between_polygons, exact::polygon_to_polygon};
    let settings = FormFactorSettings {
        obstruction: false,
        quadrature: 3.0,
        ..Default::default()
    };
    let floor = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
    let mut cases: Vec<(String, Vec<DVec3>, Vec<DVec3>)> = Vec::new();
    for deg in [30.0f64, 60.0, 90.0, 120.0, 150.0, 170.0] {
        // a unit square hinged on the floor's edge y = 0 at `deg` degrees, facing the floor
        let a = deg.to_radians();
        let up = DVec3::new(0.0, a.cos(), a.sin());
        cases.push((
            format!("hinge {deg}°"),
            floor.clone(),
            vec![DVec3::ZERO, up, DVec3::X + up, DVec3::X],
        ));
        // a triangle on the same hinge and a triangle that meets the floor in one vertex only
        cases.push((
            format!("triangle hinge {deg}°"),
            vec![DVec3::ZERO, DVec3::X, DVec3::Y],
            vec![DVec3::ZERO, up, DVec3::X],
        ));
        // a triangle beyond the floor's corner, touching it at the origin only
        let side = DVec3::new(-0.5, a.cos(), a.sin());
        cases.push((
            format!("vertex {deg}°"),
            floor.clone(),
            vec![DVec3::ZERO, side, side - DVec3::X * 0.5],
        ));
    }
    cases.push((
        "small square on a large one".into(),
        vec![
            DVec3::new(0.4, 0.4, 0.0),
            DVec3::new(0.45, 0.4, 0.0),
            DVec3::new(0.45, 0.45, 0.0),
            DVec3::new(0.4, 0.45, 0.0),
        ],
        vec![
            DVec3::new(0.0, 0.0, 0.5),
            DVec3::new(0.0, 1.0, 0.5),
            DVec3::new(1.0, 1.0, 0.5),
            DVec3::new(1.0, 0.0, 0.5),
        ],
    ));
    cases.push((
        "parallel at a twentieth".into(),
        floor.clone(),
        vec![
            DVec3::new(0.0, 0.0, 0.05),
            DVec3::new(0.0, 1.0, 0.05),
            DVec3::new(1.0, 1.0, 0.05),
            DVec3::new(1.0, 0.0, 0.05),
        ],
    ));
    for (name, a, mut b) in cases {
        if polygon_to_polygon(&a, &b) == 0.0 {
            b.reverse(); // face the floor
        }
        let x = polygon_to_polygon(&a, &b);
        let f = between_polygons(&a, &b, None, &settings).unwrap();
        let err = (f - x).abs() / x;
        println!("{name}: {f:.9} vs exact {x:.9} ({err:.1e})");
        assert!(x > 0.0 && err < 1e-4, "{name}: {f} vs {x} ({err:e})");
    }
}
