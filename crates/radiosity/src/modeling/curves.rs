//! Curves in 3D, usable as profiles (planar, in the xy plane) and as paths: segments and
//! polylines, circles and arcs, Bézier curves (de Casteljau), B-splines (de Boor, uniform or
//! with knots, open or periodic; Piegl & Tiller, *The NURBS Book*, A2.1–A2.2), centripetal
//! Catmull–Rom splines (Barry & Goldman 1988 pyramid, α = ½ as in Yuksel, Schaefer & Keyser
//! 2011), the twisted cubic (t, t², t³), helices, and user expressions: parametric
//! (x(t), y(t), z(t)) and explicit y = f(x). Implicit planar curves f(x, y) = 0 are traced into
//! polylines by marching squares ([`trace_implicit`]); fitted B-splines come from
//! [`super::fit`].

use super::expr::Expr;
use super::tessellate::{adapt, span_needs_split, uniform, Resolved, TessError};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

/// A B-spline curve: `degree`, control points and a knot vector of `points.len() + degree + 1`
/// non-decreasing values. A periodic spline repeats its first `degree` control points at the
/// end (they are stored repeated) over uniform knots, so it closes with full continuity.
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    pub degree: usize,
    pub points: Vec<DVec3>,
    pub knots: Vec<f64>,
    pub periodic: bool,
}

impl BSpline {
    /// An open spline clamped at both ends (it starts at the first control point and ends at
    /// the last) with uniform interior knots over [0, 1]. Needs `points.len() > degree ≥ 1`.
    pub fn clamped(points: Vec<DVec3>, degree: usize) -> BSpline {
        let knots = clamped_knots(points.len(), degree);
        BSpline {
            degree,
            points,
            knots,
            periodic: false,
        }
    }

    /// A closed spline through no control point in general, with `points.len() ≥ degree + 1`
    /// distinct control points.
    pub fn periodic(points: Vec<DVec3>, degree: usize) -> BSpline {
        let mut ext = points.clone();
        ext.extend_from_slice(&points[..degree]);
        let knots = (0..ext.len() + degree + 1).map(|k| k as f64).collect();
        BSpline {
            degree,
            points: ext,
            knots,
            periodic: true,
        }
    }

    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.points.len()])
    }

    /// Index of the knot span holding `u` (Piegl & Tiller A2.1).
    pub fn span(&self, u: f64) -> usize {
        let (p, n) = (self.degree, self.points.len() - 1);
        if u >= self.knots[n + 1] {
            // the last non-empty span
            let mut k = n;
            while k > p && self.knots[k] >= self.knots[n + 1] {
                k -= 1;
            }
            return k;
        }
        if u <= self.knots[p] {
            return p;
        }
        let (mut lo, mut hi) = (p, n + 1);
        let mut mid = (lo + hi) / 2;
        while u < self.knots[mid] || u >= self.knots[mid + 1] {
            if u < self.knots[mid] {
                hi = mid;
            } else {
                lo = mid;
            }
            mid = (lo + hi) / 2;
        }
        mid
    }

    /// The `degree + 1` non-zero basis functions at `u` in span `span` (Piegl & Tiller A2.2).
    pub fn basis(&self, span: usize, u: f64) -> Vec<f64> {
        let mut n = vec![0.0; self.degree + 1];
        self.basis_into(span, u, &mut n);
        n
    }

    /// [`Self::basis`] into `n` (`degree + 1` long), without allocating up to degree
    /// [`STACK_DEGREE`].
    pub(crate) fn basis_into(&self, span: usize, u: f64, n: &mut [f64]) {
        let p = self.degree;
        let (mut left_stack, mut right_stack) = ([0.0; STACK_DEGREE + 1], [0.0; STACK_DEGREE + 1]);
        let (mut left_heap, mut right_heap) = (Vec::new(), Vec::new());
        let (left, right): (&mut [f64], &mut [f64]) = if p <= STACK_DEGREE {
            (&mut left_stack[..=p], &mut right_stack[..=p])
        } else {
            left_heap.resize(p + 1, 0.0);
            right_heap.resize(p + 1, 0.0);
            (&mut left_heap, &mut right_heap)
        };
        let k = &self.knots;
        n[0] = 1.0;
        for j in 1..=p {
            left[j] = u - k[span + 1 - j];
            right[j] = k[span + j] - u;
            let mut saved = 0.0;
            for r in 0..j {
                let den = right[r + 1] + left[j - r];
                let temp = if den != 0.0 { n[r] / den } else { 0.0 };
                n[r] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            n[j] = saved;
        }
    }

    pub fn point(&self, u: f64) -> DVec3 {
        let (a, b) = self.domain();
        let u = u.clamp(a, b);
        let s = self.span(u);
        let p = self.degree;
        let mut stack = [0.0; STACK_DEGREE + 1];
        let mut heap = Vec::new();
        let n: &mut [f64] = if p <= STACK_DEGREE {
            &mut stack[..=p]
        } else {
            heap.resize(p + 1, 0.0);
            &mut heap
        };
        self.basis_into(s, u, n);
        (0..=p).map(|r| self.points[s - p + r] * n[r]).sum()
    }

    /// Distinct knots inside the domain, ends included: the pieces are polynomials between them.
    pub fn breaks(&self) -> Vec<f64> {
        let (a, b) = self.domain();
        let mut out = vec![a];
        for &k in &self.knots {
            if k > *out.last().unwrap() && k < b {
                out.push(k);
            }
        }
        out.push(b);
        out
    }
}

