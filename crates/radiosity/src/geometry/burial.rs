//! Burial: whether points of a surface lie inside a closed object (under a block's foot, behind
//! the lowered light), so that the buried part of an element neither receives nor sends light.
//! A point is buried when each of three rays along and around the normal first meets the back
//! of a one-sided polygon, and four grazing rays, 80° from the normal on both sides of both
//! tangents, do too; the rays are cast in that order and stop at the first that does not. This stands in for
//! discontinuity meshing along contact lines; it needs closed objects to be one-sided
//! (two-sided materials opt out).
//!
//! Invariant: only a closed one-sided shell buries. A point under an open one-sided surface (a
//! screen between two plates, a shelf) sees past its edges along the grazing rays, so it stays
//! exposed and merely shadowed: without the grazing rays it was counted buried, the element's
//! exposed area shrank, and its view factors came out non-reciprocal (0.110 from the lower of
//! two unit plates against 0.092 back, under a one-sided half screen). A closed shell in contact
//! with a surface (the blocks on the floor, whose bottom is the floor itself) meets every grazing
//! ray from the inside.
//!
//! Every ray must agree, since one ray that meets the front of a surface or escapes shows that
//! the point is not inside a closed shell. A majority of the three would bury a floor inside
//! four walls that face outwards, under a sky panel: along the normal it sees the sky, but the
//! rays at 60° and 80° meet the walls' backs, and the floor would get no light at all.
//! A crack that one ray slips through now leaves a buried point exposed (it then gathers what
//! that crack lets in); exposed points cost one ray instead of two.
//!
//! A pure emitter (it emits and reflects nothing, as a sky panel) is never buried: the callers
//! skip it ([`pure_emitter`]; `formfactor` for elements, the hierarchical tree for roots). A
//! sky panel laid just above a roof whose top is the back of one-sided vaults (Sponza's) meets
//! backs along every burial ray, since the grazing rays reach the roof long before its edges;
//! yet it lights the courtyard through the opening at a slant. Counted buried, its slanting
//! light was dropped (a floor under a wide sky seen through a slot lost 18.5% of its light).
//! Such a surface only sends light, so its exposed area weighs nothing it receives, and the light
//! it sends from a part truly inside a closed object meets that object's inside anyway. A
//! surface that also reflects keeps its burial: an emitting floor under a block (a furnace)
//! must not gather over the part the block covers.

use super::bvh::Bvh;
use super::polygon::{bilinear, plane_basis};
use glam::DVec3;

/// Whether a surface with this emission and reflectance (one value per band) emits and
/// reflects nothing: it is never buried (see the module doc).
pub fn pure_emitter(emission: &[f64], reflectance: &[f64]) -> bool {
    emission.iter().any(|&e| e > 0.0) && reflectance.iter().all(|&r| r <= 0.0)
}

/// Resolution of the burial mask of an element, per parameter direction.
pub const MASK: usize = 6;

/// The rays that decide burial at a surface with normal n: three votes (the normal and two
/// tilted by 60°) and four grazing confirmations (80° from the normal towards ±u and ±v).
#[derive(Clone, Copy, Debug)]
pub struct BurialRays {
    vote: [DVec3; 3],
    confirm: [DVec3; 4],
}

/// The burial rays at a surface with normal `n` ([`BurialRays`]).
pub fn burial_directions(n: DVec3) -> BurialRays {
    const SIN60: f64 = 0.866_025_403_784_438_6;
    // cos 80°, sin 80°
    const COS80: f64 = 0.173_648_177_666_930_35;
    const SIN80: f64 = 0.984_807_753_012_208_1;
    let (u, v) = plane_basis(n);
    BurialRays {
        vote: [n, n * 0.5 + u * SIN60, n * 0.5 - u * SIN60],
        confirm: [
            n * COS80 + u * SIN80,
            n * COS80 - u * SIN80,
            n * COS80 + v * SIN80,
            n * COS80 - v * SIN80,
        ],
    }
}

/// Whether the point x is buried inside a closed object: all three votes of
/// [`burial_directions`] and all four grazing rays first meet the back of a one-sided polygon
/// (`own` ignored), cast in that order until one does not. Returns the verdict and the rays
/// cast.
pub fn buried_at(bvh: &Bvh, two_sided: &[bool], x: DVec3, rays: &BurialRays, own: u32, eps: f64) -> (bool, u64) {
    let back_of_one_sided = |d: DVec3| {
        bvh.closest_hit(x, d, eps, f64::INFINITY, &[own]).is_some_and(|h| {
            let tag = bvh.tag(h.prim) as usize;
            !h.front && !two_sided.get(tag).copied().unwrap_or(false)
        })
    };
    let mut cast = 0;
    for &d in rays.vote.iter().chain(&rays.confirm) {
        cast += 1;
        if !back_of_one_sided(d) {
            return (false, cast);
        }
    }
    (true, cast)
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
