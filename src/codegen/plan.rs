//! What the generated code computes, as symbolic expressions, independent of the target
//! language: the [`Plan`].
//!
//! # The linear model
//!
//! The plan prints the derivation's [`SymbolicStateSpace`](crate::mechanics::SymbolicStateSpace):
//! M, R and the linearized outputs come from there, as do the decisions below (what w holds,
//! whether the spec is nonlinear); the library's numeric state space is the evaluation of the
//! same form. With x = [q; q̇] and w the disturbance vector (see below), the linearization
//! M·q̈ + C·q̇ + K·q = F·u + G·d + G_rate·ḋ gives
//!
//! ```text
//! A = [0 I; L_q L_v],  B = [0; L_u],  E = [0; L_w],  [L_q L_v L_u L_w] = M⁻¹·[−K −C F W],
//! ```
//!
//! with W = [G G_rate] when w = (d, ḋ), else W = G. Entries are symbolic in the parameters, so
//! the generated code recomputes them when a parameter changes.
//!
//! **How M⁻¹ is formed.** When M is diagonal (structurally: every off-diagonal entry is
//! zero, as for masses and inertias on their own coordinates) the inverse is symbolic,
//! L = R/Mᵢᵢ row by row, and the structural zeros of A, B and E are known at generation time.
//! Otherwise the generated code computes M and R = [−K −C F W] from the parameters and solves
//! M·L = R numerically (Gaussian elimination with partial pivoting, fixed sizes, no heap); the
//! entries of L are then symbols ([`Solve::symbols`]) in the expressions that use them.
//!
//! **w.** The disturbance vector w is d, followed by the rates ḋ when any entry of G_rate, any
//! output or the nonlinear equations depend on ḋ *structurally*: a tyre damping whose default
//! is 0 still brings its ḋ column, so that setting it in the generated parameters works. (The
//! library's [`NumericStateSpace`](crate::mechanics::NumericStateSpace), evaluated at the defaults, drops
//! such columns when they are zero there; the first `nd` columns agree.)
//!
//! **Outputs** y = C x + D_u u + D_w w are linearized symbolically about the same point; an
//! output that uses q̈ is resolved through q̈ = [L_q L_v]·x + L_u·u + L_w·w.
//!
//! # The nonlinear model
//!
//! A spec is nonlinear when an expanded equation of motion has a term that is not a parameter
//! expression times at most one of q, q̇, q̈, u, d, ḋ (e.g. `sin(theta)`, `z*der(z)`). Then the
//! plan also holds M(q)·q̈ = −h(q, q̇, u, d, ḋ), with M(q) = ∂r/∂q̈ and h = r at q̈ = 0 for the
//! residuals r of the equations of motion, in *absolute* coordinates (the linear model's x is
//! the deviation from the static equilibrium). When that equilibrium moves with the
//! parameters, the plan has the statics solved at run time ([`EquilibriumSolve`]) and the
//! linear model printed from the derivation's symbolic state space about the solution's
//! unknowns ([`Derivation::symbolic_about`](crate::mechanics::Derivation::symbolic_about)).
//!
//! # Controllers
//!
//! Numeric, from [`Controller`]s: u = K x; ẋc = Ac xc + Bc y, u = Cc xc + Dc y; and its Tustin
//! discretization (see [`control::discretize`](crate::control::discretize)). Their entries are
//! expressions too (float coefficients times state atoms), zeros skipped.

use super::CodegenError;
use crate::control::{Controller, DiscreteController};
use crate::expr::{Atom, Expr, Number, Symbol, SymbolKind, SymbolTable, partial};
use crate::mechanics::{Derivation, Model, OperatingPoint, SymbolicMatrix, SymbolicOutput};
use crate::wording::count;
use std::collections::BTreeSet;

/// One entry of a matrix (or vector: `col` 0) that the generated code assigns.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Name of the matrix (`A`, `B`, `E`, `Cz`, …, `xdot`, `u`).
    pub matrix: &'static str,
    /// Row.
    pub row: usize,
    /// Column.
    pub col: usize,
    /// Columns of the matrix (for the row-major index).
    pub cols: usize,
    /// The value, a structurally non-zero expression.
    pub value: Expr,
}

impl Entry {
    /// Row-major index.
    pub fn index(&self) -> usize {
        self.row * self.cols + self.col
    }
}

/// A linear solve M·X = R done by the generated code before a routine's entries.
#[derive(Clone, Debug)]
pub struct Solve {
    /// Size of M.
    pub n: usize,
    /// Columns of R and X.
    pub cols: usize,
    /// The structurally non-zero entries of M (matrix `M`).
    pub m: Vec<Entry>,
    /// The structurally non-zero entries of R (matrix `R`).
    pub rhs: Vec<Entry>,
    /// `symbols[i][j]` stands for `X[i][j]` in the routine's entries.
    pub symbols: Vec<Vec<Symbol>>,
}

/// A generated function body: an optional solve, then entries (sharing temporaries).
#[derive(Clone, Debug, Default)]
pub struct Routine {
    /// The solve done first, if M is not diagonal.
    pub solve: Option<Solve>,
    /// Entries, in assignment order.
    pub entries: Vec<Entry>,
}

/// A matrix shape and its structurally non-zero entries, for the sparse products of the
/// simulation code.
#[derive(Clone, Debug)]
pub struct Pattern {
    /// Name (`A`, `B`, `E`, `Cy`, `Dyu`, `Dyw`).
    pub matrix: &'static str,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Per row, the structurally non-zero columns and whether the entry is exactly 1.
    pub nonzeros: Vec<Vec<(usize, bool)>>,
}

/// A named quantity of the generated code, with its documentation.
#[derive(Clone, Debug)]
pub struct Named {
    /// Name.
    pub name: String,
    /// Unit, free text (may be empty).
    pub unit: String,
    /// Description (may be empty).
    pub description: String,
}

/// The controllers the generated code embeds, all optional.
#[derive(Clone, Copy, Debug, Default)]
pub struct Controllers<'a> {
    /// A state feedback u = K x ([`Controller::StateFeedback`]).
    pub state_feedback: Option<&'a Controller>,
    /// A dynamic output feedback ([`Controller::OutputFeedback`]).
    pub output_feedback: Option<&'a Controller>,
    /// The robust state feedback of `[synthesis.robust]`: u = K x
    /// ([`Controller::StateFeedback`]) or, when its gain feeds back the frequency weights'
    /// filters, the dynamic state feedback that runs them
    /// ([`Controller::DynamicStateFeedback`], see [`crate::synthesis::robust_controller`]).
    pub robust: Option<&'a Controller>,
}

