//! Where a keypoint detector saw the person, as an area of the picture to keep out of a
//! background learnt from the recording (`BackgroundModel::from_recording`), and where the
//! segmentation of that frame has no shadow rule (`segment::difference`).
//!
//! A subject who stays on one spot (on a treadmill, say) covers the same pixels in most frames,
//! and a background made of the frames' most common colour takes his trunk for the wall. Left
//! out where the detector puts him, each pixel's background comes from the frames where he is
//! elsewhere, and a pixel he covers in every frame is filled from the background around it
//! (`fill`). The area is drawn generously (a capsule per bone, the trunk filled, a disc for the
//! head and each hand and foot), and wider where it is left out of the background than where
//! the frame is segmented: leaving out too much only costs free frames, leaving out too little
//! keeps him in the background.

use super::{mask::MaskUse, SegmentConfig};
use crate::body::joints::{L, R};
use crate::error::{Error, Result};
use crate::keypoints::{read, ViewKeypoints};
use crate::silhouette::Bitmask;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The default of a bone's capsule radius in the person's area of the frame being segmented
/// (`SegmentConfig::person_radius`, `--seg-person-radius`), as a fraction of the median length
/// of the view's limb bones (a robust size: a detector's outlier stretches the box around the
/// keypoints, not the median). A limb's true half-width is about 0.15 of it, but where the
/// shadow rule is off and holes are filled a body drawn too wide takes the floor's shadow and
/// the gaps between his limbs for him. Masks' IoU, mean over the five synthetic clips of
/// `benches/background.sh` / the demo's cameras, with the background at one exposure and 0.3 left
/// out: 0.867 / 0.871 at 0.075, 0.865 / 0.884 at 0.1, 0.862 / 0.893 at 0.125, 0.857 / 0.899 at
/// 0.15, 0.844 / 0.906 at 0.2; the mean over the six clips is highest at 0.1 (BENCHMARKS.md,
/// "One exposure for the background").
pub const BONE_RADIUS: f32 = 0.1;

/// The default of a bone's capsule radius where the person is left out of a background learnt
/// from the recording (`SegmentConfig::left_out_radius`, `--seg-left-out-radius`), as
/// [`BONE_RADIUS`]: wider, since leaving out too much only costs free frames, while leaving out
/// too little keeps the edges of his shorts and his hair in the background wherever he stood
/// still. Masks' IoU as above, at 0.1 where the frame is segmented: 0.861 / 0.863 at 0.225,
/// 0.865 / 0.884 at 0.3, 0.867 / 0.883 at 0.375, 0.867 / 0.874 at 0.45; the mean over the six
/// clips is highest at 0.375.
pub const LEFT_OUT_RADIUS: f32 = 0.375;

/// The default of `SegmentConfig::person_threshold` (`--seg-person-threshold`): where keypoints
/// show the person in the frame being segmented, the colour threshold is this fraction of itself
/// (and there is no shadow rule, which takes skin before a pale wall for the wall in shadow).
/// Masks' IoU, mean over the five synthetic clips / the demo's cameras, before the hole fill:
/// 0.689 / 0.792 at 1, 0.685 / 0.806 at 0.7, 0.680 / 0.813 at 0.5, against 0.691 / 0.694 with
/// his area treated like the rest of the picture. Lifting the shadow rule is most of the demo's
/// gain; a lower threshold costs every synthetic clip more (BENCHMARKS.md, "No shadow rule where
/// the person is, and his holes filled").
pub const PERSON_THRESHOLD: f32 = 1.0;

/// The default of `SegmentConfig::person_near` (`--seg-person-near`): around the person's area
/// (bones of [`BONE_RADIUS`]), a band out to bones of this radius where a pixel that the threshold
/// or the shadow rule would call background is called by his colours instead (`segment::colours`).
/// His area is drawn thin, so that the floor's shadow and the gaps between his limbs are not
/// taken for him; his back, bent away from the line of his trunk, or his side before a pale wall
/// (skin there is the wall dimmed, near enough) lie outside it.
pub const NEAR_RADIUS: f32 = 0.4;

/// The default of `SegmentConfig::person_colours` (`--seg-person-colours`): the prior odds for
/// him of a pixel in his area that the threshold leaves unsure (`segment::colours`).
pub const PERSON_COLOURS: f32 = 1.0;

/// A limb bone longer than this many times the median limb bone is a detector's fault (an
/// outlier, someone else's joint) and is not drawn; the trunk's bones may be this much longer
/// again (its diagonals are about 1.7 limb bones).
pub const MAX_BONE: f32 = 2.0;

