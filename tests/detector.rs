//! The built-in person detector (`vk_posetrack::detect`) on frames of a real recording the
//! project ships (`tests/data/pose2sim_frames`, two frames of each of Pose2Sim's demo cameras):
//! the person chosen across views is the subject (not the bystander two cameras see), his
//! keypoints agree with MediaPipe's own pipeline, his mask covers him, a second run reuses the
//! folder, a box drawn around someone picks him, and a folder that is not the detector's is never
//! replaced.

mod common;
use std::path::{Path, PathBuf};
use vk_posetrack::camera::Camera;
use vk_posetrack::capture::{load_cameras, LoadOptions, Pictures, Source};
use vk_posetrack::detect::{detect_into, keypoints_for, DetectorChoice, Person, SeedBox};

/// The keypoints that are our joints, in MediaPipe-33 order: shoulders, elbows, wrists, hips,
/// knees, ankles (left, right).
const JOINTS: [usize; 12] = [11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28];

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pose2sim_frames")
}

fn keypoints(path: &Path) -> Option<Vec<[f32; 3]>> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let p = v["people"].as_array().unwrap().first()?;
    let k: Vec<f32> = p["pose_keypoints_2d"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect();
    Some(k.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// The median distance (pixels) of our joints, the sides of the arms and of the legs each taken
/// either way (a detector swaps a limb pair's sides, and the fitness scores a pair both ways).
fn median_miss(a: &[[f32; 3]], b: &[[f32; 3]]) -> f32 {
    let with = |arms: bool, legs: bool| {
        let mut d: Vec<f32> = JOINTS
            .iter()
            .map(|&j| {
                let swap = if j < 23 { arms } else { legs };
                let k = if !swap {
                    j
                } else if j % 2 == 1 {
                    j + 1
                } else {
                    j - 1
                };
                (a[j][0] - b[k][0]).hypot(a[j][1] - b[k][1])
            })
            .collect();
        d.sort_by(f32::total_cmp);
        d[d.len() / 2]
    };
    [with(false, false), with(true, false), with(false, true), with(true, true)].into_iter().fold(f32::INFINITY, f32::min)
}

fn cameras(dir: &Path) -> Vec<Camera> {
    load_cameras(dir, &LoadOptions::default()).unwrap()
}

#[test]
fn the_subject_is_found_in_every_camera_and_agrees_with_mediapipe() {
    let dir = fixture();
    let cams = cameras(&dir);
    let pictures = Pictures::of(&dir, &cams, Source::Auto).unwrap().expect("images");
    let out = tempfile::tempdir().unwrap();
    let pose = out.path().join("pose");
    let found = detect_into(&pictures, &cams, &pose, &Person::ranked(0), None).unwrap().expect("a person");
    assert!(found.made);
    assert_eq!(found.manifest.views, 4, "every camera agrees on the subject: {:?}", found.summary);
    let mut misses = Vec::new();
    for cam in &cams {
        for f in [0, 59, 60] {
            let name = format!("{}_json/{}_{f:06}.json", cam.name, cam.name);
            let ours = keypoints(&pose.join(&name)).unwrap_or_else(|| panic!("no person in {name}"));
            let theirs = keypoints(&dir.join("mediapipe").join(&name)).unwrap();
            let miss = median_miss(&ours, &theirs);
            misses.push((name.clone(), miss));
            // His mask, in the picture: MediaPipe's joints (inside his body) fall in it, and it
            // is a person's size, not the picture's.
            let mask = pose.join(format!("{}_mask/{}_{f:06}.png", cam.name, cam.name));
            let m = vk_posetrack::segment::mask::read(&mask, cam.width, cam.height).unwrap();
            let within =
                |p: [f32; 3]| p[0] >= 0.0 && p[1] >= 0.0 && m.get((p[0] as u32).min(cam.width - 1), (p[1] as u32).min(cam.height - 1));
            let inside = JOINTS.iter().filter(|&&j| within(theirs[j])).count();
            let share = m.count() as f64 / (cam.width as f64 * cam.height as f64);
            eprintln!("{name}: {inside} of 12 of MediaPipe's joints in the mask, {share:.3} of the picture");
            // Measured: 8 to 12 (his wrists and ankles lie on the mask's edge as he lunges), 0.03 to 0.06.
            assert!(inside >= 7 && (0.02..0.15).contains(&share), "{name}: {inside} of 12 joints in the mask, {share:.3} of the picture");
        }
    }
    eprintln!("median miss against MediaPipe (px): {misses:?}");
    // 1920-pixel-tall pictures, the person about 1,000 px tall. Measured: 4.6 to 13 px on each
    // camera's frame 0, up to 46 px where he lunges (frames 59 and 60: MediaPipe refines its
    // landmarks from heatmaps and smooths them over the whole video's frames; on the whole videos
    // the median per camera is 10 to 13 px).
    let mut all: Vec<f32> = misses.iter().map(|m| m.1).collect();
    all.sort_by(f32::total_cmp);
    assert!(all[all.len() / 2] < 25.0, "median {} px from MediaPipe's", all[all.len() / 2]);
    for (name, miss) in &misses {
        assert!(*miss < 60.0, "{name}: {miss} px from MediaPipe's");
    }

    // The same pictures and person: the folder is reused, not made again; also for fewer
    // frames, and not for another person.
    let again = detect_into(&pictures, &cams, &pose, &Person::ranked(0), None).unwrap().expect("a person");
    assert!(!again.made && again.manifest == found.manifest);
    assert!(!detect_into(&pictures, &cams, &pose, &Person::ranked(0), Some(1)).unwrap().expect("a person").made);
}

#[test]
fn the_first_frames_only_where_asked_and_all_of_them_later() {
    let dir = fixture();
    let cams = cameras(&dir);
    let pictures = Pictures::of(&dir, &cams, Source::Auto).unwrap().unwrap();
    let out = tempfile::tempdir().unwrap();
    let pose = out.path().join("pose");
    let first = detect_into(&pictures, &cams, &pose, &Person::ranked(0), Some(1)).unwrap().expect("a person");
    assert!(first.manifest.found.iter().all(|&(frames, seen, _)| (frames, seen) == (1, 1)), "{:?}", first.manifest.found);
    assert!(!pose.join("cam01_json/cam01_000059.json").exists());
    // All frames asked for later: made again, over all of them.
    let all = detect_into(&pictures, &cams, &pose, &Person::ranked(0), None).unwrap().expect("a person");
    assert!(all.made && all.manifest.found.iter().all(|&(frames, _, _)| frames == 3));
    assert!(pose.join("cam01_json/cam01_000059.json").is_file());
}

#[test]
fn a_folder_that_is_not_the_detectors_is_refused_and_left_alone() {
    let dir = fixture();
    let cams = cameras(&dir);
    let pictures = Pictures::of(&dir, &cams, Source::Auto).unwrap().unwrap();
    let out = tempfile::tempdir().unwrap();
    let theirs = out.path().join("pose");
    std::fs::create_dir(&theirs).unwrap();
    std::fs::write(theirs.join("mine.txt"), "a user's file").unwrap();
    let e = detect_into(&pictures, &cams, &theirs, &Person::ranked(0), None).unwrap_err().to_string();
    assert!(e.contains("not the built-in detector's folder") && e.contains("pose"), "{e}");
    assert_eq!(std::fs::read_to_string(theirs.join("mine.txt")).unwrap(), "a user's file");
}

#[test]
fn a_box_drawn_around_someone_picks_him_not_the_most_confident() {
    // Two people in one picture: two shipped frames side by side, one camera.
    let dir = fixture().join("images");
    let (left, right) =
        (image::open(dir.join("cam03/000000.jpg")).unwrap().to_rgb8(), image::open(dir.join("cam04/000000.jpg")).unwrap().to_rgb8());
    let (w, h) = (left.width(), left.height());
    let mut pair = image::RgbImage::new(2 * w, h);
    image::imageops::replace(&mut pair, &left, 0, 0);
    image::imageops::replace(&mut pair, &right, w as i64, 0);
    let cap = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(cap.path().join("images/pair")).unwrap();
    pair.save(cap.path().join("images/pair/000000.png")).unwrap();
    let f = 1700.0;
    std::fs::write(
        cap.path().join("calibration.toml"),
        format!(
            "[pair]\nname = \"pair\"\nsize = [{}.0, {h}.0]\nmatrix = [[{f}, 0.0, {w}.0], [0.0, {f}, {}.0], [0.0, 0.0, 1.0]]\n\
             distortions = [0.0, 0.0, 0.0, 0.0]\nrotation = [1.57, 0.0, 0.0]\ntranslation = [0.0, 1.0, 3.0]\nfisheye = false\n",
            2 * w,
            h / 2
        ),
    )
    .unwrap();
    let cams = cameras(cap.path());
    let pictures = Pictures::of(cap.path(), &cams, Source::Auto).unwrap().unwrap();
    let out = tempfile::tempdir().unwrap();
    // The person's median x in the picture, as the detector found him.
    let median_x = |who: &Person, name: &str| {
        detect_into(&pictures, &cams, &out.path().join(name), who, None).unwrap().expect("a person");
        let mut xs: Vec<f32> = keypoints(&out.path().join(name).join("pair_json/pair_000000.json")).unwrap().iter().map(|p| p[0]).collect();
        xs.sort_by(f32::total_cmp);
        xs[xs.len() / 2]
    };
    let boxed =
        |l: u32, r: u32| Person { rank: 0, seed: Some(SeedBox { camera: "pair".into(), rect: [l as f32, 0.0, r as f32, h as f32] }) };
    let (p0, p1) = (median_x(&Person::ranked(0), "p0"), median_x(&Person::ranked(1), "p1"));
    assert!((p0 < w as f32) != (p1 < w as f32), "persons 0 and 1 are the two halves' people: {p0}, {p1}");
    // Whichever of them the detector is surer of, a box picks the one inside it.
    assert!(median_x(&boxed(0, w), "left") < w as f32);
    assert!(median_x(&boxed(w, 2 * w), "right") > w as f32);
    // On nobody, or on a camera the rig has not: said, nothing made.
    let corner = Person { rank: 0, seed: Some(SeedBox { camera: "pair".into(), rect: [0.0, 0.0, 40.0, 40.0] }) };
    assert!(detect_into(&pictures, &cams, &out.path().join("corner"), &corner, None).unwrap().is_err());
    let other = Person { rank: 0, seed: Some(SeedBox { camera: "cam09".into(), rect: [0.0, 0.0, 40.0, 40.0] }) };
    let e = detect_into(&pictures, &cams, &out.path().join("other"), &other, None).unwrap_err().to_string();
    assert!(e.contains("cam09") && e.contains("pair"), "{e}");
    assert!(!out.path().join("corner").exists() && !out.path().join("other").exists());
}

#[test]
fn the_folder_segment_left_in_the_capture_is_used_by_a_later_take() {
    // The shipped frames as a capture of the user's, with the detector's folder where `segment
    // CAPTURE` leaves it.
    let cap = tempfile::tempdir().unwrap();
    std::fs::copy(fixture().join("calibration.toml"), cap.path().join("calibration.toml")).unwrap();
    for cam in ["cam01", "cam02", "cam03", "cam04"] {
        let (from, to) = (fixture().join("images").join(cam), cap.path().join("images").join(cam));
        std::fs::create_dir_all(&to).unwrap();
        for f in std::fs::read_dir(&from).unwrap() {
            let f = f.unwrap().path();
            std::fs::copy(&f, to.join(f.file_name().unwrap())).unwrap();
        }
    }
    let cams = cameras(cap.path());
    let pictures = Pictures::of(cap.path(), &cams, Source::Auto).unwrap().unwrap();
    let own = cap.path().join(vk_posetrack::detect::FOLDER);
    detect_into(&pictures, &cams, &own, &Person::ranked(0), Some(1)).unwrap().expect("a person");
    let run = tempfile::tempdir().unwrap();
    let dir = run.path().join("pose");
    let take = |frames: usize, choice: DetectorChoice, lines: &mut Vec<String>| {
        let load = LoadOptions { frames: Some(0..frames), ..LoadOptions::default() };
        keypoints_for(cap.path(), &load, choice, &Person::ranked(0), &dir, &mut |l| lines.push(l.to_string())).unwrap()
    };
    let mut lines = Vec::new();
    assert_eq!(take(1, DetectorChoice::Auto, &mut lines), Some(own.clone()), "{lines:?}");
    assert!(lines.iter().any(|l| l.contains("made by segment")) && !dir.exists(), "{lines:?}");
    assert_eq!(take(1, DetectorChoice::None, &mut lines), None);
    // More frames than it covers: the take finds the person itself, in its own folder.
    assert_eq!(take(2, DetectorChoice::Auto, &mut lines), Some(dir.clone()));
    assert!(dir.join(vk_posetrack::detect::MANIFEST).is_file());
}

/// Our joints' names in the ground truth, in [`JOINTS`]' order.
const TRUTH: [&str; 12] =
    ["l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist", "l_hip", "r_hip", "l_knee", "r_knee", "l_ankle", "r_ankle"];

#[test]
fn a_synthetic_person_filmed_as_videos_is_found_where_he_is() {
    // The walk filmed by `synth --images` (3 views of 240x192), as lossless videos: the person is
    // about 120 px tall, dressed in the renderer's shirt, trousers and skin.
    let d = tempfile::tempdir().unwrap();
    let img = d.path().join("img");
    let o = common::run(&[
        "synth",
        "--out",
        img.to_str().unwrap(),
        "--cameras",
        "3",
        "--width",
        "240",
        "--height",
        "192",
        "--images",
        "--frames",
        "0..8",
    ]);
    assert!(o.status.success(), "synth: {}", common::stderr(&o));
    let vid = common::videos_from_images(&img, &d.path().join("vid"), false, None);
    let cams = cameras(&vid);
    let pictures = Pictures::of(&vid, &cams, Source::Videos).unwrap().unwrap();
    let pose = d.path().join("pose");
    let found = detect_into(&pictures, &cams, &pose, &Person::ranked(0), None).unwrap().expect("a person");
    assert_eq!(found.manifest.views, 3, "{:?}", found.summary);
    assert!(found.manifest.found.iter().all(|&(frames, seen, _)| frames == 8 && seen == 8), "{:?}", found.manifest.found);
    let truth: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(img.join("ground_truth.json")).unwrap()).unwrap();
    let names: Vec<&str> = truth["joint_names"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    let (mut misses, mut ious) = (Vec::new(), Vec::new());
    for (f, frame) in truth["frames"].as_array().unwrap().iter().enumerate() {
        let joints = frame["joints"].as_array().unwrap();
        for cam in &cams {
            let name = format!("{}_{f:06}", cam.name);
            let ours = keypoints(&pose.join(format!("{}_json/{name}.json", cam.name))).expect("a person");
            // The truth's joints where this camera sees them, in MediaPipe-33's places.
            let mut theirs = vec![[f32::NAN; 3]; 33];
            for (&j, t) in JOINTS.iter().zip(TRUTH) {
                let p = &joints[names.iter().position(|n| *n == t).unwrap()];
                let p = glam::Vec3::new(p[0].as_f64().unwrap() as f32, p[1].as_f64().unwrap() as f32, p[2].as_f64().unwrap() as f32);
                let q = cam.projector().project(p).unwrap();
                theirs[j] = [q.x, q.y, 1.0];
            }
            misses.push(median_miss(&ours, &theirs));
            let mask =
                vk_posetrack::segment::mask::read(&pose.join(format!("{}_mask/{name}.png", cam.name)), cam.width, cam.height).unwrap();
            let rendered =
                vk_posetrack::silhouette::Bitmask::load_png(&img.join("silhouettes").join(&cam.name).join(format!("{f:06}.png"))).unwrap();
            ious.push(mask.iou(&rendered));
        }
    }
    misses.sort_by(f32::total_cmp);
    ious.sort_by(f64::total_cmp);
    eprintln!("median miss against the truth (px): {misses:?}; mask IoU with the rendered: {ious:?}");
    // Measured: a median of 2.3 px (1.2 to 4.1) and IoUs of 0.87 to 0.92.
    assert!(misses[misses.len() / 2] < 4.0 && misses[misses.len() - 1] < 8.0, "{misses:?}");
    assert!(ious[ious.len() / 2] > 0.8 && ious[0] > 0.7, "{ious:?}");

    // `fit-body` on the videos alone finds him too (in a folder of its own, for its first frame)
    // and measures him from the keypoints.
    let body = d.path().join("body.toml");
    let o = common::run(&["fit-body", vid.to_str().unwrap(), "--out", body.to_str().unwrap(), "--backend", "cpu"]);
    let err = common::stderr(&o);
    assert!(o.status.success() && body.is_file(), "fit-body: {err}");
    assert!(err.contains("person 0 chosen, seen by 3 of 3") && err.contains("keypoints: cam_01: 1 of 1 frames"), "{err}");
}