/// The robust state feedback as routines: static (u = K x) or dynamic, with its Tustin
/// discretization.
#[derive(Clone, Debug)]
pub struct RobustPlan {
    /// Controller order (0: u = K x).
    pub order: usize,
    /// Static: `u` from `x`. Dynamic: `xc_dot` and `u` from `xc` and `x`.
    pub continuous: Routine,
    /// Dynamic only: `u` and `xc_next` from `xc` and `x` (Tustin), its sample time and the
    /// discretized matrices.
    pub discrete: Option<(Routine, f64, DiscreteController)>,
}

/// The output-feedback controller, continuous and discretized, as routines.
#[derive(Clone, Debug)]
pub struct OutputFeedbackPlan {
    /// Controller order.
    pub order: usize,
    /// Sample time, s.
    pub sample_time: f64,
    /// `xc_dot` and `u` from `xc` and `y`.
    pub continuous: Routine,
    /// `u` and `xc_next` from `xc` and `y` (Tustin).
    pub discrete: Routine,
    /// Whether the controls must be computed before the measured outputs in the closed loop
    /// (the measurements feed through from u, and the controller has no feedthrough).
    pub controls_first: bool,
    /// The discretized matrices, for documentation and tests.
    pub discretized: DiscreteController,
}

/// Everything the generated code computes; see the module documentation.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Model name (prefix of generated symbols).
    pub name: String,
    /// Model description.
    pub description: String,
    /// Symbols: the model's, then the solved entries and the controller's signals.
    pub table: SymbolTable,
    /// Parameters with default values.
    pub parameters: Vec<(Named, f64)>,
    /// States x = [q; q̇].
    pub states: Vec<Named>,
    /// Controls u.
    pub controls: Vec<Named>,
    /// Disturbance vector w.
    pub disturbances: Vec<Named>,
    /// Performance outputs z.
    pub performance: Vec<Named>,
    /// Measured outputs y.
    pub measured: Vec<Named>,
    /// Number of coordinates.
    pub nq: usize,
    /// Number of disturbances in the spec (w has `2 nd` entries with rates).
    pub nd_spec: usize,
    /// Whether w includes ḋ.
    pub includes_rates: bool,
    /// Whether M⁻¹ is symbolic (M diagonal).
    pub mass_diagonal: bool,
    /// Static equilibrium q₀ (at the default parameters).
    pub equilibrium: Vec<f64>,
    /// A, B, E.
    pub state_space: Routine,
    /// Cz, Dzu, Dzw, Cy, Dyu, Dyw.
    pub outputs: Routine,
    /// ẋ = A x + B u + E w from the parameters.
    pub dynamics: Routine,
    /// The nonlinear ẋ = f(x, u, w), if the spec is nonlinear.
    pub nonlinear: Option<Routine>,
    /// The static residuals at the operating point, if they depend on the parameters (see
    /// `EquilibriumCheck`).
    pub equilibrium_check: Option<EquilibriumCheck>,
    /// The equilibrium solve the linear model's routines start with, if the spec is nonlinear
    /// and its operating point moves with the parameters (see `EquilibriumSolve`); the
    /// model's entries then hold its unknowns as `Role::Equilibrium` atoms.
    pub equilibrium_solve: Option<EquilibriumSolve>,
    /// Sparsity of A, B, E, Cy, Dyu, Dyw.
    pub patterns: Vec<Pattern>,
    /// u = K x.
    pub state_feedback: Option<Routine>,
    /// The output-feedback controller.
    pub output_feedback: Option<OutputFeedbackPlan>,
    /// The robust state feedback.
    pub robust: Option<RobustPlan>,
    /// Atoms by role, for the printers.
    pub roles: Roles,
}

/// The static residuals r(q₀, u₀, d₀; p) of the operating point the linear model is about,
/// symbolic in the parameters (matrix `r`, one entry per coordinate, zeros skipped).
///
/// Whether the operating point moves with the parameters; when it does, the plan solves for
/// it at run time ([`EquilibriumSolve`]). Only where that solve cannot be generated (more or
/// fewer unknowns than equations that involve them: a fixed coordinate that a force acts
/// along without a trim input that holds it, or more trim inputs than fixed coordinates,
/// whose statics the library solves in the least-squares sense) does the generated code keep
/// this check: the linear model's
/// entries then hold q₀ (and u₀, d₀) as numbers found at the default parameters, right only
/// while q₀ stays an equilibrium, and the code evaluates these residuals and refuses
/// parameters for which one exceeds `tolerance` (NaN matrices, an error code, `Err`, `error`). The plan has no check when every residual is
/// structurally zero (q₀ an equilibrium for every p, e.g. a pendulum hanging at θ = 0, or any
/// linear model, whose matrices do not depend on q₀).
#[derive(Clone, Debug)]
pub struct EquilibriumCheck {
    /// The residuals.
    pub residuals: Routine,
    /// |rᵢ| above this (N, N·m, …) is not an equilibrium: 10⁻⁸ of the force scale (the
    /// largest sum of the magnitudes of an equation's terms at the point), and at least twice
    /// the residual left at the default parameters.
    pub tolerance: f64,
}

/// The statics r(z; p) = 0 of the operating point, solved by the generated code for the
/// unknowns z (the coordinates not `fixed`, then the `trim` inputs) before it forms the linear
/// model about the solution: Newton's method from the solution at the default parameters
/// ([`start`](Self::start)), with the library's globalization (a backtracking Armijo line
/// search on ‖r‖², the step halved at most `MAX_BACKTRACKS` times), at most
/// `MAX_NEWTON_STEPS` steps, to max|rᵢ| ≤ 10⁻⁹·(1 + max|rᵢ(start)|). When the statics are
/// linear in z (constant Jacobian) the solution is the closed form z = start − J⁻¹r(start),
/// one linear solve ([`linear`](Self::linear)).
///
/// The equations are those that do not vanish identically, the unknowns those they depend
/// on (an unknown that none does keeps its value, a fixed coordinate that no force acts
/// along needs no trim input). Generated only when these are as many (e.g. an operating
/// point with as many `trim` inputs as `fixed` coordinates whose equations do not vanish);
/// otherwise the plan keeps the [`EquilibriumCheck`], which refuses parameters that move the
/// point.
#[derive(Clone, Debug)]
pub struct EquilibriumSolve {
    /// Number of unknowns z, and of the equations r (at most the coordinates).
    pub unknowns: usize,
    /// The unknowns' names, for documentation.
    pub names: Vec<String>,
    /// z at the default parameters: where Newton's method starts.
    pub start: Vec<f64>,
    /// r(z; p), matrix `r`.
    pub residuals: Routine,
    /// ∂r/∂z, matrix `J` (row-major, `unknowns` columns).
    pub jacobian: Routine,
    /// Whether the statics are linear in z (one solve, no iteration).
    pub linear: bool,
}

