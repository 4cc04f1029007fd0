//! The shapes of the modeling kit as scene objects: what `scene::load` validates them into
//! ([`Generator`]) and how `modeling::build` turns them into a [`TriMesh`].

use super::curves::Curve;
use super::expr::Expr;
use super::primitives;
use super::surfaces;
use super::sweep;
use super::tessellate::{Resolved, TessError, Tolerance};
use super::trimesh::TriMesh;
use glam::DVec3;

/// A generated shape, in object space.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // one per object, never stored in bulk
pub enum Generator {
    /// Sphere about the origin: a UV sphere (poles on z) or an icosphere.
    Sphere { radius: f64, icosphere: bool },
    /// Torus about the z axis.
    Torus { major: f64, minor: f64 },
    /// Cylinder from z = 0 to `height`.
    Cylinder { radius: f64, height: f64, caps: bool },
    /// Cone or frustum from z = 0 (`radius`) to `height` (`top_radius`).
    Cone {
        radius: f64,
        top_radius: f64,
        height: f64,
        caps: bool,
    },
    /// Disk in the xy plane facing +z.
    Disk { radius: f64 },
    /// (x, y, z)(s, t).
    Parametric {
        x: Expr,
        y: Expr,
        z: Expr,
        s_range: [f64; 2],
        t_range: [f64; 2],
    },
    /// z = f(x, y).
    HeightExpr {
        z: Expr,
        x_range: [f64; 2],
        y_range: [f64; 2],
    },
    /// Sampled heights, row by row (`values[j * nx + i]`).
    HeightGrid {
        values: Vec<f64>,
        nx: usize,
        ny: usize,
        x_range: [f64; 2],
        y_range: [f64; 2],
    },
    /// Linear extrusion along +z; `twist` in radians.
    Extrude {
        profile: Curve,
        height: f64,
        twist: f64,
        end_scale: f64,
        caps: Option<bool>,
    },
    /// Revolution about the z axis by `degrees`.
    Revolve {
        profile: Curve,
        degrees: f64,
        caps: Option<bool>,
    },
    /// Sweep along a path with rotation-minimizing frames; `twist` in radians.
    Sweep {
        profile: Curve,
        path: Curve,
        twist: f64,
        end_scale: f64,
        caps: Option<bool>,
    },
    /// Generalized cone over the profile with its tip at `apex`.
    GeneralizedCone {
        profile: Curve,
        apex: DVec3,
        caps: Option<bool>,
    },
}

