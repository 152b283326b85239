//! One take, start to finish: load the capture, track it, write the output set. `track`, `batch`
//! and an embedding program all call [`track_take`].
//!
//! The output folder holds one set (`poses.json`, the exports of [`crate::export::FILES`], and
//! `overlays/` when asked for), written into a staging folder and moved into place together
//! ([`crate::outdir`]). Finished frames go to a checkpoint as they complete
//! ([`crate::checkpoint`]); [`TakeOptions::resume`] goes on from an interrupted run's last one.

use crate::backend::Backend;
use crate::body::{BodyDims, BodyModel};
use crate::capture::{Capture, LoadOptions};
use crate::checkpoint::Checkpoint;
use crate::cpu::CpuBackend;
use crate::error::{Error, Result};
use crate::offsets::OffsetChoice;
use crate::outdir::OutDir;
use crate::pso::PsoConfig;
use crate::record::{FrameResult, TrackResult, ViewFit};
use crate::select::Choice;
use crate::track::Tracker;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which backend runs the PSO, and how the Vulkan one is set up.
#[derive(Debug, Clone)]
pub struct BackendSpec {
    pub choice: Choice,
    pub context: crate::vulkan::ContextOptions,
    /// PSO iterations per GPU submission.
    pub batch: u32,
}

impl Default for BackendSpec {
    fn default() -> Self {
        BackendSpec { choice: Choice::Auto, context: Default::default(), batch: crate::vulkan::backend::DEFAULT_BATCH }
    }
}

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
    /// `keypoints`.
    pub refine_cameras: bool,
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
            force: false,
            resume: false,
            backend: BackendSpec::default(),
            markers: Default::default(),
            keypoints: None,
            refine_cameras: false,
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
fn output_names(overlays: bool, refined: bool) -> Vec<&'static str> {
    let mut v = vec!["poses.json"];
    v.extend(crate::export::FILES);
    if refined {
        v.push(REFINED_CALIBRATION);
    }
    if overlays {
        v.push("overlays");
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
        None if own.is_file() => Some(BodyDims::load(&own)?),
        None => None,
    })
}

/// The capture's load options of a take: `opts.load`, with the person of `opts.keypoints` left
/// out of a background learnt from the recording unless `opts.load.person` names other keypoints.
pub fn load_options(opts: &TakeOptions) -> LoadOptions {
    LoadOptions { person: opts.load.person.clone().or_else(|| opts.keypoints.clone()), ..opts.load.clone() }
}

/// The capture in `capture_dir` loaded by `load`, with the keypoints in `keypoints` (where
/// given; their summary goes to `events`), and each camera's keypoint layout (`None` without
/// keypoints). No time offsets are applied yet.
pub fn load_with_keypoints(
    capture_dir: &Path,
    load: &LoadOptions,
    keypoints: Option<&Path>,
    events: &mut dyn Events,
) -> Result<(Capture, Option<Vec<Option<crate::keypoints::Layout>>>)> {
    let mut capture = Capture::load_with(capture_dir, load)?;
    let Some(dir) = keypoints else { return Ok((capture, None)) };
    let loaded = crate::keypoints::load(dir, &capture.cameras, &capture.frame_names)?;
    let names: Vec<String> = capture.cameras.iter().map(|c| c.name.clone()).collect();
    for line in loaded.summary(&names) {
        events.message(&line);
    }
    let layouts = loaded.cameras.iter().map(|c| c.2).collect();
    capture.keypoints = Some(std::sync::Arc::new(loaded.keypoints));
    Ok((capture, Some(layouts)))
}

/// What the poses of a run depend on, as the checkpoint's fingerprint: a resumed run must have
/// the same.
fn fingerprint(capture_dir: &Path, opts: &TakeOptions, dims: &BodyDims) -> String {
    let dir = capture_dir.canonicalize().unwrap_or_else(|_| capture_dir.to_path_buf());
    format!(
        "capture {}; frames {:?}; cameras {:?}; units {:?}; source {:?}; segment {:?}; offsets {:?}; pso {:?}; levels {}; body {:?}; keypoints {:?}; person {:?}; refine cameras {}",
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
        opts.refine_cameras
    )
}

/// Fails if the Vulkan validation layers reported anything during the run.
pub fn check_validation(backend: &dyn Backend) -> Result<()> {
    let n = backend.validation_messages();
    match n.first() {
        None => Ok(()),
        Some(first) => Err(Error::Usage(format!("the Vulkan validation layers reported {} messages; the first: {first}", n.len()))),
    }
}

