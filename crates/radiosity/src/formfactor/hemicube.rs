//! Hemicube form factors: one row F_ij (over all polygons j) of a receiving point i by
//! z-buffered projection onto the five faces of a half cube.
//!
//! # Source
//!
//! Cohen & Greenberg, "The hemi-cube: a radiosity solution for complex environments",
//! *Computer Graphics (SIGGRAPH '85)* 19(3), 1985. A half cube of side 2 is centred on the
//! receiving point, its top face at distance 1 along the normal; every polygon is projected onto
//! the five faces, a z-buffer keeps the nearest polygon per pixel (the "item buffer" holds its
//! id) and the factor of a polygon is the sum of the *delta form factors* of its pixels. With
//! face coordinates (x, y) on the top face z = 1 and (y, z) on a side face x = 1 (pixel area ΔA):
//!
//! * top face:  ΔF = ΔA / (π (x² + y² + 1)²)
//! * side face: ΔF = z ΔA / (π (y² + z² + 1)²)
//!
//! # Departures from the paper
//!
//! * **Exact delta factors.** Instead of the pixel-centre formulas above, the delta factor of a
//!   pixel is the exact factor of the pixel square seen from the centre of the hemicube, by
//!   Lambert's contour integral ([`point_to_polygon`], Baum, Rushmeier & Winget 1989). The five
//!   faces tile the hemisphere, so the exact pixel factors sum to 1 up to rounding; they are then
//!   divided by their (compensated) sum so that the full hemicube sums to 1 to the last bits.
//!   Only a quarter of the top face and half a side face are integrated; the rest is mirrored, so
//!   the tables are exactly symmetric. The centre formulas are [`top_delta_formula`] and
//!   [`side_delta_formula`] (they differ from the exact values by O(ΔA²)).
//! * **Rasterisation.** Polygons are clipped (Sutherland & Hodgman, "Reentrant polygon
//!   clipping", CACM 17(1), 1974) to the near plane of each face and to a guard band twice the
//!   face's extent, projected, snapped to a 1/256-pixel grid and rasterised as triangle fans with
//!   integer edge functions (Pineda, "A parallel algorithm for polygon rasterization", SIGGRAPH
//!   '88) sampled at pixel centres, rows as exact integer spans. Ties (a pixel centre exactly on
//!   an edge) follow a half-open rule equivalent to sampling at the centre displaced by
//!   (−ε, −ε²), a "top-left" rule: the polygons of a watertight mesh cover every pixel centre
//!   exactly once, with no double counting and no holes along shared edges or at shared
//!   vertices. For that, clip points are computed from the two ends of the clipped edge in a
//!   canonical order, so the two polygons of a shared edge clip it to the same point bit for bit.
//!   The hemisphere (z ≥ 0 in the receiver's frame) is the lower edge of the side faces' viewport,
//!   so a polygon crossing the receiver's tangent plane is clipped there, not dropped.
//! * **Exact depth.** The depth of a pixel is the reciprocal 1/w of the distance along the face
//!   axis, evaluated from the polygon's plane equation at the pixel centre (1/w is an affine
//!   function of the face coordinates), not interpolated from the vertices; the nearest polygon
//!   (largest 1/w) wins, the first one drawn on exact ties.
//! * **Back faces** (polygons whose counter-clockwise front faces away from the receiving point)
//!   are drawn, so they hide what is behind them, but receive no factor (one-sided surfaces; see
//!   [`Hemicube::with_back_faces`]). Polygons whose plane contains the receiving point are
//!   edge-on and skipped, as are polygons with no vertex above the receiver's tangent plane.
//! * **Rotation.** [`Hemicube::render_rotated`] turns the hemicube about the normal by a given
//!   angle; a random angle per receiver turns the aliasing of the pixel grid into noise (a
//!   remedy discussed in Cohen & Wallace, *Radiosity and Realistic Image Synthesis*, 1993).
//! * **Culling and scratch.** Each polygon is culled per face by the outcodes of its vertices
//!   against the face's viewing pyramid before any clipping; all buffers live in a
//!   [`HemicubeScratch`] the caller reuses, so a render allocates nothing once warm. The z- and
//!   item buffers are those of one face at a time and are reset only over the rectangle that
//!   was drawn.

use crate::formfactor::analytic::point_to_polygon;
use crate::geometry::polygon::plane_basis;
use glam::DVec3;
use std::f64::consts::PI;

