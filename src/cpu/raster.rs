//! `cpu::raster`: the silhouette rasteriser, the CPU twin of the GPU `raster` stage.
//!
//! The rule is the one both backends share so that pixel counts compare exactly: project, snap to
//! fixed point with [`SUBPIXEL_BITS`] fractional bits, integer edge functions (in `i64`), samples at
//! pixel centres (+0.5), a top-left fill rule, back faces culled. A pixel is covered when its centre
//! is inside the triangle or on a top or left edge, so triangles that share an edge never both, and
//! never neither, cover a pixel on it.

use crate::camera::Projector;
use crate::silhouette::Bitmask;
use glam::{Vec2, Vec3};

pub use crate::shared::{GUARD_PX, SUBPIXEL_BITS};
const ONE: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = ONE / 2;

/// A vertex in fixed point, or `None` if it could not be projected (behind the camera or far off).
pub type Snapped = Option<[i32; 2]>;

/// `floor(x)` for |x| < 2^24 without a libm call (the baseline x86-64 target has no SSE4.1 round).
#[inline]
fn floor_small(x: f32) -> i32 {
    let t = x as i32;
    t - ((t as f32) > x) as i32
}

/// Snaps a projected point to fixed point: `floor(x * 16 + 0.5)` on both backends.
#[inline]
pub fn snap(p: Option<Vec2>) -> Snapped {
    let p = p?;
    if !(p.x.abs() < GUARD_PX && p.y.abs() < GUARD_PX) {
        return None;
    }
    let s = ONE as f32;
    Some([floor_small(p.x * s + 0.5), floor_small(p.y * s + 0.5)])
}

/// Projects and snaps every vertex for one camera.
pub fn project(cam: &Projector, vertices: &[Vec3], out: &mut Vec<Snapped>) {
    out.clear();
    out.extend(vertices.iter().map(|&v| snap(cam.project(v))));
}

