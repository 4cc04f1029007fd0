//! Hottel's total exchange factors (script-F), the factors View3D writes with `emit = 1`.
//!
//! 𝓕_ij is the share of the black-body emissive power of surface i that surface j absorbs,
//! directly and after any number of diffuse reflections, counted so that the net exchange is
//! Q_ij = A_i 𝓕_ij σ(T_i⁴ − T_j⁴): with X = (I − F diag(ρ))⁻¹ F,
//! 𝓕_ij = ε_i ε_j X_ij, and to the black ambient 𝓕_i,amb = ε_i X_i,amb. Then
//! A_i 𝓕_ij = A_j 𝓕_ji, and Σ_j 𝓕_ij (+ 𝓕_i,amb) = ε_i; with every ε = 1, 𝓕 = F.

use super::model::ThermalProblem;
use crate::error::Result;

/// Total exchange factors between surfaces (or groups), row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptF {
    pub names: Vec<String>,
    /// Area of each row.
    pub area: Vec<f64>,
    /// 𝓕_ij, row-major.
    pub factors: Vec<f64>,
    /// 𝓕_i,amb for an open enclosure.
    pub ambient: Option<Vec<f64>>,
}

/// The total exchange factors of `problem`'s surfaces (its boundaries play no part). Grey
/// surfaces only: with bands the exchange factors differ per band and depend on the
/// temperatures, and a problem with bands is refused.
pub fn script_f(problem: &ThermalProblem) -> Result<ScriptF> {
    use faer::linalg::solvers::Solve;
    if let Some(b) = problem.bands() {
        return Err(crate::error::Error::Invalid {
            message: format!(
                "total exchange factors (script-F) are for grey surfaces; this problem has {} spectral bands",
                b.edges.len() + 1
            ),
            hint: "script-F (View3D's emit = 1) needs one emissivity per surface: give grey emissivities, or use the banded solve's fluxes".into(),
        });
    }
    let n = problem.len();
    let rho: Vec<f64> = problem.surfaces.iter().map(|s| 1.0 - s.emissivity).collect();
    // Step: (I − F diag(ρ)) X = [F | F_amb]
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| {
        let v = -problem.factor(i, j) * rho[j];
        if i == j {
            1.0 + v
        } else {
            v
        }
    });
    let open = problem.ambient.is_some();
    let cols = n + usize::from(open);
    let rhs = faer::Mat::<f64>::from_fn(n, cols, |i, j| {
        if j < n {
            problem.factor(i, j)
        } else {
            problem.ambient_factor(i)
        }
    });
    let x = m.partial_piv_lu().solve(&rhs);
    let eps = |i: usize| problem.surfaces[i].emissivity;
    let factors = (0..n * n)
        .map(|k| eps(k / n) * eps(k % n) * x[(k / n, k % n)])
        .collect();
    let ambient = open.then(|| (0..n).map(|i| eps(i) * x[(i, n)]).collect());
    Ok(ScriptF {
        names: problem.surfaces.iter().map(|s| s.name.clone()).collect(),
        area: problem.surfaces.iter().map(|s| s.area).collect(),
        factors,
        ambient,
    })
}

/// The total exchange factors of a view-factor matrix whose rows have emissivities
/// `emissivity`: a closed enclosure (rows made to sum to 1), or open (`closed = false`: each
/// row's rest goes to a black ambient, 𝓕_i,amb).
pub fn script_f_of(vf: &crate::viewfactor::ViewFactors, emissivity: &[f64], closed: bool) -> Result<ScriptF> {
    let adiabatic = vec![crate::scene::Boundary::Adiabatic; vf.len()];
    let ambient = (!closed).then_some(0.0);
    script_f(&ThermalProblem::from_view_factors(vf, emissivity, &adiabatic, ambient)?)
}

impl ScriptF {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// 𝓕_ij.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.factors[i * self.len() + j]
    }

    /// Factors between the groups of `problem` (its objects): A_I 𝓕_IJ = Σ_{i∈I, j∈J} A_i 𝓕_ij.
    pub fn grouped(&self, problem: &ThermalProblem) -> ScriptF {
        let (names, group) = problem.groups();
        let (n, m) = (self.len(), names.len());
        let mut area = vec![0.0; m];
        let mut exchange = vec![0.0; m * m];
        let mut ambient = self.ambient.as_ref().map(|_| vec![0.0; m]);
        for i in 0..n {
            let gi = group[i];
            area[gi] += self.area[i];
            for j in 0..n {
                exchange[gi * m + group[j]] += self.area[i] * self.get(i, j);
            }
            if let (Some(out), Some(a)) = (ambient.as_mut(), self.ambient.as_ref()) {
                out[gi] += self.area[i] * a[i];
            }
        }
        let per_area = |v: f64, a: f64| if a > 0.0 { v / a } else { 0.0 };
        let factors = (0..m * m).map(|k| per_area(exchange[k], area[k / m])).collect();
        if let Some(out) = ambient.as_mut() {
            for (v, &a) in out.iter_mut().zip(&area) {
                *v = per_area(*v, a);
            }
        }
        ScriptF {
            names: names.to_vec(),
            area,
            factors,
            ambient,
        }
    }
}
