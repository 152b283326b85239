//! End to end through the real binary: synthesise a small capture, track it, evaluate it, and hold
//! the error to a bound.

mod common;
use common::*;

#[test]
fn synth_track_eval_within_bound() {
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("cap");
    let run_dir = d.path().join("run");
    let o = run(&["synth", "--out", cap.to_str().unwrap(), "--cameras", "6", "--width", "240", "--height", "192", "--frames", "0..3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["track", cap.to_str().unwrap(), "--out", run_dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["eval", run_dir.to_str().unwrap(), "--capture", cap.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mean = e["mean_cm"].as_f64().unwrap();
    // Measured 3.7 cm on this capture, worst joint 7.3 cm (low resolution: one pixel is about 2 cm
    // at the subject, and only 3 frames).
    assert!(mean < 5.0, "mean error {mean} cm");
    for (name, j) in e["joints"].as_object().unwrap() {
        assert!(j["mean_cm"].as_f64().unwrap() < 12.0, "{name}: {j}");
        assert!(j["max_cm"].as_f64().unwrap() >= j["mean_cm"].as_f64().unwrap());
    }
    assert_eq!(e["frames"].as_array().unwrap().len(), 3);
    // The text report names every joint and the Table 3 mean.
    let o = run(&["eval", run_dir.to_str().unwrap(), "--capture", cap.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("l_wrist") && text.contains("mean over the 16 joints"), "{text}");
}
