//! Dense decompositions of nalgebra matrices computed by faer, where nalgebra's own go wrong
//! (re-exported by [`crate::linalg`], which callers use):
//! the singular value decomposition, and the eigenvalues of a real matrix when nalgebra's
//! Schur form fails.
//!
//! # The SVD: why not nalgebra's
//!
//! nalgebra 0.35's `svd(true, …)` returns a wrong decomposition for some matrices, wrong
//! singular values included (dimforge/nalgebra#1172): on 200 000 small random matrices with
//! many zeros and repeated entries (like a car's stiffness or PBH matrices) 11 real and 2
//! complex ones came back with σ_max off by up to 17 %, e.g. the rank-one 5 × 3 matrix of
//! `the_rank_one_matrix_nalgebra_gets_wrong` below. Its values-only path was right on all of
//! them, but is not relied on either. faer, which Clarabel already builds, was right on all
//! of them, with and without vectors. Every singular value and vector ridegen uses comes from
//! here (least squares, the PBH tests, the controller reconstruction, σ_max in the H∞ norm
//! that verifies every design), on one thread, so that the results do not depend on the
//! machine. faer is slower than nalgebra here, but by microseconds, nothing against an LMI
//! solve (README, "Speed", has the figures).
//!
//! # Eigenvalues: nalgebra's, else faer's
//!
//! nalgebra's real Schur form (behind the closed-loop stability checks and the Hamiltonian
//! test of the H∞ norm) does not converge on 88 of 100 000 small sparse random matrices and
//! returns non-finite eigenvalues on 8 more (balanced first, as `control` does); where it does
//! return, every eigenvalue checks out (σ_min(A − λI) at rounding level). faer's is right on
//! all of them but takes several times as long (README, "Speed"), so [`eigenvalues_of_real`]
//! is the fallback the caller uses when nalgebra's fails.

use faer::Par;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{ComputeEigenvectors, evd_real, evd_scratch};
use faer::linalg::svd::{ComputeSvdVectors, svd_scratch};
use faer_traits::ComplexField as FaerField;
use nalgebra::{Complex, ComplexField, DMatrix, DVector};

/// A = U Σ Vᴴ with U (m × m) and V (n × n) unitary and σ₁ ≥ σ₂ ≥ … ≥ 0 (min(m, n) of them).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Svd<T: ComplexField> {
    /// Left singular vectors (columns).
    pub u: DMatrix<T>,
    /// Singular values, nonincreasing.
    pub singular_values: DVector<f64>,
    /// Right singular vectors (columns): V, not Vᴴ.
    pub v: DMatrix<T>,
}

/// The full SVD of `a` (real or complex); `None` if faer's iteration does not converge or the
/// matrix has non-finite entries.
pub(crate) fn svd<T>(a: &DMatrix<T>) -> Option<Svd<T>>
where
    T: ComplexField<RealField = f64> + FaerField + Copy,
{
    let (singular_values, vectors) = faer_svd(a, true)?;
    let (u, v) = vectors?;
    let (m, n) = a.shape();
    Some(Svd {
        u: DMatrix::from_fn(m, m, |i, j| u[(i, j)]),
        singular_values,
        v: DMatrix::from_fn(n, n, |i, j| v[(i, j)]),
    })
}

/// The singular values of `a` (real or complex), nonincreasing; `None` if faer's iteration
/// does not converge or the matrix has non-finite entries.
pub(crate) fn singular_values<T>(a: &DMatrix<T>) -> Option<DVector<f64>>
where
    T: ComplexField<RealField = f64> + FaerField + Copy,
{
    faer_svd(a, false).map(|(values, _)| values)
}

/// U and V of faer's SVD.
type Vectors<T> = (faer::Mat<T>, faer::Mat<T>);

