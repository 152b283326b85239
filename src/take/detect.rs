//! Before loading: the built-in person detector's keypoint folder (`crate::detect`), where the
//! take has pictures and no keypoint folder of its own, made in the output folder's `pose/` (or
//! reused from an earlier run of the same pictures) and then read as `keypoints` is.

use super::{Events, TakeOptions};
use crate::capture::{Pictures, Source, IMAGES, SILHOUETTES, VIDEOS};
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
    let Some(pictures) = Pictures::of(capture_dir, &cams)? else { return Ok(opts) };
    events.message("built-in detector: finding the person in every frame (no --keypoints given)");
    let found = match crate::detect::detect_into(&pictures, &cams, &out.join(crate::detect::FOLDER), opts.person) {
        // `auto` goes on without keypoints (a rendered or unusual subject); `builtin` was asked for.
        Err(e) if opts.detector == DetectorChoice::Auto && e.to_string().starts_with(crate::detect::run::NO_PERSON) => {
            events.message(&format!("{e}: tracking without keypoints"));
            return Ok(opts);
        }
        r => r?,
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
    let pictures = dir.join(VIDEOS).is_dir() || dir.join(IMAGES).is_dir();
    match opts.detector {
        DetectorChoice::None => false,
        DetectorChoice::Builtin => pictures,
        DetectorChoice::Auto => match opts.load.source {
            Source::Auto => pictures && !dir.join(SILHOUETTES).is_dir(),
            Source::Masks => false,
            Source::Images | Source::Videos => pictures,
        },
    }
}
