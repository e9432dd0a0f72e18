//! Continuous-time linear systems: a state-space model and the generalized plant of H∞ design.
//!
//! ```text
//! StateSpace:        ẋ = A x + B u,            y = C x + D u
//! GeneralizedPlant:  ẋ = A x + B₁ w + B₂ u,    z = C₁ x + D₁₁ w + D₁₂ u
//! OutputFeedbackPlant: the same, and the measured output y = C₂ x + D₂₁ w + D₂₂ u
//! ```
//!
//! w is the disturbance, u the control input, z the performance output. The state feedback
//! u = K x closes the loop to the system w → z
//!
//! ```text
//! ẋ = (A + B₂K) x + B₁ w,    z = (C₁ + D₁₂K) x + D₁₁ w.
//! ```
//!
//! A dynamic controller ẋc = Ac xc + Bc y, u = Cc xc + Dc y closes it (when I − Dc D₂₂ is
//! invertible, R = (I − Dc D₂₂)⁻¹) with u = R (Dc C₂ x + Cc xc + Dc D₂₁ w) and y = C₂x + D₂₁w +
//! D₂₂u, i.e. u = Uₓ x + U_c xc + U_w w and y = Yₓ x + Y_c xc + Y_w w, to
//!
//! ```text
//! ⎡ẋ ⎤   ⎡ A + B₂Uₓ     B₂U_c       ⎤ ⎡x ⎤   ⎡ B₁ + B₂U_w ⎤
//! ⎣ẋc⎦ = ⎣ Bc Yₓ       Ac + Bc Y_c  ⎦ ⎣xc⎦ + ⎣ Bc Y_w     ⎦ w,
//! z = [C₁ + D₁₂Uₓ   D₁₂U_c] [x; xc] + (D₁₁ + D₁₂U_w) w.
//! ```
//!
//! Constructors check dimensions and finiteness, so the algorithms downstream may index freely.

use nalgebra::{DMatrix, stack};
use thiserror::Error;

/// Errors of system construction.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SystemError {
    /// A matrix has the wrong shape.
    #[error("{name} is {got:?}, expected {expected:?}")]
    DimensionMismatch {
        /// Name of the matrix.
        name: &'static str,
        /// Its shape.
        got: (usize, usize),
        /// The shape implied by the other matrices.
        expected: (usize, usize),
    },
    /// A matrix contains NaN or infinity.
    #[error("{0} contains NaN or infinite entries")]
    NonFinite(&'static str),
    /// A scaling factor is not positive and finite.
    #[error("scaling factors of {0} must be positive and finite")]
    InvalidScaling(&'static str),
    /// I − Dc·D₂₂ is singular: the loop through the controller's feedthrough is not
    /// well-posed.
    #[error("the feedback loop is ill-posed: I − Dc·D22 is singular")]
    IllPosedLoop,
    /// The H∞ problem is empty: no disturbance w, no performance output z, or no path from
    /// w to z for any controller. ‖T_zw‖∞ is then 0 whatever the controller, and a solver
    /// asked to minimize it fails in ways that say nothing about why (unbounded or
    /// degenerate LMIs, a singular Riccati equation).
    #[error("nothing to attenuate: {0}")]
    NothingToAttenuate(&'static str),
    /// An index of a row, column or channel beyond the plant's.
    #[error("{what} {index} is out of range: there are {len}")]
    IndexOutOfRange {
        /// What is indexed.
        what: &'static str,
        /// The index given.
        index: usize,
        /// How many there are.
        len: usize,
    },
}

fn check(
    name: &'static str,
    m: &DMatrix<f64>,
    expected: (usize, usize),
) -> Result<(), SystemError> {
    if m.shape() != expected {
        return Err(SystemError::DimensionMismatch {
            name,
            got: m.shape(),
            expected,
        });
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(SystemError::NonFinite(name));
    }
    Ok(())
}

/// A continuous-time state-space model (A, B, C, D).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl StateSpace {
    /// Build and check a model; n = rows of A, m = columns of B, p = rows of C.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<StateSpace, SystemError> {
        let n = a.nrows();
        let (m, p) = (b.ncols(), c.nrows());
        check("A", &a, (n, n))?;
        check("B", &b, (n, m))?;
        check("C", &c, (p, n))?;
        check("D", &d, (p, m))?;
        Ok(StateSpace { a, b, c, d })
    }

    /// The state matrix A.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// The input matrix B.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// The output matrix C.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// The feedthrough matrix D.
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// Number of states.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs.
    pub fn noutputs(&self) -> usize {
        self.c.nrows()
    }
}

