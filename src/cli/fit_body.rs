use std::path::PathBuf;
use vk_posetrack::body::BodyModel;
use vk_posetrack::capture::LoadOptions;

/// The loading's lines for the user, on stderr.
struct Lines;

impl vk_posetrack::take::Events for Lines {
    fn message(&mut self, line: &str) {
        eprintln!("{}", super::flags_in(line));
    }
}

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The capture whose subject to measure
    pub capture: PathBuf,
    /// Where to write the fitted body file (track reads it with --body, or as CAPTURE/body.toml)
    #[arg(long)]
    pub out: PathBuf,
    /// Frames to fit on
    #[arg(long, value_parser = super::parse_range, default_value = "0..1")]
    pub frames: std::ops::Range<usize>,
    /// Body file to scale (default: the adult default)
    #[arg(long)]
    pub body: Option<PathBuf>,
    #[command(flatten)]
    pub engine: super::track::EngineArgs,
    #[command(flatten)]
    pub capture_args: super::capture_args::CaptureArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
    /// Then fit the legs' and the arms' lengths too (each scaled 0.88 to 1.12 in 4 % steps)
    #[arg(long)]
    pub limbs: bool,
    /// Then fit the build too: the trunk's widths and the limbs' radii scaled together, 0.76 to
    /// 1.12 in 6 % steps
    #[arg(long)]
    pub girths: bool,
    /// A folder of 2-D keypoints (as track's --keypoints): their person is left out of a
    /// background learnt from the recording, and they are in the fitness of the fitting runs
    #[arg(long)]
    pub keypoints: Option<PathBuf>,
    /// Replace an existing --out
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    anyhow::ensure!(a.force || !a.out.exists(), "{}: already exists (pass --force to replace it)", a.out.display());
    let cfg = a.pso.config()?;
    let load = LoadOptions { person: a.keypoints.clone(), ..a.capture_args.options(Some(a.frames.clone())) };
    let (capture, _) = vk_posetrack::take::load_with_keypoints(&a.capture, &load, a.keypoints.as_deref(), &mut Lines)?;
    let base = match &a.body {
        Some(b) => vk_posetrack::body::BodyDims::load(b)?,
        None => vk_posetrack::body::BodyDims::default(),
    };
    let cams = capture.cameras.clone();
    let engine = a.engine.clone();
    let make = |m: &BodyModel| {
        engine.backend(super::track::BackendKind::Auto, m, &cams, cfg).map_err(|e| vk_posetrack::Error::Usage(format!("{e:#}")))
    };
    let (mut dims, table) = vk_posetrack::fit::fit_height(&capture, base, a.pso.levels(), cfg, make)?;
    for s in &table {
        println!("height {:.2} m: IoU {:.4}", s.height, s.iou);
    }
    if a.limbs {
        let (limbs, table) = vk_posetrack::fit::fit_scales(&capture, dims, &vk_posetrack::fit::LIMBS, a.pso.levels(), cfg, make)?;
        for s in &table {
            println!("{} x {:.2}: IoU {:.4}", s.group, s.scale, s.iou);
        }
        println!("legs x {:.2}, arms x {:.2} of the fitted height's body", limbs.thigh / dims.thigh, limbs.forearm / dims.forearm);
        dims = limbs;
    }
    if a.girths {
        let (girths, table) = vk_posetrack::fit::fit_scales(&capture, dims, &vk_posetrack::fit::GIRTHS, a.pso.levels(), cfg, make)?;
        for s in &table {
            println!("{} x {:.2}: IoU {:.4}", s.group, s.scale, s.iou);
        }
        println!("girths x {:.2} of the fitted body", girths.thigh_radius / dims.thigh_radius);
        dims = girths;
    }
    vk_posetrack::error::write_atomic(&a.out, dims.to_toml_string().as_bytes())?;
    println!("fitted height {:.2} m -> {}", dims.height(), a.out.display());
    if let Some(w) = vk_posetrack::fit::height_warning(dims.height()) {
        eprintln!("warning: {}", super::flags_in(&w));
    }
    Ok(())
}
