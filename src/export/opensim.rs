//! The tracked motion in the coordinates of the OpenSim model that Pose2Sim's `kinematics` scales
//! for every marker set (`Model_Pose2Sim_simple.osim`, Pose2Sim 0.10), so that `opensim.mot` plays
//! on that model without inverse kinematics: a documented mapping of our DOFs, not a fit.
//!
//! With every coordinate at zero, each body of that model is aligned with the ground: standing,
//! legs straight, arms hanging at the sides. Our skeleton at rest is aligned with our world in the
//! same way, as a T-pose. So a body's orientation in the model's ground is `C G Q B`: `B` the
//! model's body axes (forward, up, right) in ours (forward, left, up), `Q` the arm's T-pose
//! lowered to the side (the identity for the other bodies), `G` the world rotation of the joint
//! that carries it, `C` the turn into the axes of `joints.trc` (`super::TO_Y_UP`: the model
//! stands where inverse kinematics on those markers would put it). Each ball joint of
//! the model is its child body's rotation relative to its parent, split into the model's own
//! sequence (body-fixed Z, X, Y, each axis with the sign the model's SpatialTransform gives it).
//! Knees and elbows are hinges in both, and their angles are ours. The pelvis's translation is the
//! model's pelvis origin: our hip centres' midpoint plus the model's offset of that origin from its
//! hip centres, scaled by our hip width against the model's.
//!
//! Left out, so that the model keeps its defaults: the lumbar joint (our trunk and pelvis are one
//! segment), ankles, subtalar joints, toes, forearm rotation and wrists (our skeleton has none).
//! `tests/opensim_mot.rs` drives the model with the file in OpenSim and compares its bones with ours.

use super::TO_Y_UP;
use crate::body::skeleton::{dof_index, euler_angles, Skeleton, Transform};
use crate::record::TrackResult;
use glam::{Mat3, Vec3};
use std::fmt::Write;

/// The model whose coordinates the file holds.
pub const MODEL: &str = "Model_Pose2Sim_simple.osim (Pose2Sim 0.10)";

/// The trunk joint: our pelvis and the model's torso alike.
const TRUNK: usize = 1;
/// The model's pelvis origin from the midpoint of its hip centres, in the pelvis frame (m,
/// unscaled), and its hip centres' half distance.
const PELVIS_FROM_HIPS: Vec3 = Vec3::new(0.0707, 0.0661, 0.0);
const MODEL_HIP_HALF_WIDTH: f32 = 0.0835;
const LEFT_HIP: usize = 14;
const RIGHT_HIP: usize = 18;

/// One ball joint of the model: its three coordinates (about its Z, X and Y axes, in that order)
/// with their axes' signs, and our joints whose world rotations the parent and child follow.
struct Ball {
    coords: [&'static str; 3],
    signs: [f32; 3],
    parent: usize,
    child: usize,
}

/// The ground-to-pelvis rotation, in the same form (parent: the ground).
const PELVIS: [&str; 3] = ["pelvis_tilt", "pelvis_list", "pelvis_rotation"];
const TRANSLATIONS: [&str; 3] = ["pelvis_tx", "pelvis_ty", "pelvis_tz"];
const BALLS: [Ball; 5] = [
    Ball { coords: ["hip_flexion_r", "hip_adduction_r", "hip_rotation_r"], signs: [1.0, 1.0, 1.0], parent: TRUNK, child: RIGHT_HIP },
    Ball { coords: ["hip_flexion_l", "hip_adduction_l", "hip_rotation_l"], signs: [1.0, -1.0, -1.0], parent: TRUNK, child: LEFT_HIP },
    Ball { coords: ["neck_flexion", "neck_bending", "neck_rotation"], signs: [1.0, 1.0, 1.0], parent: TRUNK, child: 2 },
    Ball { coords: ["arm_flex_r", "arm_add_r", "arm_rot_r"], signs: [1.0, 1.0, 1.0], parent: TRUNK, child: 10 },
    Ball { coords: ["arm_flex_l", "arm_add_l", "arm_rot_l"], signs: [1.0, -1.0, -1.0], parent: TRUNK, child: 6 },
];
/// The model's hinges and our DOFs that are their angles.
const HINGES: [(&str, &str); 4] = [
    ("knee_angle_r", "r_knee_gamma"),
    ("knee_angle_l", "l_knee_gamma"),
    ("elbow_flex_r", "r_elbow_gamma"),
    ("elbow_flex_l", "l_elbow_gamma"),
];

/// The file's coordinate columns, in order (after `time`).
pub fn columns() -> Vec<&'static str> {
    let mut c: Vec<&str> = PELVIS.into_iter().chain(TRANSLATIONS).collect();
    c.extend(BALLS.iter().flat_map(|b| b.coords));
    c.extend(HINGES.map(|(name, _)| name));
    c
}

