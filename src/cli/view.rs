use std::path::PathBuf;
use vk_posetrack::take::view::view_run;
use vk_posetrack::view::ViewOptions;

/// How the camera pictures go into a viewer page (`view`, and `track --view`, `batch --view`).
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Viewer")]
pub struct PictureArgs {
    /// The longer side the camera pictures are shrunk to in the page (pixels; never enlarged)
    #[arg(long, default_value_t = ViewOptions::default().picture_size)]
    pub picture_size: u32,
    /// JPEG quality of the pictures (1 to 100)
    #[arg(long, default_value_t = ViewOptions::default().quality)]
    pub picture_quality: u8,
    /// A picture every N frames (default: every frame, or fewer where the pictures would pass
    /// --picture-budget)
    #[arg(long, value_name = "N")]
    pub picture_every: Option<usize>,
    /// Megabytes the pictures may take in the page, which the default spacing stays under
    #[arg(long, value_name = "MB", default_value_t = ViewOptions::default().budget_mb)]
    pub picture_budget: f64,
}

impl PictureArgs {
    pub fn options(&self) -> ViewOptions {
        ViewOptions {
            picture_size: self.picture_size,
            quality: self.picture_quality,
            every: self.picture_every,
            budget_mb: self.picture_budget,
        }
    }
}

#[derive(clap::Args, Clone)]
pub struct Args {
    /// A run: its folder (holding poses.json) or the poses.json itself
    pub run: PathBuf,
    /// The capture the run tracked, for its pictures, silhouettes and ground truth (without it
    /// the page shows the skeleton alone; the folder poses.json names is said, not read)
    #[arg(long)]
    pub capture: Option<PathBuf>,
    /// The page to write: one HTML file holding everything it shows (open it in any browser,
    /// offline)
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing page at --out
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub pictures: PictureArgs,
    #[command(flatten)]
    pub capture_args: super::capture_args::CaptureArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let v = view_run(&a.run, a.capture.as_deref(), &a.capture_args.options(None), &a.out, &a.pictures.options(), a.force)?;
    if a.capture.is_none() {
        eprintln!(
            "no capture given: the page shows the skeleton alone (poses.json names `{}`; --capture CAP adds its pictures)",
            v.recorded_capture
        );
    }
    let p = &v.page;
    let mb = |b: f64| b / 1e6;
    match &p.no_pictures {
        Some(why) => eprintln!("no camera pictures: {why}"),
        None => eprintln!(
            "pictures: {} frames (every {}), {:.1} MB in the page, {:.0} MB per minute of take at this spacing",
            p.picture_frames,
            p.every,
            mb(p.picture_bytes as f64),
            mb(p.bytes_per_minute)
        ),
    }
    if let Some(why) = &p.no_surface {
        eprintln!("{why}");
    }
    println!("wrote {} ({:.1} MB)", v.out.display(), mb(p.html.len() as f64));
    Ok(())
}
