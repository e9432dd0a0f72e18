//! The matrix expression algebra of the LMI layer: variables ([`Var`]) and affine matrix
//! expressions F(x) = F₀ + Σᵢ xᵢFᵢ ([`MatExpr`]) with sparse coefficient matrices, closed under
//! sums, scaling, transposition, products with constant matrices and block assembly. It knows
//! nothing of cones or of the solver: [`super::assemble`] turns expressions into Clarabel's
//! data.

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::LmiError;
use crate::control::svec::{svec_index, svec_len};

/// The shape of a matrix variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VarKind {
    /// A scalar (a 1×1 matrix).
    Scalar,
    /// A symmetric n×n matrix, n(n+1)/2 scalars.
    Symmetric(usize),
    /// A full m×n matrix, mn scalars.
    Full(usize, usize),
}

/// Handle of a matrix variable of an [`LmiProblem`](super::LmiProblem).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Var {
    pub(super) problem: u64,
    pub(super) offset: usize,
    pub(super) kind: VarKind,
}

impl Var {
    /// (rows, columns) of the variable.
    pub(crate) fn shape(&self) -> (usize, usize) {
        match self.kind {
            VarKind::Scalar => (1, 1),
            VarKind::Symmetric(n) => (n, n),
            VarKind::Full(m, n) => (m, n),
        }
    }

    /// Number of scalar decision variables.
    pub(crate) fn len(&self) -> usize {
        match self.kind {
            VarKind::Scalar => 1,
            VarKind::Symmetric(n) => svec_len(n),
            VarKind::Full(m, n) => m * n,
        }
    }

    /// The variable as an affine expression.
    pub(crate) fn expr(&self) -> MatExpr {
        let (rows, cols) = self.shape();
        let mut e = MatExpr::zeros(rows, cols);
        e.owner = Owner::Problem(self.problem);
        match self.kind {
            VarKind::Scalar => {
                e.terms.insert(self.offset, Coeff::from([((0, 0), 1.0)]));
            }
            VarKind::Symmetric(n) => {
                for j in 0..n {
                    for i in 0..=j {
                        let mut c = Coeff::new();
                        c.insert((j, i), 1.0);
                        c.insert((i, j), 1.0);
                        e.terms.insert(self.offset + svec_index(i, j), c);
                    }
                }
            }
            VarKind::Full(m, n) => {
                for j in 0..n {
                    for i in 0..m {
                        e.terms
                            .insert(self.offset + j * m + i, Coeff::from([((j, i), 1.0)]));
                    }
                }
            }
        }
        e
    }

    pub(super) fn value(&self, x: &[f64]) -> DMatrix<f64> {
        let o = self.offset;
        match self.kind {
            VarKind::Scalar => DMatrix::from_element(1, 1, x[o]),
            VarKind::Symmetric(n) => DMatrix::from_fn(n, n, |i, j| x[o + svec_index(i, j)]),
            VarKind::Full(m, n) => DMatrix::from_fn(m, n, |i, j| x[o + j * m + i]),
        }
    }
}

/// Sparse coefficient matrix, keyed by (column, row) so iteration is column-major.
pub(super) type Coeff = BTreeMap<(usize, usize), f64>;

/// Which problem's variables an expression uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Owner {
    Free,
    Problem(u64),
    Mixed,
}

impl Owner {
    fn join(self, other: Owner) -> Owner {
        match (self, other) {
            (Owner::Free, o) | (o, Owner::Free) => o,
            (Owner::Problem(a), Owner::Problem(b)) if a == b => Owner::Problem(a),
            _ => Owner::Mixed,
        }
    }
}

/// An affine matrix expression F₀ + Σᵢ xᵢFᵢ with sparse Fᵢ.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MatExpr {
    pub(super) constant: DMatrix<f64>,
    pub(super) terms: BTreeMap<usize, Coeff>,
    pub(super) owner: Owner,
}

fn add_to(c: &mut Coeff, key: (usize, usize), v: f64) {
    if v == 0.0 {
        return;
    }
    let e = c.entry(key).or_insert(0.0);
    *e += v;
    if *e == 0.0 {
        c.remove(&key);
    }
}

