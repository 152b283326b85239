//! The viewer of a run: one self-contained HTML page (its script, its styles and the run's data
//! inside it; no network, no server) that plays the tracked skeleton and the model's surface in
//! the world with the floor and the cameras, the per-frame evidence on a timeline (fitness, IoU per camera, views cut or
//! empty, frames searched again or carried), the selected camera's picture with the model's
//! outline and the projected skeleton over it, and, for a synthetic capture, the true skeleton
//! and the error per joint over time.
//!
//! The page draws with the browser's Canvas 2D, by hand, not with a WebGL library: the scene is
//! a few hundred line segments a frame (bones, floor grid, frusta), which Canvas draws in well
//! under a millisecond; three.js would add some 700 kB to every file and its own camera model, and
//! WebGL needs a GPU (or a software fallback that Chromium no longer enables by itself) where
//! Canvas 2D works on any machine, the CI's headless browser included. The page's projection of
//! a joint into a camera is the tracker's (`camera::Projector::project`, distortion included),
//! so that its drawings can be checked against the run's numbers (`tests/viewer.rs`).
//!
//! [`build`] makes the page from what is loaded; `take::view` loads a run from disk for it, and
//! a take writes it into its output set where asked.

mod page;
mod pictures;
mod scene;
mod surface;

pub use page::{index_page, IndexRow};
pub use scene::Scene;

use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::record::TrackResult;

/// How the pictures go into the page.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewOptions {
    /// The longer side the camera pictures are shrunk to (pixels; never enlarged).
    pub picture_size: u32,
    /// Their JPEG quality (1 to 100).
    pub quality: u8,
    /// Every how many frames a picture is kept; `None`: every frame, or fewer where the pictures
    /// would pass `budget_mb`.
    pub every: Option<usize>,
    /// The pictures' share of the page, in megabytes, that `every` is chosen to stay under.
    pub budget_mb: f64,
}

impl Default for ViewOptions {
    fn default() -> Self {
        // 480 pixels on the longer side show a limb's outline in a camera of the paper's rig or
        // of a 1080p video; at quality 70 a frame of the Pose2Sim demo's videos is some 20 kB,
        // so that 100 frames of 4 cameras stay under the issue's 25 MB (BENCHMARKS.md, "The
        // viewer").
        ViewOptions { picture_size: 480, quality: 70, every: None, budget_mb: 20.0 }
    }
}

impl ViewOptions {
    /// The picture's longer side, pixels: a thumbnail's to a 4K frame's.
    pub const PICTURE_SIZE: (f64, f64) = (16.0, 4096.0);
    /// JPEG's quality scale.
    pub const QUALITY: (f64, f64) = (1.0, 100.0);
    /// The pictures' budget, megabytes: a kilobyte to what no browser opens.
    pub const BUDGET_MB: (f64, f64) = (1e-3, 10_000.0);

    /// Checks the numbers before any work (`limits::check`, naming the flag).
    pub fn check(&self) -> Result<()> {
        let flag =
            |name: &str, value: f64, range| crate::limits::check(value, range).map(drop).map_err(|e| Error::Usage(format!("`{name}` {e}")));
        flag("picture-size", self.picture_size as f64, Self::PICTURE_SIZE)?;
        flag("picture-quality", self.quality as f64, Self::QUALITY)?;
        flag("picture-budget", self.budget_mb, Self::BUDGET_MB)?;
        match self.every {
            Some(0) => Err(Error::Usage("`picture-every` 0: a picture every 1 frame or more".into())),
            _ => Ok(()),
        }
    }
}

/// A page made by [`build`], with what it holds.
pub struct Page {
    pub html: Vec<u8>,
    /// Frames with a picture per camera, and every how many frames they are.
    pub picture_frames: usize,
    pub every: usize,
    /// The pictures' bytes in the page (base64 as they are there), and what a minute of the take
    /// would take at this spacing.
    pub picture_bytes: usize,
    pub bytes_per_minute: f64,
    /// Why the page has no camera pictures, or no model surface, where it has none.
    pub no_pictures: Option<String>,
    pub no_surface: Option<String>,
}

/// The viewer page of `result`, with `capture` (its frames found by name, its cameras the ones the
/// run tracked with) for the pictures, the IoU per camera and the ground truth, where given.
pub fn build(result: &TrackResult, capture: Option<&Capture>, opts: &ViewOptions) -> Result<Page> {
    opts.check()?;
    let mut scene = Scene::new(result, capture)?;
    let mut page = Page {
        html: Vec::new(),
        picture_frames: 0,
        every: 1,
        picture_bytes: 0,
        bytes_per_minute: 0.0,
        no_pictures: None,
        no_surface: None,
    };
    let model = result.body.map(|dims| crate::body::BodyModel::new(dims, result.levels));
    scene.no_surface = match &model {
        Some(m) => surface::add(&mut scene, result, m),
        None => Some("the run records no body".into()),
    };
    match (capture, &model) {
        (None, _) => page.no_pictures = Some("no capture given".into()),
        (Some(_), None) => page.no_pictures = Some("the run records no body, so its model cannot be drawn".into()),
        (Some(cap), Some(model)) => {
            let p = pictures::add(&mut scene, result, cap, model, opts)?;
            page.picture_frames = p.frames;
            page.every = p.every;
            page.picture_bytes = p.bytes;
            page.bytes_per_minute = p.bytes as f64 / p.frames.max(1) as f64 * result.fps * 60.0 / p.every as f64;
        }
    }
    scene.no_pictures = page.no_pictures.clone();
    page.no_surface = scene.no_surface.clone();
    page.html = page::html(&scene)?;
    Ok(page)
}
