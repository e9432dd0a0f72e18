//! H∞ norm of a stable continuous-time system, without LMIs.
//!
//! For G(s) = C (sI − A)⁻¹ B + D with A Hurwitz, ‖G‖∞ = sup_ω σ_max(G(jω)).
//!
//! # Hamiltonian test (Boyd–Balakrishnan–Kabamba; Zhou–Doyle–Glover, Lemma 4.7)
//!
//! For γ > σ_max(D) let R = γ²I − DᵀD and
//!
//! ```text
//!        ⎡ A + B R⁻¹ DᵀC            B R⁻¹ Bᵀ          ⎤
//! H(γ) = ⎢                                             ⎥ .
//!        ⎣ −Cᵀ(I + D R⁻¹ Dᵀ)C      −(A + B R⁻¹ DᵀC)ᵀ  ⎦
//! ```
//!
//! Then γ is a singular value of G(jω) if and only if jω is an eigenvalue of H(γ); in
//! particular ‖G‖∞ < γ iff H(γ) has no eigenvalue on the imaginary axis.
//!
//! # Two-step algorithm (Bruinsma & Steinbuch, 1990)
//!
//! 1. Lower bound γ_lb = max(σ_max(D), σ_max(G(0)), σ_max(G(jω_p))) over the frequencies
//!    ω_p = |λ_i|, |Im λ_i| of the poles λ_i.
//! 2. Repeat: γ = (1 + tol)·γ_lb; the imaginary-axis eigenvalues jω₁ < … < jω_k of H(γ) are the
//!    frequencies where some singular value crosses γ, so σ_max − γ has constant sign between
//!    consecutive ω_i. Evaluate σ_max at the midpoints √(ω_i ω_{i+1}); if none exceeds γ, then
//!    ‖G‖∞ ∈ [γ_lb, γ] and we stop, else γ_lb becomes the largest value found.
//!
//! The convergence is quadratic. Eigenvalues count as imaginary when
//! |Re λ| ≤ τ·(|λ| + 10⁻³‖H‖₁) (τ = [`HinfOptions::imag_tol`]): a loose test only adds
//! evaluation points, while the stopping rule stays the exact one above. Eigenvalues come from
//! nalgebra's real Schur form after diagonal balancing (faer's where nalgebra's fails), singular
//! values from faer (the crate's `linalg` module).

use nalgebra::{Complex, DMatrix, stack};
use thiserror::Error;

use super::system::{StateSpace, SystemError};
use crate::linalg;

/// Errors of the H∞-norm computation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HinfError {
    /// Bad system data.
    #[error(transparent)]
    System(#[from] SystemError),
    /// A is not square (for the eigenvalue functions).
    #[error("A must be square, got {rows}×{cols}")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A has an eigenvalue with real part ≥ 0: the H∞ norm is infinite (or undefined).
    #[error("system is not stable: max Re λ(A) = {max_real:.6e}")]
    Unstable {
        /// Largest real part of the eigenvalues of A.
        max_real: f64,
    },
    /// A numerical decomposition failed to converge or met NaN.
    #[error("numerical failure: {0}")]
    Numerical(&'static str),
    /// The two-step iteration did not meet its tolerance.
    #[error("H∞-norm iteration did not converge in {iterations} iterations")]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
    },
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
}

/// Options of [`hinf_norm_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct HinfOptions {
    /// Relative tolerance: the result satisfies value ≤ ‖G‖∞ ≤ upper = (1 + rel_tol)·value.
    pub rel_tol: f64,
    /// Relative tolerance τ of the imaginary-axis test.
    pub imag_tol: f64,
    /// Iteration limit of the two-step algorithm.
    pub max_iter: usize,
}

impl Default for HinfOptions {
    fn default() -> Self {
        HinfOptions {
            rel_tol: 1e-7,
            imag_tol: 1e-6,
            max_iter: 60,
        }
    }
}

/// Result of [`hinf_norm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// σ_max(G(jω_peak)), a lower bound attained at `peak_frequency`.
    pub value: f64,
    /// Upper bound certified by the Hamiltonian test: value ≤ ‖G‖∞ ≤ upper.
    pub upper: f64,
    /// Frequency (rad/s) of the peak; `f64::INFINITY` when the peak is σ_max(D) at ω → ∞.
    pub peak_frequency: f64,
    /// Iterations of the two-step algorithm.
    pub iterations: usize,
}

