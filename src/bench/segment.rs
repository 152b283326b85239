//! Loading a capture from its images, part by part, per camera image.

use super::median;
use crate::capture::Capture;
use crate::Result;
use std::time::Duration;

/// Single-threaded time per camera image of each part of loading a capture from its images.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SegmentBench {
    pub width: u32,
    pub height: u32,
    /// Reading and decoding one image file.
    pub decode_s: f64,
    /// The colour distance to the lit background ([`crate::segment::difference`]).
    pub difference_s: f64,
    /// Opening and closing.
    pub morphology_s: f64,
    /// Connected components and the filter.
    pub components_s: f64,
    /// Learning one camera's background model from its plates (once per run).
    pub background_s: f64,
}

/// Measures segmentation on the first camera's first image, where the capture has images.
pub fn bench_segment(capture: &Capture, cfg: &crate::segment::SegmentConfig, reps: usize) -> Result<Option<SegmentBench>> {
    use crate::segment::{clean, components, difference, load_rgb};
    let Some(images) = &capture.images else { return Ok(None) };
    let (cam, path) = (&capture.cameras[0], &images[0][0]);
    let secs = |d: Duration| d.as_secs_f64();
    let mut bg = None;
    let background_s = secs(median(reps.min(3), || bg = Some(crate::capture::background_model(&capture.dir, cam))));
    let bg = bg.expect("measured at least once")?;
    let img = load_rgb(path)?;
    let decode_s = secs(median(reps, || drop(load_rgb(path))));
    let raw = difference(&bg, &img, cfg, None);
    let difference_s = secs(median(reps, || drop(difference(&bg, &img, cfg, None))));
    let cleaned = clean(&raw, cfg);
    let morphology_s = secs(median(reps, || drop(clean(&raw, cfg))));
    let components_s = secs(median(reps, || drop(components::keep_large(&cleaned, cfg.min_component))));
    Ok(Some(SegmentBench { width: cam.width, height: cam.height, decode_s, difference_s, morphology_s, components_s, background_s }))
}

pub fn report_segment(b: &SegmentBench) -> String {
    let ms = |s: f64| s * 1e3;
    format!(
        "segmentation, per {}x{} image on one thread: decode {:.2} ms, difference {:.2} ms, morphology {:.2} ms, components {:.2} ms \
         (segmenting / decoding: {:.2}); background model {:.1} ms per camera, once\n",
        b.width,
        b.height,
        ms(b.decode_s),
        ms(b.difference_s),
        ms(b.morphology_s),
        ms(b.components_s),
        (b.difference_s + b.morphology_s + b.components_s) / b.decode_s,
        ms(b.background_s)
    )
}
