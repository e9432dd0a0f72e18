//! What more than one test module needs: spec texts, reference controllers, the code-generation
//! harness, the synthesis corpus, the paper's bump and headless Chromium. Each file owns one of
//! them; nothing here is a test.

pub mod browser;
pub mod bump;
pub mod controllers;
pub mod corpus;
pub mod harness;
pub mod spec_fixtures;

use ridegen::mechanics::{Derivation, ModelError};
use std::path::Path;

/// The file name spec texts are loaded under, so errors read `test.toml:LINE:COLUMN: …`.
pub const SPEC_TEXT_NAME: &str = "test.toml";

/// Loads and derives a spec text; panics with the error and the text, since a test's own input
/// is wrong if it does not derive.
pub fn derive_text(text: &str) -> Derivation {
    try_derive_text(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Loads a spec text (panicking if it does not load) and derives it: for the tests of what the
/// derivation accepts and refuses.
pub fn try_derive_text(text: &str) -> Result<Derivation, ModelError> {
    let spec = ridegen::spec::from_str(Path::new(SPEC_TEXT_NAME), text)
        .unwrap_or_else(|e| panic!("the test's spec does not load: {e}\n{text}"));
    Derivation::from_spec(&spec)
}

/// Loads and derives a spec file, its path relative to the package root (`specs/…`, which is
/// where cargo runs the tests).
pub fn derive_file(path: &str) -> Derivation {
    let spec = ridegen::spec::load(Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    Derivation::from_spec(&spec).unwrap_or_else(|e| panic!("{path}: {e}"))
}
