use std::path::PathBuf;
use vk_posetrack::capture::{Capture, LoadOptions, Source};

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
    #[command(flatten)]
    pub cams: super::capture_args::CameraArgs,
    #[command(flatten)]
    pub seg: super::capture_args::SegmentArgs,
    /// A folder of 2-D keypoints (as track --keypoints takes): the person they show is left out of
    /// a background learnt from the recording, as track does with them
    #[arg(long)]
    pub keypoints: Option<PathBuf>,
    /// Replace the masks of an earlier `segment` (masks it did not write are never replaced)
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.capture.join(vk_posetrack::capture::SILHOUETTES));
    let seg = a.seg.config();
    let opts = LoadOptions {
        frames: a.frames.clone(),
        cameras: a.cams.cameras.clone(),
        units: a.cams.units,
        source: if a.capture.join(vk_posetrack::capture::IMAGES).is_dir() { Source::Images } else { Source::Videos },
        segment: seg,
        person: a.keypoints.clone(),
    };
    let start = std::time::Instant::now();
    let capture = Capture::load_with(&a.capture, &opts)?;
    let secs = start.elapsed().as_secs_f64();
    let mut settings = toml::to_string(&seg)?;
    if let Some(k) = &a.keypoints {
        // The masks' record says whose keypoints were left out of the background.
        settings.push_str(&format!("person = {}\n", toml::Value::String(k.display().to_string())));
    }
    // Against the capture's own masks, where it has them (a synthetic capture's rendered ones, or
    // hand-made ones): how well the segmentation agrees.
    let reference = a.capture.join(vk_posetrack::capture::SILHOUETTES);
    let agreement = if reference.is_dir() && reference != out {
        let masks = Capture::load_with(&a.capture, &LoadOptions { source: Source::Masks, ..opts.clone() })?;
        // Per camera, then over all views: a camera whose masks go wrong shows by name.
        let mut per_cam = vec![Vec::new(); capture.cameras.len()];
        for f in 0..capture.num_frames() {
            for (c, (s, m)) in capture.views(f)?.iter().zip(masks.views(f)?.iter()).enumerate() {
                per_cam[c].push(s.iou(m));
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let all: Vec<f64> = per_cam.concat();
        let min = all.iter().copied().fold(1.0, f64::min);
        let cams: Vec<String> = capture.cameras.iter().zip(&per_cam).map(|(c, v)| format!("{} {:.3}", c.name, mean(v))).collect();
        Some(format!("IoU with {}: mean {:.3}, worst {:.3}; per camera {}", reference.display(), mean(&all), min, cams.join(", ")))
    } else {
        None
    };
    let n = vk_posetrack::capture::write::write_masks(&capture, &out, a.force, &settings)?;
    let pixels: f64 = capture.cameras.iter().map(|c| c.width as f64 * c.height as f64).sum();
    let mean: f64 = (0..capture.num_frames()).map(|f| capture.silhouettes.counts(f).iter().sum::<u64>() as f64 / pixels).sum::<f64>()
        / capture.num_frames() as f64;
    println!(
        "segmented {} frames x {} cameras in {:.2} s ({:.1} ms per image, loading included); foreground {:.1} % of the pixels on average -> {}",
        capture.num_frames(),
        capture.cameras.len(),
        secs,
        secs * 1000.0 / n as f64,
        mean * 100.0,
        out.display()
    );
    if let Some(line) = agreement {
        println!("{line}");
    }
    Ok(())
}
