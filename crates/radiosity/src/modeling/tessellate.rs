//! Tessellation control shared by every generator: a chordal tolerance (the largest distance
//! between the true curve or surface and its polygons), an angle tolerance (the largest turn
//! between neighbouring segments), or a fixed segment count.
//!
//! Curves are sampled by recursive bisection of their parameter interval (a midpoint and two
//! quarter points are compared with the chord), so samples gather where the curve bends and, the
//! chordal tolerance being absolute, where objects are large. Surfaces are tessellated as
//! *adapted grids*: one list of parameter values per direction, refined until every iso-line
//! meets the tolerance. Every grid line is shared by the cells on both sides, and caps are
//! triangulated on the very vertices of the boundary rows, so each shared edge is discretized
//! once and adaptive tessellation leaves no cracks (a T-junction cannot arise). Rows or columns
//! that collapse to a point (poles, an apex, a profile point on the axis of revolution) become
//! one shared vertex, and periodic directions reuse their first row instead of duplicating a
//! seam.

use super::trimesh::TriMesh;
use glam::DVec3;
use std::collections::HashMap;

/// Default largest turn between neighbouring segments, in degrees.
pub const DEFAULT_ANGLE_DEGREES: f64 = 15.0;
/// Default chordal tolerance as a fraction of the object's size (its bounding diagonal), when
/// neither the object nor `[meshing]` gives one.
pub const DEFAULT_RELATIVE_CHORDAL: f64 = 0.005;
/// Most samples one direction of one generator may take.
pub const MAX_SAMPLES: usize = 1 << 18;

/// How finely a generator is cut, as given by the user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Largest distance from the true surface, in world units; `None`: 0.5% of the object's
    /// size.
    pub chordal: Option<f64>,
    /// Largest turn between neighbouring segments, radians.
    pub angle: f64,
    /// Fixed segment counts: [along the profile (or u, or around), along the path (or v)].
    /// Overrides both tolerances.
    pub segments: Option<[u32; 2]>,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            chordal: None,
            angle: DEFAULT_ANGLE_DEGREES.to_radians(),
            segments: None,
        }
    }
}

/// A tolerance in object units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolved {
    pub chordal: f64,
    pub angle: f64,
    pub segments: Option<[u32; 2]>,
}

impl Tolerance {
    /// In object units, for an object of bounding diagonal `size` (object units) placed with a
    /// transform that scales by at most `world_scale`.
    pub fn resolve(&self, size: f64, world_scale: f64) -> Resolved {
        let chordal = match self.chordal {
            Some(c) => c / world_scale.max(f64::MIN_POSITIVE),
            None => DEFAULT_RELATIVE_CHORDAL * size,
        };
        Resolved {
            chordal: chordal.max(size * 1e-9).max(f64::MIN_POSITIVE),
            angle: self.angle.clamp(1e-4, std::f64::consts::PI),
            segments: self.segments,
        }
    }
}

impl Resolved {
    /// The same tolerance with the chordal part divided by `k` (for a profile that is later
    /// scaled up by `k`).
    pub fn finer(self, k: f64) -> Resolved {
        Resolved {
            chordal: self.chordal / k.max(1.0),
            ..self
        }
    }
}

/// Why tessellation failed.
#[derive(Debug, Clone, PartialEq)]
pub struct TessError {
    pub message: String,
    pub hint: String,
}

impl TessError {
    pub fn new(message: impl Into<String>, hint: impl Into<String>) -> Self {
        TessError {
            message: message.into(),
            hint: hint.into(),
        }
    }
}

fn too_many(max: usize) -> TessError {
    TessError::new(
        format!("the tolerance asks for more than {max} samples in one direction"),
        "raise `tolerance` or `angle_tolerance`, or give `segments`",
    )
}

/// Most points one tessellated grid may have (a parametric surface, a height field, a
/// revolution, an extrusion or a sweep): 8.4 million, about 16 million triangles.
pub const MAX_GRID: usize = 1 << 23;

/// Bytes one grid point comes to by the end of meshing: its position, class and id while the
/// grid is meshed, two triangles and their edges, and the surfaces and elements made of them.
pub const GRID_POINT_BYTES: f64 = 600.0;

