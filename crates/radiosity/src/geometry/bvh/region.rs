//! Region queries: the triangles that two conservative tests (one for boxes, one for
//! triangles) say may meet a region, and the segment test against such a list.

use glam::DVec3;

use super::kernels::Prepared;
use super::node::{dequant, quantum};
use super::traversal::{Stack, STACK_SIZE};
use super::types::Bvh;

impl Bvh {
    /// Whether some triangle whose tag is not in `ignore` may lie in a region, as two
    /// conservative tests tell: `may_box(min, max)` whether a subtree's box may meet it (false
    /// only when no point of the box is in the region) and `may_tri(vertices)` whether a
    /// triangle may. Returns at the first triangle `may_tri` accepts.
    pub fn any_in_region(
        &self,
        ignore: &[u32],
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(&[DVec3; 3]) -> bool,
    ) -> bool {
        self.walk_region(|t| ignore.contains(&t), may_box, |_, v| may_tri(v))
    }

    /// [`Bvh::any_in_region`] with the triangles to skip given by their tag: `skip(tag)` true
    /// leaves the triangle out (a luminaire's own triangles, say, of which there are many).
    pub fn any_in_region_skipping(
        &self,
        skip: impl Fn(u32) -> bool,
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(&[DVec3; 3]) -> bool,
    ) -> bool {
        self.walk_region(skip, may_box, |_, v| may_tri(v))
    }

    /// [`Bvh::any_in_region_skipping`] with each triangle's tag given to `may_tri` too.
    pub fn any_in_region_tagged(
        &self,
        skip: impl Fn(u32) -> bool,
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(u32, &[DVec3; 3]) -> bool,
    ) -> bool {
        self.walk_region(skip, may_box, |lane, v| may_tri(self.lane_tag[lane as usize], v))
    }

    /// The triangles of [`Bvh::any_in_region`], as handles for [`Bvh::occluded_among`], into
    /// `out` (cleared first): true when there are at most `max`; false, with `out` holding
    /// `max + 1` of them, when there are more.
    pub fn region_triangles(
        &self,
        ignore: &[u32],
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(&[DVec3; 3]) -> bool,
        max: usize,
        out: &mut Vec<u32>,
    ) -> bool {
        out.clear();
        !self.walk_region(
            |t| ignore.contains(&t),
            may_box,
            |lane, v| {
                if may_tri(v) {
                    out.push(lane);
                }
                out.len() > max
            },
        )
    }

    /// The vertices of the triangles of [`Bvh::any_in_region`] into `out` (cleared first), in
    /// the order the walk meets them (the same for the same tree and region): true when there
    /// are at most `max`; false, with `out` holding `max + 1` of them, when there are more.
    pub fn region_vertices(
        &self,
        ignore: &[u32],
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(&[DVec3; 3]) -> bool,
        max: usize,
        out: &mut Vec<[DVec3; 3]>,
    ) -> bool {
        out.clear();
        !self.walk_region(
            |t| ignore.contains(&t),
            may_box,
            |_, v| {
                if may_tri(v) {
                    out.push(*v);
                }
                out.len() > max
            },
        )
    }

    /// The input indices of the triangles of [`Bvh::any_in_region`] that `may_tri` accepts,
    /// each handed to `visit` in the order the walk meets them (the same for the same tree and
    /// region) until it returns true: false when `visit` stopped the walk.
    pub fn region_prims_until(
        &self,
        ignore: &[u32],
        may_box: impl Fn(DVec3, DVec3) -> bool,
        may_tri: impl Fn(&[DVec3; 3]) -> bool,
        mut visit: impl FnMut(u32) -> bool,
    ) -> bool {
        !self.walk_region(
            |t| ignore.contains(&t),
            may_box,
            |lane, v| may_tri(v) && visit(self.lane_prim[lane as usize]),
        )
    }

    /// The input indices of every triangle of [`Bvh::any_in_region`] into `out` (cleared first).
    pub fn region_prims(&self, ignore: &[u32], may_box: impl Fn(DVec3, DVec3) -> bool, out: &mut Vec<u32>) {
        out.clear();
        self.walk_region(
            |t| ignore.contains(&t),
            may_box,
            |lane, _| {
                out.push(self.lane_prim[lane as usize]);
                false
            },
        );
    }

    /// The triangles of `among` (handles from [`Bvh::region_triangles`]) that `may_tri` accepts,
    /// into `out` (cleared first), in order: for a region within the one `among` was found for,
    /// every triangle that may meet it, without walking the tree again.
    pub fn region_triangles_among(&self, among: &[u32], may_tri: impl Fn(&[DVec3; 3]) -> bool, out: &mut Vec<u32>) {
        out.clear();
        for &lane in among {
            let t = self.lane_tri(lane);
            let v = t.map(|p| DVec3::new(p[0], p[1], p[2]));
            if may_tri(&v) {
                out.push(lane);
            }
        }
    }

    /// Whether the segment t in (t_min, t_max) hits one of the triangles `among` (handles from
    /// [`Bvh::region_triangles`]), by the test of [`Bvh::occluded`]: the same answer as
    /// `occluded` whenever `among` holds every triangle the segment may hit.
    pub fn occluded_among(&self, among: &[u32], origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> bool {
        match Prepared::new(origin, dir, t_min, t_max) {
            Some(ray) => among
                .iter()
                .any(|&lane| ray.triangle(&self.lane_tri(lane), ray.t_max).is_some()),
            None => false,
        }
    }

    /// Walks the subtrees whose boxes `may_box` accepts and calls `visit(handle, vertices)` for
    /// each of their triangles whose tag `skip` does not leave out, until it returns true (then
    /// true).
    fn walk_region(
        &self,
        skip: impl Fn(u32) -> bool,
        may_box: impl Fn(DVec3, DVec3) -> bool,
        mut visit: impl FnMut(u32, &[DVec3; 3]) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = Stack::<u32, STACK_SIZE>::new();
        let mut ni = 0u32;
        loop {
            let n = &self.nodes[ni as usize];
            let scale = n.exp.map(quantum);
            for s in 0..8 {
                if n.used & (1 << s) == 0 {
                    continue;
                }
                let side = |k: usize, a: usize| dequant(n.origin[a], n.q[k][a][s], scale[a]) as f64;
                let lo = DVec3::new(side(0, 0), side(0, 1), side(0, 2));
                let hi = DVec3::new(side(1, 0), side(1, 1), side(1, 2));
                if !may_box(lo, hi) {
                    continue;
                }
                if n.leaves & (1 << s) != 0 {
                    let (first, k) = (n.child[s] as usize, n.count[s] as usize);
                    let verts = &self.verts[9 * first..9 * (first + k)];
                    for l in 0..k {
                        if skip(self.lane_tag[first + l]) {
                            continue;
                        }
                        let v: [DVec3; 3] = std::array::from_fn(|vi| {
                            DVec3::new(
                                verts[3 * vi * k + l],
                                verts[(3 * vi + 1) * k + l],
                                verts[(3 * vi + 2) * k + l],
                            )
                        });
                        if visit((first + l) as u32, &v) {
                            return true;
                        }
                    }
                } else {
                    stack.push(n.child[s]);
                }
            }
            match stack.pop() {
                Some(c) => ni = c,
                None => return false,
            }
        }
    }
}
