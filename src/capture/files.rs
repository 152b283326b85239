//! The capture's folders of per-camera files: which files each may hold, the frames of every
//! camera listed and checked against each other, and the background models from the plates.

use super::{BACKGROUND, IMAGES, SILHOUETTES};
use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::segment::person::PersonHints;
use crate::segment::{BackgroundChoice, BackgroundModel, SegmentConfig};
use std::path::{Path, PathBuf};

/// Frames kept for a background from the recording, at least (the sampling keeps 16 to 31, and
/// holds at most 32 at once: 200 MB of 1088x1920 RGB): enough for a median that a subject who
/// moves through fewer than half of them does not shift.
pub const BACKGROUND_SAMPLES: usize = 16;

/// Frames of the range that the load segments per camera to check it: this many for images, 4 to
/// 7 spread evenly for a video (whose length is known only at its end). Enough to tell a camera
/// that never sees the subject (a wrong plate, a wrong threshold) from one that does, at a few
/// segmentations instead of the whole take's.
pub const CHECK_FRAMES: usize = 4;

/// One kind of per-camera file: its folder, the extensions it may have, and what it is, for errors.
pub(super) struct FileKind {
    pub folder: &'static str,
    pub exts: &'static [&'static str],
    pub what: &'static str,
}

pub(super) const MASK_FILES: FileKind =
    FileKind { folder: SILHOUETTES, exts: &["png"], what: "not a PNG file (silhouettes must be PNG masks named <frame>.png)" };
pub(super) const IMAGE_FILES: FileKind = FileKind {
    folder: IMAGES,
    exts: &["png", "jpg", "jpeg"],
    what: "not a PNG or JPEG file (camera images must be named <frame>.png or <frame>.jpg)",
};
pub(super) const PLATE_FILES: FileKind = FileKind {
    folder: BACKGROUND,
    exts: &["png", "jpg", "jpeg"],
    what: "not a PNG or JPEG file (background plates must be PNG or JPEG images)",
};

/// The frames of one camera's folder: `(stem, path)` sorted by the number in the stem (so that
/// `10.png` follows `9.png`), then by name.
pub(super) fn list_frames(dir: &Path, kind: &FileKind) -> Result<Vec<(String, PathBuf)>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = Vec::new();
    for entry in rd {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).unwrap_or_default();
        if !path.is_file() || !kind.exts.contains(&ext.as_str()) {
            return Err(Error::invalid(&path, kind.what));
        }
        let stem = path.file_stem().unwrap_or_default().to_string_lossy().into_owned();
        out.push((stem, path));
    }
    let key = |s: &str| -> (u64, String) {
        let digits: String = s.chars().filter(|c| c.is_ascii_digit()).collect();
        (digits.parse().unwrap_or(u64::MAX), s.to_string())
    };
    out.sort_by_key(|(s, _)| key(s));
    Ok(out)
}

/// The folders in `root`, by name, for an error that says what was found instead: "none" where
/// there are none.
fn folders_in(root: &Path) -> String {
    let mut names: Vec<String> = std::fs::read_dir(root)
        .map(|rd| {
            rd.flatten().filter(|e| e.file_type().is_ok_and(|t| t.is_dir())).map(|e| e.file_name().to_string_lossy().into_owned()).collect()
        })
        .unwrap_or_default();
    names.sort();
    if names.is_empty() {
        return "none".into();
    }
    let more = names.len().saturating_sub(12);
    names.truncate(12);
    names.iter().map(|n| format!("`{}`", n.escape_default())).collect::<Vec<_>>().join(", ")
        + &if more > 0 { format!(" and {more} more") } else { String::new() }
}