/// Refuses, before it is allocated, a grid of `nu` × `nv` points over [`MAX_GRID`] or over the
/// machine's memory ([`crate::budget::Budget::machine`]), with the figure it would need.
pub fn check_grid(nu: usize, nv: usize) -> Result<(), TessError> {
    let points = nu as f64 * nv as f64;
    let bytes = points * GRID_POINT_BYTES;
    let budget = crate::budget::Budget::machine();
    if points <= MAX_GRID as f64 && bytes <= budget.bytes() {
        return Ok(());
    }
    TessError::grid(nu as f64, nv as f64, Some(&budget))
}

impl TessError {
    /// The error of a grid over [`MAX_GRID`] points (`budget`: and over it too).
    fn grid(nu: f64, nv: f64, budget: Option<&crate::budget::Budget>) -> Result<(), TessError> {
        let bytes = nu * nv * GRID_POINT_BYTES;
        let over = match budget {
            Some(b) if bytes > b.bytes() => format!(", over the memory budget of {}", b.limit()),
            _ => String::new(),
        };
        Err(TessError::new(
            format!(
                "the tolerance asks for a grid of {} × {} points (about {}{over}); at most {} points are taken",
                crate::budget::show_count(nu),
                crate::budget::show_count(nv),
                crate::budget::show_bytes(bytes),
                crate::budget::show_count(MAX_GRID as f64)
            ),
            "raise `tolerance` or `angle_tolerance`, or give `segments`",
        ))
    }

    /// The error of an adapted grid that passed [`MAX_GRID`] points while it was refined
    /// (`nu` × `nv` so far).
    pub fn grid_refined(nu: usize, nv: usize) -> TessError {
        TessError::grid(nu as f64, nv as f64, None).unwrap_err()
    }
}

/// Distance from `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).length()
}

/// Turn between the two halves of the span a → m → b, doubled: about the turn between
/// neighbouring segments once the span is one segment.
pub fn span_turn(a: DVec3, m: DVec3, b: DVec3) -> f64 {
    let (d1, d2) = (m - a, b - m);
    let (l1, l2) = (d1.length(), d2.length());
    if l1 <= 1e-300 || l2 <= 1e-300 {
        return 0.0;
    }
    2.0 * (d1.dot(d2) / (l1 * l2)).clamp(-1.0, 1.0).acos()
}

/// Whether the curve `c` over [t0, t1] is farther than the tolerance from its chord or turns
/// more than the angle tolerance.
pub fn span_needs_split(c: &dyn Fn(f64) -> DVec3, t0: f64, t1: f64, tol: &Resolved) -> bool {
    let h = t1 - t0;
    let (p0, p1) = (c(t0), c(t1));
    let pm = c(t0 + 0.5 * h);
    let q1 = c(t0 + 0.25 * h);
    let q3 = c(t0 + 0.75 * h);
    let dev = point_segment_distance(pm, p0, p1)
        .max(point_segment_distance(q1, p0, p1))
        .max(point_segment_distance(q3, p0, p1));
    dev > tol.chordal || span_turn(p0, pm, p1) > tol.angle
}

/// Samples of [first break, last break]: every break, and within each span between breaks
/// `min_per_span` equal intervals refined by bisection while `split(t0, t1)` holds.
pub fn adapt(
    breaks: &[f64],
    min_per_span: usize,
    split: &mut dyn FnMut(f64, f64) -> bool,
) -> Result<Vec<f64>, TessError> {
    adapt_at_most(breaks, min_per_span, MAX_SAMPLES, split)
}

/// [`adapt`] with at most `max` samples (an error past them).
pub fn adapt_at_most(
    breaks: &[f64],
    min_per_span: usize,
    max: usize,
    split: &mut dyn FnMut(f64, f64) -> bool,
) -> Result<Vec<f64>, TessError> {
    let mut out = vec![breaks[0]];
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let n = min_per_span.max(1);
        for k in 0..n {
            let t0 = a + (b - a) * k as f64 / n as f64;
            let t1 = if k + 1 == n {
                b
            } else {
                a + (b - a) * (k + 1) as f64 / n as f64
            };
            // depth-first bisection, left half first, so samples come out in order
            let mut stack = vec![(t0, t1, 0u32)];
            while let Some((s0, s1, depth)) = stack.pop() {
                if depth < 24 && split(s0, s1) {
                    let m = 0.5 * (s0 + s1);
                    stack.push((m, s1, depth + 1));
                    stack.push((s0, m, depth + 1));
                } else {
                    out.push(s1);
                    if out.len() > max {
                        return Err(too_many(max));
                    }
                }
            }
        }
    }
    Ok(out)
}

