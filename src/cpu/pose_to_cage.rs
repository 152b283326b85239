//! `cpu::pose_to_cage`: forward kinematics and skinning of the cage, the twin of the GPU stage.

use crate::body::{BodyModel, Pose};
use glam::Vec3;

/// World positions of the cage vertices for `pose` (each vertex moves rigidly with its joint).
pub fn pose_to_cage(model: &BodyModel, pose: &Pose, out: &mut Vec<Vec3>) {
    let g = model.skeleton.forward(pose);
    out.clear();
    out.extend(model.cage.local.iter().zip(&model.cage.joint).map(|(p, &j)| g[j as usize].apply(*p)));
}
