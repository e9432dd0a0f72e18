//! H∞ output feedback by the two Riccati equations of Doyle, Glover, Khargonekar & Francis
//! (DGKF): the test at a level γ, the central controller, and the γ-iteration. A numeric core
//! independent of the LMI designs ([`super::output_feedback`], [`super::output_feedback::elimination`]): only
//! [`care`], eigenvalues and, for the final check, [`hinf_norm`].
//!
//! # Problem
//!
//! Plant ẋ = Ax + B₁w + B₂u, z = C₁x + D₁₁w + D₁₂u, y = C₂x + D₂₁w + D₂₂u, a full-order
//! controller ẋc = Ac xc + Bc y, u = Cc xc + Dc y. The Riccati characterization below is that
//! of the *regular case*:
//!
//! * D₁₁ = 0,
//! * R₁ = D₁₂ᵀD₁₂ ≻ 0 (D₁₂ of full column rank) and R₂ = D₂₁D₂₁ᵀ ≻ 0 (D₂₁ of full row rank),
//!   neither normalized: D₁₂ᵀC₁ ≠ 0 and B₁D₂₁ᵀ ≠ 0 are allowed.
//!
//! D₁₁ ≠ 0 is reduced to D₁₁ = 0 by loop shifting, and D₂₂ ≠ 0 is handled at the end (both
//! below); until then D₁₁ = 0 and D₂₂ = 0.
//!
//! # The two Riccati equations (Zhou, Doyle & Glover, ch. 17; Glover & Doyle 1988)
//!
//! The normalization of Safonov, Limebeer & Chiang (u = R₁^{−½}ũ, y = R₂^{½}ỹ and orthogonal
//! changes of z and w, none of which changes the achievable γ) brings the plant to
//! D₁₂ = [0; I], D₂₁ = [0 I]; written back in the original data, the cross terms are removed
//! by the changes of variables u = −R₁⁻¹D₁₂ᵀC₁x + v (control) and, dually, the disturbance
//! split along D₂₁ (filter):
//!
//! ```text
//! A_x = A − B₂R₁⁻¹D₁₂ᵀC₁,   Q_x = C₁ᵀ(I − D₁₂R₁⁻¹D₁₂ᵀ)C₁ ⪰ 0,
//! A_y = A − B₁D₂₁ᵀR₂⁻¹C₂,   Q_y = B₁(I − D₂₁ᵀR₂⁻¹D₂₁)B₁ᵀ ⪰ 0,
//!
//! A_xᵀX + XA_x − X(B₂R₁⁻¹B₂ᵀ − γ⁻²B₁B₁ᵀ)X + Q_x = 0,   A_x − (B₂R₁⁻¹B₂ᵀ − γ⁻²B₁B₁ᵀ)X Hurwitz,
//! A_yY + YA_yᵀ − Y(C₂ᵀR₂⁻¹C₂ − γ⁻²C₁ᵀC₁)Y + Q_y = 0,   A_y − Y(C₂ᵀR₂⁻¹C₂ − γ⁻²C₁ᵀC₁) Hurwitz.
//! ```
//!
//! (The filter equation is the control equation of the dual plant (Aᵀ, C₁ᵀ, C₂ᵀ, B₁ᵀ, D₂₁ᵀ),
//! and is solved as such.) Under the assumptions below, a controller with the closed loop
//! stable and ‖T_zw‖∞ < γ exists iff
//!
//! 1. the control CARE has a stabilizing solution X∞ ⪰ 0,
//! 2. the filter CARE has a stabilizing solution Y∞ ⪰ 0,
//! 3. ρ(X∞Y∞) < γ² (the coupling condition).
//!
//! The set of such γ is an interval (γ_opt, ∞); γ = ∞ gives the H₂ (LQG) equations.
//!
//! # The central controller
//!
//! ```text
//! F∞ = −R₁⁻¹(B₂ᵀX∞ + D₁₂ᵀC₁),   L∞ = −(Y∞C₂ᵀ + B₁D₂₁ᵀ)R₂⁻¹,   Z∞ = (I − γ⁻²Y∞X∞)⁻¹,
//!
//! Ac = A + γ⁻²B₁B₁ᵀX∞ + B₂F∞ + Z∞L∞(C₂ + γ⁻²D₂₁B₁ᵀX∞),   Bc = −Z∞L∞,   Cc = F∞,   Dc = 0:
//! ```
//!
//! an observer for the state under the worst disturbance w* = γ⁻²B₁ᵀX∞x, with the full
//! information law u = F∞x on the estimate. For γ = ∞ it is the LQG controller.
//!
//! # D₁₁ ≠ 0: loop shifting (Safonov, Limebeer & Chiang 1989; Zhou, Doyle & Glover, § 17.2)
//!
//! With P₁₂ = D₁₂R₁⁻¹D₁₂ᵀ and P₂₁ = D₂₁ᵀR₂⁻¹D₂₁ (the projectors onto the range of D₁₂ and the
//! row space of D₂₁), the closed loop's feedthrough is D₁₁ + D₁₂DcD₂₁, and by Parrott's theorem
//!
//! ```text
//! min over Dc of σ̄(D₁₁ + D₁₂DcD₂₁) = γ₀ = max(σ̄((I − P₁₂)D₁₁), σ̄(D₁₁(I − P₂₁))),
//! ```
//!
//! so no γ ≤ γ₀ is achievable. For γ > γ₀, two steps, each an equivalence:
//!
//! 1. u = Dk y + ũ with the central Parrott completion: in the blocks
//!    D₁₁₁₁ = (I − P₁₂)D₁₁(I − P₂₁), D₁₁₁₂ = (I − P₁₂)D₁₁P₂₁, D₁₁₂₁ = P₁₂D₁₁(I − P₂₁),
//!
//!    ```text
//!    Dk = R₁⁻¹D₁₂ᵀ (−D₁₁ − D₁₁₂₁D₁₁₁₁ᵀ(γ²I − D₁₁₁₁D₁₁₁₁ᵀ)⁻¹D₁₁₁₂) D₂₁ᵀR₂⁻¹,
//!    ```
//!
//!    which makes σ̄(D̃₁₁) < γ for D̃₁₁ = D₁₁ + D₁₂DkD₂₁; the plant for ũ is
//!    (A + B₂DkC₂, B₁ + B₂DkD₂₁, B₂, C₁ + D₁₂DkC₂, D̃₁₁, D₁₂, C₂, D₂₁).
//! 2. With D = D̃₁₁/γ the matrix Θ = [−D, (I − DDᵀ)^½; (I − DᵀD)^½, Dᵀ] is orthogonal, and
//!    T ↦ Θ₁₁ + Θ₁₂T(I − Θ₂₂T)⁻¹Θ₂₁ maps the closed loops T/γ of norm < 1 onto those of
//!    norm < 1, the feedthrough D onto 0. Closing w = (I − DᵀD)^½ŵ + Dᵀz/γ around the plant
//!    (M = (I − DᵀD)⁻¹, N = (I − DDᵀ)⁻¹, G = MDᵀ/γ) gives the plant with D̂₁₁ = 0
//!
//!    ```text
//!    Â = Ã + B̃₁GC̃₁,  B̂₁ = B̃₁M^½,  B̂₂ = B₂ + B̃₁GD₁₂,  Ĉ₁ = N^½C̃₁,  D̂₁₂ = N^½D₁₂,
//!    Ĉ₂ = C₂ + D₂₁GC̃₁,  D̂₂₁ = D₂₁M^½,  D̂₂₂ = D₂₁GD₁₂,
//!    ```
//!
//!    for the same u and y, with ‖T̂‖∞ < γ iff ‖T‖∞ < γ (the output scaled back by γ).
//!
//! The D₁₁ = 0 test on this plant (its D̂₂₂ as below) gives (Ac, Bc, Cc); the controller for
//! the original plant is (Ac, Bc, Cc, Dk). Its Riccati solutions and gains are those of the
//! transformed plant. The γ-iteration starts its lower end at γ₀.
//!
//! # D₂₂ ≠ 0
//!
//! The controller is designed for ỹ = y − D₂₂u; a controller (Ac, Bc, Cc, Dc) for ỹ is, with
//! R = (I + DcD₂₂)⁻¹, the controller (Ac − BcD₂₂RCc, Bc(I − D₂₂RDc), RCc, RDc) for the measured
//! y (the formula of [`super::output_feedback`]; for Dc = 0 only Ac changes).
//!
//! # Assumptions
//!
//! (A, B₂) stabilizable, (C₂, A) detectable, and no invariant zeros on the imaginary axis of
//! (A, B₂, C₁, D₁₂) (i.e. [A − jωI, B₂; C₁, D₁₂] of full column rank for every ω) nor of
//! (A, B₁, C₂, D₂₁) ([A − jωI, B₁; C₂, D₂₁] of full row rank). When one of them fails, the
//! Hamiltonian of the corresponding Riccati equation keeps eigenvalues on the imaginary axis
//! (or the solution does not stabilize) for every γ: that Riccati test fails at every level,
//! γ = ∞ included, and [`hinf_output_feedback_optimal`] returns
//! [`RiccatiError::GammaIteration`]. (Such problems may still have an infimum, not attained;
//! the LMI designs approach it.)
//!
//! # γ-iteration
//!
//! [`hinf_output_feedback_optimal`] starts from the closed-loop norm of the LQG controller
//! (γ = ∞; of the plant with D₁₁ left out): every level above it is achievable. It then
//! bisects between 0 (γ₀ when D₁₁ ≠ 0) and that level, on the geometric mean once the lower
//! end is positive, until the bracket is relatively smaller than the tolerance, and verifies
//! the controller at the upper end with [`hinf_norm`]. Close to γ_opt the central controller
//! is ill-conditioned (Z∞ nearly singular when the coupling condition is the active one);
//! should its computed norm exceed the level, the level is raised a little (by the
//! tolerance, doubled each time) until it does not, so that the result always satisfies
//! ‖T_zw‖∞ ≤ γ by an independent computation. When every level down to ε times the LQG
//! level is achievable, the optimum is 0 to rounding and the iteration stops there (lower end
//! 0); when the LQG loop is exactly zero, the result is γ = 0 with that controller.
//!
//! # References
//!
//! * J. C. Doyle, K. Glover, P. P. Khargonekar, B. A. Francis, "State-space solutions to
//!   standard H₂ and H∞ control problems", IEEE TAC 34(8), 1989.
//! * K. Glover, J. C. Doyle, "State-space formulae for all stabilizing controllers that
//!   satisfy an H∞-norm bound and relations to risk sensitivity", Systems & Control Letters
//!   11, 1988.
//! * M. G. Safonov, D. J. N. Limebeer, R. Y. Chiang, "Simplifying the H∞ theory via loop
//!   shifting, matrix pencil and descriptor concepts", Int. J. Control 50(6), 1989.
//! * K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*, Prentice Hall 1996,
//!   ch. 14 and 17.

