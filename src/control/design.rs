//! What every H∞ design of this layer shares: the error type, the back-off from the optimum
//! and the levels it tries, the checks of the options, and the requirements (decay rate,
//! stability) checked on the final controller. The state-feedback and output-feedback LMIs
//! ([`super::state_feedback`], [`super::output_feedback`]), the Riccati designs
//! ([`super::realizable`]) and the paper's Theorems ([`super::paper`]) all report a
//! [`DesignError`] and back off through `first_verified_level`.
//!
//! # Back-off
//!
//! No controller is built at the optimal level γ* itself. There the feasible set of the LMIs
//! shrinks to a face that is flat in some directions (many solutions reach γ*, some with
//! unbounded gains), the explicit formulas for the controller are ill-conditioned, and which
//! point an interior-point method ends at depends on the processor's rounding. Every design
//! therefore finds γ* first and then builds its controller at the fixed level
//! γ = (1 + δ)γ* ([`DEFAULT_BACKOFF`] δ = 1 %, settable), where the problem is strictly
//! feasible; if that controller does not verify (its closed-loop norm above γ), at
//! (1 + 2δ)γ* and (1 + 4δ)γ*. At that level:
//!
//! - the Riccati designs ([`super::realizable`]) take the central controller of the DGKF
//!   formulas, which is unique;
//! - the LMI designs solve the LMIs at that level with no objective. Clarabel's answer to a
//!   feasibility problem is where its homogeneous embedding's central path stops: a point
//!   strictly inside every cone (all slacks positive), not on a face, which moves with the
//!   rounding only as much as the path does. On the 8-DOF car with a binding gain bound
//!   (‖K‖₂ ≤ 2e4, where the LMI route is taken), the gain differs by 1.5e-6 (Haswell kernel)
//!   and 2.8e-4 (Prescott) relative between OpenBLAS kernels, most of it inherited from γ*
//!   (2e-6 relative apart), which the solver's tolerances (1e-8) fix only that well on a
//!   singular optimum.
//!
//! No strictly convex conditioning term is added at the level: the point of least norm
//! ‖(Q̂, Ŷ)‖ (unique, through a second-order cone) lies on the boundary of the LMI, where an
//! interior-point method determines the solution only to about the square root of its
//! tolerances, so that it varies between kernels no less, costs more iterations and fails on
//! a corpus plant (README has the figures).

use nalgebra::DMatrix;
use thiserror::Error;

use super::hinf_norm::{HinfError, max_real_eigenvalue, stability_tolerance};
use super::lmi::LmiError;
use super::system::SystemError;

/// Errors of the H∞ designs (LMI and Riccati).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DesignError {
    /// Bad plant data or gain dimensions.
    #[error(transparent)]
    System(#[from] SystemError),
    /// The LMI problem failed (infeasible, solver status other than `Solved`, …).
    #[error(transparent)]
    Lmi(#[from] LmiError),
    /// The closed-loop H∞ norm could not be computed.
    #[error(transparent)]
    Hinf(#[from] HinfError),
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
    /// Q returned by the solver is not invertible.
    #[error("the solver returned a singular Q")]
    SingularQ,
    /// The closed loop with the computed controller is not stable, or not by more than the
    /// accuracy of its eigenvalues.
    #[error(
        "closed loop is not stable: max Re λ = {max_real:.6e} (stability needs < −{tolerance:.1e}, the accuracy of the eigenvalues)"
    )]
    ClosedLoopUnstable {
        /// Largest real part of the closed-loop eigenvalues.
        max_real: f64,
        /// The margin below 0 required (about 10³·ε_mach·‖A_cl‖₁).
        tolerance: f64,
    },
    /// The plant does not fit the chosen formulation.
    #[error("{0}")]
    Unsupported(String),
    /// The controller could not be recovered from the LMI solution.
    #[error("controller reconstruction failed: {0}")]
    Reconstruction(String),
    /// A singular problem whose minimizing solution did not verify, nor did any level tried
    /// above it.
    #[error(
        "the solution at the γ = {gamma_reached:.4e} the solver reached does not verify ({first}), and no level up to 10⁶ times it gave a controller that does (last: {last})"
    )]
    NoVerifiedLevel {
        /// γ of the minimizing solution.
        gamma_reached: f64,
        /// Why it failed.
        first: Box<DesignError>,
        /// Why the last level tried failed.
        last: Box<DesignError>,
    },
    /// The final controller does not meet a requirement of the user (gain bound, decay rate).
    #[error("{message}")]
    RequirementNotMet {
        /// Which requirement.
        requirement: Requirement,
        /// What the controller achieves against what was asked.
        message: String,
    },
    /// The closed-loop H∞ norm exceeds the LMI bound.
    #[error("closed-loop H∞ norm {closed_loop:.6e} exceeds the LMI bound γ = {gamma:.6e}")]
    VerificationFailed {
        /// γ from the LMI.
        gamma: f64,
        /// ‖T_zw‖∞ of the closed loop.
        closed_loop: f64,
    },
}

