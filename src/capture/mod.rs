//! A capture on disk: `calibration.toml` (or EasyMocap's `intri.yml` and `extri.yml`), and
//! `silhouettes/<camera>/<frame>.png` masks, `images/<camera>/<frame>.(png|jpg)` or
//! `videos/<camera>.<ext>`, the last two segmented against plates `background/<camera>/*.(png|jpg)`
//! or a background from the recording; for synthetic captures also `ground_truth.json`. Loading
//! checks every frame before anything is tracked, so that a bad capture fails at once with the
//! file and the fault named; tracking then reads the frames again one at a time.

use crate::body::skeleton::{Pose, JOINT_NAMES};
use crate::camera::{calibration, Camera};
use crate::error::{read_text, Error, Result};
use crate::segment::SegmentConfig;
use crate::silhouette::Bitmask;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod ahead;
mod files;
mod pictures;
pub mod project;
pub mod segment_take;
pub mod segmented;
pub mod silhouettes;
mod videos;
mod warnings;
mod with_keypoints;
pub mod write;

use crate::segment::person::PersonHints;
pub use files::{background_model, images_background};
use files::{check_size, frame_table, list_frames, FileKind, IMAGE_FILES, MASK_FILES};
pub use pictures::Pictures;
use segmented::{CameraFrames, Segmenter};
pub use silhouettes::Silhouettes;
use std::sync::Arc;
pub use warnings::{calibration_warnings, empty_view_warnings, silhouette_warnings};
pub use with_keypoints::{load_with_keypoints, WithKeypoints};

/// Ground truth of a synthetic capture.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GroundTruth {
    pub fps: f64,
    pub joint_names: Vec<String>,
    pub frames: Vec<TruthFrame>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TruthFrame {
    pub frame: String,
    pub pose: Pose,
    /// Joint positions in metres, in `joint_names` order.
    pub joints: Vec<[f32; 3]>,
}

impl GroundTruth {
    pub fn load(path: &Path) -> Result<GroundTruth> {
        let gt: GroundTruth =
            serde_json::from_str(&read_text(path)?).map_err(|e| Error::invalid(path, format!("not a ground-truth file: {e}")))?;
        if gt.joint_names.len() != JOINT_NAMES.len() || gt.frames.iter().any(|f| f.joints.len() != JOINT_NAMES.len()) {
            return Err(Error::invalid(path, format!("expected {} joints per frame", JOINT_NAMES.len())));
        }
        crate::limits::fps(gt.fps).map_err(|e| Error::invalid(path, format!("fps {e}")))?;
        // A joint kilometres away (or not a number) is no subject: scores of it would be NaN.
        let wild = |x: &f32| crate::limits::check(f64::from(*x), (-1e4, 1e4)).is_err();
        if let Some(f) = gt.frames.iter().position(|f| f.joints.iter().flatten().any(wild) || f.pose.iter().any(wild)) {
            return Err(Error::invalid(path, format!("frame {f}: a pose or joint value that is not a finite number within 10 km")));
        }
        Ok(gt)
    }
}

/// A loaded capture.
#[derive(Debug, Clone)]
pub struct Capture {
    pub dir: PathBuf,
    pub cameras: Vec<Camera>,
    /// Frame names (file stems), in time order.
    pub frame_names: Vec<String>,
    /// `[frame][camera]`: in memory, mask files read frame by frame, or images and videos segmented
    /// frame by frame ([`Silhouettes`]).
    pub silhouettes: Silhouettes,
    /// Where the silhouettes came from: masks, images or videos.
    pub source: Source,
    /// `images[frame][camera]`: the camera images, where the capture has them for every frame
    /// (for overlays on the pictures).
    pub images: Option<Vec<Vec<PathBuf>>>,
    pub ground_truth: Option<GroundTruth>,
    /// Frames per second where the capture says (its videos'); `None` for folders of frames.
    pub fps: Option<f64>,
    /// The cameras' time offsets applied to the frames (`crate::offsets::apply`), if any.
    pub offsets: Option<Vec<CameraOffset>>,
    /// 2-D keypoints per frame and camera, where given (`crate::keypoints::load`, before the
    /// offsets are applied: `offsets::apply` moves them with the silhouettes).
    pub keypoints: Option<Arc<crate::keypoints::Keypoints>>,
}

/// The capture's folders of per-camera frames.
pub const SILHOUETTES: &str = "silhouettes";
pub const IMAGES: &str = "images";
pub const BACKGROUND: &str = "background";
pub const VIDEOS: &str = "videos";

