//! A city for view-factor benchmarks at scale: a grid of perimeter blocks (four wings of
//! varying height around an open courtyard) between streets, every face cut into panels so that
//! the whole has about the number of facets asked for. Obstruction everywhere: wings shade each
//! other across streets and courtyards. Written as an OBJ mesh (faces are the facets), grouped
//! into `street`, `courtyard-B` and `block-B-WING` (a wing's facades and roof).

use crate::error::{Error, Result};
use crate::geometry::sampling::Rng;
use std::fmt::Write;

/// Side of a block (m), depth of its wings, width of the streets.
const BLOCK: f64 = 60.0;
const WING: f64 = 12.0;
const STREET: f64 = 20.0;
/// Wing heights: 3 to 10 storeys of 3 m.
const STOREY: f64 = 3.0;
/// Fewest and most facets.
pub const MIN_FACETS: u64 = 100;
pub const MAX_FACETS: u64 = 2_000_000;

/// An axis-aligned rectangle to cut into panels: a corner, two edge vectors (counter-clockwise
/// about the outward normal: u × v points out), and its group.
struct Face {
    origin: [f64; 3],
    u: [f64; 3],
    v: [f64; 3],
    group: usize,
}

impl Face {
    fn length(e: [f64; 3]) -> f64 {
        (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
    }

    /// Panels along u and v for a panel size `s`.
    fn cuts(&self, s: f64) -> (u64, u64) {
        let n = |e| ((Self::length(e) / s).ceil() as u64).max(1);
        (n(self.u), n(self.v))
    }
}

/// The city's faces and group names.
struct City {
    faces: Vec<Face>,
    groups: Vec<String>,
}

impl City {
    fn group(&mut self, name: String) -> usize {
        self.groups.push(name);
        self.groups.len() - 1
    }

    fn face(&mut self, origin: [f64; 3], u: [f64; 3], v: [f64; 3], group: usize) {
        self.faces.push(Face { origin, u, v, group });
    }

    /// A wing: a box from (x0, z0) to (x1, z1) of height h on the ground (y up), its four walls
    /// and roof facing out; walls are left out along the sides in `shared` (-x, +x, -z, +z) below
    /// the height given there (where a neighbouring wing stands against it).
    fn wing(&mut self, x: [f64; 2], z: [f64; 2], h: f64, shared: [f64; 4], group: usize) {
        let ([x0, x1], [z0, z1]) = (x, z);
        let (w, d) = (x1 - x0, z1 - z0);
        // roof, facing up: u along x, v along −z
        self.face([x0, h, z1], [w, 0.0, 0.0], [0.0, 0.0, -d], group);
        // walls, from the height of a neighbour standing against them up to the roof
        let walls = [
            ([x0, 0.0, z0], [0.0, 0.0, d]),  // −x
            ([x1, 0.0, z1], [0.0, 0.0, -d]), // +x
            ([x1, 0.0, z0], [-w, 0.0, 0.0]), // −z
            ([x0, 0.0, z1], [w, 0.0, 0.0]),  // +z
        ];
        for (k, (mut o, u)) in walls.into_iter().enumerate() {
            let bottom = shared[k].min(h);
            if bottom >= h {
                continue;
            }
            o[1] = bottom;
            self.face(o, u, [0.0, h - bottom, 0.0], group);
        }
    }

    /// Ground, facing up (u along x, v along −z).
    fn ground(&mut self, x: [f64; 2], z: [f64; 2], group: usize) {
        self.face(
            [x[0], 0.0, z[1]],
            [x[1] - x[0], 0.0, 0.0],
            [0.0, 0.0, z[0] - z[1]],
            group,
        );
    }