/// Bits of sub-pixel precision of the snapped vertices.
const SUB_BITS: u32 = 8;
/// One pixel in snapped units.
const SUB: i64 = 1 << SUB_BITS;
/// Half a pixel (pixel centres are at `i·SUB + HALF`).
const HALF: i64 = SUB / 2;
/// Guard band: polygons are clipped to |s| ≤ GUARD, |t| ≤ GUARD in face coordinates (the
/// viewport is |s| ≤ 1), which bounds the snapped coordinates.
const GUARD: f64 = 2.0;
/// Item-buffer value of an empty pixel.
const EMPTY: u32 = u32::MAX;
/// Most vertices of a clipped polygon (4 + one per clip plane, with room to spare).
const MAX_CLIPPED: usize = 12;

/// Default distance of the near plane of every face (see [`Hemicube::with_near`]).
pub const DEFAULT_NEAR: f64 = 1e-9;
/// Largest accepted resolution (keeps the integer edge functions far from overflow).
pub const MAX_RESOLUTION: usize = 8192;

/// Pixel-centre delta form factor of the top face at (x, y), per unit pixel area (Cohen &
/// Greenberg 1985): 1 / (π (x² + y² + 1)²).
pub fn top_delta_formula(x: f64, y: f64) -> f64 {
    let d = x * x + y * y + 1.0;
    1.0 / (PI * d * d)
}

/// Pixel-centre delta form factor of a side face at (y, z) (z ≥ 0 the height above the
/// receiver's plane), per unit pixel area: z / (π (y² + z² + 1)²).
pub fn side_delta_formula(y: f64, z: f64) -> f64 {
    let d = y * y + z * z + 1.0;
    z / (PI * d * d)
}

/// The five faces of the hemicube.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Face {
    /// Facing along the normal: resolution × resolution pixels.
    Top,
    /// Facing along +u (the rotated tangent): resolution × resolution/2 pixels.
    PosU,
    /// Facing along −u.
    NegU,
    /// Facing along +v (v = n × u).
    PosV,
    /// Facing along −v.
    NegV,
}

impl Face {
    /// All faces, in drawing order.
    pub const ALL: [Face; 5] = [Face::Top, Face::PosU, Face::NegU, Face::PosV, Face::NegV];

    /// Face coordinates `[right, up, forward]` of a point given in the receiver's frame
    /// `[u, v, n]`. Only permutations and negations, so exact: a vertex shared by two polygons
    /// has the same face coordinates in both.
    #[inline(always)]
    fn map(self, p: [f64; 3]) -> [f64; 3] {
        let [x, y, z] = p;
        match self {
            Face::Top => [x, y, z],
            Face::PosU => [y, z, x],
            Face::NegU => [-y, z, -x],
            Face::PosV => [-x, z, y],
            Face::NegV => [x, z, -y],
        }
    }

    /// Whether this is the top face.
    pub fn is_top(self) -> bool {
        self == Face::Top
    }
}

/// The orthonormal frame `(u, v, n)` of a hemicube: `n` the unit normal, `v` the part of
/// `up_hint` perpendicular to `n` (any perpendicular direction when `up_hint` is parallel to `n`
/// or zero), `u = v × n`, then `u` and `v` turned by `angle` (radians) about `n`; `u × v = n`.
pub fn frame(normal: DVec3, up_hint: DVec3, angle: f64) -> (DVec3, DVec3, DVec3) {
    let n = normal.normalize();
    let along = up_hint - n * n.dot(up_hint);
    let l2 = along.length_squared();
    let v0 = if l2.is_finite() && l2 > 1e-24 * up_hint.length_squared() && l2 > 0.0 {
        along / l2.sqrt()
    } else {
        plane_basis(n).1
    };
    let u0 = v0.cross(n);
    if angle == 0.0 {
        return (u0, v0, n);
    }
    let (s, c) = angle.sin_cos();
    let u = u0 * c + v0 * s;
    (u, n.cross(u), n)
}

/// Precomputed delta form factors of a hemicube of a given resolution.
///
/// Pixel (column i, row j) of the top face covers s ∈ [2i/N − 1, 2(i+1)/N − 1] along u and
/// t ∈ [2j/N − 1, 2(j+1)/N − 1] along v (N the resolution); pixel (i, j) of a side face covers
/// s ∈ [2i/N − 1, 2(i+1)/N − 1] across the face and t ∈ [2j/N, 2(j+1)/N] up the normal.
#[derive(Debug, Clone)]
pub struct Hemicube {
    /// Pixels along a full face edge (even).
    resolution: usize,
    /// Top face, row-major (row = t index), N × N.
    top: Vec<f64>,
    /// One side face (all four are alike), row-major, N/2 rows of N.
    side: Vec<f64>,
    /// Sum of the exact pixel factors before normalisation.
    raw_sum: f64,
    /// Near-plane distance of every face.
    near: f64,
    /// Whether polygons seen from behind receive their factor too.
    back_faces: bool,
}

