pub use super::terminal::Terminal;
use std::path::{Path, PathBuf};
use vk_posetrack::backend::Backend;
use vk_posetrack::body::{BodyDims, BodyModel};
use vk_posetrack::camera::Camera;
use vk_posetrack::pso::PsoConfig;
use vk_posetrack::select::BackendSpec;
use vk_posetrack::select::Choice;
use vk_posetrack::take::{TakeOptions, TakeReport};
use vk_posetrack::vulkan::ContextOptions;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// Every PSO iteration on a Vulkan device (a GPU, or Mesa's lavapipe on the CPU)
    Vulkan,
    /// The sequential reference (particles evaluated in parallel)
    Cpu,
    /// Vulkan on a GPU; where the only Vulkan device is a CPU (lavapipe), the one of the two that
    /// `bench` last measured faster on this machine (the CPU backend until it has); the CPU
    /// backend where there is none
    Auto,
}

/// Which backend and device run the PSO.
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Engine")]
pub struct EngineArgs {
    /// vulkan, cpu or auto [default: auto: Vulkan on a GPU, else the faster that `bench` measured
    /// (the CPU backend until it has); bench: both]
    #[arg(long, value_enum)]
    pub backend: Option<BackendKind>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// The Vulkan device and how it is driven (`track`'s and `bench`'s).
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Engine")]
pub struct DeviceArgs {
    /// Vulkan device: index or part of its name, as `vk-posetrack devices` lists them (default: the
    /// first discrete GPU, else any GPU, else lavapipe)
    #[arg(long)]
    pub device: Option<String>,
    /// PSO iterations recorded per GPU submission
    #[arg(long, default_value_t = vk_posetrack::vulkan::backend::DEFAULT_BATCH, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub batch: u32,
    /// Run the Khronos validation layers and fail if they report anything (also VK_POSETRACK_VALIDATION=1)
    #[arg(long)]
    pub validation: bool,
    /// Where pictures (images, videos) are segmented while tracking: cpu (ahead of the search,
    /// the default) or device (the Vulkan backend's; the silhouettes never leave it)
    #[arg(long)]
    pub segment_on: Option<vk_posetrack::segment::frame::SegmentOn>,
}

impl DeviceArgs {
    pub fn context_options(&self) -> ContextOptions {
        let env = std::env::var("VK_POSETRACK_VALIDATION").is_ok_and(|v| v == "1");
        ContextOptions { device: self.device.clone(), validation: self.validation || env }
    }
}

impl EngineArgs {
    /// The chosen backend for `model` and `cameras` (`default` where `--backend` is not given);
    /// which it is, and why, is printed on stderr first.
    pub fn backend(&self, default: BackendKind, model: &BodyModel, cameras: &[Camera], cfg: PsoConfig) -> anyhow::Result<Box<dyn Backend>> {
        let opened = self.spec(default).open(model, cameras, cfg)?;
        eprintln!("{}", super::flags_in(&opened.why));
        Ok(opened.backend)
    }

    /// The backend the flags ask for (`default` where `--backend` is not given), for the library.
    pub fn spec(&self, default: BackendKind) -> BackendSpec {
        BackendSpec {
            choice: self.choice(default),
            context: self.device.context_options(),
            batch: self.device.batch,
            segment_on: self.device.segment_on.unwrap_or_default(),
        }
    }

