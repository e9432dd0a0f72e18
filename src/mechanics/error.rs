//! Errors of the mechanics phases, each located in the spec: at the expression an element or
//! force is written with, or at the declaration of the coordinate an equation belongs to.

use crate::spec::{Location, SpecError};

/// What can go wrong between a validated spec and a state-space model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// An error located in the spec file (an expression that does not parse, an unknown
    /// symbol, a circular definition, an expression too large for the engine, ...).
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The mass matrix cannot be inverted; located at a coordinate without inertia.
    #[error("{location}: {message}")]
    SingularMass {
        /// The coordinate's declaration.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// The potential energy has no static equilibrium to linearize about; located at a
    /// coordinate whose forces do not balance.
    #[error("{location}: {message}")]
    NoEquilibrium {
        /// The coordinate's declaration.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
    /// The equations are outside what the linear state-space form covers (a derivative of too
    /// high an order, a term not finite or not differentiable at the operating point); located
    /// at the expression responsible.
    #[error("{location}: {message}")]
    Unsupported {
        /// The element's expression, the output, or the coordinate.
        location: Location,
        /// What is wrong; expected what.
        message: String,
    },
}

impl ModelError {
    /// The location of the error.
    pub fn location(&self) -> Option<&Location> {
        match self {
            ModelError::Spec(e) => e.location(),
            ModelError::SingularMass { location, .. }
            | ModelError::NoEquilibrium { location, .. }
            | ModelError::Unsupported { location, .. } => Some(location),
        }
    }
}
