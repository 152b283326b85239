//! The camera pictures of the page: every `every`-th frame of each camera shrunk and compressed
//! (its image or video frame as JPEG; a capture of masks shows its silhouette, as PNG), with the
//! outline of the model's silhouette at the picture's size and the model's IoU with the observed
//! silhouette. The skeleton is not drawn into them: the page projects it, on every frame.

use super::scene::{Scene, ScenePicture};
use crate::body::BodyModel;
use crate::camera::Camera;
use crate::capture::Capture;
use crate::cpu::CpuBackend;
use crate::error::{Error, Result};
use crate::record::TrackResult;
use crate::silhouette::Bitmask;
use base64::Engine as _;
use rayon::prelude::*;
use std::collections::HashMap;

/// What [`add`] put into the scene.
pub(super) struct Added {
    pub frames: usize,
    pub every: usize,
    pub bytes: usize,
}

/// The grey of the observed silhouette in a capture of masks' pictures (the overlays' grey).
const MASK_GREY: u8 = crate::overlay::OBSERVED.0[0];

/// Adds the pictures, their outlines and IoUs, and the empty views, to `scene`'s frames.
pub(super) fn add(scene: &mut Scene, r: &TrackResult, cap: &Capture, model: &BodyModel, opts: &super::ViewOptions) -> Result<Added> {
    let index: HashMap<&str, usize> = cap.frame_names.iter().enumerate().map(|(f, n)| (n.as_str(), f)).collect();
    let at: Vec<usize> = r
        .frames
        .iter()
        .map(|f| {
            index.get(f.frame.as_str()).copied().ok_or_else(|| {
                Error::invalid(&cap.dir, format!("has no frame `{}` of the run (is it the capture the run tracked?)", f.frame))
            })
        })
        .collect::<Result<_>>()?;
    let sizes: Vec<(u32, u32)> = cap.cameras.iter().map(|c| picture_size(c, opts.picture_size)).collect();
    for (sc, &(w, h)) in scene.cameras.iter_mut().zip(&sizes) {
        (sc.picture_width, sc.picture_height) = (w, h);
    }
    for (sf, &f) in scene.frames.iter_mut().zip(&at) {
        sf.empty = cap.silhouettes.counts_known(f).map(empty_of);
    }
    let cpu = CpuBackend::new(model.clone(), &cap.cameras, r.pso);
    // The first frame has a picture at any spacing; its pictures tell what one frame costs, and
    // the default spacing keeps the take's under the budget.
    let mut first = Some(frame_pictures(cap, &cpu, &r.frames[0].pose, at[0], &sizes, opts.quality)?);
    let every = opts.every.unwrap_or_else(|| {
        let per_frame: usize = first.iter().flat_map(|f| &f.0).map(|p| p.src.len() + p.outline.len()).sum();
        (r.frames.len() * per_frame).div_ceil((opts.budget_mb * 1e6) as usize).max(1)
    });
    let (mut frames, mut bytes) = (0, 0);
    for k in (0..r.frames.len()).step_by(every) {
        let (pictures, iou, empty) = match first.take() {
            Some(f) => f,
            None => frame_pictures(cap, &cpu, &r.frames[k].pose, at[k], &sizes, opts.quality)?,
        };
        bytes += pictures.iter().map(|p| p.src.len() + p.outline.len()).sum::<usize>();
        frames += 1;
        let sf = &mut scene.frames[k];
        (sf.pictures, sf.iou, sf.empty) = (Some(pictures), Some(iou), Some(empty));
    }
    scene.picture_every = every;
    Ok(Added { frames, every, bytes })
}

/// The size of a camera's pictures: `longer` on the longer side at most (never enlarged), its
/// shape kept (a portrait camera's pictures are as small as a landscape one's).
fn picture_size(c: &Camera, longer: u32) -> (u32, u32) {
    let s = (longer as f64 / c.width.max(c.height) as f64).min(1.0);
    let side = |n: u32| ((n as f64 * s).round() as u32).max(1);
    (side(c.width), side(c.height))
}

fn empty_of(counts: Vec<u64>) -> Vec<u32> {
    counts.iter().enumerate().filter(|(_, &n)| n == 0).map(|(v, _)| v as u32).collect()
}

