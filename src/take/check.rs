//! The check after tracking: how well the tracked model explains each camera's silhouettes (and
//! its keypoints, where there are any), one line for the user, and the warnings that follow (a camera whose calibration looks wrong).

use super::Events;
use crate::body::BodyModel;
use crate::capture::Capture;
use crate::cpu::CpuBackend;
use crate::error::Result;
use crate::pso::PsoConfig;
use crate::record::{TrackResult, Verdict, ViewFit};
use std::path::Path;

/// [`view_check`] of `result`, said to `events` and kept in `result.view_fit`.
pub(super) fn check(
    capture: &Capture,
    model: &BodyModel,
    cfg: PsoConfig,
    result: &mut TrackResult,
    capture_dir: &Path,
    events: &mut dyn Events,
) -> Result<()> {
    // A segmented capture's frames are all segmented now (the load segmented a few).
    if capture.silhouettes.is_segmented() {
        for w in crate::capture::empty_view_warnings(capture).unwrap_or_default() {
            events.message(&format!("warning: {}: {w}", capture_dir.display()));
        }
    }
    let (fits, warnings) = view_check(capture, model, cfg, result)?;
    // The load's warnings already name the frames a camera is left out of; poses.json keeps the count.
    let line: Vec<String> = fits
        .iter()
        .map(|v| {
            let cut = if v.cut > 0 { format!(" (cut by the border in {} frames, down-weighted)", v.cut) } else { String::new() };
            let kp = v.keypoints.map_or(String::new(), |k| format!(" (keypoints {k:.2})"));
            format!("{} {}{kp}{cut}", v.camera, v.iou.map_or("-".to_string(), |x| format!("{x:.2}")))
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
    let (verdict, mean) = Verdict::of(&fits);
    let kp = match Verdict::keypoints_mean(&fits) {
        Some(k) => format!(
            "; keypoint agreement {k:.2} (good: {} or more in each, failed: under {} on average)",
            Verdict::GOOD_KEYPOINTS,
            Verdict::FAILED_KEYPOINTS
        ),
        None => String::new(),
    };
    events.message(&format!(
        "verdict: {} (model IoU {mean:.2}, the mean over the cameras; good: {} or more in each, failed: under {} on average{kp})",
        verdict.name(),
        Verdict::GOOD_IOU,
        Verdict::FAILED_IOU
    ));
    result.view_fit = Some(fits);
    result.verdict = Some(verdict);
    Ok(())
}

/// Frames the view check renders (spread over the take): a bound on its cost for long takes.
pub const VIEW_CHECK_FRAMES: usize = 50;

/// The frames of a take of `n` that the view check looks at (those of them that were fitted, not
/// carried): at most [`VIEW_CHECK_FRAMES`], evenly spread. Known before tracking, so that a
/// segmented capture keeps their masks as it makes them (`Silhouettes::keep`).
pub fn view_check_frames(n: usize) -> Vec<usize> {
    (0..n).step_by(n.div_ceil(VIEW_CHECK_FRAMES).max(1)).collect()
}

/// How well the tracked model explains each camera's silhouettes: the mean IoU of the model's
/// silhouette with the observed one (and, where the view has keypoints, the mean of the fitness's
/// keypoint term, `cpu::keypoints`: 1 on the spot, 1/2 at 5 % of the person's size), over up to [`VIEW_CHECK_FRAMES`] fitted frames spread over the
/// take (the model rendered on the CPU), and the warnings that follow from it: a camera whose
/// silhouettes the model never overlaps (its calibration is wrong, or it is another camera's),
/// which the fitness alone does not tell as long as the other views fit.
pub fn view_check(capture: &Capture, model: &BodyModel, cfg: PsoConfig, r: &TrackResult) -> Result<(Vec<ViewFit>, Vec<String>)> {
    let sample: Vec<usize> = view_check_frames(r.frames.len()).into_iter().filter(|&f| !r.frames[f].carried).collect();
    if sample.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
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
    let agreement = keypoint_agreement(capture, r, &sample);
    let mut left_out = vec![0usize; n];
    for f in 0..r.frames.len() {
        for (v, &z) in capture.silhouettes.counts(f)?.iter().enumerate() {
            left_out[v] += (z == 0) as usize;
        }
    }
    let fits = (0..n)
        .map(|v| ViewFit {
            camera: capture.cameras[v].name.clone(),
            frames: seen[v],
            iou: (seen[v] > 0).then(|| iou[v] / seen[v] as f64),
            keypoints: agreement[v],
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
                 (leave it out with `cameras`, or check it)",
                capture.cameras[v].name, seen[v]
            )
        })
        .collect();
    Ok((fits, warnings))
}

/// Per camera, the mean over the `sample` frames that have keypoints in it of the fitness's
/// keypoint term for the tracked joints (`cpu::keypoints`); `None` for a camera without any.
fn keypoint_agreement(capture: &Capture, r: &TrackResult, sample: &[usize]) -> Vec<Option<f64>> {
    let n = capture.cameras.len();
    let (mut with_kp, mut sum) = (vec![0usize; n], vec![0f64; n]);
    let projectors: Vec<_> = capture.cameras.iter().map(|c| c.projector()).collect();
    for &f in sample {
        let joints: Vec<glam::Vec3> = r.frames[f].joints.iter().map(|&j| glam::Vec3::from(j)).collect();
        for (v, k) in capture.keypoints(f).iter().enumerate().filter(|(_, k)| !k.points.is_empty()) {
            with_kp[v] += 1;
            sum[v] += crate::cpu::keypoints::keypoint_term(&projectors[v], &joints, k) as f64;
        }
    }
    (0..n).map(|v| (with_kp[v] > 0).then(|| sum[v] / with_kp[v] as f64)).collect()
}