/// Reusable buffers of [`Hemicube::render`]: the z- and item buffers of one face and the
/// per-polygon state. One per thread; reuse it across receivers so renders do not allocate.
#[derive(Debug, Clone, Default)]
pub struct HemicubeScratch {
    depth: Vec<f64>,
    item: Vec<u32>,
    pieces: Vec<Piece>,
    sums: Vec<f64>,
    front: Vec<bool>,
    order: Vec<(u32, u32)>,
}

impl HemicubeScratch {
    /// Empty buffers (they grow on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes held by the buffers.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.depth.capacity() * 8
            + self.item.capacity() * 4
            + self.pieces.capacity() * std::mem::size_of::<Piece>()
            + self.sums.capacity() * 8
            + self.front.capacity()
            + self.order.capacity() * 8
    }
}

/// A convex polygon (or one half of a concave quad) ready to draw, in the receiver's frame.
#[derive(Debug, Clone, Copy)]
struct Piece {
    /// Vertices relative to the eye, components along (u, v, n).
    v: [[f64; 3]; 4],
    /// Vertex count (3 or 4).
    n: u8,
    /// Index of the input polygon.
    poly: u32,
    /// Plane normal (receiver's frame, not unit).
    m: [f64; 3],
    /// 1 / (m · p) for p on the plane: 1/w = (m · (s, t, 1)) / c in face coordinates.
    inv_c: f64,
}

/// Drawn rectangle of a face (inclusive bounds; empty when `i0 > i1`).
#[derive(Debug, Clone, Copy)]
struct Rect {
    i0: usize,
    i1: usize,
    j0: usize,
    j1: usize,
}

impl Rect {
    const EMPTY: Rect = Rect {
        i0: usize::MAX,
        i1: 0,
        j0: usize::MAX,
        j1: 0,
    };
    fn grow(&mut self, i0: usize, i1: usize, j0: usize, j1: usize) {
        self.i0 = self.i0.min(i0);
        self.i1 = self.i1.max(i1);
        self.j0 = self.j0.min(j0);
        self.j1 = self.j1.max(j1);
    }
}

/// Neumaier's compensated sum.
fn compensated_sum<'a>(values: impl Iterator<Item = &'a f64>) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for &x in values {
        let t = s + x;
        c += if s.abs() >= x.abs() { (s - t) + x } else { (x - t) + s };
        s = t;
    }
    s + c
}

#[inline(always)]
fn floor_div(a: i64, b: i64) -> i64 {
    a.div_euclid(b)
}

#[inline(always)]
fn ceil_div(a: i64, b: i64) -> i64 {
    -(-a).div_euclid(b)
}

#[inline(always)]
fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A clip plane `k · p ≥ 0` in face coordinates, or the near plane `f ≥ near`.
#[derive(Clone, Copy)]
enum Plane {
    Near(f64),
    Linear([f64; 3]),
}

impl Plane {
    #[inline(always)]
    fn dist(self, p: &[f64; 3]) -> f64 {
        match self {
            Plane::Near(near) => p[2] - near,
            Plane::Linear(k) => k[0] * p[0] + k[1] * p[1] + k[2] * p[2],
        }
    }
}

/// Sutherland–Hodgman against one plane, with clip points computed from the edge's ends in
/// lexicographic order (identical for the two polygons sharing the edge).
fn clip_polygon(src: &[[f64; 3]], plane: Plane, dst: &mut [[f64; 3]; MAX_CLIPPED]) -> usize {
    let m = src.len();
    let mut k = 0;
    for i in 0..m {
        let a = src[i];
        let b = src[if i + 1 == m { 0 } else { i + 1 }];
        let da = plane.dist(&a);
        let db = plane.dist(&b);
        if da >= 0.0 && k < MAX_CLIPPED {
            dst[k] = a;
            k += 1;
        }
        if (da >= 0.0) != (db >= 0.0) && k < MAX_CLIPPED {
            let (p, q, dp, dq) = if a < b { (a, b, da, db) } else { (b, a, db, da) };
            let t = dp / (dp - dq);
            dst[k] = [
                p[0] + (q[0] - p[0]) * t,
                p[1] + (q[1] - p[1]) * t,
                p[2] + (q[2] - p[2]) * t,
            ];
            k += 1;
        }
    }
    k
}