/// Largest real part of the eigenvalues of a square matrix (−∞ for a 0×0 matrix).
pub fn max_real_eigenvalue(a: &DMatrix<f64>) -> Result<f64, HinfError> {
    if !a.is_square() {
        return Err(HinfError::NotSquare {
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(SystemError::NonFinite("A").into());
    }
    let e = linalg::eigenvalues(a).ok_or(HinfError::Numerical("eigenvalues did not converge"))?;
    Ok(e.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
}

/// The distance from the imaginary axis within which an eigenvalue of `a` is not known to be
/// stable: τ = 10³·ε_mach·‖A‖₁. Eigenvalues are only computed to about ε_mach‖A‖ (times
/// their condition number), so a matrix with entries of 10⁹ and an eigenvalue at −10⁻⁷ is not
/// known to be Hurwitz, and an eigenvalue that sits on the axis in exact arithmetic (an
/// imaginary eigenvalue of a Hamiltonian, carried into A − GX) shows up anywhere within
/// that distance of it, on either side.
pub(crate) fn stability_tolerance(a: &DMatrix<f64>) -> f64 {
    1e3 * f64::EPSILON * linalg::norm1(a)
}

/// σ_max(G(jω)); ω = ∞ gives σ_max(D). Fails if jωI − A is singular.
pub fn sigma_max(sys: &StateSpace, omega: f64) -> Result<f64, HinfError> {
    if omega.is_infinite() {
        return linalg::sigma_max(sys.d()).ok_or(HinfError::Numerical("SVD did not converge"));
    }
    if omega.is_nan() {
        return Err(HinfError::InvalidOption("frequency is NaN"));
    }
    let n = sys.nstates();
    if n == 0 {
        return linalg::sigma_max(sys.d()).ok_or(HinfError::Numerical("SVD did not converge"));
    }
    let a = sys.a().map(|v| Complex::new(-v, 0.0));
    let mut m = a;
    for i in 0..n {
        m[(i, i)] += Complex::new(0.0, omega);
    }
    let b = sys.b().map(|v| Complex::new(v, 0.0));
    let x = linalg::solve(&m, &b).ok_or(HinfError::Numerical("jωI − A is singular"))?;
    let g = sys.c().map(|v| Complex::new(v, 0.0)) * x + sys.d().map(|v| Complex::new(v, 0.0));
    if g.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
        return Err(HinfError::Numerical("jωI − A is singular"));
    }
    linalg::sigma_max(&g).ok_or(HinfError::Numerical("SVD did not converge"))
}

/// The Hamiltonian H(γ) of the module docs (γ > σ_max(D)).
fn hamiltonian(sys: &StateSpace, gamma: f64) -> Result<DMatrix<f64>, HinfError> {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let m = b.ncols();
    let p = c.nrows();
    let r = DMatrix::identity(m, m) * (gamma * gamma) - d.transpose() * d;
    let rinv = linalg::inverse(&r).ok_or(HinfError::Numerical("γ²I − DᵀD is singular"))?;
    let h11 = a + b * &rinv * d.transpose() * c;
    let h12 = b * &rinv * b.transpose();
    let h21 = -(c.transpose() * (DMatrix::identity(p, p) + d * &rinv * d.transpose()) * c);
    Ok(stack![&h11, h12; h21, -h11.transpose()])
}

/// ‖G‖∞ with default options.
pub fn hinf_norm(sys: &StateSpace) -> Result<HinfNorm, HinfError> {
    hinf_norm_with(sys, &HinfOptions::default())
}

/// ‖G‖∞ by the Bruinsma–Steinbuch two-step algorithm; A must be Hurwitz.
pub fn hinf_norm_with(sys: &StateSpace, opts: &HinfOptions) -> Result<HinfNorm, HinfError> {
    if !(opts.rel_tol > 0.0 && opts.rel_tol < 1.0) {
        return Err(HinfError::InvalidOption("rel_tol must be in (0, 1)"));
    }
    if !(opts.imag_tol > 0.0 && opts.imag_tol < 1.0) {
        return Err(HinfError::InvalidOption("imag_tol must be in (0, 1)"));
    }
    let poles = linalg::eigenvalues(sys.a()).ok_or(HinfError::Numerical("eigenvalues of A"))?;
    let max_real = poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    if max_real >= 0.0 {
        return Err(HinfError::Unstable { max_real });
    }
    let d_norm = sigma_max(sys, f64::INFINITY)?;
    // A system without a dynamic part is its feedthrough.
    if sys.nstates() == 0 || sys.b().iter().all(|&v| v == 0.0) || sys.c().iter().all(|&v| v == 0.0)
    {
        return Ok(HinfNorm {
            value: d_norm,
            upper: d_norm,
            peak_frequency: f64::INFINITY,
            iterations: 0,
        });
    }
    // Step 1: lower bound from ω = ∞, 0 and the pole frequencies.
    let mut best = (d_norm, f64::INFINITY);
    let mut freqs = vec![0.0];
    for z in &poles {
        freqs.push(z.norm());
        freqs.push(z.im.abs());
    }
    for w in freqs {
        let s = sigma_max(sys, w)?;
        if s > best.0 {
            best = (s, w);
        }
    }
    if best.0 == 0.0 {
        // G vanishes at every test frequency but has a dynamic part: fall back to a tiny
        // positive level so that the Hamiltonian test applies.
        best.0 = f64::MIN_POSITIVE.sqrt();
    }
    // Step 2: Hamiltonian iterations.
    for iter in 1..=opts.max_iter {
        let gamma = (1.0 + opts.rel_tol) * best.0;
        let h = hamiltonian(sys, gamma)?;
        let scale = 1e-3 * linalg::norm1(&h);
        let eig = linalg::eigenvalues(&h).ok_or(HinfError::Numerical("Hamiltonian eigenvalues"))?;
        let mut omegas: Vec<f64> = eig
            .iter()
            .filter(|z| z.re.abs() <= opts.imag_tol * (z.norm() + scale))
            .map(|z| z.im.abs())
            .collect();
        omegas.sort_by(f64::total_cmp);
        omegas.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(b.abs()));
        let mut candidates: Vec<f64> = omegas.clone();
        for pair in omegas.windows(2) {
            let (lo, hi) = (pair[0], pair[1]);
            candidates.push(if lo > 0.0 { (lo * hi).sqrt() } else { 0.5 * hi });
        }
        let mut improved = false;
        for w in candidates {
            let s = sigma_max(sys, w)?;
            if s > gamma && s > best.0 {
                best = (s, w);
                improved = true;
            }
        }
        if !improved {
            return Ok(HinfNorm {
                value: best.0,
                upper: gamma,
                peak_frequency: best.1,
                iterations: iter,
            });
        }
    }
    Err(HinfError::NoConvergence {
        iterations: opts.max_iter,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::lcg;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    /// ωn²/(s² + 2ζωn s + ωn²).
    fn second_order(zeta: f64, wn: f64) -> StateSpace {
        StateSpace::new(
            mat(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
            mat(2, 1, &[0.0, wn * wn]),
            mat(1, 2, &[1.0, 0.0]),
            mat(1, 1, &[0.0]),
        )
        .unwrap()
    }

    #[test]
    fn first_order() {
        // k/(s + a): peak k/a at ω = 0.
        for (k, a) in [(1.0, 1.0), (3.0, 0.5), (-2.0, 10.0), (1e3, 1e-2)] {
            let sys = StateSpace::new(
                mat(1, 1, &[-a]),
                mat(1, 1, &[1.0]),
                mat(1, 1, &[k]),
                mat(1, 1, &[0.0]),
            )
            .unwrap();
            let h = hinf_norm(&sys).unwrap();
            let exact = (k / a).abs();
            assert!((h.value - exact).abs() <= 1e-9 * exact, "{h:?} vs {exact}");
            assert!(h.upper >= exact * (1.0 - 1e-12) && h.upper <= exact * (1.0 + 2e-7));
            assert_eq!(h.peak_frequency, 0.0);
        }
    }

    #[test]
    fn lightly_damped_second_order() {
        // ωn²/(s² + 2ζωn s + ωn²): peak 1/(2ζ√(1−ζ²)) at ωn√(1−2ζ²) for ζ < 1/√2.
        for (zeta, wn) in [
            (0.01, 1.0),
            (0.05, 30.0),
            (0.2, 2.0),
            (0.5, 1e3),
            (0.001, 5.0),
        ] {
            let sys = second_order(zeta, wn);
            let h = hinf_norm(&sys).unwrap();
            let exact = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            assert!(
                (h.value - exact).abs() <= 1e-6 * exact,
                "ζ={zeta}: {h:?} vs {exact}"
            );
            assert!(h.upper >= exact * (1.0 - 1e-9));
            let wpeak = wn * (1.0 - 2.0 * zeta * zeta).sqrt();
            assert!((h.peak_frequency - wpeak).abs() < 1e-2 * wpeak, "{h:?}");
        }
    }

    #[test]
    fn well_damped_second_order_peaks_at_zero() {
        // ζ ≥ 1/√2: no resonance, ‖G‖∞ = G(0) = 1.
        let (zeta, wn) = (0.9, 4.0);
        let sys = second_order(zeta, wn);
        let h = hinf_norm(&sys).unwrap();
        assert!((h.value - 1.0).abs() < 1e-12);
    }

    #[test]
    fn feedthrough_dominates() {
        // D + 1/(s+1) with D = −3: |G(jω)| → 3 at ω → ∞ and |G(0)| = 2.
        let sys = StateSpace::new(
            mat(1, 1, &[-1.0]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[-3.0]),
        )
        .unwrap();
        let h = hinf_norm(&sys).unwrap();
        assert!((h.value - 3.0).abs() < 1e-12);
        assert_eq!(h.peak_frequency, f64::INFINITY);
    }

    #[test]
    fn mimo_against_frequency_sweep() {
        for seed in [1u64, 2, 3] {
            let mut r = lcg(seed);
            let n = 6;
            // Stable A: random matrix shifted left of its spectral abscissa.
            let mut a = DMatrix::from_fn(n, n, |_, _| 2.0 * r());
            let shift = max_real_eigenvalue(&a).unwrap() + 0.3;
            for i in 0..n {
                a[(i, i)] -= shift;
            }
            let b = DMatrix::from_fn(n, 2, |_, _| r());
            let c = DMatrix::from_fn(3, n, |_, _| r());
            let d = DMatrix::from_fn(3, 2, |_, _| 0.1 * r());
            let sys = StateSpace::new(a, b, c, d).unwrap();
            let h = hinf_norm(&sys).unwrap();
            let mut sweep: f64 = 0.0;
            let k = 4000;
            for i in 0..=k {
                let w = 10f64.powf(-3.0 + 6.0 * i as f64 / k as f64);
                sweep = sweep.max(sigma_max(&sys, w).unwrap());
            }
            assert!(
                sweep <= h.upper * (1.0 + 1e-12),
                "seed {seed}: sweep {sweep} > {h:?}"
            );
            assert!(
                sweep >= h.value * (1.0 - 2e-3),
                "seed {seed}: sweep {sweep} ≪ {h:?}"
            );
            let at_peak = sigma_max(&sys, h.peak_frequency).unwrap();
            assert!((at_peak - h.value).abs() <= 1e-12 * h.value);
        }
    }

    #[test]
    fn unstable_and_bad_input() {
        let sys = StateSpace::new(
            mat(2, 2, &[0.0, 1.0, -1.0, 0.1]),
            mat(2, 1, &[0.0, 1.0]),
            mat(1, 2, &[1.0, 0.0]),
            mat(1, 1, &[0.0]),
        )
        .unwrap();
        assert!(
            matches!(hinf_norm(&sys), Err(HinfError::Unstable { max_real }) if (max_real - 0.05).abs() < 1e-12)
        );
        // Marginally stable (pure integrator): also an error.
        let integ = StateSpace::new(
            mat(1, 1, &[0.0]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[0.0]),
        )
        .unwrap();
        assert!(matches!(hinf_norm(&integ), Err(HinfError::Unstable { .. })));
        assert!(matches!(
            max_real_eigenvalue(&DMatrix::zeros(2, 3)),
            Err(HinfError::NotSquare { .. })
        ));
        assert!(max_real_eigenvalue(&mat(2, 2, &[-1.0, 5.0, 0.0, -2.0])).unwrap() < 0.0);
        assert!(max_real_eigenvalue(&mat(2, 2, &[-1.0, 5.0, 0.0, 2.0])).unwrap() >= 0.0);
        let opts = HinfOptions {
            rel_tol: 0.0,
            ..HinfOptions::default()
        };
        assert!(matches!(
            hinf_norm_with(&integ, &opts),
            Err(HinfError::InvalidOption(_))
        ));
    }

    #[test]
    fn zero_dynamics() {
        let sys = StateSpace::new(
            mat(2, 2, &[-1.0, 0.0, 0.0, -2.0]),
            DMatrix::zeros(2, 1),
            mat(1, 2, &[1.0, 1.0]),
            mat(1, 1, &[0.25]),
        )
        .unwrap();
        assert_eq!(hinf_norm(&sys).unwrap().value, 0.25);
    }
}
