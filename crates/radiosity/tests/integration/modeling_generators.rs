//! Every generator of the modeling kit against closed forms: area (and volume where closed)
//! converging as the tolerance shrinks, and the mesh invariants of closed shapes (every edge used
//! twice with opposite orientation, positive volume, the expected Euler characteristic, no
//! degenerate triangles).

use glam::DVec3;
use radiosity::modeling::curves::{BSpline, Curve};
use radiosity::modeling::expr::Expr;
use radiosity::modeling::fit::{fit_bspline, FitOptions};
use radiosity::modeling::primitives;
use radiosity::modeling::surfaces;
use radiosity::modeling::sweep;
use radiosity::modeling::tessellate::Resolved;
use radiosity::modeling::trimesh::TriMesh;
use std::f64::consts::{PI, TAU};

fn tol(chordal: f64) -> Resolved {
    Resolved {
        chordal,
        angle: PI, // the chordal tolerance alone
        segments: None,
    }
}

fn circle(r: f64) -> Curve {
    Curve::Arc {
        center: DVec3::ZERO,
        radius: r,
        start: 0.0,
        end: TAU,
    }
}

/// Closed, outward, of the given Euler characteristic, without degenerate triangles.
fn assert_solid(m: &TriMesh, euler: i64, what: &str) {
    assert_eq!(m.check_closed(), Ok(()), "{what}: not closed");
    assert!(m.volume() > 0.0, "{what}: volume {} not positive", m.volume());
    assert_eq!(m.euler_characteristic(), euler, "{what}: Euler characteristic");
    let scale = m.area() / m.triangles.len() as f64;
    assert_eq!(m.degenerate_count(1e-9 * scale), 0, "{what}: degenerate triangles");
}

/// Relative errors of (area, volume) for a generator at a sequence of tolerances: they must
/// shrink, and end below `last`.
fn converges(
    what: &str,
    make: &dyn Fn(&Resolved) -> TriMesh,
    area: f64,
    volume: Option<f64>,
    euler: Option<i64>,
    last: f64,
) {
    let mut prev = (f64::MAX, f64::MAX);
    for (k, t) in [1e-2, 1e-3, 1e-4].into_iter().enumerate() {
        let m = make(&tol(t));
        if let Some(e) = euler {
            assert_solid(&m, e, what);
        }
        let ea = (m.area() - area).abs() / area;
        let ev = volume.map_or(0.0, |v| (m.volume() - v).abs() / v);
        assert!(
            ea < prev.0 || ea < 1e-12,
            "{what}: area error {ea} did not shrink at tolerance {t}"
        );
        assert!(
            ev < prev.1 || ev < 1e-12,
            "{what}: volume error {ev} did not shrink at tolerance {t}"
        );
        if k == 2 {
            assert!(ea < last && ev < last, "{what}: errors {ea}, {ev} at tolerance {t}");
        }
        prev = (ea, ev);
    }
}

#[test]
fn uv_sphere_and_icosphere() {
    let r = 1.5;
    converges(
        "uv sphere",
        &|t| primitives::uv_sphere(r, t).unwrap(),
        4.0 * PI * r * r,
        Some(4.0 / 3.0 * PI * r.powi(3)),
        Some(2),
        2e-4,
    );
    converges(
        "icosphere",
        &|t| primitives::icosphere_mesh(r, t, None),
        4.0 * PI * r * r,
        Some(4.0 / 3.0 * PI * r.powi(3)),
        Some(2),
        2e-4,
    );
    // one vertex per pole: every vertex is distinct
    let m = primitives::uv_sphere(r, &tol(1e-3)).unwrap();
    let mut w = m.clone();
    w.weld(1e-9);
    assert_eq!(w.positions.len(), m.positions.len());
}

#[test]
fn torus() {
    let (big, small) = (2.0, 0.5);
    converges(
        "torus",
        &|t| primitives::torus(big, small, t).unwrap(),
        4.0 * PI * PI * big * small,
        Some(2.0 * PI * PI * big * small * small),
        Some(0),
        2e-4,
    );
}

