//! The per-pixel background model: the mean colour of each pixel over the plates (frames of the
//! empty studio) and how far the plates spread about it; or, where there are no plates, the
//! median over frames sampled across the recording itself.

use crate::error::{Error, Result};
use image::RgbImage;
use std::path::Path;

#[derive(Debug, Clone)]
pub struct BackgroundModel {
    pub width: u32,
    pub height: u32,
    /// Mean RGB per pixel, row-major, in 8-bit units.
    pub mean: Vec<[f32; 3]>,
    /// Root-mean-square distance of the plates from the mean, per pixel (0 for a single plate).
    pub spread: Vec<f32>,
}

impl BackgroundModel {
    /// Learns the model from one or more plates of the same size; `what` names them in errors.
    pub fn from_plates(plates: &[RgbImage], what: &Path) -> Result<BackgroundModel> {
        let first = plates.first().ok_or_else(|| Error::invalid(what, "no background plates"))?;
        let (w, h) = first.dimensions();
        if let Some(p) = plates.iter().find(|p| p.dimensions() != (w, h)) {
            return Err(Error::invalid(what, format!("plates of different sizes: {}x{} and {}x{}", w, h, p.width(), p.height())));
        }
        let n = plates.len() as f32;
        let mut mean = vec![[0.0f32; 3]; (w * h) as usize];
        for p in plates {
            for (m, px) in mean.iter_mut().zip(p.pixels()) {
                for (m, &c) in m.iter_mut().zip(&px.0) {
                    *m += c as f32 / n;
                }
            }
        }
        let mut spread = vec![0.0f32; mean.len()];
        for p in plates {
            for ((s, m), px) in spread.iter_mut().zip(&mean).zip(p.pixels()) {
                *s += (0..3).map(|c| (px.0[c] as f32 - m[c]).powi(2)).sum::<f32>() / n;
            }
        }
        spread.iter_mut().for_each(|s| *s = s.sqrt());
        Ok(BackgroundModel { width: w, height: h, mean, spread })
    }

    /// Learns the model from frames of the recording (the subject in them): per pixel and
    /// channel the median over `frames`, so that what stands still in more than half of them is
    /// background (a person or object that never moves included) and a subject who moves through
    /// is not; the spread is the median distance of the frames from it, times 1.4826 (the normal
    /// distribution's sigma from a median absolute deviation), which the subject's passes do not
    /// inflate either. Needs at least three frames.
    pub fn from_frames(frames: &[RgbImage], what: &Path) -> Result<BackgroundModel> {
        if frames.len() < 3 {
            return Err(Error::invalid(what, format!("{} frames: a background from the recording needs at least 3", frames.len())));
        }
        let (w, h) = frames[0].dimensions();
        if let Some(p) = frames.iter().find(|p| p.dimensions() != (w, h)) {
            return Err(Error::invalid(what, format!("frames of different sizes: {}x{} and {}x{}", w, h, p.width(), p.height())));
        }
        let n = frames.len();
        let raws: Vec<&[u8]> = frames.iter().map(|f| f.as_raw().as_slice()).collect();
        let median = |v: &mut [f32]| {
            v.sort_by(f32::total_cmp);
            if v.len() % 2 == 1 {
                v[v.len() / 2]
            } else {
                0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
            }
        };
        let px = (w * h) as usize;
        let (mut mean, mut spread) = (vec![[0.0f32; 3]; px], vec![0.0f32; px]);
        let mut vals = vec![0.0f32; n];
        for i in 0..px {
            for c in 0..3 {
                for (v, r) in vals.iter_mut().zip(&raws) {
                    *v = r[3 * i + c] as f32;
                }
                mean[i][c] = median(&mut vals);
            }
            for (v, r) in vals.iter_mut().zip(&raws) {
                *v = (0..3).map(|c| (r[3 * i + c] as f32 - mean[i][c]).powi(2)).sum::<f32>().sqrt();
            }
            spread[i] = 1.4826 * median(&mut vals);
        }
        Ok(BackgroundModel { width: w, height: h, mean, spread })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_of_the_recording_keeps_what_stands_still() {
        // Five frames of a grey wall; a red subject crosses pixel 0 in two of them, pixel 1 never.
        let mut frames = vec![RgbImage::from_pixel(2, 1, image::Rgb([100, 100, 100])); 5];
        frames[1].put_pixel(0, 0, image::Rgb([200, 0, 0]));
        frames[3].put_pixel(0, 0, image::Rgb([210, 10, 0]));
        frames[4].put_pixel(1, 0, image::Rgb([103, 100, 100]));
        let m = BackgroundModel::from_frames(&frames, Path::new("videos/cam_01.mp4")).unwrap();
        assert_eq!(m.mean, vec![[100.0; 3], [100.0; 3]]);
        // The subject's two passes leave pixel 0's spread at the wall's (0), not at 100s.
        assert_eq!(m.spread[0], 0.0);
        let e = BackgroundModel::from_frames(&frames[..2], Path::new("videos/cam_01.mp4")).unwrap_err().to_string();
        assert!(e.contains("cam_01") && e.contains("at least 3"), "{e}");
    }

    #[test]
    fn mean_and_spread_by_hand() {
        let a = RgbImage::from_pixel(2, 1, image::Rgb([10, 20, 30]));
        let b = RgbImage::from_pixel(2, 1, image::Rgb([14, 20, 27]));
        let m = BackgroundModel::from_plates(&[a.clone(), b], Path::new("p")).unwrap();
        assert_eq!(m.mean[1], [12.0, 20.0, 28.5]);
        // Each plate is sqrt(2^2 + 1.5^2) = 2.5 from the mean.
        assert!((m.spread[0] - 2.5).abs() < 1e-6);
        let small = RgbImage::new(1, 1);
        let e = BackgroundModel::from_plates(&[a, small], Path::new("bg/cam_01")).unwrap_err().to_string();
        assert!(e.contains("bg/cam_01") && e.contains("different sizes"), "{e}");
    }
}
