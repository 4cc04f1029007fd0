//! Rendering a solution: camera rays, radiosity lookup, tone mapping.
//!
//! Three modes:
//! - `direct`: at every camera hit, the direct light in closed form over the part of each
//!   emitter the point sees (direct.rs: exact shadows, no noise, independent of the mesh), plus
//!   the indirect light interpolated from the elements: their irradiance from reflected light,
//!   F (B − E), as the solver's own transport gives it, so the direct part is not counted
//!   twice, its vertex values corrected for the elements near each vertex (local.rs: corners
//!   and contacts). Radiance is (E + ρ (H_direct + H_indirect)) / π.
//! - `interpolate`: the hit's radiosity, interpolated bilinearly (quads) or barycentrically
//!   (triangles) from the element's vertex values; displayed radiance is B/π.
//! - `gather`: a final gather per camera sample (e.g. Lischinski, Tampieri & Greenberg 1993's
//!   "one-pass" reconstruction): the direct light as the direct mode computes it (direct.rs:
//!   exact shadows that do not depend on the mesh, the emitter tree's walk, photometric
//!   luminaires included), plus one cosine-weighted bounce that looks up the solved reflected
//!   radiosity B − E where the rays land.
//!
//! In the direct and interpolate modes, facets of one object that meet at less than
//! `render.crease_angle` are shaded as one smooth surface (smooth.rs): interpolated normals and
//! values shared across the vertices they have in common. The gather mode shades facets flat.

pub mod direct;
pub mod local;
pub mod seen;
pub mod smooth;

use crate::error::{Error, Result};
use crate::geometry::polygon::plane_basis;
use crate::geometry::sampling::{sample_cosine_hemisphere, Rng};
use crate::geometry::Bvh;
use crate::mesh::{vertex_values, Elements};
use crate::modeling::Surfaces;
use crate::progress::Progress;
use crate::scene::{Camera, RenderMode, RenderSettings, ToneMapping};
use direct::{DirectLight, Scratch, MAX_LUMINAIRES};
use glam::{DVec2, DVec3};
use local::LocalPass;
use rayon::prelude::*;
use smooth::Smoothing;

/// A linear RGB image of radiance (row-major, top row first).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// Three floats per pixel.
    pub rgb: Vec<f32>,
}

impl Image {
    /// Linear value of pixel (x, y), channel c.
    pub fn get(&self, x: u32, y: u32, c: usize) -> f32 {
        self.rgb[(y as usize * self.width as usize + x as usize) * 3 + c]
    }

    /// 8-bit sRGB after exposure (stops) and tone mapping.
    pub fn to_srgb8(&self, exposure: f64, tone: ToneMapping) -> Vec<u8> {
        let scale = 2f64.powf(exposure) as f32;
        self.rgb
            .iter()
            .map(|&v| {
                (srgb_encode(tone_map(v * scale, tone)) * 255.0 + 0.5)
                    .floor()
                    .clamp(0.0, 255.0) as u8
            })
            .collect()
    }
}

/// The tone-mapping curve: a linear value (after exposure) to a linear display value in [0, 1].
#[inline]
pub fn tone_map(v: f32, tone: ToneMapping) -> f32 {
    let x = v.max(0.0);
    match tone {
        ToneMapping::Clamp => x.min(1.0),
        ToneMapping::Reinhard => x / (1.0 + x),
        ToneMapping::Aces => ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0),
    }
}

