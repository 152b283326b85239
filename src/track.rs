//! Tracking: the hierarchical PSO over a whole capture, frame by frame. Frame 0 starts from a T-pose
//! placed at the silhouettes' triangulated centre and searches widely; every later frame starts
//! from the previous frame's estimate.

use crate::backend::Backend;
use crate::body::basis::Basis;
use crate::body::skeleton::{t_pose, Pose, DOFS, JOINT_NAMES};
use crate::body::Skeleton;
use crate::camera::Camera;
use crate::capture::Capture;
use crate::pso::hierarchy::{first_frame_spread, pass_steps};
use crate::pso::swarm::StepJob;
use crate::pso::PsoConfig;
use crate::silhouette::Bitmask;
use crate::Result;
use glam::{DMat3, DVec3};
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

/// The farthest a joint in a poses.json may lie from the world origin, in metres.
pub const MAX_JOINT_M: f32 = 10_000.0;

/// Views needed to fit a frame: fewer, and the pose is carried from the frame before.
pub const MIN_VIEWS: usize = 2;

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
    /// The 2-D keypoints the fitness used, per camera, where there were any (`--keypoints`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keypoints: Option<Vec<KeypointsUsed>>,
    /// How each camera's pose was refined from the keypoints before tracking, where it was
    /// (`track --refine-cameras`; the cameras are in the output's `calibration.refined.toml`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cameras_refined: Option<Vec<crate::camera::refine::CameraChange>>,
    /// What the keypoints measured of the body, where it was measured from them (`track
    /// --keypoints` without a body file; `body::measure`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_measured: Option<Vec<crate::body::measure::Measured>>,
    /// The measured body's build and head as fitted to the silhouettes (`take`'s `fit_shape`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape_fit: Option<crate::fit::ShapeFit>,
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
    #[serde(default)]
    pub left_out: usize,
    /// Tracked frames whose silhouette in this camera was cut by the image border (down-weighted).
    #[serde(default)]
    pub cut: usize,
}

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

fn default_fps() -> f64 {
    25.0
}

impl TrackResult {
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
        TrackResult {
            capture: path.parent().unwrap_or(path).display().to_string(),
            commit: crate::COMMIT.to_string(),
            backend: "ground truth".into(),
            pso: PsoConfig::default(),
            levels: 0,
            joint_names: gt.joint_names.clone(),
            dof_names: DOFS.iter().map(|d| d.name.to_string()).collect(),
            frames,
            fps: gt.fps,
            body,
            offsets: None,
            world: World::default(),
            view_fit: None,
            keypoints: None,
            cameras_refined: None,
            body_measured: None,
            shape_fit: None,
        }
        .checked(path)
    }

    fn checked(self, path: &std::path::Path) -> Result<TrackResult> {
        let r = self;
        let bad = |what: String| Err(crate::Error::invalid(path, what));
        if r.frames.is_empty() {
            return bad("no frames".into());
        }
        if !(r.fps.is_finite() && r.fps > 0.0) {
            return bad(format!("fps {}: must be positive and finite", r.fps));
        }
        for f in &r.frames {
            if f.joints.len() != r.joint_names.len() || r.joint_names.len() != JOINT_NAMES.len() {
                return bad(format!(
                    "frame {}: {} joints for {} names (expected {})",
                    f.frame,
                    f.joints.len(),
                    r.joint_names.len(),
                    JOINT_NAMES.len()
                ));
            }
            if !f.pose.iter().chain(f.joints.iter().flatten()).all(|x| x.is_finite()) {
                return bad(format!("frame {}: a pose or joint value that is not a finite number", f.frame));
            }
            // A joint kilometres away is no tracked person (and would stretch plots and exports).
            if f.joints.iter().flatten().any(|x| x.abs() > MAX_JOINT_M) {
                return bad(format!("frame {}: a joint more than {MAX_JOINT_M} m from the origin", f.frame));
            }
        }
        Ok(r)
    }
}

/// The least-squares intersection of the rays through each view's silhouette centroid: a robust
/// first guess of where the subject stands, independent of the pose.
pub fn triangulate_centre(cams: &[Camera], views: &[Bitmask]) -> Option<DVec3> {
    let cents: Vec<Option<(f64, f64)>> = views.iter().map(|m| m.centroid()).collect();
    triangulate_centroids(cams.iter().zip(&cents).map(|(c, &p)| (c, p)))
}

