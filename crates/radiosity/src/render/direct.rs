//! Direct light at a point: the irradiance from every emitting polygon, in closed form over the
//! part of the polygon that the point sees.
//!
//! Sources: the point-to-polygon factor of Baum, Rushmeier & Winget (1989)
//! ([`point_to_polygon`]); the visible part of an area source found by clipping the source with
//! its occluders projected from the point onto the source's plane (Nishita & Nakamae 1985,
//! "Continuous tone representation of three-dimensional objects taking account of shadows and
//! interreflection").
//!
//! Per luminaire (one emitting polygon) and shading point x:
//! 1. the factor of the whole polygon; zero when x is behind it or it is wholly below x's
//!    horizon;
//! 2. the occluders: the scene's triangles whose boxes meet the box of x and the polygon, and
//!    that no side plane of the pyramid from x over the polygon leaves wholly outside;
//! 3. each occluder clipped to the slab between x and the polygon's plane and to x's front half
//!    space, projected from x onto the plane (central projection), and clipped to the polygon's
//!    bounding rectangle there;
//! 4. the polygon minus the union of those shadows (i_overlay's boolean difference, non-zero
//!    fill, on a 64-bit integer grid over their bounds), and the factor of what is left: the
//!    factor of each outer contour minus the factors of its holes (Lambert's contour integral
//!    is additive over regions).
//!
//! Invariants: with no occluder in the pyramid the result is the closed form bit for bit; a
//! point whose view of the polygon is wholly blocked gets zero; the visible factor never
//! exceeds the unoccluded one (it is clamped to it). Results do not depend on thread count or
//! order (the walk of the BVH is deterministic, and no randomness is used).
//!
//! Where the clipping does not apply: when more than [`MAX_OCCLUDERS`] triangles lie in the
//! pyramid (a detailed model between the point and the light), the unoccluded factor is
//! multiplied by the kernel-weighted visible fraction of [`SHADOW_RAYS`] stratified shadow
//! rays instead: penumbrae there carry that sampling's noise.
//!
//! Departures: occluders that lie in the polygon's own plane, or in x's tangent plane, do not
//! block (rays start on those planes); the boolean snaps coordinates to an integer grid, so a
//! shadow edge moves by about 1e-15 of the polygon's size. A luminaire made of many
//! triangles (a sphere lamp, an emissive mesh) is as many luminaires here: its cost grows with
//! its triangle count.

use crate::formfactor::analytic::point_to_polygon;
use crate::geometry::sampling::Rng;
use crate::geometry::Bvh;
use crate::modeling::Surfaces;
use glam::DVec3;
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::single::SingleFloatOverlay;

/// The most emitting polygons the direct mode takes: each costs a closed form, an occluder query
/// and maybe a 2D boolean at every shading point, so a scene with more (a sphere lamp of
/// hundreds of triangles, an emissive mesh) is rendered by interpolating the solution instead,
/// until such luminaires are integrated hierarchically by power.
pub const MAX_LUMINAIRES: usize = 32;

/// The most occluders one point's view of one luminaire is clipped by: beyond it (a detailed
/// model between the point and the light, thousands of triangles in the pyramid) the visible
/// fraction is estimated by [`SHADOW_RAYS`] stratified shadow rays instead, times the exact
/// unoccluded factor.
pub const MAX_OCCLUDERS: usize = 8;

/// Shadow rays per point and luminaire where the occluders are too many to clip by.
pub const SHADOW_RAYS: usize = 16;

