//! Time responses of the linear closed loops: exact discretization (the default) and RK4 (the
//! cross-check, [`super::rk4`]), both with the road input held over each step.
//!
//! Samples are taken at t_k = k·h, k = 0…N, with N = round(duration / h); at each sample the
//! response records the plant state x, the controls u, the road input w and the coordinates'
//! accelerations q̈ (from the equations of motion at that instant, so they include the
//! feedthrough of u and w). Every run starts at rest in the static equilibrium (x = 0, the
//! controller's state 0).

use super::SimError;
use super::closed_loop::{ClosedLoop, discretize};
use super::rk4::Rk4;
use super::road::{Excitation, InputMapping};
use nalgebra::{DMatrix, DVector};

/// How to integrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// ξ_{k+1} = Φ ξ_k + Γ w_k with Φ, Γ from the matrix exponential.
    Exact,
    /// Classical fourth-order Runge–Kutta with w held over the step.
    Rk4,
}

/// Time grid of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGrid {
    /// Simulated time (s).
    pub duration: f64,
    /// Step h (s).
    pub step: f64,
}

/// Most samples a simulation may have.
pub(crate) const MAX_SAMPLES: usize = 10_000_000;

impl TimeGrid {
    /// Checks the numbers.
    pub fn new(duration: f64, step: f64) -> Result<TimeGrid, SimError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(SimError::Parameter(format!(
                "the duration is {duration}; expected a finite number > 0"
            )));
        }
        if !(step.is_finite() && step > 0.0 && step <= duration) {
            return Err(SimError::Parameter(format!(
                "the time step is {step}; expected a number > 0 and at most the duration"
            )));
        }
        // Counted in f64 before any conversion: `1e-300` gives 1e300 intervals, which `as
        // usize` saturates and `+ 1` then wrapped to 0 samples (every metric 0, exit 0).
        let intervals = (duration / step).round();
        if intervals >= MAX_SAMPLES as f64 {
            return Err(SimError::Parameter(format!(
                "a time step of {step} s over {duration} s gives {:.3e} samples; expected at most \
                 {MAX_SAMPLES} (a longer time step or a shorter run)",
                intervals + 1.0
            )));
        }
        Ok(TimeGrid { duration, step })
    }

    /// Number of samples, including t = 0.
    pub fn samples(&self) -> usize {
        (self.duration / self.step).round() as usize + 1
    }

    /// The sample times.
    pub fn times(&self) -> Vec<f64> {
        (0..self.samples()).map(|k| k as f64 * self.step).collect()
    }
}

/// One simulated run. Matrices have one row per sample.
#[derive(Clone, Debug)]
pub struct Response {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Plant state x = [δq; q̇], samples × 2n.
    pub x: DMatrix<f64>,
    /// Controls u, samples × controls.
    pub u: DMatrix<f64>,
    /// Road input w, samples × disturbances (and rates).
    pub w: DMatrix<f64>,
    /// Accelerations q̈, samples × coordinates.
    pub acceleration: DMatrix<f64>,
}

/// Samples the disturbance input w(t_k) for every sample.
pub fn disturbance_input(
    excitation: &Excitation,
    mapping: &InputMapping,
    grid: &TimeGrid,
) -> DMatrix<f64> {
    let times = grid.times();
    let mut w = DMatrix::zeros(times.len(), mapping.len());
    let mut row = vec![0.0; mapping.len()];
    for (k, t) in times.iter().enumerate() {
        mapping.sample(excitation, *t, &mut row);
        for (j, v) in row.iter().enumerate() {
            w[(k, j)] = *v;
        }
    }
    w
}

/// Simulates a closed loop driven by the sampled road input `w` (samples × inputs).
pub fn closed_loop_response(
    lti: &ClosedLoop,
    w: &DMatrix<f64>,
    grid: &TimeGrid,
    method: Method,
) -> Result<Response, SimError> {
    let samples = grid.samples();
    if w.nrows() != samples || w.ncols() != lti.b.ncols() {
        return Err(SimError::Parameter(format!(
            "the road input is {}×{}; expected {samples}×{}",
            w.nrows(),
            w.ncols(),
            lti.b.ncols()
        )));
    }
    let h = grid.step;
    let nxi = lti.states();
    let (phi, gamma) = match method {
        Method::Exact => discretize(&lti.a, &lti.b, h)?,
        Method::Rk4 => (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)),
    };
    let nx = lti.plant_states;
    let mut x = DMatrix::zeros(samples, nx);
    let mut u = DMatrix::zeros(samples, lti.k_u.nrows());
    let mut acceleration = DMatrix::zeros(samples, lti.h.nrows());
    // Every buffer once: the loop below allocates nothing.
    let mut xi = DVector::zeros(nxi);
    let mut next = DVector::zeros(nxi);
    let mut wk = DVector::zeros(w.ncols());
    let mut uk = DVector::zeros(u.ncols());
    let mut qdd = DVector::zeros(acceleration.ncols());
    let mut rk4 = Rk4::new(nxi);
    for k in 0..samples {
        wk.tr_copy_from(&w.row(k));
        x.row_mut(k).tr_copy_from(&xi.rows(0, nx));
        uk.gemv(1.0, &lti.k_u, &xi, 0.0);
        uk.gemv(1.0, &lti.l_u, &wk, 1.0);
        u.row_mut(k).tr_copy_from(&uk);
        qdd.gemv(1.0, &lti.h, &xi, 0.0);
        qdd.gemv(1.0, &lti.j, &wk, 1.0);
        acceleration.row_mut(k).tr_copy_from(&qdd);
        if k + 1 == samples {
            break;
        }
        match method {
            Method::Exact => {
                next.gemv(1.0, &phi, &xi, 0.0);
                next.gemv(1.0, &gamma, &wk, 1.0);
                std::mem::swap(&mut xi, &mut next);
            }
            Method::Rk4 => lti.rk4_step(&mut rk4, &mut xi, &wk, h),
        }
        if !xi.iter().all(|v| v.is_finite()) {
            return Err(SimError::Diverged(k as f64 * h));
        }
    }
    Ok(Response {
        time: grid.times(),
        x,
        u,
        w: w.clone(),
        acceleration,
    })
}
