//! `VulkanBackend`: the tracker's `Backend` on the GPU engine.

use super::abi::{State, Step, MAX_DOFS, MAX_FRAME_STEPS};
use super::context::{Context, ContextOptions};
use super::engine::{Engine, EngineConfig};
use super::segment::DeviceSegmenter;
use crate::backend::Backend;
use crate::body::{BodyModel, Pose};
use crate::camera::Camera;
use crate::pso::swarm::{StepJob, StepResult};
use crate::pso::PsoConfig;
use crate::segment::frame::{MaskSummary, Picture, PictureFrame};
use crate::segment::SegmentConfig;
use crate::silhouette::Bitmask;
use crate::{Error, Result};
use std::sync::Arc;

/// PSO iterations per submission by default (BENCHMARKS.md, "NVIDIA H100", iterations per submission).
pub const DEFAULT_BATCH: u32 = 32;

pub struct VulkanBackend {
    /// Each camera's segmentation on the device, writing into the engine's observed silhouettes,
    /// with the settings they were made for; dropped before the engine.
    segmenters: Option<(SegmentConfig, Vec<DeviceSegmenter>)>,
    /// Whether [`Backend::load_pictures`] is offered (`set_segment_on`; not by default).
    pub segment_on_device: bool,
    /// Frames whose pictures were segmented on the device so far, and of those whose
    /// silhouettes were read back (the checks' frames).
    pub frames_segmented: u64,
    pub frames_read_back: u64,
    pub engine: Engine,
    pub cfg: PsoConfig,
}

/// The inertia schedule of one step as the GPU reads it: `w` for every value of the counter `k`
/// until the first `w < w_stop`, and that `k`. `x` is accumulated in `f32` exactly as
/// `cpu::best_update` does, so both backends stop after the same iteration.
pub fn inertia_table(cfg: &PsoConfig, x0: f32) -> (Vec<f32>, u32) {
    let mut x = x0;
    let mut w = Vec::new();
    for k in 0..=cfg.max_iterations {
        let wk = cfg.inertia(x);
        w.push(wk);
        if wk < cfg.w_stop {
            return (w, k);
        }
        x += cfg.x_step;
    }
    (w, u32::MAX)
}

/// The step's parameters as the GPU reads them.
pub fn step_params(cfg: &PsoConfig, job: &StepJob) -> Step {
    let mut s: Step = bytemuck::Zeroable::zeroed();
    s.frame = job.frame;
    s.index = job.step;
    s.seed = cfg.seed;
    s.n_dofs = job.dofs.len() as u32;
    for (k, (&d, &sp)) in job.dofs.iter().zip(&job.spread).enumerate() {
        s.dof_index[k] = d as u32;
        s.spread[k] = sp;
    }
    s.alt_from = job.alt_from(cfg.particles) as u32;
    s.alt = job.alt.unwrap_or(job.estimate);
    s.basis = job.basis.to_cols_array();
    s.carry = job.carry as u32;
    s
}

impl VulkanBackend {
    /// Runs `jobs` (at most `MAX_FRAME_STEPS`) as one table on the device, from `start`.
    fn run_table(&mut self, jobs: &[StepJob], start: &Pose) -> Result<State> {
        let mut steps = Vec::with_capacity(jobs.len());
        let mut rows = Vec::with_capacity(jobs.len());
        for job in jobs {
            if job.beside {
                return Err(Error::Usage(
                    "side-by-side limbs (`limb_steps` side-by-side) are not built on the Vulkan backend yet: use `backend` cpu".into(),
                ));
            }
            let d = job.dofs.len();
            if d == 0 || d > self.engine.dims.max_step_dofs as usize || d > MAX_DOFS || job.spread.len() != d {
                return Err(Error::Usage(format!(
                    "a step of {d} DOFs: the engine was made for 1 to {}",
                    self.engine.dims.max_step_dofs as usize
                )));
            }
            let (w, stop_k) = inertia_table(&self.cfg, job.x0);
            let mut step = step_params(&self.cfg, job);
            step.stop_k = stop_k;
            steps.push(step);
            rows.push(w);
        }
        self.engine.set_steps(&steps, &rows, start)?;
        Ok(self.engine.run_steps()?)
    }

    pub fn new(opts: &ContextOptions, model: &BodyModel, cameras: &[Camera], cfg: PsoConfig, batch: u32) -> Result<VulkanBackend> {
        let ctx = Arc::new(Context::new(opts)?);
        let raster_wg = EngineConfig::default_raster_wg(&ctx.info);
        Self::with_context(
            ctx,
            model,
            cameras,
            cfg,
            EngineConfig { batch, raster_wg, raster_projects: true, band_words: None, front_queue: true, readback: false },
        )
    }

