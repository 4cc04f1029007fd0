//! The exchange solved: one dense LU for the radiosities J, then G, q, Q and the unknown
//! temperatures; each group's (object's) totals and means.

use super::model::ThermalProblem;
use super::STEFAN_BOLTZMANN;
use crate::error::{Error, Result};
use crate::scene::Boundary;

/// The solved exchange, per surface (SI units when the geometry is in metres).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalSolution {
    /// T, K (given, or solved for flux and adiabatic surfaces).
    pub temperature: Vec<f64>,
    /// Net radiative flux q = J − G leaving each surface, W/m².
    pub flux: Vec<f64>,
    /// Net radiative heat Q = A q leaving each surface, W.
    pub heat: Vec<f64>,
    /// Radiosity J (emitted plus reflected), W/m².
    pub radiosity: Vec<f64>,
    /// Irradiation G (arriving: from the surfaces and the ambient), W/m².
    pub irradiation: Vec<f64>,
    /// Black-body emissive power σT⁴, W/m².
    pub emissive_power: Vec<f64>,
    /// Net heat the ambient gains, Σ_i A_i F_i,amb (J_i − σT_amb⁴), W (0 when closed).
    pub ambient_heat: f64,
    /// The energy balance |Σ_i Q_i − ambient_heat| relative to Σ_i |Q_i| + |ambient_heat|.
    pub balance: f64,
}

/// One group's (object's) results: totals of Q and A, area means of the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupResult {
    pub name: String,
    pub area: f64,
    /// Area-weighted mean emissivity.
    pub emissivity: f64,
    /// The fixed temperature where every surface has the same; otherwise (ΣA σT⁴ / σΣA)^¼, the
    /// temperature of the group's mean emissive power, K.
    pub temperature: f64,
    /// Q / A, W/m².
    pub flux: f64,
    /// Σ Q, W.
    pub heat: f64,
    /// Area-weighted mean J, W/m².
    pub radiosity: f64,
    /// Area-weighted mean G, W/m².
    pub irradiation: f64,
}

/// The share of a set of surfaces' view that must reach the ambient for the ambient to fix
/// their temperatures when none is fixed: below, the opening is within the error of the view
/// factors (a closed room's rows with a small obstacle miss 1 by up to about 0.5% by default),
/// and the temperatures it gave would be the factors' error.
pub const AMBIENT_ANCHOR: f64 = 0.01;

impl ThermalProblem {
    /// Solves the exchange. Errors: surfaces whose temperatures no fixed temperature or ambient
    /// determines; a fixed heat flux that would need a temperature below absolute zero.
    pub fn solve(&self) -> Result<ThermalSolution> {
        self.check_determined()?;
        match &self.bands {
            Some(bands) => self.solve_bands(bands),
            None => self.solve_grey(),
        }
    }

    /// The grey exchange (module docs of [`super`]), each surface at its `emissivity`.
    pub(super) fn solve_grey(&self) -> Result<ThermalSolution> {
        use faer::linalg::solvers::Solve;
        let n = self.len();
        let eb_amb = self.ambient.map_or(0.0, |t| STEFAN_BOLTZMANN * t.powi(4));
        // Step: one row per surface: J_i − ρ_i Σ F_ij J_j = ε_i σT_i⁴ + ρ_i F_ia E_a, or
        // J_i − Σ F_ij J_j = q_i + F_ia E_a for a fixed flux
        let weight = |i: usize| match self.surfaces[i].boundary {
            Boundary::Temperature(_) => 1.0 - self.surfaces[i].emissivity,
            _ => 1.0,
        };
        let m = faer::Mat::<f64>::from_fn(n, n, |i, j| {
            let v = -weight(i) * self.factor(i, j);
            if i == j {
                1.0 + v
            } else {
                v
            }
        });
        let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| {
            let s = &self.surfaces[i];
            let seen = weight(i) * self.ambient_factor(i) * eb_amb;
            match s.boundary {
                Boundary::Temperature(t) => s.emissivity * STEFAN_BOLTZMANN * t.powi(4) + seen,
                b => b.net_flux().unwrap_or(0.0) + seen,
            }
        });
        let x = m.partial_piv_lu().solve(&rhs);
        let j: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();

