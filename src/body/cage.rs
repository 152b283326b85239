//! The skin's coarse quad cage: one closed tube per body segment, each vertex bound rigidly to one
//! joint. Catmull-Clark rounds the tubes into smooth limbs; where segments meet, their rounded ends
//! overlap, so a bent joint never opens a gap in the silhouette.
//!
//! Rigid binding (one joint per vertex) keeps the posing of the cage (in `subdivide`) a single transform per vertex and makes
//! the model exactly reproducible on the GPU; blended skinning would change the silhouettes by a few
//! pixels at the joints and is left for a measured need.

use super::dims::BodyDims;
use super::skeleton::{t_pose, Skeleton, MIRROR};
use super::subdiv::PolyMesh;
use glam::Vec3;

/// Ring vertices per tube cross-section.
const RING: usize = 8;
/// Catmull-Clark shrinks a convex cage; cage radii are scaled up by this so that the refined
/// surface has about the girths of the body file.
const INFLATE: f32 = 1.18;

/// The cage: vertex positions in their joint's frame at rest, the joint of each vertex, quad faces.
#[derive(Debug, Clone)]
pub struct Cage {
    /// Vertex positions relative to the bound joint, in rest (world-aligned) coordinates.
    pub local: Vec<Vec3>,
    /// The joint each vertex is bound to.
    pub joint: Vec<u32>,
    /// Quads, counter-clockwise seen from outside.
    pub faces: Vec<[u32; 4]>,
}

/// One ring of a tube: centre, half-extent along `u`, half-extent along `v`.
struct RingSpec {
    centre: Vec3,
    a: f32,
    b: f32,
}

impl Cage {
    /// Topology for subdivision.
    pub fn mesh(&self) -> PolyMesh {
        PolyMesh { num_vertices: self.local.len(), faces: self.faces.iter().map(|f| f.to_vec()).collect() }
    }

    /// Adds a closed tube through `rings` (in rest world coordinates) bound to `joint`, whose rest
    /// world position is `origin`. `u` is the cross-section's first axis; the second is chosen so
    /// that the faces wind outward. With `mirror`, the tube is reflected to the right side.
    fn tube(&mut self, joint: usize, origin: Vec3, u: Vec3, rings: &[RingSpec], mirror: bool) {
        let base = self.local.len() as u32;
        let w = (rings[rings.len() - 1].centre - rings[0].centre).normalize();
        let u = (u - w * u.dot(w)).normalize();
        let v = w.cross(u);
        for r in rings {
            for k in 0..RING {
                let t = (k as f32 + 0.5) * std::f32::consts::TAU / RING as f32;
                let p = r.centre + u * (t.cos() * r.a * INFLATE) + v * (t.sin() * r.b * INFLATE);
                let p = if mirror { MIRROR * p } else { p };
                let o = if mirror { MIRROR * origin } else { origin };
                self.local.push(p - o);
                // Left and right joints are numbered four apart (see `JOINT_NAMES`).
                self.joint.push(if mirror { joint as u32 + 4 } else { joint as u32 });
            }
        }
        let id = |ring: usize, k: usize| base + (ring * RING + k % RING) as u32;
        let mut faces = Vec::new();
        for ring in 0..rings.len() - 1 {
            for k in 0..RING {
                faces.push([id(ring, k), id(ring, k + 1), id(ring + 1, k + 1), id(ring + 1, k)]);
            }
        }
        // Caps: the octagon as three quads; the start cap faces -w, so it winds the other way.
        let last = rings.len() - 1;
        for q in [[0, 1, 2, 3], [4, 5, 6, 7], [0, 3, 4, 7]] {
            faces.push([id(last, q[0]), id(last, q[1]), id(last, q[2]), id(last, q[3])]);
            faces.push([id(0, q[3]), id(0, q[2]), id(0, q[1]), id(0, q[0])]);
        }
        if mirror {
            // A reflection turns the winding inside out.
            for f in &mut faces {
                f.reverse();
            }
        }
        self.faces.extend(faces);
    }

