use std::path::PathBuf;
use vk_posetrack::fit::body::{fit_body, BodyFitOptions};

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The capture whose subject to measure
    pub capture: PathBuf,
    /// Where to write the fitted body file (track reads it with --body, or as CAPTURE/body.toml)
    #[arg(long)]
    pub out: PathBuf,
    /// Frames to fit on [default: the first]
    #[arg(long, value_parser = super::parse_range)]
    pub frames: Option<std::ops::Range<usize>>,
    /// Body file to scale (default: the adult default)
    #[arg(long)]
    pub body: Option<PathBuf>,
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
    #[command(flatten)]
    pub engine: super::track::EngineArgs,
    #[command(flatten)]
    pub capture_args: super::capture_args::CaptureArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
    #[command(flatten)]
    pub detect: super::capture_args::DetectArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let defaults = BodyFitOptions::default();
    let frames = a.frames.clone().or(defaults.load.frames.clone());
    let opts = BodyFitOptions {
        load: a.capture_args.options(frames),
        base: a.body.clone(),
        limbs: a.limbs,
        girths: a.girths,
        keypoints: a.keypoints.clone(),
        detector: a.detect.detector,
        person: a.detect.person(),
        cfg: a.pso.config()?,
        levels: a.pso.levels(),
        backend: a.engine.spec(super::track::BackendKind::Auto),
        force: a.force,
    };
    let fit = fit_body(&a.capture, &a.out, &opts, &mut |line| eprintln!("{}", super::flags_in(line)))?;
    for s in &fit.heights {
        println!("height {:.2} m: IoU {:.4}", s.height, s.iou);
    }
    if let Some((table, legs, arms)) = &fit.limbs {
        for s in table {
            println!("{} x {:.2}: IoU {:.4}", s.group, s.scale, s.iou);
        }
        println!("legs x {legs:.2}, arms x {arms:.2} of the fitted height's body");
    }
    if let Some((table, girths)) = &fit.girths {
        for s in table {
            println!("{} x {:.2}: IoU {:.4}", s.group, s.scale, s.iou);
        }
        println!("girths x {girths:.2} of the fitted body");
    }
    println!("fitted height {:.2} m -> {}", fit.dims.height(), a.out.display());
    if let Some(w) = fit.warning {
        eprintln!("warning: {}", super::flags_in(&w));
    }
    Ok(())
}
