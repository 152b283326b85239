//! The one owner of everything the shaders and the host must agree on: struct layouts, binding
//! numbers, workgroup sizes and limits. `build.rs` includes this file and writes `layout.glsl` from
//! it (every shader includes that), so the GLSL side is generated, never a second copy.
//!
//! Layout rule: structs hold only 4-byte scalars, `f64`s and arrays of them, with no padding (the
//! macro asserts it). For such structs `#[repr(C)]` and GLSL's std430 give the same offsets.

/// Defines a `#[repr(C)]` + bytemuck struct and its GLSL declaration from one field list.
macro_rules! gpu_struct {
    ($(#[$m:meta])* $name:ident { $($(#[$fm:meta])* $field:ident : $ty:tt),* $(,)? }) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name { $($(#[$fm])* pub $field: $ty),* }
        impl $name {
            pub const GLSL: &'static str =
                concat!("struct ", stringify!($name), " {\n", $("  ", glsl_field!($field, $ty), ";\n",)* "};\n");
        }
        // No padding anywhere: repr(C) offsets then equal std430 offsets.
        const _: () = assert!(std::mem::size_of::<$name>() == 0 $(+ std::mem::size_of::<$ty>())*);
    };
}

macro_rules! glsl_field {
    ($f:ident, u32) => {
        concat!("uint ", stringify!($f))
    };
    ($f:ident, i32) => {
        concat!("int ", stringify!($f))
    };
    ($f:ident, f32) => {
        concat!("float ", stringify!($f))
    };
    ($f:ident, f64) => {
        concat!("double ", stringify!($f))
    };
    ($f:ident, [u32; $n:ident]) => {
        concat!("uint ", stringify!($f), "[", stringify!($n), "]")
    };
    ($f:ident, [f32; $n:ident]) => {
        concat!("float ", stringify!($f), "[", stringify!($n), "]")
    };
}

pub use crate::shared::{FITNESS_DICE, FITNESS_IOU, FITNESS_OVERLAP, MAX_JOINT_DEPTH, MAX_VIEW_KEYPOINTS, NUM_JOINTS, SUBPIXEL_BITS};
/// DOFs of the pose vector.
pub const MAX_DOFS: usize = crate::shared::NUM_DOFS;
/// 3 floats per joint offset.
pub const JOINT_OFFSET_FLOATS: usize = 3 * NUM_JOINTS;
/// 3 DOF indices per joint: its alpha, beta and gamma.
pub const JOINT_DOF_SLOTS: usize = 3 * NUM_JOINTS;
/// 9 floats (a column-major 3x3) per joint DOF frame.
pub const JOINT_FRAME_FLOATS: usize = 9 * NUM_JOINTS;
/// 9 floats (a column-major 3x3): a step's root basis.
pub const BASIS_FLOATS: usize = 9;

/// Invocations per workgroup of the per-element stages (swarm_init, position_update, fitness).
pub const WG_SIZE: u32 = 64;
/// Invocations of a subdivide workgroup (one particle: its joints, its cage, its refined vertices).
pub const SUBDIVIDE_WG_SIZE: u32 = 256;
/// Cage vertices subdivide poses in shared memory (the built-in cage has 346; the engine checks).
pub const MAX_CAGE_VERTICES: u32 = 1024;
/// Invocations of a raster workgroup (one view of one particle): the vertices and then the faces
/// are shared out among them. A specialization constant (id `RASTER_WG_ID`, a power of two); this
/// is the shader's default and the engine's on a CPU device (lavapipe), `RASTER_WG_GPU` on a GPU,
/// each the fastest measured there (`EngineConfig::default_raster_wg`; BENCHMARKS.md, "NVIDIA
/// H100: the span raster" and "raster projects its own vertices"). On lavapipe a barrier costs
/// more the more invocations it holds, and raster now has four.
pub const RASTER_WG_SIZE: u32 = 64;
pub const RASTER_WG_GPU: u32 = 1024;
pub const RASTER_WG_ID: u32 = 1;
/// Invocations of a fitness workgroup (one particle, its views in parallel).
pub const FITNESS_WG_SIZE: u32 = 64;
/// Views one engine takes (fitness keeps every view's term in shared memory).
pub const MAX_ENGINE_VIEWS: u32 = 256;
/// Invocations of a raster_project workgroup (one view of one particle's refined vertices).
pub const PROJECT_WG_SIZE: u32 = 256;
/// Specialization constant of raster: the length of its shared copy of one (particle, view)'s
/// snapped vertices, the model's refined vertex count where raster projects them itself, else 1
/// (`sizing::Dims::raster_projects`).
pub const RASTER_VERTS_ID: u32 = 2;
/// Specialization constant of raster: the length of its shared queue of the faces that can draw,
/// the model's face count where the engine asks for it (`EngineConfig::front_queue`), else 1.
pub const RASTER_QUEUE_ID: u32 = 3;
/// Invocations of the single best_update workgroup (it reduces over all particles).
pub const BEST_WG_SIZE: u32 = 256;
/// Shared-memory words of one raster band: a band of rows of one (particle, view) bitmask is
/// rasterised and counted in shared memory. The size is a specialization constant (id
/// `RASTER_BAND_WORDS_ID`) set from the device's shared-memory limit, at most `RASTER_BAND_WORDS_MAX`;
/// the default in the shader fits the 16 KiB every Vulkan device has.
pub const RASTER_BAND_WORDS: u32 = 3584;
pub const RASTER_BAND_WORDS_MAX: u32 = 16384;
pub const RASTER_BAND_WORDS_ID: u32 = 0;
/// Shared memory of a raster workgroup besides the band, for `verts` shared snapped vertices
/// (`RASTER_VERTS_ID`) and a queue of `queue` faces (`RASTER_QUEUE_ID`): the workgroup's two
/// counts, the vertices' box, the queue's length, the vertices and the queue, and 16 bytes for
/// the padding a compiler may put before the 16-byte-aligned box and the 8-byte-aligned vertices
/// (it lays them out in an order of its own). Without it a band that fills shared memory to its
/// last word can overrun it, the likely cause of the front queue losing the device on an H200
/// (2026-12-22; with the allowance it ran on an H100).
pub const fn raster_shared_extra_bytes(verts: u32, queue: u32) -> u32 {
    (2 + 4 + 1) * 4 + verts * 8 + queue * 4 + RASTER_SHARED_PADDING
}
/// See [`raster_shared_extra_bytes`]: 12 bytes at most before an `ivec4`, 4 before an `ivec2`.
pub const RASTER_SHARED_PADDING: u32 = 16;
/// Steps of one table (one submission's frame); a longer frame is run as several tables.
pub const MAX_FRAME_STEPS: usize = 64;
/// A snapped vertex that could not be projected.
pub const UNPROJECTED: i32 = i32::MIN;
/// MT19937 state words per generator, plus one for its index.
pub const MT_WORDS: u32 = crate::shared::MT_STATE_WORDS as u32 + 1;

/// `Params::joint_dofs` where a joint has no DOF for that angle (it stays 0).
pub const NO_DOF: u32 = MAX_DOFS as u32;

gpu_struct! {
    /// Everything fixed for one engine: sizes, the body model's skeleton, the PSO constants.
    Params {
        n_particles: u32,
        n_views: u32,
        n_cage: u32,
        n_refined: u32,
        n_faces: u32,
        max_iterations: u32,
        fitness_kind: u32,
        /// Words of all views' bitmasks of one particle (the observed frame's size).
        mask_words: u32,
        /// 1: the stages also write what only tests and rendering read: subdivide the posed cage
        /// to `cage`, raster the snapped vertices to `snapped` and each bitmask to `masks`.
        write_intermediates: u32,
        /// 1: raster takes its vertices from `snapped` instead of projecting them (the
        /// `raster_snapped` probe; where raster_project runs, raster reads them there anyway).
        raster_reads_snapped: u32,
        c1: f32,
        c2: f32,
        /// The keypoint term's weight (`PsoConfig::keypoint_weight`).
        kp_weight: f32,
        /// `camera::NEAR` and `shared::GUARD_PX`.
        near: f32,
        guard_px: f32,
        joint_parent: [u32; NUM_JOINTS],
        /// Each joint's depth below the root (the root 0): the level of the chain it is placed in.
        joint_depth: [u32; NUM_JOINTS],
        /// `3 j + a`: the DOF that sets angle a (alpha, beta, gamma) of joint j, or `NO_DOF`; read
        /// directly, so that no invocation walks the DOF table.
        joint_dofs: [u32; JOINT_DOF_SLOTS],
        joint_offset: [f32; JOINT_OFFSET_FLOATS],
        joint_frame: [f32; JOINT_FRAME_FLOATS],
        dof_lo: [f32; MAX_DOFS],
        dof_hi: [f32; MAX_DOFS],
    }
}

gpu_struct! {
    /// One hierarchical step: which DOFs move, where the swarm starts, when it stops. A frame's
    /// steps are a table (`steps`, up to `MAX_FRAME_STEPS`), run in order on the device; the
    /// shaders read the current one as `step` (`steps[state.slot]`).
    Step {
        frame: u32,
        /// The step's number within its frame, for its random streams (`pso::rng::stream`).
        index: u32,
        seed: u32,
        n_dofs: u32,
        /// The swarm stops once the inertia counter reaches this (w(x0 + k x_step) < w_stop first).
        stop_k: u32,
        /// Particles from this index on start around `alt` instead of `estimate` (`n_particles`
        /// when the step has one start; see `pso::swarm::StepJob::alt_from`).
        alt_from: u32,
        dof_index: [u32; MAX_DOFS],
        spread: [f32; MAX_DOFS],
        alt: [f32; MAX_DOFS],
        /// The root's orientation, column-major (`pso::swarm::StepJob::basis`).
        basis: [f32; BASIS_FLOATS],
        /// 1: a torso step that carries the limbs (`pso::swarm::StepJob::carry`, carry.glsl).
        carry: u32,
    }
}

gpu_struct! {
    /// The swarm's shared state, written by swarm_init and best_update; read back once per
    /// submission. It also runs the frame's table of steps: when a step stops, best_update writes
    /// its best into `estimate`, moves `slot` on and asks the next iteration to initialise the
    /// next step; after the last one `stopped` ends every later dispatch.
    State {
        gbest_fit: f64,
        /// Iterations without improvement of the global best (x = x0 + k x_step).
        k: u32,
        /// Evaluations of the current step's swarm, the initial one included.
        iterations: u32,
        /// 1: the table's last step has stopped; every stage returns at once.
        stopped: u32,
        /// Index of the particle that holds the global best.
        best: u32,
        /// The step of the table being run, and the table's length.
        slot: u32,
        n_slots: u32,
        /// 1: the next iteration initialises step `slot` (swarm_init runs, position_update not).
        init_pending: u32,
        /// Evaluations of all finished steps of the table.
        frame_iterations: u32,
        gbest: [f32; MAX_DOFS],
        /// The running estimate: the table's start, each finished step's DOFs replaced by its best.
        estimate: [f32; MAX_DOFS],
    }
}

gpu_struct! {
    /// One camera as the rasteriser projects through it (see `camera::Projector`).
    CameraGpu {
        /// World-to-camera rotation, column-major.
        rot0: f32, rot1: f32, rot2: f32, rot3: f32, rot4: f32, rot5: f32, rot6: f32, rot7: f32, rot8: f32,
        tx: f32, ty: f32, tz: f32,
        fx: f32, fy: f32, cx: f32, cy: f32, skew: f32,
        d0: f32, d1: f32, d2: f32, d3: f32, d4: f32,
        fisheye: u32,
        width: u32,
        height: u32,
        words_per_row: u32,
        /// Offset of this view's observed bitmask in `observed` (and of its model mask in a
        /// particle's slice of `masks`), in words.
        mask_offset: u32,
        /// Observed silhouette pixels (|O|; 0 where the subject is not in this view).
        z: u32,
        /// This frame's keypoints of this view (`keypoints[view * MAX_VIEW_KEYPOINTS ..]`), and
        /// the squared distance at which one counts half (`keypoints::ViewKeypoints`).
        n_kp: u32,
        kp_s2: f32,
        /// The view's weight in this frame's fitness (`pso::fitness::view_weight`).
        weight: f32,
    }
}

gpu_struct! {
    /// One 2-D keypoint of one view (`keypoints::Point`).
    KeypointGpu {
        a: u32,
        b: u32,
        mirror: u32,
        x: f32,
        y: f32,
        w: f32,
    }
}

/// The storage buffers, by binding number. One descriptor set holds them all; every pipeline
/// uses the same layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BindingDecl {
    pub binding: u32,
    pub name: &'static str,
    /// GLSL element type; `array` buffers are runtime arrays of it, others hold one value.
    pub ty: &'static str,
    pub array: bool,
}

