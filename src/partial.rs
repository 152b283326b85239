//! A folder written whole beside its destination and renamed into place at the end (`synth`'s
//! capture, `segment`'s masks, the detector's keypoints), so that a failure leaves nothing
//! half-written where the user looks. A kill leaves the partial folder behind; the next writer of
//! the same destination removes it, once the process that wrote it is known to be gone.
//!
//! ## Use
//! [`Partial::beside`] the destination, write into [`Partial::path`], then [`Partial::persist`].
//! Dropping a partial folder that was not persisted removes it.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The file inside a partial folder naming its writer, "PID HOST" (as the output folder's lock).
const OWNER: &str = ".vk-posetrack.owner";

/// Whether process `pid` of this machine still runs (Linux: /proc; elsewhere every process is
/// taken to run, so nothing is ever removed as stale). A zombie does not: a killed run whose
/// parent has not reaped it (in a container whose first process reaps nothing, for good).
pub fn alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // "PID (COMMAND) STATE ...": the command may hold spaces and parentheses, the state
        // follows the last ')'.
        Ok(stat) => stat.rsplit_once(')').and_then(|(_, rest)| rest.split_whitespace().next()).is_none_or(|state| state != "Z"),
        Err(_) => false,
    }
}

/// This machine's name, as locks and owner files record it.
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname").map(|h| h.trim().to_string()).unwrap_or_default()
}

/// Who writes a lock or a partial folder: "PID HOST", the text both hold.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Owner {
    pub pid: u32,
    /// Empty where an older build wrote the pid alone.
    pub host: String,
}

impl Owner {
    /// This process, on this machine, as its stamp's text.
    pub fn stamp() -> String {
        format!("{} {}", std::process::id(), host())
    }

    /// The owner a stamp names; `None` for text that is none.
    pub fn parse(text: &str) -> Option<Owner> {
        let mut parts = text.split_whitespace();
        let pid = parts.next()?.parse().ok()?;
        Some(Owner { pid, host: parts.next().unwrap_or("").to_string() })
    }

    /// Whether it is a process of this machine, which can be asked whether it runs.
    pub fn is_here(&self) -> bool {
        self.host.is_empty() || self.host == host()
    }
}

/// A folder being written, removed on drop unless persisted.
#[derive(Debug)]
pub struct Partial {
    path: PathBuf,
    kept: bool,
}

impl Partial {
    /// A new folder beside `dest` (made exclusively, `.<name>.partial-XXXXXX`, so no link planted
    /// there is written through), marked with this process. The partial folders of `dest` left by
    /// killed runs of this machine are removed first; those of a live run, or of another
    /// machine, are left alone.
    pub fn beside(dest: &Path) -> Result<Partial> {
        let parent = crate::error::folder_of(dest);
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        let name = dest.file_name().unwrap_or_default().to_string_lossy();
        let prefix = format!(".{name}.partial-");
        remove_dead(parent, &prefix);
        let path = crate::error::temp_dir_in(parent, &prefix)?;
        let p = Partial { path, kept: false };
        crate::error::write_new(&p.path.join(OWNER), Owner::stamp().as_bytes())?;
        Ok(p)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames the folder to `dest` (which must not exist, or be an empty folder).
    pub fn persist(mut self, dest: &Path) -> Result<()> {
        let owner = self.path.join(OWNER);
        std::fs::remove_file(&owner).map_err(|e| Error::io(&owner, e))?;
        std::fs::rename(&self.path, dest).map_err(|e| Error::io(dest, e))?;
        self.kept = true;
        Ok(())
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if !self.kept {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Removes the folders `parent/<prefix>XXXXXX` whose owner file names a process of this machine
/// that no longer runs. Best effort: what cannot be read or removed stays, with no error (it
/// hides nothing: it is a hidden folder of ours beside the output).
fn remove_dead(parent: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(random) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else { continue };
        // A link or a file under such a name is not a folder of ours: left alone.
        if random.len() != 6 || !e.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        let Some(owner) = crate::error::read_own_text(&e.path().join(OWNER)).ok().and_then(|t| Owner::parse(&t)) else { continue };
        if owner.is_here() && !alive(owner.pid) {
            eprintln!("warning: {}: the partial output of a run that was killed; removed", e.path().display());
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_killed_runs_partial_folder_is_removed_and_a_live_ones_kept() {
        let d = tempfile::tempdir().unwrap();
        let dest = d.path().join("cap");
        // A run that is gone (no process has pid u32::MAX - 1), and one that goes on (this one).
        let dead = d.path().join(".cap.partial-aB3dE9");
        std::fs::create_dir(&dead).unwrap();
        std::fs::write(dead.join(OWNER), format!("{} {}", u32::MAX - 1, host())).unwrap();
        std::fs::write(dead.join("frame.png"), b"x").unwrap();
        let live = d.path().join(".cap.partial-zZ9yY8");
        std::fs::create_dir(&live).unwrap();
        std::fs::write(live.join(OWNER), format!("{} {}", std::process::id(), host())).unwrap();
        // Someone else's folder of a like name, and another destination's leftover.
        let other = d.path().join(".cap.partial-mine");
        std::fs::create_dir(&other).unwrap();
        let sibling = d.path().join(".capX.partial-aB3dE9");
        std::fs::create_dir(&sibling).unwrap();
        std::fs::write(sibling.join(OWNER), format!("{} {}", u32::MAX - 1, host())).unwrap();
        let p = Partial::beside(&dest).unwrap();
        assert!(!dead.exists(), "the killed run's folder is removed");
        assert!(alive(std::process::id()) && !alive(u32::MAX - 1));
        let me = Owner::parse(&Owner::stamp()).unwrap();
        assert!(me.pid == std::process::id() && me.is_here());
        assert!(Owner::parse("12").unwrap().is_here() && !Owner::parse("12 elsewhere-host").unwrap().is_here());
        assert_eq!(Owner::parse("not a pid"), None);
        assert!(live.exists() && other.exists() && sibling.exists(), "nothing else is touched");
        std::fs::write(p.path().join("a"), b"1").unwrap();
        p.persist(&dest).unwrap();
        assert!(dest.join("a").exists() && !dest.join(OWNER).exists(), "the set, without its owner file");
        let dropped = Partial::beside(&d.path().join("other")).unwrap();
        let at = dropped.path().to_path_buf();
        drop(dropped);
        assert!(!at.exists(), "a partial folder not persisted is removed");
    }
}
