//! Closed loops of the linear plant with a [`Controller`], as one LTI system driven by the road.
//!
//! The plant is the model's state space, ẋ = A x + B u + E w, y = C_y x + D_yu u + D_yd w.
//! With ξ the closed-loop state, every loop is
//!
//! ```text
//! ξ̇ = A_cl ξ + B_cl w,    u = K_u ξ + L_u w,
//! ```
//!
//! * passive: ξ = x, u = 0;
//! * state feedback u = K x: ξ = x, A_cl = A + B K, B_cl = E, K_u = K;
//! * output feedback ẋc = Ac xc + Bc y, u = Cc xc + Dc y: ξ = [x; xc]. Eliminating u from
//!   u = Cc xc + Dc (C_y x + D_yu u + D_yd w) needs S = (I − Dc D_yu)⁻¹ (a well-posed loop):
//!   K_u = S [Dc C_y  Cc], L_u = S Dc D_yd, and
//!
//!   ```text
//!   A_cl = ⎡A      0 ⎤ + ⎡B      ⎤ K_u,   B_cl = ⎡E      ⎤ + ⎡B      ⎤ L_u.
//!          ⎣Bc C_y Ac⎦   ⎣Bc D_yu⎦               ⎣Bc D_yd⎦   ⎣Bc D_yu⎦
//!   ```
//!
//! * dynamic state feedback ẋc = Ac xc + Bc x, u = Cc xc + Dc x: ξ = [x; xc], K_u = [Dc  Cc],
//!   L_u = 0, A_cl = [A 0; Bc Ac] + [B; 0] K_u, B_cl = [E; 0].
//!
//! The coordinates' accelerations, the lower half of ẋ, are then `q̈ = H ξ + J w`.

use super::SimError;
use super::rk4::Rk4;
use crate::control::Controller;
use crate::linalg;
use crate::mechanics::NumericStateSpace;
use nalgebra::{DMatrix, DVector, stack};

/// A closed loop ξ̇ = A_cl ξ + B_cl w with its control law u = K_u ξ + L_u w.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// A_cl.
    pub a: DMatrix<f64>,
    /// B_cl (from w).
    pub b: DMatrix<f64>,
    /// K_u.
    pub k_u: DMatrix<f64>,
    /// L_u.
    pub l_u: DMatrix<f64>,
    /// Accelerations q̈ = H ξ + J w: H.
    pub h: DMatrix<f64>,
    /// J.
    pub j: DMatrix<f64>,
    /// Number of plant states (the first entries of ξ).
    pub plant_states: usize,
}

