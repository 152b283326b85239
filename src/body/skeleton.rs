//! The 21-joint skeleton of the paper, its 32 degrees of freedom with anatomical bounds, and
//! forward kinematics.
//!
//! World frame: Z up, metres. The body frame at rest faces +X with its left side at +Y. The rest
//! pose is a T-pose and every joint's rest frame is aligned with the world, so a rest offset is a
//! plain vector. A joint with DOFs rotates by `F E(alpha, beta, gamma) F^T`, where
//! `E = Rz(gamma) Rx(alpha) Ry(beta)` and `F` is a fixed frame whose Y axis runs along the bone to
//! the child: beta twists the bone about itself, alpha and gamma swing it. Each frame puts the
//! swing's singular directions where the limb rarely points. Right-side joints use the left frame
//! mirrored in Y, so one DOF value means the same motion on both sides and shares its bounds.

use super::dims::BodyDims;
use glam::{Mat3, Vec3};

pub use crate::shared::{NUM_DOFS, NUM_JOINTS};

/// A pose: the 32 DOF values (metres for the root position, radians for the rest).
pub type Pose = [f32; NUM_DOFS];

/// Joint names, indexed as in the paper.
pub const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "root",
    "torso",
    "neck",
    "head",
    "head_top",
    "l_clavicle",
    "l_shoulder",
    "l_elbow",
    "l_wrist",
    "r_clavicle",
    "r_shoulder",
    "r_elbow",
    "r_wrist",
    "l_hip_root",
    "l_hip",
    "l_knee",
    "l_ankle",
    "r_hip_root",
    "r_hip",
    "r_knee",
    "r_ankle",
];

/// Parent of each joint (`usize::MAX` for the root).
pub const PARENT: [usize; NUM_JOINTS] = [usize::MAX, 0, 1, 2, 3, 1, 5, 6, 7, 1, 9, 10, 11, 1, 13, 14, 15, 1, 17, 18, 19];

/// The 16 joints of the paper's Table 3 (root, torso, head top and hip roots left out: the first two
/// coincide with the pelvis and the others are not anatomical landmarks).
pub const TABLE3_JOINTS: [usize; 16] = [2, 3, 5, 6, 7, 8, 9, 10, 11, 12, 14, 15, 16, 18, 19, 20];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Centre,
    Left,
    Right,
}

/// Which parameter of a joint a DOF drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// Root translation along world X, Y, Z.
    Translate(usize),
    Alpha,
    Beta,
    Gamma,
}

/// One degree of freedom.
#[derive(Debug, Clone, Copy)]
pub struct Dof {
    pub name: &'static str,
    pub joint: usize,
    pub param: Param,
    /// Anatomical bounds (radians; metres for the root).
    pub lo: f32,
    pub hi: f32,
    /// Half-width of the search around the previous frame's estimate on later frames (the expected
    /// motion in one frame at 25 fps and a bit more).
    pub spread: f32,
}

const D: f32 = std::f32::consts::PI / 180.0;
const fn dof(name: &'static str, joint: usize, param: Param, lo_deg: f32, hi_deg: f32, spread_deg: f32) -> Dof {
    Dof { name, joint, param, lo: lo_deg * D, hi: hi_deg * D, spread: spread_deg * D }
}