/// The generalized plant (A, B₁, B₂, C₁, D₁₁, D₁₂) of state-feedback H∞ design.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralizedPlant {
    a: DMatrix<f64>,
    b1: DMatrix<f64>,
    b2: DMatrix<f64>,
    c1: DMatrix<f64>,
    d11: DMatrix<f64>,
    d12: DMatrix<f64>,
}

impl GeneralizedPlant {
    /// Build and check a plant; n = rows of A, n_w = columns of B₁, n_u = columns of B₂,
    /// n_z = rows of C₁.
    pub fn new(
        a: DMatrix<f64>,
        b1: DMatrix<f64>,
        b2: DMatrix<f64>,
        c1: DMatrix<f64>,
        d11: DMatrix<f64>,
        d12: DMatrix<f64>,
    ) -> Result<GeneralizedPlant, SystemError> {
        let n = a.nrows();
        let (nw, nu, nz) = (b1.ncols(), b2.ncols(), c1.nrows());
        check("A", &a, (n, n))?;
        check("B1", &b1, (n, nw))?;
        check("B2", &b2, (n, nu))?;
        check("C1", &c1, (nz, n))?;
        check("D11", &d11, (nz, nw))?;
        check("D12", &d12, (nz, nu))?;
        Ok(GeneralizedPlant {
            a,
            b1,
            b2,
            c1,
            d11,
            d12,
        })
    }

    /// A plant with D₁₁ = 0.
    pub fn without_feedthrough(
        a: DMatrix<f64>,
        b1: DMatrix<f64>,
        b2: DMatrix<f64>,
        c1: DMatrix<f64>,
        d12: DMatrix<f64>,
    ) -> Result<GeneralizedPlant, SystemError> {
        let d11 = DMatrix::zeros(c1.nrows(), b1.ncols());
        GeneralizedPlant::new(a, b1, b2, c1, d11, d12)
    }

    /// A.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// B₁ (disturbance input).
    pub fn b1(&self) -> &DMatrix<f64> {
        &self.b1
    }
    /// B₂ (control input).
    pub fn b2(&self) -> &DMatrix<f64> {
        &self.b2
    }
    /// C₁ (performance output).
    pub fn c1(&self) -> &DMatrix<f64> {
        &self.c1
    }
    /// D₁₁ (disturbance feedthrough).
    pub fn d11(&self) -> &DMatrix<f64> {
        &self.d11
    }
    /// D₁₂ (control feedthrough).
    pub fn d12(&self) -> &DMatrix<f64> {
        &self.d12
    }
    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }
    /// Number of disturbances n_w.
    pub fn ndisturbances(&self) -> usize {
        self.b1.ncols()
    }
    /// Number of control inputs n_u.
    pub fn ncontrols(&self) -> usize {
        self.b2.ncols()
    }
    /// Number of performance outputs n_z.
    pub fn nperformance(&self) -> usize {
        self.c1.nrows()
    }

    /// The open loop w → z (u = 0).
    pub fn open_loop(&self) -> StateSpace {
        StateSpace {
            a: self.a.clone(),
            b: self.b1.clone(),
            c: self.c1.clone(),
            d: self.d11.clone(),
        }
    }

    /// The closed loop w → z under u = K x.
    pub fn closed_loop(&self, k: &DMatrix<f64>) -> Result<StateSpace, SystemError> {
        check("K", k, (self.ncontrols(), self.nstates()))?;
        Ok(StateSpace {
            a: &self.a + &self.b2 * k,
            b: self.b1.clone(),
            c: &self.c1 + &self.d12 * k,
            d: self.d11.clone(),
        })
    }
}

/// The generalized plant of output-feedback H∞ design: a [`GeneralizedPlant`] and the measured
/// output y = C₂ x + D₂₁ w + D₂₂ u.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFeedbackPlant {
    plant: GeneralizedPlant,
    c2: DMatrix<f64>,
    d21: DMatrix<f64>,
    d22: DMatrix<f64>,
}

/// Whether a matrix is all zeros (an empty one is).
fn all_zero(m: &DMatrix<f64>) -> bool {
    m.iter().all(|&v| v == 0.0)
}

