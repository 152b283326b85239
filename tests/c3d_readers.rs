//! `joints.c3d` as the field's own readers see it: ezc3d (the reference library, behind OpenSim's
//! C3D reader) and the `c3d` package, run by `tests/c3d/read.py`. Labels, rate, units, frame
//! count and every sample against `joints.csv` (the same joints in the tracker's Z-up frame), for
//! our joints and for Pose2Sim's HALPE_26 set.
//!
//! The readers are Python packages: the test runs them with `$VK_POSETRACK_C3D_PYTHON` (a Python
//! with `ezc3d` and `c3d`; `.ci/run` makes one), else `python3` where it has them. Where neither
//! does, it says so and passes, unless `VK_POSETRACK_REQUIRE_READERS=1` (set by `.ci/run`), when
//! it fails: CI always reads the file with them.

mod common;
use common::*;
use std::path::Path;
use std::process::Command;

fn python() -> Option<String> {
    reader_python("VK_POSETRACK_C3D_PYTHON", "ezc3d, c3d", "pip install ezc3d==1.7.2 c3d==0.6.0")
}

/// What both readers saw, as `read.py` prints it.
fn read(py: &str, c3d: &Path) -> serde_json::Value {
    let o = Command::new(py).arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c3d/read.py")).arg(c3d).output().unwrap();
    assert!(o.status.success(), "{} refused by a reader: {}", c3d.display(), String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// joints.csv's rows: per frame, per joint, x y z (Z up).
fn csv_joints(path: &Path) -> (Vec<String>, Vec<Vec<[f64; 3]>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let names = head[2..].chunks(3).map(|c| c[0].trim_end_matches("_x").to_string()).collect();
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').skip(2).map(|x| x.parse().unwrap()).collect();
            v.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
        })
        .collect();
    (names, rows)
}

#[test]
fn ezc3d_and_the_c3d_package_read_our_c3d_as_joints_csv_says() {
    let Some(py) = python() else { return };
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture_with(d.path(), "cap", "0..32", &[]);
    for (set, hip) in [("native", "root"), ("halpe26", "Hip")] {
        let out = d.path().join(set);
        let o = run(&["export", cap.to_str().unwrap(), "--truth", "--out", out.to_str().unwrap(), "--fps", "30", "--markers", set]);
        assert!(o.status.success(), "{}", stderr(&o));
        let (names, rows) = csv_joints(&out.join("joints.csv"));
        let seen = read(&py, &out.join("joints.c3d"));
        // The c3d package notes every file without analog channels; nothing else may be said.
        let warnings: Vec<&str> = seen["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap()).collect();
        assert!(warnings.iter().all(|w| *w == "No analog data found in file."), "{set}: {warnings:?}");
        for reader in ["ezc3d", "c3d"] {
            let r = &seen[reader];
            let labels: Vec<&str> = r["labels"].as_array().unwrap().iter().map(|l| l.as_str().unwrap()).collect();
            assert_eq!(labels[0], hip, "{reader} {set}");
            if set == "native" {
                assert_eq!(labels, names, "{reader}: our joints, in joints.csv's order");
            }
            assert_eq!((r["rate"].as_f64(), r["units"].as_str()), (Some(30.0), Some("m")), "{reader} {set}");
            assert_eq!((r["frames"].as_u64(), r["header_frames"].as_u64()), (Some(32), Some(32)), "{reader} {set}");
            if set != "native" {
                continue;
            }
            // Y up: C3D (x, y, z) is the world's (y, z, x). joints.csv has 6 decimals.
            for (f, row) in rows.iter().enumerate() {
                for (m, j) in row.iter().enumerate() {
                    let p = &r["points"][f][m];
                    for (a, want) in [j[1], j[2], j[0]].into_iter().enumerate() {
                        let got = p[a].as_f64().unwrap();
                        assert!((got - want).abs() <= 1e-6, "{reader}: frame {f} {} axis {a}: {got} vs {want}", names[m]);
                    }
                }
            }
        }
    }
}
