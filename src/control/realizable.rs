//! The realizable H∞ designs: the Riccati (DGKF) central controllers where they apply, the
//! LMIs where only they can carry what is asked.
//!
//! # Method
//!
//! Both designs first find the optimal level γ*, then build the controller at the backed-off
//! level γ = (1 + δ)γ* ([`StateFeedbackOptions::backoff`], 1 % by default), never at γ* itself:
//! at the optimum the solution is not unique where the optimal face is flat (the solver's
//! point then moves with the rounding of the machine's BLAS kernels) and the controller is
//! ill-conditioned (I − XY singular, gains without bound). Above it the controller is unique
//! and well-conditioned, and the reported γ is a bound the verified closed-loop norm meets
//! without a tolerance.
//!
//! * **Riccati** ([`super::riccati`], [`super::riccati_output_feedback`]; Doyle, Glover,
//!   Khargonekar & Francis 1989, Zhou, Doyle & Glover ch. 16–17): γ* by bisection on the
//!   Riccati test, located to rounding by the test's margins (a smooth function of the
//!   plant's data, [`super::riccati`], "γ_opt to rounding"), then the central controller at
//!   γ — a unique, smooth function of the plant's data: perturbing the data by 1e-12 moves γ
//!   and the closed loop by about as much. It needs D₁₂ of full column rank (and for output
//!   feedback D₂₁ of full row rank); D₁₁ ≠ 0 by loop shifting. A decay rate α is met by designing for
//!   the shifted plant A + αI (the controller's own state matrix shifted back by −αI): the
//!   loop's eigenvalues then have Re λ < −α, and γ bounds the norm of the shifted loop, which
//!   is ≥ ‖T_zw‖∞ (maximum modulus), as in the LMIs.
//! * **LMI** ([`super::state_feedback`], [`super::output_feedback`]): where Riccati does not
//!   apply (rank-deficient D₁₂ or D₂₁), and for state feedback where the Riccati gain breaks
//!   the gain bound ‖K‖₂ ≤ κ (an LMI-only constraint). The LMI's back-off is a feasibility
//!   problem at the fixed level γ, whose interior-point solution is strictly inside the LMIs.
//!   A solve that fails on the prescaled problem is retried unscaled, and an output feedback
//!   whose elimination form fails is solved in the convexified form.
//!
//! Whatever the method, the result is verified independently: the closed loop is certified
//! stable, ‖T_zw‖∞ ≤ γ (Bruinsma–Steinbuch), the decay rate and the gain bound are met; if the
//! norm check fails, the back-off is widened (δ, 2δ, 4δ) before the design fails.

use nalgebra::DMatrix;

use super::design::{
    DesignError, certified_max_real, check_backoff, check_decay_rate, first_verified_level,
    tightened_decay_rate,
};
use super::hinf_norm::{HinfError, hinf_norm, max_real_eigenvalue};
use super::output_feedback::{
    OfForm, OutputFeedbackDesign, OutputFeedbackOptions, OutputFeedbackScaling,
    hinf_output_feedback_lmi, lmi_decay_rate,
};
use super::riccati::{
    GammaIterationOptions, RiccatiError, hinf_state_feedback_gain, hinf_state_feedback_optimal,
};
use super::riccati_output_feedback::{hinf_central_controller, hinf_output_feedback_optimal};
use super::state_feedback::{
    PlantScaling, StateFeedbackDesign, StateFeedbackOptions, check_requirements,
    hinf_state_feedback_lmi,
};
use super::system::{GeneralizedPlant, OutputFeedbackPlant};
use crate::control::lmi::{LmiError, ProblemSize, SolverStatus};
use crate::linalg;

/// Which method produced a realizable design.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignMethod {
    /// The Riccati central controller.
    Riccati,
    /// The LMIs.
    Lmi,
}

/// Which method a realizable design may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MethodChoice {
    /// Riccati where it applies and meets every requirement, else the LMIs.
    #[default]
    Auto,
    /// The LMIs only (for cross-checks).
    Lmi,
    /// Riccati only: an error where it does not apply.
    Riccati,
}

/// Relative width of the Riccati γ-iteration's bracket; the margins then locate γ* to
/// rounding within it (module docs).
const GAMMA_ITERATION_TOL: f64 = 1e-8;

