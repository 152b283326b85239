//! `batch` through the real binary: a manifest of three small takes gives the same outputs
//! serially, with two workers and in two shards; a batch killed part-way and run again finishes
//! without redoing finished takes.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const FLAGS: [&str; 8] = ["--backend", "cpu", "--particles", "4", "--passes", "1", "--first-passes", "1"];

/// Three takes: two stretches of the built-in walk and one of the test run clip, 3 views of 96x80.
/// Take b is longer than the first frames' window (`track::FIRST_WINDOW`), whose frames reach
/// the checkpoint together, so that the batch can be killed inside the take after it as well as
/// inside it (a window resumed in part is redone: `track::whole_window`).
fn manifest(dir: &Path) -> PathBuf {
    for (name, motion, frames) in [("a", "builtin", "0..3"), ("b", "builtin", "5..11"), ("c", "tests/data/video/deepmimic_run.bvh", "0..3")]
    {
        let cap = dir.join(format!("cap_{name}"));
        let o = run(&[
            "synth",
            "--out",
            cap.to_str().unwrap(),
            "--motion",
            motion,
            "--cameras",
            "3",
            "--width",
            "96",
            "--height",
            "80",
            "--frames",
            frames,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let m = dir.join("takes.toml");
    std::fs::write(
        &m,
        "[[take]]\nname = \"a\"\ncapture = \"cap_a\"\n\n[[take]]\nname = \"b\"\ncapture = \"cap_b\"\nseed = 3\n\n\
         [[take]]\nname = \"c\"\ncapture = \"cap_c\"\nframes = \"1..3\"\n",
    )
    .unwrap();
    m
}

fn batch(m: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let o = run(&[&["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap()][..], &FLAGS, extra].concat());
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    o
}

#[test]
fn serial_workers_and_shards_give_the_same_outputs_and_a_killed_batch_finishes() {
    let d = tempfile::tempdir().unwrap();
    let m = manifest(d.path());
    let serial = d.path().join("serial");
    let o = batch(&m, &serial, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(table.contains("| a | tracked | 3 |") && table.contains("| c | tracked | 2 |"), "{table}");
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(serial.join("batch.json")).unwrap()).unwrap();
    assert_eq!(summary["takes"].as_array().unwrap().len(), 3);

    let two = d.path().join("two");
    assert!(batch(&m, &two, &["--workers", "2"]).status.success());
    let sharded = d.path().join("sharded");
    for s in ["0/2", "1/2"] {
        assert!(batch(&m, &sharded, &["--shard", s]).status.success());
    }
    assert!(sharded.join("batch-shard-0-of-2.json").is_file() && sharded.join("batch-shard-1-of-2.json").is_file());
    for t in ["a", "b", "c"] {
        assert_eq!(run_outputs(&two.join(t)), run_outputs(&serial.join(t)), "take {t}, two workers");
        assert_eq!(run_outputs(&sharded.join(t)), run_outputs(&serial.join(t)), "take {t}, two shards");
    }
    // Run again: every take is complete and skipped.
    let o = batch(&m, &serial, &[]);
    assert!(String::from_utf8_lossy(&o.stdout).matches("skipped").count() == 3, "{}", String::from_utf8_lossy(&o.stdout));

    // Killed while take b is under way, then run again: a is skipped, b resumed, c tracked.
    let cut = d.path().join("cut");
    let args = [&["batch", m.to_str().unwrap(), "--out", cut.to_str().unwrap()][..], &FLAGS].concat();
    let mut child = bin().args(&args).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    let t0 = Instant::now();
    let lines = |p: &Path| std::fs::read_to_string(p).map(|t| t.lines().count()).unwrap_or(0);
    while lines(&cut.join("b/.vk-posetrack.checkpoint")) < 3 {
        assert!(t0.elapsed() < Duration::from_secs(120), "take b never started");
        assert!(child.try_wait().unwrap().is_none(), "the batch ended before it could be killed");
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let o = batch(&m, &cut, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(table.contains("| a | skipped |") && table.contains("| b | resumed |") && table.contains("| c | tracked |"), "{table}");
    for t in ["a", "b", "c"] {
        assert_eq!(run_outputs(&cut.join(t)), run_outputs(&serial.join(t)), "take {t}, after the kill");
    }
}

#[test]
fn one_failing_take_is_reported_and_the_others_finish() {
    let d = tempfile::tempdir().unwrap();
    let m = manifest(d.path());
    // Take b's calibration is broken after the manifest was checked.
    std::fs::write(d.path().join("cap_b/calibration.toml"), "not toml [").unwrap();
    let out = d.path().join("runs");
    let o = batch(&m, &out, &["--markers", "body25"]);
    assert_clean_failure(&o, &["1 of 3 takes failed", "calibration.toml"]);
    assert!(out.join("a/poses.json").is_file() && out.join("c/poses.json").is_file());
    // The command line's marker set reaches every take.
    assert!(std::fs::read_to_string(out.join("a/joints.trc")).unwrap().contains("\tCHip\t"));
    assert!(!out.join("b").exists(), "a take that failed before tracking leaves nothing");
}

/// `--devices` gives each Vulkan device a worker of its own; on a machine with lavapipe alone,
/// device 0 runs the takes and they come out as a serial Vulkan batch's.
#[test]
fn a_worker_per_vulkan_device_gives_the_serial_outputs() {
    let d = tempfile::tempdir().unwrap();
    let m = manifest(d.path());
    let flags = ["--particles", "4", "--passes", "1", "--first-passes", "1", "--backend", "vulkan"];
    let go = |out: &Path, extra: &[&str]| {
        let o = run(&[&["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap()][..], &flags, extra].concat());
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let (serial, devices) = (d.path().join("serial"), d.path().join("devices"));
    go(&serial, &[]);
    go(&devices, &["--devices", "0"]);
    for t in ["a", "b", "c"] {
        assert_eq!(run_outputs(&devices.join(t)), run_outputs(&serial.join(t)), "take {t}");
        let backend = std::fs::read_to_string(devices.join(t).join("poses.json")).unwrap();
        assert!(backend.contains("\"backend\": \"vulkan"), "take {t} ran on Vulkan");
    }
    let o = run(&["batch", m.to_str().unwrap(), "--out", d.path().join("x").to_str().unwrap(), "--backend", "cpu", "--devices", "0"]);
    assert_clean_failure(&o, &["--devices", "--workers"]);
}
