//! Tracking: the hierarchical PSO over a whole capture, frame by frame. Frame 0 starts from a T-pose
//! placed at the silhouettes' triangulated centre and searches widely; every later frame starts
//! from the previous frame's estimate.

use crate::backend::Backend;
use crate::body::skeleton::{t_pose, Pose, DOFS, JOINT_NAMES};
use crate::body::Skeleton;
use crate::camera::Camera;
use crate::capture::Capture;
use crate::pso::hierarchy::{first_frame_spread, STEPS};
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
}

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
}

fn default_fps() -> f64 {
    25.0
}

impl TrackResult {
    pub fn load(path: &std::path::Path) -> Result<TrackResult> {
        serde_json::from_str(&crate::error::read_text(path)?).map_err(|e| crate::Error::invalid(path, format!("not a poses.json: {e}")))
    }
}

/// The least-squares intersection of the rays through each view's silhouette centroid: a robust
/// first guess of where the subject stands, independent of the pose.
pub fn triangulate_centre(cams: &[Camera], views: &[Bitmask]) -> Option<DVec3> {
    let (mut a, mut b) = (DMat3::ZERO, DVec3::ZERO);
    let mut n = 0;
    for (cam, m) in cams.iter().zip(views) {
        let Some((u, v)) = m.centroid() else { continue };
        let k = cam.matrix;
        // Back-project the (undistorted) pixel: the distortion moves a centroid by a few pixels only.
        let y = (v - k[1][2]) / k[1][1];
        let x = (u - k[0][2] - k[0][1] * y) / k[0][0];
        let r = cam.rotation_matrix();
        let d = (r.transpose() * DVec3::new(x, y, 1.0)).normalize();
        let c = cam.centre();
        // Sum of (I - d d^T) over rays, and of (I - d d^T) c.
        let p = DMat3::IDENTITY - DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        a += p;
        b += p * c;
        n += 1;
    }
    (n >= 2 && a.determinant().abs() > 1e-9).then(|| a.inverse() * b)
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

    /// Tracks one frame from `start` through the 11 steps.
    pub fn track_frame(&mut self, index: u32, start: Pose, first: bool) -> Result<(Pose, u32)> {
        let mut estimate = start;
        let mut iterations = 0;
        let passes = if first { self.cfg.first_passes } else { self.cfg.passes };
        for (k, step) in STEPS.iter().cycle().take(STEPS.len() * passes as usize).enumerate() {
            // Later passes refine: they search around the estimate as on a later frame.
            let first = first && k < STEPS.len();
            let spread = step.dofs.iter().map(|&d| if first { first_frame_spread(d) } else { DOFS[d].spread }).collect();
            let job = StepJob {
                frame: index,
                step: k as u32,
                dofs: step.dofs.clone(),
                estimate,
                spread,
                x0: if first { self.cfg.x_first } else { self.cfg.x_later },
            };
            let r = self.backend.run_step(job)?;
            estimate = r.best;
            iterations += r.iterations;
        }
        Ok((estimate, iterations))
    }

    /// Tracks every frame of `capture`; `progress(done, total, last)` after each frame.
    pub fn track(&mut self, capture: &Capture, mut progress: impl FnMut(usize, usize, &FrameResult)) -> Result<TrackResult> {
        let mut frames: Vec<FrameResult> = Vec::with_capacity(capture.num_frames());
        for (f, views) in capture.silhouettes.iter().enumerate() {
            let t0 = std::time::Instant::now();
            self.backend.load_frame(views)?;
            let (start, first) = match frames.as_slice() {
                [] => (self.initial_pose(&capture.cameras, views), true),
                [.., b] => (b.pose, false),
            };
            let (pose, iterations) = self.track_frame(f as u32, start, first)?;
            let fitness = self.backend.score(&pose)?;
            let r = FrameResult {
                frame: capture.frame_names[f].clone(),
                pose,
                joints: self.skeleton.joints(&pose).iter().map(|j| j.to_array()).collect(),
                fitness,
                iterations,
                seconds: t0.elapsed().as_secs_f64(),
            };
            progress(f + 1, capture.num_frames(), &r);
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
            fps: capture.ground_truth.as_ref().map_or(default_fps(), |g| g.fps),
            body: Some(self.skeleton.dims),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{BodyDims, BodyModel};
    use crate::cpu::CpuBackend;
    use crate::synth::studio_rig;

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
