//! Writing output files safely (SPEC §4 "Inputs are never outputs").
//!
//! - [`check_outputs`]: before a run, every output path must be writable (not a directory, in a
//!   directory that exists), distinct from every other output and not the same file as any
//!   input — by path, through a symbolic link or as a hard link (same device and inode);
//! - [`write_atomic`]: a file is written whole to a temporary sibling, then renamed over the
//!   target, so an interrupted run leaves the old file or the new one, never a torn one.
//!
//! An output that exists and is neither a regular file nor a directory — a FIFO, a device
//! (`/dev/null`, `/dev/stdout`), a process substitution's pipe (`-o >(gzip > x.gz)`) — is
//! written through, as `tee` does: it is never replaced by a regular file. Before the run it
//! must not be read-only; every other output's directory must take a new file there (probed
//! by creating and removing the temporary sibling), and a path ending in `/` is refused.
//!
//! Writing to a path that is a symbolic link to a regular file replaces the link by the new
//! file (the rename acts on the link); the file it pointed to is left as it was. A link to a
//! special file is written through to it.

use std::path::{Path, PathBuf};

/// Why an output cannot be written.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FileError {
    /// The output is the same file as an input.
    #[error(
        "output {output} is the same file as the input {input}: refusing to overwrite an input"
    )]
    SameAsInput {
        /// The output path.
        output: String,
        /// The input path.
        input: String,
    },
    /// Two outputs are the same file.
    #[error("outputs {first} and {second} are the same file")]
    SameOutput {
        /// One output path.
        first: String,
        /// The other.
        second: String,
    },
    /// The output cannot be written where it is.
    #[error("cannot write {path}: {why}")]
    NotWritable {
        /// The output path.
        path: String,
        /// Why (a directory, no such directory, an I/O error).
        why: String,
    },
}

/// The file's identity on disk (device, inode), following symbolic links; `None` if it does
/// not exist.
fn identity(p: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        std::fs::canonicalize(p).ok().map(|c| {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            c.hash(&mut h);
            (0, h.finish())
        })
    }
}

/// The path with its directory resolved (symbolic links, `..`), for comparing paths of files
/// that do not exist yet.
fn resolved(p: &Path) -> PathBuf {
    let dir = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    match (std::fs::canonicalize(dir), p.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => p.to_path_buf(),
    }
}

/// Whether `a` and `b` name the same file: the same existing file (by device and inode), or,
/// where neither exists yet, the same resolved path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (identity(a), identity(b)) {
        (Some(x), Some(y)) => x == y,
        (None, None) => resolved(a) == resolved(b),
        _ => false,
    }
}

/// Whether `p` exists (following symbolic links) and is neither a regular file nor a
/// directory: a FIFO, a device or a socket, written through ([`write_atomic`]).
fn is_special(p: &Path) -> bool {
    std::fs::metadata(p).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// The temporary sibling `.NAME.PID.tmp` of `path`.
fn temporary(path: &Path) -> Result<PathBuf, FileError> {
    let name = path.file_name().ok_or_else(|| FileError::NotWritable {
        path: path.display().to_string(),
        why: "no file name".into(),
    })?;
    Ok(path.with_file_name(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Why `out` cannot be written where it is (module docs), checked before the run.
fn unwritable(out: &Path) -> Option<String> {
    if out
        .as_os_str()
        .to_string_lossy()
        .ends_with(std::path::MAIN_SEPARATOR)
    {
        return Some("a file name cannot end in a path separator".into());
    }
    if out.is_dir() {
        return Some("it is a directory".into());
    }
    if is_special(out) {
        let readonly = std::fs::metadata(out).is_ok_and(|m| m.permissions().readonly());
        return readonly.then(|| "it is read-only".into());
    }
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Some(format!("no directory {}", dir.display()));
    }
    let probe = match temporary(out) {
        Ok(p) => p,
        Err(e) => return Some(e.to_string()),
    };
    match std::fs::File::create_new(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            None
        }
        Err(e) => Some(format!("cannot create a file in {}: {e}", dir.display())),
    }
}

/// Checks, before a run, that each of `outputs` can be written (module docs), none the same
/// file as another output or as any of `inputs`.
pub fn check_outputs(inputs: &[&Path], outputs: &[&Path]) -> Result<(), FileError> {
    for (k, out) in outputs.iter().enumerate() {
        let path = out.display().to_string();
        if let Some(why) = unwritable(out) {
            return Err(FileError::NotWritable { path, why });
        }
        if let Some(input) = inputs.iter().find(|i| same_file(out, i)) {
            return Err(FileError::SameAsInput {
                output: path,
                input: input.display().to_string(),
            });
        }
        if let Some(other) = outputs[..k].iter().find(|o| same_file(out, o)) {
            return Err(FileError::SameOutput {
                first: other.display().to_string(),
                second: path,
            });
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` whole: to a temporary sibling `.NAME.PID.tmp`, then renamed over
/// `path` (atomic on one file system). On any failure the temporary is removed and `path`
/// keeps what it held. A special file (a FIFO, a device) is written through instead.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let err = |e: std::io::Error| FileError::NotWritable {
        path: path.display().to_string(),
        why: e.to_string(),
    };
    if is_special(path) {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(err)?;
        return f.write_all(bytes).and_then(|()| f.flush()).map_err(err);
    }
    let tmp = temporary(path)?;
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            err(e)
        })
}
