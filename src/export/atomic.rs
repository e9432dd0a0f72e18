//! The one atomic file write of ridegen ([`replace_file`]), for every document, generated
//! file, figure and report: a reader never sees a half-written file, and a failed run never
//! leaves one where a good one was. It depends on nothing else of the crate, so that the
//! code generation's directory sync (`codegen/sync.rs`) writes through it too.
//!
//! Temporaries are created by the `tempfile` crate in the target's folder:
//! an unpredictable name (`.NAME.ridegen-XXXXXXXXXX.tmp`), opened with `O_CREAT | O_EXCL` (a
//! file or symbolic link planted at that name makes the creation fail instead of being
//! followed), and locked (`flock`) while the run that made it lives. A run killed before its
//! rename leaves its temporary behind; the next write into that folder removes it
//! ([`remove_stale_temporaries`]) once it is unlocked — its owner is gone, since the kernel
//! drops a dead process's locks — and older than [`STALE_AFTER`] (a run that has just
//! created its temporary has not locked it yet).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How old an unlocked temporary of ridegen must be before it counts as left by a killed run.
pub(crate) const STALE_AFTER: Duration = Duration::from_secs(10);

/// The folder a file at `path` goes into (`.` for a bare file name).
pub(crate) fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Replaces the file at `path` by `bytes` atomically: a locked temporary file in the same
/// folder (see the module documentation), synced, then renamed over `path` (a symbolic link
/// at `path` is replaced, not followed); the temporary is removed if anything fails. Stale
/// temporaries of killed runs in that folder are removed first. The one implementation of
/// atomic writes, for generated code and every other output of ridegen.
pub(crate) fn replace_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let folder = folder_of(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    remove_stale_temporaries(&folder);
    let prefix = format!(".{name}{TEMPORARY_INFIX}");
    let mut builder = tempfile::Builder::new();
    builder
        .prefix(&prefix)
        .suffix(TEMPORARY_SUFFIX)
        .rand_bytes(10);
    #[cfg(unix)]
    {
        // The mode of a file made by `File::create` (less the umask), not tempfile's 0600.
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    // tempfile's error names the temporary; the caller names the target.
    let mut temporary = builder
        .tempfile_in(&folder)
        .map_err(without_temporary_path)?;
    // Where the file system has no locks, stale temporaries are simply never removed.
    match temporary.as_file().lock() {
        Err(e) if e.kind() != std::io::ErrorKind::Unsupported => return Err(e),
        _ => {}
    }
    temporary.write_all(bytes)?;
    temporary.as_file().sync_all()?;
    temporary.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// `e` without the temporary's path that `tempfile` appends to its errors (`… at path
/// "…/.NAME.ridegen-XXXXXXXXXX.tmp"`): the temporary's random name means nothing to the user,
/// who is told about the target instead.
pub(crate) fn without_temporary_path(e: std::io::Error) -> std::io::Error {
    let text = e.to_string();
    match text.rsplit_once(" at path ") {
        Some((message, _)) => std::io::Error::new(e.kind(), message.to_string()),
        None => e,
    }
}

/// What the names of ridegen's temporaries have between the target's name and the random part.
const TEMPORARY_INFIX: &str = ".ridegen-";
/// How the names of ridegen's temporaries end.
const TEMPORARY_SUFFIX: &str = ".tmp";

/// Whether a file name is that of a temporary of ridegen: `.NAME.ridegen-XXX.tmp` (also the
/// `.NAME.ridegen-PID.tmp` of earlier versions).
pub(crate) fn is_temporary_name(name: &str) -> bool {
    name.starts_with('.')
        && name.ends_with(TEMPORARY_SUFFIX)
        && name[1..name.len() - TEMPORARY_SUFFIX.len()].contains(TEMPORARY_INFIX)
}

/// Removes the temporaries of ridegen in `folder` that a killed run left behind: regular
/// files (a symbolic link is neither followed nor removed) with a temporary's name, older
/// than [`STALE_AFTER`], that no live process holds locked. Best effort: what cannot be
/// checked is left alone. Returns the removed files.
pub(crate) fn remove_stale_temporaries(folder: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        if !entry.file_name().to_str().is_some_and(is_temporary_name) {
            continue;
        }
        let path = entry.path();
        let Ok(metadata) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let old = metadata
            .modified()
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age >= STALE_AFTER);
        if !metadata.file_type().is_file() || !old {
            continue;
        }
        let Ok(file) = open_no_follow(&path) else {
            continue;
        };
        // Unlocked: its owner is gone. The lock is held until the file is removed, so a run
        // cannot take it over in between.
        if file.try_lock().is_ok() && std::fs::remove_file(&path).is_ok() {
            removed.push(path);
        }
    }
    removed
}

/// Opens `path` for reading without following a symbolic link at it.
fn open_no_follow(path: &Path) -> std::io::Result<std::fs::File> {
    no_follow(std::fs::OpenOptions::new().read(true)).open(path)
}

/// `options` set to refuse a symbolic link at the path (`O_NOFOLLOW`) rather than follow it.
pub(crate) fn no_follow(options: &mut std::fs::OpenOptions) -> &mut std::fs::OpenOptions {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW);
    }
    options
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names() {
        assert!(is_temporary_name(".car.h.ridegen-a8Zk3LmQ0p.tmp"));
        assert!(is_temporary_name(".car.h.ridegen-4242.tmp"));
        assert!(!is_temporary_name("car.h.ridegen-1.tmp"));
        assert!(!is_temporary_name(".car.h.tmp"));
        assert!(!is_temporary_name(".ridegen-.tmp"));
    }
}
