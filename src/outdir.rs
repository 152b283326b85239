//! An output folder held by one run: checked before any work (it can be created and written
//! to), locked against a second writer, and removed again if the run fails having made it and
//! written nothing.
//!
//! ## Use
//! `OutDir::open` at the start of a command, `finish` once every output is in place; dropping an
//! unfinished `OutDir` removes the lock and, if the run created the folder and it is still empty,
//! the folder. The lock is a file holding the writer's process id: a lock whose process no longer
//! runs (a killed run) is taken over, with a warning.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The lock file's name inside the output folder.
pub const LOCK: &str = ".vk-posetrack.lock";

pub struct OutDir {
    pub path: PathBuf,
    created: bool,
    lock: PathBuf,
    finished: bool,
}

/// Whether process `pid` still runs (Linux: /proc; elsewhere a lock is never taken to be stale).
fn alive(pid: u32) -> bool {
    !Path::new("/proc/self").exists() || Path::new(&format!("/proc/{pid}")).exists()
}

/// Creates `lock` holding this process's id; a lock left by a process that no longer runs is
/// taken over.
fn take_lock(path: &Path, lock: &Path) -> Result<()> {
    use std::io::Write;
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(lock) {
            Ok(mut f) => {
                return f.write_all(std::process::id().to_string().as_bytes()).map_err(|e| {
                    let _ = std::fs::remove_file(lock);
                    Error::io(lock, e)
                });
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                match std::fs::read_to_string(lock).ok().and_then(|s| s.trim().parse::<u32>().ok()) {
                    Some(p) if alive(p) => {
                        return Err(Error::invalid(
                            path,
                            format!("another run (process {p}) is writing here; wait for it, or choose another --out"),
                        ))
                    }
                    _ => {
                        eprintln!("warning: {}: a stale lock from a run that ended early; taking it over", lock.display());
                        let _ = std::fs::remove_file(lock);
                    }
                }
            }
            Err(e) => return Err(Error::invalid(path, format!("cannot write in --out: {e}"))),
        }
    }
    Err(Error::invalid(path, "cannot take the output folder's lock"))
}

impl OutDir {
    /// Creates `path` if missing, checks it can be written, and takes its lock.
    pub fn open(path: &Path) -> Result<OutDir> {
        let created = !path.exists();
        if !created && !path.is_dir() {
            return Err(Error::invalid(path, "--out exists and is not a folder"));
        }
        std::fs::create_dir_all(path).map_err(|e| Error::io(path, e))?;
        let lock = path.join(LOCK);
        match take_lock(path, &lock) {
            Ok(()) => Ok(OutDir { path: path.to_path_buf(), created, lock, finished: false }),
            Err(e) => {
                if created {
                    let _ = std::fs::remove_dir(path);
                }
                Err(e)
            }
        }
    }

    /// Every output is in place: release the lock and keep the folder.
    pub fn finish(mut self) {
        self.finished = true;
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
        // A failed run that made the folder leaves nothing behind (remove_dir fails if anything
        // was written into it, which is then kept).
        if !self.finished && self.created {
            let _ = std::fs::remove_dir(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_writer_at_a_time_and_nothing_left_by_a_failure() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("run");
        let a = OutDir::open(&out).unwrap();
        let e = OutDir::open(&out).err().unwrap().to_string();
        assert!(e.contains("another run") && e.contains("run"), "{e}");
        drop(a);
        assert!(!out.exists(), "a failed run that made the folder removes it");
        // A stale lock (no such process) is taken over.
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join(LOCK), "4000000000").unwrap();
        let b = OutDir::open(&out).unwrap();
        b.finish();
        assert!(out.is_dir() && !out.join(LOCK).exists());
        // A file where the folder should be.
        let f = d.path().join("file");
        std::fs::write(&f, "x").unwrap();
        assert!(OutDir::open(&f).err().unwrap().to_string().contains("not a folder"));
    }
}
