//! Silhouette noise for synthetic captures, so that tracking is never tested on the generator's exact
//! model: every pixel on the silhouette's boundary (foreground with a background 4-neighbour, or the
//! reverse) flips with probability `p`, which roughens the outline by about a pixel as real
//! segmentation does.

use crate::silhouette::Bitmask;
use rand_mt::Mt19937GenRand32;

pub fn boundary_noise(mask: &mut Bitmask, p: f32, seed: u32) {
    if p <= 0.0 {
        return;
    }
    let src = mask.clone();
    let mut rng = Mt19937GenRand32::new(seed);
    let (w, h) = (src.width as i64, src.height as i64);
    let get = |x: i64, y: i64| x >= 0 && y >= 0 && x < w && y < h && src.get(x as u32, y as u32);
    for y in 0..h {
        for x in 0..w {
            let c = get(x, y);
            let edge = [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| get(x + dx, y + dy) != c);
            if edge && crate::pso::rng::unit(&mut rng) < p {
                let word = &mut mask.words[(y as u32 * mask.stride + x as u32 / 32) as usize];
                *word ^= 1 << (x as u32 % 32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flips_only_boundary_pixels() {
        let mut m = Bitmask::new(40, 40);
        for y in 10..30 {
            m.set_span(y, 10, 30);
        }
        let before = m.clone();
        boundary_noise(&mut m, 0.5, 3);
        let changed: Vec<(u32, u32)> =
            (0..40).flat_map(|y| (0..40).map(move |x| (x, y))).filter(|&(x, y)| m.get(x, y) != before.get(x, y)).collect();
        assert!(changed.len() > 40 && changed.len() < 120, "{}", changed.len());
        assert!(changed.iter().all(|&(x, y)| (9..=30).contains(&x) && (9..=30).contains(&y)));
        assert!(m.get(20, 20) && !m.get(0, 0));
    }
}
