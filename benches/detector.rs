//! Criterion bench of the built-in person detector (`vk_posetrack::detect`) on one 1088x1920
//! picture of the Pose2Sim demo that the tests ship: the full detector (the letterboxed crop and
//! the network), the landmark network on the person's square (crop and network), and one frame
//! followed as tracking mode runs it (landmarks only, the detector not needed). One thread each:
//! the cameras of a take run in parallel.

use criterion::{criterion_group, criterion_main, Criterion};
use vk_posetrack::detect::follow::{detect_all, landmarks_in};
use vk_posetrack::detect::model::Networks;

fn detector(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/pose2sim_frames/images/cam03/000000.jpg");
    let img = vk_posetrack::segment::load_rgb(path.as_ref()).expect("the shipped frame");
    let nets = Networks::get().expect("the vendored networks");
    let square = detect_all(nets, &img).expect("runs").first().expect("the subject").square();
    let mut g = c.benchmark_group("detector 1088x1920");
    g.sample_size(20);
    g.bench_function("full detector", |b| b.iter(|| detect_all(nets, &img).unwrap()));
    g.bench_function("landmarks", |b| b.iter(|| landmarks_in(nets, &img, square).unwrap()));
    g.finish();
}

criterion_group!(benches, detector);
criterion_main!(benches);
