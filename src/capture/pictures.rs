//! A capture's pictures per camera, read in order for the person detector (`crate::detect`): the
//! videos of `videos/`, else the images of `images/`, each frame with the number a keypoint file
//! of it is named by (the video frame's index, or the last number of the image's name).

use super::files::{frame_table, IMAGE_FILES};
use super::{Source, IMAGES, VIDEOS};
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
    /// The pictures of the capture in `dir` for `cameras`: the videos where the silhouettes come
    /// from them (`source`, resolved as [`Source::resolved`]), else the images, else the videos;
    /// `None` where it has neither.
    pub fn of(dir: &Path, cameras: &[Camera], source: Source) -> Result<Option<Pictures>> {
        let (vdir, images) = (dir.join(VIDEOS), dir.join(IMAGES).is_dir());
        if vdir.is_dir() && (source.resolved(dir) == Some(Source::Videos) || !images) {
            return Ok(Some(Pictures::Videos(cameras.iter().map(|c| crate::video::find(&vdir, &c.name)).collect::<Result<_>>()?)));
        }
        if !images {
            return Ok(None);
        }
        let (names, files) = frame_table(&dir.join(IMAGES), cameras, &IMAGE_FILES)?;
        let numbers = names
            .iter()
            .map(|n| last_number(n).ok_or_else(|| Error::Usage(format!("image `{n}` has no number to name its keypoint file by"))))
            .collect::<Result<Vec<_>>>()?;
        Ok(Some(Pictures::Images(files.into_iter().map(|f| numbers.iter().copied().zip(f).collect()).collect())))
    }

    /// Each camera's source (its video, or its images' folder) and the files it reads.
    pub fn files(&self) -> Vec<(PathBuf, Vec<PathBuf>)> {
        match self {
            Pictures::Videos(v) => v.iter().map(|p| (p.clone(), vec![p.clone()])).collect(),
            Pictures::Images(f) => f
                .iter()
                .map(|c| {
                    let folder = c.first().and_then(|p| p.1.parent()).map(Path::to_path_buf).unwrap_or_default();
                    (folder, c.iter().map(|p| p.1.clone()).collect())
                })
                .collect(),
        }
    }

    /// Camera `c`'s first picture.
    pub fn first_frame(&self, c: usize) -> Result<RgbImage> {
        match self {
            Pictures::Videos(v) => crate::video::Video::open(&v[c])?.next_frame().ok_or_else(|| Error::invalid(&v[c], "no frames"))?,
            Pictures::Images(f) => {
                let (_, p) = f[c].first().ok_or_else(|| Error::Usage("no images".into()))?;
                crate::segment::load_rgb(p)
            }
        }
    }

    /// Calls `f` with each of camera `c`'s frames in order (the first `upto`, or all), with its
    /// number.
    pub fn each_frame(&self, c: usize, upto: Option<usize>, mut f: impl FnMut(i64, &RgbImage) -> Result<()>) -> Result<()> {
        let upto = upto.unwrap_or(usize::MAX);
        match self {
            Pictures::Videos(v) => {
                let mut video = crate::video::Video::open(&v[c])?;
                for n in 0..upto {
                    let Some(img) = video.next_frame() else { break };
                    f(n as i64, &img?)?;
                }
                Ok(())
            }
            Pictures::Images(files) => files[c].iter().take(upto).try_for_each(|(n, p)| f(*n, &crate::segment::load_rgb(p)?)),
        }
    }
}
