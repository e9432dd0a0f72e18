//! The full equations of motion, integrated by RK4 ([`super::rk4`]): for models that are not linear (a spec
//! written with `sin(theta)`, large motions) and as an independent check of the linear path.
//!
//! Lagrange's equations are affine in the accelerations, `r(q, q̇, q̈, u, d, ḋ) = M(q) q̈ − f`,
//! so with the residuals rᵢ = lhsᵢ − Qᵢ of [`EquationsOfMotion`](crate::mechanics::EquationsOfMotion)
//!
//! ```text
//! M_ij(q) = ∂r_i/∂q̈_j,    f_i = −r_i |_{q̈ = 0},    M(q) q̈ = f   (solved by LU each step),
//! ```
//!
//! both formed symbolically once (parameters substituted, definitions expanded) and evaluated
//! numerically. Gravity stays in: the run starts at rest in the static equilibrium q₀ and the
//! response is reported as the deviation δq = q − q₀, comparable with the linear model's. The
//! operating point's constant inputs (a trim force, a payload) stay applied: the controller's
//! u and the road's d are deviations from them, as in the linear model.
//! Controllers act on that deviation: state feedback on δx; output feedback on the measured
//! outputs' deviation from their equilibrium values, evaluated from their (possibly nonlinear)
//! expressions, which may then not contain accelerations or controls.

use super::SimError;
use super::response::{Response, TimeGrid};
use super::rk4::Rk4;
use crate::control::Controller;
use crate::expr::{Atom, Expr, Number, SymbolKind, partial};
use crate::mechanics::Derivation;
use nalgebra::{DMatrix, DVector};

/// The nonlinear plant, ready to evaluate.
#[derive(Clone, Debug)]
pub struct NonlinearPlant {
    /// Mass matrix entries (zero entries are `None`), row-major n × n.
    mass: Vec<Option<Expr>>,
    /// Right-hand side f, one per coordinate.
    force: Vec<Expr>,
    /// Measured outputs, expanded, parameters substituted.
    measured: Vec<Expr>,
    /// Measured outputs that need q̈ or u (not evaluable from the state).
    unmeasurable: Vec<String>,
    /// Static equilibrium q₀.
    equilibrium: Vec<f64>,
    /// The operating point's constant controls u₀ (a trim force) and disturbances d₀: the
    /// controller's and the road's inputs are deviations from them.
    controls_at_rest: Vec<f64>,
    disturbances_at_rest: Vec<f64>,
    /// Symbol id → what it is.
    slots: Vec<Slot>,
    n: usize,
    controls: usize,
    disturbances: usize,
}

#[derive(Clone, Copy, Debug)]
enum Slot {
    Coordinate(usize),
    Control(usize),
    Disturbance(usize),
    Other,
}

/// The values a right-hand side is evaluated at (u and d as deviations from the operating
/// point's constant inputs).
struct EvaluationPoint<'a> {
    q: &'a [f64],
    qd: &'a [f64],
    u: &'a [f64],
    d: &'a [f64],
    dd: &'a [f64],
}

impl NonlinearPlant {
    /// Forms M(q) and f from the equations of motion of a derivation.
    pub fn new(derivation: &Derivation) -> Result<NonlinearPlant, SimError> {
        let model = &derivation.model;
        let table = &model.table;
        let n = model.coordinates.len();
        let mut slots = vec![Slot::Other; table.len()];
        for (i, c) in model.coordinates.iter().enumerate() {
            slots[c.symbol.0 as usize] = Slot::Coordinate(i);
        }
        for (i, c) in model.controls.iter().enumerate() {
            slots[c.symbol.0 as usize] = Slot::Control(i);
        }
        for (i, c) in model.disturbances.iter().enumerate() {
            slots[c.symbol.0 as usize] = Slot::Disturbance(i);
        }
        // The mechanics phase multiplied these equations out within the engine's budgets; a
        // failure here is still an error, not a panic.
        let expanded = |e: &Expr| {
            e.expand().map_err(|why| {
                SimError::Unsupported(format!("an equation of motion is too large: {why}"))
            })
        };
        let numeric = |e: &Expr| -> Result<Expr, SimError> {
            let with_values = table.expand_definitions(e).substitute(&|a| {
                (table.kind(a.symbol) == SymbolKind::Parameter).then(|| {
                    let value = if a.order == 0 {
                        model.parameter_value(a.symbol).unwrap_or(0.0)
                    } else {
                        0.0
                    };
                    Expr::num(Number::Float(value))
                })
            });
            expanded(&with_values)
        };
        let accelerations: Vec<Atom> = model
            .coordinates
            .iter()
            .map(|c| Atom::of(c.symbol).differentiated().differentiated())
            .collect();
        let mut mass = Vec::with_capacity(n * n);
        let mut force = Vec::with_capacity(n);
        for equation in &derivation.equations.equations {
            let residual = numeric(&equation.residual())?;
            for a in &accelerations {
                let entry = expanded(&partial(&residual, *a, table))?;
                mass.push((!entry.is_zero()).then_some(entry));
            }
            let at_rest = residual.substitute(&|a| {
                (a.order == 2 && matches!(slots[a.symbol.0 as usize], Slot::Coordinate(_)))
                    .then(Expr::zero)
            });
            force.push(-expanded(&at_rest)?);
        }
        let mut measured = Vec::new();
        let mut unmeasurable = Vec::new();
        for output in &model.measured_outputs {
            let e = numeric(&output.expr)?;
            let needs_solution = e.atoms().into_iter().any(|a| {
                matches!(slots[a.symbol.0 as usize], Slot::Control(_))
                    || (a.order >= 2 && matches!(slots[a.symbol.0 as usize], Slot::Coordinate(_)))
            });
            if needs_solution {
                unmeasurable.push(output.name.clone());
            }
            measured.push(e);
        }
        Ok(NonlinearPlant {
            mass,
            force,
            measured,
            unmeasurable,
            equilibrium: derivation.linear.equilibrium.clone(),
            controls_at_rest: derivation.linear.point.controls.clone(),
            disturbances_at_rest: derivation.linear.point.disturbances.clone(),
            slots,
            n,
            controls: model.controls.len(),
            disturbances: model.disturbances.len(),
        })
    }

