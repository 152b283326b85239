use anyhow::Context;
use std::path::{Path, PathBuf};
use vk_posetrack::backend::{Backend, Choice};
use vk_posetrack::body::{BodyDims, BodyModel};
use vk_posetrack::camera::Camera;
use vk_posetrack::capture::Capture;
use vk_posetrack::cpu::CpuBackend;
use vk_posetrack::pso::PsoConfig;
use vk_posetrack::track::{TrackResult, Tracker};
use vk_posetrack::vulkan::ContextOptions;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// Every PSO iteration on a Vulkan device (a GPU, or Mesa's lavapipe on the CPU)
    Vulkan,
    /// The sequential reference (particles evaluated in parallel)
    Cpu,
    /// Vulkan on a GPU; the CPU backend where the only Vulkan device is a CPU (lavapipe is slower
    /// than the CPU backend) or there is none
    Auto,
}

/// Which backend and device run the PSO.
#[derive(clap::Args, Clone)]
pub struct EngineArgs {
    /// vulkan, cpu or auto [default: auto: Vulkan on a GPU, else the CPU backend; bench: both]
    #[arg(long, value_enum)]
    pub backend: Option<BackendKind>,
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
}

impl EngineArgs {
    pub fn context_options(&self) -> ContextOptions {
        let env = std::env::var("VK_POSETRACK_VALIDATION").is_ok_and(|v| v == "1");
        ContextOptions { device: self.device.clone(), validation: self.validation || env }
    }

    /// The chosen backend for `model` and `cameras` (`default` where `--backend` is not given);
    /// which it is, and why, is printed on stderr first.
    pub fn backend(&self, default: BackendKind, model: &BodyModel, cameras: &[Camera], cfg: PsoConfig) -> anyhow::Result<Box<dyn Backend>> {
        let choice = match self.backend.unwrap_or(default) {
            BackendKind::Vulkan => Choice::Vulkan,
            BackendKind::Cpu => Choice::Cpu,
            BackendKind::Auto => Choice::Auto,
        };
        let opened = vk_posetrack::backend::open(choice, &self.context_options(), model, cameras, cfg, self.batch)?;
        eprintln!("{}", opened.why);
        Ok(opened.backend)
    }
}

/// Fails if the Vulkan validation layers reported anything during the run.
pub fn check_validation(backend: &dyn Backend) -> anyhow::Result<()> {
    let n = backend.validation_messages();
    anyhow::ensure!(n.is_empty(), "the Vulkan validation layers reported {} messages; the first: {}", n.len(), n[0]);
    Ok(())
}

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The capture folder (calibration.toml, silhouettes/)
    pub capture: PathBuf,
    /// Output folder for poses.json (created if missing)
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub engine: EngineArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
    /// Frame range to track, e.g. 0..10 (default: all)
    #[arg(long, value_parser = super::parse_range)]
    pub frames: Option<std::ops::Range<usize>>,
    /// Body file of the subject (default: the capture's body.toml if present, else the adult default)
    #[arg(long)]
    pub body: Option<PathBuf>,
    #[command(flatten)]
    pub capture_args: super::capture_args::CaptureArgs,
    /// Also write overlays/<camera>/<frame>.png: the model's silhouette and the skeleton over the
    /// camera image (or over the observed silhouette where the capture has no images), as the
    /// paper's Fig. 1
    #[arg(long)]
    pub overlays: bool,
    /// Frame rate written to the BVH and TRC (default: the capture's ground truth's, else its
    /// videos', else 25)
    #[arg(long)]
    pub fps: Option<f64>,
    /// Camera time offsets in frames: auto (found from the silhouettes), none, or CAMERA=FRAMES,...
    /// (the frame of that camera that shows the first camera's frame 0; others 0) [default: auto
    /// for captures from videos, none otherwise]
    #[arg(long)]
    pub offsets: Option<vk_posetrack::offsets::OffsetChoice>,
    /// Replace an existing poses.json (and motion.bvh, joints.csv, joints.trc) in --out
    #[arg(long)]
    pub force: bool,
}

/// The body of a capture: `--body`, else the capture's own body.toml, else the default.
pub fn body_for(capture: &Path, body: Option<&Path>) -> anyhow::Result<BodyDims> {
    let own = capture.join("body.toml");
    Ok(match body {
        Some(b) => BodyDims::load(b)?,
        None if own.is_file() => BodyDims::load(&own)?,
        None => BodyDims::default(),
    })
}

/// Tracks `capture` and writes `out/poses.json`; returns the result.
/// What `track` does besides the PSO: which frames, the body, the frame rate of the exports,
/// and whether existing outputs may be replaced.
#[derive(Default)]
pub struct RunOptions<'a> {
    pub load: vk_posetrack::capture::LoadOptions,
    pub fps: Option<f64>,
    pub body: Option<&'a Path>,
    pub force: bool,
    pub overlays: bool,
    pub offsets: vk_posetrack::offsets::OffsetChoice,
}

