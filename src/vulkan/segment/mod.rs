//! Silhouettes from camera images on the device: [`crate::segment::segment`]'s stages as compute
//! pipelines (`stages` names each with its CPU twin), for one camera's frames. The background
//! model is uploaded once; a frame costs the upload of its pixels (and of the person's area, where
//! keypoints saw him), one submission of a command buffer recorded once, and the read-back of the
//! silhouette and its summary.
//!
//! What stays on the CPU, and why: the lighting gain (a median over a sixteenth of the pixels, a
//! selection a GPU does badly and the CPU does in well under a millisecond), the person's area
//! (drawn from a few keypoints), and a person mask taken as the silhouette itself
//! (`MaskUse::Only`: there is no difference to compute, only the mask's components).

mod record;
pub mod stages;

use super::abi::{self, plane, seg_binding, SegParams, SegSummary, SEG_BINDINGS};
use super::context::Context;
use super::error::{vk_err, GpuResult};
use super::memory::{Buffer, Memory, Place};
use crate::segment::frame::MaskSummary;
use crate::segment::person::PersonArea;
use crate::segment::{BackgroundModel, MaskUse, SegmentConfig};
use crate::silhouette::Bitmask;
use ash::vk;
use image::RgbImage;
use stages::SegPipelines;
use std::sync::Arc;

/// The parts of a frame the segmenter times on the device ([`DeviceSegmenter::part_times`]):
/// segment_difference's passes, segment_morph's, the holes (segment_label in the box and
/// segment_keep's fill), the components (segment_label and segment_keep's other two).
pub const TIMED_PARTS: [&str; 4] = ["difference", "morph", "holes", "components"];

/// Where a frame's silhouette goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// Back to the host ([`DeviceSegmenter::segment`]).
    Host,
    /// Back to the host with every plane ([`DeviceSegmenter::planes`], for tests).
    AllPlanes,
    /// Into a buffer of the same device at an offset, there to stay (the engine's observed
    /// silhouettes, `Engine::observed_target`); only its summary comes back.
    Device { buffer: vk::Buffer, offset: u64 },
}

/// The device buffers by binding, and the host-visible ones the host writes and reads.
struct SegBuffers {
    /// `device[b]` is the buffer of `SEG_BINDINGS[b]` (the parameters and the pixels are
    /// host-visible, written by the host and read once by the device).
    device: Vec<Buffer>,
    /// His area, band and mask, copied into their planes.
    person_up: Buffer,
    /// The workgroups of the dispatches over the box whose holes are filled (`groups` of its
    /// pixels), written per frame: the box is a small part of the picture, or none.
    box_groups: Buffer,
    /// The silhouette's plane (every plane, for `Output::AllPlanes`; none for `Output::Device`),
    /// and the summary.
    planes_rb: Buffer,
    summary_rb: Buffer,
}

impl SegBuffers {
    /// The buffers of a picture of `n` pixels, `plane_words` a plane, for `output`.
    fn new(mem: &Arc<Memory>, n: u64, plane_words: u32, output: Output) -> GpuResult<SegBuffers> {
        let bytes = |b: u32| -> u64 {
            match b {
                seg_binding::PARAMS => std::mem::size_of::<SegParams>() as u64,
                seg_binding::RGB => (3 * n).next_multiple_of(4),
                seg_binding::BG_MEAN => 12 * n,
                seg_binding::PLANES => 4 * plane::COUNT as u64 * plane_words as u64,
                seg_binding::HIST => 4 * (abi::SEG_HIST_TOTAL as u64 + 1),
                seg_binding::SUMMARY => std::mem::size_of::<SegSummary>() as u64,
                _ => 4 * n,
            }
        };
        let device = SEG_BINDINGS
            .iter()
            .enumerate()
            .map(|(i, b)| {
                assert_eq!(b.binding as usize, i, "abi::SEG_BINDINGS is in binding order");
                let host = matches!(b.binding, seg_binding::PARAMS | seg_binding::RGB);
                Buffer::new(mem, b.name, bytes(b.binding), if host { Place::Upload } else { Place::Device })
            })
            .collect::<GpuResult<Vec<_>>>()?;
        let planes_read = match output {
            Output::Host => 1,
            Output::AllPlanes => plane::COUNT,
            Output::Device { .. } => 0,
        };
        Ok(SegBuffers {
            device,
            person_up: Buffer::new(mem, "person planes upload", 4 * 3 * plane_words as u64, Place::Upload)?,
            box_groups: Buffer::new(mem, "box dispatch", std::mem::size_of::<vk::DispatchIndirectCommand>() as u64, Place::Upload)?,
            planes_rb: Buffer::new(mem, "planes readback", 4 * planes_read as u64 * plane_words as u64, Place::Readback)?,
            summary_rb: Buffer::new(mem, "summary readback", bytes(seg_binding::SUMMARY), Place::Readback)?,
        })
    }
}