/// `n` intervals over the breaks, shared out in proportion to the span lengths, at least one
/// per span.
pub fn uniform(breaks: &[f64], n: usize) -> Vec<f64> {
    let total = breaks[breaks.len() - 1] - breaks[0];
    let spans = breaks.len() - 1;
    let mut out = vec![breaks[0]];
    for w in breaks.windows(2) {
        let share = if total > 0.0 {
            (w[1] - w[0]) / total
        } else {
            1.0 / spans as f64
        };
        let k = ((n as f64 * share).round() as usize).max(1);
        for i in 1..=k {
            out.push(w[0] + (w[1] - w[0]) * i as f64 / k as f64);
        }
    }
    out
}

/// A grid of surface points: `nu` columns (u) by `nv` rows (v), row-major (`j * nu + i`). A
/// closed direction holds its distinct lines only (the last line is the first).
#[derive(Debug, Clone)]
pub struct Grid {
    pub points: Vec<DVec3>,
    pub nu: usize,
    pub nv: usize,
    pub closed_u: bool,
    pub closed_v: bool,
}

/// A grid turned into a mesh, with the vertex of every grid point.
#[derive(Debug, Clone)]
pub struct GridMesh {
    pub mesh: TriMesh,
    /// Vertex index of grid point `j * nu + i`.
    pub ids: Vec<u32>,
    pub nu: usize,
    pub nv: usize,
    /// Whether triangles face ∂v × ∂u (true) or ∂u × ∂v (false).
    pub flipped: bool,
}

