//! The Vulkan backend's stages from the device's timestamps, an iteration at several batch sizes,
//! a frame; and the floor of a submission.

use super::{bench_job, time_frames, StageTime};
use crate::backend::Backend;
use crate::body::{BodyModel, Pose};
use crate::capture::Capture;
use crate::pso::PsoConfig;
use crate::track::Tracker;
use crate::Result;
use std::time::Instant;

/// The Vulkan backend's figures on one capture.
#[derive(Debug, Clone, serde::Serialize)]
pub struct VulkanBench {
    pub backend: String,
    /// The device, as `vulkan::DeviceInfo` shows it.
    pub device: String,
    pub particles: usize,
    pub views: usize,
    pub raster_wg: u32,
    /// Whether raster projected its own vertices (else raster_project ran before it).
    pub raster_projects: bool,
    /// Shared-memory words of a raster band.
    pub band_words: u32,
    /// Whether raster queued its front faces first.
    pub front_queue: bool,
    /// Device time per stage of one iteration (timestamps, median over the profiled iterations).
    pub stages: Vec<StageTime>,
    /// Sum of the stage times: one iteration on the device.
    pub iteration_device_s: f64,
    /// Wall time per iteration when whole steps run, per batch size (iterations per submission):
    /// submission, waits and the tail of stopped iterations included.
    pub batches: Vec<(u32, f64)>,
    pub batch: u32,
    pub frame_s: f64,
    pub iterations_per_frame: u32,
    pub first_frame_s: f64,
    pub pose_views_per_s: f64,
    pub floor: Floor,
}

/// What the counted work of one iteration costs at the device's measured rates.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Floor {
    /// Covered pixels (model silhouette pixels over all particles and views).
    pub fragments: u64,
    /// Bytes that must cross device memory (each buffer read or written once).
    pub bytes: u64,
    pub dispatches: u32,
    pub copy_bandwidth_gb_s: f64,
    /// The cheapest stage's device time: what one dispatch and its barrier cost at least.
    pub dispatch_s: f64,
    pub memory_s: f64,
    pub launch_s: f64,
}

/// The raster settings `bench` may vary; `Default` is the engine as `track` runs it.
#[derive(Debug, Clone, Copy)]
pub struct RasterSettings {
    /// Invocations per raster workgroup (`EngineConfig::raster_wg`; none: the device's default).
    pub wg: Option<u32>,
    /// `EngineConfig::raster_projects`.
    pub projects: bool,
    /// `EngineConfig::band_words`.
    pub band_words: Option<u32>,
    /// `EngineConfig::front_queue`.
    pub front_queue: bool,
}

impl Default for RasterSettings {
    fn default() -> Self {
        RasterSettings { wg: None, projects: true, band_words: None, front_queue: true }
    }
}

impl RasterSettings {
    /// Whether these are `track`'s settings.
    pub fn is_default(&self) -> bool {
        self.wg.is_none() && self.projects && self.band_words.is_none() && self.front_queue
    }
}

