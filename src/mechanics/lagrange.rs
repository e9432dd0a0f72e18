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

/// One equation of motion: `lhs = rhs`, with `lhs` the energy part and `rhs = Qᵢ`.
#[derive(Clone, Debug)]
pub struct Equation {
    /// Index of the coordinate.
    pub coordinate: usize,
    /// `d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q + ∂D/∂q̇`.
    pub lhs: Expr,
    /// The generalized force `Qᵢ`.
    pub rhs: Expr,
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
        let position = |i: usize| Atom::of(model.coordinates[i].symbol);
        let velocity = |i: usize| position(i).differentiated();
        for term in &model.kinetic {
            for i in model.coordinates_in(term) {
                let momentum = partial(term, velocity(i), table);
                lhs[i].push(time_derivative(&momentum, table));
                lhs[i].push(-partial(term, position(i), table));
            }
        }
        for term in &model.potential {
            for i in model.coordinates_in(term) {
                lhs[i].push(partial(term, position(i), table));
            }
        }
        for term in &model.dissipation {
            for i in model.coordinates_in(term) {
                lhs[i].push(partial(term, velocity(i), table));
            }
        }
        for actuator in &model.actuators {
            for i in model.coordinates_in(&actuator.along) {
                rhs[i].push(&actuator.force * partial(&actuator.along, position(i), table));
            }
        }
        for (i, force) in &model.raw_forces {
            rhs[*i].push(force.clone());
        }
        let equations = lhs
            .into_iter()
            .zip(rhs)
            .enumerate()
            .map(|(coordinate, (l, r))| Equation {
                coordinate,
                lhs: Expr::sum(l),
                rhs: Expr::sum(r),
            })
            .collect();
        EquationsOfMotion { equations }
    }
}
