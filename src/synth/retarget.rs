//! Retargeting a BVH clip onto our skeleton. Our body has other proportions than the clip's, so
//! bone *directions* are matched, not positions: the trunk's orientation from the hips and the neck,
//! each limb's swing from its upper bone, its twist and hinge angle from its lower bone. Clavicles and
//! hip roots stay at rest (clips rarely carry them). Angles are unwrapped over time, then clamped to
//! the anatomical bounds.

use super::bvh::Bvh;
use crate::body::skeleton::{dof_index, euler, euler_angles, Pose, Skeleton, DOFS, NUM_DOFS, PARENT};
use crate::error::{Error, Result};
use glam::{DVec3, Mat3, Vec3};
use std::f32::consts::TAU;
use std::path::Path;

/// Indices of the clip joints we read.
struct Map {
    hips: usize,
    neck: usize,
    head_top: Point,
    limbs: [[Point; 3]; 4], // left arm, right arm, left leg, right leg: root, middle, end
}

/// A point of the clip: a joint, or the End Site of one.
#[derive(Clone, Copy)]
enum Point {
    Joint(usize),
    End(usize),
}

fn first_child(b: &Bvh, j: usize) -> Option<usize> {
    b.joints.iter().position(|c| c.parent == Some(j))
}

fn find_map(b: &Bvh, path: &Path) -> Result<Map> {
    let need = |names: &[&str], what: &str| {
        b.find(names).ok_or_else(|| Error::invalid(path, format!("no {what} joint (looked for {})", names.join(", "))))
    };
    let end_of = |j: usize| -> Result<Point> {
        match first_child(b, j) {
            Some(c) => Ok(Point::Joint(c)),
            None if b.joints[j].end_site.is_some() => Ok(Point::End(j)),
            None => Err(Error::invalid(path, format!("joint `{}` has neither a child nor an End Site", b.joints[j].name))),
        }
    };
    let hips = need(&["Hips", "Hip", "Pelvis", "Root"], "hips")?;
    let neck = need(&["Neck", "Neck1", "Spine3", "UpperChest"], "neck")?;
    let head_top = match b.find(&["Head"]) {
        Some(h) => end_of(h)?,
        None => end_of(neck)?,
    };
    let mut limbs = [[Point::Joint(0); 3]; 4];
    for (i, side) in ["Left", "Right"].iter().enumerate() {
        for (k, mids) in [["ForeArm", "Elbow", "LowArm"], ["Leg", "Knee", "Shin"]].iter().enumerate() {
            let names: Vec<String> = mids.iter().map(|m| format!("{side}{m}")).collect();
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let mid = need(&names, &format!("{} {}", side.to_lowercase(), if k == 0 { "elbow" } else { "knee" }))?;
            let root = b.joints[mid].parent.ok_or_else(|| Error::invalid(path, format!("`{}` has no parent", b.joints[mid].name)))?;
            limbs[k * 2 + i] = [Point::Joint(root), Point::Joint(mid), end_of(mid)?];
        }
    }
    Ok(Map { hips, neck, head_top, limbs })
}

/// BVH (Y up, centimetres, the clip's axes) to our world (Z up, metres): x stays, y -> z, z -> -y.
fn to_world(p: DVec3) -> Vec3 {
    Vec3::new(p.x as f32, -p.z as f32, p.y as f32) * 0.01
}

/// Swing angles (alpha, gamma) that take the rest bone (local +Y) to the local direction `d`.
fn swing(d: Vec3) -> (f32, f32) {
    (d.z.clamp(-1.0, 1.0).asin(), (-d.x).atan2(d.y))
}

/// Twist `beta` about local Y and hinge angle `g` about local axis `h` (perpendicular to Y) with
/// `Ry(beta) Rot(h, g) Y = f`; `None` for the twist when the hinge is nearly straight.
fn twist_and_hinge(h: Vec3, f: Vec3) -> (Option<f32>, f32) {
    let g = f.y.clamp(-1.0, 1.0).acos();
    let u = h.cross(Vec3::Y);
    let fh = f - Vec3::Y * f.y;
    let beta = (g.sin() > 0.15).then(|| u.cross(fh).y.atan2(u.dot(fh)));
    (beta, g)
}

