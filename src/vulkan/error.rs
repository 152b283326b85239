//! The named helpers that map `vk::Result` codes onto the Vulkan backend's errors
//! ([`GpuError`], owned by [`crate::error`] so that the library's error sits below every backend).

pub use crate::error::{GpuError, GpuResult};
use ash::vk;

/// `map_err` helper for a Vulkan call: `device.create_fence(..).map_err(vk_err("vkCreateFence"))`.
pub(crate) fn vk_err(call: &'static str) -> impl Fn(vk::Result) -> GpuError {
    move |result| match result {
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => GpuError::OutOfMemory { call, device: true },
        vk::Result::ERROR_OUT_OF_HOST_MEMORY => GpuError::OutOfMemory { call, device: false },
        vk::Result::ERROR_DEVICE_LOST => GpuError::DeviceLost(call),
        result => GpuError::Call { call, result },
    }
}

/// The same for calls that return a vector of results with the objects (pipeline creation).
pub(crate) fn vk_err_pair<T>(call: &'static str) -> impl Fn((T, vk::Result)) -> GpuError {
    move |(_, r)| vk_err(call)(r)
}
