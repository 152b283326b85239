//! The CPU backend: the sequential reference of every GPU stage, under the same names
//! (`swarm_init`, `position_update`, `pose_to_cage`, `subdivide`, `raster`, `fitness`, `best_update`),
//! and `keypoints`, the keypoint term the GPU's `pose_to_cage` computes beside the cage.
//! Particles are evaluated in parallel with rayon; every stage is deterministic, so the result
//! does not depend on the number of threads.

pub mod best_update;
pub mod fitness;
pub mod keypoints;
pub mod pose_to_cage;
pub mod position_update;
pub mod raster;
pub mod subdivide;
pub mod swarm_init;

use crate::backend::Backend;
use crate::body::{BodyModel, Pose};
use crate::camera::{Camera, Projector};
use crate::pso::fitness::Counts;
use crate::pso::swarm::{StepJob, StepResult, Swarm};
use crate::pso::PsoConfig;
use crate::silhouette::Bitmask;
use crate::{Error, Result};
use glam::{Mat3, Vec3};
use rayon::prelude::*;

/// Per-thread buffers for one particle's evaluation.
#[derive(Default)]
struct Scratch {
    cage: Vec<Vec3>,
    refined: Vec<Vec3>,
    snapped: Vec<raster::Snapped>,
    mask: Option<Bitmask>,
}

/// The CPU backend.
pub struct CpuBackend {
    pub model: BodyModel,
    pub cameras: Vec<Projector>,
    sizes: Vec<(u32, u32)>,
    observed: Vec<Bitmask>,
    z: Vec<u32>,
    /// Per view, its weight this frame (`pso::fitness::view_weight`).
    weights: Vec<f32>,
    /// The loaded frame's keypoints per view (empty: none).
    keypoints: Vec<crate::keypoints::ViewKeypoints>,
    pub cfg: PsoConfig,
}

impl CpuBackend {
    pub fn new(model: BodyModel, cameras: &[Camera], cfg: PsoConfig) -> CpuBackend {
        CpuBackend {
            model,
            cameras: cameras.iter().map(Camera::projector).collect(),
            sizes: cameras.iter().map(|c| (c.width, c.height)).collect(),
            observed: Vec::new(),
            z: Vec::new(),
            weights: Vec::new(),
            keypoints: Vec::new(),
            cfg,
        }
    }

    /// `pose_to_cage` then `subdivide`: the refined surface of `pose` (the root turned by
    /// `basis`) in `s.refined`; returns the joints' positions.
    fn surface(&self, pose: &Pose, basis: Mat3, s: &mut Scratch) -> [Vec3; crate::shared::NUM_JOINTS] {
        let joints = pose_to_cage::pose_to_cage(&self.model, pose, basis, &mut s.cage);
        subdivide::subdivide(&self.model.stencil, &s.cage, &mut s.refined);
        joints
    }

    /// The fitness of one pose: the silhouette terms, plus the keypoint terms weighted.
    fn score_with(&self, pose: &Pose, basis: Mat3, s: &mut Scratch) -> f64 {
        let (counts, joints) = self.counts_with(pose, basis, s);
        let mut f = self.cfg.fitness.score_weighted(&counts, &self.z, &self.weights);
        if !self.keypoints.is_empty() {
            f += self.cfg.keypoint_weight as f64 * keypoints::keypoint_sum(&self.cameras, &joints, &self.keypoints) as f64;
        }
        f
    }

    fn counts_with(&self, pose: &Pose, basis: Mat3, s: &mut Scratch) -> (Vec<Counts>, [Vec3; crate::shared::NUM_JOINTS]) {
        let joints = self.surface(pose, basis, s);
        let mut out = Vec::with_capacity(self.cameras.len());
        for ((cam, obs), &(w, h)) in self.cameras.iter().zip(&self.observed).zip(&self.sizes) {
            let mask = s.mask.get_or_insert_with(|| Bitmask::new(w, h));
            if (mask.width, mask.height) != (w, h) {
                *mask = Bitmask::new(w, h);
            }
            raster::raster(cam, &s.refined, &self.model.triangles, &mut s.snapped, mask);
            out.push(fitness::fitness_counts(mask, obs));
        }
        (out, joints)
    }

    /// Per-view counts of one pose against the loaded frame.
    pub fn counts(&self, pose: &Pose) -> Vec<Counts> {
        self.counts_with(pose, Mat3::IDENTITY, &mut Scratch::default()).0
    }

    /// Fitness of each pose (absolute angles) against the loaded frame.
    pub fn evaluate(&self, poses: &[Pose]) -> Vec<f64> {
        self.evaluate_in(poses, Mat3::IDENTITY)
    }

    /// Fitness of each pose against the loaded frame, the root turned by `basis`.
    pub fn evaluate_in(&self, poses: &[Pose], basis: Mat3) -> Vec<f64> {
        poses.par_iter().map_init(Scratch::default, |s, p| self.score_with(p, basis, s)).collect()
    }

    /// The model's silhouette of `pose` in every view.
    pub fn render(&self, pose: &Pose) -> Vec<Bitmask> {
        let mut s = Scratch::default();
        self.surface(pose, Mat3::IDENTITY, &mut s);
        self.cameras
            .iter()
            .zip(&self.sizes)
            .map(|(cam, &(w, h))| {
                let mut m = Bitmask::new(w, h);
                raster::raster(cam, &s.refined, &self.model.triangles, &mut s.snapped, &mut m);
                m
            })
            .collect()
    }

    fn evaluate_swarm(&self, swarm: &mut Swarm) {
        let poses: Vec<Pose> = (0..swarm.particles).map(|p| swarm.pose(p)).collect();
        swarm.fit = self.evaluate_in(&poses, swarm.job.basis);
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        format!("cpu ({} threads)", rayon::current_num_threads())
    }

    fn load_frame(&mut self, observed: &[Bitmask]) -> Result<()> {
        if observed.len() != self.cameras.len() {
            return Err(Error::Usage(format!("{} silhouettes for {} cameras", observed.len(), self.cameras.len())));
        }
        self.z = observed.iter().map(|m| m.count() as u32).collect();
        self.weights = observed.iter().map(crate::pso::fitness::view_weight).collect();
        self.observed = observed.to_vec();
        Ok(())
    }

    fn load_keypoints(&mut self, keypoints: &[crate::keypoints::ViewKeypoints]) -> Result<()> {
        self.keypoints = crate::keypoints::checked(keypoints, self.cameras.len())?.to_vec();
        Ok(())
    }

    fn run_step(&mut self, job: StepJob) -> Result<StepResult> {
        let mut swarm = swarm_init::swarm_init(&self.cfg, job);
        self.evaluate_swarm(&mut swarm);
        best_update::best_update(&self.cfg, &mut swarm);
        while !swarm.stopped {
            position_update::position_update(&self.cfg, &mut swarm);
            self.evaluate_swarm(&mut swarm);
            best_update::best_update(&self.cfg, &mut swarm);
        }
        Ok(swarm.result())
    }

    fn score(&mut self, pose: &Pose) -> Result<f64> {
        Ok(self.evaluate(std::slice::from_ref(pose))[0])
    }
}