/// [`triangulate_centre`] from the centroids themselves (pixels; `None` where a view is empty).
/// With three rays or more, one that misses the others by far (a camera whose calibration is
/// wrong) is left out: the point is then the one of the rest, if they meet more than ten times
/// closer.
pub fn triangulate_centroids<'a>(views: impl Iterator<Item = (&'a Camera, Option<(f64, f64)>)>) -> Option<DVec3> {
    let rays: Vec<(DVec3, DVec3)> = views
        .filter_map(|(cam, centroid)| {
            let (u, v) = centroid?;
            let k = cam.matrix;
            // Back-project the (undistorted) pixel: the distortion moves a centroid by a few pixels only.
            let y = (v - k[1][2]) / k[1][1];
            let x = (u - k[0][2] - k[0][1] * y) / k[0][0];
            let d = (cam.rotation_matrix().transpose() * DVec3::new(x, y, 1.0)).normalize();
            (d.is_finite() && cam.centre().is_finite()).then(|| (cam.centre(), d))
        })
        .collect();
    let all = nearest_point(&rays)?;
    if rays.len() < 3 {
        return Some(all);
    }
    let cost = |p: DVec3, rays: &[(DVec3, DVec3)]| {
        rays.iter().map(|&(c, d)| ((p - c) - d * d.dot(p - c)).length_squared()).sum::<f64>() / rays.len() as f64
    };
    let full = cost(all, &rays);
    // A ray that misses by less than 5 cm is no outlier.
    if full < 0.05 * 0.05 {
        return Some(all);
    }
    let best = (0..rays.len())
        .filter_map(|k| {
            let rest: Vec<(DVec3, DVec3)> = rays.iter().enumerate().filter(|&(i, _)| i != k).map(|(_, r)| *r).collect();
            nearest_point(&rest).map(|p| (p, cost(p, &rest)))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((p, c)) if c * 10.0 < full => Some(p),
        _ => Some(all),
    }
}

/// The point nearest to all rays `(origin, unit direction)` in least squares, if they fix one.
pub(crate) fn nearest_point(rays: &[(DVec3, DVec3)]) -> Option<DVec3> {
    let (mut a, mut b) = (DMat3::ZERO, DVec3::ZERO);
    for &(c, d) in rays {
        // Sum of (I - d d^T) over rays, and of (I - d d^T) c.
        let p = DMat3::IDENTITY - DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        a += p;
        b += p * c;
    }
    (rays.len() >= 2 && a.determinant().abs() > 1e-9).then(|| a.inverse() * b)
}

/// Runs the tracker over a capture.
pub struct Tracker<'a> {
    pub backend: &'a mut dyn Backend,
    pub skeleton: Skeleton,
    pub cfg: PsoConfig,
    pub levels: u32,
}

