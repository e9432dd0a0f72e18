//! The template context: a [`Plan`] with its expressions lowered ([`lower`](fn@lower)) and printed by
//! the expression engine's code printers for one target language.
//!
//! Everything structural (declarations, loops, indexing) is in the templates; this module
//! only provides names, sizes, numbers as literals and printed expressions. Atoms are named by
//! their [`Role`]: parameters are fields of the parameter struct (`p->k_s` in C, `p.k_s` in
//! Rust and MATLAB), signals index arrays (`x[3]`, or `x(4)` in MATLAB), temporaries are
//! `t0, t1, …` (`s0, …` for the ones feeding a solve), so no name from the spec can collide
//! with a local variable.
//!
//! Free text (descriptions, units, the spec path and the regenerating command) reaches the
//! templates only through [`Language::comment`], escaped for the comments it goes into, so
//! no text can end a comment and become code. Names are identifiers the spec loader checked.

use super::CodegenError;
use super::plan::{Entry, Named, Plan, Role, Routine};
use crate::escape;
use crate::expr::print::double_literal;
use crate::expr::{self, Atom, Dialect, Func, Number, Program, SymbolTable, lower};
use serde::Serialize;
use std::cell::{Cell, RefCell};

/// A target language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Language {
    /// C99.
    C,
    /// Rust (no dependencies; `no_std` unless the model needs transcendental functions).
    Rust,
    /// MATLAB / GNU Octave.
    Matlab,
}

impl Language {
    /// `text` made safe inside a comment of this language (see [`crate::escape`]).
    pub fn comment(self, text: &str) -> String {
        match self {
            Language::C => escape::c_comment(text),
            Language::Rust => escape::rust_comment(text),
            Language::Matlab => escape::matlab_comment(text),
        }
    }

    /// Folder of the target under the output directory.
    pub fn folder(self) -> &'static str {
        match self {
            Language::C => "c",
            Language::Rust => "rust",
            Language::Matlab => "matlab",
        }
    }
}

/// Names atoms for a target and spells expressions with the target's printer. Records what
/// the printed code needs (Rust: `std` for functions and fractional powers, the integer-power
/// helper) and any atom it cannot name.
struct CodeDialect<'a> {
    language: Language,
    plan: &'a Plan,
    program: &'a Program,
    temporary: &'static str,
    needs: &'a Needs,
}

/// What printed code needs besides arithmetic.
#[derive(Default)]
struct Needs {
    std_math: Cell<bool>,
    integer_power: Cell<bool>,
    unknown: RefCell<Option<String>>,
}

impl CodeDialect<'_> {
    fn base(&self) -> &'static dyn Dialect {
        match self.language {
            Language::C => &expr::C,
            Language::Rust => &expr::Rust,
            Language::Matlab => &expr::Matlab,
        }
    }

    fn index(&self, array: &str, i: usize) -> String {
        match self.language {
            Language::Matlab => format!("{array}({})", i + 1),
            Language::C | Language::Rust => format!("{array}[{i}]"),
        }
    }
}

impl Dialect for CodeDialect<'_> {
    fn atom(&self, atom: Atom, table: &SymbolTable) -> String {
        if let Some(i) = self.program.temporary_index(atom.symbol) {
            return format!("{}{i}", self.temporary);
        }
        let role = self.plan.roles.of(atom);
        match role {
            Some(Role::Parameter) => match self.language {
                Language::C => format!("p->{}", table.name(atom.symbol)),
                Language::Rust | Language::Matlab => format!("p.{}", table.name(atom.symbol)),
            },
            Some(Role::State(i)) => self.index("x", i),
            Some(Role::Control(i)) => self.index("u", i),
            Some(Role::Disturbance(i)) => self.index("d", i),
            Some(Role::ControllerState(i)) => self.index("xc", i),
            Some(Role::Measurement(i)) => self.index("y", i),
            Some(Role::Equilibrium(i)) => self.index("z", i),
            Some(Role::Solved(i, j, cols)) => match self.language {
                Language::C => format!("X[{}]", i * cols + j),
                Language::Rust => format!("xs[{}]", i * cols + j),
                Language::Matlab => format!("X({}, {})", i + 1, j + 1),
            },
            None => {
                let name = expr::print::code_name(atom, table);
                self.needs.unknown.borrow_mut().get_or_insert(name.clone());
                name
            }
        }
    }
    fn number(&self, n: Number) -> String {
        self.base().number(n)
    }
    fn fraction_coefficients(&self) -> bool {
        self.base().fraction_coefficients()
    }
    fn product(&self, factors: &[String]) -> String {
        self.base().product(factors)
    }
    fn quotient(&self, numerator: &str, denominator: &str, denominator_is_product: bool) -> String {
        self.base()
            .quotient(numerator, denominator, denominator_is_product)
    }
    fn integer_power(&self, base: &str, n: i128) -> String {
        if self.language == Language::Rust && n > 3 {
            // `f64::powi` needs std; the module carries a core-only helper instead.
            self.needs.integer_power.set(true);
            return format!("powi({base}, {n})");
        }
        self.base().integer_power(base, n)
    }
    fn general_power(&self, base: &str, exponent: &str) -> String {
        self.needs.std_math.set(true);
        self.base().general_power(base, exponent)
    }
    fn exponent_is_enclosed(&self) -> bool {
        self.base().exponent_is_enclosed()
    }
    fn sqrt(&self, arg: &str) -> String {
        self.needs.std_math.set(true);
        self.base().sqrt(arg)
    }
    fn function(&self, f: Func, arg: &str) -> String {
        self.needs.std_math.set(true);
        self.base().function(f, arg)
    }
    fn group(&self, inner: &str) -> String {
        self.base().group(inner)
    }
}