/// `cfg`'s thresholds for a `w` x `h` picture, before any frame (no gain, no person, no box).
fn params(cfg: &SegmentConfig, w: u32, h: u32) -> SegParams {
    let stride = w.div_ceil(32);
    SegParams {
        width: w,
        height: h,
        stride,
        plane_words: stride * h,
        gain: 1.0,
        threshold: cfg.threshold,
        sigmas: cfg.sigmas,
        shadow: cfg.shadow,
        person_threshold: cfg.person_threshold,
        person_colours: cfg.person_colours,
        noise_per_threshold: crate::segment::colours::NOISE_PER_THRESHOLD,
        min_component: cfg.min_component,
        min_sure: crate::segment::colours::MIN_SURE as u32,
        has_person: 0,
        box_x0: 0,
        box_y0: 0,
        box_w: 0,
        box_h: 0,
        combine: abi::SEG_COMBINE_NONE,
    }
}

/// One camera's segmentation on the device.
///
/// ## Safety
/// The segmenter owns every handle it creates; its command buffer is recorded once against its
/// buffers and never re-recorded, and every submission is waited for before the host writes a
/// mapped buffer again, so `&mut self` methods never race the device.
pub struct DeviceSegmenter {
    cmd_pool: vk::CommandPool,
    desc_pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    fence: vk::Fence,
    queries: vk::QueryPool,
    cb: vk::CommandBuffer,
    // Dropped after the handles above (Drop body runs first), buffers before the allocator.
    bufs: SegBuffers,
    pipes: SegPipelines,
    mem: Arc<Memory>,
    ctx: Arc<Context>,
    bg: Arc<BackgroundModel>,
    cfg: SegmentConfig,
    params: SegParams,
    output: Output,
}

/// The most pixels a picture may have: the smoothed histogram's sum, a `uint`, adds up to 27
/// (a bin's neighbourhood) per pixel of him (159 M pixels; 8K is 33 M).
pub const MAX_PIXELS: u32 = u32::MAX / 27;

/// Workgroups `(x, y)` for `n` elements of a stage, x within the 65,535 every device allows.
fn groups(n: u32) -> [u32; 2] {
    let g = n.div_ceil(abi::SEG_WG_SIZE).max(1);
    let x = g.min(65_535);
    [x, g.div_ceil(x)]
}

impl DeviceSegmenter {
    /// Uploads `bg` and records the command buffer for `cfg`'s stages, the silhouette going back
    /// to the host (`Output::Host` or `AllPlanes`).
    pub fn new(ctx: Arc<Context>, bg: Arc<BackgroundModel>, cfg: &SegmentConfig, output: Output) -> crate::Result<DeviceSegmenter> {
        if let Output::Device { .. } = output {
            return Err(crate::Error::Usage("a segmenter writing into a device buffer is made by `into_device`".into()));
        }
        // SAFETY: no device buffer is written.
        unsafe { Self::with_output(ctx, bg, cfg, output) }
    }

    /// As [`DeviceSegmenter::new`], each frame's silhouette written into `buffer` at `offset`
    /// (bytes) and left there: [`DeviceSegmenter::run`] returns only its summary.
    ///
    /// # Safety
    /// `buffer` belongs to `ctx`'s device, was made with TRANSFER_DST, holds a plane (`height`
    /// rows of `width.div_ceil(32)` words) from `offset`, and outlives the segmenter; nothing
    /// else uses it while [`DeviceSegmenter::run`] runs.
    pub unsafe fn into_device(
        ctx: Arc<Context>,
        bg: Arc<BackgroundModel>,
        cfg: &SegmentConfig,
        buffer: vk::Buffer,
        offset: u64,
    ) -> crate::Result<DeviceSegmenter> {
        // SAFETY: the caller's promises.
        unsafe { Self::with_output(ctx, bg, cfg, Output::Device { buffer, offset }) }
    }