/// A requirement of the user on the final controller, checked after the solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requirement {
    /// ‖K‖₂ ≤ κ.
    GainBound,
    /// Every closed-loop Re λ ≤ −α.
    DecayRate,
    /// A hard limit on an output's peak for disturbances of bounded energy
    /// (`control/robust.rs`).
    OutputPeak,
    /// A plant some gain can stabilize (to the decay rate): a robust design's vertex with a
    /// slow mode no actuator reaches (`control/robust.rs`).
    Stabilizable,
    /// Every closed-loop Re λ ≤ −α_b, the decay floor of the paper's designs
    /// (`control/paper.rs`): a tenth of the open loop's slowest decay rate, set by the model,
    /// not by a setting.
    PaperDecayFloor,
}

/// The default back-off δ: 1 % above the optimal level, as MATLAB's `hinfsyn` leaves a
/// relative gap of the same order between its γ and the optimum.
pub(crate) const DEFAULT_BACKOFF: f64 = 0.01;

/// Checks the options every LMI design has: the strictness margin, the verification
/// tolerance and the decay rate.
pub(crate) fn check_common_options(
    margin: f64,
    verify_tol: f64,
    decay_rate: f64,
) -> Result<(), DesignError> {
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(DesignError::InvalidOption("margin must be finite and ≥ 0"));
    }
    if !(verify_tol >= 0.0) {
        return Err(DesignError::InvalidOption("verify_tol must be ≥ 0"));
    }
    if !(decay_rate.is_finite() && decay_rate >= 0.0) {
        return Err(DesignError::InvalidOption(
            "decay_rate must be finite and ≥ 0",
        ));
    }
    Ok(())
}

/// Checks a back-off δ: finite, in [0, 1].
pub(crate) fn check_backoff(delta: f64) -> Result<(), DesignError> {
    if !(delta.is_finite() && (0.0..=1.0).contains(&delta)) {
        return Err(DesignError::InvalidOption(
            "backoff must be a relative amount in [0, 1]",
        ));
    }
    Ok(())
}

/// The largest real part of the eigenvalues of a closed-loop matrix if it proves stability:
/// max Re λ < −τ with τ = [`stability_tolerance`] (10³·ε_mach·‖A‖₁).
pub(crate) fn certified_max_real(a: &DMatrix<f64>) -> Result<f64, DesignError> {
    let max_real = max_real_eigenvalue(a)?;
    let tolerance = stability_tolerance(a);
    if max_real < -tolerance {
        Ok(max_real)
    } else {
        Err(DesignError::ClosedLoopUnstable {
            max_real,
            tolerance,
        })
    }
}

/// How many times the back-off is widened (δ, 2δ, 4δ) when a controller does not verify.
const BACKOFF_TRIES: i32 = 3;

/// The back-off of every design: `attempt` at the levels (1 + δ)γ*, (1 + 2δ)γ*, (1 + 4δ)γ*
/// in turn, the first design it returns. An inner error (the controller at that level does
/// not verify, or none exists there) tries the next level, and the last one is returned when
/// none is left; an outer error ends the back-off.
pub(crate) fn first_verified_level<D>(
    gamma_opt: f64,
    delta: f64,
    mut attempt: impl FnMut(f64) -> Result<Result<D, DesignError>, DesignError>,
) -> Result<D, DesignError> {
    let mut last = None;
    for k in 0..BACKOFF_TRIES {
        match attempt(gamma_opt * (1.0 + delta * 2f64.powi(k)))? {
            Ok(design) => return Ok(design),
            Err(e) => last = Some(e),
        }
    }
    Err(last.expect("at least one back-off level"))
}

/// Relative margin by which the LMIs tighten the user's gain bound and decay rate, so that
/// the final controller meets them exactly despite the solver's tolerances.
pub(crate) const REQUIREMENT_MARGIN: f64 = 1e-4;

/// The decay rate a design imposes: the user's α, tightened by [`REQUIREMENT_MARGIN`].
pub(crate) fn tightened_decay_rate(decay_rate: f64) -> f64 {
    decay_rate * (1.0 + REQUIREMENT_MARGIN)
}

/// The paper's decay floor α_b ([`super::paper`], "The decay-rate floor of the backed-off
/// controllers") against the final closed loop's slowest mode; no floor when α_b = 0.
pub(crate) fn check_paper_decay_floor(max_real: f64, floor: f64) -> Result<(), DesignError> {
    if floor > 0.0 && max_real > -floor {
        return Err(DesignError::RequirementNotMet {
            requirement: Requirement::PaperDecayFloor,
            message: format!(
                "the slowest closed-loop mode has Re λ = {max_real:.6e}, slower than the floor \
                 −{floor:.4e} of the paper's designs (a tenth of the open loop's slowest decay \
                 rate)"
            ),
        });
    }
    Ok(())
}

/// The user's decay rate α against the final closed loop's slowest mode (no margin).
pub(crate) fn check_decay_rate(max_real: f64, decay_rate: f64) -> Result<(), DesignError> {
    if decay_rate > 0.0 && max_real > -decay_rate {
        return Err(DesignError::RequirementNotMet {
            requirement: Requirement::DecayRate,
            message: format!(
                "the slowest closed-loop mode has Re λ = {max_real:.6e}, slower than \
                 decay_rate = {decay_rate}"
            ),
        });
    }
    Ok(())
}
