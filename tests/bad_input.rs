//! Every kind of bad input gets one clear error naming the file and the fault, a non-zero exit, no
//! panic, and no output.

mod common;
use common::*;
use std::path::Path;

/// Tracks `cap` into a fresh output folder and checks that the failure left nothing behind.
fn track_fails(cap: &Path, needles: &[&str]) {
    let out = cap.parent().unwrap().join(format!("{}-run", cap.file_name().unwrap().to_string_lossy()));
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--particles", "2"]);
    assert_clean_failure(&o, needles);
    assert!(!out.join("poses.json").exists(), "partial output written");
}

fn png(w: u32, h: u32, on: bool) -> Vec<u8> {
    let img = image::GrayImage::from_pixel(w, h, image::Luma([if on { 255 } else { 0 }]));
    let mut c = std::io::Cursor::new(Vec::new());
    img.write_to(&mut c, image::ImageFormat::Png).unwrap();
    c.into_inner()
}

#[test]
fn missing_calibration() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    std::fs::remove_file(cap.join("calibration.toml")).unwrap();
    // Every kind of calibration looked for is named, and the OS's "No such file" is not said.
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("run").to_str().unwrap(), "--backend", "cpu"]);
    assert_clean_failure(&o, &["no calibration: expected calibration.toml", "intri.yml and extri.yml", "calibration/*.qca.txt"]);
    assert!(!stderr(&o).contains("No such file"), "{}", stderr(&o));
}

#[test]
fn malformed_calibration() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    let p = cap.join("calibration.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, text.replacen("matrix = [", "matrix = [[1.0, 2.0], ", 1)).unwrap();
    track_fails(&cap, &["calibration.toml", "camera [cam_01]", "`matrix` must be 3x3"]);
    std::fs::write(&p, "[cam_01\nname = 1").unwrap();
    track_fails(&cap, &["calibration.toml", "not valid TOML"]);
}

#[test]
fn camera_without_silhouettes() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    std::fs::rename(cap.join("silhouettes/cam_02"), cap.join("silhouettes/cam02")).unwrap();
    // The error says what it wanted and what it found.
    track_fails(&cap, &["silhouettes/cam_02", "camera `cam_02`", "no silhouettes", "(silhouettes has `cam02`, `cam_01`, `cam_03`"]);
}

#[test]
fn image_size_differs_from_calibration() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    std::fs::write(cap.join("silhouettes/cam_03/000001.png"), png(97, 80, true)).unwrap();
    track_fails(&cap, &["cam_03/000001.png", "97x80", "96x80"]);
}

#[test]
fn frame_counts_differ() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    std::fs::remove_file(cap.join("silhouettes/cam_02/000001.png")).unwrap();
    track_fails(&cap, &["silhouettes/cam_02", "1 frames", "has 2"]);
}

#[test]
fn empty_silhouettes() {
    let d = tempfile::tempdir().unwrap();
    let track = |cap: &Path| {
        let out = cap.parent().unwrap().join(format!("{}-run", cap.file_name().unwrap().to_string_lossy()));
        let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--particles", "2", "--backend", "cpu", "--force"]);
        (o, out.join("poses.json"))
    };
    // The subject out of one view for a frame: that view is left out of the frame's fitness.
    let cap = small_capture(d.path(), "c");
    std::fs::write(cap.join("silhouettes/cam_01/000001.png"), png(96, 80, false)).unwrap();
    let (o, poses) = track(&cap);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("camera `cam_01`: no subject in 1 of 2 frames"), "{}", stderr(&o));
    let r = vk_posetrack::record::TrackResult::load(&poses).unwrap();
    let seen: Vec<(u32, bool)> = r.frames.iter().map(|f| (f.views, f.carried)).collect();
    assert_eq!(seen, [(3, false), (2, false)]);
    let left_out: Vec<usize> = r.view_fit.as_ref().unwrap().iter().map(|v| v.left_out).collect();
    assert_eq!(left_out, [1, 0, 0], "poses.json counts the frames each camera was left out of");
    // In one view only: the frame keeps the previous pose, and says so.
    std::fs::write(cap.join("silhouettes/cam_02/000001.png"), png(96, 80, false)).unwrap();
    let (o, poses) = track(&cap);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = vk_posetrack::record::TrackResult::load(&poses).unwrap();
    assert!(r.frames[1].carried && r.frames[1].views == 1 && r.frames[1].pose == r.frames[0].pose);
    // ...but the first frame needs two views.
    let cap = small_capture(d.path(), "c2");
    for c in ["cam_01", "cam_02"] {
        std::fs::write(cap.join(format!("silhouettes/{c}/000000.png")), png(96, 80, false)).unwrap();
    }
    track_fails(&cap, &["frame 000000", "the subject is in 1 view(s)", "at least 2"]);
    // A camera that never sees the subject is a fault of the capture.
    let cap = small_capture(d.path(), "c3");
    for f in ["000000", "000001"] {
        std::fs::write(cap.join(format!("silhouettes/cam_03/{f}.png")), png(96, 80, false)).unwrap();
    }
    track_fails(&cap, &["silhouettes/cam_03", "every silhouette is empty"]);
}