    /// The value of an atom at a point, whose inputs are deviations from the operating
    /// point's constant ones.
    fn value(&self, a: Atom, p: &EvaluationPoint<'_>) -> f64 {
        match (self.slots[a.symbol.0 as usize], a.order) {
            (Slot::Coordinate(i), 0) => p.q[i],
            (Slot::Coordinate(i), 1) => p.qd[i],
            (Slot::Control(i), 0) => self.controls_at_rest[i] + p.u[i],
            (Slot::Disturbance(i), 0) => self.disturbances_at_rest[i] + p.d[i],
            (Slot::Disturbance(i), 1) => p.dd[i],
            _ => 0.0,
        }
    }

    /// q̈ from M(q) q̈ = f at a point.
    fn accelerations(&self, p: &EvaluationPoint<'_>, time: f64) -> Result<DVector<f64>, SimError> {
        let n = self.n;
        let value = |a: Atom| self.value(a, p);
        let m = DMatrix::from_fn(n, n, |i, j| {
            self.mass[i * n + j]
                .as_ref()
                .map_or(0.0, |e| e.eval(&value))
        });
        let f = DVector::from_iterator(n, self.force.iter().map(|e| e.eval(&value)));
        crate::linalg::LuFactors::new(m)
            .and_then(|lu| lu.solve(&f))
            .ok_or(SimError::Diverged(time))
    }

    /// The measured outputs at a point (no accelerations or controls in them).
    fn outputs(&self, p: &EvaluationPoint<'_>) -> DVector<f64> {
        let value = |a: Atom| self.value(a, p);
        DVector::from_iterator(
            self.measured.len(),
            self.measured.iter().map(|e| e.eval(&value)),
        )
    }