macro_rules! bindings {
    ($module:ident, $table:ident; $($konst:ident = $n:literal : $name:literal $ty:literal $array:literal),* $(,)?) => {
        pub mod $module { $(pub const $konst: u32 = $n;)* }
        pub const $table: &[BindingDecl] = &[$(BindingDecl { binding: $n, name: $name, ty: $ty, array: $array }),*];
    };
}

bindings! { binding, BINDINGS;
    PARAMS = 0: "params" "Params" false,
    STEPS = 1: "steps" "Step" true,
    STATE = 2: "state" "State" false,
    W_TABLES = 3: "w_tables" "float" true,
    POS = 4: "pos" "float" true,
    VEL = 5: "vel" "float" true,
    PBEST = 6: "pbest" "float" true,
    FIT = 7: "fit" "double" true,
    PBEST_FIT = 8: "pbest_fit" "double" true,
    RNG = 9: "rng" "uint" true,
    CAGE_LOCAL = 10: "cage_local" "vec4" true,
    CAGE_JOINT = 11: "cage_joint" "uint" true,
    STENCIL_OFFSETS = 12: "stencil_offsets" "uint" true,
    STENCIL_ENTRIES = 13: "stencil_entries" "uvec2" true,
    FACES = 14: "faces" "uvec4" true,
    CAMERAS = 15: "cameras" "CameraGpu" true,
    OBSERVED = 16: "observed" "uint" true,
    CAGE = 17: "cage" "vec4" true,
    REFINED = 18: "refined" "vec4" true,
    SNAPPED = 19: "snapped" "ivec2" true,
    COUNTS = 20: "counts" "uvec2" true,
    MASKS = 21: "masks" "uint" true,
    KEYPOINTS = 22: "keypoints" "KeypointGpu" true,
    KP_TERMS = 23: "kp_terms" "float" true,
}

