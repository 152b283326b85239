//! A take's frames read ahead of the search: while frame `t` is tracked, another thread decodes
//! and segments the frames after it (images and videos; or only decodes them, for a backend that
//! segments on its device) or reads their masks, through a bounded queue, so that the search
//! waits on neither and memory stays flat with the take.

use super::Capture;
use crate::error::{Error, Result};
use crate::segment::frame::{MaskSummary, PictureFrame};
use crate::silhouette::Bitmask;
use std::ops::Range;

/// Frames read ahead of the one being tracked, at most: the queue's length, and one more being
/// read. Two cover a frame whose search is short (a carried frame) after one whose search is long.
pub const AHEAD: usize = 2;

impl Capture {
    /// Calls `each(f, views)` for every frame `f` of `range` in order, frame `f`'s silhouettes
    /// read (as [`Capture::views`]) in another thread up to two frames (`AHEAD`) before `each` asks
    /// for them. Stops at the first error, of the reading or of `each`; silhouettes in memory are
    /// handed over as they are.
    pub fn for_each_frame(&self, range: Range<usize>, mut each: impl FnMut(usize, &[Bitmask]) -> Result<()>) -> Result<()> {
        if self.silhouettes.in_memory().is_some() {
            return range.into_iter().try_for_each(|f| each(f, &self.views(f)?));
        }
        read_ahead(range, |f| self.views(f).map(std::borrow::Cow::into_owned), |f, v| each(f, &v))
    }

    /// As [`Capture::for_each_frame`], each frame's pictures decoded ahead instead, not segmented
    /// (a backend segments them where it tracks: `Backend::load_pictures`), for a capture of
    /// images or videos; `None` for any other.
    pub fn for_each_picture_frame(&self, range: Range<usize>, each: impl FnMut(usize, PictureFrame) -> Result<()>) -> Option<Result<()>> {
        let (seg, index) = self.silhouettes.segmenter()?;
        Some(read_ahead(range, |f| seg.pictures(&index[f]), each))
    }

    /// What a backend that segmented frame `f`'s pictures found (`summaries`, one per camera),
    /// kept as the frame's counts for the checks after tracking, with its masks where those
    /// checks look at this frame (`masks()` reads them back).
    pub fn counted(&self, f: usize, summaries: &[MaskSummary], masks: impl FnOnce() -> Result<Vec<Bitmask>>) -> Result<()> {
        match self.silhouettes.segmenter() {
            Some((seg, index)) => seg.counted(&index[f], summaries.iter().map(|s| s.count), masks),
            None => Ok(()),
        }
    }
}

/// `each(f, read(f))` for every frame `f` of `range` in order, `read` running in another thread
/// up to `AHEAD` frames before `each`, through a bounded queue; stops at the first error.
fn read_ahead<T: Send>(
    range: Range<usize>,
    read: impl Fn(usize) -> Result<T> + Sync,
    mut each: impl FnMut(usize, T) -> Result<()>,
) -> Result<()> {
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Result<T>>(AHEAD);
        let frames = range.clone();
        let read = &read;
        s.spawn(move || {
            for f in frames {
                let frame = read(f);
                let failed = frame.is_err();
                // A send fails once the search stopped (its end of the queue is gone).
                if tx.send(frame).is_err() || failed {
                    break;
                }
            }
        });
        for f in range {
            let frame = rx.recv().map_err(|_| Error::Usage(format!("frame {f}: the reader of the frames stopped")))??;
            each(f, frame)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use crate::capture::Capture;
    use crate::silhouette::Bitmask;

    #[test]
    fn frames_come_in_order_and_an_error_stops_the_reading() {
        let d = tempfile::tempdir().unwrap();
        let cfg = crate::synth::SynthConfig { cameras: 3, width: 96, height: 80, frames: Some(0..5), ..Default::default() };
        let dir = d.path().join("cap");
        crate::synth::write_capture(&cfg, &dir, |_, _| {}).unwrap();
        let cap = Capture::load(&dir, None).unwrap();
        let want: Vec<Vec<Bitmask>> = (0..5).map(|f| cap.views(f).unwrap().into_owned()).collect();
        let mut seen = Vec::new();
        cap.for_each_frame(1..5, |f, v| {
            assert_eq!(v, &want[f][..], "frame {f}");
            seen.push(f);
            Ok(())
        })
        .unwrap();
        assert_eq!(seen, [1, 2, 3, 4]);
        // The search's error ends it, the reader with it (the scope returns).
        let e = cap.for_each_frame(0..5, |f, _| if f == 2 { Err(crate::Error::Usage("stop".into())) } else { Ok(()) });
        assert_eq!(e.unwrap_err().to_string(), "stop");
        // A frame that cannot be read is the error, named.
        let mut masks: Vec<_> = std::fs::read_dir(dir.join("silhouettes/cam_01")).unwrap().map(|e| e.unwrap().path()).collect();
        masks.sort();
        std::fs::write(&masks[3], b"not a png").unwrap();
        let mut got = Vec::new();
        let e = cap.for_each_frame(0..5, |f, _| {
            got.push(f);
            Ok(())
        });
        assert!(e.unwrap_err().to_string().contains(masks[3].file_name().unwrap().to_str().unwrap()));
        assert_eq!(got, [0, 1, 2], "the frames before it were tracked");
    }
}
