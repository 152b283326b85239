//! The Vulkan backend's errors, and the named helpers that map `vk::Result` codes onto them.

use ash::vk;

/// What can go wrong on the GPU side. Messages say what to do about it where there is something.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no Vulkan loader ({0}). Install one (Debian/Ubuntu: `apt install libvulkan1 mesa-vulkan-drivers`, which \
         also gives the CPU device lavapipe; or your GPU's driver), or run with `--backend cpu`"
    )]
    NoLoader(String),
    #[error(
        "{0}. Install a Vulkan driver (Debian/Ubuntu: `apt install mesa-vulkan-drivers` gives the CPU device \
         lavapipe), or run with `--backend cpu`"
    )]
    NoDevice(String),
    #[error("{call}: out of {} memory", if *.device { "device" } else { "host" })]
    OutOfMemory { call: &'static str, device: bool },
    #[error("{0}: the device was lost (driver reset or crash)")]
    DeviceLost(&'static str),
    /// The device lacks a feature or a limit is too small for the capture.
    #[error("{0}")]
    Unsupported(String),
    #[error("{call} failed: {result}")]
    Call { call: &'static str, result: vk::Result },
    #[error("memory allocation for {what}: {source}")]
    Alloc {
        what: &'static str,
        #[source]
        source: gpu_allocator::AllocationError,
    },
}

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

pub type GpuResult<T> = std::result::Result<T, GpuError>;
