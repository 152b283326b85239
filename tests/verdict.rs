//! A run's verdict and `--min-iou`: poses.json says how well the model fits (good / poor /
//! failed), and a run under `--min-iou` writes its outputs and exits with status 3, so that a
//! script or a batch can tell it from a good one; a bad `--min-iou` is refused by the flags (2).

mod common;
use common::*;

#[test]
fn a_run_under_min_iou_writes_its_outputs_and_exits_3() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    // CI's 96x80 capture fits at 0.76 to 0.80 per camera: under 0.99.
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--min-iou", "0.99"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("under --min-iou 0.99") && stderr(&o).contains("verdict: "), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("poses.json")).unwrap()).unwrap();
    assert!(["good", "poor"].contains(&v["verdict"].as_str().unwrap()), "{}", v["verdict"]);
    assert!(vk_posetrack::take::is_complete(&out), "the outputs are written");
    // The same run, asked for less: success.
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--force", "--min-iou", "0.3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for bad in ["1.5", "-0.1", "NaN", "x"] {
        let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--force", "--min-iou", bad]);
        assert_eq!(o.status.code(), Some(2), "--min-iou {bad}: {}", stderr(&o));
    }
}

/// `batch --min-iou`: every take runs and the summary is written (with each take's verdict and
/// IoU), then the batch exits 3; a take skipped later (complete) is judged by its poses.json.
#[test]
fn a_batch_under_min_iou_exits_3_after_its_summary() {
    let d = tempfile::tempdir().unwrap();
    small_capture(d.path(), "cap");
    let manifest = d.path().join("takes.toml");
    std::fs::write(&manifest, "[[take]]\nname = \"a\"\ncapture = \"cap\"\n").unwrap();
    let out = d.path().join("runs");
    let batch =
        |min: &str| run(&["batch", manifest.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--min-iou", min]);
    let o = batch("0.99");
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 of 1 takes have a model IoU under --min-iou 0.99: a ("), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("batch.json")).unwrap()).unwrap();
    let take = &summary["takes"][0];
    let iou = take["iou"].as_f64().unwrap();
    assert!(iou > 0.5 && iou < 0.99 && ["good", "poor"].contains(&take["verdict"].as_str().unwrap()), "{take}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("| verdict | model IoU |"));
    // Run again: skipped, judged by what it wrote, and over 0.3.
    let o = batch("0.3");
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("batch.json")).unwrap()).unwrap();
    assert_eq!((summary["takes"][0]["status"].as_str(), summary["takes"][0]["iou"].as_f64()), (Some("skipped"), Some(iou)));
}