    /// Simulates from rest in the static equilibrium under the sampled road input `w`
    /// (samples × disturbances, then their rates if `w_has_rates`), w held over each step.
    pub fn simulate(
        &self,
        controller: Option<&Controller>,
        w: &DMatrix<f64>,
        w_has_rates: bool,
        grid: &TimeGrid,
    ) -> Result<Response, SimError> {
        let (n, nu, nd) = (self.n, self.controls, self.disturbances);
        let samples = grid.samples();
        let expected_columns = if w_has_rates { 2 * nd } else { nd };
        if w.nrows() != samples || w.ncols() != expected_columns {
            return Err(SimError::Parameter(format!(
                "the road input is {}×{}; expected {samples}×{expected_columns}",
                w.nrows(),
                w.ncols()
            )));
        }
        let nc = controller.map_or(0, |c| c.order());
        if let Some(Controller::OutputFeedback { .. }) = controller
            && !self.unmeasurable.is_empty()
        {
            return Err(SimError::Unsupported(format!(
                "the measured outputs {} depend on accelerations or controls; the nonlinear \
                 simulation evaluates measured outputs from positions and velocities only",
                self.unmeasurable.join(", ")
            )));
        }
        if let Some(c) = controller {
            c.check_shapes(2 * n, nu, self.measured.len())
                .map_err(|e| {
                    SimError::Controller(format!(
                        "{e} for this model ({})",
                        crate::wording::model_sizes(2 * n, nu, self.measured.len())
                    ))
                })?;
        }
        let zeros = vec![0.0; n.max(nu).max(nd)];
        let rest = EvaluationPoint {
            q: &self.equilibrium,
            qd: &zeros[..n],
            u: &zeros[..nu],
            d: &zeros[..nd],
            dd: &zeros[..nd],
        };
        let y0 = self.outputs(&rest);
        // State s = [q; q̇; xc]; x = [q − q₀; q̇], the deviation a state feedback reads.
        let deviation = |s: &DVector<f64>| {
            let mut dx = s.rows(0, 2 * n).into_owned();
            for i in 0..n {
                dx[i] -= self.equilibrium[i];
            }
            dx
        };
        // The control law at a state and road sample.
        let control = |s: &DVector<f64>, d: &[f64], dd: &[f64]| -> DVector<f64> {
            match controller {
                None => DVector::zeros(nu),
                Some(Controller::StateFeedback { k }) => k * deviation(s),
                Some(Controller::OutputFeedback { cc, dc, .. }) => {
                    let (q, qd) = (s.rows(0, n), s.rows(n, n));
                    let y = self.outputs(&EvaluationPoint {
                        q: q.as_slice(),
                        qd: qd.as_slice(),
                        u: &zeros[..nu],
                        d,
                        dd,
                    }) - &y0;
                    cc * s.rows(2 * n, nc) + dc * y
                }
                Some(Controller::DynamicStateFeedback { cc, dc, .. }) => {
                    cc * s.rows(2 * n, nc) + dc * deviation(s)
                }
            }
        };
        // Writes ṡ into `out`; returns the controls and accelerations it computed on the way.
        let derivative = |s: &DVector<f64>,
                          d: &[f64],
                          dd: &[f64],
                          t: f64,
                          out: &mut DVector<f64>|
         -> Result<(DVector<f64>, DVector<f64>), SimError> {
            let u = control(s, d, dd);
            let (q, qd) = (s.rows(0, n), s.rows(n, n));
            let point = EvaluationPoint {
                q: q.as_slice(),
                qd: qd.as_slice(),
                u: u.as_slice(),
                d,
                dd,
            };
            let qdd = self.accelerations(&point, t)?;
            out.rows_mut(0, n).copy_from(&qd);
            out.rows_mut(n, n).copy_from(&qdd);
            match controller {
                Some(Controller::OutputFeedback { ac, bc, .. }) => {
                    let y = self.outputs(&point) - &y0;
                    out.rows_mut(2 * n, nc)
                        .copy_from(&(ac * s.rows(2 * n, nc) + bc * y));
                }
                Some(Controller::DynamicStateFeedback { ac, bc, .. }) => {
                    out.rows_mut(2 * n, nc)
                        .copy_from(&(ac * s.rows(2 * n, nc) + bc * deviation(s)));
                }
                _ => {}
            }
            Ok((u, qdd))
        };
        let mut s = DVector::zeros(2 * n + nc);
        s.rows_mut(0, n)
            .copy_from(&DVector::from_column_slice(&self.equilibrium));
        let h = grid.step;
        let mut x = DMatrix::zeros(samples, 2 * n);
        let mut u_out = DMatrix::zeros(samples, nu);
        let mut acceleration = DMatrix::zeros(samples, n);
        let no_rates = vec![0.0; nd];
        let mut row = vec![0.0; w.ncols()];
        let mut rk4 = Rk4::new(s.len());
        let mut first_stage = DVector::zeros(s.len());
        for k in 0..samples {
            let t = k as f64 * h;
            for (to, from) in row.iter_mut().zip(w.row(k).iter()) {
                *to = *from;
            }
            let (d, dd) = if w_has_rates {
                (&row[..nd], &row[nd..])
            } else {
                (&row[..nd], &no_rates[..])
            };
            // k₁ is evaluated here, for the controls and accelerations the sample records.
            let (u, qdd) = derivative(&s, d, dd, t, &mut first_stage)?;
            for i in 0..n {
                x[(k, i)] = s[i] - self.equilibrium[i];
                x[(k, n + i)] = s[n + i];
            }
            u_out.row_mut(k).tr_copy_from(&u);
            acceleration.row_mut(k).tr_copy_from(&qdd);
            if k + 1 == samples {
                break;
            }
            rk4.step_from(&mut s, &first_stage, h, |s, out| {
                derivative(s, d, dd, t, out).map(drop)
            })?;
            if !s.iter().all(|v| v.is_finite()) {
                return Err(SimError::Diverged(t));
            }
        }
        Ok(Response {
            time: grid.times(),
            x,
            u: u_out,
            w: w.clone(),
            acceleration,
        })
    }
}
