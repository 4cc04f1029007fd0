//! View factors in shards of rows: any split, merged, is bit for bit the single run (every
//! method, one element per facet or several); the merge refuses shards of another mesh or other
//! settings, overlaps and gaps, naming the shard; a shard survives its file format.

use glam::DVec3;
use radiosity::io::mesh::MeshData;
use radiosity::progress::Silent;
use radiosity::scene::{FormFactorMethod, FormFactorSettings};
use radiosity::viewfactor::{compute, compute_shard, merge, Facets, Shard, ViewFactors};

/// A closed box of 6 faces and an open box standing in it (obstruction), one group each.
fn boxes() -> MeshData {
    let mut m = MeshData {
        groups: vec!["room".into(), "block".into()],
        ..Default::default()
    };
    let boxes = [
        ([0.0; 3], [4.0, 3.0, 5.0], true),
        ([1.0, 0.0, 1.0], [2.0, 1.0, 3.0], false),
    ];
    for (group, (lo, hi, inward)) in boxes.into_iter().enumerate() {
        for face in radiosity::modeling::box_faces(DVec3::from(lo), DVec3::from(hi), inward) {
            let first = m.positions.len() as u32;
            m.positions.extend(&face);
            m.faces.push((first..first + face.len() as u32).collect());
            m.face_group.push(group as u32);
        }
    }
    m
}

fn settings(method: FormFactorMethod) -> FormFactorSettings {
    FormFactorSettings {
        method,
        visibility_rays: 16,
        monte_carlo_samples: 16,
        hemisphere_rays: 256,
        hemicube_resolution: 32,
        ..Default::default()
    }
}

fn bits(vf: &ViewFactors) -> (Vec<u64>, Vec<u32>, Vec<u32>, Vec<u64>) {
    let c = &vf.coupling;
    (
        c.indptr.clone(),
        c.indices.clone(),
        c.data.iter().map(|g| g.to_bits()).collect(),
        vf.area.iter().map(|a| a.to_bits()).collect(),
    )
}

fn shards(facets: &Facets, s: &FormFactorSettings, size: Option<f64>, cuts: &[usize]) -> Vec<(String, Shard)> {
    cuts.windows(2)
        .map(|w| {
            let shard = compute_shard(facets, s, size, w[0]..w[1], 1024, &Silent).unwrap();
            // through the file format, as the CLI and Dask move them
            let bytes = shard.to_bytes().unwrap();
            let back = Shard::from_bytes(&bytes, "test").unwrap();
            assert_eq!(back, shard);
            (format!("rows-{}-{}.npz", w[0], w[1]), back)
        })
        .collect()
}

#[test]
fn sharded_equals_single_bit_for_bit_for_every_method() {
    let facets = Facets::from_mesh(&boxes());
    let n = facets.len();
    let methods = [
        FormFactorMethod::Analytic,
        FormFactorMethod::Exact,
        FormFactorMethod::MonteCarlo,
        FormFactorMethod::Differential,
        FormFactorMethod::Hemicube,
        FormFactorMethod::Hemisphere,
    ];
    for method in methods {
        for size in [None, Some(1.5)] {
            let s = settings(method);
            let (whole, _) = compute(&facets, &s, size, 1024, &Silent).unwrap();
            assert!(whole.coupling.nnz() < n * n, "{method:?}: a sparse matrix");
            // shards in a shuffled order, one of them empty
            let mut parts = shards(&facets, &s, size, &[0, 5, 5, 9, n]);
            parts.swap(0, 3);
            let merged = merge(parts).unwrap();
            assert_eq!(bits(&merged.vf), bits(&whole), "{method:?}, element size {size:?}");
            assert_eq!(merged.vf.names, whole.names);
            assert_eq!(merged.group, facets.group);
            // and the corrections after the merge: the same as after the single run
            let a = radiosity::viewfactor::finish(whole.clone(), Some((&facets.group, &facets.groups)), &[], false);
            let b = radiosity::viewfactor::finish(merged.vf, Some((&merged.group, &merged.groups)), &[], false);
            assert_eq!(bits(&a.vf), bits(&b.vf));
        }
    }
}