fn find(parent: &mut [usize], mut k: usize) -> usize {
    while parent[k] != k {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    k
}

impl Grid {
    /// The mesh of the grid: two triangles per cell (split along the shorter diagonal), one per
    /// cell with a collapsed side. Triangles face ∂u × ∂v, or ∂v × ∂u when `flip`.
    pub fn mesh(&self, flip: bool) -> GridMesh {
        let (nu, nv) = (self.nu, self.nv);
        let at = |i: usize, j: usize| self.points[j * nu + i];
        // Step: collapse rows and columns that are one point
        let (lo, hi) = self
            .points
            .iter()
            .fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(l, h), &p| {
                (l.min(p), h.max(p))
            });
        let eps = 1e-9 * (hi - lo).length() + 1e-300;
        let mut parent: Vec<usize> = (0..nu * nv).collect();
        let union = |parent: &mut Vec<usize>, a: usize, b: usize| {
            let (ra, rb) = (find(parent, a), find(parent, b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
            }
        };
        for i in 0..nu {
            if (0..nv).all(|j| (at(i, j) - at(i, 0)).length() <= eps) {
                for j in 1..nv {
                    union(&mut parent, i, j * nu + i);
                }
            }
        }
        for j in 0..nv {
            if (0..nu).all(|i| (at(i, j) - at(0, j)).length() <= eps) {
                for i in 1..nu {
                    union(&mut parent, j * nu, j * nu + i);
                }
            }
        }
        // Step: one vertex per class
        let mut ids = vec![u32::MAX; nu * nv];
        let mut positions = Vec::new();
        for k in 0..nu * nv {
            let r = find(&mut parent, k);
            if ids[r] == u32::MAX {
                ids[r] = positions.len() as u32;
                positions.push(self.points[r]);
            }
            ids[k] = ids[r];
        }
        // Step: cells
        let cu = if self.closed_u { nu } else { nu - 1 };
        let cv = if self.closed_v { nv } else { nv - 1 };
        let mut triangles = Vec::with_capacity(cu * cv * 2);
        for j in 0..cv {
            let j1 = (j + 1) % nv;
            for i in 0..cu {
                let i1 = (i + 1) % nu;
                let mut q = [ids[j * nu + i], ids[j * nu + i1], ids[j1 * nu + i1], ids[j1 * nu + i]];
                if flip {
                    q = [q[0], q[3], q[2], q[1]];
                }
                let mut poly: Vec<u32> = Vec::with_capacity(4);
                for k in 0..4 {
                    if q[k] != q[(k + 1) % 4] {
                        poly.push(q[k]);
                    }
                }
                match poly.len() {
                    3 => triangles.push([poly[0], poly[1], poly[2]]),
                    4 => {
                        let p = |k: usize| positions[poly[k] as usize];
                        if (p(0) - p(2)).length_squared() <= (p(1) - p(3)).length_squared() {
                            triangles.push([poly[0], poly[1], poly[2]]);
                            triangles.push([poly[0], poly[2], poly[3]]);
                        } else {
                            triangles.push([poly[0], poly[1], poly[3]]);
                            triangles.push([poly[1], poly[2], poly[3]]);
                        }
                    }
                    _ => {}
                }
            }
        }
        GridMesh {
            mesh: TriMesh::new(positions, triangles),
            ids,
            nu,
            nv,
            flipped: flip,
        }
    }
}

impl GridMesh {
    /// The vertices of row `j` in the order that a cap closing that end must run (its
    /// triangles then face away from the grid's interior, consistently with the cells).
    pub fn cap_ring(&self, j: usize) -> Vec<u32> {
        let mut ring: Vec<u32> = (0..self.nu).map(|i| self.ids[j * self.nu + i]).collect();
        // the cells run row 0 forward (u increasing) unless flipped; a cap runs it backward
        let forward = (j == 0) == self.flipped;
        if !forward {
            ring.reverse();
        }
        ring
    }

    /// Closes the end at row `j` with a planar cap triangulated on the row's own vertices.
    pub fn add_cap(&mut self, j: usize) {
        let ring = self.cap_ring(j);
        add_cap(&mut self.mesh, &ring);
    }
}

/// Triangulates the (nearly planar) polygon of mesh vertices `ring` and adds it with triangles
/// running in the ring's order. Ear clipping (earcutr) runs on the ring without its collinear
/// vertices; those are then put back on the edges they lie on (a fan from the opposite corner,
/// or from a new centre vertex when a triangle has them on several edges), so the cap uses every
/// boundary vertex and makes no sliver.
pub fn add_cap(mesh: &mut TriMesh, ring: &[u32]) {
    let mut r: Vec<u32> = Vec::with_capacity(ring.len());
    for &k in ring {
        if r.last() != Some(&k) {
            r.push(k);
        }
    }
    while r.len() > 1 && r.first() == r.last() {
        r.pop();
    }
    if r.len() < 3 {
        return;
    }
    let pos = |k: u32| mesh.positions[k as usize];
    let pts: Vec<DVec3> = r.iter().map(|&k| pos(k)).collect();
    let mut n = DVec3::ZERO;
    for k in 0..pts.len() {
        n += pts[k].cross(pts[(k + 1) % pts.len()]);
    }
    if n.length_squared() <= 0.0 {
        return;
    }
    let n = n.normalize();
    let size = diagonal(&pts);
    // Step: drop collinear vertices, remembering which edge of the simplified ring holds them
    let len = r.len();
    let collinear = |k: usize| {
        let (a, b, c) = (pts[(k + len - 1) % len], pts[k], pts[(k + 1) % len]);
        (b - a).cross(c - b).length() <= 1e-12 * size * size && (b - a).dot(c - b) > 0.0
    };
    let kept: Vec<usize> = (0..len).filter(|&k| !collinear(k)).collect();
    if kept.len() < 3 {
        return;
    }
    // between[i]: the dropped vertices from kept[i] to kept[i + 1], in ring order
    let mut between: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for (i, &k) in kept.iter().enumerate() {
        let next = kept[(i + 1) % kept.len()];
        let mut mids = Vec::new();
        let mut j = (k + 1) % len;
        while j != next {
            mids.push(r[j]);
            j = (j + 1) % len;
        }
        if !mids.is_empty() {
            between.insert((r[k], r[next]), mids);
        }
    }
    // Step: ear clipping in the cap's plane
    let e1 = n.any_orthonormal_vector();
    let e2 = n.cross(e1);
    let flat: Vec<f64> = kept.iter().flat_map(|&k| [pts[k].dot(e1), pts[k].dot(e2)]).collect();
    let Ok(idx) = earcutr::earcut(&flat, &[], 2) else {
        return;
    };
    let mut new_triangles: Vec<[u32; 3]> = Vec::new();
    let mut new_positions: Vec<DVec3> = Vec::new();
    let first_new = mesh.positions.len() as u32;
    for t in idx.chunks_exact(3) {
        let mut tri = [r[kept[t[0]]], r[kept[t[1]]], r[kept[t[2]]]];
        let (pa, pb, pc) = (pos(tri[0]), pos(tri[1]), pos(tri[2]));
        if (pb - pa).cross(pc - pa).dot(n) < 0.0 {
            tri.swap(1, 2);
        }
        // Step: put the collinear vertices back on their edges
        let mut boundary: Vec<u32> = Vec::new();
        let mut split_edges = 0;
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            boundary.push(a);
            if let Some(m) = between.get(&(a, b)) {
                boundary.extend_from_slice(m);
                split_edges += 1;
            }
        }
        match split_edges {
            0 => new_triangles.push(tri),
            1 => {
                // rotate so the split edge comes first, then fan from the opposite corner
                let k = (0..3)
                    .find(|&k| between.contains_key(&(tri[k], tri[(k + 1) % 3])))
                    .unwrap_or(0);
                let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
                let mut chain = vec![a];
                chain.extend_from_slice(&between[&(a, b)]);
                chain.push(b);
                for w in chain.windows(2) {
                    new_triangles.push([w[0], w[1], c]);
                }
            }
            _ => {
                let centre = (pa + pb + pc) / 3.0;
                let ci = first_new + new_positions.len() as u32;
                new_positions.push(centre);
                for k in 0..boundary.len() {
                    new_triangles.push([boundary[k], boundary[(k + 1) % boundary.len()], ci]);
                }
            }
        }
    }
    mesh.positions.extend(new_positions);
    mesh.triangles.extend(new_triangles);
}

