//! The profile editor's surface: the user's points (the panel's unit square) fitted by the
//! modeling kit's least-squares B-spline, made a surface of revolution, an extrusion or a sweep,
//! and stood on the scene's floor where there is room for it.

use glam::{DAffine3, DQuat, DVec3};
use radiosity::geometry::polygon::triangulate;
use radiosity::geometry::Bvh;
use radiosity::modeling::curves::{BSpline, Curve};
use radiosity::modeling::fit::{fit_bspline, FitOptions};
use radiosity::modeling::generator::Generator;
use radiosity::modeling::tessellate::Tolerance;
use radiosity::scene::{Material, Object, Scene, Shape};
use radiosity::Error;
use serde::{Deserialize, Serialize};

/// Most points the panel may send.
pub const MAX_POINTS: usize = 256;
/// Fewest points to fit (a cubic needs more points than its four control points).
pub const MIN_POINTS: usize = 5;

/// What the profile becomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// About the vertical axis through the panel's left edge (x: distance from the axis).
    Revolution,
    /// A closed outline (the points go once around) extruded upwards.
    Extrusion,
    /// A tube along the curve (in the vertical plane).
    Sweep,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Revolution => "revolution",
            Kind::Extrusion => "extrusion",
            Kind::Sweep => "sweep",
        }
    }
}

/// A checked profile: points in [0, 1]².
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileSpec {
    pub kind: Kind,
    pub points: Vec<[f64; 2]>,
}

/// The fitted curve, for the panel.
#[derive(Debug, Clone, Serialize)]
pub struct Fitted {
    pub curve: Vec<[f64; 2]>,
    pub rms: f64,
    pub max: f64,
    pub control_points: usize,
    #[serde(skip)]
    pub spline: Option<BSpline>,
}

/// Checks the panel's points: how many, finite, inside the square (a little slack for a drag
/// past the edge, which is clamped).
pub fn check(kind: Kind, points: &[[f64; 2]]) -> Result<ProfileSpec, (String, String)> {
    if points.len() < MIN_POINTS || points.len() > MAX_POINTS {
        return Err((
            format!(
                "{} points: the profile needs from {MIN_POINTS} to {MAX_POINTS}",
                points.len()
            ),
            "click in the panel to add points".into(),
        ));
    }
    let mut out = Vec::with_capacity(points.len());
    for (k, p) in points.iter().enumerate() {
        if !p.iter().all(|v| v.is_finite() && (-0.05..=1.05).contains(v)) {
            return Err((
                format!("point {k} is ({}, {}), outside the panel's square [0, 1]²", p[0], p[1]),
                "send panel coordinates, each from 0 to 1".into(),
            ));
        }
        out.push([p[0].clamp(0.0, 1.0), p[1].clamp(0.0, 1.0)]);
    }
    if kind == Kind::Revolution {
        // a revolved profile on the axis closes the surface; keep points exactly on it
        for p in &mut out {
            if p[0] < 0.01 {
                p[0] = 0.0;
            }
        }
    }
    Ok(ProfileSpec { kind, points: out })
}

/// Fits the cubic B-spline: about one control point for every two points, from 4 to 16.
pub fn fit(spec: &ProfileSpec) -> Result<Fitted, (String, String)> {
    let closed = spec.kind == Kind::Extrusion;
    let pts: Vec<DVec3> = spec.points.iter().map(|p| DVec3::new(p[0], p[1], 0.0)).collect();
    let n = spec.points.len();
    let control = (n.div_ceil(2) + 1).clamp(4, 16).min(n - 1);
    let options = FitOptions {
        degree: 3,
        control_points: Some(control),
        smoothing: None,
        closed,
    };
    let mut f = fit_bspline(&pts, &options).map_err(|m| (m, "move the points apart or add points".to_string()))?;
    if spec.kind != Kind::Extrusion {
        // nor below the floor (y = 0), by the same argument
        for c in &mut f.curve.points {
            c.y = c.y.max(0.0);
        }
    }
    if spec.kind == Kind::Revolution {
        // a least-squares curve can swing past the axis; a B-spline lies in the hull of its
        // control points, so none of them past the axis keeps the whole curve on its side, and
        // end points put on the axis close the surface there
        let last = f.curve.points.len() - 1;
        for (k, c) in f.curve.points.iter_mut().enumerate() {
            let near = (k == 0 && spec.points[0][0] == 0.0) || (k == last && spec.points[n - 1][0] == 0.0);
            if c.x < 0.0 || near {
                c.x = 0.0;
            }
        }
    }
    let (a, b) = f.curve.domain();
    let curve = (0..200)
        .map(|k| {
            let t = if closed { k as f64 / 200.0 } else { k as f64 / 199.0 };
            let p = f.curve.point(a + (b - a) * t);
            [p.x, p.y]
        })
        .collect();
    Ok(Fitted {
        curve,
        rms: f.rms,
        max: f.max,
        control_points: f.control_points,
        spline: Some(f.curve),
    })
}

