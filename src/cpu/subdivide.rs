//! `cpu::subdivide`: the tessellation-free subdivision kernel's CPU twin. Like the GPU stage it
//! builds the cage from the pose itself (forward kinematics and rigid skinning, `posed_cage`),
//! then applies the stencil table.

use crate::body::{BodyModel, Pose, Stencil};
use crate::shared::NUM_JOINTS;
use glam::{Mat3, Vec3};

/// The refined surface of `pose` (the root turned by `basis`) in `out`, the posed cage in `cage`;
/// returns the joints' positions, which the keypoint term scores.
pub fn subdivide(model: &BodyModel, pose: &Pose, basis: Mat3, cage: &mut Vec<Vec3>, out: &mut Vec<Vec3>) -> [Vec3; NUM_JOINTS] {
    let joints = posed_cage(model, pose, basis, cage);
    apply_stencil(&model.stencil, cage, out);
    joints
}

/// World positions of the cage vertices for `pose`, the root turned by `basis` (each vertex moves
/// rigidly with its joint). Returns the joints' positions.
pub fn posed_cage(model: &BodyModel, pose: &Pose, basis: Mat3, out: &mut Vec<Vec3>) -> [Vec3; NUM_JOINTS] {
    let g = model.skeleton.forward_in(pose, basis);
    out.clear();
    out.extend(model.cage.local.iter().zip(&model.cage.joint).map(|(p, &j)| g[j as usize].apply(*p)));
    g.map(|t| t.pos)
}

/// Refined vertex positions: each a fixed weighted sum of cage vertices.
pub fn apply_stencil(stencil: &Stencil, cage: &[Vec3], out: &mut Vec<Vec3>) {
    out.clear();
    out.extend((0..stencil.num_rows()).map(|i| stencil.row(i).fold(Vec3::ZERO, |acc, (j, w)| acc + cage[j as usize] * w)));
}