/// floor(X / d) for X = x0 + k·step, k = 0, 1, 2, …, stepped exactly (d > 0).
#[derive(Debug, Clone, Copy)]
struct Stepper {
    q: i64,
    r: i64,
    qs: i64,
    rs: i64,
    d: i64,
}

impl Stepper {
    const NONE: Stepper = Stepper {
        q: 0,
        r: 0,
        qs: 0,
        rs: 0,
        d: 1,
    };

    #[inline(always)]
    fn new(x0: i64, step: i64, d: i64) -> Stepper {
        Stepper {
            q: floor_div(x0, d),
            r: x0.rem_euclid(d),
            qs: floor_div(step, d),
            rs: step.rem_euclid(d),
            d,
        }
    }

    #[inline(always)]
    fn step(&mut self) {
        self.q += self.qs;
        self.r += self.rs;
        if self.r >= self.d {
            self.q += 1;
            self.r -= self.d;
        }
    }

    /// `k` steps at once.
    #[inline(always)]
    fn advance_by(&mut self, k: i64) {
        if k > 0 {
            let r = self.r + self.rs * k; // < d + d·k: no overflow for the ranges used
            self.q += self.qs * k + floor_div(r, self.d);
            self.r = r.rem_euclid(self.d);
        }
    }
}

/// Per-face constants of a render.
struct FaceView<'a> {
    n: usize,
    rows: usize,
    /// Snapped units per unit of face coordinate (N/2 · SUB).
    k: f64,
    /// Snapped y of t = 0 (K for the top face, 0 for a side face).
    y0: f64,
    /// t of row 0's lower edge (−1 top, 0 side).
    t0: f64,
    /// Pixel size in face coordinates (2/N).
    ds: f64,
    depth: &'a mut [f64],
    item: &'a mut [u32],
    rect: Rect,
}

