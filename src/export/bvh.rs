//! BVH of tracked poses: the skeleton's 21 joints under their own names, rest pose = the T-pose
//! (all rotations zero), Y up, centimetres, ZXY Euler angles in degrees (Blender's importer reads
//! these as they are). Joints without children end in an End Site a quarter of their bone long.

use super::TO_Y_UP;
use crate::body::skeleton::{euler_angles, Pose, JOINT_NAMES, NUM_JOINTS, PARENT};
use crate::body::Skeleton;
use std::fmt::Write;

fn children(j: usize) -> impl Iterator<Item = usize> {
    (0..NUM_JOINTS).filter(move |&c| PARENT[c] == j)
}

fn write_joint(s: &mut String, skel: &Skeleton, j: usize, depth: usize) {
    let pad = "  ".repeat(depth);
    let o = TO_Y_UP * skel.offsets[j] * 100.0;
    let kind = if j == 0 { "ROOT" } else { "JOINT" };
    let _ = writeln!(s, "{pad}{kind} {}\n{pad}{{\n{pad}  OFFSET {:.4} {:.4} {:.4}", JOINT_NAMES[j], o.x, o.y, o.z);
    if j == 0 {
        let _ = writeln!(s, "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation");
    } else {
        let _ = writeln!(s, "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation");
    }
    let mut any = false;
    for c in children(j) {
        write_joint(s, skel, c, depth + 1);
        any = true;
    }
    if !any {
        let e = o * 0.25;
        let _ = writeln!(s, "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {:.4} {:.4} {:.4}\n{pad}  }}", e.x, e.y, e.z);
    }
    let _ = writeln!(s, "{pad}}}");
}

/// The channel values of one frame, in the hierarchy's order (joints are numbered depth-first).
pub fn frame_channels(skel: &Skeleton, pose: &Pose) -> Vec<f32> {
    let local = skel.local_rotations(pose);
    let mut v = Vec::with_capacity(6 + 3 * NUM_JOINTS);
    let root = TO_Y_UP * glam::Vec3::new(pose[0], pose[1], pose[2]) * 100.0;
    v.extend(root.to_array());
    for r in local {
        // The same rotation seen in the Y-up frame; E = Rz(z) Rx(x) Ry(y) is the ZXY order.
        let (x, y, z) = euler_angles(TO_Y_UP * r * TO_Y_UP.transpose());
        v.extend([z.to_degrees(), x.to_degrees(), y.to_degrees()]);
    }
    v
}

/// The whole file.
pub fn to_bvh(skel: &Skeleton, poses: &[Pose], fps: f64) -> String {
    let mut s = String::from("HIERARCHY\n");
    write_joint(&mut s, skel, 0, 0);
    let _ = writeln!(s, "MOTION\nFrames: {}\nFrame Time: {:.6}", poses.len(), 1.0 / fps);
    for p in poses {
        let line: Vec<String> = frame_channels(skel, p).iter().map(|x| format!("{x:.4}")).collect();
        let _ = writeln!(s, "{}", line.join(" "));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::t_pose;
    use crate::body::BodyDims;
    use crate::export::y_up;
    use crate::synth::bvh::Bvh;
    use crate::synth::{motion_poses, SynthConfig};

    #[test]
    fn round_trip_through_the_parser_gives_the_joints_back() {
        let skel = Skeleton::new(BodyDims::default());
        let mut poses = motion_poses(&SynthConfig { frames: Some(0..12), ..SynthConfig::default() }).unwrap();
        poses.push(t_pose(&skel.dims));
        let text = to_bvh(&skel, &poses, 25.0);
        let b = Bvh::parse(&text, "motion.bvh".as_ref()).unwrap();
        assert_eq!(b.frames.len(), poses.len());
        assert!((b.frame_time - 0.04).abs() < 1e-9);
        let names: Vec<&str> = b.joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, JOINT_NAMES.to_vec());
        let mut worst = 0f64;
        for (f, p) in poses.iter().enumerate() {
            let (got, ends) = b.positions(f);
            assert_eq!(ends.len(), 5, "head top, two wrists, two ankles");
            for (g, want) in got.iter().zip(skel.joints(p)) {
                let w = y_up(want).as_dvec3() * 100.0;
                worst = worst.max((*g - w).length());
            }
        }
        // Written to 1e-4 cm and 1e-4 degree: the joints come back within a thousandth of a cm.
        assert!(worst < 1e-3, "worst joint {worst} cm off");
    }
}