/// The sRGB transfer function (IEC 61966-2-1).
#[inline]
pub fn srgb_encode(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Camera frame: ray through normalised image coordinates.
#[derive(Debug, Clone, Copy)]
pub struct CameraRays {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    tan_half: f64,
    aspect: f64,
    width: u32,
    height: u32,
}

impl CameraRays {
    /// Sets up the frame; fails when the camera looks along its up vector.
    pub fn new(c: &Camera) -> Result<CameraRays> {
        let forward = (c.look_at - c.eye).normalize_or_zero();
        let right = forward.cross(c.up).normalize_or_zero();
        if forward == DVec3::ZERO || right == DVec3::ZERO || c.width == 0 || c.height == 0 {
            return Err(Error::Invalid {
                message: "the camera has no valid frame (zero view direction, up along it, or zero resolution)".into(),
                hint: "choose camera.up not parallel to look_at − eye and a non-zero resolution".into(),
            });
        }
        Ok(CameraRays {
            eye: c.eye,
            forward,
            right,
            up: right.cross(forward),
            tan_half: (c.fov_y_deg.to_radians() / 2.0).tan(),
            aspect: c.width as f64 / c.height as f64,
            width: c.width,
            height: c.height,
        })
    }

    /// Origin and unit direction through pixel coordinates (px, py), (0,0) the top-left corner.
    pub fn ray(&self, px: f64, py: f64) -> (DVec3, DVec3) {
        let x = (2.0 * px / self.width as f64 - 1.0) * self.tan_half * self.aspect;
        let y = (1.0 - 2.0 * py / self.height as f64) * self.tan_half;
        (self.eye, (self.forward + self.right * x + self.up * y).normalize())
    }
}

/// Everything a camera sample needs to look up radiosity.
pub struct Lookup<'a> {
    el: &'a Elements,
    bvh: Bvh,
    prim_element: Vec<u32>,
    /// Display values per vertex and band.
    vertex: Vec<f64>,
    /// Reflected part (B − E) per vertex and band, for the gather bounce.
    vertex_reflected: Vec<f64>,
    two_sided_surface: Vec<bool>,
    diag: f64,
}