/// Makes a closed mesh face outward (positive volume); leaves open meshes as they are.
pub fn orient_outward(mesh: &mut TriMesh) {
    if mesh.check_closed().is_ok() && mesh.volume() < 0.0 {
        mesh.flip();
    }
}

/// Diagonal of the bounding box of `points`.
pub fn diagonal(points: &[DVec3]) -> f64 {
    let Some(&first) = points.first() else {
        return 0.0;
    };
    let (lo, hi) = points.iter().fold((first, first), |(l, h), &p| (l.min(p), h.max(p)));
    (hi - lo).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_follows_curvature() {
        let tol = Resolved {
            chordal: 1e-3,
            angle: 1.0,
            segments: None,
        };
        let c = |t: f64| DVec3::new(t, (10.0 * t).max(0.0).powi(2) * 0.01, 0.0);
        let s = adapt(&[-1.0, 1.0], 2, &mut |a, b| span_needs_split(&c, a, b, &tol)).unwrap();
        // the straight half needs no samples beyond its initial interval; the bent half many
        assert_eq!(s.iter().filter(|&&t| t < 0.0).count(), 1);
        assert!(s.iter().filter(|&&t| t > 0.0).count() > 8);
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn grid_collapses_and_wraps() {
        // a cone: 8 columns around (closed), 2 rows, the top row one point
        let nu = 8;
        let mut points = Vec::new();
        for j in 0..2 {
            for i in 0..nu {
                let a = i as f64 / nu as f64 * std::f64::consts::TAU;
                points.push(if j == 0 {
                    DVec3::new(a.cos(), a.sin(), 0.0)
                } else {
                    DVec3::Z
                });
            }
        }
        let g = Grid {
            points,
            nu,
            nv: 2,
            closed_u: true,
            closed_v: false,
        };
        let mut gm = g.mesh(false);
        assert_eq!(gm.mesh.positions.len(), 9);
        assert_eq!(gm.mesh.triangles.len(), 8);
        gm.add_cap(0);
        assert_eq!(gm.mesh.check_closed(), Ok(()));
        assert!(
            gm.mesh.volume() > 0.0,
            "cells face ∂u × ∂v (outward here) and the cap agrees"
        );
        assert_eq!(gm.mesh.euler_characteristic(), 2);
    }
}