/// Whether edge `a -> b` of a triangle with positive area (clockwise on a y-down image) is a top
/// edge (horizontal, interior below) or a left edge (going up).
fn top_left(a: [i64; 2], b: [i64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    dy < 0 || (dy == 0 && dx > 0)
}

/// The one triangle setup both the span and the per-pixel rasteriser use: returns the triangle
/// reordered to positive area, or `None` if it is culled (back-facing, degenerate or unprojected).
/// Front faces (counter-clockwise seen from outside) have negative area in y-down pixel coordinates.
fn setup(a: Snapped, b: Snapped, c: Snapped) -> Option<[[i64; 2]; 3]> {
    let w = |p: [i32; 2]| [p[0] as i64, p[1] as i64];
    let (a, b, c) = (w(a?), w(b?), w(c?));
    let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    (area < 0).then_some([a, c, b])
}

/// Edge `a -> b` as `E(px) = c + s * px` on the pixel-centre row `py`, and the least value that
/// counts as inside (0 on top-left edges, 1 elsewhere).
fn edge_on_row(a: [i64; 2], b: [i64; 2], py: i64) -> (i64, i64, i64) {
    let sy = py * ONE + HALF;
    let c = (b[0] - a[0]) * (sy - a[1]) - (b[1] - a[1]) * (HALF - a[0]);
    let s = -(b[1] - a[1]) * ONE;
    (c, s, if top_left(a, b) { 0 } else { 1 })
}

/// Pixel centres `lo..=hi` (one axis) that lie within the fixed-point interval `[a, b]`.
fn centres(a: i64, b: i64, n: u32) -> (i64, i64) {
    // Centre of pixel k is k*ONE + HALF: first with centre >= a, last with centre <= b.
    ((a - HALF + ONE - 1).div_euclid(ONE).max(0), (b - HALF).div_euclid(ONE).min(n as i64 - 1))
}

/// Rows whose pixel centres can meet the triangle, clamped to the image.
fn rows(t: &[[i64; 2]; 3], height: u32) -> std::ops::RangeInclusive<i64> {
    let (lo, hi) = centres(t.iter().map(|p| p[1]).min().unwrap(), t.iter().map(|p| p[1]).max().unwrap(), height);
    lo..=hi
}

/// Bounding boxes narrower than this are scanned pixel by pixel (cheaper than the divisions that
/// solve a span exactly); both ways apply the same rule and give the same pixels.
const SCAN_WIDTH: i64 = 16;

/// Rasterises front-facing triangles into `mask`, one covered span per triangle row.
pub fn raster_snapped(verts: &[Snapped], triangles: &[[u32; 3]], mask: &mut Bitmask) {
    for tri in triangles {
        let Some(t) = setup(verts[tri[0] as usize], verts[tri[1] as usize], verts[tri[2] as usize]) else { continue };
        let (x_lo, x_hi) = centres(t.iter().map(|p| p[0]).min().unwrap(), t.iter().map(|p| p[0]).max().unwrap(), mask.width);
        let rows = rows(&t, mask.height);
        if x_lo > x_hi || rows.is_empty() {
            continue;
        }
        let edges = [(t[1], t[2]), (t[2], t[0]), (t[0], t[1])];
        let py0 = *rows.start();
        // Per edge at row py0: value at pixel x_lo, step per pixel, step per row, threshold.
        let mut e = edges.map(|(a, b)| {
            let (c, s, m) = edge_on_row(a, b, py0);
            (c + s * x_lo, s, (b[0] - a[0]) * ONE, m)
        });
        for py in rows {
            let (mut lo, mut hi) = (x_lo, x_hi);
            if x_hi - x_lo < SCAN_WIDTH {
                // Branch-free: one bit per pixel of the row, then the span from its ends (a row of
                // a convex triangle is one interval).
                let mut bits = 0u32;
                let mut v = e.map(|x| x.0);
                for k in 0..=(x_hi - x_lo) as u32 {
                    let inside = (v[0] >= e[0].3) & (v[1] >= e[1].3) & (v[2] >= e[2].3);
                    bits |= (inside as u32) << k;
                    for (vi, ei) in v.iter_mut().zip(&e) {
                        *vi += ei.1;
                    }
                }
                if bits == 0 {
                    lo = 1;
                    hi = 0;
                } else {
                    lo = x_lo + bits.trailing_zeros() as i64;
                    hi = x_lo + 31 - bits.leading_zeros() as i64;
                }
            } else {
                for &(v, s, _, m) in &e {
                    // Solve v + s*(px - x_lo) >= m for px.
                    if s > 0 {
                        lo = lo.max(x_lo + (m - v + s - 1).div_euclid(s));
                    } else if s < 0 {
                        hi = hi.min(x_lo + (v - m).div_euclid(-s));
                    } else if v < m {
                        hi = -1;
                    }
                }
            }
            if lo <= hi {
                mask.set_span(py as u32, lo as u32, hi as u32 + 1);
            }
            for edge in &mut e {
                edge.0 += edge.2;
            }
        }
    }
}

/// The same rule tested pixel by pixel: the plain statement of the rule, for tests, and the form
/// a GPU invocation per pixel evaluates.
pub fn raster_per_pixel(verts: &[Snapped], triangles: &[[u32; 3]], mask: &mut Bitmask) {
    for tri in triangles {
        let Some(t) = setup(verts[tri[0] as usize], verts[tri[1] as usize], verts[tri[2] as usize]) else { continue };
        let edges = [(t[1], t[2]), (t[2], t[0]), (t[0], t[1])];
        let (x_lo, x_hi) = centres(t.iter().map(|p| p[0]).min().unwrap(), t.iter().map(|p| p[0]).max().unwrap(), mask.width);
        for py in rows(&t, mask.height) {
            for px in x_lo..=x_hi {
                let inside = edges.iter().all(|&(a, b)| {
                    let (c, s, m) = edge_on_row(a, b, py);
                    c + s * px >= m
                });
                if inside {
                    mask.set(px as u32, py as u32);
                }
            }
        }
    }
}

/// Projects `vertices` through `cam` and rasterises `triangles` into `mask` (which is cleared first).
pub fn raster(cam: &Projector, vertices: &[Vec3], triangles: &[[u32; 3]], scratch: &mut Vec<Snapped>, mask: &mut Bitmask) {
    project(cam, vertices, scratch);
    mask.clear();
    raster_snapped(scratch, triangles, mask);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_mt::Mt19937GenRand32;

    fn px(x: f32, y: f32) -> Snapped {
        snap(Some(Vec2::new(x, y)))
    }

    /// A front face is counter-clockwise as the image is viewed (y down): (x0,y0) -> (x0,y1) ->
    /// (x1,y1) -> (x1,y0).
    fn square(x0: f32, y0: f32, x1: f32, y1: f32) -> (Vec<Snapped>, Vec<[u32; 3]>) {
        (vec![px(x0, y0), px(x0, y1), px(x1, y1), px(x1, y0)], vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn square_on_pixel_centres_follows_top_left() {
        // Edges through pixel centres 2.5 and 6.5: top and left rows/columns in, bottom/right out.
        let (v, t) = square(2.5, 2.5, 6.5, 6.5);
        let mut m = Bitmask::new(10, 10);
        raster_snapped(&v, &t, &mut m);
        assert_eq!(m.count(), 16);
        assert!(m.get(2, 2) && m.get(5, 5) && !m.get(6, 2) && !m.get(2, 6));
    }

    #[test]
    fn back_faces_and_degenerates_are_culled() {
        let mut m = Bitmask::new(10, 10);
        raster_snapped(&[px(1.0, 1.0), px(8.0, 1.0), px(1.0, 8.0)], &[[0, 1, 2]], &mut m);
        assert_eq!(m.count(), 0, "clockwise seen from outside is a back face");
        raster_snapped(&[px(1.0, 1.0), px(5.0, 5.0), px(9.0, 9.0)], &[[0, 1, 2]], &mut m);
        assert_eq!(m.count(), 0);
        raster_snapped(&[px(1.0, 1.0), None, px(9.0, 9.0)], &[[0, 1, 2]], &mut m);
        assert_eq!(m.count(), 0);
        raster_snapped(&[px(1.0, 1.0), px(1.0, 8.0), px(8.0, 1.0)], &[[0, 1, 2]], &mut m);
        assert!(m.count() > 20);
    }

    #[test]
    fn off_image_triangles_clip() {
        let (v, t) = square(-50.0, -3.0, 500.0, 2.0);
        let mut m = Bitmask::new(40, 8);
        raster_snapped(&v, &t, &mut m);
        assert_eq!(m.count(), 40 * 2);
    }

    #[test]
    fn shared_edges_cover_each_pixel_once() {
        // A fan of triangles around a centre, all front-facing: each covered pixel belongs to one.
        let mut rng = Mt19937GenRand32::new(7);
        let mut u = || (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
        for _ in 0..50 {
            let c = Vec2::new(20.0 + u() * 10.0, 20.0 + u() * 10.0);
            let n = 5 + (u() * 6.0) as usize;
            let mut v = vec![snap(Some(c))];
            for k in 0..n {
                let a = -(k as f32) * std::f32::consts::TAU / n as f32;
                v.push(snap(Some(c + Vec2::new(a.cos(), a.sin()) * (8.0 + u() * 8.0))));
            }
            let tris: Vec<[u32; 3]> = (0..n as u32).map(|k| [0, 1 + k, 1 + (k + 1) % n as u32]).collect();
            let mut total = 0;
            let mut union = Bitmask::new(50, 50);
            for t in &tris {
                let mut m = Bitmask::new(50, 50);
                raster_snapped(&v, &[*t], &mut m);
                total += m.count();
                raster_snapped(&v, &[*t], &mut union);
            }
            assert_eq!(total, union.count(), "a pixel on a shared edge was covered twice");
            // ...and none is missed: the fan's hull interior is fully covered.
            let mut hull = Bitmask::new(50, 50);
            raster_snapped(&v, &tris, &mut hull);
            assert_eq!(hull, union);
        }
    }

    #[test]
    fn spans_equal_the_per_pixel_rule() {
        let mut rng = Mt19937GenRand32::new(1);
        let mut u = || (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for i in 0..3000u32 {
            // Random sizes and positions, some off the image, some axis-aligned on pixel centres.
            let c = Vec2::new(u() * 90.0 - 10.0, u() * 70.0 - 10.0);
            let s = 0.3 + u() * 30.0;
            for _ in 0..3 {
                let mut p = c + Vec2::new(u() - 0.5, u() - 0.5) * s;
                if i % 5 == 0 {
                    p = p.floor() + Vec2::splat(0.5);
                }
                verts.push(snap(Some(p)));
            }
            tris.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        for chunk in tris.chunks(7) {
            let (mut a, mut b) = (Bitmask::new(77, 61), Bitmask::new(77, 61));
            raster_snapped(&verts, chunk, &mut a);
            raster_per_pixel(&verts, chunk, &mut b);
            assert_eq!(a, b);
        }
    }
}
