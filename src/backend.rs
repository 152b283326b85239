//! What a tracking backend does: hold one frame's observed silhouettes and run one hierarchical
//! step's PSO on them. The CPU backend is the reference; the Vulkan backend runs the same stages.

use crate::body::Pose;
use crate::pso::swarm::{StepJob, StepResult};
use crate::silhouette::Bitmask;
use crate::Result;

pub trait Backend {
    /// A name for logs and output files, with the device where there is one.
    fn name(&self) -> String;
    /// Makes `observed` (one mask per camera, in calibration order) the frame to fit.
    fn load_frame(&mut self, observed: &[Bitmask]) -> Result<()>;
    /// Makes `keypoints` (one entry per camera, or none at all) the loaded frame's 2-D keypoints;
    /// the fitness adds their term (`cpu::keypoints`) until the next call.
    fn load_keypoints(&mut self, keypoints: &[crate::keypoints::ViewKeypoints]) -> Result<()>;
    /// Runs one step's PSO to its stop and returns the global best.
    fn run_step(&mut self, job: StepJob) -> Result<StepResult>;
    /// Runs `jobs` side by side ([`StepJob::beside`]): every swarm from the first job's estimate,
    /// all in lockstep, each particle scored with the other swarms' DOFs at their global bests;
    /// each round also scores the group's pose (every swarm at its best), and a swarm improves
    /// only on beating it. Each swarm stops on its own schedule. Returns each job's best (its own
    /// DOFs) and evaluations.
    fn run_group(&mut self, jobs: Vec<StepJob>) -> Result<Vec<StepResult>> {
        let _ = jobs;
        Err(crate::Error::Usage(format!("{}: side-by-side limbs are not built on this backend (use --backend cpu)", self.name())))
    }
    /// Runs `jobs` in order, each from the best of the one before (the first from its own
    /// estimate; the others' estimates are not read), a job marked `beside` with the one before
    /// it ([`Backend::run_group`]): a frame's steps. Returns the last best and the evaluations of
    /// all. The Vulkan backend runs the whole table on the device, with no read-back between
    /// steps; this default runs them one by one.
    fn run_steps(&mut self, jobs: Vec<StepJob>) -> Result<(Pose, u32)> {
        let Some(mut estimate) = jobs.first().map(|j| j.estimate) else {
            return Err(crate::Error::Usage("run_steps needs at least one step".into()));
        };
        let mut iterations = 0;
        let mut jobs = jobs.into_iter().peekable();
        while let Some(mut job) = jobs.next() {
            job.estimate = estimate;
            let mut group = vec![job];
            while let Some(mut next) = jobs.next_if(|j| j.beside) {
                next.estimate = estimate;
                group.push(next);
            }
            if group.len() == 1 {
                let r = self.run_step(group.remove(0))?;
                estimate = r.best;
                iterations += r.iterations;
                continue;
            }
            let dofs: Vec<Vec<usize>> = group.iter().map(|j| j.dofs.clone()).collect();
            for (r, dofs) in self.run_group(group)?.into_iter().zip(dofs) {
                for d in dofs {
                    estimate[d] = r.best[d];
                }
                iterations += r.iterations;
            }
        }
        Ok((estimate, iterations))
    }
    /// Fitness of one pose against the loaded frame.
    fn score(&mut self, pose: &Pose) -> Result<f64>;
    /// What the Vulkan validation layers reported since the last call (empty elsewhere).
    fn validation_messages(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Which backend to open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// Every PSO iteration on a Vulkan device (a GPU, or Mesa's lavapipe on the CPU).
    Vulkan,
    /// The sequential reference, particles evaluated in parallel.
    Cpu,
    /// Vulkan where there is a GPU (or `device` names one), else the CPU backend, unless `bench`
    /// has measured lavapipe faster than it on this machine with this build ([`crate::speed`]):
    /// lavapipe runs the same stages on the same cores, at about the CPU backend's speed
    /// (BENCHMARKS.md, "The span raster on lavapipe, and Mesa 25").
    Auto,
}

/// `auto`'s choice where the only usable Vulkan device (`device`, as `DeviceInfo` shows it) runs
/// on the CPU: Vulkan only where this build's `bench` measured it faster than the CPU backend at
/// `threads` threads (`records`: what [`crate::speed`] holds, if its file could be read). Returns
/// whether to take Vulkan, and why.
pub fn auto_without_gpu(device: &str, records: Result<Option<Vec<crate::speed::SpeedRecord>>>, threads: usize) -> (bool, String) {
    let no_gpu = "auto: no GPU, the only Vulkan device runs on the CPU (lavapipe)";
    match records {
        Err(e) => (false, format!("{no_gpu}; its speed records cannot be read ({e}), so the CPU backend")),
        Ok(records) => match crate::speed::find(records.as_deref().unwrap_or_default(), device, threads) {
            Some(r) if r.vulkan_is_faster() => (true, format!("{no_gpu}, measured faster here: {}", r.summary())),
            Some(r) => (false, format!("{no_gpu}, measured slower here: {}; --backend vulkan forces it", r.summary())),
            None => (
                false,
                format!(
                    "{no_gpu}, not yet compared with this backend here by this build: `vk-posetrack bench CAPTURE` \
                     measures both and lets auto take the faster; --backend vulkan forces it"
                ),
            ),
        },
    }
}

/// A backend and the sentence that says which it is and why (the first line a command prints).
pub struct Opened {
    pub backend: Box<dyn Backend>,
    pub why: String,
}

/// Opens the backend `choice` asks for: `opts` picks the Vulkan device, `batch` is the Vulkan
/// engine's iterations per submission.
pub fn open(
    choice: Choice,
    opts: &crate::vulkan::ContextOptions,
    model: &crate::body::BodyModel,
    cameras: &[crate::camera::Camera],
    cfg: crate::pso::PsoConfig,
    batch: u32,
) -> Result<Opened> {
    let side_by_side = cfg.limb_steps == crate::pso::LimbSteps::SideBySide;
    let (vulkan, reason) = match choice {
        // Before any work, not at the first frame's first group.
        Choice::Vulkan if side_by_side => {
            return Err(crate::Error::Usage(
                "--limb-steps side-by-side is not built on the Vulkan backend yet: use --backend cpu or auto".into(),
            ))
        }
        Choice::Vulkan => (true, "--backend vulkan".to_string()),
        Choice::Cpu => (false, "--backend cpu".to_string()),
        Choice::Auto if side_by_side => (false, "auto: --limb-steps side-by-side runs on the CPU backend only".to_string()),
        Choice::Auto if opts.device.is_some() => (true, "auto: --device names a Vulkan device".to_string()),
        Choice::Auto => match crate::vulkan::list_devices() {
            Ok(d) if d.iter().any(|d| d.unsuitable.is_none() && !d.is_cpu()) => (true, "auto: a Vulkan GPU is present".to_string()),
            Ok(d) if d.iter().any(|d| d.unsuitable.is_none()) => {
                let lavapipe = d.iter().find(|d| d.unsuitable.is_none()).expect("checked just above");
                let records = crate::speed::default_path().map(|p| crate::speed::load(&p)).transpose();
                auto_without_gpu(&lavapipe.to_string(), records, rayon::current_num_threads())
            }
            Ok(_) => (false, "auto: no usable Vulkan device".to_string()),
            Err(e) => (false, format!("auto: no Vulkan ({e})")),
        },
    };
    Ok(if vulkan {
        let b = crate::vulkan::VulkanBackend::new(opts, model, cameras, cfg, batch)?;
        let why = format!("backend vulkan on {} ({reason})", b.engine.ctx.info);
        Opened { backend: Box::new(b), why }
    } else {
        let why = format!("backend cpu, {} threads ({reason})", rayon::current_num_threads());
        Opened { backend: Box::new(crate::cpu::CpuBackend::new(model.clone(), cameras, cfg)), why }
    })
}

#[cfg(test)]
mod tests {
    use super::auto_without_gpu;
    use crate::speed::tests::rec as record;

