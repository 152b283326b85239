use std::path::PathBuf;
use vk_posetrack::take::export::{export_run, ExportOptions};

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
    /// Replace existing exports (motion.bvh, joints.csv, joints.trc, joints.c3d, angles.mot, opensim.mot, joints.json)
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub smooth: super::filter_args::FilterArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let filter = a.smooth.any().then(|| a.smooth.filter(Default::default()));
    let opts = ExportOptions { fps: a.fps, markers: a.markers, truth: a.truth, out: a.out.clone(), force: a.force, filter };
    let e = export_run(&a.run, &opts)?;
    if e.run.body.is_none() {
        eprintln!("warning: {} records no body; the BVH uses the default body's bone lengths", e.source.display());
    }
    let files = vk_posetrack::export::FILES.join(", ");
    println!("wrote {} frames at {} fps to {}: {files}", e.run.frames.len(), e.run.fps, e.dir.display());
    Ok(())
}
