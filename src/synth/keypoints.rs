//! Synthetic 2-D keypoints: what a keypoint detector would report of the ground truth, with its
//! faults. Each joint's projection is moved by Gaussian noise; some keypoints are confident
//! outliers anywhere in the picture; in some views a left/right pair is swapped (the detector's
//! commonest mistake). Written in HALPE_26 order (Pose2Sim's default), face and feet not found.

use crate::camera::Camera;
use crate::keypoints::Layout;
use crate::pso::rng::{stream_seed, unit};
use glam::Vec3;
use rand_mt::Mt19937GenRand32;

/// A detector's faults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KeypointNoise {
    /// Standard deviation of the position noise, in pixels.
    pub sigma_px: f32,
    /// Probability that a keypoint is an outlier: anywhere in the picture, confidently.
    pub outliers: f32,
    /// Probability, per view and left/right pair, that the pair is swapped.
    pub swaps: f32,
}

impl Default for KeypointNoise {
    fn default() -> Self {
        KeypointNoise { sigma_px: 3.0, outliers: 0.05, swaps: 0.05 }
    }
}

impl KeypointNoise {
    pub fn validate(&self) -> Result<(), String> {
        let ok = (0.0..=1000.0).contains(&self.sigma_px) && (0.0..=1.0).contains(&self.outliers) && (0.0..=1.0).contains(&self.swaps);
        if ok {
            Ok(())
        } else {
            Err(format!("keypoint noise {self:?}: sigma 0 to 1000 px, outliers and swaps 0 to 1"))
        }
    }
}

/// A standard normal variate (Box-Muller).
fn normal(rng: &mut Mt19937GenRand32) -> f32 {
    let (u, v) = (unit(rng).max(1e-7), unit(rng));
    (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
}

/// The HALPE_26 `pose_keypoints_2d` of `joints` seen by `cam` (`seed` per frame and view).
pub fn detect(cam: &Camera, joints: &[Vec3], noise: KeypointNoise, seed: u32) -> Vec<f64> {
    let layout = Layout::Halpe26;
    let mut rng = Mt19937GenRand32::new(seed);
    let pr = cam.projector();
    let mut out = vec![0.0f64; 3 * layout.count()];
    let slots = layout.slots();
    let mut at: Vec<(usize, [f32; 3])> = Vec::new();
    for (k, _, src) in &slots {
        let p = match *src {
            crate::body::joints::Source::Joint(j) => joints[j],
            crate::body::joints::Source::Mid(a, b) => (joints[a] + joints[b]) * 0.5,
        };
        let Some(uv) = pr.project(p) else { continue };
        let mut x = uv.x + noise.sigma_px * normal(&mut rng);
        let mut y = uv.y + noise.sigma_px * normal(&mut rng);
        let mut c = 0.7 + 0.3 * unit(&mut rng);
        if unit(&mut rng) < noise.outliers {
            x = unit(&mut rng) * cam.width as f32;
            y = unit(&mut rng) * cam.height as f32;
            c = 0.5 + 0.5 * unit(&mut rng);
        }
        at.push((*k, [x, y, c]));
    }
    // Swap the left and right keypoints of a pair (slots come as left, right of each kind).
    let mut value: std::collections::HashMap<usize, [f32; 3]> = at.into_iter().collect();
    for pair in slots[..12].chunks(2) {
        let (l, r) = (pair[0].0, pair[1].0);
        if unit(&mut rng) < noise.swaps {
            if let (Some(a), Some(b)) = (value.get(&l).copied(), value.get(&r).copied()) {
                value.insert(l, b);
                value.insert(r, a);
            }
        }
    }
    for (k, v) in value {
        out[3 * k..3 * k + 3].copy_from_slice(&[v[0] as f64, v[1] as f64, v[2] as f64]);
    }
    out
}

/// The seed of frame `f`'s keypoints in view `v`.
pub fn seed(base: u32, f: usize, v: usize) -> u32 {
    stream_seed(base, f as u32, 1002, v as u32, 0)
}

/// The JSON file of one frame and view, as OpenPose and Pose2Sim write it.
pub fn json(values: &[f64]) -> String {
    serde_json::json!({"version": 1.3, "people": [{"person_id": [-1], "pose_keypoints_2d": values}]}).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noiseless_keypoints_read_back_onto_the_joints() {
        let cam = Camera::look_at("c", 640, 480, 500.0, glam::DVec3::new(0.0, -4.0, 1.0), glam::DVec3::new(0.0, 0.0, 1.0));
        let joints: Vec<Vec3> = (0..21).map(|j| Vec3::new((j as f32 - 10.0) * 0.05, 0.0, 0.2 + j as f32 * 0.07)).collect();
        let clean = KeypointNoise { sigma_px: 0.0, outliers: 0.0, swaps: 0.0 };
        let (_, view, layout) = crate::keypoints::read::person(&detect(&cam, &joints, clean, 1)).unwrap();
        assert_eq!(layout, Layout::Halpe26);
        assert_eq!(view.points.len(), 15);
        let pr = cam.projector();
        let term = crate::cpu::keypoints::keypoint_term(&pr, &joints, &view);
        assert!((term - 1.0).abs() < 1e-5, "{term}");
        // Every pair swapped: the term does not change.
        let swapped = KeypointNoise { swaps: 1.0, ..clean };
        let (_, view, _) = crate::keypoints::read::person(&detect(&cam, &joints, swapped, 1)).unwrap();
        assert!((crate::cpu::keypoints::keypoint_term(&pr, &joints, &view) - 1.0).abs() < 1e-5);
        // Noise lowers it.
        let (_, view, _) = crate::keypoints::read::person(&detect(&cam, &joints, KeypointNoise::default(), 1)).unwrap();
        assert!(crate::cpu::keypoints::keypoint_term(&pr, &joints, &view) < 0.999);
    }
}
