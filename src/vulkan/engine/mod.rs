//! The engine: the buffers of one capture and swarm size, and the command buffers that run the
//! stages. Command buffers are recorded once, at creation: every size is fixed then and every
//! per-step value lives in a buffer, so a step costs one host write and a few submissions.
//!
//! - `init`: upload a table of steps (a whole frame's, up to `abi::MAX_FRAME_STEPS`), their
//!   inertia rows and the starting state.
//! - `iterate`: `batch` PSO iterations. Every decision is made on the GPU: when a step stops,
//!   best_update puts its best into the running estimate and the next iteration initialises the
//!   next step; once the last step has stopped, the later iterations' dispatches return at once.
//!   The host reads the state after each submission, never inside one, and a frame costs as many
//!   submissions as its iterations fill batches.
//! - `profile`: one iteration with a timestamp after every stage.
//! - `evaluate`: fitness (and counts) of given poses, for `score` and the parity tests.
//!
//! One idea per file: `sizing` (every size and workgroup grid), `buffers` (the buffer table by
//! binding), `params` (what the shaders read of the model and cameras), `sync` (the named
//! barriers), `record` (the command buffers), `submit` (submissions and uploads), and `probes`
//! (test read-backs, feature `probes` only). This file holds the engine's life: creation, the
//! per-frame and per-step calls, and destruction.

mod buffers;
mod params;
#[cfg(feature = "probes")]
mod probes;
mod record;
mod sizing;
mod submit;

#[cfg(feature = "probes")]
pub use probes::Intermediates;
pub use sizing::{Dims, EngineConfig};

use super::abi::{self, binding, CameraGpu, State, Step, MAX_DOFS, MAX_FRAME_STEPS};
use super::context::Context;
use super::error::{vk_err, GpuResult};
use super::memory::{Buffer, Memory, Place};
use super::pipelines::{self, Pipelines, Stage};
use crate::body::BodyModel;
use crate::camera::Camera;
use crate::pso::fitness::Counts;
use crate::pso::PsoConfig;
use crate::silhouette::Bitmask;
use ash::vk;
use buffers::Buffers;
use sizing::bytes_of;
use std::sync::Arc;

/// What `evaluate` returns: per pose its fitness and per-view counts.
pub struct Evaluated {
    pub fitness: Vec<f64>,
    pub counts: Vec<Vec<Counts>>,
}

/// The buffers of one capture and swarm size, and the command buffers that run the stages.
///
/// ## Safety
/// The engine owns every handle it creates; the command buffers are recorded against its buffers
/// and descriptor set once and never re-recorded. Submissions are waited for before the host
/// touches a mapped buffer again, so `&mut self` methods never race the device.
pub struct Engine {
    cmd_pool: vk::CommandPool,
    desc_pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    fence: vk::Fence,
    queries: vk::QueryPool,
    init_cb: vk::CommandBuffer,
    iter_cb: vk::CommandBuffer,
    profile_cb: vk::CommandBuffer,
    eval_cb: vk::CommandBuffer,
    // Dropped after the handles above are destroyed (Drop body runs first), buffers before the
    // allocator, the allocator before the device.
    bufs: Buffers,
    pipes: Pipelines,
    pub mem: Arc<Memory>,
    pub ctx: Arc<Context>,
    pub dims: Dims,
    pub cfg: EngineConfig,
    cameras: Vec<CameraGpu>,
    /// The stages of one iteration (`pipelines::iteration`).
    pub iteration: Vec<Stage>,
    /// What the shaders read in `params`, as uploaded.
    params: abi::Params,
}

