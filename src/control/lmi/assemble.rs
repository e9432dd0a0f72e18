//! Assembly and solve: an [`LmiProblem`] collects variables, constraints (LMIs, elementwise
//! inequalities and equalities) and a linear objective on [`MatExpr`]s, assembles Clarabel's
//! conic data (b = svec(F₀), column i of A = −svec(Fᵢ), in sparse CSC form) and solves it,
//! turning every status other than `Solved` into an [`LmiError`].

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use nalgebra::DMatrix;

use super::expr::{MatExpr, Owner, Var, VarKind};
use super::{LmiError, SolverStatus};
use crate::control::svec::{svec_index, svec_len, svec_weight};

static NEXT_PROBLEM_ID: AtomicU64 = AtomicU64::new(1);

/// Sign requirement of an LMI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Definiteness {
    /// F ⪰ 0.
    PositiveSemidefinite,
    /// F ≻ 0, imposed as F − εI ⪰ 0.
    PositiveDefinite,
    /// F ⪯ 0.
    NegativeSemidefinite,
    /// F ≺ 0, imposed as −F − εI ⪰ 0.
    #[cfg(test)]
    NegativeDefinite,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ConeKind {
    Psd,
    Nonneg,
    Zero,
}

#[derive(Debug, Clone)]
struct Constraint {
    kind: ConeKind,
    /// In the form g(x) ∈ cone (after sign flips and margins).
    expr: MatExpr,
}

/// Clarabel settings of an LMI solve (the designs' `solver` option).
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    /// Print Clarabel's iteration log.
    pub verbose: bool,
    /// Iteration limit.
    pub max_iter: u32,
    /// Time limit in seconds.
    pub time_limit: f64,
    /// Absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Feasibility tolerance.
    pub tol_feas: f64,
    /// Accept Clarabel's `AlmostSolved` (a solution to reduced accuracy) instead of returning
    /// an error; the design's `status` (e.g.
    /// [`StateFeedbackDesign::status`](crate::control::StateFeedbackDesign::status)) tells
    /// which. For problems whose optimum is not attained, where the caller verifies the result
    /// independently.
    pub accept_almost_solved: bool,
    /// Threads of the sparse LDLᵀ factorization (faer; 0: all cores). One thread, the
    /// default, makes the results bit-for-bit reproducible (parallel reductions change the
    /// rounding) and is not slower on small machines.
    pub threads: u32,
    /// Let Clarabel split sparse PSD cones into cliques (chordal decomposition). Off by
    /// default: the H∞ LMIs are block matrices with a few structural zeros, tight (singular)
    /// at the optimum, and the decomposed problem is ill-conditioned there: on the synthesis
    /// corpus it ends a state-feedback LMI `Solved` 10 % above the optimum and output-feedback
    /// LMIs of full cars in `NumericalError`, which solve to the Riccati optimum without it.
    pub chordal_decomposition: bool,
    /// The constant of Clarabel's static regularization of its KKT system (its default,
    /// 1e-8). Several nearly equal LMI blocks (the vertices of a robust design whose plants
    /// differ a little) can make the first factorization fail (`NumericalError` after one
    /// iteration) at the default; a decade more lets it through.
    pub static_regularization: f64,
    /// Clarabel's iterative refinement of each KKT solve (its default, on). A third of an
    /// iteration's time on the paper's Theorem 2 (the residuals' products with the KKT
    /// matrix, whose PSD blocks are dense); needed where the path runs into a singular
    /// optimum (without it, Theorem 2's minimizing solve takes about three times the iterations),
    /// not at a level that leaves slack (`control/paper.rs`, "Solver settings").
    pub iterative_refinement: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            verbose: false,
            max_iter: 200,
            time_limit: f64::INFINITY,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            accept_almost_solved: false,
            threads: 1,
            chordal_decomposition: false,
            static_regularization: 1e-8,
            iterative_refinement: true,
        }
    }
}

impl SolveOptions {
    /// Clarabel's settings for these options (Clarabel's defaults for the rest).
    fn clarabel_settings(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: self.verbose,
            max_iter: self.max_iter,
            time_limit: self.time_limit,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            max_threads: self.threads,
            chordal_decomposition_enable: self.chordal_decomposition,
            static_regularization_constant: self.static_regularization,
            iterative_refinement_enable: self.iterative_refinement,
            ..DefaultSettings::default()
        }
    }
}

/// Size of the conic problem handed to Clarabel (all zero for a design without one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ProblemSize {
    /// Scalar decision variables (columns of A).
    pub variables: usize,
    /// Cone rows (rows of A).
    pub rows: usize,
    /// Stored non-zeros of A.
    pub nnz: usize,
    /// Number of PSD cones.
    pub psd_cones: usize,
}

