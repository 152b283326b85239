//! Where a keypoint detector saw the person, as an area of the picture to keep out of a
//! background learnt from the recording (`BackgroundModel::from_recording`).
//!
//! A subject who stays on one spot (on a treadmill, say) covers the same pixels in most frames,
//! and a background made of the frames' most common colour takes his trunk for the wall. Left
//! out where the detector puts him, each pixel's background comes from the frames where he is
//! elsewhere, and a pixel he covers in every frame is filled from the background around it
//! (`fill`). The area is drawn generously (a capsule per bone, the trunk filled, a disc for the
//! head and each hand and foot): leaving out too much only costs free frames, leaving out too
//! little keeps him in the background.

use crate::error::{Error, Result};
use crate::export::markers::{L, R};
use crate::keypoints::{read, ViewKeypoints, SIGMA_FRACTION};
use crate::silhouette::Bitmask;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A bone's capsule radius, as a fraction of the person's size in the view (the diagonal of the
/// box around the keypoints). A limb's true half-width is about 0.03 of it. Chosen on the
/// Pose2Sim demo (masks' IoU against MediaPipe's segmentation, mean over the four cameras: 0.712
/// at 0.03, 0.748 at 0.05, 0.737 at 0.08) and the synthetic clips of `benches/background.sh`
/// (BENCHMARKS.md, "The detected person left out of the background").
pub const BONE_RADIUS: f32 = 0.05;

/// The bones drawn: upper and lower arms and legs (left, then right), across the shoulders and
/// the hips, and the trunk's sides and diagonals.
const BONES: [(usize, usize); 14] = [
    (L[0], L[1]),
    (L[1], L[2]),
    (R[0], R[1]),
    (R[1], R[2]),
    (L[3], L[4]),
    (L[4], L[5]),
    (R[3], R[4]),
    (R[4], R[5]),
    (L[0], R[0]),
    (L[3], R[3]),
    (L[0], L[3]),
    (R[0], R[3]),
    (L[0], R[3]),
    (R[0], L[3]),
];

/// The area of the picture (`width` x `height`) where `view`'s person is; empty for a view
/// without a detection.
pub fn body_area(view: &ViewKeypoints, width: u32, height: u32) -> Bitmask {
    let mut m = Bitmask::new(width, height);
    if view.points.len() < 2 {
        return m;
    }
    let r = BONE_RADIUS * view.sigma2.sqrt() / SIGMA_FRACTION;
    let at = |j: usize| view.points.iter().find(|p| p.a as usize == j && p.b as usize == j).map(|p| [p.x, p.y]);
    let mut capsules: Vec<([f32; 2], [f32; 2], f32)> = Vec::new();
    for (a, b) in BONES {
        if let (Some(p), Some(q)) = (at(a), at(b)) {
            capsules.push((p, q, r));
        }
    }
    // Hands and feet reach past the wrists and ankles.
    for j in [L[2], R[2], L[5], R[5]] {
        if let Some(p) = at(j) {
            capsules.push((p, p, 1.5 * r));
        }
    }
    if let (Some(ls), Some(rs), Some(lh), Some(rh)) = (at(L[0]), at(R[0]), at(L[3]), at(R[3])) {
        // The trunk, filled by rungs from the shoulders down to the hips.
        for k in 0..=8 {
            let t = k as f32 / 8.0;
            capsules.push((lerp(ls, lh, t), lerp(rs, rh, t), r));
        }
        // The head: beyond the shoulders by about half the trunk (most layouts have no head top).
        let (s, h) = (lerp(ls, rs, 0.5), lerp(lh, rh, 0.5));
        capsules.push((s, lerp(s, h, -0.45), 1.6 * r));
    }
    for (p, q, r) in capsules {
        fill_capsule(&mut m, p, q, r);
    }
    m
}

fn lerp(a: [f32; 2], b: [f32; 2], t: f32) -> [f32; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Sets the pixels (centres) within `r` of the segment `p`-`q`.
fn fill_capsule(m: &mut Bitmask, p: [f32; 2], q: [f32; 2], r: f32) {
    let (w, h) = (m.width as f32, m.height as f32);
    let lo = [p[0].min(q[0]) - r, p[1].min(q[1]) - r];
    let hi = [p[0].max(q[0]) + r, p[1].max(q[1]) + r];
    if !(r.is_finite() && hi[0] >= 0.0 && hi[1] >= 0.0 && lo[0] < w && lo[1] < h) {
        return;
    }
    let (x0, x1) = (lo[0].max(0.0) as u32, hi[0].min(w - 1.0) as u32);
    let (y0, y1) = (lo[1].max(0.0) as u32, hi[1].min(h - 1.0) as u32);
    let d = [q[0] - p[0], q[1] - p[1]];
    let dd = d[0] * d[0] + d[1] * d[1];
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (u, v) = (x as f32 + 0.5 - p[0], y as f32 + 0.5 - p[1]);
            let t = if dd > 0.0 { ((u * d[0] + v * d[1]) / dd).clamp(0.0, 1.0) } else { 0.0 };
            let (e, f) = (u - t * d[0], v - t * d[1]);
            if e * e + f * f <= r * r {
                m.set(x, y);
            }
        }
    }
}

