use std::path::PathBuf;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// Folder for the capture (OUT/capture) and the run (OUT/run); must not exist
    #[arg(long, default_value = "demo")]
    pub out: PathBuf,
    #[command(flatten)]
    pub rig: super::synth::RigArgs,
    /// Frames of the built-in walk at 25 fps
    #[arg(long, value_parser = super::parse_range, default_value = "0..10")]
    pub frames: std::ops::Range<usize>,
    #[command(flatten)]
    pub engine: super::track::EngineArgs,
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
        rig: a.rig,
        fps: 25.0,
        frames: Some(a.frames.clone()),
        noise: 0.2,
        body: None,
        levels: None,
        seed: a.pso.seed,
        images: false,
    };
    super::synth::run(synth)?;
    let run = a.out.join("run");
    let mut engine = a.engine.clone();
    engine.backend.get_or_insert(super::track::BackendKind::Auto);
    super::track::track(&capture, &run, &a.pso, &engine, Default::default())?;
    let (e, _) = super::eval::evaluate_paths(&[run], &capture)?;
    print!("{}", vk_posetrack::eval::report(&e, true));
    Ok(())
}