/// Adds whole turns to `x` to bring it nearest `prev`.
fn unwrap(x: f32, prev: f32) -> f32 {
    x - ((x - prev) / TAU).round() * TAU
}

/// The clip's poses on our skeleton, one per clip frame, and how many DOF values had to be clamped.
pub fn retarget(b: &Bvh, skel: &Skeleton, path: &Path) -> Result<(Vec<Pose>, usize)> {
    let map = find_map(b, path)?;
    let at = |ps: &(Vec<DVec3>, Vec<(usize, DVec3)>), p: Point| -> Vec3 {
        match p {
            Point::Joint(j) => to_world(ps.0[j]),
            Point::End(j) => to_world(ps.1.iter().find(|e| e.0 == j).expect("End Site listed").1),
        }
    };
    // Scale the clip's trajectory by the ratio of leg lengths, so that steps fit our legs.
    let first = b.positions(0);
    let leg = |k: usize| {
        (at(&first, map.limbs[k][1]) - at(&first, map.limbs[k][0])).length()
            + (at(&first, map.limbs[k][2]) - at(&first, map.limbs[k][1])).length()
    };
    let clip_leg = (leg(2) + leg(3)) / 2.0;
    if clip_leg < 1e-6 {
        return Err(Error::invalid(path, "the legs have zero length"));
    }
    let scale = (skel.dims.thigh + skel.dims.shank) / clip_leg;
    let i = |n: &str| dof_index(n).expect("DOF name");
    let mut poses: Vec<Pose> = Vec::with_capacity(b.frames.len());
    let mut clamped = 0;
    for f in 0..b.frames.len() {
        let ps = b.positions(f);
        let mut pose = [0.0f32; NUM_DOFS];
        let prev = poses.last().copied();
        let hips_mid = (at(&ps, map.limbs[2][0]) + at(&ps, map.limbs[3][0])) / 2.0;
        // Root: our hips lie `hip_drop` below the root; put them at the clip's hip height.
        let hips = to_world(ps.0[map.hips]);
        let root = Vec3::new(hips.x * scale, hips.y * scale, hips_mid.z * scale + skel.dims.hip_drop);
        pose[0..3].copy_from_slice(&root.to_array());
        // Trunk: up from the hips to the neck, lateral from the right hip to the left.
        let up = (to_world(ps.0[map.neck]) - hips_mid).normalize();
        let lat = at(&ps, map.limbs[2][0]) - at(&ps, map.limbs[3][0]);
        let lat = (lat - up * lat.dot(up)).normalize();
        let trunk = Mat3::from_cols(lat.cross(up), lat, up);
        let f1 = skel.frames[1];
        let (a, be, g) = euler_angles(f1.transpose() * trunk * f1);
        (pose[i("torso_alpha")], pose[i("torso_beta")], pose[i("torso_gamma")]) = (a, be, g);
        let g_of = |pose: &Pose, j: usize| skel.forward(pose)[j].rot;
        // Head: the neck-to-head-top direction.
        let d = (at(&ps, map.head_top) - to_world(ps.0[map.neck])).normalize();
        let (a, g) = swing(skel.frames[2].transpose() * g_of(&pose, PARENT[2]).transpose() * d);
        (pose[i("neck_alpha")], pose[i("neck_gamma")]) = (a, g);
        // Limbs: (upper joint, hinge joint, DOF name prefixes).
        for (k, (upper, hinge, up_name, hinge_name)) in
            [(6, 7, "l_shoulder", "l_elbow"), (10, 11, "r_shoulder", "r_elbow"), (14, 15, "l_hip", "l_knee"), (18, 19, "r_hip", "r_knee")]
                .into_iter()
                .enumerate()
        {
            let [p0, p1, p2] = map.limbs[k].map(|p| at(&ps, p));
            let fu = skel.frames[upper];
            let gp = g_of(&pose, PARENT[upper]);
            let (a, g) = swing(fu.transpose() * gp.transpose() * (p1 - p0).normalize());
            pose[i(&format!("{up_name}_alpha"))] = a;
            pose[i(&format!("{up_name}_gamma"))] = g;
            // The lower bone in the upper joint's local frame before its twist.
            let swung = gp * fu * euler(a, 0.0, g) * fu.transpose();
            let f_local = fu.transpose() * swung.transpose() * (p2 - p1).normalize();
            let h = fu.transpose() * skel.frames[hinge] * Vec3::Z;
            let (beta, hinge_angle) = twist_and_hinge(h, f_local);
            let bi = i(&format!("{up_name}_beta"));
            pose[bi] = beta.unwrap_or(prev.map_or(0.0, |p| p[bi]));
            pose[i(&format!("{hinge_name}_gamma"))] = hinge_angle;
        }
        if let Some(p) = prev {
            for (k, d) in DOFS.iter().enumerate() {
                if !matches!(d.param, crate::body::skeleton::Param::Translate(_)) {
                    pose[k] = unwrap(pose[k], p[k]);
                }
            }
        } else {
            // Start the turn angle within a half turn of zero.
            let k = i("torso_beta");
            pose[k] = unwrap(pose[k], 0.0);
        }
        poses.push(pose);
    }
    // Clamp after unwrapping, so that a clamp never breaks the unwrapping of later frames.
    for pose in &mut poses {
        for (v, d) in pose.iter_mut().zip(DOFS.iter()) {
            if *v < d.lo || *v > d.hi {
                clamped += 1;
                *v = v.clamp(d.lo, d.hi);
            }
        }
    }
    Ok((poses, clamped))
}