/// The largest degree whose basis functions are computed without allocating.
const STACK_DEGREE: usize = 7;

/// Clamped uniform knots for `n` control points of degree `p`, over [0, 1].
pub fn clamped_knots(n: usize, p: usize) -> Vec<f64> {
    let inner = n - p; // number of spans
    let mut k = vec![0.0; p + 1];
    for i in 1..inner {
        k.push(i as f64 / inner as f64);
    }
    k.extend(std::iter::repeat_n(1.0, p + 1));
    k
}

/// A curve. Every curve has a parameter domain, is closed or open, and is evaluated pointwise.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // a few per object, never stored in bulk
pub enum Curve {
    /// Straight pieces through the points (two points: a segment). Parameter k at point k.
    Polyline {
        points: Vec<DVec3>,
        closed: bool,
    },
    /// Circle or arc in the xy plane about `center`, angles in radians counter-clockwise from +x;
    /// closed when it spans a full turn.
    Arc {
        center: DVec3,
        radius: f64,
        start: f64,
        end: f64,
    },
    /// Bézier curve of degree `points.len() − 1`.
    Bezier {
        points: Vec<DVec3>,
    },
    BSpline(BSpline),
    /// Centripetal Catmull–Rom spline through the points.
    CatmullRom {
        points: Vec<DVec3>,
        closed: bool,
        alpha: f64,
    },
    /// (r cos 2πt, r sin 2πt, pitch·t) for t in [0, turns].
    Helix {
        radius: f64,
        pitch: f64,
        turns: f64,
    },
    /// (t, t², t³) over `range`.
    TwistedCubic {
        range: [f64; 2],
    },
    /// (x(t), y(t), z(t)) over `range`; closed when its ends meet.
    Parametric {
        x: Expr,
        y: Expr,
        z: Expr,
        range: [f64; 2],
    },
    /// (x, f(x), 0) over `range`.
    Explicit {
        f: Expr,
        range: [f64; 2],
    },
}

impl Curve {
    /// The parameter interval.
    pub fn domain(&self) -> (f64, f64) {
        match self {
            Curve::Polyline { points, closed } => {
                let n = points.len() as f64;
                (0.0, if *closed { n } else { n - 1.0 })
            }
            Curve::Arc { start, end, .. } => (*start, *end),
            Curve::Bezier { .. } => (0.0, 1.0),
            Curve::BSpline(b) => b.domain(),
            Curve::CatmullRom { points, closed, .. } => {
                let n = points.len() as f64;
                (0.0, if *closed { n } else { n - 1.0 })
            }
            Curve::Helix { turns, .. } => (0.0, *turns),
            Curve::TwistedCubic { range } | Curve::Parametric { range, .. } | Curve::Explicit { range, .. } => {
                (range[0], range[1])
            }
        }
    }

