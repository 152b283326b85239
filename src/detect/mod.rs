//! The built-in person detector: for a capture of pictures (videos or images) without a
//! keypoint folder, the person's 2-D keypoints and mask in every frame of every camera, found by
//! MediaPipe Pose's two networks (BlazePose: a person detector and a landmark network with a
//! segmentation head), vendored in `models/` and run by tract on the CPU. The result is a keypoint
//! folder as `--keypoints` reads it (`run`), so that the keypoint cue, the body's measurement, the
//! cameras' refinement and the segmentation's person area take it as they take OpenPose's or
//! Pose2Sim's.
//!
//! `blazepose` is what MediaPipe's graphs do around the networks, `model` the networks, `follow`
//! one camera's person from frame to frame, `choose` the person across views.

pub mod blazepose;
pub mod choose;
pub mod follow;
pub mod model;
pub mod run;

pub use run::{detect_into, Detected, Manifest, MANIFEST};

/// Whether the built-in detector runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DetectorChoice {
    /// Where the silhouettes come from pictures (images or videos) and no keypoint folder is
    /// given: the default, so that a recording's videos and calibration are enough.
    #[default]
    Auto,
    /// Wherever the capture has pictures and no keypoint folder is given, masks or not.
    Builtin,
    /// Never.
    None,
}

crate::choices::named_choices!(DetectorChoice, "detector", { Auto => "auto", Builtin => "builtin", None => "none" });

/// The name of the detector's keypoint folder in a run's output folder (Pose2Sim's name for its
/// 2-D poses).
pub const FOLDER: &str = "pose";
