//! Synthetic captures: a studio rig like the paper's, a motion (built in or from a BVH file)
//! retargeted onto the body model, silhouettes rendered by the CPU rasteriser from a finer model
//! than the tracker uses, plus optional silhouette noise, and the ground truth.

pub mod bvh;
pub mod images;
pub mod keypoints;
pub mod noise;
pub mod retarget;

use crate::body::skeleton::{Pose, JOINT_NAMES};
use crate::body::{BodyDims, BodyModel, DEFAULT_LEVELS};
use crate::camera::{calibration, Camera};
use crate::capture::{Capture, GroundTruth, TruthFrame};
use crate::cpu::CpuBackend;
use crate::error::{Error, Result};
use crate::pso::PsoConfig;
use glam::DVec3;
use std::path::{Path, PathBuf};

/// The built-in motion: two walking steps (DeepMimic, see src/synth/NOTICE.md).
pub const BUILTIN_WALK: &str = include_str!("deepmimic_walk.bvh");

/// Where a motion comes from.
#[derive(Debug, Clone)]
pub enum Motion {
    Builtin,
    File(PathBuf),
}

impl Motion {
    pub fn parse(s: &str) -> Motion {
        if s == "builtin" || s == "walk" {
            Motion::Builtin
        } else {
            Motion::File(PathBuf::from(s))
        }
    }
    /// The clip's name for reports: `builtin walk` or the file's path.
    pub fn describe(&self) -> String {
        match self {
            Motion::Builtin => "builtin walk".into(),
            Motion::File(p) => p.display().to_string(),
        }
    }
    fn load(&self) -> Result<(bvh::Bvh, PathBuf)> {
        match self {
            Motion::Builtin => Ok((bvh::Bvh::parse(BUILTIN_WALK, Path::new("builtin walk"))?, PathBuf::from("builtin walk"))),
            Motion::File(p) => Ok((bvh::Bvh::load(p)?, p.clone())),
        }
    }
}

/// The folder of a synthetic capture's keypoints (`track --keypoints CAPTURE/keypoints`).
pub const KEYPOINTS: &str = "keypoints";

/// Settings of a synthetic capture.
#[derive(Debug, Clone)]
pub struct SynthConfig {
    pub motion: Motion,
    pub cameras: usize,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    /// Frame range of the resampled motion (all frames if `None`).
    pub frames: Option<std::ops::Range<usize>>,
    /// Probability that a pixel on the silhouette's boundary flips (see [`noise`]).
    pub noise: f32,
    /// Subdivision levels of the model that renders the silhouettes.
    pub levels: u32,
    pub body: BodyDims,
    pub seed: u32,
    /// Also write camera images (`images/<camera>/<frame>.jpg`) and background plates
    /// (`background/<camera>/plate_<k>.jpg`), see [`images`].
    pub images: bool,
    /// Also make 2-D keypoints of the ground truth with these faults ([`keypoints`]): written as
    /// `keypoints/<camera>_json/<camera>_<frame>.json`, held by a capture filmed in memory.
    pub keypoints: Option<keypoints::KeypointNoise>,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            motion: Motion::Builtin,
            cameras: 10,
            width: 720,
            height: 576,
            fps: 25.0,
            frames: None,
            noise: 0.2,
            levels: DEFAULT_LEVELS + 1,
            body: BodyDims::default(),
            seed: 1,
            images: false,
            keypoints: None,
        }
    }
}

/// The paper's kind of studio: `n` cameras on a circle of 4.5 m around the capture area, at
/// alternating heights, looking at the middle of the body; focal length scaled with the width so
/// that the framing does not depend on the resolution.
pub fn studio_rig(n: usize, width: u32, height: u32) -> Vec<Camera> {
    let f = 800.0 * width as f64 / 720.0;
    (0..n)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / n as f64 + 0.3;
            let h = if i % 2 == 0 { 1.7 } else { 2.6 };
            let eye = DVec3::new(4.5 * a.cos(), 4.5 * a.sin(), h);
            Camera::look_at(&format!("cam_{:02}", i + 1), width, height, f, eye, DVec3::new(0.0, 0.0, 0.95))
        })
        .collect()
}

