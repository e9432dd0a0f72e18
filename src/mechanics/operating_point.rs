//! Operating points: the static solutions the model is linearized about, and their stability.
//!
//! An operating point is a rest state (q̇ = q̈ = 0, ḋ = 0) with constant inputs u₀, d₀ at which
//! the equations of motion balance, `r(q₀, u₀, d₀) = ∂V/∂q − Q = 0`. Without an
//! `[operating_point]` section the spec has one, the static equilibrium that Newton's method
//! finds from q = 0 with zero inputs. With one, each point says where Newton starts (`guess`),
//! which coordinates are held (`fixed`), which inputs are constant (`inputs`) and which inputs
//! are unknowns of the statics (`trim`, e.g. the force that holds a fixed coordinate).
//!
//! # The solver: Gauss–Newton with a backtracking line search
//!
//! The unknowns z are the coordinates not fixed and the trim inputs; the n static equations
//! r(z) = 0 may be more than the unknowns (a fixed coordinate without trim input, consistent
//! only if the forces there balance by themselves) or fewer. Each step solves J·p = −r (LU for
//! a square, regular J; else the minimum-norm least-squares solution) and backtracks on
//! f = ‖r‖²: the step length α ∈ {1, ½, ¼, …} is the first with
//! f(z + α p) ≤ f(z) + 10⁻⁴·α·∇f·p (Armijo), ∇f·p = 2 rᵀJp. For a linear model the first full
//! step solves the statics exactly, as plain Newton does. When rᵀJp vanishes the residual is
//! orthogonal to everything the unknowns can change: no spring holds a coordinate against a
//! constant force (or a fixed coordinate has no trim input), reported with the unbalanced
//! equations. Every failure is located at the operating point (or, for the default one, at the
//! coordinate with the largest unbalanced force) and says the residual reached.
//!
//! # Stability
//!
//! [`Stability`] classifies the eigenvalues of the linear model's A: unstable if one has a
//! positive real part, marginally stable if one lies on the imaginary axis (a free coordinate,
//! an undamped mode), else asymptotically stable.

use super::error::ModelError;
use super::linearize::{Part, SymbolicMatrix};
use super::model::Model;
use crate::expr::{Atom, Expr, Number, SymbolKind, partial};
use crate::spec::{Location, OperatingPointSpec};
use nalgebra::{Complex, DMatrix, DVector};

/// A rest state with constant inputs, about which the model is linearized.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Its name (`"default"` without an `[operating_point]` section, or the section's name).
    pub name: String,
    /// q₀, one value per coordinate.
    pub coordinates: Vec<f64>,
    /// u₀, one value per control.
    pub controls: Vec<f64>,
    /// d₀, one value per disturbance.
    pub disturbances: Vec<f64>,
    /// The trim inputs the statics solved for, by name (in the `trim` order).
    pub trimmed: Vec<String>,
    /// The coordinates held at their `fixed` values (not solved for), by index.
    pub fixed: Vec<usize>,
}

impl OperatingPoint {
    /// The value of an atom at the operating point: q₀, u₀ or d₀ for a coordinate, control or
    /// disturbance itself, zero for every time derivative (at rest); `None` for parameters
    /// and other symbols.
    pub fn value(&self, model: &Model, atom: Atom) -> Option<f64> {
        let kind = model.table.kind(atom.symbol);
        if !kind.varies_in_time() {
            return None;
        }
        if atom.order > 0 {
            return Some(0.0);
        }
        let index_in =
            |list: &[super::model::VariableInfo]| list.iter().position(|v| v.symbol == atom.symbol);
        Some(match kind {
            SymbolKind::Coordinate => model
                .coordinate_index(atom)
                .map_or(0.0, |i| self.coordinates[i]),
            SymbolKind::Control => index_in(&model.controls).map_or(0.0, |i| self.controls[i]),
            SymbolKind::Disturbance => {
                index_in(&model.disturbances).map_or(0.0, |i| self.disturbances[i])
            }
            _ => 0.0,
        })
    }