impl<'a> Lookup<'a> {
    /// Builds the element-level BVH and the vertex values of `display` (per element and band).
    pub fn new(el: &'a Elements, surfaces: &Surfaces, display: &[f64], exposed: &[f64]) -> Lookup<'a> {
        let (tris, tags, prim_element) = el.triangles(|_| true, |i| el.surface[i]);
        let reflected: Vec<f64> = display
            .iter()
            .zip(&el.emission)
            .map(|(b, e)| (b - e).max(0.0))
            .collect();
        Lookup {
            el,
            bvh: Bvh::build(&tris, &tags),
            prim_element,
            vertex: vertex_values(el, display, exposed),
            vertex_reflected: vertex_values(el, &reflected, exposed),
            two_sided_surface: surfaces
                .surfaces
                .iter()
                .map(|s| surfaces.two_sided[s.geometry as usize])
                .collect(),
            diag: surfaces.diagonal,
        }
    }

    /// Closest front-facing element hit: (element, point, interpolation weights per corner).
    fn hit(&self, o: DVec3, d: DVec3, ignore: &[u32]) -> Option<(usize, DVec3, [f64; 4])> {
        let eps = 1e-7 * self.diag.max(1e-300);
        let mut h = self.bvh.closest_hit(o, d, eps, f64::INFINITY, ignore)?;
        if !h.front {
            // a two-sided polygon: its back surface lies exactly under the front one
            let s = self.bvh.tag(h.prim);
            if !self.two_sided_surface[s as usize] {
                return None;
            }
            let mut ig = ignore.to_vec();
            ig.push(s);
            let t = h.t;
            h = self
                .bvh
                .closest_hit(o, d, t - 1e-6 * t.max(eps), t + 1e-6 * t.max(eps), &ig)?;
            if !h.front {
                return None;
            }
        }
        let e = self.prim_element[h.prim as usize] as usize;
        let p = o + d * h.t;
        Some((e, p, corner_weights(self.el, e, p)))
    }

    fn interpolate(values: &[f64], el: &Elements, e: usize, w: &[f64; 4], out: &mut [f64; 3]) {
        let bands = el.bands;
        let c = el.corners[e];
        *out = [0.0; 3];
        for k in 0..4 {
            if w[k] == 0.0 {
                continue;
            }
            let v = c[k] as usize;
            for (b, o) in out.iter_mut().enumerate().take(bands.min(3)) {
                *o += w[k] * values[v * bands + b];
            }
        }
        if bands == 1 {
            out[1] = out[0];
            out[2] = out[0];
        }
    }
}

/// Interpolation weights of the corners of element `e` at point `p` (on its plane).
fn corner_weights(el: &Elements, e: usize, p: DVec3) -> [f64; 4] {
    let q = el.quad(e);
    let n = el.normal[e];
    let (u, v) = plane_basis(n);
    let to2 = |x: DVec3| DVec2::new((x - q[0]).dot(u), (x - q[0]).dot(v));
    if el.is_triangle(e) {
        let (a, b, c, x) = (DVec2::ZERO, to2(q[1]), to2(q[2]), to2(p));
        let det = (b - a).perp_dot(c - a);
        if det == 0.0 {
            return [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0, 0.0];
        }
        let l1 = ((x - a).perp_dot(c - a) / det).clamp(0.0, 1.0);
        let l2 = ((b - a).perp_dot(x - a) / det).clamp(0.0, 1.0);
        let l0 = (1.0 - l1 - l2).max(0.0);
        let s = l0 + l1 + l2;
        return [l0 / s, l1 / s, l2 / s, 0.0];
    }
    let (s, t) = inverse_bilinear(to2(q[1]), to2(q[2]), to2(q[3]), to2(p));
    [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t]
}

/// (s, t) with p = a + s(b − a) + t(d − a) + st(a − b + c − d), a at the origin; clamped to [0,1]².
fn inverse_bilinear(b: DVec2, c: DVec2, d: DVec2, p: DVec2) -> (f64, f64) {
    let e = b;
    let f = d;
    let g = c - b - d;
    let h = p;
    let k2 = g.perp_dot(f);
    let k1 = e.perp_dot(f) + h.perp_dot(g);
    let k0 = h.perp_dot(e);
    let scale = e.length_squared().max(f.length_squared()).max(1e-300);
    let solve_s = |t: f64| {
        let den = e + g * t;
        let l = den.length_squared();
        if l > 0.0 {
            (h - f * t).dot(den) / l
        } else {
            0.5
        }
    };
    let t = if k2.abs() < 1e-12 * scale {
        if k1.abs() > 0.0 {
            -k0 / k1
        } else {
            0.5
        }
    } else {
        let w = (k1 * k1 - 4.0 * k0 * k2).max(0.0).sqrt();
        let t1 = (-k1 - w) / (2.0 * k2);
        let t2 = (-k1 + w) / (2.0 * k2);
        let inside = |t: f64| {
            let s = solve_s(t);
            (-1e-6..=1.0 + 1e-6).contains(&t) && (-1e-6..=1.0 + 1e-6).contains(&s)
        };
        if inside(t1) {
            t1
        } else if inside(t2) {
            t2
        } else if (t1 - 0.5).abs() < (t2 - 0.5).abs() {
            t1
        } else {
            t2
        }
    };
    (solve_s(t).clamp(0.0, 1.0), t.clamp(0.0, 1.0))
}

/// How far the first samples of a pixel may disagree, or its mean differ from a neighbour's,
/// before it gets `render.edge_samples` more: as a share of the larger luminance (a tenth: far
/// above what a smooth gradient makes across one pixel, well below an edge between two
/// surfaces or a shadow's edge).
pub const EDGE_CONTRAST: f64 = 0.1;

/// Sub-pixel position `k` of `count`: jittered in cell k of a `g × g` grid when `count` is a
/// square, else uniform.
fn stratum(k: u32, count: u32, rng: &mut Rng) -> (f64, f64) {
    let g = (count as f64).sqrt() as u32;
    if g * g == count {
        (
            ((k % g) as f64 + rng.next_f64()) / g as f64,
            ((k / g) as f64 + rng.next_f64()) / g as f64,
        )
    } else {
        (rng.next_f64(), rng.next_f64())
    }
}

/// What a render needs besides the solution.
pub struct RenderInput<'a> {
    pub camera: &'a Camera,
    pub settings: &'a RenderSettings,
    pub elements: &'a Elements,
    pub surfaces: &'a Surfaces,
    /// Values to display per element and band (e.g. [`crate::solve::Solution::display_radiosity`]).
    pub radiosity: &'a [f64],
    /// Exposed fraction per element (from the form factors), for the vertex averages.
    pub exposed: &'a [f64],
    /// Emission per surface and band (for the direct and gather modes' direct light).
    pub surface_emission: Vec<Vec<f64>>,
    /// The scene's photometric luminaires (for the direct and gather modes' direct light).
    pub luminaires: &'a [crate::photometry::luminaire::Luminaire],
    /// The irradiance from reflected light per element and band, F (B − E), for the direct
    /// mode ([`crate::solve::Solution::indirect_irradiance`]); `None` estimates it per element
    /// from the values, as (B − E) / ρ less the direct light at the element's centre.
    pub indirect: Option<&'a [f64]>,
    pub seed: u64,
}

