//! Solvers for the radiosity equation B = E + ρ F B, all bands at once over one geometry.
//!
//! - `direct`: dense LU of (I − ρF) per band (faer), refused beyond a memory budget;
//! - `jacobi` and `gauss-seidel`: gathering sweeps (Cohen & Greenberg 1985);
//! - `shooting`: progressive refinement (Cohen, Chen, Wallace & Greenberg 1988): the element
//!   with the most unshot power shoots first; the ambient term of that paper is kept in
//!   [`Solution::ambient`] for display of intermediate solutions.
//!
//! All of them work on the symmetric coupling G_ij = A_i F_ij of [`FormFactors`], so row access
//! serves both gathering (F_ij = G_ij / A_i) and shooting (F_ji = G_ij / A_j). Elements with no
//! exposed area (buried inside objects) keep B = E.

use crate::error::{Error, Result};
use crate::formfactor::FormFactors;
use crate::mesh::Elements;
use crate::progress::Progress;
use crate::scene::{SolverMethod, SolverSettings};
use std::time::Instant;

/// One record of the convergence history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// Sweep (gathering), shot (shooting) or 1 (direct).
    pub iteration: u64,
    /// Seconds since the solve started.
    pub elapsed: f64,
    /// Largest |E + ρFB − B| over the largest B (gathering: of the iterate before the sweep).
    pub residual: f64,
    /// Unshot power over emitted power (shooting), or the residual power for the others.
    pub unshot: f64,
}

/// A solution: radiosity per element and band.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub bands: usize,
    /// B per element and band, element-major (`i * bands + b`).
    pub radiosity: Vec<f64>,
    /// Ambient radiosity per band (shooting only; zero otherwise): light not yet shot, spread
    /// evenly. Display B + ρ·ambient for intermediate results.
    pub ambient: Vec<f64>,
    /// Whether each element takes part (has exposed area); buried elements get no ambient.
    pub active: Vec<bool>,
    pub method: SolverMethod,
    pub iterations: u64,
    pub converged: bool,
    /// Whether the caller stopped the solve early (the values are the best so far).
    pub cancelled: bool,
    pub history: Vec<IterationRecord>,
    pub seconds: f64,
}

impl Solution {
    /// B + ρ·ambient per element and band: the values to display.
    pub fn display_radiosity(&self, el: &Elements) -> Vec<f64> {
        self.radiosity
            .iter()
            .enumerate()
            .map(|(k, b)| {
                if self.active[k / self.bands] {
                    b + el.reflectance[k] * self.ambient[k % self.bands]
                } else {
                    *b
                }
            })
            .collect()
    }
}

/// Watches a solve: intermediate solutions while the user waits (progressive display).
pub trait Observer {
    /// Called after every iteration; return true to be handed the current values.
    fn wants(&mut self, _iteration: u64, _elapsed: f64) -> bool {
        false
    }
    /// The current display values (B, plus ρ·ambient for shooting) per element and band.
    fn observe(&mut self, _iteration: u64, _elapsed: f64, _display: &[f64]) {}
    /// The convergence measure after every iteration (shooting: unshot over emitted power;
    /// gathering: the residual of the sweep), before [`Observer::wants`] is asked.
    fn measure(&mut self, _iteration: u64, _value: f64) {}
    /// Hierarchical solves, whose elements change while they refine: the current solution over
    /// the current leaves (elements, exposed fractions, radiosity per element and band), when
    /// [`Observer::wants`] said yes.
    fn observe_mesh(
        &mut self,
        _iteration: u64,
        _elapsed: f64,
        _elements: &crate::mesh::Elements,
        _exposed: &[f64],
        _display: &[f64],
    ) {
    }
}

/// Observes nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

/// Solves with the method in `settings`.
pub fn solve(el: &Elements, ff: &FormFactors, settings: &SolverSettings, progress: &dyn Progress) -> Result<Solution> {
    solve_observed(el, ff, settings, progress, &mut NoObserver)
}