#[test]
fn cone_cylinder_disk() {
    let (r, h) = (1.0, 2.0);
    converges(
        "cone lateral",
        &|t| primitives::cone(r, 0.0, h, false, t).unwrap(),
        PI * r * (r * r + h * h).sqrt(),
        None,
        None,
        1e-3,
    );
    converges(
        "closed cone",
        &|t| primitives::cone(r, 0.0, h, true, t).unwrap(),
        PI * r * (r * r + h * h).sqrt() + PI * r * r,
        Some(PI * r * r * h / 3.0),
        Some(2),
        1e-3,
    );
    converges(
        "cylinder",
        &|t| primitives::cylinder(r, h, true, t).unwrap(),
        TAU * r * h + 2.0 * PI * r * r,
        Some(PI * r * r * h),
        Some(2),
        1e-3,
    );
    converges(
        "disk",
        &|t| primitives::disk(r, t).unwrap(),
        PI * r * r,
        None,
        None,
        1e-3,
    );
    let d = primitives::disk(r, &tol(1e-3)).unwrap();
    for t in 0..d.triangles.len() {
        let [a, b, c] = d.corners(t);
        assert!((b - a).cross(c - a).z > 0.0, "the disk faces +z");
    }
    let b = primitives::box_mesh(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0));
    assert_solid(&b, 2, "box");
    assert!((b.volume() - 6.0).abs() < 1e-12 && (b.area() - 22.0).abs() < 1e-12);
}

#[test]
fn revolved_segment_is_a_frustum() {
    let (r1, r2, h) = (1.0, 0.4, 1.5);
    let seg = Curve::Polyline {
        points: vec![DVec3::new(r1, 0.0, 0.0), DVec3::new(r2, h, 0.0)],
        closed: false,
    };
    converges(
        "frustum",
        &|t| sweep::revolve(&seg, 360.0, None, t).unwrap(),
        PI * (r1 + r2) * ((r1 - r2).powi(2) + h * h).sqrt(),
        None,
        None,
        1e-3,
    );
    // a partial revolution of a closed profile is closed by its caps: a quarter torus
    let ring = Curve::Arc {
        center: DVec3::new(2.0, 0.0, 0.0),
        radius: 0.5,
        start: 0.0,
        end: TAU,
    };
    let q = sweep::revolve(&ring, 90.0, None, &tol(1e-4)).unwrap();
    assert_solid(&q, 2, "quarter torus");
    let v = 2.0 * PI * PI * 2.0 * 0.25 / 4.0;
    assert!((q.volume() - v).abs() / v < 1e-3);
    // a half sphere wedge: the profile ends on the axis, the caps share the axis edge
    let arc = Curve::Arc {
        center: DVec3::ZERO,
        radius: 1.0,
        start: -PI / 2.0,
        end: PI / 2.0,
    };
    let w = sweep::revolve(&arc, 180.0, None, &tol(1e-4)).unwrap();
    assert_solid(&w, 2, "half sphere");
    assert!((w.volume() - 2.0 / 3.0 * PI).abs() < 2e-3);
}

#[test]
fn extruded_circle_is_a_cylinder_and_twist_keeps_volume() {
    let (r, h) = (0.7, 2.0);
    converges(
        "extruded circle",
        &|t| sweep::extrude(&circle(r), h, 0.0, 1.0, None, t).unwrap(),
        TAU * r * h + 2.0 * PI * r * r,
        Some(PI * r * r * h),
        Some(2),
        1e-3,
    );
    // a square twisted by 90°: every section is the square, so the volume is side² · h
    let square = Curve::Polyline {
        points: vec![
            DVec3::new(-0.5, -0.5, 0.0),
            DVec3::new(0.5, -0.5, 0.0),
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::new(-0.5, 0.5, 0.0),
        ],
        closed: true,
    };
    let t = sweep::extrude(&square, h, PI / 2.0, 1.0, None, &tol(1e-4)).unwrap();
    assert_solid(&t, 2, "twisted square");
    assert!((t.volume() - h).abs() / h < 1e-3, "{}", t.volume());
    // end scale 0 closes the top in a point: a cone of volume A h / 3
    let c = sweep::extrude(&circle(r), h, 0.0, 0.0, None, &tol(1e-4)).unwrap();
    assert_solid(&c, 2, "scaled to a point");
    let v = PI * r * r * h / 3.0;
    assert!((c.volume() - v).abs() / v < 1e-3);
}

