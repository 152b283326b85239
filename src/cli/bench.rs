use std::path::PathBuf;
use vk_posetrack::body::BodyModel;
use vk_posetrack::capture::Capture;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The capture to measure on (its first frames)
    pub capture: PathBuf,
    /// Backends to measure, in one run (cpu, vulkan)
    #[arg(long, value_delimiter = ',', default_value = "cpu,vulkan")]
    pub backends: Vec<super::track::BackendKind>,
    /// Batch sizes (iterations per submission) whose wall time per iteration is measured (0: none)
    #[arg(long, value_delimiter = ',', default_value = "1,4,8,16,32")]
    pub batches: Vec<u32>,
    /// Invocations per raster workgroup (a power of two; default: the device's, as `track` uses)
    #[arg(long)]
    pub raster_wg: Option<u32>,
    /// Run raster_project before raster even where raster could project its own vertices (to
    /// measure the two ways)
    #[arg(long)]
    pub separate_project: bool,
    /// At most this many shared-memory words per raster band (default: what shared memory holds)
    #[arg(long)]
    pub band_words: Option<u32>,
    /// raster fills every face, not only those queued as able to draw (to measure the default's queue against)
    #[arg(long)]
    pub no_front_queue: bool,
    /// Frames tracked for the per-frame time (0: skip)
    #[arg(long, default_value_t = 2)]
    pub track_frames: usize,
    /// Repetitions per timed stage (the median is reported)
    #[arg(long, default_value_t = 20)]
    pub reps: usize,
    /// Also compare subdivision levels 0..3 against level 4
    #[arg(long)]
    pub levels_table: bool,
    /// Print JSON instead of tables
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub capture_args: super::capture_args::CaptureArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
    #[command(flatten)]
    pub device: super::track::DeviceArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    use super::track::BackendKind;
    let cfg = a.pso.config()?;
    let capture = Capture::load_with(&a.capture, &a.capture_args.options(None))?;
    let opts = a.device.context_options();
    let on_device = a.backends.contains(&BackendKind::Vulkan).then_some(&opts);
    let seg = vk_posetrack::bench::bench_segment(&capture, &a.capture_args.seg.config(), a.reps, on_device)?;
    let dims = super::track::body_for(&a.capture, None)?;
    let model = BodyModel::new(dims, a.pso.levels());
    let cpu = if a.backends.contains(&BackendKind::Cpu) {
        Some(vk_posetrack::bench::bench_cpu(&capture, &model, cfg, a.reps, a.track_frames)?)
    } else {
        None
    };
    let gpu = if a.backends.contains(&BackendKind::Vulkan) {
        Some(vk_posetrack::bench::bench_vulkan(
            &capture,
            &model,
            cfg,
            &opts,
            a.device.batch,
            &a.batches,
            a.raster(),
            a.reps,
            a.track_frames,
        )?)
    } else {
        None
    };
    let pose = capture.ground_truth.as_ref().map(|g| g.frames[0].pose);
    let levels = match (a.levels_table, pose) {
        (true, Some(p)) => vk_posetrack::bench::bench_levels(&capture, &p, dims, a.reps.min(5)),
        (true, None) => anyhow::bail!("--levels-table needs a capture with ground_truth.json"),
        _ => Vec::new(),
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "commit": vk_posetrack::COMMIT, "cpu": cpu, "vulkan": gpu, "levels": levels, "segment": seg })
            )?
        );
    } else {
        println!("vk-posetrack {}", vk_posetrack::COMMIT);
        if let Some(c) = &cpu {
            print!("{}", vk_posetrack::bench::report(c, &levels));
        }
        if let Some(g) = &gpu {
            print!("{}", vk_posetrack::bench::report_vulkan(g));
        }
        if let Some(s) = &seg {
            print!("{}", vk_posetrack::bench::report_segment(s));
        }
        if let (Some(c), Some(g)) = (&cpu, &gpu) {
            println!("vulkan / cpu, pose-view evaluations per second: {:.2}", g.pose_views_per_s / c.pose_views_per_s);
        }
    }
    if let (Some(c), Some(g)) = (&cpu, &gpu) {
        // Only the engine as `track` runs it: `--backend auto` takes lavapipe on this record.
        if a.raster().is_default() {
            match vk_posetrack::bench::record_speed(c, g) {
                None => {}
                Some(Ok(r)) => {
                    let faster = if r.vulkan_is_faster { "Vulkan" } else { "the CPU backend" };
                    eprintln!("recorded for --backend auto: {faster} is the faster here ({})", r.path.display());
                }
                Some(Err(e)) => eprintln!("warning: the speed record for --backend auto was not written: {e}"),
            }
        }
    }
    Ok(())
}

impl Args {
    fn raster(&self) -> vk_posetrack::bench::RasterSettings {
        vk_posetrack::bench::RasterSettings {
            wg: self.raster_wg,
            projects: !self.separate_project,
            band_words: self.band_words,
            front_queue: !self.no_front_queue,
        }
    }
}
