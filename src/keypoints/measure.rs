//! The subject's proportions measured from 2-D keypoints: each frame's joints triangulated from
//! the views that saw them (`keypoints::triangulate`), and each of [`MEASURES`] (the limbs'
//! bones, the shoulders' and the hips' widths, the trunk) the median over the frames that saw
//! both its ends, the two sides pooled. `track --keypoints` builds the body from them where no
//! body file is given (as Pose2Sim scales its OpenSim model from the triangulated keypoints): the
//! adult default with each measured field set so that the T-pose's distance is the measured one.
//!
//! The silhouettes tell proportions poorly (a long leg a little bent covers much of what a short
//! one straight does); the keypoints measure them. What they measure is the detector's joints:
//! a detector whose hips or shoulders sit elsewhere than ours gives widths and a trunk of its own.

use crate::body::joints::{Source, L, R};
use crate::body::skeleton::{t_pose, Skeleton};
use crate::body::BodyDims;
use crate::keypoints::Keypoints;
use std::collections::HashMap;

/// One body field and the distances between two keypoints that measure it (every listed pair of
/// every frame is one sample).
#[derive(Debug, Clone, Copy)]
pub struct Measure {
    pub field: &'static str,
    pub spans: &'static [(Source, Source)],
}

use Source::{Joint, Mid};
// L and R: shoulder, elbow, wrist, hip, knee, ankle.
const MID_SHOULDERS: Source = Mid(L[0], R[0]);
const MID_HIPS: Source = Mid(L[3], R[3]);

/// What is measured, in this order (each span's T-pose distance depends on its own field alone).
pub const MEASURES: [Measure; 7] = [
    Measure { field: "upper_arm", spans: &[(Joint(L[0]), Joint(L[1])), (Joint(R[0]), Joint(R[1]))] },
    Measure { field: "forearm", spans: &[(Joint(L[1]), Joint(L[2])), (Joint(R[1]), Joint(R[2]))] },
    Measure { field: "thigh", spans: &[(Joint(L[3]), Joint(L[4])), (Joint(R[3]), Joint(R[4]))] },
    Measure { field: "shank", spans: &[(Joint(L[4]), Joint(L[5])), (Joint(R[4]), Joint(R[5]))] },
    Measure { field: "clavicle", spans: &[(Joint(L[0]), Joint(R[0]))] },
    Measure { field: "hip_half_width", spans: &[(Joint(L[3]), Joint(R[3]))] },
    Measure { field: "torso_length", spans: &[(MID_SHOULDERS, MID_HIPS)] },
];

/// A field needs this many samples to be measured.
pub const MIN_SAMPLES: usize = 10;
/// A measured field this far from the default body's (as a ratio) is not used: keypoints that
/// disagree with an adult's proportions that much are of something else, or of a bad calibration.
pub const RATIOS: std::ops::RangeInclusive<f32> = 0.7..=1.4;

/// One field's measurement.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measured {
    pub field: String,
    /// Samples (frames times spans) with both ends triangulated.
    pub samples: usize,
    /// The median distance (metres).
    pub distance_m: f32,
    /// The field's value before and after (metres; the same where not used).
    pub before_m: f32,
    pub after_m: f32,
    /// False where there were too few samples or the value was outside [`RATIOS`].
    pub used: bool,
}