/// The limb bones: upper and lower arms and legs, left then right.
const LIMBS: [(usize, usize); 8] =
    [(L[0], L[1]), (L[1], L[2]), (R[0], R[1]), (R[1], R[2]), (L[3], L[4]), (L[4], L[5]), (R[3], R[4]), (R[4], R[5])];

/// The trunk's bones: across the shoulders and the hips, its sides and its diagonals.
const TRUNK: [(usize, usize); 6] = [(L[0], R[0]), (L[3], R[3]), (L[0], L[3]), (R[0], R[3]), (L[0], R[3]), (R[0], L[3])];

/// The area of the picture (`width` x `height`) where `view`'s person is, each bone a capsule of
/// `radius` times the median limb bone; empty for a view without a detection or with fewer than
/// two limb bones to tell its size by.
pub fn body_area(view: &ViewKeypoints, width: u32, height: u32, radius: f32) -> Bitmask {
    let mut m = Bitmask::new(width, height);
    let at = |j: usize| view.points.iter().find(|p| p.a as usize == j && p.b as usize == j).map(|p| [p.x, p.y]);
    let bone = |&(a, b): &(usize, usize)| at(a).zip(at(b)).map(|(p, q)| (a, b, p, q, (q[0] - p[0]).hypot(q[1] - p[1])));
    let limbs: Vec<_> = LIMBS.iter().filter_map(bone).collect();
    let Some(median) = limb_size(view) else { return m };
    let r = (radius * median).max(1.0);
    let trunk: Vec<_> = TRUNK.iter().filter_map(bone).filter(|t| t.4 <= 2.0 * MAX_BONE * median).collect();
    let kept: Vec<_> = limbs.into_iter().filter(|l| l.4 <= MAX_BONE * median).chain(trunk.iter().copied()).collect();
    let mut capsules: Vec<([f32; 2], [f32; 2], f32)> = kept.iter().map(|k| (k.2, k.3, r)).collect();
    // Hands and feet reach past the wrists and ankles (where a kept bone ends there).
    for j in [L[2], R[2], L[5], R[5]] {
        if let Some(p) = at(j).filter(|_| kept.iter().any(|k| k.1 == j)) {
            capsules.push((p, p, 1.5 * r));
        }
    }
    if trunk.len() == TRUNK.len() {
        let (ls, rs, lh, rh) = (at(L[0]).unwrap(), at(R[0]).unwrap(), at(L[3]).unwrap(), at(R[3]).unwrap());
        // The trunk, filled by rungs from the shoulders down to the hips.
        for k in 1..8 {
            let t = k as f32 / 8.0;
            capsules.push((lerp(ls, lh, t), lerp(rs, rh, t), r));
        }
        // The head: beyond the shoulders by about half the trunk (most layouts have no head top).
        let (s, h) = (lerp(ls, rs, 0.5), lerp(lh, rh, 0.5));
        capsules.push((s, lerp(s, h, -0.45), 1.6 * r));
    }
    for (p, q, r) in capsules {
        fill_capsule(&mut m, p, q, r);
    }
    m
}

/// The median length (px) of `view`'s limb bones, the size every radius here is a fraction of;
/// `None` with fewer than two to tell it by.
pub fn limb_size(view: &ViewKeypoints) -> Option<f32> {
    let at = |j: usize| view.points.iter().find(|p| p.a as usize == j && p.b as usize == j).map(|p| [p.x, p.y]);
    let mut lengths: Vec<f32> =
        LIMBS.iter().filter_map(|&(a, b)| at(a).zip(at(b)).map(|(p, q)| (q[0] - p[0]).hypot(q[1] - p[1]))).collect();
    lengths.sort_by(f32::total_cmp);
    (lengths.len() >= 2).then(|| lengths[lengths.len() / 2])
}

/// Where the person is in the frame being segmented: his area (bones of the config's
/// `person_radius`, where there is no shadow rule) and the band around it (out to bones of
/// `person_near`) where his colours may call a pixel his.
#[derive(Debug, Clone)]
pub struct PersonArea {
    pub his: Bitmask,
    pub near: Bitmask,
    /// The person mask of the frame, widened by the band, where there is one and the config
    /// cuts the silhouette to it or joins it (`MaskUse::Within`, `Union`, `Only`: `segment`).
    pub mask: Option<Bitmask>,
}

