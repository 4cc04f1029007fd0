//! Radiative heat exchange between grey, diffuse, opaque surfaces (the net-radiation method of
//! Hottel, Incropera & DeWitt ch. 13, Modest ch. 6).
//!
//! A [`ThermalProblem`] holds only small types: each surface's area, emissivity ε in (0, 1] and
//! [`Boundary`] (a fixed temperature, a fixed net heat flux, or adiabatic), the view-factor
//! matrix F between the surfaces and, for an open enclosure, the temperature of a black ambient
//! (the sky) seen through 1 − Σ_j F_ij. It never sees a scene, so any source of surfaces and
//! factors can make one: the scene's objects (`pipeline::thermal_problem`), a mesh, a View3D
//! file.
//!
//! [`ThermalProblem::solve`] solves J_i = ε_i σT_i⁴ + (1 − ε_i) G_i with G_i = Σ_j F_ij J_j +
//! F_i,amb σT_amb⁴ for every unknown. Grey surfaces make the problem linear in the radiosities J
//! whatever the boundaries: a fixed temperature gives J_i − (1 − ε_i) G_i = ε_i σT_i⁴, a fixed
//! net flux gives J_i − G_i = q_i (adiabatic: q_i = 0); one dense LU (faer) gives every J, and
//! each unknown temperature follows from q = ε (σT⁴ − G). Non-grey surfaces, one emissivity per
//! spectral band ([`bands`]: `ThermalProblem::with_bands`), couple the bands through each
//! unknown temperature and are solved by Newton's method. [`script_f`] gives Hottel's total
//! exchange factors of grey surfaces.
//!
//! The factors are conditioned in f64 before the solve ([`Conditioning`]): made reciprocal
//! (A_i F_ij = A_j F_ji, by averaging) and, in a closed enclosure, closed (every row sums to 1,
//! by a symmetric scaling D (AF) D that keeps reciprocity), so that the energy balance Σ_i Q_i
//! = 0 holds to rounding; in an open one, rows are only kept at most 1 and the rest goes to the
//! ambient, whose net gain then balances Σ_i Q_i.

pub mod bands;
mod model;
mod script_f;
mod solve;

pub use crate::scene::{Boundary, CELSIUS_OFFSET};
pub use model::{Conditioning, ThermalProblem, ThermalSurface, MAX_OPEN_FRACTION};
pub use script_f::{script_f, script_f_of, ScriptF};
pub use solve::{GroupResult, ThermalSolution, AMBIENT_ANCHOR};

/// The Stefan–Boltzmann constant σ, W/(m² K⁴) (CODATA 2018, exact in the SI).
pub const STEFAN_BOLTZMANN: f64 = 5.670374419e-8;