/// Renders the image (linear radiance).
pub fn render(input: &RenderInput, progress: &dyn Progress) -> Result<Image> {
    let el = input.elements;
    check_input(input)?;
    let cam = CameraRays::new(input.camera)?;
    let mut lookup = Lookup::new(el, input.surfaces, input.radiosity, input.exposed);
    // the gather mode shades flat: no smoothing to build there
    let smooth = (input.settings.mode != RenderMode::Gather)
        .then(|| Smoothing::new(el, input.surfaces, input.settings.crease_angle));
    if let (RenderMode::Interpolate, Some(smooth)) = (input.settings.mode, &smooth) {
        lookup.vertex = smooth.values(el, &lookup.vertex);
    }
    let (w, h) = (input.camera.width, input.camera.height);
    let spp = input.settings.samples_per_pixel.max(1);
    let edge = input.settings.edge_samples;
    let gather = (input.settings.mode == RenderMode::Gather)
        .then(|| DirectLight::new(input.surfaces, &input.surface_emission).with_photometric(input.luminaires));
    let mut direct = None;
    if let (RenderMode::Direct, Some(smooth)) = (input.settings.mode, &smooth) {
        let emitting = input
            .surface_emission
            .iter()
            .filter(|e| e.iter().any(|&v| v > 0.0))
            .count();
        let objects = if input.settings.direct_any_objects {
            0
        } else {
            emitting_objects(input.surfaces, &input.surface_emission)
        };
        if mode_used(RenderMode::Direct, emitting, objects) != RenderMode::Direct {
            progress.message(&if emitting > MAX_LUMINAIRES {
                format!("render: {emitting} emitting polygons are more than the direct mode takes ({MAX_LUMINAIRES}); interpolating the solution instead")
            } else {
                format!("render: {objects} emitting objects are more than the direct mode takes by default ({MAX_DIRECT_OBJECTS}); interpolating the solution instead")
            });
        } else {
            let light = DirectLight::new(input.surfaces, &input.surface_emission).with_photometric(input.luminaires);
            let indirect = match input.indirect {
                Some(h) => h.to_vec(),
                None => estimated_indirect(el, &light, input.radiosity),
            };
            let reflected: Vec<f64> = input.radiosity.iter().zip(&el.emission).map(|(b, e)| b - e).collect();
            let pass = LocalPass::new(
                el,
                &indirect,
                &reflected,
                input.exposed,
                (&lookup.bvh, &lookup.prim_element, &lookup.two_sided_surface),
                &light,
                lookup.diag,
            );
            let far = smooth.values(el, &pass.far);
            direct = Some((light, pass, far, smooth));
        }
    }

    // Step: pixels, one row per task, stratified samples per pixel
    progress.start("render", h as u64);
    let shade = |x: usize, y: usize, jx: f64, jy: f64, rng: &mut Rng, scratch: &mut Scratch| {
        let (o, d) = cam.ray(x as f64 + jx, y as f64 + jy);
        if let Some(light) = &gather {
            gather_sample(&lookup, light, input, (o, d), rng, scratch)
        } else if let Some((light, pass, far, smooth)) = &direct {
            direct_sample(&lookup, light, (pass, far), (smooth, input.surfaces), o, d, scratch)
        } else {
            match lookup.hit(o, d, &[]) {
                Some((e, _, wts)) => {
                    let mut v = [0.0; 3];
                    Lookup::interpolate(&lookup.vertex, el, e, &wts, &mut v);
                    v
                }
                None => [0.0; 3],
            }
        }
    };
    // `count` stratified samples of pixel (x, y) from the stream `key`: their sum, and the
    // least and largest luminance among them
    let samples = |x: usize, y: usize, count: u32, key: u64, scratch: &mut Scratch| {
        let mut rng = Rng::keyed(&[input.seed, key, x as u64, y as u64]);
        let mut acc = [0.0f64; 3];
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for k in 0..count {
            let (jx, jy) = stratum(k, count, &mut rng);
            let l = shade(x, y, jx, jy, &mut rng, scratch);
            let v = l[0] + l[1] + l[2];
            (lo, hi) = (lo.min(v), hi.max(v));
            for c in 0..3 {
                acc[c] += l[c];
            }
        }
        (acc, lo, hi)
    };
    // Step: every pixel's first samples, one row per task
    let (wu, hu) = (w as usize, h as usize);
    let mut first = vec![([0.0f64; 3], 0.0f64, 0.0f64); wu * hu];
    first.par_chunks_mut(wu).enumerate().try_for_each(|(y, row)| {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let mut scratch = Scratch::default();
        for (x, px) in row.iter_mut().enumerate() {
            *px = samples(x, y, spp, 0x0050_4958_454c, &mut scratch);
        }
        progress.advance(1);
        Ok(())
    })?;
    // Step: more samples where an edge crosses a pixel: its first samples disagree, or its
    // mean differs from a neighbour's (an edge the first samples all missed)
    let mean = |i: usize| (first[i].0[0] + first[i].0[1] + first[i].0[2]) / spp as f64;
    let crossed = |x: usize, y: usize| {
        let i = y * wu + x;
        let (_, lo, hi) = first[i];
        if spp > 1 && hi - lo > EDGE_CONTRAST * hi {
            return true;
        }
        let m = mean(i);
        (y.saturating_sub(1)..(y + 2).min(hu)).any(|yy| {
            (x.saturating_sub(1)..(x + 2).min(wu)).any(|xx| {
                let n = mean(yy * wu + xx);
                (n - m).abs() > EDGE_CONTRAST * n.max(m)
            })
        })
    };
    let mut rgb = vec![0f32; wu * hu * 3];
    rgb.par_chunks_mut(wu * 3).enumerate().try_for_each(|(y, row)| {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let mut scratch = Scratch::default();
        for x in 0..wu {
            let (mut acc, _, _) = first[y * wu + x];
            let mut count = spp;
            if edge > 0 && crossed(x, y) {
                let (more, _, _) = samples(x, y, edge, 0x0045_4447_4553, &mut scratch);
                for c in 0..3 {
                    acc[c] += more[c];
                }
                count += edge;
            }
            for c in 0..3 {
                row[x * 3 + c] = (acc[c] / count as f64 / std::f64::consts::PI) as f32;
            }
        }
        Ok(())
    })?;
    progress.finish();
    Ok(Image {
        width: w,
        height: h,
        rgb,
    })
}

