//! Camera videos in: one file per camera (`videos/<camera>.<mp4|mov|avi|mkv>`), decoded in order
//! by Debian's `ffmpeg` program, driven through the `ffmpeg-sidecar` crate, and streamed one RGB
//! frame at a time (a video is never held in memory whole). Why a separate program rather than
//! libav* bindings: it builds with no C toolchain or headers, every distribution ships it, and a
//! decoder crash cannot take the tracker with it; frames arrive through a pipe at about 9 ms per
//! 1088x1920 frame on two cores (BENCHMARKS.md, "Videos").

use crate::error::{Error, Result};
use ffmpeg_sidecar::command::FfmpegCommand;
use ffmpeg_sidecar::event::{FfmpegEvent, LogLevel};
use ffmpeg_sidecar::iter::FfmpegIterator;
use image::RgbImage;
use std::path::{Path, PathBuf};

/// File extensions read as videos.
pub const VIDEO_EXTENSIONS: [&str; 4] = ["mp4", "mov", "avi", "mkv"];

/// What ffmpeg may do with a capture's video: open files only (`-protocol_whitelist`), and only
/// with the demuxers of [`VIDEO_EXTENSIONS`] (`-format_whitelist`: MP4/MOV, AVI, Matroska), so
/// that a "video" that is an HLS playlist or a concat list cannot make it read other files, and
/// a capture folder named `concat:...` or `http:...` is a folder (the input is given as `file:`).
const INPUT_LIMITS: [&str; 4] = ["-protocol_whitelist", "file", "-format_whitelist", "mov,avi,matroska"];

/// An open video: its size and frame rate, and the decoder's frames in order.
pub struct Video {
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    /// Frames per second, as the container gives it.
    pub fps: f64,
    frames: FfmpegIterator,
    child: ffmpeg_sidecar::child::FfmpegChild,
    errors: Vec<String>,
}

/// Whether the `ffmpeg` program can be run.
pub fn ffmpeg_available() -> bool {
    ffmpeg_sidecar::command::ffmpeg_is_installed()
}

impl Video {
    /// Starts decoding `path`. Fails, naming the file, when ffmpeg is missing or cannot read it.
    pub fn open(path: &Path) -> Result<Video> {
        if !ffmpeg_available() {
            return Err(Error::invalid(
                path,
                "reading videos needs the `ffmpeg` program (Debian/Ubuntu: `apt install ffmpeg`), which is not installed",
            ));
        }
        if !path.is_file() {
            return Err(Error::invalid(path, "missing: no such video file"));
        }
        let abs = std::path::absolute(path).map_err(|e| Error::io(path, e))?;
        let mut input = std::ffi::OsString::from("file:");
        input.push(abs.as_os_str());
        let mut child = FfmpegCommand::new()
            .hide_banner()
            .args(INPUT_LIMITS)
            .input(input)
            .no_audio()
            .rawvideo()
            .spawn()
            .map_err(|e| Error::invalid(path, format!("cannot start ffmpeg: {e}")))?;
        let mut frames = FfmpegIterator::new(&mut child).map_err(|e| Error::invalid(path, format!("ffmpeg: {e}")))?;
        let meta = frames
            .collect_metadata()
            .map_err(|e| Error::invalid(path, format!("not a video ffmpeg can read: {}", first_line(&e.to_string()))))?;
        let stream = meta.input_streams.iter().find_map(|s| s.video_data()).ok_or_else(|| Error::invalid(path, "no video stream"))?;
        let (width, height, fps) = (stream.width, stream.height, stream.fps as f64);
        if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
            return Err(Error::invalid(path, format!("a frame rate of {fps} frames per second (expected more than 0, at most 1000)")));
        }
        if width == 0 || height == 0 {
            return Err(Error::invalid(path, format!("a video stream of {width}x{height} pixels")));
        }
        Ok(Video { path: path.to_path_buf(), width, height, fps, frames, child, errors: Vec::new() })
    }

    /// The next frame, `None` after the last. A decoding error ends the video with an error that
    /// names the file.
    pub fn next_frame(&mut self) -> Option<Result<RgbImage>> {
        for event in self.frames.by_ref() {
            match event {
                FfmpegEvent::OutputFrame(f) => {
                    return Some(
                        RgbImage::from_raw(f.width, f.height, f.data)
                            .ok_or_else(|| Error::invalid(&self.path, "a short frame from ffmpeg")),
                    );
                }
                FfmpegEvent::Error(e) | FfmpegEvent::Log(LogLevel::Error | LogLevel::Fatal, e) => self.errors.push(e),
                _ => {}
            }
        }
        let status = self.child.wait();
        match status {
            Ok(s) if s.success() && self.errors.is_empty() => None,
            Ok(_) | Err(_) => {
                let why = self.errors.first().map_or("ffmpeg failed".to_string(), |e| first_line(e).to_string());
                self.errors.clear();
                Some(Err(Error::invalid(&self.path, format!("the video cannot be decoded to its end (truncated or damaged?): {why}"))))
            }
        }
    }
}

impl Drop for Video {
    fn drop(&mut self) {
        // A video read only in part: stop the decoder rather than let it block on the pipe.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn first_line(s: &str) -> &str {
    s.lines().next().unwrap_or(s).trim()
}

/// The video of camera `name` in `dir` (any of [`VIDEO_EXTENSIONS`]), if there is exactly one.
pub fn find(dir: &Path, name: &str) -> Result<PathBuf> {
    let found: Vec<PathBuf> = VIDEO_EXTENSIONS.iter().map(|e| dir.join(format!("{name}.{e}"))).filter(|p| p.exists()).collect();
    // Not a video to hand to ffmpeg, which would block on a FIFO.
    if let Some(p) = found.iter().find(|p| !p.is_file()) {
        let what = if p.is_dir() { "a folder" } else { "a FIFO, a socket or a device" };
        return Err(Error::invalid(p, format!("is {what}, not a regular file")));
    }
    match found.len() {
        1 => Ok(found.into_iter().next().expect("one")),
        0 => Err(Error::invalid(dir, format!("missing: no video for camera `{name}` ({name}.mp4, .mov, .avi or .mkv)"))),
        _ => Err(Error::invalid(dir, format!("several videos for camera `{name}`: keep one"))),
    }
}
