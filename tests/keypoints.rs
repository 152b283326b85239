//! 2-D keypoints through the real binary: synthetic keypoints with a detector's faults tracked
//! beside the silhouettes, and every bad keypoint input refused with the file named.

mod common;
use common::*;
use std::path::Path;

fn synth(cap: &Path, extra: &[&str]) {
    let mut args = vec!["synth", "--out", cap.to_str().unwrap(), "--cameras", "6", "--width", "240", "--height", "192", "--frames", "0..6"];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn track_mean(cap: &Path, out: &Path, extra: &[&str]) -> (f64, serde_json::Value) {
    let mut args = vec!["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let poses: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("poses.json")).unwrap()).unwrap();
    let o = run(&["eval", out.to_str().unwrap(), "--capture", cap.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    (e["mean_cm"].as_f64().unwrap(), poses)
}

/// Noisy keypoints (position noise, 10% confident outliers, 20% swapped pairs) do not make the
/// track worse than the silhouettes alone, and poses.json says what was used.
#[test]
fn noisy_keypoints_do_not_hurt() {
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("cap");
    synth(&cap, &["--keypoints", "--keypoint-noise", "3", "--keypoint-outliers", "0.1", "--keypoint-swaps", "0.2"]);
    let kp = cap.join("keypoints");
    assert!(kp.join("cam_01_json/cam_01_000005.json").is_file());
    let (alone, _) = track_mean(&cap, &d.path().join("alone"), &[]);
    let (with, poses) = track_mean(&cap, &d.path().join("with"), &["--keypoints", kp.to_str().unwrap()]);
    eprintln!("silhouettes alone {alone:.2} cm, with keypoints {with:.2} cm");
    // Measured (2026-12-16, build-2c, busy): silhouettes alone 3.42 cm, with the keypoints 2.74 cm.
    assert!(with <= alone + 0.3, "with keypoints {with} cm, silhouettes alone {alone} cm");
    let used = poses["keypoints"].as_array().expect("poses.json names the keypoints");
    assert_eq!(used.len(), 6);
    assert_eq!(used[0]["frames"], 6);
    assert_eq!(used[0]["layout"], "HALPE_26");
    assert!(poses["pso"]["keypoint_weight"].as_f64().unwrap() > 0.0);
}

/// A subject with legs 10 % shorter than the default body's: without a body file, track measures
/// him from the keypoints and poses.json says what it measured; `--measure-body false` keeps the
/// default body, and a body file is used as it is.
#[test]
fn a_subject_of_other_proportions_is_measured_from_the_keypoints() {
    let d = tempfile::tempdir().unwrap();
    let body = d.path().join("short-legs.toml");
    std::fs::write(&body, "thigh = 0.396\nshank = 0.387\n").unwrap();
    let cap = d.path().join("cap");
    synth(&cap, &["--keypoints", "--keypoint-noise", "1", "--body", body.to_str().unwrap()]);
    // synth writes the subject's body file; a user's capture has none.
    std::fs::remove_file(cap.join("body.toml")).unwrap();
    let kp = cap.join("keypoints");
    let poses = |name: &str, extra: &[&str]| {
        let out = d.path().join(name);
        let args = ["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--keypoints", kp.to_str().unwrap()];
        let o = run(&[&args[..], &["--backend", "cpu", "--particles", "2", "--passes", "1", "--first-passes", "1"], extra].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        let p: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("poses.json")).unwrap()).unwrap();
        (p, stderr(&o))
    };
    let (measured, said) = poses("measured", &[]);
    assert!(said.contains("body measured from the keypoints") && said.contains("thigh: 0.440 -> 0.3"), "{said}");
    let m = measured["body_measured"].as_array().expect("poses.json says what was measured");
    assert_eq!(m.len(), 7, "{m:?}");
    for (field, truth) in [("thigh", 0.396), ("shank", 0.387)] {
        let f = m.iter().find(|f| f["field"] == field).unwrap();
        // 6 views of 240x192: a pixel is about 1.5 cm at the subject (the unit test measures
        // finer pictures to 1 cm through a detector's faults).
        assert!(f["used"] == true && (f["after_m"].as_f64().unwrap() - truth).abs() < 0.02, "{f}");
        assert_eq!(measured["body"][field], f["after_m"], "the body tracked with is the measured one");
    }
    // Then the build and the head are fitted to the first frames' silhouettes, within the
    // search's scales, and said; --fit-shape false keeps the default's.
    assert!(said.contains("build and head fitted to the first"), "{said}");
    let scales = measured["shape_fit"]["scales"].as_array().expect("poses.json says how the shape was fitted");
    assert_eq!(scales.iter().map(|s| s["group"].as_str().unwrap()).collect::<Vec<_>>(), ["girths", "head"]);
    let girths = measured["body"]["thigh_radius"].as_f64().unwrap() / 0.075;
    assert!((girths - scales[0]["scale"].as_f64().unwrap()).abs() < 1e-4, "the body tracked with has the fitted build");
    let (lengths_only, said) = poses("lengths-only", &["--fit-shape", "false"]);
    assert!(lengths_only.get("shape_fit").is_none() && !said.contains("build and head"), "{said}");
    assert!(lengths_only["body"]["thigh_radius"] == 0.075 && lengths_only["body"]["thigh"] == measured["body"]["thigh"]);
    let (plain, said) = poses("plain", &["--measure-body", "false"]);
    assert!(plain.get("body_measured").is_none() && plain["body"]["thigh"] == 0.44 && !said.contains("body measured"), "{said}");
    assert!(plain.get("shape_fit").is_none() && !said.contains("build and head"), "{said}");
    let (given, _) = poses("given", &["--body", body.to_str().unwrap()]);
    assert!(given.get("body_measured").is_none() && given["body"]["thigh"] == 0.396, "{}", given["body"]);
}

/// A keypoint folder with one bad file: the run stops before tracking, names the file and the
/// fault, and writes nothing.
fn refused(cap: &Path, kp: &Path, needles: &[&str]) {
    let out = cap.parent().unwrap().join("refused-run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--particles", "2", "--keypoints", kp.to_str().unwrap()]);
    assert_clean_failure(&o, needles);
    assert!(!out.join("poses.json").exists(), "partial output written");
}

#[test]
fn bad_keypoint_files_are_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    let kp = d.path().join("kp");
    let folder = kp.join("cam_02");
    std::fs::create_dir_all(&folder).unwrap();
    let file = folder.join("000001_keypoints.json");
    let person = |n: usize| format!(r#"{{"people": [{{"pose_keypoints_2d": [{}]}}]}}"#, vec!["10.0, 10.0, 0.9"; n].join(", "));
    // The wrong layout: 20 keypoints is none of the known ones.
    std::fs::write(&file, person(20)).unwrap();
    refused(&cap, &kp, &["000001_keypoints.json", "person 0", "60 values", "HALPE_26"]);
    // Not a multiple of three.
    std::fs::write(&file, r#"{"people": [{"pose_keypoints_2d": [1.0, 2.0]}]}"#).unwrap();
    refused(&cap, &kp, &["000001_keypoints.json", "2 values"]);
    // Not keypoint JSON at all, and truncated JSON.
    std::fs::write(&file, r#"{"persons": []}"#).unwrap();
    refused(&cap, &kp, &["000001_keypoints.json", "not OpenPose keypoint JSON"]);
    std::fs::write(&file, &person(26)[..40]).unwrap();
    refused(&cap, &kp, &["000001_keypoints.json", "not OpenPose keypoint JSON"]);
    // Two files of one frame.
    std::fs::write(&file, person(26)).unwrap();
    std::fs::write(folder.join("cam_02_000001.json"), person(26)).unwrap();
    refused(&cap, &kp, &["frame 1 again"]);
    std::fs::remove_file(folder.join("cam_02_000001.json")).unwrap();
    // A file name without a frame number.
    std::fs::write(folder.join("keypoints.json"), person(26)).unwrap();
    refused(&cap, &kp, &["keypoints.json", "no frame number"]);
    std::fs::remove_file(folder.join("keypoints.json")).unwrap();
    // A folder that is no camera's, and one that does not exist.
    let other = d.path().join("other");
    std::fs::create_dir_all(other.join("cam_99")).unwrap();
    refused(&cap, &other, &["other", "no folder for any camera", "cam_01"]);
    refused(&cap, &d.path().join("missing"), &["missing", "no such keypoint folder"]);
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("w").to_str().unwrap(), "--keypoint-weight", "2"]);
    assert_clean_failure(&o, &["--keypoint-weight needs --keypoints"]);
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("w").to_str().unwrap(), "--refine-cameras"]);
    assert_clean_failure(&o, &["--refine-cameras", "--keypoints DIR"]);
    assert!(!d.path().join("w").exists(), "nothing written");
    // The good file alone is accepted, and an empty detection is no error.
    std::fs::write(folder.join("000000_keypoints.json"), r#"{"people": []}"#).unwrap();
    let out = d.path().join("ok");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--particles", "2", "--keypoints", kp.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("cam_02: 1 of 2 frames") && e.contains("cam_01: no folder"), "{e}");
    let poses: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("poses.json")).unwrap()).unwrap();
    assert_eq!(poses["keypoints"][1]["frames"], 1);
}