/// Where a capture's silhouettes come from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Source {
    /// `silhouettes/` if the capture has it, else `images/` and `background/`.
    #[default]
    Auto,
    /// The masks in `silhouettes/`.
    Masks,
    /// The images in `images/`, segmented against the plates in `background/`.
    Images,
    /// The videos in `videos/`, segmented against the plates in `background/` where there are
    /// any, else against a background from the videos themselves.
    Videos,
}

crate::choices::named_choices!(Source, "silhouette source", { Auto => "auto", Masks => "masks", Images => "images", Videos => "videos" });

/// Parses a frame range `A..B` (end exclusive).
pub fn parse_range(s: &str) -> Result<std::ops::Range<usize>, String> {
    let (a, b) = s.split_once("..").ok_or_else(|| format!("`{s}`: expected a range like 0..10"))?;
    let a: usize = a.trim().parse().map_err(|_| format!("`{s}`: bad start"))?;
    let b: usize = b.trim().parse().map_err(|_| format!("`{s}`: bad end"))?;
    if a >= b {
        return Err(format!("`{s}`: empty range"));
    }
    Ok(a..b)
}

/// Units of the calibration's translations.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Units {
    /// Metres, where the rig's size says so: a rig of cameras over 100 m or within 20 cm of their
    /// centre is refused (`warnings::implausible_scale`), naming the units it looks like.
    #[default]
    Auto,
    /// Metres (Pose2Sim, anipose), whatever the rig's size (then only warned about)
    M,
    /// Millimetres (FreeMoCap)
    Mm,
}

crate::choices::named_choices!(Units, "units", { Auto => "auto", M => "m", Mm => "mm" });

/// Which part of a capture to load.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Only this range of frame indices.
    pub frames: Option<std::ops::Range<usize>>,
    /// Only these cameras (by name, in this order); all when `None`.
    pub cameras: Option<Vec<String>>,
    pub units: Units,
    pub source: Source,
    /// Thresholds of the segmentation, where the silhouettes come from images.
    pub segment: SegmentConfig,
    /// A folder of 2-D keypoints (as `track --keypoints` reads): where a background is learnt from
    /// the recording, the person they show is left out of it (`segment::person`).
    pub person: Option<std::path::PathBuf>,
}

impl Source {
    /// The source a capture in `dir` is read from: this one, or for `Auto` the first of masks,
    /// images and videos that `dir` has (`None` where it has none).
    pub fn resolved(self, dir: &Path) -> Option<Source> {
        match self {
            Source::Auto => [(SILHOUETTES, Source::Masks), (IMAGES, Source::Images), (VIDEOS, Source::Videos)]
                .into_iter()
                .find(|(folder, _)| dir.join(folder).is_dir())
                .map(|(_, s)| s),
            s => Some(s),
        }
    }
}

/// Per camera, the detections to leave out of a background learnt from the recording; all `None`
/// without `opts.person`.
fn person_hints(cameras: &[Camera], opts: &LoadOptions) -> Result<Vec<Option<PersonHints>>> {
    match &opts.person {
        None => Ok(vec![None; cameras.len()]),
        Some(dir) => {
            crate::error::links_stay_inside(dir, 2)?;
            cameras.iter().map(|c| PersonHints::for_camera(dir, &c.name)).collect()
        }
    }
}

/// The cameras of a capture's calibration (`project::calibration_file`: ours, EasyMocap's, or a
/// Pose2Sim project's), in the units and subset that `opts` asks for.
pub fn load_cameras(dir: &Path, opts: &LoadOptions) -> Result<Vec<Camera>> {
    Ok(load_calibration(dir, opts)?.0)
}