/// One emitting polygon and the frame of its plane.
#[derive(Debug, Clone)]
pub struct Luminaire {
    /// Vertices, counter-clockwise about `normal`.
    pub polygon: Vec<DVec3>,
    pub normal: DVec3,
    /// Geometry id of the polygon (its own triangles do not shadow it).
    pub geometry: u32,
    /// Surface index.
    pub surface: u32,
    /// Emitted radiosity per RGB band.
    pub emission: [f64; 3],
    /// The plane frame: origin and in-plane axes with u × v = normal.
    origin: DVec3,
    u: DVec3,
    v: DVec3,
    /// The polygon in (u, v), counter-clockwise, and its bounding rectangle.
    outline: Vec<[f64; 2]>,
    lo2: [f64; 2],
    hi2: [f64; 2],
    /// Bounding box in space.
    lo: DVec3,
    hi: DVec3,
    /// Whether the polygon is convex (then the pyramid's side planes bound what can shadow it).
    convex: bool,
    /// A fan of triangles over the polygon and their cumulative area shares (shadow rays).
    fan: Vec<[DVec3; 3]>,
    cdf: Vec<f64>,
}

impl Luminaire {
    /// A luminaire of `polygon` (counter-clockwise about `normal`), or `None` for a degenerate
    /// polygon.
    pub fn new(
        polygon: Vec<DVec3>,
        normal: DVec3,
        geometry: u32,
        surface: u32,
        emission: [f64; 3],
    ) -> Option<Luminaire> {
        if polygon.len() < 3 || !normal.is_finite() || normal.length_squared() == 0.0 {
            return None;
        }
        let origin = polygon[0];
        let u = polygon
            .iter()
            .map(|p| *p - origin)
            .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))?
            .reject_from_normalized(normal)
            .normalize_or_zero();
        if u == DVec3::ZERO {
            return None;
        }
        let v = normal.cross(u);
        let outline: Vec<[f64; 2]> = polygon
            .iter()
            .map(|p| [(*p - origin).dot(u), (*p - origin).dot(v)])
            .collect();
        let mut lo2 = [f64::INFINITY; 2];
        let mut hi2 = [f64::NEG_INFINITY; 2];
        for p in &outline {
            for a in 0..2 {
                lo2[a] = lo2[a].min(p[a]);
                hi2[a] = hi2[a].max(p[a]);
            }
        }
        let (lo, hi) = polygon
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), p| {
                (l.min(*p), h.max(*p))
            });
        let m = outline.len();
        let turn = |k: usize| {
            let (a, b, c) = (outline[k], outline[(k + 1) % m], outline[(k + 2) % m]);
            (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        };
        let convex = (0..m).all(|k| turn(k) >= 0.0);
        let fan: Vec<[DVec3; 3]> = match crate::geometry::polygon::triangulate(&polygon) {
            Some(t) => t
                .iter()
                .map(|t| [polygon[t[0]], polygon[t[1]], polygon[t[2]]])
                .collect(),
            None => (1..m - 1).map(|k| [polygon[0], polygon[k], polygon[k + 1]]).collect(),
        };
        let areas: Vec<f64> = fan
            .iter()
            .map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length())
            .collect();
        let total: f64 = areas.iter().sum();
        let mut acc = 0.0;
        let cdf = areas
            .iter()
            .map(|a| {
                acc += a / total.max(1e-300);
                acc
            })
            .collect();
        Some(Luminaire {
            polygon,
            normal,
            geometry,
            surface,
            emission,
            origin,
            u,
            v,
            outline,
            lo2,
            hi2,
            lo,
            hi,
            convex,
            fan,
            cdf,
        })
    }

    /// The point of the polygon at (u0, u1, u2) ∈ [0, 1)³, uniform by area.
    pub fn sample(&self, u0: f64, u1: f64, u2: f64) -> DVec3 {
        let k = self.cdf.partition_point(|&c| c < u0).min(self.fan.len() - 1);
        let t = &self.fan[k];
        let su = u1.sqrt();
        t[0] * (1.0 - su) + t[1] * (su * (1.0 - u2)) + t[2] * (su * u2)
    }

    /// Signed distance of y from the luminaire's plane (positive in front).
    #[inline]
    fn height(&self, y: DVec3) -> f64 {
        (y - self.origin).dot(self.normal)
    }

    /// The point of the plane (u, v) back in space.
    #[inline]
    fn lift(&self, p: [f64; 2]) -> DVec3 {
        self.origin + self.u * p[0] + self.v * p[1]
    }
}

