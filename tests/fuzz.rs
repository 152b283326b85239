//! Fuzzing every parser of a file a user hands in (calibrations of every format, bodies, BVH,
//! masks, keypoint JSON, manifests, checkpoints, poses.json): valid files, mutated by proptest (bytes
//! flipped, cut, repeated, and hostile tokens spliced in: huge counts, NaN, 1e309, path
//! separators), must give `Ok` or an error that names the file: never a panic. An abort (a huge
//! allocation) or a hang fails the run too. CI runs `FUZZ_CASES` (default 3,000) cases per
//! parser; the long run is
//!
//!     PROPTEST_CASES=1000000 cargo test --release --test fuzz
//!
//! Any input that ever fails is kept by proptest in `tests/fuzz.proptest-regressions` and tried
//! first on every later run.

use proptest::prelude::*;
use std::path::Path;
use vk_posetrack::body::BodyDims;
use vk_posetrack::camera::{calibration, caliscope, easymocap, qualisys};
use vk_posetrack::checkpoint::Checkpoint;
use vk_posetrack::record::TrackResult;
use vk_posetrack::silhouette::Bitmask;
use vk_posetrack::synth::{bvh::Bvh, studio_rig};

/// Pieces of text that have broken parsers before: numbers past f32 or usize, separators, the
/// formats' own keywords.
const TOKENS: &[&str] = &[
    "1e309",
    "-1e309",
    "NaN",
    "nan",
    "inf",
    "-0",
    "1e38",
    "3.5e38",
    "18446744073709551616",
    "4294967296",
    "1e18",
    "-1",
    "0",
    "../",
    "/etc/",
    "\0",
    "\u{202e}",
    "{",
    "}",
    "[",
    "]",
    "\n",
    ",",
    ":",
    "\"",
    "=",
    "#",
    "  ",
    "JOINT x\n{\n",
    "End Site\n{\n",
    "}\n",
    "Frames: 1000000000\n",
    "Frame Time: 1e6\n",
    "CHANNELS 6 ",
    "OFFSET ",
    "MOTION\n",
    "!!opencv-matrix",
    "rows: 1000000",
    "data: [",
    "names:\n  - \"",
    "[[camera]]\n",
    "matrix = ",
    "\"frames\": [",
    "\"pose\": [",
    "\"fps\": ",
];

#[derive(Debug, Clone)]
enum Edit {
    /// Replace the byte at (position mod length) by this one.
    Flip(usize, u8),
    /// Insert a token at a position.
    Token(usize, usize),
    /// Delete a range (start, length).
    Cut(usize, usize),
    /// Repeat a range (start, length) in place.
    Repeat(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Edit::Flip(p, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(p, t)| Edit::Token(p, t)),
        (any::<usize>(), 1usize..64).prop_map(|(p, n)| Edit::Cut(p, n)),
        (any::<usize>(), 1usize..64).prop_map(|(p, n)| Edit::Repeat(p, n)),
    ]
}

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for e in edits {
        let at = |p: usize, v: &Vec<u8>| if v.is_empty() { 0 } else { p % (v.len() + 1) };
        match *e {
            Edit::Flip(p, b) if !v.is_empty() => {
                let i = p % v.len();
                v[i] = b;
            }
            Edit::Flip(..) => {}
            Edit::Token(p, t) => {
                let i = at(p, &v);
                v.splice(i..i, TOKENS[t].bytes());
            }
            Edit::Cut(p, n) => {
                let i = at(p, &v);
                let j = (i + n).min(v.len());
                v.drain(i..j);
            }
            Edit::Repeat(p, n) => {
                let i = at(p, &v);
                let j = (i + n).min(v.len());
                let piece = v[i..j].to_vec();
                // Repeating a few times grows a count or a nesting past what one copy does.
                for _ in 0..(n % 5 + 1) {
                    v.splice(j..j, piece.iter().copied());
                }
            }
        }
    }
    v
}

