//! A run scored against masks instead of a ground truth: the tracked model rendered in each camera
//! for every fitted frame, and its IoU with the masks given (the ones the run tracked, or another
//! segmenter's), per camera. `track` prints the same IoU over a sample of the frames
//! (`take::view_check`) against its own silhouettes only.

use crate::body::BodyModel;
use crate::capture::{Capture, LoadOptions};
use crate::cpu::CpuBackend;
use crate::error::{Error, Result};
use crate::record::TrackResult;
use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One camera's score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraScore {
    pub camera: String,
    /// Fitted frames whose mask in this camera holds the subject (the others are not scored).
    pub frames: usize,
    /// Mean and lowest IoU over those frames, and the frame of the lowest; `None` without frames.
    pub mean: Option<f64>,
    pub worst: Option<f64>,
    pub worst_frame: Option<String>,
}

/// A run's score against a set of masks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaskScore {
    pub cameras: Vec<CameraScore>,
    /// The mean over the cameras of their means (cameras without frames left out).
    pub mean: Option<f64>,
    /// The run's frames carried from the frame before (fewer than two views): not scored.
    pub carried: usize,
}

/// A run on disk scored ([`score_paths`]), with the files it was scored from.
#[derive(Debug, Clone, Serialize)]
pub struct Scored {
    /// The run's poses.json, the masks' folder, and the calibration its cameras came from.
    pub run: PathBuf,
    pub masks: PathBuf,
    pub cameras: PathBuf,
    pub score: MaskScore,
}

/// The run `run` (its folder or its poses.json) scored against the masks in `masks` (default the
/// capture's `silhouettes/`), with the cameras of the run's `calibration.refined.toml` where it
/// refined them, else the capture's calibration (in `opts`' units and subset of cameras).
pub fn score_paths(run: &Path, capture: &Path, masks: Option<&Path>, opts: &LoadOptions) -> Result<Scored> {
    let (folder, poses) = crate::record::run_files(run);
    let result = TrackResult::load(&poses)?;
    let masks = masks.map_or_else(|| capture.join(crate::capture::SILHOUETTES), Path::to_path_buf);
    let refined = folder.join(crate::take::REFINED_CALIBRATION);
    let (cameras, from) = match refined.is_file() {
        true => (crate::camera::calibration::load(&refined)?, refined),
        false => (crate::capture::load_cameras(capture, opts)?, capture.to_path_buf()),
    };
    let score = score(&result, &poses.display().to_string(), &Capture::from_mask_folder(&masks, cameras)?)?;
    Ok(Scored { run: poses, masks, cameras: from, score })
}

/// Scores `run` (named `run_name` in errors) against `masks`, whose cameras are the ones to render
/// with (the run's refined ones where it refined them). The run's offsets are applied to the
/// masks' frames first; each run frame is found in them by name.
pub fn score(run: &TrackResult, run_name: &str, masks: &Capture) -> Result<MaskScore> {
    let dims = run.body.ok_or_else(|| Error::invalid(run_name, "names no body (written by a tracker older than its `body` field)"))?;
    let shifted;
    let masks = match &run.offsets {
        Some(o) => {
            let e = |e| Error::invalid(run_name, format!("its offsets do not fit the masks: {e}"));
            shifted = crate::offsets::apply(masks, o).map_err(e)?;
            &shifted
        }
        None => masks,
    };
    // By name, once: a long take's frames are not searched for each of its frames.
    let index: HashMap<&str, usize> = masks.frame_names.iter().enumerate().map(|(f, name)| (name.as_str(), f)).collect();
    let cpu = CpuBackend::new(BodyModel::new(dims, run.levels), &masks.cameras, run.pso);
    let n = masks.cameras.len();
    let mut per_cam: Vec<Vec<(f64, &str)>> = vec![Vec::new(); n];
    let mut carried = 0;
    for fr in &run.frames {
        if fr.carried {
            carried += 1;
            continue;
        }
        let Some(&f) = index.get(fr.frame.as_str()) else {
            return Err(Error::invalid(
                run_name,
                format!("frame `{}` is not among the masks' frames in {}", fr.frame, masks.dir.display()),
            ));
        };
        let obs = masks.views(f)?;
        for (v, model) in cpu.render(&fr.pose).iter().enumerate() {
            if obs[v].count() > 0 {
                per_cam[v].push((model.iou(&obs[v]), &fr.frame));
            }
        }
    }
    let cameras: Vec<CameraScore> = masks
        .cameras
        .iter()
        .zip(&per_cam)
        .map(|(cam, s)| {
            let worst = s.iter().min_by(|a, b| a.0.total_cmp(&b.0));
            CameraScore {
                camera: cam.name.clone(),
                frames: s.len(),
                mean: (!s.is_empty()).then(|| s.iter().map(|x| x.0).sum::<f64>() / s.len() as f64),
                worst: worst.map(|w| w.0),
                worst_frame: worst.map(|w| w.1.to_string()),
            }
        })
        .collect();
    let means: Vec<f64> = cameras.iter().filter_map(|c| c.mean).collect();
    let mean = (!means.is_empty()).then(|| means.iter().sum::<f64>() / means.len() as f64);
    Ok(MaskScore { cameras, mean, carried })
}