/// Newton steps of the generated equilibrium solve (the library's).
pub(crate) const MAX_NEWTON_STEPS: usize = crate::mechanics::operating_point::MAX_NEWTON_STEPS;

/// Halvings of a Newton step in the generated line search (the library's).
pub(crate) const MAX_BACKTRACKS: usize = 40;

/// The [`EquilibriumSolve`] of `d`'s selected operating point and the symbolic state space
/// about it, its unknowns declared as [`Role::Equilibrium`] symbols; `None` when the
/// unknowns that enter the statics are not as many as the equations that involve them.
type SolvedPoint = (EquilibriumSolve, crate::mechanics::SymbolicStateSpace);

/// One unknown of the statics: its atom, name and value at the default parameters.
type Unknown = (Atom, String, f64);

/// The statics about an operating point, in some of its unknowns.
struct StaticsIn {
    /// Per equation, its residual.
    residuals: Vec<Expr>,
    /// Per equation and unknown, the derivative (`None`: an unknown that is neither a
    /// coordinate nor an input).
    jacobian: Vec<Vec<Option<Expr>>>,
    /// Whether they are nonlinear in the unknowns.
    nonlinear: bool,
}

/// The statics about the operating point with the `symbolic` unknowns (index into
/// `unknowns`, symbol), the others at their values there; and that substitution.
fn statics_in<'a>(
    d: &'a Derivation,
    unknowns: &[Unknown],
    symbolic: &[(usize, Expr)],
) -> (StaticsIn, impl Fn(Atom) -> Option<Expr> + 'a) {
    let model = &d.model;
    let point = &d.linear.point;
    let symbols: Vec<(Atom, Expr)> = symbolic
        .iter()
        .map(|(k, e)| (unknowns[*k].0, e.clone()))
        .collect();
    let value = move |a: Atom| -> Option<Expr> {
        if let Some((_, e)) = symbols.iter().find(|(u, _)| *u == a) {
            return Some(e.clone());
        }
        point.value(model, a).map(|v| {
            if v == 0.0 {
                Expr::zero()
            } else {
                Expr::num(Number::Float(v))
            }
        })
    };
    let (residuals, [by_q, by_u, by_d], nonlinear) = d.statics_about(&value);
    let by_input = |list: &[crate::mechanics::model::VariableInfo], atom: &Atom| {
        list.iter().position(|c| c.symbol == atom.symbol)
    };
    let jacobian = (0..residuals.len())
        .map(|i| {
            unknowns
                .iter()
                .map(|(atom, _, _)| {
                    if let Some(j) = model.coordinate_index(*atom) {
                        Some(by_q[i][j].clone())
                    } else if let Some(j) = by_input(&model.controls, atom) {
                        Some(by_u[i][j].clone())
                    } else {
                        by_input(&model.disturbances, atom).map(|j| by_d[i][j].clone())
                    }
                })
                .collect()
        })
        .collect();
    let statics = StaticsIn {
        residuals,
        jacobian,
        nonlinear,
    };
    (statics, value)
}

fn equilibrium_solve(
    d: &Derivation,
    table: &mut SymbolTable,
    roles: &mut Roles,
) -> Result<Option<SolvedPoint>, CodegenError> {
    let model = &d.model;
    let point = &d.linear.point;
    let n = model.coordinates.len();
    // The unknowns: free coordinates, then trim inputs (as the library's solver orders them).
    let mut unknowns: Vec<Unknown> = (0..n)
        .filter(|i| !point.fixed.contains(i))
        .map(|i| {
            let c = &model.coordinates[i];
            (Atom::of(c.symbol), c.name.clone(), point.coordinates[i])
        })
        .collect();
    for name in &point.trimmed {
        let control = model.controls.iter().position(|c| c.name == *name);
        let (info, value) = match control {
            Some(i) => (&model.controls[i], point.controls[i]),
            None => match model.disturbances.iter().position(|c| c.name == *name) {
                Some(i) => (&model.disturbances[i], point.disturbances[i]),
                None => continue,
            },
        };
        unknowns.push((Atom::of(info.symbol), name.clone(), value));
    }
    let declare = |table: &mut SymbolTable, k: usize| {
        table
            .declare(&format!("@z{k}"), SymbolKind::Variable)
            .map_err(|e| CodegenError::Unsupported(e.to_string()))
    };
    // Which equations and unknowns take part, from the statics with every unknown symbolic:
    // an equation that vanishes for all z and p (the static equation of a fixed coordinate
    // that no force acts along, such as a cart's position) constrains nothing, and an unknown
    // that no equation depends on stays where the library's minimum-norm Newton step leaves
    // it, at its value at the default parameters. The library solves the same square system
    // then: its least-squares step ignores a zero row of the Jacobian and moves no unknown
    // along a zero column.
    let mut scratch = table.clone();
    let all: Vec<(usize, Expr)> = (0..unknowns.len())
        .map(|k| Ok((k, Expr::symbol(declare(&mut scratch, k)?))))
        .collect::<Result<_, CodegenError>>()?;
    let (
        StaticsIn {
            residuals,
            jacobian,
            ..
        },
        _,
    ) = statics_in(d, &unknowns, &all);
    let equations: Vec<usize> = (0..residuals.len())
        .filter(|&i| !residuals[i].is_zero())
        .collect();
    let active: Vec<usize> = (0..unknowns.len())
        .filter(|&k| {
            equations
                .iter()
                .any(|&i| jacobian[i][k].as_ref().is_some_and(|e| !e.is_zero()))
        })
        .collect();
    if active.len() != equations.len() {
        return Ok(None);
    }
    let mut symbolic = Vec::with_capacity(active.len());
    for (slot, &k) in active.iter().enumerate() {
        let symbol = declare(table, slot)?;
        roles.set(Atom::of(symbol), Role::Equilibrium(slot));
        symbolic.push((k, Expr::symbol(symbol)));
    }
    let (
        StaticsIn {
            residuals,
            jacobian,
            nonlinear,
        },
        value,
    ) = statics_in(d, &unknowns, &symbolic);
    let size = active.len();
    let mut r = Vec::new();
    let mut jacobian_entries = Vec::new();
    for (row, &i) in equations.iter().enumerate() {
        if !residuals[i].is_zero() {
            r.push(Entry {
                matrix: "r",
                row,
                col: 0,
                cols: 1,
                value: residuals[i].clone(),
            });
        }
        for (col, &k) in active.iter().enumerate() {
            if let Some(entry) = jacobian[i][k].as_ref().filter(|e| !e.is_zero()) {
                jacobian_entries.push(Entry {
                    matrix: "J",
                    row,
                    col,
                    cols: size,
                    value: entry.clone(),
                });
            }
        }
    }
    let about = d.symbolic_about(&value);
    Ok(Some((
        EquilibriumSolve {
            unknowns: size,
            names: active.iter().map(|&k| unknowns[k].1.clone()).collect(),
            start: active.iter().map(|&k| unknowns[k].2).collect(),
            residuals: Routine {
                solve: None,
                entries: r,
            },
            jacobian: Routine {
                solve: None,
                entries: jacobian_entries,
            },
            linear: !nonlinear,
        },
        about,
    )))
}