    /// # Safety
    /// As [`DeviceSegmenter::into_device`] for `Output::Device`.
    unsafe fn with_output(
        ctx: Arc<Context>,
        bg: Arc<BackgroundModel>,
        cfg: &SegmentConfig,
        output: Output,
    ) -> crate::Result<DeviceSegmenter> {
        cfg.validate().map_err(crate::Error::Usage)?;
        let (w, h) = (bg.width, bg.height);
        let n = w as u64 * h as u64;
        let limit = ctx.info.limits.max_compute_work_group_count[1] as u64;
        if n == 0 || n > MAX_PIXELS as u64 || groups(n as u32)[1] as u64 > limit {
            return Err(crate::Error::Usage(format!("a {w}x{h} background: the device segments pictures of 1 to {MAX_PIXELS} pixels")));
        }
        let mem = Memory::new(ctx.clone())?;
        let params = params(cfg, w, h);
        let bufs = SegBuffers::new(&mem, n, params.plane_words, output)?;
        let pipes = SegPipelines::new(ctx.clone())?;
        let mut s = DeviceSegmenter {
            cmd_pool: vk::CommandPool::null(),
            desc_pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
            fence: vk::Fence::null(),
            queries: vk::QueryPool::null(),
            cb: vk::CommandBuffer::null(),
            bufs,
            pipes,
            mem,
            ctx,
            bg,
            cfg: *cfg,
            params,
            output,
        };
        s.create_handles()?;
        s.upload_background()?;
        s.record()?;
        Ok(s)
    }

    fn create_handles(&mut self) -> GpuResult<()> {
        let d = &self.ctx.device;
        let buffers: Vec<vk::Buffer> = self.bufs.device.iter().map(|b| b.raw).collect();
        (self.desc_pool, self.set) = super::compute::storage_set(&self.ctx, self.pipes.set_layout, SEG_BINDINGS, &buffers)?;
        // SAFETY: valid device; each handle is stored at once so that Drop destroys it.
        unsafe {
            self.cmd_pool = d
                .create_command_pool(&vk::CommandPoolCreateInfo::default().queue_family_index(self.ctx.queue_family), None)
                .map_err(vk_err("vkCreateCommandPool"))?;
            self.fence = d.create_fence(&vk::FenceCreateInfo::default(), None).map_err(vk_err("vkCreateFence"))?;
            self.queries = d
                .create_query_pool(
                    &vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(TIMED_PARTS.len() as u32 + 1),
                    None,
                )
                .map_err(vk_err("vkCreateQueryPool"))?;
            self.cb = d
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(self.cmd_pool)
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
                .map_err(vk_err("vkAllocateCommandBuffers"))?[0];
        }
        Ok(())
    }

    /// The silhouette of `img` (the background's size) with `person` where keypoints saw him, as
    /// [`crate::segment::segment`] makes it, back on the host, with its summary.
    pub fn segment(&mut self, img: &RgbImage, person: Option<&PersonArea>) -> crate::Result<(Bitmask, MaskSummary)> {
        if let Output::Device { .. } = self.output {
            return Err(crate::Error::Usage("this segmenter leaves its silhouettes on the device".into()));
        }
        if let Some(m) = crate::segment::from_mask(&self.cfg, person) {
            let summary = MaskSummary::of(&m);
            return Ok((m, summary));
        }
        let summary = self.run(img, person)?;
        let at = if self.output == Output::AllPlanes { plane::OUT as usize * self.params.plane_words as usize } else { 0 };
        let read: Vec<u32> = self.bufs.planes_rb.read(at + self.params.plane_words as usize);
        let (w, h) = (self.params.width, self.params.height);
        Ok((Bitmask { width: w, height: h, stride: self.params.stride, words: read[at..].to_vec() }, summary))
    }

