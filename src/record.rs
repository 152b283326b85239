//! The run record: what `poses.json` holds (a [`TrackResult`] of [`FrameResult`]s) and the
//! satellites a take adds to it (how each view fitted, the keypoints used, the body's shape fit),
//! with the checks that eval and export rely on when a file is read back.

use crate::body::skeleton::{Pose, DOFS, JOINT_NAMES};
use crate::pso::PsoConfig;
use crate::Result;
use serde::{Deserialize, Serialize};

/// One tracked frame, as written to `poses.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrameResult {
    pub frame: String,
    pub pose: Pose,
    /// Joint positions in metres, in `joint_names` order.
    pub joints: Vec<[f32; 3]>,
    pub fitness: f64,
    /// PSO iterations over the 11 steps (swarm evaluations, initial ones included).
    pub iterations: u32,
    pub seconds: f64,
    /// Whether the recovery search replaced the first fit (see [`PsoConfig::recover_drop`]).
    #[serde(default)]
    pub recovered: bool,
    /// Views whose silhouette held the subject in this frame (the others are left out of the
    /// fitness); 0 in files written before this was recorded.
    #[serde(default)]
    pub views: u32,
    /// Fewer than two views saw the subject: the pose is the previous frame's, not a fit.
    #[serde(default)]
    pub carried: bool,
    /// Views (calibration order) whose silhouette was cut by the image border in this frame, so
    /// that they counted less in its fitness (`pso::fitness::view_weight`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cut: Vec<u32>,
}

impl FrameResult {
    /// What a frame read back (from poses.json or a checkpoint) must hold before it is used:
    /// one joint per tracker joint, finite poses and joints within [`MAX_JOINT_M`], finite
    /// fitness and seconds.
    pub fn check(&self) -> std::result::Result<(), String> {
        let frame = &self.frame;
        if self.joints.len() != JOINT_NAMES.len() {
            return Err(format!("frame {frame}: {} joints (expected {})", self.joints.len(), JOINT_NAMES.len()));
        }
        if !self.pose.iter().chain(self.joints.iter().flatten()).all(|x| x.is_finite()) {
            return Err(format!("frame {frame}: a pose or joint value that is not a finite number"));
        }
        // A joint kilometres away is no tracked person (and would stretch plots and exports).
        if self.joints.iter().flatten().any(|x| x.abs() > MAX_JOINT_M) {
            return Err(format!("frame {frame}: a joint more than {MAX_JOINT_M} m from the origin"));
        }
        if !(self.fitness.is_finite() && self.seconds.is_finite() && self.seconds >= 0.0) {
            return Err(format!("frame {frame}: fitness {} or seconds {} not a finite number", self.fitness, self.seconds));
        }
        Ok(())
    }
}

/// A run as the user names it, its folder or its poses.json: the folder (where its refined
/// calibration and exports are) and the poses.json.
pub fn run_files(run: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    match run.is_dir() {
        true => (run.to_path_buf(), run.join("poses.json")),
        false => (run.parent().unwrap_or(std::path::Path::new(".")).to_path_buf(), run.to_path_buf()),
    }
}

/// The farthest a joint in a poses.json may lie from the world origin, in metres.
pub const MAX_JOINT_M: f32 = 10_000.0;

/// The content of `poses.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrackResult {
    pub capture: String,
    /// The commit of the tracker that wrote this file.
    #[serde(default)]
    pub commit: String,
    pub backend: String,
    pub pso: PsoConfig,
    pub levels: u32,
    pub joint_names: Vec<String>,
    pub dof_names: Vec<String>,
    pub frames: Vec<FrameResult>,
    /// Frames per second of the capture (its ground truth's, else 25 unless `track --fps`).
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// The body the tracker used (what BVH export needs for the bone lengths).
    #[serde(default)]
    pub body: Option<crate::body::BodyDims>,
    /// The cameras' time offsets the frames were tracked with, where there were any
    /// (`crate::offsets`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offsets: Option<Vec<crate::offsets::CameraOffset>>,
    /// The units and the up axis of the root positions and joints: the tracker's world (metres,
    /// Z up, X forward, Y left).
    #[serde(default)]
    pub world: World,
    /// How well the tracked model explains each camera's silhouettes (`take::view_check`), where
    /// it was checked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view_fit: Option<Vec<ViewFit>>,
    /// What `view_fit` says of the run as a whole ([`Verdict::of`]), where it was checked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<Verdict>,
    /// The 2-D keypoints the fitness used, per camera, where there were any (`--keypoints`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keypoints: Option<Vec<KeypointsUsed>>,
    /// How each camera's pose was refined from the keypoints before tracking, where it was
    /// (`track --refine-cameras`; the cameras are in the output's `calibration.refined.toml`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cameras_refined: Option<Vec<crate::keypoints::refine::CameraChange>>,
    /// What bringing the refined rig back onto the lab's calibration took out, where the cameras
    /// were refined (`camera::align`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lab_frame: Option<crate::keypoints::refine::LabFrame>,
    /// What the keypoints measured of the body, where it was measured from them (`track
    /// --keypoints` without a body file; `keypoints::measure`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_measured: Option<Vec<crate::keypoints::measure::Measured>>,
    /// The measured body's build and head as fitted to the silhouettes (`take`'s `fit_shape`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_fit: Option<ShapeFit>,
    /// The smoothed poses the exports were made from, where a filter made them
    /// ([`TrackResult::filter_with`]); the tracked ones stay in `frames`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filtered: Option<Filtered>,
}

