//! C3D, the motion-capture lab's file, of the same markers as the TRC: metres, Y up (POINT:UNITS
//! "m", X_SCREEN "+X", Y_SCREEN "+Y"), the run's frame rate, floating-point samples, Intel byte
//! order (c3d.org's "The C3D File Format User Guide", 2008: its header, parameter and data
//! sections, each in 512-byte blocks).
//!
//! Written here, not by a crate: the one Rust writer (c3dio 0.8) writes every group without its
//! description's length byte and POINT:FRAMES as a float, which ezc3d (OpenSim's reader) refuses,
//! and leaves out POINT:DATA_START. A file of marker trajectories and no analog channels is a
//! header, a dozen parameters and the samples: this module, tested against ezc3d and the `c3d`
//! package (`tests/c3d_readers.rs`).

use super::markers::{position, MarkerSet};
use super::y_up;
use crate::error::{Error, Result};
use crate::record::TrackResult;
use std::path::Path;

/// POINT:FRAMES is a signed 16-bit integer.
pub const MAX_FRAMES: usize = i16::MAX as usize;

/// C3D's unit of storage.
const BLOCK: usize = 512;

/// The parameter section's and the header's key byte.
const KEY: u8 = 0x50;

/// Intel byte order and IEEE floats (84 = 83 + 1).
const PROCESSOR_INTEL: u8 = 84;

/// The parameter section, record by record. Each record's offset to the next is written when the
/// next is added (the last keeps 0, the section's end).
#[derive(Default)]
struct Parameters {
    bytes: Vec<u8>,
    /// Where the last record's offset field is.
    last_offset: Option<usize>,
}

/// A parameter's data: its type byte, dimensions and little-endian bytes.
enum Data {
    Int(i16),
    /// One dimension of unsigned words.
    Words(Vec<u16>),
    Float(f32),
    Text(String),
    Texts(Vec<String>),
}

impl Data {
    fn encode(&self) -> (i8, Vec<u8>, Vec<u8>) {
        match self {
            Data::Int(v) => (2, vec![], v.to_le_bytes().to_vec()),
            Data::Words(v) => (2, vec![v.len() as u8], v.iter().flat_map(|w| w.to_le_bytes()).collect()),
            Data::Float(v) => (4, vec![], v.to_le_bytes().to_vec()),
            Data::Text(s) => (-1, vec![s.len() as u8], s.as_bytes().to_vec()),
            Data::Texts(v) => {
                // Fixed-width, space-padded columns: [width, count].
                let width = v.iter().map(String::len).max().unwrap_or(0).max(1);
                let bytes = v.iter().flat_map(|s| format!("{s:<width$}").into_bytes()).collect();
                (-1, vec![width as u8, v.len() as u8], bytes)
            }
        }
    }
}

impl Parameters {
    /// A record's start: name length, id, name; then room for its offset to the next.
    fn begin(&mut self, id: i8, name: &str) {
        let here = self.bytes.len();
        if let Some(at) = self.last_offset {
            // From the offset field's first byte to the next record's.
            let off = (here - at) as i16;
            self.bytes[at..at + 2].copy_from_slice(&off.to_le_bytes());
        }
        self.bytes.push(name.len() as u8);
        self.bytes.push(id as u8);
        self.bytes.extend_from_slice(name.as_bytes());
        self.last_offset = Some(self.bytes.len());
        self.bytes.extend_from_slice(&[0, 0]);
    }

    fn describe(&mut self, text: &str) {
        self.bytes.push(text.len() as u8);
        self.bytes.extend_from_slice(text.as_bytes());
    }

    /// Group `id` (1, 2, ...; stored negated).
    fn group(&mut self, id: i8, name: &str, text: &str) {
        self.begin(-id, name);
        self.describe(text);
    }

    fn param(&mut self, group: i8, name: &str, data: Data, text: &str) {
        self.begin(group, name);
        let (kind, dims, bytes) = data.encode();
        self.bytes.push(kind as u8);
        self.bytes.push(dims.len() as u8);
        self.bytes.extend_from_slice(&dims);
        self.bytes.extend_from_slice(&bytes);
        self.describe(text);
    }

    /// The section in whole blocks, after its four-byte head.
    fn blocks(self) -> Vec<u8> {
        let count = (4 + self.bytes.len()).div_ceil(BLOCK);
        let mut out = vec![1, KEY, count as u8, PROCESSOR_INTEL];
        out.extend(self.bytes);
        out.resize(count * BLOCK, 0);
        out
    }
}

