//! Every size one engine fixes at creation, in one place: buffer lengths, the raster band, and the
//! workgroup grid of each stage.

use super::super::abi::{self, WG_SIZE};
use super::super::error::GpuError;
use super::super::pipelines::Stage;
use crate::body::BodyModel;
use crate::camera::Camera;
use crate::pso::PsoConfig;
use ash::vk;

/// What the caller chooses of how the swarm is run (its size and steps are the `PsoConfig`'s:
/// `particles`, and `max_step_dofs` sizing the random-number state).
#[derive(Debug, Clone)]
pub struct EngineConfig {
    /// PSO iterations recorded per submission.
    pub batch: u32,
    /// Invocations per raster workgroup (a power of two, 32 to the device's limit).
    pub raster_wg: u32,
    /// raster projects its own vertices wherever they fit its shared memory (true, the
    /// default); false runs raster_project before it always (tests, and measuring the two ways).
    pub raster_projects: bool,
    /// At most this many shared-memory words per raster band (none: as many as shared memory
    /// holds; a smaller band leaves room for more workgroups at once, measured by `bench`).
    pub band_words: Option<u32>,
    /// raster queues the faces that can draw before filling, where the queue leaves a band of
    /// the least size beside it (the default: 1.11 times faster an iteration at 10 particles and
    /// 1.32 at 1,000 on an H100, BENCHMARKS.md; false fills every face, as `bench
    /// --no-front-queue` measures).
    pub front_queue: bool,
    /// Keep host copies of the cage, refined vertices, snapped vertices and model bitmasks after
    /// `evaluate` (tests, rendering; read with the `probes` feature).
    pub readback: bool,
}

impl EngineConfig {
    /// The raster workgroup size where the caller names none: `abi::RASTER_WG_GPU` on a GPU (or
    /// the largest power of two its limits allow, if smaller), `abi::RASTER_WG_SIZE` on a CPU device.
    pub fn default_raster_wg(device: &crate::vulkan::DeviceInfo) -> u32 {
        if device.is_cpu() {
            return abi::RASTER_WG_SIZE;
        }
        let l = &device.limits;
        let most = l.max_compute_work_group_invocations.min(l.max_compute_work_group_size[0]);
        // The largest power of two within the limit; every device allows 128.
        abi::RASTER_WG_GPU.min(1 << (31 - most.max(1).leading_zeros()))
    }
}

/// Buffer lengths (in elements) and dispatch grids of one engine.
#[derive(Debug, Clone, Copy)]
pub struct Dims {
    pub particles: u32,
    pub views: u32,
    pub cage: u32,
    pub refined: u32,
    pub faces: u32,
    /// Words of all views' bitmasks of one particle (the observed frame's size).
    pub mask_words: u32,
    /// Shared-memory words of one raster band (`abi::RASTER_BAND_WORDS_ID`).
    pub band_words: u32,
    /// Whether raster projects its own vertices into shared memory (where they fit beside a
    /// band of at least `abi::RASTER_BAND_WORDS` words, or of one row of the widest image); if
    /// not, raster_project runs before raster and raster reads `snapped`.
    pub raster_projects: bool,
    /// Whether raster queues its front faces first (`EngineConfig::front_queue`).
    pub front_queue: bool,
    pub max_step_dofs: u32,
    /// Entries of one step's row of the inertia table: one per iteration, plus the first.
    pub w_table: u32,
    pub stencil_offsets: u32,
    pub stencil_entries: u32,
}

