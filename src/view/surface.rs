//! The model's surface in the page, where it is cheap: the subdivision's stencil and faces once,
//! and per frame only the posed cage (368 vertices, 2.9 kB as base64), which the page refines as
//! `cpu::subdivide::apply_stencil` does. A take whose cages would pass [`SURFACE_BUDGET`] bytes
//! shows the skeleton alone.

use super::scene::{Scene, SceneSurface};
use crate::body::BodyModel;
use crate::record::TrackResult;
use base64::Engine as _;
use glam::{Mat3, Vec3};

/// The most bytes the frames' cages may take in a page (2,000 frames at 2.9 kB).
pub const SURFACE_BUDGET: usize = 6_000_000;

/// The cage's coordinates are stored per frame as i16 steps of this (metres) from the frame's
/// root joint: ±3.27 m, a body's reach many times over, to 0.1 mm.
pub const CAGE_STEP: f32 = 1e-4;

/// Adds the surface to `scene` where its cages fit [`SURFACE_BUDGET`]; otherwise a line saying why
/// it is left out.
pub(super) fn add(scene: &mut Scene, r: &TrackResult, model: &BodyModel) -> Option<String> {
    let per_frame = base64::encoded_len(model.cage.local.len() * 6, true).unwrap_or(usize::MAX);
    if per_frame.saturating_mul(r.frames.len()) > SURFACE_BUDGET {
        return Some(format!(
            "the model's surface left out: {} frames' cages would take {:.1} MB (at most {:.0} MB)",
            r.frames.len(),
            (per_frame * r.frames.len()) as f64 / 1e6,
            SURFACE_BUDGET as f64 / 1e6
        ));
    }
    let mut cage = Vec::new();
    for (sf, f) in scene.frames.iter_mut().zip(&r.frames) {
        crate::cpu::subdivide::posed_cage(model, &f.pose, Mat3::IDENTITY, &mut cage);
        sf.cage = Some(encode(&cage, Vec3::from(sf.joints[0])));
    }
    let s = &model.stencil;
    scene.surface = Some(SceneSurface {
        offsets: s.offsets.clone(),
        indices: s.indices.clone(),
        weights: s.weights.clone(),
        faces: model.faces.clone(),
        cage_vertices: model.cage.local.len(),
        step: CAGE_STEP,
    });
    None
}

/// The cage as i16 little-endian triples of [`CAGE_STEP`]s from `root`, base64.
fn encode(cage: &[Vec3], root: Vec3) -> String {
    let q = |x: f32| (x / CAGE_STEP).round().clamp(i16::MIN as f32, i16::MAX as f32) as i16;
    let bytes: Vec<u8> = cage.iter().flat_map(|&p| (p - root).to_array().map(q)).flat_map(i16::to_le_bytes).collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cage_is_kept_to_a_tenth_of_a_millimetre() {
        let root = Vec3::new(1.0, 2.0, 0.9);
        let cage = [root + Vec3::new(0.12345, -0.5, 1.1), root];
        let bytes = base64::engine::general_purpose::STANDARD.decode(encode(&cage, root)).unwrap();
        let back: Vec<i16> = bytes.chunks(2).map(|b| i16::from_le_bytes([b[0], b[1]])).collect();
        assert_eq!(back.len(), 6);
        for (k, &v) in back[..3].iter().enumerate() {
            assert!((v as f32 * CAGE_STEP - (cage[0] - root)[k]).abs() <= CAGE_STEP / 2.0 + 1e-6, "{back:?}");
        }
        assert_eq!(&back[3..], &[0, 0, 0]);
    }
}
