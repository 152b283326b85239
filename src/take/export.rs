//! `export` start to finish: a finished run's (or a synthetic capture's ground truth's) export
//! set written again, at another frame rate or in another marker set, without tracking. Under
//! the folder's lock and as one set, as `track` writes it (`crate::outdir`): an export beside a
//! running `track`, or killed half-way, never leaves files of two sets.

use crate::error::{Error, Result};
use crate::export::{write_all, MarkerSet, FILES};
use crate::record::TrackResult;
use std::path::{Path, PathBuf};

/// What to export, and where.
#[derive(Debug, Clone, Default)]
pub struct ExportOptions {
    /// Frame rate of the BVH and TRC (default: the one poses.json records).
    pub fps: Option<f64>,
    pub markers: MarkerSet,
    /// The run is a synthetic capture: export its ground truth (with its body.toml's bones).
    pub truth: bool,
    /// The folder to write into (default: the run's; needed with `truth`, so that nothing is
    /// written into a capture). Made if missing.
    pub out: Option<PathBuf>,
    /// Replace existing exports.
    pub force: bool,
    /// The smoothing: `None`, the one the run's poses.json records (none for a ground truth),
    /// made again at the export's frame rate.
    pub filter: Option<crate::filter::Filter>,
}

/// A finished export: the run as exported, where, and the file it was read from.
pub struct Exported {
    pub run: TrackResult,
    pub dir: PathBuf,
    pub source: PathBuf,
}

/// Exports the run at `run` (its folder, or its poses.json; a capture's folder with `truth`).
pub fn export_run(run: &Path, opts: &ExportOptions) -> Result<Exported> {
    let (dir, path) = match run.is_dir() {
        true => (run.to_path_buf(), run.join(if opts.truth { "ground_truth.json" } else { "poses.json" })),
        false => (run.parent().unwrap_or(".".as_ref()).to_path_buf(), run.to_path_buf()),
    };
    let mut r = if opts.truth {
        let gt = crate::capture::GroundTruth::load(&path)?;
        let body_file = dir.join("body.toml");
        let body = body_file.exists().then(|| crate::body::BodyDims::load(&body_file)).transpose()?;
        TrackResult::from_truth(&gt, body, &path)?
    } else {
        TrackResult::load(&path)?
    };
    let dir = match &opts.out {
        Some(out) => out.clone(),
        None if opts.truth => return Err(Error::Usage("`truth` needs `out` (the capture is not written into)".into())),
        None => dir,
    };
    if let Some(f) = opts.fps {
        crate::limits::fps(f).map_err(|e| Error::Usage(format!("`fps` {e}")))?;
        r.fps = f;
    }
    let recorded = r.filtered.as_ref().map(|f| f.filter);
    if let Some(f) = opts.filter.or(recorded) {
        r.filter_with(&f)?;
    }
    for name in FILES {
        let p = dir.join(name);
        if !opts.force && p.exists() {
            return Err(Error::invalid(&p, "already exists (pass `force` to replace it)"));
        }
    }
    // Opened only once everything is checked, so that a refused export leaves no folder behind.
    let out = crate::outdir::OutDir::open(&dir)?;
    write_all(&r, &out.staging()?, opts.markers)?;
    out.commit()?;
    Ok(Exported { run: r, dir, source: path })
}