use nalgebra::DMatrix;

use super::hinf_norm::{HinfError, hinf_norm, max_real_eigenvalue, stability_tolerance};
use super::riccati::{
    FeedthroughRemoval, GammaIterationOptions, RiccatiError, care, feedthrough_removal,
    solution_margins,
};
use super::system::{GeneralizedPlant, OutputFeedbackPlant, SystemError};
use crate::linalg::{self, sym_sqrt, symmetrized};

/// The central H∞ controller at a level γ and the Riccati solutions it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct CentralController {
    /// The level γ (∞: the LQG controller).
    pub gamma: f64,
    /// Controller state matrix Ac.
    pub ac: DMatrix<f64>,
    /// Controller input matrix Bc (from the measured y).
    pub bc: DMatrix<f64>,
    /// Controller output matrix Cc (to u).
    pub cc: DMatrix<f64>,
    /// Controller feedthrough Dc (zero when D₁₁ = 0; otherwise Dk of the loop shift, adjusted
    /// for D₂₂).
    pub dc: DMatrix<f64>,
    /// Stabilizing solution X∞ ⪰ 0 of the control Riccati equation (for D₁₁ ≠ 0: of the
    /// loop-shifted plant, as are the following fields).
    pub x: DMatrix<f64>,
    /// Stabilizing solution Y∞ ⪰ 0 of the filter Riccati equation.
    pub y: DMatrix<f64>,
    /// Spectral radius ρ(X∞Y∞) (< γ²).
    pub spectral_radius: f64,
    /// Full-information gain F∞ = −R₁⁻¹(B₂ᵀX∞ + D₁₂ᵀC₁).
    pub state_gain: DMatrix<f64>,
    /// Filter gain L∞ = −(Y∞C₂ᵀ + B₁D₂₁ᵀ)R₂⁻¹.
    pub filter_gain: DMatrix<f64>,
    /// The test's margins at γ, each positive and vanishing linearly at the boundary of one
    /// condition: those of X∞ and Y∞ (`control/riccati.rs`, "γ_opt to rounding"), the coupling
    /// 1 − ρ(X∞Y∞)/γ², and for D₁₁ ≠ 0 the feedthrough bound γ − γ₀.
    pub margins: Vec<f64>,
}

/// Result of [`hinf_output_feedback_optimal`].
#[derive(Debug, Clone, PartialEq)]
pub struct HinfOutputFeedbackOptimum {
    /// Smallest level found achievable and verified (upper end of the bracket, raised if the
    /// verification required it; module docs, "γ-iteration").
    pub gamma: f64,
    /// Largest level found not achievable (lower end of the bracket; 0, or γ₀ when D₁₁ ≠ 0,
    /// if no test failed).
    pub gamma_lower: f64,
    /// γ_opt located from the test's margins at the bracket (`control/riccati.rs`, "γ_opt to
    /// rounding"): a smooth function of the plant's data, unlike the bracket's ends (and a
    /// little above the bracket when the test passed by rounding just below γ_opt); the
    /// bracket's upper end where the margins do not locate it.
    pub gamma_optimal: f64,
    /// The central controller that achieves `gamma`: normally at that level; at a lower one
    /// (`controller.gamma`) in the rare case that the test failed at a raised level, and the
    /// LQG controller (γ = ∞) when `gamma` is 0 (its closed loop is zero).
    pub controller: CentralController,
    /// ‖T_zw‖∞ of the closed loop with that controller ([`hinf_norm`]; ≤ `gamma`).
    pub closed_loop_norm: f64,
    /// Number of Riccati tests (each: two CAREs).
    pub tests: usize,
}

/// One H∞ Riccati equation with its cross term removed, in the state-feedback form
/// AᵀX + XA − X(G_u − γ⁻²G_w)X + Q = 0 (module docs): the control equation, or the filter
/// equation as the control equation of the dual plant.
struct RiccatiData {
    /// A_x (control) or A_yᵀ (filter).
    a: DMatrix<f64>,
    /// Q_x or Q_y.
    q: DMatrix<f64>,
    /// B₂R₁⁻¹B₂ᵀ or C₂ᵀR₂⁻¹C₂.
    g_control: DMatrix<f64>,
    /// B₁B₁ᵀ or C₁ᵀC₁.
    g_disturbance: DMatrix<f64>,
    /// R₁⁻¹ or R₂⁻¹.
    rinv: DMatrix<f64>,
    /// R₁⁻¹D₁₂ᵀC₁ or R₂⁻¹D₂₁B₁ᵀ (the gain of the change of variables).
    cross_gain: DMatrix<f64>,
}

/// R⁻¹ for R = Dᵀ D ≻ 0; `rank_error` if D is (numerically) rank deficient: λ_min(R) at the
/// rounding level of λ_max(R) (the tolerance of [`super::riccati`]).
fn regular_inverse(
    r: &DMatrix<f64>,
    rank_error: RiccatiError,
) -> Result<DMatrix<f64>, RiccatiError> {
    if r.nrows() > 0 {
        let (lo, hi) = linalg::sym_eig_range(r).ok_or(HinfError::Numerical("eig(DᵀD)"))?;
        if lo.is_nan() || lo <= 1e-12 * hi {
            return Err(rank_error);
        }
    }
    let rinv = linalg::inverse(r).ok_or(rank_error)?;
    Ok(symmetrized(rinv))
}

/// The control equation of ẋ = Ax + B₁w + B₂u, z = C₁x + D₁₂u (module docs).
fn riccati_data(
    a: &DMatrix<f64>,
    b1: &DMatrix<f64>,
    b2: &DMatrix<f64>,
    c1: &DMatrix<f64>,
    d12: &DMatrix<f64>,
    rank_error: RiccatiError,
) -> Result<RiccatiData, RiccatiError> {
    let rinv = regular_inverse(&(d12.transpose() * d12), rank_error)?;
    let cross_gain = &rinv * d12.transpose() * c1;
    let nz = c1.nrows();
    let projector = DMatrix::identity(nz, nz) - d12 * &rinv * d12.transpose();
    let data = RiccatiData {
        a: a - b2 * &cross_gain,
        q: symmetrized(c1.transpose() * projector * c1),
        g_control: symmetrized(b2 * &rinv * b2.transpose()),
        g_disturbance: symmetrized(b1 * b1.transpose()),
        rinv,
        cross_gain,
    };
    let finite = [&data.a, &data.q, &data.g_control, &data.g_disturbance]
        .iter()
        .all(|m| m.iter().all(|v| v.is_finite()));
    if !finite {
        return Err(SystemError::NonFinite("the Riccati data (overflow)").into());
    }
    Ok(data)
}

