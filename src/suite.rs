//! The accuracy suite: films every motion clip of a folder at a synthetic rig, tracks each with the
//! given settings and reports, per clip, what a user of a motion-capture tool asks of it: the mean
//! error over the paper's Table 3 joints, the worst joint, the worst frame, how many frames were
//! lost (over 10 cm) and how fast the tracker found the subject again, the first frame's error and
//! the seconds per frame; and the suite's mean over the clips.
//!
//! Three forms, one code path: [`Form::Full`] is the paper's rig (10 views, 720x576, 25 fps, every
//! frame of every clip); [`Form::Quick`] tracks each clip's hardest stretch (the window of
//! [`QUICK_FRAMES`] frames where the joints move most) with 6 views of 240x192, 5 to 8 minutes
//! on two cores; [`Form::Small`] is a few frames at a low resolution, for CI.

use crate::backend::Backend;
use crate::body::skeleton::{JOINT_NAMES, TABLE3_JOINTS};
use crate::body::{BodyDims, BodyModel};
use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::pso::PsoConfig;
use crate::record::TrackResult;
use crate::synth::keypoints::KeypointNoise;
use crate::synth::{Motion, SynthConfig};
use crate::track::Tracker;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Frames of each clip's hardest stretch in the quick form.
pub const QUICK_FRAMES: usize = 16;
/// Frames of each clip's hardest stretch in the small form.
pub const SMALL_FRAMES: usize = 4;
/// A frame whose mean error is above this is lost...
pub const LOST_CM: f64 = 10.0;
/// ...and found again once the error is back under this.
pub const FOUND_CM: f64 = 5.0;

/// How much of every clip the suite films, and at which rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Form {
    Full,
    Quick,
    Small,
}

crate::choices::named_choices!(Form, "form", { Full => "full", Quick => "quick", Small => "small" });

impl Form {
    /// Cameras, width and height of the rig.
    pub fn rig(self) -> (usize, u32, u32) {
        match self {
            Form::Full => (10, 720, 576),
            Form::Quick => (6, 240, 192),
            Form::Small => (6, 240, 192),
        }
    }

    /// Frames tracked per clip (`None`: all of them).
    pub fn frames(self) -> Option<usize> {
        match self {
            Form::Full => None,
            Form::Quick => Some(QUICK_FRAMES),
            Form::Small => Some(SMALL_FRAMES),
        }
    }
}

/// One clip's result.
#[derive(Debug, Clone, Serialize)]
pub struct ClipReport {
    /// The clip's file name without `.bvh`.
    pub clip: String,
    /// The frames tracked, of the clip resampled to 25 fps.
    pub first_frame: usize,
    pub frames: usize,
    /// Mean over the 16 Table 3 joints and all frames, cm.
    pub mean_cm: f64,
    /// The Table 3 joint with the largest mean error, and that mean.
    pub worst_joint: String,
    pub worst_joint_cm: f64,
    /// The largest per-frame mean error, cm.
    pub worst_frame_cm: f64,
    /// Frames whose mean error is above [`LOST_CM`].
    pub frames_lost: usize,
    /// The longest time, in frames, from a lost frame until the error is back under [`FOUND_CM`]
    /// (0 when no frame was lost); `None` when the clip ends before that.
    pub frames_to_recover: Option<usize>,
    pub frame0_cm: f64,
    pub last_frame_cm: f64,
    /// Frames where the recovery search replaced the first fit.
    pub recovered: usize,
    pub seconds_per_frame: f64,
    pub iterations_per_frame: f64,
    /// Per-frame mean error, cm.
    pub per_frame_cm: Vec<f64>,
    /// Per frame, the fitness of the true pose against the tracked one's, both scored on the
    /// frame's silhouettes: where the truth scores higher the search missed it; where the tracked
    /// pose scores higher while far from the truth, the fitness itself points away from it.
    pub truth_fitness: Vec<f64>,
    /// Frames where the true pose fits the silhouettes better than the tracked one.
    pub truth_fits_better: usize,
    /// The mean over frames of the truth's fitness minus the tracked pose's: what the search
    /// left of what the fitness already prefers (negative where it found better than the truth).
    pub fitness_gap: f64,
}

/// The whole suite's result.
#[derive(Debug, Clone, Serialize)]
pub struct SuiteReport {
    pub form: Form,
    /// Whether stretches started from nothing rather than from their first true pose.
    pub cold: bool,
    pub cameras: usize,
    pub width: u32,
    pub height: u32,
    pub backend: String,
    pub commit: String,
    pub pso: PsoConfig,
    pub levels: u32,
    /// The synthetic keypoints' faults, where the clips had keypoints.
    pub keypoints: Option<KeypointNoise>,
    pub clips: Vec<ClipReport>,
    /// Mean of the clips' means, cm.
    pub mean_cm: f64,
    pub seconds_per_frame: f64,
}

