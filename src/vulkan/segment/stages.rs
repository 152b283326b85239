//! The segmentation's pipelines, one per stage, sharing one descriptor-set layout (every binding
//! of `abi::SEG_BINDINGS`) and one push-constant range (`abi::SegPush`). The table names each
//! stage's shader and its CPU twin, and says where they differ.

use super::super::abi::{SegPush, SEG_BINDINGS};
use super::super::context::Context;
use super::super::error::{vk_err, vk_err_pair, GpuResult};
use ash::vk;
use std::sync::Arc;

macro_rules! seg_stages {
    ($($variant:ident => $name:literal, $twin:literal, $parity:literal;)*) => {
        /// The segmentation stages, in the order a frame runs them.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum SegStage { $($variant),* }
        impl SegStage {
            pub const ALL: &'static [SegStage] = &[$(SegStage::$variant),*];
            /// The shader's file name (`glsl/<name>.comp`).
            pub fn name(self) -> &'static str {
                match self { $(SegStage::$variant => $name),* }
            }
            /// The CPU function the stage computes.
            pub fn twin(self) -> &'static str {
                match self { $(SegStage::$variant => $twin),* }
            }
            /// How its result compares with the twin's (tests/segment_parity.rs checks it).
            pub fn parity(self) -> &'static str {
                match self { $(SegStage::$variant => $parity),* }
            }
            fn spirv(self) -> &'static [u8] {
                match self { $(SegStage::$variant => include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))),* }
            }
        }
    };
}

seg_stages! {
    Difference => "segment_difference", "segment::difference",
        "exact where the float arithmetic is IEEE (lavapipe); the colours rule's exp and pow, and the divisions, are within Vulkan's bounds elsewhere";
    Morph => "segment_morph", "segment::morph::erode, segment::morph::dilate", "exact (integer)";
    Label => "segment_label", "segment::components::label",
        "exact in the components (integer); a component's label is its smallest pixel index, the twin's the order it found them";
    Keep => "segment_keep", "segment::components::fill_holes, keep_large, keep_large_near", "exact (integer, and the twin's double comparison)";
}

/// The pipelines, their layout and the set layout.
pub struct SegPipelines {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pipelines: Vec<vk::Pipeline>,
    ctx: Arc<Context>,
}

impl SegPipelines {
    pub fn new(ctx: Arc<Context>) -> GpuResult<SegPipelines> {
        let device = &ctx.device;
        let bindings: Vec<_> = SEG_BINDINGS
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        // Handles are collected into `p` as they are made, so that Drop cleans up after a failure.
        let mut p = SegPipelines {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipelines: Vec::new(),
            ctx: ctx.clone(),
        };
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(std::mem::size_of::<SegPush>() as u32)];
        // SAFETY: valid device; the create infos live until each call returns.
        unsafe {
            p.set_layout = device
                .create_descriptor_set_layout(&vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings), None)
                .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
            let layouts = [p.set_layout];
            p.layout = device
                .create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&layouts).push_constant_ranges(&push), None)
                .map_err(vk_err("vkCreatePipelineLayout"))?;
            let mut modules = Vec::new();
            for s in SegStage::ALL {
                let code = ash::util::read_spv(&mut std::io::Cursor::new(s.spirv())).expect("build.rs wrote valid SPIR-V");
                match device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&code), None) {
                    Ok(m) => modules.push(m),
                    Err(e) => {
                        modules.iter().for_each(|&m| device.destroy_shader_module(m, None));
                        return Err(vk_err("vkCreateShaderModule")(e));
                    }
                }
            }
            let infos: Vec<_> = modules
                .iter()
                .map(|&m| {
                    let stage = vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::COMPUTE).module(m).name(c"main");
                    vk::ComputePipelineCreateInfo::default().stage(stage).layout(p.layout)
                })
                .collect();
            let made = device.create_compute_pipelines(vk::PipelineCache::null(), &infos, None);
            modules.iter().for_each(|&m| device.destroy_shader_module(m, None));
            p.pipelines = made.map_err(vk_err_pair("vkCreateComputePipelines"))?;
        }
        Ok(p)
    }

    pub fn get(&self, s: SegStage) -> vk::Pipeline {
        self.pipelines[s as usize]
    }
}

impl Drop for SegPipelines {
    fn drop(&mut self) {
        let d = &self.ctx.device;
        // SAFETY: the segmenter waits for the device to go idle before dropping its pipelines;
        // null handles (a failed construction) are ignored by Vulkan.
        unsafe {
            for &p in &self.pipelines {
                d.destroy_pipeline(p, None);
            }
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}