/// Name of the profile's object and material in the scene.
pub const NAME: &str = "profile";

/// Adds the profile's surface (and a white material for it) to `scene`, standing where
/// `placement` ([`place`] of the scene without it) says.
pub fn add_to_scene(scene: &mut Scene, spec: &ProfileSpec, placement: &Placement) -> Result<(), Error> {
    let fitted = fit(spec).map_err(|(message, hint)| Error::Invalid { message, hint })?;
    let spline = fitted.spline.expect("a fit has its spline");
    let s = placement.size;
    // the spline in object units (panel × size), in the object's xy plane
    let scaled = |spline: &BSpline, f: &dyn Fn(DVec3) -> DVec3| BSpline {
        points: spline.points.iter().map(|p| f(*p)).collect(),
        ..spline.clone()
    };
    let generator = match spec.kind {
        Kind::Revolution => Generator::Revolve {
            profile: Curve::BSpline(scaled(&spline, &|p| DVec3::new(p.x * s, p.y * s, 0.0))),
            degrees: 360.0,
            caps: None,
        },
        Kind::Extrusion => Generator::Extrude {
            profile: Curve::BSpline(scaled(&spline, &|p| DVec3::new((p.x - 0.5) * s, (p.y - 0.5) * s, 0.0))),
            height: 0.5 * s,
            twist: 0.0,
            end_scale: 1.0,
            caps: Some(true),
        },
        Kind::Sweep => Generator::Sweep {
            profile: Curve::Arc {
                center: DVec3::ZERO,
                radius: 0.05 * s,
                start: 0.0,
                end: std::f64::consts::TAU,
            },
            path: Curve::BSpline(scaled(&spline, &|p| {
                DVec3::new((p.x - 0.5) * s, 0.0, p.y * s + 0.05 * s)
            })),
            twist: 0.0,
            end_scale: 1.0,
            caps: Some(true),
        },
    };
    // fixed, modest segment counts: the surface is re-lit on every edit, and its elements add
    // to the dense form factors (a revolution: 16 × 24 quads, about 770 triangles)
    let segments = match spec.kind {
        Kind::Revolution => [16, 24],
        Kind::Extrusion => [32, 2],
        Kind::Sweep => [12, 32],
    };
    // an open surface of revolution (ends off the axis) shows its inside
    let on_axis = |p: &[f64; 2]| p[0] == 0.0;
    let two_sided =
        spec.kind == Kind::Revolution && !(on_axis(&spec.points[0]) && on_axis(&spec.points[spec.points.len() - 1]));
    let material = match scene.materials.iter().position(|m| m.name == NAME) {
        Some(m) => m,
        None => {
            scene.materials.push(Material {
                name: NAME.into(),
                reflectance: vec![0.7; scene.bands],
                emission: vec![0.0; scene.bands],
                two_sided,
            });
            scene.materials.len() - 1
        }
    };
    // object z is the scene's up
    let rotation = DQuat::from_rotation_arc(DVec3::Z, placement.up);
    scene.objects.retain(|o| o.name != NAME);
    scene.objects.push(Object {
        name: NAME.into(),
        material,
        shape: Shape::Generated {
            generator: Box::new(generator),
            tolerance: Tolerance {
                segments: Some(segments),
                ..Tolerance::default()
            },
        },
        transform: DAffine3::from_rotation_translation(rotation, placement.base),
        element_size: None,
    });
    Ok(())
}