#[test]
fn non_png_files() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    std::fs::write(cap.join("silhouettes/cam_01/000001.png"), b"\xff\xd8\xff\xe0 a JPEG really").unwrap();
    track_fails(&cap, &["cam_01/000001.png", "not a PNG"]);
    let cap = small_capture(d.path(), "c2");
    std::fs::write(cap.join("silhouettes/cam_01/notes.txt"), b"hello").unwrap();
    track_fails(&cap, &["cam_01/notes.txt", "not a PNG"]);
    let cap = small_capture(d.path(), "c3");
    let mut bytes = png(96, 80, true);
    bytes.truncate(40);
    std::fs::write(cap.join("silhouettes/cam_02/000000.png"), bytes).unwrap();
    track_fails(&cap, &["cam_02/000000.png", "unreadable PNG"]);
}

#[test]
fn bvh_that_cannot_be_parsed() {
    let d = tempfile::tempdir().unwrap();
    let bvh = d.path().join("bad.bvh");
    std::fs::write(&bvh, "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n}\n").unwrap();
    let out = d.path().join("cap");
    let o = run(&["synth", "--motion", bvh.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_clean_failure(&o, &["bad.bvh", "line 5", "expected a number"]);
    assert!(!out.exists());
    // No half-written capture either: nothing but the BVH is left in the folder.
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    let o = run(&["synth", "--motion", d.path().join("missing.bvh").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_clean_failure(&o, &["missing.bvh", "No such file"]);
}

#[test]
fn nothing_the_user_made_is_overwritten() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    // synth refuses an existing folder.
    let o = run(&["synth", "--out", cap.to_str().unwrap(), "--cameras", "3", "--width", "96", "--height", "80", "--frames", "0..2"]);
    assert_clean_failure(&o, &["already exists"]);
    // track refuses to replace a poses.json without --force.
    let out = d.path().join("run");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("poses.json"), "mine").unwrap();
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_clean_failure(&o, &["poses.json", "already exists", "--force"]);
    assert_eq!(std::fs::read_to_string(out.join("poses.json")).unwrap(), "mine");
}

#[test]
fn bad_options_and_runs() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("r").to_str().unwrap(), "--fitness", "nope"]);
    assert_clean_failure(&o, &["unknown fitness `nope`"]);
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("r").to_str().unwrap(), "--frames", "5..9"]);
    assert_clean_failure(&o, &["outside the capture's 2 frames"]);
    // --out is checked before any work: a file in its place, or a folder another run holds.
    std::fs::write(d.path().join("afile"), "mine").unwrap();
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("afile").to_str().unwrap()]);
    assert_clean_failure(&o, &["afile", "not a folder"]);
    assert_eq!(std::fs::read_to_string(d.path().join("afile")).unwrap(), "mine");
    let held = d.path().join("held");
    std::fs::create_dir(&held).unwrap();
    std::fs::write(held.join(vk_posetrack::outdir::LOCK), std::process::id().to_string()).unwrap();
    let o = run(&["track", cap.to_str().unwrap(), "--out", held.to_str().unwrap()]);
    assert_clean_failure(&o, &["held", "another run", "is writing here"]);
    assert!(held.join(vk_posetrack::outdir::LOCK).exists(), "the other run's lock is left alone");
    // A failed run leaves no folder it made.
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("new").to_str().unwrap(), "--silhouettes", "images"]);
    assert!(!o.status.success());
    assert!(!d.path().join("new").exists(), "{}", stderr(&o));
    // Sizes are bounded where they enter.
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("r").to_str().unwrap(), "--particles", "100000000"]);
    assert_clean_failure(&o, &["particles = 100000000", "need 2 to 10000"]);
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("r").to_str().unwrap(), "--x-step", "1e-30"]);
    assert_clean_failure(&o, &["x_step", "need 1e-4 to 100"]);
    let o = run(&["synth", "--out", d.path().join("s").to_str().unwrap(), "--width", "100000", "--height", "80"]);
    assert_clean_failure(&o, &["100000x80 pixels", "16 to 8192"]);
    assert!(!d.path().join("s").exists());
    std::fs::write(d.path().join("poses.json"), "{").unwrap();
    let o = run(&["eval", d.path().join("poses.json").to_str().unwrap(), "--capture", cap.to_str().unwrap()]);
    assert_clean_failure(&o, &["poses.json", "not a poses.json"]);
}