/// [`load_cameras`], and the lines for the user of how the calibration was read.
pub fn load_calibration(dir: &Path, opts: &LoadOptions) -> Result<(Vec<Camera>, Vec<String>)> {
    let file = project::calibration_file(dir)?;
    let calib = file.path().to_path_buf();
    let mut lines = Vec::new();
    let mut cameras = match &file {
        project::CalibrationFile::Toml(p) => calibration::load(p)?,
        project::CalibrationFile::Caliscope(p) => crate::camera::caliscope::load(p)?,
        // EasyMocap's calibration has no image sizes: the silhouettes or images give them.
        project::CalibrationFile::EasyMocap(_) => {
            let kind = if dir.join(SILHOUETTES).is_dir() { &MASK_FILES } else { &IMAGE_FILES };
            crate::camera::easymocap::load(dir, |name| {
                let cdir = dir.join(kind.folder).join(name);
                let first = list_frames(&cdir, kind)?.into_iter().next().ok_or_else(|| {
                    Error::invalid(&cdir, format!("no {} (needed for the image size EasyMocap's calibration lacks)", kind.folder))
                })?;
                image::image_dimensions(&first.1).map_err(|e| Error::invalid(&first.1, format!("cannot read the image size: {e}")))
            })?
        }
        project::CalibrationFile::Qualisys(p) => {
            let mut cams = crate::camera::qualisys::load(p)?;
            lines = project::fit_to_pictures(dir, &mut cams)?;
            cams
        }
    };
    if file != project::CalibrationFile::Toml(dir.join("calibration.toml")) {
        lines.insert(0, format!("calibration: {}", calib.display()));
    }
    if opts.units == Units::Mm {
        for c in &mut cameras {
            c.translation = c.translation.map(|t| t / 1000.0);
        }
    }
    if opts.units == Units::Auto {
        if let Some(why) = warnings::implausible_scale(&cameras, Units::Auto) {
            return Err(Error::invalid(&calib, format!("{why}; `units` m tracks it in metres as it is")));
        }
    }
    if let Some(want) = &opts.cameras {
        let mut picked = Vec::with_capacity(want.len());
        for (i, name) in want.iter().enumerate() {
            // A view named twice would count twice in the fitness.
            if want[..i].contains(name) {
                return Err(Error::Usage(format!("`cameras`: `{name}` is named twice")));
            }
            match cameras.iter().find(|c| &c.name == name) {
                Some(c) => picked.push(c.clone()),
                None => {
                    let have: Vec<&str> = cameras.iter().map(|c| c.name.as_str()).collect();
                    return Err(Error::invalid(&calib, format!("no camera `{name}` (it has {})", have.join(", "))));
                }
            }
        }
        if picked.is_empty() {
            return Err(Error::Usage("`cameras`: name at least one camera".into()));
        }
        cameras = picked;
    }
    Ok((cameras, lines))
}

/// One view's mask at `path`, checked against its camera's size. It may be empty (the subject out
/// of the view); `check_seen` refuses a camera that never sees the subject.
fn load_mask(path: &Path, cam: &Camera) -> Result<Bitmask> {
    let m = Bitmask::load_png(path)?;
    check_size(path, (m.width, m.height), cam)?;
    Ok(m)
}

/// Fails for a camera whose silhouette is empty in every loaded frame, naming `what(camera)`; a
/// frame or two without the subject is fine (the view is left out of those frames' fitness).
fn check_seen(cameras: &[Camera], counts: &[Vec<u64>], source: Source, what: impl Fn(usize) -> PathBuf) -> Result<()> {
    for (c, cam) in cameras.iter().enumerate() {
        if counts.iter().all(|views| views[c] == 0) {
            let why = match source {
                Source::Masks => format!("camera `{}`: every silhouette is empty (no foreground pixel): the subject is in no frame of it", cam.name),
                _ => format!(
                    "camera `{}`: segmentation found no foreground in any frame it checked (a few, spread over the frames asked for): the subject matches the background (check the plates, or lower `seg_threshold`)",
                    cam.name
                ),
            };
            return Err(Error::invalid(what(c), why));
        }
    }
    Ok(())
}

/// [`check_seen`] of the frames the load segmented per camera (`checked[camera]`: source frame,
/// count): a camera whose every sampled silhouette is empty is refused.
fn check_seen_sampled(cameras: &[Camera], checked: &[Vec<(usize, u64)>], source: Source, what: impl Fn(usize) -> PathBuf) -> Result<()> {
    let rows = checked.iter().map(Vec::len).max().unwrap_or(0);
    let counts: Vec<Vec<u64>> = (0..rows).map(|k| checked.iter().map(|c| c.get(k).map_or(0, |&(_, n)| n)).collect()).collect();
    check_seen(cameras, &counts, source, what)
}

impl Capture {
    /// A capture held in memory: `silhouettes[frame][camera]` for `cameras`, frames named by
    /// their index, no ground truth (for programs that segment or render their own masks).
    pub fn from_masks(cameras: Vec<Camera>, silhouettes: Vec<Vec<Bitmask>>) -> Capture {
        let names = (0..silhouettes.len()).map(|f| f.to_string()).collect();
        Capture::of_masks(PathBuf::from("in memory"), cameras, names, Silhouettes::Memory(silhouettes))
    }