/// Linear interpolation of clip poses at `fps` (angles are unwrapped, so this is safe), over the
/// clip's duration, with the root trajectory centred on the world origin.
pub fn resample(poses: &[Pose], clip_fps: f64, fps: f64) -> Vec<Pose> {
    let duration = (poses.len() - 1) as f64 / clip_fps;
    let n = (duration * fps).floor() as usize + 1;
    let mut out: Vec<Pose> = (0..n)
        .map(|k| {
            let t = k as f64 / fps * clip_fps;
            let (i, frac) = (t.floor() as usize, (t - t.floor()) as f32);
            let (a, b) = (poses[i.min(poses.len() - 1)], poses[(i + 1).min(poses.len() - 1)]);
            std::array::from_fn(|d| a[d] + (b[d] - a[d]) * frac)
        })
        .collect();
    let (mut cx, mut cy) = (0.0, 0.0);
    for p in &out {
        cx += p[0] / n as f32;
        cy += p[1] / n as f32;
    }
    for p in &mut out {
        p[0] -= cx;
        p[1] -= cy;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyDims;

    #[test]
    fn walk_retargets_to_a_plausible_walk() {
        let b = Bvh::parse(crate::synth::BUILTIN_WALK, Path::new("walk")).unwrap();
        let skel = Skeleton::new(BodyDims::default());
        let (poses, clamped) = retarget(&b, &skel, Path::new("walk")).unwrap();
        assert!(clamped < poses.len() * 2, "{clamped} clamps");
        let j0 = skel.joints(&poses[0]);
        // Standing upright: head above the pelvis, ankles near the floor, hands below the shoulders.
        assert!(j0[4].z > 1.6 && j0[16].z < 0.2 && j0[20].z < 0.2, "{:?}", j0);
        assert!(j0[8].z < j0[6].z - 0.3 && j0[12].z < j0[10].z - 0.3);
        // Walking along +X by about the clip's 1.24 m, scaled to our legs.
        let jn = skel.joints(poses.last().unwrap());
        let walked = jn[0].x - j0[0].x;
        assert!(walked > 1.0 && walked < 1.7, "{walked}");
        // Directions match the clip's: compare the left shank direction in every frame.
        for (f, pose) in poses.iter().enumerate() {
            let ps = b.positions(f);
            let clip = (to_world(ps.0[b.find(&["LeftAnkle"]).unwrap()]) - to_world(ps.0[b.find(&["LeftKnee"]).unwrap()])).normalize();
            let j = skel.joints(pose);
            let ours = (j[16] - j[15]).normalize();
            assert!(clip.dot(ours) > 0.98, "frame {f}: {clip} vs {ours}");
        }
    }

    #[test]
    fn resampling_keeps_the_ends() {
        let poses: Vec<Pose> = (0..31).map(|k| [k as f32; NUM_DOFS]).collect();
        let r = resample(&poses, 30.0, 25.0);
        assert_eq!(r.len(), 26);
        assert!((r[25][5] - 30.0).abs() < 1e-4 && (r[5][5] - 6.0).abs() < 1e-4);
    }
}
