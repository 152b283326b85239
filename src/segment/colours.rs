//! The person's own colours in the frame being segmented, for the pixels of his area
//! (`person::body_area`) that are too near their background to be called by the threshold alone:
//! black shorts before a black treadmill, an arm in shadow before a pale wall. Each such pixel is
//! his where his colours (a histogram of the pixels of his area that the threshold did call his)
//! explain it better than its own background with its noise does, as a two-class Bayes rule
//! (the colour models of Pfinder, Wren et al. 1997, and GrabCut, Rother et al. 2004, here with a
//! per-pixel background instead of a second histogram).

/// Bins per channel of the histogram (8-bit channels, so 16 levels to a bin).
const BINS: usize = 16;
const BIN_WIDTH: f32 = 256.0 / BINS as f32;

/// The noise of a pixel's background, as a share of its threshold: the threshold (28 units, or
/// `sigmas` spreads where the pixel flickers more) is about four of it.
pub const NOISE_PER_THRESHOLD: f32 = 0.25;

/// Fewer sure pixels of him than this in a frame make no histogram (a detection of a few pixels,
/// or one that the threshold saw nothing of): his ambiguous pixels stay background.
pub const MIN_SURE: usize = 200;

/// A histogram of the person's sure colours, smoothed over neighbouring bins (a colour he shows
/// in one bin he shows, a little lit or shaded, in the next).
pub struct PersonColours {
    density: Vec<f32>,
}

fn bin(c: [f32; 3]) -> usize {
    let b = |v: f32| ((v / BIN_WIDTH) as usize).min(BINS - 1);
    (b(c[0]) * BINS + b(c[1])) * BINS + b(c[2])
}

impl PersonColours {
    /// The histogram of `sure` (colours of pixels surely his), as a density over RGB (per unit
    /// of colour volume); `None` with fewer than [`MIN_SURE`] of them.
    pub fn new(sure: impl Iterator<Item = [f32; 3]>) -> Option<PersonColours> {
        // Integer counts and sums, exact at any size, as the device's (`segment_difference`).
        let mut counts = vec![0u32; BINS * BINS * BINS];
        let mut n = 0usize;
        for c in sure {
            counts[bin(c)] += 1;
            n += 1;
        }
        if n < MIN_SURE {
            return None;
        }
        // A 3x3x3 box over the bins, and the total normalised to one over the colour cube.
        let mut smoothed = vec![0u32; counts.len()];
        let idx = |r: usize, g: usize, b: usize| (r * BINS + g) * BINS + b;
        let near = |v: usize| v.saturating_sub(1)..(v + 2).min(BINS);
        for r in 0..BINS {
            for g in 0..BINS {
                for b in 0..BINS {
                    let mut s = 0;
                    for rr in near(r) {
                        for gg in near(g) {
                            for bb in near(b) {
                                s += counts[idx(rr, gg, bb)];
                            }
                        }
                    }
                    smoothed[idx(r, g, b)] = s;
                }
            }
        }
        let total: u64 = smoothed.iter().map(|&s| s as u64).sum();
        let scale = 1.0 / (total as f32 * BIN_WIDTH.powi(3));
        Some(PersonColours { density: smoothed.iter().map(|&s| s as f32 * scale).collect() })
    }

    /// Whether colour `p` is his rather than its background `lit` seen with noise `sigma` (an
    /// isotropic Gaussian in RGB), at prior odds `odds` for him.
    pub fn explains(&self, p: [f32; 3], lit: [f32; 3], sigma: f32, odds: f32) -> bool {
        let d2: f32 = (0..3).map(|c| (p[c] - lit[c]).powi(2)).sum();
        let s2 = sigma * sigma;
        let background = (-0.5 * d2 / s2).exp() / (2.0 * std::f32::consts::PI * s2).powf(1.5);
        odds * self.density[bin(p)] > background
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn his_colour_a_little_off_its_background_is_his_and_the_background_stays() {
        // He is dark grey shorts (20, 20, 24) and skin (190, 140, 120), half each.
        let sure = (0..1000).map(|i| if i % 2 == 0 { [20.0, 20.0, 24.0] } else { [190.0, 140.0, 120.0] });
        let c = PersonColours::new(sure).unwrap();
        // Before a black treadmill (34, 34, 38) with noise 7 (threshold 28): his shorts, 24 units
        // off it, are his; the treadmill with its noise (5 units off) is not.
        assert!(c.explains([20.0, 20.0, 24.0], [34.0, 34.0, 38.0], 7.0, 1.0));
        assert!(!c.explains([31.0, 31.0, 35.0], [34.0, 34.0, 38.0], 7.0, 1.0));
        // A colour he does not show, as far off its background, is not his.
        assert!(!c.explains([60.0, 120.0, 40.0], [74.0, 134.0, 54.0], 7.0, 1.0));
        // Too few sure pixels make no model.
        assert!(PersonColours::new(std::iter::repeat([0.0; 3]).take(MIN_SURE - 1)).is_none());
    }
}