/// Reusable buffers of [`DirectLight::irradiance`] (one per thread).
#[derive(Debug, Default)]
pub struct Scratch {
    tris: Vec<[DVec3; 3]>,
    shadows: Vec<Vec<[f64; 2]>>,
    a: Vec<DVec3>,
    b: Vec<DVec3>,
}

/// The luminaires of a scene and the triangles that shadow them.
pub struct DirectLight {
    luminaires: Vec<Luminaire>,
    bvh: Bvh,
    /// Photometric luminaires (point sources from IES or EULUMDAT files), shadowed by one ray.
    photometric: Vec<crate::photometry::luminaire::Luminaire>,
}

impl DirectLight {
    /// The luminaires of `surfaces` (every surface with emission above zero in some band;
    /// `surface_emission` per surface, one value or three) over the surfaces' own triangles.
    pub fn new(surfaces: &Surfaces, surface_emission: &[Vec<f64>]) -> DirectLight {
        let luminaires = surfaces
            .surfaces
            .iter()
            .enumerate()
            .filter(|(si, _)| surface_emission[*si].iter().any(|&e| e > 0.0))
            .filter_map(|(si, s)| {
                let e = &surface_emission[si];
                let em = if e.len() == 1 { [e[0]; 3] } else { [e[0], e[1], e[2]] };
                Luminaire::new(s.polygon.clone(), s.normal, s.geometry, si as u32, em)
            })
            .collect();
        let (tris, tags) = surfaces.triangles();
        DirectLight {
            luminaires,
            bvh: Bvh::build(&tris, &tags),
            photometric: Vec::new(),
        }
    }

    /// The same, with the scene's photometric luminaires too.
    pub fn with_photometric(mut self, luminaires: &[crate::photometry::luminaire::Luminaire]) -> DirectLight {
        self.photometric = luminaires.to_vec();
        self
    }

    /// Luminaires given directly, shadowed by `bvh` (triangles tagged by geometry id).
    pub fn from_parts(luminaires: Vec<Luminaire>, bvh: Bvh) -> DirectLight {
        DirectLight {
            luminaires,
            bvh,
            photometric: Vec::new(),
        }
    }

    /// Whether the scene has no luminaire (emitting polygon or photometric).
    pub fn is_empty(&self) -> bool {
        self.luminaires.is_empty() && self.photometric.is_empty()
    }

    /// The number of luminaires (emitting polygons).
    pub fn len(&self) -> usize {
        self.luminaires.len()
    }

    /// The luminaires (emitting polygons).
    pub fn luminaires(&self) -> &[Luminaire] {
        &self.luminaires
    }

    /// The triangles that shadow them, tagged by geometry id.
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Irradiance per RGB band at x (unit normal n) on geometry `own` of surface `surface`:
    /// Σ over luminaires of emission × visible factor (a luminaire does not light itself), plus
    /// the photometric luminaires' I cos θ / d² where a shadow ray reaches them.
    pub fn irradiance(&self, x: DVec3, n: DVec3, own: u32, surface: u32, scratch: &mut Scratch) -> [f64; 3] {
        let e: f64 = self
            .photometric
            .iter()
            .map(|l| l.irradiance(x, n, own, Some(&self.bvh)))
            .sum();
        let mut h = [e; 3];
        for lum in &self.luminaires {
            if lum.surface == surface {
                continue;
            }
            let f = self.visible_factor(lum, x, n, own, scratch);
            if f > 0.0 {
                for c in 0..3 {
                    h[c] += lum.emission[c] * f;
                }
            }
        }
        h
    }

