//! The segmenter's one command buffer: the stages of a frame in order, with the barrier and the
//! reason between each pair, recorded once for its settings (the radii and the colours rule
//! decide which dispatches there are; everything per frame is in the parameters).

use super::super::abi::{self, plane, seg_binding, SegPush};
use super::super::error::{vk_err, GpuResult};
use super::super::sync::{barrier, COMPUTE_RW, COMPUTE_W, HOST_R, TRANSFER_RW, TRANSFER_W};
use super::stages::SegStage;
use super::DeviceSegmenter;
use crate::segment::SegmentConfig;
use ash::vk;

/// One pass of the morphology: a direction, erosion or dilation, the radius, from and to.
#[derive(Debug, Clone, Copy)]
pub(super) struct MorphPass {
    pub mode: u32,
    pub radius: u32,
    pub src: u32,
    pub dst: u32,
}

/// The morphology's passes for `cfg` (`segment::clean`: open, then close; each erosion or
/// dilation a pass along rows into TMP and one down columns into A or B in turn), and the plane
/// the cleaned mask ends in.
pub(super) struct Plan {
    pub morph: Vec<MorphPass>,
    pub cleaned: u32,
}

pub(super) fn plan(cfg: &SegmentConfig) -> Plan {
    let mut morph = Vec::new();
    let mut cur = plane::RAW;
    let all = abi::SEG_MORPH_ALL;
    for (radius, erosion) in [(cfg.open, true), (cfg.open, false), (cfg.close, false), (cfg.close, true)] {
        if radius == 0 {
            continue;
        }
        let next = if cur == plane::A { plane::B } else { plane::A };
        let kind = if erosion { all } else { 0 };
        morph.push(MorphPass { mode: abi::SEG_MORPH_ROWS | kind, radius, src: cur, dst: plane::TMP });
        morph.push(MorphPass { mode: abi::SEG_MORPH_COLUMNS | kind, radius, src: plane::TMP, dst: next });
        cur = next;
    }
    Plan { morph, cleaned: cur }
}