/// Tracks the capture in `capture_dir` and writes its output set into `out`.
pub fn track_take(capture_dir: &Path, out: &Path, opts: &TakeOptions, events: &mut dyn Events) -> Result<TakeReport> {
    if let Some(f) = opts.fps {
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::Usage(format!("fps {f}: must be a positive number")));
        }
    }
    opts.cfg.validate().map_err(Error::Usage)?;
    if opts.refine_cameras && opts.keypoints.is_none() {
        return Err(Error::Usage("--refine-cameras refines the cameras from 2-D keypoints: give them with --keypoints DIR".into()));
    }
    if opts.resume && opts.force {
        return Err(Error::Usage("--resume goes on with an interrupted run, --force starts again: give one".into()));
    }
    // --out is checked (made, writable, not in use by another run) before any work, and before
    // its checkpoint is read: a live run's checkpoint is not an interrupted one.
    let outdir = OutDir::open(out)?;
    let interrupted = Checkpoint::exists(out);
    if opts.resume && !interrupted {
        return Err(Error::invalid(out, "no interrupted run to resume here (no checkpoint)"));
    }
    if interrupted && !opts.resume && !opts.force {
        return Err(Error::invalid(out, "holds an interrupted run: pass --resume to go on with it, or --force to start again"));
    }
    if !opts.resume && !opts.force {
        for name in output_names(opts.overlays, opts.refine_cameras) {
            let p = out.join(name);
            if p.exists() {
                return Err(Error::invalid(&p, "already exists (pass --force to replace it)"));
            }
        }
    }
    let t_load = Instant::now();
    let file_dims = body_file(capture_dir, opts.body.as_deref())?;
    // Before the offsets: the search uses the keypoints where there are any, and `apply` moves them.
    let (mut capture, layouts) = load_with_keypoints(capture_dir, &load_options(opts), opts.keypoints.as_deref(), events)?;
    if let Some(found) = crate::offsets::resolve(&capture, &opts.offsets)? {
        events.message(&crate::offsets::describe(&capture, &found));
        capture = crate::offsets::apply(&capture, &found)?;
    }
    let cameras_refined = if opts.refine_cameras { refine_cameras(&mut capture, capture_dir, events) } else { None };
    // After the refinement: the keypoints are triangulated with the cameras tracked with.
    let (dims, body_measured) = match (file_dims, capture.keypoints.as_ref().filter(|_| opts.measure_body)) {
        (Some(d), _) => (d, None),
        (None, None) => (BodyDims::default(), None),
        (None, Some(k)) => {
            let (d, measured) = crate::keypoints::measure::measure(BodyDims::default(), &capture.cameras, k);
            events.message(&format!("body measured from the keypoints (standing height {:.2} m):", d.height()));
            for line in crate::keypoints::measure::describe(&measured) {
                events.message(&format!("  {line}"));
            }
            (d, Some(measured))
        }
    };
    let (dims, shape_fit) = match body_measured.is_some() && opts.fit_shape {
        true => fit_shape(&capture, dims, opts, events)?,
        false => (dims, None),
    };
    let settings = fingerprint(capture_dir, opts, &dims);
    let keypoints_used = capture.keypoints.as_ref().zip(layouts).map(|(k, layouts)| {
        let seen = k.frames_seen(capture.cameras.len());
        capture
            .cameras
            .iter()
            .zip(seen)
            .zip(layouts)
            .map(|((cam, frames), l)| crate::record::KeypointsUsed {
                camera: cam.name.clone(),
                frames,
                layout: l.map(|l| l.name().to_string()),
            })
            .collect::<Vec<_>>()
    });
    for w in crate::capture::calibration_warnings(&capture.cameras) {
        events.message(&format!("warning: {}: {w}", capture_dir.join("calibration.toml").display()));
    }
    for w in crate::capture::silhouette_warnings(&capture) {
        events.message(&format!("warning: {}: {w}", capture_dir.display()));
    }
    let load_s = t_load.elapsed().as_secs_f64();
    let done = if opts.resume { Checkpoint::load(out, &settings, capture.num_frames())? } else { Vec::new() };
    for (f, name) in done.iter().zip(&capture.frame_names) {
        if &f.frame != name {
            let what = format!("frame {} of the checkpoint is not the capture's {name}", f.frame);
            return Err(Error::invalid(out.join(crate::checkpoint::FILE), what));
        }
    }
    let done = crate::track::whole_window(&opts.cfg, None, capture.num_frames(), done);
    let resumed = done.len();

    let t_track = Instant::now();
    let model = BodyModel::new(dims, opts.levels);
    let opened = crate::select::open(opts.backend.choice, &opts.backend.context, &model, &capture.cameras, opts.cfg, opts.backend.batch)?;
    events.message(&opened.why);
    let mut backend = opened.backend;
    // Made once tracking can start, so that a run that fails before leaves no checkpoint.
    let mut checkpoint = Checkpoint::create(out, &settings, &done)?;
    let mut tracker = Tracker { backend: backend.as_mut(), skeleton: model.skeleton.clone(), cfg: opts.cfg, levels: opts.levels };
    events.start(capture.num_frames(), resumed);
    let mut result = tracker.track_resumed(&capture, None, done, |d, t, r| {
        checkpoint.append(r)?;
        events.frame(d, t, r);
        Ok(())
    })?;
    check_validation(backend.as_ref())?;
    let (fits, warnings) = view_check(&capture, &model, opts.cfg, &result)?;
    // The load's warnings already name the frames a camera is left out of; poses.json keeps the count.
    let line: Vec<String> = fits
        .iter()
        .map(|v| {
            let cut = if v.cut > 0 { format!(" (cut by the border in {} frames, down-weighted)", v.cut) } else { String::new() };
            format!("{} {}{cut}", v.camera, v.iou.map_or("-".to_string(), |x| format!("{x:.2}")))
        })
        .collect();
    events.message(&format!(
        "model-to-silhouette IoU per camera ({} frames checked): {}",
        fits.iter().map(|v| v.frames).max().unwrap_or(0),
        line.join(", ")
    ));
    for w in warnings {
        events.message(&format!("warning: {}: {w}", capture_dir.display()));
    }
    result.view_fit = Some(fits);
    result.keypoints = keypoints_used;
    result.cameras_refined = cameras_refined;
    result.body_measured = body_measured;
    result.shape_fit = shape_fit;
    let track_s = t_track.elapsed().as_secs_f64();

    let t_write = Instant::now();
    if let Some(fps) = opts.fps {
        result.fps = fps;
    }
    let staging = outdir.staging()?;
    let json = serde_json::to_vec_pretty(&result).map_err(|e| Error::Usage(format!("poses.json: {e}")))?;
    crate::error::write_atomic(&staging.join("poses.json"), &json)?;
    crate::export::write_all(&result, &staging, opts.markers)?;
    if result.cameras_refined.is_some() {
        crate::camera::calibration::save(&staging.join(REFINED_CALIBRATION), &capture.cameras)?;
    }
    if opts.overlays {
        write_overlays(&capture, &model, opts.cfg, &result, &staging.join("overlays"))?;
    }
    // A run that replaces an earlier one (--force, or --resume of one that did) leaves none of
    // the earlier set behind: an overlays/ or a refined calibration this run does not write
    // would belong to other poses.
    let all = output_names(true, true);
    let written = output_names(opts.overlays, result.cameras_refined.is_some());
    let stale: Vec<&str> = if opts.force || opts.resume { all.into_iter().filter(|n| !written.contains(n)).collect() } else { Vec::new() };
    outdir.commit_replacing(&stale)?;
    checkpoint.remove()?;
    let write_s = t_write.elapsed().as_secs_f64();
    Ok(TakeReport { result, resumed, load_s, track_s, write_s })
}

