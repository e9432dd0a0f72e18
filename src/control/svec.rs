//! The one svec/smat pair of the crate, matching Clarabel's `PSDTriangleConeT(n)`.
//!
//! A symmetric n×n matrix X is stored as the vector of its n(n+1)/2 upper-triangle entries,
//! column by column,
//!
//! ```text
//! svec(X) = ( X₀₀, √2·X₀₁, X₁₁, √2·X₀₂, √2·X₁₂, X₂₂, …, Xₙ₋₁,ₙ₋₁ ),
//! ```
//!
//! i.e. entry (i, j) with i ≤ j sits at index j(j+1)/2 + i, and off-diagonal entries are
//! multiplied by √2 so that the map is an isometry:
//!
//! ```text
//! svec(X) · svec(Y) = tr(X Y)      for all symmetric X, Y.
//! ```
//!
//! This is the convention of Clarabel 0.11 (`mat_to_svec`/`svec_to_mat` in
//! `src/algebra/dense/matrix_math.rs`, `coord_to_upper_triangular_index` in
//! `src/algebra/scalarmath.rs`); the tests below check it against the solver itself.
//!
//! The LMI assembly, which builds sparse columns, uses [`svec_index`] and [`svec_weight`], so
//! that the triangle convention lives in this file only. The whole-matrix pair that the tests
//! check against Clarabel is test-only: `svec` takes the symmetric part (X + Xᵀ)/2 of its
//! argument, exactly like Clarabel does, and `smat` is its inverse on symmetric matrices.

#[cfg(test)]
use nalgebra::DMatrix;
#[cfg(test)]
use thiserror::Error;

/// Errors of the svec/smat conversions.
#[cfg(test)]
#[derive(Debug, Error, Clone, PartialEq)]
pub(crate) enum SvecError {
    /// `svec` of a non-square matrix.
    #[error("svec needs a square matrix, got {rows}×{cols}")]
    NotSquare {
        /// Number of rows of the argument.
        rows: usize,
        /// Number of columns of the argument.
        cols: usize,
    },
    /// `smat` of a vector whose length is not a triangular number n(n+1)/2.
    #[error("smat needs a vector of length n(n+1)/2, got length {len}")]
    NotTriangular {
        /// Length of the argument.
        len: usize,
    },
}

/// Length n(n+1)/2 of svec of an n×n matrix.
pub(crate) fn svec_len(n: usize) -> usize {
    n * (n + 1) / 2
}

/// Side n of the matrix whose svec has length `len`, if `len` is a triangular number.
#[cfg(test)]
pub(crate) fn svec_side(len: usize) -> Option<usize> {
    // n ≈ (√(8·len + 1) − 1)/2; correct the floating-point guess by checking neighbours.
    let guess = (((8.0 * len as f64 + 1.0).sqrt() - 1.0) / 2.0).round() as usize;
    (guess.saturating_sub(1)..=guess + 1).find(|&n| svec_len(n) == len)
}

/// Position of entry (i, j) — or (j, i), the matrix being symmetric — in svec.
pub(crate) fn svec_index(i: usize, j: usize) -> usize {
    let (r, c) = if i <= j { (i, j) } else { (j, i) };
    c * (c + 1) / 2 + r
}

/// Weight of entry (i, j) in svec: 1 on the diagonal, √2 off it.
pub(crate) fn svec_weight(i: usize, j: usize) -> f64 {
    if i == j {
        1.0
    } else {
        std::f64::consts::SQRT_2
    }
}

/// svec of the symmetric part of a square matrix.
#[cfg(test)]
pub(crate) fn svec(x: &DMatrix<f64>) -> Result<Vec<f64>, SvecError> {
    let (rows, cols) = x.shape();
    if rows != cols {
        return Err(SvecError::NotSquare { rows, cols });
    }
    let mut v = Vec::with_capacity(svec_len(rows));
    for j in 0..cols {
        for i in 0..=j {
            let sym = 0.5 * (x[(i, j)] + x[(j, i)]);
            v.push(svec_weight(i, j) * sym);
        }
    }
    Ok(v)
}

