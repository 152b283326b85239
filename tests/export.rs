//! `track` writes BVH, CSV and TRC beside poses.json; each reads back to the tracked joints.

mod common;
use common::*;
use vk_posetrack::export::y_up;
use vk_posetrack::record::TrackResult;
use vk_posetrack::synth::bvh::Bvh;

/// The markers of Pose2Sim's HALPE_26 that we give, in its TRC order.
const HALPE26_MARKERS: [&str; 15] = [
    "Hip",
    "RHip",
    "RKnee",
    "RAnkle",
    "LHip",
    "LKnee",
    "LAnkle",
    "Neck",
    "Head",
    "RShoulder",
    "RElbow",
    "RWrist",
    "LShoulder",
    "LElbow",
    "LWrist",
];

/// A TRC's marker names (its fourth line, after `Frame#` and `Time`).
fn trc_markers<'a>(lines: &[&'a str]) -> Vec<&'a str> {
    lines[3].split('\t').skip(2).filter(|s| !s.is_empty()).collect()
}

fn numbers(line: &str, sep: char) -> Vec<f64> {
    line.split(sep).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect()
}

#[test]
fn bvh_csv_and_trc_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--fps", "30"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = TrackResult::load(&out.join("poses.json")).unwrap();
    assert_eq!(r.fps, 30.0);
    // Each camera's model-to-silhouette IoU, checked after the run.
    let fits = r.view_fit.as_ref().expect("view_fit in poses.json");
    assert_eq!(fits.iter().map(|v| v.camera.as_str()).collect::<Vec<_>>(), ["cam_01", "cam_02", "cam_03"]);
    assert!(fits.iter().all(|v| v.frames == 2 && v.iou.is_some_and(|x| x > 0.5 && x <= 1.0)), "{fits:?}");
    assert!(stderr(&o).contains("model-to-silhouette IoU per camera (2 frames checked): cam_01 0."), "{}", stderr(&o));
    let n = r.frames.len();
    assert_eq!(n, 2);

    // BVH: the parser's forward kinematics gives the tracked joints back (Y up, centimetres).
    let bvh = Bvh::load(&out.join("motion.bvh")).unwrap();
    assert_eq!(bvh.frames.len(), n);
    assert!((bvh.frame_time - 1.0 / 30.0).abs() < 1e-6);
    for (f, fr) in r.frames.iter().enumerate() {
        let (got, _) = bvh.positions(f);
        for (g, j) in got.iter().zip(&fr.joints) {
            let want = y_up(glam::Vec3::from_array(*j)).as_dvec3() * 100.0;
            assert!((*g - want).length() < 1e-2, "frame {f}: {g} vs {want} cm");
        }
    }

    // CSV: a header naming every joint's axes, then one row per frame in metres (Z up).
    let csv = std::fs::read_to_string(out.join("joints.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 2 + 3 * r.joint_names.len());
    assert_eq!(header[2], format!("{}_x", r.joint_names[0]));
    for (line, fr) in lines.zip(&r.frames) {
        let v: Vec<f64> = line.split(',').skip(1).map(|s| s.parse().unwrap()).collect();
        for (k, j) in fr.joints.iter().enumerate() {
            for a in 0..3 {
                assert!((v[1 + 3 * k + a] - j[a] as f64).abs() < 1e-5);
            }
        }
    }

    // TRC: OpenSim's header, then rows of frame, time and X Y Z per marker (Y up, metres).
    let trc = std::fs::read_to_string(out.join("joints.trc")).unwrap();
    let lines: Vec<&str> = trc.lines().collect();
    assert!(lines[0].starts_with("PathFileType\t4\t(X/Y/Z)\tjoints.trc"));
    let meta = numbers(&lines[2].replace("\tm\t", "\t"), '\t');
    assert_eq!(meta[2] as usize, n);
    assert_eq!(meta[3] as usize, r.joint_names.len());
    assert!(lines[3].contains(&r.joint_names[8]));
    for (k, fr) in r.frames.iter().enumerate() {
        let v = numbers(lines[6 + k], '\t');
        assert_eq!(v[0] as usize, k + 1);
        for (m, j) in fr.joints.iter().enumerate() {
            let p = y_up(glam::Vec3::from_array(*j));
            for a in 0..3 {
                assert!((v[2 + 3 * m + a] - p[a] as f64).abs() < 1e-5);
            }
        }
    }

    // The DOF angles as OpenSim's .mot: its header, then time and the 32 values (degrees, metres).
    let mot = std::fs::read_to_string(out.join("angles.mot")).unwrap();
    let lines: Vec<&str> = mot.lines().collect();
    assert_eq!(&lines[..6], ["angles.mot", "version=1", &format!("nRows={n}"), "nColumns=33", "inDegrees=yes", "endheader"]);
    assert!(lines[6].starts_with("time\troot_x\troot_y\troot_z\ttorso_alpha"));
    for (k, fr) in r.frames.iter().enumerate() {
        let v = numbers(lines[7 + k], '\t');
        assert!((v[0] - k as f64 / 30.0).abs() < 1e-6);
        assert!((v[1] - fr.pose[0] as f64).abs() < 1e-5 && (v[4] - (fr.pose[3] as f64).to_degrees()).abs() < 1e-4);
    }
    // joints.json says every file's units and axes; poses.json its world.
    let desc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("joints.json")).unwrap()).unwrap();
    assert_eq!((desc["joints.csv"]["units"].as_str(), desc["joints.csv"]["up"].as_str()), (Some("m"), Some("+Z")));
    assert_eq!((desc["joints.trc"]["up"].as_str(), desc["motion.bvh"]["units"].as_str()), (Some("+Y"), Some("cm")));
    assert_eq!((r.world.units.as_str(), r.world.up.as_str()), ("m", "+Z"));

    // export rewrites them from poses.json, refusing to replace without --force.
    let o = run(&["export", out.to_str().unwrap()]);
    assert_clean_failure(&o, &["motion.bvh", "already exists"]);
    let before = std::fs::read_to_string(out.join("motion.bvh")).unwrap();
    let o = run(&["export", out.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(out.join("motion.bvh")).unwrap(), before);

    // Pose2Sim's HALPE_26 markers: its names in its order, the mid-hip between our hips, the
    // markers we cannot give (feet, nose) left out and named in joints.json.
    let o = run(&["export", out.to_str().unwrap(), "--force", "--markers", "halpe26"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let trc = std::fs::read_to_string(out.join("joints.trc")).unwrap();
    let lines: Vec<&str> = trc.lines().collect();
    let want = HALPE26_MARKERS;
    assert_eq!(trc_markers(&lines), want);
    let v = numbers(lines[6], '\t');
    let j = |name: &str| y_up(glam::Vec3::from_array(r.frames[0].joints[r.joint_names.iter().position(|n| n == name).unwrap()]));
    let mid = (j("l_hip") + j("r_hip")) / 2.0;
    for a in 0..3 {
        assert!((v[2 + a] - mid[a] as f64).abs() < 1e-5, "Hip is the hips' midpoint");
        assert!((v[2 + 3 * 8 + a] - j("head_top")[a] as f64).abs() < 1e-5, "Head is the top of the head");
    }
    // The C3D is read by ezc3d and the `c3d` package: tests/c3d_readers.rs.
    let desc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("joints.json")).unwrap()).unwrap();
    assert_eq!(desc["joints.trc"]["marker_set"], "halpe26");
    assert!(desc["joints.trc"]["not_given"].as_array().unwrap().iter().any(|m| m == "LHeel"));

    // A poses.json that parses but holds what eval and export cannot use is refused, by name.
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("poses.json")).unwrap()).unwrap();
    let bad = d.path().join("bad");
    std::fs::create_dir(&bad).unwrap();
    for (edit, want) in [(serde_json::json!({"fps": 0.0}), "fps 0: need 0.1 to 1000"), (serde_json::json!({"frames": []}), "no frames")] {
        let mut j = json.clone();
        for (k, v) in edit.as_object().unwrap() {
            j[k] = v.clone();
        }
        std::fs::write(bad.join("poses.json"), serde_json::to_string(&j).unwrap()).unwrap();
        assert_clean_failure(&run(&["export", bad.to_str().unwrap(), "--force"]), &["bad/poses.json", want]);
    }
    let mut j = json.clone();
    j["frames"][1]["joints"][3][0] = serde_json::json!(1e39);
    std::fs::write(bad.join("poses.json"), serde_json::to_string(&j).unwrap()).unwrap();
    // Past f32's range: the exact float parser (serde_json's float_roundtrip) refuses it as read.
    assert_clean_failure(&run(&["export", bad.to_str().unwrap(), "--force"]), &["bad/poses.json", "number out of range"]);
    j["frames"][1]["joints"][3][0] = serde_json::json!(1e20);
    std::fs::write(bad.join("poses.json"), serde_json::to_string(&j).unwrap()).unwrap();
    let o = run(&["eval", bad.to_str().unwrap(), "--capture", cap.to_str().unwrap(), "--plots", d.path().join("plots").to_str().unwrap()]);
    assert_clean_failure(&o, &["bad/poses.json", "more than 10000 m from the origin"]);
    assert!(!bad.join("motion.bvh").exists());
}

