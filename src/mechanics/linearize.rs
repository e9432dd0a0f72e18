//! Phase 3: linearization about the static equilibrium.
//!
//! The static equilibrium q₀ solves the equations of motion at rest with zero inputs,
//! `∂V/∂q(q₀) = Q(q₀, u = 0, d = 0)`: gravity gives the constant terms, q₀ the static
//! deflections. Newton's method finds it (one step for a linear model; a spec written with
//! `sin(theta)` takes a few). The matrices are the Jacobians of the residuals
//! `rᵢ = lhsᵢ − Qᵢ` at that point,
//!
//! ```text
//! M = ∂r/∂q̈,  C = ∂r/∂q̇,  K = ∂r/∂q,  F = −∂r/∂u,  G = −∂r/∂d,  G_rate = −∂r/∂ḋ,
//! M·δq̈ + C·δq̇ + K·δq = F·u + G·d + G_rate·ḋ,
//! ```
//!
//! so gravity stays out of them. Entries are symbolic in the parameters (for a nonlinear model
//! the equilibrium values of the coordinates appear in them as numbers) and numeric.

use super::error::ModelError;
use super::lagrange::EquationsOfMotion;
use super::model::{Model, highest_state_space_order};
use crate::expr::calculus::sparse_gradient;
use crate::expr::node::symbol_bit;
use crate::expr::{Atom, Expr, Number, Symbol, SymbolKind, budget, partial};
use crate::spec::Location;
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// A matrix of symbolic entries, row-major.
pub type SymbolicMatrix = Vec<Vec<Expr>>;

