//! Phase 4: first-order state-space form and output matrices.
//!
//! With x = [q; q̇] and M invertible,
//!
//! ```text
//! ẋ = A x + B u + E w,   A = [0 I; −M⁻¹K −M⁻¹C],  B = [0; M⁻¹F],  E = [0; M⁻¹[G G_rate]],
//! ```
//!
//! where w = d, extended by the road rates ḋ (named `zr_RL_dot`, …) when G_rate ≠ 0 (tyre
//! damping) or an output uses them. Outputs are linearized the same way; an output that uses
//! q̈ is resolved through the equations of motion, q̈ = M⁻¹(F u + G d + G_rate ḋ − K q − C q̇),
//! which is what gives accelerations their feedthrough D terms.

use super::error::ModelError;
use super::linearize::LinearModel;
use super::model::{Model, OutputInfo};
use crate::expr::{Atom, Expr, partial};
use nalgebra::{DMatrix, stack};

/// Output matrices y = C x + D_u u + D_w w.
#[derive(Clone, Debug)]
pub struct OutputMatrices {
    /// Output names.
    pub names: Vec<String>,
    /// State matrix C.
    pub c: DMatrix<f64>,
    /// Control feedthrough.
    pub d_u: DMatrix<f64>,
    /// Disturbance feedthrough (columns as in [`StateSpace::disturbance_names`]).
    pub d_w: DMatrix<f64>,
}

/// The linear state-space model.
#[derive(Clone, Debug)]
pub struct StateSpace {
    /// Names of the states: the coordinates, then their rates (`z_s_dot`, …).
    pub state_names: Vec<String>,
    /// Names of the controls.
    pub control_names: Vec<String>,
    /// Names of the disturbance vector w: the disturbances, then their rates if used.
    pub disturbance_names: Vec<String>,
    /// Whether w includes the disturbance rates.
    pub includes_rates: bool,
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Control input matrix.
    pub b: DMatrix<f64>,
    /// Disturbance input matrix.
    pub e: DMatrix<f64>,
    /// Performance outputs z = C_z x + D_zu u + D_zd w.
    pub performance: OutputMatrices,
    /// Measured outputs y = C_y x + D_yu u + D_yd w.
    pub measured: OutputMatrices,
}

