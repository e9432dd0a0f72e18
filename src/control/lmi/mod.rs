//! A small LMI modelling layer on top of Clarabel.
//!
//! # Problem form
//!
//! The decision vector x ∈ ℝᴺ collects the scalars of all variables: a scalar variable is one
//! entry, a symmetric n×n variable P = Σ_{i≤j} p_ij (E_ij + E_ji)/(1 + δ_ij) contributes its
//! n(n+1)/2 upper-triangle entries p_ij (unscaled, in svec order), a full m×n variable its mn
//! entries (column-major). An affine matrix expression is
//!
//! ```text
//! F(x) = F₀ + Σᵢ xᵢ Fᵢ ,
//! ```
//!
//! stored as the constant F₀ plus one *sparse* coefficient matrix Fᵢ for each scalar that
//! occurs. Expressions are closed under sums, scaling, transposition, left/right multiplication
//! by constant matrices and block assembly ([`MatExpr::sym_block`] completes the lower part by
//! symmetry). The problem solved is
//!
//! ```text
//! minimize    cᵀx + c₀
//! subject to  F_k(x) ⪰ 0        (LMIs; F_k ≻ 0 is imposed as F_k − εI ⪰ 0, F_k ≺ 0 as −F_k − εI ⪰ 0)
//!             g_k(x) ≥ 0        (elementwise, and every 1×1 LMI)
//!             h_k(x) = 0        (elementwise)
//! ```
//!
//! and is handed to Clarabel in its conic form min qᵀx s.t. Ax + s = b, s ∈ K: an LMI
//! F₀ + Σ xᵢFᵢ ⪰ 0 of size n becomes the cone `PSDTriangleConeT(n)` with b = svec(F₀) and
//! column i of A equal to −svec(Fᵢ) (see [`svec`](mod@crate::control::svec)); elementwise constraints become
//! `NonnegativeConeT` / `ZeroConeT` rows. A is assembled directly in sparse (CSC) form.
//!
//! Every Clarabel status other than `Solved` is an error ([`LmiError`]), and so is a bad
//! model (dimension mismatch, non-symmetric LMI, expression of another problem, NaN data).
//!
//! # Modules
//!
//! * `expr`: the expression algebra ([`Var`], [`MatExpr`]), independent of any solver;
//! * `assemble`: the problem ([`LmiProblem`]), its assembly into Clarabel's conic form and
//!   the solve ([`SolveOptions`], [`LmiSolution`]).

mod assemble;
mod expr;

use thiserror::Error;

pub(crate) use assemble::{LmiProblem, LmiSolution};
pub use assemble::{ProblemSize, SolveOptions};
pub use clarabel::solver::SolverStatus;
pub(crate) use expr::{MatExpr, Var};

/// Errors of the LMI layer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LmiError {
    /// Two operands have incompatible shapes.
    #[error("{op}: incompatible shapes {left:?} and {right:?}")]
    DimensionMismatch {
        /// The operation.
        op: &'static str,
        /// Shape of the left operand.
        left: (usize, usize),
        /// Shape of the right operand.
        right: (usize, usize),
    },
    /// A square expression was needed.
    #[error("{op}: expression must be square, got {shape:?}")]
    NotSquare {
        /// The operation.
        op: &'static str,
        /// Shape of the expression.
        shape: (usize, usize),
    },
    /// A 1×1 expression was needed.
    #[error("{op}: expression must be 1×1, got {shape:?}")]
    NotScalar {
        /// The operation.
        op: &'static str,
        /// Shape of the expression.
        shape: (usize, usize),
    },
    /// An index is out of range.
    #[error("{op}: index ({row}, {col}) out of range for shape {shape:?}")]
    IndexOutOfRange {
        /// The operation.
        op: &'static str,
        /// Row index.
        row: usize,
        /// Column index.
        col: usize,
        /// Shape of the expression.
        shape: (usize, usize),
    },
    /// The block layout of a block matrix is inconsistent.
    #[error("block matrix: {0}")]
    BlockLayout(String),
    /// An LMI whose expression is not symmetric.
    #[error("LMI #{constraint} is not symmetric (relative asymmetry {asymmetry:.3e})")]
    NotSymmetric {
        /// Index of the constraint, in order of addition.
        constraint: usize,
        /// max |F − Fᵀ| / max |F| over the constant and coefficient matrices.
        asymmetry: f64,
    },
    /// An expression uses variables of a different LMI problem.
    #[error("{0}: expression uses variables of another LmiProblem")]
    ForeignExpression(&'static str),
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// The problem data contain NaN or infinity.
    #[error("problem data contain NaN or infinite values")]
    NonFinite,
    /// The system OpenBLAS, which Clarabel's PSD cones need, could not be loaded.
    #[error("{0}")]
    Blas(String),
    /// Clarabel rejected the problem at setup.
    #[error("Clarabel setup failed: {0}")]
    Setup(String),
    /// Clarabel found a certificate of primal infeasibility.
    #[error("LMI problem is infeasible (Clarabel status {status:?})")]
    Infeasible {
        /// The solver status.
        status: SolverStatus,
    },
    /// Clarabel found a certificate of dual infeasibility: the objective is unbounded below.
    #[error("LMI problem is unbounded (Clarabel status {status:?})")]
    Unbounded {
        /// The solver status.
        status: SolverStatus,
    },
    /// Clarabel stopped with any other status than `Solved` (including `AlmostSolved`).
    #[error(
        "Clarabel did not solve the LMI problem: status {status:?} after {}",
        crate::wording::count(*iterations as usize, "iteration")
    )]
    SolverFailed {
        /// The solver status.
        status: SolverStatus,
        /// Interior-point iterations done.
        iterations: u32,
    },
}
