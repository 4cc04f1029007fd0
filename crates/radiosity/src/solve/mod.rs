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

mod direct;
mod gather;
pub mod hierarchical;
mod shooting;
mod solution;

pub use gather::residual;
pub use solution::{IterationRecord, NoObserver, Observer, Solution};

use crate::error::{Error, Result};
use crate::formfactor::FormFactors;
use crate::mesh::Elements;
use crate::progress::Progress;
use crate::scene::{SolverMethod, SolverSettings};
use std::time::Instant;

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
        SolverMethod::Direct => direct::direct(el, ff, settings, progress, started)?,
        SolverMethod::Jacobi => gather::gather(el, ff, settings, false, initial, progress, started, observer)?,
        // over a dense matrix, `auto` is Gauss–Seidel (pipeline::solve_scene picks hierarchical
        // radiosity for large scenes before any matrix is made)
        SolverMethod::GaussSeidel | SolverMethod::Auto => {
            gather::gather(el, ff, settings, true, initial, progress, started, observer)?
        }
        SolverMethod::Shooting => shooting::shooting(el, ff, settings, initial, progress, started, observer)?,
        SolverMethod::Hierarchical => {
            return Err(Error::Solver {
                message: "hierarchical radiosity does not solve over a dense form-factor matrix".into(),
                hint: "call pipeline::solve_scene (or hierarchical::solve), which builds its own links".into(),
            })
        }
    };
    sol.seconds = started.elapsed().as_secs_f64();
    sol.active = ff.area.iter().map(|&a| a > 0.0).collect();
    if let Some(k) = sol.radiosity.iter().position(|b| !b.is_finite()) {
        let stage = format!("solve ({})", settings.method.as_str());
        let place = format!("the radiosity in band {}", k % el.bands.max(1));
        return Err(crate::finite::error(
            &stage,
            place,
            sol.radiosity[k],
            Some(k / el.bands.max(1)),
        ));
    }
    Ok(sol)
}
