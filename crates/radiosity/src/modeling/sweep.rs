//! Surfaces from curves: extrusion c(s) + t·h·ẑ with twist and end scale (OpenSCAD's
//! `linear_extrude`), the generalized cone (1−t)·c(s) + t·apex, the surface of revolution of a
//! profile about the z axis through any angle (OpenSCAD's `rotate_extrude`: profile x is the
//! distance from the axis, profile y the height), and the sweep of a profile along a path
//! (a generalized cylinder) with rotation-minimizing frames.
//!
//! Frames follow the double reflection method of Wang, Jüttler, Zheng & Liu, "Computation of
//! rotation minimizing frames", ACM TOG 27(1), 2008, at the path's samples (their Algorithm 1).
//! Departure: on a closed path the frame that comes back differs from the first by the path's
//! holonomy angle; it is spread linearly (by arc length) over the path so the tube joins
//! without a twist jump, as that paper suggests in §5. Twist and scale run linearly in the path
//! parameter.
//!
//! Profiles lie in the xy plane; a closed profile gives a closed solid with planar caps
//! (ear-clipped on the boundary vertices, so no cracks). Every mesh comes out of
//! [`super::tessellate::Grid`], closed results facing outward.

use super::curves::Curve;
use super::tessellate::{check_grid, orient_outward, span_turn, Grid, Resolved, TessError};
use super::trimesh::TriMesh;
use glam::{DQuat, DVec3};

/// Whether to close the ends: `None` closes them where that gives a closed solid.
pub type Caps = Option<bool>;

/// Samples the planar profile: its parameters' points, the closed flag, and an error if it
/// leaves the xy plane.
fn profile_points(profile: &Curve, tol: &Resolved) -> Result<(Vec<DVec3>, bool), TessError> {
    profile_points_with(profile, tol, 0.0)
}

/// As [`profile_points`] for a profile that turns by up to `dphi` radians (at scale up to 1)
/// between neighbouring rows: a profile chord of length L then makes a twisted quad whose
/// middle lies about L·dphi/4 off its two triangles, so chords are kept within 4·tol/dphi.
fn profile_points_with(profile: &Curve, tol: &Resolved, dphi: f64) -> Result<(Vec<DVec3>, bool), TessError> {
    let count = tol.segments.map(|s| s[0]);
    let extra = |t0: f64, t1: f64| (profile.point(t1) - profile.point(t0)).length() * dphi.abs() / 4.0 > tol.chordal;
    let ts = profile.sample_with(tol, count, &extra)?;
    let closed = profile.closed();
    let mut pts: Vec<DVec3> = ts.iter().map(|&t| profile.point(t)).collect();
    if closed {
        pts.pop();
    }
    let size = super::tessellate::diagonal(&pts).max(1e-300);
    if let Some(p) = pts.iter().find(|p| p.z.abs() > 1e-9 * size) {
        return Err(TessError::new(
            format!("the profile leaves the xy plane (a point has z = {})", p.z),
            "profiles are planar curves in the xy plane; give their points with z = 0",
        ));
    }
    for p in &mut pts {
        p.z = 0.0;
    }
    if pts.len() < 2 {
        return Err(TessError::new(
            "the profile has fewer than two points",
            "give a longer profile",
        ));
    }
    Ok((pts, closed))
}

fn caps_error(what: &str) -> TessError {
    TessError::new(
        format!("caps were asked for, but the profile of this {what} is open"),
        "caps close a closed profile; use a closed profile or leave `caps` out",
    )
}

/// Number of equal steps for an angle `total` (radians) at radius `r` within the tolerance.
fn angle_steps(total: f64, r: f64, tol: &Resolved) -> usize {
    let by_angle = total.abs() / tol.angle;
    let by_chord = if r > tol.chordal {
        total.abs() / (2.0 * (1.0 - tol.chordal / r).acos())
    } else {
        1.0
    };
    by_angle.max(by_chord).ceil().max(1.0) as usize
}