/// The C3D file of `r`'s markers under `set`, at `fps`.
pub fn to_c3d(r: &TrackResult, fps: f64, set: MarkerSet) -> Result<Vec<u8>> {
    let markers = set.markers();
    let n = r.frames.len();
    if n == 0 || n > MAX_FRAMES {
        return Err(Error::Usage(format!("{n} frames: a C3D holds 1 to {MAX_FRAMES}")));
    }
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::Usage(format!("frame rate {fps}: a C3D needs a positive one")));
    }
    let (points, rate) = (markers.len() as i16, fps as f32);
    let labels: Vec<String> = markers.iter().map(|(name, _)| name.to_string()).collect();
    let p = |data_start: i16| {
        let mut p = Parameters::default();
        p.group(1, "POINT", "3-D marker trajectories");
        p.param(1, "USED", Data::Int(points), "markers per frame");
        p.param(1, "FRAMES", Data::Int(n as i16), "frames");
        p.param(1, "DATA_START", Data::Int(data_start), "first block of the samples");
        p.param(1, "SCALE", Data::Float(-1.0), "negative: floating-point samples");
        p.param(1, "RATE", Data::Float(rate), "frames per second");
        p.param(1, "UNITS", Data::Text("m".into()), "metres");
        p.param(1, "LABELS", Data::Texts(labels.clone()), "marker names");
        p.param(1, "DESCRIPTIONS", Data::Texts(labels.iter().map(|_| "vk-posetrack".into()).collect()), "marker descriptions");
        p.param(1, "X_SCREEN", Data::Text("+X".into()), "X to the right on screen");
        p.param(1, "Y_SCREEN", Data::Text("+Y".into()), "Y up on screen");
        p.group(2, "ANALOG", "analog channels (none)");
        p.param(2, "USED", Data::Int(0), "channels");
        p.param(2, "RATE", Data::Float(0.0), "samples per second: 0, none");
        p.group(3, "TRIAL", "the trial's frames");
        // 32-bit frame numbers as two words, low first.
        p.param(3, "ACTUAL_START_FIELD", Data::Words(vec![1, 0]), "first frame");
        p.param(3, "ACTUAL_END_FIELD", Data::Words(vec![n as u16, (n >> 16) as u16]), "last frame");
        p.group(4, "MANUFACTURER", "the software that wrote the file");
        p.param(4, "COMPANY", Data::Text("vk-posetrack".into()), "");
        p.param(4, "SOFTWARE", Data::Text("vk-posetrack".into()), "");
        p.param(4, "VERSION_LABEL", Data::Text(env!("CARGO_PKG_VERSION").into()), "");
        p.blocks()
    };
    // The data start depends on the parameters' length, which does not depend on its value.
    let data_start = 2 + p(0).len() / BLOCK;
    let params = p(data_start as i16);

    let mut head = vec![0u8; BLOCK];
    let mut word = |w: usize, bytes: &[u8]| head[2 * (w - 1)..2 * (w - 1) + bytes.len()].copy_from_slice(bytes);
    word(1, &[2, KEY]);
    word(2, &points.to_le_bytes());
    word(3, &0i16.to_le_bytes()); // analog samples per frame
    word(4, &1u16.to_le_bytes()); // first frame
    word(5, &(n as u16).to_le_bytes()); // last frame
    word(6, &0i16.to_le_bytes()); // largest gap filled
    word(7, &(-1.0f32).to_le_bytes()); // scale: floats
    word(9, &(data_start as u16).to_le_bytes());
    word(10, &0i16.to_le_bytes()); // analog samples per channel and frame
    word(11, &rate.to_le_bytes());

    let mut file = head;
    file.extend(params);
    for f in &r.frames {
        for (_, src) in &markers {
            let p = y_up(position(*src, &f.joints));
            // x, y, z and the residual word: 0, a measured point of no stated residual.
            for v in [p.x, p.y, p.z, 0.0] {
                file.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    file.resize(file.len().div_ceil(BLOCK) * BLOCK, 0);
    Ok(file)
}

/// Writes the C3D to `path` through a temporary file in the same folder and a rename.
pub fn write_c3d(r: &TrackResult, fps: f64, set: MarkerSet, path: &Path) -> Result<()> {
    crate::error::write_atomic(path, &to_c3d(r, fps, set)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_record_points_at_the_next_and_the_last_ends_the_section() {
        let mut p = Parameters::default();
        p.group(1, "POINT", "g");
        p.param(1, "USED", Data::Int(3), "d");
        p.param(1, "LABELS", Data::Texts(vec!["A".into(), "BCD".into()]), "");
        let bytes = p.blocks();
        assert_eq!(&bytes[..4], &[1, KEY, 1, PROCESSOR_INTEL]);
        // Walk the records as a reader does.
        let (mut at, mut names) = (4, vec![]);
        loop {
            let len = bytes[at] as usize;
            names.push(String::from_utf8(bytes[at + 2..at + 2 + len].to_vec()).unwrap());
            let field = at + 2 + len;
            let off = i16::from_le_bytes([bytes[field], bytes[field + 1]]) as usize;
            if off == 0 {
                // The labels: type -1, two dimensions [3, 2], "A  BCD", no description.
                assert_eq!(&bytes[field + 2..field + 12], &[0xff, 2, 3, 2, b'A', b' ', b' ', b'B', b'C', b'D']);
                assert_eq!(bytes[field + 12], 0);
                break;
            }
            at = field + off;
        }
        assert_eq!(names, ["POINT", "USED", "LABELS"]);
        // The group's id is negative, its parameter's the same id positive.
        assert_eq!((bytes[5] as i8, bytes[4 + 2 + 5 + 2 + 2 + 1] as i8), (-1, 1));
    }
}