    /// `e` at the operating point: every time-varying atom replaced by its value there (see
    /// [`value`](Self::value)), the parameters kept. Exact zeros stay structural zeros.
    pub fn substitute(&self, model: &Model, e: &Expr) -> Expr {
        e.substitute(&|a| {
            self.value(model, a).map(|v| {
                if v == 0.0 {
                    Expr::zero()
                } else {
                    Expr::num(Number::Float(v))
                }
            })
        })
    }

    /// `name = value` of the coordinates and the non-zero inputs, for messages and reports.
    pub fn describe(&self, model: &Model) -> String {
        let mut parts: Vec<String> = model
            .coordinates
            .iter()
            .zip(&self.coordinates)
            .map(|(c, v)| format!("{} = {v}", c.name))
            .collect();
        for (list, values) in [
            (&model.controls, &self.controls),
            (&model.disturbances, &self.disturbances),
        ] {
            parts.extend(
                list.iter()
                    .zip(values)
                    .filter(|(_, v)| **v != 0.0)
                    .map(|(c, v)| format!("{} = {v}", c.name)),
            );
        }
        parts.join(", ")
    }
}

/// Newton iterations allowed for the statics.
pub(crate) const MAX_NEWTON_STEPS: usize = 60;

/// Backtracking halves the step at most this often (down to α ≈ 10⁻¹²).
const MAX_BACKTRACKS: usize = 40;

/// The static equations and their Jacobians, symbolic with definitions expanded (built once
/// by [`linearize`](super::linearize), evaluated here at every trial point).
pub(crate) struct Statics<'a> {
    /// r(q, u, d), one per coordinate (time derivatives evaluate to zero).
    pub residuals: &'a [Expr],
    /// ∂r/∂q.
    pub by_coordinates: &'a SymbolicMatrix,
    /// ∂r/∂u.
    pub by_controls: &'a SymbolicMatrix,
    /// ∂r/∂d.
    pub by_disturbances: &'a SymbolicMatrix,
    /// Each residual's parts, to locate a term that is not finite.
    pub parts: &'a [Vec<Part>],
    /// Whether the Jacobians depend on the coordinates or inputs (the statics are not linear).
    pub nonlinear: bool,
}

/// An unknown of the statics.
#[derive(Clone, Copy, Debug, PartialEq)]
enum StaticsUnknown {
    Coordinate(usize),
    Control(usize),
    Disturbance(usize),
}

/// A trial point (q, u, d) of the statics.
#[derive(Clone, Debug)]
struct StaticsPoint {
    q: Vec<f64>,
    u: Vec<f64>,
    d: Vec<f64>,
}

impl StaticsPoint {
    fn get(&self, unknown: StaticsUnknown) -> f64 {
        match unknown {
            StaticsUnknown::Coordinate(i) => self.q[i],
            StaticsUnknown::Control(i) => self.u[i],
            StaticsUnknown::Disturbance(i) => self.d[i],
        }
    }

    fn set(&mut self, unknown: StaticsUnknown, value: f64) {
        match unknown {
            StaticsUnknown::Coordinate(i) => self.q[i] = value,
            StaticsUnknown::Control(i) => self.u[i] = value,
            StaticsUnknown::Disturbance(i) => self.d[i] = value,
        }
    }
}

/// What the solver was asked: the spec's operating point, if any.
struct StaticsProblem<'a> {
    spec: Option<&'a OperatingPointSpec>,
    name: String,
    unknowns: Vec<StaticsUnknown>,
    start: StaticsPoint,
    has_fixed: bool,
}