/// Linear extrusion of a planar profile along +z by `height`, turning by `twist` radians
/// (counter-clockwise seen from +z) and scaling by `end_scale` at the top.
pub fn extrude(
    profile: &Curve,
    height: f64,
    twist: f64,
    end_scale: f64,
    caps: Caps,
    tol: &Resolved,
) -> Result<TriMesh, TessError> {
    let r = profile.coarse().iter().map(|p| p.length()).fold(0.0, f64::max) * end_scale.max(1.0);
    let steps = match tol.segments {
        Some(s) => s[1].max(1) as usize,
        None if twist == 0.0 => 1,
        None => angle_steps(twist, r, tol),
    };
    let dphi = twist / steps as f64 * end_scale.max(1.0);
    let (pts, closed) = profile_points_with(profile, &tol.finer(end_scale), dphi)?;
    if caps == Some(true) && !closed {
        return Err(caps_error("extrusion"));
    }
    let nu = pts.len();
    check_grid(nu, steps + 1)?;
    let mut points = Vec::with_capacity(nu * (steps + 1));
    for j in 0..=steps {
        let t = j as f64 / steps as f64;
        let s = 1.0 + (end_scale - 1.0) * t;
        let rot = DQuat::from_rotation_z(twist * t);
        for p in &pts {
            points.push(rot * (*p * s) + DVec3::Z * (height * t));
        }
    }
    let grid = Grid {
        points,
        nu,
        nv: steps + 1,
        closed_u: closed,
        closed_v: false,
    };
    let mut gm = grid.mesh(height < 0.0);
    if closed && caps != Some(false) {
        gm.add_cap(0);
        gm.add_cap(steps);
    }
    let mut mesh = gm.mesh;
    orient_outward(&mut mesh);
    Ok(mesh)
}

/// The generalized cone over a planar profile with its tip at `apex`.
pub fn generalized_cone(profile: &Curve, apex: DVec3, caps: Caps, tol: &Resolved) -> Result<TriMesh, TessError> {
    let (pts, closed) = profile_points(profile, tol)?;
    if caps == Some(true) && !closed {
        return Err(caps_error("cone"));
    }
    let nu = pts.len();
    let mut points = pts.clone();
    points.extend(std::iter::repeat_n(apex, nu));
    let grid = Grid {
        points,
        nu,
        nv: 2,
        closed_u: closed,
        closed_v: false,
    };
    let mut gm = grid.mesh(apex.z < 0.0);
    if closed && caps != Some(false) {
        gm.add_cap(0);
    }
    let mut mesh = gm.mesh;
    orient_outward(&mut mesh);
    Ok(mesh)
}

/// The surface of revolution of a planar profile (x ≥ 0: the distance from the axis, y: the
/// height) about the z axis by `degrees` (360: all the way round). Profile points on the axis
/// become one shared vertex.
pub fn revolve(profile: &Curve, degrees: f64, caps: Caps, tol: &Resolved) -> Result<TriMesh, TessError> {
    let (mut pts, closed) = profile_points(profile, tol)?;
    let size = super::tessellate::diagonal(&pts).max(1e-300);
    if let Some(p) = pts.iter().find(|p| p.x < -1e-9 * size) {
        return Err(TessError::new(
            format!("the profile crosses the axis of revolution (a point has x = {})", p.x),
            "profile x is the distance from the axis: keep it at 0 or more",
        ));
    }
    for p in &mut pts {
        if p.x.abs() <= 1e-9 * size {
            p.x = 0.0;
        }
    }
    let full = degrees.abs() >= 360.0 - 1e-9;
    let total = degrees.clamp(-360.0, 360.0).to_radians();
    let on_axis = |p: &DVec3| p.x == 0.0;
    let ends_on_axis = !closed && on_axis(&pts[0]) && on_axis(&pts[pts.len() - 1]);
    let cappable = !full && (closed || ends_on_axis);
    if caps == Some(true) && !cappable && !full {
        return Err(TessError::new(
            "caps were asked for, but this revolved profile is open and does not end on the axis",
            "caps close a partial revolution of a closed profile or of one whose ends lie on the axis (x = 0)",
        ));
    }
    let r = pts.iter().map(|p| p.x).fold(0.0, f64::max);
    let steps = match tol.segments {
        Some(s) => s[1].max(3) as usize,
        None => angle_steps(total, r, tol).max(if full { 3 } else { 1 }),
    };
    let nv = if full { steps } else { steps + 1 };
    let nu = pts.len();
    check_grid(nu, nv)?;
    let mut points = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        let (s, c) = (total * j as f64 / steps as f64).sin_cos();
        for p in &pts {
            points.push(DVec3::new(p.x * c, p.x * s, p.y));
        }
    }
    let grid = Grid {
        points,
        nu,
        nv,
        closed_u: closed,
        closed_v: full,
    };
    let mut gm = grid.mesh(total > 0.0);
    if cappable && caps != Some(false) {
        gm.add_cap(0);
        gm.add_cap(nv - 1);
    }
    let mut mesh = gm.mesh;
    orient_outward(&mut mesh);
    Ok(mesh)
}

