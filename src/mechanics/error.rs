//! Errors of the mechanics phases.

use crate::spec::SpecError;

/// What can go wrong between a validated spec and a state-space model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// An error located in the spec file (an expression that does not parse, an unknown
    /// symbol, a circular definition, ...).
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The mass matrix cannot be inverted.
    #[error("error: {0}")]
    SingularMass(String),
    /// The potential energy has no static equilibrium to linearize about.
    #[error("error: {0}")]
    NoEquilibrium(String),
    /// The equations are outside what the linear state-space form covers.
    #[error("error: {0}")]
    Unsupported(String),
}
