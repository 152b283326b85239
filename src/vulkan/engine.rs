//! The engine: the buffers of one capture and swarm size, and the command buffers that run the
//! stages. Command buffers are recorded once, at creation: every size is fixed then and every
//! per-step value lives in a buffer, so a step costs one host write and a few submissions.
//!
//! - `init`: upload the step, `swarm_init`, evaluate the swarm, `best_update`.
//! - `iterate`: `batch` PSO iterations. The stop decision is made on the GPU; once the swarm has
//!   stopped, the later iterations' dispatches return at once. The host reads the 152-byte state
//!   after each submission, never inside one.
//! - `profile`: one iteration with a timestamp after every stage.
//! - `evaluate`: fitness (and counts) of given poses, for `score` and the parity tests.

use super::abi::{self, binding, CameraGpu, Params, State, Step, MAX_DOFS, MT_WORDS, WG_SIZE};
use super::context::Context;
use super::error::{vk_err, GpuError, GpuResult};
use super::memory::{Buffer, Memory, Place};
use super::pipelines::{Pipelines, Stage, ITERATION};
use crate::body::skeleton::{Param, DOFS, PARENT};
use crate::body::BodyModel;
use crate::camera::{Camera, NEAR};
use crate::cpu::fitness::{Counts, FitnessKind};
use crate::cpu::raster::GUARD_PX;
use crate::pso::PsoConfig;
use crate::silhouette::Bitmask;
use ash::vk;
use std::sync::Arc;

/// Sizes fixed at creation.
#[derive(Debug, Clone)]
pub struct EngineConfig {
    pub particles: usize,
    /// The most DOFs one step moves (sizes the random-number state).
    pub max_step_dofs: usize,
    /// PSO iterations recorded per submission.
    pub batch: u32,
    /// Invocations per raster workgroup (a power of two, 32 to the device's limit).
    pub raster_wg: u32,
    /// Keep host copies of the cage, refined vertices, snapped vertices and model bitmasks after
    /// `evaluate` (tests, rendering).
    pub readback: bool,
}

/// Buffer sizes and dispatch grids of one engine.
#[derive(Debug, Clone, Copy)]
pub struct Dims {
    pub particles: u32,
    pub views: u32,
    pub cage: u32,
    pub refined: u32,
    pub triangles: u32,
    pub mask_words: u32,
    pub band_words: u32,
    pub band_rows: u32,
    pub bands: u32,
    pub max_step_dofs: u32,
}

/// Host copies of the intermediate buffers (`EngineConfig::readback`).
pub struct Intermediates {
    pub cage: Vec<[f32; 4]>,
    pub refined: Vec<[f32; 4]>,
    pub snapped: Vec<[i32; 2]>,
    pub masks: Vec<u32>,
}

/// What `evaluate` returns: per pose its fitness and per-view counts.
pub struct Evaluated {
    pub fitness: Vec<f64>,
    pub counts: Vec<Vec<Counts>>,
}

struct Buffers {
    params: Buffer,
    step: Buffer,
    state: Buffer,
    w_table: Buffer,
    pos: Buffer,
    vel: Buffer,
    pbest: Buffer,
    fit: Buffer,
    pbest_fit: Buffer,
    rng: Buffer,
    cage_local: Buffer,
    cage_joint: Buffer,
    stencil_offsets: Buffer,
    stencil_entries: Buffer,
    triangles: Buffer,
    cameras: Buffer,
    observed: Buffer,
    cage: Buffer,
    refined: Buffer,
    snapped: Buffer,
    bbox: Buffer,
    counts: Buffer,
    masks: Buffer,
    // Host-visible: what the host writes before a submission and reads after it.
    step_up: Buffer,
    w_up: Buffer,
    state_host: Buffer,
    pose_up: Buffer,
    fit_rb: Buffer,
    counts_rb: Buffer,
    observed_up: Buffer,
    debug: Option<[Buffer; 4]>,
}

impl Buffers {
    fn by_binding(&self, b: u32) -> &Buffer {
        match b {
            binding::PARAMS => &self.params,
            binding::STEP => &self.step,
            binding::STATE => &self.state,
            binding::W_TABLE => &self.w_table,
            binding::POS => &self.pos,
            binding::VEL => &self.vel,
            binding::PBEST => &self.pbest,
            binding::FIT => &self.fit,
            binding::PBEST_FIT => &self.pbest_fit,
            binding::RNG => &self.rng,
            binding::CAGE_LOCAL => &self.cage_local,
            binding::CAGE_JOINT => &self.cage_joint,
            binding::STENCIL_OFFSETS => &self.stencil_offsets,
            binding::STENCIL_ENTRIES => &self.stencil_entries,
            binding::TRIANGLES => &self.triangles,
            binding::CAMERAS => &self.cameras,
            binding::OBSERVED => &self.observed,
            binding::CAGE => &self.cage,
            binding::REFINED => &self.refined,
            binding::SNAPPED => &self.snapped,
            binding::BBOX => &self.bbox,
            binding::COUNTS => &self.counts,
            binding::MASKS => &self.masks,
            _ => unreachable!("binding {b} is not in abi::BINDINGS"),
        }
    }
}

