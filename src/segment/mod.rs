//! Silhouettes from camera images by background subtraction: a per-pixel colour model learnt from
//! empty-studio plates ([`background`]), a colour distance after compensating a global change of
//! lighting, then morphology ([`morph`]) and the largest connected components ([`components`]).
//!
//! These functions are the CPU path, one view per thread, ahead of the search, and the CPU twins
//! of the device's stages (`vulkan::segment`), which the Vulkan backend runs where it tracks with
//! `--segment-on device`: a frame's pictures go to it ([`frame`]) and the silhouettes never come
//! back. The CPU path is the default: it is hidden behind the search, and on lavapipe the stages
//! are slower than these functions on the same cores (BENCHMARKS.md, "Segmentation on the
//! device").

pub mod background;
pub mod colours;
pub mod components;
pub mod fill;
pub mod frame;
pub mod mask;
pub mod morph;
pub mod person;

pub use background::{BackgroundChoice, BackgroundModel};
pub use mask::MaskUse;

use crate::error::{Error, Result};
use crate::silhouette::Bitmask;
use image::RgbImage;
use person::PersonArea;
use serde::Serialize;
use std::path::Path;

/// The thresholds of [`segment`], all tunable from the command line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentConfig {
    /// A pixel is foreground when its colour is further than this from the lit background
    /// (Euclidean RGB distance, 0..441 on 8-bit channels) ...
    pub threshold: f32,
    /// ... and further than this many of the pixel's own plate-to-plate spreads (flicker, monitors).
    pub sigmas: f32,
    /// Radius (px) of the opening that removes specks of noise.
    pub open: u32,
    /// Radius (px) of the closing that fills small holes where the subject matches the background.
    pub close: u32,
    /// Connected components smaller than this share of the largest are dropped (0 keeps all, 1
    /// keeps only the largest).
    pub min_component: f32,
    /// A pixel darker than the lit background by a factor down to this, with the background's
    /// colour otherwise (within `threshold`), is shadow, not subject (1 turns the rule off).
    pub shadow: f32,
    /// Where the background comes from: plates, or the recording itself.
    pub background: BackgroundChoice,
    /// Colours within this distance (Euclidean RGB) are one cluster of a `mode` background.
    pub mode_radius: f32,
    /// Where keypoints leave the person out of a background from the recording: each bone's
    /// radius as a fraction of the median limb bone (`person::LEFT_OUT_RADIUS`).
    pub left_out_radius: f32,
    /// The person's area in the frame being segmented, where keypoints show him: each bone's
    /// radius as a fraction of the median limb bone (`person::BONE_RADIUS`) ...
    pub person_radius: f32,
    /// ... around which, out to bones of this radius, a pixel that the threshold or the shadow
    /// rule calls background is called by his colours (`person::NEAR_RADIUS`; at or under
    /// `person_radius` there is no such band) ...
    pub person_near: f32,
    /// ... where there is no shadow rule and the threshold is scaled by this
    /// (`person::PERSON_THRESHOLD`).
    pub person_threshold: f32,
    /// ... and a pixel under the threshold is his where his own colours in that frame explain it
    /// better than its background, at these prior odds for him (`colours`; 0 turns it off).
    pub person_colours: f32,
    /// How a person mask beside the keypoints is taken (`mask`).
    pub person_mask: MaskUse,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        SegmentConfig {
            threshold: 28.0,
            sigmas: 4.0,
            open: 1,
            close: 2,
            min_component: 0.1,
            shadow: 0.5,
            background: BackgroundChoice::Auto,
            mode_radius: background::MODE_RADIUS,
            left_out_radius: person::LEFT_OUT_RADIUS,
            person_radius: person::BONE_RADIUS,
            person_near: person::NEAR_RADIUS,
            person_threshold: person::PERSON_THRESHOLD,
            person_colours: person::PERSON_COLOURS,
            person_mask: MaskUse::default(),
        }
    }
}

