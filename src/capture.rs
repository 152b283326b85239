//! A capture on disk: `calibration.toml` (or EasyMocap's `intri.yml` and `extri.yml`), and either
//! `silhouettes/<camera>/<frame>.png` masks or `images/<camera>/<frame>.(png|jpg)` with background
//! plates `background/<camera>/*.(png|jpg)`, which are segmented on loading; for synthetic captures
//! also `ground_truth.json`. Loading checks everything before anything is tracked, so that a bad
//! capture fails at once with the file and the fault named.

use crate::body::skeleton::{Pose, JOINT_NAMES};
use crate::camera::{calibration, Camera};
use crate::error::{read_text, Error, Result};
use crate::segment::{BackgroundModel, SegmentConfig};
use crate::silhouette::Bitmask;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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
    /// `silhouettes[frame][camera]`.
    pub silhouettes: Vec<Vec<Bitmask>>,
    /// Where the silhouettes came from: [`Source::Masks`] or [`Source::Images`].
    pub source: Source,
    /// `images[frame][camera]`: the camera images, where the capture has them for every frame
    /// (for overlays on the pictures).
    pub images: Option<Vec<Vec<PathBuf>>>,
    pub ground_truth: Option<GroundTruth>,
}

/// The capture's folders of per-camera frames.
pub const SILHOUETTES: &str = "silhouettes";
pub const IMAGES: &str = "images";
pub const BACKGROUND: &str = "background";

/// One kind of per-camera file: its folder, the extensions it may have, and what it is, for errors.
struct FileKind {
    folder: &'static str,
    exts: &'static [&'static str],
    what: &'static str,
}

const MASK_FILES: FileKind =
    FileKind { folder: SILHOUETTES, exts: &["png"], what: "not a PNG file (silhouettes must be PNG masks named <frame>.png)" };
const IMAGE_FILES: FileKind = FileKind {
    folder: IMAGES,
    exts: &["png", "jpg", "jpeg"],
    what: "not a PNG or JPEG file (camera images must be named <frame>.png or <frame>.jpg)",
};
const PLATE_FILES: FileKind = FileKind {
    folder: BACKGROUND,
    exts: &["png", "jpg", "jpeg"],
    what: "not a PNG or JPEG file (background plates must be PNG or JPEG images)",
};

/// Where a capture's silhouettes come from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// `silhouettes/` if the capture has it, else `images/` and `background/`.
    #[default]
    Auto,
    /// The masks in `silhouettes/`.
    Masks,
    /// The images in `images/`, segmented against the plates in `background/`.
    Images,
}

impl std::str::FromStr for Source {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(Source::Auto),
            "masks" => Ok(Source::Masks),
            "images" => Ok(Source::Images),
            _ => Err(format!("unknown silhouette source `{s}` (choose auto, masks or images)")),
        }
    }
}

/// The frames of one camera's folder: `(stem, path)` sorted by the number in the stem (so that
/// `10.png` follows `9.png`), then by name.
fn list_frames(dir: &Path, kind: &FileKind) -> Result<Vec<(String, PathBuf)>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = Vec::new();
    for entry in rd {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).unwrap_or_default();
        if !path.is_file() || !kind.exts.contains(&ext.as_str()) {
            return Err(Error::invalid(&path, kind.what));
        }
        let stem = path.file_stem().unwrap_or_default().to_string_lossy().into_owned();
        out.push((stem, path));
    }
    let key = |s: &str| -> (u64, String) {
        let digits: String = s.chars().filter(|c| c.is_ascii_digit()).collect();
        (digits.parse().unwrap_or(u64::MAX), s.to_string())
    };
    out.sort_by_key(|(s, _)| key(s));
    Ok(out)
}

/// The frames under `root/<camera>/` for every camera, checked to agree from camera to camera:
/// the frame names, and per camera the files in frame order.
fn frame_table(root: &Path, cameras: &[Camera], kind: &FileKind) -> Result<(Vec<String>, Vec<Vec<PathBuf>>)> {
    let mut names: Option<(PathBuf, Vec<String>)> = None;
    let mut per_cam = Vec::new();
    for cam in cameras {
        let cdir = root.join(&cam.name);
        if !cdir.is_dir() {
            return Err(Error::invalid(&cdir, format!("missing: camera `{}` of the calibration has no {} folder", cam.name, kind.folder)));
        }
        let list = list_frames(&cdir, kind)?;
        if list.is_empty() {
            return Err(Error::invalid(&cdir, format!("no files in this {} folder", kind.folder)));
        }
        let stems: Vec<String> = list.iter().map(|(s, _)| s.clone()).collect();
        match &names {
            None => names = Some((cdir.clone(), stems)),
            Some((first_dir, first)) => {
                if first.len() != stems.len() {
                    return Err(Error::invalid(&cdir, format!("{} frames, but {} has {}", stems.len(), first_dir.display(), first.len())));
                }
                if let Some((a, b)) = first.iter().zip(&stems).find(|(a, b)| a != b) {
                    return Err(Error::invalid(&cdir, format!("frame `{b}` where {} has `{a}`", first_dir.display())));
                }
            }
        }
        per_cam.push(list.into_iter().map(|(_, p)| p).collect());
    }
    let (_, names) = names.ok_or_else(|| Error::Usage("no cameras".into()))?;
    Ok((names, per_cam))
}

