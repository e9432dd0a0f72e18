//! Dense linear algebra on nalgebra matrices, the one place every layer takes it from
//! (mechanics' statics and mass-matrix inverse, control's norms, Riccati equations, designs and
//! loop inverses, synthesis, the simulators' solves): LU factors, solves and inverses,
//! Cholesky solves, least squares, kernel bases, eigenvalues, singular values, symmetric
//! eigenvalue ranges and square roots, diagonal balancing, the matrix exponential. Every
//! decomposition returns `None` instead of panicking on a singular, non-finite or
//! non-convergent input, and leaves the error message to the caller, who knows what the
//! matrix was.
//!
//! nalgebra does the work where it is right; [`decompose`] holds what is computed by faer
//! instead: every SVD (nalgebra 0.35's is wrong on some matrices) and the eigenvalues where
//! nalgebra's real Schur form fails. The module uses nothing else of the crate, so that any
//! layer of the pipeline may use it without an import running back up.

mod decompose;

pub(crate) use decompose::{eigenvalues_of_real, least_squares, singular_values, svd};

use nalgebra::{
    Complex, ComplexField, DMatrix, DVector, DefaultAllocator, Dim, Dyn, LU, Matrix, OMatrix,
    Schur, Storage, SymmetricEigen, allocator::Allocator,
};

/// Iteration cap for nalgebra's iterative decompositions.
fn max_iter(n: usize) -> usize {
    1000 + 100 * n
}

