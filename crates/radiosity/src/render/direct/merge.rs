//! Coplanar pieces of one luminaire joined into one polygon: a flat panel that a mesh gives as
//! many triangles is one polygon to the direct light, so its closed form and its shadows cost
//! one polygon's, and its light is the same to rounding (Lambert's contour integral is additive:
//! the shared edges cancel, and collinear edges add up to the edge they make).
//!
//! Per luminaire (group) and emission: pieces that share an edge (the same two vertices, bit for
//! bit, in opposite order) and lie in one plane (normals within 1e-12, vertices within 1e-9 of the
//! size) are joined into components; a component whose edges used once make one loop that visits
//! each vertex once, with the area of its pieces, becomes that loop less its collinear vertices.
//! Any other component (a hole, pieces meeting at a vertex only) stays as it was.

use super::Luminaire;
use glam::DVec3;
use std::collections::HashMap;

/// The luminaires with every joinable component of coplanar pieces joined (module
/// documentation), in the order of each component's first piece.
pub fn join_coplanar(lums: Vec<Luminaire>) -> Vec<Luminaire> {
    if lums.len() < 2 {
        return lums;
    }
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    // Step: the pieces on each directed edge
    let mut edges: HashMap<([u64; 3], [u64; 3]), usize> = HashMap::new();
    for (i, l) in lums.iter().enumerate() {
        let p = &l.source.polygon;
        for k in 0..p.len() {
            edges.insert((key(p[k]), key(p[(k + 1) % p.len()])), i);
        }
    }
    // Step: components over shared edges between coplanar pieces of one luminaire and emission
    let mut parent: Vec<usize> = (0..lums.len()).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let size = lums
        .iter()
        .flat_map(|l| l.source.polygon.iter())
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let tol = 1e-9 * (size.1 - size.0).length();
    for (i, a) in lums.iter().enumerate() {
        let p = &a.source.polygon;
        for k in 0..p.len() {
            let Some(&j) = edges.get(&(key(p[(k + 1) % p.len()]), key(p[k]))) else {
                continue;
            };
            let b = &lums[j];
            let same = j != i
                && a.group == b.group
                && a.emission == b.emission
                && a.source.normal.dot(b.source.normal) > 1.0 - 1e-12
                && b.source.polygon.iter().all(|&q| a.source.height(q).abs() <= tol);
            if same {
                let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                if ri != rj {
                    parent[ri.max(rj)] = ri.min(rj);
                }
            }
        }
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); lums.len()];
    for i in 0..lums.len() {
        let r = find(&mut parent, i);
        members[r].push(i);
    }
    // Step: each component's outline, where it is one simple loop
    let mut out = Vec::with_capacity(lums.len());
    for (root, list) in members.iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        if list.len() > 1 {
            if let Some(joined) = outline(&lums, list).and_then(|poly| {
                let first = &lums[root];
                Luminaire::new(poly, first.source.normal, first.geometry, first.surface, first.emission)
                    .map(|l| l.in_group(first.group))
            }) {
                out.push(joined);
                continue;
            }
        }
        out.extend(list.iter().map(|&i| lums[i].clone()));
    }
    out
}

/// The one loop of the edges of `list`'s pieces used once, less its collinear vertices, or
/// `None` when they make more than one loop or the loop's area is not the pieces'.
fn outline(lums: &[Luminaire], list: &[usize]) -> Option<Vec<DVec3>> {
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let mut count: HashMap<([u64; 3], [u64; 3]), i32> = HashMap::new();
    let mut point: HashMap<[u64; 3], DVec3> = HashMap::new();
    for &i in list {
        let p = &lums[i].source.polygon;
        for k in 0..p.len() {
            let (a, b) = (key(p[k]), key(p[(k + 1) % p.len()]));
            point.insert(a, p[k]);
            if let Some(c) = count.get_mut(&(b, a)) {
                if *c > 0 {
                    *c -= 1;
                    continue;
                }
            }
            *count.entry((a, b)).or_insert(0) += 1;
        }
    }
    let mut next: HashMap<[u64; 3], [u64; 3]> = HashMap::new();
    let mut start = None;
    for (&(a, b), &c) in &count {
        if c == 0 {
            continue;
        }
        if c > 1 || next.insert(a, b).is_some() {
            return None;
        }
        // the least vertex starts the loop, so the result does not depend on the map's order
        if start.is_none_or(|s| a < s) {
            start = Some(a);
        }
    }
    let start = start?;
    let mut loop_ = vec![point[&start]];
    let mut at = next[&start];
    while at != start {
        if loop_.len() > next.len() {
            return None;
        }
        loop_.push(*point.get(&at)?);
        at = *next.get(&at)?;
    }
    if loop_.len() != next.len() {
        return None;
    }
    // Step: collinear vertices out, then the area check
    let normal = lums[list[0]].source.normal;
    let m = loop_.len();
    let keep: Vec<DVec3> = (0..m)
        .filter(|&k| {
            let (a, b, c) = (loop_[(k + m - 1) % m], loop_[k], loop_[(k + 1) % m]);
            let cross = (b - a).cross(c - b);
            cross.length() > 1e-12 * (b - a).length() * (c - b).length()
        })
        .map(|k| loop_[k])
        .collect();
    if keep.len() < 3 {
        return None;
    }
    let area = |p: &[DVec3]| {
        (1..p.len() - 1)
            .map(|k| 0.5 * (p[k] - p[0]).cross(p[k + 1] - p[0]).dot(normal))
            .sum::<f64>()
    };
    let pieces: f64 = list.iter().map(|&i| area(&lums[i].source.polygon)).sum();
    ((area(&keep) - pieces).abs() <= 1e-9 * pieces.abs()).then_some(keep)
}
