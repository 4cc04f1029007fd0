//! Where a grid's points lie: a work plane's cell centres, or cell centres over each flat face
//! of the named objects (their coplanar front surfaces together); the EN 12464-1 default
//! spacing; the check that a work plane lies in the scene. Each flat face is a [`Panel`]: its
//! lattice of cells in its own plane's 2-D coordinates, which a plot draws.
//!
//! EN 12464-1 (4.4 in the 2011 edition, 5.3.3 in 2021): p = 0.2 · 5^log10(d) with d the longer
//! side of the area in metres (p at most 10 m); the number of points along a side is that side
//! over p rounded up, and the points are the centres of the cells of equal size that this makes
//! (the first half a spacing from the edge). A given `spacing` is rounded the same way: a
//! 10 m × 8 m plane at 0.25 m has 40 × 32 points, 0.25 m apart.

use crate::error::Result;
use crate::modeling::Surfaces;
use crate::scene::{Grid, GridKind};
use glam::{DVec2, DVec3};

/// The most points one grid may have (a spacing much too fine for its area is refused).
pub const MAX_POINTS: usize = 1_000_000;

/// EN 12464-1's grid spacing in metres for an area whose longer side is `d` metres.
pub fn en12464_spacing(d: f64) -> f64 {
    (0.2 * 5f64.powf(d.max(1e-300).log10())).min(10.0)
}

/// A grid's points.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Positions in scene units (a surface grid's lie a hair in front of the surface).
    pub points: Vec<DVec3>,
    /// The unit normal of the grid's plane at each point (a work plane: +y).
    pub normals: Vec<DVec3>,
    /// The geometry id each point lies on (`u32::MAX` in free space) and its surface.
    pub on: Vec<(u32, u32)>,
    /// Coordinates in the grid's plane: (x, z) on a work plane; on a surface, in its flat
    /// face's [`Panel`]: along the face's longest edge and across it from its first corner.
    pub uv: Vec<[f64; 2]>,
    /// A work plane's points per side (x, z), x running fastest; `None` for a surface grid.
    pub shape: Option<[usize; 2]>,
    /// The distance between points along each side (a surface grid: the spacing asked for).
    pub spacing: [f64; 2],
    /// The flat faces the points lie on, each a lattice of cells: one for a work plane.
    pub panels: Vec<Panel>,
}

/// One flat face of a grid: a lattice of `shape` cells of size `cell` from `origin`, in the
/// face's own 2-D coordinates (those of [`Layout::uv`]), each cell with the point at its centre
/// or none (a cell outside the face's polygons).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The face's unit normal (a work plane: +y).
    pub normal: DVec3,
    /// Cells along u and v.
    pub shape: [usize; 2],
    /// The lattice's lower corner in (u, v).
    pub origin: [f64; 2],
    /// A cell's size along u and v.
    pub cell: [f64; 2],
    /// Per cell, u fastest: the index of its point in the layout, if the cell has one.
    pub points: Vec<Option<usize>>,
}

/// Points along a side of `length` at about `spacing`: the count and the actual spacing.
fn divide(length: f64, spacing: f64) -> (usize, f64) {
    let n = ((length / spacing) * (1.0 - 1e-12)).ceil().max(1.0);
    (n as usize, length / n)
}

/// The spacing of `grid` over an area whose longer side is `longer` scene units.
fn spacing_of(grid: &Grid, longer: f64, metres_per_unit: f64) -> f64 {
    grid.spacing
        .unwrap_or_else(|| en12464_spacing(longer * metres_per_unit) / metres_per_unit)
}

/// The points of `grid` over `surfaces`; a work plane outside the scene (the bounding box of
/// the surfaces and the luminaires at `lights`), or more than [`MAX_POINTS`] points, is refused
/// at the grid's place in the scene file.
pub fn layout(grid: &Grid, surfaces: &Surfaces, lights: &[DVec3], metres_per_unit: f64) -> Result<Layout> {
    match &grid.kind {
        GridKind::WorkPlane { height, min, max } => {
            let bounds = bounds(surfaces, lights);
            work_plane(grid, *height, [*min, *max], bounds, surfaces.diagonal, metres_per_unit)
        }
        GridKind::Surface { objects } => on_surfaces(grid, objects, surfaces, metres_per_unit),
    }
}

