//! The subject's size: a global scale (standing height) of the body model fitted to the first
//! frames' silhouettes. Each candidate height tracks those frames; the height whose tracked poses
//! explain the silhouettes best, by IoU (the paper's overlap cannot be used: a larger body always
//! covers more of the silhouette), wins. A coarse sweep, then a finer one around the best.

use crate::backend::Backend;
use crate::body::{BodyDims, BodyModel, Pose};
use crate::camera::Camera;
use crate::capture::Capture;
use crate::cpu::CpuBackend;
use crate::pso::fitness::FitnessKind;
use crate::pso::PsoConfig;
use crate::record::{GroupScale, ShapeFit};
use crate::silhouette::Bitmask;
use crate::track::Tracker;
use crate::Result;
use std::borrow::Cow;

pub mod body;

/// The coarse sweep's range of standing heights (m).
pub const HEIGHTS: std::ops::RangeInclusive<f32> = 1.40..=2.10;

/// A sentence for the user where the fitted height sits at an end of the sweep: the subject is
/// then likely outside it, or the calibration's scale is wrong (millimetres read as metres make
/// the rig a thousand times too large, and any body too small).
pub fn height_warning(height: f32) -> Option<String> {
    (height <= HEIGHTS.start() + 0.045 || height >= HEIGHTS.end() - 0.045).then(|| {
        format!(
            "the fitted height {height:.2} m is at an end of the {:.2} to {:.2} m sweep: a child or a very tall subject, \
             or a calibration in the wrong units (`units` mm)?",
            HEIGHTS.start(),
            HEIGHTS.end()
        )
    })
}

/// One candidate: its height and the mean IoU per view over the fitted frames.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct HeightScore {
    pub height: f32,
    pub iou: f64,
}

/// Tracks `capture` (its frames as loaded; one or a few are enough) with the body `base` scaled
/// to each candidate height, on the backend `make` builds for each model, and returns the best
/// body and every candidate's score (coarse 1.40 to 2.10 m by 5 cm, then 1 cm steps around the
/// best).
pub fn fit_height(
    capture: &Capture,
    base: BodyDims,
    levels: u32,
    cfg: PsoConfig,
    mut make: impl FnMut(&BodyModel) -> Result<Box<dyn Backend>>,
) -> Result<(BodyDims, Vec<HeightScore>)> {
    let mut score = |h: f32| -> Result<HeightScore> {
        Ok(HeightScore { height: h, iou: tracked_iou(capture, base.scaled_to(h), levels, cfg, &mut make)? })
    };
    let mut table = Vec::new();
    for i in 0..=14 {
        table.push(score(HEIGHTS.start() + 0.05 * i as f32)?);
    }
    let coarse = *table.iter().max_by(|a, b| a.iou.total_cmp(&b.iou)).expect("candidates");
    for d in [-4, -3, -2, -1, 1, 2, 3, 4] {
        table.push(score(coarse.height + 0.01 * d as f32)?);
    }
    table.sort_by(|a, b| a.height.total_cmp(&b.height));
    let best = *table.iter().max_by(|a, b| a.iou.total_cmp(&b.iou)).expect("candidates");
    Ok((base.scaled_to(best.height), table))
}

/// Tracks `capture` with the body `dims` and returns the mean IoU per view of the tracked poses.
fn tracked_iou(
    capture: &Capture,
    dims: BodyDims,
    levels: u32,
    cfg: PsoConfig,
    make: &mut impl FnMut(&BodyModel) -> Result<Box<dyn Backend>>,
) -> Result<f64> {
    let model = BodyModel::new(dims, levels);
    let mut backend = make(&model)?;
    let mut t = Tracker { backend: backend.as_mut(), skeleton: model.skeleton.clone(), cfg, levels };
    let r = t.track(capture, |_, _, _| {})?;
    let poses: Vec<Pose> = r.frames.iter().map(|f| f.pose).collect();
    posed_iou(&capture.cameras, &poses, dims, levels, cfg, |f| capture.views(f))
}

