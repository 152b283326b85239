//! The subject's size: a global scale (standing height) of the body model fitted to the first
//! frames' silhouettes. Each candidate height tracks those frames; the height whose tracked poses
//! explain the silhouettes best, by IoU (the paper's overlap cannot be used: a larger body always
//! covers more of the silhouette), wins. A coarse sweep, then a finer one around the best.

use crate::backend::Backend;
use crate::body::{BodyDims, BodyModel};
use crate::capture::Capture;
use crate::cpu::CpuBackend;
use crate::pso::fitness::FitnessKind;
use crate::pso::PsoConfig;
use crate::track::Tracker;
use crate::Result;

/// The coarse sweep's range of standing heights (m).
pub const HEIGHTS: std::ops::RangeInclusive<f32> = 1.40..=2.10;

/// A sentence for the user where the fitted height sits at an end of the sweep: the subject is
/// then likely outside it, or the calibration's scale is wrong (millimetres read as metres make
/// the rig a thousand times too large, and any body too small).
pub fn height_warning(height: f32) -> Option<String> {
    (height <= HEIGHTS.start() + 0.045 || height >= HEIGHTS.end() - 0.045).then(|| {
        format!(
            "the fitted height {height:.2} m is at an end of the {:.2} to {:.2} m sweep: a child or a very tall subject, \
             or a calibration in the wrong units (--units mm)?",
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
    let mut cpu = CpuBackend::new(model, &capture.cameras, cfg);
    let views = capture.cameras.len() as f64;
    let mut iou = 0.0;
    for (f, fr) in r.frames.iter().enumerate() {
        cpu.load_frame(&capture.views(f)?)?;
        let z: Vec<u32> = capture.silhouettes.counts(f).iter().map(|&c| c as u32).collect();
        iou += FitnessKind::Iou.score(&cpu.counts(&fr.pose), &z) / views;
    }
    Ok(iou / r.frames.len() as f64)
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

/// The build: the trunk's widths and depth and the limbs' and neck's radii together (the head's
/// size goes with the height; the joints' places stay), a slim subject to a broad one. IoU is
/// fair to a build as the overlap is not: a body too broad covers background, one too slim
/// leaves the subject uncovered, and both lose.
pub const GIRTHS: ScaleSearch = ScaleSearch {
    groups: &[(
        "girths",
        &["chest_width", "hip_width", "torso_depth", "upper_arm_radius", "forearm_radius", "thigh_radius", "shank_radius", "neck_radius"],
    )],
    scales: &[0.76, 0.82, 0.88, 0.94, 1.0, 1.06, 1.12],
};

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
    let mut dims = base;
    let mut table = Vec::new();
    for &(group, fields) in search.groups {
        let mut best: Option<ScaleScore> = None;
        for &scale in search.scales {
            let iou = tracked_iou(capture, dims.with_scaled(fields, scale), levels, cfg, &mut make)?;
            let s = ScaleScore { group, scale, iou };
            table.push(s);
            if best.map_or(true, |b| iou > b.iou) {
                best = Some(s);
            }
        }
        dims = dims.with_scaled(fields, best.expect("scales").scale);
    }
    Ok((dims, table))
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
        assert!(height_warning(2.10).unwrap().contains("--units mm") && height_warning(1.43).is_some());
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
