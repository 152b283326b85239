use std::path::PathBuf;
use vk_posetrack::record::TrackResult;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// A run: its folder (holding poses.json) or the poses.json itself
    pub run: PathBuf,
    /// Frame rate of the BVH and TRC (default: the one poses.json records)
    #[arg(long)]
    pub fps: Option<f64>,
    /// Marker names and order of joints.trc: native (our joints), halpe26, body25 or coco17 (Pose2Sim's
    /// OpenSim models)
    #[arg(long, default_value = "native")]
    pub markers: vk_posetrack::export::MarkerSet,
    /// RUN is a synthetic capture: export its ground truth (ground_truth.json, with body.toml's
    /// bone lengths) in the same files, to compare a run with the truth in other tools
    #[arg(long)]
    pub truth: bool,
    /// The folder to write into (default: the run's; required with --truth, so that nothing is
    /// written into a capture). Made if missing
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace existing exports (motion.bvh, joints.csv, joints.trc, joints.c3d, angles.mot, joints.json)
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (dir, path) = if a.run.is_dir() {
        (a.run.clone(), a.run.join(if a.truth { "ground_truth.json" } else { "poses.json" }))
    } else {
        (a.run.parent().unwrap_or(".".as_ref()).to_path_buf(), a.run.clone())
    };
    let mut r = if a.truth {
        let gt = vk_posetrack::capture::GroundTruth::load(&path)?;
        let body_file = dir.join("body.toml");
        let body = body_file.exists().then(|| vk_posetrack::body::BodyDims::load(&body_file)).transpose()?;
        TrackResult::from_truth(&gt, body, &path)?
    } else {
        TrackResult::load(&path)?
    };
    let dir = match a.out {
        Some(out) => out,
        None if a.truth => anyhow::bail!("--truth needs --out (the capture is not written into)"),
        None => dir,
    };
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
    // Made only once everything is checked, so that a refused export leaves no folder behind.
    std::fs::create_dir_all(&dir).map_err(|e| anyhow::anyhow!("{}: cannot make the folder: {e}", dir.display()))?;
    vk_posetrack::export::write_all(&r, &dir, a.markers)?;
    println!("wrote {} frames at {} fps to {}: {}", r.frames.len(), r.fps, dir.display(), vk_posetrack::export::FILES.join(", "));
    Ok(())
}