/// The 32 DOFs of the paper's Table 1 in the order of the pose vector.
pub const DOFS: [Dof; NUM_DOFS] = [
    Dof { name: "root_x", joint: 0, param: Param::Translate(0), lo: -10.0, hi: 10.0, spread: 0.10 },
    Dof { name: "root_y", joint: 0, param: Param::Translate(1), lo: -10.0, hi: 10.0, spread: 0.10 },
    Dof { name: "root_z", joint: 0, param: Param::Translate(2), lo: 0.0, hi: 3.0, spread: 0.08 },
    // Trunk: alpha leans sideways, beta turns about the trunk's axis (unwrapped over turns), gamma
    // leans forward (negative) and back.
    dof("torso_alpha", 1, Param::Alpha, -80.0, 80.0, 10.0),
    dof("torso_beta", 1, Param::Beta, -1440.0, 1440.0, 15.0),
    dof("torso_gamma", 1, Param::Gamma, -180.0, 180.0, 10.0),
    // Head: alpha tilts sideways, gamma nods (positive back).
    dof("neck_alpha", 2, Param::Alpha, -45.0, 45.0, 15.0),
    dof("neck_gamma", 2, Param::Gamma, -60.0, 45.0, 15.0),
    // Clavicle: alpha moves the shoulder back (positive) and forward, gamma down and up.
    dof("l_clavicle_alpha", 5, Param::Alpha, -20.0, 20.0, 5.0),
    dof("l_clavicle_gamma", 5, Param::Gamma, -30.0, 15.0, 5.0),
    // Shoulder: from the T-pose, alpha swings the arm back (positive), gamma lowers it (90 = at
    // the side), beta twists it.
    dof("l_shoulder_alpha", 6, Param::Alpha, -100.0, 75.0, 20.0),
    dof("l_shoulder_beta", 6, Param::Beta, -120.0, 120.0, 20.0),
    dof("l_shoulder_gamma", 6, Param::Gamma, -110.0, 135.0, 20.0),
    // Elbow: flexion.
    dof("l_elbow_gamma", 7, Param::Gamma, 0.0, 150.0, 20.0),
    dof("r_clavicle_alpha", 9, Param::Alpha, -20.0, 20.0, 5.0),
    dof("r_clavicle_gamma", 9, Param::Gamma, -30.0, 15.0, 5.0),
    dof("r_shoulder_alpha", 10, Param::Alpha, -100.0, 75.0, 20.0),
    dof("r_shoulder_beta", 10, Param::Beta, -120.0, 120.0, 20.0),
    dof("r_shoulder_gamma", 10, Param::Gamma, -110.0, 135.0, 20.0),
    dof("r_elbow_gamma", 11, Param::Gamma, 0.0, 150.0, 20.0),
    // Hip root: alpha moves the hip forward/back, gamma hikes it.
    dof("l_hip_root_alpha", 13, Param::Alpha, -15.0, 15.0, 4.0),
    dof("l_hip_root_gamma", 13, Param::Gamma, -15.0, 15.0, 4.0),
    // Hip: alpha abducts, beta twists, gamma extends (positive, leg back) and flexes (negative).
    dof("l_hip_alpha", 14, Param::Alpha, -40.0, 80.0, 15.0),
    dof("l_hip_beta", 14, Param::Beta, -70.0, 70.0, 15.0),
    dof("l_hip_gamma", 14, Param::Gamma, -130.0, 45.0, 15.0),
    // Knee: flexion.
    dof("l_knee_gamma", 15, Param::Gamma, 0.0, 155.0, 20.0),
    dof("r_hip_root_alpha", 17, Param::Alpha, -15.0, 15.0, 4.0),
    dof("r_hip_root_gamma", 17, Param::Gamma, -15.0, 15.0, 4.0),
    dof("r_hip_alpha", 18, Param::Alpha, -40.0, 80.0, 15.0),
    dof("r_hip_beta", 18, Param::Beta, -70.0, 70.0, 15.0),
    dof("r_hip_gamma", 18, Param::Gamma, -130.0, 45.0, 15.0),
    dof("r_knee_gamma", 19, Param::Gamma, 0.0, 155.0, 20.0),
];

/// Index of a DOF by name.
pub fn dof_index(name: &str) -> Option<usize> {
    DOFS.iter().position(|d| d.name == name)
}

/// Side of each joint.
pub fn side(joint: usize) -> Side {
    match joint {
        5..=8 | 13..=16 => Side::Left,
        9..=12 | 17..=20 => Side::Right,
        _ => Side::Centre,
    }
}

/// Reflection in the body's sagittal plane (world Y).
pub const MIRROR: Mat3 = Mat3::from_cols(Vec3::X, Vec3::NEG_Y, Vec3::Z);