/// The `.bvh` files of `dir`, sorted by name.
pub fn clips(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut v: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("bvh")) && p.is_file())
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(Error::invalid(dir, "holds no .bvh motion clips"));
    }
    Ok(v)
}

/// The start of the window of `len` frames over which the joints move most (summed distance
/// between consecutive frames): the clip's hardest stretch for a tracker that follows motion.
pub fn hardest_window(joints: &[Vec<glam::Vec3>], len: usize) -> usize {
    if joints.len() <= len {
        return 0;
    }
    let step: Vec<f32> = joints.windows(2).map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| a.distance(*b)).sum()).collect();
    // Window [s, s + len) holds the steps s .. s + len - 1.
    (0..=joints.len() - len).max_by(|&a, &b| window_sum(&step, a, len).total_cmp(&window_sum(&step, b, len)).then(b.cmp(&a))).unwrap_or(0)
}

fn window_sum(step: &[f32], start: usize, len: usize) -> f32 {
    step[start..start + len - 1].iter().sum()
}

/// The synthetic capture of one clip in `form`: the whole clip, or its hardest stretch.
pub fn film_clip(path: &Path, form: Form, body: BodyDims, keypoints: Option<KeypointNoise>) -> Result<(Capture, usize)> {
    let (cameras, width, height) = form.rig();
    let mut cfg =
        SynthConfig { motion: Motion::File(path.to_path_buf()), cameras, width, height, body, keypoints, ..SynthConfig::default() };
    let start = match form.frames() {
        None => 0,
        Some(len) => {
            let poses = crate::synth::motion_poses(&cfg)?;
            let skel = crate::body::Skeleton::new(body);
            let joints: Vec<Vec<glam::Vec3>> = poses.iter().map(|p| skel.joints(p).to_vec()).collect();
            let s = hardest_window(&joints, len);
            cfg.frames = Some(s..(s + len).min(poses.len()));
            s
        }
    };
    Ok((crate::synth::film(&cfg)?, start))
}

/// Evaluates one tracked clip.
pub fn clip_report(clip: &str, first_frame: usize, capture: &Capture, run: &TrackResult, truth_fitness: Vec<f64>) -> Result<ClipReport> {
    let gt = capture.ground_truth.as_ref().ok_or_else(|| Error::Usage(format!("{clip}: no ground truth")))?;
    let e = crate::eval::evaluate(&[(clip.to_string(), run.clone())], Some(gt))?;
    let (worst_joint, worst_joint_cm) = TABLE3_JOINTS
        .iter()
        .map(|&j| (JOINT_NAMES[j], e.joints[JOINT_NAMES[j]].mean_cm))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("16 joints");
    let n = run.frames.len().max(1) as f64;
    Ok(ClipReport {
        clip: clip.to_string(),
        first_frame,
        frames: run.frames.len(),
        mean_cm: e.mean_cm,
        worst_joint: worst_joint.to_string(),
        worst_joint_cm,
        worst_frame_cm: e.frames.iter().copied().fold(0.0, f64::max),
        frames_lost: e.frames.iter().filter(|&&c| c > LOST_CM).count(),
        frames_to_recover: frames_to_recover(&e.frames),
        frame0_cm: e.frames.first().copied().unwrap_or(f64::NAN),
        last_frame_cm: e.frames.last().copied().unwrap_or(f64::NAN),
        recovered: run.frames.iter().filter(|f| f.recovered).count(),
        seconds_per_frame: run.frames.iter().map(|f| f.seconds).sum::<f64>() / n,
        iterations_per_frame: run.frames.iter().map(|f| f.iterations as f64).sum::<f64>() / n,
        per_frame_cm: e.frames,
        truth_fits_better: truth_fitness.iter().zip(&run.frames).filter(|(t, f)| **t > f.fitness).count(),
        fitness_gap: truth_fitness.iter().zip(&run.frames).map(|(t, f)| t - f.fitness).sum::<f64>() / n,
        truth_fitness,
    })
}

/// The fitness of every frame's true pose, scored as the tracker scored its own (each frame's
/// silhouettes and keypoints loaded first). The last frame's stay loaded.
pub fn truth_fitness(backend: &mut dyn Backend, capture: &Capture) -> Result<Vec<f64>> {
    let gt = capture.ground_truth.as_ref().ok_or_else(|| Error::Usage("a capture without ground truth".into()))?;
    (0..capture.num_frames())
        .map(|f| {
            backend.load_frame(&capture.views(f)?)?;
            backend.load_keypoints(capture.keypoints(f))?;
            backend.score(&gt.frames[f].pose)
        })
        .collect()
}