impl StaticsProblem<'_> {
    /// `operating point `loaded` ([[operating_points]]): ` before a message about a spec's
    /// point; nothing for the default one (the message is as before the sections existed).
    fn prefix(&self) -> String {
        self.spec.map_or(String::new(), |s| {
            format!("operating point `{}` ({}): ", s.name, s.section)
        })
    }

    /// Where an error about the point goes: the spec's section, else `fallback` (the
    /// coordinate the error is about).
    fn location(&self, fallback: &Location) -> Location {
        self.spec
            .map_or_else(|| fallback.clone(), |s| s.location.clone())
    }

    /// The hint to give a starting point, naming the unknown coordinates (`None` if every
    /// coordinate is fixed).
    fn guess_hint(&self, model: &Model) -> Option<String> {
        let coordinates: Vec<String> = self
            .unknowns
            .iter()
            .filter_map(|u| match u {
                StaticsUnknown::Coordinate(i) => {
                    Some(format!("{} = …", model.coordinates[*i].name))
                }
                _ => None,
            })
            .take(4)
            .collect();
        if coordinates.is_empty() {
            return None;
        }
        let section = self.spec.map_or("[operating_point]", |s| s.section);
        Some(format!(
            "give a starting point near an equilibrium, `guess = {{ {} }}` in {section}",
            coordinates.join(", ")
        ))
    }
}

/// Solves the statics for one operating point: the spec's `point`, or the default static
/// equilibrium (from q = 0, zero inputs) when `point` is `None`.
pub(crate) fn solve(
    model: &Model,
    statics: &Statics,
    point: Option<&OperatingPointSpec>,
) -> Result<OperatingPoint, ModelError> {
    let n = model.coordinates.len();
    let index_of =
        |list: &[super::model::VariableInfo], name: &str| list.iter().position(|v| v.name == name);
    let mut start = StaticsPoint {
        q: vec![0.0; n],
        u: vec![0.0; model.controls.len()],
        d: vec![0.0; model.disturbances.len()],
    };
    let mut unknowns: Vec<StaticsUnknown> = Vec::new();
    let mut trimmed = Vec::new();
    if let Some(spec) = point {
        for (name, value) in spec.guess.iter().chain(&spec.fixed) {
            if let Some(i) = index_of(&model.coordinates, name) {
                start.q[i] = *value;
            }
        }
        for (name, value) in &spec.inputs {
            if let Some(i) = index_of(&model.controls, name) {
                start.u[i] = *value;
            } else if let Some(i) = index_of(&model.disturbances, name) {
                start.d[i] = *value;
            }
        }
        unknowns.extend(
            (0..n)
                .filter(|i| !spec.fixed.contains_key(&model.coordinates[*i].name))
                .map(StaticsUnknown::Coordinate),
        );
        for name in &spec.trim {
            if let Some(i) = index_of(&model.controls, name) {
                unknowns.push(StaticsUnknown::Control(i));
            } else if let Some(i) = index_of(&model.disturbances, name) {
                unknowns.push(StaticsUnknown::Disturbance(i));
            }
            trimmed.push(name.clone());
        }
    } else {
        unknowns.extend((0..n).map(StaticsUnknown::Coordinate));
    }
    let problem = StaticsProblem {
        spec: point,
        name: point.map_or(crate::spec::DEFAULT_OPERATING_POINT.to_string(), |p| {
            p.name.clone()
        }),
        unknowns,
        has_fixed: point.is_some_and(|p| !p.fixed.is_empty()),
        start,
    };
    let solution = newton(model, statics, &problem)?;
    let clean = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .map(|x| if x.abs() < 1e-15 { 0.0 } else { *x })
            .collect()
    };
    Ok(OperatingPoint {
        name: problem.name,
        coordinates: clean(&solution.q),
        controls: clean(&solution.u),
        disturbances: clean(&solution.d),
        trimmed,
        fixed: (0..n)
            .filter(|i| point.is_some_and(|s| s.fixed.contains_key(&model.coordinates[*i].name)))
            .collect(),
    })
}

