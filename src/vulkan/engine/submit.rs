//! Submissions: the engine's recorded command buffers, one-off copies and uploads. Every
//! submission is waited for before it returns.

use super::super::abi::binding;
use super::super::error::{vk_err, GpuResult};
use super::super::memory::{Buffer, Place};
use super::super::sync::{barrier, ANY};
use super::sizing::bytes_of;
use super::Engine;
use crate::body::BodyModel;
use ash::vk;

impl Engine {
    /// Records a one-off command buffer with `f`, submits it and waits.
    pub(super) fn one_off(&self, f: impl FnOnce(vk::CommandBuffer)) -> GpuResult<()> {
        let d = &self.ctx.device;
        // SAFETY: the pool belongs to this device; the buffer is freed after the wait.
        unsafe {
            let cb = d
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(self.cmd_pool)
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
                .map_err(vk_err("vkAllocateCommandBuffers"))?[0];
            let r = (|| {
                d.begin_command_buffer(cb, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
                    .map_err(vk_err("vkBeginCommandBuffer"))?;
                // Whatever ran before (uploads, other submissions) is finished and visible.
                barrier(&self.ctx, cb, ANY, ANY);
                f(cb);
                d.end_command_buffer(cb).map_err(vk_err("vkEndCommandBuffer"))?;
                self.submit(&[cb])
            })();
            d.free_command_buffers(self.cmd_pool, &[cb]);
            r
        }
    }

    pub(super) fn submit(&self, cbs: &[vk::CommandBuffer]) -> GpuResult<()> {
        // SAFETY: the command buffers are fully recorded and not pending (every submission is
        // waited for); the fence is the engine's own, unsignalled between submissions.
        unsafe { self.ctx.submit_and_wait(cbs, self.fence) }
    }

    /// Copies `data` into a device buffer through a staging buffer.
    pub(super) fn upload<T: bytemuck::Pod>(&self, dst: &Buffer, data: &[T]) -> GpuResult<()> {
        let mut staging = Buffer::new(&self.mem, "staging", bytes_of::<T>(data.len()), Place::Upload)?;
        staging.write(data);
        let size = bytes_of::<T>(data.len()).max(4);
        self.one_off(|cb| {
            // SAFETY: both buffers are at least `size` bytes.
            unsafe { self.ctx.device.cmd_copy_buffer(cb, staging.raw, dst.raw, &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }]) };
        })
    }

    pub(super) fn upload_model(&mut self, model: &BodyModel) -> GpuResult<()> {
        let b = &self.bufs;
        self.upload(b.get(binding::PARAMS), std::slice::from_ref(&self.params))?;
        let local: Vec<[f32; 4]> = model.cage.local.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
        self.upload(b.get(binding::CAGE_LOCAL), &local)?;
        self.upload(b.get(binding::CAGE_JOINT), &model.cage.joint)?;
        self.upload(b.get(binding::STENCIL_OFFSETS), &model.stencil.offsets)?;
        let entries: Vec<[u32; 2]> = model.stencil.indices.iter().zip(&model.stencil.weights).map(|(&i, w)| [i, w.to_bits()]).collect();
        self.upload(b.get(binding::STENCIL_ENTRIES), &entries)?;
        self.upload(b.get(binding::FACES), &model.faces)?;
        // raster writes every (particle, view)'s counts before anything reads them.
        self.upload(b.get(binding::CAMERAS), &self.cameras)
    }
}
