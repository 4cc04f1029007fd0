//! The factor from a point to the part of a planar polygon that it sees past occluders, in closed
//! form: the polygon clipped by its occluders projected from the point onto the polygon's plane
//! (Nishita & Nakamae 1985, "Continuous tone representation of three-dimensional objects taking
//! account of shadows and interreflection"), and the point-to-polygon factor of Baum, Rushmeier &
//! Winget (1989) ([`point_to_polygon`]) of what is left.
//!
//! Two users: the image's direct light (each emitting polygon from each shading point,
//! [`crate::render::direct`]) and the pair methods' exact visibility (each source element from
//! each receiver quadrature point, [`super::clipped`]). Each finds its own candidate occluders
//! (the render by a walk of the BVH, the pairs by their occluder lists) and filters them with
//! [`PlanarSource::box_may_shadow`] and [`PlanarSource::triangle_may_shadow`]; this module clips.
//!
//! Per point x (normal n), candidate triangles and convex bodies ([`ConvexShape`]):
//! 1. each triangle is clipped to the slab between x and the polygon's plane and to x's front
//!    half space and projected from x onto the plane (central projection); each convex body x is
//!    outside of casts one shadow, the convex hull of its facets' vertices so clipped and
//!    projected (of its corners alone when they all lie in the slab); each shadow is clipped to
//!    the polygon's bounding rectangle, and cut to the polygon where it is convex;
//! 2. the polygon minus the union of the shadows, and the factor of what is left. Where the
//!    polygon is convex and the cut shadows' interiors are pairwise disjoint (separating axes,
//!    within 1e-12 of the polygon's size), the factor is the unoccluded one minus the shadows'
//!    factors (zero where their areas sum to the polygon's); where they overlap, the polygon is
//!    split by the shadows' half planes into convex pieces (at most [`MAX_CONVEX_PIECES`]);
//!    otherwise i_overlay's boolean difference (non-zero fill, on an integer grid over their
//!    bounds), and the factor of each outer contour minus the factors of its holes (Lambert's
//!    contour integral is additive over regions).
//!
//! Invariants: with no shadow on the polygon the result is the closed form bit for bit; a point
//! whose view of the polygon is wholly blocked gets zero; the visible factor never exceeds the
//! unoccluded one (it is clamped to it). No randomness, no dependence on thread count. The
//! three routes agree: on random boxes over convex and concave quadrilaterals the bodies' hulls
//! and the triangles one by one give the half-plane splits' factor within 1e-12 (measured
//! 3e-16) where the occluders stay below x, and the boolean's within 1e-8 of the factor.
//!
//! Departures: occluders that lie in the polygon's own plane, or in x's tangent plane, do not
//! block (rays start on those planes); the slab stops 1e-9 of x's height below x, so occluders
//! that reach x's height project far off the polygon and cost digits (1e-8 of the factor at
//! worst, measured); the boolean snaps coordinates to an integer grid (about 1e-9 of the
//! factor).

use super::analytic::point_to_polygon;
use super::bodies::hull_of_sorted;
use glam::DVec3;
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::single::SingleFloatOverlay;

/// A planar polygon seen from points in front of it, with the frame of its plane.
#[derive(Debug, Clone)]
pub struct PlanarSource {
    /// Vertices, counter-clockwise about `normal`.
    pub polygon: Vec<DVec3>,
    pub normal: DVec3,
    /// The plane frame: origin and in-plane axes with u × v = normal.
    origin: DVec3,
    u: DVec3,
    v: DVec3,
    /// The polygon in (u, v), counter-clockwise, and its bounding rectangle.
    outline: Vec<[f64; 2]>,
    lo2: [f64; 2],
    hi2: [f64; 2],
    /// Bounding box in space.
    pub(crate) lo: DVec3,
    pub(crate) hi: DVec3,
    /// Whether the polygon is convex (then the pyramid's side planes bound what can shadow it).
    pub(crate) convex: bool,
}

