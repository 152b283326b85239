//! The one owner of the constants that the shaders, the CPU twins and the PSO all depend on.
//! `vulkan::abi` re-exports them into the generated GLSL header (build.rs includes this file as
//! well), the skeleton, the CPU rasteriser and the fitness kinds take them from here, so no value
//! is written twice. Plain constants only: build.rs compiles this file without the crate's
//! dependencies.

/// Joints of the skeleton.
pub const NUM_JOINTS: usize = 21;
/// DOFs of the pose vector (the paper's 32).
pub const NUM_DOFS: usize = 32;
/// The most joints between a joint and the root (pelvis, torso, clavicle, shoulder, elbow, wrist).
pub const MAX_JOINT_DEPTH: usize = 5;
/// Fractional bits of the rasteriser's fixed-point vertex coordinates.
pub const SUBPIXEL_BITS: u32 = 4;
/// Projected points beyond this many pixels from the origin are treated as not projectable; the
/// bound keeps every edge-function product far inside `i64` (and the GPU's arithmetic exact).
pub const GUARD_PX: f32 = 32768.0;
/// Words of one MT19937 generator's state (`rand_mt`'s and the GPU's).
pub const MT_STATE_WORDS: usize = 624;
/// Codes of the fitness kinds, as `Params::fitness_kind` carries them to the GPU.
pub const FITNESS_OVERLAP: u32 = 0;
pub const FITNESS_DICE: u32 = 1;
pub const FITNESS_IOU: u32 = 2;
/// Keypoints one view can hold in a frame (the most that any layout maps to our joints is 15).
pub const MAX_VIEW_KEYPOINTS: usize = 16;

/// The joints a torso step that carries the limbs holds in the world: the shoulders and the hips
/// (`body::carry`, carry.glsl).
pub const CARRIED: [usize; 4] = [6, 10, 14, 18];
