//! Test probes (feature `probes`, which the integration tests turn on): read the swarm, the
//! random-number state and the intermediate buffers back, and run raster alone on given vertices.

use super::super::abi::{binding, State};
use super::super::error::GpuResult;
use super::super::memory::{Buffer, Place};
use super::super::pipelines::Stage;
use super::super::sync::{barrier, COMPUTE_RW, COMPUTE_W, HOST_R, TRANSFER_RW, TRANSFER_W};
use super::sizing::bytes_of;
use super::Engine;
use crate::pso::fitness::Counts;
use ash::vk;

/// Host copies of the intermediate buffers (`EngineConfig::readback`).
pub struct Intermediates {
    pub cage: Vec<[f32; 4]>,
    pub refined: Vec<[f32; 4]>,
    pub snapped: Vec<[i32; 2]>,
    pub masks: Vec<u32>,
}

impl Engine {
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
            for (src, dst) in
                [self.bufs.get(binding::POS), self.bufs.get(binding::VEL), self.bufs.get(binding::PBEST)].into_iter().zip(&rbs)
            {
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
        let rb = Buffer::new(&self.mem, "rng readback", self.bufs.get(binding::RNG).size, Place::Readback)?;
        self.one_off(|cb| {
            self.copy(cb, self.bufs.get(binding::RNG), &rb, rb.size);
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
        self.upload(self.bufs.get(binding::SNAPPED), snapped)?;
        // raster reads the given vertices instead of projecting its own, for this one dispatch.
        let mut params = self.params;
        params.raster_reads_snapped = 1;
        self.upload(self.bufs.get(binding::PARAMS), std::slice::from_ref(&params))?;
        let mut state: State = bytemuck::Zeroable::zeroed();
        state.stopped = 0;
        self.upload(self.bufs.get(binding::STATE), std::slice::from_ref(&state))?;
        let b = &self.bufs;
        let readback = b.debug.is_some();
        let ran = self.one_off(|cb| {
            // SAFETY: recording; whole-buffer fill.
            unsafe {
                self.ctx.device.cmd_bind_descriptor_sets(cb, vk::PipelineBindPoint::COMPUTE, self.pipes.layout, 0, &[self.set], &[]);
                if readback {
                    self.ctx.device.cmd_fill_buffer(cb, b.get(binding::MASKS).raw, 0, vk::WHOLE_SIZE, 0);
                }
            }
            // raster reads the uploads and writes bitmasks over the cleared buffer.
            barrier(&self.ctx, cb, TRANSFER_W, COMPUTE_RW);
            self.dispatch(cb, Stage::Raster);
            // raster is done before its results are copied out.
            barrier(&self.ctx, cb, COMPUTE_W, TRANSFER_RW);
            self.copy(cb, b.get(binding::COUNTS), &b.counts_rb, b.counts_rb.size);
            if let Some([.., masks]) = &b.debug {
                self.copy(cb, b.get(binding::MASKS), masks, masks.size);
            }
            // The copies are done before the host reads them.
            barrier(&self.ctx, cb, TRANSFER_W, HOST_R);
        });
        // The engine's own parameters again, whether or not the dispatch ran.
        self.upload(self.bufs.get(binding::PARAMS), std::slice::from_ref(&self.params))?;
        ran?;
        let counts: Vec<[u32; 2]> = b.counts_rb.read(p * v);
        let masks = b.debug.as_ref().map(|[.., m]| m.read(p * self.dims.mask_words as usize));
        Ok((counts.iter().map(|c| Counts { and: c[0], model: c[1] }).collect(), masks))
    }
}
