//! An output folder held by one run: checked before any work (it can be created and written
//! to), locked against a second writer, and removed again if the run fails having made it and
//! written nothing. Its outputs are one set, written once: they are written into a staging folder
//! and moved into place together, so that a kill leaves the old complete set or the new one.
//!
//! ## Use
//! `OutDir::open` at the start of a command; the outputs into [`OutDir::staging`]; then
//! [`OutDir::commit`]. Dropping an uncommitted `OutDir` removes the lock, the staging folder and,
//! if the run created the folder and it is still empty, the folder. The lock is a file holding the
//! writer's process id: a lock whose process no longer runs (a killed run) is taken over, with a
//! warning.
//!
//! ## The commit
//! Once every output is in the staging folder, a marker file says the set is complete; then each
//! output is renamed into place (an output folder such as `overlays/` first moves the old one
//! aside). A kill before the marker leaves the old set, and the next `open` removes the staging
//! folder; a kill after it leaves a complete new set in staging, and the next `open` finishes
//! moving it into place. Either way the folder ends with one whole set.

use crate::error::{Error, Result};
use crate::partial::{alive, Owner};
use std::path::{Path, PathBuf};

/// The lock file's name inside the output folder.
pub const LOCK: &str = ".vk-posetrack.lock";
/// The staging folder inside the output folder, and its completeness marker.
pub const STAGING: &str = ".vk-posetrack.staging";
const COMPLETE: &str = ".complete";
/// Where output folders of the old set wait while the new set moves in.
const TRASH: &str = ".vk-posetrack.trash";

pub struct OutDir {
    pub path: PathBuf,
    created: bool,
    lock: PathBuf,
    finished: bool,
}

/// A lock from another machine (a shared file system) is taken to be stale once neither it nor
/// the run's checkpoint has changed for this long: a run appends a frame well within it.
pub const STALE_REMOTE_S: u64 = 600;

/// Seconds since `path` last changed (`None` if it does not exist).
fn age_s(path: &Path) -> Option<u64> {
    let m = std::fs::metadata(path).and_then(|m| m.modified()).ok()?;
    Some(m.elapsed().map_or(0, |d| d.as_secs()))
}

/// Who holds a lock whose content is `text` ("PID HOST"), if that run still goes on.
fn holder(text: &str, dir: &Path, lock: &Path) -> Option<String> {
    let owner = Owner::parse(text)?;
    let (pid, their) = (owner.pid, &owner.host);
    if owner.is_here() {
        return alive(pid).then(|| format!("process {pid}"));
    }
    // Another machine's process cannot be asked: a run that made no progress for a while is gone.
    let quiet = [lock.to_path_buf(), dir.join(crate::checkpoint::FILE)].iter().filter_map(|p| age_s(p)).min().unwrap_or(u64::MAX);
    (quiet < STALE_REMOTE_S).then(|| format!("process {pid} on {their}, active {quiet} s ago"))
}

/// Creates `lock` holding this process's id and machine; a lock left by a run that no longer
/// goes on is taken over.
fn take_lock(path: &Path, lock: &Path) -> Result<()> {
    use std::io::Write;
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(lock) {
            Ok(mut f) => {
                return f.write_all(Owner::stamp().as_bytes()).map_err(|e| {
                    let _ = std::fs::remove_file(lock);
                    Error::io(lock, e)
                });
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let text = crate::error::read_own_text(lock).unwrap_or_default();
                match holder(&text, path, lock) {
                    Some(who) => {
                        return Err(Error::invalid(
                            path,
                            format!("another run ({who}) is writing here; wait for it, or choose another `out`"),
                        ))
                    }
                    None => {
                        eprintln!("warning: {}: a stale lock from a run that ended early; taking it over", lock.display());
                        let _ = std::fs::remove_file(lock);
                    }
                }
            }
            Err(e) => return Err(Error::invalid(path, format!("cannot write in `out`: {e}"))),
        }
    }
    Err(Error::invalid(path, "cannot take the output folder's lock"))
}