impl GeneralizedPlant {
    /// The H∞ problem of state feedback has something to minimize: w and z exist, and w
    /// enters the plant (B₁ ≠ 0) or z directly (D₁₁ ≠ 0); otherwise T_zw = 0 for every gain.
    pub fn check_attenuation_problem(&self) -> Result<(), SystemError> {
        if self.ndisturbances() == 0 {
            return Err(SystemError::NothingToAttenuate(
                "the plant has no disturbance input w",
            ));
        }
        if self.nperformance() == 0 {
            return Err(SystemError::NothingToAttenuate(
                "the plant has no performance output z",
            ));
        }
        if all_zero(&self.b1) && all_zero(&self.d11) {
            return Err(SystemError::NothingToAttenuate(
                "no disturbance enters the plant (B1 = 0 and D11 = 0), so ‖T_zw‖∞ = 0 \
                 for every controller",
            ));
        }
        Ok(())
    }
}

impl OutputFeedbackPlant {
    /// [`GeneralizedPlant::check_attenuation_problem`] for output feedback, where w may also
    /// reach z through the measurements alone (D₂₁ ≠ 0: sensor noise).
    pub fn check_attenuation_problem(&self) -> Result<(), SystemError> {
        let p = &self.plant;
        if p.ndisturbances() > 0 && p.nperformance() > 0 && !all_zero(&self.d21) {
            return Ok(());
        }
        p.check_attenuation_problem()
    }

    /// Build and check a plant; n_y = rows of C₂.
    pub fn new(
        plant: GeneralizedPlant,
        c2: DMatrix<f64>,
        d21: DMatrix<f64>,
        d22: DMatrix<f64>,
    ) -> Result<OutputFeedbackPlant, SystemError> {
        let ny = c2.nrows();
        check("C2", &c2, (ny, plant.nstates()))?;
        check("D21", &d21, (ny, plant.ndisturbances()))?;
        check("D22", &d22, (ny, plant.ncontrols()))?;
        Ok(OutputFeedbackPlant {
            plant,
            c2,
            d21,
            d22,
        })
    }

    /// The part without the measurement (for state feedback).
    pub fn plant(&self) -> &GeneralizedPlant {
        &self.plant
    }
    /// C₂ (measured output).
    pub fn c2(&self) -> &DMatrix<f64> {
        &self.c2
    }
    /// D₂₁ (disturbance to measurement).
    pub fn d21(&self) -> &DMatrix<f64> {
        &self.d21
    }
    /// D₂₂ (control to measurement).
    pub fn d22(&self) -> &DMatrix<f64> {
        &self.d22
    }
    /// Number of measured outputs n_y.
    pub fn nmeasured(&self) -> usize {
        self.c2.nrows()
    }

    /// (n, n_w, n_u, n_z, n_y): states, disturbances, controls, performance outputs and
    /// measured outputs.
    pub fn dimensions(&self) -> (usize, usize, usize, usize, usize) {
        let p = &self.plant;
        (
            p.nstates(),
            p.ndisturbances(),
            p.ncontrols(),
            p.nperformance(),
            self.nmeasured(),
        )
    }