/// Solves, handing intermediate solutions to `observer`. When `progress` asks to stop during
/// an iterative solve, the current solution is returned with `cancelled` set (and `converged`
/// false) rather than an error, so the caller can keep it.
pub fn solve_observed(
    el: &Elements,
    ff: &FormFactors,
    settings: &SolverSettings,
    progress: &dyn Progress,
    observer: &mut dyn Observer,
) -> Result<Solution> {
    solve_from(el, ff, settings, None, progress, observer)
}

/// Solves starting from `initial` (B per element and band, say the solution before a material
/// changed) instead of B = E: gathering sweeps from it, shooting shoots its residual
/// E + ρFB − B (which may be negative where light was taken away), so a small edit converges in
/// a few iterations and intermediate solutions stay close to the old one. The direct solve
/// ignores `initial`.
pub fn solve_from(
    el: &Elements,
    ff: &FormFactors,
    settings: &SolverSettings,
    initial: Option<&[f64]>,
    progress: &dyn Progress,
    observer: &mut dyn Observer,
) -> Result<Solution> {
    if let Some(b) = initial {
        if b.len() != el.len() * el.bands || b.iter().any(|x| !x.is_finite()) {
            return Err(Error::Invalid {
                message: format!(
                    "the initial solution has {} finite values, the scene needs {} ({} elements × {} bands)",
                    b.len(),
                    el.len() * el.bands,
                    el.len(),
                    el.bands
                ),
                hint: "start from a solution of the same meshed scene".into(),
            });
        }
    }
    let started = Instant::now();
    let mut sol = match settings.method {
        SolverMethod::Direct => direct(el, ff, settings, progress, started)?,
        SolverMethod::Jacobi => gather(el, ff, settings, false, initial, progress, started, observer)?,
        // over a dense matrix, `auto` is Gauss–Seidel (pipeline::solve_scene picks hierarchical
        // radiosity for large scenes before any matrix is made)
        SolverMethod::GaussSeidel | SolverMethod::Auto => {
            gather(el, ff, settings, true, initial, progress, started, observer)?
        }
        SolverMethod::Shooting => shooting(el, ff, settings, initial, progress, started, observer)?,
        SolverMethod::Hierarchical => {
            return Err(Error::Solver {
                message: "hierarchical radiosity does not solve over a dense form-factor matrix".into(),
                hint: "call pipeline::solve_scene (or hierarchical::solve), which builds its own links".into(),
            })
        }
    };
    sol.seconds = started.elapsed().as_secs_f64();
    sol.active = ff.area.iter().map(|&a| a > 0.0).collect();
    if sol.radiosity.iter().any(|b| !b.is_finite()) {
        return Err(Error::Solver {
            message: "the solution is not finite".into(),
            hint: "form factors may be wrong (rows summing over 1); try form_factors.method = \"analytic\"".into(),
        });
    }
    Ok(sol)
}

/// E + ρ Σ_j F_ij B_j − B_i for every element and band, and its largest magnitude.
pub fn residual(el: &Elements, ff: &FormFactors, b: &[f64]) -> f64 {
    let bands = el.bands;
    let n = el.len();
    let mut max_r: f64 = 0.0;
    let mut gathered = vec![0.0; bands];
    for i in 0..n {
        gather_row(ff, i, b, bands, &mut gathered);
        for k in 0..bands {
            let r = el.emission[i * bands + k] + el.reflectance[i * bands + k] * gathered[k] - b[i * bands + k];
            max_r = max_r.max(r.abs());
        }
    }
    max_r / b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300)
}

/// Σ_j F_ij B_j per band into `out`.
#[inline]
fn gather_row(ff: &FormFactors, i: usize, b: &[f64], bands: usize, out: &mut [f64]) {
    out.iter_mut().for_each(|x| *x = 0.0);
    let a = ff.area[i];
    if a <= 0.0 {
        return;
    }
    let row = &ff.coupling[i * ff.n..(i + 1) * ff.n];
    if bands == 3 {
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for (j, &g) in row.iter().enumerate() {
            let g = g as f64;
            s0 += g * b[3 * j];
            s1 += g * b[3 * j + 1];
            s2 += g * b[3 * j + 2];
        }
        out[0] = s0 / a;
        out[1] = s1 / a;
        out[2] = s2 / a;
    } else {
        for (j, &g) in row.iter().enumerate() {
            for k in 0..bands {
                out[k] += g as f64 * b[j * bands + k];
            }
        }
        out.iter_mut().for_each(|x| *x /= a);
    }
}

