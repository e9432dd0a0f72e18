//! Writing output files: where an output may go, and the write itself ([`write_file`],
//! [`write_document`]) through the one atomic write ([`super::atomic::replace_file`]).
//!
//! An output never replaces one of the command's own inputs ([`add_input`]), and a path that
//! cannot be an output (a directory where a file is wanted, a file on the way to a directory)
//! is the user's error ([`WriteError::is_input_error`]).

use super::atomic::replace_file;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The output is one of the command's inputs.
    #[error(
        "{}: refusing to write over `{}`, an input of this command; expected another \
         output path",
        path.display(),
        input.display()
    )]
    OverInput {
        /// The output path.
        path: PathBuf,
        /// The input it is (as the command named it).
        input: PathBuf,
    },
    /// The path has no file name (`..`, `/`).
    #[error("`{}` is not a file path; expected a path that ends in a file name", path.display())]
    NotAFilePath {
        /// The output path.
        path: PathBuf,
    },
    /// A file is wanted where a directory is.
    #[error("{}: is a directory; expected a file path", path.display())]
    IsADirectory {
        /// The output path.
        path: PathBuf,
    },
    /// A directory is wanted (the output directory, or a folder on the way) where something
    /// else is.
    #[error(
        "{}: not a directory; expected a directory for the output (it is created if missing)",
        path.display()
    )]
    NotADirectory {
        /// What is not a directory.
        path: PathBuf,
    },
    /// An output directory could not be created for a reason its path does not explain.
    #[error("cannot create the directory `{}`: {reason}", path.display())]
    CreateDirectory {
        /// The directory.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// The write failed for a reason the path does not explain (a full disk, an I/O error).
    #[error("cannot write `{}`: {reason}", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
}

impl WriteError {
    /// Whether the user's path explains the failure (exit code 2), rather than the system.
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            WriteError::CreateDirectory { .. } | WriteError::Io { .. }
        )
    }
}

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

/// Records `path` as an input of the command (nothing happens if it does not exist): no
/// output of this process is written over it.
pub fn add_input(path: &Path) {
    if let Some(id) = identity(path) {
        let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
        inputs.push((path.to_path_buf(), id));
    }
}

/// An error if `path` is one of the command's inputs.
pub fn refuse_input(path: &Path) -> Result<(), WriteError> {
    let Some(id) = identity(path) else {
        return Ok(());
    };
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    match inputs.iter().find(|(_, input)| *input == id) {
        Some((input, _)) => Err(WriteError::OverInput {
            path: path.to_path_buf(),
            input: input.clone(),
        }),
        None => Ok(()),
    }
}

/// The nearest of `dir` and its ancestors that exists (`.` for a relative path none of
/// whose folders exists).
fn nearest_existing(dir: &Path) -> (PathBuf, Option<std::fs::Metadata>) {
    for ancestor in dir.ancestors().filter(|a| !a.as_os_str().is_empty()) {
        if let Ok(metadata) = std::fs::metadata(ancestor) {
            return (ancestor.to_path_buf(), Some(metadata));
        }
    }
    (PathBuf::from("."), std::fs::metadata(".").ok())
}

/// An error if `dir` cannot be an output directory: it, or the nearest folder that exists on
/// its way, is not a directory. Creates nothing.
pub fn check_dir(dir: &Path) -> Result<(), WriteError> {
    match nearest_existing(dir) {
        (existing, Some(metadata)) if !metadata.is_dir() => {
            Err(WriteError::NotADirectory { path: existing })
        }
        _ => Ok(()),
    }
}

/// An error if `path` cannot be an output file: it has no file name, is a directory, or a
/// folder on its way is a file. Creates nothing.
pub fn check_file_path(path: &Path) -> Result<(), WriteError> {
    if path.file_name().is_none() {
        return Err(WriteError::NotAFilePath {
            path: path.to_path_buf(),
        });
    }
    if path.is_dir() {
        return Err(WriteError::IsADirectory {
            path: path.to_path_buf(),
        });
    }
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(parent) => check_dir(parent),
        None => Ok(()),
    }
}

/// The operating system's reason for `e`, without any path.
fn reason(e: &std::io::Error) -> String {
    e.raw_os_error().map_or_else(
        || e.to_string(),
        |code| std::io::Error::from_raw_os_error(code).to_string(),
    )
}

/// Makes sure `dir` can be an output directory ([`check_dir`]) and creates it (and the
/// folders on its way).
pub fn prepare_dir(dir: &Path) -> Result<(), WriteError> {
    check_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotADirectory {
            WriteError::NotADirectory {
                path: dir.to_path_buf(),
            }
        } else {
            WriteError::CreateDirectory {
                path: dir.to_path_buf(),
                reason: reason(&e),
            }
        }
    })
}

/// Writes `bytes` to `path` atomically ([`super::atomic::replace_file`]), unless `path`
/// cannot be an output ([`check_file_path`]) or is one of the command's inputs.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    check_file_path(path)?;
    refuse_input(path)?;
    replace_file(path, bytes).map_err(|e| WriteError::Io {
        path: path.to_path_buf(),
        reason: reason(&e),
    })
}

/// The text of a JSON document: pretty-printed (two spaces), newline-terminated.
pub fn document_text(document: &serde_json::Value) -> String {
    // A `Value` has string keys only: serializing it cannot fail.
    let mut text = serde_json::to_string_pretty(document).unwrap_or_default();
    text.push('\n');
    text
}

/// Writes a JSON document ([`document_text`]) atomically ([`write_file`]).
pub fn write_document(path: &Path, document: &serde_json::Value) -> Result<(), WriteError> {
    write_file(path, document_text(document).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every path that cannot be an output is refused before anything is created.
    #[test]
    fn paths_that_cannot_be_outputs_are_the_users_errors() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, "x").unwrap();
        let cases = [
            (
                check_file_path(dir.path()),
                format!(
                    "{}: is a directory; expected a file path",
                    dir.path().display()
                ),
            ),
            (
                check_file_path(&file.join("x.json")),
                format!(
                    "{}: not a directory; expected a directory for the output (it is created \
                     if missing)",
                    file.display()
                ),
            ),
            (
                check_dir(&file.join("a").join("b")),
                format!(
                    "{}: not a directory; expected a directory for the output (it is created \
                     if missing)",
                    file.display()
                ),
            ),
            (
                check_file_path(Path::new("..")),
                "`..` is not a file path; expected a path that ends in a file name".to_string(),
            ),
        ];
        for (result, message) in cases {
            let e = result.unwrap_err();
            assert!(e.is_input_error(), "{e}");
            assert_eq!(e.to_string(), message);
        }
    }

    #[test]
    fn documents_are_pretty_printed_with_a_final_newline() {
        let document = serde_json::json!({ "b": [1.5, null], "a": "x" });
        assert_eq!(
            document_text(&document),
            "{\n  \"b\": [\n    1.5,\n    null\n  ],\n  \"a\": \"x\"\n}\n"
        );
    }
}