/// The frames under `root/<camera>/` for every camera, checked to agree from camera to camera:
/// the frame names, and per camera the files in frame order.
pub(super) fn frame_table(root: &Path, cameras: &[Camera], kind: &FileKind) -> Result<(Vec<String>, Vec<Vec<PathBuf>>)> {
    let mut names: Option<(PathBuf, Vec<String>)> = None;
    let mut per_cam = Vec::new();
    for cam in cameras {
        let cdir = root.join(&cam.name);
        if !cdir.is_dir() {
            return Err(Error::invalid(
                &cdir,
                format!(
                    "missing: camera `{}` of the calibration has no {} folder ({} has {})",
                    cam.name,
                    kind.folder,
                    kind.folder,
                    folders_in(root)
                ),
            ));
        }
        let list = list_frames(&cdir, kind)?;
        if list.is_empty() {
            return Err(Error::invalid(&cdir, format!("no files in this {} folder", kind.folder)));
        }
        let stems: Vec<String> = list.iter().map(|(s, _)| s.clone()).collect();
        match &names {
            None => names = Some((cdir.clone(), stems)),
            Some((first_dir, first)) => {
                if first.len() != stems.len() {
                    return Err(Error::invalid(&cdir, format!("{} frames, but {} has {}", stems.len(), first_dir.display(), first.len())));
                }
                if let Some((a, b)) = first.iter().zip(&stems).find(|(a, b)| a != b) {
                    return Err(Error::invalid(&cdir, format!("frame `{b}` where {} has `{a}`", first_dir.display())));
                }
            }
        }
        per_cam.push(list.into_iter().map(|(_, p)| p).collect());
    }
    let (_, names) = names.ok_or_else(|| Error::Usage("no cameras".into()))?;
    Ok((names, per_cam))
}

/// Checks that an image read from `path` has its camera's size.
pub(super) fn check_size(path: &Path, (w, h): (u32, u32), cam: &Camera) -> Result<()> {
    if (w, h) != (cam.width, cam.height) {
        return Err(Error::invalid(
            path,
            format!("image is {w}x{h}, but the calibration gives camera `{}` size {}x{}", cam.name, cam.width, cam.height),
        ));
    }
    Ok(())
}

/// The background model of one camera, from its plates in `background/<camera>/` of capture `dir`.
pub fn background_model(dir: &Path, cam: &Camera) -> Result<BackgroundModel> {
    let pdir = dir.join(BACKGROUND).join(&cam.name);
    if !pdir.is_dir() {
        return Err(Error::invalid(
            &pdir,
            format!("missing: camera `{}` has images but no background plates (background/{}/*.png or *.jpg)", cam.name, cam.name),
        ));
    }
    let list = list_frames(&pdir, &PLATE_FILES)?;
    let mut plates = Vec::with_capacity(list.len());
    for (_, p) in &list {
        let img = crate::segment::load_rgb(p)?;
        check_size(p, img.dimensions(), cam)?;
        plates.push(img);
    }
    BackgroundModel::from_plates(&plates, &pdir)
}

/// Whether camera `cam`'s background comes from its plates: asked for, or `auto` and it has them.
pub(super) fn uses_plates(dir: &Path, cam: &Camera, how: BackgroundChoice) -> bool {
    how == BackgroundChoice::Plates || (how == BackgroundChoice::Auto && dir.join(BACKGROUND).join(&cam.name).is_dir())
}

/// The background of camera `cam` of an images capture by `cfg.background`: its plates, or one
/// made from up to twice `BACKGROUND_SAMPLES` (of `capture::videos`) of its `images`, spread
/// evenly over the take, leaving out of each the person that `person` saw in it (by the last
/// number of the image's name, as keypoint files are matched).
pub fn images_background(
    dir: &Path,
    cam: &Camera,
    images: &[PathBuf],
    cfg: &SegmentConfig,
    person: Option<&PersonHints>,
) -> Result<BackgroundModel> {
    if uses_plates(dir, cam, cfg.background) {
        return background_model(dir, cam);
    }
    let (n, k) = (images.len(), images.len().min(2 * BACKGROUND_SAMPLES));
    let (mut frames, mut left_out) = (Vec::with_capacity(k), Vec::new());
    for i in 0..k {
        let p = &images[i * n / k];
        let img = crate::segment::load_rgb(p)?;
        check_size(p, img.dimensions(), cam)?;
        frames.push(img);
        if let Some(hints) = person {
            let number = crate::keypoints::read::file_number(p);
            left_out.push(match number {
                Some(n) => hints.left_out(n, cam.width, cam.height, cfg)?,
                None => None,
            });
        }
    }
    BackgroundModel::from_recording(&frames, &left_out, cfg, &dir.join(IMAGES).join(&cam.name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_sort_by_number_and_hidden_files_are_skipped() {
        let d = tempfile::tempdir().unwrap();
        for n in ["10.png", "9.png", "frame_100.png", ".DS_Store"] {
            std::fs::write(d.path().join(n), b"").unwrap();
        }
        let stems: Vec<String> = list_frames(d.path(), &MASK_FILES).unwrap().into_iter().map(|(s, _)| s).collect();
        assert_eq!(stems, ["9", "10", "frame_100"]);
    }
}