impl SegmentConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(format!("segmentation threshold {} must be a positive number", self.threshold));
        }
        if !(self.sigmas.is_finite() && self.sigmas >= 0.0) {
            return Err(format!("segmentation sigmas {} must be zero or more", self.sigmas));
        }
        if self.open > 16 || self.close > 16 {
            return Err(format!("morphology radii {} and {} must be at most 16 px", self.open, self.close));
        }
        if !(0.0..=1.0).contains(&self.min_component) {
            return Err(format!("min component share {} must be within 0..1", self.min_component));
        }
        if !(0.0..=1.0).contains(&self.shadow) {
            return Err(format!("shadow brightness {} must be within 0..1", self.shadow));
        }
        if !(0.5..=128.0).contains(&self.mode_radius) {
            return Err(format!("mode radius {} must be within 0.5..128", self.mode_radius));
        }
        if !(0.01..=2.0).contains(&self.person_radius) {
            return Err(format!("person radius {} must be within 0.01..2 (of the median limb bone)", self.person_radius));
        }
        if !(0.0..=2.0).contains(&self.person_near) {
            return Err(format!("person band radius {} must be within 0..2 (of the median limb bone)", self.person_near));
        }
        if !(0.01..=2.0).contains(&self.left_out_radius) {
            return Err(format!("left-out radius {} must be within 0.01..2 (of the median limb bone)", self.left_out_radius));
        }
        if !(0.05..=1.0).contains(&self.person_threshold) {
            return Err(format!("person threshold {} must be within 0.05..1 (of the threshold)", self.person_threshold));
        }
        if !(0.0..=1e6).contains(&self.person_colours) {
            return Err(format!("person colours' odds {} must be within 0..1e6", self.person_colours));
        }
        Ok(())
    }
}

/// The global gain of the lighting in `img` against the background: the median over pixels of
/// the gain that maps the background's colour onto the image's. The subject covers well under
/// half of a studio frame, so the median is the background's.
pub fn lighting_gain(bg: &BackgroundModel, img: &RgbImage) -> f32 {
    lighting_gain_outside(bg, img, None)
}

/// [`lighting_gain`] over the pixels outside `left_out` (where a detector saw the person) only.
pub fn lighting_gain_outside(bg: &BackgroundModel, img: &RgbImage, left_out: Option<&Bitmask>) -> f32 {
    let mut ratios: Vec<f32> = Vec::with_capacity(bg.mean.len() / 16 + 1);
    // Every 4th pixel of every 4th row: plenty for a median, a 16th of the work.
    for y in (0..bg.height).step_by(4) {
        for x in (0..bg.width).step_by(4) {
            let m = bg.mean[(y * bg.width + x) as usize];
            let mm = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
            if mm < 100.0 || left_out.is_some_and(|m| m.get(x, y)) {
                continue; // too dark to say anything about the gain, or the person
            }
            let p = img.get_pixel(x, y).0;
            ratios.push((p[0] as f32 * m[0] + p[1] as f32 * m[1] + p[2] as f32 * m[2]) / mm);
        }
    }
    if ratios.is_empty() {
        return 1.0;
    }
    let mid = ratios.len() / 2;
    *ratios.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
}

