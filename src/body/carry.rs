//! Carrying the limbs through a trunk step: when the trunk turns, each shoulder and hip is given
//! the local angles that keep its bone's direction in the world where the estimate had it, so
//! that correcting the trunk does not undo the limbs fitted in its old frame (BENCHMARKS.md,
//! "Out of the trap"). The CPU twin of `carry.glsl`.
//!
//! A shoulder and a hip are ball joints (3 DOFs), so any world direction and twist is reachable
//! from any trunk: the carry is exact unless the angles it needs pass a DOF's bound, where they
//! are clamped. The elbows and knees are hinges relative to their upper limbs and ride along; the
//! head, clavicles and hip roots keep their local angles.

use super::skeleton::{dof_frame, euler, euler_angles, joint_angles, Param, Pose, DOFS, NUM_JOINTS, PARENT};
use glam::Mat3;
use std::f32::consts::{PI, TAU};

pub use crate::shared::CARRIED;

/// The world rotation of every joint of `pose`, the root turned by `basis` (rotations only: no
/// body's sizes are needed).
pub fn world_rotations(pose: &Pose, basis: Mat3) -> [Mat3; NUM_JOINTS] {
    let abg = joint_angles(pose);
    let local = |j: usize| {
        let [a, b, g] = abg[j];
        let f = dof_frame(j);
        f * euler(a, b, g) * f.transpose()
    };
    let mut g = [Mat3::IDENTITY; NUM_JOINTS];
    g[0] = basis * local(0);
    for j in 1..NUM_JOINTS {
        g[j] = g[PARENT[j]] * local(j);
    }
    g
}

/// The DOF indices of joint `j`'s alpha, beta and gamma.
fn joint_dofs(j: usize) -> [usize; 3] {
    let find = |p: Param| DOFS.iter().position(|d| d.joint == j && d.param == p).expect("a ball joint has all three angles");
    [find(Param::Alpha), find(Param::Beta), find(Param::Gamma)]
}

/// `x` plus the whole turns that bring it nearest `near`.
fn unwrap_near(x: f32, near: f32) -> f32 {
    x + TAU * ((near - x) / TAU).round()
}

/// Sets the carried joints' angles of `pose` (whose trunk differs from `estimate`'s) so that each
/// carried bone has the world rotation it has in `estimate`, both with the root turned by `basis`.
/// Of the two Euler solutions, the one nearer the estimate's angles within the bounds is taken.
pub fn carry(estimate: &Pose, basis: Mat3, pose: &mut Pose) {
    let held = world_rotations(estimate, basis);
    let now = world_rotations(pose, basis);
    for j in CARRIED {
        // The parent (a clavicle or a hip root) keeps its local angles, so its world rotation is
        // the new trunk's times the same local one.
        let local = now[PARENT[j]].transpose() * held[j];
        let f = dof_frame(j);
        let (a, b, g) = euler_angles(f.transpose() * local * f);
        let dofs = joint_dofs(j);
        let est = dofs.map(|d| estimate[d]);
        let other = (if a >= 0.0 { PI - a } else { -PI - a }, b + PI, g + PI);
        let best = [(a, b, g), other]
            .map(|(a, b, g)| {
                let v = [a, unwrap_near(b, est[1]), unwrap_near(g, est[2])];
                let cost: f32 = (0..3)
                    .map(|k| {
                        let (lo, hi) = (DOFS[dofs[k]].lo, DOFS[dofs[k]].hi);
                        (v[k] - est[k]).abs() + 10.0 * ((lo - v[k]).max(0.0) + (v[k] - hi).max(0.0))
                    })
                    .sum();
                (cost, v)
            })
            .into_iter()
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .map(|(_, v)| v)
            .expect("two solutions");
        for k in 0..3 {
            pose[dofs[k]] = best[k].clamp(DOFS[dofs[k]].lo, DOFS[dofs[k]].hi);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::{dof_index, Skeleton};
    use crate::body::BodyDims;

    fn pose_with(values: &[(&str, f32)]) -> Pose {
        let mut p = crate::body::skeleton::t_pose(&BodyDims::default());
        for (n, v) in values {
            p[dof_index(n).unwrap()] = *v;
        }
        p
    }

    /// After a trunk turn, every carried bone points where it did, and the elbows and knees
    /// follow their upper limbs; the trunk's own turn is kept.
    #[test]
    fn a_carried_trunk_turn_keeps_the_limbs_directions() {
        let est = pose_with(&[
            ("torso_beta", 0.4),
            ("torso_gamma", -0.2),
            ("l_shoulder_gamma", 1.1),
            ("r_shoulder_alpha", 0.5),
            ("l_hip_gamma", -0.6),
            ("r_hip_alpha", 0.3),
            ("l_elbow_gamma", 0.8),
            ("r_knee_gamma", 0.9),
        ]);
        let mut turned = est;
        turned[dof_index("torso_beta").unwrap()] += 0.3;
        turned[dof_index("torso_alpha").unwrap()] += 0.1;
        let basis = crate::body::basis::Basis::at(&pose_with(&[("torso_beta", 0.2)])).rot;
        carry(&est, basis, &mut turned);
        let (a, b) = (world_rotations(&est, basis), world_rotations(&turned, basis));
        for j in [6, 7, 8, 10, 11, 12, 14, 15, 16, 18, 19, 20] {
            let err = (a[j] - b[j]).to_cols_array().iter().map(|x| x.abs()).fold(0.0, f32::max);
            assert!(err < 1e-4, "joint {j}: {err}");
        }
        assert!((a[1] - b[1]).to_cols_array().iter().any(|x| x.abs() > 0.05), "the trunk turned");
        // Bone directions in the world, measured on a skeleton: a wrist stays where its arm
        // points, shifted only by the shoulder's own move.
        let sk = Skeleton::new(BodyDims::default());
        let (ja, jb) = (sk.forward_in(&est, basis), sk.forward_in(&turned, basis));
        let dir = |g: &[crate::body::skeleton::Transform; NUM_JOINTS], a: usize, b: usize| (g[b].pos - g[a].pos).normalize();
        assert!(dir(&ja, 6, 8).dot(dir(&jb, 6, 8)) > 0.9999);
    }

    /// With the trunk unchanged the carry changes nothing (up to rounding).
    #[test]
    fn carrying_an_unturned_trunk_is_the_identity() {
        let est = pose_with(&[("l_shoulder_gamma", 1.1), ("r_hip_gamma", -1.0), ("r_shoulder_beta", -0.7)]);
        let mut same = est;
        carry(&est, Mat3::IDENTITY, &mut same);
        for d in 0..DOFS.len() {
            assert!((same[d] - est[d]).abs() < 1e-4, "{}: {} vs {}", DOFS[d].name, same[d], est[d]);
        }
    }
}
