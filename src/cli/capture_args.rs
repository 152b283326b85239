//! The options that say how to read a capture, shared by every subcommand that loads one.

use vk_posetrack::capture::{LoadOptions, Source, Units};
use vk_posetrack::segment::SegmentConfig;

#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Capture")]
pub struct CaptureArgs {
    /// Silhouettes from: masks (silhouettes/), images (images/, segmented against the plates in
    /// background/), videos (videos/<camera>.mp4, segmented against plates where there are any,
    /// else against a background from the videos), or auto (the first of these the capture has)
    #[arg(long, default_value = "auto")]
    pub silhouettes: Source,
    #[command(flatten)]
    pub cams: CameraArgs,
    #[command(flatten)]
    pub seg: SegmentArgs,
}

/// Which cameras, and the units of their calibration.
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Capture")]
pub struct CameraArgs {
    /// Only these cameras of the calibration, by name (e.g. cam_01,cam_03)
    #[arg(long, value_delimiter = ',')]
    pub cameras: Option<Vec<String>>,
    /// Units of the calibration's translations: m (Pose2Sim, anipose) or mm (FreeMoCap); auto
    /// reads metres and refuses a rig whose size says otherwise (cameras over 100 m or within
    /// 20 cm of their centre)
    #[arg(long, default_value = "auto")]
    pub units: Units,
}

/// Thresholds of the background subtraction (see `vk-posetrack segment`).
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Segmentation")]
pub struct SegmentArgs {
    /// Foreground: colour distance to the lit background above this (RGB, 8-bit units)
    #[arg(long, default_value_t = SegmentConfig::default().threshold)]
    pub seg_threshold: f32,
    /// ... and above this many of the pixel's plate-to-plate spreads
    #[arg(long, default_value_t = SegmentConfig::default().sigmas)]
    pub seg_sigmas: f32,
    /// Radius (px) of the opening that removes specks
    #[arg(long, default_value_t = SegmentConfig::default().open)]
    pub seg_open: u32,
    /// Radius (px) of the closing that fills small holes
    #[arg(long, default_value_t = SegmentConfig::default().close)]
    pub seg_close: u32,
    /// Drop blobs smaller than this share of the largest (0..1)
    #[arg(long, default_value_t = SegmentConfig::default().min_component)]
    pub seg_min_component: f32,
    /// Call a pixel shadow when it is the background dimmed down to this brightness (1: no shadows)
    #[arg(long, default_value_t = SegmentConfig::default().shadow)]
    pub seg_shadow: f32,
    /// The background: auto (the plates in background/ where there are any, else mode), plates,
    /// mode (from the recording: each pixel's most common colour over frames sampled across it)
    /// or median (the per-pixel median of those frames)
    #[arg(long, default_value = SegmentConfig::default().background.name())]
    pub background: vk_posetrack::segment::BackgroundChoice,
    /// Colours within this distance (RGB, 8-bit units) are one colour of a mode background
    #[arg(long, default_value_t = SegmentConfig::default().mode_radius)]
    pub seg_mode_radius: f32,
    /// With keypoints, the person they show is left out of a background from the recording, each
    /// bone this many median limb bones in radius
    #[arg(long, default_value_t = SegmentConfig::default().left_out_radius)]
    pub seg_left_out_radius: f32,
    /// With keypoints, the person's area in the frame being segmented, each bone this many median
    /// limb bones in radius
    #[arg(long, default_value_t = SegmentConfig::default().person_radius)]
    pub seg_person_radius: f32,
    /// With keypoints, around the person's area a band out to bones of this many median limb bones
    /// where a pixel the threshold or the shadow rule calls background is called by his colours
    #[arg(long, default_value_t = SegmentConfig::default().person_near)]
    pub seg_person_near: f32,
    /// With keypoints, where they show the person in a frame the threshold is this share of
    /// itself and there is no shadow rule (1: as elsewhere)
    #[arg(long, default_value_t = SegmentConfig::default().person_threshold)]
    pub seg_person_threshold: f32,
    /// With keypoints, a pixel of the person's area under the threshold is his where his colours in that frame explain it better than its background, at these prior odds (0: off)
    #[arg(long, default_value_t = SegmentConfig::default().person_colours)]
    pub seg_person_colours: f32,
    /// Where the keypoint folder has person masks (`<camera>_mask/`, as the built-in detector
    /// writes them): none, area (where his area is), within (the silhouette cut to them), union
    /// (joined to them) or only (they are the silhouette)
    #[arg(long, default_value = SegmentConfig::default().person_mask.name())]
    pub seg_person_mask: vk_posetrack::segment::MaskUse,
}

impl SegmentArgs {
    pub fn config(&self) -> SegmentConfig {
        SegmentConfig {
            threshold: self.seg_threshold,
            sigmas: self.seg_sigmas,
            open: self.seg_open,
            close: self.seg_close,
            min_component: self.seg_min_component,
            shadow: self.seg_shadow,
            background: self.background,
            mode_radius: self.seg_mode_radius,
            left_out_radius: self.seg_left_out_radius,
            person_radius: self.seg_person_radius,
            person_near: self.seg_person_near,
            person_threshold: self.seg_person_threshold,
            person_colours: self.seg_person_colours,
            person_mask: self.seg_person_mask,
        }
    }
}

impl CaptureArgs {
    /// The load options for `frames` of the capture.
    pub fn options(&self, frames: Option<std::ops::Range<usize>>) -> LoadOptions {
        LoadOptions {
            frames,
            cameras: self.cams.cameras.clone(),
            units: self.cams.units,
            source: self.silhouettes,
            segment: self.seg.config(),
            // A take leaves its --keypoints' person out of the background (`take::track_take`).
            person: None,
        }
    }
}

/// The built-in person detector, where no --keypoints folder is given.
#[derive(clap::Args, Clone)]
#[command(next_help_heading = "Person detector")]
pub struct DetectArgs {
    /// Find the person's 2-D keypoints and mask in every frame with the built-in detector
    /// (MediaPipe Pose, inside the program) where no --keypoints are given: auto (where the
    /// silhouettes come from images or videos), builtin (wherever there are pictures) or none;
    /// written to pose/ (in --out; beside it for segment; a temporary one for fit-body) and
    /// reused by a later run of the same pictures
    #[arg(long, default_value = vk_posetrack::detect::DetectorChoice::default().name())]
    pub detector: vk_posetrack::detect::DetectorChoice,
    /// Which person the detector follows: 0 the one most cameras see in the first frame, 1 the
    /// next, ...
    #[arg(long, default_value_t = 0)]
    pub person: usize,
    /// Follow instead the person inside this box on one camera's first picture, in its pixels:
    /// CAMERA:LEFT,TOP,RIGHT,BOTTOM (at least half of his detection inside it)
    #[arg(long, value_name = "CAMERA:L,T,R,B", conflicts_with = "person")]
    pub person_box: Option<vk_posetrack::detect::SeedBox>,
}

impl DetectArgs {
    /// The person the detector follows.
    pub fn person(&self) -> vk_posetrack::detect::Person {
        vk_posetrack::detect::Person { rank: self.person, seed: self.person_box.clone() }
    }
}
