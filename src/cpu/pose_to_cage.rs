//! `cpu::pose_to_cage`: forward kinematics and skinning of the cage, the twin of the GPU stage.

use crate::body::{BodyModel, Pose};
use glam::{Mat3, Vec3};

/// World positions of the cage vertices for `pose`, the root turned by `basis` (each vertex moves
/// rigidly with its joint).
pub fn pose_to_cage(model: &BodyModel, pose: &Pose, basis: Mat3, out: &mut Vec<Vec3>) {
    let g = model.skeleton.forward_in(pose, basis);
    out.clear();
    out.extend(model.cage.local.iter().zip(&model.cage.joint).map(|(p, &j)| g[j as usize].apply(*p)));
}