    /// Segments `img` with `person` on the device, the silhouette where the output says, and
    /// returns its summary. Where the person's mask is taken as the silhouette
    /// ([`crate::segment::from_mask`]) the host makes it, as the twin does, and it is uploaded.
    pub fn run(&mut self, img: &RgbImage, person: Option<&PersonArea>) -> crate::Result<MaskSummary> {
        self.check_size(img)?;
        let gain = crate::segment::lighting_gain(&self.bg, img);
        self.run_lit(img, person, gain)
    }

    fn check_size(&self, img: &RgbImage) -> crate::Result<()> {
        let (w, h) = (self.params.width, self.params.height);
        if img.dimensions() != (w, h) {
            return Err(crate::Error::Usage(format!("a {}x{} picture for a {w}x{h} background", img.width(), img.height())));
        }
        Ok(())
    }

    /// [`DeviceSegmenter::run`] with the lighting's `gain` against the background found already
    /// (where the frame was read, ahead of the search).
    pub fn run_lit(&mut self, img: &RgbImage, person: Option<&PersonArea>, gain: f32) -> crate::Result<MaskSummary> {
        if !(gain.is_finite() && gain >= 0.0) {
            return Err(crate::Error::Usage(format!("a lighting gain of {gain}")));
        }
        self.check_size(img)?;
        let (w, h) = (self.params.width, self.params.height);
        if let Some(m) = crate::segment::from_mask(&self.cfg, person) {
            return self.upload(&m);
        }
        let mask = person.and_then(|p| p.mask.as_ref());
        let planes = [person.map(|p| &p.his), person.map(|p| &p.near), mask];
        if planes.iter().flatten().any(|m| (m.width, m.height) != (w, h)) {
            return Err(crate::Error::Usage(format!("a person's area of another size than the {w}x{h} background")));
        }
        let mut words = vec![0u32; 3 * self.params.plane_words as usize];
        for (chunk, m) in words.chunks_mut(self.params.plane_words as usize).zip(planes) {
            if let Some(m) = m {
                chunk.copy_from_slice(&m.words);
            }
        }
        self.params.gain = gain;
        self.params.has_person = person.is_some() as u32;
        // The holes of his area are looked for in its box, one pixel wider (`fill_holes`).
        (self.params.box_x0, self.params.box_y0, self.params.box_w, self.params.box_h) = match person.and_then(|p| p.his.bounding_box()) {
            Some((x0, y0, x1, y1)) => {
                let (x0, y0, x1, y1) = (x0.saturating_sub(1), y0.saturating_sub(1), (x1 + 1).min(w - 1), (y1 + 1).min(h - 1));
                (x0, y0, x1 - x0 + 1, y1 - y0 + 1)
            }
            None => (0, 0, 0, 0),
        };
        self.params.combine = match (self.cfg.person_mask, mask) {
            (MaskUse::Within, Some(_)) => abi::SEG_COMBINE_WITHIN,
            (MaskUse::Union, Some(_)) => abi::SEG_COMBINE_UNION,
            _ => abi::SEG_COMBINE_NONE,
        };
        let params = self.params;
        let [x, y] = groups(params.box_w * params.box_h);
        // No box: one workgroup, whose invocations all lie outside it.
        self.bufs.box_groups.write(&[x, y, 1]);
        self.bufs.device[seg_binding::PARAMS as usize].write(std::slice::from_ref(&params));
        self.bufs.device[seg_binding::RGB as usize].write(img.as_raw().as_slice());
        self.bufs.person_up.write(&words);
        // SAFETY: the command buffer is recorded and not pending (every submission is waited
        // for); the fence is the segmenter's own.
        unsafe { self.ctx.submit_and_wait(&[self.cb], self.fence) }?;
        let s: SegSummary = self.bufs.summary_rb.read::<SegSummary>(1)[0];
        let bbox = (s.any != 0).then(|| (w - 1 - s.x0_flipped, h - 1 - s.y0_flipped, s.x1, s.y1));
        Ok(MaskSummary { width: w, height: h, count: s.count as u64, bbox })
    }

