//! Stabilizability and detectability by the Popov–Belevitch–Hautus (PBH) test.
//!
//! (A, B) is stabilizable iff rank [A − λI, B] = n for every eigenvalue λ of A with Re λ ≥ 0;
//! (A, C) is detectable iff (Aᵀ, Cᵀ) is stabilizable. A mode that fails the test has a left
//! eigenvector v (v*A = λv*) with v*B = 0: no input reaches it (no output sees it).
//!
//! Numerically, the rank is decided by the smallest singular value of [A − λI, B] after the
//! same diagonal scaling the synthesis uses (A balanced, each column of B of max-norm one), so
//! that 40 kg wheels on 190 kN/m tyres do not hide a mode behind units. Eigenvalues with
//! Re λ ≥ −τ(1 + |λ|) (τ = [`PBH_AXIS_TOL`]) count as unstable or on the imaginary axis; the
//! rank counts as deficient when σ_min ≤ [`PBH_RANK_TOL`]·‖[Â, B̂]‖.

use nalgebra::{Complex, DMatrix, DVector};

use super::hinf_norm::HinfError;
use super::system::SystemError;
use crate::linalg;

/// Relative tolerance of the imaginary-axis test on the eigenvalues.
pub(crate) const PBH_AXIS_TOL: f64 = 1e-9;
/// Relative tolerance of the rank test.
pub(crate) const PBH_RANK_TOL: f64 = 1e-7;

/// A mode of A with Re λ ≥ 0 that the inputs cannot reach (or the outputs cannot see).
#[derive(Debug, Clone, PartialEq)]
pub struct HiddenMode {
    /// The eigenvalue λ (one of each conjugate pair, Im λ ≥ 0).
    pub eigenvalue: Complex<f64>,
    /// |v_i| of the (unit) left null vector v of [A − λI, B] in the original coordinates,
    /// normalized to max 1: which states the mode lives on.
    pub weights: DVector<f64>,
    /// σ_min([Â − λI, B̂]) / ‖[Â, B̂]‖ (≤ `PBH_RANK_TOL`).
    pub residual: f64,
}

impl HiddenMode {
    /// Indices of the states carrying the mode (|v_i| ≥ 0.1 of the largest), largest first.
    pub fn main_states(&self) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.weights.len())
            .filter(|&i| self.weights[i] >= 0.1)
            .collect();
        idx.sort_by(|&a, &b| self.weights[b].total_cmp(&self.weights[a]));
        idx
    }
}

/// The modes of A with Re λ ≥ 0 that B does not reach; empty iff (A, B) is stabilizable.
#[cfg(test)]
pub(crate) fn unstabilizable_modes(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> Result<Vec<HiddenMode>, HinfError> {
    unstabilizable_modes_at(a, b, 0.0)
}

/// The modes of A with Re λ ≥ −α that B does not reach: empty iff some feedback can give the
/// loop a decay rate α (every eigenvalue Re λ < −α); the PBH test on A + αI.
pub fn unstabilizable_modes_at(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    alpha: f64,
) -> Result<Vec<HiddenMode>, HinfError> {
    shifted_pbh(a, b, alpha, true)
}

/// The PBH test on A + αI (B's columns each scaled to max-norm one with `scale_columns`),
/// the modes' eigenvalues shifted back to A's.
fn shifted_pbh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    alpha: f64,
    scale_columns: bool,
) -> Result<Vec<HiddenMode>, HinfError> {
    if !alpha.is_finite() {
        return Err(HinfError::InvalidOption("decay rate must be finite"));
    }
    let shifted = if alpha != 0.0 && a.is_square() {
        a + DMatrix::identity(a.nrows(), a.nrows()) * alpha
    } else {
        a.clone()
    };
    let mut modes = pbh(&shifted, b, scale_columns)?;
    for m in &mut modes {
        m.eigenvalue.re -= alpha;
    }
    Ok(modes)
}