    /// Whether the curve ends where it starts (its last sample is its first).
    pub fn closed(&self) -> bool {
        match self {
            Curve::Polyline { closed, .. } | Curve::CatmullRom { closed, .. } => *closed,
            Curve::Arc { start, end, .. } => (end - start).abs() >= TAU * (1.0 - 1e-12),
            Curve::BSpline(b) => b.periodic,
            Curve::Parametric { .. } => {
                let (a, b) = self.domain();
                let (p, q) = (self.point(a), self.point(b));
                let size = super::tessellate::diagonal(&self.coarse());
                (p - q).length() <= 1e-9 * size.max(1e-300)
            }
            _ => false,
        }
    }

    /// The point at parameter `t` (clamped to the domain).
    pub fn point(&self, t: f64) -> DVec3 {
        match self {
            Curve::Polyline { points, closed } => {
                let n = points.len();
                let (a, b) = self.domain();
                let t = t.clamp(a, b);
                let k = (t.floor() as usize).min(if *closed { n - 1 } else { n.saturating_sub(2) });
                let f = t - k as f64;
                let p = points[k];
                let q = points[(k + 1) % n];
                p + (q - p) * f
            }
            Curve::Arc { center, radius, .. } => *center + DVec3::new(t.cos(), t.sin(), 0.0) * *radius,
            Curve::Bezier { points } => {
                let mut v = points.clone();
                for r in 1..v.len() {
                    for i in 0..v.len() - r {
                        v[i] = v[i].lerp(v[i + 1], t);
                    }
                }
                v[0]
            }
            Curve::BSpline(b) => b.point(t),
            Curve::CatmullRom { points, closed, alpha } => catmull_rom(points, *closed, *alpha, t),
            Curve::Helix { radius, pitch, .. } => {
                let a = TAU * t;
                DVec3::new(radius * a.cos(), radius * a.sin(), pitch * t)
            }
            Curve::TwistedCubic { .. } => DVec3::new(t, t * t, t * t * t),
            Curve::Parametric { x, y, z, .. } => DVec3::new(x.eval(&[t]), y.eval(&[t]), z.eval(&[t])),
            Curve::Explicit { f, .. } => DVec3::new(t, f.eval(&[t]), 0.0),
        }
    }

    /// Parameters where the curve may have corners or changes its formula; always sampled.
    pub fn breaks(&self) -> Vec<f64> {
        let (a, b) = self.domain();
        match self {
            Curve::Polyline { .. } | Curve::CatmullRom { .. } => {
                let mut v: Vec<f64> = (0..=(b as usize)).map(|k| k as f64).collect();
                v.dedup();
                v
            }
            Curve::BSpline(s) => s.breaks(),
            _ => vec![a, b],
        }
    }

    /// Number of equal intervals each span between breaks starts with before refinement.
    fn initial_per_span(&self) -> usize {
        match self {
            Curve::Polyline { .. } => 1,
            Curve::CatmullRom { .. } | Curve::BSpline(_) => 2,
            Curve::Arc { start, end, .. } => (((end - start).abs() / (TAU / 8.0)).ceil() as usize).max(2),
            Curve::Helix { turns, .. } => ((turns.abs() * 8.0).ceil() as usize).max(2),
            _ => 8,
        }
    }

    /// A few points along the curve (for its size).
    pub fn coarse(&self) -> Vec<DVec3> {
        let (a, b) = self.domain();
        let mut pts: Vec<DVec3> = (0..=64).map(|k| self.point(a + (b - a) * k as f64 / 64.0)).collect();
        for t in self.breaks() {
            pts.push(self.point(t));
        }
        pts
    }

    /// Bounding diagonal of the curve (approximate: from a few points).
    pub fn size(&self) -> f64 {
        super::tessellate::diagonal(&self.coarse())
    }

    /// Parameters of a polyline within the tolerance (or `segments` intervals, when the
    /// tolerance fixes a count: `count` picks which of its two numbers). The first and last
    /// are the domain's ends; for a closed curve the last point repeats the first.
    pub fn sample(&self, tol: &Resolved, count: Option<u32>) -> Result<Vec<f64>, TessError> {
        self.sample_with(tol, count, &|_, _| false)
    }

