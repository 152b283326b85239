//! Camera time offsets: cameras started by hand are a few frames apart. Each camera's offset is
//! found from the silhouettes alone: for a trial shift, the subject's 3-D centre is triangulated
//! from the other cameras' silhouette centroids (`geometry::triangulate_centre`) and projected into
//! this camera, and the shift whose centroids lie nearest those projections over the clip wins.
//! The offsets are found one camera at a time against the others' current ones, a few rounds, so
//! that several shifted cameras do not mislead each other. They need the subject to move: a
//! subject who stands still gives every shift the same score (and the reported margin says so).
//! Where 2-D keypoints are given, each limb joint's keypoints are used the same way instead of
//! the silhouettes' centroids: twelve points that move faster than the body's centre, and that
//! bad masks do not move.

use crate::camera::Camera;
use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::geometry::triangulate_centroids;
use crate::keypoints::Keypoints;
use glam::Vec3;

pub use crate::capture::CameraOffset;

/// The least margin, as a share of the best offset's error, that the search trusts. Measured: 0.8
/// to 2.4 on a synthetic run (tests/offsets.rs); under 0.02 on the Pose2Sim demo's masks from a
/// median background, where every shift scores alike (BENCHMARKS.md, "Videos").
pub const MIN_MARGIN: f64 = 0.1;

/// The default search range, in frames either way.
pub const MAX_SHIFT: u32 = 10;

/// Where the offsets come from.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum OffsetChoice {
    /// Found for captures from videos (cameras started by hand); none for folders of frames.
    #[default]
    Default,
    /// Found from the silhouettes.
    Auto,
    /// All cameras in step.
    None,
    /// Given per camera by name (others 0), as `cam_02=-2,cam_03=1`.
    Given(Vec<(String, i32)>),
}

impl std::str::FromStr for OffsetChoice {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(OffsetChoice::Auto),
            "none" => Ok(OffsetChoice::None),
            _ => s
                .split(',')
                .map(|kv| {
                    let (k, v) = kv.split_once('=').ok_or_else(|| format!("`{kv}`: write CAMERA=FRAMES (or auto, none)"))?;
                    let v: i32 = v.trim().parse().map_err(|_| format!("`{kv}`: the offset must be a whole number of frames"))?;
                    if v.unsigned_abs() > 100_000 {
                        return Err(format!("`{kv}`: an offset of more than 100000 frames"));
                    }
                    Ok((k.trim().to_string(), v))
                })
                .collect::<std::result::Result<Vec<_>, String>>()
                .and_then(|list| {
                    // Two offsets for one camera: which one is meant is the user's to say.
                    match list.iter().enumerate().find(|(i, (k, _))| list[..*i].iter().any(|(j, _)| j == k)) {
                        Some((_, (k, _))) => Err(format!("camera `{k}` is given two offsets")),
                        None => Ok(OffsetChoice::Given(list)),
                    }
                }),
        }
    }
}

/// The offsets `choice` asks for on `capture`, `None` where it asks for none. Given names must
/// be cameras of the capture.
pub fn resolve(capture: &Capture, choice: &OffsetChoice) -> Result<Option<Vec<CameraOffset>>> {
    match choice {
        OffsetChoice::None => Ok(None),
        OffsetChoice::Default if capture.source != crate::capture::Source::Videos => Ok(None),
        OffsetChoice::Default | OffsetChoice::Auto => estimate(capture, MAX_SHIFT.min(max_shift_for(capture.num_frames()))).map(Some),
        OffsetChoice::Given(list) => {
            for (name, _) in list {
                if !capture.cameras.iter().any(|c| &c.name == name) {
                    return Err(Error::Usage(format!("`offsets`: no camera `{name}` in the capture")));
                }
            }
            Ok(Some(
                capture
                    .cameras
                    .iter()
                    .map(|c| CameraOffset {
                        camera: c.name.clone(),
                        offset: list.iter().find(|(n, _)| n == &c.name).map_or(0, |(_, o)| *o),
                        error_px: None,
                        margin_px: None,
                        decided: true,
                    })
                    .collect(),
            ))
        }
    }
}

/// The largest search range a clip of `n` frames allows (half the clip in common).
fn max_shift_for(n: usize) -> u32 {
    (n.saturating_sub(4) / 4) as u32
}