/// A run's poses smoothed by `filter` (one per frame) and the joints recomputed from them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Filtered {
    pub filter: crate::filter::Filter,
    /// The filter in words.
    pub description: String,
    pub poses: Vec<Pose>,
    pub joints: Vec<Vec<[f32; 3]>>,
}

/// One camera's keypoints: the frames that had a detection, and the layout read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeypointsUsed {
    pub camera: String,
    pub frames: usize,
    pub layout: Option<String>,
}

/// One camera's fit: the mean IoU of the tracked model's silhouette with the observed one over
/// the `frames` checked where the camera saw the subject (`None` where it never did), and the
/// tracked frames whose silhouette in it was empty, so that it was left out of their fitness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewFit {
    pub camera: String,
    pub frames: usize,
    pub iou: Option<f64>,
    /// How well the model's joints project onto the view's 2-D keypoints (`cpu::keypoints`'s
    /// term, 0 to 1: 1/2 where they miss by 5 % of the person's size), where it had any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keypoints: Option<f64>,
    #[serde(default)]
    pub left_out: usize,
    /// Tracked frames whose silhouette in this camera was cut by the image border (down-weighted).
    #[serde(default)]
    pub cut: usize,
}

/// A run's verdict from how well the model explains each camera's silhouettes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Every camera that saw the subject at [`Verdict::GOOD_IOU`] or more.
    Good,
    /// The mean over the cameras at [`Verdict::FAILED_IOU`] or more, but not good.
    Poor,
    /// The mean under [`Verdict::FAILED_IOU`], or no camera saw the subject: the model is not
    /// where the person is.
    Failed,
}

impl Verdict {
    /// Measured: 0.74 to 0.83 per camera on the Pose2Sim demo, 0.76 to 0.80 on CI's 96x80
    /// synthetic captures; a model beside the subject overlaps nothing.
    pub const GOOD_IOU: f64 = 0.7;
    pub const FAILED_IOU: f64 = 0.3;
    /// The keypoint agreement (`ViewFit::keypoints`) that is good in a camera: the model's joints
    /// within the keypoint term's half-weight distance (5 % of the person's size) on average;
    /// under the failed one on average they miss by 2 or more times that: another place or person.
    pub const GOOD_KEYPOINTS: f64 = 0.5;
    pub const FAILED_KEYPOINTS: f64 = 0.2;

    /// The verdict of `fits`, and the mean IoU over the cameras that saw the subject (0 where none
    /// did). Where views had keypoints, their agreement counts too: good needs it in each of them,
    /// and a mean under [`Verdict::FAILED_KEYPOINTS`] fails the run.
    pub fn of(fits: &[ViewFit]) -> (Verdict, f64) {
        let seen: Vec<f64> = fits.iter().filter_map(|v| v.iou).collect();
        let mean = if seen.is_empty() { 0.0 } else { seen.iter().sum::<f64>() / seen.len() as f64 };
        let kp: Vec<f64> = fits.iter().filter_map(|v| v.keypoints).collect();
        let kp_failed = Verdict::keypoints_mean(fits).is_some_and(|k| k < Verdict::FAILED_KEYPOINTS);
        let verdict = if seen.is_empty() || mean < Verdict::FAILED_IOU || kp_failed {
            Verdict::Failed
        } else if seen.iter().all(|&x| x >= Verdict::GOOD_IOU) && kp.iter().all(|&k| k >= Verdict::GOOD_KEYPOINTS) {
            Verdict::Good
        } else {
            Verdict::Poor
        };
        (verdict, mean)
    }

    /// The mean keypoint agreement over the cameras that had keypoints; `None` without any.
    pub fn keypoints_mean(fits: &[ViewFit]) -> Option<f64> {
        let kp: Vec<f64> = fits.iter().filter_map(|v| v.keypoints).collect();
        (!kp.is_empty()).then(|| kp.iter().sum::<f64>() / kp.len() as f64)
    }
}

