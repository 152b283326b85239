//! The cameras' poses refined from the 2-D keypoints of a take (`track --refine-cameras`): a
//! calibration good to 5 to 15 px (as the Pose2Sim demo's) puts a limb 40 to 60 px wide off its
//! silhouette in some views, and no pose fits them all.
//!
//! A bundle adjustment over the cameras alone: each keypoint group (one joint in one frame, seen
//! by 3 or more views) is triangulated from the cameras, so the points are a function of them, and
//! Levenberg-Marquardt fits every camera's rotation and translation to the reprojection errors
//! (pixels, Huber-weighted past [`HUBER_PX`]). A view that misses its point by more than
//! [`OUTLIER_PX`] is left out of it (`keypoints::triangulate`); the inliers are chosen again in each of [`ROUNDS`] rounds.
//! The intrinsics and the distortion stay as calibrated.
//!
//! The keypoints alone pin the cameras badly in two ways: a similarity of the whole scene (7
//! degrees of freedom) changes no reprojection, and a turn and a sideways shift of one camera that
//! nearly cancel change little (a 1.2 m volume filmed from 3 m). Without a prior, the demo's
//! cameras drift 9 to 14 cm and 2° for the same reprojection error. So each camera is held to its
//! calibrated pose by a prior of what a calibration is good to ([`CALIBRATION_MOVE_M`],
//! [`CALIBRATION_TURN_DEG`]): it keeps the world frame (its floor, its units) the calibration's.
//! A refinement that would still move a camera more than [`MAX_MOVE_M`] or turn it more than
//! [`MAX_TURN_DEG`] is refused: keypoints that disagree with a calibration that much point to a
//! wrong file or another person, not to a calibration error.

use crate::camera::{align, Camera};
use crate::keypoints::triangulate::{
    centre, groups, pixels, poses, project, ray, triangulate, triangulate_all, Group, Obs, Pose, OUTLIER_PX,
};
use crate::keypoints::Keypoints;
use glam::{DMat3, DVec2, DVec3};

/// Rounds of choosing the inliers, then fitting every camera to them.
pub const ROUNDS: usize = 3;
/// The most a camera may move (metres) or turn (degrees) before the refinement is refused.
pub const MAX_MOVE_M: f64 = 0.15;
pub const MAX_TURN_DEG: f64 = 5.0;
/// Residuals over this (pixels) count linearly (Huber): a left/right swap of the detector must
/// not pull a camera.
pub const HUBER_PX: f64 = 8.0;
/// What the calibration is taken to be good to, per camera (the prior's spread): the demo's
/// README gives 1 to 4 cm.
pub const CALIBRATION_MOVE_M: f64 = 0.02;
pub const CALIBRATION_TURN_DEG: f64 = 0.3;
/// The keypoints' own noise the prior is weighed against (pixels; the demo's median error after
/// refinement is 6 to 7.5 px).
const PRIOR_PX: f64 = 5.0;
/// A camera with fewer keypoints than this in triangulated points keeps its calibrated pose.
pub const MIN_POINTS: usize = 30;
const LM_STEPS: usize = 10;

/// How one camera changed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CameraChange {
    pub camera: String,
    /// Its keypoints in triangulated points (the last round's).
    pub points: usize,
    /// Median reprojection error of those keypoints (pixels) with the calibrated cameras and with
    /// the refined ones.
    pub before_px: f64,
    pub after_px: f64,
    /// How far the camera is from its calibration in the lab's frame (after the refined rig is
    /// brought back onto it): the residual.
    pub moved_m: f64,
    pub turned_deg: f64,
    /// False where it had too few points and kept its calibrated pose.
    pub refined: bool,
}

