//! `cpu::subdivide`: the stencil table applied to one posed cage (the tessellation-free subdivision
//! kernel's CPU twin).

use crate::body::Stencil;
use glam::Vec3;

/// Refined vertex positions: each a fixed weighted sum of cage vertices.
pub fn subdivide(stencil: &Stencil, cage: &[Vec3], out: &mut Vec<Vec3>) {
    out.clear();
    out.extend((0..stencil.num_rows()).map(|i| stencil.row(i).fold(Vec3::ZERO, |acc, (j, w)| acc + cage[j as usize] * w)));
}
