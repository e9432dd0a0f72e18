//! Controllers as the rest of the pipeline (simulation, code generation, reports) sees them:
//! plain numeric matrices in the model's own, unscaled units.
//!
//! * state feedback: u = K x, with x the model's state [q; q̇];
//! * dynamic output feedback: ẋc = Ac xc + Bc y, u = Cc xc + Dc y, with y the model's measured
//!   outputs (in the order of the spec's `measured_outputs`);
//! * dynamic state feedback: ẋc = Ac xc + Bc x, u = Cc xc + Dc x — a state feedback that runs
//!   filters of its own (the robust design's frequency weights, whose states its gain feeds
//!   back: [`crate::synthesis::robust_controller`]).

use std::fmt;

use nalgebra::DMatrix;

/// A linear controller acting on a model.
#[derive(Clone, Debug, PartialEq)]
pub enum Controller {
    /// u = K x.
    StateFeedback {
        /// Gain, controls × states.
        k: DMatrix<f64>,
    },
    /// ẋc = Ac xc + Bc y, u = Cc xc + Dc y.
    OutputFeedback {
        /// Controller state matrix.
        ac: DMatrix<f64>,
        /// Controller input matrix (from the measured outputs).
        bc: DMatrix<f64>,
        /// Controller output matrix (to the controls).
        cc: DMatrix<f64>,
        /// Controller feedthrough.
        dc: DMatrix<f64>,
    },
    /// ẋc = Ac xc + Bc x, u = Cc xc + Dc x.
    DynamicStateFeedback {
        /// Controller state matrix.
        ac: DMatrix<f64>,
        /// Controller input matrix (from the model's states).
        bc: DMatrix<f64>,
        /// Controller output matrix (to the controls).
        cc: DMatrix<f64>,
        /// Feedthrough from the model's states.
        dc: DMatrix<f64>,
    },
}

impl Controller {
    /// Number of controller states (0 for state feedback).
    pub fn order(&self) -> usize {
        match self {
            Controller::StateFeedback { .. } => 0,
            Controller::OutputFeedback { ac, .. } | Controller::DynamicStateFeedback { ac, .. } => {
                ac.nrows()
            }
        }
    }

    /// Number of controls it drives.
    pub fn outputs(&self) -> usize {
        match self {
            Controller::StateFeedback { k } => k.nrows(),
            Controller::OutputFeedback { cc, .. } | Controller::DynamicStateFeedback { cc, .. } => {
                cc.nrows()
            }
        }
    }

    /// Checks the shape of every matrix against a model with `states` states, `controls`
    /// controls and `measured` measured outputs (a state feedback, static or dynamic, does not
    /// use `measured`, an output feedback not `states`; the order is the number of rows of Ac).
    pub fn check_shapes(
        &self,
        states: usize,
        controls: usize,
        measured: usize,
    ) -> Result<(), ShapeMismatch> {
        let expect = |matrix: &'static str, m: &DMatrix<f64>, rows: usize, cols: usize| {
            if m.shape() == (rows, cols) {
                Ok(())
            } else {
                Err(ShapeMismatch {
                    matrix,
                    got: m.shape(),
                    expected: (rows, cols),
                })
            }
        };
        match self {
            Controller::StateFeedback { k } => expect("K", k, controls, states),
            Controller::OutputFeedback { ac, bc, cc, dc } => {
                let order = ac.nrows();
                expect("Ac", ac, order, order)?;
                expect("Bc", bc, order, measured)?;
                expect("Cc", cc, controls, order)?;
                expect("Dc", dc, controls, measured)
            }
            Controller::DynamicStateFeedback { ac, bc, cc, dc } => {
                let order = ac.nrows();
                expect("Ac", ac, order, order)?;
                expect("Bc", bc, order, states)?;
                expect("Cc", cc, controls, order)?;
                expect("Dc", dc, controls, states)
            }
        }
    }

    /// (I − Dc·D_yu)⁻¹: the solution of the algebraic loop u = Cc xc + Dc (C x + D_yu u + …)
    /// for u, when the measured outputs depend on the controls directly (D_yu, measured ×
    /// controls); `None` when the loop is not well posed. The identity for a state feedback
    /// (static or dynamic: it does not read y).
    pub fn loop_inverse(&self, d_yu: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let controls = self.outputs();
        match self {
            Controller::StateFeedback { .. } | Controller::DynamicStateFeedback { .. } => {
                Some(DMatrix::identity(controls, controls))
            }
            Controller::OutputFeedback { dc, .. } => {
                (DMatrix::identity(controls, controls) - dc * d_yu).try_inverse()
            }
        }
    }
}

/// A controller matrix whose shape does not fit the model ([`Controller::check_shapes`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShapeMismatch {
    /// `K`, `Ac`, `Bc`, `Cc` or `Dc`.
    pub matrix: &'static str,
    /// Its shape (rows, columns).
    pub got: (usize, usize),
    /// The shape the model needs.
    pub expected: (usize, usize),
}

impl fmt::Display for ShapeMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} is {}×{}; expected {}×{}",
            self.matrix, self.got.0, self.got.1, self.expected.0, self.expected.1
        )
    }
}

impl std::error::Error for ShapeMismatch {}
