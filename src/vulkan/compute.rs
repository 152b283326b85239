//! What the engine and the segmentation build alike: a set of compute pipelines over one
//! descriptor-set layout of storage buffers, the descriptor set that binds their buffers, and a
//! one-off command buffer submitted and waited for.

use super::abi::BindingDecl;
use super::context::Context;
use super::error::{vk_err, vk_err_pair, GpuResult};
use ash::vk;
use std::sync::Arc;

/// One compute pipeline per shader over a set layout of every binding of a table (storage
/// buffers), with `push_bytes` of push constants.
///
/// ## Safety
/// Its owner waits for the device to go idle (or for every submission that used the pipelines)
/// before dropping it.
pub struct ComputeSet {
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pub pipelines: Vec<vk::Pipeline>,
    ctx: Arc<Context>,
}

impl ComputeSet {
    /// The pipelines of `shaders` (SPIR-V, each with its specialization if any), in order.
    pub fn new(
        ctx: Arc<Context>,
        table: &[BindingDecl],
        push_bytes: u32,
        shaders: &[(&[u8], Option<&vk::SpecializationInfo>)],
    ) -> GpuResult<ComputeSet> {
        let device = &ctx.device;
        let bindings: Vec<_> = table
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
            return Err(super::GpuError::Unsupported(format!("{} storage buffers bound; this device allows {limit}", bindings.len())));
        }
        // Handles are collected into `p` as they are made, so that Drop cleans up after a failure.
        let mut p = ComputeSet {
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipelines: Vec::new(),
            ctx: ctx.clone(),
        };
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::COMPUTE).offset(0).size(push_bytes)];
        let push: &[vk::PushConstantRange] = if push_bytes == 0 { &[] } else { &push };
        // SAFETY: valid device; the create infos live until each call returns.
        unsafe {
            p.set_layout = device
                .create_descriptor_set_layout(&vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings), None)
                .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
            let layouts = [p.set_layout];
            p.layout = device
                .create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&layouts).push_constant_ranges(push), None)
                .map_err(vk_err("vkCreatePipelineLayout"))?;
            let modules = shader_modules(device, shaders.iter().map(|(spirv, _)| *spirv))?;
            let infos: Vec<_> = modules
                .iter()
                .zip(shaders)
                .map(|(&m, (_, spec))| {
                    let mut stage =
                        vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::COMPUTE).module(m).name(c"main");
                    if let Some(spec) = spec {
                        stage = stage.specialization_info(spec);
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
}

/// A shader module of each SPIR-V blob; none left behind where one fails.
fn shader_modules<'a>(device: &ash::Device, spirv: impl Iterator<Item = &'a [u8]>) -> GpuResult<Vec<vk::ShaderModule>> {
    let mut modules = Vec::new();
    for blob in spirv {
        let code = ash::util::read_spv(&mut std::io::Cursor::new(blob)).expect("build.rs wrote valid SPIR-V");
        // SAFETY: valid device; the create info lives until the call returns; a module made
        // here is destroyed here if a later one fails.
        match unsafe { device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&code), None) } {
            Ok(m) => modules.push(m),
            Err(e) => {
                // SAFETY: the modules were made above and are used by nothing yet.
                modules.iter().for_each(|&m| unsafe { device.destroy_shader_module(m, None) });
                return Err(vk_err("vkCreateShaderModule")(e));
            }
        }
    }
    Ok(modules)
}

impl Drop for ComputeSet {
    fn drop(&mut self) {
        let d = &self.ctx.device;
        // SAFETY: the owner's promise (nothing pending uses them); null handles (a failed
        // construction) are ignored by Vulkan.
        unsafe {
            for &p in &self.pipelines {
                d.destroy_pipeline(p, None);
            }
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// A descriptor pool of one set of `layout` (the bindings of `table`), and the set, each binding
/// to its buffer of `buffers` (in the table's order). The caller destroys the pool.
pub fn storage_set(
    ctx: &Context,
    layout: vk::DescriptorSetLayout,
    table: &[BindingDecl],
    buffers: &[vk::Buffer],
) -> GpuResult<(vk::DescriptorPool, vk::DescriptorSet)> {
    let d = &ctx.device;
    let sizes = [vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: table.len() as u32 }];
    // SAFETY: valid device; the infos live until each call returns; the pool is returned to the
    // caller, who destroys it (with the set).
    unsafe {
        let pool = d
            .create_descriptor_pool(&vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes), None)
            .map_err(vk_err("vkCreateDescriptorPool"))?;
        let layouts = [layout];
        let set = match d.allocate_descriptor_sets(&vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool).set_layouts(&layouts)) {
            Ok(s) => s[0],
            Err(e) => {
                d.destroy_descriptor_pool(pool, None);
                return Err(vk_err("vkAllocateDescriptorSets")(e));
            }
        };
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> =
            buffers.iter().map(|&b| [vk::DescriptorBufferInfo { buffer: b, offset: 0, range: vk::WHOLE_SIZE }]).collect();
        let writes: Vec<_> = table
            .iter()
            .zip(&infos)
            .map(|(b, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(b.binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(info)
            })
            .collect();
        d.update_descriptor_sets(&writes, &[]);
        Ok((pool, set))
    }
}

/// Records a command buffer from `pool` with `f`, submits it signalling `fence`, waits, and
/// frees it.
///
/// # Safety
/// `pool` and `fence` belong to `ctx`'s device; `fence` is unsignalled and no other submission
/// uses it; nothing else records into `pool` meanwhile.
pub unsafe fn one_off(ctx: &Context, pool: vk::CommandPool, fence: vk::Fence, f: impl FnOnce(vk::CommandBuffer)) -> GpuResult<()> {
    let d = &ctx.device;
    // SAFETY: the caller's promises; the buffer is freed after the wait.
    unsafe {
        let cb = d
            .allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default().command_pool(pool).level(vk::CommandBufferLevel::PRIMARY).command_buffer_count(1),
            )
            .map_err(vk_err("vkAllocateCommandBuffers"))?[0];
        let r = (|| {
            d.begin_command_buffer(cb, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
                .map_err(vk_err("vkBeginCommandBuffer"))?;
            // Whatever ran before (uploads, other submissions) is finished and visible.
            super::sync::barrier(ctx, cb, super::sync::ANY, super::sync::ANY);
            f(cb);
            d.end_command_buffer(cb).map_err(vk_err("vkEndCommandBuffer"))?;
            ctx.submit_and_wait(&[cb], fence)
        })();
        d.free_command_buffers(pool, &[cb]);
        r
    }
}
