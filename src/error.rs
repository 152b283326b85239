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

/// Reads a whole file as text, naming the file on failure.
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so that a
/// reader (or a crash) never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = folder_of(path);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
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
