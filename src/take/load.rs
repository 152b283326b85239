//! The take's capture, and what is known of it before tracking: its keypoints, the cameras' time
//! offsets, the cameras refined from the keypoints, the subject's body (a file's, or measured from
//! the keypoints and fitted to the first frames' silhouettes), and the load's warnings.

use super::{check_validation, Events, TakeOptions};
use crate::body::{BodyDims, BodyModel};
use crate::capture::{Capture, LoadOptions};
use crate::error::Result;
use crate::keypoints::measure::Measured;
use crate::keypoints::refine::{CameraChange, LabFrame};
use crate::record::{KeypointsUsed, ShapeFit, TrackResult};
use crate::track::Tracker;
use std::path::Path;

/// A loaded take: the capture as it is tracked (offsets applied, cameras refined), the body it is
/// tracked with, the checkpoint's fingerprint of both, and what poses.json records of how they
/// came about.
pub(super) struct Loaded {
    pub capture: Capture,
    pub dims: BodyDims,
    /// What the poses depend on ([`fingerprint`]): a resumed run must have the same.
    pub settings: String,
    keypoints_used: Option<Vec<KeypointsUsed>>,
    cameras_refined: Option<(Vec<CameraChange>, LabFrame)>,
    body_measured: Option<Vec<Measured>>,
    shape_fit: Option<ShapeFit>,
}

impl Loaded {
    /// Records in `result` how the capture and the body came about.
    pub fn annotate(&mut self, result: &mut TrackResult) {
        result.keypoints = self.keypoints_used.take();
        (result.cameras_refined, result.lab_frame) = self.cameras_refined.take().unzip();
        result.body_measured = self.body_measured.take();
        result.shape_fit = self.shape_fit.take();
    }
}

/// Loads the take in `capture_dir` as `opts` ask, the lines for the user to `events`.
pub(super) fn load(capture_dir: &Path, opts: &TakeOptions, events: &mut dyn Events) -> Result<Loaded> {
    let file_dims = body_file(capture_dir, opts.body.as_deref())?;
    // Before the offsets: the search uses the keypoints where there are any, and `apply` moves them.
    let loaded = crate::capture::load_with_keypoints(capture_dir, &load_options(opts), opts.keypoints.as_deref())?;
    for line in &loaded.summary {
        events.message(line);
    }
    let (mut capture, layouts) = (loaded.capture, loaded.layouts);
    if let Some(found) = crate::offsets::resolve(&capture, &opts.offsets)? {
        events.message(&crate::offsets::describe(&capture, &found));
        capture = crate::offsets::apply(&capture, &found)?;
    }
    let cameras_refined = if opts.refine_cameras { refine_cameras(&mut capture, capture_dir, opts.lab_frame, events) } else { None };
    // After the refinement: the keypoints are triangulated with the cameras tracked with.
    let (dims, body_measured) = match file_dims {
        Some(d) => (d, None),
        None => measure_body(&capture, opts.measure_body, events),
    };
    let (dims, shape_fit) = match body_measured.is_some() && opts.fit_shape {
        true => fit_shape(&capture, dims, opts, events)?,
        false => (dims, None),
    };
    let settings = fingerprint(capture_dir, opts, &dims);
    let keypoints_used = keypoints_used(&capture, layouts);
    warn(&capture, capture_dir, opts.load.units, events);
    Ok(Loaded { capture, dims, settings, keypoints_used, cameras_refined, body_measured, shape_fit })
}

/// The adult default, with its limbs, widths and trunk measured from the capture's keypoints
/// where there are any and `measure` (`keypoints::measure`).
fn measure_body(capture: &Capture, measure: bool, events: &mut dyn Events) -> (BodyDims, Option<Vec<Measured>>) {
    let Some(k) = capture.keypoints.as_ref().filter(|_| measure) else { return (BodyDims::default(), None) };
    let (d, measured) = crate::keypoints::measure::measure(BodyDims::default(), &capture.cameras, k);
    events.message(&format!("body measured from the keypoints (standing height {:.2} m):", d.height()));
    for line in crate::keypoints::measure::describe(&measured) {
        events.message(&format!("  {line}"));
    }
    (d, Some(measured))
}

/// Per camera, the frames whose keypoints held a detection and the layout read (`None` without
/// keypoints).
fn keypoints_used(capture: &Capture, layouts: Option<Vec<Option<crate::keypoints::Layout>>>) -> Option<Vec<KeypointsUsed>> {
    let (k, layouts) = capture.keypoints.as_ref().zip(layouts)?;
    let seen = k.frames_seen(capture.cameras.len());
    let used = capture.cameras.iter().zip(seen).zip(layouts);
    Some(
        used.map(|((cam, frames), l)| KeypointsUsed { camera: cam.name.clone(), frames, layout: l.map(|l| l.name().to_string()) })
            .collect(),
    )
}

/// The load's warnings about the calibration and the silhouettes, to `events`.
fn warn(capture: &Capture, capture_dir: &Path, units: crate::capture::Units, events: &mut dyn Events) {
    for w in crate::capture::calibration_warnings(&capture.cameras, units) {
        events.message(&format!("warning: {}: {w}", calibration_path(capture_dir).display()));
    }
    for w in crate::capture::silhouette_warnings(capture) {
        events.message(&format!("warning: {}: {w}", capture_dir.display()));
    }
}