/// One camera's detections for the background: its keypoint files by frame number.
#[derive(Debug, Clone)]
pub struct PersonHints {
    files: HashMap<i64, PathBuf>,
}

impl PersonHints {
    /// Camera `name`'s files in the keypoint folder `dir` (`<name>/` or `<name>_json/`, as
    /// `--keypoints` reads them); `None` where the folder has none for this camera.
    pub fn for_camera(dir: &Path, name: &str) -> Result<Option<PersonHints>> {
        if !dir.is_dir() {
            return Err(Error::invalid(dir, "no such keypoint folder"));
        }
        read::camera_folder(dir, name).map(|f| Ok(PersonHints { files: read::files_by_number(&f)? })).transpose()
    }

    /// The person's area in frame `number` (`width` x `height`); `None` where that frame has no
    /// file or no person in it.
    pub fn area(&self, number: i64, width: u32, height: u32) -> Result<Option<Bitmask>> {
        let Some(path) = self.files.get(&number) else { return Ok(None) };
        let (view, _) = read::read_file(path)?;
        Ok((!view.points.is_empty()).then(|| body_area(&view, width, height)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keypoints::Point;

    fn view(points: &[(usize, f32, f32)]) -> ViewKeypoints {
        let points = points.iter().enumerate().map(|(i, &(j, x, y))| Point { a: j as u32, b: j as u32, mirror: i as u32, x, y, w: 1.0 }).collect();
        // A person 100 px across: capsules of radius 5.
        ViewKeypoints { points, sigma2: (SIGMA_FRACTION * 100.0).powi(2) }
    }

    #[test]
    fn an_arm_is_a_capsule_and_the_trunk_is_filled() {
        let v = view(&[(L[0], 20.0, 20.0), (L[1], 20.0, 60.0), (R[0], 60.0, 20.0), (L[3], 25.0, 80.0), (R[3], 55.0, 80.0)]);
        let m = body_area(&v, 100, 120);
        // Along the upper arm, within 5 px of it, and not beyond.
        assert!(m.get(20, 40) && m.get(24, 40) && m.get(16, 40) && !m.get(13, 40));
        // Inside the trunk, far from any bone's line.
        assert!(m.get(40, 50));
        // The head above the shoulders' middle (45 % of the trunk's 60 px up from y = 20).
        assert!(m.get(40, 0) && !m.get(40, 119));
        // An empty view leaves nothing out; a capsule outside the picture sets nothing.
        assert_eq!(body_area(&ViewKeypoints::default(), 100, 120).count(), 0);
        assert_eq!(body_area(&view(&[(L[0], -500.0, -500.0), (L[1], -400.0, -500.0)]), 100, 120).count(), 0);
    }
}