crate::choices::named_choices!(Verdict, "verdict", { Good => "good", Poor => "poor", Failed => "failed" });

/// How a file's coordinates are to be read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct World {
    pub units: String,
    pub up: String,
    pub forward: String,
}

impl Default for World {
    fn default() -> Self {
        World { units: "m".into(), up: "+Z".into(), forward: "+X".into() }
    }
}

pub(crate) fn default_fps() -> f64 {
    25.0
}

impl TrackResult {
    /// The model's IoU with the silhouettes, the mean over the cameras ([`Verdict::of`]), where
    /// the run was checked.
    pub fn model_iou(&self) -> Option<f64> {
        self.view_fit.as_ref().map(|f| Verdict::of(f).1)
    }

    /// Reads a poses.json and checks what eval and export rely on: at least one frame, a
    /// positive finite frame rate, finite poses and joints, one joint per name.
    pub fn load(path: &std::path::Path) -> Result<TrackResult> {
        Self::parse(&crate::error::read_text(path)?, path)
    }

    /// [`TrackResult::load`] of a file's text; `path` names it in errors.
    pub fn parse(text: &str, path: &std::path::Path) -> Result<TrackResult> {
        let r: TrackResult = serde_json::from_str(text).map_err(|e| crate::Error::invalid(path, format!("not a poses.json: {e}")))?;
        r.checked(path)
    }