/// A convex occluder of [`PlanarSource::clipped_factor_with`]: convex facets that bound a convex
/// solid (or one flat convex polygon), and their distinct vertices.
#[derive(Debug, Clone, Copy)]
pub struct ConvexShape<'b> {
    pub facets: &'b [Vec<DVec3>],
    pub corners: &'b [DVec3],
}

/// Reusable buffers of [`PlanarSource::clipped_factor`] (one per thread).
#[derive(Debug, Default)]
pub struct ClipScratch {
    /// The shadows (the first `used` of them; the rest are spare buffers), clipped to the
    /// polygon's bounding rectangle and cut to the polygon where it is convex.
    shadows: Vec<Vec<[f64; 2]>>,
    used: usize,
    a: Vec<DVec3>,
    b: Vec<DVec3>,
    flat: Vec<[f64; 2]>,
    flat_b: Vec<[f64; 2]>,
    order: Vec<usize>,
    hull: Vec<usize>,
    pieces: Vec<Vec<[f64; 2]>>,
    next: Vec<Vec<[f64; 2]>>,
    /// Buffers for `pieces` and `next`, kept between calls.
    spare: Vec<Vec<[f64; 2]>>,
    lifted: Vec<DVec3>,
}

/// A spare buffer of the pool `pool` (its first `used` are taken), cleared and taken.
fn take(pool: &mut Vec<Vec<[f64; 2]>>, used: &mut usize) -> usize {
    if *used == pool.len() {
        pool.push(Vec::new());
    }
    pool[*used].clear();
    *used += 1;
    *used - 1
}

/// The most convex pieces [`PlanarSource::convex_difference`] keeps before it leaves the
/// difference to the 2D boolean.
const MAX_CONVEX_PIECES: usize = 64;

impl PlanarSource {
    /// The source of `polygon` (counter-clockwise about `normal`), or `None` for a degenerate
    /// polygon.
    pub fn new(polygon: Vec<DVec3>, normal: DVec3) -> Option<PlanarSource> {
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
        Some(PlanarSource {
            polygon,
            normal,
            origin,
            u,
            v,
            outline,
            lo2,
            hi2,
            lo,
            hi,
            convex,
        })
    }

    /// Signed distance of y from the polygon's plane (positive in front).
    #[inline]
    pub fn height(&self, y: DVec3) -> f64 {
        (y - self.origin).dot(self.normal)
    }

    /// The height of x (normal n) above the plane and its unoccluded factor to the polygon, or
    /// `None` when x is not in front of the polygon or sees none of it.
    #[inline]
    pub fn seen_from(&self, x: DVec3, n: DVec3) -> Option<(f64, f64)> {
        let sx = self.height(x);
        if sx <= 0.0 {
            return None;
        }
        let whole = point_to_polygon(x, n, &self.polygon, self.normal);
        (whole > 0.0).then_some((sx, whole))
    }

    /// The point of the plane (u, v) back in space.
    #[inline]
    fn lift(&self, p: [f64; 2]) -> DVec3 {
        self.origin + self.u * p[0] + self.v * p[1]
    }

    /// The inward side planes (normal, offset) of the pyramid from x over the polygon into
    /// `out` (cleared first), when the polygon is convex (else none: only the slab bounds what
    /// can shadow it).
    pub fn side_planes(&self, x: DVec3, out: &mut Vec<(DVec3, f64)>) {
        out.clear();
        if !self.convex {
            return;
        }
        let m = self.polygon.len();
        out.extend((0..m).filter_map(|k| {
            let (a, b) = (self.polygon[k], self.polygon[(k + 1) % m]);
            // inward normal of the plane through x, a, b (the polygon is on its positive side)
            let nn = (a - x).cross(b - x).normalize_or_zero();
            (nn != DVec3::ZERO).then(|| {
                let nn = if (self.polygon[(k + 2) % m] - x).dot(nn) < 0.0 {
                    -nn
                } else {
                    nn
                };
                (nn, nn.dot(x))
            })
        }));
    }