impl DeviceSegmenter {
    fn dispatch(&self, cb: vk::CommandBuffer, s: SegStage, push: SegPush, elements: u32) {
        let [x, y] = super::groups(elements);
        let d = &self.ctx.device;
        // SAFETY: `cb` is recording; the pipeline and the set share the layout, whose push range
        // is one SegPush.
        unsafe {
            d.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.get(s));
            d.cmd_push_constants(cb, self.pipes.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(&push));
            d.cmd_dispatch(cb, x, y, 1);
        }
    }

    fn fill_zero(&self, cb: vk::CommandBuffer, b: u32) {
        // SAFETY: `cb` is recording, outside a render pass; the buffer was made with TRANSFER_DST.
        unsafe { self.ctx.device.cmd_fill_buffer(cb, self.bufs.device[b as usize].raw, 0, vk::WHOLE_SIZE, 0) };
    }

    fn copy(&self, cb: vk::CommandBuffer, src: vk::Buffer, src_offset: u64, dst: vk::Buffer, dst_offset: u64, size: u64) {
        // SAFETY: `cb` is recording; both buffers hold the ranges (`into_device`'s promise for
        // another's buffer).
        unsafe { self.ctx.device.cmd_copy_buffer(cb, src, dst, &[vk::BufferCopy { src_offset, dst_offset, size }]) };
    }

    /// `dispatch` with the workgroups the host wrote for this frame's box.
    fn dispatch_box(&self, cb: vk::CommandBuffer, s: SegStage, push: SegPush) {
        let d = &self.ctx.device;
        // SAFETY: as `dispatch`; the indirect buffer holds one VkDispatchIndirectCommand, written
        // by the host before the submission (which makes host writes visible).
        unsafe {
            d.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.get(s));
            d.cmd_push_constants(cb, self.pipes.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(&push));
            d.cmd_dispatch_indirect(cb, self.bufs.box_groups.raw, 0);
        }
    }

    /// A timestamp after everything recorded so far: query `i` (0 the start, then one after each
    /// part of `TIMED_PARTS`).
    fn timestamp(&self, cb: vk::CommandBuffer, i: u32) {
        // SAFETY: `cb` is recording; the query was reset at its start.
        unsafe { self.ctx.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::COMPUTE_SHADER, self.queries, i) };
    }

    /// Labels the components of plane `src` (`in_box`: the clear pixels of the box to fill,
    /// with the box's workgroups).
    fn label(&self, cb: vk::CommandBuffer, src: u32, in_box: bool, pixels: u32) {
        for mode in [abi::SEG_LABEL_INIT, abi::SEG_LABEL_MERGE, abi::SEG_LABEL_ROOTS] {
            let push = SegPush { src, dst: 0, mode, arg: in_box as u32 };
            if in_box {
                self.dispatch_box(cb, SegStage::Label, push);
            } else {
                self.dispatch(cb, SegStage::Label, push, pixels);
            }
            // Merging reads every label the first step wrote; the last step every merge.
            barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
        }
    }

    /// segment_difference's passes, then segment_morph's; returns the plane the cleaned mask
    /// ends in.
    fn record_difference_and_morph(&self, cb: vk::CommandBuffer) -> u32 {
        let words = self.params.plane_words;
        let push = |mode| SegPush { src: plane::RAW, dst: plane::RAW, mode, arg: 0 };
        self.dispatch(cb, SegStage::Difference, push(abi::SEG_DIFFERENCE_SURE), words);
        // The colours pass reads the whole histogram and the sure bits; the morphology reads RAW.
        barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
        if self.cfg.person_colours > 0.0 {
            self.dispatch(cb, SegStage::Difference, push(abi::SEG_DIFFERENCE_COLOURS), words);
            // The morphology reads RAW with his pixels added.
            barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
        }
        self.timestamp(cb, 1);
        let plan = plan(&self.cfg);
        for m in &plan.morph {
            self.dispatch(cb, SegStage::Morph, SegPush { src: m.src, dst: m.dst, mode: m.mode, arg: m.radius }, words);
            // The next pass reads the neighbouring rows and words of what this one wrote.
            barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
        }
        plan.cleaned
    }

    /// The holes of his area filled, then the components kept, from the `cleaned` plane into OUT.
    fn record_components(&self, cb: vk::CommandBuffer, cleaned: u32) {
        let (words, pixels) = (self.params.plane_words, self.params.width * self.params.height);
        // The holes of his area: the background of the box, labelled; FILLED is the cleaned mask
        // with them filled (a copy where there is no box this frame).
        self.label(cb, cleaned, true, pixels);
        self.dispatch(cb, SegStage::Keep, SegPush { src: cleaned, dst: plane::FILLED, mode: abi::SEG_KEEP_FILL, arg: 0 }, words);
        self.timestamp(cb, 3);
        // The box's open flags were read; they are cleared for the components' flags.
        barrier(&self.ctx, cb, COMPUTE_RW, TRANSFER_RW);
        self.fill_zero(cb, seg_binding::ROOT_FLAGS);
        // The flags are zero before the components' roots flag themselves ...
        barrier(&self.ctx, cb, TRANSFER_W, COMPUTE_RW);
        // ... and FILLED, which the fill pass wrote, is whole before it is labelled.
        barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
        self.label(cb, plane::FILLED, false, pixels);
        self.dispatch(cb, SegStage::Keep, SegPush { src: plane::FILLED, dst: plane::OUT, mode: abi::SEG_KEEP_LARGEST, arg: 0 }, pixels);
        // Keeping reads the largest areas every root gave.
        barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
        self.dispatch(cb, SegStage::Keep, SegPush { src: plane::FILLED, dst: plane::OUT, mode: abi::SEG_KEEP_KEEP, arg: 0 }, words);
    }

    pub(super) fn record(&mut self) -> GpuResult<()> {
        let (cb, ctx) = (self.cb, &self.ctx);
        let d = &ctx.device;
        let plane_bytes = 4 * self.params.plane_words as u64;
        let planes = self.bufs.device[seg_binding::PLANES as usize].raw;
        // SAFETY: the command buffer is new and not pending.
        unsafe {
            d.begin_command_buffer(cb, &vk::CommandBufferBeginInfo::default()).map_err(vk_err("vkBeginCommandBuffer"))?;
            d.cmd_bind_descriptor_sets(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.layout, 0, &[self.set], &[]);
        }
        // SAFETY: recording, outside a render pass.
        unsafe { d.cmd_reset_query_pool(cb, self.queries, 0, super::TIMED_PARTS.len() as u32 + 1) };
        // The last frame's reads of the counters and planes are done before they are cleared.
        barrier(ctx, cb, COMPUTE_RW, TRANSFER_RW);
        for b in [seg_binding::HIST, seg_binding::AREAS, seg_binding::ROOT_FLAGS, seg_binding::SUMMARY] {
            self.fill_zero(cb, b);
        }
        // SAFETY: the upload holds three planes; PLANES holds HIS, NEAR and PERSON_MASK in a row.
        unsafe {
            d.cmd_copy_buffer(
                cb,
                self.bufs.person_up.raw,
                planes,
                &[vk::BufferCopy { src_offset: 0, dst_offset: plane::HIS as u64 * plane_bytes, size: 3 * plane_bytes }],
            )
        };
        // The counters are zero and his planes in place before the stages read them.
        barrier(ctx, cb, TRANSFER_W, COMPUTE_RW);
        self.timestamp(cb, 0);
        let cleaned = self.record_difference_and_morph(cb);
        self.timestamp(cb, 2);
        self.record_components(cb, cleaned);
        self.timestamp(cb, 4);
        // The silhouette and its summary are written before they are copied out.
        barrier(ctx, cb, COMPUTE_W, TRANSFER_RW);
        match self.output {
            super::Output::Host => self.copy(cb, planes, plane::OUT as u64 * plane_bytes, self.bufs.planes_rb.raw, 0, plane_bytes),
            super::Output::AllPlanes => self.copy(cb, planes, 0, self.bufs.planes_rb.raw, 0, plane::COUNT as u64 * plane_bytes),
            super::Output::Device { buffer, offset } => self.copy(cb, planes, plane::OUT as u64 * plane_bytes, buffer, offset, plane_bytes),
        }
        let summary = &self.bufs.device[seg_binding::SUMMARY as usize];
        self.copy(cb, summary.raw, 0, self.bufs.summary_rb.raw, 0, summary.size);
        // The copies are done before the host reads them (the one into another buffer of the
        // device, before its owner's next submission: same queue, in order, and the engine's
        // submissions start with a barrier from every write).
        barrier(ctx, cb, TRANSFER_W, HOST_R);
        // SAFETY: recording.
        unsafe { d.end_command_buffer(cb) }.map_err(vk_err("vkEndCommandBuffer"))
    }
}
