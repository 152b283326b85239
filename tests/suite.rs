//! The accuracy suite in its small form, through the real binary: four clips of real motion (walk,
//! jump, spin, roll; tests/data/motions), each clip's hardest 4 frames at 6 views of 240x192, the
//! default settings on the CPU backend. The bounds hold the tracker to what it measured, with room
//! for noise; a tracker that loses a clip fails.

mod common;
use common::*;

#[test]
fn small_suite_within_bounds_at_the_defaults() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("suite");
    let motions = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/motions");
    let o = run(&["eval-suite", motions, "--form", "small", "--backend", "cpu", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("| **suite mean** | 4 clips |"), "{table}");
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("suite.json")).unwrap()).unwrap();
    let clips = s["clips"].as_array().unwrap();
    assert_eq!(clips.len(), 4);
    for c in clips {
        let name = c["clip"].as_str().unwrap();
        assert_eq!(c["frames"], 4, "{name}");
        assert!(out.join(format!("{name}.poses.json")).is_file());
        // The true pose scored on its own silhouettes: 6 views, each an IoU near 0.9 (the
        // silhouettes are one level finer than the model, with boundary noise). A score of
        // another frame's silhouettes, or of a pose other than the truth, falls far below.
        let truth = c["truth_fitness"].as_array().unwrap();
        assert_eq!(truth.len(), 4, "{name}");
        assert!(truth.iter().all(|t| (0.8 * 6.0..=6.0).contains(&t.as_f64().unwrap())), "{name}: {truth:?}");
        // The count is of the frames where the truth outscores the tracked pose, and frame 0,
        // searched around its true pose (particle 0 exactly there), never counts: the tracked
        // pose's fitness there is at least the truth's, scored the same way.
        let poses: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join(format!("{name}.poses.json"))).unwrap()).unwrap();
        let tracked: Vec<f64> = poses["frames"].as_array().unwrap().iter().map(|f| f["fitness"].as_f64().unwrap()).collect();
        let better = truth.iter().zip(&tracked).filter(|(t, f)| t.as_f64().unwrap() > **f).count();
        assert_eq!(c["truth_fits_better"].as_u64().unwrap() as usize, better, "{name}");
        // The gap column: the mean over frames of the truth's fitness minus the tracked pose's.
        let gap = truth.iter().zip(&tracked).map(|(t, f)| t.as_f64().unwrap() - f).sum::<f64>() / 4.0;
        assert!((c["fitness_gap"].as_f64().unwrap() - gap).abs() < 1e-9, "{name}: gap {} against {gap}", c["fitness_gap"]);
        assert!(truth[0].as_f64().unwrap() <= tracked[0], "{name}: frame 0, truth {} tracked {}", truth[0], tracked[0]);
        let mean = c["mean_cm"].as_f64().unwrap();
        // Every clip followed: no frame lost, none worse than 6 cm, the clip's mean under 4 cm
        // (measured at most 1.74 cm, worst frame 3.3 cm, 2026-12-21; seed 2: 4.38 and 7.7 cm,
        // the spin, which the CI's seed 1 does not run). The spin was lost here
        // (12.7 cm) until the torso step moved the root too (`PsoConfig::torso_root`).
        assert_eq!(c["frames_lost"], 0, "{name}: {c}");
        assert!(c["worst_frame_cm"].as_f64().unwrap() < 6.0, "{name}: {c}");
        assert!(mean < 4.0, "{name}: {c}");
    }
    let mean = s["mean_cm"].as_f64().unwrap();
    // Measured 1.35 cm (seed 2: 2.09), 1.93 with the 11-step table and no carry, 4.60 with the
    // paper's torso step too (2026-12-21).
    assert!(mean < 2.5, "suite mean {mean} cm");
    // The suite does not overwrite its own earlier output without --force.
    let o = run(&["eval-suite", motions, "--form", "small", "--backend", "cpu", "--out", out.to_str().unwrap()]);
    assert_clean_failure(&o, &["already exists"]);
}

#[test]
fn suite_refuses_a_folder_without_clips() {
    let d = tempfile::tempdir().unwrap();
    let o = run(&["eval-suite", d.path().to_str().unwrap(), "--form", "small", "--backend", "cpu"]);
    assert_clean_failure(&o, &["no .bvh"]);
}
