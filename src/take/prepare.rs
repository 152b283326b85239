//! Before any work: the options that contradict each other, and the output folder (made,
//! writable, not in use by another run, and holding nothing this run would replace unasked).

use super::{output_names, TakeOptions};
use crate::checkpoint::Checkpoint;
use crate::error::{Error, Result};
use crate::outdir::OutDir;
use std::path::Path;

/// The output folder `out`, opened for this run once `opts` are found consistent.
pub(super) fn prepare(capture_dir: &Path, out: &Path, opts: &TakeOptions) -> Result<OutDir> {
    check_options(capture_dir, opts)?;
    // `out` is checked before its checkpoint is read: a live run's checkpoint is not an
    // interrupted one.
    let outdir = OutDir::open(out)?;
    let interrupted = Checkpoint::exists(out);
    if opts.resume && !interrupted {
        return Err(Error::invalid(out, "no interrupted run to resume here (no checkpoint)"));
    }
    if interrupted && !opts.resume && !opts.force {
        return Err(Error::invalid(out, "holds an interrupted run: pass `resume` to go on with it, or `force` to start again"));
    }
    if !opts.resume && !opts.force {
        for name in output_names(opts.overlays, opts.refine_cameras, opts.view.is_some()) {
            let p = out.join(name);
            if p.exists() {
                return Err(Error::invalid(&p, "already exists (pass `force` to replace it)"));
            }
        }
    }
    Ok(outdir)
}

/// The settings each valid, and none asking for what another rules out.
fn check_options(capture_dir: &Path, opts: &TakeOptions) -> Result<()> {
    // Before anything of the capture is read (the calibration, for the detector's choice).
    crate::error::links_stay_inside(capture_dir, 3)?;
    if let Some(v) = &opts.view {
        v.check()?;
    }
    if let Some(k) = &opts.keypoints {
        crate::error::links_stay_inside(k, 2)?;
    }
    if let Some(f) = opts.fps {
        crate::limits::fps(f).map_err(|e| Error::Usage(format!("`fps` {e}")))?;
    }
    opts.cfg.validate().map_err(Error::Usage)?;
    // Even where masks are given and nothing is segmented: a setting that is not a number is a
    // mistake to name, not one to ignore.
    opts.load.segment.validate().map_err(Error::Usage)?;
    if opts.refine_cameras && opts.keypoints.is_none() && !crate::detect::runs(capture_dir, &opts.load, opts.detector) {
        return Err(Error::Usage("`refine_cameras` refines the cameras from 2-D keypoints: give them with `keypoints` DIR".into()));
    }
    if opts.resume && opts.force {
        return Err(Error::Usage("`resume` goes on with an interrupted run, `force` starts again: give one".into()));
    }
    Ok(())
}
