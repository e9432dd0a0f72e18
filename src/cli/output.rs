//! Writing output files: atomically (temporary file in the same directory, then rename), so a
//! failed run never leaves a half-written file where a good one was.

use super::CliError;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let directory = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let file_name = path.file_name().ok_or_else(|| {
        CliError::Input(format!("error: `{}` is not a file path", path.display()))
    })?;
    let temporary = directory.join(format!(
        ".{}.ridegen-{}.tmp",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let failed = |what: &str, e: std::io::Error| {
        CliError::Internal(format!("cannot {what} `{}`: {e}", path.display()))
    };
    let result = (|| -> std::io::Result<()> {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&temporary);
        return Err(failed("write", e));
    }
    Ok(())
}

/// Writes a JSON document (pretty-printed, newline-terminated) atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), CliError> {
    let mut text =
        serde_json::to_string_pretty(value).map_err(|e| CliError::Internal(e.to_string()))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}
