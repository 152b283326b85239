//! Before loading: the built-in person detector's keypoint folder (`crate::detect`), where the
//! take has pictures and no keypoint folder of its own, made in the output folder's `pose/` (or
//! reused from an earlier run of the same pictures) and then read as `keypoints` is.

use super::{Events, TakeOptions};
use crate::capture::{Pictures, Source, IMAGES, VIDEOS};
use crate::detect::DetectorChoice;
use crate::error::Result;
use std::path::Path;

/// `opts`, with `keypoints` set to the detector's folder in `out` where it runs.
pub(super) fn with_detector(capture_dir: &Path, out: &Path, opts: &TakeOptions, events: &mut dyn Events) -> Result<TakeOptions> {
    let mut opts = opts.clone();
    if opts.keypoints.is_some() || !runs(capture_dir, &opts) {
        return Ok(opts);
    }
    let cams = crate::capture::load_cameras(capture_dir, &opts.load)?;
    let Some(pictures) = Pictures::of(capture_dir, &cams, opts.load.source)? else { return Ok(opts) };
    events.message("built-in detector: finding the person in every frame (no --keypoints given)");
    let found = match crate::detect::detect_into(&pictures, &cams, &out.join(crate::detect::FOLDER), opts.person)? {
        Ok(found) => found,
        // `builtin` was asked for; `auto` goes on without keypoints (a rendered or unusual subject).
        Err(nobody) if opts.detector == DetectorChoice::Builtin => return Err(crate::error::Error::Usage(nobody)),
        Err(nobody) => {
            events.message(&format!("{nobody}: tracking without keypoints"));
            return Ok(opts);
        }
    };
    for line in &found.summary {
        events.message(line);
    }
    opts.keypoints = Some(found.dir);
    Ok(opts)
}

/// Whether the detector runs for this capture: `builtin` wherever there are pictures, `auto`
/// where the silhouettes come from them.
fn runs(dir: &Path, opts: &TakeOptions) -> bool {
    match opts.detector {
        DetectorChoice::None => false,
        DetectorChoice::Builtin => dir.join(VIDEOS).is_dir() || dir.join(IMAGES).is_dir(),
        DetectorChoice::Auto => matches!(opts.load.source.resolved(dir), Some(Source::Images | Source::Videos)),
    }
}
