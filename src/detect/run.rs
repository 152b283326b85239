//! The detector over a capture's pictures: the person chosen across views in the first frame
//! (`choose`), then followed in each camera (`follow`, cameras in parallel), written as a keypoint
//! folder that everything reading `--keypoints` reads: `<camera>_json/<camera>_<frame>.json`
//! (OpenPose JSON, MediaPipe-33 keypoints, as Pose2Sim lays out its `pose/`), and beside each a
//! `<camera>_mask/<camera>_<frame>.png`, the network's person mask in the picture (8-bit grey of
//! the picture's size, the probability that a pixel is the person; the JSON's `mask_square` says
//! which square of the picture the network saw: centre x, centre y, side, angle). The folder is made under a
//! random name beside its place and moved there when complete, with a `detector.json` that says
//! what it was made from, so that a later run of the same take and settings reuses it.

use super::blazepose::Square;
use super::choose::choose_person;
use super::follow::{detect_all, Follower, Found};
use super::model::{Networks, DETECTOR, LANDMARK};
use super::person::{Person, SeedBox};
use crate::camera::Camera;
use crate::capture::Pictures;
use crate::error::{Error, Result};
use image::RgbImage;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The file in a detector's folder that says what it was made from.
pub const MANIFEST: &str = "detector.json";

/// A manifest larger than this is not one (a take of 64 cameras is a few kB).
pub const MAX_MANIFEST_BYTES: u64 = 1 << 20;

/// The layout of the folder this code writes; a folder of another is made again. 2: the masks
/// in the picture (1: over their square).
pub const FORMAT: u32 = 2;

/// What a folder was made from: the networks, the pictures and the person asked for.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// [`FORMAT`] when it was made (absent: 1).
    #[serde(default = "first_format")]
    pub format: u32,
    pub networks: Vec<String>,
    /// Per camera: the pictures' file (or folder), its size in bytes and modification time (s).
    pub pictures: Vec<(String, u64, u64)>,
    /// The person asked for: [`Person::rank`], and its seed box where one was given.
    pub person: usize,
    #[serde(default)]
    pub seed: Option<SeedBox>,
    /// The frames looked at: the first this many of each camera (`None`: all).
    #[serde(default)]
    pub frames: Option<usize>,
    /// Cameras that agreed on the person in the first frame.
    pub views: usize,
    /// Per camera: frames, frames with the person, frames the detector ran on.
    pub found: Vec<(usize, usize, usize)>,
}

impl Manifest {
    /// The person asked for.
    pub fn asked(&self) -> Person {
        Person { rank: self.person, seed: self.seed.clone() }
    }
}

fn first_format() -> u32 {
    1
}

/// The detector's run over one capture.
#[derive(Debug, Clone)]
pub struct Detected {
    /// The keypoint folder.
    pub dir: PathBuf,
    /// Whether it was made now (not reused).
    pub made: bool,
    pub manifest: Manifest,
    /// Lines for the user.
    pub summary: Vec<String>,
}