/// The model's coordinates not in [`columns`]: our skeleton has no such joint, so the model keeps its defaults.
pub fn left_out() -> &'static [&'static str] {
    &[
        "L5_S1_Flex_Ext",
        "L5_S1_Lat_Bending",
        "L5_S1_axial_rotation",
        "ankle_angle_r",
        "subtalar_angle_r",
        "mtp_angle_r",
        "ankle_angle_l",
        "subtalar_angle_l",
        "mtp_angle_l",
        "pro_sup_r",
        "wrist_flex_r",
        "wrist_dev_r",
        "pro_sup_l",
        "wrist_flex_l",
        "wrist_dev_l",
    ]
}

/// The model's body axes (forward, up, right) in ours (forward, left, up).
const BODY_AXES: Mat3 = Mat3::from_cols(Vec3::X, Vec3::Z, Vec3::NEG_Y);

/// A body's orientation in the model's ground: the arms' T-pose lowered to the side first.
fn body(g: &[Transform], joint: usize) -> Mat3 {
    let rest = match joint {
        6 => Mat3::from_rotation_x(std::f32::consts::FRAC_PI_2),
        10 => Mat3::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        _ => Mat3::IDENTITY,
    };
    TO_Y_UP * g[joint].rot * rest * BODY_AXES
}

/// `r = Rz(s0 a) Rx(s1 b) Ry(s2 c)` split into (a, b, c), radians.
fn zxy(r: Mat3, signs: [f32; 3]) -> [f32; 3] {
    // `euler_angles` splits Rz(gamma) Rx(alpha) Ry(beta) into (alpha, beta, gamma).
    let (x, y, z) = euler_angles(r);
    [z * signs[0], x * signs[1], y * signs[2]]
}

/// The model's coordinates ([`columns`]) for one pose: radians and metres.
pub fn coordinates(skel: &Skeleton, pose: &crate::body::Pose) -> Vec<f32> {
    let g = skel.forward(pose);
    let pelvis = body(&g, TRUNK);
    let mut out = zxy(pelvis, [1.0; 3]).to_vec();
    let hips = TO_Y_UP * (g[LEFT_HIP].pos + g[RIGHT_HIP].pos) / 2.0;
    out.extend((hips + pelvis * PELVIS_FROM_HIPS * (skel.dims.hip_half_width / MODEL_HIP_HALF_WIDTH)).to_array());
    for b in &BALLS {
        out.extend(zxy(body(&g, b.parent).transpose() * body(&g, b.child), b.signs));
    }
    out.extend(HINGES.map(|(_, dof)| pose[dof_index(dof).expect("the hinges name DOFs of the skeleton")]));
    out
}