    /// Whether the box [bl, bh] may hold a triangle that shadows the polygon from x (normal n):
    /// it meets the box [lo, hi] of x and the polygon, and neither the polygon's plane, x's
    /// tangent plane nor a side plane of the pyramid leaves it wholly outside.
    #[allow(clippy::too_many_arguments)]
    pub fn box_may_shadow(
        &self,
        bl: DVec3,
        bh: DVec3,
        lo: DVec3,
        hi: DVec3,
        x: DVec3,
        n: DVec3,
        sides: &[(DVec3, f64)],
        tol: f64,
    ) -> bool {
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
        !(outside(&|c| self.height(c) <= tol)
            || outside(&|c| (c - x).dot(n) <= tol)
            || sides.iter().any(|&(nn, d)| outside(&|c| nn.dot(c) - d < -tol)))
    }

    /// Whether triangle t may shadow the polygon from x (normal n): not wholly on or behind the
    /// polygon's plane, nor behind x's tangent plane, nor outside a side plane of the pyramid.
    pub fn triangle_may_shadow(&self, t: &[DVec3; 3], x: DVec3, n: DVec3, sides: &[(DVec3, f64)], tol: f64) -> bool {
        let below = |y: DVec3| self.height(y) <= tol;
        let behind = |y: DVec3| (y - x).dot(n) <= tol;
        if t.iter().all(|&y| below(y)) || t.iter().all(|&y| behind(y)) {
            return false;
        }
        !sides.iter().any(|&(nn, d)| t.iter().all(|y| nn.dot(*y) - d < -tol))
    }

    /// The factor from x (normal n, at height `sx` > 0 in front of the plane) to the part of the
    /// polygon that `tris` leave visible, given the unoccluded factor `whole` > 0; `tol` is the
    /// distance below which a point counts as on a plane.
    #[allow(clippy::too_many_arguments)]
    pub fn clipped_factor(
        &self,
        x: DVec3,
        n: DVec3,
        sx: f64,
        whole: f64,
        tol: f64,
        tris: &[[DVec3; 3]],
        scratch: &mut ClipScratch,
    ) -> f64 {
        self.clipped_factor_with(x, n, sx, whole, tol, tris, std::iter::empty(), scratch)
    }