    /// The factor from the point x (normal n, on geometry `own`) to the part of `lum` it sees.
    pub fn visible_factor(&self, lum: &Luminaire, x: DVec3, n: DVec3, own: u32, scratch: &mut Scratch) -> f64 {
        let sx = lum.height(x);
        if sx <= 0.0 {
            return 0.0;
        }
        let whole = point_to_polygon(x, n, &lum.polygon, lum.normal);
        if whole <= 0.0 {
            return 0.0;
        }
        // Step: the occluders, by box and by the pyramid's side planes
        let lo = lum.lo.min(x);
        let hi = lum.hi.max(x);
        let size = (hi - lo).length();
        let tol = 1e-12 * size;
        let sides: Vec<(DVec3, f64)> = if lum.convex {
            let m = lum.polygon.len();
            (0..m)
                .filter_map(|k| {
                    let (a, b) = (lum.polygon[k], lum.polygon[(k + 1) % m]);
                    // inward normal of the plane through x, a, b (the polygon is on its positive side)
                    let nn = (a - x).cross(b - x).normalize_or_zero();
                    (nn != DVec3::ZERO).then(|| {
                        let nn = if (lum.polygon[(k + 2) % m] - x).dot(nn) < 0.0 {
                            -nn
                        } else {
                            nn
                        };
                        (nn, nn.dot(x))
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        let ignore = [own, lum.geometry];
        let Scratch { tris, shadows, a, b } = scratch;
        let few = self.bvh.region_vertices(
            &ignore,
            |bl, bh| {
                if !(bl.cmple(hi).all() && bh.cmpge(lo).all()) {
                    return false;
                }
                let corners = (0..8).map(|k| {
                    DVec3::new(
                        if k & 1 == 0 { bl.x } else { bh.x },
                        if k & 2 == 0 { bl.y } else { bh.y },
                        if k & 4 == 0 { bl.z } else { bh.z },
                    )
                });
                let outside = |f: &dyn Fn(DVec3) -> bool| corners.clone().all(f);
                !(outside(&|c| lum.height(c) <= tol)
                    || outside(&|c| (c - x).dot(n) <= tol)
                    || sides.iter().any(|&(nn, d)| outside(&|c| nn.dot(c) - d < -tol)))
            },
            |t| {
                let below = |y: DVec3| lum.height(y) <= tol;
                let behind = |y: DVec3| (y - x).dot(n) <= tol;
                if t.iter().all(|&y| below(y)) || t.iter().all(|&y| behind(y)) {
                    return false;
                }
                !sides.iter().any(|&(nn, d)| t.iter().all(|y| nn.dot(*y) - d < -tol))
            },
            MAX_OCCLUDERS,
            tris,
        );
        if tris.is_empty() {
            return whole;
        }
        if !few {
            return whole * self.shadow_rays(lum, x, n, &ignore);
        }
        // Step: each occluder clipped to the slab and x's front, projected onto the plane
        shadows.clear();
        let margin = 1e-6 * ((lum.hi2[0] - lum.lo2[0]) + (lum.hi2[1] - lum.lo2[1]));
        let (blo, bhi) = (
            [lum.lo2[0] - margin, lum.lo2[1] - margin],
            [lum.hi2[0] + margin, lum.hi2[1] + margin],
        );
        let top = sx * (1.0 - 1e-9);
        for t in tris.iter() {
            a.clear();
            a.extend_from_slice(t);
            clip3(a, b, |y| lum.height(y) - tol);
            clip3(a, b, |y| top - lum.height(y));
            clip3(a, b, |y| (y - x).dot(n) - tol);
            if a.len() < 3 {
                continue;
            }
            let mut poly: Vec<[f64; 2]> = a
                .iter()
                .map(|&y| {
                    let s = lum.height(y);
                    let p = x + (y - x) * (sx / (sx - s));
                    [(p - lum.origin).dot(lum.u), (p - lum.origin).dot(lum.v)]
                })
                .collect();
            clip_rect(&mut poly, blo, bhi);
            if poly.len() < 3 {
                continue;
            }
            let area = signed_area(&poly);
            if area.abs() <= 1e-18 * (bhi[0] - blo[0]) * (bhi[1] - blo[1]) {
                continue;
            }
            if area < 0.0 {
                poly.reverse();
            }
            shadows.push(poly);
        }
        if shadows.is_empty() {
            return whole;
        }
        // Step: the polygon minus the shadows, and the factor of what is left
        let left = lum
            .outline
            .overlay(&*shadows, OverlayRule::Difference, FillRule::NonZero);
        let mut f = 0.0;
        for shape in &left {
            for (k, contour) in shape.iter().enumerate() {
                let mut c: Vec<DVec3> = contour.iter().map(|&p| lum.lift(p)).collect();
                if k == 0 {
                    f += point_to_polygon(x, n, &c, lum.normal);
                } else {
                    c.reverse();
                    f -= point_to_polygon(x, n, &c, lum.normal);
                }
            }
        }
        f.clamp(0.0, whole)
    }
}

impl DirectLight {
    /// The kernel-weighted visible fraction of `lum` from x (normal n) by [`SHADOW_RAYS`] rays
    /// to points stratified over it by area, jittered by a stream keyed by x and the luminaire
    /// (so the same for any thread count).
    fn shadow_rays(&self, lum: &Luminaire, x: DVec3, n: DVec3, ignore: &[u32; 2]) -> f64 {
        let mut rng = Rng::keyed(&[
            0x5348_4144,
            x.x.to_bits(),
            x.y.to_bits(),
            x.z.to_bits(),
            lum.surface as u64,
        ]);
        let (mut seen, mut total) = (0.0, 0.0);
        for k in 0..SHADOW_RAYS {
            let u0 = (k as f64 + rng.next_f64()) / SHADOW_RAYS as f64;
            let y = lum.sample(u0, rng.next_f64(), rng.next_f64());
            let d = y - x;
            let r2 = d.length_squared();
            let w = n.dot(d).max(0.0) * (-lum.normal.dot(d)).max(0.0) / (r2 * r2).max(1e-300);
            if w <= 0.0 {
                continue;
            }
            total += w;
            if !self.bvh.occluded(x, d, 1e-9, 1.0 - 1e-9, ignore) {
                seen += w;
            }
        }
        if total > 0.0 {
            seen / total
        } else {
            0.0
        }
    }
}

/// Sutherland–Hodgman: keeps the part of polygon `a` where `side(y) >= 0` (`b` is scratch).
fn clip3(a: &mut Vec<DVec3>, b: &mut Vec<DVec3>, side: impl Fn(DVec3) -> f64) {
    if a.is_empty() {
        return;
    }
    b.clear();
    let m = a.len();
    for k in 0..m {
        let (p, q) = (a[k], a[(k + 1) % m]);
        let (sp, sq) = (side(p), side(q));
        if sp >= 0.0 {
            b.push(p);
        }
        if (sp >= 0.0) != (sq >= 0.0) {
            b.push(p + (q - p) * (sp / (sp - sq)));
        }
    }
    std::mem::swap(a, b);
}

/// Clips a 2D polygon to the rectangle [lo, hi].
fn clip_rect(poly: &mut Vec<[f64; 2]>, lo: [f64; 2], hi: [f64; 2]) {
    for axis in 0..2 {
        for (bound, keep_above) in [(lo[axis], true), (hi[axis], false)] {
            if poly.is_empty() {
                return;
            }
            let side = |p: &[f64; 2]| if keep_above { p[axis] - bound } else { bound - p[axis] };
            let m = poly.len();
            let mut out = Vec::with_capacity(m + 2);
            for k in 0..m {
                let (p, q) = (poly[k], poly[(k + 1) % m]);
                let (sp, sq) = (side(&p), side(&q));
                if sp >= 0.0 {
                    out.push(p);
                }
                if (sp >= 0.0) != (sq >= 0.0) {
                    let t = sp / (sp - sq);
                    let mut r = [p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t];
                    r[axis] = bound;
                    out.push(r);
                }
            }
            *poly = out;
        }
    }
}

/// The signed area of a 2D polygon (positive counter-clockwise).
fn signed_area(p: &[[f64; 2]]) -> f64 {
    let m = p.len();
    (0..m)
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % m]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        * 0.5
}

#[cfg(test)]
mod tests;
