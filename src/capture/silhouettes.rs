//! A capture's silhouettes, `[frame][camera]`: held in memory, mask files read when a frame is
//! needed, or images and videos segmented when a frame is needed (`segmented`), so that a long
//! take costs memory for one frame, not for the take.

use super::segmented::Segmenter;
use crate::error::Result;
use crate::silhouette::Bitmask;
use std::borrow::Cow;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Debug, Clone)]
pub enum Silhouettes {
    /// Held in memory: rendered, or made by a program (`Capture::from_masks`).
    Memory(Vec<Vec<Bitmask>>),
    /// Mask files, read again whenever a frame is needed; `counts` holds each one's foreground
    /// pixels, from the checking pass of the load.
    Files { paths: Vec<Vec<PathBuf>>, counts: Vec<Vec<u64>> },
    /// Camera images or videos, segmented whenever a frame is needed: frame `k` of camera `c` is
    /// the source's frame `index[k][c]`. The segmenter keeps the counts of what it segmented.
    Segmented { seg: Arc<Segmenter>, index: Vec<Vec<usize>> },
}

impl Silhouettes {
    pub fn num_frames(&self) -> usize {
        match self {
            Silhouettes::Memory(m) => m.len(),
            Silhouettes::Files { paths, .. } => paths.len(),
            Silhouettes::Segmented { index, .. } => index.len(),
        }
    }

    /// The segmenter and each frame's source frames, for a capture of images or videos.
    pub fn segmenter(&self) -> Option<(&Segmenter, &[Vec<usize>])> {
        match self {
            Silhouettes::Segmented { seg, index } => Some((seg, index)),
            _ => None,
        }
    }

    /// Frame `f`'s silhouettes, one per camera (read from the files or segmented again where
    /// they are not in memory; a file changed since the load gets its error here).
    pub fn views(&self, f: usize) -> Result<Cow<'_, [Bitmask]>> {
        use rayon::prelude::*;
        match self {
            Silhouettes::Memory(m) => Ok(Cow::Borrowed(&m[f])),
            Silhouettes::Files { paths, .. } => {
                let v = paths[f].par_iter().map(|p| Bitmask::load_png(p)).collect::<Result<Vec<_>>>()?;
                Ok(Cow::Owned(v))
            }
            Silhouettes::Segmented { seg, index, .. } => {
                let v = index[f].par_iter().enumerate().map(|(c, &n)| seg.view(c, n)).collect::<Result<Vec<_>>>()?;
                Ok(Cow::Owned(v))
            }
        }
    }

    /// The foreground pixels of frame `f`'s silhouettes: known without reading them again, except
    /// for a segmented frame not segmented yet, which is segmented now.
    pub fn counts(&self, f: usize) -> Result<Vec<u64>> {
        match self.counts_known(f) {
            Some(c) => Ok(c),
            None => Ok(self.views(f)?.iter().map(Bitmask::count).collect()),
        }
    }

    /// [`Silhouettes::counts`] where they are known without segmenting (`None` for a segmented
    /// frame not segmented yet).
    pub fn counts_known(&self, f: usize) -> Option<Vec<u64>> {
        match self {
            Silhouettes::Memory(m) => Some(m[f].iter().map(Bitmask::count).collect()),
            Silhouettes::Files { counts, .. } => Some(counts[f].clone()),
            Silhouettes::Segmented { seg, index } => index[f].iter().enumerate().map(|(c, &n)| seg.count(c, n)).collect(),
        }
    }

    /// Camera `c`'s frame `frame_of(k, c)` as frame `k`, for `frames` frames of `cameras` cameras
    /// (time offsets, the first frames).
    pub fn reindexed(&self, frame_of: impl Fn(usize, usize) -> usize, frames: usize, cameras: usize) -> Silhouettes {
        match self {
            Silhouettes::Memory(m) => {
                Silhouettes::Memory((0..frames).map(|k| (0..cameras).map(|c| m[frame_of(k, c)][c].clone()).collect()).collect())
            }
            Silhouettes::Files { paths, counts } => Silhouettes::Files {
                paths: (0..frames).map(|k| (0..cameras).map(|c| paths[frame_of(k, c)][c].clone()).collect()).collect(),
                counts: (0..frames).map(|k| (0..cameras).map(|c| counts[frame_of(k, c)][c]).collect()).collect(),
            },
            Silhouettes::Segmented { seg, index } => Silhouettes::Segmented {
                seg: seg.clone(),
                index: (0..frames).map(|k| (0..cameras).map(|c| index[frame_of(k, c)][c]).collect()).collect(),
            },
        }
    }

    /// Whether the silhouettes are segmented from pictures as they are needed.
    pub fn is_segmented(&self) -> bool {
        matches!(self, Silhouettes::Segmented { .. })
    }

    /// Keeps frames `frames`' silhouettes once segmented, for a later look (the view check after
    /// tracking), so that they are not segmented twice; the rest are let go as before. A no-op
    /// where they are not segmented.
    pub fn keep(&self, frames: &[usize]) {
        if let Silhouettes::Segmented { seg, index } = self {
            seg.keep(frames.iter().filter_map(|&f| index.get(f)).flat_map(|cams| cams.iter().copied().enumerate()));
        }
    }

    /// The silhouettes in memory, for a program that made them; `None` for files and segmented
    /// sources.
    pub fn in_memory(&self) -> Option<&Vec<Vec<Bitmask>>> {
        match self {
            Silhouettes::Memory(m) => Some(m),
            Silhouettes::Files { .. } | Silhouettes::Segmented { .. } => None,
        }
    }
}