/// The largest rig `synth` films: cameras, and pixels a side (a 10-view capture at 8192x8192 is
/// 80 MB of masks per frame).
pub const MAX_CAMERAS: usize = 64;
pub const MAX_SIDE: u32 = 8192;
/// The longest motion it resamples, in seconds (frame rates: `limits::FPS`).
pub const MAX_SECONDS: f64 = 3600.0;
/// The finest rendering model (level 4 is what `bench --levels-table` compares against).
pub const MAX_LEVELS: u32 = 4;
/// The most memory the studio backgrounds of `--images` may hold (one RGB f32 picture per
/// camera, kept for the whole capture): 64 cameras at 8192x8192 would need 48 GiB, and the
/// allocation failed with an abort, not an error.
pub const MAX_STUDIO_BYTES: u64 = 4 << 30;

/// Checks the sizes of `cfg` against the limits above, and its noise and faults.
fn check_limits(cfg: &SynthConfig) -> Result<()> {
    if cfg.cameras == 0 || cfg.cameras > MAX_CAMERAS {
        return Err(Error::Usage(format!("`cameras` {}: need 1 to {MAX_CAMERAS}", cfg.cameras)));
    }
    if !(16..=MAX_SIDE).contains(&cfg.width) || !(16..=MAX_SIDE).contains(&cfg.height) {
        return Err(Error::Usage(format!("{}x{} pixels: each side must be 16 to {MAX_SIDE}", cfg.width, cfg.height)));
    }
    crate::limits::fps(cfg.fps).map_err(|e| Error::Usage(format!("`fps` {e}")))?;
    if !(0.0..=1.0).contains(&cfg.noise) {
        return Err(Error::Usage(format!("`noise` {}: must be within 0..1", cfg.noise)));
    }
    let studio = cfg.cameras as u64 * u64::from(cfg.width) * u64::from(cfg.height) * 12;
    if cfg.images && studio > MAX_STUDIO_BYTES {
        return Err(Error::Usage(format!(
            "`images` of {} cameras at {}x{} need {:.1} GiB of studio backgrounds, more than the {} GiB allowed: fewer cameras or pixels",
            cfg.cameras,
            cfg.width,
            cfg.height,
            studio as f64 / (1u64 << 30) as f64,
            MAX_STUDIO_BYTES >> 30
        )));
    }
    if cfg.levels > MAX_LEVELS {
        return Err(Error::Usage(format!("`levels` {}: at most {MAX_LEVELS}", cfg.levels)));
    }
    if let Some(k) = &cfg.keypoints {
        k.validate().map_err(Error::Usage)?;
    }
    Ok(())
}

/// The poses of a synthetic capture (retargeted, resampled, cut to the frame range).
pub fn motion_poses(cfg: &SynthConfig) -> Result<Vec<Pose>> {
    Ok(motion(cfg)?.0)
}

/// [`motion_poses`], and how many DOF values of the clip had to be clamped into their bounds.
pub fn motion(cfg: &SynthConfig) -> Result<(Vec<Pose>, usize)> {
    check_limits(cfg)?;
    let (clip, path) = cfg.motion.load()?;
    let seconds = clip.frame_time * clip.frames.len() as f64;
    if seconds > MAX_SECONDS {
        return Err(Error::invalid(&path, format!("a motion of {seconds:.0} s (Frame Time x Frames): at most {MAX_SECONDS} s")));
    }
    let skel = crate::body::Skeleton::new(cfg.body);
    let (poses, clamped) = retarget::retarget(&clip, &skel, &path)?;
    let poses = retarget::resample(&poses, 1.0 / clip.frame_time, cfg.fps);
    let range = cfg.frames.clone().unwrap_or(0..poses.len());
    if range.start >= range.end || range.end > poses.len() {
        return Err(Error::Usage(format!(
            "frames {}..{} outside the motion's {} frames at {} fps",
            range.start,
            range.end,
            poses.len(),
            cfg.fps
        )));
    }
    Ok((poses[range].to_vec(), clamped))
}

