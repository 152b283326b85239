//! The per-pixel background model: the mean colour of each pixel over the plates (frames of the
//! empty studio) and how far the plates spread about it; or, where there are no plates, from
//! frames sampled across the recording itself (the most common colour, or the median), leaving
//! out where a detector saw the person.

use crate::error::{Error, Result};
use crate::silhouette::Bitmask;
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
    /// inflate either. Needs at least three frames. `left_out` as in [`Self::from_recording`].
    pub fn from_frames(frames: &[RgbImage], left_out: &[Option<Bitmask>], what: &Path) -> Result<BackgroundModel> {
        Self::exposed(frames, left_out, what, |col, _, vals| median_and_spread(col, vals))
    }

    /// [`Self::per_pixel`] of the frames brought to one exposure. A camera's exposure drifts
    /// over a take (auto exposure, clouds, the subject's own shade), and a pixel the subject
    /// covers in part of the take takes its colour from the other part only: at that part's
    /// exposure, it would stand out of the background around it as a ghost of where he was.
    /// So a first estimate gives each frame's gain ([`exposures`]), and where any is off by
    /// more than [`EXPOSURE_TOLERANCE`] the estimate is made again from the frames divided
    /// by their gains.
    fn exposed<F>(frames: &[RgbImage], left_out: &[Option<Bitmask>], what: &Path, estimate: F) -> Result<BackgroundModel>
    where
        F: Fn(&[[f32; 3]], &mut Vec<[f32; 3]>, &mut Vec<f32>) -> ([f32; 3], f32) + Sync,
    {
        let first = Self::per_pixel(frames, left_out, &vec![1.0; frames.len()], what, &estimate)?;
        let gains = exposures(&first, frames, left_out);
        if gains.iter().all(|g| (g - 1.0).abs() <= EXPOSURE_TOLERANCE) {
            return Ok(first);
        }
        Self::per_pixel(frames, left_out, &gains, what, &estimate)
    }

    /// The frame-by-frame estimate shared by [`Self::from_frames`] and
    /// [`Self::from_frames_mode`]: per pixel, `estimate` of the colours (each frame's divided by
    /// its `gains`) of the frames that do not leave it out (two scratch vectors beside them, kept
    /// across a row); a pixel with fewer than [`MIN_FREE`] such frames is filled from the
    /// background around it afterwards (`fill`). Rows in parallel.
    fn per_pixel<F>(frames: &[RgbImage], left_out: &[Option<Bitmask>], gains: &[f32], what: &Path, estimate: &F) -> Result<BackgroundModel>
    where
        F: Fn(&[[f32; 3]], &mut Vec<[f32; 3]>, &mut Vec<f32>) -> ([f32; 3], f32) + Sync,
    {
        use rayon::prelude::*;
        let (w, h) = check_frames(frames, what)?;
        if !left_out.is_empty() && left_out.len() != frames.len() {
            return Err(Error::Usage(format!("{} areas to leave out for {} frames", left_out.len(), frames.len())));
        }
        if let Some(m) = left_out.iter().flatten().find(|m| (m.width, m.height) != (w, h)) {
            return Err(Error::invalid(what, format!("an area to leave out of {}x{} for frames of {w}x{h}", m.width, m.height)));
        }
        let raws: Vec<&[u8]> = frames.iter().map(|f| f.as_raw().as_slice()).collect();
        let px = (w * h) as usize;
        let mut out: Vec<Option<([f32; 3], f32)>> = vec![None; px];
        out.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
            let n = frames.len();
            let (mut col, mut members, mut vals) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
            for (x, o) in row.iter_mut().enumerate() {
                let i = y * w as usize + x;
                col.clear();
                for (f, r) in raws.iter().enumerate() {
                    if left_out.get(f).and_then(|m| m.as_ref()).is_some_and(|m| m.get(x as u32, y as u32)) {
                        continue;
                    }
                    let g = 1.0 / gains[f];
                    col.push([g * r[3 * i] as f32, g * r[3 * i + 1] as f32, g * r[3 * i + 2] as f32]);
                }
                if col.len() >= MIN_FREE {
                    *o = Some(estimate(&col, &mut members, &mut vals));
                }
            }
        });
        let known: Vec<bool> = out.iter().map(Option::is_some).collect();
        let mut mean: Vec<[f32; 3]> = out.iter().map(|o| o.map_or([0.0; 3], |o| o.0)).collect();
        let mut spread: Vec<f32> = out.iter().map(|o| o.map_or(0.0, |o| o.1)).collect();
        super::fill::fill_unknown(&mut mean, &mut spread, &known, w as usize, h as usize);
        Ok(BackgroundModel { width: w, height: h, mean, spread })
    }
}

