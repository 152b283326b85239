//! Helpers shared by the integration tests: run the real binary, make small captures.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The real binary, with the Vulkan validation layers on: a run they report anything in fails.
/// Its cache folder is an empty one of this test binary's, so that no speed record `bench` left
/// on this machine changes what `--backend auto` takes (`vk_posetrack::speed`).
pub fn bin() -> Command {
    static CACHE: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    let mut c = Command::new(env!("CARGO_BIN_EXE_vk-posetrack"));
    c.env("VK_POSETRACK_VALIDATION", "1");
    c.env("XDG_CACHE_HOME", CACHE.get_or_init(|| tempfile::tempdir().expect("a temporary folder")).path());
    c
}

/// Runs the binary and returns its output.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small synthetic capture (3 cameras, 96x80, 2 frames) in `dir/name`.
pub fn small_capture(dir: &Path, name: &str) -> PathBuf {
    small_capture_with(dir, name, "0..2", &[])
}

/// [`small_capture`] of `frames`, with more synth flags.
pub fn small_capture_with(dir: &Path, name: &str, frames: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let args = ["synth", "--out", out.to_str().unwrap(), "--cameras", "3", "--width", "96", "--height", "80", "--frames", frames];
    let o = run(&[&args[..], extra].concat());
    assert!(o.status.success(), "synth failed: {}", stderr(&o));
    out
}

/// A capture of 3 cameras at 240x192, 2 frames, with camera images and background plates as well
/// as masks.
pub fn image_capture(dir: &Path, name: &str) -> PathBuf {
    image_capture_with(dir, name, "0..2", &[])
}

/// [`image_capture`] of `frames`, with more synth flags.
pub fn image_capture_with(dir: &Path, name: &str, frames: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let args =
        ["synth", "--out", out.to_str().unwrap(), "--cameras", "3", "--width", "240", "--height", "192", "--frames", frames, "--images"];
    let o = run(&[&args[..], extra].concat());
    assert!(o.status.success(), "synth failed: {}", stderr(&o));
    out
}

/// Asserts a clean failure: non-zero exit, no panic, and every `needle` in the message.
pub fn assert_clean_failure(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert!(!o.status.success(), "expected failure, got success; stderr: {e}");
    assert!(!e.contains("panicked"), "panic: {e}");
    for n in needles {
        assert!(e.contains(n), "`{n}` not in: {e}");
    }
}

/// A run's outputs as a comparison of two runs needs them: poses.json's frames without their wall
/// times, and every export file's bytes (`export::FILES`).
pub fn run_outputs(run: &Path) -> (Vec<serde_json::Value>, Vec<Vec<u8>>) {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("poses.json")).unwrap()).unwrap();
    let frames = v["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let mut f = f.clone();
            f.as_object_mut().unwrap().remove("seconds");
            f
        })
        .collect();
    let files = vk_posetrack::export::FILES.iter().map(|f| std::fs::read(run.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))).collect();
    (frames, files)
}

/// Encodes `images/<camera>/*.jpg` of `from` into `to/videos/<camera>.mkv` at 25 fps, with the
/// calibration (and the plates when `plates`); `vf` an optional ffmpeg filter (scaling).
pub fn videos_from_images(from: &Path, to: &Path, plates: bool, vf: Option<&str>) -> PathBuf {
    assert!(vk_posetrack::video::ffmpeg_available(), "these tests need ffmpeg (Debian/Ubuntu: apt install ffmpeg; .ci/setup installs it)");
    std::fs::create_dir_all(to.join("videos")).unwrap();
    std::fs::copy(from.join("calibration.toml"), to.join("calibration.toml")).unwrap();
    for cam in ["cam_01", "cam_02", "cam_03"] {
        let mut c = Command::new("ffmpeg");
        c.args(["-v", "error", "-y", "-framerate", "25", "-i"]).arg(from.join("images").join(cam).join("%06d.jpg"));
        if let Some(vf) = vf {
            c.args(["-vf", vf]);
        }
        let o = c.args(["-c:v", "ffv1"]).arg(to.join("videos").join(format!("{cam}.mkv"))).output().unwrap();
        assert!(o.status.success(), "ffmpeg: {}", String::from_utf8_lossy(&o.stderr));
        if plates {
            let (src, dst) = (from.join("background").join(cam), to.join("background").join(cam));
            std::fs::create_dir_all(&dst).unwrap();
            for f in std::fs::read_dir(src).unwrap() {
                let f = f.unwrap().path();
                std::fs::copy(&f, dst.join(f.file_name().unwrap())).unwrap();
            }
        }
    }
    to.to_path_buf()
}

/// A Python that imports `modules` (the field's own readers, as PyPI has them): `$env_var`, else
/// `python3`, where it has them. Where neither does, it says so (with `install`, the pip line
/// that gets them) and gives `None`, unless `VK_POSETRACK_REQUIRE_READERS=1` (set by `.ci/run`),
/// when it fails the test: CI always reads the files with them.
pub fn reader_python(env_var: &str, modules: &str, install: &str) -> Option<String> {
    let has = |py: &str| Command::new(py).args(["-c", &format!("import {modules}")]).output().is_ok_and(|o| o.status.success());
    let found = std::env::var(env_var).ok().into_iter().chain(["python3".to_string()]).find(|p| has(p));
    if found.is_none() {
        let required = std::env::var("VK_POSETRACK_REQUIRE_READERS").is_ok_and(|v| v == "1");
        assert!(!required, "VK_POSETRACK_REQUIRE_READERS=1 but no Python with {modules} ({env_var})");
        eprintln!("skipped: no Python with {modules} ({install}; .ci/run does)");
    }
    found
}