/// The mean IoU per view of `poses[f]` rendered with the body `dims` against `views(f)` (the
/// silhouettes of frame `f`, one per camera of `cams`, read as needed).
fn posed_iou<'a>(
    cams: &[Camera],
    poses: &[Pose],
    dims: BodyDims,
    levels: u32,
    cfg: PsoConfig,
    views: impl Fn(usize) -> Result<Cow<'a, [Bitmask]>>,
) -> Result<f64> {
    let mut cpu = CpuBackend::new(BodyModel::new(dims, levels), cams, cfg);
    let mut iou = 0.0;
    for (f, pose) in poses.iter().enumerate() {
        let v = views(f)?;
        cpu.load_frame(&v)?;
        let z: Vec<u32> = v.iter().map(|m| m.count() as u32).collect();
        iou += FitnessKind::Iou.score(&cpu.counts(pose), &z) / cams.len() as f64;
    }
    Ok(iou / poses.len().max(1) as f64)
}

/// A search over scales of groups of body-file fields ([`fit_scales`]): each group in turn, the
/// others kept at their best so far.
#[derive(Debug, Clone, Copy)]
pub struct ScaleSearch {
    /// Each group's name and body-file fields.
    pub groups: &'static [(&'static str, &'static [&'static str])],
    /// The scales tried for each group.
    pub scales: &'static [f32],
}

/// The limbs' lengths: the legs, then the arms, each scaled 0.88 to 1.12 in 4 % steps.
pub const LIMBS: ScaleSearch = ScaleSearch {
    groups: &[("legs", &["thigh", "shank"]), ("arms", &["upper_arm", "forearm", "hand"])],
    scales: &[0.88, 0.92, 0.96, 1.0, 1.04, 1.08, 1.12],
};

/// The build's fields: the trunk's widths and depth and the limbs' and neck's radii.
pub const GIRTH_FIELDS: &[&str] =
    &["chest_width", "hip_width", "torso_depth", "upper_arm_radius", "forearm_radius", "thigh_radius", "shank_radius", "neck_radius"];

/// The head's fields: its height above the head joint and its radius.
pub const HEAD_FIELDS: &[&str] = &["head_top", "head_radius"];

/// The build: [`GIRTH_FIELDS`] together (the head's size goes with the height; the joints'
/// places stay), a slim subject to a broad one. IoU is fair to a build as the overlap is not: a
/// body too broad covers background, one too slim leaves the subject uncovered, and both lose.
pub const GIRTHS: ScaleSearch = ScaleSearch { groups: &[("girths", GIRTH_FIELDS)], scales: &[0.76, 0.82, 0.88, 0.94, 1.0, 1.06, 1.12] };

/// The shape fitted to poses already tracked ([`fit_scales_posed`], `track`'s measured body):
/// the build, then the head (hair, a cap), each 0.88 to 1.3 times the body's in 6 % steps. The
/// lengths are the keypoints' to measure; the silhouettes tell the size around them.
pub const SHAPE: ScaleSearch =
    ScaleSearch { groups: &[("girths", GIRTH_FIELDS), ("head", HEAD_FIELDS)], scales: &[0.88, 0.94, 1.0, 1.06, 1.12, 1.18, 1.24, 1.3] };

/// The frames `track` fits [`SHAPE`] on: the take's first, tracked with the body before it.
pub const SHAPE_FRAMES: usize = 10;

/// One candidate of [`fit_scales`].
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ScaleScore {
    pub group: &'static str,
    pub scale: f32,
    pub iou: f64,
}

/// The body `base` after its height, by `search`: each group in turn scaled by each of its
/// scales (the others kept at their best so far), and the scale whose tracked poses give the best
/// IoU kept.
pub fn fit_scales(
    capture: &Capture,
    base: BodyDims,
    search: &ScaleSearch,
    levels: u32,
    cfg: PsoConfig,
    mut make: impl FnMut(&BodyModel) -> Result<Box<dyn Backend>>,
) -> Result<(BodyDims, Vec<ScaleScore>)> {
    let (dims, table, _) = search_scales(base, search, |d| tracked_iou(capture, d, levels, cfg, &mut make))?;
    Ok((dims, table))
}