/// Both Riccati equations of a regular plant (D₂₂ is handled by the caller).
struct RegularProblem {
    control: RiccatiData,
    filter: RiccatiData,
}

/// The Riccati data of a plant, its D₁₁ ignored; rank errors if D₁₂ or D₂₁ is deficient.
fn regular_problem(plant: &OutputFeedbackPlant) -> Result<RegularProblem, RiccatiError> {
    let p = plant.plant();
    let control = riccati_data(
        p.a(),
        p.b1(),
        p.b2(),
        p.c1(),
        p.d12(),
        RiccatiError::D12RankDeficient,
    )?;
    let filter = riccati_data(
        &p.a().transpose(),
        &p.c1().transpose(),
        &plant.c2().transpose(),
        &p.b1().transpose(),
        &plant.d21().transpose(),
        RiccatiError::D21RankDeficient,
    )?;
    Ok(RegularProblem { control, filter })
}

/// One equation's stabilizing solution X ⪰ 0 with its two margins (the distances of the
/// test from failing), or the reason in words why γ is not achieved by it.
type EquationAtGamma = Result<(DMatrix<f64>, [f64; 2]), String>;

/// The stabilizing solution X ⪰ 0 of one equation at γ with its margins, or why there is none.
fn solve_at(
    data: &RiccatiData,
    inv_gamma2: f64,
    which: &str,
) -> Result<EquationAtGamma, RiccatiError> {
    let g = &data.g_control - &data.g_disturbance * inv_gamma2;
    if g.iter().any(|v| !v.is_finite()) {
        // γ so small that γ⁻² overflows: undecidable in floating point, so not achievable.
        return Ok(Err(format!(
            "{which} Riccati equation: the γ⁻² term overflows"
        )));
    }
    let sol = match care(&data.a, &g, &data.q) {
        Ok(s) => s,
        // The equation has no stabilizing solution (or not to the required accuracy): γ fails.
        Err(
            e @ (RiccatiError::NoStabilizingSolution(_)
            | RiccatiError::ResidualTooLarge { .. }
            | RiccatiError::Hinf(HinfError::Numerical(_))),
        ) => return Ok(Err(format!("{which} Riccati equation: {e}"))),
        Err(e) => return Err(e),
    };
    let margins = solution_margins(&sol.x, sol.closed_loop_max_real)?;
    let x = sol.x;
    if x.nrows() > 0 {
        let (lo, _) = linalg::sym_eig_range(&x).ok_or(HinfError::Numerical("eig(X)"))?;
        // Semidefinite to rounding (the tolerance of the state-feedback test).
        if lo < -1e-9 * x.amax().max(1e-300) {
            return Ok(Err(format!(
                "{which} Riccati solution is not positive semidefinite (λ_min = {lo:.3e})"
            )));
        }
    }
    Ok(Ok((x, margins)))
}

/// ρ(XY) for symmetric X, Y ⪰ 0, as λ_max(Y^½ X Y^½) (symmetric, so accurate; tiny negative
/// eigenvalues of Y from rounding are set to zero).
fn spectral_radius_of_product(x: &DMatrix<f64>, y: &DMatrix<f64>) -> Result<f64, RiccatiError> {
    let n = x.nrows();
    if n == 0 {
        return Ok(0.0);
    }
    let y_half = sym_sqrt(y).ok_or(HinfError::Numerical("symmetric eigenvalues"))?;
    let m = symmetrized(&y_half * x * &y_half);
    let (_, hi) = linalg::sym_eig_range(&m).ok_or(HinfError::Numerical("eig(Y½XY½)"))?;
    Ok(hi.max(0.0))
}

/// The test at γ for a plant whose D₁₁ is zero (or ignored, for the LQG start): the central
/// controller (Dc = 0, for the plant's own D₂₂) or why γ fails.
fn test_regular(
    plant: &OutputFeedbackPlant,
    problem: &RegularProblem,
    gamma: f64,
) -> Result<Result<CentralController, String>, RiccatiError> {
    let inv_gamma2 = if gamma.is_infinite() {
        0.0
    } else {
        1.0 / (gamma * gamma)
    };
    let (x, x_margins) = match solve_at(&problem.control, inv_gamma2, "control (X∞)")? {
        Ok(x) => x,
        Err(reason) => return Ok(Err(reason)),
    };
    let (y, y_margins) = match solve_at(&problem.filter, inv_gamma2, "filter (Y∞)")? {
        Ok(y) => y,
        Err(reason) => return Ok(Err(reason)),
    };
    let spectral_radius = spectral_radius_of_product(&x, &y)?;
    if spectral_radius * inv_gamma2 >= 1.0 {
        return Ok(Err(format!(
            "coupling condition fails: ρ(X∞Y∞) = {spectral_radius:.6e} ≥ γ² = {:.6e}",
            gamma * gamma
        )));
    }

    let p = plant.plant();
    let (a, b1, b2) = (p.a(), p.b1(), p.b2());
    let (c2, d21) = (plant.c2(), plant.d21());
    let n = a.nrows();
    let state_gain = -(&problem.control.rinv * b2.transpose() * &x) - &problem.control.cross_gain;
    // The filter data are those of the dual plant: its gain is L∞ᵀ.
    let filter_gain = -(&problem.filter.rinv * c2 * &y + &problem.filter.cross_gain).transpose();
    let Some(z) = linalg::inverse(&(DMatrix::identity(n, n) - &y * &x * inv_gamma2)) else {
        return Ok(Err("I − γ⁻²Y∞X∞ is singular".into()));
    };
    let worst_disturbance = b1.transpose() * &x * inv_gamma2;
    let bc = -(&z * &filter_gain);
    let cc = state_gain.clone();
    let ac = a + b1 * &worst_disturbance + b2 * &state_gain - &bc * (c2 + d21 * &worst_disturbance);
    // Designed for ỹ = y − D₂₂u; with Dc = 0 only Ac changes (module docs).
    let ac = &ac - &bc * plant.d22() * &cc;
    let dc = DMatrix::zeros(cc.nrows(), bc.ncols());
    let mut margins = x_margins.to_vec();
    margins.extend(y_margins);
    margins.push(1.0 - spectral_radius * inv_gamma2);
    Ok(Ok(CentralController {
        gamma,
        ac,
        bc,
        cc,
        dc,
        x,
        y,
        spectral_radius,
        state_gain,
        filter_gain,
        margins,
    }))
}

/// The data of the loop shift for D₁₁ ≠ 0 that do not depend on γ (module docs, "D₁₁ ≠ 0").
/// With P₁₂ = D₁₂R₁⁻¹D₁₂ᵀ and P₂₁ = D₂₁ᵀR₂⁻¹D₂₁ the projectors onto the range of D₁₂ and the
/// row space of D₂₁, the blocks of D₁₁ the controller's feedthrough cannot reach.
struct Feedthrough {
    /// (I − P₁₂)D₁₁(I − P₂₁), the block no feedthrough changes.
    corner: DMatrix<f64>,
    /// P₁₂D₁₁(I − P₂₁).
    below: DMatrix<f64>,
    /// (I − P₁₂)D₁₁P₂₁.
    right: DMatrix<f64>,
    /// R₁⁻¹D₁₂ᵀ (a left inverse of D₁₂).
    d12_left_inverse: DMatrix<f64>,
    /// D₂₁ᵀR₂⁻¹ (a right inverse of D₂₁).
    d21_right_inverse: DMatrix<f64>,
    /// γ₀ = max(σ̄((I − P₁₂)D₁₁), σ̄(D₁₁(I − P₂₁))): no level γ ≤ γ₀ is achievable.
    bound: f64,
}

