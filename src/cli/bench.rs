use std::path::PathBuf;
use vk_posetrack::body::BodyModel;
use vk_posetrack::capture::Capture;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The capture to measure on (its first two frames)
    pub capture: PathBuf,
    #[command(flatten)]
    pub pso: super::track::PsoArgs,
    /// Repetitions per timed stage (the median is reported)
    #[arg(long, default_value_t = 20)]
    pub reps: usize,
    /// Also compare subdivision levels 0..3 against level 4
    #[arg(long)]
    pub levels_table: bool,
    /// Print JSON instead of tables
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = a.pso.config()?;
    let capture = Capture::load(&a.capture, None)?;
    let dims = super::track::body_for(&a.capture, None)?;
    let model = BodyModel::new(dims, a.pso.levels);
    let b = vk_posetrack::bench::bench_cpu(&capture, &model, cfg, a.reps)?;
    let pose = capture.ground_truth.as_ref().map(|g| g.frames[0].pose);
    let levels = match (a.levels_table, pose) {
        (true, Some(p)) => vk_posetrack::bench::bench_levels(&capture, &p, dims, a.reps.min(5)),
        (true, None) => anyhow::bail!("--levels-table needs a capture with ground_truth.json"),
        _ => Vec::new(),
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "cpu": b, "levels": levels }))?);
    } else {
        print!("{}", vk_posetrack::bench::report(&b, &levels));
    }
    Ok(())
}
