use std::path::PathBuf;
use vk_posetrack::batch::{self, Shard};
use vk_posetrack::take::TakeOptions;

#[derive(clap::Args)]
pub struct Args {
    /// The manifest: TOML, one [[take]] table per take (name, capture, and track's options by
    /// their long names: cameras, units, frames, body, fps, offsets, particles, seed, keypoints,
    /// refine-cameras)
    pub manifest: PathBuf,
    /// The batch folder: one folder per take (track's outputs) and the summary, batch.json
    #[arg(long)]
    pub out: PathBuf,
    /// One worker per Vulkan device: all (every GPU) or indices as `devices` lists them (0,2)
    #[arg(long)]
    pub devices: Option<String>,
    /// Workers sharing the machine (CPU backend, or one device)
    #[arg(long, default_value_t = 1)]
    pub workers: usize,
    /// Only every N-th take from I (I/N); default: from SLURM_ARRAY_TASK_ID (of --shards, else
    /// of the array's size) or JOB_COMPLETION_INDEX (of --shards), where set
    #[arg(long)]
    pub shard: Option<Shard>,
    /// How many shards the batch is split into, for a scheduler's task index: the Slurm array's
    /// whole size (needed when a task is submitted again on its own), or a Kubernetes indexed
    /// job's completions
    #[arg(long)]
    pub shards: Option<usize>,
    /// Also write each take's overlays
    #[arg(long)]
    pub overlays: bool,
    /// Marker names and order of each take's joints.trc and joints.c3d: native, halpe26, body25 or coco17
    #[arg(long, default_value = "native")]
    pub markers: vk_posetrack::export::MarkerSet,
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
    let failed = outcomes.iter().filter(|o| o.error.is_some()).count();
    anyhow::ensure!(failed == 0, "{failed} of {} takes failed (above; summary in {})", outcomes.len(), path.display());
    Ok(())
}