/// Measures the Vulkan backend on `capture`: per-stage device times, wall time per iteration for
/// several batch sizes, whole frames (the first `track_frames`), and the floor.
#[allow(clippy::too_many_arguments)]
pub fn bench_vulkan(
    capture: &Capture,
    model: &BodyModel,
    cfg: PsoConfig,
    opts: &crate::vulkan::ContextOptions,
    batch: u32,
    batch_sizes: &[u32],
    raster: RasterSettings,
    reps: usize,
    track_frames: usize,
) -> Result<VulkanBench> {
    use crate::vulkan::backend::{inertia_table, step_params};
    use crate::vulkan::{Context, EngineConfig, VulkanBackend};
    let ctx = std::sync::Arc::new(Context::new(opts)?);
    let raster_wg = raster.wg.unwrap_or_else(|| EngineConfig::default_raster_wg(&ctx.info));
    let ecfg = |batch| EngineConfig {
        batch,
        raster_wg,
        raster_projects: raster.projects,
        band_words: raster.band_words,
        front_queue: raster.front_queue,
        readback: false,
    };
    let mut gpu = VulkanBackend::with_context(ctx.clone(), model, &capture.cameras, cfg, ecfg(batch))?;
    let first = capture.views(0)?;
    gpu.load_frame(&first)?;
    let pose: Pose = match &capture.ground_truth {
        Some(gt) => gt.frames[0].pose,
        None => Tracker { backend: &mut gpu, skeleton: model.skeleton.clone(), cfg, levels: model.levels }
            .initial_pose(&capture.cameras, &first),
    };
    let job = bench_job(&cfg, pose);
    let (w, stop_k) = inertia_table(&cfg, job.x0);
    let mut step = step_params(&cfg, &job);
    step.stop_k = stop_k;
    // Per-stage device times over `reps` live iterations (a stopped swarm is re-initialised; the
    // iteration that initialises is not counted, so swarm_init's time is its early return).
    let e = &mut gpu.engine;
    e.set_steps(&[step], &[w], &pose)?;
    e.init_only()?;
    e.profile_iteration()?; // the initialising iteration, and a warm-up: first dispatches compile on some drivers
    let iteration = e.iteration.clone();
    let mut per_stage: Vec<Vec<f64>> = vec![Vec::new(); iteration.len()];
    while per_stage[0].len() < reps.max(3) {
        let (t, st) = e.profile_iteration()?;
        for (v, x) in per_stage.iter_mut().zip(t) {
            v.push(x * 1e-9);
        }
        if st.stopped != 0 {
            e.init_only()?;
            e.profile_iteration()?;
        }
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let stages: Vec<StageTime> =
        iteration.iter().zip(&mut per_stage).map(|(s, v)| StageTime { stage: s.name(), seconds: med(v), per_iteration: 1 }).collect();
    let iteration_device_s: f64 = stages.iter().map(|s| s.seconds).sum();
    // Counted work, from the model's silhouettes of the swarm's poses.
    let fragments: u64 = {
        let ev = e.evaluate(&vec![pose; cfg.particles])?;
        ev.counts.iter().flatten().map(|c| c.model as u64).sum()
    };
    let d = e.dims;
    let (p, v) = (d.particles as u64, d.views as u64);
    // Refined vertices written once and read once per view, snapped ones through memory only
    // where raster_project runs; the faces read per (particle, view); the observed bitmask words.
    let snapped_bytes = if d.raster_projects { 0 } else { v * d.refined as u64 * 8 * 2 };
    let bytes = p * (d.refined as u64 * 16 * (1 + v) + snapped_bytes) + p * v * d.faces as u64 * 16 + p * d.mask_words as u64 * 4;
    let bw = e.copy_bandwidth(64 << 20)?;
    let dispatch_s = stages.iter().map(|s| s.seconds).fold(f64::MAX, f64::min);
    let floor = Floor {
        fragments,
        bytes,
        dispatches: iteration.len() as u32,
        copy_bandwidth_gb_s: bw * 1e-9,
        dispatch_s,
        memory_s: bytes as f64 / bw,
        launch_s: dispatch_s * iteration.len() as f64,
    };
    // Wall time per iteration of whole steps, per batch size.
    let mut batches = Vec::new();
    for &b in batch_sizes.iter().filter(|&&b| b > 0) {
        let mut g = VulkanBackend::with_context(ctx.clone(), model, &capture.cameras, cfg, ecfg(b))?;
        g.load_frame(&first)?;
        g.run_step(job.clone())?;
        let (mut its, t0) = (0u64, Instant::now());
        for _ in 0..reps.clamp(2, 10) {
            its += g.run_step(job.clone())?.iterations as u64;
        }
        batches.push((b, t0.elapsed().as_secs_f64() / its as f64));
    }
    let wall = batches.iter().find(|(b, _)| *b == batch).map(|x| x.1).unwrap_or(iteration_device_s);
    let (frame_s, iterations_per_frame, first_frame_s, _) = time_frames(&mut gpu, capture, model, cfg, track_frames)?;
    let msgs = ctx.take_validation_messages();
    if !msgs.is_empty() {
        return Err(crate::Error::Usage(format!("the validation layers reported {} messages; the first: {}", msgs.len(), msgs[0])));
    }
    Ok(VulkanBench {
        backend: gpu.name(),
        device: ctx.info.to_string(),
        particles: cfg.particles,
        views: capture.cameras.len(),
        raster_wg,
        raster_projects: gpu.engine.dims.raster_projects,
        band_words: gpu.engine.dims.band_words,
        front_queue: gpu.engine.dims.front_queue,
        stages,
        iteration_device_s,
        batches,
        batch,
        frame_s,
        iterations_per_frame,
        first_frame_s,
        pose_views_per_s: (cfg.particles * capture.cameras.len()) as f64 / wall,
        floor,
    })
}

/// The Vulkan table as text.
pub fn report_vulkan(b: &VulkanBench) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let mut how = String::from(if b.raster_projects { "projecting its own vertices" } else { "after raster_project" });
    if b.front_queue {
        how += ", front faces queued";
    }
    let _ = writeln!(
        s,
        "backend {}: {} particles, {} views, raster workgroups of {}, bands of {} words, {how}",
        b.backend, b.particles, b.views, b.raster_wg, b.band_words
    );
    let _ = writeln!(s, "{:<18} {:>14}", "stage", "device time");
    for st in &b.stages {
        let _ = writeln!(s, "{:<18} {:>11.1} us", st.stage, st.seconds * 1e6);
    }
    let _ = writeln!(s, "iteration (device) {:>11.1} us", b.iteration_device_s * 1e6);
    for (batch, t) in &b.batches {
        let _ = writeln!(s, "iteration (wall, {batch:>2} per submit) {:>9.1} us", t * 1e6);
    }
    if b.iterations_per_frame > 0 {
        let _ = writeln!(
            s,
            "frame (wall)       {:>9.4} s   ({} iterations, {} per submit; frame 0: {:.4} s)",
            b.frame_s, b.iterations_per_frame, b.batch, b.first_frame_s
        );
    }
    let basis = if b.batches.iter().any(|(n, _)| *n == b.batch) { "wall" } else { "device time: no batch measured" };
    let _ = writeln!(s, "pose-view evaluations per second: {:.0} ({basis})", b.pose_views_per_s);
    let f = &b.floor;
    let _ = writeln!(
        s,
        "floor per iteration: {} fragments, {:.1} MB at {:.0} GB/s = {:.1} us; {} dispatches at >= {:.1} us = {:.1} us",
        f.fragments,
        f.bytes as f64 * 1e-6,
        f.copy_bandwidth_gb_s,
        f.memory_s * 1e6,
        f.dispatches,
        f.dispatch_s * 1e6,
        f.launch_s * 1e6
    );
    s
}