    /// The closed loop w → z under the dynamic controller ẋc = Ac xc + Bc y,
    /// u = Cc xc + Dc y (state [x; xc]; see the module docs).
    pub fn closed_loop(
        &self,
        ac: &DMatrix<f64>,
        bc: &DMatrix<f64>,
        cc: &DMatrix<f64>,
        dc: &DMatrix<f64>,
    ) -> Result<StateSpace, SystemError> {
        let p = &self.plant;
        let (nu, ny, nk) = (p.ncontrols(), self.nmeasured(), ac.nrows());
        check("Ac", ac, (nk, nk))?;
        check("Bc", bc, (nk, ny))?;
        check("Cc", cc, (nu, nk))?;
        check("Dc", dc, (nu, ny))?;
        let r = crate::linalg::inverse_cofactor_or_lu(DMatrix::identity(nu, nu) - dc * &self.d22)
            .ok_or(SystemError::IllPosedLoop)?;
        let ux = &r * dc * &self.c2;
        let uc = &r * cc;
        let uw = &r * dc * &self.d21;
        let yx = &self.c2 + &self.d22 * &ux;
        let yc = &self.d22 * &uc;
        let yw = &self.d21 + &self.d22 * &uw;
        let a = stack![p.a() + p.b2() * &ux, p.b2() * &uc; bc * &yx, ac + bc * &yc];
        let b = stack![p.b1() + p.b2() * &uw; bc * &yw];
        let c = stack![p.c1() + p.d12() * &ux, p.d12() * &uc];
        let d = p.d11() + p.d12() * &uw;
        StateSpace::new(a, b, c, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dimensions_are_checked() {
        let z = |r, c| DMatrix::<f64>::zeros(r, c);
        assert!(StateSpace::new(z(2, 2), z(2, 1), z(3, 2), z(3, 1)).is_ok());
        assert_eq!(
            StateSpace::new(z(2, 2), z(2, 1), z(3, 2), z(3, 2)),
            Err(SystemError::DimensionMismatch {
                name: "D",
                got: (3, 2),
                expected: (3, 1)
            })
        );
        assert!(StateSpace::new(z(2, 3), z(2, 1), z(3, 2), z(3, 1)).is_err());
        let mut a = z(2, 2);
        a[(0, 1)] = f64::NAN;
        assert_eq!(
            StateSpace::new(a, z(2, 1), z(3, 2), z(3, 1)),
            Err(SystemError::NonFinite("A"))
        );
        let p = GeneralizedPlant::without_feedthrough(z(2, 2), z(2, 1), z(2, 1), z(2, 2), z(2, 1))
            .unwrap();
        assert!(p.closed_loop(&z(1, 2)).is_ok());
        assert!(p.closed_loop(&z(2, 1)).is_err());
        assert!(
            GeneralizedPlant::new(z(2, 2), z(2, 1), z(2, 1), z(2, 2), z(1, 1), z(2, 1)).is_err()
        );
    }

    #[test]
    fn closed_loop_matrices() {
        let m = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        let p = GeneralizedPlant::new(
            m(2, 2, &[0.0, 1.0, -1.0, -1.0]),
            m(2, 1, &[0.0, 1.0]),
            m(2, 1, &[1.0, 0.0]),
            m(1, 2, &[1.0, 0.0]),
            m(1, 1, &[0.5]),
            m(1, 1, &[2.0]),
        )
        .unwrap();
        let cl = p.closed_loop(&m(1, 2, &[-1.0, -2.0])).unwrap();
        assert_eq!(cl.a(), &m(2, 2, &[-1.0, -1.0, -1.0, -1.0]));
        assert_eq!(cl.c(), &m(1, 2, &[-1.0, -4.0]));
        assert_eq!(cl.d(), &m(1, 1, &[0.5]));
    }

    #[test]
    fn dynamic_closed_loop() {
        let m = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        let p = GeneralizedPlant::new(
            m(1, 1, &[-1.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[2.0]),
            m(1, 1, &[1.0]),
            m(1, 1, &[0.0]),
            m(1, 1, &[0.5]),
        )
        .unwrap();
        let of =
            OutputFeedbackPlant::new(p.clone(), m(1, 1, &[3.0]), m(1, 1, &[0.1]), m(1, 1, &[0.0]))
                .unwrap();
        // A static controller u = Dc y is state feedback K = Dc C2 when D21 = D22 = 0 ...
        let z = DMatrix::<f64>::zeros;
        let cl = of
            .closed_loop(&z(0, 0), &z(0, 1), &z(1, 0), &m(1, 1, &[-2.0]))
            .unwrap();
        assert_eq!(cl.a(), &m(1, 1, &[-1.0 + 2.0 * -2.0 * 3.0]));
        assert_eq!(cl.b(), &m(1, 1, &[1.0 + 2.0 * -2.0 * 0.1]));
        assert_eq!(cl.d(), &m(1, 1, &[0.5 * -2.0 * 0.1]));
        // ... and with D22 ≠ 0 the loop u = Dc (C2 x + D22 u) gives u = Dc C2 x / (1 − Dc D22).
        let of = OutputFeedbackPlant::new(p, m(1, 1, &[3.0]), m(1, 1, &[0.0]), m(1, 1, &[0.25]))
            .unwrap();
        let cl = of
            .closed_loop(
                &m(1, 1, &[-5.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[-2.0]),
            )
            .unwrap();
        let r = 1.0 / (1.0 + 2.0 * 0.25);
        let expected = m(
            2,
            2,
            &[
                -1.0 + 2.0 * r * -2.0 * 3.0,
                2.0 * r,
                3.0 + 0.25 * r * -2.0 * 3.0,
                -5.0 + 0.25 * r,
            ],
        );
        assert!((cl.a() - expected).amax() < 1e-15, "{}", cl.a());
        assert_eq!(
            of.closed_loop(
                &m(1, 1, &[-5.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[4.0])
            ),
            Err(SystemError::IllPosedLoop)
        );
        assert!(
            of.closed_loop(&z(1, 1), &z(1, 2), &z(1, 1), &z(1, 1))
                .is_err()
        );
    }
}
