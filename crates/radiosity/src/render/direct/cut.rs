//! The walk of the emitter tree per shading point (the module documentation of
//! [`super`] gives the rules): which nodes are taken as one source, their unoccluded irradiance
//! and their visible fraction.
//!
//! Source: Walter et al. (2005), "Lightcuts": a cut of the light tree per point, each node of it
//! standing for its lights; here the cut's visibility is decided per node (a clear shaft,
//! Haines & Wallace 1991, or stratified rays) and its unoccluded light by a finer cut
//! ([`super::FAR_FIELD`]).

use super::{DirectLight, Scratch, CLUSTER_RATIO, FAR_FIELD, MIN_CLUSTER, SHADOW_RAYS};
use crate::geometry::sampling::Rng;
use crate::geometry::shaft::Shaft;
use glam::DVec3;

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
            // Step: a far part of one luminaire as one source, unless its rays disagree
            if node.group != super::tree::MIXED && node.count >= MIN_CLUSTER && rel.ratio <= CLUSTER_RATIO {
                let u = self.unoccluded(i, x, n, surface, &mut scratch.inner, &mut scratch.cut);
                if u.iter().all(|&v| v <= 0.0) {
                    continue;
                }
                if let Some(v) = self.cluster_visible(i, x, n, own, &scratch.cut) {
                    for c in 0..3 {
                        h[c] += u[c] * v;
                    }
                    continue;
                }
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
    /// polygons elsewhere (none of surface `surface`); the nodes of that cut with their share
    /// (mean over the bands) into `cut`.
    fn unoccluded(
        &self,
        root: u32,
        x: DVec3,
        n: DVec3,
        surface: u32,
        stack: &mut Vec<u32>,
        cut: &mut Vec<(u32, f64)>,
    ) -> [f64; 3] {
        let mut h = [0.0; 3];
        cut.clear();
        stack.clear();
        let mut add = |i: u32, e: [f64; 3]| {
            let mean = (e[0] + e[1] + e[2]) / 3.0;
            if mean > 0.0 {
                cut.push((i, mean));
                for c in 0..3 {
                    h[c] += e[c];
                }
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
                        add(i, lum.emission.map(|e| e * f));
                    }
                }
                Some(_) if rel.clamp_free && rel.ratio <= FAR_FIELD => add(i, node.far_field(x, n)),
                Some([left, right]) => {
                    stack.push(right);
                    stack.push(left);
                }
            }
        }
        h
    }

    /// The visible fraction of node `i` from x (normal n, on geometry `own`): 1 when nothing
    /// that may block lies in the shaft from x to the node's box (the luminaire's own triangles
    /// do not count when it is convex, nor do triangles wholly below x's tangent plane); else 1
    /// when [`SHADOW_RAYS`] rays to points stratified over the `cut` of its unoccluded light all
    /// reach it, and `None` (open the node) when some do not.
    fn cluster_visible(&self, i: u32, x: DVec3, n: DVec3, own: u32, cut: &[(u32, f64)]) -> Option<f64> {
        let node = &self.tree.nodes[i as usize];
        // Step: the shaft
        let lo = node.lo.min(x);
        let hi = node.hi.max(x);
        let tol = 1e-12 * (hi - lo).length();
        let shaft = Shaft::between((x, x), (node.lo, node.hi), tol);
        let below = |p: DVec3| n.dot(p - x) <= tol;
        let skip = |tag: u32| tag == own || (node.convex && self.geometry_group.get(tag as usize) == Some(&node.group));
        let box_below = |bl: DVec3, bh: DVec3| {
            let top = DVec3::new(
                if n.x > 0.0 { bh.x } else { bl.x },
                if n.y > 0.0 { bh.y } else { bl.y },
                if n.z > 0.0 { bh.z } else { bl.z },
            );
            below(top)
        };
        let blocked = self.bvh.any_in_region_skipping(
            skip,
            |bl, bh| shaft.may_meet_box(bl, bh) && !box_below(bl, bh),
            |t| shaft.may_meet_triangle(t) && !t.iter().all(|&p| below(p)),
        );
        if !blocked {
            return Some(1.0);
        }
        // Step: stratified rays over the cut
        self.cluster_rays(i, x, n, own, cut)
    }

    /// Whether [`SHADOW_RAYS`] rays from x over `cut` all reach node `i` (Some(1)); `None` when
    /// some do not. A ray goes to a point y of cut node j drawn with
    /// probability share_j / Σ share × (its power density over j's power); rays to points
    /// below x's horizon or on polygons facing away do not count.
    fn cluster_rays(&self, i: u32, x: DVec3, n: DVec3, own: u32, cut: &[(u32, f64)]) -> Option<f64> {
        let mut rng = Rng::keyed(&[0x434c_5553, x.x.to_bits(), x.y.to_bits(), x.z.to_bits(), i as u64]);
        let total_share: f64 = cut.iter().map(|c| c.1).sum();
        let (mut seen, mut hidden) = (false, false);
        let (mut j, mut below) = (0, 0.0);
        for k in 0..SHADOW_RAYS {
            // Step: the cut node, stratified by share
            let u = (k as f64 + rng.next_f64()) / SHADOW_RAYS as f64 * total_share;
            while j + 1 < cut.len() && below + cut[j].1 <= u {
                below += cut[j].1;
                j += 1;
            }
            let ni = cut[j].0;
            let node = &self.tree.nodes[ni as usize];
            // Step: a polygon of it by power, a point of that by area
            let (first, count) = (node.first as usize, node.count as usize);
            let cum = &self.tree.cum[first..=first + count];
            let v = cum[0] + rng.next_f64() * (cum[count] - cum[0]);
            let p = cum[1..].partition_point(|&c| c <= v).min(count - 1);
            let width = cum[p + 1] - cum[p];
            let u0 = if width > 0.0 {
                ((v - cum[p]) / width).clamp(0.0, 1.0)
            } else {
                0.5
            };
            let lum = &self.luminaires[self.tree.order[first + p] as usize];
            let y = lum.sample(u0, rng.next_f64(), rng.next_f64());
            let d = y - x;
            let r2 = d.length_squared();
            if n.dot(d) <= 0.0 || lum.source.normal.dot(d) >= 0.0 || r2 <= 0.0 {
                continue;
            }
            if self.bvh.occluded(x, d, 1e-9, 1.0 - 1e-9, &[own, lum.geometry]) {
                hidden = true;
            } else {
                seen = true;
            }
            if seen && hidden {
                return None;
            }
        }
        // all hidden is no proof of an umbra (a sliver past an edge that no ray met): open it
        (!hidden).then_some(1.0)
    }
}
