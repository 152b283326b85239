//! The CPU backend's stages timed one by one, an iteration, a frame; and the subdivision levels
//! compared.

use super::{bench_job, median, time_frames, StageTime};
use crate::backend::Backend;
use crate::body::{BodyModel, Pose};
use crate::capture::Capture;
use crate::cpu::{fitness, position_update, raster, subdivide, CpuBackend};
use crate::pso::PsoConfig;
use crate::silhouette::Bitmask;
use crate::track::Tracker;
use crate::Result;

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