/// How far a frame's gain (against a first estimate) may be from 1 before the background from the
/// recording is estimated again at one exposure: half a percent, a unit of a bright pixel.
pub const EXPOSURE_TOLERANCE: f32 = 0.005;

/// A picture has at least this many pixels where [`exposures`] samples it, or its frames are
/// taken to share one exposure.
const MIN_EXPOSURE_SAMPLES: u32 = 16;

/// Each frame's exposure against the background `bg` estimated from them: its
/// [`crate::segment::lighting_gain`] over the pixels it does not leave out, divided by the
/// frames' median gain (so that the background stays at the take's typical exposure).
fn exposures(bg: &BackgroundModel, frames: &[RgbImage], left_out: &[Option<Bitmask>]) -> Vec<f32> {
    // The gain's median samples every 4th pixel of every 4th row; too few of them (a picture
    // a few pixels wide, as in tests) could all be the subject's.
    if bg.width.div_ceil(4) * bg.height.div_ceil(4) < MIN_EXPOSURE_SAMPLES {
        return vec![1.0; frames.len()];
    }
    let mut gains: Vec<f32> = frames
        .iter()
        .enumerate()
        .map(|(f, img)| crate::segment::lighting_gain_outside(bg, img, left_out.get(f).and_then(Option::as_ref)))
        .collect();
    let mut sorted = gains.clone();
    let typical = median(&mut sorted);
    if typical > 0.0 {
        gains.iter_mut().for_each(|g| *g /= typical);
    }
    gains
}

/// A pixel of a background from the recording is estimated from at least this many frames that
/// show it; one shown in fewer is filled from the pixels around it.
pub const MIN_FREE: usize = 3;

/// Where a camera's background comes from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub enum BackgroundChoice {
    /// The plates (`background/<camera>/`) where the capture has them, else [`Self::Mode`].
    #[default]
    Auto,
    /// The plates only: a camera without them is an error.
    Plates,
    /// From the recording: per pixel the largest cluster of like colours among frames sampled
    /// across it. The background is one colour whenever it is seen, a subject passing is many
    /// (skin, cloth, hair), so it wins while seen in fewer than half the frames, as long as in more
    /// than any one colour of the subject.
    Mode,
    /// From the recording: per pixel and channel the median over the sampled frames, so only what
    /// is seen in more than half of them is background.
    Median,
}

crate::choices::named_choices!(BackgroundChoice, "background", { Auto => "auto", Plates => "plates", Mode => "mode", Median => "median" });

/// The default radius (Euclidean, 8-bit RGB) within which colours are one cluster in
/// [`BackgroundChoice::Mode`] (`--seg-mode-radius`): a few times the sensor and compression noise
/// of a still scene. Chosen on five synthetic clips (mean IoU with the rendered masks 0.662 at 8,
/// 0.660 at 6, 0.634 at 12, 0.527 at 18) and on the real recording of `pose2sim_demo` by eye (8
/// against 18): `benches/background.sh`, BENCHMARKS.md, "Videos".
pub const MODE_RADIUS: f32 = 8.0;

impl BackgroundModel {
    /// A background from frames of the recording, by `cfg.background`:
    /// [`BackgroundModel::from_frames_mode`] for `Mode` (and `Auto`), with `cfg.mode_radius`;
    /// [`BackgroundModel::from_frames`] for `Median`. `left_out` is empty, or holds per frame the
    /// area to leave out of it (where a detector saw the person, `person`), or `None` for none.
    pub fn from_recording(
        frames: &[RgbImage],
        left_out: &[Option<Bitmask>],
        cfg: &crate::segment::SegmentConfig,
        what: &Path,
    ) -> Result<BackgroundModel> {
        match cfg.background {
            BackgroundChoice::Median => Self::from_frames(frames, left_out, what),
            _ => Self::from_frames_mode(frames, left_out, cfg.mode_radius, what),
        }
    }

    /// The background of [`BackgroundChoice::Mode`]: per pixel the frame whose colour has the most
    /// frames within `radius` (ties to the earlier frame), then the median and the spread
    /// (as in [`BackgroundModel::from_frames`]) of that cluster only. Needs at least three frames.
    pub fn from_frames_mode(frames: &[RgbImage], left_out: &[Option<Bitmask>], radius: f32, what: &Path) -> Result<BackgroundModel> {
        let r2 = radius * radius;
        Self::exposed(frames, left_out, what, |col, members, vals| {
            let (mut best, mut support) = (0, 0);
            for (a, ca) in col.iter().enumerate() {
                let s = col.iter().filter(|b| d2(ca, b) <= r2).count();
                if s > support {
                    (best, support) = (a, s);
                }
            }
            members.clear();
            members.extend(col.iter().copied().filter(|b| d2(&col[best], b) <= r2));
            median_and_spread(members, vals)
        })
    }
}