    fn choice(&self, default: BackendKind) -> Choice {
        match self.backend.unwrap_or(default) {
            BackendKind::Vulkan => Choice::Vulkan,
            BackendKind::Cpu => Choice::Cpu,
            BackendKind::Auto => Choice::Auto,
        }
    }
}

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The capture folder (calibration.toml, silhouettes/)
    pub capture: PathBuf,
    /// Output folder for poses.json (created if missing)
    #[arg(long, help_heading = "Output")]
    pub out: PathBuf,
    /// Frame range to track, e.g. 0..10 (default: all)
    #[arg(long, value_parser = super::parse_range, help_heading = "Capture")]
    pub frames: Option<std::ops::Range<usize>>,
    /// Body file of the subject (default: the capture's body.toml if present, else the adult
    /// default, its limbs, widths and trunk measured from the --keypoints where given)
    #[arg(long, help_heading = "Body")]
    pub body: Option<PathBuf>,
    /// Without a body file, measure the adult default's limbs, widths and trunk from the
    /// --keypoints (true or false)
    #[arg(long, default_value_t = TakeOptions::default().measure_body, action = clap::ArgAction::Set, help_heading = "Body")]
    pub measure_body: bool,
    /// Then fit the measured body's build and head to the silhouettes of the take's first
    /// frames, tracked once with it (true or false)
    #[arg(long, default_value_t = TakeOptions::default().fit_shape, action = clap::ArgAction::Set, help_heading = "Body")]
    pub fit_shape: bool,
    /// Also write overlays/<camera>/<frame>.png: the model's silhouette and the skeleton over the
    /// camera image (or over the observed silhouette where the capture has no images), as the
    /// paper's Fig. 1
    #[arg(long, help_heading = "Output")]
    pub overlays: bool,
    /// Also write view.html: the run's viewer, one HTML file that plays it among the cameras
    /// (`vk-posetrack view` writes one for a finished run)
    #[arg(long, help_heading = "Output")]
    pub view: bool,
    #[command(flatten)]
    pub pictures: super::view::PictureArgs,
    /// Frame rate written to the BVH and TRC (default: the capture's ground truth's, else its
    /// videos', else 25)
    #[arg(long, help_heading = "Output")]
    pub fps: Option<f64>,
    /// Camera time offsets in frames: auto (found from the silhouettes), none, or CAMERA=FRAMES,...
    /// (the frame of that camera that shows the first camera's frame 0; others 0) [default: auto
    /// for captures from videos, none otherwise]
    #[arg(long, help_heading = "Capture")]
    pub offsets: Option<vk_posetrack::offsets::OffsetChoice>,
    /// Replace an existing poses.json (and its exports) in --out, or start
    /// an interrupted run there again
    #[arg(long, help_heading = "Output")]
    pub force: bool,
    /// Marker names and order of joints.trc: native (our joints), halpe26, body25 or coco17 (Pose2Sim's
    /// OpenSim models)
    #[arg(long, default_value = "native", help_heading = "Output")]
    pub markers: vk_posetrack::export::MarkerSet,
    #[command(flatten)]
    pub smooth: super::filter_args::FilterArgs,
    /// Exit with status 3 (after writing the outputs) where the model's IoU with the
    /// silhouettes, the mean over the cameras, is under this (0 to 1): for scripts and batches
    /// to tell a failed fit from a good one
    #[arg(long, value_name = "IOU", value_parser = super::unit_interval, help_heading = "Output")]
    pub min_iou: Option<f64>,
    /// Go on with the interrupted run in --out from its last finished frame (same capture and
    /// settings); the poses are those of an uninterrupted run
    #[arg(long, help_heading = "Output")]
    pub resume: bool,
    /// Say only warnings and errors on stderr (no progress, no lines of what was found)
    #[arg(long, help_heading = "Output")]
    pub quiet: bool,
    /// Print the run's summary as JSON on stdout instead of its line: frames, backend, speed,
    /// verdict, each camera's fit, the files written
    #[arg(long, help_heading = "Output")]
    pub json: bool,
    /// A folder of 2-D keypoints, one subfolder per camera (<camera>/ or <camera>_json/) of
    /// OpenPose JSON per frame (people[].pose_keypoints_2d in BODY_25, COCO_17, HALPE_26, COCO_133
    /// or MediaPipe-33 order), as Pose2Sim, OpenPose and EasyMocap write them: added to the
    /// fitness with --keypoint-weight
    #[arg(long, help_heading = "Keypoints")]
    pub keypoints: Option<PathBuf>,
    /// Refine the cameras' poses from the --keypoints before tracking (a calibration good to a
    /// few pixels only); the refined cameras go to --out's calibration.refined.toml, the capture's
    /// calibration is left as it is
    #[arg(long, help_heading = "Keypoints")]
    pub refine_cameras: bool,
    /// What --refine-cameras brings the refined rig back onto: subject (the default: the rig
    /// shifted so that the subject stays where the calibrated cameras triangulate him) or cameras
    /// (only the similarity that best maps the cameras onto their calibration)
    #[arg(long, help_heading = "Keypoints")]
    pub lab_frame: Option<vk_posetrack::keypoints::refine::Anchor>,
    #[command(flatten)]
    pub detect: super::capture_args::DetectArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
    #[command(flatten)]
    pub capture_args: super::capture_args::CaptureArgs,
}

