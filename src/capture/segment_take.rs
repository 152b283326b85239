//! `segment` start to finish: a capture's images or videos segmented, the masks written
//! ([`super::write::write_masks`]), and where the capture has masks of its own, how well the
//! segmentation agrees with them.

use super::{Capture, LoadOptions, Source, IMAGES, SILHOUETTES};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A finished segmentation.
pub struct Segmented {
    pub frames: usize,
    pub cameras: usize,
    /// Seconds to load (decode and segment) the capture, and the masks written.
    pub seconds: f64,
    pub masks: usize,
    /// The foreground's mean share of the pixels.
    pub foreground: f64,
    /// Against the capture's own masks, where it has them and they are not `out`.
    pub agreement: Option<Agreement>,
}

/// The IoU of the segmented masks with a capture's own.
pub struct Agreement {
    pub reference: PathBuf,
    pub mean: f64,
    pub worst: f64,
    /// Per camera (by name), the mean: a camera whose masks go wrong shows by name.
    pub per_camera: Vec<(String, f64)>,
}

/// The pictures `segment` reads in `capture_dir`: its images if it has them, else its videos.
pub fn pictures_of(capture_dir: &Path) -> Source {
    if capture_dir.join(IMAGES).is_dir() {
        Source::Images
    } else {
        Source::Videos
    }
}

/// Segments the capture in `capture_dir` (its images if it has them, else its videos) as `load`
/// asks (its `source` is set here) into `out`, replacing an earlier `segment`'s masks only with
/// `replace`; the masks' record keeps the settings and whose keypoints were left out.
pub fn segment_take(capture_dir: &Path, out: &Path, load: &LoadOptions, replace: bool) -> Result<Segmented> {
    let opts = LoadOptions { source: pictures_of(capture_dir), ..load.clone() };
    let start = std::time::Instant::now();
    let capture = Capture::load_with(capture_dir, &opts)?;
    let seconds = start.elapsed().as_secs_f64();
    let mut settings = toml::to_string(&opts.segment).map_err(|e| Error::Usage(format!("segmentation settings: {e}")))?;
    if let Some(k) = &opts.person {
        settings.push_str(&format!("person = {}\n", toml::Value::String(k.display().to_string())));
    }
    let reference = capture_dir.join(SILHOUETTES);
    let agreement = match reference.is_dir() && reference != out {
        true => Some(agreement(&capture, &Capture::load_with(capture_dir, &LoadOptions { source: Source::Masks, ..opts })?, reference)?),
        false => None,
    };
    let masks = super::write::write_masks(&capture, out, replace, &settings)?;
    let pixels: f64 = capture.cameras.iter().map(|c| c.width as f64 * c.height as f64).sum();
    let n = capture.num_frames();
    // Every frame was segmented for its mask: the counts are known.
    let mut foreground = 0.0;
    for f in 0..n {
        foreground += capture.silhouettes.counts(f)?.iter().sum::<u64>() as f64 / pixels / n as f64;
    }
    Ok(Segmented { frames: n, cameras: capture.cameras.len(), seconds, masks, foreground, agreement })
}

/// Per camera and over all views, the IoU of `segmented`'s silhouettes with `masks`'.
fn agreement(segmented: &Capture, masks: &Capture, reference: PathBuf) -> Result<Agreement> {
    let mut per_cam = vec![Vec::new(); segmented.cameras.len()];
    for f in 0..segmented.num_frames() {
        for (c, (s, m)) in segmented.views(f)?.iter().zip(masks.views(f)?.iter()).enumerate() {
            per_cam[c].push(s.iou(m));
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let all: Vec<f64> = per_cam.concat();
    let per_camera = segmented.cameras.iter().zip(&per_cam).map(|(c, v)| (c.name.clone(), mean(v))).collect();
    Ok(Agreement { reference, mean: mean(&all), worst: all.iter().copied().fold(1.0, f64::min), per_camera })
}