fn too_many(grid: &Grid, count: f64, spacing: f64) -> crate::error::Error {
    grid.error(
        false,
        format!(
            "grid `{}` would have {count:.0} points at a spacing of {spacing}",
            grid.name
        ),
        format!("a grid has at most {MAX_POINTS} points: give a larger `spacing`"),
    )
}

fn work_plane(
    grid: &Grid,
    height: f64,
    [min, max]: [[f64; 2]; 2],
    (lo, hi): (DVec3, DVec3),
    diagonal: f64,
    metres_per_unit: f64,
) -> Result<Layout> {
    // Step: the plane must lie within the scene's bounding box
    let tol = 1e-9 * diagonal.max(1e-300);
    if !(height >= lo.y - tol && height <= hi.y + tol) {
        return Err(grid.error(
            true,
            format!(
                "the work plane of grid `{}` at height {height} lies outside the scene, which spans y = {} to {}",
                grid.name, lo.y, hi.y
            ),
            "`height` is the work plane's y coordinate: give one within the room (0.8 for a desk 0.8 m above a floor at y = 0)"
                .into(),
        ));
    }
    if min[0] < lo.x - tol || max[0] > hi.x + tol || min[1] < lo.z - tol || max[1] > hi.z + tol {
        return Err(grid.error(
            false,
            format!(
                "the work plane of grid `{}` (x = {} to {}, z = {} to {}) reaches outside the scene (x = {} to {}, z = {} to {})",
                grid.name, min[0], max[0], min[1], max[1], lo.x, hi.x, lo.z, hi.z
            ),
            "give an `extent` whose corners lie within the scene's objects".into(),
        ));
    }
    // Step: the cell centres
    let (wx, wz) = (max[0] - min[0], max[1] - min[1]);
    let p = spacing_of(grid, wx.max(wz), metres_per_unit);
    let count = (wx / p).ceil() * (wz / p).ceil();
    if count > MAX_POINTS as f64 {
        return Err(too_many(grid, count, p));
    }
    let ((nx, px), (nz, pz)) = (divide(wx, p), divide(wz, p));
    let mut out = Layout {
        points: Vec::with_capacity(nx * nz),
        normals: vec![DVec3::Y; nx * nz],
        on: vec![(u32::MAX, u32::MAX); nx * nz],
        uv: Vec::with_capacity(nx * nz),
        shape: Some([nx, nz]),
        spacing: [px, pz],
        panels: vec![Panel {
            normal: DVec3::Y,
            shape: [nx, nz],
            origin: min,
            cell: [px, pz],
            points: (0..nx * nz).map(Some).collect(),
        }],
    };
    for iz in 0..nz {
        for ix in 0..nx {
            let (x, z) = (min[0] + (ix as f64 + 0.5) * px, min[1] + (iz as f64 + 0.5) * pz);
            out.points.push(DVec3::new(x, height, z));
            out.uv.push([x, z]);
        }
    }
    Ok(out)
}

/// The bounding box of every surface's corners and the points `lights`.
fn bounds(surfaces: &Surfaces, lights: &[DVec3]) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for v in surfaces.surfaces.iter().flat_map(|s| &s.polygon).chain(lights) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    (lo, hi)
}

fn on_surfaces(grid: &Grid, objects: &[usize], surfaces: &Surfaces, metres_per_unit: f64) -> Result<Layout> {
    let mut out = Layout {
        points: Vec::new(),
        normals: Vec::new(),
        on: Vec::new(),
        uv: Vec::new(),
        shape: None,
        spacing: [0.0; 2],
        panels: Vec::new(),
    };
    // Step: the chosen front surfaces, gathered into flat faces (coplanar, facing the same way)
    let tol = 1e-9 * surfaces.diagonal.max(1e-300);
    let mut faces: Vec<Vec<usize>> = Vec::new();
    for (si, s) in surfaces.surfaces.iter().enumerate() {
        if s.back || !objects.contains(&s.object) {
            continue;
        }
        let same = |f: &&mut Vec<usize>| {
            let t = &surfaces.surfaces[f[0]];
            t.normal.dot(s.normal) > 1.0 - 1e-9 && (s.polygon[0] - t.polygon[0]).dot(t.normal).abs() <= tol
        };
        match faces.iter_mut().find(same) {
            Some(f) => f.push(si),
            None => faces.push(vec![si]),
        }
    }
    for face in faces {
        on_face(grid, &face, surfaces, metres_per_unit, &mut out)?;
    }
    Ok(out)
}

