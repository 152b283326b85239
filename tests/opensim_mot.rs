//! `opensim.mot` in OpenSim itself (`tests/opensim/mot.py`): Pose2Sim's model
//! (`tests/data/opensim/`) reads the file with its own Storage, knows every column, and, posed
//! frame by frame from it, has its bones where `joints.csv` has ours, on every clip of
//! `tests/data/motions` (walking, jumping, rolling, spinning).
//!
//! OpenSim is a Python package (PyPI `opensim`): the test runs it with
//! `$VK_POSETRACK_OPENSIM_PYTHON`, else `python3` where it has it. Where neither does, it says so
//! and passes, unless `VK_POSETRACK_REQUIRE_READERS=1` (set by `.ci/run`), when it fails.

mod common;
use common::*;
use std::path::Path;
use std::process::Command;

fn python() -> Option<String> {
    reader_python("VK_POSETRACK_OPENSIM_PYTHON", "opensim", "pip install opensim==4.6")
}

#[test]
fn opensim_plays_our_mot_on_pose2sims_model_with_our_bones() {
    let Some(py) = python() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = tempfile::tempdir().unwrap();
    for clip in ["walk", "jump", "roll", "spin"] {
        let motion = root.join(format!("tests/data/motions/deepmimic_{clip}.bvh"));
        let cap = small_capture_with(d.path(), clip, "0..20", &["--motion", motion.to_str().unwrap()]);
        let out = d.path().join(format!("{clip}-out"));
        let o = run(&["export", cap.to_str().unwrap(), "--truth", "--out", out.to_str().unwrap(), "--filter", "none"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let o = Command::new(&py)
            .arg(root.join("tests/opensim/mot.py"))
            .arg(root.join("tests/data/opensim/Model_Pose2Sim_simple.osim"))
            .arg(out.join("opensim.mot"))
            .arg(out.join("joints.csv"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{clip}: OpenSim refused opensim.mot: {}", String::from_utf8_lossy(&o.stderr));
        let seen: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        eprintln!("{clip}: {seen}");
        assert_eq!(seen["unknown"].as_array().map(Vec::len), Some(0), "{clip}: columns the model lacks: {seen}");
        assert_eq!((seen["frames"].as_u64(), seen["storage_rows"].as_u64()), (Some(20), Some(20)), "{clip}");
        // The model's bones are off ours by its anatomy alone, a fixed angle per bone where the
        // mapping is exact: 1° for the thighs, 3° for the upper arms and the trunk (measured:
        // 2.96° and 3.25° in every frame of every clip); the shanks and forearms also by the
        // knee's and elbow's own axes (the carrying angle), which flexion turns (worst seen: 3.9°
        // and 10°, in the roll). A sign or an axis wrong is tens of degrees.
        for (bone, mean, worst) in
            [("thigh", 2.0, 3.0), ("shank", 4.0, 6.0), ("upper_arm", 4.0, 4.0), ("forearm", 10.0, 14.0), ("trunk", 4.0, 4.0)]
        {
            for side in ["_r", "_l", ""] {
                let Some(a) = seen["bones"].get(format!("{bone}{side}")) else { continue };
                let (m, w) = (a["mean"].as_f64().unwrap(), a["worst"].as_f64().unwrap());
                assert!(m < mean && w < worst, "{clip}: {bone}{side} {m}° on average, {w}° at worst: {seen}");
            }
        }
        // The pelvis's translation puts the model's hip centres on ours (the model is unscaled).
        assert!(seen["hip_gap_m"]["worst"].as_f64().unwrap() < 0.015, "{clip}: {seen}");
    }
}