        // Step: G, q, Q, and the unknown temperatures from q = ε (σT⁴ − G)
        let g: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| self.factor(i, k) * j[k]).sum::<f64>() + self.ambient_factor(i) * eb_amb)
            .collect();
        let mut out = ThermalSolution {
            temperature: Vec::with_capacity(n),
            flux: Vec::with_capacity(n),
            heat: Vec::with_capacity(n),
            emissive_power: Vec::with_capacity(n),
            ambient_heat: 0.0,
            balance: 0.0,
            radiosity: j,
            irradiation: g,
        };
        for i in 0..n {
            let s = &self.surfaces[i];
            let (jv, gv) = (out.radiosity[i], out.irradiation[i]);
            let q = jv - gv;
            let eb = match s.boundary {
                Boundary::Temperature(t) => STEFAN_BOLTZMANN * t.powi(4),
                b => {
                    let q_given = b.net_flux().unwrap_or(0.0);
                    let eb = gv + q_given / s.emissivity;
                    if eb < -1e-9 * (gv.abs() + (q_given / s.emissivity).abs()) {
                        return Err(Error::Invalid {
                            message: format!(
                                "`{}` cannot absorb a net {:.6e} W/m²: it receives G = {gv:.6e} W/m² and absorbs at most εG = {:.6e} W/m²",
                                s.name,
                                -q_given,
                                s.emissivity * gv
                            ),
                            hint: "a fixed heat flux below −εG would need a temperature below absolute zero: take less heat away, or fix the temperature".into(),
                        });
                    }
                    eb.max(0.0)
                }
            };
            if !(q.is_finite() && eb.is_finite()) {
                return Err(Error::NonFinite {
                    stage: "thermal solve".into(),
                    place: format!("the net flux of `{}`", s.name),
                    value: q,
                    hint: "the exchange matrix is singular: check that every surface sees the others or the ambient"
                        .into(),
                    element: None,
                });
            }
            out.temperature.push(match s.boundary {
                Boundary::Temperature(t) => t,
                _ => (eb / STEFAN_BOLTZMANN).powf(0.25),
            });
            out.flux.push(q);
            out.heat.push(s.area * q);
            out.emissive_power.push(eb);
        }

        // Step: the ambient's gain and the energy balance
        out.ambient_heat = (0..n)
            .map(|i| self.surfaces[i].area * self.ambient_factor(i) * (out.radiosity[i] - eb_amb))
            .sum();
        let total: f64 = out.heat.iter().sum();
        let scale: f64 = out.heat.iter().map(|q| q.abs()).sum::<f64>() + out.ambient_heat.abs();
        out.balance = if scale > 0.0 {
            (total - out.ambient_heat).abs() / scale
        } else {
            0.0
        };
        Ok(out)
    }

    /// Every set of surfaces that exchange with each other needs a fixed temperature or a view
    /// of the ambient; otherwise its temperatures are not determined (a closed enclosure of
    /// flux and adiabatic surfaces has a solution only when the fluxes balance, and then every
    /// temperature could be raised alike).
    fn check_determined(&self) -> Result<()> {
        let n = self.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for i in 0..n {
            for j in i + 1..n {
                if self.coupling[i * n + j] > 0.0 {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                }
            }
        }
        // a set is anchored by a fixed temperature, or by a view of the ambient larger than the
        // factors' own error
        let (mut fixed, mut open, mut area) = (vec![false; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let s = &self.surfaces[i];
            let r = root(&mut parent, i);
            fixed[r] |= s.boundary.temperature().is_some() || s.area <= 0.0;
            open[r] += s.area * self.ambient_factor(i);
            area[r] += s.area;
        }
        let anchored = |r: usize| fixed[r] || open[r] > AMBIENT_ANCHOR * area[r];
        let loose: Vec<usize> = (0..n).filter(|&i| !anchored(root(&mut parent, i))).collect();
        if loose.is_empty() {
            return Ok(());
        }
        let mut names: Vec<&str> = Vec::new();
        let first = root(&mut parent, loose[0]);
        for &i in loose.iter().filter(|&&i| root(&mut parent, i) == first) {
            let g = self.groups[self.group[i]].as_str();
            if !names.contains(&g) {
                names.push(g);
            }
        }
        let sees = if self.ambient.is_some() {
            format!(
                "they see the ambient through only {:.2}% of their view, within the view factors' error",
                100.0 * open[first] / area[first]
            )
        } else {
            "they see no ambient".to_string()
        };
        let shown: Vec<String> = names.iter().take(6).map(|s| format!("`{s}`")).collect();
        let more = if names.len() > 6 {
            format!(" and {} more", names.len() - 6)
        } else {
            String::new()
        };
        Err(Error::Invalid {
            message: format!(
                "the temperatures of {}{more} are not determined: none of them has a fixed temperature and {sees}",
                shown.join(", ")
            ),
            hint: "with only heat fluxes and adiabatic surfaces every temperature could rise alike: fix the temperature of one of them, or give the open enclosure an ambient temperature".into(),
        })
    }
}

