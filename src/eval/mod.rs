//! Evaluation of tracked runs: error per joint (mean and max) and per frame against the ground
//! truth, and the run-to-run spread per joint (the paper's Table 3 sigma) when given several runs;
//! where there is no ground truth, the model's overlap with masks ([`masks`]).

pub mod masks;

use crate::body::skeleton::{JOINT_NAMES, TABLE3_JOINTS};
use crate::capture::GroundTruth;
use crate::error::{Error, Result};
use crate::record::TrackResult;
use glam::Vec3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct JointError {
    pub mean_cm: f64,
    pub max_cm: f64,
}

/// The evaluation of one or more runs of the same capture.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// Mean error over the 16 joints of the paper's Table 3, all frames and runs (cm).
    pub mean_cm: f64,
    /// Per joint (all 21), over all frames and runs.
    pub joints: BTreeMap<String, JointError>,
    /// Per frame: the mean over the 16 joints, averaged over runs (cm).
    pub frames: Vec<f64>,
    /// Per joint: the run-to-run standard deviation of its position, averaged over frames (cm);
    /// empty for a single run.
    pub sigma_cm: BTreeMap<String, f64>,
    pub runs: usize,
    /// Jitter: the mean of the 16 joints' frame-to-frame acceleration, |p(f+1) - 2 p(f) +
    /// p(f-1)|, over the frames and runs (cm per frame squared; 0 for fewer than 3 frames).
    #[serde(default)]
    pub jitter_cm: f64,
}

/// The runs' jitter ([`Evaluation::jitter_cm`]).
pub fn jitter_cm(runs: &[(String, TrackResult)]) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for (_, r) in runs {
        for w in r.frames.windows(3) {
            for &j in &TABLE3_JOINTS {
                sum += (v(w[2].joints[j]) - 2.0 * v(w[1].joints[j]) + v(w[0].joints[j])).length() as f64 * 100.0;
                count += 1;
            }
        }
    }
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}

fn v(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

/// Checks that every run covers the ground truth's frames, in the same order.
fn check(runs: &[(String, TrackResult)], truth: Option<&GroundTruth>) -> Result<usize> {
    let n = runs[0].1.frames.len();
    for (name, r) in runs {
        if r.frames.len() != n {
            return Err(Error::invalid(name, format!("{} frames, but {} has {}", r.frames.len(), runs[0].0, n)));
        }
        if r.frames.iter().any(|f| f.joints.len() != JOINT_NAMES.len()) {
            return Err(Error::invalid(name, format!("expected {} joints per frame", JOINT_NAMES.len())));
        }
        if let Some(gt) = truth {
            for f in &r.frames {
                if !gt.frames.iter().any(|g| g.frame == f.frame) {
                    return Err(Error::invalid(name, format!("frame `{}` is not in the capture's ground truth", f.frame)));
                }
            }
        }
    }
    Ok(n)
}

/// Evaluates runs (`(file name, result)`) against the ground truth, or only their spread without it.
pub fn evaluate(runs: &[(String, TrackResult)], truth: Option<&GroundTruth>) -> Result<Evaluation> {
    if runs.is_empty() {
        return Err(Error::Usage("no runs to evaluate".into()));
    }
    let n = check(runs, truth)?;
    let mut joints = BTreeMap::new();
    let mut frames = vec![0.0; n];
    let mut mean_cm = f64::NAN;
    if let Some(gt) = truth {
        let mut sum = [0.0f64; 21];
        let mut max = [0.0f64; 21];
        for (_, r) in runs {
            for (fi, f) in r.frames.iter().enumerate() {
                let g = gt.frames.iter().find(|g| g.frame == f.frame).expect("checked above");
                let mut frame_sum = 0.0;
                for j in 0..JOINT_NAMES.len() {
                    let e = (v(f.joints[j]) - v(g.joints[j])).length() as f64 * 100.0;
                    sum[j] += e;
                    max[j] = max[j].max(e);
                    if TABLE3_JOINTS.contains(&j) {
                        frame_sum += e;
                    }
                }
                frames[fi] += frame_sum / TABLE3_JOINTS.len() as f64 / runs.len() as f64;
            }
        }
        let count = (n * runs.len()) as f64;
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            joints.insert(name.to_string(), JointError { mean_cm: sum[j] / count, max_cm: max[j] });
        }
        mean_cm = TABLE3_JOINTS.iter().map(|&j| sum[j] / count).sum::<f64>() / TABLE3_JOINTS.len() as f64;
    }
    let mut sigma_cm = BTreeMap::new();
    if runs.len() > 1 {
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            let mut s = 0.0;
            for fi in 0..n {
                let ps: Vec<Vec3> = runs.iter().map(|(_, r)| v(r.frames[fi].joints[j])).collect();
                let mean = ps.iter().copied().sum::<Vec3>() / ps.len() as f32;
                let var = ps.iter().map(|p| (*p - mean).length_squared() as f64).sum::<f64>() / (ps.len() - 1) as f64;
                s += var.sqrt() * 100.0;
            }
            sigma_cm.insert(name.to_string(), s / n as f64);
        }
    }
    Ok(Evaluation { mean_cm, joints, frames, sigma_cm, runs: runs.len(), jitter_cm: jitter_cm(runs) })
}