    /// Puts `m`, a silhouette made on the host, where this segmenter's silhouettes go (for
    /// `Output::Device`; the others have nothing to put it in), and returns its summary.
    pub fn upload(&mut self, m: &Bitmask) -> crate::Result<MaskSummary> {
        let (w, h) = (self.params.width, self.params.height);
        if (m.width, m.height) != (w, h) {
            return Err(crate::Error::Usage(format!("a {}x{} silhouette for a {w}x{h} background", m.width, m.height)));
        }
        if let Output::Device { buffer, offset } = self.output {
            self.bufs.person_up.write(&m.words);
            let (src, size) = (self.bufs.person_up.raw, 4 * m.words.len() as u64);
            self.one_off(|d, cb| {
                // SAFETY: the upload holds a plane; `into_device`'s promise for the target.
                unsafe { d.cmd_copy_buffer(cb, src, buffer, &[vk::BufferCopy { src_offset: 0, dst_offset: offset, size }]) };
            })?;
        }
        Ok(MaskSummary::of(m))
    }

    /// Every plane as the last frame left it (`abi::plane`), for `Output::AllPlanes` only; the planes
    /// the morphology ended in are named by [`DeviceSegmenter::cleaned_plane`].
    pub fn planes(&self) -> Option<Vec<Bitmask>> {
        let (w, h, stride, n) = (self.params.width, self.params.height, self.params.stride, self.params.plane_words as usize);
        (self.output == Output::AllPlanes).then(|| {
            let words: Vec<u32> = self.bufs.planes_rb.read(plane::COUNT as usize * n);
            words.chunks(n).map(|c| Bitmask { width: w, height: h, stride, words: c.to_vec() }).collect()
        })
    }

    /// Device seconds of each of [`TIMED_PARTS`] in the last frame segmented.
    pub fn part_times(&self) -> GpuResult<Vec<f64>> {
        let mut ticks = [0u64; TIMED_PARTS.len() + 1];
        // SAFETY: every query was written by the last submission, which was waited for.
        unsafe {
            self.ctx.device.get_query_pool_results(self.queries, 0, &mut ticks, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
        }
        .map_err(vk_err("vkGetQueryPoolResults"))?;
        let period = self.ctx.timestamp_period() * 1e-9;
        Ok(ticks.windows(2).map(|t| t[1].saturating_sub(t[0]) as f64 * period).collect())
    }

    /// The background this segmenter was made for.
    pub fn background(&self) -> &Arc<BackgroundModel> {
        &self.bg
    }

    /// The plane holding the cleaned mask (after the morphology, before the holes are filled).
    pub fn cleaned_plane(&self) -> u32 {
        record::plan(&self.cfg).cleaned
    }

    fn upload_background(&mut self) -> GpuResult<()> {
        let mean: Vec<f32> = self.bg.mean.iter().flatten().copied().collect();
        for (b, data) in [(seg_binding::BG_MEAN, &mean[..]), (seg_binding::BG_SPREAD, &self.bg.spread[..])] {
            let mut staging = Buffer::new(&self.mem, "background staging", 4 * data.len() as u64, Place::Upload)?;
            staging.write(data);
            self.one_off(|d, cb| {
                let size = staging.size.min(self.bufs.device[b as usize].size);
                // SAFETY: both buffers hold `size` bytes.
                unsafe {
                    d.cmd_copy_buffer(
                        cb,
                        staging.raw,
                        self.bufs.device[b as usize].raw,
                        &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }],
                    )
                };
            })?;
        }
        Ok(())
    }

    /// Records a one-off command buffer with `f`, submits it and waits.
    fn one_off(&self, f: impl FnOnce(&ash::Device, vk::CommandBuffer)) -> GpuResult<()> {
        // SAFETY: the pool and the fence are the segmenter's own; `&mut self` methods submit one
        // at a time and wait, so the fence is unsignalled and nothing else records meanwhile.
        unsafe { super::compute::one_off(&self.ctx, self.cmd_pool, self.fence, |cb| f(&self.ctx.device, cb)) }
    }
}

impl Drop for DeviceSegmenter {
    fn drop(&mut self) {
        let d = &self.ctx.device;
        // SAFETY: every submission was waited for, so nothing on the device uses these handles;
        // null handles (a failed construction) are ignored by Vulkan. Buffers, pipelines and
        // memory drop after this body, in field order.
        unsafe {
            d.destroy_fence(self.fence, None);
            d.destroy_query_pool(self.queries, None);
            d.destroy_descriptor_pool(self.desc_pool, None);
            d.destroy_command_pool(self.cmd_pool, None);
        }
    }
}
