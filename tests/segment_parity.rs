//! The segmentation's device stages against their CPU twins (`vulkan::segment::stages` names
//! them), on whatever Vulkan device the machine has (lavapipe in CI), with the validation layers
//! on. Each stage is fed the device's own result of the stage before it, so that a stage is
//! compared alone: the integer stages exactly, the difference exactly where the device's float
//! arithmetic is IEEE (lavapipe), and within a bound elsewhere.

use image::{Rgb, RgbImage};
use std::path::Path;
use std::sync::Arc;
use vk_posetrack::segment::frame::MaskSummary;
use vk_posetrack::segment::person::PersonArea;
use vk_posetrack::segment::{clean, components, difference, segment, BackgroundModel, MaskUse, SegmentConfig};
use vk_posetrack::silhouette::Bitmask;
use vk_posetrack::vulkan::abi::plane;
use vk_posetrack::vulkan::segment::{DeviceSegmenter, Output};
use vk_posetrack::vulkan::{Context, ContextOptions};

fn context() -> Arc<Context> {
    Arc::new(Context::new(&ContextOptions { device: None, validation: true }).expect("a Vulkan device with the validation layers"))
}

fn assert_no_validation_messages(ctx: &Context) {
    let m = ctx.take_validation_messages();
    assert!(m.is_empty(), "{} validation messages, the first: {}", m.len(), m[0]);
}

/// A studio of `w` x `h`: a wall with a gradient and per-pixel noise, the plates it was learnt
/// from, and a frame with a figure (a body with a hole, arms, one of them cut off by a stripe of
/// background colour), specks, a small blob, a shadow and a patch of floor lit like a person.
struct Scene {
    bg: Arc<BackgroundModel>,
    img: RgbImage,
    person: PersonArea,
}

fn scene(w: u32, h: u32, seed: u32) -> Scene {
    let mut rng = rand_mt::Mt19937GenRand32::new(seed);
    let mut noise = move |a: u32| (rng.next_u32() % (2 * a + 1)) as i32 - a as i32;
    let wall = |x: u32, y: u32| [90 + (x * 100 / w) as i32, 110 + (y * 60 / h) as i32, 100];
    let clamp = |c: [i32; 3]| Rgb(c.map(|v| v.clamp(0, 255) as u8));
    let mut plates = Vec::new();
    for _ in 0..3 {
        plates.push(RgbImage::from_fn(w, h, |x, y| clamp(wall(x, y).map(|v| v + noise(4)))));
    }
    let bg = Arc::new(BackgroundModel::from_plates(&plates, Path::new("plates")).unwrap());
    let (cx, cy) = (w as i32 / 2, h as i32 / 2);
    let body = |x: i32, y: i32| (x - cx).abs() < w as i32 / 8 && (y - cy).abs() < h as i32 / 3;
    let hole = |x: i32, y: i32| (x - cx).abs() < 3 && (y - cy).abs() < 4;
    let arm = |x: i32, y: i32| (y - (cy - h as i32 / 6)).abs() < 3 && (x - cx).abs() < w as i32 / 3;
    let floor = |x: i32, y: i32| x < w as i32 / 6 && y > h as i32 * 5 / 6;
    let mut img = RgbImage::from_fn(w, h, |x, y| clamp(wall(x, y).map(|v| v + noise(4))));
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (xi, yi) = (x as i32, y as i32);
        let c = wall(x, y);
        if (body(xi, yi) && !hole(xi, yi)) || arm(xi, yi) {
            // Shirt and skin; part of the shirt within the threshold of the wall (his colours'
            // work), and a stripe across the arm in the wall's colour.
            let faint = (yi - cy).abs() < 6 && xi > cx;
            let stripe = (xi - (cx + w as i32 / 4)).abs() < 2;
            *p = if stripe {
                clamp(c)
            } else if faint {
                clamp(c.map(|v| v - 18 + noise(3)))
            } else {
                clamp([200 + noise(10), 60 + noise(10), 50 + noise(10)])
            };
        } else if floor(xi, yi) {
            *p = clamp([210 + noise(5), 70 + noise(5), 60 + noise(5)]);
        } else if xi > cx + w as i32 / 8 && xi < cx + w as i32 / 4 && yi > cy + h as i32 / 4 {
            // A shadow beside him: the wall at 70 %.
            *p = clamp(c.map(|v| v * 7 / 10 + noise(2)));
        } else if xi > w as i32 * 6 / 7 && xi < w as i32 * 6 / 7 + 5 && (5..10).contains(&yi) {
            // A blob that outlives the opening, too small to keep.
            *p = Rgb([20, 20, 240]);
        } else if noise(200) == 0 {
            *p = Rgb([255, 255, 255]);
        }
    }
    let mut his = Bitmask::new(w, h);
    let mut near = Bitmask::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let (xi, yi) = (x as i32, y as i32);
            if (xi - cx).abs() < w as i32 / 7 && (yi - cy).abs() < h as i32 / 3 + 2 {
                his.set(x, y);
            }
            if (xi - cx).abs() < w as i32 / 3 + 4 && (yi - cy).abs() < h as i32 / 3 + 6 {
                near.set(x, y);
            }
        }
    }
    Scene { bg, img, person: PersonArea { his, near, mask: None } }
}