/// The DOF frame `F` of a joint (columns: the local X, Y, Z axes in rest coordinates); for the
/// right side the left frame mirrored (an improper matrix, see the module docs).
pub fn dof_frame(joint: usize) -> Mat3 {
    let left = match joint {
        // Trunk and neck: Y up the spine; the swing's poles lie sideways (lying on one side).
        0..=4 => Mat3::from_cols(Vec3::X, Vec3::Z, Vec3::NEG_Y),
        // Clavicle, shoulder, hip root: Y out to the side; poles point forward and back.
        5 | 6 | 9 | 10 | 13 | 17 => Mat3::from_cols(Vec3::Z, Vec3::Y, Vec3::NEG_X),
        // Elbow: hinge about -Z at rest, so flexion brings the forearm forward.
        7 | 8 | 11 | 12 => Mat3::from_cols(Vec3::NEG_X, Vec3::Y, Vec3::NEG_Z),
        // Hip and knee: Y down the leg, hinge about +Y (left), so flexion takes the shank back;
        // the poles lie sideways (leg horizontal to the side).
        _ => Mat3::from_cols(Vec3::X, Vec3::NEG_Z, Vec3::Y),
    };
    if side(joint) == Side::Right {
        MIRROR * left
    } else {
        left
    }
}

/// `E = Rz(gamma) Rx(alpha) Ry(beta)`.
pub fn euler(alpha: f32, beta: f32, gamma: f32) -> Mat3 {
    Mat3::from_rotation_z(gamma) * Mat3::from_rotation_x(alpha) * Mat3::from_rotation_y(beta)
}

/// Inverse of [`euler`]: `(alpha, beta, gamma)` with alpha in [-pi/2, pi/2].
pub fn euler_angles(e: Mat3) -> (f32, f32, f32) {
    // Row r, column c of a column-major glam matrix is e.col(c)[r].
    let m = |r: usize, c: usize| e.col(c)[r];
    let alpha = m(2, 1).clamp(-1.0, 1.0).asin();
    let beta = (-m(2, 0)).atan2(m(2, 2));
    let gamma = (-m(0, 1)).atan2(m(1, 1));
    (alpha, beta, gamma)
}

/// Each joint's (alpha, beta, gamma) in `pose`, 0 where the joint has no such DOF.
pub fn joint_angles(pose: &Pose) -> [[f32; 3]; NUM_JOINTS] {
    let mut abg = [[0.0f32; 3]; NUM_JOINTS];
    for (d, v) in DOFS.iter().zip(pose) {
        match d.param {
            Param::Translate(_) => {}
            Param::Alpha => abg[d.joint][0] = *v,
            Param::Beta => abg[d.joint][1] = *v,
            Param::Gamma => abg[d.joint][2] = *v,
        }
    }
    abg
}

/// Rest offsets of each joint from its parent, in rest (world-aligned) coordinates.
pub fn rest_offsets(d: &BodyDims) -> [Vec3; NUM_JOINTS] {
    let mut o = [Vec3::ZERO; NUM_JOINTS];
    o[2] = Vec3::new(0.0, 0.0, d.torso_length);
    o[3] = Vec3::new(0.0, 0.0, d.neck_length);
    o[4] = Vec3::new(0.0, 0.0, d.head_top);
    // Clavicle roots sit just below the neck base, the shoulders straight out from them.
    o[5] = Vec3::new(0.0, 0.02, d.torso_length - 0.03);
    o[6] = Vec3::new(0.0, d.clavicle, 0.0);
    o[7] = Vec3::new(0.0, d.upper_arm, 0.0);
    o[8] = Vec3::new(0.0, d.forearm, 0.0);
    o[13] = Vec3::new(0.0, 0.0, -d.hip_drop);
    o[14] = Vec3::new(0.0, d.hip_half_width, 0.0);
    o[15] = Vec3::new(0.0, 0.0, -d.thigh);
    o[16] = Vec3::new(0.0, 0.0, -d.shank);
    for (l, r) in [(5, 9), (6, 10), (7, 11), (8, 12), (13, 17), (14, 18), (15, 19), (16, 20)] {
        o[r] = MIRROR * o[l];
    }
    o
}

