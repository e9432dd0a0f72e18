//! Phase 4: first-order state-space form and output matrices, symbolic
//! ([`SymbolicStateSpace`], which codegen prints) and numeric ([`NumericStateSpace`], its evaluation
//! at the parameters).
//!
//! With x = [q; q̇] and M invertible,
//!
//! ```text
//! ẋ = A x + B u + E w,   A = [0 I; M⁻¹(−K) M⁻¹(−C)],  B = [0; M⁻¹F],  E = [0; M⁻¹W],
//! ```
//!
//! i.e. the lower rows of [A B E] are M⁻¹R with R = [−K −C F W]. w = d, extended by the road
//! rates ḋ (named `zr_RL_dot`, …) when G_rate, an output or the nonlinear equations depend on
//! them; then W = [G G_rate], else W = G. The symbolic form decides this structurally (a
//! parameter whose default is 0 still brings its columns, so generated code can set it); its
//! evaluation keeps the ḋ columns only when they are non-zero at the parameters evaluated at.
//! Outputs are linearized the same way; an output that uses q̈ is resolved through the
//! equations of motion, q̈ = M⁻¹(F u + W w − K q − C q̇), which is what gives accelerations
//! their feedthrough D terms.

use super::error::ModelError;
use super::lagrange::EquationsOfMotion;
use super::linearize::{LinearModel, Linearization, SymbolicMatrix};
use super::model::{Model, OutputInfo};
use crate::expr::{Atom, Expr, Node, Symbol, partial};
use nalgebra::{DMatrix, stack};
use std::collections::BTreeSet;

/// Output matrices y = C x + D_u u + D_w w.
#[derive(Clone, Debug)]
pub struct OutputMatrices {
    /// Output names.
    pub names: Vec<String>,
    /// State matrix C.
    pub c: DMatrix<f64>,
    /// Control feedthrough.
    pub d_u: DMatrix<f64>,
    /// Disturbance feedthrough (columns as in [`NumericStateSpace::disturbance_names`]).
    pub d_w: DMatrix<f64>,
}

/// The linear state-space model of a derivation, evaluated at parameter values: A, B, E and
/// the output matrices with the names of the states, controls and disturbances (the
/// control layer's unnamed (A, B, C, D) is [`crate::control::StateSpace`]).
#[derive(Clone, Debug)]
pub struct NumericStateSpace {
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

impl NumericStateSpace {
    /// The names of the disturbances themselves (the prescribed displacements, e.g. the road
    /// heights), without their rates: the first columns of w, all of them unless
    /// [`includes_rates`](Self::includes_rates). Code that works per disturbance (one road
    /// filter, one input group of each) counts these, not [`disturbance_names`](Self::disturbance_names).
    pub fn disturbance_displacements(&self) -> &[String] {
        let n = if self.includes_rates {
            self.disturbance_names.len() / 2
        } else {
            self.disturbance_names.len()
        };
        &self.disturbance_names[..n]
    }
}

/// The first-order form symbolic in the parameters: what [`NumericStateSpace`] is the evaluation
/// of, and what the generated code prints (see the module documentation).
///
/// The operating point's values (q₀, u₀, d₀) are substituted, so the entries hold
/// parameters only. M⁻¹ is not formed symbolically: the evaluation inverts the evaluated M,
/// and codegen divides by a diagonal M or solves M·L = R in the generated code.
#[derive(Clone, Debug)]
pub struct SymbolicStateSpace {
    /// Number of coordinates n.
    pub nq: usize,
    /// Number of controls.
    pub nu: usize,
    /// Number of disturbances in the spec (w has twice as many with the rates).
    pub nd: usize,
    /// M at the operating point, n × n.
    pub mass: SymbolicMatrix,
    /// R = [−K −C F W], n × (2n + nu + nw), with W = [G G_rate] when
    /// [`rates_in_w`](Self::rates_in_w), else G: the lower rows of [A B E] are M⁻¹R.
    pub rhs: SymbolicMatrix,
    /// Whether w carries ḋ because something depends on it *structurally* (an entry of
    /// G_rate, an output, or the nonlinear equations): a tyre damping whose default is 0 still
    /// brings its ḋ columns, so that setting it in generated parameters works. The evaluation
    /// drops the ḋ columns when they are all zero at the parameters evaluated at (see
    /// [`NumericStateSpace::includes_rates`]).
    pub rates_in_w: bool,
    /// Performance outputs z, linearized.
    pub performance: Vec<SymbolicOutput>,
    /// Measured outputs y, linearized.
    pub measured: Vec<SymbolicOutput>,
    /// The residuals of the equations of motion, definitions expanded (not multiplied out),
    /// in absolute coordinates: what the generated nonlinear dynamics print.
    pub residuals: Vec<Expr>,
    /// Whether an expanded residual has a term that is not a parameter expression times at
    /// most one of q, q̇, q̈, u, d, ḋ (e.g. `sin(theta)`, `z*der(z)`).
    pub nonlinear: bool,
}

/// One output linearized about the operating point: its derivative by every kind of atom,
/// symbolic in the parameters. An output that uses q̈ is resolved through the equations of
/// motion when the matrices are formed.
#[derive(Clone, Debug)]
pub struct SymbolicOutput {
    /// Output name.
    pub name: String,
    /// ∂y/∂q.
    pub position: Vec<Expr>,
    /// ∂y/∂q̇.
    pub velocity: Vec<Expr>,
    /// ∂y/∂q̈.
    pub acceleration: Vec<Expr>,
    /// ∂y/∂u.
    pub control: Vec<Expr>,
    /// ∂y/∂d.
    pub disturbance: Vec<Expr>,
    /// ∂y/∂ḋ.
    pub rate: Vec<Expr>,
}

impl SymbolicOutput {
    /// `output` linearized: each derivative with `substitute` applied (the operating point's
    /// values put in), multiplied out.
    fn of(
        model: &Model,
        substitute: &dyn Fn(&Expr) -> Expr,
        output: &OutputInfo,
    ) -> SymbolicOutput {
        let expanded = model.table.expand_definitions(&output.expr);
        let contained = expanded.atoms();
        let derivative = |a: Atom| {
            if !contained.contains(&a) {
                return Expr::zero();
            }
            let substituted = substitute(&partial(&expanded, a, &model.table));
            // Substituting numbers does not make an expression larger, so this multiplies out
            // within the budgets the output passed; one that still fails keeps its substituted
            // form, which has the same value.
            substituted.expand().unwrap_or(substituted)
        };
        let coordinates = || model.coordinates.iter().map(|c| Atom::of(c.symbol));
        let disturbances = || model.disturbances.iter().map(|d| Atom::of(d.symbol));
        SymbolicOutput {
            name: output.name.clone(),
            position: coordinates().map(derivative).collect(),
            velocity: coordinates()
                .map(|a| derivative(a.differentiated()))
                .collect(),
            acceleration: coordinates()
                .map(|a| derivative(a.differentiated().differentiated()))
                .collect(),
            control: model
                .controls
                .iter()
                .map(|c| derivative(Atom::of(c.symbol)))
                .collect(),
            disturbance: disturbances().map(derivative).collect(),
            rate: disturbances()
                .map(|a| derivative(a.differentiated()))
                .collect(),
        }
    }

