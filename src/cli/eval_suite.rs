//! `eval-suite`: the accuracy suite (`vk_posetrack::suite`) over a folder of motion clips.

use super::track::{BackendKind, EngineArgs};
use std::path::PathBuf;
use vk_posetrack::suite::{self, Form, SuiteOutput};

#[derive(clap::Args, Clone)]
pub struct Args {
    /// A folder of BVH motion clips (for example ../shared/data/motions)
    pub motions: PathBuf,
    /// full: every frame at the paper's rig (10 views, 720x576); quick: each clip's hardest 16
    /// frames at 6 views of 240x192; small: 4 of those frames (CI)
    #[arg(long, default_value = "quick")]
    pub form: Form,
    /// Start every stretch from nothing (automatic initialisation) instead of its first true pose
    /// (the full form always does)
    #[arg(long)]
    pub cold: bool,
    /// Also write every clip's poses (<clip>.poses.json), suite.json and suite.md into this folder
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace files of an earlier suite in --out
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Synthetic 2-D keypoints of the ground truth beside the silhouettes (--keypoints, and their
    /// faults), tracked with the keypoint term
    #[command(flatten)]
    pub keypoints: super::synth::KeypointArgs,
    #[command(flatten)]
    pub pso: super::pso_args::PsoArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = a.pso.config()?;
    let out = a.out.as_deref().map(|o| SuiteOutput::prepare(o, &a.motions, a.force)).transpose()?;
    let engine = a.engine.clone();
    let make = |model: &vk_posetrack::body::BodyModel, cams: &[vk_posetrack::camera::Camera]| {
        engine.backend(BackendKind::Auto, model, cams, cfg).map_err(|e| vk_posetrack::Error::Usage(format!("{e:#}")))
    };
    eprintln!("{}", suite::TABLE_HEADER);
    let mut write_err = None;
    let filming = suite::Filming { form: a.form, cold: a.cold, keypoints: a.keypoints.noise()? };
    let report = suite::run(&a.motions, filming, cfg, a.pso.levels(), make, |r, run| {
        eprintln!("{}", suite::table_row(r));
        if let Some(e) = out.as_ref().and_then(|o| o.write_clip(&r.clip, run).err()) {
            write_err.get_or_insert(e);
        }
    })?;
    if let Some(e) = write_err {
        return Err(e.into());
    }
    println!("{}", suite::table(&report));
    if let Some(out) = &out {
        out.write_report(&report)?;
    }
    Ok(())
}