/// What an atom of a plan's expressions stands for in the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A parameter (a field of the parameter struct).
    Parameter,
    /// State `x[i]`.
    State(usize),
    /// Control `u[i]`.
    Control(usize),
    /// Disturbance `w[i]`.
    Disturbance(usize),
    /// Entry `X[i][j]` of a solve with `cols` columns.
    Solved(usize, usize, usize),
    /// Controller state `xc[i]`.
    ControllerState(usize),
    /// Measured output `y[i]`.
    Measurement(usize),
    /// Unknown `z[i]` of the operating point the generated code solves for
    /// ([`EquilibriumSolve`]).
    Equilibrium(usize),
}

/// The role of every atom that may appear in a plan.
#[derive(Clone, Debug, Default)]
pub struct Roles {
    by_atom: std::collections::HashMap<Atom, Role>,
}

impl Roles {
    /// The role of an atom (`None` for atoms the plan does not know, e.g. temporaries).
    pub fn of(&self, atom: Atom) -> Option<Role> {
        self.by_atom.get(&atom).copied()
    }

    fn set(&mut self, atom: Atom, role: Role) {
        self.by_atom.insert(atom, role);
    }
}

/// The symbolic atoms of a model, by role.
struct Atoms {
    positions: Vec<Atom>,
    velocities: Vec<Atom>,
    accelerations: Vec<Atom>,
    controls: Vec<Atom>,
    disturbances: Vec<Atom>,
    rates: Vec<Atom>,
}

impl Atoms {
    fn of(model: &Model) -> Atoms {
        let positions: Vec<Atom> = model
            .coordinates
            .iter()
            .map(|c| Atom::of(c.symbol))
            .collect();
        let velocities: Vec<Atom> = positions.iter().map(|a| a.differentiated()).collect();
        let accelerations = velocities.iter().map(|a| a.differentiated()).collect();
        let disturbances: Vec<Atom> = model
            .disturbances
            .iter()
            .map(|d| Atom::of(d.symbol))
            .collect();
        Atoms {
            positions,
            velocities,
            accelerations,
            controls: model.controls.iter().map(|c| Atom::of(c.symbol)).collect(),
            rates: disturbances.iter().map(|a| a.differentiated()).collect(),
            disturbances,
        }
    }

    fn state(&self, j: usize) -> Atom {
        let n = self.positions.len();
        if j < n {
            self.positions[j]
        } else {
            self.velocities[j - n]
        }
    }

    /// The atoms of w.
    fn w(&self, includes_rates: bool) -> Vec<Atom> {
        let mut w = self.disturbances.clone();
        if includes_rates {
            w.extend(&self.rates);
        }
        w
    }
}

/// A guard for models built without a spec's validation, which rejects (located) the names
/// checked here: no generated identifier longer than MATLAB's `namelengthmax`, no parameter
/// that a language or the generated code reserves (a `<math.h>` macro such as `NAN` would be
/// replaced by the preprocessor in `p->NAN`).
fn check_names(model: &Model) -> Result<(), CodegenError> {
    if let Some(long) = crate::spec::generated_public_identifiers(&model.name)
        .into_iter()
        .find(|g| g.chars().count() > crate::spec::MAX_NAME_CHARS)
    {
        return Err(CodegenError::Unsupported(format!(
            "the model name `{}` is too long: its generated `{long}` would have more than {} \
             characters; expected a shorter [model] name",
            model.name,
            crate::spec::MAX_NAME_CHARS
        )));
    }
    // `reserved_in_model` for each parameter, with the model's generated names built once.
    let generated = crate::spec::generated_identifiers(&model.name);
    if let Some((p, reservation)) = model.parameters.iter().find_map(|p| {
        crate::spec::reserved_by(&p.name)
            .or_else(|| crate::spec::generated_reservation(&generated, &p.name))
            .map(|r| (p, r))
    }) {
        return Err(CodegenError::Unsupported(format!(
            "the parameter `{}` is {} in {}; expected another name",
            p.name, reservation.role, reservation.language
        )));
    }
    Ok(())
}

