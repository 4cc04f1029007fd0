//! Parametric surfaces (x, y, z)(s, t) from user expressions and explicit height fields
//! z = f(x, y) from an expression or from sampled data (a CSV grid or a greyscale image),
//! tessellated as adapted grids (see [`super::tessellate`]). Triangles face ∂s × ∂t (for a
//! height field, up: ∂x × ∂y); a parametric surface whose opposite edges meet is wrapped there
//! (no duplicated seam) and edges that collapse to a point become one vertex.

use super::expr::Expr;
use super::tessellate::{
    adapt_at_most, check_grid, diagonal, orient_outward, span_needs_split, uniform, Grid, Resolved, TessError,
    MAX_GRID, MAX_SAMPLES,
};
use super::trimesh::TriMesh;
use crate::io::csv::{self, CsvError};
use glam::DVec3;

/// Lines refined alone before a direction is refined against all of them.
const PROBES: usize = 5;

/// Rows of initial intervals for each direction before refinement.
const INITIAL: usize = 8;

/// Parameter samples in both directions of `f` over `u` × `v` within the tolerance: every
/// iso-line of the grid meets the chordal and angle tolerances at the grid's other samples.
pub fn adapt_grid(
    f: &dyn Fn(f64, f64) -> DVec3,
    u: [f64; 2],
    v: [f64; 2],
    tol: &Resolved,
) -> Result<(Vec<f64>, Vec<f64>), TessError> {
    if let Some([nu, nv]) = tol.segments {
        check_grid(nu as usize + 1, nv as usize + 1)?;
        return Ok((uniform(&u, nu.max(1) as usize), uniform(&v, nv.max(1) as usize)));
    }
    // each direction is refined against every line of the other, so the grid's points bound
    // the work as well as the memory: refinement stops as soon as the grid would pass them.
    // A few lines are refined alone first: refined against every line, a direction gets at least
    // the samples of any one, so a line that passes the bound ends it before the whole sweep
    let mut vs = uniform(&v, INITIAL);
    let mut us = Vec::new();
    for _pass in 0..2 {
        let most = (MAX_GRID / vs.len().max(1)).min(MAX_SAMPLES);
        for k in 0..PROBES {
            let t = vs[k * (vs.len() - 1) / (PROBES - 1)];
            adapt_at_most(&u, INITIAL, most, &mut |a, b| span_needs_split(&|s| f(s, t), a, b, tol))
                .map_err(|e| grid_error(e, most, most + 1, vs.len()))?;
        }
        us = adapt_at_most(&u, INITIAL, most, &mut |a, b| {
            vs.iter().any(|&t| span_needs_split(&|s| f(s, t), a, b, tol))
        })
        .map_err(|e| grid_error(e, most, most + 1, vs.len()))?;
        let most = (MAX_GRID / us.len().max(1)).min(MAX_SAMPLES);
        for k in 0..PROBES {
            let s = us[k * (us.len() - 1) / (PROBES - 1)];
            adapt_at_most(&v, INITIAL, most, &mut |a, b| span_needs_split(&|t| f(s, t), a, b, tol))
                .map_err(|e| grid_error(e, most, us.len(), most + 1))?;
        }
        vs = adapt_at_most(&v, INITIAL, most, &mut |a, b| {
            us.iter().any(|&s| span_needs_split(&|t| f(s, t), a, b, tol))
        })
        .map_err(|e| grid_error(e, most, us.len(), most + 1))?;
    }
    Ok((us, vs))
}

/// The error of refinement stopped at `most` samples in one direction: past [`MAX_SAMPLES`]
/// its own, else the grid's `nu` × `nv` points.
fn grid_error(e: TessError, most: usize, nu: usize, nv: usize) -> TessError {
    if most == MAX_SAMPLES {
        e
    } else {
        TessError::grid_refined(nu, nv)
    }
}

/// Evaluates `f` on the samples and checks the values.
fn grid_of(f: &dyn Fn(f64, f64) -> DVec3, us: &[f64], vs: &[f64]) -> Result<Vec<DVec3>, TessError> {
    check_grid(us.len(), vs.len())?;
    let mut points = Vec::with_capacity(us.len() * vs.len());
    for &t in vs {
        for &s in us {
            let p = f(s, t);
            if !p.is_finite() {
                return Err(TessError::new(
                    format!("the surface is not finite at s = {s}, t = {t}"),
                    "check the expressions and ranges (division by zero, sqrt or log of a negative number)",
                ));
            }
            points.push(p);
        }
    }
    Ok(points)
}

