//! `cpu::swarm_init`: the start of a step, the twin of the GPU stage of the same name.

use crate::body::skeleton::DOFS;
use crate::pso::rng;
use crate::pso::swarm::{StepJob, Swarm};
use crate::pso::PsoConfig;

/// `cpu::swarm_init`: seeds one generator per (particle, DOF) and scatters the swarm, the twin of
/// the GPU stage. Particles before [`StepJob::alt_from`] start around the estimate, the others
/// around the job's second start; the first particle of each group exactly at its centre, every
/// other one uniformly within the spread around it (clamped to the bounds), all at rest.
/// Fitnesses are unknown until evaluated.
pub fn swarm_init(cfg: &PsoConfig, job: StepJob) -> Swarm {
    let (n, d) = (cfg.particles, job.dofs.len());
    let alt_from = job.alt_from(n);
    let alt = job.alt.unwrap_or(job.estimate);
    let mut rngs = Vec::with_capacity(n * d);
    let mut pos = Vec::with_capacity(n * d);
    for p in 0..n {
        for (k, &dof) in job.dofs.iter().enumerate() {
            let mut r = rng::stream(cfg.seed, job.frame, job.step, p as u32, k as u32);
            let u = rng::unit(&mut r);
            let centre = if p >= alt_from { alt[dof] } else { job.estimate[dof] };
            let x = if p == 0 || p == alt_from { centre } else { centre + (2.0 * u - 1.0) * job.spread[k] };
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
