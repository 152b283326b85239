//! The library's error type. Every variant that concerns a file names it, so that the CLI can print
//! one line that tells the user which file is wrong and how.

use std::path::{Path, PathBuf};

/// Errors of the library. The binary wraps them in `anyhow` for printing only.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file was read but its content is wrong; `what` says how.
    #[error("{path}: {what}")]
    Invalid { path: PathBuf, what: String },
    /// A request that is not about one file (bad option value, inconsistent settings).
    #[error("{0}")]
    Usage(String),
    /// The Vulkan backend failed (no loader, no device, a device limit, a failed call).
    #[error(transparent)]
    Gpu(#[from] GpuError),
}

/// What can go wrong on the GPU side. Messages say what to do about it where there is something.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no Vulkan loader ({0}). Install one (Debian/Ubuntu: `apt install libvulkan1 mesa-vulkan-drivers`, which \
         also gives the CPU device lavapipe; or your GPU's driver), or run with `backend` cpu"
    )]
    NoLoader(String),
    #[error(
        "{0}. Install a Vulkan driver (Debian/Ubuntu: `apt install mesa-vulkan-drivers` gives the CPU device \
         lavapipe), or run with `backend` cpu"
    )]
    NoDevice(String),
    #[error("{call}: out of {} memory", if *.device { "device" } else { "host" })]
    OutOfMemory { call: &'static str, device: bool },
    #[error("{0}: the device was lost (driver reset or crash)")]
    DeviceLost(&'static str),
    /// The device lacks a feature or a limit is too small for the capture.
    #[error("{0}")]
    Unsupported(String),
    #[error("{call} failed: {result}")]
    Call { call: &'static str, result: ash::vk::Result },
    #[error("memory allocation for {what}: {source}")]
    Alloc {
        what: &'static str,
        #[source]
        source: gpu_allocator::AllocationError,
    },
}

pub type GpuResult<T> = std::result::Result<T, GpuError>;

impl Error {
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io { path: path.as_ref().to_path_buf(), source }
    }
    pub fn invalid(path: impl AsRef<Path>, what: impl Into<String>) -> Self {
        Error::Invalid { path: path.as_ref().to_path_buf(), what: what.into() }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A TOML parse error of `text` as one line: where (line and column, 1-based) and what.
pub fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let what = e.message().trim().to_string();
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {what}")
        }
        None => what,
    }
}

/// The folder `path` is in (`.` for a bare name), where a file beside it is made.
pub fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// Refuses a folder of inputs (a capture, a keypoint folder) holding a symbolic link that leads
/// outside it, within `depth` levels (a capture's files lie at most three down: `images/cam/f.png`):
/// a link planted there is not a way to make a run read another folder's files. Links that stay
/// inside are followed; hidden entries, which no input is read from, are not looked at; nor is
/// anything under a folder that is a link itself (refused or inside, as above).
pub fn links_stay_inside(root: &Path, depth: usize) -> Result<()> {
    let Ok(inside) = root.canonicalize() else { return Ok(()) };
    let mut stack = vec![(root.to_path_buf(), depth)];
    while let Some((dir, left)) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            let Ok(t) = e.file_type() else { continue };
            let path = e.path();
            if t.is_symlink() {
                match path.canonicalize() {
                    Ok(to) if !to.starts_with(&inside) => {
                        return Err(Error::invalid(
                            &path,
                            format!(
                                "a link to {}, outside {}: links out of the folder are not followed (copy the file in, or link the whole folder)",
                                to.display(),
                                root.display()
                            ),
                        ))
                    }
                    // Inside, or dangling (the read that needs it says so).
                    _ => {}
                }
            } else if t.is_dir() && left > 1 {
                stack.push((path, left - 1));
            }
        }
    }
    Ok(())
}

/// The most a file read whole may hold: more is not a capture's file but a mistake (a link to a
/// disk image, a log), and reading it would only exhaust memory.
pub const MAX_READ: u64 = 1 << 30;