/// The GLSL header every shader includes: extensions, constants, structs and buffers.
pub fn glsl_header() -> String {
    let mut s = String::from("// Generated by build.rs from src/vulkan/abi.rs. Do not edit.\n");
    s += "#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require\n";
    for (name, v) in [
        ("MAX_DOFS", MAX_DOFS as i64),
        ("NUM_JOINTS", NUM_JOINTS as i64),
        ("MAX_JOINT_DEPTH", MAX_JOINT_DEPTH as i64),
        ("JOINT_OFFSET_FLOATS", JOINT_OFFSET_FLOATS as i64),
        ("JOINT_FRAME_FLOATS", JOINT_FRAME_FLOATS as i64),
        ("JOINT_DOF_SLOTS", JOINT_DOF_SLOTS as i64),
        ("BASIS_FLOATS", BASIS_FLOATS as i64),
        ("WG_SIZE", WG_SIZE as i64),
        ("BEST_WG_SIZE", BEST_WG_SIZE as i64),
        ("PROJECT_WG_SIZE", PROJECT_WG_SIZE as i64),
        ("SUBDIVIDE_WG_SIZE", SUBDIVIDE_WG_SIZE as i64),
        ("FITNESS_WG_SIZE", FITNESS_WG_SIZE as i64),
        ("MAX_ENGINE_VIEWS", MAX_ENGINE_VIEWS as i64),
        ("MAX_CAGE_VERTICES", MAX_CAGE_VERTICES as i64),
        ("RASTER_VERTS_ID", RASTER_VERTS_ID as i64),
        ("RASTER_QUEUE_ID", RASTER_QUEUE_ID as i64),
        ("RASTER_WG_SIZE", RASTER_WG_SIZE as i64),
        ("RASTER_WG_ID", RASTER_WG_ID as i64),
        ("RASTER_BAND_WORDS", RASTER_BAND_WORDS as i64),
        ("RASTER_BAND_WORDS_ID", RASTER_BAND_WORDS_ID as i64),
        ("SUBPIXEL_BITS", SUBPIXEL_BITS as i64),
        ("MT_WORDS", MT_WORDS as i64),
        ("MAX_VIEW_KEYPOINTS", MAX_VIEW_KEYPOINTS as i64),
        ("FITNESS_OVERLAP", FITNESS_OVERLAP as i64),
        ("FITNESS_DICE", FITNESS_DICE as i64),
        ("FITNESS_IOU", FITNESS_IOU as i64),
        ("NO_DOF", NO_DOF as i64),
    ] {
        s += &format!("#define {name} {v}\n");
    }
    // Unsigned, as the generator's indices are.
    s += &format!("#define MT_STATE_WORDS {}u\n", crate::shared::MT_STATE_WORDS);
    // The joints a carried step holds in the world (`shared::CARRIED`).
    let carried: Vec<String> = crate::shared::CARRIED.iter().map(|j| format!("{j}u")).collect();
    s += &format!("const uint CARRIED[{}] = uint[]({});\n", carried.len(), carried.join(", "));
    // i32::MIN has no literal form in GLSL.
    const _: () = assert!(UNPROJECTED == -2147483647 - 1);
    s += "#define UNPROJECTED (-2147483647 - 1)\n";
    for decl in [Params::GLSL, Step::GLSL, State::GLSL, CameraGpu::GLSL, KeypointGpu::GLSL] {
        s += decl;
    }
    s + &buffer_declarations(BINDINGS, &[])
}

