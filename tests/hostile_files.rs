//! Files a hostile user plants (issue 38): links where outputs go, FIFOs and devices where inputs
//! are read. Nothing outside the folders is written, nothing hangs, every refusal names the file.
#![cfg(unix)]

mod common;
use common::*;
use std::os::unix::fs::symlink;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs the binary, killed after `limit`: a hang fails the test instead of stalling it.
fn run_within(args: &[&str], limit: Duration) -> Output {
    let mut child = bin().args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("{args:?} still ran after {limit:?}: it hangs");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// `track CAP --out OUT` of one frame on the CPU, with `extra` flags.
fn track_one_frame(cap: &Path, out: &Path, extra: &[&str]) -> Output {
    run(&[&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--frames", "0..1"][..], extra].concat())
}

fn mkfifo(p: &Path) {
    assert!(Command::new("mkfifo").arg(p).status().unwrap().success(), "mkfifo {}", p.display());
}

#[test]
fn fifos_and_devices_are_refused_by_name_without_hanging() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let limit = Duration::from_secs(120);
    // The calibration a FIFO, then a link to /dev/zero (read until memory runs out before).
    let calib = cap.join("calibration.toml");
    let kept = d.path().join("calibration.kept");
    std::fs::rename(&calib, &kept).unwrap();
    mkfifo(&calib);
    let o = run_within(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"], limit);
    assert_clean_failure(&o, &["calibration.toml", "a FIFO, a socket or a device, not a regular file"]);
    std::fs::remove_file(&calib).unwrap();
    symlink("/dev/zero", &calib).unwrap();
    let o = run_within(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"], limit);
    assert_clean_failure(&o, &["calibration.toml", "a link to /dev/zero", "links out of the folder are not followed"]);
    assert!(!out.exists(), "nothing is made");
    std::fs::remove_file(&calib).unwrap();
    // A link to a regular file inside the capture is followed: a user's own links keep working.
    let inside = cap.join(".calibration.real");
    std::fs::rename(&kept, &inside).unwrap();
    symlink(".calibration.real", &calib).unwrap();
    let o = track_one_frame(&cap, &out, &["--particles", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A FIFO as the capture's body file: an error naming it, not a body left out.
    let body = cap.join("body.toml");
    let aside = d.path().join("body.kept");
    let had = body.exists();
    if had {
        std::fs::rename(&body, &aside).unwrap();
    }
    mkfifo(&body);
    let o = run_within(&["track", cap.to_str().unwrap(), "--out", d.path().join("run-body").to_str().unwrap(), "--backend", "cpu"], limit);
    assert_clean_failure(&o, &["body.toml", "not a regular file"]);
    std::fs::remove_file(&body).unwrap();
    if had {
        std::fs::rename(&aside, &body).unwrap();
    }
    // The ground truth and a BVH as FIFOs.
    let gt = cap.join("ground_truth.json");
    std::fs::remove_file(&gt).unwrap();
    mkfifo(&gt);
    let o = run_within(&["eval", out.to_str().unwrap(), "--capture", cap.to_str().unwrap()], limit);
    assert_clean_failure(&o, &["ground_truth.json", "not a regular file"]);
    let bvh = d.path().join("motion.bvh");
    mkfifo(&bvh);
    let o = run_within(&["synth", "--motion", bvh.to_str().unwrap(), "--out", d.path().join("cap2").to_str().unwrap()], limit);
    assert_clean_failure(&o, &["motion.bvh", "not a regular file"]);
}

#[test]
fn links_planted_in_an_output_folder_are_never_written_through() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let victim = d.path().join("victim");
    std::fs::create_dir(&victim).unwrap();
    std::fs::write(victim.join("precious.txt"), "the user's").unwrap();
    let secret = d.path().join("secret.txt");
    std::fs::write(&secret, "keep me").unwrap();
    let track = |out: &Path, extra: &[&str]| track_one_frame(&cap, out, &[&["--particles", "4"][..], extra].concat());
    // The output folder itself a link: refused.
    let linked = d.path().join("linked-run");
    symlink(&victim, &linked).unwrap();
    assert_clean_failure(&track(&linked, &[]), &["linked-run", "symbolic link"]);
    // A staging folder planted as a link to the victim, marked complete: the victim is not
    // emptied into the run.
    let out = d.path().join("run");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(victim.join(".complete"), "").unwrap();
    symlink(&victim, out.join(".vk-posetrack.staging")).unwrap();
    let o = track(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(victim.join("precious.txt")).unwrap(), "the user's");
    assert!(!out.join("precious.txt").exists());
    // An export planted as a link to another file: replaced by the file itself, the target kept.
    std::fs::remove_file(out.join("motion.bvh")).unwrap();
    symlink(&secret, out.join("motion.bvh")).unwrap();
    let o = track(&out, &["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&secret).unwrap(), "keep me");
    let m = std::fs::symlink_metadata(out.join("motion.bvh")).unwrap();
    assert!(m.is_file(), "motion.bvh is a file again, not the link");
    let o = run(&["export", out.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&secret).unwrap(), "keep me");
}

/// Numbers that are not numbers, or not in their physical range, from flags and files: each
/// refused by name before any work (they gave nulls in poses.json with exit 0 before).
#[test]
fn numbers_out_of_their_range_are_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let track = |extra: &[&str]| track_one_frame(&cap, &out, extra);
    for (flag, value) in [
        ("--c2=-1", ""),
        ("--c1", "1e39"),
        ("--c1", "inf"),
        ("--w-scale", "inf"),
        ("--x-first", "nan"),
        ("--x-first=-1e30", ""),
        ("--x-later", "nan"),
        ("--fps", "1e-320"),
        ("--fps", "1e308"),
    ] {
        let o = if value.is_empty() { track(&[flag]) } else { track(&[flag, value]) };
        assert_clean_failure(&o, &[flag.split('=').next().unwrap()]);
        assert!(!out.exists(), "{flag} {value}: nothing is made");
    }
    // The ground truth's frame rate and a joint of 1e30.
    let gt = cap.join("ground_truth.json");
    let text = std::fs::read_to_string(&gt).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["fps"] = serde_json::json!(0.0);
    std::fs::write(&gt, v.to_string()).unwrap();
    let o = run(&["export", cap.to_str().unwrap(), "--truth", "--out", d.path().join("t").to_str().unwrap()]);
    assert_clean_failure(&o, &["ground_truth.json", "fps 0"]);
    v["fps"] = serde_json::json!(25.0);
    v["frames"][0]["joints"][3][1] = serde_json::json!(1e30);
    std::fs::write(&gt, v.to_string()).unwrap();
    let o = run(&["export", cap.to_str().unwrap(), "--truth", "--out", d.path().join("t").to_str().unwrap()]);
    assert_clean_failure(&o, &["ground_truth.json", "frame 0", "not a finite number within 10 km"]);
    std::fs::write(&gt, &text).unwrap();
    // A calibration's focal length that is 0 in f32, and a distortion no lens has.
    let calib = cap.join("calibration.toml");
    let good = std::fs::read_to_string(&calib).unwrap();
    let cams = vk_posetrack::camera::calibration::load(&calib).unwrap();
    for (edit, says) in [((0, 0, 1e-300), "fx 1e-300"), ((1, 1, 1e30), "fy 1e30")] {
        let mut c = cams.clone();
        c[0].matrix[edit.0][edit.1] = edit.2;
        vk_posetrack::camera::calibration::save(&calib, &c).unwrap();
        assert_clean_failure(&track(&[]), &["calibration.toml", says]);
    }
    let mut c = cams.clone();
    c[1].distortions[0] = -1000.0;
    vk_posetrack::camera::calibration::save(&calib, &c).unwrap();
    assert_clean_failure(&track(&[]), &["calibration.toml", "`distortions` value 1 is -1000"]);
    std::fs::write(&calib, good).unwrap();
    // A run's poses.json with a body of 1e38 m thighs, reordered joints or a frame twice.
    let o = track(&["--particles", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let poses = out.join("poses.json");
    let good: serde_json::Value = serde_json::from_slice(&std::fs::read(&poses).unwrap()).unwrap();
    let mut bad = good.clone();
    bad["body"]["thigh"] = serde_json::json!(1e38);
    let mut swapped = good.clone();
    swapped["joint_names"].as_array_mut().unwrap().swap(1, 2);
    let mut twice = good.clone();
    let f0 = twice["frames"][0].clone();
    twice["frames"].as_array_mut().unwrap().push(f0);
    for (v, says) in [(bad, "body: `thigh` 9.99999968028569"), (swapped, "joint_names must be the tracker's"), (twice, "appears twice")] {
        std::fs::write(&poses, v.to_string()).unwrap();
        let o = run(&["export", out.to_str().unwrap(), "--force"]);
        assert_clean_failure(&o, &["poses.json", says]);
    }
}

/// `export` writes under the folder's lock, as one set: beside a running `track` (here, a live
/// process's lock) it is refused and the old set stays whole.
#[test]
fn export_takes_the_output_folders_lock() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let o = track_one_frame(&cap, &out, &["--particles", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(out.join("joints.trc")).unwrap();
    std::fs::write(out.join(vk_posetrack::outdir::LOCK), format!("{} ", std::process::id())).unwrap();
    let o = run(&["export", out.to_str().unwrap(), "--force", "--fps", "30"]);
    assert_clean_failure(&o, &["another run", "is writing here"]);
    assert_eq!(std::fs::read(out.join("joints.trc")).unwrap(), before);
    std::fs::remove_file(out.join(vk_posetrack::outdir::LOCK)).unwrap();
    let o = run(&["export", out.to_str().unwrap(), "--force", "--fps", "30"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(std::fs::read(out.join("joints.trc")).unwrap(), before, "written at 30 fps");
    assert!(!out.join(vk_posetrack::outdir::STAGING).exists() && !out.join(vk_posetrack::outdir::LOCK).exists());
}

/// What would count a view twice or drop a camera silently is refused by name.
#[test]
fn duplicates_and_a_camera_written_as_an_array_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let track = |extra: &[&str]| track_one_frame(&cap, &out, extra);
    assert_clean_failure(&track(&["--cameras", "cam_01,cam_02,cam_01"]), &["--cameras", "`cam_01` is named twice"]);
    assert_clean_failure(&track(&["--offsets", "cam_02=1,cam_02=-1"]), &["camera `cam_02` is given two offsets"]);
    let calib = cap.join("calibration.toml");
    let text = std::fs::read_to_string(&calib).unwrap();
    std::fs::write(&calib, text.replacen("[cam_01]", "[[cam_01]]", 1)).unwrap();
    assert_clean_failure(&track(&[]), &["calibration.toml", "[[cam_01]] is an array of tables"]);
    assert!(!out.exists(), "nothing is made");
}

/// synth at its documented maxima with images: refused before allocating, not aborted.
#[test]
fn synth_at_its_maxima_is_refused_before_it_allocates() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("big");
    let o = run_within(
        &[
            "synth",
            "--out",
            out.to_str().unwrap(),
            "--cameras",
            "64",
            "--width",
            "8192",
            "--height",
            "8192",
            "--images",
            "--frames",
            "0..1",
        ],
        Duration::from_secs(60),
    );
    assert_clean_failure(&o, &["--images", "48.0 GiB", "fewer cameras or pixels"]);
    assert!(!out.exists());
}

/// Masks that cover the whole picture (inverted, or all foreground) are named, not used silently.
#[test]
fn all_foreground_masks_are_named() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let dir = cap.join("silhouettes/cam_02");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let img = image::open(&p).unwrap().to_luma8();
        image::GrayImage::from_pixel(img.width(), img.height(), image::Luma([255])).save(&p).unwrap();
        n += 1;
    }
    let o = track_one_frame(&cap, &d.path().join("run"), &["--particles", "4"]);
    let e = stderr(&o);
    assert!(e.contains("camera `cam_02`: the silhouette covers 95 % or more of the picture in 1 of 1 frames"), "{n} masks: {e}");
}

#[test]
fn a_mask_that_changes_size_after_the_load_is_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let loaded = vk_posetrack::capture::Capture::load(&cap, None).unwrap();
    assert!(loaded.views(1).is_ok());
    // Frame 1's mask of cam_02 replaced by one of another size between the load and tracking.
    let mut files: Vec<_> = std::fs::read_dir(cap.join("silhouettes/cam_02")).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    image::GrayImage::from_pixel(40, 30, image::Luma([255])).save(&files[1]).unwrap();
    let e = loaded.views(1).unwrap_err().to_string();
    let name = files[1].file_name().unwrap().to_str().unwrap();
    assert!(e.contains(name) && e.contains("is 40x30, not the calibrated 96x80"), "{e}");
    assert!(loaded.views(0).is_ok(), "the other frame is untouched");
}

#[test]
fn links_out_of_a_capture_or_onto_a_checkpoint_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let other = small_capture(d.path(), "other");
    let out = d.path().join("run");
    // A mask that is a link to another capture's: refused by name, nothing made.
    let mask = |c: &Path| {
        let mut f: Vec<_> = std::fs::read_dir(c.join("silhouettes/cam_01")).unwrap().map(|e| e.unwrap().path()).collect();
        f.sort();
        f.remove(0)
    };
    let (mine, theirs) = (mask(&cap), mask(&other));
    let kept = d.path().join("mask.kept");
    std::fs::rename(&mine, &kept).unwrap();
    symlink(&theirs, &mine).unwrap();
    let o = track_one_frame(&cap, &out, &["--particles", "4"]);
    assert_clean_failure(&o, &[mine.file_name().unwrap().to_str().unwrap(), "outside", "links out of the folder are not followed"]);
    assert!(!out.exists(), "nothing is made");
    // A whole camera folder linked out: the same.
    std::fs::remove_file(&mine).unwrap();
    std::fs::rename(&kept, &mine).unwrap();
    let cam = cap.join("silhouettes/cam_02");
    std::fs::rename(&cam, d.path().join("cam_02.kept")).unwrap();
    symlink(other.join("silhouettes/cam_02"), &cam).unwrap();
    let o = track_one_frame(&cap, &out, &["--particles", "4"]);
    assert_clean_failure(&o, &["cam_02", "links out of the folder are not followed"]);
    // A link that stays inside the capture is followed.
    std::fs::remove_file(&cam).unwrap();
    std::fs::rename(d.path().join("cam_02.kept"), cap.join("silhouettes/.cam_02.real")).unwrap();
    symlink(".cam_02.real", &cam).unwrap();
    let o = track_one_frame(&cap, &out, &["--particles", "4"]);
    assert!(o.status.success(), "a link inside the capture: {}", stderr(&o));
    // A checkpoint that is a link: not read through on resume.
    let ck = out.join(vk_posetrack::checkpoint::FILE);
    let secret = d.path().join("secret.txt");
    std::fs::write(&secret, "not a checkpoint\n").unwrap();
    let _ = std::fs::remove_file(&ck);
    symlink(&secret, &ck).unwrap();
    let o = track_one_frame(&cap, &out, &["--particles", "4", "--resume"]);
    assert_clean_failure(&o, &[vk_posetrack::checkpoint::FILE, "a symbolic link where this program writes a file of its own"]);
    assert_eq!(std::fs::read_to_string(&secret).unwrap(), "not a checkpoint\n");
}
