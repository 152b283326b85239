//! The two vendored networks (`models/`, README there): embedded in the program, checked against
//! their SHA-256 when first loaded, optimised once by tract and shared by every thread.

use super::blazepose::{DETECTOR_SIDE, LANDMARKS, LANDMARK_SIDE};
use crate::error::{Error, Result};
use sha2::{Digest, Sha256};
use std::sync::{Arc, OnceLock};
use tract_onnx::prelude::*;

/// One vendored network: its file name, bytes and SHA-256.
pub struct Vendored {
    pub name: &'static str,
    pub bytes: &'static [u8],
    pub sha256: &'static str,
}

/// MediaPipe Pose's person detector (224 x 224 RGB in -1..1; 2254 anchors' boxes and scores).
pub const DETECTOR: Vendored = Vendored {
    name: "pose_detection.onnx",
    bytes: include_bytes!("models/pose_detection.onnx"),
    sha256: "13255d5110601b6a631e6b2145411a233b0564c023657ad2feb9f9c03f848805",
};

/// MediaPipe Pose's landmark network, "full" (256 x 256 RGB in 0..1; 39 landmarks, presence,
/// a 256 x 256 mask, heatmaps, world landmarks).
pub const LANDMARK: Vendored = Vendored {
    name: "pose_landmark_full.onnx",
    bytes: include_bytes!("models/pose_landmark_full.onnx"),
    sha256: "6f6b2c2e2d4016633bc3f62ee598daf76f1ac27972587603d3148b743ac810c9",
};

impl Vendored {
    /// The bytes, if their SHA-256 is the recorded one.
    pub fn checked(&self) -> Result<&'static [u8]> {
        let found = hex(&Sha256::digest(self.bytes));
        if found != self.sha256 {
            return Err(Error::Usage(format!(
                "the built-in detector's {} is damaged: SHA-256 {found}, expected {}",
                self.name, self.sha256
            )));
        }
        Ok(self.bytes)
    }
}

/// Lower-case hexadecimal.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

type Plan = Arc<TypedRunnableModel>;

/// Both networks, ready to run.
pub struct Networks {
    detector: Plan,
    landmark: Plan,
}

/// What the detector network gives for one picture: 12 box values and one score logit per
/// anchor.
pub struct DetectorOut {
    pub boxes: Vec<f32>,
    pub scores: Vec<f32>,
}

/// What the landmark network gives for one square.
pub struct LandmarkOut {
    /// 5 values per landmark ([`LANDMARKS`]), in the input's pixels.
    pub raw: Vec<f32>,
    /// The probability that a person is in the square.
    pub presence: f32,
    /// The person mask's logits, `LANDMARK_SIDE` squared, row-major.
    pub mask: Vec<f32>,
}

impl Networks {
    /// The networks, loaded and checked on first use (about half a second), then shared.
    pub fn get() -> Result<&'static Networks> {
        static NETWORKS: OnceLock<std::result::Result<Networks, String>> = OnceLock::new();
        NETWORKS.get_or_init(|| Networks::load().map_err(|e| e.to_string())).as_ref().map_err(|e| Error::Usage(e.clone()))
    }

    fn load() -> Result<Networks> {
        let plan = |v: &Vendored, side: usize| -> Result<Plan> {
            let bytes = v.checked()?;
            let fail = |e: TractError| Error::Usage(format!("the built-in detector's {}: {e:#}", v.name));
            let model = tract_onnx::onnx()
                .model_for_read(&mut std::io::Cursor::new(bytes))
                .and_then(|m| m.with_input_fact(0, f32::fact([1, side, side, 3]).into()))
                .and_then(|m| m.into_optimized())
                .and_then(|m| m.into_runnable())
                .map_err(fail)?;
            Ok(model)
        };
        Ok(Networks { detector: plan(&DETECTOR, DETECTOR_SIDE)?, landmark: plan(&LANDMARK, LANDMARK_SIDE)? })
    }

    /// The detector on one letterboxed picture (NHWC, -1..1).
    pub fn detect(&self, input: Vec<f32>) -> Result<DetectorOut> {
        let out = run(&self.detector, input, DETECTOR_SIDE)?;
        Ok(DetectorOut { boxes: values(&out[0])?, scores: values(&out[1])? })
    }

    /// The landmark network on one square (NHWC, 0..1).
    pub fn landmarks(&self, input: Vec<f32>) -> Result<LandmarkOut> {
        let out = run(&self.landmark, input, LANDMARK_SIDE)?;
        let raw = values(&out[0])?;
        let presence = values(&out[1])?.first().copied().unwrap_or(0.0);
        let mask = values(&out[2])?;
        if raw.len() != 5 * LANDMARKS || mask.len() != LANDMARK_SIDE * LANDMARK_SIDE {
            return Err(Error::Usage(format!("the landmark network gave {} landmark values and {} mask values", raw.len(), mask.len())));
        }
        Ok(LandmarkOut { raw, presence, mask })
    }
}

fn run(plan: &Plan, input: Vec<f32>, side: usize) -> Result<TVec<TValue>> {
    let fail = |e: TractError| Error::Usage(format!("the built-in detector: {e:#}"));
    let t = Tensor::from_shape(&[1, side, side, 3], &input).map_err(fail)?;
    plan.run(tvec!(t.into())).map_err(fail)
}

fn values(v: &TValue) -> Result<Vec<f32>> {
    let view = v.to_plain_array_view::<f32>().map_err(|e| Error::Usage(format!("the built-in detector: {e:#}")))?;
    Ok(view.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vendored_files_are_the_recorded_ones_and_a_changed_byte_is_refused() {
        assert!(DETECTOR.checked().is_ok() && LANDMARK.checked().is_ok());
        let mut bytes = DETECTOR.bytes.to_vec();
        bytes[1000] ^= 1;
        let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        let bad = Vendored { bytes: leaked, ..DETECTOR };
        let e = bad.checked().unwrap_err().to_string();
        assert!(e.contains("damaged") && e.contains("pose_detection.onnx"), "{e}");
    }
}