/// Writes a capture to `out`, which must not exist yet. Everything is written into a temporary
/// sibling folder that is renamed into place at the end, so a failure leaves nothing behind.
/// Returns the number of frames and of DOF values clamped into their bounds while retargeting.
pub fn write_capture(cfg: &SynthConfig, out: &Path, mut progress: impl FnMut(usize, usize)) -> Result<(usize, usize)> {
    if out.exists() {
        return Err(Error::invalid(out, "already exists; synth writes a new capture folder and never overwrites one"));
    }
    check_limits(cfg)?;
    let (poses, clamped) = motion(cfg)?;
    let cams = studio_rig(cfg.cameras, cfg.width, cfg.height);
    let tmp = crate::partial::Partial::beside(out)?;
    write_into(cfg, &poses, &cams, tmp.path(), &mut progress)?;
    tmp.persist(out)?;
    Ok((poses.len(), clamped))
}

/// What a camera of the synthetic rig observes of frame `f` in view `v`: the rendered mask with
/// boundary noise (seeded per frame and view, so a capture filmed in memory and one written to disk
/// are the same). A subject outside the view is an error.
fn observe(cfg: &SynthConfig, f: usize, v: usize, cam: &Camera, mask: &mut crate::silhouette::Bitmask) -> Result<()> {
    noise::boundary_noise(mask, cfg.noise, crate::pso::rng::stream_seed(cfg.seed, f as u32, 1000, v as u32, 0));
    if mask.count() == 0 {
        return Err(Error::Usage(format!("frame {f}: the subject is outside camera {}; choose other frames", cam.name)));
    }
    Ok(())
}