impl FaceView<'_> {
    /// Draws the triangle (a, b, c), counter-clockwise with positive area, into the buffers.
    #[inline]
    fn triangle(&mut self, p: [[i64; 2]; 3], depth: (f64, f64, f64), id: u32) {
        let xmin = p[0][0].min(p[1][0]).min(p[2][0]);
        let xmax = p[0][0].max(p[1][0]).max(p[2][0]);
        let ymin = p[0][1].min(p[1][1]).min(p[2][1]);
        let ymax = p[0][1].max(p[1][1]).max(p[2][1]);
        let i_lo = ceil_div(xmin - HALF, SUB).max(0);
        let i_hi = floor_div(xmax - HALF, SUB).min(self.n as i64 - 1);
        let j_lo = ceil_div(ymin - HALF, SUB).max(0);
        let j_hi = floor_div(ymax - HALF, SUB).min(self.rows as i64 - 1);
        if i_lo > i_hi || j_lo > j_hi {
            return;
        }
        // Edge e: E(p) = dx (py − ay) − dy (px − ax); inside when E > 0, or E = 0 on an owned
        // edge (dy > 0, or dy = 0 and dx < 0): the sample moved by (−ε, −ε²) is inside. On row j
        // (py = j·SUB + HALF) that bounds the column i from above (dy > 0) by
        // floor((C − t − HALF·dy) / (SUB·dy)), from below (dy < 0) by
        // −floor((C + HALF·|dy| − t) / (SUB·|dy|)), with C = dx (py − ay) + dy·ax and t = 0 on an
        // owned edge, 1 otherwise; both numerators grow by dx·SUB per row, so the floors are
        // stepped exactly with a remainder, one division per edge and triangle.
        let py0 = j_lo * SUB + HALF;
        let mut upper = [Stepper::NONE; 3];
        let mut lower = [Stepper::NONE; 3];
        let (mut nu, mut nl) = (0, 0);
        // Horizontal edges: E = dx (py − ay) must be ≥ t on every row drawn; E is monotone in
        // py, so they only narrow the row range.
        let (mut j_lo, mut j_hi) = (j_lo, j_hi);
        for e in 0..3 {
            let (a, b) = (p[e], p[(e + 1) % 3]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let owned = dy > 0 || (dy == 0 && dx < 0);
            let t = if owned { 0 } else { 1 };
            let c0 = dx * (py0 - a[1]) + dy * a[0];
            if dy == 0 {
                // dx·(j·SUB + HALF − ay) ≥ t
                if dx > 0 {
                    j_lo = j_lo.max(ceil_div(t + dx * (a[1] - HALF), dx * SUB));
                } else if dx < 0 {
                    j_hi = j_hi.min(floor_div(-(t + dx * (a[1] - HALF)), -dx * SUB));
                } else {
                    return;
                }
            } else if dy > 0 {
                upper[nu] = Stepper::new(c0 - t - HALF * dy, dx * SUB, SUB * dy);
                nu += 1;
            } else {
                lower[nl] = Stepper::new(c0 - HALF * dy - t, dx * SUB, -SUB * dy);
                nl += 1;
            }
        }
        if j_lo > j_hi {
            return;
        }
        let skip = j_lo - (py0 - HALF) / SUB;
        for st in upper[..nu].iter_mut().chain(lower[..nl].iter_mut()) {
            st.advance_by(skip);
        }
        let (a_coef, b_row, mu) = depth;
        let n = self.n;
        let mut drawn = false;
        let (mut ri0, mut ri1) = (usize::MAX, 0usize);
        for j in j_lo..=j_hi {
            let (mut lo, mut hi) = (i_lo, i_hi);
            for st in upper[..nu].iter_mut() {
                hi = hi.min(st.q);
                st.step();
            }
            for st in lower[..nl].iter_mut() {
                lo = lo.max(-st.q);
                st.step();
            }
            if lo > hi {
                continue;
            }
            let (lo, hi) = (lo as usize, hi as usize);
            let tj = self.t0 + (j as f64 + 0.5) * self.ds;
            let base = b_row + mu * tj;
            let row = j as usize * n;
            let depth_row = &mut self.depth[row + lo..=row + hi];
            let item_row = &mut self.item[row + lo..=row + hi];
            let mut x = lo as f64;
            for (d, it) in depth_row.iter_mut().zip(item_row.iter_mut()) {
                let iw = base + a_coef * x;
                x += 1.0;
                // branch-free select (the comparison is unpredictable under overdraw)
                let closer = iw > *d;
                *d = if closer { iw } else { *d };
                *it = if closer { id } else { *it };
            }
            drawn = true;
            ri0 = ri0.min(lo);
            ri1 = ri1.max(hi);
        }
        if drawn {
            self.rect.grow(ri0, ri1, j_lo as usize, j_hi as usize);
        }
    }
}

impl Hemicube {
    /// A hemicube with `resolution` pixels along a full face edge (even, 2 to
    /// [`MAX_RESOLUTION`]; the side faces are resolution × resolution/2). Computes the exact
    /// delta factors: O(resolution²) point-to-polygon evaluations (about 0.15 s at 1024).
    pub fn new(resolution: usize) -> Self {
        assert!(
            resolution >= 2 && resolution & 1 == 0 && resolution <= MAX_RESOLUTION,
            "hemicube resolution must be even, 2 to {MAX_RESOLUTION} (got {resolution})"
        );
        let n = resolution;
        let h = n / 2;
        let ds = 2.0 / n as f64;
        let edge = |i: usize| i as f64 * ds - 1.0;
        // Step 1: the top face, one quadrant integrated, mirrored to the others.
        let mut top = vec![0.0; n * n];
        for j in h..n {
            for i in h..n {
                let (x0, x1, y0, y1) = (edge(i), edge(i + 1), edge(j), edge(j + 1));
                let sq = [
                    DVec3::new(x0, y0, 1.0),
                    DVec3::new(x0, y1, 1.0),
                    DVec3::new(x1, y1, 1.0),
                    DVec3::new(x1, y0, 1.0),
                ];
                let f = point_to_polygon(DVec3::ZERO, DVec3::Z, &sq, -DVec3::Z);
                let (mi, mj) = (n - 1 - i, n - 1 - j);
                top[j * n + i] = f;
                top[j * n + mi] = f;
                top[mj * n + i] = f;
                top[mj * n + mi] = f;
            }
        }
        // Step 2: a side face (forward x = 1, across y, up z), one half integrated.
        let mut side = vec![0.0; h * n];
        for j in 0..h {
            let (z0, z1) = (j as f64 * ds, (j + 1) as f64 * ds);
            for i in h..n {
                let (y0, y1) = (edge(i), edge(i + 1));
                let sq = [
                    DVec3::new(1.0, y0, z0),
                    DVec3::new(1.0, y0, z1),
                    DVec3::new(1.0, y1, z1),
                    DVec3::new(1.0, y1, z0),
                ];
                let f = point_to_polygon(DVec3::ZERO, DVec3::Z, &sq, -DVec3::X);
                side[j * n + i] = f;
                side[j * n + (n - 1 - i)] = f;
            }
        }
        // Step 3: normalise the whole hemicube (top + 4 sides) to 1.
        let raw_sum = compensated_sum(top.iter()) + 4.0 * compensated_sum(side.iter());
        for d in top.iter_mut().chain(side.iter_mut()) {
            *d /= raw_sum;
        }
        Hemicube {
            resolution,
            top,
            side,
            raw_sum,
            near: DEFAULT_NEAR,
            back_faces: false,
        }
    }

