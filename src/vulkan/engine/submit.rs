//! Submissions: the engine's recorded command buffers, one-off copies and uploads. Every
//! submission is waited for before it returns.

use super::super::abi::binding;
use super::super::error::GpuResult;
use super::super::memory::{Buffer, Place};
use super::sizing::bytes_of;
use super::Engine;
use crate::body::BodyModel;
use ash::vk;

impl Engine {
    /// Records a one-off command buffer with `f`, submits it and waits.
    pub(super) fn one_off(&self, f: impl FnOnce(vk::CommandBuffer)) -> GpuResult<()> {
        // SAFETY: the pool and the fence are the engine's own; `&self` methods submit one at a
        // time and wait, so the fence is unsignalled and nothing else records meanwhile.
        unsafe { super::super::compute::one_off(&self.ctx, self.cmd_pool, self.fence, f) }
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
