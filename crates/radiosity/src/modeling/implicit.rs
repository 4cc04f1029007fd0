//! Implicit surfaces f(x, y, z) = 0 meshed by marching cubes.
//!
//! Lorensen & Cline, "Marching cubes: a high resolution 3D surface construction algorithm",
//! SIGGRAPH 1987, with the face ambiguity resolved as in Nielsen & Hamann, "The asymptotic
//! decider" (1991) only in its consistency requirement: every ambiguous face (two diagonal
//! corners inside) is resolved the same way — the inside corners separated — in both cubes that
//! share it, so the surface has no cracks and every edge is shared by exactly two triangles.
//!
//! Departures from the paper:
//! - The 256-case table is not the usual hand-made one (whose complementary cases resolve an
//!   ambiguous face one way in one cube and the other way in its neighbour, which leaves holes).
//!   It is derived once at start-up from that single face rule: per face, segments between its
//!   sign-changing edges; the segments joined into loops; each loop oriented so that its normal
//!   points from inside (f < 0) to outside; each loop fanned into triangles from a corner chosen
//!   so that no fan diagonal joins two points of one ambiguous face (which the neighbouring cube
//!   could also use, making an edge of four triangles).
//! - Crossing points are linear interpolation along the edge, kept at least 0.1% of the edge
//!   from either end, so that a sample exactly on the surface never gives coincident vertices or
//!   zero-area triangles.
//! - Samples on the faces of the bounding box are made non-negative (|f|): a surface that leaves
//!   the box is capped about half a cell inside it, so the mesh is always closed.
//! - The grid is cut into slabs of 16 cell layers, meshed in parallel (rayon); each slab samples
//!   its own layers, and the crossing points on the layer shared by two slabs, which both compute
//!   identically, are kept once. The slabs do not depend on the thread count, so neither does
//!   the mesh: it is the same, vertex for vertex, on any number of threads.
//! - Signs are packed 64 to a word, so sign-changing edges and the cells that are neither all
//!   inside nor all outside are found a word at a time; the cost is the crossings plus n³/64.
//! - A tolerance is met by refining the grid until the first-order distance |f| / |∇f| of every
//!   triangle centroid from the surface is within it ([`mesh_to_detail`]).

use super::trimesh::TriMesh;
use glam::DVec3;
use rayon::prelude::*;
use std::sync::OnceLock;

/// Cell layers per slab: the unit of parallel work (fixed, so results do not depend on threads).
const SLAB: usize = 16;
/// Crossing points stay this fraction of an edge away from its ends.
const END_GAP: f64 = 1e-3;
/// Largest grid (cells along the longest side) of a scene's `resolution`, and the most that a
/// scene's `tolerance` may refine to.
pub const MAX_RESOLUTION: u32 = 1024;

// ---------------------------------------------------------------------------------------------
// Built-in fields

/// One built-in primitive, as a signed distance (negative inside).
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// |p − center| − radius.
    Sphere { center: DVec3, radius: f64 },
    /// A ring of `major` radius about `axis` (unit) through `center`, its tube of `minor` radius.
    Torus {
        center: DVec3,
        axis: DVec3,
        major: f64,
        minor: f64,
    },
}

impl Primitive {
    /// Signed distance from `p`.
    #[inline]
    pub fn distance(&self, p: DVec3) -> f64 {
        match *self {
            Primitive::Sphere { center, radius } => (p - center).length() - radius,
            Primitive::Torus {
                center,
                axis,
                major,
                minor,
            } => {
                let d = p - center;
                let along = d.dot(axis);
                let radial = (d - along * axis).length();
                (radial - major).hypot(along) - minor
            }
        }
    }

