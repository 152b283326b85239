//! 2-D keypoints as a second cue beside the silhouettes: per camera and frame, the joints a
//! keypoint detector (OpenPose, RTMPose through Pose2Sim, MediaPipe) found in the picture, in the
//! JSON those tools write (`read`). The fitness adds, per view, how close the model's joints
//! project to them (`cpu::keypoints`, and the GPU's `subdivide`).
//!
//! Only keypoints that are one of our joints (or the midpoint of two, as a mid-hip is) are used:
//! shoulders, elbows, wrists, hips, knees, ankles, and where the layout has them the neck, the top
//! of the head and the mid-hip. Face and feet keypoints have no joint in our skeleton.

pub mod layout;
pub mod measure;
pub mod read;
pub mod refine;
pub mod triangulate;

pub use layout::Layout;
pub use read::{load, Loaded};

use crate::body::joints::Source;
use crate::shared::MAX_VIEW_KEYPOINTS;

/// Keypoints whose confidence is below this are left out (Pose2Sim's default likelihood
/// threshold for triangulation).
pub const MIN_CONFIDENCE: f32 = 0.3;
/// The distance at which a keypoint counts half, as a fraction of the detected person's size in
/// that view (the diagonal of the box around its keypoints): the term is scale-free, so a near
/// and a far camera weigh alike.
pub const SIGMA_FRACTION: f32 = 0.05;

/// One keypoint of one view, ready for the fitness: the joint (`a` and `b` equal) or the midpoint
/// of two joints it is, where it was seen, and its weight (the detector's confidence).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub a: u32,
    pub b: u32,
    /// The index in the view's points of its left/right partner (the same joint of the other
    /// side), or its own: detectors swap sides, so a pair is scored both ways and the better kept.
    pub mirror: u32,
    pub x: f32,
    pub y: f32,
    pub w: f32,
}

/// One view's keypoints in one frame; empty where the view has none.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ViewKeypoints {
    pub points: Vec<Point>,
    /// The squared distance (pixels) at which a keypoint counts half.
    pub sigma2: f32,
}

impl ViewKeypoints {
    /// The view's points from one detection: `(target, name, x, y, confidence)` per mapped
    /// keypoint, names as `Layout::slots` gives them. Keypoints under [`MIN_CONFIDENCE`] are left
    /// out; `sigma2` comes from the box around the ones kept.
    pub fn from_detection(found: &[(Source, &str, f32, f32, f32)]) -> ViewKeypoints {
        let kept: Vec<_> = found.iter().filter(|k| k.4 >= MIN_CONFIDENCE).take(MAX_VIEW_KEYPOINTS).collect();
        if kept.len() < 2 {
            return ViewKeypoints::default();
        }
        let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
        for k in &kept {
            lo = [lo[0].min(k.2), lo[1].min(k.3)];
            hi = [hi[0].max(k.2), hi[1].max(k.3)];
        }
        let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt().max(1.0);
        let points = kept
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let partner = mirror_name(k.1);
                let mirror = kept.iter().position(|o| Some(o.1) == partner.as_deref()).unwrap_or(i);
                let (a, b) = match k.0 {
                    Source::Joint(j) => (j as u32, j as u32),
                    Source::Mid(a, b) => (a as u32, b as u32),
                };
                Point { a, b, mirror: mirror as u32, x: k.2, y: k.3, w: k.4.min(1.0) }
            })
            .collect();
        ViewKeypoints { points, sigma2: (SIGMA_FRACTION * diag).powi(2) }
    }
}

/// `keypoints` if it is what a backend can load for `cameras` views: none at all, or one entry
/// per camera, each of at most [`MAX_VIEW_KEYPOINTS`] points on joints that exist.
pub fn checked(keypoints: &[ViewKeypoints], cameras: usize) -> crate::Result<&[ViewKeypoints]> {
    if !keypoints.is_empty() && keypoints.len() != cameras {
        return Err(crate::Error::Usage(format!("keypoints for {} views of {cameras}", keypoints.len())));
    }
    for (v, k) in keypoints.iter().enumerate() {
        let n = k.points.len();
        let bad = n > MAX_VIEW_KEYPOINTS
            || !(k.sigma2 > 0.0 && k.sigma2.is_finite())
            || k.points.iter().any(|p| {
                p.a as usize >= crate::shared::NUM_JOINTS
                    || p.b as usize >= crate::shared::NUM_JOINTS
                    || p.mirror as usize >= n
                    || !(p.w >= 0.0 && p.x.is_finite() && p.y.is_finite())
            });
        if bad && n > 0 {
            return Err(crate::Error::Usage(format!("view {v}: {n} keypoints that are not a valid set (at most {MAX_VIEW_KEYPOINTS})")));
        }
    }
    Ok(keypoints)
}

/// `LWrist` <-> `RWrist`; `None` for a keypoint of the middle.
fn mirror_name(name: &str) -> Option<String> {
    let rest = name.strip_prefix('L').map(|r| format!("R{r}")).or_else(|| name.strip_prefix('R').map(|r| format!("L{r}")));
    rest.filter(|_| name.len() > 1 && name.as_bytes()[1].is_ascii_uppercase())
}

/// Every frame's keypoints, `[frame][camera]`, in the capture's frame order.
#[derive(Debug, Clone, Default)]
pub struct Keypoints {
    pub frames: Vec<Vec<ViewKeypoints>>,
}

impl Keypoints {
    /// Frame `f`'s keypoints per camera (none past the end).
    pub fn frame(&self, f: usize) -> &[ViewKeypoints] {
        self.frames.get(f).map(|v| &v[..]).unwrap_or(&[])
    }

    /// Frame `k` of camera `c` taken from frame `frame_of(k, c)`, `frames` frames of `cameras`
    /// cameras (as `Silhouettes::reindexed` moves the silhouettes; a frame past the end has none).
    pub fn reindexed(&self, frame_of: impl Fn(usize, usize) -> usize, frames: usize, cameras: usize) -> Keypoints {
        let frames =
            (0..frames).map(|k| (0..cameras).map(|c| self.frame(frame_of(k, c)).get(c).cloned().unwrap_or_default()).collect()).collect();
        Keypoints { frames }
    }

    /// Per camera, the frames that have keypoints.
    pub fn frames_seen(&self, cameras: usize) -> Vec<usize> {
        (0..cameras).map(|c| self.frames.iter().filter(|f| f.get(c).is_some_and(|v| !v.points.is_empty())).count()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirrors_pair_left_with_right_and_confidence_filters() {
        assert_eq!(mirror_name("LWrist").as_deref(), Some("RWrist"));
        assert_eq!(mirror_name("RHip").as_deref(), Some("LHip"));
        assert_eq!(mirror_name("Neck"), None);
        let found = [
            (Source::Joint(8), "LWrist", 10.0, 10.0, 0.9),
            (Source::Joint(2), "Neck", 50.0, 0.0, 0.2),
            (Source::Joint(12), "RWrist", 40.0, 50.0, 1.5),
        ];
        let v = ViewKeypoints::from_detection(&found);
        assert_eq!(v.points.len(), 2, "the neck is under the threshold");
        assert_eq!((v.points[0].mirror, v.points[1].mirror), (1, 0));
        assert_eq!(v.points[1].w, 1.0, "confidences above 1 count as 1");
        assert_eq!(v.sigma2, (SIGMA_FRACTION * 50.0).powi(2));
        assert!(ViewKeypoints::from_detection(&found[..1]).points.is_empty(), "one keypoint gives no scale");
    }
}
