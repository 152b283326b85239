use vk_posetrack::body::*;
use vk_posetrack::cpu::*;
use std::time::Instant;
fn main() {
    let cap = vk_posetrack::capture::Capture::load(std::path::Path::new("/tmp/c1"), Some(0..1)).unwrap();
    let pose = cap.ground_truth.as_ref().unwrap().frames[0].pose;
    let cfg = vk_posetrack::pso::PsoConfig::default();
    let reference = CpuBackend::new(BodyModel::new(BodyDims::default(), 4), &cap.cameras, cfg).render(&pose);
    let total: u64 = reference.iter().map(|m| m.count()).sum();
    for l in 0..=3 {
        let b = CpuBackend::new(BodyModel::new(BodyDims::default(), l), &cap.cameras, cfg);
        let masks = b.render(&pose);
        let xor: u64 = masks.iter().zip(&reference).map(|(a, r)| a.count() + r.count() - 2 * a.and_count(r)).sum();
        let t = Instant::now();
        for _ in 0..20 { b.render(&pose); }
        println!("level {l}: {} tris, xor vs level 4 = {:.2}% of {} px, render 10 views {:?}", b.model.triangles.len(), 100.0 * xor as f64 / total as f64, total, t.elapsed() / 20);
    }
}