/// A temporary: `name = value`.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Temporary {
    /// Local name (`t0`).
    pub name: String,
    /// Printed value.
    pub value: String,
}

/// An assignment to a matrix entry.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Assignment {
    /// Matrix name as in the plan (`A`, `Cy`, `xdot`, …).
    pub matrix: String,
    /// Row (0-based).
    pub row: usize,
    /// Column (0-based).
    pub col: usize,
    /// Row, 1-based (MATLAB).
    pub row1: usize,
    /// Column, 1-based (MATLAB).
    pub col1: usize,
    /// Row-major index.
    pub index: usize,
    /// Printed value.
    pub value: String,
}

/// The printed solve block of a routine.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct PrintedSolve {
    /// Size of M.
    pub n: usize,
    /// Columns of the right-hand side.
    pub cols: usize,
    /// Entries of M (`n·n`).
    pub m_len: usize,
    /// Entries of X (`n·cols`).
    pub x_len: usize,
    /// Temporaries feeding M and R.
    pub temporaries: Vec<Temporary>,
    /// Entries of M.
    pub m: Vec<Assignment>,
    /// Entries of R.
    pub rhs: Vec<Assignment>,
}

/// A printed routine.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct PrintedRoutine {
    /// The solve done first.
    pub solve: Option<PrintedSolve>,
    /// Temporaries, in order.
    pub temporaries: Vec<Temporary>,
    /// Assignments, in order.
    pub entries: Vec<Assignment>,
}

/// The printed [`EquilibriumCheck`](super::plan::EquilibriumCheck).
#[derive(Clone, Debug, Serialize)]
pub(crate) struct PrintedCheck {
    /// The residuals, assigned to `r`.
    pub residuals: PrintedRoutine,
    /// The tolerance, as a literal.
    pub tolerance: String,
}

/// The printed [`EquilibriumSolve`](super::plan::EquilibriumSolve).
#[derive(Clone, Debug, Serialize)]
pub(crate) struct PrintedEquilibrium {
    /// Number of unknowns z.
    pub unknowns: usize,
    /// Their names.
    pub names: Vec<String>,
    /// z at the default parameters, as literals.
    pub start: Vec<String>,
    /// r(z; p), assigned to `r`.
    pub residuals: PrintedRoutine,
    /// ∂r/∂z, assigned to `J`.
    pub jacobian: PrintedRoutine,
    /// Whether the statics are linear (one solve).
    pub linear: bool,
    /// Newton steps allowed.
    pub max_steps: usize,
    /// Halvings of a step allowed.
    pub max_backtracks: usize,
}

/// One term of a sparse product row: `matrix[index]·vector[col]`.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct SparseTerm {
    /// The matrix (`A`, `B`, `E`, `Cy`, `Dyu`, `Dyw`).
    pub matrix: &'static str,
    /// The vector it multiplies (`x`, `u`, `d`).
    pub vector: &'static str,
    /// Row-major index of the matrix entry.
    pub index: usize,
    /// Column (0-based): the index into the vector.
    pub col: usize,
    /// The entry is exactly 1: no multiplication.
    pub unit: bool,
}