/// The globalized Newton iteration of the module documentation.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn newton(
    model: &Model,
    statics: &Statics,
    problem: &StaticsProblem,
) -> Result<StaticsPoint, ModelError> {
    let n = model.coordinates.len();
    let evaluate_at = |x: &StaticsPoint, e: &Expr| {
        if e.is_zero() {
            return 0.0;
        }
        model.evaluate_expanded(e, &|a| {
            if a.order > 0 {
                return 0.0;
            }
            match model.table.kind(a.symbol) {
                SymbolKind::Coordinate => model.coordinate_index(a).map_or(0.0, |i| x.q[i]),
                SymbolKind::Control => model
                    .controls
                    .iter()
                    .position(|c| c.symbol == a.symbol)
                    .map_or(0.0, |i| x.u[i]),
                SymbolKind::Disturbance => model
                    .disturbances
                    .iter()
                    .position(|c| c.symbol == a.symbol)
                    .map_or(0.0, |i| x.d[i]),
                _ => 0.0,
            }
        })
    };
    let residual = |x: &StaticsPoint| {
        DVector::from_iterator(n, statics.residuals.iter().map(|e| evaluate_at(x, e)))
    };
    let unknowns = &problem.unknowns;
    let mut x = problem.start.clone();
    let force_scale = 1.0 + residual(&x).amax();
    let tolerance = 1e-9 * force_scale;
    let mut r = residual(&x);
    for _ in 0..MAX_NEWTON_STEPS {
        if let Some(i) = r.iter().position(|v| !v.is_finite()) {
            // The part of equation i that is not finite there, by itself.
            let culprit = statics.parts[i]
                .iter()
                .find(|p| !evaluate_at(&x, &p.expr).is_finite());
            return Err(ModelError::Unsupported {
                location: culprit
                    .map_or(&model.coordinates[i].location, |p| &p.origin)
                    .clone(),
                message: format!(
                    "{}the static equation of `{}` is not finite at {}: {} (a division by a \
                     parameter that is zero, ln(0), ...); expected finite forces at rest \
                     (check the parameter values)",
                    problem.prefix(),
                    model.coordinates[i].name,
                    describe_point(model, &x.q),
                    if culprit.is_some() {
                        "this term evaluates to an infinite or undefined value"
                    } else {
                        "its terms cancel to an undefined value"
                    }
                ),
            });
        }
        if r.amax() <= tolerance {
            return Ok(x);
        }
        let jacobian = DMatrix::from_fn(n, unknowns.len(), |i, j| {
            let entry = match unknowns[j] {
                StaticsUnknown::Coordinate(k) => &statics.by_coordinates[i][k],
                StaticsUnknown::Control(k) => &statics.by_controls[i][k],
                StaticsUnknown::Disturbance(k) => &statics.by_disturbances[i][k],
            };
            evaluate_at(&x, entry)
        });
        if let Some(index) = jacobian.iter().position(|v| !v.is_finite()) {
            let (i, j) = (index % n, index / n);
            let by = match unknowns[j] {
                StaticsUnknown::Coordinate(k) => Atom::of(model.coordinates[k].symbol),
                StaticsUnknown::Control(k) => Atom::of(model.controls[k].symbol),
                StaticsUnknown::Disturbance(k) => Atom::of(model.disturbances[k].symbol),
            };
            let culprit = statics.parts[i]
                .iter()
                .find(|p| !evaluate_at(&x, &partial(&p.expr, by, &model.table)).is_finite());
            return Err(ModelError::Unsupported {
                location: culprit
                    .map_or(&model.coordinates[i].location, |p| &p.origin)
                    .clone(),
                message: format!(
                    "{}the static equation of `{}` has no finite derivative by `{}` at {} (a \
                     term like √x or x^(1/3) at x = 0, or a division by a parameter that is \
                     zero); expected equations that are smooth there",
                    problem.prefix(),
                    model.coordinates[i].name,
                    model.table.name(by.symbol),
                    describe_point(model, &x.q),
                ),
            });
        }
        let step = newton_step(&jacobian, &r);
        // ∇f·p for f = ‖r‖²: zero when r is orthogonal to the range of J, i.e. when no change
        // of the unknowns lowers the unbalanced forces.
        let slope = 2.0 * r.dot(&(&jacobian * &step));
        let f = r.norm_squared();
        if !(slope < -1e-12 * f) {
            return Err(unbalanced(model, statics, problem, &r, tolerance));
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_BACKTRACKS {
            let mut next = x.clone();
            for (j, unknown) in unknowns.iter().enumerate() {
                next.set(*unknown, x.get(*unknown) + alpha * step[j]);
            }
            let r_next = residual(&next);
            // Negated so that a NaN residual counts as "not reduced".
            if !(r_next.norm_squared() > f + 1e-4 * alpha * slope) {
                accepted = Some((next, r_next));
                break;
            }
            alpha *= 0.5;
        }
        let Some((next, r_next)) = accepted else {
            return Err(not_converged(
                model,
                problem,
                &r,
                tolerance,
                "the line search found no step that lowers the residual (a local minimum of \
                 the unbalanced forces)",
            ));
        };
        x = next;
        r = r_next;
    }
    if r.amax() <= tolerance {
        return Ok(x);
    }
    Err(not_converged(
        model,
        problem,
        &r,
        tolerance,
        &format!("Newton's method did not converge in {MAX_NEWTON_STEPS} steps"),
    ))
}

/// The Newton step: LU for a square J that is regular, else the minimum-norm least-squares
/// solution of J p = −r, with the singular values of J below [`SINGULAR_VALUE_THRESHOLD`] of
/// the largest counted as zero (by faer's SVD, [`crate::linalg`]: nalgebra 0.35's returns a
/// wrong decomposition for some matrices, among them stiffness matrices of a few springs, and
/// Newton's method then stopped short of the equilibrium); no step if the SVD fails
/// (non-finite entries, which the caller rejects before, or no convergence): the caller then
/// reports no equilibrium. LU is enough when J is regular; the least-squares step is for a
/// singular J, also when rounding makes it regular in floating point (a pivot of some ε·‖J‖:
/// with a = 0.1, k·a·a − (k·a)²/k is 2e-16, not 0) and LU would return a step of 10¹⁶ that
/// balances the rounding, not the forces.
fn newton_step(jacobian: &DMatrix<f64>, r: &DVector<f64>) -> DVector<f64> {
    if let Some(lu) = crate::linalg::LuFactors::new(jacobian.clone())
        && let Some(step) = lu.solve(&(-r))
        && !nearly_singular(&lu.pivots())
    {
        return step;
    }
    let rhs = DMatrix::from_column_slice(r.len(), 1, (-r).as_slice());
    crate::linalg::least_squares(jacobian, &rhs, SINGULAR_VALUE_THRESHOLD).map_or_else(
        || DVector::zeros(jacobian.ncols()),
        |step| step.column(0).into_owned(),
    )
}

/// No change of the unknowns lowers the unbalanced forces: they lie where nothing holds.
fn unbalanced(
    model: &Model,
    statics: &Statics,
    problem: &StaticsProblem,
    r: &DVector<f64>,
    tolerance: f64,
) -> ModelError {
    let n = model.coordinates.len();
    let unbalanced: Vec<usize> = (0..n).filter(|i| r[*i].abs() > tolerance).collect();
    let first = unbalanced.first().copied().unwrap_or(0);
    let names: Vec<String> = unbalanced
        .iter()
        .map(|&i| format!("`{}` ({:.6e})", model.coordinates[i].name, -r[i]))
        .collect();
    let mut expected =
        "expected springs that hold every coordinate gravity or a constant force acts on"
            .to_string();
    if problem.has_fixed {
        expected.push_str(", or, for a fixed coordinate, an input in `trim` that holds it");
    }
    // The Jacobian of nonlinear statics may vanish at one point only (a pendulum measured
    // from the horizontal, at q = 0): another start may find an equilibrium.
    if statics.nonlinear
        && let Some(hint) = problem.guess_hint(model)
    {
        expected.push_str(&format!(", or, if one exists elsewhere, {hint}"));
    }
    // Linear statics: nothing holds those coordinates. Nonlinear ones: only nothing near here
    // (the stiffness vanishes, or the search sits at a local minimum of the unbalance).
    let why = if statics.nonlinear {
        "no change of the unknowns reduces them from here: the stiffness vanishes there, or \
         the search is at a local minimum of the unbalance"
    } else {
        "they are not balanced by any spring (the potential energy has no stationary point"
    };
    let close = if statics.nonlinear { "" } else { ")" };
    ModelError::NoEquilibrium {
        location: problem.location(&model.coordinates[first].location),
        message: format!(
            "{}no static equilibrium: the constant forces on {}: {why}{}{close}; {expected}",
            problem.prefix(),
            if names.is_empty() {
                "the coordinates".to_string()
            } else {
                names.join(", ")
            },
            if problem.spec.is_some() && !statics.nonlinear {
                " the unknowns can reach from here"
            } else {
                ""
            }
        ),
    }
}

/// The iteration stopped short of a solution: the residual reached, the worst equation and
/// the hint to give a guess.
fn not_converged(
    model: &Model,
    problem: &StaticsProblem,
    r: &DVector<f64>,
    tolerance: f64,
    why: &str,
) -> ModelError {
    let worst = r.iamax();
    ModelError::NoEquilibrium {
        location: problem.location(&model.coordinates[worst].location),
        message: format!(
            "{}no static equilibrium found: {why}; the largest unbalanced force reached is \
             {:.3e} (tolerance {tolerance:.1e}), on the equation of `{}`; expected a starting \
             point from which Newton's method converges{}",
            problem.prefix(),
            r[worst].abs(),
            model.coordinates[worst].name,
            problem
                .guess_hint(model)
                .map_or(String::new(), |hint| format!(": {hint}"))
        ),
    }
}

/// `z_s = 0, z_u = -0.01` for a message (at most 4 coordinates named).
fn describe_point(model: &Model, q: &[f64]) -> String {
    let shown: Vec<String> = model
        .coordinates
        .iter()
        .zip(q.iter())
        .take(4)
        .map(|(c, v)| format!("{} = {v}", c.name))
        .collect();
    let more = if q.len() > 4 { ", …" } else { "" };
    format!("the trial point {}{more}", shown.join(", "))
}

/// Whether one of the pivots of an LU factorization with partial pivoting is at the rounding
/// level of the largest one, below the rank threshold of the least-squares
/// step.
fn nearly_singular(pivots: &DVector<f64>) -> bool {
    let pivots = pivots.map(f64::abs);
    pivots.min() <= SINGULAR_VALUE_THRESHOLD * pivots.max()
}

/// Singular values (and LU pivots) below this fraction of the largest count as zero.
const SINGULAR_VALUE_THRESHOLD: f64 = 1e-12;

/// The eigenvalues of a linear model's A and what they say about the operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct Stability {
    /// Every eigenvalue of A, sorted by decreasing real part (then imaginary part).
    pub eigenvalues: Vec<Complex<f64>>,
    /// Re λ above this counts as positive, below its negative as negative; between, on the
    /// imaginary axis.
    pub threshold: f64,
}

