//! Captures as camera videos (`videos/<camera>.mkv`), decoded by ffmpeg: with plates they segment
//! as their images do; without, against a background from the videos; and every bad video is a
//! clean, named failure. The videos are made from a synthetic capture's images with ffmpeg's
//! lossless FFV1 codec, so they hold the images' pixels.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use vk_posetrack::capture::{Capture, LoadOptions, Source};

fn synth_images(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut all = vec!["synth", "--out", out.to_str().unwrap(), "--cameras", "3", "--width", "240", "--height", "192", "--images"];
    all.extend_from_slice(args);
    let o = run(&all);
    assert!(o.status.success(), "synth failed: {}", stderr(&o));
    out
}

fn mean_iou(a: &Capture, b: &Capture) -> (f64, f64) {
    let ious: Vec<f64> = (0..a.num_frames())
        .flat_map(|f| a.views(f).unwrap().iter().zip(b.views(f).unwrap().iter()).map(|(x, y)| x.iou(y)).collect::<Vec<_>>())
        .collect();
    (ious.iter().sum::<f64>() / ious.len() as f64, ious.iter().copied().fold(1.0, f64::min))
}

#[test]
fn videos_with_plates_segment_as_their_images_do() {
    let d = tempfile::tempdir().unwrap();
    let img = synth_images(d.path(), "img", &["--frames", "0..6"]);
    let vid = videos_from_images(&img, &d.path().join("vid"), true, None);
    let opts = |source, frames| LoadOptions { source, frames, ..LoadOptions::default() };
    let a = Capture::load_with(&img, &opts(Source::Images, Some(2..5))).unwrap();
    let b = Capture::load_with(&vid, &opts(Source::Auto, Some(2..5))).unwrap();
    assert_eq!(b.source, Source::Videos);
    assert_eq!(b.frame_names, ["2", "3", "4"]);
    assert_eq!(b.fps, Some(25.0), "the videos' own frame rate");
    // The same pixels through two JPEG decoders (the image crate's and ffmpeg's): the masks
    // differ at most by a boundary pixel here and there.
    let (mean, worst) = mean_iou(&a, &b);
    assert!(worst > 0.97, "IoU of the video masks with the image masks: mean {mean}, worst {worst}");
    // Neither holds its masks: both segment a frame when it is asked for, and agree with the
    // pixel counts of the load. Asking for an earlier frame starts the decoders again.
    for c in [&a, &b] {
        assert!(c.silhouettes.in_memory().is_none(), "{:?} held in memory", c.source);
        for f in [2, 0, 1, 2] {
            let views = c.views(f).unwrap();
            assert_eq!(views.iter().map(|m| m.count()).collect::<Vec<_>>(), c.silhouettes.counts(f).unwrap(), "{:?} frame {f}", c.source);
        }
    }
    let (first, again) = (b.views(1).unwrap().to_vec(), b.views(1).unwrap().to_vec());
    assert!(first.iter().zip(&again).all(|(x, y)| x == y), "the same frame decoded twice");
}

#[test]
fn without_plates_the_background_comes_from_the_videos() {
    let d = tempfile::tempdir().unwrap();
    // A run: the subject crosses the views, so a median over the clip sees past them (a walk on
    // the spot, or the broad jump's long crouch, would stand where the background should be).
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/video/deepmimic_run.bvh");
    let img = synth_images(d.path(), "img", &["--motion", clip.to_str().unwrap()]);
    let vid = videos_from_images(&img, &d.path().join("vid"), false, None);
    let masks = Capture::load_with(&img, &LoadOptions { source: Source::Masks, ..LoadOptions::default() }).unwrap();
    let from_video = Capture::load_with(&vid, &LoadOptions::default()).unwrap();
    assert_eq!(from_video.num_frames(), masks.num_frames());
    let (mean, worst) = mean_iou(&masks, &from_video);
    // The default background from the recording is the per-pixel mode of frames brought to one
    // exposure (the synthetic lights swing by up to 15 %, `synth::images::Light`). Measured mean
    // 0.888, worst 0.822 (2026-12-18; 0.874 and 0.771 before the frames were brought to one
    // exposure); with plates (above) above 0.97.
    assert!(mean > 0.8 && worst > 0.7, "IoU with the rendered masks: mean {mean}, worst {worst}");
    // The median of the sampled frames holds the runner wherever he covers a pixel in more than
    // half of them, so its masks lose those parts: measured mean 0.799, worst 0.489 (0.427 and
    // 0.089 before one exposure).
    let segment =
        vk_posetrack::segment::SegmentConfig { background: vk_posetrack::segment::BackgroundChoice::Median, ..Default::default() };
    let median = Capture::load_with(&vid, &LoadOptions { segment, ..LoadOptions::default() }).unwrap();
    let (median_mean, median_worst) = mean_iou(&masks, &median);
    assert!(
        median_mean + 0.05 < mean && median_worst + 0.2 < worst,
        "median: mean {median_mean}, worst {median_worst}; mode: mean {mean}, worst {worst}"
    );
}