/// Checks that an image read from `path` has its camera's size.
fn check_size(path: &Path, (w, h): (u32, u32), cam: &Camera) -> Result<()> {
    if (w, h) != (cam.width, cam.height) {
        return Err(Error::invalid(
            path,
            format!("image is {w}x{h}, but the calibration gives camera `{}` size {}x{}", cam.name, cam.width, cam.height),
        ));
    }
    Ok(())
}

/// The background model of one camera, from its plates in `background/<camera>/` of capture `dir`.
pub fn background_model(dir: &Path, cam: &Camera) -> Result<BackgroundModel> {
    let pdir = dir.join(BACKGROUND).join(&cam.name);
    if !pdir.is_dir() {
        return Err(Error::invalid(
            &pdir,
            format!("missing: camera `{}` has images but no background plates (background/{}/*.png or *.jpg)", cam.name, cam.name),
        ));
    }
    let list = list_frames(&pdir, &PLATE_FILES)?;
    let mut plates = Vec::with_capacity(list.len());
    for (_, p) in &list {
        let img = crate::segment::load_rgb(p)?;
        check_size(p, img.dimensions(), cam)?;
        plates.push(img);
    }
    BackgroundModel::from_plates(&plates, &pdir)
}

/// Units of the calibration's translations.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Units {
    /// Metres (Pose2Sim, anipose)
    #[default]
    M,
    /// Millimetres (FreeMoCap)
    Mm,
}

impl std::str::FromStr for Units {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "m" => Ok(Units::M),
            "mm" => Ok(Units::Mm),
            _ => Err(format!("unknown units `{s}` (choose m or mm)")),
        }
    }
}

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
}

/// The cameras of a capture's calibration (`calibration.toml`, else EasyMocap's files), in the
/// units and subset that `opts` asks for.
fn load_cameras(dir: &Path, opts: &LoadOptions) -> Result<Vec<Camera>> {
    let mut calib = dir.join("calibration.toml");
    let mut cameras = if !calib.exists() && dir.join("intri.yml").exists() {
        // EasyMocap's calibration has no image sizes: the silhouettes or images give them.
        calib = dir.join("intri.yml");
        let kind = if dir.join(SILHOUETTES).is_dir() { &MASK_FILES } else { &IMAGE_FILES };
        crate::camera::easymocap::load(dir, |name| {
            let cdir = dir.join(kind.folder).join(name);
            let first = list_frames(&cdir, kind)?.into_iter().next().ok_or_else(|| {
                Error::invalid(&cdir, format!("no {} (needed for the image size EasyMocap's calibration lacks)", kind.folder))
            })?;
            image::image_dimensions(&first.1).map_err(|e| Error::invalid(&first.1, format!("cannot read the image size: {e}")))
        })?
    } else {
        calibration::load(&calib)?
    };
    if opts.units == Units::Mm {
        for c in &mut cameras {
            c.translation = c.translation.map(|t| t / 1000.0);
        }
    }
    if let Some(want) = &opts.cameras {
        let mut picked = Vec::with_capacity(want.len());
        for name in want {
            match cameras.iter().find(|c| &c.name == name) {
                Some(c) => picked.push(c.clone()),
                None => {
                    let have: Vec<&str> = cameras.iter().map(|c| c.name.as_str()).collect();
                    return Err(Error::invalid(&calib, format!("no camera `{name}` (it has {})", have.join(", "))));
                }
            }
        }
        if picked.is_empty() {
            return Err(Error::Usage("--cameras: name at least one camera".into()));
        }
        cameras = picked;
    }
    Ok(cameras)
}

/// One view's silhouette: the mask at `path`, or with a background model `bg` the image at `path`
/// segmented against it.
fn load_view(path: &Path, cam: &Camera, bg: Option<&BackgroundModel>, cfg: &SegmentConfig) -> Result<Bitmask> {
    let m = match bg {
        None => {
            let m = Bitmask::load_png(path)?;
            check_size(path, (m.width, m.height), cam)?;
            m
        }
        Some(bg) => {
            let img = crate::segment::load_rgb(path)?;
            check_size(path, img.dimensions(), cam)?;
            let m = crate::segment::segment(bg, &img, cfg);
            if m.count() == 0 {
                return Err(Error::invalid(
                    path,
                    "segmentation found no foreground: the subject matches the background plates (check them, or lower --seg-threshold)",
                ));
            }
            m
        }
    };
    if m.count() == 0 {
        return Err(Error::invalid(path, "empty silhouette (no foreground pixel): the fitness needs the subject in every view"));
    }
    Ok(m)
}