#[test]
fn unknown_vulkan_device_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--device", "no-such-gpu"]);
    assert_clean_failure(&o, &["no Vulkan device named like `no-such-gpu`", "--backend cpu"]);
    assert!(!out.join("poses.json").exists(), "no output on failure");
}

#[test]
fn no_vulkan_driver_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let no_driver = |args: &[&str]| {
        bin()
            .args(["track", cap.to_str().unwrap(), "--frames", "0..1", "--particles", "2"])
            .args(args)
            .env("VK_DRIVER_FILES", d.path().join("none.json"))
            .env("VK_ICD_FILENAMES", d.path().join("none.json"))
            .output()
            .unwrap()
    };
    let o = no_driver(&["--out", out.to_str().unwrap(), "--backend", "vulkan"]);
    assert_clean_failure(&o, &["Vulkan", "--backend cpu"]);
    assert!(!out.join("poses.json").exists(), "no output on failure");
    // Without --backend the CPU backend takes over, and the first line says so and why.
    let o = no_driver(&["--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.lines().next().is_some_and(|l| l.starts_with("backend cpu") && l.contains("auto: no")), "{err}");
    assert!(out.join("poses.json").exists());
}

#[test]
fn a_swarm_beyond_the_device_limits_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    // Every Vulkan device dispatches at most 65,535 workgroups along y and z (one raster
    // workgroup row per particle); the swarm's own limit (pso::MAX_PARTICLES) comes first.
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "vulkan", "--particles", "70000"]);
    assert_clean_failure(&o, &["particles = 70000", "need 2 to 10000"]);
    assert!(!out.join("poses.json").exists(), "no output on failure");
}