    /// The direct derivative by the entry `column` of [q q̇ u w] (w with rates when
    /// `rates_in_w`), before the q̈ part is resolved.
    pub fn direct(&self, column: usize) -> &Expr {
        let n = self.position.len();
        let nu = self.control.len();
        let nd = self.disturbance.len();
        match column {
            j if j < n => &self.position[j],
            j if j < 2 * n => &self.velocity[j - n],
            j if j < 2 * n + nu => &self.control[j - 2 * n],
            j if j < 2 * n + nu + nd => &self.disturbance[j - 2 * n - nu],
            j => &self.rate[j - 2 * n - nu - nd],
        }
    }
}

impl SymbolicStateSpace {
    /// The symbolic first-order form of `model` about `linear`'s operating point.
    pub(crate) fn of(
        model: &Model,
        equations: &EquationsOfMotion,
        linearization: &Linearization,
        linear: &LinearModel,
    ) -> SymbolicStateSpace {
        let matrices = [
            &linear.m_sym,
            &linear.c_sym,
            &linear.k_sym,
            &linear.f_sym,
            &linear.g_sym,
            &linear.g_rate_sym,
        ];
        SymbolicStateSpace::from_matrices(model, equations, linearization, matrices, &|e| {
            linear.point.substitute(model, e)
        })
    }