#[test]
fn the_sparse_facet_matrix_is_symmetric_and_closed() {
    let facets = Facets::from_mesh(&boxes());
    // exact visibility, the tables' default: with 16 sampled rays per pair the floor's row
    // sum is off by a ray or two in sixteen (0.877) where the block's foot crosses the cells
    // of the floor's burial mask, which the rays then find blocked
    let s = FormFactorSettings {
        visibility: radiosity::scene::Visibility::Clip,
        ..settings(FormFactorMethod::Analytic)
    };
    let (vf, _) = compute(&facets, &s, None, 1024, &Silent).unwrap();
    let dense = vf.dense_coupling();
    let n = vf.len();
    for a in 0..n {
        for b in 0..n {
            assert_eq!(dense[a * n + b], dense[b * n + a], "symmetric at ({a}, {b})");
        }
    }
    let row_sums: Vec<f64> = (0..6).map(|a| (0..n).map(|b| vf.f(a, b)).sum()).collect();
    for (a, r) in row_sums.iter().enumerate() {
        // one element per face: the burial mask resolves the block's foot to a sixth of the
        // floor's side (the floor's row sums to 0.972)
        assert!((r - 1.0).abs() < 0.1, "room face {a} sees {r} of its hemisphere");
    }
}

#[test]
fn merges_of_mismatched_overlapping_or_gappy_shards_are_refused() {
    let facets = Facets::from_mesh(&boxes());
    let n = facets.len();
    let s = settings(FormFactorSettings::default().method);
    let message = |parts: Vec<(String, Shard)>| merge(parts).unwrap_err().to_string();

    let overlap = shards(&facets, &s, None, &[0, 6, n]);
    let mut parts = overlap.clone();
    parts.push(shards(&facets, &s, None, &[4, 8]).remove(0));
    let m = message(parts);
    assert!(
        m.contains("rows-4-8.npz: rows 4:8 overlap the rows of rows-0-6.npz"),
        "{m}"
    );

    let m = message(
        shards(&facets, &s, None, &[0, 4])
            .into_iter()
            .chain(shards(&facets, &s, None, &[6, n]))
            .collect(),
    );
    assert!(
        m.contains("rows 4:6 are in no shard") && m.contains("--rows 4:6"),
        "{m}"
    );
    let m = message(shards(&facets, &s, None, &[0, 10]));
    assert!(m.contains(&format!("rows 10:{n} are in no shard")), "{m}");

    let other = FormFactorSettings {
        visibility_rays: 64,
        ..s.clone()
    };
    let mut parts = shards(&facets, &s, None, &[0, 6]);
    parts.extend(
        shards(&facets, &other, None, &[6, n])
            .into_iter()
            .map(|(_, sh)| ("other.npz".to_string(), sh)),
    );
    let m = message(parts);
    assert!(
        m.contains("other.npz: the shard's settings differ") && m.contains("hint:"),
        "{m}"
    );

    let mut moved = boxes();
    moved.positions[0].x -= 0.5;
    let moved = Facets::from_mesh(&moved);
    let mut parts = shards(&facets, &s, None, &[0, 6]);
    parts.extend(
        shards(&moved, &s, None, &[6, n])
            .into_iter()
            .map(|(_, sh)| ("moved.npz".to_string(), sh)),
    );
    let m = message(parts);
    assert!(m.contains("moved.npz: the shard is of another mesh"), "{m}");

    let hemi = settings(FormFactorMethod::Hemisphere);
    let mut parts = shards(&facets, &s, None, &[0, 6]);
    parts.extend(shards(&facets, &hemi, None, &[6, n]));
    assert!(message(parts).contains("computed with method hemisphere, not analytic"));
}

#[test]
fn damaged_shards_are_refused_whole() {
    let facets = Facets::from_mesh(&boxes());
    let s = settings(FormFactorMethod::Analytic);
    let shard = compute_shard(&facets, &s, None, 2..7, 1024, &Silent).unwrap();
    let bytes = shard.to_bytes().unwrap();
    assert!(Shard::from_bytes(b"not a zip", "x.npz")
        .unwrap_err()
        .to_string()
        .starts_with("x.npz: not an NPZ"));
    // every single-byte change either reads back as a valid shard or is refused: never a panic
    for k in (0..bytes.len()).step_by(7) {
        let mut b = bytes.clone();
        b[k] ^= 0x5a;
        let _ = Shard::from_bytes(&b, "x.npz");
    }
    let mut bad = shard.clone();
    bad.meta.group[0] = 99;
    let e = Shard::from_bytes(&bad.to_bytes().unwrap(), "x.npz")
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.npz: its names or groups do not match its rows"), "{e}");
    let mut bad = shard.clone();
    bad.indices[0] = 0; // below the diagonal of an upper shard
    let e = Shard::from_bytes(&bad.to_bytes().unwrap(), "x.npz")
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.npz: "), "{e}");
}