/// A parametric surface from three expressions in `s` and `t` over `s_range` × `t_range`.
pub fn parametric(
    x: &Expr,
    y: &Expr,
    z: &Expr,
    s_range: [f64; 2],
    t_range: [f64; 2],
    tol: &Resolved,
) -> Result<TriMesh, TessError> {
    let f = |s: f64, t: f64| DVec3::new(x.eval(&[s, t]), y.eval(&[s, t]), z.eval(&[s, t]));
    let (us, vs) = adapt_grid(&f, s_range, t_range, tol)?;
    let mut points = grid_of(&f, &us, &vs)?;
    let (mut nu, mut nv) = (us.len(), vs.len());
    // Step: wrap directions whose first and last lines coincide
    let eps = 1e-9 * diagonal(&points).max(1e-300);
    let closed_u = (0..nv).all(|j| (points[j * nu] - points[j * nu + nu - 1]).length() <= eps);
    if closed_u && nu > 2 {
        points = points
            .chunks_exact(nu)
            .flat_map(|row| row[..nu - 1].iter().copied())
            .collect();
        nu -= 1;
    }
    let closed_v = (0..nu).all(|i| (points[i] - points[(nv - 1) * nu + i]).length() <= eps);
    if closed_v && nv > 2 {
        points.truncate((nv - 1) * nu);
        nv -= 1;
    }
    let grid = Grid {
        points,
        nu,
        nv,
        closed_u: closed_u && nu > 1,
        closed_v: closed_v && nv > 1,
    };
    let mut mesh = grid.mesh(false).mesh;
    orient_outward(&mut mesh);
    Ok(mesh)
}

/// The height field z = f(x, y) over `x_range` × `y_range`.
pub fn height_expr(f: &Expr, x_range: [f64; 2], y_range: [f64; 2], tol: &Resolved) -> Result<TriMesh, TessError> {
    let g = |x: f64, y: f64| DVec3::new(x, y, f.eval(&[x, y]));
    let (us, vs) = adapt_grid(&g, x_range, y_range, tol)?;
    let points = grid_of(&g, &us, &vs)?;
    let grid = Grid {
        points,
        nu: us.len(),
        nv: vs.len(),
        closed_u: false,
        closed_v: false,
    };
    Ok(grid.mesh(false).mesh)
}

/// A height field from samples: `values[j * nx + i]` is the height at column i (x from
/// `x_range[0]` to `x_range[1]`) of row j (y from `y_range[0]` to `y_range[1]`), one vertex per
/// sample.
pub fn height_grid(values: &[f64], nx: usize, ny: usize, x_range: [f64; 2], y_range: [f64; 2]) -> TriMesh {
    let at = |k: usize, n: usize, r: [f64; 2]| {
        if n > 1 {
            r[0] + (r[1] - r[0]) * k as f64 / (n - 1) as f64
        } else {
            r[0]
        }
    };
    let mut points = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            points.push(DVec3::new(at(i, nx, x_range), at(j, ny, y_range), values[j * nx + i]));
        }
    }
    let flip = (x_range[1] - x_range[0]) * (y_range[1] - y_range[0]) < 0.0;
    Grid {
        points,
        nu: nx,
        nv: ny,
        closed_u: false,
        closed_v: false,
    }
    .mesh(flip)
    .mesh
}

/// Reads a grid of heights from CSV text ([`crate::io::csv`]: rows of numbers). Returns the
/// values row by row, the columns and rows; on error the line and column and what is wrong. The
/// first row of the file is the row at `y_range[0]`.
pub fn read_height_csv(text: &str) -> Result<(Vec<f64>, usize, usize), CsvError> {
    let mut values = Vec::new();
    let (mut nx, mut ny) = (0, 0);
    for row in csv::rows(text) {
        let row = row?;
        if let Some(e) = row.non_finite("a height is not finite") {
            return Err(e);
        }
        if ny == 0 {
            nx = row.values.len();
        } else if row.values.len() != nx {
            return Err(row.error(
                nx.min(row.values.len()),
                format!("{} values, but the first row has {nx}", row.values.len()),
            ));
        }
        values.extend(row.values);
        ny += 1;
    }
    if nx < 2 || ny < 2 {
        return Err(CsvError::whole(format!(
            "a height grid needs at least 2 × 2 values, found {nx} × {ny}"
        )));
    }
    Ok((values, nx, ny))
}

/// Grey levels in [0, 1] of an image (the luma of its pixels), row by row from the bottom row
/// of the picture (so the picture's up is +y), with its width and height.
pub fn read_height_image(bytes: &[u8]) -> Result<(Vec<f64>, usize, usize), String> {
    let img = image::load_from_memory(bytes).map_err(|e| e.to_string())?;
    let grey = img.to_luma16();
    let (w, h) = (grey.width() as usize, grey.height() as usize);
    if w < 2 || h < 2 {
        return Err(format!(
            "the image is {w} × {h} pixels; a height field needs at least 2 × 2"
        ));
    }
    let mut values = Vec::with_capacity(w * h);
    for j in (0..h).rev() {
        for i in 0..w {
            values.push(f64::from(grey.get_pixel(i as u32, j as u32).0[0]) / 65535.0);
        }
    }
    Ok((values, w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_heights() {
        let (v, nx, ny) = read_height_csv("a,b,c\n0,1,2\n3,4,5\n").unwrap();
        assert_eq!((nx, ny), (3, 2));
        assert_eq!(v, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(read_height_csv("0,1\n2\n").unwrap_err().line, 2);
        let m = height_grid(&v, nx, ny, [0.0, 2.0], [0.0, 1.0]);
        assert_eq!(m.triangles.len(), 4);
        for t in 0..m.triangles.len() {
            let [a, b, c] = m.corners(t);
            assert!((b - a).cross(c - a).z > 0.0, "faces up");
        }
    }
}
