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
//! against a ground truth, [`plot::write_plots`] and [`overlay::overlay`] draw it, and
//! [`view::build`] makes its viewer, one HTML page that plays it.
//!
//! A take from start to finish is [`take::track_take`]; `batch`, `demo` and an embedding program
//! call it as `track` does.
//!
//! ## The house, floor by floor
//!
//! Each module uses only modules on floors below its own (`tests/architecture.rs` checks every
//! import against this table, and that no two modules import each other round a circle):
//!
//! | floor | modules | what they are |
//! |---|---|---|
//! | 14 | `demo` | the demo, start to finish |
//! | 13 | `plot`, `suite` | pictures of an evaluation; the accuracy suite |
//! | 12 | `batch`, `eval` | many takes; a run scored against the truth or against masks |
//! | 11 | `take` | one take: prepare, load, track, check, write |
//! | 10 | `bench`, `fit`, `outdir`, `view` | profiling; the subject's size; the output folder; the viewer page |
//! | 9 | `checkpoint`, `export`, `track` | an interrupted run's frames; BVH/CSV/TRC/C3D/.mot; the tracker |
//! | 8 | `record` | the run record (`poses.json`) |
//! | 7 | `detect`, `offsets`, `select`, `synth` | the built-in person detector; cameras' time offsets; which backend; synthetic captures |
//! | 6 | `capture`, `cpu`, `vulkan` | a capture on disk or in memory; the two backends |
//! | 5 | `backend` | what a backend does (segmenting a frame's pictures where it tracks, too) |
//! | 4 | `segment` | silhouettes from images |
//! | 3 | `keypoints` | 2-D keypoints: read, triangulated, the cameras refined, the body measured |
//! | 2 | `filter`, `geometry`, `overlay`, `pso` | smoothing a motion; rays and centres; drawings over images; the swarm and its steps |
//! | 1 | `body`, `camera`, `partial`, `silhouette`, `speed`, `video` | the body model; cameras; folders written whole and renamed into place; bitmasks; `bench`'s speed records; decoding |
//! | 0 | `choices`, `error`, `limits`, `shared` | named choices; errors; the ranges numbers must lie in; the constants shaders and twins share |

pub use error::{Error, Result};

/// The commit this library was built from (`git describe`), or `unknown`.
pub const COMMIT: &str = env!("VK_POSETRACK_COMMIT");

pub mod backend;
pub mod batch;
pub mod bench;
pub mod body;
pub mod camera;
pub mod capture;
pub mod checkpoint;
pub mod choices;
pub mod cpu;
pub mod demo;
pub mod detect;
pub mod error;
pub mod eval;
pub mod export;
pub mod filter;
pub mod fit;
pub mod geometry;
pub mod keypoints;
pub mod limits;
pub mod offsets;
pub mod outdir;
pub mod overlay;
pub mod partial;
pub mod plot;
pub mod pso;
pub mod record;
pub mod segment;
pub mod select;
pub mod shared;
pub mod silhouette;
pub mod speed;
pub mod suite;
pub mod synth;
pub mod take;
pub mod track;
pub mod video;
pub mod view;
pub mod vulkan;
