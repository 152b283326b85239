//! TRC (OpenSim's marker file) of the tracked joints: the markers of a [`MarkerSet`], metres, Y up.

use super::markers::{position, MarkerSet};
use super::y_up;
use crate::record::TrackResult;
use std::fmt::Write;

pub fn to_trc(r: &TrackResult, fps: f64, file_name: &str, set: MarkerSet) -> String {
    let markers = set.markers();
    let n = r.frames.len();
    let m = markers.len();
    let mut s = format!("PathFileType\t4\t(X/Y/Z)\t{file_name}\n");
    s += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
    let _ = writeln!(s, "{fps:.2}\t{fps:.2}\t{n}\t{m}\tm\t{fps:.2}\t1\t{n}");
    s += "Frame#\tTime";
    for (name, _) in &markers {
        let _ = write!(s, "\t{name}\t\t");
    }
    s += "\n\t";
    for k in 1..=m {
        let _ = write!(s, "\tX{k}\tY{k}\tZ{k}");
    }
    s += "\n\n";
    for (i, f) in r.frames.iter().enumerate() {
        let _ = write!(s, "{}\t{:.6}", i + 1, i as f64 / fps);
        for (_, src) in &markers {
            let p = y_up(position(*src, &f.joints));
            let _ = write!(s, "\t{:.6}\t{:.6}\t{:.6}", p.x, p.y, p.z);
        }
        s.push('\n');
    }
    s
}