/// faer's SVD on one thread: the singular values, and U and V if `vectors`.
fn faer_svd<T>(a: &DMatrix<T>, vectors: bool) -> Option<(DVector<f64>, Option<Vectors<T>>)>
where
    T: ComplexField<RealField = f64> + FaerField + Copy,
{
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let (m, n) = a.shape();
    let input = faer::Mat::<T>::from_fn(m, n, |i, j| a[(i, j)]);
    let mut s = faer::diag::Diag::<T>::zeros(m.min(n));
    let mut uv = vectors.then(|| (faer::Mat::<T>::zeros(m, m), faer::Mat::<T>::zeros(n, n)));
    let par = Par::Seq;
    let compute = if vectors {
        ComputeSvdVectors::Full
    } else {
        ComputeSvdVectors::No
    };
    let mut scratch = MemBuffer::new(svd_scratch::<T>(
        m,
        n,
        compute,
        compute,
        par,
        Default::default(),
    ));
    let (u, v) = match &mut uv {
        Some((u, v)) => (Some(u.as_mut()), Some(v.as_mut())),
        None => (None, None),
    };
    faer::linalg::svd::svd(
        input.as_ref(),
        s.as_mut(),
        u,
        v,
        par,
        MemStack::new(&mut scratch),
        Default::default(),
    )
    .ok()?;
    let values = DVector::from_fn(m.min(n), |i, _| s[i].real());
    Some((values, uv))
}

impl Svd<f64> {
    /// The minimum-norm least-squares solution of A·x = b, with the singular values below
    /// `rel_tol`·σ_max counted as zero.
    pub(crate) fn solve(&self, b: &DMatrix<f64>, rel_tol: f64) -> DMatrix<f64> {
        let cutoff = rel_tol * self.singular_values.iter().copied().fold(0.0, f64::max);
        let ut_b = self.u.transpose() * b;
        // x = Σⱼ vⱼ (uⱼᵀb)/σⱼ over the kept σⱼ.
        let mut x = DMatrix::zeros(self.v.nrows(), b.ncols());
        for (j, &sigma) in self.singular_values.iter().enumerate() {
            if sigma > cutoff && sigma > 0.0 {
                x += self.v.column(j) * (ut_b.row(j) / sigma);
            }
        }
        x
    }
}

/// The minimum-norm least-squares solution of `a·x = b` (real), with the singular values below
/// `rel_tol`·σ_max counted as zero; `None` if the SVD fails or the shapes do not fit.
pub(crate) fn least_squares(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    rel_tol: f64,
) -> Option<DMatrix<f64>> {
    if b.nrows() != a.nrows() {
        return None;
    }
    Some(svd(a)?.solve(b, rel_tol))
}

