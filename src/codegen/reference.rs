//! The library-side reference of the generated simulation code: the same closed loop, the
//! same fixed-step Runge–Kutta method (RK4) and the same conventions, on nalgebra matrices.
//! The tests and the benchmark run the generated `*_rk4_step` functions next to it.
//!
//! The plant is ẋ = A x + B u + E w, y = C_y x + D_yu u + D_yw w; the controller one of
//! [`Controller`]'s forms in continuous time. For output feedback the joint state is
//! (x, xc) and the controls solve the loop u = Cc xc + Dc y, i.e.
//! (I − Dc D_yu) u = Cc xc + Dc (C_y x + D_yw w); for a dynamic state feedback the joint state
//! is (x, xc) too and u = Cc xc + Dc x. The disturbance w is held constant over a
//! step (zero-order hold), as in the generated code:
//!
//! ```text
//! k₁ = f(x),  k₂ = f(x + h/2·k₁),  k₃ = f(x + h/2·k₂),  k₄ = f(x + h·k₃),
//! x ← x + h/6·(k₁ + 2k₂ + 2k₃ + k₄).
//! ```
//!
//! The buffers are allocated once, so a state-feedback step does not allocate.

use crate::control::Controller;
use nalgebra::{DMatrix, DVector};

/// The plant matrices of a closed loop.
#[derive(Clone, Debug)]
pub struct Plant {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Control input matrix.
    pub b: DMatrix<f64>,
    /// Disturbance input matrix.
    pub e: DMatrix<f64>,
    /// Measured outputs by state.
    pub cy: DMatrix<f64>,
    /// Measured outputs by control.
    pub dyu: DMatrix<f64>,
    /// Measured outputs by disturbance.
    pub dyw: DMatrix<f64>,
}

/// Why a closed loop cannot be formed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The controller's matrices do not fit the plant.
    #[error("the controller does not fit the plant: {0}")]
    Shape(String),
    /// I − Dc·D_yu is singular: the loop u = Cc xc + Dc y has no unique solution.
    #[error("the algebraic loop u = Cc xc + Dc y has no unique solution (I - Dc*D_yu is singular)")]
    AlgebraicLoop,
}

/// A plant, a controller and the buffers of an RK4 step.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    plant: Plant,
    controller: Controller,
    /// (I − Dc D_yu)⁻¹ for output feedback.
    loop_inverse: DMatrix<f64>,
    stages: [(DVector<f64>, DVector<f64>); 4],
    trial: (DVector<f64>, DVector<f64>),
    u: DVector<f64>,
    y: DVector<f64>,
}

impl ClosedLoop {
    /// Closes the loop around `plant` with `controller`.
    pub fn new(plant: Plant, controller: Controller) -> Result<ClosedLoop, SimError> {
        let (nx, nu, ny) = (plant.a.nrows(), plant.b.ncols(), plant.cy.nrows());
        controller
            .check_shapes(nx, nu, ny)
            .map_err(|e| SimError::Shape(e.to_string()))?;
        let loop_inverse = controller
            .loop_inverse(&plant.dyu)
            .ok_or(SimError::AlgebraicLoop)?;
        let order = controller.order();
        let pair = || (DVector::zeros(nx), DVector::zeros(order));
        Ok(ClosedLoop {
            loop_inverse,
            stages: [pair(), pair(), pair(), pair()],
            trial: pair(),
            u: DVector::zeros(nu),
            y: DVector::zeros(ny),
            plant,
            controller,
        })
    }

    /// The controls at (x, xc) with disturbance w.
    pub fn controls(&mut self, x: &DVector<f64>, xc: &DVector<f64>, w: &DVector<f64>) -> &[f64] {
        self.update_controls(x, xc, w);
        self.u.as_slice()
    }

    fn update_controls(&mut self, x: &DVector<f64>, xc: &DVector<f64>, w: &DVector<f64>) {
        let p = &self.plant;
        match &self.controller {
            Controller::StateFeedback { k } => self.u.gemv(1.0, k, x, 0.0),
            Controller::OutputFeedback { cc, dc, .. } => {
                // y without the control feedthrough, then u from the loop equation.
                self.y.gemv(1.0, &p.cy, x, 0.0);
                self.y.gemv(1.0, &p.dyw, w, 1.0);
                let open = cc * xc + dc * &self.y;
                self.u.gemv(1.0, &self.loop_inverse, &open, 0.0);
                self.y.gemv(1.0, &p.dyu, &self.u, 1.0);
            }
            Controller::DynamicStateFeedback { cc, dc, .. } => {
                self.u.gemv(1.0, cc, xc, 0.0);
                self.u.gemv(1.0, dc, x, 1.0);
            }
        }
    }