    /// The same hemicube with the near plane of every face at distance `near` (> 0) from the
    /// eye: what lies closer to the eye along a face's axis is clipped away. The default,
    /// [`DEFAULT_NEAR`], suits scenes of unit scale; pass about 1e-9 × the scene's size.
    pub fn with_near(mut self, near: f64) -> Self {
        assert!(near > 0.0 && near.is_finite(), "near must be positive");
        self.near = near;
        self
    }

    /// The same hemicube counting polygons seen from behind as well (default: they hide what is
    /// behind them but receive nothing).
    pub fn with_back_faces(mut self, count: bool) -> Self {
        self.back_faces = count;
        self
    }

    /// Pixels along a full face edge.
    pub fn resolution(&self) -> usize {
        self.resolution
    }

    /// Near-plane distance.
    pub fn near(&self) -> f64 {
        self.near
    }

    /// Normalised delta factors of the top face, row-major (N × N).
    pub fn top_delta(&self) -> &[f64] {
        &self.top
    }

    /// Normalised delta factors of one side face, row-major (N/2 rows of N; row 0 touches the
    /// receiver's plane).
    pub fn side_delta(&self) -> &[f64] {
        &self.side
    }

    /// Sum of all five faces' delta factors (1 up to rounding), compensated.
    pub fn delta_sum(&self) -> f64 {
        compensated_sum(self.top.iter()) + 4.0 * compensated_sum(self.side.iter())
    }

    /// Sum of the exact pixel factors before they were normalised (1 up to the rounding of the
    /// contour integrals).
    pub fn raw_delta_sum(&self) -> f64 {
        self.raw_sum
    }