/// The measured body `dims` with its build and head fitted to the silhouettes ([`crate::fit::SHAPE`]):
/// the take's first [`crate::fit::SHAPE_FRAMES`] tracked with `dims`, then each group scaled to
/// explain their silhouettes best in those poses.
fn fit_shape(
    capture: &Capture,
    dims: BodyDims,
    opts: &TakeOptions,
    events: &mut dyn Events,
) -> Result<(BodyDims, Option<crate::record::ShapeFit>)> {
    let few = capture.first(crate::fit::SHAPE_FRAMES);
    let model = BodyModel::new(dims, opts.levels);
    let opened = crate::select::open(opts.backend.choice, &opts.backend.context, &model, &capture.cameras, opts.cfg, opts.backend.batch)?;
    let mut backend = opened.backend;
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
    events: &mut dyn Events,
) -> Option<Vec<crate::keypoints::refine::CameraChange>> {
    match crate::keypoints::refine::refine(&capture.cameras, capture.keypoints.as_ref()?) {
        Ok((cams, changes)) => {
            events.message("cameras refined from the keypoints:");
            for line in crate::keypoints::refine::describe(&changes) {
                events.message(&format!("  {line}"));
            }
            capture.cameras = cams;
            Some(changes)
        }
        Err(why) => {
            events.message(&format!("warning: {}: cameras not refined: {why}", capture_dir.join("calibration.toml").display()));
            None
        }
    }
}