/// `opensim.mot`: time, then [`columns`] (degrees, metres), each angle unwrapped over the frames.
pub fn to_opensim_mot(r: &TrackResult, fps: f64, file_name: &str) -> String {
    let skel = Skeleton::new(r.body.unwrap_or_default());
    let names = columns();
    let mut s = format!("{file_name}\nversion=1\nnRows={}\nnColumns={}\ninDegrees=yes\nendheader\ntime", r.frames.len(), names.len() + 1);
    for n in &names {
        let _ = write!(s, "\t{n}");
    }
    s.push('\n');
    let mut last: Option<Vec<f64>> = None;
    for (i, f) in r.frames.iter().enumerate() {
        let mut row: Vec<f64> = coordinates(&skel, &f.pose).into_iter().map(f64::from).collect();
        for (k, v) in row.iter_mut().enumerate() {
            if TRANSLATIONS.contains(&names[k]) {
                continue;
            }
            *v = v.to_degrees();
            if let Some(prev) = &last {
                *v += 360.0 * ((prev[k] - *v) / 360.0).round();
            }
        }
        let _ = write!(s, "{:.6}", i as f64 / fps);
        for v in &row {
            let _ = write!(s, "\t{v:.6}");
        }
        s.push('\n');
        last = Some(row);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::{t_pose, DOFS};
    use crate::body::BodyDims;

    fn with(sets: &[(&str, f32)]) -> Vec<f32> {
        let skel = Skeleton::new(BodyDims::default());
        let mut p = t_pose(&skel.dims);
        for (name, deg) in sets {
            p[dof_index(name).unwrap()] = deg.to_radians();
        }
        coordinates(&skel, &p)
    }

    fn value(c: &[f32], name: &str) -> f32 {
        let k = columns().iter().position(|n| *n == name).unwrap();
        if TRANSLATIONS.contains(&name) {
            c[k]
        } else {
            c[k].to_degrees()
        }
    }

    /// The arms lowered to the sides is the model's zero; the pelvis faces joints.trc's +Z (our
    /// +X), which in the model's ground is a turn of 90° about its vertical.
    #[test]
    fn standing_with_the_arms_down_is_the_models_zero() {
        let c = with(&[("l_shoulder_gamma", 90.0), ("r_shoulder_gamma", 90.0)]);
        for (k, name) in columns().iter().enumerate() {
            let v = value(&c, name);
            match *name {
                "pelvis_rotation" => assert!((v.abs() - 90.0).abs() < 1e-3, "{name} {v}"),
                "pelvis_tx" | "pelvis_ty" | "pelvis_tz" => {}
                _ => assert!(v.abs() < 1e-3, "{name} {v} ({k})"),
            }
        }
        // The model's pelvis origin sits above the hips: its height is the root's less the hip
        // drop plus the model's offset, scaled.
        let d = BodyDims::default();
        let want = d.root_height() - d.hip_drop + 0.0661 * d.hip_half_width / MODEL_HIP_HALF_WIDTH;
        assert!((value(&c, "pelvis_ty") - want).abs() < 1e-4, "{} {want}", value(&c, "pelvis_ty"));
    }

    /// Each coordinate moves the way its name says, on both sides alike: a thigh swung forward
    /// flexes the hip, an arm raised forward flexes the shoulder, bent knees and elbows are
    /// positive as in the model, a head tilted to its left bends the neck.
    #[test]
    fn coordinates_move_as_their_names_say() {
        for (side, s) in [("l", "l"), ("r", "r")] {
            let hip = with(&[(&format!("{s}_hip_gamma"), -30.0)]);
            assert!((value(&hip, &format!("hip_flexion_{side}")) - 30.0).abs() < 0.1, "{:?}", hip);
            let knee = with(&[(&format!("{s}_knee_gamma"), 45.0)]);
            assert!((value(&knee, &format!("knee_angle_{side}")) - 45.0).abs() < 1e-3);
            // From the arm at the side (gamma 90), alpha swings it forward (negative).
            let arm = with(&[(&format!("{s}_shoulder_gamma"), 90.0), (&format!("{s}_shoulder_alpha"), -40.0)]);
            assert!((value(&arm, &format!("arm_flex_{side}")) - 40.0).abs() < 0.5, "{side}: {}", value(&arm, &format!("arm_flex_{side}")));
            let elbow = with(&[(&format!("{s}_elbow_gamma"), 60.0)]);
            assert!((value(&elbow, &format!("elbow_flex_{side}")) - 60.0).abs() < 1e-3);
        }
        // The arms raised sideways to the T-pose: abduction, negative adduction on both sides.
        let t = with(&[]);
        assert!(
            (value(&t, "arm_add_r") + 90.0).abs() < 0.1 && (value(&t, "arm_add_l") + 90.0).abs() < 0.1,
            "{} {}",
            value(&t, "arm_add_r"),
            value(&t, "arm_add_l")
        );
        let lean = with(&[("l_shoulder_gamma", 90.0), ("r_shoulder_gamma", 90.0), ("neck_gamma", -20.0)]);
        assert!(value(&lean, "neck_flexion").abs() > 19.0, "{}", value(&lean, "neck_flexion"));
        assert_eq!(columns().len() + left_out().len(), 40, "the model has 40 coordinates");
        assert!(DOFS.len() == 32);
    }
}