/// [`unstabilizable_modes_at`] with B's columns in the caller's units rather than each
/// scaled to max-norm one: a column that is tiny against the others (an actuator left with
/// 1e-12 of its force) then reaches no mode, as it reaches none by any gain of sensible size.
/// For plants the caller has already scaled, as the robust design's vertices in their
/// common coordinates ([`super::robust`]).
pub(crate) fn unstabilizable_modes_in_units(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    alpha: f64,
) -> Result<Vec<HiddenMode>, HinfError> {
    shifted_pbh(a, b, alpha, false)
}

/// The PBH test of the module docs on (A, B) for Re λ ≥ 0 (B's columns each scaled to
/// max-norm one when `normalize_columns`).
fn pbh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    normalize_columns: bool,
) -> Result<Vec<HiddenMode>, HinfError> {
    let n = a.nrows();
    if !a.is_square() {
        return Err(HinfError::NotSquare {
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    if b.nrows() != n {
        return Err(SystemError::DimensionMismatch {
            name: "B",
            got: b.shape(),
            expected: (n, b.ncols()),
        }
        .into());
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(SystemError::NonFinite("A or B").into());
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    // Â = T⁻¹AT, B̂ = T⁻¹BS: a left null vector v̂ of [Â − λI, B̂] gives v = T⁻¹v̂ with
    // v*[A − λI, B] = 0 (T, S real, diagonal, positive).
    let (ahat, t) = linalg::balance(a);
    let tinv = t.map(|v| 1.0 / v);
    let mut bhat = DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] * tinv[i]);
    if normalize_columns {
        for mut col in bhat.column_iter_mut() {
            let m = col.amax();
            if m > 0.0 {
                col /= m;
            }
        }
    }
    let scale = ahat.amax().max(bhat.amax()).max(f64::MIN_POSITIVE);
    let eig = linalg::eigenvalues(&ahat).ok_or(HinfError::Numerical("eigenvalues of A"))?;
    let mut modes: Vec<HiddenMode> = Vec::new();
    for lambda in eig {
        if lambda.im < 0.0 || lambda.re < -PBH_AXIS_TOL * (1.0 + lambda.norm()) {
            continue;
        }
        if modes
            .iter()
            .any(|m| (m.eigenvalue - lambda).norm() <= 1e-6 * (1.0 + lambda.norm()))
        {
            continue;
        }
        let m = DMatrix::from_fn(n, n + b.ncols(), |i, j| {
            if j < n {
                Complex::new(ahat[(i, j)], 0.0)
                    - if i == j {
                        lambda
                    } else {
                        Complex::new(0.0, 0.0)
                    }
            } else {
                Complex::new(bhat[(i, j - n)], 0.0)
            }
        });
        let svd = crate::linalg::svd(&m).ok_or(HinfError::Numerical("SVD of the PBH matrix"))?;
        let (k, smin) = svd
            .singular_values
            .iter()
            .copied()
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .ok_or(HinfError::Numerical("SVD of the PBH matrix"))?;
        let residual = smin / scale;
        if residual > PBH_RANK_TOL {
            continue;
        }
        let u = svd.u;
        let v = DVector::from_fn(n, |i, _| (u[(i, k)] * tinv[i]).norm());
        let vmax = v.amax().max(f64::MIN_POSITIVE);
        modes.push(HiddenMode {
            eigenvalue: lambda,
            weights: v / vmax,
            residual,
        });
    }
    Ok(modes)
}

/// The modes of A with Re λ ≥ 0 that C does not see; empty iff (A, C) is detectable.
#[cfg(test)]
pub(crate) fn undetectable_modes(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<Vec<HiddenMode>, HinfError> {
    unstabilizable_modes(&a.transpose(), &c.transpose())
}

/// The modes of A with Re λ ≥ −α that C does not see (the dual of
/// [`unstabilizable_modes_at`]).
pub fn undetectable_modes_at(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    alpha: f64,
) -> Result<Vec<HiddenMode>, HinfError> {
    unstabilizable_modes_at(&a.transpose(), &c.transpose(), alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn stable_systems_are_stabilizable_whatever_b() {
        let a = mat(2, 2, &[-1.0, 1.0, 0.0, -2.0]);
        assert!(
            unstabilizable_modes(&a, &DMatrix::zeros(2, 1))
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn unreachable_unstable_mode_is_found() {
        // ẋ1 = x1 (unstable, no input), ẋ2 = −x2 + u.
        let a = mat(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let modes = unstabilizable_modes(&a, &mat(2, 1, &[0.0, 1.0])).unwrap();
        assert_eq!(modes.len(), 1);
        assert!((modes[0].eigenvalue.re - 1.0).abs() < 1e-12);
        assert_eq!(modes[0].main_states(), [0]);
        // Reaching it through a coupling makes it stabilizable.
        let a = mat(2, 2, &[1.0, 1.0, 0.0, -1.0]);
        assert!(
            unstabilizable_modes(&a, &mat(2, 1, &[0.0, 1.0]))
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn free_mass_without_actuator_on_the_axis() {
        // A free mass (double integrator, λ = 0 twice) next to a sprung, actuated one, badly
        // scaled: k = 1.9e5, m = 40.
        let a = mat(
            4,
            4,
            &[
                0.0, 0.0, 1.0, 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                -4750.0, 0.0, -25.0, 0.0, //
                0.0, 0.0, 0.0, 0.0,
            ],
        );
        let b = mat(4, 1, &[0.0, 0.0, 0.025, 0.0]);
        let modes = unstabilizable_modes(&a, &b).unwrap();
        assert_eq!(modes.len(), 1, "{modes:?}");
        assert!(modes[0].eigenvalue.norm() < 1e-6);
        assert!(modes[0].main_states().contains(&3), "{modes:?}");
        // Detectability is the dual test: measuring only the sprung mass misses it too.
        let c = mat(1, 4, &[1.0, 0.0, 0.0, 0.0]);
        assert_eq!(undetectable_modes(&a, &c).unwrap().len(), 1);
        let c = mat(1, 4, &[0.0, 1.0, 0.0, 0.0]);
        assert!(undetectable_modes(&a, &c).unwrap().is_empty());
    }

    #[test]
    fn oscillator_on_the_axis() {
        // Undamped oscillator λ = ±2j, not reached; reported once.
        let a = mat(2, 2, &[0.0, 1.0, -4.0, 0.0]);
        let modes = unstabilizable_modes(&a, &DMatrix::zeros(2, 1)).unwrap();
        assert_eq!(modes.len(), 1);
        assert!((modes[0].eigenvalue.im - 2.0).abs() < 1e-12);
        assert!(
            unstabilizable_modes(&a, &mat(2, 1, &[0.0, 1.0]))
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn decay_rate_needs_the_slow_modes_reached() {
        // ẋ1 = −0.2 x1 (no input), ẋ2 = −x2 + u: stabilizable, but a decay rate of 0.5 needs
        // x1, which no input moves.
        let a = mat(2, 2, &[-0.2, 0.0, 0.0, -1.0]);
        let b = mat(2, 1, &[0.0, 1.0]);
        assert!(unstabilizable_modes(&a, &b).unwrap().is_empty());
        assert!(unstabilizable_modes_at(&a, &b, 0.1).unwrap().is_empty());
        let modes = unstabilizable_modes_at(&a, &b, 0.5).unwrap();
        assert_eq!(modes.len(), 1);
        assert!((modes[0].eigenvalue.re + 0.2).abs() < 1e-12, "{modes:?}");
        assert_eq!(modes[0].main_states(), [0]);
        assert_eq!(
            undetectable_modes_at(&a, &b.transpose(), 0.5)
                .unwrap()
                .len(),
            1
        );
    }

    #[test]
    fn bad_input() {
        assert!(unstabilizable_modes(&DMatrix::zeros(2, 3), &DMatrix::zeros(2, 1)).is_err());
        assert!(unstabilizable_modes(&DMatrix::zeros(2, 2), &DMatrix::zeros(3, 1)).is_err());
        assert!(
            unstabilizable_modes(&DMatrix::zeros(0, 0), &DMatrix::zeros(0, 1))
                .unwrap()
                .is_empty()
        );
    }
}
