//! Checks of a loaded capture that warn rather than fail: a calibration in the wrong units or
//! with a camera facing away, and silhouettes that disagree with the calibration.

use super::{Capture, Units};
use crate::camera::Camera;
use crate::silhouette::Bitmask;

/// Signs that a calibration is not what the tracker expects, as sentences for the user: the
/// cameras spread over more than 100 m or less than 20 cm (translations in the wrong units), or a
/// camera that looks away from the rig's centre (a world-to-camera transform given inverted).
pub fn calibration_warnings(cams: &[Camera], units: Units) -> Vec<String> {
    let mut out: Vec<String> = implausible_scale(cams, units).into_iter().collect();
    if cams.len() < 2 {
        return out;
    }
    let centres: Vec<glam::DVec3> = cams.iter().map(|c| c.centre()).collect();
    let mid = centres.iter().copied().sum::<glam::DVec3>() / centres.len() as f64;
    for (c, centre) in cams.iter().zip(&centres) {
        let forward = c.rotation_matrix().transpose() * glam::DVec3::Z;
        if forward.dot(mid - *centre) <= 0.0 {
            out.push(format!("camera `{}` looks away from the rig's centre: is its rotation or translation inverted?", c.name));
        }
    }
    out
}

/// What is implausible of a rig's size: its cameras more than 100 m from their centre on average
/// (translations in millimetres read as metres) or less than 20 cm (metres read as millimetres,
/// or translations that are not a rig's); `None` for one camera.
pub fn implausible_scale(cams: &[Camera], units: Units) -> Option<String> {
    if cams.len() < 2 {
        return None;
    }
    let centres: Vec<glam::DVec3> = cams.iter().map(|c| c.centre()).collect();
    let mid = centres.iter().copied().sum::<glam::DVec3>() / centres.len() as f64;
    let spread = centres.iter().map(|c| (*c - mid).length()).sum::<f64>() / centres.len() as f64;
    let small = || format!("the cameras are {:.1} mm from their centre on average", spread * 1000.0);
    if spread > 100.0 {
        Some(format!("the cameras are {spread:.0} m from their centre on average: are the translations in millimetres (`units` mm)?"))
    } else if spread < 0.2 && units == Units::Mm {
        Some(format!("{}: are the translations in metres (`units` m)?", small()))
    } else if spread < 0.2 {
        Some(format!("{}: no motion-capture rig is that small (check the calibration's translations)", small()))
    } else {
        None
    }
}

/// What the silhouettes say is amiss: views without the subject in some frames (for masks; a
/// segmented capture's come after tracking, which segments every frame), and signs that the
/// silhouettes and the calibration disagree (`placement_warnings`).
pub fn silhouette_warnings(capture: &Capture) -> Vec<String> {
    let mut out = match capture.silhouettes.is_segmented() {
        false => empty_view_warnings(capture).unwrap_or_default(),
        true => Vec::new(),
    };
    out.extend(placement_warnings(capture));
    out
}

/// A silhouette covering this share of its picture or more is no person seen by a camera of a
/// rig around him (one filling the frame still leaves its corners).
const FULL_FRAME: f64 = 0.95;

/// Per camera, the frames whose silhouette is empty (left out of those frames' fitness), and the
/// frames fewer than two views see (carried from the frame before); `None` before every frame's
/// count is known (a segmented capture, before tracking segments it).
pub fn empty_view_warnings(capture: &Capture) -> Option<Vec<String>> {
    let n = capture.num_frames();
    let counts: Vec<Vec<u64>> = (0..n).map(|f| capture.silhouettes.counts_known(f)).collect::<Option<_>>()?;
    let mut out: Vec<String> = capture
        .cameras
        .iter()
        .enumerate()
        .flat_map(|(c, cam)| {
            let empty = counts.iter().filter(|v| v[c] == 0).count();
            let pixels = u64::from(cam.width) * u64::from(cam.height);
            let full = counts.iter().filter(|v| v[c] as f64 >= FULL_FRAME * pixels as f64).count();
            let empty = (empty > 0).then(|| format!("camera `{}`: no subject in {empty} of {n} frames (left out of those frames' fitness)", cam.name));
            let full = (full > 0).then(|| {
                format!(
                    "camera `{}`: the silhouette covers {:.0} % or more of the picture in {full} of {n} frames: an inverted mask, or the plates of another scene?",
                    cam.name,
                    FULL_FRAME * 100.0
                )
            });
            empty.into_iter().chain(full)
        })
        .collect();
    let few = counts.iter().filter(|v| v.iter().filter(|&&m| m > 0).count() < crate::geometry::MIN_VIEWS).count();
    if few > 0 {
        out.push(format!(
            "{few} of {n} frames are seen by fewer than {} views: they keep the frame before's pose",
            crate::geometry::MIN_VIEWS
        ));
    }
    Some(out)
}

/// Signs that the silhouettes and the calibration disagree, from the first frame: the subject's
/// centre triangulated from the views lies behind a camera, projects off its image, or lands
/// outside that camera's silhouette (its bounding box grown by a quarter each way). Where leaving
/// out one camera makes all the others agree, only that camera is named (its calibration, or its
/// folder of frames, is likely another camera's); otherwise every camera that disagrees is.
fn placement_warnings(capture: &Capture) -> Vec<String> {
    if capture.num_frames() == 0 {
        return Vec::new();
    }
    // A frame that cannot be read again is the tracker's error to report, not a warning.
    let Ok(views) = capture.views(0) else { return Vec::new() };
    let views = &views[..];
    let all: Vec<usize> = (0..views.len()).collect();
    let problems = disagreements(&capture.cameras, views, &all, &all);
    if problems.is_empty() {
        return problems;
    }
    let suspects: Vec<usize> = (0..views.len())
        .filter(|&c| {
            let others: Vec<usize> = all.iter().copied().filter(|&o| o != c).collect();
            others.len() >= 2 && disagreements(&capture.cameras, views, &others, &others).is_empty()
        })
        .collect();
    match suspects[..] {
        [c] => {
            let others: Vec<usize> = all.iter().copied().filter(|&o| o != c).collect();
            disagreements(&capture.cameras, views, &others, &[c])
        }
        _ => problems,
    }
}

