//! The keypoints of a frame triangulated from the views that saw them: what the cameras'
//! refinement (`keypoints::refine`) fits the cameras to, and what the subject's proportions are
//! measured from (`keypoints::measure`).
//!
//! A group is one joint (or midpoint) in one frame, seen by 3 or more views. Its point is the one
//! nearest every view's ray; while a view misses it by more than [`OUTLIER_PX`] and more than 2
//! remain, the worst is left out (as `tests/opensim/triangulate.py` and Pose2Sim leave views out:
//! a detector that found someone else, or swapped sides, in one view must not drag the point).

use super::Keypoints;
use crate::camera::Camera;
use glam::{DMat3, DVec2, DVec3, Mat3, Vec2, Vec3};
use std::collections::BTreeMap;

/// A view whose reprojection misses a triangulated point by more than this (pixels) is left out
/// of it while 2 views remain.
pub const OUTLIER_PX: f64 = 25.0;

/// A camera's pose as a rotation (world to camera) and translation.
pub type Pose = (DMat3, DVec3);

/// One keypoint of one view: its camera and its undistorted normalised image coordinates.
#[derive(Debug, Clone, Copy)]
pub struct Obs {
    pub cam: usize,
    pub xy: DVec2,
}

/// What a group shows (frame, and the joint pair as [`super::Point`] names it) and its views.
#[derive(Debug, Clone)]
pub struct Group {
    pub frame: usize,
    pub a: u32,
    pub b: u32,
    pub obs: Vec<Obs>,
}

/// Every frame's keypoints grouped by what they show, undistorted; groups seen by fewer than 3
/// views are left out.
pub fn groups(cams: &[Camera], keypoints: &Keypoints) -> Vec<Group> {
    let mut groups: BTreeMap<(usize, u32, u32), Vec<Obs>> = BTreeMap::new();
    for (f, views) in keypoints.frames.iter().enumerate() {
        for (cam, view) in views.iter().enumerate().take(cams.len()) {
            for p in &view.points {
                if let Some(xy) = undistort(&cams[cam], Vec2::new(p.x, p.y)) {
                    groups.entry((f, p.a, p.b)).or_default().push(Obs { cam, xy });
                }
            }
        }
    }
    groups.into_iter().filter(|(_, g)| g.len() >= 3).map(|((frame, a, b), obs)| Group { frame, a, b, obs }).collect()
}

/// The cameras' poses as they are calibrated.
pub fn poses(cams: &[Camera]) -> Vec<Pose> {
    cams.iter().map(|c| (c.rotation_matrix(), DVec3::from(c.translation))).collect()
}

/// Each group of `keypoints` that fits (see the module docs) with its point, triangulated from
/// `cams` as they are.
pub fn points(cams: &[Camera], keypoints: &Keypoints) -> Vec<(Group, DVec3)> {
    let pose = poses(cams);
    groups(cams, keypoints)
        .into_iter()
        .filter_map(|g| triangulate(cams, &pose, g.obs.clone()).map(|(x, obs)| (Group { obs, ..g }, x)))
        .collect()
}

/// The normalised pinhole coordinates whose distorted projection is pixel `px`: the camera's own
/// projection (`Projector::project`, the one formula of the rasterisers) inverted by fixed-point
/// steps, as OpenCV's `undistortPoints`; `None` where that does not settle to 0.01 px.
pub fn undistort(cam: &Camera, px: Vec2) -> Option<DVec2> {
    let mut id = cam.projector();
    (id.rot, id.trans) = (Mat3::IDENTITY, Vec3::ZERO);
    let f = id.f.as_dvec2();
    let (px, c) = (px.as_dvec2(), id.c.as_dvec2());
    let y0 = (px.y - c.y) / f.y;
    let mut xy = DVec2::new((px.x - c.x - id.skew as f64 * y0) / f.x, y0);
    for _ in 0..20 {
        let at = id.project(Vec3::new(xy.x as f32, xy.y as f32, 1.0))?.as_dvec2();
        let miss = px - at;
        if miss.length() < 0.01 {
            return Some(xy);
        }
        xy += miss / f;
    }
    None
}

/// Normalised projection of world point `x` by pose `(r, t)`, if it is in front.
pub fn project(pose: Pose, x: DVec3) -> Option<DVec2> {
    let q = pose.0 * x + pose.1;
    (q.z > crate::camera::NEAR as f64).then(|| DVec2::new(q.x / q.z, q.y / q.z))
}

/// The camera centre of pose `(r, t)` in world coordinates (as `Camera::centre`).
pub fn centre((r, t): Pose) -> DVec3 {
    -(r.transpose() * t)
}

/// The ray (origin, unit direction, world) through normalised image point `xy` of pose `pose`.
pub fn ray(pose: Pose, xy: DVec2) -> (DVec3, DVec3) {
    (centre(pose), (pose.0.transpose() * xy.extend(1.0)).normalize())
}

/// The point of one group's views (the worst left out while it misses by more than
/// [`OUTLIER_PX`] and 2 views remain), with the views kept; `None` where none fits.
pub fn triangulate(cams: &[Camera], pose: &[Pose], mut obs: Vec<Obs>) -> Option<(DVec3, Vec<Obs>)> {
    loop {
        let rays: Vec<(DVec3, DVec3)> = obs.iter().map(|o| ray(pose[o.cam], o.xy)).collect();
        let x = crate::geometry::nearest_point(&rays)?;
        let (worst, err) = obs.iter().enumerate().map(|(i, o)| (i, pixels(cams, pose, o, x))).max_by(|a, b| a.1.total_cmp(&b.1))?;
        if err <= OUTLIER_PX {
            return Some((x, obs));
        }
        if obs.len() <= 2 {
            return None;
        }
        obs.remove(worst);
    }
}

/// How far (pixels) `o` lies from where point `x` projects.
pub fn pixels(cams: &[Camera], pose: &[Pose], o: &Obs, x: DVec3) -> f64 {
    project(pose[o.cam], x).map_or(f64::INFINITY, |p| (p - o.xy).length() * cams[o.cam].matrix[0][0])
}

/// Every group's point ([`triangulate`]) with the views kept; groups that fit none are left out.
pub fn triangulate_all(cams: &[Camera], pose: &[Pose], groups: &[Group]) -> Vec<(DVec3, Vec<Obs>)> {
    groups.iter().filter_map(|g| triangulate(cams, pose, g.obs.clone())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undistort_inverts_the_projection() {
        let mut c = Camera::look_at("c0", 800, 600, 700.0, DVec3::new(3.0, 0.5, 1.6), DVec3::new(0.0, 0.0, 1.0));
        c.distortions = vec![-0.05, 0.01, 0.0005, -0.0003];
        let p = c.projector();
        for x in [Vec3::new(0.5, -0.6, 1.9), Vec3::new(-0.6, 0.6, 0.2), Vec3::ZERO] {
            let q = c.rotation_matrix() * x.as_dvec3() + DVec3::from(c.translation);
            let xy = undistort(&c, p.project(x).unwrap()).unwrap();
            assert!((xy - DVec2::new(q.x / q.z, q.y / q.z)).length() * 700.0 < 0.02, "{xy} for {x}");
        }
    }
}