/// The GLSL declarations of a table of storage buffers, set 0, those named in `coherent` so
/// qualified: where a stage reads what other invocations of the same dispatch write (the
/// segmentation's union-find labels). Nowhere else, as it keeps reads out of the GPU's caches.
fn buffer_declarations(table: &[BindingDecl], coherent: &[&str]) -> String {
    let mut s = String::new();
    for b in table {
        let block = format!("Buf_{}", b.name);
        let (ty, name) = (b.ty, b.name);
        let member = if b.array { format!("{ty} {name}[]") } else { format!("{ty} {name}") };
        let qualifier = if coherent.contains(&name) { "coherent " } else { "" };
        s += &format!("layout(std430, set = 0, binding = {}) {qualifier}buffer {block} {{ {member}; }};\n", b.binding);
    }
    s
}

// ---- Segmentation (`vulkan::segment`): its own buffers, layout and push constants. ----

/// Invocations per workgroup of the segmentation stages (one word of 32 pixels, or one pixel,
/// each).
pub const SEG_WG_SIZE: u32 = 64;
/// Bins of the person's colour histogram (`segment::colours`, 16 per channel).
pub const SEG_HIST_BINS: u32 = 16 * 16 * 16;
/// `hist[SEG_HIST_SURE]`: his sure pixels; `hist[SEG_HIST_TOTAL]`: the smoothed histogram's sum.
pub const SEG_HIST_SURE: u32 = SEG_HIST_BINS;
pub const SEG_HIST_TOTAL: u32 = SEG_HIST_BINS + 1;
/// A pixel outside what is being labelled.
pub const SEG_NO_LABEL: u32 = u32::MAX;
/// `root_flags` bits: the component reaches into his area; the background component reaches the
/// filled box's edge (not a hole).
pub const SEG_NEAR: u32 = 1;
pub const SEG_OPEN: u32 = 2;

