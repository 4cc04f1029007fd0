//! The thermal problem: surfaces with their emissivity and boundary condition, the view factors
//! between them (conditioned in f64: reciprocal, and closed in an enclosure) and the ambient.

use crate::error::{Error, Result};
use crate::scene::{emissivity_problem, Boundary};
use crate::viewfactor::ViewFactors;

/// One grey, diffuse, opaque surface.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalSurface {
    pub name: String,
    /// Area, in the square of the length unit of the factors' geometry (m² for W and W/m²).
    pub area: f64,
    /// Hemispherical total emissivity ε in (0, 1]; the reflectance is 1 − ε.
    pub emissivity: f64,
    pub boundary: Boundary,
}

/// What conditioning did to the factors as given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// Smallest and largest row sum Σ_j F_ij as given (surfaces of positive area).
    pub row_sum_min: f64,
    pub row_sum_max: f64,
    /// Largest |A_i F_ij − A_j F_ji| / max(A_i F_ij, A_j F_ji) as given, over pairs with a
    /// factor above 1e-6.
    pub reciprocity_error: f64,
    /// Largest change of one factor F_ij.
    pub largest_change: f64,
    /// Whether the surfaces were taken as a closed enclosure (no ambient): rows made to sum to 1.
    pub closed: bool,
}

/// The most a row of a closed enclosure's factors may fall short of (or exceed) 1 before
/// closing it would hide an opening: beyond, the enclosure is reported as open.
pub const MAX_OPEN_FRACTION: f64 = 0.02;

/// Surfaces, their factors and the ambient, checked and conditioned; see the module docs.
#[derive(Debug, Clone)]
pub struct ThermalProblem {
    pub surfaces: Vec<ThermalSurface>,
    /// The conditioned coupling G_ij = A_i F_ij (symmetric), row-major.
    pub(super) coupling: Vec<f64>,
    /// Ambient temperature, K; `None`: a closed enclosure.
    pub ambient: Option<f64>,
    /// Group of each surface (index into `groups`); each surface its own group by default.
    pub(super) group: Vec<usize>,
    pub(super) groups: Vec<String>,
    pub conditioning: Conditioning,
    /// Emissivities per spectral band, for non-grey surfaces ([`ThermalProblem::with_bands`]).
    pub(super) bands: Option<super::bands::Bands>,
}

fn invalid(message: String, hint: &str) -> Error {
    Error::Invalid {
        message,
        hint: hint.into(),
    }
}

impl ThermalProblem {
    /// Checks the surfaces and the factors F (row-major, `surfaces.len()`² values, F_ij from i
    /// to j) and conditions the factors. With `ambient` (K) the enclosure is open: each row's
    /// shortfall 1 − Σ_j F_ij sees a black ambient at that temperature. Without, the surfaces
    /// must close: a row that misses 1 by more than [`MAX_OPEN_FRACTION`] is an error.
    pub fn new(surfaces: Vec<ThermalSurface>, factors: &[f64], ambient: Option<f64>) -> Result<ThermalProblem> {
        let n = surfaces.len();
        if n == 0 {
            return Err(invalid("the thermal problem has no surface".into(), "give it surfaces"));
        }
        if factors.len() != n * n {
            return Err(invalid(
                format!("{} view factors for {n} surfaces (expected {})", factors.len(), n * n),
                "give one factor for every ordered pair of surfaces",
            ));
        }
        for s in &surfaces {
            check_surface(s)?;
        }
        if let Some(t) = ambient {
            if !(t >= 0.0 && t.is_finite()) {
                return Err(invalid(
                    format!("the ambient temperature {t} K is below absolute zero or not finite"),
                    "temperatures are absolute, in kelvin: 20 °C is 293.15 K",
                ));
            }
        }
        if let Some(k) = factors.iter().position(|f| !(f.is_finite() && *f >= -1e-9)) {
            return Err(invalid(
                format!(
                    "the view factor from `{}` to `{}` is {}, not a finite number at least 0",
                    surfaces[k / n].name,
                    surfaces[k % n].name,
                    factors[k]
                ),
                "view factors lie in [0, 1]",
            ));
        }
        let area: Vec<f64> = surfaces.iter().map(|s| s.area).collect();
        let (coupling, conditioning) = condition(&area, factors, ambient.is_none(), &surfaces)?;
        Ok(ThermalProblem {
            group: (0..n).collect(),
            groups: surfaces.iter().map(|s| s.name.clone()).collect(),
            surfaces,
            coupling,
            ambient,
            conditioning,
            bands: None,
        })
    }

