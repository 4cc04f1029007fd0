//! What a solve produces ([`Solution`], its convergence history) and how a caller watches one
//! ([`Observer`]): the types every solver shares.

use crate::mesh::Elements;
use crate::scene::SolverMethod;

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