fn emitted_power(el: &Elements, ff: &FormFactors) -> f64 {
    let bands = el.bands;
    (0..el.len())
        .map(|i| ff.area[i] * (0..bands).map(|k| el.emission[i * bands + k]).sum::<f64>())
        .sum()
}

fn gather(
    el: &Elements,
    ff: &FormFactors,
    settings: &SolverSettings,
    in_place: bool,
    initial: Option<&[f64]>,
    progress: &dyn Progress,
    started: Instant,
    observer: &mut dyn Observer,
) -> Result<Solution> {
    let bands = el.bands;
    let n = el.len();
    let cap = settings.max_iterations.unwrap_or(10_000);
    let mut b = initial.map_or_else(|| el.emission.clone(), <[f64]>::to_vec);
    let mut next = b.clone();
    let mut history = Vec::new();
    let mut converged = false;
    let mut iterations = 0;
    let emitted = emitted_power(el, ff).max(1e-300);
    progress.start(
        if in_place {
            "solve (gauss-seidel)"
        } else {
            "solve (jacobi)"
        },
        cap,
    );
    let mut g = vec![0.0; bands];
    let omega = if in_place { settings.relaxation } else { 1.0 };
    let mut cancelled = false;
    while iterations < cap {
        if progress.cancelled() {
            cancelled = true;
            break;
        }
        // Step: one sweep; the largest change is the residual of the previous iterate
        let mut max_change: f64 = 0.0;
        let mut power_change = 0.0;
        for i in 0..n {
            gather_row(ff, i, &b, bands, &mut g);
            for k in 0..bands {
                let gathered = el.emission[i * bands + k] + el.reflectance[i * bands + k] * g[k];
                let d = gathered - b[i * bands + k];
                // successive over-relaxation (Gauss–Seidel only; ω = 1 is the plain sweep)
                let v = if in_place {
                    b[i * bands + k] + omega * d
                } else {
                    gathered
                };
                max_change = max_change.max(d.abs());
                power_change += d.abs() * ff.area[i];
                if in_place {
                    b[i * bands + k] = v;
                } else {
                    next[i * bands + k] = v;
                }
            }
        }
        if !in_place {
            std::mem::swap(&mut b, &mut next);
        }
        iterations += 1;
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        let residual = max_change / scale;
        history.push(IterationRecord {
            iteration: iterations,
            elapsed: started.elapsed().as_secs_f64(),
            residual,
            unshot: power_change / emitted,
        });
        progress.advance(1);
        let elapsed = started.elapsed().as_secs_f64();
        observer.measure(iterations, residual);
        if observer.wants(iterations, elapsed) {
            observer.observe(iterations, elapsed, &b);
        }
        if residual < settings.tolerance {
            converged = true;
            break;
        }
    }
    progress.finish();
    Ok(Solution {
        bands,
        radiosity: b,
        ambient: vec![0.0; bands],
        active: Vec::new(),
        method: if in_place {
            SolverMethod::GaussSeidel
        } else {
            SolverMethod::Jacobi
        },
        iterations,
        converged,
        cancelled,
        history,
        seconds: 0.0,
    })
}