impl Capture {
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
        let cameras = load_cameras(dir, opts)?;
        let source = match opts.source {
            Source::Auto if dir.join(SILHOUETTES).is_dir() => Source::Masks,
            Source::Auto if dir.join(IMAGES).is_dir() => Source::Images,
            Source::Auto => return Err(Error::invalid(dir, "neither silhouettes/ (masks) nor images/ (with background/ plates)")),
            s => s,
        };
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
        let backgrounds = if source == Source::Images {
            opts.segment.validate().map_err(Error::Usage)?;
            cameras.par_iter().map(|c| background_model(dir, c)).collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        let mut silhouettes = Vec::with_capacity(range.len());
        for f in range.clone() {
            let views = cameras
                .par_iter()
                .enumerate()
                .map(|(v, cam)| load_view(&files[v][f], cam, backgrounds.get(v), &opts.segment))
                .collect::<Result<Vec<_>>>()?;
            silhouettes.push(views);
        }
        // The images, for pictures of the result, wherever they cover the same frames.
        let images = match source {
            Source::Images => Some(files),
            _ if dir.join(IMAGES).is_dir() => table(&IMAGE_FILES).ok().filter(|(names, _)| *names == all_names).map(|(_, f)| f),
            _ => None,
        }
        .map(|per_cam| range.clone().map(|f| per_cam.iter().map(|c| c[f].clone()).collect()).collect());
        let gt_path = dir.join("ground_truth.json");
        let ground_truth = if gt_path.exists() {
            let mut gt = GroundTruth::load(&gt_path)?;
            if gt.frames.len() != all_names.len() {
                return Err(Error::invalid(&gt_path, format!("{} frames, but the silhouettes have {}", gt.frames.len(), all_names.len())));
            }
            gt.frames = gt.frames[range.clone()].to_vec();
            Some(gt)
        } else {
            None
        };
        Ok(Capture { dir: dir.to_path_buf(), cameras, frame_names: all_names[range].to_vec(), silhouettes, source, images, ground_truth })
    }