    /// The first-order form of M, C, K, F, G, G_rate (`matrices`, about an operating point),
    /// with the outputs linearized about the same point (`substitute` puts its values in).
    pub(crate) fn from_matrices(
        model: &Model,
        equations: &EquationsOfMotion,
        linearization: &Linearization,
        matrices: [&SymbolicMatrix; 6],
        substitute: &dyn Fn(&Expr) -> Expr,
    ) -> SymbolicStateSpace {
        let [m_sym, c_sym, k_sym, f_sym, g_sym, g_rate_sym] = matrices;
        let n = model.coordinates.len();
        let outputs = |list: &[OutputInfo]| -> Vec<SymbolicOutput> {
            list.iter()
                .map(|o| SymbolicOutput::of(model, substitute, o))
                .collect()
        };
        let performance = outputs(&model.performance_outputs);
        let measured = outputs(&model.measured_outputs);
        let residuals: Vec<Expr> = equations
            .equations
            .iter()
            .map(|e| model.table.expand_definitions(&e.residual()))
            .collect();
        let nonlinear = linearization
            .expanded_residuals()
            .iter()
            .any(|r| !is_linear(r, model));
        let rates: BTreeSet<Atom> = model
            .disturbances
            .iter()
            .map(|d| Atom::of(d.symbol).differentiated())
            .collect();
        let rates_in_w = !rates.is_empty()
            && (g_rate_sym.iter().flatten().any(|e| !e.is_zero())
                || performance
                    .iter()
                    .chain(&measured)
                    .any(|o| o.rate.iter().any(|e| !e.is_zero()))
                || (nonlinear
                    && residuals
                        .iter()
                        .any(|r| r.atoms().iter().any(|a| rates.contains(a)))));
        let rhs: SymbolicMatrix = (0..n)
            .map(|i| {
                let mut row: Vec<Expr> = Vec::new();
                row.extend(k_sym[i].iter().map(|e| -e));
                row.extend(c_sym[i].iter().map(|e| -e));
                row.extend(f_sym[i].iter().cloned());
                row.extend(g_sym[i].iter().cloned());
                if rates_in_w {
                    row.extend(g_rate_sym[i].iter().cloned());
                }
                row
            })
            .collect();
        SymbolicStateSpace {
            nq: n,
            nu: model.controls.len(),
            nd: model.disturbances.len(),
            mass: m_sym.clone(),
            rhs,
            rates_in_w,
            performance,
            measured,
            residuals,
            nonlinear,
        }
    }

    /// Entries of w: the disturbances, then their rates when [`rates_in_w`](Self::rates_in_w).
    pub fn nw(&self) -> usize {
        if self.rates_in_w {
            2 * self.nd
        } else {
            self.nd
        }
    }

    /// The numeric state space at the model's parameter values.
    pub fn evaluate(&self, model: &Model) -> Result<NumericStateSpace, ModelError> {
        self.evaluate_with(model, &|symbol| {
            model.parameter_value(symbol).unwrap_or(0.0)
        })
    }

