//! Implicit surfaces by marching cubes: closed, outward, measured against closed forms.

use glam::DVec3;
use radiosity::modeling::implicit::{mesh_function, mesh_samples, Field, Grid, Primitive};
use std::f64::consts::PI;

fn sphere(r: f64) -> Field {
    Field::Primitive(Primitive::Sphere {
        center: DVec3::new(0.013, -0.021, 0.007),
        radius: r,
    })
}

/// A tiny deterministic generator (SplitMix64), so the random fields need no dependency.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn random_fields_give_closed_meshes() {
    // every case and every pair of neighbouring cases occurs: the table is crack-free
    for seed in 0..20u64 {
        let mut s = seed;
        let grid = Grid {
            origin: DVec3::ZERO,
            spacing: DVec3::ONE,
            cells: [9, 8, 37],
        };
        let [nx, ny, nz] = grid.cells;
        let mut values = Vec::new();
        for k in 0..=nz {
            for j in 0..=ny {
                for i in 0..=nx {
                    let face = i == 0 || j == 0 || k == 0 || i == nx || j == ny || k == nz;
                    let v = splitmix(&mut s) - 0.5;
                    values.push(if face { v.abs() + 0.01 } else { v });
                }
            }
        }
        let m = mesh_samples(&grid, &values);
        assert!(!m.triangles.is_empty());
        assert_eq!(m.check_closed(), Ok(()), "seed {seed}");
        assert!(m.volume() > 0.0, "seed {seed}");
        assert_eq!(m.degenerate_count(1e-12), 0, "seed {seed}");
    }
}

#[test]
fn sphere_area_and_volume_converge() {
    let r = 1.0;
    let f = sphere(r);
    let (lo, hi) = (DVec3::splat(-1.25), DVec3::splat(1.25));
    let mut last = (f64::INFINITY, f64::INFINITY);
    for n in [16, 32, 64, 128] {
        let m = mesh_function(&|p| f.value(p), lo, hi, n);
        let ea = (m.area() / (4.0 * PI * r * r) - 1.0).abs();
        let ev = (m.volume() / (4.0 / 3.0 * PI * r.powi(3)) - 1.0).abs();
        eprintln!(
            "n {n}: {} triangles, area error {ea:.2e}, volume error {ev:.2e}",
            m.triangles.len()
        );
        assert_eq!(m.check_closed(), Ok(()));
        assert_eq!(m.euler_characteristic(), 2);
        let h = 2.5 / n as f64;
        // the end gap keeps every triangle above about 0.87e-6 h² (corner slivers)
        assert_eq!(m.degenerate_count(1e-7 * h * h), 0);
        assert!(ea < last.0 && ev < last.1, "errors shrink with the cell size");
        last = (ea, ev);
    }
    assert!(last.0 < 2e-3 && last.1 < 1e-3, "{last:?}");
}