    pub fn num_frames(&self) -> usize {
        self.silhouettes.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_sort_by_number_and_hidden_files_are_skipped() {
        let d = tempfile::tempdir().unwrap();
        for n in ["10.png", "9.png", "frame_100.png", ".DS_Store"] {
            std::fs::write(d.path().join(n), b"").unwrap();
        }
        let stems: Vec<String> = list_frames(d.path(), &MASK_FILES).unwrap().into_iter().map(|(s, _)| s).collect();
        assert_eq!(stems, ["9", "10", "frame_100"]);
    }
}

/// Signs that a calibration is not what the tracker expects, as sentences for the user: the
/// cameras spread over more than 100 m or less than 20 cm (translations in the wrong units), or a
/// camera that looks away from the rig's centre (a world-to-camera transform given inverted).
pub fn calibration_warnings(cams: &[Camera]) -> Vec<String> {
    let mut out = Vec::new();
    if cams.len() < 2 {
        return out;
    }
    let centres: Vec<glam::DVec3> = cams.iter().map(|c| c.centre()).collect();
    let mid = centres.iter().copied().sum::<glam::DVec3>() / centres.len() as f64;
    let spread = centres.iter().map(|c| (*c - mid).length()).sum::<f64>() / centres.len() as f64;
    if spread > 100.0 {
        out.push(format!("the cameras are {spread:.0} m from their centre on average: are the translations in millimetres (--units mm)?"));
    } else if spread < 0.2 {
        out.push(format!(
            "the cameras are {:.1} mm from their centre on average: are the translations in metres (--units m)?",
            spread * 1000.0
        ));
    }
    for (c, centre) in cams.iter().zip(&centres) {
        let forward = c.rotation_matrix().transpose() * glam::DVec3::Z;
        if forward.dot(mid - *centre) <= 0.0 {
            out.push(format!("camera `{}` looks away from the rig's centre: is its rotation or translation inverted?", c.name));
        }
    }
    out
}

/// Signs that the silhouettes and the calibration disagree, from the first frame: the subject's
/// centre triangulated from the views lies behind a camera, projects off its image, or lands
/// outside that camera's silhouette (its bounding box grown by a quarter each way). Where leaving
/// out one camera makes all the others agree, only that camera is named (its calibration, or its
/// folder of frames, is likely another camera's); otherwise every camera that disagrees is.
pub fn silhouette_warnings(capture: &Capture) -> Vec<String> {
    let Some(views) = capture.silhouettes.first() else { return Vec::new() };
    let all: Vec<usize> = (0..views.len()).collect();
    let problems = disagreements(&capture.cameras, views, &all, &all);
    if problems.is_empty() {
        return problems;
    }
    let suspects: Vec<usize> = (0..views.len())
        .filter(|&c| {
            let others: Vec<usize> = all.iter().copied().filter(|&o| o != c).collect();
            others.len() >= 2 && disagreements(&capture.cameras, views, &others, &others).is_empty()
        })
        .collect();
    match suspects[..] {
        [c] => {
            let others: Vec<usize> = all.iter().copied().filter(|&o| o != c).collect();
            disagreements(&capture.cameras, views, &others, &[c])
        }
        _ => problems,
    }
}

/// How the centre triangulated from cameras `from` disagrees with each camera of `check`.
fn disagreements(cams: &[Camera], views: &[Bitmask], from: &[usize], check: &[usize]) -> Vec<String> {
    let (c, v): (Vec<Camera>, Vec<Bitmask>) = from.iter().map(|&i| (cams[i].clone(), views[i].clone())).unzip();
    let Some(centre) = crate::track::triangulate_centre(&c, &v) else { return Vec::new() };
    let mut out = Vec::new();
    for &i in check {
        let (cam, m) = (&cams[i], &views[i]);
        let said = |what: String| format!("camera `{}`: the subject, triangulated from the other views, {what}", cam.name);
        let (w, h) = (cam.width as f32, cam.height as f32);
        match cam.projector().project(centre.as_vec3()) {
            None => out.push(said("lies behind it".into())),
            Some(p) if p.x < 0.0 || p.y < 0.0 || p.x > w || p.y > h => {
                out.push(said(format!("projects off its image (at {:.0}, {:.0})", p.x, p.y)))
            }
            Some(p) => {
                let (x0, y0, x1, y1) = m.bounding_box().expect("silhouettes are checked to be non-empty");
                let (mx, my) = (0.25 * (x1 - x0) as f32, 0.25 * (y1 - y0) as f32);
                if p.x < x0 as f32 - mx || p.x > x1 as f32 + mx || p.y < y0 as f32 - my || p.y > y1 as f32 + my {
                    out.push(said(format!(
                        "projects outside its silhouette (at {:.0}, {:.0}): is its calibration, or its folder of frames, another camera's?",
                        p.x, p.y
                    )));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod calibration_tests {
    use super::*;

    #[test]
    fn silhouettes_that_disagree_with_the_calibration_are_named() {
        let cams = crate::synth::studio_rig(6, 240, 192);
        let dims = crate::body::BodyDims::default();
        let mut pose = crate::body::skeleton::t_pose(&dims);
        // Off the rig's centre, so that each camera sees the subject somewhere else in its image.
        pose[0] = 1.0;
        pose[1] = 0.8;
        let cpu = crate::cpu::CpuBackend::new(crate::body::BodyModel::new(dims, 1), &cams, crate::pso::PsoConfig::default());
        let views = cpu.render(&pose);
        let mut capture = Capture {
            dir: "synthetic".into(),
            cameras: cams,
            frame_names: vec!["0".into()],
            silhouettes: vec![views],
            source: Source::Masks,
            images: None,
            ground_truth: None,
        };
        assert!(silhouette_warnings(&capture).is_empty(), "{:?}", silhouette_warnings(&capture));
        // Camera 2's folder holds camera 5's frames (and the reverse).
        capture.silhouettes[0].swap(1, 4);
        let w = silhouette_warnings(&capture);
        assert!(w.iter().any(|x| x.contains("cam_02")) && w.iter().any(|x| x.contains("cam_05")), "{w:?}");
        assert!(w.iter().all(|x| x.contains("cam_02") || x.contains("cam_05")), "{w:?}");
    }

    #[test]
    fn warnings_for_units_and_cameras_that_look_away() {
        let rig = crate::synth::studio_rig(6, 240, 192);
        assert!(calibration_warnings(&rig).is_empty());
        let mm: Vec<Camera> = rig.iter().map(|c| Camera { translation: c.translation.map(|t| t * 1000.0), ..c.clone() }).collect();
        let w = calibration_warnings(&mm);
        assert!(w.len() == 1 && w[0].contains("--units mm"), "{w:?}");
        let mut turned = rig.clone();
        // Turn camera 2 half round its own vertical axis: it now faces outwards.
        let r = glam::DMat3::from_rotation_y(std::f64::consts::PI) * turned[2].rotation_matrix();
        let centre = turned[2].centre();
        turned[2].rotation = crate::camera::matrix_to_rodrigues(r);
        turned[2].translation = (-(r * centre)).into();
        let w = calibration_warnings(&turned);
        assert!(w.len() == 1 && w[0].contains("cam_03"), "{w:?}");
    }
}