impl PersonArea {
    /// `view`'s person in a picture of `width` x `height`, as [`body_area`] draws it at `radius`
    /// and at `near`.
    pub fn new(view: &ViewKeypoints, width: u32, height: u32, radius: f32, near: f32) -> PersonArea {
        PersonArea { his: body_area(view, width, height, radius), near: body_area(view, width, height, near.max(radius)), mask: None }
    }

    /// With the frame's person `mask`, taken as `cfg.person_mask` says; `size` is the view's
    /// [`limb_size`], by which the mask is widened into the band.
    pub fn with_mask(mut self, mask: Bitmask, size: f32, cfg: &SegmentConfig) -> PersonArea {
        let band = |m: &Bitmask| widened(m, size, cfg.person_near - cfg.person_radius);
        match cfg.person_mask {
            MaskUse::None => {}
            MaskUse::Area => {
                self.near = self.near.union(&band(&mask));
                self.his = self.his.union(&mask);
            }
            MaskUse::Within => self.mask = Some(band(&mask)),
            MaskUse::Union | MaskUse::Only => self.mask = Some(mask),
        }
        self
    }
}

/// `m` widened by `share` of the limb `size` (at most the morphology's 31 px).
fn widened(m: &Bitmask, size: f32, share: f32) -> Bitmask {
    super::morph::dilate(m, (share.max(0.0) * size).round().clamp(0.0, 31.0) as u32)
}

fn lerp(a: [f32; 2], b: [f32; 2], t: f32) -> [f32; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Sets the pixels (centres) within `r` of the segment `p`-`q`.
fn fill_capsule(m: &mut Bitmask, p: [f32; 2], q: [f32; 2], r: f32) {
    let (w, h) = (m.width as f32, m.height as f32);
    let lo = [p[0].min(q[0]) - r, p[1].min(q[1]) - r];
    let hi = [p[0].max(q[0]) + r, p[1].max(q[1]) + r];
    if !(r.is_finite() && hi[0] >= 0.0 && hi[1] >= 0.0 && lo[0] < w && lo[1] < h) {
        return;
    }
    let (x0, x1) = (lo[0].max(0.0) as u32, hi[0].min(w - 1.0) as u32);
    let (y0, y1) = (lo[1].max(0.0) as u32, hi[1].min(h - 1.0) as u32);
    let d = [q[0] - p[0], q[1] - p[1]];
    let dd = d[0] * d[0] + d[1] * d[1];
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (u, v) = (x as f32 + 0.5 - p[0], y as f32 + 0.5 - p[1]);
            let t = if dd > 0.0 { ((u * d[0] + v * d[1]) / dd).clamp(0.0, 1.0) } else { 0.0 };
            let (e, f) = (u - t * d[0], v - t * d[1]);
            if e * e + f * f <= r * r {
                m.set(x, y);
            }
        }
    }
}

/// One camera's detections for the background: its keypoint files by frame number, and its
/// person masks where the folder has them (`mask`).
#[derive(Debug, Clone)]
pub struct PersonHints {
    files: HashMap<i64, PathBuf>,
    masks: HashMap<i64, PathBuf>,
}

impl PersonHints {
    /// Camera `name`'s files in the keypoint folder `dir` (`<name>/` or `<name>_json/`, as
    /// `--keypoints` reads them, and `<name>_mask/`); `None` where the folder has none for this
    /// camera.
    pub fn for_camera(dir: &Path, name: &str) -> Result<Option<PersonHints>> {
        if !dir.is_dir() {
            return Err(Error::invalid(dir, "no such keypoint folder"));
        }
        let Some(folder) = read::camera_folder(dir, name) else { return Ok(None) };
        let masks = dir.join(format!("{name}_mask"));
        let masks = if masks.is_dir() { read::files_by_number_of(&masks, "png")? } else { HashMap::new() };
        Ok(Some(PersonHints { files: read::files_by_number(&folder)?, masks }))
    }

    /// The area of frame `number` (`width` x `height`) to leave out of a background learnt from
    /// the recording: bones of `cfg.left_out_radius`, as in [`body_area`], and the person mask
    /// widened as far (unless `cfg.person_mask` is `none`); `None` where that frame has no file or
    /// no person in it.
    pub fn left_out(&self, number: i64, width: u32, height: u32, cfg: &SegmentConfig) -> Result<Option<Bitmask>> {
        let Some(view) = self.view(number)? else { return Ok(None) };
        let area = body_area(&view, width, height, cfg.left_out_radius);
        Ok(Some(match (self.mask(number, width, height, cfg)?, limb_size(&view)) {
            (Some(mask), Some(size)) => area.union(&widened(&mask, size, cfg.left_out_radius)),
            _ => area,
        }))
    }

