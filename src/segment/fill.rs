//! Filling the pixels of a background that no frame showed (the person covered them in every
//! sampled frame) from the background around them: a push-pull pyramid (Gortler et al. 1996,
//! "The Lumigraph"), which averages the known pixels at halving resolutions and fills each
//! unknown pixel from the finest level that has something there. A wall behind a person who
//! never moves becomes the wall around him; no frame can say better.

/// Fills `mean` and `spread` (row-major, `width` x `height`) where `known` is false; leaves them
/// as they are where nothing is known at all.
pub fn fill_unknown(mean: &mut [[f32; 3]], spread: &mut [f32], known: &[bool], width: usize, height: usize) {
    if known.iter().all(|&k| k) || !known.iter().any(|&k| k) {
        return;
    }
    // Each level holds per cell the colour, spread and weight sums of the known pixels under it.
    type Cell = [f32; 5];
    let base: Vec<Cell> =
        (0..width * height).map(|i| if known[i] { [mean[i][0], mean[i][1], mean[i][2], spread[i], 1.0] } else { [0.0; 5] }).collect();
    let mut levels = vec![(width, height, base)];
    while let Some((w, h, cells)) = levels.last().filter(|(w, h, _)| *w > 1 || *h > 1) {
        let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
        let mut next = vec![[0.0f32; 5]; nw * nh];
        for y in 0..*h {
            for x in 0..*w {
                let (s, d) = (cells[y * w + x], &mut next[(y / 2) * nw + x / 2]);
                d.iter_mut().zip(s).for_each(|(d, s)| *d += s);
            }
        }
        levels.push((nw, nh, next));
    }
    // Pull: from the coarsest level down, a cell with no known pixel under it takes its parent's
    // average; every cell then holds an average (weight 1) for the level below to read.
    for l in (0..levels.len()).rev() {
        let (finer, coarser) = levels.split_at_mut(l + 1);
        let (w, h, cells) = &mut finer[l];
        let parent = coarser.first();
        for y in 0..*h {
            for x in 0..*w {
                let c = &mut cells[y * *w + x];
                if c[4] > 0.0 {
                    let n = c[4];
                    c.iter_mut().for_each(|v| *v /= n);
                } else if let Some((pw, _, p)) = parent {
                    *c = p[(y / 2) * pw + x / 2];
                }
            }
        }
    }
    let cells = &levels[0].2;
    for i in (0..width * height).filter(|&i| !known[i]) {
        let c = cells[i];
        mean[i] = [c[0], c[1], c[2]];
        spread[i] = c[3];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hole_takes_the_colour_around_it_and_known_pixels_stay() {
        // An 8x8 wall, left half grey 100, right half grey 200, with a 2x2 hole in each half.
        let (w, h) = (8, 8);
        let mut mean: Vec<[f32; 3]> = (0..w * h).map(|i| if i % w < 4 { [100.0; 3] } else { [200.0; 3] }).collect();
        let mut spread = vec![2.0f32; w * h];
        let mut known = vec![true; w * h];
        for (x, y) in [(1, 3), (2, 3), (1, 4), (2, 4), (5, 3), (6, 3), (5, 4), (6, 4)] {
            known[y * w + x] = false;
            mean[y * w + x] = [0.0; 3];
            spread[y * w + x] = 0.0;
        }
        let before = mean.clone();
        fill_unknown(&mut mean, &mut spread, &known, w, h);
        assert_eq!(mean[3 * w + 1], [100.0; 3]);
        assert_eq!(mean[4 * w + 6], [200.0; 3]);
        assert_eq!(spread[3 * w + 2], 2.0);
        assert!((0..w * h).filter(|&i| known[i]).all(|i| mean[i] == before[i]));
        // Nothing known: nothing to fill from, nothing changes.
        let mut m = vec![[7.0; 3]; 4];
        fill_unknown(&mut m, &mut [0.0; 4], &[false; 4], 2, 2);
        assert_eq!(m, vec![[7.0; 3]; 4]);
    }
}
