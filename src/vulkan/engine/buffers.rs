//! The engine's buffers. The device buffers form a table indexed by binding number: each is named
//! once (`abi::BINDINGS`, which the shaders' declarations are generated from) and sized once
//! (`device_bytes`). The host-visible buffers are what the host writes before a submission and
//! reads after it.

use super::super::abi::{
    binding, CameraGpu, KeypointGpu, Params, State, Step, BINDINGS, MAX_DOFS, MAX_FRAME_STEPS, MAX_VIEW_KEYPOINTS, MT_WORDS,
};
use super::super::error::GpuResult;
use super::super::memory::{Buffer, Memory, Place};
use super::sizing::{bytes_of, Dims};
use std::sync::Arc;

pub struct Buffers {
    /// `device[b]` is the buffer of binding `b`.
    device: Vec<Buffer>,
    pub step_up: Buffer,
    pub w_up: Buffer,
    pub state_host: Buffer,
    pub pose_up: Buffer,
    pub fit_rb: Buffer,
    pub counts_rb: Buffer,
    pub observed_up: Buffer,
    /// Host copies of cage, refined, snapped and masks (`EngineConfig::readback`).
    pub debug: Option<[Buffer; 4]>,
}

/// Bytes of the device buffer of binding `b`.
fn device_bytes(b: u32, d: &Dims, readback: bool) -> u64 {
    let (p, v) = (d.particles as usize, d.views as usize);
    let (nr, nc) = (d.refined as usize, d.cage as usize);
    match b {
        binding::PARAMS => bytes_of::<Params>(1),
        binding::STEPS => bytes_of::<Step>(MAX_FRAME_STEPS),
        binding::STATE => bytes_of::<State>(1),
        binding::W_TABLES => bytes_of::<f32>(MAX_FRAME_STEPS * d.w_table as usize),
        binding::POS | binding::VEL | binding::PBEST => bytes_of::<f32>(p * MAX_DOFS),
        binding::FIT | binding::PBEST_FIT => bytes_of::<f64>(p),
        binding::RNG => bytes_of::<u32>(p * d.max_step_dofs as usize * MT_WORDS as usize),
        binding::CAGE_LOCAL => bytes_of::<[f32; 4]>(nc),
        binding::CAGE_JOINT => bytes_of::<u32>(nc),
        binding::STENCIL_OFFSETS => bytes_of::<u32>(d.stencil_offsets as usize),
        binding::STENCIL_ENTRIES => bytes_of::<[u32; 2]>(d.stencil_entries as usize),
        binding::FACES => bytes_of::<[u32; 4]>(d.faces as usize),
        binding::CAMERAS => bytes_of::<CameraGpu>(v),
        binding::OBSERVED => bytes_of::<u32>(d.mask_words as usize),
        binding::CAGE => bytes_of::<[f32; 4]>(p * nc),
        binding::REFINED => bytes_of::<[f32; 4]>(p * nr),
        binding::SNAPPED => bytes_of::<[i32; 2]>(p * v * nr),
        binding::COUNTS => bytes_of::<[u32; 2]>(p * v),
        // Only tests and rendering read the model bitmasks; otherwise raster never writes them.
        binding::MASKS if readback => bytes_of::<u32>(p * d.mask_words as usize),
        binding::MASKS => 4,
        binding::KEYPOINTS => bytes_of::<KeypointGpu>(v * MAX_VIEW_KEYPOINTS),
        binding::KP_TERMS => bytes_of::<f32>(p * v),
        _ => unreachable!("binding {b} is not in abi::BINDINGS"),
    }
}

impl Buffers {
    pub fn new(mem: &Arc<Memory>, d: &Dims, readback: bool) -> GpuResult<Buffers> {
        let (p, v) = (d.particles as usize, d.views as usize);
        let (nr, nc) = (d.refined as usize, d.cage as usize);
        let device = BINDINGS
            .iter()
            .enumerate()
            .map(|(i, b)| {
                // The table is indexed by binding number.
                assert_eq!(b.binding as usize, i, "abi::BINDINGS is in binding order");
                Buffer::new(mem, b.name, device_bytes(b.binding, d, readback), Place::Device)
            })
            .collect::<GpuResult<Vec<_>>>()?;
        let up = |name, size| Buffer::new(mem, name, size, Place::Upload);
        let rb = |name, size| Buffer::new(mem, name, size, Place::Readback);
        let debug = if readback {
            Some([
                rb("cage readback", bytes_of::<[f32; 4]>(p * nc))?,
                rb("refined readback", bytes_of::<[f32; 4]>(p * nr))?,
                rb("snapped readback", bytes_of::<[i32; 2]>(p * v * nr))?,
                rb("masks readback", bytes_of::<u32>(p * d.mask_words as usize))?,
            ])
        } else {
            None
        };
        Ok(Buffers {
            step_up: up("steps upload", device_bytes(binding::STEPS, d, readback))?,
            w_up: up("w_tables upload", device_bytes(binding::W_TABLES, d, readback))?,
            state_host: rb("state readback", device_bytes(binding::STATE, d, readback))?,
            pose_up: up("pose upload", device_bytes(binding::POS, d, readback))?,
            fit_rb: rb("fitness readback", device_bytes(binding::FIT, d, readback))?,
            counts_rb: rb("counts readback", device_bytes(binding::COUNTS, d, readback))?,
            observed_up: up("observed upload", device_bytes(binding::OBSERVED, d, readback))?,
            debug,
            device,
        })
    }

    /// The device buffer of binding `b` (an `abi::binding` constant).
    pub fn get(&self, b: u32) -> &Buffer {
        &self.device[b as usize]
    }
}