    /// [`PlanarSource::clipped_factor`] past the triangles `tris` and the convex bodies
    /// `bodies` (each given by its facets, convex polygons that bound a convex solid or are one
    /// flat convex polygon, with x outside it): a body's shadow is the convex hull of its
    /// facets' clipped and projected vertices.
    #[allow(clippy::too_many_arguments)]
    pub fn clipped_factor_with<'b>(
        &self,
        x: DVec3,
        n: DVec3,
        sx: f64,
        whole: f64,
        tol: f64,
        tris: &[[DVec3; 3]],
        bodies: impl Iterator<Item = ConvexShape<'b>>,
        scratch: &mut ClipScratch,
    ) -> f64 {
        // Step: each occluder clipped to the slab and x's front, projected onto the plane
        scratch.used = 0;
        let margin = 1e-6 * ((self.hi2[0] - self.lo2[0]) + (self.hi2[1] - self.lo2[1]));
        let rect = (
            [self.lo2[0] - margin, self.lo2[1] - margin],
            [self.hi2[0] + margin, self.hi2[1] + margin],
        );
        let top = sx * (1.0 - 1e-9);
        for t in tris.iter() {
            let ClipScratch { a, b, flat, .. } = scratch;
            a.clear();
            a.extend_from_slice(t);
            self.clip_to_slab(x, n, top, tol, a, b);
            if a.len() < 3 {
                continue;
            }
            flat.clear();
            flat.extend(a.iter().map(|&y| self.project(x, sx, y)));
            if self.keep_shadow(rect, scratch) {
                return 0.0;
            }
        }
        for body in bodies {
            let ClipScratch {
                a,
                b,
                flat,
                flat_b,
                order,
                hull,
                ..
            } = scratch;
            flat.clear();
            let inside = |y: &DVec3| {
                let h = self.height(*y);
                h >= tol && h <= top && (*y - x).dot(n) >= tol
            };
            if body.corners.iter().all(inside) {
                // wholly in the slab: the hull of the projected corners
                flat.extend(body.corners.iter().map(|&y| self.project(x, sx, y)));
            } else {
                for facet in body.facets {
                    a.clear();
                    a.extend_from_slice(facet);
                    self.clip_to_slab(x, n, top, tol, a, b);
                    flat.extend(a.iter().map(|&y| self.project(x, sx, y)));
                }
            }
            if flat.len() < 3 {
                continue;
            }
            order.clear();
            order.extend(0..flat.len());
            order.sort_unstable_by(|&i, &j| {
                flat[i][0]
                    .total_cmp(&flat[j][0])
                    .then(flat[i][1].total_cmp(&flat[j][1]))
                    .then(i.cmp(&j))
            });
            hull_of_sorted(flat, order, hull);
            flat_b.clear();
            flat_b.extend(hull.iter().map(|&i| flat[i]));
            std::mem::swap(flat, flat_b);
            if self.keep_shadow(rect, scratch) {
                return 0.0;
            }
        }
        if scratch.used == 0 {
            return whole;
        }
        // Step: the polygon minus the shadows, and the factor of what is left: where the
        // polygon is convex (every shadow is), each shadow cut to it; the cut shadows' factors
        // subtracted where their interiors are disjoint, else half-plane splits; else, or beyond
        // their limit, the 2D boolean
        if self.convex {
            if self.disjoint(&scratch.shadows[..scratch.used]) {
                let ClipScratch {
                    shadows, used, lifted, ..
                } = scratch;
                // disjoint pieces of the polygon that sum to its area cover it: nothing is seen
                let covered: f64 = shadows[..*used].iter().map(|c| signed_area(c)).sum();
                if covered >= signed_area(&self.outline) * (1.0 - 1e-12) {
                    return 0.0;
                }
                let mut blocked = 0.0;
                for c in &shadows[..*used] {
                    lifted.clear();
                    lifted.extend(c.iter().map(|&p| self.lift(p)));
                    blocked += point_to_polygon(x, n, lifted, self.normal);
                }
                return (whole - blocked).clamp(0.0, whole);
            }
            if let Some(f) = self.convex_difference(x, n, scratch) {
                return f.clamp(0.0, whole);
            }
        }
        scratch.shadows.truncate(scratch.used);
        let left = self
            .outline
            .overlay(&scratch.shadows, OverlayRule::Difference, FillRule::NonZero);
        let mut f = 0.0;
        for shape in &left {
            for (k, contour) in shape.iter().enumerate() {
                let mut c: Vec<DVec3> = contour.iter().map(|&p| self.lift(p)).collect();
                if k == 0 {
                    f += point_to_polygon(x, n, &c, self.normal);
                } else {
                    c.reverse();
                    f -= point_to_polygon(x, n, &c, self.normal);
                }
            }
        }
        f.clamp(0.0, whole)
    }

    /// Polygon `a` clipped to the slab between the plane and x (below `top`, within `tol` of
    /// the plane) and to x's front half space (`b` is scratch).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn clip_to_slab(&self, x: DVec3, n: DVec3, top: f64, tol: f64, a: &mut Vec<DVec3>, b: &mut Vec<DVec3>) {
        clip3(a, b, |y| self.height(y) - tol);
        clip3(a, b, |y| top - self.height(y));
        clip3(a, b, |y| (y - x).dot(n) - tol);
    }

    /// The central projection from x (at height sx) of y onto the plane, in (u, v).
    #[inline]
    fn project(&self, x: DVec3, sx: f64, y: DVec3) -> [f64; 2] {
        let s = self.height(y);
        let p = x + (y - x) * (sx / (sx - s));
        [(p - self.origin).dot(self.u), (p - self.origin).dot(self.v)]
    }

    /// The projected polygon in `scratch.flat` clipped to the rectangle and kept as a shadow
    /// (counter-clockwise) unless it is empty; true where the polygon is convex and the shadow
    /// covers all of it (the point then sees none of it, whatever the other occluders).
    fn keep_shadow(&self, rect: ([f64; 2], [f64; 2]), scratch: &mut ClipScratch) -> bool {
        let ClipScratch {
            shadows,
            used,
            flat,
            flat_b,
            ..
        } = scratch;
        let (blo, bhi) = rect;
        let tiny = 1e-18 * (bhi[0] - blo[0]) * (bhi[1] - blo[1]);
        clip_rect(flat, flat_b, blo, bhi);
        if flat.len() < 3 {
            return false;
        }
        if self.convex {
            if signed_area(flat) < 0.0 {
                flat.reverse();
            }
            let m = self.outline.len();
            for k in 0..m {
                let (a, b) = (self.outline[k], self.outline[(k + 1) % m]);
                clip2_into(flat, flat_b, |p| {
                    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
                });
                if flat.len() < 3 {
                    return false;
                }
            }
        }
        let area = signed_area(flat);
        if area.abs() <= tiny {
            return false;
        }
        if area < 0.0 {
            flat.reverse();
        }
        let k = take(shadows, used);
        shadows[k].extend_from_slice(flat);
        // cut to a convex polygon, a shadow of the polygon's whole area covers it
        self.convex && area.abs() >= signed_area(&self.outline) * (1.0 - 1e-12)
    }

    /// Whether the convex, counter-clockwise polygons `polys` have pairwise disjoint interiors
    /// (up to 1e-12 of the polygon's size, the width of a shared edge's rounding).
    fn disjoint(&self, polys: &[Vec<[f64; 2]>]) -> bool {
        let w = 1e-12 * ((self.hi2[0] - self.lo2[0]) + (self.hi2[1] - self.lo2[1]));
        for (i, p) in polys.iter().enumerate() {
            let (plo, phi) = bounds2(p);
            for q in &polys[..i] {
                let (qlo, qhi) = bounds2(q);
                if plo[0] >= qhi[0] - w || plo[1] >= qhi[1] - w || qlo[0] >= phi[0] - w || qlo[1] >= phi[1] - w {
                    continue;
                }
                if !separated(p, q, w) && !separated(q, p, w) {
                    return false;
                }
            }
        }
        true
    }
}