impl Plan {
    /// Builds the plan of a derived model with the given controllers; `sample_time` (s) is
    /// that of the discretized output feedback, required with one.
    pub fn new(
        d: &Derivation,
        controllers: &Controllers,
        sample_time: Option<f64>,
    ) -> Result<Plan, CodegenError> {
        let model = &d.model;
        check_names(model)?;
        let n = model.coordinates.len();
        let atoms = Atoms::of(model);
        let equilibrium = d.linear.equilibrium.clone();
        let mut table = model.table.clone();
        let mut roles = Roles::default();

        // A nonlinear model whose equilibrium moves with the parameters is linearized about
        // the equilibrium the generated code solves for (see `EquilibriumSolve`).
        let residuals = &d.symbolic.residuals;
        let moving = if d.symbolic.nonlinear {
            equilibrium_check(d, residuals)?
        } else {
            None
        };
        let solved_point = match &moving {
            Some(_) => equilibrium_solve(d, &mut table, &mut roles)?,
            None => None,
        };
        let (solve_plan, about) = solved_point.unzip();
        let symbolic = about.as_ref().unwrap_or(&d.symbolic);
        let performance_rows = &symbolic.performance;
        let measured_rows = &symbolic.measured;
        let nonlinear = symbolic.nonlinear;
        let includes_rates = symbolic.rates_in_w;

        let nu = atoms.controls.len();
        let w_atoms = atoms.w(includes_rates);
        let nw = w_atoms.len();
        let nx = 2 * n;
        // R = [−K −C F W].
        let rhs = &symbolic.rhs;
        let mass_diagonal = is_diagonal(&symbolic.mass);
        for j in 0..nx {
            roles.set(atoms.state(j), Role::State(j));
        }
        for (j, a) in atoms.controls.iter().enumerate() {
            roles.set(*a, Role::Control(j));
        }
        for (j, a) in w_atoms.iter().enumerate() {
            roles.set(*a, Role::Disturbance(j));
        }
        for p in &model.parameters {
            roles.set(Atom::of(p.symbol), Role::Parameter);
        }
        let (solve, lower) = solved(&mut table, &mut roles, "L", &symbolic.mass, rhs)?;

        // A, B, E.
        let mut state_space = Routine {
            solve: solve.clone(),
            entries: Vec::new(),
        };
        let push = |routine: &mut Routine, matrix, row, col, cols, value: Expr| {
            if !value.is_zero() {
                routine.entries.push(Entry {
                    matrix,
                    row,
                    col,
                    cols,
                    value,
                });
            }
        };
        for i in 0..n {
            push(&mut state_space, "A", i, n + i, nx, Expr::one());
        }
        // The lower rows of A, B and E are the columns of L = M⁻¹R in order.
        for (i, row) in lower.iter().enumerate() {
            for (j, value) in row.iter().enumerate() {
                let (matrix, col, cols) = if j < nx {
                    ("A", j, nx)
                } else if j < nx + nu {
                    ("B", j - nx, nu)
                } else {
                    ("E", j - nx - nu, nw)
                };
                push(&mut state_space, matrix, n + i, col, cols, value.clone());
            }
        }
        let order = |m: &str| ["A", "B", "E"].iter().position(|x| *x == m);
        state_space.entries.sort_by_key(|e| order(e.matrix));

        // Outputs.
        let mut outputs = Routine {
            solve: solve.clone(),
            entries: Vec::new(),
        };
        let resolved = |row: &SymbolicOutput, column: usize, direct: &Expr| -> Expr {
            Expr::sum(
                std::iter::once(direct.clone()).chain(
                    (0..n)
                        .filter(|k| !row.acceleration[*k].is_zero())
                        .map(|k| &row.acceleration[k] * &lower[k][column]),
                ),
            )
        };
        for (rows, names) in [
            (performance_rows, ["Cz", "Dzu", "Dzw"]),
            (measured_rows, ["Cy", "Dyu", "Dyw"]),
        ] {
            for (r, row) in rows.iter().enumerate() {
                for j in 0..nx {
                    let direct = if j < n {
                        &row.position[j]
                    } else {
                        &row.velocity[j - n]
                    };
                    push(&mut outputs, names[0], r, j, nx, resolved(row, j, direct));
                }
                for j in 0..nu {
                    push(
                        &mut outputs,
                        names[1],
                        r,
                        j,
                        nu,
                        resolved(row, nx + j, &row.control[j]),
                    );
                }
                for j in 0..nw {
                    let nd = atoms.disturbances.len();
                    let direct = if j < nd {
                        &row.disturbance[j]
                    } else {
                        &row.rate[j - nd]
                    };
                    push(
                        &mut outputs,
                        names[2],
                        r,
                        j,
                        nw,
                        resolved(row, nx + nu + j, direct),
                    );
                }
            }
        }
        outputs
            .entries
            .sort_by_key(|e| output_order(e.matrix, &["Cz", "Dzu", "Dzw", "Cy", "Dyu", "Dyw"]));

        // ẋ = A x + B u + E w.
        let mut dynamics = Routine {
            solve: solve.clone(),
            entries: Vec::new(),
        };
        let inputs: Vec<Atom> = (0..nx)
            .map(|j| atoms.state(j))
            .chain(atoms.controls.iter().copied())
            .chain(w_atoms.iter().copied())
            .collect();
        for i in 0..n {
            push(
                &mut dynamics,
                "xdot",
                i,
                0,
                1,
                Expr::atom(atoms.velocities[i]),
            );
        }
        for (i, row) in lower.iter().enumerate() {
            let value = Expr::sum(
                inputs
                    .iter()
                    .zip(row)
                    .filter(|(_, l)| !l.is_zero())
                    .map(|(a, l)| l * Expr::atom(*a)),
            );
            push(&mut dynamics, "xdot", n + i, 0, 1, value);
        }

        let (equilibrium_check, equilibrium_solve) = match solve_plan {
            Some(solve) => (None, Some(solve)),
            None => (moving, None),
        };
        let nonlinear = if nonlinear {
            Some(nonlinear_routine(
                model, &atoms, residuals, &mut table, &mut roles,
            )?)
        } else {
            None
        };

        let patterns = patterns(&state_space, &outputs, n, nu, nw, measured_rows.len());
        let ny = measured_rows.len();
        let state_feedback = match controllers.state_feedback {
            None => None,
            Some(c) => Some(state_feedback_routine(c, &atoms, nx, nu)?),
        };
        let output_feedback = match controllers.output_feedback {
            None => None,
            Some(c) => Some(output_feedback_plan(
                c,
                sample_time,
                &mut table,
                &mut roles,
                nu,
                ny,
                &patterns,
            )?),
        };

        let robust = match controllers.robust {
            None => None,
            Some(c) => Some(robust_plan(
                c,
                sample_time,
                &atoms,
                &mut table,
                &mut roles,
                nx,
                nu,
            )?),
        };

        let named = |v: &crate::mechanics::model::VariableInfo| Named {
            name: v.name.clone(),
            unit: v.unit.clone(),
            description: v.description.clone(),
        };
        let mut states: Vec<Named> = model.coordinates.iter().map(named).collect();
        states.extend(model.coordinates.iter().map(|c| Named {
            name: format!("{}_dot", c.name),
            unit: if c.unit.is_empty() {
                String::new()
            } else {
                format!("{}/s", c.unit)
            },
            description: format!("rate of {}", c.name),
        }));
        let mut disturbances: Vec<Named> = model.disturbances.iter().map(named).collect();
        if includes_rates {
            disturbances.extend(model.disturbances.iter().map(|c| Named {
                name: format!("{}_dot", c.name),
                unit: if c.unit.is_empty() {
                    String::new()
                } else {
                    format!("{}/s", c.unit)
                },
                description: format!("rate of {}", c.name),
            }));
        }
        let output_named = |o: &crate::mechanics::model::OutputInfo| Named {
            name: o.name.clone(),
            unit: o.unit.clone(),
            description: o.description.clone(),
        };
        Ok(Plan {
            name: model.name.clone(),
            description: model.description.clone(),
            table,
            parameters: model
                .parameters
                .iter()
                .map(|p| {
                    (
                        Named {
                            name: p.name.clone(),
                            unit: p.unit.clone(),
                            description: p.description.clone(),
                        },
                        p.value,
                    )
                })
                .collect(),
            states,
            controls: model.controls.iter().map(named).collect(),
            disturbances,
            performance: model.performance_outputs.iter().map(output_named).collect(),
            measured: model.measured_outputs.iter().map(output_named).collect(),
            nq: n,
            nd_spec: model.disturbances.len(),
            includes_rates,
            mass_diagonal,
            equilibrium,
            state_space,
            outputs,
            dynamics,
            nonlinear,
            equilibrium_check,
            equilibrium_solve,
            patterns,
            state_feedback,
            output_feedback,
            robust,
            roles,
        })
    }