/// Frames the view check renders (spread over the take): a bound on its cost for long takes.
pub const VIEW_CHECK_FRAMES: usize = 50;

/// How well the tracked model explains each camera's silhouettes: the mean IoU of the model's
/// silhouette with the observed one, over up to [`VIEW_CHECK_FRAMES`] fitted frames spread over the
/// take (the model rendered on the CPU), and the warnings that follow from it: a camera whose
/// silhouettes the model never overlaps (its calibration is wrong, or it is another camera's),
/// which the fitness alone does not tell as long as the other views fit.
pub fn view_check(capture: &Capture, model: &BodyModel, cfg: PsoConfig, r: &TrackResult) -> Result<(Vec<ViewFit>, Vec<String>)> {
    let fitted: Vec<usize> = (0..r.frames.len()).filter(|&f| !r.frames[f].carried).collect();
    if fitted.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let step = fitted.len().div_ceil(VIEW_CHECK_FRAMES);
    let sample: Vec<usize> = fitted.iter().copied().step_by(step).collect();
    let cpu = CpuBackend::new(model.clone(), &capture.cameras, cfg);
    let n = capture.cameras.len();
    let (mut seen, mut iou) = (vec![0usize; n], vec![0f64; n]);
    for &f in &sample {
        let views = capture.views(f)?;
        for (v, m) in cpu.render(&r.frames[f].pose).iter().enumerate() {
            let obs = &views[v];
            if obs.count() > 0 {
                seen[v] += 1;
                iou[v] += m.iou(obs);
            }
        }
    }
    let mut left_out = vec![0usize; n];
    for f in 0..r.frames.len() {
        for (v, &z) in capture.silhouettes.counts(f).iter().enumerate() {
            left_out[v] += (z == 0) as usize;
        }
    }
    let fits = (0..n)
        .map(|v| ViewFit {
            camera: capture.cameras[v].name.clone(),
            frames: seen[v],
            iou: (seen[v] > 0).then(|| iou[v] / seen[v] as f64),
            left_out: left_out[v],
            cut: r.frames.iter().filter(|f| f.cut.contains(&(v as u32))).count(),
        })
        .collect();
    // An IoU summing to 0 over the frames is a model that never overlaps the silhouette.
    let lost: Vec<usize> = (0..n).filter(|&v| seen[v] > 0 && iou[v] == 0.0).collect();
    if lost.len() == seen.iter().filter(|&&n| n > 0).count() {
        let w = format!(
            "the tracked model overlaps no camera's silhouette ({} frames checked): the tracker never found the subject \
             (check the calibration's units and the silhouettes)",
            sample.len()
        );
        return Ok((fits, vec![w]));
    }
    let warnings = lost
        .iter()
        .map(|&v| {
            format!(
                "camera `{}`: the tracked model never overlaps its silhouette ({} frames checked); its calibration looks wrong \
                 (leave it out with --cameras, or check it)",
                capture.cameras[v].name, seen[v]
            )
        })
        .collect();
    Ok((fits, warnings))
}

/// overlays/<camera>/<frame>.png for every tracked frame (the model rendered on the CPU), over the
/// camera images or video frames where the capture has them.
fn write_overlays(capture: &Capture, model: &BodyModel, cfg: PsoConfig, r: &TrackResult, dir: &Path) -> Result<()> {
    let cpu = CpuBackend::new(model.clone(), &capture.cameras, cfg);
    for (f, fr) in r.frames.iter().enumerate() {
        let masks = cpu.render(&fr.pose);
        let joints: Vec<glam::Vec3> = fr.joints.iter().map(|j| glam::Vec3::from_array(*j)).collect();
        let views = capture.views(f)?;
        for (v, (cam, obs)) in capture.cameras.iter().zip(views.iter()).enumerate() {
            let cdir = dir.join(&cam.name);
            std::fs::create_dir_all(&cdir).map_err(|e| Error::io(&cdir, e))?;
            let picture = capture.picture(f, v)?;
            let img = crate::overlay::overlay(cam, obs, &masks[v], &joints, picture.as_deref());
            crate::error::write_atomic(&cdir.join(format!("{}.png", fr.frame)), &crate::overlay::png_bytes(&img))?;
        }
    }
    Ok(())
}
