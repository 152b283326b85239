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
    assert_clean_failure(&o, &["calibration.toml", "a FIFO, a socket or a device, not a regular file"]);
    assert!(!out.exists(), "nothing is made");
    std::fs::remove_file(&calib).unwrap();
    // A link to a regular file is followed: a user's own links keep working.
    symlink(&kept, &calib).unwrap();
    let o =
        run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--particles", "4", "--frames", "0..1"]);
    assert!(o.status.success(), "{}", stderr(&o));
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
    let track = |out: &Path, extra: &[&str]| {
        let args =
            [
                &[
                    "track",
                    cap.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                    "--backend",
                    "cpu",
                    "--particles",
                    "4",
                    "--frames",
                    "0..1",
                ][..],
                extra,
            ]
            .concat();
        run(&args)
    };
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
