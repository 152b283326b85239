use std::path::{Path, PathBuf};
use vk_posetrack::capture::LoadOptions;
use vk_posetrack::eval::masks::{report as mask_report, score_paths};
use vk_posetrack::eval::{evaluate_paths, report};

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
    /// Score each run against masks instead of the ground truth: per camera, the IoU of the
    /// tracked model's silhouette with the mask (DIR/<camera>/<frame>.png, as `segment --out`
    /// writes them, or another segmenter's; default CAPTURE/silhouettes) over the fitted frames,
    /// with the run's body, offsets and (where it refined them) its cameras
    #[arg(long, value_name = "DIR", num_args = 0..=1)]
    pub masks: Option<Option<PathBuf>>,
    /// Score each run as its exports show it: its filtered poses (`track --filter`), where it
    /// has them, not the tracked ones
    #[arg(long)]
    pub exported: bool,
    #[command(flatten)]
    pub cams: crate::cli::capture_args::CameraArgs,
}

/// `--masks`: each run's model scored against the masks, a table (or JSON list) per run.
fn score_masks(a: &Args, dir: Option<&Path>) -> anyhow::Result<()> {
    let opts = LoadOptions { cameras: a.cams.cameras.clone(), units: a.cams.units, ..LoadOptions::default() };
    let mut all = Vec::new();
    for r in &a.runs {
        let s = score_paths(r, &a.capture, dir, &opts)?;
        if !a.json {
            println!("{}: the model against {} (cameras of {})", s.run.display(), s.masks.display(), s.cameras.display());
            print!("{}", mask_report(&s.score));
        }
        all.push(s);
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&all)?);
    }
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(dir) = &a.masks {
        anyhow::ensure!(a.plots.is_none(), "--plots draws the error against the ground truth; --masks scores against masks: give one");
        return score_masks(&a, dir.as_deref());
    }
    let (e, has_truth) = evaluate_paths(&a.runs, &a.capture, a.exported)?;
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