/// A solved LMI problem.
#[derive(Debug, Clone)]
pub(crate) struct LmiSolution {
    problem: u64,
    x: Vec<f64>,
    /// Optimal objective cᵀx + c₀ (0 for a feasibility problem); the designs read their
    /// variables instead, the tests check the solver by it.
    #[cfg(test)]
    pub objective: f64,
    /// Clarabel's status: `Solved`, or `AlmostSolved` if
    /// [`SolveOptions::accept_almost_solved`] allowed it.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time in seconds.
    pub solve_time: f64,
    /// Size of the conic problem.
    pub size: ProblemSize,
}

impl LmiSolution {
    /// Value of a variable.
    pub(crate) fn value(&self, v: &Var) -> Result<DMatrix<f64>, LmiError> {
        // A variable added to the problem after the solve is not in this solution either.
        if v.problem != self.problem || v.offset + v.len() > self.x.len() {
            return Err(LmiError::ForeignExpression("value"));
        }
        Ok(v.value(&self.x))
    }

    /// Value of a scalar variable (entry (0, 0) of any variable).
    pub(crate) fn scalar(&self, v: &Var) -> Result<f64, LmiError> {
        let m = self.value(v)?;
        if m.shape() != (1, 1) {
            return Err(LmiError::NotScalar {
                op: "scalar",
                shape: m.shape(),
            });
        }
        Ok(m[(0, 0)])
    }

    /// Value of an expression at the solution.
    pub(crate) fn eval(&self, e: &MatExpr) -> Result<DMatrix<f64>, LmiError> {
        match e.owner {
            Owner::Free => {}
            Owner::Problem(p) if p == self.problem => {}
            _ => return Err(LmiError::ForeignExpression("eval")),
        }
        if e.max_var().is_some_and(|k| k >= self.x.len()) {
            return Err(LmiError::ForeignExpression("eval"));
        }
        Ok(e.eval_at(&self.x))
    }
}

/// Clarabel's data: min qᵀx s.t. Ax + s = b, s ∈ cones.
struct ConicData {
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    size: ProblemSize,
}

/// Relative size below which an entry of a constraint's data is rounding error, not data:
/// a few hundred units of rounding of the largest entry beside it.
const ROUNDING_DUST: f64 = 256.0 * f64::EPSILON;

/// Sets to zero the entries of one constraint's constant part F₀, or of one variable's
/// coefficients Fᵢ in it, that are below [`ROUNDING_DUST`] relative to the largest of them.
/// Products with orthonormal bases (the projections of the elimination forms) leave entries
/// of 10⁻³⁰ where the exact value is zero; Clarabel's equilibration then scales such a row by
/// up to 10⁴ and its first iteration fails with `NumericalError`. Dropping them perturbs the
/// data by less than the rounding that made them.
fn drop_rounding_dust(values: &mut [f64]) {
    let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for v in values.iter_mut() {
        if v.abs() <= ROUNDING_DUST * largest {
            *v = 0.0;
        }
    }
}

/// An LMI problem: variables, constraints, linear objective.
#[derive(Debug, Clone)]
pub(crate) struct LmiProblem {
    id: u64,
    nvars: usize,
    constraints: Vec<Constraint>,
    objective: Option<MatExpr>,
    margin: f64,
}

impl Default for LmiProblem {
    fn default() -> Self {
        LmiProblem::new()
    }
}

impl LmiProblem {
    /// Default strictness margin ε for ≻ and ≺.
    pub(crate) const DEFAULT_MARGIN: f64 = 1e-7;

    /// An empty problem.
    pub(crate) fn new() -> LmiProblem {
        LmiProblem {
            id: NEXT_PROBLEM_ID.fetch_add(1, Ordering::Relaxed),
            nvars: 0,
            constraints: Vec::new(),
            objective: None,
            margin: LmiProblem::DEFAULT_MARGIN,
        }
    }

    fn new_var(&mut self, kind: VarKind) -> Var {
        let v = Var {
            problem: self.id,
            offset: self.nvars,
            kind,
        };
        self.nvars += v.len();
        v
    }

    /// A new scalar variable.
    pub(crate) fn scalar(&mut self) -> Var {
        self.new_var(VarKind::Scalar)
    }

    /// A new symmetric n×n matrix variable.
    pub(crate) fn symmetric(&mut self, n: usize) -> Var {
        self.new_var(VarKind::Symmetric(n))
    }