#[test]
fn the_person_a_detector_saw_is_left_out_of_the_background() {
    let d = tempfile::tempdir().unwrap();
    // The walk stays near one spot, so the most common colour of many pixels is the subject's.
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/motions/deepmimic_walk.bvh");
    let img = synth_images(d.path(), "img", &["--motion", clip.to_str().unwrap(), "--keypoints"]);
    let vid = videos_from_images(&img, &d.path().join("vid"), false, None);
    let masks = Capture::load_with(&img, &LoadOptions { source: Source::Masks, ..LoadOptions::default() }).unwrap();
    let plain = Capture::load_with(&vid, &LoadOptions::default()).unwrap();
    // Keypoints as a detector gives them (noise, outliers, swapped sides: `synth --keypoints`).
    let person = Some(img.join("keypoints"));
    let left_out = Capture::load_with(&vid, &LoadOptions { person, ..LoadOptions::default() }).unwrap();
    let ((plain_mean, _), (mean, worst)) = (mean_iou(&masks, &plain), mean_iou(&masks, &left_out));
    // Measured (2026-12-18): mean 0.713 without, 0.862 with the person left out (no shadow rule
    // where he is, his holes filled, the frames at one exposure; benches/background.sh's walk).
    // Before one exposure (2026-12-17): 0.564 and 0.689.
    assert!(mean > plain_mean + 0.05, "IoU with the rendered masks: {mean} (worst {worst}) against {plain_mean} without keypoints");
    // Each frame is segmented with its own detection: a threshold near 0 where the person is
    // makes most of his area foreground, in videos and in images alike, and only there.
    let total = |c: &Capture| (0..c.num_frames()).map(|f| c.silhouettes.counts(f).unwrap().iter().sum::<u64>()).sum::<u64>();
    let low = vk_posetrack::segment::SegmentConfig { person_threshold: 0.05, ..Default::default() };
    for (dir, source) in [(&vid, Source::Videos), (&img, Source::Images)] {
        let person = Some(img.join("keypoints"));
        let opts = |segment| LoadOptions { source, person: person.clone(), segment, ..LoadOptions::default() };
        let (normal, lowered) = (Capture::load_with(dir, &opts(Default::default())).unwrap(), Capture::load_with(dir, &opts(low)).unwrap());
        assert!(total(&lowered) > total(&normal) * 11 / 10, "{source:?}: {} pixels against {}", total(&lowered), total(&normal));
        // Measured (2026-12-18): 19 % more pixels in both (31 % before his area was drawn
        // thinner, 2026-12-17); over the whole picture it would be most of it.
        assert!(total(&lowered) < 2 * total(&normal), "{source:?}: the lowered threshold reaches outside the person's area");
    }
    // A keypoint folder that is not there is named.
    let missing = d.path().join("no-such-keypoints");
    let e = Capture::load_with(&vid, &LoadOptions { person: Some(missing.clone()), ..LoadOptions::default() }).unwrap_err().to_string();
    assert!(e.contains("no-such-keypoints") && e.contains("no such keypoint folder"), "{e}");
}