/// The realizable state feedback: the Riccati central gain at (1 + δ)γ* when D₁₂ has full
/// column rank and the gain meets the bound, else the LMI design (module docs).
pub fn realizable_state_feedback(
    plant: &GeneralizedPlant,
    opts: &StateFeedbackOptions,
    choice: MethodChoice,
) -> Result<(StateFeedbackDesign, DesignMethod), DesignError> {
    opts.check()?;
    plant.check_attenuation_problem()?;
    if choice != MethodChoice::Lmi {
        match riccati_state_feedback(plant, opts) {
            Ok(design) => return Ok((design, DesignMethod::Riccati)),
            Err(e) if choice == MethodChoice::Riccati => return Err(e),
            Err(_) => {}
        }
    }
    let design = with_unscaled_retry(opts.scaling, |scaling| {
        hinf_state_feedback_lmi(
            plant,
            &StateFeedbackOptions {
                scaling,
                ..opts.clone()
            },
        )
    })?;
    Ok((design, DesignMethod::Lmi))
}

/// `solve(scaling)`, and once more without the prescaling when the scaled problem ends in a
/// solver failure. The prescaling (powers of two that balance A and bring the channels to
/// magnitude one) shortens most solves, but on some plants (a quarter car with tyre damping
/// and a weighted tyre deflection, D₁₁ ≠ 0, in the corpus) Clarabel fails on the scaled
/// problem and solves the unscaled one.
fn with_unscaled_retry<D>(
    scaling: bool,
    solve: impl Fn(bool) -> Result<D, DesignError>,
) -> Result<D, DesignError> {
    match solve(scaling) {
        Err(e) if scaling && retryable(&e) => solve(false),
        other => other,
    }
}

/// Failures that another form or scaling of the same LMIs may not have: the solver's, and a
/// controller that does not verify (an inexact optimum).
fn retryable(e: &DesignError) -> bool {
    matches!(
        e,
        DesignError::Lmi(LmiError::SolverFailed { .. })
            | DesignError::VerificationFailed { .. }
            | DesignError::Reconstruction(_)
            | DesignError::ClosedLoopUnstable { .. }
    )
}

/// The plant with A → A + αI.
fn shifted_plant(plant: &GeneralizedPlant, alpha: f64) -> Result<GeneralizedPlant, DesignError> {
    let n = plant.nstates();
    Ok(GeneralizedPlant::new(
        plant.a() + DMatrix::<f64>::identity(n, n) * alpha,
        plant.b1().clone(),
        plant.b2().clone(),
        plant.c1().clone(),
        plant.d11().clone(),
        plant.d12().clone(),
    )?)
}

fn riccati_failed(e: RiccatiError) -> DesignError {
    DesignError::Unsupported(format!("the Riccati design does not apply: {e}"))
}

/// The Riccati state feedback (module docs), verified; an error where it does not apply or
/// breaks the gain bound.
fn riccati_state_feedback(
    plant: &GeneralizedPlant,
    opts: &StateFeedbackOptions,
) -> Result<StateFeedbackDesign, DesignError> {
    let alpha = tightened_decay_rate(opts.decay_rate);
    let shifted = shifted_plant(plant, alpha)?;
    let iteration = GammaIterationOptions {
        rel_tol: GAMMA_ITERATION_TOL,
        ..GammaIterationOptions::default()
    };
    let optimum = hinf_state_feedback_optimal(&shifted, &iteration).map_err(riccati_failed)?;
    let gamma_opt = optimum.gamma_optimal;
    first_verified_level(gamma_opt, opts.backoff.max(f64::EPSILON), |level| {
        let k = match hinf_state_feedback_gain(&shifted, level) {
            Ok(gain) => gain.k,
            Err(e) => return Ok(Err(riccati_failed(e))),
        };
        let cl = plant.closed_loop(&k)?;
        let max_real = certified_max_real(cl.a())?;
        let norm = hinf_norm(&cl)?.value;
        if norm > level {
            return Ok(Err(DesignError::VerificationFailed {
                gamma: level,
                closed_loop: norm,
            }));
        }
        let gain_norm = linalg::sigma_max(&k).ok_or(HinfError::Numerical("SVD of K"))?;
        // A broken gain bound sends `realizable_state_feedback` to the LMIs.
        check_requirements(
            StateFeedbackDesign {
                k,
                gamma: level,
                gamma_reached: gamma_opt,
                closed_loop_norm: norm,
                closed_loop_max_real: max_real,
                gain_norm,
                q: DMatrix::zeros(0, 0),
                y: DMatrix::zeros(0, 0),
                scaling: PlantScaling::identity(plant),
                status: SolverStatus::Solved,
                iterations: optimum.tests as u32,
                solve_time: 0.0,
                size: ProblemSize::default(),
            },
            opts,
        )
        .map(Ok)
    })
}

