//! `cpu::keypoints`: how well a pose's joints project onto one view's 2-D keypoints, the twin of
//! the keypoint part of the GPU's `subdivide` (`glsl/shared/keypoints.glsl`), which scores the
//! joints while it has them.
//!
//! Per keypoint the similarity `s2 / (s2 + d2)` (1 on the spot, 1/2 at `sigma`, and no more than
//! a small constant for an outlier, however far), weighted by confidence; a left/right pair is
//! scored both ways and the better kept, so a detector's swapped sides cost nothing. The view's
//! term is the weighted mean, 0 to 1 like a silhouette term. The operations are those of the
//! shader, in its order.

use crate::camera::Projector;
use crate::keypoints::ViewKeypoints;
use glam::Vec3;

/// Similarity of keypoint `(x, y)` to the projection of `target`.
fn similarity(cam: &Projector, target: Vec3, x: f32, y: f32, s2: f32) -> f32 {
    match cam.project(target) {
        Some(p) => {
            let (dx, dy) = (p.x - x, p.y - y);
            s2 / (s2 + (dx * dx + dy * dy))
        }
        None => 0.0,
    }
}

/// The keypoint term of one view for the joint positions `joints`.
pub fn keypoint_term(cam: &Projector, joints: &[Vec3], kp: &ViewKeypoints) -> f32 {
    let target = |i: usize| {
        let p = &kp.points[i];
        (joints[p.a as usize] + joints[p.b as usize]) * 0.5
    };
    let (mut acc, mut total) = (0.0f32, 0.0f32);
    for (i, p) in kp.points.iter().enumerate() {
        total += p.w;
        let m = p.mirror as usize;
        if m == i {
            acc += p.w * similarity(cam, target(i), p.x, p.y, kp.sigma2);
        } else if m > i {
            let q = &kp.points[m];
            let direct = p.w * similarity(cam, target(i), p.x, p.y, kp.sigma2) + q.w * similarity(cam, target(m), q.x, q.y, kp.sigma2);
            let swapped = p.w * similarity(cam, target(m), p.x, p.y, kp.sigma2) + q.w * similarity(cam, target(i), q.x, q.y, kp.sigma2);
            acc += direct.max(swapped);
        }
    }
    if total > 0.0 {
        acc / total
    } else {
        0.0
    }
}

/// The keypoint terms of all views, summed in view order (as `fitness` sums them on the GPU).
pub fn keypoint_sum(cams: &[Projector], joints: &[Vec3], kp: &[ViewKeypoints]) -> f32 {
    let mut s = 0.0f32;
    for (cam, k) in cams.iter().zip(kp) {
        if !k.points.is_empty() {
            s += keypoint_term(cam, joints, k);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keypoints::Point;

    fn cam() -> Projector {
        crate::camera::Camera::look_at("c", 640, 480, 500.0, glam::DVec3::new(0.0, -4.0, 1.0), glam::DVec3::new(0.0, 0.0, 1.0)).projector()
    }

    #[test]
    fn on_the_spot_scores_one_and_a_swap_costs_nothing() {
        let c = cam();
        let joints = [Vec3::new(-0.3, 0.0, 1.0), Vec3::new(0.3, 0.0, 1.0)];
        let (a, b) = (c.project(joints[0]).unwrap(), c.project(joints[1]).unwrap());
        let pt = |j: u32, mirror: u32, at: glam::Vec2| Point { a: j, b: j, mirror, x: at.x, y: at.y, w: 1.0 };
        let exact = ViewKeypoints { points: vec![pt(0, 1, a), pt(1, 0, b)], sigma2: 100.0 };
        assert!((keypoint_term(&c, &joints, &exact) - 1.0).abs() < 1e-6);
        let swapped = ViewKeypoints { points: vec![pt(0, 1, b), pt(1, 0, a)], sigma2: 100.0 };
        assert!((keypoint_term(&c, &joints, &swapped) - 1.0).abs() < 1e-6);
        // Unpaired, the same swap is far off.
        let unpaired = ViewKeypoints { points: vec![pt(0, 0, b), pt(1, 1, a)], sigma2: 100.0 };
        assert!(keypoint_term(&c, &joints, &unpaired) < 0.05);
        // Ten pixels off scores one half.
        let off = ViewKeypoints { points: vec![pt(0, 0, a + glam::Vec2::new(10.0, 0.0))], sigma2: 100.0 };
        assert!((keypoint_term(&c, &joints, &off) - 0.5).abs() < 1e-3);
        assert_eq!(keypoint_term(&c, &joints, &ViewKeypoints::default()), 0.0);
    }
}