impl Tracker<'_> {
    /// The first frame's starting pose: T-pose, root at the triangulated centre of the silhouettes.
    pub fn initial_pose(&self, cams: &[Camera], views: &[Bitmask]) -> Pose {
        let mut p = t_pose(&self.skeleton.dims);
        if let Some(c) = triangulate_centre(cams, views) {
            p[0] = c.x as f32;
            p[1] = c.y as f32;
            p[2] = (c.z as f32).clamp(DOFS[2].lo, DOFS[2].hi);
        }
        p
    }

    /// Tracks one frame through the 11 steps, `search` saying where and how widely the first pass
    /// looks; later passes refine around the estimate as on a later frame. Each step starts from
    /// the best of the one before; the backend chains them (the Vulkan one on the device, the
    /// whole frame at once). The pose comes back in absolute angles.
    pub fn track_frame(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32)> {
        let (first_pass, later) =
            (pass_steps(search.torso_root, self.cfg.limb_steps), pass_steps(self.cfg.torso_root, self.cfg.limb_steps));
        let jobs = first_pass
            .iter()
            .chain(later.iter().cycle().take(later.len() * (search.passes as usize).saturating_sub(1)))
            .enumerate()
            .map(|(k, step)| {
                let first = k < first_pass.len();
                StepJob {
                    frame: index,
                    // Recovery searches draw other random numbers than the first try at the frame.
                    step: k as u32 + search.stream_offset,
                    dofs: step.dofs.clone(),
                    estimate: search.start,
                    spread: step.dofs.iter().map(|&d| if first { search.spread[d] } else { DOFS[d].spread }).collect(),
                    x0: if first { search.x0 } else { self.cfg.x_later },
                    alt: if first { search.alt } else { None },
                    basis: search.basis.rot,
                    beside: step.beside,
                }
            })
            .collect();
        let (pose, iterations) = self.backend.run_steps(jobs)?;
        Ok((search.basis.absolute(&pose), iterations))
    }

    /// [`Tracker::track_frame`] and the fitness of its result.
    fn fit(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32, f64)> {
        let (pose, iterations) = self.track_frame(index, search)?;
        Ok((pose, iterations, self.backend.score(&pose)?))
    }

    /// The first frame's candidate searches: `cfg.first_starts` starting poses (the T-pose
    /// upright, leaning forward a quarter turn and back a quarter turn, each turned to equally
    /// spaced headings), each searched with every torso step of `cfg.first_steps`; every candidate
    /// with its own random streams. One upright start often settles upright and crouched when the
    /// subject lies or bends (BENCHMARKS.md, "Why it loses track", cause 3).
    pub fn first_candidates(&self, search: &FrameSearch) -> Vec<FrameSearch> {
        let dof = |n| crate::body::skeleton::dof_index(n).expect("a DOF of the table");
        let (beta, gamma) = (dof("torso_beta"), dof("torso_gamma"));
        let starts = self.cfg.first_starts.max(1);
        const LEANS: [f32; 3] = [0.0, -std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_2];
        let leans = if starts >= 3 { 3 } else { 1 };
        let headings = starts.div_ceil(leans);
        let mut out = Vec::new();
        for k in 0..starts {
            let mut start = search.start;
            start[gamma] += LEANS[(k % leans) as usize];
            start[beta] += (k / leans) as f32 * std::f32::consts::TAU / headings as f32;
            for (j, &torso_root) in self.cfg.first_steps.forms().iter().enumerate() {
                // Apart by more than the 110 steps of ten passes, so that no two candidates share
                // a random stream; the first is the single search's.
                let stream_offset = search.stream_offset + 2000 * k + 200 * j as u32;
                out.push(FrameSearch { start, stream_offset, torso_root, ..*search });
            }
        }
        out
    }

    /// The first frame: every candidate of [`Tracker::first_candidates`] searched through the first
    /// frame's passes, the best fit kept.
    pub fn initialise(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32, f64)> {
        let (mut fits, iterations) = self.first_fits(index, search)?;
        let (pose, fitness) = fits.swap_remove(0);
        Ok((pose, iterations, fitness))
    }

    /// Every candidate's fit, best first (the first of equals first), and the evaluations of all.
    fn first_fits(&mut self, index: u32, search: &FrameSearch) -> Result<(Vec<(Pose, f64)>, u32)> {
        let mut fits = Vec::new();
        let mut iterations = 0;
        for one in self.first_candidates(search) {
            let (p, it, f) = self.search_from_nothing(index, &one)?;
            iterations += it;
            fits.push((p, f));
        }
        // Stable: of equal fits the earlier candidate wins, as the single search always did.
        fits.sort_by(|a, b| b.1.total_cmp(&a.1));
        Ok((fits, iterations))
    }

    /// One first-frame search: the first pass of `search`, then the remaining passes around its
    /// result as on a later frame.
    fn search_from_nothing(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32, f64)> {
        let (mut pose, mut iterations, mut fitness) = self.fit(index, &FrameSearch { passes: 1, ..*search })?;
        if search.passes > 1 {
            let basis = self.basis_at(&pose);
            let refine = FrameSearch {
                start: basis.rebase(&pose),
                basis,
                spread: std::array::from_fn(|d| DOFS[d].spread),
                x0: self.cfg.x_later,
                alt: None,
                passes: search.passes - 1,
                // Numbered after the first pass's steps, as in `track_frame`, so that no step of
                // the refinement reuses a random stream of the first pass.
                stream_offset: search.stream_offset + pass_steps(search.torso_root, self.cfg.limb_steps).len() as u32,
                torso_root: self.cfg.torso_root,
            };
            let (p, it, f) = self.fit(index, &refine)?;
            iterations += it;
            (pose, fitness) = (p, f);
        }
        Ok((pose, iterations, fitness))
    }

    /// The first frame's search: from the T-pose at the silhouettes' centre, every rotation over
    /// its whole range.
    pub fn initial_search(&self, cams: &[Camera], views: &[Bitmask]) -> FrameSearch {
        FrameSearch {
            start: self.initial_pose(cams, views),
            spread: std::array::from_fn(first_frame_spread),
            x0: self.cfg.x_first,
            alt: None,
            passes: self.cfg.first_passes,
            stream_offset: 0,
            basis: Basis::IDENTITY,
            // From nothing the torso step is `first_steps`'s (`initialise` tries each of its
            // forms), not `torso_root`'s: at the first frame's spreads (half a metre, every
            // heading) the 6-DOF step alone settled the walk's first frame 13 cm off
            // (BENCHMARKS.md, "The torso step moves the root too").
            torso_root: self.cfg.first_steps.forms()[0],
        }
    }

    /// The basis a search around `pose` turns the trunk from: `pose`'s own trunk
    /// ([`PsoConfig::rebase`]), or none.
    fn basis_at(&self, pose: &Pose) -> Basis {
        if self.cfg.rebase {
            Basis::at(pose)
        } else {
            Basis::IDENTITY
        }
    }

    /// A later frame's search, from the last two estimates (`before` is `None` on frame 1): around
    /// the last pose, with a second start at the constant-velocity prediction (`cfg.predict`) and
    /// spreads widened to the last frame's motion (`cfg.motion_spread`), the trunk as a turn from
    /// the last pose's (`cfg.rebase`).
    pub fn follow_search(&self, last: &Pose, before: Option<&Pose>) -> FrameSearch {
        let basis = self.basis_at(last);
        let last = &basis.rebase(last);
        let before = before.map(|b| basis.rebase(b));
        let motion: Pose = match before {
            Some(b) => std::array::from_fn(|d| last[d] - b[d]),
            None => [0.0; DOFS.len()],
        };
        let spread = std::array::from_fn(|d| {
            let s = DOFS[d].spread.max(self.cfg.motion_spread * motion[d].abs());
            s.min(first_frame_spread(d).max(DOFS[d].spread))
        });
        let predicted: Pose = std::array::from_fn(|d| (last[d] + motion[d]).clamp(DOFS[d].lo, DOFS[d].hi));
        FrameSearch {
            start: *last,
            spread,
            x0: self.cfg.x_later,
            alt: (self.cfg.predict && before.is_some()).then_some(predicted),
            passes: self.cfg.passes,
            stream_offset: 0,
            basis,
            torso_root: self.cfg.torso_root,
        }
    }

    /// Tracks every frame of `capture`; `progress(done, total, last)` after each frame.
    pub fn track(&mut self, capture: &Capture, progress: impl FnMut(usize, usize, &FrameResult)) -> Result<TrackResult> {
        self.track_from(capture, None, progress)
    }

    /// [`Tracker::track`], with the first frame searched around `known` (as a later frame is
    /// around the last one) instead of found from nothing: for following the middle of a take
    /// whose previous pose is known (the accuracy suite's stretches).
    pub fn track_from(
        &mut self,
        capture: &Capture,
        known: Option<Pose>,
        mut progress: impl FnMut(usize, usize, &FrameResult),
    ) -> Result<TrackResult> {
        self.track_resumed(capture, known, Vec::new(), |d, t, r| {
            progress(d, t, r);
            Ok(())
        })
    }

    /// [`Tracker::track_from`], continuing after `done`, the first frames of an earlier run of
    /// the same capture with the same settings (an interrupted run's checkpoint). The poses are
    /// those of an uninterrupted run: a frame's search depends only on the frames before it and
    /// its own random streams. `progress` may fail (a checkpoint that cannot be written), which
    /// ends the run.
    pub fn track_resumed(
        &mut self,
        capture: &Capture,
        known: Option<Pose>,
        done: Vec<FrameResult>,
        mut progress: impl FnMut(usize, usize, &FrameResult) -> Result<()>,
    ) -> Result<TrackResult> {
        if done.len() > capture.num_frames() {
            return Err(crate::Error::Usage(format!("{} frames done of a capture of {}", done.len(), capture.num_frames())));
        }
        let mut frames = whole_window(&self.cfg, known.as_ref(), capture.num_frames(), done);
        frames.reserve(capture.num_frames() - frames.len());
        if frames.is_empty() && known.is_none() && self.cfg.first_keep > 1 && capture.num_frames() > 0 {
            for r in self.first_window(capture)? {
                progress(frames.len() + 1, capture.num_frames(), &r)?;
                frames.push(r);
            }
        }
        for f in frames.len()..capture.num_frames() {
            // Read frame by frame: no capture from files is ever held whole.
            let views = capture.views(f)?;
            let r = self.frame_result(capture, f, &views, &frames, known, None)?;
            progress(f + 1, capture.num_frames(), &r)?;
            frames.push(r);
        }
        Ok(TrackResult {
            capture: capture.dir.display().to_string(),
            commit: crate::COMMIT.to_string(),
            backend: self.backend.name(),
            pso: self.cfg,
            levels: self.levels,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            dof_names: DOFS.iter().map(|d| d.name.to_string()).collect(),
            frames,
            fps: capture.ground_truth.as_ref().map(|g| g.fps).or(capture.fps).unwrap_or_else(default_fps),
            body: Some(self.skeleton.dims),
            offsets: capture.offsets.clone(),
            world: World::default(),
            view_fit: None,
            keypoints: None,
            cameras_refined: None,
            body_measured: None,
            shape_fit: None,
        })
    }
}

