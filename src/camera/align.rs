//! The similarity (scale, turn, shift) that best maps one rig onto another, and a rig moved by
//! one: `track --refine-cameras` brings the refined rig back onto the lab's calibration with it,
//! so that the exports stay in the lab's frame (its floor, its force plates), whatever gauge the
//! refinement drifted along.
//!
//! The turn fits the camera centres about their mean and the cameras' axes together, by Horn's
//! closed form (1987): the unit quaternion that is the top eigenvector of a symmetric 4x4 matrix;
//! the scale and the shift then fit the centres (Umeyama's scale). Written here because glam has no eigen-solver and a
//! second linear-algebra crate for one 4x4 problem would cost more build than these lines.

use super::{matrix_to_rodrigues, Camera};
use glam::{DMat3, DQuat, DVec3};

/// A similarity of the world: `x -> scale * turn * x + shift`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    pub scale: f64,
    pub turn: DMat3,
    pub shift: DVec3,
}

/// The weight of a camera's axes against its centre: a turn of 1° weighs as 1.7 cm.
const AXIS_M: f64 = 1.0;

/// The similarity that maps `from`'s cameras onto `to`'s (the same cameras, in the same order)
/// in least squares: the turn from the centres about their mean and the cameras' axes together,
/// then the scale and the shift from the centres (so that a rig moved by a similarity is brought
/// back exactly).
pub fn similarity(from: &[&Camera], to: &[&Camera]) -> Similarity {
    let centres = |cams: &[&Camera]| cams.iter().map(|c| c.centre()).collect::<Vec<_>>();
    let (a, b) = (centres(from), centres(to));
    let n = a.len() as f64;
    let (ca, cb) = (a.iter().sum::<DVec3>() / n, b.iter().sum::<DVec3>() / n);
    let mut s = [[0.0; 3]; 3];
    let mut add = |p: DVec3, q: DVec3| {
        for (i, pi) in p.to_array().into_iter().enumerate() {
            for (j, qj) in q.to_array().into_iter().enumerate() {
                s[i][j] += pi * qj;
            }
        }
    };
    for (k, (p, q)) in a.iter().zip(&b).enumerate() {
        add(*p - ca, *q - cb);
        // The rows of the world-to-camera rotation are the camera's axes in the world.
        let (ra, rb) = (from[k].rotation_matrix(), to[k].rotation_matrix());
        (0..3).for_each(|r| add(AXIS_M * ra.row(r), AXIS_M * rb.row(r)));
    }
    let [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]] = s;
    let m = [
        [xx + yy + zz, yz - zy, zx - xz, xy - yx],
        [yz - zy, xx - yy - zz, xy + yx, zx + xz],
        [zx - xz, xy + yx, -xx + yy - zz, yz + zy],
        [xy - yx, zx + xz, yz + zy, -xx - yy + zz],
    ];
    let q = top_eigenvector(m);
    let turn = DMat3::from_quat(DQuat::from_xyzw(q[1], q[2], q[3], q[0]).normalize());
    let spread: f64 = a.iter().map(|p| (*p - ca).length_squared()).sum();
    let fit: f64 = a.iter().zip(&b).map(|(p, q)| (*q - cb).dot(turn * (*p - ca))).sum();
    let scale = if spread > 0.0 { fit / spread } else { 1.0 };
    Similarity { scale, turn, shift: cb - scale * (turn * ca) }
}

impl Similarity {
    /// `cam` in the moved world: the same pictures of the moved scene.
    pub fn apply(&self, cam: &Camera) -> Camera {
        // x = (turn^T (x' - shift)) / scale, and camera coordinates may be scaled freely.
        let r = cam.rotation_matrix() * self.turn.transpose();
        let t = self.scale * DVec3::from(cam.translation) - r * self.shift;
        Camera { rotation: matrix_to_rodrigues(r), translation: t.into(), ..cam.clone() }
    }

    /// The turn's angle, degrees.
    pub fn turned_deg(&self) -> f64 {
        DVec3::from(matrix_to_rodrigues(self.turn)).length().to_degrees()
    }
}

/// The eigenvector of the largest eigenvalue of a symmetric 4x4 matrix, by cyclic Jacobi
/// rotations (exact to rounding in a few sweeps at this size).
fn top_eigenvector(mut a: [[f64; 4]; 4]) -> [f64; 4] {
    let mut v = [[0.0; 4]; 4];
    (0..4).for_each(|i| v[i][i] = 1.0);
    for _ in 0..50 {
        let off: f64 = (0..4).flat_map(|i| (0..4).filter(move |&j| j != i).map(move |j| (i, j))).map(|(i, j)| a[i][j] * a[i][j]).sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                // signum(0) is 1: a rotation by 45° where the diagonal is equal.
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for k in 0..4 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..4 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let top = (0..4).max_by(|&i, &j| a[i][i].total_cmp(&a[j][j])).expect("four");
    [v[0][top], v[1][top], v[2][top], v[3][top]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> Vec<Camera> {
        [(3.0, 0.5), (-0.5, 3.0), (-3.0, -0.5), (0.5, -3.0)]
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| Camera::look_at(&format!("c{i}"), 800, 600, 700.0, DVec3::new(x, y, 1.6), DVec3::new(0.0, 0.0, 1.0)))
            .collect()
    }

    #[test]
    fn a_moved_rig_is_brought_back_exactly() {
        let lab = rig();
        let drift = Similarity {
            scale: 1.03,
            turn: DMat3::from_axis_angle(DVec3::new(0.2, -0.4, 1.0).normalize(), 4f64.to_radians()),
            shift: DVec3::new(0.05, -0.02, 0.07),
        };
        let moved: Vec<Camera> = lab.iter().map(|c| drift.apply(c)).collect();
        assert!((moved[0].centre() - lab[0].centre()).length() > 0.1);
        // The pictures of the moved scene are the same.
        let x = glam::Vec3::new(0.1, 0.2, 1.1);
        let xm = (drift.scale * (drift.turn * x.as_dvec3()) + drift.shift).as_vec3();
        let (a, b) = (lab[1].projector().project(x).unwrap(), moved[1].projector().project(xm).unwrap());
        assert!((a - b).length() < 1e-3, "{a} {b}");
        let back = similarity(&moved.iter().collect::<Vec<_>>(), &lab.iter().collect::<Vec<_>>());
        assert!((back.scale - 1.0 / 1.03).abs() < 1e-9 && (back.turned_deg() - 4.0).abs() < 1e-6, "{back:?}");
        for (m, l) in moved.iter().zip(&lab) {
            let c = back.apply(m);
            assert!((c.centre() - l.centre()).length() < 1e-9);
            assert!((c.rotation_matrix() - l.rotation_matrix()).to_cols_array().iter().all(|e| e.abs() < 1e-9));
        }
    }

    #[test]
    fn the_same_rig_maps_by_the_identity() {
        let lab = rig();
        let refs: Vec<&Camera> = lab.iter().collect();
        let s = similarity(&refs, &refs);
        assert!((s.scale - 1.0).abs() < 1e-12 && s.turned_deg() < 1e-6 && s.shift.length() < 1e-9, "{s:?}");
    }
}
