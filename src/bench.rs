//! Profiling: where the time of a PSO iteration goes, stage by stage, on one capture. The CLI's
//! `bench` prints these tables; every figure in BENCHMARKS.md comes from it.

use crate::backend::Backend;
use crate::body::{BodyModel, Pose};
use crate::capture::Capture;
use crate::cpu::{fitness, pose_to_cage, position_update, raster, subdivide, CpuBackend};
use crate::pso::swarm::{StepJob, Swarm};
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
    /// Pose-view evaluations (one model silhouette scored in one view) per second.
    pub pose_views_per_s: f64,
}

/// Measures the CPU backend on `capture` (its first two frames are used).
pub fn bench_cpu(capture: &Capture, model: &BodyModel, cfg: PsoConfig, reps: usize) -> Result<CpuBench> {
    let mut cpu = CpuBackend::new(model.clone(), &capture.cameras, cfg);
    cpu.load_frame(&capture.silhouettes[0])?;
    let pose: Pose = match &capture.ground_truth {
        Some(gt) => gt.frames[0].pose,
        None => Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: model.levels }
            .initial_pose(&capture.cameras, &capture.silhouettes[0]),
    };
    let cam = capture.cameras[0].projector();
    let (w, h) = (capture.cameras[0].width, capture.cameras[0].height);
    let (mut cage, mut refined, mut snapped, mut mask) = (Vec::new(), Vec::new(), Vec::new(), Bitmask::new(w, h));
    pose_to_cage::pose_to_cage(model, &pose, &mut cage);
    subdivide::subdivide(&model.stencil, &cage, &mut refined);
    raster::project(&cam, &refined, &mut snapped);
    raster::raster_snapped(&snapped, &model.triangles, &mut mask);
    let (p, v) = (cfg.particles, capture.cameras.len());
    let job = StepJob {
        frame: 1,
        step: 3,
        dofs: STEPS[3].dofs.clone(),
        estimate: pose,
        spread: STEPS[3].dofs.iter().map(|&d| crate::body::skeleton::DOFS[d].spread).collect(),
        x0: cfg.x_later,
    };
    let mut swarm = Swarm::new(&cfg, job.clone());
    let obs = &capture.silhouettes[0][0];
    let mut stages = vec![
        StageTime {
            stage: "position_update",
            seconds: median(reps, || position_update::position_update(&cfg, &mut swarm)).as_secs_f64(),
            per_iteration: 1,
        },
        StageTime {
            stage: "pose_to_cage",
            seconds: median(reps, || pose_to_cage::pose_to_cage(model, &pose, &mut cage)).as_secs_f64(),
            per_iteration: p,
        },
        StageTime {
            stage: "subdivide",
            seconds: median(reps, || subdivide::subdivide(&model.stencil, &cage, &mut refined)).as_secs_f64(),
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
    // Whole frames: track the first two.
    let two = Capture {
        silhouettes: capture.silhouettes[..2.min(capture.num_frames())].to_vec(),
        frame_names: capture.frame_names[..2.min(capture.num_frames())].to_vec(),
        ..capture.clone()
    };
    let mut tracker = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: model.levels };
    let r = tracker.track(&two, |_, _, _| {})?;
    let last = r.frames.last().expect("one frame at least");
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
        frame_s: last.seconds,
        iterations_per_frame: last.iterations,
        first_frame_s: r.frames[0].seconds,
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
    let _ = writeln!(s, "vk-posetrack {}", crate::COMMIT);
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
    let _ =
        writeln!(s, "frame (wall)       {:>9.2} s   ({} iterations; frame 0: {:.2} s)", b.frame_s, b.iterations_per_frame, b.first_frame_s);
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