/// What the refined rig is brought back onto (`track --lab-frame`).
///
/// The default is the subject: a lab locates its force plates and other sensors with the same
/// calibration, so the joints belong where it puts the subject, and refining (which corrects
/// how the views agree, not where the lab is) should not move them. On the Pose2Sim demo the
/// cameras' similarity alone left the joints 5.9 cm off the calibrated run's, the subject anchor
/// 0.7 cm (BENCHMARKS.md, "The lab's frame kept after refining"). Where the calibration's errors
/// are known to be about the truth with no shift of their own (the synthetic test), the cameras
/// are the better anchor: 0.4 cm from the truth against the subject's 1.8 cm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Anchor {
    /// The calibrated cameras: the similarity that best maps the refined centres and axes onto
    /// them; the subject lands where the corrected cameras see him.
    Cameras,
    /// Then also the subject: shifted back where the calibrated cameras triangulate his keypoints
    /// (`subject_shift`), so that the joints stay where a run without refining puts them, the
    /// calibration's own errors at the subject included.
    #[default]
    Subject,
}
crate::choices::named_choices!(Anchor, "lab frame", { Cameras => "cameras", Subject => "subject" });

/// What bringing the refined rig back onto the calibration's frame took out
/// (`camera::align`): the similarity's scale and turn, and how far it moved the refined cameras
/// on average.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LabFrame {
    pub scale: f64,
    pub turned_deg: f64,
    pub moved_m: f64,
    /// How far the subject's points were shifted after the cameras' similarity (metres; 0 with
    /// [`Anchor::Cameras`]).
    #[serde(default)]
    pub subject_shift_m: f64,
}

/// A refined rig.
#[derive(Debug, Clone)]
pub struct Refined {
    pub cameras: Vec<Camera>,
    /// Per camera, how it differs from its calibration in the lab's frame: the residual.
    pub changes: Vec<CameraChange>,
    pub lab: LabFrame,
}

/// The cameras refined from `keypoints` (`[frame][camera]`, in `cams`' order) in the
/// calibration's frame, and how each changed; an error (for the user, naming what is wrong)
/// where it cannot or must not be done.
pub fn refine(cams: &[Camera], keypoints: &Keypoints, anchor: Anchor) -> Result<Refined, String> {
    if cams.len() < 3 {
        return Err(format!("refining the cameras needs 3 or more, and there are {}", cams.len()));
    }
    let groups = groups(cams, keypoints);
    let original = poses(cams);
    let mut pose = original.clone();
    let before = errors(cams, &pose, &groups);
    let refined: Vec<bool> = before.iter().map(|e| e.len() >= MIN_POINTS).collect();
    for _ in 0..ROUNDS {
        // The inliers and their Huber weights are fixed for the round, so that the cost it
        // minimises is smooth.
        let inliers: Vec<Vec<(Obs, f64)>> = triangulate_all(cams, &pose, &groups)
            .into_iter()
            .map(|(x, obs)| {
                obs.into_iter()
                    .map(|o| {
                        let e = pixels(cams, &pose, &o, x);
                        (o, if e > HUBER_PX { (HUBER_PX / e).sqrt() } else { 1.0 })
                    })
                    .collect()
            })
            .collect();
        pose = fit_poses(cams, &pose, &original, &inliers, &refined);
    }
    let after = errors(cams, &pose, &groups);
    let mut out = cams.to_vec();
    for (k, cam) in out.iter_mut().enumerate() {
        if !refined[k] {
            continue;
        }
        cam.rotation = crate::camera::matrix_to_rodrigues(pose[k].0);
        cam.translation = pose[k].1.into();
    }
    let lab = back_onto_lab(cams, &mut out, &refined, &groups, anchor);
    let mut changes = Vec::new();
    for (k, cam) in out.iter().enumerate() {
        let turned = crate::camera::matrix_to_rodrigues(cam.rotation_matrix() * original[k].0.transpose());
        changes.push(CameraChange {
            camera: cam.name.clone(),
            points: after[k].len(),
            before_px: median(&before[k]),
            after_px: median(&after[k]),
            moved_m: (cam.centre() - cams[k].centre()).length(),
            turned_deg: DVec3::from(turned).length().to_degrees(),
            refined: refined[k],
        });
    }
    if !refined.iter().any(|&r| r) {
        return Err(format!("no camera has {MIN_POINTS} keypoints in points that 3 or more views saw"));
    }
    if let Some(c) = changes.iter().find(|c| c.moved_m > MAX_MOVE_M || c.turned_deg > MAX_TURN_DEG) {
        return Err(format!(
            "{} would move {:.0} cm and turn {:.1}° (more than {:.0} cm or {MAX_TURN_DEG}°): the keypoints disagree with the calibration more than a calibration error would, so it is kept",
            c.camera,
            c.moved_m * 100.0,
            c.turned_deg,
            MAX_MOVE_M * 100.0
        ));
    }
    Ok(Refined { cameras: out, changes, lab })
}

