//! Phase 3: linearization about an operating point.
//!
//! The operating point (see [`super::operating_point`]) solves the equations of motion at
//! rest, `∂V/∂q(q₀) = Q(q₀, u₀, d₀)`: by default with zero inputs, where gravity gives the
//! constant terms and q₀ the static deflections, found by Newton's method from q = 0 (one step
//! for a linear model; a spec written with `sin(theta)` takes a few). The matrices are the
//! Jacobians of the residuals `rᵢ = lhsᵢ − Qᵢ` at that point,
//!
//! ```text
//! M = ∂r/∂q̈,  C = ∂r/∂q̇,  K = ∂r/∂q,  F = −∂r/∂u,  G = −∂r/∂d,  G_rate = −∂r/∂ḋ,
//! M·δq̈ + C·δq̇ + K·δq = F·u + G·d + G_rate·ḋ,
//! ```
//!
//! so gravity stays out of them, and x, u, w of the linear model are deviations from q₀, u₀,
//! d₀. Entries are symbolic in the parameters (for a nonlinear model the operating point's
//! values appear in them as numbers) and numeric. The symbolic work ([`Linearization::of`]) is
//! done once per model; each operating point only substitutes its values
//! ([`Linearization::at`]).

use super::error::ModelError;
use super::lagrange::EquationsOfMotion;
use super::model::{Model, highest_state_space_order};
use super::operating_point::{OperatingPoint, Statics};
use crate::expr::calculus::sparse_gradient;
use crate::expr::node::symbol_bit;
use crate::expr::{Atom, Expr, Number, Symbol, SymbolKind, budget, partial};
use crate::spec::Location;
use nalgebra::DMatrix;
use std::collections::HashMap;

/// A matrix of symbolic entries, row-major.
pub type SymbolicMatrix = Vec<Vec<Expr>>;

/// The linearized equations of motion.
#[derive(Clone, Debug)]
pub struct LinearModel {
    /// Static equilibrium q₀ (the static deflections), one value per coordinate: the
    /// coordinates of [`point`](Self::point).
    pub equilibrium: Vec<f64>,
    /// The operating point linearized about (q₀ and the constant inputs u₀, d₀); the linear
    /// model's x, u and w are deviations from it.
    pub point: OperatingPoint,
    /// Mass matrix, symbolic.
    pub m_sym: SymbolicMatrix,
    /// Damping matrix, symbolic.
    pub c_sym: SymbolicMatrix,
    /// Stiffness matrix, symbolic.
    pub k_sym: SymbolicMatrix,
    /// Control input matrix, symbolic.
    pub f_sym: SymbolicMatrix,
    /// Disturbance (displacement) input matrix, symbolic.
    pub g_sym: SymbolicMatrix,
    /// Disturbance-rate input matrix, symbolic.
    pub g_rate_sym: SymbolicMatrix,
    /// Mass matrix.
    pub m: DMatrix<f64>,
    /// Damping matrix.
    pub c: DMatrix<f64>,
    /// Stiffness matrix.
    pub k: DMatrix<f64>,
    /// Control input matrix.
    pub f: DMatrix<f64>,
    /// Disturbance input matrix.
    pub g: DMatrix<f64>,
    /// Disturbance-rate input matrix.
    pub g_rate: DMatrix<f64>,
}

/// The symbolic part of the linearization, done once per model: the expanded residuals and
/// their Jacobians by every kind of atom. [`Linearization::at`] evaluates them at an operating
/// point.
#[derive(Debug)]
pub(crate) struct Linearization {
    /// Every equation's parts, expanded.
    parts: Vec<Vec<Part>>,
    /// The expanded residuals r = Σ parts.
    residuals: Vec<Expr>,
    /// q̈, q̇, q, u, d, ḋ.
    groups: [Vec<Atom>; 6],
    /// ∂r/∂q̈, ∂r/∂q̇, ∂r/∂q, −∂r/∂u, −∂r/∂d, −∂r/∂ḋ: M, C, K, F, G, G_rate before the
    /// operating point is substituted.
    signed: [SymbolicMatrix; 6],
    /// ∂r/∂u and ∂r/∂d, for the trim unknowns of the statics.
    by_controls: SymbolicMatrix,
    by_disturbances: SymbolicMatrix,
    /// Whether ∂r/∂(q, u, d) depends on q, u or d.
    statics_nonlinear: bool,
}

