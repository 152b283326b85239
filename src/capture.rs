//! A capture on disk: `calibration.toml`, `silhouettes/<camera>/<frame>.png`, and for synthetic
//! captures `ground_truth.json`. Loading checks everything before anything is tracked, so that a
//! bad capture fails at once with the file and the fault named.

use crate::body::skeleton::{Pose, JOINT_NAMES};
use crate::camera::{calibration, Camera};
use crate::error::{read_text, Error, Result};
use crate::silhouette::Bitmask;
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
    pub ground_truth: Option<GroundTruth>,
}

/// The frames of one camera's folder: `(stem, path)` sorted by the number in the stem (so that
/// `10.png` follows `9.png`), then by name.
fn list_frames(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = Vec::new();
    for entry in rd {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        if !path.is_file() || path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()) != Some("png".into()) {
            return Err(Error::invalid(&path, "not a PNG file (silhouettes must be PNG masks named <frame>.png)"));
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
        let mut calib = dir.join("calibration.toml");
        let mut cameras = if !calib.exists() && dir.join("intri.yml").exists() {
            // EasyMocap's calibration has no image sizes: the silhouettes give them.
            calib = dir.join("intri.yml");
            crate::camera::easymocap::load(dir, |name| {
                let cdir = dir.join("silhouettes").join(name);
                let first = list_frames(&cdir)?
                    .into_iter()
                    .next()
                    .ok_or_else(|| Error::invalid(&cdir, "no silhouette PNGs (needed for the image size EasyMocap's calibration lacks)"))?;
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
        let sil = dir.join("silhouettes");
        let mut names: Option<(PathBuf, Vec<String>)> = None;
        let mut per_cam = Vec::new();
        for cam in &cameras {
            let cdir = sil.join(&cam.name);
            if !cdir.is_dir() {
                return Err(Error::invalid(&cdir, format!("missing: camera `{}` of calibration.toml has no silhouettes", cam.name)));
            }
            let list = list_frames(&cdir)?;
            if list.is_empty() {
                return Err(Error::invalid(&cdir, "no silhouette PNGs"));
            }
            let stems: Vec<String> = list.iter().map(|(s, _)| s.clone()).collect();
            match &names {
                None => names = Some((cdir.clone(), stems)),
                Some((first_dir, first)) => {
                    if first.len() != stems.len() {
                        return Err(Error::invalid(
                            &cdir,
                            format!("{} frames, but {} has {}", stems.len(), first_dir.display(), first.len()),
                        ));
                    }
                    if let Some((a, b)) = first.iter().zip(&stems).find(|(a, b)| a != b) {
                        return Err(Error::invalid(&cdir, format!("frame `{b}` where {} has `{a}`", first_dir.display())));
                    }
                }
            }
            per_cam.push(list);
        }
        let (_, all_names) = names.expect("at least one camera");
        let range = frames.unwrap_or(0..all_names.len());
        if range.start >= range.end || range.end > all_names.len() {
            return Err(Error::Usage(format!(
                "frame range {}..{} is outside the capture's {} frames",
                range.start,
                range.end,
                all_names.len()
            )));
        }
        let mut silhouettes = Vec::with_capacity(range.len());
        for f in range.clone() {
            let mut views = Vec::with_capacity(cameras.len());
            for (cam, list) in cameras.iter().zip(&per_cam) {
                let path = &list[f].1;
                let m = Bitmask::load_png(path)?;
                if (m.width, m.height) != (cam.width, cam.height) {
                    return Err(Error::invalid(
                        path,
                        format!(
                            "image is {}x{}, but calibration.toml gives camera `{}` size {}x{}",
                            m.width, m.height, cam.name, cam.width, cam.height
                        ),
                    ));
                }
                if m.count() == 0 {
                    return Err(Error::invalid(
                        path,
                        "empty silhouette (no foreground pixel): the fitness needs the subject in every view",
                    ));
                }
                views.push(m);
            }
            silhouettes.push(views);
        }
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
        Ok(Capture { dir: dir.to_path_buf(), cameras, frame_names: all_names[range].to_vec(), silhouettes, ground_truth })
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
        let stems: Vec<String> = list_frames(d.path()).unwrap().into_iter().map(|(s, _)| s).collect();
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

#[cfg(test)]
mod calibration_tests {
    use super::*;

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
