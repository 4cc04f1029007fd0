//! Photometric distributions of luminaires: the one intensity model of the core, read from IES
//! LM-63 files ([`ies`]) and EULUMDAT files ([`ldt`]), and placed in a scene ([`luminaire`]).
//!
//! A [`Photometry`] is a table of luminous intensity (candela) over two angles, in one of two
//! goniometer systems of the luminaire's own frame, where the luminaire looks down its −z axis
//! (photometric zero, nadir), +x is the C0 plane (photometric horizontal) and +y the C90 plane:
//!
//! - **Type C** (CIE C-γ; IES type C, every EULUMDAT file): planes C through the z axis, C
//!   measured from +x towards +y, in [0°, 360°) and periodic; in each plane the angle γ from
//!   nadir, in [0°, 180°]. A direction d is at γ = acos(−d_z), C = atan2(d_y, d_x).
//! - **Type B** (IES type B, floodlights): planes V through the lateral y axis, V measured from
//!   nadir towards +x; in each plane the angle H from the plane's equator towards +y:
//!   d = cos H (cos V (−z) + sin V x) + sin H y, so H = asin(d_y), V = atan2(d_x, −d_z).
//!
//! Symmetric files are expanded at read time to every plane they imply, so the model knows no
//! symmetry. The file's luminous opening is kept ([`opening`]). Between the tabulated angles the intensity is bilinear in (plane, angle); outside
//! the tabulated range of angles (γ above a file's last vertical angle, a type B plane beyond
//! the file's), it is zero.
//!
//! The luminous flux [`Photometry::flux`] is ∫ I dΩ of that same bilinear interpolant, exact
//! cell by cell (dΩ = sin γ dγ dC for type C, cos H dH dV for type B): for a table sampled
//! every 1° from a smooth distribution it is within about 3·10⁻⁵ of the distribution's own flux.

pub mod ies;
pub mod ldt;
pub mod luminaire;
pub mod opening;

use glam::DVec3;
use std::f64::consts::PI;

/// The weights of the linear Rec. 709 primaries in the luminance Y (CIE 1931, D65 white): the
/// photometric value of an RGB triple is Y = 0.2126 R + 0.7152 G + 0.0722 B.
pub const REC709_Y: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// The photometric value Y of one value per band: the Rec. 709 weighted sum for three bands,
/// the value itself for one, the mean for another count.
pub fn luminance_y(bands: &[f64]) -> f64 {
    match bands {
        [r, g, b] => REC709_Y[0] * r + REC709_Y[1] * g + REC709_Y[2] * b,
        [v] => *v,
        v => v.iter().sum::<f64>() / v.len().max(1) as f64,
    }
}

/// A photometric file's fault: its line (1-based; 0 for the file as a whole), what is wrong and
/// what to do.
#[derive(Debug, Clone, PartialEq)]
pub struct PhotometryError {
    pub line: usize,
    pub message: String,
    pub hint: String,
}

impl PhotometryError {
    pub(crate) fn at(line: usize, message: impl Into<String>, hint: impl Into<String>) -> Self {
        PhotometryError {
            line,
            message: message.into(),
            hint: hint.into(),
        }
    }
}

impl std::fmt::Display for PhotometryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: {}", self.line, self.message)
        } else {
            write!(f, "{}", self.message)
        }
    }
}

/// The goniometer system of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum System {
    /// Planes C about the luminaire's axis, angle γ from nadir.
    C,
    /// Planes V about the lateral axis, angle H from the plane's equator.
    B,
}

/// The file format a table was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Ies,
    Eulumdat,
}

impl Format {
    /// The format of a path, by its extension (`.ies`, `.ldt`, any case).
    pub fn from_path(path: &std::path::Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "ies" => Some(Format::Ies),
            "ldt" => Some(Format::Eulumdat),
            _ => None,
        }
    }
}

/// Luminous intensity over the directions of a luminaire's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Photometry {
    pub system: System,
    /// Plane angles in degrees, ascending: type C in [0, 360) (one plane: rotationally
    /// symmetric), type B in [−90, 90].
    pub planes: Vec<f64>,
    /// In-plane angles in degrees, ascending: type C γ in [0, 180], type B H in [−90, 90].
    pub angles: Vec<f64>,
    /// Candela, plane-major: `candela[p * angles.len() + a]`.
    pub candela: Vec<f64>,
    /// The luminous flux the file states, in lumens, where it states one: EULUMDAT's light
    /// output ratio times the lamps' flux; IES's lamps × lumens per lamp (relative photometry),
    /// which is the bare lamps' flux, so a luminaire that absorbs light integrates to less.
    pub stated_flux: Option<f64>,
    /// The luminous opening the file states, in metres ([`opening::Opening::from_ies`],
    /// [`opening::Opening::from_ldt`]).
    pub opening: opening::Opening,
}