fn differing(a: &Bitmask, b: &Bitmask) -> u64 {
    a.words.iter().zip(&b.words).map(|(x, y)| (x ^ y).count_ones() as u64).sum()
}

/// Runs the scene through the device and compares every stage; returns the pixels where the
/// device's difference and the twin's differ.
fn compare(ctx: &Arc<Context>, s: &Scene, cfg: &SegmentConfig, person: Option<&PersonArea>) -> u64 {
    let mut dev = DeviceSegmenter::new(ctx.clone(), s.bg.clone(), cfg, Output::AllPlanes).unwrap();
    let (mask, summary) = dev.segment(&s.img, person).unwrap();
    let planes = dev.planes().unwrap();
    let raw = &planes[plane::RAW as usize];
    let off = differing(raw, &difference(&s.bg, &s.img, cfg, person));
    let cleaned = &planes[dev.cleaned_plane() as usize];
    assert_eq!(cleaned, &clean(raw, cfg), "morph against its twin, from the device's difference");
    let filled = &planes[plane::FILLED as usize];
    let kept = match person {
        Some(p) => {
            assert_eq!(filled, &components::fill_holes(cleaned, &p.his), "the holes filled, against the twin");
            components::keep_large_near(filled, cfg.min_component, &p.his)
        }
        None => {
            assert_eq!(filled, cleaned, "without a person nothing is filled");
            components::keep_large(filled, cfg.min_component)
        }
    };
    let kept = match (cfg.person_mask, person.and_then(|p| p.mask.as_ref())) {
        (MaskUse::Within, Some(m)) => kept.intersection(m),
        (MaskUse::Union, Some(m)) => kept.union(m),
        _ => kept,
    };
    assert_eq!(mask, kept, "the components kept, against the twin");
    assert_eq!(planes[plane::OUT as usize], mask);
    assert_eq!(summary, MaskSummary::of(&mask), "the summary");
    if off == 0 {
        assert_eq!(mask, segment(&s.bg, &s.img, cfg, person), "the whole chain, where the difference agrees");
    }
    off
}