fn config() -> ProptestConfig {
    let cases = std::env::var("FUZZ_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(3000);
    // PROPTEST_CASES, when set, wins (the long run).
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(cases);
    ProptestConfig { cases, max_shrink_iters: 2000, ..ProptestConfig::default() }
}

/// An error must name the file it is about.
fn names_file<T>(r: vk_posetrack::Result<T>, file: &str) -> Result<(), TestCaseError> {
    if let Err(e) = r {
        let m = e.to_string();
        prop_assert!(m.contains(file), "the error does not name {file}: {m}");
    }
    Ok(())
}

fn bvh_seed() -> String {
    // The test run clip cut to three frames: parsing stays fast, every part of the format is in.
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/video/deepmimic_run.bvh")).unwrap();
    let (head, motion) = text.split_once("MOTION").unwrap();
    let rows: Vec<&str> = motion.lines().filter(|l| l.starts_with(|c: char| c.is_ascii_digit() || c == '-')).take(3).collect();
    format!("{head}MOTION\nFrames: 3\nFrame Time: 0.0333320\n{}\n", rows.join("\n"))
}

fn poses_seed() -> String {
    let frame = |i: u32| {
        serde_json::json!({
            "frame": format!("{i:06}"), "pose": vec![0.5f32; 32], "joints": vec![[0.1f32, 0.2, 1.0]; 21], "fitness": 3.2,
            "iterations": 700, "seconds": 0.1, "recovered": false, "views": 4, "carried": false
        })
    };
    let names = vk_posetrack::body::JOINT_NAMES;
    let dofs: Vec<&str> = vk_posetrack::body::skeleton::DOFS.iter().map(|d| d.name).collect();
    serde_json::to_string_pretty(&serde_json::json!({
        "capture": "cap", "commit": "x", "backend": "cpu", "pso": vk_posetrack::pso::PsoConfig::default(), "levels": 1,
        "joint_names": names, "dof_names": dofs, "frames": [frame(0), frame(1)], "fps": 25.0
    }))
    .unwrap()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn calibration_toml(edits in prop::collection::vec(edit(), 1..8)) {
        let seed = calibration::to_toml_string(&studio_rig(2, 96, 80));
        let text = String::from_utf8_lossy(&apply(seed.as_bytes(), &edits)).into_owned();
        names_file(calibration::parse(&text, Path::new("fuzz/calibration.toml")), "calibration.toml")?;
    }

    #[test]
    fn easymocap_yml(edits in prop::collection::vec(edit(), 1..8), which in 0..2usize) {
        let (intri, extri) = easymocap::to_yaml(&studio_rig(2, 96, 80));
        let mutated = |s: &str, k: usize| if k == which { String::from_utf8_lossy(&apply(s.as_bytes(), &edits)).into_owned() } else { s.to_string() };
        let (i, e) = (mutated(&intri, 0), mutated(&extri, 1));
        let r = easymocap::from_texts((&i, Path::new("fuzz/intri.yml")), (&e, Path::new("fuzz/extri.yml")), |_| Ok((96, 80)));
        names_file(r, ".yml")?;
    }

    #[test]
    fn bvh(edits in prop::collection::vec(edit(), 1..8)) {
        let text = String::from_utf8_lossy(&apply(bvh_seed().as_bytes(), &edits)).into_owned();
        names_file(Bvh::parse(&text, Path::new("fuzz/motion.bvh")), "motion.bvh")?;
    }

    #[test]
    fn mask_png(edits in prop::collection::vec(edit(), 1..6), kind in 0..3usize) {
        let mut m = Bitmask::new(24, 16);
        m.set_span(5, 3, 17);
        m.set(20, 10);
        let seed = match kind {
            0 => m.to_png_bytes(),
            1 => {
                let g16 = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(24, 16, |x, y| image::Luma([if m.get(x, y) { 128 } else { 0 }]));
                let mut b = Vec::new();
                image::DynamicImage::ImageLuma16(g16).write_to(&mut std::io::Cursor::new(&mut b), image::ImageFormat::Png).unwrap();
                b
            }
            _ => {
                let rgba = image::RgbaImage::from_fn(24, 16, |x, y| image::Rgba(if m.get(x, y) { [255, 255, 255, 255] } else { [0, 0, 0, 0] }));
                let mut b = Vec::new();
                rgba.write_to(&mut std::io::Cursor::new(&mut b), image::ImageFormat::Png).unwrap();
                b
            }
        };
        names_file(Bitmask::from_png_bytes(&apply(&seed, &edits), Path::new("fuzz/000000.png")), "000000.png")?;
    }

    #[test]
    fn poses_json(edits in prop::collection::vec(edit(), 1..8)) {
        let text = String::from_utf8_lossy(&apply(poses_seed().as_bytes(), &edits)).into_owned();
        names_file(TrackResult::parse(&text, Path::new("fuzz/poses.json")), "poses.json")?;
    }

    #[test]
    fn body_toml(edits in prop::collection::vec(edit(), 1..8)) {
        let text = String::from_utf8_lossy(&apply(BodyDims::default().to_toml_string().as_bytes(), &edits)).into_owned();
        names_file(BodyDims::from_toml_str(&text, Path::new("fuzz/body.toml")), "body.toml")?;
    }

    #[test]
    fn caliscope_camera_array(edits in prop::collection::vec(edit(), 1..8)) {
        let text = String::from_utf8_lossy(&apply(data("caliscope/camera_array.toml").as_bytes(), &edits)).into_owned();
        names_file(caliscope::parse(&text, Path::new("fuzz/camera_array.toml")), "camera_array.toml")?;
    }

    #[test]
    fn qualisys_qca(edits in prop::collection::vec(edit(), 1..8)) {
        let text = String::from_utf8_lossy(&apply(data("pose2sim_calibration/Calib.qca.txt").as_bytes(), &edits)).into_owned();
        names_file(qualisys::parse(&text, Path::new("fuzz/Calib.qca.txt")), "Calib.qca.txt")?;
    }

    // The parsers that read their files themselves: each case written to a folder of its own.
    #[test]
    fn keypoint_json(edits in prop::collection::vec(edit(), 1..8)) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("cam_01_000000000000_keypoints.json");
        std::fs::write(&p, apply(keypoints_seed().as_bytes(), &edits)).unwrap();
        names_file(vk_posetrack::keypoints::read::read_file(&p), "_keypoints.json")?;
    }

    #[test]
    fn manifest_toml(edits in prop::collection::vec(edit(), 1..8)) {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir(d.path().join("cap")).unwrap();
        let p = d.path().join("takes.toml");
        let seed = "[[take]]\nname = \"walk\"\ncapture = \"cap\"\nframes = \"0..3\"\nseed = 7\nfps = 25.0\nlab-frame = \"subject\"\n";
        std::fs::write(&p, apply(seed.as_bytes(), &edits)).unwrap();
        names_file(vk_posetrack::batch::load_manifest(&p, &Default::default()), "takes.toml")?;
    }

    #[test]
    fn checkpoint(edits in prop::collection::vec(edit(), 1..8)) {
        let d = tempfile::tempdir().unwrap();
        drop(Checkpoint::create(d.path(), "settings", &checkpoint_frames()).unwrap());
        let p = d.path().join(vk_posetrack::checkpoint::FILE);
        let bytes = apply(&std::fs::read(&p).unwrap(), &edits);
        std::fs::write(&p, bytes).unwrap();
        names_file(Checkpoint::load(d.path(), "settings", 10), vk_posetrack::checkpoint::FILE)?;
    }
}