/// The mode an image is made in: `mode`, except that the direct mode interpolates the solution
/// instead above [`MAX_LUMINAIRES`] emitting polygons (the emitter tree's memory) or above
/// [`MAX_DIRECT_OBJECTS`] emitting objects (the walk's cost, which grows with the luminaires).
pub fn mode_used(mode: RenderMode, emitting_polygons: usize, emitting_objects: usize) -> RenderMode {
    if mode == RenderMode::Direct && (emitting_polygons > MAX_LUMINAIRES || emitting_objects > MAX_DIRECT_OBJECTS) {
        RenderMode::Interpolate
    } else {
        mode
    }
}

/// The most emitting objects (luminaires: a lamp of any number of polygons is one) an image is
/// made of in the direct mode by default. The walk of the emitter tree proves most far
/// luminaires wholly seen or wholly hidden cheaply, but a luminaire in another room that no
/// single triangle hides still costs each point a region query and a clip: a generated office of
/// 25 rooms (50 ceiling lamps) took 91 s to render at 640×480 in the direct mode against
/// 2.2 s interpolated, both on two loaded cores (docs/performance.md, "Images: many emitting
/// polygons").
pub const MAX_DIRECT_OBJECTS: usize = 16;

/// The number of distinct objects among the surfaces that emit in some band.
pub fn emitting_objects(surfaces: &Surfaces, surface_emission: &[Vec<f64>]) -> usize {
    let mut objects: Vec<usize> = surfaces
        .surfaces
        .iter()
        .zip(surface_emission)
        .filter(|(_, e)| e.iter().any(|&v| v > 0.0))
        .map(|(s, _)| s.object)
        .collect();
    objects.sort_unstable();
    objects.dedup();
    objects.len()
}

/// The checks of [`render`]'s input: one or three bands, the image size, the sample counts.
fn check_input(input: &RenderInput) -> Result<()> {
    let el = input.elements;
    if el.bands != 1 && el.bands != 3 {
        return Err(Error::Invalid {
            message: format!("cannot make an image of {} colour bands", el.bands),
            hint: "give reflectance and emission as one value or three (RGB)".into(),
        });
    }
    if let Some(message) = Camera::size_problem(input.camera.width as u64, input.camera.height as u64) {
        return Err(Error::Invalid {
            message,
            hint: format!("give a width and height from 1 to {} pixels", Camera::MAX_SIDE),
        });
    }
    for (name, value, max) in input.settings.counts() {
        if let Some(message) = crate::scene::count_problem(&format!("render.{name}"), value as u64, max as u64) {
            return Err(Error::Invalid {
                message,
                hint: format!("give render.{name} from 1 to {max}"),
            });
        }
    }
    Ok(())
}

