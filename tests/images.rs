//! Captures made of camera images and background plates instead of masks, through the real binary:
//! segmentation, tracking from the images, overlays on the images, and eval's plots.

mod common;
use common::*;
use std::path::Path;

fn eval_mean(run_dir: &Path, cap: &Path) -> f64 {
    let o = run(&["eval", run_dir.to_str().unwrap(), "--capture", cap.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["mean_cm"].as_f64().unwrap()
}

/// The bar: a capture tracked from its images alone is within 1.5 times the error of the
/// same capture tracked from its masks.
#[test]
fn images_only_tracking_is_within_one_and_a_half_times_the_masks_error() {
    let d = tempfile::tempdir().unwrap();
    let cap = d.path().join("cap");
    let c = cap.to_str().unwrap();
    let o = run(&["synth", "--out", c, "--cameras", "6", "--width", "240", "--height", "192", "--frames", "0..3", "--images"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(cap.join("images/cam_01/000002.jpg").is_file() && cap.join("background/cam_06/plate_2.jpg").is_file());

    let (masks_run, images_run) = (d.path().join("run-masks"), d.path().join("run-images"));
    let o = run(&["track", c, "--out", masks_run.to_str().unwrap(), "--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["track", c, "--out", images_run.to_str().unwrap(), "--backend", "cpu", "--silhouettes", "images", "--overlays"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (masks, images) = (eval_mean(&masks_run, &cap), eval_mean(&images_run, &cap));
    // Measured 3.69 cm from the masks and 3.73 cm from the images (2026-12-15).
    assert!(images <= 1.5 * masks, "images {images} cm, masks {masks} cm");

    // eval --masks against the capture's masks scores the run tracked from them as `track` did
    // (the same frames, renderer and masks), and the images' run against them too.
    let mask_scores = |run_dir: &Path| {
        let o = run(&["eval", run_dir.to_str().unwrap(), "--capture", c, "--masks", "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v[0]["score"]["cameras"].as_array().unwrap().iter().map(|c| c["mean"].as_f64().unwrap()).collect::<Vec<f64>>()
    };
    let poses: serde_json::Value = serde_json::from_slice(&std::fs::read(masks_run.join("poses.json")).unwrap()).unwrap();
    let tracked: Vec<f64> = poses["view_fit"].as_array().unwrap().iter().map(|c| c["iou"].as_f64().unwrap()).collect();
    assert_eq!(mask_scores(&masks_run), tracked);
    assert!(mask_scores(&images_run).iter().all(|&x| x > 0.6), "{:?}", mask_scores(&images_run));
    // Masks without one of the calibration's cameras are refused, naming the folder.
    let partial = d.path().join("partial");
    std::fs::create_dir_all(partial.join("cam_01")).unwrap();
    for f in std::fs::read_dir(cap.join("silhouettes/cam_01")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, partial.join("cam_01").join(f.file_name().unwrap())).unwrap();
    }
    let o = run(&["eval", masks_run.to_str().unwrap(), "--capture", c, "--masks", partial.to_str().unwrap()]);
    assert_clean_failure(&o, &["cam_02", "missing"]);

    // The overlays are drawn on the camera images: away from the subject, the overlay's pixel is
    // the image's.
    let overlay = image::open(images_run.join("overlays/cam_01/000000.png")).unwrap().to_rgb8();
    let picture = image::open(cap.join("images/cam_01/000000.jpg")).unwrap().to_rgb8();
    assert_eq!(overlay.dimensions(), (240, 192));
    assert_eq!(overlay.get_pixel(3, 3), picture.get_pixel(3, 3));
    assert_ne!(overlay.get_pixel(3, 3).0, [0, 0, 0]);

    // eval --plots draws both figures.
    let plots = d.path().join("plots");
    let o = run(&["eval", images_run.to_str().unwrap(), "--capture", c, "--plots", plots.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["error_per_joint.png", "error_per_frame.png"] {
        let img = image::open(plots.join(f)).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (900, 560), "{f}");
        // Not a blank canvas: the bars and lines are blue.
        assert!(img.pixels().filter(|p| p.0 == [50, 100, 180]).count() > 500, "{f}");
    }
    let o = run(&["eval", images_run.to_str().unwrap(), "--capture", c, "--plots", plots.to_str().unwrap()]);
    assert_clean_failure(&o, &["error_per_joint.png", "already exists", "--force"]);
}

/// `segment` writes masks that a later run reads; it replaces only masks it wrote itself.
#[test]
fn segment_writes_masks_and_never_replaces_the_users() {
    let d = tempfile::tempdir().unwrap();
    let cap = image_capture(d.path(), "cap");
    let c = cap.to_str().unwrap();
    // The capture's own silhouettes/ came from synth, not from segment: refused, and left as it was.
    let before = std::fs::read(cap.join("silhouettes/cam_01/000000.png")).unwrap();
    let o = run(&["segment", c]);
    assert_clean_failure(&o, &["silhouettes", "was not written by `segment`"]);
    assert_eq!(std::fs::read(cap.join("silhouettes/cam_01/000000.png")).unwrap(), before);

    let out = d.path().join("masks");
    let o = run(&["segment", c, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("IoU with"), "the agreement with the capture's masks is reported");
    let mask = image::open(out.join("cam_02/000001.png")).unwrap().to_luma8();
    assert_eq!(mask.dimensions(), (240, 192));
    // The segmented mask agrees with the rendered one (itself roughened by a pixel of boundary
    // noise): IoU over 0.8 (measured 0.86 to 0.92 on this capture's views).
    let truth = image::open(cap.join("silhouettes/cam_02/000001.png")).unwrap().to_luma8();
    let (mut both, mut either) = (0, 0);
    for (a, b) in mask.pixels().zip(truth.pixels()) {
        both += (a.0[0] > 0 && b.0[0] > 0) as u32;
        either += (a.0[0] > 0 || b.0[0] > 0) as u32;
    }
    assert!(both as f64 > 0.8 * either as f64, "IoU {both}/{either}");
    let o = run(&["segment", c, "--out", out.to_str().unwrap()]);
    assert_clean_failure(&o, &["masks", "already exists", "--force"]);
    let o = run(&["segment", c, "--out", out.to_str().unwrap(), "--force", "--seg-threshold", "40"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(out.join(".vk-posetrack-segment")).unwrap().contains("threshold = 40"));
}