    /// Axis-aligned bounds of the solid.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        match *self {
            Primitive::Sphere { center, radius } => (center - DVec3::splat(radius), center + DVec3::splat(radius)),
            Primitive::Torus {
                center,
                axis,
                major,
                minor,
            } => {
                // the ring's extent along each world axis, plus the tube
                let ring = DVec3::new(
                    (1.0 - axis.x * axis.x).max(0.0).sqrt(),
                    (1.0 - axis.y * axis.y).max(0.0).sqrt(),
                    (1.0 - axis.z * axis.z).max(0.0).sqrt(),
                ) * major
                    + DVec3::splat(minor);
                (center - ring, center + ring)
            }
        }
    }
}

/// A built-in implicit solid: f < 0 inside, f > 0 outside.
#[derive(Debug, Clone, PartialEq)]
pub enum Field {
    /// One primitive.
    Primitive(Primitive),
    /// Smooth union of signed distances: the polynomial smooth minimum (Quílez) of blend radius
    /// `radius`, folded over the parts in order; exactly the union where parts are farther apart
    /// than `radius`.
    Blend { parts: Vec<Primitive>, radius: f64 },
    /// Metaballs (Wyvill, McPheeters & Wyvill 1986, "Data structure for soft objects"): each part
    /// contributes (1 − (d/R)²)³ within an influence radius R of twice its size (d: distance
    /// from a sphere's centre or a torus's core circle; size: the radius or the tube's radius);
    /// the surface is where the sum equals [`METABALL_THRESHOLD`] = (3/4)³, so that an isolated
    /// part keeps its own size and parts closer than about twice their size flow together.
    Metaballs { parts: Vec<Primitive> },
    /// A user expression f(x, y, z), negative inside; where it is undefined (NaN), outside.
    Expression(Box<crate::modeling::expr::Expr>),
}

/// The metaball field's iso-value: a part's contribution at half its influence radius.
pub const METABALL_THRESHOLD: f64 = 0.421875;

/// Polynomial smooth minimum of `a` and `b` with blend radius `k` (Quílez 2013).
#[inline]
pub fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

impl Field {
    /// The field's value at `p`.
    #[inline]
    pub fn value(&self, p: DVec3) -> f64 {
        match self {
            Field::Primitive(s) => s.distance(p),
            Field::Expression(e) => {
                let v = e.eval(&[p.x, p.y, p.z]);
                if v.is_nan() {
                    1.0
                } else {
                    v
                }
            }
            Field::Blend { parts, radius } => {
                let mut d = f64::INFINITY;
                for (i, s) in parts.iter().enumerate() {
                    let di = s.distance(p);
                    d = if i == 0 { di } else { smooth_min(d, di, *radius) };
                }
                d
            }
            Field::Metaballs { parts } => {
                let mut sum = 0.0;
                for s in parts {
                    let size = match *s {
                        Primitive::Sphere { radius, .. } => radius,
                        Primitive::Torus { minor, .. } => minor,
                    };
                    let q = (s.distance(p) + size) / (2.0 * size);
                    if q < 1.0 {
                        let w = 1.0 - q * q;
                        sum += w * w * w;
                    }
                }
                METABALL_THRESHOLD - sum
            }
        }
    }

    /// Axis-aligned bounds that contain the solid (an expression has none of its own: the unit
    /// cube about the origin; the scene loader requires `bounds` for it).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let union = |parts: &[Primitive], grow: f64| {
            parts
                .iter()
                .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), s| {
                    let (a, b) = s.bounds();
                    (lo.min(a - DVec3::splat(grow)), hi.max(b + DVec3::splat(grow)))
                })
        };
        match self {
            Field::Primitive(s) => s.bounds(),
            Field::Expression(_) => (DVec3::splat(-1.0), DVec3::splat(1.0)),
            // the smooth minimum lowers the field by at most k/4
            Field::Blend { parts, radius } => union(parts, radius * 0.25),
            // nothing lies beyond the parts' influence radii (twice their size)
            Field::Metaballs { parts } => parts
                .iter()
                .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), s| {
                    let (a, b) = s.bounds();
                    let size = match *s {
                        Primitive::Sphere { radius, .. } => radius,
                        Primitive::Torus { minor, .. } => minor,
                    };
                    (lo.min(a - DVec3::splat(size)), hi.max(b + DVec3::splat(size)))
                }),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sampling density