/// The T-pose standing on the floor at the world origin, facing +X.
pub fn t_pose(d: &BodyDims) -> Pose {
    let mut p = [0.0; NUM_DOFS];
    p[2] = d.root_height();
    p
}

/// A joint's placement in the world: `world = rot * local + pos`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    pub rot: Mat3,
    pub pos: Vec3,
}

impl Transform {
    pub const IDENTITY: Transform = Transform { rot: Mat3::IDENTITY, pos: Vec3::ZERO };
    #[inline]
    pub fn apply(&self, v: Vec3) -> Vec3 {
        self.rot * v + self.pos
    }
}

/// The skeleton of one body: rest offsets and per-joint DOF frames, precomputed.
#[derive(Debug, Clone)]
pub struct Skeleton {
    pub dims: BodyDims,
    pub offsets: [Vec3; NUM_JOINTS],
    pub frames: [Mat3; NUM_JOINTS],
}

impl Skeleton {
    pub fn new(dims: BodyDims) -> Skeleton {
        Skeleton { dims, offsets: rest_offsets(&dims), frames: std::array::from_fn(dof_frame) }
    }

    /// The local rotation of each joint for `pose`, relative to its parent.
    pub fn local_rotations(&self, pose: &Pose) -> [Mat3; NUM_JOINTS] {
        let abg = joint_angles(pose);
        std::array::from_fn(|j| {
            let [a, b, g] = abg[j];
            if a == 0.0 && b == 0.0 && g == 0.0 {
                Mat3::IDENTITY
            } else {
                let f = self.frames[j];
                f * euler(a, b, g) * f.transpose()
            }
        })
    }

    /// Forward kinematics: every joint's world transform for `pose`.
    pub fn forward(&self, pose: &Pose) -> [Transform; NUM_JOINTS] {
        self.forward_in(pose, Mat3::IDENTITY)
    }

    /// Forward kinematics with the root turned by `basis` (see [`super::basis`]): the trunk's
    /// angles then turn from it.
    pub fn forward_in(&self, pose: &Pose, basis: Mat3) -> [Transform; NUM_JOINTS] {
        let local = self.local_rotations(pose);
        let mut g = [Transform::IDENTITY; NUM_JOINTS];
        g[0] = Transform { rot: basis * local[0], pos: Vec3::new(pose[0], pose[1], pose[2]) };
        // Parents come before children in the paper's numbering.
        for j in 1..NUM_JOINTS {
            let p = g[PARENT[j]];
            g[j] = Transform { rot: p.rot * local[j], pos: p.apply(self.offsets[j]) };
        }
        g
    }

