//! What a tracking backend does: hold one frame's observed silhouettes and run one hierarchical
//! step's PSO on them. The CPU backend is the reference; the Vulkan backend runs the same stages.

use crate::body::Pose;
use crate::pso::swarm::{StepJob, StepResult};
use crate::silhouette::Bitmask;
use crate::Result;

pub trait Backend {
    /// A name for logs and output files, with the device where there is one.
    fn name(&self) -> String;
    /// Makes `observed` (one mask per camera, in calibration order) the frame to fit.
    fn load_frame(&mut self, observed: &[Bitmask]) -> Result<()>;
    /// Whether [`Backend::load_pictures`] takes a take's pictures: where the backend was asked
    /// to segment on the device it tracks on.
    fn segments_pictures(&self) -> bool {
        false
    }
    /// Segments `frame`'s pictures (as `segment::segment` does) where the backend tracks and
    /// makes the silhouettes the frame to fit, none of them leaving the device; returns what each
    /// is (count, box). Only where [`Backend::segments_pictures`] says so.
    fn load_pictures(&mut self, frame: &crate::segment::frame::PictureFrame) -> Result<Vec<crate::segment::frame::MaskSummary>> {
        let _ = frame;
        Err(crate::Error::Usage(format!("{}: this backend does not segment pictures; segment them and load the masks", self.name())))
    }
    /// The silhouettes of the frame [`Backend::load_pictures`] loaded, read back (for the checks
    /// after tracking, on the few frames they look at).
    fn loaded_masks(&mut self) -> Result<Vec<Bitmask>> {
        Err(crate::Error::Usage(format!("{}: this backend does not segment pictures", self.name())))
    }
    /// Makes `keypoints` (one entry per camera, or none at all) the loaded frame's 2-D keypoints;
    /// the fitness adds their term (`cpu::keypoints`) until the next call.
    fn load_keypoints(&mut self, keypoints: &[crate::keypoints::ViewKeypoints]) -> Result<()>;
    /// Runs one step's PSO to its stop and returns the global best.
    fn run_step(&mut self, job: StepJob) -> Result<StepResult>;
    /// Runs `jobs` side by side ([`StepJob::beside`]): every swarm from the first job's estimate,
    /// all in lockstep, each particle scored with the other swarms' DOFs at their global bests;
    /// each round also scores the group's pose (every swarm at its best), and a swarm improves
    /// only on beating it. Each swarm stops on its own schedule. Returns each job's best (its own
    /// DOFs) and evaluations.
    fn run_group(&mut self, jobs: Vec<StepJob>) -> Result<Vec<StepResult>> {
        let _ = jobs;
        Err(crate::Error::Usage(format!("{}: side-by-side limbs are not built on this backend (use `backend` cpu)", self.name())))
    }
    /// Runs `jobs` in order, each from the best of the one before (the first from its own
    /// estimate; the others' estimates are not read), a job marked `beside` with the one before
    /// it ([`Backend::run_group`]): a frame's steps. Returns the last best and the evaluations of
    /// all. The Vulkan backend runs the whole table on the device, with no read-back between
    /// steps; this default runs them one by one.
    fn run_steps(&mut self, jobs: Vec<StepJob>) -> Result<(Pose, u32)> {
        let Some(mut estimate) = jobs.first().map(|j| j.estimate) else {
            return Err(crate::Error::Usage("run_steps needs at least one step".into()));
        };
        let mut iterations = 0;
        let mut jobs = jobs.into_iter().peekable();
        while let Some(mut job) = jobs.next() {
            job.estimate = estimate;
            let mut group = vec![job];
            while let Some(mut next) = jobs.next_if(|j| j.beside) {
                next.estimate = estimate;
                group.push(next);
            }
            if group.len() == 1 {
                let r = self.run_step(group.remove(0))?;
                estimate = r.best;
                iterations += r.iterations;
                continue;
            }
            let dofs: Vec<Vec<usize>> = group.iter().map(|j| j.dofs.clone()).collect();
            for (r, dofs) in self.run_group(group)?.into_iter().zip(dofs) {
                for d in dofs {
                    estimate[d] = r.best[d];
                }
                iterations += r.iterations;
            }
        }
        Ok((estimate, iterations))
    }
    /// Fitness of one pose against the loaded frame.
    fn score(&mut self, pose: &Pose) -> Result<f64>;
    /// What the Vulkan validation layers reported since the last call (empty elsewhere).
    fn validation_messages(&self) -> Vec<String> {
        Vec::new()
    }
}
