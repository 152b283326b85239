use std::path::PathBuf;
use vk_posetrack::batch::{self, Shard};
use vk_posetrack::take::TakeOptions;

#[derive(clap::Args)]
pub struct Args {
    /// The manifest: TOML, one [[take]] table per take (name, capture, and track's options by
    /// their long names: cameras, units, frames, body, fps, offsets, particles, seed, keypoints,
    /// refine-cameras, lab-frame)
    pub manifest: PathBuf,
    /// The batch folder: one folder per take (track's outputs) and the summary, batch.json
    #[arg(long, help_heading = "Output")]
    pub out: PathBuf,
    /// One worker per Vulkan device: all (every GPU) or indices as `devices` lists them (0,2)
    #[arg(long, help_heading = "Workers")]
    pub devices: Option<String>,
    /// Workers sharing the machine (CPU backend, or one device)
    #[arg(long, default_value_t = 1, help_heading = "Workers")]
    pub workers: usize,
    /// Only every N-th take from I (I/N); default: from SLURM_ARRAY_TASK_ID (of --shards, else
    /// of the array's size) or JOB_COMPLETION_INDEX (of --shards), where set
    #[arg(long, help_heading = "Workers")]
    pub shard: Option<Shard>,
    /// How many shards the batch is split into, for a scheduler's task index: the Slurm array's
    /// whole size (needed when a task is submitted again on its own), or a Kubernetes indexed
    /// job's completions
    #[arg(long, help_heading = "Workers")]
    pub shards: Option<usize>,
    /// Also write each take's overlays
    #[arg(long, help_heading = "Output")]
    pub overlays: bool,
    /// Also write each take's viewer (TAKE/view.html) and an index page of the takes, with their
    /// verdicts and figures, linking them (index.html)
    #[arg(long, help_heading = "Output")]
    pub view: bool,
    #[command(flatten)]
    pub pictures: super::view::PictureArgs,
    /// Marker names and order of each take's joints.trc and joints.c3d: native, halpe26, body25 or coco17
    #[arg(long, default_value = "native", help_heading = "Output")]
    pub markers: vk_posetrack::export::MarkerSet,
    /// Exit with status 3 (after every take ran and the summary is written) where a take's model
    /// IoU, the mean over its cameras, is under this (0 to 1); failed takes exit 1 before that
    #[arg(long, value_name = "IOU", value_parser = super::unit_interval, help_heading = "Output")]
    pub min_iou: Option<f64>,
    #[command(flatten)]
    pub smooth: super::filter_args::FilterArgs,
    #[command(flatten)]
    pub engine: super::track::EngineArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
    #[command(flatten)]
    pub capture_args: super::capture_args::CaptureArgs,
    #[command(flatten)]
    pub detect: super::capture_args::DetectArgs,
}

/// The device indices `--devices` names: every usable GPU for `all`.
fn device_list(s: &str) -> anyhow::Result<Vec<usize>> {
    if s == "all" {
        let d = vk_posetrack::vulkan::list_devices()?;
        return Ok(d.iter().filter(|d| d.unsuitable.is_none() && d.kind != "CPU").map(|d| d.index).collect());
    }
    s.split(',').map(|i| i.trim().parse().map_err(|_| anyhow::anyhow!("--devices `{s}`: all, or indices such as 0,2"))).collect()
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let base = TakeOptions {
        load: a.capture_args.options(None),
        cfg: a.pso.config()?,
        levels: a.pso.levels(),
        overlays: a.overlays,
        view: a.view.then(|| a.pictures.options()),
        markers: a.markers,
        backend: a.engine.spec(super::track::BackendKind::Auto),
        detector: a.detect.detector,
        person: a.detect.person(),
        filter: a.smooth.filter(Default::default()),
        ..TakeOptions::default()
    };
    let takes = batch::load_manifest(&a.manifest, &base)?;
    let shard = match a.shard {
        Some(s) => Some(s),
        None => Shard::from_env(|k| std::env::var(k).ok(), a.shards)?,
    };
    let devices = a.devices.as_deref().map(device_list).transpose()?;
    let workers = batch::worker_backends(&base.backend, devices.as_deref(), a.workers)?;
    if let Some(s) = shard {
        eprintln!("shard {} of {}: every {}-th take from take {}", s.index, s.count, s.count, s.index);
    }
    let lines = |take: &str, line: &str| eprintln!("[{take}] {}", super::flags_in(line));
    let outcomes = batch::run_batch(&takes, &a.out, &workers, shard, &lines, &|o| match &o.error {
        Some(e) => eprintln!("[{}] failed: {}", o.take, super::flags_in(e)),
        None => eprintln!("[{}] {}: {} frames", o.take, o.status, o.frames),
    })?;
    print!("{}", batch::table(&outcomes));
    let path = batch::write_summary(&a.out, shard, &outcomes)?;
    if a.view {
        eprintln!("wrote {}", batch::write_index(&a.out, shard, &outcomes)?.display());
    }
    let failed = outcomes.iter().filter(|o| o.error.is_some()).count();
    anyhow::ensure!(failed == 0, "{failed} of {} takes failed (above; summary in {})", outcomes.len(), path.display());
    let Some(min) = a.min_iou else { return Ok(()) };
    let low: Vec<String> =
        outcomes.iter().filter(|o| o.iou.is_some_and(|x| x < min)).map(|o| format!("{} ({:.2})", o.take, o.iou.unwrap_or(0.0))).collect();
    if !low.is_empty() {
        return Err(super::BelowMinIou(format!(
            "{} of {} takes have a model IoU under --min-iou {min}: {} (summary in {})",
            low.len(),
            outcomes.len(),
            low.join(", "),
            path.display()
        ))
        .into());
    }
    Ok(())
}