/// One row of a sparse matrix-vector product.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct SparseRow {
    /// Row (0-based).
    pub row: usize,
    /// Non-zero terms.
    pub terms: Vec<SparseTerm>,
}

/// A documented quantity, for comments and index tables.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Item {
    /// Index (0-based).
    pub index: usize,
    /// Index (1-based).
    pub index1: usize,
    /// Name.
    pub name: String,
    /// Unit (may be empty), escaped for comments.
    pub unit: String,
    /// Description (may be empty), escaped for comments.
    pub description: String,
}

/// A parameter with its default as a literal.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct ParameterItem {
    /// Name (a field of the parameter struct).
    pub name: String,
    /// Default value, as a literal of all three languages.
    pub value: String,
    /// Unit (may be empty), escaped for comments.
    pub unit: String,
    /// Description (may be empty), escaped for comments.
    pub description: String,
}

/// The output-feedback controller for the templates.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct PrintedOutputFeedback {
    /// Controller order.
    pub order: usize,
    /// Array length of the controller state (at least 1 for C).
    pub order_len: usize,
    /// Sample time as a literal.
    pub sample_time: String,
    /// `xc_dot`, `u` from `xc`, `y`.
    pub continuous: PrintedRoutine,
    /// `u`, `xc_next` from `xc`, `y`.
    pub discrete: PrintedRoutine,
    /// Compute u before y in the closed loop.
    pub controls_first: bool,
}

/// The robust state feedback for the templates: static (`order` 0: `continuous` is u = K x)
/// or dynamic (`continuous` gives `xc_dot` and `u` from `xc` and `x`, `discrete` the Tustin
/// step).
#[derive(Clone, Debug, Serialize)]
pub(crate) struct PrintedRobust {
    /// Controller order.
    pub order: usize,
    /// Array length of the controller state (at least 1 for C).
    pub order_len: usize,
    /// Sample time of the discrete step as a literal (dynamic only).
    pub sample_time: Option<String>,
    /// u from x, or `xc_dot`, `u` from `xc`, `x`.
    pub continuous: PrintedRoutine,
    /// `u`, `xc_next` from `xc`, `x` (dynamic only).
    pub discrete: Option<PrintedRoutine>,
}

/// The template context; see the module documentation.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Context {
    /// Model name: the prefix of C symbols, the Rust module, the MATLAB function prefix.
    pub name: String,
    /// Upper-case prefix of C macros.
    pub upper: String,
    /// Model description, line by line, escaped for comments.
    pub description: Vec<String>,
    /// Spec path as given, escaped for comments.
    pub spec: String,
    /// The command that regenerates the files, escaped for comments.
    pub command: String,
    /// Number of coordinates.
    pub nq: usize,
    /// Number of states.
    pub nx: usize,
    /// Number of controls.
    pub nu: usize,
    /// Length of w.
    pub nd: usize,
    /// Disturbances in the spec.
    pub nd_spec: usize,
    /// Number of measured outputs.
    pub ny: usize,
    /// Number of performance outputs.
    pub nz: usize,
    /// Array lengths, at least 1 (C has no empty arrays): `a`, `b`, `e`, `cz`, …
    pub len: std::collections::BTreeMap<&'static str, usize>,
    /// Whether w includes the disturbance rates.
    pub includes_rates: bool,
    /// Whether M⁻¹ is symbolic.
    pub mass_diagonal: bool,
    /// Whether some routine solves a linear system.
    pub needs_solve: bool,
    /// Rust: the module uses `f64` methods that need `std`.
    pub needs_std: bool,
    /// Rust: the module needs its core-only integer-power helper.
    pub needs_powi: bool,
    /// Parameters.
    pub parameters: Vec<ParameterItem>,
    /// States.
    pub states: Vec<Item>,
    /// Controls.
    pub controls: Vec<Item>,
    /// The entries of w.
    pub disturbances: Vec<Item>,
    /// Measured outputs.
    pub measured: Vec<Item>,
    /// Performance outputs.
    pub performance: Vec<Item>,
    /// Static equilibrium q₀, as literals.
    pub equilibrium: Vec<String>,
    /// A, B, E.
    pub state_space: PrintedRoutine,
    /// Output matrices.
    pub outputs: PrintedRoutine,
    /// ẋ from the parameters.
    pub dynamics: PrintedRoutine,
    /// The nonlinear ẋ.
    pub nonlinear: Option<PrintedRoutine>,
    /// The check that the operating point is an equilibrium at the given parameters.
    pub equilibrium_check: Option<PrintedCheck>,
    /// The equilibrium solved at the given parameters.
    pub equilibrium_solve: Option<PrintedEquilibrium>,
    /// Rows of ẋ = A x + B u + E d, structural zeros skipped (every row, possibly empty).
    pub sparse_dynamics: Vec<SparseRow>,
    /// Rows of y = Cy x + Dyu u + Dyw d, structural zeros skipped.
    pub sparse_measure: Vec<SparseRow>,
    /// Array sizes (may be 0), keys as in `len`.
    pub size: std::collections::BTreeMap<&'static str, usize>,
    /// u = K x.
    pub state_feedback: Option<PrintedRoutine>,
    /// The output-feedback controller.
    pub output_feedback: Option<PrintedOutputFeedback>,
    /// The robust state feedback.
    pub robust: Option<PrintedRobust>,
}

