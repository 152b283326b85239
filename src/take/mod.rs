//! One take, start to finish: load the capture, track it, write the output set. `track`, `batch`
//! and an embedding program all call [`track_take`], whose steps are rooms of their own:
//! `prepare` (the options and the output folder, before any work), `load` (the capture, its
//! keypoints, offsets, cameras and body), `track` (the tracker, with its checkpoint), `check`
//! (how well the model explains each camera) and `write` (the output set).
//!
//! The output folder holds one set (`poses.json`, the exports of [`crate::export::FILES`], and
//! `overlays/` and the viewer page `view.html` when asked for), written into a staging folder and moved into place together
//! ([`crate::outdir`]). Finished frames go to a checkpoint as they complete
//! ([`crate::checkpoint`]); [`TakeOptions::resume`] goes on from an interrupted run's last one.

mod check;
mod detect;
pub mod export;
mod load;
mod prepare;
pub mod segment;
mod summary;
mod track;
pub mod view;
mod write;

pub use summary::TakeSummary;

pub use check::{view_check, VIEW_CHECK_FRAMES};
pub use load::{body_for, load_options};
pub use track::check_validation;

use crate::body::BodyModel;
use crate::capture::LoadOptions;
use crate::checkpoint::Checkpoint;
use crate::error::Result;
use crate::offsets::OffsetChoice;
use crate::pso::PsoConfig;
use crate::record::{FrameResult, TrackResult};
use crate::select::BackendSpec;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Everything a take's run depends on besides the capture and the output folder.
#[derive(Debug, Clone)]
pub struct TakeOptions {
    pub load: LoadOptions,
    pub offsets: OffsetChoice,
    pub cfg: PsoConfig,
    /// Subdivision levels of the body model.
    pub levels: u32,
    /// Body file (default: the capture's `body.toml` if present, else the adult default, measured
    /// from the keypoints where there are any and `measure_body`).
    pub body: Option<PathBuf>,
    /// Where no body file is given and there are keypoints, set the adult default's limbs, widths
    /// and trunk to what the keypoints measure (`keypoints::measure`).
    pub measure_body: bool,
    /// Then fit the measured body's build and head to the silhouettes of the take's first frames
    /// (`fit::SHAPE`, `fit::SHAPE_FRAMES`).
    pub fit_shape: bool,
    /// Frame rate written to the exports (default: the capture's).
    pub fps: Option<f64>,
    pub overlays: bool,
    /// Also write the run's viewer page ([`view::VIEW_PAGE`], `crate::view`), its pictures so.
    pub view: Option<crate::view::ViewOptions>,
    /// Replace an existing output set (and start an interrupted run again).
    pub force: bool,
    /// Go on from an interrupted run's checkpoint.
    pub resume: bool,
    pub backend: BackendSpec,
    /// The TRC's marker names and order.
    pub markers: crate::export::MarkerSet,
    /// A folder of 2-D keypoint JSON per camera (`crate::keypoints::read`), added to the fitness
    /// with weight `cfg.keypoint_weight`.
    pub keypoints: Option<PathBuf>,
    /// Refine the cameras' poses from the keypoints before tracking (`keypoints::refine`); needs
    /// `keypoints` (or the built-in detector's).
    pub refine_cameras: bool,
    /// What the refined rig is brought back onto (`keypoints::refine::Anchor`).
    pub lab_frame: crate::keypoints::refine::Anchor,
    /// Whether the built-in person detector finds the keypoints where `keypoints` is not given
    /// (`crate::detect`), into the output folder's `pose/`.
    pub detector: crate::detect::DetectorChoice,
    /// Which person the detector follows: by default the one most cameras see.
    pub person: crate::detect::Person,
    /// The smoothing of the exports (`crate::filter`; poses.json keeps the tracked poses too).
    pub filter: crate::filter::Filter,
}