fn feedthrough(
    plant: &OutputFeedbackPlant,
    problem: &RegularProblem,
) -> Result<Feedthrough, RiccatiError> {
    let p = plant.plant();
    let (d11, d12, d21) = (p.d11(), p.d12(), plant.d21());
    let (nz, nw) = d11.shape();
    let d12_left_inverse = &problem.control.rinv * d12.transpose();
    let d21_right_inverse = d21.transpose() * &problem.filter.rinv;
    let not_d12 = DMatrix::identity(nz, nz) - d12 * &d12_left_inverse;
    let in_d21 = &d21_right_inverse * d21;
    let not_d21 = DMatrix::identity(nw, nw) - &in_d21;
    let sigma = |m: &DMatrix<f64>| {
        linalg::sigma_max(m).ok_or(RiccatiError::Hinf(HinfError::Numerical("SVD of D11")))
    };
    let bound = sigma(&(&not_d12 * d11))?.max(sigma(&(d11 * &not_d21))?);
    Ok(Feedthrough {
        corner: &not_d12 * d11 * &not_d21,
        below: (d12 * &d12_left_inverse) * d11 * &not_d21,
        right: &not_d12 * d11 * &in_d21,
        d12_left_inverse,
        d21_right_inverse,
        bound,
    })
}

/// Everything of the test that does not depend on γ.
struct Prepared {
    /// The plant for ỹ = y − D₂₂u (D₂₂ = 0).
    plant: OutputFeedbackPlant,
    /// Its Riccati data with D₁₁ ignored: those of the test when D₁₁ = 0, and of the LQG
    /// start of the γ-iteration.
    regular: RegularProblem,
    /// The loop-shift data when D₁₁ ≠ 0.
    feedthrough: Option<Feedthrough>,
}

fn prepare(plant: &OutputFeedbackPlant) -> Result<Prepared, RiccatiError> {
    let without_d22 = OutputFeedbackPlant::new(
        plant.plant().clone(),
        plant.c2().clone(),
        plant.d21().clone(),
        DMatrix::zeros(plant.nmeasured(), plant.plant().ncontrols()),
    )?;
    let regular = regular_problem(&without_d22)?;
    let feedthrough = if plant.plant().d11().iter().any(|&v| v != 0.0) {
        Some(feedthrough(&without_d22, &regular)?)
    } else {
        None
    };
    Ok(Prepared {
        plant: without_d22,
        regular,
        feedthrough,
    })
}

/// The controller for the measured y = ỹ + D₂₂u of a controller designed for ỹ (the formula
/// of [`super::output_feedback`]); `None` if the loop through Dc and D₂₂ is ill-posed.
fn with_d22(d22: &DMatrix<f64>, k: &mut CentralController) -> Option<()> {
    if d22.iter().all(|&v| v == 0.0) {
        return Some(());
    }
    let (nu, ny) = k.dc.shape();
    let r = linalg::inverse(&(DMatrix::identity(nu, nu) + &k.dc * d22))?;
    k.ac = &k.ac - &k.bc * d22 * &r * &k.cc;
    k.bc = &k.bc * (DMatrix::identity(ny, ny) - d22 * &r * &k.dc);
    k.cc = &r * &k.cc;
    k.dc = &r * &k.dc;
    Some(())
}

/// The controller `k` (designed for ỹ) for the plant's measured y, checked: finite, and the
/// closed loop Hurwitz (guaranteed by the theory; a failure is a numerical one near γ_opt,
/// and the level is then treated as not achievable).
fn finish(
    plant: &OutputFeedbackPlant,
    mut k: CentralController,
) -> Result<Result<CentralController, String>, RiccatiError> {
    if with_d22(plant.d22(), &mut k).is_none() {
        return Ok(Err(
            "the loop through the controller's feedthrough and D22 is ill-posed".into(),
        ));
    }
    if [&k.ac, &k.bc, &k.cc, &k.dc]
        .iter()
        .any(|m| m.iter().any(|v| !v.is_finite()))
    {
        return Ok(Err("the central controller has non-finite entries".into()));
    }
    let closed_loop = plant.closed_loop(&k.ac, &k.bc, &k.cc, &k.dc)?;
    let max_real = max_real_eigenvalue(closed_loop.a())?;
    if max_real >= -stability_tolerance(closed_loop.a()) {
        return Ok(Err(format!(
            "the closed loop with the central controller is not Hurwitz (max Re λ = {max_real:.3e})"
        )));
    }
    Ok(Ok(k))
}

/// The loop-shifted test for D₁₁ ≠ 0 (module docs): the controller for ỹ (D₂₂ = 0).
fn test_shifted(
    prepared: &Prepared,
    shift: &Feedthrough,
    gamma: f64,
) -> Result<Result<CentralController, String>, RiccatiError> {
    if gamma <= shift.bound {
        return Ok(Err(format!(
            "γ ≤ γ₀ = {:.6e}: no feedthrough Dc makes σ̄(D11 + D12 Dc D21) < γ (Parrott)",
            shift.bound
        )));
    }
    let pl = &prepared.plant;
    let p = pl.plant();
    let (a, b1, b2, c1, d11, d12) = (p.a(), p.b1(), p.b2(), p.c1(), p.d11(), p.d12());
    let (c2, d21) = (pl.c2(), pl.d21());
    let (nz, nw) = d11.shape();

    // Step 1: u = Dk y + ũ with Dk the central Parrott completion, −P₁₂D₁₁P₂₁ replaced by
    // −below·cornerᵀ(γ²I − corner·cornerᵀ)⁻¹·right.
    let completion = if gamma.is_infinite() {
        DMatrix::zeros(nz, nw)
    } else {
        let gram =
            DMatrix::identity(nz, nz) * (gamma * gamma) - &shift.corner * shift.corner.transpose();
        let Some(inv) = linalg::inverse(&gram) else {
            return Ok(Err("γ²I − D1111 D1111ᵀ is singular".into()));
        };
        -(&shift.below * shift.corner.transpose() * inv * &shift.right)
    };
    let dk = &shift.d12_left_inverse * (completion - d11) * &shift.d21_right_inverse;
    let a_s = a + b2 * &dk * c2;
    let b1_s = b1 + b2 * &dk * d21;
    let c1_s = c1 + d12 * &dk * c2;
    let d11_s = d11 + d12 * &dk * d21;
    let sigma = linalg::sigma_max(&d11_s).ok_or(HinfError::Numerical("SVD of D11"))?;
    if !(sigma < gamma) {
        return Ok(Err(format!(
            "σ̄(D11 + D12 Dk D21) = {sigma:.6e} ≥ γ after the loop shift"
        )));
    }

    // Step 2: the orthogonal Θ removes D̃₁₁ (D = D̃₁₁/γ, M = (I − DᵀD)⁻¹, N = (I − DDᵀ)⁻¹).
    let (a_h, b1_h, b2_h, c1_h, d12_h, c2_h, d21_h, d22_h) = if gamma.is_infinite() {
        let zero = DMatrix::zeros(pl.nmeasured(), p.ncontrols());
        (
            a_s,
            b1_s,
            b2.clone(),
            c1_s,
            d12.clone(),
            c2.clone(),
            d21.clone(),
            zero,
        )
    } else {
        // w = M^½ŵ + G(C̃₁x + D₁₂u); ẑ = N^½(C̃₁x + D₁₂u).
        let Some(FeedthroughRemoval { m_half, n_half, g }) = feedthrough_removal(&d11_s, gamma)?
        else {
            return Ok(Err("I − DᵀD is singular (σ̄(D̃11) ≈ γ)".into()));
        };
        (
            &a_s + &b1_s * &g * &c1_s,
            &b1_s * &m_half,
            b2 + &b1_s * &g * d12,
            &n_half * &c1_s,
            &n_half * d12,
            c2 + d21 * &g * &c1_s,
            d21 * &m_half,
            d21 * &g * d12,
        )
    };
    // Close to γ₀, M and N blow up: the transformed plant may overflow or lose the rank of
    // D̂₁₂, D̂₂₁ numerically (exactly it keeps them). The level then fails, like a Riccati test.
    let transformed = GeneralizedPlant::without_feedthrough(a_h, b1_h, b2_h, c1_h, d12_h)
        .and_then(|p| OutputFeedbackPlant::new(p, c2_h, d21_h, d22_h))
        .map_err(RiccatiError::from)
        .and_then(|shifted| Ok((regular_problem(&shifted)?, shifted)));
    let (problem, shifted) = match transformed {
        Ok(t) => t,
        Err(
            e @ (RiccatiError::System(SystemError::NonFinite(_))
            | RiccatiError::D12RankDeficient
            | RiccatiError::D21RankDeficient),
        ) => {
            return Ok(Err(format!(
                "the loop-shifted plant is singular near γ₀: {e}"
            )));
        }
        Err(e) => return Err(e),
    };
    Ok(test_regular(&shifted, &problem, gamma)?.map(|mut k| {
        // The same controller, on the same y and u, with the feedthrough Dk added back.
        k.dc = dk;
        k.margins.push(gamma - shift.bound);
        k
    }))
}