/// Diagonal balancing (Parlett–Reinsch, powers of 2, bounded number of sweeps): returns
/// (D⁻¹ M D, d) with D = diag(d). Eigenvalues are unchanged, exactly.
pub(crate) fn balance(m: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = m.nrows();
    let mut b = m.clone();
    let mut d = DVector::from_element(n, 1.0);
    for _sweep in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += b[(j, i)].abs();
                    r += b[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 && f < 1e150 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 && f > 1e-150 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * s {
                converged = false;
                d[i] *= f;
                for k in 0..n {
                    b[(k, i)] *= f;
                    b[(i, k)] /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (b, d)
}

/// Eigenvalues of a real square matrix (balanced, then real Schur form): nalgebra's, or faer's
/// where nalgebra's does not converge or returns non-finite values
/// ([`eigenvalues_of_real`]).
pub(crate) fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if !m.is_square() || m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    if m.nrows() == 0 {
        return Some(Vec::new());
    }
    let (b, _) = balance(m);
    let n = b.nrows();
    Schur::try_new(b.clone(), f64::EPSILON, max_iter(n))
        .map(|schur| {
            schur
                .complex_eigenvalues()
                .iter()
                .copied()
                .collect::<Vec<_>>()
        })
        .filter(|values| values.iter().all(|l| l.re.is_finite() && l.im.is_finite()))
        .or_else(|| eigenvalues_of_real(&b))
}

/// Largest singular value of a real or complex matrix (0 for an empty one), by faer
/// ([`decompose`]).
pub(crate) fn sigma_max<T>(m: &DMatrix<T>) -> Option<f64>
where
    T: ComplexField<RealField = f64> + faer_traits::ComplexField + Copy,
{
    if m.is_empty() {
        return Some(0.0);
    }
    Some(singular_values(m)?.max())
}

/// Smallest and largest eigenvalue of the symmetric part of m.
pub(crate) fn sym_eig_range(m: &DMatrix<f64>) -> Option<(f64, f64)> {
    if !m.is_square() || m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    if m.nrows() == 0 {
        return Some((f64::INFINITY, f64::NEG_INFINITY));
    }
    let s = (m + m.transpose()) * 0.5;
    let n = s.nrows();
    let e = SymmetricEigen::try_new(s, f64::EPSILON, max_iter(n))?;
    Some((e.eigenvalues.min(), e.eigenvalues.max()))
}

/// The LU factors (partial pivoting, P A = L U) of a square matrix, real or complex: for
/// several solves with one matrix, its inverse, and its pivots (U's diagonal) where a caller
/// judges conditioning or needs the determinant.
pub(crate) struct LuFactors<T: ComplexField>(LU<T, Dyn, Dyn>);

impl<T: ComplexField> LuFactors<T> {
    /// Factors `a`; `None` if it is not square.
    pub(crate) fn new(a: DMatrix<T>) -> Option<Self> {
        a.is_square().then(|| Self(a.lu()))
    }

    /// Solves a x = b; `None` if a pivot is zero, the rows do not fit, or x has a non-finite
    /// entry (a nearly singular a, or non-finite input).
    pub(crate) fn solve<C: Dim, S: Storage<T, Dyn, C>>(
        &self,
        b: &Matrix<T, Dyn, C, S>,
    ) -> Option<OMatrix<T, Dyn, C>>
    where
        DefaultAllocator: Allocator<Dyn, C>,
    {
        let n = self.0.l().nrows();
        if b.nrows() != n {
            return None;
        }
        if n == 0 {
            // nalgebra's LU solve underflows on 0×0 systems.
            return Some(OMatrix::zeros_generic(Dyn(0), b.shape_generic().1));
        }
        let x = self.0.solve(b)?;
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// A⁻¹, with the contract of [`LuFactors::solve`].
    pub(crate) fn inverse(&self) -> Option<DMatrix<T>> {
        let n = self.0.l().nrows();
        self.solve(&DMatrix::identity(n, n))
    }

    /// Whether no pivot is exactly zero (non-finite pivots count as non-zero).
    pub(crate) fn has_nonzero_pivots(&self) -> bool {
        self.0.is_invertible()
    }

    /// The pivots: U's diagonal.
    pub(crate) fn pivots(&self) -> DVector<T> {
        self.0.u().diagonal()
    }
}

impl LuFactors<f64> {
    /// ln |det A| = Σ ln |uᵢᵢ| (−∞ for a zero pivot), without the overflow of det A itself.
    pub(crate) fn log_abs_det(&self) -> f64 {
        self.pivots().iter().map(|u| u.abs().ln()).sum()
    }
}

/// Solve a x = b by LU with partial pivoting (real or complex a, one or several columns b);
/// `None` if a is singular or not square, the rows do not fit, or x is not finite.
pub(crate) fn solve<T, C, S>(a: &DMatrix<T>, b: &Matrix<T, Dyn, C, S>) -> Option<OMatrix<T, Dyn, C>>
where
    T: ComplexField,
    C: Dim,
    S: Storage<T, Dyn, C>,
    DefaultAllocator: Allocator<Dyn, C>,
{
    LuFactors::new(a.clone())?.solve(b)
}

/// Inverse by LU; `None` if singular, not square, or the inverse is not finite.
pub(crate) fn inverse(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    solve(a, &DMatrix::identity(a.nrows(), a.nrows()))
}

/// Inverse by nalgebra's `try_inverse`: closed-form cofactor formulas up to 4 × 4, LU with
/// partial pivoting above. Up to 4 × 4 its results differ from [`inverse`]'s in the last bits:
/// a caller picks one of the two and keeps it, since committed outputs (generated code,
/// golden documents) depend on those bits. `None` if `a` is singular, not square, or the
/// inverse is not finite.
pub(crate) fn inverse_cofactor_or_lu(a: DMatrix<f64>) -> Option<DMatrix<f64>> {
    if !a.is_square() {
        return None;
    }
    a.try_inverse()
        .filter(|inverse| inverse.iter().all(|v| v.is_finite()))
}

/// Whether a symmetric `a` is positive definite: its Cholesky factorization (of the lower
/// triangle) exists.
pub(crate) fn is_positive_definite(a: &DMatrix<f64>) -> bool {
    a.is_square() && a.clone().cholesky().is_some()
}

/// Solve a x = b for a symmetric positive definite a by Cholesky (of its lower triangle);
/// `None` if a is not positive definite, the rows do not fit, or x is not finite.
pub(crate) fn solve_positive_definite(a: DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if !a.is_square() || a.nrows() != b.nrows() {
        return None;
    }
    let x = a.cholesky()?.solve(b);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// An orthonormal basis of ker m (columns), when m has full row rank; `None` otherwise
/// (rank deficient to rounding, more rows than columns, non-finite entries).
pub(crate) fn kernel_basis(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let (rows, cols) = m.shape();
    if rows > cols {
        return None;
    }
    if rows == 0 {
        return Some(DMatrix::identity(cols, cols));
    }
    let gram = m * m.transpose();
    let chol = gram.clone().cholesky()?;
    // Full row rank, numerically: no pivot of the Gram matrix at the rounding level.
    let diag = chol.l_dirty().diagonal().map(|v| v * v);
    if !(diag.min() > 1e-12 * diag.max()) {
        return None;
    }
    // The projector onto ker m, and an orthonormal basis of its range by pivoted QR.
    let projector = DMatrix::identity(cols, cols) - m.transpose() * chol.solve(m);
    let qr = projector.col_piv_qr();
    let basis = qr.q().columns(0, cols - rows).into_owned();
    // The basis must be orthonormal and in the kernel, to rounding.
    let residual = (m * &basis).amax();
    let scale = m.amax().max(f64::MIN_POSITIVE);
    let orthonormality =
        (basis.transpose() * &basis - DMatrix::identity(cols - rows, cols - rows)).amax();
    (residual <= 1e-10 * scale && orthonormality <= 1e-10).then_some(basis)
}

/// Least-squares solution of a x = b for a tall a of full column rank (by faer's SVD,
/// [`decompose`]); `None` when σ_min ≤ 10⁻¹⁴σ_max.
pub(crate) fn lstsq(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if a.nrows() != b.nrows() || a.nrows() < a.ncols() {
        return None;
    }
    if a.ncols() == 0 {
        return Some(DMatrix::zeros(0, b.ncols()));
    }
    let d = svd(a)?;
    let sigma = &d.singular_values;
    if !(sigma.min() > 1e-14 * sigma.max()) {
        return None;
    }
    let x = d.solve(b, 0.0);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// 1-norm (largest absolute column sum).
pub(crate) fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// (M + Mᵀ)/2.
pub(crate) fn symmetrized(m: DMatrix<f64>) -> DMatrix<f64> {
    (&m + m.transpose()) * 0.5
}

/// The matrix exponential e^M: nalgebra's, the Padé approximant with scaling and squaring
/// (Al-Mohy and Higham's choice of degree 3 to 13 from norms of powers of M, M scaled by 2⁻ˢ
/// for degree 13 and the result squared s times). `None` where M has an entry that is not
/// finite, where ‖M‖₁ exceeds [`EXP_MAX_NORM`], or where e^M overflows.
pub(crate) fn exp(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if !m.iter().all(|v| v.is_finite()) || norm1(m) > EXP_MAX_NORM {
        return None;
    }
    Some(m.exp()).filter(|e| e.iter().all(|v| v.is_finite()))
}

/// The largest ‖M‖₁ that [`exp`] exponentiates. nalgebra chooses the number s of squarings
/// from the norms of M⁴ … M¹⁰; when one of those overflows, s is infinite and its loop does not
/// end (an infinite entry, or a 2 × 2 matrix of 1e300s). Below 1e30 every power up to the
/// tenth is finite and s ≤ 98; a time step times a model's rates is many decades smaller.
const EXP_MAX_NORM: f64 = 1e30;

/// The symmetric square root of a symmetric M ⪰ 0 (eigenvalues below zero from rounding are
/// taken as zero); `None` if the eigenvalue iteration fails.
pub(crate) fn sym_sqrt(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = m.nrows();
    if n == 0 {
        return Some(DMatrix::zeros(0, 0));
    }
    let e = SymmetricEigen::try_new(symmetrized(m.clone()), f64::EPSILON, max_iter(n))?;
    let sqrt = e.eigenvalues.map(|v| v.max(0.0).sqrt());
    Some(symmetrized(
        &e.eigenvectors * DMatrix::from_diagonal(&sqrt) * e.eigenvectors.transpose(),
    ))
}

/// Helpers shared by the unit tests of the numeric modules.
#[cfg(test)]
pub(crate) mod test_support {
    /// A deterministic stream of pseudo-random numbers in [−1, 1) (a 64-bit LCG), so that the
    /// tests' random matrices are the same on every run and machine.
    pub(crate) fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// e^M of a rotation generator is the rotation; a matrix with an infinite or NaN entry, one
    /// of 1e300s and one whose exponential overflows give `None`, and return (nalgebra's own
    /// `exp` does not return on the first and the third).
    #[test]
    fn the_exponential_is_exact_on_a_rotation_and_none_where_not_finite() {
        let t = 0.7f64;
        let e = exp(&DMatrix::from_row_slice(2, 2, &[0.0, -t, t, 0.0])).unwrap();
        let rotation = DMatrix::from_row_slice(2, 2, &[t.cos(), -t.sin(), t.sin(), t.cos()]);
        assert!((e - rotation).amax() < 1e-15);
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert_eq!(
                exp(&DMatrix::from_row_slice(2, 2, &[0.0, bad, 1.0, 0.0])),
                None
            );
        }
        assert_eq!(exp(&DMatrix::from_element(2, 2, 1e300)), None);
        assert_eq!(
            exp(&DMatrix::from_element(2, 2, 400.0)),
            None,
            "e^800 overflows"
        );
        // A large norm is not refused by itself: e^(−1e20·I) is zero.
        let decayed = exp(&(DMatrix::identity(2, 2) * -1e20)).unwrap();
        assert_eq!(decayed, DMatrix::zeros(2, 2));
    }

    #[test]
    fn balancing_keeps_eigenvalues_and_reduces_norm() {
        // M = S T S⁻¹ with T upper triangular (eigenvalues 1, 2, 3) and S badly scaled.
        let t = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 1.0, 0.0, 2.0, 1.0, 0.0, 0.0, 3.0]);
        let s = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1e6, 1e-4]));
        let m = &s * &t * s.clone().try_inverse().unwrap();
        let (b, d) = balance(&m);
        assert!(b.norm() < 1e-3 * m.norm());
        let dm = DMatrix::from_diagonal(&d);
        let back = &dm * &b * dm.clone().try_inverse().unwrap();
        assert!((back - &m).amax() <= 1e-12 * m.amax());
        let mut e: Vec<f64> = eigenvalues(&m).unwrap().iter().map(|z| z.re).collect();
        e.sort_by(f64::total_cmp);
        for (got, want) in e.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-10, "{e:?}");
        }
    }

    /// A chain of integrators (x₂ → x₁ → x₀, nilpotent) with two uncoupled states: nalgebra's
    /// real Schur form does not converge on it (found among random sparse matrices); faer's
    /// takes over and gives the five zero eigenvalues. Also the plain double integrator.
    #[test]
    fn a_nilpotent_chain_has_zero_eigenvalues() {
        #[rustfmt::skip]
        let chain = DMatrix::from_row_slice(5, 5, &[
            0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 1.0, 0.0, 0.0, 0.0,
            0.0, 0.0, -1.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0,
        ]);
        let (b, _) = balance(&chain);
        assert!(Schur::try_new(b, f64::EPSILON, max_iter(5)).is_none());
        let double = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        for m in [chain, double] {
            let e = eigenvalues(&m).expect("eigenvalues");
            assert_eq!(e.len(), m.nrows());
            // A Jordan block of size k has eigenvalues perturbed by about ε^(1/k).
            assert!(e.iter().all(|l| l.norm() < 1e-5), "{e:?}");
        }
    }

    #[test]
    fn complex_pair() {
        let m = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
        let e = eigenvalues(&m).unwrap();
        for z in e {
            assert!(z.re.abs() < 1e-14 && (z.im.abs() - 2.0).abs() < 1e-14);
        }
    }

    #[test]
    fn kernel_bases_are_orthonormal_and_in_the_kernel() {
        let mut r = test_support::lcg(7);
        for (rows, cols) in [(1, 3), (2, 5), (4, 9), (3, 3)] {
            let m = DMatrix::from_fn(rows, cols, |_, _| r());
            let w = kernel_basis(&m).expect("full row rank");
            assert_eq!(w.shape(), (cols, cols - rows));
            assert!((&m * &w).amax() < 1e-12);
            let eye = DMatrix::<f64>::identity(cols - rows, cols - rows);
            assert!((w.transpose() * &w - eye).amax() < 1e-12);
        }
        // Rank deficient (two equal rows) and wide-side-wrong inputs have no basis here.
        let mut m = DMatrix::from_fn(2, 4, |_, _| r());
        let first = m.row(0).into_owned();
        m.row_mut(1).copy_from(&first);
        assert!(kernel_basis(&m).is_none());
        assert!(kernel_basis(&DMatrix::from_fn(3, 2, |_, _| r())).is_none());
    }

    #[test]
    fn lu_factors_solve_invert_and_give_the_determinant() {
        let a = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 4.0]);
        let lu = LuFactors::new(a.clone()).unwrap();
        // det A = 2·11 − 1·4 = 18.
        assert!((lu.log_abs_det() - 18f64.ln()).abs() < 1e-14);
        let inverse = lu.inverse().unwrap();
        assert!((&a * &inverse - DMatrix::identity(3, 3)).amax() < 1e-15);
        let x = lu.solve(&DVector::from_vec(vec![3.0, 5.0, 5.0])).unwrap();
        assert!((x - DVector::from_element(3, 1.0)).amax() < 1e-15);
        assert!(lu.has_nonzero_pivots());
        // The cofactor formulas give the same inverse, to rounding.
        let cofactor = inverse_cofactor_or_lu(a.clone()).unwrap();
        assert!((cofactor - inverse).amax() < 1e-15);
        // A complex system: (jI − A) x = b.
        let shifted = DMatrix::from_fn(3, 3, |i, j| {
            Complex::new(-a[(i, j)], if i == j { 1.0 } else { 0.0 })
        });
        let b = DMatrix::from_element(3, 1, Complex::new(1.0, 0.0));
        let x = solve(&shifted, &b).unwrap();
        assert!((&shifted * x - b).map(|z| z.norm()).max() < 1e-14);
        // A singular one: a zero pivot, no solve, no inverse.
        let singular =
            LuFactors::new(DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0])).unwrap();
        assert!(!singular.has_nonzero_pivots());
        assert!(singular.inverse().is_none());
        assert!(LuFactors::new(DMatrix::<f64>::zeros(2, 3)).is_none());
        assert_eq!(
            solve(&DMatrix::<f64>::zeros(0, 0), &DMatrix::zeros(0, 2))
                .unwrap()
                .shape(),
            (0, 2)
        );
    }

    #[test]
    fn positive_definite_solves() {
        let a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        assert!(is_positive_definite(&a));
        let x = solve_positive_definite(a.clone(), &DMatrix::from_row_slice(2, 1, &[6.0, 5.0]))
            .unwrap();
        assert!((x - DMatrix::from_element(2, 1, 1.0)).amax() < 1e-15);
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!is_positive_definite(&indefinite));
        assert!(solve_positive_definite(indefinite, &DMatrix::zeros(2, 1)).is_none());
        assert!(!is_positive_definite(&DMatrix::zeros(2, 3)));
    }

    #[test]
    fn failures_are_none() {
        assert!(eigenvalues(&DMatrix::from_element(2, 2, f64::NAN)).is_none());
        assert!(solve(&DMatrix::<f64>::zeros(2, 2), &DMatrix::identity(2, 2)).is_none());
        assert!(lstsq(&DMatrix::zeros(3, 2), &DMatrix::zeros(3, 1)).is_none());
        assert!(inverse_cofactor_or_lu(DMatrix::zeros(2, 3)).is_none());
        assert!(inverse_cofactor_or_lu(DMatrix::from_element(2, 2, f64::NAN)).is_none());
        assert!(inverse(&DMatrix::from_element(5, 5, f64::INFINITY)).is_none());
    }
}