impl Default for TakeOptions {
    fn default() -> Self {
        TakeOptions {
            load: LoadOptions::default(),
            offsets: OffsetChoice::default(),
            cfg: PsoConfig::default(),
            levels: crate::body::DEFAULT_LEVELS,
            body: None,
            measure_body: true,
            fit_shape: true,
            fps: None,
            overlays: false,
            view: None,
            force: false,
            resume: false,
            backend: BackendSpec::default(),
            markers: Default::default(),
            keypoints: None,
            refine_cameras: false,
            lab_frame: Default::default(),
            detector: Default::default(),
            person: Default::default(),
            filter: Default::default(),
        }
    }
}

/// What a run tells its caller as it goes (all optional).
pub trait Events {
    /// A line for the user: which backend and why, time offsets, warnings.
    fn message(&mut self, _line: &str) {}
    /// Tracking starts: `total` frames, the first `resumed` of them from a checkpoint.
    fn start(&mut self, _total: usize, _resumed: usize) {}
    /// Frame `done` of `total` is finished.
    fn frame(&mut self, _done: usize, _total: usize, _r: &FrameResult) {}
}

/// No events wanted.
impl Events for () {}

/// A finished take.
pub struct TakeReport {
    pub result: TrackResult,
    /// Frames taken from an interrupted run's checkpoint.
    pub resumed: usize,
    /// Seconds spent loading the capture (segmenting and decoding included), tracking, and
    /// writing the outputs.
    pub load_s: f64,
    pub track_s: f64,
    pub write_s: f64,
}

/// The outputs' names in the folder, the ones that exist for this run's options.
fn output_names(overlays: bool, refined: bool, view: bool) -> Vec<&'static str> {
    let mut v = vec!["poses.json"];
    v.extend(crate::export::FILES);
    if refined {
        v.push(REFINED_CALIBRATION);
    }
    if overlays {
        v.push("overlays");
    }
    if view {
        v.push(view::VIEW_PAGE);
    }
    v
}

/// The refined cameras of a run with `refine_cameras`, in the output folder (the capture's own
/// calibration is never written).
pub const REFINED_CALIBRATION: &str = "calibration.refined.toml";

/// Whether `out` holds a complete output set of a finished run (`batch` skips such takes).
pub fn is_complete(out: &Path) -> bool {
    out.join("poses.json").is_file()
        && crate::export::FILES.iter().all(|f| out.join(f).is_file())
        && !Checkpoint::exists(out)
        && !out.join(crate::outdir::STAGING).exists()
}

/// Tracks the capture in `capture_dir` and writes its output set into `out`.
pub fn track_take(capture_dir: &Path, out: &Path, opts: &TakeOptions, events: &mut dyn Events) -> Result<TakeReport> {
    opts.backend.check()?;
    let outdir = prepare::prepare(capture_dir, out, opts)?;
    let t_load = Instant::now();
    let opts = &detect::with_detector(capture_dir, out, opts, events)?;
    let mut loaded = load::load(capture_dir, opts, events)?;
    // The filter's cut-off against the frame rate before any tracking.
    let fps = opts.fps.unwrap_or_else(|| crate::track::frame_rate(&loaded.capture));
    opts.filter.check(fps).map_err(crate::Error::Usage)?;
    let load_s = t_load.elapsed().as_secs_f64();
    let done = track::resumed(out, &loaded, opts)?;
    let resumed = done.len();

    let t_track = Instant::now();
    loaded.capture.silhouettes.keep(&check::view_check_frames(loaded.capture.num_frames()));
    let model = BodyModel::new(loaded.dims, opts.levels);
    let (mut result, checkpoint) = track::track(&loaded, &model, out, done, opts, events)?;
    check::check(&loaded.capture, &model, opts.cfg, &mut result, capture_dir, events)?;
    loaded.annotate(&mut result);
    result.fps = opts.fps.unwrap_or(result.fps);
    events.message(&result.filter_with(&opts.filter)?);
    let track_s = t_track.elapsed().as_secs_f64();

    let t_write = Instant::now();
    write::write(outdir, &loaded.capture, &model, &mut result, opts)?;
    checkpoint.remove()?;
    let write_s = t_write.elapsed().as_secs_f64();
    Ok(TakeReport { result, resumed, load_s, track_s, write_s })
}
