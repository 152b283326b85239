//! Pictures of a tracked frame, as the paper's Fig. 1: per camera, the camera image (or, for a
//! capture of masks, the observed silhouette in grey), the model's silhouette over it (green where
//! it overlaps the observed silhouette, red where it spills outside), and the estimated skeleton
//! projected in yellow.

use crate::body::skeleton::PARENT;
use crate::camera::Camera;
use crate::silhouette::Bitmask;
use glam::Vec3;
use image::{Rgb, RgbImage};

pub const OBSERVED: Rgb<u8> = Rgb([90, 90, 90]);
pub const OVERLAP: Rgb<u8> = Rgb([40, 190, 60]);
pub const SPILL: Rgb<u8> = Rgb([220, 40, 40]);
pub const BONE: Rgb<u8> = Rgb([255, 230, 0]);

fn line(img: &mut RgbImage, a: glam::Vec2, b: glam::Vec2, c: Rgb<u8>) {
    let steps = (b - a).abs().max_element().ceil().max(1.0) as usize;
    for i in 0..=steps {
        let p = a + (b - a) * (i as f32 / steps as f32);
        let (x, y) = (p.x.floor() as i64, p.y.floor() as i64);
        if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, c);
        }
    }
}

/// One camera's overlay of a frame: `model` is the model's silhouette of the estimate in this
/// view, `joints` the estimate's joints in metres, `picture` the camera image if there is one (the
/// model's silhouette is then blended over it at half strength).
pub fn overlay(cam: &Camera, observed: &Bitmask, model: &Bitmask, joints: &[Vec3], picture: Option<&RgbImage>) -> RgbImage {
    let mut img = picture.cloned().unwrap_or_else(|| RgbImage::new(observed.width, observed.height));
    for y in 0..observed.height {
        for x in 0..observed.width {
            let (o, m) = (observed.get(x, y), model.get(x, y));
            let c = match (o, m) {
                (true, true) => OVERLAP,
                (false, true) => SPILL,
                (true, false) if picture.is_none() => OBSERVED,
                _ => continue,
            };
            let p = img.get_pixel_mut(x, y);
            *p = match picture {
                Some(_) => Rgb(std::array::from_fn(|i| ((p.0[i] as u16 + c.0[i] as u16) / 2) as u8)),
                None => c,
            };
        }
    }
    let pr = cam.projector();
    let px: Vec<Option<glam::Vec2>> = joints.iter().map(|&j| pr.project(j)).collect();
    for (j, &p) in PARENT.iter().enumerate().skip(1) {
        if let (Some(a), Some(b)) = (px[p], px[j]) {
            line(&mut img, a, b, BONE);
        }
    }
    img
}

/// PNG bytes of an image.
pub fn png_bytes(img: &RgbImage) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).expect("encoding a PNG in memory cannot fail");
    out.into_inner()
}
