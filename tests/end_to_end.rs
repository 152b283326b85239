//! End to end through the real binary: synthesise a small capture, track it, evaluate it, and hold
//! the error to a bound.

mod common;
use common::*;

fn track_and_eval(cap: &std::path::Path, run_dir: &std::path::Path, backend: &str) -> serde_json::Value {
    let o = run(&["track", cap.to_str().unwrap(), "--out", run_dir.to_str().unwrap(), "--backend", backend]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["eval", run_dir.to_str().unwrap(), "--capture", cap.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Tracks the same capture on both backends (the Vulkan one under the validation layers): the
/// GPU must be as accurate as the CPU reference, and both within the bound.
#[test]
fn synth_track_eval_within_bound_on_both_backends() {
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("cap");
    let run_dir = d.path().join("run");
    let o = run(&["synth", "--out", cap.to_str().unwrap(), "--cameras", "6", "--width", "240", "--height", "192", "--frames", "0..3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = track_and_eval(&cap, &run_dir, "vulkan");
    let cpu = track_and_eval(&cap, &d.path().join("run-cpu"), "cpu");
    let mean = e["mean_cm"].as_f64().unwrap();
    let cpu_mean = cpu["mean_cm"].as_f64().unwrap();
    // Measured 3.70 cm on lavapipe and 3.69 cm on the CPU (2026-12-14): the two runs differ only
    // where a boundary pixel tips a near tie.
    assert!(mean <= cpu_mean * 1.1 + 0.2, "vulkan {mean} cm, cpu {cpu_mean} cm");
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

/// `bench` measures both backends and records which is faster; `track --backend auto` on a
/// machine whose only Vulkan device is lavapipe then takes that one and says why. (On a machine
/// with a GPU auto takes the GPU whatever the record says.)
#[test]
fn auto_takes_the_backend_bench_measured_faster() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let cache = d.path().join("cache");
    let with_cache = |args: &[&str]| bin().args(args).env("XDG_CACHE_HOME", &cache).output().unwrap();
    // Before any bench: the CPU backend, for want of a measurement.
    let o = with_cache(&["devices"]);
    let devices = String::from_utf8_lossy(&o.stdout).into_owned();
    let gpu = !devices.contains("(CPU,");
    let out = d.path().join("before");
    let o = with_cache(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--frames", "0..1", "--particles", "2"]);
    let first = stderr(&o).lines().next().unwrap_or_default().to_string();
    assert!(o.status.success(), "{}", stderr(&o));
    if !gpu {
        assert!(first.starts_with("backend cpu") && first.contains("not yet compared"), "{first}");
    }
    let o = with_cache(&["bench", cap.to_str().unwrap(), "--particles", "4", "--reps", "3", "--track-frames", "0", "--batches", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let file = cache.join("vk-posetrack").join("backend-speed.json");
    let records: serde_json::Value = serde_json::from_slice(&std::fs::read(&file).expect("bench wrote its record")).unwrap();
    let r = &records[0];
    let vulkan_faster = r["vulkan_per_s"].as_f64().unwrap() > r["cpu_per_s"].as_f64().unwrap();
    let out = d.path().join("after");
    let o = with_cache(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--frames", "0..1", "--particles", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let first = stderr(&o).lines().next().unwrap_or_default().to_string();
    if gpu {
        assert!(first.starts_with("backend vulkan"), "{first}");
    } else if vulkan_faster {
        assert!(first.starts_with("backend vulkan") && first.contains("measured faster here"), "{first}");
    } else {
        assert!(first.starts_with("backend cpu") && first.contains("measured slower here"), "{first}");
    }
}
