//! Our joints by role, for the tables that name keypoints and markers (keypoint layouts, marker
//! sets, the person's area in segmentation, the body's measurement): which index of
//! [`crate::body::skeleton::JOINT_NAMES`] is the neck, the head's top, each side's limbs.

/// The neck joint.
pub const NECK: usize = 2;
/// The top of the head.
pub const HEAD_TOP: usize = 4;
/// The left side's shoulder, elbow, wrist, hip, knee, ankle; `R` the right's.
pub const L: [usize; 6] = [6, 7, 8, 14, 15, 16];
pub const R: [usize; 6] = [10, 11, 12, 18, 19, 20];

/// Where a marker's or keypoint's position comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    Joint(usize),
    /// The midpoint of two joints.
    Mid(usize, usize),
}

/// A marker's position in a frame's joints (metres, the tracker's world).
pub fn position(src: Source, joints: &[[f32; 3]]) -> glam::Vec3 {
    match src {
        Source::Joint(j) => glam::Vec3::from_array(joints[j]),
        Source::Mid(a, b) => (glam::Vec3::from_array(joints[a]) + glam::Vec3::from_array(joints[b])) / 2.0,
    }
}
