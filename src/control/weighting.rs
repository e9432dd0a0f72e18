//! Frequency weights on a generalized plant, by state augmentation: a performance output
//! passed through a filter before the norm (the ISO 2631-1 W_k weighting of a seat's
//! acceleration, so that the design targets what a passenger feels), and an actuator with a
//! first-order bandwidth (so that it targets what an actuator can do).
//!
//! # A weighted output
//!
//! With the filter ẋ_f = A_f x_f + B_f v, v_w = C_f x_f + D_f v (one input, one output) on
//! row j of z = C₁x + D₁₁w + D₁₂u (v = z_j), the augmented state (x, x_f) has
//!
//! ```text
//! A' = ⎡ A        0   ⎤   B₁' = ⎡ B₁        ⎤   B₂' = ⎡ B₂        ⎤
//!      ⎣ B_f c_j  A_f ⎦         ⎣ B_f d11_j ⎦         ⎣ B_f d12_j ⎦
//! ```
//!
//! and row j of C₁', D₁₁', D₁₂' becomes (D_f c_j, C_f), D_f d11_j, D_f d12_j; the other rows
//! are unchanged with zeros for x_f. So T'_zw(s) is T_zw(s) with row j multiplied by W(s).
//! A state feedback of the augmented plant feeds back the filter's states too: the filter is
//! part of the controller, driven by z_j, which the controller must then measure.
//!
//! # An actuator bandwidth
//!
//! Control k reaches the plant through ω/(s + ω): the actuator's output f_k is a state,
//! ḟ_k = ω(u_k − f_k), and the plant sees f_k where it saw u_k. The outputs that weighed u_k
//! (through D₁₂) weigh f_k instead, and a new performance row ρ·u_k weighs the command, which
//! keeps D₁₂ of full column rank (a regular problem) and the command bounded.

use nalgebra::{DMatrix, stack};

use super::system::{GeneralizedPlant, StateSpace, SystemError};

/// The plant with performance output `row` passed through the SISO `filter` (module docs).
pub fn weight_output(
    plant: &GeneralizedPlant,
    row: usize,
    filter: &StateSpace,
) -> Result<GeneralizedPlant, SystemError> {
    let (n, nw, nu, nz) = (
        plant.nstates(),
        plant.ndisturbances(),
        plant.ncontrols(),
        plant.nperformance(),
    );
    if row >= nz {
        return Err(SystemError::IndexOutOfRange {
            what: "performance output",
            index: row,
            len: nz,
        });
    }
    if filter.ninputs() != 1 || filter.noutputs() != 1 {
        return Err(SystemError::DimensionMismatch {
            name: "output filter (one input, one output)",
            got: (filter.noutputs(), filter.ninputs()),
            expected: (1, 1),
        });
    }
    let nf = filter.nstates();
    let (af, bf, cf, df) = (filter.a(), filter.b(), filter.c(), filter.d()[(0, 0)]);
    let (cj, d11j, d12j) = (
        plant.c1().rows(row, 1).into_owned(),
        plant.d11().rows(row, 1).into_owned(),
        plant.d12().rows(row, 1).into_owned(),
    );
    let a = stack![plant.a(), 0; bf * &cj, af];
    let b1 = stack![plant.b1(); bf * &d11j];
    let b2 = stack![plant.b2(); bf * &d12j];
    let mut c1 = stack![plant.c1(), DMatrix::zeros(nz, nf)];
    c1.view_mut((row, 0), (1, n)).copy_from(&(&cj * df));
    c1.view_mut((row, n), (1, nf)).copy_from(cf);
    let mut d11 = plant.d11().clone();
    d11.view_mut((row, 0), (1, nw)).copy_from(&(&d11j * df));
    let mut d12 = plant.d12().clone();
    d12.view_mut((row, 0), (1, nu)).copy_from(&(&d12j * df));
    GeneralizedPlant::new(a, b1, b2, c1, d11, d12)
}

