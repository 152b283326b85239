//! Pinhole cameras with OpenCV distortion, and the calibration file that lists them.

pub mod align;
pub mod calibration;
pub mod caliscope;
pub mod easymocap;
pub mod qualisys;

use glam::{Mat3, Vec2, Vec3};

/// Points closer to the camera than this (metres, along its axis) are not projected.
pub const NEAR: f32 = 0.05;

/// A calibrated camera: intrinsics, OpenCV distortion, and the world-to-camera transform.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Intrinsic matrix, row-major as in the file: [[fx, s, cx], [0, fy, cy], [0, 0, 1]].
    pub matrix: [[f64; 3]; 3],
    /// OpenCV distortion: `k1 k2 p1 p2 [k3]` (pinhole) or `k1 k2 k3 k4` (fisheye).
    pub distortions: Vec<f64>,
    /// World-to-camera rotation as a Rodrigues vector.
    pub rotation: [f64; 3],
    /// World-to-camera translation, metres.
    pub translation: [f64; 3],
    pub fisheye: bool,
}

/// A camera prepared for projection in `f32` (what the rasteriser on either backend uses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projector {
    pub rot: Mat3,
    pub trans: Vec3,
    pub f: Vec2,
    pub c: Vec2,
    pub skew: f32,
    /// k1 k2 p1 p2 k3 (pinhole) or k1 k2 k3 k4 0 (fisheye).
    pub dist: [f32; 5],
    pub fisheye: bool,
}

/// Rotation matrix of a Rodrigues vector (axis times angle).
/// Checks that a camera name from a calibration file is a plain file-name component: the
/// capture's folders (`silhouettes/<name>/`, `videos/<name>.mp4`, ...) and the outputs
/// (`overlays/<name>/`, `segment`'s masks) are built from it, so a name such as `../x` or `/etc`
/// would read or write outside them. Allowed: letters, digits, `_`, `-`, `.` and spaces, at most
/// 100 bytes, not `.` or `..`, not starting with `.` or a space.
pub fn check_name(name: &str) -> std::result::Result<(), String> {
    let ok_char = |c: char| c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ' ');
    if name.is_empty() || name.len() > 100 || name == "." || name == ".." || name.starts_with('.') || name.starts_with(' ') {
        return Err(format!("camera name `{name}`: must be a plain file name (1 to 100 characters, not starting with `.` or a space)"));
    }
    if let Some(c) = name.chars().find(|&c| !ok_char(c)) {
        return Err(format!(
            "camera name `{}`: `{}` is not allowed (letters, digits, `_`, `-`, `.` and spaces only: it names folders and files)",
            name.escape_default(),
            c.escape_default()
        ));
    }
    Ok(())
}

pub fn rodrigues_to_matrix(r: [f64; 3]) -> glam::DMat3 {
    let v = glam::DVec3::from(r);
    let angle = v.length();
    if angle < 1e-15 {
        glam::DMat3::IDENTITY
    } else {
        glam::DMat3::from_axis_angle(v / angle, angle)
    }
}

/// Rodrigues vector of a rotation matrix.
pub fn matrix_to_rodrigues(m: glam::DMat3) -> [f64; 3] {
    // Of the quaternion's two signs, the one with w >= 0 gives the angle in [0, pi], as OpenCV's
    // `Rodrigues` does (so a file we write reads as the same numbers in the field's tools).
    let q = glam::DQuat::from_mat3(&m).normalize();
    let (axis, angle) = if q.w < 0.0 { -q } else { q }.to_axis_angle();
    (axis * angle).into()
}

impl Camera {
    /// A camera at `eye` looking at `target`, with world Z up, focal length `f` pixels, no distortion.
    pub fn look_at(name: &str, width: u32, height: u32, f: f64, eye: glam::DVec3, target: glam::DVec3) -> Camera {
        // Camera axes in world coordinates: x right, y down, z forward (OpenCV).
        let z = (target - eye).normalize();
        let x = z.cross(glam::DVec3::Z).normalize();
        let y = z.cross(x);
        let r = glam::DMat3::from_cols(x, y, z).transpose();
        let t = -(r * eye);
        Camera {
            name: name.to_string(),
            width,
            height,
            matrix: [[f, 0.0, width as f64 / 2.0], [0.0, f, height as f64 / 2.0], [0.0, 0.0, 1.0]],
            distortions: vec![0.0; 4],
            rotation: matrix_to_rodrigues(r),
            translation: t.into(),
            fisheye: false,
        }
    }

