//! Silhouettes from camera videos (`videos/<camera>.<ext>`): each video is decoded twice, streamed
//! both times. Without plates (`background/<camera>/`) the first pass samples frames evenly across
//! the whole clip for a background from the recording itself (`BackgroundModel::from_recording`);
//! the second segments the frames asked for against it, to count and check them (tracking
//! segments them again, `segmented`). Only the counts stay in memory.

use super::files::{background_model, check_size, BACKGROUND_SAMPLES};
use crate::camera::Camera;
use crate::error::Result;
use crate::segment::person::PersonHints;
use crate::segment::{BackgroundModel, SegmentConfig};
use crate::video::Video;
use std::ops::Range;
use std::path::Path;

/// One camera's background, the foreground pixels of its masks for the frames in `range` (all
/// when `None`), its frame count and frame rate.
pub struct VideoCounts {
    pub bg: BackgroundModel,
    pub counts: Vec<u64>,
    pub frames: usize,
    pub fps: f64,
}

fn open_checked(path: &Path, cam: &Camera) -> Result<Video> {
    let v = Video::open(path)?;
    check_size(path, (v.width, v.height), cam)?;
    Ok(v)
}

/// The background of `cam` from its video, by `cfg.background`, over frames sampled evenly across the clip
/// (the sampling stride doubles as the clip goes on, so the samples cover all of it in one
/// streamed pass), leaving out of each the person that `person` saw in it (by frame index); also
/// the number of frames.
pub fn background_from_video(
    path: &Path,
    cam: &Camera,
    cfg: &SegmentConfig,
    person: Option<&PersonHints>,
) -> Result<(BackgroundModel, usize)> {
    let mut v = open_checked(path, cam)?;
    let (mut kept, mut stride, mut n) = (Vec::new(), 1usize, 0usize);
    while let Some(frame) = v.next_frame() {
        let frame = frame?;
        if n % stride == 0 {
            kept.push((n, frame));
            if kept.len() == 2 * BACKGROUND_SAMPLES {
                stride *= 2;
                kept.retain(|(i, _)| i % stride == 0);
            }
        }
        n += 1;
    }
    let left_out = match person {
        Some(p) => kept.iter().map(|(i, _)| p.left_out(*i as i64, cam.width, cam.height, cfg)).collect::<Result<Vec<_>>>()?,
        None => Vec::new(),
    };
    let frames: Vec<_> = kept.into_iter().map(|(_, f)| f).collect();
    Ok((BackgroundModel::from_recording(&frames, &left_out, cfg, path)?, n))
}

/// Decodes camera `cam`'s video at `path` and segments the frames in `range` against the plates
/// in `dir`'s `background/`, or against a background from the video itself when it has none
/// (with the person `person` saw left out of it).
pub fn video_counts(
    dir: &Path,
    path: &Path,
    cam: &Camera,
    range: Option<Range<usize>>,
    cfg: &SegmentConfig,
    person: Option<&PersonHints>,
) -> Result<VideoCounts> {
    let (bg, total) = if super::files::uses_plates(dir, cam, cfg.background) {
        (background_model(dir, cam)?, None)
    } else {
        let (bg, n) = background_from_video(path, cam, cfg, person)?;
        (bg, Some(n))
    };
    let mut v = open_checked(path, cam)?;
    let fps = v.fps;
    let want = range.clone().unwrap_or(0..usize::MAX);
    let (mut counts, mut n) = (Vec::new(), 0usize);
    while n < want.end {
        let Some(frame) = v.next_frame() else { break };
        let frame = frame?;
        if n >= want.start {
            let area = person.map(|p| p.person(n as i64, cam.width, cam.height, cfg)).transpose()?.flatten();
            counts.push(crate::segment::segment(&bg, &frame, cfg, area.as_ref()).count());
        }
        n += 1;
    }
    // The first pass counted every frame; without it, count the rest only when a range was asked for.
    let frames = match total {
        Some(t) => t,
        None if range.is_some() => {
            while let Some(f) = v.next_frame() {
                f?;
                n += 1;
            }
            n
        }
        None => n,
    };
    Ok(VideoCounts { bg, counts, frames, fps })
}