impl Generator {
    /// Approximate bounding diagonal in object units (for the default chordal tolerance).
    pub fn size(&self) -> f64 {
        match self {
            Generator::Sphere { radius, .. } => 2.0 * 3f64.sqrt() * radius,
            Generator::Torus { major, minor } => ((2.0 * (major + minor)).powi(2) * 2.0 + (2.0 * minor).powi(2)).sqrt(),
            Generator::Cylinder { radius, height, .. } => ((2.0 * radius).powi(2) * 2.0 + height * height).sqrt(),
            Generator::Cone {
                radius,
                top_radius,
                height,
                ..
            } => ((2.0 * radius.max(*top_radius)).powi(2) * 2.0 + height * height).sqrt(),
            Generator::Disk { radius } => 2.0 * 2f64.sqrt() * radius,
            Generator::Parametric {
                x,
                y,
                z,
                s_range,
                t_range,
            } => {
                let mut pts = Vec::new();
                for i in 0..=16 {
                    for j in 0..=16 {
                        let s = s_range[0] + (s_range[1] - s_range[0]) * i as f64 / 16.0;
                        let t = t_range[0] + (t_range[1] - t_range[0]) * j as f64 / 16.0;
                        let p = DVec3::new(x.eval(&[s, t]), y.eval(&[s, t]), z.eval(&[s, t]));
                        if p.is_finite() {
                            pts.push(p);
                        }
                    }
                }
                super::tessellate::diagonal(&pts)
            }
            Generator::HeightExpr { z, x_range, y_range } => {
                let mut pts = Vec::new();
                for i in 0..=16 {
                    for j in 0..=16 {
                        let x = x_range[0] + (x_range[1] - x_range[0]) * i as f64 / 16.0;
                        let y = y_range[0] + (y_range[1] - y_range[0]) * j as f64 / 16.0;
                        let p = DVec3::new(x, y, z.eval(&[x, y]));
                        if p.is_finite() {
                            pts.push(p);
                        }
                    }
                }
                super::tessellate::diagonal(&pts)
            }
            Generator::HeightGrid {
                values,
                x_range,
                y_range,
                ..
            } => {
                let (lo, hi) = values
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
                ((x_range[1] - x_range[0]).powi(2) + (y_range[1] - y_range[0]).powi(2) + (hi - lo).powi(2)).sqrt()
            }
            Generator::Extrude {
                profile,
                height,
                end_scale,
                ..
            } => (profile.size() * end_scale.max(1.0)).hypot(*height),
            Generator::Revolve { profile, .. } => {
                let pts = profile.coarse();
                let r = pts.iter().map(|p| p.x.abs()).fold(0.0, f64::max);
                let (lo, hi) = pts
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.y), h.max(p.y)));
                ((2.0 * r).powi(2) * 2.0 + (hi - lo).powi(2)).sqrt()
            }
            Generator::Sweep { profile, path, .. } => path.size() + profile.size(),
            Generator::GeneralizedCone { profile, apex, .. } => {
                let mut pts = profile.coarse();
                pts.push(*apex);
                super::tessellate::diagonal(&pts)
            }
        }
    }

    /// The mesh within `tolerance`, for an object whose transform scales by at most
    /// `world_scale` (the chordal tolerance is in world units).
    pub fn mesh(&self, tolerance: &Tolerance, world_scale: f64) -> Result<TriMesh, TessError> {
        let tol: Resolved = tolerance.resolve(self.size(), world_scale);
        match self {
            Generator::Sphere { radius, icosphere } => {
                if *icosphere {
                    let levels = tol.segments.map(|s| s[0].min(7));
                    Ok(primitives::icosphere_mesh(*radius, &tol, levels))
                } else {
                    primitives::uv_sphere(*radius, &tol)
                }
            }
            Generator::Torus { major, minor } => primitives::torus(*major, *minor, &tol),
            Generator::Cylinder { radius, height, caps } => primitives::cylinder(*radius, *height, *caps, &tol),
            Generator::Cone {
                radius,
                top_radius,
                height,
                caps,
            } => primitives::cone(*radius, *top_radius, *height, *caps, &tol),
            Generator::Disk { radius } => primitives::disk(*radius, &tol),
            Generator::Parametric {
                x,
                y,
                z,
                s_range,
                t_range,
            } => surfaces::parametric(x, y, z, *s_range, *t_range, &tol),
            Generator::HeightExpr { z, x_range, y_range } => surfaces::height_expr(z, *x_range, *y_range, &tol),
            Generator::HeightGrid {
                values,
                nx,
                ny,
                x_range,
                y_range,
            } => Ok(surfaces::height_grid(values, *nx, *ny, *x_range, *y_range)),
            Generator::Extrude {
                profile,
                height,
                twist,
                end_scale,
                caps,
            } => sweep::extrude(profile, *height, *twist, *end_scale, *caps, &tol),
            Generator::Revolve { profile, degrees, caps } => sweep::revolve(profile, *degrees, *caps, &tol),
            Generator::Sweep {
                profile,
                path,
                twist,
                end_scale,
                caps,
            } => sweep::sweep(profile, path, *twist, *end_scale, *caps, &tol),
            Generator::GeneralizedCone { profile, apex, caps } => sweep::generalized_cone(profile, *apex, *caps, &tol),
        }
    }
}