    /// This camera for pictures of `w`x`h` that show its whole frame scaled alike in both
    /// directions and centred (letterboxed or pillarboxed, as `ffmpeg -vf scale,pad` makes), and
    /// the scale; `None` where the two sizes' shapes differ by more than a pixel on each side.
    pub fn fitted(&self, w: u32, h: u32) -> Option<(Camera, f64)> {
        let (sw, sh) = (w as f64 / self.width as f64, h as f64 / self.height as f64);
        let s = sw.min(sh);
        let pad = ((w as f64 - s * self.width as f64) / 2.0, (h as f64 - s * self.height as f64) / 2.0);
        // The smaller scale fills one direction; the other may have at most a border of
        // 1 % of its size on each side (the demo's cam01: 7 rows of 1920).
        if !(s > 0.0) || pad.0 > 0.01 * w as f64 + 1.0 || pad.1 > 0.01 * h as f64 + 1.0 {
            return None;
        }
        let mut c = self.clone();
        let [[fx, sk, cx], [_, fy, cy], _] = self.matrix;
        // OpenCV's pixel centres lie on whole coordinates: the frame's edge is at -0.5.
        c.matrix = [[fx * s, sk * s, (cx + 0.5) * s - 0.5 + pad.0], [0.0, fy * s, (cy + 0.5) * s - 0.5 + pad.1], [0.0, 0.0, 1.0]];
        (c.width, c.height) = (w, h);
        Some((c, s))
    }

    pub fn rotation_matrix(&self) -> glam::DMat3 {
        rodrigues_to_matrix(self.rotation)
    }

    /// The camera centre in world coordinates.
    pub fn centre(&self) -> glam::DVec3 {
        -(self.rotation_matrix().transpose() * glam::DVec3::from(self.translation))
    }

    pub fn projector(&self) -> Projector {
        let mut dist = [0.0f32; 5];
        for (d, s) in dist.iter_mut().zip(&self.distortions) {
            *d = *s as f32;
        }
        Projector {
            rot: self.rotation_matrix().as_mat3(),
            trans: glam::DVec3::from(self.translation).as_vec3(),
            f: Vec2::new(self.matrix[0][0] as f32, self.matrix[1][1] as f32),
            c: Vec2::new(self.matrix[0][2] as f32, self.matrix[1][2] as f32),
            skew: self.matrix[0][1] as f32,
            dist,
            fisheye: self.fisheye,
        }
    }
}

impl Projector {
    /// Pixel coordinates (x right, y down, pixel centres at +0.5) of a world point, or `None` if it
    /// lies behind the near plane.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let q = self.rot * p + self.trans;
        if q.z < NEAR {
            return None;
        }
        let (x, y) = (q.x / q.z, q.y / q.z);
        let [k1, k2, p1, p2, k3] = self.dist;
        let (xd, yd) = if self.fisheye {
            // OpenCV fisheye: theta_d = theta (1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8).
            let r = (x * x + y * y).sqrt();
            if r < 1e-8 {
                (x, y)
            } else {
                let t = r.atan();
                let t2 = t * t;
                let td = t * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (p1 + t2 * p2))));
                (x * td / r, y * td / r)
            }
        } else {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            (x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x), y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y)
        };
        Some(Vec2::new(self.f.x * xd + self.skew * yd + self.c.x, self.f.y * yd + self.c.y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn look_at_centres_the_target() {
        let c = Camera::look_at("c", 720, 576, 800.0, DVec3::new(4.0, 1.0, 2.0), DVec3::new(0.0, 0.0, 1.0));
        let p = c.projector();
        let uv = p.project(Vec3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((uv - Vec2::new(360.0, 288.0)).length() < 1e-3, "{uv}");
        // World up projects upward (smaller y).
        let up = p.project(Vec3::new(0.0, 0.0, 1.5)).unwrap();
        assert!(up.y < uv.y - 50.0);
        assert!((c.centre() - DVec3::new(4.0, 1.0, 2.0)).length() < 1e-9);
        assert!(p.project(Vec3::new(8.0, 2.0, 3.0)).is_none(), "behind the camera");
    }

    #[test]
    fn rodrigues_round_trip() {
        for r in [[0.1, -0.2, 0.3], [1.5, 0.0, -1.0], [0.0, 0.0, 0.0]] {
            let back = matrix_to_rodrigues(rodrigues_to_matrix(r));
            for k in 0..3 {
                assert!((back[k] - r[k]).abs() < 1e-9, "{r:?} {back:?}");
            }
        }
    }

    #[test]
    fn distortion_matches_opencv_by_hand() {
        let mut c = Camera::look_at("c", 100, 100, 100.0, DVec3::new(0.0, -5.0, 0.0), DVec3::ZERO);
        c.distortions = vec![0.1, 0.0, 0.0, 0.0];
        // Camera looks along +Y; world +X is image right. Point at x/z = 0.5: r^2 = 0.25, radial 1.025.
        let uv = c.projector().project(Vec3::new(2.5, 0.0, 0.0)).unwrap();
        assert!((uv.x - (50.0 + 100.0 * 0.5 * 1.025)).abs() < 1e-3, "{uv}");
    }
}
