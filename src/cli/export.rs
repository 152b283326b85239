use std::path::PathBuf;
use vk_posetrack::track::TrackResult;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// A run: its folder (holding poses.json) or the poses.json itself
    pub run: PathBuf,
    /// Frame rate of the BVH and TRC (default: the one poses.json records)
    #[arg(long)]
    pub fps: Option<f64>,
    /// Replace existing motion.bvh, joints.csv and joints.trc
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
    vk_posetrack::export::write_all(&r, &dir)?;
    println!("wrote {} frames at {} fps to {}: {}", r.frames.len(), r.fps, dir.display(), vk_posetrack::export::FILES.join(", "));
    Ok(())
}