/// `base` with the fields of [`MEASURES`] measured from `keypoints` (`[frame][camera]`, in
/// `cams`' order), and what each measurement gave.
pub fn measure(base: BodyDims, cams: &[crate::camera::Camera], keypoints: &Keypoints) -> (BodyDims, Vec<Measured>) {
    // Each frame's triangulated joints.
    let mut at: HashMap<(usize, usize), glam::DVec3> = HashMap::new();
    for (g, x) in crate::keypoints::triangulate::points(cams, keypoints) {
        if g.a == g.b {
            at.insert((g.frame, g.a as usize), x);
        }
    }
    let point = |f: usize, s: Source| match s {
        Joint(j) => at.get(&(f, j)).copied(),
        Mid(a, b) => Some((*at.get(&(f, a))? + *at.get(&(f, b))?) / 2.0),
    };
    let mut dims = base;
    let mut out = Vec::new();
    for m in MEASURES {
        let mut d: Vec<f64> = (0..keypoints.frames.len())
            .flat_map(|f| m.spans.iter().filter_map(move |&(a, b)| Some((point(f, a)?, point(f, b)?))))
            .map(|(a, b)| a.distance(b))
            .collect();
        d.sort_by(f64::total_cmp);
        let before = field(&dims, m.field);
        let distance = d.get(d.len() / 2).copied().unwrap_or(f64::NAN) as f32;
        let after = (d.len() >= MIN_SAMPLES).then(|| solve(&dims, &m, distance)).flatten().filter(|v| RATIOS.contains(&(v / before)));
        if let Some(v) = after {
            dims = dims.with_scaled(&[m.field], v / before);
        }
        out.push(Measured {
            field: m.field.to_string(),
            samples: d.len(),
            distance_m: distance,
            before_m: before,
            after_m: after.unwrap_or(before),
            used: after.is_some(),
        });
    }
    (dims, out)
}

/// One line per field for the user.
pub fn describe(measured: &[Measured]) -> Vec<String> {
    measured
        .iter()
        .map(|m| {
            if m.used {
                format!("{}: {:.3} -> {:.3} m ({} samples)", m.field, m.before_m, m.after_m, m.samples)
            } else {
                format!("{}: kept at {:.3} m ({} samples, median {:.3} m)", m.field, m.before_m, m.samples, m.distance_m)
            }
        })
        .collect()
}

/// The T-pose distance of `m`'s first span with the body `dims`.
fn span(dims: &BodyDims, m: &Measure) -> f32 {
    let j = Skeleton::new(*dims).joints(&t_pose(dims));
    let p = |s: Source| match s {
        Joint(i) => j[i],
        Mid(a, b) => (j[a] + j[b]) / 2.0,
    };
    p(m.spans[0].0).distance(p(m.spans[0].1))
}

/// The value of `m.field` whose T-pose distance over `m`'s first span is `distance` (`None` where
/// the field does not move it): the distance is affine in the field, so one secant step solves it.
fn solve(dims: &BodyDims, m: &Measure, distance: f32) -> Option<f32> {
    let v0 = field(dims, m.field);
    let (d0, d1) = (span(dims, m), span(&dims.with_scaled(&[m.field], 1.1), m));
    let slope = (d1 - d0) / (0.1 * v0);
    (slope.abs() > 1e-3 && distance.is_finite()).then(|| v0 + (distance - d0) / slope)
}