    /// A problem over the rows of a view-factor matrix, with each row's emissivity and
    /// boundary.
    pub fn from_view_factors(
        vf: &ViewFactors,
        emissivity: &[f64],
        boundary: &[Boundary],
        ambient: Option<f64>,
    ) -> Result<ThermalProblem> {
        let n = vf.len();
        if emissivity.len() != n || boundary.len() != n {
            return Err(invalid(
                format!(
                    "{} emissivities and {} boundaries for {n} surfaces",
                    emissivity.len(),
                    boundary.len()
                ),
                "give one of each per surface",
            ));
        }
        let surfaces = (0..n)
            .map(|i| ThermalSurface {
                name: vf.names[i].clone(),
                area: vf.area[i],
                emissivity: emissivity[i],
                boundary: boundary[i],
            })
            .collect();
        let factors: Vec<f64> = (0..n * n).map(|k| vf.f(k / n, k % n)).collect();
        ThermalProblem::new(surfaces, &factors, ambient)
    }

    /// Groups the surfaces for reports and messages (an object's facets): `group[i]` indexes
    /// `names`.
    pub fn grouped(mut self, group: &[u32], names: &[String]) -> Result<ThermalProblem> {
        if group.len() != self.len() || group.iter().any(|&g| g as usize >= names.len()) {
            return Err(invalid(
                format!(
                    "{} group indices for {} surfaces and {} groups",
                    group.len(),
                    self.len(),
                    names.len()
                ),
                "give every surface the index of its group",
            ));
        }
        self.group = group.iter().map(|&g| g as usize).collect();
        self.groups = names.to_vec();
        Ok(self)
    }

    /// Number of surfaces.
    pub fn len(&self) -> usize {
        self.surfaces.len()
    }

    /// Whether there are no surfaces (never, for a checked problem).
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty()
    }

    /// The conditioned factor F_ij.
    pub fn factor(&self, i: usize, j: usize) -> f64 {
        let a = self.surfaces[i].area;
        if a > 0.0 {
            self.coupling[i * self.len() + j] / a
        } else {
            0.0
        }
    }

    /// The factor from surface i to the ambient, 1 − Σ_j F_ij (0 in a closed enclosure and for
    /// surfaces of zero area).
    pub fn ambient_factor(&self, i: usize) -> f64 {
        let a = self.surfaces[i].area;
        if self.ambient.is_none() || a <= 0.0 {
            return 0.0;
        }
        let n = self.len();
        let row: f64 = self.coupling[i * n..(i + 1) * n].iter().sum();
        1.0 - row / a
    }

    /// The group names and each surface's group.
    pub fn groups(&self) -> (&[String], &[usize]) {
        (&self.groups, &self.group)
    }
}

fn check_surface(s: &ThermalSurface) -> Result<()> {
    let what = format!("`{}`", s.name);
    if let Some((message, hint)) = emissivity_problem(s.emissivity, &what).or_else(|| s.boundary.problem(&what)) {
        return Err(Error::Invalid { message, hint });
    }
    if !(s.area >= 0.0 && s.area.is_finite()) {
        return Err(invalid(
            format!("area {} of `{}` is not a finite number at least 0", s.area, s.name),
            "check the surface's geometry",
        ));
    }
    Ok(())
}