/// A file of `tests/data`.
fn data(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(rel)).unwrap()
}

/// poses.json's seed frames with every DOF at 0.1 (within every bound, as a checkpoint's must be).
fn checkpoint_frames() -> Vec<vk_posetrack::record::FrameResult> {
    let mut f = TrackResult::parse(&poses_seed(), Path::new("poses.json")).unwrap().frames;
    f.iter_mut().for_each(|f| f.pose = [0.1; 32]);
    f
}

/// One person of BODY_25 in OpenPose's JSON.
fn keypoints_seed() -> String {
    let v: Vec<f64> = (0..25).flat_map(|i| [100.0 + i as f64, 200.0 + 3.0 * i as f64, 0.9]).collect();
    serde_json::json!({ "version": 1.3, "people": [{ "person_id": [-1], "pose_keypoints_2d": v }] }).to_string()
}

/// The seeds themselves are valid: a fuzz run that only ever saw broken files would test little.
#[test]
fn the_seeds_parse() {
    calibration::parse(&calibration::to_toml_string(&studio_rig(2, 96, 80)), Path::new("c.toml")).unwrap();
    let (i, e) = easymocap::to_yaml(&studio_rig(2, 96, 80));
    easymocap::from_texts((&i, Path::new("intri.yml")), (&e, Path::new("extri.yml")), |_| Ok((96, 80))).unwrap();
    assert_eq!(Bvh::parse(&bvh_seed(), Path::new("m.bvh")).unwrap().frames.len(), 3);
    TrackResult::parse(&poses_seed(), Path::new("poses.json")).unwrap();
    BodyDims::from_toml_str(&BodyDims::default().to_toml_string(), Path::new("b.toml")).unwrap();
    assert_eq!(caliscope::parse(&data("caliscope/camera_array.toml"), Path::new("a.toml")).unwrap().len(), 4);
    assert!(!qualisys::parse(&data("pose2sim_calibration/Calib.qca.txt"), Path::new("c.qca.txt")).unwrap().is_empty());
    let d = tempfile::tempdir().unwrap();
    let k = d.path().join("k.json");
    std::fs::write(&k, keypoints_seed()).unwrap();
    assert!(vk_posetrack::keypoints::read::read_file(&k).unwrap().1.is_some());
    std::fs::create_dir(d.path().join("cap")).unwrap();
    std::fs::write(
        d.path().join("takes.toml"),
        "[[take]]\nname = \"walk\"\ncapture = \"cap\"\nframes = \"0..3\"\nseed = 7\nfps = 25.0\nlab-frame = \"subject\"\n",
    )
    .unwrap();
    assert_eq!(vk_posetrack::batch::load_manifest(&d.path().join("takes.toml"), &Default::default()).unwrap().len(), 1);
    drop(Checkpoint::create(d.path(), "settings", &checkpoint_frames()).unwrap());
    assert_eq!(Checkpoint::load(d.path(), "settings", 10).unwrap().len(), 2);
    let mut m = Bitmask::new(24, 16);
    m.set(3, 4);
    assert_eq!(Bitmask::from_png_bytes(&m.to_png_bytes(), Path::new("m.png")).unwrap().count(), 1);
}