    /// The pattern of a matrix by name.
    pub fn pattern(&self, matrix: &str) -> Option<&Pattern> {
        self.patterns.iter().find(|p| p.matrix == matrix)
    }
}

fn output_order(matrix: &str, order: &[&str]) -> usize {
    order
        .iter()
        .position(|m| *m == matrix)
        .unwrap_or(order.len())
}

/// Whether every off-diagonal entry is structurally zero.
fn is_diagonal(m: &SymbolicMatrix) -> bool {
    m.iter()
        .enumerate()
        .all(|(i, row)| row.iter().enumerate().all(|(j, e)| i == j || e.is_zero()))
}

/// X = M⁻¹R: symbolic when M is diagonal, else symbols that a [`Solve`] computes.
fn solved(
    table: &mut SymbolTable,
    roles: &mut Roles,
    prefix: &str,
    m: &SymbolicMatrix,
    rhs: &SymbolicMatrix,
) -> Result<(Option<Solve>, SymbolicMatrix), CodegenError> {
    let n = m.len();
    let cols = rhs.first().map_or(0, |r| r.len());
    if let Some(i) = (0..n).find(|i| m[*i][*i].is_zero() && is_diagonal(m)) {
        return Err(CodegenError::Unsupported(format!(
            "the mass matrix has a structural zero on its diagonal (row {}); expected an \
             invertible mass matrix",
            i + 1
        )));
    }
    if is_diagonal(m) {
        let lower = (0..n)
            .map(|i| {
                let inverse = m[i][i].powi(-1);
                rhs[i]
                    .iter()
                    .map(|e| {
                        if e.is_zero() {
                            Expr::zero()
                        } else {
                            e * &inverse
                        }
                    })
                    .collect()
            })
            .collect();
        return Ok((None, lower));
    }
    let base = table.len();
    let mut symbols = Vec::with_capacity(n);
    for i in 0..n {
        let mut row = Vec::with_capacity(cols);
        for j in 0..cols {
            let symbol = table
                .declare(&format!("@{prefix}{base}_{i}_{j}"), SymbolKind::Variable)
                .map_err(|e| CodegenError::Unsupported(e.to_string()))?;
            roles.set(Atom::of(symbol), Role::Solved(i, j, cols));
            row.push(symbol);
        }
        symbols.push(row);
    }
    let entries = |matrix: &'static str, rows: &SymbolicMatrix, width: usize| -> Vec<Entry> {
        let mut out = Vec::new();
        for (i, row) in rows.iter().enumerate() {
            for (j, e) in row.iter().enumerate() {
                if !e.is_zero() {
                    out.push(Entry {
                        matrix,
                        row: i,
                        col: j,
                        cols: width,
                        value: e.clone(),
                    });
                }
            }
        }
        out
    };
    // A column of R that is zero gives a zero column of X.
    let zero_column: Vec<bool> = (0..cols)
        .map(|j| rhs.iter().all(|row| row[j].is_zero()))
        .collect();
    let lower = symbols
        .iter()
        .map(|row| {
            row.iter()
                .enumerate()
                .map(|(j, s)| {
                    if zero_column[j] {
                        Expr::zero()
                    } else {
                        Expr::symbol(*s)
                    }
                })
                .collect()
        })
        .collect();
    let solve = Solve {
        n,
        cols,
        m: entries("M", m, n),
        rhs: entries("R", rhs, cols),
        symbols,
    };
    Ok((Some(solve), lower))
}

/// `e` at the operating point (coordinates at the equilibrium, inputs at their constant values,
/// every derivative at zero; parameters kept), multiplied out.
fn at_operating_point(
    e: &Expr,
    model: &Model,
    point: &OperatingPoint,
) -> Result<Expr, CodegenError> {
    expanded(&point.substitute(model, e))
}

/// `e` multiplied out. The mechanics phase multiplied out the equations and outputs these
/// expressions come from within the engine's budgets, so this fails only on a model built
/// some other way; it is still an error, not a panic.
fn expanded(e: &Expr) -> Result<Expr, CodegenError> {
    e.expand()
        .map_err(|why| CodegenError::Unsupported(format!("an equation is too large: {why}")))
}