/// Reciprocity (averaging), then a symmetric scaling D (AF) D to the target row sums (1 in a
/// closed enclosure; in an open one each row's own sum, at most 1), then the last rounding on
/// the diagonal so the rows hold their targets exactly.
fn condition(
    area: &[f64],
    factors: &[f64],
    closed: bool,
    surfaces: &[ThermalSurface],
) -> Result<(Vec<f64>, Conditioning)> {
    let n = area.len();
    // Step: the factors as given: row sums and reciprocity
    let row_sum = |i: usize| factors[i * n..(i + 1) * n].iter().sum::<f64>();
    let (mut row_min, mut row_max, mut worst) = (f64::INFINITY, f64::NEG_INFINITY, 0usize);
    for i in (0..n).filter(|&i| area[i] > 0.0) {
        let s = row_sum(i);
        if (s - 1.0).abs() > (row_sum(worst) - 1.0).abs() || area[worst] <= 0.0 {
            worst = i;
        }
        row_min = row_min.min(s);
        row_max = row_max.max(s);
    }
    if !row_min.is_finite() {
        return Err(invalid(
            "every surface of the thermal problem has zero area".into(),
            "check the geometry",
        ));
    }
    if closed && (row_sum(worst) - 1.0).abs() > MAX_OPEN_FRACTION {
        return Err(invalid(
            format!(
                "the surfaces do not form a closed enclosure: the view factors from `{}` sum to {:.4}, not 1",
                surfaces[worst].name,
                row_sum(worst)
            ),
            "give an ambient temperature for what the surfaces see beyond themselves, or close the enclosure",
        ));
    }
    if row_max > 1.0 + MAX_OPEN_FRACTION {
        return Err(invalid(
            format!(
                "the view factors from `{}` sum to {:.4}, more than 1",
                surfaces[worst].name, row_max
            ),
            "the factors are too coarse: refine them (a finer element size or quadrature)",
        ));
    }
    let mut reciprocity_error: f64 = 0.0;
    let mut g = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (area[i] * factors[i * n + j], area[j] * factors[j * n + i]);
            let m = x.max(y);
            if m > 0.0 && (factors[i * n + j] > 1e-6 || factors[j * n + i] > 1e-6) {
                reciprocity_error = reciprocity_error.max((x - y).abs() / m);
            }
            g[i * n + j] = 0.5 * (x + y);
        }
    }
    // Step: symmetric scaling to the targets (Sinkhorn–Knopp, symmetric form)
    let target: Vec<f64> = (0..n)
        .map(|i| {
            let s: f64 = g[i * n..(i + 1) * n].iter().sum();
            if area[i] <= 0.0 || s <= 0.0 {
                s
            } else if closed {
                area[i]
            } else {
                s.min(area[i])
            }
        })
        .collect();
    let mut d = vec![1.0; n];
    for _ in 0..500 {
        let mut err: f64 = 0.0;
        let sums: Vec<f64> = (0..n)
            .map(|i| d[i] * (0..n).map(|j| g[i * n + j] * d[j]).sum::<f64>())
            .collect();
        for i in 0..n {
            if sums[i] > 0.0 && target[i] > 0.0 {
                err = err.max((sums[i] / target[i] - 1.0).abs());
                d[i] *= (target[i] / sums[i]).sqrt();
            }
        }
        if err < 1e-14 {
            break;
        }
    }
    for i in 0..n {
        for j in 0..n {
            g[i * n + j] *= d[i] * d[j];
        }
    }
    for i in 0..n {
        let s: f64 = g[i * n..(i + 1) * n].iter().sum();
        if s > 0.0 {
            g[i * n + i] += target[i] - s;
        }
    }
    // Step: the largest change of a factor
    let mut largest_change: f64 = 0.0;
    for i in (0..n).filter(|&i| area[i] > 0.0) {
        for j in 0..n {
            largest_change = largest_change.max((g[i * n + j] / area[i] - factors[i * n + j]).abs());
        }
    }
    Ok((
        g,
        Conditioning {
            row_sum_min: row_min,
            row_sum_max: row_max,
            reciprocity_error,
            largest_change,
            closed,
        },
    ))
}