#[test]
fn overlays_show_silhouettes_and_skeleton() {
    use vk_posetrack::overlay::{BONE, OBSERVED, OVERLAP, SPILL};
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--overlays"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = TrackResult::load(&out.join("poses.json")).unwrap();
    for cam in ["cam_01", "cam_02", "cam_03"] {
        for f in &r.frames {
            let img = image::open(out.join("overlays").join(cam).join(format!("{}.png", f.frame))).unwrap().to_rgb8();
            assert_eq!((img.width(), img.height()), (96, 80));
            let count = |c| img.pixels().filter(|p| **p == c).count();
            let (overlap, spill, missed, bone) = (count(OVERLAP), count(SPILL), count(OBSERVED), count(BONE));
            // A fit: the model covers more of the silhouette than it misses and spills together
            // (at 96x80 a pixel is 4 cm at the subject, so boundaries are coarse).
            assert!(overlap > 80 && overlap > spill + missed, "{cam} {}: overlap {overlap}, spill {spill}, missed {missed}", f.frame);
            assert!(bone > 20, "{cam} {}: skeleton drawn ({bone} px)", f.frame);
        }
    }
    // A second run without --force leaves the overlays alone.
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--overlays"]);
    assert_clean_failure(&o, &["already exists"]);
    assert!(out.join("overlays/cam_01").is_dir());
    // One with --force and no --overlays replaces the set: the old overlays, of other poses, go.
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("poses.json").is_file() && !out.join("overlays").exists());
}

