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
//! small and A − GX is Hurwitz. Imaginary-axis eigenvalues of H (no stabilizing solution)
//! show up as a singular Z_k or a sign iteration that does not converge.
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

use nalgebra::{DMatrix, stack};
use thiserror::Error;

use super::hinf_norm::{HinfError, hinf_norm, max_real_eigenvalue};
use super::linalg;
use super::system::{GeneralizedPlant, SystemError};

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
    /// The Riccati state-feedback routine needs D₁₁ = 0.
    #[error("D11 must be zero for the Riccati state-feedback routine")]
    D11NotZero,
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
pub struct CareOptions {
    /// Maximum sign-function iterations.
    pub max_iter: usize,
    /// Convergence tolerance of the sign iteration (relative 1-norm change).
    pub tol: f64,
    /// Maximum Newton refinement steps (only while they reduce the residual; skipped for n > 40).
    pub newton_steps: usize,
    /// Largest accepted relative residual.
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
        let lu = m.clone().lu();
        let c = if scaling {
            let u = lu.u();
            let logdet: f64 = (0..n).map(|i| u[(i, i)].abs().ln()).sum();
            let c = (logdet / n as f64).exp();
            if c.is_finite() && c > 0.0 {
                1.0 / c
            } else {
                1.0
            }
        } else {
            1.0
        };
        let minv = lu.try_inverse()?;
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

/// Stabilizing solution of AᵀX + XA − XGX + Q = 0 with default options.
pub fn care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<CareSolution, RiccatiError> {
    care_with(a, g, q, &CareOptions::default())
}

/// Stabilizing solution of AᵀX + XA − XGX + Q = 0 by the matrix sign function.
pub fn care_with(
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
    while iterations < opts.max_iter {
        iterations += 1;
        let lu = z.clone().lu();
        // Determinant scaling c = |det Z|^{1/2n}, from the diagonal of U (in logarithms).
        let c = if scaling {
            let u = lu.u();
            let logdet: f64 = (0..nn).map(|i| u[(i, i)].abs().ln()).sum();
            let c = (logdet / nn as f64).exp();
            if c.is_finite() && c > 0.0 { c } else { 1.0 }
        } else {
            1.0
        };
        let zinv = lu.try_inverse().ok_or(RiccatiError::NoStabilizingSolution(
            "Hamiltonian has an eigenvalue at 0",
        ))?;
        if zinv.iter().any(|v| !v.is_finite()) {
            return Err(RiccatiError::NoStabilizingSolution(
                "Hamiltonian has an eigenvalue on the imaginary axis",
            ));
        }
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
    if res.is_nan() || res > opts.max_residual {
        return Err(RiccatiError::ResidualTooLarge { residual: res });
    }
    let closed_loop_max_real = max_real_eigenvalue(&(a - g * &x))?;
    if closed_loop_max_real >= 0.0 {
        return Err(RiccatiError::NoStabilizingSolution("A − GX is not Hurwitz"));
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

fn transform(plant: &GeneralizedPlant) -> Result<Transformed, RiccatiError> {
    if plant.d11().iter().any(|&v| v != 0.0) {
        return Err(RiccatiError::D11NotZero);
    }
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
    if mr >= 0.0 {
        return Ok(Err(format!("A + B2K is not Hurwitz (max Re λ = {mr:.3e})")));
    }
    Ok(Ok(RiccatiGain {
        gamma,
        k,
        x,
        residual: sol.residual,
    }))
}

/// The H∞ state-feedback gain at level γ (D₁₁ = 0, D₁₂ of full column rank); γ = ∞ gives
/// the LQR gain for the cost ∫ zᵀz. An error [`RiccatiError::GammaInfeasible`] if the
/// Riccati test fails at γ.
pub fn hinf_state_feedback_gain(
    plant: &GeneralizedPlant,
    gamma: f64,
) -> Result<RiccatiGain, RiccatiError> {
    if gamma.is_nan() || gamma <= 0.0 {
        return Err(RiccatiError::InvalidOption("γ must be positive"));
    }
    let t = transform(plant)?;
    try_gamma(plant, &t, gamma)?.map_err(|reason| RiccatiError::GammaInfeasible { gamma, reason })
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
    /// Gain at `gamma`.
    pub gain: RiccatiGain,
    /// ‖T_zw‖∞ of the closed loop with that gain (≤ gamma).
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
    let t = transform(plant)?;
    let mut tests = 1;
    let lqr = try_gamma(plant, &t, f64::INFINITY)?.map_err(|reason| {
        RiccatiError::GammaIteration(format!(
            "LQR problem (γ = ∞) has no stabilizing solution: {reason}"
        ))
    })?;
    let n_lqr = hinf_norm(&plant.closed_loop(&lqr.k)?)?.upper;
    // Find a feasible upper level (the LQR gain achieves n_lqr, so slightly above it is).
    // Rounded up to a power of two, so that the levels the bisection tests do not depend on
    // the last digits of that norm (they differ between machines).
    let bracket = bisect_level(
        upper_power_of_two(n_lqr * (1.0 + 1e-3)),
        0.0,
        0.0,
        opts,
        &mut tests,
        "LQR",
        |gamma| try_gamma(plant, &t, gamma),
    )?;
    let (lo, hi, best) = (bracket.lower, bracket.upper, bracket.at_upper);
    let closed_loop_norm = hinf_norm(&plant.closed_loop(&best.k)?)?.value;
    Ok(HinfStateFeedbackOptimum {
        gamma: hi,
        gamma_lower: lo,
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
        let with_d11 = GeneralizedPlant::new(
            a.clone(),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[1.0]),
            mat(2, 1, &[1.0, 0.0]),
            mat(2, 1, &[0.1, 0.0]),
            mat(2, 1, &[0.0, 1.0]),
        )
        .unwrap();
        assert_eq!(
            hinf_state_feedback_gain(&with_d11, 1.0),
            Err(RiccatiError::D11NotZero)
        );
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
}