impl ClosedLoop {
    /// The loop of `plant` with `controller` (None: passive).
    pub fn new(
        plant: &NumericStateSpace,
        controller: Option<&Controller>,
    ) -> Result<ClosedLoop, SimError> {
        let nx = plant.a.nrows();
        let nu = plant.b.ncols();
        let nw = plant.e.ncols();
        let ny = plant.measured.c.nrows();
        if let Some(c) = controller {
            c.check_shapes(nx, nu, ny).map_err(|e| {
                SimError::Controller(format!(
                    "{e} for this model ({})",
                    crate::wording::model_sizes(nx, nu, ny)
                ))
            })?;
        }
        let (a, b, k_u, l_u) = match controller {
            None => (
                plant.a.clone(),
                plant.e.clone(),
                DMatrix::zeros(nu, nx),
                DMatrix::zeros(nu, nw),
            ),
            Some(Controller::StateFeedback { k }) => (
                &plant.a + &plant.b * k,
                plant.e.clone(),
                k.clone(),
                DMatrix::zeros(nu, nw),
            ),
            Some(c @ Controller::OutputFeedback { ac, bc, cc, dc }) => {
                let m = &plant.measured;
                let s = c.loop_inverse(&m.d_u).ok_or_else(|| {
                    SimError::Controller(
                        "the loop is not well posed: I − Dc·D_yu is singular".into(),
                    )
                })?;
                let k_u = &s * stack![dc * &m.c, cc];
                let l_u = &s * dc * &m.d_w;
                let open = stack![&plant.a, 0; bc * &m.c, ac];
                let input = stack![&plant.b; bc * &m.d_u];
                let road = stack![&plant.e; bc * &m.d_w];
                (&open + &input * &k_u, &road + &input * &l_u, k_u, l_u)
            }
            Some(Controller::DynamicStateFeedback { ac, bc, cc, dc }) => {
                let nc = ac.nrows();
                let k_u = stack![dc, cc];
                let open = stack![&plant.a, 0; bc, ac];
                let input = stack![&plant.b; DMatrix::zeros(nc, nu)];
                let road = stack![&plant.e; DMatrix::zeros(nc, nw)];
                (&open + &input * &k_u, road, k_u, DMatrix::zeros(nu, nw))
            }
        };
        let n = nx / 2;
        let lower = |m: &DMatrix<f64>| m.rows(n, n).into_owned();
        let nxi = a.nrows();
        let h = stack![lower(&plant.a), DMatrix::zeros(n, nxi - nx)] + lower(&plant.b) * &k_u;
        let j = lower(&plant.e) + lower(&plant.b) * &l_u;
        if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
            return Err(SimError::Controller(
                "the closed loop has non-finite entries; check the controller".into(),
            ));
        }
        Ok(ClosedLoop {
            a,
            b,
            k_u,
            l_u,
            h,
            j,
            plant_states: nx,
        })
    }

    /// Number of closed-loop states.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// Writes ξ̇ = A_cl ξ + B_cl w into `out`, without allocating.
    pub fn derivative(&self, xi: &DVector<f64>, w: &DVector<f64>, out: &mut DVector<f64>) {
        out.gemv(1.0, &self.a, xi, 0.0);
        out.gemv(1.0, &self.b, w, 1.0);
    }

    /// One RK4 step of length `h` from ξ with w held over the step; `rk4` is a stepper for
    /// [`states`](Self::states) entries. Allocates nothing.
    pub fn rk4_step(&self, rk4: &mut Rk4, xi: &mut DVector<f64>, w: &DVector<f64>, h: f64) {
        let stepped = rk4.step(xi, h, |xi, out| {
            self.derivative(xi, w, out);
            Ok::<_, std::convert::Infallible>(())
        });
        // The linear derivative cannot fail.
        let Ok(()) = stepped;
    }
}