/// The points of one flat face (surfaces `face`, coplanar): cells along the longest edge of its
/// polygons and across it, kept where a polygon holds their centre; a face smaller than one
/// cell gets one point, at its first polygon's centroid.
fn on_face(grid: &Grid, face: &[usize], surfaces: &Surfaces, metres_per_unit: f64, out: &mut Layout) -> Result<()> {
    let lift = 1e-7 * surfaces.diagonal.max(1e-300);
    let polygons: Vec<&[DVec3]> = face
        .iter()
        .map(|&si| surfaces.surfaces[si].polygon.as_slice())
        .collect();
    let normal = surfaces.surfaces[face[0]].normal;
    // Step: the face's frame: u along its longest edge, v across
    let (a, b) = polygons
        .iter()
        .flat_map(|p| (0..p.len()).map(move |k| (p[k], p[(k + 1) % p.len()])))
        .max_by(|x, y| x.0.distance(x.1).total_cmp(&y.0.distance(y.1)))
        .expect("a surface has corners");
    let u = (b - a).normalize();
    let v = normal.cross(u);
    let o = polygons[0][0];
    let flat: Vec<Vec<DVec2>> = polygons
        .iter()
        .map(|p| p.iter().map(|q| DVec2::new((*q - o).dot(u), (*q - o).dot(v))).collect())
        .collect();
    let (lo, hi) = flat
        .iter()
        .flatten()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(l, h), q| {
            (l.min(*q), h.max(*q))
        });
    let size = hi - lo;
    let p = spacing_of(grid, size.x.max(size.y), metres_per_unit);
    let count = (size.x / p).ceil() * (size.y / p).ceil();
    if count + out.points.len() as f64 > MAX_POINTS as f64 {
        return Err(too_many(grid, count + out.points.len() as f64, p));
    }
    out.spacing = [p, p];
    // Step: the cells whose centres a polygon holds
    let ((nu, pu), (nv, pv)) = (divide(size.x, p), divide(size.y, p));
    let mut cells: Vec<(usize, DVec2, usize)> = (0..nv)
        .flat_map(|iv| (0..nu).map(move |iu| (iu, iv)))
        .filter_map(|(iu, iv)| {
            let q = lo + DVec2::new((iu as f64 + 0.5) * pu, (iv as f64 + 0.5) * pv);
            let k = flat.iter().position(|f| inside(f, q))?;
            Some((iv * nu + iu, q, k))
        })
        .collect();
    let mut panel = Panel {
        normal,
        shape: [nu, nv],
        origin: [lo.x, lo.y],
        cell: [pu, pv],
        points: vec![None; nu * nv],
    };
    if cells.is_empty() {
        let f = &flat[0];
        cells.push((0, f.iter().copied().sum::<DVec2>() / f.len() as f64, 0));
        panel.shape = [1, 1];
        panel.cell = [size.x, size.y];
        panel.points = vec![None];
    }
    for (cell, q, k) in cells {
        let s = &surfaces.surfaces[face[k]];
        panel.points[cell] = Some(out.points.len());
        out.points.push(o + u * q.x + v * q.y + s.normal * lift);
        out.normals.push(s.normal);
        out.on.push((s.geometry, face[k] as u32));
        out.uv.push([q.x, q.y]);
    }
    out.panels.push(panel);
    Ok(())
}

/// Whether q lies inside the polygon `poly` (even–odd rule).
fn inside(poly: &[DVec2], q: DVec2) -> bool {
    let mut c = false;
    let m = poly.len();
    for k in 0..m {
        let (a, b) = (poly[k], poly[(k + 1) % m]);
        if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            c = !c;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn en_12464_spacing_and_division() {
        assert!((en12464_spacing(1.0) - 0.2).abs() < 1e-12);
        assert!((en12464_spacing(10.0) - 1.0).abs() < 1e-12);
        assert!((en12464_spacing(100.0) - 5.0).abs() < 1e-12);
        assert_eq!(divide(10.0, 0.25), (40, 0.25));
        assert_eq!(divide(8.0, 0.25), (32, 0.25));
        let (n, p) = divide(8.0, 1.0);
        assert_eq!((n, p), (8, 1.0));
        let (n, p) = divide(1.0, 0.3);
        assert_eq!(n, 4);
        assert!((p - 0.25).abs() < 1e-15);
    }
}
