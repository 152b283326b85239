//! Writing segmented silhouettes as a capture's masks, so that a user can inspect (and touch up)
//! them, and later runs read them instead of segmenting again.

use crate::capture::Capture;
use crate::error::{Error, Result};
use std::path::Path;

/// The file that marks a folder of masks as written by [`write_masks`]: only such a folder may be
/// replaced; masks made by anyone else never are.
pub const MARKER: &str = ".vk-posetrack-segment";

/// Writes `out/<camera>/<frame>.png` for every silhouette of `capture`. The masks go into a
/// temporary sibling folder that is renamed into place at the end, so a failure leaves nothing
/// half-written. An existing `out` is replaced only with `replace` and only if it carries the
/// [`MARKER`]. Returns the number of masks written.
pub fn write_masks(capture: &Capture, out: &Path, replace: bool, settings: &str) -> Result<usize> {
    if out.exists() {
        if !out.join(MARKER).is_file() {
            return Err(Error::invalid(
                out,
                "already exists and was not written by `segment`; it is never replaced (choose another `out`)",
            ));
        }
        if !replace {
            return Err(Error::invalid(out, "already exists (an earlier `segment`; pass `force` to replace it)"));
        }
    }
    let parent = crate::error::folder_of(out);
    let name = out.file_name().unwrap_or_default().to_string_lossy().into_owned();
    let tmp = crate::partial::Partial::beside(out)?;
    let n = write_into(capture, tmp.path(), settings)?;
    // The old set moves into a fresh folder of its own, removed whole (a link there is removed,
    // not followed).
    let old = tempfile::Builder::new().prefix(&format!(".{name}.old-")).tempdir_in(parent).map_err(|e| Error::io(parent, e))?;
    if out.exists() {
        std::fs::rename(out, old.path().join("set")).map_err(|e| Error::io(out, e))?;
    }
    tmp.persist(out)?;
    Ok(n)
}

fn write_into(capture: &Capture, dir: &Path, settings: &str) -> Result<usize> {
    let mut n = 0;
    for cam in &capture.cameras {
        let cdir = dir.join(&cam.name);
        std::fs::create_dir_all(&cdir).map_err(|e| Error::io(&cdir, e))?;
    }
    for (f, name) in capture.frame_names.iter().enumerate() {
        for (cam, m) in capture.cameras.iter().zip(capture.views(f)?.iter()) {
            let p = dir.join(&cam.name).join(format!("{name}.png"));
            std::fs::write(&p, m.to_png_bytes()).map_err(|e| Error::io(&p, e))?;
            n += 1;
        }
    }
    let marker = dir.join(MARKER);
    std::fs::write(&marker, settings).map_err(|e| Error::io(&marker, e))?;
    Ok(n)
}
