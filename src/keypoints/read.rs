//! Reading a folder of keypoint JSON as OpenPose, Pose2Sim and EasyMocap write it: one folder per
//! camera (`<camera>/` or Pose2Sim's `<camera>_json/`), one file per frame, `{"people": [{
//! "pose_keypoints_2d": [x, y, c, ...]}]}` in pixels. A file's frame is the last number in its
//! name (`cam01_000012.json`, `000012_keypoints.json`); it is matched to the capture's frame of
//! that number, before any time offsets are applied (`offsets::apply` then moves the keypoints
//! with the silhouettes). Where a file holds several people, the one with the most confidence on
//! our joints is taken.

use super::{Keypoints, Layout, ViewKeypoints};
use crate::camera::Camera;
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A keypoint file larger than this is refused before it is read (a frame of 133 keypoints for
/// 50 people is about 0.3 MB).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

#[derive(serde::Deserialize)]
struct File {
    people: Vec<Person>,
}

#[derive(serde::Deserialize)]
struct Person {
    pose_keypoints_2d: Vec<f64>,
}

/// What a load found, per camera: the frames with a detection and the layout seen.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub keypoints: Keypoints,
    /// Per camera (calibration order): the folder, frames with keypoints, the layout.
    pub cameras: Vec<(Option<PathBuf>, usize, Option<Layout>)>,
}

impl Loaded {
    /// One line per camera for the run's report.
    pub fn summary(&self, names: &[String]) -> Vec<String> {
        self.cameras
            .iter()
            .zip(names)
            .map(|((dir, n, layout), name)| match dir {
                None => format!("keypoints: {name}: no folder ({name}/ or {name}_json/), none used"),
                Some(d) => format!(
                    "keypoints: {name}: {n} of {} frames from {} ({})",
                    self.keypoints.frames.len(),
                    d.display(),
                    layout.map_or("no person", |l| l.name())
                ),
            })
            .collect()
    }
}

/// The frame number of a file: the last number in its name, the extension left out.
pub fn file_number(path: &Path) -> Option<i64> {
    path.file_stem().and_then(|s| s.to_str()).and_then(last_number)
}

/// The last run of digits in `s`, as a number.
pub fn last_number(s: &str) -> Option<i64> {
    let end = s.rfind(|c: char| c.is_ascii_digit())? + 1;
    let start = s[..end].rfind(|c: char| !c.is_ascii_digit()).map_or(0, |i| i + 1);
    s[start..end].parse().ok()
}

/// The keypoints of every frame (named `frame_names`) and camera (`cameras`) of a capture, from
/// `dir`, matched by the frames' numbers (as loaded: before any time offset moves them). A camera
/// without a folder has none (the summary says so); no camera with one is an error.
pub fn load(dir: &Path, cameras: &[Camera], frame_names: &[String]) -> Result<Loaded> {
    if !dir.is_dir() {
        return Err(Error::invalid(dir, "no such keypoint folder"));
    }
    crate::error::links_stay_inside(dir, 2)?;
    let numbers: Vec<i64> = frame_names
        .iter()
        .map(|n| last_number(n).ok_or_else(|| Error::Usage(format!("frame `{n}` has no number to match keypoint files by"))))
        .collect::<Result<_>>()?;
    let mut frames = vec![vec![ViewKeypoints::default(); cameras.len()]; numbers.len()];
    let mut found_per_camera = Vec::new();
    for (c, cam) in cameras.iter().enumerate() {
        let Some(folder) = camera_folder(dir, &cam.name) else {
            found_per_camera.push((None, 0, None));
            continue;
        };
        // Capture frame of each wanted file number.
        let wanted: HashMap<i64, usize> = numbers.iter().enumerate().map(|(k, &n)| (n, k)).collect();
        let (mut found, mut layout) = (0, None);
        for (n, path) in files_by_number(&folder)? {
            let Some(&k) = wanted.get(&n) else { continue };
            let (view, l) = read_file(&path)?;
            if !view.points.is_empty() {
                found += 1;
            }
            layout = layout.or(l);
            frames[k][c] = view;
        }
        found_per_camera.push((Some(folder), found, layout));
    }
    if found_per_camera.iter().all(|c| c.0.is_none()) {
        let names: Vec<&str> = cameras.iter().map(|c| c.name.as_str()).collect();
        return Err(Error::invalid(dir, format!("no folder for any camera (looked for {} and the same with _json)", names.join(", "))));
    }
    Ok(Loaded { keypoints: Keypoints { frames }, cameras: found_per_camera })
}

