//! Silhouettes segmented when a frame is asked for, from a capture's camera images or videos, so
//! that a take costs memory for one frame, not for the take: the masks are not kept, only each
//! one's count of foreground pixels, as it is made. Loading segments a few frames of each camera
//! to check it; tracking segments each frame once, a frame or two ahead of the search
//! (`Capture::for_each_frame`).
//!
//! A video is read forwards by one decoder per camera, as tracking asks for frames in order; a
//! frame before the decoder's position starts that camera's decoder again from the beginning.

use super::files::check_size;
use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::segment::frame::{Picture, PictureFrame};
use crate::segment::person::{PersonArea, PersonHints};
use crate::segment::{BackgroundModel, SegmentConfig};
use crate::silhouette::Bitmask;
use crate::video::Video;
use image::RgbImage;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// What segments each camera's frames: its background, its frames' source, the settings.
pub struct Segmenter {
    cams: Vec<CameraFrames>,
    cfg: SegmentConfig,
    /// The foreground pixels of each (camera, source frame) segmented so far: a few bytes a
    /// frame, for the checks after tracking.
    counts: Mutex<HashMap<(usize, usize), u64>>,
    /// The (camera, source frame) pairs whose masks are kept once made ([`Segmenter::keep`]),
    /// and those made so far.
    kept: Mutex<HashMap<(usize, usize), Option<Bitmask>>>,
}

/// One camera's frames, numbered from the source's first (image files in order, or the video's),
/// and the detections of the person in them, if any.
pub(crate) struct CameraFrames {
    cam: Camera,
    bg: Arc<BackgroundModel>,
    from: FrameSource,
    person: Option<PersonHints>,
}

enum FrameSource {
    Images(Vec<PathBuf>),
    // Boxed: an open decoder is large, and the image files' variant holds only a list.
    Video { path: PathBuf, cursor: Mutex<Option<Box<Cursor>>> },
}

/// An open decoder, the number of the frame it gives next, and the last frame it gave (asked for
/// twice in a row: to segment, then to draw an overlay on).
struct Cursor {
    video: Video,
    next: usize,
    last: Option<(usize, Arc<RgbImage>)>,
}

impl CameraFrames {
    /// Camera `cam`'s image files, frame `n` the `n`th.
    pub(crate) fn images(cam: Camera, bg: BackgroundModel, files: Vec<PathBuf>, person: Option<PersonHints>) -> CameraFrames {
        CameraFrames { cam, bg: Arc::new(bg), from: FrameSource::Images(files), person }
    }

    /// Camera `cam`'s video.
    pub(crate) fn video(cam: Camera, bg: BackgroundModel, path: PathBuf, person: Option<PersonHints>) -> CameraFrames {
        CameraFrames { cam, bg: Arc::new(bg), from: FrameSource::Video { path, cursor: Mutex::new(None) }, person }
    }

    /// Where the detector saw the person in frame `n`, as `cfg` draws it (`None` without
    /// detections for it). An image's keypoint file is the one of its name's last number, as for
    /// the background; a video's frame is its index.
    fn person(&self, n: usize, cfg: &crate::segment::SegmentConfig) -> Result<Option<PersonArea>> {
        let Some(hints) = &self.person else { return Ok(None) };
        let number = match &self.from {
            FrameSource::Images(files) => match files.get(n).and_then(|p| crate::keypoints::read::file_number(p)) {
                Some(k) => k,
                None => return Ok(None),
            },
            FrameSource::Video { .. } => n as i64,
        };
        hints.person(number, self.cam.width, self.cam.height, cfg)
    }

    /// The camera's picture `n`, checked against its calibrated size.
    fn picture(&self, n: usize) -> Result<Arc<RgbImage>> {
        match &self.from {
            FrameSource::Images(files) => {
                let path = files.get(n).ok_or_else(|| Error::Usage(format!("camera `{}`: no image {n}", self.cam.name)))?;
                let img = crate::segment::load_rgb(path)?;
                check_size(path, img.dimensions(), &self.cam)?;
                Ok(Arc::new(img))
            }
            FrameSource::Video { path, cursor } => {
                // A poisoned lock means a decoder panicked mid-frame: drop it, to start again.
                let mut cur = cursor.lock().unwrap_or_else(|p| {
                    let mut g = p.into_inner();
                    *g = None;
                    g
                });
                if let Some((k, img)) = cur.as_ref().and_then(|c| c.last.clone()) {
                    if k == n {
                        return Ok(img);
                    }
                }
                if !cur.as_ref().is_some_and(|c| c.next <= n) {
                    *cur = None;
                    let video = Video::open(path)?;
                    check_size(path, (video.width, video.height), &self.cam)?;
                    *cur = Some(Box::new(Cursor { video, next: 0, last: None }));
                }
                let c = cur.as_mut().expect("opened above");
                loop {
                    let frame = match c.video.next_frame() {
                        Some(f) => f?,
                        None => {
                            return Err(Error::invalid(path, format!("the video ends before frame {n} (changed since it was loaded?)")))
                        }
                    };
                    c.next += 1;
                    if c.next > n {
                        let frame = Arc::new(frame);
                        c.last = Some((n, frame.clone()));
                        return Ok(frame);
                    }
                }
            }
        }
    }
}