    /// The body cage for `dims`, bound to the skeleton's joints.
    pub fn body(dims: &BodyDims) -> Cage {
        let d = dims;
        let s = Skeleton::new(*d);
        let j = s.joints(&t_pose(d));
        let ring = |centre: Vec3, a: f32, b: f32| RingSpec { centre, a, b };
        let mut c = Cage { local: Vec::new(), joint: Vec::new(), faces: Vec::new() };
        let up = Vec3::Z;
        // Torso, bound to the trunk: hips to shoulders, u along X (depth), v across (width).
        let (r, t) = (j[0], d.torso_length);
        let (hd, cw, hw) = (d.torso_depth / 2.0, d.chest_width / 2.0, d.hip_width / 2.0);
        c.tube(
            1,
            j[1],
            Vec3::X,
            &[
                ring(r - up * (d.hip_drop + 0.05), hd * 0.85, hw * 0.85),
                ring(r - up * d.hip_drop * 0.5, hd, hw),
                ring(r + up * (t * 0.45), hd * 0.9, cw * 0.85),
                ring(r + up * (t * 0.82), hd, cw),
                ring(r + up * (t + 0.02), hd * 0.75, cw * 0.8),
            ],
            false,
        );
        // Neck and head, bound to the neck joint (the head joint has no DOF of its own).
        let (nr, hr) = (d.neck_radius, d.head_radius);
        let fwd = Vec3::X * (hr * 0.15);
        c.tube(
            2,
            j[2],
            Vec3::X,
            &[
                ring(j[2] - up * 0.04, nr, nr * 1.1),
                ring(j[2] + up * (d.neck_length * 0.6), nr, nr),
                ring(j[3] + up * (d.head_top * 0.1) + fwd, hr * 0.9, hr * 0.78),
                ring(j[3] + up * (d.head_top * 0.5) + fwd, hr, hr * 0.85),
                ring(j[4] - up * (d.head_top * 0.12) + fwd, hr * 0.6, hr * 0.5),
            ],
            false,
        );
        for mirror in [false, true] {
            let (sh, el, wr, hip, kn, an) = (j[6], j[7], j[8], j[14], j[15], j[16]);
            let y = Vec3::Y;
            let (ua, fa) = (d.upper_arm_radius, d.forearm_radius);
            // Upper arm from inside the shoulder to just past the elbow.
            c.tube(
                6,
                sh,
                up,
                &[
                    ring(sh - y * 0.05, ua * 1.1, ua * 1.2),
                    ring(sh + y * (d.upper_arm * 0.5), ua, ua),
                    ring(el + y * 0.03, ua * 0.8, ua * 0.8),
                ],
                mirror,
            );
            // Forearm and hand; the hand is flat, palm forward.
            let h = d.hand;
            c.tube(
                7,
                el,
                up,
                &[
                    ring(el - y * 0.03, fa * 1.05, fa * 1.05),
                    ring(el + y * (d.forearm * 0.4), fa, fa),
                    ring(wr, fa * 0.7, fa * 0.6),
                    ring(wr + y * (h * 0.5), 0.045, 0.02),
                    ring(wr + y * h, 0.03, 0.015),
                ],
                mirror,
            );
            let (th, sk) = (d.thigh_radius, d.shank_radius);
            // Thigh from inside the pelvis to the knee.
            c.tube(
                14,
                hip,
                Vec3::X,
                &[
                    ring(hip + up * 0.06, th * 1.05, th * 1.05),
                    ring(hip - up * (d.thigh * 0.3), th, th),
                    ring(kn + up * 0.02, th * 0.7, th * 0.7),
                ],
                mirror,
            );
            // Shank, then the foot, both bound to the knee (the ankle has no DOF).
            c.tube(
                15,
                kn,
                Vec3::X,
                &[
                    ring(kn + up * 0.04, sk * 1.05, sk * 1.05),
                    ring(kn - up * (d.shank * 0.35), sk, sk),
                    ring(an + up * 0.03, sk * 0.65, sk * 0.65),
                    // Down into the foot, so that the rounded end never leaves a gap at the ankle.
                    ring(an - up * 0.04, sk * 0.6, sk * 0.6),
                ],
                mirror,
            );
            let sole = an.z - d.ankle_height;
            let x = Vec3::X;
            let at = |dx: f32, z: f32| Vec3::new(an.x + dx, an.y, z);
            c.tube(
                15,
                kn,
                up,
                &[
                    ring(at(-0.06, sole + 0.045), 0.04, 0.033),
                    ring(at(0.05, sole + 0.04), 0.04, 0.045),
                    ring(at(d.foot - 0.06, sole + 0.02) - x * 0.0, 0.02, 0.04),
                ],
                mirror,
            );
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume of each closed tube by the divergence theorem: positive iff faces wind outward.
    #[test]
    fn every_tube_winds_outward() {
        let d = BodyDims::default();
        let c = Cage::body(&d);
        let s = Skeleton::new(d);
        let g = s.forward(&t_pose(&d));
        let world: Vec<Vec3> = c.local.iter().zip(&c.joint).map(|(p, &j)| g[j as usize].apply(*p)).collect();
        // Group faces by connected component (union-find over vertices).
        let mut parent: Vec<usize> = (0..c.local.len()).collect();
        fn find(p: &mut Vec<usize>, x: usize) -> usize {
            if p[x] != x {
                let r = find(p, p[x]);
                p[x] = r;
            }
            p[x]
        }
        for f in &c.faces {
            for k in 1..4 {
                let (a, b) = (find(&mut parent, f[0] as usize), find(&mut parent, f[k] as usize));
                parent[a] = b;
            }
        }
        let mut vol = std::collections::HashMap::<usize, f32>::new();
        for f in &c.faces {
            let p: Vec<Vec3> = f.iter().map(|&v| world[v as usize]).collect();
            let v = (p[0].dot(p[1].cross(p[2])) + p[0].dot(p[2].cross(p[3]))) / 6.0;
            *vol.entry(find(&mut parent, f[0] as usize)).or_default() += v;
        }
        assert_eq!(vol.len(), 12, "torso, head and five segments per side");
        for (k, v) in vol {
            assert!(v > 0.0, "segment {k:?} has volume {v}");
        }
        assert!(c.faces.iter().all(|f| f.iter().all(|&v| (v as usize) < c.local.len())));
    }
}