impl Engine {
    /// Allocates everything for `cameras` (sizes, calibration) and `model`, uploads the model, and
    /// records the command buffers. Fails with a clear message when a device limit is too small.
    pub fn new(ctx: Arc<Context>, model: &BodyModel, cameras: &[Camera], pso: PsoConfig, cfg: EngineConfig) -> crate::Result<Engine> {
        let (dims, offsets) = sizing::Dims::new(model, cameras, &pso, &cfg, &ctx.info.limits)?;
        let readback = cfg.readback;
        let mem = Memory::new(ctx.clone())?;
        let bufs = Buffers::new(&mem, &dims, cfg.readback)?;
        let raster = pipelines::RasterSpec {
            band_words: dims.band_words,
            wg: cfg.raster_wg,
            verts: dims.raster_verts(),
            queue: dims.raster_queue(),
        };
        let pipes = Pipelines::new(ctx.clone(), raster)?;
        let cams: Vec<CameraGpu> = cameras.iter().zip(&offsets).map(|(c, &o)| params::camera_gpu(c, o)).collect();
        let mut e = Engine {
            cmd_pool: vk::CommandPool::null(),
            desc_pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
            fence: vk::Fence::null(),
            queries: vk::QueryPool::null(),
            init_cb: vk::CommandBuffer::null(),
            iter_cb: vk::CommandBuffer::null(),
            profile_cb: vk::CommandBuffer::null(),
            eval_cb: vk::CommandBuffer::null(),
            bufs,
            pipes,
            mem,
            ctx,
            dims,
            cfg,
            cameras: cams,
            iteration: pipelines::iteration(dims.raster_projects),
            params: params::params(model, &pso, &dims, readback),
        };
        e.create_handles()?;
        e.upload_model(model)?;
        e.record_all()?;
        Ok(e)
    }