/// The eigenvalues of a real square matrix by faer's real Schur form (on one thread); `None`
/// if it does not converge, the matrix is not square or has non-finite entries.
pub(crate) fn eigenvalues_of_real(a: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if !a.is_square() || a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let n = a.nrows();
    let input = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let mut re = faer::diag::Diag::<f64>::zeros(n);
    let mut im = faer::diag::Diag::<f64>::zeros(n);
    let (par, none) = (Par::Seq, ComputeEigenvectors::No);
    let mut scratch = MemBuffer::new(evd_scratch::<f64>(n, none, none, par, Default::default()));
    evd_real(
        input.as_ref(),
        re.as_mut(),
        im.as_mut(),
        None,
        None,
        par,
        MemStack::new(&mut scratch),
        Default::default(),
    )
    .ok()?;
    let values: Vec<Complex<f64>> = (0..n).map(|i| Complex::new(re[i], im[i])).collect();
    values
        .iter()
        .all(|l| l.re.is_finite() && l.im.is_finite())
        .then_some(values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::test_support::lcg;

    fn recomposition_error<T: ComplexField<RealField = f64> + FaerField + Copy>(
        a: &DMatrix<T>,
    ) -> f64 {
        let d = svd(a).expect("SVD");
        let (m, n) = a.shape();
        let sigma = DMatrix::from_fn(m, n, |i, j| {
            if i == j {
                T::from_real(d.singular_values[i])
            } else {
                T::zero()
            }
        });
        let scale = a
            .iter()
            .map(|v| v.modulus())
            .fold(0.0, f64::max)
            .max(1e-300);
        let rec = (&d.u * sigma * d.v.adjoint() - a)
            .map(|v| v.modulus())
            .max()
            / scale;
        let eye_m = DMatrix::<T>::identity(m, m);
        let eye_n = DMatrix::<T>::identity(n, n);
        let orth = (d.u.adjoint() * &d.u - eye_m)
            .map(|v| v.modulus())
            .max()
            .max((d.v.adjoint() * &d.v - eye_n).map(|v| v.modulus()).max());
        for w in d.singular_values.as_slice().windows(2) {
            assert!(w[0] >= w[1] && w[1] >= 0.0, "{:?}", d.singular_values);
        }
        rec.max(orth)
    }

    /// The matrix on which nalgebra 0.35's `svd(true, true)` returns σ_max off by 17 %.
    #[test]
    fn the_rank_one_matrix_nalgebra_gets_wrong() {
        let a = DMatrix::from_row_slice(
            5,
            3,
            &[
                1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0,
            ],
        );
        let d = svd(&a).unwrap();
        // Rank one: σ = (√15, 0, 0).
        assert!((d.singular_values[0] - 15f64.sqrt()).abs() < 1e-14);
        assert!(d.singular_values[1].abs() < 1e-14 && d.singular_values[2].abs() < 1e-14);
        assert!(recomposition_error(&a) < 1e-14);
    }

    /// Random matrices with many zeros and repeated entries, real and complex (A − jωI as in a
    /// PBH test): U Σ Vᴴ recomposes A, U and V are unitary, σ is sorted.
    #[test]
    fn decompositions_recompose_structured_matrices() {
        let mut r = lcg(12345);
        for trial in 0..4000 {
            let (n, m) = (1 + trial % 9, 1 + (trial / 9) % 11);
            let density = [0.2, 0.5, 1.0][trial % 3];
            let a = DMatrix::from_fn(m, n, |_, _| {
                let x = r();
                if x.abs() >= density {
                    0.0
                } else if trial % 2 == 0 {
                    x.signum()
                } else {
                    (4.0 * x).round()
                }
            });
            if a.iter().all(|v| *v == 0.0) {
                continue;
            }
            assert!(recomposition_error(&a) < 1e-13, "trial {trial}: {a}");
            let omega = r();
            let c = DMatrix::from_fn(m, n, |i, j| {
                Complex::new(a[(i, j)], if i == j { -omega } else { 0.0 })
            });
            assert!(recomposition_error(&c) < 1e-13, "trial {trial}: {c}");
        }
    }

    /// faer's eigenvalues are those of the matrix: σ_min(A − λI) at rounding level for each,
    /// and their sum is the trace; non-square or non-finite input has none.
    #[test]
    fn eigenvalues_of_real_matrices_check_out() {
        let mut r = lcg(21);
        for trial in 0..2000 {
            let n = 1 + trial % 10;
            let density = [0.3, 1.0][trial % 2];
            let a = DMatrix::from_fn(n, n, |_, _| {
                let x = r();
                if x.abs() < density { x } else { 0.0 }
            });
            let values = eigenvalues_of_real(&a).expect("eigenvalues");
            assert_eq!(values.len(), n);
            let scale = a.amax().max(1e-300) * n as f64;
            for l in &values {
                let shifted = DMatrix::from_fn(n, n, |i, j| {
                    Complex::new(a[(i, j)], 0.0) - if i == j { *l } else { Complex::new(0.0, 0.0) }
                });
                let smin = singular_values(&shifted).unwrap().min();
                assert!(smin <= 1e-9 * scale, "trial {trial}: σ_min {smin:e} at {l}");
            }
            let trace: f64 = values.iter().map(|l| l.re).sum();
            assert!((trace - a.trace()).abs() <= 1e-10 * scale, "trial {trial}");
        }
        assert!(eigenvalues_of_real(&DMatrix::zeros(2, 3)).is_none());
        assert!(eigenvalues_of_real(&DMatrix::from_element(2, 2, f64::INFINITY)).is_none());
    }

    #[test]
    fn least_squares_is_minimum_norm() {
        // x + y = 2 (twice, rank one): the minimum-norm solution is (1, 1).
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[2.0, 2.0]);
        let x = least_squares(&a, &b, 1e-12).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-14 && (x[1] - 1.0).abs() < 1e-14);
        // A tall full-rank system: the normal equations' solution.
        let mut r = lcg(3);
        let a = DMatrix::from_fn(7, 3, |_, _| r());
        let b = DMatrix::from_fn(7, 2, |_, _| r());
        let x = least_squares(&a, &b, 1e-12).unwrap();
        let normal = (a.transpose() * &a)
            .lu()
            .solve(&(a.transpose() * &b))
            .unwrap();
        assert!((x - normal).amax() < 1e-12);
        // Non-finite input has no decomposition.
        assert!(svd(&DMatrix::from_element(2, 2, f64::NAN)).is_none());
    }
}
