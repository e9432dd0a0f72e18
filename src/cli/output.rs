//! Writing output files: atomically (temporary file in the same directory, then rename), so a
//! failed run never leaves a half-written file where a good one was; never over one of the
//! command's own inputs; into output directories that are directories.

use super::CliError;
use crate::codegen::sync::replace_file;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The files this process's command reads (spec, reference, controllers), by identity, so
/// that no output is written over one of them (`derive x.toml --json x.toml`, a hard link, a
/// symbolic link to the spec).
static INPUTS: Mutex<Vec<(PathBuf, FileIdentity)>> = Mutex::new(Vec::new());

/// What makes two paths the same file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct FileIdentity {
    device: u64,
    inode: u64,
}

/// The identity of the file at `path` (following symbolic links), if it exists.
fn identity(path: &Path) -> Option<FileIdentity> {
    let metadata = std::fs::metadata(path).ok()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some(FileIdentity {
            device: metadata.dev(),
            inode: metadata.ino(),
        })
    }
    #[cfg(not(unix))]
    {
        // Without inode numbers, the canonical path stands in for the identity.
        let _ = metadata;
        let canonical = std::fs::canonicalize(path).ok()?;
        let mut hash = std::collections::hash_map::DefaultHasher::new();
        std::hash::Hash::hash(&canonical, &mut hash);
        Some(FileIdentity {
            device: 0,
            inode: std::hash::Hasher::finish(&hash),
        })
    }
}

/// Records `path` as an input of the command (nothing happens if it does not exist).
pub fn add_input(path: &Path) {
    if let Some(id) = identity(path) {
        let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
        inputs.push((path.to_path_buf(), id));
    }
}

/// An input error if `path` is one of the command's inputs.
pub fn refuse_input(path: &Path) -> Result<(), CliError> {
    let Some(id) = identity(path) else {
        return Ok(());
    };
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    match inputs.iter().find(|(_, input)| *input == id) {
        Some((input, _)) => Err(CliError::Input(format!(
            "{}: refusing to write over `{}`, an input of this command; expected \
             another output path",
            path.display(),
            input.display()
        ))),
        None => Ok(()),
    }
}

fn not_a_directory(path: &Path) -> CliError {
    CliError::Input(format!(
        "{}: not a directory; expected a directory for the output (it is created if \
         missing)",
        path.display()
    ))
}

/// An input error if `dir` cannot be an output directory: it, or the nearest folder that
/// exists on its way, is not a directory. Creates nothing.
pub fn check_dir(dir: &Path) -> Result<(), CliError> {
    for ancestor in dir.ancestors().filter(|a| !a.as_os_str().is_empty()) {
        if let Ok(metadata) = std::fs::metadata(ancestor) {
            if !metadata.is_dir() {
                return Err(not_a_directory(ancestor));
            }
            break;
        }
    }
    Ok(())
}

/// An input error if `path` cannot be an output file: it has no file name, is a directory,
/// or a folder on its way is a file. Creates nothing.
pub fn check_file_path(path: &Path) -> Result<(), CliError> {
    if path.file_name().is_none() {
        return Err(CliError::Input(format!(
            "`{}` is not a file path",
            path.display()
        )));
    }
    if path.is_dir() {
        return Err(CliError::Input(format!(
            "{}: is a directory; expected a file path",
            path.display()
        )));
    }
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(parent) => check_dir(parent),
        None => Ok(()),
    }
}

/// Makes sure `dir` can be an output directory ([`check_dir`]) and creates it.
pub fn prepare_dir(dir: &Path) -> Result<(), CliError> {
    check_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotADirectory {
            not_a_directory(dir)
        } else {
            CliError::Internal(format!(
                "cannot create the directory `{}`: {e}",
                dir.display()
            ))
        }
    })
}

/// Writes `bytes` to `path` atomically (see [`crate::codegen::sync::replace_file`]), unless
/// `path` is one of the command's inputs.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    check_file_path(path)?;
    refuse_input(path)?;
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