/// How the centre triangulated from cameras `from` disagrees with each camera of `check`.
fn disagreements(cams: &[Camera], views: &[Bitmask], from: &[usize], check: &[usize]) -> Vec<String> {
    let (c, v): (Vec<Camera>, Vec<Bitmask>) = from.iter().map(|&i| (cams[i].clone(), views[i].clone())).unzip();
    let Some(centre) = crate::geometry::triangulate_centre(&c, &v) else { return Vec::new() };
    let mut out = Vec::new();
    for &i in check {
        let (cam, m) = (&cams[i], &views[i]);
        let said = |what: String| format!("camera `{}`: the subject, triangulated from the other views, {what}", cam.name);
        let (w, h) = (cam.width as f32, cam.height as f32);
        match cam.projector().project(centre.as_vec3()) {
            None => out.push(said("lies behind it".into())),
            Some(p) if p.x < 0.0 || p.y < 0.0 || p.x > w || p.y > h => {
                out.push(said(format!("projects off its image (at {:.0}, {:.0})", p.x, p.y)))
            }
            Some(_) if m.bounding_box().is_none() => {
                out.push(format!("camera `{}`: its silhouette is empty in the first frame checked (no subject in its mask)", cam.name))
            }
            Some(p) => {
                let Some((x0, y0, x1, y1)) = m.bounding_box() else { continue };
                let (mx, my) = (0.25 * (x1 - x0) as f32, 0.25 * (y1 - y0) as f32);
                if p.x < x0 as f32 - mx || p.x > x1 as f32 + mx || p.y < y0 as f32 - my || p.y > y1 as f32 + my {
                    out.push(said(format!(
                        "projects outside its silhouette (at {:.0}, {:.0}): is its calibration, or its folder of frames, another camera's?",
                        p.x, p.y
                    )));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod calibration_tests {
    use super::*;

    /// A real anipose calibration (`tests/data/anipose`): anipose's layout is ours, so it is read
    /// as it is (fisheye cameras named A, B, C, in file order); its millimetres are refused as
    /// metres with the hint, and read as millimetres with `--units mm`.
    #[test]
    fn a_real_anipose_calibration_is_read_and_its_millimetres_named() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/anipose/calibration.toml");
        let cams = crate::camera::calibration::load(&path).unwrap();
        assert_eq!(cams.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["A", "B", "C"]);
        assert!(cams.iter().all(|c| c.fisheye && c.distortions.len() == 4 && (c.width, c.height) == (1280, 720)));
        let why = implausible_scale(&cams, Units::Auto).expect("millimetres read as metres are implausible");
        assert!(why.contains("mm"), "{why}");
        let mm: Vec<Camera> = cams.iter().map(|c| Camera { translation: c.translation.map(|t| t / 1000.0), ..c.clone() }).collect();
        assert_eq!(implausible_scale(&mm, Units::Auto), None);
    }

    #[test]
    fn silhouettes_that_disagree_with_the_calibration_are_named() {
        let cams = crate::synth::studio_rig(6, 240, 192);
        let dims = crate::body::BodyDims::default();
        let mut pose = crate::body::skeleton::t_pose(&dims);
        // Off the rig's centre, so that each camera sees the subject somewhere else in its image.
        pose[0] = 1.0;
        pose[1] = 0.8;
        let cpu = crate::cpu::CpuBackend::new(crate::body::BodyModel::new(dims, 1), &cams, crate::pso::PsoConfig::default());
        let views = cpu.render(&pose);
        let mut swapped = views.clone();
        let capture = Capture::from_masks(cams.clone(), vec![views]);
        assert!(silhouette_warnings(&capture).is_empty(), "{:?}", silhouette_warnings(&capture));
        // Camera 2's folder holds camera 5's frames (and the reverse).
        swapped.swap(1, 4);
        let w = silhouette_warnings(&Capture::from_masks(cams, vec![swapped]));
        assert!(w.iter().any(|x| x.contains("cam_02")) && w.iter().any(|x| x.contains("cam_05")), "{w:?}");
        assert!(w.iter().all(|x| x.contains("cam_02") || x.contains("cam_05")), "{w:?}");
    }

    #[test]
    fn warnings_for_units_and_cameras_that_look_away() {
        let rig = crate::synth::studio_rig(6, 240, 192);
        assert!(calibration_warnings(&rig, Units::M).is_empty());
        let mm: Vec<Camera> = rig.iter().map(|c| Camera { translation: c.translation.map(|t| t * 1000.0), ..c.clone() }).collect();
        let w = calibration_warnings(&mm, Units::M);
        assert!(w.len() == 1 && w[0].contains("`units` mm"), "{w:?}");
        let mut turned = rig.clone();
        // Turn camera 2 half round its own vertical axis: it now faces outwards.
        let r = glam::DMat3::from_rotation_y(std::f64::consts::PI) * turned[2].rotation_matrix();
        let centre = turned[2].centre();
        turned[2].rotation = crate::camera::matrix_to_rodrigues(r);
        turned[2].translation = (-(r * centre)).into();
        let w = calibration_warnings(&turned, Units::M);
        assert!(w.len() == 1 && w[0].contains("cam_03"), "{w:?}");
    }
}
