//! Closed enclosures through the view-factor API: rows of an icosphere seen from inside and of a
//! subdivided cube sum to 1 within each method's tolerance; reciprocity; group aggregation.

use glam::DVec3;
use radiosity::io::mesh::MeshData;
use radiosity::progress::Silent;
use radiosity::scene::{FormFactorMethod, FormFactorSettings};
use radiosity::viewfactor::{compute, Facets};

/// An icosphere of radius 1 with faces facing inward.
fn icosphere(level: u32) -> MeshData {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut cache = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, v: &mut Vec<DVec3>| -> u32 {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) / 2.0).normalize());
                v.len() as u32 - 1
            })
        };
        let mut nf = Vec::new();
        for [a, b, c] in f {
            let (ab, bc, ca) = (mid(a, b, &mut v), mid(b, c, &mut v), mid(c, a, &mut v));
            nf.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    let n = f.len();
    MeshData {
        positions: v,
        faces: f.iter().map(|&[a, b, c]| vec![a, c, b]).collect(),
        face_group: (0..n as u32).map(|k| k % 2).collect(),
        groups: vec!["even".into(), "odd".into()],
    }
}

#[test]
fn icosphere_interior_rows_sum_to_one_for_every_method() {
    let mesh = icosphere(2); // 320 faces
    let facets = Facets::from_mesh(&mesh);
    // (method, row-sum tolerance): pair methods integrate each pair, so a closed sphere's rows
    // sum to 1 to their quadrature error; the ray methods lose nothing in a closed enclosure.
    let cases = [
        (FormFactorMethod::Analytic, 2e-3, 6.0),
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
