//! Before loading: the built-in person detector's keypoint folder (`crate::detect`), where the
//! take has pictures and no keypoint folder of its own, made in the output folder's `pose/` (or
//! reused from an earlier run of the same pictures) and then read as `keypoints` is.

use super::{Events, TakeOptions};
use crate::error::Result;
use std::path::Path;

/// `opts`, with `keypoints` set to the detector's folder in `out` where it runs.
pub(super) fn with_detector(capture_dir: &Path, out: &Path, opts: &TakeOptions, events: &mut dyn Events) -> Result<TakeOptions> {
    let mut opts = opts.clone();
    if opts.keypoints.is_none() {
        let dir = out.join(crate::detect::FOLDER);
        opts.keypoints =
            crate::detect::keypoints_for(capture_dir, &opts.load, opts.detector, &opts.person, &dir, &mut |l| events.message(l))?;
    }
    Ok(opts)
}