/// Stage timestamps of one profiled iteration, nanoseconds per stage in `ITERATION` order.
pub type StageNanos = [f64; ITERATION.len()];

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
}

fn bytes_of<T>(n: usize) -> u64 {
    (n * std::mem::size_of::<T>()) as u64
}

/// The skeleton, DOF table and sizes as the shaders read them.
fn params(model: &BodyModel, pso: &PsoConfig, d: &Dims, write_masks: bool) -> Params {
    let mut p: Params = bytemuck::Zeroable::zeroed();
    p.n_particles = d.particles;
    p.n_views = d.views;
    p.n_cage = d.cage;
    p.n_refined = d.refined;
    p.n_triangles = d.triangles;
    p.max_iterations = pso.max_iterations;
    p.fitness_kind = match pso.fitness {
        FitnessKind::Overlap => abi::FITNESS_OVERLAP,
        FitnessKind::Dice => abi::FITNESS_DICE,
        FitnessKind::Iou => abi::FITNESS_IOU,
    };
    p.mask_words = d.mask_words;
    p.write_masks = write_masks as u32;
    p.c1 = pso.c1;
    p.c2 = pso.c2;
    p.near = NEAR;
    p.guard_px = GUARD_PX;
    let sk = &model.skeleton;
    for (j, &parent) in PARENT.iter().enumerate() {
        p.joint_parent[j] = if parent == usize::MAX { 0 } else { parent as u32 };
        p.joint_offset[3 * j..3 * j + 3].copy_from_slice(&sk.offsets[j].to_array());
        p.joint_frame[9 * j..9 * j + 9].copy_from_slice(&sk.frames[j].to_cols_array());
    }
    for (i, dof) in DOFS.iter().enumerate() {
        p.dof_joint[i] = dof.joint as u32;
        p.dof_param[i] = match dof.param {
            Param::Translate(a) => abi::PARAM_TRANSLATE_X + a as u32,
            Param::Alpha => abi::PARAM_ALPHA,
            Param::Beta => abi::PARAM_ALPHA + 1,
            Param::Gamma => abi::PARAM_ALPHA + 2,
        };
        p.dof_lo[i] = dof.lo;
        p.dof_hi[i] = dof.hi;
    }
    p
}

fn camera_gpu(c: &Camera, mask_offset: u32) -> CameraGpu {
    let pr = c.projector();
    let r = pr.rot.to_cols_array();
    CameraGpu {
        rot0: r[0],
        rot1: r[1],
        rot2: r[2],
        rot3: r[3],
        rot4: r[4],
        rot5: r[5],
        rot6: r[6],
        rot7: r[7],
        rot8: r[8],
        tx: pr.trans.x,
        ty: pr.trans.y,
        tz: pr.trans.z,
        fx: pr.f.x,
        fy: pr.f.y,
        cx: pr.c.x,
        cy: pr.c.y,
        skew: pr.skew,
        d0: pr.dist[0],
        d1: pr.dist[1],
        d2: pr.dist[2],
        d3: pr.dist[3],
        d4: pr.dist[4],
        fisheye: pr.fisheye as u32,
        width: c.width,
        height: c.height,
        words_per_row: c.width.div_ceil(32),
        mask_offset,
        z: 0,
    }
}

/// Memory barrier helper: every use below says why it is there.
fn barrier(
    ctx: &Context,
    cb: vk::CommandBuffer,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let mb = [vk::MemoryBarrier::default().src_access_mask(src.1).dst_access_mask(dst.1)];
    // SAFETY: `cb` is in the recording state.
    unsafe { ctx.device.cmd_pipeline_barrier(cb, src.0, dst.0, vk::DependencyFlags::empty(), &mb, &[], &[]) };
}