/// Each group of `search` in turn scaled by each of its scales (the others kept at their best
/// so far, `base` to start), scored by `score`: the best body, every candidate's score, and each
/// group's choice (the first of equal scores).
fn search_scales(
    base: BodyDims,
    search: &ScaleSearch,
    mut score: impl FnMut(BodyDims) -> Result<f64>,
) -> Result<(BodyDims, Vec<ScaleScore>, Vec<ScaleScore>)> {
    let (mut dims, mut table, mut chosen) = (base, Vec::new(), Vec::new());
    for &(group, fields) in search.groups {
        let mut best: Option<ScaleScore> = None;
        for &scale in search.scales {
            let s = ScaleScore { group, scale, iou: score(dims.with_scaled(fields, scale))? };
            table.push(s);
            if best.map_or(true, |b| s.iou > b.iou) {
                best = Some(s);
            }
        }
        let best = best.expect("scales");
        dims = dims.with_scaled(fields, best.scale);
        chosen.push(best);
    }
    Ok((dims, table, chosen))
}

/// The body `base` with each group of `search` in turn scaled to the scale whose body best
/// explains `views` (`[frame][camera]`, for the cameras `cams`) in the poses `poses`, tracked
/// before with `base`: no tracking, so a candidate costs a render of those frames. Also what was
/// chosen, and every candidate's mean IoU per view.
pub fn fit_scales_posed(
    cams: &[Camera],
    views: &[Vec<Bitmask>],
    poses: &[Pose],
    base: BodyDims,
    search: &ScaleSearch,
    levels: u32,
    cfg: PsoConfig,
) -> Result<(BodyDims, ShapeFit, Vec<ScaleScore>)> {
    let score = |d| posed_iou(cams, poses, d, levels, cfg, |f| Ok(Cow::Borrowed(&views[f][..])));
    let before = score(base)?;
    let (dims, table, chosen) = search_scales(base, search, score)?;
    let scales = chosen.iter().map(|c| GroupScale { group: c.group.to_string(), scale: c.scale }).collect();
    let after = chosen.last().map_or(before, |c| c.iou);
    Ok((dims, ShapeFit { frames: poses.len(), iou_before: before, iou_after: after, scales }, table))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::studio_rig;

    #[test]
    fn finds_the_height_of_a_shorter_subject() {
        let truth = BodyDims::default().scaled_to(1.62);
        let cams = studio_rig(4, 160, 128);
        let mut pose = crate::body::skeleton::t_pose(&truth);
        pose[12] = 1.2; // arms down a little
        pose[18] = 1.2;
        let observed = CpuBackend::new(BodyModel::new(truth, 2), &cams, PsoConfig::default()).render(&pose);
        let capture = Capture::from_masks(cams.clone(), vec![observed]);
        let cfg = PsoConfig { passes: 1, first_passes: 1, ..PsoConfig::default() };
        let (fit, table) =
            fit_height(&capture, BodyDims::default(), 1, cfg, |m| Ok(Box::new(CpuBackend::new(m.clone(), &cams, cfg)))).unwrap();
        assert!((fit.height() - 1.62).abs() <= 0.04, "fitted {} m; table {table:?}", fit.height());
        assert!(height_warning(fit.height()).is_none());
        assert!(height_warning(2.10).unwrap().contains("`units` mm") && height_warning(1.43).is_some());
    }

    #[test]
    fn fits_limb_lengths_both_ways() {
        // (arms, legs) of the synthetic subject, against the default body.
        for (arms, legs) in [(1.08, 0.92), (0.92, 1.04)] {
            let base = BodyDims::default();
            let [(_, leg_fields), (_, arm_fields)] = LIMBS.groups else { unreachable!("legs and arms") };
            let truth = base.with_scaled(arm_fields, arms).with_scaled(leg_fields, legs);
            let cams = studio_rig(6, 240, 192);
            let mut pose = crate::body::skeleton::t_pose(&truth);
            pose[12] = 0.6; // arms lowered a little
            pose[18] = 0.6;
            let observed = CpuBackend::new(BodyModel::new(truth, 2), &cams, PsoConfig::default()).render(&pose);
            let capture = Capture::from_masks(cams.clone(), vec![observed]);
            let cfg = PsoConfig { passes: 1, first_passes: 1, ..PsoConfig::default() };
            let (fit, table) =
                fit_scales(&capture, base, &LIMBS, 1, cfg, |m| Ok(Box::new(CpuBackend::new(m.clone(), &cams, cfg)))).unwrap();
            // Within one step of the scale grid.
            let (a, l) = (fit.forearm / base.forearm, fit.thigh / base.thigh);
            assert!((a - arms).abs() <= 0.041 && (l - legs).abs() <= 0.041, "arms {a} for {arms}, legs {l} for {legs}; {table:?}");
        }
    }

    #[test]
    fn fits_the_build_and_the_head_to_poses_already_tracked() {
        // A broad subject with a large head, in two poses the tracker found (here: the truth's).
        let base = BodyDims::default();
        for (girth, head) in [(1.12, 1.24), (0.94, 1.0)] {
            let truth = base.with_scaled(GIRTH_FIELDS, girth).with_scaled(HEAD_FIELDS, head);
            let cams = studio_rig(6, 240, 192);
            let mut poses = vec![crate::body::skeleton::t_pose(&truth); 2];
            poses[0][12] = 0.6;
            poses[1][18] = 1.2;
            let cpu = CpuBackend::new(BodyModel::new(truth, 2), &cams, PsoConfig::default());
            let views: Vec<Vec<Bitmask>> = poses.iter().map(|p| cpu.render(p)).collect();
            let (fit, shape, table) = fit_scales_posed(&cams, &views, &poses, base, &SHAPE, 1, PsoConfig::default()).unwrap();
            let (g, h) = (fit.thigh_radius / base.thigh_radius, fit.head_top / base.head_top);
            assert!((g - girth).abs() <= 0.031 && (h - head).abs() <= 0.031, "girths x {g} for {girth}, head x {h} for {head}; {table:?}");
            assert_eq!((fit.thigh, fit.upper_arm, fit.head_radius / base.head_radius), (base.thigh, base.upper_arm, h), "lengths stay");
            // What was chosen is what the body has.
            assert_eq!(shape.scales.iter().map(|s| s.scale).collect::<Vec<_>>(), [g, h]);
            assert!(shape.iou_after >= shape.iou_before && shape.iou_after > 0.9, "{shape:?}");
            assert!(shape.describe().contains("girths x") && shape.describe().contains("2 frames"));
        }
    }

    #[test]
    fn fits_a_slim_and_a_broad_build() {
        for girth in [0.82, 1.06] {
            let base = BodyDims::default();
            let truth = base.with_scaled(GIRTHS.groups[0].1, girth);
            let cams = studio_rig(6, 240, 192);
            let mut pose = crate::body::skeleton::t_pose(&truth);
            pose[12] = 0.6;
            pose[18] = 0.6;
            let observed = CpuBackend::new(BodyModel::new(truth, 2), &cams, PsoConfig::default()).render(&pose);
            let capture = Capture::from_masks(cams.clone(), vec![observed]);
            let cfg = PsoConfig { passes: 1, first_passes: 1, ..PsoConfig::default() };
            let (fit, table) =
                fit_scales(&capture, base, &GIRTHS, 1, cfg, |m| Ok(Box::new(CpuBackend::new(m.clone(), &cams, cfg)))).unwrap();
            let g = fit.thigh_radius / base.thigh_radius;
            assert!((g - girth).abs() <= 0.061, "girths x {g} for {girth}; {table:?}");
            assert_eq!((fit.thigh, fit.head_radius), (base.thigh, base.head_radius), "lengths and the head stay");
        }
    }
}