/// Whether an edge of the convex, counter-clockwise polygon p has all of q on its outer side
/// (within `w`).
fn separated(p: &[[f64; 2]], q: &[[f64; 2]], w: f64) -> bool {
    let m = p.len();
    (0..m).any(|k| {
        let (a, b) = (p[k], p[(k + 1) % m]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        len > 0.0 && q.iter().all(|c| ex * (c[1] - a[1]) - ey * (c[0] - a[0]) <= w * len)
    })
}

impl PlanarSource {
    /// The factor from x of the convex polygon minus the (convex, counter-clockwise) shadows
    /// cut to it in `scratch`: each shadow is cut out of each piece by its edges' half
    /// planes, which leaves convex pieces (the part outside the first edge, then the part inside
    /// it and outside the next, and so on), and the factor is the sum of the pieces' factors.
    /// `None` when the pieces would pass [`MAX_CONVEX_PIECES`].
    fn convex_difference(&self, x: DVec3, n: DVec3, scratch: &mut ClipScratch) -> Option<f64> {
        let ClipScratch {
            shadows,
            used,
            pieces,
            next,
            spare,
            flat_b: cut,
            lifted,
            ..
        } = scratch;
        let tiny = 1e-18 * (self.hi2[0] - self.lo2[0]) * (self.hi2[1] - self.lo2[1]);
        let edge_tol = 1e-12 * ((self.hi2[0] - self.lo2[0]) + (self.hi2[1] - self.lo2[1]));
        // the pieces' buffers come from and go back to `spare` (no allocation once warm)
        spare.append(pieces);
        spare.append(next);
        let fresh = |spare: &mut Vec<Vec<[f64; 2]>>, from: &[[f64; 2]]| {
            let mut v = spare.pop().unwrap_or_default();
            v.clear();
            v.extend_from_slice(from);
            v
        };
        let first = fresh(spare, &self.outline);
        pieces.push(first);
        for shadow in shadows[..*used].iter() {
            let (slo, shi) = bounds2(shadow);
            for piece in pieces.drain(..) {
                let (plo, phi) = bounds2(&piece);
                if plo[0] >= shi[0] || plo[1] >= shi[1] || phi[0] <= slo[0] || phi[1] <= slo[1] {
                    next.push(piece);
                    continue;
                }
                let mut rest = piece;
                let m = shadow.len();
                for k in 0..m {
                    let (a, b) = (shadow[k], shadow[(k + 1) % m]);
                    // a repeated vertex is no edge (its half plane would be everything)
                    if (b[0] - a[0]).abs() + (b[1] - a[1]).abs() <= edge_tol {
                        continue;
                    }
                    // positive left of the edge, inside the shadow
                    let side = |p: &[f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
                    let mut outside = fresh(spare, &rest);
                    clip2_into(&mut outside, cut, |p| -side(p));
                    if outside.len() >= 3 && signed_area(&outside) > tiny {
                        next.push(outside);
                    } else {
                        spare.push(outside);
                    }
                    clip2_into(&mut rest, cut, side);
                    if rest.len() < 3 || signed_area(&rest) <= tiny {
                        break;
                    }
                }
                spare.push(rest);
            }
            if next.len() > MAX_CONVEX_PIECES {
                return None;
            }
            std::mem::swap(pieces, next);
        }
        let mut f = 0.0;
        for piece in pieces.iter() {
            lifted.clear();
            lifted.extend(piece.iter().map(|&p| self.lift(p)));
            f += point_to_polygon(x, n, lifted, self.normal);
        }
        Some(f)
    }
}

/// The bounding rectangle of a 2D polygon.
fn bounds2(p: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    p.iter()
        .fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), q| {
            ([lo[0].min(q[0]), lo[1].min(q[1])], [hi[0].max(q[0]), hi[1].max(q[1])])
        })
}