    /// As [`Curve::sample`], also splitting every interval [t0, t1] for which `extra` holds.
    pub fn sample_with(
        &self,
        tol: &Resolved,
        count: Option<u32>,
        extra: &dyn Fn(f64, f64) -> bool,
    ) -> Result<Vec<f64>, TessError> {
        let breaks = self.breaks();
        let ts = match count {
            Some(n) => {
                if let Curve::Polyline { .. } = self {
                    breaks
                } else {
                    uniform(&breaks, n.max(1) as usize)
                }
            }
            None => {
                let c = |t: f64| self.point(t);
                let per = self.initial_per_span();
                adapt(&breaks, per, &mut |a, b| span_needs_split(&c, a, b, tol) || extra(a, b))?
            }
        };
        if let Some(&t) = ts.iter().find(|&&t| !self.point(t).is_finite()) {
            return Err(TessError::new(
                format!("the curve is not finite at t = {t}"),
                "check the curve's expressions and parameter range (division by zero, sqrt or log of a negative number)",
            ));
        }
        Ok(ts)
    }

    /// Unit tangent at `t` by central differences (one-sided at the ends of an open curve);
    /// at a corner, the mean of the two sides.
    pub fn tangent(&self, t: f64) -> DVec3 {
        let (a, b) = self.domain();
        let h = (b - a) * 1e-6;
        let wrap = |s: f64| {
            if self.closed() {
                if s < a {
                    s + (b - a)
                } else if s > b {
                    s - (b - a)
                } else {
                    s
                }
            } else {
                s.clamp(a, b)
            }
        };
        let p = self.point(t);
        let fwd = (self.point(wrap(t + h)) - p).normalize_or_zero();
        let back = (p - self.point(wrap(t - h))).normalize_or_zero();
        let d = fwd + back;
        if d.length_squared() > 1e-24 {
            d.normalize()
        } else if fwd != DVec3::ZERO {
            fwd
        } else {
            back
        }
    }
}

/// The centripetal Catmull–Rom spline through `p` at parameter t (segment ⌊t⌋).
fn catmull_rom(p: &[DVec3], closed: bool, alpha: f64, t: f64) -> DVec3 {
    let n = p.len();
    let segs = if closed { n } else { n - 1 };
    let t = t.clamp(0.0, segs as f64);
    let k = (t.floor() as usize).min(segs - 1);
    let f = t - k as f64;
    let get = |i: isize| -> DVec3 {
        if closed {
            p[i.rem_euclid(n as isize) as usize]
        } else if i < 0 {
            2.0 * p[0] - p[1]
        } else if i as usize >= n {
            2.0 * p[n - 1] - p[n - 2]
        } else {
            p[i as usize]
        }
    };
    let k = k as isize;
    let (p0, p1, p2, p3) = (get(k - 1), get(k), get(k + 1), get(k + 2));
    let step = |a: DVec3, b: DVec3| (b - a).length().powf(alpha).max(1e-12);
    let t0 = 0.0;
    let t1 = t0 + step(p0, p1);
    let t2 = t1 + step(p1, p2);
    let t3 = t2 + step(p2, p3);
    let u = t1 + (t2 - t1) * f;
    let a1 = p0 * ((t1 - u) / (t1 - t0)) + p1 * ((u - t0) / (t1 - t0));
    let a2 = p1 * ((t2 - u) / (t2 - t1)) + p2 * ((u - t1) / (t2 - t1));
    let a3 = p2 * ((t3 - u) / (t3 - t2)) + p3 * ((u - t2) / (t3 - t2));
    let b1 = a1 * ((t2 - u) / (t2 - t0)) + a2 * ((u - t0) / (t2 - t0));
    let b2 = a2 * ((t3 - u) / (t3 - t1)) + a3 * ((u - t1) / (t3 - t1));
    b1 * ((t2 - u) / (t2 - t1)) + b2 * ((u - t1) / (t2 - t1))
}