impl Photometry {
    /// A table, checked: angles ascending and in range, as many values as angles, all finite
    /// and at least 0. `what` names the caller in messages.
    pub fn new(
        system: System,
        planes: Vec<f64>,
        angles: Vec<f64>,
        candela: Vec<f64>,
        stated_flux: Option<f64>,
        opening: opening::Opening,
    ) -> Result<Photometry, PhotometryError> {
        let (plane_range, angle_range) = match system {
            System::C => ((0.0, 360.0), (0.0, 180.0)),
            System::B => ((-90.0, 90.0), (-90.0, 90.0)),
        };
        let bad = |m: String| {
            Err(PhotometryError::at(
                0,
                m,
                "write the angles in ascending order, within range",
            ))
        };
        if planes.is_empty() || angles.len() < 2 {
            return bad(format!(
                "a table needs at least one plane and two angles in it, not {} and {}",
                planes.len(),
                angles.len()
            ));
        }
        for (list, (lo, hi), name) in [(&planes, plane_range, "plane"), (&angles, angle_range, "angle")] {
            if list.iter().any(|a| !a.is_finite() || *a < lo || *a > hi) || list.windows(2).any(|w| w[1] <= w[0]) {
                return bad(format!("the {name} angles must ascend within [{lo}°, {hi}°]"));
            }
        }
        if system == System::C && planes.last() == Some(&360.0) {
            return bad("type C planes run in [0°, 360°): 360° is 0°".into());
        }
        if candela.len() != planes.len() * angles.len() || candela.iter().any(|c| !c.is_finite() || *c < 0.0) {
            return Err(PhotometryError::at(
                0,
                "the candela values must be finite, at least 0, one per plane and angle",
                "check the table",
            ));
        }
        Ok(Photometry {
            system,
            planes,
            angles,
            candela,
            stated_flux,
            opening,
        })
    }

    fn value(&self, p: usize, a: usize) -> f64 {
        self.candela[p * self.angles.len() + a]
    }

    /// The intensity in candela at plane angle `plane` and in-plane angle `angle` (degrees),
    /// bilinear between the tabulated angles, zero outside the tabulated range.
    pub fn intensity(&self, plane: f64, angle: f64) -> f64 {
        let (a0, t) = match bracket(&self.angles, angle) {
            Some(b) => b,
            None => return 0.0,
        };
        let along = |p: usize| self.value(p, a0) * (1.0 - t) + self.value(p, a0 + 1) * t;
        let n = self.planes.len();
        match self.system {
            System::C => {
                if n == 1 {
                    return along(0);
                }
                let c = plane.rem_euclid(360.0);
                let k = self.planes.partition_point(|&p| p <= c);
                // between plane k − 1 and k, cyclically
                let (lo, hi) = (if k == 0 { n - 1 } else { k - 1 }, k % n);
                let (plo, mut phi) = (self.planes[lo], self.planes[hi]);
                let mut cc = c;
                if phi <= plo {
                    phi += 360.0;
                    if cc < plo {
                        cc += 360.0;
                    }
                }
                let s = ((cc - plo) / (phi - plo)).clamp(0.0, 1.0);
                along(lo) * (1.0 - s) + along(hi) * s
            }
            System::B => {
                if n == 1 {
                    return if plane == self.planes[0] { along(0) } else { 0.0 };
                }
                match bracket(&self.planes, plane) {
                    Some((p0, s)) => along(p0) * (1.0 - s) + along(p0 + 1) * s,
                    None => 0.0,
                }
            }
        }
    }

    /// The intensity in candela towards the direction `d` of the luminaire's frame (any length
    /// but 0; see the module documentation for the frame).
    pub fn intensity_towards(&self, d: DVec3) -> f64 {
        let d = d.normalize_or_zero();
        if d == DVec3::ZERO {
            return 0.0;
        }
        match self.system {
            System::C => {
                let gamma = (-d.z).clamp(-1.0, 1.0).acos().to_degrees();
                let c = d.y.atan2(d.x).to_degrees();
                self.intensity(c, gamma)
            }
            System::B => {
                let h = d.y.clamp(-1.0, 1.0).asin().to_degrees();
                let v = d.x.atan2(-d.z).to_degrees();
                self.intensity(v, h)
            }
        }
    }

