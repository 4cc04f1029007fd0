//! The receiver-row methods (`hemicube`, `hemisphere`): one row of F per receiver, seen from
//! the exposed point nearest the element's centre.

use super::{hemicube, hemisphere, Context};
use crate::geometry::burial::{buried, MASK};
use crate::geometry::polygon::bilinear;
use crate::geometry::sampling::Rng;
use crate::geometry::Bvh;
use crate::scene::{FormFactorMethod, FormFactorSettings};
use glam::DVec3;

/// The receiver-row methods: a hemicube or hemisphere at each element.
pub(super) struct RowMethod {
    method: FormFactorMethod,
    hemicube: Option<hemicube::Hemicube>,
    /// Element-level BVH (for the hemisphere), tagged by geometry id.
    elements_bvh: Option<(Bvh, Vec<u32>)>,
    /// Every element as a hemicube polygon (id = element index).
    polygons: Vec<(u32, [DVec3; 4])>,
    rays: usize,
    rotate: bool,
    seed: u64,
}

impl RowMethod {
    pub(super) fn new(ctx: &Context, settings: &FormFactorSettings) -> RowMethod {
        let el = ctx.el;
        let n = el.len();
        let method = settings.method;
        let elements_bvh = (method == FormFactorMethod::Hemisphere).then(|| {
            // the back side of a two-sided polygon is found through its front (see `row`)
            let (tris, tags, prim_element) = el.triangles(|i| !ctx.back[i], |i| el.geometry[i]);
            (Bvh::build(&tris, &tags), prim_element)
        });
        RowMethod {
            method,
            hemicube: (method == FormFactorMethod::Hemicube)
                .then(|| hemicube::Hemicube::new(settings.hemicube_resolution as usize)),
            elements_bvh,
            polygons: (0..n).map(|i| (i as u32, ctx.quads[i])).collect(),
            rays: settings.hemisphere_rays as usize,
            rotate: settings.hemicube_rotate,
            seed: settings.seed,
        }
    }

    /// The exposed point nearest the element's centre (parameter space), where the receiver sits.
    fn eye(ctx: &Context, i: usize) -> DVec3 {
        let mut best = (f64::INFINITY, (0.5, 0.5));
        if ctx.masks[i].is_some() {
            for a in 0..MASK {
                for b in 0..MASK {
                    let (s, t) = ((a as f64 + 0.5) / MASK as f64, (b as f64 + 0.5) / MASK as f64);
                    let d = (s - 0.5).powi(2) + (t - 0.5).powi(2);
                    if !buried(&ctx.masks[i], s, t) && d < best.0 {
                        best = (d, (s, t));
                    }
                }
            }
        }
        let (s, t) = best.1;
        let x = if ctx.masks[i].is_some() {
            bilinear(&ctx.quads[i], s, t).0
        } else {
            ctx.el.centroid[i]
        };
        x + ctx.el.normal[i] * ctx.eps
    }

    /// Row i of F into `out` as (j, F_ij); returns the rays cast.
    pub(super) fn row(
        &self,
        ctx: &Context,
        i: usize,
        scratch: &mut hemicube::HemicubeScratch,
        visible: &mut Vec<(u32, [DVec3; 4])>,
        out: &mut Vec<(u32, f64)>,
    ) -> u64 {
        out.clear();
        if ctx.exposed[i] <= 0.0 {
            return 0;
        }
        let el = ctx.el;
        let eye = Self::eye(ctx, i);
        let n = el.normal[i];
        let mut rng = Rng::keyed(&[self.seed, 0x0052_4f57, i as u64]);
        match self.method {
            FormFactorMethod::Hemicube => {
                let hc = self.hemicube.as_ref().expect("hemicube built for the hemicube method");
                let up = ctx.quads[i][1] - ctx.quads[i][0];
                let angle = if self.rotate {
                    rng.next_f64() * std::f64::consts::TAU
                } else {
                    0.0
                };
                // the receiver's own polygon cannot be seen; leaving it out also keeps the
                // neighbours on a slightly bent surface from shading the eye
                // a two-sided polygon's two sides lie in one plane: keep only the side facing
                // the eye, or the z-buffer may keep the other (a depth tie) and lose the light
                let own = el.geometry[i];
                visible.clear();
                visible.extend(self.polygons.iter().filter(|(j, _)| {
                    let j = *j as usize;
                    el.geometry[j] != own
                        && !(ctx.two_sided[el.geometry[j] as usize] && (el.centroid[j] - eye).dot(el.normal[j]) >= 0.0)
                }));
                hc.render_rotated(scratch, eye, n, up, angle, visible, out);
                out.retain(|&(j, _)| ctx.exposed[j as usize] > 0.0);
                0
            }
            _ => {
                let (bvh, prim_element) = self
                    .elements_bvh
                    .as_ref()
                    .expect("element BVH built for the hemisphere method");
                let map = |p: u32| Some(prim_element[p as usize]);
                let back = |p: u32, x: DVec3| ctx.twin_element(prim_element[p as usize] as usize, x);
                hemisphere::hemisphere_row_two_sided(
                    bvh,
                    &map,
                    &back,
                    eye,
                    n,
                    self.rays,
                    &mut rng,
                    &[el.geometry[i]],
                    ctx.eps,
                    out,
                );
                out.retain(|&(j, _)| ctx.exposed[j as usize] > 0.0);
                self.rays as u64
            }
        }
    }
}

impl Context<'_> {
    /// The element of the other side of element `e`'s two-sided polygon that contains `x`.
    fn twin_element(&self, e: usize, x: DVec3) -> Option<u32> {
        let el = self.el;
        let t = self.twin[el.surface[e] as usize]? as usize;
        let range = el.surface_start[t] as usize..el.surface_start[t + 1] as usize;
        let n = el.normal[range.start];
        range
            .clone()
            .find(|&k| {
                let p = &self.polys[k];
                (0..p.len()).all(|a| {
                    (p[(a + 1) % p.len()] - p[a]).cross(x - p[a]).dot(n) >= -1e-12 * self.diam[k] * self.diam[k]
                })
            })
            .map(|k| k as u32)
    }
}
