//! The README's examples run as written: every `vk-posetrack` line of its `sh` blocks, in order, in
//! one scratch folder, with its `toml` block as `takes.toml`. The one thing a reader brings
//! themselves, a recording (`recording/`: a calibration, videos, keypoints; and the same as a
//! Pose2Sim project, `Demo_SinglePerson/`), is made first from a synthetic capture.

mod common;

use std::path::Path;
use std::process::Command;

/// The README's commands (the first screen's set-up lines left out: they are CI's own) and its
/// manifest.
fn examples() -> (Vec<String>, String) {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let (mut commands, mut manifest) = (Vec::new(), String::new());
    let mut block: Option<&str> = None;
    for line in readme.lines() {
        match (block, line.strip_prefix("```")) {
            (None, Some(kind)) => block = Some(kind),
            (Some(_), Some(_)) => block = None,
            (Some("sh"), None) if line.starts_with("vk-posetrack ") => commands.push(line.to_string()),
            (Some("toml"), None) => manifest += &format!("{line}\n"),
            _ => {}
        }
    }
    (commands, manifest)
}

/// `recording/` as a user has one: the calibration and one video per camera, but no keypoints
/// (the built-in detector finds the person), no masks and no plates; 8 frames, the fewest the
/// search for the cameras' time offsets takes.
fn recording(dir: &Path) {
    let src = common::image_capture_with(dir, "recording-src", "0..8", &[]);
    let rec = dir.join("recording");
    std::fs::create_dir_all(rec.join("videos")).unwrap();
    std::fs::copy(src.join("calibration.toml"), rec.join("calibration.toml")).unwrap();
    for cam in ["cam_01", "cam_02", "cam_03"] {
        let o = Command::new("ffmpeg")
            .args(["-v", "error", "-y", "-framerate", "25", "-i"])
            .arg(src.join("images").join(cam).join("%06d.jpg"))
            .args(["-c:v", "ffv1"])
            .arg(rec.join("videos").join(format!("{cam}.mkv")))
            .output()
            .expect("these tests need ffmpeg (.ci/setup installs it)");
        assert!(o.status.success(), "ffmpeg: {}", String::from_utf8_lossy(&o.stderr));
    }
    // The same recording as a Pose2Sim project has it: calibration/Calib_scene.toml and videos/.
    let p2s = dir.join("Demo_SinglePerson");
    std::fs::create_dir_all(p2s.join("calibration")).unwrap();
    std::fs::copy(src.join("calibration.toml"), p2s.join("calibration/Calib_scene.toml")).unwrap();
    std::fs::create_dir_all(p2s.join("videos")).unwrap();
    for cam in ["cam_01", "cam_02", "cam_03"] {
        let video = format!("videos/{cam}.mkv");
        std::fs::copy(rec.join(&video), p2s.join(&video)).unwrap();
    }
}

#[test]
fn every_command_of_the_readme_runs_as_written() {
    let (commands, manifest) = examples();
    assert!(commands.len() >= 6 && !manifest.is_empty(), "the README's examples were found: {commands:?}");
    let d = tempfile::tempdir().unwrap();
    recording(d.path());
    std::fs::write(d.path().join("takes.toml"), manifest).unwrap();
    for line in &commands {
        let args: Vec<&str> = line.split_whitespace().skip(1).collect();
        let o = common::bin().args(&args).current_dir(d.path()).output().unwrap();
        assert!(o.status.success(), "`{line}` failed: {}", common::stderr(&o));
    }
    // What the examples say they make.
    for made in [
        "run/poses.json",
        "run/overlays",
        "plots/error_per_joint.png",
        "recording-masks",
        "pose/detector.json",
        "recording-run/joints.trc",
        "p2s-run/joints.c3d",
        "p2s-run/calibration.refined.toml",
        "recording-run/pose/detector.json",
        "runs/walk/poses.json",
    ] {
        assert!(d.path().join(made).exists(), "{made} was not made");
    }
}