/// The test at γ for the prepared plant, the controller for the measured y.
fn test_prepared(
    plant: &OutputFeedbackPlant,
    prepared: &Prepared,
    gamma: f64,
) -> Result<Result<CentralController, String>, RiccatiError> {
    let k = match &prepared.feedthrough {
        None => test_regular(&prepared.plant, &prepared.regular, gamma)?,
        Some(shift) => test_shifted(prepared, shift, gamma)?,
    };
    match k {
        Ok(k) => finish(plant, k),
        Err(reason) => Ok(Err(reason)),
    }
}

/// The DGKF test at level γ (module docs): `Ok(Ok(controller))` with the central controller
/// when γ is achievable, `Ok(Err(reason))` when it is not (which Riccati equation failed, the
/// coupling value ρ(X∞Y∞) against γ², or for D₁₁ ≠ 0 the feedthrough bound). γ = ∞ gives the
/// LQG controller (for D₁₁ ≠ 0: that of the loop-shifted plant). Errors: γ not positive (or
/// NaN), D₁₂ or D₂₁ rank deficient, numerical failures.
pub(crate) fn hinf_central_controller(
    plant: &OutputFeedbackPlant,
    gamma: f64,
) -> Result<Result<CentralController, String>, RiccatiError> {
    if gamma.is_nan() || gamma <= 0.0 {
        return Err(RiccatiError::InvalidOption("γ must be positive"));
    }
    test_prepared(plant, &prepare(plant)?, gamma)
}

