//! Profiling: where the time of a PSO iteration goes, stage by stage, on one capture. The CLI's
//! `bench` prints these tables; every figure in BENCHMARKS.md comes from it.

use crate::backend::Backend;
use crate::body::{BodyModel, Pose};
use crate::capture::Capture;
use crate::cpu::{fitness, position_update, raster, subdivide, CpuBackend};
use crate::pso::swarm::StepJob;
use crate::pso::{PsoConfig, STEPS};
use crate::silhouette::Bitmask;
use crate::track::Tracker;
use crate::Result;
use std::time::{Duration, Instant};

/// Median time of `f` over `reps` runs after one warm-up run.
fn median(reps: usize, mut f: impl FnMut()) -> Duration {
    f();
    let mut t: Vec<Duration> = (0..reps.max(1))
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed()
        })
        .collect();
    t.sort();
    t[t.len() / 2]
}

/// One row of a stage table.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageTime {
    pub stage: &'static str,
    /// Per call, and how many calls one PSO iteration makes.
    pub seconds: f64,
    pub per_iteration: usize,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct CpuBench {
    pub backend: String,
    pub particles: usize,
    pub views: usize,
    pub width: u32,
    pub height: u32,
    pub levels: u32,
    pub triangles: usize,
    /// Single-threaded time per stage call (one particle, one view where the stage is per view).
    pub stages: Vec<StageTime>,
    /// Wall time of one whole iteration (all particles, all threads).
    pub iteration_s: f64,
    /// Wall time per tracked frame and iterations per frame, from tracking the first two frames
    /// (the second frame's figures: frame 0 searches longer).
    pub frame_s: f64,
    pub iterations_per_frame: u32,
    pub first_frame_s: f64,
    /// Over the tracked frames, swarm evaluations per evaluation round (`CpuBackend::rounds`): 1
    /// in turn; side by side, what a GPU running a group's swarms in the same dispatches would
    /// save in sequence.
    pub evaluations_per_round: f64,
    /// Pose-view evaluations (one model silhouette scored in one view) per second.
    pub pose_views_per_s: f64,
}

/// Measures the CPU backend on `capture` (its first two frames are used).
pub fn bench_cpu(capture: &Capture, model: &BodyModel, cfg: PsoConfig, reps: usize, track_frames: usize) -> Result<CpuBench> {
    let mut cpu = CpuBackend::new(model.clone(), &capture.cameras, cfg);
    let first = capture.views(0)?;
    cpu.load_frame(&first)?;
    let pose: Pose = match &capture.ground_truth {
        Some(gt) => gt.frames[0].pose,
        None => Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: model.levels }
            .initial_pose(&capture.cameras, &first),
    };
    let cam = capture.cameras[0].projector();
    let (w, h) = (capture.cameras[0].width, capture.cameras[0].height);
    let (mut cage, mut refined, mut snapped, mut mask) = (Vec::new(), Vec::new(), Vec::new(), Bitmask::new(w, h));
    subdivide::subdivide(model, &pose, glam::Mat3::IDENTITY, &mut cage, &mut refined);
    raster::project(&cam, &refined, &mut snapped);
    raster::raster_snapped(&snapped, &model.triangles, &mut mask);
    let (p, v) = (cfg.particles, capture.cameras.len());
    let job = bench_job(&cfg, pose);
    let mut swarm = crate::cpu::swarm_init::swarm_init(&cfg, job.clone());
    let obs = &first[0];
    let mut stages = vec![
        StageTime {
            stage: "position_update",
            seconds: median(reps, || position_update::position_update(&cfg, &mut swarm)).as_secs_f64(),
            per_iteration: 1,
        },
        StageTime {
            stage: "subdivide",
            seconds: median(reps, || {
                subdivide::subdivide(model, &pose, glam::Mat3::IDENTITY, &mut cage, &mut refined);
            })
            .as_secs_f64(),
            per_iteration: p,
        },
        StageTime {
            stage: "raster: project",
            seconds: median(reps, || raster::project(&cam, &refined, &mut snapped)).as_secs_f64(),
            per_iteration: p * v,
        },
        StageTime {
            stage: "raster: fill",
            seconds: median(reps, || {
                mask.clear();
                raster::raster_snapped(&snapped, &model.triangles, &mut mask)
            })
            .as_secs_f64(),
            per_iteration: p * v,
        },
        StageTime {
            stage: "fitness",
            seconds: median(reps, || {
                std::hint::black_box(fitness::fitness_counts(&mask, obs));
            })
            .as_secs_f64(),
            per_iteration: p * v,
        },
    ];
    swarm.fit = vec![0.0; p];
    stages.push(StageTime {
        stage: "best_update",
        seconds: median(reps, || {
            // Keep the swarm running: a stopped swarm's best_update returns at once.
            swarm.stopped = false;
            crate::cpu::best_update::best_update(&cfg, &mut swarm)
        })
        .as_secs_f64(),
        per_iteration: 1,
    });
    let iteration_s = median(reps, || {
        swarm.stopped = false;
        position_update::position_update(&cfg, &mut swarm);
        let poses: Vec<Pose> = (0..p).map(|i| swarm.pose(i)).collect();
        swarm.fit = cpu.evaluate(&poses);
        crate::cpu::best_update::best_update(&cfg, &mut swarm);
    })
    .as_secs_f64();
    let rounds = cpu.rounds();
    let (frame_s, iterations_per_frame, first_frame_s, all) = time_frames(&mut cpu, capture, model, cfg, track_frames)?;
    let rounds = cpu.rounds() - rounds;
    Ok(CpuBench {
        backend: cpu.name(),
        particles: p,
        views: v,
        width: w,
        height: h,
        levels: model.levels,
        triangles: model.triangles.len(),
        stages,
        iteration_s,
        frame_s,
        iterations_per_frame,
        first_frame_s,
        evaluations_per_round: if rounds > 0 { all as f64 / rounds as f64 } else { 0.0 },
        pose_views_per_s: (p * v) as f64 / iteration_s,
    })
}