/// Brings the refined rig `out` back onto the lab's frame: a similarity of the whole rig changes
/// no reprojection, so the one that best maps the refined cameras onto the calibrated `cams` is
/// taken out (the cameras kept as calibrated stay as they are), then, with `Anchor::Subject`, the
/// shift that brings the subject's points back where the calibration puts them.
fn back_onto_lab(cams: &[Camera], out: &mut [Camera], refined: &[bool], groups: &[Group], anchor: Anchor) -> LabFrame {
    let sim = align::similarity(&out.iter().collect::<Vec<_>>(), &cams.iter().collect::<Vec<_>>());
    let aligned: Vec<Camera> = out.iter().enumerate().map(|(k, c)| if refined[k] { sim.apply(c) } else { c.clone() }).collect();
    let shift = match anchor {
        Anchor::Cameras => DVec3::ZERO,
        Anchor::Subject => subject_shift(cams, &poses(cams), &poses(&aligned), groups),
    };
    let count = refined.iter().filter(|&&r| r).count().max(1) as f64;
    let mut moved = 0.0;
    for (k, cam) in out.iter_mut().enumerate().filter(|(k, _)| refined[*k]) {
        let back = align::Similarity { scale: 1.0, turn: DMat3::IDENTITY, shift }.apply(&aligned[k]);
        moved += (back.centre() - cam.centre()).length() / count;
        *cam = back;
    }
    LabFrame { scale: sim.scale, turned_deg: sim.turned_deg(), moved_m: moved, subject_shift_m: shift.length() }
}

/// The shift that brings the points triangulated with the rig `refined` onto those triangulated
/// with the calibration (`original`), per axis the median of their differences (a group one rig
/// triangulates from other views than the other must not pull it). The cameras' similarity is
/// not the same: a turn of 1° of a camera 4 m away moves its rays 7 cm at the subject and its
/// centre not at all, so the subject moves while the cameras barely do (the demo's joints came
/// out 5.9 cm off the calibrated run's with the cameras' similarity alone). Zero where no group
/// triangulates with both.
fn subject_shift(cams: &[Camera], original: &[Pose], refined: &[Pose], groups: &[Group]) -> DVec3 {
    let mut d: [Vec<f64>; 3] = Default::default();
    for g in groups {
        let given = triangulate(cams, original, g.obs.clone());
        let ours = triangulate(cams, refined, g.obs.clone());
        if let (Some((a, _)), Some((b, _))) = (given, ours) {
            (0..3).for_each(|i| d[i].push(a[i] - b[i]));
        }
    }
    if d[0].is_empty() {
        return DVec3::ZERO;
    }
    DVec3::new(median(&d[0]), median(&d[1]), median(&d[2]))
}

/// One line per camera for the user.
pub fn describe(changes: &[CameraChange]) -> Vec<String> {
    changes
        .iter()
        .map(|c| {
            if c.refined {
                format!(
                    "{}: median reprojection error {:.1} -> {:.1} px over {} keypoints; moved {:.1} cm, turned {:.2}°",
                    c.camera,
                    c.before_px,
                    c.after_px,
                    c.points,
                    c.moved_m * 100.0,
                    c.turned_deg
                )
            } else {
                format!("{}: kept as calibrated ({} keypoints, fewer than {MIN_POINTS})", c.camera, c.points)
            }
        })
        .collect()
}

/// Per camera, the reprojection errors (pixels) of its keypoints in the points triangulated with
/// `pose`.
fn errors(cams: &[Camera], pose: &[Pose], groups: &[Group]) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new(); cams.len()];
    for (x, obs) in triangulate_all(cams, pose, groups) {
        for o in obs {
            let e = pixels(cams, pose, &o, x);
            if e.is_finite() {
                out[o.cam].push(e);
            }
        }
    }
    out
}

