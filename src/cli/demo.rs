use std::path::PathBuf;
use vk_posetrack::capture::{LoadOptions, Source};

#[derive(clap::Args, Clone)]
pub struct Args {
    /// Folder for the capture (OUT/capture), the run (OUT/run, with overlays) and the plots (OUT/plots); must not exist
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
    pub pso: super::pso_args::PsoArgs,
    /// Track the rendered masks instead of segmenting the camera images
    #[arg(long)]
    pub masks: bool,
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
        seed: a.pso.seed(),
        images: true,
        keypoints: Default::default(),
    };
    super::synth::run(synth)?;
    let run = a.out.join("run");
    let mut engine = a.engine.clone();
    engine.backend.get_or_insert(super::track::BackendKind::Auto);
    let source = if a.masks { Source::Masks } else { Source::Images };
    let opts =
        vk_posetrack::take::TakeOptions { load: LoadOptions { source, ..LoadOptions::default() }, overlays: true, ..Default::default() };
    super::track::track(&capture, &run, &a.pso, &engine, opts)?;
    let (e, _) = vk_posetrack::eval::evaluate_paths(std::slice::from_ref(&run), &capture)?;
    print!("{}", vk_posetrack::eval::report(&e, true));
    let plots = vk_posetrack::plot::write_plots(&e, &a.out.join("plots"), false)?;
    println!(
        "pictures: {} (model and skeleton over each camera image), {}",
        run.join("overlays").display(),
        plots.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    Ok(())
}