/// A frame along a path: tangent `t`, and the profile's x and y directions `r` and `s`
/// (right-handed: r × s = t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub origin: DVec3,
    pub t: DVec3,
    pub r: DVec3,
    pub s: DVec3,
}

/// Rotation-minimizing frames at the points `x` with unit tangents `t` by double reflection
/// (Wang et al. 2008, Algorithm 1), starting from `r0` (perpendicular to `t[0]`). With
/// `closed`, the holonomy angle is spread over the path so the last frame meets the first.
pub fn rotation_minimizing_frames(x: &[DVec3], t: &[DVec3], r0: DVec3, closed: bool) -> Vec<Frame> {
    let mut frames = Vec::with_capacity(x.len());
    let mut r = (r0 - t[0] * r0.dot(t[0])).normalize();
    frames.push(Frame {
        origin: x[0],
        t: t[0],
        r,
        s: t[0].cross(r),
    });
    let count = if closed { x.len() + 1 } else { x.len() };
    for k in 1..count {
        let (xi, ti) = (x[k - 1], t[k - 1]);
        let (xn, tn) = (x[k % x.len()], t[k % x.len()]);
        let v1 = xn - xi;
        let c1 = v1.dot(v1);
        let (rl, tl) = if c1 > 0.0 {
            (r - v1 * (2.0 / c1 * v1.dot(r)), ti - v1 * (2.0 / c1 * v1.dot(ti)))
        } else {
            (r, ti)
        };
        let v2 = tn - tl;
        let c2 = v2.dot(v2);
        r = if c2 > 1e-30 {
            rl - v2 * (2.0 / c2 * v2.dot(rl))
        } else {
            rl
        };
        r = (r - tn * r.dot(tn)).normalize();
        if k < x.len() {
            frames.push(Frame {
                origin: xn,
                t: tn,
                r,
                s: tn.cross(r),
            });
        }
    }
    if closed {
        // the frame carried round to the start, against the first: spread the difference
        let f0 = frames[0];
        let angle = r.dot(f0.s).atan2(r.dot(f0.r));
        let mut length = vec![0.0; x.len() + 1];
        for k in 1..=x.len() {
            length[k] = length[k - 1] + (x[k % x.len()] - x[k - 1]).length();
        }
        let total = length[x.len()].max(1e-300);
        for (k, f) in frames.iter_mut().enumerate() {
            let q = DQuat::from_axis_angle(f.t, -angle * length[k] / total);
            f.r = q * f.r;
            f.s = f.t.cross(f.r);
        }
    }
    frames
}

