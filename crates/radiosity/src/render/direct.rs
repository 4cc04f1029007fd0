//! Direct light at a point: the irradiance from every emitting polygon, in closed form over the
//! part of the polygon that the point sees, with emitters of many polygons (a sphere lamp, an
//! emissive mesh) integrated hierarchically from far away.
//!
//! Sources: the point-to-polygon factor of Baum, Rushmeier & Winget (1989)
//! ([`point_to_polygon`](crate::formfactor::analytic::point_to_polygon)); the visible part of an
//! area source found by clipping the source with its occluders projected from the point onto the
//! source's plane (Nishita & Nakamae 1985, "Continuous tone representation of three-dimensional
//! objects taking account of shadows and interreflection"); a tree over the emitters cut per
//! point (Walter et al. 2005, "Lightcuts"; tree.rs, cut.rs).
//!
//! Per shading point x the emitter tree (tree.rs: polygons grouped by luminaire, the scene
//! object, then split in space) is walked from its root (cut.rs):
//! - a node wholly below x's horizon, or whose polygons all face away, gives nothing;
//! - a node of one luminaire with at least [`MIN_CLUSTER`] polygons whose bounding sphere's
//!   radius is at most [`CLUSTER_RATIO`] of its distance is asked how it is seen past the
//!   triangles in the shaft from x to its box (ball.rs, no ray cast): wholly hidden by one
//!   triangle (its bounding ball or box in that triangle's shadow), or by another closed convex
//!   luminaire (its ball in the shadow of that one's inscribed ball), it gives nothing; clear
//!   (no triangle can meet a segment from x to its ball; the luminaire's own triangles do not
//!   count when it is convex), it is taken as one source: its unoccluded irradiance from a cut
//!   of its subtree (the far field of nodes within [`FAR_FIELD`], the closed form of the
//!   polygons elsewhere); partly hidden (a penumbra, or an umbra no single triangle casts), it
//!   is opened;
//! - any other node of at least [`MIN_CLUSTER`] polygons within [`HIDDEN_RATIO`] (several
//!   luminaires, say the lamps of other rooms) gives nothing where one triangle hides it all,
//!   and is opened otherwise;
//! - a node of fewer polygons is opened, down to single polygons, each taken as below.
//!
//! Per polygon (a near one) and shading point x:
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
//! Steps 3 and 4 are [`PlanarSource::clipped_factor`], which the pair methods' exact
//! visibility shares.
//!
//! Invariants: a point none of whose nodes is taken as one source gets the exhaustive sum of
//! the polygons' visible factors ([`DirectLight::irradiance_exhaustive`]); with no occluder in
//! the pyramid a polygon's result is the closed form bit for bit; a point whose view of every
//! emitter is wholly blocked gets zero; the visible factor never exceeds the unoccluded one.
//! Results do not depend on thread count or order: the tree depends only on the polygons, the
//! walks are in a fixed order, and the shadow rays' stream is keyed by the point and the
//! polygon.
//!
//! Error: a node is taken as one source only where its visibility is proven, so the walk's
//! only error against the exhaustive sum is the far field's: exact to first order, what is left
//! is of order (r/ρ)² of the node's bound (tree.rs); at [`FAR_FIELD`] = 0.03 a room with three
//! sphere lamps is within 3.7e-5 of the exhaustive sum on average, 1.2e-4 at the 99th
//! percentile and 2.7e-4 at worst (docs/performance.md).
//!
//! Where the clipping does not apply: when more than [`MAX_OCCLUDERS`] triangles lie in the
//! pyramid of a single polygon (a detailed model between the point and the light, another sphere
//! lamp), the polygon gives nothing where one of the first [`HIDER_SEARCH`] of them hides it
//! all, and otherwise its unoccluded factor times the kernel-weighted visible fraction of
//! [`SHADOW_RAYS`] shadow rays, stratified by area over the part of the polygon above x's
//! horizon: penumbrae there carry that sampling's noise.
//!
//! Departures: occluders that lie in the polygon's own plane, or in x's tangent plane, do not
//! block (rays start on those planes); the boolean snaps coordinates to an integer grid, so a
//! shadow edge moves by about 1e-15 of the polygon's size.

