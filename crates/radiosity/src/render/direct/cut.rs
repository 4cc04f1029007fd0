//! The walk of the emitter tree per shading point (the module documentation of
//! [`super`] gives the rules): which nodes are taken as one source, their unoccluded irradiance
//! and their visible fraction.
//!
//! Source: Walter et al. (2005), "Lightcuts": a cut of the light tree per point, each node of it
//! standing for its lights; here a node stands for its polygons only where its visibility is
//! proven (ball.rs: no triangle in the shaft from the point to it can block it, or one hides it
//! all; the shaft of Haines & Wallace 1991), and its unoccluded light comes from a finer cut
//! ([`super::FAR_FIELD`]). No shadow ray is cast for a node, so the walk's only error is the
//! far field's.

use super::ball::{hides_points, BallView, Cone};
use super::{DirectLight, Scratch, CLUSTER_RATIO, FAR_FIELD, HIDDEN_RATIO, MAX_PARTIAL, MIN_CLUSTER};
use crate::geometry::shaft::Shaft;
use glam::DVec3;
use std::cell::Cell;

impl DirectLight {
    /// Irradiance per RGB band at x (unit normal n) on geometry `own` of surface `surface`: the
    /// emitting polygons' light by the walk of the emitter tree (a polygon does not light its
    /// own surface), plus the photometric luminaires' I cos θ / d² where a shadow ray reaches
    /// them (per point of an area luminaire's opening).
    pub fn irradiance(&self, x: DVec3, n: DVec3, own: u32, surface: u32, scratch: &mut Scratch) -> [f64; 3] {
        let mut h = [self.photometric_irradiance(x, n, own); 3];
        if self.tree.nodes.is_empty() {
            return h;
        }
        let mut stack = std::mem::take(&mut scratch.stack);
        stack.clear();
        stack.push(0);
        while let Some(i) = stack.pop() {
            let node = &self.tree.nodes[i as usize];
            let rel = node.relation(x, n);
            if rel.dark {
                continue;
            }
            // Step: a single polygon, clipped by its occluders
            let Some([left, right]) = node.children else {
                let lum = &self.luminaires[self.tree.order[node.first as usize] as usize];
                if lum.surface != surface {
                    let f = self.visible_factor(lum, x, n, own, scratch);
                    if f > 0.0 {
                        for c in 0..3 {
                            h[c] += lum.emission[c] * f;
                        }
                    }
                }
                continue;
            };
            // Step: a far part of one luminaire as one source: nothing where one triangle hides
            // it, its unoccluded light where nothing can block it, else its children
            let one_source =
                node.group != super::tree::MIXED && node.count >= MIN_CLUSTER && rel.ratio <= CLUSTER_RATIO;
            if one_source {
                match self.node_view(i, x, n, own) {
                    BallView::Hidden => continue,
                    BallView::Clear => {
                        let u = self.unoccluded(i, x, n, surface, &mut scratch.inner);
                        for c in 0..3 {
                            h[c] += u[c];
                        }
                        continue;
                    }
                    BallView::Partial => {}
                }
            } else if node.count >= MIN_CLUSTER
                && rel.ratio <= HIDDEN_RATIO
                && self.node_view(i, x, n, own) == BallView::Hidden
            {
                // Step: any other node (several luminaires) nothing where one triangle hides it
                continue;
            }
            // Step: else its children, the left one first
            stack.push(right);
            stack.push(left);
        }
        scratch.stack = stack;
        h
    }

