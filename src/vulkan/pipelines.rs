//! One compute pipeline per stage, all sharing one descriptor-set layout (every binding of
//! `abi::BINDINGS`). The stage names are the shader file names and the CPU twins' names.

use super::abi::BINDINGS;
use super::context::Context;
use super::error::{vk_err, vk_err_pair, GpuResult};
use ash::vk;
use std::sync::Arc;

macro_rules! stages {
    ($($variant:ident => $name:literal),* $(,)?) => {
        /// The GPU stages, in the order an iteration runs them (`swarm_init` starts a step).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Stage { $($variant),* }
        impl Stage {
            pub const ALL: &'static [Stage] = &[$(Stage::$variant),*];
            pub fn name(self) -> &'static str {
                match self { $(Stage::$variant => $name),* }
            }
            fn spirv(self) -> &'static [u8] {
                match self { $(Stage::$variant => include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))),* }
            }
        }
    };
}

stages! {
    SwarmInit => "swarm_init",
    PositionUpdate => "position_update",
    Subdivide => "subdivide",
    RasterProject => "raster_project",
    Raster => "raster",
    Fitness => "fitness",
    BestUpdate => "best_update",
}

/// The stages of one PSO iteration, in order. swarm_init works only in the iteration that starts
/// a step of the frame's table, position_update in every other one. raster projects its own
/// vertices where they fit its shared memory (`raster_projects`); elsewhere raster_project runs
/// before it.
pub fn iteration(raster_projects: bool) -> Vec<Stage> {
    let mut s = vec![Stage::SwarmInit, Stage::PositionUpdate, Stage::Subdivide];
    if !raster_projects {
        s.push(Stage::RasterProject);
    }
    s.extend([Stage::Raster, Stage::Fitness, Stage::BestUpdate]);
    s
}

/// raster's specialization constants, in the order of their ids.
#[derive(Debug, Clone, Copy)]
pub struct RasterSpec {
    /// Shared-memory words of a band (`abi::RASTER_BAND_WORDS_ID`).
    pub band_words: u32,
    /// Invocations of a workgroup (`abi::RASTER_WG_ID`).
    pub wg: u32,
    /// Shared snapped vertices (`abi::RASTER_VERTS_ID`).
    pub verts: u32,
    /// Length of the shared queue of faces (`abi::RASTER_QUEUE_ID`).
    pub queue: u32,
}

pub struct Pipelines {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pipelines: Vec<vk::Pipeline>,
    ctx: Arc<Context>,
}

impl Pipelines {
    /// `raster`: the raster stage's specialization constants.
    pub fn new(ctx: Arc<Context>, raster: RasterSpec) -> GpuResult<Pipelines> {
        let device = &ctx.device;
        let bindings: Vec<_> = BINDINGS
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let limit = ctx.info.limits.max_per_stage_descriptor_storage_buffers as usize;
        if bindings.len() > limit {
            return Err(super::GpuError::Unsupported(format!(
                "the engine binds {} storage buffers; this device allows {limit}",
                bindings.len()
            )));
        }
        // Handles are collected into `p` as they are made, so that Drop cleans up after a failure.
        let mut p = Pipelines {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipelines: Vec::new(),
            ctx: ctx.clone(),
        };
        // SAFETY: valid device; the create infos live until each call returns.
        unsafe {
            p.set_layout = device
                .create_descriptor_set_layout(&vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings), None)
                .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
            let layouts = [p.set_layout];
            p.layout = device
                .create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&layouts), None)
                .map_err(vk_err("vkCreatePipelineLayout"))?;
            let mut modules = Vec::new();
            for s in Stage::ALL {
                let code = ash::util::read_spv(&mut std::io::Cursor::new(s.spirv())).expect("build.rs wrote valid SPIR-V");
                match device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&code), None) {
                    Ok(m) => modules.push(m),
                    Err(e) => {
                        modules.iter().for_each(|&m| device.destroy_shader_module(m, None));
                        return Err(vk_err("vkCreateShaderModule")(e));
                    }
                }
            }
            let entries = [
                vk::SpecializationMapEntry { constant_id: super::abi::RASTER_BAND_WORDS_ID, offset: 0, size: 4 },
                vk::SpecializationMapEntry { constant_id: super::abi::RASTER_WG_ID, offset: 4, size: 4 },
                vk::SpecializationMapEntry { constant_id: super::abi::RASTER_VERTS_ID, offset: 8, size: 4 },
                vk::SpecializationMapEntry { constant_id: super::abi::RASTER_QUEUE_ID, offset: 12, size: 4 },
            ];
            let data: Vec<u8> = [raster.band_words, raster.wg, raster.verts, raster.queue].iter().flat_map(|v| v.to_ne_bytes()).collect();
            let raster_spec = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
            let infos: Vec<_> = modules
                .iter()
                .zip(Stage::ALL)
                .map(|(&m, &s)| {
                    let mut stage =
                        vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::COMPUTE).module(m).name(c"main");
                    if s == Stage::Raster {
                        stage = stage.specialization_info(&raster_spec);
                    }
                    vk::ComputePipelineCreateInfo::default().stage(stage).layout(p.layout)
                })
                .collect();
            let made = device.create_compute_pipelines(vk::PipelineCache::null(), &infos, None);
            modules.iter().for_each(|&m| device.destroy_shader_module(m, None));
            p.pipelines = made.map_err(vk_err_pair("vkCreateComputePipelines"))?;
        }
        Ok(p)
    }

    pub fn get(&self, s: Stage) -> vk::Pipeline {
        self.pipelines[s as usize]
    }
}

impl Drop for Pipelines {
    fn drop(&mut self) {
        let d = &self.ctx.device;
        // SAFETY: the engine waits for the device to go idle before dropping its pipelines; null
        // handles (a failed construction) are ignored by Vulkan.
        unsafe {
            for &p in &self.pipelines {
                d.destroy_pipeline(p, None);
            }
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}