use crate::formfactor::visible::{ClipScratch, PlanarSource};
use crate::geometry::sampling::Rng;
use crate::geometry::Bvh;
use crate::modeling::Surfaces;
use glam::DVec3;
use std::cell::Cell;
use tree::Tree;

mod ball;
mod cut;
mod merge;
pub mod tree;

/// The most emitting polygons the direct mode takes: the emitter tree and its polygons keep
/// about 1.5 kB per emitting polygon (two nodes of under 480 bytes with their moments, and the
/// polygon's own frame and fan), 1.5 GB at this bound; a scene with more is rendered by
/// interpolating the solution instead ([`crate::render::mode_used`]). The walk's cost does not
/// set it: it grows with the luminaires and the polygons near a point.
pub const MAX_LUMINAIRES: usize = 1 << 20;

/// The largest ratio of a node's radius to its distance at which it is taken as one source
/// where its visibility is proven (one walk of its shaft).
pub const CLUSTER_RATIO: f64 = 0.25;

/// The largest ratio of a node's radius to its distance at which a node not taken as one source
/// (several luminaires, say the lamps of other rooms) is tested for one triangle that hides it
/// all.
pub const HIDDEN_RATIO: f64 = 0.8;

/// The most triangles that may hide part of a node the test for one that hides all of it goes
/// through before it gives up (then the node is treated as partly seen).
pub const MAX_PARTIAL: usize = 256;

/// The fewest polygons a node taken as one source has: fewer are each clipped exactly.
pub const MIN_CLUSTER: u32 = 4;

/// The largest ratio of a node's radius to its distance at which its far field stands for its
/// polygons' closed forms in a source's unoccluded irradiance.
pub const FAR_FIELD: f64 = 0.03;

/// The most occluders one point's view of one luminaire is clipped by: beyond it (a detailed
/// model between the point and the light, thousands of triangles in the pyramid) the visible
/// fraction is estimated by [`SHADOW_RAYS`] stratified shadow rays instead, times the exact
/// unoccluded factor.
pub const MAX_OCCLUDERS: usize = 8;

/// Shadow rays per point and luminaire where the occluders are too many to clip by.
pub const SHADOW_RAYS: usize = 16;

/// The most occluders searched for one that hides a whole polygon before its shadow rays are
/// cast instead (they find it hidden too; the search only saves them where it is short).
const HIDER_SEARCH: usize = 32;

/// One emitting polygon.
#[derive(Debug, Clone)]
pub struct Luminaire {
    /// The polygon (counter-clockwise about its normal) and the frame of its plane.
    pub source: PlanarSource,
    /// Geometry id of the polygon (its own triangles do not shadow it).
    pub geometry: u32,
    /// Surface index.
    pub surface: u32,
    /// The luminaire it is part of (the scene object): the emitter tree keeps one's polygons
    /// together.
    pub group: u32,
    /// Emitted radiosity per RGB band.
    pub emission: [f64; 3],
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
        let source = PlanarSource::new(polygon, normal)?;
        let polygon = &source.polygon;
        let m = polygon.len();
        let fan: Vec<[DVec3; 3]> = match crate::geometry::polygon::triangulate(polygon) {
            Some(t) => t
                .iter()
                .map(|t| [polygon[t[0]], polygon[t[1]], polygon[t[2]]])
                .collect(),
            None => (1..m - 1).map(|k| [polygon[0], polygon[k], polygon[k + 1]]).collect(),
        };
        let (cdf, _) = area_shares(&fan);
        Some(Luminaire {
            source,
            geometry,
            surface,
            group: surface,
            emission,
            fan,
            cdf,
        })
    }

    /// The same, part of luminaire `group`.
    pub fn in_group(mut self, group: u32) -> Luminaire {
        self.group = group;
        self
    }

    /// The point of the polygon at (u0, u1, u2) ∈ [0, 1)³, uniform by area.
    pub fn sample(&self, u0: f64, u1: f64, u2: f64) -> DVec3 {
        sample_fan(&self.fan, &self.cdf, u0, u1, u2)
    }

    /// The part of a convex polygon on the front side of the plane through x with normal n,
    /// as a fan of triangles with their cumulative area shares; `None` where the polygon is
    /// not convex, lies wholly in front (the polygon's own fan serves), or leaves nothing.
    fn above_horizon(&self, x: DVec3, n: DVec3) -> Option<(Vec<[DVec3; 3]>, Vec<f64>)> {
        let poly = &self.source.polygon;
        if !self.source.convex || poly.iter().all(|p| n.dot(*p - x) >= 0.0) {
            return None;
        }
        let (mut a, mut b) = (poly.clone(), Vec::with_capacity(poly.len() + 2));
        crate::formfactor::visible::clip3(&mut a, &mut b, |p| n.dot(p - x));
        if a.len() < 3 {
            return None;
        }
        let fan: Vec<[DVec3; 3]> = (1..a.len() - 1).map(|k| [a[0], a[k], a[k + 1]]).collect();
        let (cdf, total) = area_shares(&fan);
        (total > 0.0).then_some((fan, cdf))
    }
}

