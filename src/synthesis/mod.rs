//! H∞ synthesis from a derivation: the glue between the model (specs, [`crate::mechanics`])
//! and the numerics of [`crate::control`].
//!
//! * `plant.rs`: the generalized plants of a derivation, in the paper's formulation and the
//!   realizable one (weights, control effort, sensor noise from the spec's `[synthesis]`).
//! * `synthesize.rs` ([`synthesize()`]): the library entry point behind `ridegen synth` — PBH
//!   checks, the designs of a formulation, each verified, the controllers in the model's units,
//!   and the gain-bound sweep.
//! * `robust.rs` ([`robust_design`]): the robust and constrained state feedback of
//!   `[synthesis.robust]` — the model re-derived at the corners of a parameter box, fault
//!   modes, limits and frequency weights, and each promise verified.
//! * `robust_controller.rs` ([`robust_controller()`]): that design as a controller of the model
//!   itself (the weights' filters run inside it), as `generate` exports it.
//! * `robust_analysis.rs`: that controller simulated at every vertex of
//!   the box, the worst case of each metric (`build`'s table), and the nominal output
//!   feedback analysed over the box.
//! * `robust_comfort.rs`: the ride-comfort promise per vertex — the W_k
//!   RMS of each comfort output with that controller against the passive car.

pub(crate) mod plant;
pub(crate) mod robust;
pub(crate) mod robust_analysis;
pub(crate) mod robust_comfort;
pub(crate) mod robust_controller;
pub(crate) mod synthesize;

pub use plant::{Formulation, NamedPlant, PlantError, generalized_plant};
pub use robust::{InteriorCheck, LimitCheck, LimitSweepPoint, VertexReport};
pub use robust::{
    LimitSelector, derive_with_parameters, feasibility_breaks, limit_sweep, robust_plant_at,
};
pub use robust::{RobustError, RobustSynthesis, robust_design};
pub use robust_analysis::{OutputFeedbackAnalysis, VertexModel, WorstCase};
pub use robust_analysis::{
    OutputFeedbackPoint, Place, output_feedback_over_box, vertex_models, worst_case_metrics,
};
pub use robust_comfort::ComfortCheck;
pub use robust_comfort::VertexComfort;
pub use robust_controller::robust_controller;
pub use synthesize::{
    GainSweepPoint, OutputFeedbackSynthesis, SolverInfo, StateFeedbackSynthesis, SweepValue,
    Synthesis, SynthesisError, SynthesisOptions, SynthesisProblem, gain_sweep, prepare,
    sweep_bounds, synthesize, synthesize_all, synthesize_with,
};