/// Lowers and prints one list of entries.
fn print_entries(
    plan: &Plan,
    language: Language,
    entries: &[Entry],
    temporary: &'static str,
    needs: &Needs,
) -> (Vec<Temporary>, Vec<Assignment>) {
    let values: Vec<expr::Expr> = entries.iter().map(|e| e.value.clone()).collect();
    let program = lower(&values, &plan.table);
    let dialect = CodeDialect {
        language,
        plan,
        program: &program,
        temporary,
        needs,
    };
    let temporaries = program
        .temporaries()
        .iter()
        .enumerate()
        .map(|(i, (_, value))| Temporary {
            name: format!("{temporary}{i}"),
            value: expr::print(value, program.table(), &dialect),
        })
        .collect();
    let assignments = entries
        .iter()
        .zip(program.outputs())
        .map(|(entry, value)| Assignment {
            matrix: entry.matrix.to_string(),
            row: entry.row,
            col: entry.col,
            row1: entry.row + 1,
            col1: entry.col + 1,
            index: entry.index(),
            value: expr::print(value, program.table(), &dialect),
        })
        .collect();
    (temporaries, assignments)
}

fn print_routine(
    plan: &Plan,
    language: Language,
    routine: &Routine,
    needs: &Needs,
) -> PrintedRoutine {
    let solve = routine.solve.as_ref().map(|s| {
        let all: Vec<Entry> = s.m.iter().chain(&s.rhs).cloned().collect();
        let (temporaries, mut assignments) = print_entries(plan, language, &all, "s", needs);
        let rhs = assignments.split_off(s.m.len());
        PrintedSolve {
            n: s.n,
            cols: s.cols,
            m_len: (s.n * s.n).max(1),
            x_len: (s.n * s.cols).max(1),
            temporaries,
            m: assignments,
            rhs,
        }
    });
    let (temporaries, entries) = print_entries(plan, language, &routine.entries, "t", needs);
    PrintedRoutine {
        solve,
        temporaries,
        entries,
    }
}

fn items(list: &[Named], language: Language) -> Vec<Item> {
    list.iter()
        .enumerate()
        .map(|(index, n)| Item {
            index,
            index1: index + 1,
            name: n.name.clone(),
            unit: language.comment(&n.unit),
            description: language.comment(&n.description),
        })
        .collect()
}

