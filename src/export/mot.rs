//! OpenSim's motion file (`.mot`, a Storage) of the tracker's own 32 DOF values per frame:
//! rotations in degrees, the root's translation in metres, so that its angles can be plotted in
//! OpenSim beside inverse kinematics'. The values are the tracker's, in its world (Z up); they are
//! not the joint coordinates of an OpenSim model.

use crate::body::skeleton::{Param, DOFS};
use crate::record::TrackResult;
use std::fmt::Write;

pub fn to_mot(r: &TrackResult, fps: f64, file_name: &str) -> String {
    let mut s = format!("{file_name}\nversion=1\nnRows={}\nnColumns={}\ninDegrees=yes\nendheader\ntime", r.frames.len(), DOFS.len() + 1);
    for d in DOFS {
        let _ = write!(s, "\t{}", d.name);
    }
    s.push('\n');
    for (i, f) in r.frames.iter().enumerate() {
        let _ = write!(s, "{:.6}", i as f64 / fps);
        for (d, v) in DOFS.iter().zip(&f.pose) {
            let v = if matches!(d.param, Param::Translate(_)) { *v as f64 } else { (*v as f64).to_degrees() };
            let _ = write!(s, "\t{v:.6}");
        }
        s.push('\n');
    }
    s
}
