//! A capture's pictures per camera, read in order for the person detector (`crate::detect`): the
//! videos of `videos/`, else the images of `images/`, each frame with the number a keypoint file
//! of it is named by (the video frame's index, or the last number of the image's name).

use super::files::{frame_table, IMAGE_FILES};
use super::{IMAGES, VIDEOS};
use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::keypoints::read::last_number;
use image::RgbImage;
use std::path::{Path, PathBuf};

/// Each camera's pictures.
#[derive(Debug, Clone)]
pub enum Pictures {
    /// One video per camera.
    Videos(Vec<PathBuf>),
    /// Per camera, the image files in frame order with their numbers.
    Images(Vec<Vec<(i64, PathBuf)>>),
}

impl Pictures {
    /// The pictures of the capture in `dir` for `cameras`: its videos, else its images; `None`
    /// where it has neither.
    pub fn of(dir: &Path, cameras: &[Camera]) -> Result<Option<Pictures>> {
        let vdir = dir.join(VIDEOS);
        if vdir.is_dir() {
            return Ok(Some(Pictures::Videos(cameras.iter().map(|c| crate::video::find(&vdir, &c.name)).collect::<Result<_>>()?)));
        }
        if !dir.join(IMAGES).is_dir() {
            return Ok(None);
        }
        let (names, files) = frame_table(&dir.join(IMAGES), cameras, &IMAGE_FILES)?;
        let numbers = names
            .iter()
            .map(|n| last_number(n).ok_or_else(|| Error::Usage(format!("image `{n}` has no number to name its keypoint file by"))))
            .collect::<Result<Vec<_>>>()?;
        Ok(Some(Pictures::Images(files.into_iter().map(|f| numbers.iter().copied().zip(f).collect()).collect())))
    }

    /// Each camera's file (video) or folder (images).
    pub fn sources(&self) -> Vec<PathBuf> {
        match self {
            Pictures::Videos(v) => v.clone(),
            Pictures::Images(f) => {
                f.iter().map(|c| c.first().and_then(|p| p.1.parent()).map(Path::to_path_buf).unwrap_or_default()).collect()
            }
        }
    }

    /// Camera `c`'s picture of frame index `k`.
    pub fn frame(&self, c: usize, k: usize) -> Result<RgbImage> {
        match self {
            Pictures::Videos(v) => {
                let mut video = crate::video::Video::open(&v[c])?;
                for _ in 0..k {
                    video.next_frame().transpose()?;
                }
                video.next_frame().ok_or_else(|| Error::invalid(&v[c], format!("no frame {k}")))?
            }
            Pictures::Images(f) => {
                let (_, p) = f[c].get(k).ok_or_else(|| Error::Usage(format!("no image {k}")))?;
                crate::segment::load_rgb(p)
            }
        }
    }

    /// Calls `f` with each of camera `c`'s frames in order, with its number.
    pub fn each_frame(&self, c: usize, mut f: impl FnMut(i64, &RgbImage) -> Result<()>) -> Result<()> {
        match self {
            Pictures::Videos(v) => {
                let mut video = crate::video::Video::open(&v[c])?;
                let mut n = 0;
                while let Some(img) = video.next_frame() {
                    f(n, &img?)?;
                    n += 1;
                }
                Ok(())
            }
            Pictures::Images(files) => files[c].iter().try_for_each(|(n, p)| f(*n, &crate::segment::load_rgb(p)?)),
        }
    }
}