/// The cumulative area shares of a fan of triangles, and its total area.
fn area_shares(fan: &[[DVec3; 3]]) -> (Vec<f64>, f64) {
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
    (cdf, total)
}

/// The point of a fan of triangles at (u0, u1, u2) ∈ [0, 1)³, uniform by area (`cdf`: the
/// triangles' cumulative area shares).
fn sample_fan(fan: &[[DVec3; 3]], cdf: &[f64], u0: f64, u1: f64, u2: f64) -> DVec3 {
    let k = cdf.partition_point(|&c| c < u0).min(fan.len() - 1);
    let t = &fan[k];
    let su = u1.sqrt();
    t[0] * (1.0 - su) + t[1] * (su * (1.0 - u2)) + t[2] * (su * u2)
}

/// Reusable buffers of [`DirectLight::irradiance`] (one per thread).
#[derive(Debug, Default)]
pub struct Scratch {
    stack: Vec<u32>,
    inner: Vec<u32>,
    tris: Vec<[DVec3; 3]>,
    sides: Vec<(DVec3, f64)>,
    clip: ClipScratch,
    /// The local pass's merged near elements of a shading point ([`super::local::LocalPass`]).
    pub(crate) near: super::local::LocalScratch,
}

/// The luminaires of a scene and the triangles that shadow them.
pub struct DirectLight {
    luminaires: Vec<Luminaire>,
    tree: Tree,
    /// The luminaire (group) of each geometry id that emits, [`tree::MIXED`] for the others.
    geometry_group: Vec<u32>,
    /// The ball inscribed in each convex, closed luminaire (by group): a ball whose shadow
    /// another node lies in wholly is hidden by the luminaire's surface.
    inner_balls: std::collections::HashMap<u32, (DVec3, f64)>,
    bvh: Bvh,
    /// Photometric luminaires (IES or EULUMDAT files), shadowed by one ray per point of their
    /// opening (one for a point source).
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
                    .map(|l| l.in_group(s.object as u32))
            })
            .collect();
        let (tris, tags) = surfaces.triangles();
        DirectLight::from_parts(luminaires, Bvh::build(&tris, &tags))
    }

    /// The same, with the scene's photometric luminaires too.
    pub fn with_photometric(mut self, luminaires: &[crate::photometry::luminaire::Luminaire]) -> DirectLight {
        self.photometric = luminaires.to_vec();
        self
    }

    /// Luminaires given directly, shadowed by `bvh` (triangles tagged by geometry id); coplanar
    /// pieces of one luminaire that make one simple polygon are joined into it (merge.rs).
    pub fn from_parts(luminaires: Vec<Luminaire>, bvh: Bvh) -> DirectLight {
        // every piece's geometry, joined or not, is its luminaire's
        let top = luminaires.iter().map(|l| l.geometry as usize + 1).max().unwrap_or(0);
        let mut geometry_group = vec![tree::MIXED; top];
        for l in &luminaires {
            geometry_group[l.geometry as usize] = l.group;
        }
        let luminaires = merge::join_coplanar(luminaires);
        let tree = Tree::build(&luminaires);
        let inner_balls = inner_balls(&tree, &luminaires);
        DirectLight {
            luminaires,
            tree,
            geometry_group,
            inner_balls,
            bvh,
            photometric: Vec::new(),
        }
    }

    /// Whether the scene has no luminaire (emitting polygon or photometric).
    pub fn is_empty(&self) -> bool {
        self.luminaires.is_empty() && self.photometric.is_empty()
    }

    /// The number of luminaires (emitting polygons, coplanar pieces joined).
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

    /// The photometric luminaires' irradiance at x (normal n, on geometry `own`): I cos θ / d²
    /// where a shadow ray reaches them (per point of an area luminaire's opening).
    fn photometric_irradiance(&self, x: DVec3, n: DVec3, own: u32) -> f64 {
        self.photometric
            .iter()
            .map(|l| l.irradiance(x, n, own, Some(&self.bvh)))
            .sum()
    }

    /// [`DirectLight::irradiance`] without the tree: Σ over every emitting polygon of emission ×
    /// visible factor (the reference the hierarchical walk is measured against; its cost grows
    /// with the polygons).
    pub fn irradiance_exhaustive(&self, x: DVec3, n: DVec3, own: u32, surface: u32, scratch: &mut Scratch) -> [f64; 3] {
        let mut h = [self.photometric_irradiance(x, n, own); 3];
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
        let src = &lum.source;
        let Some((sx, whole)) = src.seen_from(x, n) else {
            return 0.0;
        };
        // Step: the occluders, by box and by the pyramid's side planes
        let lo = src.lo.min(x);
        let hi = src.hi.max(x);
        let size = (hi - lo).length();
        let tol = 1e-12 * size;
        let ignore = [own, lum.geometry];
        let Scratch { tris, sides, clip, .. } = scratch;
        src.side_planes(x, sides);
        let sides = &sides[..];
        let few = self.bvh.region_vertices(
            &ignore,
            |bl, bh| src.box_may_shadow(bl, bh, lo, hi, x, n, sides, tol),
            |t| meets_box(t, lo, hi) && src.triangle_may_shadow(t, x, n, sides, tol),
            MAX_OCCLUDERS,
            tris,
        );
        if tris.is_empty() {
            return whole;
        }
        if !few {
            // one triangle that hides the whole polygon makes the rays needless (their answer
            // would be 0 too); it is looked for among the first HIDER_SEARCH occluders only, as
            // behind a detailed model (thousands of triangles in the pyramid) the search would
            // cost far more than the rays
            let (hidden, looked) = (Cell::new(false), Cell::new(0usize));
            self.bvh.any_in_region(
                &ignore,
                |bl, bh| src.box_may_shadow(bl, bh, lo, hi, x, n, sides, tol),
                |t| {
                    if !(meets_box(t, lo, hi) && src.triangle_may_shadow(t, x, n, sides, tol)) {
                        return false;
                    }
                    if ball::hides_points(x, t, &src.polygon, tol) {
                        hidden.set(true);
                        return true;
                    }
                    looked.set(looked.get() + 1);
                    looked.get() >= HIDER_SEARCH
                },
            );
            if hidden.get() {
                return 0.0;
            }
            return whole * self.shadow_rays(lum, x, n, &ignore);
        }
        // Step: the polygon minus the occluders' shadows, in closed form
        src.clipped_factor(x, n, sx, whole, tol, tris, clip)
    }
}

