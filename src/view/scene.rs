//! What the page is given: the run's frames, the cameras as the tracker projects with them, the
//! verdict's thresholds and, where there is one, the ground truth. One JSON object, read by
//! `viewer.js` under these names.

use crate::body::skeleton::{JOINT_NAMES, PARENT, TABLE3_JOINTS};
use crate::camera::Camera;
use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::record::{TrackResult, Verdict};
use serde::Serialize;
use std::collections::HashMap;

/// The page's data.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    pub title: String,
    pub commit: String,
    pub backend: String,
    pub fps: f64,
    pub verdict: Option<&'static str>,
    pub model_iou: Option<f64>,
    /// The verdict's IoU thresholds, which colour the timeline.
    pub good_iou: f64,
    pub failed_iou: f64,
    pub joint_names: Vec<&'static str>,
    /// Each joint's parent (-1 for the root).
    pub parents: Vec<i32>,
    /// The joints whose mean is the frame's error (the paper's Table 3).
    pub table3: Vec<usize>,
    pub cameras: Vec<SceneCamera>,
    /// Points nearer a camera than this are not projected (`camera::NEAR`, metres).
    pub near: f32,
    pub frames: Vec<SceneFrame>,
    pub has_truth: bool,
    /// Every how many frames a picture is kept (`pictures` of the frames that have one).
    pub picture_every: usize,
    /// Why there are no pictures, where there are none.
    pub no_pictures: Option<String>,
    /// The model's surface (`view::surface`), or why it is left out.
    pub surface: Option<SceneSurface>,
    pub no_surface: Option<String>,
}

/// A camera as `camera::Projector` holds it (rotation row-major), with its centre and its fit.
#[derive(Debug, Clone, Serialize)]
pub struct SceneCamera {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub rot: [f32; 9],
    pub trans: [f32; 3],
    pub f: [f32; 2],
    pub c: [f32; 2],
    pub skew: f32,
    pub dist: [f32; 5],
    pub fisheye: bool,
    pub centre: [f64; 3],
    /// The run's view check of this camera (`record::ViewFit`): mean IoU, frames cut, left out.
    pub fit_iou: Option<f64>,
    pub cut_frames: usize,
    pub left_out: usize,
    /// The size of its pictures in the page.
    pub picture_width: u32,
    pub picture_height: u32,
}

/// One frame of the run.
#[derive(Debug, Clone, Serialize)]
pub struct SceneFrame {
    pub name: String,
    pub joints: Vec<[f32; 3]>,
    pub fitness: f64,
    pub views: u32,
    pub carried: bool,
    pub recovered: bool,
    pub cut: Vec<u32>,
    /// The cameras whose silhouette was empty, where known (all frames of a capture of masks; the
    /// frames with pictures otherwise).
    pub empty: Option<Vec<u32>>,
    /// The model's IoU with each camera's silhouette (`None` where it was empty), on the frames
    /// with pictures.
    pub iou: Option<Vec<Option<f64>>>,
    /// The ground truth's joints and the error of each tracked one (cm), where there is a truth.
    pub truth: Option<Vec<[f32; 3]>>,
    pub error_cm: Option<Vec<f32>>,
    /// Per camera, its picture and the model's outline over it, on every `picture_every`-th frame.
    pub pictures: Option<Vec<ScenePicture>>,
    /// The posed cage (`view::surface`), where the page has the surface.
    pub cage: Option<String>,
}

/// What the page refines each frame's cage with (`body::Stencil`, rows as offsets into the
/// indices and weights) and the refined quads, counter-clockwise seen from outside.
#[derive(Debug, Clone, Serialize)]
pub struct SceneSurface {
    pub offsets: Vec<u32>,
    pub indices: Vec<u32>,
    pub weights: Vec<f32>,
    pub faces: Vec<[u32; 4]>,
    pub cage_vertices: usize,
    pub step: f32,
}