/// Where the surface stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub base: DVec3,
    pub up: DVec3,
    /// The panel's unit in world units.
    pub size: f64,
}

/// A spot on the floor with room around it, in sight of the camera: over a grid of the scene's
/// footprint, rays down find the floor, rays out along it at three heights measure the room,
/// and two rays from the camera tell whether it is seen; on the lowest floor, a spot in sight
/// beats one out of sight, then the most room wins. The panel's unit is 90% of that room (the widest
/// revolution fits), at most 45% of the scene's height.
pub fn place(scene: &Scene) -> Result<Placement, Error> {
    let surfaces = radiosity::pipeline::surfaces(scene)?;
    let mut tris = Vec::new();
    for s in &surfaces.surfaces {
        if let Some(t) = triangulate(&s.polygon) {
            tris.extend(t.iter().map(|t| [s.polygon[t[0]], s.polygon[t[1]], s.polygon[t[2]]]));
        }
    }
    let tags = vec![0u32; tris.len()];
    let bvh = Bvh::build(&tris, &tags);
    let (lo, hi) = crate::session::bounds(&surfaces);
    let up = dominant_axis(scene.camera.up);
    let (a, b) = (up.any_orthonormal_pair().0, up.any_orthonormal_pair().1);
    let height = (hi - lo).dot(up).abs().max(1e-9);
    let lo_up = lo.dot(up).min(hi.dot(up));
    let centre = (lo + hi) * 0.5;
    let (ea, eb) = ((hi - lo).dot(a).abs(), (hi - lo).dot(b).abs());
    let mut best: Option<(f64, bool, f64, DVec3)> = None; // (floor height, seen, room, point)
    let grid = 12;
    for i in 0..grid {
        for j in 0..grid {
            let fa = 0.1 + 0.8 * (i as f64 + 0.5) / grid as f64 - 0.5;
            let fb = 0.1 + 0.8 * (j as f64 + 0.5) / grid as f64 - 0.5;
            let above = centre + a * (fa * ea) + b * (fb * eb);
            let start = above + up * ((lo_up + 0.98 * height) - above.dot(up));
            let Some(hit) = bvh.closest_hit(start, -up, 0.0, 2.0 * height, &[]) else {
                continue;
            };
            let floor = start - up * hit.t;
            let mut room = f64::INFINITY;
            for h in [0.05, 0.2, 0.4] {
                let from = floor + up * (h * height);
                for k in 0..16 {
                    let phi = std::f64::consts::TAU * k as f64 / 16.0;
                    let dir = a * phi.cos() + b * phi.sin();
                    let d = bvh
                        .closest_hit(from, dir, 0.0, 2.0 * height, &[])
                        .map_or(2.0 * height, |h| h.t);
                    room = room.min(d);
                }
                // something right above the floor (a low ceiling, a table top)
                if let Some(h) = bvh.closest_hit(floor + up * 1e-6 * height, up, 0.0, 2.0 * height, &[]) {
                    room = room.min(h.t);
                }
            }
            // seen from the camera (its foot and a point a fifth of the scene's height up)
            let eye = scene.camera.eye;
            let seen = [0.02, 0.2].iter().all(|h| {
                let p = floor + up * (h * height);
                let d = p - eye;
                !bvh.occluded(eye, d, 1e-9, 1.0 - 1e-6, &[])
            });
            let f = floor.dot(up);
            let better = match best {
                None => true,
                Some((bf, bs, br, _)) => {
                    let tol = 0.02 * height;
                    f < bf - tol || ((f - bf).abs() <= tol && (seen, room) > (bs, br))
                }
            };
            if better {
                best = Some((f, seen, room, floor));
            }
        }
    }
    let Some((_, _, room, base)) = best else {
        return Err(Error::Invalid {
            message: "the scene has no floor to stand the profile's surface on".into(),
            hint: "the surface stands on the lowest surface below the scene's middle, seen along camera.up".into(),
        });
    };
    Ok(Placement {
        base,
        up,
        size: (0.9 * room).min(0.45 * height).max(1e-6 * height),
    })
}