fn shooting(
    el: &Elements,
    ff: &FormFactors,
    settings: &SolverSettings,
    initial: Option<&[f64]>,
    progress: &dyn Progress,
    started: Instant,
    observer: &mut dyn Observer,
) -> Result<Solution> {
    let bands = el.bands;
    let n = el.len();
    let cap = settings.max_iterations.unwrap_or(1000 * n as u64 + 1000);
    let (mut b, mut unshot) = match initial {
        None => (el.emission.clone(), el.emission.clone()),
        Some(b0) => {
            // shoot the residual r of the start: B₀ + (I − ρF)⁻¹ r = (I − ρF)⁻¹ E. As in a cold
            // start (B = E, unshot = E), B holds what was received, unshot what is not yet
            // passed on: B = B₀ + r, unshot = r.
            let mut r = vec![0.0; n * bands];
            let mut g = vec![0.0; bands];
            for i in 0..n {
                gather_row(ff, i, b0, bands, &mut g);
                for k in 0..bands {
                    let at = i * bands + k;
                    r[at] = el.emission[at] + el.reflectance[at] * g[k] - b0[at];
                }
            }
            (b0.iter().zip(&r).map(|(b, r)| b + r).collect(), r)
        }
    };
    for i in 0..n {
        if ff.area[i] <= 0.0 {
            unshot[i * bands..(i + 1) * bands].iter_mut().for_each(|x| *x = 0.0);
        }
    }
    // the convergence measure is unshot over emitted power; a warm start with the light turned
    // off measures against the power of the start instead
    let start_power: f64 = (0..n)
        .map(|i| ff.area[i] * (0..bands).map(|k| b[i * bands + k].abs()).sum::<f64>())
        .sum();
    let emitted = if initial.is_some() {
        emitted_power(el, ff).max(1e-9 * start_power)
    } else {
        emitted_power(el, ff)
    }
    .max(1e-300);
    let total_area: f64 = ff.area.iter().sum::<f64>().max(1e-300);
    // area-weighted mean reflectance per band, for the ambient term
    let mean_rho: Vec<f64> = (0..bands)
        .map(|k| (0..n).map(|i| ff.area[i] * el.reflectance[i * bands + k]).sum::<f64>() / total_area)
        .collect();
    // power to shoot: |unshot| (a warm start's residual can be negative)
    let mut power: Vec<f64> = (0..n)
        .map(|i| ff.area[i] * (0..bands).map(|k| unshot[i * bands + k].abs()).sum::<f64>())
        .collect();
    let mut history = Vec::new();
    let mut iterations = 0;
    let mut converged = false;
    let report_every = (n as u64 / 4).max(1);
    let mut cancelled = false;
    let omega = settings.relaxation;
    progress.start("solve (shooting)", cap);
    let mut shot = vec![0.0; bands];
    loop {
        // Step: the element with the most unshot power
        let (imax, pmax) = power
            .iter()
            .enumerate()
            .fold((0, -1.0), |acc, (i, &p)| if p > acc.1 { (i, p) } else { acc });
        let total_unshot: f64 = power.iter().sum();
        let ratio = total_unshot / emitted;
        observer.measure(iterations, ratio);
        if iterations % report_every == 0 || ratio < settings.tolerance || iterations >= cap {
            history.push(IterationRecord {
                iteration: iterations,
                elapsed: started.elapsed().as_secs_f64(),
                residual: ratio,
                unshot: ratio,
            });
            if progress.cancelled() {
                cancelled = true;
                break;
            }
        }
        if ratio < settings.tolerance || pmax <= 0.0 {
            converged = true;
            break;
        }
        if iterations >= cap {
            break;
        }
        // Step: shoot ω times its unshot radiosity to every element: ΔB_j += ρ_j F_ji ω ΔB_i.
        // Over-relaxed (ω > 1) it shoots ahead light it will receive later and keeps the
        // excess as negative unshot (Southwell relaxation with over-relaxation: Gortler, Cohen &
        // Slusallek 1994; Feda & Purgathofer 1992); ω = 1 is plain progressive refinement.
        let mut left = 0.0;
        for k in 0..bands {
            let u = unshot[imax * bands + k];
            shot[k] = omega * u;
            unshot[imax * bands + k] = (1.0 - omega) * u;
            left += unshot[imax * bands + k].abs();
        }
        power[imax] = left * ff.area[imax];
        let row = &ff.coupling[imax * n..(imax + 1) * n];
        for j in 0..n {
            // F_ji = G_ji / A_j; G is symmetric for the pair methods, so its row serves
            let g = if ff.symmetric {
                row[j]
            } else {
                ff.coupling[j * n + imax]
            };
            if g == 0.0 || ff.area[j] <= 0.0 {
                continue;
            }
            let fji = g as f64 / ff.area[j];
            let mut p = 0.0;
            for k in 0..bands {
                let d = el.reflectance[j * bands + k] * fji * shot[k];
                b[j * bands + k] += d;
                unshot[j * bands + k] += d;
                p += unshot[j * bands + k].abs();
            }
            power[j] = p * ff.area[j];
        }
        iterations += 1;
        if iterations % report_every == 0 {
            progress.advance(report_every);
        }
        let elapsed = started.elapsed().as_secs_f64();
        if observer.wants(iterations, elapsed) {
            let ambient = ambient_term(el, ff, &unshot, &mean_rho, total_area);
            let display: Vec<f64> = b
                .iter()
                .enumerate()
                .map(|(k, v)| v + el.reflectance[k] * ambient[k % bands])
                .collect();
            observer.observe(iterations, elapsed, &display);
        }
    }
    progress.finish();
    // Step: the ambient term of the light still unshot
    let ambient = ambient_term(el, ff, &unshot, &mean_rho, total_area);
    Ok(Solution {
        bands,
        radiosity: b,
        ambient,
        active: Vec::new(),
        method: SolverMethod::Shooting,
        iterations,
        converged,
        cancelled,
        history,
        seconds: 0.0,
    })
}