/// The [`EquilibriumCheck`] of a nonlinear model's operating point, `None` if its residuals
/// vanish for every parameter value. `residuals` have their definitions expanded.
fn equilibrium_check(
    d: &Derivation,
    residuals: &[Expr],
) -> Result<Option<EquilibriumCheck>, CodegenError> {
    let model = &d.model;
    let point = &d.linear.point;
    let mut entries = Vec::new();
    let mut force_scale: f64 = 0.0;
    let mut left: f64 = 0.0;
    let value = |e: &Expr| model.evaluate_expanded(e, &|a| point.value(model, a).unwrap_or(0.0));
    for (i, r) in residuals.iter().enumerate() {
        let r = expanded(r)?;
        let magnitude: f64 = r
            .terms()
            .iter()
            .map(|(c, t)| value(&t.scale(*c)).abs())
            .sum();
        force_scale = force_scale.max(magnitude);
        let at_point = at_operating_point(&r, model, point)?;
        if at_point.is_zero() {
            continue;
        }
        left = left.max(value(&at_point).abs());
        entries.push(Entry {
            matrix: "r",
            row: i,
            col: 0,
            cols: 1,
            value: at_point,
        });
    }
    if entries.is_empty() {
        return Ok(None);
    }
    Ok(Some(EquilibriumCheck {
        residuals: Routine {
            solve: None,
            entries,
        },
        tolerance: (1e-8 * (1.0 + force_scale)).max(2.0 * left),
    }))
}

/// M(q)·q̈ = −h in absolute coordinates.
fn nonlinear_routine(
    model: &Model,
    atoms: &Atoms,
    residuals: &[Expr],
    table: &mut SymbolTable,
    roles: &mut Roles,
) -> Result<Routine, CodegenError> {
    let n = atoms.positions.len();
    let accelerations: BTreeSet<Atom> = atoms.accelerations.iter().copied().collect();
    let mut m: SymbolicMatrix = Vec::with_capacity(n);
    let mut rhs: SymbolicMatrix = Vec::with_capacity(n);
    for (i, r) in residuals.iter().enumerate() {
        let row: Vec<Expr> = atoms
            .accelerations
            .iter()
            .map(|a| partial(r, *a, &model.table))
            .collect();
        if row
            .iter()
            .any(|e| e.atoms().iter().any(|a| accelerations.contains(a)))
        {
            return Err(CodegenError::Unsupported(format!(
                "the equation of `{}` is not linear in the accelerations; expected a kinetic \
                 energy quadratic in the velocities",
                model.coordinates[i].name
            )));
        }
        let h = r.substitute(&|a| accelerations.contains(&a).then(Expr::zero));
        m.push(row);
        rhs.push(vec![-h]);
    }
    let (solve, lower) = solved(table, roles, "N", &m, &rhs)?;
    let mut routine = Routine {
        solve,
        entries: Vec::new(),
    };
    for i in 0..n {
        routine.entries.push(Entry {
            matrix: "xdot",
            row: i,
            col: 0,
            cols: 1,
            value: Expr::atom(atoms.velocities[i]),
        });
    }
    for (i, row) in lower.into_iter().enumerate() {
        let value = row.into_iter().next().unwrap_or_else(Expr::zero);
        if !value.is_zero() {
            routine.entries.push(Entry {
                matrix: "xdot",
                row: n + i,
                col: 0,
                cols: 1,
                value,
            });
        }
    }
    Ok(routine)
}

