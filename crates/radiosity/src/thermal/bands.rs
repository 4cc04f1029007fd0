//! Non-grey surfaces by spectral bands (the band, or semigrey, model: Modest ch. 7.4, Siegel &
//! Howell ch. 6): the wavelengths are cut at the band edges λ_1 < … < λ_m (µm) into m + 1 bands,
//! and each surface has one emissivity per band, grey within it.
//!
//! A surface at T emits in band b the black body's share of it, F_b(T) σT⁴, where F_b(T) =
//! F(λ_b T) − F(λ_{b−1} T) and F(λT) is the black body's fraction below λT. Each band is then
//! its own grey exchange, J_b = ε_b F_b(T) σT⁴ + (1 − ε_b) G_b with G_b = Σ_j F_ij J_b,j + F_ia
//! F_b(T_a) σT_a⁴ (the ambient is black), and the net flux is the sum over the bands, q =
//! Σ_b ε_b (F_b(T) σT⁴ − G_b). Fixed temperatures make it linear (one LU per band); a fixed
//! flux or an adiabatic surface has an unknown T that couples the bands through F_b(T), so
//! those temperatures are found by Newton's method on q(T) = q_given. Its Jacobian is exact
//! up to the derivative of each band's black-body power, taken by a central difference:
//! ∂q_u/∂T_v = Σ_b ε_b,u (δ_uv − (F M_b⁻¹ diag ε_b)_uv) ∂(F_b σT⁴)/∂T_v, with M_b = I − diag(1 −
//! ε_b) F. The first guess is the grey solution with each surface's total emissivity at its
//! reference temperature (`ThermalSurface::emissivity`, set by [`ThermalProblem::with_bands`]).
//!
//! F(λT) is the series of Chang & Rhee (1984), F = 15/π⁴ Σ_n e^{−nζ}/n (ζ³ + 3ζ²/n + 6ζ/n² +
//! 6/n³) with ζ = c₂/(λT), for ζ ≥ 1, and 1 − 15/π⁴ ∫₀^ζ x³/(eˣ − 1) dx by its Bernoulli series
//! below; both to about 1e-15. Cost: per Newton step and band one dense LU and as many solves as
//! unknown temperatures, O(n³): meant for the hundreds to few thousands of surfaces of a
//! thermal model, as the grey solve is.

use super::model::ThermalProblem;
use super::solve::ThermalSolution;
use super::STEFAN_BOLTZMANN;
use crate::error::{Error, Result};
pub use crate::scene::MAX_BAND_EDGES;
use crate::scene::{band_edges_problem, Boundary};

/// The second radiation constant c₂ = hc/k, µm·K (CODATA 2018, exact in the SI).
pub const SECOND_RADIATION_CONSTANT: f64 = 14_387.768_775_039_337;

/// The Newton steps allowed before the banded exchange is reported as not converging.
const MAX_NEWTON_STEPS: usize = 60;

/// The band edges (µm, increasing) and each surface's emissivity per band.
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    /// λ_1 < … < λ_m, in µm: m + 1 bands, the first from 0 and the last to infinity.
    pub edges: Vec<f64>,
    /// `emissivity[i][b]`: surface i in band b, in (0, 1].
    pub emissivity: Vec<Vec<f64>>,
}