/// Camera `name`'s folder in a keypoint folder `dir`: `<name>/`, else Pose2Sim's `<name>_json/`.
pub fn camera_folder(dir: &Path, name: &str) -> Option<PathBuf> {
    [dir.join(name), dir.join(format!("{name}_json"))].into_iter().find(|d| d.is_dir())
}

/// The `.json` files of one camera's folder by frame number (the last number in the name); a
/// file without a number, or a number twice, is an error that names the file.
pub fn files_by_number(folder: &Path) -> Result<HashMap<i64, PathBuf>> {
    files_by_number_of(folder, "json")
}

/// [`files_by_number`] of the files named `*.<extension>`.
pub fn files_by_number_of(folder: &Path, extension: &str) -> Result<HashMap<i64, PathBuf>> {
    let mut seen: HashMap<i64, PathBuf> = HashMap::new();
    for entry in std::fs::read_dir(folder).map_err(|e| Error::io(folder, e))? {
        let path = entry.map_err(|e| Error::io(folder, e))?.path();
        if path.extension().and_then(|e| e.to_str()) != Some(extension) {
            continue;
        }
        let Some(n) = file_number(&path) else {
            return Err(Error::invalid(&path, "no frame number in the file name"));
        };
        if let Some(other) = seen.insert(n, path.clone()) {
            return Err(Error::invalid(&path, format!("frame {n} again (also {})", other.display())));
        }
    }
    Ok(seen)
}

/// One file's detection: the most confident person's keypoints on our joints.
pub fn read_file(path: &Path) -> Result<(ViewKeypoints, Option<Layout>)> {
    let size = std::fs::metadata(path).map_err(|e| Error::io(path, e))?.len();
    if size > MAX_FILE_BYTES {
        return Err(Error::invalid(path, format!("{size} bytes; a keypoint file is at most {MAX_FILE_BYTES}")));
    }
    let text = crate::error::read_text(path)?;
    let file: File = serde_json::from_str(&text)
        .map_err(|e| Error::invalid(path, format!("not OpenPose keypoint JSON (people[].pose_keypoints_2d): {e}")))?;
    let mut best: Option<(f32, ViewKeypoints, Layout)> = None;
    for (i, p) in file.people.iter().enumerate() {
        let (total, view, layout) = person(&p.pose_keypoints_2d).map_err(|what| Error::invalid(path, format!("person {i}: {what}")))?;
        if best.as_ref().map_or(true, |b| total > b.0) {
            best = Some((total, view, layout));
        }
    }
    Ok(match best {
        Some((_, v, l)) => (v, Some(l)),
        None => (ViewKeypoints::default(), None),
    })
}

/// One person's `pose_keypoints_2d`: the confidence on our joints, the view's points, the layout.
pub fn person(v: &[f64]) -> std::result::Result<(f32, ViewKeypoints, Layout), String> {
    let layout = (v.len() % 3 == 0).then(|| Layout::of_len(v.len() / 3)).flatten().ok_or_else(|| {
        let known: Vec<String> = Layout::ALL.iter().map(|l| format!("{} ({})", l.count(), l.name())).collect();
        format!("{} values: expected 3 per keypoint for {}", v.len(), known.join(", "))
    })?;
    let found: Vec<_> = layout
        .slots()
        .into_iter()
        .filter_map(|(k, name, src)| {
            let (x, y, c) = (v[3 * k] as f32, v[3 * k + 1] as f32, v[3 * k + 2] as f32);
            // A keypoint far outside any picture (or at infinity in f32) was not found.
            let inside = x.abs() < crate::shared::GUARD_PX && y.abs() < crate::shared::GUARD_PX;
            (inside && c > 0.0).then_some((src, name, x, y, c))
        })
        .collect();
    let total: f32 = found.iter().map(|k| k.4.min(1.0)).sum();
    Ok((total, ViewKeypoints::from_detection(&found), layout))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_come_from_the_last_digits() {
        assert_eq!(last_number("cam01_000012"), Some(12));
        assert_eq!(last_number("000007_keypoints"), Some(7));
        assert_eq!(last_number("cam3_000000000041_keypoints"), Some(41));
        assert_eq!(last_number("keypoints"), None);
    }
}