impl MatExpr {
    /// The constant expression `m`.
    pub(crate) fn constant(m: DMatrix<f64>) -> MatExpr {
        MatExpr {
            constant: m,
            terms: BTreeMap::new(),
            owner: Owner::Free,
        }
    }

    /// The constant scalar `v` (1×1).
    pub(crate) fn scalar_constant(v: f64) -> MatExpr {
        MatExpr::constant(DMatrix::from_element(1, 1, v))
    }

    /// The zero matrix of the given shape.
    pub(crate) fn zeros(rows: usize, cols: usize) -> MatExpr {
        MatExpr::constant(DMatrix::zeros(rows, cols))
    }

    /// The n×n identity.
    pub(crate) fn identity(n: usize) -> MatExpr {
        MatExpr::constant(DMatrix::identity(n, n))
    }

    /// (rows, columns).
    pub(crate) fn shape(&self) -> (usize, usize) {
        self.constant.shape()
    }

    /// Number of rows.
    pub(crate) fn nrows(&self) -> usize {
        self.constant.nrows()
    }

    /// Number of columns.
    pub(crate) fn ncols(&self) -> usize {
        self.constant.ncols()
    }

    /// Number of stored non-zero coefficients Σᵢ nnz(Fᵢ) (a measure of sparsity).
    #[cfg(test)]
    pub(crate) fn nnz(&self) -> usize {
        self.terms.values().map(|c| c.len()).sum()
    }

    fn same_shape(&self, other: &MatExpr, op: &'static str) -> Result<(), LmiError> {
        if self.shape() != other.shape() {
            return Err(LmiError::DimensionMismatch {
                op,
                left: self.shape(),
                right: other.shape(),
            });
        }
        Ok(())
    }

    fn axpy(&self, alpha: f64, other: &MatExpr) -> MatExpr {
        let mut out = self.clone();
        out.constant += &other.constant * alpha;
        for (&k, c) in &other.terms {
            let dst = out.terms.entry(k).or_default();
            for (&key, &v) in c {
                add_to(dst, key, alpha * v);
            }
            if dst.is_empty() {
                out.terms.remove(&k);
            }
        }
        out.owner = self.owner.join(other.owner);
        out
    }

    /// self + other.
    pub(crate) fn add(&self, other: &MatExpr) -> Result<MatExpr, LmiError> {
        self.same_shape(other, "add")?;
        Ok(self.axpy(1.0, other))
    }

    /// self − other.
    pub(crate) fn sub(&self, other: &MatExpr) -> Result<MatExpr, LmiError> {
        self.same_shape(other, "sub")?;
        Ok(self.axpy(-1.0, other))
    }

    /// self + m for a constant matrix m.
    pub(crate) fn add_constant(&self, m: &DMatrix<f64>) -> Result<MatExpr, LmiError> {
        if self.shape() != m.shape() {
            return Err(LmiError::DimensionMismatch {
                op: "add_constant",
                left: self.shape(),
                right: m.shape(),
            });
        }
        let mut out = self.clone();
        out.constant += m;
        Ok(out)
    }

    /// α·self.
    pub(crate) fn scale(&self, alpha: f64) -> MatExpr {
        if alpha == 0.0 {
            let mut z = MatExpr::zeros(self.nrows(), self.ncols());
            z.owner = self.owner;
            return z;
        }
        let mut out = self.clone();
        out.constant *= alpha;
        for c in out.terms.values_mut() {
            for v in c.values_mut() {
                *v *= alpha;
            }
        }
        out
    }

    /// −self.
    pub(crate) fn neg(&self) -> MatExpr {
        self.scale(-1.0)
    }

    /// selfᵀ.
    pub(crate) fn transpose(&self) -> MatExpr {
        MatExpr {
            constant: self.constant.transpose(),
            terms: self
                .terms
                .iter()
                .map(|(&k, c)| (k, c.iter().map(|(&(j, i), &v)| ((i, j), v)).collect()))
                .collect(),
            owner: self.owner,
        }
    }

    /// self + selfᵀ (the "He" operator, e.g. He(A·Q) = AQ + QAᵀ).
    pub(crate) fn plus_transpose(&self) -> Result<MatExpr, LmiError> {
        if self.nrows() != self.ncols() {
            return Err(LmiError::NotSquare {
                op: "plus_transpose",
                shape: self.shape(),
            });
        }
        Ok(self.axpy(1.0, &self.transpose()))
    }