/// The body field named `name` (metres).
fn field(dims: &BodyDims, name: &str) -> f32 {
    let v = toml::Value::try_from(dims).expect("BodyDims serialises");
    v.get(name).and_then(toml::Value::as_float).unwrap_or_else(|| panic!("`{name}` is a body field")) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_measure_solves_its_field_for_a_distance() {
        let d = BodyDims::default();
        for m in MEASURES {
            for want in [0.8 * span(&d, &m), 1.2 * span(&d, &m)] {
                let v = solve(&d, &m, want).unwrap_or_else(|| panic!("{} does not move its span", m.field));
                let e = d.with_scaled(&[m.field], v / field(&d, m.field));
                assert!((span(&e, &m) - want).abs() < 1e-4, "{}: {} for {want}", m.field, span(&e, &m));
                // Every other measure's span stays.
                for o in MEASURES.iter().filter(|o| o.field != m.field) {
                    assert!((span(&e, o) - span(&d, o)).abs() < 1e-6, "{} moves {}", m.field, o.field);
                }
            }
        }
    }

    /// Keypoints of `frames` random poses of `truth`, seen by a 6-camera studio as a detector
    /// with the default faults (3 px of noise, 5 % confident outliers, 5 % of pairs swapped).
    fn detected(truth: BodyDims, frames: usize, noise: crate::synth::keypoints::KeypointNoise) -> (Vec<crate::camera::Camera>, Keypoints) {
        use crate::body::skeleton::{DOFS, NUM_DOFS};
        use crate::keypoints::read;
        use crate::synth::keypoints::{detect, seed};
        let cams = crate::synth::studio_rig(6, 640, 480);
        let skel = Skeleton::new(truth);
        let mut rng = rand_mt::Mt19937GenRand32::new(3);
        let frames = (0..frames)
            .map(|f| {
                let mut pose = t_pose(&truth);
                // The clavicles and hip roots stay as in the T-pose, which the widths and the
                // trunk are measured in.
                for i in (3..NUM_DOFS).filter(|&i| !DOFS[i].name.contains("clavicle") && !DOFS[i].name.contains("hip_root")) {
                    let reach = if i < 6 { 0.2 } else { 0.6 };
                    let (lo, hi) = (DOFS[i].lo.max(-reach), DOFS[i].hi.min(reach));
                    pose[i] = lo + (hi - lo) * crate::pso::rng::unit(&mut rng);
                }
                let joints = skel.joints(&pose);
                // Read back as a keypoint file's person is.
                cams.iter().enumerate().map(|(v, cam)| read::person(&detect(cam, &joints, noise, seed(1, f, v))).unwrap().1).collect()
            })
            .collect();
        (cams, Keypoints { frames })
    }

    #[test]
    fn measures_a_subject_of_other_proportions_through_a_detectors_faults() {
        use crate::synth::keypoints::KeypointNoise;
        let base = BodyDims::default();
        let truth = base
            .with_scaled(&["thigh"], 0.9)
            .with_scaled(&["shank"], 0.86)
            .with_scaled(&["upper_arm"], 1.08)
            .with_scaled(&["clavicle"], 0.85)
            .with_scaled(&["hip_half_width"], 1.15)
            .with_scaled(&["torso_length"], 1.06);
        // Exact keypoints: exact lengths. A detector's faults: within 1 cm (measured: the arms
        // and shanks 5 mm long, the noise of both ends adding to their distance; the rest
        // within 4 mm).
        let exact = KeypointNoise { sigma_px: 0.0, outliers: 0.0, swaps: 0.0 };
        for (noise, within) in [(exact, 1e-4), (KeypointNoise::default(), 0.01)] {
            let (cams, kp) = detected(truth, 20, noise);
            let (got, measured) = measure(base, &cams, &kp);
            assert_eq!(measured.len(), MEASURES.len());
            for m in &measured {
                let want = field(&truth, &m.field);
                assert!(m.used && m.samples >= 20 && (m.after_m - want).abs() < within, "{noise:?}: {m:?}, truth {want}");
                assert!((field(&got, &m.field) - m.after_m).abs() < 1e-6, "{m:?}");
            }
            assert!(describe(&measured)[0].starts_with("upper_arm: 0.290 -> 0.31"), "{:?}", describe(&measured));
        }
    }

    #[test]
    fn too_few_samples_or_an_unlikely_size_keep_the_default() {
        let base = BodyDims::default();
        let (cams, kp) = detected(base, 4, Default::default());
        let (got, measured) = measure(base, &cams, &kp);
        assert!(measured.iter().all(|m| !m.used && m.samples < MIN_SAMPLES), "{measured:?}");
        assert_eq!(got, base);
        assert!(describe(&measured)[0].contains("kept at"), "{:?}", describe(&measured));
        // Keypoints of a body twice as long in the arms: not an adult's proportions.
        let (cams, kp) = detected(base.with_scaled(&["upper_arm"], 2.0), 20, Default::default());
        let (got, measured) = measure(base, &cams, &kp);
        assert!(!measured[0].used && measured[0].distance_m > 0.5, "{:?}", measured[0]);
        assert_eq!(got.upper_arm, base.upper_arm);
    }
}
