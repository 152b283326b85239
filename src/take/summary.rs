//! A finished take in a few numbers, for scripts (`track --json`): what was tracked, on what, how
//! fast, how well (the verdict and each camera's fit), and which files hold the result.

use super::TakeReport;
use crate::record::{Verdict, ViewFit};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The summary of one take.
#[derive(Debug, Clone, Serialize)]
pub struct TakeSummary {
    pub capture: PathBuf,
    pub out: PathBuf,
    pub frames: usize,
    pub resumed: usize,
    pub backend: String,
    pub seconds_per_frame: f64,
    pub iterations_per_frame: f64,
    pub verdict: Option<Verdict>,
    /// The model's IoU with the silhouettes and its keypoint agreement, the means over the cameras.
    pub model_iou: Option<f64>,
    pub keypoint_agreement: Option<f64>,
    pub cameras: Vec<ViewFit>,
    /// The filter the exports were smoothed with, in words; `None` where they were not.
    pub exports_filtered: Option<String>,
    /// The files written into `out`, by name.
    pub outputs: Vec<String>,
    pub load_s: f64,
    pub track_s: f64,
    pub write_s: f64,
}

impl TakeSummary {
    pub fn of(capture: &Path, out: &Path, report: &TakeReport) -> TakeSummary {
        let r = &report.result;
        let n = r.frames.len().max(1) as f64;
        let fits = r.view_fit.clone().unwrap_or_default();
        let mut outputs: Vec<String> =
            std::iter::once("poses.json").chain(crate::export::FILES.iter().copied()).map(str::to_string).collect();
        outputs.retain(|f| out.join(f).is_file());
        TakeSummary {
            capture: capture.to_path_buf(),
            out: out.to_path_buf(),
            frames: r.frames.len(),
            resumed: report.resumed,
            backend: r.backend.clone(),
            seconds_per_frame: r.frames.iter().map(|f| f.seconds).sum::<f64>() / n,
            iterations_per_frame: r.frames.iter().map(|f| f.iterations as f64).sum::<f64>() / n,
            verdict: r.verdict,
            model_iou: r.model_iou(),
            keypoint_agreement: Verdict::keypoints_mean(&fits),
            cameras: fits,
            exports_filtered: r.filtered.as_ref().map(|f| f.description.clone()),
            outputs,
            load_s: report.load_s,
            track_s: report.track_s,
            write_s: report.write_s,
        }
    }
}