const COMPUTE_W: (vk::PipelineStageFlags, vk::AccessFlags) = (vk::PipelineStageFlags::COMPUTE_SHADER, vk::AccessFlags::SHADER_WRITE);
const COMPUTE_RW: (vk::PipelineStageFlags, vk::AccessFlags) = (
    vk::PipelineStageFlags::COMPUTE_SHADER,
    vk::AccessFlags::from_raw(vk::AccessFlags::SHADER_READ.as_raw() | vk::AccessFlags::SHADER_WRITE.as_raw()),
);
const TRANSFER_W: (vk::PipelineStageFlags, vk::AccessFlags) = (vk::PipelineStageFlags::TRANSFER, vk::AccessFlags::TRANSFER_WRITE);
const TRANSFER_RW: (vk::PipelineStageFlags, vk::AccessFlags) = (
    vk::PipelineStageFlags::TRANSFER,
    vk::AccessFlags::from_raw(vk::AccessFlags::TRANSFER_READ.as_raw() | vk::AccessFlags::TRANSFER_WRITE.as_raw()),
);
const HOST_R: (vk::PipelineStageFlags, vk::AccessFlags) = (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ);
const ANY: (vk::PipelineStageFlags, vk::AccessFlags) = (
    vk::PipelineStageFlags::from_raw(vk::PipelineStageFlags::COMPUTE_SHADER.as_raw() | vk::PipelineStageFlags::TRANSFER.as_raw()),
    vk::AccessFlags::from_raw(
        vk::AccessFlags::SHADER_READ.as_raw()
            | vk::AccessFlags::SHADER_WRITE.as_raw()
            | vk::AccessFlags::TRANSFER_READ.as_raw()
            | vk::AccessFlags::TRANSFER_WRITE.as_raw(),
    ),
);