/// The black body's fraction of its emissive power below the wavelength λ at temperature T,
/// F(λT) for `lambda_t` = λT in µm·K (0 at 0, 1 at infinity).
pub fn blackbody_fraction(lambda_t: f64) -> f64 {
    if lambda_t.is_nan() {
        return f64::NAN;
    }
    if lambda_t <= 0.0 {
        return 0.0;
    }
    if lambda_t == f64::INFINITY {
        return 1.0;
    }
    let z = SECOND_RADIATION_CONSTANT / lambda_t;
    let norm = 15.0 / std::f64::consts::PI.powi(4);
    if z >= 1.0 {
        // e^{-nz} < 1e-18 from n = 42 / z on
        let terms = ((42.0 / z).ceil() as usize).max(1);
        let mut sum = 0.0;
        for n in (1..=terms).rev() {
            let n = n as f64;
            sum += (-n * z).exp() / n * (z * z * z + 3.0 * z * z / n + 6.0 * z / (n * n) + 6.0 / (n * n * n));
        }
        norm * sum
    } else {
        // ∫₀^z x³/(eˣ − 1) dx = Σ_k B_k z^{k+3} / ((k + 3) k!), Bernoulli numbers B_k
        const TERMS: [(i32, f64); 9] = [
            (3, 1.0 / 3.0),
            (4, -1.0 / 8.0),
            (5, 1.0 / 60.0),
            (7, -1.0 / 5040.0),
            (9, 1.0 / 272_160.0),
            (11, -1.0 / 13_305_600.0),
            (13, 1.0 / 622_702_080.0),
            (15, -691.0 / (2730.0 * 15.0 * 479_001_600.0)),
            (17, 7.0 / (6.0 * 17.0 * 87_178_291_200.0)),
        ];
        let integral: f64 = TERMS.iter().map(|&(p, c)| c * z.powi(p)).sum();
        1.0 - norm * integral
    }
}

/// The black body's share F_b(T) of each band at `t` (K): `edges.len() + 1` values summing to 1.
pub fn band_fractions(edges: &[f64], t: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(edges.len() + 1);
    let mut below = 0.0;
    for &e in edges {
        let f = blackbody_fraction(e * t);
        out.push(f - below);
        below = f;
    }
    out.push(1.0 - below);
    out
}

impl ThermalProblem {
    /// The same problem with non-grey surfaces: `edges` (µm) cut the spectrum into
    /// `edges.len() + 1` bands and `emissivity[i]` gives surface i one emissivity per band.
    /// Each surface's grey `emissivity` becomes its total emissivity Σ_b ε_b F_b(T) at its
    /// fixed temperature, or, for the others, at the highest temperature the problem gives (a
    /// fixed one or the ambient): the first guess of the solve, and script-F's grey value.
    pub fn with_bands(mut self, edges: &[f64], emissivity: Vec<Vec<f64>>) -> Result<ThermalProblem> {
        let invalid = |message: String, hint: &str| Error::Invalid {
            message,
            hint: hint.into(),
        };
        if let Some((message, hint)) = band_edges_problem(edges) {
            return Err(Error::Invalid { message, hint });
        }
        if emissivity.len() != self.len() {
            return Err(invalid(
                format!("{} band emissivities for {} surfaces", emissivity.len(), self.len()),
                "give every surface its emissivities",
            ));
        }
        for (s, e) in self.surfaces.iter().zip(&emissivity) {
            if e.len() != edges.len() + 1 {
                return Err(invalid(
                    format!(
                        "`{}` has {} band emissivities for {} bands",
                        s.name,
                        e.len(),
                        edges.len() + 1
                    ),
                    "give one emissivity per band: one more than the band edges",
                ));
            }
            if let Some(x) = e.iter().find(|x| !(**x > 0.0 && **x <= 1.0)) {
                return Err(invalid(
                    format!("emissivity {x} of `{}` in a band is outside (0, 1]", s.name),
                    "each band's emissivity is in (0, 1] (1: black in that band)",
                ));
            }
        }
        let hottest = self
            .surfaces
            .iter()
            .filter_map(|s| s.boundary.temperature())
            .chain(self.ambient)
            .fold(0.0_f64, f64::max);
        for (s, e) in self.surfaces.iter_mut().zip(&emissivity) {
            let t = s.boundary.temperature().unwrap_or(hottest);
            let f = band_fractions(edges, t);
            // at 0 K every fraction is 0 but the last: the longest band's emissivity
            s.emissivity = e
                .iter()
                .zip(&f)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                .clamp(f64::MIN_POSITIVE, 1.0);
        }
        self.bands = Some(Bands {
            edges: edges.to_vec(),
            emissivity,
        });
        Ok(self)
    }

    /// The bands, if the surfaces are not grey.
    pub fn bands(&self) -> Option<&Bands> {
        self.bands.as_ref()
    }