/// The longest stretch from a frame above [`LOST_CM`] to the next frame under [`FOUND_CM`]; `None`
/// when the error never comes back under it before the end.
pub fn frames_to_recover(per_frame: &[f64]) -> Option<usize> {
    let mut longest = 0;
    let mut lost_at = None;
    for (f, &c) in per_frame.iter().enumerate() {
        match lost_at {
            None if c > LOST_CM => lost_at = Some(f),
            Some(l) if c < FOUND_CM => {
                longest = longest.max(f - l);
                lost_at = None;
            }
            _ => {}
        }
    }
    if lost_at.is_some() {
        None
    } else {
        Some(longest)
    }
}

/// How the suite films its clips.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filming {
    pub form: Form,
    /// Every stretch starts from nothing (the automatic initialisation), as the full form always does.
    pub cold: bool,
    /// Synthetic 2-D keypoints with these faults beside the silhouettes (`synth::keypoints`).
    pub keypoints: Option<KeypointNoise>,
}

/// Runs the suite on every clip of `dir`: `backend` is made once (every clip is filmed by the same
/// rig), `done(report)` is called after each clip.
pub fn run(
    dir: &Path,
    filming: Filming,
    cfg: PsoConfig,
    levels: u32,
    make_backend: impl FnOnce(&BodyModel, &[crate::camera::Camera]) -> Result<Box<dyn Backend>>,
    mut done: impl FnMut(&ClipReport, &TrackResult),
) -> Result<SuiteReport> {
    let Filming { form, cold, keypoints } = filming;
    let paths = clips(dir)?;
    let body = BodyDims::default();
    let model = BodyModel::new(body, levels);
    let (cameras, width, height) = form.rig();
    let mut backend = make_backend(&model, &crate::synth::studio_rig(cameras, width, height))?;
    let mut reports = Vec::new();
    for path in &paths {
        let clip = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let (capture, start) = film_clip(path, form, body, keypoints)?;
        let mut tracker = Tracker { backend: backend.as_mut(), skeleton: model.skeleton.clone(), cfg, levels };
        // A stretch from the middle of a clip starts from its first true pose: the quick and
        // small forms measure following hard motion; only the full form measures finding the
        // subject on the first frame.
        let known = match (form, cold) {
            (Form::Full, _) | (_, true) => None,
            _ => capture.ground_truth.as_ref().map(|g| g.frames[0].pose),
        };
        let run = tracker.track_from(&capture, known, |_, _, _| {})?;
        let truth = truth_fitness(backend.as_mut(), &capture)?;
        let r = clip_report(&clip, start, &capture, &run, truth)?;
        done(&r, &run);
        reports.push(r);
    }
    let msgs = backend.validation_messages();
    if let Some(m) = msgs.first() {
        return Err(Error::Usage(format!("the Vulkan validation layers reported {} messages; the first: {m}", msgs.len())));
    }
    let k = reports.len() as f64;
    let frames: usize = reports.iter().map(|r| r.frames).sum();
    Ok(SuiteReport {
        form,
        cold: cold || form == Form::Full,
        cameras,
        width,
        height,
        backend: backend.name(),
        commit: crate::COMMIT.to_string(),
        pso: cfg,
        levels,
        keypoints,
        mean_cm: reports.iter().map(|r| r.mean_cm).sum::<f64>() / k,
        seconds_per_frame: reports.iter().map(|r| r.seconds_per_frame * r.frames as f64).sum::<f64>() / frames.max(1) as f64,
        clips: reports,
    })
}

/// The header of [`table`]'s rows.
pub const TABLE_HEADER: &str = "| clip | frames | mean cm | worst joint (mean cm) | worst frame cm | frames > 10 cm | frames to recover | frame 0 cm | last frame cm | re-searched | truth fits better | fitness gap | evaluations/frame | s/frame |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|";

/// One clip as a row of the Markdown table.
pub fn table_row(r: &ClipReport) -> String {
    let recover = r.frames_to_recover.map_or("**lost at the end**".to_string(), |n| n.to_string());
    format!(
        "| {} | {}..{} | {:.2} | {} {:.1} | {:.1} | {} | {} | {:.1} | {:.1} | {} | {} | {:.3} | {:.0} | {:.2} |",
        r.clip,
        r.first_frame,
        r.first_frame + r.frames,
        r.mean_cm,
        r.worst_joint,
        r.worst_joint_cm,
        r.worst_frame_cm,
        r.frames_lost,
        recover,
        r.frame0_cm,
        r.last_frame_cm,
        r.recovered,
        r.truth_fits_better,
        r.fitness_gap,
        r.iterations_per_frame,
        r.seconds_per_frame
    )
}