    /// The 3-D position of every joint for `pose`.
    pub fn joints(&self, pose: &Pose) -> [Vec3; NUM_JOINTS] {
        self.forward(pose).map(|t| t.pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn dof_table_matches_the_paper() {
        let per_joint = |j| DOFS.iter().filter(|d| d.joint == j).count();
        assert_eq!(per_joint(0), 3);
        assert_eq!(per_joint(1), 3);
        assert_eq!(per_joint(2), 2);
        for j in [5, 9, 13, 17] {
            assert_eq!(per_joint(j), 2);
        }
        for j in [6, 10, 14, 18] {
            assert_eq!(per_joint(j), 3);
        }
        for j in [7, 11, 15, 19] {
            assert_eq!(per_joint(j), 1);
        }
        for d in DOFS {
            assert!(d.lo < d.hi && d.spread > 0.0, "{}", d.name);
        }
    }

    #[test]
    fn t_pose_joints_by_hand() {
        let d = BodyDims::default();
        let s = Skeleton::new(d);
        let j = s.joints(&t_pose(&d));
        assert!(close(j[0], Vec3::new(0.0, 0.0, 1.01)));
        assert!(close(j[4], Vec3::new(0.0, 0.0, 1.75)));
        // Left wrist straight out at +Y: clavicle root 0.02 + 0.17 + 0.29 + 0.26.
        assert!(close(j[8], Vec3::new(0.0, 0.74, 1.01 + 0.45)));
        assert!(close(j[12], Vec3::new(0.0, -0.74, 1.01 + 0.45)));
        assert!(close(j[16], Vec3::new(0.0, 0.09, 0.08)));
    }

    #[test]
    fn hand_worked_limb_poses() {
        let d = BodyDims::default();
        let s = Skeleton::new(d);
        let i = |n| dof_index(n).unwrap();
        let half = std::f32::consts::FRAC_PI_2;
        // Arms lowered to the sides: the wrist hangs below the shoulder.
        let mut p = t_pose(&d);
        p[i("l_shoulder_gamma")] = half;
        p[i("r_shoulder_gamma")] = half;
        let j = s.joints(&p);
        assert!(close(j[8], j[6] - Vec3::new(0.0, 0.0, 0.55)), "{:?} {:?}", j[8], j[6]);
        assert!(close(j[12], j[10] - Vec3::new(0.0, 0.0, 0.55)));
        // ...then the elbows flexed 90 degrees: the forearms point forward (+X).
        p[i("l_elbow_gamma")] = half;
        p[i("r_elbow_gamma")] = half;
        let j = s.joints(&p);
        assert!(close(j[8], j[7] + Vec3::new(0.26, 0.0, 0.0)), "{:?} {:?}", j[8], j[7]);
        assert!(close(j[12], j[11] + Vec3::new(0.26, 0.0, 0.0)));
        // Hips flexed 90 degrees (thighs forward), knees flexed 90 degrees (shanks down again).
        let mut p = t_pose(&d);
        for n in ["l_hip_gamma", "r_hip_gamma"] {
            p[i(n)] = -half;
        }
        for n in ["l_knee_gamma", "r_knee_gamma"] {
            p[i(n)] = half;
        }
        let j = s.joints(&p);
        assert!(close(j[15], j[14] + Vec3::new(0.44, 0.0, 0.0)), "{:?}", j[15] - j[14]);
        assert!(close(j[16], j[15] - Vec3::new(0.0, 0.0, 0.43)), "{:?}", j[16] - j[15]);
        // Abduction takes each leg to its own side.
        let mut p = t_pose(&d);
        p[i("l_hip_alpha")] = half;
        p[i("r_hip_alpha")] = half;
        let j = s.joints(&p);
        assert!(close(j[15], j[14] + Vec3::new(0.0, 0.44, 0.0)));
        assert!(close(j[19], j[18] - Vec3::new(0.0, 0.44, 0.0)));
        // A quarter turn of the trunk to the left: the left shoulder moves to -X.
        let mut p = t_pose(&d);
        p[i("torso_beta")] = half;
        let j = s.joints(&p);
        assert!(j[6].x < -0.15 && j[6].y.abs() < 1e-5, "{:?}", j[6]);
    }

    #[test]
    fn mirrored_dofs_give_mirrored_poses() {
        let d = BodyDims::default();
        let s = Skeleton::new(d);
        let mut p = t_pose(&d);
        for (k, v) in [0.3f32, -0.4, 0.7, 0.9, 0.2, 0.1].iter().enumerate() {
            let left = ["l_shoulder_alpha", "l_shoulder_beta", "l_shoulder_gamma", "l_elbow_gamma", "l_hip_gamma", "l_knee_gamma"][k];
            p[dof_index(left).unwrap()] = *v;
            p[dof_index(&left.replacen("l_", "r_", 1)).unwrap()] = *v;
        }
        let j = s.joints(&p);
        for (l, r) in [(8, 12), (7, 11), (16, 20), (15, 19)] {
            assert!(close(j[r], MIRROR * j[l]), "{l} {r}");
        }
    }

    #[test]
    fn euler_round_trip() {
        for &(a, b, g) in &[(0.3, -1.2, 2.0), (-1.0, 3.0, -0.5), (0.0, 0.0, 0.0)] {
            let (a2, b2, g2) = euler_angles(euler(a, b, g));
            assert!((a - a2).abs() < 1e-5 && (b - b2).abs() < 1e-5 && (g - g2).abs() < 1e-5);
        }
    }
}
