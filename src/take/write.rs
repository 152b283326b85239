//! The output set: poses.json, the exports, the refined calibration, the overlays and the viewer, written
//! into the folder's staging area and moved into place together, replacing what an earlier run
//! left that this one does not write.

use super::{output_names, TakeOptions, REFINED_CALIBRATION};
use crate::body::BodyModel;
use crate::capture::Capture;
use crate::cpu::CpuBackend;
use crate::error::{Error, Result};
use crate::outdir::OutDir;
use crate::pso::PsoConfig;
use crate::record::TrackResult;
use std::path::Path;

/// Writes `result` (its frame rate set to `opts.fps` where given) and its exports (from its
/// filtered poses, where `result` has them) into `outdir`.
pub(super) fn write(outdir: OutDir, capture: &Capture, model: &BodyModel, result: &mut TrackResult, opts: &TakeOptions) -> Result<()> {
    if let Some(fps) = opts.fps {
        result.fps = fps;
    }
    let staging = outdir.staging()?;
    let json = serde_json::to_vec_pretty(&*result).map_err(|e| Error::Usage(format!("poses.json: {e}")))?;
    crate::error::write_atomic(&staging.join("poses.json"), &json)?;
    crate::export::write_all(result, &staging, opts.markers)?;
    if result.cameras_refined.is_some() {
        crate::camera::calibration::save(&staging.join(REFINED_CALIBRATION), &capture.cameras)?;
    }
    if opts.overlays {
        write_overlays(capture, model, opts.cfg, result, &staging.join("overlays"))?;
    }
    if let Some(v) = &opts.view {
        let page = crate::view::build(result, Some(capture), v)?;
        crate::error::write_atomic(&staging.join(super::view::VIEW_PAGE), &page.html)?;
    }
    // A run that replaces an earlier one (`force`, or `resume` of one that did) leaves none of
    // the earlier set behind: an overlays/ or a refined calibration this run does not write
    // would belong to other poses.
    let all = output_names(true, true, true);
    let written = output_names(opts.overlays, result.cameras_refined.is_some(), opts.view.is_some());
    let stale: Vec<&str> = if opts.force || opts.resume { all.into_iter().filter(|n| !written.contains(n)).collect() } else { Vec::new() };
    outdir.commit_replacing(&stale)
}

/// overlays/<camera>/<frame>.png for every tracked frame (the model rendered on the CPU), over the
/// camera images or video frames where the capture has them.
fn write_overlays(capture: &Capture, model: &BodyModel, cfg: PsoConfig, r: &TrackResult, dir: &Path) -> Result<()> {
    let cpu = CpuBackend::new(model.clone(), &capture.cameras, cfg);
    for (f, fr) in r.frames.iter().enumerate() {
        let masks = cpu.render(&fr.pose);
        let joints: Vec<glam::Vec3> = fr.joints.iter().map(|j| glam::Vec3::from_array(*j)).collect();
        let views = capture.views(f)?;
        for (v, (cam, obs)) in capture.cameras.iter().zip(views.iter()).enumerate() {
            let cdir = dir.join(&cam.name);
            std::fs::create_dir_all(&cdir).map_err(|e| Error::io(&cdir, e))?;
            let picture = capture.picture(f, v)?;
            let img = crate::overlay::overlay(cam, obs, &masks[v], &joints, picture.as_deref());
            crate::error::write_atomic(&cdir.join(format!("{}.png", fr.frame)), &crate::overlay::png_bytes(&img))?;
        }
    }
    Ok(())
}
