//! What `bench` measured of the two backends on this machine, kept so that `--backend auto` can
//! take lavapipe where it has been measured faster than the CPU backend. Without a GPU the only
//! Vulkan device is lavapipe, which runs the same stages on the same cores: which of the two is
//! faster depends on the Mesa, the CPU and the build, so only a measurement here can say.
//!
//! One JSON file per user (`default_path`), one record per (device, threads), written by `bench`
//! whenever it measured both backends. A record counts only for the build that made it. The ratio
//! depends on the capture too (small images favour the CPU backend: lavapipe's fixed cost per
//! dispatch weighs more), so the record says what it was measured on, and the last `bench` counts.

use crate::error::write_atomic;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// One `bench` run's comparison of the backends.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpeedRecord {
    /// The Vulkan device, as `vulkan::DeviceInfo` shows it (name, kind, API, driver).
    pub device: String,
    /// The CPU backend's worker threads.
    pub threads: usize,
    /// The build that measured (`crate::COMMIT`).
    pub commit: String,
    /// When, as RFC 3339 (UTC).
    pub measured: String,
    /// What was measured on: the swarm, the views and the (first view's) image size.
    pub particles: usize,
    pub views: usize,
    pub width: u32,
    pub height: u32,
    /// Pose-view evaluations per second of each backend.
    pub cpu_per_s: f64,
    pub vulkan_per_s: f64,
}

impl SpeedRecord {
    pub fn vulkan_is_faster(&self) -> bool {
        self.vulkan_per_s > self.cpu_per_s
    }

    /// What was measured, on what and when.
    pub fn summary(&self) -> String {
        format!(
            "lavapipe {:.0} against the CPU backend's {:.0} pose-view evaluations per second ({} particles, {} views of \
             {}x{}), `bench` of {}",
            self.vulkan_per_s, self.cpu_per_s, self.particles, self.views, self.width, self.height, self.measured
        )
    }
}

/// The records file: `$XDG_CACHE_HOME/vk-posetrack/backend-speed.json` or the platform's cache
/// folder; none where the platform has no home.
pub fn default_path() -> Option<PathBuf> {
    dirs::cache_dir().map(|d| d.join("vk-posetrack").join("backend-speed.json"))
}

/// The records in `path`; none where the file does not exist.
pub fn load(path: &Path) -> Result<Vec<SpeedRecord>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(path, e)),
    };
    serde_json::from_str(&text).map_err(|e| Error::invalid(path, format!("not a list of backend speed records ({e})")))
}

/// Adds `rec` to the records in `path`, in place of any of the same device and threads; a file
/// that cannot be read as records is replaced (it is ours, a cache).
pub fn save(path: &Path, rec: SpeedRecord) -> Result<()> {
    let mut all = load(path).unwrap_or_default();
    all.retain(|r| !(r.device == rec.device && r.threads == rec.threads));
    all.push(rec);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let text = serde_json::to_string_pretty(&all).map_err(|e| Error::invalid(path, e.to_string()))?;
    write_atomic(path, text.as_bytes())
}

/// The record for `device` at `threads` made by this build, if any.
pub fn find<'a>(records: &'a [SpeedRecord], device: &str, threads: usize) -> Option<&'a SpeedRecord> {
    records.iter().find(|r| r.device == device && r.threads == threads && r.commit == crate::COMMIT)
}

/// Now as RFC 3339, to the second.
pub fn now() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A record of this build for `device` at `threads` (the backend module's tests use it too).
    pub(crate) fn rec(device: &str, threads: usize, cpu: f64, vulkan: f64) -> SpeedRecord {
        SpeedRecord {
            device: device.into(),
            threads,
            commit: crate::COMMIT.into(),
            measured: now(),
            particles: 10,
            views: 10,
            width: 720,
            height: 576,
            cpu_per_s: cpu,
            vulkan_per_s: vulkan,
        }
    }

    #[test]
    fn a_record_replaces_the_one_of_its_device_and_threads_only() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub").join("speed.json");
        assert!(load(&path).unwrap().is_empty(), "no file: no records");
        save(&path, rec("llvmpipe", 2, 100.0, 90.0)).unwrap();
        save(&path, rec("llvmpipe", 4, 100.0, 120.0)).unwrap();
        save(&path, rec("llvmpipe", 2, 100.0, 110.0)).unwrap();
        let all = load(&path).unwrap();
        assert_eq!(all.len(), 2);
        assert!(find(&all, "llvmpipe", 2).unwrap().vulkan_is_faster(), "the later measurement counts");
        assert!(find(&all, "llvmpipe", 8).is_none());
        assert!(find(&all, "other", 2).is_none());
    }

    #[test]
    fn a_record_of_another_build_does_not_count_and_a_broken_file_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("speed.json");
        let mut old = rec("llvmpipe", 2, 100.0, 150.0);
        old.commit = "an older build".into();
        save(&path, old).unwrap();
        assert!(find(&load(&path).unwrap(), "llvmpipe", 2).is_none());
        std::fs::write(&path, "{ not json").unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(e.contains("speed.json") && e.contains("backend speed records"), "{e}");
        // bench replaces a broken cache.
        save(&path, rec("llvmpipe", 2, 100.0, 150.0)).unwrap();
        assert_eq!(load(&path).unwrap().len(), 1);
    }
}
