use vk_posetrack::body::*;
use vk_posetrack::cpu::*;
use std::time::Instant;
fn main() {
    let cap = vk_posetrack::capture::Capture::load(std::path::Path::new("/tmp/c1"), Some(0..1)).unwrap();
    let model = BodyModel::new(BodyDims::default(), 2);
    println!("cage {} verts {} faces; refined {} verts {} tris; stencil nnz {}", model.cage.local.len(), model.cage.faces.len(), model.num_refined_vertices(), model.triangles.len(), model.stencil.weights.len());
    let pose = cap.ground_truth.as_ref().unwrap().frames[0].pose;
    let mut cage = Vec::new(); let mut refined = Vec::new(); let mut snapped = Vec::new();
    let n = 200;
    let t = Instant::now(); for _ in 0..n { pose_to_cage::pose_to_cage(&model, &pose, &mut cage); } println!("pose_to_cage {:?}", t.elapsed()/n);
    let t = Instant::now(); for _ in 0..n { subdivide::subdivide(&model.stencil, &cage, &mut refined); } println!("subdivide {:?}", t.elapsed()/n);
    let cams: Vec<_> = cap.cameras.iter().map(|c| c.projector()).collect();
    let t = Instant::now(); for _ in 0..n { raster::project(&cams[0], &refined, &mut snapped); } println!("project {:?}", t.elapsed()/n);
    let mut m = vk_posetrack::silhouette::Bitmask::new(720, 576);
    let t = Instant::now(); for _ in 0..n { m.clear(); raster::raster_snapped(&snapped, &model.triangles, &mut m); } println!("raster one view {:?} ({} px)", t.elapsed()/n, m.count());
    let t = Instant::now(); for _ in 0..n { fitness::fitness_counts(&m, &cap.silhouettes[0][0]); } println!("fitness one view {:?}", t.elapsed()/n);
}