/// The verdict of [`Stability`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Every eigenvalue has a negative real part.
    AsymptoticallyStable,
    /// None has a positive real part, some lie on the imaginary axis.
    MarginallyStable,
    /// Some have a positive real part.
    Unstable,
}

impl Verdict {
    /// `"asymptotically stable"`, `"marginally stable"` or `"unstable"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::AsymptoticallyStable => "asymptotically stable",
            Verdict::MarginallyStable => "marginally stable",
            Verdict::Unstable => "unstable",
        }
    }
}

impl Stability {
    /// The eigenvalues of `a`; `None` if they cannot be computed (non-finite entries).
    pub fn of(a: &DMatrix<f64>) -> Option<Stability> {
        let mut eigenvalues = crate::linalg::eigenvalues(a)?;
        eigenvalues.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
        // Rounding moves the double zero eigenvalue of a free coordinate (a 2 × 2 Jordan
        // block) to about ±√(ε·‖A‖); this threshold lies above that for any ‖A‖ and far
        // below any physical rate of the models (‖A‖ ≤ 10⁸ gives 10 1/s at most).
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let threshold = 1e-7 * (1.0 + scale);
        Some(Stability {
            eigenvalues,
            threshold,
        })
    }

    /// The eigenvalues with a positive real part.
    pub fn unstable(&self) -> Vec<Complex<f64>> {
        self.eigenvalues
            .iter()
            .copied()
            .filter(|l| l.re > self.threshold)
            .collect()
    }