/// Sutherland–Hodgman: keeps the part of polygon `a` where `side(y) >= 0` (`b` is scratch).
pub(crate) fn clip3(a: &mut Vec<DVec3>, b: &mut Vec<DVec3>, side: impl Fn(DVec3) -> f64) {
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

/// Sutherland–Hodgman in 2D, in place: `a` becomes its part where `side(p) >= 0` (`b` is scratch).
fn clip2_into(a: &mut Vec<[f64; 2]>, b: &mut Vec<[f64; 2]>, side: impl Fn(&[f64; 2]) -> f64) {
    b.clear();
    let m = a.len();
    for k in 0..m {
        let (p, q) = (a[k], a[(k + 1) % m]);
        let (sp, sq) = (side(&p), side(&q));
        if sp >= 0.0 {
            b.push(p);
        }
        if (sp >= 0.0) != (sq >= 0.0) {
            let t = sp / (sp - sq);
            b.push([p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]);
        }
    }
    std::mem::swap(a, b);
}

/// Clips a 2D polygon to the rectangle [lo, hi] (`out` is scratch).
fn clip_rect(poly: &mut Vec<[f64; 2]>, out: &mut Vec<[f64; 2]>, lo: [f64; 2], hi: [f64; 2]) {
    for axis in 0..2 {
        for (bound, keep_above) in [(lo[axis], true), (hi[axis], false)] {
            if poly.is_empty() {
                return;
            }
            let side = |p: &[f64; 2]| if keep_above { p[axis] - bound } else { bound - p[axis] };
            let m = poly.len();
            out.clear();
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
            std::mem::swap(poly, out);
        }
    }
}

/// The signed area of a 2D polygon (positive counter-clockwise).
pub(super) fn signed_area(p: &[[f64; 2]]) -> f64 {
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