/// The human-readable table.
pub fn report(s: &MaskScore) -> String {
    use std::fmt::Write;
    let mut out = format!("{:<16} {:>7} {:>7} {:>7}  worst frame\n", "camera", "frames", "mean", "worst");
    let f = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
    for c in &s.cameras {
        let _ = writeln!(
            out,
            "{:<16} {:>7} {:>7} {:>7}  {}",
            c.camera,
            c.frames,
            f(c.mean),
            f(c.worst),
            c.worst_frame.as_deref().unwrap_or("-")
        );
    }
    let _ = writeln!(out, "mean over the cameras: {}", f(s.mean));
    if s.carried > 0 {
        let _ = writeln!(out, "{} carried frame(s) not scored", s.carried);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::JOINT_NAMES;
    use crate::body::BodyDims;
    use crate::capture::{GroundTruth, TruthFrame};
    use crate::pso::PsoConfig;
    use crate::synth::studio_rig;

    #[test]
    fn the_model_scores_one_against_its_own_masks_and_less_against_others() {
        let dims = BodyDims::default();
        let cams = studio_rig(3, 96, 80);
        let pose = crate::body::skeleton::t_pose(&dims);
        let cpu = CpuBackend::new(BodyModel::new(dims, 2), &cams, PsoConfig::default());
        let own = cpu.render(&pose);
        // The second frame's masks: the subject 20 cm to the side in every view, and none in the third.
        let mut moved = pose;
        moved[1] += 0.2;
        let mut other = cpu.render(&moved);
        other[2] = crate::silhouette::Bitmask::new(96, 80);
        let masks = Capture::from_masks(cams, vec![own, other]);
        // The run: these poses in frames "0" and "1", as a ground truth turned into a run.
        let truth = |name: &str| TruthFrame { frame: name.into(), pose, joints: vec![[0.0; 3]; 21] };
        let names = JOINT_NAMES.iter().map(|s| s.to_string()).collect();
        let gt = GroundTruth { fps: 25.0, joint_names: names, frames: vec![truth("0"), truth("1")] };
        let mut run = TrackResult::from_truth(&gt, Some(dims), std::path::Path::new("poses.json")).unwrap();
        run.levels = 2;
        let s = score(&run, "poses.json", &masks).unwrap();
        assert_eq!(s.cameras[0].frames, 2);
        assert_eq!(s.cameras[2].frames, 1, "an empty mask is not scored");
        assert_eq!(s.cameras[2].mean, Some(1.0));
        for c in &s.cameras[..2] {
            assert!(c.worst.unwrap() < 0.9 && c.worst_frame.as_deref() == Some("1"), "{c:?}");
            assert!((c.mean.unwrap() - (1.0 + c.worst.unwrap()) / 2.0).abs() < 1e-12);
        }
        assert!(report(&s).contains("mean over the cameras"));
        // A frame the masks do not have is named.
        let mut seventh = run.frames[0].clone();
        seventh.frame = "7".into();
        run.frames.push(seventh);
        let e = score(&run, "poses.json", &masks).unwrap_err().to_string();
        assert!(e.contains("poses.json") && e.contains("`7`"), "{e}");
        // A carried frame is not scored; a run without its body cannot be.
        run.frames.truncate(2);
        run.frames[1].carried = true;
        let s = score(&run, "poses.json", &masks).unwrap();
        assert_eq!((s.cameras[0].frames, s.carried, s.cameras[0].mean), (1, 1, Some(1.0)));
        run.body = None;
        assert!(score(&run, "poses.json", &masks).unwrap_err().to_string().contains("no body"));
    }
}
