//! Silhouettes from camera videos (`videos/<camera>.<ext>`): the load decodes each video once,
//! streamed, to count its frames, to sample frames evenly across the whole clip for a background
//! from the recording itself (`BackgroundModel::from_recording`, without plates in
//! `background/<camera>/`), and to keep a few frames of the range asked for, which it segments to
//! check the camera. Tracking decodes and segments each frame once more (`segmented`), ahead of
//! the search.

use super::files::{background_model, check_size, BACKGROUND_SAMPLES, CHECK_FRAMES};
use crate::camera::Camera;
use crate::error::Result;
use crate::segment::person::PersonHints;
use crate::segment::{BackgroundModel, SegmentConfig};
use crate::video::Video;
use image::RgbImage;
use std::ops::Range;
use std::path::Path;

/// One camera's video as the load saw it: its background, the foreground pixels of the frames it
/// segmented to check it (source frame, count), its frame count and frame rate.
pub struct VideoScan {
    pub bg: BackgroundModel,
    pub checked: Vec<(usize, u64)>,
    pub frames: usize,
    pub fps: f64,
}

fn open_checked(path: &Path, cam: &Camera) -> Result<Video> {
    let v = Video::open(path)?;
    check_size(path, (v.width, v.height), cam)?;
    Ok(v)
}

/// Frames kept from a stream of unknown length, evenly spread over it: every `stride`th, the
/// stride doubling (and every other kept frame let go) whenever `cap` are held, so that between
/// `cap / 2` and `cap` frames cover all of it in one pass.
struct Spread {
    cap: usize,
    stride: usize,
    kept: Vec<(usize, RgbImage)>,
}

impl Spread {
    fn new(cap: usize) -> Spread {
        Spread { cap, stride: 1, kept: Vec::new() }
    }

    /// Offers the stream's `i`th frame, numbered `n` in the video.
    fn offer(&mut self, i: usize, n: usize, frame: &RgbImage) {
        if i % self.stride == 0 {
            self.kept.push((n, frame.clone()));
            if self.kept.len() == self.cap {
                self.stride *= 2;
                let first = self.kept[0].0;
                let stride = self.stride;
                self.kept.retain(|(k, _)| (k - first) % stride == 0);
            }
        }
    }
}

/// Decodes camera `cam`'s video at `path` once: its background (the plates in `dir`'s
/// `background/` by `cfg.background`, or one learnt from frames spread over the clip, leaving out
/// of each the person that `person` saw in it, by frame index), its frames counted, and a few
/// frames of `range` (all when `None`) segmented against the background to check the camera.
pub fn scan_video(
    dir: &Path,
    path: &Path,
    cam: &Camera,
    range: Option<Range<usize>>,
    cfg: &SegmentConfig,
    person: Option<&PersonHints>,
) -> Result<VideoScan> {
    let plates = super::files::uses_plates(dir, cam, cfg.background);
    let mut v = open_checked(path, cam)?;
    let fps = v.fps;
    let want = range.unwrap_or(0..usize::MAX);
    let (mut background, mut check, mut n) = (Spread::new(2 * BACKGROUND_SAMPLES), Spread::new(2 * CHECK_FRAMES), 0usize);
    while let Some(frame) = v.next_frame() {
        let frame = frame?;
        if !plates {
            background.offer(n, n, &frame);
        }
        if want.contains(&n) {
            check.offer(n - want.start, n, &frame);
        }
        n += 1;
    }
    let bg = if plates {
        background_model(dir, cam)?
    } else {
        let left_out = match person {
            Some(p) => {
                background.kept.iter().map(|(i, _)| p.left_out(*i as i64, cam.width, cam.height, cfg)).collect::<Result<Vec<_>>>()?
            }
            None => Vec::new(),
        };
        let frames: Vec<RgbImage> = background.kept.into_iter().map(|(_, f)| f).collect();
        BackgroundModel::from_recording(&frames, &left_out, cfg, path)?
    };
    let checked = check
        .kept
        .iter()
        .map(|(k, frame)| {
            let area = person.map(|p| p.person(*k as i64, cam.width, cam.height, cfg)).transpose()?.flatten();
            Ok((*k, crate::segment::segment(&bg, frame, cfg, area.as_ref()).count()))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(VideoScan { bg, checked, frames: n, fps })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spread_covers_a_stream_of_any_length_evenly() {
        let frame = RgbImage::new(1, 1);
        for len in [1usize, 3, 8, 9, 100, 1000] {
            let mut s = Spread::new(8);
            (0..len).for_each(|i| s.offer(i, i + 10, &frame));
            let kept: Vec<usize> = s.kept.iter().map(|(n, _)| *n).collect();
            assert!(kept.len() >= len.min(4) && kept.len() < 8, "{len}: {kept:?}");
            assert_eq!(kept[0], 10, "the first frame is always kept");
            let gaps: Vec<usize> = kept.windows(2).map(|w| w[1] - w[0]).collect();
            assert!(gaps.iter().all(|&g| g == s.stride), "{len}: evenly spread, {kept:?}");
            assert!(kept.last().unwrap() + s.stride >= len + 10, "{len}: reaching the end, {kept:?}");
        }
    }
}