    /// The unoccluded irradiance per band at x (normal n) of node `root`'s polygons: the far
    /// field of every node within [`FAR_FIELD`] where no clamp is active, the closed form of the
    /// polygons elsewhere (none of surface `surface`).
    fn unoccluded(&self, root: u32, x: DVec3, n: DVec3, surface: u32, stack: &mut Vec<u32>) -> [f64; 3] {
        let mut h = [0.0; 3];
        stack.clear();
        let mut add = |e: [f64; 3]| {
            for c in 0..3 {
                h[c] += e[c].max(0.0);
            }
        };
        stack.push(root);
        while let Some(i) = stack.pop() {
            let node = &self.tree.nodes[i as usize];
            let rel = node.relation(x, n);
            if rel.dark {
                continue;
            }
            match node.children {
                None => {
                    let lum = &self.luminaires[self.tree.order[node.first as usize] as usize];
                    if lum.surface == surface {
                        continue;
                    }
                    if let Some((_, f)) = lum.source.seen_from(x, n) {
                        add(lum.emission.map(|e| e * f));
                    }
                }
                Some(_) if rel.clamp_free && rel.ratio <= FAR_FIELD => add(node.far_field(x, n)),
                Some([left, right]) => {
                    stack.push(right);
                    stack.push(left);
                }
            }
        }
        h
    }

    /// How node `i` is seen from x (normal n, on geometry `own`) past the triangles in the
    /// shaft from x to its box (ball.rs): Hidden when one of them holds the node's bounding ball
    /// or box in its shadow; Clear when none can meet a segment from x to its ball (the
    /// luminaire's own triangles do not count when it is convex, nor do triangles wholly below
    /// x's tangent plane); else Partial, also when more than [`MAX_PARTIAL`] triangles may
    /// block part of it. For a node of several luminaires only Hidden is asked for, and no
    /// luminaire's triangles count.
    fn node_view(&self, i: u32, x: DVec3, n: DVec3, own: u32) -> BallView {
        let node = &self.tree.nodes[i as usize];
        let lo = node.lo.min(x);
        let hi = node.hi.max(x);
        let tol = 1e-12 * (hi - lo).length();
        let Some(cone) = Cone::new(x, node.centre, node.radius, tol) else {
            return BallView::Partial;
        };
        let shaft = Shaft::between((x, x), (node.lo, node.hi), tol);
        let corners: [DVec3; 8] = std::array::from_fn(|k| {
            DVec3::new(
                if k & 1 == 0 { node.lo.x } else { node.hi.x },
                if k & 2 == 0 { node.lo.y } else { node.hi.y },
                if k & 4 == 0 { node.lo.z } else { node.hi.z },
            )
        });
        let below = |p: DVec3| n.dot(p - x) <= tol;
        let mixed = node.group == super::tree::MIXED;
        let skip = |tag: u32| {
            tag == own
                || match self.geometry_group.get(tag as usize) {
                    Some(&g) if g != super::tree::MIXED => mixed || (node.convex && g == node.group),
                    _ => false,
                }
        };
        let box_below = |bl: DVec3, bh: DVec3| {
            let top = DVec3::new(
                if n.x > 0.0 { bh.x } else { bl.x },
                if n.y > 0.0 { bh.y } else { bl.y },
                if n.z > 0.0 { bh.z } else { bl.z },
            );
            below(top)
        };
        let (hidden, partial) = (Cell::new(false), Cell::new(0usize));
        // a convex luminaire hides the node wholly where its inscribed ball does
        let luminaire_hides = |tag: u32| {
            let g = self
                .geometry_group
                .get(tag as usize)
                .copied()
                .unwrap_or(super::tree::MIXED);
            self.inner_balls
                .get(&g)
                .is_some_and(|&(o, q)| super::ball_in_shadow_of_ball(x, node.centre, node.radius, o, q))
        };
        self.bvh.any_in_region_tagged(
            skip,
            |bl, bh| shaft.may_meet_box(bl, bh) && !box_below(bl, bh) && !cone.misses_box(bl, bh),
            |tag, t| {
                if !shaft.may_meet_triangle(t) || t.iter().all(|&p| below(p)) || cone.misses(t) {
                    return false;
                }
                if cone.hidden_by(t) || hides_points(x, t, &corners, tol) || luminaire_hides(tag) {
                    hidden.set(true);
                    return true;
                }
                partial.set(partial.get() + 1);
                partial.get() > MAX_PARTIAL
            },
        );
        if hidden.get() {
            BallView::Hidden
        } else if partial.get() == 0 && !mixed {
            BallView::Clear
        } else {
            BallView::Partial
        }
    }
}