/// Per subdivision level: triangles, the share of silhouette pixels that differ from level 4, and
/// the time to render every view once.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LevelRow {
    pub levels: u32,
    pub triangles: usize,
    pub xor_percent_vs_level4: f64,
    pub render_all_views_s: f64,
}

pub fn bench_levels(capture: &Capture, pose: &Pose, dims: crate::body::BodyDims, reps: usize) -> Vec<LevelRow> {
    let cfg = PsoConfig::default();
    let reference = CpuBackend::new(BodyModel::new(dims, 4), &capture.cameras, cfg).render(pose);
    let total: u64 = reference.iter().map(|m| m.count()).sum();
    (0..=3)
        .map(|l| {
            let b = CpuBackend::new(BodyModel::new(dims, l), &capture.cameras, cfg);
            let masks = b.render(pose);
            let xor: u64 = masks.iter().zip(&reference).map(|(a, r)| a.count() + r.count() - 2 * a.and_count(r)).sum();
            LevelRow {
                levels: l,
                triangles: b.model.triangles.len(),
                xor_percent_vs_level4: 100.0 * xor as f64 / total as f64,
                render_all_views_s: median(reps, || drop(b.render(pose))).as_secs_f64(),
            }
        })
        .collect()
}

/// The tables as text.
pub fn report(b: &CpuBench, levels: &[LevelRow]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "backend {}: {} particles, {} views {}x{}, level {} ({} triangles)",
        b.backend, b.particles, b.views, b.width, b.height, b.levels, b.triangles
    );
    let _ = writeln!(s, "{:<18} {:>12} {:>8} {:>14}", "stage", "per call", "calls", "per iteration");
    for st in &b.stages {
        let _ = writeln!(
            s,
            "{:<18} {:>9.1} us {:>8} {:>11.2} ms",
            st.stage,
            st.seconds * 1e6,
            st.per_iteration,
            st.seconds * st.per_iteration as f64 * 1e3
        );
    }
    let _ = writeln!(s, "(stage times are one thread; the iteration below runs particles on all threads)");
    let _ = writeln!(s, "iteration (wall)   {:>9.2} ms", b.iteration_s * 1e3);
    if b.iterations_per_frame > 0 {
        let _ = writeln!(
            s,
            "frame (wall)       {:>9.2} s   ({} iterations; frame 0: {:.2} s)",
            b.frame_s, b.iterations_per_frame, b.first_frame_s
        );
        let _ = writeln!(s, "swarm evaluations per evaluation round: {:.2} (1 with the limbs' steps in turn)", b.evaluations_per_round);
    }
    let _ = writeln!(s, "pose-view evaluations per second: {:.0}", b.pose_views_per_s);
    if !levels.is_empty() {
        let _ = writeln!(s, "\nsubdivision level: triangles, silhouette pixels differing from level 4, render all views");
        for l in levels {
            let _ = writeln!(
                s,
                "level {}  {:>7} tris  {:>6.2} %  {:>8.2} ms",
                l.levels,
                l.triangles,
                l.xor_percent_vs_level4,
                l.render_all_views_s * 1e3
            );
        }
    }
    s
}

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