impl Linearization {
    /// Expands the equations of motion of `model` and differentiates them.
    pub(crate) fn of(model: &Model, eom: &EquationsOfMotion) -> Result<Linearization, ModelError> {
        let table = &model.table;
        // Residuals with definitions expanded and products multiplied out: a sum of monomials
        // for a linear model, which the one-pass gradient differentiates term by term. Each
        // element's part is expanded on its own, so an error can point at the element.
        let parts = expanded_parts(model, eom)?;
        let mut residuals = Vec::with_capacity(parts.len());
        for (i, parts) in parts.iter().enumerate() {
            let residual = Expr::sum(parts.iter().map(|p| p.expr.clone()));
            budget::check(&residual).map_err(|why| ModelError::Unsupported {
                location: model.coordinates[i].location.clone(),
                message: format!(
                    "the equation of motion of `{}` is too large: {why}",
                    model.coordinates[i].name
                ),
            })?;
            residuals.push(residual);
        }
        let coordinates: Vec<Atom> = model
            .coordinates
            .iter()
            .map(|c| Atom::of(c.symbol))
            .collect();
        let velocities: Vec<Atom> = coordinates.iter().map(|a| a.differentiated()).collect();
        let accelerations: Vec<Atom> = velocities.iter().map(|a| a.differentiated()).collect();
        let controls: Vec<Atom> = model.controls.iter().map(|c| Atom::of(c.symbol)).collect();
        let disturbances: Vec<Atom> = model
            .disturbances
            .iter()
            .map(|c| Atom::of(c.symbol))
            .collect();
        let rates: Vec<Atom> = disturbances.iter().map(|a| a.differentiated()).collect();
        let groups = [
            accelerations,
            velocities,
            coordinates,
            controls,
            disturbances,
            rates,
        ];

        // One sparse gradient pass per residual by every atom, then split into the matrices.
        let mut index = HashMap::new();
        for (group, atoms) in groups.iter().enumerate() {
            for (column, atom) in atoms.iter().enumerate() {
                index.insert(*atom, (group, column));
            }
        }
        let flat: HashMap<Atom, usize> = index.keys().enumerate().map(|(i, a)| (*a, i)).collect();
        let position_of: Vec<(usize, usize)> = {
            let mut v = vec![(0, 0); flat.len()];
            for (atom, i) in &flat {
                v[*i] = index[atom];
            }
            v
        };
        let gradients: Vec<Vec<(usize, Expr)>> = residuals
            .iter()
            .map(|r| sparse_gradient(r, &flat, table))
            .collect();
        let zero = Expr::zero();
        let jacobian = |group: usize, sign: i128| -> SymbolicMatrix {
            gradients
                .iter()
                .map(|row| {
                    let mut dense = vec![zero.clone(); groups[group].len()];
                    for (i, derivative) in row {
                        let (g, column) = position_of[*i];
                        if g == group {
                            dense[column] = derivative.scale(Number::int(sign));
                        }
                    }
                    dense
                })
                .collect()
        };
        let signed = [
            jacobian(0, 1),
            jacobian(1, 1),
            jacobian(2, 1),
            jacobian(3, -1),
            jacobian(4, -1),
            jacobian(5, -1),
        ];
        let by_controls = jacobian(3, 1);
        let by_disturbances = jacobian(4, 1);
        let static_atoms: Vec<Atom> = groups[2..5].iter().flatten().copied().collect();
        let statics_nonlinear = [&signed[2], &by_controls, &by_disturbances]
            .iter()
            .flat_map(|m| m.iter().flatten())
            .any(|e| e.atoms().iter().any(|a| static_atoms.contains(a)));
        Ok(Linearization {
            statics_nonlinear,
            parts,
            residuals,
            groups,
            signed,
            by_controls,
            by_disturbances,
        })
    }

    /// M, C, K, F, G, G_rate symbolic about an operating point given by `value` (see
    /// [`crate::mechanics::Derivation::symbolic_about`]), multiplied out.
    pub(crate) fn matrices_about(
        &self,
        value: &dyn Fn(Atom) -> Option<Expr>,
    ) -> [SymbolicMatrix; 6] {
        self.signed.each_ref().map(|m| {
            m.iter()
                .map(|row| row.iter().map(|e| about(e, value)).collect())
                .collect()
        })
    }

