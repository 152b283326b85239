use std::path::PathBuf;
use vk_posetrack::capture::LoadOptions;

#[derive(clap::Args, Clone)]
pub struct Args {
    /// The capture: a calibration, and images/<camera>/<frame>.(png|jpg) or
    /// videos/<camera>.(mp4|mov|avi|mkv), with background/<camera>/ plates or without (a background
    /// from the recording, see --background)
    pub capture: PathBuf,
    /// Folder for the masks, <camera>/<frame>.png [default: CAPTURE/silhouettes, which later runs
    /// then read instead of segmenting again]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Frame range, e.g. 0..10 (default: all)
    #[arg(long, value_parser = super::parse_range)]
    pub frames: Option<std::ops::Range<usize>>,
    /// A folder of 2-D keypoints (as track --keypoints takes): the person they show is left out of
    /// a background learnt from the recording, as track does with them [default: the built-in
    /// detector's, made in pose/ beside --out]
    #[arg(long)]
    pub keypoints: Option<PathBuf>,
    /// Replace the masks of an earlier `segment` (masks it did not write are never replaced)
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub cams: super::capture_args::CameraArgs,
    #[command(flatten)]
    pub seg: super::capture_args::SegmentArgs,
    #[command(flatten)]
    pub detect: super::capture_args::DetectArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.capture.join(vk_posetrack::capture::SILHOUETTES));
    let opts = LoadOptions {
        frames: a.frames.clone(),
        cameras: a.cams.cameras.clone(),
        units: a.cams.units,
        segment: a.seg.config(),
        person: a.keypoints.clone(),
        ..LoadOptions::default()
    };
    let person = a.detect.person();
    let detector = (a.detect.detector, &person);
    let s = vk_posetrack::take::segment::segment_take(&a.capture, &out, &opts, detector, a.force, &mut |l| eprintln!("{l}"))?;
    println!(
        "segmented {} frames x {} cameras in {:.2} s ({:.1} ms per image, loading included); foreground {:.1} % of the pixels on average -> {}",
        s.frames,
        s.cameras,
        s.seconds,
        s.seconds * 1000.0 / s.masks as f64,
        s.foreground * 100.0,
        out.display()
    );
    if let Some(g) = s.agreement {
        let cams: Vec<String> = g.per_camera.iter().map(|(c, v)| format!("{c} {v:.3}")).collect();
        println!("IoU with {}: mean {:.3}, worst {:.3}; per camera {}", g.reference.display(), g.mean, g.worst, cams.join(", "));
    }
    Ok(())
}