/// One camera's picture of a frame (`view::pictures` makes them).
#[derive(Debug, Clone, Serialize)]
pub struct ScenePicture {
    /// A `data:` URL of the picture, at the camera's `picture_width` x `picture_height`.
    pub src: String,
    /// The model's outline there: base64 of little-endian u16 pairs (x, y), one per pixel.
    pub outline: String,
}

impl Scene {
    /// The run's frames and the cameras (the capture's, where given; else none, and the page
    /// shows the skeleton alone).
    pub fn new(r: &TrackResult, capture: Option<&Capture>) -> Result<Scene> {
        let cameras = capture.map_or(&[][..], |c| &c.cameras[..]);
        let truth = capture.and_then(|c| c.ground_truth.as_ref());
        let truth_of: HashMap<&str, &crate::capture::TruthFrame> =
            truth.map_or_else(HashMap::new, |gt| gt.frames.iter().map(|f| (f.frame.as_str(), f)).collect());
        let fit = |name: &str| r.view_fit.as_ref().and_then(|v| v.iter().find(|f| f.camera == name));
        let mut frames = Vec::with_capacity(r.frames.len());
        for f in &r.frames {
            let t = match truth {
                Some(_) => Some(*truth_of.get(f.frame.as_str()).ok_or_else(|| {
                    Error::invalid(&capture.expect("a truth is a capture's").dir, format!("its ground truth has no frame `{}`", f.frame))
                })?),
                None => None,
            };
            let error_cm = t.map(|t| {
                f.joints
                    .iter()
                    .zip(&t.joints)
                    .map(|(a, b)| ((glam::Vec3::from(*a) - glam::Vec3::from(*b)).length() * 1e4).round() / 100.0)
                    .collect()
            });
            frames.push(SceneFrame {
                name: f.frame.clone(),
                joints: f.joints.iter().map(hundredth_mm).collect(),
                fitness: f.fitness,
                views: f.views,
                carried: f.carried,
                recovered: f.recovered,
                cut: f.cut.clone(),
                empty: None,
                iou: None,
                truth: t.map(|t| t.joints.iter().map(hundredth_mm).collect()),
                error_cm,
                pictures: None,
                cage: None,
            });
        }
        Ok(Scene {
            title: r.capture.clone(),
            commit: r.commit.clone(),
            backend: r.backend.clone(),
            fps: r.fps,
            verdict: r.verdict.map(|v| v.name()),
            model_iou: r.model_iou(),
            good_iou: Verdict::GOOD_IOU,
            failed_iou: Verdict::FAILED_IOU,
            joint_names: JOINT_NAMES.to_vec(),
            parents: PARENT.iter().map(|&p| if p == usize::MAX { -1 } else { p as i32 }).collect(),
            table3: TABLE3_JOINTS.to_vec(),
            cameras: cameras.iter().map(|c| scene_camera(c, fit(&c.name))).collect(),
            near: crate::camera::NEAR,
            frames,
            has_truth: truth.is_some(),
            picture_every: 1,
            no_pictures: None,
            surface: None,
            no_surface: None,
        })
    }
}

/// A joint to a hundredth of a millimetre, in fewer digits: at most a hundredth of a pixel off
/// at a metre from a camera of 2,000 pixels' focal length.
fn hundredth_mm(p: &[f32; 3]) -> [f32; 3] {
    p.map(|x| (x * 1e5).round() / 1e5)
}

fn scene_camera(c: &Camera, fit: Option<&crate::record::ViewFit>) -> SceneCamera {
    let p = c.projector();
    SceneCamera {
        name: c.name.clone(),
        width: c.width,
        height: c.height,
        rot: p.rot.transpose().to_cols_array(),
        trans: p.trans.to_array(),
        f: p.f.to_array(),
        c: p.c.to_array(),
        skew: p.skew,
        dist: p.dist,
        fisheye: p.fisheye,
        centre: c.centre().to_array(),
        fit_iou: fit.and_then(|f| f.iou),
        cut_frames: fit.map_or(0, |f| f.cut),
        left_out: fit.map_or(0, |f| f.left_out),
        picture_width: 0,
        picture_height: 0,
    }
}