    /// l · self for a constant matrix l.
    pub(crate) fn left_mul(&self, l: &DMatrix<f64>) -> Result<MatExpr, LmiError> {
        if l.ncols() != self.nrows() {
            return Err(LmiError::DimensionMismatch {
                op: "left_mul",
                left: l.shape(),
                right: self.shape(),
            });
        }
        let mut terms = BTreeMap::new();
        for (&k, c) in &self.terms {
            let mut out = Coeff::new();
            for (&(j, r), &v) in c {
                for i in 0..l.nrows() {
                    add_to(&mut out, (j, i), l[(i, r)] * v);
                }
            }
            if !out.is_empty() {
                terms.insert(k, out);
            }
        }
        Ok(MatExpr {
            constant: l * &self.constant,
            terms,
            owner: self.owner,
        })
    }

    /// self · r for a constant matrix r.
    pub(crate) fn right_mul(&self, r: &DMatrix<f64>) -> Result<MatExpr, LmiError> {
        if self.ncols() != r.nrows() {
            return Err(LmiError::DimensionMismatch {
                op: "right_mul",
                left: self.shape(),
                right: r.shape(),
            });
        }
        let mut terms = BTreeMap::new();
        for (&k, c) in &self.terms {
            let mut out = Coeff::new();
            for (&(col, row), &v) in c {
                for j in 0..r.ncols() {
                    add_to(&mut out, (j, row), v * r[(col, j)]);
                }
            }
            if !out.is_empty() {
                terms.insert(k, out);
            }
        }
        Ok(MatExpr {
            constant: &self.constant * r,
            terms,
            owner: self.owner,
        })
    }

