//! The state of one swarm during one hierarchical step. The backends advance it with their
//! `position_update` and `best_update` stages; on the GPU the same fields live in one buffer.

use super::rng;
use super::PsoConfig;
use crate::body::skeleton::{Pose, DOFS};
use rand_mt::Mt19937GenRand32;

/// What a step optimises and where it starts.
#[derive(Debug, Clone)]
pub struct StepJob {
    pub frame: u32,
    pub step: u32,
    /// The DOFs this step moves (indices into the pose).
    pub dofs: Vec<usize>,
    /// The current estimate: particle 0 starts here, the others around it; the DOFs that the step
    /// does not move stay at these values.
    pub estimate: Pose,
    /// Per active DOF: half-width of the initial scatter, and the velocity limit.
    pub spread: Vec<f32>,
    /// Initial `x` of the inertia schedule.
    pub x0: f32,
}

/// The best a step found.
#[derive(Debug, Clone)]
pub struct StepResult {
    pub best: Pose,
    pub fitness: f64,
    /// Swarm evaluations, the initial one included.
    pub iterations: u32,
}

/// Swarm state; positions and velocities are particle-major (`p * dofs + d`).
#[derive(Debug, Clone)]
pub struct Swarm {
    pub job: StepJob,
    pub particles: usize,
    pub pos: Vec<f32>,
    pub vel: Vec<f32>,
    pub fit: Vec<f64>,
    pub pbest: Vec<f32>,
    pub pbest_fit: Vec<f64>,
    pub gbest: Vec<f32>,
    pub gbest_fit: f64,
    pub x: f32,
    pub iterations: u32,
    pub stopped: bool,
    /// One generator per (particle, DOF).
    pub rngs: Vec<Mt19937GenRand32>,
}

impl Swarm {
    /// Scatters the particles: particle 0 at the estimate, every other one uniformly within the
    /// spread around it (clamped to the bounds), all at rest. Fitnesses are unknown until evaluated.
    pub fn new(cfg: &PsoConfig, job: StepJob) -> Swarm {
        let (n, d) = (cfg.particles, job.dofs.len());
        let mut rngs = Vec::with_capacity(n * d);
        let mut pos = Vec::with_capacity(n * d);
        for p in 0..n {
            for (k, &dof) in job.dofs.iter().enumerate() {
                let mut r = rng::stream(cfg.seed, job.frame, job.step, p as u32, k as u32);
                let u = rng::unit(&mut r);
                let centre = job.estimate[dof];
                let x = if p == 0 { centre } else { centre + (2.0 * u - 1.0) * job.spread[k] };
                pos.push(x.clamp(DOFS[dof].lo, DOFS[dof].hi));
                rngs.push(r);
            }
        }
        Swarm {
            particles: n,
            vel: vec![0.0; n * d],
            fit: vec![f64::NEG_INFINITY; n],
            pbest: pos.clone(),
            pbest_fit: vec![f64::NEG_INFINITY; n],
            gbest: pos[..d].to_vec(),
            gbest_fit: f64::NEG_INFINITY,
            x: job.x0,
            iterations: 0,
            stopped: false,
            pos,
            rngs,
            job,
        }
    }

    pub fn num_dofs(&self) -> usize {
        self.job.dofs.len()
    }

    /// The full pose of particle `p`: the estimate with the step's DOFs replaced.
    pub fn pose(&self, p: usize) -> Pose {
        let d = self.num_dofs();
        self.compose(&self.pos[p * d..(p + 1) * d])
    }

    /// The estimate with the step's DOFs set to `values`.
    pub fn compose(&self, values: &[f32]) -> Pose {
        let mut pose = self.job.estimate;
        for (&dof, &v) in self.job.dofs.iter().zip(values) {
            pose[dof] = v;
        }
        pose
    }

    pub fn result(&self) -> StepResult {
        StepResult { best: self.compose(&self.gbest), fitness: self.gbest_fit, iterations: self.iterations }
    }
}
