//! Continuous algebraic Riccati equations and the Riccati γ-iteration for H∞ state feedback.
//!
//! # CARE
//!
//! [`care`] finds the stabilizing solution X = Xᵀ of
//!
//! ```text
//! AᵀX + XA − XGX + Q = 0,       A − GX Hurwitz,
//! ```
//!
//! for symmetric G and Q (G may be indefinite, as in H∞ problems). The stable invariant
//! subspace of the Hamiltonian H = [[A, −G], [−Q, −Aᵀ]] is range [I; X]. It is the null space
//! of S + I, S = sign(H), computed by the Newton iteration with determinant scaling
//!
//! ```text
//! Z₀ = H,   Z_{k+1} = ½ (Z_k / c_k + c_k Z_k⁻¹),   c_k = |det Z_k|^{1/2n},
//! ```
//!
//! so X solves the overdetermined system [S₁₂; S₂₂ + I] X = −[S₁₁ + I; S₂₁] (least squares).
//! X is then symmetrized, refined by Newton (Kleinman) steps on the Riccati residual
//! (Lyapunov equations solved by [`lyapunov`]), and accepted only if the relative residual is
//! small and A − GX is Hurwitz by more than its eigenvalues' rounding (max Re λ < −10³·ε·‖A −
//! GX‖₁, the certificate the designs' closed loops get). Imaginary-axis eigenvalues of H (no
//! stabilizing solution) show up as a singular Z_k or a sign iteration that does not
//! converge — or, when rounding pushes them off the axis, one that wanders and then ends with
//! those eigenvalues in A − GX within rounding of the axis, which that certificate rejects.
//!
//! # H∞ state feedback (DGKF; Zhou–Doyle–Glover, ch. 16)
//!
//! Plant ẋ = Ax + B₁w + B₂u, z = C₁x + D₁₂u, with D₁₁ = 0 and R = D₁₂ᵀD₁₂ ≻ 0. The
//! change of variables u = −R⁻¹D₁₂ᵀC₁x + v removes the cross term D₁₂ᵀC₁:
//!
//! ```text
//! Ã = A − B₂R⁻¹D₁₂ᵀC₁,    Q̃ = C₁ᵀ(I − D₁₂R⁻¹D₁₂ᵀ)C₁ ⪰ 0.
//! ```
//!
//! Under the usual regularity assumptions ((A, B₂) stabilizable, no invariant zeros of
//! (A, B₂, C₁, D₁₂) on the imaginary axis) a state feedback with ‖T_zw‖∞ < γ exists iff the CARE
//!
//! ```text
//! ÃᵀX + XÃ − X(B₂R⁻¹B₂ᵀ − γ⁻²B₁B₁ᵀ)X + Q̃ = 0
//! ```
//!
//! has a stabilizing solution X ⪰ 0; then K = −R⁻¹(B₂ᵀX + D₁₂ᵀC₁) is such a gain (u = Kx).
//! [`hinf_state_feedback_optimal`] bisects on γ between 0 and the closed-loop norm of the
//! LQR gain (γ = ∞) until the bracket is relatively smaller than the tolerance.
//!
//! # D₁₁ ≠ 0
//!
//! A static state feedback cannot change the closed loop's feedthrough D₁₁, so no γ ≤ γ₀ =
//! σ̄(D₁₁) is achievable. For γ > γ₀ the second step of the output feedback's loop shift
//! ([`super::riccati_output_feedback`], "D₁₁ ≠ 0"; Safonov, Limebeer & Chiang 1989) closes
//! w = (I − DᵀD)^½ŵ + Dᵀz/γ (D = D₁₁/γ) around the plant, which gives, with M = (I − DᵀD)⁻¹,
//! N = (I − DDᵀ)⁻¹ and G = MDᵀ/γ, the plant
//!
//! ```text
//! Â = A + B₁GC₁,  B̂₁ = B₁M^½,  B̂₂ = B₂ + B₁GD₁₂,  Ĉ₁ = N^½C₁,  D̂₁₂ = N^½D₁₂,  D̂₁₁ = 0,
//! ```
//!
//! whose closed loop with any gain K (the state, and so u = Kx, is unchanged) is internally
//! stable with norm < γ exactly when that of the original plant is. The test at γ is the one
//! above on this plant, and its gain is the gain for the original plant. (The LMI form of
//! this problem, [`super::state_feedback`], has no such reduction: a flat optimum and a
//! gain that depends on the solver's path.)
//!
//! # γ_opt to rounding: the test's margins
//!
//! The bisection ends in a bracket whose upper end is an achievable level, but close to
//! γ_opt the test's verdict is decided by rounding: the sign iteration converges or not, a
//! residual or an eigenvalue lands on either side of its tolerance. Over a band of about
//! 1e-7 relative the verdicts are random, so the bracket's end moves by that much when the
//! plant's data move in their last digits (or the BLAS kernel changes), and a controller
//! built at (1 + δ)γ_opt moves with it. `refine_level` locates γ_opt instead from
//! *margins*, continuous functions of γ that are positive where a condition of the test
//! holds and vanish linearly at its boundary, evaluated at three levels just above the
//! bracket, where the test is well conditioned. For one Riccati equation with stabilizing
//! solution X the boundary is either
//!
//! * eigenvalues of the Hamiltonian meeting on the imaginary axis: one of them is an
//!   eigenvalue of A − GX whose real part behaves as −c·(γ − γ_opt)^½ (the pair's Puiseux
//!   expansion), so (max Re λ(A − GX))² vanishes linearly; or
//! * X growing without bound (X = X₂X₁⁻¹ with X₁ becoming singular): 1/λ_max(X) vanishes
//!   linearly;
//!
//! and the output feedback adds the coupling condition 1 − ρ(X∞Y∞)/γ² and, for D₁₁ ≠ 0, the
//! feedthrough bound γ − γ₀. Each margin's root is found by quadratic interpolation through
//! the three levels (error of the order of the step cubed, 1e-12 relative); the estimate of
//! γ_opt is the largest root that lies in the bracket (or within `REFINE_WINDOW`, 1e-5, of it):
//! a smooth function of the plant's data, so insensitive to their rounding. A margin that
//! does not vanish there (a condition that is not the binding one) has its root far below,
//! or none, and is ignored; when no margin has a root at the bracket the bracket's upper
//! end is kept.

use nalgebra::{DMatrix, stack};
use thiserror::Error;

use super::hinf_norm::{HinfError, hinf_norm, max_real_eigenvalue, stability_tolerance};
use super::system::{GeneralizedPlant, SystemError};
use crate::linalg;

