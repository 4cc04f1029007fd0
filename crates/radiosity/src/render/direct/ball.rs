//! How a ball is seen from a point past a few triangles: wholly, not at all, or neither. The
//! emitter tree's walk (cut.rs) asks it of a node taken as one source, whose polygons all lie in
//! its bounding ball, before it spends shadow rays on it.
//!
//! From x, the ball (centre c, radius r < |c − x|) fills the cone of axis a = (c − x)/|c − x| and
//! half angle θ, sin θ = r/|c − x|.
//! - **Clear** when every triangle lies wholly outside one of the four planes through x that
//!   touch the cone (their inward normals cos θ e ± sin θ a for e = ±e₁, ±e₂ ⊥ a: a pyramid that
//!   holds the cone), or wholly beyond the ball (a·(y − x) > |c − x| + r at every vertex y). No
//!   segment from x to a point of the ball then meets a triangle.
//! - **Hidden** when one triangle T holds the ball in its shadow: the ball wholly on the far side
//!   of T's plane from x (by at least r), and on the inner side of the plane through x and each
//!   edge of T (by at least r). The pyramid from x over T then holds the ball, so every segment
//!   from x to a point of the ball crosses T's plane inside T.
//! - **Partial** otherwise: some triangle may hide part of the ball, or several may hide it
//!   together (two triangles of one quad, each holding part of the ball, are not found to hide
//!   it; the walk then opens the node, whose smaller balls each one may hide).
//!
//! Both answers are proofs, not estimates: a ball called clear or hidden is so for every point
//! of it, so the walk's result there is exact. Invariants: the answer depends only on x, the
//! ball and the triangles (none on their order except which hiding triangle is found first).

use glam::DVec3;

/// The view of a ball from a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BallView {
    /// No triangle meets a segment from the point to the ball.
    Clear,
    /// One triangle meets every such segment.
    Hidden,
    /// Neither could be shown.
    Partial,
}

/// The cone from a point x to a ball (centre c, radius r < |c − x|), with the four planes of the
/// pyramid that holds it.
#[derive(Debug, Clone)]
pub struct Cone {
    x: DVec3,
    c: DVec3,
    r: f64,
    axis: DVec3,
    sides: [DVec3; 4],
    far: f64,
    tol: f64,
}

impl Cone {
    /// The cone from x to the ball (c, r), or `None` when x is not outside the ball; `tol` is the
    /// distance below which a point counts as on a plane (it only ever makes an answer Partial).
    pub fn new(x: DVec3, c: DVec3, r: f64, tol: f64) -> Option<Cone> {
        let d = c - x;
        let rho = d.length();
        if !(rho > r && r >= 0.0) {
            return None;
        }
        let axis = d / rho;
        let sin = r / rho;
        let cos = (1.0 - sin * sin).max(0.0).sqrt();
        let (e1, e2) = axis.any_orthonormal_pair();
        Some(Cone {
            x,
            c,
            r,
            axis,
            sides: [e1, -e1, e2, -e2].map(|e| cos * e + sin * axis),
            far: rho + r + tol,
            tol,
        })
    }

    /// Whether no segment from x to the ball can meet triangle t: it lies wholly outside a side
    /// of the pyramid, or wholly beyond the ball.
    pub fn misses(&self, t: &[DVec3; 3]) -> bool {
        let rel = t.map(|y| y - self.x);
        self.sides.iter().any(|m| rel.iter().all(|y| m.dot(*y) < -self.tol))
            || rel.iter().all(|y| self.axis.dot(*y) > self.far)
    }

    /// Whether no segment from x to the ball can meet the box [lo, hi] (the same tests on its
    /// corners).
    pub fn misses_box(&self, lo: DVec3, hi: DVec3) -> bool {
        let corner = |m: DVec3, deepest: bool| {
            DVec3::new(
                if (m.x > 0.0) == deepest { hi.x } else { lo.x },
                if (m.y > 0.0) == deepest { hi.y } else { lo.y },
                if (m.z > 0.0) == deepest { hi.z } else { lo.z },
            )
        };
        // the corner farthest inside each plane, and the nearest along the axis
        self.sides.iter().any(|&m| m.dot(corner(m, true) - self.x) < -self.tol)
            || self.axis.dot(corner(self.axis, false) - self.x) > self.far
    }

    /// Whether triangle t holds the whole ball in its shadow from x (module documentation).
    pub fn hidden_by(&self, t: &[DVec3; 3]) -> bool {
        let (x, c, r, tol) = (self.x, self.c, self.r, self.tol);
        shadow_planes(x, t, tol)
            .is_some_and(|(p, sides)| p.dot(c - t[0]) <= -(r + tol) && sides.iter().all(|q| q.dot(c - x) >= r + tol))
    }
}

/// Whether triangle t holds every one of `points` in its shadow from x, so that it hides their
/// convex hull (a polygon, a box): each point strictly beyond t's plane from x, and inside the
/// plane through x and each edge of t, by more than `tol`.
pub fn hides_points(x: DVec3, t: &[DVec3; 3], points: &[DVec3], tol: f64) -> bool {
    shadow_planes(x, t, tol).is_some_and(|(p, sides)| {
        points
            .iter()
            .all(|&y| p.dot(y - t[0]) < -tol && sides.iter().all(|q| q.dot(y - x) > tol))
    })
}

