//! The CPU backend: the sequential reference of every GPU stage, under the same names
//! (`swarm_init`, `position_update`, `subdivide`, `raster`, `fitness`, `best_update`), and
//! `keypoints`, the keypoint term the GPU's `subdivide` computes beside the surface.
//! Particles are evaluated in parallel with rayon; every stage is deterministic, so the result
//! does not depend on the number of threads.

pub mod best_update;
pub mod fitness;
pub mod keypoints;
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
    /// See [`CpuBackend::rounds`].
    rounds: u64,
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
            rounds: 0,
        }
    }

    /// Evaluation rounds of the steps run so far: swarm evaluations one after another, the swarms
    /// of a group ([`Backend::run_group`]) evaluated together counting once. In turn, the swarm
    /// evaluations; side by side, fewer: what a GPU would run in sequence.
    pub fn rounds(&self) -> u64 {
        self.rounds
    }

    /// `subdivide`: the refined surface of `pose` (the root turned by `basis`) in `s.refined`;
    /// returns the joints' positions.
    fn surface(&self, pose: &Pose, basis: Mat3, s: &mut Scratch) -> [Vec3; crate::shared::NUM_JOINTS] {
        subdivide::subdivide(&self.model, pose, basis, &mut s.cage, &mut s.refined)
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
        self.rounds += swarm.iterations as u64;
        Ok(swarm.result())
    }

    fn run_group(&mut self, jobs: Vec<StepJob>) -> Result<Vec<StepResult>> {
        let Some(first) = jobs.first() else {
            return Err(Error::Usage("run_group needs at least one step".into()));
        };
        let (estimate, basis) = (first.estimate, first.basis);
        let mut swarms: Vec<Swarm> = jobs.into_iter().map(|j| swarm_init::swarm_init(&self.cfg, j)).collect();
        loop {
            // The pose every swarm's particles are set into: each swarm's DOFs at its global
            // best (its start before the first evaluation), the rest at the estimate.
            let mut bests = estimate;
            for s in &swarms {
                for (&dof, &v) in s.job.dofs.iter().zip(&s.gbest) {
                    bests[dof] = v;
                }
            }
            let active: Vec<usize> = (0..swarms.len()).filter(|&k| !swarms[k].stopped).collect();
            // The group's best pose first: each swarm's global best scored with the others' as
            // they are now (one pose for the whole group).
            let poses: Vec<Pose> = std::iter::once(bests)
                .chain(active.iter().flat_map(|&k| {
                    let s = &swarms[k];
                    let d = s.num_dofs();
                    (0..s.particles).map(move |p| {
                        let mut pose = bests;
                        for (&dof, &v) in s.job.dofs.iter().zip(&s.pos[p * d..(p + 1) * d]) {
                            pose[dof] = v;
                        }
                        pose
                    })
                }))
                .collect();
            // One batch for the whole group: what makes the group cheaper on many threads.
            let fits = self.evaluate_in(&poses, basis);
            self.rounds += 1;
            for (&k, fit) in active.iter().zip(fits[1..].chunks(self.cfg.particles)) {
                // A swarm improves only where it beats the group's pose as it now scores: its
                // best's fitness was scored beside the others' older bests, and their gains
                // alone would lift its particles past it (and keep it from stopping). After the
                // first round; for a group of one the score is its own best's, to the bit.
                if swarms[k].gbest_fit.is_finite() {
                    swarms[k].gbest_fit = fits[0];
                }
                swarms[k].fit = fit.to_vec();
                best_update::best_update(&self.cfg, &mut swarms[k]);
            }
            if swarms.iter().all(|s| s.stopped) {
                break;
            }
            for s in &mut swarms {
                position_update::position_update(&self.cfg, s);
            }
        }
        Ok(swarms.iter().map(Swarm::result).collect())
    }

    fn score(&mut self, pose: &Pose) -> Result<f64> {
        Ok(self.evaluate(std::slice::from_ref(pose))[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::{dof_index, t_pose, DOFS};
    use crate::body::BodyDims;
    use crate::pso::STEPS;

    /// A backend on a small rig with the frame of `truth` loaded.
    fn loaded(truth: &Pose, cfg: PsoConfig) -> CpuBackend {
        let cams = crate::synth::studio_rig(3, 96, 80);
        let mut cpu = CpuBackend::new(BodyModel::new(BodyDims::default(), 1), &cams, cfg);
        let observed = cpu.render(truth);
        cpu.load_frame(&observed).unwrap();
        cpu
    }

    /// Step `k`'s job from `start`.
    fn job(k: usize, start: &Pose) -> StepJob {
        let dofs = STEPS[k].dofs.clone();
        StepJob {
            frame: 1,
            step: k as u32,
            spread: dofs.iter().map(|&d| DOFS[d].spread).collect(),
            dofs,
            estimate: *start,
            x0: 2.0,
            alt: None,
            basis: Mat3::IDENTITY,
            beside: false,
            carry: false,
        }
    }

    fn arms_off(truth: &Pose) -> Pose {
        let mut start = *truth;
        for k in [3, 4] {
            for &d in &STEPS[k].dofs {
                start[d] = (start[d] + 0.5 * DOFS[d].spread).clamp(DOFS[d].lo, DOFS[d].hi);
            }
        }
        start
    }

    fn truth() -> Pose {
        let mut p = t_pose(&BodyDims::default());
        p[dof_index("l_shoulder_gamma").unwrap()] = 1.2;
        p[dof_index("r_shoulder_gamma").unwrap()] = 1.2;
        p
    }

    /// A group of one swarm is the step run alone, to the bit.
    #[test]
    fn a_group_of_one_is_the_step() {
        let cfg = PsoConfig { particles: 6, ..PsoConfig::default() };
        let t = truth();
        let mut cpu = loaded(&t, cfg);
        let j = job(3, &arms_off(&t));
        let alone = cpu.run_step(j.clone()).unwrap();
        assert_eq!(cpu.rounds(), alone.iterations as u64);
        let group = cpu.run_group(vec![j]).unwrap();
        assert_eq!(cpu.rounds(), 2 * alone.iterations as u64, "a group of one counts its rounds as the step");
        assert_eq!((group[0].best, group[0].iterations, group[0].fitness), (alone.best, alone.iterations, alone.fitness));
    }

    /// Side by side, the two arms' swarms find both arms from one start, in either order (each
    /// swarm's random streams are its step's), and the frame's steps merge each swarm's DOFs.
    #[test]
    fn swarms_side_by_side_fit_both_arms_in_any_order() {
        let cfg = PsoConfig { particles: 10, ..PsoConfig::default() };
        let t = truth();
        let start = arms_off(&t);
        let mut cpu = loaded(&t, cfg);
        let (l, r) = (job(3, &start), job(4, &start));
        let lr = cpu.run_group(vec![l.clone(), r.clone()]).unwrap();
        // The two swarms were evaluated together: the rounds are the longer one's iterations.
        assert_eq!(cpu.rounds(), lr[0].iterations.max(lr[1].iterations) as u64);
        let rl = cpu.run_group(vec![r.clone(), l.clone()]).unwrap();
        assert_eq!((lr[0].best, lr[1].best), (rl[1].best, rl[0].best));
        let (before, merged) = (cpu.score(&start).unwrap(), {
            let (pose, iterations) = cpu.run_steps(vec![l.clone(), StepJob { beside: true, ..r.clone() }]).unwrap();
            assert_ne!(pose, start);
            assert_eq!(iterations, lr[0].iterations + lr[1].iterations);
            pose
        });
        let (in_turn, _) = cpu.run_steps(vec![l.clone(), r.clone()]).unwrap();
        let skel = crate::body::Skeleton::new(BodyDims::default());
        let cm = |p: &Pose| {
            let (a, b) = (skel.joints(p), skel.joints(&t));
            100.0 * a.iter().zip(&b).map(|(a, b)| a.distance(*b)).fold(0f32, f32::max)
        };
        // Measured: the worst joint 1.9 cm from 16.5 (in turn 1.6).
        assert!(cm(&merged) < 4.0 && cm(&in_turn) < 4.0, "worst joint {} cm from {}, in turn {}", cm(&merged), cm(&start), cm(&in_turn));
        assert!(cpu.score(&merged).unwrap() > before);
        // Every other DOF stays at the start.
        let moved: Vec<usize> = STEPS[3].dofs.iter().chain(&STEPS[4].dofs).copied().collect();
        assert!((0..DOFS.len()).filter(|d| !moved.contains(d)).all(|d| merged[d] == start[d]));
        assert!(l.dofs.iter().all(|&d| merged[d] == lr[0].best[d]) && r.dofs.iter().all(|&d| merged[d] == lr[1].best[d]));
    }
}
