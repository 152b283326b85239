//! Bit-packed binary masks: row-major, 32 pixels per `u32` (pixel `x` is bit `x % 32` of word
//! `x / 32`), rows padded to whole words. The same layout serves observed silhouettes and the
//! model masks that the rasteriser writes.

use crate::error::{Error, Result};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bitmask {
    pub width: u32,
    pub height: u32,
    /// Words per row: `ceil(width / 32)`.
    pub stride: u32,
    pub words: Vec<u32>,
}

impl Bitmask {
    pub fn new(width: u32, height: u32) -> Bitmask {
        let stride = width.div_ceil(32);
        Bitmask { width, height, stride, words: vec![0; (stride * height) as usize] }
    }

    #[inline]
    pub fn get(&self, x: u32, y: u32) -> bool {
        self.words[(y * self.stride + x / 32) as usize] >> (x % 32) & 1 == 1
    }

    #[inline]
    pub fn set(&mut self, x: u32, y: u32) {
        self.words[(y * self.stride + x / 32) as usize] |= 1 << (x % 32);
    }

    /// Sets pixels `x0..x1` (exclusive) of row `y`, one word at a time.
    #[inline]
    pub fn set_span(&mut self, y: u32, x0: u32, x1: u32) {
        if x0 >= x1 {
            return;
        }
        let row = &mut self.words[(y * self.stride) as usize..((y + 1) * self.stride) as usize];
        let (w0, w1) = ((x0 / 32) as usize, ((x1 - 1) / 32) as usize);
        let lo = !0u32 << (x0 % 32);
        let hi = !0u32 >> (31 - (x1 - 1) % 32);
        if w0 == w1 {
            row[w0] |= lo & hi;
        } else {
            row[w0] |= lo;
            for w in &mut row[w0 + 1..w1] {
                *w = !0;
            }
            row[w1] |= hi;
        }
    }

    pub fn clear(&mut self) {
        self.words.fill(0);
    }

    pub fn count(&self) -> u64 {
        self.words.iter().map(|w| w.count_ones() as u64).sum()
    }

    /// Whether any pixel on the image's border is set: the subject is cut by the frame.
    pub fn touches_border(&self) -> bool {
        if self.width == 0 || self.height == 0 {
            return false;
        }
        let row = |y: u32| &self.words[(y * self.stride) as usize..((y + 1) * self.stride) as usize];
        if row(0).iter().chain(row(self.height - 1)).any(|&w| w != 0) {
            return true;
        }
        (0..self.height).any(|y| self.get(0, y) || self.get(self.width - 1, y))
    }

    /// Number of pixels set in both masks.
    pub fn and_count(&self, other: &Bitmask) -> u64 {
        self.words.iter().zip(&other.words).map(|(a, b)| (a & b).count_ones() as u64).sum()
    }

    /// Intersection over union with another mask of the same size (1 for two empty masks).
    pub fn iou(&self, other: &Bitmask) -> f64 {
        let both = self.and_count(other);
        let either = self.count() + other.count() - both;
        if either == 0 {
            1.0
        } else {
            both as f64 / either as f64
        }
    }

    /// The smallest box `(x0, y0, x1, y1)` (inclusive) holding every set pixel, or `None` if empty.
    pub fn bounding_box(&self) -> Option<(u32, u32, u32, u32)> {
        let mut b: Option<(u32, u32, u32, u32)> = None;
        for y in 0..self.height {
            let row = &self.words[(y * self.stride) as usize..((y + 1) * self.stride) as usize];
            let (Some(first), Some(last)) = (row.iter().position(|&w| w != 0), row.iter().rposition(|&w| w != 0)) else { continue };
            let x0 = first as u32 * 32 + row[first].trailing_zeros();
            let x1 = last as u32 * 32 + 31 - row[last].leading_zeros();
            b = Some(match b {
                None => (x0, y, x1, y),
                Some((a0, b0, a1, _)) => (a0.min(x0), b0, a1.max(x1), y),
            });
        }
        b
    }

