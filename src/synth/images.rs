//! Camera images for synthetic captures, so that segmentation is tested on pictures rather than on
//! the generator's masks: a textured studio per camera (a mottled wall and a tiled floor), the
//! subject in a shirt, trousers and skin (coloured by the nearest bone), a lighting change from
//! frame to frame (a global gain and a left-to-right tilt), the subject's soft shadow on the floor,
//! and sensor noise. Plates are the same studio, empty, at the reference lighting, each with its
//! own noise.

use crate::body::skeleton::PARENT;
use crate::camera::Camera;
use crate::silhouette::Bitmask;
use glam::{Vec2, Vec3};
use image::RgbImage;
use rand_mt::Mt19937GenRand32;

/// Sensor noise, standard deviation per channel in 8-bit units.
pub const SENSOR_NOISE: f32 = 3.0;
/// Plates written per camera.
pub const PLATES: usize = 3;
/// How much the shadow under the subject darkens the floor at its centre.
pub const SHADOW: f32 = 0.45;

/// The lighting of one frame: `gain` scales every pixel, `tilt` is the extra gain from the
/// image's left edge to its right edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub gain: f32,
    pub tilt: f32,
}

impl Light {
    pub const REFERENCE: Light = Light { gain: 1.0, tilt: 0.0 };

    /// The lights of frame `f`: the gain swings between 0.85 and 1.15 over 40 frames, the tilt
    /// between -0.04 and +0.04.
    pub fn at(f: usize) -> Light {
        let t = f as f32 * std::f32::consts::TAU / 40.0;
        Light { gain: 1.0 + 0.15 * t.sin(), tilt: 0.04 * (0.7 * t).cos() }
    }

    fn at_x(&self, x: u32, w: u32) -> f32 {
        self.gain * (1.0 + self.tilt * (x as f32 / w as f32 - 0.5))
    }
}

/// A hash of a lattice point to [0, 1).
fn hash(x: i32, y: i32, salt: u32) -> f32 {
    let h = crate::pso::rng::stream_seed(salt, x as u32, y as u32, 0, 0);
    (h >> 8) as f32 / (1 << 24) as f32
}

/// Smooth value noise with cells of `cell` pixels.
fn value_noise(x: f32, y: f32, cell: f32, salt: u32) -> f32 {
    let (u, v) = (x / cell, y / cell);
    let (i, j) = (u.floor() as i32, v.floor() as i32);
    let (fu, fv) = (u - i as f32, v - j as f32);
    let (su, sv) = (fu * fu * (3.0 - 2.0 * fu), fv * fv * (3.0 - 2.0 * fv));
    let a = hash(i, j, salt) + (hash(i + 1, j, salt) - hash(i, j, salt)) * su;
    let b = hash(i, j + 1, salt) + (hash(i + 1, j + 1, salt) - hash(i, j + 1, salt)) * su;
    a + (b - a) * sv
}

/// The empty studio seen by camera `cam`, at the reference lighting, without noise (linear RGB in
/// 8-bit units, row-major).
pub fn studio(cam: usize, width: u32, height: u32) -> Vec<[f32; 3]> {
    let walls = [[150.0, 140.0, 120.0], [110.0, 130.0, 140.0], [140.0, 120.0, 135.0], [125.0, 140.0, 110.0]];
    let wall = walls[cam % walls.len()];
    let horizon = height as f32 * (0.62 + 0.05 * (cam % 3) as f32);
    let tile = width as f32 / 18.0;
    let salt = cam as u32 * 7 + 1;
    let mut out = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
            let mottle = 0.55 * value_noise(fx, fy, width as f32 / 6.0, salt) + 0.3 * value_noise(fx, fy, width as f32 / 40.0, salt + 1);
            let c = if fy < horizon {
                let k = 0.7 + 0.5 * mottle;
                [wall[0] * k, wall[1] * k, wall[2] * k]
            } else {
                let checker = ((fx / tile).floor() as i32 + (fy / (tile * 0.6)).floor() as i32).rem_euclid(2) as f32;
                let base = 70.0 + 60.0 * checker + 40.0 * mottle;
                [base * 1.05, base, base * 0.9]
            };
            out.push(c);
        }
    }
    out
}

/// Colour of the subject's part nearest to pixel `p`: skin for the head and forearms, trousers
/// for the legs, the shirt elsewhere.
fn clothing(p: Vec2, bones: &[(usize, Vec2, Vec2)]) -> [f32; 3] {
    let mut best = (f32::INFINITY, 0);
    for &(j, a, b) in bones {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-6)).clamp(0.0, 1.0);
        let d = (a + ab * t - p).length_squared();
        if d < best.0 {
            best = (d, j);
        }
    }
    match best.1 {
        3 | 4 | 8 | 12 => [205.0, 160.0, 130.0],
        13..=20 => [45.0, 60.0, 110.0],
        _ => [170.0, 50.0, 45.0],
    }
}

