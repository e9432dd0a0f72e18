//! Mechanics: from a spec to equations of motion and a state-space model, in named phases
//! (after SymPy's `LagrangesMethod` and linearizer):
//!
//! 1. [`model`] — [`Model::from_spec`]: symbols, parsed expressions, energy terms T, V, D,
//!    actuators and outputs;
//! 2. [`lagrange`] — [`EquationsOfMotion::derive`]: the Euler–Lagrange equation per coordinate;
//! 3. [`linearize`] — [`linearize()`](linearize::linearize): static equilibrium, then
//!    M, C, K, F, G, G_rate (symbolic and numeric);
//! 4. [`state_space`] — [`state_space()`](state_space::state_space): A, B, E and the output
//!    matrices.
//!
//! [`Derivation::from_spec`] runs all four.

pub mod error;
pub mod lagrange;
pub mod linearize;
pub mod model;
pub mod state_space;

pub use error::ModelError;
pub use lagrange::{Equation, EquationsOfMotion};
pub use linearize::{LinearModel, SymbolicMatrix};
pub use model::Model;
pub use state_space::{OutputMatrices, StateSpace};

use crate::spec::{Spec, SynthesisSettings};

/// Everything derived from one spec.
#[derive(Clone, Debug)]
pub struct Derivation {
    /// The symbolic model.
    pub model: Model,
    /// Its equations of motion.
    pub equations: EquationsOfMotion,
    /// The linearization about the static equilibrium.
    pub linear: LinearModel,
    /// The state-space model.
    pub state_space: StateSpace,
    /// The spec's `[synthesis]` settings (defaults if it has none), for the H∞ synthesis.
    pub synthesis: SynthesisSettings,
}

impl Derivation {
    /// Runs every phase on a validated spec.
    pub fn from_spec(spec: &Spec) -> Result<Derivation, ModelError> {
        let model = Model::from_spec(spec)?;
        let equations = EquationsOfMotion::derive(&model);
        let linear = linearize::linearize(&model, &equations)?;
        let state_space = state_space::state_space(&model, &linear)?;
        Ok(Derivation {
            model,
            equations,
            linear,
            state_space,
            synthesis: SynthesisSettings::from_spec(spec),
        })
    }
}