/// The body of a capture: `--body`, else the capture's own body.toml, else the default.
pub fn body_for(capture: &Path, body: Option<&Path>) -> anyhow::Result<BodyDims> {
    Ok(vk_posetrack::take::body_for(capture, body)?)
}

/// How a run reports: `quiet` says only warnings on stderr, `json` prints the summary as JSON.
#[derive(Clone, Copy, Default)]
pub struct Report {
    pub quiet: bool,
    pub json: bool,
}

/// Tracks `capture_dir` into `out` with the flags' settings (`opts.cfg` and the backend are set
/// from `pso` and `engine`) and prints the summary, as a line or as JSON.
pub fn track(
    capture_dir: &Path,
    out: &Path,
    pso: &super::pso_args::PsoArgs,
    engine: &EngineArgs,
    mut opts: TakeOptions,
    report_as: Report,
) -> anyhow::Result<TakeReport> {
    opts.cfg = pso.config()?;
    opts.levels = pso.levels();
    opts.backend = engine.spec(BackendKind::Auto);
    let report = vk_posetrack::take::track_take(capture_dir, out, &opts, &mut Terminal::with("track", report_as.quiet))?;
    if report_as.json {
        let summary = vk_posetrack::take::TakeSummary::of(capture_dir, out, &report);
        println!("{}", serde_json::to_string_pretty(&summary).expect("a summary serialises"));
    } else {
        print_summary(capture_dir, out, &report);
    }
    Ok(report)
}

/// The line that ends a take: frames, backend, time and iterations per frame, and the outputs.
pub fn print_summary(capture_dir: &Path, out: &Path, report: &TakeReport) {
    let r = &report.result;
    let secs: f64 = r.frames.iter().map(|f| f.seconds).sum();
    println!(
        "tracked {} frames of {} on {}: {:.2} s/frame, {:.0} iterations/frame -> {} (and {})",
        r.frames.len(),
        capture_dir.display(),
        r.backend,
        secs / r.frames.len().max(1) as f64,
        r.frames.iter().map(|f| f.iterations as f64).sum::<f64>() / r.frames.len().max(1) as f64,
        out.join("poses.json").display(),
        vk_posetrack::export::FILES.join(", ")
    );
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let opts = TakeOptions {
        load: a.capture_args.options(a.frames),
        fps: a.fps,
        body: a.body.clone(),
        force: a.force,
        resume: a.resume,
        markers: a.markers,
        overlays: a.overlays,
        view: a.view.then(|| a.pictures.options()),
        offsets: a.offsets.clone().unwrap_or_default(),
        keypoints: a.keypoints.clone(),
        refine_cameras: a.refine_cameras,
        lab_frame: a.lab_frame.unwrap_or_default(),
        detector: a.detect.detector,
        person: a.detect.person(),
        filter: a.smooth.filter(Default::default()),
        measure_body: a.measure_body,
        fit_shape: a.fit_shape,
        ..TakeOptions::default()
    };
    // A weight for keypoints that are not there would be silently ignored.
    let detector = vk_posetrack::detect::runs(&a.capture, &opts.load, opts.detector);
    anyhow::ensure!(
        a.pso.keypoint_weight.is_none() || a.keypoints.is_some() || detector,
        "--keypoint-weight needs --keypoints DIR (or pictures for the built-in detector)"
    );
    let report = track(&a.capture, &a.out, &a.pso, &a.engine, opts, Report { quiet: a.quiet, json: a.json })?;
    super::check_min_iou(&report.result, a.min_iou)
}