/// The raw foreground: pixels whose colour differs from the background lit by [`lighting_gain`],
/// except shadows: pixels that are the lit background dimmed by a factor between
/// `cfg.shadow` and 1 (brightness and colour distortion as in Horprasert et al. 1999). Inside
/// `person`'s area (where a detector saw him in this frame) the threshold is
/// `cfg.person_threshold` of itself and nothing is shadow: skin before a pale wall is that wall
/// dimmed, near enough. There and in the band around it, a pixel the threshold (or, in the band,
/// the shadow rule) calls background is his where his colours explain it better ([`colours`]).
pub fn difference(bg: &BackgroundModel, img: &RgbImage, cfg: &SegmentConfig, person: Option<&PersonArea>) -> Bitmask {
    let g = lighting_gain(bg, img);
    let mut out = Bitmask::new(bg.width, bg.height);
    let w = bg.width as usize;
    // His pixels under the threshold (where, its colour, its lit background and its noise), to be
    // called by his colours once all his sure ones are known.
    type Unsure = (u32, u32, [f32; 3], [f32; 3], f32);
    let mut unsure: Vec<Unsure> = Vec::new();
    let mut sure: Vec<[f32; 3]> = Vec::new();
    let rows = img.as_raw().chunks_exact(3 * w).zip(bg.mean.chunks_exact(w)).zip(bg.spread.chunks_exact(w));
    for (y, ((px, mean), spread)) in rows.enumerate() {
        let words = &mut out.words[y * out.stride as usize..(y + 1) * out.stride as usize];
        for (x, ((p, m), &sd)) in px.chunks_exact(3).zip(mean).zip(spread).enumerate() {
            let p = [p[0] as f32, p[1] as f32, p[2] as f32];
            let lit = [g * m[0], g * m[1], g * m[2]];
            let t = cfg.threshold.max(cfg.sigmas * g * sd);
            let likely = person.is_some_and(|a| a.his.get(x as u32, y as u32));
            let near = !likely && cfg.person_colours > 0.0 && person.is_some_and(|a| a.near.get(x as u32, y as u32));
            let t = if likely { cfg.person_threshold * t } else { t };
            if dist2(p, lit, 1.0) <= t * t {
                if near || (likely && cfg.person_colours > 0.0) {
                    unsure.push((x as u32, y as u32, p, lit, t * colours::NOISE_PER_THRESHOLD));
                }
                continue;
            }
            if likely {
                words[x / 32] |= 1 << (x % 32);
                sure.push(p);
                continue;
            }
            // The dimming that best explains the pixel, and what is left once it is taken out.
            let ll = dist2(lit, [0.0; 3], 1.0);
            let alpha = if ll > 0.0 { (p[0] * lit[0] + p[1] * lit[1] + p[2] * lit[2]) / ll } else { 1.0 };
            if alpha >= cfg.shadow && alpha < 1.0 && dist2(p, lit, alpha) <= t * t {
                if near {
                    // Near him a shadow may be him: his colours against the dimmed background.
                    unsure.push((x as u32, y as u32, p, lit.map(|c| alpha * c), t * colours::NOISE_PER_THRESHOLD));
                }
                continue;
            }
            words[x / 32] |= 1 << (x % 32);
        }
    }
    if let Some(his) = colours::PersonColours::new(sure.into_iter()) {
        for (x, y, p, lit, sigma) in unsure {
            if his.explains(p, lit, sigma, cfg.person_colours) {
                out.set(x, y);
            }
        }
    }
    out
}

/// Squared distance of `p` from `q` scaled by `s`.
fn dist2(p: [f32; 3], q: [f32; 3], s: f32) -> f32 {
    (0..3).map(|c| (p[c] - s * q[c]).powi(2)).sum()
}

/// The morphology of [`segment`]: an opening against specks, then a closing against holes.
pub fn clean(raw: &Bitmask, cfg: &SegmentConfig) -> Bitmask {
    morph::close(&morph::open(raw, cfg.open), cfg.close)
}

/// The silhouette of one image: [`difference`] (with `person`, where a detector saw him in it,
/// if anywhere), [`clean`]ed, its holes in his area filled, and cut to its large components
/// (with `person`, those that reach into his area).
pub fn segment(bg: &BackgroundModel, img: &RgbImage, cfg: &SegmentConfig, person: Option<&PersonArea>) -> Bitmask {
    if let Some(m) = from_mask(cfg, person) {
        return m;
    }
    let mask = person.and_then(|p| p.mask.as_ref());
    let m = clean(&difference(bg, img, cfg, person), cfg);
    // A hole in his area is a patch of him that matches the background, not a gap in him.
    let m = match person.map(|p| &p.his) {
        Some(p) => components::keep_large_near(&components::fill_holes(&m, p), cfg.min_component, p),
        None => components::keep_large(&m, cfg.min_component),
    };
    match (cfg.person_mask, mask) {
        (MaskUse::Within, Some(mask)) => m.intersection(mask),
        (MaskUse::Union, Some(mask)) => m.union(mask),
        _ => m,
    }
}

