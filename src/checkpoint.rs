//! A run's checkpoint: its finished frames, appended as each completes, so that an interrupted run
//! can go on from its last finished frame (`track --resume`) and end with the poses an
//! uninterrupted run gives.
//!
//! The file is `OUT/.vk-posetrack.checkpoint`, JSON lines: a header (the format and a
//! fingerprint of the run's settings), then one `FrameResult` per line. Each line is flushed to the
//! operating system as it is written, so a killed process loses at most the line it was writing;
//! a torn last line is dropped on resuming. The file goes once the run's outputs are committed.

use crate::error::{Error, Result};
use crate::record::FrameResult;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The checkpoint's name inside the output folder.
pub const FILE: &str = ".vk-posetrack.checkpoint";
const FORMAT: u32 = 1;

#[derive(serde::Serialize, serde::Deserialize)]
struct Header {
    format: u32,
    /// What the poses depend on: the capture, the frames, the settings, the body.
    settings: String,
}

/// An open checkpoint, appended to as frames finish.
pub struct Checkpoint {
    path: PathBuf,
    file: std::fs::File,
}

impl Checkpoint {
    /// Whether `dir` holds a checkpoint (an interrupted run).
    pub fn exists(dir: &Path) -> bool {
        dir.join(FILE).exists()
    }

    /// A new checkpoint in `dir` for a run whose settings are `settings`, holding `done` (frames
    /// kept from an earlier checkpoint); an existing one is replaced.
    pub fn create(dir: &Path, settings: &str, done: &[FrameResult]) -> Result<Checkpoint> {
        let path = dir.join(FILE);
        let mut text = serde_json::to_string(&Header { format: FORMAT, settings: settings.into() }).expect("a header serialises");
        text.push('\n');
        for f in done {
            text += &serde_json::to_string(f).map_err(|e| Error::invalid(&path, e.to_string()))?;
            text.push('\n');
        }
        let file = crate::error::write_atomic_open(&path, text.as_bytes())?;
        Ok(Checkpoint { path, file })
    }

    /// The finished frames of the checkpoint in `dir`, which must have been written with the same
    /// `settings` and hold at most `max_frames` frames; a torn last line (a kill while it was
    /// written) is left out.
    pub fn load(dir: &Path, settings: &str, max_frames: usize) -> Result<Vec<FrameResult>> {
        let path = dir.join(FILE);
        let text = crate::error::read_own_text(&path)?;
        let mut lines = text.split_inclusive('\n').enumerate();
        let header: Header = match lines.next() {
            Some((_, l)) => serde_json::from_str(l).map_err(|e| Error::invalid(&path, format!("line 1: not a checkpoint header ({e})")))?,
            None => return Err(Error::invalid(&path, "empty: not a checkpoint")),
        };
        if header.format != FORMAT {
            return Err(Error::invalid(&path, format!("checkpoint format {} (this build reads {FORMAT})", header.format)));
        }
        if header.settings != settings {
            return Err(Error::invalid(
                &path,
                "the interrupted run had other settings (capture, frames, cameras, body or PSO); \
                 give the same ones to resume it, or `force` to start again",
            ));
        }
        let mut frames = Vec::new();
        for (i, line) in lines {
            let torn = !line.ends_with('\n');
            match serde_json::from_str::<FrameResult>(line) {
                Ok(f) => {
                    f.check().map_err(|e| Error::invalid(&path, format!("line {}: {e}", i + 1)))?;
                    // A resumed frame seeds the next one's search: its DOFs must be ones the
                    // tracker could have found.
                    if let Some((d, v)) =
                        crate::body::skeleton::DOFS.iter().zip(f.pose).find(|(d, v)| !(*v >= d.lo - 1e-3 && *v <= d.hi + 1e-3))
                    {
                        return Err(Error::invalid(
                            &path,
                            format!("line {}: {} = {v} is outside its bounds {} to {}", i + 1, d.name, d.lo, d.hi),
                        ));
                    }
                    frames.push(f)
                }
                Err(_) if torn => break,
                Err(e) => return Err(Error::invalid(&path, format!("line {}: {e}", i + 1))),
            }
            if frames.len() > max_frames {
                return Err(Error::invalid(&path, format!("more than the run's {max_frames} frames")));
            }
        }
        Ok(frames)
    }

    /// Appends one finished frame.
    pub fn append(&mut self, f: &FrameResult) -> Result<()> {
        let mut line = serde_json::to_string(f).map_err(|e| Error::invalid(&self.path, e.to_string()))?;
        line.push('\n');
        self.file.write_all(line.as_bytes()).and_then(|_| self.file.flush()).map_err(|e| Error::io(&self.path, e))
    }

    /// The run's outputs are in place: the checkpoint is no longer needed.
    pub fn remove(self) -> Result<()> {
        drop(self.file);
        std::fs::remove_file(&self.path).map_err(|e| Error::io(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(i: u32) -> FrameResult {
        FrameResult {
            frame: format!("{i:06}"),
            pose: [0.1 * i as f32; 32],
            joints: vec![[1.0 / 3.0, 2.0, 3.0]; 21],
            // Frame 1's came back one ulp off (…5666 as …566) before serde_json's float_roundtrip:
            // a resumed batch take then differed from the serial one (tests/slurm/run.sh).
            fitness: if i == 1 { 2.0531860749185666 } else { 1.0 / 7.0 },
            iterations: 100 + i,
            seconds: 0.5,
            recovered: false,
            views: 4,
            carried: false,
            cut: vec![1],
        }
    }

    #[test]
    fn frames_come_back_to_the_bit_and_a_torn_line_is_dropped() {
        let d = tempfile::tempdir().unwrap();
        let mut c = Checkpoint::create(d.path(), "s", &[frame(0)]).unwrap();
        c.append(&frame(1)).unwrap();
        drop(c);
        let mut text = std::fs::read_to_string(d.path().join(FILE)).unwrap();
        text += "{\"frame\": \"00000";
        std::fs::write(d.path().join(FILE), &text).unwrap();
        let got = Checkpoint::load(d.path(), "s", 10).unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!((got[1].pose, got[1].fitness, got[1].joints[0]), (frame(1).pose, frame(1).fitness, frame(1).joints[0]));
        assert_eq!(got[1].fitness.to_bits(), 2.0531860749185666f64.to_bits());
        let e = Checkpoint::load(d.path(), "other", 10).err().unwrap().to_string();
        assert!(e.contains(FILE) && e.contains("other settings"), "{e}");
        let e = Checkpoint::load(d.path(), "s", 1).err().unwrap().to_string();
        assert!(e.contains("more than"), "{e}");
        // A broken line that is not the last is an error, not a shorter run.
        std::fs::write(d.path().join(FILE), text.replace("\"frame\":\"000000\"", "\"frame\":")).unwrap();
        let e = Checkpoint::load(d.path(), "s", 10).err().unwrap().to_string();
        assert!(e.contains("line 2"), "{e}");
    }

    /// A frame that no run could have written (20 joints, a DOF past its bound) is refused by
    /// its line, not resumed (it indexed out of bounds in the exports before).
    #[test]
    fn an_edited_frame_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let mut short = frame(0);
        short.joints.pop();
        let mut wild = frame(0);
        wild.pose[3] = 100.0;
        for (f, says) in [(short, "20 joints"), (wild, "torso_alpha = 100 is outside its bounds")] {
            drop(Checkpoint::create(d.path(), "s", &[f]).unwrap());
            let e = Checkpoint::load(d.path(), "s", 10).err().unwrap().to_string();
            assert!(e.contains("line 2") && e.contains(says), "{e}");
        }
    }
}
