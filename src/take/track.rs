//! The tracking step: the frames an interrupted run finished (its checkpoint), the backend, and
//! the tracker over the capture, each finished frame appended to the checkpoint.

use super::load::Loaded;
use super::{Events, TakeOptions};
use crate::backend::Backend;
use crate::body::BodyModel;
use crate::checkpoint::Checkpoint;
use crate::error::{Error, Result};
use crate::record::{FrameResult, TrackResult};
use crate::track::Tracker;
use std::path::Path;

/// The frames of an interrupted run in `out` to go on from (none unless `opts.resume`), checked
/// against the capture's frames; a part of the first frames' window is redone
/// ([`crate::track::whole_window`]).
pub(super) fn resumed(out: &Path, loaded: &Loaded, opts: &TakeOptions) -> Result<Vec<FrameResult>> {
    let capture = &loaded.capture;
    let done = if opts.resume { Checkpoint::load(out, &loaded.settings, capture.num_frames())? } else { Vec::new() };
    for (f, name) in done.iter().zip(&capture.frame_names) {
        if &f.frame != name {
            let what = format!("frame {} of the checkpoint is not the capture's {name}", f.frame);
            return Err(Error::invalid(out.join(crate::checkpoint::FILE), what));
        }
    }
    Ok(crate::track::whole_window(&opts.cfg, None, capture.num_frames(), done))
}

/// Tracks the loaded capture with `model` after the frames `done`, on the backend `opts` ask
/// for; returns the run and its checkpoint, which the caller removes once the outputs are in.
pub(super) fn track(
    loaded: &Loaded,
    model: &BodyModel,
    out: &Path,
    done: Vec<FrameResult>,
    opts: &TakeOptions,
    events: &mut dyn Events,
) -> Result<(TrackResult, Checkpoint)> {
    let capture = &loaded.capture;
    let opened = opts.backend.open(model, &capture.cameras, opts.cfg)?;
    events.message(&opened.why);
    let mut backend = opened.backend;
    // Made once tracking can start, so that a run that fails before leaves no checkpoint.
    let mut checkpoint = Checkpoint::create(out, &loaded.settings, &done)?;
    let mut tracker = Tracker { backend: backend.as_mut(), skeleton: model.skeleton.clone(), cfg: opts.cfg, levels: opts.levels };
    events.start(capture.num_frames(), done.len());
    let result = tracker.track_resumed(capture, None, done, |d, t, r| {
        checkpoint.append(r)?;
        events.frame(d, t, r);
        Ok(())
    })?;
    check_validation(backend.as_ref())?;
    Ok((result, checkpoint))
}

/// Fails if the Vulkan validation layers reported anything during the run.
pub fn check_validation(backend: &dyn Backend) -> Result<()> {
    let n = backend.validation_messages();
    match n.first() {
        None => Ok(()),
        Some(first) => Err(Error::Usage(format!("the Vulkan validation layers reported {} messages; the first: {first}", n.len()))),
    }
}