    /// Surface i's total hemispherical emissivity at `t` (K): its grey emissivity, or Σ_b ε_b
    /// F_b(t) over the bands.
    pub fn emissivity_at(&self, i: usize, t: f64) -> f64 {
        match &self.bands {
            None => self.surfaces[i].emissivity,
            Some(b) => band_fractions(&b.edges, t)
                .iter()
                .zip(&b.emissivity[i])
                .map(|(f, e)| f * e)
                .sum(),
        }
    }

    /// The banded exchange (module docs): each band's grey exchange at the temperatures of the
    /// moment, Newton's method on the unknown temperatures.
    pub(super) fn solve_bands(&self, bands: &Bands) -> Result<ThermalSolution> {
        let n = self.len();
        let unknown: Vec<usize> = (0..n)
            .filter(|&i| self.surfaces[i].boundary.temperature().is_none())
            .collect();
        let given = |i: usize| self.surfaces[i].boundary.net_flux().unwrap_or(0.0);
        let mut t: Vec<f64> = if unknown.is_empty() {
            (0..n)
                .map(|i| self.surfaces[i].boundary.temperature().unwrap_or(0.0))
                .collect()
        } else {
            self.solve_grey()?.temperature
        };
        let scale = t
            .iter()
            .chain(self.ambient.iter())
            .map(|t| STEFAN_BOLTZMANN * t.powi(4))
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut step = 0;
        loop {
            let pass = self.band_pass(bands, &t, &unknown);
            let residual: Vec<f64> = unknown.iter().map(|&u| pass.flux[u] - given(u)).collect();
            let worst = residual.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
            if !worst.is_finite() {
                return Err(not_converged("the net fluxes are not finite"));
            }
            if worst <= 1e-12 * scale {
                return Ok(self.band_solution(pass, t));
            }
            step += 1;
            if step > MAX_NEWTON_STEPS {
                return Err(not_converged(&format!(
                    "after {MAX_NEWTON_STEPS} Newton steps a net flux still misses its value by {worst:.3e} W/m²"
                )));
            }
            // Step: the Newton step, halved until every temperature stays above half its value
            let jac = faer::Mat::<f64>::from_fn(unknown.len(), unknown.len(), |a, b| {
                pass.jacobian[a * unknown.len() + b]
            });
            let rhs = faer::Mat::<f64>::from_fn(unknown.len(), 1, |a, _| -residual[a]);
            use faer::linalg::solvers::Solve;
            let dt = jac.partial_piv_lu().solve(&rhs);
            let mut damp = 1.0;
            while unknown
                .iter()
                .enumerate()
                .any(|(a, &u)| t[u] + damp * dt[(a, 0)] < 0.5 * t[u])
                && damp > 1e-6
            {
                damp *= 0.5;
            }
            for (a, &u) in unknown.iter().enumerate() {
                t[u] = (t[u] + damp * dt[(a, 0)]).max(1e-3);
            }
        }
    }