    /// A new full m×n matrix variable.
    pub(crate) fn full(&mut self, m: usize, n: usize) -> Var {
        self.new_var(VarKind::Full(m, n))
    }

    /// Number of scalar decision variables.
    #[cfg(test)]
    pub(crate) fn num_scalars(&self) -> usize {
        self.nvars
    }

    /// Set the strictness margin ε ≥ 0.
    pub(crate) fn set_strict_margin(&mut self, eps: f64) -> Result<(), LmiError> {
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(LmiError::InvalidParameter(format!(
                "strict margin must be finite and ≥ 0, got {eps}"
            )));
        }
        self.margin = eps;
        Ok(())
    }

    fn check_owner(&self, e: &MatExpr, op: &'static str) -> Result<(), LmiError> {
        match e.owner {
            Owner::Free => Ok(()),
            Owner::Problem(p) if p == self.id => Ok(()),
            _ => Err(LmiError::ForeignExpression(op)),
        }?;
        if e.max_var().is_some_and(|k| k >= self.nvars) {
            return Err(LmiError::ForeignExpression(op));
        }
        Ok(())
    }

    /// Add the LMI `f` ⪰ 0, ≻ 0, ⪯ 0 or ≺ 0. `f` must be square and symmetric (relative
    /// asymmetry ≤ 1e-9). Returns the constraint's index.
    pub(crate) fn add_lmi(&mut self, f: &MatExpr, sign: Definiteness) -> Result<usize, LmiError> {
        self.check_owner(f, "add_lmi")?;
        let n = f.nrows();
        if n != f.ncols() {
            return Err(LmiError::NotSquare {
                op: "add_lmi",
                shape: f.shape(),
            });
        }
        let index = self.constraints.len();
        let asym = f.asymmetry();
        if asym > 1e-9 {
            return Err(LmiError::NotSymmetric {
                constraint: index,
                asymmetry: asym,
            });
        }
        let eye = DMatrix::<f64>::identity(n, n) * self.margin;
        let g = match sign {
            Definiteness::PositiveSemidefinite => f.clone(),
            Definiteness::PositiveDefinite => f.add_constant(&-eye)?,
            Definiteness::NegativeSemidefinite => f.neg(),
            #[cfg(test)]
            Definiteness::NegativeDefinite => f.neg().add_constant(&-eye)?,
        };
        let kind = if n == 1 {
            ConeKind::Nonneg
        } else {
            ConeKind::Psd
        };
        self.constraints.push(Constraint { kind, expr: g });
        Ok(index)
    }

    /// Add `f` ⪰ 0.
    pub(crate) fn psd(&mut self, f: &MatExpr) -> Result<usize, LmiError> {
        self.add_lmi(f, Definiteness::PositiveSemidefinite)
    }

    /// Add `f` ≻ 0 (as `f` ⪰ εI).
    pub(crate) fn pd(&mut self, f: &MatExpr) -> Result<usize, LmiError> {
        self.add_lmi(f, Definiteness::PositiveDefinite)
    }

    /// Add `f` ⪯ 0.
    pub(crate) fn nsd(&mut self, f: &MatExpr) -> Result<usize, LmiError> {
        self.add_lmi(f, Definiteness::NegativeSemidefinite)
    }

    /// Add `f` ≺ 0 (as `f` ⪯ −εI).
    #[cfg(test)]
    pub(crate) fn nd(&mut self, f: &MatExpr) -> Result<usize, LmiError> {
        self.add_lmi(f, Definiteness::NegativeDefinite)
    }

    /// Add `f` ≥ 0 elementwise (any shape; a scalar bound when `f` is 1×1).
    pub(crate) fn nonneg(&mut self, f: &MatExpr) -> Result<usize, LmiError> {
        self.check_owner(f, "nonneg")?;
        self.constraints.push(Constraint {
            kind: ConeKind::Nonneg,
            expr: f.clone(),
        });
        Ok(self.constraints.len() - 1)
    }

    /// Add `f` = 0 elementwise.
    pub(crate) fn zero(&mut self, f: &MatExpr) -> Result<usize, LmiError> {
        self.check_owner(f, "zero")?;
        self.constraints.push(Constraint {
            kind: ConeKind::Zero,
            expr: f.clone(),
        });
        Ok(self.constraints.len() - 1)
    }

    /// Minimize the 1×1 expression `f` (replaces an earlier objective). Without an
    /// objective the problem is a feasibility problem.
    pub(crate) fn minimize(&mut self, f: &MatExpr) -> Result<(), LmiError> {
        self.check_owner(f, "minimize")?;
        if f.shape() != (1, 1) {
            return Err(LmiError::NotScalar {
                op: "minimize",
                shape: f.shape(),
            });
        }
        self.objective = Some(f.clone());
        Ok(())
    }

    /// Assemble the conic data (q, A, b, cones) for Clarabel.
    fn assemble(&self) -> ConicData {
        let n = self.nvars;
        let mut q = vec![0.0; n];
        if let Some(obj) = &self.objective {
            for (&k, c) in &obj.terms {
                q[k] = c.get(&(0, 0)).copied().unwrap_or(0.0);
            }
        }
        // Triplets of A, one list per column; b; cones.
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let mut psd_cones = 0;
        for con in &self.constraints {
            let e = &con.expr;
            if e.nrows() == 0 || e.ncols() == 0 {
                continue;
            }
            let row0 = b.len();
            match con.kind {
                ConeKind::Psd => {
                    let m = e.nrows();
                    let mut f0 = vec![0.0; svec_len(m)];
                    for j in 0..m {
                        for i in 0..=j {
                            f0[svec_index(i, j)] =
                                svec_weight(i, j) * 0.5 * (e.constant[(i, j)] + e.constant[(j, i)]);
                        }
                    }
                    drop_rounding_dust(&mut f0);
                    b.extend(f0);
                    for (&k, c) in &e.terms {
                        // svec of the symmetric part of Fₖ, accumulated by index.
                        let mut entries: BTreeMap<usize, f64> = BTreeMap::new();
                        for (&(j, i), &v) in c {
                            let half = if i == j { 1.0 } else { 0.5 };
                            *entries.entry(svec_index(i, j)).or_insert(0.0) +=
                                half * svec_weight(i, j) * v;
                        }
                        let (rows, mut values): (Vec<usize>, Vec<f64>) =
                            entries.into_iter().unzip();
                        drop_rounding_dust(&mut values);
                        cols[k].extend(
                            rows.into_iter()
                                .zip(values)
                                .filter(|(_, v)| *v != 0.0)
                                .map(|(r, v)| (row0 + r, -v)),
                        );
                    }
                    cones.push(SupportedConeT::PSDTriangleConeT(m));
                    psd_cones += 1;
                }
                ConeKind::Nonneg | ConeKind::Zero => {
                    let (rows, ncols) = e.shape();
                    b.extend(e.constant.iter().copied()); // column-major
                    for (&k, c) in &e.terms {
                        let (places, mut values): (Vec<(usize, usize)>, Vec<f64>) =
                            c.iter().map(|(&place, &v)| (place, v)).unzip();
                        drop_rounding_dust(&mut values);
                        cols[k].extend(
                            places
                                .into_iter()
                                .zip(values)
                                .filter(|(_, v)| *v != 0.0)
                                .map(|((j, i), v)| (row0 + j * rows + i, -v)),
                        );
                    }
                    let len = rows * ncols;
                    if len > 0 {
                        cones.push(if con.kind == ConeKind::Nonneg {
                            SupportedConeT::NonnegativeConeT(len)
                        } else {
                            SupportedConeT::ZeroConeT(len)
                        });
                    }
                }
            }
        }
        let m = b.len();
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for mut col in cols {
            col.sort_by_key(|&(r, _)| r);
            for (r, v) in col {
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        let nnz = rowval.len();
        let a = CscMatrix::new(m, n, colptr, rowval, nzval);
        ConicData {
            q,
            a,
            b,
            cones,
            size: ProblemSize {
                variables: n,
                rows: m,
                nnz,
                psd_cones,
            },
        }
    }

    /// Size of the conic problem that [`LmiProblem::solve`] would hand to Clarabel.
    #[cfg(test)]
    pub(crate) fn size(&self) -> ProblemSize {
        self.assemble().size
    }

    /// Problems Clarabel cannot take (it panics on them): no decision variables, or no
    /// constraint rows. Without constraints any non-zero cost is unbounded and x = 0 is
    /// optimal otherwise; without variables the constant constraints are checked directly.
    fn solve_degenerate(&self, q: &[f64], size: ProblemSize) -> Result<LmiSolution, LmiError> {
        let x = vec![0.0; self.nvars];
        if self.nvars > 0 && q.iter().any(|&v| v != 0.0) {
            return Err(LmiError::Unbounded {
                status: SolverStatus::DualInfeasible,
            });
        }
        for con in &self.constraints {
            let v = con.expr.eval_at(&x);
            if v.is_empty() {
                continue;
            }
            let tol = 1e-9 * v.amax().max(1.0);
            let ok = match con.kind {
                ConeKind::Psd => crate::linalg::sym_eig_range(&v).is_some_and(|(lo, _)| lo >= -tol),
                ConeKind::Nonneg => v.iter().all(|&e| e >= -tol),
                ConeKind::Zero => v.iter().all(|&e| e.abs() <= tol),
            };
            if !ok {
                return Err(LmiError::Infeasible {
                    status: SolverStatus::PrimalInfeasible,
                });
            }
        }
        Ok(LmiSolution {
            problem: self.id,
            x,
            #[cfg(test)]
            objective: self.objective.as_ref().map_or(0.0, |o| o.constant[(0, 0)]),
            status: SolverStatus::Solved,
            iterations: 0,
            solve_time: 0.0,
            size,
        })
    }

    /// Solve with Clarabel. Any status other than `Solved` is an error.
    pub(crate) fn solve(&self, opts: &SolveOptions) -> Result<LmiSolution, LmiError> {
        crate::openblas::load().map_err(LmiError::Blas)?;
        if self.constraints.iter().any(|c| !c.expr.is_finite())
            || self.objective.as_ref().is_some_and(|o| !o.is_finite())
        {
            return Err(LmiError::NonFinite);
        }
        let ConicData {
            q,
            a,
            b,
            cones,
            size,
        } = self.assemble();
        let n = self.nvars;
        if n == 0 || b.is_empty() {
            return self.solve_degenerate(&q, size);
        }
        let p = CscMatrix::zeros((n, n));
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, opts.clarabel_settings())
            .map_err(|e| LmiError::Setup(e.to_string()))?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved => {}
            SolverStatus::AlmostSolved if opts.accept_almost_solved => {}
            s @ (SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible) => {
                return Err(LmiError::Infeasible { status: s });
            }
            s @ (SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible) => {
                return Err(LmiError::Unbounded { status: s });
            }
            s => {
                return Err(LmiError::SolverFailed {
                    status: s,
                    iterations: sol.iterations,
                });
            }
        }
        Ok(LmiSolution {
            problem: self.id,
            x: sol.x.clone(),
            #[cfg(test)]
            objective: q.iter().zip(&sol.x).map(|(a, b)| a * b).sum::<f64>()
                + self.objective.as_ref().map_or(0.0, |o| o.constant[(0, 0)]),
            status: sol.status,
            iterations: sol.iterations,
            solve_time: sol.solve_time,
            size,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    fn min_eig(m: &DMatrix<f64>) -> f64 {
        crate::linalg::sym_eig_range(m).unwrap().0
    }

    fn max_eig(m: &DMatrix<f64>) -> f64 {
        crate::linalg::sym_eig_range(m).unwrap().1
    }

    #[test]
    fn bad_models_are_errors() {
        let mut p = LmiProblem::new();
        let q = p.symmetric(2);
        let y = p.full(2, 3);
        assert!(matches!(
            q.expr().add(&y.expr()),
            Err(LmiError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            q.expr().left_mul(&DMatrix::zeros(2, 3)),
            Err(LmiError::DimensionMismatch { .. })
        ));
        assert!(matches!(p.psd(&y.expr()), Err(LmiError::NotSquare { .. })));
        let nonsym = q
            .expr()
            .left_mul(&mat(2, 2, &[1.0, 2.0, 0.0, 1.0]))
            .unwrap();
        assert!(matches!(p.psd(&nonsym), Err(LmiError::NotSymmetric { .. })));
        assert!(matches!(
            p.minimize(&q.expr()),
            Err(LmiError::NotScalar { .. })
        ));
        assert!(matches!(
            MatExpr::sym_block(&[
                vec![Some(q.expr()), None],
                vec![Some(q.expr()), Some(q.expr())]
            ]),
            Err(LmiError::BlockLayout(_))
        ));
        assert!(matches!(
            MatExpr::block(&[vec![Some(q.expr()), None], vec![None, None]]),
            Err(LmiError::BlockLayout(_))
        ));
        let mut other = LmiProblem::new();
        let z = other.symmetric(2);
        assert!(matches!(
            p.psd(&z.expr()),
            Err(LmiError::ForeignExpression(_))
        ));
        assert!(matches!(
            p.psd(&z.expr().add(&q.expr()).unwrap()),
            Err(LmiError::ForeignExpression(_))
        ));
        assert!(p.set_strict_margin(f64::NAN).is_err());
        p.psd(&MatExpr::constant(mat(2, 2, &[f64::NAN, 0.0, 0.0, 1.0])))
            .unwrap();
        assert_eq!(
            p.solve(&SolveOptions::default()).unwrap_err(),
            LmiError::NonFinite
        );
    }

    #[test]
    fn scalar_bounds_and_equalities() {
        // min x + 2y s.t. x ≥ 1, y ≥ −1, x − y = 3: with x = y + 3 the objective is 3y + 3,
        // minimal at y = −1, x = 2 (value 0).
        let mut p = LmiProblem::new();
        let x = p.scalar();
        let y = p.scalar();
        p.nonneg(&x.expr().add(&MatExpr::scalar_constant(-1.0)).unwrap())
            .unwrap();
        p.nonneg(&y.expr().add(&MatExpr::scalar_constant(1.0)).unwrap())
            .unwrap();
        p.zero(
            &x.expr()
                .sub(&y.expr())
                .unwrap()
                .add(&MatExpr::scalar_constant(-3.0))
                .unwrap(),
        )
        .unwrap();
        p.minimize(&x.expr().add(&y.expr().scale(2.0)).unwrap())
            .unwrap();
        let s = p.solve(&SolveOptions::default()).unwrap();
        assert!((s.scalar(&x).unwrap() - 2.0).abs() < 1e-7);
        assert!((s.scalar(&y).unwrap() + 1.0).abs() < 1e-7);
        assert!((s.objective - 0.0).abs() < 1e-7);
    }

    /// Entries at the rounding level of their neighbours are not handed to the solver.
    #[test]
    fn rounding_dust_is_dropped() {
        let mut p = LmiProblem::new();
        let t = p.scalar();
        let coefficients = mat(2, 2, &[1.0, 1e-30, 1e-30, 2.0]);
        let constant = mat(2, 2, &[3.0, -4e-29, -4e-29, 1e-3]);
        p.psd(
            &t.expr()
                .scalar_times(&coefficients)
                .unwrap()
                .add_constant(&constant)
                .unwrap(),
        )
        .unwrap();
        let data = p.assemble();
        assert_eq!(data.size.nnz, 2);
        assert_eq!(data.b.iter().filter(|v| **v != 0.0).count(), 2);
    }

    #[test]
    fn unbounded_is_an_error() {
        let mut p = LmiProblem::new();
        let x = p.scalar();
        p.nonneg(&x.expr().neg()).unwrap(); // x ≤ 0
        p.minimize(&x.expr()).unwrap();
        assert!(matches!(
            p.solve(&SolveOptions::default()),
            Err(LmiError::Unbounded { .. })
        ));
    }

    #[test]
    fn iteration_limit_is_an_error() {
        let mut p = LmiProblem::new();
        let t = p.scalar();
        let m = mat(2, 2, &[1.0, 2.0, 2.0, -1.0]);
        p.psd(
            &t.expr()
                .scalar_times(&DMatrix::identity(2, 2))
                .unwrap()
                .add_constant(&-m)
                .unwrap(),
        )
        .unwrap();
        p.minimize(&t.expr()).unwrap();
        let opts = SolveOptions {
            max_iter: 1,
            ..SolveOptions::default()
        };
        assert!(matches!(
            p.solve(&opts),
            Err(LmiError::SolverFailed {
                status: SolverStatus::MaxIterations,
                ..
            })
        ));
    }

    /// Every option reaches Clarabel's settings; without iterative refinement a small LMI
    /// still solves to the same optimum.
    #[test]
    fn options_reach_clarabel() {
        let opts = SolveOptions {
            max_iter: 7,
            time_limit: 3.0,
            tol_gap_abs: 1e-5,
            tol_gap_rel: 2e-5,
            tol_feas: 3e-5,
            threads: 2,
            chordal_decomposition: true,
            static_regularization: 4e-8,
            iterative_refinement: false,
            ..SolveOptions::default()
        };
        let s = opts.clarabel_settings();
        assert_eq!((s.max_iter, s.time_limit, s.max_threads), (7, 3.0, 2));
        assert_eq!(
            (s.tol_gap_abs, s.tol_gap_rel, s.tol_feas),
            (1e-5, 2e-5, 3e-5)
        );
        assert!(s.chordal_decomposition_enable);
        assert_eq!(s.static_regularization_constant, 4e-8);
        assert!(!s.iterative_refinement_enable);
        assert!(
            SolveOptions::default()
                .clarabel_settings()
                .iterative_refinement_enable
        );

        // λ_max of a symmetric matrix, with and without refinement.
        let m = mat(3, 3, &[2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 4.0]);
        let exact = max_eig(&m);
        for iterative_refinement in [true, false] {
            let mut p = LmiProblem::new();
            let t = p.scalar();
            p.psd(
                &t.expr()
                    .scalar_times(&DMatrix::identity(3, 3))
                    .unwrap()
                    .add_constant(&-&m)
                    .unwrap(),
            )
            .unwrap();
            p.minimize(&t.expr()).unwrap();
            let opts = SolveOptions {
                iterative_refinement,
                ..SolveOptions::default()
            };
            let sol = p.solve(&opts).unwrap();
            assert!(
                (sol.objective - exact).abs() < 1e-6 * exact,
                "{}",
                sol.objective
            );
        }
    }

    /// min t s.t. t·I − M ⪰ 0 gives λ_max(M).
    #[test]
    fn largest_eigenvalue() {
        let m = mat(
            4,
            4,
            &[
                4.0, 1.0, -2.0, 0.5, //
                1.0, 2.0, 0.0, 1.0, //
                -2.0, 0.0, 3.0, -1.5, //
                0.5, 1.0, -1.5, -1.0,
            ],
        );
        let mut p = LmiProblem::new();
        let t = p.scalar();
        let f = t
            .expr()
            .scalar_times(&DMatrix::identity(4, 4))
            .unwrap()
            .add_constant(&-&m)
            .unwrap();
        p.psd(&f).unwrap();
        p.minimize(&t.expr()).unwrap();
        let s = p.solve(&SolveOptions::default()).unwrap();
        let exact = max_eig(&m);
        assert!(
            (s.objective - exact).abs() < 1e-6 * exact.abs(),
            "{} vs {exact}",
            s.objective
        );
        assert!(s.iterations > 0);
        assert!(s.solve_time >= 0.0);
        assert_eq!(s.size.psd_cones, 1);
    }

    fn lyapunov_problem(a: &DMatrix<f64>) -> (LmiProblem, Var, MatExpr) {
        let n = a.nrows();
        let mut p = LmiProblem::new();
        let pv = p.symmetric(n);
        let lyap = pv
            .expr()
            .left_mul(&a.transpose())
            .unwrap()
            .plus_transpose()
            .unwrap();
        p.pd(&pv.expr()).unwrap();
        p.nd(&lyap).unwrap();
        // Normalisation P ⪯ I keeps the feasible set bounded.
        p.psd(&MatExpr::identity(n).sub(&pv.expr()).unwrap())
            .unwrap();
        (p, pv, lyap)
    }

    #[test]
    fn lyapunov_feasible_for_stable_matrix() {
        let a = mat(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 1.0, 0.0, 0.0, -0.5]);
        let (p, pv, lyap) = lyapunov_problem(&a);
        let s = p.solve(&SolveOptions::default()).unwrap();
        let pm = s.value(&pv).unwrap();
        assert!(min_eig(&pm) > 0.0);
        let l = s.eval(&lyap).unwrap();
        assert!((&l - (a.transpose() * &pm + &pm * &a)).amax() < 1e-12);
        assert!(max_eig(&l) < 0.0);
    }

    #[test]
    fn lyapunov_infeasible_for_unstable_matrix() {
        let a = mat(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 1.0, 0.0, 0.0, 0.3]);
        let (p, _, _) = lyapunov_problem(&a);
        // Clarabel proves infeasibility with most BLAS kernels; with some (OpenBLAS's
        // Prescott, Sandybridge) it stops without a certificate. Either way no solution.
        let result = p.solve(&SolveOptions::default());
        assert!(
            matches!(
                result,
                Err(LmiError::Infeasible { .. } | LmiError::SolverFailed { .. })
            ),
            "{result:?}"
        );
    }

    #[test]
    fn the_problem_stays_sparse() {
        // He(AᵀP) for a tridiagonal A: each coefficient matrix has O(1) non-zeros.
        let n = 12;
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                -2.0
            } else if i.abs_diff(j) == 1 {
                1.0
            } else {
                0.0
            }
        });
        let (p, _, lyap) = lyapunov_problem(&a);
        let per_term = lyap.nnz() as f64 / svec_len(n) as f64;
        assert!(per_term < 9.0, "{per_term}");
        let size = p.size();
        assert_eq!(size.variables, svec_len(n));
        assert!(size.nnz < 12 * size.variables, "{size:?}");
    }

    /// Bounded-real lemma: ‖G‖∞ < γ iff ∃P ≻ 0 with
    /// [[AᵀP + PA, PB, Cᵀ], [BᵀP, −γI, Dᵀ], [C, D, −γI]] ≺ 0. Minimizing γ gives ‖G‖∞,
    /// which is compared with the Hamiltonian algorithm of `hinf_norm`.
    fn brl_norm(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        d: &DMatrix<f64>,
    ) -> (f64, LmiSolution) {
        let (n, m, pdim) = (a.nrows(), b.ncols(), c.nrows());
        let mut p = LmiProblem::new();
        let pv = p.symmetric(n);
        let g = p.scalar();
        let m11 = pv
            .expr()
            .left_mul(&a.transpose())
            .unwrap()
            .plus_transpose()
            .unwrap();
        let m12 = pv.expr().right_mul(b).unwrap();
        let brl = MatExpr::sym_block(&[
            vec![Some(m11), Some(m12), Some(MatExpr::constant(c.transpose()))],
            vec![
                None,
                Some(g.expr().scalar_times(&-DMatrix::identity(m, m)).unwrap()),
                Some(MatExpr::constant(d.transpose())),
            ],
            vec![
                None,
                None,
                Some(
                    g.expr()
                        .scalar_times(&-DMatrix::identity(pdim, pdim))
                        .unwrap(),
                ),
            ],
        ])
        .unwrap();
        p.pd(&pv.expr()).unwrap();
        p.nd(&brl).unwrap();
        p.minimize(&g.expr()).unwrap();
        let s = p.solve(&SolveOptions::default()).unwrap();
        (s.scalar(&g).unwrap(), s)
    }

    #[test]
    fn bounded_real_lemma_matches_hamiltonian_norm() {
        use crate::control::hinf_norm::hinf_norm;
        use crate::control::system::StateSpace;
        let (zeta, wn) = (0.05, 3.0);
        let a = mat(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
        let b = mat(2, 1, &[0.0, wn * wn]);
        let c = mat(1, 2, &[1.0, 0.0]);
        let d = mat(1, 1, &[0.0]);
        let (gamma, s) = brl_norm(&a, &b, &c, &d);
        let exact = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        assert!((gamma - exact).abs() < 1e-5 * exact, "{gamma} vs {exact}");
        assert!(s.iterations < 100);

        // A MIMO system with feedthrough.
        let a = mat(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 1.0, 0.5, 0.0, -3.0]);
        let b = mat(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, -1.0]);
        let c = mat(2, 3, &[1.0, 0.0, 1.0, 0.0, -1.0, 2.0]);
        let d = mat(2, 2, &[0.1, 0.0, 0.2, -0.3]);
        let (gamma, _) = brl_norm(&a, &b, &c, &d);
        let h = hinf_norm(&StateSpace::new(a, b, c, d).unwrap()).unwrap();
        assert!((gamma - h.value).abs() < 1e-5 * h.value, "{gamma} vs {h:?}");
    }

    #[test]
    fn degenerate_problems() {
        // No variables at all: a constant LMI is either satisfied or infeasible.
        let mut p = LmiProblem::new();
        p.psd(&MatExpr::identity(2)).unwrap();
        let s = p.solve(&SolveOptions::default()).unwrap();
        assert_eq!(s.objective, 0.0);
        let mut p = LmiProblem::new();
        p.psd(&MatExpr::identity(2).neg()).unwrap();
        assert!(p.solve(&SolveOptions::default()).is_err());
        // An empty problem, and a variable that appears nowhere.
        assert!(LmiProblem::new().solve(&SolveOptions::default()).is_ok());
        let mut p = LmiProblem::new();
        let unused = p.symmetric(2);
        let s = p.solve(&SolveOptions::default()).unwrap();
        assert_eq!(s.value(&unused).unwrap().shape(), (2, 2));
        let t = p.scalar();
        p.minimize(&t.expr()).unwrap();
        assert!(matches!(
            p.solve(&SolveOptions::default()),
            Err(LmiError::Unbounded { .. })
        ));
        p.nonneg(&t.expr().add(&MatExpr::scalar_constant(-1.5)).unwrap())
            .unwrap();
        let s = p.solve(&SolveOptions::default()).unwrap();
        assert!((s.scalar(&t).unwrap() - 1.5).abs() < 1e-7);
        // Zero-size variables and LMIs.
        let mut p = LmiProblem::new();
        let e = p.symmetric(0);
        p.psd(&e.expr()).unwrap();
        let s = p.solve(&SolveOptions::default()).unwrap();
        assert_eq!(s.value(&e).unwrap().shape(), (0, 0));
        // A variable created after the solve is not in the solution.
        let late = p.scalar();
        assert!(matches!(
            s.value(&late),
            Err(LmiError::ForeignExpression(_))
        ));
        assert!(matches!(
            s.eval(&late.expr()),
            Err(LmiError::ForeignExpression(_))
        ));
    }
}
