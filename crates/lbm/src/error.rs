//! The one error type of the crate.

use core::fmt;

/// What went wrong in the solver.
#[derive(Debug, Clone, PartialEq)]
pub enum LbmError {
    /// A parameter is out of its valid range (the message says which and why).
    InvalidParameter(String),
    /// The relaxation time derived from the units is too close to 1/2 for the operator.
    RelaxationTooClose {
        /// Relaxation time `τ = 3 ν Δt / Δx² + 1/2`.
        tau: f64,
        /// Smallest `τ` the operator accepts.
        min_tau: f64,
        /// Name of the collision operator.
        operator: &'static str,
    },
    /// The flow field blew up: a NaN, a non-positive density or a velocity above the Mach limit.
    Diverged {
        /// Time step at which it was detected (the lattice then refuses further steps until
        /// it is initialised or restored).
        step: u64,
        /// Simulated time in seconds at that step.
        time: f64,
        /// Lattice cell `[x, y, z]` where it was found.
        cell: [usize; 3],
        /// Position of that cell in metres.
        position: [f64; 3],
        /// What was found there.
        reason: Divergence,
    },
}

/// The kind of blow-up found by the divergence check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Divergence {
    /// A population or moment is not a number.
    NotANumber,
    /// The density (lattice units) is zero or negative.
    NonPositiveDensity(f64),
    /// The local Mach number `|u| / c_s` exceeds the configured limit.
    MachAboveLimit {
        /// Local Mach number.
        mach: f64,
        /// Configured limit.
        limit: f64,
    },
}

impl fmt::Display for LbmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidParameter(what) => write!(f, "invalid LBM parameter: {what}"),
            Self::RelaxationTooClose {
                tau,
                min_tau,
                operator,
            } => write!(
                f,
                "relaxation time tau = {tau:.6} is too close to 0.5 for the {operator} operator \
                 (needs tau >= {min_tau}); raise the lattice velocity, coarsen dx, lower the \
                 Reynolds number, or use TRT / the Smagorinsky model"
            ),
            Self::Diverged {
                step,
                time,
                cell,
                position,
                reason,
            } => write!(
                f,
                "LBM diverged at step {step} (t = {time:.6e} s) in cell {cell:?} \
                 (x = {:.4e}, {:.4e}, {:.4e} m): {reason}",
                position[0], position[1], position[2]
            ),
        }
    }
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotANumber => write!(f, "NaN in the populations"),
            Self::NonPositiveDensity(rho) => write!(f, "non-positive density {rho:.4e} (lattice)"),
            Self::MachAboveLimit { mach, limit } => {
                write!(f, "local Mach number {mach:.3} above the limit {limit:.3}")
            }
        }
    }
}

impl std::error::Error for LbmError {}