    /// The eigenvalues on the imaginary axis.
    pub fn marginal(&self) -> Vec<Complex<f64>> {
        self.eigenvalues
            .iter()
            .copied()
            .filter(|l| l.re.abs() <= self.threshold)
            .collect()
    }

    /// Unstable, marginally stable or asymptotically stable.
    pub fn verdict(&self) -> Verdict {
        if !self.unstable().is_empty() {
            Verdict::Unstable
        } else if !self.marginal().is_empty() {
            Verdict::MarginallyStable
        } else {
            Verdict::AsymptoticallyStable
        }
    }

    /// One line: the verdict and the eigenvalues responsible, e.g. `unstable: 1 eigenvalue
    /// with a positive real part, 4.427189`.
    pub fn summary(&self) -> String {
        match self.verdict() {
            Verdict::Unstable => {
                let unstable = self.unstable();
                format!(
                    "unstable: {} eigenvalue{} with a positive real part, {}",
                    unstable.len(),
                    if unstable.len() == 1 { "" } else { "s" },
                    format_eigenvalues(&unstable)
                )
            }
            Verdict::MarginallyStable => format!(
                "marginally stable: eigenvalues on the imaginary axis, {}",
                format_eigenvalues(&self.marginal())
            ),
            Verdict::AsymptoticallyStable => format!(
                "asymptotically stable: the slowest eigenvalue is {}",
                format_eigenvalues(&self.eigenvalues[..self.eigenvalues.len().min(1)])
            ),
        }
    }
}

