//! Simulation: road scenarios, closed loops, time responses, ride-comfort metrics and the
//! frequency response from the road to the seat.
//!
//! * `road.rs` — the speed breaker of the paper's Fig. 2, ISO 8608 random roads, a sine sweep,
//!   steps of disturbances that are not road heights, and what drives each disturbance (the
//!   road at a declared point or a corner named by the name rules, a step, or nothing);
//! * `closed_loop.rs` ([`ClosedLoop`]) — passive, state-feedback and output-feedback loops as one LTI system
//!   ξ̇ = A_cl ξ + B_cl w, and exact (matrix-exponential) discretization;
//! * `response.rs` ([`closed_loop_response`]) — time responses by exact discretization or RK4;
//! * `rk4.rs` ([`Rk4`]) — the fixed-step RK4 stepper that every RK4 of the library uses (allocation-free);
//! * `nonlinear.rs` ([`NonlinearPlant`]) — RK4 on the full equations of motion, M(q) q̈ = f;
//! * [`iso2631`] — the ISO 2631-1 W_k frequency weighting, weighted RMS and VDV;
//! * [`metrics`] — per loop: the spec's `[[metrics]]`, or by default peak/RMS seat heave,
//!   pitch and roll accelerations, weighted RMS, VDV, suspension travel, dynamic tyre load,
//!   actuator force; units from the spec; the comparison table;
//! * `frequency.rs` ([`singular_values`]) — singular values of the road → seat-acceleration frequency response;
//! * `scenario.rs` ([`ScenarioSettings`], [`run()`]) — the scenario settings (spec section `[simulation]`, the spec's declared
//!   road inputs and metrics, and the command line) and [`run`], which simulates the passive
//!   loop and every given controller.
//!
//! # Example
//!
//! ```
//! use std::path::Path;
//! use nalgebra::DMatrix;
//! use ridegen::control::Controller;
//! use ridegen::mechanics::Derivation;
//! use ridegen::sim::{MetricsTable, ScenarioSettings, metrics, run};
//!
//! let spec = ridegen::spec::load(Path::new("specs/quarter_car.toml"))?;
//! let car = Derivation::from_spec(&spec)?;
//! // A skyhook-like damper on the body velocity, u = −2000·ż_s (x = [z_s, z_u, ż_s, ż_u]).
//! let skyhook = Controller::StateFeedback { k: DMatrix::from_row_slice(1, 4, &[0.0, 0.0, -2000.0, 0.0]) };
//! let settings = ScenarioSettings::from_spec(&spec, &car.model)?; // the speed breaker
//! let simulation = run(&car, &settings, &[("skyhook".into(), skyhook)])?;
//! let table = MetricsTable::new(&metrics::evaluate(&car, &simulation)?);
//! let rms = table.row("RMS seat heave acceleration").unwrap();
//! assert!(rms.relative_to_passive[1].unwrap() < 0.0); // the body moves less
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub(crate) mod closed_loop;
pub(crate) mod frequency;
pub mod iso2631;
pub mod metrics;
pub(crate) mod nonlinear;
pub(crate) mod response;
pub(crate) mod rk4;
pub(crate) mod road;
pub(crate) mod scenario;

pub use closed_loop::{ClosedLoop, discretize};
pub use frequency::singular_values;
pub use metrics::{LoopMetrics, MetricsTable};
pub use nonlinear::NonlinearPlant;
pub use response::{Method, Response, TimeGrid};
pub use response::{closed_loop_response, disturbance_input};
pub use rk4::Rk4;
pub use road::{Axle, Side, Wheel};
pub use road::{
    Bump, Excitation, InputMapping, InputSource, RandomRoad, Road, RoadClass, RoadError, RoadPoint,
    RoadProfile, Step, Sweep,
};
pub use scenario::input_mapping;
pub use scenario::{ComfortCoordinates, DeclaredMetric};
pub use scenario::{
    Integrator, LoopRun, ScenarioKind, ScenarioSettings, Simulation, run, run_with,
};

/// Errors of the simulation layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A road could not be built or mapped.
    #[error(transparent)]
    Road(#[from] RoadError),
    /// A setting is out of range.
    #[error("{0}")]
    Parameter(String),
    /// A controller does not fit the model, or the loop is ill-posed.
    #[error("{0}")]
    Controller(String),
    /// The model has no coordinate or output that a metric needs.
    #[error("{0}")]
    Model(String),
    /// Something the simulation does not do.
    #[error("{0}")]
    Unsupported(String),
    /// The state became non-finite (an unstable loop) at this time.
    #[error(
        "the simulation diverged at t = {0} s (the closed loop is unstable or the time step too long)"
    )]
    Diverged(f64),
}