impl OutDir {
    /// Creates `path` if missing, checks it can be written, and takes its lock.
    pub fn open(path: &Path) -> Result<OutDir> {
        // Not through a link: a link planted as the output folder (a take's in a batch) would
        // send the whole set elsewhere.
        if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
            return Err(Error::invalid(path, "`out` is a symbolic link; give the folder itself"));
        }
        let created = !path.exists();
        if !created && !path.is_dir() {
            return Err(Error::invalid(path, "`out` exists and is not a folder"));
        }
        std::fs::create_dir_all(path).map_err(|e| Error::io(path, e))?;
        let lock = path.join(LOCK);
        match take_lock(path, &lock) {
            Ok(()) => {
                let out = OutDir { path: path.to_path_buf(), created, lock, finished: false };
                out.recover()?;
                Ok(out)
            }
            Err(e) => {
                if created {
                    let _ = std::fs::remove_dir(path);
                }
                Err(e)
            }
        }
    }

    /// Finishes or undoes what an interrupted commit left (see the module docs).
    fn recover(&self) -> Result<()> {
        let staging = self.path.join(STAGING);
        // Ours are real folders: anything else under their names (a planted link, whose target
        // a move-in would empty into `out`) is removed itself, never followed.
        for name in [STAGING, TRASH] {
            let p = self.path.join(name);
            if std::fs::symlink_metadata(&p).is_ok_and(|m| !m.is_dir()) {
                eprintln!("warning: {}: not a folder this program made; removed, not followed", p.display());
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        if staging.join(COMPLETE).exists() {
            eprintln!("warning: {}: finishing the output set an interrupted run had completed", self.path.display());
            self.move_in()?;
        } else if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
        }
        let trash = self.path.join(TRASH);
        if trash.exists() {
            std::fs::remove_dir_all(&trash).map_err(|e| Error::io(&trash, e))?;
        }
        self.remove_leftovers()
    }

    /// The temporary files a killed run left beside its outputs (`error::write_atomic`'s
    /// `.<name>.XXXXXX.tmp`, of a name this program writes here), removed: the run that made
    /// them is gone, as the lock says. Nothing else is touched.
    fn remove_leftovers(&self) -> Result<()> {
        let ours = |name: &str| -> bool {
            let Some(inner) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else { return false };
            let Some((base, random)) = inner.rsplit_once('.') else { return false };
            // The checkpoint is the one file written here directly; the outputs go through
            // staging, but an older build wrote them here too.
            let known = base == crate::checkpoint::FILE || base == "poses.json" || crate::export::FILES.contains(&base);
            known && random.len() == 6 && random.chars().all(|c| c.is_ascii_alphanumeric())
        };
        let entries = std::fs::read_dir(&self.path).map_err(|e| Error::io(&self.path, e))?;
        for e in entries.flatten() {
            if e.file_name().to_str().is_some_and(ours) && e.file_type().is_ok_and(|t| !t.is_dir()) {
                let p = e.path();
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        Ok(())
    }

    /// A fresh, empty staging folder for the outputs.
    pub fn staging(&self) -> Result<PathBuf> {
        let staging = self.path.join(STAGING);
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
        }
        std::fs::create_dir(&staging).map_err(|e| Error::io(&staging, e))?;
        Ok(staging)
    }

    /// Moves the staging folder's outputs into place as one set and releases the folder.
    pub fn commit(self) -> Result<()> {
        self.commit_replacing(&[])
    }

    /// As [`Self::commit`], and then removes the entries `stale` of an earlier set that the new
    /// one lacks (a kill before that leaves them, as an older set's, beside the whole new set).
    pub fn commit_replacing(mut self, stale: &[&str]) -> Result<()> {
        let marker = self.path.join(STAGING).join(COMPLETE);
        crate::error::write_atomic(&marker, b"")?;
        self.move_in()?;
        for name in stale {
            let p = self.path.join(name);
            let gone = if p.is_dir() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
            match gone {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::io(&p, e)),
                _ => {}
            }
        }
        self.finished = true;
        Ok(())
    }

    /// Every entry of a complete staging folder renamed into place; then staging and trash go.
    fn move_in(&self) -> Result<()> {
        let staging = self.path.join(STAGING);
        let trash = self.path.join(TRASH);
        let entries = std::fs::read_dir(&staging).map_err(|e| Error::io(&staging, e))?;
        for e in entries {
            let e = e.map_err(|e| Error::io(&staging, e))?;
            let name = e.file_name();
            if name == COMPLETE {
                continue;
            }
            let dest = self.path.join(&name);
            if dest.is_dir() {
                // A folder cannot be renamed over a full one: the old one moves aside first.
                std::fs::create_dir_all(&trash).map_err(|e| Error::io(&trash, e))?;
                std::fs::rename(&dest, trash.join(&name)).map_err(|e| Error::io(&dest, e))?;
            }
            std::fs::rename(e.path(), &dest).map_err(|e| Error::io(&dest, e))?;
        }
        std::fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
        if trash.exists() {
            std::fs::remove_dir_all(&trash).map_err(|e| Error::io(&trash, e))?;
        }
        Ok(())
    }

    /// Nothing more to write: release the lock and keep the folder.
    pub fn finish(mut self) {
        self.finished = true;
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !self.finished {
            // An uncommitted set is not the folder's: the old one stays as it was.
            let _ = std::fs::remove_dir_all(self.path.join(STAGING));
        }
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
        // Another machine's lock: live while the run makes progress, stale after.
        std::fs::write(out.join(LOCK), "1 some-other-host").unwrap();
        let e = OutDir::open(&out).err().unwrap().to_string();
        assert!(e.contains("on some-other-host"), "{e}");
        let old = std::time::SystemTime::now() - std::time::Duration::from_secs(STALE_REMOTE_S + 60);
        std::fs::File::options().write(true).open(out.join(LOCK)).unwrap().set_modified(old).unwrap();
        OutDir::open(&out).unwrap().finish();
        // A killed run's temporary checkpoint goes; a user's file of the same shape stays.
        std::fs::write(out.join(format!(".{}.Ab12Cd.tmp", crate::checkpoint::FILE)), "x").unwrap();
        std::fs::write(out.join(".notes.txt.Ab12Cd.tmp"), "mine").unwrap();
        OutDir::open(&out).unwrap().finish();
        assert!(!out.join(format!(".{}.Ab12Cd.tmp", crate::checkpoint::FILE)).exists() && out.join(".notes.txt.Ab12Cd.tmp").exists());
        // A file where the folder should be.
        let f = d.path().join("file");
        std::fs::write(&f, "x").unwrap();
        assert!(OutDir::open(&f).err().unwrap().to_string().contains("not a folder"));
    }

    fn set(dir: &Path, tag: &str) {
        std::fs::write(dir.join("poses.json"), tag).unwrap();
        std::fs::create_dir_all(dir.join("overlays")).unwrap();
        std::fs::write(dir.join("overlays/a.png"), tag).unwrap();
    }

    fn tags(dir: &Path) -> (String, String) {
        (std::fs::read_to_string(dir.join("poses.json")).unwrap(), std::fs::read_to_string(dir.join("overlays/a.png")).unwrap())
    }

    #[test]
    fn a_set_replaces_the_old_one_whole_and_an_interrupted_one_never_mixes_in() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("run");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("mine.txt"), "the user's").unwrap();
        set(&out, "old");
        // Killed before the set was complete: the next open throws the staging away.
        let a = OutDir::open(&out).unwrap();
        set(&a.staging().unwrap(), "half");
        std::mem::forget(a); // as a kill: no drop
        std::fs::remove_file(out.join(LOCK)).unwrap();
        let b = OutDir::open(&out).unwrap();
        assert_eq!(tags(&out), ("old".into(), "old".into()));
        assert!(!out.join(STAGING).exists());
        // Committed: the new set in place, nothing of the old left, the user's file untouched.
        set(&b.staging().unwrap(), "new");
        b.commit().unwrap();
        assert_eq!(tags(&out), ("new".into(), "new".into()));
        assert!(!out.join(STAGING).exists() && !out.join(TRASH).exists() && !out.join(LOCK).exists());
        assert_eq!(std::fs::read_to_string(out.join("mine.txt")).unwrap(), "the user's");
        // Killed after the marker, half moved in: the next open finishes the move.
        let c = OutDir::open(&out).unwrap();
        let st = c.staging().unwrap();
        set(&st, "newer");
        std::fs::write(st.join(COMPLETE), "").unwrap();
        std::fs::rename(st.join("poses.json"), out.join("poses.json")).unwrap();
        std::mem::forget(c);
        std::fs::remove_file(out.join(LOCK)).unwrap();
        OutDir::open(&out).unwrap().finish();
        assert_eq!(tags(&out), ("newer".into(), "newer".into()));
        assert!(!out.join(STAGING).exists() && !out.join(TRASH).exists());
    }
}