/// Eigenvalues for a message, 6 decimals, a conjugate pair once as `-1.25 ± 3.5i`.
pub(crate) fn format_eigenvalues(values: &[Complex<f64>]) -> String {
    let mut shown = Vec::new();
    for l in values {
        if l.im == 0.0 {
            shown.push(format!("{:.6}", l.re));
        } else {
            let pair = format!("{:.6} ± {:.6}i", l.re, l.im.abs());
            // Its conjugate was (or will be) listed with the same text.
            if !shown.contains(&pair) {
                shown.push(pair);
            }
        }
    }
    shown.join(", ")
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_newton_step_solves_a_nonsymmetric_system() {
        #[rustfmt::skip]
        let k = DMatrix::from_row_slice(3, 3, &[
            4.0, -1.0, 0.5,
            2.0, 3.0, -1.0,
            0.0, 1.5, 5.0,
        ]);
        let b = DVector::from_row_slice(&[1.0, -2.0, 3.0]);
        let x = newton_step(&k, &(-&b));
        assert!((&k * &x - &b).amax() <= 1e-14, "{x}");
    }

    #[test]
    fn the_newton_step_of_a_singular_system_is_the_minimum_norm_least_squares_one() {
        // K = [[1, 1], [1, 1]]: the least-squares solutions of K x = (2, 0) are x1 + x2 = 1;
        // the shortest is (1/2, 1/2).
        let k = DMatrix::from_element(2, 2, 1.0);
        let x = newton_step(&k, &DVector::from_row_slice(&[-2.0, 0.0]));
        assert!(
            (x[0] - 0.5).abs() <= 1e-15 && (x[1] - 0.5).abs() <= 1e-15,
            "{x}"
        );
        assert_eq!(newton_step(&DMatrix::zeros(2, 2), &x), DVector::zeros(2));
    }
}