impl Segmenter {
    pub(crate) fn new(cams: Vec<CameraFrames>, cfg: SegmentConfig) -> Segmenter {
        Segmenter { cams, cfg, counts: Mutex::new(HashMap::new()), kept: Mutex::new(HashMap::new()) }
    }

    /// Camera `c`'s source frame `n`, segmented (with the person's detected area, where there
    /// are keypoints); its count of foreground pixels is kept.
    pub fn view(&self, c: usize, n: usize) -> Result<Bitmask> {
        if let Some(Some(m)) = self.kept.lock().unwrap_or_else(|p| p.into_inner()).get(&(c, n)) {
            return Ok(m.clone());
        }
        let cam = &self.cams[c];
        let person = cam.person(n, &self.cfg)?;
        let m = crate::segment::segment(&cam.bg, &*cam.picture(n)?, &self.cfg, person.as_ref());
        self.counts.lock().unwrap_or_else(|p| p.into_inner()).insert((c, n), m.count());
        if let Some(slot) = self.kept.lock().unwrap_or_else(|p| p.into_inner()).get_mut(&(c, n)) {
            *slot = Some(m.clone());
        }
        Ok(m)
    }

    /// The pictures of source frames `sources` (one per camera), with the person's area in each,
    /// for a backend that segments them itself ([`crate::backend::Backend::load_pictures`]);
    /// [`Segmenter::counted`] then keeps what it made of them.
    pub fn pictures(&self, sources: &[usize]) -> Result<PictureFrame> {
        use rayon::prelude::*;
        let pictures = self
            .cams
            .par_iter()
            .zip(sources)
            .map(|(cam, &n)| {
                let person = cam.person(n, &self.cfg)?;
                Ok(match crate::segment::from_mask(&self.cfg, person.as_ref()) {
                    Some(m) => Picture::Silhouette(m),
                    None => {
                        let img = cam.picture(n)?;
                        Picture::Image { gain: crate::segment::lighting_gain(&cam.bg, &img), img, person }
                    }
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(PictureFrame { pictures, backgrounds: self.cams.iter().map(|c| c.bg.clone()).collect(), cfg: self.cfg })
    }

    /// Keeps `counts` (one per camera) as the foreground pixels of source frames `sources`, and
    /// their masks (`masks()`, called only where one of them is to be kept: [`Segmenter::keep`]).
    pub fn counted(
        &self,
        sources: &[usize],
        counts: impl Iterator<Item = u64>,
        masks: impl FnOnce() -> Result<Vec<Bitmask>>,
    ) -> Result<()> {
        let mut known = self.counts.lock().unwrap_or_else(|p| p.into_inner());
        for ((c, &n), k) in sources.iter().enumerate().zip(counts) {
            known.insert((c, n), k);
        }
        drop(known);
        let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        if sources.iter().enumerate().any(|(c, &n)| kept.get(&(c, n)).is_some_and(Option::is_none)) {
            for ((c, &n), m) in sources.iter().enumerate().zip(masks()?) {
                if let Some(slot) = kept.get_mut(&(c, n)) {
                    *slot = Some(m);
                }
            }
        }
        Ok(())
    }

    /// Keeps the masks of these (camera, source frame) pairs once they are made: a bounded set
    /// (the view check's frames), so memory stays flat with the take.
    pub fn keep(&self, pairs: impl Iterator<Item = (usize, usize)>) {
        let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        for p in pairs {
            kept.entry(p).or_insert(None);
        }
    }

    /// The foreground pixels of camera `c`'s source frame `n`, where it was segmented already.
    pub fn count(&self, c: usize, n: usize) -> Option<u64> {
        self.counts.lock().unwrap_or_else(|p| p.into_inner()).get(&(c, n)).copied()
    }

    /// Camera `c`'s source frame `n` itself (what an overlay is drawn on).
    pub fn picture(&self, c: usize, n: usize) -> Result<Arc<RgbImage>> {
        self.cams[c].picture(n)
    }

    pub fn cameras(&self) -> usize {
        self.cams.len()
    }
}

impl std::fmt::Debug for Segmenter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kinds: Vec<&str> = self
            .cams
            .iter()
            .map(|c| match c.from {
                FrameSource::Images(_) => "images",
                FrameSource::Video { .. } => "video",
            })
            .collect();
        f.debug_struct("Segmenter").field("sources", &kinds).field("cfg", &self.cfg).finish()
    }
}
