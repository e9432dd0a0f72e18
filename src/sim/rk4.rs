//! The one fixed-step Runge–Kutta stepper (classical RK4) of the library: the linear closed
//! loops ([`super::response`] with [`Method::Rk4`](super::Method::Rk4)), the full equations of
//! motion ([`super::nonlinear`]) and the library side of the generated-code tests all step
//! with it.
//!
//! For ṡ = f(s) with the inputs held over the step (zero-order hold), one step of length h is
//!
//! ```text
//! k₁ = f(s),  k₂ = f(s + h/2·k₁),  k₃ = f(s + h/2·k₂),  k₄ = f(s + h·k₃),
//! s ← s + h/6·(k₁ + 2k₂ + 2k₃ + k₄),
//! ```
//!
//! evaluated entry by entry in that order, as the generated `*_rk4_step` functions (C, Rust,
//! MATLAB) and the FMU's Co-Simulation step write it, so that both sides round alike.
//! The stages live in buffers allocated once by [`Rk4::new`]: a step allocates nothing if the
//! derivative does not.

use nalgebra::DVector;

/// The stage buffers of RK4 for a state of a fixed size.
#[derive(Clone, Debug)]
pub struct Rk4 {
    /// k₁ … k₄.
    stages: [DVector<f64>; 4],
    /// The state a stage is evaluated at, s + scale·k.
    trial: DVector<f64>,
}

impl Rk4 {
    /// The buffers for states of `states` entries.
    pub fn new(states: usize) -> Rk4 {
        let zeros = || DVector::zeros(states);
        Rk4 {
            stages: [zeros(), zeros(), zeros(), zeros()],
            trial: zeros(),
        }
    }

    /// Number of state entries this stepper takes.
    pub fn states(&self) -> usize {
        self.trial.len()
    }

    /// One step of length `h` from `state`; `derivative(s, out)` writes f(s) into `out` (of
    /// the state's size). An error of the derivative ends the step and leaves `state` as it
    /// was.
    pub fn step<E>(
        &mut self,
        state: &mut DVector<f64>,
        h: f64,
        mut derivative: impl FnMut(&DVector<f64>, &mut DVector<f64>) -> Result<(), E>,
    ) -> Result<(), E> {
        self.check_size(state);
        derivative(state, &mut self.stages[0])?;
        self.finish(state, h, derivative)
    }

    /// One step like [`step`](Self::step) whose first stage k₁ = f(state) the caller has
    /// already evaluated (it records what it computed along the way, such as the controls).
    pub fn step_from<E>(
        &mut self,
        state: &mut DVector<f64>,
        first_stage: &DVector<f64>,
        h: f64,
        derivative: impl FnMut(&DVector<f64>, &mut DVector<f64>) -> Result<(), E>,
    ) -> Result<(), E> {
        self.check_size(state);
        self.stages[0].copy_from(first_stage);
        self.finish(state, h, derivative)
    }

    fn check_size(&self, state: &DVector<f64>) {
        assert_eq!(
            state.len(),
            self.states(),
            "an RK4 stepper for {} was given a state of {}",
            crate::wording::count(self.states(), "state"),
            state.len()
        );
    }

    /// Stages 2–4 from k₁ in `stages[0]`, then the update.
    fn finish<E>(
        &mut self,
        state: &mut DVector<f64>,
        h: f64,
        mut derivative: impl FnMut(&DVector<f64>, &mut DVector<f64>) -> Result<(), E>,
    ) -> Result<(), E> {
        for stage in 1..4 {
            let scale = if stage == 3 { h } else { 0.5 * h };
            let (done, rest) = self.stages.split_at_mut(stage);
            let previous = &done[stage - 1];
            for i in 0..state.len() {
                self.trial[i] = state[i] + scale * previous[i];
            }
            derivative(&self.trial, &mut rest[0])?;
        }
        let [k1, k2, k3, k4] = &self.stages;
        for i in 0..state.len() {
            state[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    /// The error of `steps` steps over [0, 1] of ṡ = −2s from s = 1 (exactly e^{−2t}).
    fn decay_error(steps: usize) -> f64 {
        let mut rk4 = Rk4::new(1);
        let mut s = DVector::from_element(1, 1.0);
        for _ in 0..steps {
            rk4.step(&mut s, 1.0 / steps as f64, |s, out| {
                out[0] = -2.0 * s[0];
                Ok::<_, Infallible>(())
            })
            .unwrap();
        }
        (s[0] - (-2.0f64).exp()).abs()
    }

    #[test]
    fn integrates_a_decay_to_fourth_order() {
        let (coarse, fine) = (decay_error(50), decay_error(100));
        assert!(fine < 1e-8, "{fine}");
        // Halving the step divides the error by about 2⁴ (the leading error term dominates
        // at these steps: the ratio is 16 up to O(h)).
        assert!((14.0..18.0).contains(&(coarse / fine)), "{}", coarse / fine);
    }

    #[test]
    fn one_step_is_the_classical_tableau() {
        // ṡ = s², one step from s = 1 with h = 0.1, by hand:
        // k₁ = 1, k₂ = 1.05², k₃ = (1 + 0.05 k₂)², k₄ = (1 + 0.1 k₃)².
        let h = 0.1;
        let k1 = 1.0f64;
        let k2 = (1.0 + 0.5 * h * k1).powi(2);
        let k3 = (1.0 + 0.5 * h * k2).powi(2);
        let k4 = (1.0 + h * k3).powi(2);
        let expected = 1.0 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        let mut s = DVector::from_element(1, 1.0);
        Rk4::new(1)
            .step(&mut s, h, |s, out| {
                out[0] = s[0] * s[0];
                Ok::<_, Infallible>(())
            })
            .unwrap();
        assert_eq!(s[0], expected);
    }

    #[test]
    fn step_from_a_given_first_stage_is_step() {
        let f = |s: &DVector<f64>, out: &mut DVector<f64>| {
            out[0] = s[1];
            out[1] = -4.0 * s[0] - 0.3 * s[1];
            Ok::<_, Infallible>(())
        };
        let start = DVector::from_vec(vec![0.2, -1.0]);
        let mut first = DVector::zeros(2);
        f(&start, &mut first).unwrap();
        let (mut a, mut b) = (start.clone(), start);
        let mut rk4 = Rk4::new(2);
        rk4.step(&mut a, 0.01, f).unwrap();
        rk4.step_from(&mut b, &first, 0.01, f).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn an_error_of_the_derivative_leaves_the_state() {
        let mut calls = 0;
        let mut s = DVector::from_element(1, 3.0);
        let result = Rk4::new(1).step(&mut s, 0.1, |_, out| {
            calls += 1;
            out[0] = 1.0;
            if calls == 3 { Err("stage 3") } else { Ok(()) }
        });
        assert_eq!(result, Err("stage 3"));
        assert_eq!(s[0], 3.0);
    }
}
