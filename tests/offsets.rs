//! Camera time offsets found from the silhouettes: a synthetic run filmed by 4 cameras, two of them
//! started a few frames early or late, must come back with those shifts, and the capture with the
//! offsets applied must be in step again.

use vk_posetrack::capture::Capture;
use vk_posetrack::synth::{film, Motion, SynthConfig};

fn run_capture(keypoints: Option<vk_posetrack::synth::keypoints::KeypointNoise>) -> Capture {
    let clip = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/video/deepmimic_run.bvh");
    let cfg = SynthConfig { motion: Motion::File(clip.into()), cameras: 4, width: 240, height: 192, keypoints, ..SynthConfig::default() };
    film(&cfg).unwrap()
}

/// Camera c's frame f shows time f + START[c]; every camera keeps n - 4 frames.
const START: [usize; 4] = [2, 4, 1, 2];

/// `truth` as four cameras started at `START` would film it: silhouettes and keypoints alike.
fn shifted(truth: &Capture) -> Capture {
    let len = truth.num_frames() - 4;
    let mut shifted = truth.clone();
    shifted.silhouettes = truth.silhouettes.reindexed(|f, c| f + START[c], len, 4);
    shifted.keypoints = truth.keypoints.as_ref().map(|k| std::sync::Arc::new(k.reindexed(|f, c| f + START[c], len, 4)));
    shifted.frame_names = truth.frame_names[..len].to_vec();
    shifted.ground_truth = None;
    shifted
}

/// The offsets the search finds in a capture shifted by [`shifted`], checked to be the known ones
/// and decided.
fn shifts_found(shifted: &Capture) -> Vec<vk_posetrack::offsets::CameraOffset> {
    let found = vk_posetrack::offsets::estimate(shifted, 3).unwrap();
    // The frame of camera c that shows camera 0's frame t is t + START[0] - START[c].
    let offsets: Vec<i32> = found.iter().map(|o| o.offset).collect();
    assert_eq!(offsets, [0, -2, 1, 0], "{found:?}");
    assert!(found.iter().all(|o| o.decided), "every shift stands out: {found:?}");
    found
}

#[test]
fn known_shifts_are_found_and_undone() {
    let truth = run_capture(None);
    let n = truth.num_frames();
    assert!(n >= 20, "{n} frames");
    let len = n - 4;
    let shifted = shifted(&truth);
    let found = shifts_found(&shifted);
    let fixed = vk_posetrack::offsets::apply(&shifted, &found).unwrap();
    assert_eq!(fixed.offsets.as_deref(), Some(&found[..]));
    // In step again: every camera's frame t is the same moment (camera 0's time t + 2).
    assert_eq!(fixed.num_frames(), len - 3);
    for t in 0..fixed.num_frames() {
        for (c, m) in fixed.views(t).unwrap().iter().enumerate() {
            assert_eq!(m.words, truth.views(t + 2 + 2).unwrap()[c].words, "frame {t}, camera {c}");
        }
    }
    // A capture in step is found in step.
    let synced = vk_posetrack::offsets::estimate(&truth, 3).unwrap();
    assert!(synced.iter().all(|o| o.offset == 0), "{synced:?}");
}

mod common;
use common::*;

#[test]
fn track_finds_the_offsets_says_them_and_records_them() {
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("cap");
    let clip = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/video/deepmimic_run.bvh");
    let o = run(&["synth", "--motion", clip, "--out", cap.to_str().unwrap(), "--cameras", "4", "--width", "160", "--height", "128"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // cam_03 started 2 frames late: its frame f shows the others' frame f + 2. Every camera keeps
    // the same frame names, the last two dropped.
    let dir = |c: &str| cap.join("silhouettes").join(c);
    let mut names: Vec<String> = std::fs::read_dir(dir("cam_01")).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    let n = names.len();
    for (f, name) in names.iter().enumerate().take(n - 2) {
        std::fs::copy(dir("cam_03").join(&names[f + 2]), d.path().join(name)).unwrap();
    }
    for c in ["cam_01", "cam_02", "cam_03", "cam_04"] {
        for name in &names[n - 2..] {
            std::fs::remove_file(dir(c).join(name)).unwrap();
        }
    }
    for name in &names[..n - 2] {
        std::fs::rename(d.path().join(name), dir("cam_03").join(name)).unwrap();
    }
    std::fs::remove_file(cap.join("ground_truth.json")).unwrap();
    let out = d.path().join("run");
    let (cap_s, out_s) = (cap.to_str().unwrap().to_string(), out.to_str().unwrap().to_string());
    let args = |extra: &[&'static str]| -> Vec<String> {
        let base =
            ["track", &cap_s, "--out", &out_s, "--backend", "cpu", "--particles", "4", "--passes", "1", "--first-passes", "1", "--force"];
        base.iter().map(|s| s.to_string()).chain(extra.iter().map(|s| s.to_string())).collect()
    };
    let run_s = |a: Vec<String>| run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let o = run_s(args(&["--offsets", "auto"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("cam_02 +0") && stderr(&o).contains("cam_03 -2"), "{}", stderr(&o));
    let r = vk_posetrack::record::TrackResult::load(&out.join("poses.json")).unwrap();
    let offsets: Vec<i32> = r.offsets.unwrap().iter().map(|o| o.offset).collect();
    assert_eq!(offsets, [0, 0, -2, 0]);
    assert_eq!(r.frames.len(), n - 4, "the frames every camera has");
    // Masks are taken to be in step unless asked; a bad list is a clean error.
    let o = run_s(args(&[]));
    assert!(o.status.success() && !stderr(&o).contains("time offsets"), "{}", stderr(&o));
    assert!(vk_posetrack::record::TrackResult::load(&out.join("poses.json")).unwrap().offsets.is_none());
    assert_clean_failure(&run_s(args(&["--offsets", "cam_09=1"])), &["no camera `cam_09`"]);
    assert_clean_failure(&run_s(args(&["--offsets", "cam_02=x"])), &["whole number of frames"]);
}

/// The same shifts found from keypoints (a detector's, with its faults: noise, outliers, swapped
/// sides) instead of the silhouettes.
#[test]
fn known_shifts_are_found_from_keypoints() {
    let truth = run_capture(Some(Default::default()));
    let shifted = shifted(&truth);
    let found = shifts_found(&shifted);
    // The offsets move the keypoints with the silhouettes: in step again, as the truth's.
    let fixed = vk_posetrack::offsets::apply(&shifted, &found).unwrap();
    for t in 0..fixed.num_frames() {
        assert_eq!(fixed.keypoints(t), truth.keypoints(t + 2 + 2), "frame {t}");
    }
}
