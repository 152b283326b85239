//! The body model: skeleton (joints, DOFs, forward kinematics), body dimensions, and the skin (a
//! quad cage refined by Catmull-Clark subdivision into a fixed stencil table).

pub mod basis;
pub mod cage;
pub mod dims;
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
    /// Refined triangles (each refined quad split in two), counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl BodyModel {
    pub fn new(dims: BodyDims, levels: u32) -> BodyModel {
        let cage = Cage::body(&dims);
        let refined = subdiv::refine(&cage.mesh(), levels).expect("the built-in cage is a closed manifold");
        let triangles = refined.mesh.faces.iter().flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]).collect();
        BodyModel { skeleton: Skeleton::new(dims), cage, levels, stencil: refined.stencil, triangles }
    }
    pub fn num_refined_vertices(&self) -> usize {
        self.stencil.num_rows()
    }
}
