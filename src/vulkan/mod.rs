//! The Vulkan backend: every stage of a PSO iteration as a compute pipeline, recorded into
//! command buffers once, run with no read-back inside an iteration.
//!
//! - `abi`: the layouts, bindings and sizes shared with the GLSL (the one owner).
//! - `context`: instance, device choice, validation layers.
//! - `memory`: buffers through gpu-allocator.
//! - `compute`: pipelines over a set of storage buffers, the set, a one-off submission (both
//!   users' common part).
//! - `pipelines`: one pipeline per stage (`glsl/<stage>.comp`).
//! - `engine`: the buffers of one capture and the recorded command buffers.
//! - `segment`: silhouettes from camera images, `segment::segment`'s stages on the device.
//! - `sync`: the named barriers both record.
//! - `backend`: the tracker's `Backend` on top.

pub mod abi;
pub mod backend;
pub mod compute;
pub mod context;
pub mod engine;
mod error;
pub mod memory;
pub mod pipelines;
pub mod segment;
mod sync;

pub use backend::VulkanBackend;
pub use context::{list_devices, Context, ContextOptions, DeviceInfo};
pub use engine::{Engine, EngineConfig};
pub use error::{GpuError, GpuResult};
