//! ridegen: from a TOML description of a lumped mechanical system to audited equations of motion
//! and state-space models, H∞ controllers, simulations and generated code.
//!
//! # Entry points
//!
//! Each step of the pipeline is one function; each module has one error type.
//!
//! | step | function | result | error |
//! |---|---|---|---|
//! | load a spec | [`spec::load`] (or [`spec::from_str`]) | [`Spec`] | [`SpecError`] |
//! | derive | [`Derivation::from_spec`] | [`Derivation`]: equations of motion, [`mechanics::NumericStateSpace`], [`mechanics::SymbolicStateSpace`] | [`ModelError`] |
//! | synthesize | [`synthesis::synthesize`] | [`synthesis::Synthesis`], its designs' [`Controller`]s | [`synthesis::SynthesisError`] |
//! | simulate | [`sim::run`] with [`sim::ScenarioSettings`] | [`sim::Simulation`]; metrics [`sim::metrics::evaluate`] | [`sim::SimError`] |
//! | generate code | [`codegen::generate`] with [`codegen::GenerateOptions`]; a spec file's, as `ridegen generate`: [`codegen::generate_from_spec`] | [`codegen::GeneratedFile`]s; [`codegen::Generation`] | [`codegen::CodegenError`] |
//! | export FMUs | [`fmu::build`] with [`fmu::FmuOptions`]; a spec file's, as `ridegen fmu`: [`fmu::build_from_spec`] | [`fmu::Fmu`] | [`fmu::FmuError`] |
//! | audit | [`audit::audit`] against a [`spec::ReferenceFile`] | [`audit::Audit`] | [`ModelError`] |
//! | report | [`report::html`] | the self-contained HTML page | [`report::ReportError`] |
//!
//! ```
//! use std::path::Path;
//!
//! let spec = ridegen::spec::load(Path::new("specs/quarter_car.toml"))?;
//! let derivation = ridegen::Derivation::from_spec(&spec)?;
//! let a = &derivation.state_space.a;
//! println!("A is {}×{}", a.nrows(), a.ncols());
//! assert_eq!((a.nrows(), a.ncols()), (4, 4)); // two coordinates and their rates
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Modules
//!
//! The modules follow the pipeline:
//!
//! * [`spec`] loads and validates a spec file (TOML), keeping positions for error messages,
//!   and describes its keys (the JSON Schema and `docs/spec.md`, [`spec::json_schema`]);
//! * [`expr`] is the symbolic engine: canonical expressions, differentiation, printers;
//! * [`mechanics`] forms T, V, D and Q from the spec, applies the Euler–Lagrange equation,
//!   linearizes about the static equilibrium and builds the state-space model;
//! * [`control`] is the numeric control layer: H∞ norms, Riccati equations, LMIs on Clarabel,
//!   the realizable designs and the paper's Theorems 1 and 2, on plain matrices;
//! * [`synthesis`] builds the generalized plants of a derivation and runs the H∞ synthesis
//!   from it ([`synthesis::synthesize()`]), every design verified independently;
//! * [`codegen`] emits the model and its controllers as C, Rust and MATLAB/Octave;
//! * [`fmu`] exports the plant and its closed loops as FMI 2.0 FMUs;
//! * [`sim`] simulates the passive and controlled loops on road scenarios and computes
//!   ride-comfort metrics;
//! * [`report`] draws the plots and writes the self-contained HTML report;
//! * [`audit`] compares derived equations with published ones, term by term;
//! * [`export`] builds the JSON documents (derivation, audit, synthesis, metrics, build
//!   manifest) and writes every output file atomically;
//! * [`cli`] is the `ridegen` command line;
//! * [`escape`] is the one escaping function per output (C, Rust, MATLAB, TOML, LaTeX,
//!   Markdown, HTML, terminal) that every free text goes through;
//! * `wording` (internal) words the counts in messages ("1 control", "2 controls");
//! * `linalg` (internal) is the dense linear algebra mechanics, control, synthesis and sim
//!   share: nalgebra's where it is right (the matrix exponential among it), faer's SVD
//!   (nalgebra's is wrong on some matrices) and eigenvalue fallback.
//!
//! Each module's submodules are private: what a user needs is re-exported from the module
//! (`ridegen::sim::Rk4`, not `ridegen::sim::rk4::Rk4`). Four submodules stay public because
//! their items read best under the module's name: [`spec::json_schema`], [`sim::metrics`],
//! [`sim::iso2631`] and [`report::figures`](mod@report::figures). The command line (`ridegen::cli`) is not part of
//! the API: it is public, hidden, only for `src/main.rs` and the benchmarks that time it.
#![warn(missing_docs, unreachable_pub, unnameable_types)]
// `!(a < b)` is how the numeric code says "not less, or NaN" on purpose; `Number::add` and
// friends are exact-arithmetic methods with their own signatures (`div` returns `Option`),
// not operator overloads. nalgebra's `stack!` (block matrices) expands to `let ref` bindings,
// which `toplevel_ref_arg` reports at every use.
#![allow(
    clippy::neg_cmp_op_on_partial_ord,
    clippy::should_implement_trait,
    clippy::toplevel_ref_arg
)]

pub mod audit;
/// The `ridegen` command line, for `src/main.rs` and the benchmarks that time it: not part of
/// the library's API (its commands call the functions documented here).
#[doc(hidden)]
pub mod cli;
pub mod codegen;
pub mod control;
pub mod escape;
pub mod export;
pub mod expr;
pub mod fmu;
mod linalg;
pub mod mechanics;
mod openblas;
pub mod report;
pub mod sim;
pub mod spec;
pub mod synthesis;
mod wording;

pub use control::Controller;
pub use mechanics::{Derivation, ModelError};
pub use spec::{Spec, SpecError};