/// The bit planes of `planes`, each one frame's bitmask (`SegParams::plane_words`): what the
/// difference found, the morphology's intermediate and its two results in turn, the filled mask,
/// the silhouette, and the person's area, band and mask as the host drew them.
pub mod plane {
    pub const RAW: u32 = 0;
    pub const TMP: u32 = 1;
    pub const A: u32 = 2;
    pub const B: u32 = 3;
    pub const FILLED: u32 = 4;
    pub const OUT: u32 = 5;
    pub const HIS: u32 = 6;
    pub const NEAR: u32 = 7;
    pub const PERSON_MASK: u32 = 8;
    pub const COUNT: u32 = 9;
}

/// Push-constant `mode`s: difference's two passes, morph's two directions (or'd with
/// `SEG_MORPH_ALL` for erosion), label's three steps, keep's three.
pub const SEG_DIFFERENCE_SURE: u32 = 0;
pub const SEG_DIFFERENCE_COLOURS: u32 = 1;
pub const SEG_MORPH_ROWS: u32 = 0;
pub const SEG_MORPH_COLUMNS: u32 = 1;
pub const SEG_MORPH_ALL: u32 = 2;
pub const SEG_LABEL_INIT: u32 = 0;
pub const SEG_LABEL_MERGE: u32 = 1;
pub const SEG_LABEL_ROOTS: u32 = 2;
pub const SEG_KEEP_FILL: u32 = 0;
pub const SEG_KEEP_LARGEST: u32 = 1;
pub const SEG_KEEP_KEEP: u32 = 2;
/// `SegParams::combine`: the silhouette as kept, cut to the person's mask, or joined to it.
pub const SEG_COMBINE_NONE: u32 = 0;
pub const SEG_COMBINE_WITHIN: u32 = 1;
pub const SEG_COMBINE_UNION: u32 = 2;

