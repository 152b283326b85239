//! C3D, the motion-capture lab's file, of the same markers as the TRC: metres, Y up (POINT:UNITS
//! "m", X_SCREEN "+X", Y_SCREEN "+Y"), the run's frame rate, floating-point samples. Written by
//! the `c3dio` crate.

use super::markers::{position, MarkerSet};
use super::y_up;
use crate::error::{Error, Result};
use crate::record::TrackResult;
use std::path::Path;

/// C3D counts frames in 16 bits.
pub const MAX_FRAMES: usize = u16::MAX as usize;

/// The C3D of `r`'s markers under `set`, at `fps`, as a `c3dio` value.
pub fn to_c3d(r: &TrackResult, fps: f64, set: MarkerSet) -> Result<c3dio::C3d> {
    let markers = set.markers();
    let n = r.frames.len();
    if n == 0 || n > MAX_FRAMES {
        return Err(Error::Usage(format!("{n} frames: a C3D holds 1 to {MAX_FRAMES}")));
    }
    let mut c3d = c3dio::C3d::new();
    // c3dio writes every section's parameters into its group and expects each group to exist.
    for (group, what) in [
        ("POINT", "3-D marker trajectories"),
        ("ANALOG", "analog channels (none)"),
        ("FORCE_PLATFORM", "force plates (none)"),
        ("EVENT", "events (none)"),
        ("EVENT_CONTEXT", "event contexts (none)"),
        ("MANUFACTURER", "the software that wrote the file"),
        ("SEG", "C3D header data"),
    ] {
        c3d.parameters.insert_group(group, what.to_string());
    }
    let samples: Vec<c3dio::MarkerPoint> = r
        .frames
        .iter()
        .flat_map(|f| {
            markers.iter().map(|(_, src)| c3dio::MarkerPoint {
                point: y_up(position(*src, &f.joints)).to_array(),
                residual: 0.0,
                cameras: [false; 7],
            })
        })
        .collect();
    let p = &mut c3d.points;
    p.points = grid::Grid::from_vec(samples, markers.len());
    p.labels = markers.iter().map(|(name, _)| name.to_string()).collect();
    p.descriptions = markers.iter().map(|_| String::from("vk-posetrack")).collect();
    p.units = ['m', ' ', ' ', ' '];
    p.x_screen = Some(['+', 'X']);
    p.y_screen = Some(['+', 'Y']);
    p.frame_rate = fps as f32;
    // Floating-point samples: c3dio writes the scale negated in the header, as C3D marks them.
    p.scale_factor = 1.0;
    p.format = c3dio::DataFormat::Float;
    p.first_frame = 1;
    p.last_frame = n as u16;
    // c3dio keeps the rate and scale in the header only; readers such as ezc3d look for them
    // among the POINT parameters as well.
    c3d.parameters.insert("POINT", "RATE", c3dio::Parameter::float(fps as f32));
    c3d.parameters.insert("POINT", "SCALE", c3dio::Parameter::float(-1.0));
    Ok(c3d)
}

/// Writes the C3D to `path` through a temporary file in the same folder and a rename.
pub fn write_c3d(r: &TrackResult, fps: f64, set: MarkerSet, path: &Path) -> Result<()> {
    let c3d = to_c3d(r, fps, set)?;
    let dir = crate::error::folder_of(path);
    // c3dio wants the extension .c3d.
    let tmp = dir.join(format!(".tmp{}.c3d", std::process::id()));
    // c3dio indexes its tables where a malformed value would make it panic; that becomes this
    // file's error, not a crash with the other outputs half written.
    let written =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| c3d.write_path(tmp.clone()).map(|_| ()).map_err(|e| e.to_string())));
    let failed = match written {
        Ok(Ok(())) => None,
        Ok(Err(e)) => Some(e),
        Err(_) => Some("the C3D writer failed".to_string()),
    };
    if let Some(e) = failed {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::invalid(path, format!("cannot write the C3D: {e}")));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}