/// The middle value (the upper one of an even count; NaN for none).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(f64::NAN)
}

/// `pose` moved by the turn `w` (the rotation becomes exp(w) r) and the shift `t` of a camera's
/// six parameters `[w, t]`.
fn moved(pose: Pose, d: &[f64]) -> Pose {
    let w = DVec3::new(d[0], d[1], d[2]);
    let turn = if w.length() > 1e-300 { DMat3::from_axis_angle(w.normalize(), w.length()) } else { DMat3::IDENTITY };
    (turn * pose.0, pose.1 + DVec3::new(d[3], d[4], d[5]))
}

/// Every weighted reprojection residual (pixels, x and y) of `inliers`, each group's point
/// triangulated from the cameras at `pose`: the points are a function of the cameras, so that only
/// the cameras are unknowns.
fn residuals(cams: &[Camera], pose: &[Pose], original: &[Pose], inliers: &[Vec<(Obs, f64)>]) -> Vec<f64> {
    let mut r = Vec::new();
    // The prior: each camera's turn and move from its calibrated pose, in units of what the
    // calibration is good to, as pixels of keypoint noise.
    for (p, o) in pose.iter().zip(original) {
        let turn = DVec3::from(crate::camera::matrix_to_rodrigues(p.0 * o.0.transpose())) * (PRIOR_PX / CALIBRATION_TURN_DEG.to_radians());
        let shift = (centre(*p) - centre(*o)) * (PRIOR_PX / CALIBRATION_MOVE_M);
        r.extend([turn.x, turn.y, turn.z, shift.x, shift.y, shift.z]);
    }
    for g in inliers {
        let rays: Vec<(DVec3, DVec3)> = g.iter().map(|(o, _)| ray(pose[o.cam], o.xy)).collect();
        let x = crate::geometry::nearest_point(&rays);
        for (o, w) in g {
            // A point that no longer triangulates, or falls behind the camera, keeps a constant
            // residual: the residual vector keeps its length, and such a step gains nothing.
            let d = x.and_then(|x| project(pose[o.cam], x)).map_or(DVec2::splat(OUTLIER_PX), |p| (p - o.xy) * cams[o.cam].matrix[0][0]);
            r.extend([d.x * w, d.y * w]);
        }
    }
    r
}

