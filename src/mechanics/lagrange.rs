//! Phase 2: the Euler–Lagrange equations (eq. 1 of the paper),
//!
//! ```text
//! d/dt ∂L/∂q̇ᵢ − ∂L/∂qᵢ + ∂D/∂q̇ᵢ = Qᵢ,   L = T − V,
//! ```
//!
//! one per generalized coordinate, symbolic in the parameters. Definitions (the paper's z1…z9)
//! stay folded, so an equation reads like eq. 16–23: `k_s*z1*w1 + ...`. Generalized forces come
//! from actuators by virtual work, `Qᵢ = Σ f·∂s/∂qᵢ`, plus raw `[generalized_forces]`.
//!
//! Every energy term is differentiated only by the coordinates it contains, so deriving costs
//! about as much as the energy has terms.

use super::model::Model;
use crate::expr::{Atom, Expr, partial, time_derivative};
use crate::spec::Location;

/// A part of an equation's residual and the spec expression it comes from.
#[derive(Clone, Debug)]
pub struct Contribution {
    /// The part of `lhs − rhs` (a generalized force enters negated).
    pub expr: Expr,
    /// Where the energy term or force it comes from is written.
    pub origin: Location,
}

/// One equation of motion: `lhs = rhs`, with `lhs` the energy part and `rhs = Qᵢ`.
#[derive(Clone, Debug)]
pub struct Equation {
    /// Index of the coordinate.
    pub coordinate: usize,
    /// `d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q + ∂D/∂q̇`.
    pub lhs: Expr,
    /// The generalized force `Qᵢ`.
    pub rhs: Expr,
    /// The residual `lhs − rhs` split by the element (or energy string, or force) each part
    /// comes from, so that an error in a later phase can point at the element responsible.
    pub contributions: Vec<Contribution>,
}

impl Equation {
    /// `lhs − rhs`, which is zero along every motion.
    pub fn residual(&self) -> Expr {
        &self.lhs - &self.rhs
    }
}

/// The equations of motion of a model, in coordinate order.
#[derive(Clone, Debug)]
pub struct EquationsOfMotion {
    /// One equation per coordinate.
    pub equations: Vec<Equation>,
}

impl EquationsOfMotion {
    /// Applies the Euler–Lagrange equation to every coordinate of `model`.
    pub fn derive(model: &Model) -> EquationsOfMotion {
        let n = model.coordinates.len();
        let table = &model.table;
        let mut lhs: Vec<Vec<Expr>> = vec![Vec::new(); n];
        let mut rhs: Vec<Vec<Expr>> = vec![Vec::new(); n];
        let mut contributions: Vec<Vec<Contribution>> = vec![Vec::new(); n];
        let mut add = |i: usize, side: &mut Vec<Vec<Expr>>, expr: Expr, sign: i128, origin| {
            contributions[i].push(Contribution {
                expr: expr.scale(crate::expr::Number::int(sign)),
                origin,
            });
            side[i].push(expr);
        };
        let position = |i: usize| Atom::of(model.coordinates[i].symbol);
        let velocity = |i: usize| position(i).differentiated();
        for term in &model.kinetic {
            for i in model.coordinates_in(&term.expr) {
                let momentum = partial(&term.expr, velocity(i), table);
                let part =
                    time_derivative(&momentum, table) - partial(&term.expr, position(i), table);
                add(i, &mut lhs, part, 1, term.origin.clone());
            }
        }
        for term in &model.potential {
            for i in model.coordinates_in(&term.expr) {
                add(
                    i,
                    &mut lhs,
                    partial(&term.expr, position(i), table),
                    1,
                    term.origin.clone(),
                );
            }
        }
        for term in &model.dissipation {
            for i in model.coordinates_in(&term.expr) {
                add(
                    i,
                    &mut lhs,
                    partial(&term.expr, velocity(i), table),
                    1,
                    term.origin.clone(),
                );
            }
        }
        for actuator in &model.actuators {
            for i in model.coordinates_in(&actuator.along) {
                let force = &actuator.force * partial(&actuator.along, position(i), table);
                add(i, &mut rhs, force, -1, actuator.origin.clone());
            }
        }
        for (i, force) in &model.raw_forces {
            add(*i, &mut rhs, force.expr.clone(), -1, force.origin.clone());
        }
        let equations = lhs
            .into_iter()
            .zip(rhs)
            .zip(contributions)
            .enumerate()
            .map(|(coordinate, ((l, r), contributions))| Equation {
                coordinate,
                lhs: Expr::sum(l),
                rhs: Expr::sum(r),
                contributions,
            })
            .collect();
        EquationsOfMotion { equations }
    }
}