    /// Masks alone: no pictures, ground truth, frame rate, offsets or keypoints.
    fn of_masks(dir: PathBuf, cameras: Vec<Camera>, frame_names: Vec<String>, silhouettes: Silhouettes) -> Capture {
        Capture {
            dir,
            cameras,
            frame_names,
            silhouettes,
            source: Source::Masks,
            images: None,
            ground_truth: None,
            fps: None,
            offsets: None,
            keypoints: None,
        }
    }

    /// Loads and checks a capture directory. With `frames`, only that range of frame indices.
    pub fn load(dir: &Path, frames: Option<std::ops::Range<usize>>) -> Result<Capture> {
        Capture::load_with(dir, &LoadOptions { frames, ..LoadOptions::default() })
    }

    /// Loads and checks a capture directory: a frame range, a subset of the cameras, the units of
    /// the calibration.
    pub fn load_with(dir: &Path, opts: &LoadOptions) -> Result<Capture> {
        let frames = opts.frames.clone();
        if !dir.is_dir() {
            return Err(Error::invalid(dir, "not a capture directory"));
        }
        crate::error::links_stay_inside(dir, 3)?;
        let cameras = load_cameras(dir, opts)?;
        let source = opts
            .source
            .resolved(dir)
            .ok_or_else(|| Error::invalid(dir, "neither silhouettes/ (masks), images/ (with background/ plates) nor videos/"))?;
        if source == Source::Videos {
            return Capture::load_videos(dir, cameras, opts);
        }
        let table = |kind: &FileKind| frame_table(&dir.join(kind.folder), &cameras, kind);
        let (all_names, files) = table(if source == Source::Masks { &MASK_FILES } else { &IMAGE_FILES })?;
        let range = frames.unwrap_or(0..all_names.len());
        if range.start >= range.end || range.end > all_names.len() {
            return Err(Error::Usage(format!(
                "frame range {}..{} is outside the capture's {} frames",
                range.start,
                range.end,
                all_names.len()
            )));
        }
        // Images are segmented by the same `Segmenter` that tracking reads them through.
        let folder = if source == Source::Masks { SILHOUETTES } else { IMAGES };
        let what = |c: usize| dir.join(folder).join(&cameras[c].name);
        let silhouettes = if source == Source::Images {
            let seg = images_segmenter(dir, &cameras, &files, opts)?;
            check_seen_sampled(&cameras, &sampled_counts(&seg, cameras.len(), range.clone())?, source, what)?;
            Silhouettes::Segmented { seg, index: range.clone().map(|f| vec![f; cameras.len()]).collect() }
        } else {
            let counts = mask_counts(&cameras, &files, range.clone())?;
            check_seen(&cameras, &counts, source, what)?;
            Silhouettes::Files { paths: range.clone().map(|f| files.iter().map(|c| c[f].clone()).collect()).collect(), counts }
        };
        // The images, for pictures of the result, wherever they cover the same frames.
        let images = match source {
            Source::Images => Some(files),
            _ if dir.join(IMAGES).is_dir() => table(&IMAGE_FILES).ok().filter(|(names, _)| *names == all_names).map(|(_, f)| f),
            _ => None,
        }
        .map(|per_cam| range.clone().map(|f| per_cam.iter().map(|c| c[f].clone()).collect()).collect());
        let ground_truth = ground_truth_of(dir, all_names.len(), range.clone())?;
        Ok(Capture {
            dir: dir.to_path_buf(),
            cameras,
            frame_names: all_names[range].to_vec(),
            silhouettes,
            source,
            images,
            ground_truth,
            fps: None,
            offsets: None,
            keypoints: None,
        })
    }