    /// The statics about a point given by `value`: the residuals and their Jacobians by q, u
    /// and d, multiplied out.
    pub(crate) fn statics_about(
        &self,
        value: &dyn Fn(Atom) -> Option<Expr>,
    ) -> (Vec<Expr>, [SymbolicMatrix; 3]) {
        let matrix = |m: &SymbolicMatrix| -> SymbolicMatrix {
            m.iter()
                .map(|row| row.iter().map(|e| about(e, value)).collect())
                .collect()
        };
        (
            self.residuals.iter().map(|e| about(e, value)).collect(),
            [
                matrix(&self.signed[2]),
                matrix(&self.by_controls),
                matrix(&self.by_disturbances),
            ],
        )
    }

    /// Whether the statics are nonlinear (their Jacobian depends on q, u or d).
    pub(crate) fn statics_nonlinear(&self) -> bool {
        self.statics_nonlinear
    }

    /// The residuals of the equations of motion, definitions expanded and multiplied out.
    pub(crate) fn expanded_residuals(&self) -> &[Expr] {
        &self.residuals
    }

    /// The statics r(q, u, d) = 0 and their Jacobians, for the operating-point solver.
    pub(crate) fn statics(&self) -> Statics<'_> {
        Statics {
            residuals: &self.residuals,
            by_coordinates: &self.signed[2],
            by_controls: &self.by_controls,
            by_disturbances: &self.by_disturbances,
            parts: &self.parts,
            nonlinear: self.statics_nonlinear,
        }
    }

    /// The linear model about `point`.
    pub(crate) fn at(
        &self,
        model: &Model,
        point: &OperatingPoint,
    ) -> Result<LinearModel, ModelError> {
        // Entries of a linear model hold parameters only; the others get the operating point.
        let table = &model.table;
        let time_varying_bits = (0..table.len() as u32)
            .map(Symbol)
            .filter(|s| table.kind(*s) != SymbolKind::Parameter)
            .fold(0u64, |mask, s| mask | symbol_bit(s));
        let at_rest = |e: &Expr| -> Expr {
            if e.mask() & time_varying_bits == 0 {
                return e.clone();
            }
            let substituted = point.substitute(model, e);
            // Substituting numbers does not make an expanded entry larger, so this multiplies
            // out within the budgets the residual passed; an entry that still fails keeps its
            // substituted form, which has the same value.
            substituted.expand().unwrap_or(substituted)
        };
        let at_operating_point = |m: &SymbolicMatrix| -> SymbolicMatrix {
            m.iter()
                .map(|row| {
                    row.iter()
                        .map(|e| if e.is_zero() { e.clone() } else { at_rest(e) })
                        .collect()
                })
                .collect()
        };
        let [m_sym, c_sym, k_sym, f_sym, g_sym, g_rate_sym] =
            self.signed.each_ref().map(at_operating_point);
        let numeric = |m: &SymbolicMatrix, cols: usize| -> DMatrix<f64> {
            DMatrix::from_fn(m.len(), cols, |i, j| {
                if m[i][j].is_zero() {
                    0.0
                } else {
                    model.evaluate_expanded(&m[i][j], &|_| 0.0)
                }
            })
        };
        let n = model.coordinates.len();
        let linear = LinearModel {
            equilibrium: point.coordinates.clone(),
            point: point.clone(),
            m: numeric(&m_sym, n),
            c: numeric(&c_sym, n),
            k: numeric(&k_sym, n),
            f: numeric(&f_sym, self.groups[3].len()),
            g: numeric(&g_sym, self.groups[4].len()),
            g_rate: numeric(&g_rate_sym, self.groups[4].len()),
            m_sym,
            c_sym,
            k_sym,
            f_sym,
            g_sym,
            g_rate_sym,
        };
        check_finite(model, &linear, &self.parts, &self.groups, &at_rest)?;
        Ok(linear)
    }
}

/// `e` with every atom `value` gives a replacement for replaced, multiplied out (within the
/// budgets the residual passed, as in [`Linearization::at`]; else kept substituted).
fn about(e: &Expr, value: &dyn Fn(Atom) -> Option<Expr>) -> Expr {
    if e.is_zero() {
        return e.clone();
    }
    let substituted = e.substitute(value);
    substituted.expand().unwrap_or(substituted)
}

/// Linearizes the equations of motion of `model` about its default static equilibrium (found
/// by Newton's method from q = 0 with zero inputs).
pub fn linearize(model: &Model, eom: &EquationsOfMotion) -> Result<LinearModel, ModelError> {
    let linearization = Linearization::of(model, eom)?;
    let point = super::operating_point::solve(model, &linearization.statics(), None)?;
    linearization.at(model, &point)
}