fn patterns(
    state_space: &Routine,
    outputs: &Routine,
    n: usize,
    nu: usize,
    nw: usize,
    ny: usize,
) -> Vec<Pattern> {
    let nx = 2 * n;
    let shapes: [(&'static str, usize, usize, &Routine); 6] = [
        ("A", nx, nx, state_space),
        ("B", nx, nu, state_space),
        ("E", nx, nw, state_space),
        ("Cy", ny, nx, outputs),
        ("Dyu", ny, nu, outputs),
        ("Dyw", ny, nw, outputs),
    ];
    shapes
        .into_iter()
        .map(|(matrix, rows, cols, routine)| {
            let mut nonzeros = vec![Vec::new(); rows];
            for e in routine.entries.iter().filter(|e| e.matrix == matrix) {
                nonzeros[e.row].push((e.col, e.value.is_one()));
            }
            Pattern {
                matrix,
                rows,
                cols,
                nonzeros,
            }
        })
        .collect()
}

/// `Σⱼ gain[i][j]·atom[j]` per row, zeros skipped.
fn gain_rows(
    matrix: &'static str,
    gains: &[&nalgebra::DMatrix<f64>],
    atoms: &[Vec<Atom>],
) -> Vec<Entry> {
    let rows = gains.first().map_or(0, |g| g.nrows());
    (0..rows)
        .map(|i| {
            let terms = gains.iter().zip(atoms).flat_map(|(g, a)| {
                (0..g.ncols())
                    .filter(move |j| g[(i, *j)] != 0.0)
                    .map(move |j| (Number::Float(g[(i, j)]), Expr::atom(a[j])))
            });
            Entry {
                matrix,
                row: i,
                col: 0,
                cols: 1,
                value: Expr::linear_combination(terms.collect::<Vec<_>>()),
            }
        })
        .collect()
}

fn check_finite(what: &str, matrices: &[&nalgebra::DMatrix<f64>]) -> Result<(), CodegenError> {
    if matrices.iter().any(|m| m.iter().any(|v| !v.is_finite())) {
        return Err(CodegenError::Controller(format!(
            "the {what} has entries that are not finite"
        )));
    }
    Ok(())
}

fn state_feedback_routine(
    controller: &Controller,
    atoms: &Atoms,
    nx: usize,
    nu: usize,
) -> Result<Routine, CodegenError> {
    let Controller::StateFeedback { k } = controller else {
        return Err(CodegenError::Controller(
            "the state-feedback controller must be Controller::StateFeedback".into(),
        ));
    };
    // A state feedback's shape does not involve the measured outputs.
    controller.check_shapes(nx, nu, 0).map_err(|e| {
        CodegenError::Controller(format!("the state-feedback gain {e} (controls × states)"))
    })?;
    check_finite("state-feedback gain", &[k])?;
    let states: Vec<Atom> = (0..nx).map(|j| atoms.state(j)).collect();
    Ok(Routine {
        solve: None,
        entries: gain_rows("u", &[k], &[states])
            .into_iter()
            .filter(|e| !e.value.is_zero())
            .collect(),
    })
}

fn output_feedback_plan(
    controller: &Controller,
    sample_time: Option<f64>,
    table: &mut SymbolTable,
    roles: &mut Roles,
    nu: usize,
    ny: usize,
    patterns: &[Pattern],
) -> Result<OutputFeedbackPlan, CodegenError> {
    let Controller::OutputFeedback { ac, bc, cc, dc } = controller else {
        return Err(CodegenError::Controller(
            "the output-feedback controller must be Controller::OutputFeedback".into(),
        ));
    };
    let order = ac.nrows();
    // The plant's state count does not enter an output feedback's shapes.
    controller.check_shapes(0, nu, ny).map_err(|e| {
        CodegenError::Controller(format!(
            "the output-feedback matrix {e} (controller order {order}, {}, {})",
            count(ny, "measured output"),
            count(nu, "control")
        ))
    })?;
    check_finite("output-feedback controller", &[ac, bc, cc, dc])?;
    let sample_time = sample_time.ok_or_else(|| {
        CodegenError::Controller(
            "the output-feedback controller needs a sample time for its discretization \
             (--sample-time T)"
                .into(),
        )
    })?;
    let discretized = crate::control::tustin(controller, sample_time)
        .map_err(|e| CodegenError::Controller(e.to_string()))?;
    let feeds_through = patterns
        .iter()
        .find(|p| p.matrix == "Dyu")
        .is_some_and(|p| p.nonzeros.iter().any(|r| !r.is_empty()));
    let controller_feeds_through = dc.iter().any(|v| *v != 0.0);
    if feeds_through && controller_feeds_through {
        return Err(CodegenError::Controller(
            "algebraic loop: a measured output depends on the controls directly (D_yu ≠ 0) and \
             the output-feedback controller has feedthrough (Dc ≠ 0); expected a strictly proper \
             controller or measurements without control feedthrough"
                .into(),
        ));
    }
    let mut declare = |name: String, role: Role| -> Result<Atom, CodegenError> {
        let symbol = table
            .declare(&name, SymbolKind::Variable)
            .map_err(|e| CodegenError::Unsupported(e.to_string()))?;
        roles.set(Atom::of(symbol), role);
        Ok(Atom::of(symbol))
    };
    let xc = (0..order)
        .map(|i| declare(format!("@xc{i}"), Role::ControllerState(i)))
        .collect::<Result<Vec<_>, _>>()?;
    let y = (0..ny)
        .map(|i| declare(format!("@y{i}"), Role::Measurement(i)))
        .collect::<Result<Vec<_>, _>>()?;
    let signals = [xc, y];
    let nonzero = |entries: Vec<Entry>| -> Vec<Entry> {
        entries.into_iter().filter(|e| !e.value.is_zero()).collect()
    };
    let mut continuous = nonzero(gain_rows("xc_dot", &[ac, bc], &signals));
    continuous.extend(nonzero(gain_rows("u", &[cc, dc], &signals)));
    let DiscreteController { ad, bd, cd, dd, .. } = &discretized;
    let mut discrete = nonzero(gain_rows("u", &[cd, dd], &signals));
    discrete.extend(nonzero(gain_rows("xc_next", &[ad, bd], &signals)));
    Ok(OutputFeedbackPlan {
        order,
        sample_time,
        continuous: Routine {
            solve: None,
            entries: continuous,
        },
        discrete: Routine {
            solve: None,
            entries: discrete,
        },
        controls_first: feeds_through,
        discretized,
    })
}

/// The robust state feedback's routines (static or dynamic; [`RobustPlan`]). Its controller
/// state atoms are its own (`@rxc…`), printed as `xc[i]` like the output feedback's, since
/// each controller's functions take their own `xc`.
fn robust_plan(
    controller: &Controller,
    sample_time: Option<f64>,
    atoms: &Atoms,
    table: &mut SymbolTable,
    roles: &mut Roles,
    nx: usize,
    nu: usize,
) -> Result<RobustPlan, CodegenError> {
    let nonzero = |entries: Vec<Entry>| -> Vec<Entry> {
        entries.into_iter().filter(|e| !e.value.is_zero()).collect()
    };
    let Controller::DynamicStateFeedback { ac, bc, cc, dc } = controller else {
        let continuous =
            state_feedback_routine(controller, atoms, nx, nu).map_err(|e| match e {
                CodegenError::Controller(why) => {
                    CodegenError::Controller(format!("robust state feedback: {why}"))
                }
                other => other,
            })?;
        return Ok(RobustPlan {
            order: 0,
            continuous,
            discrete: None,
        });
    };
    let order = ac.nrows();
    controller.check_shapes(nx, nu, 0).map_err(|e| {
        CodegenError::Controller(format!(
            "the robust state feedback's matrix {e} (controller order {order}, {}, {})",
            count(nx, "state"),
            count(nu, "control")
        ))
    })?;
    check_finite("robust state feedback", &[ac, bc, cc, dc])?;
    let sample_time = sample_time.ok_or_else(|| {
        CodegenError::Controller(
            "the robust state feedback runs filters and needs a sample time for its \
             discretization (--sample-time T)"
                .into(),
        )
    })?;
    let discretized = crate::control::tustin(controller, sample_time)
        .map_err(|e| CodegenError::Controller(format!("robust state feedback: {e}")))?;
    let mut xc = Vec::with_capacity(order);
    for i in 0..order {
        let symbol = table
            .declare(&format!("@rxc{i}"), SymbolKind::Variable)
            .map_err(|e| CodegenError::Unsupported(e.to_string()))?;
        roles.set(Atom::of(symbol), Role::ControllerState(i));
        xc.push(Atom::of(symbol));
    }
    let states: Vec<Atom> = (0..nx).map(|j| atoms.state(j)).collect();
    let signals = [xc, states];
    let mut continuous = nonzero(gain_rows("xc_dot", &[ac, bc], &signals));
    continuous.extend(nonzero(gain_rows("u", &[cc, dc], &signals)));
    let DiscreteController { ad, bd, cd, dd, .. } = &discretized;
    let mut discrete = nonzero(gain_rows("u", &[cd, dd], &signals));
    discrete.extend(nonzero(gain_rows("xc_next", &[ad, bd], &signals)));
    Ok(RobustPlan {
        order,
        continuous: Routine {
            solve: None,
            entries: continuous,
        },
        discrete: Some((
            Routine {
                solve: None,
                entries: discrete,
            },
            sample_time,
            discretized,
        )),
    })
}
