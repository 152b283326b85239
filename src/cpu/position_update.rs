//! `cpu::position_update`: the PSO velocity and position update, the twin of the GPU stage.

use crate::body::skeleton::DOFS;
use crate::pso::{rng, PsoConfig, Swarm};

/// `v = w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)`, `v` limited to the DOF's spread, `x += v`,
/// `x` kept within the DOF's bounds (a particle that hits a bound stops along that DOF). Each
/// (particle, DOF) draws r1 then r2 from its own stream. A stopped swarm does nothing.
pub fn position_update(cfg: &PsoConfig, s: &mut Swarm) {
    if s.stopped {
        return;
    }
    let w = cfg.inertia(s.x);
    let d = s.num_dofs();
    for p in 0..s.particles {
        for k in 0..d {
            let i = p * d + k;
            let r1 = rng::unit(&mut s.rngs[i]);
            let r2 = rng::unit(&mut s.rngs[i]);
            let x = s.pos[i];
            let vmax = s.job.spread[k];
            let v = (w * s.vel[i] + cfg.c1 * r1 * (s.pbest[i] - x) + cfg.c2 * r2 * (s.gbest[k] - x)).clamp(-vmax, vmax);
            let dof = DOFS[s.job.dofs[k]];
            let nx = x + v;
            if nx < dof.lo || nx > dof.hi {
                s.pos[i] = nx.clamp(dof.lo, dof.hi);
                s.vel[i] = 0.0;
            } else {
                s.pos[i] = nx;
                s.vel[i] = v;
            }
        }
    }
}
