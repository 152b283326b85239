//! CSV of the tracked 3-D joints: one row per frame, `frame,time_s` then `x,y,z` of every joint in
//! metres, in the tracker's world (Z up).

use crate::record::TrackResult;
use std::fmt::Write;

pub fn to_csv(r: &TrackResult, fps: f64) -> String {
    let mut s = String::from("frame,time_s");
    for n in &r.joint_names {
        let _ = write!(s, ",{n}_x,{n}_y,{n}_z");
    }
    s.push('\n');
    for (i, f) in r.frames.iter().enumerate() {
        let _ = write!(s, "{},{:.6}", f.frame, i as f64 / fps);
        for j in &f.joints {
            let _ = write!(s, ",{:.6},{:.6},{:.6}", j[0], j[1], j[2]);
        }
        s.push('\n');
    }
    s
}