#[test]
fn generalized_cone_over_a_circle() {
    let (r, h) = (1.0, 1.5);
    converges(
        "generalized cone",
        &|t| sweep::generalized_cone(&circle(r), DVec3::new(0.0, 0.0, h), None, t).unwrap(),
        PI * r * (r * r + h * h).sqrt() + PI * r * r,
        Some(PI * r * r * h / 3.0),
        Some(2),
        1e-3,
    );
    // an oblique apex keeps the volume (Cavalieri)
    let m = sweep::generalized_cone(&circle(r), DVec3::new(0.8, -0.3, h), None, &tol(1e-4)).unwrap();
    assert_solid(&m, 2, "oblique cone");
    let v = PI * r * r * h / 3.0;
    assert!((m.volume() - v).abs() / v < 1e-3);
}

#[test]
fn helix_sweep_has_no_frame_flips_and_no_self_intersection() {
    let (rh, pitch, turns, r) = (1.0, 0.8, 3.0, 0.2);
    let path = Curve::Helix {
        radius: rh,
        pitch,
        turns,
    };
    let t = tol(1e-4);
    let (_, frames) = sweep::path_frames(&path, r, 0.0, &t).unwrap();
    for w in frames.windows(2) {
        // adjacent frames turn by a small angle, never flip
        let turn = w[0].r.dot(w[1].r).clamp(-1.0, 1.0).acos();
        assert!(turn < 0.2, "frame turned by {turn} rad");
        assert!((w[1].r.dot(w[1].t)).abs() < 1e-9 && (w[1].r.cross(w[1].s) - w[1].t).length() < 1e-9);
    }
    let m = sweep::sweep(&circle(r), &path, 0.0, 1.0, None, &t).unwrap();
    assert_solid(&m, 2, "helix tube");
    // Pappus: volume = section area × path length, lateral area = perimeter × length
    let length = turns * (TAU * rh).hypot(pitch);
    let v = PI * r * r * length;
    assert!((m.volume() - v).abs() / v < 2e-3, "{} vs {v}", m.volume());
    // no self-intersection: every vertex is nearest to the path at the tube's radius, so no part
    // of the tube enters another (the path's reach exceeds the tube radius here)
    let dense: Vec<DVec3> = (0..=6000).map(|k| path.point(turns * k as f64 / 6000.0)).collect();
    for p in &m.positions {
        let d = dense.iter().map(|q| (*q - *p).length()).fold(f64::MAX, f64::min);
        assert!(d > 0.0 && d <= r * 1.001, "vertex at {d} from the path");
        assert!(
            d > 0.95 * r || (p.z < 1e-9 || p.z > pitch * turns - 1e-9),
            "vertex at {d}, inside the tube"
        );
    }
}

#[test]
fn sweep_along_a_closed_path_joins_without_a_twist_jump() {
    // a circle swept along a circle is a torus; along a closed trefoil-like 3D path the frames
    // come back turned by the holonomy angle, spread over the path
    let (big, small) = (2.0, 0.3);
    let m = sweep::sweep(&circle(small), &circle(big), 0.0, 1.0, None, &tol(1e-4)).unwrap();
    assert_solid(&m, 0, "swept torus");
    let a = 4.0 * PI * PI * big * small;
    assert!((m.area() - a).abs() / a < 1e-3);
    let knot = Curve::Parametric {
        x: Expr::compile("sin(t) + 2*sin(2*t)", &["t"]).unwrap(),
        y: Expr::compile("cos(t) - 2*cos(2*t)", &["t"]).unwrap(),
        z: Expr::compile("-sin(3*t)", &["t"]).unwrap(),
        range: [0.0, TAU],
    };
    assert!(knot.closed());
    let t = tol(1e-3);
    let (_, frames) = sweep::path_frames(&knot, 0.2, 0.0, &t).unwrap();
    let n = frames.len();
    let joint = frames[n - 1].r.dot(frames[0].r).clamp(-1.0, 1.0).acos();
    let inner = frames
        .windows(2)
        .map(|w| w[0].r.dot(w[1].r).clamp(-1.0, 1.0).acos())
        .fold(0.0, f64::max);
    assert!(
        joint <= inner * 1.5 + 1e-9,
        "twist jump {joint} at the joint, {inner} elsewhere"
    );
    let tube = sweep::sweep(&circle(0.2), &knot, 0.0, 1.0, None, &t).unwrap();
    assert_eq!(tube.check_closed(), Ok(()));
    assert_eq!(tube.euler_characteristic(), 0);
}

