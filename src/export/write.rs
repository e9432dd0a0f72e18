//! Writing output files: where an output may go, and the write itself ([`write_file`],
//! [`write_document`]) through the one atomic write ([`super::atomic::replace_file`]).
//!
//! An output never replaces one of the command's own inputs ([`add_input`]), an output file's
//! folder must exist (an output directory is created), and a path that cannot be an output
//! (a directory where a file is wanted, a file on the way to a directory, a missing folder, a
//! folder that cannot be written into) is the user's error ([`WriteError::is_input_error`]),
//! named by the path the user gave, never by a temporary's.

use super::atomic::{folder_of, replace_file};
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
    /// An output file's folder does not exist (only output directories are created).
    #[error(
        "{}: the folder `{}` does not exist; expected a file in an existing folder",
        path.display(),
        folder.display()
    )]
    MissingFolder {
        /// The output path.
        path: PathBuf,
        /// Its folder.
        folder: PathBuf,
    },
    /// The folder of an output refuses to be written into (permissions, a read-only file
    /// system).
    #[error(
        "{}: cannot write into `{}` ({reason}); expected a folder you can write to",
        path.display(),
        folder.display()
    )]
    NotWritable {
        /// The output path.
        path: PathBuf,
        /// The folder that refused.
        folder: PathBuf,
        /// The operating system's reason.
        reason: String,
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
pub(crate) fn add_input(path: &Path) {
    if let Some(id) = identity(path) {
        let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
        inputs.push((path.to_path_buf(), id));
    }
}

/// An error if `path` is one of the command's inputs.
pub(crate) fn refuse_input(path: &Path) -> Result<(), WriteError> {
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
pub(crate) fn check_dir(dir: &Path) -> Result<(), WriteError> {
    match nearest_existing(dir) {
        (existing, Some(metadata)) if !metadata.is_dir() => {
            Err(WriteError::NotADirectory { path: existing })
        }
        _ => Ok(()),
    }
}

/// An error if `path` cannot be an output file: it has no file name, is a directory, a
/// folder on its way is a file, or its folder does not exist. Creates nothing.
pub(crate) fn check_file_path(path: &Path) -> Result<(), WriteError> {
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
    let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) else {
        return Ok(());
    };
    check_dir(folder)?;
    if !folder.is_dir() {
        return Err(WriteError::MissingFolder {
            path: path.to_path_buf(),
            folder: folder.to_path_buf(),
        });
    }
    Ok(())
}

/// An error if nothing can be written into `folder` (for the output `path`): a temporary of
/// ridegen's is made there and removed again, so that a folder that refuses files is told
/// before any work, not after it. What refuses is the user's error; another failure is left
/// for the write itself to report.
fn probe(path: &Path, folder: &Path) -> Result<(), WriteError> {
    let made = tempfile::Builder::new()
        .prefix(".probe.ridegen-")
        .suffix(".tmp")
        .tempfile_in(folder);
    match made {
        Err(e) if is_refusal(&e) => Err(WriteError::NotWritable {
            path: path.to_path_buf(),
            folder: folder.to_path_buf(),
            reason: reason(&super::atomic::without_temporary_path(e)),
        }),
        _ => Ok(()),
    }
}

/// [`check_file_path`], and its folder takes files: what a command checks of each output
/// file it names before any work.
pub(crate) fn check_output_file(path: &Path) -> Result<(), WriteError> {
    check_file_path(path)?;
    probe(path, &folder_of(path))
}

/// [`check_dir`], and the directory (or the nearest folder on its way that exists, where
/// it would be created) takes files: what a command checks of each output directory it names
/// before any work. The stale temporaries of killed runs there are removed as well: a run
/// killed between making its probe and removing it leaves the probe, and a directory that
/// holds only folders (`generate`'s) is never written into, so no atomic write's scan would
/// remove it. (An output file's folder needs no such scan: its write scans it.)
pub(crate) fn check_output_dir(dir: &Path) -> Result<(), WriteError> {
    check_dir(dir)?;
    match nearest_existing(dir) {
        (existing, Some(_)) => {
            probe(dir, &existing)?;
            super::atomic::remove_stale_temporaries(&existing);
            Ok(())
        }
        (_, None) => Ok(()),
    }
}

/// The operating system's reason for `e`, without any path.
fn reason(e: &std::io::Error) -> String {
    e.raw_os_error().map_or_else(
        || e.to_string(),
        |code| std::io::Error::from_raw_os_error(code).to_string(),
    )
}

/// Whether `e` says that a folder may not be written into.
fn is_refusal(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem
    )
}

/// Makes sure `dir` can be an output directory ([`check_dir`]) and creates it (and the
/// folders on its way).
pub(crate) fn prepare_dir(dir: &Path) -> Result<(), WriteError> {
    check_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotADirectory {
            WriteError::NotADirectory {
                path: dir.to_path_buf(),
            }
        } else if is_refusal(&e) {
            WriteError::NotWritable {
                path: dir.to_path_buf(),
                folder: nearest_existing(dir).0,
                reason: reason(&e),
            }
        } else {
            WriteError::CreateDirectory {
                path: dir.to_path_buf(),
                reason: reason(&e),
            }
        }
    })
}

/// Writes `bytes` to `path` atomically (`atomic.rs`, the one atomic write), unless `path`
/// cannot be an output file (it has no file name, is a directory, a folder on its way is a
/// file, or its folder does not exist) or is one of the command's inputs.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    check_file_path(path)?;
    refuse_input(path)?;
    replace_file(path, bytes).map_err(|e| {
        let folder = folder_of(path);
        if e.kind() == std::io::ErrorKind::NotFound && !folder.is_dir() {
            // Removed since the check.
            WriteError::MissingFolder {
                path: path.to_path_buf(),
                folder,
            }
        } else if is_refusal(&e) {
            WriteError::NotWritable {
                path: path.to_path_buf(),
                folder,
                reason: reason(&e),
            }
        } else {
            WriteError::Io {
                path: path.to_path_buf(),
                reason: reason(&e),
            }
        }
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

    /// Every path that cannot be an output is refused before anything is created, named as
    /// given, with what was expected.
    #[test]
    fn paths_that_cannot_be_outputs_are_the_users_errors() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, "x").unwrap();
        let missing = dir.path().join("nodir").join("x.json");
        let cases = [
            (
                check_file_path(&missing),
                format!(
                    "{}: the folder `{}` does not exist; expected a file in an existing folder",
                    missing.display(),
                    dir.path().join("nodir").display()
                ),
            ),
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
        assert!(!dir.path().join("nodir").exists());
        // The write itself checks too (a folder removed after the command's checks).
        let e = write_file(&missing, b"{}").unwrap_err();
        assert!(matches!(e, WriteError::MissingFolder { .. }), "{e}");
        assert!(!e.to_string().contains(".ridegen-"), "{e}");
    }

    /// A folder that refuses files (sysfs refuses them to root too) is the user's error,
    /// named by the path given, never by the temporary's.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_folder_that_refuses_files_is_the_users_error() {
        let path = Path::new("/sys/ridegen-x.json");
        let e = write_file(path, b"{}").unwrap_err();
        assert!(e.is_input_error(), "{e}");
        assert!(
            e.to_string().starts_with(
                "/sys/ridegen-x.json: cannot write into `/sys` (Permission denied (os error 13)); \
                 expected a folder you can write to"
            ),
            "{e}"
        );
        let e = prepare_dir(Path::new("/sys/ridegen-out/figures")).unwrap_err();
        assert!(e.is_input_error(), "{e}");
        assert!(e.to_string().contains("cannot write into `/sys`"), "{e}");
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
