//! The paper's road input (Fig. 2), simulated exactly: a (1 − cos) speed bump of height 0.1 m
//! and length 0.6 m taken at 5 m/s, under both front wheels and then, delayed by the wheelbase
//! over the speed, under both rear wheels. The closed loop is discretized exactly for inputs
//! held over each step (zero-order hold: `ridegen::sim::discretize`, the matrix exponential of
//! the augmented matrix).

use nalgebra::{DMatrix, DVector};
use ridegen::control::Controller;
use ridegen::mechanics::Derivation;

/// Bump height (m).
pub const HEIGHT: f64 = 0.1;
/// Bump length (m).
pub const LENGTH: f64 = 0.6;
/// Speed (m/s).
pub const SPEED: f64 = 5.0;
/// Time the front wheels reach the bump (s).
pub const START: f64 = 0.05;

/// Peaks of a simulated run.
#[derive(Debug, Clone)]
pub struct BumpResponse {
    /// max |u_j| per control (N).
    pub peak_force: Vec<f64>,
    /// max |z_p,i| per performance output (true outputs, with feedthrough).
    pub peak_output: Vec<f64>,
    /// |x| at the end (decayed?).
    pub final_state_norm: f64,
}

/// Road height under each disturbance of the model at time t (names `zr_FL`, … by corner).
fn road(names: &[String], wheelbase: f64, t: f64) -> DVector<f64> {
    let duration = LENGTH / SPEED;
    let bump = |t0: f64| {
        let s = t - t0;
        if (0.0..=duration).contains(&s) {
            0.5 * HEIGHT * (1.0 - (2.0 * std::f64::consts::PI * s / duration).cos())
        } else {
            0.0
        }
    };
    DVector::from_iterator(
        names.len(),
        names.iter().map(|n| {
            if n.ends_with("_dot") {
                0.0 // rates are not used by the models here (c_t = 0)
            } else if n.contains('F') {
                bump(START)
            } else {
                bump(START + wheelbase / SPEED)
            }
        }),
    )
}

/// Simulates the closed loop of the derivation's model (no sensor noise) with `controller`
/// (or the passive car for `None`) over `t_end` seconds, step `dt`.
// nalgebra's `stack!` binds its blocks with `let ref`, which clippy flags outside the crate.
#[allow(clippy::toplevel_ref_arg)]
pub fn simulate(
    d: &Derivation,
    controller: Option<&Controller>,
    wheelbase: f64,
    t_end: f64,
    dt: f64,
) -> BumpResponse {
    let ss = &d.state_space;
    let (n, nu) = (ss.a.nrows(), ss.b.ncols());
    let (cy, dyu, dyd) = (&ss.measured.c, &ss.measured.d_u, &ss.measured.d_w);
    // Closed loop ξ̇ = M ξ + N w, u = U ξ + V w.
    let (m, nmat, u, v) = match controller {
        None => (
            ss.a.clone(),
            ss.e.clone(),
            DMatrix::zeros(nu, n),
            DMatrix::zeros(nu, ss.e.ncols()),
        ),
        Some(Controller::StateFeedback { k }) => (
            &ss.a + &ss.b * k,
            ss.e.clone(),
            k.clone(),
            DMatrix::zeros(nu, ss.e.ncols()),
        ),
        Some(Controller::OutputFeedback { ac, bc, cc, dc }) => {
            // u = Cc xc + Dc (Cy x + Dyu u + Dyd w)  ⇒  u = R (Dc Cy x + Cc xc + Dc Dyd w).
            let r = (DMatrix::identity(nu, nu) - dc * dyu)
                .try_inverse()
                .unwrap();
            let nk = ac.nrows();
            let mut uu = DMatrix::zeros(nu, n + nk);
            uu.view_mut((0, 0), (nu, n)).copy_from(&(&r * dc * cy));
            uu.view_mut((0, n), (nu, nk)).copy_from(&(&r * cc));
            let vv = &r * dc * dyd;
            // y = Cy x + Dyu u + Dyd w
            let mut yx = DMatrix::zeros(cy.nrows(), n + nk);
            yx.view_mut((0, 0), (cy.nrows(), n)).copy_from(cy);
            let yx = yx + dyu * &uu;
            let yw = dyd + dyu * &vv;
            let mut mm = DMatrix::zeros(n + nk, n + nk);
            mm.view_mut((0, 0), (n, n)).copy_from(&ss.a);
            mm += {
                let mut b = DMatrix::zeros(n + nk, nu);
                b.view_mut((0, 0), (n, nu)).copy_from(&ss.b);
                b * &uu
            };
            let lower = mm.view((n, 0), (nk, n + nk)) + bc * &yx;
            mm.view_mut((n, 0), (nk, n + nk)).copy_from(&lower);
            let corner = mm.view((n, n), (nk, nk)) + ac;
            mm.view_mut((n, n), (nk, nk)).copy_from(&corner);
            let mut nn = DMatrix::zeros(n + nk, ss.e.ncols());
            nn.view_mut((0, 0), (n, ss.e.ncols()))
                .copy_from(&(&ss.e + &ss.b * &vv));
            nn.view_mut((n, 0), (nk, ss.e.ncols()))
                .copy_from(&(bc * yw));
            (mm, nn, uu, vv)
        }
        Some(Controller::DynamicStateFeedback { ac, bc, cc, dc }) => {
            // ξ = [x; xc]: u = Dc x + Cc xc, ẋc = Bc x + Ac xc.
            let (nk, nw) = (ac.nrows(), ss.e.ncols());
            let uu = nalgebra::stack![dc, cc];
            let mm = nalgebra::stack![&ss.a + &ss.b * dc, &ss.b * cc; bc, ac];
            let nn = nalgebra::stack![&ss.e; DMatrix::zeros(nk, nw)];
            (mm, nn, uu, DMatrix::zeros(nu, nw))
        }
    };
    let (phi, gamma) = ridegen::sim::discretize(&m, &nmat, dt).unwrap();
    let k = m.nrows();
    let mut xi = DVector::zeros(k);
    let perf = &ss.performance;
    let mut peak_force = vec![0.0f64; nu];
    let mut peak_output = vec![0.0f64; perf.names.len()];
    let steps = (t_end / dt).round() as usize;
    for step in 0..steps {
        let t = step as f64 * dt;
        // Input held over [t, t + dt) at its midpoint value.
        let w = road(&ss.disturbance_names, wheelbase, t + 0.5 * dt);
        let uval = &u * &xi + &v * &w;
        let x = xi.rows(0, n).into_owned();
        let z = &perf.c * &x + &perf.d_u * &uval + &perf.d_w * &w;
        for (p, val) in peak_force.iter_mut().zip(uval.iter()) {
            *p = p.max(val.abs());
        }
        for (p, val) in peak_output.iter_mut().zip(z.iter()) {
            *p = p.max(val.abs());
        }
        xi = &phi * &xi + &gamma * &w;
    }
    BumpResponse {
        peak_force,
        peak_output,
        final_state_norm: xi.rows(0, n).norm(),
    }
}