    /// s · m for a 1×1 expression s (self) and a constant matrix m, e.g. γ·I.
    pub(crate) fn scalar_times(&self, m: &DMatrix<f64>) -> Result<MatExpr, LmiError> {
        if self.shape() != (1, 1) {
            return Err(LmiError::NotScalar {
                op: "scalar_times",
                shape: self.shape(),
            });
        }
        let mut terms = BTreeMap::new();
        for (&k, c) in &self.terms {
            let s = c.get(&(0, 0)).copied().unwrap_or(0.0);
            let mut out = Coeff::new();
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    add_to(&mut out, (j, i), s * m[(i, j)]);
                }
            }
            if !out.is_empty() {
                terms.insert(k, out);
            }
        }
        Ok(MatExpr {
            constant: m * self.constant[(0, 0)],
            terms,
            owner: self.owner,
        })
    }

    /// Entry (i, j) as a 1×1 expression.
    #[cfg(test)]
    pub(crate) fn entry(&self, i: usize, j: usize) -> Result<MatExpr, LmiError> {
        if i >= self.nrows() || j >= self.ncols() {
            return Err(LmiError::IndexOutOfRange {
                op: "entry",
                row: i,
                col: j,
                shape: self.shape(),
            });
        }
        let mut terms = BTreeMap::new();
        for (&k, c) in &self.terms {
            if let Some(&v) = c.get(&(j, i)) {
                terms.insert(k, Coeff::from([((0, 0), v)]));
            }
        }
        Ok(MatExpr {
            constant: DMatrix::from_element(1, 1, self.constant[(i, j)]),
            terms,
            owner: self.owner,
        })
    }

    /// The trace, a 1×1 expression.
    #[cfg(test)]
    pub(crate) fn trace(&self) -> Result<MatExpr, LmiError> {
        if self.nrows() != self.ncols() {
            return Err(LmiError::NotSquare {
                op: "trace",
                shape: self.shape(),
            });
        }
        let mut terms = BTreeMap::new();
        for (&k, c) in &self.terms {
            let t: f64 = c.iter().filter(|((j, i), _)| i == j).map(|(_, v)| v).sum();
            if t != 0.0 {
                terms.insert(k, Coeff::from([((0, 0), t)]));
            }
        }
        Ok(MatExpr {
            constant: DMatrix::from_element(1, 1, self.constant.trace()),
            terms,
            owner: self.owner,
        })
    }

    /// Block matrix from a grid of blocks; `None` is a zero block whose size is taken from the
    /// other blocks of its block row and block column.
    pub(crate) fn block(grid: &[Vec<Option<MatExpr>>]) -> Result<MatExpr, LmiError> {
        let nbr = grid.len();
        let nbc = grid.first().map_or(0, |r| r.len());
        if grid.iter().any(|r| r.len() != nbc) {
            return Err(LmiError::BlockLayout(
                "block rows have different lengths".into(),
            ));
        }
        let mut heights = vec![None; nbr];
        let mut widths = vec![None; nbc];
        for (bi, row) in grid.iter().enumerate() {
            for (bj, blk) in row.iter().enumerate() {
                let Some(b) = blk else { continue };
                for (slot, v, what) in [
                    (&mut heights[bi], b.nrows(), "rows"),
                    (&mut widths[bj], b.ncols(), "columns"),
                ] {
                    match *slot {
                        None => *slot = Some(v),
                        Some(h) if h == v => {}
                        Some(h) => {
                            return Err(LmiError::BlockLayout(format!(
                                "block ({bi}, {bj}) has {v} {what}, expected {h}"
                            )));
                        }
                    }
                }
            }
        }
        let heights = unwrap_sizes(heights, "block row")?;
        let widths = unwrap_sizes(widths, "block column")?;
        let row_off = offsets(&heights);
        let col_off = offsets(&widths);
        let mut out = MatExpr::zeros(row_off[nbr], col_off[nbc]);
        for (bi, row) in grid.iter().enumerate() {
            for (bj, blk) in row.iter().enumerate() {
                if let Some(b) = blk {
                    out.place(b, row_off[bi], col_off[bj]);
                }
            }
        }
        Ok(out)
    }

    /// Symmetric block matrix from the diagonal and upper blocks of a square grid: the blocks
    /// below the diagonal must be `None` and are filled with the transposes of the blocks
    /// above it; `None` above the diagonal is a zero block.
    pub(crate) fn sym_block(grid: &[Vec<Option<MatExpr>>]) -> Result<MatExpr, LmiError> {
        let n = grid.len();
        if grid.iter().any(|r| r.len() != n) {
            return Err(LmiError::BlockLayout(
                "symmetric block grid must be square".into(),
            ));
        }
        let mut full: Vec<Vec<Option<MatExpr>>> = grid.to_vec();
        for i in 0..n {
            if grid[i][i].is_none() {
                return Err(LmiError::BlockLayout(format!(
                    "diagonal block ({i}, {i}) is missing"
                )));
            }
            for j in 0..i {
                if grid[i][j].is_some() {
                    return Err(LmiError::BlockLayout(format!(
                        "block ({i}, {j}) is below the diagonal; it is completed from ({j}, {i})"
                    )));
                }
                full[i][j] = grid[j][i].as_ref().map(|b| b.transpose());
            }
        }
        MatExpr::block(&full)
    }

    fn place(&mut self, b: &MatExpr, r0: usize, c0: usize) {
        self.constant
            .view_mut((r0, c0), b.shape())
            .copy_from(&b.constant);
        for (&k, c) in &b.terms {
            let dst = self.terms.entry(k).or_default();
            for (&(j, i), &v) in c {
                add_to(dst, (c0 + j, r0 + i), v);
            }
        }
        self.owner = self.owner.join(b.owner);
    }

    /// Largest index of a scalar used, if any.
    pub(super) fn max_var(&self) -> Option<usize> {
        self.terms.keys().next_back().copied()
    }

    /// Value at the decision vector x (indices beyond x count as zero).
    pub(super) fn eval_at(&self, x: &[f64]) -> DMatrix<f64> {
        let mut m = self.constant.clone();
        for (&k, c) in &self.terms {
            let xk = x.get(k).copied().unwrap_or(0.0);
            for (&(j, i), &v) in c {
                m[(i, j)] += xk * v;
            }
        }
        m
    }

    pub(super) fn asymmetry(&self) -> f64 {
        let rel = |m: &DMatrix<f64>| {
            let scale = m.amax();
            if scale == 0.0 {
                0.0
            } else {
                (m - m.transpose()).amax() / scale
            }
        };
        let mut worst = rel(&self.constant);
        for c in self.terms.values() {
            let scale = c.values().fold(0.0f64, |a, v| a.max(v.abs()));
            for (&(j, i), &v) in c {
                let vt = c.get(&(i, j)).copied().unwrap_or(0.0);
                worst = worst.max((v - vt).abs() / scale);
            }
        }
        worst
    }

    pub(super) fn is_finite(&self) -> bool {
        self.constant.iter().all(|v| v.is_finite())
            && self
                .terms
                .values()
                .all(|c| c.values().all(|v| v.is_finite()))
    }
}