/// Per point, camera and frame: where the point was seen (a silhouette's centroid, or one joint's
/// keypoint).
type Tracks = Vec<Track>;

/// One point's track: per camera and frame, where it was seen.
type Track = Vec<Vec<Option<(f64, f64)>>>;

/// Mean distance (px) between camera `c`'s points at frames `t + offsets[c]` and the same points
/// triangulated from the other cameras at `t + offsets[k]`, over the common frames and all points,
/// each distance capped at `cap` of the image's height (a detector's outliers and swapped sides
/// would outweigh the rest); `None` if fewer than `min_frames` frames can be compared.
fn score(cams: &[Camera], pts: &Tracks, offsets: &[i32], c: usize, min_frames: usize, cap: f64) -> Option<f64> {
    let cap_px = cap * cams[c].height as f64;
    let n = pts[0][0].len() as i32;
    let (lo, hi) = (-offsets.iter().copied().min().unwrap_or(0), n - offsets.iter().copied().max().unwrap_or(0));
    let proj = cams[c].projector();
    let (mut sum, mut count, mut frames) = (0.0, 0usize, 0usize);
    for t in lo.max(0)..hi.max(0) {
        let mut any = false;
        for cents in pts {
            let Some(seen) = cents[c][(t + offsets[c]) as usize] else { continue };
            let others = (0..cams.len()).filter(|&k| k != c).map(|k| (&cams[k], cents[k][(t + offsets[k]) as usize]));
            let Some(centre) = triangulate_centroids(others) else { continue };
            let Some(p) = proj.project(Vec3::new(centre.x as f32, centre.y as f32, centre.z as f32)) else { continue };
            sum += ((p.x as f64 - seen.0).powi(2) + (p.y as f64 - seen.1).powi(2)).sqrt().min(cap_px);
            count += 1;
            any = true;
        }
        frames += any as usize;
    }
    (frames >= min_frames).then(|| sum / count as f64)
}

