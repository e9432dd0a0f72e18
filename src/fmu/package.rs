//! Building the binary and packing the FMU: the sources compiled into a shared library by the
//! system C compiler, and the files zipped deterministically (fixed timestamps, permissions
//! and order, so the same files give the same archive).

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

/// Why the binary or the archive could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// The compiler did not run.
    #[error(
        "cannot run the C compiler `{compiler}`: {message}; expected a C99 compiler on \
         PATH (or its path in CC)"
    )]
    NoCompiler {
        /// The command.
        compiler: String,
        /// The system's message.
        message: String,
    },
    /// The compiler rejected the sources (a bug in ridegen's templates).
    #[error("the C compiler `{compiler}` failed on the FMU's sources: {message}")]
    Compile {
        /// The command.
        compiler: String,
        /// Its diagnostics.
        message: String,
    },
    /// A temporary file or the archive could not be written.
    #[error("cannot {action}: {message}")]
    Io {
        /// What was attempted.
        action: &'static str,
        /// The system's message.
        message: String,
    },
}

/// The C compiler that builds the binaries.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Compiler {
    /// The command (`cc`, `gcc`, a path).
    pub command: PathBuf,
}

impl Compiler {
    /// `$CC` if set and not empty, else `cc`.
    pub fn from_env() -> Compiler {
        let command = std::env::var_os("CC")
            .filter(|c| !c.is_empty())
            .map_or_else(|| PathBuf::from("cc"), PathBuf::from);
        Compiler { command }
    }
}

/// The flags: C99, optimized, position-independent, only the fmi2 functions exported (the
/// headers mark them visible), warnings shown.
const FLAGS: &[&str] = &[
    "-std=c99",
    "-O2",
    "-fPIC",
    "-shared",
    "-fvisibility=hidden",
    "-Wall",
    "-Wextra",
];

/// Compiles the `.c` files of `sources` (written, with the headers, to a temporary directory)
/// into `IDENTIFIER.so`, and returns its bytes.
pub(super) fn compile(
    compiler: &Compiler,
    identifier: &str,
    sources: &[(String, Vec<u8>)],
) -> Result<Vec<u8>, PackageError> {
    let io = |action: &'static str| {
        move |e: std::io::Error| PackageError::Io {
            action,
            message: e.to_string(),
        }
    };
    let dir = tempfile::tempdir().map_err(io("create a temporary directory"))?;
    for (name, bytes) in sources {
        std::fs::write(dir.path().join(name), bytes).map_err(io("write the FMU's sources"))?;
    }
    let output = format!("{identifier}.so");
    let mut command = Command::new(&compiler.command);
    // Relative paths in the temporary directory: nothing of where it is reaches the binary.
    command.current_dir(dir.path()).args(FLAGS).arg("-I.");
    command.arg("-o").arg(&output);
    for (name, _) in sources.iter().filter(|(n, _)| n.ends_with(".c")) {
        command.arg(name);
    }
    command.arg("-lm");
    let name = compiler.command.display().to_string();
    let result = command.output().map_err(|e| PackageError::NoCompiler {
        compiler: name.clone(),
        message: e.to_string(),
    })?;
    let diagnostics = String::from_utf8_lossy(&result.stderr).trim().to_string();
    if !result.status.success() || !diagnostics.is_empty() {
        return Err(PackageError::Compile {
            compiler: name,
            message: if diagnostics.is_empty() {
                result.status.to_string()
            } else {
                diagnostics
            },
        });
    }
    std::fs::read(dir.path().join(&output)).map_err(io("read the compiled binary"))
}

/// The zip of `entries` (path in the archive, bytes, executable), in the given order, with
/// the zip format's earliest timestamp (1980-01-01 00:00) and fixed permissions.
pub(super) fn zip(entries: &[(String, Vec<u8>, bool)]) -> Result<Vec<u8>, PackageError> {
    let zip_error = |e: zip::result::ZipError| PackageError::Io {
        action: "write the FMU archive",
        message: e.to_string(),
    };
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (path, bytes, executable) in entries {
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(if *executable { 0o755 } else { 0o644 });
        writer
            .start_file(path.as_str(), options)
            .map_err(zip_error)?;
        writer.write_all(bytes).map_err(|e| PackageError::Io {
            action: "write the FMU archive",
            message: e.to_string(),
        })?;
    }
    Ok(writer.finish().map_err(zip_error)?.into_inner())
}
