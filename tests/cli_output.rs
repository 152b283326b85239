//! What the program says, for people and for scripts: plain progress lines where stderr is not a
//! terminal (as here), `--quiet`, `--json`, shell completions and manual pages.

mod common;
use common::*;

#[test]
fn progress_lines_quiet_and_a_json_summary() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Not a terminal: plain lines, the first frame's and the last's at least.
    let e = stderr(&o);
    assert!(e.contains("track: frame 1 of ") && e.contains("(100 %)"), "{e}");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--force", "--quiet", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).lines().all(|l| l.starts_with("warning")), "--quiet said: {}", stderr(&o));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is one JSON document");
    let poses: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("poses.json")).unwrap()).unwrap();
    assert_eq!(s["frames"].as_u64(), Some(poses["frames"].as_array().unwrap().len() as u64));
    assert_eq!(s["verdict"], poses["verdict"]);
    assert_eq!(s["cameras"].as_array().unwrap().len(), poses["view_fit"].as_array().unwrap().len());
    assert!(s["model_iou"].as_f64().unwrap() > 0.5, "{s}");
    let outputs: Vec<&str> = s["outputs"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert!(outputs.contains(&"poses.json") && outputs.contains(&"joints.c3d"), "{outputs:?}");
    assert!(outputs.iter().all(|f| out.join(f).is_file()));
}

#[test]
fn completions_and_manual_pages() {
    for shell in ["bash", "zsh", "fish"] {
        let o = run(&["completions", shell]);
        assert!(o.status.success(), "{shell}: {}", stderr(&o));
        let script = String::from_utf8_lossy(&o.stdout);
        assert!(script.contains("vk-posetrack") && script.contains("refine-cameras"), "{shell}");
    }
    assert!(!run(&["completions", "tcsh"]).status.success());
    let o = run(&["man"]);
    let page = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && page.contains(".TH vk-posetrack 1"), "{page}");
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("man1");
    let o = run(&["man", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let track = std::fs::read_to_string(dir.join("vk-posetrack-track.1")).unwrap();
    assert!(track.contains("min\\-iou") && track.contains("Exit with status 3"), "{track}");
    // Pages that exist are not replaced without --force.
    assert_clean_failure(&run(&["man", "--out", dir.to_str().unwrap()]), &["vk-posetrack.1: already exists", "--force"]);
    assert!(run(&["man", "--out", dir.to_str().unwrap(), "--force"]).status.success());
}