/// The body of a capture: `body`, else the capture's own body.toml, else the default.
pub fn body_for(capture: &Path, body: Option<&Path>) -> Result<BodyDims> {
    Ok(body_file(capture, body)?.unwrap_or_default())
}

/// The body file's body of a capture: `body`, else the capture's own body.toml; `None` where
/// there is neither.
fn body_file(capture: &Path, body: Option<&Path>) -> Result<Option<BodyDims>> {
    let own = capture.join("body.toml");
    Ok(match body {
        Some(b) => Some(BodyDims::load(b)?),
        // Anything under its name is read, so that a folder or a FIFO there is an error that
        // names it, not a body silently left out.
        None if own.exists() => Some(BodyDims::load(&own)?),
        None => None,
    })
}

/// The capture's load options of a take: `opts.load`, with the person of `opts.keypoints` left
/// out of a background learnt from the recording unless `opts.load.person` names other keypoints.
pub fn load_options(opts: &TakeOptions) -> LoadOptions {
    LoadOptions { person: opts.load.person.clone().or_else(|| opts.keypoints.clone()), ..opts.load.clone() }
}

/// What the poses of a run depend on, as the checkpoint's fingerprint: a resumed run must have
/// the same.
fn fingerprint(capture_dir: &Path, opts: &TakeOptions, dims: &BodyDims) -> String {
    let dir = capture_dir.canonicalize().unwrap_or_else(|_| capture_dir.to_path_buf());
    format!(
        "capture {}; frames {:?}; cameras {:?}; units {:?}; source {:?}; segment {:?}; offsets {:?}; pso {:?}; levels {}; body {:?}; keypoints {:?}; person {:?}; refine cameras {} onto the {}",
        dir.display(),
        opts.load.frames,
        opts.load.cameras,
        opts.load.units,
        opts.load.source,
        opts.load.segment,
        opts.offsets,
        opts.cfg,
        opts.levels,
        dims,
        opts.keypoints,
        load_options(opts).person,
        opts.refine_cameras,
        opts.lab_frame.name()
    )
}

/// The measured body `dims` with its build and head fitted to the silhouettes ([`crate::fit::SHAPE`]):
/// the take's first [`crate::fit::SHAPE_FRAMES`] tracked with `dims`, then each group scaled to
/// explain their silhouettes best in those poses.
fn fit_shape(capture: &Capture, dims: BodyDims, opts: &TakeOptions, events: &mut dyn Events) -> Result<(BodyDims, Option<ShapeFit>)> {
    let few = capture.first(crate::fit::SHAPE_FRAMES);
    let model = BodyModel::new(dims, opts.levels);
    let mut backend = opts.backend.open(&model, &capture.cameras, opts.cfg)?.backend;
    let mut tracker = Tracker { backend: backend.as_mut(), skeleton: model.skeleton.clone(), cfg: opts.cfg, levels: opts.levels };
    let r = tracker.track(&few, |_, _, _| {})?;
    check_validation(backend.as_ref())?;
    let fitted: Vec<usize> = (0..r.frames.len()).filter(|&f| !r.frames[f].carried).collect();
    if fitted.is_empty() {
        events.message("build and head not fitted: no view sees the subject in the first frames");
        return Ok((dims, None));
    }
    let poses: Vec<_> = fitted.iter().map(|&f| r.frames[f].pose).collect();
    let views = fitted.iter().map(|&f| Ok(few.views(f)?.into_owned())).collect::<Result<Vec<_>>>()?;
    let (fit, shape, _) = crate::fit::fit_scales_posed(&capture.cameras, &views, &poses, dims, &crate::fit::SHAPE, opts.levels, opts.cfg)?;
    events.message(&shape.describe());
    Ok((fit, Some(shape)))
}

/// The capture's cameras refined from its keypoints (after the time offsets, so that each frame's
/// keypoints are of one instant), with a line per camera for the user. A refinement that cannot be
/// done or is refused leaves the calibration as it is, with a warning: the run goes on.
fn refine_cameras(
    capture: &mut Capture,
    capture_dir: &Path,
    anchor: crate::keypoints::refine::Anchor,
    events: &mut dyn Events,
) -> Option<(Vec<CameraChange>, LabFrame)> {
    match crate::keypoints::refine::refine(&capture.cameras, capture.keypoints.as_ref()?, anchor) {
        Ok(r) => {
            events.message("cameras refined from the keypoints, in the lab's frame (the residual per camera):");
            for line in crate::keypoints::refine::describe(&r.changes) {
                events.message(&format!("  {line}"));
            }
            events.message(&format!(
                "  the refined rig brought back onto the calibration: scale {:.4}, turned {:.2}°, the subject shifted {:.1} cm, cameras moved {:.1} cm on average",
                r.lab.scale,
                r.lab.turned_deg,
                r.lab.subject_shift_m * 100.0,
                r.lab.moved_m * 100.0
            ));
            capture.cameras = r.cameras;
            Some((r.changes, r.lab))
        }
        Err(why) => {
            events.message(&format!("warning: {}: cameras not refined: {why}", calibration_path(capture_dir).display()));
            None
        }
    }
}

/// The capture's calibration file, for warnings (it was read, so it is there).
fn calibration_path(capture_dir: &Path) -> std::path::PathBuf {
    crate::capture::project::calibration_file(capture_dir).map_or_else(|_| capture_dir.join("calibration.toml"), |f| f.path().to_path_buf())
}