/// The planes that bound triangle t's shadow from x: t's unit normal turned to point towards x
/// (the shadow is on its negative side), and the inward unit normals of the planes through x
/// and each edge; `None` for a degenerate triangle or an x within `tol` of t's plane.
fn shadow_planes(x: DVec3, t: &[DVec3; 3], tol: f64) -> Option<(DVec3, [DVec3; 3])> {
    let p = (t[1] - t[0]).cross(t[2] - t[0]).try_normalize()?;
    let sx = p.dot(x - t[0]);
    if sx.abs() <= tol {
        return None;
    }
    let p = if sx < 0.0 { -p } else { p };
    let mut sides = [DVec3::ZERO; 3];
    for k in 0..3 {
        let (u, v, w) = (t[k] - x, t[(k + 1) % 3] - x, t[(k + 2) % 3] - x);
        let q = u.cross(v).try_normalize()?;
        sides[k] = if q.dot(w) < 0.0 { -q } else { q };
    }
    Some((p, sides))
}

/// How the ball (centre `c`, radius `r`) is seen from x past `tris` (Partial when x is not
/// outside the ball and some triangle is given): the walk's answer over a list (tests).
#[cfg(test)]
pub fn ball_view(x: DVec3, c: DVec3, r: f64, tris: &[[DVec3; 3]], tol: f64) -> BallView {
    if tris.is_empty() {
        return BallView::Clear;
    }
    let Some(cone) = Cone::new(x, c, r, tol) else {
        return BallView::Partial;
    };
    let mut clear = true;
    for t in tris {
        if cone.misses(t) {
            continue;
        }
        if cone.hidden_by(t) {
            return BallView::Hidden;
        }
        clear = false;
    }
    if clear {
        BallView::Clear
    } else {
        BallView::Partial
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::bvh::Bvh;
    use crate::geometry::sampling::Rng;

    fn quad(x0: f64, x1: f64, z0: f64, z1: f64, y: f64) -> Vec<[DVec3; 3]> {
        let (a, b, c, d) = (
            DVec3::new(x0, y, z0),
            DVec3::new(x1, y, z0),
            DVec3::new(x1, y, z1),
            DVec3::new(x0, y, z1),
        );
        vec![[a, b, c], [a, c, d]]
    }

    #[test]
    fn known_configurations() {
        let (x, c, r) = (DVec3::ZERO, DVec3::new(0.0, 2.0, 0.0), 0.2);
        let cases = [
            // a wide slab at mid height between: its first triangle alone holds the ball
            (quad(-1.0, 3.0, -3.0, 1.0, 1.0), BallView::Hidden),
            // a slab off to the side, in the shaft of the ball's box but outside its cone
            (quad(0.3, 1.0, -1.0, 1.0, 1.0), BallView::Clear),
            // the same slab beyond the ball
            (quad(-1.0, 1.0, -1.0, 1.0, 2.5), BallView::Clear),
            // half the cone covered
            (quad(0.0, 1.0, -1.0, 1.0, 1.0), BallView::Partial),
            // a square slab whose diagonal crosses the cone: each triangle holds part of the ball
            (quad(-1.0, 1.0, -1.0, 1.0, 1.0), BallView::Partial),
        ];
        for (k, (tris, want)) in cases.iter().enumerate() {
            assert_eq!(ball_view(x, c, r, tris, 1e-12), *want, "case {k}");
        }
        // nothing at all
        assert_eq!(ball_view(x, c, r, &[], 1e-12), BallView::Clear);
    }

    /// Random triangles and balls: where the answer is Clear no ray from x to a point of the
    /// ball is blocked, where Hidden every one is (the BVH's own ray test, 256 points each).
    #[test]
    fn answers_agree_with_rays_to_points_of_the_ball() {
        let mut rng = Rng::keyed(&[7]);
        let mut counts = [0usize; 3];
        for _ in 0..400 {
            let x = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) - 0.5;
            let c = DVec3::new(rng.next_f64() - 0.5, 3.0 + rng.next_f64(), rng.next_f64() - 0.5);
            let r = 0.05 + 0.3 * rng.next_f64();
            let tris: Vec<[DVec3; 3]> = (0..3)
                .map(|_| {
                    let o = DVec3::new(
                        2.0 * rng.next_f64() - 1.0,
                        0.5 + 2.0 * rng.next_f64(),
                        2.0 * rng.next_f64() - 1.0,
                    );
                    let s = 0.2 + 1.5 * rng.next_f64();
                    [0, 1, 2].map(|_| {
                        o + s * DVec3::new(rng.next_f64() - 0.5, 0.3 * (rng.next_f64() - 0.5), rng.next_f64() - 0.5)
                    })
                })
                .collect();
            let view = ball_view(x, c, r, &tris, 1e-12);
            counts[view as usize] += 1;
            // the ball's cube hidden by one triangle hides the ball too
            let cube: Vec<DVec3> = (0..8)
                .map(|k| c + r * DVec3::new([-1.0, 1.0][k & 1], [-1.0, 1.0][(k >> 1) & 1], [-1.0, 1.0][k >> 2]))
                .collect();
            let cube_hidden = tris.iter().any(|t| hides_points(x, t, &cube, 1e-12));
            if cube_hidden {
                assert_eq!(view, BallView::Hidden, "the cube is hidden but not its ball");
            }
            if view == BallView::Partial {
                continue;
            }
            let bvh = Bvh::build(&tris, &[1, 1, 1]);
            for _ in 0..256 {
                // a point of the ball, uniform in its cube and rejected outside
                let y = loop {
                    let q = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0 - 1.0;
                    if q.length_squared() <= 1.0 {
                        break c + r * q;
                    }
                };
                let blocked = bvh.occluded(x, y - x, 1e-9, 1.0, &[]);
                assert_eq!(
                    blocked,
                    view == BallView::Hidden,
                    "{view:?} but a ray disagrees: x {x}, c {c}, r {r}"
                );
            }
        }
        // every answer occurs
        assert!(counts.iter().all(|&k| k > 10), "{counts:?}");
    }
}