impl Dims {
    /// The sizes for `model` seen by `cameras`, checked against the device's `limits`; also each
    /// camera's offset into the frame's bitmask words.
    pub fn new(
        model: &BodyModel,
        cameras: &[Camera],
        pso: &PsoConfig,
        cfg: &EngineConfig,
        limits: &vk::PhysicalDeviceLimits,
    ) -> crate::Result<(Dims, Vec<u32>)> {
        if cameras.is_empty() {
            return Err(crate::Error::Usage("the Vulkan engine needs at least one camera".into()));
        }
        if cameras.len() > abi::MAX_ENGINE_VIEWS as usize {
            return Err(crate::Error::Usage(format!(
                "{} cameras: the Vulkan engine takes at most {} (the CPU backend any number)",
                cameras.len(),
                abi::MAX_ENGINE_VIEWS
            )));
        }
        let max_groups = limits.max_compute_work_group_count;
        if pso.particles as u64 > max_groups[0].min(max_groups[1]) as u64 {
            return Err(GpuError::Unsupported(format!(
                "{} particles: this device dispatches at most {} workgroups along x and y",
                pso.particles,
                max_groups[0].min(max_groups[1])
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
        let wg = cfg.raster_wg;
        let wg_max = limits.max_compute_work_group_invocations.min(limits.max_compute_work_group_size[0]);
        if !wg.is_power_of_two() || wg < 32 || wg > wg_max {
            return Err(crate::Error::Usage(format!("raster workgroup of {wg}: needs a power of two from 32 to {wg_max}")));
        }
        if model.cage.local.len() > abi::MAX_CAGE_VERTICES as usize {
            return Err(GpuError::Unsupported(format!(
                "a cage of {} vertices: subdivide poses at most {}",
                model.cage.local.len(),
                abi::MAX_CAGE_VERTICES
            ))
            .into());
        }
        // The largest band the device's shared memory holds beside the vertices (where raster
        // projects them) or without them: fewer bands, fewer passes over the faces. A band holds
        // at least the default's words or one row of the widest image, whichever is more.
        let shared = limits.max_compute_shared_memory_size;
        let most = cfg.band_words.unwrap_or(abi::RASTER_BAND_WORDS_MAX).min(abi::RASTER_BAND_WORDS_MAX);
        let band_beside = |verts: u32, queue: u32| (shared.saturating_sub(abi::raster_shared_extra_bytes(verts, queue)) / 4).min(most);
        let refined = model.num_refined_vertices() as u32;
        let least = abi::RASTER_BAND_WORDS.min(most).max(max_wpr);
        // The queue where it leaves the least band (a device of little shared memory goes without).
        let front_queue = cfg.front_queue && band_beside(1, model.faces.len() as u32) >= least;
        let queue = queue_faces(front_queue, model.faces.len() as u32);
        let band_for = |verts: u32| band_beside(verts, queue);
        let raster_projects = cfg.raster_projects && band_for(refined) >= least;
        let band_words = band_for(shared_verts(raster_projects, refined));
        if band_words < max_wpr {
            return Err(GpuError::Unsupported(format!(
                "images {} pixels wide do not fit one raster band ({band_words} words{})",
                max_wpr * 32,
                if front_queue { ", beside the queue of faces" } else { "" }
            ))
            .into());
        }
        let dims = Dims {
            particles: pso.particles as u32,
            views: cameras.len() as u32,
            cage: model.cage.local.len() as u32,
            refined: model.num_refined_vertices() as u32,
            faces: model.faces.len() as u32,
            mask_words: words,
            band_words,
            raster_projects,
            front_queue,
            max_step_dofs: pso.max_step_dofs() as u32,
            w_table: pso.max_iterations + 1,
            stencil_offsets: model.stencil.offsets.len() as u32,
            stencil_entries: model.stencil.indices.len() as u32,
        };
        Ok((dims, offsets))
    }

    /// raster's specialization constant `abi::RASTER_VERTS_ID`: the vertices it holds in shared
    /// memory.
    pub fn raster_verts(&self) -> u32 {
        shared_verts(self.raster_projects, self.refined)
    }

    /// raster's specialization constant `abi::RASTER_QUEUE_ID`: the faces its queue holds.
    pub fn raster_queue(&self) -> u32 {
        queue_faces(self.front_queue, self.faces)
    }

    /// The workgroup grid of stage `s`.
    pub fn groups(&self, s: Stage) -> [u32; 3] {
        let per_dof = (self.particles * self.max_step_dofs).div_ceil(WG_SIZE);
        match s {
            Stage::SwarmInit | Stage::PositionUpdate => [per_dof, 1, 1],
            Stage::Subdivide => [self.particles, 1, 1],
            Stage::RasterProject | Stage::Raster => [self.views, self.particles, 1],
            Stage::Fitness => [self.particles, 1, 1],
            Stage::BestUpdate => [1, 1, 1],
        }
    }
}

/// The vertices raster holds in shared memory: the refined mesh where it projects them itself,
/// else one (an array of none cannot be declared).
fn shared_verts(raster_projects: bool, refined: u32) -> u32 {
    if raster_projects {
        refined
    } else {
        1
    }
}

/// The faces raster's queue holds: every face with the front queue, else one (as above).
fn queue_faces(front_queue: bool, faces: u32) -> u32 {
    if front_queue {
        faces
    } else {
        1
    }
}

/// Bytes of `n` elements of `T`.
pub fn bytes_of<T>(n: usize) -> u64 {
    (n * std::mem::size_of::<T>()) as u64
}