/// How finely a field is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Detail {
    /// Cells along the longest side of the box (at least 2); the others get as many cells of
    /// about the same size.
    Resolution(u32),
    /// Largest distance of the mesh from the surface, measured at triangle centroids as
    /// |f| / |∇f|: the grid is refined until it holds.
    Tolerance(f64),
}

/// A regular grid of sample points over a box: `cells[a]` cells along axis a.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub origin: DVec3,
    pub spacing: DVec3,
    pub cells: [usize; 3],
}

impl Grid {
    /// A grid over the box with `resolution` cells along its longest side and cells as close
    /// to cubes as the box allows.
    pub fn over(lo: DVec3, hi: DVec3, resolution: u32) -> Grid {
        let extent = hi - lo;
        let h = extent.max_element() / f64::from(resolution.max(1));
        let cells = [0, 1, 2].map(|a| ((extent[a] / h).round() as usize).max(1));
        Grid {
            origin: lo,
            spacing: DVec3::new(
                extent.x / cells[0] as f64,
                extent.y / cells[1] as f64,
                extent.z / cells[2] as f64,
            ),
            cells,
        }
    }

    /// The sample point (i, j, k).
    #[inline]
    pub fn point(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + DVec3::new(i as f64, j as f64, k as f64) * self.spacing
    }

    /// Sample points per layer (constant k).
    fn layer_len(&self) -> usize {
        (self.cells[0] + 1) * (self.cells[1] + 1)
    }
}

// ---------------------------------------------------------------------------------------------
// Public entry points

/// Meshes the zero set of `f` over the box `lo`–`hi` on a grid of `resolution` cells along its
/// longest side. The mesh is closed and its triangles face outward (toward f > 0); where the
/// surface leaves the box it is capped just inside the box.
///
/// ```
/// use glam::DVec3;
/// let f = |p: DVec3| p.length() - 1.0;
/// let m = radiosity::modeling::implicit::mesh_function(&f, DVec3::splat(-1.2), DVec3::splat(1.2), 48);
/// assert!(m.check_closed().is_ok());
/// assert!((m.volume() - 4.0 / 3.0 * std::f64::consts::PI).abs() < 0.02);
/// ```
pub fn mesh_function(f: &(dyn Fn(DVec3) -> f64 + Sync), lo: DVec3, hi: DVec3, resolution: u32) -> TriMesh {
    let grid = Grid::over(lo, hi, resolution);
    march(&grid, &|k, out: &mut [f64]| sample_layer(&grid, f, k, out))
}

/// Meshes `f` over the box to a [`Detail`]: a fixed resolution, or a tolerance reached by
/// refining the grid (at most `max_resolution` cells along the longest side; scenes use
/// [`MAX_RESOLUTION`]). Returns the mesh and the resolution used; `Err` gives the distance
/// reached at the largest resolution when a tolerance could not be met.
pub fn mesh_to_detail(
    f: &(dyn Fn(DVec3) -> f64 + Sync),
    lo: DVec3,
    hi: DVec3,
    detail: Detail,
    max_resolution: u32,
) -> Result<(TriMesh, u32), (f64, u32)> {
    let tolerance = match detail {
        Detail::Resolution(n) => return Ok((mesh_function(f, lo, hi, n), n)),
        Detail::Tolerance(t) => t,
    };
    // Step: mesh coarse, measure, refine by the O(h²) error model until the tolerance holds
    let mut n: u32 = 24.min(max_resolution);
    loop {
        let mesh = mesh_function(f, lo, hi, n);
        let grid = Grid::over(lo, hi, n);
        let err = surface_distance(f, &mesh, &grid);
        if err <= tolerance {
            return Ok((mesh, n));
        }
        if n >= max_resolution {
            return Err((err, n));
        }
        let factor = (1.15 * (err / tolerance).sqrt()).clamp(1.25, 4.0);
        n = ((f64::from(n) * factor).ceil() as u32).min(max_resolution);
    }
}