    /// Number of facets with panels of about `s`.
    fn count(&self, s: f64) -> u64 {
        self.faces
            .iter()
            .map(|f| {
                let (a, b) = f.cuts(s);
                a * b
            })
            .sum()
    }
}

/// The layout: `blocks` × `blocks` perimeter blocks with wing heights from `rng`.
fn layout(blocks: u32, rng: &mut Rng) -> City {
    let mut c = City {
        faces: Vec::new(),
        groups: Vec::new(),
    };
    let street = c.group("street".into());
    let pitch = BLOCK + STREET;
    let n = blocks as usize;
    // Step: streets: the grid of lines at every block's edges, less the blocks themselves
    let lines: Vec<f64> = std::iter::once(-STREET)
        .chain((0..n).flat_map(|b| [b as f64 * pitch, b as f64 * pitch + BLOCK]))
        .chain(std::iter::once(n as f64 * pitch))
        .collect();
    for i in 0..lines.len() - 1 {
        for j in 0..lines.len() - 1 {
            if i % 2 == 1 && j % 2 == 1 {
                continue; // a block
            }
            c.ground([lines[i], lines[i + 1]], [lines[j], lines[j + 1]], street);
        }
    }
    // Step: each block: four wings around a courtyard
    for bx in 0..n {
        for bz in 0..n {
            let b = bx * n + bz;
            let (x0, z0) = (bx as f64 * pitch, bz as f64 * pitch);
            let (x1, z1) = (x0 + BLOCK, z0 + BLOCK);
            let yard = c.group(format!("courtyard-{b}"));
            c.ground([x0 + WING, x1 - WING], [z0 + WING, z1 - WING], yard);
            let mut h = || STOREY * (3 + (rng.next_f64() * 8.0) as u32).min(10) as f64;
            let (south, north, west, east) = (h(), h(), h(), h());
            let g = |c: &mut City, wing: &str| c.group(format!("block-{b}-{wing}"));
            // the south and north wings run the whole width; west and east stand between them
            let gs = g(&mut c, "south");
            c.wing([x0, x1], [z0, z0 + WING], south, [0.0, 0.0, 0.0, 0.0], gs);
            let gn = g(&mut c, "north");
            c.wing([x0, x1], [z1 - WING, z1], north, [0.0, 0.0, 0.0, 0.0], gn);
            let gw = g(&mut c, "west");
            c.wing(
                [x0, x0 + WING],
                [z0 + WING, z1 - WING],
                west,
                [0.0, 0.0, south, north],
                gw,
            );
            let ge = g(&mut c, "east");
            c.wing(
                [x1 - WING, x1],
                [z0 + WING, z1 - WING],
                east,
                [0.0, 0.0, south, north],
                ge,
            );
        }
    }
    c
}

/// A city of about `facets` facets (panels), as OBJ text, and its actual facet count. The block
/// grid grows with the count (about 5,000 facets per block: a 14 × 14 grid at a million);
/// `seed` sets the wing heights.
pub fn city(facets: u64, seed: u64) -> Result<(String, u64)> {
    if !(MIN_FACETS..=MAX_FACETS).contains(&facets) {
        return Err(Error::Invalid {
            message: format!("a city of {facets} facets"),
            hint: format!("give --facets from {MIN_FACETS} to {MAX_FACETS} (10000 to 1000000 for the benchmarks)"),
        });
    }
    let blocks = ((facets as f64 / 5000.0).sqrt().round() as u32).max(1);
    let c = layout(blocks, &mut Rng::keyed(&[seed, 0xC17E]));
    // Step: the panel size whose count is closest to the target from below (bisection)
    let (mut lo, mut hi) = (1e-3f64, 1e3f64);
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if c.count(mid) > facets {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = hi;
    // Step: the OBJ: each face's grid of vertices, then its panels (counter-clockwise outside)
    let total = c.count(s);
    let mut out = String::with_capacity(total as usize * 64);
    let _ = writeln!(
        out,
        "# A city of {blocks} x {blocks} blocks and {total} facets (panels of about {s:.2} m), made by `radiosity generate city --facets {facets} --seed {seed}`."
    );
    let mut first = 1u64;
    for (k, f) in c.faces.iter().enumerate() {
        if k == 0 || c.faces[k - 1].group != f.group {
            let _ = writeln!(out, "g {}", c.groups[f.group]);
        }
        let (nu, nv) = f.cuts(s);
        for j in 0..=nv {
            for i in 0..=nu {
                let (a, b) = (i as f64 / nu as f64, j as f64 / nv as f64);
                let p: Vec<f64> = (0..3).map(|d| f.origin[d] + a * f.u[d] + b * f.v[d]).collect();
                let _ = writeln!(out, "v {:.4} {:.4} {:.4}", p[0], p[1], p[2]);
            }
        }
        let at = |i: u64, j: u64| first + j * (nu + 1) + i;
        for j in 0..nv {
            for i in 0..nu {
                let _ = writeln!(
                    out,
                    "f {} {} {} {}",
                    at(i, j),
                    at(i + 1, j),
                    at(i + 1, j + 1),
                    at(i, j + 1)
                );
            }
        }
        first += (nu + 1) * (nv + 1);
    }
    Ok((out, total))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_count_is_close_to_the_target_and_bad_counts_are_refused() {
        for target in [100, 2_000, 12_000] {
            let (text, count) = super::city(target, 0).unwrap();
            let faces = text.lines().filter(|l| l.starts_with("f ")).count() as u64;
            assert_eq!(faces, count);
            // panels come in whole rows per face: the smallest cities fall further below
            let within = if target < 1000 { 0.5 } else { 0.9 };
            assert!(
                count <= target && count as f64 >= within * target as f64,
                "{count} for {target}"
            );
        }
        assert!(super::city(10, 0).is_err());
        assert!(super::city(5_000_000, 0).is_err());
    }
}
