//! Writing output files: atomically (temporary file in the same directory, then rename), so a
//! failed run never leaves a half-written file where a good one was.

use super::CliError;
use crate::codegen::sync::replace_file;
use std::path::Path;

/// Writes `bytes` to `path` atomically (see [`crate::codegen::sync::replace_file`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    if path.file_name().is_none() {
        return Err(CliError::Input(format!(
            "error: `{}` is not a file path",
            path.display()
        )));
    }
    replace_file(path, bytes)
        .map_err(|e| CliError::Internal(format!("cannot write `{}`: {e}", path.display())))
}

/// Writes a JSON document (pretty-printed, newline-terminated) atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), CliError> {
    let mut text =
        serde_json::to_string_pretty(value).map_err(|e| CliError::Internal(e.to_string()))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}
