//! The demo, start to finish: the built-in walk filmed as camera images over a textured studio
//! (with a lighting change, a shadow and sensor noise, and empty-studio plates), segmented and
//! tracked as a take ([`crate::take`]), scored against its ground truth and drawn. What
//! `vk-posetrack demo` runs; its settings are [`DemoOptions::default`]'s.

use crate::capture::{LoadOptions, Source};
use crate::error::{Error, Result};
use crate::eval::Evaluation;
use crate::synth::SynthConfig;
use crate::take::{Events, TakeOptions, TakeReport};
use std::path::{Path, PathBuf};

/// The frames of the built-in walk (at 25 fps) the demo films by default.
pub const FRAMES: std::ops::Range<usize> = 0..10;

/// What the demo films and how it tracks it.
#[derive(Debug, Clone)]
pub struct DemoOptions {
    /// The capture to film (the built-in walk, [`FRAMES`], with camera images and plates).
    pub synth: SynthConfig,
    /// How the take is tracked (from the segmented camera images, with overlays and the viewer).
    pub take: TakeOptions,
}

impl Default for DemoOptions {
    fn default() -> Self {
        DemoOptions {
            synth: SynthConfig { frames: Some(FRAMES), images: true, ..SynthConfig::default() },
            take: TakeOptions {
                load: LoadOptions { source: Source::Images, ..LoadOptions::default() },
                overlays: true,
                view: Some(crate::view::ViewOptions::default()),
                ..TakeOptions::default()
            },
        }
    }
}

/// A finished demo: where its parts are and what they measured.
pub struct Demo {
    /// `OUT/capture`, with the frames filmed; `OUT/run`, the take's output set.
    pub capture: PathBuf,
    pub frames: usize,
    /// DOF values of the clip that lay outside the anatomical bounds and were clamped.
    pub clamped: usize,
    pub run: PathBuf,
    pub take: TakeReport,
    /// The run against the capture's ground truth.
    pub evaluation: Evaluation,
    /// `OUT/plots`: the error per joint and per frame.
    pub plots: Vec<PathBuf>,
}

/// Films, tracks, scores and draws the demo into `out`, which must not exist; the take's lines
/// go to `events`.
pub fn run(out: &Path, opts: &DemoOptions, events: &mut dyn Events) -> Result<Demo> {
    if out.exists() {
        return Err(Error::invalid(out, "already exists; choose another `out`"));
    }
    let capture = out.join("capture");
    let (frames, clamped) = crate::synth::write_capture(&opts.synth, &capture, |_, _| {})?;
    let run = out.join("run");
    let take = crate::take::track_take(&capture, &run, &opts.take, events)?;
    let (evaluation, _) = crate::eval::evaluate_paths(std::slice::from_ref(&run), &capture, false)?;
    let plots = crate::plot::write_plots(&evaluation, &out.join("plots"), false)?;
    Ok(Demo { capture, frames, clamped, run, take, evaluation, plots })
}