/// The per-channel median of `colours` and their spread about it: 1.4826 times their median
/// distance from it (the normal distribution's sigma from a median absolute deviation); `vals`
/// is scratch.
fn median_and_spread(colours: &[[f32; 3]], vals: &mut Vec<f32>) -> ([f32; 3], f32) {
    let mut mean = [0.0f32; 3];
    for (k, mk) in mean.iter_mut().enumerate() {
        vals.clear();
        vals.extend(colours.iter().map(|c| c[k]));
        *mk = median(vals);
    }
    vals.clear();
    vals.extend(colours.iter().map(|c| d2(c, &mean).sqrt()));
    (mean, 1.4826 * median(vals))
}

/// Squared distance between two colours.
fn d2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum()
}

/// The frames' size: at least three frames, all of one size.
fn check_frames(frames: &[RgbImage], what: &Path) -> Result<(u32, u32)> {
    if frames.len() < 3 {
        return Err(Error::invalid(what, format!("{} frames: a background from the recording needs at least 3", frames.len())));
    }
    let (w, h) = frames[0].dimensions();
    if let Some(p) = frames.iter().find(|p| p.dimensions() != (w, h)) {
        return Err(Error::invalid(what, format!("frames of different sizes: {}x{} and {}x{}", w, h, p.width(), p.height())));
    }
    Ok((w, h))
}