/// Builds A, B, E and the output matrices.
pub fn state_space(model: &Model, linear: &LinearModel) -> Result<StateSpace, ModelError> {
    let n = model.coordinates.len();
    let m_inverse = invert_mass_matrix(model, &linear.m)?;
    let output_jacobians = |outputs: &[OutputInfo]| -> Vec<OutputJacobian> {
        outputs
            .iter()
            .map(|o| OutputJacobian::of(model, linear, &o.expr))
            .collect()
    };
    let performance_jacobians = output_jacobians(&model.performance_outputs);
    let measured_jacobians = output_jacobians(&model.measured_outputs);
    let outputs_use_rates = performance_jacobians
        .iter()
        .chain(&measured_jacobians)
        .any(|j| j.by_rate.iter().any(|v| *v != 0.0));
    let includes_rates = outputs_use_rates || linear.g_rate.iter().any(|v| *v != 0.0);
    let disturbance_input = if includes_rates {
        stack![&linear.g, &linear.g_rate]
    } else {
        linear.g.clone()
    };

    let a = stack![
        0, DMatrix::identity(n, n);
        -&m_inverse * &linear.k, -&m_inverse * &linear.c
    ];
    // [0; lower]: the inputs act on the accelerations only.
    let below_zeros = |lower: DMatrix<f64>| stack![DMatrix::zeros(n, lower.ncols()); lower];
    let b = below_zeros(&m_inverse * &linear.f);
    let e = below_zeros(&m_inverse * &disturbance_input);

    let resolve = |outputs: &[OutputInfo], jacobians: &[OutputJacobian]| -> OutputMatrices {
        let rows = outputs.len();
        let nu = linear.f.ncols();
        let nw = disturbance_input.ncols();
        let mut c = DMatrix::zeros(rows, 2 * n);
        let mut d_u = DMatrix::zeros(rows, nu);
        let mut d_w = DMatrix::zeros(rows, nw);
        for (row, j) in jacobians.iter().enumerate() {
            // q̈ = M⁻¹(F u + W w − K q − C q̇): fold the acceleration part into the rest.
            let by_acceleration = DMatrix::from_row_slice(1, n, &j.by_acceleration) * &m_inverse;
            let position =
                DMatrix::from_row_slice(1, n, &j.by_position) - &by_acceleration * &linear.k;
            let velocity =
                DMatrix::from_row_slice(1, n, &j.by_velocity) - &by_acceleration * &linear.c;
            c.view_mut((row, 0), (1, n)).copy_from(&position);
            c.view_mut((row, n), (1, n)).copy_from(&velocity);
            d_u.row_mut(row).copy_from(
                &(DMatrix::from_row_slice(1, nu, &j.by_control) + &by_acceleration * &linear.f),
            );
            let mut direct = j.by_disturbance.clone();
            if includes_rates {
                direct.extend_from_slice(&j.by_rate);
            }
            d_w.row_mut(row).copy_from(
                &(DMatrix::from_row_slice(1, nw, &direct) + &by_acceleration * &disturbance_input),
            );
        }
        OutputMatrices {
            names: outputs.iter().map(|o| o.name.clone()).collect(),
            c,
            d_u,
            d_w,
        }
    };
    let performance = resolve(&model.performance_outputs, &performance_jacobians);
    let measured = resolve(&model.measured_outputs, &measured_jacobians);
    check_finite_dynamics(model, &[("A", &a), ("B", &b), ("E", &e)])?;
    check_finite_outputs(&model.performance_outputs, &performance, "z")?;
    check_finite_outputs(&model.measured_outputs, &measured, "y")?;

    let mut state_names: Vec<String> = model.coordinates.iter().map(|c| c.name.clone()).collect();
    state_names.extend(model.coordinates.iter().map(|c| format!("{}_dot", c.name)));
    let mut disturbance_names: Vec<String> =
        model.disturbances.iter().map(|d| d.name.clone()).collect();
    if includes_rates {
        disturbance_names.extend(model.disturbances.iter().map(|d| format!("{}_dot", d.name)));
    }
    Ok(StateSpace {
        state_names,
        control_names: model.controls.iter().map(|c| c.name.clone()).collect(),
        disturbance_names,
        includes_rates,
        a,
        b,
        e,
        performance,
        measured,
    })
}

/// A, B and E finite (M, C, K, F, G are, and M is well conditioned, so only an overflow of
/// huge parameter values gets here); located at the coordinate of the first bad row.
fn check_finite_dynamics(
    model: &Model,
    matrices: &[(&str, &DMatrix<f64>)],
) -> Result<(), ModelError> {
    let n = model.coordinates.len();
    for (name, m) in matrices {
        if let Some(index) = m.iter().position(|v| !v.is_finite()) {
            let row = index % m.nrows();
            return Err(ModelError::Unsupported {
                location: model.coordinates[row % n].location.clone(),
                message: format!(
                    "entry ({}, {}) of {name} is not finite (the equation of `{}` overflows \
                     with these parameter values); expected parameter values of a physical size",
                    row + 1,
                    index / m.nrows() + 1,
                    model.coordinates[row % n].name
                ),
            });
        }
    }
    Ok(())
}

/// Every entry of an output's rows of C and D finite, or an error at the output: `√(der(z_s))`
/// has no derivative at rest, `1.7e38/f` none at f = 0. (They gave `inf` in the matrices and
/// `null` in the JSON, and `generate` and `build` aborted later.)
fn check_finite_outputs(
    outputs: &[OutputInfo],
    matrices: &OutputMatrices,
    letter: &str,
) -> Result<(), ModelError> {
    for (row, output) in outputs.iter().enumerate() {
        let rows = [
            (format!("C_{letter}"), matrices.c.row(row)),
            (format!("D_{letter}u"), matrices.d_u.row(row)),
            (format!("D_{letter}d"), matrices.d_w.row(row)),
        ];
        for (name, values) in rows {
            if let Some(column) = values.iter().position(|v| !v.is_finite()) {
                return Err(ModelError::Unsupported {
                    location: output.location.clone(),
                    message: format!(
                        "output `{}`: entry ({}, {}) of {name} is not finite: the output has no \
                         finite derivative at the operating point (rest, zero inputs), e.g. √x \
                         or 1/x at x = 0; expected an output that is smooth there",
                        output.name,
                        row + 1,
                        column + 1
                    ),
                });
            }
        }
    }
    Ok(())
}

