//! Rays through pixels and the points nearest them: where a subject stands, from the centroids
//! of its silhouettes or of its keypoints. The low room that `camera`, `keypoints`, `offsets`,
//! `capture` and the tracker share.

use crate::camera::Camera;
use crate::silhouette::Bitmask;
use glam::{DMat3, DVec3};

/// Views needed to fit a frame: fewer, and the pose is carried from the frame before.
pub const MIN_VIEWS: usize = 2;

/// The least-squares intersection of the rays through each view's silhouette centroid: a robust
/// first guess of where the subject stands, independent of the pose.
pub fn triangulate_centre(cams: &[Camera], views: &[Bitmask]) -> Option<DVec3> {
    let cents: Vec<Option<(f64, f64)>> = views.iter().map(|m| m.centroid()).collect();
    triangulate_centroids(cams.iter().zip(&cents).map(|(c, &p)| (c, p)))
}

/// [`triangulate_centre`] from the centroids themselves (pixels; `None` where a view is empty).
/// With three rays or more, one that misses the others by far (a camera whose calibration is
/// wrong) is left out: the point is then the one of the rest, if they meet more than ten times
/// closer.
pub fn triangulate_centroids<'a>(views: impl Iterator<Item = (&'a Camera, Option<(f64, f64)>)>) -> Option<DVec3> {
    let rays: Vec<(DVec3, DVec3)> = views
        .filter_map(|(cam, centroid)| {
            let (u, v) = centroid?;
            let k = cam.matrix;
            // Back-project the (undistorted) pixel: the distortion moves a centroid by a few pixels only.
            let y = (v - k[1][2]) / k[1][1];
            let x = (u - k[0][2] - k[0][1] * y) / k[0][0];
            let d = (cam.rotation_matrix().transpose() * DVec3::new(x, y, 1.0)).normalize();
            (d.is_finite() && cam.centre().is_finite()).then(|| (cam.centre(), d))
        })
        .collect();
    let all = nearest_point(&rays)?;
    if rays.len() < 3 {
        return Some(all);
    }
    let cost = |p: DVec3, rays: &[(DVec3, DVec3)]| {
        rays.iter().map(|&(c, d)| ((p - c) - d * d.dot(p - c)).length_squared()).sum::<f64>() / rays.len() as f64
    };
    let full = cost(all, &rays);
    // A ray that misses by less than 5 cm is no outlier.
    if full < 0.05 * 0.05 {
        return Some(all);
    }
    let best = (0..rays.len())
        .filter_map(|k| {
            let rest: Vec<(DVec3, DVec3)> = rays.iter().enumerate().filter(|&(i, _)| i != k).map(|(_, r)| *r).collect();
            nearest_point(&rest).map(|p| (p, cost(p, &rest)))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((p, c)) if c * 10.0 < full => Some(p),
        _ => Some(all),
    }
}

/// The point nearest to all rays `(origin, unit direction)` in least squares, if they fix one.
pub(crate) fn nearest_point(rays: &[(DVec3, DVec3)]) -> Option<DVec3> {
    let (mut a, mut b) = (DMat3::ZERO, DVec3::ZERO);
    for &(c, d) in rays {
        // Sum of (I - d d^T) over rays, and of (I - d d^T) c.
        let p = DMat3::IDENTITY - DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        a += p;
        b += p * c;
    }
    (rays.len() >= 2 && a.determinant().abs() > 1e-9).then(|| a.inverse() * b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::t_pose;
    use crate::body::{BodyDims, BodyModel};
    use crate::cpu::CpuBackend;
    use crate::pso::PsoConfig;
    use crate::synth::studio_rig;

    /// One camera's centroid far off (its calibration wrong): the centre comes from the others.
    #[test]
    fn a_ray_that_misses_the_others_is_left_out() {
        let d = BodyDims::default();
        let mut pose = t_pose(&d);
        pose[0] = 0.3;
        let cams = studio_rig(4, 240, 192);
        let views = CpuBackend::new(BodyModel::new(d, 1), &cams, PsoConfig::default()).render(&pose);
        let mut cents: Vec<Option<(f64, f64)>> = views.iter().map(|m| m.centroid()).collect();
        let good = triangulate_centroids(cams.iter().zip(&cents).map(|(c, &p)| (c, p))).unwrap();
        cents[2] = Some((5.0, 5.0)); // the image's corner
        let with_bad = triangulate_centroids(cams.iter().zip(&cents).map(|(c, &p)| (c, p))).unwrap();
        assert!((with_bad - good).length() < 0.02, "{with_bad} vs {good}");
    }

    #[test]
    fn silhouette_centroids_triangulate_near_the_pelvis() {
        let d = BodyDims::default();
        let mut pose = t_pose(&d);
        pose[0] = 0.7;
        pose[1] = -0.4;
        let cams = studio_rig(6, 240, 192);
        let views = CpuBackend::new(BodyModel::new(d, 1), &cams, PsoConfig::default()).render(&pose);
        let c = triangulate_centre(&cams, &views).unwrap();
        let root = glam::DVec3::new(0.7, -0.4, d.root_height() as f64);
        assert!((c - root).length() < 0.25, "{c} vs {root}");
    }
}
