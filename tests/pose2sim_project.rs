//! A Pose2Sim project folder as it is on disk: `calibration/Calib.qca.txt` (the demo's own
//! Qualisys file), `videos/`, `pose/<camera>_json/`. Its cameras must be those Pose2Sim's
//! conversion gives (the demo's `calibration.toml`), and a take must read the project without a
//! file copied, renamed or converted.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use vk_posetrack::camera::{calibration, qualisys, Camera};
use vk_posetrack::capture::{load_calibration, LoadOptions};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(p)
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{what}: {a:?} against {b:?}");
    }
}

fn same_camera(ours: &Camera, theirs: &Camera, px: f64) {
    assert_eq!((ours.name.as_str(), ours.width, ours.height), (theirs.name.as_str(), theirs.width, theirs.height));
    let m = |c: &Camera| c.matrix.concat();
    close(&m(ours), &m(theirs), px / 1000.0, &format!("{} matrix", ours.name));
    close(&ours.distortions, &theirs.distortions, 1e-9, &format!("{} distortions", ours.name));
    close(&ours.rotation, &theirs.rotation, 1e-6, &format!("{} rotation", ours.name));
    close(&ours.translation, &theirs.translation, 1e-6, &format!("{} translation", ours.name));
}

#[test]
fn the_demos_qualisys_file_gives_the_cameras_pose2sim_converts_it_to() {
    let ours = qualisys::load(&data("pose2sim_calibration/Calib.qca.txt")).unwrap();
    let theirs = calibration::load(&data("pose2sim_frames/calibration.toml")).unwrap();
    let names: Vec<&str> = ours.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["cam01", "cam02", "cam03", "cam04"]);
    // cam03 and cam04 film the calibration's 1088x1920 window as it is.
    same_camera(&ours[2], &theirs[2], 1e-6);
    same_camera(&ours[3], &theirs[3], 1e-6);
    // cam01 and cam02 were scaled to 1080 wide and letterboxed: fitted, to a tenth of a pixel
    // (the video's 7 black rows are whole, the even scale leaves 7.06).
    for c in 0..2 {
        let (fitted, scale) = ours[c].fitted(1080, 1920).unwrap();
        assert!((scale - 1080.0 / 1088.0).abs() < 1e-12);
        same_camera(&fitted, &theirs[c], 0.1);
    }
    // Turned a quarter, the frame is not the same picture scaled.
    assert!(ours[0].fitted(1920, 1080).is_none());
}

/// A project as Pose2Sim's demo has it, frames 0, 59 and 60 of each camera as a video.
fn project(dir: &Path) -> PathBuf {
    assert!(vk_posetrack::video::ffmpeg_available(), "this test needs ffmpeg (.ci/setup installs it)");
    let p = dir.join("Demo_SinglePerson");
    std::fs::create_dir_all(p.join("calibration")).unwrap();
    std::fs::create_dir_all(p.join("videos")).unwrap();
    std::fs::copy(data("pose2sim_calibration/Calib.qca.txt"), p.join("calibration/Calib.qca.txt")).unwrap();
    for cam in ["cam01", "cam02", "cam03", "cam04"] {
        let pattern = data("pose2sim_frames/images").join(cam).join("*.jpg");
        let o = Command::new("ffmpeg")
            .args(["-v", "error", "-y", "-framerate", "60", "-pattern_type", "glob", "-i"])
            .arg(pattern)
            .args(["-c:v", "ffv1"])
            .arg(p.join("videos").join(format!("{cam}.mkv")))
            .output()
            .unwrap();
        assert!(o.status.success(), "ffmpeg: {}", String::from_utf8_lossy(&o.stderr));
        // Pose2Sim's pose/<camera>_json/, numbered by the video's frames.
        let (from, to) = (data("pose2sim_frames/mediapipe").join(format!("{cam}_json")), p.join("pose").join(format!("{cam}_json")));
        std::fs::create_dir_all(&to).unwrap();
        for (i, n) in ["000000", "000059", "000060"].iter().enumerate() {
            std::fs::copy(from.join(format!("{cam}_{n}.json")), to.join(format!("{cam}_{i:06}.json"))).unwrap();
        }
    }
    p
}

fn listing(dir: &Path) -> Vec<(PathBuf, u64)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(listing(&p));
        } else {
            out.push((p.clone(), std::fs::metadata(&p).unwrap().len()));
        }
    }
    out.sort();
    out
}

#[test]
fn a_pose2sim_project_is_read_as_it_is() {
    let tmp = tempfile::tempdir().unwrap();
    let p = project(tmp.path());
    let (cams, lines) = load_calibration(&p, &LoadOptions::default()).unwrap();
    let sizes: Vec<(u32, u32)> = cams.iter().map(|c| (c.width, c.height)).collect();
    assert_eq!(sizes, [(1080, 1920), (1080, 1920), (1088, 1920), (1088, 1920)]);
    assert!(lines[0].contains("Calib.qca.txt") && lines.iter().filter(|l| l.contains("fitted to its 1080x1920")).count() == 2, "{lines:?}");
    assert_eq!(vk_posetrack::detect::project_keypoints(&p, &cams), Some(p.join("pose")));

    // segment reads the calibration, the videos and the project's keypoints, and adds nothing to it.
    let before = listing(&p);
    let out = tmp.path().join("masks");
    let o = run(&["segment", p.to_str().unwrap(), "--out", out.to_str().unwrap(), "--frames", "0..1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout).to_string() + &stderr(&o);
    assert!(said.contains("keypoints: the project's") && !said.contains("built-in detector"), "{said}");
    for cam in ["cam01", "cam02", "cam03", "cam04"] {
        let mask = image::open(out.join(cam).join("0.png")).unwrap();
        assert_eq!((mask.width(), mask.height()), if cam < "cam03" { (1080, 1920) } else { (1088, 1920) }, "{cam}");
    }
    assert_eq!(listing(&p), before, "the project was changed");

    // Two Pose2Sim calibrations: which one is meant is the user's to say.
    std::fs::write(p.join("calibration/Calib_board.toml"), "").unwrap();
    std::fs::write(p.join("calibration/Calib_scene.toml"), "").unwrap();
    let e = load_calibration(&p, &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("several calibrations (Calib_board.toml, Calib_scene.toml)"), "{e}");
}

#[test]
fn a_folder_without_any_calibration_names_every_kind_it_looked_for() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("videos")).unwrap();
    let o = run(&["track", tmp.path().to_str().unwrap(), "--out", tmp.path().join("run").to_str().unwrap()]);
    assert_clean_failure(&o, &["no calibration", "calibration.toml", "intri.yml", "Calib*.toml", ".qca.txt"]);
}
