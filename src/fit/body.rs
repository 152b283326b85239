//! `fit-body` start to finish: a capture's first frames loaded (with their keypoints where given),
//! the subject's height fitted, then, where asked, the limbs' lengths and the build, and the body
//! file written. The searches are [`super`]'s; this is their sequence.

use super::{fit_height, fit_scales, height_warning, HeightScore, ScaleScore, GIRTHS, LIMBS};
use crate::body::{BodyDims, BodyModel};
use crate::capture::LoadOptions;
use crate::error::{Error, Result};
use crate::pso::PsoConfig;
use crate::select::BackendSpec;
use std::path::{Path, PathBuf};

/// What `fit-body` fits and how it tracks.
#[derive(Debug, Clone)]
pub struct BodyFitOptions {
    /// The capture's load options (its frame range: the frames to fit on).
    pub load: LoadOptions,
    /// Body file to scale (default: the adult default).
    pub base: Option<PathBuf>,
    /// Then the legs' and the arms' lengths ([`LIMBS`]), and the build ([`GIRTHS`]).
    pub limbs: bool,
    pub girths: bool,
    /// 2-D keypoints: their person is left out of a background learnt from the recording, and
    /// they are in the fitness of the fitting runs.
    pub keypoints: Option<PathBuf>,
    /// Where `keypoints` is not given: the built-in detector, and whom it follows (its folder is
    /// a temporary one, for the frames fitted on).
    pub detector: crate::detect::DetectorChoice,
    pub person: crate::detect::Person,
    pub cfg: PsoConfig,
    pub levels: u32,
    pub backend: BackendSpec,
    /// Replace an existing body file.
    pub force: bool,
}

impl Default for BodyFitOptions {
    fn default() -> Self {
        BodyFitOptions {
            load: LoadOptions { frames: Some(0..1), ..LoadOptions::default() },
            base: None,
            limbs: false,
            girths: false,
            keypoints: None,
            detector: Default::default(),
            person: Default::default(),
            cfg: PsoConfig::default(),
            levels: crate::body::DEFAULT_LEVELS,
            backend: BackendSpec::default(),
            force: false,
        }
    }
}

/// A finished fit: the body written, and every candidate's score.
pub struct BodyFit {
    pub dims: BodyDims,
    pub heights: Vec<HeightScore>,
    /// The limbs' candidates, and the legs' and arms' scales of the fitted height's body.
    pub limbs: Option<(Vec<ScaleScore>, f32, f32)>,
    /// The build's candidates, and the girths' scale of the body before.
    pub girths: Option<(Vec<ScaleScore>, f32)>,
    /// Said where the fitted height is implausible ([`height_warning`]).
    pub warning: Option<String>,
}

/// Fits the subject of the capture in `capture_dir` as `opts` ask and writes the body file `out`
/// (refused where it exists, unless `opts.force`, before any work); lines for the user (the
/// keypoints found, each backend opened) go to `lines`.
pub fn fit_body(capture_dir: &Path, out: &Path, opts: &BodyFitOptions, lines: &mut dyn FnMut(&str)) -> Result<BodyFit> {
    if !opts.force && out.exists() {
        return Err(Error::invalid(out, "already exists (pass `force` to replace it)"));
    }
    // The detector's folder lives as long as the load that reads it.
    let mut scratch = None;
    let keypoints = match &opts.keypoints {
        Some(k) => Some(k.clone()),
        None if crate::detect::runs(capture_dir, &opts.load, opts.detector) => {
            let tmp =
                tempfile::Builder::new().prefix("vk-posetrack-fit-body-").tempdir().map_err(|e| Error::io(std::env::temp_dir(), e))?;
            let dir = scratch.insert(tmp).path().join(crate::detect::FOLDER);
            crate::detect::keypoints_for(capture_dir, &opts.load, opts.detector, &opts.person, &dir, lines)?
        }
        None => None,
    };
    let load = LoadOptions { person: keypoints.clone(), ..opts.load.clone() };
    let loaded = crate::capture::load_with_keypoints(capture_dir, &load, keypoints.as_deref())?;
    loaded.summary.iter().for_each(|l| lines(l));
    let capture = loaded.capture;
    let base = opts.base.as_deref().map(BodyDims::load).transpose()?.unwrap_or_default();
    let (cfg, levels) = (opts.cfg, opts.levels);
    let mut make = |m: &BodyModel| {
        let opened = opts.backend.open(m, &capture.cameras, cfg)?;
        lines(&opened.why);
        Ok(opened.backend)
    };
    let (mut dims, heights) = fit_height(&capture, base, levels, cfg, &mut make)?;
    let mut fit = BodyFit { dims, heights, limbs: None, girths: None, warning: None };
    if opts.limbs {
        let (limbs, table) = fit_scales(&capture, dims, &LIMBS, levels, cfg, &mut make)?;
        fit.limbs = Some((table, limbs.thigh / dims.thigh, limbs.forearm / dims.forearm));
        dims = limbs;
    }
    if opts.girths {
        let (girths, table) = fit_scales(&capture, dims, &GIRTHS, levels, cfg, &mut make)?;
        fit.girths = Some((table, girths.thigh_radius / dims.thigh_radius));
        dims = girths;
    }
    crate::error::write_atomic(out, dims.to_toml_string().as_bytes())?;
    fit.warning = height_warning(dims.height());
    fit.dims = dims;
    Ok(fit)
}