/// The symmetric matrix X with svec(X) = `v`.
#[cfg(test)]
pub(crate) fn smat(v: &[f64]) -> Result<DMatrix<f64>, SvecError> {
    let n = svec_side(v.len()).ok_or(SvecError::NotTriangular { len: v.len() })?;
    let mut x = DMatrix::zeros(n, n);
    for j in 0..n {
        for i in 0..=j {
            let value = v[svec_index(i, j)] / svec_weight(i, j);
            x[(i, j)] = value;
            x[(j, i)] = value;
        }
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };

    fn sym(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let m = DMatrix::from_fn(n, n, |_, _| next());
        &m + m.transpose()
    }

    #[test]
    fn index_order_is_upper_triangle_by_columns() {
        let order: Vec<(usize, usize)> =
            (0..4).flat_map(|j| (0..=j).map(move |i| (i, j))).collect();
        for (k, &(i, j)) in order.iter().enumerate() {
            assert_eq!(svec_index(i, j), k);
            assert_eq!(svec_index(j, i), k);
        }
        assert_eq!(&order[..4], &[(0, 0), (0, 1), (1, 1), (0, 2)]);
    }

    #[test]
    fn side_of_triangular_lengths() {
        for n in 0..200 {
            assert_eq!(svec_side(svec_len(n)), Some(n));
        }
        assert_eq!(svec_side(2), None);
        assert_eq!(svec_side(7), None);
    }

    #[test]
    fn explicit_3x3() {
        let x = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 4.0, 2.0, 3.0, 5.0, 4.0, 5.0, 6.0]);
        let r2 = std::f64::consts::SQRT_2;
        assert_eq!(
            svec(&x).unwrap(),
            vec![1.0, 2.0 * r2, 3.0, 4.0 * r2, 5.0 * r2, 6.0]
        );
    }

    #[test]
    fn round_trip() {
        for n in 0..7 {
            let x = sym(n, 7 + n as u64);
            let back = smat(&svec(&x).unwrap()).unwrap();
            assert!((back - &x).norm() <= 1e-14 * (1.0 + x.norm()));
        }
    }

    #[test]
    fn svec_takes_the_symmetric_part() {
        let x = DMatrix::from_row_slice(2, 2, &[1.0, 3.0, 1.0, 2.0]);
        let back = smat(&svec(&x).unwrap()).unwrap();
        assert_eq!(back, DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 2.0]));
    }

    #[test]
    fn inner_product_is_trace_of_product() {
        for n in 1..7 {
            let x = sym(n, 100 + n as u64);
            let y = sym(n, 200 + n as u64);
            let dot: f64 = svec(&x)
                .unwrap()
                .iter()
                .zip(svec(&y).unwrap())
                .map(|(a, b)| a * b)
                .sum();
            let tr = (&x * &y).trace();
            assert!(
                (dot - tr).abs() <= 1e-13 * (1.0 + tr.abs()),
                "n={n}: {dot} vs {tr}"
            );
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            svec(&DMatrix::zeros(2, 3)),
            Err(SvecError::NotSquare { rows: 2, cols: 3 })
        );
        assert_eq!(smat(&[1.0, 2.0]), Err(SvecError::NotTriangular { len: 2 }));
    }

    fn quiet() -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        }
    }

    /// min tr(C X) s.t. tr(X) = 1, X ⪰ 0 has the value λ_min(C). The variable is x = svec(X),
    /// the objective svec(C)·x: a wrong off-diagonal scaling gives a wrong value.
    #[test]
    fn clarabel_min_eigenvalue_sdp() {
        let n = 3;
        let c = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.5, 1.0, 3.0, -1.0, 0.5, -1.0, 1.0]);
        let m = svec_len(n);
        let q = svec(&c).unwrap();
        // Rows 0..m: −x + s = 0, s ∈ PSD triangle; row m: tr(X) = 1 (zero cone).
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        let mut vals = Vec::new();
        for k in 0..m {
            rows.push(k);
            cols.push(k);
            vals.push(-1.0);
        }
        for i in 0..n {
            rows.push(m);
            cols.push(svec_index(i, i));
            vals.push(1.0);
        }
        let a = CscMatrix::new_from_triplets(m + 1, m, rows, cols, vals);
        let mut b = vec![0.0; m];
        b.push(1.0);
        let p = CscMatrix::zeros((m, m));
        let cones = [
            SupportedConeT::PSDTriangleConeT(n),
            SupportedConeT::ZeroConeT(1),
        ];
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, quiet()).unwrap();
        solver.solve();
        assert_eq!(solver.solution.status, SolverStatus::Solved);
        let lmin = crate::linalg::sym_eig_range(&c).unwrap().0;
        assert!(
            (solver.solution.obj_val - lmin).abs() < 1e-7,
            "{} vs {lmin}",
            solver.solution.obj_val
        );
        let x = smat(&solver.solution.x).unwrap();
        assert!((x.trace() - 1.0).abs() < 1e-7);
    }

    /// max t s.t. [[1, t], [t, 1]] ⪰ 0 has t = 1. In LMI form F0 + t·F1 ⪰ 0:
    /// b = svec(F0), A = −svec(F1). Without the √2 the answer would be off by √2.
    #[test]
    fn clarabel_lmi_form() {
        let f0 = DMatrix::<f64>::identity(2, 2);
        let f1 = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]);
        let b = svec(&f0).unwrap();
        let a_col: Vec<f64> = svec(&f1).unwrap().iter().map(|v| -v).collect();
        let a = CscMatrix::new_from_triplets(3, 1, vec![0, 1, 2], vec![0, 0, 0], a_col);
        let p = CscMatrix::zeros((1, 1));
        let cones = [SupportedConeT::PSDTriangleConeT(2)];
        let mut solver = DefaultSolver::new(&p, &[-1.0], &a, &b, &cones, quiet()).unwrap();
        solver.solve();
        assert_eq!(solver.solution.status, SolverStatus::Solved);
        assert!(
            (solver.solution.x[0] - 1.0).abs() < 1e-7,
            "t = {}",
            solver.solution.x[0]
        );
        // The slack is svec(F(t)) = svec([[1, t], [t, 1]]).
        let s = smat(&solver.solution.s).unwrap();
        assert!((s[(0, 1)] - solver.solution.x[0]).abs() < 1e-7);
    }

    proptest::proptest! {
        #[test]
        fn prop_isometry(n in 1usize..6, seed in 0u64..1_000_000) {
            let x = sym(n, seed);
            let y = sym(n, seed.wrapping_add(17));
            let (sx, sy) = (svec(&x).unwrap(), svec(&y).unwrap());
            let dot: f64 = sx.iter().zip(&sy).map(|(a, b)| a * b).sum();
            let tr = (&x * &y).trace();
            proptest::prop_assert!((dot - tr).abs() <= 1e-12 * (1.0 + tr.abs()));
            let back = smat(&sx).unwrap();
            proptest::prop_assert!((back - &x).amax() <= 1e-15 * (1.0 + x.amax()));
        }
    }
}