/// The person `person` (0: the one most cameras see) of the capture's `pictures`, found in the
/// first `upto` frames (or all) of every camera and written to the keypoint folder `dir` (reused
/// where `dir` holds one made from the same pictures and person over as many frames or more;
/// refused where `dir` holds anything else). `Err` inside, with a line saying what the detector
/// saw, where the first frame shows no such person.
pub fn detect_into(
    pictures: &Pictures,
    cams: &[Camera],
    dir: &Path,
    person: &Person,
    upto: Option<usize>,
) -> Result<std::result::Result<Detected, String>> {
    let stamp = stamp_of(pictures, person, upto)?;
    if let Some(old) = reusable(dir, &stamp)? {
        let summary = describe(cams, &old, false);
        return Ok(Ok(Detected { dir: dir.to_path_buf(), made: false, manifest: old, summary }));
    }
    let nets = Networks::get()?;
    let first: Vec<Vec<_>> = (0..cams.len()).into_par_iter().map(|c| detect_all(nets, &pictures.first_frame(c)?)).collect::<Result<_>>()?;
    let Some(chosen) = choose_person(cams, &first, person).map_err(Error::Usage)? else {
        let seen: Vec<String> = cams.iter().zip(&first).map(|(c, f)| format!("{} {}", c.name, f.len())).collect();
        return Ok(Err(format!("the built-in detector found no {person} in the first frame (people per camera: {})", seen.join(", "))));
    };
    let tmp = crate::partial::Partial::beside(dir)?;
    let found = first
        .into_par_iter()
        .enumerate()
        .map(|(c, seen)| follow_camera(nets, pictures, (c, &cams[c]), upto, Follower::expecting(chosen.expected[c], seen), tmp.path()))
        .collect::<Result<Vec<_>>>()?;
    let manifest = Manifest { found, views: chosen.views, ..stamp };
    let text = serde_json::to_string_pretty(&manifest).expect("a manifest serialises");
    crate::error::write_new(&tmp.path().join(MANIFEST), text.as_bytes())?;
    if dir.exists() {
        // Only a folder of ours (`reusable` checked) is replaced.
        std::fs::remove_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    tmp.persist(dir)?;
    let summary = describe(cams, &manifest, true);
    Ok(Ok(Detected { dir: dir.to_path_buf(), made: true, manifest, summary }))
}

/// The detector's folder `dir` made earlier (the capture's own `pose/`, where `segment` puts it)
/// from these `pictures` for `person` over the first `upto` frames or more; `None` where `dir`
/// is absent, someone else's (Pose2Sim's `pose/`, say), unreadable or made from other pictures.
pub fn made_before(pictures: &Pictures, cams: &[Camera], dir: &Path, person: &Person, upto: Option<usize>) -> Result<Option<Detected>> {
    if !ours(dir) {
        return Ok(None);
    }
    let old = reusable(dir, &stamp_of(pictures, person, upto)?).ok().flatten();
    Ok(old.map(|m| Detected { dir: dir.to_path_buf(), made: false, summary: describe(cams, &m, false), manifest: m }))
}

/// What a folder made now from `pictures` for `person` would say it was made from.
fn stamp_of(pictures: &Pictures, person: &Person, upto: Option<usize>) -> Result<Manifest> {
    let networks = vec![DETECTOR.sha256.into(), LANDMARK.sha256.into()];
    let pictures = stamps(pictures)?;
    Ok(Manifest {
        format: FORMAT,
        networks,
        pictures,
        person: person.rank,
        seed: person.seed.clone(),
        frames: upto,
        views: 0,
        found: vec![],
    })
}

/// Whether `dir` is a folder (not a link) with a manifest that is a plain file of a manifest's
/// size (a FIFO or a device would hang the read).
fn ours(dir: &Path) -> bool {
    let plain = |p: &Path, dir: bool| {
        std::fs::symlink_metadata(p).is_ok_and(|m| if dir { m.is_dir() } else { m.is_file() && m.len() <= MAX_MANIFEST_BYTES })
    };
    plain(dir, true) && plain(&dir.join(MANIFEST), false)
}

/// The old manifest of `dir` if it matches `stamp` (its findings kept); `None` where there is no
/// folder or one made from other pictures; an error where `dir` is not a detector's folder.
fn reusable(dir: &Path, stamp: &Manifest) -> Result<Option<Manifest>> {
    if !dir.exists() {
        return Ok(None);
    }
    let path = dir.join(MANIFEST);
    if !ours(dir) {
        return Err(Error::invalid(dir, format!("exists and is not the built-in detector's folder (no {MANIFEST}): move it away")));
    }
    let text = crate::error::read_text(&path)?;
    let old: Manifest = serde_json::from_str(&text).map_err(|e| Error::invalid(&path, format!("not a detector manifest: {e}")))?;
    let covers = match (old.frames, stamp.frames) {
        (None, _) => true,
        (Some(had), Some(want)) => had >= want,
        (Some(_), None) => false,
    };
    let same = old.format == stamp.format
        && old.networks == stamp.networks
        && old.pictures == stamp.pictures
        && old.person == stamp.person
        && old.seed == stamp.seed;
    let same = same && covers;
    Ok(same.then_some(old))
}

/// Each camera's pictures (its video, or its images' folder), by their bytes and latest
/// modification time (s).
fn stamps(pictures: &Pictures) -> Result<Vec<(String, u64, u64)>> {
    pictures
        .files()
        .iter()
        .map(|(source, files)| {
            let (mut bytes, mut latest) = (0u64, 0u64);
            for p in files {
                let m = std::fs::metadata(p).map_err(|e| Error::io(p, e))?;
                let t = m.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map_or(0, |d| d.as_secs());
                (bytes, latest) = (bytes.saturating_add(m.len()), latest.max(t));
            }
            Ok((source.display().to_string(), bytes, latest))
        })
        .collect()
}

/// One camera's frames followed and written into `dir`: frames, frames found, detector runs.
fn follow_camera(
    nets: &Networks,
    pictures: &Pictures,
    (cam_index, cam): (usize, &Camera),
    upto: Option<usize>,
    mut follower: Follower,
    dir: &Path,
) -> Result<(usize, usize, usize)> {
    let (json, masks) = (dir.join(format!("{}_json", cam.name)), dir.join(format!("{}_mask", cam.name)));
    for d in [&json, &masks] {
        std::fs::create_dir(d).map_err(|e| Error::io(d, e))?;
    }
    let (mut frames, mut seen) = (0, 0);
    pictures.each_frame(cam_index, upto, |number, img: &RgbImage| {
        let found = follower.step(nets, img)?;
        let name = format!("{}_{number:06}", cam.name);
        if let Some(f) = &found {
            write_mask(&masks.join(format!("{name}.png")), f, img.width(), img.height())?;
            seen += 1;
        }
        crate::error::write_new(&json.join(format!("{name}.json")), keypoint_json(found.as_ref()).as_bytes())?;
        frames += 1;
        Ok(())
    })?;
    Ok((frames, seen, follower.detector_runs))
}

/// OpenPose JSON of one frame: the person's 33 keypoints (x, y, visibility) and mask square.
pub fn keypoint_json(found: Option<&Found>) -> String {
    let people: Vec<serde_json::Value> = found
        .map(|f| {
            let kp: Vec<f32> = f.landmarks.points.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
            let Square { cx, cy, side, angle } = f.square;
            serde_json::json!({ "person_id": [-1], "pose_keypoints_2d": kp, "mask_square": [cx, cy, side, angle] })
        })
        .into_iter()
        .collect();
    serde_json::json!({ "version": 1.3, "people": people }).to_string()
}

fn write_mask(path: &Path, f: &Found, width: u32, height: u32) -> Result<()> {
    let img = super::blazepose::mask_in_picture(&f.mask, &f.square, width, height);
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).map_err(|e| Error::invalid(path, e.to_string()))?;
    crate::error::write_new(path, &bytes)
}

/// One line per camera: frames with the person, and how often the detector ran.
fn describe(cams: &[Camera], m: &Manifest, made: bool) -> Vec<String> {
    let how = if made { "chosen," } else { "reused from an earlier run," };
    let mut v = vec![format!("built-in detector: {} {how} seen by {} of {} cameras in the first frame", m.asked(), m.views, cams.len())];
    for (c, (frames, seen, runs)) in cams.iter().zip(&m.found) {
        v.push(format!("built-in detector: {}: the person in {seen} of {frames} frames (full detector on {runs})", c.name));
    }
    v
}