/// fit-body reads keypoints as track does (their summary printed), fits the build with
/// `--girths`, and names a keypoint folder that is not there, writing no body file.
#[test]
fn fit_body_takes_keypoints_and_fits_the_build() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture_with(d.path(), "cap", "0..1", &["--keypoints"]);
    let body = d.path().join("body.toml");
    let kp = cap.join("keypoints");
    let fit = |kp: &Path| {
        let args = ["fit-body", cap.to_str().unwrap(), "--out", body.to_str().unwrap(), "--keypoints", kp.to_str().unwrap()];
        run(&[&args[..], &["--girths", "--backend", "cpu", "--particles", "4", "--passes", "1", "--first-passes", "1"]].concat())
    };
    let missing = d.path().join("no-such-keypoints");
    assert_clean_failure(&fit(&missing), &["no-such-keypoints", "no such keypoint folder"]);
    assert!(!body.exists(), "a body file written by a failed fit");
    let o = fit(&kp);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("keypoints: cam_01: 1 of 1 frames"), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().filter(|l| l.starts_with("girths x ") && l.contains("IoU")).count(), 7, "{out}");
    assert!(out.contains("girths x") && out.contains("of the fitted body"), "{out}");
    let dims = vk_posetrack::body::BodyDims::load(&body).unwrap();
    assert!((1.40..=2.10).contains(&dims.height()), "{}", dims.height());
}

