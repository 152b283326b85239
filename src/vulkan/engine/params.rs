//! What the shaders read of the model, the PSO settings and the cameras: `Params` and `CameraGpu`.

use super::super::abi::{self, CameraGpu, Params};
use super::sizing::Dims;
use crate::body::skeleton::{Param, DOFS, PARENT};
use crate::body::BodyModel;
use crate::camera::{Camera, NEAR};
use crate::pso::PsoConfig;
use crate::shared::GUARD_PX;

/// The skeleton, DOF table and sizes as the shaders read them.
pub fn params(model: &BodyModel, pso: &PsoConfig, d: &Dims, write_intermediates: bool) -> Params {
    let mut p: Params = bytemuck::Zeroable::zeroed();
    p.n_particles = d.particles;
    p.n_views = d.views;
    p.n_cage = d.cage;
    p.n_refined = d.refined;
    p.n_faces = d.faces;
    p.max_iterations = pso.max_iterations;
    p.fitness_kind = pso.fitness.code();
    p.mask_words = d.mask_words;
    p.write_intermediates = write_intermediates as u32;
    p.c1 = pso.c1;
    p.c2 = pso.c2;
    p.kp_weight = pso.keypoint_weight;
    p.near = NEAR;
    p.guard_px = GUARD_PX;
    let sk = &model.skeleton;
    for (j, &parent) in PARENT.iter().enumerate() {
        p.joint_parent[j] = if parent == usize::MAX { 0 } else { parent as u32 };
        // Parents come before children (`skeleton::PARENT`), so the parent's depth is known.
        p.joint_depth[j] = if parent == usize::MAX { 0 } else { p.joint_depth[parent] + 1 };
        p.joint_offset[3 * j..3 * j + 3].copy_from_slice(&sk.offsets[j].to_array());
        p.joint_frame[9 * j..9 * j + 9].copy_from_slice(&sk.frames[j].to_cols_array());
    }
    p.joint_dofs = [abi::NO_DOF; abi::JOINT_DOF_SLOTS];
    for (i, dof) in DOFS.iter().enumerate() {
        let angle = match dof.param {
            Param::Translate(_) => None,
            Param::Alpha => Some(0),
            Param::Beta => Some(1),
            Param::Gamma => Some(2),
        };
        if let Some(a) = angle {
            p.joint_dofs[3 * dof.joint + a] = i as u32;
        }
        p.dof_lo[i] = dof.lo;
        p.dof_hi[i] = dof.hi;
    }
    p
}

pub fn camera_gpu(c: &Camera, mask_offset: u32) -> CameraGpu {
    let pr = c.projector();
    let r = pr.rot.to_cols_array();
    CameraGpu {
        rot0: r[0],
        rot1: r[1],
        rot2: r[2],
        rot3: r[3],
        rot4: r[4],
        rot5: r[5],
        rot6: r[6],
        rot7: r[7],
        rot8: r[8],
        tx: pr.trans.x,
        ty: pr.trans.y,
        tz: pr.trans.z,
        fx: pr.f.x,
        fy: pr.f.y,
        cx: pr.c.x,
        cy: pr.c.y,
        skew: pr.skew,
        d0: pr.dist[0],
        d1: pr.dist[1],
        d2: pr.dist[2],
        d3: pr.dist[3],
        d4: pr.dist[4],
        fisheye: pr.fisheye as u32,
        width: c.width,
        height: c.height,
        words_per_row: c.width.div_ceil(32),
        mask_offset,
        z: 0,
        n_kp: 0,
        kp_s2: 1.0,
        weight: 1.0,
    }
}