/// [`evaluate`] of the runs at `runs` (poses.json files, or folders holding one) against the
/// ground truth of the capture at `capture`, or, without one, for the spread over two runs or
/// more; also whether there was a ground truth. With `exported`, each run as its exports show it
/// (its filtered poses, where it has them).
pub fn evaluate_paths(runs: &[PathBuf], capture: &Path, exported: bool) -> Result<(Evaluation, bool)> {
    let mut loaded = Vec::new();
    for r in runs {
        let p = crate::record::run_files(r).1;
        let run = TrackResult::load(&p)?;
        let run = if exported { run.exported().into_owned() } else { run };
        loaded.push((p.display().to_string(), run));
    }
    if !capture.is_dir() {
        return Err(Error::invalid(capture, "not a capture directory"));
    }
    let gt_path = capture.join("ground_truth.json");
    let gt = if gt_path.exists() { Some(GroundTruth::load(&gt_path)?) } else { None };
    if gt.is_none() && loaded.len() < 2 {
        return Err(Error::invalid(&gt_path, "missing, and a single run has no spread to report; give the ground truth or several runs"));
    }
    Ok((evaluate(&loaded, gt.as_ref())?, gt.is_some()))
}

/// The human-readable report.
pub fn report(e: &Evaluation, has_truth: bool) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    if has_truth {
        let _ = writeln!(s, "error per joint over {} frame(s) x {} run(s), cm", e.frames.len(), e.runs);
        let _ = writeln!(s, "{:<12} {:>8} {:>8}{}", "joint", "mean", "max", if e.runs > 1 { "    sigma" } else { "" });
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            let je = e.joints[*name];
            let mark = if TABLE3_JOINTS.contains(&j) { "" } else { "  (not in Table 3)" };
            let sig = e.sigma_cm.get(*name).map_or(String::new(), |x| format!(" {x:>8.2}"));
            let _ = writeln!(s, "{name:<12} {:>8.2} {:>8.2}{sig}{mark}", je.mean_cm, je.max_cm);
        }
        let _ = writeln!(s, "mean over the 16 joints of Table 3: {:.2} cm", e.mean_cm);
        let _ = writeln!(s, "jitter (their mean frame-to-frame acceleration): {:.3} cm/frame^2", e.jitter_cm);
        let _ = writeln!(s, "\nerror per frame (mean of the 16 joints), cm");
        for (i, x) in e.frames.iter().enumerate() {
            let _ = writeln!(s, "{i:>5} {x:>8.2}");
        }
    } else {
        let _ = writeln!(s, "no ground truth: run-to-run spread per joint over {} runs, cm", e.runs);
        for (name, x) in &e.sigma_cm {
            let _ = writeln!(s, "{name:<12} {x:>8.2}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::TruthFrame;
    use crate::pso::PsoConfig;
    use crate::record::FrameResult;

    fn run(dx: f32) -> TrackResult {
        let frames = (0..2)
            .map(|f| FrameResult {
                frame: format!("{f:06}"),
                pose: [0.0; 32],
                joints: (0..21).map(|j| [j as f32 + dx, f as f32, 0.0]).collect(),
                fitness: 1.0,
                iterations: 1,
                seconds: 0.0,
                recovered: false,
                views: 2,
                carried: false,
                cut: Vec::new(),
            })
            .collect();
        TrackResult {
            capture: "c".into(),
            commit: String::new(),
            backend: "cpu".into(),
            pso: PsoConfig::default(),
            levels: 2,
            joint_names: vec![],
            dof_names: vec![],
            frames,
            fps: 25.0,
            body: None,
            offsets: None,
            world: crate::record::World::default(),
            view_fit: None,
            verdict: None,
            keypoints: None,
            cameras_refined: None,
            lab_frame: None,
            body_measured: None,
            shape_fit: None,
            filtered: None,
        }
    }

    #[test]
    fn errors_and_spread_by_hand() {
        let truth = GroundTruth {
            fps: 25.0,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            frames: (0..2)
                .map(|f| TruthFrame {
                    frame: format!("{f:06}"),
                    pose: [0.0; 32],
                    joints: (0..21).map(|j| [j as f32, f as f32, 0.0]).collect(),
                })
                .collect(),
        };
        // Two runs, 1 cm and 3 cm off along x: mean error 2 cm, max 3 cm, sample sigma sqrt(2) cm.
        let e = evaluate(&[("a".into(), run(0.01)), ("b".into(), run(0.03))], Some(&truth)).unwrap();
        assert!((e.mean_cm - 2.0).abs() < 1e-3, "{}", e.mean_cm);
        assert!((e.joints["l_wrist"].max_cm - 3.0).abs() < 1e-3);
        assert!((e.sigma_cm["l_wrist"] - 2f64.sqrt()).abs() < 1e-3);
        assert_eq!(e.frames.len(), 2);
        // A run of another length is refused, naming it.
        let mut short = run(0.0);
        short.frames.pop();
        let err = evaluate(&[("a".into(), run(0.0)), ("short.json".into(), short)], Some(&truth)).unwrap_err().to_string();
        assert!(err.contains("short.json") && err.contains("1 frames"), "{err}");
    }
}
