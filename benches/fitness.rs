//! Criterion benches of both backends: fitness throughput (a swarm scored in every view) and PSO
//! step latency, on an in-memory synthetic capture at the paper's settings (10 views, 720x576).
//! The Vulkan group runs on the default device (`vk-posetrack devices`); it is skipped, with a
//! note, where there is none. The segment group times silhouettes from one synthetic camera image.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use vk_posetrack::backend::Backend;
use vk_posetrack::body::{BodyDims, BodyModel, Pose, DEFAULT_LEVELS};
use vk_posetrack::camera::Camera;
use vk_posetrack::cpu::CpuBackend;
use vk_posetrack::pso::swarm::StepJob;
use vk_posetrack::pso::{PsoConfig, STEPS};
use vk_posetrack::silhouette::Bitmask;
use vk_posetrack::synth::{motion_poses, studio_rig, SynthConfig};
use vk_posetrack::vulkan::{ContextOptions, VulkanBackend};

struct Setup {
    model: BodyModel,
    cams: Vec<Camera>,
    observed: Vec<Bitmask>,
    pose: Pose,
}

fn setup(views: usize) -> Setup {
    let pose = motion_poses(&SynthConfig { frames: Some(0..1), ..SynthConfig::default() }).unwrap()[0];
    let cams = studio_rig(views, 720, 576);
    let dims = BodyDims::default();
    let observed = CpuBackend::new(BodyModel::new(dims, DEFAULT_LEVELS + 1), &cams, PsoConfig::default()).render(&pose);
    Setup { model: BodyModel::new(dims, DEFAULT_LEVELS), cams, observed, pose }
}

fn job(pose: Pose) -> StepJob {
    let dofs = STEPS[3].dofs.clone();
    let spread = dofs.iter().map(|&d| vk_posetrack::body::skeleton::DOFS[d].spread).collect();
    StepJob {
        frame: 1,
        step: 3,
        dofs,
        estimate: pose,
        spread,
        x0: 2.0,
        alt: None,
        basis: glam::Mat3::IDENTITY,
        beside: false,
        carry: false,
    }
}

fn cpu_benches(c: &mut Criterion) {
    let s = setup(10);
    let mut cpu = CpuBackend::new(s.model.clone(), &s.cams, PsoConfig::default());
    cpu.load_frame(&s.observed).unwrap();
    let mut g = c.benchmark_group("cpu");
    g.sample_size(10);
    g.throughput(Throughput::Elements(10 * 10));
    let poses = vec![s.pose; 10];
    g.bench_function("fitness: 10 poses x 10 views 720x576", |b| b.iter(|| cpu.evaluate(&poses)));
    g.throughput(Throughput::Elements(1));
    g.bench_function("step: left upper arm, 10 particles", |b| b.iter(|| cpu.run_step(job(s.pose)).unwrap()));
    g.finish();
}

fn vulkan_benches(c: &mut Criterion) {
    let s = setup(10);
    let mut g = c.benchmark_group("vulkan");
    g.sample_size(10);
    for particles in [10, 100] {
        let cfg = PsoConfig { particles, ..PsoConfig::default() };
        let mut gpu =
            match VulkanBackend::new(&ContextOptions::default(), &s.model, &s.cams, cfg, vk_posetrack::vulkan::backend::DEFAULT_BATCH) {
                Ok(g) => g,
                Err(e) => {
                    eprintln!("vulkan benches skipped: {e}");
                    return;
                }
            };
        gpu.load_frame(&s.observed).unwrap();
        let poses = vec![s.pose; particles];
        g.throughput(Throughput::Elements(particles as u64 * 10));
        g.bench_function(format!("fitness: {particles} poses x 10 views 720x576"), |b| b.iter(|| gpu.engine.evaluate(&poses).unwrap()));
        g.throughput(Throughput::Elements(1));
        g.bench_function(format!("step: left upper arm, {particles} particles"), |b| b.iter(|| gpu.run_step(job(s.pose)).unwrap()));
    }
    g.finish();
}

fn segment_benches(c: &mut Criterion) {
    use vk_posetrack::segment::{segment, BackgroundModel, SegmentConfig};
    use vk_posetrack::synth::images;
    let s = setup(1);
    let studio = images::studio(0, 720, 576);
    let plates: Vec<_> = (0..images::PLATES as u32).map(|k| images::plate(&studio, 720, 576, k)).collect();
    let bg = BackgroundModel::from_plates(&plates, "plates".as_ref()).unwrap();
    let joints = s.model.skeleton.joints(&s.pose);
    let img = images::render(&studio, &s.cams[0], &s.observed[0], &joints, images::Light::at(5), 9);
    let mut g = c.benchmark_group("segment");
    g.sample_size(20);
    g.throughput(Throughput::Elements(1));
    g.bench_function("one 720x576 image", |b| b.iter(|| segment(&bg, &img, &SegmentConfig::default(), None)));
    g.finish();
}

criterion_group!(benches, cpu_benches, vulkan_benches, segment_benches);
criterion_main!(benches);
