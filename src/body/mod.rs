//! The body model: skeleton (joints, DOFs, forward kinematics), body dimensions, and the skin (a
//! quad cage refined by Catmull-Clark subdivision into a fixed stencil table).

pub mod basis;
pub mod cage;
pub mod carry;
pub mod dims;
pub mod joints;
pub mod skeleton;
pub mod subdiv;

pub use cage::Cage;
pub use dims::BodyDims;
pub use skeleton::{Pose, Skeleton, JOINT_NAMES, NUM_DOFS, NUM_JOINTS};
pub use subdiv::{PolyMesh, Refined, Stencil};

/// Default subdivision level of the tracking model (chosen by measurement; see README, "Body model").
pub const DEFAULT_LEVELS: u32 = 1;

/// Everything needed to turn a pose into a refined surface: skeleton, cage, stencil, triangles.
#[derive(Debug, Clone)]
pub struct BodyModel {
    pub skeleton: Skeleton,
    pub cage: Cage,
    pub levels: u32,
    pub stencil: Stencil,
    /// Refined quads, counter-clockwise seen from outside; quad `[a, b, c, d]` is the triangles
    /// `[a, b, c]` and `[a, c, d]` (the GPU rasteriser takes a quad at a time).
    pub faces: Vec<[u32; 4]>,
    /// Refined triangles: each face split in two as above, face by face.
    pub triangles: Vec<[u32; 3]>,
}

impl BodyModel {
    pub fn new(dims: BodyDims, levels: u32) -> BodyModel {
        let cage = Cage::body(&dims);
        let refined = subdiv::refine(&cage.mesh(), levels).expect("the built-in cage is a closed manifold");
        // Catmull-Clark makes every face a quad; a triangle (a cage unrefined) repeats its last
        // vertex, so that its second triangle has no area and is culled.
        let faces: Vec<[u32; 4]> = refined.mesh.faces.iter().map(|f| [f[0], f[1], f[2], *f.get(3).unwrap_or(&f[2])]).collect();
        let triangles = faces.iter().flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]).collect();
        BodyModel { skeleton: Skeleton::new(dims), cage, levels, stencil: refined.stencil, faces, triangles }
    }
    pub fn num_refined_vertices(&self) -> usize {
        self.stencil.num_rows()
    }
}