#[test]
fn every_stage_matches_its_twin() {
    let ctx = context();
    // Widths within a word, across words and a whole number of words; with and without him.
    let base = SegmentConfig::default();
    let configs = [
        base,
        SegmentConfig { open: 0, close: 3, min_component: 0.0, ..base },
        SegmentConfig { open: 2, close: 0, min_component: 1.0, person_colours: 0.0, ..base },
        SegmentConfig { shadow: 1.0, sigmas: 0.0, person_threshold: 0.5, ..base },
    ];
    // Pixels that differ, and all pixels: without his colours' rule (`+ - * /` and max only,
    // IEEE on lavapipe), and with it (its exp and pow are each driver's own approximations).
    let (mut plain, mut with_colours) = ([0u64; 2], [0u64; 2]);
    for (i, (w, h)) in [(97, 61), (160, 120), (64, 48), (31, 200)].into_iter().enumerate() {
        let s = scene(w, h, 11 + i as u32);
        for cfg in &configs {
            for person in [None, Some(&s.person)] {
                let tally = if person.is_some() && cfg.person_colours > 0.0 { &mut with_colours } else { &mut plain };
                tally[0] += compare(&ctx, &s, cfg, person);
                tally[1] += (w * h) as u64;
            }
        }
    }
    eprintln!(
        "difference: {} of {} pixels differ from the twin without his colours, {} of {} with them, on {}",
        plain[0], plain[1], with_colours[0], with_colours[1], ctx.info.name
    );
    // Exact on an IEEE device (lavapipe) where only the basic operations decide; elsewhere, and
    // with the colours rule, a pixel in 10,000 may sit on a threshold.
    if ctx.info.is_cpu() {
        assert_eq!(plain[0], 0, "the difference on an IEEE device, without his colours");
    }
    for [off, all] in [plain, with_colours] {
        assert!(off * 10_000 <= all, "{off} of {all} pixels differ");
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_person_mask_cuts_or_joins_on_the_device_as_on_the_cpu() {
    let ctx = context();
    let s = scene(96, 80, 5);
    let mut mask = Bitmask::new(96, 80);
    for y in 10..70 {
        mask.set_span(y, 30, 60);
    }
    let person = PersonArea { mask: Some(mask), ..s.person.clone() };
    for person_mask in [MaskUse::Within, MaskUse::Union, MaskUse::Only] {
        let cfg = SegmentConfig { person_mask, ..Default::default() };
        let mut dev = DeviceSegmenter::new(ctx.clone(), s.bg.clone(), &cfg, Output::Host).unwrap();
        let (mask, _) = dev.segment(&s.img, Some(&person)).unwrap();
        assert_eq!(mask, segment(&s.bg, &s.img, &cfg, Some(&person)), "{person_mask:?}");
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_picture_of_another_size_is_refused() {
    let ctx = context();
    let s = scene(64, 48, 1);
    let mut dev = DeviceSegmenter::new(ctx.clone(), s.bg.clone(), &SegmentConfig::default(), Output::Host).unwrap();
    let e = dev.segment(&RgbImage::new(48, 64), None).unwrap_err().to_string();
    assert!(e.contains("48x64") && e.contains("64x48"), "{e}");
    // The segmenter goes on after a refusal.
    assert!(dev.segment(&s.img, None).is_ok());
}

#[test]
fn the_scene_exercises_every_rule() {
    // Not a parity check: that the scenes above hold what the stages are there for, so that the
    // comparisons are not of empty masks.
    let s = scene(160, 120, 12);
    let cfg = SegmentConfig::default();
    let with = difference(&s.bg, &s.img, &cfg, Some(&s.person));
    let without_colours = difference(&s.bg, &s.img, &SegmentConfig { person_colours: 0.0, ..cfg }, Some(&s.person));
    assert!(
        with.count() > without_colours.count() + 20,
        "his colours call some pixels his: {} against {}",
        with.count(),
        without_colours.count()
    );
    let no_shadow_rule = difference(&s.bg, &s.img, &SegmentConfig { shadow: 1.0, ..cfg }, None);
    assert!(no_shadow_rule.count() > difference(&s.bg, &s.img, &cfg, None).count() + 100, "a shadow");
    let cleaned = clean(&with, &cfg);
    assert!(components::fill_holes(&cleaned, &s.person.his).count() > cleaned.count(), "a hole in his area");
    assert!(components::keep_large(&cleaned, cfg.min_component).count() < cleaned.count(), "specks and blobs go");
    let near = components::keep_large_near(&cleaned, 0.0, &s.person.his);
    assert!(near.count() < components::keep_large(&cleaned, 0.0).count(), "the floor away from him goes");
}

/// A take from its images tracked with the pictures segmented on the device (the silhouettes
/// never leaving it: `Backend::load_pictures`) gives the poses of the same take segmented on the
/// CPU, where the device's difference is exact (lavapipe, his colours' rule off): the masks are the
/// same, so is all else.
/// Without keypoints, with them (his area), and with person masks for some frames (taken as the
/// silhouette, the default, where there is one).
#[test]
fn a_take_segmented_on_the_device_tracks_as_one_segmented_on_the_cpu() {
    use vk_posetrack::body::{BodyDims, BodyModel};
    use vk_posetrack::capture::{Capture, LoadOptions, Source};
    use vk_posetrack::pso::PsoConfig;
    use vk_posetrack::segment::frame::SegmentOn;
    use vk_posetrack::track::Tracker;
    use vk_posetrack::vulkan::{EngineConfig, VulkanBackend};
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("cap");
    let synth = vk_posetrack::synth::SynthConfig {
        cameras: 3,
        width: 120,
        height: 96,
        frames: Some(0..6),
        images: true,
        keypoints: Some(Default::default()),
        ..Default::default()
    };
    vk_posetrack::synth::write_capture(&synth, &dir, |_, _| {}).unwrap();
    // Without his colours' rule, whose exp and pow are the driver's: the rest is IEEE on lavapipe,
    // so the silhouettes, and the poses, are the CPU's to the bit.
    let segment = SegmentConfig { person_colours: 0.0, ..Default::default() };
    let ctx = context();
    let cfg = PsoConfig { particles: 8, max_iterations: 6, ..Default::default() };
    let model = BodyModel::new(BodyDims::default(), 1);
    let ecfg = EngineConfig { batch: 4, raster_wg: 64, raster_projects: true, band_words: None, front_queue: false, readback: false };
    let keypoints = dir.join(vk_posetrack::synth::KEYPOINTS);
    for hints in ["none", "keypoints", "masks"] {
        if hints == "masks" {
            // Frame 5's masks beside its keypoints, as a detector's.
            for cam in &Capture::load(&dir, None).unwrap().cameras {
                let to = keypoints.join(format!("{}_mask", cam.name));
                std::fs::create_dir(&to).unwrap();
                let mut files: Vec<_> =
                    std::fs::read_dir(dir.join("silhouettes").join(&cam.name)).unwrap().map(|e| e.unwrap().path()).collect();
                files.sort();
                std::fs::copy(&files[5], to.join(files[5].file_name().unwrap())).unwrap();
            }
        }
        let person = (hints != "none").then(|| keypoints.clone());
        let opts = LoadOptions { source: Source::Images, person: person.clone(), segment, ..Default::default() };
        let load = || Capture::load_with(&dir, &opts).unwrap();
        let mut runs = Vec::new();
        let mut kept = Vec::new();
        for on in [SegmentOn::Device, SegmentOn::Cpu] {
            let capture = load();
            // Frame 5's masks kept, as the view check after tracking asks for its frames'.
            capture.silhouettes.segmenter().unwrap().0.keep((0..3).map(|c| (c, 5)));
            let mut b = VulkanBackend::with_context(ctx.clone(), &model, &capture.cameras, cfg, ecfg.clone()).unwrap();
            b.set_segment_on(on);
            assert_eq!(b.segment_on_device, on == SegmentOn::Device);
            let mut t = Tracker { backend: &mut b, skeleton: model.skeleton.clone(), cfg, levels: model.levels };
            let r = t.track(&capture, |_, _, _| {}).unwrap();
            // The first frames from nothing (`track::FIRST_WINDOW`) are segmented on the host:
            // their searches read the masks.
            assert_eq!(b.frames_segmented, if on == SegmentOn::Device { 2 } else { 0 }, "{on:?}: the frames after the first window");
            assert_eq!(b.frames_read_back, if on == SegmentOn::Device { 1 } else { 0 }, "{on:?}: frame 5, to be kept");
            runs.push(r.frames.iter().map(|f| (f.pose, f.fitness, f.iterations, f.cut.clone())).collect::<Vec<_>>());
            // The counts for the checks after tracking, and the kept masks, from the device's.
            let counts = capture.silhouettes.counts_known(5).expect("frame 5's counts, kept");
            kept.push(capture.views(5).unwrap().to_vec());
            assert_eq!(counts, kept.last().unwrap().iter().map(|m| m.count()).collect::<Vec<_>>(), "{hints}");
        }
        assert_eq!(kept[0], kept[1], "{hints}: the masks read back from the device are the CPU's");
        let capture = load();
        assert_eq!(runs[0].len(), 6);
        assert_eq!(runs[0], runs[1], "{hints}: the device's silhouettes are the CPU's, so are the poses");
        if hints == "masks" {
            let truth = Capture::load_with(&dir, &LoadOptions { source: Source::Masks, ..Default::default() }).unwrap();
            let kept = |m: &Bitmask| components::keep_large(m, SegmentConfig::default().min_component);
            let want: Vec<Bitmask> = truth.views(5).unwrap().iter().map(kept).collect();
            assert_eq!(capture.views(5).unwrap().to_vec(), want, "frame 5's silhouettes are its masks");
        }
    }
    assert_no_validation_messages(&ctx);
}