/// Cohen et al.'s ambient term: the unshot radiosity, spread evenly and multiplied by the
/// interreflection factor 1 / (1 − mean ρ), per band.
fn ambient_term(el: &Elements, ff: &FormFactors, unshot: &[f64], mean_rho: &[f64], total_area: f64) -> Vec<f64> {
    let bands = el.bands;
    (0..bands)
        .map(|k| {
            let u: f64 = (0..el.len()).map(|i| ff.area[i] * unshot[i * bands + k]).sum::<f64>() / total_area;
            u / (1.0 - mean_rho[k]).max(1e-6)
        })
        .collect()
}

fn direct(
    el: &Elements,
    ff: &FormFactors,
    settings: &SolverSettings,
    progress: &dyn Progress,
    started: Instant,
) -> Result<Solution> {
    use faer::linalg::solvers::Solve;
    let bands = el.bands;
    let n = el.len();
    let need = (n as u128) * (n as u128) * (8 + 4) + (n as u128) * 64;
    let budget = settings.memory_budget_mib as u128 * 1024 * 1024;
    if need > budget {
        return Err(Error::Solver {
            message: format!(
                "the direct solver needs about {:.0} MiB for {n} elements, over the budget of {} MiB",
                need as f64 / 1048576.0,
                settings.memory_budget_mib
            ),
            hint: "use solver.method = \"gauss-seidel\" or \"shooting\", a larger meshing.element_size, or raise solver.memory_budget_mib".into(),
        });
    }
    progress.start("solve (direct LU)", bands as u64);
    let mut b = vec![0.0; n * bands];
    for k in 0..bands {
        if progress.cancelled() {
            return Err(Error::Cancelled);
        }
        // Step: M = I − diag(ρ) F for this band
        let m = faer::Mat::<f64>::from_fn(n, n, |i, j| {
            let f = ff.f(i, j);
            let v = -el.reflectance[i * bands + k] * f;
            if i == j {
                1.0 + v
            } else {
                v
            }
        });
        let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| el.emission[i * bands + k]);
        // Step: LU with partial pivoting, then solve
        let lu = m.partial_piv_lu();
        let x = lu.solve(&rhs);
        for i in 0..n {
            b[i * bands + k] = x[(i, 0)];
        }
        progress.advance(1);
    }
    progress.finish();
    let res = residual(el, ff, &b);
    Ok(Solution {
        bands,
        radiosity: b,
        ambient: vec![0.0; bands],
        active: Vec::new(),
        method: SolverMethod::Direct,
        iterations: 1,
        converged: res < settings.tolerance.max(1e-9),
        cancelled: false,
        history: vec![IterationRecord {
            iteration: 1,
            elapsed: started.elapsed().as_secs_f64(),
            residual: res,
            unshot: 0.0,
        }],
        seconds: 0.0,
    })
}
