//! The segmentation's pipelines, one per stage, sharing one descriptor-set layout (every binding
//! of `abi::SEG_BINDINGS`) and one push-constant range (`abi::SegPush`). The table names each
//! stage's shader and its CPU twin, and says where they differ.

use super::super::abi::{SegPush, SEG_BINDINGS};
use super::super::compute::ComputeSet;
use super::super::context::Context;
use super::super::error::GpuResult;
use ash::vk;
use std::sync::Arc;

macro_rules! seg_stages {
    ($($variant:ident => $name:literal, $twin:literal, $parity:literal;)*) => {
        /// The segmentation stages, in the order a frame runs them.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum SegStage { $($variant),* }
        impl SegStage {
            pub const ALL: &'static [SegStage] = &[$(SegStage::$variant),*];
            /// The shader's file name (`glsl/<name>.comp`).
            pub fn name(self) -> &'static str {
                match self { $(SegStage::$variant => $name),* }
            }
            /// The CPU function the stage computes.
            pub fn twin(self) -> &'static str {
                match self { $(SegStage::$variant => $twin),* }
            }
            /// How its result compares with the twin's (tests/segment_parity.rs checks it).
            pub fn parity(self) -> &'static str {
                match self { $(SegStage::$variant => $parity),* }
            }
            fn spirv(self) -> &'static [u8] {
                match self { $(SegStage::$variant => include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))),* }
            }
        }
    };
}

seg_stages! {
    Difference => "segment_difference", "segment::difference",
        "exact where the float arithmetic is IEEE (lavapipe) bar his colours' rule, whose exp and pow are the driver's (exact on build-2c's lavapipe too); within a pixel in 10,000 elsewhere (Vulkan bounds the divisions, not to IEEE)";
    Morph => "segment_morph", "segment::morph::erode, segment::morph::dilate", "exact (integer)";
    Label => "segment_label", "segment::components::label",
        "exact in the components (integer); a component's label is its smallest pixel index, the twin's the order it found them";
    Keep => "segment_keep", "segment::components::fill_holes, keep_large, keep_large_near", "exact (integer, and the twin's double comparison)";
}

/// The segmentation's pipelines, one per [`SegStage`], over `abi::SEG_BINDINGS`, with a
/// `SegPush` of push constants.
pub struct SegPipelines(ComputeSet);

impl std::ops::Deref for SegPipelines {
    type Target = ComputeSet;
    fn deref(&self) -> &ComputeSet {
        &self.0
    }
}

impl SegPipelines {
    pub fn new(ctx: Arc<Context>) -> GpuResult<SegPipelines> {
        let shaders: Vec<_> = SegStage::ALL.iter().map(|s| (s.spirv(), None)).collect();
        Ok(SegPipelines(ComputeSet::new(ctx, SEG_BINDINGS, std::mem::size_of::<SegPush>() as u32, &shaders)?))
    }

    pub fn get(&self, s: SegStage) -> vk::Pipeline {
        self.0.pipelines[s as usize]
    }
}