/// Each limb joint's keypoint (shoulders, elbows, wrists, hips, knees, ankles) per camera and frame.
fn keypoint_tracks(kp: &Keypoints, cameras: usize, frames: usize) -> Tracks {
    use crate::body::joints::{L, R};
    L.iter()
        .chain(&R)
        .map(|&j| {
            (0..cameras)
                .map(|c| {
                    (0..frames)
                        .map(|f| {
                            let view = kp.frame(f).get(c)?;
                            let p = view.points.iter().find(|p| p.a as usize == j && p.b as usize == j)?;
                            Some((p.x as f64, p.y as f64))
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// One line for the user: each camera's offset and how sure the search was.
pub fn describe(capture: &Capture, found: &[CameraOffset]) -> String {
    let list: Vec<String> = found
        .iter()
        .map(|o| match (o.error_px, o.margin_px) {
            (Some(e), Some(m)) if !o.decided => format!("{} +0 (cannot tell: {e:.1} px, next best {m:+.1} px)", o.camera),
            (Some(e), Some(m)) => format!("{} {:+} ({e:.1} px, next best {m:+.1} px)", o.camera, o.offset),
            (Some(e), None) => format!("{} {:+} ({e:.1} px)", o.camera, o.offset),
            _ => format!("{} {:+}", o.camera, o.offset),
        })
        .collect();
    let first = capture.cameras.first().map_or("", |c| c.name.as_str());
    format!("time offsets in frames (against {first}): {}", list.join(", "))
}

/// Finds each camera's offset within `-max_shift..=max_shift` frames of the first camera's, from
/// the capture's keypoints where it has them, else from its silhouettes.
pub fn estimate(capture: &Capture, max_shift: u32) -> Result<Vec<CameraOffset>> {
    let keypoints = capture.keypoints.as_deref();
    let cams = &capture.cameras;
    if cams.len() < 3 {
        return Err(Error::Usage(format!("finding time offsets needs at least 3 cameras (the capture has {})", cams.len())));
    }
    let n = capture.num_frames();
    let m = max_shift as i32;
    // At least half the clip in common at every trial shift.
    if max_shift == 0 || n < 4 * max_shift as usize + 4 {
        let need = 4 * max_shift.max(1) + 4;
        return Err(Error::Usage(format!(
            "finding the cameras' time offsets (up to {} frames) needs at least {need} frames, and the capture has {n}: \
             pass `offsets` none (or CAMERA=FRAMES) to track without the search",
            max_shift.max(1)
        )));
    }
    // A keypoint's distance counts up to a twentieth of the picture's height; a centroid's fully.
    let cap = if keypoints.is_some() { 0.05 } else { f64::INFINITY };
    let cents: Tracks = match keypoints {
        Some(kp) => keypoint_tracks(kp, cams.len(), n),
        None => vec![centroid_track(capture)?],
    };
    let min_frames = n / 2;
    let mut offsets = vec![0i32; cams.len()];
    let mut found: Vec<(Option<f64>, Option<f64>)> = vec![(None, None); cams.len()];
    for _round in 0..3 {
        for c in 1..cams.len() {
            let mut trials: Vec<(f64, i32)> = (-m..=m)
                .filter_map(|s| {
                    let mut o = offsets.clone();
                    o[c] = s;
                    score(cams, &cents, &o, c, min_frames, cap).map(|e| (e, s))
                })
                .collect();
            trials.sort_by(|a, b| a.0.total_cmp(&b.0));
            if let Some(&(e, s)) = trials.first() {
                offsets[c] = s;
                found[c] = (Some(e), trials.get(1).map(|t| t.0 - e));
            }
        }
    }
    // The first camera's own fit, at the offsets found.
    found[0] = (score(cams, &cents, &offsets, 0, min_frames, cap), None);
    Ok(cams
        .iter()
        .zip(offsets.iter().zip(&found))
        .enumerate()
        .map(|(c, (cam, (&offset, &(error_px, margin_px))))| {
            let decided = c == 0 || matches!((error_px, margin_px), (Some(e), Some(m)) if m >= MIN_MARGIN * e);
            CameraOffset { camera: cam.name.clone(), offset: if decided { offset } else { 0 }, error_px, margin_px, decided }
        })
        .collect())
}

/// Each camera's silhouette centroid per frame, read frame by frame (a capture of mask files is
/// read once here, never held whole).
fn centroid_track(capture: &Capture) -> Result<Track> {
    let n = capture.num_frames();
    let mut cents: Track = vec![Vec::with_capacity(n); capture.cameras.len()];
    for f in 0..n {
        for (c, m) in capture.views(f)?.iter().enumerate() {
            cents[c].push(m.centroid());
        }
    }
    Ok(cents)
}

/// The capture with camera `c`'s frame `t + offsets[c]` as common frame `t`, over the frames every
/// camera has; frame names are the first camera's, and the capture records the offsets.
pub fn apply(capture: &Capture, found: &[CameraOffset]) -> Result<Capture> {
    if found.len() != capture.cameras.len() || found.iter().zip(&capture.cameras).any(|(o, c)| o.camera != c.name) {
        return Err(Error::Usage(format!("{} offsets for the capture's {} cameras", found.len(), capture.cameras.len())));
    }
    let offsets: Vec<i32> = found.iter().map(|o| o.offset).collect();
    let n = capture.num_frames() as i32;
    let lo = -offsets.iter().copied().min().unwrap_or(0).min(0);
    let hi = n - offsets.iter().copied().max().unwrap_or(0).max(0);
    if hi - lo < 1 {
        return Err(Error::Usage(format!("offsets {offsets:?} leave no frame that every camera has ({n} frames)")));
    }
    let frames = lo..hi;
    let mut out = capture.clone();
    out.silhouettes = capture.silhouettes.reindexed(|k, c| (lo + k as i32 + offsets[c]) as usize, frames.len(), offsets.len());
    out.frame_names = frames.clone().map(|t| capture.frame_names[t as usize].clone()).collect();
    out.images = None;
    out.offsets = Some(found.to_vec());
    out.keypoints = capture
        .keypoints
        .as_ref()
        .map(|k| std::sync::Arc::new(k.reindexed(|k, c| (lo + k as i32 + offsets[c]) as usize, frames.len(), offsets.len())));
    if let Some(gt) = &mut out.ground_truth {
        gt.frames = frames.map(|t| gt.frames[t as usize].clone()).collect();
    }
    Ok(out)
}
