//! Which backend a run gets: the one asked for, or under `auto` a Vulkan GPU where there is one,
//! else the CPU backend unless `bench` measured lavapipe faster here; and the sentence that says
//! which and why. Apart from the trait (`backend`), which both backends implement: this room
//! builds them, so it sits above both.

use crate::backend::Backend;
use crate::Result;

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
            Some(r) => (false, format!("{no_gpu}, measured slower here: {}; `backend` vulkan forces it", r.summary())),
            None => (
                false,
                format!(
                    "{no_gpu}, not yet compared with this backend here by this build: `vk-posetrack bench CAPTURE` \
                     measures both and lets auto take the faster; `backend` vulkan forces it"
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

/// Which backend runs the PSO, and how the Vulkan one is set up.
#[derive(Debug, Clone)]
pub struct BackendSpec {
    pub choice: Choice,
    pub context: crate::vulkan::ContextOptions,
    /// PSO iterations per GPU submission.
    pub batch: u32,
    /// Where a take's pictures are segmented (the Vulkan backend's device, or the CPU).
    pub segment_on: crate::segment::frame::SegmentOn,
}

impl Default for BackendSpec {
    fn default() -> Self {
        BackendSpec {
            choice: Choice::Auto,
            context: Default::default(),
            batch: crate::vulkan::backend::DEFAULT_BATCH,
            segment_on: Default::default(),
        }
    }
}

impl BackendSpec {
    /// Refuses settings that contradict each other whatever the machine, before any work:
    /// `segment_on` device with the CPU backend asked for.
    pub fn check(&self) -> Result<()> {
        if self.choice == Choice::Cpu && self.segment_on == crate::segment::frame::SegmentOn::Device {
            return Err(crate::Error::Usage("`segment_on` device segments on the Vulkan backend's device; `backend` cpu has none".into()));
        }
        Ok(())
    }

    /// Opens the backend `choice` asks for, for `model` seen by `cameras` under `cfg`: `context`
    /// picks the Vulkan device, `batch` is the Vulkan engine's iterations per submission.
    pub fn open(&self, model: &crate::body::BodyModel, cameras: &[crate::camera::Camera], cfg: crate::pso::PsoConfig) -> Result<Opened> {
        let BackendSpec { choice, context: opts, batch, segment_on } = self;
        let (choice, batch) = (*choice, *batch);
        let side_by_side = cfg.limb_steps == crate::pso::LimbSteps::SideBySide;
        let (vulkan, reason) = match choice {
            // Before any work, not at the first frame's first group.
            Choice::Vulkan if side_by_side => {
                return Err(crate::Error::Usage(
                    "`limb_steps` side-by-side is not built on the Vulkan backend yet: use `backend` cpu or auto".into(),
                ))
            }
            Choice::Vulkan => (true, "`backend` vulkan".to_string()),
            Choice::Cpu => (false, "`backend` cpu".to_string()),
            Choice::Auto if side_by_side => (false, "auto: `limb_steps` side-by-side runs on the CPU backend only".to_string()),
            Choice::Auto if opts.device.is_some() => (true, "auto: `device` names a Vulkan device".to_string()),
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
        if !vulkan && *segment_on == crate::segment::frame::SegmentOn::Device {
            return Err(crate::Error::Usage(format!(
                "`segment_on` device segments on the Vulkan backend's device, and this run gets the CPU backend ({reason})"
            )));
        }
        Ok(if vulkan {
            let mut b = crate::vulkan::VulkanBackend::new(opts, model, cameras, cfg, batch)?;
            b.set_segment_on(*segment_on);
            let place = if b.segment_on_device { "; pictures segmented on the device" } else { "" };
            let why = format!("backend vulkan on {} ({reason}){place}", b.engine.ctx.info);
            Opened { backend: Box::new(b), why }
        } else {
            let why = format!("backend cpu, {} threads ({reason})", rayon::current_num_threads());
            Opened { backend: Box::new(crate::cpu::CpuBackend::new(model.clone(), cameras, cfg)), why }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::auto_without_gpu;
    use crate::speed::tests::rec as record;

    fn rec(threads: usize, cpu: f64, vulkan: f64) -> crate::speed::SpeedRecord {
        record("llvmpipe", threads, cpu, vulkan)
    }

    #[test]
    fn segmenting_on_the_device_with_the_cpu_backend_is_refused_at_once() {
        use super::{BackendSpec, Choice};
        use crate::segment::frame::SegmentOn;
        let spec = |choice, segment_on| BackendSpec { choice, segment_on, ..Default::default() };
        let e = spec(Choice::Cpu, SegmentOn::Device).check().unwrap_err().to_string();
        assert!(e.contains("`segment_on` device") && e.contains("cpu"), "{e}");
        assert!(spec(Choice::Cpu, SegmentOn::Cpu).check().is_ok());
        assert!(spec(Choice::Vulkan, SegmentOn::Device).check().is_ok());
        // Auto is decided by the machine, when the backend opens.
        assert!(spec(Choice::Auto, SegmentOn::Device).check().is_ok());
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
