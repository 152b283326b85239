//! Criterion benches of the CPU backend: fitness throughput (one pose scored in every view) and
//! PSO iteration latency, on an in-memory synthetic capture at the paper's settings.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use vk_posetrack::backend::Backend;
use vk_posetrack::body::{BodyDims, BodyModel, DEFAULT_LEVELS};
use vk_posetrack::cpu::CpuBackend;
use vk_posetrack::pso::swarm::StepJob;
use vk_posetrack::pso::{PsoConfig, STEPS};
use vk_posetrack::synth::{motion_poses, studio_rig, SynthConfig};

fn setup(views: usize) -> (CpuBackend, vk_posetrack::body::Pose) {
    let pose = motion_poses(&SynthConfig { frames: Some(0..1), ..SynthConfig::default() }).unwrap()[0];
    let cams = studio_rig(views, 720, 576);
    let dims = BodyDims::default();
    let observed = CpuBackend::new(BodyModel::new(dims, DEFAULT_LEVELS + 1), &cams, PsoConfig::default()).render(&pose);
    let mut cpu = CpuBackend::new(BodyModel::new(dims, DEFAULT_LEVELS), &cams, PsoConfig::default());
    cpu.load_frame(&observed).unwrap();
    (cpu, pose)
}

fn fitness_throughput(c: &mut Criterion) {
    let (cpu, pose) = setup(10);
    let mut g = c.benchmark_group("fitness");
    g.throughput(Throughput::Elements(10 * 10));
    let poses = vec![pose; 10];
    g.bench_function("10 particles x 10 views 720x576", |b| b.iter(|| cpu.evaluate(&poses)));
    g.finish();
}

fn iteration_latency(c: &mut Criterion) {
    let (mut cpu, pose) = setup(10);
    let mut g = c.benchmark_group("step");
    g.sample_size(10);
    let dofs = STEPS[3].dofs.clone();
    let spread = dofs.iter().map(|&d| vk_posetrack::body::skeleton::DOFS[d].spread).collect::<Vec<_>>();
    g.bench_function("left upper arm step, 10 particles, 10 views", |b| {
        b.iter(|| cpu.run_step(StepJob { frame: 1, step: 3, dofs: dofs.clone(), estimate: pose, spread: spread.clone(), x0: 2.0 }).unwrap())
    });
    g.finish();
}

criterion_group!(benches, fitness_throughput, iteration_latency);
criterion_main!(benches);