impl Tracker<'_> {
    /// Tracks frame `f` of `capture`, whose silhouettes are `views`, after `frames` (the frames
    /// before it): from `known` or from nothing where there are none (from `first`, a first
    /// frame's fit already found, where given), then the recovery search where the fit dropped.
    /// A frame seen by too few views carries the last pose.
    fn frame_result(
        &mut self,
        capture: &Capture,
        f: usize,
        views: &[Bitmask],
        frames: &[FrameResult],
        known: Option<Pose>,
        first: Option<(Pose, u32, f64)>,
    ) -> Result<FrameResult> {
        let t0 = std::time::Instant::now();
        let seen = views.iter().filter(|m| m.count() > 0).count();
        if seen < MIN_VIEWS {
            let Some(pose) = frames.last().map(|l| l.pose).or(known) else {
                return Err(crate::Error::Usage(format!(
                    "frame {}: the subject is in {seen} view(s); the first frame needs at least {MIN_VIEWS}",
                    capture.frame_names[f]
                )));
            };
            return Ok(FrameResult {
                frame: capture.frame_names[f].clone(),
                pose,
                joints: self.skeleton.joints(&pose).iter().map(|j| j.to_array()).collect(),
                fitness: 0.0,
                iterations: 0,
                seconds: t0.elapsed().as_secs_f64(),
                recovered: false,
                views: seen as u32,
                carried: true,
                cut: Vec::new(),
            });
        }
        let views_n = seen as f64;
        self.backend.load_frame(views)?;
        self.backend.load_keypoints(capture.keypoints(f))?;
        let search = match frames {
            [] => match &known {
                Some(k) => self.follow_search(k, None),
                None => self.initial_search(&capture.cameras, views),
            },
            [.., b, l] => self.follow_search(&l.pose, Some(&b.pose)),
            [.., l] => self.follow_search(&l.pose, None),
        };
        let (mut pose, mut iterations, mut fitness) = match (frames.is_empty() && known.is_none(), first) {
            (true, Some(found)) => found,
            (true, None) => self.initialise(f as u32, &search)?,
            (false, _) => self.fit(f as u32, &search)?,
        };
        let mut recovered = false;
        if let Some(reference) = recovery_reference(frames, self.cfg.recover_drop) {
            if fitness / views_n < reference - self.cfg.recover_drop as f64 {
                let wide = FrameSearch {
                    spread: std::array::from_fn(|d| {
                        (search.spread[d] * crate::pso::RECOVERY_SPREAD).min(first_frame_spread(d).max(search.spread[d]))
                    }),
                    x0: self.cfg.x_first,
                    stream_offset: 1000,
                    ..search
                };
                let (p2, it2, f2) = self.fit(f as u32, &wide)?;
                iterations += it2;
                if f2 > fitness {
                    (pose, fitness, recovered) = (p2, f2, true);
                }
            }
        }
        Ok(FrameResult {
            frame: capture.frame_names[f].clone(),
            pose,
            joints: self.skeleton.joints(&pose).iter().map(|j| j.to_array()).collect(),
            fitness,
            iterations,
            seconds: t0.elapsed().as_secs_f64(),
            recovered,
            views: seen as u32,
            carried: false,
            cut: (0..views.len() as u32).filter(|&v| views[v as usize].touches_border()).collect(),
        })
    }

    /// The first [`FIRST_WINDOW`] frames of a take found from nothing, with `cfg.first_keep` of
    /// the first frame's candidates' fits ([`hypotheses`]) each followed through them and the one
    /// whose fits sum highest kept: one frame's silhouettes may fit a subject turned round better than
    /// the right pose half-fitted, and the next frames tell them apart (BENCHMARKS.md, "The first
    /// frame from several searches"). Each frame's iterations and seconds are those of all the
    /// hypotheses (frame 0's seconds also the window's reading).
    fn first_window(&mut self, capture: &Capture) -> Result<Vec<FrameResult>> {
        let t0 = std::time::Instant::now();
        let window = FIRST_WINDOW.min(capture.num_frames());
        // The window's silhouettes, read once for every hypothesis (a video's frames are decoded
        // and segmented once): a few frames, not the capture.
        let views = (0..window).map(|f| capture.views(f).map(|v| v.into_owned())).collect::<Result<Vec<_>>>()?;
        if views[0].iter().filter(|m| m.count() > 0).count() < MIN_VIEWS {
            // Too few views: the single path says so.
            return Ok(vec![self.frame_result(capture, 0, &views[0], &[], None, None)?]);
        }
        self.backend.load_frame(&views[0])?;
        self.backend.load_keypoints(capture.keypoints(0))?;
        let search = self.initial_search(&capture.cameras, &views[0]);
        let (fits, iterations) = self.first_fits(0, &search)?;
        let first_seconds = t0.elapsed().as_secs_f64();
        let mut work = vec![(0u32, 0f64); window];
        let mut best: Option<(Vec<FrameResult>, f64)> = None;
        for (pose, fitness) in hypotheses(fits, self.cfg.first_keep as usize) {
            let mut run: Vec<FrameResult> = Vec::with_capacity(window);
            for (f, w) in work.iter_mut().enumerate() {
                let r = self.frame_result(capture, f, &views[f], &run, None, (f == 0).then_some((pose, 0, fitness)))?;
                (w.0, w.1) = (w.0 + r.iterations, w.1 + r.seconds);
                run.push(r);
            }
            let total: f64 = run.iter().map(|r| r.fitness).sum();
            if best.as_ref().map_or(true, |b| total > b.1) {
                best = Some((run, total));
            }
        }
        let mut run = best.expect("at least one candidate").0;
        for (r, (it, secs)) in run.iter_mut().zip(work) {
            (r.iterations, r.seconds) = (it, secs);
        }
        run[0].iterations += iterations;
        run[0].seconds += first_seconds;
        Ok(run)
    }
}

