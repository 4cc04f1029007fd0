//! Gathering: Jacobi and Gauss–Seidel sweeps over the dense coupling (Cohen & Greenberg 1985).
//! Each sweep gathers B_i = E_i + ρ_i Σ_j F_ij B_j for every element, with F_ij = G_ij / A_i
//! read from row i of the symmetric coupling.

use super::solution::{IterationRecord, Observer, Solution};
use crate::error::Result;
use crate::formfactor::FormFactors;
use crate::mesh::Elements;
use crate::progress::Progress;
use crate::scene::{SolverMethod, SolverSettings};
use std::time::Instant;

/// E + ρ Σ_j F_ij B_j − B_i for every element and band, and its largest magnitude.
pub fn residual(el: &Elements, ff: &FormFactors, b: &[f64]) -> f64 {
    let bands = el.bands;
    let n = el.len();
    let src = el.source();
    let mut max_r: f64 = 0.0;
    let mut gathered = vec![0.0; bands];
    for i in 0..n {
        gather_row(ff, i, b, bands, &mut gathered);
        for k in 0..bands {
            let r = src[i * bands + k] + el.reflectance[i * bands + k] * gathered[k] - b[i * bands + k];
            max_r = max_r.max(r.abs());
        }
    }
    max_r / b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300)
}

/// Σ_j F_ij B_j per band into `out`.
#[inline]
pub(super) fn gather_row(ff: &FormFactors, i: usize, b: &[f64], bands: usize, out: &mut [f64]) {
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

pub(super) fn emitted_power(el: &Elements, ff: &FormFactors) -> f64 {
    let bands = el.bands;
    let src = el.source();
    (0..el.len())
        .map(|i| ff.area[i] * (0..bands).map(|k| src[i * bands + k]).sum::<f64>())
        .sum()
}

pub(super) fn gather(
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
    let src = el.source();
    let mut b = initial.map_or_else(|| src.to_vec(), <[f64]>::to_vec);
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
                let gathered = src[i * bands + k] + el.reflectance[i * bands + k] * g[k];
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
        indirect: Vec::new(),
    })
}
