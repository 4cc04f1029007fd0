//! Validation of the curves that the modeling kit's objects take as `profile` and `path`: the
//! keys of each curve type, points, knots, expressions, and curves fitted to a file of points.

use super::generators::example;
use super::{join, place, Cx, Seg};
use crate::error::SceneError;
use crate::modeling::curves::{trace_implicit, BSpline, Curve};
use crate::modeling::fit::{fit_bspline, read_points_csv, FitOptions};
use crate::scene::format::{CurveFile, CurveType};
use glam::DVec3;
use std::f64::consts::TAU;

impl CurveType {
    fn name(self) -> &'static str {
        match self {
            CurveType::Segment => "segment",
            CurveType::Polyline => "polyline",
            CurveType::Circle => "circle",
            CurveType::Arc => "arc",
            CurveType::Bezier => "bezier",
            CurveType::Bspline => "bspline",
            CurveType::CatmullRom => "catmull-rom",
            CurveType::Helix => "helix",
            CurveType::TwistedCubic => "twisted-cubic",
            CurveType::Parametric => "parametric",
            CurveType::Explicit => "explicit",
            CurveType::Implicit => "implicit",
            CurveType::Fit => "fit",
        }
    }

    /// Keys a curve of this type accepts besides `type`.
    fn keys(self) -> &'static [&'static str] {
        match self {
            CurveType::Segment => &["from", "to"],
            CurveType::Polyline | CurveType::CatmullRom => &["points", "closed"],
            CurveType::Circle => &["radius", "center"],
            CurveType::Arc => &["radius", "center", "start", "end"],
            CurveType::Bezier => &["points"],
            CurveType::Bspline => &["points", "degree", "knots", "closed"],
            CurveType::Helix => &["radius", "pitch", "turns"],
            CurveType::TwistedCubic => &["range"],
            CurveType::Parametric => &["x", "y", "z", "range"],
            CurveType::Explicit => &["f", "range"],
            CurveType::Implicit => &["f", "bounds", "resolution"],
            CurveType::Fit => &["file", "control_points", "smoothing", "degree", "closed"],
        }
    }
}

fn curve_keys_present(c: &CurveFile) -> Vec<&'static str> {
    [
        ("points", c.points.is_some()),
        ("closed", c.closed.is_some()),
        ("from", c.from.is_some()),
        ("to", c.to.is_some()),
        ("radius", c.radius.is_some()),
        ("center", c.center.is_some()),
        ("start", c.start.is_some()),
        ("end", c.end.is_some()),
        ("degree", c.degree.is_some()),
        ("knots", c.knots.is_some()),
        ("pitch", c.pitch.is_some()),
        ("turns", c.turns.is_some()),
        ("x", c.x.is_some()),
        ("y", c.y.is_some()),
        ("z", c.z.is_some()),
        ("f", c.f.is_some()),
        ("range", c.range.is_some()),
        ("bounds", c.bounds.is_some()),
        ("resolution", c.resolution.is_some()),
        ("file", c.file.is_some()),
        ("control_points", c.control_points.is_some()),
        ("smoothing", c.smoothing.is_some()),
    ]
    .into_iter()
    .filter(|(_, p)| *p)
    .map(|(k, _)| k)
    .collect()
}

