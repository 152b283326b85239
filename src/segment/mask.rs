//! A person mask beside the keypoints: where a keypoint folder has `<camera>_mask/` beside a
//! camera's `<camera>_json/` (as the built-in detector writes it, `crate::detect`), each frame's
//! grey PNG of the picture's size says how likely each pixel is the person (255: sure). How the
//! segmentation takes it is [`MaskUse`]; the masks' IoU with rendered ones and the tracked model's
//! with the real recording's for each choice are in BENCHMARKS.md ("The person mask").

use crate::error::{Error, Result};
use crate::silhouette::Bitmask;
use std::path::Path;

/// A pixel of the mask at or above this (of 255) is the person: a probability of one half.
pub const SURE: u8 = 128;

/// A mask file larger than this is not one (a 4K picture's mask is some hundreds of kB).
pub const MAX_MASK_BYTES: u64 = 64 << 20;

/// How the segmentation takes a person mask where the keypoint folder has one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub enum MaskUse {
    /// Not at all: the keypoints' capsules alone say where he is.
    None,
    /// As the person's area, beside the capsules: no shadow rule, the lower threshold, his
    /// colours and the hole fill there; and left out of a background learnt from the recording.
    Area,
    /// The silhouette is the background's, cut to the mask widened by the band (where a
    /// bystander, a shadow or a gap the background model kept is not him).
    Within,
    /// The silhouette is the background's and the mask's together.
    Union,
    /// The silhouette is the mask (the background model only where a frame has none): the
    /// default, the best of the five on every synthetic clip, with plates or without
    /// (BENCHMARKS.md, "The person mask").
    #[default]
    Only,
}

crate::choices::named_choices!(MaskUse, "person mask use", { None => "none", Area => "area", Within => "within", Union => "union", Only => "only" });

/// The person mask in `path` (a PNG of `width` x `height`): his pixels, those at or over [`SURE`].
pub fn read(path: &Path, width: u32, height: u32) -> Result<Bitmask> {
    let meta = std::fs::symlink_metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() || meta.len() > MAX_MASK_BYTES {
        return Err(Error::invalid(path, format!("not a person mask: a PNG file of at most {MAX_MASK_BYTES} bytes")));
    }
    let bytes = crate::error::read_bytes(path)?;
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Err(Error::invalid(path, "not a PNG file"));
    }
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes), image::ImageFormat::Png);
    // The picture's size is known: a header claiming more is refused before any pixel is made.
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(width);
    limits.max_image_height = Some(height);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| Error::invalid(path, format!("unreadable person mask (a grey PNG of {width}x{height}): {e}")))?;
    if (img.width(), img.height()) != (width, height) {
        return Err(Error::invalid(
            path,
            format!("a person mask of {}x{}, the camera's pictures are {width}x{height}", img.width(), img.height()),
        ));
    }
    let grey = img.to_luma8();
    let mut m = Bitmask::new(width, height);
    for (x, y, p) in grey.enumerate_pixels() {
        if p.0[0] >= SURE {
            m.set(x, y);
        }
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mask_is_read_at_one_half_and_a_wrong_size_or_a_link_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.png");
        let img = image::GrayImage::from_fn(4, 3, |x, _| image::Luma([[0, 127, 128, 255][x as usize]]));
        img.save(&path).unwrap();
        let m = read(&path, 4, 3).unwrap();
        assert_eq!((m.get(0, 1), m.get(1, 1), m.get(2, 1), m.get(3, 1)), (false, false, true, true));
        let e = read(&path, 5, 3).unwrap_err().to_string();
        assert!(e.contains("m.png") && e.contains("5x3"), "{e}");
        #[cfg(unix)]
        {
            let link = dir.path().join("l.png");
            std::os::unix::fs::symlink(&path, &link).unwrap();
            assert!(read(&link, 4, 3).unwrap_err().to_string().contains("not a person mask"));
        }
        std::fs::write(dir.path().join("t.png"), b"text").unwrap();
        assert!(read(&dir.path().join("t.png"), 4, 3).unwrap_err().to_string().contains("not a PNG"));
    }
}