/// M⁻¹, or an error at the first coordinate without inertia (or, for a singular M whose
/// rows are all non-zero, at the coordinate that moves most in its null space).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn invert_mass_matrix(model: &Model, m: &DMatrix<f64>) -> Result<DMatrix<f64>, ModelError> {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    let massless: Vec<usize> = (0..m.nrows())
        .filter(|i| m.row(*i).amax() <= 1e-12 * scale)
        .collect();
    if let Some(&first) = massless.first() {
        let names: Vec<String> = massless
            .iter()
            .map(|i| format!("`{}`", model.coordinates[*i].name))
            .collect();
        return Err(ModelError::SingularMass {
            location: model.coordinates[first].location.clone(),
            message: format!(
                "singular mass matrix: no kinetic energy depends on the rate of {}; expected a \
                 mass or inertia on every coordinate",
                names.join(", ")
            ),
        });
    }
    let svd = crate::decompose::svd(m);
    let condition = svd.as_ref().map_or(f64::NAN, |s| {
        s.singular_values.max() / s.singular_values.min()
    });
    // Negated so that a NaN condition number counts as singular.
    if !(condition < 1e12) {
        // The right singular vector of the smallest singular value: the motion without inertia.
        let culprit = svd
            .map(|s| s.v.column(s.v.ncols() - 1).iamax())
            .unwrap_or(0);
        return Err(ModelError::SingularMass {
            location: model.coordinates[culprit].location.clone(),
            message: format!(
                "singular mass matrix (condition number {condition:.3e}): the kinetic energy does \
                 not determine every coordinate's acceleration (this one's least); expected \
                 independent masses or inertias"
            ),
        });
    }
    m.clone()
        .try_inverse()
        .ok_or_else(|| ModelError::SingularMass {
            location: model.coordinates[0].location.clone(),
            message: "singular mass matrix; expected independent masses or inertias".into(),
        })
}

/// Numeric Jacobian of one output by every kind of atom, at the operating point.
struct OutputJacobian {
    by_position: Vec<f64>,
    by_velocity: Vec<f64>,
    by_acceleration: Vec<f64>,
    by_control: Vec<f64>,
    by_disturbance: Vec<f64>,
    by_rate: Vec<f64>,
}

impl OutputJacobian {
    fn of(model: &Model, linear: &LinearModel, output: &Expr) -> OutputJacobian {
        let output = model.table.expand_definitions(output);
        let contained = output.atoms();
        let at_point = |a: Atom| linear.point.value(model, a).unwrap_or(0.0);
        let derivative = |a: Atom| {
            if !contained.contains(&a) {
                return 0.0;
            }
            model.evaluate_expanded(&partial(&output, a, &model.table), &at_point)
        };
        let coordinates = || model.coordinates.iter().map(|c| Atom::of(c.symbol));
        OutputJacobian {
            by_position: coordinates().map(derivative).collect(),
            by_velocity: coordinates()
                .map(|a| derivative(a.differentiated()))
                .collect(),
            by_acceleration: coordinates()
                .map(|a| derivative(a.differentiated().differentiated()))
                .collect(),
            by_control: model
                .controls
                .iter()
                .map(|c| derivative(Atom::of(c.symbol)))
                .collect(),
            by_disturbance: model
                .disturbances
                .iter()
                .map(|d| derivative(Atom::of(d.symbol)))
                .collect(),
            by_rate: model
                .disturbances
                .iter()
                .map(|d| derivative(Atom::of(d.symbol).differentiated()))
                .collect(),
        }
    }
}
