//! `cpu::best_update`: personal and global bests, the inertia counter and the stop flag (the twin of
//! the GPU stage, which makes the same decisions on the device).

use crate::pso::{PsoConfig, Swarm};

/// Synchronous update after the whole swarm was evaluated. A particle's best moves on strict
/// improvement; the global best is the first particle (lowest index) with the highest personal
/// best, and only replaces the old one if strictly better. An iteration that does not improve it
/// adds `x_step` to `x`; the swarm stops once `w < w_stop` or after `max_iterations`.
pub fn best_update(cfg: &PsoConfig, s: &mut Swarm) {
    if s.stopped {
        return;
    }
    let d = s.num_dofs();
    for p in 0..s.particles {
        if s.fit[p] > s.pbest_fit[p] {
            s.pbest_fit[p] = s.fit[p];
            s.pbest[p * d..(p + 1) * d].copy_from_slice(&s.pos[p * d..(p + 1) * d]);
        }
    }
    let mut best = 0;
    for p in 1..s.particles {
        if s.pbest_fit[p] > s.pbest_fit[best] {
            best = p;
        }
    }
    if s.pbest_fit[best] > s.gbest_fit {
        s.gbest_fit = s.pbest_fit[best];
        s.gbest.copy_from_slice(&s.pbest[best * d..(best + 1) * d]);
    } else {
        s.x += cfg.x_step;
    }
    s.iterations += 1;
    if cfg.inertia(s.x) < cfg.w_stop || s.iterations >= cfg.max_iterations {
        s.stopped = true;
    }
}