#[test]
fn ground_truth_exports_under_coco17() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let gt = vk_posetrack::capture::GroundTruth::load(&cap.join("ground_truth.json")).unwrap();
    // Nothing is written into the capture: --truth needs --out.
    let o = run(&["export", cap.to_str().unwrap(), "--truth"]);
    assert_clean_failure(&o, &["--truth needs --out"]);
    let out = d.path().join("truth");
    let o = run(&["export", cap.to_str().unwrap(), "--truth", "--out", out.to_str().unwrap(), "--markers", "coco17"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!cap.join("joints.trc").exists());
    // COCO_17 in Pose2Sim's order, its Neck the shoulders' midpoint, the values the truth's joints.
    let trc = std::fs::read_to_string(out.join("joints.trc")).unwrap();
    let lines: Vec<&str> = trc.lines().collect();
    // Pose2Sim's COCO_17 tree is its HALPE_26 tree without the head top (and the feet and nose).
    let want: Vec<&str> = HALPE26_MARKERS.into_iter().filter(|m| *m != "Head").collect();
    assert_eq!(trc_markers(&lines), want);
    assert_eq!(numbers(&lines[2].replace("\tm\t", "\t"), '\t')[2] as usize, gt.frames.len());
    let j =
        |f: usize, name: &str| y_up(glam::Vec3::from_array(gt.frames[f].joints[gt.joint_names.iter().position(|n| n == name).unwrap()]));
    for f in 0..gt.frames.len() {
        let v = numbers(lines[6 + f], '\t');
        let neck = (j(f, "l_shoulder") + j(f, "r_shoulder")) / 2.0;
        for a in 0..3 {
            assert!((v[2 + 3 * 7 + a] - neck[a] as f64).abs() < 1e-5, "frame {f}: Neck is the shoulders' midpoint");
            assert!((v[2 + 3 * 13 + a] - j(f, "l_wrist")[a] as f64).abs() < 1e-5, "frame {f}: LWrist");
        }
    }
    let desc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("joints.json")).unwrap()).unwrap();
    assert_eq!(desc["joints.trc"]["marker_set"], "coco17");
    // A refused export makes no folder: a bad --fps, found after the truth loaded...
    let t3 = d.path().join("t3");
    let o = run(&["export", cap.to_str().unwrap(), "--truth", "--out", t3.to_str().unwrap(), "--fps=-1"]);
    assert_clean_failure(&o, &["--fps -1"]);
    assert!(!t3.exists(), "nothing made for a refused export");
    // ...or a bad ground truth, refused by name.
    std::fs::write(cap.join("ground_truth.json"), "{\"fps\": 25}").unwrap();
    let t2 = d.path().join("t2");
    let o = run(&["export", cap.to_str().unwrap(), "--truth", "--out", t2.to_str().unwrap()]);
    assert_clean_failure(&o, &["ground_truth.json"]);
    assert!(!t2.exists(), "nothing made for a failed export");
}
