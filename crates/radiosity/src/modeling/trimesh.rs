//! The triangle mesh that every generator of the modeling kit produces and that CSG, export and
//! the radiosity pipeline consume: shared vertices, counter-clockwise triangles seen from the
//! front (outside, for closed shapes).

use glam::{DAffine3, DVec3};
use std::collections::HashMap;

/// An indexed triangle mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub positions: Vec<DVec3>,
    /// Vertex indices, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
}

/// Why a mesh is not a closed, consistently oriented 2-manifold.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClosedError {
    /// A directed edge with no reverse partner: a hole or a boundary.
    Boundary { from: u32, to: u32 },
    /// A directed edge used by more than one triangle: inconsistent orientation or a
    /// non-manifold edge.
    Repeated { from: u32, to: u32, count: u32 },
    /// A triangle refers to a vertex that does not exist.
    BadIndex { triangle: usize },
}

impl std::fmt::Display for ClosedError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ClosedError::Boundary { from, to } => {
                write!(f, "edge {from}→{to} has no opposite edge (the mesh has a hole)")
            }
            ClosedError::Repeated { from, to, count } => write!(
                f,
                "edge {from}→{to} is used {count} times in the same direction (inconsistent orientation or a non-manifold edge)"
            ),
            ClosedError::BadIndex { triangle } => write!(f, "triangle {triangle} refers to a vertex that does not exist"),
        }
    }
}

impl TriMesh {
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Self {
        TriMesh { positions, triangles }
    }

    /// The corners of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Signed enclosed volume (divergence theorem): positive for a closed mesh whose triangles
    /// face outward.
    pub fn volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// V − E + F, counting each undirected edge once.
    pub fn euler_characteristic(&self) -> i64 {
        let mut edges = std::collections::HashSet::with_capacity(self.triangles.len() * 3 / 2);
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.insert((a.min(b), a.max(b)));
            }
        }
        let used: std::collections::HashSet<u32> = self.triangles.iter().flatten().copied().collect();
        used.len() as i64 - edges.len() as i64 + self.triangles.len() as i64
    }

    /// Checks that every directed edge is used exactly once and its reverse exactly once: a
    /// closed, consistently oriented (edge-)manifold.
    pub fn check_closed(&self) -> Result<(), ClosedError> {
        let n = self.positions.len() as u32;
        let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.triangles.len() * 3);
        for (ti, t) in self.triangles.iter().enumerate() {
            if t.iter().any(|&k| k >= n) {
                return Err(ClosedError::BadIndex { triangle: ti });
            }
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        let mut bad: Option<ClosedError> = None;
        for (&(a, b), &count) in &edges {
            let e = if count > 1 {
                Some(ClosedError::Repeated { from: a, to: b, count })
            } else if !edges.contains_key(&(b, a)) {
                Some(ClosedError::Boundary { from: a, to: b })
            } else {
                None
            };
            // report the smallest offending edge, so the message is deterministic
            if let Some(e) = e {
                let key = |e: &ClosedError| match *e {
                    ClosedError::Boundary { from, to } | ClosedError::Repeated { from, to, .. } => (from, to),
                    ClosedError::BadIndex { .. } => (0, 0),
                };
                if bad.as_ref().is_none_or(|old| key(&e) < key(old)) {
                    bad = Some(e);
                }
            }
        }
        bad.map_or(Ok(()), Err)
    }

    /// Number of triangles whose area is below `min_area` (slivers and repeated vertices).
    pub fn degenerate_count(&self, min_area: f64) -> usize {
        (0..self.triangles.len())
            .filter(|&t| {
                let [a, b, c] = self.corners(t);
                0.5 * (b - a).cross(c - a).length() <= min_area
            })
            .count()
    }

    /// Appends another mesh (its vertices are not merged with ours).
    pub fn append(&mut self, other: &TriMesh) {
        let off = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles
            .extend(other.triangles.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    }

    /// Applies an affine map; a mirroring map (negative determinant) reverses the triangles so
    /// that they keep facing the same side.
    pub fn transform(&mut self, m: &DAffine3) {
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        if m.matrix3.determinant() < 0.0 {
            self.flip();
        }
    }

    /// Reverses every triangle (inside becomes outside).
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }

    /// Merges vertices closer than `tolerance` (on a grid of that size, so the result does not
    /// depend on the order of the vertices) and drops triangles that collapse.
    pub fn weld(&mut self, tolerance: f64) {
        let inv = 1.0 / tolerance.max(f64::MIN_POSITIVE);
        let mut cell: HashMap<[i64; 3], u32> = HashMap::with_capacity(self.positions.len());
        let mut remap = Vec::with_capacity(self.positions.len());
        let mut kept = Vec::with_capacity(self.positions.len());
        for p in &self.positions {
            let key = [
                (p.x * inv).round() as i64,
                (p.y * inv).round() as i64,
                (p.z * inv).round() as i64,
            ];
            let id = *cell.entry(key).or_insert_with(|| {
                kept.push(*p);
                kept.len() as u32 - 1
            });
            remap.push(id);
        }
        self.positions = kept;
        self.triangles = self
            .triangles
            .iter()
            .map(|t| [remap[t[0] as usize], remap[t[1] as usize], remap[t[2] as usize]])
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
    }

    /// Axis-aligned bounds (min, max); `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> TriMesh {
        let p: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        // faces as quads (counter-clockwise from outside), split into triangles
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriMesh::new(p, t)
    }

    #[test]
    fn unit_cube_measures() {
        let m = cube();
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert!((m.volume() - 1.0).abs() < 1e-12);
        assert_eq!(m.euler_characteristic(), 2);
        assert_eq!(m.check_closed(), Ok(()));
        assert_eq!(m.degenerate_count(1e-12), 0);
    }

    #[test]
    fn holes_and_flips_are_found() {
        let mut m = cube();
        m.triangles.pop();
        assert!(matches!(m.check_closed(), Err(ClosedError::Boundary { .. })));
        let mut m = cube();
        m.triangles[0].swap(1, 2);
        assert!(matches!(m.check_closed(), Err(ClosedError::Repeated { .. })));
        let mut m = cube();
        m.flip();
        assert!((m.volume() + 1.0).abs() < 1e-12);
        m.transform(&DAffine3::from_scale(DVec3::new(-2.0, 1.0, 1.0)));
        assert!(
            (m.volume() + 2.0).abs() < 1e-12,
            "a mirror keeps the inward orientation"
        );
    }

    #[test]
    fn weld_merges_duplicates() {
        let mut a = cube();
        let b = cube();
        let n = a.triangles.len();
        a.append(&b);
        assert_eq!(a.positions.len(), 16);
        a.weld(1e-9);
        assert_eq!(a.positions.len(), 8);
        assert_eq!(a.triangles.len(), 2 * n);
    }
}
