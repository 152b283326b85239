use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// Folder for the capture (OUT/capture) and the run (OUT/run); must not exist
    #[arg(long, default_value = "demo")]
    pub out: PathBuf,
    #[arg(long, default_value_t = 10)]
    pub cameras: usize,
    #[arg(long, default_value_t = 720)]
    pub width: u32,
    #[arg(long, default_value_t = 576)]
    pub height: u32,
    /// Frames of the built-in walk at 25 fps
    #[arg(long, value_parser = super::parse_range, default_value = "0..10")]
    pub frames: std::ops::Range<usize>,
    #[command(flatten)]
    pub pso: super::track::PsoArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if a.out.exists() {
        anyhow::bail!("{}: already exists; choose another --out", a.out.display());
    }
    let capture = a.out.join("capture");
    let synth = super::synth::Args {
        motion: "builtin".into(),
        out: capture.clone(),
        cameras: a.cameras,
        width: a.width,
        height: a.height,
        fps: 25.0,
        frames: Some(a.frames.clone()),
        noise: 0.2,
        body: None,
        levels: None,
        seed: a.pso.seed,
    };
    super::synth::run(synth)?;
    let run = a.out.join("run");
    super::track::track(&capture, &run, &a.pso, None, None, false)?;
    let (e, _) = super::eval::evaluate_paths(&[run], &capture)?;
    print!("{}", vk_posetrack::eval::report(&e, true));
    Ok(())
}
