//! The JSON documents ridegen writes, and the writing of every output file.
//!
//! One file per document, each a plain function from library values to a
//! [`serde_json::Value`] (keys in the order they are inserted, `preserve_order`):
//!
//! * `derivation.rs` — [`derivation_json`]: `derive --json`, `build`'s `model.json`;
//! * `audit.rs` — [`audit_json`]: `audit --json`, `build`'s `audit.json`;
//! * `synthesis.rs` — [`synth_document`] (`synth --json`, with [`synthesis_json`] and the
//!   robust design's [`robust_document`]), [`sweep_json`] (`--sweep`) and
//!   [`limit_sweep_json`] (`--sweep-limit`); `build`'s `synth_*.json`;
//! * `metrics.rs` — [`metrics_json`]: `simulate --json`, `build`'s `metrics.json`
//!   ([`metrics_with_worst_case_json`] with the robust design's worst corner);
//! * `manifest.rs` — [`manifest_json`]: `build`'s `ridegen-build.json`.
//!
//! They are the library's, not the command line's: each is a function of a library value (a
//! [`crate::mechanics::Derivation`], an [`crate::audit::Audit`], a
//! [`crate::synthesis::Synthesis`], a [`crate::sim::Simulation`]), `build` and the subcommands
//! write the same documents, and other tools script against their layouts (README, "JSON
//! export"), so a library user gets them from here too. Matrices are arrays of rows
//! ([`rows`]); a number that is not finite is `null` ([`number`]). The documents hold no
//! wall-clock time: the same spec gives the same bytes.
//!
//! Writing: [`write_file`] and [`write_document`] (the text of [`document_text`]) write an
//! output atomically, failing with a [`WriteError`] that names the path the user gave.
//! `atomic.rs` is the one atomic write (temporary in the target's folder, sync, rename) of
//! every output, generated code included; `write.rs` checks where an output may go (not over
//! an input of the command, into a folder that exists) and says why not as the user's error.

pub(crate) mod atomic;
pub(crate) mod audit;
pub(crate) mod derivation;
pub(crate) mod manifest;
pub(crate) mod metrics;
pub(crate) mod synthesis;
pub(crate) mod write;

pub use audit::audit_json;
pub use derivation::derivation_json;
pub use manifest::manifest_json;
pub use metrics::{metrics_json, metrics_with_worst_case_json};
pub use synthesis::{
    SweepHeader, limit_sweep_json, robust_document, robust_json, robust_output_feedback_json,
    sweep_json, synth_document, synthesis_json,
};
pub use write::{WriteError, document_text, write_document, write_file};

use nalgebra::DMatrix;
use serde_json::{Value, json};

/// A matrix as an array of rows.
pub fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        m.row_iter()
            .map(|r| Value::Array(r.iter().map(|&v| number(v)).collect()))
            .collect(),
    )
}

/// A number, `null` if not finite.
pub fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}
