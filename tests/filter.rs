//! The exports' smoothing (`vk_posetrack::filter`) through `track`, `export` and `eval`: the
//! default Butterworth filter makes the exports, poses.json keeps the tracked poses beside the
//! filtered ones and says which filter, the bones keep their lengths, `--filter none` gives the
//! tracked joints back, and a cut-off the frame rate cannot carry is refused before any work.

mod common;
use common::*;
use vk_posetrack::record::TrackResult;

/// joints.csv's first row's values after frame and time.
fn csv_row(path: &std::path::Path, row: usize) -> Vec<f32> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().nth(1 + row).unwrap().split(',').skip(2).map(|x| x.parse().unwrap()).collect()
}

#[test]
fn the_exports_are_smoothed_and_the_tracked_poses_kept() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture_with(d.path(), "cap", "0..12", &[]);
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("exports filtered: butterworth, order 4, zero-lag, cut-off 6 Hz"), "{}", stderr(&o));
    let r = TrackResult::load(&out.join("poses.json")).unwrap();
    let f = r.filtered.as_ref().expect("poses.json has the filtered poses");
    assert_eq!((f.poses.len(), f.joints.len()), (12, 12));
    // The exports hold the filtered joints, not the tracked ones; and they differ.
    let row = csv_row(&out.join("joints.csv"), 5);
    let filtered: Vec<f32> = f.joints[5].iter().flatten().copied().collect();
    let tracked: Vec<f32> = r.frames[5].joints.iter().flatten().copied().collect();
    assert!(row.iter().zip(&filtered).all(|(a, b)| (a - b).abs() < 2e-6), "joints.csv is the filtered joints");
    assert!(tracked.iter().zip(&filtered).any(|(a, b)| (a - b).abs() > 1e-4), "the filter changed nothing");
    let desc: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("joints.json")).unwrap()).unwrap();
    assert_eq!(desc["filter"], "butterworth, order 4, zero-lag, cut-off 6 Hz");
    // The bones keep their lengths: the joints are the skeleton's of the filtered poses.
    let bone = |j: &[[f32; 3]], a: usize, b: usize| glam::Vec3::from_array(j[a]).distance(glam::Vec3::from_array(j[b]));
    for (fj, fr) in f.joints.iter().zip(&r.frames) {
        for (a, b) in [(0, 2), (2, 3)] {
            assert!((bone(fj, a, b) - bone(&fr.joints, a, b)).abs() < 1e-4);
        }
    }
    // Scored as exported: smoother (less jitter) than as tracked.
    let jitter = |extra: &[&str]| {
        let o = run(&[&["eval", out.to_str().unwrap(), "--capture", cap.to_str().unwrap(), "--json"], extra].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["jitter_cm"].as_f64().unwrap()
    };
    let (raw, smooth) = (jitter(&[]), jitter(&["--exported"]));
    assert!(smooth < raw, "jitter {smooth} as exported, {raw} as tracked");

    // export --filter none: the tracked joints.
    let plain = d.path().join("plain");
    let o = run(&["export", out.to_str().unwrap(), "--out", plain.to_str().unwrap(), "--filter", "none"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let row = csv_row(&plain.join("joints.csv"), 5);
    assert!(row.iter().zip(&tracked).all(|(a, b)| (a - b).abs() < 2e-6), "--filter none exports the tracked joints");

    // A cut-off at or above half the frame rate (25 fps: 12.5 Hz) is refused before tracking.
    let bad = d.path().join("bad");
    let o = run(&["track", cap.to_str().unwrap(), "--out", bad.to_str().unwrap(), "--backend", "cpu", "--cutoff", "12.5"]);
    assert!(!o.status.success() && stderr(&o).contains("half the frame rate"), "{}", stderr(&o));
    assert!(!bad.exists(), "nothing is made");
    let o = run(&["track", cap.to_str().unwrap(), "--out", bad.to_str().unwrap(), "--filter", "median", "--filter-window", "4"]);
    assert!(!o.status.success() && stderr(&o).contains("odd"), "{}", stderr(&o));
}
