//! A capture's silhouettes, `[frame][camera]`: held in memory, or mask files read when a frame is
//! needed, so that a long take of masks costs memory for one frame, not for the take.

use crate::error::Result;
use crate::silhouette::Bitmask;
use std::borrow::Cow;
use std::path::PathBuf;

#[derive(Debug, Clone)]
pub enum Silhouettes {
    /// Held in memory: segmented from images or videos, rendered, or made by a program.
    Memory(Vec<Vec<Bitmask>>),
    /// Mask files, read again whenever a frame is needed; `counts` holds each one's foreground
    /// pixels, from the checking pass of the load.
    Files { paths: Vec<Vec<PathBuf>>, counts: Vec<Vec<u64>> },
}

impl Silhouettes {
    pub fn num_frames(&self) -> usize {
        match self {
            Silhouettes::Memory(m) => m.len(),
            Silhouettes::Files { paths, .. } => paths.len(),
        }
    }

    /// Frame `f`'s silhouettes, one per camera (read from the files where they are files; a
    /// file changed since the load gets its error here).
    pub fn views(&self, f: usize) -> Result<Cow<'_, [Bitmask]>> {
        match self {
            Silhouettes::Memory(m) => Ok(Cow::Borrowed(&m[f])),
            Silhouettes::Files { paths, .. } => {
                use rayon::prelude::*;
                let v = paths[f].par_iter().map(|p| Bitmask::load_png(p)).collect::<Result<Vec<_>>>()?;
                Ok(Cow::Owned(v))
            }
        }
    }

    /// The foreground pixels of frame `f`'s silhouettes, without reading them again.
    pub fn counts(&self, f: usize) -> Vec<u64> {
        match self {
            Silhouettes::Memory(m) => m[f].iter().map(Bitmask::count).collect(),
            Silhouettes::Files { counts, .. } => counts[f].clone(),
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
        }
    }

    /// The silhouettes in memory, for a program that made them; `None` for mask files.
    pub fn in_memory(&self) -> Option<&Vec<Vec<Bitmask>>> {
        match self {
            Silhouettes::Memory(m) => Some(m),
            Silhouettes::Files { .. } => None,
        }
    }
}