/// How far apart (mean pixels) two cameras put the points of the filmed volume.
fn image_gap(a: &vk_posetrack::camera::Camera, b: &vk_posetrack::camera::Camera) -> f64 {
    let (pa, pb) = (a.projector(), b.projector());
    let pts: Vec<glam::Vec3> =
        (0..27).map(|i| glam::Vec3::new((i % 3) as f32 * 0.4 - 0.4, (i / 3 % 3) as f32 * 0.4 - 0.4, 0.1 + (i / 9) as f32 * 0.8)).collect();
    pts.iter().map(|&x| (pa.project(x).unwrap() - pb.project(x).unwrap()).length() as f64).sum::<f64>() / 27.0
}

/// A camera turned 1.5° and moved 5 cm off in the capture's calibration: `--refine-cameras` brings
/// it back from the keypoints, says so, records it in poses.json and writes the refined cameras
/// to --out, leaving the capture's calibration as it was.
#[test]
fn refine_cameras_corrects_a_camera_that_is_off() {
    use vk_posetrack::camera::{calibration, matrix_to_rodrigues};
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("cap");
    synth(&cap, &["--keypoints", "--keypoint-noise", "1"]);
    let file = cap.join("calibration.toml");
    let truth = calibration::load(&file).unwrap();
    let mut cams = truth.clone();
    let turn = glam::DMat3::from_axis_angle(glam::DVec3::new(0.3, 1.0, 0.2).normalize(), 1.5f64.to_radians());
    let centre = cams[2].centre() + glam::DVec3::new(0.03, 0.04, 0.0);
    let r = turn * cams[2].rotation_matrix();
    cams[2].rotation = matrix_to_rodrigues(r);
    cams[2].translation = (-(r * centre)).into();
    calibration::save(&file, &cams).unwrap();
    let written = std::fs::read(&file).unwrap();
    let out = d.path().join("run");
    let kp = cap.join("keypoints");
    let o = run(&[
        "track",
        cap.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--particles",
        "4",
        "--keypoints",
        kp.to_str().unwrap(),
        "--refine-cameras",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("cameras refined from the keypoints") && e.contains("cam_03: median reprojection error"), "{e}");
    assert_eq!(std::fs::read(&file).unwrap(), written, "the capture's calibration is not written");
    let refined = calibration::load(&out.join("calibration.refined.toml")).unwrap();
    let (before, after) = (image_gap(&cams[2], &truth[2]), image_gap(&refined[2], &truth[2]));
    eprintln!("cam_03 off by {before:.2} px over the volume, refined {after:.2} px");
    assert!(after < before / 2.0, "off by {before} px, refined {after} px");
    let poses: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("poses.json")).unwrap()).unwrap();
    let c = &poses["cameras_refined"][2];
    assert_eq!(c["camera"], "cam_03");
    assert!(c["before_px"].as_f64().unwrap() > 2.0 * c["after_px"].as_f64().unwrap(), "{c}");
}