/// Frame `f`'s picture per camera with the outline of the model posed at `pose`, the model's IoU
/// per camera (`None` where the silhouette is empty), and the empty cameras.
fn frame_pictures(
    cap: &Capture,
    cpu: &CpuBackend,
    pose: &crate::body::skeleton::Pose,
    f: usize,
    sizes: &[(u32, u32)],
    quality: u8,
) -> Result<(Vec<ScenePicture>, Vec<Option<f64>>, Vec<u32>)> {
    let observed = cap.views(f)?;
    let model = cpu.render(pose);
    // Read one after another (a video is decoded in order); shrunk and encoded side by side.
    let pictures: Vec<Option<std::sync::Arc<image::RgbImage>>> =
        (0..cap.cameras.len()).map(|v| cap.picture(f, v)).collect::<Result<_>>()?;
    let out: Vec<ScenePicture> = (0..cap.cameras.len())
        .into_par_iter()
        .map(|v| {
            let (w, h) = sizes[v];
            let src = match &pictures[v] {
                Some(img) => jpeg_url(img, w, h, quality),
                None => mask_url(&observed[v], w, h),
            };
            ScenePicture { src, outline: outline(&model[v], w, h) }
        })
        .collect();
    let iou = observed.iter().zip(&model).map(|(o, m)| (o.count() > 0).then(|| m.iou(o))).collect();
    Ok((out, iou, empty_of(observed.iter().map(Bitmask::count).collect())))
}

fn jpeg_url(img: &image::RgbImage, w: u32, h: u32, quality: u8) -> String {
    let small = if (img.width(), img.height()) == (w, h) {
        img.clone()
    } else {
        image::imageops::resize(img, w, h, image::imageops::FilterType::Triangle)
    };
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality)
        .encode_image(&small)
        .expect("encoding a JPEG in memory cannot fail");
    format!("data:image/jpeg;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
}

/// A silhouette at `w` x `h` (each pixel the mask's at its centre), grey on black, as PNG.
fn mask_url(mask: &Bitmask, w: u32, h: u32) -> String {
    let img = image::GrayImage::from_fn(w, h, |x, y| image::Luma([if sample(mask, w, h, x, y) { MASK_GREY } else { 0 }]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).expect("encoding a PNG in memory cannot fail");
    format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(out.into_inner()))
}

/// Whether the picture pixel `(x, y)` of a `w` x `h` picture of `mask`'s camera is set: the mask's
/// pixel under its centre.
fn sample(mask: &Bitmask, w: u32, h: u32, x: u32, y: u32) -> bool {
    let mx = ((x as f64 + 0.5) * mask.width as f64 / w as f64) as u32;
    let my = ((y as f64 + 0.5) * mask.height as f64 / h as f64) as u32;
    mask.get(mx.min(mask.width - 1), my.min(mask.height - 1))
}

/// The outline of `mask` at `w` x `h`: its set pixels with a 4-neighbour unset or outside.
pub(super) fn outline_pixels(mask: &Bitmask, w: u32, h: u32) -> Vec<(u16, u16)> {
    let small: Vec<bool> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| sample(mask, w, h, x, y)).collect();
    let at = |x: i64, y: i64| x >= 0 && y >= 0 && x < w as i64 && y < h as i64 && small[(y * w as i64 + x) as usize];
    let mut out = Vec::new();
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            if at(x, y) && !(at(x - 1, y) && at(x + 1, y) && at(x, y - 1) && at(x, y + 1)) {
                out.push((x as u16, y as u16));
            }
        }
    }
    out
}

fn outline(mask: &Bitmask, w: u32, h: u32) -> String {
    let bytes: Vec<u8> = outline_pixels(mask, w, h).into_iter().flat_map(|(x, y)| [x.to_le_bytes(), y.to_le_bytes()]).flatten().collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_outline_is_the_border_of_the_shape() {
        // A 4x3 block in a 10x10 mask, at full size: its 10 border pixels, none inside.
        let mut m = Bitmask::new(10, 10);
        for y in 2..5 {
            m.set_span(y, 3, 7);
        }
        let px = outline_pixels(&m, 10, 10);
        assert_eq!(px.len(), 10, "{px:?}");
        assert!(!px.contains(&(4, 3)) && !px.contains(&(5, 3)), "the inside is not outline: {px:?}");
        assert!(px.contains(&(3, 2)) && px.contains(&(6, 4)));
        // At half size the block is 2 pixels wide: all outline.
        assert!(outline_pixels(&m, 5, 5).len() >= 2);
        assert!(outline_pixels(&Bitmask::new(10, 10), 5, 5).is_empty());
    }

    #[test]
    fn pictures_keep_the_cameras_shape_and_are_never_enlarged() {
        let c = Camera::look_at("c", 1920, 1080, 1000.0, glam::DVec3::new(3.0, 0.0, 1.0), glam::DVec3::ZERO);
        assert_eq!(picture_size(&c, 480), (480, 270));
        let small = Camera::look_at("c", 96, 80, 100.0, glam::DVec3::new(3.0, 0.0, 1.0), glam::DVec3::ZERO);
        assert_eq!(picture_size(&small, 480), (96, 80));
        let portrait = Camera::look_at("c", 1080, 1920, 1000.0, glam::DVec3::new(3.0, 0.0, 1.0), glam::DVec3::ZERO);
        assert_eq!(picture_size(&portrait, 480), (270, 480));
    }
}