impl Engine {
    /// Allocates everything for `cameras` (sizes, calibration) and `model`, uploads the model, and
    /// records the command buffers. Fails with a clear message when a device limit is too small.
    pub fn new(ctx: Arc<Context>, model: &BodyModel, cameras: &[Camera], pso: PsoConfig, cfg: EngineConfig) -> crate::Result<Engine> {
        if cameras.is_empty() {
            return Err(crate::Error::Usage("the Vulkan engine needs at least one camera".into()));
        }
        let limits = ctx.info.limits;
        let max_groups = limits.max_compute_work_group_count;
        if cfg.particles as u64 > max_groups[2].min(max_groups[1]) as u64 {
            return Err(GpuError::Unsupported(format!(
                "{} particles: this device dispatches at most {} workgroups along y and z",
                cfg.particles,
                max_groups[1].min(max_groups[2])
            ))
            .into());
        }
        let mut offsets = Vec::with_capacity(cameras.len());
        let mut words = 0u32;
        for c in cameras {
            offsets.push(words);
            words += c.width.div_ceil(32) * c.height;
        }
        let max_wpr = cameras.iter().map(|c| c.width.div_ceil(32)).max().expect("non-empty");
        let max_h = cameras.iter().map(|c| c.height).max().expect("non-empty");
        // The largest band the device's shared memory holds: fewer bands, fewer passes over the
        // triangles.
        let wg = cfg.raster_wg;
        let wg_max = limits.max_compute_work_group_invocations.min(limits.max_compute_work_group_size[0]);
        if !wg.is_power_of_two() || wg < 32 || wg > wg_max {
            return Err(crate::Error::Usage(format!("raster workgroup of {wg}: needs a power of two from 32 to {wg_max}")));
        }
        let band_words = ((limits.max_compute_shared_memory_size.saturating_sub(abi::raster_shared_extra_bytes(wg))) / 4)
            .min(abi::RASTER_BAND_WORDS_MAX)
            .max(abi::RASTER_BAND_WORDS.min(limits.max_compute_shared_memory_size / 4));
        // A band holds at least this many rows (of a box as wide as the widest image), so this many
        // bands cover any silhouette's box.
        let band_rows = (band_words / max_wpr).min(max_h);
        if band_rows == 0 {
            return Err(GpuError::Unsupported(format!(
                "images {} pixels wide do not fit one raster band ({band_words} words)",
                max_wpr * 32
            ))
            .into());
        }
        let dims = Dims {
            particles: cfg.particles as u32,
            views: cameras.len() as u32,
            cage: model.cage.local.len() as u32,
            refined: model.num_refined_vertices() as u32,
            triangles: model.triangles.len() as u32,
            mask_words: words,
            band_words,
            band_rows,
            bands: max_h.div_ceil(band_rows),
            max_step_dofs: cfg.max_step_dofs as u32,
        };
        let (p, v) = (cfg.particles, cameras.len());
        let (nr, nc) = (dims.refined as usize, dims.cage as usize);
        let mem = Memory::new(ctx.clone())?;
        let dev = |name, size| Buffer::new(&mem, name, size, Place::Device);
        let up = |name, size| Buffer::new(&mem, name, size, Place::Upload);
        let rb = |name, size| Buffer::new(&mem, name, size, Place::Readback);
        let debug = if cfg.readback {
            Some([
                rb("cage readback", bytes_of::<[f32; 4]>(p * nc))?,
                rb("refined readback", bytes_of::<[f32; 4]>(p * nr))?,
                rb("snapped readback", bytes_of::<[i32; 2]>(p * v * nr))?,
                rb("masks readback", bytes_of::<u32>(p * words as usize))?,
            ])
        } else {
            None
        };
        let bufs = Buffers {
            params: dev("params", bytes_of::<Params>(1))?,
            step: dev("step", bytes_of::<Step>(1))?,
            state: dev("state", bytes_of::<State>(1))?,
            w_table: dev("w_table", bytes_of::<f32>(pso.max_iterations as usize + 1))?,
            pos: dev("pos", bytes_of::<f32>(p * MAX_DOFS))?,
            vel: dev("vel", bytes_of::<f32>(p * MAX_DOFS))?,
            pbest: dev("pbest", bytes_of::<f32>(p * MAX_DOFS))?,
            fit: dev("fit", bytes_of::<f64>(p))?,
            pbest_fit: dev("pbest_fit", bytes_of::<f64>(p))?,
            rng: dev("rng", bytes_of::<u32>(p * cfg.max_step_dofs * MT_WORDS as usize))?,
            cage_local: dev("cage_local", bytes_of::<[f32; 4]>(nc))?,
            cage_joint: dev("cage_joint", bytes_of::<u32>(nc))?,
            stencil_offsets: dev("stencil_offsets", bytes_of::<u32>(model.stencil.offsets.len()))?,
            stencil_entries: dev("stencil_entries", bytes_of::<[u32; 2]>(model.stencil.indices.len()))?,
            triangles: dev("triangles", bytes_of::<u32>(3 * model.triangles.len()))?,
            cameras: dev("cameras", bytes_of::<CameraGpu>(v))?,
            observed: dev("observed", bytes_of::<u32>(words as usize))?,
            cage: dev("cage", bytes_of::<[f32; 4]>(p * nc))?,
            refined: dev("refined", bytes_of::<[f32; 4]>(p * nr))?,
            snapped: dev("snapped", bytes_of::<[i32; 2]>(p * v * nr))?,
            bbox: dev("bbox", bytes_of::<[i32; 4]>(p * v))?,
            counts: dev("counts", bytes_of::<[u32; 2]>(p * v))?,
            masks: dev("masks", if cfg.readback { bytes_of::<u32>(p * words as usize) } else { 4 })?,
            step_up: up("step upload", bytes_of::<Step>(1))?,
            w_up: up("w_table upload", bytes_of::<f32>(pso.max_iterations as usize + 1))?,
            state_host: rb("state readback", bytes_of::<State>(1))?,
            pose_up: up("pose upload", bytes_of::<f32>(p * MAX_DOFS))?,
            fit_rb: rb("fitness readback", bytes_of::<f64>(p))?,
            counts_rb: rb("counts readback", bytes_of::<[u32; 2]>(p * v))?,
            observed_up: up("observed upload", bytes_of::<u32>(words as usize))?,
            debug,
        };
        let pipes = Pipelines::new(ctx.clone(), band_words, wg)?;
        let cams: Vec<CameraGpu> = cameras.iter().zip(&offsets).map(|(c, &o)| camera_gpu(c, o)).collect();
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
        };
        e.create_handles()?;
        e.upload_model(model, &params(model, &pso, &dims, e.cfg.readback))?;
        e.record_all()?;
        Ok(e)
    }

    fn create_handles(&mut self) -> GpuResult<()> {
        let d = &self.ctx.device;
        let n = abi::BINDINGS.len() as u32;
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
            let sizes = [vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: n }];
            self.desc_pool = d
                .create_descriptor_pool(&vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes), None)
                .map_err(vk_err("vkCreateDescriptorPool"))?;
            let layouts = [self.pipes.set_layout];
            self.set = d
                .allocate_descriptor_sets(&vk::DescriptorSetAllocateInfo::default().descriptor_pool(self.desc_pool).set_layouts(&layouts))
                .map_err(vk_err("vkAllocateDescriptorSets"))?[0];
            let infos: Vec<[vk::DescriptorBufferInfo; 1]> = abi::BINDINGS
                .iter()
                .map(|b| [vk::DescriptorBufferInfo { buffer: self.bufs.by_binding(b.binding).raw, offset: 0, range: vk::WHOLE_SIZE }])
                .collect();
            let writes: Vec<_> = abi::BINDINGS
                .iter()
                .zip(&infos)
                .map(|(b, info)| {
                    vk::WriteDescriptorSet::default()
                        .dst_set(self.set)
                        .dst_binding(b.binding)
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .buffer_info(info)
                })
                .collect();
            d.update_descriptor_sets(&writes, &[]);
            self.fence = d.create_fence(&vk::FenceCreateInfo::default(), None).map_err(vk_err("vkCreateFence"))?;
            self.queries = d
                .create_query_pool(
                    &vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(ITERATION.len() as u32 + 1),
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

    /// Records a one-off command buffer with `f`, submits it and waits.
    fn one_off(&self, f: impl FnOnce(vk::CommandBuffer)) -> GpuResult<()> {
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

    fn submit(&self, cbs: &[vk::CommandBuffer]) -> GpuResult<()> {
        let d = &self.ctx.device;
        let submit = [vk::SubmitInfo::default().command_buffers(cbs)];
        // SAFETY: the command buffers are fully recorded; the fence is unsignalled (reset below
        // after every wait) and no other submission uses it.
        unsafe {
            d.queue_submit(self.ctx.queue, &submit, self.fence).map_err(vk_err("vkQueueSubmit"))?;
            let waited = d.wait_for_fences(&[self.fence], true, u64::MAX).map_err(vk_err("vkWaitForFences"));
            d.reset_fences(&[self.fence]).map_err(vk_err("vkResetFences"))?;
            waited
        }
    }

    /// Copies `data` into a device buffer through a staging buffer.
    fn upload<T: bytemuck::Pod>(&self, dst: &Buffer, data: &[T]) -> GpuResult<()> {
        let mut staging = Buffer::new(&self.mem, "staging", bytes_of::<T>(data.len()), Place::Upload)?;
        staging.write(data);
        let size = bytes_of::<T>(data.len()).max(4);
        self.one_off(|cb| {
            // SAFETY: both buffers are at least `size` bytes.
            unsafe { self.ctx.device.cmd_copy_buffer(cb, staging.raw, dst.raw, &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }]) };
        })
    }

    fn upload_model(&mut self, model: &BodyModel, params: &Params) -> GpuResult<()> {
        let b = &self.bufs;
        self.upload(&b.params, std::slice::from_ref(params))?;
        let local: Vec<[f32; 4]> = model.cage.local.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
        self.upload(&b.cage_local, &local)?;
        self.upload(&b.cage_joint, &model.cage.joint)?;
        self.upload(&b.stencil_offsets, &model.stencil.offsets)?;
        let entries: Vec<[u32; 2]> = model.stencil.indices.iter().zip(&model.stencil.weights).map(|(&i, w)| [i, w.to_bits()]).collect();
        self.upload(&b.stencil_entries, &entries)?;
        let tris: Vec<u32> = model.triangles.iter().flatten().copied().collect();
        self.upload(&b.triangles, &tris)?;
        self.upload(&b.cameras, &self.cameras)?;
        // Counts start at zero; fitness zeroes them after every use.
        self.one_off(|cb| {
            // SAFETY: whole-buffer fill of a transfer-destination buffer.
            unsafe { self.ctx.device.cmd_fill_buffer(cb, self.bufs.counts.raw, 0, vk::WHOLE_SIZE, 0) };
        })
    }

    /// Makes `observed` (one bitmask per camera, the calibration's sizes) the frame to fit.
    pub fn load_frame(&mut self, observed: &[Bitmask]) -> crate::Result<()> {
        if observed.len() != self.cameras.len() {
            return Err(crate::Error::Usage(format!("{} silhouettes for {} cameras", observed.len(), self.cameras.len())));
        }
        let mut words = Vec::with_capacity(self.dims.mask_words as usize);
        for (i, (m, c)) in observed.iter().zip(&mut self.cameras).enumerate() {
            if (m.width, m.height) != (c.width, c.height) || m.stride != c.words_per_row {
                return Err(crate::Error::Usage(format!(
                    "silhouette {i} is {}x{}, its camera {}x{}",
                    m.width, m.height, c.width, c.height
                )));
            }
            c.z = m.count() as u32;
            words.extend_from_slice(&m.words);
        }
        self.bufs.observed_up.write(&words);
        let size = bytes_of::<u32>(words.len());
        let (src, dst) = (self.bufs.observed_up.raw, self.bufs.observed.raw);
        self.one_off(|cb| {
            // SAFETY: both buffers hold the frame's words.
            unsafe { self.ctx.device.cmd_copy_buffer(cb, src, dst, &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }]) };
        })?;
        self.upload(&self.bufs.cameras, &self.cameras)?;
        Ok(())
    }

    fn groups(&self, s: Stage) -> [u32; 3] {
        let d = &self.dims;
        let per_dof = (d.particles * d.max_step_dofs).div_ceil(WG_SIZE);
        match s {
            Stage::SwarmInit | Stage::PositionUpdate => [per_dof, 1, 1],
            Stage::PoseToCage => [d.particles, 1, 1],
            Stage::Subdivide => [d.refined.div_ceil(WG_SIZE), d.particles, 1],
            Stage::RasterProject => [d.views, d.particles, 1],
            Stage::Raster => [d.bands, d.views, d.particles],
            Stage::Fitness => [d.particles.div_ceil(WG_SIZE), 1, 1],
            Stage::BestUpdate => [1, 1, 1],
        }
    }

    fn dispatch(&self, cb: vk::CommandBuffer, s: Stage) {
        let [x, y, z] = self.groups(s);
        // SAFETY: `cb` is recording; the pipeline and set share the layout.
        unsafe {
            self.ctx.device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.get(s));
            self.ctx.device.cmd_dispatch(cb, x, y, z);
        }
    }

    fn copy(&self, cb: vk::CommandBuffer, src: &Buffer, dst: &Buffer, size: u64) {
        // SAFETY: `cb` is recording; both buffers are at least `size` bytes.
        unsafe { self.ctx.device.cmd_copy_buffer(cb, src.raw, dst.raw, &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }]) };
    }

    /// Records `stages` with a barrier after each; with `timestamps`, one after each stage too.
    fn record_stages(&self, cb: vk::CommandBuffer, stages: &[Stage], timestamps: bool) {
        for (i, &s) in stages.iter().enumerate() {
            self.dispatch(cb, s);
            // Each stage reads what the previous one wrote (and position_update the bests that
            // best_update wrote in the previous iteration).
            barrier(&self.ctx, cb, COMPUTE_W, COMPUTE_RW);
            if timestamps {
                // SAFETY: query i + 1 was reset at the start of this command buffer.
                unsafe { self.ctx.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::COMPUTE_SHADER, self.queries, i as u32 + 1) };
            }
        }
    }

    fn begin(&self, cb: vk::CommandBuffer) -> GpuResult<()> {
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

    fn end(&self, cb: vk::CommandBuffer) -> GpuResult<()> {
        // SAFETY: recording.
        unsafe { self.ctx.device.end_command_buffer(cb) }.map_err(vk_err("vkEndCommandBuffer"))
    }

    /// Copies the state to the host at the end of a command buffer.
    fn record_state_readback(&self, cb: vk::CommandBuffer) {
        // best_update's writes to the state are done before the copy reads them.
        barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
        self.copy(cb, &self.bufs.state, &self.bufs.state_host, bytes_of::<State>(1));
        // The copy is done before the host reads the mapped state.
        barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
    }

    fn record_all(&self) -> GpuResult<()> {
        let b = &self.bufs;
        let eval = &ITERATION[1..];

        let cb = self.init_cb;
        self.begin(cb)?;
        self.copy(cb, &b.step_up, &b.step, bytes_of::<Step>(1));
        self.copy(cb, &b.w_up, &b.w_table, b.w_up.size);
        // swarm_init and every later stage read the step and the inertia table just copied.
        barrier(&self.ctx, cb, TRANSFER_W, COMPUTE_RW);
        self.record_stages(cb, &[Stage::SwarmInit], false);
        self.record_stages(cb, eval, false);
        self.record_state_readback(cb);
        self.end(cb)?;

        let cb = self.iter_cb;
        self.begin(cb)?;
        for _ in 0..self.cfg.batch {
            self.record_stages(cb, &ITERATION, false);
        }
        self.record_state_readback(cb);
        self.end(cb)?;

        let cb = self.profile_cb;
        self.begin(cb)?;
        // SAFETY: recording, outside any render pass.
        unsafe {
            self.ctx.device.cmd_reset_query_pool(cb, self.queries, 0, ITERATION.len() as u32 + 1);
            self.ctx.device.cmd_write_timestamp(cb, vk::PipelineStageFlags::COMPUTE_SHADER, self.queries, 0);
        }
        self.record_stages(cb, &ITERATION, true);
        self.record_state_readback(cb);
        self.end(cb)?;

        let cb = self.eval_cb;
        self.begin(cb)?;
        self.copy(cb, &b.step_up, &b.step, bytes_of::<Step>(1));
        self.copy(cb, &b.pose_up, &b.pos, b.pose_up.size);
        self.copy(cb, &b.state_host, &b.state, bytes_of::<State>(1));
        if b.debug.is_some() {
            // SAFETY: whole-buffer fill.
            unsafe { self.ctx.device.cmd_fill_buffer(cb, b.masks.raw, 0, vk::WHOLE_SIZE, 0) };
        }
        // The stages read the poses, the step and the (running) state just copied, and raster
        // writes bitmasks over the cleared buffer.
        barrier(&self.ctx, cb, TRANSFER_W, COMPUTE_RW);
        self.record_stages(cb, &[Stage::PoseToCage, Stage::Subdivide, Stage::RasterProject, Stage::Raster], false);
        // raster's counts are done before they are copied out...
        barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
        self.copy(cb, &b.counts, &b.counts_rb, b.counts_rb.size);
        // ...and copied before fitness reads and zeroes them.
        barrier(&self.ctx, cb, (vk::PipelineStageFlags::TRANSFER, vk::AccessFlags::TRANSFER_READ), COMPUTE_RW);
        self.record_stages(cb, &[Stage::Fitness], false);
        // fitness has written the fitnesses before they are copied out.
        barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
        self.copy(cb, &b.fit, &b.fit_rb, b.fit_rb.size);
        if let Some([cage, refined, snapped, masks]) = &b.debug {
            self.copy(cb, &b.cage, cage, cage.size);
            self.copy(cb, &b.refined, refined, refined.size);
            self.copy(cb, &b.snapped, snapped, snapped.size);
            self.copy(cb, &b.masks, masks, masks.size);
        }
        // The copies are done before the host reads them.
        barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
        self.end(cb)
    }

    /// Writes the step's parameters for the next `init` submission.
    pub fn set_step(&mut self, step: &Step, w_table: &[f32]) {
        self.bufs.step_up.write(std::slice::from_ref(step));
        self.bufs.w_up.write(w_table);
    }

    /// `init`: seeds and scatters the swarm, evaluates it once; then `iterate` until it stops.
    pub fn run_step(&mut self) -> GpuResult<State> {
        self.submit(&[self.init_cb, self.iter_cb])?;
        let mut state = self.state();
        while state.stopped == 0 {
            self.submit(&[self.iter_cb])?;
            state = self.state();
        }
        Ok(state)
    }

    /// Submits `init` only (a fresh, evaluated swarm), for profiling.
    pub fn init_only(&mut self) -> GpuResult<State> {
        self.submit(&[self.init_cb])?;
        Ok(self.state())
    }

    /// One profiled iteration: per-stage device nanoseconds, and the state after it.
    pub fn profile_iteration(&mut self) -> GpuResult<(StageNanos, State)> {
        self.submit(&[self.profile_cb])?;
        let mut ticks = [0u64; ITERATION.len() + 1];
        // SAFETY: all queries were written by the finished submission.
        unsafe {
            self.ctx.device.get_query_pool_results(self.queries, 0, &mut ticks, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
        }
        .map_err(vk_err("vkGetQueryPoolResults"))?;
        let period = self.ctx.timestamp_period();
        let mut out = [0.0; ITERATION.len()];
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
        for (i, d) in step.dof_index.iter_mut().enumerate() {
            *d = i as u32;
        }
        step.estimate = poses[0];
        // Unused particles repeat the first pose.
        let flat: Vec<f32> = (0..p).flat_map(|i| *poses.get(i).unwrap_or(&poses[0])).collect();
        let mut state: State = bytemuck::Zeroable::zeroed();
        state.stopped = 0;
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

    /// Positions, velocities and personal bests of the swarm (tests): `particles * dofs` each,
    /// particle-major, for a step of `dofs` DOFs.
    pub fn read_swarm(&self, dofs: usize) -> GpuResult<[Vec<f32>; 3]> {
        let n = self.dims.particles as usize * dofs;
        let size = bytes_of::<f32>(n);
        let rbs = [
            Buffer::new(&self.mem, "pos readback", size, Place::Readback)?,
            Buffer::new(&self.mem, "vel readback", size, Place::Readback)?,
            Buffer::new(&self.mem, "pbest readback", size, Place::Readback)?,
        ];
        self.one_off(|cb| {
            for (src, dst) in [&self.bufs.pos, &self.bufs.vel, &self.bufs.pbest].into_iter().zip(&rbs) {
                self.copy(cb, src, dst, size);
            }
            // The copies are done before the host reads them.
            barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
        })?;
        Ok(rbs.map(|b| b.read(n)))
    }

    /// The random-number state (tests): `rng[i * G + g]` is word `i` of generator `g` of `G`,
    /// `rng[624 * G + g]` its index.
    pub fn read_rng(&self) -> GpuResult<Vec<u32>> {
        let rb = Buffer::new(&self.mem, "rng readback", self.bufs.rng.size, Place::Readback)?;
        self.one_off(|cb| {
            self.copy(cb, &self.bufs.rng, &rb, rb.size);
            // The copy is done before the host reads it.
            barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
        })?;
        Ok(rb.read((rb.size / 4) as usize))
    }

    /// The intermediate buffers of the last `evaluate` (`EngineConfig::readback` only).
    pub fn intermediates(&self) -> Option<Intermediates> {
        let [cage, refined, snapped, masks] = self.bufs.debug.as_ref()?;
        let (p, v) = (self.dims.particles as usize, self.dims.views as usize);
        Some(Intermediates {
            cage: cage.read(p * self.dims.cage as usize),
            refined: refined.read(p * self.dims.refined as usize),
            snapped: snapped.read(p * v * self.dims.refined as usize),
            masks: masks.read(p * self.dims.mask_words as usize),
        })
    }

    /// Runs the raster stage alone on given snapped vertices (particle-major, then view, then
    /// vertex): the parity test's way to feed GPU and CPU the same projected triangles. Returns
    /// per (particle, view) counts and, with `readback`, the bitmasks.
    pub fn raster_snapped(&mut self, snapped: &[[i32; 2]]) -> crate::Result<(Vec<Counts>, Option<Vec<u32>>)> {
        let (p, v, nr) = (self.dims.particles as usize, self.dims.views as usize, self.dims.refined as usize);
        if snapped.len() != p * v * nr {
            return Err(crate::Error::Usage(format!("raster_snapped needs {} vertices, got {}", p * v * nr, snapped.len())));
        }
        // The box raster_project would have computed.
        let boxes: Vec<[i32; 4]> = snapped
            .chunks(nr)
            .map(|vs| {
                vs.iter().filter(|s| s[0] != abi::UNPROJECTED).fold([i32::MAX, i32::MAX, -i32::MAX, -i32::MAX], |b, s| {
                    [b[0].min(s[0]), b[1].min(s[1]), b[2].max(s[0]), b[3].max(s[1])]
                })
            })
            .collect();
        self.upload(&self.bufs.snapped, snapped)?;
        self.upload(&self.bufs.bbox, &boxes)?;
        let mut state: State = bytemuck::Zeroable::zeroed();
        state.stopped = 0;
        self.upload(&self.bufs.state, std::slice::from_ref(&state))?;
        let b = &self.bufs;
        let readback = b.debug.is_some();
        self.one_off(|cb| {
            // SAFETY: recording; whole-buffer fill.
            unsafe {
                self.ctx.device.cmd_bind_descriptor_sets(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.layout, 0, &[self.set], &[]);
                if readback {
                    self.ctx.device.cmd_fill_buffer(cb, b.masks.raw, 0, vk::WHOLE_SIZE, 0);
                }
            }
            // raster adds into counts and writes bitmasks over the cleared buffer.
            barrier(&self.ctx, cb, TRANSFER_W, COMPUTE_RW);
            self.dispatch(cb, Stage::Raster);
            // raster is done before its results are copied out.
            barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
            self.copy(cb, &b.counts, &b.counts_rb, b.counts_rb.size);
            if let Some([.., masks]) = &b.debug {
                self.copy(cb, &b.masks, masks, masks.size);
            }
            // The copy has read the counts before they are zeroed for the next user.
            barrier(&self.ctx, cb, TRANSFER_RW, TRANSFER_RW);
            // SAFETY: whole-buffer fill.
            unsafe { self.ctx.device.cmd_fill_buffer(cb, b.counts.raw, 0, vk::WHOLE_SIZE, 0) };
            // The copies are done before the host reads them.
            barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
        })?;
        let counts: Vec<[u32; 2]> = b.counts_rb.read(p * v);
        let masks = b.debug.as_ref().map(|[.., m]| m.read(p * self.dims.mask_words as usize));
        Ok((counts.iter().map(|c| Counts { and: c[0], model: c[1] }).collect(), masks))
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
