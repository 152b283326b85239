//! vk-posetrack: markerless multi-view articulated human-body tracking by hierarchical particle
//! swarm optimisation over a subdivision-surface body model (Mussi, Ivekovic, Cagnoni 2010).
//!
//! Open a capture and track it (a capture of masks, or of camera images and background plates,
//! which loading segments: see [`segment`] and [`capture::LoadOptions`]):
//!
//! ```no_run
//! use vk_posetrack::{body::{BodyDims, BodyModel}, capture::Capture, pso::PsoConfig, track::Tracker};
//! use vk_posetrack::vulkan::{ContextOptions, VulkanBackend};
//!
//! let capture = Capture::load("cap".as_ref(), None)?;
//! let cfg = PsoConfig::default(); // the paper's swarm; IoU fitness, prediction and recovery
//! let model = BodyModel::new(BodyDims::default(), vk_posetrack::body::DEFAULT_LEVELS);
//! // The default device (first discrete GPU, else lavapipe); `cpu::CpuBackend::new(..)` is the CPU reference.
//! let mut backend = VulkanBackend::new(&ContextOptions::default(), &model, &capture.cameras, cfg, vk_posetrack::vulkan::backend::DEFAULT_BATCH)?;
//! let mut tracker = Tracker { backend: &mut backend, skeleton: model.skeleton.clone(), cfg, levels: model.levels };
//! let result = tracker.track(&capture, |done, total, _| eprintln!("{done}/{total}"))?;
//! println!("frame 0 left wrist at {:?} m", result.frames[0].joints[8]);
//! # Ok::<(), vk_posetrack::Error>(())
//! ```
//!
//! Then [`export::write_all`] writes the run as BVH, CSV and TRC, [`eval::evaluate`] scores it
//! against a ground truth, [`plot::write_plots`] and [`overlay::overlay`] draw it.

pub mod backend;
pub mod body;
pub mod camera;
pub mod cpu;
pub mod error;
pub mod keypoints;
pub mod pso;
pub mod shared;
pub mod silhouette;
pub mod speed;
pub mod vulkan;

pub use error::{Error, Result};

/// The commit this library was built from (`git describe`), or `unknown`.
pub const COMMIT: &str = env!("VK_POSETRACK_COMMIT");
pub mod batch;
pub mod bench;
pub mod capture;
pub mod checkpoint;
pub mod choices;
pub mod demo;
pub mod eval;
pub mod export;
pub mod fit;
pub mod geometry;
pub mod offsets;
pub mod outdir;
pub mod overlay;
pub mod plot;
pub mod record;
pub mod segment;
pub mod select;
pub mod suite;
pub mod synth;
pub mod take;
pub mod track;
pub mod video;
