//! The direct solve: dense LU of (I − ρF) per band (faer), refused beyond the memory budget.

use super::gather::residual;
use super::solution::{IterationRecord, Solution};
use crate::error::{Error, Result};
use crate::formfactor::FormFactors;
use crate::mesh::Elements;
use crate::progress::Progress;
use crate::scene::{SolverMethod, SolverSettings};
use std::time::Instant;

pub(super) fn direct(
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
    let src = el.source();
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
        let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| src[i * bands + k]);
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
        indirect: Vec::new(),
    })
}