/// Tracks the first `n` frames of `capture`: seconds and iterations of the last one, seconds of
/// frame 0 (its wider search), iterations of all. `n = 0` tracks nothing and reports zeros.
fn time_frames(backend: &mut dyn Backend, capture: &Capture, model: &BodyModel, cfg: PsoConfig, n: usize) -> Result<(f64, u32, f64, u64)> {
    let n = n.min(capture.num_frames());
    if n == 0 {
        return Ok((0.0, 0, 0.0, 0));
    }
    let few = capture.first(n);
    let mut tracker = Tracker { backend, skeleton: model.skeleton.clone(), cfg, levels: model.levels };
    let r = tracker.track(&few, |_, _, _| {})?;
    let last = r.frames.last().expect("one frame at least");
    Ok((last.seconds, last.iterations, r.frames[0].seconds, r.frames.iter().map(|f| f.iterations as u64).sum()))
}

/// The step both backends are timed on: the left upper arm (4 DOFs) on a later frame.
fn bench_job(cfg: &PsoConfig, pose: Pose) -> StepJob {
    StepJob {
        frame: 1,
        step: 3,
        dofs: STEPS[3].dofs.clone(),
        estimate: pose,
        spread: STEPS[3].dofs.iter().map(|&d| crate::body::skeleton::DOFS[d].spread).collect(),
        x0: cfg.x_later,
        alt: None,
        basis: glam::Mat3::IDENTITY,
        beside: false,
    }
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
        RasterSettings { wg: None, projects: true, band_words: None, front_queue: false }
    }
}

impl RasterSettings {
    /// Whether these are `track`'s settings.
    pub fn is_default(&self) -> bool {
        self.wg.is_none() && self.projects && self.band_words.is_none() && !self.front_queue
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
        particles: cfg.particles,
        max_step_dofs: cfg.max_step_dofs(),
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

/// Single-threaded time per camera image of each part of loading a capture from its images.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SegmentBench {
    pub width: u32,
    pub height: u32,
    /// Reading and decoding one image file.
    pub decode_s: f64,
    /// The colour distance to the lit background ([`crate::segment::difference`]).
    pub difference_s: f64,
    /// Opening and closing.
    pub morphology_s: f64,
    /// Connected components and the filter.
    pub components_s: f64,
    /// Learning one camera's background model from its plates (once per run).
    pub background_s: f64,
}

/// Measures segmentation on the first camera's first image, where the capture has images.
pub fn bench_segment(capture: &Capture, cfg: &crate::segment::SegmentConfig, reps: usize) -> Result<Option<SegmentBench>> {
    use crate::segment::{clean, components, difference, load_rgb};
    let Some(images) = &capture.images else { return Ok(None) };
    let (cam, path) = (&capture.cameras[0], &images[0][0]);
    let secs = |d: Duration| d.as_secs_f64();
    let mut bg = None;
    let background_s = secs(median(reps.min(3), || bg = Some(crate::capture::background_model(&capture.dir, cam))));
    let bg = bg.expect("measured at least once")?;
    let img = load_rgb(path)?;
    let decode_s = secs(median(reps, || drop(load_rgb(path))));
    let raw = difference(&bg, &img, cfg, None);
    let difference_s = secs(median(reps, || drop(difference(&bg, &img, cfg, None))));
    let cleaned = clean(&raw, cfg);
    let morphology_s = secs(median(reps, || drop(clean(&raw, cfg))));
    let components_s = secs(median(reps, || drop(components::keep_large(&cleaned, cfg.min_component))));
    Ok(Some(SegmentBench { width: cam.width, height: cam.height, decode_s, difference_s, morphology_s, components_s, background_s }))
}

pub fn report_segment(b: &SegmentBench) -> String {
    let ms = |s: f64| s * 1e3;
    format!(
        "segmentation, per {}x{} image on one thread: decode {:.2} ms, difference {:.2} ms, morphology {:.2} ms, components {:.2} ms \
         (segmenting / decoding: {:.2}); background model {:.1} ms per camera, once\n",
        b.width,
        b.height,
        ms(b.decode_s),
        ms(b.difference_s),
        ms(b.morphology_s),
        ms(b.components_s),
        (b.difference_s + b.morphology_s + b.components_s) / b.decode_s,
        ms(b.background_s)
    )
}