/// `done` (an interrupted run's first frames) without a part of the first frames' window: those
/// frames are redone, since the window's frames count every hypothesis's work and which hypothesis
/// is kept is only known at its end. A run resumed inside the window gives the poses and
/// iterations of an uninterrupted one; a caller that writes the checkpoint again writes these.
pub fn whole_window(cfg: &PsoConfig, known: Option<&Pose>, frames: usize, mut done: Vec<FrameResult>) -> Vec<FrameResult> {
    if known.is_none() && cfg.first_keep > 1 && done.len() < FIRST_WINDOW.min(frames) {
        done.clear();
    }
    done
}

/// The `k` fits to follow from `fits` (best first): each the best of those whose trunk is turned
/// more than a quarter turn from every one kept so far, else the best left. Several candidates may
/// land turned round the same way, and the fit to follow beside them is the other way round.
fn hypotheses(mut fits: Vec<(Pose, f64)>, k: usize) -> Vec<(Pose, f64)> {
    let turn = |a: &Pose, b: &Pose| {
        let r = crate::body::basis::trunk_rotation(a).transpose() * crate::body::basis::trunk_rotation(b);
        ((r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    };
    let mut kept: Vec<(Pose, f64)> = Vec::with_capacity(k);
    while kept.len() < k && !fits.is_empty() {
        let apart = fits.iter().position(|(p, _)| kept.iter().all(|(q, _)| turn(p, q) > std::f32::consts::FRAC_PI_2));
        kept.push(fits.remove(apart.unwrap_or(0)));
    }
    kept
}

/// Frames over which the first frame's hypotheses ([`PsoConfig::first_keep`]) are compared: the
/// small suite's stretch, where a subject turned round at frame 0 had fallen behind the right
/// pose by its last frame (BENCHMARKS.md, "The first frame from several searches").
pub const FIRST_WINDOW: usize = 4;

/// Where and how widely one frame's first pass searches.
#[derive(Debug, Clone, Copy)]
pub struct FrameSearch {
    /// The estimate the swarm starts around (particle 0 exactly there).
    pub start: Pose,
    /// Per DOF (all 32), the half-width of the first pass's scatter and its velocity limit.
    pub spread: Pose,
    /// Initial `x` of the first pass's inertia schedule.
    pub x0: f32,
    /// A second start for half the swarm (see [`StepJob::alt`]).
    pub alt: Option<Pose>,
    pub passes: u32,
    /// Added to the step number that seeds the random streams.
    pub stream_offset: u32,
    /// The root's orientation during the search: `start` and `alt` hold the trunk's angles as a
    /// turn from it.
    pub basis: Basis,
    /// Whether the first pass's torso step moves the root too ([`PsoConfig::torso_root`]; later
    /// passes follow the setting).
    pub torso_root: bool,
}

/// Frames whose fitness per view the recovery test compares a new frame with.
const RECOVERY_WINDOW: usize = 10;

/// The fitness per view (of the views that saw the subject) a new frame is expected to reach: the
/// median over the last fitted frames; `None` when recovery is off or there is no such frame.
fn recovery_reference(frames: &[FrameResult], drop: f32) -> Option<f64> {
    let fitted: Vec<&FrameResult> = frames.iter().rev().filter(|f| !f.carried && f.views > 0).take(RECOVERY_WINDOW).collect();
    if drop <= 0.0 || fitted.is_empty() {
        return None;
    }
    let mut q: Vec<f64> = fitted.iter().map(|f| f.fitness / f.views as f64).collect();
    q.sort_by(f64::total_cmp);
    Some(q[q.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{BodyDims, BodyModel};
    use crate::cpu::CpuBackend;
    use crate::synth::studio_rig;

    /// A capture of `poses` seen by a small rig, in memory, with the ground truth's joints.
    fn capture_of(poses: &[Pose], d: BodyDims, cams: &[Camera]) -> (Capture, Vec<[glam::Vec3; 21]>) {
        let render = CpuBackend::new(BodyModel::new(d, 2), cams, PsoConfig::default());
        let views = poses.iter().map(|p| render.render(p)).collect();
        let skel = Skeleton::new(d);
        (Capture::from_masks(cams.to_vec(), views), poses.iter().map(|p| skel.joints(p)).collect())
    }

    fn error_cm(r: &FrameResult, truth: &[glam::Vec3; 21]) -> f32 {
        let e: f32 = crate::body::skeleton::TABLE3_JOINTS.iter().map(|&j| glam::Vec3::from_array(r.joints[j]).distance(truth[j])).sum();
        100.0 * e / 16.0
    }

    /// A sudden jump between two frames (the right arm swung up by 100 degrees and the elbow bent,
    /// beyond one frame's search) is noticed by the fitness drop and searched again, wider.
    #[test]
    fn a_frame_that_fits_much_worse_than_the_last_is_searched_again() {
        let d = BodyDims::default();
        let mut a = t_pose(&d);
        let (sg, el) =
            (crate::body::skeleton::dof_index("r_shoulder_gamma").unwrap(), crate::body::skeleton::dof_index("r_elbow_gamma").unwrap());
        a[sg] = 1.3;
        let mut b = a;
        b[sg] = 1.3 - 100f32.to_radians();
        b[el] = 1.5;
        let cams = studio_rig(6, 240, 192);
        let (capture, truth) = capture_of(&[a, a, b], d, &cams);
        let run = |recover_drop: f32| {
            let cfg = PsoConfig { fitness: crate::pso::fitness::FitnessKind::Dice, recover_drop, ..PsoConfig::default() };
            let model = BodyModel::new(d, 1);
            let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
            let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 1 };
            t.track_from(&capture, Some(a), |_, _, _| {}).unwrap()
        };
        let (off, on) = (run(0.0), run(0.02));
        assert!(!off.frames.iter().any(|f| f.recovered));
        assert!(!on.frames[1].recovered, "a frame as good as the last is not searched again");
        assert!(on.frames[2].recovered, "fitness {} after {}", off.frames[2].fitness, off.frames[1].fitness);
        assert!(on.frames[2].fitness > off.frames[2].fitness);
        let (e_off, e_on) = (error_cm(&off.frames[2], &truth[2]), error_cm(&on.frames[2], &truth[2]));
        assert!(e_on < e_off, "recovered {e_on} cm, not recovered {e_off} cm");
    }

    #[test]
    fn a_later_frame_starts_half_the_swarm_at_the_prediction_and_searches_as_far_as_it_moved() {
        let d = BodyDims::default();
        let cams = studio_rig(2, 64, 48);
        let model = BodyModel::new(d, 0);
        let before = t_pose(&d);
        let mut last = before;
        last[3] += 0.5; // torso_alpha moved by 0.5 rad in one frame
        last[10] += 0.2; // and a shoulder by 0.2
        for rebase in [false, true] {
            let cfg = PsoConfig { predict: true, motion_spread: 1.5, rebase, ..PsoConfig::default() };
            let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
            let t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
            let s = t.follow_search(&last, Some(&before));
            // Rebased, the trunk starts at the zero turn from the last pose's and moved by the
            // same 0.5 rad about the same axis (a lean from upright is the same in both).
            let trunk = if rebase { 0.0 } else { last[3] };
            assert!((s.start[3] - trunk).abs() < 1e-6 && s.start[10] == last[10], "rebase {rebase}: {:?}", &s.start[3..6]);
            let alt = s.alt.expect("a prediction");
            assert!((alt[3] - (trunk + 0.5)).abs() < 1e-5 && alt[4].abs() < 1e-6, "rebase {rebase}: {:?}", &alt[3..6]);
            assert!((alt[10] - (last[10] + 0.2)).abs() < 1e-6);
            assert!((s.spread[3] - 0.75).abs() < 1e-5, "1.5 times the motion");
            assert_eq!(s.spread[4], DOFS[4].spread, "a DOF that did not move keeps its spread");
            assert_eq!(s.basis == Basis::IDENTITY, !rebase);
            assert!(t.follow_search(&last, None).alt.is_none(), "no prediction from one frame");
        }
    }

    /// The first frame searches every start with every torso step asked for, each on its own
    /// random streams, and keeps the best fit; one start with the paper's step is the single
    /// search it always was.
    #[test]
    fn the_first_frame_keeps_the_best_fit_of_its_candidates() {
        let d = BodyDims::default();
        let cams = studio_rig(3, 64, 48);
        let mut pose = t_pose(&d);
        pose[3] = 1.2; // leaning far over: a start upright is not the only one worth trying
        let views = CpuBackend::new(BodyModel::new(d, 0), &cams, PsoConfig::default()).render(&pose);
        let cfg = PsoConfig {
            first_starts: 3,
            first_steps: crate::pso::FirstSteps::Both,
            first_passes: 2,
            particles: 4,
            max_iterations: 20,
            ..PsoConfig::default()
        };
        let model = BodyModel::new(d, 0);
        let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
        cpu.load_frame(&views).unwrap();
        let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
        let search = t.initial_search(&cams, &views);
        let candidates = t.first_candidates(&search);
        assert_eq!(candidates.len(), 6, "3 starts times 2 torso steps");
        assert_eq!(candidates.iter().map(|c| c.torso_root).collect::<Vec<_>>(), [false, true, false, true, false, true]);
        let mut offsets: Vec<u32> = candidates.iter().map(|c| c.stream_offset).collect();
        offsets.sort_unstable();
        offsets.dedup();
        assert_eq!(offsets.len(), 6, "each candidate its own streams: {offsets:?}");
        assert_eq!((candidates[0].start, candidates[0].stream_offset), (search.start, 0));
        let fits: Vec<(Pose, f64)> = candidates.iter().map(|c| t.search_from_nothing(0, c).map(|(p, _, f)| (p, f)).unwrap()).collect();
        let best = fits.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        let (p, _, f) = t.initialise(0, &search).unwrap();
        assert_eq!((p, f), *best);
        assert!(fits.iter().any(|x| x.1 < f), "the candidates differ: {:?}", fits.iter().map(|x| x.1).collect::<Vec<_>>());
    }

    /// A subject leaning far over at frame 0, then stepping a little and standing still for
    /// `frames - 1` frames, seen by 3 small views.
    fn window_scene(frames: usize) -> (BodyDims, Vec<Camera>, Capture) {
        let d = BodyDims::default();
        let cams = studio_rig(3, 64, 48);
        let mut a = t_pose(&d);
        a[3] = 1.0;
        let mut b = a;
        b[0] += 0.05;
        let poses: Vec<Pose> = std::iter::once(a).chain(std::iter::repeat(b).take(frames - 1)).collect();
        let (capture, _) = capture_of(&poses, d, &cams);
        (d, cams, capture)
    }

    /// Small first-frame searches (3 starts, one pass, 4 particles) with `first_keep` fits followed.
    fn window_cfg(first_keep: u32) -> PsoConfig {
        PsoConfig { first_starts: 3, first_keep, first_passes: 1, passes: 1, particles: 4, max_iterations: 20, ..PsoConfig::default() }
    }

    /// Keeping two of the first frame's fits and following each through the first frames never
    /// ends with a worse sum of fits over them than keeping the best one alone (which is the first
    /// of the two), and counts the work of both.
    #[test]
    fn the_first_frames_keep_the_hypothesis_that_fits_them_best() {
        let (d, cams, capture) = window_scene(3);
        let run = |first_keep| {
            let cfg = window_cfg(first_keep);
            let model = BodyModel::new(d, 0);
            let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
            let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
            t.track(&capture, |_, _, _| {}).unwrap()
        };
        let (one, two) = (run(1), run(2));
        let sum = |r: &TrackResult| r.frames.iter().map(|f| f.fitness).sum::<f64>();
        assert_eq!(two.frames.len(), 3);
        assert!(sum(&two) >= sum(&one), "{} < {}", sum(&two), sum(&one));
        // Each of the two hypotheses followed on its own: the kept run is the one that sums higher.
        let cfg = window_cfg(2);
        let model = BodyModel::new(d, 0);
        let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
        let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
        let views: Vec<Vec<Bitmask>> = (0..3).map(|f| capture.views(f).unwrap().into_owned()).collect();
        t.backend.load_frame(&views[0]).unwrap();
        let search = t.initial_search(&cams, &views[0]);
        let (fits, _) = t.first_fits(0, &search).unwrap();
        let runs: Vec<Vec<f64>> = hypotheses(fits, 2)
            .into_iter()
            .map(|(pose, fitness)| {
                let mut run = Vec::new();
                for (f, v) in views.iter().enumerate() {
                    run.push(t.frame_result(&capture, f, v, &run, None, (f == 0).then_some((pose, 0, fitness))).unwrap());
                }
                run.iter().map(|r| r.fitness).collect()
            })
            .collect();
        assert!(runs.len() == 2 && runs[0] != runs[1], "two different hypotheses: {runs:?}");
        let best = runs.iter().max_by(|a, b| a.iter().sum::<f64>().total_cmp(&b.iter().sum::<f64>())).unwrap();
        assert_eq!(&two.frames.iter().map(|f| f.fitness).collect::<Vec<_>>(), best);
        for (f2, f1) in two.frames.iter().zip(&one.frames).skip(1) {
            assert!(f2.iterations > f1.iterations, "frame {}: both hypotheses' iterations", f2.frame);
        }
    }

    /// A run resumed inside the first frames' window (a checkpoint of its first two frames)
    /// redoes the window and ends with the uninterrupted run's poses and iterations; resumed after
    /// it, it keeps the frames done.
    #[test]
    fn a_run_resumed_inside_the_first_window_redoes_it() {
        let (d, cams, capture) = window_scene(5);
        let cfg = window_cfg(2);
        let model = BodyModel::new(d, 0);
        let run = |done: Vec<FrameResult>| {
            let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
            let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
            t.track_resumed(&capture, None, done, |_, _, _| Ok(())).unwrap()
        };
        let same = |r: &TrackResult| r.frames.iter().map(|f| (f.pose, f.iterations, f.fitness)).collect::<Vec<_>>();
        let whole = run(Vec::new());
        assert_eq!(same(&run(whole.frames[..2].to_vec())), same(&whole), "resumed inside the window");
        assert_eq!(whole_window(&cfg, None, 5, whole.frames[..2].to_vec()).len(), 0);
        assert_eq!(whole_window(&cfg, None, 5, whole.frames[..4].to_vec()).len(), 4);
        assert_eq!(whole_window(&PsoConfig { first_keep: 1, ..cfg }, None, 5, whole.frames[..2].to_vec()).len(), 2);
        assert_eq!(same(&run(whole.frames[..4].to_vec())), same(&whole), "resumed after the window");
    }

    /// The fits followed are turned apart where the candidates allow: two near each other and one
    /// turned round give the best and the turned one.
    #[test]
    fn the_hypotheses_followed_are_turned_apart() {
        let d = BodyDims::default();
        let beta = crate::body::skeleton::dof_index("torso_beta").unwrap();
        let at = |turn: f32| {
            let mut p = t_pose(&d);
            p[beta] = turn;
            p
        };
        let fits = vec![(at(0.0), 5.0), (at(0.2), 4.9), (at(3.1), 4.0), (at(3.0), 3.9)];
        let kept = hypotheses(fits.clone(), 2);
        assert_eq!(kept.iter().map(|f| f.1).collect::<Vec<_>>(), [5.0, 4.0]);
        // With no candidate left apart, the best left.
        assert_eq!(hypotheses(fits.clone(), 3).iter().map(|f| f.1).collect::<Vec<_>>(), [5.0, 4.0, 4.9]);
        assert_eq!(hypotheses(fits, 9).len(), 4);
    }

    /// One camera's centroid far off (its calibration wrong): the centre comes from the others.
    #[test]
    fn a_ray_that_misses_the_others_is_left_out() {
        let d = BodyDims::default();
        let mut pose = t_pose(&d);
        pose[0] = 0.3;
        let cams = studio_rig(4, 240, 192);
        let views = CpuBackend::new(BodyModel::new(d, 1), &cams, PsoConfig::default()).render(&pose);
        let mut cents: Vec<Option<(f64, f64)>> = views.iter().map(|m| m.centroid()).collect();
        let good = triangulate_centroids(cams.iter().zip(&cents).map(|(c, &p)| (c, p))).unwrap();
        cents[2] = Some((5.0, 5.0)); // the image's corner
        let with_bad = triangulate_centroids(cams.iter().zip(&cents).map(|(c, &p)| (c, p))).unwrap();
        assert!((with_bad - good).length() < 0.02, "{with_bad} vs {good}");
    }

    #[test]
    fn silhouette_centroids_triangulate_near_the_pelvis() {
        let d = BodyDims::default();
        let mut pose = t_pose(&d);
        pose[0] = 0.7;
        pose[1] = -0.4;
        let cams = studio_rig(6, 240, 192);
        let views = CpuBackend::new(BodyModel::new(d, 1), &cams, PsoConfig::default()).render(&pose);
        let c = triangulate_centre(&cams, &views).unwrap();
        let root = glam::DVec3::new(0.7, -0.4, d.root_height() as f64);
        assert!((c - root).length() < 0.25, "{c} vs {root}");
    }
}
