//! `view` start to finish: a finished run's viewer page (`crate::view`) made from its folder and
//! its capture, loaded as the run tracked it (its cameras, its refined calibration where it
//! refined one, its time offsets), and written whole.

use crate::capture::{Capture, LoadOptions};
use crate::error::{Error, Result};
use crate::record::TrackResult;
use crate::view::{Page, ViewOptions};
use std::path::{Path, PathBuf};

/// The page's file in a take's output set (`TakeOptions::view`).
pub const VIEW_PAGE: &str = "view.html";

/// A written page, and the capture the run's poses.json names (a hint for `capture`: it is not
/// read unless given, since a poses.json from elsewhere could name any folder of this machine,
/// whose pictures would go into a page meant to be passed on).
pub struct Viewed {
    pub out: PathBuf,
    pub page: Page,
    pub recorded_capture: String,
}

/// Writes the viewer of the run at `run` (its folder, or its poses.json) to `out`, with the
/// capture at `capture`, where given, read with `load` (the run's cameras where `load` names
/// none). An existing `out` is refused unless `force`, and is never anything but a regular file.
pub fn view_run(run: &Path, capture: Option<&Path>, load: &LoadOptions, out: &Path, opts: &ViewOptions, force: bool) -> Result<Viewed> {
    opts.check()?;
    check_out(out, force)?;
    let (folder, poses) = crate::record::run_files(run);
    let result = TrackResult::load(&poses)?;
    let cap = capture.map(|c| load_as_tracked(c, &folder, &result, load)).transpose()?;
    let page = crate::view::build(&result, cap.as_ref(), opts)?;
    crate::error::write_atomic(out, &page.html)?;
    Ok(Viewed { out: out.to_path_buf(), page, recorded_capture: result.capture })
}

/// Refuses an `out` that exists (unless `force`) or is not a regular file: a folder, a link or a
/// FIFO there is the user's and stays.
fn check_out(out: &Path, force: bool) -> Result<()> {
    match std::fs::symlink_metadata(out) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(out, e)),
        Ok(m) if !m.file_type().is_file() => {
            Err(Error::invalid(out, "exists and is not a regular file (a folder, a link or a FIFO); not replaced"))
        }
        Ok(_) if !force => Err(Error::invalid(out, "already exists (pass `force` to replace it)")),
        Ok(_) => Ok(()),
    }
}

/// The capture at `dir` as the run tracked it: the run's cameras (those its view check names,
/// where `load` names none), its refined calibration (in `folder`) where it refined one, its
/// time offsets.
fn load_as_tracked(dir: &Path, folder: &Path, r: &TrackResult, load: &LoadOptions) -> Result<Capture> {
    let mut load = load.clone();
    if load.cameras.is_none() {
        load.cameras = r.view_fit.as_ref().map(|v| v.iter().map(|f| f.camera.clone()).collect());
    }
    let mut cap = Capture::load_with(dir, &load)?;
    let refined = folder.join(super::REFINED_CALIBRATION);
    if refined.is_file() {
        let cams = crate::camera::calibration::load(&refined)?;
        let names = |c: &[crate::camera::Camera]| c.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
        if names(&cams) != names(&cap.cameras) {
            return Err(Error::invalid(
                &refined,
                format!("its cameras {:?} are not the capture's {:?}", names(&cams), names(&cap.cameras)),
            ));
        }
        cap.cameras = cams;
    }
    if let Some(o) = &r.offsets {
        cap = crate::offsets::apply(&cap, o).map_err(|e| Error::invalid(dir, format!("the run's time offsets do not fit it: {e}")))?;
    }
    Ok(cap)
}