/// Side-by-side limb steps exist on the CPU backend only: Vulkan refuses them before any work,
/// `auto` takes the CPU backend and says why, and an unknown form is named.
#[test]
fn side_by_side_limb_steps_run_on_the_cpu_backend() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let track = |extra: &[&str]| {
        let base =
            ["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--particles", "2", "--frames", "0..1", "--first-keep", "1"];
        run(&[&base[..], extra].concat())
    };
    let o = track(&["--backend", "vulkan", "--limb-steps", "side-by-side"]);
    assert_clean_failure(&o, &["--limb-steps side-by-side", "Vulkan", "--backend cpu"]);
    assert!(!out.exists(), "nothing written");
    let o = track(&["--limb-steps", "sideways"]);
    assert_clean_failure(&o, &["sideways", "in-turn, side-by-side or whole"]);
    let o = track(&["--carry", "sideways"]);
    assert_clean_failure(&o, &["sideways", "off, later, all or both"]);
    assert!(!out.exists(), "nothing written");
    let o = track(&["--backend", "auto", "--limb-steps", "side-by-side"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = format!("{}{}", stderr(&o), String::from_utf8_lossy(&o.stdout));
    assert!(said.contains("backend cpu") && said.contains("side-by-side runs on the CPU backend only"), "{said}");
    let poses = std::fs::read_to_string(out.join("poses.json")).unwrap();
    assert!(poses.contains("\"limb_steps\": \"side-by-side\""), "poses.json records the setting");
}

#[test]
fn camera_subsets_by_name() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--cameras", "cam_01,cam_09"]);
    assert_clean_failure(&o, &["calibration.toml", "no camera `cam_09`", "cam_01, cam_02, cam_03"]);
    assert!(!out.join("poses.json").exists(), "no output on failure");
    let o = run(&[
        "track",
        cap.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--cameras",
        "cam_01,cam_03",
        "--backend",
        "cpu",
        "--frames",
        "0..1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--units", "km", "--force"]);
    assert_clean_failure(&o, &["unknown units `km`"]);
    // A metre calibration read as millimetres puts the cameras millimetres apart: warned.
    let o = run(&[
        "track",
        cap.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--units",
        "mm",
        "--force",
        "--backend",
        "cpu",
        "--frames",
        "0..1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("calibration.toml: the cameras are") && stderr(&o).contains("(--units m)?"), "{}", stderr(&o));
}

#[test]
fn easymocap_calibration_instead_of_calibration_toml() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let cams = vk_posetrack::camera::calibration::load(&cap.join("calibration.toml")).unwrap();
    let (intri, extri) = vk_posetrack::camera::easymocap::to_yaml(&cams);
    std::fs::write(cap.join("intri.yml"), intri).unwrap();
    std::fs::write(cap.join("extri.yml"), &extri).unwrap();
    std::fs::remove_file(cap.join("calibration.toml")).unwrap();
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--frames", "0..1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A camera missing from extri.yml is named.
    std::fs::write(cap.join("extri.yml"), extri.replace("T_cam_02", "T_cam_99")).unwrap();
    let o = run(&["track", cap.to_str().unwrap(), "--out", d.path().join("run2").to_str().unwrap(), "--backend", "cpu"]);
    assert_clean_failure(&o, &["extri.yml", "missing `T_cam_02` for camera `cam_02`"]);
}

/// Tracks `cap` from its images into a fresh folder and checks the failure left nothing behind.
fn track_images_fails(cap: &Path, needles: &[&str]) {
    track_images_fails_with(cap, &[], needles)
}

/// [`track_images_fails`] with more flags.
fn track_images_fails_with(cap: &Path, flags: &[&str], needles: &[&str]) {
    let out = cap.parent().unwrap().join(format!("{}-run", cap.file_name().unwrap().to_string_lossy()));
    let args = ["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--silhouettes", "images", "--backend", "cpu"];
    let o = run(&[&args[..], flags].concat());
    assert_clean_failure(&o, needles);
    assert!(!out.join("poses.json").exists(), "partial output written");
}

#[test]
fn unreadable_images_and_bad_plates() {
    let d = tempfile::tempdir().unwrap();
    let cap = image_capture(d.path(), "c");
    let good = std::fs::read(cap.join("images/cam_01/000000.jpg")).unwrap();
    std::fs::write(cap.join("images/cam_01/000000.jpg"), b"not an image at all").unwrap();
    track_images_fails(&cap, &["images/cam_01/000000.jpg", "not a PNG or JPEG image"]);
    std::fs::write(cap.join("images/cam_01/000000.jpg"), &good[..good.len() / 3]).unwrap();
    track_images_fails(&cap, &["images/cam_01/000000.jpg", "unreadable image"]);
    std::fs::write(cap.join("images/cam_01/000000.jpg"), &good).unwrap();
    std::fs::write(cap.join("images/cam_02/notes.txt"), b"hello").unwrap();
    track_images_fails(&cap, &["images/cam_02/notes.txt", "not a PNG or JPEG file"]);
    std::fs::remove_file(cap.join("images/cam_02/notes.txt")).unwrap();

    // A plate of another size than the camera's.
    let small = image::RgbImage::new(50, 40);
    small.save(cap.join("background/cam_02/plate_9.png")).unwrap();
    track_images_fails(&cap, &["background/cam_02/plate_9.png", "50x40", "240x192"]);
    std::fs::remove_file(cap.join("background/cam_02/plate_9.png")).unwrap();
    // A camera without plates, when plates are asked for.
    std::fs::remove_dir_all(cap.join("background/cam_03")).unwrap();
    track_images_fails_with(&cap, &["--background", "plates"], &["background/cam_03", "no background plates"]);
    // segment says the same, and writes nothing.
    let out = d.path().join("masks");
    let o = run(&["segment", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--background", "plates"]);
    assert_clean_failure(&o, &["background/cam_03", "no background plates"]);
    assert!(!out.exists());
    // Else a background comes from the images themselves, which two frames are too few for.
    track_images_fails(&cap, &["images/cam_03", "2 frames: a background from the recording needs at least 3"]);
}

#[test]
fn images_without_a_subject_and_bad_thresholds() {
    let d = tempfile::tempdir().unwrap();
    let cap = image_capture(d.path(), "c");
    // The first plate as every frame of a camera: nothing differs from the background.
    for f in ["000000", "000001"] {
        std::fs::copy(cap.join("background/cam_01/plate_0.jpg"), cap.join(format!("images/cam_01/{f}.jpg"))).unwrap();
    }
    track_images_fails(&cap, &["images/cam_01", "segmentation found no foreground in any frame"]);
    let o = run(&["segment", cap.to_str().unwrap(), "--out", d.path().join("m").to_str().unwrap(), "--seg-min-component", "3"]);
    assert_clean_failure(&o, &["min component share 3 must be within 0..1"]);
    // Neither masks nor images.
    std::fs::remove_dir_all(cap.join("silhouettes")).unwrap();
    std::fs::remove_dir_all(cap.join("images")).unwrap();
    track_fails(&cap, &["neither silhouettes/ (masks), images/", "nor videos/"]);
}

#[test]
fn calibration_with_nan_a_singular_matrix_or_millimetres_read_as_metres() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    let p = cap.join("calibration.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    let cams = vk_posetrack::camera::calibration::parse(&text, &p).unwrap();
    // The second camera's translation becomes NaN (TOML's `nan`).
    let mut seen = 0;
    let nan: Vec<String> = text
        .lines()
        .map(|l| {
            seen += l.starts_with("translation") as u32;
            if l.starts_with("translation") && seen == 2 {
                "translation = [nan, 0.0, 4.0]".to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(&p, nan.join("\n")).unwrap();
    track_fails(&cap, &["calibration.toml", "camera [cam_02]", "`translation` must be 3 numbers"]);
    // Finite in f64, infinite in the f32 the tracker computes in.
    std::fs::write(&p, nan.join("\n").replace("[nan, 0.0, 4.0]", "[1e39, 0.0, 4.0]")).unwrap();
    track_fails(&cap, &["calibration.toml", "camera [cam_02]", "`translation` must be 3 numbers (finite, within f32's range)"]);
    // A camera matrix with fx = 0 (singular) is refused.
    let fx = cams[0].matrix[0][0];
    std::fs::write(&p, text.replacen(&format!("[{fx:?}, "), "[0.0, ", 1)).unwrap();
    track_fails(&cap, &["calibration.toml", "camera [cam_01]", "fx, fy > 0"]);
    // Millimetres read as metres: the rig is kilometres wide and the subject would be a giant.
    let mm: Vec<_> =
        cams.iter().map(|c| vk_posetrack::camera::Camera { translation: c.translation.map(|x| x * 1000.0), ..c.clone() }).collect();
    vk_posetrack::camera::calibration::save(&p, &mm).unwrap();
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--frames", "0..1"]);
    assert_clean_failure(&o, &["calibration.toml: the cameras are", "(--units mm)?", "--units m tracks it in metres as it is"]);
    assert!(!out.exists(), "nothing is made");
    // Said to be metres, it is tracked, with the warning.
    let o = run(&[
        "track",
        cap.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--frames",
        "0..1",
        "--particles",
        "2",
        "--units",
        "m",
    ]);
    assert!(stderr(&o).contains("calibration.toml: the cameras are") && stderr(&o).contains("(--units mm)?"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn a_camera_whose_calibration_misses_the_subject_is_warned_about() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    let p = cap.join("calibration.toml");
    let mut cams = vk_posetrack::camera::calibration::load(&p).unwrap();
    // Camera 2's translation 3 m off sideways: the subject now projects beside its image.
    cams[1].translation[0] += 3.0;
    vk_posetrack::camera::calibration::save(&p, &cams).unwrap();
    let out = d.path().join("run");
    let o =
        run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--frames", "0..1", "--particles", "2"]);
    let e = stderr(&o);
    assert!(e.contains("warning:") && e.contains("camera `cam_02`: the subject, triangulated from the other views, projects"), "{e}");
    assert!(!e.contains("cam_01`") && !e.contains("cam_03`"), "only the bad camera is named: {e}");
}

#[test]
fn camera_names_are_names_not_paths() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let toml = std::fs::read_to_string(cap.join("calibration.toml")).unwrap();
    // A folder beside the capture that a `../` name would reach.
    std::fs::create_dir_all(d.path().join("outside")).unwrap();
    for bad in ["../outside", "/etc", "a/b", "a\\\\b", "..", ".", "", ".hidden"] {
        std::fs::write(cap.join("calibration.toml"), toml.replacen("name = \"cam_01\"", &format!("name = \"{bad}\""), 1)).unwrap();
        track_fails(&cap, &["calibration.toml", "camera name"]);
    }
    // The same in EasyMocap's names.
    std::fs::write(cap.join("calibration.toml"), &toml).unwrap();
    let cams = vk_posetrack::camera::calibration::load(&cap.join("calibration.toml")).unwrap();
    let (intri, extri) = vk_posetrack::camera::easymocap::to_yaml(&cams);
    std::fs::remove_file(cap.join("calibration.toml")).unwrap();
    std::fs::write(cap.join("extri.yml"), &extri).unwrap();
    std::fs::write(cap.join("intri.yml"), intri.replacen("\"cam_01\"", "\"../outside\"", 1)).unwrap();
    track_fails(&cap, &["intri.yml", "camera name `../outside`"]);
    std::fs::write(cap.join("intri.yml"), intri.replacen("\"cam_02\"", "\"cam_01\"", 1)).unwrap();
    track_fails(&cap, &["intri.yml", "`cam_01` appears twice"]);
}

/// A camera whose calibration is useless (a skew of 1e5: the issue's garbage that counted as
/// success) is named after the run: the tracked model never overlaps its silhouettes.
#[test]
fn a_view_the_model_never_overlaps_is_named() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    let path = cap.join("calibration.toml");
    let mut doc: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    let key = doc.iter().find(|(_, t)| t.get("name").and_then(|n| n.as_str()) == Some("cam_02")).map(|(k, _)| k.clone()).unwrap();
    doc.get_mut(&key).unwrap()["matrix"].as_array_mut().unwrap()[0].as_array_mut().unwrap()[1] = toml::Value::Float(1e5);
    std::fs::write(&path, toml::to_string(&doc).unwrap()).unwrap();
    let out = d.path().join("run");
    let o = run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--particles", "2", "--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("camera `cam_02`: the tracked model never overlaps its silhouette"), "{e}");
    assert!(!e.contains("camera `cam_01`: the tracked") && !e.contains("camera `cam_03`: the tracked"), "{e}");
}

/// A capture of masks is read frame by frame (its masks are not held in memory), and a mask that
/// goes missing after the load is an error that names it, not a panic.
#[test]
fn masks_are_read_frame_by_frame() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "c");
    let capture = vk_posetrack::capture::Capture::load(&cap, None).unwrap();
    assert!(capture.silhouettes.in_memory().is_none(), "held as files");
    let want = vk_posetrack::silhouette::Bitmask::load_png(&cap.join("silhouettes/cam_02/000001.png")).unwrap();
    assert_eq!(capture.views(1).unwrap()[1].words, want.words);
    assert_eq!(capture.silhouettes.counts(1).unwrap()[1], want.count());
    std::fs::remove_file(cap.join("silhouettes/cam_02/000001.png")).unwrap();
    let e = capture.views(1).err().unwrap().to_string();
    assert!(e.contains("cam_02/000001.png"), "{e}");
}

#[test]
fn segmenting_on_the_device_with_the_cpu_backend_is_refused_before_any_work() {
    let d = tempfile::tempdir().unwrap();
    let cap = common::small_capture(d.path(), "cap");
    let out = d.path().join("run");
    let o = common::run(&["track", cap.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--segment-on", "device"]);
    assert_clean_failure(&o, &["--segment-on device", "--backend cpu has none"]);
    assert!(!out.exists(), "nothing written");
}