/// The silhouette where it is the person's mask and not the picture's (`MaskUse::Only`, with a
/// mask for this frame): the mask's large components.
pub fn from_mask(cfg: &SegmentConfig, person: Option<&PersonArea>) -> Option<Bitmask> {
    match (cfg.person_mask, person.and_then(|p| p.mask.as_ref())) {
        (MaskUse::Only, Some(mask)) => Some(components::keep_large(mask, cfg.min_component)),
        _ => None,
    }
}

/// Reads a camera image or plate (PNG or JPEG, any pixel format) as 8-bit RGB, naming the file on
/// failure.
pub fn load_rgb(path: &Path) -> Result<RgbImage> {
    let bytes = crate::error::read_bytes(path)?;
    let format = image::guess_format(&bytes).map_err(|_| Error::invalid(path, "not a PNG or JPEG image"))?;
    if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
        return Err(Error::invalid(path, format!("a {format:?} image; images and plates must be PNG or JPEG")));
    }
    // The JPEG decoder fills a cut-off file with grey rather than fail, so check for the
    // end-of-image marker (after any padding) first.
    if format == image::ImageFormat::Jpeg
        && !bytes.iter().rposition(|&b| b != 0).is_some_and(|i| i >= 1 && bytes[i - 1..=i] == [0xFF, 0xD9])
    {
        return Err(Error::invalid(path, "unreadable image: a truncated JPEG (no end-of-image marker)"));
    }
    let img = image::load_from_memory_with_format(&bytes, format).map_err(|e| Error::invalid(path, format!("unreadable image: {e}")))?;
    Ok(img.to_rgb8())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: u32, h: u32, c: [u8; 3]) -> RgbImage {
        RgbImage::from_pixel(w, h, image::Rgb(c))
    }

    /// His area `his`, with no band around it.
    fn only(his: Bitmask) -> PersonArea {
        PersonArea { near: his.clone(), his, mask: None }
    }

    /// The columns `x0..x1` of a `w` x `h` picture.
    fn columns(w: u32, h: u32, x0: u32, x1: u32) -> Bitmask {
        let mut m = Bitmask::new(w, h);
        (0..h).for_each(|y| m.set_span(y, x0, x1));
        m
    }

    #[test]
    fn a_dimmed_frame_is_background_and_a_square_is_found() {
        let plate = flat(64, 48, [120, 140, 100]);
        let bg = BackgroundModel::from_plates(&[plate], Path::new("p")).unwrap();
        // The lights dim by 20 %: without the gain every pixel would be 30+ units off.
        let mut img = flat(64, 48, [96, 112, 80]);
        for y in 10..30 {
            for x in 20..40 {
                img.put_pixel(x, y, image::Rgb([200, 40, 40]));
            }
        }
        img.put_pixel(2, 2, image::Rgb([255, 255, 255])); // one speck
                                                          // A shadow: the background at 60 % of the frame's light, beside the square.
        for y in 36..42 {
            for x in 10..50 {
                img.put_pixel(x, y, image::Rgb([58, 67, 48]));
            }
        }
        assert!((lighting_gain(&bg, &img) - 0.8).abs() < 0.01);
        let m = segment(&bg, &img, &SegmentConfig::default(), None);
        assert_eq!(m.count(), 400);
        assert!(m.get(20, 10) && m.get(39, 29) && !m.get(2, 2) && !m.get(19, 10));
        // Without the shadow rule the shadow is foreground.
        let no_rule = segment(&bg, &img, &SegmentConfig { shadow: 1.0, ..Default::default() }, None);
        assert_eq!(no_rule.count(), 400 + 240);
    }

    #[test]
    fn where_the_person_is_a_dimmed_wall_is_him_and_the_threshold_scales() {
        let bg = BackgroundModel::from_plates(&[flat(64, 48, [200, 170, 150])], Path::new("p")).unwrap();
        let mut img = flat(64, 48, [200, 170, 150]);
        // Skin before a pale wall: the wall at 70 % (a shadow by the colour rule), in two places.
        for y in 10..20 {
            for x in (4..14).chain(40..50) {
                img.put_pixel(x, y, image::Rgb([140, 119, 105]));
            }
        }
        // A faint patch, 20 units off the wall (under the threshold of 28), in both places too.
        for y in 30..40 {
            for x in (4..14).chain(40..50) {
                img.put_pixel(x, y, image::Rgb([188, 158, 138]));
            }
        }
        let person = only(columns(64, 48, 0, 32));
        let cfg = SegmentConfig { min_component: 0.0, ..Default::default() };
        assert_eq!(cfg.person_threshold, 1.0);
        // Without a person: both the "shadow" and the faint patch are background.
        assert_eq!(segment(&bg, &img, &cfg, None).count(), 0);
        // In his area the shadow is him; the faint patch, under the threshold, is not.
        let m = segment(&bg, &img, &cfg, Some(&person));
        assert!(m.get(8, 15) && !m.get(45, 15) && !m.get(8, 35) && !m.get(45, 35));
        assert_eq!(m.count(), 100);
        // With the threshold halved there, the faint patch is him too, but only in his area.
        let m = segment(&bg, &img, &SegmentConfig { person_threshold: 0.5, ..cfg }, Some(&person));
        assert!(m.get(8, 35) && !m.get(45, 35));
        assert_eq!(m.count(), 200);
    }

    #[test]
    fn his_own_colours_find_him_before_a_background_like_him() {
        // A pale wall above a dark treadmill (40, 40, 44); his area is the left half.
        let mut img = flat(64, 48, [200, 190, 180]);
        for y in 24..48 {
            for x in 0..64 {
                img.put_pixel(x, y, image::Rgb([40, 40, 44]));
            }
        }
        let bg = BackgroundModel::from_plates(std::slice::from_ref(&img), Path::new("p")).unwrap();
        // Skin and dark shorts (24, 24, 28) before the wall: sure. The shorts before the
        // treadmill, 27.7 units off it (under the threshold of 28): unsure, in his area and out.
        for x in 4..16 {
            for y in 0..8 {
                img.put_pixel(x, y, image::Rgb([190, 140, 120]));
            }
            for y in (10..20).chain(30..40) {
                img.put_pixel(x, y, image::Rgb([24, 24, 28]));
                img.put_pixel(x + 40, y, image::Rgb([24, 24, 28]));
            }
        }
        let person = only(columns(64, 48, 0, 32));
        let cfg = SegmentConfig { min_component: 0.0, ..Default::default() };
        let m = segment(&bg, &img, &cfg, Some(&person));
        assert!(m.get(10, 4) && m.get(10, 15), "the sure pixels");
        assert!(m.get(10, 35), "the shorts before the treadmill, by his colours");
        assert!(!m.get(45, 35) && !m.get(20, 35) && !m.get(20, 15), "outside his area, and the background in it");
        // At odds 0 the rule is off and the shorts before the treadmill are lost.
        let off = segment(&bg, &img, &SegmentConfig { person_colours: 0.0, ..cfg }, Some(&person));
        assert!(off.get(10, 15) && !off.get(10, 35));
    }

    #[test]
    fn near_his_area_his_colours_call_what_looks_like_a_shadow() {
        // A pale wall, most of the picture (the lighting's gain is its median). His area is
        // columns 0..24, the band around it reaches to 48.
        let wall = [200, 190, 180];
        let mut img = flat(160, 48, wall);
        let bg = BackgroundModel::from_plates(std::slice::from_ref(&img), Path::new("p")).unwrap();
        // Skin in the shade: to the colour rule the wall at 60 %, 21 units off its colour.
        let (shaded_skin, shadow) = ([135, 108, 95], [120, 114, 108]);
        for y in 0..48 {
            // His back, crossing out of his area into the band; the wall in shadow in the band
            // and beyond it; and, beyond the band, as much of the shaded skin.
            for x in (0..30).chain(80..90) {
                img.put_pixel(x, y, image::Rgb(shaded_skin));
            }
            for x in (34..44).chain(50..60) {
                img.put_pixel(x, y, image::Rgb(shadow));
            }
        }
        let (his, near) = (columns(160, 48, 0, 24), columns(160, 48, 0, 48));
        let cfg = SegmentConfig { min_component: 0.0, ..Default::default() };
        let m = difference(&bg, &img, &cfg, Some(&PersonArea { his: his.clone(), near, mask: None }));
        assert!(m.get(10, 5) && m.get(22, 5), "his back in his area, where there is no shadow rule");
        assert!(m.get(27, 5), "his back in the band, by his colours");
        assert!(!m.get(38, 5) && !m.get(55, 5), "the shadow on the wall, in the band and beyond it");
        assert!(!m.get(85, 5), "shaded skin beyond the band is the shadow rule's");
        // Without the band his back stops where his area does.
        let m = difference(&bg, &img, &cfg, Some(&only(his)));
        assert!(m.get(22, 5) && !m.get(27, 5));
    }

    #[test]
    fn config_bounds() {
        assert!(SegmentConfig::default().validate().is_ok());
        assert!(SegmentConfig { threshold: f32::NAN, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { min_component: 2.0, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { shadow: -0.1, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { mode_radius: 0.0, ..Default::default() }.validate().unwrap_err().contains("mode radius"));
        assert!(SegmentConfig { mode_radius: f32::NAN, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { person_radius: 0.0, ..Default::default() }.validate().unwrap_err().contains("person radius"));
        assert!(SegmentConfig { person_radius: f32::NAN, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { left_out_radius: 2.5, ..Default::default() }.validate().unwrap_err().contains("left-out radius"));
        assert!(SegmentConfig { person_near: -0.1, ..Default::default() }.validate().unwrap_err().contains("band radius"));
        assert!(SegmentConfig { person_near: f32::NAN, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { person_near: 0.0, ..Default::default() }.validate().is_ok());
        assert!(SegmentConfig { person_threshold: 0.0, ..Default::default() }.validate().unwrap_err().contains("person threshold"));
        assert!(SegmentConfig { person_threshold: 1.5, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { person_threshold: f32::NAN, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { person_colours: -1.0, ..Default::default() }.validate().unwrap_err().contains("colours' odds"));
        assert!(SegmentConfig { person_colours: f32::NAN, ..Default::default() }.validate().is_err());
        assert!(SegmentConfig { person_colours: 0.0, ..Default::default() }.validate().is_ok());
    }
    #[test]
    fn a_person_mask_cuts_joins_or_is_the_silhouette_as_asked() {
        // Him in columns 10..20 and a spill joined to him in 20..30 (a shadow, a bag), his mask
        // over 8..22 (the band widens nothing here: near = radius).
        let bg = BackgroundModel::from_plates(&[flat(64, 48, [120, 140, 100])], Path::new("p")).unwrap();
        let mut img = flat(64, 48, [120, 140, 100]);
        for y in 0..48 {
            for x in 10..30 {
                img.put_pixel(x, y, image::Rgb([20, 30, 200]));
            }
        }
        let his = columns(64, 48, 10, 20);
        let mask = columns(64, 48, 8, 22);
        let cfg = |person_mask| SegmentConfig {
            person_mask,
            person_near: 0.1,
            person_radius: 0.1,
            min_component: 0.0,
            ..SegmentConfig::default()
        };
        let person = |use_| only(his.clone()).with_mask(mask.clone(), 10.0, &cfg(use_));
        let seg = |use_| segment(&bg, &img, &cfg(use_), Some(&person(use_)));
        assert!(seg(MaskUse::None).words == columns(64, 48, 10, 30).words, "without the mask, him and the spill");
        assert!(seg(MaskUse::Within).words == columns(64, 48, 10, 22).words, "cut to the mask");
        assert!(seg(MaskUse::Union).words == columns(64, 48, 8, 30).words, "joined to the mask");
        assert!(seg(MaskUse::Only).words == mask.words, "the mask itself");
        // As his area: his area grows to the mask, and the silhouette is the background's.
        let area = person(MaskUse::Area);
        assert!(area.his.words == mask.words && area.mask.is_none());
        assert!(seg(MaskUse::Area).words == columns(64, 48, 10, 30).words);
    }
}