    /// A run of `frames` of `capture` on `backend` with nothing else known: the default settings
    /// and frame rate, the tracker's joints and DOFs, no body, offsets or take's notes. Callers set
    /// what they know on top (`..TrackResult::bare(..)`).
    pub fn bare(capture: String, backend: String, frames: Vec<FrameResult>) -> TrackResult {
        TrackResult {
            capture,
            commit: crate::COMMIT.to_string(),
            backend,
            pso: PsoConfig::default(),
            levels: 0,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            dof_names: DOFS.iter().map(|d| d.name.to_string()).collect(),
            frames,
            fps: default_fps(),
            body: None,
            offsets: None,
            world: World::default(),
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

    /// Smooths the run's poses with `filter` (checked against its frame rate) for its exports,
    /// the joints recomputed from them with its body's bones; a take shorter than
    /// [`crate::filter::Filter::min_frames`] is left as tracked. A line saying what was done.
    pub fn filter_with(&mut self, filter: &crate::filter::Filter) -> Result<String> {
        filter.check(self.fps).map_err(crate::Error::Usage)?;
        self.filtered = None;
        let poses: Vec<Pose> = self.frames.iter().map(|f| f.pose).collect();
        let Some(smooth) = filter.apply(&poses, self.fps) else {
            return Ok(match filter.kind {
                crate::filter::FilterKind::None => "exports not filtered (filter none)".into(),
                _ => format!(
                    "exports not filtered: {} frames, fewer than {} ({})",
                    poses.len(),
                    filter.min_frames(self.fps),
                    filter.describe()
                ),
            });
        };
        let skeleton = crate::body::Skeleton::new(self.body.unwrap_or_default());
        let joints = smooth.iter().map(|p| skeleton.joints(p).iter().map(|j| j.to_array()).collect()).collect();
        let description = filter.describe();
        let line = format!("exports filtered: {description}");
        self.filtered = Some(Filtered { filter: *filter, description, poses: smooth, joints });
        Ok(line)
    }

    /// The run as its exports show it: the filtered poses and joints in place of the tracked
    /// ones, where there are any.
    pub fn exported(&self) -> std::borrow::Cow<'_, TrackResult> {
        let Some(f) = &self.filtered else { return std::borrow::Cow::Borrowed(self) };
        let mut r = self.clone();
        for ((fr, pose), joints) in r.frames.iter_mut().zip(&f.poses).zip(&f.joints) {
            (fr.pose, fr.joints) = (*pose, joints.clone());
        }
        std::borrow::Cow::Owned(r)
    }

    /// A synthetic capture's ground truth (`path`, its ground_truth.json) as a run, so that it is
    /// exported in the same files and marker sets as a tracked run and compared in other tools.
    /// It has no fitness (0), no iterations and no backend (`"ground truth"`); it is checked as a
    /// poses.json is.
    pub fn from_truth(
        gt: &crate::capture::GroundTruth,
        body: Option<crate::body::BodyDims>,
        path: &std::path::Path,
    ) -> Result<TrackResult> {
        let frames = gt
            .frames
            .iter()
            .map(|f| FrameResult {
                frame: f.frame.clone(),
                pose: f.pose,
                joints: f.joints.clone(),
                fitness: 0.0,
                iterations: 0,
                seconds: 0.0,
                recovered: false,
                views: 0,
                carried: false,
                cut: Vec::new(),
            })
            .collect();
        let capture = path.parent().unwrap_or(path).display().to_string();
        TrackResult { joint_names: gt.joint_names.clone(), fps: gt.fps, body, ..TrackResult::bare(capture, "ground truth".into(), frames) }
            .checked(path)
    }

    fn checked(self, path: &std::path::Path) -> Result<TrackResult> {
        let r = self;
        let bad = |what: String| Err(crate::Error::invalid(path, what));
        if r.frames.is_empty() {
            return bad("no frames".into());
        }
        if let Err(e) = crate::limits::fps(r.fps) {
            return bad(format!("fps {e}"));
        }
        if let Some(b) = &r.body {
            b.check().map_err(|e| crate::Error::invalid(path, format!("body: {e}")))?;
        }
        if r.joint_names.iter().map(String::as_str).ne(JOINT_NAMES) {
            return bad(format!("joint_names must be the tracker's, in its order ({})", JOINT_NAMES.join(", ")));
        }
        let mut seen = std::collections::HashSet::new();
        for f in &r.frames {
            f.check().map_err(|e| crate::Error::invalid(path, e))?;
            if !seen.insert(f.frame.as_str()) {
                return bad(format!("frame {} appears twice", f.frame));
            }
        }
        if let Some(f) = &r.filtered {
            let n = r.frames.len();
            if f.poses.len() != n || f.joints.len() != n || f.joints.iter().any(|j| j.len() != r.joint_names.len()) {
                return bad(format!("filtered: {} poses and {} frames of joints for {n} frames", f.poses.len(), f.joints.len()));
            }
            let values = f.poses.iter().flatten().chain(f.joints.iter().flatten().flatten());
            if !values.copied().all(|x| x.is_finite() && x.abs() <= MAX_JOINT_M) {
                return bad("filtered: a pose or joint value that is not a finite number in range".into());
            }
            f.filter.check(r.fps).map_err(|e| crate::Error::invalid(path, format!("filtered: {e}")))?;
        }
        Ok(r)
    }
}

/// What [`crate::fit::fit_scales_posed`] chose, as poses.json keeps it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShapeFit {
    /// The tracked frames fitted on.
    pub frames: usize,
    /// The mean IoU per view of those frames' poses with the body they were tracked with, and
    /// with the fitted one.
    pub iou_before: f64,
    pub iou_after: f64,
    /// Each group's chosen scale, in the search's order.
    pub scales: Vec<GroupScale>,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroupScale {
    pub group: String,
    pub scale: f32,
}

impl ShapeFit {
    /// One line for the user.
    pub fn describe(&self) -> String {
        let scales: Vec<String> = self.scales.iter().map(|s| format!("{} x {:.2}", s.group, s.scale)).collect();
        format!(
            "build and head fitted to the first {} frames' silhouettes: {} (IoU {:.3} -> {:.3})",
            self.frames,
            scales.join(", "),
            self.iou_before,
            self.iou_after
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fit(iou: Option<f64>) -> ViewFit {
        ViewFit { camera: "c".into(), frames: 2, iou, keypoints: None, left_out: 0, cut: 0 }
    }

    fn with_kp(iou: f64, kp: f64) -> ViewFit {
        ViewFit { keypoints: Some(kp), ..fit(Some(iou)) }
    }

    #[test]
    fn a_verdict_from_the_cameras_fits() {
        assert_eq!(Verdict::of(&[fit(Some(0.8)), fit(Some(0.75))]).0, Verdict::Good);
        assert_eq!(Verdict::of(&[fit(Some(0.8)), fit(Some(0.5))]).0, Verdict::Poor);
        assert_eq!(Verdict::of(&[fit(Some(0.0)), fit(Some(0.0)), fit(None)]), (Verdict::Failed, 0.0));
        assert_eq!(Verdict::of(&[]).0, Verdict::Failed, "no camera saw him");
        // A camera that never saw the subject does not count in the mean.
        assert_eq!(Verdict::of(&[fit(Some(0.9)), fit(None)]), (Verdict::Good, 0.9));
        // The keypoints: good needs them in each camera that has them; far off, the run failed
        // however well the silhouettes overlap (a model on another person's outline).
        assert_eq!(Verdict::of(&[with_kp(0.8, 0.6), with_kp(0.8, 0.55), fit(Some(0.8))]).0, Verdict::Good);
        assert_eq!(Verdict::of(&[with_kp(0.8, 0.6), with_kp(0.8, 0.4)]).0, Verdict::Poor);
        assert_eq!(Verdict::of(&[with_kp(0.8, 0.1), with_kp(0.8, 0.2)]).0, Verdict::Failed);
        assert_eq!(Verdict::keypoints_mean(&[with_kp(0.8, 0.1), with_kp(0.8, 0.2), fit(None)]), Some(0.15000000000000002));
    }
}