fn unwrap_sizes(sizes: Vec<Option<usize>>, what: &str) -> Result<Vec<usize>, LmiError> {
    sizes
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            s.ok_or_else(|| LmiError::BlockLayout(format!("size of {what} {i} is undetermined")))
        })
        .collect()
}

fn offsets(sizes: &[usize]) -> Vec<usize> {
    let mut o = vec![0];
    for s in sizes {
        o.push(o.last().copied().unwrap_or(0) + s);
    }
    o
}

impl From<Var> for MatExpr {
    fn from(v: Var) -> MatExpr {
        v.expr()
    }
}

impl From<&Var> for MatExpr {
    fn from(v: &Var) -> MatExpr {
        v.expr()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::lmi::LmiProblem;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn algebra_matches_dense_arithmetic() {
        let mut p = LmiProblem::new();
        let q = p.symmetric(3);
        let y = p.full(2, 3);
        let g = p.scalar();
        let a = mat(3, 3, &[0.0, 1.0, 0.0, -2.0, -3.0, 1.0, 0.5, 0.0, -1.0]);
        let b = mat(3, 2, &[1.0, 0.0, 0.0, 2.0, -1.0, 1.0]);
        let e = q
            .expr()
            .left_mul(&a)
            .unwrap()
            .plus_transpose()
            .unwrap()
            .add(&y.expr().left_mul(&b).unwrap().plus_transpose().unwrap())
            .unwrap()
            .sub(&g.expr().scalar_times(&DMatrix::identity(3, 3)).unwrap())
            .unwrap();
        let x: Vec<f64> = (0..p.num_scalars())
            .map(|k| (k as f64 * 0.37).sin())
            .collect();
        let qv = q.value(&x);
        let yv = y.value(&x);
        let gv = g.value(&x)[(0, 0)];
        let dense = &a * &qv + &qv * a.transpose() + &b * &yv + yv.transpose() * b.transpose()
            - DMatrix::identity(3, 3) * gv;
        assert!((e.eval_at(&x) - &dense).amax() < 1e-13);
        assert!(e.asymmetry() < 1e-15);
        // Right multiplication, transpose, entry and trace.
        let r = mat(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let f = y
            .expr()
            .transpose()
            .right_mul(&mat(2, 2, &[1.0, -1.0, 0.5, 2.0]))
            .unwrap();
        assert!(
            (f.eval_at(&x) - yv.transpose() * mat(2, 2, &[1.0, -1.0, 0.5, 2.0])).amax() < 1e-14
        );
        let h = q.expr().right_mul(&r).unwrap();
        assert!((h.eval_at(&x) - &qv * &r).amax() < 1e-14);
        assert!((e.trace().unwrap().eval_at(&x)[(0, 0)] - dense.trace()).abs() < 1e-13);
        assert!((e.entry(2, 1).unwrap().eval_at(&x)[(0, 0)] - dense[(2, 1)]).abs() < 1e-13);
    }

    #[test]
    fn symmetric_block_completion() {
        let mut p = LmiProblem::new();
        let q = p.symmetric(2);
        let y = p.full(1, 2);
        let e = MatExpr::sym_block(&[
            vec![Some(q.expr()), Some(y.expr().transpose()), None],
            vec![
                None,
                Some(MatExpr::identity(1).neg()),
                Some(MatExpr::scalar_constant(3.0)),
            ],
            vec![None, None, Some(MatExpr::identity(1))],
        ])
        .unwrap();
        assert_eq!(e.shape(), (4, 4));
        let x: Vec<f64> = (0..p.num_scalars()).map(|k| k as f64 + 1.0).collect();
        let v = e.eval_at(&x);
        assert_eq!(v, v.transpose());
        assert_eq!(v.view((2, 0), (1, 2)), y.value(&x));
        assert_eq!(v[(3, 2)], 3.0);
        assert_eq!(v[(3, 0)], 0.0);
    }
}
