//! One compute pipeline per stage, all sharing one descriptor-set layout (every binding of
//! `abi::BINDINGS`). The stage names are the shader file names and the CPU twins' names.

use super::abi::BINDINGS;
use super::compute::ComputeSet;
use super::context::Context;
use super::error::GpuResult;
use ash::vk;
use std::sync::Arc;

macro_rules! stages {
    ($($variant:ident => $name:literal),* $(,)?) => {
        /// The GPU stages, in the order an iteration runs them (`swarm_init` starts a step).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Stage { $($variant),* }
        impl Stage {
            pub const ALL: &'static [Stage] = &[$(Stage::$variant),*];
            pub fn name(self) -> &'static str {
                match self { $(Stage::$variant => $name),* }
            }
            fn spirv(self) -> &'static [u8] {
                match self { $(Stage::$variant => include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))),* }
            }
        }
    };
}

stages! {
    SwarmInit => "swarm_init",
    PositionUpdate => "position_update",
    Subdivide => "subdivide",
    RasterProject => "raster_project",
    Raster => "raster",
    Fitness => "fitness",
    BestUpdate => "best_update",
}

/// The stages of one PSO iteration, in order. swarm_init works only in the iteration that starts
/// a step of the frame's table, position_update in every other one. raster projects its own
/// vertices where they fit its shared memory (`raster_projects`); elsewhere raster_project runs
/// before it.
pub fn iteration(raster_projects: bool) -> Vec<Stage> {
    let mut s = vec![Stage::SwarmInit, Stage::PositionUpdate, Stage::Subdivide];
    if !raster_projects {
        s.push(Stage::RasterProject);
    }
    s.extend([Stage::Raster, Stage::Fitness, Stage::BestUpdate]);
    s
}

/// raster's specialization constants, in the order of their ids.
#[derive(Debug, Clone, Copy)]
pub struct RasterSpec {
    /// Shared-memory words of a band (`abi::RASTER_BAND_WORDS_ID`).
    pub band_words: u32,
    /// Invocations of a workgroup (`abi::RASTER_WG_ID`).
    pub wg: u32,
    /// Shared snapped vertices (`abi::RASTER_VERTS_ID`).
    pub verts: u32,
    /// Length of the shared queue of faces (`abi::RASTER_QUEUE_ID`).
    pub queue: u32,
}

/// The engine's pipelines, one per [`Stage`] (in `Stage::ALL`'s order), over `abi::BINDINGS`.
pub struct Pipelines(ComputeSet);

impl std::ops::Deref for Pipelines {
    type Target = ComputeSet;
    fn deref(&self) -> &ComputeSet {
        &self.0
    }
}

impl Pipelines {
    /// `raster`: the raster stage's specialization constants.
    pub fn new(ctx: Arc<Context>, raster: RasterSpec) -> GpuResult<Pipelines> {
        let entries = [
            vk::SpecializationMapEntry { constant_id: super::abi::RASTER_BAND_WORDS_ID, offset: 0, size: 4 },
            vk::SpecializationMapEntry { constant_id: super::abi::RASTER_WG_ID, offset: 4, size: 4 },
            vk::SpecializationMapEntry { constant_id: super::abi::RASTER_VERTS_ID, offset: 8, size: 4 },
            vk::SpecializationMapEntry { constant_id: super::abi::RASTER_QUEUE_ID, offset: 12, size: 4 },
        ];
        let data: Vec<u8> = [raster.band_words, raster.wg, raster.verts, raster.queue].iter().flat_map(|v| v.to_ne_bytes()).collect();
        let raster_spec = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let shaders: Vec<_> = Stage::ALL.iter().map(|&s| (s.spirv(), (s == Stage::Raster).then_some(&raster_spec))).collect();
        Ok(Pipelines(ComputeSet::new(ctx, BINDINGS, 0, &shaders)?))
    }

    pub fn get(&self, s: Stage) -> vk::Pipeline {
        self.0.pipelines[s as usize]
    }
}
