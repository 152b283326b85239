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

/// The files `track` and `export` write beside `poses.json`.
pub const FILES: [&str; 3] = ["motion.bvh", "joints.csv", "joints.trc"];

/// Writes the three exports of `r` into `dir` (each through a temporary file and a rename).
pub fn write_all(r: &crate::track::TrackResult, dir: &std::path::Path) -> crate::Result<()> {
    let dims = r.body.unwrap_or_default();
    let skel = crate::body::Skeleton::new(dims);
    let poses: Vec<_> = r.frames.iter().map(|f| f.pose).collect();
    let write = |name: &str, text: String| crate::error::write_atomic(&dir.join(name), text.as_bytes());
    write(FILES[0], bvh::to_bvh(&skel, &poses, r.fps))?;
    write(FILES[1], csv::to_csv(r, r.fps))?;
    write(FILES[2], trc::to_trc(r, r.fps, FILES[2]))
}