pub fn track(
    capture_dir: &Path,
    out: &Path,
    pso: &super::pso_args::PsoArgs,
    engine: &EngineArgs,
    opts: RunOptions,
) -> anyhow::Result<TrackResult> {
    let RunOptions { load, fps, body, force, overlays, offsets } = opts;
    if let Some(f) = fps {
        anyhow::ensure!(f.is_finite() && f > 0.0, "--fps {f}: must be a positive number");
    }
    let poses_path = out.join("poses.json");
    for name in std::iter::once("poses.json").chain(vk_posetrack::export::FILES) {
        let p = out.join(name);
        if p.exists() && !force {
            anyhow::bail!("{}: already exists (pass --force to replace it)", p.display());
        }
    }
    if overlays && out.join("overlays").exists() && !force {
        anyhow::bail!("{}: already exists (pass --force to replace it)", out.join("overlays").display());
    }
    let cfg = pso.config()?;
    // --out is checked (made, writable, not in use by another run) before any work.
    let outdir = vk_posetrack::outdir::OutDir::open(out)?;
    let mut capture = Capture::load_with(capture_dir, &load)?;
    if let Some(found) = vk_posetrack::offsets::resolve(&capture, &offsets)? {
        let list: Vec<String> = found
            .iter()
            .map(|o| match (o.error_px, o.margin_px) {
                (Some(e), Some(m)) if !o.decided => format!("{} +0 (cannot tell: {e:.1} px, next best {m:+.1} px)", o.camera),
                (Some(e), Some(m)) => format!("{} {:+} ({e:.1} px, next best {m:+.1} px)", o.camera, o.offset),
                (Some(e), None) => format!("{} {:+} ({e:.1} px)", o.camera, o.offset),
                _ => format!("{} {:+}", o.camera, o.offset),
            })
            .collect();
        eprintln!("time offsets in frames (against {}): {}", capture.cameras[0].name, list.join(", "));
        capture = vk_posetrack::offsets::apply(&capture, &found)?;
    }
    for w in vk_posetrack::capture::calibration_warnings(&capture.cameras) {
        eprintln!("warning: {}: {w}", capture_dir.join("calibration.toml").display());
    }
    for w in vk_posetrack::capture::silhouette_warnings(&capture) {
        eprintln!("warning: {}: {w}", capture_dir.display());
    }
    let dims = body_for(capture_dir, body)?;
    let model = BodyModel::new(dims, pso.levels());
    let mut backend = engine.backend(BackendKind::Auto, &model, &capture.cameras, cfg)?;
    let mut tracker = Tracker { backend: backend.as_mut(), skeleton: model.skeleton.clone(), cfg, levels: pso.levels() };
    let bar = super::bar(capture.num_frames(), "track");
    let result = tracker.track(&capture, |done, _, r| {
        bar.set_position(done as u64);
        bar.set_message(format!("fitness {:.3}, {} it, {:.2} s", r.fitness, r.iterations, r.seconds));
    })?;
    bar.finish_and_clear();
    check_validation(backend.as_ref())?;
    let mut result = result;
    if let Some(fps) = fps {
        result.fps = fps;
    }
    vk_posetrack::error::write_atomic(&poses_path, &serde_json::to_vec_pretty(&result)?)?;
    vk_posetrack::export::write_all(&result, out)?;
    if overlays {
        write_overlays(&capture, &model, cfg, &result, &out.join("overlays"))?;
    }
    outdir.finish();
    let secs: f64 = result.frames.iter().map(|f| f.seconds).sum();
    println!(
        "tracked {} frames of {} on {}: {:.2} s/frame, {:.0} iterations/frame -> {} (and motion.bvh, joints.csv, joints.trc)",
        result.frames.len(),
        capture_dir.display(),
        result.backend,
        secs / result.frames.len() as f64,
        result.frames.iter().map(|f| f.iterations as f64).sum::<f64>() / result.frames.len() as f64,
        poses_path.display()
    );
    Ok(result)
}

/// overlays/<camera>/<frame>.png for every tracked frame (the model rendered on the CPU), over the
/// camera images where the capture has them.
fn write_overlays(capture: &Capture, model: &BodyModel, cfg: PsoConfig, r: &TrackResult, dir: &Path) -> anyhow::Result<()> {
    let cpu = CpuBackend::new(model.clone(), &capture.cameras, cfg);
    for (f, fr) in r.frames.iter().enumerate() {
        let masks = cpu.render(&fr.pose);
        let joints: Vec<glam::Vec3> = fr.joints.iter().map(|j| glam::Vec3::from_array(*j)).collect();
        for (v, (cam, obs)) in capture.cameras.iter().zip(&capture.silhouettes[f]).enumerate() {
            let cdir = dir.join(&cam.name);
            std::fs::create_dir_all(&cdir).with_context(|| format!("{}: cannot create", cdir.display()))?;
            let picture = match &capture.images {
                Some(paths) => Some(vk_posetrack::segment::load_rgb(&paths[f][v])?),
                None => None,
            };
            let img = vk_posetrack::overlay::overlay(cam, obs, &masks[v], &joints, picture.as_ref());
            vk_posetrack::error::write_atomic(&cdir.join(format!("{}.png", fr.frame)), &vk_posetrack::overlay::png_bytes(&img))?;
        }
    }
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let opts = RunOptions {
        load: a.capture_args.options(a.frames),
        fps: a.fps,
        body: a.body.as_deref(),
        force: a.force,
        overlays: a.overlays,
        offsets: a.offsets.clone().unwrap_or_default(),
    };
    track(&a.capture, &a.out, &a.pso, &a.engine, opts).map(|_| ())
}