impl Cx<'_> {
    fn point(&self, path: &[Seg], p: &[f64]) -> Result<DVec3, SceneError> {
        match p.len() {
            2 => Ok(DVec3::new(p[0], p[1], 0.0)),
            3 => Ok(DVec3::new(p[0], p[1], p[2])),
            n => Err(self.at(
                path,
                format!(
                    "{} has {n} coordinates; a point has 2 (x, y) or 3 (x, y, z)",
                    place(path)
                ),
                "write points as [x, y] (in the xy plane) or [x, y, z]",
            )),
        }
    }

    fn points(&self, path: &[Seg], pts: &[Vec<f64>], at_least: usize, what: &str) -> Result<Vec<DVec3>, SceneError> {
        if pts.len() < at_least {
            return Err(self.at(
                path,
                format!(
                    "{} has {} points; {what} needs at least {at_least}",
                    place(path),
                    pts.len()
                ),
                format!("for example `points = {}`", example("points").unwrap_or("[…]")),
            ));
        }
        pts.iter()
            .enumerate()
            .map(|(i, p)| self.point(&join(path, path![i]), p))
            .collect()
    }

    /// The curve at `path` (a `profile` or `path` table).
    pub(super) fn curve(&self, path: &[Seg], c: &CurveFile, owner: &str) -> Result<Curve, SceneError> {
        let kind = c.kind.name();
        let owner = format!("the {kind} curve of {owner}");
        // Step: keys of another curve type, then required keys
        for key in curve_keys_present(c) {
            if !c.kind.keys().contains(&key) {
                let list = c
                    .kind
                    .keys()
                    .iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                return Err(self.at_key(
                    &join(path, path![key]),
                    format!("`{key}` is not a key of a {kind} curve"),
                    format!("a {kind} curve takes {list} besides `type`"),
                ));
            }
        }
        let need = |key: &str| self.missing_curve_key(path, &owner, key);
        let p = |key: &str| join(path, path![key]);
        let closed = c.closed.unwrap_or(false);
        let curve = match c.kind {
            CurveType::Segment => {
                let from = self.point(&p("from"), c.from.as_deref().ok_or_else(|| need("from"))?)?;
                let to = self.point(&p("to"), c.to.as_deref().ok_or_else(|| need("to"))?)?;
                if from == to {
                    return Err(self.at(
                        &p("to"),
                        format!("{owner} has zero length"),
                        "`to` must differ from `from`",
                    ));
                }
                Curve::Polyline {
                    points: vec![from, to],
                    closed: false,
                }
            }
            CurveType::Polyline => {
                let pts = c.points.as_deref().ok_or_else(|| need("points"))?;
                let points = self.points(&p("points"), pts, if closed { 3 } else { 2 }, "a polyline")?;
                if let Some(k) = points.windows(2).position(|w| w[0] == w[1]) {
                    return Err(self.at(
                        &join(&p("points"), path![k + 1]),
                        format!("point {} of {owner} repeats the one before it", k + 1),
                        "remove the repeated point",
                    ));
                }
                Curve::Polyline { points, closed }
            }
            CurveType::CatmullRom => {
                let pts = c.points.as_deref().ok_or_else(|| need("points"))?;
                let points = self.points(&p("points"), pts, if closed { 3 } else { 2 }, "a Catmull–Rom spline")?;
                Curve::CatmullRom {
                    points,
                    closed,
                    alpha: 0.5,
                }
            }
            CurveType::Circle | CurveType::Arc => {
                let radius = self.positive(&p("radius"), c.radius.ok_or_else(|| need("radius"))?, "the radius")?;
                let center = match &c.center {
                    Some(v) => self.point(&p("center"), v)?,
                    None => DVec3::ZERO,
                };
                let (start, end) = if c.kind == CurveType::Circle {
                    (0.0, TAU)
                } else {
                    let s = c.start.ok_or_else(|| need("start"))?;
                    let e = c.end.ok_or_else(|| need("end"))?;
                    if s == e || (e - s).abs() > 360.0 {
                        return Err(self.at(
                            &p("end"),
                            format!("{owner} spans {} degrees", e - s),
                            "`end` − `start` must be non-zero and at most 360 degrees",
                        ));
                    }
                    (s.to_radians(), e.to_radians())
                };
                Curve::Arc {
                    center,
                    radius,
                    start,
                    end,
                }
            }
            CurveType::Bezier => {
                let pts = c.points.as_deref().ok_or_else(|| need("points"))?;
                Curve::Bezier {
                    points: self.points(&p("points"), pts, 2, "a Bézier curve")?,
                }
            }
            CurveType::Bspline => self.bspline(path, c, &owner)?,
            CurveType::Helix => {
                let radius = self.positive(
                    &p("radius"),
                    c.radius.ok_or_else(|| need("radius"))?,
                    "the helix radius",
                )?;
                let turns = self.positive(
                    &p("turns"),
                    c.turns.ok_or_else(|| need("turns"))?,
                    "the number of turns",
                )?;
                let pitch = c.pitch.ok_or_else(|| need("pitch"))?;
                Curve::Helix { radius, pitch, turns }
            }
            CurveType::TwistedCubic => Curve::TwistedCubic {
                range: self.range(&p("range"), c.range.unwrap_or([-1.0, 1.0]), "the range of t")?,
            },
            CurveType::Parametric => {
                let x = self.expression(&p("x"), c.x.as_deref().ok_or_else(|| need("x"))?, &["t"], &owner)?;
                let y = self.expression(&p("y"), c.y.as_deref().ok_or_else(|| need("y"))?, &["t"], &owner)?;
                let z = self.expression(&p("z"), c.z.as_deref().unwrap_or("0"), &["t"], &owner)?;
                let range = self.range(&p("range"), c.range.ok_or_else(|| need("range"))?, "the range of t")?;
                Curve::Parametric { x, y, z, range }
            }
            CurveType::Explicit => {
                let f = self.expression(&p("f"), c.f.as_deref().ok_or_else(|| need("f"))?, &["x"], &owner)?;
                let range = self.range(&p("range"), c.range.ok_or_else(|| need("range"))?, "the range of x")?;
                Curve::Explicit { f, range }
            }
            CurveType::Implicit => self.implicit_curve(path, c, &owner)?,
            CurveType::Fit => self.fit_curve(path, c, &owner)?,
        };
        Ok(curve)
    }

    /// The error for a curve that lacks `key`.
    fn missing_curve_key(&self, path: &[Seg], owner: &str, key: &str) -> SceneError {
        self.at(
            path,
            format!("{owner} has no `{key}`"),
            format!("add `{key} = {}`; see docs/modeling.md", example(key).unwrap_or("…")),
        )
    }

    /// A `bspline` curve: its degree, points and knots (given, or uniform: clamped, or periodic
    /// when closed).
    fn bspline(&self, path: &[Seg], c: &CurveFile, owner: &str) -> Result<Curve, SceneError> {
        let need = |key: &str| self.missing_curve_key(path, owner, key);
        let p = |key: &str| join(path, path![key]);
        let closed = c.closed.unwrap_or(false);
        let degree = c.degree.unwrap_or(3) as usize;
        if !(1..=5).contains(&degree) {
            return Err(self.at(
                &p("degree"),
                format!("{owner}: degree {degree} is not from 1 to 5"),
                "3 (cubic) is usual",
            ));
        }
        let pts = c.points.as_deref().ok_or_else(|| need("points"))?;
        let points = self.points(&p("points"), pts, degree + 1, &format!("a B-spline of degree {degree}"))?;
        Ok(match (&c.knots, closed) {
            (Some(_), true) => {
                return Err(self.at_key(
                    &p("knots"),
                    format!("{owner} is closed and also gives `knots`"),
                    "a closed B-spline uses uniform knots; leave `knots` out or `closed` false",
                ))
            }
            (Some(k), false) => {
                let n = points.len();
                if k.len() != n + degree + 1 {
                    return Err(self.at(
                        &p("knots"),
                        format!(
                            "{owner} has {} knots; {n} points of degree {degree} need {}",
                            k.len(),
                            n + degree + 1
                        ),
                        "the knot vector has (points + degree + 1) values",
                    ));
                }
                if let Some(i) = k.windows(2).position(|w| w[1] < w[0]) {
                    return Err(self.at(
                        &join(&p("knots"), path![i + 1]),
                        format!("knot {} of {owner} is less than the one before it", i + 1),
                        "knots never decrease",
                    ));
                }
                if k[degree] >= k[n] {
                    return Err(self.at(
                        &p("knots"),
                        format!("{owner} has an empty domain (knot {degree} = knot {n})"),
                        "the curve runs from knot `degree` to knot `points`; make them differ",
                    ));
                }
                Curve::BSpline(BSpline {
                    degree,
                    points,
                    knots: k.clone(),
                    periodic: false,
                })
            }
            (None, true) => Curve::BSpline(BSpline::periodic(points, degree)),
            (None, false) => Curve::BSpline(BSpline::clamped(points, degree)),
        })
    }

    /// An `implicit` curve: the first component of f(x, y) = 0 traced within `bounds`.
    fn implicit_curve(&self, path: &[Seg], c: &CurveFile, owner: &str) -> Result<Curve, SceneError> {
        let need = |key: &str| self.missing_curve_key(path, owner, key);
        let p = |key: &str| join(path, path![key]);
        let f = self.expression(&p("f"), c.f.as_deref().ok_or_else(|| need("f"))?, &["x", "y"], owner)?;
        let b = c.bounds.ok_or_else(|| need("bounds"))?;
        if !(b[0][0] < b[1][0] && b[0][1] < b[1][1]) {
            return Err(self.at(
                &p("bounds"),
                format!("{owner}: `bounds` is not [[x_min, y_min], [x_max, y_max]] with min < max"),
                "for example `bounds = [[-2, -2], [2, 2]]`",
            ));
        }
        let res = c.resolution.unwrap_or(64);
        if !(4..=4096).contains(&res) {
            return Err(self.at(
                &p("resolution"),
                format!("{owner}: resolution {res} is not from 4 to 4096"),
                "64 is usual",
            ));
        }
        let comps = trace_implicit(&f, b, res);
        let Some((points, closed)) = comps.into_iter().next() else {
            return Err(self.at(
                &p("f"),
                format!("{owner}: f(x, y) = 0 has no solution within `bounds` at this resolution"),
                "check the expression's sign change within `bounds` (f < 0 inside, f > 0 outside), or raise `resolution`",
            ));
        };
        Ok(Curve::Polyline { points, closed })
    }

    /// A `fit` curve: a B-spline fitted to the points of a CSV file.
    fn fit_curve(&self, path: &[Seg], c: &CurveFile, owner: &str) -> Result<Curve, SceneError> {
        let need = |key: &str| self.missing_curve_key(path, owner, key);
        let p = |key: &str| join(path, path![key]);
        let closed = c.closed.unwrap_or(false);
        let file = c.file.as_deref().ok_or_else(|| need("file"))?;
        if c.control_points.is_some() && c.smoothing.is_some() {
            return Err(self.at_key(
                &p("smoothing"),
                format!("{owner} gives both `control_points` and `smoothing`"),
                "give one: the number of control points, or the largest sum of squared distances",
            ));
        }
        if let Some(s) = c.smoothing {
            if let Err(m) = crate::modeling::fit::check_smoothing(s) {
                return Err(self.at(
                    &p("smoothing"),
                    format!("{owner}: {m}"),
                    "a sum of squared distances: a finite number, 0 or more",
                ));
            }
        }
        let (resolved, bytes) = self.read_file(&p("file"), file, owner)?;
        let shown = resolved.display().to_string();
        let text = String::from_utf8(bytes).map_err(|_| {
            self.at(
                &p("file"),
                format!("`{shown}` ({owner}) is not UTF-8 text"),
                "give a CSV of points",
            )
        })?;
        let pts = read_points_csv(&text).map_err(|e| {
            self.at(
                &p("file"),
                format!(
                    "`{shown}`, line {}, column {} ({owner}): {}",
                    e.line, e.column, e.message
                ),
                "one point per line: x, y or x, y, z",
            )
        })?;
        let options = FitOptions {
            degree: c.degree.unwrap_or(3) as usize,
            control_points: c.control_points.map(|n| n as usize),
            smoothing: c.smoothing,
            closed,
        };
        let fit = fit_bspline(&pts, &options).map_err(|m| {
            self.at(
                &p("file"),
                format!("cannot fit `{shown}` ({owner}): {m}"),
                "check the points and `control_points`",
            )
        })?;
        Ok(Curve::BSpline(fit.curve))
    }
}