/// Largest first-order distance |f| / |∇f| of triangle centroids from the surface, skipping
/// triangles within a cell of the box (the caps of a clipped surface).
pub fn surface_distance(f: &(dyn Fn(DVec3) -> f64 + Sync), mesh: &TriMesh, grid: &Grid) -> f64 {
    let lo = grid.origin + grid.spacing * 1.01;
    let hi = grid.point(grid.cells[0], grid.cells[1], grid.cells[2]) - grid.spacing * 1.01;
    let step = grid.spacing.min_element() * 1e-4;
    (0..mesh.triangles.len())
        .into_par_iter()
        .map(|t| {
            let c = mesh.corners(t);
            if c.iter().any(|p| p.cmplt(lo).any() || p.cmpgt(hi).any()) {
                return 0.0;
            }
            let m = (c[0] + c[1] + c[2]) / 3.0;
            let g = DVec3::new(
                f(m + DVec3::X * step) - f(m - DVec3::X * step),
                f(m + DVec3::Y * step) - f(m - DVec3::Y * step),
                f(m + DVec3::Z * step) - f(m - DVec3::Z * step),
            ) / (2.0 * step);
            let gl = g.length();
            if gl > 0.0 {
                f(m).abs() / gl
            } else {
                0.0
            }
        })
        .reduce(|| 0.0, f64::max)
}

/// Meshes a sampled grid: `values[i + (nx + 1)·(j + (ny + 1)·k)]` is the field at point
/// (i, j, k) of `grid`. The box faces are not forced outside: give a grid whose faces are
/// outside (f ≥ 0) for a closed mesh.
///
/// # Panics
/// When `values` does not hold one value per grid point.
pub fn mesh_samples(grid: &Grid, values: &[f64]) -> TriMesh {
    let n = grid.layer_len();
    assert_eq!(values.len(), n * (grid.cells[2] + 1), "one value per grid point");
    march(grid, &|k, out: &mut [f64]| {
        out.copy_from_slice(&values[k * n..(k + 1) * n])
    })
}