    /// Bytes held by the delta tables.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>() + (self.top.capacity() + self.side.capacity()) * 8
    }

    /// Form factors from the differential area at `eye` with normal `normal` to every polygon,
    /// the hemicube's top face oriented by `up_hint` (see [`frame`]).
    ///
    /// `polygons` are `(id, corners)`: a planar quad, or a triangle with its last corner
    /// repeated, counter-clockwise about its front (the side its normal
    /// (c1 − c0) × (c2 − c0) points to); concave quads are split at their reflex corner. Several
    /// polygons may share an id. `out` is cleared and receives `(id, F)` sorted by id, one entry
    /// per id with a non-zero factor.
    pub fn render(
        &self,
        scratch: &mut HemicubeScratch,
        eye: DVec3,
        normal: DVec3,
        up_hint: DVec3,
        polygons: &[(u32, [DVec3; 4])],
        out: &mut Vec<(u32, f64)>,
    ) {
        self.render_rotated(scratch, eye, normal, up_hint, 0.0, polygons, out)
    }

    /// [`Hemicube::render`] with the hemicube turned by `angle` radians about the normal.
    #[allow(clippy::too_many_arguments)]
    pub fn render_rotated(
        &self,
        scratch: &mut HemicubeScratch,
        eye: DVec3,
        normal: DVec3,
        up_hint: DVec3,
        angle: f64,
        polygons: &[(u32, [DVec3; 4])],
        out: &mut Vec<(u32, f64)>,
    ) {
        out.clear();
        let n = self.resolution;
        let (u, v, w) = frame(normal, up_hint, angle);
        // Step 1: buffers (allocated once, kept clean between renders).
        if scratch.depth.len() < n * n {
            scratch.depth.clear();
            scratch.depth.resize(n * n, 0.0);
            scratch.item.clear();
            scratch.item.resize(n * n, EMPTY);
        }
        scratch.sums.clear();
        scratch.sums.resize(polygons.len(), 0.0);
        scratch.front.clear();
        scratch.front.resize(polygons.len(), false);
        scratch.pieces.clear();

        // Step 2: polygons in the receiver's frame, with their planes; concave quads split.
        frame_pieces(eye, (u, v, w), polygons, &mut scratch.pieces, &mut scratch.front);

        // Step 3: each face: cull, clip, draw, then sum the delta factors per polygon.
        let HemicubeScratch {
            depth,
            item,
            pieces,
            sums,
            ..
        } = scratch;
        for face in Face::ALL {
            let top = face.is_top();
            let rows = if top { n } else { n / 2 };
            let kk = (n / 2) as f64 * SUB as f64;
            let mut view = FaceView {
                n,
                rows,
                k: kk,
                y0: if top { kk } else { 0.0 },
                t0: if top { -1.0 } else { 0.0 },
                ds: 2.0 / n as f64,
                depth: &mut depth[..],
                item: &mut item[..],
                rect: Rect::EMPTY,
            };
            let t_low = if top { -1.0 } else { 0.0 };
            let guard_low = if top { GUARD } else { 1.0 };
            let planes = [
                Plane::Near(self.near),
                Plane::Linear([-1.0, 0.0, GUARD]),
                Plane::Linear([1.0, 0.0, GUARD]),
                Plane::Linear([0.0, -1.0, GUARD]),
                Plane::Linear([0.0, 1.0, guard_low]),
            ];
            for piece in pieces.iter() {
                self.draw_piece(face, &mut view, &planes, t_low, guard_low, piece);
            }
            // Step 3f: sum the delta factors per polygon and reset what was drawn.
            let rect = view.rect;
            if rect.i0 <= rect.i1 {
                let delta = if top { &self.top[..] } else { &self.side[..] };
                for j in rect.j0..=rect.j1 {
                    let row = j * n;
                    for k in row + rect.i0..=row + rect.i1 {
                        let id = item[k];
                        if id != EMPTY {
                            sums[id as usize] += delta[k];
                            item[k] = EMPTY;
                        }
                        depth[k] = 0.0;
                    }
                }
            }
        }

        // Step 4: per-id sums, sorted by id.
        let order = &mut scratch.order;
        order.clear();
        for (index, (id, _)) in polygons.iter().enumerate() {
            if scratch.sums[index] > 0.0 && (self.back_faces || scratch.front[index]) {
                order.push((*id, index as u32));
            }
        }
        order.sort_unstable();
        for &(id, index) in order.iter() {
            let f = scratch.sums[index as usize];
            match out.last_mut() {
                Some(last) if last.0 == id => last.1 += f,
                _ => out.push((id, f)),
            }
        }
    }
}

/// Step 2 of [`Hemicube::render_rotated`]: each polygon in the receiver's frame (u, v, w at
/// `eye`) with its plane, as pieces (a concave quad split in two at its reflex corner); `front`
/// marks the polygons that face the eye. Degenerate polygons, those wholly below the tangent
/// plane and those edge-on give no piece.
fn frame_pieces(
    eye: DVec3,
    (u, v, w): (DVec3, DVec3, DVec3),
    polygons: &[(u32, [DVec3; 4])],
    pieces: &mut Vec<Piece>,
    front: &mut [bool],
) {
    for (index, (_, corners)) in polygons.iter().enumerate() {
        let mut loc = [[0.0f64; 3]; 4];
        let mut k = 0usize;
        for (c, corner) in corners.iter().enumerate() {
            if c > 0 && *corner == corners[c - 1] {
                continue;
            }
            let d = *corner - eye;
            loc[k] = [d.dot(u), d.dot(v), d.dot(w)];
            k += 1;
        }
        if k > 1 && corners[3] == corners[0] {
            k -= 1;
        }
        if k < 3 || loc[..k].iter().all(|p| p[2] <= 0.0) {
            continue; // degenerate, or not above the receiver's tangent plane
        }
        let m = if k == 3 {
            cross3(sub3(loc[1], loc[0]), sub3(loc[2], loc[0]))
        } else {
            cross3(sub3(loc[2], loc[0]), sub3(loc[3], loc[1]))
        };
        let mut centre = [0.0; 3];
        let mut scale = 0.0f64;
        for p in &loc[..k] {
            for a in 0..3 {
                centre[a] += p[a] / k as f64;
                scale = scale.max(p[a].abs());
            }
        }
        let c = dot3(m, centre);
        let mlen = dot3(m, m).sqrt();
        if !(c.is_finite() && mlen > 0.0) || c.abs() <= 1e-13 * mlen * scale {
            continue; // degenerate, or edge-on (its plane holds the eye)
        }
        front[index] = c < 0.0;
        let piece = |v: [[f64; 3]; 4], cnt: u8| Piece {
            v,
            n: cnt,
            poly: index as u32,
            m,
            inv_c: 1.0 / c,
        };
        let reflex = if k == 4 {
            (0..4).find(|&i| {
                let (a, b, cc) = (loc[i], loc[(i + 1) % 4], loc[(i + 2) % 4]);
                dot3(cross3(sub3(b, a), sub3(cc, b)), m) < 0.0
            })
        } else {
            None
        };
        match reflex {
            None => pieces.push(piece(loc, k as u8)),
            Some(i) => {
                let r = (i + 1) % 4;
                let q = |o: usize| loc[(r + o) % 4];
                pieces.push(piece([q(0), q(1), q(2), q(2)], 3));
                pieces.push(piece([q(0), q(2), q(3), q(3)], 3));
            }
        }
    }
}

