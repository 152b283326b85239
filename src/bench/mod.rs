//! Profiling: where the time of a PSO iteration goes, stage by stage, on one capture, per
//! backend (`cpu`, `vulkan`) and for loading a capture from its images (`segment`). The CLI's
//! `bench` prints these tables; every figure in BENCHMARKS.md comes from it.

mod cpu;
mod segment;
mod vulkan;

pub use cpu::{bench_cpu, bench_levels, report, CpuBench, LevelRow};
pub use segment::{bench_segment, report_segment, SegmentBench};
pub use vulkan::{bench_vulkan, report_vulkan, Floor, RasterSettings, VulkanBench};

use crate::backend::Backend;
use crate::body::{BodyModel, Pose};
use crate::capture::Capture;
use crate::pso::swarm::StepJob;
use crate::pso::{PsoConfig, STEPS};
use crate::track::Tracker;
use crate::Result;
use std::time::{Duration, Instant};

/// Median time of `f` over `reps` runs after one warm-up run.
pub(crate) fn median(reps: usize, mut f: impl FnMut()) -> Duration {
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

/// Tracks the first `n` frames of `capture`: seconds and iterations of the last one, seconds of
/// frame 0 (its wider search), iterations of all. `n = 0` tracks nothing and reports zeros.
pub(crate) fn time_frames(
    backend: &mut dyn Backend,
    capture: &Capture,
    model: &BodyModel,
    cfg: PsoConfig,
    n: usize,
) -> Result<(f64, u32, f64, u64)> {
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
pub(crate) fn bench_job(cfg: &PsoConfig, pose: Pose) -> StepJob {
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
        carry: false,
    }
}

/// Where [`record_speed`] kept its comparison, and which backend it found faster.
pub struct SpeedRecorded {
    pub path: std::path::PathBuf,
    pub vulkan_is_faster: bool,
}

/// Keeps the comparison of the two backends for `auto` ([`crate::speed`]): `None` where the
/// user has no cache folder. Only the engine as `track` runs it counts (`raster` at its default).
pub fn record_speed(c: &CpuBench, g: &VulkanBench) -> Option<Result<SpeedRecorded>> {
    use crate::speed;
    let path = speed::default_path()?;
    let rec = speed::SpeedRecord {
        device: g.device.clone(),
        threads: rayon::current_num_threads(),
        commit: crate::COMMIT.into(),
        measured: speed::now(),
        particles: g.particles,
        views: g.views,
        width: c.width,
        height: c.height,
        cpu_per_s: c.pose_views_per_s,
        vulkan_per_s: g.pose_views_per_s,
    };
    let vulkan_is_faster = rec.vulkan_is_faster();
    Some(speed::save(&path, rec).map(|()| SpeedRecorded { path, vulkan_is_faster }))
}