    fn rec(threads: usize, cpu: f64, vulkan: f64) -> crate::speed::SpeedRecord {
        record("llvmpipe", threads, cpu, vulkan)
    }

    #[test]
    fn auto_takes_lavapipe_only_where_bench_measured_it_faster_on_these_threads() {
        let (vulkan, why) = auto_without_gpu("llvmpipe", Ok(None), 2);
        assert!(!vulkan && why.contains("not yet compared"), "{why}");
        let (vulkan, why) = auto_without_gpu("llvmpipe", Ok(Some(vec![rec(2, 100.0, 120.0)])), 2);
        assert!(vulkan && why.contains("measured faster") && why.contains("120"), "{why}");
        let (vulkan, why) = auto_without_gpu("llvmpipe", Ok(Some(vec![rec(2, 100.0, 90.0)])), 2);
        assert!(!vulkan && why.contains("measured slower"), "{why}");
        // Measured at other thread counts, or of another device: not measured.
        let (vulkan, _) = auto_without_gpu("llvmpipe", Ok(Some(vec![rec(16, 100.0, 120.0)])), 2);
        assert!(!vulkan);
        let (vulkan, _) = auto_without_gpu("other", Ok(Some(vec![rec(2, 100.0, 120.0)])), 2);
        assert!(!vulkan);
        let (vulkan, why) = auto_without_gpu("llvmpipe", Err(crate::Error::Usage("broken".into())), 2);
        assert!(!vulkan && why.contains("broken"), "{why}");
    }
}