#[test]
fn parametric_sphere_wraps_its_seam_and_collapses_its_poles() {
    let x = Expr::compile("cos(s) * sin(t)", &["s", "t"]).unwrap();
    let y = Expr::compile("sin(s) * sin(t)", &["s", "t"]).unwrap();
    let z = Expr::compile("cos(t)", &["s", "t"]).unwrap();
    converges(
        "parametric sphere",
        &|t| surfaces::parametric(&x, &y, &z, [0.0, TAU], [0.0, PI], t).unwrap(),
        4.0 * PI,
        Some(4.0 / 3.0 * PI),
        Some(2),
        // within 1e-4 of the unit sphere everywhere: volume within 3·1e-4 relative
        3e-4,
    );
}

#[test]
fn height_fields() {
    // a plane is exact whatever the tolerance
    let f = Expr::compile("0.5*x + 0.25*y", &["x", "y"]).unwrap();
    let m = surfaces::height_expr(&f, [0.0, 2.0], [0.0, 1.0], &tol(1e-2)).unwrap();
    let a = 2.0 * (1.0f64 + 0.25 + 0.0625).sqrt();
    assert!((m.area() - a).abs() < 1e-12);
    // z = x² + y² over the unit square: area ∫∫ √(1 + 4x² + 4y²), converging
    let f = Expr::compile("x^2 + y^2", &["x", "y"]).unwrap();
    // the reference value by a fine midpoint rule
    let n = 2000;
    let mut area = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (x, y) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            area += (1.0 + 4.0 * x * x + 4.0 * y * y).sqrt();
        }
    }
    area /= (n * n) as f64;
    converges(
        "paraboloid",
        &|t| surfaces::height_expr(&f, [0.0, 1.0], [0.0, 1.0], t).unwrap(),
        area,
        None,
        None,
        1e-4,
    );
}

#[test]
fn chordal_tolerance_puts_polygons_where_objects_are_large_and_curved() {
    let t = tol(1e-3);
    let small = primitives::uv_sphere(1.0, &t).unwrap();
    let large = primitives::uv_sphere(10.0, &t).unwrap();
    assert!(large.triangles.len() > 4 * small.triangles.len());
    // a profile with a sharp bend and a straight part: samples gather at the bend
    let bend = Curve::Explicit {
        f: Expr::compile("sqrt(0.0001 + x^2)", &["x"]).unwrap(),
        range: [-1.0, 1.0],
    };
    let ts = bend.sample(&t, None).unwrap();
    let near = ts.iter().filter(|x| x.abs() < 0.1).count() as f64 / 0.2;
    let far = ts.iter().filter(|x| x.abs() >= 0.1).count() as f64 / 1.8;
    assert!(
        near > 5.0 * far,
        "{near} samples per unit near the bend, {far} elsewhere"
    );
    // the angle tolerance alone: halving it about doubles the segments of a circle
    let a = |deg: f64| {
        let r = Resolved {
            chordal: 1.0,
            angle: deg.to_radians(),
            segments: None,
        };
        circle(1.0).sample(&r, None).unwrap().len() - 1
    };
    let (n20, n10) = (a(20.0), a(10.0));
    assert!(n20 >= 18 && (n10 as f64 / n20 as f64 - 2.0).abs() < 0.3, "{n20} {n10}");
    // fixed segment counts
    let r = Resolved {
        chordal: 1.0,
        angle: PI,
        segments: Some([12, 5]),
    };
    let s = primitives::uv_sphere(1.0, &r).unwrap();
    // 12 segments pole to pole (11 rings), 5 around, one vertex per pole
    assert_eq!(s.positions.len(), 11 * 5 + 2);
}

