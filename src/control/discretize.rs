//! Discretization of controllers by the bilinear (Tustin) transform.
//!
//! The trapezoidal rule on ẋc = Ac xc + Bc y, u = Cc xc + Dc y with sample time T, written
//! for the state wₖ = (I − Ac T/2) xₖ − (T/2) Bc yₖ, gives
//!
//! ```text
//! wₖ₊₁ = Ad wₖ + Bd yₖ,   uₖ = Cd wₖ + Dd yₖ,
//! P = (I − Ac T/2)⁻¹,  Ad = (I + Ac T/2) P,  Bd = T P Bc,  Cd = Cc P,  Dd = Dc + (T/2) Cc P Bc,
//! ```
//!
//! which maps s = (2/T)(z − 1)/(z + 1): stable controllers stay stable and the DC gain
//! Dd + Cd (I − Ad)⁻¹ Bd equals Dc − Cc Ac⁻¹ Bc.

use super::Controller;
use nalgebra::DMatrix;

/// A discrete-time controller wₖ₊₁ = Ad wₖ + Bd yₖ, uₖ = Cd wₖ + Dd yₖ.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteController {
    /// State matrix.
    pub ad: DMatrix<f64>,
    /// Input matrix (from the controller's input: the measured outputs, or the model's
    /// states for a dynamic state feedback).
    pub bd: DMatrix<f64>,
    /// Output matrix (to the controls).
    pub cd: DMatrix<f64>,
    /// Feedthrough.
    pub dd: DMatrix<f64>,
    /// Sample time, s.
    pub sample_time: f64,
}

/// Why a controller cannot be discretized.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiscretizeError {
    /// The sample time is not a positive finite number.
    #[error("the sample time must be a positive number of seconds; got {0}")]
    SampleTime(f64),
    /// I − Ac T/2 is singular: Ac has the eigenvalue 2/T.
    #[error(
        "cannot discretize: I - Ac*T/2 is singular (the controller has a pole at 2/T = {0} rad/s)"
    )]
    Singular(f64),
}

/// The Tustin discretization of `controller` at `sample_time` (a state feedback is static
/// and stays u = K x: Ad, Bd, Cd are empty and Dd = K).
pub fn tustin(
    controller: &Controller,
    sample_time: f64,
) -> Result<DiscreteController, DiscretizeError> {
    if !(sample_time.is_finite() && sample_time > 0.0) {
        return Err(DiscretizeError::SampleTime(sample_time));
    }
    let (ac, bc, cc, dc) = match controller {
        Controller::StateFeedback { k } => {
            return Ok(DiscreteController {
                ad: DMatrix::zeros(0, 0),
                bd: DMatrix::zeros(0, k.ncols()),
                cd: DMatrix::zeros(k.nrows(), 0),
                dd: k.clone(),
                sample_time,
            });
        }
        // The same formulas whatever the controller reads (y, or x for a dynamic state
        // feedback).
        Controller::OutputFeedback { ac, bc, cc, dc }
        | Controller::DynamicStateFeedback { ac, bc, cc, dc } => (ac, bc, cc, dc),
    };
    let n = ac.nrows();
    let half = 0.5 * sample_time;
    let identity = DMatrix::<f64>::identity(n, n);
    let p = crate::linalg::inverse_cofactor_or_lu(&identity - ac * half)
        .ok_or(DiscretizeError::Singular(2.0 / sample_time))?;
    let ad = (&identity + ac * half) * &p;
    let bd = &p * bc * sample_time;
    let cd = cc * &p;
    let dd = dc + cc * &p * bc * half;
    Ok(DiscreteController {
        ad,
        bd,
        cd,
        dd,
        sample_time,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn a_first_order_lag_matches_the_bilinear_map() {
        // 1/(s + 1) at T = 0.1: H(z) = T(z + 1)/((2 + T)z − (2 − T)).
        let c = Controller::OutputFeedback {
            ac: m(1, 1, &[-1.0]),
            bc: m(1, 1, &[1.0]),
            cc: m(1, 1, &[1.0]),
            dc: m(1, 1, &[0.0]),
        };
        let d = tustin(&c, 0.1).unwrap();
        let pole = d.ad[(0, 0)];
        assert!((pole - 1.9 / 2.1).abs() < 1e-15);
        // H(z) at z = 1 (DC) is 1.
        let dc_gain = d.dd[(0, 0)] + d.cd[(0, 0)] * d.bd[(0, 0)] / (1.0 - pole);
        assert!((dc_gain - 1.0).abs() < 1e-14);
        // Feedthrough of H(z) at z → ∞ is T/(2 + T).
        assert!((d.dd[(0, 0)] - 0.1 / 2.1).abs() < 1e-15);
    }

    #[test]
    fn dc_gain_is_preserved() {
        let c = Controller::OutputFeedback {
            ac: m(2, 2, &[-3.0, 1.0, -2.0, -0.5]),
            bc: m(2, 1, &[1.0, -2.0]),
            cc: m(1, 2, &[0.5, 4.0]),
            dc: m(1, 1, &[0.25]),
        };
        let Controller::OutputFeedback { ac, bc, cc, dc } = &c else {
            unreachable!()
        };
        let d = tustin(&c, 0.01).unwrap();
        let continuous = dc - cc * crate::linalg::inverse(ac).unwrap() * bc;
        let identity = DMatrix::identity(2, 2);
        let discrete = &d.dd + &d.cd * crate::linalg::inverse(&(identity - &d.ad)).unwrap() * &d.bd;
        assert!((continuous - discrete).amax() < 1e-12);
    }

    #[test]
    fn bad_sample_times_are_errors() {
        let c = Controller::StateFeedback { k: m(1, 1, &[2.0]) };
        assert_eq!(
            tustin(&c, 0.0).unwrap_err(),
            DiscretizeError::SampleTime(0.0)
        );
        assert!(tustin(&c, f64::NAN).is_err());
        let pole = Controller::OutputFeedback {
            ac: m(1, 1, &[20.0]),
            bc: m(1, 1, &[1.0]),
            cc: m(1, 1, &[1.0]),
            dc: m(1, 1, &[0.0]),
        };
        assert_eq!(
            tustin(&pole, 0.1).unwrap_err(),
            DiscretizeError::Singular(20.0)
        );
    }
}