impl ThermalSolution {
    /// The results summed and averaged per group of `problem` (its objects).
    pub fn groups(&self, problem: &ThermalProblem) -> Vec<GroupResult> {
        let (names, group) = problem.groups();
        let mut out: Vec<GroupResult> = names
            .iter()
            .map(|name| GroupResult {
                name: name.clone(),
                area: 0.0,
                emissivity: 0.0,
                temperature: 0.0,
                flux: 0.0,
                heat: 0.0,
                radiosity: 0.0,
                irradiation: 0.0,
            })
            .collect();
        let mut eb = vec![0.0; names.len()];
        let mut count = vec![0usize; names.len()];
        let mut fixed: Vec<Option<Option<f64>>> = vec![None; names.len()];
        for (i, s) in problem.surfaces.iter().enumerate() {
            let k = group[i];
            // zero-area groups are averaged by count
            let w = if s.area > 0.0 { s.area } else { 1e-300 };
            let o = &mut out[k];
            o.area += s.area;
            o.emissivity += w * problem.emissivity_at(i, self.temperature[i]);
            o.heat += self.heat[i];
            o.radiosity += w * self.radiosity[i];
            o.irradiation += w * self.irradiation[i];
            eb[k] += w * self.emissive_power[i];
            count[k] += 1;
            let t = s.boundary.temperature();
            fixed[k] = match fixed[k] {
                None => Some(t),
                Some(prev) if prev == t => Some(prev),
                Some(_) => Some(None),
            };
        }
        for (k, o) in out.iter_mut().enumerate() {
            if count[k] == 0 {
                continue;
            }
            let w = problem
                .surfaces
                .iter()
                .zip(group)
                .filter(|(_, &g)| g == k)
                .map(|(s, _)| if s.area > 0.0 { s.area } else { 1e-300 })
                .sum::<f64>();
            // one emissivity for the whole group is kept exactly
            let mut eps = (0..problem.len())
                .filter(|&i| group[i] == k)
                .map(|i| problem.emissivity_at(i, self.temperature[i]));
            let first = eps.next().unwrap_or(0.0);
            o.emissivity = if eps.all(|e| e == first) {
                first
            } else {
                o.emissivity / w
            };
            o.radiosity /= w;
            o.irradiation /= w;
            o.flux = if o.area > 0.0 { o.heat / o.area } else { 0.0 };
            o.temperature = match fixed[k] {
                Some(Some(t)) => t,
                _ => (eb[k] / w / STEFAN_BOLTZMANN).powf(0.25),
            };
        }
        out
    }
}

impl ThermalSolution {
    /// The results of each surface (facet) as rows like [`ThermalSolution::groups`]'.
    pub fn surfaces(&self, problem: &ThermalProblem) -> Vec<GroupResult> {
        problem
            .surfaces
            .iter()
            .enumerate()
            .map(|(i, s)| GroupResult {
                name: s.name.clone(),
                area: s.area,
                emissivity: problem.emissivity_at(i, self.temperature[i]),
                temperature: self.temperature[i],
                flux: self.flux[i],
                heat: self.heat[i],
                radiosity: self.radiosity[i],
                irradiation: self.irradiation[i],
            })
            .collect()
    }
}
