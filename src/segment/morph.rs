//! Binary morphology with a square structuring element, separable into a pass along rows and one
//! along columns, both on the packed words (32 pixels at a time). Pixels outside the image are
//! ignored (not counted as background), so a subject cut by the image border is not eaten from the
//! border.

use crate::silhouette::Bitmask;

/// Erosion (`all`: every pixel of the window set) or dilation (any pixel set) with radius `r`.
fn apply(m: &Bitmask, r: u32, all: bool) -> Bitmask {
    if r == 0 {
        return m.clone();
    }
    assert!(r < 32, "radius below a word's width");
    let (stride, height) = (m.stride as usize, m.height as usize);
    // Outside the image a pixel is neutral: set for the AND of erosion, clear for the OR of dilation.
    let neutral = if all { !0u32 } else { 0 };
    let last = if m.width % 32 == 0 { !0u32 } else { (1u32 << (m.width % 32)) - 1 };
    let op = |a: u32, b: u32| if all { a & b } else { a | b };
    let mut rows = vec![0u32; m.words.len()];
    for y in 0..height {
        let row = &m.words[y * stride..(y + 1) * stride];
        let word = |i: isize| -> u32 {
            match i {
                i if i < 0 || i >= stride as isize => neutral,
                i if i == stride as isize - 1 => (row[i as usize] & last) | (neutral & !last),
                i => row[i as usize],
            }
        };
        for i in 0..stride as isize {
            let mut acc = word(i);
            for s in 1..=r {
                // Bit x of a word is pixel x: `>> s` brings pixel x + s to x, `<< s` pixel x - s.
                acc = op(acc, (word(i) >> s) | (word(i + 1) << (32 - s)));
                acc = op(acc, (word(i) << s) | (word(i - 1) >> (32 - s)));
            }
            rows[y * stride + i as usize] = acc;
        }
    }
    let mut out = Bitmask::new(m.width, m.height);
    for y in 0..height {
        let (y0, y1) = (y.saturating_sub(r as usize), (y + r as usize).min(height - 1));
        for i in 0..stride {
            let v = (y0..=y1).fold(neutral, |acc, yy| op(acc, rows[yy * stride + i]));
            out.words[y * stride + i] = if i == stride - 1 { v & last } else { v };
        }
    }
    out
}

pub fn erode(m: &Bitmask, r: u32) -> Bitmask {
    apply(m, r, true)
}

pub fn dilate(m: &Bitmask, r: u32) -> Bitmask {
    apply(m, r, false)
}

/// Erosion then dilation: removes anything narrower than 2r + 1 pixels.
pub fn open(m: &Bitmask, r: u32) -> Bitmask {
    dilate(&erode(m, r), r)
}

/// Dilation then erosion: fills gaps narrower than 2r + 1 pixels.
pub fn close(m: &Bitmask, r: u32) -> Bitmask {
    erode(&dilate(m, r), r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition, pixel by pixel.
    fn naive(m: &Bitmask, r: i64, all: bool) -> Bitmask {
        let mut out = Bitmask::new(m.width, m.height);
        let (w, h) = (m.width as i64, m.height as i64);
        for y in 0..h {
            for x in 0..w {
                let win = (-r..=r)
                    .flat_map(|dy| (-r..=r).map(move |dx| (x + dx, y + dy)))
                    .filter(|&(a, b)| a >= 0 && b >= 0 && a < w && b < h)
                    .map(|(a, b)| m.get(a as u32, b as u32));
                let v = if all { win.into_iter().all(|b| b) } else { win.into_iter().any(|b| b) };
                if v {
                    out.set(x as u32, y as u32);
                }
            }
        }
        out
    }

    #[test]
    fn matches_the_definition() {
        let mut rng = rand_mt::Mt19937GenRand32::new(7);
        // Widths within one word, across words, and a whole number of words.
        for (w, h) in [(37, 23), (70, 19), (64, 9), (5, 4)] {
            let mut m = Bitmask::new(w, h);
            for y in 0..h {
                for x in 0..w {
                    if rng.next_u32() % 3 != 0 {
                        m.set(x, y);
                    }
                }
            }
            for r in [1, 2, 4, 16] {
                assert_eq!(erode(&m, r), naive(&m, r as i64, true), "erode {r}, {w}x{h}");
                assert_eq!(dilate(&m, r), naive(&m, r as i64, false), "dilate {r}, {w}x{h}");
            }
        }
    }

    #[test]
    fn open_removes_specks_and_close_fills_holes() {
        let mut m = Bitmask::new(30, 30);
        for y in 5..25 {
            m.set_span(y, 5, 25);
        }
        let mut holed = m.clone();
        holed.words[(15 * holed.stride) as usize] &= !(1 << 15);
        holed.set(1, 1);
        assert_eq!(close(&open(&holed, 1), 1), m);
    }
}
