//! The JSON documents ridegen writes, and the writing of every output file.
//!
//! One file per document, each a plain function from library values to a
//! [`serde_json::Value`] (keys in the order they are inserted, `preserve_order`):
//!
//! * [`derivation`] — `derive --json`, `build`'s `model.json`;
//! * [`audit`] — `audit --json`, `build`'s `audit.json`;
//! * [`synthesis`] — `synth --json` (also `--sweep` and `--sweep-limit`), `build`'s
//!   `synth_*.json`;
//! * [`metrics`] — `simulate --json`, `build`'s `metrics.json`;
//! * [`manifest`] — `build`'s `ridegen-build.json`.
//!
//! They are the library's, not the command line's: each is a function of a library value (a
//! [`crate::mechanics::Derivation`], an [`crate::audit::Audit`], a
//! [`crate::synthesis::Synthesis`], a [`crate::sim::Simulation`]), `build` and the subcommands
//! write the same documents, and other tools script against their layouts (README, "JSON
//! export"), so a library user gets them from here too. Matrices are arrays of rows
//! ([`rows`]); a number that is not finite is `null` ([`number`]). The documents hold no
//! wall-clock time: the same spec gives the same bytes.
//!
//! Writing: [`atomic`] is the one atomic write (temporary in the target's folder, sync,
//! rename) of every output, generated code included; [`write`](mod@write) checks where an
//! output may go (not over an input of the command, into a folder that exists) and says why
//! not as the user's error, naming the path the user gave.

pub mod atomic;
pub mod audit;
pub mod derivation;
pub mod manifest;
pub mod metrics;
pub mod synthesis;
pub mod write;

pub use write::{WriteError, write_document, write_file};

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