    /// Writes (ẋ, ẋc) for stage `stage` at (x, xc).
    fn derivative(&mut self, stage: usize, x: &DVector<f64>, xc: &DVector<f64>, w: &DVector<f64>) {
        self.update_controls(x, xc, w);
        let p = &self.plant;
        let (dx, dxc) = &mut self.stages[stage];
        dx.gemv(1.0, &p.a, x, 0.0);
        dx.gemv(1.0, &p.b, &self.u, 1.0);
        dx.gemv(1.0, &p.e, w, 1.0);
        match &self.controller {
            Controller::OutputFeedback { ac, bc, .. } => {
                dxc.gemv(1.0, ac, xc, 0.0);
                dxc.gemv(1.0, bc, &self.y, 1.0);
            }
            Controller::DynamicStateFeedback { ac, bc, .. } => {
                dxc.gemv(1.0, ac, xc, 0.0);
                dxc.gemv(1.0, bc, x, 1.0);
            }
            Controller::StateFeedback { .. } => {}
        }
    }

    /// One RK4 step of length `h` from (x, xc), w held over the step.
    pub fn step(&mut self, x: &mut DVector<f64>, xc: &mut DVector<f64>, w: &DVector<f64>, h: f64) {
        self.derivative(0, x, xc, w);
        for (stage, scale) in [(1, 0.5 * h), (2, 0.5 * h), (3, h)] {
            let mut trial = std::mem::take(&mut self.trial);
            trial.0.copy_from(x);
            trial.0.axpy(scale, &self.stages[stage - 1].0, 1.0);
            trial.1.copy_from(xc);
            trial.1.axpy(scale, &self.stages[stage - 1].1, 1.0);
            self.derivative(stage, &trial.0, &trial.1, w);
            self.trial = trial;
        }
        let [(k1, c1), (k2, c2), (k3, c3), (k4, c4)] = &self.stages;
        for i in 0..x.len() {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        for i in 0..xc.len() {
            xc[i] += h / 6.0 * (c1[i] + 2.0 * c2[i] + 2.0 * c3[i] + c4[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_integrates_a_decay_to_fourth_order() {
        // ẋ = −x + u, u = −x: x(t) = e^{−2t}.
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let plant = Plant {
            a: m(-1.0),
            b: m(1.0),
            e: m(0.0),
            cy: m(1.0),
            dyu: m(0.0),
            dyw: m(0.0),
        };
        let mut cl = ClosedLoop::new(plant, Controller::StateFeedback { k: m(-1.0) }).unwrap();
        let mut error = |steps: usize| {
            let (mut x, mut xc) = (DVector::from_element(1, 1.0), DVector::zeros(0));
            let w = DVector::zeros(1);
            for _ in 0..steps {
                cl.step(&mut x, &mut xc, &w, 1.0 / steps as f64);
            }
            (x[0] - (-2.0f64).exp()).abs()
        };
        let (coarse, fine) = (error(50), error(100));
        assert!(fine < 1e-8, "{fine}");
        // Halving the step divides the error by 2⁴.
        assert!((14.0..18.0).contains(&(coarse / fine)), "{}", coarse / fine);
    }

    #[test]
    fn output_feedback_with_an_algebraic_loop() {
        // y = x + 0.5 u, u = −y: u = −x/1.5, ẋ = u.
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let plant = Plant {
            a: m(0.0),
            b: m(1.0),
            e: m(0.0),
            cy: m(1.0),
            dyu: m(0.5),
            dyw: m(0.0),
        };
        let controller = Controller::OutputFeedback {
            ac: DMatrix::zeros(0, 0),
            bc: DMatrix::zeros(0, 1),
            cc: DMatrix::zeros(1, 0),
            dc: m(-1.0),
        };
        let mut cl = ClosedLoop::new(plant, controller).unwrap();
        let (mut x, mut xc, w) = (
            DVector::from_element(1, 1.0),
            DVector::zeros(0),
            DVector::zeros(1),
        );
        assert!((cl.controls(&x, &xc, &w)[0] + 1.0 / 1.5).abs() < 1e-15);
        for _ in 0..150 {
            cl.step(&mut x, &mut xc, &w, 0.01);
        }
        assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
    }
}
