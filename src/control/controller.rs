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
        let shapes = self.required_shapes(states, controls, measured);
        for (m, (matrix, expected)) in self.matrices().into_iter().zip(shapes) {
            if m.shape() != expected {
                return Err(ShapeMismatch {
                    matrix,
                    got: m.shape(),
                    expected,
                });
            }
        }
        Ok(())
    }

    /// The controller with its empty matrices (a static output feedback's Ac, Bc and Cc
    /// written `[]`, 0×0) in the 0-row or 0-column shape the model needs, checked as by
    /// [`Controller::check_shapes`].
    pub fn with_model_shapes(
        mut self,
        states: usize,
        controls: usize,
        measured: usize,
    ) -> Result<Controller, ShapeMismatch> {
        let shapes = self.required_shapes(states, controls, measured);
        for (m, (_, (rows, cols))) in self.matrices_mut().into_iter().zip(shapes) {
            if m.is_empty() && (rows == 0 || cols == 0) {
                *m = DMatrix::zeros(rows, cols);
            }
        }
        self.check_shapes(states, controls, measured)?;
        Ok(self)
    }

    /// The name and the shape of each matrix that a model with `states` states, `controls`
    /// controls and `measured` measured outputs needs, in the order of [`Controller::matrices`].
    fn required_shapes(
        &self,
        states: usize,
        controls: usize,
        measured: usize,
    ) -> Vec<(&'static str, (usize, usize))> {
        let order = self.order();
        // What the controller reads: the measured outputs, or the model's states.
        let inputs = match self {
            Controller::StateFeedback { .. } => {
                return vec![("K", (controls, states))];
            }
            Controller::OutputFeedback { .. } => measured,
            Controller::DynamicStateFeedback { .. } => states,
        };
        vec![
            ("Ac", (order, order)),
            ("Bc", (order, inputs)),
            ("Cc", (controls, order)),
            ("Dc", (controls, inputs)),
        ]
    }

    /// The matrices: K, or Ac, Bc, Cc, Dc.
    fn matrices(&self) -> Vec<&DMatrix<f64>> {
        match self {
            Controller::StateFeedback { k } => vec![k],
            Controller::OutputFeedback { ac, bc, cc, dc }
            | Controller::DynamicStateFeedback { ac, bc, cc, dc } => vec![ac, bc, cc, dc],
        }
    }

    /// [`Controller::matrices`], to change.
    fn matrices_mut(&mut self) -> Vec<&mut DMatrix<f64>> {
        match self {
            Controller::StateFeedback { k } => vec![k],
            Controller::OutputFeedback { ac, bc, cc, dc }
            | Controller::DynamicStateFeedback { ac, bc, cc, dc } => vec![ac, bc, cc, dc],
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
            Controller::OutputFeedback { dc, .. } => crate::linalg::inverse_cofactor_or_lu(
                DMatrix::identity(controls, controls) - dc * d_yu,
            ),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn zeros(rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::zeros(rows, cols)
    }

    fn mismatch(
        matrix: &'static str,
        got: (usize, usize),
        expected: (usize, usize),
    ) -> ShapeMismatch {
        ShapeMismatch {
            matrix,
            got,
            expected,
        }
    }

    /// Each kind's matrices against a model of 4 states, 1 control and 2 measured outputs:
    /// the first that does not fit is named, with its shape and the one needed.
    #[test]
    fn check_shapes_names_the_first_matrix_that_does_not_fit() {
        let k = Controller::StateFeedback { k: zeros(1, 4) };
        assert_eq!(k.check_shapes(4, 1, 2), Ok(()));
        assert_eq!(k.check_shapes(5, 1, 2), Err(mismatch("K", (1, 4), (1, 5))));
        let output = |bc: DMatrix<f64>, dc: DMatrix<f64>| Controller::OutputFeedback {
            ac: zeros(3, 3),
            bc,
            cc: zeros(1, 3),
            dc,
        };
        assert_eq!(
            output(zeros(3, 2), zeros(1, 2)).check_shapes(4, 1, 2),
            Ok(())
        );
        assert_eq!(
            output(zeros(3, 4), zeros(1, 4)).check_shapes(4, 1, 2),
            Err(mismatch("Bc", (3, 4), (3, 2)))
        );
        assert_eq!(
            output(zeros(3, 2), zeros(2, 2)).check_shapes(4, 1, 2),
            Err(mismatch("Dc", (2, 2), (1, 2)))
        );
        // A dynamic state feedback reads the states where an output feedback reads y.
        let dynamic = Controller::DynamicStateFeedback {
            ac: zeros(2, 2),
            bc: zeros(2, 4),
            cc: zeros(1, 2),
            dc: zeros(1, 4),
        };
        assert_eq!(dynamic.check_shapes(4, 1, 2), Ok(()));
        assert_eq!(
            dynamic.check_shapes(4, 1, 4),
            Ok(()),
            "the measured outputs do not matter"
        );
        assert_eq!(
            dynamic.check_shapes(3, 1, 2),
            Err(mismatch("Bc", (2, 4), (2, 3)))
        );
    }

    /// A static output feedback written with `[]` for Ac, Bc and Cc: the empty matrices get
    /// their 0-row or 0-column shape, which the strict check needs; an empty matrix where
    /// the model needs entries stays an error.
    #[test]
    fn with_model_shapes_gives_empty_matrices_their_shape() {
        let static_gain = Controller::OutputFeedback {
            ac: zeros(0, 0),
            bc: zeros(0, 0),
            cc: zeros(0, 0),
            dc: zeros(1, 2),
        };
        assert_eq!(
            static_gain.check_shapes(4, 1, 2),
            Err(mismatch("Bc", (0, 0), (0, 2)))
        );
        let fitted = static_gain.with_model_shapes(4, 1, 2).unwrap();
        assert_eq!(fitted.check_shapes(4, 1, 2), Ok(()));
        match &fitted {
            Controller::OutputFeedback { ac, bc, cc, .. } => {
                assert_eq!(
                    (ac.shape(), bc.shape(), cc.shape()),
                    ((0, 0), (0, 2), (1, 0))
                );
            }
            other => panic!("{other:?}"),
        }
        let empty_gain = Controller::StateFeedback { k: zeros(0, 0) };
        assert_eq!(
            empty_gain.with_model_shapes(4, 1, 2),
            Err(mismatch("K", (0, 0), (1, 4)))
        );
        let empty_input = Controller::OutputFeedback {
            ac: zeros(1, 1),
            bc: zeros(0, 0),
            cc: zeros(1, 1),
            dc: zeros(1, 2),
        };
        assert_eq!(
            empty_input.with_model_shapes(4, 1, 2),
            Err(mismatch("Bc", (0, 0), (1, 2)))
        );
    }
}