/// Errors of the Riccati solvers.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RiccatiError {
    /// Bad dimensions or non-finite data.
    #[error(transparent)]
    System(#[from] SystemError),
    /// H∞-norm or eigenvalue failure.
    #[error(transparent)]
    Hinf(#[from] HinfError),
    /// G or Q is not symmetric.
    #[error("{0} must be symmetric")]
    NotSymmetric(&'static str),
    /// The CARE has no stabilizing solution (or it could not be computed).
    #[error("no stabilizing Riccati solution: {0}")]
    NoStabilizingSolution(&'static str),
    /// The computed solution does not satisfy the equation to the required accuracy.
    #[error("Riccati residual too large: {residual:.3e}")]
    ResidualTooLarge {
        /// Relative residual.
        residual: f64,
    },
    /// The Lyapunov equation is singular (λᵢ + λⱼ = 0 for eigenvalues of A) or too large.
    #[error("Lyapunov equation: {0}")]
    Lyapunov(&'static str),
    /// D₁₂ does not have full column rank.
    #[error("D12 must have full column rank")]
    D12RankDeficient,
    /// D₂₁ does not have full row rank (output feedback).
    #[error("D21 must have full row rank")]
    D21RankDeficient,
    /// γ is not achievable by state feedback.
    #[error("γ = {gamma} is not achievable: {reason}")]
    GammaInfeasible {
        /// The level tried.
        gamma: f64,
        /// Why the Riccati test failed.
        reason: String,
    },
    /// The bisection could not find a feasible γ.
    #[error("γ-iteration failed: {0}")]
    GammaIteration(String),
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
}

/// Options of [`care_with`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CareOptions {
    /// Maximum sign-function iterations.
    pub max_iter: usize,
    /// Convergence tolerance of the sign iteration (relative 1-norm change).
    pub tol: f64,
    /// Maximum Newton refinement steps (only while they reduce the residual; skipped for n > 40).
    pub newton_steps: usize,
    /// Largest accepted relative residual (a larger one is accepted where it is at the
    /// rounding level of its own evaluation, see `at_rounding_level`).
    pub max_residual: f64,
}

impl Default for CareOptions {
    fn default() -> Self {
        CareOptions {
            max_iter: 100,
            tol: 1e-12,
            newton_steps: 3,
            max_residual: 1e-8,
        }
    }
}

/// A stabilizing CARE solution.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// X = Xᵀ.
    pub x: DMatrix<f64>,
    /// ‖AᵀX + XA − XGX + Q‖_F / (‖AᵀX‖_F + ‖XA‖_F + ‖XGX‖_F + ‖Q‖_F).
    pub residual: f64,
    /// Largest real part of the eigenvalues of A − GX (< 0).
    pub closed_loop_max_real: f64,
    /// Sign-function iterations.
    pub iterations: usize,
}

fn check_square(name: &'static str, m: &DMatrix<f64>, n: usize) -> Result<(), RiccatiError> {
    if m.shape() != (n, n) {
        return Err(SystemError::DimensionMismatch {
            name,
            got: m.shape(),
            expected: (n, n),
        }
        .into());
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(SystemError::NonFinite(name).into());
    }
    Ok(())
}

fn is_symmetric(m: &DMatrix<f64>) -> bool {
    (m - m.transpose()).amax() <= 1e-10 * m.amax().max(f64::MIN_POSITIVE)
}

/// Solve AᵀX + XA + Q = 0: for a Hurwitz A by the matrix sign function (any size), else in
/// the Kronecker form by dense LU (n ≤ 60; its n² × n² system costs O(n⁶), a second for
/// n = 40, where the sign function takes milliseconds).
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let n = a.nrows();
    check_square("A", a, n)?;
    check_square("Q", q, n)?;
    if n > 0
        && max_real_eigenvalue(a).is_ok_and(|m| m < 0.0)
        && let Some(x) = lyapunov_sign(a, q)
    {
        return Ok(x);
    }
    if n > 60 {
        return Err(RiccatiError::Lyapunov(
            "A is not Hurwitz and the dense Kronecker solver is limited to n ≤ 60",
        ));
    }
    let nn = n * n;
    // vec(AᵀX + XA) = (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(X), column-major vec: index i + n·j.
    let mut m = DMatrix::zeros(nn, nn);
    for j in 0..n {
        for i in 0..n {
            let row = i + n * j;
            for k in 0..n {
                m[(row, k + n * j)] += a[(k, i)];
                m[(row, i + n * k)] += a[(k, j)];
            }
        }
    }
    let rhs = DMatrix::from_iterator(nn, 1, q.iter().map(|v| -v));
    let x = linalg::solve(&m, &rhs).ok_or(RiccatiError::Lyapunov("singular equation"))?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

/// AᵀX + XA + Q = 0 for a Hurwitz A by the sign function of [[Aᵀ, Q], [0, −A]] (Roberts
/// 1971; Benner & Quintana-Ortí 1999): with M₀ = Aᵀ, Q₀ = Q and the determinant scaling c,
/// M ← (cM + M⁻¹/c)/2 → −I and Q ← (cQ + M⁻¹QM⁻ᵀ/c)/2 → 2X. `None` if it does not converge.
fn lyapunov_sign(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let mut m = a.transpose();
    let mut qk = q.clone();
    let mut scaling = true;
    for _ in 0..100 {
        let lu = linalg::LuFactors::new(m.clone())?;
        let c = if scaling {
            let c = (lu.log_abs_det() / n as f64).exp();
            if c.is_finite() && c > 0.0 {
                1.0 / c
            } else {
                1.0
            }
        } else {
            1.0
        };
        let minv = lu.inverse()?;
        let mnew = (&m * c + &minv / c) * 0.5;
        let qnew = (&qk * c + &minv * &qk * minv.transpose() / c) * 0.5;
        let change = linalg::norm1(&(&mnew - &m));
        let size = linalg::norm1(&mnew);
        m = mnew;
        qk = qnew;
        if !(size.is_finite() && qk.iter().all(|v| v.is_finite())) {
            return None;
        }
        if change <= 1e-2 * size {
            scaling = false;
        }
        if change <= 1e-14 * size {
            let x = &qk * 0.5;
            return Some((&x + x.transpose()) * 0.5);
        }
    }
    None
}

fn residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> (DMatrix<f64>, f64) {
    let atx = a.transpose() * x;
    let xa = x * a;
    let xgx = x * g * x;
    let r = &atx + &xa - &xgx + q;
    let scale = atx.norm() + xa.norm() + xgx.norm() + q.norm();
    let rel = if scale > 0.0 { r.norm() / scale } else { 0.0 };
    (r, rel)
}

/// How far above the rounding error of its own evaluation a Riccati residual may be and still
/// count as zero ([`at_rounding_level`]): each entry of AᵀX + XA − XGX + Q is a sum of
/// products, computed to about n·ε times the same sum of their magnitudes.
const RESIDUAL_ROUNDING: f64 = 1e3 * f64::EPSILON;

/// Whether the residual `r` of X is no larger than the rounding error of computing it:
/// ‖R‖_F ≤ 10³·ε·‖|Aᵀ||X| + |X||A| + |X||G||X| + |Q|‖_F (entrywise magnitudes). Then X solves
/// the equation as well as floating point can tell, even where the relative residual (against
/// ‖AᵀX‖ + ‖XA‖ + ‖XGX‖ + ‖Q‖) cannot fall below `max_residual`: where the terms cancel, as
/// when G = B₂R⁻¹B₂ᵀ is huge (control almost free: a pendulum of the corpus with
/// R = 2e-11 has relative residuals of 4e-8 at every level within 0.15 % above γ_opt, an
/// ordered Schur solution as well, and failed the test there at random).
fn at_rounding_level(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> bool {
    let (a, g, q, x) = (a.abs(), g.abs(), q.abs(), x.abs());
    let magnitude = a.transpose() * &x + &x * &a + &x * g * &x + q;
    r.norm() <= RESIDUAL_ROUNDING * magnitude.norm()
}

/// Stabilizing solution of AᵀX + XA − XGX + Q = 0 with default options.
pub fn care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<CareSolution, RiccatiError> {
    care_with(a, g, q, &CareOptions::default())
}

/// The sign iteration counts as converged when its relative change stops falling below
/// this level (it has reached the rounding level of sign(H)); the Newton refinement and the
/// residual check then decide.
const STAGNATION_LEVEL: f64 = 1e-6;

/// Stabilizing solution of AᵀX + XA − XGX + Q = 0 by the matrix sign function.
pub(crate) fn care_with(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    opts: &CareOptions,
) -> Result<CareSolution, RiccatiError> {
    let n = a.nrows();
    check_square("A", a, n)?;
    check_square("G", g, n)?;
    check_square("Q", q, n)?;
    if !is_symmetric(g) {
        return Err(RiccatiError::NotSymmetric("G"));
    }
    if !is_symmetric(q) {
        return Err(RiccatiError::NotSymmetric("Q"));
    }
    if !(opts.tol > 0.0 && opts.max_residual > 0.0) {
        return Err(RiccatiError::InvalidOption("tolerances must be positive"));
    }
    if n == 0 {
        return Ok(CareSolution {
            x: DMatrix::zeros(0, 0),
            residual: 0.0,
            closed_loop_max_real: f64::NEG_INFINITY,
            iterations: 0,
        });
    }
    let nn = 2 * n;
    let mut z = stack![a, -g; -q, -a.transpose()];

    let mut iterations = 0;
    let mut converged = false;
    let mut scaling = true;
    let mut previous_change = f64::INFINITY;
    while iterations < opts.max_iter {
        iterations += 1;
        let lu = linalg::LuFactors::new(z.clone()).expect("the Hamiltonian is square");
        // Determinant scaling c = |det Z|^{1/2n}, from the diagonal of U (in logarithms).
        let c = if scaling {
            let c = (lu.log_abs_det() / nn as f64).exp();
            if c.is_finite() && c > 0.0 { c } else { 1.0 }
        } else {
            1.0
        };
        // A zero pivot is an exact eigenvalue at 0; a non-finite inverse, one on (or at the
        // rounding level of) the imaginary axis.
        let zinv = lu.inverse().ok_or(RiccatiError::NoStabilizingSolution(
            if lu.has_nonzero_pivots() {
                "Hamiltonian has an eigenvalue on the imaginary axis"
            } else {
                "Hamiltonian has an eigenvalue at 0"
            },
        ))?;
        let znew = (&z / c + zinv * c) * 0.5;
        let change = linalg::norm1(&(&znew - &z));
        let size = linalg::norm1(&znew);
        z = znew;
        if !size.is_finite() {
            return Err(RiccatiError::NoStabilizingSolution(
                "sign iteration diverged",
            ));
        }
        // Switch off scaling once close (it would disturb the quadratic convergence).
        if change <= 1e-2 * size {
            scaling = false;
        }
        if change <= opts.tol * size {
            converged = true;
            break;
        }
        // Stagnation in the quadratic phase: the change has reached the rounding level of
        // sign(H), whose conditioning grows as eigenvalues approach the imaginary axis (just
        // above γ_opt), and cannot fall to `tol`. The Newton refinement below polishes X and
        // the residual decides.
        if !scaling && change <= STAGNATION_LEVEL * size && change >= 0.5 * previous_change {
            converged = true;
            break;
        }
        previous_change = change;
    }
    if !converged {
        return Err(RiccatiError::NoStabilizingSolution(
            "sign iteration did not converge (eigenvalues near the imaginary axis)",
        ));
    }
    // (S + I)[I; X] = 0.
    let s11 = z.view((0, 0), (n, n)).into_owned();
    let s12 = z.view((0, n), (n, n)).into_owned();
    let s21 = z.view((n, 0), (n, n)).into_owned();
    let s22 = z.view((n, n), (n, n)).into_owned();
    let eye = DMatrix::<f64>::identity(n, n);
    let lhs = stack![s12; &s22 + &eye];
    let rhs = stack![-(&s11 + &eye); -s21];
    let x = linalg::lstsq(&lhs, &rhs).ok_or(RiccatiError::NoStabilizingSolution(
        "stable subspace is not a graph [I; X]",
    ))?;
    let mut x = (&x + x.transpose()) * 0.5;
    let (mut r, mut res) = residual(a, g, q, &x);

    // Newton (Kleinman) refinement: (A − GX)ᵀΔ + Δ(A − GX) = −R(X).
    {
        for _ in 0..opts.newton_steps {
            if res <= 1e-15 {
                break;
            }
            let ac = a - g * &x;
            let Ok(delta) = lyapunov(&ac, &r) else { break };
            let xn = &x + delta;
            let (rn, resn) = residual(a, g, q, &xn);
            if resn.is_nan() || resn >= res {
                break;
            }
            x = (&xn + xn.transpose()) * 0.5;
            r = rn;
            res = resn;
        }
    }
    if res.is_nan() || (res > opts.max_residual && !at_rounding_level(a, g, q, &x, &r)) {
        return Err(RiccatiError::ResidualTooLarge { residual: res });
    }
    // Stabilizing means certified: where H has eigenvalues on the imaginary axis (just below
    // γ_opt in the H∞ tests), the sign iteration wanders and may still end, with those
    // eigenvalues pushed off the axis by rounding into A − GX (seen: Re λ = −4e-12 where
    // ‖A − GX‖₁ = 9e5, 5 % below γ_opt on `chain(n = 12, seed = 10)` of the corpus).
    let closed_loop = a - g * &x;
    let closed_loop_max_real = max_real_eigenvalue(&closed_loop)?;
    if closed_loop_max_real >= -stability_tolerance(&closed_loop) {
        return Err(RiccatiError::NoStabilizingSolution(
            "A − GX is not Hurwitz (to rounding: the Hamiltonian has imaginary eigenvalues)",
        ));
    }
    Ok(CareSolution {
        x,
        residual: res,
        closed_loop_max_real,
        iterations,
    })
}

/// A state-feedback gain from the H∞ Riccati equation.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiGain {
    /// The level γ.
    pub gamma: f64,
    /// Gain K of u = Kx.
    pub k: DMatrix<f64>,
    /// The stabilizing solution X ⪰ 0.
    pub x: DMatrix<f64>,
    /// Relative Riccati residual.
    pub residual: f64,
    /// The test's margins at γ (module docs, "γ_opt to rounding").
    pub margins: Vec<f64>,
}

/// The margins of a stabilizing solution X of one H∞ Riccati equation (module docs, "γ_opt
/// to rounding"): (max Re λ(A − GX))², which vanishes linearly where Hamiltonian eigenvalues
/// meet on the imaginary axis, and 1/λ_max(X), which vanishes linearly where X grows without
/// bound (+∞ for X = 0).
pub(crate) fn solution_margins(
    x: &DMatrix<f64>,
    closed_loop_max_real: f64,
) -> Result<[f64; 2], RiccatiError> {
    let largest = if x.nrows() == 0 {
        0.0
    } else {
        linalg::sym_eig_range(x)
            .ok_or(HinfError::Numerical("eig(X)"))?
            .1
    };
    let blow_up = if largest > 0.0 {
        1.0 / largest
    } else {
        f64::INFINITY
    };
    Ok([closed_loop_max_real * closed_loop_max_real, blow_up])
}

/// Step of the levels at which [`refine_level`] evaluates the margins, relative to the
/// bracket's upper end: far enough above γ_opt for a well-conditioned test (the verdict is
/// random only within about 1e-7), close enough for quadratic interpolation to be accurate to
/// about its cube.
pub(crate) const REFINE_STEP: f64 = 1e-4;

/// Largest curvature (second difference) of a margin over the three levels, relative to its
/// slope (first difference), for it to count as vanishing linearly.
const LINEARITY: f64 = 0.1;

/// A margin's root counts as γ_opt only within this distance (relative) of the bracket: a
/// hundred times the band where the test's verdict is decided by rounding (either way: a
/// level just below γ_opt may pass), far below the back-off.
pub(crate) const REFINE_WINDOW: f64 = 1e-5;

/// γ_opt from the margins of the test at three levels above the bracket [lower, upper]
/// (module docs, "γ_opt to rounding"); `margins(γ)` is `None` where the test fails. `upper`
/// itself when no margin has its root at the bracket.
pub(crate) fn refine_level(
    lower: f64,
    upper: f64,
    mut margins: impl FnMut(f64) -> Result<Option<Vec<f64>>, RiccatiError>,
) -> Result<f64, RiccatiError> {
    if !(upper.is_finite() && upper > 0.0) {
        return Ok(upper);
    }
    // The first estimate from the bracket: with the step, or a tenth or a hundredth of it
    // when a margin is not linear over the three levels (another eigenvalue takes over the
    // largest real part a little above γ_opt, say).
    let mut first = None;
    for step in [REFINE_STEP, 0.1 * REFINE_STEP, 0.01 * REFINE_STEP] {
        first = margin_root(upper, step, lower, upper, &mut margins)?.map(|root| (root, step));
        if first.is_some() {
            break;
        }
    }
    let (mut window_lower, mut window_upper) = (lower, upper);
    if first.is_none() {
        // No margin vanishes at the bracket: the bisection may have stopped on an isolated
        // level above γ_opt where the test failed by rounding (seen on chains of masses).
        // Where a margin extrapolates to a root below the bracket, look again from just
        // above that root, with the window around it.
        if let Some(below) = margin_root(upper, REFINE_STEP, 0.0, upper, &mut margins)?
            && below > 0.0
            && below < lower
        {
            let step = 0.1 * REFINE_STEP;
            first = margin_root(below, step, below, below, &mut margins)?.map(|r| (r, step));
            (window_lower, window_upper) = (below, below);
        }
    }
    let Some((first, step)) = first else {
        return Ok(upper);
    };
    // Once more from just above that estimate, with a tenth of the step: the interpolation
    // error (the step cubed) drops a thousandfold, and the result does not depend on where
    // the bracket happened to end.
    Ok(margin_root(first, 0.1 * step, window_lower, window_upper, &mut margins)?.unwrap_or(first))
}

/// The largest root, within the window of [`refine_level`], of the margins interpolated at
/// base·(1 + k·step), k = 1, 2, 3; `None` if the test fails at one of them or no root lies
/// in the window.
fn margin_root(
    base: f64,
    step: f64,
    lower: f64,
    upper: f64,
    margins: &mut impl FnMut(f64) -> Result<Option<Vec<f64>>, RiccatiError>,
) -> Result<Option<f64>, RiccatiError> {
    let h = step * base;
    let levels = [base + h, base + 2.0 * h, base + 3.0 * h];
    let mut values = Vec::with_capacity(3);
    for &level in &levels {
        match margins(level)? {
            Some(m) => values.push(m),
            None => return Ok(None),
        }
    }
    let count = values[0].len();
    if values.iter().any(|v| v.len() != count) {
        return Ok(None);
    }
    let mut estimate: Option<f64> = None;
    for ((&m0, &m1), &m2) in values[0].iter().zip(&values[1]).zip(&values[2]) {
        if ![m0, m1, m2].iter().all(|v| v.is_finite() && *v > 0.0) {
            continue;
        }
        // A margin vanishes linearly: over the three levels its curvature must be small
        // against its slope, else the levels are too far apart (or it is not the margin
        // that vanishes here).
        let (slope, curvature) = (m1 - m0, m2 - 2.0 * m1 + m0);
        if curvature.abs() > LINEARITY * slope.abs() {
            continue;
        }
        let Some(s) = largest_negative_root(m0, m1, m2) else {
            continue;
        };
        let level = levels[0] + s * h;
        let window = lower.min(upper) * (1.0 - REFINE_WINDOW)..=upper * (1.0 + REFINE_WINDOW);
        if window.contains(&level) && level <= levels[0] {
            estimate = Some(estimate.map_or(level, |e: f64| e.max(level)));
        }
    }
    Ok(estimate)
}

/// The largest root s < 0 of the quadratic through (0, m0), (1, m1), (2, m2), if any:
/// m(s) = m0 + (Δ₁ − Δ₂/2)s + (Δ₂/2)s² with Δ₁ = m1 − m0, Δ₂ = m2 − 2m1 + m0.
fn largest_negative_root(m0: f64, m1: f64, m2: f64) -> Option<f64> {
    let c = 0.5 * (m2 - 2.0 * m1 + m0);
    let b = (m1 - m0) - c;
    let roots: Vec<f64> = if c.abs() <= 1e-12 * b.abs() {
        if b == 0.0 { vec![] } else { vec![-m0 / b] }
    } else {
        let disc = b * b - 4.0 * c * m0;
        if disc < 0.0 {
            vec![]
        } else {
            // The stable pair of formulas (no cancellation).
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            if q == 0.0 {
                vec![]
            } else {
                vec![q / c, m0 / q]
            }
        }
    };
    roots
        .into_iter()
        .filter(|s| s.is_finite() && *s < 0.0)
        .fold(None, |best: Option<f64>, s| {
            Some(best.map_or(s, |b| b.max(s)))
        })
}

/// Data of the transformed problem (cross term removed).
struct Transformed {
    a_t: DMatrix<f64>,
    q_t: DMatrix<f64>,
    rinv: DMatrix<f64>,
    b2_rinv_b2t: DMatrix<f64>,
    b1_b1t: DMatrix<f64>,
    /// R⁻¹D₁₂ᵀC₁
    f0: DMatrix<f64>,
}

/// The data of the test for `plant`, its D₁₁ ignored (the caller shifts it away first).
fn transform(plant: &GeneralizedPlant) -> Result<Transformed, RiccatiError> {
    let d12 = plant.d12();
    let r = d12.transpose() * d12;
    let nu = r.nrows();
    if nu > 0 {
        let (lo, hi) = linalg::sym_eig_range(&r).ok_or(HinfError::Numerical("eig(D12ᵀD12)"))?;
        if lo.is_nan() || lo <= 1e-12 * hi {
            return Err(RiccatiError::D12RankDeficient);
        }
    }
    let rinv = linalg::inverse(&r).ok_or(RiccatiError::D12RankDeficient)?;
    let rinv = (&rinv + rinv.transpose()) * 0.5;
    let (a, b1, b2, c1) = (plant.a(), plant.b1(), plant.b2(), plant.c1());
    let f0 = &rinv * d12.transpose() * c1;
    let a_t = a - b2 * &f0;
    let nz = c1.nrows();
    let proj = DMatrix::identity(nz, nz) - d12 * &rinv * d12.transpose();
    let q_t = c1.transpose() * proj * c1;
    let q_t = (&q_t + q_t.transpose()) * 0.5;
    let b2_rinv_b2t = b2 * &rinv * b2.transpose();
    let b2_rinv_b2t = (&b2_rinv_b2t + b2_rinv_b2t.transpose()) * 0.5;
    let b1_b1t = b1 * b1.transpose();
    Ok(Transformed {
        a_t,
        q_t,
        rinv,
        b2_rinv_b2t,
        b1_b1t,
        f0,
    })
}

/// Gain from the Riccati test at γ; `Ok(Err(reason))` means γ is not achievable.
fn try_gamma(
    plant: &GeneralizedPlant,
    t: &Transformed,
    gamma: f64,
) -> Result<Result<RiccatiGain, String>, RiccatiError> {
    let g = if gamma.is_infinite() {
        t.b2_rinv_b2t.clone()
    } else {
        &t.b2_rinv_b2t - &t.b1_b1t / (gamma * gamma)
    };
    let sol = match care(&t.a_t, &g, &t.q_t) {
        Ok(s) => s,
        Err(
            e @ (RiccatiError::NoStabilizingSolution(_)
            | RiccatiError::ResidualTooLarge { .. }
            | RiccatiError::Hinf(HinfError::Numerical(_))),
        ) => return Ok(Err(e.to_string())),
        Err(e) => return Err(e),
    };
    let margins = solution_margins(&sol.x, sol.closed_loop_max_real)?.to_vec();
    let x = sol.x;
    let xnorm = x.amax();
    if x.nrows() > 0 {
        let (lo, _) = linalg::sym_eig_range(&x).ok_or(HinfError::Numerical("eig(X)"))?;
        if lo < -1e-9 * xnorm.max(1e-300) {
            return Ok(Err(format!(
                "X is not positive semidefinite (λ_min = {lo:.3e})"
            )));
        }
    }
    let k = -(&t.rinv * plant.b2().transpose() * &x) - &t.f0;
    let acl = plant.a() + plant.b2() * &k;
    let mr = max_real_eigenvalue(&acl)?;
    if mr >= -stability_tolerance(&acl) {
        return Ok(Err(format!("A + B2K is not Hurwitz (max Re λ = {mr:.3e})")));
    }
    Ok(Ok(RiccatiGain {
        gamma,
        k,
        x,
        residual: sol.residual,
        margins,
    }))
}

/// The state-feedback test of a plant at any level: the data of the plant with D₁₁ ignored
/// (its own test when D₁₁ = 0, and the LQR start), and γ₀ = σ̄(D₁₁) (module docs, "D₁₁ ≠ 0").
struct StateFeedbackTest<'a> {
    plant: &'a GeneralizedPlant,
    regular: Transformed,
    /// σ̄(D₁₁), `None` when D₁₁ = 0.
    feedthrough_bound: Option<f64>,
}

impl<'a> StateFeedbackTest<'a> {
    fn new(plant: &'a GeneralizedPlant) -> Result<Self, RiccatiError> {
        let regular = transform(plant)?;
        let feedthrough_bound = if plant.d11().iter().any(|&v| v != 0.0) {
            Some(linalg::sigma_max(plant.d11()).ok_or(HinfError::Numerical("SVD of D11"))?)
        } else {
            None
        };
        Ok(StateFeedbackTest {
            plant,
            regular,
            feedthrough_bound,
        })
    }

    /// The gain at γ, or why γ is not achievable; γ = ∞: the LQR gain (D₁₁ ignored).
    fn at(&self, gamma: f64) -> Result<Result<RiccatiGain, String>, RiccatiError> {
        let Some(bound) = self.feedthrough_bound.filter(|_| gamma.is_finite()) else {
            return try_gamma(self.plant, &self.regular, gamma);
        };
        if gamma <= bound {
            return Ok(Err(format!(
                "γ ≤ σ̄(D11) = {bound:.6e}: a state feedback does not change the feedthrough"
            )));
        }
        let Some(shifted) = without_feedthrough(self.plant, gamma)? else {
            return Ok(Err("I − D11ᵀD11/γ² is singular (γ ≈ σ̄(D11))".into()));
        };
        let t = match transform(&shifted) {
            Ok(t) => t,
            // Close to γ₀ the shifted data overflow or lose D̂₁₂'s rank numerically.
            Err(e @ (RiccatiError::D12RankDeficient | RiccatiError::Hinf(_))) => {
                return Ok(Err(format!("the loop-shifted plant is singular: {e}")));
            }
            Err(e) => return Err(e),
        };
        let mut gain = match try_gamma(&shifted, &t, gamma)? {
            Ok(gain) => gain,
            Err(reason) => return Ok(Err(reason)),
        };
        // Internal stability carries over exactly; checked on the original loop all the same.
        let acl = self.plant.a() + self.plant.b2() * &gain.k;
        let mr = max_real_eigenvalue(&acl)?;
        if mr >= -stability_tolerance(&acl) {
            return Ok(Err(format!("A + B2K is not Hurwitz (max Re λ = {mr:.3e})")));
        }
        gain.margins.push(gamma - bound);
        Ok(Ok(gain))
    }
}

/// The data of the orthogonal Θ that removes a feedthrough D̃₁₁ at level γ > σ̄(D̃₁₁)
/// (module docs, "D₁₁ ≠ 0"; the second step of the output feedback's loop shift): with
/// D = D̃₁₁/γ, M = (I − DᵀD)⁻¹ and N = (I − DDᵀ)⁻¹, closing w = M^½ŵ + G(C̃₁x + D₁₂u) with
/// G = MDᵀ/γ gives ẑ = N^½(C̃₁x + D₁₂u).
pub(crate) struct FeedthroughRemoval {
    pub m_half: DMatrix<f64>,
    pub n_half: DMatrix<f64>,
    pub g: DMatrix<f64>,
}

/// [`FeedthroughRemoval`] of `d11` at γ; `None` if I − DᵀD is numerically singular
/// (σ̄(D̃₁₁) ≈ γ).
pub(crate) fn feedthrough_removal(
    d11: &DMatrix<f64>,
    gamma: f64,
) -> Result<Option<FeedthroughRemoval>, RiccatiError> {
    let (nz, nw) = d11.shape();
    let d = d11 / gamma;
    let (Some(m), Some(n)) = (
        linalg::inverse(&(DMatrix::identity(nw, nw) - d.transpose() * &d)),
        linalg::inverse(&(DMatrix::identity(nz, nz) - &d * d.transpose())),
    ) else {
        return Ok(None);
    };
    let (m, n) = (linalg::symmetrized(m), linalg::symmetrized(n));
    let (Some(m_half), Some(n_half)) = (linalg::sym_sqrt(&m), linalg::sym_sqrt(&n)) else {
        return Err(HinfError::Numerical("symmetric eigenvalues").into());
    };
    let g = &m * d.transpose() / gamma;
    Ok(Some(FeedthroughRemoval { m_half, n_half, g }))
}

/// The plant with D̂₁₁ = 0 whose closed loops with a state feedback have norm < γ exactly
/// when those of `plant` do (module docs, "D₁₁ ≠ 0"), for σ̄(D₁₁) < γ; `None` if I − DᵀD is
/// numerically singular or the data overflow.
fn without_feedthrough(
    plant: &GeneralizedPlant,
    gamma: f64,
) -> Result<Option<GeneralizedPlant>, RiccatiError> {
    let Some(FeedthroughRemoval { m_half, n_half, g }) = feedthrough_removal(plant.d11(), gamma)?
    else {
        return Ok(None);
    };
    let (a, b1, b2, c1, d12) = (plant.a(), plant.b1(), plant.b2(), plant.c1(), plant.d12());
    match GeneralizedPlant::without_feedthrough(
        a + b1 * &g * c1,
        b1 * &m_half,
        b2 + b1 * &g * d12,
        &n_half * c1,
        &n_half * d12,
    ) {
        Ok(p) => Ok(Some(p)),
        Err(SystemError::NonFinite(_)) => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// The H∞ state-feedback gain at level γ (D₁₂ of full column rank; D₁₁ ≠ 0 by the loop
/// shift of the module docs); γ = ∞ gives the LQR gain for the cost ∫ zᵀz (D₁₁ ignored). An
/// error [`RiccatiError::GammaInfeasible`] if the Riccati test fails at γ.
pub fn hinf_state_feedback_gain(
    plant: &GeneralizedPlant,
    gamma: f64,
) -> Result<RiccatiGain, RiccatiError> {
    if gamma.is_nan() || gamma <= 0.0 {
        return Err(RiccatiError::InvalidOption("γ must be positive"));
    }
    StateFeedbackTest::new(plant)?
        .at(gamma)?
        .map_err(|reason| RiccatiError::GammaInfeasible { gamma, reason })
}

/// Options of [`hinf_state_feedback_optimal`].
#[derive(Debug, Clone, PartialEq)]
pub struct GammaIterationOptions {
    /// Stop when γ_upper − γ_lower ≤ rel_tol·γ_upper.
    pub rel_tol: f64,
    /// Maximum number of Riccati tests.
    pub max_iter: usize,
}

impl Default for GammaIterationOptions {
    fn default() -> Self {
        GammaIterationOptions {
            rel_tol: 1e-4,
            max_iter: 200,
        }
    }
}

/// Result of the γ-iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct HinfStateFeedbackOptimum {
    /// Smallest level found achievable (upper end of the bracket).
    pub gamma: f64,
    /// Largest level found not achievable (lower end of the bracket; 0 if none was tested).
    pub gamma_lower: f64,
    /// γ_opt located from the test's margins (module docs, "γ_opt to rounding"): a smooth
    /// function of the plant's data, unlike the bracket's ends (and a little above `gamma`
    /// when the test passed by rounding just below γ_opt); `gamma` where the margins do not
    /// locate it.
    pub gamma_optimal: f64,
    /// Gain at `gamma`.
    pub gain: RiccatiGain,
    /// ‖T_zw‖∞ of the closed loop with that gain: below `gamma` in exact arithmetic, but that
    /// close to γ_opt the gain is ill-conditioned and the norm may exceed it by rounding (the
    /// realizable design backs off from γ_opt and verifies without tolerance).
    pub closed_loop_norm: f64,
    /// Number of Riccati tests.
    pub tests: usize,
}

/// The smallest power of two ≥ v (v itself if it is not a positive finite number).
pub(crate) fn upper_power_of_two(v: f64) -> f64 {
    if v.is_finite() && v > 0.0 {
        let p = 2f64.powi(v.log2().ceil() as i32);
        if p >= v { p } else { 2.0 * p }
    } else {
        v
    }
}

/// The end of a γ-iteration: the bracket [lower, upper] and what the test gave at `upper`.
pub(crate) struct LevelBracket<T> {
    pub lower: f64,
    pub upper: f64,
    pub at_upper: T,
}

/// The γ-iteration shared by the state- and output-feedback Riccati designs: from `start`
/// (doubled until the test passes, at most 20 times; `reference` names the H2 design whose
/// norm it came from, for the message), bisection down to `lower` — geometric once the lower
/// end is positive — until the bracket is `opts.rel_tol` relative, or, while the lower end is
/// 0, until the upper one is below `floor` (the optimum is 0 to rounding). `tests` counts
/// every call of `test`; more than `opts.max_iter` is an error.
pub(crate) fn bisect_level<T>(
    start: f64,
    lower: f64,
    floor: f64,
    opts: &GammaIterationOptions,
    tests: &mut usize,
    reference: &str,
    mut test: impl FnMut(f64) -> Result<Result<T, String>, RiccatiError>,
) -> Result<LevelBracket<T>, RiccatiError> {
    let mut hi = start;
    let mut best = None;
    for _ in 0..20 {
        *tests += 1;
        match test(hi)? {
            Ok(found) => {
                best = Some(found);
                break;
            }
            Err(_) => hi *= 2.0,
        }
    }
    let mut best = best.ok_or_else(|| {
        RiccatiError::GammaIteration(format!(
            "no achievable γ found above the {reference} closed-loop norm"
        ))
    })?;
    let mut lo = lower;
    while hi - lo > opts.rel_tol * hi {
        if lo == 0.0 && hi <= floor {
            break;
        }
        if *tests >= opts.max_iter {
            return Err(RiccatiError::GammaIteration(format!(
                "bracket [{lo}, {hi}] not closed in {tests} tests"
            )));
        }
        let mid = if lo > 0.0 { (lo * hi).sqrt() } else { 0.5 * hi };
        *tests += 1;
        match test(mid)? {
            Ok(found) => {
                hi = mid;
                best = found;
            }
            Err(_) => lo = mid,
        }
    }
    Ok(LevelBracket {
        lower: lo,
        upper: hi,
        at_upper: best,
    })
}

/// Optimal H∞ state-feedback level by bisection on the Riccati test.
pub fn hinf_state_feedback_optimal(
    plant: &GeneralizedPlant,
    opts: &GammaIterationOptions,
) -> Result<HinfStateFeedbackOptimum, RiccatiError> {
    if !(opts.rel_tol > 0.0 && opts.rel_tol < 1.0) {
        return Err(RiccatiError::InvalidOption("rel_tol must be in (0, 1)"));
    }
    plant.check_attenuation_problem()?;
    let test = StateFeedbackTest::new(plant)?;
    let mut tests = 1;
    let lqr = test.at(f64::INFINITY)?.map_err(|reason| {
        RiccatiError::GammaIteration(format!(
            "LQR problem (γ = ∞) has no stabilizing solution: {reason}"
        ))
    })?;
    // The LQR gain's norm includes D₁₁, so it is at least γ₀.
    let n_lqr = hinf_norm(&plant.closed_loop(&lqr.k)?)?.upper;
    // Find a feasible upper level (the LQR gain achieves n_lqr, so slightly above it is).
    // Rounded up to a power of two, so that the levels the bisection tests do not depend on
    // the last digits of that norm (they differ between machines).
    let bracket = bisect_level(
        upper_power_of_two(n_lqr * (1.0 + 1e-3)),
        test.feedthrough_bound.unwrap_or(0.0),
        0.0,
        opts,
        &mut tests,
        "LQR",
        |gamma| test.at(gamma),
    )?;
    let (lo, hi, best) = (bracket.lower, bracket.upper, bracket.at_upper);
    let gamma_optimal = refine_level(lo, hi, |gamma| {
        Ok(test.at(gamma)?.ok().map(|gain| gain.margins))
    })?;
    let closed_loop_norm = hinf_norm(&plant.closed_loop(&best.k)?)?.value;
    Ok(HinfStateFeedbackOptimum {
        gamma: hi,
        gamma_lower: lo,
        gamma_optimal,
        gain: best,
        closed_loop_norm,
        tests,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn scalar_care() {
        // 2aX − gX² + q = 0, stabilizing root X = (a + √(a² + gq))/g.
        for (a, g, q) in [(1.0, 1.0, 1.0), (-2.0, 0.5, 3.0), (0.3, 4.0, 0.0)] {
            let s = care(&mat(1, 1, &[a]), &mat(1, 1, &[g]), &mat(1, 1, &[q])).unwrap();
            let exact = (a + (a * a + g * q).sqrt()) / g;
            assert!(
                (s.x[(0, 0)] - exact).abs() < 1e-12 * exact.abs().max(1.0),
                "{s:?}"
            );
            assert!(s.closed_loop_max_real < 0.0);
        }
    }

    #[test]
    fn lqr_double_integrator() {
        // A = [[0,1],[0,0]], B = [0;1], Q = I, R = 1: X = [[√3, 1], [1, √3]].
        let a = mat(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let g = mat(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let s = care(&a, &g, &q).unwrap();
        let r3 = 3f64.sqrt();
        assert!((s.x - mat(2, 2, &[r3, 1.0, 1.0, r3])).amax() < 1e-12);
        assert!(s.residual < 1e-14);
    }

    #[test]
    fn random_care_residual() {
        let mut seed = 11u64;
        let mut r = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let n = 6;
        let a = DMatrix::from_fn(n, n, |_, _| 2.0 * r());
        let b = DMatrix::from_fn(n, 2, |_, _| r());
        let c = DMatrix::from_fn(3, n, |_, _| r());
        let s = care(&a, &(&b * b.transpose()), &(c.transpose() * &c)).unwrap();
        assert!(s.residual < 1e-12, "{}", s.residual);
        let (lo, _) = linalg::sym_eig_range(&s.x).unwrap();
        assert!(lo > 0.0);
    }

    #[test]
    fn no_stabilizing_solution() {
        // Uncontrollable unstable mode: A = 1, G = 0, Q = 1: X = −1/2 is the only solution, and
        // A − GX = 1 is not stable.
        let e = care(&mat(1, 1, &[1.0]), &mat(1, 1, &[0.0]), &mat(1, 1, &[1.0])).unwrap_err();
        assert!(matches!(e, RiccatiError::NoStabilizingSolution(_)), "{e}");
        // Imaginary-axis eigenvalues: A = 0, G = −1, Q = 1 → H = [[0, 1], [−1, 0]].
        let e = care(&mat(1, 1, &[0.0]), &mat(1, 1, &[-1.0]), &mat(1, 1, &[1.0])).unwrap_err();
        assert!(matches!(e, RiccatiError::NoStabilizingSolution(_)), "{e}");
    }

    #[test]
    fn care_bad_input() {
        assert!(matches!(
            care(
                &DMatrix::zeros(2, 2),
                &DMatrix::zeros(3, 3),
                &DMatrix::zeros(2, 2)
            ),
            Err(RiccatiError::System(_))
        ));
        assert!(matches!(
            care(
                &DMatrix::zeros(2, 2),
                &mat(2, 2, &[0.0, 1.0, 0.0, 0.0]),
                &DMatrix::zeros(2, 2)
            ),
            Err(RiccatiError::NotSymmetric("G"))
        ));
    }

    #[test]
    fn lyapunov_solution() {
        let a = mat(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 1.0, 0.5, 0.0, -3.0]);
        let q = mat(3, 3, &[2.0, 0.5, 0.0, 0.5, 1.0, 0.1, 0.0, 0.1, 1.0]);
        let x = lyapunov(&a, &q).unwrap();
        assert!((a.transpose() * &x + &x * &a + &q).amax() < 1e-13);
    }

    /// First-order plant ẋ = a x + w + u, z = [x; r u], u = k x: the closed loop has
    /// ‖T‖∞ = √(1 + r²k²)/|a + k| (peak at ω = 0). Riccati: Q̃ = 1, G = 1/r² − 1/γ².
    /// For a = −1, r = 1/2 the optimum is γ* = 1/√(a² + 1/r²) = 1/√5 at k = −4; for a = +1 the
    /// infimum γ* = r = 1/2 is approached only as k → −∞ (X → ∞).
    #[test]
    fn first_order_gamma_iteration() {
        for (a, exact) in [(-1.0, 1.0 / 5f64.sqrt()), (1.0, 0.5)] {
            let plant = GeneralizedPlant::without_feedthrough(
                mat(1, 1, &[a]),
                mat(1, 1, &[1.0]),
                mat(1, 1, &[1.0]),
                mat(2, 1, &[1.0, 0.0]),
                mat(2, 1, &[0.0, 0.5]),
            )
            .unwrap();
            let opt =
                hinf_state_feedback_optimal(&plant, &GammaIterationOptions::default()).unwrap();
            assert!(opt.gamma >= exact * (1.0 - 1e-9), "a={a}: {opt:?}");
            assert!(opt.gamma <= exact * (1.0 + 2e-4), "a={a}: {opt:?}");
            assert!(opt.gamma_lower <= exact * (1.0 + 1e-9));
            assert!(opt.closed_loop_norm <= opt.gamma * (1.0 + 1e-9));
            if a < 0.0 {
                assert!((opt.gain.k[(0, 0)] + 4.0).abs() < 0.1, "{opt:?}");
            }
            // Below the optimum the test fails, above it succeeds.
            assert!(matches!(
                hinf_state_feedback_gain(&plant, 0.99 * exact),
                Err(RiccatiError::GammaInfeasible { .. })
            ));
            let g = hinf_state_feedback_gain(&plant, 1.01 * exact).unwrap();
            let cl = hinf_norm(&plant.closed_loop(&g.k).unwrap()).unwrap();
            assert!(cl.value < 1.01 * exact);
        }
    }

    #[test]
    fn riccati_routine_preconditions() {
        let z = |r, c| DMatrix::<f64>::zeros(r, c);
        let a = mat(1, 1, &[-1.0]);
        let singular = GeneralizedPlant::without_feedthrough(
            a,
            mat(1, 1, &[1.0]),
            mat(1, 1, &[1.0]),
            mat(2, 1, &[1.0, 0.0]),
            z(2, 1),
        )
        .unwrap();
        assert_eq!(
            hinf_state_feedback_gain(&singular, 1.0),
            Err(RiccatiError::D12RankDeficient)
        );
    }

    /// Random stable plants with D₁₂ of full column rank and feedthrough D₁₁ ≠ 0.
    pub(super) fn plant_with_feedthrough(seed: u64) -> GeneralizedPlant {
        let mut r = crate::control::test_support::lcg(seed);
        let n = 2 + (seed % 4) as usize;
        let (nw, nu, nza) = (
            1 + (seed % 2) as usize,
            1 + seed.is_multiple_of(3) as usize,
            2,
        );
        let a = DMatrix::from_fn(n, n, |i, j| r() - if i == j { 1.2 } else { 0.0 });
        let b1 = DMatrix::from_fn(n, nw, |_, _| r());
        let b2 = DMatrix::from_fn(n, nu, |_, _| r());
        let nz = nza + nu;
        let c1 = DMatrix::from_fn(nz, n, |i, _| if i < nza { r() } else { 0.0 });
        let d11 = DMatrix::from_fn(nz, nw, |i, _| if i < nza { 0.8 * r() } else { 0.0 });
        let d12 = DMatrix::from_fn(nz, nu, |i, j| if i == nza + j { 0.3 } else { 0.0 });
        GeneralizedPlant::new(a, b1, b2, c1, d11, d12).unwrap()
    }

    /// D₁₁ ≠ 0 by the loop shift: the optimum lies at or above σ̄(D₁₁), a gain at 1 % above it
    /// verifies by an independent H∞ norm and 1 % below it fails, and the LMI design (which
    /// takes D₁₁ directly) reaches the same optimum.
    #[test]
    fn state_feedback_with_feedthrough_by_loop_shifting() {
        use crate::control::state_feedback::{StateFeedbackOptions, hinf_state_feedback_lmi};
        let mut lmi_opts = StateFeedbackOptions::default();
        lmi_opts.solver.accept_almost_solved = true;
        for seed in 0..8u64 {
            let plant = plant_with_feedthrough(seed);
            let opts = GammaIterationOptions {
                rel_tol: 1e-8,
                ..Default::default()
            };
            let opt = hinf_state_feedback_optimal(&plant, &opts)
                .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            let bound = linalg::sigma_max(plant.d11()).unwrap();
            // The bound may be the optimum itself (an infimum, not attained).
            assert!(opt.gamma_optimal >= bound * (1.0 - 1e-12), "seed {seed}");
            assert!(opt.gamma_optimal <= opt.gamma * (1.0 + 1e-7), "seed {seed}");
            // At the bracket (1e-8 above γ_opt) the gain is ill-conditioned and its norm may
            // exceed the level by rounding (seen: 6e-10); the realizable designs back off.
            assert!(
                opt.closed_loop_norm <= opt.gamma * (1.0 + 1e-8),
                "seed {seed}"
            );
            let above = 1.01 * opt.gamma_optimal;
            let gain = hinf_state_feedback_gain(&plant, above).unwrap();
            let norm = hinf_norm(&plant.closed_loop(&gain.k).unwrap())
                .unwrap()
                .value;
            assert!(norm <= above, "seed {seed}: {norm} > {above}");
            assert!(
                hinf_state_feedback_gain(&plant, 0.99 * opt.gamma_optimal).is_err(),
                "seed {seed}: 0.99 γ_opt passes"
            );
            let lmi = hinf_state_feedback_lmi(&plant, &lmi_opts)
                .unwrap_or_else(|e| panic!("seed {seed}: LMI: {e}"));
            let rel = (lmi.gamma_reached - opt.gamma_optimal).abs() / opt.gamma_optimal;
            assert!(
                rel < 1e-3,
                "seed {seed}: LMI {} vs Riccati {}",
                lmi.gamma_reached,
                opt.gamma_optimal
            );
        }
    }

    /// The margins locate γ_opt to far below the bisection's bracket: with a bracket of
    /// 1e-4 and of 1e-10, the located optimum agrees to 1e-9 (the interpolation from two
    /// different starting levels; seen: 4e-10), and a level 1e-6 above it passes the test
    /// while one 1e-6 below fails (outside the band where rounding decides).
    #[test]
    fn margins_locate_the_optimum_independently_of_the_bracket() {
        for seed in 0..8u64 {
            let plant = plant_with_feedthrough(seed);
            let no_d11 = GeneralizedPlant::without_feedthrough(
                plant.a().clone(),
                plant.b1().clone(),
                plant.b2().clone(),
                plant.c1().clone(),
                plant.d12().clone(),
            )
            .unwrap();
            for p in [&plant, &no_d11] {
                let at = |rel_tol| {
                    hinf_state_feedback_optimal(
                        p,
                        &GammaIterationOptions {
                            rel_tol,
                            ..Default::default()
                        },
                    )
                    .unwrap()
                };
                let (coarse, fine) = (at(1e-4), at(1e-10));
                let g = fine.gamma_optimal;
                assert!(
                    (coarse.gamma_optimal - g).abs() <= 1e-9 * g,
                    "seed {seed}: {} vs {g}",
                    coarse.gamma_optimal
                );
                let above = hinf_state_feedback_gain(p, g * (1.0 + 1e-6));
                assert!(above.is_ok(), "seed {seed}: {g} {} {above:?}", fine.gamma);
                assert!(
                    hinf_state_feedback_gain(p, g * (1.0 - 1e-6)).is_err(),
                    "seed {seed}"
                );
            }
        }
    }

    #[test]
    fn quadratic_roots() {
        // m(s) = (s + 1)(s + 5)/5: values at 0, 1, 2.
        let m = |s: f64| (s + 1.0) * (s + 5.0) / 5.0;
        let root = largest_negative_root(m(0.0), m(1.0), m(2.0)).unwrap();
        assert!((root + 1.0).abs() < 1e-14);
        // Linear m(s) = 2 + s.
        let root = largest_negative_root(2.0, 3.0, 4.0).unwrap();
        assert!((root + 2.0).abs() < 1e-14);
        // No real root: m(s) = s² + 1; a constant.
        assert_eq!(largest_negative_root(1.0, 2.0, 5.0), None);
        assert_eq!(largest_negative_root(1.0, 1.0, 1.0), None);
    }
}
