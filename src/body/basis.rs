//! The root basis: a later frame searches the trunk as a turn from where it last was.
//!
//! The trunk's angles `E = Rz(gamma) Rx(alpha) Ry(beta)` are singular at alpha = +-90 degrees (the
//! trunk lying on its side, where beta and gamma turn about one axis), alpha is bounded short of
//! it, and gamma stops at +-180 degrees (a forward roll cannot pass upside down). Searched in
//! those angles, a trunk near such a direction needs angle jumps of a hundred degrees between
//! frames whose orientations differ by a few (BENCHMARKS.md, "Why it loses track", 2). So a
//! search can give the root (which has no rotation DOFs of its own) a fixed orientation, the
//! *basis*, and read the trunk's angles as a turn from it: with the basis at the last frame's
//! trunk the search starts at angles (0, 0, 0), far from every singular direction and bound. The
//! result is turned back into absolute angles ([`Basis::absolute`]) for everything outside the search.

use super::skeleton::{dof_frame, euler, euler_angles, Pose};
use glam::Mat3;

/// The trunk joint, whose three DOFs the basis re-expresses.
pub const TRUNK: usize = 1;
/// Indices of `torso_alpha`, `torso_beta` and `torso_gamma` in the pose.
pub const TRUNK_DOFS: [usize; 3] = [3, 4, 5];

/// The trunk's rotation in the world for `pose`'s absolute angles (the root turns by identity).
pub fn trunk_rotation(pose: &Pose) -> Mat3 {
    let f = dof_frame(TRUNK);
    let [a, b, g] = TRUNK_DOFS.map(|d| pose[d]);
    f * euler(a, b, g) * f.transpose()
}

/// The root's orientation during a search, and the absolute beta of the pose it was taken from
/// (beta is unwrapped over turns, so turning angles back needs to know which turn).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Basis {
    pub rot: Mat3,
    pub beta: f32,
}

impl Basis {
    /// The root unturned: the trunk's angles are absolute.
    pub const IDENTITY: Basis = Basis { rot: Mat3::IDENTITY, beta: 0.0 };

    /// The basis at `pose`'s trunk (absolute angles): `pose` itself rebases to the zero turn.
    pub fn at(pose: &Pose) -> Basis {
        Basis { rot: trunk_rotation(pose), beta: pose[TRUNK_DOFS[1]] }
    }

    /// `pose` (absolute angles) with its trunk angles re-expressed as a turn from the basis: the
    /// same body, for a search whose root is turned by it. Alpha comes out in [-pi/2, pi/2], beta
    /// and gamma in [-pi, pi].
    pub fn rebase(&self, pose: &Pose) -> Pose {
        if self.rot == Mat3::IDENTITY {
            return *pose;
        }
        let f = dof_frame(TRUNK);
        with_trunk(pose, f.transpose() * self.rot.transpose() * trunk_rotation(pose) * f, 0.0)
    }

    /// The absolute angles of `pose`, whose trunk angles are a turn from the basis: alpha in
    /// [-pi/2, pi/2], gamma in [-pi, pi], beta the value nearest the basis's own of those that
    /// give the same rotation.
    pub fn absolute(&self, pose: &Pose) -> Pose {
        if self.rot == Mat3::IDENTITY {
            return *pose;
        }
        let f = dof_frame(TRUNK);
        let [a, b, g] = TRUNK_DOFS.map(|d| pose[d]);
        with_trunk(pose, f.transpose() * self.rot * f * euler(a, b, g), self.beta)
    }
}

/// `pose` with the trunk's angles those of `e`, beta taken the whole turns nearest `near_beta`.
fn with_trunk(pose: &Pose, e: Mat3, near_beta: f32) -> Pose {
    let (a, b, g) = euler_angles(e);
    let tau = std::f32::consts::TAU;
    let b = b + tau * ((near_beta - b) / tau).round();
    let mut out = *pose;
    for (d, v) in TRUNK_DOFS.into_iter().zip([a, b, g]) {
        out[d] = v;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::{dof_index, t_pose, Skeleton};
    use crate::body::BodyDims;

    #[test]
    fn the_trunk_dofs_are_the_torso_joints_angles() {
        for (d, n) in TRUNK_DOFS.iter().zip(["torso_alpha", "torso_beta", "torso_gamma"]) {
            assert_eq!(dof_index(n), Some(*d));
            assert_eq!(crate::body::skeleton::DOFS[*d].joint, TRUNK);
        }
    }

    fn pose(a: f32, b: f32, g: f32) -> Pose {
        let mut p = t_pose(&BodyDims::default());
        p[3..6].copy_from_slice(&[a, b, g]);
        p[10] = 0.4; // a shoulder DOF, which the basis leaves alone
        p
    }

    /// A rebased pose under its basis puts every joint where the absolute pose does, and turning it
    /// back gives the absolute angles again.
    #[test]
    fn rebased_poses_are_the_same_body() {
        let s = Skeleton::new(BodyDims::default());
        let last = pose(1.45, 3.3, -2.9); // leaning 83 degrees sideways: near the singular direction
        let basis = Basis::at(&last);
        for p in [last, pose(1.2, 2.7, 3.1), pose(-0.3, 4.0, 0.2)] {
            let r = basis.rebase(&p);
            assert_eq!(r[10], p[10]);
            let (ja, jr) = (s.joints(&p), s.forward_in(&r, basis.rot).map(|t| t.pos));
            for (a, b) in ja.iter().zip(&jr) {
                assert!(a.distance(*b) < 1e-5, "{a} vs {b}");
            }
            let back = basis.absolute(&r);
            for d in TRUNK_DOFS {
                assert!((back[d] - p[d]).abs() < 1e-4, "DOF {d}: {} vs {}", back[d], p[d]);
            }
        }
        let r = basis.rebase(&last);
        assert!(TRUNK_DOFS.iter().all(|&d| r[d].abs() < 1e-5), "the basis's own pose is the zero turn: {:?}", &r[3..6]);
    }

    /// Near the singular direction a small turn is a small change of the rebased angles, however
    /// far the absolute ones jump.
    #[test]
    fn a_small_turn_near_the_singular_direction_is_a_small_search() {
        let last = pose(89f32.to_radians(), 0.5, 0.3);
        // The same trunk turned 3 degrees further about the world's X: absolute angles jump.
        let next_rot = Mat3::from_rotation_x(3f32.to_radians()) * trunk_rotation(&last);
        let f = dof_frame(TRUNK);
        let (a, b, g) = euler_angles(f.transpose() * next_rot * f);
        let next = pose(a, b, g);
        let r = Basis::at(&last).rebase(&next);
        let turn = TRUNK_DOFS.iter().map(|&d| r[d].abs()).fold(0.0, f32::max);
        assert!(turn < 4f32.to_radians(), "rebased {:?}", &r[3..6]);
    }

    /// Two turns and a bit of the trunk about itself, then a little more: beta stays on its turn.
    #[test]
    fn beta_is_unwrapped_to_the_nearest_turn() {
        let last = pose(0.1, 0.2 + 2.0 * std::f32::consts::TAU, 0.3);
        let mut next = last;
        next[4] += 0.5;
        let b = Basis::at(&last);
        let back = b.absolute(&b.rebase(&next));
        assert!((back[4] - next[4]).abs() < 1e-4, "{} vs {}", back[4], next[4]);
    }

    #[test]
    fn the_identity_basis_changes_nothing() {
        let p = pose(0.3, 7.0, -0.2);
        assert_eq!(Basis::IDENTITY.rebase(&p), p);
        assert_eq!(Basis::IDENTITY.absolute(&p), p);
    }
}
