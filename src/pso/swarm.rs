//! The state of one swarm during one hierarchical step. The backends advance it with their
//! `position_update` and `best_update` stages; on the GPU the same fields live in one buffer.

use crate::body::skeleton::Pose;
use glam::Mat3;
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
    /// A second start (a predicted pose): the later half of the swarm scatters around its values
    /// of the step's DOFs instead of the estimate's. `None`: the whole swarm around the estimate.
    pub alt: Option<Pose>,
    /// The root's orientation during the step: the poses' trunk angles are a turn from it
    /// (`body::basis`; identity: absolute angles). The steps of one frame share it.
    pub basis: Mat3,
    /// Runs beside the job before it ([`crate::pso::Step::beside`]): from the same estimate, in
    /// lockstep with it, on DOFs of its own.
    pub beside: bool,
    /// A trunk step that carries the limbs ([`crate::body::carry`]): each particle's shoulders and
    /// hips keep the world directions they have in the estimate.
    pub carry: bool,
}

impl StepJob {
    /// The first particle that starts around [`StepJob::alt`]: half the swarm (rounded up) stays
    /// at the estimate, so particle 0 keeps the last pose; `particles` when there is no second start.
    pub fn alt_from(&self, particles: usize) -> usize {
        if self.alt.is_some() && particles >= 2 {
            particles.div_ceil(2)
        } else {
            particles
        }
    }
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
        if self.job.carry {
            crate::body::carry::carry(&self.job.estimate, self.job.basis, &mut pose);
        }
        pose
    }

    pub fn result(&self) -> StepResult {
        StepResult { best: self.compose(&self.gbest), fitness: self.gbest_fit, iterations: self.iterations }
    }
}