/// The suite as a Markdown table, with its settings and the suite's mean.
pub fn table(s: &SuiteReport) -> String {
    let mut out = format!(
        "suite ({} form{}: {} views, {}x{}, 25 fps) on {}, commit {}; {} particles, {} fitness, passes {}/{}, predict {}, motion spread {}, recover drop {}, first starts {}, first steps {}, first keep {}, torso root {}, limb steps {}, carry {}{}\n\n{TABLE_HEADER}\n",
        s.form.name(),
        if s.cold { ", cold starts" } else { ", from the true first pose" },
        s.cameras,
        s.width,
        s.height,
        s.backend,
        s.commit,
        s.pso.particles,
        s.pso.fitness.name(),
        s.pso.first_passes,
        s.pso.passes,
        s.pso.predict,
        s.pso.motion_spread,
        s.pso.recover_drop,
        s.pso.first_starts,
        s.pso.first_steps.name(),
        s.pso.first_keep,
        s.pso.torso_root,
        s.pso.limb_steps.name(),
        s.pso.carry.name(),
        match &s.keypoints {
            Some(k) => format!(
                "; keypoints (noise {} px, outliers {}, swaps {}) at weight {}",
                k.sigma_px, k.outliers, k.swaps, s.pso.keypoint_weight
            ),
            None => String::new(),
        }
    );
    for r in &s.clips {
        out.push_str(&table_row(r));
        out.push('\n');
    }
    out.push_str(&format!(
        "| **suite mean** | {} clips | **{:.2}** | | | | | | | | {} | {:.3} | {:.0} | {:.2} |\n",
        s.clips.len(),
        s.mean_cm,
        s.clips.iter().map(|c| c.truth_fits_better).sum::<usize>(),
        s.clips.iter().map(|c| c.fitness_gap).sum::<f64>() / s.clips.len().max(1) as f64,
        s.clips.iter().map(|c| c.iterations_per_frame * c.frames as f64).sum::<f64>()
            / s.clips.iter().map(|c| c.frames).sum::<usize>().max(1) as f64,
        s.seconds_per_frame
    ));
    out
}

/// Where a suite writes its outputs: every clip's poses (`<clip>.poses.json`), `suite.json` and
/// `suite.md`, in one folder.
pub struct SuiteOutput {
    dir: PathBuf,
}

impl SuiteOutput {
    /// The folder `dir` for the clips of `motions`, checked before the hours of tracking: none of
    /// its files may exist unless `force`. Made if missing.
    pub fn prepare(dir: &Path, motions: &Path, force: bool) -> Result<SuiteOutput> {
        let names =
            clips(motions)?.iter().filter_map(|p| p.file_stem()).map(|s| format!("{}.poses.json", s.to_string_lossy())).collect::<Vec<_>>();
        for n in names.iter().map(String::as_str).chain(["suite.json", "suite.md"]) {
            let p = dir.join(n);
            if !force && p.exists() {
                return Err(Error::invalid(&p, "already exists (pass `force` to replace it)"));
            }
        }
        std::fs::create_dir_all(dir).map_err(|e| Error::invalid(dir, format!("cannot create: {e}")))?;
        Ok(SuiteOutput { dir: dir.to_path_buf() })
    }

    /// One clip's poses.
    pub fn write_clip(&self, clip: &str, run: &TrackResult) -> Result<()> {
        let bytes = serde_json::to_vec_pretty(run).map_err(|e| Error::Usage(format!("{clip}.poses.json: {e}")))?;
        crate::error::write_atomic(&self.dir.join(format!("{clip}.poses.json")), &bytes)
    }

    /// The suite's report, as JSON and as its table.
    pub fn write_report(&self, report: &SuiteReport) -> Result<()> {
        let json = serde_json::to_vec_pretty(report).map_err(|e| Error::Usage(format!("suite.json: {e}")))?;
        crate::error::write_atomic(&self.dir.join("suite.json"), &json)?;
        crate::error::write_atomic(&self.dir.join("suite.md"), table(report).as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_hardest_window_is_where_the_joints_move_most() {
        // One joint, still, then fast over frames 5..8, then still.
        let xs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0];
        let joints: Vec<Vec<Vec3>> = xs.iter().map(|&x| vec![Vec3::new(x, 0.0, 0.0)]).collect();
        // Windows of 4 frames: [5, 9) holds the three moving steps; [4, 8) and [6, 10) only two.
        assert_eq!(hardest_window(&joints, 4), 5);
        assert_eq!(hardest_window(&joints, 20), 0, "a clip shorter than the window is taken whole");
    }

    #[test]
    fn recovery_counts_frames_from_lost_to_found() {
        assert_eq!(frames_to_recover(&[1.0, 2.0, 3.0]), Some(0));
        // Lost at frame 1, 8 cm at frame 2 is not yet found, found at frame 4.
        assert_eq!(frames_to_recover(&[1.0, 12.0, 8.0, 11.0, 4.0, 20.0, 3.0]), Some(3));
        assert_eq!(frames_to_recover(&[1.0, 12.0, 4.0, 11.0, 6.0]), None, "ends lost");
    }
}
