//! Where a capture keeps its calibration and its 2-D keypoints, in our layout or a Pose2Sim
//! project's as it is on disk (Pose2Sim's `Demo_SinglePerson`: `calibration/Calib*.toml` or the
//! lab's `calibration/*.qca.txt`, `videos/`, and `pose/` or `pose-associated/` with one
//! `<camera>_json/` folder of OpenPose files per camera). Nothing is copied or converted on disk.

use super::{files, VIDEOS};
use crate::camera::{qualisys, Camera};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A Pose2Sim project's calibration folder.
pub const CALIBRATION_DIR: &str = "calibration";
/// A Pose2Sim project's keypoint folders, the first found used: the persons associated across
/// the cameras (Pose2Sim's `personAssociation`), else the detector's output.
pub const KEYPOINT_DIRS: [&str; 2] = ["pose-associated", "pose"];

/// A capture's calibration file, by its format.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CalibrationFile {
    /// Pose2Sim/anipose TOML (`calibration.toml`, or a project's `calibration/Calib*.toml`).
    Toml(PathBuf),
    /// EasyMocap's `intri.yml` (with `extri.yml` beside it).
    EasyMocap(PathBuf),
    /// Qualisys' `.qca.txt`.
    Qualisys(PathBuf),
    /// Caliscope's `camera_array.toml`.
    Caliscope(PathBuf),
}

impl CalibrationFile {
    pub fn path(&self) -> &Path {
        match self {
            CalibrationFile::Toml(p) | CalibrationFile::EasyMocap(p) | CalibrationFile::Qualisys(p) | CalibrationFile::Caliscope(p) => p,
        }
    }
}

/// The calibration of the capture in `dir`: `calibration.toml`, else EasyMocap's `intri.yml`,
/// else Caliscope's `camera_array.toml`, else a Pose2Sim project's `calibration/Calib*.toml` (the one Pose2Sim's calibration step
/// writes, the lab's own format converted), else its `calibration/*.qca.txt`. Several candidates
/// of one kind are an error that names them: which one is meant is the user's to say.
pub fn calibration_file(dir: &Path) -> Result<CalibrationFile> {
    // A FIFO or a device under a calibration's name is refused here, never opened.
    let plain = |p: PathBuf| -> Result<Option<PathBuf>> {
        match std::fs::metadata(&p) {
            Ok(m) if m.is_file() => Ok(Some(p)),
            Ok(m) if !m.is_dir() => Err(Error::invalid(&p, "is a FIFO, a socket or a device, not a regular file")),
            _ => Ok(None),
        }
    };
    if let Some(p) = plain(dir.join("calibration.toml"))? {
        return Ok(CalibrationFile::Toml(p));
    }
    if let Some(p) = plain(dir.join("intri.yml"))? {
        return Ok(CalibrationFile::EasyMocap(p));
    }
    if let Some(p) = plain(dir.join(crate::camera::caliscope::FILE))? {
        return Ok(CalibrationFile::Caliscope(p));
    }
    let cdir = dir.join(CALIBRATION_DIR);
    if cdir.is_dir() {
        let names = listed(&cdir)?;
        let pick = |want: &dyn Fn(&str) -> bool| -> Result<Option<PathBuf>> {
            let found: Vec<&String> = names.iter().filter(|n| want(n)).collect();
            match found.as_slice() {
                [] => Ok(None),
                [one] => Ok(Some(cdir.join(one))),
                many => Err(Error::invalid(
                    &cdir,
                    format!("several calibrations ({}): keep one, or copy the one meant to calibration.toml beside videos/", join(many)),
                )),
            }
        };
        if let Some(p) = pick(&|n| n.starts_with("Calib") && n.ends_with(".toml"))? {
            return Ok(CalibrationFile::Toml(p));
        }
        if let Some(p) = pick(&|n| n.ends_with(qualisys::SUFFIX))? {
            return Ok(CalibrationFile::Qualisys(p));
        }
    }
    Err(Error::invalid(
        dir,
        "no calibration: expected calibration.toml (Pose2Sim/anipose), intri.yml and extri.yml (EasyMocap), \
         camera_array.toml (Caliscope), or a Pose2Sim project's calibration/Calib*.toml or calibration/*.qca.txt (Qualisys)",
    ))
}

/// The plain files of `dir`, by name (links and folders left out: a calibration is a file).
fn listed(dir: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        if entry.file_type().is_ok_and(|t| t.is_file()) {
            names.extend(entry.file_name().to_str().map(str::to_string));
        }
    }
    names.sort();
    Ok(names)
}

fn join(names: &[&String]) -> String {
    names.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
}

/// A Qualisys calibration describes each camera's sensor window, which the exported video may
/// show scaled (the demo's cam01 and cam02: 1088x1920 scaled by 1080/1088 and letterboxed to
/// 1080x1920). Each camera is fitted to its pictures' size where that is the window scaled
/// alike in both directions and centred, with a border of at most 1 % and a pixel on either side
/// (`Camera::fitted`); a line for the user says so. Another size is left to the size check, which names both.
pub fn fit_to_pictures(dir: &Path, cameras: &mut [Camera]) -> Result<Vec<String>> {
    let mut lines = Vec::new();
    for cam in cameras.iter_mut() {
        let Some((w, h)) = picture_size(dir, cam)? else { continue };
        if (w, h) == (cam.width, cam.height) {
            continue;
        }
        if let Some((fitted, scale)) = cam.fitted(w, h) {
            lines.push(format!(
                "camera `{}`: the calibration's {}x{} window fitted to its {w}x{h} pictures (scaled by {scale:.6}, centred)",
                cam.name, cam.width, cam.height
            ));
            *cam = fitted;
        }
    }
    Ok(lines)
}

/// The size of camera `cam`'s pictures in the capture: its video's, else its first image's,
/// else its first mask's; `None` where it has none.
fn picture_size(dir: &Path, cam: &Camera) -> Result<Option<(u32, u32)>> {
    if dir.join(VIDEOS).is_dir() {
        let v = crate::video::Video::open(&crate::video::find(&dir.join(VIDEOS), &cam.name)?)?;
        return Ok(Some((v.width, v.height)));
    }
    for kind in [&files::IMAGE_FILES, &files::MASK_FILES] {
        let cdir = dir.join(kind.folder).join(&cam.name);
        if cdir.is_dir() {
            if let Some((_, first)) = files::list_frames(&cdir, kind)?.into_iter().next() {
                let size =
                    image::image_dimensions(&first).map_err(|e| Error::invalid(&first, format!("cannot read the image size: {e}")))?;
                return Ok(Some(size));
            }
        }
    }
    Ok(None)
}
