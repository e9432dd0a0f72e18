//! Dense linear algebra on nalgebra matrices, the one place every layer takes it from
//! (mechanics' statics and mass-matrix check, control's norms, Riccati equations and designs,
//! synthesis): solves and inverses by LU, least squares, eigenvalues, singular values,
//! symmetric eigenvalue ranges and square roots, diagonal balancing. Every function returns
//! `None` instead of panicking on a singular, non-finite or non-convergent input, and leaves
//! the error message to the caller, who knows what the matrix was.
//!
//! nalgebra does the work where it is right; [`decompose`] holds what is computed by faer
//! instead: every SVD (nalgebra 0.35's is wrong on some matrices) and the eigenvalues where
//! nalgebra's real Schur form fails. The module uses nothing else of the crate, so that any
//! layer of the pipeline may use it without an import running back up.

mod decompose;

pub(crate) use decompose::{eigenvalues_of_real, least_squares, singular_values, svd};

use nalgebra::{Complex, ComplexField, DMatrix, DVector, Schur, SymmetricEigen};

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

/// Solve a x = b by LU with partial pivoting; `None` if a is singular or not square.
pub(crate) fn solve(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if !a.is_square() || a.nrows() != b.nrows() {
        return None;
    }
    if a.nrows() == 0 {
        // nalgebra's LU solve underflows on 0×0 systems.
        return Some(DMatrix::zeros(0, b.ncols()));
    }
    let x = a.clone().lu().solve(b)?;
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Inverse by LU; `None` if singular.
pub(crate) fn inverse(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    solve(a, &DMatrix::identity(a.nrows(), a.nrows()))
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

/// The symmetric square root of a symmetric M ⪰ 0 (eigenvalues below zero from rounding are
/// taken as zero); `None` if the eigenvalue iteration fails.
pub(crate) fn sym_sqrt(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = m.nrows();
    if n == 0 {
        return Some(DMatrix::zeros(0, 0));
    }
    let e = SymmetricEigen::try_new(symmetrized(m.clone()), f64::EPSILON, 1000 + 100 * n)?;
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
    fn failures_are_none() {
        assert!(eigenvalues(&DMatrix::from_element(2, 2, f64::NAN)).is_none());
        assert!(solve(&DMatrix::zeros(2, 2), &DMatrix::identity(2, 2)).is_none());
        assert!(lstsq(&DMatrix::zeros(3, 2), &DMatrix::zeros(3, 1)).is_none());
    }
}