/// A part of an expanded residual and where it comes from.
#[derive(Debug)]
pub(crate) struct Part {
    /// The part, definitions expanded and multiplied out.
    pub expr: Expr,
    /// The element (or energy string, or force) it comes from.
    pub origin: Location,
}

/// Every equation's contributions with definitions expanded and multiplied out, within the
/// engine's budgets, and with the derivative orders the state-space form takes; errors point
/// at the element a part comes from.
fn expanded_parts(model: &Model, eom: &EquationsOfMotion) -> Result<Vec<Vec<Part>>, ModelError> {
    let table = &model.table;
    eom.equations
        .iter()
        .map(|equation| {
            let name = &model.coordinates[equation.coordinate].name;
            equation
                .contributions
                .iter()
                .map(|c| {
                    let expr = table
                        .expand_definitions_within_budget(&c.expr)
                        .and_then(|e| e.expand())
                        .map_err(|why| ModelError::Unsupported {
                            location: c.origin.clone(),
                            message: format!(
                                "the term this gives the equation of motion of `{name}` is too \
                                 large: {why}"
                            ),
                        })?;
                    check_orders(model, name, &expr).map_err(|message| {
                        ModelError::Unsupported {
                            location: c.origin.clone(),
                            message,
                        }
                    })?;
                    Ok(Part {
                        expr,
                        origin: c.origin.clone(),
                    })
                })
                .collect()
        })
        .collect()
}

/// The equations may contain q, q̇, q̈, u, d and ḋ; anything else cannot be put in state-space
/// form here. `expanded` has its definitions expanded.
fn check_orders(model: &Model, coordinate: &str, expanded: &Expr) -> Result<(), String> {
    for atom in expanded.atoms() {
        let kind = model.table.kind(atom.symbol);
        let limit = highest_state_space_order(kind);
        if atom.order > limit {
            return Err(format!(
                "this gives the equation of `{coordinate}` the derivative of order {} of the {} \
                 `{}`; expected at most {limit} (the state-space form needs q, q̇, q̈, u, d and ḋ)",
                atom.order,
                kind.noun(),
                model.table.name(atom.symbol)
            ));
        }
    }
    Ok(())
}

/// Every entry of M, C, K, F, G and G_rate finite, or an error at the element whose term has
/// no finite derivative at the operating point (`√f` at f = 0: the linearization does not
/// exist there).
fn check_finite(
    model: &Model,
    linear: &LinearModel,
    parts: &[Vec<Part>],
    groups: &[Vec<Atom>; 6],
    at_rest: &dyn Fn(&Expr) -> Expr,
) -> Result<(), ModelError> {
    let matrices = [
        ("M", &linear.m, &groups[0]),
        ("C", &linear.c, &groups[1]),
        ("K", &linear.k, &groups[2]),
        ("F", &linear.f, &groups[3]),
        ("G", &linear.g, &groups[4]),
        ("G_rate", &linear.g_rate, &groups[5]),
    ];
    for (name, m, atoms) in matrices {
        let Some(index) = m.iter().position(|v| !v.is_finite()) else {
            continue;
        };
        let (i, j) = (index % m.nrows(), index / m.nrows());
        let by = atoms[j];
        let value_at_rest = |e: &Expr| model.evaluate_expanded(&at_rest(e), &|_| 0.0);
        let culprit = parts[i]
            .iter()
            .find(|p| !value_at_rest(&partial(&p.expr, by, &model.table)).is_finite());
        let by_name = match by.order {
            0 => model.table.name(by.symbol).to_string(),
            n => format!("der({}, {n})", model.table.name(by.symbol)),
        };
        return Err(ModelError::Unsupported {
            location: culprit
                .map_or(&model.coordinates[i].location, |p| &p.origin)
                .clone(),
            message: format!(
                "entry ({}, {}) of {name} is not finite: the equation of `{}` has no finite \
                 derivative by `{by_name}` at the operating point (rest, zero inputs), so it \
                 cannot be linearized there (a term like √x or x^(1/3) at x = 0, or a division \
                 by a parameter that is zero); expected terms that are smooth at the operating \
                 point",
                i + 1,
                j + 1,
                model.coordinates[i].name
            ),
        });
    }
    Ok(())
}