    /// Where the pictures of a take from images or videos are segmented.
    pub fn set_segment_on(&mut self, on: crate::segment::frame::SegmentOn) {
        self.segment_on_device = on == crate::segment::frame::SegmentOn::Device;
    }

    pub fn with_context(
        ctx: Arc<Context>,
        model: &BodyModel,
        cameras: &[Camera],
        cfg: PsoConfig,
        ecfg: EngineConfig,
    ) -> Result<VulkanBackend> {
        Ok(VulkanBackend {
            segmenters: None,
            segment_on_device: false,
            frames_segmented: 0,
            frames_read_back: 0,
            engine: Engine::new(ctx, model, cameras, cfg, ecfg)?,
            cfg,
        })
    }
}

impl Backend for VulkanBackend {
    fn name(&self) -> String {
        format!("vulkan ({})", self.engine.ctx.info.name)
    }

    fn load_frame(&mut self, observed: &[Bitmask]) -> Result<()> {
        self.engine.load_frame(observed)
    }

    fn load_keypoints(&mut self, keypoints: &[crate::keypoints::ViewKeypoints]) -> Result<()> {
        self.engine.load_keypoints(keypoints)
    }

    fn segments_pictures(&self) -> bool {
        self.segment_on_device
    }

    fn loaded_masks(&mut self) -> Result<Vec<Bitmask>> {
        self.frames_read_back += 1;
        self.engine.observed_masks()
    }

    fn load_pictures(&mut self, frame: &PictureFrame) -> Result<Vec<MaskSummary>> {
        let n = self.engine.dims.views as usize;
        if frame.pictures.len() != n || frame.backgrounds.len() != n {
            return Err(Error::Usage(format!(
                "{} pictures and {} backgrounds for {n} cameras",
                frame.pictures.len(),
                frame.backgrounds.len()
            )));
        }
        // Made at the first frame, for its backgrounds and settings, which a take keeps.
        let fresh = match &self.segmenters {
            Some((cfg, segs)) => *cfg != frame.cfg || segs.iter().zip(&frame.backgrounds).any(|(s, b)| !Arc::ptr_eq(s.background(), b)),
            None => true,
        };
        if fresh {
            self.segmenters = None;
            let mut segs = Vec::with_capacity(n);
            for (v, bg) in frame.backgrounds.iter().enumerate() {
                let (buffer, offset, bytes) = self.engine.observed_target(v);
                if bytes != 4 * bg.height as u64 * bg.width.div_ceil(32) as u64 {
                    return Err(Error::Usage(format!("camera {v}'s background is {}x{}, not its calibrated size", bg.width, bg.height)));
                }
                // SAFETY: the engine's observed buffer is on this device, made with TRANSFER_DST,
                // holds view v's plane at `offset`; the segmenters are dropped before the engine
                // (field order) and run only in `load_pictures`, when the engine is idle.
                segs.push(unsafe { DeviceSegmenter::into_device(self.engine.ctx.clone(), bg.clone(), &frame.cfg, buffer, offset) }?);
            }
            self.segmenters = Some((frame.cfg, segs));
        }
        let segs = &mut self.segmenters.as_mut().expect("made above").1;
        let summaries = segs
            .iter_mut()
            .zip(&frame.pictures)
            .map(|(s, p)| match p {
                Picture::Image { img, person, gain } => s.run_lit(img, person.as_ref(), *gain),
                Picture::Silhouette(m) => s.upload(m),
            })
            .collect::<Result<Vec<_>>>()?;
        self.engine.load_summaries(&summaries)?;
        self.frames_segmented += 1;
        Ok(summaries)
    }

    fn run_step(&mut self, job: StepJob) -> Result<StepResult> {
        let start = job.estimate;
        let state = self.run_table(std::slice::from_ref(&job), &start)?;
        Ok(StepResult { best: state.estimate, fitness: state.gbest_fit, iterations: state.frame_iterations })
    }

    fn run_steps(&mut self, jobs: Vec<StepJob>) -> Result<(Pose, u32)> {
        let Some(mut estimate) = jobs.first().map(|j| j.estimate) else {
            return Err(Error::Usage("run_steps needs at least one step".into()));
        };
        let mut iterations = 0;
        // A frame of more steps than one table holds (many passes) runs as several tables.
        for table in jobs.chunks(MAX_FRAME_STEPS) {
            let state = self.run_table(table, &estimate)?;
            estimate = state.estimate;
            iterations += state.frame_iterations;
        }
        Ok((estimate, iterations))
    }

    fn validation_messages(&self) -> Vec<String> {
        self.engine.ctx.take_validation_messages()
    }

    fn score(&mut self, pose: &Pose) -> Result<f64> {
        Ok(self.engine.evaluate(std::slice::from_ref(pose))?.fitness[0])
    }
}