    /// The luminous flux in lumens: ∫ I dΩ of the interpolated intensity over the sphere.
    pub fn flux(&self) -> f64 {
        let (na, np) = (self.angles.len(), self.planes.len());
        let rad = |a: f64| a.to_radians();
        // ∫ of the in-plane linear interpolant of plane p, times the solid-angle weight
        let along = |p: usize| -> f64 {
            (0..na - 1)
                .map(|a| {
                    let (x0, x1) = (rad(self.angles[a]), rad(self.angles[a + 1]));
                    weighted_linear(self.value(p, a), self.value(p, a + 1), x0, x1, self.system)
                })
                .sum()
        };
        let per_plane: Vec<f64> = (0..np).map(along).collect();
        match self.system {
            System::C if np == 1 => 2.0 * PI * per_plane[0],
            System::C => (0..np)
                .map(|p| {
                    let q = (p + 1) % np;
                    let width = (self.planes[q] - self.planes[p]).rem_euclid(360.0);
                    0.5 * rad(width) * (per_plane[p] + per_plane[q])
                })
                .sum(),
            System::B => (0..np.saturating_sub(1))
                .map(|p| 0.5 * rad(self.planes[p + 1] - self.planes[p]) * (per_plane[p] + per_plane[p + 1]))
                .sum(),
        }
    }

    /// The largest intensity of the table, in candela.
    pub fn peak(&self) -> f64 {
        self.candela.iter().copied().fold(0.0, f64::max)
    }
}

/// The cell of ascending `xs` that holds x, and x's fraction along it; `None` outside.
fn bracket(xs: &[f64], x: f64) -> Option<(usize, f64)> {
    let (first, last) = (xs[0], xs[xs.len() - 1]);
    if !(x >= first && x <= last) {
        return None;
    }
    let k = xs.partition_point(|&v| v <= x).clamp(1, xs.len() - 1);
    let (lo, hi) = (xs[k - 1], xs[k]);
    Some((k - 1, ((x - lo) / (hi - lo)).clamp(0.0, 1.0)))
}

/// ∫ from x0 to x1 of the linear function from i0 to i1, times sin x (type C: γ) or cos x
/// (type B: H), in closed form.
fn weighted_linear(i0: f64, i1: f64, x0: f64, x1: f64, system: System) -> f64 {
    let h = x1 - x0;
    let (w0, w1) = match system {
        // ∫ sin = cos x0 − cos x1; ∫ (x − x0) sin x = −h cos x1 + sin x1 − sin x0
        System::C => (x0.cos() - x1.cos(), -h * x1.cos() + x1.sin() - x0.sin()),
        // ∫ cos = sin x1 − sin x0; ∫ (x − x0) cos x = h sin x1 + cos x1 − cos x0
        System::B => (x1.sin() - x0.sin(), h * x1.sin() + x1.cos() - x0.cos()),
    };
    i0 * w0 + (i1 - i0) / h * w1
}

/// Planes given over part of the circle, and the mirrors that carry them over the rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mirrors {
    /// Every plane is given.
    None,
    /// About the C0–C180 plane: I(C) = I(360° − C).
    C0C180,
    /// About the C90–C270 plane: I(C) = I(180° − C).
    C90C270,
    /// About both planes.
    Both,
}

/// Type C planes over the whole circle from the planes `given` (angles in degrees, each with
/// its values) and their mirrors, sorted in [0, 360); a plane at 360° is the one at 0°. `line`
/// is where a fault is reported.
pub(crate) fn expand_planes(
    given: Vec<(f64, Vec<f64>)>,
    mirrors: Mirrors,
    line: usize,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), PhotometryError> {
    let norm = |c: f64| {
        let c = c.rem_euclid(360.0);
        if (360.0 - c).abs() < 1e-9 {
            0.0
        } else {
            c
        }
    };
    let images = |c: f64| -> Vec<f64> {
        match mirrors {
            Mirrors::None => vec![c],
            Mirrors::C0C180 => vec![c, 360.0 - c],
            Mirrors::C90C270 => vec![c, 180.0 - c],
            Mirrors::Both => vec![c, 360.0 - c, 180.0 - c, 180.0 + c],
        }
    };
    let mut out: Vec<(f64, Vec<f64>)> = Vec::new();
    for (c, values) in &given {
        for m in images(*c) {
            let m = norm(m);
            if !out.iter().any(|(o, _)| (o - m).abs() < 1e-6) {
                out.push((m, values.clone()));
            }
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    if out.is_empty() {
        return Err(PhotometryError::at(
            line,
            "no plane of intensities",
            "give at least one plane",
        ));
    }
    Ok(out.into_iter().unzip())
}