/// The zero set of `f(x, y)` within `bounds` ([min, max] corners) traced by marching squares
/// on a grid of `resolution` cells along the longer side. Each crossing is placed on its grid
/// edge by bisection (to 1e-12 of the edge), so the vertices lie on the curve. Returns every
/// component as (points, closed), longest first; closed loops run counter-clockwise.
pub fn trace_implicit(f: &Expr, bounds: [[f64; 2]; 2], resolution: u32) -> Vec<(Vec<DVec3>, bool)> {
    let lo = DVec2::from_array(bounds[0]);
    let hi = DVec2::from_array(bounds[1]);
    let ext = hi - lo;
    let res = resolution.max(2) as f64;
    let h = ext.x.max(ext.y) / res;
    let nx = ((ext.x / h).ceil() as usize).max(1);
    let ny = ((ext.y / h).ceil() as usize).max(1);
    let (hx, hy) = (ext.x / nx as f64, ext.y / ny as f64);
    let xy = |i: usize, j: usize| DVec2::new(lo.x + hx * i as f64, lo.y + hy * j as f64);
    let val = |p: DVec2| f.eval(&[p.x, p.y]);
    let mut v = vec![0.0; (nx + 1) * (ny + 1)];
    for j in 0..=ny {
        for i in 0..=nx {
            let x = val(xy(i, j));
            v[j * (nx + 1) + i] = if x.is_finite() { x } else { 1.0 };
        }
    }
    let at = |i: usize, j: usize| v[j * (nx + 1) + i];
    let inside = |i: usize, j: usize| at(i, j) < 0.0;
    // Edge ids: horizontal edge (i, j)→(i+1, j) is 2·(j·(nx+1)+i), vertical (i, j)→(i, j+1) is +1.
    let hedge = |i: usize, j: usize| 2 * (j * (nx + 1) + i);
    let vedge = |i: usize, j: usize| 2 * (j * (nx + 1) + i) + 1;
    let mut segments: Vec<(usize, usize)> = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let c = [inside(i, j), inside(i + 1, j), inside(i + 1, j + 1), inside(i, j + 1)];
            let bottom = hedge(i, j);
            let right = vedge(i + 1, j);
            let top = hedge(i, j + 1);
            let left = vedge(i, j);
            let edges = [bottom, right, top, left];
            // crossing edges in order around the cell
            let crossing: Vec<usize> = (0..4).filter(|&k| c[k] != c[(k + 1) % 4]).collect();
            match crossing.len() {
                2 => segments.push((edges[crossing[0]], edges[crossing[1]])),
                4 => {
                    // saddle: the centre value decides which corners connect
                    let centre = val(xy(i, j) + DVec2::new(hx, hy) * 0.5) < 0.0;
                    if centre == c[0] {
                        segments.push((edges[0], edges[1]));
                        segments.push((edges[2], edges[3]));
                    } else {
                        segments.push((edges[3], edges[0]));
                        segments.push((edges[1], edges[2]));
                    }
                }
                _ => {}
            }
        }
    }
    // Step: place crossings on their edges
    let point_of = |e: usize| -> DVec3 {
        let k = e / 2;
        let (i, j) = (k % (nx + 1), k / (nx + 1));
        let (a, b) = if e.is_multiple_of(2) {
            (xy(i, j), xy(i + 1, j))
        } else {
            (xy(i, j), xy(i, j + 1))
        };
        let (mut s0, mut s1) = (0.0, 1.0);
        let neg0 = val(a) < 0.0;
        for _ in 0..42 {
            let m = 0.5 * (s0 + s1);
            if (val(a.lerp(b, m)) < 0.0) == neg0 {
                s0 = m;
            } else {
                s1 = m;
            }
        }
        let p = a.lerp(b, 0.5 * (s0 + s1));
        DVec3::new(p.x, p.y, 0.0)
    };
    // Step: link segments into chains through shared edges
    let mut adj: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
    for (s, &(a, b)) in segments.iter().enumerate() {
        adj.entry(a).or_default().push(s);
        adj.entry(b).or_default().push(s);
    }
    let mut used = vec![false; segments.len()];
    let mut out: Vec<(Vec<DVec3>, bool)> = Vec::new();
    let other = |s: usize, e: usize| {
        if segments[s].0 == e {
            segments[s].1
        } else {
            segments[s].0
        }
    };
    // open chains start at edges with one segment (the boundary), then the loops
    let starts: Vec<usize> = adj
        .iter()
        .filter(|(_, s)| s.len() == 1)
        .map(|(&e, _)| e)
        .chain(adj.keys().copied())
        .collect();
    for start in starts {
        let Some(&s0) = adj[&start].iter().find(|&&s| !used[s]) else {
            continue;
        };
        let mut chain = vec![start];
        let (mut e, mut s) = (start, s0);
        let mut closed = false;
        loop {
            used[s] = true;
            e = other(s, e);
            if e == start {
                closed = true;
                break;
            }
            chain.push(e);
            match adj[&e].iter().find(|&&t| !used[t]) {
                Some(&t) => s = t,
                None => break,
            }
        }
        let mut pts: Vec<DVec3> = Vec::with_capacity(chain.len());
        for p in chain.into_iter().map(point_of) {
            if pts.last().is_none_or(|q: &DVec3| (*q - p).length() > 1e-12 * h) {
                pts.push(p);
            }
        }
        if closed && pts.len() > 1 && (pts[0] - pts[pts.len() - 1]).length() <= 1e-12 * h {
            pts.pop();
        }
        if closed {
            let area: f64 = (0..pts.len())
                .map(|k| {
                    let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                    a.x * b.y - b.x * a.y
                })
                .sum();
            if area < 0.0 {
                pts.reverse();
            }
        }
        if pts.len() >= 2 {
            out.push((pts, closed));
        }
    }
    let length = |c: &(Vec<DVec3>, bool)| {
        let p = &c.0;
        let mut l: f64 = p.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        if c.1 {
            l += (p[0] - p[p.len() - 1]).length();
        }
        l
    };
    out.sort_by(|a, b| length(b).total_cmp(&length(a)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tol(chordal: f64) -> Resolved {
        Resolved {
            chordal,
            angle: 0.5,
            segments: None,
        }
    }

    fn length(c: &Curve, ts: &[f64]) -> f64 {
        ts.windows(2).map(|w| (c.point(w[1]) - c.point(w[0])).length()).sum()
    }

    #[test]
    fn circle_length_converges() {
        let c = Curve::Arc {
            center: DVec3::ZERO,
            radius: 2.0,
            start: 0.0,
            end: TAU,
        };
        assert!(c.closed());
        let mut last = f64::MAX;
        for t in [1e-2, 1e-3, 1e-4] {
            let ts = c.sample(&tol(t), None).unwrap();
            let err = (length(&c, &ts) - 2.0 * TAU).abs();
            assert!(err < last && err < 2.0 * TAU * t, "tol {t}: {err}");
            last = err;
        }
    }

    #[test]
    fn bspline_clamped_and_bezier_agree() {
        // a clamped B-spline of degree n with n+1 control points is the Bézier curve
        let pts = vec![
            DVec3::ZERO,
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(3.0, 2.0, 1.0),
            DVec3::X * 4.0,
        ];
        let b = Curve::BSpline(BSpline::clamped(pts.clone(), 3));
        let z = Curve::Bezier { points: pts.clone() };
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            assert!((b.point(t) - z.point(t)).length() < 1e-12);
        }
        assert!((b.point(0.0) - pts[0]).length() < 1e-15);
        assert!((b.point(1.0) - pts[3]).length() < 1e-15);
    }

    #[test]
    fn periodic_bspline_closes_smoothly() {
        let pts: Vec<DVec3> = (0..6)
            .map(|k| {
                let a = k as f64 / 6.0 * TAU;
                DVec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let c = Curve::BSpline(BSpline::periodic(pts, 3));
        let (a, b) = c.domain();
        assert!((c.point(a) - c.point(b)).length() < 1e-12);
        assert!((c.tangent(a) - c.tangent(b)).length() < 1e-6);
    }

    #[test]
    fn catmull_rom_interpolates() {
        let pts = vec![
            DVec3::ZERO,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(5.0, 0.5, 0.0),
        ];
        let c = Curve::CatmullRom {
            points: pts.clone(),
            closed: false,
            alpha: 0.5,
        };
        for (k, p) in pts.iter().enumerate() {
            assert!((c.point(k as f64) - *p).length() < 1e-12);
        }
    }

    #[test]
    fn implicit_circle_is_traced() {
        let f = Expr::compile("x^2 + y^2 - 1", &["x", "y"]).unwrap();
        let comps = trace_implicit(&f, [[-2.0, -2.0], [2.0, 2.0]], 64);
        assert_eq!(comps.len(), 1);
        let (pts, closed) = &comps[0];
        assert!(closed);
        for p in pts {
            assert!((p.length() - 1.0).abs() < 1e-9);
        }
        let area: f64 = (0..pts.len())
            .map(|k| {
                let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                0.5 * (a.x * b.y - b.x * a.y)
            })
            .sum();
        assert!(area > 0.0 && (area - std::f64::consts::PI).abs() < 0.01, "{area}");
    }
}