    /// One pass at the temperatures `t`: every band's grey exchange, the fluxes, and the
    /// Jacobian of the unknown surfaces' fluxes in their temperatures.
    fn band_pass(&self, bands: &Bands, t: &[f64], unknown: &[usize]) -> BandPass {
        use faer::linalg::solvers::Solve;
        let n = self.len();
        let nb = bands.edges.len() + 1;
        let power = |t: f64| -> Vec<f64> {
            let s = STEFAN_BOLTZMANN * t.powi(4);
            band_fractions(&bands.edges, t).into_iter().map(|f| f * s).collect()
        };
        let e: Vec<Vec<f64>> = t.iter().map(|&t| power(t)).collect();
        // ∂(F_b σT⁴)/∂T of the unknown surfaces, by central differences
        let de: Vec<Vec<f64>> = unknown
            .iter()
            .map(|&u| {
                let h = 1e-5 * t[u].max(1.0);
                let (hi, lo) = (power(t[u] + h), power((t[u] - h).max(0.0)));
                let span = t[u] + h - (t[u] - h).max(0.0);
                hi.iter().zip(&lo).map(|(a, b)| (a - b) / span).collect()
            })
            .collect();
        let amb = self.ambient.map(power).unwrap_or_else(|| vec![0.0; nb]);
        let mut pass = BandPass {
            radiosity: vec![0.0; n],
            irradiation: vec![0.0; n],
            flux: vec![0.0; n],
            jacobian: vec![0.0; unknown.len() * unknown.len()],
        };
        for b in 0..nb {
            let eps = |i: usize| bands.emissivity[i][b];
            let m = faer::Mat::<f64>::from_fn(n, n, |i, j| {
                let v = -(1.0 - eps(i)) * self.factor(i, j);
                if i == j {
                    1.0 + v
                } else {
                    v
                }
            });
            let lu = m.partial_piv_lu();
            let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| {
                eps(i) * e[i][b] + (1.0 - eps(i)) * self.ambient_factor(i) * amb[b]
            });
            let j = lu.solve(&rhs);
            for i in 0..n {
                let g = (0..n).map(|k| self.factor(i, k) * j[(k, 0)]).sum::<f64>() + self.ambient_factor(i) * amb[b];
                pass.radiosity[i] += j[(i, 0)];
                pass.irradiation[i] += g;
                pass.flux[i] += eps(i) * (e[i][b] - g);
            }
            if unknown.is_empty() {
                continue;
            }
            // X = M⁻¹ diag(ε) on the unknown columns, then F X on the unknown rows
            let cols = faer::Mat::<f64>::from_fn(n, unknown.len(), |i, a| if i == unknown[a] { eps(i) } else { 0.0 });
            let x = lu.solve(&cols);
            for (r, &u) in unknown.iter().enumerate() {
                for (c, &v) in unknown.iter().enumerate() {
                    let fx: f64 = (0..n).map(|k| self.factor(u, k) * x[(k, c)]).sum();
                    let delta = if u == v { 1.0 } else { 0.0 };
                    pass.jacobian[r * unknown.len() + c] += eps(u) * (delta - fx) * de[c][b];
                }
            }
        }
        pass
    }

    /// The solution of a converged pass at the temperatures `t`.
    fn band_solution(&self, pass: BandPass, t: Vec<f64>) -> ThermalSolution {
        let n = self.len();
        let eb_amb = self.ambient.map_or(0.0, |t| STEFAN_BOLTZMANN * t.powi(4));
        let heat: Vec<f64> = (0..n).map(|i| self.surfaces[i].area * pass.flux[i]).collect();
        let ambient_heat: f64 = (0..n)
            .map(|i| self.surfaces[i].area * self.ambient_factor(i) * (pass.radiosity[i] - eb_amb))
            .sum();
        let total: f64 = heat.iter().sum();
        let scale: f64 = heat.iter().map(|q| q.abs()).sum::<f64>() + ambient_heat.abs();
        ThermalSolution {
            temperature: (0..n)
                .map(|i| match self.surfaces[i].boundary {
                    Boundary::Temperature(k) => k,
                    _ => t[i],
                })
                .collect(),
            flux: pass.flux,
            heat,
            radiosity: pass.radiosity,
            irradiation: pass.irradiation,
            emissive_power: t.iter().map(|t| STEFAN_BOLTZMANN * t.powi(4)).collect(),
            ambient_heat,
            balance: if scale > 0.0 {
                (total - ambient_heat).abs() / scale
            } else {
                0.0
            },
        }
    }
}

/// One pass of the banded exchange, summed over the bands.
struct BandPass {
    radiosity: Vec<f64>,
    irradiation: Vec<f64>,
    flux: Vec<f64>,
    /// ∂q_u/∂T_v over the unknown surfaces, row-major.
    jacobian: Vec<f64>,
}

fn not_converged(why: &str) -> Error {
    Error::Invalid {
        message: format!("the banded heat exchange did not converge: {why}"),
        hint: "a fixed heat flux may ask for more than a surface can absorb (a temperature below absolute zero): take less heat away, or fix the temperature".into(),
    }
}