    /// The numeric state space with each parameter at `parameter(symbol)`: M and R
    /// evaluated, M inverted (refused when singular), and the outputs' q̈ parts resolved
    /// through q̈ = M⁻¹(R·[q q̇ u w]). The ḋ columns are kept only when some entry of G_rate
    /// or of an output's ḋ derivative is non-zero at these values.
    pub fn evaluate_with(
        &self,
        model: &Model,
        parameter: &dyn Fn(Symbol) -> f64,
    ) -> Result<NumericStateSpace, ModelError> {
        let n = self.nq;
        let nu = self.nu;
        let nd = self.nd;
        // Every time-varying atom has its operating-point value already; none is left.
        let value = |e: &Expr| -> f64 {
            if e.is_zero() {
                0.0
            } else {
                e.eval(&|a| {
                    if a.order == 0 {
                        parameter(a.symbol)
                    } else {
                        0.0
                    }
                })
            }
        };
        let matrix = |m: &SymbolicMatrix, columns: std::ops::Range<usize>| {
            DMatrix::from_fn(m.len(), columns.len(), |i, j| {
                value(&m[i][columns.start + j])
            })
        };
        let mass = matrix(&self.mass, 0..n);
        let m_inverse = invert_mass_matrix(model, &mass)?;
        let stiffness = matrix(&self.rhs, 0..n);
        let damping = matrix(&self.rhs, n..2 * n);
        let control_input = matrix(&self.rhs, 2 * n..2 * n + nu);
        let structural_w = 2 * n + nu..2 * n + nu + self.nw();
        let rate_columns = 2 * n + nu + nd..structural_w.end;
        let values_of = |list: &[Expr]| list.iter().map(value).collect::<Vec<f64>>();
        let output_values = |outputs: &[SymbolicOutput]| -> Vec<NumericOutput> {
            outputs
                .iter()
                .map(|o| NumericOutput {
                    position: values_of(&o.position),
                    velocity: values_of(&o.velocity),
                    acceleration: values_of(&o.acceleration),
                    control: values_of(&o.control),
                    disturbance: values_of(&o.disturbance),
                    rate: values_of(&o.rate),
                })
                .collect()
        };
        let performance_values = output_values(&self.performance);
        let measured_values = output_values(&self.measured);
        let outputs_use_rates = performance_values
            .iter()
            .chain(&measured_values)
            .any(|o| o.rate.iter().any(|v| *v != 0.0));
        let rate_input = matrix(&self.rhs, rate_columns.clone());
        let includes_rates =
            self.rates_in_w && (outputs_use_rates || rate_input.iter().any(|v| *v != 0.0));
        let disturbance_input = if includes_rates {
            matrix(&self.rhs, structural_w)
        } else {
            matrix(&self.rhs, structural_w.start..rate_columns.start)
        };

        // R holds −K and −C, so the lower blocks of A are M⁻¹ times them.
        let a = stack![
            0, DMatrix::identity(n, n);
            &m_inverse * &stiffness, &m_inverse * &damping
        ];
        // [0; lower]: the inputs act on the accelerations only.
        let below_zeros = |lower: DMatrix<f64>| stack![DMatrix::zeros(n, lower.ncols()); lower];
        let b = below_zeros(&m_inverse * &control_input);
        let e = below_zeros(&m_inverse * &disturbance_input);

        let resolve = |outputs: &[SymbolicOutput], values: &[NumericOutput]| -> OutputMatrices {
            let rows = outputs.len();
            let nw = disturbance_input.ncols();
            let mut c = DMatrix::zeros(rows, 2 * n);
            let mut d_u = DMatrix::zeros(rows, nu);
            let mut d_w = DMatrix::zeros(rows, nw);
            for (row, j) in values.iter().enumerate() {
                // q̈ = M⁻¹(F u + W w − K q − C q̇): fold the acceleration part into the rest.
                let by_acceleration = DMatrix::from_row_slice(1, n, &j.acceleration) * &m_inverse;
                let position =
                    DMatrix::from_row_slice(1, n, &j.position) + &by_acceleration * &stiffness;
                let velocity =
                    DMatrix::from_row_slice(1, n, &j.velocity) + &by_acceleration * &damping;
                c.view_mut((row, 0), (1, n)).copy_from(&position);
                c.view_mut((row, n), (1, n)).copy_from(&velocity);
                d_u.row_mut(row).copy_from(
                    &(DMatrix::from_row_slice(1, nu, &j.control)
                        + &by_acceleration * &control_input),
                );
                let mut direct = j.disturbance.clone();
                if includes_rates {
                    direct.extend_from_slice(&j.rate);
                }
                d_w.row_mut(row).copy_from(
                    &(DMatrix::from_row_slice(1, nw, &direct)
                        + &by_acceleration * &disturbance_input),
                );
            }
            OutputMatrices {
                names: outputs.iter().map(|o| o.name.clone()).collect(),
                c,
                d_u,
                d_w,
            }
        };
        let performance = resolve(&self.performance, &performance_values);
        let measured = resolve(&self.measured, &measured_values);
        check_finite_dynamics(model, &[("A", &a), ("B", &b), ("E", &e)])?;
        check_finite_outputs(&model.performance_outputs, &performance, "z")?;
        check_finite_outputs(&model.measured_outputs, &measured, "y")?;

        let mut state_names: Vec<String> =
            model.coordinates.iter().map(|c| c.name.clone()).collect();
        state_names.extend(model.coordinates.iter().map(|c| format!("{}_dot", c.name)));
        let mut disturbance_names: Vec<String> =
            model.disturbances.iter().map(|d| d.name.clone()).collect();
        if includes_rates {
            disturbance_names.extend(model.disturbances.iter().map(|d| format!("{}_dot", d.name)));
        }
        Ok(NumericStateSpace {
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
}

/// An output's derivatives evaluated at the parameters.
struct NumericOutput {
    position: Vec<f64>,
    velocity: Vec<f64>,
    acceleration: Vec<f64>,
    control: Vec<f64>,
    disturbance: Vec<f64>,
    rate: Vec<f64>,
}

/// Whether an expanded residual is affine in the time-varying atoms with coefficients in the
/// parameters only.
fn is_linear(expanded: &Expr, model: &Model) -> bool {
    let varies = |e: &Expr| {
        e.atoms()
            .iter()
            .any(|a| model.table.kind(a.symbol).varies_in_time())
    };
    expanded.terms().iter().all(|(_, term)| match term.node() {
        Node::Num(_) | Node::Atom(_) => true,
        Node::Mul(factors) => {
            let mut time_varying = 0;
            for (base, exponent) in factors {
                if !varies(base) && !varies(exponent) {
                    continue;
                }
                if base.as_atom().is_none() || !exponent.is_one() {
                    return false;
                }
                time_varying += 1;
            }
            time_varying <= 1
        }
        Node::Func(..) | Node::Add(..) => !varies(term),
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
/// has no derivative at rest, `1.7e38/f` none at f = 0. (Unchecked, they would give `inf` in the
/// matrices and `null` in the JSON, and make `generate` and `build` fail later.)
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
    let svd = crate::linalg::svd(m);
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
    crate::linalg::inverse_cofactor_or_lu(m.clone()).ok_or_else(|| ModelError::SingularMass {
        location: model.coordinates[0].location.clone(),
        message: "singular mass matrix; expected independent masses or inertias".into(),
    })
}