/// The coordinate axis closest to `v` (a tilted camera still stands objects upright).
fn dominant_axis(v: DVec3) -> DVec3 {
    let a = v.abs();
    if a.x >= a.y && a.x >= a.z {
        DVec3::X * v.x.signum()
    } else if a.y >= a.z {
        DVec3::Y * v.y.signum()
    } else {
        DVec3::Z * v.z.signum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vase() -> Vec<[f64; 2]> {
        vec![
            [0.0, 0.0],
            [0.5, 0.02],
            [0.6, 0.2],
            [0.35, 0.5],
            [0.3, 0.7],
            [0.45, 0.95],
            [0.0, 0.96],
        ]
    }

    #[test]
    fn the_fit_follows_the_points() {
        let spec = check(Kind::Revolution, &vase()).unwrap();
        let f = fit(&spec).unwrap();
        assert_eq!(f.curve.len(), 200);
        assert!(f.rms < 0.05, "rms {}", f.rms);
        // the curve starts and ends near the first and last points
        assert!((f.curve[0][1] - 0.0).abs() < 0.05);
        assert!((f.curve[199][1] - 0.96).abs() < 0.05);
        // on the axis where the points are, never past it
        assert_eq!(f.curve[0][0], 0.0);
        assert_eq!(f.curve[199][0], 0.0);
        assert!(f.curve.iter().all(|p| p[0] >= 0.0 && p[1] >= 0.0));
    }

    #[test]
    fn bad_points_are_refused_with_a_reason() {
        assert!(check(Kind::Sweep, &[[0.1, 0.1]; 3]).unwrap_err().0.contains("3 points"));
        let mut p = vase();
        p[2] = [f64::NAN, 0.2];
        assert!(check(Kind::Sweep, &p).unwrap_err().0.contains("point 2"));
        p[2] = [3.0, 0.2];
        assert!(check(Kind::Sweep, &p).is_err());
        assert!(check(Kind::Sweep, &vec![[0.5, 0.5]; 300]).is_err());
        // coincident points: the fit says why, no panic
        let same = check(Kind::Revolution, &[[0.5, 0.5]; 8]).unwrap();
        let _ = fit(&same);
    }

    #[test]
    fn the_cornell_box_gets_its_surface_on_the_floor_clear_of_the_blocks() {
        let scene = radiosity::scene::cornell_box();
        let p = place(&scene).unwrap();
        assert_eq!(p.up, DVec3::Y);
        assert!(p.base.y.abs() < 1.0, "base {:?}", p.base);
        // not inside a block's footprint (short: x 82–240, z 65–272; tall: x 265–472, z 247–456)
        let inside = |x0: f64, x1: f64, z0: f64, z1: f64| (x0..x1).contains(&p.base.x) && (z0..z1).contains(&p.base.z);
        assert!(
            !inside(82.0, 240.0, 65.0, 272.0) && !inside(265.0, 472.0, 247.0, 456.0),
            "{p:?}"
        );
        assert!(p.size > 50.0 && p.size < 250.0, "{p:?}");
        for kind in [Kind::Revolution, Kind::Extrusion, Kind::Sweep] {
            let mut s = scene.clone();
            let pts = if kind == Kind::Extrusion {
                (0..10)
                    .map(|k| {
                        let t = std::f64::consts::TAU * k as f64 / 10.0;
                        [0.5 + 0.4 * t.cos(), 0.5 + 0.4 * t.sin()]
                    })
                    .collect()
            } else {
                vase()
            };
            add_to_scene(&mut s, &check(kind, &pts).unwrap(), &p).unwrap();
            let surfaces = radiosity::pipeline::surfaces(&s).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
            assert!(surfaces.surfaces.len() > scene.objects.len() + 10, "{kind:?}");
        }
    }
}
