use std::path::{Path, PathBuf};
use vk_posetrack::capture::GroundTruth;
use vk_posetrack::eval::{evaluate, report, Evaluation};
use vk_posetrack::track::TrackResult;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// Runs to evaluate: poses.json files or folders holding one
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// The capture the runs tracked (its ground_truth.json is the reference)
    #[arg(long)]
    pub capture: PathBuf,
    /// Print one JSON object instead of tables
    #[arg(long)]
    pub json: bool,
    /// Also draw error_per_joint.png and error_per_frame.png into this folder (as the paper's Fig. 3)
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Replace existing plots in --plots
    #[arg(long)]
    pub force: bool,
}

pub fn evaluate_paths(runs: &[PathBuf], capture: &Path) -> anyhow::Result<(Evaluation, bool)> {
    let mut loaded = Vec::new();
    for r in runs {
        let p = if r.is_dir() { r.join("poses.json") } else { r.clone() };
        loaded.push((p.display().to_string(), TrackResult::load(&p)?));
    }
    if !capture.is_dir() {
        anyhow::bail!("{}: not a capture directory", capture.display());
    }
    let gt_path = capture.join("ground_truth.json");
    let gt = if gt_path.exists() { Some(GroundTruth::load(&gt_path)?) } else { None };
    if gt.is_none() && loaded.len() < 2 {
        anyhow::bail!("{}: missing, and a single run has no spread to report; give the ground truth or several runs", gt_path.display());
    }
    Ok((evaluate(&loaded, gt.as_ref())?, gt.is_some()))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (e, has_truth) = evaluate_paths(&a.runs, &a.capture)?;
    if let Some(dir) = &a.plots {
        anyhow::ensure!(has_truth, "--plots: {} has no ground_truth.json, so there is no error to plot", a.capture.display());
        for p in vk_posetrack::plot::write_plots(&e, dir, a.force)? {
            eprintln!("wrote {}", p.display());
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&e)?);
    } else {
        print!("{}", report(&e, has_truth));
    }
    Ok(())
}
