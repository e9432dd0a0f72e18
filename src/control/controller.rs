//! Controllers as the rest of the pipeline (simulation, code generation, reports) sees them:
//! plain numeric matrices in the model's own, unscaled units.
//!
//! * state feedback: u = K x, with x the model's state [q; q̇];
//! * dynamic output feedback: ẋc = Ac xc + Bc y, u = Cc xc + Dc y, with y the model's measured
//!   outputs (in the order of the spec's `measured_outputs`).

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
}

impl Controller {
    /// Number of controller states (0 for state feedback).
    pub fn order(&self) -> usize {
        match self {
            Controller::StateFeedback { .. } => 0,
            Controller::OutputFeedback { ac, .. } => ac.nrows(),
        }
    }

    /// Number of controls it drives.
    pub fn outputs(&self) -> usize {
        match self {
            Controller::StateFeedback { k } => k.nrows(),
            Controller::OutputFeedback { cc, .. } => cc.nrows(),
        }
    }
}