    /// [`Capture::load_with`] for `videos/`: every camera's video decoded and segmented (in
    /// parallel, one decoder per camera) to count and check its frames, then again as they are
    /// tracked; frames are named by their index in the videos.
    fn load_videos(dir: &Path, cameras: Vec<Camera>, opts: &LoadOptions) -> Result<Capture> {
        opts.segment.validate().map_err(Error::Usage)?;
        let vdir = dir.join(VIDEOS);
        let paths = cameras.iter().map(|c| crate::video::find(&vdir, &c.name)).collect::<Result<Vec<_>>>()?;
        if let Some(r) = &opts.frames {
            if r.start >= r.end {
                return Err(Error::Usage(format!("frame range {}..{} is empty", r.start, r.end)));
            }
        }
        let hints = person_hints(&cameras, opts)?;
        let per_cam = cameras
            .par_iter()
            .zip(&paths)
            .zip(&hints)
            .map(|((c, p), h)| videos::scan_video(dir, p, c, opts.frames.clone(), &opts.segment, h.as_ref()))
            .collect::<Result<Vec<_>>>()?;
        let frames = per_cam[0].frames;
        if let Some((c, p)) = per_cam.iter().zip(&paths).find(|(c, _)| c.frames != frames) {
            return Err(Error::invalid(p, format!("{} frames, but {} has {frames}", c.frames, paths[0].display())));
        }
        let range = opts.frames.clone().unwrap_or(0..frames);
        if range.end > frames {
            return Err(Error::Usage(format!("frame range {}..{} is outside the capture's {frames} frames", range.start, range.end)));
        }
        let fps = per_cam[0].fps;
        let checked: Vec<Vec<(usize, u64)>> = per_cam.iter().map(|v| v.checked.clone()).collect();
        check_seen_sampled(&cameras, &checked, Source::Videos, |c| paths[c].clone())?;
        let cams = cameras.iter().zip(per_cam).zip(&paths).zip(hints);
        let seg = Segmenter::new(cams.map(|(((c, v), p), h)| CameraFrames::video(c.clone(), v.bg, p.clone(), h)).collect(), opts.segment);
        let silhouettes = Silhouettes::Segmented { seg: Arc::new(seg), index: range.clone().map(|f| vec![f; cameras.len()]).collect() };
        Ok(Capture {
            dir: dir.to_path_buf(),
            cameras,
            frame_names: range.map(|f| f.to_string()).collect(),
            silhouettes,
            source: Source::Videos,
            images: None,
            ground_truth: None,
            fps: Some(fps),
            offsets: None,
            keypoints: None,
        })
    }

    /// The masks in `dir` (`<camera>/<frame>.png`, as `segment --out` writes them) for `cameras`,
    /// each checked against its camera's size: a capture to score a run against (`eval::masks`),
    /// not one to track (a camera may see nothing in it).
    pub fn from_mask_folder(dir: &Path, cameras: Vec<Camera>) -> Result<Capture> {
        if !dir.is_dir() {
            return Err(Error::invalid(dir, "not a folder of masks (<camera>/<frame>.png)"));
        }
        let (names, files) = frame_table(dir, &cameras, &MASK_FILES)?;
        let counts = (0..names.len())
            .into_par_iter()
            .map(|f| files.iter().zip(&cameras).map(|(c, cam)| Ok(load_mask(&c[f], cam)?.count())).collect())
            .collect::<Result<Vec<Vec<u64>>>>()?;
        let paths = (0..names.len()).map(|f| files.iter().map(|c| c[f].clone()).collect()).collect();
        Ok(Capture::of_masks(dir.to_path_buf(), cameras, names, Silhouettes::Files { paths, counts }))
    }

    pub fn num_frames(&self) -> usize {
        self.silhouettes.num_frames()
    }

    /// The capture's first `n` frames (all, where it has fewer).
    pub fn first(&self, n: usize) -> Capture {
        let n = n.min(self.num_frames());
        let mut few = self.clone();
        few.silhouettes = self.silhouettes.reindexed(|k, _| k, n, self.cameras.len());
        few.frame_names.truncate(n);
        if let Some(images) = &mut few.images {
            images.truncate(n);
        }
        if let Some(gt) = &mut few.ground_truth {
            gt.frames.truncate(n);
        }
        few
    }

    /// Frame `f`'s silhouettes, one per camera ([`Silhouettes::views`]), each checked against
    /// its camera's size again: a mask file replaced since the load is an error, not a mask read
    /// with the wrong stride.
    pub fn views(&self, f: usize) -> Result<std::borrow::Cow<'_, [Bitmask]>> {
        let views = self.silhouettes.views(f)?;
        for (c, (m, cam)) in views.iter().zip(&self.cameras).enumerate() {
            if (m.width, m.height) != (cam.width, cam.height) {
                let path = match &self.silhouettes {
                    Silhouettes::Files { paths, .. } => paths[f][c].clone(),
                    _ => self.dir.clone(),
                };
                return Err(Error::invalid(
                    path,
                    format!(
                        "frame {f}'s mask of camera `{}` is {}x{}, not the calibrated {}x{} (the file changed since the capture was loaded?)",
                        cam.name, m.width, m.height, cam.width, cam.height
                    ),
                ));
            }
        }
        Ok(views)
    }

    /// Frame `f`'s keypoints per camera; empty where the capture has none.
    pub fn keypoints(&self, f: usize) -> &[crate::keypoints::ViewKeypoints] {
        self.keypoints.as_ref().map_or(&[], |k| k.frame(f))
    }

    /// Camera `v`'s picture of frame `f`: its image file, or its video's frame; `None` for a
    /// capture of masks only.
    pub fn picture(&self, f: usize, v: usize) -> Result<Option<Arc<image::RgbImage>>> {
        if let Some(paths) = &self.images {
            return Ok(Some(Arc::new(crate::segment::load_rgb(&paths[f][v])?)));
        }
        match &self.silhouettes {
            Silhouettes::Segmented { seg, index, .. } => seg.picture(v, index[f][v]).map(Some),
            _ => Ok(None),
        }
    }
}

