//! The built-in person detector: for a capture of pictures (videos or images) without a
//! keypoint folder, the person's 2-D keypoints and mask in every frame of every camera, found by
//! MediaPipe Pose's two networks (BlazePose: a person detector and a landmark network with a
//! segmentation head), vendored in `models/` and run by tract on the CPU. The result is a keypoint
//! folder as `--keypoints` reads it (`run`), so that the keypoint cue, the body's measurement, the
//! cameras' refinement and the segmentation's person area take it as they take OpenPose's or
//! Pose2Sim's.
//!
//! `blazepose` is what MediaPipe's graphs do around the networks, `model` the networks, `follow`
//! one camera's person from frame to frame, `choose` the person across views, `person` whom to
//! choose.

pub mod blazepose;
pub mod choose;
pub mod follow;
pub mod model;
pub mod person;
pub mod run;

pub use person::{Person, SeedBox};
pub use run::{detect_into, Detected, Manifest, MANIFEST};

use crate::camera::Camera;
use crate::capture::{LoadOptions, Pictures, Source, IMAGES, VIDEOS};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Whether the built-in detector runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DetectorChoice {
    /// Where the silhouettes come from pictures (images or videos) and no keypoint folder is
    /// given: the default, so that a recording's videos and calibration are enough.
    #[default]
    Auto,
    /// Wherever the capture has pictures and no keypoint folder is given, masks or not.
    Builtin,
    /// Never.
    None,
}

crate::choices::named_choices!(DetectorChoice, "detector", { Auto => "auto", Builtin => "builtin", None => "none" });

/// The name of the detector's keypoint folder in a run's output folder (Pose2Sim's name for its
/// 2-D poses).
pub const FOLDER: &str = "pose";

/// The keypoint folder the detector gives the capture in `capture_dir` as `load` reads it (the
/// frames up to its range's end), made in (or reused from) `dir`; `None` where it does not run
/// (`choice`, or silhouettes that do not come from pictures) or, with `auto`, where the first
/// frame shows no such person (then said in `lines`, which also gets what it found). A folder the
/// detector made in the capture's own `pose/` (by `segment`) for these pictures is used instead,
/// wherever the detector is not `none`: also for the masks `segment` made. A Pose2Sim project's
/// own keypoints (`capture::project::keypoints_dir`) are used unless `choice` is `builtin`.
pub fn keypoints_for(
    capture_dir: &Path,
    load: &LoadOptions,
    choice: DetectorChoice,
    person: &Person,
    dir: &Path,
    lines: &mut dyn FnMut(&str),
) -> Result<Option<PathBuf>> {
    if choice == DetectorChoice::None {
        return Ok(None);
    }
    let cams = crate::capture::load_cameras(capture_dir, load)?;
    // A Pose2Sim project's own 2-D poses are the user's: used unless the built-in detector is asked for.
    if let Some(own) = project_keypoints(capture_dir, &cams).filter(|_| choice != DetectorChoice::Builtin) {
        lines(&format!("keypoints: the project's {} used (--detector builtin finds them again)", own.display()));
        return Ok(Some(own));
    }
    if !has_pictures(capture_dir) {
        return Ok(None);
    }
    let Some(pictures) = Pictures::of(capture_dir, &cams, load.source)? else { return Ok(None) };
    let upto = load.frames.as_ref().map(|r| r.end);
    // `segment CAPTURE` left its detector's folder in the capture: a take of the masks it made
    // (or of the same pictures) uses its keypoints rather than finding the person again.
    let own = capture_dir.join(FOLDER);
    if let Some(found) = run::made_before(&pictures, &cams, &own, person, upto)? {
        lines(&format!("built-in detector: its folder {} (made by segment) used", own.display()));
        found.summary.iter().for_each(|l| lines(l));
        return Ok(Some(found.dir));
    }
    if !runs(capture_dir, load, choice) {
        return Ok(None);
    }
    lines("built-in detector: finding the person in every frame (no keypoints given)");
    match detect_into(&pictures, &cams, dir, person, upto)? {
        Ok(found) => {
            found.summary.iter().for_each(|l| lines(l));
            Ok(Some(found.dir))
        }
        // `builtin` was asked for; `auto` goes on without keypoints (a rendered or unusual subject).
        Err(nobody) if choice == DetectorChoice::Builtin => Err(Error::Usage(nobody)),
        Err(nobody) => {
            lines(&format!("{nobody}: going on without keypoints"));
            Ok(None)
        }
    }
}

/// Whether the detector runs for this capture: `builtin` wherever there are pictures, `auto`
/// where the silhouettes come from them.
pub fn runs(dir: &Path, load: &LoadOptions, choice: DetectorChoice) -> bool {
    match choice {
        DetectorChoice::None => false,
        DetectorChoice::Builtin => has_pictures(dir),
        DetectorChoice::Auto => matches!(load.source.resolved(dir), Some(Source::Images | Source::Videos)),
    }
}

/// A Pose2Sim project's own keypoint folder (`capture::project::KEYPOINT_DIRS`: `pose-associated/`,
/// else `pose/`) where it has one for at least one of `cameras` (`<camera>/` or `<camera>_json/`)
/// and it is not this detector's (which [`keypoints_for`] checks against its pictures itself).
pub fn project_keypoints(dir: &Path, cameras: &[Camera]) -> Option<PathBuf> {
    crate::capture::project::KEYPOINT_DIRS.iter().map(|k| dir.join(k)).find(|k| {
        let folder = std::fs::symlink_metadata(k).is_ok_and(|m| m.is_dir());
        folder && !k.join(MANIFEST).exists() && cameras.iter().any(|c| crate::keypoints::read::camera_folder(k, &c.name).is_some())
    })
}

/// Whether the capture in `dir` has pictures to detect in: videos or images.
fn has_pictures(dir: &Path) -> bool {
    dir.join(VIDEOS).is_dir() || dir.join(IMAGES).is_dir()
}