/// Reads a whole regular file (a link to one is followed), naming the file on failure. A
/// folder, a FIFO or a device is refused before anything is read from it: the file is opened
/// without blocking (a FIFO with no writer would block forever) and checked on its handle, so
/// that nothing can be swapped in between the check and the read. So is a file over
/// [`MAX_READ`] bytes.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    use std::io::Read;
    let mut opts = std::fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.custom_flags(libc::O_NONBLOCK);
    }
    let file = opts.open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        let what = if meta.is_dir() { "a folder" } else { "a FIFO, a socket or a device" };
        return Err(Error::invalid(path, format!("is {what}, not a regular file")));
    }
    let too_big = || Error::invalid(path, format!("more than {} MiB: not a file of a capture or a run", MAX_READ >> 20));
    if meta.len() > MAX_READ {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_READ + 1).read_to_end(&mut bytes).map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > MAX_READ {
        return Err(too_big());
    }
    Ok(bytes)
}

/// [`read_bytes`] as UTF-8 text.
pub fn read_text(path: &Path) -> Result<String> {
    String::from_utf8(read_bytes(path)?)
        .map_err(|e| Error::invalid(path, format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))
}

/// [`read_text`] of a file this program wrote into an output folder (the checkpoint, the run
/// record, the lock), refused where it is a symbolic link: every such file is put in place by a
/// rename, so a link there was planted, and following it would read another folder's file.
pub fn read_own_text(path: &Path) -> Result<String> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        return Err(Error::invalid(path, "a symbolic link where this program writes a file of its own: not followed (remove it)"));
    }
    read_text(path)
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so that a
/// reader (or a crash) never sees a half-written file. The temporary file is created exclusively
/// under an unpredictable name (`tempfile`), so no link planted in the folder is written through,
/// and the rename replaces a link at `path` itself, never its target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_open(path, bytes).map(drop)
}

/// [`write_atomic`], and the written file, open for writing after `bytes` (the checkpoint grows
/// by frames: reopening it by name could open a link planted in between).
pub fn write_atomic_open(path: &Path, bytes: &[u8]) -> Result<std::fs::File> {
    use std::io::Write;
    let dir = folder_of(path);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        // What `std::fs::write` gives (less the umask), not tempfile's owner-only 0600: the
        // outputs are the user's files, read by other tools and users.
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = b.tempfile_in(dir).map_err(|e| Error::io(dir, e))?;
    tmp.write_all(bytes).map_err(|e| Error::io(tmp.path(), e))?;
    // Its cursor is at the end: what is written to it next follows `bytes`.
    tmp.persist(path).map_err(|e| Error::io(path, e.error))
}

/// A new empty folder in `dir`, made exclusively under `prefix` and a random suffix, kept: the
/// caller renames it into place or removes it.
pub fn temp_dir_in(dir: &Path, prefix: &str) -> Result<std::path::PathBuf> {
    Ok(tempfile::Builder::new().prefix(prefix).tempdir_in(dir).map_err(|e| Error::io(dir, e))?.keep())
}

/// Writes `bytes` to a new file `path` (never through an existing file or a link planted there).
pub fn write_new(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(path).map_err(|e| Error::io(path, e))?;
    f.write_all(bytes).map_err(|e| Error::io(path, e))
}

/// Writes each `(name, bytes)` into the folder `dir` (made where absent), each atomically; where
/// one exists and not `replace`, nothing is written and the error names it.
pub fn write_files(dir: &Path, files: &[(String, Vec<u8>)], replace: bool) -> Result<()> {
    if !replace {
        if let Some((name, _)) = files.iter().find(|(n, _)| dir.join(n).exists()) {
            return Err(Error::invalid(dir.join(name), "already exists (pass `force` to replace it)"));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    files.iter().try_for_each(|(name, bytes)| write_atomic(&dir.join(name), bytes))
}

#[cfg(test)]
mod tests {
    #[test]
    fn toml_errors_say_where() {
        let text = "a = 1\nb = [1, 2\nc = 3\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        let m = super::toml_error(text, &e);
        assert!(m.starts_with("line 2, column ") || m.starts_with("line 3, column "), "{m}");
    }
}
