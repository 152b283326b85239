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
    /// Camera images or videos, segmented again whenever a frame is needed: frame `k` of camera
    /// `c` is the source's frame `index[k][c]`; `counts` as for files.
    Segmented { seg: Arc<Segmenter>, index: Vec<Vec<usize>>, counts: Vec<Vec<u64>> },
}

impl Silhouettes {
    pub fn num_frames(&self) -> usize {
        match self {
            Silhouettes::Memory(m) => m.len(),
            Silhouettes::Files { paths, .. } => paths.len(),
            Silhouettes::Segmented { index, .. } => index.len(),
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

    /// The foreground pixels of frame `f`'s silhouettes, without reading them again.
    pub fn counts(&self, f: usize) -> Vec<u64> {
        match self {
            Silhouettes::Memory(m) => m[f].iter().map(Bitmask::count).collect(),
            Silhouettes::Files { counts, .. } | Silhouettes::Segmented { counts, .. } => counts[f].clone(),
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
            Silhouettes::Segmented { seg, index, counts } => Silhouettes::Segmented {
                seg: seg.clone(),
                index: (0..frames).map(|k| (0..cameras).map(|c| index[frame_of(k, c)][c]).collect()).collect(),
                counts: (0..frames).map(|k| (0..cameras).map(|c| counts[frame_of(k, c)][c]).collect()).collect(),
            },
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