    /// Centroid of the set pixels (pixel centres), or `None` if empty.
    pub fn centroid(&self) -> Option<(f64, f64)> {
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0u64);
        for y in 0..self.height {
            for x in 0..self.width {
                if self.get(x, y) {
                    sx += x as f64 + 0.5;
                    sy += y as f64 + 0.5;
                    n += 1;
                }
            }
        }
        (n > 0).then(|| (sx / n as f64, sy / n as f64))
    }

    /// The pixels set in `self` or in `other` (of one size).
    pub fn union(&self, other: &Bitmask) -> Bitmask {
        let mut out = self.clone();
        out.words.iter_mut().zip(&other.words).for_each(|(o, w)| *o |= w);
        out
    }

    /// The pixels set in both `self` and `other` (of one size).
    pub fn intersection(&self, other: &Bitmask) -> Bitmask {
        let mut out = self.clone();
        out.words.iter_mut().zip(&other.words).for_each(|(o, w)| *o &= w);
        out
    }

    /// Packs a grey image: nonzero is foreground.
    pub fn from_luma(img: &image::GrayImage) -> Bitmask {
        let mut m = Bitmask::new(img.width(), img.height());
        for (x, y, p) in img.enumerate_pixels() {
            if p.0[0] != 0 {
                m.set(x, y);
            }
        }
        m
    }

    /// Unpacks to a grey image: foreground 255, background 0.
    pub fn to_luma(&self) -> image::GrayImage {
        image::GrayImage::from_fn(self.width, self.height, |x, y| image::Luma([if self.get(x, y) { 255 } else { 0 }]))
    }

    /// Reads a PNG mask (any pixel format; a pixel is foreground if any channel but alpha is nonzero).
    pub fn load_png(path: &Path) -> Result<Bitmask> {
        let bytes = crate::error::read_bytes(path)?;
        Self::from_png_bytes(&bytes, path)
    }

    /// [`Bitmask::load_png`] of a file's bytes; `path` names it in errors.
    pub fn from_png_bytes(bytes: &[u8], path: &Path) -> Result<Bitmask> {
        if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            return Err(Error::invalid(path, "not a PNG file"));
        }
        let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
            .map_err(|e| Error::invalid(path, format!("unreadable PNG: {e}")))?;
        if let image::DynamicImage::ImageLuma8(g) = &img {
            return Ok(Bitmask::from_luma(g));
        }
        let rgb = img.to_rgb8();
        let mut m = Bitmask::new(rgb.width(), rgb.height());
        for (x, y, p) in rgb.enumerate_pixels() {
            if p.0 != [0, 0, 0] {
                m.set(x, y);
            }
        }
        Ok(m)
    }

    /// Encodes as a 1-bit-deep grey PNG's worth of 8-bit pixels.
    pub fn to_png_bytes(&self) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        self.to_luma().write_to(&mut out, image::ImageFormat::Png).expect("PNG encoding into memory");
        out.into_inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_and_spans() {
        let mut m = Bitmask::new(70, 3);
        assert_eq!(m.stride, 3);
        m.set(33, 1);
        assert_eq!(m.words[3 + 1], 1 << 1);
        for (x0, x1) in [(0, 70), (5, 6), (31, 33), (30, 65), (32, 64), (69, 70)] {
            let mut a = Bitmask::new(70, 3);
            a.set_span(2, x0, x1);
            let mut b = Bitmask::new(70, 3);
            for x in x0..x1 {
                b.set(x, 2);
            }
            assert_eq!(a, b, "{x0}..{x1}");
            assert_eq!(a.count(), (x1 - x0) as u64);
        }
        // Pixels 0..10 against 5..20 of a row: 5 shared of 20.
        let (mut a, mut b) = (Bitmask::new(70, 3), Bitmask::new(70, 3));
        a.set_span(0, 0, 10);
        b.set_span(0, 5, 20);
        assert_eq!(a.iou(&b), 0.25);
        b.set(66, 2);
        assert_eq!(b.bounding_box(), Some((5, 0, 66, 2)));
        assert_eq!(Bitmask::new(3, 3).bounding_box(), None);
    }

    #[test]
    fn png_round_trip() {
        let mut m = Bitmask::new(45, 20);
        m.set_span(3, 4, 40);
        m.set(44, 19);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.png");
        std::fs::write(&p, m.to_png_bytes()).unwrap();
        assert_eq!(Bitmask::load_png(&p).unwrap(), m);
        std::fs::write(&p, b"GIF89a....").unwrap();
        assert!(Bitmask::load_png(&p).unwrap_err().to_string().contains("not a PNG"));
    }
}