/// A synthetic capture of masks held in memory, without images: the same silhouettes and ground
/// truth that [`write_capture`] writes (for the accuracy suite, which films every clip it tracks).
pub fn film(cfg: &SynthConfig) -> Result<Capture> {
    use rayon::prelude::*;
    let (poses, _) = motion(cfg)?;
    let cams = studio_rig(cfg.cameras, cfg.width, cfg.height);
    let model = BodyModel::new(cfg.body, cfg.levels);
    let skel = model.skeleton.clone();
    let render = CpuBackend::new(model, &cams, PsoConfig::default());
    let silhouettes = poses
        .par_iter()
        .enumerate()
        .map(|(f, pose)| {
            let mut views = render.render(pose);
            for (v, (mask, cam)) in views.iter_mut().zip(&cams).enumerate() {
                observe(cfg, f, v, cam, mask)?;
            }
            Ok(views)
        })
        .collect::<Result<Vec<_>>>()?;
    let mut capture = Capture::from_masks(cams, silhouettes);
    capture.frame_names = (0..poses.len()).map(|f| format!("{f:06}")).collect();
    let frames = poses
        .iter()
        .zip(&capture.frame_names)
        .map(|(pose, name)| TruthFrame {
            frame: name.clone(),
            pose: *pose,
            joints: skel.joints(pose).iter().map(|j| j.to_array()).collect(),
        })
        .collect();
    if let Some(noise) = cfg.keypoints {
        let frames = poses
            .iter()
            .enumerate()
            .map(|(f, pose)| {
                let joints = skel.joints(pose);
                capture
                    .cameras
                    .iter()
                    .enumerate()
                    .map(|(v, cam)| {
                        let values = keypoints::detect(cam, &joints, noise, keypoints::seed(cfg.seed, f, v));
                        crate::keypoints::read::person(&values).map(|p| p.1).map_err(Error::Usage)
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        capture.keypoints = Some(std::sync::Arc::new(crate::keypoints::Keypoints { frames }));
    }
    capture.ground_truth = Some(GroundTruth { fps: cfg.fps, joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(), frames });
    capture.dir = PathBuf::from(format!("{} (filmed in memory)", cfg.motion.describe()));
    Ok(capture)
}

fn write_into(cfg: &SynthConfig, poses: &[Pose], cams: &[Camera], dir: &Path, progress: &mut impl FnMut(usize, usize)) -> Result<()> {
    let mkdir = |p: &Path| std::fs::create_dir_all(p).map_err(|e| Error::io(p, e));
    let write = |p: &Path, bytes: &[u8]| std::fs::write(p, bytes).map_err(|e| Error::io(p, e));
    mkdir(dir)?;
    calibration::save(&dir.join("calibration.toml"), cams)?;
    let model = BodyModel::new(cfg.body, cfg.levels);
    let skel = model.skeleton.clone();
    let render = CpuBackend::new(model, cams, PsoConfig::default());
    let studios: Vec<Vec<[f32; 3]>> =
        if cfg.images { (0..cams.len()).map(|v| images::studio(v, cfg.width, cfg.height)).collect() } else { vec![] };
    for (v, c) in cams.iter().enumerate() {
        mkdir(&dir.join("silhouettes").join(&c.name))?;
        if cfg.keypoints.is_some() {
            mkdir(&dir.join(KEYPOINTS).join(format!("{}_json", c.name)))?;
        }
        if cfg.images {
            mkdir(&dir.join("images").join(&c.name))?;
            let pdir = dir.join("background").join(&c.name);
            mkdir(&pdir)?;
            for k in 0..images::PLATES {
                let img = images::plate(
                    &studios[v],
                    cfg.width,
                    cfg.height,
                    crate::pso::rng::stream_seed(cfg.seed, u32::MAX, 1001, v as u32, k as u32),
                );
                write(&pdir.join(format!("plate_{k}.jpg")), &images::jpeg_bytes(&img))?;
            }
        }
    }
    let mut truth = GroundTruth { fps: cfg.fps, joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(), frames: Vec::new() };
    for (f, pose) in poses.iter().enumerate() {
        let name = format!("{f:06}");
        let joints = skel.joints(pose);
        for (v, (mut mask, cam)) in render.render(pose).into_iter().zip(cams).enumerate() {
            if cfg.images {
                let seed = crate::pso::rng::stream_seed(cfg.seed, f as u32, 1001, v as u32, 0);
                let img = images::render(&studios[v], cam, &mask, &joints, images::Light::at(f), seed);
                write(&dir.join("images").join(&cam.name).join(format!("{name}.jpg")), &images::jpeg_bytes(&img))?;
            }
            if let Some(noise) = cfg.keypoints {
                let values = keypoints::detect(cam, &joints, noise, keypoints::seed(cfg.seed, f, v));
                let file = dir.join(KEYPOINTS).join(format!("{}_json", cam.name)).join(format!("{}_{name}.json", cam.name));
                write(&file, keypoints::json(&values).as_bytes())?;
            }
            observe(cfg, f, v, cam, &mut mask)?;
            write(&dir.join("silhouettes").join(&cam.name).join(format!("{name}.png")), &mask.to_png_bytes())?;
        }
        truth.frames.push(TruthFrame { frame: name, pose: *pose, joints: joints.iter().map(|j| j.to_array()).collect() });
        progress(f + 1, poses.len());
    }
    let gt = serde_json::to_vec_pretty(&truth).expect("ground truth serialises");
    let p = dir.join("ground_truth.json");
    std::fs::write(&p, gt).map_err(|e| Error::io(&p, e))?;
    let body = dir.join("body.toml");
    std::fs::write(&body, cfg.body.to_toml_string()).map_err(|e| Error::io(&body, e))
}
