//! The per-pixel background model: the mean colour of each pixel over the plates (frames of the
//! empty studio) and how far the plates spread about it.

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
}

#[cfg(test)]
mod tests {
    use super::*;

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