    fn create_handles(&mut self) -> GpuResult<()> {
        let d = &self.ctx.device;
        let buffers: Vec<vk::Buffer> = abi::BINDINGS.iter().map(|b| self.bufs.get(b.binding).raw).collect();
        (self.desc_pool, self.set) = super::compute::storage_set(&self.ctx, self.pipes.set_layout, abi::BINDINGS, &buffers)?;
        // SAFETY: valid device; each handle is stored at once so that Drop destroys it.
        unsafe {
            self.cmd_pool = d
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(self.ctx.queue_family)
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                    None,
                )
                .map_err(vk_err("vkCreateCommandPool"))?;
            self.fence = d.create_fence(&vk::FenceCreateInfo::default(), None).map_err(vk_err("vkCreateFence"))?;
            self.queries = d
                .create_query_pool(
                    &vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(self.iteration.len() as u32 + 1),
                    None,
                )
                .map_err(vk_err("vkCreateQueryPool"))?;
            let cbs = d
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(self.cmd_pool)
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(4),
                )
                .map_err(vk_err("vkAllocateCommandBuffers"))?;
            [self.init_cb, self.iter_cb, self.profile_cb, self.eval_cb] = [cbs[0], cbs[1], cbs[2], cbs[3]];
        }
        Ok(())
    }

    /// Makes `observed` (one bitmask per camera, the calibration's sizes) the frame to fit.
    pub fn load_frame(&mut self, observed: &[Bitmask]) -> crate::Result<()> {
        if observed.len() != self.cameras.len() {
            return Err(crate::Error::Usage(format!("{} silhouettes for {} cameras", observed.len(), self.cameras.len())));
        }
        let mut words = Vec::with_capacity(self.dims.mask_words as usize);
        for (i, (m, c)) in observed.iter().zip(&self.cameras).enumerate() {
            if (m.width, m.height) != (c.width, c.height) || m.stride != c.words_per_row {
                return Err(crate::Error::Usage(format!(
                    "silhouette {i} is {}x{}, its camera {}x{}",
                    m.width, m.height, c.width, c.height
                )));
            }
            words.extend_from_slice(&m.words);
        }
        self.bufs.observed_up.write(&words);
        let size = bytes_of::<u32>(words.len());
        let (src, dst) = (self.bufs.observed_up.raw, self.bufs.get(binding::OBSERVED).raw);
        self.one_off(|cb| {
            // SAFETY: both buffers hold the frame's words.
            unsafe { self.ctx.device.cmd_copy_buffer(cb, src, dst, &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }]) };
        })?;
        let summaries: Vec<_> = observed.iter().map(crate::segment::frame::MaskSummary::of).collect();
        self.load_summaries(&summaries)
    }

    /// Where view `v`'s observed silhouette lies: the buffer, and the offset and length in bytes,
    /// for a segmentation on this device to write it straight there ([`Engine::load_summaries`]
    /// then makes it the frame).
    pub fn observed_target(&self, v: usize) -> (vk::Buffer, u64, u64) {
        let c = &self.cameras[v];
        (
            self.bufs.get(binding::OBSERVED).raw,
            bytes_of::<u32>(c.mask_offset as usize),
            bytes_of::<u32>((c.words_per_row * c.height) as usize),
        )
    }

    /// The loaded frame's observed silhouettes, read back (one per camera).
    pub fn observed_masks(&self) -> crate::Result<Vec<Bitmask>> {
        let words = self.dims.mask_words as usize;
        let rb = Buffer::new(&self.mem, "observed readback", bytes_of::<u32>(words), Place::Readback)?;
        let src = self.bufs.get(binding::OBSERVED);
        self.one_off(|cb| {
            self.copy(cb, src, &rb, bytes_of::<u32>(words));
            // The copy is done before the host reads it.
            super::sync::barrier(&self.ctx, cb, super::sync::TRANSFER_W, super::sync::HOST_R);
        })?;
        let all: Vec<u32> = rb.read(words);
        Ok(self
            .cameras
            .iter()
            .map(|c| {
                let at = c.mask_offset as usize;
                let n = (c.words_per_row * c.height) as usize;
                Bitmask { width: c.width, height: c.height, stride: c.words_per_row, words: all[at..at + n].to_vec() }
            })
            .collect())
    }

    /// Makes the silhouettes written into `observed_target` the frame to fit, given what each
    /// is (`summaries`, one per camera): its count and whether it reaches the border.
    pub fn load_summaries(&mut self, summaries: &[crate::segment::frame::MaskSummary]) -> crate::Result<()> {
        if summaries.len() != self.cameras.len() {
            return Err(crate::Error::Usage(format!("{} silhouettes for {} cameras", summaries.len(), self.cameras.len())));
        }
        for (i, (m, c)) in summaries.iter().zip(&mut self.cameras).enumerate() {
            if (m.width, m.height) != (c.width, c.height) {
                return Err(crate::Error::Usage(format!(
                    "silhouette {i} is {}x{}, its camera {}x{}",
                    m.width, m.height, c.width, c.height
                )));
            }
            c.z = m.count as u32;
            c.weight = crate::pso::fitness::border_weight(m.touches_border());
        }
        self.upload(self.bufs.get(binding::CAMERAS), &self.cameras)?;
        Ok(())
    }

    /// Makes `keypoints` (one entry per camera, or none) the loaded frame's keypoints; the
    /// fitness adds their term until the next call.
    pub fn load_keypoints(&mut self, keypoints: &[crate::keypoints::ViewKeypoints]) -> crate::Result<()> {
        let keypoints = crate::keypoints::checked(keypoints, self.cameras.len())?;
        // A capture without keypoints loads none every frame: nothing to upload.
        if keypoints.iter().all(|k| k.points.is_empty()) && self.cameras.iter().all(|c| c.n_kp == 0) {
            return Ok(());
        }
        let mut table: Vec<abi::KeypointGpu> = vec![bytemuck::Zeroable::zeroed(); self.cameras.len() * abi::MAX_VIEW_KEYPOINTS];
        for (v, c) in self.cameras.iter_mut().enumerate() {
            let Some(k) = keypoints.get(v) else {
                c.n_kp = 0;
                continue;
            };
            c.n_kp = k.points.len() as u32;
            c.kp_s2 = k.sigma2.max(f32::MIN_POSITIVE);
            for (slot, p) in table[v * abi::MAX_VIEW_KEYPOINTS..].iter_mut().zip(&k.points) {
                *slot = abi::KeypointGpu { a: p.a, b: p.b, mirror: p.mirror, x: p.x, y: p.y, w: p.w };
            }
        }
        self.upload(self.bufs.get(binding::KEYPOINTS), &table)?;
        self.upload(self.bufs.get(binding::CAMERAS), &self.cameras)?;
        Ok(())
    }

    /// Writes a table of steps for the next `init` submission: `steps[i]` runs with the inertia
    /// row `w_tables[i]` (at most `dims.w_table` entries), the first from `start`, each later one
    /// from the estimate the ones before it left.
    pub fn set_steps(&mut self, steps: &[Step], w_tables: &[Vec<f32>], start: &crate::body::Pose) -> crate::Result<()> {
        let w = self.dims.w_table as usize;
        if steps.is_empty() || steps.len() > MAX_FRAME_STEPS || w_tables.len() != steps.len() || w_tables.iter().any(|r| r.len() > w) {
            return Err(crate::Error::Usage(format!(
                "a table of {} steps and {} inertia rows: the engine runs 1 to {MAX_FRAME_STEPS} steps, rows of up to {w}",
                steps.len(),
                w_tables.len()
            )));
        }
        let mut rows = vec![0.0f32; steps.len() * w];
        for (row, table) in rows.chunks_mut(w).zip(w_tables) {
            row[..table.len()].copy_from_slice(table);
        }
        let mut state: State = bytemuck::Zeroable::zeroed();
        state.n_slots = steps.len() as u32;
        state.init_pending = 1;
        state.estimate = *start;
        self.bufs.step_up.write(steps);
        self.bufs.w_up.write(&rows);
        self.bufs.state_host.write(std::slice::from_ref(&state));
        Ok(())
    }

    /// `init`, then `iterate` until the table's last step has stopped: one small read per
    /// submission, none inside one.
    pub fn run_steps(&mut self) -> GpuResult<State> {
        self.submit(&[self.init_cb, self.iter_cb])?;
        let mut state = self.state();
        while state.stopped == 0 {
            self.submit(&[self.iter_cb])?;
            state = self.state();
        }
        Ok(state)
    }

    /// Submits `init` only (the next iteration initialises the first step), for profiling.
    pub fn init_only(&mut self) -> GpuResult<State> {
        self.submit(&[self.init_cb])?;
        Ok(self.state())
    }

    /// One profiled iteration: device nanoseconds per stage of `iteration`, and the state after it.
    pub fn profile_iteration(&mut self) -> GpuResult<(Vec<f64>, State)> {
        self.submit(&[self.profile_cb])?;
        let mut ticks = vec![0u64; self.iteration.len() + 1];
        // SAFETY: all queries were written by the finished submission.
        unsafe {
            self.ctx.device.get_query_pool_results(self.queries, 0, &mut ticks, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
        }
        .map_err(vk_err("vkGetQueryPoolResults"))?;
        let period = self.ctx.timestamp_period();
        let mut out = vec![0.0; self.iteration.len()];
        for (i, o) in out.iter_mut().enumerate() {
            *o = ticks[i + 1].saturating_sub(ticks[i]) as f64 * period;
        }
        Ok((out, self.state()))
    }

    /// The swarm state as the last submission left it.
    pub fn state(&self) -> State {
        self.bufs.state_host.read::<State>(1)[0]
    }

    /// Fitness and per-view counts of up to `particles` full poses against the loaded frame.
    pub fn evaluate(&mut self, poses: &[crate::body::Pose]) -> crate::Result<Evaluated> {
        let p = self.dims.particles as usize;
        if poses.is_empty() || poses.len() > p {
            return Err(crate::Error::Usage(format!("evaluate takes 1 to {p} poses, got {}", poses.len())));
        }
        let mut step: Step = bytemuck::Zeroable::zeroed();
        step.n_dofs = MAX_DOFS as u32;
        step.stop_k = u32::MAX;
        // Absolute angles: the root unturned.
        step.basis = glam::Mat3::IDENTITY.to_cols_array();
        for (i, d) in step.dof_index.iter_mut().enumerate() {
            *d = i as u32;
        }
        // Unused particles repeat the first pose.
        let flat: Vec<f32> = (0..p).flat_map(|i| *poses.get(i).unwrap_or(&poses[0])).collect();
        let mut state: State = bytemuck::Zeroable::zeroed();
        state.estimate = poses[0];
        self.bufs.step_up.write(std::slice::from_ref(&step));
        self.bufs.pose_up.write(&flat);
        self.bufs.state_host.write(std::slice::from_ref(&state));
        self.submit(&[self.eval_cb])?;
        let fit: Vec<f64> = self.bufs.fit_rb.read(p);
        let counts: Vec<[u32; 2]> = self.bufs.counts_rb.read(p * self.dims.views as usize);
        let v = self.dims.views as usize;
        Ok(Evaluated {
            fitness: fit[..poses.len()].to_vec(),
            counts: (0..poses.len())
                .map(|i| counts[i * v..(i + 1) * v].iter().map(|c| Counts { and: c[0], model: c[1] }).collect())
                .collect(),
        })
    }

    /// Device-to-device copy bandwidth, bytes per second (read plus write), timed with timestamps
    /// over a copy of `bytes`: the memory rate the benchmark's floor uses.
    pub fn copy_bandwidth(&self, bytes: u64) -> GpuResult<f64> {
        let a = Buffer::new(&self.mem, "bandwidth src", bytes, Place::Device)?;
        let b = Buffer::new(&self.mem, "bandwidth dst", bytes, Place::Device)?;
        let mut best = f64::MAX;
        for _ in 0..5 {
            self.one_off(|cb| {
                // SAFETY: recording, outside a render pass; queries 0 and 1 are reset first.
                unsafe {
                    self.ctx.device.cmd_reset_query_pool(cb, self.queries, 0, 2);
                    self.ctx.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::TOP_OF_PIPE, self.queries, 0);
                }
                self.copy(cb, &a, &b, bytes);
                // SAFETY: as above.
                unsafe { self.ctx.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::BOTTOM_OF_PIPE, self.queries, 1) };
            })?;
            let mut t = [0u64; 2];
            // SAFETY: both queries were written by the finished submission.
            unsafe {
                self.ctx.device.get_query_pool_results(self.queries, 0, &mut t, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
            }
            .map_err(vk_err("vkGetQueryPoolResults"))?;
            best = best.min(t[1].saturating_sub(t[0]) as f64 * self.ctx.timestamp_period() * 1e-9);
        }
        Ok(2.0 * bytes as f64 / best.max(1e-12))
    }
}

impl Drop for Engine {
    fn drop(&mut self) {
        let d = &self.ctx.device;
        // SAFETY: after the wait nothing on the device uses these handles; null handles (a
        // failed construction) are ignored by Vulkan. Buffers, pipelines and memory drop after
        // this body, in field order.
        unsafe {
            let _ = d.device_wait_idle();
            d.destroy_query_pool(self.queries, None);
            d.destroy_fence(self.fence, None);
            d.destroy_descriptor_pool(self.desc_pool, None);
            d.destroy_command_pool(self.cmd_pool, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::abi::MAX_JOINT_DEPTH;
    use crate::body::skeleton::{NUM_JOINTS, PARENT};

    #[test]
    fn the_shaders_joint_depth_is_the_skeletons() {
        let depth = |mut j: usize| {
            let mut d = 0;
            while j != 0 {
                j = PARENT[j];
                d += 1;
            }
            d
        };
        assert_eq!((0..NUM_JOINTS).map(depth).max(), Some(MAX_JOINT_DEPTH));
    }
}
