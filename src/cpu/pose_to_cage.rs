//! `cpu::pose_to_cage`: forward kinematics and skinning of the cage, the twin of the GPU stage.

use crate::body::{BodyModel, Pose};
use crate::shared::NUM_JOINTS;
use glam::{Mat3, Vec3};

/// World positions of the cage vertices for `pose`, the root turned by `basis` (each vertex moves
/// rigidly with its joint). Returns the joints' positions, which the keypoint term scores.
pub fn pose_to_cage(model: &BodyModel, pose: &Pose, basis: Mat3, out: &mut Vec<Vec3>) -> [Vec3; NUM_JOINTS] {
    let g = model.skeleton.forward_in(pose, basis);
    out.clear();
    out.extend(model.cage.local.iter().zip(&model.cage.joint).map(|(p, &j)| g[j as usize].apply(*p)));
    g.map(|t| t.pos)
}