fn gauss(rng: &mut Mt19937GenRand32) -> f32 {
    // Box-Muller: two uniforms in (0, 1] and [0, 1).
    let u1 = 1.0 - crate::pso::rng::unit(rng);
    let u2 = crate::pso::rng::unit(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}

fn to_u8(c: f32) -> u8 {
    c.round().clamp(0.0, 255.0) as u8
}

/// The studio `bg` under `light` with sensor noise drawn from `seed`; `colour` gives each pixel's
/// colour before the light from the studio's.
fn compose(bg: &[[f32; 3]], w: u32, h: u32, light: Light, seed: u32, colour: impl Fn(u32, u32, [f32; 3]) -> [f32; 3]) -> RgbImage {
    let mut rng = Mt19937GenRand32::new(seed);
    RgbImage::from_fn(w, h, |x, y| {
        let base = colour(x, y, bg[(y * w + x) as usize]);
        let g = light.at_x(x, w);
        image::Rgb(std::array::from_fn(|c| to_u8(base[c] * g + SENSOR_NOISE * gauss(&mut rng))))
    })
}

/// How much light reaches the floor seen through pixel `(u, v)`: a soft ellipse of shadow (1 m by
/// 0.7 m) on the floor around `feet`, darkest ([`SHADOW`]) in its middle.
fn floor_light(cam: &Camera, feet: Vec3, u: f64, v: f64) -> f32 {
    let k = cam.matrix;
    let y = (v - k[1][2]) / k[1][1];
    let x = (u - k[0][2] - k[0][1] * y) / k[0][0];
    let d = cam.rotation_matrix().transpose() * glam::DVec3::new(x, y, 1.0);
    let c = cam.centre();
    if d.z >= 0.0 {
        return 1.0; // the ray never meets the floor
    }
    let p = c + d * (-c.z / d.z);
    let q = (((p.x - feet.x as f64) / 0.5).powi(2) + ((p.y - feet.y as f64) / 0.35).powi(2)).sqrt() as f32;
    let edge = ((q - 0.5) / 0.5).clamp(0.0, 1.0);
    1.0 - SHADOW * (1.0 - edge * edge * (3.0 - 2.0 * edge))
}

/// One camera image: the subject (`mask`, its exact silhouette, and `joints` in metres) and its
/// shadow in the studio `bg`, under `light`, with sensor noise drawn from `seed`.
pub fn render(bg: &[[f32; 3]], cam: &Camera, mask: &Bitmask, joints: &[Vec3], light: Light, seed: u32) -> RgbImage {
    let pr = cam.projector();
    let px: Vec<Option<Vec2>> = joints.iter().map(|&j| pr.project(j)).collect();
    let bones: Vec<(usize, Vec2, Vec2)> =
        PARENT.iter().enumerate().skip(1).filter_map(|(j, &p)| Some((j, px[p]?, px[j]?))).filter(|(_, a, b)| a != b).collect();
    // Between the ankles, on the floor.
    let feet = (joints[16] + joints[20]) * 0.5;
    compose(bg, mask.width, mask.height, light, seed, |x, y, studio| {
        if !mask.get(x, y) || bones.is_empty() {
            let l = floor_light(cam, feet, x as f64 + 0.5, y as f64 + 0.5);
            return studio.map(|c| c * l);
        }
        let c = clothing(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), &bones);
        // Folds and weave: a fine noise of +-12 %.
        let k = 0.88 + 0.24 * value_noise(x as f32, y as f32, 3.0, seed ^ 0x5bd1);
        c.map(|c| c * k)
    })
}

/// One plate: the empty studio at the reference lighting, with its own noise.
pub fn plate(bg: &[[f32; 3]], width: u32, height: u32, seed: u32) -> RgbImage {
    compose(bg, width, height, Light::REFERENCE, seed, |_, _, studio| studio)
}

/// JPEG bytes of an image, at the quality of a studio camera's stream.
pub fn jpeg_bytes(img: &RgbImage) -> Vec<u8> {
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 92).encode_image(img).expect("JPEG encoding into memory");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lighting_and_noise_are_as_documented() {
        let lights: Vec<Light> = (0..40).map(Light::at).collect();
        let (lo, hi) = lights.iter().fold((f32::MAX, f32::MIN), |(a, b), l| (a.min(l.gain), b.max(l.gain)));
        assert!(lo < 0.86 && hi > 1.14 && lo >= 0.85 && hi <= 1.15, "{lo} {hi}");
        let bg = vec![[100.0f32; 3]; 64 * 64];
        let p = plate(&bg, 64, 64, 3);
        let mean = p.pixels().map(|q| q.0[0] as f64).sum::<f64>() / 4096.0;
        let sd = (p.pixels().map(|q| (q.0[0] as f64 - mean).powi(2)).sum::<f64>() / 4096.0).sqrt();
        assert!((mean - 100.0).abs() < 0.3 && (sd - SENSOR_NOISE as f64).abs() < 0.3, "{mean} {sd}");
    }
}