/// The median of `v` (reordered), the mean of the middle two for an even count.
fn median(v: &mut [f32]) -> f32 {
    v.sort_by(f32::total_cmp);
    if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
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
        let m = BackgroundModel::from_frames(&frames, &[], Path::new("videos/cam_01.mp4")).unwrap();
        assert_eq!(m.mean, vec![[100.0; 3], [100.0; 3]]);
        // The subject's two passes leave pixel 0's spread at the wall's (0), not at 100s.
        assert_eq!(m.spread[0], 0.0);
        let e = BackgroundModel::from_frames(&frames[..2], &[], Path::new("videos/cam_01.mp4")).unwrap_err().to_string();
        assert!(e.contains("cam_01") && e.contains("at least 3"), "{e}");
    }

    #[test]
    fn the_mode_keeps_the_background_seen_in_fewer_than_half_the_frames() {
        // Seven frames: the wall (100) is seen at pixel 0 in three, a subject of four colours
        // covers it in the other four. The median takes the subject's middle; the mode the wall.
        let cols = [[100, 100, 100], [200, 30, 30], [101, 99, 100], [210, 200, 30], [99, 100, 101], [220, 30, 200], [230, 220, 220]];
        let frames: Vec<RgbImage> = cols.iter().map(|&c| RgbImage::from_pixel(1, 1, image::Rgb(c))).collect();
        let what = Path::new("videos/cam_01.mp4");
        let cfg = |background| crate::segment::SegmentConfig { background, ..Default::default() };
        let mode = BackgroundModel::from_recording(&frames, &[], &cfg(BackgroundChoice::Mode), what).unwrap();
        assert_eq!(mode.mean[0], [100.0; 3]);
        // The spread of the wall's cluster only (its members 0 and sqrt(2) from its median).
        assert!((mode.spread[0] - 1.4826 * 2f32.sqrt()).abs() < 1e-4, "{}", mode.spread[0]);
        let median = BackgroundModel::from_recording(&frames, &[], &cfg(BackgroundChoice::Median), what).unwrap();
        assert_eq!(median.mean[0][0], 200.0, "the median's red is the subject's");
        assert_eq!("median".parse::<BackgroundChoice>(), Ok(BackgroundChoice::Median));
        assert!("wall".parse::<BackgroundChoice>().unwrap_err().contains("auto, plates, mode or median"));
    }

    #[test]
    fn a_subject_who_stays_is_left_out_where_a_detector_saw_him() {
        // Three pixels of a grey wall over seven frames. A subject of one colour stands on pixel 0
        // in five frames (the mode takes him for the wall) and on pixel 1 in all seven.
        let mut frames = vec![RgbImage::from_pixel(3, 1, image::Rgb([100, 100, 100])); 7];
        for (f, frame) in frames.iter_mut().enumerate() {
            if f < 5 {
                frame.put_pixel(0, 0, image::Rgb([180, 140, 120]));
            }
            frame.put_pixel(1, 0, image::Rgb([180, 140, 120]));
        }
        let what = Path::new("videos/cam_01.mp4");
        let plain = BackgroundModel::from_frames_mode(&frames, &[], MODE_RADIUS, what).unwrap();
        assert_eq!(plain.mean[0], [180.0, 140.0, 120.0], "without the detector, the subject is the background");
        // The detector saw him on pixels 0 and 1 wherever he was.
        let seen = |f: usize| {
            let mut m = Bitmask::new(3, 1);
            if f < 5 {
                m.set(0, 0);
            }
            m.set(1, 0);
            Some(m)
        };
        let left_out: Vec<Option<Bitmask>> = (0..7).map(seen).collect();
        for how in [BackgroundChoice::Mode, BackgroundChoice::Median] {
            let cfg = crate::segment::SegmentConfig { background: how, ..Default::default() };
            let bg = BackgroundModel::from_recording(&frames, &left_out, &cfg, what).unwrap();
            // Pixel 0 from the two frames that show it (MIN_FREE is 3: not enough), so it is
            // filled from its neighbours, as pixel 1 (no frame shows it) is: the wall either way.
            assert_eq!((bg.mean[0], bg.mean[1], bg.mean[2]), ([100.0; 3], [100.0; 3], [100.0; 3]), "{how:?}");
        }
        // Shown in three frames, pixel 0 comes from them.
        let mut three = left_out.clone();
        three[0].as_mut().unwrap().clear();
        three[0].as_mut().unwrap().set(1, 0);
        let bg = BackgroundModel::from_frames_mode(&frames, &three, MODE_RADIUS, what).unwrap();
        assert_eq!(bg.mean[0], [100.0; 3]);
        // Areas that do not fit the frames are refused.
        let e = BackgroundModel::from_frames_mode(&frames, &left_out[..2], MODE_RADIUS, what).unwrap_err().to_string();
        assert!(e.contains("2 areas") && e.contains("7 frames"), "{e}");
        let wrong = vec![Some(Bitmask::new(4, 1)); 7];
        let e = BackgroundModel::from_frames_mode(&frames, &wrong, MODE_RADIUS, what).unwrap_err().to_string();
        assert!(e.contains("cam_01") && e.contains("4x1"), "{e}");
    }

    #[test]
    fn a_background_from_frames_of_drifting_exposure_has_one_exposure() {
        // A 16x16 wall whose exposure drifts from 0.8 to 1.4 over seven frames. A subject covers
        // pixel (1, 1) in the last four (the bright ones), and a detector saw him there.
        let gains = [0.8f32, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4];
        let frames: Vec<RgbImage> = gains
            .iter()
            .enumerate()
            .map(|(f, g)| {
                let mut img = RgbImage::from_pixel(16, 16, image::Rgb([(100.0 * g) as u8; 3]));
                if f >= 3 {
                    img.put_pixel(1, 1, image::Rgb([200, 40, 40]));
                }
                img
            })
            .collect();
        let left_out: Vec<Option<Bitmask>> = (0..7)
            .map(|f| {
                let mut m = Bitmask::new(16, 16);
                if f >= 3 {
                    m.set(1, 1);
                }
                Some(m)
            })
            .collect();
        let what = Path::new("videos/cam_01.mp4");
        // The frames' gains against the typical (the fourth's), 0.8 / 1.1 to 1.4 / 1.1.
        let first = BackgroundModel::per_pixel(
            &frames,
            &left_out,
            &[1.0; 7],
            what,
            &|col: &[[f32; 3]], _: &mut Vec<[f32; 3]>, vals: &mut Vec<f32>| median_and_spread(col, vals),
        )
        .unwrap();
        let e = exposures(&first, &frames, &left_out);
        for (e, g) in e.iter().zip(gains) {
            assert!((e - g / 1.1).abs() < 0.01, "{e} against {}", g / 1.1);
        }
        for bg in [
            BackgroundModel::from_frames_mode(&frames, &left_out, MODE_RADIUS, what).unwrap(),
            BackgroundModel::from_frames(&frames, &left_out, what).unwrap(),
        ] {
            // Pixel (1, 1) comes from the three dark frames only, brought to the wall's typical
            // exposure (110) as every other pixel is: without it, it would be 80 or 90, a ghost.
            let (at, wall) = (bg.mean[17][0], bg.mean[0][0]);
            assert!((at - wall).abs() <= 1.0 && (wall - 110.0).abs() <= 1.0, "{at} against the wall's {wall}");
        }
        // A steady exposure is estimated once: every gain within the tolerance.
        let steady = vec![RgbImage::from_pixel(16, 16, image::Rgb([100; 3])); 3];
        let bg = BackgroundModel::from_frames_mode(&steady, &[], MODE_RADIUS, what).unwrap();
        assert!(exposures(&bg, &steady, &[]).iter().all(|g| *g == 1.0));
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