#[test]
fn bad_videos_are_clean_named_failures() {
    let d = tempfile::tempdir().unwrap();
    let img = synth_images(d.path(), "img", &["--frames", "0..6"]);
    let segment = |cap: &Path| run(&["segment", cap.to_str().unwrap(), "--out", d.path().join("masks").to_str().unwrap()]);

    // Too short to search for the cameras' time offsets (the default for videos): say what to pass.
    let short = videos_from_images(&img, &d.path().join("short"), true, None);
    let out = d.path().join("short-run");
    let o = run(&["track", short.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu"]);
    assert_clean_failure(&o, &["needs at least 8 frames, and the capture has 6", "--offsets none"]);
    assert!(!out.join("poses.json").exists());

    // Not a video at all.
    let garbage = videos_from_images(&img, &d.path().join("garbage"), true, None);
    std::fs::write(garbage.join("videos/cam_02.mkv"), b"this is not a video").unwrap();
    assert_clean_failure(&segment(&garbage), &["cam_02.mkv", "not a video"]);

    // A "video" that is a playlist or a concat list of another capture's file: ffmpeg opens
    // files only, with the video demuxers only, so it reads nothing else (issue 38).
    let other = videos_from_images(&img, &d.path().join("other"), true, None);
    let elsewhere = other.join("videos/cam_02.mkv");
    for (kind, text) in [
        ("playlist", format!("#EXTM3U\n#EXT-X-TARGETDURATION:1\n#EXTINF:1,\nfile:{}\n#EXT-X-ENDLIST\n", elsewhere.display())),
        ("concat", format!("ffconcat version 1.0\nfile '{}'\n", elsewhere.display())),
    ] {
        let evil = videos_from_images(&img, &d.path().join(kind), true, None);
        std::fs::write(evil.join("videos/cam_02.mkv"), text).unwrap();
        assert_clean_failure(&segment(&evil), &["cam_02.mkv"]);
    }
    // A capture folder whose name is an ffmpeg protocol, given as a relative path (ffmpeg read
    // `concat:other/videos/cam_01.mkv` as its concat protocol), is a folder like any other.
    videos_from_images(&img, &d.path().join("concat:other"), true, None);
    let o = bin().current_dir(d.path()).args(["segment", "concat:other", "--out", "masks"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(d.path().join("masks")).unwrap();

    // Cut short: the decoder ends early or fails, and the camera's frames no longer match.
    let cut = videos_from_images(&img, &d.path().join("cut"), true, None);
    let f = cut.join("videos/cam_03.mkv");
    let bytes = std::fs::read(&f).unwrap();
    std::fs::write(&f, &bytes[..bytes.len() / 2]).unwrap();
    assert_clean_failure(&segment(&cut), &["cam_03.mkv"]);

    // Another size than the calibration's.
    let small = videos_from_images(&img, &d.path().join("small"), true, Some("scale=200:160"));
    // Every camera is too small; whichever decoder reports first is named.
    assert_clean_failure(&segment(&small), &["small/videos/cam_0", ".mkv: image is 200x160", "240x192"]);

    // A camera without a video.
    let missing = videos_from_images(&img, &d.path().join("missing"), true, None);
    std::fs::remove_file(missing.join("videos/cam_01.mkv")).unwrap();
    assert_clean_failure(&segment(&missing), &["no video for camera `cam_01`"]);
    assert!(!d.path().join("masks").exists(), "no masks written on failure");
}

#[test]
fn overlays_of_a_video_capture_are_drawn_over_its_frames() {
    let d = tempfile::tempdir().unwrap();
    let img = synth_images(d.path(), "img", &["--frames", "0..2"]);
    let vid = videos_from_images(&img, &d.path().join("vid"), true, None);
    let out = d.path().join("run");
    let o = run(&["track", vid.to_str().unwrap(), "--out", out.to_str().unwrap(), "--backend", "cpu", "--overlays", "--offsets", "none"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (f, name) in [(0, "000000"), (1, "000001")] {
        let overlay = image::open(out.join("overlays/cam_02").join(format!("{f}.png"))).unwrap().to_rgb8();
        let picture = image::open(img.join("images/cam_02").join(format!("{name}.jpg"))).unwrap().to_rgb8();
        // Away from the subject and the skeleton the overlay is the frame itself (the video holds
        // the JPEG's pixels; two decoders may differ by a level or two).
        let (w, h) = overlay.dimensions();
        let mut far = Vec::new();
        for x in (0..w).step_by(7).filter(|&x| x < 20 || x + 20 > w) {
            for y in (0..h).step_by(7) {
                for i in 0..3 {
                    far.push((overlay.get_pixel(x, y).0[i] as f64 - picture.get_pixel(x, y).0[i] as f64).abs());
                }
            }
        }
        let mean = far.iter().sum::<f64>() / far.len() as f64;
        assert!(mean < 3.0, "frame {f}: the overlay's border differs from the video frame by {mean} levels");
    }
}
