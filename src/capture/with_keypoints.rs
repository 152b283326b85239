//! A capture loaded together with its 2-D keypoints (`crate::keypoints::read`), matched to its
//! frames by number before any time offset moves them.

use super::{Capture, LoadOptions};
use crate::error::Result;
use crate::keypoints::Layout;
use std::path::Path;

/// A capture and what its keypoints were.
pub struct WithKeypoints {
    /// The capture, its `keypoints` set where a folder was given.
    pub capture: Capture,
    /// Each camera's keypoint layout (`None` for a camera without; `None` without keypoints).
    pub layouts: Option<Vec<Option<Layout>>>,
    /// Lines for the user: per camera, what was found.
    pub summary: Vec<String>,
}

/// The capture in `capture_dir` loaded by `load`, with the keypoints in `keypoints` where given.
pub fn load_with_keypoints(capture_dir: &Path, load: &LoadOptions, keypoints: Option<&Path>) -> Result<WithKeypoints> {
    let mut capture = Capture::load_with(capture_dir, load)?;
    // How the calibration was read, where that is not plain `calibration.toml`.
    let mut summary = super::load_calibration(capture_dir, load)?.1;
    let Some(dir) = keypoints else { return Ok(WithKeypoints { capture, layouts: None, summary }) };
    let loaded = crate::keypoints::load(dir, &capture.cameras, &capture.frame_names)?;
    let names: Vec<String> = capture.cameras.iter().map(|c| c.name.clone()).collect();
    summary.extend(loaded.summary(&names));
    let layouts = loaded.cameras.iter().map(|c| c.2).collect();
    capture.keypoints = Some(std::sync::Arc::new(loaded.keypoints));
    Ok(WithKeypoints { capture, layouts: Some(layouts), summary })
}
