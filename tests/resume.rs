//! A killed `track` leaves the old output set or none, never a mix, and `--resume` finishes it with
//! the poses of an uninterrupted run.

mod common;
use common::*;
use std::path::Path;
use std::time::{Duration, Instant};

const CHECKPOINT: &str = ".vk-posetrack.checkpoint";

/// Lines of the checkpoint (its header and the frames finished so far).
fn checkpoint_lines(run: &Path) -> usize {
    std::fs::read_to_string(run.join(CHECKPOINT)).map(|t| t.lines().count()).unwrap_or(0)
}

#[test]
fn a_killed_run_resumes_to_the_poses_of_an_uninterrupted_one() {
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("cap");
    let o = run(&["synth", "--out", cap.to_str().unwrap(), "--cameras", "3", "--width", "96", "--height", "80", "--frames", "0..8"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = cap.to_str().unwrap();
    let flags = ["--backend", "cpu", "--particles", "4", "--passes", "1", "--first-passes", "1"];
    let whole = d.path().join("whole");
    let o = run(&[&["track", c, "--out", whole.to_str().unwrap()][..], &flags].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!whole.join(CHECKPOINT).exists(), "a finished run leaves no checkpoint");

    // The same run killed once three frames are done.
    let cut = d.path().join("cut");
    let mut child = bin().args([&["track", c, "--out", cut.to_str().unwrap()][..], &flags].concat()).spawn().unwrap();
    let t0 = Instant::now();
    while checkpoint_lines(&cut) < 4 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint appeared");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!cut.join("poses.json").exists(), "no output set from a killed run");
    let done = checkpoint_lines(&cut) - 1;
    assert!((3..8).contains(&done), "{done} frames in the checkpoint");

    // Without --resume the interrupted run is neither overwritten nor mixed with a new one.
    let o = run(&[&["track", c, "--out", cut.to_str().unwrap()][..], &flags].concat());
    assert_clean_failure(&o, &["interrupted run", "--resume", "--force"]);
    // With other settings it cannot be resumed.
    let o = run(&[&["track", c, "--out", cut.to_str().unwrap(), "--resume", "--seed", "9"][..], &flags].concat());
    assert_clean_failure(&o, &[CHECKPOINT, "other settings"]);
    let o = run(&[&["track", c, "--out", cut.to_str().unwrap(), "--resume"][..], &flags].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("resuming after frame {done} of 8")), "{}", stderr(&o));
    // The poses and every export, to the byte.
    assert_eq!(run_outputs(&cut), run_outputs(&whole), "resumed after {done} frames");
    assert!(!cut.join(CHECKPOINT).exists());
    // Nothing to resume in a finished run.
    let o = run(&[&["track", c, "--out", cut.to_str().unwrap(), "--resume"][..], &flags].concat());
    assert_clean_failure(&o, &["no interrupted run"]);
}
