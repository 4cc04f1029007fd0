//! Burial: whether points of a surface lie inside a closed object (under a block's foot, behind
//! the lowered light), so that the buried part of an element neither receives nor sends light.
//! A point is buried when most of three rays along and around the normal first meet the back
//! of a one-sided polygon (the third is cast only when the first two disagree). This stands in
//! for discontinuity meshing along contact lines; it needs closed objects to be one-sided
//! (two-sided materials opt out).

use super::bvh::Bvh;
use super::polygon::{bilinear, plane_basis};
use glam::DVec3;

/// Resolution of the burial mask of an element, per parameter direction.
pub const MASK: usize = 6;

/// The three burial directions at a surface with normal `n`: the normal and two tilted by 60°.
pub fn burial_directions(n: DVec3) -> [DVec3; 3] {
    let (u, _) = plane_basis(n);
    [
        n,
        n * 0.5 + u * 0.866_025_403_784_438_6,
        n * 0.5 - u * 0.866_025_403_784_438_6,
    ]
}

/// Whether the point x is buried inside a closed object: the majority of three rays
/// ([`burial_directions`]) first meet the back of a one-sided polygon (`own` ignored). The third
/// ray is cast only when the first two disagree. Returns the verdict and the rays cast.
pub fn buried_at(bvh: &Bvh, two_sided: &[bool], x: DVec3, dirs: &[DVec3; 3], own: u32, eps: f64) -> (bool, u64) {
    let vote = |d: DVec3| {
        bvh.closest_hit(x, d, eps, f64::INFINITY, &[own]).is_some_and(|h| {
            let tag = bvh.tag(h.prim) as usize;
            !h.front && !two_sided.get(tag).copied().unwrap_or(false)
        })
    };
    let (a, b) = (vote(dirs[0]), vote(dirs[1]));
    if a == b {
        (a, 2)
    } else {
        (vote(dirs[2]), 3)
    }
}

/// Which of a MASK × MASK grid of points of an element are buried inside a closed object
/// ([`buried_at`]). Returns the exposed fraction, the mask (None when nothing is buried) and
/// the rays cast.
pub fn burial_mask(
    bvh: &Bvh,
    two_sided: &[bool],
    quad: &[DVec3; 4],
    n: DVec3,
    own: u32,
    eps: f64,
) -> (f64, Option<Box<[bool; MASK * MASK]>>, u64) {
    let dirs = burial_directions(n);
    let mut mask = [false; MASK * MASK];
    let mut any = false;
    let mut total = 0.0;
    let mut open = 0.0;
    let mut rays = 0;
    for a in 0..MASK {
        for b in 0..MASK {
            let (x, jac) = bilinear(quad, (a as f64 + 0.5) / MASK as f64, (b as f64 + 0.5) / MASK as f64);
            let (buried, cast) = buried_at(bvh, two_sided, x, &dirs, own, eps);
            rays += cast;
            total += jac;
            if buried {
                mask[a * MASK + b] = true;
                any = true;
            } else {
                open += jac;
            }
        }
    }
    let frac = if total > 0.0 { open / total } else { 1.0 };
    (frac, if any { Some(Box::new(mask)) } else { None }, rays)
}

/// Whether the point (s, t) of an element is buried, by its mask (`None`: nothing is).
#[inline]
pub fn buried(mask: &Option<Box<[bool; MASK * MASK]>>, s: f64, t: f64) -> bool {
    match mask {
        None => false,
        Some(m) => {
            let a = ((s * MASK as f64) as usize).min(MASK - 1);
            let b = ((t * MASK as f64) as usize).min(MASK - 1);
            m[a * MASK + b]
        }
    }
}
