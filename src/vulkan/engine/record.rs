//! Recording: the command buffers every engine records once, at creation (`init`, `iterate`,
//! `profile`, `evaluate`), from the stages' dispatches and the barriers between them.

use super::super::abi::{binding, State, Step};
use super::super::error::{vk_err, GpuResult};
use super::super::memory::Buffer;
use super::super::pipelines::Stage;
use super::super::sync::{barrier, ANY, COMPUTE_RW, COMPUTE_W, HOST_R, TRANSFER_RW, TRANSFER_W};
use super::sizing::bytes_of;
use super::Engine;
use ash::vk;

impl Engine {
    pub(super) fn dispatch(&self, cb: vk::CommandBuffer, s: Stage) {
        let [x, y, z] = self.dims.groups(s);
        // SAFETY: `cb` is recording; the pipeline and set share the layout.
        unsafe {
            self.ctx.device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.get(s));
            self.ctx.device.cmd_dispatch(cb, x, y, z);
        }
    }

    pub(super) fn copy(&self, cb: vk::CommandBuffer, src: &Buffer, dst: &Buffer, size: u64) {
        // SAFETY: `cb` is recording; both buffers are at least `size` bytes.
        unsafe { self.ctx.device.cmd_copy_buffer(cb, src.raw, dst.raw, &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }]) };
    }

    /// Records `stages` with a barrier after each; with `timestamps`, one after each stage too.
    pub(super) fn record_stages(&self, cb: vk::CommandBuffer, stages: &[Stage], timestamps: bool) {
        for (i, &s) in stages.iter().enumerate() {
            self.dispatch(cb, s);
            // Each stage reads what the previous one wrote (and position_update the bests that
            // best_update wrote in the previous iteration). Also after swarm_init, though in any
            // iteration only one of it and position_update works: synchronisation validation
            // cannot know that, and would report the pair.
            barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
            if timestamps {
                // SAFETY: query i + 1 was reset at the start of this command buffer.
                unsafe { self.ctx.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::COMPUTE_SHADER, self.queries, i as u32 + 1) };
            }
        }
    }

    pub(super) fn begin(&self, cb: vk::CommandBuffer) -> GpuResult<()> {
        // SAFETY: the command buffer is not in use (every submission is waited for).
        unsafe {
            self.ctx.device.reset_command_buffer(cb, vk::CommandBufferResetFlags::empty()).map_err(vk_err("vkResetCommandBuffer"))?;
            self.ctx.device.begin_command_buffer(cb, &vk::CommandBufferBeginInfo::default()).map_err(vk_err("vkBeginCommandBuffer"))?;
            self.ctx.device.cmd_bind_descriptor_sets(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.layout, 0, &[self.set], &[]);
        }
        // The previous submission's shader writes and copies are done before this one starts.
        barrier(&self.ctx, cb, ANY, ANY);
        Ok(())
    }

    pub(super) fn end(&self, cb: vk::CommandBuffer) -> GpuResult<()> {
        // SAFETY: recording.
        unsafe { self.ctx.device.end_command_buffer(cb) }.map_err(vk_err("vkEndCommandBuffer"))
    }

    /// Copies the state to the host at the end of a command buffer.
    pub(super) fn record_state_readback(&self, cb: vk::CommandBuffer) {
        // best_update's writes to the state are done before the copy reads them.
        barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
        self.copy(cb, self.bufs.get(binding::STATE), &self.bufs.state_host, bytes_of::<State>(1));
        // The copy is done before the host reads the mapped state.
        barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
    }

    pub(super) fn record_all(&self) -> GpuResult<()> {
        let b = &self.bufs;

        // `init`: the table of steps, its inertia rows and the starting state; the first
        // iteration then initialises the first step (state.init_pending).
        let cb = self.init_cb;
        self.begin(cb)?;
        self.copy(cb, &b.step_up, b.get(binding::STEPS), b.step_up.size);
        self.copy(cb, &b.w_up, b.get(binding::W_TABLES), b.w_up.size);
        self.copy(cb, &b.state_host, b.get(binding::STATE), bytes_of::<State>(1));
        // Every stage reads the steps, the inertia table and the state just copied.
        barrier(&self.ctx, cb, TRANSFER_W, COMPUTE_RW);
        self.end(cb)?;

        let cb = self.iter_cb;
        self.begin(cb)?;
        for _ in 0..self.cfg.batch {
            self.record_stages(cb, &self.iteration, false);
        }
        self.record_state_readback(cb);
        self.end(cb)?;

        let cb = self.profile_cb;
        self.begin(cb)?;
        // SAFETY: recording, outside any render pass.
        unsafe {
            self.ctx.device.cmd_reset_query_pool(cb, self.queries, 0, self.iteration.len() as u32 + 1);
            self.ctx.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::COMPUTE_SHADER, self.queries, 0);
        }
        self.record_stages(cb, &self.iteration, true);
        self.record_state_readback(cb);
        self.end(cb)?;

        let cb = self.eval_cb;
        self.begin(cb)?;
        self.copy(cb, &b.step_up, b.get(binding::STEPS), bytes_of::<Step>(1));
        self.copy(cb, &b.pose_up, b.get(binding::POS), b.pose_up.size);
        self.copy(cb, &b.state_host, b.get(binding::STATE), bytes_of::<State>(1));
        if b.debug.is_some() {
            // SAFETY: whole-buffer fill.
            unsafe { self.ctx.device.cmd_fill_buffer(cb, b.get(binding::MASKS).raw, 0, vk::WHOLE_SIZE, 0) };
        }
        // The stages read the poses, the step and the (running) state just copied, and raster
        // writes bitmasks over the cleared buffer.
        barrier(&self.ctx, cb, TRANSFER_W, COMPUTE_RW);
        let evaluate: Vec<Stage> =
            self.iteration.iter().copied().filter(|s| matches!(s, Stage::Subdivide | Stage::RasterProject | Stage::Raster)).collect();
        self.record_stages(cb, &evaluate, false);
        // raster's counts are done before they are copied out...
        barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
        self.copy(cb, b.get(binding::COUNTS), &b.counts_rb, b.counts_rb.size);
        // ...and copied before fitness runs (the chain through the copy also brings raster's
        // counts to fitness).
        barrier(&self.ctx, cb, (vk::PipelineStageFlags::TRANSFER, vk::AccessFlags::TRANSFER_READ), COMPUTE_RW);
        self.record_stages(cb, &[Stage::Fitness], false);
        // fitness has written the fitnesses before they are copied out.
        barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
        self.copy(cb, b.get(binding::FIT), &b.fit_rb, b.fit_rb.size);
        if let Some([cage, refined, snapped, masks]) = &b.debug {
            self.copy(cb, b.get(binding::CAGE), cage, cage.size);
            self.copy(cb, b.get(binding::REFINED), refined, refined.size);
            self.copy(cb, b.get(binding::SNAPPED), snapped, snapped.size);
            self.copy(cb, b.get(binding::MASKS), masks, masks.size);
        }
        // The copies are done before the host reads them.
        barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
        self.end(cb)
    }
}