/// Radiosity (not yet divided by π) seen along one camera ray, by final gather.
fn gather_sample(
    lookup: &Lookup,
    light: &DirectLight,
    input: &RenderInput,
    (o, d): (DVec3, DVec3),
    rng: &mut Rng,
    scratch: &mut Scratch,
) -> [f64; 3] {
    let el = input.elements;
    let Some((e, p, _)) = lookup.hit(o, d, &[]) else {
        return [0.0; 3];
    };
    let bands = el.bands;
    let rho = |b: usize| el.reflectance[e * bands + b.min(bands - 1)];
    let emit = |b: usize| el.emission[e * bands + b.min(bands - 1)];
    let n = el.normal[e];
    let surf = el.surface[e];
    let geom = el.geometry[e];
    let eps = 1e-7 * lookup.diag.max(1e-300);
    let x = p + n * eps;
    // Step: direct light as in the direct mode: each luminaire's closed form over the part of it
    // the point sees (direct.rs), the photometric luminaires' too
    let irradiance = light.irradiance(x, n, geom, surf, scratch);
    // Step: one gathered bounce of the solved reflected radiosity
    let rays = input.settings.gather_rays.max(1);
    let (tu, tv) = plane_basis(n);
    let mut indirect = [0.0f64; 3];
    for k in 0..rays {
        let u1 = (k as f64 + rng.next_f64()) / rays as f64;
        let l = sample_cosine_hemisphere(u1, rng.next_f64());
        let dir = tu * l.x + tv * l.y + n * l.z;
        if let Some((e2, _, w2)) = lookup.hit(x, dir, &[surf]) {
            let mut v = [0.0; 3];
            Lookup::interpolate(&lookup.vertex_reflected, el, e2, &w2, &mut v);
            for c in 0..3 {
                indirect[c] += v[c];
            }
        }
    }
    let mut out = [0.0; 3];
    for c in 0..3 {
        out[c] = emit(c) + rho(c) * (irradiance[c] + indirect[c] / rays as f64);
    }
    out
}

/// Radiosity (not yet divided by π) seen along one camera ray in the direct mode: the hit's
/// emission plus its reflectance times the direct light there and the interpolated irradiance
/// from reflected light.
fn direct_sample(
    lookup: &Lookup,
    light: &DirectLight,
    (pass, far): (&LocalPass, &[f64]),
    (smooth, surfaces): (&Smoothing, &Surfaces),
    o: DVec3,
    d: DVec3,
    scratch: &mut Scratch,
) -> [f64; 3] {
    let Some((e, p, wts)) = lookup.hit(o, d, &[]) else {
        return [0.0; 3];
    };
    let el = lookup.el;
    let bands = el.bands;
    let x = p + el.normal[e] * (1e-7 * lookup.diag.max(1e-300));
    let n = smooth.shading_normal(el, surfaces, e, p);
    let h = light.irradiance(x, n, el.geometry[e], el.surface[e], scratch);
    let hi = pass.irradiance(el, far, (e, x, n), &wts, &mut scratch.near);
    let mut out = [0.0; 3];
    for c in 0..3 {
        let k = e * bands + c.min(bands - 1);
        out[c] = el.emission[k] + el.reflectance[k] * (h[c] + hi[c]);
    }
    out
}

/// The irradiance from reflected light per element and band when the solver gave none:
/// (B − E) / ρ less the direct light at the element's centre (zero where ρ = 0 or below zero).
fn estimated_indirect(el: &Elements, light: &DirectLight, radiosity: &[f64]) -> Vec<f64> {
    let bands = el.bands;
    let mut out = vec![0.0; el.len() * bands];
    out.par_chunks_mut(bands).enumerate().for_each(|(e, h)| {
        let mut scratch = Scratch::default();
        let n = el.normal[e];
        let x = el.centroid[e] + n * 1e-9;
        let hd = light.irradiance(x, n, el.geometry[e], el.surface[e], &mut scratch);
        for b in 0..bands {
            let k = e * bands + b;
            let rho = el.reflectance[k];
            if rho > 0.0 {
                h[b] = ((radiosity[k] - el.emission[k]) / rho - hd[b.min(2)]).max(0.0);
            }
        }
    });
    out
}