/// Exact discretization with the input held over each step (zero-order hold):
/// `ξ_{k+1} = Φ ξ_k + Γ w_k`, where
/// `exp([A B; 0 0]·h) = [Φ Γ; 0 I]`, so Φ = e^{Ah} and Γ = ∫₀ʰ e^{As} ds · B. An error where
/// that exponential is not finite (a step far too long for the system's fastest mode).
pub fn discretize(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), SimError> {
    let n = a.nrows();
    let m = b.ncols();
    let mut augmented = DMatrix::zeros(n + m, n + m);
    augmented.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    augmented.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let exponential = linalg::exp(&augmented).ok_or_else(|| {
        SimError::Parameter(format!(
            "the time step h = {h:e} s has no finite exact discretization for this system \
             (e^(A·h) overflows); expected a shorter step"
        ))
    })?;
    Ok((
        exponential.view((0, 0), (n, n)).into_owned(),
        exponential.view((0, n), (n, m)).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::OutputMatrices;

    #[test]
    fn discretization_of_a_scalar_system_is_exact() {
        // ẋ = −2x + 3w: Φ = e^{−2h}, Γ = 3(1 − e^{−2h})/2.
        let (phi, gamma) = discretize(
            &DMatrix::from_element(1, 1, -2.0),
            &DMatrix::from_element(1, 1, 3.0),
            0.1,
        )
        .unwrap();
        assert!((phi[(0, 0)] - (-0.2f64).exp()).abs() < 1e-14);
        assert!((gamma[(0, 0)] - 1.5 * (1.0 - (-0.2f64).exp())).abs() < 1e-14);
    }

    #[test]
    fn discretization_of_an_oscillator_rotates_its_state() {
        // ẍ = −ω²x: Φ = [cos ωh, sin ωh / ω; −ω sin ωh, cos ωh].
        let omega = 7.0;
        let h = 0.05;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -omega * omega, 0.0]);
        let (phi, _) = discretize(&a, &DMatrix::zeros(2, 1), h).unwrap();
        let (s, c) = (omega * h).sin_cos();
        let expected = DMatrix::from_row_slice(2, 2, &[c, s / omega, -omega * s, c]);
        assert!((phi - expected).amax() < 1e-12);
    }

    /// A unit mass ẍ = u measured with a feedthrough, y = x + ½u, under u = −y: the loop
    /// u = −x/1.5 is algebraic, and closes to ẍ = −x/1.5.
    fn mass_with_an_algebraic_loop() -> (NumericStateSpace, Controller) {
        let outputs = |c: &[f64], d_u: f64| OutputMatrices {
            names: vec!["y".into()],
            c: DMatrix::from_row_slice(1, 2, c),
            d_u: DMatrix::from_element(1, 1, d_u),
            d_w: DMatrix::zeros(1, 1),
        };
        let plant = NumericStateSpace {
            state_names: vec!["x".into(), "x_dot".into()],
            control_names: vec!["u".into()],
            disturbance_names: vec!["w".into()],
            includes_rates: false,
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            b: DMatrix::from_column_slice(2, 1, &[0.0, 1.0]),
            e: DMatrix::zeros(2, 1),
            performance: outputs(&[1.0, 0.0], 0.0),
            measured: outputs(&[1.0, 0.0], 0.5),
        };
        let controller = Controller::OutputFeedback {
            ac: DMatrix::zeros(0, 0),
            bc: DMatrix::zeros(0, 1),
            cc: DMatrix::zeros(1, 0),
            dc: DMatrix::from_element(1, 1, -1.0),
        };
        (plant, controller)
    }

    #[test]
    fn an_algebraic_loop_is_solved_for_the_controls() {
        let (plant, controller) = mass_with_an_algebraic_loop();
        let lti = ClosedLoop::new(&plant, Some(&controller)).unwrap();
        // Entries of 1/1.5 from one division and one product: a few ulps.
        assert!((lti.k_u[(0, 0)] + 1.0 / 1.5).abs() < 1e-15, "{}", lti.k_u);
        assert!((lti.a[(1, 0)] + 1.0 / 1.5).abs() < 1e-15, "{}", lti.a);
        assert!((lti.h[(0, 0)] + 1.0 / 1.5).abs() < 1e-15, "{}", lti.h);
    }

    #[test]
    fn rk4_steps_of_the_loop_follow_its_oscillation() {
        // x(t) = cos ωt with ω² = 1/1.5, over a quarter period and more.
        let (plant, controller) = mass_with_an_algebraic_loop();
        let lti = ClosedLoop::new(&plant, Some(&controller)).unwrap();
        let mut rk4 = Rk4::new(lti.states());
        let mut xi = DVector::from_vec(vec![1.0, 0.0]);
        let w = DVector::zeros(1);
        let (h, steps) = (0.01, 250);
        for _ in 0..steps {
            lti.rk4_step(&mut rk4, &mut xi, &w, h);
        }
        let omega = (1.0f64 / 1.5).sqrt();
        let t = h * steps as f64;
        // RK4's global error is O(h⁴): about 1e-10 here.
        assert!((xi[0] - (omega * t).cos()).abs() < 1e-9, "{}", xi[0]);
        assert!(
            (xi[1] + omega * (omega * t).sin()).abs() < 1e-9,
            "{}",
            xi[1]
        );
    }
}
