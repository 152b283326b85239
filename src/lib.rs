//! vk-posetrack: markerless multi-view articulated human-body tracking by hierarchical particle
//! swarm optimisation over a subdivision-surface body model (Mussi, Ivekovic, Cagnoni 2010).

pub mod body;
pub mod camera;
pub mod error;

pub use error::{Error, Result};
