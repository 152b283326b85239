//! Buffers and their memory, all through gpu-allocator. Ownership is explicit: a `Buffer` holds
//! an `Arc<Memory>`, which holds the `Arc<Context>`, so the allocator is dropped after the last
//! buffer and before the device, whatever order the owners drop in.

use super::context::Context;
use super::error::{vk_err, GpuError, GpuResult};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc};
use gpu_allocator::MemoryLocation;
use std::sync::{Arc, Mutex};

/// The allocator of one device.
pub struct Memory {
    // Declared before `ctx`: dropped first.
    allocator: Mutex<Allocator>,
    pub ctx: Arc<Context>,
}

impl Memory {
    pub fn new(ctx: Arc<Context>) -> GpuResult<Arc<Memory>> {
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: ctx.instance.clone(),
            device: ctx.device.clone(),
            physical_device: ctx.physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|source| GpuError::Alloc { what: "the allocator", source })?;
        Ok(Arc::new(Memory { allocator: Mutex::new(allocator), ctx }))
    }
}

impl Drop for Memory {
    fn drop(&mut self) {
        // Every Buffer holds an Arc<Memory>, so anything still allocated here is a leak.
        if let Ok(a) = self.allocator.get_mut() {
            let report = a.generate_report();
            if !report.allocations.is_empty() {
                eprintln!("warning: {} GPU allocations ({} bytes) leaked", report.allocations.len(), report.total_allocated_bytes);
            }
        }
    }
}

/// Where a buffer lives: `Device` for the GPU's own data, `Upload`/`Readback` for host-visible
/// buffers that the host writes or reads through a mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    Device,
    Upload,
    Readback,
}

/// One storage (and transfer) buffer with its memory.
pub struct Buffer {
    pub raw: vk::Buffer,
    pub size: u64,
    pub name: &'static str,
    allocation: Option<Allocation>,
    mem: Arc<Memory>,
}

impl Buffer {
    /// A buffer of `size` bytes (at least 4), checked against the device's storage-buffer range.
    pub fn new(mem: &Arc<Memory>, name: &'static str, size: u64, place: Place) -> GpuResult<Buffer> {
        let size = size.max(4).next_multiple_of(4);
        let limit = mem.ctx.info.limits.max_storage_buffer_range as u64;
        if size > limit {
            return Err(GpuError::Unsupported(format!(
                "the `{name}` buffer needs {} MiB, over this device's {} MiB storage-buffer limit: use fewer particles, \
                 views or pixels (or a lower `levels`)",
                size >> 20,
                limit >> 20
            )));
        }
        let device = &mem.ctx.device;
        // INDIRECT_BUFFER: the segmentation's box-sized dispatches read their size from one.
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER
            | vk::BufferUsageFlags::TRANSFER_SRC
            | vk::BufferUsageFlags::TRANSFER_DST
            | vk::BufferUsageFlags::INDIRECT_BUFFER;
        let info = vk::BufferCreateInfo::default().size(size).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.create_buffer(&info, None) }.map_err(vk_err("vkCreateBuffer"))?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let location = match place {
            Place::Device => MemoryLocation::GpuOnly,
            Place::Upload => MemoryLocation::CpuToGpu,
            Place::Readback => MemoryLocation::GpuToCpu,
        };
        let desc =
            AllocationCreateDesc { name, requirements, location, linear: true, allocation_scheme: AllocationScheme::GpuAllocatorManaged };
        let allocated = mem.allocator.lock().expect("allocator lock").allocate(&desc);
        let allocation = match allocated {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the buffer has no memory and is not in use.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(GpuError::Alloc { what: name, source });
            }
        };
        // SAFETY: the allocation satisfies the buffer's requirements and is bound once.
        let bound = unsafe { device.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) };
        let buffer = Buffer { raw, size, name, allocation: Some(allocation), mem: mem.clone() };
        bound.map_err(vk_err("vkBindBufferMemory"))?;
        Ok(buffer)
    }

    fn mapped(&self) -> &[u8] {
        self.allocation.as_ref().and_then(|a| a.mapped_slice()).unwrap_or_else(|| panic!("buffer `{}` is not host-visible", self.name))
    }

    /// Writes `data` at the start of a host-visible buffer (coherent memory: no flush needed).
    /// The caller makes sure the GPU is not using the buffer.
    pub fn write<T: bytemuck::Pod>(&mut self, data: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let name = self.name;
        let dst =
            self.allocation.as_mut().and_then(|a| a.mapped_slice_mut()).unwrap_or_else(|| panic!("buffer `{name}` is not host-visible"));
        dst[..bytes.len()].copy_from_slice(bytes);
    }

    /// Reads `n` values from the start of a host-visible buffer.
    pub fn read<T: bytemuck::Pod>(&self, n: usize) -> Vec<T> {
        let bytes = &self.mapped()[..n * std::mem::size_of::<T>()];
        bytemuck::pod_collect_to_vec(bytes)
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: owners wait for the device to go idle before dropping their buffers.
        unsafe { self.mem.ctx.device.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Err(e) = self.mem.allocator.lock().map_err(|_| ()).and_then(|mut al| al.free(a).map_err(|_| ())) {
                eprintln!("warning: freeing GPU buffer `{}` failed: {e:?}", self.name);
            }
        }
    }
}