gpu_struct! {
    /// One camera's frame as the segmentation stages see it: its size, this frame's lighting gain
    /// and person box, and `SegmentConfig`'s thresholds.
    SegParams {
        width: u32,
        height: u32,
        stride: u32,
        plane_words: u32,
        gain: f32,
        threshold: f32,
        sigmas: f32,
        shadow: f32,
        person_threshold: f32,
        person_colours: f32,
        noise_per_threshold: f32,
        min_component: f32,
        min_sure: u32,
        /// 1: the person's area and band planes hold this frame's (keypoints saw him).
        has_person: u32,
        /// The box whose holes are filled (his area's, one pixel wider), `box_w` 0 for none.
        box_x0: u32,
        box_y0: u32,
        box_w: u32,
        box_h: u32,
        combine: u32,
    }
}

gpu_struct! {
    /// What the segmentation leaves besides the silhouette: the largest component's area (of
    /// all, and of those reaching into his area), whether any reaches it, and the silhouette's
    /// count and box. The box's low corner is kept as `width - 1 - x` maximised, so that every
    /// field starts at zero.
    SegSummary {
        largest_all: u32,
        largest_near: u32,
        any_near: u32,
        count: u32,
        x0_flipped: u32,
        y0_flipped: u32,
        x1: u32,
        y1: u32,
        any: u32,
    }
}

gpu_struct! {
    /// Each dispatch's push constants: the planes it reads and writes, its `mode`, and `arg`:
    /// morph's radius, label's region (1: the box whose holes are filled).
    SegPush {
        src: u32,
        dst: u32,
        mode: u32,
        arg: u32,
    }
}

bindings! { seg_binding, SEG_BINDINGS;
    PARAMS = 0: "seg" "SegParams" false,
    RGB = 1: "rgb" "uint" true,
    BG_MEAN = 2: "bg_mean" "float" true,
    BG_SPREAD = 3: "bg_spread" "float" true,
    PLANES = 4: "planes" "uint" true,
    HIST = 5: "hist" "uint" true,
    LABELS = 6: "labels" "uint" true,
    AREAS = 7: "areas" "uint" true,
    ROOT_FLAGS = 8: "root_flags" "uint" true,
    SUMMARY = 9: "summary" "SegSummary" false,
}

/// The GLSL header of the segmentation stages (`segment_*.comp`).
pub fn segment_glsl_header() -> String {
    let mut s = String::from("// Generated by build.rs from src/vulkan/abi.rs. Do not edit.\n");
    for (name, v) in [
        ("SEG_WG_SIZE", SEG_WG_SIZE),
        ("SEG_HIST_BINS", SEG_HIST_BINS),
        ("SEG_HIST_SURE", SEG_HIST_SURE),
        ("SEG_HIST_TOTAL", SEG_HIST_TOTAL),
        ("SEG_NO_LABEL", SEG_NO_LABEL),
        ("SEG_NEAR", SEG_NEAR),
        ("SEG_OPEN", SEG_OPEN),
        ("PLANE_RAW", plane::RAW),
        ("PLANE_HIS", plane::HIS),
        ("PLANE_NEAR", plane::NEAR),
        ("PLANE_PERSON_MASK", plane::PERSON_MASK),
        ("PLANE_OUT", plane::OUT),
        ("SEG_DIFFERENCE_SURE", SEG_DIFFERENCE_SURE),
        ("SEG_DIFFERENCE_COLOURS", SEG_DIFFERENCE_COLOURS),
        ("SEG_MORPH_ROWS", SEG_MORPH_ROWS),
        ("SEG_MORPH_COLUMNS", SEG_MORPH_COLUMNS),
        ("SEG_MORPH_ALL", SEG_MORPH_ALL),
        ("SEG_LABEL_INIT", SEG_LABEL_INIT),
        ("SEG_LABEL_MERGE", SEG_LABEL_MERGE),
        ("SEG_LABEL_ROOTS", SEG_LABEL_ROOTS),
        ("SEG_KEEP_FILL", SEG_KEEP_FILL),
        ("SEG_KEEP_LARGEST", SEG_KEEP_LARGEST),
        ("SEG_KEEP_KEEP", SEG_KEEP_KEEP),
        ("SEG_COMBINE_WITHIN", SEG_COMBINE_WITHIN),
        ("SEG_COMBINE_UNION", SEG_COMBINE_UNION),
    ] {
        s += &format!("#define {name} {v}u\n");
    }
    for decl in [SegParams::GLSL, SegSummary::GLSL, SegPush::GLSL] {
        s += decl;
    }
    s += "layout(push_constant) uniform Push { SegPush pc; };\n";
    s + &buffer_declarations(SEG_BINDINGS, &["labels"])
}
