use std::path::PathBuf;
use vk_posetrack::track::TrackResult;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// A run: its folder (holding poses.json) or the poses.json itself
    pub run: PathBuf,
    /// Frame rate of the BVH and TRC (default: the one poses.json records)
    #[arg(long)]
    pub fps: Option<f64>,
    /// Marker names and order of joints.trc: native (our joints), halpe26 or body25 (Pose2Sim's
    /// OpenSim models)
    #[arg(long, default_value = "native")]
    pub markers: vk_posetrack::export::MarkerSet,
    /// Replace existing exports (motion.bvh, joints.csv, joints.trc, angles.mot, joints.json)
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (dir, path) = if a.run.is_dir() {
        (a.run.clone(), a.run.join("poses.json"))
    } else {
        (a.run.parent().unwrap_or(".".as_ref()).to_path_buf(), a.run.clone())
    };
    let mut r = TrackResult::load(&path)?;
    if let Some(f) = a.fps {
        anyhow::ensure!(f.is_finite() && f > 0.0, "--fps {f}: must be a positive number");
        r.fps = f;
    }
    if r.body.is_none() {
        eprintln!("warning: {} records no body; the BVH uses the default body's bone lengths", path.display());
    }
    for name in vk_posetrack::export::FILES {
        let p = dir.join(name);
        anyhow::ensure!(a.force || !p.exists(), "{}: already exists (pass --force to replace it)", p.display());
    }
    vk_posetrack::export::write_all(&r, &dir, a.markers)?;
    println!("wrote {} frames at {} fps to {}: {}", r.frames.len(), r.fps, dir.display(), vk_posetrack::export::FILES.join(", "));
    Ok(())
}
