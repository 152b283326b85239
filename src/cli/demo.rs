use std::path::PathBuf;
use vk_posetrack::capture::Source;
use vk_posetrack::demo::DemoOptions;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// Folder for the capture (OUT/capture), the run (OUT/run, with overlays) and the plots (OUT/plots); must not exist
    #[arg(long, default_value = "demo")]
    pub out: PathBuf,
    /// Frames of the built-in walk at 25 fps [default: the library's `demo::FRAMES`, 0..10]
    #[arg(long, value_parser = super::parse_range)]
    pub frames: Option<std::ops::Range<usize>>,
    /// Track the rendered masks instead of segmenting the camera images
    #[arg(long)]
    pub masks: bool,
    #[command(flatten)]
    pub rig: super::synth::RigArgs,
    #[command(flatten)]
    pub engine: super::track::EngineArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mut opts = DemoOptions::default();
    let s = &mut opts.synth;
    (s.cameras, s.width, s.height, s.seed) = (a.rig.cameras, a.rig.width, a.rig.height, a.pso.seed());
    s.frames = a.frames.or(s.frames.take());
    if a.masks {
        opts.take.load.source = Source::Masks;
    }
    (opts.take.cfg, opts.take.levels) = (a.pso.config()?, a.pso.levels());
    opts.take.backend = a.engine.spec(super::track::BackendKind::Auto);
    let demo = vk_posetrack::demo::run(&a.out, &opts, &mut super::track::Terminal::new("track"))?;
    let s = &opts.synth;
    println!("wrote {} ({} frames, {} cameras, {}x{})", demo.capture.display(), demo.frames, s.cameras, s.width, s.height);
    if demo.clamped > 0 {
        println!("note: {} DOF values of the clip (all frames) lay outside the anatomical bounds and were clamped", demo.clamped);
    }
    super::track::print_summary(&demo.capture, &demo.run, &demo.take);
    print!("{}", vk_posetrack::eval::report(&demo.evaluation, true));
    println!(
        "pictures: {} (model and skeleton over each camera image), {}",
        demo.run.join("overlays").display(),
        demo.plots.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    println!("viewer: {} (open it in a browser)", demo.run.join(vk_posetrack::take::view::VIEW_PAGE).display());
    Ok(())
}