/// The plant with control `control` through the first-order actuator ω/(s + ω) and a new last
/// performance output `command_weight`·u (module docs).
pub fn actuator_bandwidth(
    plant: &GeneralizedPlant,
    control: usize,
    bandwidth: f64,
    command_weight: f64,
) -> Result<GeneralizedPlant, SystemError> {
    let (n, nw, nu, nz) = (
        plant.nstates(),
        plant.ndisturbances(),
        plant.ncontrols(),
        plant.nperformance(),
    );
    if control >= nu {
        return Err(SystemError::IndexOutOfRange {
            what: "control",
            index: control,
            len: nu,
        });
    }
    if !(bandwidth.is_finite() && bandwidth > 0.0 && command_weight.is_finite()) {
        return Err(SystemError::NonFinite(
            "actuator bandwidth or command weight",
        ));
    }
    let bk = plant.b2().column(control).into_owned();
    let dk = plant.d12().column(control).into_owned();
    // The state f_k is the last one.
    let a = stack![plant.a(), bk; 0, DMatrix::from_element(1, 1, -bandwidth)];
    let b1 = stack![plant.b1(); DMatrix::zeros(1, nw)];
    let mut b2 = stack![plant.b2(); DMatrix::zeros(1, nu)];
    b2.column_mut(control).fill(0.0);
    b2[(n, control)] = bandwidth;
    // z' = (C₁x + D₁₂ with f_k for u_k; command_weight·u_k).
    let c1 = stack![plant.c1(), dk; DMatrix::zeros(1, n), DMatrix::zeros(1, 1)];
    let d11 = stack![plant.d11(); DMatrix::zeros(1, nw)];
    let mut d12 = stack![plant.d12(); DMatrix::zeros(1, nu)];
    d12.column_mut(control).fill(0.0);
    d12[(nz, control)] = command_weight;
    GeneralizedPlant::new(a, b1, b2, c1, d11, d12)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::lcg;
    use nalgebra::Complex;

    /// G(jω) of a state space, entry by entry.
    fn response(sys: &StateSpace, omega: f64) -> DMatrix<Complex<f64>> {
        let n = sys.nstates();
        let to_c = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
        let si_a = DMatrix::from_diagonal_element(n, n, Complex::new(0.0, omega)) - to_c(sys.a());
        let x = crate::linalg::solve(&si_a, &to_c(sys.b())).unwrap();
        to_c(sys.c()) * x + to_c(sys.d())
    }

    fn random_plant(seed: u64) -> GeneralizedPlant {
        let mut r = lcg(seed);
        let mut m = |rows, cols| DMatrix::from_fn(rows, cols, |_, _| r());
        let a = m(4, 4) - DMatrix::identity(4, 4) * 3.0;
        GeneralizedPlant::new(a, m(4, 2), m(4, 2), m(3, 4), m(3, 2), m(3, 2)).unwrap()
    }

    /// A second-order band-pass filter, like a section of W_k.
    fn filter() -> StateSpace {
        let (w0, zeta) = (12.0, 0.4);
        StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w0 * w0, -2.0 * zeta * w0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[0.5, 2.0]),
            DMatrix::from_row_slice(1, 1, &[0.3]),
        )
        .unwrap()
    }

    /// Row j of both channels (w → z and u → z) is multiplied by W(jω); the others are kept.
    #[test]
    fn weighting_multiplies_one_row_by_the_filter() {
        let plant = random_plant(3);
        let weighted = weight_output(&plant, 1, &filter()).unwrap();
        // Both inputs at once: [w, u] → z.
        let whole = |p: &GeneralizedPlant| {
            let b = DMatrix::from_fn(p.nstates(), 4, |i, j| {
                if j < 2 {
                    p.b1()[(i, j)]
                } else {
                    p.b2()[(i, j - 2)]
                }
            });
            let d = DMatrix::from_fn(3, 4, |i, j| {
                if j < 2 {
                    p.d11()[(i, j)]
                } else {
                    p.d12()[(i, j - 2)]
                }
            });
            StateSpace::new(p.a().clone(), b, p.c1().clone(), d).unwrap()
        };
        for omega in [0.0, 0.3, 5.0, 12.0, 80.0] {
            let g = response(&whole(&plant), omega);
            let gw = response(&whole(&weighted), omega);
            let w = response(&filter(), omega)[(0, 0)];
            for i in 0..3 {
                for j in 0..4 {
                    let expected = if i == 1 { g[(i, j)] * w } else { g[(i, j)] };
                    assert!(
                        (gw[(i, j)] - expected).norm() <= 1e-10 * (1.0 + expected.norm()),
                        "ω = {omega}, ({i}, {j}): {} against {expected}",
                        gw[(i, j)]
                    );
                }
            }
        }
        assert!(weight_output(&plant, 3, &filter()).is_err());
    }

    /// The actuator's response: u_k → (old outputs) is G_u(jω)·ω_a/(jω + ω_a), the new row
    /// is the command weight, and the other control's channel is kept.
    #[test]
    fn an_actuator_bandwidth_filters_its_control() {
        let plant = random_plant(5);
        let (bandwidth, rho) = (30.0, 0.01);
        let slow = actuator_bandwidth(&plant, 0, bandwidth, rho).unwrap();
        let u_channel = |p: &GeneralizedPlant| {
            StateSpace::new(
                p.a().clone(),
                p.b2().clone(),
                p.c1().clone(),
                p.d12().clone(),
            )
            .unwrap()
        };
        for omega in [0.0, 1.0, 30.0, 200.0] {
            let g = response(&u_channel(&plant), omega);
            let gs = response(&u_channel(&slow), omega);
            let lag = Complex::new(bandwidth, 0.0) / Complex::new(bandwidth, omega);
            for i in 0..3 {
                assert!((gs[(i, 0)] - g[(i, 0)] * lag).norm() <= 1e-10 * (1.0 + g[(i, 0)].norm()));
                assert!((gs[(i, 1)] - g[(i, 1)]).norm() <= 1e-10 * (1.0 + g[(i, 1)].norm()));
            }
            assert!((gs[(3, 0)] - Complex::new(rho, 0.0)).norm() <= 1e-12);
            assert!(gs[(3, 1)].norm() <= 1e-12);
        }
        assert!(actuator_bandwidth(&plant, 2, bandwidth, rho).is_err());
        assert!(actuator_bandwidth(&plant, 0, -1.0, rho).is_err());
    }

    /// A quarter car designed for its W_k-weighted body acceleration (ISO 2631-1, the
    /// filter of the comfort metrics) and a 20 Hz actuator: the augmented plant is regular,
    /// its Riccati optimum exists, and the gain keeps the weighted closed loop within γ.
    #[test]
    fn a_quarter_car_designed_for_wk_and_a_slow_actuator() {
        use crate::control::hinf_norm::hinf_norm;
        use crate::control::riccati::{GammaIterationOptions, hinf_state_feedback_optimal};
        let rho = 1e-3;
        let plant = crate::control::test_support::quarter_car(300.0, rho);
        let (a, b, c, d) = crate::sim::iso2631::Weighting::wk().state_space();
        let wk = StateSpace::new(a, b, c, DMatrix::from_element(1, 1, d)).unwrap();
        let weighted = weight_output(&plant, 0, &wk).unwrap();
        let designed =
            actuator_bandwidth(&weighted, 0, 2.0 * std::f64::consts::PI * 20.0, rho).unwrap();
        assert_eq!(designed.nstates(), 4 + 8 + 1);
        let optimum =
            hinf_state_feedback_optimal(&designed, &GammaIterationOptions::default()).unwrap();
        let gain = crate::control::riccati::hinf_state_feedback_gain(
            &designed,
            optimum.gamma_optimal * 1.01,
        )
        .unwrap();
        let cl = designed.closed_loop(&gain.k).unwrap();
        let norm = hinf_norm(&cl).unwrap().value;
        assert!(norm <= optimum.gamma_optimal * 1.01, "{norm}");
    }
}
