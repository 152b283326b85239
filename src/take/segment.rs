//! `segment` with the built-in detector: where no keypoint folder is given and the pictures
//! allow it, the detector's keypoints and person masks are made in `pose/` beside the masks'
//! folder (`CAPTURE/pose` for the default `CAPTURE/silhouettes`, where Pose2Sim keeps its 2-D
//! poses) and read as `--keypoints` is, then [`crate::capture::segment_take::segment_take`].

use crate::capture::segment_take::Segmented;
use crate::capture::LoadOptions;
use crate::detect::{DetectorChoice, Person};
use crate::error::Result;
use std::path::Path;

/// The capture in `capture_dir` segmented into `out` as `load` asks, with the detector's person
/// (`detector`, `person`) where `load` names no keypoint folder; what the detector did goes to
/// `lines`.
pub fn segment_take(
    capture_dir: &Path,
    out: &Path,
    load: &LoadOptions,
    (detector, person): (DetectorChoice, &Person),
    replace: bool,
    lines: &mut dyn FnMut(&str),
) -> Result<Segmented> {
    let mut load = LoadOptions { source: crate::capture::segment_take::pictures_of(capture_dir), ..load.clone() };
    if load.person.is_none() {
        let parent = crate::error::folder_of(out);
        let dir = parent.join(crate::detect::FOLDER);
        load.person = crate::detect::keypoints_for(capture_dir, &load, detector, person, &dir, lines)?;
    }
    crate::capture::segment_take::segment_take(capture_dir, out, &load, replace)
}
