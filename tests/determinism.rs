//! The tracker through the library: deterministic for a seed, never worse than its start, and
//! independent of the number of threads.

use vk_posetrack::backend::Backend;
use vk_posetrack::body::{skeleton::DOFS, BodyDims, BodyModel};
use vk_posetrack::cpu::CpuBackend;
use vk_posetrack::pso::swarm::StepJob;
use vk_posetrack::pso::{PsoConfig, STEPS};
use vk_posetrack::synth::{motion_poses, studio_rig, SynthConfig};

fn scene(cfg: PsoConfig) -> (CpuBackend, vk_posetrack::body::Pose) {
    let truth = motion_poses(&SynthConfig { frames: Some(0..1), ..SynthConfig::default() }).unwrap()[0];
    let cams = studio_rig(4, 120, 96);
    let observed = CpuBackend::new(BodyModel::new(BodyDims::default(), 2), &cams, cfg).render(&truth);
    let mut cpu = CpuBackend::new(BodyModel::new(BodyDims::default(), 1), &cams, cfg);
    cpu.load_frame(&observed).unwrap();
    (cpu, truth)
}

fn job(truth: &vk_posetrack::body::Pose, step: usize) -> StepJob {
    let mut start = *truth;
    for &d in &STEPS[step].dofs {
        start[d] += 0.5 * DOFS[d].spread;
    }
    StepJob {
        frame: 3,
        step: step as u32,
        dofs: STEPS[step].dofs.clone(),
        estimate: start,
        spread: STEPS[step].dofs.iter().map(|&d| DOFS[d].spread).collect(),
        x0: 2.0,
        alt: None,
        basis: glam::Mat3::IDENTITY,
        beside: false,
        carry: false,
    }
}

#[test]
fn same_seed_same_result_other_seed_other_path() {
    let cfg = PsoConfig { particles: 6, ..PsoConfig::default() };
    let (mut a, truth) = scene(cfg);
    let r1 = a.run_step(job(&truth, 3)).unwrap();
    let r2 = a.run_step(job(&truth, 3)).unwrap();
    assert_eq!(r1.best, r2.best);
    assert_eq!(r1.iterations, r2.iterations);
    let (mut b, _) = scene(PsoConfig { seed: 2, ..cfg });
    let r3 = b.run_step(job(&truth, 3)).unwrap();
    assert_ne!(r1.best, r3.best);
}

#[test]
fn a_step_never_ends_worse_than_it_started_and_runs_the_minimum_schedule() {
    let cfg = PsoConfig { particles: 6, ..PsoConfig::default() };
    let (mut cpu, truth) = scene(cfg);
    for step in [0, 3, 9] {
        let j = job(&truth, step);
        let start = cpu.score(&j.estimate).unwrap();
        let r = cpu.run_step(j).unwrap();
        assert!(r.fitness >= start, "step {step}: {} < {start}", r.fitness);
        assert_eq!(cpu.score(&r.best).unwrap(), r.fitness);
        assert!(r.iterations >= 21, "at least 20 non-improving iterations from x = 2");
    }
}

#[test]
fn thread_count_does_not_change_the_result() {
    let cfg = PsoConfig { particles: 5, ..PsoConfig::default() };
    let (mut cpu, truth) = scene(cfg);
    let r1 = cpu.run_step(job(&truth, 4)).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let r2 = pool.install(|| cpu.run_step(job(&truth, 4)).unwrap());
    assert_eq!(r1.best, r2.best);
}