/// Optimal H∞ output-feedback level by bisection on the DGKF test (module docs,
/// "γ-iteration"), with the central controller at the upper end of the bracket and its
/// closed-loop norm.
pub fn hinf_output_feedback_optimal(
    plant: &OutputFeedbackPlant,
    opts: &GammaIterationOptions,
) -> Result<HinfOutputFeedbackOptimum, RiccatiError> {
    if !(opts.rel_tol > 0.0 && opts.rel_tol < 1.0) {
        return Err(RiccatiError::InvalidOption("rel_tol must be in (0, 1)"));
    }
    plant.check_attenuation_problem()?;
    let prepared = prepare(plant)?;
    let test = |gamma| test_prepared(plant, &prepared, gamma);
    let mut tests = 1;
    // The LQG controller of the plant with D₁₁ ignored stabilizes the loop; its norm (D₁₁
    // included) is an achievable level.
    let lqg = match test_regular(&prepared.plant, &prepared.regular, f64::INFINITY)? {
        Ok(k) => finish(plant, k)?,
        Err(reason) => Err(reason),
    }
    .map_err(|reason| {
        RiccatiError::GammaIteration(format!(
            "the LQG problem (γ = ∞) fails, so every level does: {reason}"
        ))
    })?;
    let lqg_norm = hinf_norm(&plant.closed_loop(&lqg.ac, &lqg.bc, &lqg.cc, &lqg.dc)?)?.upper;
    if lqg_norm == 0.0 {
        // w does not reach z at all in the loop (exactly): the level 0 is attained.
        return Ok(HinfOutputFeedbackOptimum {
            gamma: 0.0,
            gamma_lower: 0.0,
            gamma_optimal: 0.0,
            controller: lqg,
            closed_loop_norm: 0.0,
            tests,
        });
    }
    // The start: every level above the LQG controller's norm is achievable (doubling only
    // guards against a numerical failure just above it), rounded up to a power of two so
    // that the levels tested do not depend on that norm's last digits, which differ between
    // machines. The lower end: γ₀ (D₁₁ ≠ 0) is not achievable, the closed loop's feedthrough
    // has at least that norm. The floor: every level down to the rounding level of the LQG
    // one achievable means the optimum is 0 to rounding, and no relative bracket can close.
    let bracket = super::riccati::bisect_level(
        super::riccati::upper_power_of_two(lqg_norm * (1.0 + 1e-3)),
        prepared.feedthrough.as_ref().map_or(0.0, |f| f.bound),
        f64::EPSILON * lqg_norm,
        opts,
        &mut tests,
        "LQG",
        test,
    )?;
    let (lo, mut hi, mut best) = (bracket.lower, bracket.upper, bracket.at_upper);
    let gamma_optimal = super::riccati::refine_level(lo, hi, |gamma| {
        tests += 1;
        Ok(test(gamma)?.ok().map(|k| k.margins))
    })?;
    // The central controller achieves ‖T_zw‖∞ < γ strictly, but close to γ_opt it is
    // ill-conditioned (Z∞ = (I − γ⁻²Y∞X∞)⁻¹ nearly singular when the coupling condition is
    // the active one), and its norm may come out a little above γ. Then the level is raised
    // (by rel_tol, doubled each time) until the computed norm is at most γ.
    let bracket_upper = hi;
    let mut step = opts.rel_tol;
    let closed_loop_norm = loop {
        let closed_loop = plant.closed_loop(&best.ac, &best.bc, &best.cc, &best.dc)?;
        let norm = hinf_norm(&closed_loop)?.value;
        if norm <= hi {
            break norm;
        }
        if tests >= opts.max_iter || step > 1.0 {
            return Err(RiccatiError::GammaIteration(format!(
                "the central controller does not verify: ‖T_zw‖∞ = {norm} > γ = {hi}"
            )));
        }
        hi = bracket_upper * (1.0 + step);
        step *= 2.0;
        tests += 1;
        if let Ok(c) = test(hi)? {
            best = c;
        }
    };
    Ok(HinfOutputFeedbackOptimum {
        gamma: hi,
        gamma_lower: lo,
        gamma_optimal,
        controller: best,
        closed_loop_norm,
        tests,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::output_feedback::{OutputFeedbackOptions, hinf_output_feedback_lmi};
    use crate::control::riccati::hinf_state_feedback_optimal;
    use crate::control::system::GeneralizedPlant;
    use crate::control::test_support::lcg;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    fn scalar_plant(
        a: f64,
        b1: &[f64],
        c1: &[f64],
        d12: &[f64],
        d21: &[f64],
        d22: f64,
    ) -> OutputFeedbackPlant {
        let (nw, nz) = (b1.len(), c1.len());
        let p = GeneralizedPlant::without_feedthrough(
            mat(1, 1, &[a]),
            mat(1, nw, b1),
            mat(1, 1, &[1.0]),
            mat(nz, 1, c1),
            mat(nz, 1, d12),
        )
        .unwrap();
        OutputFeedbackPlant::new(p, mat(1, 1, &[1.0]), mat(1, nw, d21), mat(1, 1, &[d22])).unwrap()
    }

    fn closed_loop_norm(plant: &OutputFeedbackPlant, k: &CentralController) -> f64 {
        let cl = plant.closed_loop(&k.ac, &k.bc, &k.cc, &k.dc).unwrap();
        assert!(max_real_eigenvalue(cl.a()).unwrap() < 0.0, "unstable loop");
        hinf_norm(&cl).unwrap().value
    }

    fn tight() -> GammaIterationOptions {
        GammaIterationOptions {
            rel_tol: 1e-6,
            ..GammaIterationOptions::default()
        }
    }

    /// ẋ = a x + w₁ + u, z = [x; u], y = x + w₂ (normalized, no cross terms). Both Riccati
    /// equations are 2aX − (1 − γ⁻²)X² + 1 = 0, so X∞ = Y∞ = (a + √(a² + k))/k, k = 1 − γ⁻²
    /// (for a < 0 they exist down to γ = 1/√(1 + a²), for a > 0 down to γ = 1). The coupling
    /// X∞ = γ gives √(a² + k) = kγ − a, i.e. (squared, k ≠ 0) kγ² − 2aγ − 1 = 0, that is
    /// γ² − 2aγ − 2 = 0: γ_opt = a + √(a² + 2), above the Riccati limits for a = ±1
    /// (√3 − 1 ≈ 0.732 > 1/√2 and 1 + √3 > 1), so the coupling condition is the active one.
    #[test]
    fn first_order_optimum_by_hand() {
        for a in [-1.0, 1.0] {
            let exact = a + (a * a + 2.0f64).sqrt();
            let plant = scalar_plant(a, &[1.0, 0.0], &[1.0, 0.0], &[0.0, 1.0], &[0.0, 1.0], 0.0);
            let opt = hinf_output_feedback_optimal(&plant, &tight()).unwrap();
            // The bracket holds the exact value (to the 1e-6 of the bisection; 1e-9 for the
            // rounding of the tests at its ends).
            assert!(opt.gamma >= exact * (1.0 - 1e-9), "a = {a}: {opt:?}");
            assert!(opt.gamma <= exact * (1.0 + 2e-6), "a = {a}: {opt:?}");
            assert!(opt.gamma_lower <= exact * (1.0 + 1e-9));
            assert!(opt.closed_loop_norm <= opt.gamma);
            // X∞ by the formula at 1.01 γ_opt (scalar equation, so rounding only).
            let gamma = 1.01 * exact;
            let k = 1.0 - 1.0 / (gamma * gamma);
            let x = (a + (a * a + k).sqrt()) / k;
            let c = hinf_central_controller(&plant, gamma).unwrap().unwrap();
            assert!((c.x[(0, 0)] - x).abs() <= 1e-10 * x, "{c:?}");
            assert!((c.y[(0, 0)] - x).abs() <= 1e-10 * x, "{c:?}");
            assert!((c.spectral_radius - x * x).abs() <= 1e-9 * x * x);
            assert!(closed_loop_norm(&plant, &c) <= gamma);
            let reason = hinf_central_controller(&plant, 0.99 * exact)
                .unwrap()
                .unwrap_err();
            assert!(reason.contains("coupling"), "{reason}");
        }
    }

    /// The scalar stabilizing root of 2αX − kX² + q = 0 (q > 0): X = q/(√(α² + kq) − α),
    /// which is the root with α − kX = −√(α² + kq) < 0; it exists iff α² + kq > 0 and is
    /// positive iff √(α² + kq) > α.
    fn scalar_riccati(alpha: f64, k: f64, q: f64) -> Option<f64> {
        let d = alpha * alpha + k * q;
        (d > 0.0 && d.sqrt() > alpha).then(|| q / (d.sqrt() - alpha))
    }

    /// ẋ = x + w₁ + u, z = [x; x + u], y = x + w₁ + w₂: both cross terms present
    /// (D₁₂ᵀC₁ ≠ 0, B₁D₂₁ᵀ ≠ 0), and then y scaled by 3 and u by 1/2, so that D₁₂ and D₂₁ are
    /// not normalized either. By the
    /// module's formulas, worked out for this plant (B₂ = 1/2, C₂ = 3, D₁₂ = [0; 1/2],
    /// D₂₁ = [3 3]): R₁ = 1/4, A_x = 1 − 1 = 0, Q_x = 1, G_x = 1 − γ⁻²;
    /// R₂ = 18, A_y = 1 − 9/18 = 1/2, Q_y = 1/2, G_y = 9/18 − 2γ⁻² (C₁ᵀC₁ = 2). The optimum is
    /// found by bisection on these scalar conditions and compared with the matrix code.
    #[test]
    fn first_order_cross_terms_by_hand() {
        let plant = {
            let p = GeneralizedPlant::without_feedthrough(
                mat(1, 1, &[1.0]),
                mat(1, 2, &[1.0, 0.0]),
                mat(1, 1, &[0.5]),
                mat(2, 1, &[1.0, 1.0]),
                mat(2, 1, &[0.0, 0.5]),
            )
            .unwrap();
            OutputFeedbackPlant::new(
                p,
                mat(1, 1, &[3.0]),
                mat(1, 2, &[3.0, 3.0]),
                mat(1, 1, &[0.0]),
            )
            .unwrap()
        };
        let achievable = |gamma: f64| {
            let g2 = 1.0 / (gamma * gamma);
            let x = scalar_riccati(0.0, 1.0 - g2, 1.0);
            let y = scalar_riccati(0.5, 0.5 - 2.0 * g2, 0.5);
            matches!((x, y), (Some(x), Some(y)) if x * y < gamma * gamma)
        };
        let (mut lo, mut hi) = (1.0, 100.0);
        assert!(!achievable(lo) && achievable(hi));
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if achievable(mid) { hi = mid } else { lo = mid }
        }
        let exact = hi;
        // γ > 2 is needed for Y∞ (G_y > 0), and the coupling makes it larger.
        assert!(exact > 2.0);
        let opt = hinf_output_feedback_optimal(&plant, &tight()).unwrap();
        assert!(
            (opt.gamma - exact).abs() <= 2e-6 * exact,
            "{} vs {exact}",
            opt.gamma
        );
        let c = hinf_central_controller(&plant, 1.01 * exact)
            .unwrap()
            .unwrap();
        assert!(closed_loop_norm(&plant, &c) <= 1.01 * exact);
        assert!(
            hinf_central_controller(&plant, 0.99 * exact)
                .unwrap()
                .is_err()
        );
    }

    /// Random regular plants. `structured`: w = [process disturbance; sensor noise] with
    /// D₂₁ = [0 σI], z = [C₁ₐx; ρu] with D₁₂ = [0; ρI] (no cross terms); otherwise random full
    /// B₁, D₂₁, C₁, D₁₂ (both cross terms), and a random D₂₂ for odd seeds. A is random with
    /// a random shift, so that some plants are open-loop unstable.
    fn random_plant(seed: u64, structured: bool) -> OutputFeedbackPlant {
        let mut r = lcg(seed);
        let mut int = |lo: usize, hi: usize| {
            lo + (((r() + 1.0) * 0.5 * (hi - lo + 1) as f64) as usize).min(hi - lo)
        };
        let n = int(2, 6);
        let nu = int(1, 3.min(n));
        let ny = int(1, 3.min(n));
        let nd = int(1, 3);
        let nza = int(1, 3);
        let mut r = lcg(seed.wrapping_mul(7919).wrapping_add(1));
        let shift = 0.8 + 0.6 * r();
        let a = DMatrix::from_fn(n, n, |i, j| r() - if i == j { shift } else { 0.0 });
        let b2 = DMatrix::from_fn(n, nu, |_, _| r());
        let c2 = DMatrix::from_fn(ny, n, |_, _| r());
        let (b1, c1, d12, d21, d22);
        if structured {
            let (sigma, rho) = (0.05 + 0.5 * (r() + 1.0), 0.05 + 0.5 * (r() + 1.0));
            let (nw, nz) = (nd + ny, nza + nu);
            b1 = DMatrix::from_fn(n, nw, |_, j| if j < nd { r() } else { 0.0 });
            d21 = DMatrix::from_fn(ny, nw, |i, j| if j == nd + i { sigma } else { 0.0 });
            c1 = DMatrix::from_fn(nz, n, |i, _| if i < nza { r() } else { 0.0 });
            d12 = DMatrix::from_fn(nz, nu, |i, j| if i == nza + j { rho } else { 0.0 });
            d22 = DMatrix::zeros(ny, nu);
        } else {
            let (nw, nz) = (ny + nd, nu + nza);
            b1 = DMatrix::from_fn(n, nw, |_, _| r());
            c1 = DMatrix::from_fn(nz, n, |_, _| r());
            // Well away from rank deficiency: a random part and a shifted identity block.
            d21 = DMatrix::from_fn(ny, nw, |i, j| 0.5 * r() + if i == j { 0.7 } else { 0.0 });
            d12 = DMatrix::from_fn(nz, nu, |i, j| 0.5 * r() + if i == j { 0.7 } else { 0.0 });
            d22 = if seed % 2 == 1 {
                DMatrix::from_fn(ny, nu, |_, _| r())
            } else {
                DMatrix::zeros(ny, nu)
            };
        }
        let p = GeneralizedPlant::without_feedthrough(a, b1, b2, c1, d12).unwrap();
        OutputFeedbackPlant::new(p, c2, d21, d22).unwrap()
    }

    /// The dual plant (Aᵀ, C₁ᵀ, C₂ᵀ, B₁ᵀ, D₂₁ᵀ), whose state-feedback optimum is the
    /// filtering (full-control) optimum: another lower bound on the output-feedback level.
    fn dual(plant: &OutputFeedbackPlant) -> GeneralizedPlant {
        let p = plant.plant();
        GeneralizedPlant::without_feedthrough(
            p.a().transpose(),
            p.c1().transpose(),
            plant.c2().transpose(),
            p.b1().transpose(),
            plant.d21().transpose(),
        )
        .unwrap()
    }

    #[test]
    fn random_plants_optimum_is_sharp_and_above_the_partial_information_bounds() {
        let opts = GammaIterationOptions::default();
        for seed in 0..24u64 {
            let structured = seed % 3 != 2;
            let plant = random_plant(seed, structured);
            let dims = plant.dimensions();
            let opt = hinf_output_feedback_optimal(&plant, &opts)
                .unwrap_or_else(|e| panic!("seed {seed} {dims:?}: {e}"));
            assert!(opt.closed_loop_norm <= opt.gamma);
            // The bracket is relatively 1e-4 wide, so 1.01 γ is above γ_opt and 0.99 γ below.
            let above = 1.01 * opt.gamma;
            let c = hinf_central_controller(&plant, above)
                .unwrap()
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            // ‖T_zw‖∞ < γ strictly in theory; 1e-9 is room for the rounding of the controller.
            let norm = closed_loop_norm(&plant, &c);
            assert!(
                norm <= above * (1.0 + 1e-9),
                "seed {seed}: {norm} > {above}"
            );
            assert!(
                hinf_central_controller(&plant, 0.99 * opt.gamma)
                    .unwrap()
                    .is_err(),
                "seed {seed}: 0.99 γ_opt passes"
            );
            // γ_of ≥ γ_sf and ≥ γ_filter: each bracket is 1e-4 wide, so the upper ends
            // compare to 2e-4.
            let sf = hinf_state_feedback_optimal(plant.plant(), &opts).unwrap();
            let filter = hinf_state_feedback_optimal(&dual(&plant), &opts).unwrap();
            let bound = sf.gamma.max(filter.gamma);
            assert!(
                opt.gamma >= bound * (1.0 - 2e-4),
                "seed {seed}: {} < {} (sf) or {} (filter)",
                opt.gamma,
                sf.gamma,
                filter.gamma
            );
        }
    }

    /// The LMI design ([`hinf_output_feedback_lmi`], elimination form) characterizes the same
    /// optimum. Its γ carries the solver's accuracy (1e-8 gaps, `AlmostSolved` accepted: about
    /// 1e-5) and the strictness margin 1e-6; 2e-3 leaves room for problems whose LMI optimum
    /// is approached with ill-conditioned X, Y, and is far below any difference a wrong
    /// formula would make. The LMI code is known to fail to verify on some plants and CPUs:
    /// those plants are skipped, but 7 of the 10 must compare.
    #[test]
    fn agrees_with_the_lmi_design() {
        let mut lmi_opts = OutputFeedbackOptions::default();
        lmi_opts.solver.accept_almost_solved = true;
        let mut compared = 0;
        for seed in 100..110u64 {
            let plant = random_plant(seed, seed % 2 == 0);
            let ric = hinf_output_feedback_optimal(&plant, &tight()).unwrap();
            let Ok(lmi) = hinf_output_feedback_lmi(&plant, &lmi_opts) else {
                continue;
            };
            compared += 1;
            assert!(
                (lmi.gamma_reached - ric.gamma).abs() <= 2e-3 * ric.gamma,
                "seed {seed}: LMI {} vs Riccati {}",
                lmi.gamma,
                ric.gamma
            );
        }
        assert!(compared >= 7, "only {compared} LMI designs succeeded");
    }

    /// D₂₂ changes neither the Riccati equations nor the closed loop: the same levels pass,
    /// and the controller for the measured y closes the same loop as the one for ỹ = y − D₂₂u
    /// on the plant without D₂₂.
    #[test]
    fn d22_gives_the_same_optimum_and_closed_loop() {
        for seed in [1u64, 5, 13] {
            let plant = random_plant(seed, false);
            assert!(plant.d22().amax() > 0.0);
            let without = OutputFeedbackPlant::new(
                plant.plant().clone(),
                plant.c2().clone(),
                plant.d21().clone(),
                DMatrix::zeros(plant.nmeasured(), plant.plant().ncontrols()),
            )
            .unwrap();
            let opts = GammaIterationOptions::default();
            let (with_d22, plain) = (
                hinf_output_feedback_optimal(&plant, &opts).unwrap(),
                hinf_output_feedback_optimal(&without, &opts).unwrap(),
            );
            // Both brackets are 1e-4 wide (and in exact arithmetic identical).
            assert!((with_d22.gamma - plain.gamma).abs() <= 1e-4 * plain.gamma);
            let gamma = 1.01 * plain.gamma;
            let k = hinf_central_controller(&plant, gamma).unwrap().unwrap();
            let k0 = hinf_central_controller(&without, gamma).unwrap().unwrap();
            assert!((&k.bc - &k0.bc).amax() <= 1e-12 * k0.bc.amax().max(1.0));
            let (n, n0) = (
                closed_loop_norm(&plant, &k),
                closed_loop_norm(&without, &k0),
            );
            // The same transfer function; the norm's own tolerance is 1e-7.
            assert!((n - n0).abs() <= 1e-6 * n0, "{n} vs {n0}");
            assert!(n <= gamma);
        }
    }

    #[test]
    fn preconditions_and_bad_input_are_errors() {
        let good = scalar_plant(1.0, &[1.0, 0.0], &[1.0, 0.0], &[0.0, 1.0], &[0.0, 1.0], 0.0);
        for gamma in [f64::NAN, 0.0, -1.0, f64::NEG_INFINITY] {
            assert_eq!(
                hinf_central_controller(&good, gamma),
                Err(RiccatiError::InvalidOption("γ must be positive"))
            );
        }
        for rel_tol in [0.0, 1.0, f64::NAN] {
            let opts = GammaIterationOptions {
                rel_tol,
                ..GammaIterationOptions::default()
            };
            assert!(matches!(
                hinf_output_feedback_optimal(&good, &opts),
                Err(RiccatiError::InvalidOption(_))
            ));
        }
        let opts = GammaIterationOptions::default();
        let no_control_weight =
            scalar_plant(1.0, &[1.0, 0.0], &[1.0, 0.0], &[0.0, 0.0], &[0.0, 1.0], 0.0);
        assert_eq!(
            hinf_central_controller(&no_control_weight, 1.0),
            Err(RiccatiError::D12RankDeficient)
        );
        let no_noise = scalar_plant(1.0, &[1.0, 0.0], &[1.0, 0.0], &[0.0, 1.0], &[0.0, 0.0], 0.0);
        assert_eq!(
            hinf_output_feedback_optimal(&no_noise, &opts),
            Err(RiccatiError::D21RankDeficient)
        );
        // Finite but huge data overflow in the Riccati equations: an error, no panic.
        let huge = scalar_plant(
            1e200,
            &[1e200, 0.0],
            &[1e200, 0.0],
            &[0.0, 1.0],
            &[0.0, 1.0],
            0.0,
        );
        assert!(hinf_output_feedback_optimal(&huge, &opts).is_err());
        assert!(hinf_central_controller(&huge, 1.0).is_err());
    }

    /// An integrator that the disturbance does not drive and the measurement sees with noise:
    /// ẋ = u, y = x + w₂. Then [A − sI, B₁; C₂, D₂₁] = [−s, 0, 0; 1, 0, 1] loses rank at
    /// s = 0, an invariant zero of (A, B₁, C₂, D₂₁) on the imaginary axis: Q_y = 0, Y∞ = 0, and
    /// A_y − Y∞G_y = 0 is not Hurwitz at any γ (the infimum, 0 here, is not attained).
    #[test]
    fn imaginary_axis_zero_fails_at_every_level() {
        let plant = scalar_plant(0.0, &[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0], &[0.0, 1.0], 0.0);
        for gamma in [0.1, 1.0, 10.0, 1e6, f64::INFINITY] {
            let reason = hinf_central_controller(&plant, gamma).unwrap().unwrap_err();
            assert!(reason.contains("filter"), "γ = {gamma}: {reason}");
        }
        assert!(matches!(
            hinf_output_feedback_optimal(&plant, &GammaIterationOptions::default()),
            Err(RiccatiError::GammaIteration(_))
        ));
    }

    /// No control input and no measurement (n_u = n_y = 0): the controller cannot act, and the
    /// optimum is the open loop's norm (the bounded-real Riccati equation). Stable A.
    #[test]
    fn without_control_and_measurement_the_optimum_is_the_open_loop_norm() {
        let a = mat(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let p = GeneralizedPlant::without_feedthrough(
            a,
            mat(2, 1, &[1.0, 1.0]),
            DMatrix::zeros(2, 0),
            mat(1, 2, &[1.0, -0.5]),
            DMatrix::zeros(1, 0),
        )
        .unwrap();
        let open = hinf_norm(&p.open_loop()).unwrap().value;
        let plant = OutputFeedbackPlant::new(
            p,
            DMatrix::zeros(0, 2),
            DMatrix::zeros(0, 1),
            DMatrix::zeros(0, 0),
        )
        .unwrap();
        let opt = hinf_output_feedback_optimal(&plant, &GammaIterationOptions::default()).unwrap();
        // Bracket 1e-4 wide, the norm accurate to 1e-7.
        assert!(
            (opt.gamma - open).abs() <= 2e-4 * open,
            "{} vs {open}",
            opt.gamma
        );
    }

    /// `plant` with its D₁₁ replaced.
    fn with_d11(plant: &OutputFeedbackPlant, d11: DMatrix<f64>) -> OutputFeedbackPlant {
        let p = plant.plant();
        let p = GeneralizedPlant::new(
            p.a().clone(),
            p.b1().clone(),
            p.b2().clone(),
            p.c1().clone(),
            d11,
            p.d12().clone(),
        )
        .unwrap();
        OutputFeedbackPlant::new(
            p,
            plant.c2().clone(),
            plant.d21().clone(),
            plant.d22().clone(),
        )
        .unwrap()
    }

    /// ẋ = x + w₁ + u, z = [x; u + d w₂], y = x + w₂: D₁₁ = [0 0; 0 d] lies where the
    /// controller's feedthrough reaches (γ₀ = 0), and u = −d y + ũ cancels it, leaving the
    /// D₁₁ = 0 plant ẋ = (1 − d)x + w₁ − d w₂ + ũ, z = [x; −d x + ũ] (a cross term D₁₂ᵀC₁ = −d).
    /// Both have the same optimum; the loop shift's Dc is −d.
    #[test]
    fn loop_shift_cancels_the_feedthrough_the_controller_reaches() {
        let d = 0.7;
        let plant = with_d11(
            &scalar_plant(1.0, &[1.0, 0.0], &[1.0, 0.0], &[0.0, 1.0], &[0.0, 1.0], 0.0),
            mat(2, 2, &[0.0, 0.0, 0.0, d]),
        );
        let cancelled = scalar_plant(
            1.0 - d,
            &[1.0, -d],
            &[1.0, -d],
            &[0.0, 1.0],
            &[0.0, 1.0],
            0.0,
        );
        let opts = GammaIterationOptions::default();
        let (shifted, direct) = (
            hinf_output_feedback_optimal(&plant, &opts).unwrap(),
            hinf_output_feedback_optimal(&cancelled, &opts).unwrap(),
        );
        // Two brackets of relative width 1e-4.
        assert!(
            (shifted.gamma - direct.gamma).abs() <= 2e-4 * direct.gamma,
            "{} vs {}",
            shifted.gamma,
            direct.gamma
        );
        assert!(shifted.closed_loop_norm <= shifted.gamma);
        let k = hinf_central_controller(&plant, 1.01 * direct.gamma)
            .unwrap()
            .unwrap();
        assert!((k.dc[(0, 0)] + d).abs() <= 1e-12, "{}", k.dc);
    }

    /// z = [x + d w₁; u]: the corner D₁₁₁₁ = d of D₁₁ is out of the controller's reach, so
    /// every closed loop has ‖T_zw(∞)‖ ≥ |d| = γ₀ (Parrott), here larger than the optimum
    /// 1 + √3 of the plant without it (first_order_optimum_by_hand).
    #[test]
    fn feedthrough_bound_is_a_lower_end() {
        let d = 3.0;
        let plant = with_d11(
            &scalar_plant(1.0, &[1.0, 0.0], &[1.0, 0.0], &[0.0, 1.0], &[0.0, 1.0], 0.0),
            mat(2, 2, &[d, 0.0, 0.0, 0.0]),
        );
        let reason = hinf_central_controller(&plant, 0.999 * d)
            .unwrap()
            .unwrap_err();
        assert!(reason.contains("Parrott"), "{reason}");
        let opt = hinf_output_feedback_optimal(&plant, &GammaIterationOptions::default()).unwrap();
        assert!(opt.gamma > d && opt.gamma_lower >= d, "{opt:?}");
        assert!(opt.closed_loop_norm <= opt.gamma);
        let mut lmi_opts = OutputFeedbackOptions::default();
        lmi_opts.solver.accept_almost_solved = true;
        if let Ok(lmi) = hinf_output_feedback_lmi(&plant, &lmi_opts) {
            // Tolerance as in agrees_with_the_lmi_design.
            assert!((lmi.gamma_reached - opt.gamma).abs() <= 2e-3 * opt.gamma);
        }
    }

    /// Random regular plants with a random D₁₁ ≠ 0 (loop shifting): the optimum is sharp,
    /// its controller verifies, and it agrees with the LMI design (which handles D₁₁ directly);
    /// tolerances as for D₁₁ = 0.
    #[test]
    fn random_plants_with_feedthrough() {
        let mut lmi_opts = OutputFeedbackOptions::default();
        lmi_opts.solver.accept_almost_solved = true;
        let mut compared = 0;
        for seed in 200..208u64 {
            let base = random_plant(seed, seed % 2 == 0);
            let mut r = lcg(seed);
            let (nz, nw) = base.plant().d11().shape();
            let plant = with_d11(&base, DMatrix::from_fn(nz, nw, |_, _| 0.6 * r()));
            let opt = hinf_output_feedback_optimal(&plant, &GammaIterationOptions::default())
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert!(opt.closed_loop_norm <= opt.gamma);
            let above = 1.01 * opt.gamma;
            let k = hinf_central_controller(&plant, above)
                .unwrap()
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            let norm = closed_loop_norm(&plant, &k);
            assert!(
                norm <= above * (1.0 + 1e-9),
                "seed {seed}: {norm} > {above}"
            );
            assert!(
                hinf_central_controller(&plant, 0.99 * opt.gamma)
                    .unwrap()
                    .is_err(),
                "seed {seed}: 0.99 γ_opt passes"
            );
            let Ok(lmi) = hinf_output_feedback_lmi(&plant, &lmi_opts) else {
                continue;
            };
            compared += 1;
            eprintln!(
                "seed {seed}: LMI {} ric {} rel {:.2e} lo {}",
                lmi.gamma_reached,
                opt.gamma,
                (lmi.gamma_reached - opt.gamma) / opt.gamma,
                opt.gamma_lower
            );
            assert!(
                (lmi.gamma_reached - opt.gamma).abs() <= 2e-3 * opt.gamma,
                "seed {seed}: LMI {} vs Riccati {}",
                lmi.gamma,
                opt.gamma
            );
        }
        assert!(compared >= 5, "only {compared} LMI designs succeeded");
    }

    /// Any finite plant gives a result or an error, never a panic: random small dimensions
    /// (zero included), sparse and rank-deficient data, D₁₁ ≠ 0 and D₂₂ ≠ 0, and levels from
    /// tiny to infinite.
    #[test]
    fn degenerate_plants_do_not_panic() {
        let mut r = lcg(99);
        let dim = |r: &mut dyn FnMut() -> f64| ((r() + 1.0) * 1.5) as usize; // 0..=2
        for _ in 0..300 {
            let (n, nw, nu, nz, ny) = (
                dim(&mut r),
                dim(&mut r),
                dim(&mut r),
                dim(&mut r),
                dim(&mut r),
            );
            // Entries zero half of the time, so that ranks drop and modes decouple.
            let mut m = |rows, cols| {
                DMatrix::from_fn(rows, cols, |_, _| {
                    let v = r();
                    if v < 0.0 { 0.0 } else { 4.0 * r() }
                })
            };
            let p =
                GeneralizedPlant::new(m(n, n), m(n, nw), m(n, nu), m(nz, n), m(nz, nw), m(nz, nu))
                    .unwrap();
            let plant = OutputFeedbackPlant::new(p, m(ny, n), m(ny, nw), m(ny, nu)).unwrap();
            for gamma in [1e-300, 1e-3, 1.0, 1e3, 1e300, f64::INFINITY] {
                let _ = hinf_central_controller(&plant, gamma);
            }
            let res = hinf_output_feedback_optimal(&plant, &GammaIterationOptions::default());
            if let Ok(opt) = res {
                assert!(opt.closed_loop_norm <= opt.gamma, "{plant:?}");
            }
        }
    }

    /// B₁ = 0 and a stable A: w reaches only y, Y∞ = 0 and the central controller ignores the
    /// measurement (Bc = 0), so the optimum is 0: the result is 0 to rounding (exactly 0 if
    /// the LQG loop comes out exactly zero, else at most ε times the LQG level, which is at
    /// most 1 here: a tiny level, achieved either way).
    #[test]
    fn a_disturbance_that_reaches_nothing_gives_zero() {
        let plant = scalar_plant(
            -1.0,
            &[0.0, 0.0],
            &[1.0, 0.0],
            &[0.0, 1.0],
            &[0.0, 1.0],
            0.0,
        );
        let opt = hinf_output_feedback_optimal(&plant, &GammaIterationOptions::default()).unwrap();
        assert!(opt.gamma <= f64::EPSILON, "{opt:?}");
        assert_eq!(opt.gamma_lower, 0.0);
        assert!(opt.closed_loop_norm <= opt.gamma);
    }
}