/// Samples layer `k` of `f`, with the box faces made non-negative.
fn sample_layer(grid: &Grid, f: &(dyn Fn(DVec3) -> f64 + Sync), k: usize, out: &mut [f64]) {
    let [nx, ny, nz] = grid.cells;
    let face_k = k == 0 || k == nz;
    for j in 0..=ny {
        let face_j = face_k || j == 0 || j == ny;
        for i in 0..=nx {
            let mut v = f(grid.point(i, j, k));
            if v.is_nan() {
                v = f64::INFINITY;
            }
            if face_j || i == 0 || i == nx {
                v = v.abs();
            }
            out[i + j * (nx + 1)] = v;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The case table

/// Corner c of a cell is at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
fn corner_offset(c: usize) -> [usize; 3] {
    [c & 1, (c >> 1) & 1, (c >> 2) & 1]
}

/// Cell edges 0–3 run along x (at dy + 2 dz), 4–7 along y (dx + 2 dz), 8–11 along z (dx + 2 dy).
fn edge_of(a: usize, b: usize) -> usize {
    let lo = a.min(b);
    let [dx, dy, dz] = corner_offset(lo);
    match a ^ b {
        1 => dy + 2 * dz,
        2 => 4 + dx + 2 * dz,
        4 => 8 + dx + 2 * dy,
        _ => unreachable!("corners {a} and {b} are not neighbours"),
    }
}

/// The two corners of edge e (the lower first).
fn edge_corners(e: usize) -> (usize, usize) {
    let (axis, a, b) = (e / 4, e & 1, (e >> 1) & 1);
    let lo = match axis {
        0 => 2 * a + 4 * b,
        1 => a + 4 * b,
        _ => a + 2 * b,
    };
    (lo, lo | (1 << axis))
}

/// The faces of a cell as corner cycles.
const FACES: [[usize; 4]; 6] = [
    [0, 2, 6, 4],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [0, 1, 3, 2],
    [4, 5, 7, 6],
];

/// Triangles (as cell-edge triples) of every case, flattened: case c owns
/// `tris[start[c]..start[c + 1]]`.
pub(crate) struct CaseTable {
    start: [u16; 257],
    tris: Vec<[u8; 3]>,
}

fn case_table() -> &'static CaseTable {
    static TABLE: OnceLock<CaseTable> = OnceLock::new();
    TABLE.get_or_init(build_case_table)
}

/// The triangles of one case (bit c set: corner c inside).
#[cfg(test)]
pub(crate) fn case_triangles(case: usize) -> Vec<[u8; 3]> {
    let t = case_table();
    t.tris[t.start[case] as usize..t.start[case + 1] as usize].to_vec()
}

fn build_case_table() -> CaseTable {
    let mut start = [0u16; 257];
    let mut tris = Vec::new();
    for case in 0..256 {
        start[case] = tris.len() as u16;
        tris.extend(case_loops_triangulated(case));
    }
    start[256] = tris.len() as u16;
    CaseTable { start, tris }
}

fn case_loops_triangulated(case: usize) -> Vec<[u8; 3]> {
    let inside = |c: usize| (case >> c) & 1 == 1;
    let pos = |c: usize| {
        let [x, y, z] = corner_offset(c);
        DVec3::new(x as f64, y as f64, z as f64)
    };

    // Step: per face, segments between sign-changing edges (ambiguous faces: around each
    // inside corner), and the faces where that is ambiguous
    let mut adjacent: [Vec<usize>; 12] = Default::default();
    let mut ambiguous_faces: Vec<[usize; 4]> = Vec::new();
    for face in FACES {
        let edges: [usize; 4] = [0, 1, 2, 3].map(|m| edge_of(face[m], face[(m + 1) % 4]));
        let crossing: Vec<usize> = (0..4)
            .filter(|&m| inside(face[m]) != inside(face[(m + 1) % 4]))
            .collect();
        let mut link = |a: usize, b: usize| {
            adjacent[a].push(b);
            adjacent[b].push(a);
        };
        match crossing.len() {
            0 => {}
            2 => link(edges[crossing[0]], edges[crossing[1]]),
            4 => {
                ambiguous_faces.push(edges);
                for m in 0..4 {
                    if inside(face[m]) {
                        link(edges[(m + 3) % 4], edges[m]);
                    }
                }
            }
            _ => unreachable!("a face has an even number of sign changes"),
        }
    }

    // Step: join segments into loops
    let mut seen = [false; 12];
    let mut out = Vec::new();
    for first in 0..12 {
        if seen[first] || adjacent[first].is_empty() {
            continue;
        }
        let mut lp = vec![first];
        seen[first] = true;
        let (mut prev, mut cur) = (first, adjacent[first][0]);
        while cur != first {
            lp.push(cur);
            seen[cur] = true;
            let next = if adjacent[cur][0] != prev {
                adjacent[cur][0]
            } else {
                adjacent[cur][1]
            };
            prev = cur;
            cur = next;
        }

        // Step: orient the loop so that its normal points from inside to outside
        let mid = |e: usize| {
            let (a, b) = edge_corners(e);
            (pos(a) + pos(b)) * 0.5
        };
        let mut normal = DVec3::ZERO;
        for k in 0..lp.len() {
            normal += mid(lp[k]).cross(mid(lp[(k + 1) % lp.len()]));
        }
        let outward: f64 = lp
            .iter()
            .map(|&e| {
                let (a, b) = edge_corners(e);
                let (i, o) = if inside(a) { (a, b) } else { (b, a) };
                normal.dot(pos(o) - pos(i))
            })
            .sum();
        if outward < 0.0 {
            lp.reverse();
        }

        // Step: fan from a corner whose diagonals avoid the ambiguous faces
        let on_one_ambiguous_face =
            |a: usize, b: usize| ambiguous_faces.iter().any(|f| f.contains(&a) && f.contains(&b));
        let m = lp.len();
        let apex = (0..m)
            .find(|&s| (2..m - 1).all(|i| !on_one_ambiguous_face(lp[s], lp[(s + i) % m])))
            .expect("every loop has a fan apex that avoids ambiguous faces");
        for i in 1..m - 1 {
            out.push([lp[apex] as u8, lp[(apex + i) % m] as u8, lp[(apex + i + 1) % m] as u8]);
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Marching

/// One slab's output: vertices in creation order, triangles in local indices, and how many
/// vertices of its last block (the crossings on its top layer) the next slab also makes.
struct SlabMesh {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    top_block: usize,
}

/// Marches every slab of the grid in parallel and joins the slabs.
fn march(grid: &Grid, sample: &(dyn Fn(usize, &mut [f64]) + Sync)) -> TriMesh {
    let nz = grid.cells[2];
    let slabs: Vec<SlabMesh> = (0..nz.div_ceil(SLAB))
        .into_par_iter()
        .map(|s| march_slab(grid, sample, s * SLAB, ((s + 1) * SLAB).min(nz)))
        .collect();

    // Step: offsets — each slab but the last drops its top block (the next slab's first block)
    let mut offsets = Vec::with_capacity(slabs.len() + 1);
    let mut total = 0usize;
    for (s, slab) in slabs.iter().enumerate() {
        offsets.push(total);
        let kept = if s + 1 < slabs.len() {
            slab.positions.len() - slab.top_block
        } else {
            slab.positions.len()
        };
        total += kept;
    }
    offsets.push(total);
    let mut positions = Vec::with_capacity(total);
    for (s, slab) in slabs.iter().enumerate() {
        positions.extend_from_slice(&slab.positions[..offsets[s + 1] - offsets[s]]);
    }

    // Step: triangles in global indices
    let last = slabs.len().saturating_sub(1);
    let triangles: Vec<[u32; 3]> = slabs
        .par_iter()
        .enumerate()
        .flat_map_iter(|(s, slab)| {
            let own = if s < last {
                slab.positions.len() - slab.top_block
            } else {
                usize::MAX
            };
            let (here, next) = (offsets[s], offsets[s + 1]);
            slab.triangles.iter().map(move |t| {
                t.map(|v| {
                    let v = v as usize;
                    (if v < own { here + v } else { next + (v - own) }) as u32
                })
            })
        })
        .collect();
    TriMesh::new(positions, triangles)
}

/// Crossing point between samples `a` (value fa) and `b` (value fb) of opposite signs.
#[inline]
fn crossing(a: DVec3, b: DVec3, fa: f64, fb: f64) -> DVec3 {
    let t = fa / (fa - fb);
    let t = if t.is_finite() {
        t.clamp(END_GAP, 1.0 - END_GAP)
    } else {
        0.5
    };
    a + (b - a) * t
}

/// Sign bits of one layer: bit i of row j (word `j * words + i / 64`) is set where f < 0.
struct Signs {
    words: usize,
    bits: Vec<u64>,
}

impl Signs {
    fn new(grid: &Grid) -> Signs {
        let words = (grid.cells[0] + 1).div_ceil(64);
        Signs {
            words,
            bits: vec![0; words * (grid.cells[1] + 1)],
        }
    }

    fn set(&mut self, values: &[f64], px: usize) {
        self.bits.fill(0);
        for (j, row) in values.chunks_exact(px).enumerate() {
            let out = &mut self.bits[j * self.words..(j + 1) * self.words];
            for (w, chunk) in row.chunks(64).enumerate() {
                let mut word = 0u64;
                for (b, v) in chunk.iter().enumerate() {
                    word |= u64::from(*v < 0.0) << b;
                }
                out[w] = word;
            }
        }
    }

    #[inline]
    fn row(&self, j: usize) -> &[u64] {
        &self.bits[j * self.words..(j + 1) * self.words]
    }
}

/// Word `w` of `row` shifted down by one bit (bit i holds bit i + 1).
#[inline]
fn next_bit(row: &[u64], w: usize) -> u64 {
    (row[w] >> 1) | row.get(w + 1).map_or(0, |x| x << 63)
}

/// Calls `f(i)` for every set bit i of `words`, below `limit`, in increasing order.
#[inline]
fn for_bits(words: impl Iterator<Item = u64>, limit: usize, mut f: impl FnMut(usize)) {
    for (w, mut word) in words.enumerate() {
        while word != 0 {
            let i = w * 64 + word.trailing_zeros() as usize;
            if i >= limit {
                return;
            }
            f(i);
            word &= word - 1;
        }
    }
}

/// Marches cell layers `k0..k1`.
fn march_slab(grid: &Grid, sample: &(dyn Fn(usize, &mut [f64]) + Sync), k0: usize, k1: usize) -> SlabMesh {
    let [nx, ny, _] = grid.cells;
    let (px, n) = (nx + 1, grid.layer_len());
    let table = case_table();
    let mut positions: Vec<DVec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // values and sign bits of the lower and upper layers
    let mut lower = vec![0.0; n];
    let mut upper = vec![0.0; n];
    let mut lower_signs = Signs::new(grid);
    let mut upper_signs = Signs::new(grid);
    // crossing-vertex ids (written only where an edge crosses, and read only there): x and y
    // edges of the lower and upper layers, z edges between them
    let mut ex = [vec![0u32; nx * (ny + 1)], vec![0u32; nx * (ny + 1)]];
    let mut ey = [vec![0u32; px * ny], vec![0u32; px * ny]];
    let mut ez = vec![0u32; n];
    let mut top_block = 0;

    // crossings on the x and y edges of a layer, in raster order
    let layer_edges =
        |values: &[f64], signs: &Signs, k: usize, ex: &mut [u32], ey: &mut [u32], positions: &mut Vec<DVec3>| {
            let start = positions.len();
            for j in 0..=ny {
                let row = signs.row(j);
                for_bits((0..signs.words).map(|w| row[w] ^ next_bit(row, w)), nx, |i| {
                    let (a, b) = (values[i + j * px], values[i + 1 + j * px]);
                    positions.push(crossing(grid.point(i, j, k), grid.point(i + 1, j, k), a, b));
                    ex[i + j * nx] = (positions.len() - 1) as u32;
                });
                if j < ny {
                    let up = signs.row(j + 1);
                    for_bits((0..signs.words).map(|w| row[w] ^ up[w]), px, |i| {
                        let (a, b) = (values[i + j * px], values[i + (j + 1) * px]);
                        positions.push(crossing(grid.point(i, j, k), grid.point(i, j + 1, k), a, b));
                        ey[i + j * px] = (positions.len() - 1) as u32;
                    });
                }
            }
            positions.len() - start
        };

    sample(k0, &mut lower);
    lower_signs.set(&lower, px);
    layer_edges(&lower, &lower_signs, k0, &mut ex[0], &mut ey[0], &mut positions);
    for k in k0..k1 {
        let (bot, top) = ((k - k0) % 2, (k - k0 + 1) % 2);
        sample(k + 1, &mut upper);
        upper_signs.set(&upper, px);

        // Step: z edges between the layers, then the upper layer's x and y edges
        for j in 0..=ny {
            let (lo, up) = (lower_signs.row(j), upper_signs.row(j));
            for_bits((0..lower_signs.words).map(|w| lo[w] ^ up[w]), px, |i| {
                let v = i + j * px;
                positions.push(crossing(
                    grid.point(i, j, k),
                    grid.point(i, j, k + 1),
                    lower[v],
                    upper[v],
                ));
                ez[v] = (positions.len() - 1) as u32;
            });
        }
        {
            let [ex0, ex1] = &mut ex;
            let [ey0, ey1] = &mut ey;
            let (ex_top, ey_top) = if top == 1 { (ex1, ey1) } else { (ex0, ey0) };
            top_block = layer_edges(&upper, &upper_signs, k + 1, ex_top, ey_top, &mut positions);
        }

        // Step: the cells of this layer whose corners are not all on one side
        for j in 0..ny {
            let rows = [
                lower_signs.row(j),
                lower_signs.row(j + 1),
                upper_signs.row(j),
                upper_signs.row(j + 1),
            ];
            let active = (0..lower_signs.words).map(|w| {
                let (mut all, mut any) = (u64::MAX, 0u64);
                for r in rows {
                    let (a, b) = (r[w], next_bit(r, w));
                    all &= a & b;
                    any |= a | b;
                }
                any & !all
            });
            for_bits(active, nx, |i| {
                let bit = |r: &[u64], i: usize| ((r[i / 64] >> (i % 64)) & 1) as usize;
                let case = bit(rows[0], i)
                    | bit(rows[0], i + 1) << 1
                    | bit(rows[1], i) << 2
                    | bit(rows[1], i + 1) << 3
                    | bit(rows[2], i) << 4
                    | bit(rows[2], i + 1) << 5
                    | bit(rows[3], i) << 6
                    | bit(rows[3], i + 1) << 7;
                let vertex = |e: u8| -> u32 {
                    let (a, b) = ((e & 1) as usize, ((e >> 1) & 1) as usize);
                    match e / 4 {
                        0 => ex[if b == 0 { bot } else { top }][i + (j + a) * nx],
                        1 => ey[if b == 0 { bot } else { top }][(i + a) + j * px],
                        _ => ez[(i + a) + (j + b) * px],
                    }
                };
                let (s, e) = (table.start[case] as usize, table.start[case + 1] as usize);
                for t in &table.tris[s..e] {
                    triangles.push([vertex(t[0]), vertex(t[1]), vertex(t[2])]);
                }
            });
        }
        std::mem::swap(&mut lower, &mut upper);
        std::mem::swap(&mut lower_signs, &mut upper_signs);
    }
    SlabMesh {
        positions,
        triangles,
        top_block,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_and_corners_agree() {
        for e in 0..12 {
            let (a, b) = edge_corners(e);
            assert_eq!(edge_of(a, b), e);
        }
    }

    #[test]
    fn table_covers_every_case() {
        assert!(case_triangles(0).is_empty() && case_triangles(255).is_empty());
        for case in 1..255 {
            let tris = case_triangles(case);
            assert!(!tris.is_empty(), "case {case}");
            // every triangle uses only sign-changing edges
            for t in tris {
                for e in t {
                    let (a, b) = edge_corners(e as usize);
                    assert_ne!((case >> a) & 1, (case >> b) & 1, "case {case} edge {e}");
                }
            }
        }
        // the largest case has 4 triangles per loop at most: 12 corners is impossible
        let most = (0..256).map(|c| case_triangles(c).len()).max().unwrap();
        assert!(most <= 6, "{most}");
    }

    #[test]
    fn smooth_min_is_min_far_apart() {
        assert_eq!(smooth_min(1.0, 3.0, 0.5), 1.0);
        assert!((smooth_min(1.0, 1.0, 0.4) - 0.9).abs() < 1e-12);
    }

    #[test]
    fn torus_distance() {
        let t = Primitive::Torus {
            center: DVec3::ZERO,
            axis: DVec3::Y,
            major: 2.0,
            minor: 0.5,
        };
        assert!((t.distance(DVec3::new(2.0, 0.0, 0.0)) + 0.5).abs() < 1e-12);
        assert!((t.distance(DVec3::new(0.0, 0.0, 3.0)) - 0.5).abs() < 1e-12);
        assert!((t.distance(DVec3::new(0.0, 1.0, 0.0)) - (5f64.sqrt() - 0.5)).abs() < 1e-12);
        let (lo, hi) = t.bounds();
        assert!((hi - DVec3::new(2.5, 0.5, 2.5)).abs().max_element() < 1e-12);
        assert_eq!(lo, -hi);
    }
}
