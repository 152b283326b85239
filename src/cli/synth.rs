use anyhow::Context;
use std::path::PathBuf;
use vk_posetrack::body::BodyDims;
use vk_posetrack::synth::keypoints::KeypointNoise;
use vk_posetrack::synth::{write_capture, Motion, SynthConfig};

#[derive(clap::Args, Clone)]
pub struct Args {
    /// `builtin` (a DeepMimic walk) or a BVH file
    #[arg(long, default_value = "builtin")]
    pub motion: String,
    /// The capture folder to create (must not exist)
    #[arg(long)]
    pub out: PathBuf,
    /// Frames per second the motion is sampled at
    #[arg(long, default_value_t = SynthConfig::default().fps)]
    pub fps: f64,
    /// Frame range of the motion at --fps, e.g. 0..10 (default: all)
    #[arg(long, value_parser = super::parse_range)]
    pub frames: Option<std::ops::Range<usize>>,
    /// Probability that a silhouette boundary pixel flips (0 = the renderer's exact masks)
    #[arg(long, default_value_t = SynthConfig::default().noise)]
    pub noise: f32,
    /// Body file of the synthetic subject (default: the adult default)
    #[arg(long)]
    pub body: Option<PathBuf>,
    /// Subdivision levels of the rendering model (default: one finer than the tracker's)
    #[arg(long)]
    pub levels: Option<u32>,
    /// Seed of the pixel noise and the keypoints' noise
    #[arg(long, default_value_t = SynthConfig::default().seed)]
    pub seed: u32,
    /// Also write camera images (images/, JPEG) over a textured studio, with a lighting change
    /// and sensor noise, and 3 background plates per camera (background/)
    #[arg(long)]
    pub images: bool,
    #[command(flatten)]
    pub rig: RigArgs,
    #[command(flatten)]
    pub keypoints: KeypointArgs,
}

/// Synthetic keypoints and their faults.
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Synthetic keypoints")]
pub struct KeypointArgs {
    /// Also write 2-D keypoints of the ground truth (keypoints/<camera>_json/, HALPE_26 in
    /// OpenPose JSON) as a detector would give them: position noise, outliers, swapped sides
    #[arg(long)]
    pub keypoints: bool,
    /// The keypoints' position noise, pixels (standard deviation)
    #[arg(long, default_value_t = KeypointNoise::default().sigma_px)]
    pub keypoint_noise: f32,
    /// The fraction of keypoints that are confident outliers anywhere in the picture
    #[arg(long, default_value_t = KeypointNoise::default().outliers)]
    pub keypoint_outliers: f32,
    /// The probability, per view and left/right pair, that the detector swapped the two
    #[arg(long, default_value_t = KeypointNoise::default().swaps)]
    pub keypoint_swaps: f32,
}

impl Default for KeypointArgs {
    fn default() -> Self {
        let d = KeypointNoise::default();
        KeypointArgs { keypoints: false, keypoint_noise: d.sigma_px, keypoint_outliers: d.outliers, keypoint_swaps: d.swaps }
    }
}

impl KeypointArgs {
    /// The faults asked for, checked; `None` without `--keypoints`.
    pub fn noise(&self) -> anyhow::Result<Option<KeypointNoise>> {
        if !self.keypoints {
            return Ok(None);
        }
        let k = KeypointNoise { sigma_px: self.keypoint_noise, outliers: self.keypoint_outliers, swaps: self.keypoint_swaps };
        // Checked here too: eval-suite takes them without a synthetic capture's other settings.
        k.validate().map_err(anyhow::Error::msg)?;
        Ok(Some(k))
    }
}

/// The studio rig: the paper's 10 cameras at 720x576 by default.
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Rig")]
pub struct RigArgs {
    /// Cameras of the studio ring
    #[arg(long, default_value_t = SynthConfig::default().cameras)]
    pub cameras: usize,
    /// Each camera's image width, pixels
    #[arg(long, default_value_t = SynthConfig::default().width)]
    pub width: u32,
    /// Each camera's image height, pixels
    #[arg(long, default_value_t = SynthConfig::default().height)]
    pub height: u32,
}

impl Args {
    pub fn config(&self) -> anyhow::Result<SynthConfig> {
        let mut c = SynthConfig {
            motion: Motion::parse(&self.motion),
            cameras: self.rig.cameras,
            width: self.rig.width,
            height: self.rig.height,
            fps: self.fps,
            frames: self.frames.clone(),
            noise: self.noise,
            seed: self.seed,
            images: self.images,
            keypoints: self.keypoints.noise()?,
            ..SynthConfig::default()
        };
        if let Some(b) = &self.body {
            c.body = BodyDims::load(b)?;
        }
        if let Some(l) = self.levels {
            c.levels = l;
        }
        Ok(c)
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = a.config()?;
    let bar = super::bar(0, "synth");
    let (n, clamped) = write_capture(&cfg, &a.out, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })
    .with_context(|| format!("synth into {}", a.out.display()))?;
    bar.finish_and_clear();
    println!("wrote {} ({} frames, {} cameras, {}x{})", a.out.display(), n, cfg.cameras, cfg.width, cfg.height);
    if clamped > 0 {
        println!("note: {clamped} DOF values of the clip (all frames) lay outside the anatomical bounds and were clamped");
    }
    Ok(())
}