/// The linearized equations of motion.
#[derive(Clone, Debug)]
pub struct LinearModel {
    /// Static equilibrium q₀ (the static deflections), one value per coordinate.
    pub equilibrium: Vec<f64>,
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

/// Newton iterations allowed for the static equilibrium.
const MAX_NEWTON_STEPS: usize = 60;

/// Linearizes the equations of motion of `model` about its static equilibrium.
pub fn linearize(model: &Model, eom: &EquationsOfMotion) -> Result<LinearModel, ModelError> {
    let table = &model.table;
    // Residuals with definitions expanded and products multiplied out: a sum of monomials for a
    // linear model, which the one-pass gradient differentiates term by term. Each element's
    // part is expanded on its own, so an error can point at the element.
    let parts = expanded_parts(model, eom)?;
    let mut expanded = Vec::with_capacity(parts.len());
    for (i, parts) in parts.iter().enumerate() {
        let residual = Expr::sum(parts.iter().map(|p| p.expr.clone()));
        budget::check(&residual).map_err(|why| ModelError::Unsupported {
            location: model.coordinates[i].location.clone(),
            message: format!(
                "the equation of motion of `{}` is too large: {why}",
                model.coordinates[i].name
            ),
        })?;
        expanded.push(residual);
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

    // One sparse gradient pass per residual by every atom, then split into the matrices.
    let groups: [&[Atom]; 6] = [
        &accelerations,
        &velocities,
        &coordinates,
        &controls,
        &disturbances,
        &rates,
    ];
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
    let gradients: Vec<Vec<(usize, Expr)>> = expanded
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
    let stiffness_in_q = jacobian(2, 1);
    let equilibrium = static_equilibrium(model, &expanded, &stiffness_in_q, &parts)?;

    // Entries of a linear model hold parameters only; the others get the operating point.
    let time_varying_bits = (0..table.len() as u32)
        .map(Symbol)
        .filter(|s| table.kind(*s) != SymbolKind::Parameter)
        .fold(0u64, |mask, s| mask | symbol_bit(s));
    let at_rest = |e: &Expr| -> Expr {
        if e.mask() & time_varying_bits == 0 {
            return e.clone();
        }
        let substituted = e.substitute(&|a| match table.kind(a.symbol) {
            SymbolKind::Parameter => None,
            SymbolKind::Coordinate if a.order == 0 => {
                let value = model.coordinate_index(a).map_or(0.0, |i| equilibrium[i]);
                Some(if value == 0.0 {
                    Expr::zero()
                } else {
                    Expr::num(Number::Float(value))
                })
            }
            _ => Some(Expr::zero()),
        });
        // Substituting numbers does not make an expanded entry larger, so this multiplies
        // out within the budgets the residual passed; an entry that still fails keeps its
        // substituted form, which has the same value.
        substituted.expand().unwrap_or(substituted)
    };
    let at_operating_point = |m: SymbolicMatrix| -> SymbolicMatrix {
        m.into_iter()
            .map(|row| {
                row.iter()
                    .map(|e| if e.is_zero() { e.clone() } else { at_rest(e) })
                    .collect()
            })
            .collect()
    };
    let m_sym = at_operating_point(jacobian(0, 1));
    let c_sym = at_operating_point(jacobian(1, 1));
    let k_sym = at_operating_point(stiffness_in_q);
    let f_sym = at_operating_point(jacobian(3, -1));
    let g_sym = at_operating_point(jacobian(4, -1));
    let g_rate_sym = at_operating_point(jacobian(5, -1));

    let numeric = |m: &SymbolicMatrix, cols: usize| -> DMatrix<f64> {
        DMatrix::from_fn(m.len(), cols, |i, j| {
            if m[i][j].is_zero() {
                0.0
            } else {
                model.evaluate_expanded(&m[i][j], &|_| 0.0)
            }
        })
    };
    let n = coordinates.len();
    let linear = LinearModel {
        equilibrium: equilibrium.clone(),
        m: numeric(&m_sym, n),
        c: numeric(&c_sym, n),
        k: numeric(&k_sym, n),
        f: numeric(&f_sym, controls.len()),
        g: numeric(&g_sym, disturbances.len()),
        g_rate: numeric(&g_rate_sym, disturbances.len()),
        m_sym,
        c_sym,
        k_sym,
        f_sym,
        g_sym,
        g_rate_sym,
    };
    check_finite(model, &linear, &parts, &groups, &at_rest)?;
    Ok(linear)
}

/// A part of an expanded residual and where it comes from.
struct Part {
    expr: Expr,
    origin: Location,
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

/// Solves the static equations `r(q) = 0` (at rest, zero inputs) by Newton's method; the
/// residuals and their Jacobian have their definitions expanded.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn static_equilibrium(
    model: &Model,
    residuals: &[Expr],
    jacobian: &[Vec<Expr>],
    parts: &[Vec<Part>],
) -> Result<Vec<f64>, ModelError> {
    let n = model.coordinates.len();
    let evaluate_at = |q: &DVector<f64>, e: &Expr| {
        if e.is_zero() {
            return 0.0;
        }
        model.evaluate_expanded(e, &|a| match (model.coordinate_index(a), a.order) {
            (Some(i), 0) => q[i],
            _ => 0.0,
        })
    };
    let mut q = DVector::zeros(n);
    let force_scale =
        1.0 + DVector::from_iterator(n, residuals.iter().map(|r| evaluate_at(&q, r))).amax();
    let tolerance = 1e-9 * force_scale;
    for _ in 0..MAX_NEWTON_STEPS {
        let r = DVector::from_iterator(n, residuals.iter().map(|e| evaluate_at(&q, e)));
        if let Some(i) = r.iter().position(|v| !v.is_finite()) {
            // The part of equation i that is not finite there, by itself.
            let culprit = parts[i]
                .iter()
                .find(|p| !evaluate_at(&q, &p.expr).is_finite());
            return Err(ModelError::Unsupported {
                location: culprit
                    .map_or(&model.coordinates[i].location, |p| &p.origin)
                    .clone(),
                message: format!(
                    "the static equation of `{}` is not finite at {}: {} (a division by a \
                     parameter that is zero, ln(0), ...); expected finite forces at rest \
                     (check the parameter values)",
                    model.coordinates[i].name,
                    describe_point(model, &q),
                    if culprit.is_some() {
                        "this term evaluates to an infinite or undefined value"
                    } else {
                        "its terms cancel to an undefined value"
                    }
                ),
            });
        }
        if r.amax() <= tolerance {
            return Ok(q
                .iter()
                .map(|v| if v.abs() < 1e-15 { 0.0 } else { *v })
                .collect());
        }
        let k = DMatrix::from_fn(n, n, |i, j| evaluate_at(&q, &jacobian[i][j]));
        if let Some(index) = k.iter().position(|v| !v.is_finite()) {
            let (i, j) = (index % n, index / n);
            let by = Atom::of(model.coordinates[j].symbol);
            let culprit = parts[i]
                .iter()
                .find(|p| !evaluate_at(&q, &partial(&p.expr, by, &model.table)).is_finite());
            return Err(ModelError::Unsupported {
                location: culprit
                    .map_or(&model.coordinates[i].location, |p| &p.origin)
                    .clone(),
                message: format!(
                    "the static equation of `{}` has no finite derivative by `{}` at {} (a term \
                     like √x or x^(1/3) at x = 0, or a division by a parameter that is zero); \
                     expected equations that are smooth there",
                    model.coordinates[i].name,
                    model.coordinates[j].name,
                    describe_point(model, &q),
                ),
            });
        }
        // LU is enough when K is regular; the least-squares step is for singular K, also when
        // rounding makes it regular in floating point (a pivot of some ε·‖K‖: with a = 0.1,
        // k·a·a − (k·a)²/k is 2e-16, not 0) and LU would return a step of 10¹⁶ that balances
        // the rounding, not the forces.
        let lu = k.clone().lu();
        let step = match lu.solve(&(-&r)) {
            Some(step) if step.iter().all(|v| v.is_finite()) && !nearly_singular(&lu.u()) => step,
            _ => least_squares(&k, &(-&r)),
        };
        // If the step does not reduce the residual the unbalanced force lies in the null space
        // of K: nothing holds the system against it.
        let next = &q + &step;
        let r_next = DVector::from_iterator(n, residuals.iter().map(|e| evaluate_at(&next, e)));
        // Negated so that a NaN residual counts as "not reduced".
        if !(r_next.amax() < r.amax()) {
            let unbalanced: Vec<usize> = (0..n).filter(|i| r_next[*i].abs() > tolerance).collect();
            let first = unbalanced.first().copied().unwrap_or(0);
            let names: Vec<String> = unbalanced
                .iter()
                .map(|&i| format!("`{}` ({:.6e})", model.coordinates[i].name, -r_next[i]))
                .collect();
            return Err(ModelError::NoEquilibrium {
                location: model.coordinates[first].location.clone(),
                message: format!(
                    "no static equilibrium: the constant forces on {} are not balanced by any \
                     spring (the potential energy has no stationary point); expected springs \
                     that hold every coordinate gravity or a constant force acts on",
                    if names.is_empty() {
                        "the coordinates".to_string()
                    } else {
                        names.join(", ")
                    }
                ),
            });
        }
        q = next;
    }
    let r = DVector::from_iterator(n, residuals.iter().map(|e| evaluate_at(&q, e)));
    Err(ModelError::NoEquilibrium {
        location: model.coordinates[r.iamax()].location.clone(),
        message: format!(
            "no static equilibrium found: Newton's method did not converge in {MAX_NEWTON_STEPS} \
             steps (the largest unbalanced force is on this coordinate); expected a potential \
             energy with a stationary point near the free lengths"
        ),
    })
}

/// `z_s = 0, z_u = -0.01` for a message (at most 4 coordinates named).
fn describe_point(model: &Model, q: &DVector<f64>) -> String {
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

/// Whether the triangular factor `u` of an LU factorization with partial pivoting has a pivot
/// at the rounding level of the largest one, below the rank threshold of [`least_squares`].
fn nearly_singular(u: &DMatrix<f64>) -> bool {
    let pivots = u.diagonal().map(f64::abs);
    pivots.min() <= SINGULAR_VALUE_THRESHOLD * pivots.max()
}

/// Singular values (and LU pivots) below this fraction of the largest count as zero.
const SINGULAR_VALUE_THRESHOLD: f64 = 1e-12;

/// The minimum-norm least-squares solution of `k·x = b`, with the singular values of `k` below
/// [`SINGULAR_VALUE_THRESHOLD`] of the largest counted as zero, by faer's SVD
/// ([`crate::decompose`]; nalgebra 0.35's returns a wrong decomposition for some matrices, among
/// them stiffness matrices of a few springs, and Newton's method, refining with it, then
/// stopped short of the equilibrium). Zero (no step) if the SVD fails (non-finite entries,
/// which the caller rejects before, or no convergence): the caller then reports no equilibrium.
fn least_squares(k: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let b = DMatrix::from_column_slice(b.len(), 1, b.as_slice());
    crate::decompose::least_squares(k, &b, SINGULAR_VALUE_THRESHOLD)
        .map_or_else(|| DVector::zeros(k.ncols()), |x| x.column(0).into_owned())
}

/// Every entry of M, C, K, F, G and G_rate finite, or an error at the element whose term has
/// no finite derivative at the operating point (`√f` at f = 0: the linearization does not
/// exist there).
fn check_finite(
    model: &Model,
    linear: &LinearModel,
    parts: &[Vec<Part>],
    groups: &[&[Atom]; 6],
    at_rest: &dyn Fn(&Expr) -> Expr,
) -> Result<(), ModelError> {
    let matrices = [
        ("M", &linear.m, groups[0]),
        ("C", &linear.c, groups[1]),
        ("K", &linear.k, groups[2]),
        ("F", &linear.f, groups[3]),
        ("G", &linear.g, groups[4]),
        ("G_rate", &linear.g_rate, groups[5]),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_squares_solves_a_nonsymmetric_system() {
        #[rustfmt::skip]
        let k = DMatrix::from_row_slice(3, 3, &[
            4.0, -1.0, 0.5,
            2.0, 3.0, -1.0,
            0.0, 1.5, 5.0,
        ]);
        let b = DVector::from_row_slice(&[1.0, -2.0, 3.0]);
        let x = least_squares(&k, &b);
        assert!((&k * &x - &b).amax() <= 1e-14, "{x}");
    }

    #[test]
    fn least_squares_gives_the_minimum_norm_solution_of_a_singular_system() {
        // K = [[1, 1], [1, 1]]: the least-squares solutions of K x = (2, 0) are x1 + x2 = 1;
        // the shortest is (1/2, 1/2).
        let k = DMatrix::from_element(2, 2, 1.0);
        let x = least_squares(&k, &DVector::from_row_slice(&[2.0, 0.0]));
        assert!(
            (x[0] - 0.5).abs() <= 1e-15 && (x[1] - 0.5).abs() <= 1e-15,
            "{x}"
        );
        assert_eq!(least_squares(&DMatrix::zeros(2, 2), &x), DVector::zeros(2));
    }
}
