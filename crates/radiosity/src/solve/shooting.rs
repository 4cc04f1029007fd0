//! Progressive refinement by shooting (Cohen, Chen, Wallace & Greenberg 1988): the element with
//! the most unshot power shoots first, F_ji = G_ij / A_j read from row i of the symmetric
//! coupling; the paper's ambient term is kept in [`Solution::ambient`] for the display of
//! intermediate solutions.

use super::gather::{emitted_power, gather_row};
use super::solution::{IterationRecord, Observer, Solution};
use crate::error::Result;
use crate::formfactor::FormFactors;
use crate::mesh::Elements;
use crate::progress::Progress;
use crate::scene::{SolverMethod, SolverSettings};
use std::time::Instant;

pub(super) fn shooting(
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
    let (mut b, mut unshot) = start(el, ff, initial);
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
        indirect: Vec::new(),
    })
}

/// B and the unshot radiosity to start from: E and E, or for a warm start from `initial` B₀,
/// B₀ plus its residual and the residual; buried elements shoot nothing.
fn start(el: &Elements, ff: &FormFactors, initial: Option<&[f64]>) -> (Vec<f64>, Vec<f64>) {
    let bands = el.bands;
    let n = el.len();
    let src = el.source();
    let (b, mut unshot) = match initial {
        None => (src.to_vec(), src.to_vec()),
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
                    r[at] = src[at] + el.reflectance[at] * g[k] - b0[at];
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
    (b, unshot)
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
