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
    /// The whole CPU twin (`segment::segment`) on one thread ...
    pub segment_s: f64,
    /// ... and per image with one image per thread on every thread at once (`threads`), as
    /// loading spreads a frame's views.
    pub segment_parallel_s: f64,
    pub threads: usize,
    /// The device stages (`vulkan::segment`), per image, one after another, where a Vulkan device
    /// was asked for: the device's name and the time, its upload and read-back included ...
    pub device: Option<(String, f64)>,
    /// ... and the device's time of each part (`vulkan::segment::TIMED_PARTS`) in the last run.
    pub device_parts: Vec<(String, f64)>,
}

/// The device stages on `img`: the device's name, the median time per picture (its upload and
/// read-back included) and the device's time of each part in the last run.
fn bench_device(
    opts: &crate::vulkan::ContextOptions,
    bg: &crate::segment::BackgroundModel,
    img: &image::RgbImage,
    cfg: &crate::segment::SegmentConfig,
    reps: usize,
) -> Result<(String, f64, Vec<f64>)> {
    use crate::vulkan::segment::{DeviceSegmenter, Output};
    let ctx = std::sync::Arc::new(crate::vulkan::Context::new(opts)?);
    let mut dev = DeviceSegmenter::new(ctx.clone(), std::sync::Arc::new(bg.clone()), cfg, Output::Host)?;
    let mut failed = None;
    let t = median(reps, || failed = dev.segment(img, None).err().or(failed.take()));
    if let Some(e) = failed {
        return Err(e);
    }
    Ok((ctx.info.name.clone(), t.as_secs_f64(), dev.part_times()?))
}

/// Measures segmentation on the first camera's first image, where the capture has images; on the
/// device `device` opens too, where given.
pub fn bench_segment(
    capture: &Capture,
    cfg: &crate::segment::SegmentConfig,
    reps: usize,
    device: Option<&crate::vulkan::ContextOptions>,
) -> Result<Option<SegmentBench>> {
    use crate::segment::{clean, components, difference, load_rgb, segment};
    use rayon::prelude::*;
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
    let segment_s = secs(median(reps, || drop(segment(&bg, &img, cfg, None))));
    let threads = rayon::current_num_threads();
    let all = median(reps.min(5), || (0..threads).into_par_iter().for_each(|_| drop(segment(&bg, &img, cfg, None))));
    let segment_parallel_s = secs(all) / threads as f64;
    let device = device.map(|opts| bench_device(opts, &bg, &img, cfg, reps)).transpose()?;
    let device_parts = device
        .as_ref()
        .map_or(Vec::new(), |d| crate::vulkan::segment::TIMED_PARTS.iter().map(|p| p.to_string()).zip(d.2.iter().copied()).collect());
    let device = device.map(|(name, s, _)| (name, s));
    Ok(Some(SegmentBench {
        width: cam.width,
        height: cam.height,
        decode_s,
        difference_s,
        morphology_s,
        components_s,
        background_s,
        segment_s,
        segment_parallel_s,
        threads,
        device,
        device_parts,
    }))
}

pub fn report_segment(b: &SegmentBench) -> String {
    let ms = |s: f64| s * 1e3;
    let mut out = format!(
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
    );
    out += &format!(
        "segmentation, whole, per image: {:.2} ms on one thread, {:.2} ms with {} images on {} threads at once",
        ms(b.segment_s),
        ms(b.segment_parallel_s),
        b.threads,
        b.threads
    );
    if let Some((name, s)) = &b.device {
        out += &format!("; on {name}: {:.2} ms (device / cpu at once: {:.2})", ms(*s), s / b.segment_parallel_s);
        let parts: Vec<String> = b.device_parts.iter().map(|(p, s)| format!("{p} {:.3} ms", ms(*s))).collect();
        out += &format!("\nsegmentation on the device, per part: {}", parts.join(", "));
    }
    out + "\n"
}