/// The cameras' poses that minimise [`residuals`], by Levenberg-Marquardt over the six parameters
/// of each camera marked in `free` (a numerical Jacobian: a few dozen parameters), started from
/// `pose`.
fn fit_poses(cams: &[Camera], pose: &[Pose], original: &[Pose], inliers: &[Vec<(Obs, f64)>], free: &[bool]) -> Vec<Pose> {
    let params: Vec<(usize, usize)> = (0..cams.len()).filter(|&k| free[k]).flat_map(|k| (0..6).map(move |i| (k, i))).collect();
    let at = |pose: &[Pose], k: usize, i: usize, h: f64| {
        let mut d = [0.0; 6];
        d[i] = h;
        let mut p = pose.to_vec();
        p[k] = moved(p[k], &d);
        p
    };
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut pose = pose.to_vec();
    let mut r = residuals(cams, &pose, original, inliers);
    let mut lambda = 1e-3;
    for _ in 0..LM_STEPS {
        const H: f64 = 1e-6;
        let cols: Vec<Vec<f64>> = params
            .iter()
            .map(|&(k, i)| residuals(cams, &at(&pose, k, i, H), original, inliers).iter().zip(&r).map(|(a, b)| (a - b) / H).collect())
            .collect();
        let n = params.len();
        let mut a = vec![vec![0.0; n]; n];
        let mut g = vec![0.0; n];
        for i in 0..n {
            g[i] = -cols[i].iter().zip(&r).map(|(j, r)| j * r).sum::<f64>();
            for j in i..n {
                a[i][j] = cols[i].iter().zip(&cols[j]).map(|(x, y)| x * y).sum();
                a[j][i] = a[i][j];
            }
        }
        let scale = (0..n).map(|i| a[i][i]).sum::<f64>() / n.max(1) as f64;
        let mut improved = false;
        for _ in 0..6 {
            let mut damped = a.clone();
            for (i, row) in damped.iter_mut().enumerate() {
                row[i] += lambda * scale;
            }
            let Some(step) = solve(damped, g.clone()) else { break };
            let mut next = pose.clone();
            for (k, p) in next.iter_mut().enumerate() {
                let d: Vec<f64> = (0..6).map(|i| params.iter().position(|&q| q == (k, i)).map_or(0.0, |j| step[j])).collect();
                *p = moved(*p, &d);
            }
            let rn = residuals(cams, &next, original, inliers);
            if cost(&rn) < cost(&r) {
                (pose, r, lambda, improved) = (next, rn, lambda * 0.3, true);
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    pose
}

/// `x` with `a x = g` (Gaussian elimination with partial pivoting), if `a` is not singular.
fn solve(mut a: Vec<Vec<f64>>, mut g: Vec<f64>) -> Option<Vec<f64>> {
    let n = g.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))?;
        if a[piv][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, piv);
        g.swap(col, piv);
        let (done, below) = a.split_at_mut(col + 1);
        let pivot = &done[col];
        for (i, row) in below.iter_mut().enumerate() {
            let m = row[col] / pivot[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot[col..]) {
                *x -= m * p;
            }
            g[col + 1 + i] -= m * g[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (g[row] - s) / a[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keypoints::{Point, ViewKeypoints};
    use glam::Vec3;

    /// Four cameras around a 2 m volume, as a small studio.
    fn studio() -> Vec<Camera> {
        [(3.0, 0.5), (-0.5, 3.0), (-3.0, -0.5), (0.5, -3.0)]
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| {
                let mut c = Camera::look_at(&format!("c{i}"), 800, 600, 700.0, DVec3::new(x, y, 1.6), DVec3::new(0.0, 0.0, 1.0));
                c.distortions = vec![-0.05, 0.01, 0.0005, -0.0003];
                c
            })
            .collect()
    }

    /// `frames` frames of 12 points in the volume, seen by every camera of `truth`, `noise` px
    /// of deterministic jitter on each.
    fn keypoints(truth: &[Camera], frames: usize, noise: f32) -> Keypoints {
        keypoints_of(truth, frames, noise).0
    }

    /// [`keypoints`], and the points they show (`[frame][point]`).
    fn keypoints_of(truth: &[Camera], frames: usize, noise: f32) -> (Keypoints, Vec<Vec<Vec3>>) {
        let mut shown = Vec::new();
        let mut seed = 7u32;
        let mut rnd = move || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        };
        let frames = (0..frames)
            .map(|_| {
                let xs: Vec<Vec3> = (0..12).map(|_| Vec3::new(rnd() * 1.2, rnd() * 1.2, 1.0 + rnd() * 1.6)).collect();
                shown.push(xs.clone());
                truth
                    .iter()
                    .map(|c| {
                        let p = c.projector();
                        let points = xs
                            .iter()
                            .enumerate()
                            .map(|(j, x)| {
                                let uv = p.project(*x).unwrap();
                                let (a, w) = (j as u32, 1.0);
                                Point { a, b: a, mirror: a, x: uv.x + rnd() * 2.0 * noise, y: uv.y + rnd() * 2.0 * noise, w }
                            })
                            .collect();
                        ViewKeypoints { points, sigma2: 100.0 }
                    })
                    .collect()
            })
            .collect();
        (Keypoints { frames }, shown)
    }

    fn off_by(cam: &mut Camera, turn_deg: f64, shift: DVec3) {
        let turn = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), turn_deg.to_radians());
        let centre = cam.centre() + shift;
        let r = turn * cam.rotation_matrix();
        cam.rotation = crate::camera::matrix_to_rodrigues(r);
        cam.translation = (-(r * centre)).into();
    }

    /// How far apart (mean pixels) two cameras put the points of the filmed volume: what a pose
    /// error costs the silhouettes. (The pose itself is pinned less well: a turn and a sideways
    /// shift that nearly cancel move the picture of a 1.2 m volume filmed from 3 m by little.)
    fn image_gap(a: &Camera, b: &Camera) -> f64 {
        let (pa, pb) = (a.projector(), b.projector());
        let mut sum = 0.0;
        for i in 0..27 {
            let x = Vec3::new((i % 3) as f32 * 0.6 - 0.6, (i / 3 % 3) as f32 * 0.6 - 0.6, 0.2 + (i / 9) as f32 * 0.8);
            sum += (pa.project(x).unwrap() - pb.project(x).unwrap()).length() as f64;
        }
        sum / 27.0
    }

    /// A camera 4 cm and 0.6° off its calibration (the demo's size of error) puts the filmed
    /// volume 12.9 px from where the true camera does; refined from keypoints with 1.5 px of noise,
    /// 2.7 px (measured), and the exact cameras end within 2.6 px: the prior keeps part of the
    /// error, as it would of an error of that size in every camera.
    #[test]
    fn a_camera_off_its_calibration_comes_back() {
        let truth = studio();
        let kp = keypoints(&truth, 10, 1.5);
        let mut cams = truth.clone();
        off_by(&mut cams[1], 0.6, DVec3::new(0.03, -0.02, 0.02));
        assert!(image_gap(&cams[1], &truth[1]) > 12.0);
        let Refined { cameras: refined, changes, .. } = refine(&cams, &kp, Anchor::Cameras).unwrap();
        assert!(changes[1].before_px > 4.0 * changes[1].after_px, "{changes:?}");
        assert!(changes.iter().all(|c| c.refined && c.points == 120 && c.after_px < 1.0), "{changes:?}");
        assert!(image_gap(&refined[1], &truth[1]) < 3.5, "{changes:?}");
        for k in [0, 2, 3] {
            assert!(image_gap(&refined[k], &truth[k]) < 3.5, "{k}: {changes:?}");
        }
        assert_eq!(refined[1].matrix, truth[1].matrix, "intrinsics stay");
        assert_eq!(refined[1].distortions, truth[1].distortions);
    }

    /// Exact cameras and keypoints with 3 px of noise: what the refinement costs where there is
    /// nothing to correct (measured: at most 0.60 px over the volume, 5 mm and 0.06°; without the
    /// prior it was 1.6 px, 3.4 cm and 0.5°, along the turn-and-shift the keypoints pin least).
    #[test]
    fn exact_cameras_stay_where_they_are() {
        let truth = studio();
        let Refined { cameras: refined, changes, .. } = refine(&truth, &keypoints(&truth, 10, 3.0), Anchor::Cameras).unwrap();
        for (k, (r, t)) in refined.iter().zip(&truth).enumerate() {
            assert!(image_gap(r, t) < 1.0, "{k}: {} px {changes:?}", image_gap(r, t));
            assert!(changes[k].after_px <= changes[k].before_px, "{changes:?}");
        }
        assert!(describe(&changes)[0].starts_with("c0: median reprojection error"), "{:?}", describe(&changes));
    }

    /// The four cameras of `truth` off by what a calibration is good to (2 to 4 cm, 0.4 to 0.5°),
    /// errors about the lab's frame, not a shift of it: their mean is zero.
    fn off_calibration(truth: &[Camera]) -> Vec<Camera> {
        let off = [(0.4, [0.02, 0.03, -0.015]), (-0.4, [-0.02, -0.03, 0.015]), (0.5, [0.03, -0.02, 0.01]), (-0.5, [-0.03, 0.02, -0.01])];
        let mut cams = truth.to_vec();
        for (cam, (turn, shift)) in cams.iter_mut().zip(off) {
            off_by(cam, turn, DVec3::from(shift));
        }
        cams
    }

    /// Every camera off its calibration ([`off_calibration`]): the refined rig is brought back onto the lab's frame, so the points triangulated
    /// with it (what the tracked joints follow) stay within 1 cm of where they are in the lab, on
    /// average and each; the residual per camera is what the refinement corrected.
    #[test]
    fn the_refined_rig_stays_in_the_labs_frame() {
        let truth = studio();
        let (kp, shown) = keypoints_of(&truth, 10, 1.5);
        let cams = off_calibration(&truth);
        let r = refine(&cams, &kp, Anchor::Cameras).unwrap();
        let (pose, groups) = (poses(&r.cameras), groups(&r.cameras, &kp));
        let mut mean = DVec3::ZERO;
        let mut worst: f64 = 0.0;
        for g in &groups {
            let (x, _) = crate::keypoints::triangulate::triangulate(&r.cameras, &pose, g.obs.clone()).unwrap();
            let d = x - shown[g.frame][g.a as usize].as_dvec3();
            mean += d / groups.len() as f64;
            worst = worst.max(d.length());
        }
        eprintln!("shift {:.2} cm, worst {:.2} cm, {:?}", mean.length() * 100.0, worst * 100.0, r.lab);
        assert!(mean.length() < 0.01 && worst < 0.03, "shift {:.2} cm, worst {:.2} cm, {:?}", mean.length() * 100.0, worst * 100.0, r.lab);
        assert!(r.changes.iter().all(|c| c.refined && c.moved_m < 0.06), "{:?}", r.changes);
        assert!((r.lab.scale - 1.0).abs() < 0.02, "{:?}", r.lab);
    }

    /// With [`Anchor::Subject`], the same rig's subject stays where the calibrated cameras
    /// triangulate him: the points triangulated with the refined rig are, per axis, within 2 mm of
    /// theirs in the median (the cameras' similarity alone leaves them 1.5 to 2 cm apart here).
    #[test]
    fn the_subject_anchor_keeps_the_calibrated_subject() {
        let truth = studio();
        let (kp, _) = keypoints_of(&truth, 10, 1.5);
        let cams = off_calibration(&truth);
        let gap = |anchor| {
            let r = refine(&cams, &kp, anchor).unwrap();
            let groups = groups(&cams, &kp);
            subject_shift(&cams, &poses(&cams), &poses(&r.cameras), &groups).length()
        };
        let (subject, cameras) = (gap(Anchor::Subject), gap(Anchor::Cameras));
        eprintln!("subject anchor {:.2} cm, cameras anchor {:.2} cm", subject * 100.0, cameras * 100.0);
        assert!(subject < 0.002 && cameras > 0.005, "{subject} {cameras}");
    }

    /// A camera whose keypoints are of something else (here: another place) is outvoted in every
    /// point, keeps its calibration and is said to; with fewer than 3 cameras nothing is tried.
    #[test]
    fn a_camera_that_fits_no_point_keeps_its_pose() {
        let truth = studio();
        let mut kp = keypoints(&truth, 10, 1.0);
        for f in &mut kp.frames {
            for p in &mut f[2].points {
                p.x += 200.0;
            }
        }
        let Refined { cameras: refined, changes, .. } = refine(&truth, &kp, Anchor::Cameras).unwrap();
        assert!(!changes[2].refined && changes[2].points < MIN_POINTS, "{changes:?}");
        assert_eq!(refined[2], truth[2]);
        assert!(describe(&changes)[2].contains("kept as calibrated"));
        assert!(refine(&truth[..2], &kp, Anchor::Cameras).unwrap_err().contains("needs 3 or more"));
    }

    #[test]
    fn solve_solves() {
        let mut h = [[0.0; 6]; 6];
        for (i, row) in h.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j { 4.0 } else { 1.0 / (1 + i + j) as f64 };
            }
        }
        let x = [1.0, -2.0, 0.5, 3.0, 0.0, -1.0];
        let g: [f64; 6] = std::array::from_fn(|i| (0..6).map(|j| h[i][j] * x[j]).sum());
        let got = solve(h.iter().map(|r| r.to_vec()).collect(), g.to_vec()).unwrap();
        assert!(got.iter().zip(x).all(|(a, b)| (a - b).abs() < 1e-12), "{got:?}");
        assert!(solve(vec![vec![0.0; 6]; 6], g.to_vec()).is_none());
    }
}
