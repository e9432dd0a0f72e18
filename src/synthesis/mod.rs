//! H∞ synthesis from a derivation: the glue between the model (specs, [`crate::mechanics`])
//! and the numerics of [`crate::control`].
//!
//! * [`plant`]: the generalized plants of a derivation, in the paper's formulation and the
//!   realizable one (weights, control effort, sensor noise from the spec's `[synthesis]`).
//! * [`synthesize`](mod@synthesize): the library entry point behind `ridegen synth` — PBH
//!   checks, the designs of a formulation, each verified, the controllers in the model's units,
//!   and the gain-bound sweep.

pub mod plant;
pub mod synthesize;

pub use plant::{Formulation, NamedPlant, PlantError, generalized_plant};
pub use synthesize::{
    OutputFeedbackResult, SolverInfo, StateFeedbackResult, SweepPoint, SweepValue, SynthError,
    SynthOptions, Synthesis, gain_sweep, sweep_bounds, synthesize, synthesize_all, synthesize_with,
};