/// Builds the context of `plan` for `language`.
pub(crate) fn context(
    plan: &Plan,
    language: Language,
    spec: &str,
    command: &str,
) -> Result<Context, CodegenError> {
    let needs = Needs::default();
    let print = |r: &Routine| print_routine(plan, language, r, &needs);
    let state_space = print(&plan.state_space);
    let outputs = print(&plan.outputs);
    let dynamics = print(&plan.dynamics);
    let nonlinear = plan.nonlinear.as_ref().map(print);
    let equilibrium_check = plan.equilibrium_check.as_ref().map(|c| PrintedCheck {
        residuals: print(&c.residuals),
        tolerance: double_literal(c.tolerance),
    });
    let equilibrium_solve = plan.equilibrium_solve.as_ref().map(|s| PrintedEquilibrium {
        unknowns: s.unknowns,
        names: s.names.iter().map(|n| language.comment(n)).collect(),
        start: s.start.iter().map(|v| double_literal(*v)).collect(),
        residuals: print(&s.residuals),
        jacobian: print(&s.jacobian),
        linear: s.linear,
        max_steps: super::plan::MAX_NEWTON_STEPS,
        max_backtracks: super::plan::MAX_BACKTRACKS,
    });
    let state_feedback = plan.state_feedback.as_ref().map(print);
    let output_feedback = plan
        .output_feedback
        .as_ref()
        .map(|of| PrintedOutputFeedback {
            order: of.order,
            order_len: of.order.max(1),
            sample_time: double_literal(of.sample_time),
            continuous: print(&of.continuous),
            discrete: print(&of.discrete),
            controls_first: of.controls_first,
        });
    let robust = plan.robust.as_ref().map(|r| PrintedRobust {
        order: r.order,
        order_len: r.order.max(1),
        sample_time: r.discrete.as_ref().map(|(_, t, _)| double_literal(*t)),
        continuous: print(&r.continuous),
        discrete: r.discrete.as_ref().map(|(routine, _, _)| print(routine)),
    });
    if let Some(name) = needs.unknown.borrow().as_ref() {
        return Err(CodegenError::Unsupported(format!(
            "the generated code would need `{name}`, which is not a parameter, state, control \
             or disturbance of the model"
        )));
    }
    let (nx, nu, nd) = (
        plan.states.len(),
        plan.controls.len(),
        plan.disturbances.len(),
    );
    let (ny, nz) = (plan.measured.len(), plan.performance.len());
    let sizes = [
        ("x", nx),
        ("u", nu),
        ("d", nd),
        ("y", ny),
        ("z", nz),
        ("a", nx * nx),
        ("b", nx * nu),
        ("e", nx * nd),
        ("cz", nz * nx),
        ("dzu", nz * nu),
        ("dzw", nz * nd),
        ("cy", ny * nx),
        ("dyu", ny * nu),
        ("dyw", ny * nd),
    ];
    let len = sizes.iter().map(|(k, v)| (*k, (*v).max(1))).collect();
    let size = sizes.into_iter().collect();
    let sparse_rows = |rows: usize, parts: [(&'static str, &'static str); 3]| -> Vec<SparseRow> {
        (0..rows)
            .map(|row| SparseRow {
                row,
                terms: parts
                    .iter()
                    .filter_map(|(matrix, vector)| plan.pattern(matrix).map(|p| (p, *vector)))
                    .flat_map(|(p, vector)| {
                        p.nonzeros[row].iter().map(move |(col, unit)| SparseTerm {
                            matrix: p.matrix,
                            vector,
                            index: row * p.cols + col,
                            col: *col,
                            unit: *unit,
                        })
                    })
                    .collect(),
            })
            .collect()
    };
    let sparse_dynamics = sparse_rows(nx, [("A", "x"), ("B", "u"), ("E", "d")]);
    let sparse_measure = sparse_rows(ny, [("Cy", "x"), ("Dyu", "u"), ("Dyw", "d")]);
    let needs_solve = [&plan.state_space, &plan.outputs, &plan.dynamics]
        .into_iter()
        .chain(plan.nonlinear.as_ref())
        .any(|r| r.solve.is_some())
        || plan.equilibrium_solve.is_some();
    Ok(Context {
        name: plan.name.clone(),
        upper: plan.name.to_uppercase(),
        description: escape::lines(&plan.description)
            .into_iter()
            .map(|line| language.comment(line))
            .collect(),
        spec: language.comment(spec),
        command: language.comment(command),
        nq: plan.nq,
        nx,
        nu,
        nd,
        nd_spec: plan.nd_spec,
        ny,
        nz,
        len,
        includes_rates: plan.includes_rates,
        mass_diagonal: plan.mass_diagonal,
        needs_solve,
        needs_std: needs.std_math.get(),
        needs_powi: needs.integer_power.get(),
        parameters: plan
            .parameters
            .iter()
            .map(|(n, value)| ParameterItem {
                name: n.name.clone(),
                value: double_literal(*value),
                unit: language.comment(&n.unit),
                description: language.comment(&n.description),
            })
            .collect(),
        states: items(&plan.states, language),
        controls: items(&plan.controls, language),
        disturbances: items(&plan.disturbances, language),
        measured: items(&plan.measured, language),
        performance: items(&plan.performance, language),
        equilibrium: plan
            .equilibrium
            .iter()
            .map(|v| double_literal(*v))
            .collect(),
        state_space,
        outputs,
        dynamics,
        nonlinear,
        equilibrium_check,
        equilibrium_solve,
        sparse_dynamics,
        sparse_measure,
        size,
        state_feedback,
        output_feedback,
        robust,
    })
}