    /// The person's [`PersonArea`] in frame `number` (bones of `cfg.person_radius`, the band out
    /// to `cfg.person_near`, the person mask as `cfg.person_mask` says); `None` where that frame
    /// has no file or no person in it.
    pub fn person(&self, number: i64, width: u32, height: u32, cfg: &SegmentConfig) -> Result<Option<PersonArea>> {
        let Some(view) = self.view(number)? else { return Ok(None) };
        let area = PersonArea::new(&view, width, height, cfg.person_radius, cfg.person_near);
        Ok(Some(match (self.mask(number, width, height, cfg)?, limb_size(&view)) {
            (Some(mask), Some(size)) => area.with_mask(mask, size, cfg),
            _ => area,
        }))
    }

    fn mask(&self, number: i64, width: u32, height: u32, cfg: &SegmentConfig) -> Result<Option<Bitmask>> {
        match self.masks.get(&number) {
            Some(path) if cfg.person_mask != MaskUse::None => super::mask::read(path, width, height).map(Some),
            _ => Ok(None),
        }
    }

    fn view(&self, number: i64) -> Result<Option<ViewKeypoints>> {
        let Some(path) = self.files.get(&number) else { return Ok(None) };
        let (view, _) = read::read_file(path)?;
        Ok((!view.points.is_empty()).then_some(view))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keypoints::Point;

    fn view(points: &[(usize, f32, f32)]) -> ViewKeypoints {
        let points =
            points.iter().enumerate().map(|(i, &(j, x, y))| Point { a: j as u32, b: j as u32, mirror: i as u32, x, y, w: 1.0 }).collect();
        ViewKeypoints { points, sigma2: 1.0 }
    }

    #[test]
    fn an_arm_is_a_capsule_and_the_trunk_is_filled() {
        // Limb bones of 40, 40 and 25 px: the median is 40, capsules of radius 6 at 0.15.
        let r = 0.15;
        let v = view(&[
            (L[0], 20.0, 20.0),
            (L[1], 20.0, 60.0),
            (L[2], 20.0, 100.0),
            (R[0], 60.0, 20.0),
            (L[3], 25.0, 80.0),
            (L[4], 25.0, 105.0),
            (R[3], 55.0, 80.0),
        ]);
        let m = body_area(&v, 100, 160, r);
        assert_eq!(r * 40.0, 6.0);
        // Along the upper arm, within 6 px of it (pixel centres), and not beyond.
        assert!(m.get(20, 40) && m.get(15, 40) && !m.get(12, 40));
        // Inside the trunk, far from any bone's line.
        assert!(m.get(40, 50));
        // The head above the shoulders' middle (45 % of the trunk's 60 px up from y = 20).
        assert!(m.get(40, 0) && !m.get(80, 150));
        // An empty view, or one limb bone, leaves nothing out; a capsule outside the picture sets nothing.
        assert_eq!(body_area(&ViewKeypoints::default(), 100, 160, r).count(), 0);
        assert_eq!(body_area(&view(&[(L[0], 20.0, 20.0), (L[1], 20.0, 60.0)]), 100, 160, r).count(), 0);
        let far = view(&[(L[0], -500.0, -500.0), (L[1], -400.0, -500.0), (L[2], -300.0, -500.0)]);
        assert_eq!(body_area(&far, 100, 160, r).count(), 0);
        // Twice the radius: 12 px off the arm is in.
        assert!(body_area(&v, 100, 160, 2.0 * r).get(9, 40));
        // A person's area and its band; a band narrower than the area is the area.
        let a = PersonArea::new(&v, 100, 160, r, 2.0 * r);
        assert!(a.his.words == m.words && a.near.get(9, 40) && !a.his.get(9, 40) && a.mask.is_none());
        assert!(PersonArea::new(&v, 100, 160, r, 0.0).near.words == m.words);
    }

    #[test]
    fn a_bone_to_an_outlier_is_not_drawn() {
        // The left wrist is an outlier 300 px off: its bone is 7.5 times the median and is left out.
        let v = view(&[(L[0], 20.0, 20.0), (L[1], 20.0, 60.0), (L[2], 320.0, 60.0), (R[0], 60.0, 20.0), (R[1], 60.0, 60.0)]);
        let m = body_area(&v, 400, 100, BONE_RADIUS);
        assert!(m.get(20, 40) && m.get(60, 40));
        assert!(!m.get(200, 60) && !m.get(320, 60), "neither the bone to the outlier nor its hand");
    }
}