impl Hemicube {
    /// Step 3a–e of [`Hemicube::render_rotated`] for one piece on one face: cull by outcodes,
    /// clip to the near plane and the guard band, project and snap, and draw the fan of its
    /// positive triangles with their depth plane into `view`.
    #[inline]
    fn draw_piece(
        &self,
        face: Face,
        view: &mut FaceView,
        planes: &[Plane; 5],
        t_low: f64,
        guard_low: f64,
        piece: &Piece,
    ) {
        let cnt = piece.n as usize;
        let mut fv = [[0.0f64; 3]; MAX_CLIPPED];
        // Step 3a: outcodes against the viewport pyramid (cull) and the guard band (clip).
        let mut all_out = 0x1fu8;
        let mut any_guard = 0u8;
        for (dst, src) in fv.iter_mut().zip(&piece.v[..cnt]) {
            let p = face.map(*src);
            *dst = p;
            let [r, up, f] = p;
            let code = (f < self.near) as u8
                | ((r > f) as u8) << 1
                | ((r < -f) as u8) << 2
                | ((up > f) as u8) << 3
                | ((up < t_low * f) as u8) << 4;
            all_out &= code;
            any_guard |= (f < self.near) as u8
                | ((r > GUARD * f) as u8) << 1
                | ((r < -GUARD * f) as u8) << 2
                | ((up > GUARD * f) as u8) << 3
                | ((up < -guard_low * f) as u8) << 4;
        }
        if all_out != 0 {
            return;
        }
        // Step 3b: clip to the near plane and the guard band.
        let mut m = cnt;
        if any_guard != 0 {
            let mut tmp = [[0.0f64; 3]; MAX_CLIPPED];
            for (b, plane) in planes.iter().enumerate() {
                if any_guard & (1 << b) != 0 && m >= 3 {
                    m = clip_polygon(&fv[..m], *plane, &mut tmp);
                    fv[..m].copy_from_slice(&tmp[..m]);
                }
            }
            if m < 3 {
                return;
            }
        }
        // Step 3c: project and snap; orient counter-clockwise.
        let mut pts = [[0i64; 2]; MAX_CLIPPED];
        for (dst, p) in pts.iter_mut().zip(&fv[..m]) {
            let inv = 1.0 / p[2];
            *dst = [
                (p[0] * inv * view.k + view.k).round() as i64,
                (p[1] * inv * view.k + view.y0).round() as i64,
            ];
        }
        let mut area = 0i64;
        for i in 0..m {
            let (a, b) = (pts[i], pts[if i + 1 == m { 0 } else { i + 1 }]);
            area += a[0] * b[1] - a[1] * b[0];
        }
        if area == 0 {
            return;
        }
        if area < 0 {
            pts[..m].reverse();
        }
        // Step 3d: depth plane 1/w = A·i + B + mu·t at the centre of pixel (i, ·).
        let [mr, mu, mf] = face.map(piece.m);
        let a_coef = piece.inv_c * mr * view.ds;
        let b_row = piece.inv_c * (mr * (0.5 * view.ds - 1.0) + mf);
        let depth_coefs = (a_coef, b_row, piece.inv_c * mu);
        // Step 3e: the fan of positive triangles.
        for i in 1..m - 1 {
            let (a, b, c) = (pts[0], pts[i], pts[i + 1]);
            let ar = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if ar > 0 {
                view.triangle([a, b, c], depth_coefs, piece.poly);
            }
        }
    }
}
