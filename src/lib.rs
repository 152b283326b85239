//! vk-posetrack: markerless multi-view articulated human-body tracking by hierarchical particle
//! swarm optimisation over a subdivision-surface body model (Mussi, Ivekovic, Cagnoni 2010).

pub mod backend;
pub mod body;
pub mod camera;
pub mod cpu;
pub mod error;
pub mod pso;
pub mod silhouette;

pub use error::{Error, Result};
pub mod capture;
pub mod synth;
pub mod eval;
pub mod track;
pub mod bench;
