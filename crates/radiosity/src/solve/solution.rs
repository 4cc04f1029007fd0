//! What a solve produces ([`Solution`], its convergence history) and how a caller watches one
//! ([`Observer`]): the types every solver shares.

use crate::formfactor::FormFactors;
use crate::mesh::Elements;
use crate::scene::SolverMethod;
use rayon::prelude::*;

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
    /// The irradiance per element and band from reflected light, F (B − E), by the solver's
    /// own transport (hierarchical radiosity fills it; empty for the dense solvers, whose
    /// matrix gives it: [`Solution::indirect_irradiance`]).
    pub indirect: Vec<f64>,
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

impl Solution {
    /// The irradiance per element and band from reflected light, F (B − E) with B the
    /// displayed radiosity (shooting's ambient counts as reflected light arriving evenly): the
    /// solver's own when it gave one, else from the dense form factors `ff`; `None` when there
    /// is neither (then only the element values are known).
    pub fn indirect_irradiance(&self, el: &Elements, ff: &FormFactors) -> Option<Vec<f64>> {
        let bands = self.bands;
        if self.indirect.len() == el.len() * bands {
            return Some(self.indirect.clone());
        }
        if ff.coupling.is_empty() || ff.n != el.len() {
            return None;
        }
        let display = self.display_radiosity(el);
        let reflected: Vec<f64> = display.iter().zip(&el.emission).map(|(b, e)| b - e).collect();
        let n = ff.n;
        let mut out = vec![0.0; n * bands];
        out.par_chunks_mut(bands).enumerate().for_each(|(i, h)| {
            if ff.area[i] <= 0.0 {
                return;
            }
            let row = &ff.coupling[i * n..(i + 1) * n];
            for (j, &g) in row.iter().enumerate() {
                if g != 0.0 {
                    for b in 0..bands {
                        h[b] += g as f64 * reflected[j * bands + b];
                    }
                }
            }
            for b in 0..bands {
                h[b] = h[b] / ff.area[i] + if self.active[i] { self.ambient[b] } else { 0.0 };
            }
        });
        Some(out)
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
