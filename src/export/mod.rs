//! Tracked motion in the formats other tools read: BVH (Blender, MotionBuilder), CSV of the 3-D
//! joints, TRC (OpenSim, Pose2Sim) under a chosen marker set, the DOF angles as OpenSim's `.mot`,
//! and the same motion in the coordinates of Pose2Sim's OpenSim model (`opensim.mot`). BVH, TRC
//! and `opensim.mot` are Y up, as those tools expect; the CSV and `angles.mot` keep the tracker's
//! own frame (Z up, metres). `joints.json` says so for every file: units, axes, markers.

pub mod bvh;
pub mod c3d;
pub mod csv;
pub mod markers;
pub mod mot;
pub mod opensim;
pub mod trc;

pub use markers::MarkerSet;

use glam::{Mat3, Vec3};

/// The tracker's world (Z up, X forward, Y left) to a Y-up frame (Y up, Z forward, X left): a
/// cyclic permutation of the axes, so handedness is kept and no rotation is mirrored.
pub const TO_Y_UP: Mat3 = Mat3::from_cols(Vec3::Z, Vec3::X, Vec3::Y);

/// A point in the Y-up frame.
pub fn y_up(p: Vec3) -> Vec3 {
    TO_Y_UP * p
}

/// The files `track` and `export` write beside `poses.json`.
pub const FILES: [&str; 7] = ["motion.bvh", "joints.csv", "joints.trc", "joints.c3d", "angles.mot", "opensim.mot", "joints.json"];

/// Writes the exports of `r` into `dir` (each through a temporary file and a rename), the TRC
/// with the markers of `set`, from its filtered poses where it has them.
pub fn write_all(r: &crate::record::TrackResult, dir: &std::path::Path, set: MarkerSet) -> crate::Result<()> {
    // The filtered poses where a filter made them (`TrackResult::filter_with`).
    let r = &*r.exported();
    let dims = r.body.unwrap_or_default();
    let skel = crate::body::Skeleton::new(dims);
    let poses: Vec<_> = r.frames.iter().map(|f| f.pose).collect();
    let write = |name: &str, text: String| crate::error::write_atomic(&dir.join(name), text.as_bytes());
    write(FILES[0], bvh::to_bvh(&skel, &poses, r.fps))?;
    write(FILES[1], csv::to_csv(r, r.fps))?;
    write(FILES[2], trc::to_trc(r, r.fps, FILES[2], set))?;
    c3d::write_c3d(r, r.fps, set, &dir.join(FILES[3]))?;
    write(FILES[4], mot::to_mot(r, r.fps, FILES[4]))?;
    write(FILES[5], opensim::to_opensim_mot(r, r.fps, FILES[5]))?;
    write(FILES[6], describe(r, set))
}

/// `joints.json`: the units and axes of every export, the joints that are one point, the TRC's
/// markers and the ones its set has that the tracker cannot give.
pub fn describe(r: &crate::record::TrackResult, set: MarkerSet) -> String {
    let markers: Vec<&str> = set.markers().iter().map(|(n, _)| *n).collect();
    let v = serde_json::json!({
        "fps": r.fps,
        "frames": r.frames.len(),
        "filter": r.filtered.as_ref().map_or("none: the poses as tracked".to_string(), |f| f.description.clone()),
        "world": { "units": "m", "up": "+Z", "forward": "+X", "left": "+Y", "note": "the tracker's world: poses.json, joints.csv, angles.mot" },
        "joints.csv": { "units": "m", "up": "+Z", "columns": "frame, time_s, then <joint>_x, <joint>_y, <joint>_z per joint", "joints": r.joint_names },
        "same_point": [["torso", "root"]],
        "joints.trc": { "units": "m", "up": "+Y", "axes": "X = world Y (left), Y = world Z (up), Z = world X (forward)", "marker_set": set.name(), "markers": markers, "not_given": set.missing() },
        "joints.c3d": { "units": "m", "up": "+Y", "axes": "as joints.trc", "markers": "as joints.trc" },
        "motion.bvh": { "units": "cm", "up": "+Y", "rotations": "ZXY Euler angles in degrees" },
        "opensim.mot": { "model": opensim::MODEL, "how": "a mapping of the tracker's DOFs onto the model's coordinates (export::opensim), not inverse kinematics", "rotations": "degrees", "translations": "m, in the axes of joints.trc", "columns": opensim::columns(), "left_at_the_models_defaults": opensim::left_out() },
        "angles.mot": { "rotations": "degrees", "translations": "m (root_x, root_y, root_z, the world's axes)", "columns": "time, then the 32 DOFs of poses.json's dof_names" },
    });
    serde_json::to_string_pretty(&v).expect("a JSON value serialises")
}