/// The realizable output feedback: the DGKF central controller at (1 + δ)γ* where D₁₂ and
/// D₂₁ have full rank, else the LMI design (module docs).
pub fn realizable_output_feedback(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
    choice: MethodChoice,
) -> Result<(OutputFeedbackDesign, DesignMethod), DesignError> {
    check_backoff(opts.backoff)?;
    plant.check_attenuation_problem()?;
    if choice != MethodChoice::Lmi {
        match riccati_output_feedback(plant, opts) {
            Ok(design) => return Ok((design, DesignMethod::Riccati)),
            Err(e) if choice == MethodChoice::Riccati => return Err(e),
            Err(_) => {}
        }
    }
    // The elimination form first (smaller), then the convexified LMI, each prescaled and
    // then unscaled: the first that gives a verified controller.
    let forms: &[OfForm] = match opts.form {
        OfForm::Elimination => &[OfForm::Elimination, OfForm::General],
        _ => std::slice::from_ref(&opts.form),
    };
    let mut last = None;
    for &form in forms {
        match with_unscaled_retry(opts.scaling, |scaling| {
            hinf_output_feedback_lmi(
                plant,
                &OutputFeedbackOptions {
                    scaling,
                    form,
                    ..opts.clone()
                },
            )
        }) {
            Ok(design) => return Ok((design, DesignMethod::Lmi)),
            Err(e) if retryable(&e) => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.expect("at least one form"))
}

/// The DGKF output feedback (module docs), verified on the unshifted plant.
fn riccati_output_feedback(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
) -> Result<OutputFeedbackDesign, DesignError> {
    let alpha = lmi_decay_rate(opts);
    let shifted = OutputFeedbackPlant::new(
        shifted_plant(plant.plant(), alpha)?,
        plant.c2().clone(),
        plant.d21().clone(),
        plant.d22().clone(),
    )?;
    let iteration = GammaIterationOptions {
        rel_tol: GAMMA_ITERATION_TOL,
        ..GammaIterationOptions::default()
    };
    let optimum = hinf_output_feedback_optimal(&shifted, &iteration).map_err(riccati_failed)?;
    let gamma_opt = optimum.gamma_optimal;
    let n = plant.plant().nstates();
    first_verified_level(gamma_opt, opts.backoff.max(f64::EPSILON), |level| {
        let central = match hinf_central_controller(&shifted, level) {
            Ok(Ok(c)) => c,
            Ok(Err(reason)) => {
                return Ok(Err(DesignError::Unsupported(format!(
                    "the Riccati test fails at γ = {level:.6e}: {reason}"
                ))));
            }
            Err(e) => return Err(riccati_failed(e)),
        };
        // The controller of the shifted plant, its own state matrix shifted back: the loop
        // is the shifted loop minus αI.
        let ac = &central.ac - DMatrix::<f64>::identity(n, n) * alpha;
        let (bc, cc, dc) = (central.bc, central.cc, central.dc);
        let cl = plant.closed_loop(&ac, &bc, &cc, &dc)?;
        let max_real = certified_max_real(cl.a())?;
        let norm = hinf_norm(&cl)?.value;
        if norm > level {
            return Ok(Err(DesignError::VerificationFailed {
                gamma: level,
                closed_loop: norm,
            }));
        }
        check_decay_rate(max_real, opts.decay_rate)?;
        let controller_max_real = max_real_eigenvalue(&ac)?;
        Ok(Ok(OutputFeedbackDesign {
            form: OfForm::Riccati,
            ac,
            bc,
            cc,
            dc,
            gamma: level,
            gamma_reached: gamma_opt,
            closed_loop_norm: norm,
            closed_loop_max_real: max_real,
            controller_max_real,
            coupling_condition: 1.0 / (1.0 - central.spectral_radius / (level * level)),
            scaling: OutputFeedbackScaling::identity(plant),
            status: SolverStatus::Solved,
            iterations: optimum.tests as u32,
            solve_time: 0.0,
            size: ProblemSize::default(),
        }))
    })
}
