//! Validation of the modeling kit's generated shapes (docs/modeling.md): their keys,
//! tessellation settings and expressions, and the checks of values and files that the curves
//! (`curves.rs`) share. The generated shapes themselves are in `crate::modeling`.

use super::{join, place, Cx, Seg};
use crate::error::SceneError;
use crate::modeling::expr::Expr;
use crate::modeling::generator::Generator;
use crate::modeling::surfaces::{read_height_csv, read_height_image};
use crate::modeling::tessellate::{Tolerance, DEFAULT_ANGLE_DEGREES};
use crate::scene::format::{MeshingFile, ObjectFile, ObjectType, Segments};
use crate::scene::Shape;
use glam::DVec3;
use std::path::{Path, PathBuf};

/// Example values of the kit's keys, for hints.
pub(super) fn example(key: &str) -> Option<&'static str> {
    Some(match key {
        "radius" => "1",
        "major_radius" => "1",
        "minor_radius" => "0.25",
        "top_radius" => "0.5",
        "height" => "2",
        "icosphere" => "true",
        "caps" => "true",
        "x" => "\"cos(s) * sin(t)\"",
        "y" => "\"sin(s) * sin(t)\"",
        "z" => "\"cos(t)\"",
        "s_range" => "[0, 6.283185]",
        "t_range" => "[0, 3.141593]",
        "x_range" => "[-1, 1]",
        "y_range" => "[-1, 1]",
        "profile" => "{ type = \"circle\", radius = 1 }",
        "path" => "{ type = \"helix\", radius = 2, pitch = 1, turns = 3 }",
        "twist" => "90",
        "end_scale" => "0.5",
        "degrees" => "360",
        "apex" => "[0, 0, 2]",
        "angle_tolerance" => "15",
        "segments" => "32",
        "points" => "[[0, 0], [1, 0], [1, 1]]",
        "closed" => "true",
        "from" => "[0, 0]",
        "to" => "[1, 0]",
        "center" => "[0, 0]",
        "start" => "0",
        "end" => "90",
        "degree" => "3",
        "knots" => "[0, 0, 0, 0, 1, 1, 1, 1]",
        "pitch" => "1",
        "turns" => "3",
        "f" => "\"x^2 + y^2 - 1\"",
        "range" => "[0, 1]",
        "bounds" => "[[-2, -2], [2, 2]]",
        "resolution" => "64",
        "control_points" => "12",
        "smoothing" => "0.01",
        _ => return None,
    })
}

