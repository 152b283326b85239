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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{skeleton::t_pose, BodyDims};
    use crate::pso::swarm::StepJob;

    fn swarm(cfg: &PsoConfig) -> Swarm {
        let job = StepJob {
            frame: 0,
            step: 0,
            dofs: vec![0, 1],
            estimate: t_pose(&BodyDims::default()),
            spread: vec![0.1, 0.1],
            x0: cfg.x_later,
            alt: None,
            basis: glam::Mat3::IDENTITY,
            beside: false,
            carry: false,
        };
        crate::cpu::swarm_init::swarm_init(cfg, job)
    }

    #[test]
    fn a_swarm_that_never_improves_stops_on_the_paper_schedule() {
        let cfg = PsoConfig { particles: 4, ..PsoConfig::default() };
        let mut s = swarm(&cfg);
        s.fit = vec![1.0; 4];
        best_update(&cfg, &mut s);
        assert_eq!((s.gbest_fit, s.x), (1.0, 2.0), "the first evaluation always improves on nothing");
        let mut n = 1;
        while !s.stopped {
            best_update(&cfg, &mut s);
            n += 1;
        }
        // 2 / e^x < 0.1 once x > ln 20 = 2.996: twenty steps of 0.05 from x = 2.
        assert_eq!(n, 21);
        // A stopped swarm ignores everything.
        s.fit = vec![5.0; 4];
        best_update(&cfg, &mut s);
        assert_eq!(s.gbest_fit, 1.0);
    }

    #[test]
    fn bests_follow_strict_improvement_and_lowest_index() {
        let cfg = PsoConfig { particles: 3, ..PsoConfig::default() };
        let mut s = swarm(&cfg);
        s.fit = vec![1.0, 3.0, 3.0];
        best_update(&cfg, &mut s);
        assert_eq!(s.gbest, s.pos[2..4].to_vec(), "ties go to the lower index");
        s.pos[0] = 9.0;
        s.fit = vec![0.5, 2.0, 2.0];
        best_update(&cfg, &mut s);
        assert_ne!(s.pbest[0], 9.0, "worse positions do not replace personal bests");
        assert!((s.x - 2.05).abs() < 1e-6);
    }
}