impl DirectLight {
    /// The kernel-weighted visible fraction of `lum` from x (normal n) by [`SHADOW_RAYS`] rays
    /// to points stratified by area over the part of it above x's tangent plane (the whole
    /// polygon where it is not convex), jittered by a stream keyed by x and the luminaire (so
    /// the same for any thread count). Rays to the whole polygon would be wasted below the
    /// horizon: a point on a roof tilted 10° under a wide sky panel sees a sixth of it, so all
    /// 16 would miss that sixth about one time in eighteen, and the point would go black.
    fn shadow_rays(&self, lum: &Luminaire, x: DVec3, n: DVec3, ignore: &[u32; 2]) -> f64 {
        let mut rng = Rng::keyed(&[
            0x5348_4144,
            x.x.to_bits(),
            x.y.to_bits(),
            x.z.to_bits(),
            lum.surface as u64,
        ]);
        let above = lum.above_horizon(x, n);
        let (mut seen, mut total) = (0.0, 0.0);
        for k in 0..SHADOW_RAYS {
            let u0 = (k as f64 + rng.next_f64()) / SHADOW_RAYS as f64;
            let (u1, u2) = (rng.next_f64(), rng.next_f64());
            let y = match &above {
                Some((fan, cdf)) => sample_fan(fan, cdf, u0, u1, u2),
                None => lum.sample(u0, u1, u2),
            };
            let d = y - x;
            let r2 = d.length_squared();
            let w = n.dot(d).max(0.0) * (-lum.source.normal.dot(d)).max(0.0) / (r2 * r2).max(1e-300);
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

/// The inscribed ball of each convex, closed luminaire of the tree: centred on its area centroid,
/// of the least distance from there to its polygons' planes; none where that is not positive (a
/// flat panel) or where the polygons do not close (every edge, by its vertices' bits, must be
/// met once each way: an open bowl lets rays in).
fn inner_balls(tree: &Tree, lums: &[Luminaire]) -> std::collections::HashMap<u32, (DVec3, f64)> {
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let mut out = std::collections::HashMap::new();
    let mut seen = std::collections::HashSet::new();
    for node in &tree.nodes {
        if node.group == tree::MIXED || !node.convex || !seen.insert(node.group) {
            continue;
        }
        // the first node of a group met in the tree's order is its root
        let polys: Vec<&[DVec3]> = tree.order[node.first as usize..(node.first + node.count) as usize]
            .iter()
            .map(|&i| &lums[i as usize].source.polygon[..])
            .collect();
        let mut edges = std::collections::HashSet::new();
        for p in &polys {
            for k in 0..p.len() {
                edges.insert((key(p[k]), key(p[(k + 1) % p.len()])));
            }
        }
        if !edges.iter().all(|(a, b)| edges.contains(&(*b, *a))) {
            continue;
        }
        let r = tree.order[node.first as usize..(node.first + node.count) as usize]
            .iter()
            .map(|&i| -lums[i as usize].source.height(node.centre))
            .fold(f64::INFINITY, f64::min);
        if r > 0.0 && r.is_finite() {
            out.insert(node.group, (node.centre, r));
        }
    }
    out
}

/// Whether the ball (c, r) lies wholly in the shadow of the ball (o, q) from x: within its cone
/// of sight from x, and no nearer to x than its centre (every segment from x to the first ball
/// then enters the second).
fn ball_in_shadow_of_ball(x: DVec3, c: DVec3, r: f64, o: DVec3, q: f64) -> bool {
    let (dc, dq) = (c - x, o - x);
    let (rho, d) = (dc.length(), dq.length());
    if !(d > q && rho > r && rho - r >= d) {
        return false;
    }
    let gamma = (dc.dot(dq) / (rho * d)).clamp(-1.0, 1.0).acos();
    gamma + (r / rho).asin() <= (q / d).asin() * (1.0 - 1e-12)
}

/// Whether triangle t's bounding box meets the box [lo, hi] (a leaf of the BVH holds several
/// triangles under one box: a wall's may pass the box test where the triangle does not).
#[inline]
fn meets_box(t: &[DVec3; 3], lo: DVec3, hi: DVec3) -> bool {
    (0..3).all(|a| t.iter().any(|p| p[a] >= lo[a]) && t.iter().any(|p| p[a] <= hi[a]))
}

#[cfg(test)]
mod tests;