impl Cx<'_> {
    /// An expression in `vars` at `path`; a bad one is reported at its character in the file.
    pub(super) fn expression(&self, path: &[Seg], text: &str, vars: &[&str], owner: &str) -> Result<Expr, SceneError> {
        Expr::compile(text, vars).map_err(|e| {
            let loc = self.locate(path);
            let raw = self.text.get(loc.span.clone()).unwrap_or("");
            // the offset of the expression's text inside the TOML string, when it is a plain
            // string written without escapes
            let quote = if raw.starts_with("\"\"\"") || raw.starts_with("'''") {
                3
            } else if raw.starts_with('"') || raw.starts_with('\'') {
                1
            } else {
                0
            };
            let escaped = raw.starts_with('"') && raw.contains('\\');
            let at = loc.span.start + quote + e.byte;
            let multiline = quote == 3;
            let start = match self.text.get(at..) {
                Some(rest) if loc.found && quote > 0 && !escaped && !multiline => {
                    let len = rest.chars().next().map_or(0, char::len_utf8);
                    at..(at + len).min(loc.span.end)
                }
                _ => loc.span.clone(),
            };
            let vlist = vars.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", ");
            self.error(
                start,
                format!(
                    "bad expression {} of {owner} at character {}: {}",
                    place(path),
                    e.position + 1,
                    e.message
                ),
                format!("{}; the variables of this expression are {vlist}", e.hint),
            )
        })
    }

    pub(super) fn positive(&self, path: &[Seg], v: f64, meaning: &str) -> Result<f64, SceneError> {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.at(
                path,
                format!("{} must be positive, not {v}", place(path)),
                meaning.to_string(),
            ))
        }
    }

    pub(super) fn range(&self, path: &[Seg], r: [f64; 2], meaning: &str) -> Result<[f64; 2], SceneError> {
        if r[0] == r[1] {
            return Err(self.at(
                path,
                format!("{} is empty: both ends are {}", place(path), r[0]),
                format!("give [first, last] with two different values; {meaning}"),
            ));
        }
        Ok(r)
    }

    fn resolve_file(&self, file: &str) -> PathBuf {
        let rel = Path::new(file);
        match self.base_dir {
            Some(dir) if rel.is_relative() => dir.join(rel),
            _ => rel.to_path_buf(),
        }
    }

    pub(super) fn read_file(&self, path: &[Seg], file: &str, owner: &str) -> Result<(PathBuf, Vec<u8>), SceneError> {
        let resolved = self.resolve_file(file);
        let shown = resolved.display().to_string();
        let bytes = std::fs::read(&resolved).map_err(|e| {
            let hint = match self.base_dir {
                Some(dir) => format!(
                    "a relative path is taken from the scene file's folder ({})",
                    dir.display()
                ),
                None => "a relative path is taken from the current directory".to_string(),
            };
            self.at(path, format!("cannot read `{shown}` ({owner}): {e}"), hint)
        })?;
        Ok((resolved, bytes))
    }

    /// The tessellation settings of a generated object, with the scene's defaults.
    fn tolerance(&self, base: &[Seg], o: &ObjectFile, meshing: &MeshingFile) -> Result<Tolerance, SceneError> {
        let chordal = match (o.tolerance, meshing.tolerance) {
            (Some(t), _) => Some(self.positive(
                &join(base, path!["tolerance"]),
                t,
                "the largest distance from the true surface, in scene units",
            )?),
            (None, Some(t)) => Some(self.positive(
                &path!["meshing", "tolerance"],
                t,
                "the largest distance from the true surface, in scene units",
            )?),
            (None, None) => None,
        };
        let (angle, apath) = match (o.angle_tolerance, meshing.angle_tolerance) {
            (Some(a), _) => (a, join(base, path!["angle_tolerance"])),
            (None, Some(a)) => (a, path!["meshing", "angle_tolerance"].to_vec()),
            (None, None) => (DEFAULT_ANGLE_DEGREES, Vec::new()),
        };
        if !(angle > 0.0 && angle <= 180.0) {
            return Err(self.at(
                &apath,
                format!("{} = {angle} is outside (0, 180]", place(&apath)),
                format!("the largest turn between neighbouring segments, in degrees; e.g. {DEFAULT_ANGLE_DEGREES}"),
            ));
        }
        let segments = match &o.segments {
            None => None,
            Some(s) => {
                let [a, b] = match s {
                    Segments::Uniform(n) => [*n, *n],
                    Segments::PerDirection(v) => *v,
                };
                if a > 100_000 || b > 100_000 {
                    return Err(self.at(
                        &join(base, path!["segments"]),
                        "`segments` is more than 100000".to_string(),
                        "the number of segments along each direction; a few hundred at most is usual",
                    ));
                }
                if a == 0 || b == 0 {
                    return Err(self.at(
                        &join(base, path!["segments"]),
                        "`segments` must be at least 1".to_string(),
                        "the number of segments along each direction; leave it out to use the tolerances",
                    ));
                }
                Some([a, b])
            }
        };
        Ok(Tolerance {
            chordal,
            angle: angle.to_radians(),
            segments,
        })
    }

    /// A generated object's shape (its keys were checked against its type already).
    pub(super) fn generator(
        &self,
        base: &[Seg],
        name: &str,
        o: &ObjectFile,
        meshing: &MeshingFile,
    ) -> Result<Shape, SceneError> {
        let p = |key: &str| join(base, path![key]);
        let owner = format!("object `{name}`");
        let tolerance = self.tolerance(base, o, meshing)?;
        let num = |key: &str, v: Option<f64>| v.map(|x| (p(key), x));
        let radius = || -> Result<f64, SceneError> {
            let (path, r) = num("radius", o.radius).unwrap_or((p("radius"), 0.0));
            self.positive(&path, r, "the radius, in scene units")
        };
        let height = || -> Result<f64, SceneError> {
            let h = o.height.unwrap_or(0.0);
            if h == 0.0 {
                return Err(self.at(
                    &p("height"),
                    format!("`height` of {owner} is 0"),
                    "the height along +z, non-zero",
                ));
            }
            Ok(h)
        };
        let profile = || self.curve(&p("profile"), o.profile.as_ref().expect("required key checked"), &owner);
        let end_scale = || -> Result<f64, SceneError> {
            let s = o.end_scale.unwrap_or(1.0);
            if s < 0.0 {
                return Err(self.at(
                    &p("end_scale"),
                    format!("`end_scale` of {owner} is negative"),
                    "the scale of the profile at the end, 0 or more (1: unchanged)",
                ));
            }
            Ok(s)
        };
        let generator = match o.kind {
            ObjectType::Sphere => Generator::Sphere {
                radius: radius()?,
                icosphere: o.icosphere.unwrap_or(false),
            },
            ObjectType::Torus => {
                let major = self.positive(
                    &p("major_radius"),
                    o.major_radius.unwrap_or(0.0),
                    "the distance from the axis to the tube's centre",
                )?;
                let minor = self.positive(&p("minor_radius"), o.minor_radius.unwrap_or(0.0), "the tube's radius")?;
                if minor >= major {
                    return Err(self.at(
                        &p("minor_radius"),
                        format!("torus {owner}: minor_radius {minor} is not less than major_radius {major}"),
                        "the tube would cross the axis and the surface itself; make minor_radius smaller",
                    ));
                }
                Generator::Torus { major, minor }
            }
            ObjectType::Cylinder => Generator::Cylinder {
                radius: radius()?,
                height: self.positive(&p("height"), o.height.unwrap_or(0.0), "the height along +z")?,
                caps: o.caps.unwrap_or(true),
            },
            ObjectType::Cone => {
                let top = o.top_radius.unwrap_or(0.0);
                if top < 0.0 {
                    return Err(self.at(
                        &p("top_radius"),
                        format!("`top_radius` of {owner} is negative"),
                        "0 for a cone, more for a frustum",
                    ));
                }
                Generator::Cone {
                    radius: radius()?,
                    top_radius: top,
                    height: self.positive(&p("height"), o.height.unwrap_or(0.0), "the height along +z")?,
                    caps: o.caps.unwrap_or(true),
                }
            }
            ObjectType::Disk => Generator::Disk { radius: radius()? },
            ObjectType::Parametric => {
                let vars = ["s", "t"];
                let get = |k: &str, v: &Option<String>| {
                    self.expression(&p(k), v.as_deref().unwrap_or_default(), &vars, &owner)
                };
                Generator::Parametric {
                    x: get("x", &o.x)?,
                    y: get("y", &o.y)?,
                    z: get("z", &o.z)?,
                    s_range: self.range(&p("s_range"), o.s_range.unwrap_or_default(), "the range of s")?,
                    t_range: self.range(&p("t_range"), o.t_range.unwrap_or_default(), "the range of t")?,
                }
            }
            ObjectType::Heightfield => self.heightfield(base, o, &owner)?,
            ObjectType::Extrude => Generator::Extrude {
                profile: profile()?,
                height: height()?,
                twist: o.twist.unwrap_or(0.0).to_radians(),
                end_scale: end_scale()?,
                caps: o.caps,
            },
            ObjectType::Revolve => {
                let degrees = o.degrees.unwrap_or(360.0);
                if !(degrees > 0.0 && degrees <= 360.0) {
                    return Err(self.at(
                        &p("degrees"),
                        format!("`degrees` of {owner} = {degrees} is outside (0, 360]"),
                        "the angle of revolution; 360 for all the way round",
                    ));
                }
                Generator::Revolve {
                    profile: profile()?,
                    degrees,
                    caps: o.caps,
                }
            }
            ObjectType::Sweep => Generator::Sweep {
                profile: profile()?,
                path: self.curve(&p("path"), o.path.as_ref().expect("required key checked"), &owner)?,
                twist: o.twist.unwrap_or(0.0).to_radians(),
                end_scale: end_scale()?,
                caps: o.caps,
            },
            ObjectType::GeneralizedCone => Generator::GeneralizedCone {
                profile: profile()?,
                apex: DVec3::from_array(o.apex.unwrap_or_default()),
                caps: o.caps,
            },
            ObjectType::Polygon | ObjectType::Box | ObjectType::Mesh | ObjectType::Implicit | ObjectType::Csg => {
                unreachable!("not a generated type")
            }
        };
        Ok(Shape::Generated {
            generator: Box::new(generator),
            tolerance,
        })
    }

    /// A `heightfield`: the expression `z`, or the samples of a CSV grid or an image scaled by
    /// `height`.
    fn heightfield(&self, base: &[Seg], o: &ObjectFile, owner: &str) -> Result<Generator, SceneError> {
        let p = |key: &str| join(base, path![key]);
        let x_range = self.range(&p("x_range"), o.x_range.unwrap_or_default(), "the range of x")?;
        let y_range = self.range(&p("y_range"), o.y_range.unwrap_or_default(), "the range of y")?;
        Ok(match (&o.z, &o.file) {
            (Some(_), Some(_)) => {
                return Err(self.at_key(
                    &p("file"),
                    format!("heightfield {owner} gives both `z` and `file`"),
                    "give the expression `z` or the sampled `file`, not both",
                ))
            }
            (None, None) => {
                return Err(self.at(
                    base,
                    format!("heightfield {owner} has neither `z` nor `file`"),
                    "add `z = \"sin(x) * cos(y)\"` or `file = \"heights.csv\"` (or a greyscale .png)",
                ))
            }
            (Some(z), None) => {
                if o.height.is_some() {
                    return Err(self.at_key(
                        &p("height"),
                        format!("`height` of {owner} applies to a sampled `file` only"),
                        "scale the expression itself, e.g. `z = \"0.5 * sin(x)\"`",
                    ));
                }
                Generator::HeightExpr {
                    z: self.expression(&p("z"), z, &["x", "y"], owner)?,
                    x_range,
                    y_range,
                }
            }
            (None, Some(file)) => {
                let (resolved, bytes) = self.read_file(&p("file"), file, owner)?;
                let shown = resolved.display().to_string();
                let is_image = resolved
                    .extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| e.eq_ignore_ascii_case("png"));
                let (mut values, nx, ny) = if is_image {
                    read_height_image(&bytes).map_err(|m| {
                        self.at(
                            &p("file"),
                            format!("cannot read the image `{shown}` ({owner}): {m}"),
                            "give a PNG (greyscale or colour: its luma is used)",
                        )
                    })?
                } else {
                    let text = String::from_utf8(bytes).map_err(|_| {
                        self.at(
                            &p("file"),
                            format!("`{shown}` ({owner}) is not UTF-8 text"),
                            "give a CSV grid of heights or a .png image",
                        )
                    })?;
                    read_height_csv(&text).map_err(|e| {
                        let at = if e.line > 0 {
                            format!(", line {}, column {}", e.line, e.column)
                        } else {
                            String::new()
                        };
                        self.at(
                            &p("file"),
                            format!("`{shown}`{at} ({owner}): {}", e.message),
                            "one row of heights per line, the same number in every row",
                        )
                    })?
                };
                let h = o.height.unwrap_or(1.0);
                for v in &mut values {
                    *v *= h;
                }
                Generator::HeightGrid {
                    values,
                    nx,
                    ny,
                    x_range,
                    y_range,
                }
            }
        })
    }
}
