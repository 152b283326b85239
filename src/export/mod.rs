//! Tracked motion in the formats other tools read: BVH (Blender, MotionBuilder), CSV of the 3-D
//! joints, and TRC (OpenSim). BVH and TRC are Y up, as those tools expect; the CSV keeps the
//! tracker's own frame (Z up, metres).

pub mod bvh;
pub mod csv;
pub mod trc;

use glam::{Mat3, Vec3};

/// The tracker's world (Z up, X forward, Y left) to a Y-up frame (Y up, Z forward, X left): a
/// cyclic permutation of the axes, so handedness is kept and no rotation is mirrored.
pub const TO_Y_UP: Mat3 = Mat3::from_cols(Vec3::Z, Vec3::X, Vec3::Y);

/// A point in the Y-up frame.
pub fn y_up(p: Vec3) -> Vec3 {
    TO_Y_UP * p
}