/// The path's samples, tangents and frames for a sweep of a profile reaching `reach` from its
/// origin.
pub fn path_frames(path: &Curve, reach: f64, twist: f64, tol: &Resolved) -> Result<(Vec<f64>, Vec<Frame>), TessError> {
    let closed = path.closed();
    let (a, b) = path.domain();
    let span = (b - a).abs().max(1e-300);
    // the offset profile must also stay within the tolerance: split where its points, at
    // distance `reach` from the path, would cut a chord too far from the true surface, and
    // where the twist turns more than the angle tolerance
    let extra = |t0: f64, t1: f64| {
        let (p0, p1) = (path.point(t0), path.point(t1));
        let pm = path.point(0.5 * (t0 + t1));
        let turn = span_turn(p0, pm, p1);
        let chord = (p1 - p0).length();
        let offset_dev = if turn > 1e-12 {
            (chord / turn + reach) * (1.0 - (0.5 * turn).cos())
        } else {
            0.0
        };
        let dtwist = twist.abs() * (t1 - t0) / span;
        offset_dev > tol.chordal || dtwist > tol.angle || reach * (1.0 - (0.5 * dtwist).cos()) > tol.chordal
    };
    let count = tol.segments.map(|s| s[1]);
    let mut ts = path.sample_with(tol, count, &extra)?;
    if closed {
        ts.pop();
    }
    if ts.len() < 2 {
        return Err(TessError::new(
            "the path has fewer than two points",
            "give a longer path",
        ));
    }
    let x: Vec<DVec3> = ts.iter().map(|&t| path.point(t)).collect();
    let tangents: Vec<DVec3> = ts.iter().map(|&t| path.tangent(t)).collect();
    if tangents.iter().any(|t| !t.is_finite() || t.length_squared() < 0.5) {
        return Err(TessError::new(
            "the path has no direction somewhere (it stops or doubles back)",
            "check that the path's points are distinct",
        ));
    }
    // start with the profile's x along the direction least aligned with the tangent
    let t0 = tangents[0];
    let seed = [DVec3::X, DVec3::Y, DVec3::Z]
        .into_iter()
        .min_by(|p, q| p.dot(t0).abs().total_cmp(&q.dot(t0).abs()))
        .unwrap_or(DVec3::X);
    let frames = rotation_minimizing_frames(&x, &tangents, seed, closed);
    Ok((ts, frames))
}

/// Sweep of a planar profile along a path: the profile's x and y follow the frame's r and s,
/// turned by `twist` radians and scaled to `end_scale` along the way.
pub fn sweep(
    profile: &Curve,
    path: &Curve,
    twist: f64,
    end_scale: f64,
    caps: Caps,
    tol: &Resolved,
) -> Result<TriMesh, TessError> {
    let path_closed = path.closed();
    if path_closed {
        let turns = twist / std::f64::consts::TAU;
        if (turns - turns.round()).abs() > 1e-9 {
            return Err(TessError::new(
                "a closed path needs a twist of whole turns (a multiple of 360 degrees)",
                "use twist = 0, 360, 720, … on a closed path, or open the path",
            ));
        }
        if end_scale != 1.0 {
            return Err(TessError::new(
                "a closed path cannot scale the profile (its end is its start)",
                "leave `end_scale` out on a closed path",
            ));
        }
    }
    let reach = profile.coarse().iter().map(|p| p.length()).fold(0.0, f64::max) * end_scale.max(1.0);
    let (ts, frames) = path_frames(path, reach, twist, tol)?;
    let (a, b) = path.domain();
    let dphi = ts
        .windows(2)
        .map(|w| twist * (w[1] - w[0]) / (b - a))
        .fold(0.0, |m: f64, d| m.max(d.abs()));
    let (pts, closed_profile) = profile_points_with(profile, &tol.finer(end_scale), dphi * end_scale.max(1.0))?;
    if caps == Some(true) && !closed_profile {
        return Err(caps_error("sweep"));
    }
    let nu = pts.len();
    let nv = frames.len();
    check_grid(nu, nv)?;
    let mut points = Vec::with_capacity(nu * nv);
    for (f, &t) in frames.iter().zip(&ts) {
        let lambda = (t - a) / (b - a);
        let sc = 1.0 + (end_scale - 1.0) * lambda;
        let (sn, cs) = (twist * lambda).sin_cos();
        for p in &pts {
            let (x, y) = (p.x * cs - p.y * sn, p.x * sn + p.y * cs);
            points.push(f.origin + (f.r * x + f.s * y) * sc);
        }
    }
    let grid = Grid {
        points,
        nu,
        nv,
        closed_u: closed_profile,
        closed_v: path_closed,
    };
    let mut gm = grid.mesh(false);
    if closed_profile && !path_closed && caps != Some(false) {
        gm.add_cap(0);
        gm.add_cap(nv - 1);
    }
    let mut mesh = gm.mesh;
    orient_outward(&mut mesh);
    Ok(mesh)
}