/// The segmenter of a capture of images: each camera's background (its plates, or one learnt
/// from its images, the person of `opts.person` left out) learnt in parallel.
fn images_segmenter(dir: &Path, cameras: &[Camera], files: &[Vec<PathBuf>], opts: &LoadOptions) -> Result<Arc<Segmenter>> {
    opts.segment.validate().map_err(Error::Usage)?;
    let hints = person_hints(cameras, opts)?;
    let bgs = cameras
        .par_iter()
        .zip(files)
        .zip(&hints)
        .map(|((c, f), p)| files::images_background(dir, c, f, &opts.segment, p.as_ref()))
        .collect::<Result<Vec<_>>>()?;
    let cams = cameras.iter().zip(bgs).zip(files).zip(hints);
    let cams = cams.map(|(((c, bg), f), h)| CameraFrames::images(c.clone(), bg, f.clone(), h)).collect();
    Ok(Arc::new(Segmenter::new(cams, opts.segment)))
}

/// Each frame's silhouette pixel count per camera over `range`: every mask read and checked now,
/// then let go: tracking reads it again frame by frame, so memory stays flat with the take.
fn mask_counts(cameras: &[Camera], files: &[Vec<PathBuf>], range: std::ops::Range<usize>) -> Result<Vec<Vec<u64>>> {
    range.map(|f| (0..cameras.len()).into_par_iter().map(|v| Ok(load_mask(&files[v][f], &cameras[v])?.count())).collect()).collect()
}

/// Per camera, the foreground pixels of [`files::CHECK_FRAMES`] frames of `range` spread
/// evenly, segmented by `seg` (which keeps the counts): the load's check of an images capture,
/// at a few segmentations instead of the whole take's.
fn sampled_counts(seg: &Segmenter, cameras: usize, range: std::ops::Range<usize>) -> Result<Vec<Vec<(usize, u64)>>> {
    let k = files::CHECK_FRAMES.min(range.len());
    let frames: Vec<usize> = (0..k).map(|i| range.start + i * range.len() / k).collect();
    (0..cameras).into_par_iter().map(|c| frames.iter().map(|&n| Ok((n, seg.view(c, n)?.count()))).collect()).collect()
}

/// The capture's `ground_truth.json` cut to `range`, where it has one; it must cover all `frames`.
fn ground_truth_of(dir: &Path, frames: usize, range: std::ops::Range<usize>) -> Result<Option<GroundTruth>> {
    let gt_path = dir.join("ground_truth.json");
    if !gt_path.exists() {
        return Ok(None);
    }
    let mut gt = GroundTruth::load(&gt_path)?;
    if gt.frames.len() != frames {
        return Err(Error::invalid(&gt_path, format!("{} frames, but the silhouettes have {}", gt.frames.len(), frames)));
    }
    gt.frames = gt.frames[range].to_vec();
    Ok(Some(gt))
}

/// A camera's time offset, as `crate::offsets` found or was given it: per camera (capture order) the frame of that camera that shows the
/// first camera's frame 0, and the mean reprojection distance of its centroids at that offset.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CameraOffset {
    pub camera: String,
    pub offset: i32,
    /// Mean distance in pixels between the camera's centroids and the projected centres (`None`
    /// where the offset was given, not found).
    pub error_px: Option<f64>,
    /// How much worse the next-best offset is, in pixels (near 0: the clip cannot tell; `None`
    /// for the first camera, the reference).
    pub margin_px: Option<f64>,
    /// Whether the search could tell: the best offset beat the next best by at least
    /// [`crate::offsets::MIN_MARGIN`] of its error. An offset it could not tell is kept at 0.
    #[serde(default = "yes")]
    pub decided: bool,
}

fn yes() -> bool {
    true
}