#[test]
fn curves_have_their_lengths() {
    let t = tol(1e-6);
    let len = |c: &Curve| {
        let ts = c.sample(&t, None).unwrap();
        ts.windows(2)
            .map(|w| (c.point(w[1]) - c.point(w[0])).length())
            .sum::<f64>()
    };
    let h = Curve::Helix {
        radius: 1.0,
        pitch: 0.5,
        turns: 2.0,
    };
    let want = 2.0 * (TAU).hypot(0.5);
    assert!((len(&h) - want).abs() / want < 1e-5);
    // twisted cubic from 0 to 1: ∫ √(1 + 4t² + 9t⁴) dt
    let tc = Curve::TwistedCubic { range: [0.0, 1.0] };
    let n = 100000;
    let want: f64 = (0..n)
        .map(|k| {
            let u = (k as f64 + 0.5) / n as f64;
            (1.0 + 4.0 * u * u + 9.0 * u.powi(4)).sqrt() / n as f64
        })
        .sum();
    assert!((len(&tc) - want).abs() / want < 1e-5);
    // a straight B-spline and Catmull–Rom spline through collinear points are the segment
    let pts: Vec<DVec3> = (0..5).map(|k| DVec3::new(k as f64, 0.0, 0.0)).collect();
    assert!((len(&Curve::BSpline(BSpline::clamped(pts.clone(), 3))) - 4.0).abs() < 1e-9);
    let cr = Curve::CatmullRom {
        points: pts,
        closed: false,
        alpha: 0.5,
    };
    assert!((len(&cr) - 4.0).abs() < 1e-9);
}

#[test]
fn fit_recovers_a_known_curve_from_noisy_samples() {
    // y = sin(x) on [0, π], samples with uniform noise of ±0.01 (a fixed LCG, so deterministic)
    let noise = 0.01;
    let mut state: u64 = 12345;
    let mut rand = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let pts: Vec<DVec3> = (0..400)
        .map(|k| {
            let x = PI * k as f64 / 399.0;
            DVec3::new(x, x.sin() + noise * rand(), 0.0)
        })
        .collect();
    let fit = fit_bspline(
        &pts,
        &FitOptions {
            control_points: Some(10),
            ..Default::default()
        },
    )
    .unwrap();
    // the fit is within the noise of the true curve everywhere
    let c = Curve::BSpline(fit.curve.clone());
    let (a, b) = c.domain();
    for k in 0..=500 {
        let p = c.point(a + (b - a) * k as f64 / 500.0);
        assert!(
            (p.y - p.x.clamp(0.0, PI).sin()).abs() < noise,
            "at x = {}: {}",
            p.x,
            p.y - p.x.sin()
        );
    }
    // and reports errors of the noise's size: uniform noise of ±σ has an RMS of σ/√3
    assert!(
        (fit.rms - noise / 3f64.sqrt()).abs() < 0.3 * noise / 3f64.sqrt(),
        "rms {}",
        fit.rms
    );
    assert!(fit.max <= noise * 1.2 && fit.max > 0.5 * noise, "max {}", fit.max);
    // a smoothing factor picks the fewest control points that meet it
    let s = noise * noise / 3.0 * 400.0 * 1.2;
    let smooth = fit_bspline(
        &pts,
        &FitOptions {
            smoothing: Some(s),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(smooth.rms * smooth.rms * 400.0 <= s);
    assert!(smooth.control_points < 40, "{}", smooth.control_points);
    // a closed fit of a noisy circle
    let ring: Vec<DVec3> = (0..200)
        .map(|k| {
            let a = TAU * k as f64 / 200.0;
            DVec3::new(a.cos(), a.sin(), 0.0) * (1.0 + noise * rand())
        })
        .collect();
    let f = fit_bspline(
        &ring,
        &FitOptions {
            control_points: Some(12),
            closed: true,
            ..Default::default()
        },
    )
    .unwrap();
    let c = Curve::BSpline(f.curve);
    assert!(c.closed());
    let (a, b) = c.domain();
    for k in 0..200 {
        let r = c.point(a + (b - a) * k as f64 / 200.0).length();
        assert!((r - 1.0).abs() < noise, "{r}");
    }
}

#[test]
fn implicit_and_fitted_curves_serve_as_profiles() {
    let f = Expr::compile("x^2 + y^2 - 0.25", &["x", "y"]).unwrap();
    let comps = radiosity::modeling::curves::trace_implicit(&f, [[-1.0, -1.0], [1.0, 1.0]], 128);
    let (points, closed) = comps[0].clone();
    let profile = Curve::Polyline { points, closed };
    let m = sweep::extrude(&profile, 1.0, 0.0, 1.0, None, &tol(1e-3)).unwrap();
    assert_solid(&m, 2, "extruded implicit circle");
    assert!((m.volume() - PI * 0.25).abs() / (PI * 0.25) < 1e-3);
}
